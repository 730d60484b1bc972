//! The Rust API under attack (proptest): random sequences of calls with
//! random arguments (NaN, ±inf, 0, negative and huge values, empty and
//! oversized inputs) on a small domain. Whatever the sequence, no call
//! panics, every error carries a message, whatever a successful call
//! returns is finite, no step goes `Unstable` on inputs the library
//! accepted, and the particle count and mass never change. The C side's
//! counterpart is `examples_c/fuzz_test.c`. This test found that a grid
//! cell of 1e-300 m overflowed the collision sweep's cell index.

use proptest::prelude::*;
use windsph::glam::{DVec3, Vec3};
use windsph::{Config, Domain, ErrorKind, HeightField, Probe, Solver};

/// A value from the edges and from the ordinary range.
fn value() -> impl Strategy<Value = f64> {
    let edge = prop_oneof![
        Just(f64::NAN),
        Just(f64::INFINITY),
        Just(f64::NEG_INFINITY),
        Just(0.0),
        Just(-0.0),
        Just(-1.0),
        Just(1e-300),
        Just(1e300),
        Just(-1e9),
        Just(1e9),
    ];
    prop_oneof![1 => edge, 3 => -300.0..300.0f64]
}

#[derive(Clone, Debug)]
enum Call {
    Heightmap {
        cols: usize,
        rows: usize,
        cell: f64,
        origin: (f64, f64),
        hole: bool,
    },
    Center(f64, f64),
    Wind(f64, f64, f64),
    Step(f64),
    Substep(f64),
    Sample(f64, f64, f64),
    Batch(Vec<(f64, f64, f64)>),
    Force {
        area: f64,
        velocity: f64,
        reference: f64,
    },
    Perturb(f64, u64),
    GeoOrigin(f64, f64),
    GeoToLocal(f64, f64, f64),
    LocalToGeo(f64, f64),
    TerrainHeight(f64, f64),
}

fn call() -> impl Strategy<Value = Call> {
    let step = prop_oneof![
        Just(f64::NAN),
        Just(-1.0),
        Just(0.0),
        Just(1e-9),
        Just(4000.0),
        Just(1.0 / 60.0),
        Just(0.1),
    ];
    prop_oneof![
        (
            prop_oneof![1 => Just(0usize), 1 => Just(1), 1 => Just(2), 4 => Just(40)],
            prop_oneof![1 => Just(0usize), 1 => Just(1), 1 => Just(2), 4 => Just(40)],
            prop_oneof![3 => Just(20.0), 1 => value()],
            (value(), value()),
            any::<bool>()
        )
            .prop_map(|(cols, rows, cell, (x, y), hole)| Call::Heightmap {
                cols,
                rows,
                cell,
                origin: (x.clamp(-1e300, -400.0), y.clamp(-1e300, -400.0)),
                hole,
            }),
        (value(), value()).prop_map(|(x, y)| Call::Center(x, y)),
        (value(), value(), value()).prop_map(|(x, y, z)| Call::Wind(x, y, z / 10.0)),
        step.clone().prop_map(Call::Step),
        step.prop_map(Call::Substep),
        (value(), value(), value()).prop_map(|(x, y, z)| Call::Sample(x, y, z)),
        prop::collection::vec((value(), value(), value()), 0..20).prop_map(Call::Batch),
        (value(), value(), value()).prop_map(|(area, velocity, reference)| Call::Force {
            area,
            velocity,
            reference
        }),
        (value(), any::<u64>()).prop_map(|(a, s)| Call::Perturb(a, s)),
        (value(), value()).prop_map(|(a, b)| Call::GeoOrigin(a / 3.0, b)),
        (value(), value(), value()).prop_map(|(a, b, c)| Call::GeoToLocal(a / 3.0, b, c)),
        (value(), value()).prop_map(|(x, y)| Call::LocalToGeo(x, y)),
        (value(), value()).prop_map(|(x, y)| Call::TerrainHeight(x, y)),
    ]
}

/// Runs the calls; returns the first broken contract.
fn run(solver: Solver, calls: &[Call]) -> Result<(), String> {
    let mut cfg = Config::default();
    cfg.solver = solver;
    cfg.particle_spacing_m = 50.0;
    cfg.half_extent_x_m = 200.0;
    cfg.half_extent_y_m = 100.0;
    cfg.height_m = 200.0;
    cfg.max_substeps = 8;
    let mut d = Domain::new(cfg).map_err(|e| e.message)?;
    // A valid start, so that most calls meet a domain that runs.
    let start = HeightField::from_fn(40, 40, 20.0, -400.0, -400.0, |x, _| {
        (100.0 * (x / 150.0).sin()).abs()
    })
    .map_err(|e| e.message)?;
    d.load_heightmap(start).map_err(|e| e.message)?;
    d.set_global_wind(Vec3::new(12.0, 3.0, 0.0))
        .map_err(|e| e.message)?;
    let mut counts: Option<(u64, f64)> = None;
    for (k, c) in calls.iter().enumerate() {
        let at = |what: &str| format!("call {k} ({c:?}): {what}");
        let result: Result<(), windsph::Error> = match c.clone() {
            Call::Heightmap {
                cols,
                rows,
                cell,
                origin,
                hole,
            } => {
                let mut heights: Vec<f32> = (0..cols * rows)
                    .map(|i| (100.0 * ((i % cols.max(1)) as f32 / 7.5).sin()).abs())
                    .collect();
                if hole && !heights.is_empty() {
                    heights[0] = f32::NAN;
                }
                HeightField::new(heights, cols, rows, cell, cell, origin.0, origin.1)
                    .and_then(|t| d.load_heightmap(t))
                    .map(|()| counts = None)
            }
            Call::Center(x, y) => d.set_center(x, y),
            Call::Wind(x, y, z) => d.set_global_wind(Vec3::new(x as f32, y as f32, z as f32)),
            Call::Step(dt) => d.step(dt),
            Call::Substep(dt) => d.substep(dt).map(|_| ()),
            Call::Sample(x, y, z) => d.sample(DVec3::new(x, y, z)).map(|s| {
                if !(s.wind.is_finite() && s.density.is_finite()) {
                    panic!("{}", at(&format!("a non-finite sample {s:?}")));
                }
            }),
            Call::Batch(points) => {
                let points: Vec<DVec3> = points
                    .iter()
                    .map(|&(x, y, z)| DVec3::new(x, y, z))
                    .collect();
                d.sample_batch(&points).map(|samples| {
                    assert_eq!(samples.len(), points.len(), "{}", at("batch length"));
                    for s in samples {
                        if !(s.wind.is_finite() && s.density.is_finite()) {
                            panic!("{}", at(&format!("a non-finite batch sample {s:?}")));
                        }
                    }
                })
            }
            Call::Force {
                area,
                velocity,
                reference,
            } => {
                let probes = [
                    Probe {
                        position: DVec3::new(0.0, 0.0, 120.0),
                        area_m2: area as f32,
                        drag_coefficient: 1.0,
                    },
                    Probe {
                        position: DVec3::new(0.0, 8.0, 120.0),
                        area_m2: 2.0,
                        drag_coefficient: 0.5,
                    },
                ];
                d.force(
                    &probes,
                    Vec3::new(velocity as f32, 0.0, 0.0),
                    DVec3::new(0.0, reference, 120.0),
                )
                .map(|f| {
                    if !(f.force.is_finite() && f.moment.is_finite() && f.mean_wind.is_finite()) {
                        panic!("{}", at(&format!("a non-finite force {f:?}")));
                    }
                })
            }
            Call::Perturb(a, seed) => d.perturb(a, seed),
            Call::GeoOrigin(lat, lon) => d.set_geo_origin(lat, lon),
            Call::GeoToLocal(lat, lon, alt) => d.geo_to_local(lat, lon, alt).map(|p| {
                if !p.is_finite() {
                    panic!("{}", at(&format!("a non-finite local point {p:?}")));
                }
            }),
            Call::LocalToGeo(x, y) => d.local_to_geo(x, y).map(|(a, b)| {
                if !(a.is_finite() && b.is_finite()) {
                    panic!("{}", at(&format!("a non-finite geodetic point {a}, {b}")));
                }
            }),
            Call::TerrainHeight(x, y) => d.terrain_height(x, y).map(|z| {
                if !z.is_finite() {
                    panic!("{}", at(&format!("a non-finite terrain height {z}")));
                }
            }),
        };
        if let Err(e) = result {
            if e.message.is_empty() {
                return Err(at(&format!("a {:?} error without a message", e.kind)));
            }
            if e.kind == ErrorKind::Unstable {
                return Err(at(&format!("a step went unstable: {}", e.message)));
            }
        }
        let s = d.stats();
        if !(s.density_mean.is_finite()
            && s.max_speed_mps.is_finite()
            && s.total_mass_kg.is_finite())
        {
            return Err(at(&format!("non-finite statistics {s:?}")));
        }
        let now = (
            s.sph_particles + s.inflow_particles + s.lid_particles + s.pool_particles,
            s.total_mass_kg,
        );
        match counts {
            Some(before) if before != now => {
                return Err(at(&format!("particles and mass {before:?} became {now:?}")));
            }
            _ => counts = Some(now),
        }
    }
    Ok(())
}

proptest! {
    // A fixed seed, so that a run is repeatable (change it to explore);
    // api_fuzz.proptest-regressions replays the failures found so far.
    #![proptest_config(ProptestConfig {
        cases: 500,
        rng_seed: proptest::test_runner::RngSeed::Fixed(0x5eed_0fa1_c0de),
        ..ProptestConfig::default()
    })]

    #[test]
    fn random_calls_keep_the_contract_wcsph(calls in prop::collection::vec(call(), 1..60)) {
        prop_assert_eq!(run(Solver::Wcsph, &calls), Ok(()));
    }

    #[test]
    fn random_calls_keep_the_contract_dfsph(calls in prop::collection::vec(call(), 1..40)) {
        prop_assert_eq!(run(Solver::Dfsph, &calls), Ok(()));
    }
}
