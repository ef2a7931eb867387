//! A step allocates nothing: the sweep, the boundary passes and the thread
//! pool work on memory set up when the solver was built. (Stepping from
//! outside the pool, each entry hands rayon a job, and its injector queue
//! takes a small block every ~63 entries; inside `Par::install` nothing.)

use detailflow::lbm::{Collision, Face, LbmConfig, LbmSolver};
use detailflow::par::Par;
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
}

#[global_allocator]
static GLOBAL: Counting = Counting;

#[test]
fn stepping_allocates_nothing() {
    // every boundary kind, a force, and enough cells to split over two threads
    let cfg = LbmConfig {
        size: [48, 40, 40],
        faces: [
            [Face::Inflow([0.03, 0.0, 0.0]), Face::Outflow],
            [Face::Wall, Face::MovingWall([0.02, 0.0, 0.0])],
            [Face::Periodic; 2],
        ],
        collision: Collision::trt(0.7).with_les(0.1),
        body_force: [1e-6, 0.0, 0.0],
        force_field: false,
    };
    let mut s = LbmSolver::new(cfg).unwrap();
    s.add_obstacle(|x, y, z| (x as i32 - 20).pow(2) + (y as i32 - 20).pow(2) + (z as i32 - 20).pow(2) < 36);
    // one thread, two with the default sharing threshold, two sharing every stage
    for (threads, share_from) in [(1, 0), (2, detailflow::par::SHARE_FROM_NS), (2, 0)] {
        let par = Par::threads(threads).unwrap().sharing_from(share_from);
        for _ in 0..4 {
            s.step(&par); // warm-up: thread start-up and first-use allocations
        }
        // ... and inside the pool, as the SPH no-alloc tests do: a fresh CI run
        // once saw 3 allocations in the window below after the four steps above
        // alone (not reproduced in 95 runs; most likely a one-time allocation of
        // the pool on a worker's first steal, whose timing varies)
        par.install(|| {
            for _ in 0..50 {
                s.step(&par);
            }
        });
        let before = ALLOCS.load(Ordering::SeqCst);
        par.install(|| {
            for _ in 0..200 {
                s.step(&par);
            }
        });
        let during = ALLOCS.load(Ordering::SeqCst) - before;
        assert_eq!(
            during, 0,
            "{threads} thread(s) sharing from {share_from} ns: {during} allocations during 200 steps inside the pool"
        );
    }
}
