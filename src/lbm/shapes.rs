//! Scene geometry on the lattice: shapes (boxes, spheres, closed meshes) as
//! cell masks, and the liquid surface as a triangle mesh (marching cubes on
//! the fill fraction).
//!
//! Lattice cell `(x, y, z)` (0-based interior) covers `origin + dx·[x, x+1)`
//! along each axis; a shape marks the cells whose centres it contains.

use super::solver::LbmSolver;
use crate::geometry::{marching_cubes, Grid, GridError, IsoError, IsoOptions, Shape, TriMesh};
use crate::par::Par;
use glam::Vec3;

/// The grid of cell centres of the solver's interior, in world units.
///
/// # Errors
/// [`GridError`] for a non-positive or non-finite `dx`.
pub fn lattice_grid(solver: &LbmSolver, origin: Vec3, dx: f32) -> Result<Grid, GridError> {
    Grid::new(origin, dx, solver.dims().size())
}

/// Cells whose centres lie inside `shape`, index `x + nx·(y + ny·z)`.
///
/// # Errors
/// [`GridError`] for a bad `dx`.
pub fn shape_mask(solver: &LbmSolver, shape: &Shape, origin: Vec3, dx: f32, par: &Par) -> Result<Vec<bool>, GridError> {
    Ok(shape.voxelize(&lattice_grid(solver, origin, dx)?, par))
}

/// The liquid surface at fill fraction ½ (cell units: cell centres at
/// `x + ½`), lightly smoothed (`smoothing` Taubin rounds); closed wherever the
/// liquid does not touch the domain border.
///
/// # Errors
/// [`IsoError`] from the iso-surface extraction.
pub fn liquid_surface(solver: &LbmSolver, smoothing: u32) -> Result<TriMesh, IsoError> {
    let [nx, ny, nz] = solver.dims().size();
    let mut fill = Vec::with_capacity(nx * ny * nz);
    for z in 0..nz {
        for y in 0..ny {
            for x in 0..nx {
                fill.push(solver.fill(x, y, z));
            }
        }
    }
    surface_of_fill(&fill, [nx, ny, nz], smoothing)
}

/// The iso-surface φ = ½ of a fill-fraction field over `dims` cells (index
/// `x + nx·(y + ny·z)`, cell centres at `x + ½` in cell units) with
/// `smoothing` Taubin rounds: the one definition of the liquid surface, used
/// by the solver and by exports of frame dumps.
///
/// # Errors
/// [`IsoError`] when `fill` does not hold `dims` cells.
pub fn surface_of_fill(fill: &[f32], dims: [usize; 3], smoothing: u32) -> Result<TriMesh, IsoError> {
    surface_of_fill_at(fill, dims, [0; 3], smoothing)
}

/// [`surface_of_fill`] of a field that covers the cells `origin .. origin + dims` of the
/// lattice (a dump's field window): vertices in lattice cell units.
///
/// # Errors
/// As [`surface_of_fill`], and [`IsoError::Grid`] for `dims` with a zero or too large extent.
pub fn surface_of_fill_at(
    fill: &[f32],
    dims: [usize; 3],
    origin: [u32; 3],
    smoothing: u32,
) -> Result<TriMesh, IsoError> {
    let o = Vec3::new(origin[0] as f32, origin[1] as f32, origin[2] as f32);
    // a field window of no cells, or of more than a grid can index (a damaged dump), is an error
    let grid = Grid::new(o + Vec3::splat(0.5), 1.0, dims)?;
    marching_cubes(fill, &grid, &IsoOptions { level: 0.5, smoothing })
}
