//! [`TriMesh`]: an indexed triangle mesh (positions and index triples), its
//! bounding box, area and signed volume, and validation of the properties a
//! closed solid needs ([`TriMesh::check`], [`TriMesh::validate_closed`]).
//!
//! ## Conventions
//! * Positions are `f32` ([`glam::Vec3`]); sums (area, volume) run in `f64`.
//! * Triangles are counter-clockwise seen from outside: the normal
//!   `(b − a) × (c − a)` points out, and a closed mesh so oriented has a
//!   positive signed volume.
//! * Every index of a `TriMesh` is in range: the constructor checks it, so no
//!   method can index out of bounds.
//!
//! ## Closed
//! A mesh is *closed* when every undirected edge is shared by exactly two
//! triangles that traverse it in opposite directions (an oriented 2-manifold
//! without boundary), no triangle is degenerate and every coordinate is
//! finite. A triangle is *degenerate* when it repeats a vertex or its height
//! over its longest edge is below [`DEGENERATE_RATIO`] of that edge (it is
//! collinear to within `f32` precision), so its normal is meaningless.

use glam::{DVec3, Vec3};
use thiserror::Error;

/// A triangle whose `2·area / longest_edge²` (height over longest edge) is at
/// or below this is degenerate. `f32` coordinates carry ~6e-8 relative error,
/// so a triangle flatter than this has no meaningful normal.
pub const DEGENERATE_RATIO: f64 = 1e-7;

/// An axis-aligned bounding box.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Aabb {
    pub min: Vec3,
    pub max: Vec3,
}

impl Aabb {
    /// The box spanned by two corners (in any order).
    pub fn new(a: Vec3, b: Vec3) -> Self {
        Self {
            min: a.min(b),
            max: a.max(b),
        }
    }

    /// Extent along each axis.
    pub fn size(&self) -> Vec3 {
        self.max - self.min
    }

    /// Centre of the box.
    pub fn centre(&self) -> Vec3 {
        0.5 * (self.min + self.max)
    }

    /// True when `p` lies in the closed box.
    pub fn contains(&self, p: Vec3) -> bool {
        p.cmpge(self.min).all() && p.cmple(self.max).all()
    }
}

/// Something a mesh lacks to be a valid closed solid (see the module docs).
/// Vertex and triangle numbers are 0-based positions in the mesh.
#[derive(Clone, Debug, Error, PartialEq)]
pub enum MeshDefect {
    #[error("the mesh has no triangles")]
    Empty,
    #[error("triangle {triangle} refers to vertex {index} but only {count} vertices exist")]
    IndexOutOfRange { triangle: usize, index: u32, count: usize },
    #[error("vertex {vertex} has a non-finite coordinate; every coordinate must be a finite number")]
    NonFinite { vertex: usize },
    #[error(
        "triangle {triangle} (vertices {vertices:?}) is degenerate (zero area); {degenerate} such triangle(s) in \
         all: drop them or merge their vertices (TriMesh::repair)"
    )]
    Degenerate {
        triangle: usize,
        vertices: [u32; 3],
        degenerate: usize,
    },
    #[error(
        "edge between vertices {a} and {b} belongs to triangle {triangle} only: the mesh is open there \
         ({open_edges} open edge(s) in all); close the hole or use a closed mesh"
    )]
    OpenEdge {
        a: u32,
        b: u32,
        triangle: usize,
        open_edges: usize,
    },
    #[error(
        "edge between vertices {a} and {b} is shared by {count} triangles; a closed surface shares every edge \
         between exactly two (split touching parts into separate meshes)"
    )]
    NonManifoldEdge { a: u32, b: u32, count: usize },
    #[error(
        "triangles {t0} and {t1} both run from vertex {a} to vertex {b}: neighbours must be oriented consistently \
         ({inconsistent} such edge(s) in all); flip the winding of one of them"
    )]
    InconsistentOrientation {
        a: u32,
        b: u32,
        t0: usize,
        t1: usize,
        inconsistent: usize,
    },
}

/// Counts of every defect [`TriMesh::check`] looks for, and the first one
/// found in the order empty, non-finite, degenerate, edges.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct MeshCheck {
    pub non_finite_vertices: usize,
    pub degenerate_triangles: usize,
    pub open_edges: usize,
    pub non_manifold_edges: usize,
    pub inconsistent_edges: usize,
    pub first: Option<MeshDefect>,
}

impl MeshCheck {
    /// True when the mesh is a valid closed solid.
    pub fn is_closed(&self) -> bool {
        self.first.is_none()
    }
}

/// An indexed triangle mesh; see the module docs for the conventions.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct TriMesh {
    positions: Vec<Vec3>,
    triangles: Vec<[u32; 3]>,
}

impl TriMesh {
    /// A mesh from positions and index triples.
    ///
    /// # Errors
    /// [`MeshDefect::IndexOutOfRange`] for the first index past the positions.
    pub fn new(positions: Vec<Vec3>, triangles: Vec<[u32; 3]>) -> Result<Self, MeshDefect> {
        let count = positions.len();
        for (triangle, t) in triangles.iter().enumerate() {
            if let Some(&index) = t.iter().find(|&&i| i as usize >= count) {
                return Err(MeshDefect::IndexOutOfRange { triangle, index, count });
            }
        }
        Ok(Self { positions, triangles })
    }

    /// Vertex positions.
    pub fn positions(&self) -> &[Vec3] {
        &self.positions
    }

    /// Index triples, counter-clockwise seen from outside.
    pub fn triangles(&self) -> &[[u32; 3]] {
        &self.triangles
    }

    /// Moves positions and triangles out.
    pub fn into_parts(self) -> (Vec<Vec3>, Vec<[u32; 3]>) {
        (self.positions, self.triangles)
    }

    /// True when there is no triangle.
    pub fn is_empty(&self) -> bool {
        self.triangles.is_empty()
    }

    /// Positions of the corners of triangle `t`.
    #[inline]
    pub fn corners(&self, t: usize) -> [Vec3; 3] {
        self.triangles[t].map(|i| self.positions[i as usize])
    }

    /// Corners of triangle `t` in `f64`.
    #[inline]
    pub(crate) fn corners_f64(&self, t: usize) -> [DVec3; 3] {
        self.corners(t).map(|p| p.as_dvec3())
    }

    /// Bounding box of the vertices used by triangles; `None` for an empty
    /// mesh or when a used coordinate is not finite.
    pub fn bounding_box(&self) -> Option<Aabb> {
        let mut min = Vec3::splat(f32::INFINITY);
        let mut max = Vec3::splat(f32::NEG_INFINITY);
        for t in &self.triangles {
            for &i in t {
                let p = self.positions[i as usize];
                min = min.min(p);
                max = max.max(p);
            }
        }
        (min.is_finite() && max.is_finite()).then_some(Aabb { min, max })
    }

    /// Total surface area (in `f64`).
    pub fn area(&self) -> f64 {
        (0..self.triangles.len())
            .map(|t| {
                let [a, b, c] = self.corners_f64(t);
                0.5 * (b - a).cross(c - a).length()
            })
            .sum()
    }

    /// Signed volume (divergence theorem, in `f64`, relative to the bounding
    /// box centre for accuracy). Positive for a closed, outward-oriented mesh;
    /// meaningless for an open one.
    pub fn signed_volume(&self) -> f64 {
        let o = self.bounding_box().map_or(DVec3::ZERO, |b| b.centre().as_dvec3());
        (0..self.triangles.len())
            .map(|t| {
                let [a, b, c] = self.corners_f64(t).map(|p| p - o);
                a.dot(b.cross(c))
            })
            .sum::<f64>()
            / 6.0
    }

    /// Unit normal of triangle `t` (zero for a degenerate triangle).
    pub fn face_normal(&self, t: usize) -> Vec3 {
        let [a, b, c] = self.corners_f64(t);
        (b - a).cross(c - a).normalize_or_zero().as_vec3()
    }

    /// Area-weighted vertex normals (unit; zero for unused vertices).
    pub fn vertex_normals(&self) -> Vec<Vec3> {
        let mut n = vec![DVec3::ZERO; self.positions.len()];
        for (t, tri) in self.triangles.iter().enumerate() {
            let [a, b, c] = self.corners_f64(t);
            let w = (b - a).cross(c - a);
            for &i in tri {
                n[i as usize] += w;
            }
        }
        n.into_iter().map(|v| v.normalize_or_zero().as_vec3()).collect()
    }

    /// True when triangle `t` is degenerate (see the module docs).
    pub fn is_degenerate(&self, t: usize) -> bool {
        let [i, j, k] = self.triangles[t];
        if i == j || j == k || k == i {
            return true;
        }
        let [a, b, c] = self.corners_f64(t);
        let longest = (b - a)
            .length_squared()
            .max((c - b).length_squared())
            .max((a - c).length_squared());
        let twice_area = (b - a).cross(c - a).length();
        twice_area.is_nan() || twice_area <= DEGENERATE_RATIO * longest
    }

    /// Looks for every defect of a closed solid (see the module docs) and
    /// counts them. Runs in `O(n log n)` for `n` triangles.
    pub fn check(&self) -> MeshCheck {
        let mut out = MeshCheck::default();
        if self.triangles.is_empty() {
            out.first = Some(MeshDefect::Empty);
            return out;
        }
        let mut used = vec![false; self.positions.len()];
        for t in &self.triangles {
            for &i in t {
                used[i as usize] = true;
            }
        }
        let mut first_non_finite = None;
        for (v, p) in self.positions.iter().enumerate() {
            if used[v] && !p.is_finite() {
                out.non_finite_vertices += 1;
                first_non_finite.get_or_insert(MeshDefect::NonFinite { vertex: v });
            }
        }
        let mut first_degenerate = None;
        for t in 0..self.triangles.len() {
            if self.is_degenerate(t) {
                out.degenerate_triangles += 1;
                first_degenerate.get_or_insert((t, self.triangles[t]));
            }
        }
        let degenerate = first_degenerate.map(|(triangle, vertices)| MeshDefect::Degenerate {
            triangle,
            vertices,
            degenerate: out.degenerate_triangles,
        });
        let edge = self.check_edges(&mut out);
        out.first = first_non_finite.or(degenerate).or(edge);
        out
    }

    /// Edge part of [`TriMesh::check`]: sorts the directed edges by their
    /// undirected key and inspects each group.
    fn check_edges(&self, out: &mut MeshCheck) -> Option<MeshDefect> {
        // (lo, hi, triangle, forward: edge runs lo -> hi)
        let mut edges: Vec<(u32, u32, u32, bool)> = Vec::with_capacity(3 * self.triangles.len());
        for (t, tri) in self.triangles.iter().enumerate() {
            for e in 0..3 {
                let (a, b) = (tri[e], tri[(e + 1) % 3]);
                if a != b {
                    edges.push((a.min(b), a.max(b), t as u32, a < b));
                }
            }
        }
        edges.sort_unstable();
        let (mut open, mut non_manifold, mut inconsistent) = (None, None, None);
        for group in edges.chunk_by(|x, y| (x.0, x.1) == (y.0, y.1)) {
            let (a, b) = (group[0].0, group[0].1);
            match group.len() {
                1 => {
                    out.open_edges += 1;
                    let (a, b) = if group[0].3 { (a, b) } else { (b, a) };
                    open.get_or_insert((a, b, group[0].2 as usize));
                }
                2 if group[0].3 == group[1].3 => {
                    out.inconsistent_edges += 1;
                    let (a, b) = if group[0].3 { (a, b) } else { (b, a) };
                    inconsistent.get_or_insert((a, b, group[0].2 as usize, group[1].2 as usize));
                }
                2 => {}
                count => {
                    out.non_manifold_edges += 1;
                    non_manifold.get_or_insert(MeshDefect::NonManifoldEdge { a, b, count });
                }
            }
        }
        let open = open.map(|(a, b, triangle)| MeshDefect::OpenEdge {
            a,
            b,
            triangle,
            open_edges: out.open_edges,
        });
        let inconsistent = inconsistent.map(|(a, b, t0, t1)| MeshDefect::InconsistentOrientation {
            a,
            b,
            t0,
            t1,
            inconsistent: out.inconsistent_edges,
        });
        open.or(non_manifold).or(inconsistent)
    }

    /// `Ok` when the mesh is a valid closed solid, else the first defect.
    ///
    /// # Errors
    /// The first [`MeshDefect`] of [`TriMesh::check`].
    pub fn validate_closed(&self) -> Result<(), MeshDefect> {
        match self.check().first {
            None => Ok(()),
            Some(d) => Err(d),
        }
    }

    /// The same mesh with every triangle's winding reversed (normals flipped).
    pub fn flipped(&self) -> TriMesh {
        let triangles = self.triangles.iter().map(|&[a, b, c]| [a, c, b]).collect();
        TriMesh {
            positions: self.positions.clone(),
            triangles,
        }
    }

    /// The mesh mapped by an affine transform (scene placement). A transform
    /// that mirrors (negative determinant) also reverses every winding, so
    /// the result stays outward-oriented.
    pub fn transformed(&self, t: glam::Affine3A) -> TriMesh {
        let positions = self.positions.iter().map(|&p| t.transform_point3(p)).collect();
        let mirrored = t.matrix3.determinant() < 0.0;
        let triangles = if mirrored {
            self.triangles.iter().map(|&[a, b, c]| [a, c, b]).collect()
        } else {
            self.triangles.clone()
        };
        TriMesh { positions, triangles }
    }

    /// Appends another mesh (indices shifted).
    pub fn append(&mut self, other: &TriMesh) {
        let base = self.positions.len() as u32;
        self.positions.extend_from_slice(&other.positions);
        self.triangles
            .extend(other.triangles.iter().map(|t| t.map(|i| i + base)));
    }
}
