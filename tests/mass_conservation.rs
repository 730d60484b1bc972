//! Particle count and mass of the SPH, ring and lid sets and of the pool are
//! exactly constant while the wind blows from any direction and while the
//! domain moves; every particle id is present exactly once; the pool is
//! drawn on and refilled as the ring's columns pass over the hills; with the
//! wind steady the SPH set's count varies by no more than 2% and the layers
//! one plane of columns entering and one leaving can differ by; while the
//! domain moves over the hills it stays within 2% of what the region's
//! columns hold (each its depth to the top, in lattice layers); with either
//! solver, and with the boundary layer, whose ring layers move at their own
//! speeds.

mod common;

use common::*;
use glam::Vec3;
use windsph::{Config, Domain, Flags, HeightField, Set, Solver, Stats};

/// Rolling terrain, so that heights above ground matter when particles wrap.
fn hills() -> HeightField {
    HeightField::from_fn(401, 401, 10.0, -2000.0, -2000.0, |x, y| {
        30.0 * (x / 170.0).sin() * (y / 230.0).cos() + 20.0
    })
    .unwrap()
}

fn small_domain(solver: Solver, boundary_layer: bool) -> Domain {
    let mut cfg = Config::default();
    cfg.solver = solver;
    if boundary_layer {
        // As docs/physics.md advises: the artificial viscosity would flatten
        // the profile, and the SPH layers would outrun the ring's.
        cfg.flags = cfg.flags.with(Flags::BOUNDARY_LAYER, true);
        cfg.flags = cfg.flags.with(Flags::VISCOSITY, false);
    }
    cfg.particle_spacing_m = 10.0;
    cfg.half_extent_x_m = 50.0;
    cfg.half_extent_y_m = 50.0;
    cfg.height_m = 100.0;
    cfg.max_wind_mps = 15.0;
    let mut d = Domain::new(cfg).unwrap();
    d.load_heightmap(hills()).unwrap();
    d
}

/// What the region's lattice columns hold: in the flow, each its depth D from
/// the fluid's ground to the top in spacings (the SPH set fills the region up
/// to the top); as the ring lays them, each the layers below its top,
/// (k + ½)Δ < D. And how many columns the region has.
fn region_layers(d: &Domain) -> (f64, f64, usize) {
    let region = d.region();
    let c = d.center().unwrap();
    let ground = d.fluid_ground().unwrap();
    let dx = region.dx as f64;
    let (mut flow, mut laid, mut columns) = (0.0f64, 0.0f64, 0usize);
    for xy in region.column_centres() {
        if !region.inside(xy) {
            continue;
        }
        let (x, y) = (c.x + xy.x as f64, c.y + xy.y as f64);
        let depth = d.column_top_at(x, y).unwrap() - ground.height(x, y);
        flow += depth / dx;
        laid += (depth / dx - 0.5).ceil().max(0.0);
        columns += 1;
    }
    (flow, laid, columns)
}

fn moving_count(s: &Stats) -> u64 {
    s.sph_particles + s.inflow_particles + s.lid_particles + s.pool_particles
}

fn sph_ids(d: &Domain) -> std::collections::HashSet<u32> {
    let p = d.particles().unwrap();
    (0..p.id.len())
        .filter(|&i| p.set[i] == Set::Sph)
        .map(|i| p.id[i])
        .collect()
}

fn assert_ids_once(d: &Domain, n: usize) {
    let p = d.particles().unwrap();
    assert_eq!(p.id.len(), n);
    let mut seen = vec![false; n];
    for &id in p.id {
        assert!((id as usize) < n, "id {id} out of range");
        assert!(!seen[id as usize], "id {id} present twice");
        seen[id as usize] = true;
    }
    assert!(seen.iter().all(|&s| s), "an id is missing");
}

/// Tolerance on the total mass: 1e-12 relative (it is computed from the
/// constant count, so it must be exactly equal).
fn assert_mass(s: &Stats, m0: f64) {
    assert!(
        ((s.total_mass_kg - m0) / m0).abs() <= 1e-12,
        "mass {} vs {m0}",
        s.total_mass_kg
    );
}

#[test]
fn wind_from_every_direction() {
    // About 77 s of flow each: 5000 WCSPH substeps, 400 DFSPH ones.
    for (solver, substeps) in [(Solver::Wcsph, 5000), (Solver::Dfsph, 400)] {
        every_direction(solver, false, substeps);
    }
}

/// With the boundary layer each ring layer moves at the profile's speed at
/// its height (from 0.88 to 1.43 times the 10 m wind here) and has its own
/// thresholds: count, mass and ids stay exact, and the SPH count within one
/// plane per layer.
#[test]
fn boundary_layer_from_every_direction_and_moving() {
    every_direction(Solver::Wcsph, true, 5000);
    moving(Solver::Wcsph, true);
}

fn every_direction(solver: Solver, boundary_layer: bool, substeps: usize) {
    for k in 0..8 {
        let dir = (k as f32 * 45.0).to_radians();
        let mut d = small_domain(solver, boundary_layer);
        d.set_global_wind(Vec3::new(12.0 * dir.sin(), 12.0 * dir.cos(), 0.0))
            .unwrap();
        let s0 = d.stats();
        let (n0, m0, sph0) = (moving_count(&s0), s0.total_mass_kg, s0.sph_particles as f64);
        let first = sph_ids(&d);
        let (mut lo, mut hi) = (sph0, sph0);
        let (held, _, columns) = region_layers(&d);
        let (mut pool_lo, mut pool_hi) = (s0.pool_particles, s0.pool_particles);
        for _ in 0..substeps {
            d.substep(1.0).unwrap();
            let s = d.stats();
            assert_eq!(moving_count(&s), n0);
            assert_mass(&s, m0);
            lo = lo.min(s.sph_particles as f64);
            hi = hi.max(s.sph_particles as f64);
            pool_lo = pool_lo.min(s.pool_particles);
            pool_hi = pool_hi.max(s.pool_particles);
        }
        println!(
            "{solver:?}, wind toward {}°: the region's columns hold {held:.0}; pool {pool_lo}..{pool_hi}",
            k * 45
        );
        assert!(pool_hi > pool_lo, "the pool was never drawn on");
        assert_ids_once(&d, n0 as usize);
        let spread = (hi - lo) / sph0;
        println!(
            "{solver:?}, wind toward {}°: SPH count {lo}..{hi} of {sph0} ({:.2}%)",
            k * 45,
            100.0 * spread
        );
        if boundary_layer {
            // Each layer has its own thresholds, and a particle the flow
            // lifts or lowers into another layer's band leaves on that
            // layer's schedule: each of the 10 layers may be up to one plane
            // (10 particles) ahead of or behind its entries, per axis the
            // wind crosses.
            let axes = if k % 2 == 0 { 1.0 } else { 2.0 };
            let off = (hi - sph0).max(sph0 - lo);
            assert!(
                off <= 10.0 * 10.0 * axes,
                "{solver:?}, wind toward {}°: SPH count off by {off}",
                k * 45
            );
        } else {
            // Each column's air holds its depth to the top within a layer:
            // the ring's columns enter with whole layers and the lid sheds
            // their offset from the top as it goes (`domain::lid_offset`).
            for n in [lo, hi] {
                assert!(
                    (n - held).abs() < columns as f64,
                    "{solver:?}, wind toward {}°: {n} SPH particles where the {columns} columns hold {held:.0}",
                    k * 45
                );
            }
        }
        // The flow carried particles out through the ring and others in:
        // SPH particles of the start left the set.
        let last = sph_ids(&d);
        let stayed = first.intersection(&last).count();
        assert!(
            stayed < first.len(),
            "{solver:?}, wind toward {}°: no particle left the SPH set",
            k * 45
        );
    }
}

/// Over flat ground every column holds the same layers, entries and exits
/// pair up, and the SPH count varies by less than 2% (particles cross the
/// threshold one by one, each at its own offset, as the flow carries them).
/// 3200 substeps, 49 s of flow: a pool without reserve ran dry after 18 s in
/// the diagonal wind, and the count fell by 4% after 33 s.
#[test]
fn over_flat_ground_the_sph_count_is_steady() {
    for k in [0, 1, 3] {
        let mut cfg = Config::default();
        cfg.particle_spacing_m = 10.0;
        cfg.half_extent_x_m = 50.0;
        cfg.half_extent_y_m = 50.0;
        cfg.height_m = 100.0;
        cfg.max_wind_mps = 15.0;
        let mut d = Domain::new(cfg).unwrap();
        d.load_heightmap(flat()).unwrap();
        let dir = (k as f32 * 45.0).to_radians();
        d.set_global_wind(Vec3::new(12.0 * dir.sin(), 12.0 * dir.cos(), 0.0))
            .unwrap();
        let sph0 = d.stats().sph_particles as f64;
        let (mut lo, mut hi) = (sph0, sph0);
        for _ in 0..3200 {
            d.substep(1.0).unwrap();
            let n = d.stats().sph_particles as f64;
            lo = lo.min(n);
            hi = hi.max(n);
        }
        println!(
            "flat, wind toward {}°: SPH count {lo}..{hi} of {sph0}",
            k * 45
        );
        assert!(
            (hi - lo) / sph0 < 0.02,
            "flat, wind toward {}°: SPH count {lo}..{hi} of {sph0}",
            k * 45
        );
    }
}

#[test]
fn moving_the_domain_one_kilometre_in_one_hundred_steps() {
    for solver in [Solver::Wcsph, Solver::Dfsph] {
        moving(solver, false);
    }
}

fn moving(solver: Solver, boundary_layer: bool) {
    let mut d = small_domain(solver, boundary_layer);
    d.set_global_wind(Vec3::new(8.0, -5.0, 0.0)).unwrap();
    let s0 = d.stats();
    let (n0, m0, sph0) = (moving_count(&s0), s0.total_mass_kg, s0.sph_particles as f64);
    let (cx, cy) = d.terrain().unwrap().center();
    let (mut lo, mut hi) = (sph0, sph0);
    let mut worst = 0.0f64;
    for k in 1..=100 {
        // 10 m per step towards the north-east: 1 km in all.
        let f = k as f64 * 10.0 / std::f64::consts::SQRT_2;
        d.set_center(cx + f, cy + f).unwrap();
        d.step(1.0 / 30.0).unwrap();
        let s = d.stats();
        assert_eq!(moving_count(&s), n0);
        assert_mass(&s, m0);
        lo = lo.min(s.sph_particles as f64);
        hi = hi.max(s.sph_particles as f64);
        // Over the hills the region's columns deepen and shallow as it
        // moves: the SPH set holds what the ring lays them with (at 300 m/s
        // most of it has just entered).
        let (_, held, _) = region_layers(&d);
        worst = worst.max((s.sph_particles as f64 - held).abs() / held);
        assert!(
            min_clearance(&d) > 0.0,
            "{solver:?}, step {k}: a particle is below the terrain"
        );
    }
    assert_ids_once(&d, n0 as usize);
    println!(
        "{solver:?}, moving: SPH count {lo}..{hi} of {sph0}; at most {:.2}% off what the region's columns hold",
        100.0 * worst
    );
    assert!(
        worst < 0.02,
        "{solver:?}: the SPH count is {:.2}% off what the region's columns hold",
        100.0 * worst
    );
}

/// A move shorter than half a spacing along both axes (an aircraft's frame)
/// waits for the next substep, whose set exchange takes it up: `set_center`
/// alone changes no particle and leaves the region where it was, the substep
/// after it puts the centre there, and a longer move takes effect at once.
/// Following an aircraft at 30 m/s in 120 Hz frames (0.25 m a frame, the
/// spacing 10 m) so, the sets keep their count and mass exactly, every id
/// once, and the region is never more than half a spacing behind.
#[test]
fn short_moves_are_taken_up_by_the_next_substep() {
    for solver in [Solver::Wcsph, Solver::Dfsph] {
        let mut d = small_domain(solver, false);
        d.set_global_wind(Vec3::new(8.0, -5.0, 0.0)).unwrap();
        d.substep(1.0).unwrap();
        let c0 = d.center().unwrap();
        let before = state_bits(&d);
        d.set_center(c0.x + 4.9, c0.y - 4.9).unwrap();
        assert_eq!(
            d.center().unwrap(),
            c0,
            "{solver:?}: a short move took effect at once"
        );
        assert!(
            state_bits(&d) == before,
            "{solver:?}: a short move changed particles"
        );
        d.substep(1.0).unwrap();
        assert_eq!(
            d.center().unwrap(),
            glam::DVec2::new(c0.x + 4.9, c0.y - 4.9)
        );
        d.set_center(c0.x + 4.9 + 5.0, c0.y).unwrap();
        assert_eq!(d.center().unwrap(), glam::DVec2::new(c0.x + 9.9, c0.y));

        let s0 = d.stats();
        let (n0, m0) = (moving_count(&s0), s0.total_mass_kg);
        let start = d.center().unwrap();
        let (mut taken, mut waited) = (0, 0);
        for k in 1..=360 {
            let f = k as f64 * 0.25 / std::f64::consts::SQRT_2;
            let target = glam::DVec2::new(start.x + f, start.y + f);
            d.set_center(target.x, target.y).unwrap();
            d.step(1.0 / 120.0).unwrap();
            let s = d.stats();
            assert_eq!(moving_count(&s), n0, "{solver:?}, frame {k}");
            assert_mass(&s, m0);
            let lag = target - d.center().unwrap();
            if s.substeps_last > 0 {
                taken += 1;
                assert_eq!(
                    lag,
                    glam::DVec2::ZERO,
                    "{solver:?}, frame {k}: a substep left the move"
                );
            } else {
                assert!(
                    lag.x.abs() < 5.0 && lag.y.abs() < 5.0,
                    "{solver:?}, frame {k}: {lag}"
                );
                waited += usize::from(lag != glam::DVec2::ZERO);
            }
            assert!(
                min_clearance(&d) > 0.0,
                "{solver:?}, frame {k}: below the terrain"
            );
        }
        assert_ids_once(&d, n0 as usize);
        // Both ways were taken: moves that waited for a substep, and
        // substeps that took them up.
        assert!(
            taken > 0 && waited > 0,
            "{solver:?}: {taken} frames with a substep, {waited} waited"
        );
        println!("{solver:?}: 360 frames, {taken} with a substep, {waited} with the move waiting");
    }
}
