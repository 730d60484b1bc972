//! A saved state taken up by a fresh domain gives, to the bit, what the
//! domain that saved it goes on to compute: for each solver, over a ridge,
//! with a move before the save and another after, saved with 2 threads and
//! taken up with 1. States that do not fit are refused with `Format` and
//! leave the domain as it was.

mod common;

use common::*;
use glam::Vec3;
use windsph::{Config, Domain, ErrorKind, HeightField, Solver};

fn config(solver: Solver, threads: u32) -> Config {
    let mut cfg = Config::default();
    cfg.particle_spacing_m = 20.0;
    cfg.half_extent_x_m = 200.0;
    cfg.half_extent_y_m = 200.0;
    cfg.height_m = 200.0;
    cfg.threads = threads;
    cfg.solver = solver;
    cfg
}

fn fresh(cfg: Config, terrain: HeightField) -> Domain {
    let mut d = Domain::new(cfg).unwrap();
    d.load_heightmap(terrain).unwrap();
    d.set_center(-100.0, 0.0).unwrap();
    d.set_global_wind(Vec3::new(14.0, 6.0, 0.0)).unwrap();
    d
}

#[test]
fn a_restored_state_continues_to_the_bit() {
    for solver in [Solver::Wcsph, Solver::Dfsph] {
        let mut a = fresh(config(solver, 2), ridge_terrain(false));
        for k in 0..200 {
            a.substep(1.0).unwrap();
            if k == 100 {
                a.set_center(-50.0, 20.0).unwrap();
            }
        }
        // A step that leaves time pending, so that the clock's carry is saved.
        a.step(1.0 / 240.0).unwrap();
        let mut saved = Vec::new();
        a.save_state(&mut saved).unwrap();

        // Made as `a` was, not moved, one thread, stepped before taking up.
        let mut b = fresh(config(solver, 1), ridge_terrain(false));
        b.substep(1.0).unwrap();
        b.restore_state(&mut saved.as_slice()).unwrap();
        assert_eq!(state_bits(&a), state_bits(&b), "{solver:?}: at the restore");
        assert_eq!(a.center(), b.center());

        for d in [&mut a, &mut b] {
            for k in 0..100 {
                d.step(1.0 / 60.0).unwrap();
                if k == 50 {
                    d.set_center(0.0, -30.0).unwrap();
                }
            }
        }
        let differing = state_bits(&a)
            .iter()
            .zip(&state_bits(&b))
            .filter(|(x, y)| x != y)
            .count();
        assert_eq!(differing, 0, "{solver:?}: {differing} particles differ");
        let (sa, sb) = (a.stats(), b.stats());
        assert_eq!(sa.sim_time_s.to_bits(), sb.sim_time_s.to_bits());
        assert_eq!(sa.substeps_total, sb.substeps_total);
        assert_eq!(sa.density_mean.to_bits(), sb.density_mean.to_bits());
        assert_eq!(sa.density_min.to_bits(), sb.density_min.to_bits());
    }
}

#[test]
fn a_state_that_does_not_fit_is_refused_and_changes_nothing() {
    let mut a = fresh(config(Solver::Wcsph, 2), ridge_terrain(false));
    for _ in 0..20 {
        a.substep(1.0).unwrap();
    }
    let mut saved = Vec::new();
    a.save_state(&mut saved).unwrap();

    let mut b = fresh(config(Solver::Wcsph, 2), ridge_terrain(false));
    b.substep(1.0).unwrap();
    let before = (state_bits(&b), b.stats().sim_time_s);
    let refused = |b: &mut Domain, bytes: &[u8], why: &str| {
        let e = b.restore_state(&mut &bytes[..]).unwrap_err();
        assert_eq!(e.kind, ErrorKind::Format, "{why}: {e}");
        assert!(e.message.contains(why), "{why}: {e}");
    };
    refused(&mut b, &saved[..saved.len() - 1], "ends early");
    refused(&mut b, b"WSPH", "ends early");
    refused(&mut b, b"NOTSTATE plus some bytes", "WSPHSTAT");
    let mut longer = saved.clone();
    longer.push(0);
    refused(&mut b, &longer, "follow its end");
    // The first particle's set: after the header (8 + 4 + 8 + 8), the clock
    // (8 + 8 + 8 + 4), the wind (12), six places (96), the next substep (8),
    // the iterations (8), the count (8): 188 bytes; then positions and
    // velocities (24 n), the sets (n) and the identities (4 n).
    let n = b.particles().unwrap().pos.len();
    let head = 188;
    let mut bad_set = saved.clone();
    bad_set[head + 24 * n] = 7;
    refused(&mut b, &bad_set, "set is 7");
    let mut nan = saved.clone();
    nan[head..head + 4].copy_from_slice(&f32::NAN.to_le_bytes());
    refused(&mut b, &nan, "non-finite");
    let mut twin = saved.clone();
    let ids = head + 25 * n;
    let first_id: [u8; 4] = twin[ids..ids + 4].try_into().unwrap();
    twin[ids + 4..ids + 8].copy_from_slice(&first_id);
    refused(&mut b, &twin, "repeated");
    assert_eq!(before, (state_bits(&b), b.stats().sim_time_s));

    let mut cfg = config(Solver::Wcsph, 2);
    cfg.height_m = 220.0;
    let mut other = fresh(cfg, ridge_terrain(false));
    refused(&mut other, &saved, "another configuration");
    let shifted = HeightField::from_fn(801, 801, 10.0, -4000.0, -4000.0, |x, _| {
        ridge_height(x) + 1.0
    })
    .unwrap();
    let mut other = fresh(config(Solver::Wcsph, 2), shifted);
    refused(&mut other, &saved, "another terrain");

    let mut bare = Domain::new(config(Solver::Wcsph, 2)).unwrap();
    let e = bare.restore_state(&mut saved.as_slice()).unwrap_err();
    assert_eq!(e.kind, ErrorKind::NoTerrain);
}

/// A move of the centre too short to take effect at once (under half a
/// spacing) is part of the state: the restored domain takes it up with its
/// next substep, as the saved one does, to the bit.
#[test]
fn a_pending_short_move_is_saved_and_taken_up() {
    let mut a = fresh(config(Solver::Wcsph, 2), ridge_terrain(false));
    for _ in 0..20 {
        a.substep(1.0).unwrap();
    }
    let c = a.center().unwrap();
    a.set_center(c.x + 6.0, c.y - 3.0).unwrap();
    assert_eq!(a.center().unwrap(), c, "the move took effect at once");
    let mut saved = Vec::new();
    a.save_state(&mut saved).unwrap();
    let mut b = fresh(config(Solver::Wcsph, 1), ridge_terrain(false));
    b.restore_state(&mut saved.as_slice()).unwrap();
    for d in [&mut a, &mut b] {
        for _ in 0..20 {
            d.substep(1.0).unwrap();
        }
        assert_eq!(d.center().unwrap(), glam::DVec2::new(c.x + 6.0, c.y - 3.0));
    }
    assert!(
        state_bits(&a) == state_bits(&b),
        "the restored domain differs"
    );
}
