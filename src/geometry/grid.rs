//! [`Grid`]: a regular grid of cubic cells, the common frame of voxelisation,
//! interior sampling and iso-surfaces.
//!
//! Cell `(i, j, k)` spans `origin + [i, i+1)·h` (and so on per axis) and has
//! its centre at `origin + (i + ½, j + ½, k + ½)·h`; its index is
//! `i + nx·(j + ny·k)` (x fastest, then y, then z), as in the lattice's
//! interior. A voxel mask or a scalar field over a grid is a slice of
//! `nx·ny·nz` values in that order.

use super::mesh::Aabb;
use glam::{DVec3, Vec3};
use thiserror::Error;

/// The largest grid accepted (2³¹ cells): beyond it, masks and fields no
/// longer fit comfortably in memory and indices in `u32`.
pub const MAX_CELLS: usize = 1 << 31;

/// Why a grid cannot be built.
#[derive(Clone, Debug, Error, PartialEq)]
pub enum GridError {
    #[error("grid spacing {0} must be positive and finite")]
    Spacing(f32),
    #[error("grid origin {0:?} must be finite")]
    Origin(Vec3),
    #[error("grid size {0:?} has a zero extent: every axis needs at least one cell")]
    ZeroExtent([usize; 3]),
    #[error("grid size {0:?} has more than 2^31 cells; use a coarser spacing")]
    TooLarge([usize; 3]),
}

/// A regular grid; see the module docs.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Grid {
    origin: Vec3,
    spacing: f32,
    dims: [usize; 3],
}

impl Grid {
    /// A grid with its first cell's lower corner at `origin`.
    ///
    /// # Errors
    /// [`GridError`] for a non-positive or non-finite spacing, a non-finite
    /// origin, a zero extent or more than [`MAX_CELLS`] cells.
    pub fn new(origin: Vec3, spacing: f32, dims: [usize; 3]) -> Result<Self, GridError> {
        if !(spacing > 0.0 && spacing.is_finite()) {
            return Err(GridError::Spacing(spacing));
        }
        if !origin.is_finite() {
            return Err(GridError::Origin(origin));
        }
        if dims.contains(&0) {
            return Err(GridError::ZeroExtent(dims));
        }
        match dims[0].checked_mul(dims[1]).and_then(|v| v.checked_mul(dims[2])) {
            Some(n) if n <= MAX_CELLS => Ok(Self { origin, spacing, dims }),
            _ => Err(GridError::TooLarge(dims)),
        }
    }

    /// The smallest grid of `spacing` whose cells cover `bounds`, centred on
    /// it (so a box whose sides are whole multiples of `spacing` is tiled
    /// exactly), with `margin` extra cells on every side.
    ///
    /// # Errors
    /// As [`Grid::new`].
    pub fn covering(bounds: Aabb, spacing: f32, margin: usize) -> Result<Self, GridError> {
        if !(spacing > 0.0 && spacing.is_finite()) {
            return Err(GridError::Spacing(spacing));
        }
        let size = bounds.size().as_dvec3() / spacing as f64;
        let mut dims = [0usize; 3];
        for a in 0..3 {
            // A tiny slack so that a side of exactly n·h gives n cells.
            let n = (size[a] - 1e-6).ceil().max(1.0);
            if n.is_nan() || n >= MAX_CELLS as f64 {
                return Err(GridError::TooLarge([usize::MAX; 3]));
            }
            dims[a] = n as usize + 2 * margin;
        }
        let d = DVec3::new(dims[0] as f64, dims[1] as f64, dims[2] as f64);
        let origin = bounds.centre().as_dvec3() - 0.5 * spacing as f64 * d;
        Grid::new(origin.as_vec3(), spacing, dims)
    }

    pub fn origin(&self) -> Vec3 {
        self.origin
    }

    pub fn spacing(&self) -> f32 {
        self.spacing
    }

    /// `[nx, ny, nz]`.
    pub fn dims(&self) -> [usize; 3] {
        self.dims
    }

    /// Number of cells.
    pub fn cells(&self) -> usize {
        self.dims[0] * self.dims[1] * self.dims[2]
    }

    /// Index of cell `(i, j, k)`.
    #[inline]
    pub fn index(&self, i: usize, j: usize, k: usize) -> usize {
        i + self.dims[0] * (j + self.dims[1] * k)
    }

    /// Cell coordinates of an index.
    #[inline]
    pub fn coords(&self, index: usize) -> [usize; 3] {
        let [nx, ny, _] = self.dims;
        [index % nx, (index / nx) % ny, index / (nx * ny)]
    }

    /// Centre of cell `(i, j, k)`.
    #[inline]
    pub fn centre(&self, i: usize, j: usize, k: usize) -> Vec3 {
        self.centre_f64(i, j, k).as_vec3()
    }

    /// Centre of the cell with this index.
    #[inline]
    pub fn centre_of(&self, index: usize) -> Vec3 {
        let [i, j, k] = self.coords(index);
        self.centre(i, j, k)
    }

    /// Centre of cell `(i, j, k)` in `f64`.
    #[inline]
    pub fn centre_f64(&self, i: usize, j: usize, k: usize) -> DVec3 {
        DVec3::new(self.axis_centre(0, i), self.axis_centre(1, j), self.axis_centre(2, k))
    }

    /// Centre coordinate of cell `c` along `axis`.
    #[inline]
    pub(crate) fn axis_centre(&self, axis: usize, c: usize) -> f64 {
        self.origin[axis] as f64 + (c as f64 + 0.5) * self.spacing as f64
    }

    /// Range of cells along `axis` whose centres lie in `[lo, hi]`, clamped
    /// to the grid; empty when none do.
    pub(crate) fn centres_within(&self, axis: usize, lo: f64, hi: f64) -> std::ops::Range<usize> {
        let h = self.spacing as f64;
        let o = self.origin[axis] as f64;
        let n = self.dims[axis] as f64;
        let first = ((lo - o) / h - 0.5).ceil().clamp(0.0, n);
        let last = ((hi - o) / h - 0.5).floor().clamp(-1.0, n - 1.0);
        if first.is_nan() || last.is_nan() || first > last {
            return 0..0;
        }
        first as usize..last as usize + 1
    }

    /// Bounds of the grid (outer cell faces).
    pub fn bounds(&self) -> Aabb {
        let d = Vec3::new(self.dims[0] as f32, self.dims[1] as f32, self.dims[2] as f32);
        Aabb {
            min: self.origin,
            max: self.origin + self.spacing * d,
        }
    }
}
