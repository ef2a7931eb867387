//! Lattice storage: one 64-byte aligned `f32` plane per direction plus a `u8`
//! flag plane, all over the *padded* box.
//!
//! ## Index order
//! The interior of `nx × ny × nz` cells is surrounded by one halo layer on
//! every side, so the stored box is `sx × sy × sz = (nx+2) × (ny+2) × (nz+2)`.
//! A cell at padded coordinates `(x, y, z)` (interior cells at `1..=n`) has
//! index `x + sx·(y + sy·z)`: x is contiguous, then y, then z. The halo holds
//! what lies beyond the domain face: wall cells, inflow/outflow cells, or
//! ghost copies of the periodic image. A process that owns only a z-range of
//! a larger lattice uses the same layout with its z-halo as ghost slabs, so
//! nothing here assumes one lattice owns the whole domain.
//!
//! ## Planes
//! Plane `i` (direction numbering of [`super::d3q19`]) starts at float
//! `i · stride`, `stride` rounded up to whole cache lines. Populations are
//! stored shifted, `g_i = f_i − w_i`.

use super::d3q19::{C, Q};
use crate::mem::{round_to_line, AlignedBuf};

/// Cell types stored in the low four bits of a flag byte; the high four bits
/// carry a boundary id (index into the solver's boundary-velocity table).
pub mod cell {
    pub const FLUID: u8 = 0;
    /// No-slip wall (half-way bounce-back).
    pub const SOLID: u8 = 1;
    /// Wall moving with a velocity (bounce-back with momentum correction).
    pub const MOVING_WALL: u8 = 2;
    /// Velocity inlet (equilibrium cell with a prescribed velocity).
    pub const INFLOW: u8 = 3;
    /// Pressure outlet (equilibrium cell at ρ = 1, velocity from inside).
    pub const OUTFLOW: u8 = 4;
    /// Halo copy of a periodic image.
    pub const GHOST: u8 = 5;
    /// Free-surface interface (reserved for the free-surface solver).
    pub const INTERFACE: u8 = 6;
    /// Free-surface gas (reserved for the free-surface solver).
    pub const GAS: u8 = 7;

    /// Liquid cells: the ones the sweep updates (fluid and free-surface interface).
    #[inline(always)]
    pub fn is_liquid(kind: u8) -> bool {
        kind == FLUID || kind == INTERFACE
    }

    /// Open cells: liquid or gas, i.e. any cell that is not a boundary or a
    /// ghost. Boundary lists are built for all of them, so they stay valid
    /// while the free surface moves.
    #[inline(always)]
    pub fn is_open(kind: u8) -> bool {
        kind == FLUID || kind == INTERFACE || kind == GAS
    }

    /// Cell type of a flag byte.
    #[inline(always)]
    pub fn kind(flag: u8) -> u8 {
        flag & 0x0F
    }

    /// Boundary id of a flag byte.
    #[inline(always)]
    pub fn id(flag: u8) -> usize {
        (flag >> 4) as usize
    }

    /// Flag byte from a type and a boundary id (< 16).
    #[inline(always)]
    pub fn make(kind: u8, id: usize) -> u8 {
        debug_assert!(id < 16);
        kind | ((id as u8) << 4)
    }
}

/// Interior size and the padded layout derived from it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Dims {
    pub nx: usize,
    pub ny: usize,
    pub nz: usize,
}

impl Dims {
    pub fn new(nx: usize, ny: usize, nz: usize) -> Self {
        Self { nx, ny, nz }
    }

    /// Interior extents `[nx, ny, nz]`.
    pub fn size(&self) -> [usize; 3] {
        [self.nx, self.ny, self.nz]
    }

    /// Padded extents `(sx, sy, sz)`.
    #[inline(always)]
    pub fn padded(&self) -> [usize; 3] {
        [self.nx + 2, self.ny + 2, self.nz + 2]
    }

    /// Number of interior cells.
    pub fn cells(&self) -> usize {
        self.nx * self.ny * self.nz
    }

    /// Number of stored (padded) cells.
    pub fn padded_cells(&self) -> usize {
        let [sx, sy, sz] = self.padded();
        sx * sy * sz
    }

    /// Index of padded coordinates.
    #[inline(always)]
    pub fn index(&self, x: usize, y: usize, z: usize) -> usize {
        let [sx, sy, _] = self.padded();
        x + sx * (y + sy * z)
    }

    /// Index of the interior cell `(x, y, z)`, 0-based interior coordinates.
    #[inline(always)]
    pub fn interior(&self, x: usize, y: usize, z: usize) -> usize {
        self.index(x + 1, y + 1, z + 1)
    }

    /// Padded coordinates of an index.
    #[inline(always)]
    pub fn coords(&self, idx: usize) -> [usize; 3] {
        let [sx, sy, _] = self.padded();
        [idx % sx, (idx / sx) % sy, idx / (sx * sy)]
    }

    /// True for padded coordinates inside the interior.
    #[inline(always)]
    pub fn is_interior(&self, p: [usize; 3]) -> bool {
        (1..=self.nx).contains(&p[0]) && (1..=self.ny).contains(&p[1]) && (1..=self.nz).contains(&p[2])
    }

    /// Index of the interior cell a halo cell at padded coordinates `p` is the
    /// periodic image of (every coordinate wrapped; interior coordinates stay).
    pub fn periodic_image(&self, p: [usize; 3]) -> usize {
        let wrap = |c: usize, n: usize| {
            if c == 0 {
                n
            } else if c == n + 1 {
                1
            } else {
                c
            }
        };
        self.index(wrap(p[0], self.nx), wrap(p[1], self.ny), wrap(p[2], self.nz))
    }

    /// Index offset of each lattice direction: `index(x + c_i) = index(x) + offset[i]`.
    pub fn offsets(&self) -> [isize; Q] {
        let [sx, sy, _] = self.padded();
        core::array::from_fn(|i| C[i][0] as isize + sx as isize * (C[i][1] as isize + sy as isize * C[i][2] as isize))
    }
}

/// The distribution planes and the flag plane.
pub struct Lattice {
    pub dims: Dims,
    /// x wraps around. A periodic x axis is closed inside the sweep (each row
    /// copies its own end cells to and from its x halo, see
    /// [`super::stream`]), so no strided ghost pass over the x faces runs;
    /// y and z wrap through ghost slabs, which copy as contiguous rows.
    pub periodic_x: bool,
    offsets: [isize; Q],
    stride: usize,
    df: AlignedBuf,
    /// One flag byte per padded cell, see [`cell`].
    pub flags: Vec<u8>,
}

impl Lattice {
    /// A lattice at rest (all shifted populations zero: ρ = 1, u = 0),
    /// every cell flagged fluid; `periodic_x` closes the x axis in the sweep.
    pub fn new(dims: Dims, periodic_x: bool) -> Self {
        let n = dims.padded_cells();
        let stride = round_to_line(n);
        Self {
            dims,
            periodic_x,
            offsets: dims.offsets(),
            stride,
            df: AlignedBuf::zeroed(stride * Q),
            flags: vec![cell::FLUID; n],
        }
    }

    /// Floats between the starts of two planes.
    pub fn stride(&self) -> usize {
        self.stride
    }

    /// Bytes held by the distributions and flags.
    pub fn bytes(&self) -> usize {
        self.df.bytes() + self.flags.len()
    }

    /// Plane of direction `i`.
    pub fn plane(&self, i: usize) -> &[f32] {
        let n = self.dims.padded_cells();
        &self.df.as_slice()[i * self.stride..i * self.stride + n]
    }

    /// Mutable plane of direction `i`.
    pub fn plane_mut(&mut self, i: usize) -> &mut [f32] {
        let n = self.dims.padded_cells();
        &mut self.df.as_mut_slice()[i * self.stride..i * self.stride + n]
    }

    /// All distributions as one slice (plane after plane).
    pub fn raw(&self) -> &[f32] {
        self.df.as_slice()
    }

    /// Mutable raw distributions.
    pub fn raw_mut(&mut self) -> &mut [f32] {
        self.df.as_mut_slice()
    }

    /// Mutable distributions beside the (shared) flag plane.
    pub fn split_mut(&mut self) -> (&mut [f32], &[u8]) {
        (self.df.as_mut_slice(), &self.flags)
    }

    /// Index of the neighbour of `idx` in direction `i` (within the padded box).
    #[inline(always)]
    pub fn neighbour(&self, idx: usize, i: usize) -> usize {
        (idx as isize + self.offsets[i]) as usize
    }

    /// Flat index (into [`raw`](Self::raw)) of the slot that holds the
    /// pre-collision population `f_i` of cell `idx` between steps, at a step
    /// count of parity `odd` (see [`super::stream`]).
    #[inline(always)]
    pub fn pre_slot(&self, odd: bool, idx: usize, i: usize) -> usize {
        use super::d3q19::OPP;
        if odd {
            OPP[i] * self.stride + self.neighbour(idx, OPP[i])
        } else {
            i * self.stride + idx
        }
    }

    /// Index offset of direction `i`.
    #[inline(always)]
    pub fn offset(&self, i: usize) -> isize {
        self.offsets[i]
    }

    /// Cell type at an index.
    #[inline(always)]
    pub fn kind(&self, idx: usize) -> u8 {
        cell::kind(self.flags[idx])
    }
}
