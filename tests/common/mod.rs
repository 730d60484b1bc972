//! Reference scenes of docs/DESIGN (ridge2d, ridge3d, still, pine) for the tests.
#![allow(dead_code)]

use glam::{DVec3, Vec3};
use windsph::{Config, Dim, Domain, HeightField, Set, Solver, Source};

/// Gaussian ridge h(x) = 150·exp(−(x/300)²) m.
pub fn ridge_height(x: f64) -> f64 {
    150.0 * (-(x / 300.0) * (x / 300.0)).exp()
}

/// The ridge as a height field, 10 m cells, wide enough for a 2 km move.
pub fn ridge_terrain(two_d: bool) -> HeightField {
    let rows = if two_d { 2 } else { 801 };
    HeightField::from_fn(801, rows, 10.0, -4000.0, -4000.0, |x, _| ridge_height(x)).unwrap()
}

/// `ridge2d`: 2D, wind 15 m/s along +x, spacing 10 m, region 1200 m × 300 m.
pub fn ridge2d() -> Domain {
    ridge2d_with(Solver::Wcsph)
}

/// `ridge2d` with the given solver.
pub fn ridge2d_with(solver: Solver) -> Domain {
    let mut cfg = Config::default();
    cfg.solver = solver;
    cfg.dim = Dim::Two;
    cfg.particle_spacing_m = 10.0;
    cfg.half_extent_x_m = 600.0;
    cfg.height_m = 300.0;
    let mut d = Domain::new(cfg).unwrap();
    d.load_heightmap(ridge_terrain(true)).unwrap();
    d.set_center(0.0, 0.0).unwrap();
    d.set_global_wind(Vec3::new(15.0, 0.0, 0.0)).unwrap();
    d
}

/// `ridge3d`: the ridge extended along y, region 1000 m × 1000 m × 300 m, spacing 20 m.
pub fn ridge3d(wind: Vec3) -> Domain {
    ridge3d_with(Solver::Wcsph, wind)
}

/// `ridge3d` with the given solver.
pub fn ridge3d_with(solver: Solver, wind: Vec3) -> Domain {
    let mut cfg = Config::default();
    cfg.solver = solver;
    let mut d = Domain::new(cfg).unwrap();
    d.load_heightmap(ridge_terrain(false)).unwrap();
    d.set_center(0.0, 0.0).unwrap();
    d.set_global_wind(wind).unwrap();
    d
}

/// Flat ground at 0 m, large enough for any test domain.
pub fn flat() -> HeightField {
    HeightField::new(vec![0.0; 4], 2, 2, 20_000.0, 20_000.0, -10_000.0, -10_000.0).unwrap()
}

/// The `still` scene: flat ground, no wind, an n×n (2D) or n×n×n (3D)
/// block of SPH particles filling a 200 m box.
pub fn still(dim: Dim, n: usize) -> Domain {
    still_with(dim, n, Config::default().flags)
}

/// The `still` scene with the given flags.
pub fn still_with(dim: Dim, n: usize, flags: windsph::Flags) -> Domain {
    let size = 200.0;
    let mut cfg = Config::default();
    cfg.flags = flags;
    cfg.dim = dim;
    cfg.particle_spacing_m = size / n as f64;
    cfg.half_extent_x_m = size / 2.0;
    cfg.half_extent_y_m = size / 2.0;
    cfg.height_m = size;
    let mut d = Domain::new(cfg).unwrap();
    d.load_heightmap(flat()).unwrap();
    d
}

/// Volume of the SPH particles' bounding box (area in 2D), each particle
/// counted as a cell of one spacing: n^d·Δ^d for the initial lattice.
pub fn bbox_volume(d: &Domain) -> f64 {
    let p = d.particles().unwrap();
    let dx = d.config().particle_spacing_m as f32;
    let (mut lo, mut hi) = (Vec3::splat(f32::MAX), Vec3::splat(f32::MIN));
    for i in 0..p.pos.len() {
        if p.set[i] == Set::Sph {
            lo = lo.min(p.pos[i]);
            hi = hi.max(p.pos[i]);
        }
    }
    let e = (hi - lo + Vec3::splat(dx)).as_dvec3();
    match d.config().dim {
        Dim::Two => e.x * e.z,
        Dim::Three => e.x * e.y * e.z,
    }
}

/// Lowest height of any fluid particle above the terrain (negative = below).
pub fn min_clearance(d: &Domain) -> f64 {
    let p = d.particles().unwrap();
    let t = d.terrain().unwrap();
    (0..p.pos.len())
        .map(|i| {
            let w = p.world(i);
            w.z - t.height(
                w.x,
                if d.config().dim == Dim::Two {
                    d.center().unwrap().y
                } else {
                    w.y
                },
            )
        })
        .fold(f64::MAX, f64::min)
}

/// Every particle's position and velocity as bits, by id: for comparisons
/// to the bit.
pub fn state_bits(d: &Domain) -> Vec<(u32, [u32; 6])> {
    let p = d.particles().unwrap();
    let mut out: Vec<(u32, [u32; 6])> = (0..p.pos.len())
        .map(|i| {
            let (x, v) = (p.pos[i], p.vel[i]);
            (p.id[i], [x.x, x.y, x.z, v.x, v.y, v.z].map(f32::to_bits))
        })
        .collect();
    out.sort_unstable_by_key(|e| e.0);
    out
}

/// The `pine` scene on the bundled DEM (`cfg` with its region set to
/// 1500 m × 1500 m): centred on the crest at 36.652° N, 84.166° W, wind
/// 12 m/s from 315°. Returns the domain, the crest (local) and the unit
/// vector the wind blows toward.
pub fn pine(mut cfg: Config) -> (Domain, DVec3, Vec3) {
    cfg.half_extent_x_m = 750.0;
    cfg.half_extent_y_m = 750.0;
    let mut d = Domain::new(cfg).unwrap();
    d.load_heightmap_file(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/data/jacksboro_fault_dem.asc"
    ))
    .unwrap();
    let crest = d.geo_to_local(36.652, -84.166, 0.0).unwrap();
    d.set_center(crest.x, crest.y).unwrap();
    let toward = Vec3::new(1.0, -1.0, 0.0).normalize();
    d.set_global_wind(toward * 12.0).unwrap();
    (d, crest, toward)
}

/// The wind 50 m above ground at `along_wind` metres downwind of the crest
/// on `pine`, and the terrain's rise per metre downwind there.
pub fn pine_wind(d: &Domain, crest: DVec3, toward: Vec3, along_wind: f64) -> (Vec3, f64) {
    let p = DVec3::new(
        crest.x + along_wind * toward.x as f64,
        crest.y + along_wind * toward.y as f64,
        0.0,
    );
    let g = d.terrain_height(p.x, p.y).unwrap();
    let (x1, y1) = (p.x + toward.x as f64, p.y + toward.y as f64);
    let slope = d.terrain_height(x1, y1).unwrap() - g;
    let s = d.sample(DVec3::new(p.x, p.y, g + 50.0)).unwrap();
    assert_eq!(s.source, Source::Sph);
    (s.wind, slope)
}

/// What `pine` must show after its flow has developed (the bounds of
/// tests/pine.rs, for either solver): mass `mass` kept exactly, no particle
/// below the terrain, no speed beyond 3 U; 50 m above ground, air rising on
/// the windward slope at least half as fast as U·slope (the slope rises by
/// about 0.36 toward the crest; a ridge some 500 m wide decays the surface
/// value that far up), sinking down the lee slope, and faster than U over the
/// crest. Returns (windward w, its slope, lee w, its slope, crest speed).
pub fn check_pine_flow(
    d: &Domain,
    crest: DVec3,
    toward: Vec3,
    mass: f64,
) -> (f32, f64, f32, f64, f32) {
    let u = 12.0f32;
    let s = d.stats();
    assert_eq!(s.total_mass_kg, mass);
    assert!(min_clearance(d) >= 0.0, "a particle is below the terrain");
    assert!(
        s.max_speed_mps < 3.0 * u as f64,
        "max speed {}",
        s.max_speed_mps
    );
    let at = |along_wind: f64| pine_wind(d, crest, toward, along_wind);
    let (w_up, slope_up) = at(-250.0);
    assert!(slope_up > 0.2, "windward slope {slope_up}");
    assert!(
        w_up.z as f64 > 0.5 * u as f64 * slope_up,
        "windward w = {} m/s, slope {slope_up:.2}",
        w_up.z
    );
    let (w_lee, slope_lee) = at(500.0);
    assert!(slope_lee < -0.1, "lee slope {slope_lee}");
    assert!(w_lee.z < 0.0, "lee w = {} m/s", w_lee.z);
    let speed = at(100.0).0.truncate().length();
    assert!(speed > u, "crest speed {speed} m/s");
    (w_up.z, slope_up, w_lee.z, slope_lee, speed)
}
