//! A still column with gravity (WCSPH) against the hydrostatic solution of
//! the Tait equation of state: (ρ/ρ0)⁶ = 1 + K(H − z), K = 6ρ0g/(7B), whose
//! top H (pressure 0) holds the column's mass. The fill lays the fluid, the
//! ring and the lid at that profile's heights and the ghosts stand for air at
//! their own density, so the column starts in equilibrium.
//!
//! Tolerances, from the discretisation: a lattice compressed along z does
//! not sum exactly to the continuum's ρ0·(compression) with a support of two
//! spacings (3D: 0.08% heavy at the foot of 200 m, 2D: 0.02%), and the ghost
//! layers are calibrated to the lattice within 0.04% (2D) / 0.014% (3D)
//! (docs/physics.md). So at the first substep every layer's mean density
//! must be within 0.1% of the solution. That offset from the discrete
//! equilibrium starts an acoustic oscillation, which overshoots to at most
//! twice it: within 0.2% over the first 100 substeps (0.8 s at c = 300 m/s,
//! more than one crossing of the column by sound). A density error δ is a
//! pressure error of at most c²(1 + 6gL/c²)ρ0δ (dp/dρ at the foot), so
//! pressure is held to the same bounds times c²/(gL) + 6 of the bottom
//! pressure ρ0gL (L the column's mass height): 5.2% and 10.4% at
//! c = 300 m/s and L = 200 m. Without the compressed fill (all
//! at rest spacing, the ring at the linear hydrostatic density) the bottom
//! layers started 0.5–0.6% light. Later a disturbance that starts where the
//! fluid meets the ring at the ground grows (docs/physics.md, known limits).

mod common;

use common::*;
use windsph::{Config, Dim, Domain, Flags, Set};

fn column(dim: Dim, n: usize) -> Domain {
    still_with(dim, n, Config::default().flags.with(Flags::GRAVITY, true))
}

/// Worst |error| over the layers of the mean density (relative) and of the
/// mean pressure (relative to the bottom pressure ρ0 g L).
fn profile_errors(d: &Domain, n: usize) -> (f64, f64) {
    let p = d.params().unwrap();
    let parts = d.particles().unwrap();
    let dx = d.config().particle_spacing_m;
    let mass_top = n as f64 * dx;
    let (rho0, g, b) = (p.rho0 as f64, p.gravity as f64, p.b as f64);
    let k = 6.0 * rho0 * g / (7.0 * b);
    let a = 1.0 + 7.0 * k * mass_top / 6.0;
    let top = (a.powf(6.0 / 7.0) - 1.0) / k;
    let mut layers = vec![(0.0f64, 0.0f64, 0.0f64, 0usize); n + 1];
    for i in 0..parts.pos.len() {
        if parts.set[i] != Set::Sph {
            continue;
        }
        let z = parts.pos[i].z as f64;
        let l = &mut layers[((z / dx).floor().max(0.0) as usize).min(n)];
        l.0 += z;
        l.1 += parts.density[i] as f64;
        l.2 += p.pressure(parts.density[i]) as f64;
        l.3 += 1;
    }
    let bottom = rho0 * g * mass_top;
    let (mut worst_rho, mut worst_p) = (0.0f64, 0.0f64);
    for &(zs, rs, ps, c) in layers.iter().filter(|l| l.3 > 0) {
        let (z, rho, pr) = (zs / c as f64, rs / c as f64, ps / c as f64);
        let r = (1.0 + k * (top - z)).powf(1.0 / 6.0);
        let exact = b * (r.powi(7) - 1.0);
        worst_rho = worst_rho.max((rho / (rho0 * r) - 1.0).abs());
        worst_p = worst_p.max(((pr - exact) / bottom).abs());
    }
    (worst_rho, worst_p)
}

fn check(dim: Dim, n: usize) {
    let mut d = column(dim, n);
    let p = d.params().unwrap();
    let mass_top = n as f64 * d.config().particle_spacing_m;
    // dp/dρ = c²(ρ/ρ0)⁶, largest at the foot, where (ρ/ρ0)⁶ = 1 + 6gL/c².
    let (c2, gl) = ((p.c as f64).powi(2), p.gravity as f64 * mass_top);
    let to_pressure = c2 * (1.0 + 6.0 * gl / c2) / gl;
    let (start_bound, bound) = (1.0e-3, 2.0e-3);
    d.substep(1.0).unwrap();
    let start = profile_errors(&d, n);
    let mut worst = start;
    for _ in 1..100 {
        d.substep(1.0).unwrap();
        let (r, pr) = profile_errors(&d, n);
        worst = (worst.0.max(r), worst.1.max(pr));
    }
    println!(
        "{dim:?} {n}^d with gravity: worst layer density at the first substep {:.3}% (bound {:.2}%), \
         over 100 substeps {:.3}% (bound {:.2}%); pressure, of the bottom pressure, {:.2}% (bound {:.1}%) and {:.2}% (bound {:.1}%)",
        100.0 * start.0,
        100.0 * start_bound,
        100.0 * worst.0,
        100.0 * bound,
        100.0 * start.1,
        100.0 * start_bound * to_pressure,
        100.0 * worst.1,
        100.0 * bound * to_pressure
    );
    assert!(
        start.0 < start_bound,
        "{dim:?}: density {:.4}% at the start",
        100.0 * start.0
    );
    assert!(
        start.1 < start_bound * to_pressure,
        "{dim:?}: pressure {:.3}% at the start",
        100.0 * start.1
    );
    assert!(worst.0 < bound, "{dim:?}: density {:.4}%", 100.0 * worst.0);
    assert!(
        worst.1 < bound * to_pressure,
        "{dim:?}: pressure {:.3}%",
        100.0 * worst.1
    );
}

#[test]
fn a_column_with_gravity_starts_in_hydrostatic_equilibrium_2d() {
    check(Dim::Two, 20);
}

#[test]
fn a_column_with_gravity_starts_in_hydrostatic_equilibrium_3d() {
    check(Dim::Three, 10);
}

/// The compressed heights: the inverse pair, zero at the ground, and the
/// mass below a height equal to the profile's integral (trapezoids).
#[test]
fn mass_heights_integrate_the_hydrostatic_density() {
    let d = column(Dim::Two, 20);
    let p = d.params().unwrap();
    let top = 200.0f32;
    assert_eq!(p.height(0.0, top), 0.0);
    let (rho0, g, b) = (p.rho0 as f64, p.gravity as f64, p.b as f64);
    let k = 6.0 * rho0 * g / (7.0 * b);
    let crest = p.height(top, top) as f64;
    assert!(
        crest < top as f64 && crest > 0.97 * top as f64,
        "top at {crest}"
    );
    for zeta in [10.0f32, 55.0, 150.0, 199.0, 230.0] {
        let z = p.height(zeta, top) as f64;
        let back = p.mass_height(z as f32, top);
        assert!((back - zeta).abs() < 1e-3, "{zeta} → {z} → {back}");
        let steps = 2000;
        let mass: f64 = (0..steps)
            .map(|s| {
                let r = |z: f64| (1.0 + k * (crest - z)).powf(1.0 / 6.0);
                let (z0, z1) = (
                    z * s as f64 / steps as f64,
                    z * (s + 1) as f64 / steps as f64,
                );
                0.5 * (r(z0) + r(z1)) * (z1 - z0)
            })
            .sum();
        assert!((mass - zeta as f64).abs() < 1e-3, "{zeta}: integral {mass}");
    }
}
