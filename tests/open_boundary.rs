//! The open boundary lets sound leave the region. A wind that changes at
//! once sends a compression into the region from upstream and a
//! rarefaction from downstream; they must cross it and leave through the
//! ring, not bounce between its sides (`boundary::characteristic_pressure`).

mod common;

use common::*;
use glam::Vec3;
use windsph::{Config, Dim, Domain, Flags, Set};

/// RMS of the SPH densities' relative deviation from rest, and the SPH
/// particles' mean velocity along x.
fn rms_and_mean_u(d: &Domain, rest: f64) -> (f64, f64) {
    let p = d.particles().unwrap();
    let (mut s2, mut u, mut n) = (0.0, 0.0, 0usize);
    for i in 0..p.pos.len() {
        if p.set[i] == Set::Sph {
            let e = p.density[i] as f64 / rest - 1.0;
            s2 += e * e;
            u += p.vel[i].x as f64;
            n += 1;
        }
    }
    ((s2 / n as f64).sqrt(), u / n as f64)
}

/// 2D, flat ground, a 400 m region 100 m deep at 10 m spacing, sound at
/// c = 150 m/s (10 × `max_wind_mps`): one crossing of the region takes
/// T = 400/150 = 2.7 s. The wind drive is off, so that only the boundaries
/// move the air. The wind steps from 10 to 12 m/s; the fronts it sends in
/// carry δρ/ρ of order δu/c ≈ 1%.
///
/// - Six crossings later the density's RMS deviation (mean over 6–8 T)
///   is at most a fifth of its peak over the first two crossings. A
///   boundary that returns sound keeps it in the region: the frozen ring
///   and lid keeping their pressure left 0.40 of the peak, the
///   characteristic boundary leaves 0.11 (the rest is the particles'
///   rearrangement after the fronts).
/// - The air inside ends at the new wind within 2%: the wave that enters
///   carries the ring's state. The frozen pressures pass this too (12.04
///   m/s); a characteristic with the wrong sign of its velocity term fails
///   both checks (12.56 m/s, and 1.75 of the peak left).
#[test]
fn a_wind_step_leaves_the_region_as_sound() {
    let mut cfg = Config::default();
    cfg.dim = Dim::Two;
    cfg.particle_spacing_m = 10.0;
    cfg.half_extent_x_m = 200.0;
    cfg.height_m = 100.0;
    cfg.max_wind_mps = 15.0;
    cfg.flags = Flags::DEFAULT.with(Flags::WIND_DRIVE, false);
    let mut d = Domain::new(cfg).unwrap();
    d.load_heightmap(flat()).unwrap();
    d.set_center(0.0, 0.0).unwrap();
    d.set_global_wind(Vec3::new(10.0, 0.0, 0.0)).unwrap();
    let rest = d.config().rest_density_kgm3;
    for _ in 0..50 {
        d.substep(1.0).unwrap();
    }
    let (before, _) = rms_and_mean_u(&d, rest);
    d.set_global_wind(Vec3::new(12.0, 0.0, 0.0)).unwrap();
    // The sound speed after the step (10 × max(max_wind_mps, wind)).
    let c = d.params().unwrap().c as f64;
    let crossing = 2.0 * d.config().half_extent_x_m / c;
    let (mut t, mut peak, mut late, mut late_n, mut u_end) = (0.0, 0.0f64, 0.0, 0, 0.0);
    while t < 8.0 * crossing {
        t += d.substep(1.0).unwrap();
        let (rms, u) = rms_and_mean_u(&d, rest);
        if t < 2.0 * crossing {
            peak = peak.max(rms);
        } else if t > 6.0 * crossing {
            late += rms;
            late_n += 1;
        }
        u_end = u;
    }
    late /= late_n as f64;
    println!(
        "density RMS off rest: {before:.2e} before the step, peak {peak:.2e}, after 6–8 crossings {late:.2e} ({:.3} of the peak); mean u at the end {u_end:.3} m/s",
        late / peak
    );
    assert!(
        peak > 10.0 * before,
        "the step sent no sound: peak {peak:.2e}"
    );
    assert!(
        late < 0.2 * peak,
        "sound stays in the region: {:.3} of its peak after six crossings",
        late / peak
    );
    assert!(
        (u_end - 12.0).abs() < 0.02 * 12.0,
        "the air inside ends at {u_end} m/s, not the new wind's 12"
    );
}
