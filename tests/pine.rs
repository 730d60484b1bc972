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
    let u = 12.0f32;
    let mass = d.stats().total_mass_kg;
    d.step(10.0).unwrap();
    let s = d.stats();
    assert_eq!(s.total_mass_kg, mass);
    assert!(
        s.max_speed_mps < 3.0 * u as f64,
        "max speed {}",
        s.max_speed_mps
    );

    // Vertical wind 50 m above ground, along the line across the ridge.
    let at = |along_wind: f64| pine_wind(&d, crest, toward, along_wind);
    // The windward slope rises by about 0.36 toward the crest: air that
    // follows it rises at U·slope at the surface; 50 m up, with the decay of
    // a ridge some 500 m wide, at least half of that.
    let (w_up, slope_up) = at(-250.0);
    assert!(slope_up > 0.2, "windward slope {slope_up}");
    assert!(
        w_up.z as f64 > 0.5 * u as f64 * slope_up,
        "windward w = {} m/s, slope {slope_up:.2}",
        w_up.z
    );
    // Down the lee slope the air sinks.
    let (w_lee, slope_lee) = at(500.0);
    assert!(slope_lee < -0.1, "lee slope {slope_lee}");
    assert!(w_lee.z < 0.0, "lee w = {} m/s", w_lee.z);
    // Over the crest the wind speeds up.
    let (w_top, _) = at(100.0);
    let speed = w_top.truncate().length();
    assert!(speed > u, "crest speed {speed} m/s");
    println!(
        "pine after 10 s: windward w {:+.2} m/s (slope {slope_up:.2}), lee w {:+.2} m/s (slope {slope_lee:.2}), crest speed {speed:.2} m/s, {} SPH particles",
        w_up.z, w_lee.z, s.sph_particles
    );
}
