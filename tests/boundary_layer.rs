//! The atmospheric boundary layer (`Flags::BOUNDARY_LAYER`): the logarithmic
//! profile kept over flat ground, and the larger speed-up near the ground
//! over a low hill that boundary-layer theory predicts.
//!
//! Both scenes are 2D at 5 m spacing, wind 10 m/s at the 10 m reference
//! height, z0 = 0.03 m, a 200 m column, WCSPH at a sound speed of 160 m/s.
//! The artificial viscosity is off with the boundary layer: at this spacing
//! it is αcΔ/8 = 20 m²/s (α = 0.2), seven times the eddy viscosity at 10 m
//! (κu*z = 2.9 m²/s), and flattens the profile (docs/physics.md).

use glam::{DVec3, Vec3};
use windsph::{Config, Dim, Domain, Flags, HeightField};

const WIND: f32 = 10.0;
const Z0: f64 = 0.03;
const Z_REF: f64 = 10.0;

/// The profile the ring carries: the global wind at the reference height.
fn log_law(z: f64) -> f64 {
    WIND as f64 * ((z + Z0) / Z0).ln() / ((Z_REF + Z0) / Z0).ln()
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
    if boundary_layer {
        cfg.flags = cfg.flags.with(Flags::VISCOSITY, false);
    }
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

/// Runs `settle` s, then averages u at each (x, height above ground) of
/// `points` over `average` s, sampled every 2 s.
fn mean_wind(d: &mut Domain, settle: f64, average: f64, points: &[(f64, f64)]) -> Vec<f64> {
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
    assert!(st.max_speed_mps.is_finite() && st.max_speed_mps < 3.0 * 16.0);
    sum.iter().map(|s| s / n as f64).collect()
}

/// Over flat ground the profile is kept: after ten minutes, the mean over
/// the tenth minute at 10, 30 and 100 m, at three places across the
/// region (upstream, centre, downstream), within 5% of the log law.
#[test]
fn flat_ground_keeps_the_logarithmic_profile() {
    let mut d = domain(config(true, 200.0), hill(0.0, 100.0));
    let heights = [10.0, 30.0, 100.0];
    let xs = [-100.0, 0.0, 100.0];
    let points: Vec<(f64, f64)> = xs
        .iter()
        .flat_map(|&x| heights.iter().map(move |&z| (x, z)))
        .collect();
    let mean = mean_wind(&mut d, 540.0, 60.0, &points);
    let mut worst = 0.0f64;
    for (&(x, z), &u) in points.iter().zip(&mean) {
        let err = u / log_law(z) - 1.0;
        println!(
            "x {x:5} m, z {z:5} m: {u:.3} m/s, log law {:.3} ({:+.1}%)",
            log_law(z),
            100.0 * err
        );
        worst = worst.max(err.abs());
    }
    assert!(worst < 0.05, "worst profile error {:.1}%", 100.0 * worst);
}

/// Over a low hill (30 m high, 100 m half-width at half height, slope up to
/// 0.24) the speed-up at 10 m above the crest, against the wind at 10 m
/// upstream (x = −250 m), comes out larger in the boundary layer than with
/// a free-slip wall and uniform wind: the slow air near the ground gains
/// the same pressure drop's speed, a larger part of its own (Jackson and
/// Hunt 1975). The free-slip run keeps the default viscosity, without
/// which the uniform flow over the hill is unstable. Measured: 32.4%
/// against 18.8%; the test asks for a quarter more than free slip, so that
/// a tie blurred by the flow's unsteadiness does not pass.
#[test]
fn a_low_hill_speeds_up_the_boundary_layer_more_than_free_slip() {
    let points = [(-250.0, 10.0), (0.0, 10.0)];
    let run = |abl: bool| {
        move || {
            let mut d = domain(config(abl, 400.0), hill(30.0, 100.0));
            let m = mean_wind(&mut d, 60.0, 120.0, &points);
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
