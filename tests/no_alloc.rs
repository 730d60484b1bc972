//! No heap allocation in the substep after warm-up, for each solver: a
//! counting global allocator sees none on the pool's threads, where the
//! substep runs, over 200 substeps of wind over hills (with set changes,
//! wrapping, the ghosts' interpolation and the neighbour lists, which every
//! substep rebuilds), once the arrays and the lists have grown.
//!
//! The same holds for background stepping (`Background::simulate` and
//! `fetch_results`), the worker's publishing of its views included.
//!
//! The calling thread hands each substep to the pool (`ThreadPool::install`),
//! whose queue for jobs from outside (crossbeam's `Injector`) takes a new
//! block of 63 slots (about 1.5 KB) every 63 hand-offs: at most one
//! allocation per 63 substeps there, and nothing else.

use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use windsph::glam::Vec3;
use windsph::{Background, Config, Domain, HeightField, Solver};

struct Counting;
static ARMED: AtomicBool = AtomicBool::new(false);
/// On the pool's threads: the substep's own work.
static POOL: AtomicUsize = AtomicUsize::new(0);
static POOL_BYTES: AtomicUsize = AtomicUsize::new(0);
/// On the calling thread.
static CALLER: AtomicUsize = AtomicUsize::new(0);
static CALLER_LARGEST: AtomicUsize = AtomicUsize::new(0);

fn count(size: usize) {
    if !ARMED.load(Ordering::Relaxed) {
        return;
    }
    // A thread-local read: it allocates nothing.
    if rayon::current_thread_index().is_some() {
        POOL.fetch_add(1, Ordering::Relaxed);
        POOL_BYTES.fetch_add(size, Ordering::Relaxed);
    } else {
        CALLER.fetch_add(1, Ordering::Relaxed);
        CALLER_LARGEST.fetch_max(size, Ordering::Relaxed);
    }
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        count(layout.size());
        // SAFETY: forwarded unchanged.
        unsafe { System.alloc(layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        count(new_size);
        // SAFETY: forwarded unchanged.
        unsafe { System.realloc(ptr, layout, new_size) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: forwarded unchanged.
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static ALLOC: Counting = Counting;

/// Substeps counted, enough to span three of the pool queue's blocks.
const ARMED_SUBSTEPS: usize = 200;
/// The pool's queue: one block per this many hand-offs.
const QUEUE_BLOCK_SLOTS: usize = 63;
/// A block's bytes (63 slots of a 16-byte job and an 8-byte state, and a link), rounded up.
const QUEUE_BLOCK_BYTES: usize = 2048;

#[test]
fn no_heap_allocation_in_the_substep_after_warm_up() {
    for solver in [Solver::Wcsph, Solver::Dfsph] {
        for counter in [&POOL, &POOL_BYTES, &CALLER, &CALLER_LARGEST] {
            counter.store(0, Ordering::SeqCst);
        }
        let mut cfg = Config::default();
        cfg.half_extent_x_m = 200.0;
        cfg.half_extent_y_m = 200.0;
        cfg.height_m = 200.0;
        cfg.threads = 2;
        cfg.solver = solver;
        let mut d = Domain::new(cfg).unwrap();
        let hills = HeightField::from_fn(121, 121, 10.0, -600.0, -600.0, |x, y| {
            40.0 * (x / 90.0).sin() * (y / 110.0).cos()
        })
        .unwrap();
        d.load_heightmap(hills).unwrap();
        d.set_global_wind(Vec3::new(20.0, 7.0, 0.0)).unwrap();
        for _ in 0..30 {
            d.substep(1.0).unwrap();
        }
        ARMED.store(true, Ordering::SeqCst);
        for _ in 0..ARMED_SUBSTEPS {
            d.substep(1.0).unwrap();
        }
        ARMED.store(false, Ordering::SeqCst);
        let (n, bytes) = (
            POOL.load(Ordering::SeqCst),
            POOL_BYTES.load(Ordering::SeqCst),
        );
        assert_eq!(
            n, 0,
            "{solver:?}: {n} allocations ({bytes} bytes) on the pool's threads in {ARMED_SUBSTEPS} substeps after warm-up"
        );
        let (n, largest) = (
            CALLER.load(Ordering::SeqCst),
            CALLER_LARGEST.load(Ordering::SeqCst),
        );
        let blocks = ARMED_SUBSTEPS.div_ceil(QUEUE_BLOCK_SLOTS);
        assert!(
            n <= blocks && largest <= QUEUE_BLOCK_BYTES,
            "{solver:?}: {n} allocations (the largest {largest} bytes) on the calling thread in \
             {ARMED_SUBSTEPS} substeps; the pool's queue takes at most {blocks} blocks of at most {QUEUE_BLOCK_BYTES} bytes"
        );
        eprintln!("{solver:?}: calling thread {n} allocations, largest {largest} bytes");

        // Background stepping: the worker's hand-offs, its publishing into
        // the views and the caller's simulate and fetch allocate nothing
        // once the views exist. The centre is set every frame, as
        // following an aircraft does, but stays put: a region that moves
        // over new terrain may need more ghosts, and its arrays grow.
        let bg = Background::new(d);
        let frame = |_: usize| {
            bg.set_center(0.0, 0.0).unwrap();
            bg.simulate(1.0 / 20.0).unwrap();
            assert!(bg.fetch_results(true).unwrap());
        };
        for k in 0..WARM_FRAMES {
            frame(k);
        }
        let substeps_before = bg.read().stats().substeps_total;
        for counter in [&POOL, &POOL_BYTES, &CALLER, &CALLER_LARGEST] {
            counter.store(0, Ordering::SeqCst);
        }
        ARMED.store(true, Ordering::SeqCst);
        for k in WARM_FRAMES..WARM_FRAMES + ARMED_FRAMES {
            frame(k);
        }
        ARMED.store(false, Ordering::SeqCst);
        let substeps = (bg.read().stats().substeps_total - substeps_before) as usize;
        assert!(substeps > 0, "no substep in {ARMED_FRAMES} frames");
        let (n, bytes) = (
            POOL.load(Ordering::SeqCst),
            POOL_BYTES.load(Ordering::SeqCst),
        );
        assert_eq!(
            n, 0,
            "{solver:?}, background: {n} allocations ({bytes} bytes) on the pool's threads in {ARMED_FRAMES} frames"
        );
        let (n, largest) = (
            CALLER.load(Ordering::SeqCst),
            CALLER_LARGEST.load(Ordering::SeqCst),
        );
        // A hand-off per substep and one per frame's set_center.
        let blocks = (substeps + ARMED_FRAMES).div_ceil(QUEUE_BLOCK_SLOTS);
        assert!(
            n <= blocks && largest <= QUEUE_BLOCK_BYTES,
            "{solver:?}, background: {n} allocations (the largest {largest} bytes) off the pool in \
             {ARMED_FRAMES} frames of {substeps} substeps; the pool's queue takes at most {blocks} blocks"
        );
        eprintln!("{solver:?}, background: {n} allocations off the pool, largest {largest} bytes, {substeps} substeps");
    }
}

/// Frames of background stepping before counting.
const WARM_FRAMES: usize = 60;
/// Frames of background stepping counted.
const ARMED_FRAMES: usize = 60;
