//! Neighbour search: a uniform grid (cell list) of cells half a support radius
//! wide, built by counting sort, O(N). After [`CellGrid::build`] the caller
//! reorders its particle arrays by the returned permutation, so that the
//! particles of each cell are contiguous and a neighbour query scans one
//! contiguous index range per row of five cells (25 ranges in 3D, 5 in 2D);
//! a query for less than a cell scans rows of three (9 in 3D).
//! Half-radius cells scan 125 cell volumes of (h/2)³ instead of 27 of h³:
//! 42% fewer candidates for the same neighbours.
//!
//! Cell coordinates are clamped into the grid. Clamping is monotone and never
//! increases the distance between two cell indices, so two points closer than
//! one cell still fall into adjacent cells: the search stays exact for points
//! outside the bounds (and for non-finite ones, which have no neighbours).

use super::simd::{self, Isa};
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

/// Makes `dst` a copy of `src` with at least `src`'s capacity, so that a
/// copy kept up to date allocates only when the original itself grew (not
/// each time the original's length reaches a new high within its room).
pub fn copy_vec<T: Copy>(dst: &mut Vec<T>, src: &Vec<T>) {
    dst.clear();
    dst.reserve(src.capacity());
    dst.extend_from_slice(src);
}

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

    /// Becomes a copy of `other`, reusing this grid's memory: it allocates
    /// only where `other` has grown since (see [`copy_vec`]).
    pub fn copy_from(&mut self, other: &CellGrid) {
        self.origin = other.origin;
        self.upper = other.upper;
        self.inv_cell = other.inv_cell;
        self.n = other.n;
        copy_vec(&mut self.start, &other.start);
        copy_vec(&mut self.keys, &other.keys);
        copy_vec(&mut self.counts, &other.counts);
        self.two_d = other.two_d;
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
    pub fn for_each_range(&self, p: Vec3, f: impl FnMut(std::ops::Range<usize>)) {
        self.for_each_range_within(p, REACH, f);
    }

    /// [`CellGrid::for_each_range`] over the cells within `reach` cells of
    /// the cell of `p`, in the same order.
    #[inline(always)]
    fn for_each_range_within(&self, p: Vec3, reach: usize, f: impl FnMut(std::ops::Range<usize>)) {
        self.for_each_range_along(p, reach, 1, f);
    }

    /// [`CellGrid::for_each_range`] over the cells within `reach` cells of
    /// any of `cells` cells along x from the cell of `p`, in the same order.
    #[inline(always)]
    fn for_each_range_along(
        &self,
        p: Vec3,
        reach: usize,
        cells: usize,
        mut f: impl FnMut(std::ops::Range<usize>),
    ) {
        if self.start.is_empty() {
            return;
        }
        let c = self.cell_of(p);
        let lo = |c: usize| c.saturating_sub(reach);
        let hi = |c: usize, n: usize| (c + reach).min(n - 1);
        let (x0, x1) = (lo(c[0]), hi(c[0] + cells - 1, self.n[0]));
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

    /// The candidates of a run of particles: those in cells `x0..x0 + RUN`
    /// of one row of cells (the cell of `first` and those after it along x),
    /// gathered once into `out`, row by row in the order of a query's scan:
    /// every cell within [`REACH`] of any cell of the run. Those beyond a
    /// member's own reach lie farther than the radius from it, so a member's
    /// hits among them are its query's hits, in its query's order. False,
    /// with `out` unusable, where they do not fit.
    #[inline]
    pub(crate) fn gather_run(&self, pos: &[Vec3], first: Vec3, out: &mut Candidates) -> bool {
        out.len = 0;
        let mut fits = true;
        self.for_each_range_along(first, REACH, RUN, |range| {
            let (from, to) = (out.len, out.len + range.len());
            fits &= to <= CANDIDATES;
            if !fits {
                return;
            }
            for (k, p) in (from..to).zip(&pos[range.clone()]) {
                out.x[k] = p.x;
                out.y[k] = p.y;
                out.z[k] = p.z;
            }
            for (k, j) in (from..to).zip(range.start as u32..) {
                out.index[k] = j;
            }
            out.len = to;
        });
        fits
    }

    /// Whether the particle at `p` belongs to the run that starts at
    /// `first` ([`CellGrid::gather_run`]): the same row of cells, at most
    /// `RUN − 1` cells farther along x.
    #[inline(always)]
    pub(crate) fn in_run(&self, first: Vec3, p: Vec3) -> bool {
        let (a, b) = (self.cell_of(first), self.cell_of(p));
        a[1] == b[1] && a[2] == b[2] && b[0] >= a[0] && b[0] < a[0] + RUN
    }

    /// Calls `f(j)` for every sorted particle j with |xi − xj|² < `radius2`,
    /// for a radius of any size (a query of [`CellGrid::for_each_neighbour`]
    /// reaches the grid's radius at most). Like a query's hits, the
    /// particles come in increasing index order (the cells' keys run along
    /// x, then y, then z, and the rows are scanned in that order), so the
    /// hits of a query about a point near `xi` are the particles here that
    /// lie within its radius, in the same order.
    pub fn for_each_within(&self, pos: &[Vec3], xi: Vec3, radius2: f32, mut f: impl FnMut(usize)) {
        if self.beyond(xi, radius2) {
            return;
        }
        let reach = (radius2.sqrt() * self.inv_cell) as usize + 1;
        self.for_each_range_along(xi, reach, 1, |range| {
            for j in range {
                if (xi - pos[j]).length_squared() < radius2 {
                    f(j);
                }
            }
        });
    }

    /// The particles within √`radius2` of `xi` ([`CellGrid::for_each_within`],
    /// in its order) into `out`; false, with `out` unusable, where they do
    /// not fit.
    pub(crate) fn gather_within(
        &self,
        pos: &[Vec3],
        xi: Vec3,
        radius2: f32,
        out: &mut Candidates,
    ) -> bool {
        out.len = 0;
        let mut fits = true;
        self.for_each_within(pos, xi, radius2, |j| {
            let k = out.len;
            fits &= k < CANDIDATES;
            if fits {
                let p = pos[j];
                (out.x[k], out.y[k], out.z[k], out.index[k]) = (p.x, p.y, p.z, j as u32);
                out.len = k + 1;
            }
        });
        fits
    }

    /// Cells a query of radius √`radius2` must reach: two points closer than
    /// r lie at most ⌊r/cell⌋ + 1 cells apart along each axis. A query for
    /// less than the grid's radius (the set exchange's spacing-sized ones)
    /// scans 27 cells instead of 125.
    #[inline(always)]
    fn reach_of(&self, radius2: f32) -> usize {
        let cells = radius2.sqrt() * self.inv_cell;
        if cells < REACH as f32 - 1.0 {
            cells as usize + 1
        } else {
            REACH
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

    /// Calls `f(j, xi − xj, r²)` for every sorted particle j with |xi − xj| < radius,
    /// in the order of the rows and of the particles in each row.
    ///
    /// The candidates are tested without a branch: each one's index is
    /// written and the count of hits advanced by the test, and `f` is called
    /// for the hits afterwards. In a developed flow whether a candidate lies
    /// within the radius is as good as random, and a branch on it is
    /// mispredicted about as often as it is not. On the path
    /// [`simd::active`] says; every path calls `f` alike.
    #[inline(always)]
    pub fn for_each_neighbour(
        &self,
        pos: &[Vec3],
        xi: Vec3,
        radius2: f32,
        f: impl FnMut(usize, Vec3, f32),
    ) {
        self.for_each_neighbour_on(simd::active(), pos, xi, radius2, f);
    }

    /// [`CellGrid::for_each_neighbour`] on the path `isa` (the baseline
    /// where the CPU cannot take it).
    #[inline(always)]
    pub fn for_each_neighbour_on(
        &self,
        isa: Isa,
        pos: &[Vec3],
        xi: Vec3,
        radius2: f32,
        f: impl FnMut(usize, Vec3, f32),
    ) {
        if self.beyond(xi, radius2) {
            return;
        }
        match isa {
            #[cfg(target_arch = "x86_64")]
            // SAFETY: the CPU has AVX2 and POPCNT (`Isa::available`).
            Isa::Avx2 if isa.available() => unsafe { self.neighbours_avx2(pos, xi, radius2, f) },
            _ => self.neighbours_baseline(pos, xi, radius2, f),
        }
    }

    #[inline(always)]
    fn neighbours_baseline(
        &self,
        pos: &[Vec3],
        xi: Vec3,
        radius2: f32,
        mut f: impl FnMut(usize, Vec3, f32),
    ) {
        let mut hits = [0u32; HITS];
        let mut n = 0;
        let mut call = |hits: &[u32]| call_back(pos, xi, hits, &mut f);
        self.for_each_range_within(xi, self.reach_of(radius2), |range| {
            let start = range.start;
            for (k, pj) in pos[range].iter().enumerate() {
                if n == HITS {
                    call(&hits);
                    n = 0;
                }
                let r2 = (xi - *pj).length_squared();
                // n < HITS here: the mask only spares a bounds check.
                hits[n % HITS] = (start + k) as u32;
                n += usize::from(r2 < radius2);
            }
        });
        call(&hits[..n]);
    }

    /// Eight candidates of a row at a time, read from the positions as they
    /// lie (x, y, z of eight particles in three 256-bit registers, put
    /// apart by five shuffles), the lanes past the row's end masked off, the
    /// hits compressed as in [`Candidates::within`]. Reading eight needs
    /// eight particles in `pos` from the row's place; the last few of `pos`
    /// are tested one at a time.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2,popcnt")]
    unsafe fn neighbours_avx2(
        &self,
        pos: &[Vec3],
        xi: Vec3,
        radius2: f32,
        mut f: impl FnMut(usize, Vec3, f32),
    ) {
        use std::arch::x86_64::*;
        // Room for a whole vector's store past the last hit kept.
        let mut hits = [0u32; HITS + 8];
        let mut n = 0;
        let mut call = |hits: &[u32]| call_back(pos, xi, hits, &mut f);
        // `Vec3` is three packed f32 (glam: `repr(C)`, no padding).
        const _: () = assert!(std::mem::size_of::<Vec3>() == 12);
        let len = pos.len();
        let base = pos.as_ptr().cast::<f32>();
        // SAFETY (every block below): loads read the 24 floats of particles
        // k..k + 8 ≤ len; stores write hits[n..n + 8] with n + 8 ≤ HITS + 8.
        let (at, r2) = unsafe { (splat(xi), _mm256_set1_ps(radius2)) };
        self.for_each_range_within(xi, self.reach_of(radius2), |range| {
            let mut k = range.start;
            while k < range.end {
                if n + 8 > HITS {
                    call(&hits[..n]);
                    n = 0;
                }
                if k + 8 > len {
                    let r = (xi - pos[k]).length_squared();
                    hits[n] = k as u32;
                    n += usize::from(r < radius2);
                    k += 1;
                    continue;
                }
                unsafe {
                    let p = base.add(3 * k);
                    let half = |o: usize| _mm_loadu_ps(p.add(o));
                    let m03 = _mm256_insertf128_ps::<1>(_mm256_castps128_ps256(half(0)), half(12));
                    let m14 = _mm256_insertf128_ps::<1>(_mm256_castps128_ps256(half(4)), half(16));
                    let m25 = _mm256_insertf128_ps::<1>(_mm256_castps128_ps256(half(8)), half(20));
                    // Per 128-bit half: xy = x2 y2 x3 y3, yz = y0 z0 y1 z1.
                    let xy = _mm256_shuffle_ps::<0b10_01_11_10>(m14, m25);
                    let yz = _mm256_shuffle_ps::<0b01_00_10_01>(m03, m14);
                    let x = _mm256_shuffle_ps::<0b10_00_11_00>(m03, xy);
                    let y = _mm256_shuffle_ps::<0b11_01_10_00>(yz, xy);
                    let z = _mm256_shuffle_ps::<0b11_00_11_01>(yz, m25);
                    let lanes = (range.end - k).min(8);
                    let mask = within_mask(at, [x, y, z], r2) & ((1 << lanes) - 1);
                    let perm = _mm256_loadu_si256(COMPRESS[mask].as_ptr().cast());
                    let index = _mm256_add_epi32(perm, _mm256_set1_epi32(k as i32));
                    _mm256_storeu_si256(hits.as_mut_ptr().add(n).cast(), index);
                    n += mask.count_ones() as usize;
                }
                k += 8;
            }
        });
        call(&hits[..n]);
    }
}

/// Cells along x of a run of particles whose candidates are gathered once
/// ([`CellGrid::gather_run`]). A run reads 25 rows of RUN + 4 cells, each
/// member tests them all: 8 cells a row at 4, against a query's 5.
pub(crate) const RUN: usize = 4;
/// Most candidates a run holds; a run with more takes each member's query.
pub(crate) const CANDIDATES: usize = 1024;

/// The candidates of a run as a struct of arrays, so that the distance test
/// over them runs several lanes at a time, and a member's hits among them.
/// About 24 KB: one per task, on its stack.
pub(crate) struct Candidates {
    index: [u32; CANDIDATES],
    x: [f32; CANDIDATES],
    y: [f32; CANDIDATES],
    z: [f32; CANDIDATES],
    pub len: usize,
    r2: [f32; CANDIDATES],
    hits: [u32; CANDIDATES],
}

impl Candidates {
    pub fn new() -> Self {
        Candidates {
            index: [0; CANDIDATES],
            x: [0.0; CANDIDATES],
            y: [0.0; CANDIDATES],
            z: [0.0; CANDIDATES],
            len: 0,
            r2: [0.0; CANDIDATES],
            hits: [0; CANDIDATES],
        }
    }

    /// The candidates closer to `xi` than √`radius2`, in their order, on the
    /// path [`simd::active`] says.
    #[inline(always)]
    pub fn within(&mut self, xi: Vec3, radius2: f32) -> &[u32] {
        self.within_on(simd::active(), xi, radius2)
    }

    /// [`Candidates::within`] on the path `isa` (the baseline where the CPU
    /// cannot take it): the same hits on every path.
    #[inline(always)]
    pub fn within_on(&mut self, isa: Isa, xi: Vec3, radius2: f32) -> &[u32] {
        let n = match isa {
            #[cfg(target_arch = "x86_64")]
            // SAFETY: the CPU has AVX2 and POPCNT (`Isa::available`).
            Isa::Avx2 if isa.available() => unsafe { self.hits_avx2(xi, radius2) },
            _ => self.hits_baseline(xi, radius2),
        };
        &self.hits[..n]
    }

    /// The distances first (a loop without a branch over the arrays, which
    /// the compiler vectorises), then the hits, without a branch either.
    #[inline(always)]
    fn hits_baseline(&mut self, xi: Vec3, radius2: f32) -> usize {
        let m = self.len;
        for (((d, x), y), z) in self.r2[..m]
            .iter_mut()
            .zip(&self.x[..m])
            .zip(&self.y[..m])
            .zip(&self.z[..m])
        {
            // (xi − xj)·(xi − xj) as `Vec3::length_squared` sums it.
            let (dx, dy, dz) = (xi.x - x, xi.y - y, xi.z - z);
            *d = dx * dx + dy * dy + dz * dz;
        }
        let mut n = 0;
        for (&j, &d) in self.index[..m].iter().zip(&self.r2[..m]) {
            // n ≤ the candidate's place < CANDIDATES: the mask only spares
            // a bounds check.
            self.hits[n % CANDIDATES] = j;
            n += usize::from(d < radius2);
        }
        n
    }

    /// Eight candidates at a time: their distances (the baseline's
    /// operations in its order, no fused multiply-add), the mask of those
    /// within the radius, and their indices moved to the front by the
    /// mask's permutation ([`COMPRESS`]) and stored whole; the count of hits
    /// advances by the mask's bits, so the next store overwrites the misses.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2,popcnt")]
    unsafe fn hits_avx2(&mut self, xi: Vec3, radius2: f32) -> usize {
        use std::arch::x86_64::*;
        let m = self.len.min(CANDIDATES);
        let mut n = 0;
        let mut k = 0;
        // SAFETY: every load reads k..k + 8 ≤ m ≤ CANDIDATES, and every store
        // writes n..n + 8 with n ≤ k.
        unsafe {
            let (at, r2) = (splat(xi), _mm256_set1_ps(radius2));
            while k + 8 <= m {
                let xyz = [
                    _mm256_loadu_ps(self.x.as_ptr().add(k)),
                    _mm256_loadu_ps(self.y.as_ptr().add(k)),
                    _mm256_loadu_ps(self.z.as_ptr().add(k)),
                ];
                let mask = within_mask(at, xyz, r2);
                let index = _mm256_loadu_si256(self.index.as_ptr().add(k).cast());
                let perm = _mm256_loadu_si256(COMPRESS[mask].as_ptr().cast());
                _mm256_storeu_si256(
                    self.hits.as_mut_ptr().add(n).cast(),
                    _mm256_permutevar8x32_epi32(index, perm),
                );
                n += mask.count_ones() as usize;
                k += 8;
            }
        }
        for k in k..m {
            let (dx, dy, dz) = (xi.x - self.x[k], xi.y - self.y[k], xi.z - self.z[k]);
            self.hits[n] = self.index[k];
            n += usize::from(dx * dx + dy * dy + dz * dz < radius2);
        }
        n
    }
}

/// Calls `f(j, xi − xj, r²)` for each of the hits, in their order.
#[inline(always)]
fn call_back(pos: &[Vec3], xi: Vec3, hits: &[u32], f: &mut impl FnMut(usize, Vec3, f32)) {
    for &j in hits {
        let j = j as usize;
        let rij = xi - pos[j];
        f(j, rij, rij.length_squared());
    }
}

/// `p`'s coordinates, each in all eight lanes.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
#[inline]
unsafe fn splat(p: Vec3) -> [std::arch::x86_64::__m256; 3] {
    use std::arch::x86_64::*;
    #[allow(unused_unsafe)] // Before Rust 1.87 these intrinsics are unsafe.
    unsafe {
        [
            _mm256_set1_ps(p.x),
            _mm256_set1_ps(p.y),
            _mm256_set1_ps(p.z),
        ]
    }
}

/// The mask of the eight points (x, y, z lanes) closer to `at` than
/// √`radius2`: (at − x)² + (at − y)² + (at − z)², the baseline's operations
/// in its order (no fused multiply-add), so the same r² and the same hits;
/// the compare is ordered, so a NaN distance is no hit, as `r² < radius2`.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
#[inline]
unsafe fn within_mask(
    at: [std::arch::x86_64::__m256; 3],
    [x, y, z]: [std::arch::x86_64::__m256; 3],
    radius2: std::arch::x86_64::__m256,
) -> usize {
    use std::arch::x86_64::*;
    #[allow(unused_unsafe)] // Before Rust 1.87 these intrinsics are unsafe.
    unsafe {
        let (dx, dy, dz) = (
            _mm256_sub_ps(at[0], x),
            _mm256_sub_ps(at[1], y),
            _mm256_sub_ps(at[2], z),
        );
        let d = _mm256_add_ps(
            _mm256_add_ps(_mm256_mul_ps(dx, dx), _mm256_mul_ps(dy, dy)),
            _mm256_mul_ps(dz, dz),
        );
        _mm256_movemask_ps(_mm256_cmp_ps::<_CMP_LT_OQ>(d, radius2)) as usize
    }
}

/// For each mask of eight lanes, the lanes whose bit is set, in order, then
/// zeros: the permutation that moves a mask's hits to the front.
#[cfg(target_arch = "x86_64")]
static COMPRESS: [[u32; 8]; 256] = {
    let mut table = [[0u32; 8]; 256];
    let mut mask = 0;
    while mask < 256 {
        let (mut lane, mut n) = (0, 0);
        while lane < 8 {
            if mask & (1 << lane) != 0 {
                table[mask][n] = lane as u32;
                n += 1;
            }
            lane += 1;
        }
        mask += 1;
    }
    table
};

/// Hits a neighbour query holds before it calls back: more than the
/// neighbours of a particle in a developed flow (30–60), so that most
/// queries call back once.
const HITS: usize = 64;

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

#[cfg(test)]
mod tests {
    use super::*;

    /// A query calls back every particle within the radius and no other, in
    /// the order of the rows and of the particles in each row (the order
    /// every sum over the neighbours is made in, so that the sums do not
    /// depend on how the scan tests its candidates), also where it holds
    /// more hits than its buffer (a cluster far denser than any flow) and for
    /// a radius less than the grid's.
    #[test]
    fn a_query_finds_every_neighbour_in_the_rows_order() {
        let mut s = 7u32;
        let mut rand = || {
            s = s.wrapping_mul(1_664_525).wrapping_add(1_013_904_223);
            (s >> 8) as f32 / (1 << 24) as f32
        };
        let mut pos: Vec<Vec3> = (0..4000)
            .map(|_| Vec3::new(rand(), rand(), rand()) * 10.0)
            .collect();
        let centre = Vec3::splat(5.0);
        for _ in 0..300 {
            pos.push(centre + (Vec3::new(rand(), rand(), rand()) - 0.5) * 0.4);
        }
        let (radius, mut perm) = (1.0f32, Vec::new());
        let mut grid = CellGrid::default();
        grid.build(&pos, radius, false, &mut perm);
        let pos: Vec<Vec3> = perm.iter().map(|&k| pos[k as usize]).collect();
        let mut queries: Vec<Vec3> = pos.iter().step_by(7).copied().collect();
        queries.extend([centre, Vec3::new(10.5, 5.0, 5.0), Vec3::splat(-3.0)]);
        let mut most = 0;
        // The grid's radius, and less (fewer cells scanned); and a radius at
        // exactly the distance of a particle (no hit).
        let at_radius = |xi: Vec3| (xi - pos[(xi.x * 400.0) as usize % pos.len()]).length_squared();
        for (xi, r2) in queries.iter().flat_map(|&xi| {
            [
                (xi, radius * radius),
                (xi, 0.09),
                (xi, 0.36),
                (xi, at_radius(xi).min(radius * radius)),
            ]
        }) {
            let mut got = Vec::new();
            grid.for_each_neighbour(&pos, xi, r2, |j, rij, d2| got.push((j, rij, d2)));
            for isa in Isa::ALL.into_iter().filter(|i| i.available()) {
                let mut on = Vec::new();
                grid.for_each_neighbour_on(isa, &pos, xi, r2, |j, rij, d2| on.push((j, rij, d2)));
                assert_eq!(on, got, "{isa:?} at {xi}");
            }
            let mut rows = Vec::new();
            grid.for_each_range(xi, |range| {
                for j in range {
                    let rij = xi - pos[j];
                    if rij.length_squared() < r2 {
                        rows.push((j, rij, rij.length_squared()));
                    }
                }
            });
            assert_eq!(got, rows, "at {xi}");
            let mut all: Vec<usize> = (0..pos.len())
                .filter(|&j| (xi - pos[j]).length_squared() < r2)
                .collect();
            let mut found: Vec<usize> = got.iter().map(|g| g.0).collect();
            all.sort_unstable();
            found.sort_unstable();
            assert_eq!(found, all, "at {xi}");
            most = most.max(got.len());
        }
        assert!(most > 4 * HITS, "{most} hits at most");
    }

    /// A query of any radius finds every particle within it and no other,
    /// in increasing index order, so that a narrower query's hits about a
    /// point nearby are those of its particles within the narrower radius,
    /// in the same order.
    #[test]
    fn a_wide_query_holds_the_narrow_queries_about_it_in_their_order() {
        let mut s = 5u32;
        let mut rand = || {
            s = s.wrapping_mul(1_664_525).wrapping_add(1_013_904_223);
            (s >> 8) as f32 / (1 << 24) as f32
        };
        let pos: Vec<Vec3> = (0..6000)
            .map(|_| Vec3::new(rand(), rand(), rand() * 0.5) * 10.0)
            .collect();
        let (radius, mut perm) = (1.0f32, Vec::new());
        let mut grid = CellGrid::default();
        grid.build(&pos, radius, false, &mut perm);
        let pos: Vec<Vec3> = perm.iter().map(|&k| pos[k as usize]).collect();
        for (centre, wide) in [
            (Vec3::new(5.0, 5.0, 2.5), 1.5f32),
            (Vec3::new(0.2, 9.5, 0.1), 2.6),
            (Vec3::new(5.0, 5.0, 2.5), 40.0),
            (Vec3::new(-20.0, 5.0, 2.5), 3.0),
        ] {
            let mut got = Vec::new();
            grid.for_each_within(&pos, centre, wide * wide, |j| got.push(j));
            let all: Vec<usize> = (0..pos.len())
                .filter(|&j| (centre - pos[j]).length_squared() < wide * wide)
                .collect();
            assert_eq!(got, all, "within {wide} of {centre}");
            for _ in 0..20 {
                let off =
                    (Vec3::new(rand(), rand(), rand()) - 0.5) * 2.0 * (wide - radius) / 3f32.sqrt();
                let xi = centre + off;
                let mut hits = Vec::new();
                grid.for_each_neighbour(&pos, xi, radius * radius, |j, _, _| hits.push(j));
                let picked: Vec<usize> = got
                    .iter()
                    .copied()
                    .filter(|&j| (xi - pos[j]).length_squared() < radius * radius)
                    .collect();
                assert_eq!(hits, picked, "about {xi}");
            }
        }
    }

    /// Every path the CPU can take ([`Isa::ALL`]) finds, among a run's
    /// candidates, those closer than the radius and no other, in their
    /// order: for every count of candidates modulo the eight lanes, up to a
    /// full run, for radii that take none, some and all, for a candidate at
    /// exactly the radius (no hit) and for one at NaN (no hit).
    #[test]
    fn every_path_finds_a_runs_hits_in_order() {
        let mut s = 11u32;
        let mut rand = || {
            s = s.wrapping_mul(1_664_525).wrapping_add(1_013_904_223);
            (s >> 8) as f32 / (1 << 24) as f32
        };
        let xi = Vec3::new(2.0, 2.0, 2.0);
        for isa in Isa::ALL.into_iter().filter(|i| i.available()) {
            for m in (0..=40).chain([1015, 1016, 1017, 1023, CANDIDATES]) {
                let mut c = Candidates::new();
                let mut pos = Vec::new();
                for k in 0..m {
                    let p = match k {
                        3 => xi + Vec3::X,
                        5 => Vec3::NAN,
                        _ => Vec3::new(rand(), rand(), rand()) * 4.0,
                    };
                    (c.x[k], c.y[k], c.z[k]) = (p.x, p.y, p.z);
                    c.index[k] = (7 * k as u32 + 3) % 2048;
                    pos.push(p);
                }
                c.len = m;
                for r2 in [0.0, 0.3, 1.0, 2.5, 100.0] {
                    let want: Vec<u32> = (0..m)
                        .filter(|&k| (xi - pos[k]).length_squared() < r2)
                        .map(|k| c.index[k])
                        .collect();
                    assert_eq!(
                        c.within_on(isa, xi, r2),
                        want,
                        "{isa:?}, {m} candidates, r² {r2}"
                    );
                }
            }
        }
    }
}
