//! A controlled SPH step allocates nothing once its buffers have reached
//! their sizes: the binned pair search (fluid bins, element-sum planes,
//! tiles) reuse their storage, also with `interval > 1` (water
//! pulled into a target above the surface, DFSPH; 1 and 2 threads, stepping
//! inside `Par::install`). The count starts after 150 warm-up steps.

use detailflow::control::functions::MovingSphere;
use detailflow::control::{ControlConfig, ControlSet, Motion, SetParams, SphControl};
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
fn controlled_stepping_allocates_nothing() {
    let d = 0.025;
    for (threads, interval) in [(1, 1), (2, 1), (2, 4)] {
        let par = Par::threads(threads).unwrap();
        let mut walls = Boundary::new();
        walls.add_tank([0.0; 3], [0.4, 0.6, 0.4], d, 2, false);
        let mut cfg = SphConfig::water(d, ([-0.2; 3], [0.6, 0.8, 0.6]));
        cfg.dt_max = 2e-3;
        let mut sph = SphSolver::<CubicSpline, _>::new(cfg, Dfsph::default(), walls, &par).unwrap();
        sph.add_fluid(&box_lattice([0.0; 3], [0.4, 0.2, 0.4], d), |_| [0.0; 3])
            .unwrap();
        let target = MovingSphere::new([0.2, 0.25, 0.2], 0.1, [0.0; 3], 0.04).unwrap();
        let set = ControlSet::new(
            "target",
            Motion::Function(Box::new(target)),
            SetParams {
                w_a: 100.0,
                w_v: 5.0,
                ..SetParams::default()
            },
        )
        .unwrap();
        let config = ControlConfig {
            interval,
            fade_gravity: true,
            ..ControlConfig::sph()
        };
        let mut ctl = SphControl::new(vec![set], config, &sph).unwrap();
        par.install(|| {
            for _ in 0..150 {
                ctl.step(&mut sph, &par).unwrap(); // warm-up: buffers grow to their sizes
            }
        });
        let before = ALLOCS.load(Ordering::SeqCst);
        par.install(|| {
            for _ in 0..60 {
                ctl.step(&mut sph, &par).unwrap();
            }
        });
        let during = ALLOCS.load(Ordering::SeqCst) - before;
        assert!(ctl.stats.controlled_elements > 0);
        assert_eq!(
            during, 0,
            "{threads} thread(s), interval {interval}: {during} allocations during 60 steps"
        );
    }
}
