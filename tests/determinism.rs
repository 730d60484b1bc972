//! Results do not depend on the number of threads: the state after 300
//! substeps is identical to the bit with 1 and 2 threads, and across runs.

mod common;

use common::*;
use glam::Vec3;
use windsph::{Config, Domain};

fn run(threads: u32) -> Vec<(u32, [u32; 6])> {
    let mut cfg = Config::default();
    cfg.particle_spacing_m = 20.0;
    cfg.half_extent_x_m = 200.0;
    cfg.half_extent_y_m = 200.0;
    cfg.height_m = 200.0;
    cfg.threads = threads;
    let mut d = Domain::new(cfg).unwrap();
    d.load_heightmap(ridge_terrain(false)).unwrap();
    d.set_center(-100.0, 0.0).unwrap();
    d.set_global_wind(Vec3::new(14.0, 6.0, 0.0)).unwrap();
    for k in 0..300 {
        d.substep(1.0).unwrap();
        if k == 150 {
            d.set_center(-50.0, 20.0).unwrap();
        }
    }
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

#[test]
fn one_and_two_threads_agree_to_the_bit() {
    let one = run(1);
    let two = run(2);
    assert_eq!(one.len(), two.len());
    let differing = one.iter().zip(&two).filter(|(a, b)| a != b).count();
    assert_eq!(
        differing, 0,
        "{differing} particles differ between 1 and 2 threads"
    );
    assert_eq!(two, run(2), "two runs with 2 threads differ");
}
