//! Inside test of closed meshes against analytic solids: random points, and
//! points exactly on faces, edges and vertices (on the surface counts as
//! inside, consistently). Open meshes are refused.

use detailflow::geometry::{read_closed_mesh, read_obj, ClosedMesh, Location, MeshDefect, MeshError, TriMesh};
use glam::Vec3;

/// Deterministic uniform numbers in [0, 1) (64-bit LCG, top bits).
struct Lcg(u64);
impl Lcg {
    fn next(&mut self) -> f32 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (self.0 >> 40) as f32 / (1u64 << 24) as f32
    }
    fn point(&mut self, lo: f32, hi: f32) -> Vec3 {
        Vec3::new(self.next(), self.next(), self.next()) * (hi - lo) + Vec3::splat(lo)
    }
}

#[test]
fn open_mesh_is_refused_with_the_defect() {
    let e = ClosedMesh::new(read_obj("data/meshes/open_box.obj").unwrap()).unwrap_err();
    assert!(matches!(e, MeshDefect::OpenEdge { open_edges: 4, .. }), "{e:?}");
    assert!(e.to_string().contains("open"), "{e}");
    let e = read_closed_mesh("data/meshes/open_box.obj").unwrap_err();
    assert!(
        matches!(
            e,
            MeshError::Defect {
                defect: MeshDefect::OpenEdge { .. },
                ..
            }
        ),
        "{e:?}"
    );
    assert!(
        e.to_string()
            .starts_with("data/meshes/open_box.obj: edge between vertices"),
        "{e}"
    );
    assert!(read_closed_mesh("data/meshes/unit_cube.obj").is_ok());
    let (p, mut t) = TriMesh::cuboid(Vec3::ZERO, Vec3::ONE).into_parts();
    t[0].swap(1, 2);
    let e = ClosedMesh::new(TriMesh::new(p, t).unwrap()).unwrap_err();
    assert!(matches!(e, MeshDefect::InconsistentOrientation { .. }), "{e:?}");
}

#[test]
fn cube_random_points_match_the_analytic_cube() {
    let cube = ClosedMesh::new(read_obj("data/meshes/unit_cube.obj").unwrap()).unwrap();
    let mut rng = Lcg(7);
    let (mut inside, n) = (0, 20_000);
    for _ in 0..n {
        let p = rng.point(-0.5, 1.5);
        let analytic = p.cmpge(Vec3::ZERO).all() && p.cmple(Vec3::ONE).all();
        assert_eq!(cube.contains(p), analytic, "{p}");
        inside += analytic as usize;
    }
    // The sample is not degenerate: about 1/8 of the points are inside.
    assert!((inside as f64 / n as f64 - 0.125).abs() < 0.01, "{inside}");
}

#[test]
fn cube_faces_edges_and_vertices_are_on_the_surface() {
    let cube = ClosedMesh::new(TriMesh::cuboid(Vec3::ZERO, Vec3::ONE)).unwrap();
    let flipped = ClosedMesh::new(TriMesh::cuboid(Vec3::ZERO, Vec3::ONE).flipped()).unwrap();
    // The centre (0.5, 0.5, 0.5) lies on the face diagonals seen along x, y and z alike, so
    // all three rays graze an edge there and the full winding number decides.
    let vals = [-0.25f32, 0.0, 0.25, 0.5, 1.0, 1.25];
    let (mut on, mut total) = (0, 0);
    for &x in &vals {
        for &y in &vals {
            for &z in &vals {
                let p = Vec3::new(x, y, z);
                let within = p.cmpge(Vec3::ZERO).all() && p.cmple(Vec3::ONE).all();
                let boundary = within && [x, y, z].iter().any(|&c| c == 0.0 || c == 1.0);
                let want = if boundary {
                    Location::OnSurface
                } else if within {
                    Location::Inside
                } else {
                    Location::Outside
                };
                assert_eq!(cube.locate(p), want, "{p}");
                assert_eq!(flipped.locate(p), want, "flipped {p}");
                assert_eq!(cube.contains(p), within, "{p}");
                on += boundary as usize;
                total += 1;
            }
        }
    }
    // 4³ points in [0,1]³, 2³ of them strictly inside: 56 on faces, edges and vertices.
    assert_eq!((on, total), (56, 216));
    // Just off a face by 1e-4 (100× the tolerance): decided by the winding number.
    let tol = cube.tolerance() as f32;
    assert!(tol < 1e-5);
    assert_eq!(cube.locate(Vec3::new(0.5, 0.5, 1.0 + 1e-4)), Location::Outside);
    assert_eq!(cube.locate(Vec3::new(0.5, 0.5, 1.0 - 1e-4)), Location::Inside);
    // Points along the face diagonal of the triangulation (a shared edge) and off it.
    for k in 1..10 {
        let s = k as f32 / 10.0;
        assert_eq!(cube.locate(Vec3::new(0.0, s, s)), Location::OnSurface);
        assert_eq!(cube.locate(Vec3::new(1e-4, s, s)), Location::Inside);
        assert_eq!(cube.locate(Vec3::new(-1e-4, s, s)), Location::Outside);
    }
}

#[test]
fn sphere_points_match_the_analytic_ball_outside_the_chord_gap() {
    let r = 1.5f32;
    let c = Vec3::new(0.3, -0.2, 0.1);
    let mesh = TriMesh::icosphere(c, r, 4);
    // Inscribed: the mesh lies between radius r·(1 − gap) and r.
    let gap = (0..mesh.triangles().len())
        .map(|t| {
            let [a, b, d] = mesh.corners(t);
            1.0 - ((a + b + d) / 3.0 - c).length() / r
        })
        .fold(0.0f32, f32::max);
    assert!(gap > 0.0 && gap < 2e-3, "{gap}");
    let s = ClosedMesh::new(mesh.clone()).unwrap();
    let mut rng = Lcg(11);
    let mut decided = 0;
    for _ in 0..5_000 {
        let p = c + rng.point(-1.3 * r, 1.3 * r);
        let d = (p - c).length() / r;
        if d < 1.0 - gap - 1e-4 {
            assert!(s.contains(p), "{p} at {d}");
            assert!((s.winding_number(p) - 1.0).abs() < 1e-6, "{}", s.winding_number(p));
            decided += 1;
        } else if d > 1.0 + 1e-4 {
            assert!(!s.contains(p), "{p} at {d}");
            assert!(s.winding_number(p).abs() < 1e-6);
            decided += 1;
        }
    }
    assert!(decided > 4_950, "{decided}");
    // Every vertex, edge midpoint and face centroid of the mesh is on the surface.
    for &v in mesh.positions() {
        assert_eq!(s.locate(v), Location::OnSurface, "vertex {v}");
    }
    for t in 0..mesh.triangles().len() {
        let [a, b, d] = mesh.corners(t);
        assert_eq!(s.locate((a + b) / 2.0), Location::OnSurface, "edge of {t}");
        assert_eq!(s.locate((a + b + d) / 3.0), Location::OnSurface, "face {t}");
        // And a step of 1e-3·r along the face normal leaves or enters the solid.
        let n = mesh.face_normal(t);
        assert_eq!(
            s.locate((a + b + d) / 3.0 + 1e-3 * r * n),
            Location::Outside,
            "face {t}"
        );
        assert_eq!(s.locate((a + b + d) / 3.0 - 1e-3 * r * n), Location::Inside, "face {t}");
    }
}

#[test]
fn overlapping_components_are_their_union_and_shells_are_hollow() {
    let mut two = TriMesh::icosphere(Vec3::ZERO, 1.0, 3);
    two.append(&TriMesh::icosphere(Vec3::new(1.0, 0.0, 0.0), 1.0, 3));
    let u = ClosedMesh::new(two).unwrap();
    assert!((u.winding_number(Vec3::new(0.5, 0.0, 0.0)) - 2.0).abs() < 1e-6);
    assert!(u.contains(Vec3::new(0.5, 0.0, 0.0)) && u.contains(Vec3::new(-0.5, 0.0, 0.0)));
    let mut shell = TriMesh::icosphere(Vec3::ZERO, 1.0, 3);
    shell.append(&TriMesh::icosphere(Vec3::ZERO, 0.5, 3).flipped());
    let sh = ClosedMesh::new(shell).unwrap();
    assert!(!sh.contains(Vec3::ZERO));
    assert!(sh.contains(Vec3::new(0.0, 0.75, 0.0)));
    assert!(!sh.contains(Vec3::new(0.0, 1.25, 0.0)));
}

#[test]
fn binned_ray_path_agrees_with_the_full_winding_number() {
    let m = TriMesh::icosphere(Vec3::new(0.05, -0.1, 0.2), 1.0, 3);
    let s = ClosedMesh::new(m.clone()).unwrap();
    let mut rng = Lcg(5);
    let mut points: Vec<Vec3> = (0..3000).map(|_| rng.point(-1.2, 1.2)).collect();
    // Rays through vertices and along edges (same y and z, any x), where a crossing count
    // alone would be ambiguous.
    for t in 0..200 {
        let [v, w, _] = m.corners(t);
        points.push(Vec3::new(rng.next() * 2.4 - 1.2, v.y, v.z));
        points.push(Vec3::new(rng.next() * 2.4 - 1.2, 0.5 * (v.y + w.y), 0.5 * (v.z + w.z)));
    }
    let mut checked = 0;
    for p in points {
        match s.locate(p) {
            Location::OnSurface => {}
            loc => {
                let by_winding = s.winding_number(p).abs() >= 0.5;
                assert_eq!(
                    loc == Location::Inside,
                    by_winding,
                    "{p}: {loc:?}, w = {}",
                    s.winding_number(p)
                );
                checked += 1;
            }
        }
    }
    assert!(checked > 3300, "{checked}");
}
