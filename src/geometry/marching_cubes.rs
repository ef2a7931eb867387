//! Iso-surfaces of a scalar field on a [`Grid`] (e.g. the free-surface fill
//! fraction at ½), as a [`TriMesh`] with one vertex per cut edge.
//!
//! ## Samples and cubes
//! Sample `i + nx·(j + ny·k)` sits at the centre of grid cell `(i, j, k)`;
//! the cubes are spanned by 2×2×2 neighbouring samples. A sample is *inside*
//! when its value is `≥ level`; triangles are oriented with their normals
//! pointing from inside to outside (out of the fluid for a fill fraction).
//!
//! ## Marching tetrahedra in the cubes
//! Each cube is split into the six tetrahedra of the Freudenthal (Kuhn)
//! subdivision, all along the cube diagonal from its lowest to its highest
//! corner; the split is the same in every cube, so neighbouring cubes split
//! their shared face along the same diagonal. Within a tetrahedron the
//! surface is one triangle (one or three corners inside) or a quad of two
//! (two inside), oriented combinatorially from the tetrahedron's positive
//! vertex order. There are no ambiguous cases (the cube table's face
//! ambiguities that crack meshes do not arise), so the result is the level
//! set of the piecewise-linear interpolant: a closed, consistently oriented
//! 2-manifold wherever it does not reach the grid's border, by construction.
//! The cost is more triangles than a cube table gives (the edges include
//! face and cube diagonals).
//!
//! A cut edge gets one vertex at the linear interpolation point, shared by
//! all triangles that use the edge; the parameter is kept within
//! `[1e-3, 1 − 1e-3]` of the edge so that a sample exactly at the level does
//! not collapse triangles (the surface moves by at most 1e-3 of an edge).
//!
//! ## Smoothing
//! [`IsoOptions::smoothing`] runs Taubin's λ|μ smoothing (λ = 0.5,
//! μ = −0.53, umbrella weights), which removes the staircase of a fill field
//! without the shrinking of plain Laplacian smoothing. Vertices on the open
//! border of the mesh stay put. Connectivity never changes.

use super::grid::Grid;
use super::mesh::TriMesh;
use glam::{DVec3, Vec3};
use thiserror::Error;

/// Why an iso-surface cannot be extracted.
#[derive(Clone, Debug, Error, PartialEq)]
pub enum IsoError {
    #[error("field has {found} values but the grid {dims:?} has {expected} samples")]
    FieldLength {
        expected: usize,
        found: usize,
        dims: [usize; 3],
    },
    #[error("field value {value} at sample {index} is not finite; the field must be finite everywhere")]
    NonFinite { index: usize, value: f32 },
    #[error("iso level {0} must be finite")]
    Level(f32),
    #[error(transparent)]
    Grid(#[from] super::grid::GridError),
}

/// Options of [`marching_cubes`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct IsoOptions {
    /// Iso level (inside: value ≥ level).
    pub level: f32,
    /// Taubin smoothing iterations (0: none; 2–5 is light).
    pub smoothing: u32,
}

impl Default for IsoOptions {
    /// Level ½ (fill fraction), no smoothing.
    fn default() -> Self {
        Self {
            level: 0.5,
            smoothing: 0,
        }
    }
}

/// Parameter clamp along an edge (see the module docs).
const EDGE_CLAMP: f64 = 1e-3;

/// The six Freudenthal tetrahedra of a cube as corner numbers (bit 0: +x,
/// bit 1: +y, bit 2: +z), each in positive orientation.
fn tetrahedra() -> [[usize; 4]; 6] {
    let perms = [[0, 1, 2], [0, 2, 1], [1, 0, 2], [1, 2, 0], [2, 0, 1], [2, 1, 0]];
    perms.map(|p| {
        let a = 1 << p[0];
        let b = a | (1 << p[1]);
        let mut t = [0, a, b, 7];
        let v = |c: usize| DVec3::new((c & 1) as f64, ((c >> 1) & 1) as f64, ((c >> 2) & 1) as f64);
        if (v(t[1]) - v(t[0])).dot((v(t[2]) - v(t[0])).cross(v(t[3]) - v(t[0]))) < 0.0 {
            t.swap(1, 2);
        }
        t
    })
}

/// An even permutation of `0..4` that starts with `prefix`.
fn even_with_prefix(prefix: &[usize]) -> [usize; 4] {
    let mut p = [0usize; 4];
    p[..prefix.len()].copy_from_slice(prefix);
    let mut n = prefix.len();
    for v in 0..4 {
        if !prefix.contains(&v) {
            p[n] = v;
            n += 1;
        }
    }
    let inversions = (0..4)
        .flat_map(|i| (i + 1..4).map(move |j| (i, j)))
        .filter(|&(i, j)| p[i] > p[j])
        .count();
    if inversions % 2 == 1 {
        p.swap(2, 3);
    }
    p
}

/// Triangles of a tetrahedron with inside mask `mask` (bit `v`: local vertex
/// `v` inside), as pairs of local vertices whose edge holds each corner.
fn tet_case(mask: usize) -> ([[(usize, usize); 3]; 2], usize) {
    let inside: Vec<usize> = (0..4).filter(|v| mask >> v & 1 == 1).collect();
    let none = [[(0, 0); 3]; 2];
    match inside.len() {
        1 => {
            let [i, j, k, l] = even_with_prefix(&inside);
            ([[(i, j), (i, k), (i, l)], none[0]], 1)
        }
        3 => {
            let o = (0..4).find(|v| !inside.contains(v)).unwrap_or(0);
            let [o, j, k, l] = even_with_prefix(&[o]);
            ([[(o, j), (o, l), (o, k)], none[0]], 1)
        }
        2 => {
            let [i, j, k, l] = even_with_prefix(&inside);
            ([[(i, k), (i, l), (j, l)], [(i, k), (j, l), (j, k)]], 2)
        }
        _ => (none, 0),
    }
}

/// Iso-surface of `field` (one value per grid sample, index
/// `i + nx·(j + ny·k)`) at `options.level`; see the module docs. A field
/// entirely on one side of the level gives an empty mesh.
///
/// # Errors
/// [`IsoError`] when the field length does not match the grid, a value or
/// the level is not finite.
pub fn marching_cubes(field: &[f32], grid: &Grid, options: &IsoOptions) -> Result<TriMesh, IsoError> {
    let [nx, ny, nz] = grid.dims();
    if field.len() != grid.cells() {
        return Err(IsoError::FieldLength {
            expected: grid.cells(),
            found: field.len(),
            dims: grid.dims(),
        });
    }
    if !options.level.is_finite() {
        return Err(IsoError::Level(options.level));
    }
    if let Some((index, &value)) = field.iter().enumerate().find(|v| !v.1.is_finite()) {
        return Err(IsoError::NonFinite { index, value });
    }
    let level = options.level;
    let tets = tetrahedra();
    let cases: Vec<_> = (0..16).map(tet_case).collect();
    let layer = nx * ny;
    // Vertex of each edge (lower sample, direction 1..=7), for sample layers k and k+1.
    let mut cur = vec![u32::MAX; 7 * layer];
    let mut next = vec![u32::MAX; 7 * layer];
    let mut positions: Vec<Vec3> = Vec::new();
    let mut triangles: Vec<[u32; 3]> = Vec::new();
    let corner_offset = |c: usize| (c & 1) + nx * ((c >> 1) & 1) + layer * ((c >> 2) & 1);
    for k in 0..nz.saturating_sub(1) {
        for j in 0..ny - 1 {
            for i in 0..nx - 1 {
                let base = grid.index(i, j, k);
                let vals: [f32; 8] = std::array::from_fn(|c| field[base + corner_offset(c)]);
                let inside: [bool; 8] = vals.map(|v| v >= level);
                if inside.iter().all(|&b| b) || inside.iter().all(|&b| !b) {
                    continue;
                }
                for t in &tets {
                    let mask = (0..4).fold(0, |m, v| m | (inside[t[v]] as usize) << v);
                    let (tris, n) = cases[mask];
                    for tri in &tris[..n] {
                        let ids = tri.map(|(a, b)| {
                            let (lo, hi) = if t[a] & t[b] == t[a] {
                                (t[a], t[b])
                            } else {
                                (t[b], t[a])
                            };
                            let d = lo ^ hi;
                            let slot = (base + corner_offset(lo)) % layer * 7 + d - 1;
                            let store = if lo & 4 == 0 { &mut cur } else { &mut next };
                            if store[slot] == u32::MAX {
                                let (v0, v1) = (vals[lo] as f64, vals[hi] as f64);
                                let s = ((level as f64 - v0) / (v1 - v0)).clamp(EDGE_CLAMP, 1.0 - EDGE_CLAMP);
                                let p0 = grid.centre_f64(i + (lo & 1), j + ((lo >> 1) & 1), k + ((lo >> 2) & 1));
                                let p1 = grid.centre_f64(i + (hi & 1), j + ((hi >> 1) & 1), k + ((hi >> 2) & 1));
                                store[slot] = positions.len() as u32;
                                positions.push((p0 + s * (p1 - p0)).as_vec3());
                            }
                            store[slot]
                        });
                        triangles.push(ids);
                    }
                }
            }
        }
        std::mem::swap(&mut cur, &mut next);
        next.fill(u32::MAX);
    }
    let mesh = TriMesh::new(positions, triangles).expect("edge vertices are created before use");
    Ok(if options.smoothing > 0 {
        smooth_taubin(&mesh, options.smoothing)
    } else {
        mesh
    })
}

/// Taubin λ|μ smoothing (λ = 0.5, μ = −0.53, umbrella weights) for
/// `iterations` rounds; vertices on open edges stay put.
pub fn smooth_taubin(mesh: &TriMesh, iterations: u32) -> TriMesh {
    let n = mesh.positions().len();
    let mut edges: Vec<(u32, u32)> = Vec::with_capacity(3 * mesh.triangles().len());
    for t in mesh.triangles() {
        for e in 0..3 {
            let (a, b) = (t[e], t[(e + 1) % 3]);
            edges.push((a.min(b), a.max(b)));
        }
    }
    edges.sort_unstable();
    let mut fixed = vec![false; n];
    let mut unique = Vec::with_capacity(edges.len() / 2);
    for g in edges.chunk_by(|x, y| x == y) {
        if g.len() == 1 {
            fixed[g[0].0 as usize] = true;
            fixed[g[0].1 as usize] = true;
        }
        if g[0].0 != g[0].1 {
            unique.push(g[0]);
        }
    }
    let mut p: Vec<DVec3> = mesh.positions().iter().map(|v| v.as_dvec3()).collect();
    let mut sum = vec![DVec3::ZERO; n];
    let mut count = vec![0u32; n];
    for &(a, b) in &unique {
        count[a as usize] += 1;
        count[b as usize] += 1;
    }
    for _ in 0..iterations {
        for factor in [0.5, -0.53] {
            sum.fill(DVec3::ZERO);
            for &(a, b) in &unique {
                let (a, b) = (a as usize, b as usize);
                sum[a] += p[b];
                sum[b] += p[a];
            }
            for v in 0..n {
                if !fixed[v] && count[v] > 0 {
                    let avg = sum[v] / count[v] as f64;
                    let d = avg - p[v];
                    p[v] += factor * d;
                }
            }
        }
    }
    let positions = p.into_iter().map(|v| v.as_vec3()).collect();
    TriMesh::new(positions, mesh.triangles().to_vec()).expect("same connectivity")
}
