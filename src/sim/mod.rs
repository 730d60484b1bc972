//! The simulation's state once terrain exists ([`Sim`]) and the step
//! recipes that advance it, one function per solver: [`wcsph::substep`]
//! (the thesis's weakly compressible recipe) and [`dfsph::substep`]
//! (divergence-free SPH). They sit above the boundary (the column, the
//! ghosts, the inflow ring) and the SPH core (kernels, neighbour grid and
//! lists, particle data), which know nothing of them; [`crate::Domain`] owns
//! a `Sim` and drives it.
//!
//! Frames: particle positions are f32 relative to an *anchor* near the
//! domain centre (horizontally; z is absolute); the anchor is moved by whole
//! lattice spacings when the centre strays more than [`REBASE_DISTANCE_M`]
//! from it.

use crate::boundary::{Column, Ghosts, LayoutSpec, Place, PlaceTable, Region};
use crate::config::Dim;
use crate::sph::{Fluid, Params, Set};
use crate::terrain::{ColumnTop, HeightField};
use glam::{DVec2, DVec3, Vec2, Vec3};
use std::sync::Arc;

pub(crate) mod dfsph;
pub(crate) mod wcsph;

/// How far the centre may move from the anchor before particle coordinates
/// are rebased, m.
pub const REBASE_DISTANCE_M: f64 = 2_000.0;
/// Most fluid layers a column holds (the pool's reserve included), in
/// units of the flat ground's: a column deeper than this over a valley
/// keeps this many.
pub const MAX_POOL_LAYERS: usize = 3;

/// The simulation state once terrain exists.
#[derive(Debug)]
pub(crate) struct Sim {
    /// The terrain as loaded: what [`crate::Domain::terrain_height`] reports.
    /// The terrain, the fluid's ground and the column's top are shared with
    /// the domain's views ([`crate::Domain::view`]) and replaced, never
    /// changed in place.
    pub terrain: Arc<HeightField>,
    /// The ground the fluid stands on: the terrain, with its slope limited
    /// and its kinks rounded where the lattice cannot follow it
    /// ([`HeightField::fluid_envelope`]). Ghosts, columns, collisions and
    /// samples use it; it is never below the terrain.
    pub ground: Arc<HeightField>,
    /// The column's top over that ground (in 2D, along the slice).
    pub top: Arc<ColumnTop>,
    /// Fluid layers a column can hold, the pool included: the deepest
    /// column of the terrain's, at most [`MAX_POOL_LAYERS`] times the
    /// flat ground's.
    pub column_capacity: usize,
    /// Deepest column (geometric, m) over the footprint, for the eddy
    /// viscosity's substep limit; set at the fill and with each move.
    pub deepest: f32,
    /// The ring lattice's speed over the global wind's ([`Sim::inflow_supply`]),
    /// set before each advance of the frozen sets and with each move.
    pub supply: f32,
    /// With the wind drive, the speed-up of the region's mean wind over the
    /// global wind: the layers the region's columns would hold over flat
    /// ground over those they hold (each its depth to the top, in layers),
    /// so that the region's momentum is that of the flat ground's column
    /// (in 2D its flux: a column that the top makes shallower over a crest
    /// carries it faster). Set at the fill and with each move.
    pub drive_factor: f32,
    pub params: Params,
    pub region: Region,
    pub fluid: Fluid,
    pub ghosts: Ghosts,
    /// World position of the local frame's origin (horizontal).
    pub anchor: DVec2,
    /// World position of the column origin of the ghost lattice.
    pub lattice_origin: DVec2,
    /// Domain centre, world: where the region is.
    pub center: DVec2,
    /// The centre [`Sim::request_center`] asked for, world: `center` but for
    /// a move too short to be worth a set exchange of its own, which the
    /// next substep's takes up.
    pub target: DVec2,
    /// Global wind, m/s, ENU (y is 0 in 2D).
    pub wind: Vec3,
    pub wall: crate::config::Wall,
    pub layout: crate::config::GhostLayout,
    /// Distance the ring's lattice has travelled relative to the region, m
    /// (with the wind, less the region's own moves): sets the thresholds' phase.
    pub travel: DVec2,
    /// Distance the global wind alone has carried the ring's lattice, m
    /// (without the region's moves): with the boundary layer a layer moving
    /// at f times the wind has travelled `travel` + (f − 1)·`wind_travel`.
    pub wind_travel: DVec2,
    /// The stable substep found by the last substep (before any), s.
    pub next_dt: f64,
    /// DFSPH: corrections the divergence and the pressure solve took in the
    /// last substep.
    pub iterations: [u32; 2],
    /// WCSPH with gravity only (empty otherwise): per fluid layer of the
    /// initial lattice, its height above ground and the hydrostatic density
    /// over the mean density sum of the layer's SPH particles there (see
    /// [`crate::sim::wcsph::hydrostatic`]).
    pub lattice_calibration: Vec<(f32, f32)>,
    /// The frozen columns' places, built as the frozen sets advance
    /// (`wcsph::advect_frozen`) and read until the next advance.
    pub places: PlaceTable,
}

impl Sim {
    /// A world point in the particles' frame (relative to the anchor
    /// horizontally; in 2D on the slice, y = 0).
    pub fn to_local(&self, p: DVec3) -> Vec3 {
        Vec3::new(
            (p.x - self.anchor.x) as f32,
            if self.two_d() {
                0.0
            } else {
                (p.y - self.anchor.y) as f32
            },
            p.z as f32,
        )
    }

    /// Domain centre in the local frame.
    pub fn center_local(&self) -> Vec2 {
        (self.center - self.anchor).as_vec2()
    }

    pub fn two_d(&self) -> bool {
        self.region.dim == Dim::Two
    }

    /// The column's geometry and undisturbed flow.
    #[inline]
    pub fn column(&self) -> Column<'_> {
        column_of(
            &self.ground,
            &self.top,
            self.anchor,
            &self.region,
            &self.params,
            self.supply,
            self.center_local(),
        )
    }

    /// The frozen state of a ring (`Set::Ring`) or lid (`Set::Lid`)
    /// particle with stored height `agl` at local `p`, for the global wind:
    /// its position's z, velocity, density and pressure (hydrostatic with
    /// gravity, plus the undisturbed flow's Bernoulli perturbation).
    #[inline]
    pub fn frozen_state(&self, set: Set, p: Vec2, agl: f32) -> FrozenState {
        frozen_state(&self.column(), self.region.dx, self.wind, set, p, agl)
    }

    /// Fills the footprint with the lattice, all moving with the undisturbed
    /// flow: each column holds the layers its depth needs (round(D/Δ)), the
    /// lid's layers above its top, and parks the rest of its capacity in
    /// the pool.
    pub fn fill(&mut self) {
        // The lattice is laid at phase zero: so are the thresholds.
        self.travel = DVec2::ZERO;
        self.wind_travel = DVec2::ZERO;
        // The top may be another (a 2D slice laid anew).
        self.places.clear();
        self.supply = self.inflow_supply();
        let c = self.center_local();
        let region = self.region;
        let dx = region.dx;
        let f = &mut self.fluid;
        f.pos.clear();
        f.vel.clear();
        f.set.clear();
        f.id.clear();
        f.agl.clear();
        f.density.clear();
        f.frozen_pressure.clear();
        let column = column_of(
            &self.ground,
            &self.top,
            self.anchor,
            &region,
            &self.params,
            self.supply,
            c,
        );
        let (mut deepest, mut inside) = (0.0f32, 0usize);
        let mut n = 0u32;
        for xy in region.column_centres() {
            let p = xy + c;
            let at = column.place(p);
            deepest = deepest.max(at.depth());
            let depth = column.mass_depth(&at);
            let set = if region.inside(xy) {
                inside += 1;
                Set::Sph
            } else {
                Set::Ring
            };
            let mut push = |set: Set, agl: f32, f: &mut Fluid| {
                let st = frozen_state(&column, dx, self.wind, set, p, agl);
                f.pos.push(Vec3::new(p.x, p.y, st.z));
                f.vel.push(st.vel);
                f.set.push(set);
                f.id.push(n);
                f.agl.push(agl);
                f.density.push(st.density);
                f.frozen_pressure.push(st.pressure);
                n += 1;
            };
            let layers = layers_below(depth, dx, self.column_capacity);
            for k in 0..self.column_capacity {
                let agl = (k as f32 + 0.5) * dx;
                push(if k < layers { set } else { Set::Parked }, agl, f);
            }
            // The lid continues each column's lattice (quantised onto it).
            let offset = lid_offset(&column, &at, dx, self.column_capacity);
            for k in 0..region.lid_layers {
                push(Set::Lid, (k as f32 + 0.5) * dx + offset, f);
            }
        }
        self.deepest = deepest;
        let _ = inside;
        self.drive_factor = self.region_drive_factor();
        // The warm start's pressures belong to the particles just replaced.
        let f = &mut self.fluid;
        f.pressure_rate.clear();
        f.resize_work(&self.params);
        self.next_dt = self.params.courant_dt(self.wind.length() as f64);
        self.relay_ghosts();
        self.fluid.sort(self.params.kernels.h, self.region.dim);
        self.calibrate_lattice();
    }

    /// [`Sim::lattice_calibration`], from the freshly laid lattice: over
    /// flat ground every column sums alike, so the table holds exactly
    /// there; over terrain it is the region's mean.
    fn calibrate_lattice(&mut self) {
        self.lattice_calibration.clear();
        if !self.params.compressed_column() {
            return;
        }
        crate::sim::wcsph::density::<false>(self);
        let dx = self.region.dx;
        let mut sums = vec![(0.0f64, 0usize); self.column_capacity];
        let f = &self.fluid;
        for i in 0..f.len() {
            if f.set[i] == Set::Sph {
                let p = Vec2::new(f.pos[i].x, f.pos[i].y);
                let k = ((f.agl[i] / dx) as usize).min(sums.len() - 1);
                let rest = self.frozen_state(Set::Ring, p, f.agl[i]).density;
                sums[k].0 += (rest / f.density[i]) as f64;
                sums[k].1 += 1;
            }
        }
        let (params, top) = (self.params, self.region.column_top());
        self.lattice_calibration = sums
            .iter()
            .enumerate()
            .filter(|(_, &(_, n))| n > 0)
            .map(|(k, &(s, n))| {
                let height = params.height((k as f32 + 0.5) * dx, top);
                (height, (s / n as f64) as f32)
            })
            .collect();
        for i in 0..self.fluid.len() {
            let f = &self.fluid;
            if f.set[i] == Set::Sph {
                let p = Vec2::new(f.pos[i].x, f.pos[i].y);
                let rest = self.frozen_state(Set::Ring, p, f.agl[i]).density;
                self.fluid.density[i] = rest;
            }
        }
    }

    pub fn relay_ghosts(&mut self) {
        let spec = LayoutSpec {
            layout: self.layout,
            lattice_origin: self.lattice_origin,
            anchor: self.anchor,
            center: self.center,
        };
        let column = column_of(
            &self.ground,
            &self.top,
            self.anchor,
            &self.region,
            &self.params,
            self.supply,
            self.center_local(),
        );
        self.ghosts.lay(&column, &self.region, spec);
    }

    /// Asks for the region to be centred on world `center`. A move shorter
    /// than half a spacing along both axes (an aircraft's frame: 0.25 m at
    /// 30 m/s and 120 Hz) is left to the next substep, whose set exchange
    /// and sort take it up with the flow's own ([`Sim::follow_target`]);
    /// every frame's move costs a set exchange and a sort otherwise, more
    /// than the substeps at 120 Hz. A longer one, and in 2D another slice,
    /// moves the region at once.
    pub fn request_center(&mut self, center: DVec2) {
        self.target = center;
        let off = center - self.center;
        let half = 0.5 * self.region.dx as f64;
        let slice = self.two_d() && center.y != self.anchor.y;
        if slice || off.x.abs() >= half || off.y.abs() >= half {
            self.move_center();
        }
    }

    /// Moves the centre to [`Sim::target`] at once; particles change set and
    /// wrap as when the flow moves them, keeping their height above ground.
    fn move_center(&mut self) {
        let Some((motion, rebased)) = self.shift_center(Motion::none(self)) else {
            return;
        };
        let wrapped = self.exchange_sets(motion);
        // A small move usually wraps nobody: the neighbour grid still
        // holds, and the sort is skipped.
        if wrapped || rebased {
            self.fluid.sort(self.params.kernels.h, self.region.dim);
        }
    }

    /// A substep's frozen-set `motion` with the move to [`Sim::target`]
    /// added, for the substep's set exchange (which its sort follows).
    pub fn follow_target(&mut self, motion: Motion) -> Motion {
        if self.target == self.center {
            return motion;
        }
        match self.shift_center(motion) {
            Some((motion, _)) => motion,
            None => Motion::none(self),
        }
    }

    /// Puts the centre at [`Sim::target`] and lays what depends on it; the
    /// particles' set exchange is the caller's. Returns `motion` in the
    /// frame the particles are in now, and whether that frame was rebased;
    /// `None` when the region was laid anew (in 2D, another slice).
    fn shift_center(&mut self, motion: Motion) -> Option<(Motion, bool)> {
        let center = self.target;
        let moved = center - self.center;
        // The thresholds keep their place relative to the lattice, which the
        // region now moves over.
        self.travel -= if self.two_d() {
            DVec2::new(moved.x, 0.0)
        } else {
            moved
        };
        self.center = center;
        let mut refill = false;
        if self.two_d() {
            // The slice is the vertical plane through the centre: y = anchor.y.
            refill = self.anchor.y != center.y;
            self.anchor.y = center.y;
        }
        let off = center - self.anchor;
        let rebase = off.x.abs() > REBASE_DISTANCE_M || off.y.abs() > REBASE_DISTANCE_M;
        let mut shift = Vec2::ZERO;
        if rebase {
            let dx = self.region.dx as f64;
            let whole = DVec2::new((off.x / dx).round() * dx, (off.y / dx).round() * dx);
            shift = whole.as_vec2();
            for p in &mut self.fluid.pos {
                p.x -= shift.x;
                p.y -= shift.y;
            }
            self.anchor += whole;
        }
        if refill {
            // Another slice is other ground under every particle, and
            // another top: the slice's air is laid anew.
            self.top = Arc::new(ColumnTop::new(
                &self.ground,
                self.region.column_top() as f64 / self.mass_ratio() as f64,
                self.region.dx as f64,
                Some(self.anchor.y),
            ));
            self.fill();
            return None;
        }
        self.supply = self.inflow_supply();
        self.relay_ghosts();
        self.deepest = self.footprint_deepest();
        self.drive_factor = self.region_drive_factor();
        let motion = Motion {
            old_center: motion.old_center - shift,
            ..motion
        };
        Some((motion, rebase))
    }

    /// The speed at which the ring's lattice moves, over the global wind's:
    /// the flat ground's layers over the mean layers of the ring's columns on
    /// the region's upwind sides (each weighted by the wind's inward
    /// component there), so that the ring delivers the flux of the flat
    /// ground's column, U·H per unit width, however deep the columns at the
    /// inflow are. A column enters the region with each spacing the lattice
    /// travels, whatever the air's own speed: a ring moving at U over inflow
    /// columns of 11 layers where the flat ground's hold 10 (a 300 m top
    /// lifted 19 m upwind of a ridge, at 30 m spacing) pushed 10% more air
    /// into the region than left it, and the region filled up. Between 1/4
    /// and 4.
    pub fn inflow_supply(&self) -> f32 {
        let u = Vec2::new(self.wind.x, self.wind.y);
        if u == Vec2::ZERO {
            return 1.0;
        }
        let column = self.column();
        let (region, c) = (&self.region, self.center_local());
        let phase = region.phase(self.travel);
        let dx = region.dx;
        let (mut sum, mut weight) = (0.0f64, 0.0f64);
        for xy in region.column_centres() {
            let rel = xy + phase;
            // The ring's columns next to the region: within one spacing of
            // a threshold, outside it.
            if region.inside_at(rel, phase) || region.inside_by_margin(rel, phase, dx) {
                continue;
            }
            let w = u.dot(region.inward_normal(rel - phase));
            if w > 0.0 {
                // The layers the column holds: its depth rounded to spacings.
                let depth = column.mass_depth(&column.place(rel + c));
                let layers = (depth / dx + 0.5).floor().min(self.column_capacity as f32);
                sum += (w * layers) as f64;
                weight += w as f64;
            }
        }
        if weight == 0.0 || sum == 0.0 {
            return 1.0;
        }
        let mean = (sum / weight) as f32;
        (region.layers as f32 / mean).clamp(0.25, 4.0)
    }

    /// [`Sim::drive_factor`] for the region where it is now.
    pub(crate) fn region_drive_factor(&self) -> f32 {
        let column = self.column();
        let (region, c) = (&self.region, self.center_local());
        let (mut flat, mut held) = (0usize, 0usize);
        for xy in region.column_centres() {
            if region.inside(xy) {
                let depth = column.mass_depth(&column.place(xy + c));
                flat += region.layers;
                held += layers_below(depth, region.dx, self.column_capacity);
            }
        }
        if held == 0 {
            1.0
        } else {
            flat as f32 / held as f32
        }
    }

    /// The deepest column (geometric, m) over the footprint's lattice.
    pub(crate) fn footprint_deepest(&self) -> f32 {
        let column = self.column();
        let c = self.center_local();
        self.region
            .column_centres()
            .map(|xy| column.place(xy + c).depth())
            .fold(0.0f32, f32::max)
    }

    /// The compressed column's mass depth over its geometric depth over
    /// flat ground (1 without it).
    pub fn mass_ratio(&self) -> f32 {
        mass_ratio(&self.region, &self.params)
    }

    /// Set changes at the inflow threshold, wrap at the footprint's edge,
    /// and the ring's depth: a ring particle above its column's top is
    /// parked in the pool, and where a ring column has deepened since the
    /// last exchange (`motion` says how far it and the footprint moved) the
    /// pool fills the lattice layers that now lie below the top. Returns
    /// whether any particle wrapped (moved to the opposite side), was parked
    /// or left the pool.
    pub fn exchange_sets(&mut self, motion: Motion) -> bool {
        let c = self.center_local();
        let region = self.region;
        let wind = self.wind;
        let (anchor, params) = (self.anchor, self.params);
        let (travel, drift) = (self.travel, self.wind_travel);
        let phase = region.phase(travel);
        let (dx, flat) = (region.dx, region.column_top());
        // With the boundary layer each layer's thresholds have their own
        // phase (the layer's lattice moves at the profile's speed); an SPH
        // particle takes the phase of the layer at its height.
        let phase_at = |height: f32| {
            if params.boundary_layer() {
                region.layer_phase(travel, drift, params.wind_factor(height))
            } else {
                phase
            }
        };
        let column = column_of(
            &self.ground,
            &self.top,
            anchor,
            &region,
            &params,
            self.supply,
            self.center_local(),
        );
        let terrain = &self.ground;
        let ground = |p: Vec2| terrain.height(anchor.x + p.x as f64, anchor.y + p.y as f64) as f32;
        let capacity = self.column_capacity;
        use rayon::prelude::*;
        // Downstream of the region the air that has left it goes on at its
        // own speed, and the ring's lattice at the lattice's: where they
        // meet, the lattice gives way (a lattice particle within half a
        // spacing of an outflow particle goes to the pool), and where faster
        // outflow catches up with slower outflow one of the two does, so
        // that none piles up.
        {
            let f = &mut self.fluid;
            let (pos, set, id, grid) = (&f.pos, &f.set, &f.id, &f.grid);
            let reach = (0.5 * dx) * (0.5 * dx);
            f.crowded.par_iter_mut().enumerate().for_each(|(i, out)| {
                *out = 0;
                if set[i] != Set::Ring && set[i] != Set::Outflow {
                    return;
                }
                let outflow = set[i] == Set::Outflow;
                let mut lid = false;
                grid.for_each_neighbour(pos, pos[i], reach, |j, _, _| {
                    // Outflow that has caught up with outflow: one of the
                    // two (the higher identity) gives way.
                    if set[j] == Set::Outflow && (!outflow || (j != i && id[j] < id[i])) {
                        *out = CROWDED_BY_OUTFLOW;
                    }
                    lid |= set[j] == Set::Lid;
                });
                // A lattice particle with a lid within half a spacing: the
                // lid continues the lattice of the column at its own place,
                // and with the boundary layer each layer's lattice is at its
                // own, so near a column that gains or loses a layer the two
                // may disagree by one. Entering the region there, the
                // particle would meet the lid half a spacing or less away
                // (pine, 30 m spacing: 3 m, 19% over rest density and
                // 330 m/s within a substep): it goes to the pool instead.
                if lid && !outflow && *out == 0 {
                    *out = UNDER_A_LID;
                }
            });
        }
        let places = &self.places;
        let f = &mut self.fluid;
        let crowded = &f.crowded;
        let changed = (
            &mut f.pos,
            &mut f.vel,
            &mut f.set,
            &mut f.agl,
            &mut f.density,
            &mut f.frozen_pressure,
        )
            .into_par_iter()
            .enumerate()
            .map(|(i, (pos, vel, set, agl, rho, fp))| {
                if *set == Set::Parked {
                    return false;
                }
                let xy = Vec2::new(pos.x, pos.y);
                let rel = xy - c;
                let shift = region.wrap_shift(rel);
                let mut freeze = |pos: &mut Vec3, vel: &mut Vec3, set: &mut Set, agl: f32| {
                    let p = Vec2::new(pos.x, pos.y);
                    let st = frozen_state(&column, dx, wind, *set, p, agl);
                    if st.parked {
                        *set = Set::Parked;
                        return;
                    }
                    pos.z = st.z;
                    *vel = st.vel;
                    *rho = st.density;
                    *fp = st.pressure;
                };
                if *set == Set::Lid {
                    if shift != Vec2::ZERO {
                        pos.x += shift.x;
                        pos.y += shift.y;
                        // Over the ring upwind: onto its lattice.
                        let p = Vec2::new(pos.x, pos.y);
                        let at = column.place(p);
                        *agl = lid_layer(*agl, dx) + lid_offset(&column, &at, dx, capacity);
                        freeze(pos, vel, set, *agl);
                        return true;
                    }
                    return false;
                }
                let inside = if !params.boundary_layer() {
                    region.inside_at(rel, phase)
                } else if *set == Set::Sph {
                    region.inside_at(rel, phase_at(pos.z - ground(xy)))
                } else {
                    // A ring layer's lattice moves at the speed of its height
                    // over flat ground (`wcsph::advect_frozen`).
                    region.inside_at(rel, phase_at(params.height(*agl, flat)))
                };
                if shift != Vec2::ZERO {
                    // Wrapping to the far side: to the pool. The column is
                    // laid anew there on the lattice (`fill_deepened_columns`).
                    *set = Set::Parked;
                    true
                } else if *set == Set::Sph && !inside {
                    // Leaving the region: frozen where it is, going on at
                    // the velocity it left with (the ring downstream of the
                    // region is the air that left it; at the lattice's speed
                    // it piled up wherever it left faster).
                    let at = column.place(xy);
                    let depth = column.mass_depth(&at);
                    *agl = params.mass_height((pos.z - at.ground).max(0.0), depth);
                    *set = Set::Outflow;
                    let st = outflow_state(&column, dx, wind, xy, *agl);
                    if st.parked {
                        *set = Set::Parked;
                        return true;
                    }
                    let z = pos.z;
                    pos.z = st.z;
                    *rho = st.density;
                    *fp = st.pressure;
                    // Lifted out of the ground: its cell may have changed.
                    pos.z != z
                } else if *set == Set::Ring && inside && crowded[i] == UNDER_A_LID {
                    *set = Set::Parked;
                    true
                } else if (*set == Set::Ring || *set == Set::Outflow) && inside {
                    *set = Set::Sph;
                    false
                } else if *set == Set::Ring || *set == Set::Outflow {
                    // Parked once its column is shallower than its height;
                    // a lattice particle that the air leaving the region
                    // has caught up with, too.
                    let at = column.place_in(places, xy);
                    if crowded[i] == CROWDED_BY_OUTFLOW || *agl >= column.mass_depth(&at) {
                        *set = Set::Parked;
                        true
                    } else {
                        false
                    }
                } else {
                    false
                }
            })
            .reduce(|| false, |a, b| a || b);
        let filled = self.fill_deepened_columns(motion);
        changed || filled
    }

    /// The pool's half of [`Sim::exchange_sets`]: the ring is the lattice,
    /// each column holding the layers below its top, (k + ½)Δ < D. A ring
    /// column that was in the ring gets a particle from the pool in each
    /// layer its depth passed on the way, D_before ≤ (k + ½)Δ < D_now; one
    /// that has left the region (whose SPH particles went to the pool) gets
    /// all its layers, as does a column that wrapped from the region into
    /// the region or the ring (a jump). With the boundary layer each lattice
    /// layer is at its own place. Serial, in the lattice's order: the same
    /// particles for any thread count. Returns whether any particle left
    /// the pool.
    fn fill_deepened_columns(&mut self, motion: Motion) -> bool {
        let region = self.region;
        let (params, dx) = (self.params, region.dx);
        let c = self.center_local();
        let (travel, drift) = (self.travel, self.wind_travel);
        let (old_travel, old_drift) = motion.old_travel;
        let column = column_of(
            &self.ground,
            &self.top,
            self.anchor,
            &region,
            &params,
            self.supply,
            self.center_local(),
        );
        let wind = self.wind;
        let u = Vec2::new(wind.x, wind.y);
        let f = &mut self.fluid;
        let mut cursor = f.len();
        let mut any = false;
        // Without the boundary layer every layer's lattice is one: a single
        // pass over the columns for all of them. With it, a pass per layer.
        let capacity = self.column_capacity;
        let (passes, per_pass) = if params.boundary_layer() {
            (capacity, 1)
        } else {
            (1, capacity)
        };
        for pass in 0..passes {
            let layers = pass * per_pass..(pass + 1) * per_pass;
            let agl_of = |k: usize| (k as f32 + 0.5) * dx;
            // The group's lattice now and before: with the boundary layer
            // each layer moves at the profile's speed at its height.
            let (factor, now, before) = if params.boundary_layer() {
                let height = column.ring_height(agl_of(layers.start), region.column_top());
                let factor = params.wind_factor(height);
                (
                    factor,
                    region.layer_phase(travel, drift, factor),
                    region.layer_phase(old_travel, old_drift, factor),
                )
            } else {
                (1.0, region.phase(travel), region.phase(old_travel))
            };
            for xy in region.column_centres() {
                let p = xy + c + now;
                let rel = p - c;
                let back = p - motion.advected * factor;
                let wrap = region.wrap_shift(back - motion.old_center);
                let source = back + wrap;
                let wrapped = wrap != Vec2::ZERO;
                let is_ring = !region.inside_at(rel, now);
                if !is_ring && !wrapped {
                    continue;
                }
                let was_ring = !region.inside_at(source - motion.old_center, before);
                // A column that was in the region is the air that left it,
                // in no lattice: it is not filled (it wraps within a support
                // radius).
                if !wrapped && !was_ring {
                    continue;
                }
                // Downstream of the region a ring column may hold the air
                // that left it, off the lattice: a layer goes in only where
                // no particle is within half a spacing. (Not filling there
                // at all left the columns that a moving domain sweeps in
                // from its downwind side a layer short under the lid, 13%
                // off rest density over 30° ridges; filling them blindly put
                // particles on top of the outflow's, 46% over.)
                let downstream = !wrapped && u.dot(region.inward_normal(rel)) < 0.0;
                let at = column.place(p);
                let depth = column.mass_depth(&at);
                // A column that wrapped left its particles to the pool; one
                // that stayed in the ring came with its layers.
                let was = if wrapped {
                    0.0
                } else {
                    column.mass_depth(&column.place(source))
                };
                for k in layers.clone() {
                    let agl = agl_of(k);
                    if agl < was || agl >= depth {
                        continue;
                    }
                    let st = frozen_state(&column, dx, wind, Set::Ring, p, agl);
                    if downstream {
                        let mut occupied = false;
                        let (pos, set) = (&f.pos, &f.set);
                        f.grid.for_each_neighbour(
                            pos,
                            Vec3::new(p.x, p.y, st.z),
                            0.64 * dx * dx,
                            |j, _, _| {
                                occupied |= set[j] != Set::Parked;
                            },
                        );
                        if occupied {
                            continue;
                        }
                    }
                    // A parked particle, from the end (where the sort put them).
                    let Some(i) = (0..cursor).rev().find(|&i| f.set[i] == Set::Parked) else {
                        return any;
                    };
                    cursor = i;
                    f.pos[i] = Vec3::new(p.x, p.y, st.z);
                    f.vel[i] = st.vel;
                    f.set[i] = if is_ring { Set::Ring } else { Set::Sph };
                    f.agl[i] = agl;
                    f.density[i] = st.density;
                    f.frozen_pressure[i] = st.pressure;
                    any = true;
                }
            }
        }
        any
    }
}

/// How the ring's lattice and the footprint moved since the last exchange
/// ([`Sim::exchange_sets`]).
#[derive(Clone, Copy, Debug)]
pub(crate) struct Motion {
    /// The frozen sets' travel with the global wind, per unit of the wind
    /// factor (the boundary layer's layers travel `factor` times it), local m.
    pub advected: Vec2,
    /// The centre before, in the particles' frame now.
    pub old_center: Vec2,
    /// [`Sim::travel`] and [`Sim::wind_travel`] before.
    pub old_travel: (DVec2, DVec2),
}

impl Motion {
    /// Nothing moved.
    pub fn none(sim: &Sim) -> Motion {
        Motion {
            advected: Vec2::ZERO,
            old_center: sim.center_local(),
            old_travel: (sim.travel, sim.wind_travel),
        }
    }
}

/// Fluid layers each column holds, the pool included: those of the deepest
/// column of the terrain (sampled on its grid, at most 10⁶ points; in 2D
/// along the slice), and one more, for the places between the samples and
/// as the pool's reserve; at most [`MAX_POOL_LAYERS`] times the flat
/// ground's, at least that.
///
/// Why the layer over flat ground too: without it the columns held exactly
/// their layers, a case no other terrain meets, and in a diagonal wind
/// (`tests/mass_conservation.rs`, 12 m/s toward 45°, 10 m spacing) the pool
/// ran dry after 18 s of flow; the ring's count then swung from 1430 to 1594
/// around its lattice's 1560, its columns came in short, and after 25–34 s
/// the region's densities fell 12% under rest, the fastest particle at
/// 20 m/s and the SPH count 4% low. With it the ring holds its 1560 and the
/// pool its 256 over 79 s of flow.
pub(crate) fn column_capacity(
    ground: &HeightField,
    top: &ColumnTop,
    region: &Region,
    slice: Option<f64>,
) -> usize {
    let (cols, rows) = (
        ground.cols(),
        if slice.is_some() { 1 } else { ground.rows() },
    );
    let stride = ((cols * rows) as f64 / 1.0e6).sqrt().ceil().max(1.0) as usize;
    let (ox, oy) = ground.origin();
    let (cx, cy) = ground.cell_size();
    let mut deepest = 0.0f64;
    for r in (0..rows).step_by(stride) {
        for c in (0..cols).step_by(stride) {
            let x = ox + c as f64 * cx;
            let y = slice.unwrap_or(oy + r as f64 * cy);
            let g = ground.height(x, y);
            let (t, _) = top.height(x, y, g, ground.gradient(x, y));
            deepest = deepest.max(t - g);
        }
    }
    let ratio = region.column_top() as f64 / top.depth();
    let layers = (deepest * ratio / region.dx as f64 + 0.5).floor() as usize + 1;
    layers.clamp(region.layers, MAX_POOL_LAYERS * region.layers)
}

/// [`Fluid::crowded`](crate::sph::Fluid::crowded): a ring or outflow
/// particle that outflow air has caught up with (to the pool).
const CROWDED_BY_OUTFLOW: u8 = 1;
/// [`Fluid::crowded`](crate::sph::Fluid::crowded): a ring particle with a lid
/// within half a spacing (to the pool instead of entering the region).
const UNDER_A_LID: u8 = 2;

/// Fluid layers a column of mass depth `depth` holds: those whose height
/// (k + ½)Δ lies below its top, at most `capacity`.
#[inline]
pub(crate) fn layers_below(depth: f32, dx: f32, capacity: usize) -> usize {
    let n = (depth / dx - 0.5).ceil().max(0.0) as usize;
    n.min(capacity)
}

/// A lid particle's stored height over the top, `agl` (a mass height),
/// without its offset: the middle of its layer, (k + ½)Δ.
#[inline]
pub(crate) fn lid_layer(agl: f32, dx: f32) -> f32 {
    ((agl / dx).floor().max(0.0) + 0.5) * dx
}

/// The offset of the lid over a column whose lattice it continues: the
/// column's layers end at nΔ, its top is at D (mass heights), and the lid's
/// layers sit at nΔ + (k + ½)Δ, nΔ − D above their place over the top, in
/// [−Δ/2, Δ/2).
///
/// Why: a ring column holds whole layers, so its top and the lid laid over
/// the top at D + (k + ½)Δ would leave a gap or an overlap of up to half a
/// layer between them: the fresh lattice over 30° ridges read 14% off rest
/// density there. Over the ring (which the pool keeps on the lattice) the
/// lid keeps this offset, so that ring and lid are one lattice; over the
/// region it sheds it over [`LID_RELAXATION_SPACINGS`] spacings of travel,
/// and the SPH fluid under it follows the top's smooth surface. A lid that
/// has shed it and passes over the ring keeps shedding within a support
/// radius of the region, where the air under it is the air that left the
/// region, off the lattice, and the SPH air at the edge feels it; beyond, it
/// takes the lattice again. With the boundary layer, within that radius a
/// lid on the lattice does not drop a layer where its column loses one (it
/// sheds instead): each layer crosses into the region on its own schedule,
/// and the column's top particle may already be SPH air under it. (Keeping
/// it over the upwind ring alone left a domain circling at 250 m/s over 30° ridges 6.8% off rest density at the
/// downwind side it swept into; 3 spacings instead of 6 left 5.1%. Taking
/// the lattice again right at the region's edge left the topmost SPH
/// particle next to `pine`'s downwind edge 14% off; keeping the smooth top
/// wherever outflow was near, 7.5% in the circling domain.)
#[inline]
pub(crate) fn lid_offset(
    column: &Column,
    at: &crate::boundary::Place,
    dx: f32,
    capacity: usize,
) -> f32 {
    let depth = column.mass_depth(at);
    let n = layers_below(depth, dx, capacity);
    n as f32 * dx - depth
}

/// Spacings of travel over which the lid sheds its offset from the smooth
/// top ([`lid_offset`]), e-folding.
pub const LID_RELAXATION_SPACINGS: f32 = 6.0;

/// The column view of a simulation's parts (see [`Sim::column`]).
#[inline]
pub(crate) fn column_of<'a>(
    ground: &'a HeightField,
    top: &'a ColumnTop,
    anchor: DVec2,
    region: &Region,
    params: &Params,
    supply: f32,
    center: Vec2,
) -> Column<'a> {
    Column {
        ground,
        top,
        anchor,
        two_d: region.dim == Dim::Two,
        params: *params,
        mass_ratio: mass_ratio(region, params),
        supply,
        region: *region,
        center,
    }
}

/// The compressed column's mass depth over its geometric depth over flat
/// ground (1 without it).
pub(crate) fn mass_ratio(region: &Region, params: &Params) -> f32 {
    let top = region.column_top();
    if params.compressed_column() {
        top / params.height(top, top)
    } else {
        1.0
    }
}

/// A frozen particle's state ([`Sim::frozen_state`]); `parked` when a ring
/// particle lies above its column's top.
#[derive(Clone, Copy, Debug)]
pub struct FrozenState {
    pub z: f32,
    pub vel: Vec3,
    pub density: f32,
    pub pressure: f32,
    pub parked: bool,
}

/// An outflow particle's (`Set::Outflow`) frozen state with stored height
/// `agl` at local `p`: where it sits (as a ring particle would there), the
/// undisturbed flow there and its pressure, which the open boundary takes for
/// the far field downstream of the region (`wcsph::open_boundary`; the
/// particle's own velocity, the one it left with, is what it moves at and
/// what its neighbours feel), and whether its column is too shallow for it
/// (then it is parked).
///
/// Why not its own state for the far field: after a wind step from 10 to
/// 12 m/s the air that had left at 10 m/s held the region back through the
/// characteristic pressure, and the air that then left was slower still:
/// the region ended at 8.6 m/s.
#[inline]
pub(crate) fn outflow_state(
    column: &Column,
    dx: f32,
    wind: Vec3,
    p: Vec2,
    agl: f32,
) -> FrozenState {
    let at = column.place(p);
    let depth = column.mass_depth(&at);
    let h = column.ring_height(agl, depth);
    let z = frozen_z(
        column.ground,
        column.anchor,
        p,
        at.ground,
        h,
        at.depth(),
        dx,
    );
    let params = &column.params;
    let undisturbed = column.flow(p, &at, h, wind);
    let hydrostatic = params.hydrostatic(agl, depth);
    // ρ0 exactly where the pressure is 0 (1^(1/γ) is 1).
    let density = params.density(hydrostatic);
    FrozenState {
        z,
        vel: undisturbed,
        density,
        pressure: hydrostatic + column.pressure_perturbation(undisturbed, h, wind),
        parked: agl >= depth,
    }
}

/// [`Sim::frozen_state`].
#[inline]
pub(crate) fn frozen_state(
    column: &Column,
    dx: f32,
    wind: Vec3,
    set: Set,
    p: Vec2,
    agl: f32,
) -> FrozenState {
    frozen_state_at(column, &column.place(p), dx, wind, set, p, agl)
}

/// [`frozen_state`] with the place `at` = `column.place(p)`, for a caller
/// that has it already.
#[inline]
pub(crate) fn frozen_state_at(
    column: &Column,
    at: &Place,
    dx: f32,
    wind: Vec3,
    set: Set,
    p: Vec2,
    agl: f32,
) -> FrozenState {
    let depth = column.mass_depth(at);
    let params = &column.params;
    let (z, height, mass_height) = if set == Set::Lid {
        let above = column.lid_height(agl, depth);
        (at.top + above, at.depth() + above, depth + agl)
    } else {
        let h = column.ring_height(agl, depth);
        (
            frozen_z(
                column.ground,
                column.anchor,
                p,
                at.ground,
                h,
                at.depth(),
                dx,
            ),
            h,
            agl,
        )
    };
    // The pressure is the undisturbed flow's; the ring carries its lattice's
    // velocity ([`Column::ring_flow`]).
    let undisturbed = column.flow(p, at, height, wind);
    // The SPH set starts with the undisturbed flow, whose flux through each
    // column is the flat ground's.
    let vel = if set == Set::Ring {
        column.ring_flow(undisturbed, p, height, wind)
    } else {
        undisturbed
    };
    let hydrostatic = params.hydrostatic(mass_height, depth);
    // ρ0 exactly where the pressure is 0 (1^(1/γ) is 1).
    let density = params.density(hydrostatic);
    FrozenState {
        z,
        vel,
        density,
        pressure: hydrostatic + column.pressure_perturbation(undisturbed, height, wind),
        parked: set == Set::Ring && agl >= depth,
    }
}

/// Height of a frozen particle `height` above the (bilinear) ground `ground`
/// at local `p`; below the column top, never under the solid surface (the
/// higher of the bilinear and triangulated ones, which SPH particles keep
/// above by 0.002 Δ): an SPH particle that leaves the region close to the
/// ground keeps that small height, and over a twisted cell the triangulated
/// surface lies above the bilinear one.
#[inline]
pub(crate) fn frozen_z(
    terrain: &HeightField,
    anchor: DVec2,
    p: Vec2,
    ground: f32,
    height: f32,
    top: f32,
    dx: f32,
) -> f32 {
    let z = ground + height;
    if height >= top {
        return z;
    }
    // `HeightField::solid_height`, the bilinear height already at hand.
    let tri = terrain.tri_height(anchor.x + p.x as f64, anchor.y + p.y as f64) as f32;
    z.max(ground.max(tri) + 0.002 * dx)
}
