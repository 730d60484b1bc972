//! The SPH fluid: kernels, neighbour grid, particle state (one struct of
//! arrays), the instruction set of the inner loops, and the solver step.

pub mod grid;
pub mod kernel;
pub mod list;
pub mod simd;

use crate::config::{Config, Dim, Flags, PressureKernel, Solver};
use glam::Vec3;
pub use grid::CellGrid;
pub use kernel::Kernels;
pub use list::NeighbourList;

/// Which set a fluid particle belongs to.
#[repr(u8)]
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Set {
    /// Simulated by SPH.
    Sph = 0,
    /// The inflow ring around the region: frozen, moving with the global wind.
    Ring = 1,
    /// The lid above the column: frozen, moving with the global wind.
    Lid = 2,
    /// Parked in the pool: not part of the fluid (no neighbour finds it),
    /// kept for the ring columns that deepen (`boundary::inflow`).
    Parked = 3,
    /// The air that has left the region: frozen where it left, moving on
    /// with the velocity it left with, until it wraps (then parked).
    Outflow = 4,
}

/// Tait exponent (thesis eq. 38, after Solenthaler and Pajarola 2008).
pub const GAMMA: f32 = 7.0;
/// Standard gravity, m/s².
pub const G: f32 = 9.806_65;
/// Sound speed per m/s of the larger of the expected and the actual wind:
/// a Mach number of at most 0.1.
pub const SOUND_SPEED_PER_WIND: f32 = 10.0;
/// Von Kármán's constant of the logarithmic wall law.
pub const KARMAN: f32 = 0.41;

/// Numbers derived from the configuration that the substep uses.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Params {
    pub dim: Dim,
    pub dx: f32,
    pub kernels: Kernels,
    /// The near-density kernel: spiky with a support of one spacing.
    pub near: Kernels,
    /// Particle mass, calibrated so that the lattice sums to the rest density.
    pub mass: f32,
    pub rho0: f32,
    /// Artificial sound speed, m/s.
    pub c: f32,
    /// Tait stiffness B = ρ0 c² / γ.
    pub b: f32,
    /// Kinematic viscosity, m²/s: WCSPH's artificial α·c·Δ/8, DFSPH's
    /// U·Δ/Re, U the larger of `max_wind_mps` and the wind (0 when `VISCOSITY` is off, and with the boundary layer,
    /// whose eddy viscosity replaces it).
    pub nu: f32,
    /// Near pressure per near density, m²/s² (0 when the flag is off).
    pub near_k: f32,
    /// Gravity, m/s² (0 when the flag is off).
    pub gravity: f32,
    /// 1/τ of the wind drive, 1/s (0 when the flag is off).
    pub drive_rate: f32,
    pub cfl: f32,
    pub pressure_kernel: PressureKernel,
    pub solver: Solver,
    pub max_solver_iterations: u32,
    /// DFSPH: mean relative density error the pressure solve stops at.
    pub max_density_error: f32,
    /// Boundary layer: roughness length z0, m (0 when the flag is off).
    pub z0: f32,
    /// Boundary layer: 1 / ln((z_ref + z0)/z0), so that the profile's wind
    /// is the global wind at the reference height.
    pub log_ref: f32,
    /// Boundary layer with `VISCOSITY`: eddy viscosity per metre of height,
    /// κ·u*, m/s, with u* = κ·|wind|·`log_ref` (set with the wind; 0 when
    /// either flag is off).
    pub eddy_rate: f32,
    max_wind: f32,
    alpha: f32,
    /// DFSPH's Reynolds number at the spacing (0 for WCSPH, which takes α).
    reynolds: f32,
    /// Whether the viscosity is the boundary layer's eddy viscosity.
    eddy: bool,
    near_stiffness: f32,
}

impl Params {
    pub fn new(cfg: &Config) -> Params {
        let dx = cfg.particle_spacing_m;
        let kernels = Kernels::new(cfg.dim, cfg.support_radius());
        let rho0 = cfg.rest_density_kgm3 as f32;
        let viscous = cfg.flags.contains(Flags::VISCOSITY);
        let eddy = viscous && cfg.flags.contains(Flags::BOUNDARY_LAYER);
        let mut p = Params {
            dim: cfg.dim,
            dx: dx as f32,
            kernels,
            near: Kernels::new(cfg.dim, dx),
            mass: rho0 / lattice_sum(&kernels, dx as f32),
            rho0,
            c: 0.0,
            b: 0.0,
            nu: 0.0,
            near_k: 0.0,
            gravity: if cfg.flags.contains(Flags::GRAVITY) {
                G
            } else {
                0.0
            },
            drive_rate: if cfg.flags.contains(Flags::WIND_DRIVE) {
                (1.0 / cfg.wind_relaxation_s) as f32
            } else {
                0.0
            },
            cfl: cfg.cfl as f32,
            pressure_kernel: cfg.pressure_kernel,
            solver: cfg.solver,
            max_solver_iterations: cfg.max_solver_iterations,
            max_density_error: cfg.max_density_error as f32,
            z0: 0.0,
            log_ref: 1.0,
            eddy_rate: 0.0,
            max_wind: cfg.max_wind_mps as f32,
            // With the boundary layer the air's viscosity is its eddy
            // viscosity: α's, tied to the artificial sound speed, would be
            // 7–40 times larger near the ground and flatten the profile
            // (docs/physics.md).
            alpha: if viscous && !eddy && cfg.solver == Solver::Wcsph {
                cfg.viscosity_alpha as f32
            } else {
                0.0
            },
            reynolds: if viscous && !eddy && cfg.solver == Solver::Dfsph {
                cfg.reynolds_number as f32
            } else {
                0.0
            },
            eddy,
            near_stiffness: if cfg.flags.contains(Flags::NEAR_DENSITY) {
                cfg.near_stiffness as f32
            } else {
                0.0
            },
        };
        if cfg.flags.contains(Flags::BOUNDARY_LAYER) {
            let z0 = cfg.roughness_length_m;
            p.z0 = z0 as f32;
            p.log_ref = (1.0 / ((cfg.reference_height_m + z0) / z0).ln()) as f32;
        }
        p.set_wind_speed(0.0);
        p
    }

    /// Whether the boundary layer is on.
    #[inline(always)]
    pub fn boundary_layer(&self) -> bool {
        self.z0 != 0.0
    }

    /// The wind at `height` above ground over the wind at the reference
    /// height: ln((z + z0)/z0)·`log_ref` with the boundary layer, else 1.
    #[inline]
    pub fn wind_factor(&self, height: f32) -> f32 {
        if self.z0 == 0.0 {
            return 1.0;
        }
        ((height.max(0.0) + self.z0) / self.z0).ln() * self.log_ref
    }

    /// Eddy viscosity at `height` above ground, κ·u*·(z + z0), m²/s (0
    /// without the boundary layer or without `VISCOSITY`).
    #[inline(always)]
    pub fn eddy_viscosity(&self, height: f32) -> f32 {
        self.eddy_rate * (height.max(0.0) + self.z0)
    }

    /// Sets the sound speed from the larger of the expected and the actual
    /// wind ([`SOUND_SPEED_PER_WIND`]), and everything that depends on it.
    pub fn set_wind_speed(&mut self, speed: f32) {
        self.c = SOUND_SPEED_PER_WIND * self.max_wind.max(speed);
        self.b = self.rho0 * self.c * self.c / GAMMA;
        self.nu = if self.reynolds > 0.0 {
            self.max_wind.max(speed) * self.dx / self.reynolds
        } else {
            self.alpha * self.c * self.dx / 8.0
        };
        self.near_k = self.near_stiffness * self.c * self.c;
        if self.eddy {
            let u_star = KARMAN * speed * self.log_ref;
            self.eddy_rate = KARMAN * u_star;
        }
    }

    /// The stable substep for particles no faster than `speed`, before the
    /// acceleration and viscosity limits: the Courant condition on the sound
    /// speed (WCSPH) or on the flow speed alone (DFSPH).
    pub fn courant_dt(&self, speed: f64) -> f64 {
        let signal = match self.solver {
            Solver::Wcsph => self.c as f64 + speed,
            // A floor of 1% of the sound speed keeps still air from taking
            // unbounded steps.
            Solver::Dfsph => speed.max(0.01 * self.c as f64),
        };
        self.cfl as f64 * self.dx as f64 / signal
    }

    /// Tait equation of state (eq. 38).
    #[inline(always)]
    pub fn pressure(&self, rho: f32) -> f32 {
        let r = rho / self.rho0;
        let r2 = r * r;
        let r4 = r2 * r2;
        self.b * (r4 * r2 * r - 1.0)
    }

    /// Inverse of the equation of state.
    #[inline]
    pub fn density(&self, p: f32) -> f32 {
        self.rho0 * (1.0 + p / self.b).max(1e-6).powf(1.0 / GAMMA)
    }

    /// Hydrostatic pressure at mass height `agl` (see [`Params::height`])
    /// below a column top `top`, exact for any equation of state: the weight
    /// of the air above (0 without gravity).
    #[inline]
    pub fn hydrostatic(&self, agl: f32, top: f32) -> f32 {
        self.rho0 * self.gravity * (top - agl)
    }

    /// Height above ground of the layer with `mass_height` of air below it,
    /// counted in metres of air at rest density (Σ m / (ρ0 · area)), in the
    /// hydrostatic column of the equation of state whose top (pressure 0)
    /// has mass height `top`; without gravity (or in DFSPH, which keeps the
    /// rest density), `mass_height` itself. Ring and lid particles store
    /// their mass height, so with gravity they sit at the heights of that
    /// equilibrium (a 300 m column at c = 300 m/s is 3.0% denser at its foot
    /// and its top 4.5 m lower), and the fill lays the fluid and the ghosts
    /// there, instead of the fluid being pushed there by its own weight.
    ///
    /// With K = 6ρ0g/(7B) the Tait column has (ρ/ρ0)⁶ = 1 + K(H − z) below
    /// its top H; integrating ρ/ρ0 over z gives the mass height
    /// ζ(z) = 6/(7K)·(A − (1 + K(H − z))^(7/6)), A = 1 + 7K·top/6.
    pub fn height(&self, mass_height: f32, top: f32) -> f32 {
        if !self.compressed_column() {
            return mass_height;
        }
        let (k, a) = self.column_constants(top);
        let below = |zeta: f64| ((a - 7.0 * k * zeta / 6.0).max(1e-9).powf(6.0 / 7.0) - 1.0) / k;
        (below(0.0) - below(mass_height as f64)) as f32
    }

    /// The inverse of [`Params::height`].
    pub fn mass_height(&self, height: f32, top: f32) -> f32 {
        if !self.compressed_column() {
            return height;
        }
        let (k, a) = self.column_constants(top);
        let crest = (a.powf(6.0 / 7.0) - 1.0) / k;
        let r6 = (1.0 + k * (crest - height as f64)).max(1e-9);
        (6.0 / (7.0 * k) * (a - r6.powf(7.0 / 6.0))) as f32
    }

    /// The hydrostatic column below a top `top`, for lookups by height
    /// (None unless [`Params::compressed_column`]).
    pub fn column(&self, top: f32) -> Option<Column> {
        if !self.compressed_column() {
            return None;
        }
        let (k, a) = self.column_constants(top);
        let crest = (a.powf(6.0 / 7.0) - 1.0) / k;
        Some(Column { k, crest })
    }

    /// Whether gravity compresses the column: with gravity and an equation of
    /// state (WCSPH). DFSPH keeps the rest density at every depth.
    #[inline]
    pub fn compressed_column(&self) -> bool {
        self.gravity != 0.0 && self.solver == Solver::Wcsph
    }

    /// (K, A) of [`Params::height`].
    fn column_constants(&self, top: f32) -> (f64, f64) {
        let k = 6.0 * self.rho0 as f64 * self.gravity as f64 / (7.0 * self.b as f64);
        (k, 1.0 + 7.0 * k * top as f64 / 6.0)
    }
}

/// The hydrostatic column of [`Params::height`], with its constants
/// computed once: each lookup by height costs one `powf`.
#[derive(Clone, Copy, Debug)]
pub struct Column {
    k: f64,
    /// Height of the column's top (pressure 0) above its ground.
    crest: f64,
}

impl Column {
    /// Density over rest density at `height` above the column's ground
    /// (below it, the profile continued).
    #[inline]
    pub fn density_ratio(&self, height: f32) -> f32 {
        let r6 = (1.0 + self.k * (self.crest - height as f64)).max(1e-9);
        r6.powf(1.0 / 6.0) as f32
    }
}

/// Σ W over a square/cubic lattice of spacing `dx` around one of its points.
pub fn lattice_sum(k: &Kernels, dx: f32) -> f32 {
    let n = (k.h / dx).ceil() as i32;
    let mut sum = 0.0f64;
    let (ylo, yhi) = match k.dim {
        Dim::Two => (0, 0),
        Dim::Three => (-n, n),
    };
    for a in -n..=n {
        for b in ylo..=yhi {
            for c in -n..=n {
                let r2 = ((a * a + b * b + c * c) as f32) * dx * dx;
                sum += k.poly6(r2) as f64;
            }
        }
    }
    sum as f32
}

/// The fluid particles (SPH, ring and lid) as one struct of arrays, sorted by
/// neighbour cell after every substep.
#[derive(Debug, Default)]
pub struct Fluid {
    /// Position relative to the domain's anchor, m (z is absolute altitude).
    pub pos: Vec<Vec3>,
    pub vel: Vec<Vec3>,
    pub set: Vec<Set>,
    /// Stable identity, 0..N.
    pub id: Vec<u32>,
    /// Stored height above ground (ring and lid keep it), as a mass height:
    /// with gravity the particle sits at [`Params::height`] of it.
    pub agl: Vec<f32>,
    pub density: Vec<f32>,
    /// Ring and lid: the frozen pressure (hydrostatic with gravity, plus the
    /// undisturbed flow's Bernoulli perturbation), set with their state.
    pub frozen_pressure: Vec<f32>,
    // Per substep, not kept in order across the sort.
    pub pressure: Vec<f32>,
    /// Near pressure of the anti-clustering term, pn = k_n c² ρn (0 off
    /// the SPH set).
    pub near: Vec<f32>,
    /// Acceleration of the SPH set; in the DFSPH step, while a solve runs,
    /// the sum Σ_j V_j ∇W_ij over the particle's ghosts instead.
    pub accel: Vec<Vec3>,
    /// Boundary layer only (empty otherwise): every fluid particle's height
    /// above the ground at the start of the substep, m.
    pub above: Vec<f32>,
    /// WCSPH with gravity only (empty otherwise): every fluid particle's
    /// background density, the hydrostatic column's at its altitude above
    /// the ghosts' datum (`sim::wcsph::hydrostatic`).
    pub hydro: Vec<f32>,
    /// Whether an SPH particle is close enough to the ground to have ghost
    /// neighbours (1) or not (0); set by the density pass.
    pub near_ground: Vec<u8>,
    /// Scratch of the set exchange: a ring particle that the outflow has
    /// caught up with (1), or one with a lid within half a spacing (2).
    pub crowded: Vec<u8>,
    /// WCSPH: scratch of the open boundary's pressures
    /// (`sim::wcsph::open_boundary`), swapped with `pressure`.
    pub boundary_pressure: Vec<f32>,
    /// DFSPH only (empty otherwise): the factor α_i (the inverse diagonal of
    /// the pressure system) and the residual of its solve.
    pub factor: Vec<f32>,
    pub residual: Vec<f32>,
    /// DFSPH only: the pressure solve's total s per unit substep (s/Δt, a
    /// pressure over density squared), kept in order across the sort: the
    /// next pressure solve starts from it.
    pub pressure_rate: Vec<f32>,
    pub grid: CellGrid,
    /// Every SPH particle's fluid neighbours, built with the grid.
    pub list: NeighbourList,
    /// Every SPH particle's ghost neighbours (none for those out of the
    /// ghosts' reach), written by the density pass.
    pub ghost_list: NeighbourList,
    /// Scratch of deterministic reductions.
    pub partial_sums: Vec<(glam::DVec3, usize)>,
    perm: Vec<u32>,
    scratch_v: Vec<Vec3>,
    scratch_f: Vec<f32>,
    scratch_s: Vec<Set>,
    scratch_u: Vec<u32>,
}

impl Fluid {
    pub fn len(&self) -> usize {
        self.pos.len()
    }

    pub fn is_empty(&self) -> bool {
        self.pos.is_empty()
    }

    /// Heap memory held by the particle arrays, the grid and the scratch, bytes.
    pub fn heap_bytes(&self) -> usize {
        use std::mem::size_of_val;
        self.pos.capacity() * 12
            + self.vel.capacity() * 12
            + self.set.capacity() * size_of_val(&Set::Sph)
            + self.id.capacity() * 4
            + self.agl.capacity() * 4
            + self.density.capacity() * 4
            + self.frozen_pressure.capacity() * 4
            + self.pressure.capacity() * 4
            + self.near.capacity() * 4
            + self.accel.capacity() * 12
            + self.near_ground.capacity()
            + self.crowded.capacity()
            + self.boundary_pressure.capacity() * 4
            + self.above.capacity() * 4
            + self.hydro.capacity() * 4
            + self.factor.capacity() * 4
            + self.residual.capacity() * 4
            + self.pressure_rate.capacity() * 4
            + self.grid.heap_bytes()
            + self.list.heap_bytes()
            + self.ghost_list.heap_bytes()
            + self.partial_sums.capacity() * 32
            + self.perm.capacity() * 4
            + self.scratch_v.capacity() * 12
            + self.scratch_f.capacity() * 4
            + self.scratch_s.capacity() * size_of_val(&Set::Sph)
            + self.scratch_u.capacity() * 4
    }

    /// Sizes the per-substep arrays (those of DFSPH only for DFSPH, of the
    /// boundary layer only with it, of the compressed column only with it).
    pub fn resize_work(&mut self, params: &Params) {
        let n = self.len();
        let solver = params.solver;
        self.above
            .resize(if params.boundary_layer() { n } else { 0 }, 0.0);
        self.hydro
            .resize(if params.compressed_column() { n } else { 0 }, 0.0);
        self.pressure.resize(n, 0.0);
        self.near.resize(n, 0.0);
        self.accel.resize(n, Vec3::ZERO);
        self.near_ground.resize(n, 1);
        self.crowded.resize(n, 0);
        self.boundary_pressure
            .resize(if solver == Solver::Wcsph { n } else { 0 }, 0.0);
        let m = if solver == Solver::Dfsph { n } else { 0 };
        self.factor.resize(m, 0.0);
        self.residual.resize(m, 0.0);
        self.pressure_rate.resize(m, 0.0);
    }

    /// Rebuilds the neighbour grid, sorts the particles by cell, the parked
    /// ones last, where no neighbour query finds them, and builds the
    /// neighbour lists.
    pub fn sort(&mut self, radius: f32, dim: Dim) {
        let set = &self.set;
        self.grid
            .build_without(&self.pos, radius, dim == Dim::Two, &mut self.perm, |i| {
                set[i] == Set::Parked
            });
        let perm = &self.perm;
        grid::permute(&mut self.pos, perm, &mut self.scratch_v);
        grid::permute(&mut self.vel, perm, &mut self.scratch_v);
        grid::permute(&mut self.set, perm, &mut self.scratch_s);
        grid::permute(&mut self.id, perm, &mut self.scratch_u);
        grid::permute(&mut self.agl, perm, &mut self.scratch_f);
        grid::permute(&mut self.density, perm, &mut self.scratch_f);
        grid::permute(&mut self.frozen_pressure, perm, &mut self.scratch_f);
        if !self.pressure_rate.is_empty() {
            grid::permute(&mut self.pressure_rate, perm, &mut self.scratch_f);
        }
        self.list
            .build(&self.grid, &self.pos, &self.set, radius * radius);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// With the boundary layer the viscosity is the eddy viscosity alone
    /// (κu*(z + z0), u* from the wind at the reference height), in place
    /// of α's; `VISCOSITY` off leaves neither.
    #[test]
    fn the_boundary_layer_replaces_the_artificial_viscosity() {
        let params = |bl: bool, visc: bool| {
            let mut cfg = Config::default();
            cfg.flags = cfg
                .flags
                .with(Flags::BOUNDARY_LAYER, bl)
                .with(Flags::VISCOSITY, visc);
            let mut p = Params::new(&cfg);
            p.set_wind_speed(12.0);
            p
        };
        let plain = params(false, true);
        assert_eq!(plain.nu, 0.2 * plain.c * plain.dx / 8.0);
        assert_eq!(plain.eddy_viscosity(10.0), 0.0);
        let bl = params(true, true);
        assert_eq!(bl.nu, 0.0);
        let u_star = KARMAN * 12.0 / (10.03f32 / 0.03).ln();
        let want = KARMAN * u_star * 10.03;
        assert!((bl.eddy_viscosity(10.0) - want).abs() < 1e-5 * want);
        let off = params(true, false);
        assert_eq!((off.nu, off.eddy_viscosity(10.0)), (0.0, 0.0));
    }

    /// DFSPH's viscosity is the Reynolds number at the spacing for the
    /// scene's strongest wind, whatever α says; WCSPH's is α's, whatever
    /// the Reynolds number says.
    #[test]
    fn dfsph_viscosity_is_its_reynolds_number_wcsph_alpha() {
        let nu = |solver: Solver, max_wind: f64, wind: f32| {
            let cfg = Config {
                solver,
                max_wind_mps: max_wind,
                reynolds_number: 20.0,
                viscosity_alpha: 0.3,
                ..Config::default()
            };
            let mut p = Params::new(&cfg);
            p.set_wind_speed(wind);
            p.nu
        };
        assert_eq!(nu(Solver::Dfsph, 15.0, 12.0), 15.0 * 20.0 / 20.0);
        assert_eq!(nu(Solver::Dfsph, 30.0, 12.0), 30.0 * 20.0 / 20.0);
        assert_eq!(nu(Solver::Dfsph, 15.0, 0.0), 15.0 * 20.0 / 20.0);
        assert_eq!(nu(Solver::Dfsph, 10.0, 25.0), 25.0 * 20.0 / 20.0);
        assert_eq!(nu(Solver::Wcsph, 15.0, 12.0), 0.3 * 150.0 * 20.0 / 8.0);
        assert_eq!(nu(Solver::Wcsph, 30.0, 12.0), 0.3 * 300.0 * 20.0 / 8.0);
    }
}
