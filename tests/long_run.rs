//! The long run: 10⁵ WCSPH substeps on `pine` (some 3300 s of flow, about
//! 3.7 hours on two cores at 135 ms a developed substep). Behind `#[ignore]`:
//!
//! ```text
//! cargo test --release --test long_run -- --ignored --nocapture
//! ```
//!
//! `WINDSPH_LONG_RUN_SUBSTEPS` runs a shorter one (at least 13 000 substeps:
//! the spin-up and three windows).
//!
//! The run is longer than one sitting, so it saves itself at the end of every
//! window to `data/long-run.state` ([`windsph::Domain::save_state`] and the
//! windows so far), committed between sittings, and, started again, goes on
//! from there to the bit (tests/checkpoint.rs). A state saved from other
//! sources or by another compiler is refused rather than continued on other
//! code: delete the file to start over. The file is deleted when the run
//! completes.
//!
//! It holds the mass and the particle count exactly, keeps the mean density
//! from drifting by more than 0.1% of rest once the flow has spun up, and
//! keeps the fastest particle from growing. Figures: docs/robustness.md; the
//! whole series goes to `target/long-run.tsv`.

mod common;

use common::*;
use std::io::Write;
use windsph::{Config, Domain};

const SUBSTEPS: usize = 100_000;
/// Substeps per window of the series.
const WINDOW: usize = 1_000;
/// Windows taken by the spin-up (10⁴ substeps, some 330 s: the 12 m/s wind
/// crosses the 1500 m region more than twice), left out of the trends.
const SPIN_UP: usize = 10;
/// Statistics are read every this many substeps.
const EVERY: usize = 100;

#[derive(Clone, Copy, Default, PartialEq)]
struct Window {
    sim_time: f64,
    mean_density: f64,
    min_density: f64,
    max_density: f64,
    peak_speed: f64,
}

/// Least-squares slope of `y` against its index, and the slope's standard
/// error.
fn slope(y: &[f64]) -> (f64, f64) {
    let n = y.len() as f64;
    let xm = (n - 1.0) / 2.0;
    let ym = y.iter().sum::<f64>() / n;
    let sxx: f64 = (0..y.len()).map(|i| (i as f64 - xm).powi(2)).sum();
    let sxy: f64 = y
        .iter()
        .enumerate()
        .map(|(i, v)| (i as f64 - xm) * (v - ym))
        .sum();
    let b = sxy / sxx;
    let a = ym - b * xm;
    let res: f64 = y
        .iter()
        .enumerate()
        .map(|(i, v)| (v - a - b * i as f64).powi(2))
        .sum();
    (b, (res / (n - 2.0) / sxx).sqrt())
}

impl Window {
    fn fields(&self) -> [f64; 5] {
        [
            self.sim_time,
            self.mean_density,
            self.min_density,
            self.max_density,
            self.peak_speed,
        ]
    }
}

/// Where the run saves itself, and what it saves besides the domain: the
/// fingerprint of the code that wrote it ([`build_print`]), the substeps
/// done, the wall time spent and the windows so far. (The state at the start
/// is the fresh domain's, made again alike.) It is kept in the repository,
/// beside the scene's DEM, so that a fresh checkout goes on where the last
/// sitting stopped.
const STATE: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/data/long-run.state");

struct Progress {
    done: usize,
    wall_s: f64,
    windows: Vec<Window>,
}

/// Fingerprint (FNV-1a) of what decides the substeps' arithmetic: the
/// library's sources (whole-line comments left out), the manifest and lock
/// file, and the compiler. A saved run goes on only on the code that began
/// it; the same sources rebuilt on a fresh checkout go on, as
/// tests/checkpoint.rs shows the continuation exact across processes and
/// thread counts. (The scene's configuration and terrain are checked by
/// [`Domain::restore_state`] itself.)
fn build_print() -> u64 {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut files = Vec::new();
    let mut dirs = vec![root.join("src")];
    while let Some(dir) = dirs.pop() {
        for entry in std::fs::read_dir(&dir).unwrap() {
            let path = entry.unwrap().path();
            if path.is_dir() {
                dirs.push(path);
            } else if path.extension().map_or(false, |e| e == "rs") {
                files.push(path);
            }
        }
    }
    files.sort();
    let mut bytes = std::process::Command::new("rustc")
        .arg("-vV")
        .output()
        .expect("rustc -vV")
        .stdout;
    for f in &files {
        bytes.extend_from_slice(f.strip_prefix(root).unwrap().to_string_lossy().as_bytes());
        let text = std::fs::read_to_string(f).unwrap();
        for line in text.lines().filter(|l| !l.trim_start().starts_with("//")) {
            bytes.extend_from_slice(line.as_bytes());
            bytes.push(b'\n');
        }
    }
    for f in ["build.rs", "Cargo.toml", "Cargo.lock"] {
        bytes.extend_from_slice(&std::fs::read(root.join(f)).unwrap());
    }
    bytes.iter().fold(0xcbf2_9ce4_8422_2325u64, |h, &b| {
        (h ^ b as u64).wrapping_mul(0x0000_0100_0000_01b3)
    })
}

fn save(d: &Domain, p: &Progress, build: u64) {
    let mut out = Vec::new();
    out.extend_from_slice(&build.to_le_bytes());
    out.extend_from_slice(&(p.done as u64).to_le_bytes());
    out.extend_from_slice(&p.wall_s.to_le_bytes());
    out.extend_from_slice(&(p.windows.len() as u64).to_le_bytes());
    for v in p.windows.iter().flat_map(Window::fields) {
        out.extend_from_slice(&v.to_le_bytes());
    }
    d.save_state(&mut out).unwrap();
    let tmp = format!("{STATE}.tmp");
    std::fs::write(&tmp, &out).unwrap();
    std::fs::rename(&tmp, STATE).unwrap();
}

/// The saved progress, with the domain taken up; `None` without a saved run.
fn resume(d: &mut Domain, build: u64) -> Option<Progress> {
    let bytes = std::fs::read(STATE).ok()?;
    let word = |i: usize| u64::from_le_bytes(bytes[8 * i..8 * i + 8].try_into().unwrap());
    assert_eq!(
        word(0),
        build,
        "{STATE} was saved from other sources or by another compiler; delete it to start over"
    );
    let value = |i: usize| f64::from_bits(word(i));
    let windows = word(3) as usize;
    let windows: Vec<Window> = (0..windows)
        .map(|k| {
            let f = |j: usize| value(4 + 5 * k + j);
            Window {
                sim_time: f(0),
                mean_density: f(1),
                min_density: f(2),
                max_density: f(3),
                peak_speed: f(4),
            }
        })
        .collect();
    let header = 8 * (4 + 5 * windows.len());
    d.restore_state(&mut &bytes[header..]).unwrap();
    Some(Progress {
        done: word(1) as usize,
        wall_s: value(2),
        windows,
    })
}

fn write_series(windows: &[Window]) {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/target/long-run.tsv");
    let mut out = std::fs::File::create(path).unwrap();
    writeln!(
        out,
        "substeps\tsim_time_s\tmean_density\tmin_density\tmax_density\tpeak_speed_mps"
    )
    .unwrap();
    for (i, w) in windows.iter().enumerate() {
        writeln!(
            out,
            "{}\t{:.3}\t{:.7}\t{:.7}\t{:.7}\t{:.4}",
            (i + 1) * WINDOW,
            w.sim_time,
            w.mean_density,
            w.min_density,
            w.max_density,
            w.peak_speed
        )
        .unwrap();
    }
}

#[test]
#[ignore = "about 3.7 hours on two cores: cargo test --release --test long_run -- --ignored --nocapture"]
fn pine_holds_mass_density_and_speed_over_100000_substeps() {
    let mut cfg = Config::default();
    cfg.height_m = 300.0;
    cfg.max_wind_mps = 15.0;
    let (mut d, _, _) = pine(cfg);
    let start = d.stats();
    let rest = d.config().rest_density_kgm3;
    let particles =
        start.sph_particles + start.inflow_particles + start.lid_particles + start.pool_particles;
    let substeps = std::env::var("WINDSPH_LONG_RUN_SUBSTEPS")
        .map_or(SUBSTEPS, |s| s.parse().expect("WINDSPH_LONG_RUN_SUBSTEPS"));
    assert!(substeps >= (SPIN_UP + 3) * WINDOW, "{substeps} substeps");
    let build = build_print();
    let mut progress = match resume(&mut d, build) {
        Some(p) => {
            eprintln!(
                "going on from substep {} (t = {:.0} s, {:.0} s wall so far), saved in {STATE}",
                p.done,
                d.stats().sim_time_s,
                p.wall_s
            );
            p
        }
        None => Progress {
            done: 0,
            wall_s: 0.0,
            windows: Vec::with_capacity(substeps / WINDOW),
        },
    };
    assert!(
        progress.done <= substeps,
        "{STATE} is past {substeps} substeps"
    );
    let clock = std::time::Instant::now();
    let wall = |p: &Progress| p.wall_s + clock.elapsed().as_secs_f64();
    let mut w = Window {
        min_density: f64::MAX,
        ..Window::default()
    };
    for k in progress.done + 1..=substeps {
        d.substep(1.0).unwrap();
        if k % EVERY != 0 {
            continue;
        }
        let s = d.stats();
        assert_eq!(s.total_mass_kg, start.total_mass_kg, "mass at substep {k}");
        assert_eq!(
            s.sph_particles + s.inflow_particles + s.lid_particles + s.pool_particles,
            particles,
            "particle count at substep {k}"
        );
        assert!(
            s.density_mean.is_finite() && s.max_speed_mps.is_finite(),
            "non-finite statistics at substep {k}"
        );
        w.mean_density += s.density_mean / (WINDOW / EVERY) as f64;
        w.min_density = w.min_density.min(s.density_min);
        w.max_density = w.max_density.max(s.density_max);
        w.peak_speed = w.peak_speed.max(s.max_speed_mps);
        if k % WINDOW == 0 {
            w.sim_time = s.sim_time_s;
            progress.windows.push(w);
            w = Window {
                min_density: f64::MAX,
                ..Window::default()
            };
            // Written as the run goes, so that a run cut short still leaves
            // its series and can go on.
            write_series(&progress.windows);
            let saved = Progress {
                done: k,
                wall_s: wall(&progress),
                windows: progress.windows.clone(),
            };
            save(&d, &saved, build);
            if k % (10 * WINDOW) == 0 {
                eprintln!(
                    "substep {k}: t = {:.0} s, {:.0} s wall",
                    s.sim_time_s, saved.wall_s
                );
            }
        }
    }
    let _ = std::fs::remove_file(STATE);
    let windows = progress.windows.clone();
    assert!(min_clearance(&d) >= 0.0, "a particle is below the terrain");

    println!("| substeps | sim time (s) | mean density (kg/m³) | density range | fastest (m/s) |");
    println!("|---|---|---|---|---|");
    println!(
        "| 0 | 0 | {:.5} | {:.4}–{:.4} | {:.2} |",
        start.density_mean, start.density_min, start.density_max, start.max_speed_mps
    );
    for (i, w) in windows
        .iter()
        .enumerate()
        .filter(|(i, _)| (i + 1) % 10 == 0)
    {
        println!(
            "| {} | {:.0} | {:.5} | {:.4}–{:.4} | {:.2} |",
            (i + 1) * WINDOW,
            w.sim_time,
            w.mean_density,
            w.min_density,
            w.max_density,
            w.peak_speed
        );
    }

    let settled = &windows[SPIN_UP - 1..];
    let reference = settled[0].mean_density;
    let drift = settled
        .iter()
        .map(|w| (w.mean_density - reference).abs() / rest)
        .fold(0.0, f64::max);
    let from_start = (windows.last().unwrap().mean_density - start.density_mean) / rest;
    let peaks: Vec<f64> = settled.iter().map(|w| w.peak_speed).collect();
    let (b, se) = slope(&peaks);
    let mean_peak = peaks.iter().sum::<f64>() / peaks.len() as f64;
    println!(
        "mean density: largest drift after the spin-up {:.4}% of rest, end against the start {:+.4}%",
        100.0 * drift,
        100.0 * from_start
    );
    println!(
        "fastest particle per window after the spin-up: mean {mean_peak:.2} m/s, trend {:+.4} ± {:.4} m/s over the run ({} windows of {WINDOW} substeps); {:.0} s wall",
        b * (peaks.len() - 1) as f64,
        se * (peaks.len() - 1) as f64,
        peaks.len(),
        wall(&progress)
    );
    assert!(
        drift < 1e-3,
        "the mean density drifted {:.4}%",
        100.0 * drift
    );
    // Growth is a trend the window-to-window scatter cannot explain: a slope
    // three standard errors above zero.
    assert!(
        b < 3.0 * se,
        "the fastest particle grows by {:.3} m/s per window (standard error {se:.3})",
        b
    );
    assert!(mean_peak < 3.0 * 12.0, "fastest particle {mean_peak} m/s");
}
