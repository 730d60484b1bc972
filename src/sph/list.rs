//! Neighbour lists: each SPH particle's fluid neighbours within the support
//! radius, found once per substep from the cell grid (the candidates of a
//! run of particles a few cells along one row gathered once for all of
//! them, `CellGrid::gather_run`) and read by every
//! pass of the substep that gathers over them (density, forces; DFSPH's
//! solves and corrections). Frozen particles get no list, only a mark of
//! whether any SPH particle lists them (the passes of the open boundary and
//! the lid's slip scan those alone): most of the ring and the lid lie out of
//! the SPH set's reach, and listing them cost more than the lists saved.
//!
//! A list holds the neighbours in the order the grid's scan finds them, so a
//! pass that reads it sums in the same order as one that scans: the same
//! result to the bit, at the cost of one scan per substep instead of one per
//! pass. The lists are stored per fixed chunk of particles (each chunk's
//! offsets and indices together), so that they build in parallel, in an
//! order that does not depend on the number of threads, and, once grown,
//! without allocation.

use super::grid::Candidates;
use super::{CellGrid, Set};
use glam::Vec3;
use rayon::prelude::*;
use std::sync::atomic::{AtomicBool, Ordering};

/// Particles per chunk of lists.
pub(crate) const CHUNK: usize = 1024;
/// How a chunk's room for entries grows.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Room {
    /// Entries per particle a chunk makes room for with its first entry.
    pub first: usize,
    /// Room is added once the entries fill more than this part of it…
    pub grow_at: f32,
    /// …up to this many times the entries. `grow_at · grow_to` is well
    /// above 1, so that entries that creep up grow the room in a few large
    /// steps, not in a small one at every substep.
    pub grow_to: f32,
    /// Whether a chunk makes its first room with its first entry (else with
    /// its first particle).
    pub lazy: bool,
}

/// Fluid lists: above the 33 neighbours of a lattice at h = 2Δ in 3D; every
/// chunk holds about as many, and a flow whose clustering slowly rises (a
/// developing flow does) grows them in its first substeps, not after. Which
/// chunks hold SPH particles shifts as particles move between chunks: every
/// chunk has room from the start.
const FLUID_ROOM: Room = Room {
    first: 40,
    grow_at: 0.85,
    grow_to: 1.5,
    lazy: false,
};

#[derive(Debug, Default)]
pub struct NeighbourList {
    chunks: Vec<Chunk>,
    len: usize,
    /// Whether some SPH particle lists the particle.
    reached: Vec<AtomicBool>,
}

/// Writes one chunk's lists: [`ListWriter::next_particle`] before each
/// particle's entries, [`ListWriter::close`] after the last.
pub(crate) struct ListWriter<'a> {
    chunk: &'a mut Chunk,
    room: Room,
}

impl ListWriter<'_> {
    /// Starts the next particle's list.
    #[inline(always)]
    pub fn next_particle(&mut self) {
        if self.chunk.start.capacity() == 0 {
            self.chunk.start.reserve_exact(CHUNK + 1);
            if !self.room.lazy {
                self.chunk.index.reserve_exact(CHUNK * self.room.first);
            }
        }
        self.chunk.start.push(self.chunk.index.len() as u32);
    }

    #[inline(always)]
    pub fn push(&mut self, j: usize) {
        if self.room.lazy && self.chunk.index.capacity() == 0 {
            self.chunk.index.reserve_exact(CHUNK * self.room.first);
        }
        self.chunk.index.push(j as u32);
    }

    /// Adds entries to the current particle's list.
    #[inline(always)]
    pub fn extend(&mut self, js: &[u32]) {
        if self.room.lazy && self.chunk.index.capacity() == 0 {
            self.chunk.index.reserve_exact(CHUNK * self.room.first);
        }
        self.chunk.index.extend_from_slice(js);
    }

    /// Ends the chunk, growing its room by [`Room`]'s rule.
    pub fn close(self) {
        debug_assert!(self.room.grow_at * self.room.grow_to >= 1.25);
        let chunk = self.chunk;
        chunk.start.push(chunk.index.len() as u32);
        let (len, room) = (chunk.index.len(), chunk.index.capacity());
        if len as f32 > self.room.grow_at * room as f32 {
            let want = (self.room.grow_to * len as f32) as usize;
            chunk.index.reserve_exact(want.saturating_sub(len));
        }
    }
}

#[derive(Clone, Debug, Default)]
struct Chunk {
    /// `start[k]..start[k + 1]` are the entries of the chunk's k-th particle.
    start: Vec<u32>,
    index: Vec<u32>,
}

impl NeighbourList {
    /// Lists, for every SPH particle of `pos`, the particles of `grid` (built
    /// over `pos`) closer than √`radius2`, the particle itself included;
    /// other particles get empty lists, and are marked reached where an SPH
    /// particle lists them.
    pub fn build(&mut self, grid: &CellGrid, pos: &[Vec3], set: &[Set], radius2: f32) {
        let n = pos.len();
        self.writers(n, FLUID_ROOM)
            .enumerate()
            .for_each(|(c, mut writer)| {
                // Per run of particles in a few cells of one row, their
                // candidates gathered once (`CellGrid::gather_run`): a
                // query per particle read 25 rows and tested each row's
                // candidates in a loop of its own, whose end the branch
                // predictor cannot know.
                let mut run = Candidates::new();
                let end = ((c + 1) * CHUNK).min(n);
                let mut i = c * CHUNK;
                while i < end {
                    let first = pos[i];
                    let mut e = i + 1;
                    while e < end && grid.in_run(first, pos[e]) {
                        e += 1;
                    }
                    let sph = (i..e).any(|q| set[q] == Set::Sph);
                    let gathered = sph && grid.gather_run(pos, first, &mut run);
                    for q in i..e {
                        writer.next_particle();
                        if set[q] != Set::Sph {
                            continue;
                        }
                        if gathered {
                            writer.extend(run.within(pos[q], radius2));
                        } else {
                            grid.for_each_neighbour(pos, pos[q], radius2, |j, _, _| writer.push(j));
                        }
                    }
                    i = e;
                }
                writer.close();
            });
        // A pass of its own: marking inside the scan, one more branch per
        // candidate, was 3% slower on `pine` (101.5 against 98.7 ms a
        // substep, five alternated pairs).
        self.reached.resize_with(n, || AtomicBool::new(false));
        self.reached
            .par_iter()
            .for_each(|r| r.store(false, Ordering::Relaxed));
        let reached = &self.reached;
        self.chunks.par_iter().for_each(|chunk| {
            for &j in &chunk.index {
                let j = j as usize;
                if set[j] != Set::Sph && !reached[j].load(Ordering::Relaxed) {
                    reached[j].store(true, Ordering::Relaxed);
                }
            }
        });
    }

    /// Whether some SPH particle lists particle `i`: for a frozen particle,
    /// whether it has SPH neighbours (the relation is symmetric).
    #[inline(always)]
    pub fn reached(&self, i: usize) -> bool {
        self.reached[i].load(Ordering::Relaxed)
    }

    /// The neighbours of particle `i`, in the order of the grid's scan.
    #[inline(always)]
    pub fn of(&self, i: usize) -> &[u32] {
        debug_assert!(i < self.len);
        let chunk = &self.chunks[i / CHUNK];
        let k = i % CHUNK;
        &chunk.index[chunk.start[k] as usize..chunk.start[k + 1] as usize]
    }

    /// Calls `f(j, xi − xj, r²)` for every listed neighbour j of `i` closer
    /// than √`radius2` (all of them while the positions are those the list
    /// was built with): what [`CellGrid::for_each_neighbour`] at `pos[i]`
    /// calls, in its order.
    #[inline(always)]
    pub fn for_each(&self, pos: &[Vec3], i: usize, radius2: f32, f: impl FnMut(usize, Vec3, f32)) {
        self.for_each_of(i, pos[i], pos, radius2, f);
    }

    /// [`NeighbourList::for_each`] for a list of particles of another set
    /// (`others`: the ghosts), from `xi`, particle i's position.
    #[inline(always)]
    pub fn for_each_of(
        &self,
        i: usize,
        xi: Vec3,
        others: &[Vec3],
        radius2: f32,
        mut f: impl FnMut(usize, Vec3, f32),
    ) {
        for &j in self.of(i) {
            let j = j as usize;
            let rij = xi - others[j];
            let r2 = rij.length_squared();
            if r2 < radius2 {
                f(j, rij, r2);
            }
        }
    }

    /// Writers of the lists of `n` particles, one per chunk of [`CHUNK`]
    /// particles in order, for a pass that finds the entries itself (the
    /// density pass, the ghosts), whose room grows by `room`.
    pub(crate) fn writers(
        &mut self,
        n: usize,
        room: Room,
    ) -> impl IndexedParallelIterator<Item = ListWriter<'_>> {
        self.len = n;
        self.chunks.resize_with(n.div_ceil(CHUNK), Chunk::default);
        self.chunks.par_iter_mut().map(move |chunk| {
            chunk.start.clear();
            chunk.index.clear();
            ListWriter { chunk, room }
        })
    }

    /// Entries held, all particles together.
    pub fn entries(&self) -> usize {
        self.chunks.iter().map(|c| c.index.len()).sum()
    }

    /// Heap memory held, bytes.
    pub fn heap_bytes(&self) -> usize {
        self.chunks.capacity() * std::mem::size_of::<Chunk>()
            + self
                .chunks
                .iter()
                .map(|c| 4 * (c.start.capacity() + c.index.capacity()))
                .sum::<usize>()
            + self.reached.capacity()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every SPH particle's list holds what the grid's scan finds at it, in
    /// the scan's order, across chunk boundaries and with parked particles
    /// left out, in runs whose candidates fit and in a cluster where they
    /// do not; a frozen particle is reached exactly where the scan at it
    /// finds an SPH particle.
    #[test]
    fn a_list_holds_the_scans_neighbours_in_its_order() {
        let mut pos = Vec::new();
        let mut s = 1u32;
        let mut rand = || {
            s = s.wrapping_mul(1_664_525).wrapping_add(1_013_904_223);
            (s >> 8) as f32 / (1 << 24) as f32
        };
        for _ in 0..3000 {
            pos.push(Vec3::new(rand(), rand(), rand()) * 12.0);
        }
        // A cluster whose runs hold more candidates than a run gathers.
        let cluster = Vec3::new(3.0, 3.0, 3.0);
        for _ in 0..1200 {
            pos.push(cluster + Vec3::new(rand(), rand(), rand()) * 0.5);
        }
        let mut set = vec![Set::Sph; pos.len()];
        for i in (0..pos.len()).step_by(7) {
            set[i] = Set::Parked;
        }
        // A ring beyond x = 7: within the radius of the SPH set at its
        // inner edge, out of reach farther out.
        for (s, p) in set.iter_mut().zip(&pos) {
            if p.x > 7.0 && *s == Set::Sph {
                *s = Set::Ring;
            }
        }
        let (radius, mut perm) = (1.5f32, Vec::new());
        let mut grid = CellGrid::default();
        grid.build_without(&pos, radius, false, &mut perm, |i| set[i] == Set::Parked);
        let pos: Vec<Vec3> = perm.iter().map(|&k| pos[k as usize]).collect();
        let set: Vec<Set> = perm.iter().map(|&k| set[k as usize]).collect();
        let mut list = NeighbourList::default();
        list.build(&grid, &pos, &set, radius * radius);
        let mut total = 0;
        let (mut reached, mut unreached) = (0, 0);
        for i in 0..pos.len() {
            let mut scanned = Vec::new();
            grid.for_each_neighbour(&pos, pos[i], radius * radius, |j, rij, r2| {
                scanned.push((j, rij, r2))
            });
            let mut got = Vec::new();
            list.for_each(&pos, i, radius * radius, |j, rij, r2| {
                got.push((j, rij, r2))
            });
            if set[i] == Set::Sph {
                assert_eq!(got, scanned, "particle {i}");
                assert!(got.iter().all(|&(j, _, _)| set[j] != Set::Parked));
            } else {
                assert!(got.is_empty());
                let near_sph = scanned.iter().any(|&(j, _, _)| set[j] == Set::Sph);
                assert_eq!(list.reached(i), near_sph && set[i] != Set::Parked, "{i}");
                if set[i] == Set::Ring {
                    *if near_sph {
                        &mut reached
                    } else {
                        &mut unreached
                    } += 1;
                }
            }
            total += got.len();
        }
        assert!(reached > 100 && unreached > 10, "{reached} {unreached}");
        let mut run = Candidates::new();
        assert!(!grid.gather_run(&pos, cluster, &mut run));
        assert!(grid.gather_run(&pos, Vec3::splat(9.0), &mut run) && run.len > 0);
        assert_eq!(list.entries(), total);
        let sph = set.iter().filter(|&&s| s == Set::Sph).count();
        assert!(total > 10 * sph, "{total} entries, {sph} SPH particles");
    }
}
