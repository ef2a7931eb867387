//! Mean value coordinates of points against a closed triangle mesh (paper
//! §3.1: "the control particles are then displaced for each mesh of the
//! animation sequence using mean value coordinates \[JSW05\]").
//!
//! Ju, Schaefer, Warren 2005, "Mean value coordinates for closed triangular
//! meshes" (SIGGRAPH 2005). For a point `x` and a closed mesh with vertices
//! `p_j`, the coordinates `λ_j(x) = w_j / Σ_k w_k` (JSW05 eq. 2–4, the mean
//! value interpolant of eq. 1 with `f = p` the vertex positions) have
//! * partition of unity, `Σ_j λ_j = 1`, and
//! * linear precision, `Σ_j λ_j p_j = x` (JSW05 §2),
//!
//! so moving the vertices by any affine map moves `x` by the same map: a
//! sampling of the first mesh of an animation follows every later mesh.
//!
//! ## Algorithm (JSW05 §3.3, Fig. 4, "robust" pseudo-code), in `f64`
//! For each mesh vertex: `d_j = |p_j − x|`; when `d_j < ε_d` the point *is*
//! that vertex and gets weight 1 on it alone. Otherwise `u_j = (p_j − x)/d_j`,
//! and for each triangle `(1, 2, 3)` (indices cyclic):
//! * `θ_i` = angle between `u_{i+1}` and `u_{i−1}` (eq. 5 writes
//!   `θ_i = 2 arcsin(|u_{i+1} − u_{i−1}|/2)`; computed here as
//!   `atan2(|u_{i+1} × u_{i−1}|, u_{i+1} · u_{i−1})`, the same angle, accurate
//!   also near π), `h = Σθ_i / 2`;
//! * `π − h < ε_h`: `x` lies on the triangle; the result is its 2D
//!   barycentric weights `w_i = sin θ_i · d_{i−1} · d_{i+1}` (pseudo-code,
//!   "π-case"; computed as `|(p_{i+1} − x) × (p_{i−1} − x)|`, the same
//!   number, exactly 0 on the opposite edge), every other vertex gets 0;
//! * `c_i = 2 sin h · sin(h − θ_i) / (sin θ_{i+1} sin θ_{i−1}) − 1` (eq. 6,
//!   the cosine of the spherical triangle's angle at `u_i`);
//! * `s_i = sign(det[u_1, u_2, u_3]) · √(1 − c_i²)`; computed here as
//!   `det[u_1, u_2, u_3] / (sin θ_{i+1} sin θ_{i−1})`, which is the same
//!   number (spherical sine rule) without the cancellation of `√(1 − c²)`
//!   near `|c| = 1`;
//! * any `|s_i| ≤ ε_s`: `x` lies in the triangle's plane outside it, whose
//!   contribution vanishes: skip the triangle;
//! * else `w_i += (θ_i − c_{i+1} θ_{i−1} − c_{i−1} θ_{i+1}) / (d_i sin θ_{i+1} s_{i−1})` (eq. 7).
//!
//! `ε_d = 1e-12 ×` the mesh's bounding-box diagonal, `ε_h = 1e-12`,
//! `ε_s = 1e-8`. The tolerances are consistent: near a face at relative
//! distance `δ`, `s ~ δ` while `π − h ~ δ²`, so the π-case catches the
//! point before its own triangle could be skipped; the π-case's error is
//! `O(δ) ≤ 1e-6` of the box.
//!
//! ## Points outside the mesh
//! MVC is defined everywhere off the surface for a closed mesh (JSW05 §3.1),
//! so points outside are accepted; their weights may be negative (also
//! inside a non-convex mesh) and still reproduce affine maps. Only where the
//! weights' sum vanishes ([`MvcError::Undefined`]) is there no coordinate.
//!
//! ## Storage and `keep`
//! Weights are stored compressed by point (CSR): `offsets[i]..offsets[i+1]`
//! index the vertex numbers (`u32`) and weights (`f32`) of point `i`, sorted
//! by vertex. Inside a closed mesh nearly every vertex has a nonzero weight,
//! so `keep = 1` stores `points × vertices` entries. `keep < 1` keeps, for
//! each point, the `⌈keep · n⌉` (at least one) largest of its `n` weights and
//! rescales them to sum to 1, as the paper authors' El'Beem did with 50 %.
//! That **breaks exact affine reproduction** (the dropped weights carried part
//! of `x`): points drift towards the kept (nearest) vertices by an amount
//! that depends on the mesh — on the unit icosphere of `data/meshes/`
//! (162 vertices), `keep = 0.5` moves interior points by up to 0.35 at rest
//! (measured in `tests/control_mvc.rs`). The drift is part of the rest
//! mapping and then follows the mesh; use `keep = 1` where the rest shape
//! matters. Keeping the largest (signed) weights guarantees the kept sum
//! is at least `k/n > 0`, so the rescaling is always defined.
//!
//! [`MeanValueCoords::apply`] evaluates `Σ λ_j p'_j / Σ λ_j` in `f64` on the
//! deformed vertices `p'` (dividing by the stored sum removes the `f32`
//! rounding of the weights from translations).
//!
//! ## Cost
//! Building costs `points × triangles` triangle evaluations (three `atan2`,
//! a few `sin`, one determinant each) plus `points × vertices` for the
//! directions, and stores `points × vertices × keep` weights (8 bytes each).
//! Measured once (not a timed test) on one core of a shared, loaded
//! two-core machine: ~130 ns per point–triangle pair (4224 points against
//! the 1280-triangle icosphere of subdivision 3 in 0.7 s), so the paper's
//! 69k samples of a ~10k-triangle horse take minutes on one core, once per
//! sequence. Applying costs ~6 ns per stored weight per frame.

use crate::geometry::{MeshDefect, TriMesh};
use crate::par::Par;
use glam::{DVec3, Vec3};
use std::f64::consts::PI;
use thiserror::Error;

/// The most weights one [`MeanValueCoords`] stores (8 GiB at 8 bytes each).
pub const MAX_WEIGHTS: u64 = 1 << 30;

/// At-vertex distance tolerance, relative to the bounding-box diagonal.
const EPS_VERTEX: f64 = 1e-12;
/// π-case tolerance on `π − h` (JSW05 Fig. 4).
const EPS_PI: f64 = 1e-12;
/// Near-coplanar tolerance on `|s_i|` (JSW05 Fig. 4).
const EPS_COPLANAR: f64 = 1e-8;
/// Points per parallel work item.
const CHUNK: usize = 16;

/// Why mean value coordinates cannot be computed or applied.
#[derive(Clone, Debug, Error, PartialEq)]
pub enum MvcError {
    /// The mesh is not a closed solid; MVC needs a closed surface around the points.
    #[error("mean value coordinates need a closed mesh: {0}")]
    NotClosed(MeshDefect),
    /// A sample point has a NaN or infinite coordinate.
    #[error("point {index} has a non-finite coordinate ({point}); every coordinate must be a finite number")]
    NonFinitePoint { index: usize, point: Vec3 },
    /// A vertex of the deformed mesh has a NaN or infinite coordinate.
    #[error("vertex {vertex} of the deformed mesh has a non-finite coordinate ({position})")]
    NonFiniteVertex { vertex: usize, position: Vec3 },
    /// The deformed mesh has another vertex count than the one the weights were computed on.
    #[error(
        "the deformed mesh has {got} vertices but the weights were computed on a mesh with {expected}; every \
         mesh of a sequence must have the same vertices"
    )]
    VertexCount { expected: usize, got: usize },
    /// The output buffer's length differs from the number of points.
    #[error("the output holds {got} positions but there are {expected} points")]
    OutputLength { expected: usize, got: usize },
    /// The kept fraction of weights is outside `(0, 1]`.
    #[error("the kept fraction of weights is {0}; it must lie in (0, 1] (1 keeps all)")]
    Keep(f32),
    /// Storing the weights would take more than [`MAX_WEIGHTS`] entries.
    #[error(
        "{points} points × {kept} kept weights each = {total} weights, more than {max}; use fewer points, a \
         coarser mesh or a smaller kept fraction"
    )]
    TooLarge {
        points: usize,
        kept: u64,
        total: u64,
        max: u64,
    },
    /// The weights of a point sum to (nearly) zero, so they cannot be normalised.
    #[error(
        "the mean value weights of point {index} ({point}) sum to zero: the coordinates are not defined there \
         (a point far outside a non-convex mesh)"
    )]
    Undefined { index: usize, point: Vec3 },
}

/// Mean value coordinates of a set of points over the vertices of one mesh,
/// stored compressed by point (see the module docs).
#[derive(Clone, Debug, PartialEq)]
pub struct MeanValueCoords {
    vertex_count: usize,
    offsets: Vec<usize>,
    vertices: Vec<u32>,
    weights: Vec<f32>,
}

impl MeanValueCoords {
    /// Mean value coordinates of every point of `points` against `mesh`
    /// (closed), keeping the largest fraction `keep ∈ (0, 1]` of each point's
    /// weights; parallel over points with `par`.
    ///
    /// # Errors
    /// [`MvcError::Keep`], [`MvcError::NotClosed`], [`MvcError::NonFinitePoint`],
    /// [`MvcError::TooLarge`], or [`MvcError::Undefined`] for the first point
    /// whose weights do not normalise.
    pub fn new(mesh: &TriMesh, points: &[Vec3], keep: f32, par: &Par) -> Result<Self, MvcError> {
        if !(keep > 0.0 && keep <= 1.0) {
            return Err(MvcError::Keep(keep));
        }
        mesh.validate_closed().map_err(MvcError::NotClosed)?;
        if let Some((index, &point)) = points.iter().enumerate().find(|(_, p)| !p.is_finite()) {
            return Err(MvcError::NonFinitePoint { index, point });
        }
        let positions: Vec<DVec3> = mesh.positions().iter().map(|p| p.as_dvec3()).collect();
        let mut used: Vec<u32> = mesh.triangles().iter().flatten().copied().collect();
        used.sort_unstable();
        used.dedup();
        let kept = kept_count(keep, used.len()) as u64;
        let total = points.len() as u64 * kept;
        if total > MAX_WEIGHTS {
            return Err(MvcError::TooLarge {
                points: points.len(),
                kept,
                total,
                max: MAX_WEIGHTS,
            });
        }
        let diagonal = mesh.bounding_box().map_or(1.0, |b| b.size().as_dvec3().length());
        let ctx = Context {
            positions: &positions,
            triangles: mesh.triangles(),
            used: &used,
            eps_vertex: EPS_VERTEX * diagonal,
            keep,
        };
        let mut blocks: Vec<Block> = (0..points.len().div_ceil(CHUNK)).map(|_| Block::default()).collect();
        // One block of CHUNK points per work item (`b` is the block number).
        par.for_each_chunk_mut(&mut blocks, 1, |b, block| {
            let start = b * CHUNK;
            let end = (start + CHUNK).min(points.len());
            block[0].fill(&ctx, &points[start..end], start);
        });
        let mut out = MeanValueCoords {
            vertex_count: mesh.positions().len(),
            offsets: Vec::with_capacity(points.len() + 1),
            vertices: Vec::with_capacity(total as usize),
            weights: Vec::with_capacity(total as usize),
        };
        out.offsets.push(0);
        for block in blocks {
            if let Some(index) = block.undefined {
                return Err(MvcError::Undefined {
                    index,
                    point: points[index],
                });
            }
            let base = out.vertices.len();
            out.offsets.extend(block.ends.iter().map(|e| base + e));
            out.vertices.extend_from_slice(&block.vertices);
            out.weights.extend_from_slice(&block.weights);
        }
        Ok(out)
    }

    /// Number of points.
    pub fn len(&self) -> usize {
        self.offsets.len() - 1
    }

    /// True when there is no point.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Number of vertices of the mesh the weights were computed on (every
    /// deformed mesh must have as many).
    pub fn vertex_count(&self) -> usize {
        self.vertex_count
    }

    /// Number of stored weights over all points.
    pub fn stored(&self) -> usize {
        self.weights.len()
    }

    /// Vertex numbers (ascending) and weights of point `i`; `None` past the end.
    pub fn weights_of(&self, i: usize) -> Option<(&[u32], &[f32])> {
        let range = *self.offsets.get(i)?..*self.offsets.get(i + 1)?;
        Some((&self.vertices[range.clone()], &self.weights[range]))
    }

    /// CSR offsets: the weights of point `i` are entries `offsets[i]..offsets[i + 1]`.
    pub fn offsets(&self) -> &[usize] {
        &self.offsets
    }

    /// CSR vertex numbers of all points, concatenated.
    pub fn vertices(&self) -> &[u32] {
        &self.vertices
    }

    /// CSR weights of all points, concatenated.
    pub fn weights(&self) -> &[f32] {
        &self.weights
    }

    /// The points moved with the mesh: `out[i] = Σ_j λ_ij p'_j / Σ_j λ_ij`
    /// over the deformed vertex positions `deformed` (in `f64`).
    ///
    /// # Errors
    /// [`MvcError::VertexCount`] when `deformed` has another vertex count than
    /// the mesh of [`MeanValueCoords::new`], [`MvcError::OutputLength`] when
    /// `out` does not hold one entry per point, [`MvcError::NonFiniteVertex`]
    /// for a used vertex that is not finite.
    pub fn apply(&self, deformed: &[Vec3], out: &mut [[f32; 3]]) -> Result<(), MvcError> {
        if deformed.len() != self.vertex_count {
            return Err(MvcError::VertexCount {
                expected: self.vertex_count,
                got: deformed.len(),
            });
        }
        if out.len() != self.len() {
            return Err(MvcError::OutputLength {
                expected: self.len(),
                got: out.len(),
            });
        }
        if let Some(&v) = self.vertices.iter().find(|&&v| !deformed[v as usize].is_finite()) {
            return Err(MvcError::NonFiniteVertex {
                vertex: v as usize,
                position: deformed[v as usize],
            });
        }
        for (i, o) in out.iter_mut().enumerate() {
            let range = self.offsets[i]..self.offsets[i + 1];
            let (mut acc, mut sum) = (DVec3::ZERO, 0.0f64);
            for (&v, &w) in self.vertices[range.clone()].iter().zip(&self.weights[range]) {
                let w = w as f64;
                acc += w * deformed[v as usize].as_dvec3();
                sum += w;
            }
            *o = (acc / sum).as_vec3().to_array();
        }
        Ok(())
    }
}

/// `⌈keep · n⌉`, at least 1 (a hair below the exact product so that
/// `0.1 · 10` keeps 1, not 2, despite `f32` rounding of `keep`).
fn kept_count(keep: f32, n: usize) -> usize {
    if keep >= 1.0 {
        return n;
    }
    (((keep as f64) * n as f64 - 1e-6).ceil() as usize).clamp(1, n.max(1))
}

/// What every point's computation reads.
struct Context<'a> {
    positions: &'a [DVec3],
    triangles: &'a [[u32; 3]],
    used: &'a [u32],
    eps_vertex: f64,
    keep: f32,
}

/// The weights of a run of consecutive points, in CSR form relative to the block.
#[derive(Default)]
struct Block {
    /// End offset of each point's entries within the block.
    ends: Vec<usize>,
    vertices: Vec<u32>,
    weights: Vec<f32>,
    /// The first point (global index) whose weights do not normalise.
    undefined: Option<usize>,
}

impl Block {
    fn fill(&mut self, ctx: &Context, points: &[Vec3], first: usize) {
        let n = ctx.positions.len();
        let mut scratch = Scratch {
            u: vec![DVec3::ZERO; n],
            d: vec![0.0; n],
            w: vec![0.0; n],
            entries: Vec::new(),
        };
        for (k, p) in points.iter().enumerate() {
            if !scratch.point(ctx, p.as_dvec3()) {
                self.undefined = Some(first + k);
                return;
            }
            keep_largest(&mut scratch.entries, ctx.keep);
            for &(v, w) in &scratch.entries {
                self.vertices.push(v);
                self.weights.push(w as f32);
            }
            self.ends.push(self.vertices.len());
        }
    }
}

/// Keeps the `⌈keep · n⌉` largest weights, rescales them to sum to 1 and
/// sorts them by vertex.
fn keep_largest(entries: &mut Vec<(u32, f64)>, keep: f32) {
    let k = kept_count(keep, entries.len());
    if k < entries.len() {
        entries.select_nth_unstable_by(k - 1, |a, b| b.1.total_cmp(&a.1));
        entries.truncate(k);
        entries.sort_unstable_by_key(|e| e.0);
        let sum: f64 = entries.iter().map(|e| e.1).sum();
        entries.iter_mut().for_each(|e| e.1 /= sum);
    }
}

/// Per-thread buffers of one point's computation, sized by the vertex count.
struct Scratch {
    u: Vec<DVec3>,
    d: Vec<f64>,
    w: Vec<f64>,
    /// The point's normalised weights, by ascending vertex.
    entries: Vec<(u32, f64)>,
}

impl Scratch {
    /// JSW05 Fig. 4 for point `x`; fills `entries`. False when the weights do
    /// not normalise.
    fn point(&mut self, ctx: &Context, x: DVec3) -> bool {
        self.entries.clear();
        for &v in ctx.used {
            let dv = ctx.positions[v as usize] - x;
            let d = dv.length();
            if d < ctx.eps_vertex {
                self.entries.push((v, 1.0));
                return true;
            }
            self.u[v as usize] = dv / d;
            self.d[v as usize] = d;
        }
        let (mut total, mut magnitude) = (0.0f64, 0.0f64);
        for tri in ctx.triangles {
            let idx = tri.map(|v| v as usize);
            let u = idx.map(|v| self.u[v]);
            let d = idx.map(|v| self.d[v]);
            let theta: [f64; 3] = std::array::from_fn(|i| {
                let (a, b) = (u[(i + 1) % 3], u[(i + 2) % 3]);
                a.cross(b).length().atan2(a.dot(b))
            });
            let h = 0.5 * (theta[0] + theta[1] + theta[2]);
            if PI - h < EPS_PI {
                // x lies on the triangle: 2D barycentric coordinates,
                // `sin θ_i d_{i−1} d_{i+1}` as the cross product of the
                // unnormalised directions (exactly 0 for a point on the
                // opposite edge).
                let e = idx.map(|v| ctx.positions[v] - x);
                let w: [f64; 3] = std::array::from_fn(|i| e[(i + 1) % 3].cross(e[(i + 2) % 3]).length());
                let sum = w[0] + w[1] + w[2];
                // A closed mesh's triangles have three distinct vertices.
                self.entries
                    .extend((0..3).map(|i| (tri[i], w[i] / sum)).filter(|e| e.1 != 0.0));
                self.entries.sort_unstable_by_key(|e| e.0);
                return sum.is_finite() && sum > 0.0;
            }
            let sin = theta.map(f64::sin);
            let det = u[0].dot(u[1].cross(u[2]));
            let c: [f64; 3] = std::array::from_fn(|i| {
                2.0 * h.sin() * (h - theta[i]).sin() / (sin[(i + 1) % 3] * sin[(i + 2) % 3]) - 1.0
            });
            let s: [f64; 3] = std::array::from_fn(|i| det / (sin[(i + 1) % 3] * sin[(i + 2) % 3]));
            // Non-finite: two directions coincide (x on an edge's line, outside the edge).
            if s.iter().chain(&c).any(|v| !v.is_finite()) || s.iter().any(|v| v.abs() <= EPS_COPLANAR) {
                continue; // x lies outside the triangle in its plane
            }
            for i in 0..3 {
                let (next, prev) = ((i + 1) % 3, (i + 2) % 3);
                let w = (theta[i] - c[next] * theta[prev] - c[prev] * theta[next]) / (d[i] * sin[next] * s[prev]);
                self.w[idx[i]] += w;
                total += w;
                magnitude += w.abs();
            }
        }
        let defined = total.is_finite() && total.abs() > 1e-12 * magnitude;
        for &v in ctx.used {
            let w = std::mem::take(&mut self.w[v as usize]);
            if w != 0.0 && defined {
                self.entries.push((v, w / total));
            }
        }
        defined
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A regular-ish tetrahedron, outward-oriented.
    fn tetra() -> TriMesh {
        let p = vec![
            Vec3::new(0.0, 0.0, 0.0),
            Vec3::new(1.0, 0.0, 0.0),
            Vec3::new(0.0, 1.0, 0.0),
            Vec3::new(0.0, 0.0, 1.0),
        ];
        TriMesh::new(p, vec![[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]]).unwrap()
    }

    fn dense(m: &MeanValueCoords, i: usize) -> Vec<f64> {
        let mut w = vec![0.0; m.vertex_count()];
        let (v, x) = m.weights_of(i).unwrap();
        for (&v, &x) in v.iter().zip(x) {
            w[v as usize] = x as f64;
        }
        w
    }

    /// With four vertices, partition of unity and linear precision fix the
    /// weights: MVC in a tetrahedron are its barycentric coordinates. Inside,
    /// outside (negative weights) and close to a face (1e-3 … 1e-9 of the
    /// edge: the π-case and near-coplanar tolerances) all to 1e-6 (f32 storage).
    #[test]
    fn tetrahedron_gives_barycentric_coordinates() {
        let mesh = tetra();
        let mut pts = vec![
            Vec3::new(0.1, 0.2, 0.3),
            Vec3::new(0.25, 0.25, 0.25),
            Vec3::new(0.7, 0.1, 0.1),
            Vec3::new(-0.5, 0.4, 0.3),
            Vec3::new(1.0, 1.0, 1.0),
        ];
        for e in [1e-3, 1e-5, 1e-7, 1e-9] {
            pts.push(Vec3::new(0.3, 0.2, e));
            pts.push(Vec3::new(0.3, 0.2, -e));
        }
        let m = MeanValueCoords::new(&mesh, &pts, 1.0, &Par::Seq).unwrap();
        for (i, p) in pts.iter().enumerate() {
            let b = [1.0 - p.x - p.y - p.z, p.x, p.y, p.z].map(|v| v as f64);
            let w = dense(&m, i);
            for j in 0..4 {
                assert!(
                    (w[j] - b[j]).abs() < 1e-6,
                    "point {p}: weights {w:?}, barycentric {b:?}"
                );
            }
        }
    }

    #[test]
    fn keep_count_rounds_up_but_not_past_f32_rounding() {
        assert_eq!(kept_count(0.1, 10), 1);
        assert_eq!(kept_count(0.5, 7), 4);
        assert_eq!(kept_count(0.01, 7), 1);
        assert_eq!(kept_count(1.0, 7), 7);
    }

    #[test]
    fn bad_keep_is_refused() {
        for keep in [0.0, -0.5, 1.5, f32::NAN] {
            let e = MeanValueCoords::new(&tetra(), &[Vec3::splat(0.1)], keep, &Par::Seq).unwrap_err();
            assert!(matches!(e, MvcError::Keep(_)), "{e}");
        }
    }
}
