//! A height field on a regular grid: `heights[row * cols + col]`, col along +x
//! from `origin_x`, row along +y from `origin_y` (row 0 is the southern edge).
//! Grid values sit at the grid points `origin + (col·cell_x, row·cell_y)`.
//! Outside the grid the edge value holds.
//!
//! Two surfaces are defined on the same grid:
//! - the bilinear surface, for heights and normals ([`HeightField::height`]);
//! - the triangulated surface, each cell split along its (0,0)–(1,1)
//!   diagonal, for collision ([`HeightField::tri_height`], `collide`). It is
//!   exact for a height field: planar pieces that meet without gaps.
//!
//! Both are evaluated on "virtual cells" whose corner values are looked up
//! with clamped indices, which is exactly the edge-holding extension.

use crate::error::{finite, positive, Error, Result};
use glam::DVec3;

/// Most grid points a height field may have (1 GiB of f32).
pub const MAX_GRID_POINTS: usize = 1 << 28;

/// Smallest grid cell accepted, m.
pub const MIN_CELL_M: f64 = 1.0e-3;
/// Heights beyond this magnitude are refused (m).
pub const MAX_ABS_HEIGHT_M: f32 = 10_000.0;

#[derive(Clone, Debug, PartialEq)]
pub struct HeightField {
    cols: usize,
    rows: usize,
    cell_x: f64,
    cell_y: f64,
    origin_x: f64,
    origin_y: f64,
    heights: Vec<f32>,
    min_height: f32,
    max_height: f32,
}

impl HeightField {
    /// Validates and takes the grid. Errors name the argument and value:
    /// `heights[1207] is NaN`.
    pub fn new(
        heights: Vec<f32>,
        cols: usize,
        rows: usize,
        cell_x: f64,
        cell_y: f64,
        origin_x: f64,
        origin_y: f64,
    ) -> Result<Self> {
        if cols == 0 || rows == 0 {
            return Err(Error::invalid(format!(
                "cols is {cols} and rows is {rows}; both must be at least 1"
            )));
        }
        let count = cols
            .checked_mul(rows)
            .ok_or_else(|| Error::invalid(format!("cols * rows ({cols} * {rows}) overflows")))?;
        if count > MAX_GRID_POINTS {
            return Err(Error::invalid(format!(
                "cols * rows is {count}; at most {MAX_GRID_POINTS} grid points"
            )));
        }
        if heights.len() != count {
            return Err(Error::invalid(format!(
                "heights has {} values; cols * rows is {count}",
                heights.len()
            )));
        }
        for (name, cell) in [("cell_size_x_m", cell_x), ("cell_size_y_m", cell_y)] {
            positive(name, cell)?;
            // Below a millimetre a point's cell index outgrows an integer
            // (the proptest of the API found 1e-300 overflowing the sweep).
            if cell < MIN_CELL_M {
                return Err(Error::invalid(format!(
                    "{name} is {cell:?}; it must be at least {MIN_CELL_M} m"
                )));
            }
        }
        for (name, o) in [("origin_x_m", origin_x), ("origin_y_m", origin_y)] {
            finite(name, o)?;
            // As far as a domain's centre may be (`set_center`): beyond it
            // the grid's coordinates lose the precision of its cells.
            if o.abs() > 1.0e8 {
                return Err(Error::invalid(format!(
                    "{name} is {o:?}; it must be within ±1e8 m"
                )));
            }
        }
        if (cols as f64) * cell_x > 1.0e8 || (rows as f64) * cell_y > 1.0e8 {
            return Err(Error::invalid(format!(
                "the grid spans {} m x {} m; at most 1e8 m",
                cols as f64 * cell_x,
                rows as f64 * cell_y
            )));
        }
        let mut lo = f32::MAX;
        let mut hi = f32::MIN;
        for (i, &h) in heights.iter().enumerate() {
            if !h.is_finite() {
                return Err(Error::invalid(format!("heights[{i}] is {h}")));
            }
            if h.abs() > MAX_ABS_HEIGHT_M {
                return Err(Error::invalid(format!(
                    "heights[{i}] is {h}; heights must be within ±{MAX_ABS_HEIGHT_M} m"
                )));
            }
            lo = lo.min(h);
            hi = hi.max(h);
        }
        Ok(HeightField {
            cols,
            rows,
            cell_x,
            cell_y,
            origin_x,
            origin_y,
            heights,
            min_height: lo,
            max_height: hi,
        })
    }

    /// A height field sampled from a function on a grid covering
    /// `[x0, x0 + (cols−1)·cell] × [y0, y0 + (rows−1)·cell]`.
    pub fn from_fn(
        cols: usize,
        rows: usize,
        cell: f64,
        origin_x: f64,
        origin_y: f64,
        f: impl Fn(f64, f64) -> f64,
    ) -> Result<Self> {
        let mut h = Vec::with_capacity(cols.saturating_mul(rows));
        for r in 0..rows {
            for c in 0..cols {
                h.push(f(origin_x + c as f64 * cell, origin_y + r as f64 * cell) as f32);
            }
        }
        HeightField::new(h, cols, rows, cell, cell, origin_x, origin_y)
    }

    pub fn cols(&self) -> usize {
        self.cols
    }
    pub fn rows(&self) -> usize {
        self.rows
    }
    pub fn cell_size(&self) -> (f64, f64) {
        (self.cell_x, self.cell_y)
    }
    pub fn origin(&self) -> (f64, f64) {
        (self.origin_x, self.origin_y)
    }
    pub fn heights(&self) -> &[f32] {
        &self.heights
    }
    /// Lowest and highest grid value.
    pub fn height_range(&self) -> (f32, f32) {
        (self.min_height, self.max_height)
    }

    /// Centre of the grid's extent, world metres.
    pub fn center(&self) -> (f64, f64) {
        (
            self.origin_x + 0.5 * (self.cols - 1) as f64 * self.cell_x,
            self.origin_y + 0.5 * (self.rows - 1) as f64 * self.cell_y,
        )
    }

    /// Grid value at clamped indices (edge values hold).
    #[inline]
    pub(crate) fn corner(&self, col: i64, row: i64) -> f64 {
        let c = col.clamp(0, self.cols as i64 - 1) as usize;
        let r = row.clamp(0, self.rows as i64 - 1) as usize;
        self.heights[r * self.cols + c] as f64
    }

    /// Continuous cell coordinates of a world point.
    #[inline]
    pub(crate) fn to_cell(&self, x: f64, y: f64) -> (f64, f64) {
        // Far outside, the edge holds anyway: bound the coordinates so that
        // the integer cell indices stay small.
        let u = ((x - self.origin_x) / self.cell_x).clamp(-1.0, self.cols as f64);
        let v = ((y - self.origin_y) / self.cell_y).clamp(-1.0, self.rows as f64);
        (u, v)
    }

    #[inline]
    fn corners(&self, i: i64, j: i64) -> [f64; 4] {
        let (cols, rows) = (self.cols as i64, self.rows as i64);
        if (0..cols - 1).contains(&i) && (0..rows - 1).contains(&j) {
            // Inside the grid no index clamps: two pairs side by side.
            let k = j as usize * self.cols + i as usize;
            let (near, far) = (
                &self.heights[k..k + 2],
                &self.heights[k + self.cols..k + self.cols + 2],
            );
            return [near[0], near[1], far[0], far[1]].map(f64::from);
        }
        [
            self.corner(i, j),
            self.corner(i + 1, j),
            self.corner(i, j + 1),
            self.corner(i + 1, j + 1),
        ]
    }

    /// Bilinear height at a world point, m.
    pub fn height(&self, x: f64, y: f64) -> f64 {
        let (u, v) = self.to_cell(x, y);
        let (i, j) = (floor(u), floor(v));
        let (fu, fv) = (u - i, v - j);
        let [h00, h10, h01, h11] = self.corners(i as i64, j as i64);
        let a = h00 + (h10 - h00) * fu;
        let b = h01 + (h11 - h01) * fu;
        a + (b - a) * fv
    }

    /// Gradient (dh/dx, dh/dy) of the bilinear surface.
    pub fn gradient(&self, x: f64, y: f64) -> (f64, f64) {
        let (u_raw, v_raw) = (
            (x - self.origin_x) / self.cell_x,
            (y - self.origin_y) / self.cell_y,
        );
        let (u, v) = self.to_cell(x, y);
        let (i, j) = (floor(u), floor(v));
        let (fu, fv) = (u - i, v - j);
        let [h00, h10, h01, h11] = self.corners(i as i64, j as i64);
        let mut gx = ((h10 - h00) * (1.0 - fv) + (h11 - h01) * fv) / self.cell_x;
        let mut gy = ((h01 - h00) * (1.0 - fu) + (h11 - h10) * fu) / self.cell_y;
        // Beyond the edge the height holds: no slope across it.
        if u_raw <= 0.0 || u_raw >= (self.cols - 1) as f64 {
            gx = 0.0;
        }
        if v_raw <= 0.0 || v_raw >= (self.rows - 1) as f64 {
            gy = 0.0;
        }
        (gx, gy)
    }

    /// Upward unit normal of the bilinear surface.
    pub fn normal(&self, x: f64, y: f64) -> DVec3 {
        let (gx, gy) = self.gradient(x, y);
        DVec3::new(-gx, -gy, 1.0).normalize()
    }

    /// Height of the triangulated surface, m.
    pub fn tri_height(&self, x: f64, y: f64) -> f64 {
        let (u, v) = self.to_cell(x, y);
        let (i, j) = (floor(u), floor(v));
        let (fu, fv) = (u - i, v - j);
        let [h00, h10, h01, h11] = self.corners(i as i64, j as i64);
        if fu >= fv {
            h00 + fu * (h10 - h00) + fv * (h11 - h10)
        } else {
            h00 + fv * (h01 - h00) + fu * (h11 - h01)
        }
    }

    /// The higher of the two surfaces: what a fluid particle must stay above.
    pub fn solid_height(&self, x: f64, y: f64) -> f64 {
        self.height(x, y).max(self.tri_height(x, y))
    }

    /// The two triangles of virtual cell (i, j), as plane coefficients
    /// z = a + b·fu + c·fv in cell-local coordinates, with which side of the
    /// diagonal they cover (`upper`: fu ≥ fv).
    #[inline]
    pub(crate) fn cell_planes(&self, i: i64, j: i64) -> [(f64, f64, f64); 2] {
        let [h00, h10, h01, h11] = self.corners(i, j);
        [(h00, h10 - h00, h11 - h10), (h00, h11 - h01, h01 - h00)]
    }

    /// Highest corner of virtual cell (i, j).
    #[inline]
    pub(crate) fn cell_max(&self, i: i64, j: i64) -> f64 {
        let [a, b, c, d] = self.corners(i, j);
        a.max(b).max(c).max(d)
    }
}

/// `f64::floor` for the coordinates [`HeightField::to_cell`] bounds (and
/// any |u| < 2⁵²), the same value without the libm call that baseline
/// x86-64 (no SSE4.1 `roundsd`) makes of it: the lookups are in every
/// particle's step.
#[inline(always)]
fn floor(u: f64) -> f64 {
    let t = u as i64 as f64;
    if t > u {
        t - 1.0
    } else {
        t
    }
}

#[cfg(test)]
mod tests {
    /// The cast-based floor is `f64::floor` over the range the lookups use
    /// and well beyond: integers, their neighbours within an ulp, halves,
    /// negatives and a dense sweep.
    #[test]
    fn floor_is_the_floor() {
        let mut values = vec![
            0.0,
            -0.0,
            0.5,
            -0.5,
            1.0,
            -1.0,
            4503599627370495.0,
            -4503599627370495.0,
        ];
        for k in -3000i64..3000 {
            let x = k as f64;
            // The neighbours one ulp either side (for x ≠ 0; for 0 the
            // smallest positive numbers).
            let bits = x.to_bits();
            let (a, b) = (f64::from_bits(bits + 1), f64::from_bits(bits.max(1) - 1));
            values.extend([x, a, b, x + 0.5, x * 0.37 + 1e-9, x * 1234.5678]);
        }
        for u in values {
            assert_eq!(super::floor(u), u.floor(), "floor({u:e})");
        }
    }
}
