//! No heap allocation in the substep after warm-up, for each solver: a
//! counting global allocator sees none over 30 substeps of wind over hills (with set changes,
//! wrapping, the ghosts' interpolation and the neighbour lists, which every substep
//! rebuilds), once the arrays and the lists have grown.

use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use windsph::glam::Vec3;
use windsph::{Config, Domain, HeightField, Solver};

struct Counting;
static ARMED: AtomicBool = AtomicBool::new(false);
static ALLOCATIONS: AtomicUsize = AtomicUsize::new(0);
static BYTES: AtomicUsize = AtomicUsize::new(0);

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        if ARMED.load(Ordering::Relaxed) {
            ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
            BYTES.fetch_add(layout.size(), Ordering::Relaxed);
        }
        // SAFETY: forwarded unchanged.
        unsafe { System.alloc(layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        if ARMED.load(Ordering::Relaxed) {
            ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
            BYTES.fetch_add(new_size, Ordering::Relaxed);
        }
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

#[test]
fn no_heap_allocation_in_the_substep_after_warm_up() {
    for solver in [Solver::Wcsph, Solver::Dfsph] {
        ALLOCATIONS.store(0, Ordering::SeqCst);
        BYTES.store(0, Ordering::SeqCst);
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
        for _ in 0..30 {
            d.substep(1.0).unwrap();
        }
        ARMED.store(false, Ordering::SeqCst);
        let (n, bytes) = (
            ALLOCATIONS.load(Ordering::SeqCst),
            BYTES.load(Ordering::SeqCst),
        );
        assert_eq!(
            n, 0,
            "{solver:?}: {n} allocations ({bytes} bytes) in 30 substeps after warm-up"
        );
    }
}
