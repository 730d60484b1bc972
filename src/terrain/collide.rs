//! Swept collision against the triangulated height field.
//!
//! A particle moving from `p0` (above the surface) to `p1` is tested along the
//! whole segment, cell by cell (a 2D DDA over the grid), and in each cell
//! against both triangles; so a fast particle cannot pass through a ridge
//! thinner than its step even when `p1` lies above the ground again.

use super::HeightField;
use glam::DVec3;

/// Where a segment first enters the solid.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Hit {
    /// Fraction of the segment, in [0, 1].
    pub t: f64,
    pub point: DVec3,
    /// Upward unit normal of the triangle that was hit.
    pub normal: DVec3,
}

/// A segment crossing more cells than this is cut short (a particle never
/// moves that far in one substep; this only bounds the work on bad input).
const MAX_CELLS_PER_SWEEP: usize = 100_000;

impl HeightField {
    /// The first point where the segment `p0 → p1` goes below the triangulated
    /// surface, or `None` if it stays above (or on) it all the way.
    pub fn sweep(&self, p0: DVec3, p1: DVec3) -> Option<Hit> {
        let (cx, cy) = self.cell_size();
        let (ox, oy) = self.origin();
        let (u0, v0) = ((p0.x - ox) / cx, (p0.y - oy) / cy);
        let (u1, v1) = ((p1.x - ox) / cx, (p1.y - oy) / cy);
        if !(u0.is_finite() && v0.is_finite() && u1.is_finite() && v1.is_finite()) {
            return None;
        }
        let (du, dv, dz) = (u1 - u0, v1 - v0, p1.z - p0.z);
        let mut i = u0.floor() as i64;
        let mut j = v0.floor() as i64;
        let step_i: i64 = if du > 0.0 { 1 } else { -1 };
        let step_j: i64 = if dv > 0.0 { 1 } else { -1 };
        let t_delta_u = if du != 0.0 {
            1.0 / du.abs()
        } else {
            f64::INFINITY
        };
        let t_delta_v = if dv != 0.0 {
            1.0 / dv.abs()
        } else {
            f64::INFINITY
        };
        let mut t_max_u = if du > 0.0 {
            (i as f64 + 1.0 - u0) / du
        } else if du < 0.0 {
            (u0 - i as f64) / -du
        } else {
            f64::INFINITY
        };
        let mut t_max_v = if dv > 0.0 {
            (j as f64 + 1.0 - v0) / dv
        } else if dv < 0.0 {
            (v0 - j as f64) / -dv
        } else {
            f64::INFINITY
        };
        let mut t_enter = 0.0f64;
        for _ in 0..MAX_CELLS_PER_SWEEP {
            let t_exit = t_max_u.min(t_max_v).min(1.0);
            let z_lo = (p0.z + dz * t_enter).min(p0.z + dz * t_exit);
            if z_lo <= self.cell_max(i, j) {
                if let Some(hit) =
                    self.sweep_cell(i, j, (u0, v0, p0.z), (du, dv, dz), t_enter, t_exit)
                {
                    let point = p0 + (p1 - p0) * hit.0;
                    let normal = DVec3::new(-hit.1 / cx, -hit.2 / cy, 1.0).normalize();
                    return Some(Hit {
                        t: hit.0,
                        point,
                        normal,
                    });
                }
            }
            if t_exit >= 1.0 {
                return None;
            }
            if t_max_u < t_max_v {
                i += step_i;
                t_enter = t_max_u;
                t_max_u += t_delta_u;
            } else {
                j += step_j;
                t_enter = t_max_v;
                t_max_v += t_delta_v;
            }
        }
        None
    }

    /// Within virtual cell (i, j), for t in [ta, tb]: the first t where the
    /// segment goes below a triangle, with that triangle's slopes (b, c) in
    /// cell-local coordinates.
    fn sweep_cell(
        &self,
        i: i64,
        j: i64,
        start: (f64, f64, f64),
        delta: (f64, f64, f64),
        ta: f64,
        tb: f64,
    ) -> Option<(f64, f64, f64)> {
        let planes = self.cell_planes(i, j);
        let local = |t: f64| {
            (
                start.0 + delta.0 * t - i as f64,
                start.1 + delta.1 * t - j as f64,
                start.2 + delta.2 * t,
            )
        };
        // Split [ta, tb] where the path crosses the diagonal fu = fv.
        let (fa, fb) = (local(ta), local(tb));
        let (da, db) = (fa.0 - fa.1, fb.0 - fb.1);
        let mut cuts = [ta, tb, tb];
        let mut n = 2;
        if (da > 0.0 && db < 0.0) || (da < 0.0 && db > 0.0) {
            cuts = [ta, ta + (tb - ta) * da / (da - db), tb];
            n = 3;
        }
        for k in 0..n - 1 {
            let (s, e) = (cuts[k], cuts[k + 1]);
            let mid = local(0.5 * (s + e));
            let (a, b, c) = if mid.0 >= mid.1 { planes[0] } else { planes[1] };
            let f = |t: f64| {
                let (fu, fv, z) = local(t);
                z - (a + b * fu + c * fv)
            };
            let (f0, f1) = (f(s), f(e));
            if f0 < 0.0 {
                return Some((s, b, c));
            }
            if f1 < 0.0 {
                return Some((s + (e - s) * f0 / (f0 - f1), b, c));
            }
        }
        None
    }
}
