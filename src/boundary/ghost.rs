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
//!
//! With each layout comes a [`GroundCalibration`]: the factor that takes the
//! density sums of the lattice near the ground, with these ghosts, to the
//! fill's density, on slopes and curves as over flat ground.

use crate::boundary::{Column, Region};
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
    /// fluid's does (`sim::wcsph::hydrostatic`).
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
    /// The lattice's density sums near the ground, laid with the ghosts.
    pub calibration: GroundCalibration,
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
            + 4 * self.calibration.factor.capacity()
    }

    /// Lays the ghosts under the footprint around `spec.center`, unless the
    /// current layout already covers the same columns in the same frame.
    pub fn lay(&mut self, column: &Column, region: &Region, spec: LayoutSpec) {
        let (terrain, params) = (column.ground, &column.params);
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
        self.calibration = GroundCalibration::new(
            column,
            region,
            spec,
            [i0, i1, j0, j1],
            (&self.pos, &self.mass, &self.grid),
            &self.calibration,
        );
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
                    // (`sim::wcsph::hydrostatic`): the ghost mirrors the rest and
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

/// Per column of the ghosts' lattice and per fluid layer near the ground, the
/// factor that takes the density sum of the lattice as the ring lays it
/// (columns upright, layers at their height above the ground) plus the ghosts
/// to the density the fill gives that layer: rest density, or hydrostatic
/// with gravity.
///
/// Why: the ghosts' masses are calibrated over flat ground, where the bottom
/// layer sums right. Over sloping or curved ground it summed 0.6–1.7% light
/// at a 0.5 slope's foot and in a rounded valley, and the sheared lattice
/// above sums up to 0.5% off, while the frozen ring beside the region keeps
/// the exact pressure: at c = 300 m/s still air fell and sloshed at 3–4 m/s
/// from the fill, and again wherever a moving domain laid its ring on new
/// ground. Multiplying each SPH particle's sum by this factor at its place
/// puts the freshly laid lattice at its own density on any ground, so the
/// ring and the region start, and stay, in balance.
#[derive(Debug, Default)]
pub struct GroundCalibration {
    /// World lattice index of the first column and row, and the frame's
    /// anchor the table was made in.
    start: (i64, i64),
    anchor: DVec2,
    two_d: bool,
    /// Local position of column (i0, j0)'s centre.
    first: Vec2,
    dx: f32,
    cols: usize,
    rows: usize,
    /// Height above ground of each tabulated layer.
    heights: Vec<f32>,
    /// `factor[(row · cols + col) · layers + k]`.
    factor: Vec<f32>,
}

impl GroundCalibration {
    fn new(
        column: &Column,
        region: &Region,
        spec: LayoutSpec,
        [i0, i1, j0, j1]: [i64; 4],
        (gpos, gmass, ggrid): (&[Vec3], &[f32], &CellGrid),
        before: &GroundCalibration,
    ) -> GroundCalibration {
        let (terrain, params) = (column.ground, &column.params);
        let k = params.kernels;
        let dx = region.dx as f64;
        let two_d = region.dim == Dim::Two;
        let top = region.column_top();
        let (cols, rows) = ((i1 - i0 + 1) as usize, (j1 - j0 + 1) as usize);
        let lo = spec.lattice_origin;
        let column_xy = |i: i64, j: i64| {
            let x = lo.x + (i as f64 + 0.5) * dx;
            let y = if two_d {
                spec.anchor.y
            } else {
                lo.y + (j as f64 + 0.5) * dx
            };
            (x, y)
        };
        // The fluid layers the ghosts reach (a layer m spacings up is
        // (m + ½)·n_z·Δ from the surface; on the fluid's ground n_z ≥ 0.89)
        // and above them, at least one, whose factor is the sheared
        // lattice's own and holds higher up: 2·h/Δ + 1 layers.
        let layers = 2 * (k.h / region.dx).ceil() as usize + 1;
        let heights: Vec<f32> = (0..layers)
            .map(|m| params.height((m as f32 + 0.5) * region.dx, top))
            .collect();
        let reach = (k.h as f64 / dx).ceil() as i64;
        let (jr, local) = (if two_d { 0 } else { reach }, |x: f64, y: f64, z: f64| {
            Vec3::new(
                (x - spec.anchor.x) as f32,
                if two_d {
                    0.0
                } else {
                    (y - spec.anchor.y) as f32
                },
                z as f32,
            )
        });
        let mut factor = vec![1.0f32; cols * rows * layers];
        factor
            .par_chunks_mut(layers)
            .enumerate()
            .for_each(|(c, out)| {
                let (i, j) = (i0 + (c % cols) as i64, j0 + (c / cols) as i64);
                if let Some(kept) =
                    before.kept((i, j), spec.anchor, &heights, reach, [i0, i1, j0, j1])
                {
                    out.copy_from_slice(kept);
                    return;
                }
                let (x, y) = column_xy(i, j);
                let ground = terrain.height(x, y);
                for (m, f) in out.iter_mut().enumerate() {
                    let p = local(x, y, ground + heights[m] as f64);
                    let mut sum = 0.0f32;
                    for b in -jr..=jr {
                        for a in -reach..=reach {
                            let (xa, yb) = column_xy(i + a, j + b);
                            // The column's layers as the ring lays them:
                            // the fluid's below its top, the lid's above.
                            let q0 = local(xa, yb, 0.0);
                            let at = column.place(Vec2::new(q0.x, q0.y));
                            let depth = column.mass_depth(&at);
                            let g = at.ground as f64;
                            // The lid continues the column's lattice, as
                            // the ring's lid does (`domain::lid_offset`).
                            let layers = (depth / region.dx - 0.5).ceil().max(0.0);
                            let offset = layers * region.dx - depth;
                            let lid = |m: usize| {
                                let a = (m as f32 + 0.5) * region.dx + offset;
                                at.top as f64 + column.lid_height(a, depth) as f64
                            };
                            let mut layer = 0usize;
                            loop {
                                let agl = (layer as f32 + 0.5) * region.dx;
                                let z = if agl < depth {
                                    g + column.ring_height(agl, depth) as f64
                                } else {
                                    let m = layer - (depth / region.dx + 0.5) as usize;
                                    if m >= region.lid_layers {
                                        break;
                                    }
                                    lid(m)
                                };
                                let q = local(xa, yb, z);
                                if q.z - p.z > k.h {
                                    break;
                                }
                                sum += k.poly6((q - p).length_squared());
                                layer += 1;
                            }
                        }
                    }
                    sum *= params.mass;
                    ggrid.for_each_neighbour(gpos, p, k.h2, |g, _, r2| {
                        sum += gmass[g] * k.poly6(r2);
                    });
                    *f = if sum > 0.0 {
                        let mass_height = (m as f32 + 0.5) * region.dx;
                        let hydrostatic = params.hydrostatic(mass_height, top);
                        let rest = if hydrostatic == 0.0 {
                            params.rho0
                        } else {
                            params.density(hydrostatic)
                        };
                        rest / sum
                    } else {
                        1.0
                    };
                }
            });
        let (x, y) = column_xy(i0, j0);
        GroundCalibration {
            start: (i0, j0),
            anchor: spec.anchor,
            two_d,
            first: Vec2::new(local(x, y, 0.0).x, local(x, y, 0.0).y),
            dx: region.dx,
            cols,
            rows,
            heights,
            factor,
        }
    }

    /// The factors of world column (i, j) if this table holds them for the
    /// same frame and layer heights, and the ghosts they summed are those of
    /// the new layout `range` (i0, i1, j0, j1): the columns within reach of
    /// it that either layout holds are the same. The reach is twice the
    /// kernel's plus one column, since a ghost laid along a steep normal
    /// stands up to a support radius off its column. A layout moved by a
    /// column keeps all but the strips next to its moving edges.
    fn kept(
        &self,
        (i, j): (i64, i64),
        anchor: DVec2,
        heights: &[f32],
        reach: i64,
        [i0, i1, j0, j1]: [i64; 4],
    ) -> Option<&[f32]> {
        if self.anchor != anchor || self.heights != heights {
            return None;
        }
        let r = 2 * reach + 1;
        let (a, b) = (i - self.start.0, j - self.start.1);
        let (old_i1, old_j1) = (
            self.start.0 + self.cols as i64 - 1,
            self.start.1 + self.rows as i64 - 1,
        );
        let same = |v: i64, lo: i64, hi: i64, old_lo: i64, old_hi: i64| {
            v >= old_lo
                && v <= old_hi
                && (v - r).max(lo) == (v - r).max(old_lo)
                && (v + r).min(hi) == (v + r).min(old_hi)
        };
        let rows_same = if self.two_d {
            j == self.start.1
        } else {
            same(j, j0, j1, self.start.1, old_j1)
        };
        if !same(i, i0, i1, self.start.0, old_i1) || !rows_same {
            return None;
        }
        let layers = heights.len();
        let at = (b as usize * self.cols + a as usize) * layers;
        Some(&self.factor[at..at + layers])
    }

    /// The factor at local `(x, y)`, `height` above the fluid's ground:
    /// bilinear between columns, linear between layers, the top layer's
    /// above it and the bottom one's below; 1 before any layout.
    #[inline]
    pub fn at(&self, x: f32, y: f32, height: f32) -> f32 {
        if self.factor.is_empty() {
            return 1.0;
        }
        let n = self.heights.len();
        let cell = |v: f32, count: usize| {
            let u = v.clamp(0.0, (count - 1) as f32);
            let i = (u as usize).min(count.saturating_sub(2));
            (i, u - i as f32)
        };
        let (i, fu) = cell((x - self.first.x) / self.dx, self.cols);
        let (j, fv) = cell((y - self.first.y) / self.dx, self.rows);
        let (m, fz) = {
            let mut m = 0;
            while m + 2 < n && self.heights[m + 1] < height {
                m += 1;
            }
            let (z0, z1) = (self.heights[m], self.heights[m + 1]);
            (m, ((height - z0) / (z1 - z0)).clamp(0.0, 1.0))
        };
        let column = |i: usize, j: usize| {
            let at = (j * self.cols + i) * n + m;
            let (a, b) = (self.factor[at], self.factor[at + 1]);
            a + (b - a) * fz
        };
        let i1 = (i + 1).min(self.cols - 1);
        let j1 = (j + 1).min(self.rows - 1);
        let lo = column(i, j) + (column(i1, j) - column(i, j)) * fu;
        let hi = column(i, j1) + (column(i1, j1) - column(i, j1)) * fu;
        lo + (hi - lo) * fv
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
