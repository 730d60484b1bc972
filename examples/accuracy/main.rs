//! Accuracy against cost: potential flow over a 2D semicircular ridge of
//! radius a = 100 m in a wind U = 10 m/s, against the exact inviscid
//! solution u(z) = U(1 + a²/(a+z)²) above the crest, for each setting a
//! user can turn: spacing, smoothing ratio, solver, domain half-extent and
//! each optional physics flag.
//!
//! Each run starts from the uniform wind, runs `SETTLE_S`, then averages the
//! wind above the crest over `AVERAGE_S` (a sample every 2 s). It reports
//! - the crest speed-up error: the speed-up u/U − 1 at 0.1a above the crest
//!   against the exact 0.826, as a fraction of it;
//!   with its standard error from five 10 s block means of that speed (the
//!   flow is unsteady: a difference smaller than about two of these is noise);
//! - the RMS profile error: of (u − u_exact)/u_exact at z/a = 0.1, 0.2, 0.3,
//!   0.5, 0.75, 1, 1.5 and 2;
//! - the cost: wall time per simulated second (this machine, the threads
//!   given) and the particle count.
//!
//! ```text
//! cargo run --release --example accuracy -- run [threads=2] > docs/accuracy-runs.tsv
//! cargo run --release --example accuracy -- report docs/accuracy-runs.tsv
//! ```
//!
//! `sampler-limit` prints what the sampler reads of the exact flows on the
//! particle layout ([`sampler`]).
//!
//! `report` writes `docs/accuracy-vs-cost.md` (the table, the observed order
//! of convergence) and `docs/accuracy-vs-cost.png` (error against cost,
//! log-log, one line per solver over the spacing sweep).

mod plot;
mod presets;
mod sampler;

use std::time::Instant;
use windsph::glam::{DVec3, Vec3};
use windsph::{Config, Dim, Domain, Flags, HeightField, Solver};

const A: f64 = 100.0;
const U: f32 = 10.0;
const SETTLE_S: f64 = 50.0;
const AVERAGE_S: f64 = 50.0;
const PROFILE: [f64; 8] = [0.1, 0.2, 0.3, 0.5, 0.75, 1.0, 1.5, 2.0];

/// Exact potential-flow speed over the crest at z above it, over U.
fn exact(z_over_a: f64) -> f64 {
    1.0 + 1.0 / ((1.0 + z_over_a) * (1.0 + z_over_a))
}

/// Standard error of the mean of `samples` from five block means (the
/// samples of an unsteady flow are correlated; block means much less).
fn block_standard_error(samples: &[f64]) -> f64 {
    let blocks: Vec<f64> = samples
        .chunks(samples.len().div_ceil(5))
        .map(|b| b.iter().sum::<f64>() / b.len() as f64)
        .collect();
    let mean = blocks.iter().sum::<f64>() / blocks.len() as f64;
    let var = blocks.iter().map(|b| (b - mean).powi(2)).sum::<f64>() / (blocks.len() - 1) as f64;
    (var / blocks.len() as f64).sqrt()
}

/// RMS of (u − exact)/exact over paired values.
fn rms_relative(values: &[f64], exact: impl Iterator<Item = f64>) -> f64 {
    let sum: f64 = values
        .iter()
        .zip(exact)
        .map(|(u, e)| ((u - e) / e).powi(2))
        .sum();
    (sum / values.len() as f64).sqrt()
}

/// The cells of a results file's rows after its header line.
fn tsv_rows(path: &str) -> Vec<Vec<String>> {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{path}: {e}"));
    text.lines()
        .skip(1)
        .filter(|l| !l.trim().is_empty())
        .map(|l| l.split('\t').map(str::to_string).collect())
        .collect()
}

/// One setting of the sweep.
#[derive(Clone)]
struct Run {
    /// Which sweep it belongs to, and its value there.
    sweep: &'static str,
    label: String,
    per_a: f64,
    smoothing: f64,
    solver: Solver,
    extent_a: f64,
    flags: Flags,
    /// `max_wind_mps`, which sets WCSPH's sound speed (10 ×).
    max_wind: f64,
}

fn base() -> Run {
    Run {
        sweep: "",
        label: String::new(),
        per_a: 10.0,
        smoothing: 2.0,
        solver: Solver::Wcsph,
        extent_a: 5.0,
        flags: Flags::DEFAULT,
        max_wind: U as f64,
    }
}

fn solver_name(s: Solver) -> &'static str {
    match s {
        Solver::Wcsph => "WCSPH",
        Solver::Dfsph => "DFSPH",
    }
}

fn runs() -> Vec<Run> {
    let mut out = Vec::new();
    for solver in [Solver::Wcsph, Solver::Dfsph] {
        for per_a in [5.0, 7.0, 10.0, 14.0, 20.0] {
            out.push(Run {
                sweep: "spacing",
                label: format!("{} a/{per_a}", solver_name(solver)),
                per_a,
                solver,
                ..base()
            });
        }
    }
    for smoothing in [1.5, 2.5, 3.0] {
        out.push(Run {
            sweep: "smoothing ratio",
            label: format!("h/Δ = {smoothing}"),
            smoothing,
            ..base()
        });
    }
    for extent_a in [2.0, 3.0] {
        out.push(Run {
            sweep: "half-extent",
            label: format!("{extent_a}a"),
            extent_a,
            ..base()
        });
    }
    for (name, flag, on) in [
        ("near density off", Flags::NEAR_DENSITY, false),
        ("wind drive off", Flags::WIND_DRIVE, false),
        ("viscosity off", Flags::VISCOSITY, false),
        // Not potential flow: its error is the profile's, its cost the point.
        ("boundary layer on", Flags::BOUNDARY_LAYER, true),
    ] {
        out.push(Run {
            sweep: "flags",
            label: name.to_string(),
            flags: Flags::DEFAULT.with(flag, on),
            ..base()
        });
    }
    // Gravity needs a sound speed the 1000 m column can stand (the
    // configuration refuses less): max_wind_mps 30, c = 300 m/s.
    out.push(Run {
        sweep: "flags",
        label: "gravity on, max wind 30".to_string(),
        flags: Flags::DEFAULT.with(Flags::GRAVITY, true),
        max_wind: 30.0,
        ..base()
    });
    out.push(Run {
        sweep: "flags",
        label: "max wind 30".to_string(),
        max_wind: 30.0,
        ..base()
    });
    out
}

/// Result of one run.
struct Outcome {
    crest_error: f64,
    crest_se: f64,
    rms_error: f64,
    wall_per_sim_s: f64,
    particles: u64,
    profile: Vec<f64>,
}

fn simulate(r: &Run, threads: u32) -> Result<Outcome, String> {
    let mut cfg = Config::default();
    cfg.dim = Dim::Two;
    cfg.solver = r.solver;
    cfg.particle_spacing_m = A / r.per_a;
    cfg.smoothing_ratio = r.smoothing;
    cfg.half_extent_x_m = r.extent_a * A;
    cfg.height_m = 10.0 * A;
    cfg.max_wind_mps = r.max_wind;
    // Potential flow is known for the semicircle itself, not its envelope.
    cfg.flags = r.flags.with(Flags::EXACT_TERRAIN, true);
    cfg.threads = threads;
    let hf = HeightField::from_fn(8001, 2, 1.0, -4000.0, -1.0, |x, _| {
        (A * A - x * x).max(0.0).sqrt()
    })
    .map_err(|e| e.to_string())?;
    let mut d = Domain::new(cfg).map_err(|e| e.to_string())?;
    d.load_heightmap(hf).map_err(|e| e.to_string())?;
    d.set_center(0.0, 0.0).map_err(|e| e.to_string())?;
    d.set_global_wind(Vec3::new(U, 0.0, 0.0))
        .map_err(|e| e.to_string())?;
    let mut wall = 0.0;
    let mut sums = vec![0.0; PROFILE.len()];
    let mut samples = 0;
    let mut crest_samples = Vec::new();
    let mut t = 0.0;
    let every = 2.0;
    while t < SETTLE_S + AVERAGE_S - 1e-9 {
        let t0 = Instant::now();
        d.step(every).map_err(|e| format!("t = {t} s: {e}"))?;
        wall += t0.elapsed().as_secs_f64();
        t += every;
        if t > SETTLE_S + 1e-9 {
            for (k, (s, &z)) in sums.iter_mut().zip(&PROFILE).enumerate() {
                let w = d
                    .sample(DVec3::new(0.0, 0.0, A + z * A))
                    .map_err(|e| e.to_string())?;
                let speed = w.wind.length() as f64 / U as f64;
                *s += speed;
                if k == 0 {
                    crest_samples.push(speed);
                }
            }
            samples += 1;
        }
    }
    let profile: Vec<f64> = sums.iter().map(|s| s / samples as f64).collect();
    let crest = profile[0] - 1.0;
    let crest_exact = exact(PROFILE[0]) - 1.0;
    let rms = rms_relative(&profile, PROFILE.iter().map(|&z| exact(z)));
    let st = d.stats();
    Ok(Outcome {
        crest_error: (crest - crest_exact).abs() / crest_exact,
        crest_se: block_standard_error(&crest_samples) / crest_exact,
        rms_error: rms,
        wall_per_sim_s: wall / t,
        particles: st.sph_particles + st.inflow_particles + st.lid_particles,
        profile,
    })
}

/// The first seven columns of a results row: what the run set.
fn settings(r: &Run) -> String {
    format!(
        "{}\t{}\t{}\t{}\t{}\t{}\t{}",
        r.sweep,
        r.label,
        solver_name(r.solver),
        r.per_a,
        r.smoothing,
        r.extent_a,
        r.flags.0
    )
}

fn run_all(threads: u32, only: Option<&str>) {
    println!("sweep\tlabel\tsolver\tper_a\tsmoothing\textent_a\tflags\tcrest_error\tcrest_se\trms_error\twall_per_sim_s\tparticles\tprofile");
    for r in runs() {
        if let Some(f) = only {
            if !r.label.contains(f) && !r.sweep.contains(f) {
                continue;
            }
        }
        eprint!("{:<16} {:<18} ", r.sweep, r.label);
        let t0 = Instant::now();
        match simulate(&r, threads) {
            Ok(o) => {
                eprintln!(
                    "crest {:.3} ± {:.3} rms {:.3} cost {:.3} s/s ({:.0} s)",
                    o.crest_error,
                    o.crest_se,
                    o.rms_error,
                    o.wall_per_sim_s,
                    t0.elapsed().as_secs_f64()
                );
                let prof: Vec<String> = o.profile.iter().map(|u| format!("{u:.4}")).collect();
                println!(
                    "{}\t{:.5}\t{:.5}\t{:.5}\t{:.5}\t{}\t{}",
                    settings(&r),
                    o.crest_error,
                    o.crest_se,
                    o.rms_error,
                    o.wall_per_sim_s,
                    o.particles,
                    prof.join(",")
                );
            }
            Err(e) => {
                eprintln!("failed: {e}");
                println!("{}\tfailed\tfailed\tfailed\tfailed\t0\t{e}", settings(&r));
            }
        }
    }
}

/// A row of the results file.
struct Row {
    sweep: String,
    label: String,
    solver: String,
    per_a: f64,
    crest: Option<f64>,
    crest_se: Option<f64>,
    rms: Option<f64>,
    cost: Option<f64>,
    particles: u64,
    profile: String,
}

fn read_rows(path: &str) -> Vec<Row> {
    tsv_rows(path)
        .into_iter()
        .map(|c| Row {
            sweep: c[0].to_string(),
            label: c[1].to_string(),
            solver: c[2].to_string(),
            per_a: c[3].parse().unwrap(),
            crest: c[7].parse().ok(),
            crest_se: c[8].parse().ok(),
            rms: c[9].parse().ok(),
            cost: c[10].parse().ok(),
            particles: c[11].parse().unwrap_or(0),
            profile: c.get(12).cloned().unwrap_or_default(),
        })
        .collect()
}

/// Least-squares slope of log(error) against log(spacing).
fn order(points: &[(f64, f64)]) -> f64 {
    let n = points.len() as f64;
    let (mut sx, mut sy, mut sxx, mut sxy) = (0.0, 0.0, 0.0, 0.0);
    for &(dx, e) in points {
        let (x, y) = (dx.ln(), e.ln());
        sx += x;
        sy += y;
        sxx += x * x;
        sxy += x * y;
    }
    (n * sxy - sx * sy) / (n * sxx - sx * sx)
}

fn report(path: &str, machine: &str) {
    let rows = read_rows(path);
    let pct = |v: Option<f64>| v.map_or("failed".to_string(), |v| format!("{:.1}%", 100.0 * v));
    let mut md = String::new();
    md += "# Accuracy against cost\n\n";
    md += "Potential flow over a 2D semicircular ridge, radius a = 100 m, wind U = 10 m/s, \
           free-slip ground; column 10a, region half-extent 5a unless the row says otherwise. \
           Each run starts from the uniform wind, settles 50 s and averages the wind above the \
           crest over the next 50 s. Crest error: the speed-up u/U − 1 at 0.1a above the crest \
           against the exact 0.826, ± its standard error from five 10 s block means (the flow \
           is unsteady: differences within about two of these are noise). Profile error: RMS of (u − u_exact)/u_exact at \
           z/a = 0.1 … 2 (eight heights). Cost: wall seconds per simulated second, ";
    md += machine;
    md += ". Made by `cargo run --release --example accuracy -- run > docs/accuracy-runs.tsv` and \
           `cargo run --release --example accuracy -- report docs/accuracy-runs.tsv` (the runs of this table are in that file).\n\n";
    md += "Every other setting is the default (a/10, smoothing ratio 2, WCSPH, near density, \
           wind drive and viscosity on, gravity and boundary layer off), except `max_wind_mps`, which is U = 10 m/s \
           (the library's default is 30) unless the row says otherwise: it sets WCSPH's sound \
           speed c = 10 × max_wind_mps, and with it the viscosity αcΔ/8. The boundary layer's row \
           is not potential flow (its wind is the log profile, 10 m/s at 10 m): its errors \
           measure the profile's departure from potential flow, and its cost is the point.\n\n";
    md += "| sweep | setting | particles | cost (s per s) | crest error | profile error | u/U at z/a = 0.1, 0.5, 1, 2 |\n";
    md += "|---|---|---:|---:|---:|---:|---|\n";
    for r in &rows {
        let prof: Vec<&str> = r.profile.split(',').collect();
        let pick = |i: usize| prof.get(i).copied().unwrap_or("–").to_string();
        md += &format!(
            "| {} | {} | {} | {} | {} | {} | {} |\n",
            r.sweep,
            r.label,
            r.particles,
            r.cost.map_or("–".to_string(), |c| format!("{c:.3}")),
            match (r.crest, r.crest_se) {
                (Some(c), Some(se)) => format!("{:.1} ± {:.1}%", 100.0 * c, 100.0 * se),
                _ => "failed".to_string(),
            },
            pct(r.rms),
            if r.crest.is_some() {
                format!("{}, {}, {}, {}", pick(0), pick(3), pick(5), pick(7))
            } else {
                "–".to_string()
            }
        );
    }
    md += "\nExact: u/U = 1.826, 1.444, 1.250, 1.111 at z/a = 0.1, 0.5, 1, 2.\n\n";
    md += "## Convergence over spacing\n\n";
    let mut series = Vec::new();
    for solver in ["WCSPH", "DFSPH"] {
        let pts: Vec<&Row> = rows
            .iter()
            .filter(|r| r.sweep == "spacing" && r.solver == solver && r.rms.is_some())
            .collect();
        if pts.len() < 2 {
            continue;
        }
        let rms: Vec<(f64, f64)> = pts.iter().map(|r| (A / r.per_a, r.rms.unwrap())).collect();
        let crest: Vec<(f64, f64)> = pts
            .iter()
            .map(|r| (A / r.per_a, r.crest.unwrap().max(1e-6)))
            .collect();
        let falls = |v: &[(f64, f64)]| v.windows(2).take_while(|w| w[1].1 < w[0].1).count() + 1;
        md += &format!(
            "- {solver}: observed order (least-squares slope of log error against log spacing) \
             {:.2} for the profile error and {:.2} for the crest error; the profile error falls \
             monotonically over the first {} of {} resolutions, the crest error over {}.\n",
            order(&rms),
            order(&crest),
            falls(&rms),
            rms.len(),
            falls(&crest)
        );
        series.push(plot::Series {
            name: solver.to_string(),
            points: pts
                .iter()
                .map(|r| (r.cost.unwrap(), r.rms.unwrap(), format!("a/{}", r.per_a)))
                .collect(),
        });
    }
    md += "\n![profile error against cost](accuracy-vs-cost.png)\n\n";
    md += "## Each flag per substep, and the presets\n\n";
    md += "The cost column above is per simulated second, so it also moves with the substep \
           each setting allows (viscosity off is no cheaper per second: its noisier flow \
           shortens WCSPH's acceleration-bound substep). What each optional flag costs in one \
           substep, on and off at a fixed substep length, is measured by \
           `cargo run --release --example bench -- flags` on `pine` and tabled in \
           [performance.md](performance.md) (\"Each optional flag, per substep\"). The \
           presets chosen from this study are measured in 3D in [presets.md](presets.md).\n";
    let root = env!("CARGO_MANIFEST_DIR");
    std::fs::write(format!("{root}/docs/accuracy-vs-cost.md"), md).unwrap();
    let png = plot::loglog(
        &series,
        "cost: wall s per simulated s",
        "RMS profile error",
        720,
        480,
    );
    std::fs::write(format!("{root}/docs/accuracy-vs-cost.png"), png).unwrap();
    eprintln!("wrote docs/accuracy-vs-cost.md and docs/accuracy-vs-cost.png");
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let get = |k: &str| {
        args.iter()
            .find_map(|a| a.strip_prefix(&format!("{k}=")).map(str::to_string))
    };
    match args.first().map(String::as_str) {
        Some("run") => {
            let threads = get("threads").map_or(2, |t| t.parse().expect("threads"));
            run_all(threads, get("only").as_deref());
        }
        Some("presets") => {
            let threads = get("threads").map_or(2, |t| t.parse().expect("threads"));
            presets::run_all(threads, get("only").as_deref());
        }
        Some("presets-report") => {
            let path = args.get(1).expect("presets-report needs the results file");
            let machine = get("machine").unwrap_or_else(|| "2 threads".to_string());
            presets::report(path, &machine);
        }
        Some("sampler-limit") => sampler::limit(),
        Some("report") => {
            let path = args.get(1).expect("report needs the results file");
            let machine = get("machine").unwrap_or_else(|| "2 threads".to_string());
            report(path, &machine);
        }
        _ => {
            eprintln!("usage: accuracy run|presets [threads=N] [only=TEXT] > runs.tsv | accuracy report|presets-report runs.tsv [machine=TEXT] | accuracy sampler-limit");
            std::process::exit(2);
        }
    }
}
