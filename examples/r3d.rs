use windsph::*;
use glam::Vec3;
fn main() {
    let n: usize = std::env::args().nth(1).map(|s| s.parse().unwrap()).unwrap_or(200);
    let hf = HeightField::from_fn(801, 801, 10.0, -4000.0, -4000.0, |x, _| 150.0 * (-(x / 300.0) * (x / 300.0)).exp()).unwrap();
    let mut d = Domain::new(Config::default()).unwrap();
    d.load_heightmap(hf).unwrap();
    d.set_center(0.0, 0.0).unwrap();
    d.set_global_wind(Vec3::new(30.0, 0.0, 0.0)).unwrap();
    let s = d.stats();
    println!("sph {} ring {} lid {} ghost {}", s.sph_particles, s.inflow_particles, s.lid_particles, s.ghost_particles);
    let t = std::time::Instant::now();
    for _ in 0..n { d.substep(1.0).unwrap(); }
    let el = t.elapsed().as_secs_f64();
    let tot = (s.sph_particles + s.inflow_particles + s.lid_particles) as f64;
    println!("{n} substeps {el:.2}s  {:.2} M fluid-particle-steps/s; dt {:.4}", tot * n as f64 / el / 1e6, d.stats().sim_time_s / n as f64);
}
