//! Pictures of the flow, for the people who tune a scene: a hillshaded map of
//! the terrain with the vertical wind colour-mapped at a height above ground,
//! a vertical cross-section of the wind speed along a line, and VTK PolyData
//! (`.vtp`) files of the particles for ParaView.
//!
//! ```text
//! cargo run --release --example render -- [options]
//!   --dem PATH          elevation file (default: the bundled Pine Mountain DEM)
//!   --lat DEG --lon DEG centre of the region (default: the crest, 36.652, -84.166)
//!   --wind MPS          wind speed (default 12)
//!   --from DEG          where the wind comes from, degrees from north (default 315)
//!   --seconds S         simulated time before the pictures (default 150)
//!   --spacing M         particle spacing (default 20)
//!   --half-extent M     half width of the region (default 750)
//!   --height M          column height (default 300)
//!   --alpha A           viscosity_alpha (default: the library's, 0.2)
//!   --boundary-layer    the atmospheric boundary layer (flag BOUNDARY_LAYER)
//!   --no-slip           a no-slip wall (default: free slip)
//!   --agl M             height above ground of the map (default 50)
//!   --section DEG       the section's direction, degrees from north (default: along the wind)
//!   --range MPS         the map's colour range ±MPS (default: the 99th percentile of |w|)
//!   --pixel M           metres per pixel, map and section (default 3)
//!   --out PREFIX        writes PREFIX-updraft.png and PREFIX-section.png (default docs/img/pine)
//!   --vtp DIR           writes DIR/particles_NNNN.vtp and DIR/particles.pvd
//!   --vtp-every S       a .vtp every S simulated seconds (default: the last state only)
//!   --save-state FILE   saves the flow after the run (Domain::save_state)
//!   --load-state FILE   starts from a saved flow instead of from rest
//! ```
//!
//! The defaults are the `pine` reference scene; `docs/img/pine-updraft.png`
//! and `docs/img/pine-section.png` are its output. Progress goes to stderr;
//! stdout gets the mean turbulence intensity 30–100 m above ground in bands
//! 200–550 m downwind and upwind of the centre.

#[path = "../common/canvas.rs"]
mod canvas;

use canvas::Canvas;
use glam::{DVec2, DVec3, Vec3};
use std::io::Write;
use windsph::{Config, Domain, Set, Source};

struct Options {
    dem: String,
    lat: f64,
    lon: f64,
    wind: f64,
    from_deg: f64,
    seconds: f64,
    spacing: f64,
    half_extent: f64,
    height: f64,
    alpha: Option<f64>,
    boundary_layer: bool,
    no_slip: bool,
    agl: f64,
    section_deg: Option<f64>,
    range: Option<f64>,
    pixel: f64,
    out: String,
    vtp: Option<String>,
    vtp_every: Option<f64>,
    save_state: Option<String>,
    load_state: Option<String>,
}

fn parse() -> Result<Options, String> {
    let mut o = Options {
        dem: concat!(env!("CARGO_MANIFEST_DIR"), "/data/jacksboro_fault_dem.asc").into(),
        lat: 36.652,
        lon: -84.166,
        wind: 12.0,
        from_deg: 315.0,
        seconds: 150.0,
        spacing: 20.0,
        half_extent: 750.0,
        height: 300.0,
        alpha: None,
        boundary_layer: false,
        no_slip: false,
        agl: 50.0,
        section_deg: None,
        range: None,
        pixel: 3.0,
        out: "docs/img/pine".into(),
        vtp: None,
        vtp_every: None,
        save_state: None,
        load_state: None,
    };
    let mut args = std::env::args().skip(1);
    while let Some(flag) = args.next() {
        let mut value = || args.next().ok_or(format!("{flag} needs a value"));
        let number = |v: String| -> Result<f64, String> {
            v.parse::<f64>()
                .ok()
                .filter(|x| x.is_finite())
                .ok_or(format!("{flag} is {v:?}; a finite number is needed"))
        };
        match flag.as_str() {
            "--dem" => o.dem = value()?,
            "--lat" => o.lat = number(value()?)?,
            "--lon" => o.lon = number(value()?)?,
            "--wind" => o.wind = number(value()?)?,
            "--from" => o.from_deg = number(value()?)?,
            "--seconds" => o.seconds = number(value()?)?,
            "--spacing" => o.spacing = number(value()?)?,
            "--half-extent" => o.half_extent = number(value()?)?,
            "--height" => o.height = number(value()?)?,
            "--agl" => o.agl = number(value()?)?,
            "--alpha" => o.alpha = Some(number(value()?)?),
            "--boundary-layer" => o.boundary_layer = true,
            "--no-slip" => o.no_slip = true,
            "--section" => o.section_deg = Some(number(value()?)?),
            "--range" => o.range = Some(number(value()?)?),
            "--pixel" => o.pixel = number(value()?)?,
            "--out" => o.out = value()?,
            "--vtp" => o.vtp = Some(value()?),
            "--vtp-every" => o.vtp_every = Some(number(value()?)?),
            "--save-state" => o.save_state = Some(value()?),
            "--load-state" => o.load_state = Some(value()?),
            "-h" | "--help" => {
                return Err(
                    "options: see the documentation at the top of examples/render/main.rs".into(),
                )
            }
            _ => return Err(format!("unknown option {flag}")),
        }
    }
    for (name, v) in [
        ("--seconds", o.seconds),
        ("--agl", o.agl),
        ("--wind", o.wind),
    ] {
        if v < 0.0 {
            return Err(format!("{name} is {v}; it must be at least 0"));
        }
    }
    if o.pixel <= 0.0 || o.range.is_some_and(|r| r <= 0.0) || o.vtp_every.is_some_and(|s| s <= 0.0)
    {
        return Err("--pixel, --range and --vtp-every must be > 0".into());
    }
    Ok(o)
}

fn main() {
    let o = match parse() {
        Ok(o) => o,
        Err(e) => {
            eprintln!("render: {e}");
            std::process::exit(2);
        }
    };
    if let Err(e) = run(&o) {
        eprintln!("render: {e}");
        std::process::exit(1);
    }
}

fn run(o: &Options) -> Result<(), Box<dyn std::error::Error>> {
    let mut cfg = Config::default();
    cfg.particle_spacing_m = o.spacing;
    cfg.half_extent_x_m = o.half_extent;
    cfg.half_extent_y_m = o.half_extent;
    cfg.height_m = o.height;
    // As in the `pine` tests: the crest speed-up stays below 1.25 times the
    // wind, which keeps the Mach number near 0.1 at fewer substeps.
    cfg.max_wind_mps = (1.25 * o.wind).max(1.0);
    if let Some(alpha) = o.alpha {
        cfg.viscosity_alpha = alpha;
    }
    if o.boundary_layer {
        cfg.flags = cfg.flags.with(windsph::Flags::BOUNDARY_LAYER, true);
    }
    if o.no_slip {
        cfg.wall = windsph::Wall::NoSlip;
    }
    let mut d = Domain::new(cfg)?;
    d.load_heightmap_file(&o.dem)?;
    let c = d.geo_to_local(o.lat, o.lon, 0.0)?;
    d.set_center(c.x, c.y)?;
    let from = o.from_deg.to_radians();
    let toward = Vec3::new(-from.sin() as f32, -from.cos() as f32, 0.0);
    d.set_global_wind(toward * o.wind as f32)?;
    if let Some(path) = &o.load_state {
        d.restore_state(&mut std::fs::File::open(path)?)?;
        eprintln!(
            "render: took up {path} at t = {:.0} s",
            d.stats().sim_time_s
        );
    }

    // The run, with progress and the particle files.
    let mut frames: Vec<(f64, String)> = Vec::new();
    if let Some(dir) = &o.vtp {
        std::fs::create_dir_all(dir)?;
    }
    let start = d.stats().sim_time_s;
    let end = start + o.seconds;
    let clock = std::time::Instant::now();
    let chunk = o.vtp_every.unwrap_or(5.0).min(5.0);
    let mut next_vtp = o.vtp_every.map(|s| start + s);
    let mut t = start;
    while t < end - 1e-9 {
        let dt = chunk.min(end - t);
        d.step(dt)?;
        t = d.stats().sim_time_s.max(t + dt);
        let done = (t - start) / o.seconds;
        let wall = clock.elapsed().as_secs_f64();
        eprintln!(
            "render: {:.0} of {:.0} s simulated ({:.0}%), {:.0} s wall, about {:.0} s left",
            t - start,
            o.seconds,
            100.0 * done,
            wall,
            wall * (1.0 - done) / done.max(1e-9)
        );
        if let (Some(dir), Some(at)) = (&o.vtp, next_vtp) {
            if t >= at - 1e-9 {
                frames.push((t, write_vtp(&d, dir, frames.len())?));
                next_vtp = Some(at + o.vtp_every.unwrap());
            }
        }
    }
    if let Some(dir) = &o.vtp {
        if frames.last().map_or(true, |f| f.0 < t) {
            frames.push((t, write_vtp(&d, dir, frames.len())?));
        }
        write_pvd(dir, &frames)?;
        eprintln!("render: {} particle files in {dir}", frames.len());
    }
    if let Some(path) = &o.save_state {
        d.save_state(&mut std::io::BufWriter::new(std::fs::File::create(path)?))?;
        eprintln!("render: saved the flow to {path}");
    }

    let title = format!(
        "{:.0} m/s from {:.0} deg, {:.0} m spacing, t = {:.0} s",
        o.wind,
        o.from_deg,
        o.spacing,
        d.stats().sim_time_s
    );
    let section_deg = o.section_deg.unwrap_or(o.from_deg + 180.0);
    bands(&d, o)?;
    let map = updraft_map(&d, o, &title, section_deg)?;
    let path = format!("{}-updraft.png", o.out);
    std::fs::write(&path, map)?;
    eprintln!("render: wrote {path}");
    let section = section(&d, o, &title, section_deg)?;
    let path = format!("{}-section.png", o.out);
    std::fs::write(&path, section)?;
    eprintln!("render: wrote {path}");
    Ok(())
}

/// Prints the mean turbulence intensity and vertical wind over a band
/// 30–100 m above ground, 200–550 m downwind of the centre (the lee of a
/// ridge there) and as far upwind, 800 m across the wind, a point every
/// 50 m along and across and 10 m up.
fn bands(d: &Domain, o: &Options) -> windsph::Result<()> {
    let c = d.center().unwrap();
    let toward = -bearing(o.from_deg);
    let across = DVec2::new(-toward.y, toward.x);
    let band = |from: f64, to: f64| -> windsph::Result<(f64, f64, usize)> {
        let mut points = Vec::new();
        for a in 0..=((to - from) / 50.0).round() as usize {
            for k in -8..=8 {
                let p = c + toward * (from + 50.0 * a as f64) + across * (50.0 * k as f64);
                let g = d.terrain_height(p.x, p.y)?;
                for z in 0..8 {
                    points.push(DVec3::new(p.x, p.y, g + 30.0 + 10.0 * z as f64));
                }
            }
        }
        let s: Vec<_> = d
            .sample_batch(&points)?
            .into_iter()
            .filter(|s| s.source == Source::Sph)
            .collect();
        let n = s.len().max(1) as f64;
        Ok((
            s.iter().map(|s| s.turbulence as f64).sum::<f64>() / n,
            s.iter().map(|s| s.wind.z as f64).sum::<f64>() / n,
            s.len(),
        ))
    };
    let (lee, up) = (band(200.0, 550.0)?, band(-550.0, -200.0)?);
    println!(
        "30-100 m above ground, 200-550 m downwind of the centre: turbulence {:.3} m/s, w {:+.2} m/s ({} points)",
        lee.0, lee.1, lee.2
    );
    println!(
        "30-100 m above ground, 200-550 m upwind of the centre:   turbulence {:.3} m/s, w {:+.2} m/s ({} points)",
        up.0, up.1, up.2
    );
    println!("lee over upwind turbulence: {:.2}", lee.0 / up.0);
    Ok(())
}

/// Unit vector toward `deg` degrees from north, ENU.
fn bearing(deg: f64) -> DVec2 {
    let a = deg.to_radians();
    DVec2::new(a.sin(), a.cos())
}

/// The section's ends: through the centre along `deg`, as far as the SPH
/// region reaches.
fn section_ends(d: &Domain, o: &Options, deg: f64) -> (DVec2, DVec2) {
    let c = d.center().unwrap();
    let b = bearing(deg);
    let reach = |u: f64| {
        if u.abs() < 1e-9 {
            f64::MAX
        } else {
            o.half_extent / u.abs()
        }
    };
    let t = 0.98 * reach(b.x).min(reach(b.y));
    (c - b * t, c + b * t)
}

/// Diverging blue–white–red for `x` in [−1, 1].
fn diverging(x: f64) -> [f64; 3] {
    let x = x.clamp(-1.0, 1.0);
    let (blue, red) = ([33.0, 102.0, 172.0], [178.0, 24.0, 43.0]);
    let target = if x < 0.0 { blue } else { red };
    let a = x.abs();
    std::array::from_fn(|k| 255.0 + (target[k] - 255.0) * a)
}

/// A perceptually ordered ramp (viridis' stops) for `x` in [0, 1].
fn sequential(x: f64) -> [f64; 3] {
    const STOPS: [[f64; 3]; 5] = [
        [68.0, 1.0, 84.0],
        [59.0, 82.0, 139.0],
        [33.0, 145.0, 140.0],
        [94.0, 201.0, 98.0],
        [253.0, 231.0, 37.0],
    ];
    let x = x.clamp(0.0, 1.0) * (STOPS.len() - 1) as f64;
    let i = (x.floor() as usize).min(STOPS.len() - 2);
    let f = x - i as f64;
    std::array::from_fn(|k| STOPS[i][k] + (STOPS[i + 1][k] - STOPS[i][k]) * f)
}

fn rgb(c: [f64; 3]) -> [u8; 3] {
    c.map(|v| v.round().clamp(0.0, 255.0) as u8)
}

/// Fills a rectangle.
fn rect(c: &mut Canvas, x0: i64, y0: i64, w: i64, h: i64, colour: [u8; 3]) {
    for y in y0..y0 + h {
        for x in x0..x0 + w {
            c.dot(x, y, colour);
        }
    }
}

/// A vertical colour bar at (x, y), `h` pixels high, for values `lo`..`hi`
/// (top is `hi`), ticks every `step`, labelled with `unit`.
#[allow(clippy::too_many_arguments)]
fn colour_bar(
    c: &mut Canvas,
    x: i64,
    y: i64,
    h: i64,
    (lo, hi): (f64, f64),
    step: f64,
    unit: &str,
    map: impl Fn(f64) -> [f64; 3],
) {
    let black = [0, 0, 0];
    for k in 0..h {
        let v = hi - (hi - lo) * k as f64 / (h - 1) as f64;
        rect(c, x, y + k, 18, 1, rgb(map(v)));
    }
    c.line(
        (x as f64 - 1.0, y as f64 - 1.0),
        (x as f64 + 18.0, y as f64 - 1.0),
        black,
        1,
    );
    c.line(
        (x as f64 - 1.0, (y + h) as f64),
        (x as f64 + 18.0, (y + h) as f64),
        black,
        1,
    );
    c.line(
        (x as f64 - 1.0, y as f64 - 1.0),
        (x as f64 - 1.0, (y + h) as f64),
        black,
        1,
    );
    c.line(
        (x as f64 + 18.0, y as f64 - 1.0),
        (x as f64 + 18.0, (y + h) as f64),
        black,
        1,
    );
    let first = (lo / step).ceil() as i64;
    let last = (hi / step).floor() as i64;
    for k in first..=last {
        let v = k as f64 * step;
        let row = y + ((hi - v) / (hi - lo) * (h - 1) as f64).round() as i64;
        c.line(
            (x as f64 + 18.0, row as f64),
            (x as f64 + 23.0, row as f64),
            black,
            1,
        );
        let label = if step < 1.0 {
            format!("{v:+.1}")
        } else {
            format!("{v:+.0}")
        };
        let label = if lo >= 0.0 || k == 0 {
            label.trim_start_matches(['+', '-']).to_string()
        } else {
            label
        };
        c.text(x + 27, row - 4, &label, black, false);
    }
    c.text(x - 4, y - 18, unit, black, false);
}

/// A scale bar of `metres` at (x, y), `pixel` metres a pixel.
fn scale_bar(c: &mut Canvas, x: i64, y: i64, metres: f64, pixel: f64) {
    let black = [0, 0, 0];
    let len = metres / pixel;
    c.line((x as f64, y as f64), (x as f64 + len, y as f64), black, 2);
    c.line(
        (x as f64, y as f64 - 4.0),
        (x as f64, y as f64 + 4.0),
        black,
        1,
    );
    c.line(
        (x as f64 + len, y as f64 - 4.0),
        (x as f64 + len, y as f64 + 4.0),
        black,
        1,
    );
    c.text(x, y + 7, &format!("{metres:.0} m"), black, false);
}

/// The map: the SPH region seen from above, north up, hillshaded (light
/// from 315° at 45° elevation), the vertical wind at `--agl` colour-mapped
/// (red rising, blue sinking), the section's line dashed.
fn updraft_map(d: &Domain, o: &Options, title: &str, section_deg: f64) -> windsph::Result<Vec<u8>> {
    let c = d.center().unwrap();
    let n = (2.0 * o.half_extent / o.pixel).round() as usize;
    let px = |i: usize| c.x - o.half_extent + (i as f64 + 0.5) * o.pixel;
    let py = |j: usize| c.y + o.half_extent - (j as f64 + 0.5) * o.pixel;
    let mut ground = vec![0.0; n * n];
    let mut points = Vec::with_capacity(n * n);
    for j in 0..n {
        for i in 0..n {
            let g = d.terrain_height(px(i), py(j))?;
            ground[j * n + i] = g;
            points.push(DVec3::new(px(i), py(j), g + o.agl));
        }
    }
    let samples = d.sample_batch(&points)?;
    let w: Vec<f64> = samples.iter().map(|s| s.wind.z as f64).collect();
    let range = o.range.unwrap_or_else(|| {
        let mut a: Vec<f64> = w.iter().map(|v| v.abs()).collect();
        a.sort_by(f64::total_cmp);
        let p99 = a[(0.99 * (a.len() - 1) as f64) as usize];
        ((p99 * 2.0).ceil() / 2.0).max(0.5)
    });
    let light = {
        let (az, alt) = (315f64.to_radians(), 45f64.to_radians());
        DVec3::new(az.sin() * alt.cos(), az.cos() * alt.cos(), alt.sin())
    };
    let (left, top, right, bottom) = (20i64, 46i64, 110i64, 44i64);
    let mut canvas = Canvas::new(n + (left + right) as usize, n + (top + bottom) as usize);
    for j in 0..n {
        for i in 0..n {
            let at = |i: usize, j: usize| ground[j.min(n - 1) * n + i.min(n - 1)];
            let dzdx = (at(i + 1, j) - at(i.saturating_sub(1), j)) / (2.0 * o.pixel);
            let dzdy = (at(i, j.saturating_sub(1)) - at(i, j + 1)) / (2.0 * o.pixel);
            let normal = DVec3::new(-dzdx, -dzdy, 1.0).normalize();
            let shade = normal.dot(light).max(0.0);
            let s = &samples[j * n + i];
            let colour = if s.source == Source::BelowGround {
                [0.0; 3]
            } else {
                diverging(w[j * n + i] / range)
            };
            // Flat ground keeps the colour; slopes toward the light
            // brighten it, slopes away darken it.
            let k = (0.4 + 0.6 * shade / light.z).clamp(0.25, 1.2);
            canvas.dot(left + i as i64, top + j as i64, rgb(colour.map(|v| v * k)));
        }
    }
    // The section's line, dashed.
    let (a, b) = section_ends(d, o, section_deg);
    let to_px = |p: DVec2| {
        (
            left as f64 + (p.x - (c.x - o.half_extent)) / o.pixel,
            top as f64 + ((c.y + o.half_extent) - p.y) / o.pixel,
        )
    };
    let (pa, pb) = (to_px(a), to_px(b));
    for k in 0..40 {
        if k % 2 == 0 {
            let (t0, t1) = (k as f64 / 40.0, (k + 1) as f64 / 40.0);
            let lerp = |t: f64| (pa.0 + (pb.0 - pa.0) * t, pa.1 + (pb.1 - pa.1) * t);
            canvas.line(lerp(t0), lerp(t1), [0, 0, 0], 2);
        }
    }
    let black = [0, 0, 0];
    canvas.text(
        left,
        8,
        &format!("vertical wind {:.0} m above ground", o.agl),
        black,
        false,
    );
    canvas.text(left, 22, title, black, false);
    // North and the wind's direction, top right of the map.
    let (nx, ny) = ((left + n as i64 - 40) as f64, (top + 34) as f64);
    canvas.line((nx, ny), (nx, ny - 24.0), black, 2);
    canvas.text(nx as i64 - 3, ny as i64 + 4, "N", black, false);
    let wind = -bearing(o.from_deg) * 22.0;
    let (wx, wy) = (nx - 50.0, ny - 12.0);
    canvas.line(
        (wx - wind.x / 2.0, wy + wind.y / 2.0),
        (wx + wind.x / 2.0, wy - wind.y / 2.0),
        black,
        2,
    );
    canvas.square((wx + wind.x / 2.0, wy - wind.y / 2.0), 2, black);
    canvas.text(wx as i64 - 16, ny as i64 + 4, "wind", black, false);
    scale_bar(&mut canvas, left, top + n as i64 + 14, 500.0, o.pixel);
    canvas.text(
        left + n as i64 - 190,
        top + n as i64 + 14,
        "dashed: the section",
        black,
        false,
    );
    let step = if range <= 2.0 { 0.5 } else { 1.0 };
    colour_bar(
        &mut canvas,
        left + n as i64 + 24,
        top + 20,
        n as i64 - 40,
        (-range, range),
        step,
        "m/s",
        |v| diverging(v / range),
    );
    Ok(canvas.png())
}

/// The section: wind speed in the vertical plane along the line, terrain
/// dark grey, equal scales, distance along the line from its upwind end.
fn section(d: &Domain, o: &Options, title: &str, deg: f64) -> windsph::Result<Vec<u8>> {
    let (a, b) = section_ends(d, o, deg);
    let length = (b - a).length();
    let n = (length / o.pixel).round() as usize;
    let along = |i: usize| a + (b - a) * ((i as f64 + 0.5) / n as f64);
    let ground: Vec<f64> = (0..n)
        .map(|i| {
            let p = along(i);
            d.terrain_height(p.x, p.y)
        })
        .collect::<windsph::Result<_>>()?;
    let lo = ground.iter().copied().fold(f64::MAX, f64::min) - 10.0;
    let hi = ground.iter().copied().fold(f64::MIN, f64::max) + o.height;
    let rows = ((hi - lo) / o.pixel).round() as usize;
    let z = |j: usize| hi - (j as f64 + 0.5) * o.pixel;
    let mut points = Vec::with_capacity(n * rows);
    for j in 0..rows {
        for i in 0..n {
            let p = along(i);
            points.push(DVec3::new(p.x, p.y, z(j)));
        }
    }
    let samples = d.sample_batch(&points)?;
    let top_speed = samples
        .iter()
        .filter(|s| s.source != Source::BelowGround)
        .map(|s| s.wind.length() as f64)
        .fold(0.0, f64::max)
        .ceil()
        .max(1.0);
    let (left, top, right, bottom) = (64i64, 46i64, 100i64, 44i64);
    let mut canvas = Canvas::new(n + (left + right) as usize, rows + (top + bottom) as usize);
    for j in 0..rows {
        for i in 0..n {
            let s = &samples[j * n + i];
            let colour = if s.source == Source::BelowGround {
                [80.0, 80.0, 80.0]
            } else {
                sequential(s.wind.length() as f64 / top_speed)
            };
            canvas.dot(left + i as i64, top + j as i64, rgb(colour));
        }
    }
    let black = [0, 0, 0];
    // Altitude ticks every 100 m.
    let mut alt = (lo / 100.0).ceil() * 100.0;
    while alt <= hi {
        let row = top as f64 + (hi - alt) / o.pixel;
        canvas.line((left as f64 - 5.0, row), (left as f64 - 1.0, row), black, 1);
        canvas.text(8, row as i64 - 4, &format!("{alt:.0}"), black, false);
        alt += 100.0;
    }
    canvas.text(8, top - 16, "alt m", black, false);
    // Distance ticks every 500 m.
    let mut x = 0.0;
    while x <= length {
        let col = left as f64 + x / o.pixel;
        let row = (top as usize + rows) as f64;
        canvas.line((col, row), (col, row + 4.0), black, 1);
        canvas.text(
            col as i64 - 12,
            row as i64 + 8,
            &format!("{x:.0}"),
            black,
            false,
        );
        x += 500.0;
    }
    canvas.text(
        left + n as i64 / 2 - 140,
        top + rows as i64 + 24,
        &format!(
            "m along {:.0} deg from north, through the centre",
            deg.rem_euclid(360.0)
        ),
        black,
        false,
    );
    canvas.text(left, 8, "wind speed in a vertical section", black, false);
    canvas.text(left, 22, title, black, false);
    let step = if top_speed <= 8.0 { 1.0 } else { 2.0 };
    colour_bar(
        &mut canvas,
        left + n as i64 + 24,
        top + 10,
        rows as i64 - 10,
        (0.0, top_speed),
        step,
        "m/s",
        |v| sequential(v / top_speed),
    );
    Ok(canvas.png())
}

/// The particles (SPH, ring and lid) at world positions, with velocity,
/// speed, density and set, as ASCII VTK PolyData.
fn write_vtp(d: &Domain, dir: &str, k: usize) -> std::io::Result<String> {
    let p = d.particles().expect("terrain is loaded");
    let name = format!("particles_{k:04}.vtp");
    let mut f = std::io::BufWriter::new(std::fs::File::create(format!("{dir}/{name}"))?);
    let n = p.pos.len();
    writeln!(f, r#"<?xml version="1.0"?>"#)?;
    writeln!(
        f,
        r#"<VTKFile type="PolyData" version="0.1" byte_order="LittleEndian">"#
    )?;
    writeln!(f, "<PolyData>")?;
    writeln!(
        f,
        r#"<Piece NumberOfPoints="{n}" NumberOfVerts="{n}" NumberOfLines="0" NumberOfStrips="0" NumberOfPolys="0">"#
    )?;
    writeln!(f, r#"<PointData Scalars="speed" Vectors="velocity">"#)?;
    writeln!(
        f,
        r#"<DataArray type="Float32" Name="velocity" NumberOfComponents="3" format="ascii">"#
    )?;
    for v in p.vel {
        writeln!(f, "{} {} {}", v.x, v.y, v.z)?;
    }
    writeln!(f, "</DataArray>")?;
    writeln!(
        f,
        r#"<DataArray type="Float32" Name="speed" format="ascii">"#
    )?;
    for v in p.vel {
        writeln!(f, "{}", v.length())?;
    }
    writeln!(f, "</DataArray>")?;
    writeln!(
        f,
        r#"<DataArray type="Float32" Name="density" format="ascii">"#
    )?;
    for r in p.density {
        writeln!(f, "{r}")?;
    }
    writeln!(f, "</DataArray>")?;
    writeln!(f, r#"<DataArray type="UInt8" Name="set" format="ascii">"#)?;
    for s in p.set {
        let code = match s {
            Set::Sph => 0,
            Set::Ring => 1,
            Set::Lid => 2,
            Set::Parked => 3,
            Set::Outflow => 4,
        };
        writeln!(f, "{code}")?;
    }
    writeln!(f, "</DataArray>")?;
    writeln!(f, "</PointData>")?;
    writeln!(f, "<Points>")?;
    writeln!(
        f,
        r#"<DataArray type="Float64" NumberOfComponents="3" format="ascii">"#
    )?;
    for i in 0..n {
        let w = p.world(i);
        writeln!(f, "{} {} {}", w.x, w.y, w.z)?;
    }
    writeln!(f, "</DataArray>")?;
    writeln!(f, "</Points>")?;
    writeln!(f, "<Verts>")?;
    writeln!(
        f,
        r#"<DataArray type="Int64" Name="connectivity" format="ascii">"#
    )?;
    for i in 0..n {
        writeln!(f, "{i}")?;
    }
    writeln!(f, "</DataArray>")?;
    writeln!(
        f,
        r#"<DataArray type="Int64" Name="offsets" format="ascii">"#
    )?;
    for i in 1..=n {
        writeln!(f, "{i}")?;
    }
    writeln!(f, "</DataArray>")?;
    writeln!(f, "</Verts>")?;
    writeln!(f, "</Piece>")?;
    writeln!(f, "</PolyData>")?;
    writeln!(f, "</VTKFile>")?;
    f.flush()?;
    Ok(name)
}

/// The collection ParaView opens as a time series.
fn write_pvd(dir: &str, frames: &[(f64, String)]) -> std::io::Result<()> {
    let mut f = std::io::BufWriter::new(std::fs::File::create(format!("{dir}/particles.pvd"))?);
    writeln!(f, r#"<?xml version="1.0"?>"#)?;
    writeln!(
        f,
        r#"<VTKFile type="Collection" version="0.1" byte_order="LittleEndian">"#
    )?;
    writeln!(f, "<Collection>")?;
    for (t, name) in frames {
        writeln!(
            f,
            r#"<DataSet timestep="{t}" group="" part="0" file="{name}"/>"#
        )?;
    }
    writeln!(f, "</Collection>")?;
    writeln!(f, "</VTKFile>")?;
    f.flush()
}
