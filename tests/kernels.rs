//! Each kernel integrates to 1 over its support, in 2D and 3D, and each
//! gradient/Laplacian matches finite differences of its kernel.

use glam::Vec3;
use windsph::sph::Kernels;
use windsph::Dim;

/// Midpoint-rule integral of `w(r)` over the disc/ball of radius h, on a
/// Cartesian grid of `n` cells across the support (the cell centres never hit
/// r = 0, where the viscosity kernel has its integrable singularity).
fn integrate(dim: Dim, h: f64, n: usize, w: impl Fn(f64) -> f64) -> f64 {
    let d = 2.0 * h / n as f64;
    let c = |i: usize| -h + (i as f64 + 0.5) * d;
    let mut sum = 0.0;
    match dim {
        Dim::Two => {
            for i in 0..n {
                for j in 0..n {
                    sum += w((c(i).powi(2) + c(j).powi(2)).sqrt());
                }
            }
            sum * d * d
        }
        Dim::Three => {
            for i in 0..n {
                for j in 0..n {
                    for k in 0..n {
                        sum += w((c(i).powi(2) + c(j).powi(2) + c(k).powi(2)).sqrt());
                    }
                }
            }
            sum * d * d * d
        }
    }
}

/// The integrals must be 1 to 1e-3 (the tolerance); the quadrature's
/// own error at these resolutions is below 1e-4 for the smooth kernels and a
/// few 1e-4 for the singular viscosity kernel.
const TOL: f64 = 1e-3;

#[test]
fn kernels_integrate_to_one() {
    for (dim, n) in [(Dim::Two, 2000), (Dim::Three, 240)] {
        for h in [0.7, 40.0] {
            let k = Kernels::new(dim, h);
            let poly6 = integrate(dim, h, n, |r| k.poly6((r * r) as f32) as f64);
            let spiky = integrate(dim, h, n, |r| k.spiky(r as f32) as f64);
            let visc = integrate(dim, h, n, |r| k.viscosity(r));
            for (name, v) in [("poly6", poly6), ("spiky", spiky), ("viscosity", visc)] {
                assert!((v - 1.0).abs() < TOL, "{dim:?} h={h}: ∫{name} = {v}");
            }
        }
    }
}

/// Central differences with step e have error O(e²·W'''); at e = 1e-3·h in
/// f64 that is far below the 1e-3 relative tolerance (f32 kernel values are
/// compared at 1e-3 relative, their rounding is ~1e-7).
#[test]
fn gradients_match_finite_differences() {
    for dim in [Dim::Two, Dim::Three] {
        let h = 10.0f64;
        let k = Kernels::new(dim, h);
        for &r in &[0.5f64, 2.0, 4.0, 7.5, 9.5] {
            // The f32 kernels (spiky, poly6) are differenced with
            // e = 10⁻²·min(r, h−r), the scale on which their profiles vary:
            // truncation ~(e/scale)²/6 < 2e-5 and f32 rounding
            // ~1.2e-7·W/(2e·W') < 5e-4 of W' (worst: poly6 at r = h/20).
            // The f64 viscosity kernel uses e = 10⁻³·r: its log term has
            // derivatives growing as 1/rⁿ near the origin.
            let e: f64 = 1e-2 * r.min(h - r);
            let ev: f64 = 1e-3 * r;
            let dir = match dim {
                Dim::Two => Vec3::new(0.6, 0.0, 0.8),
                Dim::Three => Vec3::new(0.48, 0.6, 0.64),
            };
            let rij = dir * r as f32;
            // Spiky gradient: d/dr of the f64 spiky profile.
            let spiky = |r: f64| k.spiky(r as f32) as f64;
            let d_spiky = (spiky(r + e) - spiky(r - e)) / (2.0 * e);
            let g = k.spiky_grad(rij, r as f32);
            let expect = dir * d_spiky as f32;
            assert!(
                (g - expect).length() <= 1e-3 * expect.length() + 1e-9,
                "{dim:?} spiky ∇ at r={r}: {g} vs {expect}"
            );
            // Poly6 gradient.
            let poly6 = |r: f64| k.poly6((r * r) as f32) as f64;
            let d_poly6 = (poly6(r + e) - poly6(r - e)) / (2.0 * e);
            let g = k.poly6_grad(rij, (r * r) as f32);
            let expect = dir * d_poly6 as f32;
            assert!(
                (g - expect).length() <= 1e-3 * expect.length() + 1e-12,
                "{dim:?} poly6 ∇ at r={r}: {g} vs {expect}"
            );
            // Viscosity Laplacian: W'' + (d−1)/r · W' of the radial profile.
            let w = |r: f64| k.viscosity(r);
            let d1 = (w(r + ev) - w(r - ev)) / (2.0 * ev);
            let d2 = (w(r + ev) - 2.0 * w(r) + w(r - ev)) / (ev * ev);
            let dm1 = match dim {
                Dim::Two => 1.0,
                Dim::Three => 2.0,
            };
            let lap = d2 + dm1 / r * d1;
            let got = k.visc_laplacian(r as f32) as f64;
            assert!(
                (got - lap).abs() <= 1e-3 * lap.abs(),
                "{dim:?} viscosity ∇² at r={r}: {got} vs {lap}"
            );
        }
    }
}

#[test]
fn kernels_vanish_at_and_beyond_the_support() {
    for dim in [Dim::Two, Dim::Three] {
        let k = Kernels::new(dim, 3.0);
        assert_eq!(k.poly6(9.0), 0.0);
        assert_eq!(k.spiky(3.0), 0.0);
        assert_eq!(k.visc_laplacian(3.5), 0.0);
        assert_eq!(k.spiky_grad(Vec3::X * 3.0, 3.0), Vec3::ZERO);
        assert!(k.viscosity(2.999).abs() < 1e-9);
    }
}
