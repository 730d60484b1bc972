//! windsph's WCSPH next to salva3d's DFSPH on the same still block of air:
//! the same particle count, spacing and support radius (2 × spacing), no
//! gravity, on 2 threads. Prints a markdown table with particle-steps per
//! second of each and their ratio.
//!
//!     cargo run --release --manifest-path bench-salva/Cargo.toml

use salva3d::kernel::CubicSplineKernel;
use salva3d::math::Vector;
use salva3d::object::interaction_groups::InteractionGroups;
use salva3d::object::Fluid;
use salva3d::solver::DFSPHSolver;
use salva3d::LiquidWorld;
use std::time::Instant;
use windsph::glam::Vec3;
use windsph::{Config, Domain, HeightField};

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(|a, b| a.total_cmp(b));
    v[v.len() / 2]
}

/// windsph: a box of `half` m half-extent, 300 m tall, 20 m spacing, 10 m/s.
fn windsph_rate(half: f64) -> (u64, f64) {
    let mut cfg = Config::default();
    cfg.half_extent_x_m = half;
    cfg.half_extent_y_m = half;
    cfg.threads = 2;
    let mut d = Domain::new(cfg).unwrap();
    let flat =
        HeightField::new(vec![0.0; 4], 2, 2, 20_000.0, 20_000.0, -10_000.0, -10_000.0).unwrap();
    d.load_heightmap(flat).unwrap();
    d.set_global_wind(Vec3::new(10.0, 0.0, 0.0)).unwrap();
    for _ in 0..3 {
        d.substep(1.0).unwrap();
    }
    let mut t = Vec::new();
    for _ in 0..7 {
        let s = Instant::now();
        d.substep(1.0).unwrap();
        t.push(s.elapsed().as_secs_f64());
    }
    let n = d.stats().sph_particles;
    (n, n as f64 / median(t))
}

/// salva3d: a block of `n` particles at the same spacing, DFSPH.
fn salva_rate(n: u64) -> (u64, f64, f64, f64) {
    let spacing = 20.0f32;
    let radius = spacing / 2.0;
    // Kernel radius = particle radius × smoothing factor × 2 = 2 × spacing.
    let mut world = LiquidWorld::new(
        DFSPHSolver::<CubicSplineKernel, CubicSplineKernel>::new(),
        radius,
        2.0,
        1.0,
    );
    let side = (n as f64).cbrt().round() as usize;
    let mut pts = Vec::with_capacity(side * side * side);
    for i in 0..side {
        for j in 0..side {
            for k in 0..side {
                pts.push(Vector::new(
                    i as f32 * spacing,
                    j as f32 * spacing,
                    k as f32 * spacing,
                ));
            }
        }
    }
    let count = pts.len() as u64;
    let fluid = Fluid::new(pts, radius, 1.225, InteractionGroups::all());
    world.add_fluid(fluid);
    let g = Vector::new(0.0, 0.0, 0.0);
    let dt = 1.0 / 60.0;
    for _ in 0..3 {
        world.step(dt, &g);
    }
    let (mut t, mut sub) = (Vec::new(), Vec::new());
    for _ in 0..7 {
        let s = Instant::now();
        world.step(dt, &g);
        t.push(s.elapsed().as_secs_f64());
        sub.push(world.counters.nsubsteps as f64);
    }
    let per_step = median(t);
    let substeps = median(sub);
    (
        count,
        count as f64 * substeps / per_step,
        substeps,
        dt as f64 / per_step,
    )
}

fn main() {
    rayon_threads();
    println!("| block | windsph WCSPH particle-steps/s | salva3d DFSPH particle-steps/s | ratio | salva3d substeps per 1/60 s step | salva3d real-time factor |");
    println!("|---|---|---|---|---|---|");
    for half in [260.0, 820.0] {
        let (n, ours) = windsph_rate(half);
        let (m, theirs, substeps, rtf) = salva_rate(n);
        println!(
            "| {n} / {m} particles | {:.2} M | {:.2} M | {:.2} | {substeps:.0} | {rtf:.2} |",
            ours / 1e6,
            theirs / 1e6,
            ours / theirs
        );
    }
}

/// salva runs on rayon's global pool: two threads, as windsph.
fn rayon_threads() {
    let _ = rayon::ThreadPoolBuilder::new()
        .num_threads(2)
        .build_global();
}
