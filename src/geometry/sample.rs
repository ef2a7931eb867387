//! Deterministic sampling of solids: regular interior points (fluid blocks,
//! control particles) and spaced surface points with normals (boundary
//! particles in the manner of Akinci et al. 2012).
//!
//! ## Interior
//! [`sample_interior`] returns the cell centres of the grid of `spacing` that
//! [`Grid::covering`] lays over the shape's bounds and that lie inside the
//! shape (via [`Shape::voxelize`]): a cubic lattice of `spacing`, centred on
//! the bounds, so a box whose sides are whole multiples of `spacing` holds
//! exactly `(a/h)(b/h)(c/h)` points. Order: x fastest, then y, then z.
//!
//! ## Surface
//! [`sample_surface`] thins a dense set of candidates on the surface (at most
//! `spacing/4` apart) greedily, in a fixed order: a candidate is kept when no
//! kept sample lies closer than `spacing`. So
//! * no two samples are closer than `spacing`;
//! * every surface point lies within `spacing` of a candidate that was
//!   rejected for a sample within `spacing`, i.e. within `1.15·spacing` of a
//!   sample (a mesh's candidate lattice has sub-triangles with edges of at
//!   most `spacing/4`, so its covering radius is below `0.15·spacing`; the
//!   sphere's Fibonacci candidates are as dense, measured in the tests);
//! * the density lies between random-sequential packing (≈ 0.7/h²) and the
//!   hexagonal one (≈ 1.15/h²).
//!
//! Candidates of a mesh are its vertices first (so corners are kept), then a
//! barycentric lattice on every triangle fine enough for the `spacing/4`
//! bound; a sample's normal is its triangle's (a vertex's: the area-weighted
//! vertex normal). A sphere's candidates are a Fibonacci lattice with radial
//! normals. Any mesh can be sampled, open or closed.

use super::grid::{Grid, GridError};
use super::mesh::{MeshDefect, TriMesh};
use super::shape::Shape;
use crate::par::Par;
use glam::{DVec3, Vec3};
use std::collections::HashMap;
use std::hash::{BuildHasherDefault, Hasher};
use thiserror::Error;

/// The most samples one call produces (estimate from area or volume).
pub const MAX_SAMPLES: f64 = (1u64 << 31) as f64;

/// Why a shape cannot be sampled.
#[derive(Clone, Debug, Error, PartialEq)]
pub enum SampleError {
    #[error("sample spacing {0} must be positive and finite")]
    Spacing(f32),
    #[error("about {0:.3e} samples at this spacing, more than 2^31; use a coarser spacing")]
    TooMany(f64),
    #[error("sphere with centre {centre:?} and radius {radius}: both must be finite, the radius not negative")]
    Sphere { centre: Vec3, radius: f32 },
    #[error(transparent)]
    Grid(#[from] GridError),
    #[error(transparent)]
    Mesh(#[from] MeshDefect),
}

/// Surface samples and their unit outward normals (same length).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct SurfaceSamples {
    pub points: Vec<Vec3>,
    pub normals: Vec<Vec3>,
}

/// Regular interior points of `shape` at `spacing` (see the module docs).
///
/// # Errors
/// [`SampleError`] for a bad spacing or a grid too large.
pub fn sample_interior(shape: &Shape, spacing: f32, par: &Par) -> Result<Vec<Vec3>, SampleError> {
    check_spacing(spacing)?;
    let grid = Grid::covering(shape.bounds(), spacing, 0)?;
    let mask = shape.voxelize(&grid, par);
    Ok(mask
        .iter()
        .enumerate()
        .filter(|m| *m.1)
        .map(|(i, _)| grid.centre_of(i))
        .collect())
}

/// Spaced surface points of `shape` with normals (see the module docs).
///
/// # Errors
/// [`SampleError`] for a bad spacing or too many samples.
pub fn sample_surface(shape: &Shape, spacing: f32) -> Result<SurfaceSamples, SampleError> {
    check_spacing(spacing)?;
    match shape {
        Shape::Sphere { centre, radius } => Ok(sample_sphere(*centre, *radius, spacing)?),
        _ => sample_mesh_surface(&shape.surface_mesh().unwrap_or_default(), spacing),
    }
}

/// Spaced surface points of any mesh with normals (see the module docs).
///
/// # Errors
/// [`SampleError`] for a bad spacing, a non-finite vertex or too many samples.
pub fn sample_mesh_surface(mesh: &TriMesh, spacing: f32) -> Result<SurfaceSamples, SampleError> {
    check_spacing(spacing)?;
    if let Some(v) = mesh
        .triangles()
        .iter()
        .flatten()
        .find(|&&i| !mesh.positions()[i as usize].is_finite())
    {
        return Err(MeshDefect::NonFinite { vertex: *v as usize }.into());
    }
    let h = spacing as f64;
    let candidate = h / 4.0;
    let mut estimate = 0.0;
    for t in 0..mesh.triangles().len() {
        let [a, b, c] = mesh.corners_f64(t);
        let n = ((b - a).length().max((c - b).length()).max((a - c).length()) / candidate)
            .ceil()
            .max(1.0);
        estimate += (n + 1.0) * (n + 2.0) / 2.0;
    }
    if estimate > 16.0 * MAX_SAMPLES {
        return Err(SampleError::TooMany(estimate / 16.0));
    }
    let mut thin = Thinning::new(h);
    let normals = mesh.vertex_normals();
    for (v, p) in mesh.positions().iter().enumerate() {
        if normals[v] != Vec3::ZERO {
            thin.offer(p.as_dvec3(), normals[v]);
        }
    }
    for t in 0..mesh.triangles().len() {
        if mesh.is_degenerate(t) {
            continue; // covered by its neighbours' edges and its vertices
        }
        let [a, b, c] = mesh.corners_f64(t);
        let normal = mesh.face_normal(t);
        let n = subdivisions([a, b, c], candidate);
        for i in 0..=n {
            for j in 0..=n - i {
                let p = a + (b - a) * (i as f64 / n as f64) + (c - a) * (j as f64 / n as f64);
                thin.offer(p, normal);
            }
        }
    }
    Ok(thin.out)
}

/// Subdivisions of a triangle's barycentric lattice so that its sub-triangles'
/// longest edge is at most `candidate`.
fn subdivisions([a, b, c]: [DVec3; 3], candidate: f64) -> usize {
    let longest = (b - a).length().max((c - b).length()).max((a - c).length());
    ((longest / candidate).ceil() as usize).max(1)
}

fn sample_sphere(centre: Vec3, radius: f32, spacing: f32) -> Result<SurfaceSamples, SampleError> {
    if !(centre.is_finite() && radius.is_finite() && radius >= 0.0) {
        return Err(SampleError::Sphere { centre, radius });
    }
    let (r, h) = (radius as f64, spacing as f64);
    let area = 4.0 * std::f64::consts::PI * r * r;
    // Candidate spacing h/4: 16 per h², with a Fibonacci lattice's ~1.07 area per point.
    let n = (16.0 * area / (h * h)).ceil().max(1.0);
    if n > 16.0 * MAX_SAMPLES {
        return Err(SampleError::TooMany(n / 16.0));
    }
    let n = n as usize;
    let golden = std::f64::consts::PI * (3.0 - 5f64.sqrt());
    let mut thin = Thinning::new(h);
    for i in 0..n {
        let z = 1.0 - (2 * i + 1) as f64 / n as f64;
        let s = (1.0 - z * z).max(0.0).sqrt();
        let phi = golden * i as f64;
        let d = DVec3::new(s * phi.cos(), s * phi.sin(), z);
        thin.offer(centre.as_dvec3() + r * d, d.as_vec3());
    }
    Ok(thin.out)
}

fn check_spacing(spacing: f32) -> Result<(), SampleError> {
    if spacing > 0.0 && spacing.is_finite() {
        Ok(())
    } else {
        Err(SampleError::Spacing(spacing))
    }
}

/// A multiply-rotate hasher for small integer keys (cell coordinates):
/// the default SipHash costs more than the distance tests it guards.
#[derive(Default)]
struct CellHasher(u64);

impl Hasher for CellHasher {
    fn finish(&self) -> u64 {
        self.0
    }

    fn write(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.write_u64(b as u64);
        }
    }

    fn write_u64(&mut self, v: u64) {
        self.0 = (self.0.rotate_left(5) ^ v).wrapping_mul(0x517c_c1b7_2722_0a95);
    }

    fn write_i64(&mut self, v: i64) {
        self.write_u64(v as u64);
    }
}

/// Greedy thinning: keeps a point when no kept point is closer than `r`.
struct Thinning {
    r: f64,
    cells: HashMap<[i64; 3], Vec<u32>, BuildHasherDefault<CellHasher>>,
    out: SurfaceSamples,
}

impl Thinning {
    fn new(r: f64) -> Self {
        Self {
            r,
            cells: HashMap::default(),
            out: SurfaceSamples::default(),
        }
    }

    fn offer(&mut self, p: DVec3, normal: Vec3) {
        let c = (p / self.r).floor().as_i64vec3().to_array();
        let r2 = self.r * self.r;
        // The point's own cell first: most rejections are found there.
        for k in [
            13, 0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 14, 15, 16, 17, 18, 19, 20, 21, 22, 23, 24, 25, 26,
        ] {
            let d = [k % 3 - 1, (k / 3) % 3 - 1, k / 9 - 1];
            let key = [0, 1, 2].map(|a| c[a].saturating_add(d[a]));
            if let Some(list) = self.cells.get(&key) {
                if list
                    .iter()
                    .any(|&k| self.out.points[k as usize].as_dvec3().distance_squared(p) < r2)
                {
                    return;
                }
            }
        }
        self.cells.entry(c).or_default().push(self.out.points.len() as u32);
        self.out.points.push(p.as_vec3());
        self.out.normals.push(normal);
    }
}
