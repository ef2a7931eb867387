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
//! Cost: `O(triangles)` per point, with a bounding-box reject; voxelising a
//! grid uses rows of sorted crossings instead (see [`super::voxelize`]).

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
        let tris = (0..mesh.triangles().len()).map(|t| mesh.corners_f64(t)).collect();
        let tol = SURFACE_TOLERANCE * bounds.size().as_dvec3().length();
        Ok(Self {
            mesh,
            tris,
            bounds,
            tol,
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
        let mut omega = 0.0;
        for t in &self.tris {
            let (a, b, c) = (t[0] - p, t[1] - p, t[2] - p);
            let min = a.min(b).min(c);
            let max = a.max(b).max(c);
            if min.cmple(DVec3::splat(tol)).all()
                && max.cmpge(DVec3::splat(-tol)).all()
                && closest_on_triangle(DVec3::ZERO, a, b, c).length_squared() <= tol * tol
            {
                return Location::OnSurface;
            }
            omega += solid_angle(a, b, c);
        }
        if (omega / (4.0 * std::f64::consts::PI)).abs() >= 0.5 {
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
