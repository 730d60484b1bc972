//! Elevation files: SRTM `.hgt` tiles and ESRI ASCII grids (`.asc`), parsed
//! into a [`Dem`] (south-first rows, voids filled) and placed in the local
//! frame as a [`HeightField`].
//!
//! Parsers treat the file as hostile: every size is checked before anything
//! is allocated (a header claiming 10⁹ cells in a 1 kB file is refused), and
//! every error names the line, field or byte offset.
//!
//! Geographic or projected (`.asc`): geographic when a sidecar `.prj` (same
//! name, extension `.prj`) contains `GEOGCS` and does not contain `PROJCS`;
//! projected when a `.prj` says otherwise; with no `.prj`, geographic when the
//! cell size is below 0.1 and the whole extent lies within longitudes
//! [−180, 180] and latitudes [−90, 90], projected metres otherwise.

use super::geo::GeoOrigin;
use super::heightfield::{HeightField, MAX_ABS_HEIGHT_M, MAX_GRID_POINTS};
use crate::error::{Error, ErrorKind, Result};
use std::path::Path;

/// Largest elevation file read, bytes (a 3601² SRTM tile is 26 MB; an ESRI
/// grid of [`MAX_GRID_POINTS`] is larger still, but such grids come as tiles).
pub const MAX_FILE_BYTES: u64 = 1 << 31;

/// Where a grid's samples lie.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Placement {
    /// Sample (col, row) at longitude `lon0 + col·dlon`, latitude
    /// `lat0 + row·dlat`, degrees.
    Geographic {
        lon0: f64,
        lat0: f64,
        dlon: f64,
        dlat: f64,
    },
    /// Sample (col, row) at `x0 + col·dx`, `y0 + row·dy`, metres, already in
    /// the local frame.
    Projected { x0: f64, y0: f64, dx: f64, dy: f64 },
}

/// A parsed elevation grid: `heights[row * cols + col]`, row 0 the southern
/// edge, samples at grid points, no voids, every value finite and within
/// ±[`MAX_ABS_HEIGHT_M`].
#[derive(Clone, Debug, PartialEq)]
pub struct Dem {
    pub cols: usize,
    pub rows: usize,
    pub heights: Vec<f32>,
    pub placement: Placement,
}

fn format_err(msg: String) -> Error {
    Error::new(ErrorKind::Format, msg)
}

impl Dem {
    /// Reads a file, its format chosen by extension (`.hgt` or `.asc`,
    /// case-insensitive) and its content checked.
    pub fn read(path: &Path) -> Result<Dem> {
        let shown = path.display();
        let ext = path
            .extension()
            .and_then(|e| e.to_str())
            .map(|e| e.to_ascii_lowercase());
        let kind = match ext.as_deref() {
            Some("hgt") => "hgt",
            Some("asc") => "asc",
            _ => {
                return Err(Error::invalid(format!(
                    "path \"{shown}\" has no known extension; expected .hgt or .asc"
                )))
            }
        };
        let meta = std::fs::metadata(path)
            .map_err(|e| Error::new(ErrorKind::Io, format!("path \"{shown}\": {e}")))?;
        if !meta.is_file() {
            return Err(Error::new(
                ErrorKind::Io,
                format!("path \"{shown}\" is not a regular file"),
            ));
        }
        if meta.len() > MAX_FILE_BYTES {
            return Err(format_err(format!(
                "\"{shown}\" is {} bytes; at most {MAX_FILE_BYTES}",
                meta.len()
            )));
        }
        let bytes = std::fs::read(path)
            .map_err(|e| Error::new(ErrorKind::Io, format!("path \"{shown}\": {e}")))?;
        let name = path.file_name().and_then(|n| n.to_str()).unwrap_or("");
        let with_file = |e: Error| Error::new(e.kind, format!("\"{shown}\": {}", e.message));
        match kind {
            "hgt" => parse_hgt(&bytes, name).map_err(with_file),
            _ => {
                let prj = std::fs::read(path.with_extension("prj"))
                    .ok()
                    .map(|b| String::from_utf8_lossy(&b).into_owned());
                parse_asc(&bytes, prj.as_deref()).map_err(with_file)
            }
        }
    }

    /// Places the grid in the local frame. A geographic grid is resampled onto
    /// a regular local grid of about its own resolution, projected about
    /// `origin` (see `terrain::geo`).
    pub fn to_height_field(&self, origin: Option<&GeoOrigin>) -> Result<HeightField> {
        match self.placement {
            Placement::Projected { x0, y0, dx, dy } => {
                HeightField::new(self.heights.clone(), self.cols, self.rows, dx, dy, x0, y0)
            }
            Placement::Geographic { .. } => {
                let origin = match origin {
                    Some(o) => *o,
                    None => self.center_origin()?,
                };
                self.project(&origin)
            }
        }
    }

    /// The geodetic origin at the grid's centre (geographic grids only).
    pub fn center_origin(&self) -> Result<GeoOrigin> {
        match self.placement {
            Placement::Geographic {
                lon0,
                lat0,
                dlon,
                dlat,
            } => GeoOrigin::new(
                lat0 + 0.5 * (self.rows - 1) as f64 * dlat,
                lon0 + 0.5 * (self.cols - 1) as f64 * dlon,
            ),
            Placement::Projected { .. } => Err(Error::invalid(
                "the grid is in projected metres; it has no geodetic centre",
            )),
        }
    }

    /// Bilinear value at continuous grid coordinates (edges hold).
    fn bilinear(&self, u: f64, v: f64) -> f32 {
        let u = u.clamp(0.0, (self.cols - 1) as f64);
        let v = v.clamp(0.0, (self.rows - 1) as f64);
        let (i, j) = (u.floor() as usize, v.floor() as usize);
        let (i1, j1) = ((i + 1).min(self.cols - 1), (j + 1).min(self.rows - 1));
        let (fu, fv) = ((u - i as f64) as f32, (v - j as f64) as f32);
        let h = |c: usize, r: usize| self.heights[r * self.cols + c];
        let a = h(i, j) + (h(i1, j) - h(i, j)) * fu;
        let b = h(i, j1) + (h(i1, j1) - h(i, j1)) * fu;
        a + (b - a) * fv
    }

    fn project(&self, origin: &GeoOrigin) -> Result<HeightField> {
        let Placement::Geographic {
            lon0,
            lat0,
            dlon,
            dlat,
        } = self.placement
        else {
            unreachable!("called for geographic grids")
        };
        let (lon1, lat1) = (
            lon0 + (self.cols - 1) as f64 * dlon,
            lat0 + (self.rows - 1) as f64 * dlat,
        );
        // The projected outline is nearly a trapezoid: bound it by its edges.
        let (mut x_lo, mut x_hi, mut y_lo, mut y_hi) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
        for k in 0..=16 {
            let t = k as f64 / 16.0;
            for (lat, lon) in [
                (lat0, lon0 + t * (lon1 - lon0)),
                (lat1, lon0 + t * (lon1 - lon0)),
                (lat0 + t * (lat1 - lat0), lon0),
                (lat0 + t * (lat1 - lat0), lon1),
            ] {
                let (x, y) = origin.to_local(lat, lon);
                x_lo = x_lo.min(x);
                x_hi = x_hi.max(x);
                y_lo = y_lo.min(y);
                y_hi = y_hi.max(y);
            }
        }
        // About the source resolution at the grid's middle latitude.
        let mid = GeoOrigin::new(0.5 * (lat0 + lat1), 0.5 * (lon0 + lon1))?;
        let (mx, _) = mid.to_local(mid.lat_deg(), mid.lon_deg() + dlon);
        let (_, my) = mid.to_local(mid.lat_deg() + dlat, mid.lon_deg());
        let (cell_x, cell_y) = (mx.abs().max(1e-3), my.abs().max(1e-3));
        let cols = ((x_hi - x_lo) / cell_x).ceil() as usize + 1;
        let rows = ((y_hi - y_lo) / cell_y).ceil() as usize + 1;
        match cols.checked_mul(rows) {
            Some(n) if n <= MAX_GRID_POINTS => {}
            _ => {
                return Err(Error::invalid(format!(
                "the projected grid would have {cols} x {rows} points; at most {MAX_GRID_POINTS}"
            )))
            }
        }
        let mut heights = vec![0.0f32; cols * rows];
        use rayon::prelude::*;
        heights
            .par_chunks_mut(cols)
            .enumerate()
            .for_each(|(r, row)| {
                let y = y_lo + r as f64 * cell_y;
                for (c, h) in row.iter_mut().enumerate() {
                    let (lat, lon) = origin.to_geo(x_lo + c as f64 * cell_x, y);
                    *h = self.bilinear((lon - lon0) / dlon, (lat - lat0) / dlat);
                }
            });
        HeightField::new(heights, cols, rows, cell_x, cell_y, x_lo, y_lo)
    }
}

/// Fills voids (NaN) in place by inverse-distance weighting of the nearest
/// valid sample in each of the four grid directions. O(cells), two extra f32
/// per cell.
fn fill_voids(cols: usize, rows: usize, values: &mut [f32]) -> Result<()> {
    let valid = values.iter().filter(|v| !v.is_nan()).count();
    if valid == 0 {
        return Err(format_err(
            "the grid has no valid height (every cell is void)".into(),
        ));
    }
    if valid == values.len() {
        return Ok(());
    }
    let mut sum = vec![0.0f32; cols * rows];
    let mut weight = vec![0.0f32; cols * rows];
    let mut sweep = |idx: &dyn Fn(usize) -> usize, len: usize| {
        // The nearest valid sample before, then after, each void on a line.
        for forward in [true, false] {
            let mut last: Option<(usize, f32)> = None;
            for n in 0..len {
                let k = if forward { n } else { len - 1 - n };
                let v = values[idx(k)];
                if !v.is_nan() {
                    last = Some((k, v));
                } else if let Some((at, v)) = last {
                    let w = 1.0 / at.abs_diff(k) as f32;
                    sum[idx(k)] += w * v;
                    weight[idx(k)] += w;
                }
            }
        }
    };
    for r in 0..rows {
        sweep(&|k| r * cols + k, cols);
    }
    for c in 0..cols {
        sweep(&|k| k * cols + c, rows);
    }
    // A void whose row and column hold no valid sample takes the mean of all.
    let mean = (values
        .iter()
        .filter(|v| !v.is_nan())
        .map(|&v| v as f64)
        .sum::<f64>()
        / valid as f64) as f32;
    for (i, v) in values.iter_mut().enumerate() {
        if v.is_nan() {
            *v = if weight[i] > 0.0 {
                sum[i] / weight[i]
            } else {
                mean
            };
        }
    }
    Ok(())
}

/// Parses an SRTM `.hgt` tile: 1201² (3″) or 3601² (1″) big-endian i16
/// samples, north row first, the south-west corner from the file name
/// (`N36W085.hgt`, case-insensitive), voids (−32768) filled.
pub fn parse_hgt(bytes: &[u8], file_name: &str) -> Result<Dem> {
    let n = match bytes.len() {
        2_884_802 => 1201,
        25_934_402 => 3601,
        other => {
            return Err(format_err(format!(
                "an SRTM tile is 2884802 bytes (1201 x 1201) or 25934402 bytes (3601 x 3601); this one is {other} bytes"
            )))
        }
    };
    let (lat, lon) = hgt_corner(file_name)?;
    let mut values = vec![f32::NAN; n * n];
    for (k, pair) in bytes.chunks_exact(2).enumerate() {
        let v = i16::from_be_bytes([pair[0], pair[1]]);
        if v == i16::MIN {
            continue;
        }
        if (v as f32).abs() > MAX_ABS_HEIGHT_M {
            return Err(format_err(format!(
                "the sample at byte offset {} is {v} m; heights must be within ±{MAX_ABS_HEIGHT_M} m",
                2 * k
            )));
        }
        // File rows run north to south; ours run south to north.
        let (row_n, col) = (k / n, k % n);
        values[(n - 1 - row_n) * n + col] = v as f32;
    }
    fill_voids(n, n, &mut values)?;
    let step = 1.0 / (n - 1) as f64;
    Ok(Dem {
        cols: n,
        rows: n,
        heights: values,
        placement: Placement::Geographic {
            lon0: lon,
            lat0: lat,
            dlon: step,
            dlat: step,
        },
    })
}

/// South-west corner (lat, lon) from an SRTM name such as `N36W085.hgt`.
fn hgt_corner(file_name: &str) -> Result<(f64, f64)> {
    let bad = || {
        Error::invalid(format!(
            "file name \"{file_name}\" is not an SRTM tile name such as N36W085.hgt"
        ))
    };
    let stem = file_name.get(..7).ok_or_else(bad)?.to_ascii_uppercase();
    let b = stem.as_bytes();
    let lat_sign = match b[0] {
        b'N' => 1.0,
        b'S' => -1.0,
        _ => return Err(bad()),
    };
    let lon_sign = match b[3] {
        b'E' => 1.0,
        b'W' => -1.0,
        _ => return Err(bad()),
    };
    let lat: u32 = stem[1..3].parse().map_err(|_| bad())?;
    let lon: u32 = stem[4..7].parse().map_err(|_| bad())?;
    if !stem[1..3].bytes().all(|c| c.is_ascii_digit())
        || !stem[4..7].bytes().all(|c| c.is_ascii_digit())
        || lat > 89
        || lon > 180
        || !file_name[7..].eq_ignore_ascii_case(".hgt")
    {
        return Err(bad());
    }
    Ok((lat_sign * lat as f64, lon_sign * lon as f64))
}

/// A whitespace-separated token with the line it is on.
struct Tokens<'a> {
    text: &'a [u8],
    at: usize,
    line: usize,
}

impl<'a> Tokens<'a> {
    fn new(text: &'a [u8]) -> Self {
        Tokens {
            text,
            at: 0,
            line: 1,
        }
    }

    fn skip_space(&mut self) {
        while let Some(&c) = self.text.get(self.at) {
            if c == b'\n' {
                self.line += 1;
            } else if !c.is_ascii_whitespace() {
                break;
            }
            self.at += 1;
        }
    }

    /// The next token and its line, or None at the end.
    fn next_token(&mut self) -> Option<(&'a [u8], usize)> {
        self.skip_space();
        let start = self.at;
        while let Some(&c) = self.text.get(self.at) {
            if c.is_ascii_whitespace() {
                break;
            }
            self.at += 1;
        }
        (self.at > start).then(|| (&self.text[start..self.at], self.line))
    }

    fn peek_token(&mut self) -> Option<&'a [u8]> {
        let (at, line) = (self.at, self.line);
        let t = self.next_token().map(|(t, _)| t);
        self.at = at;
        self.line = line;
        t
    }

    fn remaining(&self) -> usize {
        self.text.len() - self.at
    }
}

fn show(token: &[u8]) -> String {
    let s = String::from_utf8_lossy(&token[..token.len().min(40)]).into_owned();
    if token.len() > 40 {
        format!("{s}…")
    } else {
        s
    }
}

fn number(token: &[u8], line: usize, what: impl Fn() -> String) -> Result<f64> {
    let v = std::str::from_utf8(token)
        .ok()
        .and_then(|s| s.parse::<f64>().ok())
        .ok_or_else(|| {
            format_err(format!(
                "line {line}: {} is \"{}\"; expected a number",
                what(),
                show(token)
            ))
        })?;
    if !v.is_finite() {
        return Err(format_err(format!(
            "line {line}: {} is {}; it must be finite",
            what(),
            show(token)
        )));
    }
    Ok(v)
}

/// Parses an ESRI ASCII grid. `prj` is the text of its sidecar `.prj`, if any.
pub fn parse_asc(bytes: &[u8], prj: Option<&str>) -> Result<Dem> {
    let mut t = Tokens::new(bytes);
    let mut ncols = None;
    let mut nrows = None;
    let (mut xll, mut yll) = (None, None);
    let mut center = (false, false);
    let (mut cell, mut dx, mut dy) = (None, None, None);
    let mut nodata = None;
    // Header: key-value pairs until the first token that is a number.
    while let Some(tok) = t.peek_token() {
        let first = tok[0];
        if first.is_ascii_digit() || first == b'-' || first == b'+' || first == b'.' {
            break;
        }
        let (key, line) = t.next_token().expect("peeked");
        let key_s = String::from_utf8_lossy(key).to_ascii_lowercase();
        let (val, vline) = t.next_token().ok_or_else(|| {
            format_err(format!(
                "line {line}: header key {} has no value",
                show(key)
            ))
        })?;
        if vline != line {
            return Err(format_err(format!(
                "line {line}: header key {} has no value",
                show(key)
            )));
        }
        let v = number(val, line, || format!("header {key_s}"))?;
        let slot = match key_s.as_str() {
            "ncols" => &mut ncols,
            "nrows" => &mut nrows,
            "xllcorner" | "xllcenter" => {
                center.0 = key_s == "xllcenter";
                &mut xll
            }
            "yllcorner" | "yllcenter" => {
                center.1 = key_s == "yllcenter";
                &mut yll
            }
            "cellsize" => &mut cell,
            "dx" => &mut dx,
            "dy" => &mut dy,
            "nodata_value" => &mut nodata,
            _ => {
                return Err(format_err(format!(
                    "line {line}: unknown header key {}",
                    show(key)
                )))
            }
        };
        if slot.is_some() {
            return Err(format_err(format!(
                "line {line}: header key {key_s} appears twice"
            )));
        }
        *slot = Some(v);
    }
    let need =
        |v: Option<f64>, key: &str| v.ok_or_else(|| format_err(format!("the header has no {key}")));
    let count = |v: f64, key: &str| -> Result<usize> {
        if v < 1.0 || v.fract() != 0.0 || v > 1.0e9 {
            return Err(format_err(format!(
                "header {key} is {v}; it must be a whole number from 1 to 1e9"
            )));
        }
        Ok(v as usize)
    };
    let cols = count(need(ncols, "ncols")?, "ncols")?;
    let rows = count(need(nrows, "nrows")?, "nrows")?;
    let (cx, cy) = match (cell, dx, dy) {
        (Some(c), None, None) => (c, c),
        (None, Some(x), Some(y)) => (x, y),
        (None, None, None) => {
            return Err(format_err(
                "the header has no cellsize (or dx and dy)".into(),
            ))
        }
        _ => {
            return Err(format_err(
                "the header must give either cellsize or both dx and dy".into(),
            ))
        }
    };
    for (key, v) in [("cellsize/dx", cx), ("cellsize/dy", cy)] {
        if v <= 0.0 {
            return Err(format_err(format!("header {key} is {v}; it must be > 0")));
        }
    }
    let xll = need(xll, "xllcorner or xllcenter")?;
    let yll = need(yll, "yllcorner or yllcenter")?;
    let cells = cols
        .checked_mul(rows)
        .filter(|&n| n <= MAX_GRID_POINTS)
        .ok_or_else(|| {
            format_err(format!(
                "ncols * nrows ({cols} * {rows}) exceeds {MAX_GRID_POINTS} cells"
            ))
        })?;
    // Every value takes at least two bytes (a digit and a separator), so the
    // file bounds the cell count before anything is allocated.
    if cells > t.remaining() / 2 + 1 {
        return Err(format_err(format!(
            "the header claims {cells} cells ({cols} x {rows}) but only {} bytes of data follow",
            t.remaining()
        )));
    }
    let mut values = vec![f32::NAN; cells];
    for k in 0..cells {
        let (tok, line) = t.next_token().ok_or_else(|| {
            format_err(format!(
                "the file ends after {k} values; ncols * nrows is {cells}"
            ))
        })?;
        let (row_n, col) = (k / cols, k % cols);
        let what = || format!("the value for row {row_n}, column {col}");
        let v = number(tok, line, what)?;
        if nodata == Some(v) {
            continue;
        }
        if v.abs() > MAX_ABS_HEIGHT_M as f64 {
            return Err(format_err(format!(
                "line {line}: {} is {v} m; heights must be within ±{MAX_ABS_HEIGHT_M} m",
                what()
            )));
        }
        values[(rows - 1 - row_n) * cols + col] = v as f32;
    }
    if let Some((tok, line)) = t.next_token() {
        return Err(format_err(format!(
            "line {line}: \"{}\" follows the {cells} values of ncols * nrows",
            show(tok)
        )));
    }
    fill_voids(cols, rows, &mut values)?;
    // Grid values sit at cell centres.
    let x0 = if center.0 { xll } else { xll + 0.5 * cx };
    let y0 = if center.1 { yll } else { yll + 0.5 * cy };
    let x1 = x0 + (cols - 1) as f64 * cx;
    let y1 = y0 + (rows - 1) as f64 * cy;
    let geographic = match prj {
        Some(p) => {
            let p = p.to_ascii_uppercase();
            p.contains("GEOGCS") && !p.contains("PROJCS")
        }
        None => {
            cx < 0.1
                && cy < 0.1
                && (-180.0..=180.0).contains(&(x0 - 0.5 * cx))
                && (-180.0..=180.0).contains(&(x1 + 0.5 * cx))
                && (-90.0..=90.0).contains(&(y0 - 0.5 * cy))
                && (-90.0..=90.0).contains(&(y1 + 0.5 * cy))
        }
    };
    let placement = if geographic {
        Placement::Geographic {
            lon0: x0,
            lat0: y0,
            dlon: cx,
            dlat: cy,
        }
    } else {
        Placement::Projected {
            x0,
            y0,
            dx: cx,
            dy: cy,
        }
    };
    Ok(Dem {
        cols,
        rows,
        heights: values,
        placement,
    })
}
