//! Background stepping ([`windsph::Background`]): a sequence of `simulate`
//! and blocking `fetch_results` gives the state of the same sequence of
//! `step` calls to the bit, and while work is in flight every reader reads
//! the state as it was when `simulate` was called, whole.

mod common;

use common::{ridge_terrain, state_bits};
use windsph::glam::{DVec3, Vec3};
use windsph::{Background, Config, Dim, Domain, ErrorKind, Fields, Flags, Probe, Sample, Stats};

/// What a reader sees: samples over the region (in the fluid, near the
/// ground, in the ring, above the column, outside), the force on a few
/// probes, the statistics and the terrain height.
fn seen(d: &Domain, center: DVec3) -> (Vec<Sample>, Vec<Sample>, windsph::Force, Stats, f64) {
    let mut points = Vec::new();
    for i in -7..=7 {
        for j in -7..=7 {
            for z in [2.0, 30.0, 120.0, 280.0, 900.0] {
                points.push(center + DVec3::new(80.0 * i as f64, 80.0 * j as f64, z));
            }
        }
    }
    let all = d.sample_batch_fields(&points, Fields::ALL).unwrap();
    let wind = d.sample_batch_fields(&points, Fields(0)).unwrap();
    let probes: Vec<Probe> = (0..8)
        .map(|k| Probe {
            position: center + DVec3::new(3.0 * k as f64, 1.5 * k as f64, 160.0),
            area_m2: 1.5,
            drag_coefficient: 0.9,
        })
        .collect();
    let force = d
        .force(&probes, Vec3::new(25.0, 0.0, -1.0), center)
        .unwrap();
    let h = d.terrain_height(center.x + 10.0, center.y - 20.0).unwrap();
    (all, wind, force, d.stats(), h)
}

fn scene(dim: Dim, flags: Flags) -> Config {
    let mut cfg = Config::default();
    cfg.dim = dim;
    cfg.flags = flags;
    cfg.threads = 2;
    if dim == Dim::Two {
        cfg.particle_spacing_m = 10.0;
        cfg.half_extent_x_m = 600.0;
    } else {
        cfg.particle_spacing_m = 25.0;
        cfg.half_extent_x_m = 400.0;
        cfg.half_extent_y_m = 400.0;
    }
    cfg.height_m = 300.0;
    cfg
}

fn start(cfg: &Config) -> Domain {
    let mut d = Domain::new(cfg.clone()).unwrap();
    d.load_heightmap(ridge_terrain(cfg.dim == Dim::Two))
        .unwrap();
    d.set_center(0.0, 0.0).unwrap();
    d.set_global_wind(Vec3::new(15.0, 4.0, 0.0)).unwrap();
    d
}

/// The aircraft's track: 40 m/s along y (a short move each frame, under
/// half a spacing), a jump of 140 m at frame 20 (a long move, recorded in
/// flight) and 21 (idle), the wind turning at frames 12 (recorded) and 15
/// (idle).
fn center_at(k: usize) -> DVec3 {
    let jump = if k >= 21 {
        280.0
    } else if k >= 20 {
        140.0
    } else {
        0.0
    };
    DVec3::new(0.5 * k as f64 + jump, 40.0 * k as f64 / 30.0, 0.0)
}

fn wind_at(k: usize) -> Option<Vec3> {
    (k == 12 || k == 15).then_some(Vec3::new(12.0, -6.0, 0.0))
}

const FRAMES: usize = 32;

/// Frame lengths: 1/30 s, with a long one that takes several substeps.
fn dt_at(k: usize) -> f64 {
    if k == 7 {
        0.25
    } else {
        1.0 / 30.0
    }
}

#[test]
fn simulate_and_fetch_give_the_steps_to_the_bit_and_readers_see_the_state_published() {
    for (dim, flags) in [
        (Dim::Three, Flags::DEFAULT),
        (Dim::Two, Flags(Flags::DEFAULT.0 | Flags::BOUNDARY_LAYER.0)),
    ] {
        let cfg = scene(dim, flags);
        let mut sync = start(&cfg);
        let bg = Background::new(start(&cfg));
        for k in 0..FRAMES {
            let c = center_at(k);
            // The synchronous sequence: the changes, then the step.
            if let Some(w) = wind_at(k) {
                sync.set_global_wind(w).unwrap();
            }
            sync.set_center(c.x, c.y).unwrap();
            sync.step(dt_at(k)).unwrap();

            // Background: odd frames (and the first) change the domain while
            // idle, even frames while the last work is in flight (recorded,
            // applied by this frame's simulate).
            if k % 2 == 1 || k == 0 {
                if let Some(w) = wind_at(k) {
                    bg.set_global_wind(w).unwrap();
                }
                bg.set_center(c.x, c.y).unwrap();
            }
            let before = seen(&bg.read(), c);
            bg.simulate(dt_at(k)).unwrap();
            assert!(bg.in_flight());
            let again = bg.simulate(dt_at(k)).unwrap_err();
            assert_eq!(again.kind, ErrorKind::Busy, "{dim:?} frame {k}: {again}");
            // Readers see the state of the moment simulate was called.
            let during = seen(&bg.read(), c);
            assert!(
                before == during,
                "{dim:?} frame {k}: a reader saw another state while the work was in flight"
            );
            let next = center_at(k + 1);
            if k % 2 == 1 {
                if let Some(w) = wind_at(k + 1) {
                    bg.set_global_wind(w).unwrap();
                }
                bg.set_center(next.x, next.y).unwrap();
            }
            assert!(bg.fetch_results(true).unwrap(), "{dim:?} frame {k}");
            assert!(!bg.fetch_results(true).unwrap(), "nothing left to fetch");
            // The published state is the synchronous one, to the bit.
            let front = bg.read();
            assert!(
                state_bits(&front) == state_bits(&sync),
                "{dim:?} frame {k}: the background state differs from the synchronous one"
            );
            let (a, b) = (seen(&front, c), seen(&sync, c));
            assert!(a.0 == b.0, "{dim:?} frame {k}: samples differ");
            assert!(a.1 == b.1, "{dim:?} frame {k}: winds differ");
            assert_eq!(a.2, b.2, "{dim:?} frame {k}: forces differ");
            assert_eq!(a.3, b.3, "{dim:?} frame {k}: stats differ");
            assert_eq!(a.4, b.4, "{dim:?} frame {k}: heights differ");
        }
        eprintln!(
            "{dim:?}: {} substeps, particle bytes with views {:?}",
            sync.stats().substeps_total,
            bg.particle_heap_bytes()
        );
    }
}

#[test]
fn a_background_domain_dropped_with_work_in_flight_waits_for_it() {
    let bg = Background::new(start(&scene(Dim::Two, Flags::DEFAULT)));
    bg.simulate(0.5).unwrap();
    drop(bg);
}

#[test]
fn simulate_checks_its_argument_and_the_terrain_before_it_starts() {
    let bg = Background::new(Domain::new(Config::default()).unwrap());
    assert_eq!(bg.simulate(0.1).unwrap_err().kind, ErrorKind::NoTerrain);
    let bg = Background::new(start(&scene(Dim::Two, Flags::DEFAULT)));
    for dt in [0.0, -1.0, f64::NAN, f64::INFINITY, 3601.0] {
        let e = bg.simulate(dt).unwrap_err();
        assert_eq!(e.kind, ErrorKind::InvalidArgument, "{dt}");
        assert!(e.message.contains("dt_s"), "{e}");
        assert!(!bg.in_flight());
    }
    // A change recorded while in flight is checked when it is made.
    bg.simulate(0.1).unwrap();
    let e = bg.set_center(f64::NAN, 0.0).unwrap_err();
    assert!(e.message.contains("x is NaN"), "{e}");
    let e = bg.set_global_wind(Vec3::new(0.0, 2000.0, 0.0)).unwrap_err();
    assert!(e.message.contains("wind[1]"), "{e}");
    // Non-blocking fetches until the work is done.
    let mut polls = 0;
    while !bg.fetch_results(false).unwrap() {
        polls += 1;
        std::thread::yield_now();
    }
    eprintln!("{polls} polls");
    assert!(!bg.in_flight());
}
