//! The cell-list neighbour search against brute force, exactly; and the
//! neighbour lists the solvers read visit the same neighbours in the same
//! order as the scan, also in dense clouds of hundreds of candidates.

use glam::Vec3;
use windsph::sph::{CellGrid, NeighbourList, Set};

struct Lcg(u64);
impl Lcg {
    fn next(&mut self) -> f32 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (self.0 >> 40) as f32 / (1u64 << 24) as f32
    }
}

fn brute(pos: &[Vec3], i: usize, r2: f32) -> Vec<usize> {
    (0..pos.len())
        .filter(|&j| (pos[i] - pos[j]).length_squared() < r2)
        .collect()
}

fn check(pos: Vec<Vec3>, radius: f32, two_d: bool) {
    let mut grid = CellGrid::default();
    let mut perm = Vec::new();
    grid.build(&pos, radius, two_d, &mut perm);
    let sorted: Vec<Vec3> = perm.iter().map(|&k| pos[k as usize]).collect();
    // The permutation is a permutation.
    let mut seen = vec![false; pos.len()];
    for &k in &perm {
        assert!(!seen[k as usize], "index {k} twice in the permutation");
        seen[k as usize] = true;
    }
    let r2 = radius * radius;
    let mut list = NeighbourList::default();
    list.build(&grid, &sorted, &vec![Set::Sph; sorted.len()], r2);
    for i in 0..sorted.len() {
        let mut scanned = Vec::new();
        grid.for_each_neighbour(&sorted, sorted[i], r2, |j, rij, d2| {
            scanned.push((j, rij, d2.to_bits()))
        });
        let mut listed = Vec::new();
        list.for_each(&sorted, i, r2, |j, rij, d2| {
            listed.push((j, rij, d2.to_bits()))
        });
        assert_eq!(listed, scanned, "listed neighbours of particle {i}");
        let mut got: Vec<usize> = scanned.iter().map(|s| s.0).collect();
        got.sort_unstable();
        assert_eq!(
            got,
            brute(&sorted, i, radius * radius),
            "neighbours of particle {i} at {:?}",
            sorted[i]
        );
    }
}

#[test]
fn random_clouds_match_brute_force() {
    let mut rng = Lcg(42);
    for &(n, extent, radius) in &[
        (2000usize, 100.0f32, 7.0f32),
        (500, 10.0, 3.3),
        // Dense: hundreds of candidates per query.
        (3000, 10.0, 3.3),
        (3000, 1000.0, 40.0),
    ] {
        let pos: Vec<Vec3> = (0..n)
            .map(|_| {
                Vec3::new(
                    rng.next() * extent,
                    rng.next() * extent,
                    rng.next() * extent,
                ) - Vec3::splat(extent * 0.3)
            })
            .collect();
        check(pos, radius, false);
    }
}

#[test]
fn points_on_cell_borders_and_grid_edges() {
    // A lattice whose spacing equals the radius: every particle sits exactly on
    // cell borders, and pairs at exactly the radius must be excluded while the
    // diagonal ones are far. Shifted copies test near-coincident borders.
    let radius = 2.5f32;
    let mut pos = Vec::new();
    for a in 0..12 {
        for b in 0..12 {
            for c in 0..6 {
                let p = Vec3::new(a as f32, b as f32, c as f32) * radius;
                pos.push(p);
                pos.push(p + Vec3::splat(radius * (1.0 - 1e-6)));
                pos.push(p + Vec3::new(radius * 0.999_99, 0.0, 0.0));
            }
        }
    }
    check(pos, radius, false);
}

#[test]
fn two_dimensional_slice() {
    let mut rng = Lcg(7);
    let pos: Vec<Vec3> = (0..3000)
        .map(|_| Vec3::new(rng.next() * 200.0, 0.0, rng.next() * 80.0))
        .collect();
    check(pos, 6.0, true);
}

#[test]
fn outliers_and_non_finite_points() {
    let mut rng = Lcg(9);
    let mut pos: Vec<Vec3> = (0..1000)
        .map(|_| Vec3::new(rng.next(), rng.next(), rng.next()) * 50.0)
        .collect();
    pos.push(Vec3::new(1.0e9, 0.0, 0.0));
    pos.push(Vec3::new(1.0e9 + 1.0, 0.0, 0.0));
    pos.push(Vec3::new(-3.0e8, 2.0, 1.0));
    let mut grid = CellGrid::default();
    let mut perm = Vec::new();
    grid.build(&pos, 2.0, false, &mut perm);
    let sorted: Vec<Vec3> = perm.iter().map(|&k| pos[k as usize]).collect();
    for i in 0..sorted.len() {
        let mut got = Vec::new();
        grid.for_each_neighbour(&sorted, sorted[i], 4.0, |j, _, _| got.push(j));
        got.sort_unstable();
        assert_eq!(got, brute(&sorted, i, 4.0));
    }
    // A NaN point is placed somewhere and has no neighbours.
    pos.push(Vec3::new(f32::NAN, 0.0, 0.0));
    grid.build(&pos, 2.0, false, &mut perm);
    assert_eq!(perm.len(), pos.len());
}
