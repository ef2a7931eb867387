//! Control benchmarks: the raster's row kernels (vector body vs scalar twin),
//! the block bodies of the cell raster and of the raster on nodes, and one
//! full raster update on a liquid lattice with and without the
//! early reject. The headline shares (`control_lbm`, `control_sph`) come
//! from `detailflow bench`.

use criterion::{criterion_group, criterion_main, Criterion};
use detailflow::control::raster::nodes::{
    gather_nodes, gather_nodes_v3, relative, scatter_node_sums, scatter_node_sums_v3, scatter_node_sums_v4, NodeFluid,
    NodeSums, Nodes, NODE_LANES,
};
use detailflow::control::raster::{
    gather_block, gather_block_v3, gather_row, gather_row_scalar, reach_mask, scatter_row, scatter_row_scalar,
    scatter_row_sums, scatter_row_sums_v3, Emitter, RowParticle, RowSample, Source, BLOCK, BLOCK_CELLS, SAMPLE_PLANES,
};
use detailflow::control::{ControlConfig, ControlKernel, ControlSet, Keys, LbmControl, Motion, SetParams};
use detailflow::lbm::{LbmConfig, LbmSolver};
use detailflow::par::Par;
use std::hint::black_box;

fn rows(c: &mut Criterion) {
    let k = ControlKernel::new(6.0);
    let u: [[f32; BLOCK]; 3] = std::array::from_fn(|a| std::array::from_fn(|l| 0.01 * (a + l) as f32));
    let fill = [1.0f32; BLOCK];
    let s = RowSample {
        u: [&u[0], &u[1], &u[2]],
        fill: &fill,
    };
    let p = RowParticle { x0: 3.3, dyz2: 4.0 };
    let e = Emitter {
        weight: 1.0,
        v: [0.1, 0.0, 0.0],
        t: [0.0, 0.05, 0.0],
        alpha: 0.5,
        dy: 1.0,
        dz: 1.7,
    };
    let mut g = c.benchmark_group("control_rows");
    g.bench_function("gather_vector", |b| {
        let mut acc = [[0.0f32; BLOCK]; 4];
        b.iter(|| gather_row(&k, black_box(p), &s, &mut acc))
    });
    g.bench_function("gather_scalar", |b| {
        let mut acc = [[0.0f32; BLOCK]; 4];
        b.iter(|| gather_row_scalar(&k, black_box(p), &s, &mut acc))
    });
    g.bench_function("scatter_vector", |b| {
        let mut acc = [[0.0f32; BLOCK]; 10];
        b.iter(|| scatter_row(&k, black_box(p), &e, true, &mut acc))
    });
    g.bench_function("scatter_scalar", |b| {
        let mut acc = [[0.0f32; BLOCK]; 10];
        b.iter(|| scatter_row_scalar(&k, black_box(p), &e, true, &mut acc))
    });
    g.finish();
}

/// One block as on the paper's T-junction: h = 19.2 cells, 22 particles
/// around it, every row liquid (samples `s`, particles `sources`).
struct TBlock {
    k: ControlKernel,
    o: [usize; 3],
    s: Vec<f32>,
    sources: Vec<Source>,
    list: Vec<u32>,
}

fn t_junction_block() -> TBlock {
    let k = ControlKernel::new(19.2);
    let o = [64usize, 16, 40];
    let mut seed = 7u64;
    let mut rnd = move || {
        seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        (seed >> 40) as f32 / (1u64 << 24) as f32
    };
    let s: Vec<f32> = (0..SAMPLE_PLANES * BLOCK_CELLS)
        .map(|i| {
            if (i / BLOCK) % SAMPLE_PLANES >= 3 {
                1.0
            } else {
                0.05 * rnd()
            }
        })
        .collect();
    let sources: Vec<Source> = (0..22)
        .map(|_| Source {
            p: [0, 1, 2].map(|a| o[a] as f32 + 4.0 + 30.0 * (rnd() - 0.5)),
            e: Emitter {
                weight: 1.0,
                v: [0.1, 0.0, 0.0],
                t: [0.0, 0.05, 0.0],
                alpha: 0.5,
                dy: 0.0,
                dz: 0.0,
            },
            attract: false,
        })
        .collect();
    let list = (0..sources.len() as u32).collect();
    TBlock { k, o, s, sources, list }
}

/// The cell raster on [`t_junction_block`]. Per iteration: each particle's
/// gather over the block (`gather_*`, rows its kernel reaches), or every
/// row's scatter sums (`scatter_*`); divide by `pairs` (printed) for the cost
/// per particle × row pair.
fn blocks(c: &mut Criterion) {
    let TBlock { k, o, s, sources, list } = t_junction_block();
    let reach: Vec<u64> = sources.iter().map(|q| reach_mask(&k, q.p, o)).collect();
    let pairs: u32 = reach.iter().map(|m| m.count_ones()).sum();
    eprintln!(
        "control_blocks: {} particles, {pairs} particle × row pairs per iteration",
        sources.len()
    );
    let mut g = c.benchmark_group("control_blocks");
    let v3 = pulp::x86::V3::try_new();
    g.bench_function("gather_portable", |b| {
        b.iter(|| {
            for (q, &m) in sources.iter().zip(&reach) {
                black_box(gather_block(&k, black_box(q.p), o, m, &s));
            }
        })
    });
    g.bench_function("scatter_portable", |b| {
        b.iter(|| {
            for r in 0..BLOCK * BLOCK {
                black_box(scatter_row_sums(&k, o, r, &list, &reach, black_box(&sources)));
            }
        })
    });
    if let Some(simd) = v3 {
        g.bench_function("gather_avx2", |b| {
            b.iter(|| {
                simd.vectorize(|| {
                    for (q, &m) in sources.iter().zip(&reach) {
                        black_box(gather_block_v3(simd, &k, black_box(q.p), o, m, &s));
                    }
                })
            })
        });
        g.bench_function("scatter_avx2", |b| {
            b.iter(|| {
                simd.vectorize(|| {
                    for r in 0..BLOCK * BLOCK {
                        black_box(scatter_row_sums_v3(simd, &k, o, r, &list, &reach, black_box(&sources)));
                    }
                })
            })
        });
    }
    g.finish();
}

/// The raster on nodes (`node_spacing` 2, the default at this h) on
/// [`t_junction_block`]. Per iteration, `gather_*`: the block's fluid
/// restricted to its nodes, then each particle over the node vectors it
/// reaches; `scatter_*`: the ten sums at every node vector, interpolated to
/// the 64 rows. Divide by `pairs` (printed) for the cost per particle ×
/// node-vector pair. A vector body that is much slower than about half its
/// portable twin has lost its AVX2 somewhere (ARCHITECTURE.md, "Control").
fn nodes(c: &mut Criterion) {
    let TBlock { k, o, s, sources, list } = t_junction_block();
    let nodes = Nodes::new(2);
    let rows = u64::MAX;
    let need = nodes.needed(rows);
    let rel: Vec<[f32; 3]> = sources.iter().map(|q| relative(q.p, o)).collect();
    let reach: Vec<u64> = rel.iter().map(|&r| need & nodes.reach(&k, r)).collect();
    let pairs: u32 = reach.iter().map(|m| m.count_ones()).sum();
    eprintln!(
        "control_nodes: {} particles, {pairs} particle × node-vector pairs per iteration",
        sources.len()
    );
    let base = o.map(|c| c as f32 + 0.5);
    let mut g = c.benchmark_group("control_nodes");
    let mut q: NodeFluid = [[0.0; NODE_LANES]; 4];
    let mut sums: NodeSums = [[0.0; NODE_LANES]; 10];
    let mut out = Box::new([[[0.0f32; BLOCK]; 10]; BLOCK * BLOCK]);
    g.bench_function("gather_portable", |b| {
        b.iter(|| {
            nodes.restrict(black_box(&s), rows, &mut q);
            for (&r, &m) in rel.iter().zip(&reach) {
                black_box(gather_nodes(&nodes, &k, black_box(r), m, &q));
            }
        })
    });
    g.bench_function("scatter_portable", |b| {
        b.iter(|| {
            for v in 0..nodes.vectors() {
                let acc = scatter_node_sums(&nodes, &k, base, v, &list, &reach, black_box(&sources));
                for (plane, lanes) in sums.iter_mut().zip(&acc) {
                    plane[v * BLOCK..][..BLOCK].copy_from_slice(lanes);
                }
            }
            nodes.interpolate(&sums, rows, 7, &mut out);
            black_box(&out);
        })
    });
    if let Some(simd) = pulp::x86::V3::try_new() {
        g.bench_function("gather_avx2", |b| {
            b.iter(|| {
                simd.vectorize(|| {
                    nodes.restrict(black_box(&s), rows, &mut q);
                    for (&r, &m) in rel.iter().zip(&reach) {
                        black_box(gather_nodes_v3(simd, &nodes, &k, black_box(r), m, &q));
                    }
                })
            })
        });
        g.bench_function("scatter_avx2", |b| {
            b.iter(|| {
                simd.vectorize(|| {
                    for v in 0..nodes.vectors() {
                        let acc = scatter_node_sums_v3(simd, &nodes, &k, base, v, &list, &reach, black_box(&sources));
                        for (plane, lanes) in sums.iter_mut().zip(&acc) {
                            plane[v * BLOCK..][..BLOCK].copy_from_slice(lanes);
                        }
                    }
                    nodes.interpolate(&sums, rows, 7, &mut out);
                    black_box(&out);
                })
            })
        });
    }
    if let Some(v4) = pulp::x86::V4::try_new() {
        g.bench_function("scatter_avx512", |b| {
            b.iter(|| {
                v4.vectorize(|| {
                    for pair in 0..nodes.vectors().div_ceil(2) {
                        let acc = scatter_node_sums_v4(v4, &nodes, &k, base, pair, &list, &reach, black_box(&sources));
                        for (plane, lanes) in sums.iter_mut().zip(&acc) {
                            plane[2 * pair * BLOCK..][..2 * BLOCK].copy_from_slice(lanes);
                        }
                    }
                    nodes.interpolate(&sums, rows, 7, &mut out);
                    black_box(&out);
                })
            })
        });
    }
    g.finish();
}

fn update(c: &mut Criterion) {
    let n = 64;
    let mut cfg = LbmConfig::periodic([n; 3], 0.6);
    cfg.force_field = true;
    let mut lbm = LbmSolver::new(cfg).unwrap();
    lbm.initialise(|x, _, _| (1.0, [0.01 * (x as f32 * 0.2).sin(), 0.0, 0.0]));
    let par = Par::threads(2).unwrap();
    let mut g = c.benchmark_group("control_update_64cubed_216_particles_h8");
    g.sample_size(10);
    for reject in [true, false] {
        let pts: Vec<[f32; 3]> = (0..216)
            .map(|i| [i % 6, (i / 6) % 6, i / 36].map(|q| 12.0 + 6.4 * q as f32))
            .collect();
        let set = ControlSet::new(
            "grid",
            Motion::Keys(Keys::fixed(&pts).unwrap()),
            SetParams {
                radius: Some(8.0),
                w_v: 0.01,
                w_a: 1e-4,
                ..SetParams::default()
            },
        )
        .unwrap();
        let mut ctl = LbmControl::new(
            vec![set],
            ControlConfig {
                early_reject: reject,
                ..ControlConfig::lbm()
            },
            &lbm,
        )
        .unwrap();
        g.bench_function(if reject { "early_reject" } else { "every_block" }, |b| {
            b.iter(|| ctl.update(&mut lbm, &par))
        });
    }
    g.finish();
}

criterion_group!(benches, rows, blocks, nodes, update);
criterion_main!(benches);
