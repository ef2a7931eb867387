//! Writers read back: OBJ, STL (both kinds) and PLY (both encodings) give
//! the same mesh exactly (f32 values are written losslessly); the PLY
//! reader's errors; the committed example meshes are what the generator
//! writes today.

use detailflow::geometry::{
    marching_cubes, parse_obj, parse_ply, parse_stl, read_mesh, write_obj_to, write_ply, write_ply_points_to,
    write_ply_to, write_stl_ascii_to, write_stl_binary_to, Grid, IsoOptions, MeshError, PlyFormat, TriMesh,
};
use glam::Vec3;

/// A mesh with awkward coordinates (not short decimals) and many vertices.
fn awkward() -> TriMesh {
    let n = 20;
    let grid = Grid::new(Vec3::new(-0.3, 1.7, 1e3), 0.0371, [n, n, n]).unwrap();
    let c = grid.bounds().centre();
    let field: Vec<f32> = (0..grid.cells())
        .map(|i| 0.31 - grid.centre_of(i).distance(c))
        .collect();
    marching_cubes(
        &field,
        &grid,
        &IsoOptions {
            level: 0.0,
            smoothing: 2,
        },
    )
    .unwrap()
}

#[test]
fn obj_round_trip_is_exact() {
    let m = awkward();
    let mut b = Vec::new();
    write_obj_to(&m, &mut b).unwrap();
    assert!(parse_obj(&b, "w.obj").unwrap() == m);
}

#[test]
fn stl_round_trips_are_exact() {
    let m = awkward();
    for binary in [true, false] {
        let mut b = Vec::new();
        if binary {
            write_stl_binary_to(&m, &mut b).unwrap();
        } else {
            write_stl_ascii_to(&m, &mut b).unwrap();
        }
        let r = parse_stl(&b, "w.stl").unwrap();
        // STL keeps corners, not indices: compare the corners and the welded topology.
        assert_eq!(r.triangles().len(), m.triangles().len());
        assert_eq!(r.positions().len(), m.positions().len());
        for t in 0..m.triangles().len() {
            assert_eq!(r.corners(t), m.corners(t));
        }
        assert_eq!(r.check().first, None);
    }
}

#[test]
fn ply_round_trips_are_exact() {
    let m = awkward();
    for format in [PlyFormat::Ascii, PlyFormat::BinaryLittleEndian] {
        let mut b = Vec::new();
        write_ply_to(&m, format, &mut b).unwrap();
        assert!(parse_ply(&b, "w.ply").unwrap() == m, "{format:?}");
    }
    // Through a file and the extension dispatch.
    let path = std::env::temp_dir().join(format!("detailflow_geometry_{}.ply", std::process::id()));
    write_ply(&m, &path, PlyFormat::BinaryLittleEndian).unwrap();
    let r = read_mesh(&path).unwrap();
    std::fs::remove_file(&path).ok();
    assert!(r == m);
}

#[test]
fn ply_reader_takes_other_layouts() {
    // Big-endian doubles, an extra property and element, a quad with uint indices.
    let mut b = b"ply\r\nformat binary_big_endian 1.0\r\ncomment made by hand\r\nelement vertex 4\r\n\
                  property double x\r\nproperty double y\r\nproperty double z\r\nproperty uchar red\r\n\
                  element face 1\r\nproperty list uchar uint vertex_index\r\nelement edge 1\r\n\
                  property int vertex1\r\nproperty int vertex2\r\nend_header\r\n"
        .to_vec();
    for p in [[0.0f64, 0.0, 0.0], [1.0, 0.0, 0.0], [1.0, 1.0, 0.0], [0.0, 1.0, 0.0]] {
        for c in p {
            b.extend_from_slice(&c.to_be_bytes());
        }
        b.push(255);
    }
    b.push(4);
    for i in [0u32, 1, 2, 3] {
        b.extend_from_slice(&i.to_be_bytes());
    }
    b.extend_from_slice(&[0, 0, 0, 0, 0, 0, 0, 1]);
    let m = parse_ply(&b, "h.ply").unwrap();
    assert_eq!(m.triangles(), &[[0, 1, 2], [0, 2, 3]]);
    assert_eq!(m.positions()[2], Vec3::new(1.0, 1.0, 0.0));
}

fn ply_err(text: &[u8]) -> MeshError {
    parse_ply(text, "e.ply").unwrap_err()
}

const HEAD: &str = "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n\
                    element face 1\nproperty list uchar int vertex_indices\nend_header\n";

#[test]
fn ply_errors_name_line_or_offset() {
    let ok = format!("{HEAD}0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n");
    assert_eq!(parse_ply(ok.as_bytes(), "e.ply").unwrap().triangles().len(), 1);
    let line = |e: MeshError| match e {
        MeshError::Syntax { line, what, .. } => (line, what),
        e => panic!("{e:?}"),
    };
    assert_eq!(line(ply_err(b"plx\n")).0, 1);
    let (l, w) = line(ply_err(HEAD.replace("ascii", "utf8").as_bytes()));
    assert!(l == 2 && w.contains("unknown format"), "{l} {w}");
    let (l, w) = line(ply_err(HEAD.replace("float y", "real y").as_bytes()));
    assert!(l == 5 && w.contains("unknown property type `real`"), "{l} {w}");
    let (_, w) = line(ply_err(HEAD.replace("property float z\n", "").as_bytes()));
    assert!(w.contains("x, y and z"), "{w}");
    let (l, w) = line(ply_err(&HEAD.as_bytes()[..40]));
    assert!(l == 4 && w.contains("end_header"), "{l} {w}");
    let (l, w) = line(ply_err(format!("{HEAD}0 0 0\n1 0 0\n0 1 0\n3 0 1 5\n").as_bytes()));
    assert!(l == 13 && w.contains("refers to vertex 5 but only 3"), "{l} {w}");
    let (l, w) = line(ply_err(format!("{HEAD}0 0 0\n1 x 0\n0 1 0\n3 0 1 2\n").as_bytes()));
    assert!(l == 11 && w.contains("`x` is not a number"), "{l} {w}");
    let (l, w) = line(ply_err(format!("{HEAD}0 0 0\n1 0\n0 1 0\n3 0 1 2\n").as_bytes()));
    assert!(l == 11 && w.contains("fewer values"), "{l} {w}");
    let (l, w) = line(ply_err(format!("{HEAD}0 0 0\n1 0 0 7\n0 1 0\n3 0 1 2\n").as_bytes()));
    assert!(l == 11 && w.contains("more values"), "{l} {w}");
    let (_, w) = line(ply_err(format!("{HEAD}0 0 0\n1 0 0\n0 1 0\n2 0 1\n").as_bytes()));
    assert!(w.contains("at least 3"), "{w}");
    let (_, w) = line(ply_err(format!("{HEAD}0 0 0\n1 0 0\n").as_bytes()));
    assert!(w.contains("file ends before"), "{w}");
    let (_, w) = line(ply_err(format!("{HEAD}0 0 0\n1 0 1e39\n0 1 0\n3 0 1 2\n").as_bytes()));
    assert!(w.contains("overflows"), "{w}");
    // rows beyond the declared counts: the counts or the file are wrong (blank lines are fine)
    assert!(parse_ply(
        format!("{HEAD}0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n\n  \n").as_bytes(),
        "e.ply"
    )
    .is_ok());
    let (l, w) = line(ply_err(
        format!("{HEAD}0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n\n3 9 9 9\n").as_bytes(),
    ));
    assert!(l == 15 && w.contains("data after the elements"), "{l} {w}");
    // Binary: truncated body, named by byte offset.
    let mut b = Vec::new();
    write_ply_to(
        &TriMesh::cuboid(Vec3::ZERO, Vec3::ONE),
        PlyFormat::BinaryLittleEndian,
        &mut b,
    )
    .unwrap();
    let cut = b.len() - 5;
    match ply_err(&b[..cut]) {
        e @ MeshError::Binary { offset, .. } => {
            // The last face is 13 bytes (count, three i32); its second index is cut.
            assert_eq!(offset as usize, b.len() - 8, "{e}");
            assert!(e.to_string().contains("truncated"), "{e}");
        }
        e => panic!("{e:?}"),
    }
    // and bytes after the last face
    let mut long = b.clone();
    long.extend_from_slice(&[0; 7]);
    match ply_err(&long) {
        e @ MeshError::Binary { offset, .. } => {
            assert_eq!(offset as usize, b.len(), "{e}");
            assert!(e.to_string().contains("7 more bytes"), "{e}");
        }
        e => panic!("{e:?}"),
    }
    // A point cloud is not a mesh.
    let mut pc = Vec::new();
    write_ply_points_to(
        &[Vec3::ZERO, Vec3::X],
        Some(&[Vec3::Z, Vec3::Z]),
        PlyFormat::Ascii,
        &mut pc,
    )
    .unwrap();
    assert!(matches!(ply_err(&pc), MeshError::Empty { .. }));
    assert!(String::from_utf8(pc)
        .unwrap()
        .contains("property float nz\nend_header\n0 0 0 0 0 1\n"));
}

#[test]
fn committed_example_meshes_are_what_the_generator_writes() {
    let sphere = TriMesh::icosphere(Vec3::ZERO, 1.0, 2);
    let mut obj = Vec::new();
    write_obj_to(&sphere, &mut obj).unwrap();
    assert!(
        std::fs::read("data/meshes/icosphere2.obj").unwrap() == obj,
        "regenerate: cargo run --example make_meshes"
    );
    let mut stl = Vec::new();
    write_stl_binary_to(&sphere, &mut stl).unwrap();
    assert!(std::fs::read("data/meshes/icosphere2.stl").unwrap() == stl);
    let mut cube = Vec::new();
    write_stl_ascii_to(&TriMesh::cuboid(Vec3::ZERO, Vec3::ONE), &mut cube).unwrap();
    assert!(std::fs::read("data/meshes/unit_cube_ascii.stl").unwrap() == cube);
    let read = read_mesh("data/meshes/icosphere2.obj").unwrap();
    assert_eq!(read.check().first, None);
    assert!(read == sphere);
    // the figure of data/scenes/stairs_figure.toml: six closed boxes on the stairs' platform
    let figure = read_mesh("data/meshes/figure.obj").unwrap();
    assert_eq!(figure.check().first, None, "closed");
    assert_eq!((figure.positions().len(), figure.triangles().len()), (48, 72));
}
