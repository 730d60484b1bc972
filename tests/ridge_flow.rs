//! Flow over the `ridge2d` scene: after the flow settles, air rises at 50 m
//! above the windward slope, sinks above the lee slope, and the horizontal
//! speed over the crest exceeds the upstream speed; with either solver.

mod common;

use common::*;
use glam::DVec3;
use windsph::Solver;

#[test]
fn ridge_lift_lee_sink_and_crest_speed_up() {
    for solver in [Solver::Wcsph, Solver::Dfsph] {
        flow_over_the_ridge(solver);
    }
}

fn flow_over_the_ridge(solver: Solver) {
    let mut d = ridge2d_with(solver);
    // 60 s: the inflow has crossed the ridge's half-width (300 m) three times.
    d.step(60.0).unwrap();
    let wind = |x: f64, agl: f64| {
        let h = d.terrain_height(x, 0.0).unwrap();
        d.sample(DVec3::new(x, 0.0, h + agl)).unwrap().wind
    };
    // Mean over a few points each, so that one particle's noise does not decide.
    let mean = |xs: &[f64], agl: f64| {
        let s = xs
            .iter()
            .map(|&x| wind(x, agl))
            .fold(glam::Vec3::ZERO, |a, b| a + b);
        s / xs.len() as f32
    };
    let windward = mean(&[-300.0, -250.0, -200.0], 50.0);
    let lee = mean(&[200.0, 250.0, 300.0], 50.0);
    let crest = mean(&[-20.0, 0.0, 20.0], 50.0);
    let upstream = mean(&[-540.0, -520.0, -500.0], 50.0);
    println!(
        "{solver:?}: windward w {:.2}, lee w {:.2}, crest u {:.2}, upstream u {:.2} m/s",
        windward.z, lee.z, crest.x, upstream.x
    );
    assert!(
        windward.z > 0.0,
        "{solver:?}: air rises on the windward slope: w = {}",
        windward.z
    );
    assert!(
        lee.z < 0.0,
        "{solver:?}: air sinks on the lee slope: w = {}",
        lee.z
    );
    assert!(
        crest.x > upstream.x,
        "{solver:?}: speed-up over the crest: {} vs {}",
        crest.x,
        upstream.x
    );
    // The slope is ~0.4 at ±300 m: terrain-following air at 15 m/s would
    // rise at ~6 m/s; the sign test above is the issue's, this one checks
    // that the magnitude is physical, not noise.
    assert!(windward.z > 1.0 && lee.z < -1.0, "{solver:?}");
}
