//! The `pine` reference scene on the bundled real DEM: Pine Mountain, wind
//! 12 m/s from 315° (straight across the ridge), region 1500 m x 1500 m x
//! 300 m at 20 m spacing, centred on the crest at 36.652° N, 84.166° W.

mod common;

use common::*;
use windsph::Config;

#[test]
fn pine_scene_lift_windward_sink_lee() {
    let mut cfg = Config::default();
    cfg.height_m = 300.0;
    // The scene's strongest wind is the crest speed-up of 12 m/s: 15 m/s
    // keeps the Mach number near 0.1 at half the substeps of the default.
    cfg.max_wind_mps = 15.0;
    let (mut d, crest, toward) = pine(cfg);
    let mass = d.stats().total_mass_kg;
    d.step(10.0).unwrap();
    let (w_up, slope_up, w_lee, slope_lee, speed) = check_pine_flow(&d, crest, toward, mass);
    println!(
        "pine after 10 s: windward w {w_up:+.2} m/s (slope {slope_up:.2}), lee w {w_lee:+.2} m/s (slope {slope_lee:.2}), crest speed {speed:.2} m/s, {} SPH particles",
        d.stats().sph_particles
    );
}
