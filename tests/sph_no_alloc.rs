//! An SPH step allocates nothing once its buffers have reached their sizes:
//! grid, neighbour lists, pair gradients, solver scratch and the reorder's
//! spare plane are all reused (a tank of water at rest, DFSPH, viscosity and
//! XSPH on, reorders included; 1 and 2 threads, stepping inside `Par::install`).
//! The lists grow (amortised, `Vec` doubling) while the water settles, so the
//! count starts after 200 warm-up steps.

use detailflow::par::Par;
use detailflow::sph::{box_lattice, Boundary, CubicSpline, Dfsph, SphConfig, SphSolver};
use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicUsize, Ordering};

struct Counting;
static ALLOCS: AtomicUsize = AtomicUsize::new(0);

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        ALLOCS.fetch_add(1, Ordering::Relaxed);
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        ALLOCS.fetch_add(1, Ordering::Relaxed);
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

#[test]
fn stepping_allocates_nothing() {
    let d = 0.02;
    for threads in [1, 2] {
        let par = Par::threads(threads).unwrap();
        let mut walls = Boundary::new();
        walls.add_tank([0.0; 3], [0.3, 0.3, 0.2], d, 2, false);
        let mut cfg = SphConfig::water(d, ([-0.1; 3], [0.4, 0.4, 0.3]));
        cfg.viscosity = 1e-4;
        cfg.xsph = 0.05;
        cfg.reorder_interval = 4;
        let mut sph = SphSolver::<CubicSpline, _>::new(cfg, Dfsph::default(), walls, &par).unwrap();
        sph.add_fluid(&box_lattice([0.0; 3], [0.3, 0.16, 0.2], d), |_| [0.0; 3])
            .unwrap();
        par.install(|| {
            for _ in 0..200 {
                sph.step(&par).unwrap(); // warm-up: buffers grow to their sizes while the water settles
            }
        });
        let before = ALLOCS.load(Ordering::SeqCst);
        par.install(|| {
            for _ in 0..100 {
                sph.step(&par).unwrap();
            }
        });
        let during = ALLOCS.load(Ordering::SeqCst) - before;
        assert_eq!(during, 0, "{threads} thread(s): {during} allocations during 100 steps");
    }
}
