//! The presets on two 3D scenes: a hemisphere of radius a = 100 m in a wind
//! U = 10 m/s, against the exact potential flow u(z) = U(1 + a³/(2(a+z)³))
//! above its top; and `pine` (the bundled DEM, 12 m/s from 315°), against
//! the `Accurate` preset's own flow, there being no exact one.
//!
//! Each run takes [`Config::preset`] and sets only what the scene needs: its
//! extent and column, `max_wind_mps` (the scene's strongest wind, as a user
//! would), 2 threads, and a candidate's overrides. Rows whose label names an
//! override are candidates measured to choose the presets, not presets.

use std::time::Instant;
use windsph::glam::{DVec3, Vec3};
use windsph::{Config, Domain, Flags, HeightField, Preset, Solver};

const A: f64 = 100.0;
const U: f32 = 10.0;
const PINE_U: f32 = 12.0;
/// The `pine` row the others are compared with.
const REFERENCE: &str = "Accurate";
/// Heights above the hemisphere's top, over a.
const PROFILE: [f64; 8] = [0.1, 0.2, 0.3, 0.5, 0.75, 1.0, 1.5, 2.0];

fn exact(z_over_a: f64) -> f64 {
    1.0 + 0.5 / (1.0 + z_over_a).powi(3)
}

#[derive(Clone, Copy, PartialEq)]
enum Scene {
    Hemisphere,
    Pine,
}

struct Run {
    scene: Scene,
    label: &'static str,
    preset: Preset,
    smoothing: Option<f64>,
    solver: Option<Solver>,
    cfl: Option<f64>,
}

fn runs() -> Vec<Run> {
    let run = |scene, label, preset, smoothing, solver| Run {
        scene,
        label,
        preset,
        smoothing,
        solver,
        cfl: None,
    };
    let courant = |scene, label, preset, solver, cfl| Run {
        cfl: Some(cfl),
        ..run(scene, label, preset, None, solver)
    };
    use Preset::*;
    use Scene::*;
    vec![
        run(Hemisphere, "Fast", Fast, None, None),
        run(Hemisphere, "Fast, h/Δ 2.5", Fast, Some(2.5), None),
        run(Hemisphere, "Fast, DFSPH", Fast, None, Some(Solver::Dfsph)),
        courant(
            Hemisphere,
            "Fast, DFSPH, CFL 0.4",
            Fast,
            Some(Solver::Dfsph),
            0.4,
        ),
        courant(Hemisphere, "Fast, CFL 0.4", Fast, None, 0.4),
        run(Hemisphere, "Balanced", Balanced, None, None),
        courant(Hemisphere, "Balanced, CFL 0.4", Balanced, None, 0.4),
        courant(Hemisphere, "Balanced, CFL 0.5", Balanced, None, 0.5),
        run(Hemisphere, "Balanced, h/Δ 2.5", Balanced, Some(2.5), None),
        run(
            Hemisphere,
            "Balanced, DFSPH",
            Balanced,
            None,
            Some(Solver::Dfsph),
        ),
        courant(
            Hemisphere,
            "Balanced, DFSPH, CFL 0.4",
            Balanced,
            Some(Solver::Dfsph),
            0.4,
        ),
        run(Hemisphere, "Accurate, h/Δ 2", Accurate, Some(2.0), None),
        run(Hemisphere, "Accurate", Accurate, None, None),
        run(Pine, REFERENCE, Accurate, None, None),
        run(Pine, "Accurate, h/Δ 2", Accurate, Some(2.0), None),
        run(Pine, "Fast", Fast, None, None),
        run(Pine, "Fast, DFSPH", Fast, None, Some(Solver::Dfsph)),
        courant(Pine, "Fast, DFSPH, CFL 0.4", Fast, Some(Solver::Dfsph), 0.4),
        courant(Pine, "Fast, CFL 0.4", Fast, None, 0.4),
        run(Pine, "Balanced", Balanced, None, None),
        courant(Pine, "Balanced, CFL 0.4", Balanced, None, 0.4),
        courant(Pine, "Balanced, CFL 0.5", Balanced, None, 0.5),
        run(Pine, "Balanced, DFSPH", Balanced, None, Some(Solver::Dfsph)),
        courant(
            Pine,
            "Balanced, DFSPH, CFL 0.4",
            Balanced,
            Some(Solver::Dfsph),
            0.4,
        ),
    ]
}

fn scene_name(s: Scene) -> &'static str {
    match s {
        Scene::Hemisphere => "hemisphere",
        Scene::Pine => "pine",
    }
}

fn config(r: &Run, threads: u32) -> Config {
    let mut cfg = Config::preset(r.preset);
    if let Some(s) = r.smoothing {
        cfg.smoothing_ratio = s;
    }
    if let Some(s) = r.solver {
        cfg.solver = s;
    }
    if let Some(c) = r.cfl {
        cfg.cfl = c;
    }
    cfg.threads = threads;
    match r.scene {
        Scene::Hemisphere => {
            cfg.half_extent_x_m = 3.0 * A;
            cfg.half_extent_y_m = 3.0 * A;
            cfg.height_m = 5.0 * A;
            cfg.max_wind_mps = U as f64;
            // Potential flow is known for the hemisphere itself.
            cfg.flags = cfg.flags.with(Flags::EXACT_TERRAIN, true);
        }
        Scene::Pine => {
            cfg.half_extent_x_m = 750.0;
            cfg.half_extent_y_m = 750.0;
            cfg.height_m = 300.0;
            // As tests/pine.rs: the crest's speed-up of the 12 m/s wind.
            cfg.max_wind_mps = 15.0;
        }
    }
    cfg
}

/// What one run measured: the mean of each probe over the averaging window,
/// the wall time per simulated second and the particle count.
struct Outcome {
    probes: Vec<f64>,
    crest_se: f64,
    wall_per_sim_s: f64,
    particles: u64,
}

fn simulate(r: &Run, threads: u32) -> Result<Outcome, String> {
    let e = |e: windsph::Error| e.to_string();
    let mut d = Domain::new(config(r, threads)).map_err(e)?;
    // (settle, average) in s, and the probe points.
    let (settle, average, points): (f64, f64, Vec<DVec3>) = match r.scene {
        Scene::Hemisphere => {
            let hf = HeightField::from_fn(1001, 1001, 2.0, -1000.0, -1000.0, |x, y| {
                (A * A - x * x - y * y).max(0.0).sqrt()
            })
            .map_err(e)?;
            d.load_heightmap(hf).map_err(e)?;
            d.set_center(0.0, 0.0).map_err(e)?;
            d.set_global_wind(Vec3::new(U, 0.0, 0.0)).map_err(e)?;
            let pts = PROFILE
                .iter()
                .map(|z| DVec3::new(0.0, 0.0, A + z * A))
                .collect();
            (50.0, 50.0, pts)
        }
        Scene::Pine => {
            d.load_heightmap_file(concat!(
                env!("CARGO_MANIFEST_DIR"),
                "/data/jacksboro_fault_dem.asc"
            ))
            .map_err(e)?;
            let crest = d.geo_to_local(36.652, -84.166, 0.0).map_err(e)?;
            d.set_center(crest.x, crest.y).map_err(e)?;
            let toward = Vec3::new(1.0, -1.0, 0.0).normalize();
            d.set_global_wind(toward * PINE_U).map_err(e)?;
            // tests/pine.rs's probes, 50 m above ground: windward slope,
            // crest, lee slope.
            let mut pts = Vec::new();
            for along in [-250.0, 100.0, 500.0] {
                let x = crest.x + along * toward.x as f64;
                let y = crest.y + along * toward.y as f64;
                let g = d.terrain_height(x, y).map_err(e)?;
                pts.push(DVec3::new(x, y, g + 50.0));
            }
            (10.0, 20.0, pts)
        }
    };
    let mut wall = 0.0;
    let mut t = 0.0;
    let every = 2.0;
    let mut series: Vec<Vec<f64>> = vec![Vec::new(); points.len()];
    while t < settle + average - 1e-9 {
        let t0 = Instant::now();
        d.step(every).map_err(|err| format!("t = {t} s: {err}"))?;
        wall += t0.elapsed().as_secs_f64();
        t += every;
        eprint!(".");
        if t > settle + 1e-9 {
            for (k, (s, p)) in series.iter_mut().zip(&points).enumerate() {
                let w = d.sample(*p).map_err(e)?.wind;
                s.push(match r.scene {
                    Scene::Hemisphere => w.length() as f64 / U as f64,
                    // Over the crest the horizontal speed, on the slopes
                    // the vertical wind, m/s.
                    Scene::Pine if k == 1 => w.truncate().length() as f64,
                    Scene::Pine => w.z as f64,
                });
            }
        }
    }
    let probes: Vec<f64> = series
        .iter()
        .map(|s| s.iter().sum::<f64>() / s.len() as f64)
        .collect();
    // The standard error of the top's (the crest's) mean.
    let first = &series[if r.scene == Scene::Pine { 1 } else { 0 }];
    let st = d.stats();
    Ok(Outcome {
        probes,
        crest_se: crate::block_standard_error(first),
        wall_per_sim_s: wall / t,
        particles: st.sph_particles + st.inflow_particles + st.lid_particles,
    })
}

pub fn run_all(threads: u32, only: Option<&str>) {
    println!(
        "scene\tlabel\tspacing\tsmoothing\tsolver\twall_per_sim_s\tparticles\tcrest_se\tprobes"
    );
    for r in runs() {
        let name = format!("{} {}", scene_name(r.scene), r.label);
        // A trailing '$' asks for the whole name.
        let wanted = |f: &str| match f.strip_suffix('$') {
            Some(whole) => name == whole,
            None => name.contains(f),
        };
        if only.is_some_and(|f| !wanted(f)) {
            continue;
        }
        let cfg = config(&r, threads);
        eprint!("{name:<28} ");
        let t0 = Instant::now();
        let settings = format!(
            "{}\t{}\t{}\t{}\t{}",
            scene_name(r.scene),
            r.label,
            cfg.particle_spacing_m,
            cfg.smoothing_ratio,
            crate::solver_name(cfg.solver)
        );
        match simulate(&r, threads) {
            Ok(o) => {
                let probes: Vec<String> = o.probes.iter().map(|v| format!("{v:.4}")).collect();
                eprintln!(
                    " cost {:.3} s/s, {} particles, probes {} ({:.0} s)",
                    o.wall_per_sim_s,
                    o.particles,
                    probes.join(" "),
                    t0.elapsed().as_secs_f64()
                );
                println!(
                    "{settings}\t{:.5}\t{}\t{:.5}\t{}",
                    o.wall_per_sim_s,
                    o.particles,
                    o.crest_se,
                    probes.join(",")
                );
            }
            Err(err) => {
                eprintln!(" failed: {err}");
                println!("{settings}\tfailed\t0\tfailed\t{err}");
            }
        }
    }
}

/// A row of the presets' results file.
struct Row {
    scene: String,
    label: String,
    spacing: String,
    smoothing: String,
    solver: String,
    cost: Option<f64>,
    particles: u64,
    se: Option<f64>,
    probes: Vec<f64>,
}

fn read_rows(path: &str) -> Vec<Row> {
    crate::tsv_rows(path)
        .into_iter()
        .map(|c| Row {
            scene: c[0].to_string(),
            label: c[1].to_string(),
            spacing: c[2].to_string(),
            smoothing: c[3].to_string(),
            solver: c[4].to_string(),
            cost: c[5].parse().ok(),
            particles: c[6].parse().unwrap_or(0),
            se: c[7].parse().ok(),
            probes: c
                .get(8)
                .map(|p| p.split(',').filter_map(|v| v.parse().ok()).collect())
                .unwrap_or_default(),
        })
        .collect()
}

/// Writes `docs/presets.md` from the results file.
pub fn report(path: &str, machine: &str) {
    let rows = read_rows(path);
    // The cells both tables start with: what the run set, and its cost.
    let settings = |r: &Row| {
        format!(
            "{} | {} m | {} | {} | {} | {}",
            r.label,
            r.spacing,
            r.smoothing,
            r.solver,
            r.particles,
            r.cost.map_or("failed".to_string(), |c| format!("{c:.3}"))
        )
    };
    let mut md = String::new();
    md += "# The presets, measured\n\n";
    md += "`wsph_config_preset` / `Config::preset` on two 3D scenes. Each run takes the \
           preset and sets only what the scene needs: its extent and column, and \
           `max_wind_mps` (the scene's strongest wind, as a user would; it sets WCSPH's \
           sound speed and DFSPH's viscosity). Rows with an override in their label (a \
           smoothing ratio, a solver, a Courant number) are the candidates measured to \
           choose the presets; \
           a label that names a commit is a row measured on that commit's code, not \
           re-run. Cost: wall seconds per simulated second, ";
    md += machine;
    md += ". Made by `cargo run --release --example accuracy -- presets > docs/preset-runs.tsv` \
           and `cargo run --release --example accuracy -- presets-report docs/preset-runs.tsv`.\n\n";
    md += "## Hemisphere\n\n";
    md += "Radius a = 100 m, wind U = 10 m/s, free slip, region half-extent 3a, column 5a, \
           `max_wind_mps` 10. Settles 50 s from the uniform wind, then averages the wind above \
           the top over 50 s (a sample every 2 s). Top error: the speed-up u/U − 1 at 0.1a \
           above the top against the exact 0.376, ± its standard error from five block means. \
           Profile error: RMS of (u − u_exact)/u_exact at z/a = 0.1 … 2 (eight heights), \
           u_exact = U(1 + a³/(2(a+z)³)).\n\n";
    md += "| setting | spacing | h/Δ | solver | particles | cost (s per s) | top error | profile error | u/U at z/a = 0.1, 0.5, 1, 2 |\n";
    md += "|---|---:|---:|---|---:|---:|---:|---:|---|\n";
    for r in rows.iter().filter(|r| r.scene == "hemisphere") {
        let (top, prof, at) = if r.probes.len() == PROFILE.len() {
            let top_exact = exact(PROFILE[0]) - 1.0;
            let top = ((r.probes[0] - 1.0) - top_exact).abs() / top_exact;
            let se = r.se.unwrap_or(0.0) / top_exact;
            let rms = crate::rms_relative(&r.probes, PROFILE.iter().map(|&z| exact(z)));
            (
                format!("{:.1} ± {:.1}%", 100.0 * top, 100.0 * se),
                format!("{:.1}%", 100.0 * rms),
                format!(
                    "{:.3}, {:.3}, {:.3}, {:.3}",
                    r.probes[0], r.probes[3], r.probes[5], r.probes[7]
                ),
            )
        } else {
            ("failed".into(), "failed".into(), "–".into())
        };
        md += &format!("| {} | {top} | {prof} | {at} |\n", settings(r));
    }
    md += &format!(
        "\nExact: u/U = {:.3}, {:.3}, {:.3}, {:.3} at z/a = 0.1, 0.5, 1, 2 (1.5 at the surface).\n\n",
        exact(0.1),
        exact(0.5),
        exact(1.0),
        exact(2.0)
    );
    md += "## pine\n\n";
    md += "The bundled DEM (Pine Mountain), wind 12 m/s from 315°, region 1500 m × 1500 m, \
           column 300 m, `max_wind_mps` 15 (as tests/pine.rs). Settles 10 s from the uniform \
           wind, then averages over 20 s (a sample every 2 s) the wind 50 m above ground at \
           tests/pine.rs's three probes: the vertical wind 250 m upwind of the crest (windward \
           slope), the horizontal speed 100 m downwind (crest) and the vertical wind 500 m \
           downwind (lee slope); the crest speed's ± is its standard error from five block \
           means. There is no exact flow: the difference is against the `Accurate` preset's \
           own figures, RMS over the three probes, as a fraction of the 12 m/s wind.";
    let ses: Vec<f64> = rows
        .iter()
        .filter(|r| r.scene == "pine")
        .filter_map(|r| r.se)
        .collect();
    if let (Some(lo), Some(hi)) = (
        ses.iter().copied().reduce(f64::min),
        ses.iter().copied().reduce(f64::max),
    ) {
        md += &format!(
            " The crest's standard errors, {lo:.2}–{hi:.2} m/s, are {:.0}–{:.0}% of it: \
             smaller differences are noise.",
            100.0 * lo / PINE_U as f64,
            100.0 * hi / PINE_U as f64
        );
    }
    md += "\n\n";
    md += "| setting | spacing | h/Δ | solver | particles | cost (s per s) | windward w | crest speed | lee w | difference from Accurate |\n";
    md += "|---|---:|---:|---|---:|---:|---:|---:|---:|---:|\n";
    let pine: Vec<&Row> = rows.iter().filter(|r| r.scene == "pine").collect();
    let reference = pine
        .iter()
        .find(|r| r.label == REFERENCE && r.probes.len() == 3)
        .map(|r| r.probes.clone());
    for r in &pine {
        let (vals, diff) = if r.probes.len() == 3 {
            let vals = format!(
                "{:+.2} m/s | {:.2} ± {:.2} m/s | {:+.2} m/s",
                r.probes[0],
                r.probes[1],
                r.se.unwrap_or(0.0),
                r.probes[2]
            );
            let diff = reference.as_ref().map_or("–".to_string(), |p| {
                let rms = (r
                    .probes
                    .iter()
                    .zip(p)
                    .map(|(a, b)| ((a - b) / PINE_U as f64).powi(2))
                    .sum::<f64>()
                    / 3.0)
                    .sqrt();
                format!("{:.1}%", 100.0 * rms)
            });
            (vals, diff)
        } else {
            ("failed | – | –".to_string(), "–".to_string())
        };
        md += &format!("| {} | {vals} | {diff} |\n", settings(r));
    }
    md += "\nHow these rows chose the presets, and what they leave to the user, is in \
           the README (\"Presets\") and in `Config::preset`'s documentation.\n";
    let root = env!("CARGO_MANIFEST_DIR");
    std::fs::write(format!("{root}/docs/presets.md"), md).unwrap();
    eprintln!("wrote docs/presets.md");
}
