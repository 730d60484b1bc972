//! The WCSPH substep of thesis 3.1, as one recipe ([`substep`]), and the
//! passes it shares with the DFSPH step ([`super::dfsph`]).
//!
//! Every pass gathers over neighbours per particle, in the fixed order of the
//! sorted arrays, and every reduction runs in fixed-size chunks summed in
//! order: the result does not depend on the number of threads.

use crate::boundary::{characteristic_pressure, ghost, Place};
use crate::config::PressureKernel;
use crate::sim::{Motion, Sim};
use crate::sph::list::{ListWriter, Room, CHUNK as LIST_CHUNK};
use crate::sph::{Kernels, Params, Set};
use glam::{DVec3, Vec2, Vec3};
use rayon::prelude::*;
use std::sync::atomic::Ordering;

/// What one substep did.
#[derive(Clone, Copy, Debug)]
pub struct Outcome {
    pub dt: f64,
    /// False when a non-finite position or velocity appeared.
    pub finite: bool,
}

/// Chunk size of deterministic reductions.
const CHUNK: usize = 4096;
/// Time over which the lid takes the velocity of the air under it along the
/// top, s ([`slip_lid`]): longer than sound's crossing of a region, shorter
/// than the flow's spin-up.
const LID_SLIP_S: f64 = 10.0;
/// Room of the ghost lists: a chunk of the sorted particles (in layers of
/// altitude) may hold the ground's few layers alone, or none of them (it
/// then holds no room), and what it holds shifts as the flow moves
/// particles between chunks: more than twice the entries leave room for that.
/// The first room is 12 entries per particle: at 8, a chunk of DFSPH's flow
/// over tests/no_alloc.rs's hills (Reynolds number 16) crept past half of it
/// (5336 entries) 15 s into the flow and grew after the warm-up.
const GHOST_ROOM: Room = Room {
    first: 12,
    grow_at: 0.5,
    grow_to: 2.5,
    lazy: true,
};

/// One substep of at most `max_dt` seconds.
pub(crate) fn substep(sim: &mut Sim, max_dt: f64) -> Outcome {
    // 1. Density: poly6 number density over fluid and ghosts (eqs. 39–40),
    //    and the near pressure of the anti-clustering term; with gravity,
    //    the hydrostatic background and the lattice's calibration; with the
    //    boundary layer, every particle's height above ground.
    density::<false>(sim);
    hydrostatic(sim);
    heights(sim);
    // 2. Pressure: Tait equation of state (eq. 38); frozen sets keep theirs.
    //    With gravity, less a level hydrostatic background, whose force the
    //    body forces take exactly.
    pressure(sim);
    // 2b. Open boundary: frozen particles within reach of the SPH set take
    //     the pressure that lets sound leave the region (non-reflecting).
    // 2c. Without the boundary layer the lid slips along the top: it carries
    //     its SPH neighbours' tangential velocity, from the same sums.
    open_boundary(sim);
    // 3. Ghosts: density, pressure and velocity from their mirrored
    //    interpolation points (Marrone 2011).
    sim.ghosts.interpolate(&sim.fluid, &sim.params, sim.wall);
    // 4. Forces: symmetric pressure (eq. 41), near pressure, viscosity
    //    (eq. 44; with the boundary layer its eddy viscosity instead), the
    //    rough wall's stress, body forces; blended in as a particle enters
    //    the region.
    let drive = wind_drive(sim);
    forces::<true>(sim, drive);
    // 5. Time step: sound speed (CFL), acceleration and viscosity limits.
    let (dt, stable) = stable_dt(sim, max_dt);
    sim.next_dt = stable;
    // 6. Integrate the SPH set (symplectic Euler), with swept terrain collision.
    let mut finite = integrate(sim, dt as f32, true);
    // 7. Frozen sets move with the global wind (with the boundary layer, its
    //    profile) at their stored height above the ground (the ring) or
    //    above the top (the lid), carrying the undisturbed flow.
    let (moved, ok) = advect_frozen(sim, dt as f32);
    finite &= ok;
    // 8. Set changes at the inflow threshold; wrap at the footprint's edge;
    //    the ring's columns park what lies above their top and take from
    //    the pool what they need below it; a move of the centre left to
    //    this substep is taken up with the flow's.
    let moved = sim.follow_target(moved);
    sim.exchange_sets(moved);
    // 9. Sort by cell and rebuild the neighbour grid for the new positions.
    sim.fluid.sort(sim.params.kernels.h, sim.region.dim);
    Outcome { dt, finite }
}

/// Density and near pressure of every SPH particle; with `FACTOR` (DFSPH)
/// also the factor α_i = 1 / (|Σ_j V_j ∇W_ij|² + Σ_{j SPH} |V_j ∇W_ij|²)
/// (Bender and Koschier 2017, eq. 9, with normalised density), where frozen
/// particles and ghosts, which pressure does not move, enter the first sum only.
pub(crate) fn density<const FACTOR: bool>(sim: &mut Sim) {
    let p = sim.params;
    let (k, nk) = (p.kernels, p.near);
    let near_on = p.near_k != 0.0;
    let terrain = &sim.ground;
    let anchor = sim.anchor;
    let two_d = sim.two_d();
    // Ghosts lie at least half a spacing below the surface: a particle whose
    // distance from the surface (height above it times n_z, exact for a
    // plane) exceeds the support radius plus one spacing of margin for
    // curvature has none within reach, and skips the ghost scan.
    let ghost_reach = k.h + p.dx;
    let vol = p.mass / p.rho0;
    let f = &mut sim.fluid;
    let n = f.len();
    let (pos, set, list) = (&f.pos, &f.set, &f.list);
    let g = &sim.ghosts;
    g.used
        .par_iter()
        .for_each(|u| u.store(false, Ordering::Relaxed));
    // (density, near pressure, close to the ground, factor) of SPH particle
    // i, listing its ghost neighbours.
    let one = |i: usize, ghosts: &mut ListWriter| -> (f32, f32, u8, f32) {
        let xi = pos[i];
        let (mut d, mut dn) = (0.0f32, 0.0f32);
        let (mut gsum, mut gsq) = (Vec3::ZERO, 0.0f32);
        list.for_each(pos, i, k.h2, |j, rij, r2| {
            d += k.poly6(r2);
            if near_on && j != i && r2 < nk.h2 {
                dn += nk.spiky(r2.sqrt());
            }
            if FACTOR {
                let gj = k.poly6_grad(rij, r2) * vol;
                gsum += gj;
                if set[j] == Set::Sph {
                    gsq += gj.length_squared();
                }
            }
        });
        d *= p.mass;
        dn *= p.mass;
        let (wx, wy) = (anchor.x + xi.x as f64, anchor.y + xi.y as f64);
        let nz = ghost::surface_normal(terrain, wx, wy, two_d).z;
        let ground = terrain.height(wx, wy);
        let gap = (xi.z as f64 - ground) * nz;
        let close = gap < ghost_reach as f64;
        if close {
            g.grid.for_each_neighbour(&g.pos, xi, k.h2, |j, rij, r2| {
                ghosts.push(j);
                if !g.used[j].load(Ordering::Relaxed) {
                    g.used[j].store(true, Ordering::Relaxed);
                }
                d += g.mass[j] * k.poly6(r2);
                if near_on && r2 < nk.h2 {
                    dn += g.mass[j] * nk.spiky(r2.sqrt());
                }
                if FACTOR {
                    gsum += k.poly6_grad(rij, r2) * (g.mass[j] / p.rho0);
                }
            });
        }
        d *= g.calibration.at(xi.x, xi.y, xi.z - ground as f32);
        let denom = gsum.length_squared() + gsq;
        let factor = if denom > 1.0e-12 { 1.0 / denom } else { 0.0 };
        (d, dn * p.near_k, u8::from(close), factor)
    };
    // Per chunk of the lists, so that each chunk's ghost lists are written
    // in order.
    let chunk = |c: usize,
                 rho: &mut [f32],
                 near: &mut [f32],
                 close: &mut [u8],
                 mut factor: Option<&mut [f32]>,
                 mut ghosts: ListWriter| {
        for k in 0..rho.len() {
            let i = c * LIST_CHUNK + k;
            ghosts.next_particle();
            let mut unused = 0.0;
            let factor = factor.as_mut().map_or(&mut unused, |f| &mut f[k]);
            if set[i] == Set::Sph {
                (rho[k], near[k], close[k], *factor) = one(i, &mut ghosts);
            } else {
                near[k] = 0.0;
                if FACTOR {
                    (close[k], *factor) = (0, 0.0);
                }
            }
        }
        ghosts.close();
    };
    let ghost_lists = f.ghost_list.writers(n, GHOST_ROOM);
    let (rho, near, close) = (
        f.density.par_chunks_mut(LIST_CHUNK),
        f.near.par_chunks_mut(LIST_CHUNK),
        f.near_ground.par_chunks_mut(LIST_CHUNK),
    );
    if FACTOR {
        (
            rho,
            near,
            close,
            f.factor.par_chunks_mut(LIST_CHUNK),
            ghost_lists,
        )
            .into_par_iter()
            .enumerate()
            .for_each(|(c, (r, n, cl, fa, g))| chunk(c, r, n, cl, Some(fa), g));
    } else {
        (rho, near, close, ghost_lists)
            .into_par_iter()
            .enumerate()
            .for_each(|(c, (r, n, cl, g))| chunk(c, r, n, cl, None, g));
    }
}

/// With gravity (WCSPH): every fluid particle's background density `hydro`
/// ([`crate::sph::Fluid::hydro`]), the hydrostatic column's at its altitude
/// above the ghosts' datum (the footprint's mean ground height), and every
/// SPH particle's density sum times the initial lattice's calibration at
/// its height above the ground below it ([`Sim::lattice_calibration`]);
/// nothing otherwise. The pressure pass takes the background pressure off
/// and the force pass adds its force, g·ρb/ρ upwards, exactly.
///
/// Why: a pressure that rises by c²ρ0 per unit relative density turns the
/// kernel sums' small errors into large forces. The symmetric pressure
/// gradient of a hydrostatic column on the lattice falls short of ρg by a
/// few per cent (poly6 at h = 2Δ), so the column sagged at once, fastest
/// in the bottom layer; and the compressed lattice sums 0.02% below (2D)
/// or 0.08% above (3D) the hydrostatic density at the foot, which at
/// c = 300 m/s over 200 m is 1–4% of the bottom pressure against the frozen
/// ring's exact one: a jet along the ground at the ring. With the
/// background taken off and the sums calibrated, the column starts, and
/// stays, at rest. The background is level (a function of altitude), as
/// still air's isobars are, so that over steep terrain it adds no sideways
/// force; the frozen sets, which follow the terrain, carry the difference.
pub(super) fn hydrostatic(sim: &mut Sim) {
    let Some(column) = sim.params.column(sim.region.column_top()) else {
        return;
    };
    let (terrain, anchor, rho0) = (&sim.ground, sim.anchor, sim.params.rho0);
    let (calibration, dx) = (&sim.lattice_calibration, sim.region.dx);
    let datum = sim.ghosts.datum;
    let f = &mut sim.fluid;
    let (pos, set) = (&f.pos, &f.set);
    (&mut f.hydro, &mut f.density)
        .into_par_iter()
        .enumerate()
        .for_each(|(i, (hydro, rho))| {
            let x = pos[i];
            *hydro = rho0 * column.density_ratio(x.z - datum);
            if set[i] == Set::Sph {
                let ground = terrain.height(anchor.x + x.x as f64, anchor.y + x.y as f64) as f32;
                *rho *= calibration_at(calibration, x.z - ground, dx);
            }
        });
}

/// The calibration table (height above ground, factor) of the lattice's
/// layers at `height`: linear between layers, the end layers' factor beyond
/// them. The layers lie about `dx` apart (closer with the compression), so
/// the guess from the height is at most a few layers off.
#[inline]
fn calibration_at(table: &[(f32, f32)], height: f32, dx: f32) -> f32 {
    let (Some(first), Some(last)) = (table.first(), table.last()) else {
        return 1.0;
    };
    if height <= first.0 {
        return first.1;
    }
    if height >= last.0 {
        return last.1;
    }
    let mut k = ((height / dx - 0.5) as usize).min(table.len() - 2);
    while k > 0 && table[k].0 > height {
        k -= 1;
    }
    while table[k + 1].0 < height {
        k += 1;
    }
    let ((z0, f0), (z1, f1)) = (table[k], table[k + 1]);
    f0 + (f1 - f0) * (height - z0) / (z1 - z0)
}

/// With the boundary layer, every fluid particle's height above the ground;
/// nothing without it.
pub(super) fn heights(sim: &mut Sim) {
    if !sim.params.boundary_layer() {
        return;
    }
    let column = crate::sim::column_of(
        &sim.ground,
        &sim.top,
        sim.anchor,
        &sim.region,
        &sim.params,
        sim.supply,
        sim.center_local(),
    );
    let f = &mut sim.fluid;
    let (pos, set, agl) = (&f.pos, &f.set, &f.agl);
    f.above.par_iter_mut().enumerate().for_each(|(i, z)| {
        let x = pos[i];
        let p = Vec2::new(x.x, x.y);
        *z = match set[i] {
            Set::Sph | Set::Lid => x.z - column.ground_at(p),
            Set::Ring | Set::Outflow => {
                let at = column.place(p);
                column.ring_height(agl[i], column.mass_depth(&at))
            }
            Set::Parked => 0.0,
        };
    });
}

/// Pressure of every fluid particle: the equation of state's for the SPH
/// set, the frozen one for the frozen sets; with the compressed column less
/// the background pressure at the particle's altitude ([`hydrostatic`]).
pub(super) fn pressure(sim: &mut Sim) {
    let p = sim.params;
    let compressed = p.compressed_column();
    let f = &mut sim.fluid;
    let (set, frozen, hydro) = (&f.set, &f.frozen_pressure, &f.hydro);
    (&mut f.pressure, &f.density)
        .into_par_iter()
        .enumerate()
        .for_each(|(i, (pr, rho))| {
            *pr = match (set[i], compressed) {
                (Set::Sph, false) => p.pressure(*rho),
                (Set::Sph, true) => p.pressure(*rho) - p.pressure(hydro[i]),
                (Set::Parked, _) => 0.0,
                (_, false) => frozen[i],
                (_, true) => frozen[i] - p.pressure(hydro[i]),
            };
        });
}

/// The open boundary's pressures (WCSPH): each ring and lid particle with
/// SPH neighbours takes [`characteristic_pressure`] of its frozen state and
/// of the kernel-weighted mean pressure and velocity of those neighbours;
/// the inward normal is the nearest side's for the ring and the top's
/// (downwards) for the lid. Frozen particles out of the SPH set's reach
/// keep their pressure, as do positions and velocities: the frozen sets
/// still move with the wind. Where the lid slips, its particles take their
/// slip ([`slip_lid`]) from the same kernel-weighted sums, which are the
/// slip's: one gather over the SPH neighbours instead of two.
pub(super) fn open_boundary(sim: &mut Sim) {
    let slips = lid_slips(sim);
    let relax = lid_slip_relaxation(sim);
    let k = sim.params.kernels;
    let impedance = sim.params.rho0 * sim.params.c;
    let (region, c) = (sim.region, sim.center_local());
    let column = crate::sim::column_of(
        &sim.ground,
        &sim.top,
        sim.anchor,
        &sim.region,
        &sim.params,
        sim.supply,
        sim.center_local(),
    );
    let (dx, wind) = (sim.region.dx, sim.wind);
    let (f, places) = (&mut sim.fluid, &sim.places);
    let (pos, vel, set, grid, pr, agl) = (&f.pos, &f.vel, &f.set, &f.grid, &f.pressure, &f.agl);
    let list = &f.list;
    // `accel` is the lid's slipped velocity, scratch until the force pass.
    (&mut f.boundary_pressure, &mut f.accel)
        .into_par_iter()
        .enumerate()
        .for_each(|(i, (out, slipped))| {
            *out = pr[i];
            *slipped = vel[i];
            if set[i] == Set::Sph || !list.reached(i) {
                return;
            }
            let xi = pos[i];
            let (mut w, mut p_in, mut v_in) = (0.0f32, 0.0f32, Vec3::ZERO);
            grid.for_each_neighbour(pos, xi, k.h2, |j, _, r2| {
                if set[j] == Set::Sph {
                    let wj = k.poly6(r2);
                    w += wj;
                    p_in += wj * pr[j];
                    v_in += vel[j] * wj;
                }
            });
            if w <= 0.0 {
                return;
            }
            let p = Vec2::new(xi.x, xi.y);
            let (inward, far) = match set[i] {
                Set::Lid => {
                    let g = column.place_in(places, p).top_gradient;
                    let n = Vec3::new(-g.x, -g.y, 1.0).normalize();
                    if slips {
                        *slipped = slip(vel[i], n, v_in / w, relax);
                    }
                    (-n, vel[i])
                }
                // The air that has left moves on at its own speed; the far
                // field it stands for downstream is the undisturbed flow
                // (`domain::outflow_state`).
                Set::Outflow => {
                    let st = crate::sim::outflow_state(&column, dx, wind, p, agl[i]);
                    (region.inward_normal(p - c).extend(0.0), st.vel)
                }
                _ => (region.inward_normal(p - c).extend(0.0), vel[i]),
            };
            *out = characteristic_pressure(pr[i], p_in / w, far, v_in / w, inward, impedance);
        });
    std::mem::swap(&mut f.pressure, &mut f.boundary_pressure);
    if slips {
        take_slip(f);
    }
}

/// Whether the lid slips along the top ([`slip_lid`]).
fn lid_slips(sim: &Sim) -> bool {
    // With the boundary layer, or a no-slip wall, the lid moves at the
    // undisturbed flow's speed and supplies the momentum the wall takes
    // (following the air under it, a no-slip column slowed as a whole).
    !(sim.params.boundary_layer() || sim.wall == crate::config::Wall::NoSlip)
}

/// The share of the way to its SPH neighbours' velocity along the top that
/// the lid takes in a substep: the substep about to be taken is about the
/// last one's length.
fn lid_slip_relaxation(sim: &Sim) -> f32 {
    (sim.next_dt / LID_SLIP_S).min(1.0) as f32
}

/// A lid particle's velocity `v` after the slip: along the top (normal `n`,
/// upwards) `relax` of the way to its SPH neighbours' mean `v_in`; across
/// it, its own.
#[inline]
fn slip(v: Vec3, n: Vec3, v_in: Vec3, relax: f32) -> Vec3 {
    let along = v - n * v.dot(n);
    let target = v_in - n * v_in.dot(n);
    along + (target - along) * relax + n * v.dot(n)
}

/// The lid's particles take their slipped velocities from the scratch.
fn take_slip(f: &mut crate::sph::Fluid) {
    for i in 0..f.len() {
        if f.set[i] == Set::Lid {
            f.vel[i] = f.accel[i];
        }
    }
}

/// The lid slips: each lid particle within reach of the SPH set takes, along
/// the top, the kernel-weighted mean velocity of its SPH neighbours, relaxed
/// over [`LID_SLIP_S`] (across the top it moves as the top does), so that the
/// lid shapes the flow as a streamline would, without a shear of its own on
/// the air under it. The lid's particles keep that velocity as they move
/// (`advect_frozen`); they start with the undisturbed flow's. `accel` is the
/// scratch (the force pass writes every particle's after this).
///
/// Why: a lid moving at the undisturbed flow's speed along a 300 m top over
/// a 150 m ridge dragged the upper column towards potential flow's speed
/// there (1.17 U over the crest) through the viscosity (75 m²/s at 10 m
/// spacing reaches some 100 m in the air's transit), where the air of a
/// 2000 m column moves at 1.28 U: 150 m above the crest the 300 m column
/// read 4.8% slow against the tall column's, 2.4% with the slip. Taken at
/// once (no relaxation) the slip moved with the sound under the lid, and
/// a wind step's sound left the region more slowly (0.21 of its peak left
/// after six crossings, against 0.16).
pub(super) fn slip_lid(sim: &mut Sim) {
    if !lid_slips(sim) {
        return;
    }
    let relax = lid_slip_relaxation(sim);
    let k = sim.params.kernels;
    let column = crate::sim::column_of(
        &sim.ground,
        &sim.top,
        sim.anchor,
        &sim.region,
        &sim.params,
        sim.supply,
        sim.center_local(),
    );
    let (f, places) = (&mut sim.fluid, &sim.places);
    let (pos, vel, set, grid, list) = (&f.pos, &f.vel, &f.set, &f.grid, &f.list);
    f.accel.par_iter_mut().enumerate().for_each(|(i, out)| {
        if set[i] != Set::Lid {
            return;
        }
        if !list.reached(i) {
            *out = vel[i];
            return;
        }
        let xi = pos[i];
        let (mut w, mut v_in) = (0.0f32, Vec3::ZERO);
        grid.for_each_neighbour(pos, xi, k.h2, |j, _, r2| {
            if set[j] == Set::Sph {
                let wj = k.poly6(r2);
                w += wj;
                v_in += vel[j] * wj;
            }
        });
        *out = if w > 0.0 {
            let g = column.place_in(places, Vec2::new(xi.x, xi.y)).top_gradient;
            let n = Vec3::new(-g.x, -g.y, 1.0).normalize();
            slip(vel[i], n, v_in / w, relax)
        } else {
            vel[i]
        };
    });
    take_slip(f);
}

/// The global wind force: a uniform acceleration that relaxes the mean
/// horizontal SPH velocity towards the global wind times
/// [`Sim::drive_factor`] (the flat ground's layers over those of the
/// region's columns: the region's momentum is that of the wind over flat
/// ground, and the flux through a column that the top makes shallower over
/// a crest is kept, and its speed-up with it). The region's own count is not
/// the measure: relaxing to U times flat count over the SPH set's count drove
/// a region that was losing air faster, and it lost more (6% in 77 s).
pub(super) fn wind_drive(sim: &mut Sim) -> Vec3 {
    if sim.params.drive_rate == 0.0 {
        return Vec3::ZERO;
    }
    let mut parts = std::mem::take(&mut sim.fluid.partial_sums);
    let (f, p) = (&sim.fluid, sim.params);
    let abl = p.boundary_layer();
    // With the boundary layer the target is the profile at each particle's
    // height: the mean of (factor − 1)·wind is added to the global wind.
    let (sum, n) = chunked_sum(f.len(), &mut parts, |i| {
        if f.set[i] != Set::Sph {
            (DVec3::ZERO, 0)
        } else if abl {
            let extra = sim.wind * (p.wind_factor(f.above[i]) - 1.0);
            ((f.vel[i] - extra).as_dvec3(), 1usize)
        } else {
            (f.vel[i].as_dvec3(), 1usize)
        }
    });
    sim.fluid.partial_sums = parts;
    if n == 0 {
        return Vec3::ZERO;
    }
    let mean = (sum / n as f64).as_vec3();
    let target = sim.wind * sim.drive_factor;
    let d = (target - mean) * sim.params.drive_rate;
    Vec3::new(d.x, d.y, 0.0)
}

/// Accelerations of the SPH set: with `PRESSURE` (WCSPH) all of them, over a
/// neighbour scan; without (DFSPH, whose solves add pressure) the others
/// only, over the neighbours the density pass marked.
pub(super) fn forces<const PRESSURE: bool>(sim: &mut Sim, drive: Vec3) {
    if sim.params.boundary_layer() {
        forces_with::<PRESSURE, true>(sim, drive);
    } else {
        forces_with::<PRESSURE, false>(sim, drive);
    }
}

/// [`forces`]; with `EDDY` (the boundary layer) the viscosity of a pair is
/// the mean of the two particles' eddy viscosities κ u* (z + z0), and
/// particles near the ground take the rough wall's stress ([`wall_stress`]).
fn forces_with<const PRESSURE: bool, const EDDY: bool>(sim: &mut Sim, drive: Vec3) {
    let p: Params = sim.params;
    let (k, nk) = (p.kernels, p.near);
    let near_on = p.near_k != 0.0;
    let spiky = p.pressure_kernel == PressureKernel::Spiky;
    let visc_on = (EDDY && p.eddy_rate != 0.0) || p.nu != 0.0;
    let body = drive + Vec3::new(0.0, 0.0, -p.gravity);
    let c = sim.center_local();
    let region = sim.region;
    let (travel, drift) = (sim.travel, sim.wind_travel);
    let phase = region.phase(travel);
    let (terrain, anchor, two_d) = (&sim.ground, sim.anchor, sim.two_d());
    let f = &mut sim.fluid;
    let (pos, vel, set, rho, pr, near, list) = (
        &f.pos,
        &f.vel,
        &f.set,
        &f.density,
        &f.pressure,
        &f.near,
        &f.list,
    );
    let (above, hydro, ghost_list) = (&f.above, &f.hydro, &f.ghost_list);
    let compressed = p.compressed_column();
    let close = &f.near_ground;
    let g = &sim.ghosts;
    f.accel.par_iter_mut().enumerate().for_each(|(i, acc)| {
        if set[i] != Set::Sph {
            *acc = Vec3::ZERO;
            return;
        }
        let (xi, vi, ri) = (pos[i], vel[i], rho[i]);
        let pi = pr[i] / (ri * ri);
        let ni = near[i] / (ri * ri);
        let nu_i = if EDDY {
            p.eddy_viscosity(above[i])
        } else {
            0.0
        };
        let (mut ap, mut av) = (Vec3::ZERO, Vec3::ZERO);
        list.for_each(pos, i, k.h2, |j, rij, r2| {
            if j == i {
                return;
            }
            let r = r2.sqrt();
            let rj2 = rho[j] * rho[j];
            if PRESSURE {
                ap += pressure_grad(&k, spiky, rij, r, r2) * (pi + pr[j] / rj2);
            }
            if near_on && r < nk.h {
                ap += nk.spiky_grad(rij, r) * (ni + near[j] / rj2);
            }
            if visc_on {
                let w = k.visc_laplacian(r) / rho[j];
                let dv = vel[j] - vi;
                if EDDY {
                    let pair = 0.5 * (nu_i + p.eddy_viscosity(above[j]));
                    av += dv * (w * pair);
                } else {
                    av += dv * w;
                }
            }
        });
        ap *= p.mass;
        av *= p.mass;
        if close[i] == 1 {
            // A ghost pair takes the particle's own viscosity.
            let nu_ghost = if EDDY { nu_i } else { 1.0 };
            ghost_list.for_each_of(i, xi, &g.pos, k.h2, |j, rij, r2| {
                let r = r2.sqrt();
                let (mj, rj) = (g.mass[j], g.density[j]);
                if PRESSURE {
                    ap += pressure_grad(&k, spiky, rij, r, r2)
                        * (mj * (pi + g.pressure[j] / (rj * rj)));
                }
                if near_on && r < nk.h {
                    ap += nk.spiky_grad(rij, r) * (mj * ni);
                }
                if visc_on {
                    av += (g.vel[j] - vi) * (mj * k.visc_laplacian(r) * nu_ghost / rj);
                }
            });
        }
        let (visc, at) = if EDDY {
            let wall = if close[i] == 1 {
                wall_stress(&p, terrain, anchor, two_d, xi, above[i], vi)
            } else {
                Vec3::ZERO
            };
            let at = region.layer_phase(travel, drift, p.wind_factor(above[i]));
            (av * (p.rho0 / ri) + wall, at)
        } else {
            (av * (p.nu * p.rho0 / ri), phase)
        };
        let mut a = -ap + visc + body;
        if compressed {
            a.z += p.gravity * hydro[i] / ri;
        }
        *acc = a * region.blend(Vec2::new(xi.x, xi.y) - c, at);
    });
}

/// The rough wall's shear stress on a particle at `x` moving at `v`, as an
/// acceleration: the log law at the particle's distance d from the surface
/// gives the friction velocity u* = κ |v_t| / ln((d + z0)/z0) of its
/// tangential velocity v_t, and the stress ρ u*² is shared among the
/// particles within two spacings of the surface by the weight
/// w(d) = (1 − d/2Δ)/Δ, whose sum over a column of lattice layers
/// (d = Δ/2, 3Δ/2) times Δ is 1: the column takes ρ u*² per unit area.
/// The log law's distance is at least Δ/4, so that a particle pressed onto
/// the surface does not take an unbounded stress. `height` is the
/// particle's height above ground ([`heights`]).
#[inline]
fn wall_stress(
    p: &Params,
    terrain: &crate::terrain::HeightField,
    anchor: glam::DVec2,
    two_d: bool,
    x: Vec3,
    height: f32,
    v: Vec3,
) -> Vec3 {
    let (wx, wy) = (anchor.x + x.x as f64, anchor.y + x.y as f64);
    let n = ghost::surface_normal(terrain, wx, wy, two_d).as_vec3();
    let d = height * n.z;
    let reach = 2.0 * p.dx;
    if d >= reach {
        return Vec3::ZERO;
    }
    let vt = v - n * v.dot(n);
    let speed = vt.length();
    if speed == 0.0 {
        return Vec3::ZERO;
    }
    let log = ((d.max(0.25 * p.dx) + p.z0) / p.z0).ln();
    let u_star = crate::sph::KARMAN * speed / log;
    let weight = (1.0 - d.max(0.0) / reach) / p.dx;
    -vt * (u_star * u_star * weight / speed)
}

/// Kernel gradient of the pressure force: poly6's own gradient (the density
/// kernel's, so that pressure forces derive from the density sum and conserve
/// energy), or the thesis's spiky gradient.
#[inline(always)]
fn pressure_grad(k: &Kernels, spiky: bool, rij: Vec3, r: f32, r2: f32) -> Vec3 {
    if spiky {
        k.spiky_grad(rij, r)
    } else {
        k.poly6_grad(rij, r2)
    }
}

/// The substep to take (at most `max_dt`) and the stable one.
pub(super) fn stable_dt(sim: &Sim, max_dt: f64) -> (f64, f64) {
    let p = sim.params;
    let f = &sim.fluid;
    let (vmax2, amax2) = f
        .vel
        .par_iter()
        .zip(f.accel.par_iter())
        .zip(f.set.par_iter())
        .map(|((v, a), s)| {
            if *s == Set::Sph {
                (v.length_squared(), a.length_squared())
            } else {
                (0.0, 0.0)
            }
        })
        .reduce(|| (0.0, 0.0), |a, b| (a.0.max(b.0), a.1.max(b.1)));
    let dx = p.dx as f64;
    let vmax = (vmax2 as f64).sqrt().max(sim.wind.length() as f64);
    let mut dt = p.courant_dt(vmax);
    let amax = (amax2 as f64).sqrt();
    if amax > 0.0 {
        dt = dt.min(0.25 * (dx / amax).sqrt());
    }
    // With the boundary layer the largest viscosity is the lid's top's.
    let lid_top = sim.deepest + sim.region.lid_layers as f32 * p.dx;
    let nu = p.nu + p.eddy_viscosity(lid_top);
    if nu > 0.0 {
        dt = dt.min(0.125 * dx * dx / nu as f64);
    }
    if !dt.is_finite() || dt <= 0.0 {
        dt = p.courant_dt(0.0);
    }
    (dt.min(max_dt), dt)
}

/// Symplectic Euler for the SPH set (`kick`: velocities from the
/// accelerations first; DFSPH has updated them already), then swept
/// collision with the terrain.
pub(super) fn integrate(sim: &mut Sim, dt: f32, kick: bool) -> bool {
    let terrain = &sim.ground;
    let anchor = sim.anchor;
    let eps = 0.002 * sim.params.dx;
    let two_d = sim.two_d();
    let f = &mut sim.fluid;
    let (set, accel) = (&f.set, &f.accel);
    (&mut f.pos, &mut f.vel)
        .into_par_iter()
        .enumerate()
        .map(|(i, (x, v))| {
            if set[i] != Set::Sph {
                return true;
            }
            if kick {
                *v += accel[i] * dt;
            }
            if two_d {
                v.y = 0.0;
            }
            let x0 = *x;
            let mut x1 = x0 + *v * dt;
            let w0 = DVec3::new(anchor.x + x0.x as f64, anchor.y + x0.y as f64, x0.z as f64);
            let w1 = DVec3::new(anchor.x + x1.x as f64, anchor.y + x1.y as f64, x1.z as f64);
            if let Some(hit) = terrain.sweep(w0, w1) {
                let n = hit.normal.as_vec3();
                let at = hit.point + hit.normal * eps as f64;
                x1 = Vec3::new(
                    (at.x - anchor.x) as f32,
                    (at.y - anchor.y) as f32,
                    at.z as f32,
                );
                let vn = v.dot(n);
                if vn < 0.0 {
                    *v -= n * vn;
                }
            }
            let floor =
                terrain.solid_height(anchor.x + x1.x as f64, anchor.y + x1.y as f64) as f32 + eps;
            if x1.z < floor {
                x1.z = floor;
                if v.z < 0.0 {
                    v.z = 0.0;
                }
            }
            if two_d {
                x1.y = 0.0;
            }
            *x = x1;
            x.is_finite() && v.is_finite()
        })
        .reduce(|| true, |a, b| a && b)
}

/// Moves the frozen sets with the global wind (the ring's layers, with the
/// boundary layer, at the profile's speed at their height; the lid's at the
/// speed at their height over flat ground, so that each layer keeps its
/// lattice), times [`Sim::inflow_supply`], and gives them the undisturbed
/// flow's state where they arrive.
/// Returns how the lattice moved, for the set exchange, and whether every
/// position is finite.
pub(super) fn advect_frozen(sim: &mut Sim, dt: f32) -> (Motion, bool) {
    let before = Motion::none(sim);
    let wind = sim.wind;
    sim.supply = sim.inflow_supply();
    let step = Vec2::new(wind.x, wind.y) * (dt * sim.supply);
    sim.travel += step.as_dvec2();
    sim.wind_travel += step.as_dvec2();
    let (params, dx) = (sim.params, sim.region.dx);
    let flat = sim.region.column_top();
    let (region, c, capacity) = (sim.region, sim.center_local(), sim.column_capacity);
    let phase = region.phase(sim.travel);
    let reach = params.kernels.h;
    let bl = params.boundary_layer();
    let column = crate::sim::column_of(
        &sim.ground,
        &sim.top,
        sim.anchor,
        &sim.region,
        &sim.params,
        sim.supply,
        sim.center_local(),
    );
    // Without the boundary layer a column's frozen particles move alike and
    // share their places (`boundary::PlaceTable`).
    let places = &mut sim.places;
    let f = &mut sim.fluid;
    if bl {
        places.clear();
    } else {
        places.begin(&region, c, sim.anchor);
        let (pos, set, agl) = (&f.pos, &f.set, &f.agl);
        let next = |i: usize| frozen_move(&params, step, flat, set[i], agl[i], pos[i]).1;
        (0..f.len()).into_par_iter().for_each(|i| {
            if set[i] == Set::Ring || set[i] == Set::Lid {
                places.claim(next(i), i);
            }
        });
        places.finish(&column, next);
    }
    let places = &*places;
    let set = &f.set;
    let ok = (
        &mut f.pos,
        &mut f.vel,
        &mut f.density,
        &mut f.frozen_pressure,
        &mut f.agl,
    )
        .into_par_iter()
        .enumerate()
        .map(|(i, (x, v, rho, fp, agl))| {
            let s = set[i];
            if s == Set::Sph || s == Set::Parked {
                return true;
            }
            if s == Set::Outflow {
                // The air that has left the region goes on with the
                // undisturbed flow (which it carries), at its height above
                // the ground.
                let p = Vec2::new(x.x, x.y) + Vec2::new(v.x, v.y) * dt;
                let st = crate::sim::outflow_state(&column, dx, wind, p, *agl);
                *v = st.vel;
                *x = Vec3::new(p.x, p.y, st.z);
                *rho = st.density;
                *fp = st.pressure;
                return x.is_finite();
            }
            let (moved, p) = frozen_move(&params, step, flat, s, *agl, *x);
            let from = Vec2::new(x.x, x.y);
            let at = column.place_in(places, p);
            if s == Set::Lid {
                // Over the ring the lid continues the ring's lattice (on
                // every side: a moving domain sweeps downwind ring columns
                // into the region too); over the region it sheds that
                // offset as it goes. Within a support radius of the region
                // a lid that has shed it keeps shedding: the air under it
                // is the air that left the region, off the lattice, and the
                // SPH air at the region's edge feels it.
                let rel = p - c;
                let layer = crate::sim::lid_layer(*agl, dx);
                let lattice_on =
                    |at: &Place| layer + crate::sim::lid_offset(&column, at, dx, capacity);
                let shed = |agl: f32| {
                    let relax =
                        (-moved.length() / (crate::sim::LID_RELAXATION_SPACINGS * dx)).exp();
                    layer + (agl - layer) * relax
                };
                *agl = if region.inside_at(rel, phase) {
                    shed(*agl)
                } else if region.inside_by_margin(rel, phase, reach) {
                    lattice_on(&at)
                } else if (*agl - lattice_on(&column.place(from))).abs() < 1e-3 * dx {
                    // Near the region, with the boundary layer, a lid does
                    // not drop a layer where its column's lattice loses one:
                    // each layer crosses into the region on its own
                    // schedule, so the column's top particle may already be
                    // SPH air, and the lid would land on it. It sheds the
                    // offset instead. (Without the boundary layer the column
                    // and its lid cross together.)
                    let next = lattice_on(&at);
                    if !bl || next > *agl - 0.5 * dx {
                        next
                    } else {
                        shed(*agl)
                    }
                } else {
                    shed(*agl)
                };
            }
            let st = crate::sim::frozen_state_at(&column, &at, dx, wind, s, p, *agl);
            *x = Vec3::new(p.x, p.y, st.z);
            *v = if s == Set::Lid && !params.boundary_layer() {
                // The lid keeps the velocity along the top that it has taken
                // from the air under it (`slip_lid`); across it, the top's.
                let g = at.top_gradient;
                let n = Vec3::new(-g.x, -g.y, 1.0).normalize();
                *v - n * v.dot(n) + n * st.vel.dot(n)
            } else {
                st.vel
            };
            *rho = st.density;
            *fp = st.pressure;
            x.is_finite()
        })
        .reduce(|| true, |a, b| a && b);
    let moved = Motion {
        advected: step,
        ..before
    };
    (moved, ok)
}

/// A ring or lid particle's move in a substep whose step at the global
/// wind is `step`, and where it lands, from `x` with stored height `agl`
/// (over the flat ground's top `flat`): its layer's speed at its height.
#[inline]
fn frozen_move(
    params: &Params,
    step: Vec2,
    flat: f32,
    set: Set,
    agl: f32,
    x: Vec3,
) -> (Vec2, Vec2) {
    let kinematic = if set == Set::Lid {
        params.height(flat + agl, flat)
    } else {
        params.height(agl, flat)
    };
    let moved = step * params.wind_factor(kinematic);
    (moved, Vec2::new(x.x, x.y) + moved)
}

/// Sum of `f(i)` over 0..n in fixed chunks, added in order: the same result
/// for any number of threads. `parts` is scratch (no allocation once grown).
pub(crate) fn chunked_sum(
    n: usize,
    parts: &mut Vec<(DVec3, usize)>,
    f: impl Fn(usize) -> (DVec3, usize) + Sync,
) -> (DVec3, usize) {
    parts.clear();
    parts.resize(n.div_ceil(CHUNK), (DVec3::ZERO, 0));
    parts.par_iter_mut().enumerate().for_each(|(c, out)| {
        let mut acc = (DVec3::ZERO, 0usize);
        for i in c * CHUNK..((c + 1) * CHUNK).min(n) {
            let (v, k) = f(i);
            acc.0 += v;
            acc.1 += k;
        }
        *out = acc;
    });
    parts
        .iter()
        .fold((DVec3::ZERO, 0), |a, b| (a.0 + b.0, a.1 + b.1))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::{Config, Dim, Flags};
    use crate::terrain::HeightField;

    /// Over flat ground, a column of lattice layers moving at the log law's
    /// speeds takes the stress ρ u*² per unit area: Σ ρ V_k a_k / area
    /// over the layers equals ρ u*² to rounding, whatever the speed.
    #[test]
    fn the_rough_wall_takes_the_log_laws_stress() {
        let mut cfg = Config::default();
        cfg.dim = Dim::Two;
        cfg.particle_spacing_m = 5.0;
        cfg.flags = cfg.flags.with(Flags::BOUNDARY_LAYER, true);
        let p = Params::new(&cfg);
        let flat = HeightField::new(vec![0.0; 4], 2, 2, 1000.0, 1000.0, -500.0, -500.0).unwrap();
        let (dx, z0) = (p.dx, p.z0);
        for u_star in [0.2f32, 0.7, 1.5] {
            let mut stress = 0.0f32;
            for k in 0..6 {
                let z = (k as f32 + 0.5) * dx;
                let u = u_star / crate::sph::KARMAN * ((z + z0) / z0).ln();
                let a = wall_stress(
                    &p,
                    &flat,
                    glam::DVec2::ZERO,
                    true,
                    Vec3::new(0.0, 0.0, z),
                    z,
                    Vec3::new(u, 0.0, 0.0),
                );
                assert_eq!((a.y, a.z), (0.0, 0.0));
                // ρ V a per unit area (2D: V = Δ² per unit depth, over a
                // column Δ wide), over ρ.
                stress -= a.x * dx;
            }
            let want = u_star * u_star;
            assert!(
                (stress - want).abs() < 1e-5 * want,
                "u* {u_star}: {stress} against {want}"
            );
        }
    }
}
