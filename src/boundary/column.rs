//! The column over the footprint: its ground, its top, and the undisturbed
//! flow that the frozen sets carry and that samples outside the fluid read.
//!
//! The top ([`ColumnTop`]) is the fluid's ground continued upward to the
//! column's depth H, as a streamline of potential flow is displaced there;
//! the column's local depth D(x, y) = top − ground varies with the terrain
//! (shallow over a crest narrower than the column, deep over a wide
//! valley), and the ring's frozen columns hold round(D/Δ) particles: they
//! park the ones above the top in the pool as they pass over a crest and
//! take particles from it as they pass over a valley ([`super::inflow`]).
//!
//! The undisturbed flow, per unit of the profile's wind U·f(z) at the
//! point's height z above the ground (f = 1 without the boundary layer):
//! - above the top, U + R(Δz)·U, the potential flow's velocity at the top
//!   continued upward ([`ColumnTop::perturbation`]);
//! - below it, σ = z/D of the way up: along the wind U·(a + bσ), whose
//!   flux through the column is that of the flat ground's column (H deep)
//!   and whose value at the top is the top's; across it σ times the top's;
//!   vertically (1 − σ)·a·U·∇ground + σ R_z(0)·U, the ground's slope at the
//!   ground and the top's flow at the top. Over a crest narrower than the
//!   column (D = 200 m under a 300 m top moving at 1.17 U) the air is
//!   1.83 U at the ground and 1.5 U on the column's mean, as potential
//!   flow's; over a valley it is slower. The ring's particles carry it, so
//!   that the air entering the region carries the flux of the undisturbed
//!   wind; the lid's carry the flow above the top, and a sample outside
//!   the footprint or above the lid reads it, so that the wind has no
//!   edge there.
//!
//! Its pressure perturbation is Bernoulli's, linearised:
//! p' = −ρ0 U_z·(v_h − U_z), U_z = U·f(z).

use crate::boundary::Region;
use crate::sph::Params;
use crate::terrain::{ColumnTop, HeightField};
use glam::{DVec2, Vec2, Vec3};
use rayon::prelude::*;
use std::sync::atomic::{AtomicU32, Ordering};

/// The geometry and the undisturbed flow of the column, in the particles'
/// frame (positions relative to `anchor`, z absolute).
#[derive(Clone, Copy)]
pub struct Column<'a> {
    pub ground: &'a HeightField,
    pub top: &'a ColumnTop,
    pub anchor: DVec2,
    pub two_d: bool,
    pub params: Params,
    /// The column's mass depth over its geometric depth over flat ground
    /// (1 unless gravity compresses the column; see [`Params::height`]).
    pub mass_ratio: f32,
    /// The ring lattice's speed over the global wind's (`Sim::inflow_supply`).
    pub supply: f32,
    /// The region and its centre (local): the ring's sides.
    pub region: Region,
    pub center: Vec2,
}

/// The column's ground and top at one place.
#[derive(Clone, Copy, Debug, Default)]
pub struct Place {
    pub ground: f32,
    pub ground_gradient: Vec2,
    pub top: f32,
    pub top_gradient: Vec2,
}

impl Place {
    /// The geometric depth, top − ground.
    #[inline]
    pub fn depth(&self) -> f32 {
        self.top - self.ground
    }
}

impl Column<'_> {
    #[inline]
    fn world(&self, p: Vec2) -> (f64, f64) {
        (self.anchor.x + p.x as f64, self.anchor.y + p.y as f64)
    }

    /// The ground's height at local `p`: [`Column::place`]'s `ground` alone.
    #[inline]
    pub fn ground_at(&self, p: Vec2) -> f32 {
        let (x, y) = self.world(p);
        self.ground.height(x, y) as f32
    }

    /// Ground and top at local `p`.
    #[inline]
    pub fn place(&self, p: Vec2) -> Place {
        let (x, y) = self.world(p);
        let g = self.ground.height(x, y);
        // Central differences over a cell or a spacing, whichever is wider:
        // continuous, where the bilinear gradient jumps at the cells' edges.
        let (cx, cy) = self.ground.cell_size();
        let d = 0.5 * (self.params.dx as f64).max(cx).max(cy);
        let gx = (self.ground.height(x + d, y) - self.ground.height(x - d, y)) / (2.0 * d);
        let gy = if self.two_d {
            0.0
        } else {
            (self.ground.height(x, y + d) - self.ground.height(x, y - d)) / (2.0 * d)
        };
        let (t, (tx, ty)) = self.top.height(x, y, g, (gx, gy));
        let ty = if self.two_d { 0.0 } else { ty };
        Place {
            ground: g as f32,
            ground_gradient: Vec2::new(gx as f32, gy as f32),
            top: t as f32,
            top_gradient: Vec2::new(tx as f32, ty as f32),
        }
    }

    /// [`Column::place`] at local `p`, from `table` where it holds `p`.
    #[inline]
    pub fn place_in(&self, table: &PlaceTable, p: Vec2) -> Place {
        match table.get(self.anchor, p) {
            Some(at) => at,
            None => self.place(p),
        }
    }

    /// The mass depth of the column at a place (its geometric depth
    /// without gravity): the stored height of a frozen particle at the top.
    #[inline]
    pub fn mass_depth(&self, at: &Place) -> f32 {
        at.depth() * self.mass_ratio
    }

    /// Height above the ground of a ring particle with mass height `agl` in
    /// the column of mass depth `depth` ([`Params::height`]).
    #[inline]
    pub fn ring_height(&self, agl: f32, depth: f32) -> f32 {
        self.params.height(agl, depth)
    }

    /// Height above the top of a lid particle with mass height `above`
    /// over the top of the column of mass depth `depth`: the hydrostatic
    /// profile continued, over flat ground the lid's place before the top
    /// followed the terrain.
    #[inline]
    pub fn lid_height(&self, above: f32, depth: f32) -> f32 {
        if self.mass_ratio == 1.0 {
            return above;
        }
        self.params.height(depth + above, depth) - self.params.height(depth, depth)
    }

    /// The undisturbed flow at local `p`, `height` above the ground, for the
    /// global wind `wind` (module documentation).
    pub fn flow(&self, p: Vec2, at: &Place, height: f32, wind: Vec3) -> Vec3 {
        let f = self.params.wind_factor(height);
        let u = Vec3::new(wind.x, wind.y, 0.0);
        let (x, y) = self.world(p);
        let depth = at.depth();
        if height >= depth {
            let dz = (height - depth) as f64;
            return (u + self.top.perturbation(x, y, dz, u)) * f;
        }
        let speed2 = u.length_squared();
        if speed2 == 0.0 {
            return Vec3::ZERO;
        }
        let sigma = (height / depth.max(1e-3)).clamp(0.0, 1.0);
        let r = self.top.perturbation(x, y, 0.0, u);
        // The along-wind speed, U·f(z)·(a + bσ): the top's at the top, and
        // the flux of the flat ground's column over the column's depth.
        let along = u.dot(r) / speed2;
        let (a, b) = self.profile(depth, 1.0 + along);
        let across = r - u * along;
        let slope = u.x * at.ground_gradient.x + u.y * at.ground_gradient.y;
        Vec3::new(
            u.x * (a + b * sigma) + sigma * across.x,
            u.y * (a + b * sigma) + sigma * across.y,
            (1.0 - sigma) * a * slope + sigma * r.z,
        ) * f
    }

    /// The velocity the ring's lattice carries at local `p`, `height` above
    /// the ground: the undisturbed flow's ([`Column::flow`]), but on the
    /// region's upwind sides its component into the region is the lattice's
    /// own, U·n·s·f(z) (n the nearest side's inward normal, s the lattice's
    /// speed over the wind's, `supply`), so that the air entering the region
    /// moves on into it as the lattice that brought it.
    ///
    /// Why: the undisturbed flow's speed follows the column's depth (1.5 U
    /// over a crest that halves it), the lattice's cannot, and air entering
    /// faster than the lattice ran away from the next column: on `pine`
    /// (30 m spacing) the columns entering over shallow ground at the
    /// region's corners read 8–12% under rest density, 8% at most when they
    /// moved with the lattice. Along the sides the undisturbed flow's: a
    /// ring along a side parallel to the wind at the lattice's speed (11%
    /// over the wind's, where the inflow's columns were 9 layers deep and
    /// the flat ground's 10) dragged a small region's air out faster than it
    /// came in, and the region lost 6% of it.
    ///
    /// `v` is the undisturbed flow there, [`Column::flow`], which the caller
    /// has already.
    #[inline]
    pub fn ring_flow(&self, v: Vec3, p: Vec2, height: f32, wind: Vec3) -> Vec3 {
        let n = self.region.inward_normal(p - self.center);
        let u = Vec2::new(wind.x, wind.y);
        let into = u.dot(n);
        if into <= 0.0 {
            return v;
        }
        let f = self.params.wind_factor(height);
        let along = into * self.supply * f;
        let now = v.x * n.x + v.y * n.y;
        Vec3::new(v.x + n.x * (along - now), v.y + n.y * (along - now), v.z)
    }

    /// The coefficients (a, b) of the along-wind profile a + bσ in a column
    /// `depth` deep whose top moves at `at_top` times the wind there: with
    /// the profile's shape f(z), ∫₀ᴰ f(z)(a + bz/D) dz = ∫₀ᴴ f(z) dz (the
    /// flux of the column over flat ground, H deep) and a + b = `at_top`;
    /// the flow at the ground never reverses (a ≥ 0).
    #[inline]
    fn profile(&self, depth: f32, at_top: f32) -> (f32, f32) {
        let flat = self.top.depth() as f32;
        let (f0, f1, fh) = if self.params.boundary_layer() {
            // ∫ ln((z + z0)/z0) dz and ∫ z ln((z + z0)/z0) dz from 0, in
            // u = z + z0; the common factor log_ref cancels.
            let z0 = self.params.z0 as f64;
            let l = |u: f64| (u / z0).ln();
            let first = |z: f64| {
                let u = z + z0;
                u * l(u) - z
            };
            let second = |z: f64| {
                let u = z + z0;
                let g = |u: f64| 0.5 * u * u * l(u) - 0.25 * u * u - z0 * (u * l(u) - u);
                g(u) - g(z0)
            };
            let d = depth as f64;
            (
                first(d) as f32,
                (second(d) / d) as f32,
                first(flat as f64) as f32,
            )
        } else {
            (depth, 0.5 * depth, flat)
        };
        let a = ((fh - at_top * f1) / (f0 - f1).max(1e-6)).max(0.0);
        (a, at_top - a)
    }

    /// Bernoulli's linearised pressure perturbation of the undisturbed flow
    /// `v` at `height` above the ground.
    #[inline]
    pub fn pressure_perturbation(&self, v: Vec3, height: f32, wind: Vec3) -> f32 {
        let f = self.params.wind_factor(height);
        let (ux, uy) = (wind.x * f, wind.y * f);
        -self.params.rho0 * (ux * (v.x - ux) + uy * (v.y - uy))
    }
}

/// Places ([`Column::place`]) that the frozen particles of one column share.
///
/// Without the boundary layer a ring column's particles and the lid's over
/// it move by the same step and keep one horizontal position to the bit, so
/// one place serves them all: the table holds, per lattice cell of the
/// footprint, the place at one frozen particle's position, and a particle at
/// exactly that position (in the same frame) reads it instead of computing
/// its own: the same arithmetic on the same values, so no state changes.
/// Built as the frozen sets advance, it serves their places until the next
/// advance; a particle moved since (a wrap, a new frame) misses and computes.
///
/// Why: a column's place was computed for each of its ring and lid
/// particles, a lid particle's three times a substep (the open boundary's
/// normal, the slip's, its advance) and a ring particle's twice (its
/// advance, the set exchange's depth test): 34 300 places a substep on
/// `pine` at FAST, 14 800 with the table.
#[derive(Debug, Default)]
pub struct PlaceTable {
    /// The frame the places are in; `None` when the table holds nothing.
    anchor: Option<DVec2>,
    /// Local position of cell (0, 0)'s corner.
    origin: Vec2,
    inv_cell: f32,
    n: [usize; 2],
    /// While building: the lowest index of the particles in each cell.
    claim: Vec<AtomicU32>,
    /// The position each cell's place is at (NaN where none).
    xy: Vec<Vec2>,
    at: Vec<Place>,
}

impl PlaceTable {
    /// Starts a table over `region`'s footprint around local `center`, in
    /// the frame of `anchor`, with cells of one spacing and one of margin
    /// on every side (a column wraps once it is past the footprint's edge).
    pub fn begin(&mut self, region: &Region, center: Vec2, anchor: DVec2) {
        let dx = region.dx;
        let two_d = region.dim == crate::config::Dim::Two;
        self.origin = center - region.foot - Vec2::splat(dx);
        if two_d {
            self.origin.y = -0.5 * dx;
        }
        self.inv_cell = 1.0 / dx;
        self.n = [
            region.columns[0] + 2,
            if two_d { 1 } else { region.columns[1] + 2 },
        ];
        let cells = self.n[0] * self.n[1];
        self.claim.resize_with(cells, AtomicU32::default);
        self.xy.resize(cells, Vec2::NAN);
        self.at.resize(cells, Place::default());
        self.claim
            .par_iter()
            .for_each(|c| c.store(u32::MAX, Ordering::Relaxed));
        self.anchor = Some(anchor);
    }

    /// Particle `i` will be at `p`: the cell's place is to be the lowest
    /// index's, whatever the threads' order.
    #[inline]
    pub fn claim(&self, p: Vec2, i: usize) {
        if let Some(c) = self.cell(p) {
            self.claim[c].fetch_min(i as u32, Ordering::Relaxed);
        }
    }

    /// Computes each claimed cell's place at its particle's position
    /// (`xy_of` of the index that claimed it).
    pub fn finish(&mut self, column: &Column, xy_of: impl Fn(usize) -> Vec2 + Sync) {
        (&self.claim, &mut self.xy, &mut self.at)
            .into_par_iter()
            .for_each(|(claim, xy, at)| {
                let i = claim.load(Ordering::Relaxed);
                if i == u32::MAX {
                    *xy = Vec2::NAN;
                } else {
                    *xy = xy_of(i as usize);
                    *at = column.place(*xy);
                }
            });
    }

    /// Holds nothing until the next [`PlaceTable::begin`].
    pub fn clear(&mut self) {
        self.anchor = None;
    }

    /// The place at local `p` in the frame of `anchor`, where the table
    /// holds that position exactly.
    #[inline]
    pub fn get(&self, anchor: DVec2, p: Vec2) -> Option<Place> {
        if self.anchor != Some(anchor) {
            return None;
        }
        let c = self.cell(p)?;
        let xy = self.xy[c];
        (xy.x.to_bits() == p.x.to_bits() && xy.y.to_bits() == p.y.to_bits()).then(|| self.at[c])
    }

    /// Heap memory held, bytes.
    pub fn heap_bytes(&self) -> usize {
        self.claim.capacity() * std::mem::size_of::<AtomicU32>()
            + self.xy.capacity() * std::mem::size_of::<Vec2>()
            + self.at.capacity() * std::mem::size_of::<Place>()
    }

    #[inline]
    fn cell(&self, p: Vec2) -> Option<usize> {
        let f = (p - self.origin) * self.inv_cell;
        // Negative and NaN fail the tests; `as usize` then floors.
        if !(f.x >= 0.0 && f.y >= 0.0) {
            return None;
        }
        let (i, j) = (f.x as usize, f.y as usize);
        (i < self.n[0] && j < self.n[1]).then(|| j * self.n[0] + i)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::Config;

    fn same(a: &Place, b: &Place) -> bool {
        let bits = |p: &Place| {
            [
                p.ground,
                p.ground_gradient.x,
                p.ground_gradient.y,
                p.top,
                p.top_gradient.x,
                p.top_gradient.y,
            ]
            .map(f32::to_bits)
        };
        bits(a) == bits(b)
    }

    /// The table gives back, to the bit, the place computed at a claimed
    /// position, and nothing for any other position, another frame, or
    /// after it is cleared; of two particles in one cell the lower index's
    /// position is the one held, whatever order they claimed in.
    #[test]
    fn the_place_table_holds_exactly_the_claimed_places() {
        let mut cfg = Config::default();
        cfg.particle_spacing_m = 20.0;
        cfg.half_extent_x_m = 200.0;
        cfg.half_extent_y_m = 200.0;
        let ground = HeightField::from_fn(201, 201, 10.0, -1000.0, -1000.0, |x, y| {
            80.0 * (-(x * x + y * y) / (2.0 * 150.0f64.powi(2))).exp()
        })
        .unwrap();
        let top = ColumnTop::new(&ground, cfg.height_m, cfg.particle_spacing_m, None);
        let region = Region::new(&cfg);
        let (anchor, center) = (DVec2::new(30.0, -20.0), Vec2::new(3.0, 4.0));
        let column = Column {
            ground: &ground,
            top: &top,
            anchor,
            two_d: false,
            params: Params::new(&cfg),
            mass_ratio: 1.0,
            supply: 1.0,
            region,
            center,
        };
        // A moved lattice of columns, each held by several particles, and
        // in one cell a second position held by a higher index only.
        let phase = Vec2::new(7.3, -2.9);
        let mut xy: Vec<Vec2> = Vec::new();
        for xy0 in region.column_centres() {
            for _ in 0..3 {
                xy.push(xy0 + center + phase);
            }
        }
        let odd = xy[0] + Vec2::new(0.25, 0.0);
        xy.push(odd);
        xy.push(Vec2::new(1e6, 0.0));
        xy.push(Vec2::NAN);
        let mut table = PlaceTable::default();
        table.begin(&region, center, anchor);
        // In reverse: the lowest index must win, not the first to claim.
        for i in (0..xy.len()).rev() {
            table.claim(xy[i], i);
        }
        table.finish(&column, |i| xy[i]);
        // Every lattice position; the three after them are checked below.
        for (i, &p) in xy.iter().enumerate().take(xy.len() - 3) {
            let held = table.get(anchor, p).unwrap_or_else(|| panic!("{i}: {p}"));
            assert!(same(&held, &column.place(p)), "{i}: {held:?}");
            assert!(same(&column.place_in(&table, p), &column.place(p)));
            let off = Vec2::new(f32::from_bits(p.x.to_bits() + 1), p.y);
            assert!(table.get(anchor, off).is_none(), "{i}: one ulp off");
            assert!(
                table.get(anchor + DVec2::X, p).is_none(),
                "{i}: another frame"
            );
        }
        for p in [odd, Vec2::new(1e6, 0.0), Vec2::NAN] {
            assert!(table.get(anchor, p).is_none(), "{p}");
        }
        assert!(same(&column.place_in(&table, odd), &column.place(odd)));
        table.clear();
        assert!(table.get(anchor, xy[0]).is_none());
    }
}
