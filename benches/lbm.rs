//! Criterion benchmarks of the LBM kernels.
//!
//! * `collide_kernel`: the SIMD collision kernel and its scalar twin on one
//!   in-cache run (compute cost only);
//! * `stream_collide`: full steps on a periodic box at 1 and 2 threads
//!   (throughput in cell updates). The lattice here is kept small so criterion
//!   finishes quickly; the memory-bound figure against the roofline is
//!   `detailflow bench --case lbm_fluid` on a 1.27 GB lattice;
//! * `free_surface_dam_break`: steps of a 96×60×48 dam break after release at
//!   1 and 2 threads (throughput in liquid cell updates). At 2 threads the
//!   stages below the pool's work threshold (`par::SHARE_FROM_NS`, 1 ms of
//!   estimated work) run on one thread, as they do in a user's run; at this
//!   size that is most of them, so the two figures come out close.

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use detailflow::lbm::collide::{collide_run, collide_run_scalar, Collision, Force};
use detailflow::lbm::d3q19::{Q, W};
use detailflow::lbm::{LbmConfig, LbmSolver};
use detailflow::par::Par;

fn kernel(c: &mut Criterion) {
    let n = 1024;
    let mut planes: Vec<Vec<f32>> = (0..Q)
        .map(|i| (0..n).map(|k| 1e-3 * W[i] * ((k * 7 + i) % 13) as f32).collect())
        .collect();
    let mut g = c.benchmark_group("collide_kernel");
    g.throughput(Throughput::Elements(n as u64));
    for (name, coll) in [
        ("bgk", Collision::bgk(0.6)),
        ("trt", Collision::trt(0.6)),
        ("trt_les", Collision::trt(0.6).with_les(0.1)),
    ] {
        let k = coll.params();
        g.bench_function(BenchmarkId::new("simd", name), |b| {
            b.iter(|| {
                let mut it = planes.iter_mut();
                let mut f: [&mut [f32]; Q] = core::array::from_fn(|_| it.next().unwrap().as_mut_slice());
                collide_run::<true>(&mut f, Force::None, &k);
            })
        });
        g.bench_function(BenchmarkId::new("scalar", name), |b| {
            b.iter(|| {
                let mut it = planes.iter_mut();
                let mut f: [&mut [f32]; Q] = core::array::from_fn(|_| it.next().unwrap().as_mut_slice());
                collide_run_scalar::<true>(&mut f, Force::None, &k);
            })
        });
    }
    g.finish();
}

fn steps(c: &mut Criterion) {
    let n = 96;
    let mut g = c.benchmark_group("stream_collide");
    g.sample_size(10);
    g.throughput(Throughput::Elements(2 * (n * n * n) as u64));
    for threads in [1, 2] {
        let par = Par::threads(threads).unwrap();
        let mut s = LbmSolver::new(LbmConfig::periodic([n, n, n], 0.6)).unwrap();
        g.bench_function(BenchmarkId::new("periodic_96", threads), |b| {
            b.iter(|| {
                s.step(&par);
                s.step(&par);
            })
        });
    }
    g.finish();
}

fn free_surface(c: &mut Criterion) {
    use detailflow::lbm::{Collision, Face, FreeSurfaceConfig, Phase};
    let a = 24;
    let cfg = LbmConfig {
        size: [4 * a, 5 * a / 2, 2 * a],
        faces: [[Face::Wall; 2]; 3],
        collision: Collision::bgk(0.51).with_les(0.1),
        body_force: [0.0, -0.0025 / a as f32, 0.0],
        force_field: false,
    };
    let mut g = c.benchmark_group("free_surface_dam_break");
    g.sample_size(10);
    for threads in [1, 2] {
        let par = Par::threads(threads).unwrap();
        let mut s = LbmSolver::new(cfg.clone()).unwrap();
        s.enable_free_surface(FreeSurfaceConfig::default(), |x, y, _| {
            if x < a && y < 2 * a {
                Phase::Liquid
            } else {
                Phase::Gas
            }
        });
        for _ in 0..200 {
            s.step(&par);
        }
        // throughput in liquid (non-gas) cell updates at the state after release
        g.throughput(Throughput::Elements(2 * s.fluid_cells() as u64));
        g.bench_function(BenchmarkId::new("step_pair", threads), |b| {
            b.iter(|| {
                s.step(&par);
                s.step(&par);
            })
        });
        // the same tank full, on the fluid-only path (no surface arrays, no surface pass): its
        // elements per second against step_pair's give the free surface's share of the rate
        let mut full = LbmSolver::new(cfg.clone()).unwrap();
        full.step(&par);
        full.step(&par);
        g.throughput(Throughput::Elements(2 * full.fluid_cells() as u64));
        g.bench_function(BenchmarkId::new("full_tank_step_pair", threads), |b| {
            b.iter(|| {
                full.step(&par);
                full.step(&par);
            })
        });
    }
    g.finish();
}

criterion_group!(benches, kernel, steps, free_surface);
criterion_main!(benches);
