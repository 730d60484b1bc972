//! The atmospheric boundary layer (`Flags::BOUNDARY_LAYER`): the logarithmic
//! profile kept over flat ground, in 2D and at the 3D presets' spacings, and
//! the larger speed-up near the ground over a low hill that boundary-layer
//! theory predicts.
//!
//! The 2D scenes are at 5 m spacing, wind 10 m/s at the 10 m reference
//! height, z0 = 0.03 m, a 200 m column, WCSPH at a sound speed of 160 m/s.
//! With the boundary layer the viscosity is its eddy viscosity alone: the
//! artificial one would be αcΔ/8 = 20 m²/s here (α = 0.2), seven times the
//! eddy viscosity at 10 m (κu*z = 2.9 m²/s), and flatten the profile
//! (docs/physics.md).

mod common;

use glam::{DVec3, Vec3};
use windsph::{Config, Dim, Domain, Flags, HeightField, Preset};

const WIND: f32 = 10.0;
const Z0: f64 = 0.03;
const Z_REF: f64 = 10.0;

/// The profile the ring carries: `wind` at the reference height.
fn log_law(wind: f64, z: f64) -> f64 {
    wind * ((z + Z0) / Z0).ln() / ((Z_REF + Z0) / Z0).ln()
}

fn config(boundary_layer: bool, half_extent: f64) -> Config {
    let mut cfg = Config::default();
    cfg.dim = Dim::Two;
    cfg.particle_spacing_m = 5.0;
    cfg.half_extent_x_m = half_extent;
    cfg.height_m = 200.0;
    // The profile reaches 15.1 m/s at the column top.
    cfg.max_wind_mps = 16.0;
    cfg.roughness_length_m = Z0;
    cfg.reference_height_m = Z_REF;
    cfg.threads = 1;
    cfg.flags = cfg.flags.with(Flags::BOUNDARY_LAYER, boundary_layer);
    cfg
}

/// A cos² hill of height `h` whose half-height half-width is `l`.
fn hill(h: f64, l: f64) -> HeightField {
    HeightField::from_fn(4001, 2, 1.0, -2000.0, -2000.0, |x, _| {
        let q = x / (2.0 * l);
        if q.abs() < 1.0 {
            h * (std::f64::consts::FRAC_PI_2 * q).cos().powi(2)
        } else {
            0.0
        }
    })
    .unwrap()
}

fn domain(cfg: Config, terrain: HeightField) -> Domain {
    let mut d = Domain::new(cfg).unwrap();
    d.load_heightmap(terrain).unwrap();
    d.set_center(0.0, 0.0).unwrap();
    d.set_global_wind(Vec3::new(WIND, 0.0, 0.0)).unwrap();
    d
}

/// Every (x, height above ground) of `xs` by `heights`.
fn points(xs: &[f64], heights: &[f64]) -> Vec<(f64, f64)> {
    xs.iter()
        .flat_map(|&x| heights.iter().map(move |&z| (x, z)))
        .collect()
}

/// Runs `settle` s, then averages u at each (x, height above ground) of
/// `points` over `average` s, sampled every 2 s; no particle faster than
/// `fastest` at the end.
fn mean_wind(
    d: &mut Domain,
    settle: f64,
    average: f64,
    points: &[(f64, f64)],
    fastest: f64,
) -> Vec<f64> {
    for _ in 0..(settle / 10.0).round() as usize {
        d.step(10.0).unwrap();
    }
    let mut sum = vec![0.0; points.len()];
    let n = (average / 2.0).round() as usize;
    for _ in 0..n {
        d.step(2.0).unwrap();
        for (s, &(x, z)) in sum.iter_mut().zip(points) {
            let ground = d.terrain_height(x, 0.0).unwrap();
            *s += d.sample(DVec3::new(x, 0.0, ground + z)).unwrap().wind.x as f64;
        }
    }
    let st = d.stats();
    println!(
        "fastest {:.2} m/s, densities {:.3}–{:.3} kg/m³",
        st.max_speed_mps, st.density_min, st.density_max
    );
    assert!(st.max_speed_mps.is_finite() && st.max_speed_mps < fastest);
    sum.iter().map(|s| s / n as f64).collect()
}

/// Prints each mean of `mean` at `points` against the log law of `wind`
/// and returns the largest relative error.
fn profile_error(label: &str, wind: f64, points: &[(f64, f64)], mean: &[f64]) -> f64 {
    let mut worst = 0.0f64;
    for (&(x, z), &u) in points.iter().zip(mean) {
        let err = u / log_law(wind, z) - 1.0;
        println!(
            "{label}x {x:5} m, z {z:5} m: {u:.3} m/s, log law {:.3} ({:+.1}%)",
            log_law(wind, z),
            100.0 * err
        );
        worst = worst.max(err.abs());
    }
    worst
}

/// Over flat ground the profile is kept: after ten minutes, the mean over
/// the tenth minute at 10, 30 and 100 m, at three places across the
/// region (upstream, centre, downstream), within 5% of the log law.
#[test]
fn flat_ground_keeps_the_logarithmic_profile() {
    let mut d = domain(config(true, 200.0), hill(0.0, 100.0));
    let points = points(&[-100.0, 0.0, 100.0], &[10.0, 30.0, 100.0]);
    let mean = mean_wind(&mut d, 540.0, 60.0, &points, 3.0 * 16.0);
    let worst = profile_error("", WIND as f64, &points, &mean);
    assert!(worst < 0.05, "worst profile error {:.1}%", 100.0 * worst);
}

/// Over a low hill (30 m high, 100 m half-width at half height, slope up to
/// 0.24) the speed-up at 10 m above the crest, against the wind at 10 m
/// upstream (x = −250 m), comes out larger in the boundary layer than with
/// a free-slip wall and uniform wind: the slow air near the ground gains
/// the same pressure drop's speed, a larger part of its own (Jackson and
/// Hunt 1975). The free-slip run keeps the default viscosity, without
/// which the uniform flow over the hill is unstable. Measured: 50.4%
/// against 25.6% (32.4 and 18.8% when first measured, before the open
/// boundary and the column's top); the test asks for a quarter more than
/// free slip, so that a tie blurred by the flow's unsteadiness does not
/// pass.
#[test]
fn a_low_hill_speeds_up_the_boundary_layer_more_than_free_slip() {
    let points = [(-250.0, 10.0), (0.0, 10.0)];
    let run = |abl: bool| {
        move || {
            let mut d = domain(config(abl, 400.0), hill(30.0, 100.0));
            let m = mean_wind(&mut d, 60.0, 120.0, &points, 3.0 * 16.0);
            m[1] / m[0] - 1.0
        }
    };
    let abl = std::thread::spawn(run(true));
    let free = std::thread::spawn(run(false));
    let (abl, free) = (abl.join().unwrap(), free.join().unwrap());
    println!(
        "speed-up at 10 m: boundary layer {:.1}%, free slip {:.1}%",
        100.0 * abl,
        100.0 * free
    );
    assert!(free > 0.05, "free-slip speed-up {:.1}%", 100.0 * free);
    assert!(
        abl > 1.25 * free,
        "boundary layer {:.1}% against free slip {:.1}%",
        100.0 * abl,
        100.0 * free
    );
}

/// The 3D presets over flat ground, 12 m/s at 10 m: after ten minutes of
/// flow the mean over the tenth minute (sampled every 2 s) at 3, 10, 30,
/// 100, 200 and 280 m (the column is 300 m deep), upstream and at the centre
/// of the region, within 5% of the log law. 5% is a tenth of the speed-up at
/// 10 m that a hill with H/L = 0.3 gives (1.6 H/L, Taylor and Lee): the
/// profile's error stays an order below what it carries over terrain. The
/// region is small (FAST ±150 m, BALANCED ±120 m, 5–6 spacings each side of
/// the centre) so that ten minutes stay cheap; the ring still feeds it over
/// two support radii. Measured: see docs/physics.md, "The boundary layer".
#[test]
fn the_presets_keep_the_logarithmic_profile_in_3d_for_ten_minutes() {
    const WIND_3D: f64 = 12.0;
    let run = |preset: Preset, half: f64| {
        move || {
            let mut cfg = Config::preset(preset);
            cfg.half_extent_x_m = half;
            cfg.half_extent_y_m = half;
            cfg.threads = 1;
            cfg.flags = cfg.flags.with(Flags::BOUNDARY_LAYER, true);
            let mut d = Domain::new(cfg).unwrap();
            d.load_heightmap(common::flat()).unwrap();
            d.set_center(0.0, 0.0).unwrap();
            d.set_global_wind(Vec3::new(WIND_3D as f32, 0.0, 0.0))
                .unwrap();
            let points = points(&[-0.6 * half, 0.0], &[3.0, 10.0, 30.0, 100.0, 200.0, 280.0]);
            // A sanity bound only: three times the profile's wind at the top.
            let fastest = 3.0 * log_law(WIND_3D, 300.0);
            let mean = mean_wind(&mut d, 540.0, 60.0, &points, fastest);
            (points, mean)
        }
    };
    let fast = std::thread::spawn(run(Preset::Fast, 150.0));
    let balanced = std::thread::spawn(run(Preset::Balanced, 120.0));
    let mut worst = (0.0f64, "");
    for (name, r) in [("FAST", fast), ("BALANCED", balanced)] {
        let (points, mean) = r.join().unwrap();
        let err = profile_error(&format!("{name} "), WIND_3D, &points, &mean);
        if err > worst.0 {
            worst = (err, name);
        }
    }
    assert!(
        worst.0 < 0.05,
        "worst profile error {:.1}% ({})",
        100.0 * worst.0,
        worst.1
    );
}
