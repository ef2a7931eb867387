//! OBJ reading: the example files, every statement form, and every error
//! kind with its file:line message. Geometry compared exactly (the reader
//! keeps f32 values as written).

use detailflow::geometry::{parse_obj, read_mesh, read_obj, MeshDefect, MeshError};

fn err(text: &str) -> MeshError {
    parse_obj(text.as_bytes(), "mesh.obj").unwrap_err()
}

const SQUARE: &str = "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\n";

#[test]
fn unit_cube_file_is_a_closed_unit_cube() {
    let m = read_obj("data/meshes/unit_cube.obj").unwrap();
    assert_eq!(m.positions().len(), 8);
    assert_eq!(m.triangles().len(), 12); // six quads, fan-triangulated
    assert_eq!(m.check().first, None);
    assert!((m.signed_volume() - 1.0).abs() < 1e-12);
    assert!((m.area() - 6.0).abs() < 1e-12);
    // Same through the extension dispatch.
    assert!(read_mesh("data/meshes/unit_cube.obj").unwrap() == m);
}

#[test]
fn open_box_file_is_refused_as_open() {
    let m = read_obj("data/meshes/open_box.obj").unwrap();
    let c = m.check();
    assert_eq!(c.open_edges, 4);
    assert!(matches!(c.first, Some(MeshDefect::OpenEdge { open_edges: 4, .. })));
}

#[test]
fn statement_forms() {
    let text = "# comment\r\nmtllib a.mtl\r\no thing\r\ng group\r\ns 1\r\nusemtl red\r\n\
                v 0 0 0 1\r\nv 1 0 0 0.5 0.5 0.5\r\nv 1 1 0\r\nv 0 \\\r\n 1 0\r\nvt 0 0\r\nvn 0 0 1\r\n\
                l 1 2\r\np 1\r\nf 1/1/1 2//1 -2/1 -1 # a quad\r\n";
    let m = parse_obj(text.as_bytes(), "t.obj").unwrap();
    assert_eq!(m.positions().len(), 4);
    assert_eq!(m.positions()[3].to_array(), [0.0, 1.0, 0.0]); // continued line
    assert_eq!(m.triangles(), &[[0, 1, 2], [0, 2, 3]]);
    // A byte-order mark is skipped.
    let bom = format!("\u{FEFF}{SQUARE}f 1 2 3\n");
    assert_eq!(parse_obj(bom.as_bytes(), "bom.obj").unwrap().triangles().len(), 1);
    // A pentagon gives a fan of three.
    let m = parse_obj(format!("{SQUARE}v -1 0.5 0\nf 1 2 3 4 5\n").as_bytes(), "p.obj").unwrap();
    assert_eq!(m.triangles(), &[[0, 1, 2], [0, 2, 3], [0, 3, 4]]);
}

#[test]
fn index_out_of_range_names_file_line_and_counts() {
    let text = format!("{SQUARE}v 0 0 1\nv 1 0 1\nv 1 1 1\nv 0 1 1\n\n\n\nf 1 2 9\n");
    let e = err(&text);
    assert!(
        matches!(
            e,
            MeshError::IndexOutOfRange {
                line: 12,
                index: 9,
                count: 8,
                ..
            }
        ),
        "{e:?}"
    );
    assert!(
        e.to_string()
            .starts_with("mesh.obj:12: face refers to vertex 9 but only 8 vertices are defined"),
        "{e}"
    );
    let e = err(&format!("{SQUARE}f -5 1 2\n"));
    assert!(
        matches!(
            e,
            MeshError::IndexOutOfRange {
                line: 5,
                index: -5,
                count: 4,
                ..
            }
        ),
        "{e:?}"
    );
    assert!(e.to_string().contains("before this line"), "{e}");
    // An index past every integer type is out of range too, not malformed.
    let e = err(&format!("{SQUARE}f 1 2 99999999999999999999\n"));
    assert!(
        e.to_string()
            .contains("mesh.obj:5: face refers to vertex 99999999999999999999 but only 4 vertices are defined"),
        "{e}"
    );
    let e = err(&format!("{SQUARE}f 1 2 3x\n"));
    assert!(e.to_string().contains("`3x` is not a vertex reference"), "{e}");
    // A face before the vertices it names.
    let e = err("v 0 0 0\nf 1 2 3\nv 1 0 0\nv 0 1 0\n");
    assert!(
        matches!(
            e,
            MeshError::IndexOutOfRange {
                line: 2,
                index: 2,
                count: 1,
                ..
            }
        ),
        "{e:?}"
    );
}

fn syntax(text: &str, line: usize, needle: &str) {
    match err(text) {
        MeshError::Syntax { file, line: l, what } => {
            assert_eq!((file.as_str(), l), ("mesh.obj", line), "{what}");
            assert!(what.contains(needle), "`{what}` lacks `{needle}`");
        }
        e => panic!("expected a syntax error, got {e:?}"),
    }
}

#[test]
fn every_syntax_error_names_its_line() {
    syntax("v 0 0 0\nv 1 zero 0\n", 2, "`zero` is not a number");
    syntax("v 0 0\n", 1, "expected 3 coordinates after `v`, found 2");
    syntax("v 0 nan 0\n", 1, "not a finite number");
    syntax("v 0 1e39 0\n", 1, "not a finite number");
    syntax(&format!("{SQUARE}f 0 1 2\n"), 5, "OBJ indices start at 1");
    syntax(&format!("{SQUARE}f 1 2 x/3\n"), 5, "`x/3` is not a vertex reference");
    syntax(
        &format!("{SQUARE}f 1 2\n"),
        5,
        "a face needs at least 3 vertices, found 2",
    );
    syntax(
        "v 0 0 0\ncurv 0 1 1 2\n",
        2,
        "free-form geometry (`curv`) is not supported",
    );
    syntax("v 0 0 0\n\nvertex 1 2 3\n", 3, "unknown statement `vertex`");
    let mut bin = b"v 0 0 0\n".to_vec();
    bin.extend_from_slice(&[0xff, 0xfe, b'\n']);
    match parse_obj(&bin, "b.obj").unwrap_err() {
        MeshError::Syntax { line: 2, what, .. } => assert!(what.contains("not UTF-8"), "{what}"),
        e => panic!("{e:?}"),
    }
}

#[test]
fn empty_missing_and_unknown_files() {
    let e = err("# nothing\nv 0 0 0\n");
    assert!(matches!(e, MeshError::Empty { .. }), "{e:?}");
    assert!(e.to_string().starts_with("mesh.obj: no triangles found"), "{e}");
    let e = read_obj("data/meshes/no_such_mesh.obj").unwrap_err();
    assert!(matches!(e, MeshError::Io { .. }), "{e:?}");
    assert!(e.to_string().starts_with("data/meshes/no_such_mesh.obj: "), "{e}");
    let e = read_mesh("data/meshes/README.md").unwrap_err();
    assert!(matches!(e, MeshError::UnknownFormat { .. }), "{e:?}");
    assert!(e.to_string().contains(".obj, .stl or .ply"), "{e}");
}
