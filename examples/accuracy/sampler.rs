//! What the sampler can report of the exact flows: potential flow over the
//! semicircle (2D) and the hemisphere (3D) put on the fill's particle
//! layout (terrain-following columns of one spacing, layers at (k + ½)Δ
//! above the ground), then read two ways with the poly6 weight (h² − r²)³
//! over the fluid within the support h = ratio·Δ: a Shepard average, and the
//! linear reading that `Domain::sample` gives (moving least squares: the
//! weighted least-squares plane through their speeds, with the same weights,
//! taken at the point). Averaged over the lattice's horizontal offsets (8 in
//! 2D, 4 × 4 in 3D), as a moving flow passes them.
//!
//! Even with every particle's velocity exact, a Shepard average at the
//! surface averages the flow over the support above it, where the speed falls
//! from its surface value; the linear reading takes the slope of that fall
//! and leaves only its curvature: the floor of each one's error at the
//! surface at a spacing, whatever the solver.
//!
//! ```text
//! cargo run --release --example accuracy -- sampler-limit
//! ```

/// Potential flow past a cylinder of unit radius (wind 1 along +x): speed.
fn cylinder(x: f64, z: f64) -> f64 {
    let (r2, x2, z2) = (x * x + z * z, x * x, z * z);
    // |1 − 1/ζ²| for ζ = x + iz.
    let (re, im) = ((x2 - z2) / (r2 * r2), -2.0 * x * z / (r2 * r2));
    ((1.0 - re).powi(2) + im * im).sqrt()
}

/// Potential flow past a sphere of unit radius (wind 1 along +x): speed.
fn sphere(x: f64, y: f64, z: f64) -> f64 {
    let r = (x * x + y * y + z * z).sqrt();
    let c = x / r;
    let s = (1.0 - c * c).max(0.0).sqrt();
    let ur = (1.0 - 1.0 / r.powi(3)) * c;
    let ut = -(1.0 + 0.5 / r.powi(3)) * s;
    (ur * ur + ut * ut).sqrt()
}

/// The (Shepard, linear) readings at height `zs` (radii) above the centre,
/// at `per_a` spacings per radius and support `ratio` spacings.
fn read(three: bool, per_a: f64, ratio: f64, zs: f64) -> (f64, f64) {
    let dx = 1.0 / per_a;
    let h = ratio * dx;
    let offsets = if three { 4 } else { 8 };
    let reach = (h / dx).ceil() as i64 + 1;
    let layers = (3.0 * ratio).ceil() as i64 + 2;
    let (mut shepard, mut linear, mut count) = (0.0, 0.0, 0);
    for ox in 0..offsets {
        for oy in 0..(if three { offsets } else { 1 }) {
            let off = |o: usize| ((o as f64 + 0.5) / offsets as f64 - 0.5) * dx;
            let (mut sw, mut su) = (0.0, 0.0);
            // Normal equations of s ≈ c0 + c1·x + c2·y + c3·(z − zs).
            let (mut m, mut b) = ([[0.0f64; 4]; 4], [0.0f64; 4]);
            for i in -reach..=reach {
                for j in if three { -reach..=reach } else { 0..=0 } {
                    let x = i as f64 * dx + off(ox);
                    let y = if three { j as f64 * dx + off(oy) } else { 0.0 };
                    let ground = (1.0 - x * x - y * y).max(0.0).sqrt();
                    for k in 0..layers {
                        let z = ground + (k as f64 + 0.5) * dx;
                        let r2 = x * x + y * y + (z - zs).powi(2);
                        if r2 >= h * h {
                            continue;
                        }
                        let w = (h * h - r2).powi(3);
                        let s = if three {
                            sphere(x, y, z)
                        } else {
                            cylinder(x, z)
                        };
                        sw += w;
                        su += w * s;
                        let v = [1.0, x, if three { y } else { 0.0 }, z - zs];
                        for r in 0..4 {
                            b[r] += w * v[r] * s;
                            for c in 0..4 {
                                m[r][c] += w * v[r] * v[c];
                            }
                        }
                    }
                }
            }
            if !three {
                // No y: the plane's y term is fixed at 0.
                m[2][2] = 1.0;
            }
            shepard += su / sw;
            linear += solve(m, b)[0];
            count += 1;
        }
    }
    (shepard / count as f64, linear / count as f64)
}

/// Gaussian elimination with partial pivoting of a 4 × 4 system.
fn solve(mut m: [[f64; 4]; 4], mut b: [f64; 4]) -> [f64; 4] {
    for c in 0..4 {
        let p = (c..4)
            .max_by(|&r, &s| m[r][c].abs().total_cmp(&m[s][c].abs()))
            .unwrap();
        m.swap(c, p);
        b.swap(c, p);
        for r in 0..4 {
            if r != c {
                let f = m[r][c] / m[c][c];
                for k in 0..4 {
                    m[r][k] -= f * m[c][k];
                }
                b[r] -= f * b[c];
            }
        }
    }
    [
        b[0] / m[0][0],
        b[1] / m[1][1],
        b[2] / m[2][2],
        b[3] / m[3][3],
    ]
}

pub fn limit() {
    println!("| scene | spacing | h/Δ | surface: exact | sample | short by | linear | short by | 0.1a: exact | sample | short by |");
    println!("|---|---|---|---:|---:|---:|---:|---:|---:|---:|---:|");
    for (three, name, spacings) in [
        (false, "semicircle (2D)", &[10.0, 14.0, 20.0, 40.0][..]),
        (true, "hemisphere (3D)", &[10.0, 20.0, 40.0][..]),
    ] {
        let (top, near) = if three {
            (1.5, sphere(0.0, 0.0, 1.1))
        } else {
            (2.0, cylinder(0.0, 1.1))
        };
        let short = |got: f64, exact: f64| 100.0 * (1.0 - got / exact);
        for &per_a in spacings {
            for ratio in [2.0, 2.5] {
                let ((s, l), (n, _)) = (
                    read(three, per_a, ratio, 1.0),
                    read(three, per_a, ratio, 1.1),
                );
                println!(
                    "| {name} | a/{per_a} | {ratio} | {top:.3} U | {s:.3} U | {:.1}% | {l:.3} U | {:.1}% | {near:.3} U | {n:.3} U | {:.1}% |",
                    short(s, top),
                    short(l, top),
                    short(n, near)
                );
            }
        }
    }
}
