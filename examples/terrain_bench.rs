//! Vast terrain: a 3601 x 3601 SRTM tile (1″, about 100 km x 110 km at 36° N)
//! loaded into a domain of the default size, then the domain moved 20 km.
//! Prints a markdown table: load time (parse, projection), memory beyond
//! the raw grid, and the cost of the move and of the first step after it.
//!
//!     cargo run --release --example terrain_bench

use std::time::Instant;
use windsph::glam::Vec3;
use windsph::{Config, Dem, Domain};

/// Resident memory of this process, bytes (Linux).
fn rss() -> u64 {
    let s = std::fs::read_to_string("/proc/self/status").unwrap_or_default();
    s.lines()
        .find(|l| l.starts_with("VmRSS:"))
        .and_then(|l| l.split_whitespace().nth(1))
        .and_then(|kb| kb.parse::<u64>().ok())
        .map_or(0, |kb| kb * 1024)
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(|a, b| a.total_cmp(b));
    v[v.len() / 2]
}

fn main() {
    let n = 3601usize;
    let dir = std::env::temp_dir().join(format!("windsph-bench-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("N36W085.hgt");
    // Ridges running north-east, 200 m high, 3 km apart, with a few voids.
    let mut bytes = Vec::with_capacity(2 * n * n);
    for r in 0..n {
        for c in 0..n {
            let (x, y) = (c as f64 * 25.0, (n - 1 - r) as f64 * 31.0);
            let h = if (r * 7 + c * 13) % 100_003 == 0 {
                i16::MIN
            } else {
                (400.0 + 200.0 * ((x + y) / 3000.0 * std::f64::consts::TAU).sin()) as i16
            };
            bytes.extend_from_slice(&h.to_be_bytes());
        }
    }
    std::fs::write(&path, &bytes).unwrap();
    let raw_f32 = (n * n * 4) as f64;

    let mut parse = Vec::new();
    let mut project = Vec::new();
    for _ in 0..3 {
        let t = Instant::now();
        let dem = Dem::read(&path).unwrap();
        parse.push(t.elapsed().as_secs_f64());
        let t = Instant::now();
        let hf = dem.to_height_field(None).unwrap();
        project.push(t.elapsed().as_secs_f64());
        assert!(hf.cols() > 3000);
    }

    let before = rss();
    let mut d = Domain::new(Config::default()).unwrap();
    let t = Instant::now();
    d.load_heightmap_file(&path).unwrap();
    let load = t.elapsed().as_secs_f64();
    let after = rss();
    d.set_global_wind(Vec3::new(10.0, 5.0, 0.0)).unwrap();
    d.step(0.2).unwrap();
    let hf = d.terrain().unwrap();
    let (hf_cols, hf_rows) = (hf.cols(), hf.rows());
    let local = (hf_cols * hf_rows * 4) as f64;
    let s = d.stats();

    let c = d.center().unwrap();
    let t = Instant::now();
    d.set_center(c.x + 20_000.0, c.y).unwrap();
    let moved = t.elapsed().as_secs_f64();
    let t = Instant::now();
    d.substep(1.0).unwrap();
    let first = t.elapsed().as_secs_f64();
    let mut steady = Vec::new();
    for _ in 0..5 {
        let t = Instant::now();
        d.substep(1.0).unwrap();
        steady.push(t.elapsed().as_secs_f64());
    }
    // Moves of one spacing each: the footprint crosses a column every time,
    // so the ghosts are laid again.
    let dx = d.config().particle_spacing_m;
    let mut column = Vec::new();
    for k in 1..=5 {
        let t = Instant::now();
        d.set_center(c.x + 20_000.0 + k as f64 * dx, c.y).unwrap();
        column.push(t.elapsed().as_secs_f64());
    }
    let s2 = d.stats();
    assert_eq!(
        s.sph_particles + s.inflow_particles + s.lid_particles,
        s2.sph_particles + s2.inflow_particles + s2.lid_particles
    );

    println!("| quantity (3601² SRTM tile, default domain 1000 m x 1000 m x 300 m, {} threads) | value |",
        rayon::current_num_threads());
    println!("|---|---|");
    println!(
        "| parse (read, voids filled), median of 3 | {:.2} s |",
        median(parse)
    );
    println!(
        "| projection onto the local grid ({hf_cols} x {hf_rows}), median of 3 | {:.2} s |",
        median(project)
    );
    println!("| `load_heightmap_file` (parse, project, fill the domain) | {load:.2} s |");
    println!("| raw grid as f32 | {:.1} MB |", raw_f32 / 1e6);
    println!(
        "| resident memory added by the load | {:.1} MB ({:.2} x the raw grid) |",
        (after - before) as f64 / 1e6,
        (after - before) as f64 / raw_f32
    );
    println!(
        "| of which the projected height field | {:.1} MB |",
        local / 1e6
    );
    println!(
        "| ghosts laid (the domain's neighbourhood only) | {} |",
        s.ghost_particles
    );
    println!("| `set_center` 20 km away | {:.1} ms |", moved * 1e3);
    println!("| first substep after the move | {:.1} ms |", first * 1e3);
    println!(
        "| `set_center` one spacing on, the ghosts laid again (median of 5) | {:.1} ms |",
        median(column) * 1e3
    );
    println!(
        "| substep, steady (median of 5) | {:.1} ms |",
        median(steady) * 1e3
    );
    std::fs::remove_dir_all(&dir).ok();
}
