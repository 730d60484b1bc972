//! The open boundary (thesis 3.3, after Federico et al. 2012): the SPH region
//! is surrounded horizontally by the inflow ring, at least one support radius
//! wide, and covered by the lid over the column's top (see `docs/physics.md`
//! and [`super::column`]). Ring and lid particles are frozen: rest (or
//! hydrostatic) density, the undisturbed flow's velocity, and a stored
//! height, above the ground for the ring and above the top for the lid,
//! that they keep as they move. A ring column holds the particles its depth
//! needs: one passing over a crest parks those above the top in the pool,
//! one passing over a valley takes particles from it (`Sim::exchange_sets`).
//!
//! The thresholds travel with the ring's lattice and step back by one
//! spacing each time the lattice has moved one spacing (the *phase*, in
//! [−Δ/2, Δ/2) per axis, see [`Region::phase`]). A lattice plane then enters
//! on the upstream side at the same instant as the plane one region-width
//! downstream leaves: entries and exits pair up, and the SPH set's count
//! stays steady instead of jumping by a plane whenever the two drift apart.
//! The region thus sits within Δ/2 of its nominal place; the ring is wide
//! enough (h + Δ/2) that every SPH particle still has a full kernel of ring
//! particles outside it.
//!
//! The region plus the ring is the *footprint*, a rectangle whose sides are a
//! whole number of lattice spacings. A particle leaving the footprint re-enters
//! on the opposite side (periodic wrap), for any horizontal wind direction and
//! for any move of the domain, so that no particle is ever created or lost.

use crate::config::{Config, Dim};
use glam::{Vec2, Vec3};

/// Horizontal geometry of the particle sets, relative to the domain centre.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Region {
    pub dim: Dim,
    /// Lattice spacing.
    pub dx: f32,
    /// Half-size of the SPH region (the inflow threshold).
    pub half: Vec2,
    /// Half-size of the footprint (region + ring); a whole number of half spacings.
    pub foot: Vec2,
    /// Lattice columns across the footprint.
    pub columns: [usize; 2],
    /// Fluid layers of the column over flat ground, whose top is
    /// `layers · dx` above it.
    pub layers: usize,
    /// Lid layers above the column top.
    pub lid_layers: usize,
}

impl Region {
    pub fn new(cfg: &Config) -> Region {
        let dx = cfg.particle_spacing_m;
        let h = cfg.support_radius();
        let ring = ((h + 0.5 * dx) / dx - 1e-9).ceil().max(1.0) as usize;
        let across = |half: f64| (2.0 * half / dx - 1e-9).ceil().max(1.0) as usize + 2 * ring;
        let cx = across(cfg.half_extent_x_m);
        let (cy, half_y) = match cfg.dim {
            Dim::Three => (across(cfg.half_extent_y_m), cfg.half_extent_y_m),
            Dim::Two => (1, f64::INFINITY),
        };
        let layers = (cfg.height_m / dx).round().max(1.0) as usize;
        Region {
            dim: cfg.dim,
            dx: dx as f32,
            half: Vec2::new(cfg.half_extent_x_m as f32, half_y as f32),
            foot: Vec2::new(0.5 * cx as f32 * dx as f32, 0.5 * cy as f32 * dx as f32),
            columns: [cx, cy],
            layers,
            lid_layers: ring,
        }
    }

    /// Depth of the column over flat ground (as a mass height with
    /// gravity, [`crate::sph::Params::height`]).
    pub fn column_top(&self) -> f32 {
        self.layers as f32 * self.dx
    }

    /// Whether a point (relative to the centre) lies inside the SPH region.
    #[inline]
    pub fn inside(&self, rel: Vec2) -> bool {
        self.inside_by(rel, Vec2::ZERO)
    }

    /// The thresholds' shift after the ring has travelled `travel` (m, per
    /// axis): travel modulo one spacing, in [−Δ/2, Δ/2).
    pub fn phase(&self, travel: glam::DVec2) -> Vec2 {
        let dx = self.dx as f64;
        // floor rather than `rem_euclid`, whose `fmod` cost 2.5% of a
        // boundary-layer substep (a phase per particle); both ends are
        // guarded against rounding.
        let f = |t: f64| {
            let u = t + 0.5 * dx;
            let mut r = u - (u / dx).floor() * dx;
            if r < 0.0 {
                r += dx;
            } else if r >= dx {
                r -= dx;
            }
            // The cast may round a phase just below Δ/2 up to it.
            let phase = (r - 0.5 * dx) as f32;
            if phase >= 0.5 * self.dx {
                phase - self.dx
            } else {
                phase
            }
        };
        match self.dim {
            Dim::Three => Vec2::new(f(travel.x), f(travel.y)),
            Dim::Two => Vec2::new(f(travel.x), 0.0),
        }
    }

    /// The phase of a layer whose frozen particles move at `factor` times
    /// the global wind (the boundary layer's profile), after the lattice
    /// moving with the wind has travelled `travel` relative to the region,
    /// `wind_travel` of it with the wind: each layer's lattice travels its
    /// own distance with the wind, and its thresholds step back with it.
    pub fn layer_phase(&self, travel: glam::DVec2, wind_travel: glam::DVec2, factor: f32) -> Vec2 {
        self.phase(travel + wind_travel * (factor as f64 - 1.0))
    }

    /// Whether a point lies inside the SPH region whose thresholds are
    /// shifted by `phase`.
    #[inline]
    pub fn inside_at(&self, rel: Vec2, phase: Vec2) -> bool {
        self.inside_by(rel - phase, Vec2::ZERO)
    }

    /// Whether a point lies farther than `margin` outside the thresholds
    /// shifted by `phase` (beyond the ring's first column).
    #[inline]
    pub fn inside_by_margin(&self, rel: Vec2, phase: Vec2, margin: f32) -> bool {
        !self.inside_by(rel - phase, Vec2::splat(margin))
    }

    #[inline]
    fn inside_by(&self, rel: Vec2, offset: Vec2) -> bool {
        rel.x.abs() < self.half.x + offset.x
            && (self.dim == Dim::Two || rel.y.abs() < self.half.y + offset.y)
    }

    /// The horizontal unit normal into the region of its side nearest a
    /// point outside it (relative to the centre): along x where the point
    /// lies farther beyond the x threshold than beyond the y one.
    #[inline]
    pub fn inward_normal(&self, rel: Vec2) -> Vec2 {
        let beyond_x = rel.x.abs() - self.half.x;
        let beyond_y = rel.y.abs() - self.half.y;
        if self.dim == Dim::Two || beyond_x >= beyond_y {
            Vec2::new(-rel.x.signum(), 0.0)
        } else {
            Vec2::new(0.0, -rel.y.signum())
        }
    }

    /// Whether a point lies inside the footprint.
    #[inline]
    pub fn in_footprint(&self, rel: Vec2) -> bool {
        rel.x.abs() < self.foot.x && (self.dim == Dim::Two || rel.y.abs() < self.foot.y)
    }

    /// Fraction of a particle (a cube of one spacing) that lies inside the
    /// region shifted by `phase`: the weight of the SPH forces as it enters
    /// (thesis 3.3).
    #[inline]
    pub fn blend(&self, rel: Vec2, phase: Vec2) -> f32 {
        let q = rel - phase;
        let mut d = self.half.x - q.x.abs();
        if self.dim == Dim::Three {
            d = d.min(self.half.y - q.y.abs());
        }
        (d / self.dx + 0.5).clamp(0.0, 1.0)
    }

    /// Wraps a point into the footprint: the shift to add (whole footprint
    /// widths), zero when it is already inside.
    #[inline]
    pub fn wrap_shift(&self, rel: Vec2) -> Vec2 {
        let axis = |r: f32, f: f32| -> f32 {
            if r >= -f && r < f {
                0.0
            } else {
                let w = 2.0 * f;
                -((r + f) / w).floor() * w
            }
        };
        let sx = axis(rel.x, self.foot.x);
        let sy = if self.dim == Dim::Three {
            axis(rel.y, self.foot.y)
        } else {
            0.0
        };
        Vec2::new(sx, sy)
    }

    /// The lattice's columns at phase zero, relative to the centre, row by
    /// row from the south-west corner.
    pub fn column_centres(&self) -> impl Iterator<Item = Vec2> + '_ {
        let [cx, cy] = self.columns;
        (0..cy).flat_map(move |j| {
            (0..cx).map(move |i| {
                let x = -self.foot.x + (i as f32 + 0.5) * self.dx;
                let y = match self.dim {
                    Dim::Three => -self.foot.y + (j as f32 + 0.5) * self.dx,
                    Dim::Two => 0.0,
                };
                Vec2::new(x, y)
            })
        })
    }
}

/// Pressure of a frozen particle at the open boundary that lets sound leave
/// the region instead of reflecting it (the characteristics of linear
/// acoustics, as in non-reflecting boundary conditions for weakly
/// compressible flow). Along the inward normal `inward`, the wave entering
/// the region, u + p/(ρc), is the frozen state's (`frozen`, `v_frozen`);
/// the wave leaving it, u − p/(ρc), is the fluid's next to the boundary
/// (`inside`, `v_inside`). The boundary's pressure satisfies both:
/// p = ½ (p_frozen + p_inside + ρc (v_frozen − v_inside)·n). `impedance`
/// is ρ0·c.
///
/// Why: a frozen ring and lid that keep their pressure are rigid walls to
/// sound. Waves that the terrain makes inside a small region (a valley or
/// a crest bending the flow by 50°) bounced between them and piled up into
/// density swings of 5–10% at the inflow.
#[inline]
pub fn characteristic_pressure(
    frozen: f32,
    inside: f32,
    v_frozen: Vec3,
    v_inside: Vec3,
    inward: Vec3,
    impedance: f32,
) -> f32 {
    0.5 * (frozen + inside + impedance * (v_frozen - v_inside).dot(inward))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The phase is the travel less a whole number of spacings, in
    /// [−Δ/2, Δ/2), on both sides of every wrap and far from the origin.
    #[test]
    fn the_phase_is_the_travel_modulo_one_spacing() {
        let region = Region::new(&Config::default());
        assert_eq!(region.dim, Dim::Three);
        let dx = region.dx as f64;
        let mut travels = vec![
            0.0,
            -0.0,
            0.5 * dx,
            -0.5 * dx,
            dx,
            -dx,
            1e6,
            -1e6 - 0.5 * dx,
        ];
        for k in -2000..2000 {
            let t = k as f64 * 0.37 * dx;
            travels.extend([t, t + 0.5 * dx, t - 0.5 * dx, t + 1e-9, t - 1e-9]);
        }
        for &t in &travels {
            let p = region.phase(glam::DVec2::new(t, -t));
            for (got, t) in [(p.x as f64, t), (p.y as f64, -t)] {
                assert!(
                    (-0.5 * dx..0.5 * dx).contains(&got),
                    "travel {t}: phase {got} outside [−Δ/2, Δ/2)"
                );
                let turns = (t - got) / dx;
                assert!(
                    (turns - turns.round()).abs() < 1e-6,
                    "travel {t}: phase {got} is not the travel less whole spacings"
                );
            }
        }
    }
}
