use glam::Vec3;
use windsph::*;
fn main() {
    let n: usize = std::env::args()
        .nth(1)
        .map(|s| s.parse().unwrap())
        .unwrap_or(100);
    let hf = HeightField::from_fn(801, 801, 10.0, -4000.0, -4000.0, |x, _| {
        150.0 * (-(x / 300.0) * (x / 300.0)).exp()
    })
    .unwrap();
    let mut d = Domain::new(Config::default()).unwrap();
    d.load_heightmap(hf).unwrap();
    d.set_center(0.0, 0.0).unwrap();
    d.set_global_wind(Vec3::new(30.0, 0.0, 0.0)).unwrap();
    let t = std::time::Instant::now();
    for _ in 0..n {
        d.substep(1.0).unwrap();
    }
    println!(
        "{:.1} ms per substep",
        t.elapsed().as_secs_f64() * 1e3 / n as f64
    );
}
