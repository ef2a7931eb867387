//! STL reading and writing: ASCII and binary, which is which, welding of
//! corners, and every error kind with its line or byte offset. Geometry is
//! compared exactly (both writers print/store f32 values losslessly).

use detailflow::geometry::{
    is_ascii_stl, parse_stl, read_stl, write_stl_ascii_to, write_stl_binary_to, MeshError, TriMesh,
};
use glam::Vec3;

fn binary(m: &TriMesh) -> Vec<u8> {
    let mut b = Vec::new();
    write_stl_binary_to(m, &mut b).unwrap();
    b
}

fn ascii(m: &TriMesh) -> String {
    let mut b = Vec::new();
    write_stl_ascii_to(m, &mut b).unwrap();
    String::from_utf8(b).unwrap()
}

#[test]
fn both_kinds_round_trip_and_weld_to_a_closed_mesh() {
    let m = TriMesh::icosphere(Vec3::new(0.25, -1.0, 3.0), 0.7, 2);
    let b = binary(&m);
    assert_eq!(b.len(), 84 + 50 * 320);
    assert!(!is_ascii_stl(&b));
    let a = ascii(&m);
    assert!(is_ascii_stl(a.as_bytes()));
    for read in [
        parse_stl(&b, "m.stl").unwrap(),
        parse_stl(a.as_bytes(), "m.stl").unwrap(),
    ] {
        // Welding restores the shared vertices: same counts, same corner positions.
        assert_eq!(read.positions().len(), m.positions().len());
        assert_eq!(read.triangles().len(), m.triangles().len());
        for t in 0..m.triangles().len() {
            assert_eq!(read.corners(t), m.corners(t));
        }
        assert_eq!(read.check().first, None);
    }
}

#[test]
fn binary_whose_header_starts_with_solid_is_binary() {
    let m = TriMesh::cuboid(Vec3::ZERO, Vec3::ONE);
    let mut b = binary(&m);
    b[..12].copy_from_slice(b"solid cube  ");
    assert!(!is_ascii_stl(&b));
    let r = parse_stl(&b, "c.stl").unwrap();
    assert!((r.signed_volume() - 1.0).abs() < 1e-12);
}

#[test]
fn committed_example_files_read_back() {
    let s = read_stl("data/meshes/icosphere2.stl").unwrap();
    assert_eq!((s.positions().len(), s.triangles().len()), (162, 320));
    assert_eq!(s.check().first, None);
    let c = read_stl("data/meshes/unit_cube_ascii.stl").unwrap();
    assert_eq!(c.check().first, None);
    assert!((c.signed_volume() - 1.0).abs() < 1e-12);
}

fn binary_err(bytes: &[u8]) -> (u64, String) {
    match parse_stl(bytes, "m.stl").unwrap_err() {
        e @ MeshError::Binary { offset, .. } => {
            let msg = e.to_string();
            assert!(msg.starts_with(&format!("m.stl: byte {offset}: ")), "{msg}");
            (offset, msg)
        }
        e => panic!("expected a binary error, got {e:?}"),
    }
}

#[test]
fn binary_errors_name_the_byte_offset() {
    let m = TriMesh::cuboid(Vec3::ZERO, Vec3::ONE);
    let b = binary(&m);
    // Truncated inside triangle 5.
    let (off, msg) = binary_err(&b[..84 + 50 * 5 + 17]);
    assert_eq!(off, 84 + 50 * 5);
    assert!(
        msg.contains("truncated") && msg.contains("12 triangles") && msg.contains("triangle 5"),
        "{msg}"
    );
    // Extra bytes after the declared triangles.
    let mut long = b.clone();
    long.extend_from_slice(&[0; 7]);
    let (off, msg) = binary_err(&long);
    assert_eq!(off, 84 + 50 * 12);
    assert!(msg.contains("7 bytes after"), "{msg}");
    // Too short for a header.
    let (off, msg) = binary_err(&b[..40]);
    assert_eq!(off, 40);
    assert!(msg.contains("too short"), "{msg}");
    // A NaN corner coordinate: triangle 3, corner 2, y.
    let mut nan = b.clone();
    let at = 84 + 50 * 3 + 12 + 24 + 4;
    nan[at..at + 4].copy_from_slice(&f32::NAN.to_le_bytes());
    let (off, msg) = binary_err(&nan);
    assert_eq!(off, (at - 4) as u64);
    assert!(
        msg.contains("corner 2 of triangle 3") && msg.contains("non-finite"),
        "{msg}"
    );
    // Zero triangles.
    let e = parse_stl(
        &b[..84]
            .iter()
            .enumerate()
            .map(|(i, &v)| if i >= 80 { 0 } else { v })
            .collect::<Vec<_>>(),
        "e.stl",
    )
    .unwrap_err();
    assert!(matches!(e, MeshError::Empty { .. }), "{e:?}");
}

fn ascii_err(text: &str, line: usize, needle: &str) {
    match parse_stl(text.as_bytes(), "a.stl").unwrap_err() {
        MeshError::Syntax { file, line: l, what } => {
            assert_eq!((file.as_str(), l), ("a.stl", line), "{what}");
            assert!(what.contains(needle), "`{what}` lacks `{needle}`");
        }
        e => panic!("expected a syntax error, got {e:?}"),
    }
}

const FACET: &str = "facet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nvertex 0 1 0\nendloop\nendfacet\n";

#[test]
fn ascii_errors_name_the_line() {
    let ok = format!("solid Würfel\n{FACET}endsolid Würfel\n");
    assert!(is_ascii_stl(ok.as_bytes()), "a UTF-8 solid name is still ASCII STL");
    assert_eq!(parse_stl(ok.as_bytes(), "a.stl").unwrap().triangles().len(), 1);
    // Two solids in one file, quads fan-triangulated.
    let quad = "facet normal 0 0 1\n outer loop\n vertex 0 0 0\n vertex 1 0 0\n vertex 1 1 0\n vertex 0 1 0\n \
                endloop\nendfacet\n";
    let two = format!("solid a\n{FACET}endsolid a\nsolid b\n{quad}endsolid\n");
    assert_eq!(parse_stl(two.as_bytes(), "a.stl").unwrap().triangles().len(), 3);
    ascii_err(
        &format!("solid t\n{}", FACET.replace("outer", "outr")),
        3,
        "expected `outer`, found `outr`",
    );
    ascii_err(
        &format!("solid t\n{}", FACET.replace("vertex 1 0 0", "vertex 1 O 0")),
        5,
        "`O` is not a number",
    );
    ascii_err(
        &format!("solid t\n{}", FACET.replace("vertex 1 0 0", "vertex 1 inf 0")),
        5,
        "not a finite number",
    );
    // a vertex line one coordinate short: named at the vertex, not at the next keyword
    ascii_err(
        &format!("solid t\n{}", FACET.replace("vertex 0 1 0", "vertex 0 1")),
        6,
        "`vertex` has 2 coordinate(s)",
    );
    ascii_err(
        &format!("solid t\n{}", FACET.replace("vertex 0 1 0\n", "")),
        5,
        "at least 3 vertices, found 2",
    );
    ascii_err(
        &format!("solid t\n{}", &FACET[..FACET.find("vertex 0 1").unwrap()]),
        5,
        "file ends where `vertex`",
    );
    ascii_err(&format!("solid t\n{FACET}"), 8, "add `endsolid`");
    ascii_err(
        &format!("solid t\n{FACET}endsolid\nfacet\n"),
        10,
        "expected `solid`, found `facet`",
    );
    let e = parse_stl(b"solid empty\nendsolid empty\n", "a.stl").unwrap_err();
    assert!(matches!(e, MeshError::Empty { .. }), "{e:?}");
}
