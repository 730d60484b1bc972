//! Wind at a point: kernel-normalised (Shepard) interpolation of the fluid's
//! velocity and density, Σ W(x − x_j) q_j / Σ W(x − x_j) with the poly6
//! kernel over every fluid particle (SPH, ring, lid) within the support, with
//! where the value came from. The particles' masses are equal and their
//! volumes m/ρ_j differ by well under 1%, so the weights leave them out.
//!
//! The fluid stands on [`Domain::fluid_ground`], an envelope of the terrain
//! that is never below it; a point some height above the terrain is read at
//! that height above the fluid's ground, so that the air next to a steep
//! face is the fluid's air next to its ground.

use crate::domain::Domain;
use crate::error::{finite, Result};
use glam::{DVec3, Vec2, Vec3};

/// Where a sample's value came from.
#[repr(u32)]
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Source {
    /// Interpolated from the SPH region.
    Sph = 0,
    /// In the inflow ring: the frozen global wind over the terrain.
    Inflow = 1,
    /// Outside the footprint or above the column: the global wind.
    Global = 2,
    /// Below the terrain surface: wind 0.
    BelowGround = 3,
}

/// The air at one point. Units SI, frame ENU; wind points where the air goes.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sample {
    pub wind: Vec3,
    pub density: f32,
    /// Local turbulence intensity, m/s; 0 while not modelled.
    pub turbulence: f32,
    /// d wind_i / d x_j, row-major; 0 while not modelled.
    pub gradient: [f32; 9],
    pub source: Source,
}

impl Domain {
    /// The wind at many world points: `result[i]` is [`Domain::sample`] of
    /// `points[i]`. The points are queried in the order of the neighbour
    /// grid's cells, so that consecutive queries share cached memory; errors
    /// name the point (`positions[7][2] is NaN`) and come before any query.
    pub fn sample_batch(&self, points: &[DVec3]) -> Result<Vec<Sample>> {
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
            out[i as usize] = self.sample(points[i as usize])?;
        }
        Ok(out)
    }

    /// The wind at a world point (x, y, z), m. In 2D, y is ignored (the slice
    /// through the domain centre).
    pub fn sample(&self, point: DVec3) -> Result<Sample> {
        finite("position[0]", point.x)?;
        finite("position[1]", point.y)?;
        finite("position[2]", point.z)?;
        let sim = self.sim()?;
        let y = if sim.two_d() { sim.anchor.y } else { point.y };
        let ground = sim.terrain.height(point.x, y);
        let agl = point.z - ground;
        // The fluid stands on its own ground, an envelope of the terrain
        // (`Domain::fluid_ground`), in columns that follow it: a point this
        // high above the terrain is read as high above the fluid's ground.
        let fluid_z = sim.ground.height(point.x, y) + agl;
        let local = sim.to_local(DVec3::new(point.x, point.y, fluid_z));
        let rho0 = sim.params.rho0;
        // With the boundary layer, the global wind's profile at this height.
        let factor = sim.params.wind_factor(agl as f32);
        let w = sim.wind;
        let global = Sample {
            wind: Vec3::new(w.x * factor, w.y * factor, w.z),
            density: rho0,
            turbulence: 0.0,
            gradient: [0.0; 9],
            source: Source::Global,
        };
        if point.z < ground {
            return Ok(Sample {
                wind: Vec3::ZERO,
                source: Source::BelowGround,
                ..global
            });
        }
        let rel = Vec2::new(local.x, local.y) - sim.center_local();
        let top = sim.region.column_top();
        let top = sim.params.height(top, top) as f64;
        if !sim.region.in_footprint(rel) || agl > top {
            return Ok(global);
        }
        let f = &sim.fluid;
        let h2 = sim.params.kernels.h2;
        // Weights (h² − r²)³, poly6 without its constant, which cancels;
        // zero beyond the support, so every candidate adds without a branch.
        let (mut sw, mut sr, mut sv) = (0.0f32, 0.0f32, Vec3::ZERO);
        f.grid.for_each_range(local, |range| {
            for j in range {
                let d = (h2 - (local - f.pos[j]).length_squared()).max(0.0);
                let w = d * d * d;
                sw += w;
                sr += w * f.density[j];
                sv += f.vel[j] * w;
            }
        });
        // No particle (next to none) within the support: the global wind.
        if sw <= 1e-6 * h2 * h2 * h2 {
            return Ok(global);
        }
        let source = if sim.region.inside(rel) {
            Source::Sph
        } else {
            Source::Inflow
        };
        Ok(Sample {
            wind: sv / sw,
            density: sr / sw,
            source,
            ..global
        })
    }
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
            let s = self.sample(p.position).map_err(|e| {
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
