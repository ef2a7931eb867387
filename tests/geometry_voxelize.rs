//! Voxelisation: a sphere mesh against the analytic volume, the row
//! algorithm against the per-cell inside test on every cell (including grids
//! whose cell centres lie exactly on faces, edges and vertices), threads,
//! and the box and sphere shapes.

use detailflow::geometry::{voxelize_mesh, Aabb, ClosedMesh, Grid, Shape, TriMesh};
use detailflow::par::Par;
use glam::Vec3;
use std::f64::consts::PI;
use std::sync::Arc;

fn count(mask: &[bool]) -> usize {
    mask.iter().filter(|&&v| v).count()
}

/// Every cell of the row voxeliser agrees with `ClosedMesh::contains`.
fn agrees_cell_by_cell(mesh: &ClosedMesh, grid: &Grid) -> usize {
    let (mask, stats) = voxelize_mesh(mesh, grid, &Par::Seq);
    let [nx, ny, nz] = grid.dims();
    for k in 0..nz {
        for j in 0..ny {
            for i in 0..nx {
                let want = mesh.contains(grid.centre(i, j, k));
                assert_eq!(
                    mask[grid.index(i, j, k)],
                    want,
                    "cell {i} {j} {k} at {}",
                    grid.centre(i, j, k)
                );
            }
        }
    }
    assert_eq!(stats.inside_cells, count(&mask));
    stats.fallback_rows
}

#[test]
fn sphere_mesh_volume_matches_the_analytic_sphere() {
    let r = 1.0;
    let mesh = ClosedMesh::new(TriMesh::icosphere(Vec3::ZERO, r, 5)).unwrap();
    let grid = Grid::covering(mesh.bounds(), 2.0 * r / 96.0, 2).unwrap();
    let par = Par::threads(2).unwrap();
    let t = std::time::Instant::now();
    let (mask, stats) = voxelize_mesh(&mesh, &grid, &par);
    let secs = t.elapsed().as_secs_f64();
    let h = grid.spacing() as f64;
    let v = count(&mask) as f64 * h.powi(3);
    let exact = 4.0 / 3.0 * PI * (r as f64).powi(3);
    let rel_mesh = (v - mesh.volume()) / mesh.volume();
    let rel_exact = (v - exact) / exact;
    println!(
        "sphere r=1, 20480 triangles, grid {:?} (h = r/48): voxel volume {v:.5}, mesh {:.5}, exact {exact:.5}; \
         rel. error vs mesh {rel_mesh:.2e}, vs sphere {rel_exact:.2e}; {} fallback rows; {:.1} ms",
        grid.dims(),
        mesh.volume(),
        stats.fallback_rows,
        secs * 1e3
    );
    // Tolerance: voxel counting at r/h = 48 is within 0.3 % of the mesh volume, and the mesh
    // (level-5 icosphere) is within 0.1 % of the sphere.
    assert!(rel_mesh.abs() < 3e-3, "{rel_mesh}");
    assert!(rel_exact.abs() < 4e-3, "{rel_exact}");
    // 1 and 2 threads give the same mask.
    assert!(voxelize_mesh(&mesh, &grid, &Par::Seq).0 == mask);
}

#[test]
fn rows_agree_with_the_inside_test_on_every_cell() {
    let sphere = ClosedMesh::new(TriMesh::icosphere(Vec3::new(0.1, 0.2, -0.1), 1.0, 3)).unwrap();
    let grid = Grid::covering(sphere.bounds(), 0.07, 2).unwrap();
    agrees_cell_by_cell(&sphere, &grid);
    // A cube whose faces, edges and vertices lie exactly on cell centres: the rays along
    // those rows hit edges and vertices and must fall back; centres on faces are inside.
    let cube = ClosedMesh::new(TriMesh::cuboid(Vec3::splat(0.5), Vec3::splat(2.5))).unwrap();
    let aligned = Grid::new(Vec3::ZERO, 0.25, [14, 13, 12]).unwrap(); // centres at 0.125 + k/4
    let on = Grid::new(Vec3::splat(-0.125), 0.25, [14, 13, 12]).unwrap(); // centres at k/4
                                                                          // Even off the faces, the rows with y = z run along the face diagonals of the ±x faces
                                                                          // (both project onto the segment from (0.5, 0.5) to (2.5, 2.5)): 8 such rows fall back.
    assert_eq!(agrees_cell_by_cell(&cube, &aligned), 8);
    let fallback = agrees_cell_by_cell(&cube, &on);
    assert!(fallback > 0, "rows on faces must use the fallback");
    // Centres at 0.5..=2.5 step 0.25: 9 per axis, all inside (closed set).
    assert_eq!(count(&voxelize_mesh(&cube, &on, &Par::Seq).0), 9 * 9 * 9);
    // Rows through the icosphere's own vertices (grid centred on a vertex).
    let v = sphere.mesh().positions()[5];
    let through = Grid::new(v - Vec3::splat(0.035 + 0.07 * 15.0), 0.07, [31, 31, 31]).unwrap();
    agrees_cell_by_cell(&sphere, &through);
}

#[test]
fn grids_that_cut_through_the_mesh_or_miss_it() {
    // A domain that holds only part of an obstacle: crossings outside the grid still count.
    let sphere = ClosedMesh::new(TriMesh::icosphere(Vec3::ZERO, 1.0, 3)).unwrap();
    let part = Grid::new(Vec3::new(0.3, -0.4, -1.5), 0.06, [20, 15, 40]).unwrap();
    agrees_cell_by_cell(&sphere, &part);
    let (mask, _) = voxelize_mesh(&sphere, &part, &Par::Seq);
    assert!(count(&mask) > 0 && count(&mask) < part.cells());
    // Inside the sphere entirely, and beside it entirely.
    let within = Grid::new(Vec3::splat(-0.3), 0.05, [12, 12, 12]).unwrap();
    assert_eq!(count(&voxelize_mesh(&sphere, &within, &Par::Seq).0), within.cells());
    let beside = Grid::new(Vec3::new(1.5, -1.0, -1.0), 0.1, [5, 20, 20]).unwrap();
    assert_eq!(count(&voxelize_mesh(&sphere, &beside, &Par::Seq).0), 0);
}

#[test]
fn shells_and_overlaps_follow_the_winding_rule() {
    let mut shell = TriMesh::icosphere(Vec3::ZERO, 1.0, 3);
    shell.append(&TriMesh::icosphere(Vec3::ZERO, 0.5, 3).flipped());
    let shell = ClosedMesh::new(shell).unwrap();
    let grid = Grid::covering(shell.bounds(), 0.1, 1).unwrap();
    agrees_cell_by_cell(&shell, &grid);
    let mut two = TriMesh::icosphere(Vec3::ZERO, 1.0, 3);
    two.append(&TriMesh::icosphere(Vec3::new(0.8, 0.3, 0.0), 0.7, 3));
    let two = ClosedMesh::new(two).unwrap();
    agrees_cell_by_cell(&two, &Grid::covering(two.bounds(), 0.1, 1).unwrap());
}

#[test]
fn box_and_sphere_shapes() {
    let par = Par::threads(2).unwrap();
    // A box of whole cells is tiled exactly by a covering grid with a margin.
    let b = Shape::Box(Aabb::new(Vec3::new(-1.0, 0.0, 0.5), Vec3::new(1.0, 0.5, 2.0)));
    let h = 0.125;
    let grid = Grid::covering(b.bounds(), h, 3).unwrap();
    assert_eq!(count(&b.voxelize(&grid, &par)), 16 * 4 * 12);
    // Sphere: voxel volume within 0.5 % of 4/3 π r³ at r/h = 32.
    let s = Shape::Sphere {
        centre: Vec3::new(0.3, 0.1, -0.2),
        radius: 1.0,
    };
    let grid = Grid::covering(s.bounds(), 1.0 / 32.0, 1).unwrap();
    let v = count(&s.voxelize(&grid, &par)) as f64 * (1.0f64 / 32.0).powi(3);
    assert!((v / s.volume() - 1.0).abs() < 5e-3, "{v} vs {}", s.volume());
    // A mesh shape voxelises like its mesh.
    let m = Arc::new(ClosedMesh::new(TriMesh::icosphere(Vec3::ZERO, 1.0, 3)).unwrap());
    let shape = Shape::Mesh(m.clone());
    let grid = Grid::covering(shape.bounds(), 0.1, 1).unwrap();
    assert!(shape.voxelize(&grid, &par) == voxelize_mesh(&m, &grid, &Par::Seq).0);
    assert!((shape.volume() - m.mesh().signed_volume()).abs() < 1e-12);
}

#[test]
fn grid_refuses_bad_parameters() {
    assert!(Grid::new(Vec3::ZERO, 0.0, [1, 1, 1]).is_err());
    assert!(Grid::new(Vec3::ZERO, f32::NAN, [1, 1, 1]).is_err());
    assert!(Grid::new(Vec3::splat(f32::INFINITY), 1.0, [1, 1, 1]).is_err());
    assert!(Grid::new(Vec3::ZERO, 1.0, [0, 1, 1]).is_err());
    assert!(Grid::new(Vec3::ZERO, 1.0, [1 << 20, 1 << 20, 1 << 20]).is_err());
    let e = Grid::covering(Aabb::new(Vec3::ZERO, Vec3::splat(1e30)), 1e-6, 0).unwrap_err();
    assert!(e.to_string().contains("coarser"), "{e}");
}
