//! windsph: wind over real terrain around an aircraft, simulated with smoothed
//! particle hydrodynamics (SPH), for flight simulators.
//!
//! The method is that of the thesis in the project's `shared/seed` (weakly
//! compressible SPH, fixed ghost particles under the terrain, an inflow ring
//! around the simulated region), with the weaknesses it reports treated; see
//! `docs/physics.md`.
//!
//! Module map (concepts, as in salva):
//! - [`config`]: the scene configuration, defaults and all validation.
//! - [`sph`]: kernels, neighbour grid and lists, particle state.
//! - [`terrain`]: the height field, its sampling and swept collision,
//!   elevation files and geodetic helpers.
//! - [`boundary`]: ghost particles under the terrain; inflow ring and lid.
//! - `sim`: the simulation state and the step recipe, one function per
//!   solver (`sim::wcsph::substep`, `sim::dfsph::substep`).
//! - [`domain`]: a [`Domain`] ties terrain, particle sets and wind together.
//!
//! Each module uses only those listed before it (and `config`, `error`):
//! ffi → background → sample → domain → sim → boundary → sph → terrain.
//! - [`sample`]: the wind at a point; force and moment on probes.
//! - [`background`]: a [`Background`] steps a domain on a worker thread of
//!   its own (`simulate`, `fetch_results`) while readers read the last
//!   published state.
//! - [`ffi`]: the C ABI only (handles, status codes, last error, panic guard).
//!
//! Frames and units: SI, local ENU (x east, y north, z up), metres, seconds,
//! m/s, kg/m³. Wind vectors point where the air goes.
//!
//! ```
//! use windsph::{Config, Domain, HeightField};
//! use glam::{DVec3, Vec3};
//! let mut cfg = Config::default();
//! cfg.half_extent_x_m = 100.0;
//! cfg.half_extent_y_m = 100.0;
//! cfg.height_m = 100.0;
//! let mut d = Domain::new(cfg).unwrap();
//! let flat = HeightField::new(vec![0.0; 4], 2, 2, 1000.0, 1000.0, -500.0, -500.0).unwrap();
//! d.load_heightmap(flat).unwrap();
//! d.set_global_wind(Vec3::new(10.0, 0.0, 0.0)).unwrap();
//! d.step(1.0 / 30.0).unwrap();
//! let s = d.sample(DVec3::new(0.0, 0.0, 50.0)).unwrap();
//! assert!((s.wind.x - 10.0).abs() < 0.5);
//! ```

pub mod background;
pub mod boundary;
pub mod config;
pub mod domain;
pub mod error;
pub mod ffi;
pub mod sample;
pub(crate) mod sim;
pub mod sph;
pub mod terrain;

pub use background::Background;
pub use config::{Config, Dim, Flags, GhostLayout, Preset, PressureKernel, Solver, Wall};
pub use domain::{Domain, GhostView, Particles, Stats};
pub use error::{Error, ErrorKind, Result};
pub use glam;
pub use sample::{Fields, Force, Probe, Sample, Source};
pub use sph::Set;
pub use terrain::{ColumnTop, Dem, GeoOrigin, HeightField, Placement};
