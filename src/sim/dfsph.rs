//! The DFSPH step (Bender and Koschier 2015, 2017; the order of
//! SPlisHSPlasH's `TimeStepDFSPH::step`), as one recipe ([`substep`]).
//!
//! Pressure is not an equation of state here but what two solves find: one
//! corrects the velocities until the density rate vanishes (the velocity
//! field is divergence-free), the other corrects the predicted velocities
//! until the density they lead to is the rest density. Neither needs a sound
//! speed, so the substep is bound by the flow speed, not the sound speed.
//!
//! Quantities are in normalised density ρ̂ = ρ/ρ0 and rest volumes V = m/ρ0.
//! A solve iterates, for every SPH particle i,
//!
//! - the error e_i: the density rate Σ_j V_j (v_i − v_j)·∇W_ij (divergence),
//!   or ρ̂_i + Δt·rate − 1 (pressure);
//! - s_i = e_i α_i (divergence) or e_i α_i / Δt (pressure), the pressure
//!   over density squared times Δt;
//! - the correction Δv_i = −Σ_j V_j (s_i + s_j) ∇W_ij,
//!
//! until the mean |e| is below the tolerance. The pressure solve starts from
//! half of the last substep's pressure (`WARM_START`). Frozen particles (ring
//! and lid) and ghosts are boundaries: pressure does not move them, they move
//! with their own velocity (ghosts are at rest), and s_j = 0, like the rest
//! pressure the weakly compressible solver gives them. Every pass gathers per
//! particle and the mean is a fixed-chunk sum, so the result does not depend
//! on the number of threads.

use crate::sim::wcsph::{self, chunked_sum, Outcome};
use crate::sim::Sim;
use crate::sph::Set;
use glam::{DVec3, Vec2, Vec3};
use rayon::prelude::*;

/// Jacobi relaxation ω. The diagonal underestimates the system's largest
/// eigenvalues: on the pine scene the first pressure solve diverged at
/// ω = 1 (its error grew 2.5× per iteration), and at ω = 0.5 a solve
/// diverged locally after 6 s; at 0.3 it ran 30 s.
const RELAXATION: f32 = 0.3;

/// Part of the last substep's pressure the pressure solve starts from. On
/// `pine` (12 m/s, 30 substeps after 3, started at every substep): pressure
/// iterations 137 without, 105 at 0.3, 88 at 0.5 and 0.7, 350 at 1 (the
/// whole of it overshoots where the flow has moved on).
const WARM_START: f32 = 0.5;

/// What a solve drives to zero.
#[derive(Clone, Copy)]
enum Solve {
    /// The density rate.
    Divergence,
    /// The density error after a substep of this length, s.
    Density(f32),
}

/// One substep of at most `max_dt`.
pub(crate) fn substep(sim: &mut Sim, max_dt: f64) -> Outcome {
    let tolerance = sim.params.max_density_error as f64;
    // 1. Density, near pressure and the factors α_i, over fluid and ghosts;
    //    with the boundary layer, every particle's height above ground.
    wcsph::density::<true>(sim);
    wcsph::heights(sim);
    // 2. Ghosts: velocity and density from their mirrored interpolation
    //    points; without the boundary layer the lid slips along the top.
    wcsph::slip_lid(sim);
    sim.ghosts.interpolate(&sim.fluid, &sim.params, sim.wall);
    // 3. Divergence solve: the density rate that would make the tolerated
    //    error within one substep.
    ghost_gradient(sim);
    sim.iterations[0] = solve(sim, Solve::Divergence, tolerance / sim.next_dt);
    // 4. Accelerations other than pressure: near pressure, viscosity, body forces.
    let drive = wcsph::wind_drive(sim);
    wcsph::forces::<false>(sim, drive);
    // 5. Time step: Courant on the flow speed, acceleration and viscosity limits.
    let (dt, stable) = wcsph::stable_dt(sim, max_dt);
    sim.next_dt = stable;
    // 6. Predicted velocities.
    kick(sim, dt as f32);
    // 7. Pressure solve: the density the predicted velocities lead to.
    ghost_gradient(sim);
    sim.iterations[1] = solve(sim, Solve::Density(dt as f32), tolerance);
    // 8. Positions from the corrected velocities, with swept terrain collision.
    let mut finite = wcsph::integrate(sim, dt as f32, false);
    // 9. Frozen sets move with the global wind at their stored height above ground.
    let (moved, ok) = wcsph::advect_frozen(sim, dt as f32);
    finite &= ok;
    // 10. Set changes at the inflow threshold; wrap at the footprint's edge;
    //     a move of the centre left to this substep is taken up with them.
    let moved = sim.follow_target(moved);
    sim.exchange_sets(moved);
    // 11. Sort by cell and rebuild the neighbour grid for the new positions.
    sim.fluid.sort(sim.params.kernels.h, sim.region.dim);
    Outcome { dt, finite }
}

/// Relaxed Jacobi on A s = r (A = Gᵀ B G: G the pressure gradient, B the
/// blend weights, Gᵀ the density rate), with the diagonal 1/α: each
/// iteration sets s = ω α r and corrects the velocities by −B G s, until the
/// mean |residual|, as a density error, is at most `tolerance`. Returns the
/// number of corrections.
fn solve(sim: &mut Sim, what: Solve, tolerance: f64) -> u32 {
    // The residual is a density rate; times this, a density error.
    let unit = match what {
        Solve::Divergence => 1.0,
        Solve::Density(dt) => dt as f64,
    };
    // The pressure solve keeps its total, per second, for the next start.
    let keep = match what {
        Solve::Divergence => 0.0,
        Solve::Density(dt) => 1.0 / dt,
    };
    let most = sim.params.max_solver_iterations;
    // The pressure solve starts from a part of the last substep's pressures
    // (the correction they give at this substep's length), unless the
    // predicted velocities need no correction at all: a stale correction
    // keeps disturbing a flow that has settled (started at every substep, a
    // disturbed still column kept 0.24 m/s after 60 s; so, 7.8e-3 m/s).
    let mut warm = match what {
        Solve::Divergence => None,
        Solve::Density(dt) => Some(dt),
    };
    let mut n = 0;
    loop {
        residual(sim, what);
        let err = mean_abs_residual(sim) * unit;
        let done = err.is_nan() || err <= tolerance || n >= most;
        if let Some(dt) = warm.take() {
            let f = &mut sim.fluid;
            let set = &f.set;
            (&mut f.pressure, &mut f.pressure_rate)
                .into_par_iter()
                .enumerate()
                .for_each(|(i, (s, q))| {
                    *q = if done || set[i] != Set::Sph {
                        0.0
                    } else {
                        *q * WARM_START
                    };
                    *s = *q * dt;
                });
            if !done {
                correct(sim);
                continue;
            }
        }
        if done {
            return n;
        }
        let f = &mut sim.fluid;
        let (r, a) = (&f.residual, &f.factor);
        (&mut f.pressure, &mut f.pressure_rate)
            .into_par_iter()
            .enumerate()
            .for_each(|(i, (s, q))| {
                *s = RELAXATION * a[i] * r[i];
                *q += *s * keep;
            });
        correct(sim);
        n += 1;
    }
}

/// Mean |residual| over the SPH set.
fn mean_abs_residual(sim: &mut Sim) -> f64 {
    let f = &mut sim.fluid;
    let mut parts = std::mem::take(&mut f.partial_sums);
    let (set, r) = (&f.set, &f.residual);
    let (sum, n) = chunked_sum(f.len(), &mut parts, |i| {
        if set[i] == Set::Sph {
            (DVec3::new(r[i].abs() as f64, 0.0, 0.0), 1)
        } else {
            (DVec3::ZERO, 0)
        }
    });
    f.partial_sums = parts;
    sum.x / n.max(1) as f64
}

fn kick(sim: &mut Sim, dt: f32) {
    let two_d = sim.two_d();
    let f = &mut sim.fluid;
    let (set, accel) = (&f.set, &f.accel);
    f.vel.par_iter_mut().enumerate().for_each(|(i, v)| {
        if set[i] == Set::Sph {
            *v += accel[i] * dt;
            if two_d {
                v.y = 0.0;
            }
        }
    });
}

/// Σ_j V_j ∇W_ij over each SPH particle's ghost neighbours, into `accel`
/// (free while a solve runs): ghosts neither move nor carry pressure in the
/// solves, so this sum is all they add to every residual and correction, and
/// the solves' passes need no ghost scans.
fn ghost_gradient(sim: &mut Sim) {
    let k = sim.params.kernels;
    let rho0 = sim.params.rho0;
    let f = &mut sim.fluid;
    let (pos, set, close, list) = (&f.pos, &f.set, &f.near_ground, &f.ghost_list);
    let g = &sim.ghosts;
    f.accel.par_iter_mut().enumerate().for_each(|(i, gg)| {
        *gg = Vec3::ZERO;
        if set[i] == Set::Sph && close[i] == 1 {
            list.for_each_of(i, pos[i], &g.pos, k.h2, |j, rij, r2| {
                *gg += k.poly6_grad(rij, r2) * (g.mass[j] / rho0);
            });
        }
    });
}

/// The right-hand side: each SPH particle's density rate Σ_j V_j (v_i −
/// v_j)·∇W_ij (divergence), plus (ρ̂_i − 1)/Δt (pressure); 0 elsewhere.
fn residual(sim: &mut Sim, what: Solve) {
    let p = sim.params;
    let k = p.kernels;
    let vol = p.mass / p.rho0;
    let f = &mut sim.fluid;
    let (pos, vel, set, rho, ghost) = (&f.pos, &f.vel, &f.set, &f.density, &f.accel);
    let list = &f.list;
    f.residual.par_iter_mut().enumerate().for_each(|(i, r)| {
        if set[i] != Set::Sph {
            *r = 0.0;
            return;
        }
        let vi = vel[i];
        let mut rate = 0.0f32;
        list.for_each(pos, i, k.h2, |j, rij, r2| {
            rate += (vi - vel[j]).dot(k.poly6_grad(rij, r2));
        });
        rate = rate * vol + vi.dot(ghost[i]);
        *r = match what {
            Solve::Divergence => rate,
            Solve::Density(dt) => rate + (rho[i] / p.rho0 - 1.0) / dt,
        };
    });
}

/// Δv_i = −B_i G s_i, G s_i = Σ_j V_j (s_i + s_j) ∇W_ij, with s_j = 0 for
/// boundaries; B_i weights every SPH force as the particle enters the region.
fn correct(sim: &mut Sim) {
    let p = sim.params;
    let k = p.kernels;
    let vol = p.mass / p.rho0;
    let c = sim.center_local();
    let region = sim.region;
    let (travel, drift) = (sim.travel, sim.wind_travel);
    let phase = region.phase(travel);
    let f = &mut sim.fluid;
    let (pos, set, s, ghost) = (&f.pos, &f.set, &f.pressure, &f.accel);
    let above = &f.above;
    let list = &f.list;
    f.vel.par_iter_mut().enumerate().for_each(|(i, v)| {
        if set[i] != Set::Sph {
            return;
        }
        let (xi, si) = (pos[i], s[i]);
        let mut gs = Vec3::ZERO;
        list.for_each(pos, i, k.h2, |j, rij, r2| {
            gs += k.poly6_grad(rij, r2) * (si + s[j]);
        });
        gs = gs * vol + ghost[i] * si;
        let at = if p.boundary_layer() {
            region.layer_phase(travel, drift, p.wind_factor(above[i]))
        } else {
            phase
        };
        *v -= gs * region.blend(Vec2::new(xi.x, xi.y) - c, at);
    });
}
