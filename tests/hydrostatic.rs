//! A still column with gravity (WCSPH) against the hydrostatic solution of
//! the Tait equation of state: (ρ/ρ0)⁶ = 1 + K(H − z), K = 6ρ0g/(7B), whose
//! top H (pressure 0) holds the column's mass. The fill lays the fluid, the
//! ring and the lid at that profile's heights and the ghosts stand for air at
//! their own density; the solver takes the hydrostatic pressure off and adds
//! its force exactly, and calibrates the compressed lattice's density sums
//! (`sim::wcsph::hydrostatic`), so the column starts at rest.
//!
//! The target (the accuracy issue, 1c): every layer's mean density and mean
//! pressure within 1% of the solution. Pressure is measured against the
//! bottom pressure ρ0gL (L the column's mass height): relative to the local
//! pressure the error is undefined at the top, where the pressure is 0.
//! Through the equation of state, 1% of the bottom pressure is a density
//! error of 0.01·gL/(c²(1 + 6gL/c²)) (dp/dρ at the foot): 0.021% at
//! c = 300 m/s and L = 200 m, which is the density bound here, tighter than
//! the 1%.
//!
//! Before the hydrostatic part was taken off, the symmetric pressure
//! gradient of the lattice fell a few per cent short of ρg, the column
//! sagged at once and a jet started along the ground at the ring (0.3 m/s
//! within 10 substeps); over 1000–4000 substeps the layers' pressure ended
//! 16–44% of the bottom pressure off (docs/physics.md).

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

/// The density error that is 1% of the bottom pressure through the
/// equation of state at the column's foot, 0.01·gL/(c²(1 + 6gL/c²)) (see
/// the module doc).
fn density_bound(d: &Domain, n: usize) -> f64 {
    let p = d.params().unwrap();
    let gl = p.gravity as f64 * n as f64 * d.config().particle_spacing_m;
    let c2 = (p.c as f64).powi(2);
    0.01 * gl / (c2 * (1.0 + 6.0 * gl / c2))
}

fn max_speed(d: &Domain) -> f32 {
    let parts = d.particles().unwrap();
    (0..parts.pos.len())
        .filter(|&i| parts.set[i] == Set::Sph)
        .map(|i| parts.vel[i].length())
        .fold(0.0, f32::max)
}

/// The undisturbed column stays at rest: over `substeps`, no particle
/// reaches 1 cm/s and every layer stays within the bounds.
fn stays(dim: Dim, n: usize, substeps: usize) {
    let mut d = column(dim, n);
    let rho_bound = density_bound(&d, n);
    let (mut worst, mut fastest) = ((0.0f64, 0.0f64), 0.0f32);
    for _ in 0..substeps {
        d.substep(1.0).unwrap();
        let (r, pr) = profile_errors(&d, n);
        worst = (worst.0.max(r), worst.1.max(pr));
        fastest = fastest.max(max_speed(&d));
    }
    println!(
        "{dim:?} {n}^d with gravity, {substeps} substeps from the lattice: fastest particle {:.2} mm/s (bound 10), \
         worst layer density {:.5}% (bound {:.3}%), pressure {:.4}% of the bottom pressure (bound 1%)",
        1000.0 * fastest,
        100.0 * worst.0,
        100.0 * rho_bound,
        100.0 * worst.1
    );
    assert!(fastest < 0.01, "{dim:?}: a particle reached {fastest} m/s");
    assert!(
        worst.0 < rho_bound,
        "{dim:?}: density {:.4}%",
        100.0 * worst.0
    );
    assert!(worst.1 < 0.01, "{dim:?}: pressure {:.3}%", 100.0 * worst.1);
}

/// A column disturbed by up to 0.2 spacings per axis settles to the
/// solution: after `seconds`, every layer within the bounds.
fn settles(dim: Dim, n: usize, seconds: f64) {
    let mut d = column(dim, n);
    let rho_bound = density_bound(&d, n);
    d.perturb(0.2 * d.config().particle_spacing_m, 7).unwrap();
    let start = profile_errors(&d, n);
    let mut t = 0.0;
    while t < seconds {
        t += d.substep(1.0).unwrap();
    }
    let (r, pr) = profile_errors(&d, n);
    println!(
        "{dim:?} {n}^d with gravity, disturbed by 0.2 spacings (layers {:.3}% / {:.2}% off at the start): after {t:.1} s \
         worst layer density {:.5}% (bound {:.3}%), pressure {:.3}% of the bottom pressure (bound 1%), fastest particle {:.1} mm/s",
        100.0 * start.0,
        100.0 * start.1,
        100.0 * r,
        100.0 * rho_bound,
        100.0 * pr,
        1000.0 * max_speed(&d)
    );
    assert!(r < rho_bound, "{dim:?}: density {:.4}%", 100.0 * r);
    assert!(pr < 0.01, "{dim:?}: pressure {:.3}%", 100.0 * pr);
}

#[test]
fn a_column_with_gravity_stays_in_hydrostatic_equilibrium_2d() {
    stays(Dim::Two, 20, 2000);
}

#[test]
fn a_column_with_gravity_stays_in_hydrostatic_equilibrium_3d() {
    stays(Dim::Three, 10, 1000);
}

#[test]
fn a_disturbed_column_with_gravity_settles_to_the_hydrostatic_solution_2d() {
    settles(Dim::Two, 20, 30.0);
}

#[test]
fn a_disturbed_column_with_gravity_settles_to_the_hydrostatic_solution_3d() {
    settles(Dim::Three, 10, 20.0);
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
