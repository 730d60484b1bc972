use windsph::*;
use glam::{DVec3, Vec3};
fn main() {
    let args: Vec<String> = std::env::args().collect();
    let secs: f64 = args.get(1).map(|s| s.parse().unwrap()).unwrap_or(60.0);
    let mut cfg = Config::default();
    cfg.dim = Dim::Two;
    cfg.particle_spacing_m = 10.0;
    cfg.half_extent_x_m = 600.0;
    cfg.height_m = 300.0;
    if let Ok(f) = std::env::var("FLAGS") { cfg.flags = Flags(f.parse().unwrap()); }
    if let Ok(f) = std::env::var("ALPHA") { cfg.viscosity_alpha = f.parse().unwrap(); }
    if let Ok(f) = std::env::var("MAXW") { cfg.max_wind_mps = f.parse().unwrap(); }
    let hf = HeightField::from_fn(401, 2, 10.0, -2000.0, -5.0, |x, _| 150.0 * (-(x / 300.0) * (x / 300.0)).exp()).unwrap();
    let mut d = Domain::new(cfg).unwrap();
    d.load_heightmap(hf).unwrap();
    d.set_center(0.0, 0.0).unwrap();
    d.set_global_wind(Vec3::new(15.0, 0.0, 0.0)).unwrap();
    let t = std::time::Instant::now();
    let mut tt = 0.0;
    while tt < secs {
        d.step(5.0).unwrap();
        tt += 5.0;
        let s = d.stats();
        let g = |x: f64, agl: f64| { let h = d.terrain_height(x, 0.0).unwrap(); d.sample(DVec3::new(x, 0.0, h + agl)).unwrap().wind };
        println!("t={:.0} sub={} rho {:.4}/{:.4}/{:.4} vmax {:.2} sph {} | w(-250,50)={:.2} w(250,50)={:.2} u(0,50)={:.2} u(0,10)={:.2} u(-500,50)={:.2} u(0,250)={:.2}",
            s.sim_time_s, s.substeps_total, s.density_min, s.density_mean, s.density_max, s.max_speed_mps, s.sph_particles,
            g(-250.0, 50.0).z, g(250.0, 50.0).z, g(0.0, 50.0).x, g(0.0, 10.0).x, g(-500.0, 50.0).x, g(0.0, 250.0).x);
    }
    println!("{:?} wall", t.elapsed());
}
