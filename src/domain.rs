//! A [`Domain`] ties the terrain, the particle sets and the wind together: the
//! public Rust API (load terrain, set the wind, move with the aircraft, step,
//! sample, stats).
//!
//! Frames: world positions are f64, local ENU metres (x east, y north, z up).
//! Particle positions are f32 relative to an *anchor* near the domain centre
//! (horizontally; z is absolute), so precision does not degrade when the
//! aircraft is 100 km from the origin. The anchor is moved by whole lattice
//! spacings when the centre strays more than [`REBASE_DISTANCE_M`] from it.

use crate::boundary::{Ghosts, Region};
use crate::config::{Config, Dim, Solver};
use crate::error::{finite, Error, ErrorKind, Result};
use crate::sim::{column_capacity, mass_ratio, outflow_state, Motion, Sim};
use crate::sph::{Fluid, Params, Set};
use crate::terrain::{ColumnTop, Dem, GeoOrigin, HeightField, Placement};
use glam::{DVec2, DVec3, Vec2, Vec3};

mod checkpoint;
mod view;

pub use crate::sim::{MAX_POOL_LAYERS, REBASE_DISTANCE_M};
/// Longest `dt` one `step` call accepts, s.
pub const MAX_STEP_S: f64 = 3_600.0;

/// Counters and extremes, as in the C API's `WsphStats`.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Stats {
    pub sph_particles: u64,
    /// The inflow ring, and the air that has left the region
    /// ([`Set::Outflow`]).
    pub inflow_particles: u64,
    /// The lid above the column (frozen like the ring; counted in the C API's
    /// `inflow_particles`).
    pub lid_particles: u64,
    /// Parked in the pool, for the ring's columns that deepen (not counted
    /// in the C API's statistics but for the mass).
    pub pool_particles: u64,
    pub ghost_particles: u64,
    /// Mass of the SPH, ring and lid sets and of the pool: constant for the
    /// domain's life.
    pub total_mass_kg: f64,
    pub sim_time_s: f64,
    pub substeps_last: u32,
    pub substeps_total: u64,
    /// Over SPH particles, kg/m³, as computed in the last substep.
    pub density_min: f64,
    pub density_mean: f64,
    pub density_max: f64,
    /// Fastest SPH particle, m/s.
    pub max_speed_mps: f64,
}

#[cfg(test)]
impl Domain {
    /// The simulation state, to impose a flow.
    pub(crate) fn sim_mut(&mut self) -> Option<&mut Sim> {
        self.sim.as_mut()
    }

    /// Makes the velocity of the first SPH particle NaN, as a numerical
    /// failure would; false when there is none.
    pub(crate) fn poison(&mut self) -> bool {
        let Some(sim) = self.sim.as_mut() else {
            return false;
        };
        let f = &mut sim.fluid;
        match (0..f.len()).find(|&i| f.set[i] == Set::Sph) {
            Some(i) => {
                f.vel[i] = Vec3::NAN;
                true
            }
            None => false,
        }
    }
}

/// The checks of [`Domain::set_global_wind`]'s argument.
pub(crate) fn check_wind(wind: Vec3) -> Result<()> {
    for (name, v) in [
        ("wind[0]", wind.x),
        ("wind[1]", wind.y),
        ("wind[2]", wind.z),
    ] {
        finite(name, v as f64)?;
        if v.abs() > 1000.0 {
            return Err(Error::invalid(format!(
                "{name} is {v} m/s; at most 1000 m/s"
            )));
        }
    }
    Ok(())
}

/// The checks of [`Domain::set_center`]'s arguments.
pub(crate) fn check_center(x: f64, y: f64) -> Result<()> {
    finite("x", x)?;
    finite("y", y)?;
    if x.abs() > 1.0e8 || y.abs() > 1.0e8 {
        return Err(Error::invalid(format!(
            "center ({x}, {y}) is more than 1e8 m from the origin"
        )));
    }
    Ok(())
}

/// The checks of [`Domain::step`]'s argument.
pub(crate) fn check_dt(dt_s: f64) -> Result<()> {
    finite("dt_s", dt_s)?;
    if dt_s <= 0.0 || dt_s > MAX_STEP_S {
        return Err(Error::invalid(format!(
            "dt_s is {dt_s}; it must be within (0, {MAX_STEP_S}] s"
        )));
    }
    Ok(())
}

/// The error of a call that needs terrain before any was loaded.
pub(crate) fn no_terrain() -> Error {
    Error::new(ErrorKind::NoTerrain, "no heightmap has been loaded")
}

/// Where a geographic grid came from.
#[derive(Debug)]
enum GeoSource {
    File(std::path::PathBuf),
    Grid(Dem),
}

/// A domain's own thread pool (a caller's rayon pool is never used).
/// Dropping it ends its threads and waits until each has run its last
/// code, so that a destroyed domain leaves no thread of its own running
/// (a library unloaded after `wsph_domain_destroy` runs no more).
pub(crate) struct Pool {
    pool: Option<rayon::ThreadPool>,
    /// Threads not yet ended, and the signal of each end.
    live: std::sync::Arc<(std::sync::Mutex<usize>, std::sync::Condvar)>,
}

impl Pool {
    fn new(threads: usize) -> Result<Pool> {
        let live = std::sync::Arc::new((std::sync::Mutex::new(0), std::sync::Condvar::new()));
        let ended = live.clone();
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .thread_name(|i| format!("windsph-pool-{i}"))
            .exit_handler(move |_| {
                let (n, signal) = &*ended;
                *n.lock().unwrap_or_else(|e| e.into_inner()) -= 1;
                signal.notify_all();
            })
            .build()
            .map_err(|e| Error::new(ErrorKind::OutOfMemory, format!("thread pool: {e}")))?;
        // No thread ends before the pool is dropped, so counting now is safe.
        *live.0.lock().unwrap_or_else(|e| e.into_inner()) = pool.current_num_threads();
        Ok(Pool {
            pool: Some(pool),
            live,
        })
    }
}

impl std::ops::Deref for Pool {
    type Target = rayon::ThreadPool;
    fn deref(&self) -> &rayon::ThreadPool {
        self.pool.as_ref().expect("the pool lives until dropped")
    }
}

impl Drop for Pool {
    fn drop(&mut self) {
        // Dropping rayon's pool tells its threads to end without waiting.
        drop(self.pool.take());
        let (n, signal) = &*self.live;
        let mut left = n.lock().unwrap_or_else(|e| e.into_inner());
        // Bounded, so that a thread stuck elsewhere cannot hang the caller.
        let deadline = std::time::Instant::now() + std::time::Duration::from_secs(10);
        while *left > 0 {
            let now = std::time::Instant::now();
            if now >= deadline {
                break;
            }
            left = signal
                .wait_timeout(left, deadline - now)
                .unwrap_or_else(|e| e.into_inner())
                .0;
        }
    }
}

/// A simulated region of air around an aircraft.
pub struct Domain {
    cfg: Config,
    sim: Option<Sim>,
    wind: Vec3,
    /// Shared with the domain's views ([`Domain::view`]).
    pool: std::sync::Arc<Pool>,
    /// Geodetic origin of the local frame: set explicitly, or the centre of
    /// the last geographic grid loaded.
    geo: Option<GeoOrigin>,
    /// Where the last geographic grid came from, to place it again when the
    /// origin is set afterwards (a file is read again rather than kept).
    geo_source: Option<GeoSource>,
    /// Time asked for by `step` that the fluid has not yet covered: less than
    /// one stable substep, carried into the next call.
    pending: f64,
    pub(crate) sim_time: f64,
    pub(crate) substeps_last: u32,
    pub(crate) substeps_total: u64,
    /// A view's statistics, taken from the domain it copies (a view holds
    /// no ghosts to count); None for a domain that steps.
    view_stats: Option<Stats>,
}

impl std::fmt::Debug for Domain {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Domain")
            .field("config", &self.cfg)
            .field("terrain", &self.sim.is_some())
            .field("sim_time", &self.sim_time)
            .finish()
    }
}

impl Domain {
    /// A domain with the given configuration, not yet over any terrain.
    pub fn new(cfg: Config) -> Result<Domain> {
        cfg.validate()?;
        let pool = Pool::new(cfg.threads as usize)?;
        Ok(Domain {
            cfg,
            sim: None,
            wind: Vec3::ZERO,
            pool: std::sync::Arc::new(pool),
            geo: None,
            geo_source: None,
            pending: 0.0,
            sim_time: 0.0,
            substeps_last: 0,
            substeps_total: 0,
            view_stats: None,
        })
    }

    /// Lowers the scheduling priority of the domain's pool threads by
    /// `nice` steps (Linux; elsewhere nothing), so that a caller's thread
    /// that wants a core gets it before them: background stepping's
    /// substeps then take the time the caller leaves. A thread cannot raise
    /// its priority again without privileges, so this lasts for the
    /// domain's life. Returns whether every thread was lowered.
    pub(crate) fn lower_pool_priority(&self, nice: i32) -> bool {
        #[cfg(target_os = "linux")]
        {
            let lowered = self.pool.broadcast(|_| {
                // SAFETY: plain system calls on the calling thread's own id.
                unsafe {
                    let tid = libc::gettid() as libc::id_t;
                    *libc::__errno_location() = 0;
                    let now = libc::getpriority(libc::PRIO_PROCESS, tid);
                    if now == -1 && *libc::__errno_location() != 0 {
                        return false;
                    }
                    libc::setpriority(libc::PRIO_PROCESS, tid, (now + nice).min(19)) == 0
                }
            });
            lowered.into_iter().all(|ok| ok)
        }
        #[cfg(not(target_os = "linux"))]
        {
            let _ = nice;
            false
        }
    }

    pub fn config(&self) -> &Config {
        &self.cfg
    }

    /// Loads the terrain and fills the domain, centred on the terrain's centre,
    /// with air moving at the global wind. Resets the simulated time.
    pub fn load_heightmap(&mut self, terrain: HeightField) -> Result<()> {
        self.geo_source = None;
        self.place(terrain);
        Ok(())
    }

    /// Reads an elevation file (`.hgt` or `.asc`, see [`Dem::read`]) and loads
    /// it as [`Domain::load_heightmap`] does. A geographic grid is projected
    /// about the geodetic origin (the one set with
    /// [`Domain::set_geo_origin`], else the grid's centre, which then becomes
    /// the origin); a projected grid keeps its coordinates as the local frame.
    /// On error the domain is left as it was.
    pub fn load_heightmap_file(&mut self, path: impl AsRef<std::path::Path>) -> Result<()> {
        let path = path.as_ref();
        let dem = Dem::read(path)?;
        let geographic = self.load_parsed(&dem)?;
        self.geo_source = geographic.then(|| GeoSource::File(path.to_path_buf()));
        Ok(())
    }

    /// Loads a parsed grid (see [`Domain::load_heightmap_file`]).
    pub fn load_dem(&mut self, dem: Dem) -> Result<()> {
        let geographic = self.load_parsed(&dem)?;
        self.geo_source = geographic.then_some(GeoSource::Grid(dem));
        Ok(())
    }

    /// Places and loads a grid; returns whether it was geographic.
    fn load_parsed(&mut self, dem: &Dem) -> Result<bool> {
        match dem.placement {
            Placement::Projected { .. } => {
                let hf = dem.to_height_field(None)?;
                self.place(hf);
                Ok(false)
            }
            Placement::Geographic { .. } => {
                let origin = match self.geo {
                    Some(o) => o,
                    None => dem.center_origin()?,
                };
                let hf = self.pool.install(|| dem.to_height_field(Some(&origin)))?;
                self.geo = Some(origin);
                self.place(hf);
                Ok(true)
            }
        }
    }

    /// Sets the geodetic origin of the local frame (WGS84 degrees). A
    /// geographic grid already loaded is placed again about the new origin
    /// (a file is read again), which re-fills the domain at its centre, as a
    /// fresh load does. On error nothing changes.
    pub fn set_geo_origin(&mut self, lat_deg: f64, lon_deg: f64) -> Result<()> {
        let origin = GeoOrigin::new(lat_deg, lon_deg)?;
        let hf = match &self.geo_source {
            None => None,
            Some(GeoSource::Grid(dem)) => {
                Some(self.pool.install(|| dem.to_height_field(Some(&origin)))?)
            }
            Some(GeoSource::File(path)) => {
                let dem = Dem::read(path)?;
                Some(self.pool.install(|| dem.to_height_field(Some(&origin)))?)
            }
        };
        if let Some(hf) = hf {
            self.place(hf);
        }
        self.geo = Some(origin);
        Ok(())
    }

    /// The geodetic origin, if one is set or came with a geographic grid.
    pub fn geo_origin(&self) -> Option<GeoOrigin> {
        self.geo
    }

    /// Local ENU coordinates of a WGS84 latitude/longitude (degrees) and
    /// altitude (m): x east and y north on the tangent plane of the origin,
    /// z the altitude (see `terrain::geo` for the method).
    pub fn geo_to_local(&self, lat_deg: f64, lon_deg: f64, alt_m: f64) -> Result<DVec3> {
        crate::terrain::geo::check_lat_lon(lat_deg, lon_deg)?;
        finite("alt_m", alt_m)?;
        let origin = self.origin()?;
        let (x, y) = origin.to_local(lat_deg, lon_deg);
        Ok(DVec3::new(x, y, alt_m))
    }

    /// WGS84 latitude and longitude (degrees) of a local point: the inverse
    /// of [`Domain::geo_to_local`] (the altitude is the local z unchanged).
    pub fn local_to_geo(&self, x: f64, y: f64) -> Result<(f64, f64)> {
        finite("x", x)?;
        finite("y", y)?;
        if x.abs() > 1.0e7 || y.abs() > 1.0e7 {
            return Err(Error::invalid(format!(
                "({x}, {y}) is more than 1e7 m from the geodetic origin"
            )));
        }
        let origin = self.origin()?;
        Ok(origin.to_geo(x, y))
    }

    fn place(&mut self, terrain: HeightField) {
        let region = Region::new(&self.cfg);
        let mut params = Params::new(&self.cfg);
        params.set_wind_speed(self.wind.truncate().length());
        let (cx, cy) = terrain.center();
        let center = DVec2::new(cx, cy);
        let ground = if self.cfg.flags.contains(crate::config::Flags::EXACT_TERRAIN) {
            terrain.clone()
        } else {
            terrain.fluid_envelope(
                crate::terrain::MAX_FLUID_SLOPE,
                crate::terrain::ROUNDING_SPACINGS * self.cfg.particle_spacing_m,
            )
        };
        let depth = region.column_top() as f64 / mass_ratio(&region, &params) as f64;
        let two_d = self.cfg.dim == Dim::Two;
        let top = self.pool.install(|| {
            ColumnTop::new(
                &ground,
                depth,
                self.cfg.particle_spacing_m,
                two_d.then_some(center.y),
            )
        });
        let column_capacity = column_capacity(&ground, &top, &region, two_d.then_some(center.y));
        let mut sim = Sim {
            terrain: std::sync::Arc::new(terrain),
            ground: std::sync::Arc::new(ground),
            top: std::sync::Arc::new(top),
            column_capacity,
            deepest: 0.0,
            supply: 1.0,
            drive_factor: 1.0,
            params,
            region,
            fluid: Fluid::default(),
            ghosts: Ghosts::default(),
            anchor: center,
            lattice_origin: center - region.foot.as_dvec2(),
            center,
            target: center,
            wind: self.wind,
            wall: self.cfg.wall,
            layout: self.cfg.ghost_layout,
            travel: DVec2::ZERO,
            wind_travel: DVec2::ZERO,
            next_dt: 0.0,
            iterations: [0; 2],
            lattice_calibration: Vec::new(),
            places: Default::default(),
        };
        self.pool.install(|| sim.fill());
        self.sim = Some(sim);
        self.pending = 0.0;
        self.sim_time = 0.0;
        self.substeps_last = 0;
        self.substeps_total = 0;
    }

    /// The terrain as loaded.
    pub fn terrain(&self) -> Option<&HeightField> {
        self.sim.as_ref().map(|s| &*s.terrain)
    }

    /// The ground the fluid stands on: the terrain, made at most
    /// [`crate::terrain::MAX_FLUID_SLOPE`] steep and rounded over
    /// [`crate::terrain::ROUNDING_SPACINGS`] particle spacings where it is
    /// steeper or kinked, and the terrain itself where its slopes and
    /// curvature are gentle (see [`HeightField::fluid_envelope`]). Never
    /// below the terrain; equal to it on flat ground and smooth hills. Samples read a point some height above the terrain
    /// at that height above this ground.
    pub fn fluid_ground(&self) -> Option<&HeightField> {
        self.sim.as_ref().map(|s| &*s.ground)
    }

    pub(crate) fn sim(&self) -> Result<&Sim> {
        self.sim.as_ref().ok_or_else(no_terrain)
    }

    fn origin(&self) -> Result<GeoOrigin> {
        self.geo.ok_or_else(|| {
            Error::invalid(
                "no geodetic origin: set one with set_geo_origin or load a geographic grid",
            )
        })
    }

    /// Bilinear terrain height at a world point, m.
    pub fn terrain_height(&self, x: f64, y: f64) -> Result<f64> {
        finite("x", x)?;
        finite("y", y)?;
        Ok(self.sim()?.terrain.height(x, y))
    }

    /// The global wind, m/s ENU, pointing where the air goes. Its horizontal
    /// part drives the ring and lid; its vertical part is returned by samples
    /// outside the simulated column only. In 2D, y is ignored. Before the first
    /// step the SPH particles are set moving with it too.
    pub fn set_global_wind(&mut self, wind: Vec3) -> Result<()> {
        check_wind(wind)?;
        let wind = if self.cfg.dim == Dim::Two {
            Vec3::new(wind.x, 0.0, wind.z)
        } else {
            wind
        };
        self.wind = wind;
        let fresh = self.substeps_total == 0;
        if let Some(sim) = &mut self.sim {
            sim.wind = wind;
            sim.params.set_wind_speed(wind.truncate().length());
            // A stronger wind shortens the stable substep at once (DFSPH's
            // is bound by the flow speed).
            sim.next_dt = sim.next_dt.min(sim.params.courant_dt(wind.length() as f64));
            sim.supply = sim.inflow_supply();
            let n = sim.fluid.len();
            for i in 0..n {
                let set = sim.fluid.set[i];
                if set == Set::Parked || (set == Set::Sph && !fresh) {
                    continue;
                }
                let f = &sim.fluid;
                let p = Vec2::new(f.pos[i].x, f.pos[i].y);
                if set == Set::Outflow {
                    // The air that has left keeps the velocity it left with.
                    let column = sim.column();
                    let st = outflow_state(&column, sim.region.dx, wind, p, f.agl[i]);
                    sim.fluid.frozen_pressure[i] = st.pressure;
                    continue;
                }
                let st = sim.frozen_state(set, p, f.agl[i]);
                sim.fluid.vel[i] = st.vel;
                sim.fluid.frozen_pressure[i] = st.pressure;
            }
        }
        Ok(())
    }

    pub fn global_wind(&self) -> Vec3 {
        self.wind
    }

    /// Moves the simulated region so that it is centred on world (x, y); the
    /// aircraft flies on and the particles recycle through the ring.
    ///
    /// A move shorter than half a particle spacing along both axes (a
    /// frame's flight) takes effect with the next substep, in that substep's
    /// own set exchange, so that following an aircraft at the frame rate
    /// costs no more than standing still; until then samples come from the
    /// region where it was, less than half a spacing away. A longer move
    /// (and in 2D any change of y, another slice) takes effect at once.
    pub fn set_center(&mut self, x: f64, y: f64) -> Result<()> {
        check_center(x, y)?;
        let sim = self.sim.as_mut().ok_or_else(no_terrain)?;
        self.pool.install(|| sim.request_center(DVec2::new(x, y)));
        Ok(())
    }

    /// Height of the column's top over world (x, y), m: the fluid's ground
    /// continued upward to `height_m` (see [`ColumnTop`]).
    pub fn column_top_at(&self, x: f64, y: f64) -> Result<f64> {
        finite("x", x)?;
        finite("y", y)?;
        let sim = self.sim()?;
        let p = sim.to_local(DVec3::new(x, y, 0.0));
        Ok(sim.column().place(Vec2::new(p.x, p.y)).top as f64)
    }

    /// Domain centre, world (x, y): where the region is now, which a short
    /// move reaches with the next substep ([`Domain::set_center`]).
    pub fn center(&self) -> Option<DVec2> {
        self.sim.as_ref().map(|s| s.center)
    }

    /// Advances the fluid by `dt_s` seconds in whole stable substeps.
    ///
    /// A frame shorter than a substep costs nothing: the time the fluid has
    /// not covered (always less than one stable substep, about 1/60 s at the
    /// default settings) carries into the next call, so over many frames the
    /// fluid keeps pace with the caller's clock and each frame's cost is
    /// bounded by `ceil(dt_s / substep)` substeps. `stats().sim_time_s` is the
    /// fluid's time; samples come from that state.
    ///
    /// Errors: `Budget` when `max_substeps` substeps did not cover `dt_s` (the
    /// state is valid; `stats().sim_time_s` tells how far it got, and the
    /// rest of `dt_s` is dropped); `Unstable` when a non-finite value
    /// appeared (the domain was re-initialised from the global wind).
    pub fn step(&mut self, dt_s: f64) -> Result<()> {
        check_dt(dt_s)?;
        self.sim()?;
        self.pending += dt_s;
        let mut taken = 0u32;
        while self.pending >= self.sim.as_ref().map_or(f64::MAX, |s| s.next_dt) {
            if taken == self.cfg.max_substeps {
                self.substeps_last = taken;
                let left = self.pending;
                self.pending = 0.0;
                return Err(Error::new(
                    ErrorKind::Budget,
                    format!(
                        "step: dt_s = {dt_s} needs more than max_substeps = {} substeps; {left:.6} s were not simulated",
                        self.cfg.max_substeps,
                    ),
                ));
            }
            let used = match self.advance(self.pending) {
                Ok(used) => used,
                Err(e) => {
                    self.pending = 0.0;
                    self.substeps_last = taken + 1;
                    return Err(e);
                }
            };
            self.pending = (self.pending - used).max(0.0);
            taken += 1;
        }
        self.substeps_last = taken;
        Ok(())
    }

    /// One substep of the stable size (at most `max_dt`); returns its length.
    pub fn substep(&mut self, max_dt: f64) -> Result<f64> {
        finite("max_dt", max_dt)?;
        if max_dt <= 0.0 || max_dt > MAX_STEP_S {
            return Err(Error::invalid(format!(
                "max_dt is {max_dt}; it must be within (0, {MAX_STEP_S}] s"
            )));
        }
        self.sim()?;
        let used = self.advance(max_dt)?;
        self.substeps_last = 1;
        Ok(used)
    }

    fn advance(&mut self, remaining: f64) -> Result<f64> {
        let sim = self.sim.as_mut().expect("checked by the caller");
        let out = self.pool.install(|| match sim.params.solver {
            Solver::Wcsph => crate::sim::wcsph::substep(sim, remaining),
            Solver::Dfsph => crate::sim::dfsph::substep(sim, remaining),
        });
        self.substeps_total += 1;
        self.sim_time += out.dt;
        if !out.finite {
            self.pool.install(|| sim.fill());
            return Err(Error::new(
                ErrorKind::Unstable,
                format!(
                    "a non-finite particle state appeared at t = {:.6} s; the domain was re-initialised from the global wind",
                    self.sim_time
                ),
            ));
        }
        Ok(out.dt)
    }

    /// Counters and extremes of the current state.
    pub fn stats(&self) -> Stats {
        if let Some(s) = self.view_stats {
            return s;
        }
        let mut s = Stats {
            sim_time_s: self.sim_time,
            substeps_last: self.substeps_last,
            substeps_total: self.substeps_total,
            ..Stats::default()
        };
        let Some(sim) = &self.sim else { return s };
        let f = &sim.fluid;
        let (mut lo, mut hi, mut sum, mut vmax) = (f64::MAX, f64::MIN, 0.0f64, 0.0f64);
        for i in 0..f.len() {
            match f.set[i] {
                Set::Sph => {
                    s.sph_particles += 1;
                    let r = f.density[i] as f64;
                    lo = lo.min(r);
                    hi = hi.max(r);
                    sum += r;
                    vmax = vmax.max(f.vel[i].length() as f64);
                }
                Set::Ring | Set::Outflow => s.inflow_particles += 1,
                Set::Lid => s.lid_particles += 1,
                Set::Parked => s.pool_particles += 1,
            }
        }
        s.ghost_particles = sim.ghosts.len() as u64;
        s.total_mass_kg = sim.params.mass as f64 * f.len() as f64;
        if s.sph_particles > 0 {
            s.density_min = lo;
            s.density_max = hi;
            s.density_mean = sum / s.sph_particles as f64;
        }
        s.max_speed_mps = vmax;
        s
    }

    /// Heap memory of the particle sets (fluid, ring, lid and ghosts, with
    /// their neighbour grids, scratch and the frozen columns' places), bytes;
    /// the terrain is not counted.
    pub fn particle_heap_bytes(&self) -> usize {
        self.sim.as_ref().map_or(0, |s| {
            s.fluid.heap_bytes() + s.ghosts.heap_bytes() + s.places.heap_bytes()
        })
    }

    /// DFSPH: the corrections the divergence and the pressure solve took in
    /// the last substep (zeros for WCSPH).
    pub fn solver_iterations(&self) -> [u32; 2] {
        self.sim.as_ref().map_or([0; 2], |s| s.iterations)
    }

    /// Mean number of neighbours (fluid and ghost, within the support
    /// radius, itself excluded) of an SPH particle.
    pub fn mean_neighbours(&self) -> f64 {
        let Some(sim) = &self.sim else { return 0.0 };
        let (f, g, h2) = (&sim.fluid, &sim.ghosts, sim.params.kernels.h2);
        let (mut total, mut n) = (0usize, 0usize);
        for i in 0..f.len() {
            if f.set[i] != Set::Sph {
                continue;
            }
            n += 1;
            f.grid
                .for_each_neighbour(&f.pos, f.pos[i], h2, |j, _, _| total += usize::from(j != i));
            g.grid
                .for_each_neighbour(&g.pos, f.pos[i], h2, |_, _, _| total += 1);
        }
        total as f64 / n.max(1) as f64
    }

    /// The particles, for tests, pictures and studies.
    pub fn particles(&self) -> Option<Particles<'_>> {
        let sim = self.sim.as_ref()?;
        Some(Particles {
            pos: &sim.fluid.pos,
            vel: &sim.fluid.vel,
            set: &sim.fluid.set,
            id: &sim.fluid.id,
            density: &sim.fluid.density,
            anchor: sim.anchor,
            mass: sim.params.mass,
        })
    }

    /// The ghost particles.
    pub fn ghosts(&self) -> Option<GhostView<'_>> {
        let sim = self.sim.as_ref()?;
        Some(GhostView {
            pos: &sim.ghosts.pos,
            foot: &sim.ghosts.foot,
            normal: &sim.ghosts.normal,
            mass: &sim.ghosts.mass,
            anchor: sim.anchor,
        })
    }

    /// Numbers derived from the configuration (sound speed, mass, kernels…).
    pub fn params(&self) -> Option<Params> {
        self.sim.as_ref().map(|s| s.params)
    }

    /// Geometry of the particle sets.
    pub fn region(&self) -> Region {
        Region::new(&self.cfg)
    }

    /// Displaces every SPH particle by a pseudo-random offset of at most
    /// `amplitude_m` per axis (from `seed`), keeping it above the terrain: a
    /// disturbed start, to test that the fluid settles.
    pub fn perturb(&mut self, amplitude_m: f64, seed: u64) -> Result<()> {
        finite("amplitude_m", amplitude_m)?;
        let sim = self.sim.as_mut().ok_or_else(no_terrain)?;
        if amplitude_m < 0.0 || amplitude_m > 0.5 * sim.region.dx as f64 {
            return Err(Error::invalid(format!(
                "amplitude_m is {amplitude_m}; it must be within [0, half the particle spacing]"
            )));
        }
        let mut state = seed
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        let mut next = || {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((state >> 40) as f32 / (1u64 << 24) as f32) * 2.0 - 1.0
        };
        let a = amplitude_m as f32;
        let two_d = sim.two_d();
        for i in 0..sim.fluid.len() {
            let (dx, dy, dz) = (next() * a, next() * a, next() * a);
            if sim.fluid.set[i] != Set::Sph {
                continue;
            }
            let p = &mut sim.fluid.pos[i];
            p.x += dx;
            if !two_d {
                p.y += dy;
            }
            let g = sim
                .ground
                .solid_height(sim.anchor.x + p.x as f64, sim.anchor.y + p.y as f64)
                as f32;
            p.z = (p.z + dz).max(g + 0.01 * sim.region.dx);
        }
        let sim = self.sim.as_mut().expect("present");
        self.pool.install(|| {
            sim.exchange_sets(Motion::none(sim));
            sim.fluid.sort(sim.params.kernels.h, sim.region.dim);
        });
        Ok(())
    }
}

/// Read-only view of the fluid particles (SPH, ring, lid), in storage order.
#[derive(Clone, Copy, Debug)]
pub struct Particles<'a> {
    /// Relative to `anchor` horizontally; z absolute.
    pub pos: &'a [Vec3],
    pub vel: &'a [Vec3],
    pub set: &'a [Set],
    pub id: &'a [u32],
    pub density: &'a [f32],
    pub anchor: DVec2,
    pub mass: f32,
}

impl Particles<'_> {
    pub fn world(&self, i: usize) -> DVec3 {
        let p = self.pos[i];
        DVec3::new(
            self.anchor.x + p.x as f64,
            self.anchor.y + p.y as f64,
            p.z as f64,
        )
    }
}

/// Read-only view of the ghost particles.
#[derive(Clone, Copy, Debug)]
pub struct GhostView<'a> {
    pub pos: &'a [Vec3],
    pub foot: &'a [Vec3],
    pub normal: &'a [Vec3],
    pub mass: &'a [f32],
    pub anchor: DVec2,
}

impl GhostView<'_> {
    pub fn world(&self, i: usize) -> DVec3 {
        let p = self.pos[i];
        DVec3::new(
            self.anchor.x + p.x as f64,
            self.anchor.y + p.y as f64,
            p.z as f64,
        )
    }
}
