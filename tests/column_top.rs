//! The column's top: the fluid's ground continued upward to `height_m` as
//! potential flow displaces a streamline (`terrain::ColumnTop`), and the wind
//! sampled across it and across the ring's outer edge (docs/physics.md, "The
//! column's top").

mod common;

use common::*;
use glam::{DVec3, Vec3};
use windsph::{Config, Dim, Domain, Flags, HeightField, Preset, Source};

/// Mean u/U 40 m and 150 m above the crest of a 2D Gaussian ridge
/// h = 150·exp(−(x/200 m)²), 10 m spacing, region ±800 m, 12 m/s, defaults
/// otherwise, over 40–80 s of flow (sampled every 0.5 s).
fn ridge_speed_up(height_m: f64) -> (f64, f64) {
    let mut cfg = Config::default();
    cfg.dim = Dim::Two;
    cfg.particle_spacing_m = 10.0;
    cfg.half_extent_x_m = 800.0;
    cfg.height_m = height_m;
    let mut d = Domain::new(cfg).unwrap();
    let ridge = HeightField::from_fn(1201, 1, 10.0, -6000.0, 0.0, |x, _| {
        150.0 * (-(x / 200.0f64).powi(2)).exp()
    })
    .unwrap();
    d.load_heightmap(ridge).unwrap();
    d.set_global_wind(Vec3::new(12.0, 0.0, 0.0)).unwrap();
    d.step(40.0).unwrap();
    let (mut low, mut high, mut n) = (0.0, 0.0, 0);
    for _ in 0..80 {
        d.step(0.5).unwrap();
        let at = |z: f64| {
            let s = d.sample(DVec3::new(0.0, 0.0, z)).unwrap();
            assert_eq!(s.source, Source::Sph, "{z} m over the crest");
            s.wind.x as f64 / 12.0
        };
        low += at(190.0);
        high += at(300.0);
        n += 1;
    }
    (low / n as f64, high / n as f64)
}

/// The default 300 m column gives the crest the speed-up of a 2000 m one,
/// whose top, more than ten ridge half-widths up, is flat to within
/// 150·exp(−2π·2000/λ) of the ground's mean for every wavelength λ the ridge
/// has (under 1 mm for λ ≤ 1300 m): it stands for the open atmosphere. The
/// bound is the 5% of the contract's target; it is some 15% of the speed-up
/// 40 m up (potential flow gives 1.58 U there) and 25% of it at 150 m. A top
/// that copies the terrain misses it threefold: 1.273 against 1.491 at 40 m
/// and 0.965 against 1.322 at 150 m (docs/physics.md).
#[test]
fn the_default_column_gives_the_crest_the_speed_up_of_a_tall_one() {
    let (low, high) = ridge_speed_up(300.0);
    let (low_tall, high_tall) = ridge_speed_up(2000.0);
    println!(
        "u/U over the crest, 300 m column: {low:.3} (40 m), {high:.3} (150 m); \
         2000 m column: {low_tall:.3}, {high_tall:.3}"
    );
    for (name, a, b) in [("40 m", low, low_tall), ("150 m", high, high_tall)] {
        let off = (a - b).abs() / b;
        assert!(
            off < 0.05,
            "{name} above the crest: {a:.3} U under 300 m, {b:.3} U under 2000 m ({:.1}% off)",
            100.0 * off
        );
    }
    // Both faster than the wind aloft: the crest speeds the flow up.
    assert!(low > 1.2 && high > 1.1, "{low} / {high}");
}

/// The largest change of the sampled wind between neighbouring points of
/// `points` (1 m apart), with where it happened.
fn biggest_jump(d: &Domain, points: impl Iterator<Item = DVec3>) -> (f32, DVec3) {
    let mut last: Option<Vec3> = None;
    let mut worst = (0.0f32, DVec3::ZERO);
    for p in points {
        let s = d.sample(p).unwrap();
        if let Some(l) = last {
            let j = (s.wind - l).length();
            if j > worst.0 {
                worst = (j, p);
            }
        }
        last = Some(s.wind);
    }
    worst
}

/// On `pine` (FAST and BALANCED, after the flow has developed) the wind has
/// no edges: walking vertical lines from 2 m to 900 m above the ground over
/// the windward slope, the crest and the lee (through the SPH region, the
/// column's top, the lid and the flow above it), and horizontal lines 1 m a
/// step along x and along y from inside the region across the ring's outer
/// edge to 300 m beyond it, at 50 m and 250 m above the ground, no sample
/// differs from the one 1 m before it by more than 0.5 m/s. The flow itself
/// changes by far less within 1 m (its strongest gradient away from the
/// ground, the crest's speed-up of some 6 m/s over 200 m, is 0.03 1/s); a
/// top that stops the fluid's wind dead, or a ring edge that steps to the
/// global wind, jumps by metres per second (4.0 to 0 m/s at the old top).
/// And above the windward slope the vertical wind decays with height, as
/// over a hill in the open atmosphere: each band's mean below the one
/// under it, the highest under 0.5 m/s. On the way, after every second, the
/// bounds of [`pine_fast_stays_within_bounds_for_300_s`]: no SPH density
/// beyond ±10% of rest (the lid taking the ring's lattice right at the
/// region's downwind edge put the topmost SPH particle next to it 14% off
/// at second 8) and no particle faster than 3 U.
#[test]
fn pine_samples_have_no_edges_and_the_lift_decays_with_height() {
    for (preset, seconds) in [(Preset::Fast, 40), (Preset::Balanced, 20)] {
        let (mut d, crest, toward) = pine(Config::preset(preset));
        let rest = d.config().rest_density_kgm3;
        for t in 1..=seconds {
            d.step(1.0).unwrap();
            let s = d.stats();
            assert!(
                s.density_min > 0.9 * rest && s.density_max < 1.1 * rest,
                "{preset:?}, second {t}: densities {}..{} kg/m³",
                s.density_min,
                s.density_max
            );
            assert!(
                s.max_speed_mps < 3.0 * 12.0,
                "{preset:?}, second {t}: a particle at {} m/s",
                s.max_speed_mps
            );
        }
        let ground = |x: f64, y: f64| d.terrain_height(x, y).unwrap();
        let along = |a: f64| {
            DVec3::new(
                crest.x + a * toward.x as f64,
                crest.y + a * toward.y as f64,
                0.0,
            )
        };
        let mut worst = (0.0f32, DVec3::ZERO, "");
        for a in [-250.0, 0.0, 300.0] {
            let p = along(a);
            let g = ground(p.x, p.y);
            let (j, at) = biggest_jump(
                &d,
                (0..900).map(|k| DVec3::new(p.x, p.y, g + 2.0 + k as f64)),
            );
            if j > worst.0 {
                worst = (j, at, "vertical");
            }
        }
        let foot = d.region().foot;
        let c = d.center().unwrap();
        for agl in [50.0, 250.0] {
            // West (upwind) and south edges along x and y, east and north
            // (downwind) too.
            for (dx, dy) in [(-1.0, 0.0), (1.0, 0.0), (0.0, -1.0), (0.0, 1.0)] {
                let start = if dx != 0.0 {
                    foot.x as f64
                } else {
                    foot.y as f64
                } - 300.0;
                let line = (0..600).map(|k| {
                    let r = start + k as f64;
                    let (x, y) = (c.x + dx * r, c.y + dy * r);
                    DVec3::new(x, y, ground(x, y) + agl)
                });
                let (j, at) = biggest_jump(&d, line);
                if j > worst.0 {
                    worst = (j, at, "horizontal");
                }
            }
        }
        // Vertical wind above the windward slope by bands of height.
        let p = along(-250.0);
        let g = ground(p.x, p.y);
        let band = |lo: f64, hi: f64| {
            let n = (hi - lo) as usize / 5;
            (0..n)
                .map(|k| {
                    d.sample(DVec3::new(p.x, p.y, g + lo + 5.0 * k as f64))
                        .unwrap()
                        .wind
                        .z as f64
                })
                .sum::<f64>()
                / n as f64
        };
        let bands = [
            band(10.0, 60.0),
            band(150.0, 250.0),
            band(400.0, 500.0),
            band(700.0, 900.0),
        ];
        println!(
            "{preset:?} after {seconds} s: biggest 1 m jump {:.3} m/s ({} line, at {:.0?}, {:.0} m over the ground); \
             w over the windward slope by height (10–60, 150–250, 400–500, 700–900 m): {:.2?} m/s",
            worst.0,
            worst.2,
            worst.1,
            worst.1.z - ground(worst.1.x, worst.1.y),
            bands
        );
        assert!(
            worst.0 <= 0.5,
            "{preset:?}: a sample jumps by {} m/s within 1 m",
            worst.0
        );
        assert!(
            bands[0] > 0.5,
            "{preset:?}: no lift over the windward slope: {bands:?}"
        );
        for k in 1..bands.len() {
            assert!(
                bands[k] < bands[k - 1],
                "{preset:?}: w does not decay with height: {bands:?}"
            );
        }
        assert!(bands[3].abs() < 0.5, "{preset:?}: {bands:?}");
    }
}

/// With the boundary layer each lattice layer of the ring moves at its own
/// speed, so the lid over a ring column (which continues the lattice of the
/// column at its own place) and the column's top particle need not agree on
/// how many layers the column holds where it gains or loses one. A ring
/// particle entering the region with a lid half a spacing or less away goes
/// to the pool instead, and a lid near the region does not drop a layer
/// onto air that has entered: before, on `pine` under FAST the topmost
/// particle entering at the upwind edge met a lid 2.6 m away 0.24 s into
/// the run (19% over rest density) and reached 330 m/s, faster than sound.
/// Checked after every substep of the first 10 s, where that happened twice
/// (0.24 s and 4.7 s): no particle beyond a Mach number of √0.1 = 0.32 of
/// the sound speed (`Params::c`), the speed at which a weakly
/// compressible fluid's density is off by the ±10% that the other pine
/// checks allow (δρ/ρ ~ Ma²). Measured: fastest 37.82 m/s (34.37 while the
/// artificial viscosity was added to the eddy viscosity). The ±10% density
/// bound itself is not met with the boundary layer (0.89–1.43 kg/m³ over
/// 55 s; docs/physics.md, "Known limits").
#[test]
fn pine_with_the_boundary_layer_enters_no_particle_onto_the_lid() {
    let mut cfg = Config::preset(Preset::Fast);
    cfg.flags = cfg.flags.with(Flags::BOUNDARY_LAYER, true);
    let (mut d, _, _) = pine(cfg);
    let c = d.params().unwrap().c as f64;
    let bound = 0.1f64.sqrt() * c;
    let (mut t, mut fastest) = (0.0, 0.0f64);
    while t < 10.0 {
        t += d.substep(1.0).unwrap();
        let v = d.stats().max_speed_mps;
        fastest = fastest.max(v);
        assert!(
            v < bound,
            "at {t:.3} s a particle at {v:.1} m/s (bound {bound:.1})"
        );
    }
    println!("pine, FAST, boundary layer, 10 s: fastest {fastest:.2} m/s");
}

/// The top through the API: flat ground gives a column `height_m` deep;
/// over `ridge2d`'s ridge (150 m high, 300 m half-width) under the default
/// 300 m column the top is lifted above the crest by less than the ridge
/// (a hill narrower than the column leaves it nearly flat), by more than
/// nothing, and stays above the ground by at least half the column.
#[test]
fn the_column_top_follows_broad_terrain_and_flattens_over_narrow_hills() {
    let mut cfg = Config::default();
    cfg.dim = Dim::Two;
    cfg.particle_spacing_m = 10.0;
    cfg.half_extent_x_m = 600.0;
    let mut flat_d = Domain::new(cfg.clone()).unwrap();
    flat_d.load_heightmap(flat()).unwrap();
    for x in [-500.0, 0.0, 300.0] {
        let top = flat_d.column_top_at(x, 0.0).unwrap();
        assert!(
            (top - 300.0).abs() < 1e-3,
            "flat ground: top {top} at x {x}"
        );
    }
    let d = ridge2d();
    let far = d.column_top_at(-590.0, 0.0).unwrap() - d.terrain_height(-590.0, 0.0).unwrap();
    let crest_ground = d.terrain_height(0.0, 0.0).unwrap();
    let over = d.column_top_at(0.0, 0.0).unwrap() - crest_ground;
    let lift = d.column_top_at(0.0, 0.0).unwrap() - d.column_top_at(-590.0, 0.0).unwrap();
    println!("ridge2d: column {far:.1} m deep far upwind, {over:.1} m over the crest; top lifted {lift:.1} m");
    assert!(lift > 0.0 && lift < crest_ground - d.terrain_height(-590.0, 0.0).unwrap());
    assert!(over >= 150.0, "{over}");
    assert!(d.column_top_at(f64::NAN, 0.0).is_err());
}

/// `pine` under `FAST` for 300 s of flow: no SPH particle ever faster than
/// three times the wind (36 m/s; the crest's speed-up is some 1.5 U) and no
/// SPH density outside ±10% of rest, checked after every second, with every
/// step `Ok`. Behind `--ignored`: about 7 minutes on two cores (CI checks
/// the same bounds over the first 40 s, in
/// [`pine_samples_have_no_edges_and_the_lift_decays_with_height`]).
/// Measured: fastest 21.46 m/s, densities 1.134–1.260 kg/m³ (rest 1.225);
/// with the lid taking the ring's lattice right at the region's edge, a
/// single particle next to the downwind edge read 1.055 kg/m³ at second 8.
#[test]
#[ignore = "300 s of pine under FAST, about 7 minutes on two cores: cargo test --release --test column_top -- --ignored --nocapture"]
fn pine_fast_stays_within_bounds_for_300_s() {
    let (mut d, _, _) = pine(Config::preset(Preset::Fast));
    let rest = d.config().rest_density_kgm3;
    let (mut fastest, mut lo, mut hi) = (0.0f64, f64::MAX, f64::MIN);
    for t in 1..=300 {
        d.step(1.0).unwrap_or_else(|e| panic!("second {t}: {e}"));
        let s = d.stats();
        fastest = fastest.max(s.max_speed_mps);
        lo = lo.min(s.density_min);
        hi = hi.max(s.density_max);
        assert!(
            s.max_speed_mps < 3.0 * 12.0,
            "second {t}: a particle at {} m/s",
            s.max_speed_mps
        );
        assert!(
            s.density_min > 0.9 * rest && s.density_max < 1.1 * rest,
            "second {t}: densities {}..{} kg/m³",
            s.density_min,
            s.density_max
        );
    }
    println!("pine, FAST, 300 s: fastest {fastest:.2} m/s, densities {lo:.4}..{hi:.4} kg/m³");
}
