use windsph::*;
use glam::{DVec3, Vec3};
fn bbox(d: &Domain, dx: f32) -> f64 {
    let p = d.particles().unwrap();
    let (mut lo, mut hi) = (Vec3::splat(f32::MAX), Vec3::splat(f32::MIN));
    for i in 0..p.pos.len() { if p.set[i] == Set::Sph { lo = lo.min(p.pos[i]); hi = hi.max(p.pos[i]); } }
    let e = hi - lo + Vec3::splat(dx);
    (e.x * e.z) as f64
}
fn main() {
    let args: Vec<String> = std::env::args().collect();
    let n: usize = args.get(1).map(|s| s.parse().unwrap()).unwrap_or(20);
    let jit: f64 = args.get(2).map(|s| s.parse().unwrap()).unwrap_or(0.0);
    let mut cfg = Config::default();
    cfg.dim = Dim::Two;
    let size = 200.0;
    cfg.particle_spacing_m = size / n as f64;
    cfg.half_extent_x_m = size / 2.0;
    cfg.height_m = size;
    if let Ok(f) = std::env::var("FLAGS") { cfg.flags = Flags(f.parse().unwrap()); }
    if let Ok(f) = std::env::var("ALPHA") { cfg.viscosity_alpha = f.parse().unwrap(); }
    if let Ok(f) = std::env::var("CFL") { cfg.cfl = f.parse().unwrap(); }
    let mut d = Domain::new(cfg.clone()).unwrap();
    let flat = HeightField::new(vec![0.0; 4], 2, 2, 2000.0, 2000.0, -1000.0, -1000.0).unwrap();
    d.load_heightmap(flat).unwrap();
    if jit > 0.0 { d.perturb(jit * cfg.particle_spacing_m, 7).unwrap(); }
    let dx = cfg.particle_spacing_m as f32;
    let v0 = bbox(&d, dx);
    println!("{:?}", d.stats());
    let t = std::time::Instant::now();
    for k in 0..8 {
        for _ in 0..1000 { d.substep(1.0).unwrap(); }
        let s = d.stats();
        worst(&d);
        println!("frame {} t={:.2} vol={:.5} rho min {:.5} mean {:.5} max {:.5} vmax {:.4} sph {}", (k+1)*1000, s.sim_time_s, bbox(&d,dx)/v0, s.density_min, s.density_mean, s.density_max, s.max_speed_mps, s.sph_particles);
    }
    println!("{:?}", t.elapsed());
    let s = d.sample(DVec3::new(0.0, 0.0, 100.0)).unwrap();
    println!("{:?}", s);
}
#[allow(dead_code)]
pub fn worst(d: &Domain) {
    let p = d.particles().unwrap();
    let mut best = (0usize, 0f32); let mut fast = (0usize, 0f32);
    for i in 0..p.pos.len() { if p.set[i] == Set::Sph { if p.density[i] > best.1 { best = (i, p.density[i]); } if p.vel[i].length() > fast.1 { fast = (i, p.vel[i].length()); } } }
    println!("densest {:?} rho {} ; fastest {:?} v {:?}", p.pos[best.0], best.1, p.pos[fast.0], p.vel[fast.0]);
}
