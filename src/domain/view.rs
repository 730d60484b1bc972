//! A domain's view: another domain that reads as it does (samples, forces,
//! statistics, terrain, geodesy) but holds only what those read, the state
//! that background stepping publishes ([`crate::background`]) while the
//! domain itself steps on.

use super::Domain;
use crate::boundary::Ghosts;
use crate::sim::Sim;
use crate::sph::grid::copy_vec;
use crate::sph::Fluid;
use std::sync::Arc;

impl Domain {
    /// A view of this domain; it shares the thread pool and never steps.
    pub(crate) fn view(&self) -> Domain {
        let mut v = Domain {
            cfg: self.cfg.clone(),
            sim: None,
            wind: self.wind,
            pool: self.pool.clone(),
            geo: None,
            geo_source: None,
            pending: 0.0,
            sim_time: 0.0,
            substeps_last: 0,
            substeps_total: 0,
            view_stats: None,
        };
        self.publish_into(&mut v);
        v
    }

    /// Heap memory a view of this domain holds once it has caught up with
    /// this domain's room, bytes: the particles' positions, velocities,
    /// densities and sets, and the grid (the terrain is shared). Background
    /// stepping keeps two ([`crate::Background`]).
    pub fn view_heap_bytes(&self) -> usize {
        self.sim.as_ref().map_or(0, |s| {
            let f = &s.fluid;
            f.pos.capacity() * 12
                + f.vel.capacity() * 12
                + f.density.capacity() * 4
                + f.set.capacity() * std::mem::size_of::<crate::sph::Set>()
                + f.grid.heap_bytes()
        })
    }

    /// Makes `view` read as this domain does. The terrain is shared, not
    /// copied; once `view` has held as many particles (and grid cells) as
    /// this domain has room for, nothing is allocated.
    pub(crate) fn publish_into(&self, view: &mut Domain) {
        view.cfg.clone_from(&self.cfg);
        view.wind = self.wind;
        view.geo = self.geo;
        view.pending = self.pending;
        view.sim_time = self.sim_time;
        view.substeps_last = self.substeps_last;
        view.substeps_total = self.substeps_total;
        view.view_stats = Some(self.stats());
        match (&self.sim, &mut view.sim) {
            (None, v) => *v = None,
            (Some(s), Some(v)) => s.publish_into(v),
            (Some(s), v) => *v = Some(s.view()),
        }
    }
}

impl Sim {
    /// A view of this state: the terrain shared, the particles as
    /// [`Sim::publish_into`] copies them.
    fn view(&self) -> Sim {
        let mut v = Sim {
            terrain: self.terrain.clone(),
            ground: self.ground.clone(),
            top: self.top.clone(),
            column_capacity: self.column_capacity,
            deepest: self.deepest,
            supply: self.supply,
            drive_factor: self.drive_factor,
            params: self.params,
            region: self.region,
            fluid: Fluid::default(),
            ghosts: Ghosts::default(),
            anchor: self.anchor,
            lattice_origin: self.lattice_origin,
            center: self.center,
            target: self.target,
            wind: self.wind,
            wall: self.wall,
            layout: self.layout,
            travel: self.travel,
            wind_travel: self.wind_travel,
            next_dt: self.next_dt,
            iterations: self.iterations,
            lattice_calibration: Vec::new(),
            places: Default::default(),
        };
        self.publish_into(&mut v);
        v
    }

    /// Copies into `v` what samples and forces read: the terrain (shared),
    /// every scalar of the state and the particles' positions, velocities,
    /// densities, sets and neighbour grid.
    fn publish_into(&self, v: &mut Sim) {
        if !Arc::ptr_eq(&v.terrain, &self.terrain) {
            v.terrain = self.terrain.clone();
        }
        if !Arc::ptr_eq(&v.ground, &self.ground) {
            v.ground = self.ground.clone();
        }
        if !Arc::ptr_eq(&v.top, &self.top) {
            v.top = self.top.clone();
        }
        v.column_capacity = self.column_capacity;
        v.deepest = self.deepest;
        v.supply = self.supply;
        v.drive_factor = self.drive_factor;
        v.params = self.params;
        v.region = self.region;
        v.anchor = self.anchor;
        v.lattice_origin = self.lattice_origin;
        v.center = self.center;
        v.target = self.target;
        v.wind = self.wind;
        v.wall = self.wall;
        v.layout = self.layout;
        v.travel = self.travel;
        v.wind_travel = self.wind_travel;
        v.next_dt = self.next_dt;
        v.iterations = self.iterations;
        let (f, vf) = (&self.fluid, &mut v.fluid);
        copy_vec(&mut vf.pos, &f.pos);
        copy_vec(&mut vf.vel, &f.vel);
        copy_vec(&mut vf.density, &f.density);
        copy_vec(&mut vf.set, &f.set);
        vf.grid.copy_from(&f.grid);
    }
}
