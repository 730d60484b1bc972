//! Fixed ghost particles under the terrain (thesis 3.2, after Marrone et al.
//! 2011).
//!
//! Ghosts are laid once per footprint position on columns of a world-fixed
//! lattice (aligned with the fluid's initial lattice), under the SPH region and
//! the ring, in layers down to at least one support radius below the surface.
//! When the domain moves, the columns it leaves are dropped and those it
//! reaches are laid on the terrain there, so ghosts follow the terrain and
//! never move relative to it.
//!
//! Layout: the thesis stacks ghosts vertically on the horizontal lattice; on a
//! slope their spacing along the surface grows as 1/cos θ (1.41 Δ at 45°),
//! and the gaps between them cause friction. Here each ghost is laid along the
//! terrain normal from its foot point, and a column whose slope would stretch
//! the spacing along the surface beyond ~1.15 Δ is split into s × s
//! sub-columns (s along x only in 2D). The fluid's columns stand vertically,
//! so across a slope its layers are n_z·Δ apart; the ghost layers continue
//! them at that spacing (at least Δ/2). Each ghost's mass is the particle
//! mass times the volume it stands for relative to a lattice cell,
//! max(n_z, ½)/(s^(d−1)·n_z), so density sums stay right on any slope. Under
//! a sharp convex edge one face's normal passes close under the other face,
//! or out of the ground: no ghost is laid less than its own depth below the
//! ground straight above it.
//!
//! Each substep a ghost takes its properties from its interpolation point,
//! its mirror image across the surface inside the fluid (Shepard interpolation
//! over the fluid particles): density and pressure (plus the hydrostatic
//! difference when gravity is on), and the velocity with its normal component
//! reversed (free slip) or all of it reversed (no slip).

use crate::boundary::Region;
use crate::config::{Dim, GhostLayout, Wall};
use crate::sph::{CellGrid, Fluid, Params};
use crate::terrain::HeightField;
use glam::{DVec2, Vec2, Vec3};
use rayon::prelude::*;
use std::sync::atomic::{AtomicBool, Ordering};

/// Finest subdivision of one column.
const MAX_SUBDIVISION: usize = 16;
/// Coarsest subdivision of one column in the normal layout. Fluid sliding
/// over ghosts on the particle lattice sees its density ripple by 0.6% (2D) /
/// 0.5% (3D) with period Δ, a forcing that disturbs every moving flow; with
/// two sub-columns per spacing the ripple is 0.04% / 0.014%.
const MIN_SUBDIVISION: usize = 2;

#[derive(Debug, Default)]
pub struct Ghosts {
    pub pos: Vec<Vec3>,
    /// Interpolation point: the ghost mirrored across the surface.
    pub mirror: Vec<Vec3>,
    /// Upward unit normal of the surface at the ghost's foot point.
    pub normal: Vec<Vec3>,
    /// Foot point on the surface.
    pub foot: Vec<Vec3>,
    pub mass: Vec<f32>,
    /// WCSPH with gravity only (empty otherwise): the background pressure
    /// at the ghost's altitude, the part its `pressure` leaves out, as the
    /// fluid's does ([`crate::sph::solver::hydrostatic`]).
    pub background: Vec<f32>,
    /// Altitude of the background's ground: the mean height of the ghosts'
    /// foot points, set with the layout.
    pub datum: f32,
    pub density: Vec<f32>,
    pub pressure: Vec<f32>,
    pub vel: Vec<Vec3>,
    /// Whether an SPH particle had the ghost within reach in this substep's
    /// density pass (set there); only those are interpolated, and only
    /// those are read by the force pass, which has the same neighbours.
    pub used: Vec<AtomicBool>,
    pub grid: CellGrid,
    /// World column range and anchor the current layout was made for.
    laid_for: Option<(i64, i64, i64, i64, DVec2)>,
    perm: Vec<u32>,
    scratch_v: Vec<Vec3>,
    scratch_f: Vec<f32>,
}

/// What the layout depends on besides the terrain.
#[derive(Clone, Copy, Debug)]
pub struct LayoutSpec {
    pub layout: GhostLayout,
    /// World position of the lattice's column origin (columns at origin + (i+½)Δ).
    pub lattice_origin: DVec2,
    /// World position of the local frame's origin.
    pub anchor: DVec2,
    /// Domain centre, world.
    pub center: DVec2,
}

impl Ghosts {
    pub fn len(&self) -> usize {
        self.pos.len()
    }

    pub fn is_empty(&self) -> bool {
        self.pos.is_empty()
    }

    /// Lays the ghosts under the footprint around `spec.center`, unless the
    /// current layout already covers the same columns in the same frame.
    /// Heap memory held, bytes.
    pub fn heap_bytes(&self) -> usize {
        12 * (self.pos.capacity()
            + self.mirror.capacity()
            + self.normal.capacity()
            + self.foot.capacity()
            + self.vel.capacity()
            + self.scratch_v.capacity())
            + 4 * (self.mass.capacity()
                + self.background.capacity()
                + self.density.capacity()
                + self.pressure.capacity()
                + self.perm.capacity()
                + self.scratch_f.capacity())
            + self.used.capacity()
            + self.grid.heap_bytes()
    }

    pub fn lay(
        &mut self,
        terrain: &HeightField,
        region: &Region,
        params: &Params,
        spec: LayoutSpec,
    ) {
        let dx = region.dx as f64;
        let margin = dx;
        let lo = spec.lattice_origin;
        let range = |c: f64, o: f64, f: f64| {
            let a = ((c - f - margin - o) / dx - 0.5).floor() as i64;
            let b = ((c + f + margin - o) / dx - 0.5).ceil() as i64;
            (a, b)
        };
        let (i0, i1) = range(spec.center.x, lo.x, region.foot.x as f64);
        let (j0, j1) = match region.dim {
            Dim::Three => range(spec.center.y, lo.y, region.foot.y as f64),
            Dim::Two => (0, 0),
        };
        let key = (i0, i1, j0, j1, spec.anchor);
        if self.laid_for == Some(key) {
            return;
        }
        self.laid_for = Some(key);

        let h = params.kernels.h as f64;
        let layers = (h / dx + 0.5).ceil() as usize;
        let two_d = region.dim == Dim::Two;
        let kappa = match spec.layout {
            GhostLayout::Normal => mass_calibration(params, layers, MIN_SUBDIVISION),
            GhostLayout::Vertical => 1.0,
        };
        self.pos.clear();
        self.mirror.clear();
        self.normal.clear();
        self.foot.clear();
        self.mass.clear();
        self.background.clear();
        let compressed = params.compressed_column();
        for j in j0..=j1 {
            for i in i0..=i1 {
                let cx = lo.x + (i as f64 + 0.5) * dx;
                let cy = if two_d {
                    spec.anchor.y
                } else {
                    lo.y + (j as f64 + 0.5) * dx
                };
                let s = match spec.layout {
                    GhostLayout::Vertical => 1,
                    GhostLayout::Normal => {
                        let nz = surface_normal(terrain, cx, cy, two_d).z;
                        ((1.0 / nz - 0.15).ceil() as usize).clamp(MIN_SUBDIVISION, MAX_SUBDIVISION)
                    }
                };
                let sy = if two_d { 1 } else { s };
                for b in 0..sy {
                    for a in 0..s {
                        let fx = cx + ((a as f64 + 0.5) / s as f64 - 0.5) * dx;
                        let fy = if two_d {
                            cy
                        } else {
                            cy + ((b as f64 + 0.5) / s as f64 - 0.5) * dx
                        };
                        let n = surface_normal(terrain, fx, fy, two_d);
                        let f = glam::DVec3::new(fx, fy, terrain.height(fx, fy));
                        // The fluid's columns stand vertically, so over a
                        // slope its layers parallel to the ground are Δ·n_z
                        // apart: the normal layout's layers continue them at
                        // that spacing (at least Δ/2, which bounds the count
                        // on walls), down to one support radius, each ghost
                        // standing for its share of the volume.
                        let (offset, step, column_layers, weight) = match spec.layout {
                            GhostLayout::Normal => {
                                let step = n.z.max(0.5);
                                (
                                    n,
                                    step,
                                    (h / (dx * step) + 0.5).ceil() as usize,
                                    step / ((s * sy) as f64 * n.z),
                                )
                            }
                            GhostLayout::Vertical => (glam::DVec3::Z, 1.0, layers, 1.0),
                        };
                        for k in 0..column_layers {
                            // In a compressed column the ghosts continue the
                            // fluid's hydrostatic spacing below the ground.
                            let depth = (k as f64 + 0.5) * dx;
                            let depth = -params.height(-depth as f32, region.column_top()) as f64;
                            let along = depth * step;
                            let g = f - offset * along;
                            // Near a steep convex edge the normal passes close
                            // under the far face, or leaves the ground: a ghost
                            // there would crowd the fluid on that face. On a
                            // plane a ghost is along/n_z under the ground.
                            if terrain.height(g.x, g.y) - g.z < 0.999 * along {
                                continue;
                            }
                            let m = g + n * (2.0 * (f - g).dot(n));
                            let local = |p: glam::DVec3| {
                                Vec3::new(
                                    (p.x - spec.anchor.x) as f32,
                                    if two_d {
                                        0.0
                                    } else {
                                        (p.y - spec.anchor.y) as f32
                                    },
                                    p.z as f32,
                                )
                            };
                            self.pos.push(local(g));
                            self.mirror.push(local(m));
                            self.foot.push(local(f));
                            self.normal.push(n.as_vec3());
                            self.mass.push(params.mass * (weight * kappa) as f32);
                        }
                    }
                }
            }
        }
        let n = self.pos.len();
        self.datum = if n == 0 {
            0.0
        } else {
            (self.foot.iter().map(|f| f.z as f64).sum::<f64>() / n as f64) as f32
        };
        if let Some(column) = params.column(region.column_top()) {
            let (rho0, datum) = (params.rho0, self.datum);
            self.background.extend(
                self.pos
                    .iter()
                    .map(|g| params.pressure(rho0 * column.density_ratio(g.z - datum))),
            );
        }
        self.density.clear();
        self.density.resize(n, params.rho0);
        self.pressure.clear();
        self.pressure.resize(n, 0.0);
        self.vel.clear();
        self.vel.resize(n, Vec3::ZERO);
        self.used.clear();
        self.used.resize_with(n, || AtomicBool::new(true));
        self.grid
            .build(&self.pos, params.kernels.h, two_d, &mut self.perm);
        let perm = &self.perm;
        crate::sph::grid::permute(&mut self.pos, perm, &mut self.scratch_v);
        crate::sph::grid::permute(&mut self.mirror, perm, &mut self.scratch_v);
        crate::sph::grid::permute(&mut self.foot, perm, &mut self.scratch_v);
        crate::sph::grid::permute(&mut self.normal, perm, &mut self.scratch_v);
        crate::sph::grid::permute(&mut self.mass, perm, &mut self.scratch_f);
        if compressed {
            crate::sph::grid::permute(&mut self.background, perm, &mut self.scratch_f);
            // Until the first interpolation: the hydrostatic profile
            // continued below the ground, as the interpolation gives it at rest.
            for (rho, &b) in self.density.iter_mut().zip(&self.background) {
                *rho = params.density(b);
            }
        }
    }

    /// Forgets the layout, so the next `lay` lays anew.
    pub fn invalidate(&mut self) {
        self.laid_for = None;
    }

    /// Gives every ghost the properties at its interpolation point.
    pub fn interpolate(&mut self, fluid: &Fluid, params: &Params, wall: Wall) {
        let k = params.kernels;
        let m = params.mass;
        let (pos, vel, rho, pr) = (&fluid.pos, &fluid.vel, &fluid.density, &fluid.pressure);
        let grid = &fluid.grid;
        let background = &self.background;
        let compressed = params.compressed_column();
        let mirror = &self.mirror;
        let gpos = &self.pos;
        let normal = &self.normal;
        let used = &self.used;
        let p = *params;
        (&mut self.density, &mut self.pressure, &mut self.vel)
            .into_par_iter()
            .enumerate()
            .for_each(|(g, (rho_g, p_g, v_g))| {
                if !used[g].load(Ordering::Relaxed) {
                    return;
                }
                let xm = mirror[g];
                let (mut sw, mut sr, mut sv, mut sp) = (0.0f32, 0.0f32, Vec3::ZERO, 0.0f32);
                grid.for_each_neighbour(pos, xm, k.h2, |j, _, r2| {
                    let w = k.poly6(r2);
                    let vol = m / rho[j];
                    sw += vol * w;
                    sr += m * w;
                    sv += vel[j] * (vol * w);
                    if compressed {
                        sp += pr[j] * (vol * w);
                    }
                });
                let (rho_m, v_m, p_m) = if sw > 0.1 {
                    (sr / sw, sv / sw, sp / sw)
                } else {
                    (p.rho0, Vec3::ZERO, 0.0)
                };
                let (pressure, density) = if compressed {
                    // The fluid's pressures leave out the hydrostatic part
                    // (`solver::hydrostatic`): the ghost mirrors the rest and
                    // has the hydrostatic density at its own height.
                    (p_m, p.density(p_m + background[g]))
                } else if p.gravity != 0.0 {
                    let pressure = p.pressure(rho_m) + rho_m * p.gravity * (xm.z - gpos[g].z);
                    (pressure, p.density(pressure))
                } else {
                    (p.pressure(rho_m), rho_m)
                };
                let n = normal[g];
                *rho_g = density;
                *p_g = pressure;
                *v_g = match wall {
                    Wall::FreeSlip => v_m - n * (2.0 * v_m.dot(n)),
                    Wall::NoSlip => -v_m,
                };
            });
    }
}

/// Factor on ghost masses so that, over flat ground, a fluid particle of the
/// bottom layer gets the same ghost contribution from `s`-fold subdivided
/// ghost layers (averaged over horizontal offsets, as the fluid slides) as
/// from layers on its own lattice, where the particle mass is calibrated.
pub fn mass_calibration(params: &Params, layers: usize, s: usize) -> f64 {
    let k = params.kernels;
    let dx = params.dx as f64;
    let reach = (k.h as f64 / dx).ceil() as i64 + 1;
    let three = params.dim == Dim::Three;
    let w = |x: f64, y: f64, z: f64| k.poly6((x * x + y * y + z * z) as f32) as f64;
    let (mut lattice, mut sub) = (0.0, 0.0);
    let offsets = 8;
    for layer in 0..layers {
        let z = (0.5 + layer as f64 + 0.5) * dx;
        for i in -reach..=reach {
            let jr = if three { -reach..=reach } else { 0..=0 };
            for j in jr {
                lattice += w(i as f64 * dx, j as f64 * dx, z);
                for o in 0..offsets {
                    let d = o as f64 / offsets as f64;
                    for a in 0..s {
                        let x = (i as f64 + d + (a as f64 + 0.5) / s as f64 - 0.5) * dx;
                        if three {
                            for b in 0..s {
                                let y = (j as f64 + d + (b as f64 + 0.5) / s as f64 - 0.5) * dx;
                                sub += w(x, y, z) / (s * s * offsets) as f64;
                            }
                        } else {
                            sub += w(x, 0.0, z) / (s * offsets) as f64;
                        }
                    }
                }
            }
        }
    }
    lattice / sub
}

/// Upward unit normal of the terrain; in 2D, of the x–z profile only.
pub fn surface_normal(terrain: &HeightField, x: f64, y: f64, two_d: bool) -> glam::DVec3 {
    let (gx, gy) = terrain.gradient(x, y);
    let gy = if two_d { 0.0 } else { gy };
    glam::DVec3::new(-gx, -gy, 1.0).normalize()
}

/// Horizontal gradient of the terrain at a local point; in 2D, y is ignored.
pub fn terrain_gradient(terrain: &HeightField, anchor: DVec2, p: Vec2, two_d: bool) -> Vec2 {
    let (gx, gy) = terrain.gradient(anchor.x + p.x as f64, anchor.y + p.y as f64);
    Vec2::new(gx as f32, if two_d { 0.0 } else { gy as f32 })
}
