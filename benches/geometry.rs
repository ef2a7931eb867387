//! Criterion benchmarks of the geometry subsystem.
//!
//! * `voxelize`: a level-5 icosphere (20 480 triangles) on a 100³ grid at 1 and
//!   2 threads (throughput in cells);
//! * `inside`: single-point inside tests against the same mesh (per point);
//! * `marching_cubes`: iso-surface of a sphere's signed distance on 96³;
//! * `sample_surface`: boundary samples of the sphere mesh at spacing r/40.

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use detailflow::geometry::{marching_cubes, sample_mesh_surface, voxelize_mesh, ClosedMesh, Grid, IsoOptions, TriMesh};
use detailflow::par::Par;
use glam::Vec3;

fn geometry(c: &mut Criterion) {
    let mesh = ClosedMesh::new(TriMesh::icosphere(Vec3::ZERO, 1.0, 5)).unwrap();
    let grid = Grid::covering(mesh.bounds(), 2.0 / 96.0, 2).unwrap();
    let mut g = c.benchmark_group("voxelize");
    g.throughput(Throughput::Elements(grid.cells() as u64));
    for threads in [1, 2] {
        let par = Par::threads(threads).unwrap();
        g.bench_function(BenchmarkId::new("icosphere5_100", threads), |b| {
            b.iter(|| voxelize_mesh(&mesh, &grid, &par))
        });
    }
    g.finish();

    let points: Vec<Vec3> = (0..1000)
        .map(|k| {
            let t = k as f32 * 0.618;
            Vec3::new(t.sin(), (1.3 * t).cos(), (0.7 * t).sin()) * 1.1
        })
        .collect();
    let mut g = c.benchmark_group("inside");
    g.throughput(Throughput::Elements(points.len() as u64));
    g.bench_function("icosphere5_1000_points", |b| {
        b.iter(|| points.iter().filter(|&&p| mesh.contains(p)).count())
    });
    g.finish();

    let n = 96;
    let fgrid = Grid::new(Vec3::ZERO, 1.0 / n as f32, [n, n, n]).unwrap();
    let field: Vec<f32> = (0..fgrid.cells())
        .map(|i| 0.35 - fgrid.centre_of(i).distance(Vec3::splat(0.5)))
        .collect();
    let mut g = c.benchmark_group("marching_cubes");
    g.throughput(Throughput::Elements(fgrid.cells() as u64));
    g.sample_size(10);
    g.bench_function("sphere_96", |b| {
        b.iter(|| {
            marching_cubes(
                &field,
                &fgrid,
                &IsoOptions {
                    level: 0.0,
                    smoothing: 0,
                },
            )
        })
    });
    g.finish();

    let mut g = c.benchmark_group("sample_surface");
    g.sample_size(10);
    g.bench_function("icosphere5_h_r40", |b| {
        b.iter(|| sample_mesh_surface(mesh.mesh(), 1.0 / 40.0))
    });
    g.finish();
}

criterion_group!(benches, geometry);
criterion_main!(benches);
