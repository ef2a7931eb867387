//! Mean value coordinates (JSW05) and the mesh target of paper §3.1:
//! partition of unity, linear precision, vertices and faces, affine motion,
//! `keep < 1`, and the errors. Tolerances are stated next to each check; the
//! weights are stored in `f32`, so sums and reproductions hold to ~1e-6
//! relative and are checked at 1e-5 of the mesh's bounding-box size.

use detailflow::control::mesh_target::{
    frame_paths, read_mesh_sequence, ConnectivityDiff, MeshTarget, MeshTargetError,
};
use detailflow::control::mvc::{MeanValueCoords, MvcError};
use detailflow::geometry::{read_mesh, write_obj, ClosedMesh, TriMesh};
use detailflow::par::Par;
use glam::{Mat3, Vec3};
use std::path::{Path, PathBuf};

fn data(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("data/meshes").join(name)
}

/// The octahedron `|x| + |y| + |z| ≤ 1`, outward-oriented.
fn octahedron() -> TriMesh {
    let p = vec![Vec3::X, Vec3::NEG_X, Vec3::Y, Vec3::NEG_Y, Vec3::Z, Vec3::NEG_Z];
    let mut t = Vec::new();
    for (x, y, z) in [(0, 2, 4), (2, 1, 4), (1, 3, 4), (3, 0, 4)] {
        t.push([x, y, z]);
    }
    for (x, y, z) in [(2, 0, 5), (1, 2, 5), (3, 1, 5), (0, 3, 5)] {
        t.push([x, y, z]);
    }
    let m = TriMesh::new(p, t).unwrap();
    assert!(m.validate_closed().is_ok() && m.signed_volume() > 0.0);
    m
}

struct Lcg(u64);
impl Lcg {
    fn next(&mut self) -> f32 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (self.0 >> 40) as f32 / (1u64 << 24) as f32
    }
}

/// `n` pseudo-random points inside `mesh` (rejection in its bounding box).
fn inside_points(mesh: &TriMesh, n: usize, seed: u64) -> Vec<Vec3> {
    let closed = ClosedMesh::new(mesh.clone()).unwrap();
    let b = mesh.bounding_box().unwrap();
    let mut rng = Lcg(seed);
    let mut out = Vec::new();
    while out.len() < n {
        let p = b.min + b.size() * Vec3::new(rng.next(), rng.next(), rng.next());
        if closed.contains(p) {
            out.push(p);
        }
    }
    out
}

fn size(mesh: &TriMesh) -> f32 {
    mesh.bounding_box().unwrap().size().length()
}

/// Σλ = 1 to 1e-6 and Σλ p = x to 1e-5 of the box diagonal, for each point.
fn check_linear_precision(name: &str, mesh: &TriMesh, points: &[Vec3]) {
    let m = MeanValueCoords::new(mesh, points, 1.0, &Par::Seq).unwrap();
    assert_eq!(m.len(), points.len());
    let mut out = vec![[0.0; 3]; points.len()];
    m.apply(mesh.positions(), &mut out).unwrap();
    let tol = 1e-5 * size(mesh);
    let mut worst = 0.0f32;
    for (i, p) in points.iter().enumerate() {
        let (_, w) = m.weights_of(i).unwrap();
        let sum: f64 = w.iter().map(|&w| w as f64).sum();
        assert!((sum - 1.0).abs() < 1e-6, "{name}: point {p}: weights sum to {sum}");
        let err = Vec3::from(out[i]).distance(*p);
        worst = worst.max(err);
        assert!(err < tol, "{name}: point {p} reproduced as {:?} (error {err})", out[i]);
    }
    println!("{name}: {} points, worst reproduction error {worst:.2e}", points.len());
}

#[test]
fn linear_precision_in_cube_octahedron_and_icosphere() {
    let cube = TriMesh::cuboid(Vec3::new(-1.0, 0.5, 2.0), Vec3::new(2.0, 1.5, 4.0));
    check_linear_precision("cube", &cube, &inside_points(&cube, 300, 1));
    let oct = octahedron();
    check_linear_precision("octahedron", &oct, &inside_points(&oct, 300, 2));
    let ico = read_mesh(data("icosphere2.obj")).unwrap();
    check_linear_precision("icosphere2.obj", &ico, &inside_points(&ico, 200, 3));
    let unit = read_mesh(data("unit_cube.obj")).unwrap();
    check_linear_precision("unit_cube.obj", &unit, &inside_points(&unit, 200, 4));
}

/// Outside a closed mesh MVC is still defined (weights may be negative) and
/// still reproduces the point (same 1e-5 tolerance).
#[test]
fn points_outside_are_defined_and_reproduced() {
    let cube = TriMesh::cuboid(Vec3::ZERO, Vec3::ONE);
    let outside = [Vec3::new(1.5, 0.5, 0.5), Vec3::new(-0.3, 2.0, 0.1), Vec3::splat(3.0)];
    check_linear_precision("outside cube", &cube, &outside);
    let m = MeanValueCoords::new(&cube, &outside, 1.0, &Par::Seq).unwrap();
    assert!(
        m.weights_of(0).unwrap().1.iter().any(|&w| w < 0.0),
        "outside: some weight negative"
    );
}

/// A mesh vertex gets weight exactly 1 on itself and maps exactly (no
/// tolerance) to that vertex of any deformed mesh.
#[test]
fn vertex_maps_to_itself_exactly() {
    let ico = read_mesh(data("icosphere2.obj")).unwrap();
    let points: Vec<Vec3> = [0, 17, 161].iter().map(|&v| ico.positions()[v]).collect();
    let m = MeanValueCoords::new(&ico, &points, 1.0, &Par::Seq).unwrap();
    for (i, &v) in [0u32, 17, 161].iter().enumerate() {
        assert_eq!(m.weights_of(i).unwrap(), (&[v][..], &[1.0f32][..]));
    }
    let moved: Vec<Vec3> = ico
        .positions()
        .iter()
        .map(|p| *p * 1.7 + Vec3::new(0.3, -2.0, 5.0))
        .collect();
    let mut out = vec![[0.0; 3]; 3];
    m.apply(&moved, &mut out).unwrap();
    for (i, &v) in [0usize, 17, 161].iter().enumerate() {
        assert_eq!(out[i], moved[v].to_array());
    }
}

/// A point on a face gets that triangle's barycentric weights (1e-6), every
/// other weight zero; a point on an edge interpolates the edge's ends.
#[test]
fn point_on_face_gets_barycentric_weights() {
    let cube = TriMesh::cuboid(Vec3::ZERO, Vec3::ONE);
    // Triangle [0, 3, 1] of the -z face: (0,0,0), (1,1,0), (1,0,0).
    // (0.7, 0.2, 0) = 0.3·v0 + 0.2·v3 + 0.5·v1.
    // Edge v0–v1: (0.25, 0, 0) = 0.75·v0 + 0.25·v1.
    let oct = octahedron();
    // Face [0, 2, 4] of the octahedron: (0.2, 0.3, 0.5) = 0.2·X + 0.3·Y + 0.5·Z.
    type Case<'a> = (&'a TriMesh, Vec3, Vec<(u32, f32)>);
    let cases: [Case; 3] = [
        (&cube, Vec3::new(0.7, 0.2, 0.0), vec![(0, 0.3), (1, 0.5), (3, 0.2)]),
        (&cube, Vec3::new(0.25, 0.0, 0.0), vec![(0, 0.75), (1, 0.25)]),
        (&oct, Vec3::new(0.2, 0.3, 0.5), vec![(0, 0.2), (2, 0.3), (4, 0.5)]),
    ];
    for (mesh, p, expected) in cases {
        let m = MeanValueCoords::new(mesh, &[p], 1.0, &Par::Seq).unwrap();
        let (v, w) = m.weights_of(0).unwrap();
        assert_eq!(
            v,
            expected.iter().map(|e| e.0).collect::<Vec<_>>(),
            "point {p}: weights {w:?}"
        );
        for (w, e) in w.iter().zip(&expected) {
            assert!((w - e.1).abs() < 1e-6, "point {p}: weights {w:?} expected {expected:?}");
        }
    }
}

/// Affine motion of the mesh moves every interior point by the same affine
/// map, to 1e-5 of the deformed box's diagonal (f32 weights and positions).
#[test]
fn affine_deformation_is_reproduced() {
    let a = Mat3::from_cols(
        Vec3::new(1.5, 0.0, 0.0),
        Vec3::new(0.4, 0.8, 0.0),  // shear of y into x, scale 0.8
        Vec3::new(-0.3, 0.2, 2.0), // shear of z, scale 2
    );
    let t = Vec3::new(10.0, -3.0, 0.5);
    let map = |p: Vec3| a * p + t;
    let cube = TriMesh::cuboid(Vec3::ZERO, Vec3::ONE);
    let ico = read_mesh(data("icosphere2.obj")).unwrap();
    for (name, mesh) in [("cube", &cube), ("icosphere2.obj", &ico)] {
        let points = inside_points(mesh, 300, 7);
        let m = MeanValueCoords::new(mesh, &points, 1.0, &Par::Seq).unwrap();
        let deformed: Vec<Vec3> = mesh.positions().iter().map(|&p| map(p)).collect();
        let tol = 1e-5
            * TriMesh::new(deformed.clone(), mesh.triangles().to_vec())
                .map(|m| size(&m))
                .unwrap();
        let mut out = vec![[0.0; 3]; points.len()];
        m.apply(&deformed, &mut out).unwrap();
        let worst = points
            .iter()
            .zip(&out)
            .map(|(&p, o)| Vec3::from(*o).distance(map(p)))
            .fold(0.0, f32::max);
        println!("{name}: worst affine error {worst:.2e} (tolerance {tol:.2e})");
        assert!(worst < tol, "{name}: worst affine error {worst}");
    }
}

/// Threads change nothing: the same weights, bit for bit.
#[test]
fn parallel_equals_sequential() {
    let ico = read_mesh(data("icosphere2.obj")).unwrap();
    let points = inside_points(&ico, 100, 9);
    let seq = MeanValueCoords::new(&ico, &points, 0.5, &Par::Seq).unwrap();
    let par = MeanValueCoords::new(&ico, &points, 0.5, &Par::threads(2).unwrap()).unwrap();
    assert_eq!(seq, par);
}

/// `keep < 1` keeps ⌈keep·n⌉ weights per point, still summing to 1 (1e-6);
/// reproduction is only approximate (checked loosely: within the box).
#[test]
fn keep_fraction_still_sums_to_one() {
    let ico = read_mesh(data("icosphere2.obj")).unwrap();
    let points = inside_points(&ico, 50, 11);
    let all = MeanValueCoords::new(&ico, &points, 1.0, &Par::Seq).unwrap();
    let half = MeanValueCoords::new(&ico, &points, 0.5, &Par::Seq).unwrap();
    let mut out = vec![[0.0; 3]; points.len()];
    half.apply(ico.positions(), &mut out).unwrap();
    let mut worst = 0.0f32;
    for i in 0..points.len() {
        let n = all.weights_of(i).unwrap().0.len();
        let (v, w) = half.weights_of(i).unwrap();
        assert_eq!(v.len(), n.div_ceil(2));
        assert!(v.windows(2).all(|p| p[0] < p[1]), "vertices sorted");
        let sum: f64 = w.iter().map(|&w| w as f64).sum();
        assert!((sum - 1.0).abs() < 1e-6, "point {i}: kept weights sum to {sum}");
        worst = worst.max(Vec3::from(out[i]).distance(points[i]));
        assert!(Vec3::from(out[i]).length() < 1.0, "stays inside the unit ball");
    }
    println!("keep 0.5: worst drift {worst:.3} (radius 1)");
}

#[test]
fn open_mesh_non_finite_point_and_vertex_count_are_refused() {
    let open = read_mesh(data("open_box.obj")).unwrap();
    let e = MeanValueCoords::new(&open, &[Vec3::splat(0.5)], 1.0, &Par::Seq).unwrap_err();
    assert!(matches!(e, MvcError::NotClosed(_)), "{e}");
    assert!(e.to_string().contains("open"), "{e}");

    let cube = TriMesh::cuboid(Vec3::ZERO, Vec3::ONE);
    let e = MeanValueCoords::new(
        &cube,
        &[Vec3::splat(0.5), Vec3::new(0.1, f32::NAN, 0.2)],
        1.0,
        &Par::Seq,
    )
    .unwrap_err();
    assert!(matches!(e, MvcError::NonFinitePoint { index: 1, .. }), "{e}");

    let m = MeanValueCoords::new(&cube, &[Vec3::splat(0.5)], 1.0, &Par::Seq).unwrap();
    let mut out = vec![[0.0; 3]; 1];
    let nine = vec![Vec3::ZERO; 9];
    let e = m.apply(&nine, &mut out).unwrap_err();
    assert_eq!(e, MvcError::VertexCount { expected: 8, got: 9 });
    let msg = e.to_string();
    assert!(msg.contains('8') && msg.contains('9'), "{msg}");
    let e = m.apply(cube.positions(), &mut []).unwrap_err();
    assert_eq!(e, MvcError::OutputLength { expected: 1, got: 0 });
    let mut bad = cube.positions().to_vec();
    bad[3].y = f32::INFINITY;
    assert!(matches!(
        m.apply(&bad, &mut out),
        Err(MvcError::NonFiniteVertex { vertex: 3, .. })
    ));
}

/// The target of a cube of side 1 at spacing 0.25 is its 4³ lattice; it
/// follows a moved cube (1e-5) and refuses a mesh with other triangles.
#[test]
fn mesh_target_samples_and_follows() {
    let cube = TriMesh::cuboid(Vec3::ZERO, Vec3::ONE);
    let target = MeshTarget::new(&cube, 0.25, 1.0, &Par::Seq).unwrap();
    assert_eq!(target.len(), 64);
    let t = Vec3::new(0.5, 2.0, -1.0);
    let moved = TriMesh::new(
        cube.positions().iter().map(|&p| 2.0 * p + t).collect(),
        cube.triangles().to_vec(),
    )
    .unwrap();
    let pos = target.positions_on(&moved).unwrap();
    for (s, p) in target.samples().iter().zip(&pos) {
        assert!(
            Vec3::from(*p).distance(2.0 * *s + t) < 1e-5 * size(&moved),
            "{s} -> {p:?}"
        );
    }
    match target.positions_on(&cube.flipped()) {
        Err(MeshTargetError::Connectivity(ConnectivityDiff::Triangle { triangle: 0, .. })) => {}
        other => panic!("flipped mesh accepted or wrong error: {other:?}"),
    }
    let e = MeshTarget::new(&read_mesh(data("open_box.obj")).unwrap(), 0.25, 1.0, &Par::Seq).unwrap_err();
    assert!(matches!(e, MeshTargetError::NotClosed(_)), "{e}");
    let e = MeshTarget::new(&cube, 0.25, 0.0, &Par::Seq).unwrap_err();
    assert!(matches!(e, MeshTargetError::Mvc(MvcError::Keep(_))), "{e}");
}

/// A frame sequence written to a temporary directory: read through a
/// pattern; a frame with other connectivity or a missing frame is named.
#[test]
fn sequences_require_one_connectivity() {
    let dir = std::env::temp_dir().join(format!("detailflow-mvc-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let cube = TriMesh::cuboid(Vec3::ZERO, Vec3::ONE);
    for f in 0..3 {
        let m = cube.transformed(glam::Affine3A::from_translation(Vec3::new(f as f32 * 0.1, 0.0, 0.0)));
        write_obj(&m, dir.join(format!("box_{f:04}.obj"))).unwrap();
    }
    let pattern = dir.join("box_####.obj").display().to_string();
    let paths = frame_paths(&pattern, 0..=2).unwrap();
    assert_eq!(paths[2], dir.join("box_0002.obj"));
    let braces = frame_paths(&dir.join("box_{:04}.obj").display().to_string(), 0..=2).unwrap();
    assert_eq!(paths, braces);
    let meshes = read_mesh_sequence(&paths).unwrap();
    assert_eq!(meshes.len(), 3);
    let target = MeshTarget::new(&meshes[0], 0.5, 1.0, &Par::Seq).unwrap();
    let last = target.positions_on(&meshes[2]).unwrap();
    assert!((last[0][0] - (target.samples()[0].x + 0.2)).abs() < 1e-5);

    // Missing frame 3: named.
    match frame_paths(&pattern, 0..=3) {
        Err(e @ MeshTargetError::MissingFrame { frame: 3, .. }) => {
            assert!(e.to_string().contains("box_0003.obj"), "{e}")
        }
        other => panic!("missing frame not refused: {other:?}"),
    }

    // Frame 3 with one triangle's winding changed, frame 4 with an extra vertex.
    write_obj(&cube.flipped(), dir.join("box_0003.obj")).unwrap();
    let (mut p, t) = cube.clone().into_parts();
    p.push(Vec3::splat(9.0));
    write_obj(&TriMesh::new(p, t).unwrap(), dir.join("box_0004.obj")).unwrap();
    let paths = frame_paths(&pattern, 0..=4).unwrap();
    let e = read_mesh_sequence(&paths[..4]).unwrap_err();
    let msg = e.to_string();
    assert!(
        matches!(
            &e,
            MeshTargetError::Sequence {
                diff: ConnectivityDiff::Triangle { triangle: 0, .. },
                ..
            }
        ),
        "{msg}"
    );
    assert!(msg.contains("box_0003.obj") && msg.contains("triangle 0"), "{msg}");
    let mut skip3 = paths[..3].to_vec();
    skip3.push(paths[4].clone());
    let e = read_mesh_sequence(&skip3).unwrap_err();
    let msg = e.to_string();
    assert!(
        msg.contains("box_0004.obj") && msg.contains("9 vertices") && msg.contains('8'),
        "{msg}"
    );
    assert!(matches!(read_mesh_sequence(&[]), Err(MeshTargetError::EmptySequence)));
    std::fs::remove_dir_all(&dir).ok();
}
