//! Wind at a point: kernel-normalised (Shepard) interpolation of the fluid's
//! velocity and density, Σ W(x − x_j) q_j / Σ W(x − x_j) with the poly6
//! kernel over every fluid particle (SPH, ring, lid) within the support, with
//! where the value came from. The particles' masses are equal and their
//! volumes m/ρ_j differ by well under 1%, so the weights leave them out.
//!
//! The fluid stands on [`Domain::fluid_ground`], the terrain or, where the
//! lattice cannot follow it, an envelope of it, never below it; a point some height above the terrain is read at
//! that height above the fluid's ground, so that the air next to a steep
//! face is the fluid's air next to its ground.
//!
//! The wind itself is read from the weighted least-squares linear fit of
//! the neighbours' velocities (below), at the point: v̄ + F(x − x̄), exact
//! for any linear field whatever the particles' arrangement, where the
//! Shepard mean v̄ is the field at the weighted mean position x̄, which next
//! to the ground lies up to a spacing above the point (over a semicircle at
//! a/10 it read an exact potential flow 5–6% short at the surface, the fit
//! 1.4–2.0%). Where the neighbours do not span the space (the correction
//! matrix's determinant below 0.05, `MIN_CORRECTION_DET`) the sample is
//! the Shepard mean, blended in over the next 0.05 so that the wind has no
//! step there.
//!
//! With the boundary layer, a point below the lowest particle layer
//! ([`WALL_LEVEL_SPACINGS`] spacings above the ground) reads the wind at
//! that level scaled by the log law, ln((z + z0)/z0) / ln((z_r + z0)/z0),
//! its vertical gradient the log law's: a wall function, where the
//! particles above the point would read the faster air above it.
//!
//! The wind's gradient is the first-order corrected SPH gradient (Bonet and
//! Lok 1999) about the Shepard means at the point, v̄ = Σ W_j v_j / Σ W_j and
//! x̄ = Σ W_j x_j / Σ W_j:
//!
//! ```text
//! G = [Σ V_j (v_j − v̄) ⊗ ∇W(x − x_j)] · [Σ V_j (x_j − x̄) ⊗ ∇W(x − x_j)]⁻¹
//! ```
//!
//! with V_j = m/ρ_j and the poly6 kernel's gradient. For any linear field
//! v_j − v̄ = G₀(x_j − x̄), so G = G₀ exactly, whatever the particles'
//! arrangement, next to the ground too, where the support is one-sided.
//!
//! The turbulence intensity is what the resolved flow does at the kernel's
//! scale beyond a linear field: the kernel-weighted RMS of the neighbours'
//! velocities about their weighted least-squares linear fit F,
//!
//! ```text
//! σ = √( Σ W_j |v_j − v̄ − F(x_j − x̄)|² / (Σ W_j − Σ W_j²/Σ W_j − tr(S⁻¹S₂)) )
//! ```
//!
//! in m/s, with S = Σ W_j (x_j − x̄)(x_j − x̄)ᵀ and S₂ the same with W_j².
//! The denominator gives back what the fit absorbs, so that independent
//! random velocities of RMS σ₀ per axis read √3·σ₀ on average (√2·σ₀ in
//! 2D): σ is √(2k) of the motion at the kernel's scale, k its kinetic
//! energy per unit mass. A uniform wind, a shear or a steady speed-up read
//! 0; what is left in a steady flow is the particles' own noise. It is read
//! from one state, not filtered in time, and resolves only motion of the
//! kernel's size (2 spacings): docs/physics.md, "Samples".

use crate::domain::Domain;
use crate::error::{finite, Result};
use crate::sph::grid::{Candidates, CellGrid};
use crate::sph::simd::{self, Isa};
use glam::{DVec3, Mat3, Vec2, Vec3};
use near::Near;

mod near;

/// Below this determinant of the correction matrix (≈ 1 for a full
/// support, about 0.5 next to the ground) the neighbours do not span the
/// space: the gradient and the turbulence are reported as 0.
const MIN_CORRECTION_DET: f32 = 0.05;

/// The lowest resolved level, spacings above the fluid's ground: the lowest
/// particle layer of the lattice stands half a spacing up, over the ghosts'
/// wall at the surface. Below it, with the boundary layer, samples follow
/// the log law from it (module documentation).
pub const WALL_LEVEL_SPACINGS: f32 = 0.5;

/// Where a sample's value came from.
#[repr(u32)]
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Source {
    /// Interpolated from the SPH region.
    Sph = 0,
    /// In the inflow ring: the frozen undisturbed flow over the terrain.
    Inflow = 1,
    /// Outside the footprint or above the lid: the undisturbed flow (the
    /// global wind, or its profile, displaced by the terrain as potential
    /// flow is; `boundary::column`).
    Global = 2,
    /// Below the terrain surface: wind 0.
    BelowGround = 3,
}

/// The air at one point. Units SI, frame ENU; wind points where the air goes.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sample {
    pub wind: Vec3,
    pub density: f32,
    /// Local turbulence intensity, m/s: the RMS of the resolved velocities
    /// about the local linear field (module documentation). 0 outside the
    /// particles (`Global`, `BelowGround`).
    pub turbulence: f32,
    /// d wind_i / d x_j, row-major, 1/s, ENU: `gradient[3 * i + j]` is the
    /// rate of change of wind component i along axis j (module
    /// documentation). 0 outside the particles; in 2D the y row and column
    /// are 0.
    pub gradient: [f32; 9],
    pub source: Source,
}

/// What a sample computes besides the wind, density and source, which every
/// sample gives. The wind alone is the cheapest sample (no gradient sums and
/// no pass for the turbulence); a field not asked for reads 0.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct Fields(pub u32);

impl Fields {
    /// The wind, density and source alone.
    pub const WIND: Fields = Fields(0);
    /// The wind's gradient, [`Sample::gradient`].
    pub const GRADIENT: Fields = Fields(1 << 0);
    /// The turbulence intensity, [`Sample::turbulence`].
    pub const TURBULENCE: Fields = Fields(1 << 1);
    /// Every field this library knows.
    pub const ALL: Fields = Fields(0b11);

    pub fn contains(self, other: Fields) -> bool {
        self.0 & other.0 == other.0
    }

    /// An error naming the mask unless every bit is a known field.
    fn check(self) -> Result<()> {
        if Fields::ALL.contains(self) {
            return Ok(());
        }
        Err(crate::error::Error::invalid(format!(
            "fields is {:#x}; the known fields are GRADIENT | TURBULENCE ({:#x})",
            self.0,
            Fields::ALL.0
        )))
    }
}

thread_local! {
    /// The sample point's neighbours, gathered once from the grid and read
    /// by every sum of the sample: one walk over the cells instead of
    /// three. Per thread, because samples run concurrently on a shared
    /// domain. The grid's query gives indices, copied then array by array.
    static NEAR: std::cell::RefCell<(Near, Vec<u32>)> = std::cell::RefCell::new(Default::default());
    /// A force's probes' fluid particles, found once ([`Around`]).
    static AROUND: std::cell::RefCell<Around> = std::cell::RefCell::new(Default::default());
}

/// The fluid particles about a group of sample points that lie close
/// together (a force's probes), found by one query of the grid: those
/// within the support plus `spread` of the group's centre. A point within
/// `spread` of the centre picks its neighbours from them (those within its
/// support, in the grid's order, so that its sample is the one its own
/// query gives, to the bit); a point farther, or a group whose particles
/// do not fit, takes its own query.
struct Around {
    /// The group's centre, local, and whether its particles fit; `None`
    /// until a point of the group first reads them.
    centre: Option<(Vec3, bool)>,
    /// How far from the centre a point may lie and still pick, m.
    spread: f32,
    /// About 24 KB, per thread.
    near: Box<Candidates>,
}

impl Default for Around {
    fn default() -> Self {
        Around {
            centre: None,
            spread: 0.0,
            near: Box::new(Candidates::new()),
        }
    }
}

impl Around {
    /// A new group, whose points lie within `spread` of their centre.
    fn reset(&mut self, spread: f32) {
        self.centre = None;
        self.spread = spread;
    }

    /// The neighbours within √`h2` of `local` into `out`, found among the
    /// group's particles (found first, the centre `to_centre` from
    /// `local`, if no point has read them yet): false, with `out` as it
    /// was, where `local` lies beyond the group's reach.
    #[allow(clippy::too_many_arguments)]
    fn pick(
        &mut self,
        isa: Isa,
        grid: &CellGrid,
        pos: &[Vec3],
        local: Vec3,
        to_centre: Vec3,
        h2: f32,
        out: &mut Vec<u32>,
    ) -> bool {
        let near = &mut self.near;
        let (centre, fits) = *self.centre.get_or_insert_with(|| {
            // A slack of a thousandth of the support over the triangle
            // inequality, far above the rounding of r².
            let reach = h2.sqrt() * 1.001 + self.spread;
            let c = local + to_centre;
            (c, grid.gather_within(pos, c, reach * reach, near))
        });
        // Written so that a NaN distance takes the point's own query.
        let within = (local - centre).length_squared() <= self.spread * self.spread;
        if !(fits && within) {
            return false;
        }
        // The distance test of the grid's queries, in its order.
        out.extend_from_slice(near.within_on(isa, local, h2));
        true
    }
}

impl Domain {
    /// The wind at many world points: `result[i]` is [`Domain::sample`] of
    /// `points[i]`. The points are queried in the order of the neighbour
    /// grid's cells, so that consecutive queries share cached memory; errors
    /// name the point (`positions[7][2] is NaN`) and come before any query.
    pub fn sample_batch(&self, points: &[DVec3]) -> Result<Vec<Sample>> {
        self.sample_batch_fields(points, Fields::ALL)
    }

    /// [`Domain::sample_batch`] computing only `fields` besides the wind
    /// ([`Domain::sample_fields`]).
    pub fn sample_batch_fields(&self, points: &[DVec3], fields: Fields) -> Result<Vec<Sample>> {
        fields.check()?;
        for (i, p) in points.iter().enumerate() {
            for (k, v) in [p.x, p.y, p.z].into_iter().enumerate() {
                if !v.is_finite() {
                    finite(&format!("positions[{i}][{k}]"), v)?;
                }
            }
        }
        let sim = self.sim()?;
        let grid = &sim.fluid.grid;
        let mut order: Vec<(u32, u32)> = points
            .iter()
            .enumerate()
            .map(|(i, p)| (grid.key_of(sim.to_local(*p)), i as u32))
            .collect();
        order.sort_unstable();
        let none = Sample {
            wind: Vec3::ZERO,
            density: 0.0,
            turbulence: 0.0,
            gradient: [0.0; 9],
            source: Source::Global,
        };
        let mut out = vec![none; points.len()];
        for (_, i) in order {
            out[i as usize] = self.sample_fields(points[i as usize], fields)?;
        }
        Ok(out)
    }

    /// The wind at a world point (x, y, z), m. In 2D, y is ignored (the slice
    /// through the domain centre).
    pub fn sample(&self, point: DVec3) -> Result<Sample> {
        self.sample_fields(point, Fields::ALL)
    }

    /// [`Domain::sample`] computing only `fields` besides the wind, density
    /// and source; the others read 0. What it computes is the same, to the
    /// bit, as in [`Domain::sample`].
    pub fn sample_fields(&self, point: DVec3, fields: Fields) -> Result<Sample> {
        self.sample_in(point, fields, None)
    }

    /// [`Domain::sample_fields`], the point one of the group `around`
    /// (with the offset from the point to the group's centre, m), whose
    /// particles it reads if it lies within the group's reach.
    fn sample_in(
        &self,
        point: DVec3,
        fields: Fields,
        around: Option<(&mut Around, Vec3)>,
    ) -> Result<Sample> {
        finite("position[0]", point.x)?;
        finite("position[1]", point.y)?;
        finite("position[2]", point.z)?;
        fields.check()?;
        let sim = self.sim()?;
        let y = if sim.two_d() { sim.anchor.y } else { point.y };
        let ground = sim.terrain.height(point.x, y);
        let agl = point.z - ground;
        let params = &sim.params;
        let level = (WALL_LEVEL_SPACINGS * sim.region.dx) as f64;
        if params.boundary_layer() && agl >= 0.0 && agl < level {
            // The wall function: the wind at the lowest resolved level, the
            // log law below it (module documentation).
            let at_level = self.sample_over(point.x, y, ground, level, fields, around)?;
            let (z, zr) = (agl as f32, level as f32);
            let (f, fr) = (params.wind_factor(z), params.wind_factor(zr));
            let ratio = f / fr;
            let w = at_level.wind;
            let mut gradient = at_level.gradient;
            if fields.contains(Fields::GRADIENT) {
                // d/dz of ln((z + z0)/z0)·log_ref.
                let shear = params.log_ref / (z + params.z0) / fr;
                for i in 0..3 {
                    gradient[3 * i] *= ratio;
                    gradient[3 * i + 1] *= ratio;
                    gradient[3 * i + 2] = w[i] * shear;
                }
            }
            return Ok(Sample {
                wind: w * ratio,
                gradient,
                ..at_level
            });
        }
        self.sample_over(point.x, y, ground, agl, fields, around)
    }

    /// [`Domain::sample_fields`] at `agl` above the terrain `ground` at
    /// (x, y), from the particles (no wall function).
    fn sample_over(
        &self,
        x: f64,
        y: f64,
        ground: f64,
        agl: f64,
        fields: Fields,
        around: Option<(&mut Around, Vec3)>,
    ) -> Result<Sample> {
        let sim = self.sim()?;
        let point = DVec3::new(x, y, ground + agl);
        // The fluid stands on its own ground, never below the terrain
        // (`Domain::fluid_ground`), in columns that follow it: a point this
        // high above the terrain is read as high above the fluid's ground.
        let fluid_z = sim.ground.height(point.x, y) + agl;
        let local = sim.to_local(DVec3::new(point.x, point.y, fluid_z));
        let rho0 = sim.params.rho0;
        // The undisturbed flow at this height over the fluid's ground: the
        // frozen sets carry it, and it is the wind beyond them. Computed only
        // where the sample uses it (most of the region does not).
        let column = sim.column();
        let xy = Vec2::new(local.x, local.y);
        let at = column.place(xy);
        let w = sim.wind;
        let outer = || {
            column.flow(xy, &at, (fluid_z - at.ground as f64) as f32, w) + Vec3::new(0.0, 0.0, w.z)
        };
        let global = |wind: Vec3| Sample {
            wind,
            density: rho0,
            turbulence: 0.0,
            gradient: [0.0; 9],
            source: Source::Global,
        };
        if point.z < ground {
            return Ok(Sample {
                source: Source::BelowGround,
                ..global(Vec3::ZERO)
            });
        }
        // The particles' sample fades into the undisturbed flow across the
        // lid (from the top to the lid's top) and across the ring's outer
        // support radius, so that the wind has no edge there.
        let rel = xy - sim.center_local();
        let region = &sim.region;
        let k = sim.params.kernels;
        let lid = region.lid_layers as f32 * region.dx;
        let above = ((local.z - at.top) / lid).clamp(0.0, 1.0);
        let edge = if sim.two_d() {
            region.foot.x - rel.x.abs()
        } else {
            (region.foot.x - rel.x.abs()).min(region.foot.y - rel.y.abs())
        };
        let beyond = (1.0 - edge / k.h).clamp(0.0, 1.0);
        let fade = smoothstep(above.max(beyond));
        if fade >= 1.0 {
            return Ok(global(outer()));
        }
        NEAR.with_borrow_mut(|near| {
            let f = &sim.fluid;
            let isa = simd::active();
            let (near, js) = (&mut near.0, &mut near.1);
            js.clear();
            let picked = around.is_some_and(|(a, to_centre)| {
                a.pick(isa, &f.grid, &f.pos, local, to_centre, k.h2, js)
            });
            if !picked {
                f.grid
                    .for_each_neighbour_on(isa, &f.pos, local, k.h2, |j, _, _| js.push(j as u32));
            }
            near.gather(js, (&f.pos, &f.vel, &f.density), local, 2.0 * k.h);
            // Weights (h² − r²)³, poly6 without its constant, which cancels.
            // Positions relative to the point.
            let sums = near::shepard(isa, near, k.h2);
            // No particle (next to none) within the support: the undisturbed flow.
            if sums.w <= 1e-6 * k.h2 * k.h2 * k.h2 {
                return Ok(global(outer()));
            }
            let source = if sim.region.inside(rel) {
                Source::Sph
            } else {
                Source::Inflow
            };
            let (mean_v, mean_x) = (sums.v / sums.w, sums.r / sums.w);
            let fit = linear_part(sim, isa, near, mean_v, mean_x, fields);
            // The fit's value at the point (relative positions: the point is 0).
            let wind = mean_v - (fit.field * mean_x) * fit.weight;
            let g = fit.gradient.to_cols_array();
            let keep = 1.0 - fade;
            let (wind, density) = if fade > 0.0 {
                (
                    wind * keep + outer() * fade,
                    (sums.rho / sums.w) * keep + rho0 * fade,
                )
            } else {
                (wind, sums.rho / sums.w)
            };
            Ok(Sample {
                wind,
                density,
                turbulence: fit.turbulence * keep,
                // Column-major to row-major.
                gradient: [g[0], g[3], g[6], g[1], g[4], g[7], g[2], g[5], g[8]].map(|v| v * keep),
                source,
            })
        })
    }
}

/// 3t² − 2t³ on [0, 1]: a blend whose slope is 0 at both ends.
#[inline]
fn smoothstep(t: f32) -> f32 {
    let t = t.clamp(0.0, 1.0);
    t * t * (3.0 - 2.0 * t)
}

/// The linear part of the flow about the Shepard means ([`linear_part`]).
struct Linear {
    /// The corrected SPH gradient; 0 where the neighbours do not span the
    /// space, or where it was not asked for.
    gradient: Mat3,
    /// The weighted least-squares fit F: v ≈ v̄ + F(x − x̄).
    field: Mat3,
    /// How far the fit is trusted, 0 to 1: 0 at and below the correction
    /// matrix's determinant [`MIN_CORRECTION_DET`], 1 from twice it.
    weight: f32,
    /// 0 where it was not asked for.
    turbulence: f32,
}

/// The corrected gradient, the least-squares linear fit and the turbulence
/// intensity (module documentation) from the neighbours `near` of the point
/// and their Shepard means of the velocity and of the position relative to
/// the point. The fit is always computed (the wind needs it); the gradient
/// and the turbulence only when `fields` asks for them.
fn linear_part(
    sim: &crate::sim::Sim,
    isa: Isa,
    near: &Near,
    mean_v: Vec3,
    mean_x: Vec3,
    fields: Fields,
) -> Linear {
    let (gradient, turbulence) = (
        fields.contains(Fields::GRADIENT),
        fields.contains(Fields::TURBULENCE),
    );
    let p = sim.params;
    let k = p.kernels;
    // With d = (h² − r²)/h², the poly6 weight is K h⁶ d³ and its gradient at
    // the point 6K h⁴ d² r_j (r_j = x_j − x). The SPH sums take V_j times
    // that with the volume m/ρ0 for every particle: any weights that are the
    // same in both of the gradient's sums keep it exact for a linear field,
    // the volumes differ by well under 1%, and so the correction matrix is
    // ≈ 1 for a full support.
    let scale = 6.0 * k.poly6(0.0) / k.h2 * p.mass / p.rho0;
    // The corrected SPH gradient's sums (a, m), and the weighted least-squares
    // fit's: covariances of velocity and position (c), of position (s), and
    // what the fit's degrees of freedom take (s2, sw, sw2). The correction
    // matrix's determinant weighs the fit: the wind needs m.
    let about = near::About {
        h2: k.h2,
        mean_v,
        mean_x,
    };
    let near::Moments {
        a,
        m,
        c,
        s,
        s2,
        sw,
        sw2,
    } = near::moments(isa, near, &about, gradient, turbulence);
    let (a, mut m) = (a * scale, m * scale);
    let mut s = s;
    if sim.two_d() {
        // The slice has no y extent: the y row and column stay 0.
        m.y_axis.y = 1.0;
        s.y_axis.y = sw;
    }
    let det = m.determinant();
    let none = Linear {
        gradient: Mat3::ZERO,
        field: Mat3::ZERO,
        weight: 0.0,
        turbulence: 0.0,
    };
    if det.is_nan() || det <= MIN_CORRECTION_DET {
        return none;
    }
    let gradient = if gradient {
        a * m.inverse()
    } else {
        Mat3::ZERO
    };
    // Turbulence: the weighted RMS about the least-squares linear field,
    // whose residuals would otherwise read random motion low by the share of
    // it the fit absorbs. For independent velocities of equal variance σ²,
    // E[Σ w e²] = σ² (Σw − Σw²/Σw − tr(S⁻¹ S₂)) exactly.
    let s_inv = s.inverse();
    let fit = c * s_inv;
    if !fit.is_finite() {
        return Linear { gradient, ..none };
    }
    let weight = smoothstep((det - MIN_CORRECTION_DET) / MIN_CORRECTION_DET);
    let turbulence = if turbulence {
        let dof = sw - sw2 / sw - trace(s_inv * s2);
        let sq = near::residuals(isa, near, &about, &fit);
        if dof.is_nan() || dof <= 0.0 || !sq.is_finite() {
            0.0
        } else {
            (sq / dof).sqrt()
        }
    } else {
        0.0
    };
    Linear {
        gradient,
        field: fit,
        weight,
        turbulence,
    }
}

fn trace(m: Mat3) -> f32 {
    m.x_axis.x + m.y_axis.y + m.z_axis.z
}

/// A point of the airframe that feels the wind.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Probe {
    /// World ENU position, m.
    pub position: DVec3,
    /// Reference area this probe stands for, m².
    pub area_m2: f32,
    pub drag_coefficient: f32,
}

/// The probes are read as a group (one query of the grid for all of them,
/// [`Around`]) where they lie within this fraction of the support of their
/// centre: there the group's particles number at most (1.6)³ ≈ 4 times a
/// point's, fewer to test than a query's 125 cells hold.
const GROUP_SPREAD: f32 = 0.5;

impl Domain {
    /// The offset from each of `probes` to their centre (world; in 2D
    /// along x and z only) and how far from the centre, in the fluid's
    /// frame, a probe may lie and pick its neighbours from the group's
    /// particles; `None` where they are too few or too far apart to pay.
    fn probe_group(&self, probes: &[Probe]) -> Option<(impl Fn(DVec3) -> Vec3, f32)> {
        let sim = self.sim().ok()?;
        if probes.len() < 2 || !probes.iter().all(|p| p.position.is_finite()) {
            return None;
        }
        let two_d = sim.two_d();
        let flat = move |p: DVec3| if two_d { DVec3::new(p.x, 0.0, p.z) } else { p };
        let centre = probes.iter().map(|p| flat(p.position)).sum::<DVec3>() / probes.len() as f64;
        // Far apart, or so far out that the centre overflows: not a group.
        let reach = probes
            .iter()
            .map(|p| flat(p.position).distance(centre))
            .try_fold(0.0f64, |most, d| (d <= f64::MAX).then(|| most.max(d)))?
            as f32;
        let h = sim.params.kernels.h;
        // A tenth of the support more: the fluid's frame follows its own
        // ground, so the probes' heights in it differ a little from theirs.
        let to_centre = move |p: DVec3| (centre - flat(p)).as_vec3();
        (reach <= GROUP_SPREAD * h).then_some((to_centre, reach + 0.1 * h))
    }
}

/// Aerodynamic force of the wind on a set of probes.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Force {
    /// Σ ½·ρ·Cd·A·|w − v|·(w − v), N.
    pub force: Vec3,
    /// Σ (position − reference) × force, N·m.
    pub moment: Vec3,
    /// Area-weighted mean wind at the probes, m/s.
    pub mean_wind: Vec3,
}

impl Domain {
    /// Force and moment of the air on `probes` moving with the aircraft at
    /// `velocity` (m/s ENU), about `reference` (world, m). Quadratic drag on
    /// the air velocity relative to each probe.
    pub fn force(&self, probes: &[Probe], velocity: Vec3, reference: DVec3) -> Result<Force> {
        for (name, v) in [
            ("velocity[0]", velocity.x),
            ("velocity[1]", velocity.y),
            ("velocity[2]", velocity.z),
        ] {
            finite(name, v as f64)?;
        }
        finite("reference[0]", reference.x)?;
        finite("reference[1]", reference.y)?;
        finite("reference[2]", reference.z)?;
        // Summed in double precision; a sum that does not fit a float (huge
        // areas, speeds or lever arms) is refused rather than returned as inf.
        let (mut force, mut moment) = (glam::DVec3::ZERO, glam::DVec3::ZERO);
        let mut area = 0.0f64;
        let mut wind_sum = glam::DVec3::ZERO;
        let mut farthest = (0usize, 0.0f64);
        // Probes that lie close together (a wing's, an airframe's) read the
        // fluid particles about them from one query of the grid.
        let group = self.probe_group(probes);
        AROUND.with_borrow_mut(|around| {
            if let Some((_, spread)) = &group {
                around.reset(*spread);
            }
            for (i, p) in probes.iter().enumerate() {
                if !(p.area_m2.is_finite() && p.area_m2 >= 0.0) {
                    return Err(crate::error::Error::invalid(format!(
                        "probes[{i}].area_m2 is {}",
                        p.area_m2
                    )));
                }
                if !(p.drag_coefficient.is_finite() && p.drag_coefficient >= 0.0) {
                    return Err(crate::error::Error::invalid(format!(
                        "probes[{i}].drag_coefficient is {}",
                        p.drag_coefficient
                    )));
                }
                let to_centre = group.as_ref().map(|(to_centre, _)| to_centre(p.position));
                let s = self
                    .sample_in(
                        p.position,
                        Fields::WIND,
                        to_centre.map(|t| (&mut *around, t)),
                    )
                    .map_err(|e| {
                        crate::error::Error::new(e.kind, format!("probes[{i}]: {}", e.message))
                    })?;
                let rel = (s.wind - velocity).as_dvec3();
                let f = rel
                    * (0.5
                        * s.density as f64
                        * p.drag_coefficient as f64
                        * p.area_m2 as f64
                        * rel.length());
                let arm = p.position - reference;
                force += f;
                moment += arm.cross(f);
                let reach = arm.length();
                if reach > farthest.1 {
                    farthest = (i, reach);
                }
                wind_sum += s.wind.as_dvec3() * p.area_m2 as f64;
                area += p.area_m2 as f64;
            }
            Ok(())
        })?;
        let mut out = Force {
            force: force.as_vec3(),
            moment: moment.as_vec3(),
            ..Force::default()
        };
        if !out.force.is_finite() {
            return Err(crate::error::Error::invalid(format!(
                "the force on the probes, {:?} N, is beyond single precision: \
                 their area_m2 and drag_coefficient, or the velocity relative to the air, are too large",
                force.to_array()
            )));
        }
        if !out.moment.is_finite() {
            let (i, arm) = farthest;
            return Err(crate::error::Error::invalid(format!(
                "reference[0..3] is {:?}, {arm:.3e} m from probes[{i}]: the moment about it, \
                 {:?} N·m, is beyond single precision",
                reference.to_array(),
                moment.to_array()
            )));
        }
        if area > 0.0 {
            out.mean_wind = (wind_sum / area).as_vec3();
        }
        Ok(out)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{Config, Dim, HeightField, Set};

    /// Flat ground at 0 m; 10 m spacing, the region 200 m across and high,
    /// the SPH particles displaced by up to 3 m so that the lattice's
    /// symmetry helps nothing; the default flags and `flags`.
    fn domain_with(dim: Dim, flags: crate::Flags) -> Domain {
        let mut cfg = Config::default();
        cfg.dim = dim;
        cfg.flags = cfg.flags.with(flags, true);
        cfg.particle_spacing_m = 10.0;
        cfg.half_extent_x_m = 100.0;
        cfg.half_extent_y_m = 100.0;
        cfg.height_m = 200.0;
        let mut d = Domain::new(cfg).unwrap();
        let flat = HeightField::new(vec![0.0; 4], 2, 2, 4000.0, 4000.0, -2000.0, -2000.0);
        d.load_heightmap(flat.unwrap()).unwrap();
        d.perturb(3.0, 7).unwrap();
        d
    }

    fn domain(dim: Dim) -> Domain {
        domain_with(dim, crate::Flags(0))
    }

    /// Sets every particle's velocity to `field` of its local position.
    fn impose(d: &mut Domain, field: impl Fn(Vec3, usize) -> Vec3) {
        let sim = d.sim_mut().unwrap();
        let f = &mut sim.fluid;
        for i in 0..f.len() {
            f.vel[i] = field(f.pos[i], i);
        }
    }

    fn norm(g: &[f32; 9]) -> f32 {
        g.iter().map(|v| v * v).sum::<f32>().sqrt()
    }

    /// Points inside the SPH region, from 5 m above the ground (a one-sided
    /// support) to the middle of the column.
    fn points(dim: Dim) -> Vec<DVec3> {
        let ys: &[f64] = if dim == Dim::Two {
            &[0.0]
        } else {
            &[-30.0, 0.0, 25.0]
        };
        let mut out = Vec::new();
        for &x in &[-40.0, -5.0, 33.0] {
            for &y in ys {
                for &z in &[5.0, 12.0, 47.0, 100.0] {
                    out.push(DVec3::new(x, y, z));
                }
            }
        }
        out
    }

    /// The force on probes read as a group ([`Around`]) is the one their
    /// own samples give, to the bit: over a slope (the fluid's frame does
    /// not follow the terrain exactly), with and without the boundary
    /// layer's wall function, a group across the lid's fade and across the
    /// wall function's level, one too spread to be grouped, and in 2D.
    #[test]
    fn probes_read_as_a_group_feel_the_force_of_their_own_samples() {
        for (dim, flags) in [
            (Dim::Three, crate::Flags(0)),
            (Dim::Three, crate::Flags::BOUNDARY_LAYER),
            (Dim::Two, crate::Flags(0)),
        ] {
            let mut cfg = Config::default();
            cfg.dim = dim;
            cfg.flags = cfg.flags.with(flags, true);
            cfg.particle_spacing_m = 10.0;
            cfg.half_extent_x_m = 100.0;
            cfg.half_extent_y_m = 100.0;
            cfg.height_m = 150.0;
            let mut d = Domain::new(cfg).unwrap();
            let slope = HeightField::from_fn(81, 81, 50.0, -2000.0, -2000.0, |x, y| {
                0.2 * x + 0.05 * y + 100.0
            });
            d.load_heightmap(slope.unwrap()).unwrap();
            d.perturb(3.0, 7).unwrap();
            impose(&mut d, |p, i| {
                Vec3::new(
                    10.0 + 0.02 * p.z,
                    (i % 7) as f32 - 3.0,
                    0.01 * p.x + (i % 5) as f32,
                )
            });
            let h = d.config().support_radius();
            let ground = d.terrain_height(0.0, 0.0).unwrap();
            let span = |z: f64, across: f64| -> Vec<Probe> {
                (0..32)
                    .map(|k| Probe {
                        position: DVec3::new(
                            (k as f64 - 15.5) / 31.0 * across,
                            3.0 * (k % 3) as f64,
                            ground + z + (k % 4) as f64,
                        ),
                        area_m2: 0.5 + 0.01 * k as f32,
                        drag_coefficient: 0.1,
                    })
                    .collect()
            };
            let lid_top = d.column_top_at(0.0, 0.0).unwrap() - ground;
            let (v, reference) = (
                Vec3::new(25.0, -2.0, 1.0),
                DVec3::new(0.0, 0.0, ground + 60.0),
            );
            let mut grouped = 0;
            for (z, across) in [
                (60.0, 16.0),
                (3.0, 12.0),
                (lid_top - 2.0, 14.0),
                (60.0, 4.0 * h),
            ] {
                let probes = span(z, across);
                grouped += usize::from(d.probe_group(&probes).is_some());
                let got = d.force(&probes, v, reference).unwrap();
                let (mut force, mut moment) = (glam::DVec3::ZERO, glam::DVec3::ZERO);
                for p in &probes {
                    let s = d.sample_fields(p.position, Fields::WIND).unwrap();
                    let rel = (s.wind - v).as_dvec3();
                    let f = rel
                        * (0.5
                            * s.density as f64
                            * p.drag_coefficient as f64
                            * p.area_m2 as f64
                            * rel.length());
                    force += f;
                    moment += (p.position - reference).cross(f);
                }
                assert_eq!(
                    got.force,
                    force.as_vec3(),
                    "{dim:?} {flags:?} at {z} m across {across} m"
                );
                assert_eq!(
                    got.moment,
                    moment.as_vec3(),
                    "{dim:?} {flags:?} at {z} m across {across} m"
                );
            }
            assert_eq!(
                grouped, 3,
                "{dim:?}: the spread span is not grouped, the others are"
            );
            // Probes so far out that their centre or its distances overflow
            // are no group (and the force reads each probe's own sample).
            for far in [[1e308, -1e308], [1e308, 1e308]] {
                let mut probes = span(60.0, 16.0);
                (probes[0].position.x, probes[1].position.x) = (far[0], far[1]);
                assert!(d.probe_group(&probes).is_none(), "{far:?}");
                let _ = d.force(&probes, v, reference);
            }
        }
    }

    #[test]
    fn the_gradient_of_a_linear_shear_flow_is_exact() {
        for dim in [Dim::Three, Dim::Two] {
            let mut d = domain(dim);
            // A shear with a vertical gradient, a rotation and a strain, up to
            // 0.05 1/s (a 10 m/s change over 200 m), about a 12 m/s wind.
            let mut g0 = [0.04, -0.02, 0.05, 0.03, 0.01, -0.04, -0.015, 0.025, 0.02];
            if dim == Dim::Two {
                for (i, v) in g0.iter_mut().enumerate() {
                    if i / 3 == 1 || i % 3 == 1 {
                        *v = 0.0;
                    }
                }
            }
            let base = Vec3::new(12.0, if dim == Dim::Two { 0.0 } else { -3.0 }, 0.5);
            let field = |x: Vec3| {
                let r = [x.x, x.y, x.z];
                let row = |i: usize| (0..3).map(|j| g0[3 * i + j] * r[j]).sum::<f32>();
                base + Vec3::new(row(0), row(1), row(2))
            };
            impose(&mut d, |x, _| field(x));
            for p in points(dim) {
                let s = d.sample(p).unwrap();
                assert_eq!(s.source, Source::Sph, "{dim:?} {p}");
                let err: [f32; 9] = std::array::from_fn(|i| s.gradient[i] - g0[i]);
                // The issue's bound: exact within 5% of the gradient's size.
                assert!(
                    norm(&err) < 0.05 * norm(&g0),
                    "{dim:?} at {p}: gradient {:?}, imposed {g0:?}",
                    s.gradient
                );
                // Nothing but the linear field: no turbulence (f32 rounding
                // of 12 m/s is some 1e-6 m/s).
                assert!(
                    s.turbulence < 1e-3,
                    "{dim:?} at {p}: turbulence {}",
                    s.turbulence
                );
                // The wind is the fit's value at the point: the field there,
                // to the rounding of f32 sums of 12 m/s (1e-5 relative over
                // some 100 neighbours). The Shepard mean, the field at the
                // weighted mean position, is 0.1–0.3 m/s off 5 m up.
                let exact = field(d.sim().unwrap().to_local(p));
                assert!(
                    (s.wind - exact).length() < 2e-3,
                    "{dim:?} at {p}: wind {}, the field there {exact}",
                    s.wind
                );
            }
            // Outside the particles: no gradient, no turbulence.
            let far = d.sample(DVec3::new(0.0, 0.0, 1000.0)).unwrap();
            assert_eq!(
                (far.source, far.gradient, far.turbulence),
                (Source::Global, [0.0; 9], 0.0)
            );
        }
    }

    /// With the boundary layer, points below the lowest particle layer read
    /// the wind at that level scaled by the log law, and the log law's
    /// shear. Imposed: the ring's own profile on every particle, over a
    /// lattice jittered by 3 m. The level's reading is the linear fit
    /// through a profile that curves over the support, a few percent off it
    /// (1.2% in 3D, 3.2% in 2D measured here); the bound is the issue's 5%
    /// on the profile. The particles' own reading at 1 m, which the wall
    /// function replaces, is 27–44% fast here: the air above the point.
    #[test]
    fn below_the_lowest_layer_the_boundary_layer_follows_the_log_law() {
        for dim in [Dim::Three, Dim::Two] {
            let mut d = domain_with(dim, crate::Flags::BOUNDARY_LAYER);
            let p = d.params().unwrap();
            let u = 12.0f32;
            let profile = |z: f32| u * p.wind_factor(z);
            impose(&mut d, |x, _| Vec3::new(profile(x.z), 0.0, 0.0));
            let level = WALL_LEVEL_SPACINGS * 10.0;
            for (x, y) in [(-40.0, -30.0), (-5.0, 0.0), (33.0, 25.0)] {
                let y = if dim == Dim::Two { 0.0 } else { y };
                let at = |z: f32| d.sample(DVec3::new(x, y, z as f64)).unwrap();
                let r = at(level);
                assert_eq!(r.source, Source::Sph);
                for z in [0.5f32, 1.0, 2.0, 3.0, 4.0, 4.99] {
                    let s = at(z);
                    let ratio = p.wind_factor(z) / p.wind_factor(level);
                    // The log law's shape below the level, to f32 rounding.
                    assert!(
                        (s.wind - r.wind * ratio).length() < 1e-5 * u,
                        "{dim:?} ({x}, {y}, {z}): {} against {} × {ratio}",
                        s.wind,
                        r.wind
                    );
                    let shear = r.wind.x * p.log_ref / (z + p.z0) / p.wind_factor(level);
                    assert!((s.gradient[2] - shear).abs() < 1e-5 * shear);
                    assert!(
                        (s.wind.x - profile(z)).abs() < 0.05 * profile(z),
                        "{dim:?} ({x}, {y}, {z}): {} m/s, the log law {}",
                        s.wind.x,
                        profile(z)
                    );
                    assert_eq!((s.source, s.density), (r.source, r.density));
                }
                // At the ground itself the log law's wind is 0.
                assert_eq!(at(0.0).wind, Vec3::ZERO);
            }
        }
    }

    #[test]
    fn turbulence_reads_the_velocity_scale_of_random_motion() {
        for dim in [Dim::Three, Dim::Two] {
            let mut d = domain(dim);
            let h = d.params().unwrap().kernels.h as f64;
            // Points two supports apart, whose neighbours are disjoint, so
            // that their readings are independent; above the ground's layer.
            let ys: Vec<f64> = if dim == Dim::Two {
                vec![0.0]
            } else {
                vec![-h, h]
            };
            let mut pts = Vec::new();
            for x in [-1.5 * h, 0.5 * h] {
                for &y in &ys {
                    for z in [1.5 * h, 3.5 * h, 5.5 * h, 7.5 * h] {
                        pts.push(DVec3::new(x, y, z));
                    }
                }
            }
            // Each SPH particle's velocity: 12 m/s plus a pseudo-random part
            // of RMS 1 m/s per axis in use (uniform in ±√3 m/s), for several
            // seeds.
            let axes: f32 = if dim == Dim::Two { 2.0 } else { 3.0 };
            let expected = axes.sqrt();
            let hash = |i: usize, a: u64| {
                let mut z = (i as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15) ^ a;
                z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
                z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
                ((z ^ (z >> 31)) as f64 / u64::MAX as f64 * 2.0 - 1.0) as f32 * 3f32.sqrt()
            };
            let sets: Vec<Set> = d.particles().unwrap().set.to_vec();
            let mut readings = Vec::new();
            for seed in 0..8u64 {
                impose(&mut d, |_, i| {
                    let y = if dim == Dim::Two {
                        0.0
                    } else {
                        hash(i, 3 * seed + 2)
                    };
                    let noise = Vec3::new(hash(i, 3 * seed + 1), y, hash(i, 3 * seed + 3));
                    Vec3::new(12.0, 0.0, 0.0)
                        + if sets[i] == Set::Sph {
                            noise
                        } else {
                            Vec3::ZERO
                        }
                });
                for &p in &pts {
                    let s = d.sample(p).unwrap();
                    assert_eq!(s.source, Source::Sph, "{dim:?} {p}");
                    readings.push(s.turbulence as f64);
                }
            }
            let n = readings.len() as f64;
            let mean = readings.iter().sum::<f64>() / n;
            let var = readings.iter().map(|r| (r - mean).powi(2)).sum::<f64>() / (n - 1.0);
            let se = (var / n).sqrt();
            println!(
                "{dim:?}: turbulence {mean:.3} ± {se:.3} m/s ({n} readings) for {expected:.3} m/s of noise"
            );
            // Unbiased: within three standard errors of the noise's RMS. The
            // readings are many enough for that to catch the fit's share left
            // in (some 15% low in 3D, 25% in 2D).
            assert!(se < 0.04 * expected as f64, "{dim:?}: standard error {se}");
            assert!(
                (mean - expected as f64).abs() < 3.0 * se,
                "{dim:?}: turbulence {mean} ± {se} m/s for noise of {expected} m/s"
            );
        }
    }
    /// A sample computes only the fields asked for, and what it computes is
    /// the full sample's to the bit: the wind (with its fit), density and
    /// source whatever the mask, the gradient and the turbulence when asked
    /// and 0 when not. Random velocities give every sum its own value; the
    /// points cover the SPH region, the wall function's layer, the fade
    /// across the lid and the ring's edge, the region beyond it and the
    /// ground.
    #[test]
    fn a_sample_computes_only_the_fields_asked_for() {
        for dim in [Dim::Three, Dim::Two] {
            let mut d = domain_with(dim, crate::Flags::BOUNDARY_LAYER);
            impose(&mut d, |x, i| {
                let r = (i as f32 * 0.618_034).fract() - 0.5;
                Vec3::new(12.0 + r, 0.3 * r - 1.0, 0.01 * x.z - 0.2 * r)
            });
            let top = d.sim().unwrap().column().place(Vec2::ZERO).top as f64;
            let mut pts = points(dim);
            pts.extend([
                DVec3::new(0.0, 0.0, 2.0),
                DVec3::new(10.0, 0.0, top + 5.0),
                DVec3::new(120.0, 0.0, 60.0),
                DVec3::new(300.0, 0.0, 60.0),
                DVec3::new(0.0, 0.0, -1.0),
            ]);
            let mut computed = [0usize; 2];
            for p in &pts {
                let all = d.sample(*p).unwrap();
                computed[0] += (all.gradient != [0.0; 9]) as usize;
                computed[1] += (all.turbulence != 0.0) as usize;
                for fields in [
                    Fields::WIND,
                    Fields::GRADIENT,
                    Fields::TURBULENCE,
                    Fields::ALL,
                ] {
                    let s = d.sample_fields(*p, fields).unwrap();
                    let at = format!("{dim:?} {p} {fields:?}");
                    assert_eq!(
                        s.wind.to_array().map(f32::to_bits),
                        all.wind.to_array().map(f32::to_bits),
                        "{at}"
                    );
                    assert_eq!(
                        (s.density.to_bits(), s.source),
                        (all.density.to_bits(), all.source),
                        "{at}"
                    );
                    let gradient = if fields.contains(Fields::GRADIENT) {
                        all.gradient
                    } else {
                        [0.0; 9]
                    };
                    assert_eq!(
                        s.gradient.map(f32::to_bits),
                        gradient.map(f32::to_bits),
                        "{at}"
                    );
                    let turbulence = if fields.contains(Fields::TURBULENCE) {
                        all.turbulence
                    } else {
                        0.0
                    };
                    assert_eq!(s.turbulence.to_bits(), turbulence.to_bits(), "{at}");
                }
                let batch = d.sample_batch_fields(&[*p], Fields::WIND).unwrap();
                assert_eq!(batch[0], d.sample_fields(*p, Fields::WIND).unwrap());
            }
            // The comparison means something only where the full sample has
            // the fields: nearly every point here.
            assert!(
                computed.iter().all(|&n| n + 4 >= pts.len()),
                "{dim:?}: {computed:?} of {}",
                pts.len()
            );
            // Across the ring's outer support radius the particles' sample
            // fades into the undisturbed flow: that path was taken.
            assert_eq!(
                d.sample(DVec3::new(120.0, 0.0, 60.0)).unwrap().source,
                Source::Inflow
            );
            let e = d.sample_fields(pts[0], Fields(4)).unwrap_err();
            assert!(e.message.contains("fields is 0x4"), "{}", e.message);
            let e = d.sample_batch_fields(&[], Fields(8)).unwrap_err();
            assert!(e.message.contains("fields is 0x8"), "{}", e.message);
        }
    }
}
