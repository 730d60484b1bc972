//! Neighbour search: a uniform grid (cell list) of cells half a support radius
//! wide, built by counting sort, O(N). After [`CellGrid::build`] the caller
//! reorders its particle arrays by the returned permutation, so that the
//! particles of each cell are contiguous and a neighbour query scans one
//! contiguous index range per row of five cells (25 ranges in 3D, 5 in 2D).
//! Half-radius cells scan 125 cell volumes of (h/2)³ instead of 27 of h³:
//! 42% fewer candidates for the same neighbours.
//!
//! Cell coordinates are clamped into the grid. Clamping is monotone and never
//! increases the distance between two cell indices, so two points closer than
//! one cell still fall into adjacent cells: the search stays exact for points
//! outside the bounds (and for non-finite ones, which have no neighbours).

use glam::Vec3;
use rayon::prelude::*;

/// Cells per support radius; a query scans ±REACH cells.
const REACH: usize = 2;
/// Relative slack on the cell size, so that a distance just below the support
/// radius never spans two cells through rounding of the cell coordinate.
const CELL_SLACK: f32 = 1.0e-4;
/// Most cells along one axis; a wider cloud gets wider cells.
const MAX_CELLS_PER_AXIS: usize = 1 << 12;
/// Most cells in all.
const MAX_CELLS: usize = 1 << 24;

#[derive(Clone, Debug, Default)]
pub struct CellGrid {
    origin: Vec3,
    /// Upper corner of the particles' bounding box.
    upper: Vec3,
    inv_cell: f32,
    n: [usize; 3],
    /// `start[c]..start[c+1]` are the (sorted) particles of cell c.
    start: Vec<u32>,
    keys: Vec<u32>,
    counts: Vec<u32>,
    two_d: bool,
}

impl CellGrid {
    /// Builds the grid over `pos` for neighbours closer than `radius`, and
    /// writes into `perm` the order that sorts the particles by cell:
    /// sorted\[k\] = unsorted\[perm\[k\]\]. Stable, so the result is deterministic.
    /// `two_d` puts every particle in one cell layer along y.
    pub fn build(&mut self, pos: &[Vec3], radius: f32, two_d: bool, perm: &mut Vec<u32>) {
        self.build_without(pos, radius, two_d, perm, |_| false);
    }

    /// [`CellGrid::build`] without the particles `left_out` names: they
    /// sort after all the others (in their order) and no query finds them.
    pub fn build_without(
        &mut self,
        pos: &[Vec3],
        radius: f32,
        two_d: bool,
        perm: &mut Vec<u32>,
        left_out: impl Fn(usize) -> bool + Sync,
    ) {
        let n = pos.len();
        assert!(n < u32::MAX as usize, "particle count fits u32");
        self.two_d = two_d;
        let (lo, hi) = pos
            .par_iter()
            .enumerate()
            .filter(|(i, p)| p.is_finite() && !left_out(*i))
            .map(|(_, p)| p)
            .fold(
                || (Vec3::splat(f32::MAX), Vec3::splat(f32::MIN)),
                |(lo, hi), p| (lo.min(*p), hi.max(*p)),
            )
            .reduce(
                || (Vec3::splat(f32::MAX), Vec3::splat(f32::MIN)),
                |a, b| (a.0.min(b.0), a.1.max(b.1)),
            );
        let (lo, hi) = if lo.x > hi.x {
            (Vec3::ZERO, Vec3::ZERO)
        } else {
            (lo, hi)
        };
        let extent = hi - lo;
        let mut cell = radius / REACH as f32 * (1.0 + CELL_SLACK);
        let widest = extent.max_element() as f64;
        if widest / cell as f64 >= MAX_CELLS_PER_AXIS as f64 - 1.0 {
            cell = (widest / (MAX_CELLS_PER_AXIS as f64 - 2.0)) as f32;
        }
        loop {
            let dims = self.dims_for(extent, cell);
            if dims[0] * dims[1] * dims[2] <= MAX_CELLS {
                self.n = dims;
                break;
            }
            cell *= 2.0;
        }
        self.origin = lo;
        self.upper = hi;
        self.inv_cell = 1.0 / cell;
        let ncell = self.n[0] * self.n[1] * self.n[2];

        let mut keys = std::mem::take(&mut self.keys);
        keys.resize(n, 0);
        let grid = &*self;
        // The left-out particles take the key one past the last cell.
        keys.par_iter_mut()
            .zip(pos.par_iter())
            .enumerate()
            .for_each(|(i, (k, p))| {
                *k = if left_out(i) {
                    ncell as u32
                } else {
                    grid.key(grid.cell_of(*p))
                }
            });

        if self.counts.capacity() < ncell + 2 {
            // The cloud's box wanders after the first build (in no_alloc's
            // scene it widened by half a cell 175 substeps in; under a moving
            // domain the ground changes): room for a cell more on every side,
            // so that a substep after warm-up need not grow these.
            let across_y = if self.two_d { 1 } else { self.n[1] + 2 };
            let room = ((self.n[0] + 2) * across_y * (self.n[2] + 2)).max(ncell) + 2;
            self.counts.reserve_exact(room - self.counts.len());
            self.start.reserve_exact(room - self.start.len());
        }
        self.counts.clear();
        self.counts.resize(ncell + 2, 0);
        for &k in &keys {
            self.counts[k as usize + 1] += 1;
        }
        for c in 0..=ncell {
            self.counts[c + 1] += self.counts[c];
        }
        self.start.clear();
        self.start.extend_from_slice(&self.counts);
        perm.resize(n, 0);
        for (i, &k) in keys.iter().enumerate() {
            let slot = &mut self.counts[k as usize];
            perm[*slot as usize] = i as u32;
            *slot += 1;
        }
        self.keys = keys;
    }

    /// The cell key of a point (the order particles are sorted in).
    #[inline]
    pub fn key_of(&self, p: Vec3) -> u32 {
        if self.start.is_empty() {
            return 0;
        }
        self.key(self.cell_of(p))
    }

    /// Heap memory held, bytes.
    pub fn heap_bytes(&self) -> usize {
        4 * (self.start.capacity() + self.keys.capacity() + self.counts.capacity())
    }

    fn dims_for(&self, extent: Vec3, cell: f32) -> [usize; 3] {
        let along = |e: f32| {
            ((e / cell).floor() as usize)
                .saturating_add(1)
                .min(MAX_CELLS_PER_AXIS)
        };
        [
            along(extent.x),
            if self.two_d { 1 } else { along(extent.y) },
            along(extent.z),
        ]
    }

    #[inline(always)]
    fn cell_of(&self, p: Vec3) -> [usize; 3] {
        let f = (p - self.origin) * self.inv_cell;
        // `as usize` truncates, which is floor for v ≥ 0, and saturates:
        // negative and NaN go to 0 (the clamp), huge to usize::MAX. (No
        // `floor`: without SSE4.1 it is a call into libm.)
        let c = |v: f32, n: usize| (v as usize).min(n - 1);
        [
            c(f.x, self.n[0]),
            if self.two_d { 0 } else { c(f.y, self.n[1]) },
            c(f.z, self.n[2]),
        ]
    }

    #[inline(always)]
    fn key(&self, c: [usize; 3]) -> u32 {
        ((c[2] * self.n[1] + c[1]) * self.n[0] + c[0]) as u32
    }

    /// Calls `f(a..b)` for each contiguous range of sorted particle indices in
    /// the cells within reach of the cell of `p` (together a superset of the
    /// neighbours closer than the radius).
    #[inline(always)]
    pub fn for_each_range(&self, p: Vec3, mut f: impl FnMut(std::ops::Range<usize>)) {
        if self.start.is_empty() {
            return;
        }
        let c = self.cell_of(p);
        let lo = |c: usize| c.saturating_sub(REACH);
        let hi = |c: usize, n: usize| (c + REACH).min(n - 1);
        let (x0, x1) = (lo(c[0]), hi(c[0], self.n[0]));
        let (y0, y1) = (lo(c[1]), hi(c[1], self.n[1]));
        let (z0, z1) = (lo(c[2]), hi(c[2], self.n[2]));
        for z in z0..=z1 {
            for y in y0..=y1 {
                let a = self.start[self.key([x0, y, z]) as usize] as usize;
                let b = self.start[self.key([x1, y, z]) as usize + 1] as usize;
                if a < b {
                    f(a..b);
                }
            }
        }
    }

    /// Whether `xi` lies farther than the radius from the particles' bounding
    /// box: it has no neighbours (and would scan the clamped edge cells for
    /// nothing).
    #[inline(always)]
    fn beyond(&self, xi: Vec3, radius2: f32) -> bool {
        let gap = (self.origin - xi).max(xi - self.upper).max(Vec3::ZERO);
        gap.length_squared() >= radius2
    }

    /// Calls `f(j, xi − xj, r²)` for every sorted particle j with |xi − xj| < radius.
    #[inline(always)]
    pub fn for_each_neighbour(
        &self,
        pos: &[Vec3],
        xi: Vec3,
        radius2: f32,
        mut f: impl FnMut(usize, Vec3, f32),
    ) {
        if self.beyond(xi, radius2) {
            return;
        }
        self.for_each_range(xi, |range| {
            let start = range.start;
            for (k, pj) in pos[range].iter().enumerate() {
                let rij = xi - *pj;
                let r2 = rij.length_squared();
                if r2 < radius2 {
                    f(start + k, rij, r2);
                }
            }
        });
    }
}

/// Reorders `data` so that data\[k\] = old\[perm\[k\]\], using `scratch` (no
/// allocation once the scratch buffer has grown to size).
pub fn permute<T: Copy + Send + Sync>(data: &mut Vec<T>, perm: &[u32], scratch: &mut Vec<T>) {
    debug_assert_eq!(data.len(), perm.len());
    let Some(&first) = data.first() else { return };
    scratch.resize(perm.len(), first);
    let src = &*data;
    scratch
        .par_iter_mut()
        .zip(perm.par_iter())
        .for_each(|(s, &i)| *s = src[i as usize]);
    std::mem::swap(data, scratch);
}
