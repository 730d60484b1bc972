//! Fixed ghost particles: coverage and depth under the whole footprint, that
//! they follow the terrain when the domain moves, that they fill the kernel
//! of particles on the ground, that no fluid particle ever gets below the
//! terrain, that free-slip flow along a 45° slope keeps its speed, and that
//! still air over slopes and rough ground stays still (the ground
//! calibration).

mod common;

use common::*;
use glam::{DVec2, Vec3};
use std::collections::HashMap;
use windsph::{Config, Dim, Domain, Flags, GhostLayout, HeightField, Set, Solver, Wall};

/// Every probe point of the footprint (spacing Δ/2) has ghosts in its column
/// whose top layer is within one spacing below the surface and whose bottom
/// layer is at least one support radius deep; every ghost is below the ground
/// the fluid stands on (`Domain::fluid_ground`, which the ghosts follow).
fn assert_ghosts_cover(d: &Domain) {
    let g = d.ghosts().unwrap();
    let t = d.fluid_ground().unwrap();
    let cfg = d.config();
    let dx = cfg.particle_spacing_m;
    let h = cfg.support_radius();
    let key = |x: f64, y: f64| ((x / dx).floor() as i64, (y / dx).floor() as i64);
    let mut cols: HashMap<(i64, i64), (f64, f64)> = HashMap::new();
    for i in 0..g.pos.len() {
        let w = g.world(i);
        let f = g.foot[i];
        let foot = DVec2::new(g.anchor.x + f.x as f64, g.anchor.y + f.y as f64);
        assert!(
            w.z < t.height(w.x, w.y),
            "ghost {i} at {w} is above the terrain ({})",
            t.height(w.x, w.y)
        );
        assert!(
            (f.z as f64 - t.height(foot.x, foot.y)).abs() < 1e-3 * dx,
            "foot point {i} is on the surface"
        );
        let depth = (g.pos[i] - f).length() as f64;
        let e = cols.entry(key(foot.x, foot.y)).or_insert((f64::MAX, 0.0));
        e.0 = e.0.min(depth);
        e.1 = e.1.max(depth);
    }
    let c = d.center().unwrap();
    let foot = d.region().foot.as_dvec2();
    let (mut x, mut checked) = (c.x - foot.x + 0.25 * dx, 0);
    while x < c.x + foot.x {
        let mut y = c.y - foot.y + 0.25 * dx;
        while y < c.y + foot.y {
            let (top, bottom) = cols
                .get(&key(x, y))
                .copied()
                .unwrap_or_else(|| panic!("no ghosts under ({x}, {y})"));
            assert!(
                top <= dx,
                "top ghost layer under ({x}, {y}) is {top} m deep"
            );
            assert!(
                bottom >= h,
                "ghost layers under ({x}, {y}) reach only {bottom} m, support radius {h}"
            );
            checked += 1;
            y += 0.5 * dx;
        }
        x += 0.5 * dx;
    }
    assert!(checked > 1000);
}

#[test]
fn ghosts_cover_the_footprint_and_follow_the_terrain_when_moved() {
    let mut d = ridge3d(Vec3::ZERO);
    assert_ghosts_cover(&d);
    d.set_center(137.5, 0.0).unwrap();
    assert_ghosts_cover(&d);
    // 2 km further, diagonally across the ridge's flank.
    d.set_center(137.5 - 1000.0, 1732.05).unwrap();
    assert_ghosts_cover(&d);
    d.step(0.5).unwrap();
    assert!(min_clearance(&d) > 0.0);
}

/// On flat ground the ghosts fill the kernel: the bottom layer's density
/// equals the interior's within 1% (without ghosts it is ~30% lower).
/// Under a sharp convex edge the normal of one face passes under the other
/// and out of the ground again; ghosts laid there sat close under the far
/// face, or in the fluid above it, and pushed it away (still air over 60°
/// ridges reached 188 m/s in 60 substeps). Every ghost must lie at least its
/// own depth below the ground straight above it, as on a plane.
#[test]
fn ghosts_stay_their_depth_below_sharp_edges() {
    let ridges = |deg: f64| {
        let rise = deg.to_radians().tan();
        let period = 300.0 / rise;
        move |x: f64, _: f64| {
            let s = x.rem_euclid(period);
            rise * s.min(period - s)
        }
    };
    for (name, f) in [
        (
            "60° ridges",
            Box::new(ridges(60.0)) as Box<dyn Fn(f64, f64) -> f64>,
        ),
        ("85° ridges", Box::new(ridges(85.0))),
    ] {
        let mut cfg = Config::default();
        cfg.half_extent_x_m = 120.0;
        cfg.half_extent_y_m = 120.0;
        cfg.height_m = 120.0;
        // The ghost layout on the shapes themselves, not on their envelope.
        cfg.flags = cfg.flags.with(Flags::EXACT_TERRAIN, true);
        let mut d = Domain::new(cfg).unwrap();
        d.load_heightmap(HeightField::from_fn(161, 161, 5.0, -400.0, -400.0, f).unwrap())
            .unwrap();
        d.set_center(0.0, 0.0).unwrap();
        d.set_global_wind(Vec3::ZERO).unwrap();
        let g = d.ghosts().unwrap();
        let t = d.terrain().unwrap();
        let mut edges = 0;
        for i in 0..g.pos.len() {
            let w = g.world(i);
            let depth = (g.foot[i] - g.pos[i]).dot(g.normal[i]) as f64;
            let below = t.height(w.x, w.y) - w.z;
            // f32 positions: a few ulps of the height.
            assert!(
                below >= 0.999 * depth - 1e-4 * w.z.abs().max(1.0),
                "{name}: ghost {i} at {w} is {below:.2} m under the ground, its depth {depth:.2} m"
            );
            edges += usize::from(below < 1.2 * depth);
        }
        assert!(edges > 0, "{name}: no ghost near an edge was checked");
        println!(
            "{name}: {} ghosts, {edges} within 1.2 depths of the ground above",
            g.pos.len()
        );
    }
}

#[test]
fn ground_particles_have_a_filled_kernel() {
    for dim in [Dim::Two, Dim::Three] {
        let mut d = still(dim, 10);
        for _ in 0..20 {
            d.substep(1.0).unwrap();
        }
        let p = d.particles().unwrap();
        let dx = d.config().particle_spacing_m as f32;
        let h = d.config().support_radius() as f32;
        let (mut bottom, mut nb, mut inner, mut ni) = (0.0, 0, 0.0, 0);
        for i in 0..p.pos.len() {
            if p.set[i] != Set::Sph {
                continue;
            }
            let z = p.pos[i].z;
            if z < dx {
                bottom += p.density[i] as f64;
                nb += 1;
            } else if z > h + dx && z < 200.0 - h - dx {
                inner += p.density[i] as f64;
                ni += 1;
            }
        }
        let (bottom, inner) = (bottom / nb as f64, inner / ni as f64);
        assert!(
            ((bottom - inner) / inner).abs() < 0.01,
            "{dim:?}: bottom {bottom} vs interior {inner}"
        );
    }
}

/// Ridges whose faces rise at 30° to 150 m (the fluid's ground ramps them at
/// its 0.5 slope limit and rounds crests and valleys), and value noise 0–30 m
/// on a 20 m lattice.
fn ridges_and_rough_ground(x: f64, y: f64, rough: bool) -> f64 {
    if !rough {
        let rise = 30f64.to_radians().tan();
        let period = 2.0 * 150.0 / rise;
        let s = x.rem_euclid(period);
        return rise * s.min(period - s);
    }
    let node = |i: i64, j: i64| {
        let h = (i as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15)
            ^ (j as u64).wrapping_mul(0xC2B2_AE3D_27D4_EB4F);
        30.0 * ((h ^ (h >> 29)).wrapping_mul(0xBF58_476D_1CE4_E5B9) >> 11) as f64
            / (1u64 << 53) as f64
    };
    let (u, v) = (x / 20.0, y / 20.0);
    let (i, j) = (u.floor() as i64, v.floor() as i64);
    let (fu, fv) = (u - u.floor(), v - v.floor());
    let a = node(i, j) + (node(i + 1, j) - node(i, j)) * fu;
    let b = node(i, j + 1) + (node(i + 1, j + 1) - node(i, j + 1)) * fu;
    a + (b - a) * fv
}

/// Still air over sloping, curved and rough ground stays still, standing and
/// under a domain circling at 250 m/s. The lattice the fill lays (and the ring
/// lays again on new ground as the domain moves) stands upright over the
/// ground, so near the ghosts and over slopes its density sums are not the
/// square lattice's: the bottom layer summed 0.6–1.7% light over the ridges,
/// and against the frozen ring's exact pressure that drove still air to
/// 3–4 m/s standing and to 4–7 m/s moving (c = 300 m/s: c·δρ/ρ). With the
/// ghosts' calibration of those sums every SPH particle of the fresh lattice
/// reads rest density to 1e-5 (f32 sums of some hundred terms; measured
/// 4e-7; without it 1.7% off). In still air nothing slides over the ghosts,
/// so no ripple either: after 150 frames every density must be within 1e-4
/// of rest and no particle faster than 0.03 m/s, what such an error drives
/// at this sound speed (measured 1.6e-5 and 0.006 m/s; without the
/// calibration 3–7 m/s).
#[test]
fn still_air_over_slopes_and_rough_ground_stays_still() {
    for (rough, dx) in [(false, 20.0), (true, 5.0)] {
        for speed in [0.0, 250.0] {
            let mut cfg = Config::default();
            cfg.particle_spacing_m = dx;
            cfg.half_extent_x_m = 6.0 * dx;
            cfg.half_extent_y_m = 6.0 * dx;
            cfg.height_m = 6.0 * dx;
            cfg.threads = 1;
            let mut d = Domain::new(cfg).unwrap();
            let t = HeightField::from_fn(681, 681, 5.0, -1700.0, -1700.0, |x, y| {
                ridges_and_rough_ground(x, y, rough)
            })
            .unwrap();
            d.load_heightmap(t).unwrap();
            let circle = |k: usize| {
                let angle = speed * k as f64 / 30.0 / 1000.0;
                (1000.0 * angle.cos(), 1000.0 * angle.sin())
            };
            let (x, y) = circle(0);
            d.set_center(x, y).unwrap();
            d.substep(1.0).unwrap();
            let rest = d.config().rest_density_kgm3 as f32;
            let p = d.particles().unwrap();
            let worst = (0..p.pos.len())
                .filter(|&i| p.set[i] == Set::Sph)
                .map(|i| (p.density[i] - rest).abs() / rest)
                .fold(0.0f32, f32::max);
            assert!(
                worst < 1e-5,
                "rough {rough}: the fresh lattice's density is {worst} off rest"
            );
            for k in 1..=150 {
                let (x, y) = circle(k);
                d.set_center(x, y).unwrap();
                d.step(1.0 / 30.0).unwrap();
            }
            let p = d.particles().unwrap();
            let fastest = p.vel.iter().map(|v| v.length()).fold(0.0f32, f32::max);
            let end = (0..p.pos.len())
                .filter(|&i| p.set[i] == Set::Sph)
                .map(|i| (p.density[i] - rest).abs() / rest)
                .fold(0.0f32, f32::max);
            println!("rough {rough}, {speed} m/s: fresh lattice {worst:.2e} off rest; after 150 frames {end:.2e} off rest, fastest {fastest:.4} m/s");
            assert!(
                end < 1e-4 && fastest < 0.03,
                "rough {rough}, moving at {speed} m/s: still air at {fastest} m/s, density {end} off rest"
            );
        }
    }
}

/// `ridge3d` with 30 m/s wind: over 2000 WCSPH substeps (30 s) or 200 DFSPH
/// ones (~28 s) no fluid particle is ever below the terrain.
#[test]
fn no_particle_below_the_ridge_in_strong_wind() {
    for (solver, substeps) in [(Solver::Wcsph, 2000), (Solver::Dfsph, 200)] {
        let mut d = ridge3d_with(solver, Vec3::new(30.0, 0.0, 0.0));
        for k in 0..substeps {
            d.substep(1.0).unwrap();
            let c = min_clearance(&d);
            assert!(
                c >= 0.0,
                "{solver:?}, substep {k}: a particle is {c} m below the terrain"
            );
        }
    }
}

/// Mean speed along y of the SPH particles within 1.5 Δ of a 45° plane
/// z = x, in the downstream half of the region, after the flow has covered
/// 200 m; relative loss against the wind speed.
/// Also returns the near-wall particles' mean density over the interior's.
fn slope_loss(solver: Solver, layout: GhostLayout, degrees: f64) -> (f64, f64) {
    let tan = degrees.to_radians().tan();
    let cos = degrees.to_radians().cos();
    let u = 10.0f32;
    let mut cfg = Config::default();
    cfg.particle_spacing_m = 10.0;
    cfg.half_extent_x_m = 60.0;
    cfg.half_extent_y_m = 150.0;
    cfg.height_m = 60.0;
    cfg.max_wind_mps = u as f64;
    // The slope itself: its envelope would be at most 26.6° steep.
    cfg.flags = Flags::DEFAULT
        .with(Flags::WIND_DRIVE, false)
        .with(Flags::EXACT_TERRAIN, true);
    cfg.ghost_layout = layout;
    cfg.solver = solver;
    let mut d = Domain::new(cfg).unwrap();
    d.load_heightmap(HeightField::from_fn(101, 101, 10.0, -500.0, -500.0, |x, _| tan * x).unwrap())
        .unwrap();
    d.set_center(0.0, 0.0).unwrap();
    d.set_global_wind(Vec3::new(0.0, u, 0.0)).unwrap();
    d.step(200.0 / u as f64).unwrap();
    let p = d.particles().unwrap();
    let (mut sum, mut n, mut rho_wall, mut rho_in, mut n_in) = (0.0, 0, 0.0, 0.0, 0);
    for i in 0..p.pos.len() {
        let w = p.world(i);
        let dist = (w.z - tan * w.x) * cos;
        if p.set[i] == Set::Sph && w.y > 0.0 && w.x.abs() < 40.0 {
            if dist < 15.0 {
                sum += p.vel[i].y as f64;
                rho_wall += p.density[i] as f64;
                n += 1;
            } else if dist > 25.0 && dist < 35.0 {
                rho_in += p.density[i] as f64;
                n_in += 1;
            }
        }
    }
    assert!(
        n > 50 && n_in > 50,
        "enough particles next to the wall: {n}, {n_in}"
    );
    (
        1.0 - sum / n as f64 / u as f64,
        (rho_wall / n as f64) / (rho_in / n_in as f64),
    )
}

#[test]
fn free_slip_along_a_45_degree_slope_keeps_its_speed() {
    let (normal, rho_n) = slope_loss(Solver::Wcsph, GhostLayout::Normal, 45.0);
    let (vertical, rho_v) = slope_loss(Solver::Wcsph, GhostLayout::Vertical, 45.0);
    let (dfsph, rho_d) = slope_loss(Solver::Dfsph, GhostLayout::Normal, 45.0);
    println!(
        "next to a 45° wall over 200 m: normal layout loses {:.2}% (wall/interior density {rho_n:.4}), \
         thesis layout {:.2}% ({rho_v:.4})",
        100.0 * normal,
        100.0 * vertical
    );
    println!(
        "DFSPH, normal layout: loses {:.2}% (wall/interior density {rho_d:.4})",
        100.0 * dfsph
    );
    assert!(normal < 0.05, "normal layout loses {:.2}%", 100.0 * normal);
    assert!(dfsph < 0.05, "DFSPH loses {:.2}%", 100.0 * dfsph);
}

/// Mean along-wind speed of the SPH particles in the lowest layer (below one
/// spacing), in the downstream half of a 2D region after 40 s of 10 m/s wind
/// over flat ground (no wind drive): those particles have been next to the
/// wall for 20–40 s.
fn near_wall_speed(solver: Solver, wall: Wall) -> f64 {
    let mut cfg = Config::default();
    cfg.dim = Dim::Two;
    cfg.particle_spacing_m = 10.0;
    cfg.half_extent_x_m = 200.0;
    cfg.height_m = 100.0;
    cfg.max_wind_mps = 10.0;
    cfg.flags = Flags::DEFAULT.with(Flags::WIND_DRIVE, false);
    cfg.wall = wall;
    cfg.solver = solver;
    // DFSPH at the viscosity the test's Stokes figure is for: ν = UΔ/Re.
    cfg.reynolds_number = 4.0;
    let mut d = Domain::new(cfg).unwrap();
    d.load_heightmap(flat()).unwrap();
    d.set_center(0.0, 0.0).unwrap();
    d.set_global_wind(Vec3::new(10.0, 0.0, 0.0)).unwrap();
    d.step(40.0).unwrap();
    let p = d.particles().unwrap();
    let (mut sum, mut n) = (0.0, 0);
    for i in 0..p.pos.len() {
        let w = p.world(i);
        if p.set[i] == Set::Sph && w.z < 10.0 && w.x > 0.0 {
            sum += p.vel[i].x as f64;
            n += 1;
        }
    }
    assert!(n > 10);
    sum / n as f64
}

/// Free slip keeps the wind at the wall; no slip slows it. Stokes' first
/// problem predicts u/U = erf(z / 2√(νt)) ≈ 0.18 at z = 5 m after 20 s with
/// this viscosity (ν = α·c·Δ/8 = 25 m²/s; DFSPH's U·Δ/Re at Re 4, its
/// default 16 giving 6.25): the test asks for less than half
/// the wind speed, leaving room for the discrete wall, and more than 95% with
/// free slip.
#[test]
fn free_and_no_slip_walls() {
    for solver in [Solver::Wcsph, Solver::Dfsph] {
        let free = near_wall_speed(solver, Wall::FreeSlip);
        let no = near_wall_speed(solver, Wall::NoSlip);
        println!("{solver:?}: lowest layer after 20–40 s next to the wall: free slip {free:.2} m/s, no slip {no:.2} m/s (wind 10)");
        assert!(
            free > 9.5,
            "{solver:?}: free slip slowed the wind to {free}"
        );
        assert!(no < 5.0, "{solver:?}: no slip left {no} m/s at the wall");
    }
}
