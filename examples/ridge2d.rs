//! Wind over the `ridge2d` reference scene: a Gaussian ridge 150 m high,
//! 15 m/s along +x, 10 m spacing. Prints, every 10 simulated seconds, the
//! vertical wind 50 m above the windward and lee slopes and the speed over
//! the crest, then a profile above the crest.
//!
//! cargo run --release --example ridge2d [seconds]

use glam::{DVec3, Vec3};
use windsph::{Config, Dim, Domain, HeightField};

fn main() -> Result<(), windsph::Error> {
    let seconds: f64 = std::env::args()
        .nth(1)
        .and_then(|s| s.parse().ok())
        .unwrap_or(60.0);
    let mut cfg = Config::default();
    cfg.dim = Dim::Two;
    cfg.particle_spacing_m = 10.0;
    cfg.half_extent_x_m = 600.0;
    cfg.height_m = 300.0;
    let ridge = HeightField::from_fn(801, 2, 10.0, -4000.0, -5.0, |x, _| {
        150.0 * (-(x / 300.0) * (x / 300.0)).exp()
    })?;
    let mut d = Domain::new(cfg)?;
    d.load_heightmap(ridge)?;
    d.set_center(0.0, 0.0)?;
    d.set_global_wind(Vec3::new(15.0, 0.0, 0.0))?;
    let wind = |d: &Domain, x: f64, agl: f64| -> Result<Vec3, windsph::Error> {
        let h = d.terrain_height(x, 0.0)?;
        Ok(d.sample(DVec3::new(x, 0.0, h + agl))?.wind)
    };
    println!("| t (s) | substeps | w windward 50 m | w lee 50 m | u crest 50 m | u upstream 50 m | wall (s) |");
    println!("|---|---|---|---|---|---|---|");
    let start = std::time::Instant::now();
    let mut t = 0.0;
    while t < seconds {
        d.step(10.0)?;
        t += 10.0;
        println!(
            "| {t:.0} | {} | {:.2} | {:.2} | {:.2} | {:.2} | {:.1} |",
            d.stats().substeps_total,
            wind(&d, -250.0, 50.0)?.z,
            wind(&d, 250.0, 50.0)?.z,
            wind(&d, 0.0, 50.0)?.x,
            wind(&d, -500.0, 50.0)?.x,
            start.elapsed().as_secs_f64()
        );
    }
    println!("\nprofile above the crest (m above ground: u, w in m/s)");
    for agl in [10.0, 25.0, 50.0, 100.0, 150.0, 200.0, 250.0] {
        let w = wind(&d, 0.0, agl)?;
        println!("{agl:5.0}: {:6.2} {:6.2}", w.x, w.z);
    }
    Ok(())
}
