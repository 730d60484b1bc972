//! The smoothing kernels of thesis 3.1, all in one place, each with its
//! normalisation per dimension. `h` is the support radius (the kernel is zero
//! for r ≥ h), as in Müller et al. 2003.
//!
//! Normalisations, derived so that each kernel integrates to 1 over its support
//! (the thesis prints some with errors, noted per kernel):
//!
//! | kernel | 2D | 3D |
//! |---|---|---|
//! | poly6 `K(h²−r²)³` | 4/(πh⁸) (eq. 36) | 315/(64πh⁹) (eq. 37) |
//! | spiky `K(h−r)³` | 10/(πh⁵) | 15/(πh⁶) |
//! | spiky gradient `−3K(h−r)² r̂` | −30/(πh⁵)(h−r)² r̂ (eq. 42 omits sign and direction) | −45/(πh⁶)(h−r)² r̂ (eq. 43 prints the kernel 15/(πh⁶)(h−r)³ instead) |
//! | viscosity Laplacian | 40/(πh⁵)(h−r) (eq. 45 prints 20) | 45/(πh⁶)(h−r) (eq. 46) |
//!
//! The 3D viscosity kernel is Müller's `15/(2πh³)(−r³/2h³ + r²/h² + h/2r − 1)`.
//! Its Laplacian is proportional to (h−r) only in 3D, so the 2D kernel is
//! derived anew from ∇²W = C(h−r) with W(h) = W'(h) = 0:
//! `W = 40/(πh⁵)·(h r²/4 − r³/9 − 5h³/36 + (h³/6)·ln(h/r))`. Both have an
//! integrable singularity at r = 0 (the 2D/3D Green's function), which the
//! Laplacian form of the viscosity force never evaluates (v_j − v_i = 0 there).

use crate::config::Dim;
use glam::Vec3;
use std::f64::consts::PI;

/// The kernels of one support radius in one dimension, normalisations precomputed.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Kernels {
    pub dim: Dim,
    /// Support radius.
    pub h: f32,
    pub h2: f32,
    poly6_k: f32,
    spiky_k: f32,
    visc_lap_k: f32,
}

impl Kernels {
    pub fn new(dim: Dim, h: f64) -> Self {
        let (poly6_k, spiky_k, visc_lap_k) = match dim {
            Dim::Two => (
                4.0 / (PI * h.powi(8)),
                10.0 / (PI * h.powi(5)),
                40.0 / (PI * h.powi(5)),
            ),
            Dim::Three => (
                315.0 / (64.0 * PI * h.powi(9)),
                15.0 / (PI * h.powi(6)),
                45.0 / (PI * h.powi(6)),
            ),
        };
        Kernels {
            dim,
            h: h as f32,
            h2: (h * h) as f32,
            poly6_k: poly6_k as f32,
            spiky_k: spiky_k as f32,
            visc_lap_k: visc_lap_k as f32,
        }
    }

    /// Poly6 kernel at squared distance `r2` (density, interpolation).
    #[inline(always)]
    pub fn poly6(&self, r2: f32) -> f32 {
        if r2 >= self.h2 {
            return 0.0;
        }
        let d = self.h2 - r2;
        self.poly6_k * d * d * d
    }

    /// Gradient of poly6 with respect to the first point, for `rij = xi − xj`.
    #[inline(always)]
    pub fn poly6_grad(&self, rij: Vec3, r2: f32) -> Vec3 {
        if r2 >= self.h2 {
            return Vec3::ZERO;
        }
        let d = self.h2 - r2;
        rij * (-6.0 * self.poly6_k * d * d)
    }

    /// Spiky kernel at distance `r` (the near-density kernel).
    #[inline(always)]
    pub fn spiky(&self, r: f32) -> f32 {
        if r >= self.h {
            return 0.0;
        }
        let d = self.h - r;
        self.spiky_k * d * d * d
    }

    /// Gradient of the spiky kernel with respect to the first point, for
    /// `rij = xi − xj` of length `r`. Zero at r = 0 (no direction).
    #[inline(always)]
    pub fn spiky_grad(&self, rij: Vec3, r: f32) -> Vec3 {
        if r >= self.h || r <= 0.0 {
            return Vec3::ZERO;
        }
        let d = self.h - r;
        rij * (-3.0 * self.spiky_k * d * d / r)
    }

    /// Laplacian of the viscosity kernel at distance `r` (r > 0).
    #[inline(always)]
    pub fn visc_laplacian(&self, r: f32) -> f32 {
        if r >= self.h {
            return 0.0;
        }
        self.visc_lap_k * (self.h - r)
    }

    /// The viscosity kernel itself, for tests of its normalisation and Laplacian.
    pub fn viscosity(&self, r: f64) -> f64 {
        let h = self.h as f64;
        if r >= h || r <= 0.0 {
            return 0.0;
        }
        match self.dim {
            Dim::Two => {
                40.0 / (PI * h.powi(5))
                    * (h * r * r / 4.0 - r.powi(3) / 9.0 - 5.0 * h.powi(3) / 36.0
                        + h.powi(3) / 6.0 * (h / r).ln())
            }
            Dim::Three => {
                15.0 / (2.0 * PI * h.powi(3))
                    * (-r.powi(3) / (2.0 * h.powi(3)) + r * r / (h * h) + h / (2.0 * r) - 1.0)
            }
        }
    }
}
