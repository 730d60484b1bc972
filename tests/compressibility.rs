//! The thesis's compressibility test (ch. 4), made strict: still air on flat
//! ground, 2D 10², 20², 30², 40² and 3D 10³, 20³ SPH particles filling a
//! 200 m box. The volume changes by less than 0.1% between frame 2000 and
//! frame 8000 (2D), and between the start and frame 1400 (3D, over the whole
//! run, as the thesis measured it); the settled volumes of different
//! resolutions differ by less than 0.5%.
//! Thesis: the fluid expands for ~2000 frames, by a resolution-dependent
//! amount in 2D; +0.31% over 1400 frames in 3D.

mod common;

use common::*;
use windsph::Dim;

/// Volumes at the two frames (substeps).
fn run(dim: Dim, n: usize, settle: usize, end: usize) -> (f64, f64, f64) {
    let mut d = still(dim, n);
    let v0 = bbox_volume(&d);
    for _ in 0..settle {
        d.substep(1.0).unwrap();
    }
    let v_settled = bbox_volume(&d);
    for _ in settle..end {
        d.substep(1.0).unwrap();
    }
    (v0, v_settled, bbox_volume(&d))
}

fn check(dim: Dim, sizes: &[usize], settle: usize, end: usize) {
    let mut settled = Vec::new();
    for &n in sizes {
        let (v0, v1, v2) = run(dim, n, settle, end);
        let change = (v2 - v1) / v1;
        println!(
            "{dim:?} {n}^d: initial {v0:.1}, frame {settle} {v1:.1} ({:+.4}%), frame {end} {v2:.1} ({:+.4}% since frame {settle})",
            100.0 * (v1 - v0) / v0,
            100.0 * change
        );
        assert!(
            change.abs() < 1e-3,
            "{dim:?} {n}: volume changed by {:.4}% after settling",
            100.0 * change
        );
        settled.push(v2);
    }
    let (lo, hi) = settled
        .iter()
        .fold((f64::MAX, f64::MIN), |(a, b), &v| (a.min(v), b.max(v)));
    println!(
        "{dim:?}: settled volumes differ by {:.4}% between resolutions",
        100.0 * (hi - lo) / lo
    );
    assert!(
        (hi - lo) / lo < 5e-3,
        "{dim:?}: settled volumes differ by {:.4}%",
        100.0 * (hi - lo) / lo
    );
}

#[test]
fn still_air_2d_keeps_its_volume_at_every_resolution() {
    check(Dim::Two, &[10, 20, 30, 40], 2000, 8000);
}

#[test]
fn still_air_3d_keeps_its_volume_at_every_resolution() {
    check(Dim::Three, &[10, 20], 0, 1400);
}

/// From a disturbed start (every SPH particle moved by up to 10% of a
/// spacing at random) the fluid settles: after 2000 substeps the fastest
/// particle moves slower than 5 cm/s — 0.3% of the 15 m/s wind of the
/// reference scenes, so the residue is negligible against any flow — and
/// every density is within 0.1% of rest, ten times tighter than the ±1%
/// a Mach-0.1 flow is allowed.
#[test]
fn a_disturbed_column_settles() {
    for (dim, n) in [(Dim::Two, 20), (Dim::Three, 10)] {
        let mut d = still(dim, n);
        let dx = d.config().particle_spacing_m;
        d.perturb(0.1 * dx, 11).unwrap();
        d.substep(1.0).unwrap();
        let start = d.stats();
        for _ in 0..2000 {
            d.substep(1.0).unwrap();
        }
        let s = d.stats();
        println!(
            "{dim:?} {n}: density {:.5}..{:.5} → {:.5}..{:.5}, max speed {:.4} → {:.4} m/s",
            start.density_min,
            start.density_max,
            s.density_min,
            s.density_max,
            start.max_speed_mps,
            s.max_speed_mps
        );
        assert!(
            start.density_max - start.density_min > 1e-3,
            "the start is disturbed"
        );
        assert!(
            s.max_speed_mps < 0.05,
            "{dim:?}: still moving at {} m/s",
            s.max_speed_mps
        );
        let rho0 = d.config().rest_density_kgm3;
        assert!(
            (s.density_min - rho0).abs() < 1e-3 * rho0
                && (s.density_max - rho0).abs() < 1e-3 * rho0
        );
    }
}
