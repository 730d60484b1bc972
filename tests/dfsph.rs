//! The DFSPH solver behind the same interface: the core properties the
//! weakly compressible solver is held to, on the same scenes (and in
//! tests/determinism.rs, tests/no_alloc.rs: 1 and 2 threads agree to the bit,
//! no allocation in the substep).
//!
//! - still air (3D 10³ in a 200 m box) from a disturbed start settles and
//!   keeps its volume within 0.1% (the compressibility test's bounds);
//! - on `pine` (12 m/s across the ridge) lift windward, sink in the lee,
//!   speed-up over the crest, mass exact and no particle below the terrain;
//! - its substeps are bound by the flow speed: many times the weakly
//!   compressible solver's on the same scene.

mod common;

use common::*;
use windsph::{Config, Domain, Solver};

fn dfsph(mut cfg: Config) -> Config {
    cfg.solver = Solver::Dfsph;
    cfg
}

/// Still air over flat ground: 10³ SPH particles filling a 200 m box.
fn still_block() -> Domain {
    let mut cfg = Config::default();
    cfg.half_extent_x_m = 100.0;
    cfg.half_extent_y_m = 100.0;
    cfg.height_m = 200.0;
    let mut d = Domain::new(dfsph(cfg)).unwrap();
    d.load_heightmap(flat()).unwrap();
    d
}

/// The compressibility test's volume bound and its disturbed start: still
/// air, every SPH particle moved by up to 10% of a spacing at random,
/// settles within 120 s to under 5 cm/s (0.3% of the reference scenes' wind)
/// with every density within 1% of rest (what a Mach-0.1 flow is allowed)
/// and the mean within 0.1%. The disturbed packing rearranges in bursts
/// (the fastest particle at 0.1–0.24 m/s between 20 and 75 s, the mean
/// speed up to 8 cm/s) before it settles; at 80–120 s the fastest falls
/// from 7 to 3 mm/s (at ν = 150 m²/s, WCSPH's α = 0.2; at the default
/// Reynolds number, ν = 37.5 m²/s, it is at 6.3 mm/s after 124 substeps).
#[test]
fn a_disturbed_column_settles() {
    let mut d = still_block();
    let mass = d.stats().total_mass_kg;
    d.perturb(2.0, 11).unwrap();
    let mut t = d.substep(1.0).unwrap();
    let start = d.stats();
    while t < 120.0 {
        t += d.substep(1.0).unwrap();
    }
    let s = d.stats();
    let rho0 = d.config().rest_density_kgm3;
    let change = s.density_mean / rho0 - 1.0;
    println!(
        "DFSPH disturbed 10^3, {t:.1} s in {} substeps: density {:.5}..{:.5} -> {:.5}..{:.5}, max speed {:.4} -> {:.2e} m/s, mean density {:+.4}% of rest",
        s.substeps_total,
        start.density_min,
        start.density_max,
        s.density_min,
        s.density_max,
        start.max_speed_mps,
        s.max_speed_mps,
        100.0 * change,
    );
    assert_eq!(s.total_mass_kg, mass);
    assert!(
        start.density_max - start.density_min > 1e-3,
        "the start is disturbed"
    );
    assert!(
        s.max_speed_mps < 0.05,
        "still moving at {} m/s",
        s.max_speed_mps
    );
    assert!(
        s.density_min > rho0 * 0.99 && s.density_max < rho0 * 1.01,
        "density {}..{}",
        s.density_min,
        s.density_max
    );
    // Mean density is mass over volume: within the solve's tolerance of
    // rest, the fluid keeps its volume.
    assert!(
        change.abs() < 1e-3,
        "mean density {:+.4}% of rest",
        100.0 * change
    );
}

/// The compressibility test: still air on the lattice keeps its volume
/// within 0.1% over 60 s.
#[test]
fn still_air_keeps_its_volume() {
    let mut d = still_block();
    let v0 = bbox_volume(&d);
    let mut t = 0.0;
    while t < 60.0 {
        t += d.substep(1.0).unwrap();
    }
    let change = bbox_volume(&d) / v0 - 1.0;
    println!("DFSPH still air 10^3, 60 s: volume {:+.4}%", 100.0 * change);
    assert!(
        change.abs() < 1e-3,
        "volume changed by {:.4}%",
        100.0 * change
    );
}

#[test]
fn pine_scene_lift_windward_sink_lee() {
    let (mut d, crest, toward) = pine(dfsph(Config::default()));
    let mass = d.stats().total_mass_kg;
    let mut t = 0.0;
    while t < 15.0 {
        t += d.substep(1.0).unwrap();
    }
    let (w_up, slope_up, w_lee, _, speed) = check_pine_flow(&d, crest, toward, mass);
    // Substeps bound by the flow speed (~1.5 U at most here) instead of the
    // sound speed (10 × 30 m/s by default): at least five times longer.
    let dfsph_dt = t / d.stats().substeps_total as f64;
    let (mut w, _, _) = pine(Config::default());
    let wcsph_dt = w.substep(1.0).unwrap();
    println!(
        "DFSPH pine after {t:.1} s: windward w {w_up:+.2} m/s (slope {slope_up:.2}), lee w {w_lee:+.2} m/s, crest speed {speed:.2} m/s; mean substep {dfsph_dt:.3} s (WCSPH {wcsph_dt:.4} s), last solves {:?} iterations",
        d.solver_iterations()
    );
    assert!(
        dfsph_dt > 5.0 * wcsph_dt,
        "substeps {dfsph_dt} s against {wcsph_dt} s"
    );
}
