use windsph::*;
use glam::Vec3;
fn main() {
    let deg: f32 = std::env::args().nth(1).map(|s| s.parse().unwrap()).unwrap_or(45.0);
    let he: f64 = std::env::args().nth(2).map(|s| s.parse().unwrap()).unwrap_or(60.0);
    let hf = HeightField::from_fn(401, 401, 10.0, -2000.0, -2000.0, |x, y| 30.0 * (x / 170.0).sin() * (y / 230.0).cos() + 20.0).unwrap();
    let mut cfg = Config::default();
    cfg.particle_spacing_m = 10.0; cfg.half_extent_x_m = he; cfg.half_extent_y_m = he; cfg.height_m = 100.0; cfg.max_wind_mps = 15.0;
    let mut d = Domain::new(cfg).unwrap();
    d.load_heightmap(hf).unwrap();
    let r = deg.to_radians();
    d.set_global_wind(Vec3::new(12.0 * r.sin(), 12.0 * r.cos(), 0.0)).unwrap();
    let n0 = d.stats().sph_particles as f64;
    let (mut lo, mut hi) = (f64::MAX, 0.0f64);
    let t = std::time::Instant::now();
    for _ in 0..5000 { d.substep(1.0).unwrap(); let n = d.stats().sph_particles as f64; lo = lo.min(n); hi = hi.max(n); }
    println!("{deg} he {he}: {lo}..{hi} of {n0} = {:.2}% in {:?}", 100.0 * (hi - lo) / n0, t.elapsed());
}
