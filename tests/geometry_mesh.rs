//! TriMesh: area, volume, bounding box, closedness and degeneracy checks,
//! repair. Tolerances are stated per test.

use detailflow::geometry::{MeshDefect, TriMesh};
use glam::Vec3;
use std::f64::consts::PI;

fn cube() -> TriMesh {
    TriMesh::cuboid(Vec3::new(-1.0, 0.0, 2.0), Vec3::new(1.0, 3.0, 2.5))
}

#[test]
fn cuboid_is_closed_with_exact_area_and_volume() {
    let m = cube();
    assert_eq!(m.check().first, None);
    // 2 × 3 × 0.5: volume 3, area 2(6 + 1 + 1.5) = 17; exact in f64 up to rounding (1e-12).
    assert!((m.signed_volume() - 3.0).abs() < 1e-12, "{}", m.signed_volume());
    assert!((m.area() - 17.0).abs() < 1e-12, "{}", m.area());
    let b = m.bounding_box().unwrap();
    assert_eq!((b.min, b.max), (Vec3::new(-1.0, 0.0, 2.0), Vec3::new(1.0, 3.0, 2.5)));
    // Flipped: same area, negative volume, still closed.
    let f = m.flipped();
    assert!((f.signed_volume() + 3.0).abs() < 1e-12);
    assert!(f.validate_closed().is_ok());
}

#[test]
fn icosphere_closed_and_converging_to_the_sphere() {
    let r = 2.0f64;
    let mut last_err = f64::INFINITY;
    for s in 0..6 {
        let m = TriMesh::icosphere(Vec3::new(1.0, -2.0, 0.5), r as f32, s);
        assert_eq!(m.triangles().len(), 20 * 4usize.pow(s));
        assert_eq!(m.positions().len(), 10 * 4usize.pow(s) + 2);
        assert_eq!(m.check().first, None, "subdivision {s}");
        let v = m.signed_volume();
        let exact = 4.0 / 3.0 * PI * r.powi(3);
        // Inscribed polyhedron: volume below the sphere's, error shrinking ~4× per level.
        assert!(v < exact);
        let err = (exact - v) / exact;
        assert!(err < 0.6 * last_err || s == 0, "level {s}: {err} vs {last_err}");
        last_err = err;
    }
    assert!(last_err < 1e-3, "{last_err}"); // level 5: 20480 triangles
}

#[test]
fn open_edges_are_found_and_counted() {
    let m = cube();
    let (p, mut t) = m.clone().into_parts();
    t.remove(4);
    let open = TriMesh::new(p, t).unwrap();
    let c = open.check();
    assert_eq!(c.open_edges, 3);
    assert!(
        matches!(c.first, Some(MeshDefect::OpenEdge { open_edges: 3, .. })),
        "{:?}",
        c.first
    );
    let msg = open.validate_closed().unwrap_err().to_string();
    assert!(msg.contains("open") && msg.contains("3 open edge"), "{msg}");
}

#[test]
fn inconsistent_orientation_is_found() {
    let (p, mut t) = cube().into_parts();
    t[3] = [t[3][0], t[3][2], t[3][1]];
    let m = TriMesh::new(p, t).unwrap();
    let c = m.check();
    // A flipped triangle disagrees with all three neighbours.
    assert_eq!(c.inconsistent_edges, 3);
    assert_eq!(c.open_edges, 0);
    assert!(matches!(
        c.first,
        Some(MeshDefect::InconsistentOrientation { inconsistent: 3, .. })
    ));
}

#[test]
fn non_manifold_edge_is_found() {
    // Two cubes sharing the edge x = 1, y = 1 (touching along a line).
    let mut m = TriMesh::cuboid(Vec3::ZERO, Vec3::ONE);
    let other = TriMesh::cuboid(Vec3::ONE.with_z(0.0), Vec3::new(2.0, 2.0, 1.0));
    m.append(&other);
    let (m, _) = m.repair(0.0); // weld the shared positions
    let c = m.check();
    assert_eq!(c.non_manifold_edges, 1, "{c:?}");
    assert!(
        matches!(c.first, Some(MeshDefect::NonManifoldEdge { count: 4, .. })),
        "{:?}",
        c.first
    );
}

#[test]
fn degenerate_and_non_finite_are_found() {
    let p = vec![Vec3::ZERO, Vec3::X, Vec3::new(2.0, 0.0, 0.0), Vec3::Y];
    // Collinear, repeated index, and a proper triangle.
    let m = TriMesh::new(p.clone(), vec![[0, 1, 2], [0, 0, 3], [0, 1, 3]]).unwrap();
    assert!(m.is_degenerate(0) && m.is_degenerate(1) && !m.is_degenerate(2));
    let c = m.check();
    assert_eq!(c.degenerate_triangles, 2);
    assert!(matches!(
        c.first,
        Some(MeshDefect::Degenerate {
            triangle: 0,
            degenerate: 2,
            ..
        })
    ));
    // A sliver whose height is 1e-3 of its length is not degenerate.
    let s = TriMesh::new(vec![Vec3::ZERO, Vec3::X, Vec3::new(0.5, 1e-3, 0.0)], vec![[0, 1, 2]]).unwrap();
    assert!(!s.is_degenerate(0));
    let mut q = p;
    q[3] = Vec3::new(0.0, f32::NAN, 0.0);
    let m = TriMesh::new(q, vec![[0, 1, 3]]).unwrap();
    assert_eq!(m.check().first, Some(MeshDefect::NonFinite { vertex: 3 }));
    assert!(m.bounding_box().is_none());
}

#[test]
fn indices_out_of_range_and_empty_are_refused() {
    let e = TriMesh::new(vec![Vec3::ZERO; 3], vec![[0, 1, 3]]).unwrap_err();
    assert_eq!(
        e,
        MeshDefect::IndexOutOfRange {
            triangle: 0,
            index: 3,
            count: 3
        }
    );
    assert_eq!(TriMesh::default().validate_closed(), Err(MeshDefect::Empty));
}

#[test]
fn repair_welds_a_triangle_soup_into_a_closed_mesh() {
    // Every triangle with its own corners, nudged by up to 1e-6: open until welded.
    let m = TriMesh::icosphere(Vec3::ZERO, 1.0, 2);
    let mut p = Vec::new();
    let mut t = Vec::new();
    for (k, tri) in m.triangles().iter().enumerate() {
        for (c, &i) in tri.iter().enumerate() {
            let nudge = 1e-6 * (((k * 3 + c) % 7) as f32 - 3.0) / 3.0;
            p.push(m.positions()[i as usize] + Vec3::splat(nudge));
        }
        t.push([3 * k as u32, 3 * k as u32 + 1, 3 * k as u32 + 2]);
    }
    // Plus one zero-area triangle and one duplicate.
    t.push([0, 0, 1]);
    t.push([3, 4, 5]);
    let soup = TriMesh::new(p, t).unwrap();
    assert!(soup.check().open_edges > 0);
    let (fixed, report) = soup.repair(1e-5);
    assert_eq!(fixed.check().first, None);
    assert_eq!(fixed.positions().len(), m.positions().len());
    assert_eq!(fixed.triangles().len(), m.triangles().len());
    assert_eq!(report.dropped_degenerate, 1);
    assert_eq!(report.dropped_duplicate, 1);
    assert_eq!(report.welded_vertices, 3 * 320 - 162);
    // Volume kept to within the nudge (relative 1e-5).
    assert!((fixed.signed_volume() - m.signed_volume()).abs() < 1e-5 * m.signed_volume());
    // Repair of a clean mesh changes nothing.
    let (same, r) = m.repair(1e-6);
    assert!(r.is_noop(), "{r:?}");
    assert!(same == m, "repair of a clean mesh changed it");
}

#[test]
fn vertex_normals_of_a_sphere_point_outwards() {
    let m = TriMesh::icosphere(Vec3::ZERO, 1.0, 3);
    for (p, n) in m.positions().iter().zip(m.vertex_normals()) {
        // Tolerance: level-3 icosphere normals within 2° of radial (cos > 0.999).
        assert!(p.normalize().dot(n) > 0.999, "{p} {n}");
    }
}

#[test]
fn transforms_keep_meshes_outward_oriented() {
    use glam::{Affine3A, Quat};
    let m = TriMesh::cuboid(Vec3::ZERO, Vec3::ONE);
    // Mirror in y and stretch: volume 2·1·3 = 6, still positive and closed (1e-6: f32 positions).
    let t = Affine3A::from_scale_rotation_translation(Vec3::new(2.0, -1.0, 3.0), Quat::from_rotation_z(0.3), Vec3::X);
    let tm = m.transformed(t);
    assert_eq!(tm.check().first, None);
    assert!((tm.signed_volume() - 6.0).abs() < 1e-5, "{}", tm.signed_volume());
    let plain = m.transformed(Affine3A::from_translation(Vec3::new(0.5, 0.0, -2.0)));
    assert_eq!(plain.triangles(), m.triangles());
    assert!((plain.signed_volume() - 1.0).abs() < 1e-12);
}
