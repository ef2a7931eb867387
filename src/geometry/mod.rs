//! Geometry shared by the free-surface LBM, the SPH solver and the control
//! layer: triangle meshes and their validation, mesh files, inside tests,
//! voxelisation, sampling and iso-surfaces.
//!
//! | file | what |
//! |---|---|
//! | `mesh.rs` | [`TriMesh`] (positions + index triples), [`Aabb`], area, signed volume, [`TriMesh::check`] for closedness |
//! | `repair.rs` | [`TriMesh::repair`]: weld, drop degenerate/duplicate triangles, compact; every change counted |
//! | `primitives.rs` | [`TriMesh::cuboid`], [`TriMesh::icosphere`] |
//! | `obj.rs`, `stl.rs`, `ply.rs` | readers and writers; [`read_mesh`] picks one by extension |
//! | `error.rs` | [`MeshError`]: file, line or byte offset, and what to change |
//! | `inside.rs` | [`ClosedMesh`]: refuses open meshes; inside / outside / on the surface |
//! | `grid.rs` | [`Grid`]: origin, spacing, `nx × ny × nz`, index `i + nx·(j + ny·k)` |
//! | `voxelize.rs` | [`voxelize_mesh`]: per-row sorted crossings, robust fallback, threads via [`Par`](crate::par::Par) |
//! | `shape.rs` | [`Shape`]: box, sphere or closed mesh, one inside rule |
//! | `sample.rs` | [`sample_interior`] (lattice) and [`sample_surface`] (spaced points with normals) |
//! | `marching_cubes.rs` | [`marching_cubes`]: iso-surface of a grid field, closed by construction; Taubin smoothing |
//!
//! Conventions: triangles are counter-clockwise seen from outside; a point on
//! the boundary of a solid is inside; every function that takes input from
//! outside returns an error instead of panicking; parallel work takes the
//! caller's `Par`.
//!
//! ```
//! use detailflow::geometry::{marching_cubes, sample_interior, ClosedMesh, Grid, IsoOptions, Shape, TriMesh};
//! use detailflow::par::Par;
//! use glam::Vec3;
//! use std::sync::Arc;
//!
//! // A closed mesh as a scene shape: voxelise it and fill it with particles.
//! let ball = ClosedMesh::new(TriMesh::icosphere(Vec3::ZERO, 1.0, 3)).unwrap();
//! let shape = Shape::Mesh(Arc::new(ball));
//! let grid = Grid::covering(shape.bounds(), 0.1, 1).unwrap();
//! let inside = shape.voxelize(&grid, &Par::Seq);
//! let particles = sample_interior(&shape, 0.1, &Par::Seq).unwrap();
//! assert!(particles.len() > 3800 && particles.len() < 4300); // 4/3 π / 0.1³ ≈ 4189
//!
//! // Back to a surface: the mask as a 0/1 field, iso-surface at ½.
//! let fill: Vec<f32> = inside.iter().map(|&b| b as u8 as f32).collect();
//! let surface = marching_cubes(&fill, &grid, &IsoOptions { level: 0.5, smoothing: 3 }).unwrap();
//! assert!(surface.validate_closed().is_ok());
//! ```

mod error;
mod grid;
mod inside;
mod marching_cubes;
mod mesh;
mod obj;
mod ply;
mod primitives;
mod repair;
mod sample;
mod shape;
mod stl;
mod voxelize;

pub use error::MeshError;
pub use grid::{Grid, GridError, MAX_CELLS};
pub use inside::{ClosedMesh, Location, SURFACE_TOLERANCE};
pub use marching_cubes::{marching_cubes, smooth_taubin, IsoError, IsoOptions};
pub use mesh::{Aabb, MeshCheck, MeshDefect, TriMesh, DEGENERATE_RATIO};
pub use obj::{parse_obj, read_obj, write_obj, write_obj_to};
pub use ply::{parse_ply, read_ply, write_ply, write_ply_points_to, write_ply_to, PlyFormat};
pub use repair::RepairReport;
pub use sample::{sample_interior, sample_mesh_surface, sample_surface, SampleError, SurfaceSamples, MAX_SAMPLES};
pub use shape::Shape;
pub use stl::{is_ascii_stl, parse_stl, read_stl, write_stl, write_stl_ascii_to, write_stl_binary_to};
pub use voxelize::{voxelize_mesh, VoxelStats};

use std::path::Path;

/// Reads a mesh file ([`read_mesh`]) and checks that it is closed.
///
/// # Errors
/// The reader's error, or [`MeshError::Defect`] naming the file and the
/// first defect (e.g. an open edge).
pub fn read_closed_mesh(path: impl AsRef<Path>) -> Result<ClosedMesh, MeshError> {
    let mesh = read_mesh(path.as_ref())?;
    ClosedMesh::new(mesh).map_err(|defect| MeshError::Defect {
        file: path.as_ref().display().to_string(),
        defect,
    })
}

/// Reads a mesh file, choosing the reader by the extension (`.obj`, `.stl`,
/// `.ply`, any case).
///
/// # Errors
/// [`MeshError::UnknownFormat`] for another extension, else the reader's error.
pub fn read_mesh(path: impl AsRef<Path>) -> Result<TriMesh, MeshError> {
    let path = path.as_ref();
    let ext = path.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase);
    match ext.as_deref() {
        Some("obj") => read_obj(path),
        Some("stl") => read_stl(path),
        Some("ply") => read_ply(path),
        _ => Err(MeshError::UnknownFormat {
            file: path.display().to_string(),
        }),
    }
}
