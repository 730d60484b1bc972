//! The public Rust API: configuration errors name the field and value,
//! calls before terrain say so, bad arguments are refused, the substep
//! budget is reported with the state valid, and samples report their source.

mod common;

use common::*;
use glam::{DVec3, Vec3};
use windsph::{Config, Dim, Domain, ErrorKind, Flags, HeightField, Probe, Set, Solver, Source};

#[test]
fn invalid_configuration_names_field_and_value() {
    let cases: Vec<(Box<dyn Fn(&mut Config)>, &str)> = vec![
        (
            Box::new(|c| c.particle_spacing_m = f64::NAN),
            "particle_spacing_m is NaN",
        ),
        (
            Box::new(|c| c.particle_spacing_m = -3.0),
            "particle_spacing_m is -3",
        ),
        (
            Box::new(|c| c.half_extent_x_m = 0.0),
            "half_extent_x_m is 0",
        ),
        (Box::new(|c| c.height_m = f64::INFINITY), "height_m is inf"),
        (Box::new(|c| c.max_substeps = 0), "max_substeps is 0"),
        (
            Box::new(|c| c.smoothing_ratio = 9.0),
            "smoothing_ratio is 9",
        ),
        (Box::new(|c| c.cfl = 2.0), "cfl is 2"),
        (
            Box::new(|c| c.flags = windsph::Flags(1 << 20)),
            "unknown bits",
        ),
        (Box::new(|c| c.particle_spacing_m = 0.05), "particles"),
        // Finite, but beyond single precision once converted (the C fuzz
        // driver found both: the state went non-finite).
        (
            Box::new(|c| c.rest_density_kgm3 = 1e300),
            "rest_density_kgm3 is 1e300",
        ),
        // Positive as a double, 0 or all but 0 in single precision.
        (
            Box::new(|c| c.rest_density_kgm3 = 1e-300),
            "rest_density_kgm3 is 1e-300",
        ),
        (
            Box::new(|c| c.rest_density_kgm3 = 1e-30),
            "rest_density_kgm3 is 1e-30",
        ),
        (
            Box::new(|c| c.wind_relaxation_s = 1e300),
            "wind_relaxation_s is 1e300",
        ),
    ];
    for (change, expect) in cases {
        let mut cfg = Config::default();
        change(&mut cfg);
        let e = Domain::new(cfg).unwrap_err();
        assert_eq!(e.kind, ErrorKind::InvalidArgument);
        assert!(
            e.message.contains(expect),
            "{:?} does not name {expect:?}",
            e.message
        );
    }
    assert!(Dim::from_count(4)
        .unwrap_err()
        .message
        .contains("dimensions is 4"));
}

/// With gravity, WCSPH's column is (ρ/ρ0)⁶ = 1 + 6gH/c² denser at its foot,
/// c = 10·max_wind_mps: a 1000 m column at 10 m/s (c = 100 m/s) would be 38%
/// denser and is refused, naming both fields and the least max_wind_mps
/// that keeps it within 10%, (6gH/(1.1⁶ − 1))^½/10 = 27.6 m/s; at 30 m/s
/// (8.7%) it is accepted, and so is DFSPH, which keeps the rest density.
#[test]
fn gravity_refuses_a_column_the_sound_speed_cannot_hold() {
    let tall = |max_wind: f64, solver: Solver, gravity: bool| {
        let mut cfg = Config::default();
        cfg.dim = Dim::Two;
        cfg.height_m = 1000.0;
        cfg.max_wind_mps = max_wind;
        cfg.solver = solver;
        cfg.flags = cfg.flags.with(Flags::GRAVITY, gravity);
        Domain::new(cfg)
    };
    let e = tall(10.0, Solver::Wcsph, true).unwrap_err();
    assert_eq!(e.kind, ErrorKind::InvalidArgument);
    for part in [
        "height_m = 1000",
        "max_wind_mps = 10",
        "38% denser",
        "at least 27.6",
    ] {
        assert!(e.message.contains(part), "{:?} lacks {part:?}", e.message);
    }
    assert!(tall(30.0, Solver::Wcsph, true).is_ok());
    assert!(tall(10.0, Solver::Dfsph, true).is_ok());
    assert!(tall(10.0, Solver::Wcsph, false).is_ok());
}

/// The boundary layer's fields are checked with a message naming the
/// field and its value, whether the flag is on or not (the reference height
/// against the column only when it is on); the no-slip wall is refused with
/// it (its rough wall replaces the no-slip wall's stress).
#[test]
fn boundary_layer_fields_are_checked() {
    let with = |z0: f64, zref: f64, on: bool| {
        let mut cfg = Config::default();
        cfg.roughness_length_m = z0;
        cfg.reference_height_m = zref;
        cfg.flags = cfg.flags.with(Flags::BOUNDARY_LAYER, on);
        Domain::new(cfg)
    };
    for (z0, zref, part) in [
        (0.0, 10.0, "roughness_length_m is 0"),
        (-0.1, 10.0, "roughness_length_m is -0.1"),
        (f64::NAN, 10.0, "roughness_length_m is NaN"),
        (11.0, 20.0, "roughness_length_m is 11"),
        (0.5, 0.5, "reference_height_m is 0.5"),
        (0.03, f64::INFINITY, "reference_height_m is inf"),
    ] {
        for on in [false, true] {
            let e = with(z0, zref, on).unwrap_err();
            assert_eq!(e.kind, ErrorKind::InvalidArgument);
            assert!(e.message.contains(part), "{:?} lacks {part:?}", e.message);
        }
    }
    // Above the 300 m column: refused only when the boundary layer uses it.
    let e = with(0.03, 301.0, true).unwrap_err();
    assert!(
        e.message.contains("reference_height_m is 301"),
        "{:?}",
        e.message
    );
    assert!(e.message.contains("height_m (300)"), "{:?}", e.message);
    assert!(with(0.03, 301.0, false).is_ok());
    assert!(with(0.03, 10.0, true).is_ok());
    assert!(with(2.0, 300.0, true).is_ok());
    let mut cfg = Config::default();
    cfg.wall = windsph::Wall::NoSlip;
    cfg.flags = cfg.flags.with(Flags::BOUNDARY_LAYER, true);
    let e = Domain::new(cfg.clone()).unwrap_err();
    assert!(e.message.contains("no-slip"), "{:?}", e.message);
    cfg.flags = cfg.flags.with(Flags::BOUNDARY_LAYER, false);
    assert!(Domain::new(cfg).is_ok());
}

/// With the boundary layer the ring and samples outside the region carry
/// the log profile through the global wind at the reference height; without
/// it they carry the global wind at every height.
#[test]
fn boundary_layer_profile_outside_the_region_and_in_the_ring() {
    let run = |on: bool| {
        let mut cfg = Config::default();
        cfg.dim = Dim::Two;
        cfg.particle_spacing_m = 10.0;
        cfg.half_extent_x_m = 200.0;
        cfg.flags = cfg.flags.with(Flags::BOUNDARY_LAYER, on);
        let mut d = Domain::new(cfg).unwrap();
        d.load_heightmap(flat()).unwrap();
        d.set_center(0.0, 0.0).unwrap();
        d.set_global_wind(Vec3::new(8.0, 0.0, 0.5)).unwrap();
        d
    };
    let law = |z: f64| 8.0 * ((z + 0.03) / 0.03f64).ln() / (10.03f64 / 0.03).ln();
    let d = run(true);
    for z in [10.0, 50.0, 400.0] {
        // Outside the footprint (and above the column at 400 m): the
        // profile, with the global wind's vertical part.
        let s = d.sample(DVec3::new(3000.0, 0.0, z)).unwrap();
        assert_eq!(s.source, Source::Global);
        assert!(
            (s.wind.x as f64 - law(z)).abs() < 1e-4 * law(z),
            "{z}: {:?}",
            s.wind
        );
        assert_eq!(s.wind.z, 0.5);
    }
    // In the ring (x = 215 m, beyond the 200 m region), before any step:
    // the particles carry the profile exactly, and the kernel average of
    // the concave log over the 20 m support lies below it by
    // ½|u''|⟨dz²⟩ = ½·(1.38/50²)·40 m² ≈ 0.011 m/s (0.1%); 0.5% allowed.
    let s = d.sample(DVec3::new(215.0, 0.0, 50.0)).unwrap();
    assert_eq!(s.source, Source::Inflow);
    assert!(
        (s.wind.x as f64 - law(50.0)).abs() < 0.005 * law(50.0),
        "{:?}",
        s.wind
    );
    let d = run(false);
    let s = d.sample(DVec3::new(3000.0, 0.0, 50.0)).unwrap();
    assert_eq!(s.wind.x, 8.0);
}

#[test]
fn calls_before_terrain_and_bad_arguments() {
    let mut d = Domain::new(Config::default()).unwrap();
    assert_eq!(d.step(0.1).unwrap_err().kind, ErrorKind::NoTerrain);
    assert_eq!(
        d.sample(DVec3::ZERO).unwrap_err().kind,
        ErrorKind::NoTerrain
    );
    assert_eq!(
        d.set_center(0.0, 0.0).unwrap_err().kind,
        ErrorKind::NoTerrain
    );
    let mut d = still(Dim::Three, 5);
    for dt in [0.0, -1.0, f64::NAN, f64::INFINITY, 1e9] {
        let e = d.step(dt).unwrap_err();
        assert_eq!(e.kind, ErrorKind::InvalidArgument);
        assert!(e.message.contains("dt_s is"), "{}", e.message);
    }
    let e = d
        .set_global_wind(Vec3::new(f32::NAN, 0.0, 0.0))
        .unwrap_err();
    assert!(e.message.contains("wind[0] is NaN"), "{}", e.message);
    let e = d.sample(DVec3::new(0.0, f64::INFINITY, 0.0)).unwrap_err();
    assert!(e.message.contains("position[1] is inf"), "{}", e.message);
    let e = d.set_center(f64::NAN, 0.0).unwrap_err();
    assert!(e.message.contains("x is NaN"), "{}", e.message);
    // Nothing was changed by the refused calls.
    assert_eq!(d.stats().substeps_total, 0);
}

/// Finite arguments whose results would not be: a grid origin so far out
/// that its cells lose their precision (the C fuzz driver found the state
/// going non-finite over one at 1e300 m), a grid cell too small to index,
/// and a moment beyond single precision about a far reference point.
#[test]
fn arguments_too_large_to_compute_with_are_refused() {
    for (x, y, name) in [
        (1e300, 0.0, "origin_x_m is 1e300"),
        (0.0, -2e8, "origin_y_m is -200000000.0"),
    ] {
        let e = HeightField::new(vec![0.0; 4], 2, 2, 20.0, 20.0, x, y).unwrap_err();
        assert_eq!(e.kind, ErrorKind::InvalidArgument);
        assert!(e.message.contains(name), "{}", e.message);
    }
    // A cell so small that a point's cell index outgrows an integer (the
    // proptest of the API found 1e-300 overflowing the collision sweep).
    let e = HeightField::new(vec![0.0; 4], 2, 2, 20.0, 1e-300, 0.0, 0.0).unwrap_err();
    assert!(
        e.message.contains("cell_size_y_m is 1e-300"),
        "{}",
        e.message
    );
    let mut d = still(Dim::Three, 10);
    d.set_global_wind(Vec3::new(10.0, 0.0, 0.0)).unwrap();
    let probe = |area_m2| Probe {
        position: DVec3::new(0.0, 0.0, 100.0),
        area_m2,
        drag_coefficient: 1.0,
    };
    let at = DVec3::new(0.0, 0.0, 100.0);
    let v = Vec3::new(3e9, 0.0, 0.0);
    let e = d.force(&[probe(1e20)], v, at).unwrap_err();
    assert!(
        e.message.contains("the force on the probes"),
        "{}",
        e.message
    );
    let e = d
        .force(&[probe(1.0)], v, DVec3::new(0.0, 1e30, 100.0))
        .unwrap_err();
    assert!(
        e.message.contains("reference[0..3] is") && e.message.contains("from probes[0]"),
        "{}",
        e.message
    );
    let f = d
        .force(&[probe(1.0)], Vec3::new(30.0, 0.0, 0.0), at)
        .unwrap();
    assert!(f.force.is_finite() && f.moment.is_finite());
}

#[test]
fn budget_is_reported_with_the_state_valid() {
    let mut cfg = Config::default();
    cfg.particle_spacing_m = 20.0;
    cfg.half_extent_x_m = 60.0;
    cfg.half_extent_y_m = 60.0;
    cfg.height_m = 60.0;
    cfg.max_substeps = 10;
    let mut d = Domain::new(cfg).unwrap();
    d.load_heightmap(flat()).unwrap();
    d.set_global_wind(Vec3::new(10.0, 0.0, 0.0)).unwrap();
    let e = d.step(1.0).unwrap_err();
    assert_eq!(e.kind, ErrorKind::Budget);
    let s = d.stats();
    assert_eq!(s.substeps_last, 10);
    assert!(
        s.sim_time_s > 0.0 && s.sim_time_s < 1.0,
        "advanced {} s",
        s.sim_time_s
    );
    assert!(e.message.contains("max_substeps = 10"), "{}", e.message);
    // The state is valid: it steps on.
    d.step(0.01).unwrap();
}

#[test]
fn samples_report_their_source() {
    let mut d = still(Dim::Three, 10);
    d.set_global_wind(Vec3::new(5.0, 0.0, 0.0)).unwrap();
    d.step(0.1).unwrap();
    let c = d.center().unwrap();
    let at = |x: f64, y: f64, z: f64| d.sample(DVec3::new(c.x + x, c.y + y, z)).unwrap();
    let s = at(0.0, 0.0, 100.0);
    assert_eq!(s.source, Source::Sph);
    assert!(
        (s.wind - Vec3::new(5.0, 0.0, 0.0)).length() < 0.1,
        "{:?}",
        s.wind
    );
    assert!((s.density - 1.225).abs() < 0.01);
    assert_eq!(at(0.0, 0.0, -1.0).source, Source::BelowGround);
    assert_eq!(at(0.0, 0.0, -1.0).wind, Vec3::ZERO);
    assert_eq!(at(0.0, 0.0, 500.0).source, Source::Global);
    assert_eq!(at(5000.0, 0.0, 50.0).source, Source::Global);
    assert_eq!(at(125.0, 0.0, 50.0).source, Source::Inflow);
}

/// At the foot of a cliff the fluid stands on a ramp up to 100 m above the
/// terrain (`Domain::fluid_ground`); a sample a few metres above the
/// terrain there is read as high above the fluid's ground: SPH air at rest
/// density, not the global wind of an empty kernel below the fluid.
#[test]
fn samples_at_a_cliff_foot_read_the_fluid_above_its_ground() {
    let mut cfg = Config::default();
    cfg.half_extent_x_m = 200.0;
    cfg.half_extent_y_m = 200.0;
    cfg.height_m = 200.0;
    let mut d = Domain::new(cfg).unwrap();
    // A cliff 200 m high along x = 0, the plateau east of it.
    let cliff = HeightField::from_fn(161, 161, 5.0, -400.0, -400.0, |x, _| {
        (20.0 * x).clamp(0.0, 200.0)
    })
    .unwrap();
    d.load_heightmap(cliff).unwrap();
    d.set_center(0.0, 0.0).unwrap();
    d.set_global_wind(Vec3::new(5.0, 0.0, 0.0)).unwrap();
    d.step(0.5).unwrap();
    let (x, y) = (-60.0, 0.0);
    let ground = d.terrain_height(x, y).unwrap();
    let fluid_ground = d.fluid_ground().unwrap().height(x, y);
    assert!(
        fluid_ground - ground > 90.0,
        "the ramp stands {} m above the foot",
        fluid_ground - ground
    );
    for agl in [2.0, 10.0, 50.0] {
        let s = d.sample(DVec3::new(x, y, ground + agl)).unwrap();
        assert_eq!(s.source, Source::Sph, "{agl} m above the foot");
        assert!(
            (s.density - 1.225).abs() < 0.05 * 1.225,
            "{agl} m above the foot: {} kg/m³",
            s.density
        );
    }
}

/// `step(dt)` keeps the fluid within one stable substep behind the caller's
/// clock, from a 240 Hz frame to a whole second, and a frame shorter than a
/// substep takes none: at 240 Hz one second costs as many substeps as one
/// `step(1.0)` does, not 240.
#[test]
fn step_keeps_pace_in_whole_substeps() {
    let mut d = still(Dim::Three, 5);
    d.set_global_wind(Vec3::new(12.0, 3.0, 0.0)).unwrap();
    let p = d.params().unwrap();
    // The stable substep lies between the CFL bound with still air and the
    // one with the fastest air the scene can hold (twice the wind).
    let longest = p.cfl as f64 * p.dx as f64 / p.c as f64;
    let shortest = p.cfl as f64 * p.dx as f64 / (p.c as f64 + 2.0 * 12.4);
    let mut t = 0.0;
    for dt in [1.0 / 240.0, 1.0 / 30.0, 0.25, 1.0] {
        let before = d.stats().substeps_total;
        d.step(dt).unwrap();
        t += dt;
        let s = d.stats();
        let lag = t - s.sim_time_s;
        assert!(
            (-1e-9..longest).contains(&lag),
            "after dt = {dt}: fluid at {} s, clock at {t} s (lag {lag}, substep <= {longest})",
            s.sim_time_s
        );
        assert_eq!(s.substeps_last as u64, s.substeps_total - before);
        assert!(
            (s.substeps_last as f64) <= dt / shortest + 1.0,
            "dt = {dt} took {} substeps",
            s.substeps_last
        );
    }
    let start = d.stats();
    for _ in 0..240 {
        d.step(1.0 / 240.0).unwrap();
    }
    let s = d.stats();
    let taken = s.substeps_total - start.substeps_total;
    assert!(
        (taken as f64) <= 1.0 / shortest + 1.0 && (taken as f64) >= 1.0 / longest - 1.0,
        "240 frames of 1/240 s took {taken} substeps; one second needs {:.0} to {:.0}",
        1.0 / longest,
        1.0 / shortest
    );
    assert!((s.sim_time_s - start.sim_time_s - 1.0).abs() < longest);
}

/// A batch gives each point what a single sample gives, whatever order the
/// batch queries them in; a bad point is named and nothing is returned.
#[test]
fn batch_samples_equal_single_samples() {
    let mut d = still(Dim::Three, 10);
    d.set_global_wind(Vec3::new(6.0, -3.0, 0.0)).unwrap();
    d.step(0.2).unwrap();
    let c = d.center().unwrap();
    let points: Vec<DVec3> = (0..400)
        .map(|k| {
            let t = k as f64;
            DVec3::new(
                c.x + 140.0 * (t * 0.37).sin(),
                c.y + 140.0 * (t * 0.61).cos(),
                -20.0 + (t * 7.3) % 260.0,
            )
        })
        .collect();
    let batch = d.sample_batch(&points).unwrap();
    assert_eq!(batch.len(), points.len());
    let mut sources = std::collections::HashSet::new();
    for (p, b) in points.iter().zip(&batch) {
        assert_eq!(*b, d.sample(*p).unwrap());
        sources.insert(b.source as u32);
    }
    assert!(
        sources.len() >= 3,
        "the points reach several sources: {sources:?}"
    );
    let mut bad = points.clone();
    bad[123].z = f64::NAN;
    let e = d.sample_batch(&bad).unwrap_err();
    assert!(
        e.message.contains("positions[123][2] is NaN"),
        "{}",
        e.message
    );
}

/// Frame-sized moves of the centre skip the neighbour sort unless a particle
/// wrapped: after each of many small moves (wraps among them) the grid still
/// finds exactly the neighbours a brute-force search finds. Parked particles
/// (the pool) are outside every neighbour search, the brute force's too:
/// they keep a place in their column (over flat ground, the lattice's places
/// above the top, among the lid's), within reach of fluid particles.
#[test]
fn small_moves_keep_the_neighbour_grid_exact() {
    let mut d = still(Dim::Three, 8);
    d.set_global_wind(Vec3::new(9.0, 4.0, 0.0)).unwrap();
    d.step(0.1).unwrap();
    let h = d.params().unwrap().kernels.h;
    let brute = |d: &Domain| {
        let (p, g) = (d.particles().unwrap(), d.ghosts().unwrap());
        let (mut total, mut n) = (0usize, 0usize);
        for i in 0..p.pos.len() {
            if p.set[i] != Set::Sph {
                continue;
            }
            n += 1;
            let xi = p.pos[i];
            total += p
                .pos
                .iter()
                .zip(p.set)
                .filter(|&(&xj, &s)| s != Set::Parked && (xi - xj).length_squared() < h * h)
                .count()
                - 1;
            total += g
                .pos
                .iter()
                .filter(|&&xj| (xi - xj).length_squared() < h * h)
                .count();
        }
        total as f64 / n as f64
    };
    let start = d.center().unwrap();
    let mut jumped = 0;
    for k in 1..=60 {
        // 0.37 m a frame along a slant: the footprint edge crosses lattice
        // columns every few dozen frames.
        let before: Vec<f32> = d.particles().unwrap().pos.iter().map(|p| p.x).collect();
        d.set_center(
            start.x + 0.37 * k as f64 * 7.0,
            start.y - 0.37 * k as f64 * 3.0,
        )
        .unwrap();
        let after = d.particles().unwrap();
        jumped += before
            .iter()
            .zip(after.pos)
            .filter(|(a, b)| (**a - b.x).abs() > 1.0)
            .count();
        if k % 6 == 0 {
            let (grid, exact) = (d.mean_neighbours(), brute(&d));
            assert_eq!(
                grid, exact,
                "after move {k}: grid {grid}, brute force {exact}"
            );
        }
    }
    assert!(
        jumped > 0,
        "no particle wrapped: the test did not cross an edge"
    );
}

/// The presets are the settings docs/presets.md measured: the spacing and,
/// for `Accurate`, the smoothing ratio; every other field is the default,
/// and each one is a configuration a domain accepts.
#[test]
fn presets_differ_from_the_defaults_only_where_the_study_chose() {
    use windsph::Preset;
    for (preset, spacing, smoothing) in [
        (Preset::Fast, 30.0, 2.0),
        (Preset::Balanced, 20.0, 2.0),
        (Preset::Accurate, 10.0, 2.5),
    ] {
        let cfg = Config::preset(preset);
        assert_eq!(
            cfg,
            Config {
                particle_spacing_m: spacing,
                smoothing_ratio: smoothing,
                ..Config::default()
            },
            "{preset:?}"
        );
        cfg.validate().unwrap();
    }
    assert_eq!(Config::preset(Preset::Balanced), Config::default());
}
