//! Geometry shared by the free-surface LBM, the SPH solver and the control
//! layer: triangle meshes and their validation, mesh files (OBJ, STL, PLY),
//! inside tests, voxelisation onto a regular grid, interior and surface
//! sampling, and iso-surfaces (marching tetrahedra over the cubes of a grid).
//!
//! * [`TriMesh`] (`mesh.rs`, `repair.rs`, `primitives.rs`): indexed
//!   triangles, area, signed volume, [`TriMesh::check`] for closedness;
//! * [`read_mesh`] and the per-format readers and writers (`obj.rs`,
//!   `stl.rs`, `ply.rs`), errors as [`MeshError`] naming file and line;
//!
//! Every function that takes input from outside returns an error instead of
//! panicking; parallel work takes the caller's [`crate::par::Par`].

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
