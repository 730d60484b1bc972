//! The height field: layout and edges, bilinear heights and normals, input
//! validation, and swept collision against the triangulated surface.

use glam::DVec3;
use windsph::{ErrorKind, HeightField};

fn grid_3x2() -> HeightField {
    // Row 0 is the southern edge: heights[row * cols + col].
    HeightField::new(
        vec![0.0, 10.0, 20.0, 5.0, 15.0, 25.0],
        3,
        2,
        100.0,
        50.0,
        1000.0,
        2000.0,
    )
    .unwrap()
}

#[test]
fn layout_rows_south_first_and_edges_hold() {
    let h = grid_3x2();
    assert_eq!(h.height(1000.0, 2000.0), 0.0);
    assert_eq!(h.height(1200.0, 2000.0), 20.0);
    assert_eq!(h.height(1000.0, 2050.0), 5.0);
    assert_eq!(h.height(1200.0, 2050.0), 25.0);
    // Bilinear inside a cell.
    assert!((h.height(1050.0, 2025.0) - 7.5).abs() < 1e-12);
    // Outside the grid the edge value holds.
    assert_eq!(h.height(-1.0e6, 2000.0), 0.0);
    assert_eq!(h.height(1.0e6, 1.0e6), 25.0);
    assert!((h.height(1050.0, -3000.0) - 5.0).abs() < 1e-12);
    assert_eq!(h.gradient(5000.0, 2025.0).0, 0.0);
    assert_eq!(h.center(), (1100.0, 2025.0));
}

#[test]
fn normal_of_a_plane() {
    // z = 0.5 x + 0.25 y.
    let h = HeightField::from_fn(20, 20, 10.0, 0.0, 0.0, |x, y| 0.5 * x + 0.25 * y).unwrap();
    let n = h.normal(55.0, 72.0);
    let expect = DVec3::new(-0.5, -0.25, 1.0).normalize();
    assert!((n - expect).length() < 1e-6, "{n} vs {expect}");
    assert!((h.tri_height(55.0, 72.0) - h.height(55.0, 72.0)).abs() < 1e-4);
}

#[test]
fn bad_grids_are_refused_with_the_argument_named() {
    let e = HeightField::new(vec![0.0, f32::NAN, 0.0, 0.0], 2, 2, 1.0, 1.0, 0.0, 0.0).unwrap_err();
    assert_eq!(e.kind, ErrorKind::InvalidArgument);
    assert!(e.message.contains("heights[1] is NaN"), "{}", e.message);
    let e = HeightField::new(vec![0.0; 4], 2, 2, 1.0, 1.0, 0.0, 0.0)
        .and(HeightField::new(
            vec![0.0, 0.0, f32::INFINITY, 0.0],
            2,
            2,
            1.0,
            1.0,
            0.0,
            0.0,
        ))
        .unwrap_err();
    assert!(e.message.contains("heights[2] is inf"), "{}", e.message);
    let e = HeightField::new(vec![], 0, 2, 1.0, 1.0, 0.0, 0.0).unwrap_err();
    assert!(e.message.contains("cols is 0"), "{}", e.message);
    let e = HeightField::new(vec![0.0; 4], usize::MAX, 2, 1.0, 1.0, 0.0, 0.0).unwrap_err();
    assert!(e.message.contains("overflows"), "{}", e.message);
    let e = HeightField::new(vec![0.0; 4], 2, 2, -1.0, 1.0, 0.0, 0.0).unwrap_err();
    assert!(e.message.contains("cell_size_x_m is -1"), "{}", e.message);
    let e = HeightField::new(vec![0.0; 4], 2, 2, 1.0, 1.0, f64::NAN, 0.0).unwrap_err();
    assert!(e.message.contains("origin_x_m is NaN"), "{}", e.message);
    let e = HeightField::new(vec![0.0, 0.0, 0.0, 20000.0], 2, 2, 1.0, 1.0, 0.0, 0.0).unwrap_err();
    assert!(e.message.contains("heights[3] is 20000"), "{}", e.message);
    let e = HeightField::new(vec![0.0; 3], 2, 2, 1.0, 1.0, 0.0, 0.0).unwrap_err();
    assert!(e.message.contains("heights has 3 values"), "{}", e.message);
}

/// A wall one cell thick (1 m) and 100 m high on flat ground.
fn thin_wall() -> HeightField {
    HeightField::from_fn(41, 3, 1.0, -20.0, -1.0, |x, _| {
        if x.abs() < 0.5 {
            100.0
        } else {
            0.0
        }
    })
    .unwrap()
}

#[test]
fn a_fast_particle_does_not_tunnel_through_a_thin_wall() {
    let h = thin_wall();
    // Both end points are 50 m above the ground, far on either side of the wall:
    // an end-point test sees nothing, the swept test must stop it at the wall.
    let (p0, p1) = (DVec3::new(-10.0, 0.0, 50.0), DVec3::new(10.0, 0.0, 50.0));
    assert!(p0.z > h.solid_height(p0.x, p0.y) && p1.z > h.solid_height(p1.x, p1.y));
    let hit = h.sweep(p0, p1).expect("the segment crosses the wall");
    // The wall's flank rises from x = -1 (0 m) to x = 0 (100 m): at 50 m, x = -0.5.
    assert!((hit.point.x + 0.5).abs() < 1e-9, "hit at {:?}", hit.point);
    assert!((hit.point.z - 50.0).abs() < 1e-9);
    assert!(
        hit.normal.x < -0.99,
        "normal faces the particle: {:?}",
        hit.normal
    );
    // Over the top: no hit.
    assert!(h
        .sweep(DVec3::new(-10.0, 0.0, 101.0), DVec3::new(10.0, 0.0, 101.0))
        .is_none());
    // Diagonal in plan view, crossing the wall between grid lines.
    let hit = h
        .sweep(DVec3::new(-7.0, -0.9, 30.0), DVec3::new(9.0, 0.8, 30.0))
        .unwrap();
    assert!((hit.point.x + 0.7).abs() < 1e-9, "{:?}", hit.point);
}

/// Property: on rough random terrain, the swept hit equals the first point
/// of a fine walk along the segment that is below the triangulated surface.
#[test]
fn sweep_agrees_with_a_fine_walk_on_rough_terrain() {
    let mut s = 12345u64;
    let mut rnd = move || {
        s = s
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (s >> 11) as f64 / (1u64 << 53) as f64
    };
    let heights: Vec<f32> = (0..30 * 30).map(|_| (rnd() * 40.0) as f32).collect();
    let h = HeightField::new(heights, 30, 30, 7.0, 5.0, -50.0, -40.0).unwrap();
    let mut hits = 0;
    for _ in 0..2000 {
        let p0 = DVec3::new(-60.0 + rnd() * 230.0, -50.0 + rnd() * 170.0, 0.0);
        let p0 = DVec3::new(p0.x, p0.y, h.tri_height(p0.x, p0.y) + 0.01 + rnd() * 30.0);
        let p1 = p0 + DVec3::new(rnd() - 0.5, rnd() - 0.5, rnd() - 0.6) * 60.0;
        let n = 20_000;
        let walk = (0..=n).map(|k| k as f64 / n as f64).find(|&t| {
            let p = p0 + (p1 - p0) * t;
            p.z < h.tri_height(p.x, p.y) - 1e-9
        });
        match (h.sweep(p0, p1), walk) {
            (Some(hit), Some(t)) => {
                hits += 1;
                // The walk finds the first sample below, at most one step past the crossing.
                assert!(
                    hit.t <= t + 1e-9 && t - hit.t <= 1.0 / n as f64 + 1e-9,
                    "sweep t={} walk t={t}",
                    hit.t
                );
                let p = hit.point;
                assert!((p.z - h.tri_height(p.x, p.y)).abs() < 1e-6);
            }
            (None, None) => {}
            (Some(hit), None) => {
                // A crossing shorter than one walk step (a graze) is allowed.
                let p = hit.point;
                assert!((p.z - h.tri_height(p.x, p.y)).abs() < 1e-6);
            }
            (None, Some(t)) => panic!("sweep missed a crossing at t={t} from {p0} to {p1}"),
        }
    }
    assert!(hits > 200, "the property needs enough crossings: {hits}");
}
