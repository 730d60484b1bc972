//! The ground the fluid sees: an upper envelope of the terrain that the
//! particle lattice can follow.
//!
//! The fluid stands in vertical columns on a lattice of spacing Δ and its
//! column top follows the ground. Where the ground rises steeply from one
//! column to the next (beyond 45° by more than Δ) neighbouring columns and
//! their lids no longer overlap, and the air leaks out of the gap; kinks
//! sharper than the kernel's support leave the ghost layers spread apart
//! and the columns meeting the ground unevenly. The fluid therefore stands
//! on an envelope of the terrain, never below it, whose slope is limited and
//! whose kinks are rounded over a few spacings: cliffs and steep faces
//! become ramps of the limiting slope at their foot, valleys narrower than
//! the rounding fill in, crests keep their height, and gentle ground is left
//! nearly as it is. The extremes matrix (`tests/extremes.rs`,
//! docs/robustness.md) chose the two numbers.

use super::HeightField;

/// Turn of the ground's slope (rise over run) within one rounding
/// half-width beyond which a kink is rounded: a curvature radius under two
/// half-widths, six spacings, about three kernel supports. A smooth hill
/// turns less (a 150 m Gaussian of 200 m half-width: a 133 m radius at its
/// crest) and is left as it is.
pub const KINK_SLOPE_TURN: f64 = 0.5;

/// Steepest slope (rise over run, 26.6°) of the fluid's ground: one lattice
/// column stands at most half a spacing above the next, so that their
/// layers interleave rather than leave gaps.
pub const MAX_FLUID_SLOPE: f64 = 0.5;

/// Half-width of the square over which the fluid's ground is rounded, in
/// particle spacings: 1.5 kernel supports at the default smoothing ratio,
/// so that the ground's normal turns little within one particle's support.
pub const ROUNDING_SPACINGS: f64 = 3.0;

impl HeightField {
    /// The smallest surface above this one whose slope is at most
    /// `max_slope` (over the grid's eight neighbours), dilated (the maximum)
    /// over the square of half-width `radius_m` and then averaged over the
    /// same square: kinks and hollows narrower than the square are rounded
    /// and filled, crests keep their height, and sloping ground is raised by
    /// at most its slope times `radius_m` along each axis.
    ///
    /// Invariants: every grid value is at least the original one (each
    /// point's own height is in the maximum of every point its average
    /// covers), and the slope bound survives both the maximum and the mean.
    pub fn upper_envelope(&self, max_slope: f64, radius_m: f64) -> HeightField {
        let (cols, rows) = (self.cols(), self.rows());
        let (cx, cy) = self.cell_size();
        // f32 as the grid itself, so that a grid near the size limit needs
        // one more copy, not two; the means sum in f64.
        let mut h = self.heights().to_vec();
        lipschitz_envelope(
            &mut h,
            cols,
            rows,
            (max_slope * cx) as f32,
            (max_slope * cy) as f32,
        );
        let kx = (radius_m / cx).floor() as usize;
        let ky = (radius_m / cy).floor() as usize;
        window(&mut h, cols, rows, kx, ky, max_over);
        window(&mut h, cols, rows, kx, ky, mean_over);
        let original = self.heights();
        // The mean rounds: never let that go below the terrain. Only the
        // rounding: by construction the mean is at least the terrain.
        for (v, &g) in h.iter_mut().zip(original) {
            debug_assert!(g - *v <= 1e-5 * g.abs().max(1.0), "{v} under {g}");
            *v = v.max(g);
        }
        let (ox, oy) = self.origin();
        HeightField::new(h, cols, rows, cx, cy, ox, oy)
            .expect("an envelope of a valid grid is a valid grid")
    }
}

impl HeightField {
    /// The ground the fluid stands on: this surface where the lattice can
    /// follow it, [`HeightField::upper_envelope`] where it cannot, and a
    /// smooth blend between. The envelope is needed where the slope exceeds
    /// `max_slope` (the slope-limited surface stands above the terrain) and
    /// at kinks, where the slope turns by more than [`KINK_SLOPE_TURN`]
    /// between points `radius_m` apart along a row or a column. That need is
    /// dilated over the square of half-width `radius_m` and averaged over
    /// the same square into a weight w from 0 to 1, and the ground is
    /// terrain + w·(envelope − terrain), slope-limited once more (the
    /// blend's own gradient can add to the slope where w turns).
    ///
    /// Rounding a smooth hill everywhere widens it by the dilation and
    /// moves the fastest air upwind of its summit; here such a hill keeps
    /// its shape exactly. Invariants as the envelope's: never below this
    /// surface, slope at most `max_slope`, and equal to the envelope where
    /// every point within `radius_m` needs it.
    pub fn fluid_envelope(&self, max_slope: f64, radius_m: f64) -> HeightField {
        let (cols, rows) = (self.cols(), self.rows());
        let (cx, cy) = self.cell_size();
        let g = self.heights();
        let full = self.upper_envelope(max_slope, radius_m);
        let mut limited = g.to_vec();
        let (sx, sy) = ((max_slope * cx) as f32, (max_slope * cy) as f32);
        lipschitz_envelope(&mut limited, cols, rows, sx, sy);
        let at = |c: usize, r: usize| r * cols + c;
        // Second differences over ±radius (at least one cell), as the turn
        // of the slope across that span.
        let kx = ((radius_m / cx).round() as usize).max(1);
        let ky = ((radius_m / cy).round() as usize).max(1);
        let turn = |c: usize, r: usize| -> f64 {
            let mut t = 0.0f64;
            if c >= kx && c + kx < cols {
                let d = (g[at(c + kx, r)] as f64 - 2.0 * g[at(c, r)] as f64
                    + g[at(c - kx, r)] as f64)
                    / (kx as f64 * cx);
                t = t.max(d.abs());
            }
            if r >= ky && r + ky < rows {
                let d = (g[at(c, r + ky)] as f64 - 2.0 * g[at(c, r)] as f64
                    + g[at(c, r - ky)] as f64)
                    / (ky as f64 * cy);
                t = t.max(d.abs());
            }
            t
        };
        let mut w = vec![0.0f32; g.len()];
        for r in 0..rows {
            for c in 0..cols {
                let i = at(c, r);
                // Heights to f32 rounding: the limited surface is the
                // terrain wherever the slope bound holds.
                let raised = limited[i] - g[i] > 1e-4 * g[i].abs().max(1.0);
                if raised || turn(c, r) > KINK_SLOPE_TURN {
                    w[i] = 1.0;
                }
            }
        }
        let (wx, wy) = (
            (radius_m / cx).floor() as usize,
            (radius_m / cy).floor() as usize,
        );
        window(&mut w, cols, rows, wx, wy, max_over);
        window(&mut w, cols, rows, wx, wy, mean_over);
        let mut h: Vec<f32> = g
            .iter()
            .zip(full.heights())
            .zip(&w)
            .map(|((&t, &e), &k)| if k >= 1.0 { e } else { t + k * (e - t) })
            .collect();
        lipschitz_envelope(&mut h, cols, rows, sx, sy);
        for (v, &t) in h.iter_mut().zip(g) {
            *v = v.max(t);
        }
        let (ox, oy) = self.origin();
        HeightField::new(h, cols, rows, cx, cy, ox, oy)
            .expect("a blend of valid grids is a valid grid")
    }
}

/// In place: h ← max over grid points q of h(q) − chamfer distance × slope,
/// with steps `sx` (a column), `sy` (a row) and their diagonal. Two sweeps,
/// forward and backward, propagate every cone (as in a chamfer distance
/// transform).
fn lipschitz_envelope(h: &mut [f32], cols: usize, rows: usize, sx: f32, sy: f32) {
    let sd = (sx * sx + sy * sy).sqrt();
    let at = |c: usize, r: usize| r * cols + c;
    for r in 0..rows {
        for c in 0..cols {
            let mut v = h[at(c, r)];
            if c > 0 {
                v = v.max(h[at(c - 1, r)] - sx);
            }
            if r > 0 {
                v = v.max(h[at(c, r - 1)] - sy);
                if c > 0 {
                    v = v.max(h[at(c - 1, r - 1)] - sd);
                }
                if c + 1 < cols {
                    v = v.max(h[at(c + 1, r - 1)] - sd);
                }
            }
            h[at(c, r)] = v;
        }
    }
    for r in (0..rows).rev() {
        for c in (0..cols).rev() {
            let mut v = h[at(c, r)];
            if c + 1 < cols {
                v = v.max(h[at(c + 1, r)] - sx);
            }
            if r + 1 < rows {
                v = v.max(h[at(c, r + 1)] - sy);
                if c + 1 < cols {
                    v = v.max(h[at(c + 1, r + 1)] - sd);
                }
                if c > 0 {
                    v = v.max(h[at(c - 1, r + 1)] - sd);
                }
            }
            h[at(c, r)] = v;
        }
    }
}

/// In place: each value becomes `reduce` of the square of half-widths
/// `kx`, `ky` around it, cut at the grid's edges. Separable: rows, then
/// columns.
fn window(
    h: &mut [f32],
    cols: usize,
    rows: usize,
    kx: usize,
    ky: usize,
    reduce: fn(&mut [f32], usize, &mut Vec<f64>),
) {
    let (mut line, mut scratch) = (Vec::new(), Vec::new());
    if kx > 0 {
        for row in h.chunks_exact_mut(cols) {
            reduce(row, kx, &mut scratch);
        }
    }
    if ky > 0 {
        for c in 0..cols {
            line.clear();
            line.extend((0..rows).map(|r| h[r * cols + c]));
            reduce(&mut line, ky, &mut scratch);
            for (r, &v) in line.iter().enumerate() {
                h[r * cols + c] = v;
            }
        }
    }
}

/// Each value of `line` becomes the maximum within `k` places of it.
fn max_over(line: &mut [f32], k: usize, src: &mut Vec<f64>) {
    src.clear();
    src.extend(line.iter().map(|&v| v as f64));
    let n = line.len();
    for (i, out) in line.iter_mut().enumerate() {
        let (a, b) = (i.saturating_sub(k), (i + k).min(n - 1));
        *out = src[a..=b].iter().copied().fold(f64::MIN, f64::max) as f32;
    }
}

/// Each value of `line` becomes the mean within `k` places of it (prefix
/// sums).
fn mean_over(line: &mut [f32], k: usize, sum: &mut Vec<f64>) {
    let n = line.len();
    sum.clear();
    sum.push(0.0);
    for i in 0..n {
        sum.push(sum[i] + line[i] as f64);
    }
    for (i, out) in line.iter_mut().enumerate() {
        let (a, b) = (i.saturating_sub(k), (i + k).min(n - 1));
        *out = ((sum[b + 1] - sum[a]) / (b + 1 - a) as f64) as f32;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A plateau 200 m high between 85° cliffs, on rough value noise.
    fn cliff_on_noise() -> HeightField {
        let rise = 85f64.to_radians().tan();
        HeightField::from_fn(161, 81, 5.0, -400.0, -200.0, |x, y| {
            let noise = ((x * 0.37).sin() * (y * 0.23).cos() + 1.0) * 7.5;
            (rise * (100.0 - x.abs())).clamp(0.0, 200.0) + noise
        })
        .unwrap()
    }

    #[test]
    fn the_envelope_is_never_below_the_terrain_and_keeps_its_slope_bound() {
        let t = cliff_on_noise();
        let e = t.upper_envelope(0.5, 30.0);
        let (cols, rows) = (t.cols(), t.rows());
        let (g, h) = (t.heights(), e.heights());
        for i in 0..g.len() {
            assert!(
                h[i] >= g[i],
                "point {i}: envelope {} under terrain {}",
                h[i],
                g[i]
            );
        }
        // Neighbours along a row or a column differ by at most slope × cell
        // (5 m: 2.5 m), up to f32 rounding of heights near 200 m.
        let bound = 0.5 * 5.0 + 1e-4;
        let mut steepest = 0.0f32;
        for r in 0..rows {
            for c in 0..cols {
                let v = h[r * cols + c];
                if c + 1 < cols {
                    steepest = steepest.max((h[r * cols + c + 1] - v).abs());
                }
                if r + 1 < rows {
                    steepest = steepest.max((h[(r + 1) * cols + c] - v).abs());
                }
            }
        }
        assert!(
            steepest <= bound,
            "steepest step {steepest} m over 5 m cells"
        );
        // The terrain itself is 57 m a cell at its cliffs: the bound bites.
        assert!(t.heights().windows(2).any(|w| (w[1] - w[0]).abs() > 50.0));
    }

    #[test]
    fn the_cliff_foot_becomes_a_ramp_and_the_crest_keeps_its_height() {
        let rise = 85f64.to_radians().tan();
        let t = HeightField::from_fn(161, 3, 5.0, -400.0, 0.0, |x, _| {
            (rise * (100.0 - x.abs())).clamp(0.0, 200.0)
        })
        .unwrap();
        let e = t.upper_envelope(0.5, 0.0);
        // 100 m out from the cliff's top edge (x = 82.5 m) the ramp of slope
        // 0.5 stands 200 − 0.5·100 m high: the smallest such surface.
        let at = |x: f64| e.height(x, 5.0);
        assert!((at(0.0) - 200.0).abs() < 1e-3, "{}", at(0.0));
        let edge = 100.0 - 200.0 / rise;
        for d in [20.0, 100.0, 300.0] {
            let x = edge + d;
            let want = (200.0 - 0.5 * d).max(t.height(x, 5.0));
            // The grid's 5 m cells put the edge between nodes: within one.
            assert!(
                (at(x) - want).abs() <= 2.5 + 1e-3,
                "x {x}: {} against {want}",
                at(x)
            );
        }
    }

    #[test]
    fn flat_ground_is_unchanged_and_a_plane_is_raised_by_its_slope_times_the_radius() {
        let flat = HeightField::from_fn(40, 30, 10.0, 0.0, 0.0, |_, _| 123.0).unwrap();
        assert_eq!(flat.upper_envelope(0.5, 60.0).heights(), flat.heights());
        let plane = HeightField::from_fn(80, 60, 10.0, 0.0, 0.0, |x, y| 0.3 * x + 0.1 * y).unwrap();
        let e = plane.upper_envelope(0.5, 60.0);
        // Away from the edges the square's maximum is at its corner,
        // 0.3·60 + 0.1·60 = 24 m up, and the mean of a plane is the plane.
        for (x, y) in [(200.0, 200.0), (400.0, 300.0), (500.0, 150.0)] {
            let raise = e.height(x, y) - plane.height(x, y);
            assert!((raise - 24.0).abs() < 1e-3, "({x}, {y}): raised {raise} m");
        }
    }

    /// A hill whose slopes stay under the bound and whose crest turns
    /// gently (a 100 m Gaussian of 200 m half-width: slope at most 0.43,
    /// a 200 m curvature radius) is the fluid's ground exactly; the full
    /// envelope would raise its flanks by up to slope × radius, 13 m here.
    #[test]
    fn a_smooth_hill_is_its_own_fluid_ground() {
        let t = HeightField::from_fn(201, 201, 5.0, -500.0, -500.0, |x, y| {
            100.0 * (-(x * x + y * y) / (200.0 * 200.0)).exp()
        })
        .unwrap();
        let e = t.fluid_envelope(0.5, 30.0);
        assert_eq!(e.heights(), t.heights());
        let full = t.upper_envelope(0.5, 30.0);
        let raised = full
            .heights()
            .iter()
            .zip(t.heights())
            .map(|(a, b)| a - b)
            .fold(0.0f32, f32::max);
        assert!(
            raised > 5.0,
            "the full envelope raises the hill by {raised} m"
        );
    }

    /// Around an 85° cliff the fluid's ground is the full envelope (every
    /// point within the radius needs it), away from it the noise-free
    /// ground is left as it is, and the slope bound and the floor hold
    /// everywhere, the blend included.
    #[test]
    fn a_cliff_gets_the_envelope_and_the_plain_beyond_keeps_its_height() {
        let rise = 85f64.to_radians().tan();
        let t = HeightField::from_fn(241, 5, 5.0, -600.0, 0.0, |x, _| {
            (rise * (100.0 - x.abs())).clamp(0.0, 200.0)
        })
        .unwrap();
        let (e, full) = (t.fluid_envelope(0.5, 30.0), t.upper_envelope(0.5, 30.0));
        for x in [0.0, 60.0, 95.0, 150.0, 300.0] {
            assert!(
                (e.height(x, 10.0) - full.height(x, 10.0)).abs() < 1e-3,
                "x {x}: {} against the envelope's {}",
                e.height(x, 10.0),
                full.height(x, 10.0)
            );
        }
        // The ramp ends 400 m out from the cliff's edge (200 m at 0.5);
        // beyond two radii more the plain is the terrain.
        for x in [560.0, 590.0] {
            assert_eq!(e.height(x, 10.0), t.height(x, 10.0), "x {x}");
        }
        let (g, h) = (t.heights(), e.heights());
        for i in 0..g.len() {
            assert!(h[i] >= g[i], "point {i}: {} under {}", h[i], g[i]);
        }
        for w in h.windows(2) {
            // Along rows (the grid has 241 columns; the wrap between rows
            // joins equal plain heights).
            assert!((w[1] - w[0]).abs() <= 2.5 + 1e-4, "step {}", w[1] - w[0]);
        }
    }
}
