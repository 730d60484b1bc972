//! The thesis's row-wise density distribution (ch. 4): in the still test
//! every row's mean density is within 1% of the rest density, the top five
//! rows included (thesis: density falls in the top five rows, where the
//! kernel is not filled, and particles cluster there).

mod common;

use common::*;
use windsph::{Dim, Set};

fn rows(dim: Dim, n: usize, substeps: usize) {
    let mut d = still(dim, n);
    for _ in 0..substeps {
        d.substep(1.0).unwrap();
    }
    let rho0 = d.config().rest_density_kgm3;
    let dx = d.config().particle_spacing_m;
    let p = d.particles().unwrap();
    let mut sum = vec![0.0f64; n];
    let mut count = vec![0usize; n];
    for i in 0..p.pos.len() {
        if p.set[i] == Set::Sph {
            let row = ((p.pos[i].z as f64 / dx).floor() as usize).min(n - 1);
            sum[row] += p.density[i] as f64;
            count[row] += 1;
        }
    }
    for r in 0..n {
        assert!(count[r] > 0, "{dim:?} {n}: row {r} is empty");
        let mean = sum[r] / count[r] as f64;
        let dev = (mean - rho0) / rho0;
        assert!(
            dev.abs() < 0.01,
            "{dim:?} {n}: row {r} of {n} has mean density {mean:.5} ({:+.3}%)",
            100.0 * dev
        );
        if r + 5 >= n {
            println!("{dim:?} {n}: top row {r}: {mean:.5} ({:+.4}%)", 100.0 * dev);
        }
    }
}

#[test]
fn every_row_at_rest_density_2d() {
    for n in [10, 20, 40] {
        rows(Dim::Two, n, 2000);
    }
}

#[test]
fn every_row_at_rest_density_3d() {
    rows(Dim::Three, 10, 1400);
}
