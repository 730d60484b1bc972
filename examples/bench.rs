//! Throughput table: for each scene and thread count, the SPH particle-steps
//! per second, the real-time factor, neighbours per particle and heap bytes
//! per particle (all sets counted); for `pine`, the cost of a sample (a
//! batch of 10 000 random points, with every field and with the wind alone)
//! and of the force on 32 probes, on one thread.
//!
//!     cargo run --release --example bench            # every scene
//!     cargo run --release --example bench -- quick   # without the 1M box
//!     cargo run --release --example bench -- quick pine   # scenes whose name has "pine"
//!     cargo run --release --example bench -- flags   # each optional flag's cost per substep
//!     cargo run --release --example bench -- developed [fast|balanced]   # pine's developed flow
//!     cargo run --release --example bench -- skin [fast|balanced]   # how long a list with a skin would serve
//!     cargo run --release --example bench -- moving   # the FDM demo's load: fixed, then following an aircraft
//!     cargo run --release --example bench -- fingerprint   # a hash of pine's state after 300 substeps
//!     cargo run --release --example bench -- resume fast 5   # 5 substeps from pine's developed flow (saved once)
//!     cargo run --release --example bench -- spinup fast 90   # seconds of flow pine needs to settle from the uniform wind

use std::time::Instant;
use windsph::ffi::*;
use windsph::glam::{DVec3, Vec3};
use windsph::sph::simd::{self, Isa};
use windsph::{Config, Domain, Flags, HeightField, Preset, Set, Solver};

const DEM: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/data/jacksboro_fault_dem.asc");

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(|a, b| a.total_cmp(b));
    v[v.len() / 2]
}

/// A scene: its configuration, terrain loader and wind.
struct Scene {
    name: String,
    cfg: Config,
    load: fn(&mut Domain),
    wind: Vec3,
}

fn flat(d: &mut Domain) {
    let hf =
        HeightField::new(vec![0.0; 4], 2, 2, 20_000.0, 20_000.0, -10_000.0, -10_000.0).unwrap();
    d.load_heightmap(hf).unwrap();
}

fn ridge(d: &mut Domain) {
    let hf = HeightField::from_fn(161, 161, 12.5, -1000.0, -1000.0, |x, _| {
        150.0 * (-(x / 300.0).powi(2)).exp()
    })
    .unwrap();
    d.load_heightmap(hf).unwrap();
}

fn pine(d: &mut Domain) {
    d.load_heightmap_file(DEM).unwrap();
    let c = d.geo_to_local(36.652, -84.166, 0.0).unwrap();
    d.set_center(c.x, c.y).unwrap();
}

fn scenes(quick: bool) -> Vec<Scene> {
    let mut out = Vec::new();
    let sizes: &[f64] = if quick {
        &[260.0, 820.0]
    } else {
        &[260.0, 820.0, 2580.0]
    };
    for &half in sizes {
        let mut cfg = Config::default();
        cfg.half_extent_x_m = half;
        cfg.half_extent_y_m = half;
        out.push(Scene {
            name: format!("box {:.0} m", 2.0 * half),
            cfg,
            load: flat,
            wind: Vec3::new(10.0, 0.0, 0.0),
        });
    }
    out.push(Scene {
        name: "ridge3d".into(),
        cfg: Config::default(),
        load: ridge,
        wind: Vec3::new(15.0, 0.0, 0.0),
    });
    let mut cfg = Config::default();
    cfg.half_extent_x_m = 750.0;
    cfg.half_extent_y_m = 750.0;
    out.push(Scene {
        name: "pine".into(),
        cfg,
        load: pine,
        wind: Vec3::new(1.0, -1.0, 0.0).normalize() * 12.0,
    });
    out
}

/// Median wall time and simulated time of one substep.
fn run(scene: &Scene, solver: Solver, threads: u32) -> (Domain, f64, f64) {
    let mut cfg = scene.cfg.clone();
    cfg.threads = threads;
    cfg.solver = solver;
    let mut d = Domain::new(cfg).unwrap();
    (scene.load)(&mut d);
    d.set_global_wind(scene.wind).unwrap();
    // DFSPH's iterations depend on the flow: let it develop for a few
    // seconds first (WCSPH's cost per substep does not).
    let warm_up = match solver {
        Solver::Wcsph => 3,
        Solver::Dfsph => 10,
    };
    for _ in 0..warm_up {
        d.substep(1.0).unwrap();
    }
    let n = if d.stats().sph_particles > 500_000 {
        3
    } else {
        7
    };
    let (mut wall, mut sim) = (Vec::new(), Vec::new());
    for _ in 0..n {
        let t = Instant::now();
        let dt = d.substep(1.0).unwrap();
        wall.push(t.elapsed().as_secs_f64());
        sim.push(dt);
    }
    (d, median(wall), median(sim))
}

/// What the caller pays to read the air, through the C API, one thread.
struct SampleCosts {
    /// ns per sample, every field.
    all: f64,
    /// ns per sample, the wind alone.
    wind: f64,
    /// µs per force on 32 probes in the fluid, and above the column.
    force_inside: f64,
    force_above: f64,
}

fn sample_costs() -> SampleCosts {
    let mut cfg = std::mem::MaybeUninit::<WsphConfig>::uninit();
    // SAFETY: wsph_config_default writes the whole struct.
    let mut cfg = unsafe {
        wsph_config_default(cfg.as_mut_ptr());
        cfg.assume_init()
    };
    cfg.half_extent_x_m = 750.0;
    cfg.half_extent_y_m = 750.0;
    cfg.threads = 1;
    let mut d: *mut WsphDomain = std::ptr::null_mut();
    let path = std::ffi::CString::new(DEM).unwrap();
    let mut c = [0.0f64; 3];
    let wind = [8.5f32, -8.5, 0.0];
    // SAFETY: valid pointers throughout; the domain is destroyed at the end.
    unsafe {
        assert_eq!(wsph_domain_create(&cfg, &mut d), WSPH_OK);
        assert_eq!(wsph_domain_load_heightmap_file(d, path.as_ptr()), WSPH_OK);
        assert_eq!(
            wsph_domain_geo_to_local(d, 36.652, -84.166, 0.0, c.as_mut_ptr()),
            WSPH_OK
        );
        assert_eq!(wsph_domain_set_center(d, c[0], c[1]), WSPH_OK);
        assert_eq!(wsph_domain_set_global_wind(d, wind.as_ptr()), WSPH_OK);
        assert_eq!(wsph_domain_step(d, 0.1), WSPH_OK);
    }
    let mut state = 12345u64;
    let mut rnd = || {
        state = state
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (state >> 11) as f64 / (1u64 << 53) as f64
    };
    let count = 10_000;
    let mut pts = Vec::with_capacity(3 * count);
    for _ in 0..count {
        let (x, y) = (c[0] + (rnd() - 0.5) * 1400.0, c[1] + (rnd() - 0.5) * 1400.0);
        let mut z = 0.0;
        // SAFETY: valid pointers.
        unsafe { wsph_domain_terrain_height(d, x, y, &mut z) };
        pts.extend_from_slice(&[x, y, z + 5.0 + rnd() * 290.0]);
    }
    let mut out = vec![WsphSample::default(); count];
    // Every field and the wind alone, alternated so that the machine's drift
    // falls on both.
    let (mut per_sample, mut per_wind) = (Vec::new(), Vec::new());
    for _ in 0..7 {
        for (fields, costs) in [(WSPH_FIELDS_ALL, &mut per_sample), (0, &mut per_wind)] {
            let t = Instant::now();
            // SAFETY: 3·count positions, count samples.
            let s = unsafe {
                wsph_domain_sample_wind_batch_fields(
                    d,
                    pts.as_ptr(),
                    count,
                    fields,
                    out.as_mut_ptr(),
                )
            };
            costs.push(t.elapsed().as_secs_f64() * 1e9 / count as f64);
            assert_eq!(s, WSPH_OK);
        }
    }
    // A wingspan of 32 probes across the wind, 100 m above the centre's
    // ground (in the fluid), and 100 m above the first random point's height
    // (above the column here: the undisturbed flow).
    let mut ground = 0.0;
    // SAFETY: valid pointers.
    unsafe { wsph_domain_terrain_height(d, c[0], c[1], &mut ground) };
    let mut per_force = [Vec::new(), Vec::new()];
    for (z, costs) in [ground + 100.0, pts[2] + 100.0]
        .into_iter()
        .zip(&mut per_force)
    {
        let probes: Vec<WsphProbe> = (0..32)
            .map(|k| WsphProbe {
                position: [c[0] + (k as f64 - 16.0) * 0.5, c[1], z],
                area_m2: 0.5,
                drag_coefficient: 0.1,
            })
            .collect();
        let mut force = WsphForce::default();
        let v = [25.0f32, 0.0, 0.0];
        for _ in 0..7 {
            let t = Instant::now();
            for _ in 0..1000 {
                // SAFETY: 32 probes, valid vectors.
                let s = unsafe {
                    wsph_domain_sample_force(
                        d,
                        probes.as_ptr(),
                        32,
                        v.as_ptr(),
                        probes[16].position.as_ptr(),
                        &mut force,
                    )
                };
                assert_eq!(s, WSPH_OK);
            }
            costs.push(t.elapsed().as_secs_f64() * 1e6 / 1000.0);
        }
    }
    // SAFETY: created above.
    unsafe { wsph_domain_destroy(d) };
    let [inside, above] = per_force.map(median);
    SampleCosts {
        all: median(per_sample),
        wind: median(per_wind),
        force_inside: inside,
        force_above: above,
    }
}

/// The cost of each optional flag per substep on `pine` (2 threads): every
/// flag off, each one alone on, and the default set, for each solver. The
/// substep length is fixed (WCSPH 5 ms, DFSPH 50 ms, below every row's
/// stable length, which the table checks), so the table compares the work
/// of one substep and not how long a substep the flag allows. The rows run
/// alternately (nine rounds of four substeps each); the table gives the
/// median round. DFSPH's cost per substep also follows its solves'
/// iterations, which each flag changes: the table gives the last substep's.
#[allow(dead_code)] // as `main`
fn flag_costs() {
    let rows: [(&str, Flags); 7] = [
        ("every flag off", Flags(0)),
        ("gravity alone", Flags::GRAVITY),
        ("near density alone", Flags::NEAR_DENSITY),
        ("wind drive alone", Flags::WIND_DRIVE),
        ("viscosity alone", Flags::VISCOSITY),
        ("boundary layer alone", Flags::BOUNDARY_LAYER),
        (
            "default (near density, wind drive, viscosity)",
            Flags::DEFAULT,
        ),
    ];
    println!("| solver | flags | substep (ms) | against every flag off | DFSPH iterations (last substep) |");
    println!("|---|---|---:|---:|---|");
    for (solver, dt) in [(Solver::Wcsph, 0.005), (Solver::Dfsph, 0.05)] {
        let pine_scene = scenes(true).into_iter().find(|s| s.name == "pine").unwrap();
        let mut domains: Vec<Domain> = rows
            .iter()
            .map(|(_, flags)| {
                let mut cfg = pine_scene.cfg.clone();
                cfg.threads = 2;
                cfg.solver = solver;
                cfg.flags = *flags;
                let mut d = Domain::new(cfg).unwrap();
                (pine_scene.load)(&mut d);
                d.set_global_wind(pine_scene.wind).unwrap();
                for _ in 0..3 {
                    d.substep(dt).unwrap();
                }
                d
            })
            .collect();
        let mut times = vec![Vec::new(); rows.len()];
        for _ in 0..9 {
            for (d, t) in domains.iter_mut().zip(&mut times) {
                let t0 = Instant::now();
                for _ in 0..4 {
                    let took = d.substep(dt).unwrap();
                    assert_eq!(took, dt, "a row's stable substep is below the fixed one");
                }
                t.push(t0.elapsed().as_secs_f64() / 4.0);
            }
        }
        let base = median(times[0].clone());
        for (((name, _), t), d) in rows.iter().zip(times).zip(&domains) {
            let m = median(t);
            let (solver, iterations) = match solver {
                Solver::Wcsph => ("WCSPH", "–".to_string()),
                Solver::Dfsph => {
                    let [div, pr] = d.solver_iterations();
                    ("DFSPH", format!("{div} + {pr}"))
                }
            };
            println!(
                "| {solver} | {name} | {:.1} | {:+.0}% | {iterations} |",
                m * 1e3,
                100.0 * (m / base - 1.0)
            );
        }
    }
}

/// `pine` as the developed-flow rows and the fingerprint lay it: 750 m half
/// extents, 2 threads, 12 m/s from the west, the fill not yet stepped.
#[allow(dead_code)] // as `main`
fn pine_750(mut cfg: Config) -> Domain {
    cfg.half_extent_x_m = 750.0;
    cfg.half_extent_y_m = 750.0;
    cfg.threads = 2;
    let mut d = Domain::new(cfg).unwrap();
    pine(&mut d);
    d.set_global_wind(Vec3::new(12.0, 0.0, 0.0)).unwrap();
    d
}

/// [`pine_750`] after 30 s of flow from the uniform wind.
#[allow(dead_code)] // as `main`
fn developed_pine(cfg: Config) -> Domain {
    let mut d = pine_750(cfg);
    let mut flow = 0.0;
    while flow < 30.0 {
        flow += d.substep(1.0).unwrap();
    }
    d
}

/// `spinup [fast|balanced] [seconds]`: how long `pine`'s flow takes to
/// settle from the uniform wind (the scene of tests/pine.rs: 12 m/s from
/// 315°, crest at 36.652° N, 84.166° W), the time a waking domain must spin
/// up before the aircraft arrives. The wind 50 m above ground at the tests'
/// probes (250 m windward of the crest, on it, 500 m lee) is read every
/// 0.25 s of flow; the settled mean is that of the last third; a probe has
/// settled from the first time after which its wind (and, less strictly, its
/// 1 s running mean) stays within 5% of the settled mean's speed.
#[allow(dead_code)] // as `main`
fn spinup(args: &[String]) {
    let preset = match args.first().map(String::as_str) {
        Some("balanced") => Preset::Balanced,
        _ => Preset::Fast,
    };
    let seconds: f64 = args.get(1).and_then(|a| a.parse().ok()).unwrap_or(90.0);
    let mut cfg = Config::preset(preset);
    cfg.half_extent_x_m = 750.0;
    cfg.half_extent_y_m = 750.0;
    cfg.threads = 2;
    let mut d = Domain::new(cfg).unwrap();
    pine(&mut d);
    let crest = d.geo_to_local(36.652, -84.166, 0.0).unwrap();
    let toward = Vec3::new(1.0, -1.0, 0.0).normalize();
    d.set_global_wind(toward * 12.0).unwrap();
    let probes: Vec<(&str, DVec3)> = [
        ("windward 250 m", -250.0),
        ("crest", 0.0),
        ("lee 500 m", 500.0),
    ]
    .into_iter()
    .map(|(name, along)| {
        let (x, y) = (
            crest.x + along * toward.x as f64,
            crest.y + along * toward.y as f64,
        );
        (
            name,
            DVec3::new(x, y, d.terrain_height(x, y).unwrap() + 50.0),
        )
    })
    .collect();
    let (every, mut next, mut flow) = (0.25, 0.0, 0.0);
    let mut series: Vec<Vec<Vec3>> = vec![Vec::new(); probes.len()];
    let mut times = Vec::new();
    while flow < seconds {
        flow += d.substep(1.0).unwrap();
        if flow >= next {
            times.push(flow);
            for (k, (_, p)) in probes.iter().enumerate() {
                series[k].push(d.sample(*p).unwrap().wind);
            }
            next += every;
        }
    }
    let window = (1.0 / every) as usize;
    println!("| pine at {preset:?}, probe 50 m above ground | settled mean wind (last third) | settled from (instantaneous) | settled from (1 s mean) |");
    println!("|---|---|---:|---:|");
    let mut worst = (0.0f64, 0.0f64);
    for (k, (name, _)) in probes.iter().enumerate() {
        let v = &series[k];
        let tail = &v[2 * v.len() / 3..];
        let mean = tail.iter().copied().sum::<Vec3>() / tail.len() as f32;
        let band = 0.05 * mean.length();
        let since = |w: &[Vec3], offset: usize| {
            let last_out = w.iter().rposition(|x| (*x - mean).length() > band);
            last_out.map_or(times[offset], |i| {
                times[(i + 1 + offset).min(times.len() - 1)]
            })
        };
        let smooth: Vec<Vec3> = v
            .windows(window)
            .map(|w| w.iter().copied().sum::<Vec3>() / window as f32)
            .collect();
        let (a, b) = (since(v, 0), since(&smooth, window - 1));
        worst = (worst.0.max(a), worst.1.max(b));
        println!(
            "| {name} | ({:.2}, {:.2}, {:.2}) m/s | {a:.1} s | {b:.1} s |",
            mean.x, mean.y, mean.z
        );
    }
    println!("| every probe | | {:.1} s | {:.1} s |", worst.0, worst.1);
}

/// `pine` in a developed flow, per preset (2 threads, the preset's solver,
/// and rows `fast-dfsph`, `balanced-dfsph` with DFSPH): 30 s of flow from
/// the uniform wind, then the next 20 s timed.
/// The substep's cost grows as the lattice disorders (docs/performance.md),
/// so the first substeps' figures are too optimistic.
#[allow(dead_code)] // as `main`
fn developed(only: &[String]) {
    println!("| pine, developed flow | SPH particles | substeps/s of flow | substep | particle-steps/s | real-time factor | bytes/particle | + background views |");
    println!("|---|---|---|---|---|---|---|---|");
    for (name, preset, solver) in [
        ("fast", Preset::Fast, None),
        ("balanced", Preset::Balanced, None),
        ("fast-dfsph", Preset::Fast, Some(Solver::Dfsph)),
        ("balanced-dfsph", Preset::Balanced, Some(Solver::Dfsph)),
    ] {
        if !only.is_empty() && !only.iter().any(|o| o == name) {
            continue;
        }
        let mut cfg = Config::preset(preset);
        if let Some(s) = solver {
            cfg.solver = s;
        }
        let mut d = developed_pine(cfg);
        let (t, mut timed, mut steps, mut particle_steps) = (Instant::now(), 0.0, 0, 0.0);
        while timed < 20.0 {
            timed += d.substep(1.0).unwrap();
            steps += 1;
            particle_steps += d.stats().sph_particles as f64;
        }
        let wall = t.elapsed().as_secs_f64();
        let s = d.stats();
        let all = s.sph_particles + s.inflow_particles + s.lid_particles + s.ghost_particles;
        println!(
            "| {name} | {} | {:.0} | {:.1} ms | {:.2} M | {:.3} | {:.0} | {:.0} |",
            s.sph_particles,
            steps as f64 / timed,
            wall / steps as f64 * 1e3,
            particle_steps / wall / 1e6,
            timed / wall,
            d.particle_heap_bytes() as f64 / all as f64,
            2.0 * d.view_heap_bytes() as f64 / all as f64,
        );
    }
}

/// `resume [fast|balanced] [substeps]`: [`developed_pine`] at the preset,
/// computed once on two threads and saved under `target/` (the state after
/// 30 s of flow), then `substeps` substeps from it on one thread, timed.
/// For an instruction profile of a developed substep, which would take an
/// hour to reach under a profiler:
///
///     valgrind --tool=callgrind --collect-atstart=no \
///         --toggle-collect='windsph::sim::wcsph::substep*' \
///         target/release/examples/bench resume fast 4
#[allow(dead_code)] // as `main`
fn resume(args: &[String]) {
    let name = args.first().map_or("fast", String::as_str);
    let preset = match name {
        "fast" => Preset::Fast,
        "balanced" => Preset::Balanced,
        other => panic!("resume: preset {other:?}; fast or balanced"),
    };
    let substeps: usize = args
        .get(1)
        .map_or(5, |n| n.parse().expect("resume: a count of substeps"));
    let file = format!(
        "{}/target/pine-developed-{name}.state",
        env!("CARGO_MANIFEST_DIR")
    );
    // `pine_750`'s, on one thread.
    let mut cfg = Config::preset(preset);
    (cfg.half_extent_x_m, cfg.half_extent_y_m, cfg.threads) = (750.0, 750.0, 1);
    let mut d = Domain::new(cfg).unwrap();
    pine(&mut d);
    d.set_global_wind(Vec3::new(12.0, 0.0, 0.0)).unwrap();
    let restore = |d: &mut Domain| {
        let mut input = std::fs::File::open(&file).ok()?;
        d.restore_state(&mut input).ok()
    };
    // A state saved by another version (or none yet) is made anew.
    if restore(&mut d).is_none() {
        let developed = developed_pine(Config::preset(preset));
        developed
            .save_state(&mut std::fs::File::create(&file).unwrap())
            .unwrap();
        println!("saved {file}");
        restore(&mut d).expect("the state just saved");
    }
    let t = Instant::now();
    for _ in 0..substeps {
        d.substep(1.0).unwrap();
    }
    println!(
        "pine {name}, developed: {substeps} substeps on one thread, {:.1} ms each",
        t.elapsed().as_secs_f64() * 1e3 / substeps as f64
    );
}

/// Each instruction-set path ([`Isa`]) the CPU can take, on `pine`'s
/// developed flow (as [`developed`]): the paths alternated substep by
/// substep over the next 20 s of flow, so that every path sees the same
/// flow; the median substep per path. The results do not depend on the path.
#[allow(dead_code)] // as `main`
fn paths(only: &[String]) {
    let isas: Vec<Isa> = Isa::ALL.into_iter().filter(|i| i.available()).collect();
    println!("| pine, developed flow | path | substep (median) | against the baseline |");
    println!("|---|---|---|---|");
    for (name, preset) in [("fast", Preset::Fast), ("balanced", Preset::Balanced)] {
        if !only.is_empty() && !only.iter().any(|o| o == name) {
            continue;
        }
        let mut d = developed_pine(Config::preset(preset));
        let mut times = vec![Vec::new(); isas.len()];
        let (mut timed, mut k) = (0.0, 0);
        while timed < 20.0 {
            let p = k % isas.len();
            assert!(simd::set_active(isas[p]));
            let t = Instant::now();
            timed += d.substep(1.0).unwrap();
            times[p].push(t.elapsed().as_secs_f64());
            k += 1;
        }
        simd::set_active(Isa::best());
        let base = median(times[0].clone());
        for (isa, t) in isas.iter().zip(times) {
            let m = median(t);
            println!(
                "| {name} | {isa:?} | {:.2} ms | {:+.1}% |",
                m * 1e3,
                100.0 * (m / base - 1.0)
            );
        }
    }
}

/// For a Verlet skin s (lists of the neighbours within h + s, kept until
/// some particle has moved s/2 since the build): on `pine`'s developed flow
/// (as [`developed`]), how many substeps a list would serve. Particles are
/// followed by their identity. A *jump* is a fluid particle that was not
/// fluid a substep before (taken from the pool) or moved more than Δ/8 in
/// one substep (the flow moves a particle less than Δ/50) (a wrap, a lid layer re-placed): no skin covers it, so a
/// list must be rebuilt, or patched, where one happens. A set change in
/// place (SPH to ring, lid or outflow and back) leaves a list valid if the
/// passes read the set.
#[allow(dead_code)] // as `main`
fn skin(only: &[String]) {
    const SKINS: [f32; 4] = [0.05, 0.1, 0.2, 0.3];
    const SUBSTEPS: usize = 400;
    let sets = [Set::Sph, Set::Ring, Set::Lid, Set::Outflow];
    let fluid = |s: Set| sets.contains(&s);
    // Positions and sets by identity.
    let snapshot = |d: &Domain| {
        let p = d.particles().unwrap();
        let n = p.id.iter().map(|&i| i as usize + 1).max().unwrap_or(0);
        let (mut pos, mut set) = (vec![Vec3::NAN; n], vec![Set::Parked; n]);
        for k in 0..p.pos.len() {
            pos[p.id[k] as usize] = p.pos[k];
            set[p.id[k] as usize] = p.set[k];
        }
        (pos, set)
    };
    println!("| pine, developed flow | skin / h | entries / entries at h | substeps per build: displacement alone | displacement or a jump |");
    println!("|---|---|---|---|---|");
    for (name, preset) in [("fast", Preset::Fast), ("balanced", Preset::Balanced)] {
        if !only.is_empty() && !only.iter().any(|o| o == name) {
            continue;
        }
        let mut d = developed_pine(Config::preset(preset));
        let h = d.config().support_radius() as f32;
        let jump = d.config().particle_spacing_m as f32 / 8.0;
        // Entries: every 8th SPH particle's fluid neighbours, by brute force.
        let entries = {
            let p = d.particles().unwrap();
            let others: Vec<Vec3> = (0..p.pos.len())
                .filter(|&k| fluid(p.set[k]))
                .map(|k| p.pos[k])
                .collect();
            let mut counts = [0usize; SKINS.len() + 1];
            for k in (0..p.pos.len())
                .filter(|&k| p.set[k] == Set::Sph)
                .step_by(8)
            {
                for o in &others {
                    let r = p.pos[k].distance(*o);
                    if r < h {
                        counts[0] += 1;
                    }
                    for (c, s) in counts[1..].iter_mut().zip(SKINS) {
                        if r < h * (1.0 + s) {
                            *c += 1;
                        }
                    }
                }
            }
            counts.map(|c| c as f64 / counts[0] as f64)
        };
        let mut previous = snapshot(&d);
        // Per skin: the positions at the build, its substep, and the builds by each rule.
        let mut built = vec![(previous.0.clone(), 0usize); SKINS.len()];
        let mut jump_built = vec![previous.0.clone(); SKINS.len()];
        let (mut builds, mut jump_builds) = ([1usize; SKINS.len()], [1usize; SKINS.len()]);
        let mut last_jump = vec![usize::MAX; previous.0.len()];
        let (mut jumps, mut jump_substeps, mut in_place) = (0usize, 0usize, 0usize);
        let mut largest = [0.0f32; 4];
        for step in 1..=SUBSTEPS {
            d.substep(1.0).unwrap();
            let now = snapshot(&d);
            last_jump.resize(now.0.len(), usize::MAX);
            let mut jumped = false;
            for i in 0..now.0.len().min(previous.0.len()) {
                let (was, is) = (previous.1[i], now.1[i]);
                if !fluid(is) {
                    continue;
                }
                let moved = now.0[i].distance(previous.0[i]);
                if !fluid(was) || moved > jump {
                    jumps += 1;
                    jumped = true;
                    last_jump[i] = step;
                    continue;
                }
                if was != is {
                    in_place += 1;
                }
                let k = sets.iter().position(|&s| s == is).unwrap();
                largest[k] = largest[k].max(moved);
            }
            jump_substeps += jumped as usize;
            let moved_since = |at: &[Vec3], since: usize| {
                (0..now.0.len().min(at.len()))
                    .filter(|&i| {
                        fluid(now.1[i]) && (last_jump[i] == usize::MAX || last_jump[i] <= since)
                    })
                    .map(|i| now.0[i].distance(at[i]))
                    .fold(0.0f32, f32::max)
            };
            for (k, s) in SKINS.iter().enumerate() {
                if moved_since(&built[k].0, built[k].1) > 0.5 * s * h {
                    built[k] = (now.0.clone(), step);
                    builds[k] += 1;
                }
                // Rebuilt at every jump: no particle has jumped since its build.
                if jumped || moved_since(&jump_built[k], step) > 0.5 * s * h {
                    jump_built[k] = now.0.clone();
                    jump_builds[k] += 1;
                }
            }
            previous = now;
        }
        println!(
            "| {name}: per substep, {:.1} jumps ({:.0}% of substeps have one), {:.1} set changes in place; the largest other move, m: SPH {:.2}, ring {:.2}, lid {:.2}, outflow {:.2} | | | | |",
            jumps as f64 / SUBSTEPS as f64,
            100.0 * jump_substeps as f64 / SUBSTEPS as f64,
            in_place as f64 / SUBSTEPS as f64,
            largest[0], largest[1], largest[2], largest[3]
        );
        for (k, s) in SKINS.iter().enumerate() {
            println!(
                "| {name} | {s:.2} | {:.2} | {:.1} | {:.1} |",
                entries[k + 1],
                SUBSTEPS as f64 / builds[k] as f64,
                SUBSTEPS as f64 / jump_builds[k] as f64,
            );
        }
    }
}

/// A fingerprint of `pine`'s state after 300 substeps (FAST with DFSPH and
/// with WCSPH, BALANCED; 750 m half extents, 2 threads, 12 m/s from the
/// west): FNV-1a of the saved state, and of 10 000 samples (every field)
/// at points from the ground to above the lid. A change that claims to
/// leave every sum as it was (a faster scan, a new layout, another
/// instruction-set path: `fingerprint baseline`) must print the same.
#[allow(dead_code)] // as `main`
fn fingerprint() {
    for (name, preset, solver) in [
        ("fast-dfsph", Preset::Fast, Solver::Dfsph),
        ("fast", Preset::Fast, Solver::Wcsph),
        ("balanced", Preset::Balanced, Solver::Wcsph),
    ] {
        let mut cfg = Config::preset(preset);
        cfg.solver = solver;
        let mut d = pine_750(cfg);
        for _ in 0..300 {
            d.substep(1.0).unwrap();
        }
        let mut state = Vec::new();
        d.save_state(&mut state).unwrap();
        let hash = state.iter().fold(0xcbf2_9ce4_8422_2325u64, |h, &b| {
            (h ^ b as u64).wrapping_mul(0x0100_0000_01b3)
        });
        // And 10 000 samples, every field, at points over the region, from
        // the ground to above the lid.
        let c = d.center().unwrap();
        let mut s = 5u32;
        let mut rand = || {
            s = s.wrapping_mul(1_664_525).wrapping_add(1_013_904_223);
            (s >> 8) as f64 / (1 << 24) as f64
        };
        let points: Vec<DVec3> = (0..10_000)
            .map(|_| {
                let (x, y) = (c.x + rand() * 1600.0 - 800.0, c.y + rand() * 1600.0 - 800.0);
                let ground = d.terrain_height(x, y).unwrap();
                DVec3::new(x, y, ground + rand() * 600.0 - 20.0)
            })
            .collect();
        let bits = d
            .sample_batch(&points)
            .unwrap()
            .iter()
            .flat_map(|s| {
                let mut v = vec![s.wind.x, s.wind.y, s.wind.z, s.density, s.turbulence];
                v.extend(s.gradient);
                v
            })
            .fold(0xcbf2_9ce4_8422_2325u64, |h, v| {
                (h ^ v.to_bits() as u64).wrapping_mul(0x0100_0000_01b3)
            });
        println!(
            "{name}: {} bytes, {hash:016x}; samples {bits:016x}",
            state.len()
        );
    }
}

/// The FDM demo's load without its flight model: `pine` at FAST with the
/// demo's `max_wind_mps` (18 for 12 m/s), 120 Hz frames of `step(1/120)`,
/// 20 s of flow, then 20 s timed. Rows take the demo's differences from
/// [`developed`] one at a time: the wind from 315° instead of 270°, then the
/// domain moved to a point flying 30 m/s along the ridge (south-west, as the
/// demo's glider) before every frame.
#[allow(dead_code)] // as `main`
fn moving() {
    const HZ: f64 = 120.0;
    println!("| pine at FAST, max_wind_mps 18, 120 Hz frames | substeps/s of flow | library time per substep | per frame, mean | of it set_center | real-time factor |");
    println!("|---|---|---|---|---|---|");
    let along = std::f64::consts::FRAC_1_SQRT_2;
    for (name, from_deg, flies) in [
        ("wind from 270°, fixed", 270.0f64, false),
        ("wind from 315°, fixed", 315.0, false),
        ("wind from 315°, moving 30 m/s", 315.0, true),
    ] {
        let mut cfg = Config::preset(Preset::Fast);
        cfg.height_m = 300.0;
        cfg.max_wind_mps = 18.0;
        let mut d = pine_750(cfg);
        // The same 12 m/s as `pine_750`'s, from `from_deg`, before any substep.
        let to = (from_deg + 180.0).to_radians();
        let wind = Vec3::new(12.0 * to.sin() as f32, 12.0 * to.cos() as f32, 0.0);
        d.set_global_wind(wind).unwrap();
        let start = d.center().unwrap();
        let mut t = 0.0;
        // Returns the seconds `set_center` took.
        let frame = |d: &mut Domain, t: &mut f64| {
            let clock = Instant::now();
            if flies {
                let s = 30.0 * *t;
                d.set_center(start.x - along * s, start.y - along * s)
                    .unwrap();
            }
            let moved = clock.elapsed().as_secs_f64();
            d.step(1.0 / HZ).unwrap();
            *t += 1.0 / HZ;
            moved
        };
        while t < 20.0 {
            frame(&mut d, &mut t);
        }
        let before = d.stats().substeps_total;
        let clock = Instant::now();
        let frames = (20.0 * HZ) as usize;
        let mut centring = 0.0;
        for _ in 0..frames {
            centring += frame(&mut d, &mut t);
        }
        let wall = clock.elapsed().as_secs_f64();
        let substeps = (d.stats().substeps_total - before) as f64;
        println!(
            "| {name} | {:.1} | {:.1} ms | {:.2} ms | {:.2} ms | {:.2} |",
            substeps / 20.0,
            1e3 * wall / substeps,
            1e3 * wall / frames as f64,
            1e3 * centring / frames as f64,
            20.0 / wall
        );
    }
}

#[allow(dead_code)] // `cargo bench` includes this file and calls `table` itself.
fn main() {
    if std::env::args().any(|a| a == "fingerprint") {
        // `fingerprint baseline`: on the baseline path (the same hashes).
        if std::env::args().any(|a| a == "baseline") {
            simd::set_active(Isa::Baseline);
        }
        fingerprint();
        return;
    }
    if std::env::args().any(|a| a == "flags") {
        flag_costs();
        return;
    }
    if std::env::args().any(|a| a == "paths") {
        let only: Vec<String> = std::env::args().skip(2).collect();
        paths(&only);
        return;
    }
    if std::env::args().any(|a| a == "skin") {
        let only: Vec<String> = std::env::args().skip(2).collect();
        skin(&only);
        return;
    }
    if std::env::args().any(|a| a == "moving") {
        moving();
        return;
    }
    if std::env::args().any(|a| a == "resume") {
        let args: Vec<String> = std::env::args().skip(2).collect();
        resume(&args);
        return;
    }
    if std::env::args().any(|a| a == "spinup") {
        let args: Vec<String> = std::env::args().skip(2).collect();
        spinup(&args);
        return;
    }
    if std::env::args().any(|a| a == "developed") {
        let only: Vec<String> = std::env::args().skip(2).collect();
        developed(&only);
        return;
    }
    let quick = std::env::args().any(|a| a == "quick");
    let only: Vec<String> = std::env::args().skip(1).filter(|a| a != "quick").collect();
    table(quick, &only);
}

/// Prints the tables; `quick` leaves out the 1M box, `only` filters scenes
/// by name ("sample" keeps the sample costs).
pub fn table(quick: bool, only: &[String]) {
    println!("| scene | solver | SPH particles | all particles | neighbours | threads | particle-steps/s | substep | real-time factor | bytes/particle |");
    println!("|---|---|---|---|---|---|---|---|---|---|");
    for scene in scenes(quick) {
        if !only.is_empty() && !only.iter().any(|o| scene.name.contains(o.as_str())) {
            continue;
        }
        for solver in [Solver::Wcsph, Solver::Dfsph] {
            let mut one = 0.0;
            for threads in [1, 2] {
                let (d, wall, sim) = run(&scene, solver, threads);
                let s = d.stats();
                let all =
                    s.sph_particles + s.inflow_particles + s.lid_particles + s.ghost_particles;
                let rate = s.sph_particles as f64 / wall;
                if threads == 1 {
                    one = rate;
                }
                let name = match solver {
                    Solver::Wcsph => "WCSPH".to_string(),
                    Solver::Dfsph => {
                        let [div, pr] = d.solver_iterations();
                        format!("DFSPH ({div}+{pr} it.)")
                    }
                };
                println!(
                    "| {} | {name} | {} | {} | {:.1} | {} | {:.2} M{} | {:.1} ms | {:.2} | {:.0} |",
                    scene.name,
                    s.sph_particles,
                    all,
                    d.mean_neighbours(),
                    threads,
                    rate / 1e6,
                    if threads == 2 {
                        format!(" ({:.2}x)", rate / one)
                    } else {
                        String::new()
                    },
                    wall * 1e3,
                    sim / wall,
                    d.particle_heap_bytes() as f64 / all as f64,
                );
            }
        }
    }
    if !only.is_empty() && !only.iter().any(|o| o == "sample") {
        return;
    }
    let SampleCosts {
        all,
        wind,
        force_inside,
        force_above,
    } = sample_costs();
    println!();
    println!("| pine, one thread | cost |");
    println!("|---|---|");
    println!("| sample, every field (batch of 10 000 random points, `wsph_domain_sample_wind_batch`) | {all:.0} ns |");
    println!("| sample, the wind alone (the same points, `wsph_domain_sample_wind_batch_fields`, fields 0) | {wind:.0} ns |");
    println!("| force on 32 probes 100 m above the centre's ground, in the fluid (`wsph_domain_sample_force`) | {force_inside:.2} µs |");
    println!(
        "| force on 32 probes above the column (the undisturbed flow) | {force_above:.2} µs |"
    );
}
