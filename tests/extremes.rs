//! The extremes a flight simulator meets: calm air and gales, slopes, a cliff
//! and rough ground, spacings from 5 m to 50 m, a domain that stands, circles
//! at 60 m/s or 250 m/s or jumps 2 km, and frames from 1/240 s to a whole
//! second.
//!
//! The matrix: wind {0, 1, 15, 30, 60 m/s along +x, 30 m/s diagonal} ×
//! terrain {flat, 30° slopes, 60° slopes, an 85° cliff 200 m high, rough
//! noise} × spacing {5, 20, 50 m} × motion {static, circling at 60 m/s,
//! circling at 250 m/s, a 2 km jump} × frame {1/240, 1/30, 1 s}: 1080 scenes.
//! CI runs [`sampled`] (39 scenes); the whole matrix:
//!
//! ```text
//! cargo test --release --test extremes -- --ignored --nocapture
//! ```
//!
//! Each scene makes 200 `step` calls of its frame, the centre moved before
//! each, with `max_substeps` = 8 (a frame budget: a 1 s frame is never
//! covered, and at 5 m spacing neither is a 1/30 s one in the strongest
//! winds). After every call: no NaN or infinity in the state, `Budget`
//! exactly when the frame was not covered (then `sim_time_s` advanced by
//! what the substeps covered, less than was asked), otherwise the fluid
//! within one substep of the caller's clock; never another error. After the
//! 200 calls: no particle below the terrain, the particle count and the mass
//! exact, every SPH density within 5% of rest, no particle faster than
//! 3·max(wind, 1 m/s) (the air's own speed: the domain's motion is not in
//! the particles' velocities), and finite samples in, around and above the
//! region and below ground.

use glam::{DVec2, DVec3, Vec3};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{Mutex, OnceLock};
use windsph::{Config, Domain, ErrorKind, HeightField, Set};

const STEPS: usize = 200;
const MAX_SUBSTEPS: u32 = 8;
/// Radius of the circles flown, m.
const CIRCLE_M: f64 = 1000.0;

#[derive(Clone, Copy, Debug, PartialEq)]
enum Terrain {
    Flat,
    /// Ridges whose faces rise at this angle, degrees, to 150 m.
    Slopes(f64),
    /// A plateau 200 m high between 85° cliffs.
    Cliff,
    /// Value noise: heights 0–30 m on a 20 m lattice.
    Rough,
}

#[derive(Clone, Copy, Debug, PartialEq)]
enum Motion {
    Static,
    /// Circling at this ground speed, m/s.
    Circle(f64),
    /// 2 km along x after half the calls.
    Jump,
}

const WINDS: [Vec3; 6] = [
    Vec3::ZERO,
    Vec3::new(1.0, 0.0, 0.0),
    Vec3::new(15.0, 0.0, 0.0),
    Vec3::new(30.0, 0.0, 0.0),
    Vec3::new(60.0, 0.0, 0.0),
    Vec3::new(21.213_203, 21.213_203, 0.0),
];
const TERRAINS: [Terrain; 5] = [
    Terrain::Flat,
    Terrain::Slopes(30.0),
    Terrain::Slopes(60.0),
    Terrain::Cliff,
    Terrain::Rough,
];
const SPACINGS: [f64; 3] = [5.0, 20.0, 50.0];
const MOTIONS: [Motion; 4] = [
    Motion::Static,
    Motion::Circle(60.0),
    Motion::Circle(250.0),
    Motion::Jump,
];
const FRAMES: [f64; 3] = [1.0 / 240.0, 1.0 / 30.0, 1.0];

#[derive(Clone, Copy, Debug)]
struct Scene {
    wind: Vec3,
    terrain: Terrain,
    spacing: f64,
    motion: Motion,
    dt: f64,
}

/// What one scene showed, for the table.
#[derive(Debug, Default)]
struct Outcome {
    budget_calls: usize,
    substeps: u64,
    /// Largest |ρ − ρ0|/ρ0 over SPH particles at the end.
    density_dev: f64,
    /// Where it was: the particle, its density and height above ground.
    density_worst: (u32, f32, f64, DVec3),
    /// SPH particles more than 5% off rest.
    density_off: usize,
    /// Fastest particle over 3·max(wind, 1 m/s) at the end.
    speed_ratio: f64,
    /// The density or speed bound this scene broke.
    bounds: Option<String>,
}

fn matrix() -> Vec<Scene> {
    let mut out = Vec::new();
    for &wind in &WINDS {
        for &terrain in &TERRAINS {
            for &spacing in &SPACINGS {
                for &motion in &MOTIONS {
                    for &dt in &FRAMES {
                        out.push(Scene {
                            wind,
                            terrain,
                            spacing,
                            motion,
                            dt,
                        });
                    }
                }
            }
        }
    }
    out
}

/// CI's subset, 39 scenes: every wind with every terrain (30 scenes), the
/// spacing, motion and frame rotating through their values so that each of
/// their values meets every wind and every terrain, and every spacing meets
/// every motion and every frame (10 of the 12 motion–frame pairs); then the strongest wind
/// at 5 m spacing over the cliff and over flat ground, circling at 250 m/s
/// in 1 s and 1/240 s frames, jumping in 1/30 s frames and standing in 1 s
/// frames.
fn sampled() -> Vec<Scene> {
    let mut out = Vec::new();
    for (w, &wind) in WINDS.iter().enumerate() {
        for (t, &terrain) in TERRAINS.iter().enumerate() {
            out.push(Scene {
                wind,
                terrain,
                spacing: SPACINGS[(w + 2 * t) % 3],
                motion: MOTIONS[(w + t) % 4],
                dt: FRAMES[(w + t) % 3],
            });
        }
    }
    // Over rough ground at 250 m/s a ring particle that had left the region
    // near the ground was laid on the bilinear surface, under the
    // triangulated one (0.01–0.14 m, found by the whole matrix).
    out.push(Scene {
        wind: WINDS[4],
        terrain: Terrain::Rough,
        spacing: 5.0,
        motion: Motion::Circle(250.0),
        dt: 1.0 / 30.0,
    });
    for terrain in [Terrain::Cliff, Terrain::Flat] {
        for (motion, dt) in [
            (Motion::Circle(250.0), 1.0),
            (Motion::Circle(250.0), 1.0 / 240.0),
            (Motion::Jump, 1.0 / 30.0),
            (Motion::Static, 1.0),
        ] {
            out.push(Scene {
                wind: WINDS[4],
                terrain,
                spacing: 5.0,
                motion,
                dt,
            });
        }
    }
    out
}

/// Terrain height at (x, y), m.
fn height(terrain: Terrain, x: f64, y: f64) -> f64 {
    match terrain {
        Terrain::Flat => 0.0,
        Terrain::Slopes(deg) => {
            let rise = deg.to_radians().tan();
            let period = 2.0 * 150.0 / rise;
            let s = x.rem_euclid(period);
            rise * s.min(period - s)
        }
        Terrain::Cliff => {
            let rise = 85f64.to_radians().tan();
            let s = x.rem_euclid(800.0);
            if s < 400.0 {
                (rise * s).min(200.0)
            } else {
                (200.0 - rise * (s - 400.0)).max(0.0)
            }
        }
        Terrain::Rough => {
            // Pseudo-random lattice values, bilinearly blended.
            let node = |i: i64, j: i64| {
                let mut h = (i as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15)
                    ^ (j as u64).wrapping_mul(0xC2B2_AE3D_27D4_EB4F);
                h ^= h >> 29;
                h = h.wrapping_mul(0xBF58_476D_1CE4_E5B9);
                h ^= h >> 32;
                30.0 * (h >> 11) as f64 / (1u64 << 53) as f64
            };
            let (u, v) = (x / 20.0, y / 20.0);
            let (i, j) = (u.floor(), v.floor());
            let (fu, fv) = (u - i, v - j);
            let (i, j) = (i as i64, j as i64);
            let a = node(i, j) + (node(i + 1, j) - node(i, j)) * fu;
            let b = node(i, j + 1) + (node(i + 1, j + 1) - node(i, j + 1)) * fu;
            a + (b - a) * fv
        }
    }
}

/// The terrain's height field: 5 m cells over ±1700 m, room for the circles,
/// the jump and the largest domain.
fn heightfield(terrain: Terrain) -> HeightField {
    // Built once for all scenes and threads, in the order of TERRAINS.
    static ALL: OnceLock<Vec<HeightField>> = OnceLock::new();
    let all = ALL.get_or_init(|| {
        TERRAINS
            .iter()
            .map(|&t| {
                HeightField::from_fn(681, 681, 5.0, -1700.0, -1700.0, |x, y| height(t, x, y))
                    .unwrap()
            })
            .collect()
    });
    all[TERRAINS.iter().position(|&t| t == terrain).unwrap()].clone()
}

/// The centre before call `k` (the caller's clock at its start is k·dt).
fn center(motion: Motion, k: usize, dt: f64) -> DVec2 {
    match motion {
        Motion::Static => DVec2::ZERO,
        Motion::Circle(speed) => {
            let angle = speed * k as f64 * dt / CIRCLE_M;
            CIRCLE_M * DVec2::new(angle.cos(), angle.sin())
        }
        Motion::Jump if k < STEPS / 2 => DVec2::new(-1000.0, 0.0),
        Motion::Jump => DVec2::new(1000.0, 0.0),
    }
}

fn finite_state(d: &Domain) -> Result<(), String> {
    let p = d.particles().unwrap();
    for i in 0..p.pos.len() {
        if !(p.pos[i].is_finite() && p.vel[i].is_finite() && p.density[i].is_finite()) {
            return Err(format!("particle {} is not finite", p.id[i]));
        }
    }
    if !d.ghosts().unwrap().pos.iter().all(|g| g.is_finite()) {
        return Err("a ghost is not finite".into());
    }
    let s = d.stats();
    let stats = [
        s.sim_time_s,
        s.density_min,
        s.density_mean,
        s.density_max,
        s.max_speed_mps,
        s.total_mass_kg,
    ];
    if !stats.iter().all(|v| v.is_finite()) {
        return Err(format!("statistics not finite: {s:?}"));
    }
    Ok(())
}

fn run(scene: &Scene) -> Result<Outcome, String> {
    let mut cfg = Config::default();
    cfg.particle_spacing_m = scene.spacing;
    cfg.half_extent_x_m = 6.0 * scene.spacing;
    cfg.half_extent_y_m = 6.0 * scene.spacing;
    cfg.height_m = 6.0 * scene.spacing;
    cfg.max_substeps = MAX_SUBSTEPS;
    cfg.threads = 1;
    let mut d = Domain::new(cfg).unwrap();
    d.load_heightmap(heightfield(scene.terrain)).unwrap();
    let c = center(scene.motion, 0, scene.dt);
    d.set_center(c.x, c.y).unwrap();
    d.set_global_wind(scene.wind).unwrap();
    let start = d.stats();
    let count = |s: &windsph::Stats| {
        s.sph_particles + s.inflow_particles + s.lid_particles + s.pool_particles
    };
    let rest = d.config().rest_density_kgm3;
    let longest_substep = d.params().unwrap().courant_dt(0.0);

    let mut out = Outcome::default();
    // The caller's time that the fluid has not covered yet.
    let mut behind = 0.0f64;
    for k in 0..STEPS {
        let c = center(scene.motion, k, scene.dt);
        d.set_center(c.x, c.y)
            .map_err(|e| format!("call {k}: set_center: {e}"))?;
        let before = d.stats().sim_time_s;
        let result = d.step(scene.dt);
        let s = d.stats();
        finite_state(&d).map_err(|e| format!("call {k}: {e}"))?;
        let advanced = s.sim_time_s - before;
        // Sums of substeps against the clock: a few ulps of the time so far.
        let slack = 1e-12 * (1.0 + s.sim_time_s);
        match result {
            Ok(()) => {
                behind += scene.dt - advanced;
                if s.substeps_last > MAX_SUBSTEPS
                    || behind < -slack
                    || behind > longest_substep + slack
                {
                    return Err(format!(
                        "call {k}: Ok after {} substeps, the fluid {behind} s behind the clock",
                        s.substeps_last
                    ));
                }
            }
            Err(e) if e.kind == ErrorKind::Budget => {
                out.budget_calls += 1;
                if s.substeps_last != MAX_SUBSTEPS
                    || advanced <= 0.0
                    || advanced >= behind + scene.dt
                {
                    return Err(format!(
                        "call {k}: Budget after {} substeps covering {advanced} s of {} s",
                        s.substeps_last,
                        behind + scene.dt
                    ));
                }
                behind = 0.0;
            }
            Err(e) => return Err(format!("call {k}: {e}")),
        }
        out.substeps += s.substeps_last as u64;
    }

    let s = d.stats();
    if count(&s) != count(&start) || s.total_mass_kg != start.total_mass_kg {
        return Err(format!(
            "particles {} → {}, mass {} → {} kg",
            count(&start),
            count(&s),
            start.total_mass_kg,
            s.total_mass_kg
        ));
    }
    let p = d.particles().unwrap();
    let t = d.terrain().unwrap();
    let bound = 3.0 * scene.wind.length().max(1.0);
    for i in 0..p.pos.len() {
        let w = p.world(i);
        let ground = t.solid_height(w.x, w.y);
        // Positions are f32: allow the rounding of the height itself.
        if w.z < ground - 4.0 * f32::EPSILON as f64 * ground.abs().max(1.0) {
            return Err(format!(
                "particle {} is {:.3} m below the terrain",
                p.id[i],
                ground - w.z
            ));
        }
        let speed = p.vel[i].length();
        out.speed_ratio = out.speed_ratio.max((speed / bound) as f64);
        if p.set[i] == Set::Sph {
            let dev = (p.density[i] as f64 - rest).abs() / rest;
            out.density_off += usize::from(dev > 0.05);
            if dev > out.density_dev {
                out.density_dev = dev;
                out.density_worst = (p.id[i], p.density[i], w.z - ground, w);
            }
        }
    }
    let (id, rho, agl, at) = out.density_worst;
    let mut broken = Vec::new();
    if out.density_dev > 0.05 {
        broken.push(format!(
            "density {:.1}% off rest: {} SPH particles beyond 5%, the worst {id} at {rho} kg/m³, {agl:.2} m above ground at ({:.1}, {:.1}, {:.1})",
            100.0 * out.density_dev,
            out.density_off,
            at.x,
            at.y,
            at.z
        ));
    }
    if out.speed_ratio > 1.0 {
        broken.push(format!(
            "a particle at {:.1} m/s, against the bound {bound} m/s",
            out.speed_ratio * bound as f64
        ));
    }
    if !broken.is_empty() {
        out.bounds = Some(broken.join("; "));
    }

    // Samples in, around and above the region, and below ground.
    let c = d.center().unwrap();
    let (half, top) = (9.0 * scene.spacing, 8.0 * scene.spacing);
    let mut points = Vec::new();
    for i in 0..9 {
        for j in 0..9 {
            let (x, y) = (
                c.x - half + i as f64 * half / 4.0,
                c.y - half + j as f64 * half / 4.0,
            );
            let g = t.height(x, y);
            for z in [-10.0, 0.5, 0.25 * top, 0.5 * top, top, 2.0 * top] {
                points.push(DVec3::new(x, y, g + z));
            }
        }
    }
    for (i, s) in d
        .sample_batch(&points)
        .map_err(|e| e.to_string())?
        .iter()
        .enumerate()
    {
        let finite = s.wind.is_finite()
            && s.density.is_finite()
            && s.turbulence.is_finite()
            && s.gradient.iter().all(|g| g.is_finite());
        if !finite {
            return Err(format!("sample at {:?} is not finite: {s:?}", points[i]));
        }
    }
    Ok(out)
}

/// Runs the scenes on every core, one thread each, and fails with every
/// scene that broke a check.
fn run_all(scenes: &[Scene]) {
    let clock = std::time::Instant::now();
    let next = AtomicUsize::new(0);
    let results: Mutex<Vec<(usize, Result<Outcome, String>)>> = Mutex::new(Vec::new());
    let workers = std::thread::available_parallelism().map_or(1, |n| n.get());
    std::thread::scope(|s| {
        for _ in 0..workers {
            s.spawn(|| loop {
                let i = next.fetch_add(1, Ordering::Relaxed);
                let Some(scene) = scenes.get(i) else { break };
                let r = run(scene);
                results.lock().unwrap().push((i, r));
            });
        }
    });
    let mut results = results.into_inner().unwrap();
    results.sort_by_key(|r| r.0);
    let mut failed = Vec::new();
    let (mut worst_density, mut worst_speed, mut budget, mut substeps) = (0.0f64, 0.0f64, 0, 0);
    // Scenes and failures by each factor's value, to see which extremes break.
    let mut tally: Vec<(String, usize, usize)> = Vec::new();
    for (i, r) in &results {
        let sc = &scenes[*i];
        let broke = match r {
            Ok(o) => {
                worst_density = worst_density.max(o.density_dev);
                worst_speed = worst_speed.max(o.speed_ratio);
                budget += o.budget_calls;
                substeps += o.substeps;
                if let Some(e) = &o.bounds {
                    failed.push(format!("{sc:?}: {e}"));
                }
                o.bounds.is_some()
            }
            Err(e) => {
                failed.push(format!("{sc:?}: {e}"));
                true
            }
        };
        let keys = [
            format!("wind {:?}", sc.wind.to_array()),
            format!("terrain {:?}", sc.terrain),
            format!("spacing {} m", sc.spacing),
            format!("motion {:?}", sc.motion),
            format!("frame {:.4} s", sc.dt),
        ];
        for key in keys {
            let pos = tally.iter().position(|t| t.0 == key).unwrap_or_else(|| {
                tally.push((key.clone(), 0, 0));
                tally.len() - 1
            });
            tally[pos].1 += 1;
            tally[pos].2 += usize::from(broke);
        }
    }
    println!(
        "{} scenes in {:.0} s: {} broke a check; worst density {:.2}% off rest, fastest particle {:.2} of its bound; {budget} of {} calls over budget, {substeps} substeps",
        scenes.len(),
        clock.elapsed().as_secs_f64(),
        failed.len(),
        100.0 * worst_density,
        worst_speed,
        scenes.len() * STEPS
    );
    for (key, n, bad) in &tally {
        println!("{key}: {bad} of {n} broke a check");
    }
    assert!(failed.is_empty(), "{}", failed.join("\n"));
}

/// CI: every check on every sampled scene, the density and speed bounds
/// included.
#[test]
fn sampled_scenes_hold_at_the_extremes() {
    run_all(&sampled());
}

#[test]
#[ignore = "the whole matrix, 1080 scenes: cargo test --release --test extremes -- --ignored --nocapture"]
fn every_scene_holds_at_the_extremes() {
    run_all(&matrix());
}
