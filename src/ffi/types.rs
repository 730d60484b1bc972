//! The C types: status codes and enum-like values as integers (C may pass
//! any integer; each is validated), and plain structs. Units are SI, frame
//! local ENU (x east, y north, z up); wind points where the air goes.

/// Major version; agrees with `wsph_version()` and Cargo.toml.
pub const WSPH_VERSION_MAJOR: u32 = 0;
/// Minor version.
pub const WSPH_VERSION_MINOR: u32 = 1;
/// Patch version.
pub const WSPH_VERSION_PATCH: u32 = 0;

/// Result of every fallible function; `WSPH_OK` (0) on success.
pub type WsphStatus = u32;
pub const WSPH_OK: WsphStatus = 0;
/// A pointer argument was NULL.
pub const WSPH_ERR_NULL_POINTER: WsphStatus = 1;
/// NaN/inf, out of range, bad or overflowing sizes.
pub const WSPH_ERR_INVALID_ARGUMENT: WsphStatus = 2;
/// `struct_size` is not one this library knows.
pub const WSPH_ERR_STRUCT_SIZE: WsphStatus = 3;
/// step/sample before any heightmap was loaded.
pub const WSPH_ERR_NO_TERRAIN: WsphStatus = 4;
/// A file could not be opened or read.
pub const WSPH_ERR_IO: WsphStatus = 5;
/// A file's content is malformed.
pub const WSPH_ERR_FORMAT: WsphStatus = 6;
/// step hit max_substeps: advanced partially, state valid.
pub const WSPH_ERR_BUDGET: WsphStatus = 7;
/// Non-finite state detected in a substep: the domain was re-initialised
/// from the global wind (the particles laid out as at creation, the mass
/// and the counts unchanged), no sample sees the bad state, and the next
/// step goes on from there.
pub const WSPH_ERR_UNSTABLE: WsphStatus = 8;
/// An allocation the request needs was refused.
pub const WSPH_ERR_OUT_OF_MEMORY: WsphStatus = 9;
/// A bug: a caught panic.
pub const WSPH_ERR_INTERNAL: WsphStatus = 10;
/// Background work is in flight (`wsph_domain_simulate` before its
/// `wsph_domain_fetch_results`).
pub const WSPH_ERR_BUSY: WsphStatus = 11;

/// `WsphConfig.wall`: tangential velocity slips freely (default).
pub const WSPH_WALL_FREE_SLIP: u32 = 0;
/// `WsphConfig.wall`: velocity vanishes at the terrain.
pub const WSPH_WALL_NO_SLIP: u32 = 1;

/// `WsphConfig.flags`: gravity, with hydrostatic pressure in the frozen sets.
/// With WCSPH, refused (`WSPH_ERR_INVALID_ARGUMENT`) when the column would be
/// more than 10% denser at its foot than at its top: that needs
/// `max_wind_mps` ≥ (6·g·`height_m`/(1.1⁶ − 1))^½ / 10, 27.6 m/s for 1000 m.
pub const WSPH_FLAG_GRAVITY: u32 = 1 << 0;
/// `WsphConfig.flags`: the near-density term against clustering (default on).
pub const WSPH_FLAG_NEAR_DENSITY: u32 = 1 << 1;
/// `WsphConfig.flags`: the global wind force (default on).
pub const WSPH_FLAG_WIND_DRIVE: u32 = 1 << 2;
/// `WsphConfig.flags`: viscosity (default on): ν = α·c·Δ/8, or with
/// WSPH_FLAG_BOUNDARY_LAYER the boundary layer's eddy viscosity in its place.
pub const WSPH_FLAG_VISCOSITY: u32 = 1 << 3;
/// `WsphConfig.flags`: the neutral atmospheric boundary layer. The global
/// wind is the wind at `reference_height_m` above ground; the ring, the lid
/// and samples outside the region carry the logarithmic profile
/// u(z) = |wind|·ln((z + z0)/z0)/ln((z_ref + z0)/z0), z0 = `roughness_length_m`;
/// the ground takes the rough wall's shear stress and, with
/// WSPH_FLAG_VISCOSITY, an eddy viscosity κ·u*·(z + z0) carries it up in place
/// of α's. Refused with WSPH_WALL_NO_SLIP.
pub const WSPH_FLAG_BOUNDARY_LAYER: u32 = 1 << 4;
/// `WsphConfig.flags`: the fluid stands on the terrain as loaded. Without it
/// (default) it stands on an envelope of the terrain, never below it, at most
/// 26.6° steep and rounded over 3 particle spacings; samples read a height
/// above the terrain as that height above the envelope.
pub const WSPH_FLAG_EXACT_TERRAIN: u32 = 1 << 5;

/// `wsph_domain_sample_wind_batch_fields`'s `fields`: the wind's gradient.
/// Every sample has the wind, density and source; 0 asks for them alone.
pub const WSPH_FIELD_GRADIENT: u32 = 1 << 0;
/// `wsph_domain_sample_wind_batch_fields`'s `fields`: the turbulence intensity.
pub const WSPH_FIELD_TURBULENCE: u32 = 1 << 1;
/// Every field: what `wsph_domain_sample_wind` and `_batch` compute.
pub const WSPH_FIELDS_ALL: u32 = WSPH_FIELD_GRADIENT | WSPH_FIELD_TURBULENCE;

/// `WsphConfig.ghost_layout`: along the terrain normal (default).
pub const WSPH_GHOSTS_NORMAL: u32 = 0;
/// `WsphConfig.ghost_layout`: the thesis's vertical stacks.
pub const WSPH_GHOSTS_VERTICAL: u32 = 1;

/// `WsphConfig.pressure_kernel`: gradient of poly6, the density kernel (default).
pub const WSPH_PRESSURE_POLY6: u32 = 0;
/// `WsphConfig.pressure_kernel`: the thesis's spiky gradient.
pub const WSPH_PRESSURE_SPIKY: u32 = 1;

/// `WsphConfig.solver`: weakly compressible SPH (default).
pub const WSPH_SOLVER_WCSPH: u32 = 0;
/// `WsphConfig.solver`: divergence-free SPH, substeps bound by the flow speed.
pub const WSPH_SOLVER_DFSPH: u32 = 1;

/// A named set of accuracy settings, for `wsph_config_preset`.
pub type WsphPreset = u32;
/// Coarser and cheaper: 30 m spacing. Measured error and cost of each
/// preset: docs/presets.md.
pub const WSPH_PRESET_FAST: WsphPreset = 0;
/// The defaults of `wsph_config_default`: 20 m spacing.
pub const WSPH_PRESET_BALANCED: WsphPreset = 1;
/// Finer and dearer: 10 m spacing, smoothing ratio 2.5.
pub const WSPH_PRESET_ACCURATE: WsphPreset = 2;

/// `WsphSample.source`: interpolated from the SPH region.
pub const WSPH_SOURCE_SPH: u32 = 0;
/// `WsphSample.source`: in the inflow ring (frozen global wind).
pub const WSPH_SOURCE_INFLOW: u32 = 1;
/// `WsphSample.source`: outside the region or above the column: the global wind.
pub const WSPH_SOURCE_GLOBAL: u32 = 2;
/// `WsphSample.source`: below the terrain (wind 0).
pub const WSPH_SOURCE_BELOW_GROUND: u32 = 3;

/// An opaque simulated domain; create with `wsph_domain_create`.
pub struct WsphDomain {
    pub(crate) inner: crate::background::Background,
}

/// Scene configuration. Fill with `wsph_config_default`, then change fields.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WsphConfig {
    /// sizeof(WsphConfig); set by wsph_config_default.
    pub struct_size: u32,
    /// 3 (default) or 2: an x–z vertical slice, y ignored.
    pub dimensions: u32,
    /// Lattice spacing of the particles, m (default 20).
    pub particle_spacing_m: f64,
    /// Simulated region half-size around the centre, m (default 500).
    pub half_extent_x_m: f64,
    /// Default 500 (ignored in 2D).
    pub half_extent_y_m: f64,
    /// Depth of the column above the ground as seen from its top, m
    /// (default 300): the top is the terrain continued upward to this
    /// height as potential flow displaces a streamline (each wavelength λ
    /// lifts it by its amplitude times exp(−2π·height_m/λ)); over flat
    /// ground the column is this deep, over a hill narrower than it less.
    pub height_m: f64,
    /// WSPH_WALL_FREE_SLIP (default) or WSPH_WALL_NO_SLIP.
    pub wall: u32,
    /// WSPH_FLAG_* bits: optional physics, each off costs nothing.
    pub flags: u32,
    /// Worker threads; 0 = all cores.
    pub threads: u32,
    /// Most substeps per wsph_domain_step call; default 10000.
    pub max_substeps: u32,
    /// Kernel support radius over particle spacing (default 2).
    pub smoothing_ratio: f64,
    /// Largest expected wind, m/s (default 30); sound speed = 10 × max(this, |wind|).
    pub max_wind_mps: f64,
    /// WCSPH's dimensionless viscosity α; ν = α·c·Δ/8 (default 0.2). Not
    /// used by DFSPH (reynolds_number) nor with WSPH_FLAG_BOUNDARY_LAYER,
    /// whose eddy viscosity replaces it.
    pub viscosity_alpha: f64,
    /// Rest density of air, kg/m³ (default 1.225), within [0.001, 1e4].
    pub rest_density_kgm3: f64,
    /// Courant number of the time step (default 0.25).
    pub cfl: f64,
    /// Near-density stiffness as a fraction of c² (default 0.1).
    pub near_stiffness: f64,
    /// Time constant of the global wind force, s (default 60).
    pub wind_relaxation_s: f64,
    /// WSPH_GHOSTS_NORMAL (default) or WSPH_GHOSTS_VERTICAL.
    pub ghost_layout: u32,
    /// WSPH_PRESSURE_POLY6 (default) or WSPH_PRESSURE_SPIKY.
    pub pressure_kernel: u32,
    /// WSPH_SOLVER_WCSPH (default) or WSPH_SOLVER_DFSPH.
    pub solver: u32,
    /// DFSPH: most iterations of each solve per substep (default 100).
    pub max_solver_iterations: u32,
    /// DFSPH: mean relative density error the pressure solve stops at (default 0.001).
    pub max_density_error: f64,
    /// WSPH_FLAG_BOUNDARY_LAYER: roughness length z0 of the ground, m (default 0.03).
    pub roughness_length_m: f64,
    /// WSPH_FLAG_BOUNDARY_LAYER: height above ground where the global wind
    /// is the wind, m (default 10).
    pub reference_height_m: f64,
    /// DFSPH's viscosity: the Reynolds number U·Δ/ν at the particle
    /// spacing Δ, U the larger of max_wind_mps and the global wind (default
    /// 16). Not used by WCSPH (viscosity_alpha) nor with
    /// WSPH_FLAG_BOUNDARY_LAYER, whose eddy viscosity replaces it.
    pub reynolds_number: f64,
}

/// The air at one point.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct WsphSample {
    /// Air velocity, m/s ENU: the local linear fit of the particles'
    /// velocities, taken at the point; with `BOUNDARY_LAYER`, below the
    /// lowest particle layer (half a spacing up), the log law from it.
    pub wind_mps: [f32; 3],
    pub density_kgm3: f32,
    /// Local turbulence intensity, m/s: the kernel-weighted RMS of the
    /// resolved particle velocities about the local linear wind field,
    /// corrected for the degrees of freedom of the fit (random motion of RMS
    /// σ per axis reads √(3)·σ). 0 outside the particles (GLOBAL,
    /// BELOW_GROUND) and where the neighbours do not span the space.
    pub turbulence_mps: f32,
    /// d wind_i / d x_j in 1/s, ENU, row-major (gradient[3*i + j]): the
    /// first-order corrected SPH gradient, exact for a linear wind field.
    /// 0 outside the particles; in 2D the y row and column are 0.
    pub gradient: [f32; 9],
    /// WSPH_SOURCE_*.
    pub source: u32,
}

/// A point of the airframe that feels the wind.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct WsphProbe {
    /// World ENU position, m.
    pub position: [f64; 3],
    /// Reference area this probe stands for, m².
    pub area_m2: f32,
    pub drag_coefficient: f32,
}

/// Force of the air on a set of probes.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct WsphForce {
    /// Sum of 0.5*rho*Cd*A*|w-v|*(w-v) over the probes, N.
    pub force_n: [f32; 3],
    /// About the reference point, N·m.
    pub moment_nm: [f32; 3],
    /// Area-weighted mean wind at the probes, m/s.
    pub mean_wind_mps: [f32; 3],
}

/// Counters and extremes of a domain.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct WsphStats {
    pub sph_particles: u64,
    /// Ring and lid (frozen, carrying the undisturbed flow), and the air
    /// that has left the region, on its way out of the footprint.
    pub inflow_particles: u64,
    pub ghost_particles: u64,
    /// SPH + inflow sets and the pool of parked particles that the ring's
    /// columns take from and return to as their depth changes: constant
    /// for the domain's life, kg.
    pub total_mass_kg: f64,
    pub sim_time_s: f64,
    /// Substeps in the last wsph_domain_step call.
    pub substeps_last: u32,
    pub substeps_total: u64,
    /// Over SPH particles, kg/m³.
    pub density_min: f64,
    pub density_mean: f64,
    pub density_max: f64,
    pub max_speed_mps: f64,
}
