//! Boundary particles and fluid sampled from closed triangle meshes.
//!
//! * [`Boundary::add_mesh`] samples a mesh's surface for Akinci et al. 2012
//!   boundary particles: the spaced surface samples of
//!   [`sample_mesh_surface`] (the mesh's vertices first, then a barycentric
//!   lattice per triangle at a quarter of the spacing, thinned greedily so that
//!   no two samples are closer than `spacing`: shared edges and vertices are
//!   not covered twice, and every surface point lies within 1.15 `spacing` of
//!   a sample). The particles get Akinci's volumes `V_b = 1/Σ_k W_bk` (eq. 4)
//!   like every [`Boundary::add_points`] surface. With `layers > 1` the wall
//!   is sampled on further shells, each one spacing deeper into the solid
//!   (vertices moved so that every face moves by one spacing; a box's corners
//!   move diagonally), each shell sampled the same way. One layer is Akinci's
//!   wall; it over-densifies fluid that starts one spacing from it (the sum
//!   `Σ_k W_bk` sees one sheet where the fluid continued would fill a half
//!   space: measured 15 % on a flat wall at h = 2 spacings, which a DFSPH
//!   start turns into a shock that throws particles through the sheet), so
//!   tanks take `⌈h/spacing⌉` layers.
//! * [`MeshWall`] says on which side the fluid is. A mesh is counter-clockwise
//!   seen from outside (see [`TriMesh`]), so its normals point out of the
//!   solid. An [`MeshWall::Obstacle`] keeps the fluid outside: the particles
//!   take the mesh's outward normals. A [`MeshWall::Container`] holds the fluid
//!   inside (a tank): the normals are flipped to point inwards, into the fluid.
//!   Either way the stored normals point from the wall into the fluid, as
//!   [`Boundary::add_tank`]'s do. (Akinci's pressure coupling does not read
//!   the normals; they are kept for wall models that do.)
//! * [`mesh_lattice`] fills a closed mesh with fluid: the cubic lattice of
//!   [`sample_interior`] at the particle spacing (cell centres of a grid
//!   centred on the mesh's bounds, kept when inside). Fluid for a container
//!   sampled from the container's own mesh would start half a spacing from
//!   its wall particles; give the container a mesh half a spacing larger
//!   than the fluid's (as [`Boundary::add_tank`] puts its first layer half a
//!   spacing outside the box).
//!
//! The mesh must be closed (every edge shared by two oppositely oriented
//! triangles, no degenerate triangle, finite coordinates), since the side the
//! fluid is on is not defined otherwise; an open or degenerate mesh is
//! refused with the first defect and the repair to try ([`TriMesh::repair`]
//! welds vertices and drops degenerate triangles; a hole must be closed in the
//! mesh itself).
//!
//! ```
//! use detailflow::geometry::TriMesh;
//! use detailflow::sph::{Boundary, MeshWall};
//! use glam::Vec3;
//!
//! let mut walls = Boundary::new();
//! let tank = TriMesh::cuboid(Vec3::ZERO, Vec3::splat(0.4));
//! let n = walls.add_mesh(&tank, 0.05, MeshWall::Container, 1).unwrap();
//! assert_eq!(n, walls.len());
//! // the container's normals point inwards: up on its floor (away from its edges)
//! let on_floor = |p: [f32; 3]| p[1] == 0.0 && [p[0], p[2]].iter().all(|&v| v > 0.01 && v < 0.39);
//! let floor: Vec<usize> = (0..n).filter(|&b| on_floor(walls.position(b))).collect();
//! assert!(floor.len() > 40 && floor.iter().all(|&b| walls.normal(b)[1] > 0.5));
//! ```

use super::boundary::Boundary;
use crate::geometry::{
    read_mesh, sample_interior, sample_mesh_surface, ClosedMesh, MeshDefect, MeshError, SampleError, Shape, TriMesh,
};
use crate::par::Par;
use glam::{Mat3, Vec3};
use std::path::Path;
use std::sync::Arc;
use thiserror::Error;

/// On which side of a closed mesh the fluid is.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum MeshWall {
    /// A solid the fluid flows around: fluid outside, normals point out of the mesh.
    Obstacle,
    /// A tank the fluid fills: fluid inside, normals point into the mesh.
    Container,
}

/// Why a mesh cannot become boundary particles or fluid.
#[derive(Debug, Error)]
pub enum MeshSampleError {
    #[error(
        "{what}: the mesh is not a closed solid: {defect}; an SPH wall or fluid body needs a closed mesh (weld \
         vertices and drop degenerate triangles with TriMesh::repair, close any hole in the mesh itself)"
    )]
    NotClosed { what: String, defect: MeshDefect },
    #[error(
        "{what}: a mesh wall needs at least one layer of particles (usually 2: the support radius over the spacing)"
    )]
    Layers { what: String },
    #[error("{what}: {source}")]
    Sample { what: String, source: SampleError },
    #[error(transparent)]
    File(#[from] MeshError),
}

fn closed(mesh: &TriMesh, what: &str) -> Result<ClosedMesh, MeshSampleError> {
    ClosedMesh::new(mesh.clone()).map_err(|defect| MeshSampleError::NotClosed {
        what: what.to_string(),
        defect,
    })
}

impl Boundary {
    /// Boundary particles on the surface of the closed `mesh`, about `spacing`
    /// apart, in `layers` shells one `spacing` apart on the solid's side (see
    /// the module docs); returns how many were added. `spacing` is usually the
    /// fluid's particle spacing and `layers` `⌈h/spacing⌉` (2 for a support
    /// radius of two spacings).
    ///
    /// # Errors
    /// [`MeshSampleError::NotClosed`] for an open, non-manifold, inconsistently
    /// oriented or degenerate mesh; [`MeshSampleError::Sample`] for a bad
    /// spacing or too many samples; [`MeshSampleError::Layers`] for 0 layers.
    /// Nothing is added then.
    pub fn add_mesh(
        &mut self,
        mesh: &TriMesh,
        spacing: f32,
        side: MeshWall,
        layers: usize,
    ) -> Result<usize, MeshSampleError> {
        self.add_mesh_named(mesh, spacing, side, layers, "boundary mesh")
    }

    /// [`Boundary::add_mesh`] for a mesh file (OBJ, STL or PLY by extension);
    /// errors name the file.
    ///
    /// # Errors
    /// The reader's error (file and line), or those of [`Boundary::add_mesh`].
    pub fn add_mesh_file(
        &mut self,
        path: impl AsRef<Path>,
        spacing: f32,
        side: MeshWall,
        layers: usize,
    ) -> Result<usize, MeshSampleError> {
        let path = path.as_ref();
        let mesh = read_mesh(path)?;
        self.add_mesh_named(&mesh, spacing, side, layers, &path.display().to_string())
    }

    fn add_mesh_named(
        &mut self,
        mesh: &TriMesh,
        spacing: f32,
        side: MeshWall,
        layers: usize,
        what: &str,
    ) -> Result<usize, MeshSampleError> {
        if layers == 0 {
            return Err(MeshSampleError::Layers { what: what.to_string() });
        }
        closed(mesh, what)?;
        let oriented = match side {
            MeshWall::Obstacle => mesh.clone(),
            MeshWall::Container => mesh.flipped(),
        };
        let shift = offset_directions(&oriented);
        let (mut points, mut normals) = (Vec::new(), Vec::new());
        for layer in 0..layers {
            let (pos, tris) = oriented.clone().into_parts();
            let d = layer as f32 * spacing;
            let pos = pos.iter().zip(&shift).map(|(&p, &s)| p - d * s).collect();
            let shell = TriMesh::new(pos, tris).expect("same triangles, same vertex count");
            let s = sample_mesh_surface(&shell, spacing).map_err(|source| MeshSampleError::Sample {
                what: what.to_string(),
                source,
            })?;
            points.extend(s.points.iter().map(|p| p.to_array()));
            normals.extend(s.normals.iter().map(|n| n.to_array()));
        }
        self.add_points(&points, &normals);
        Ok(points.len())
    }
}

/// Per vertex, the shift that moves every adjacent face by one unit along its
/// normal: with three or more well-spread distinct face normals `n_f` the
/// least-squares solution of `δ · n_f = 1` (a box corner: `(1, 1, 1)`), else
/// the mean distinct normal `n` over the smallest `n · n_f` (a smooth surface:
/// about `n`; a box edge: `(1, 1, 0)`), capped at a 5 × shift for spikes.
fn offset_directions(mesh: &TriMesh) -> Vec<Vec3> {
    let mut distinct: Vec<Vec<Vec3>> = vec![Vec::new(); mesh.positions().len()];
    for (t, tri) in mesh.triangles().iter().enumerate() {
        let nf = mesh.face_normal(t);
        for &v in tri {
            let list = &mut distinct[v as usize];
            if !list.iter().any(|n| n.dot(nf) > 1.0 - 1e-4) {
                list.push(nf);
            }
        }
    }
    distinct
        .iter()
        .map(|fs| {
            let n = fs.iter().copied().sum::<Vec3>().normalize_or_zero();
            if fs.len() >= 3 {
                let m = fs
                    .iter()
                    .fold(Mat3::ZERO, |m, &f| m + Mat3::from_cols(f * f.x, f * f.y, f * f.z));
                let tr = m.x_axis.x + m.y_axis.y + m.z_axis.z;
                if m.determinant() > 0.1 * (tr / 3.0).powi(3) {
                    return m.inverse() * fs.iter().copied().sum::<Vec3>();
                }
            }
            let least = fs.iter().map(|f| n.dot(*f)).fold(1.0f32, f32::min);
            n / least.max(0.2)
        })
        .collect()
}

/// Fluid particle positions filling the closed `mesh` on a cubic lattice of
/// `spacing` (see the module docs): about `volume / spacing³` of them.
///
/// # Errors
/// [`MeshSampleError::NotClosed`] for a mesh that is not a closed solid,
/// [`MeshSampleError::Sample`] for a bad spacing or a lattice too large.
pub fn mesh_lattice(mesh: &TriMesh, spacing: f32, par: &Par) -> Result<Vec<[f32; 3]>, MeshSampleError> {
    let what = "fluid mesh";
    let shape = Shape::Mesh(Arc::new(closed(mesh, what)?));
    let pts = sample_interior(&shape, spacing, par).map_err(|source| MeshSampleError::Sample {
        what: what.to_string(),
        source,
    })?;
    Ok(pts.iter().map(|p| p.to_array()).collect())
}
