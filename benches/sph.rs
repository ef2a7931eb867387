//! Criterion benchmarks of the SPH solver.
//!
//! * `sph_neighbours`: grid build + neighbour lists for 125 000 particles on a
//!   jittered lattice, support radius 2 × spacing (~29 neighbours), 1 and 2 threads;
//! * `sph_candidates`: the SIMD candidate tests (generic pulp body, AVX-512
//!   compressed stores) against their scalar twin on one in-cache range;
//! * `sph_dfsph_dam_break`: one DFSPH step (dt 2 ms) of the dam-break scene of
//!   `detailflow bench` (16 000 fluid + 33 000 boundary particles), 1 and 2
//!   threads, measured from a state 0.2 s into the collapse.

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use detailflow::bench::sph::{dam_break_scene, jittered_lattice};
use detailflow::par::Par;
use detailflow::sph::{select_scalar, select_simd, select_v4, Candidates, Grid, NeighbourLists};
use std::mem::MaybeUninit;

fn neighbours(c: &mut Criterion) {
    let d = 0.01f32;
    let (mut p, lo, hi) = jittered_lattice(50, d);
    let mut grid = Grid::new(lo, hi, 2.0 * d);
    grid.build(p.positions(), &Par::Seq).unwrap();
    p.permute(grid.sorted());
    let mut lists = NeighbourLists::default();
    let mut g = c.benchmark_group("sph_neighbours");
    g.sample_size(20);
    g.throughput(Throughput::Elements(p.len() as u64));
    for threads in [1, 2] {
        let par = Par::threads(threads).unwrap();
        g.bench_function(BenchmarkId::new("jittered_125k", threads), |b| {
            b.iter(|| {
                par.install(|| {
                    grid.build(p.positions(), &par).unwrap();
                    lists.build(p.positions(), &grid, 2.0 * d, None, &par);
                })
            })
        });
    }
    g.finish();
}

fn candidates(c: &mut Criterion) {
    let n = 4096;
    let x: Vec<f32> = (0..n).map(|k| ((k * 37) % 101) as f32 / 101.0).collect();
    let y: Vec<f32> = (0..n).map(|k| ((k * 53) % 103) as f32 / 103.0).collect();
    let z: Vec<f32> = (0..n).map(|k| ((k * 71) % 107) as f32 / 107.0).collect();
    let idx: Vec<u32> = (0..n as u32).collect();
    let cand = Candidates {
        x: &x,
        y: &y,
        z: &z,
        idx: &idx,
        p: [0.5; 3],
        r2: 0.1,
        skip: u32::MAX,
    };
    let mut out = vec![MaybeUninit::uninit(); n + 16];
    let mut g = c.benchmark_group("sph_candidates");
    g.throughput(Throughput::Elements(n as u64));
    g.bench_function("scalar", |b| b.iter(|| select_scalar(cand, &mut out)));
    struct Op<'a>(Candidates<'a>, &'a mut [MaybeUninit<u32>]);
    impl pulp::WithSimd for Op<'_> {
        type Output = usize;
        #[inline(always)]
        fn with_simd<S: pulp::Simd>(self, simd: S) -> usize {
            select_simd(simd, self.0, self.1)
        }
    }
    g.bench_function("simd", |b| b.iter(|| pulp::Arch::new().dispatch(Op(cand, &mut out))));
    if let Some(v4) = pulp::x86::V4::try_new() {
        g.bench_function("v4_compress", |b| {
            b.iter(|| v4.vectorize(|| select_v4(v4, cand, &mut out)))
        });
    }
    g.finish();
}

fn dam_break(c: &mut Criterion) {
    let mut g = c.benchmark_group("sph_dfsph_dam_break");
    g.sample_size(10);
    for threads in [1, 2] {
        let par = Par::threads(threads).unwrap();
        let mut sph = dam_break_scene(false, &par).unwrap();
        par.install(|| {
            for _ in 0..100 {
                sph.step(&par).unwrap();
            }
        });
        g.throughput(Throughput::Elements(sph.particles().len() as u64));
        g.bench_function(BenchmarkId::new("step_16k", threads), |b| {
            b.iter(|| par.install(|| sph.step(&par).unwrap()))
        });
    }
    g.finish();
}

criterion_group!(benches, neighbours, candidates, dam_break);
criterion_main!(benches);
