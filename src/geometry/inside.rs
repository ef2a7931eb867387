//! [`ClosedMesh`]: a mesh checked to be closed once, then asked whether
//! points lie inside it.
//!
//! The test is the **generalised winding number** (Jacobson et al. 2013):
//! the solid angles of all triangles seen from the point, summed and divided
//! by 4π (each by the formula of Van Oosterom & Strackee 1983). For a closed,
//! consistently oriented mesh it is an integer away from the surface (±1
//! inside, 0 outside, larger where components overlap), so no ray is cast
//! and nothing depends on hitting an edge or vertex. A point is inside when
//! `|w| ≥ ½`, which works for either global orientation and treats
//! overlapping components as their union.
//!
//! **On the surface**: a point within [`ClosedMesh::tolerance`] (1e-6 of the
//! bounding-box diagonal) of any triangle is [`Location::OnSurface`], decided
//! by a point–triangle distance before the winding number is trusted.
//! [`ClosedMesh::contains`] counts such points as inside (the solid is a
//! closed set), for faces, edges and vertices alike.
//!
//! ## Fast path
//! The triangles are binned once over three 2-D grids, across x, y and z
//! (by their projected bounds widened by the tolerance). A query looks only
//! at its bins: the on-surface test needs no other triangle (any triangle
//! within the tolerance is binned there), and the winding number of a
//! closed mesh equals the signed count of crossings of the ray from the
//! point towards +x, all of which lie in the bin. When that ray passes
//! within the tolerance of a triangle's edge or vertex (seen along x), the
//! ray along +y decides, then +z, and only when all three graze an edge the
//! full generalised winding number over all triangles, so no answer
//! depends on a ray hitting an edge. Cost: the triangles of one bin
//! (about √n for n triangles) per point; voxelising a grid uses rows of
//! sorted crossings (see [`super::voxelize`]).

use super::mesh::{Aabb, MeshDefect, TriMesh};
use glam::{DVec3, Vec3};

/// Relative tolerance of the on-surface test (times the bounding-box diagonal).
pub const SURFACE_TOLERANCE: f64 = 1e-6;

/// Where a point lies with respect to a closed mesh.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Location {
    Inside,
    Outside,
    /// Within the tolerance of the surface.
    OnSurface,
}

/// A mesh known to be closed (see [`TriMesh::check`]), prepared for inside
/// tests and voxelisation.
#[derive(Clone, Debug)]
pub struct ClosedMesh {
    mesh: TriMesh,
    tris: Vec<[DVec3; 3]>,
    bounds: Aabb,
    tol: f64,
    /// Bins for rays along x, y and z.
    bins: [Bins; 3],
}

/// The two axes after `axis`, cyclically: the projection plane of rays
/// along `axis`, ordered so that `n[axis]` is the projected signed area.
#[inline]
fn plane(axis: usize, p: DVec3) -> (f64, f64) {
    (p[(axis + 1) % 3], p[(axis + 2) % 3])
}

/// Triangles binned over a 2-D grid in the plane across one axis (CSR).
#[derive(Clone, Debug)]
struct Bins {
    origin: (f64, f64),
    size: (f64, f64),
    dims: (usize, usize),
    start: Vec<usize>,
    ids: Vec<u32>,
}

impl Bins {
    fn new(tris: &[[DVec3; 3]], bounds: Aabb, tol: f64, axis: usize) -> Self {
        let n = ((tris.len() as f64 / 2.0).sqrt().ceil() as usize).clamp(1, 256);
        let (lo, hi) = (bounds.min.as_dvec3() - tol, bounds.max.as_dvec3() + tol);
        let (lo, hi) = (plane(axis, lo), plane(axis, hi));
        let origin = lo;
        let size = ((hi.0 - lo.0) / n as f64, (hi.1 - lo.1) / n as f64);
        let mut bins = Bins {
            origin,
            size,
            dims: (n, n),
            start: vec![0; n * n + 1],
            ids: Vec::new(),
        };
        let ranges: Vec<_> = tris
            .iter()
            .map(|t| {
                let (a, b) = (t[0].min(t[1]).min(t[2]) - tol, t[0].max(t[1]).max(t[2]) + tol);
                let (a, b) = (plane(axis, a), plane(axis, b));
                let (j0, k0) = bins.cell(a.0, a.1);
                let (j1, k1) = bins.cell(b.0, b.1);
                (j0..=j1, k0..=k1)
            })
            .collect();
        for (jr, kr) in &ranges {
            for k in kr.clone() {
                for j in jr.clone() {
                    bins.start[j + n * k + 1] += 1;
                }
            }
        }
        for c in 0..n * n {
            bins.start[c + 1] += bins.start[c];
        }
        let mut fill = bins.start.clone();
        bins.ids = vec![0; bins.start[n * n]];
        for (t, (jr, kr)) in ranges.iter().enumerate() {
            for k in kr.clone() {
                for j in jr.clone() {
                    bins.ids[fill[j + n * k]] = t as u32;
                    fill[j + n * k] += 1;
                }
            }
        }
        bins
    }

    /// Bin of a y–z point, clamped to the grid.
    fn cell(&self, y: f64, z: f64) -> (usize, usize) {
        let c = |v: f64, o: f64, s: f64, n: usize| {
            let f = if s > 0.0 { ((v - o) / s).floor() } else { 0.0 };
            f.clamp(0.0, (n - 1) as f64) as usize
        };
        (
            c(y, self.origin.0, self.size.0, self.dims.0),
            c(z, self.origin.1, self.size.1, self.dims.1),
        )
    }

    fn triangles(&self, y: f64, z: f64) -> &[u32] {
        let (j, k) = self.cell(y, z);
        let c = j + self.dims.0 * k;
        &self.ids[self.start[c]..self.start[c + 1]]
    }
}

impl ClosedMesh {
    /// Checks that `mesh` is closed and prepares it.
    ///
    /// # Errors
    /// The first [`MeshDefect`] when the mesh is not closed: an open mesh has
    /// no inside.
    pub fn new(mesh: TriMesh) -> Result<Self, MeshDefect> {
        mesh.validate_closed()?;
        let bounds = mesh.bounding_box().ok_or(MeshDefect::Empty)?;
        let tris: Vec<[DVec3; 3]> = (0..mesh.triangles().len()).map(|t| mesh.corners_f64(t)).collect();
        let tol = SURFACE_TOLERANCE * bounds.size().as_dvec3().length();
        let bins = [0, 1, 2].map(|axis| Bins::new(&tris, bounds, tol, axis));
        Ok(Self {
            mesh,
            tris,
            bounds,
            tol,
            bins,
        })
    }

    /// The mesh.
    pub fn mesh(&self) -> &TriMesh {
        &self.mesh
    }

    /// Bounding box of the mesh.
    pub fn bounds(&self) -> Aabb {
        self.bounds
    }

    /// Distance within which a point counts as on the surface.
    pub fn tolerance(&self) -> f64 {
        self.tol
    }

    /// Enclosed volume (absolute signed volume).
    pub fn volume(&self) -> f64 {
        self.mesh.signed_volume().abs()
    }

    pub(crate) fn triangles_f64(&self) -> &[[DVec3; 3]] {
        &self.tris
    }

    /// Generalised winding number at `p` (not meaningful on the surface).
    pub fn winding_number(&self, p: Vec3) -> f64 {
        self.winding_number_f64(p.as_dvec3())
    }

    fn winding_number_f64(&self, p: DVec3) -> f64 {
        let mut omega = 0.0;
        for t in &self.tris {
            omega += solid_angle(t[0] - p, t[1] - p, t[2] - p);
        }
        omega / (4.0 * std::f64::consts::PI)
    }

    /// Inside, outside or on the surface (see the module docs).
    pub fn locate(&self, p: Vec3) -> Location {
        self.locate_f64(p.as_dvec3())
    }

    pub(crate) fn locate_f64(&self, p: DVec3) -> Location {
        let tol = self.tol;
        let (lo, hi) = (self.bounds.min.as_dvec3() - tol, self.bounds.max.as_dvec3() + tol);
        if !(p.cmpge(lo).all() && p.cmple(hi).all()) {
            return Location::Outside;
        }
        let near = self.bins[0].triangles(p.y, p.z);
        for &t in near {
            let [a, b, c] = self.tris[t as usize].map(|v| v - p);
            let (min, max) = (a.min(b).min(c), a.max(b).max(c));
            if min.cmple(DVec3::splat(tol)).all()
                && max.cmpge(DVec3::splat(-tol)).all()
                && closest_on_triangle(DVec3::ZERO, a, b, c).length_squared() <= tol * tol
            {
                return Location::OnSurface;
            }
        }
        let ray = |axis: usize| {
            let (u, v) = plane(axis, p);
            ray_crossings(&self.tris, self.bins[axis].triangles(u, v), p, tol, axis)
        };
        let winding = match ray(0).or_else(|| ray(1)).or_else(|| ray(2)) {
            Some(w) => w as f64,
            None => self.winding_number_f64(p),
        };
        if winding.abs() >= 0.5 {
            Location::Inside
        } else {
            Location::Outside
        }
    }

    /// True when `p` is inside or on the surface.
    pub fn contains(&self, p: Vec3) -> bool {
        self.locate(p) != Location::Outside
    }

    pub(crate) fn contains_f64(&self, p: DVec3) -> bool {
        self.locate_f64(p) != Location::Outside
    }
}

/// Signed number of crossings of the ray from `p` towards +`axis` with the
/// triangles `ids` (entering +1, leaving −1): the winding number of a closed
/// mesh at `p`. `None` when the ray passes within `tol` of a triangle's edge
/// or vertex seen along the axis, where the count is not trusted.
pub(crate) fn ray_crossings(tris: &[[DVec3; 3]], ids: &[u32], p: DVec3, tol: f64, axis: usize) -> Option<i32> {
    let r = plane(axis, p);
    let mut w = 0;
    for &t in ids {
        let [a, b, c] = tris[t as usize];
        let q = [plane(axis, a), plane(axis, b), plane(axis, c)];
        if (0..3).any(|e| segment_distance2(r, q[e], q[(e + 1) % 3]) <= tol * tol) {
            return None;
        }
        let n = (b - a).cross(c - a);
        let (u, v) = ((axis + 1) % 3, (axis + 2) % 3);
        if n[axis] == 0.0 {
            continue;
        }
        let s = n[axis].signum();
        if (0..3).all(|e| edge(q[e], q[(e + 1) % 3], r) * s > 0.0) {
            let x = a[axis] - (n[u] * (r.0 - a[u]) + n[v] * (r.1 - a[v])) / n[axis];
            if x > p[axis] {
                w += if n[axis] > 0.0 { -1 } else { 1 };
            }
        }
    }
    Some(w)
}

/// Which side of the directed line `p → q` the point `r` lies on (twice the
/// signed area of `p, q, r`).
#[inline]
pub(crate) fn edge(p: (f64, f64), q: (f64, f64), r: (f64, f64)) -> f64 {
    (q.0 - p.0) * (r.1 - p.1) - (q.1 - p.1) * (r.0 - p.0)
}

/// Squared distance from `r` to the segment `p–q` in the plane.
#[inline]
pub(crate) fn segment_distance2(r: (f64, f64), p: (f64, f64), q: (f64, f64)) -> f64 {
    let (dx, dy) = (q.0 - p.0, q.1 - p.1);
    let (rx, ry) = (r.0 - p.0, r.1 - p.1);
    let len2 = dx * dx + dy * dy;
    let t = if len2 > 0.0 {
        ((rx * dx + ry * dy) / len2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    let (ex, ey) = (rx - t * dx, ry - t * dy);
    ex * ex + ey * ey
}

/// Signed solid angle of the triangle `(a, b, c)` seen from the origin.
#[inline]
fn solid_angle(a: DVec3, b: DVec3, c: DVec3) -> f64 {
    let (la, lb, lc) = (a.length(), b.length(), c.length());
    let det = a.dot(b.cross(c));
    let den = la * lb * lc + a.dot(b) * lc + b.dot(c) * la + c.dot(a) * lb;
    2.0 * det.atan2(den)
}

/// Closest point to `p` on triangle `(a, b, c)` (Ericson, Real-Time
/// Collision Detection, §5.1.5).
pub(crate) fn closest_on_triangle(p: DVec3, a: DVec3, b: DVec3, c: DVec3) -> DVec3 {
    let (ab, ac, ap) = (b - a, c - a, p - a);
    let (d1, d2) = (ab.dot(ap), ac.dot(ap));
    if d1 <= 0.0 && d2 <= 0.0 {
        return a;
    }
    let bp = p - b;
    let (d3, d4) = (ab.dot(bp), ac.dot(bp));
    if d3 >= 0.0 && d4 <= d3 {
        return b;
    }
    let vc = d1 * d4 - d3 * d2;
    if vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0 {
        return a + ab * (d1 / (d1 - d3));
    }
    let cp = p - c;
    let (d5, d6) = (ab.dot(cp), ac.dot(cp));
    if d6 >= 0.0 && d5 <= d6 {
        return c;
    }
    let vb = d5 * d2 - d1 * d6;
    if vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0 {
        return a + ac * (d2 / (d2 - d6));
    }
    let va = d3 * d6 - d5 * d4;
    if va <= 0.0 && (d4 - d3) >= 0.0 && (d5 - d6) >= 0.0 {
        return b + (c - b) * ((d4 - d3) / ((d4 - d3) + (d5 - d6)));
    }
    let denom = 1.0 / (va + vb + vc);
    a + ab * (vb * denom) + ac * (vc * denom)
}
