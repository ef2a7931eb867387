//! Geometry on the lattice: a mesh obstacle voxelises like its analytic
//! shape, and a free-surface droplet's surface mesh is closed and holds the
//! droplet's volume.

use detailflow::geometry::{ClosedMesh, Shape, TriMesh};
use detailflow::lbm::shapes::{liquid_surface, shape_mask};
use detailflow::lbm::{Face, FreeSurfaceConfig, LbmConfig, LbmSolver, Phase};
use detailflow::par::Par;
use glam::Vec3;
use std::sync::Arc;

/// An icosphere mesh obstacle marks the same cells as the analytic sphere
/// except within the mesh's facet error of the surface: fewer than 3 % of the
/// sphere's cells differ.
#[test]
fn mesh_obstacle_matches_the_analytic_sphere() {
    let mut s = LbmSolver::new(LbmConfig::periodic([32, 32, 32], 0.7)).unwrap();
    let (c, r) = (Vec3::splat(1.6), 1.0f32); // world units, dx = 0.1
    let mesh = ClosedMesh::new(TriMesh::icosphere(c, r, 4)).unwrap();
    let par = Par::threads(2).unwrap();
    let from_mesh = shape_mask(&s, &Shape::Mesh(Arc::new(mesh)), Vec3::ZERO, 0.1, &par).unwrap();
    let exact = shape_mask(&s, &Shape::Sphere { centre: c, radius: r }, Vec3::ZERO, 0.1, &par).unwrap();
    let inside = exact.iter().filter(|&&b| b).count();
    let differ = from_mesh.iter().zip(&exact).filter(|(a, b)| a != b).count();
    assert!(
        inside > 4000 && differ * 100 < 3 * inside,
        "{differ} of {inside} cells differ"
    );
    s.add_obstacle(|x, y, z| from_mesh[x + 32 * (y + 32 * z)]);
    assert_eq!(
        (0..32 * 32 * 32)
            .filter(|&k| !s.is_fluid(k % 32, (k / 32) % 32, k / 1024))
            .count(),
        from_mesh.iter().filter(|&&b| b).count()
    );
}

/// A resting droplet (no gravity) of radius 8 cells: its surface mesh is
/// closed and encloses the liquid volume within 5 %.
#[test]
fn droplet_surface_is_closed_and_holds_its_volume() {
    let n = 24;
    let cfg = LbmConfig {
        faces: [[Face::Wall; 2]; 3],
        ..LbmConfig::periodic([n, n, n], 0.8)
    };
    let mut s = LbmSolver::new(cfg).unwrap();
    let c = n as f32 / 2.0;
    s.enable_free_surface(FreeSurfaceConfig::default(), |x, y, z| {
        let d2 = (x as f32 + 0.5 - c).powi(2) + (y as f32 + 0.5 - c).powi(2) + (z as f32 + 0.5 - c).powi(2);
        if d2 < 64.0 {
            Phase::Liquid
        } else {
            Phase::Gas
        }
    });
    let par = Par::threads(1).unwrap();
    for _ in 0..50 {
        s.step(&par);
    }
    let mesh = liquid_surface(&s, 2).unwrap();
    mesh.validate_closed().expect("droplet surface is closed");
    let volume = mesh.signed_volume();
    let liquid = s.total_mass();
    eprintln!(
        "surface {} triangles, volume {volume:.1} vs liquid {liquid:.1}",
        mesh.triangles().len()
    );
    assert!(
        ((volume - liquid) / liquid).abs() < 0.05,
        "surface volume {volume} vs liquid {liquid}"
    );
}
