//! No panic on any input: every prefix of valid files, random byte
//! mutations and plain garbage go through the OBJ, STL and PLY parsers,
//! which must return (an error or a mesh), never panic or hang; what parses
//! also goes through the checks, repair, sampling and voxelisation.

use detailflow::geometry::{
    parse_obj, parse_ply, parse_stl, sample_mesh_surface, voxelize_mesh, write_ply_to, write_stl_ascii_to, ClosedMesh,
    Grid, PlyFormat, TriMesh,
};
use detailflow::par::Par;
use glam::Vec3;

struct Lcg(u64);
impl Lcg {
    fn next(&mut self) -> u64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        self.0 >> 33
    }
}

fn all(bytes: &[u8]) {
    let _ = parse_obj(bytes, "f.obj");
    let _ = parse_stl(bytes, "f.stl");
    let _ = parse_ply(bytes, "f.ply");
    // Whatever parses must also survive the checks.
    for m in [
        parse_obj(bytes, "f.obj"),
        parse_stl(bytes, "f.stl"),
        parse_ply(bytes, "f.ply"),
    ]
    .into_iter()
    .flatten()
    {
        let _ = m.check();
        let _ = (m.area(), m.signed_volume(), m.bounding_box());
        let _ = m.repair(1e-3);
        if let Some(b) = m.bounding_box() {
            // A spacing relative to the size keeps the work bounded (mutated coordinates can be huge).
            let _ = sample_mesh_surface(&m, b.size().max_element() / 10.0);
        }
        if let (Some(b), Ok(closed)) = (m.bounding_box(), ClosedMesh::new(m.clone())) {
            if let Ok(grid) = Grid::covering(b, b.size().max_element() / 8.0, 1) {
                let _ = voxelize_mesh(&closed, &grid, &Par::Seq);
            }
        }
    }
}

fn inputs() -> Vec<Vec<u8>> {
    let small = TriMesh::cuboid(Vec3::ZERO, Vec3::ONE);
    let mut out = vec![
        std::fs::read("data/meshes/unit_cube.obj").unwrap(),
        std::fs::read("data/meshes/open_box.obj").unwrap(),
        std::fs::read("data/meshes/unit_cube_ascii.stl").unwrap(),
    ];
    let mut stl = std::fs::read("data/meshes/icosphere2.stl").unwrap();
    stl.truncate(84 + 50 * 12);
    stl[80..84].copy_from_slice(&12u32.to_le_bytes());
    out.push(stl);
    for f in [PlyFormat::Ascii, PlyFormat::BinaryLittleEndian] {
        let mut b = Vec::new();
        write_ply_to(&small, f, &mut b).unwrap();
        out.push(b);
    }
    let mut a = Vec::new();
    write_stl_ascii_to(&small, &mut a).unwrap();
    out.push(a);
    out
}

#[test]
fn every_prefix_of_valid_files() {
    for file in inputs() {
        for n in 0..=file.len() {
            all(&file[..n]);
        }
    }
}

#[test]
fn random_mutations_of_valid_files() {
    let mut rng = Lcg(42);
    let specials = [
        b'\n', b' ', b'/', b'-', b'0', b'9', b'#', b'\\', b'e', b'.', 0, 0xff, b'f', b'v',
    ];
    for file in inputs() {
        for _ in 0..300 {
            let mut b = file.clone();
            for _ in 0..1 + rng.next() % 4 {
                let at = (rng.next() as usize) % b.len();
                b[at] = if rng.next() % 2 == 0 {
                    rng.next() as u8
                } else {
                    specials[rng.next() as usize % specials.len()]
                };
            }
            all(&b);
        }
    }
}

#[test]
fn garbage() {
    let mut rng = Lcg(9);
    let heads: [&[u8]; 6] = [
        b"",
        b"solid ",
        b"ply\n",
        b"ply\nformat binary_little_endian 1.0\nelement vertex 4000000000\nproperty float x\nend_header\n",
        b"v 1 2 3\nf ",
        b"solid x\nfacet normal 0 0 0\nouter loop\nvertex",
    ];
    for head in heads {
        for len in [0usize, 1, 5, 83, 84, 85, 134, 500] {
            let mut b = head.to_vec();
            b.extend((0..len).map(|_| rng.next() as u8));
            all(&b);
        }
    }
    // A binary STL that declares 4 billion triangles in 84 bytes, and one of the right size
    // filled with NaN.
    let mut b = vec![0u8; 84];
    b[80..84].copy_from_slice(&u32::MAX.to_le_bytes());
    assert!(parse_stl(&b, "big.stl").is_err());
    let mut b = vec![0xffu8; 84 + 50];
    b[80..84].copy_from_slice(&1u32.to_le_bytes());
    assert!(parse_stl(&b, "nan.stl").is_err());
}
