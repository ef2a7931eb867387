//! Closed meshes built by code: an axis-aligned box and an icosphere. They
//! are the reference solids of the geometry tests and the surface of the
//! [`super::Shape::Box`] shape, and `examples/make_meshes.rs` writes them to
//! `data/meshes/`.

use super::mesh::TriMesh;
use glam::Vec3;
use std::collections::HashMap;

impl TriMesh {
    /// The closed box between `min` and `max`: 8 vertices, 12 triangles,
    /// outward-oriented. Vertex `i` has x from bit 0 of `i`, y from bit 1 and
    /// z from bit 2 (0 = min, 1 = max).
    pub fn cuboid(min: Vec3, max: Vec3) -> TriMesh {
        let positions = (0..8)
            .map(|i| {
                Vec3::new(
                    if i & 1 == 0 { min.x } else { max.x },
                    if i & 2 == 0 { min.y } else { max.y },
                    if i & 4 == 0 { min.z } else { max.z },
                )
            })
            .collect();
        let triangles = vec![
            [0, 4, 6],
            [0, 6, 2], // -x
            [1, 3, 7],
            [1, 7, 5], // +x
            [0, 1, 5],
            [0, 5, 4], // -y
            [2, 6, 7],
            [2, 7, 3], // +y
            [0, 2, 3],
            [0, 3, 1], // -z
            [4, 5, 7],
            [4, 7, 6], // +z
        ];
        TriMesh::new(positions, triangles).expect("box indices are in range")
    }

    /// A closed icosphere of `radius` about `centre`: the icosahedron with
    /// every triangle split in four `subdivisions` times, new vertices pushed
    /// onto the sphere. `20·4^s` triangles, `10·4^s + 2` vertices; `s` is
    /// capped at 8 (1.3 M triangles).
    pub fn icosphere(centre: Vec3, radius: f32, subdivisions: u32) -> TriMesh {
        let p = (1.0 + 5f64.sqrt()) / 2.0;
        let mut unit: Vec<[f64; 3]> = [
            [-1.0, p, 0.0],
            [1.0, p, 0.0],
            [-1.0, -p, 0.0],
            [1.0, -p, 0.0],
            [0.0, -1.0, p],
            [0.0, 1.0, p],
            [0.0, -1.0, -p],
            [0.0, 1.0, -p],
            [p, 0.0, -1.0],
            [p, 0.0, 1.0],
            [-p, 0.0, -1.0],
            [-p, 0.0, 1.0],
        ]
        .iter()
        .map(|v| normalise(*v))
        .collect();
        let mut triangles: Vec<[u32; 3]> = vec![
            [0, 11, 5],
            [0, 5, 1],
            [0, 1, 7],
            [0, 7, 10],
            [0, 10, 11],
            [1, 5, 9],
            [5, 11, 4],
            [11, 10, 2],
            [10, 7, 6],
            [7, 1, 8],
            [3, 9, 4],
            [3, 4, 2],
            [3, 2, 6],
            [3, 6, 8],
            [3, 8, 9],
            [4, 9, 5],
            [2, 4, 11],
            [6, 2, 10],
            [8, 6, 7],
            [9, 8, 1],
        ];
        for _ in 0..subdivisions.min(8) {
            let mut mid: HashMap<(u32, u32), u32> = HashMap::new();
            let mut midpoint = |a: u32, b: u32, unit: &mut Vec<[f64; 3]>| -> u32 {
                *mid.entry((a.min(b), a.max(b))).or_insert_with(|| {
                    let (u, v) = (unit[a as usize], unit[b as usize]);
                    unit.push(normalise([u[0] + v[0], u[1] + v[1], u[2] + v[2]]));
                    (unit.len() - 1) as u32
                })
            };
            let mut next = Vec::with_capacity(4 * triangles.len());
            for &[a, b, c] in &triangles {
                let ab = midpoint(a, b, &mut unit);
                let bc = midpoint(b, c, &mut unit);
                let ca = midpoint(c, a, &mut unit);
                next.extend_from_slice(&[[a, ab, ca], [b, bc, ab], [c, ca, bc], [ab, bc, ca]]);
            }
            triangles = next;
        }
        let r = radius as f64;
        let positions = unit
            .iter()
            .map(|u| {
                Vec3::new(
                    (centre.x as f64 + r * u[0]) as f32,
                    (centre.y as f64 + r * u[1]) as f32,
                    (centre.z as f64 + r * u[2]) as f32,
                )
            })
            .collect();
        TriMesh::new(positions, triangles).expect("icosphere indices are in range")
    }
}

fn normalise(v: [f64; 3]) -> [f64; 3] {
    let l = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
    [v[0] / l, v[1] / l, v[2] / l]
}
