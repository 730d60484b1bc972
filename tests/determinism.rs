//! Results do not depend on the number of threads: for each solver, the
//! state after 500 substeps over a ridge (WCSPH some 8 s, DFSPH some 110 s),
//! with a move halfway, is identical to the bit with 1 and 2 threads, and
//! across runs. The same through the C API: `examples_c/determinism_test.c`
//! (ctest `determinism_c_api`).

mod common;

use common::*;
use glam::Vec3;
use windsph::{Config, Domain, Solver};

fn run(solver: Solver, threads: u32) -> Vec<(u32, [u32; 6])> {
    let mut cfg = Config::default();
    cfg.particle_spacing_m = 20.0;
    cfg.half_extent_x_m = 200.0;
    cfg.half_extent_y_m = 200.0;
    cfg.height_m = 200.0;
    cfg.threads = threads;
    cfg.solver = solver;
    let mut d = Domain::new(cfg).unwrap();
    d.load_heightmap(ridge_terrain(false)).unwrap();
    d.set_center(-100.0, 0.0).unwrap();
    d.set_global_wind(Vec3::new(14.0, 6.0, 0.0)).unwrap();
    let substeps = 500;
    for k in 0..substeps {
        d.substep(1.0).unwrap();
        if k == substeps / 2 {
            d.set_center(-50.0, 20.0).unwrap();
        }
    }
    assert!(min_clearance(&d) >= 0.0, "a particle is below the terrain");
    state_bits(&d)
}

#[test]
fn one_and_two_threads_agree_to_the_bit() {
    for solver in [Solver::Wcsph, Solver::Dfsph] {
        let one = run(solver, 1);
        let two = run(solver, 2);
        assert_eq!(one.len(), two.len());
        let differing = one.iter().zip(&two).filter(|(a, b)| a != b).count();
        assert_eq!(
            differing, 0,
            "{solver:?}: {differing} particles differ between 1 and 2 threads"
        );
        assert_eq!(
            two,
            run(solver, 2),
            "{solver:?}: two runs with 2 threads differ"
        );
    }
}
