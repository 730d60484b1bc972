//! Scene configuration: defaults, and the one place where limits are checked.
//!
//! Units are SI; lengths in metres. The C API's `WsphConfig` mirrors the leading
//! fields of [`Config`] one to one.

use crate::error::{finite, positive, Error, Result};

/// With gravity (WCSPH), how much denser than at its top the column may be
/// at its foot, as a fraction ([`Config::validate`]).
pub const MAX_COLUMN_COMPRESSION: f64 = 0.10;

/// Spatial dimension of the simulation. Two dimensions is an x–z vertical slice
/// through the domain centre (y is ignored).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Dim {
    Two,
    Three,
}

impl Dim {
    pub fn count(self) -> u32 {
        match self {
            Dim::Two => 2,
            Dim::Three => 3,
        }
    }

    /// Parses the C API's integer field.
    pub fn from_count(n: u32) -> Result<Dim> {
        match n {
            2 => Ok(Dim::Two),
            3 => Ok(Dim::Three),
            _ => Err(Error::invalid(format!(
                "dimensions is {n}; it must be 2 or 3"
            ))),
        }
    }
}

/// Velocity condition at the terrain.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Wall {
    /// Tangential velocity slips freely; only the normal component is stopped.
    FreeSlip,
    /// Velocity vanishes at the wall.
    NoSlip,
}

/// How ghost particles are laid under the terrain.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum GhostLayout {
    /// Along the terrain normal, with steep columns subdivided so that the
    /// spacing along the surface never exceeds the particle spacing (default).
    Normal,
    /// The thesis's layout: vertical stacks on the horizontal lattice. Kept for
    /// comparison; it leaves gaps on slopes that cause friction.
    Vertical,
}

/// Kernel whose gradient gives the pressure force.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum PressureKernel {
    /// The gradient of the density kernel (default). Pressure forces then
    /// derive from the density sum, and a disturbed fluid settles; the
    /// near-density term keeps particles from clustering.
    Poly6,
    /// The thesis's spiky gradient (eq. 41–43). Not the gradient of the
    /// density kernel: it feeds energy into a disturbed fluid (see
    /// `docs/physics.md`). Kept for comparison.
    Spiky,
}

/// The SPH solver.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Solver {
    /// Weakly compressible SPH (thesis 3.1): Tait equation of state, substeps
    /// bound by the artificial sound speed (default).
    Wcsph,
    /// Divergence-free SPH (Bender and Koschier 2015): pressure from two
    /// solves per step, one keeping the velocity field divergence-free and
    /// one the density at rest; substeps bound by the flow speed.
    Dfsph,
}

/// Optional physics; each one that is off costs nothing in the substep.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct Flags(pub u32);

impl Flags {
    /// Gravity (9.80665 m/s² down) with hydrostatic pressure in the frozen sets.
    /// With WCSPH, refused where the column would be more than
    /// [`MAX_COLUMN_COMPRESSION`] denser at its foot (see [`Config::validate`]).
    pub const GRAVITY: Flags = Flags(1 << 0);
    /// The near-density term that stops particles clustering (thesis 3.1).
    pub const NEAR_DENSITY: Flags = Flags(1 << 1);
    /// The global wind force: a uniform body force that relaxes the mean
    /// SPH wind towards the global wind with `wind_relaxation_s`.
    pub const WIND_DRIVE: Flags = Flags(1 << 2);
    /// Viscosity, eq. 44: the artificial ν = α·c·Δ/8, or with
    /// [`Flags::BOUNDARY_LAYER`] the boundary layer's eddy viscosity in its
    /// place.
    pub const VISCOSITY: Flags = Flags(1 << 3);
    /// The neutral atmospheric boundary layer: the ring and the lid carry the
    /// logarithmic profile u(z) = (u*/κ) ln((z + z0)/z0) through the global
    /// wind at `reference_height_m`, the ground takes the rough wall's shear
    /// stress, and (with [`Flags::VISCOSITY`]) an eddy viscosity
    /// κ u* (z + z0) carries it up, in place of the artificial viscosity,
    /// which near the ground would be many times larger and flatten the
    /// profile (see docs/physics.md). Free-slip walls only.
    pub const BOUNDARY_LAYER: Flags = Flags(1 << 4);
    /// The fluid stands on the terrain as loaded, steep faces and kinks
    /// included, instead of the envelope it takes there
    /// ([`crate::HeightField::fluid_envelope`], [`crate::Domain::fluid_ground`]):
    /// for studies of exact shapes. Slopes steeper than
    /// [`crate::terrain::MAX_FLUID_SLOPE`] and kinks sharper than the
    /// spacing then disturb the flow (docs/robustness.md).
    pub const EXACT_TERRAIN: Flags = Flags(1 << 5);
    /// Every flag this library knows.
    pub const ALL: Flags = Flags(0b11_1111);
    pub const DEFAULT: Flags = Flags(Self::NEAR_DENSITY.0 | Self::WIND_DRIVE.0 | Self::VISCOSITY.0);

    pub fn contains(self, other: Flags) -> bool {
        self.0 & other.0 == other.0
    }

    pub fn with(self, other: Flags, on: bool) -> Flags {
        if on {
            Flags(self.0 | other.0)
        } else {
            Flags(self.0 & !other.0)
        }
    }
}

/// Largest particle count (all sets) one domain may need.
pub const MAX_PARTICLES: u64 = 50_000_000;

/// A domain's configuration. Build one with [`Config::default`] and change fields.
#[derive(Clone, Debug, PartialEq)]
pub struct Config {
    pub dim: Dim,
    /// Lattice spacing of the particles, m (default 20).
    pub particle_spacing_m: f64,
    /// Half-size of the simulated (SPH) region around the centre, m (default 500).
    pub half_extent_x_m: f64,
    /// Ignored in 2D (default 500).
    pub half_extent_y_m: f64,
    /// Height of the fluid column above the terrain, m (default 300).
    pub height_m: f64,
    pub wall: Wall,
    pub flags: Flags,
    /// Worker threads; 0 = all cores.
    pub threads: u32,
    /// Most substeps one `step` call may take (default 10000).
    pub max_substeps: u32,
    /// Kernel support radius over particle spacing (default 2).
    pub smoothing_ratio: f64,
    /// Largest wind the scene expects, m/s (default 30). The artificial sound
    /// speed is ten times the larger of this and the global wind, so that the
    /// Mach number stays at or below 0.1.
    pub max_wind_mps: f64,
    /// WCSPH's dimensionless viscosity; kinematic viscosity ν = α·c·Δ/8
    /// (default 0.2: below ~0.1 a weakly damped mode of the bounded column
    /// grows from rounding noise, see docs/physics.md). Not used by DFSPH
    /// ([`Config::reynolds_number`]) nor with [`Flags::BOUNDARY_LAYER`],
    /// whose eddy viscosity replaces it.
    pub viscosity_alpha: f64,
    /// Rest density of air, kg/m³ (default 1.225, ISA sea level), within
    /// [0.001, 1e4].
    pub rest_density_kgm3: f64,
    /// Courant number of the time step, against the particle spacing (default 0.25).
    pub cfl: f64,
    /// Stiffness of the near-density term as a fraction of c² (default 0.1).
    pub near_stiffness: f64,
    /// Time constant of the global wind force, s (default 60).
    pub wind_relaxation_s: f64,
    pub ghost_layout: GhostLayout,
    pub pressure_kernel: PressureKernel,
    pub solver: Solver,
    /// DFSPH: most iterations of each solve per substep (default 100); a
    /// solve that reaches it goes on from where it got.
    pub max_solver_iterations: u32,
    /// DFSPH: mean relative density error the pressure solve stops at
    /// (default 0.001); the divergence solve stops when the mean rate would
    /// make that error within one substep.
    pub max_density_error: f64,
    /// Boundary layer: aerodynamic roughness length z0 of the ground, m
    /// (default 0.03, open flat country).
    pub roughness_length_m: f64,
    /// Boundary layer: height above ground at which the global wind is the
    /// wind, m (default 10, where weather reports measure it).
    pub reference_height_m: f64,
    /// DFSPH's viscosity: the Reynolds number U·Δ/ν at the particle spacing
    /// Δ, U the scene's strongest wind (the larger of `max_wind_mps` and the
    /// global wind), default 16. DFSPH has no sound speed whose stability
    /// would ask for α ≥ 0.1 (Re ≤ 8), so its kinematic viscosity
    /// ν = U·Δ/Re is set for the flow alone (docs/physics.md: the
    /// hemisphere's top speed-up at 20 m reads 75% short at Re 4, what
    /// α = 0.2 gives, and 64% at 16). Not used by WCSPH
    /// ([`Config::viscosity_alpha`]) nor with [`Flags::BOUNDARY_LAYER`],
    /// whose eddy viscosity replaces it.
    pub reynolds_number: f64,
}

impl Default for Config {
    fn default() -> Self {
        Config {
            dim: Dim::Three,
            particle_spacing_m: 20.0,
            half_extent_x_m: 500.0,
            half_extent_y_m: 500.0,
            height_m: 300.0,
            wall: Wall::FreeSlip,
            flags: Flags::DEFAULT,
            threads: 0,
            max_substeps: 10_000,
            smoothing_ratio: 2.0,
            max_wind_mps: 30.0,
            viscosity_alpha: 0.2,
            rest_density_kgm3: 1.225,
            cfl: 0.25,
            near_stiffness: 0.1,
            wind_relaxation_s: 60.0,
            ghost_layout: GhostLayout::Normal,
            pressure_kernel: PressureKernel::Poly6,
            solver: Solver::Wcsph,
            max_solver_iterations: 100,
            max_density_error: 1.0e-3,
            roughness_length_m: 0.03,
            reference_height_m: 10.0,
            reynolds_number: 16.0,
        }
    }
}

/// Named settings that trade accuracy for cost, chosen from the measured
/// trade: `docs/accuracy-vs-cost.md` (2D, every setting) and
/// `docs/presets.md` (3D: a hemisphere of radius 100 m against its exact
/// potential flow, and `pine` against the `Accurate` preset's flow). The
/// spacing is the setting that pays; `Accurate` also widens the kernel.
/// Every other field is the default.
///
/// | preset | spacing, smoothing ratio | hemisphere: top speed-up short by, profile RMS | `pine`: off `Accurate` by | cost, hemisphere / `pine` (wall s per simulated s) |
/// |---|---|---|---|---|
/// | `Fast` | 30 m, 2 | 87.5%, 11.8% | 5.1% of the wind | 0.17 / 0.82 |
/// | `Balanced` (the defaults) | 20 m, 2 | 69.0%, 9.4% | 3.2% | 0.60 / 3.38 |
/// | `Accurate` | 10 m, 2.5 | 21.5%, 3.6% (measured before the column's top) | (the reference) | 17.3 / 101 |
///
/// Costs on 2 threads of a 2-core x86-64 machine. The smoothing ratio 2.5
/// gained 10.5 points of the top's speed-up and 1.3 of the profile at
/// 20 m, none at 30 m, for 1.7 times the cost: `Fast` and `Balanced` are
/// held to their cost and keep 2. `Accurate`, where accuracy comes first,
/// takes it: at 10 m it gained 6 points (27.7 → 21.5%) and brought every
/// height from 0.2a to 2a within 5%, for 1.5 times the cost, where halving
/// the spacing again would cost some 16 times.
///
/// Not taken: DFSPH ([`Solver::Dfsph`]). At 20 m it is nearer on the
/// hemisphere (64.0%, 8.0%) at a third of the cost (0.20 s per s), but on
/// `pine` 6.9% off `Accurate` (30 m: 6.7%), its crest 17.46 m/s against
/// `Accurate`'s 18.79 and `Balanced`'s 18.21, and it does not come nearer
/// at the finer spacing. It runs `pine`'s developed flow 9.8 times as fast
/// (real-time factor 1.49 against 0.15 at 20 m, 7.3 against 0.64 at 30 m):
/// the choice where such terrain must run in real time and a crest some
/// 1.3 m/s slower is acceptable.
///
/// `Fast` goes no coarser: 30 m leaves 10 layers in the default 300 m
/// column, and fewer let thin columns develop density disturbances (see
/// docs/physics.md).
///
/// Set `max_wind_mps` to the scene's strongest wind: a preset keeps the
/// default 30, and against a 10 m/s scene that triples WCSPH's sound speed
/// and its viscosity (the 2D crest error goes from 45 to 72%, docs/accuracy-vs-cost.md).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Preset {
    Fast,
    Balanced,
    Accurate,
}

impl Config {
    /// The configuration of a preset; `Preset::Balanced` is [`Config::default`].
    pub fn preset(p: Preset) -> Config {
        let (spacing, smoothing) = match p {
            Preset::Fast => (30.0, 2.0),
            Preset::Balanced => (20.0, 2.0),
            Preset::Accurate => (10.0, 2.5),
        };
        Config {
            particle_spacing_m: spacing,
            smoothing_ratio: smoothing,
            ..Config::default()
        }
    }

    /// Checks every field; the error names the field and its value.
    pub fn validate(&self) -> Result<()> {
        let dx = positive("particle_spacing_m", self.particle_spacing_m)?;
        if !(0.01..=10_000.0).contains(&dx) {
            return Err(Error::invalid(format!(
                "particle_spacing_m is {dx}; it must be within [0.01, 10000] m"
            )));
        }
        positive("half_extent_x_m", self.half_extent_x_m)?;
        if self.dim == Dim::Three {
            positive("half_extent_y_m", self.half_extent_y_m)?;
        } else {
            finite("half_extent_y_m", self.half_extent_y_m)?;
        }
        positive("height_m", self.height_m)?;
        for (name, v) in [
            ("half_extent_x_m", self.half_extent_x_m),
            ("half_extent_y_m", self.half_extent_y_m),
            ("height_m", self.height_m),
        ] {
            if v > 1.0e6 {
                return Err(Error::invalid(format!(
                    "{name} is {v}; it must be at most 1e6 m"
                )));
            }
        }
        if self.height_m < dx {
            return Err(Error::invalid(format!(
                "height_m is {}; it must be at least particle_spacing_m ({dx})",
                self.height_m
            )));
        }
        if 2.0 * self.half_extent_x_m < dx
            || (self.dim == Dim::Three && 2.0 * self.half_extent_y_m < dx)
        {
            return Err(Error::invalid(format!(
                "half extents ({}, {}) must be at least half of particle_spacing_m ({dx})",
                self.half_extent_x_m, self.half_extent_y_m
            )));
        }
        if self.flags.0 & !Flags::ALL.0 != 0 {
            return Err(Error::invalid(format!(
                "flags is {:#x}; unknown bits {:#x}",
                self.flags.0,
                self.flags.0 & !Flags::ALL.0
            )));
        }
        if self.threads > 1024 {
            return Err(Error::invalid(format!(
                "threads is {}; at most 1024",
                self.threads
            )));
        }
        if self.max_substeps == 0 {
            return Err(Error::invalid("max_substeps is 0; it must be at least 1"));
        }
        let ratio = positive("smoothing_ratio", self.smoothing_ratio)?;
        if !(1.2..=4.0).contains(&ratio) {
            return Err(Error::invalid(format!(
                "smoothing_ratio is {ratio}; it must be within [1.2, 4]"
            )));
        }
        let wmax = positive("max_wind_mps", self.max_wind_mps)?;
        if wmax > 500.0 {
            return Err(Error::invalid(format!(
                "max_wind_mps is {wmax}; at most 500"
            )));
        }
        if self.flags.contains(Flags::GRAVITY) && self.solver == Solver::Wcsph {
            self.check_compression()?;
        }
        let alpha = finite("viscosity_alpha", self.viscosity_alpha)?;
        if !(0.0..=1.0).contains(&alpha) {
            return Err(Error::invalid(format!(
                "viscosity_alpha is {alpha}; it must be within [0, 1]"
            )));
        }
        let rho0 = positive("rest_density_kgm3", self.rest_density_kgm3)?;
        // Air is thinner than 1e-3 kg/m³ only 48 km up. Below ~1e-20 the
        // single-precision state underflows (the C fuzz driver found
        // 1e-300, which converts to 0, and 1e-30: a non-finite state in the
        // first substep).
        if !(1.0e-3..=1.0e4).contains(&rho0) {
            return Err(Error::invalid(format!(
                "rest_density_kgm3 is {rho0:?}; it must be within [0.001, 1e4] kg/m³"
            )));
        }
        let cfl = positive("cfl", self.cfl)?;
        if cfl > 0.5 {
            return Err(Error::invalid(format!(
                "cfl is {cfl}; it must be within (0, 0.5]"
            )));
        }
        let near = finite("near_stiffness", self.near_stiffness)?;
        if !(0.0..=10.0).contains(&near) {
            return Err(Error::invalid(format!(
                "near_stiffness is {near}; it must be within [0, 10]"
            )));
        }
        let relax = positive("wind_relaxation_s", self.wind_relaxation_s)?;
        if relax > 1.0e6 {
            return Err(Error::invalid(format!(
                "wind_relaxation_s is {relax:?}; it must be within (0, 1e6] s (WIND_DRIVE off for none)"
            )));
        }
        if !(1..=10_000).contains(&self.max_solver_iterations) {
            return Err(Error::invalid(format!(
                "max_solver_iterations is {}; it must be within [1, 10000]",
                self.max_solver_iterations
            )));
        }
        let err = positive("max_density_error", self.max_density_error)?;
        if err > 0.1 {
            return Err(Error::invalid(format!(
                "max_density_error is {err}; it must be within (0, 0.1]"
            )));
        }
        let re = positive("reynolds_number", self.reynolds_number)?;
        if !(1.0..=1000.0).contains(&re) {
            return Err(Error::invalid(format!(
                "reynolds_number is {re}; it must be within [1, 1000]"
            )));
        }
        self.check_boundary_layer()?;
        let n = self.particle_estimate();
        if n > MAX_PARTICLES as f64 {
            return Err(Error::invalid(format!(
                "the configuration needs about {n:.3e} particles (spacing {dx} m over {} x {} x {} m); \
                 the limit is {MAX_PARTICLES}",
                2.0 * self.half_extent_x_m,
                2.0 * self.half_extent_y_m,
                self.height_m
            )));
        }
        Ok(())
    }

    /// With gravity the weakly compressible column is the Tait equation of
    /// state's hydrostatic solution, (ρ/ρ0)^(γ−1) = 1 + (γ−1)g(H − z)/c²
    /// (γ = 7), with the sound speed c = 10·`max_wind_mps` at least. Where g·H/c² is not small
    /// the air at the foot is far denser than at the top and the flow is
    /// nonsense (over a 1000 m column at c = 100 m/s, 38% denser; potential
    /// flow over a semicircle then came out 97% off at the crest):
    /// refused beyond [`MAX_COLUMN_COMPRESSION`].
    fn check_compression(&self) -> Result<()> {
        use crate::sph::{G, GAMMA, SOUND_SPEED_PER_WIND};
        let (g, n, per_wind) = (G as f64, GAMMA as f64 - 1.0, SOUND_SPEED_PER_WIND as f64);
        let c = per_wind * self.max_wind_mps;
        let foot = (1.0 + n * g * self.height_m / (c * c)).powf(1.0 / n) - 1.0;
        if foot > MAX_COLUMN_COMPRESSION {
            let grow = (1.0 + MAX_COLUMN_COMPRESSION).powf(n) - 1.0;
            let need = (n * g * self.height_m / grow).sqrt() / per_wind;
            return Err(Error::invalid(format!(
                "with GRAVITY, height_m = {} and max_wind_mps = {} (sound speed {c} m/s) make \
                 the column {:.0}% denser at its foot than at its top (at most {:.0}%); \
                 raise max_wind_mps to at least {need:.1}, lower height_m, or use DFSPH",
                self.height_m,
                self.max_wind_mps,
                100.0 * foot,
                100.0 * MAX_COLUMN_COMPRESSION
            )));
        }
        Ok(())
    }

    /// The boundary layer's fields: their values whether the flag is on or
    /// not, the reference height within the column only when it is on.
    fn check_boundary_layer(&self) -> Result<()> {
        let z0 = positive("roughness_length_m", self.roughness_length_m)?;
        if z0 > 10.0 {
            return Err(Error::invalid(format!(
                "roughness_length_m is {z0}; it must be within (0, 10] m"
            )));
        }
        let zr = positive("reference_height_m", self.reference_height_m)?;
        if zr <= z0 {
            return Err(Error::invalid(format!(
                "reference_height_m is {zr}; it must be above roughness_length_m ({z0})"
            )));
        }
        let on = self.flags.contains(Flags::BOUNDARY_LAYER);
        if on && zr > self.height_m {
            return Err(Error::invalid(format!(
                "reference_height_m is {zr}; with BOUNDARY_LAYER it must be at most \
                 height_m ({})",
                self.height_m
            )));
        }
        if on && self.wall == Wall::NoSlip {
            return Err(Error::invalid(
                "wall is no-slip with BOUNDARY_LAYER; the boundary layer's rough wall needs \
                 free slip (its shear stress replaces the no-slip wall's)",
            ));
        }
        Ok(())
    }

    /// Support radius of the kernels, m.
    pub fn support_radius(&self) -> f64 {
        self.smoothing_ratio * self.particle_spacing_m
    }

    /// A generous estimate of all particles (fluid, ring, lid, ghosts), used to
    /// refuse configurations before allocating.
    pub fn particle_estimate(&self) -> f64 {
        let dx = self.particle_spacing_m;
        let ring = self.support_radius() + dx;
        let nx = (2.0 * (self.half_extent_x_m + ring)) / dx + 2.0;
        let ny = match self.dim {
            Dim::Two => 1.0,
            Dim::Three => (2.0 * (self.half_extent_y_m + ring)) / dx + 2.0,
        };
        let nz = (self.height_m + 2.0 * ring) / dx + 2.0;
        nx * ny * nz * 2.0
    }
}
