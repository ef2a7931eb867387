//! Uniform grid of cell-linked lists, counting-sorted into flat arrays.
//!
//! * The cell edge is the support radius (a hair larger, see [`Grid::new`]),
//!   so every neighbour of a particle lies in its own or one of the 26
//!   adjacent cells.
//! * Cells are numbered along a space-filling curve: the grid is cut into
//!   bricks of 8³ cells stored brick after brick (x fastest), and inside a
//!   brick cells follow the Morton (z-order) curve. The numbering is dense (at
//!   most 7 padding cells per axis), unlike a global Morton code, which would
//!   waste memory on elongated domains.
//! * [`Grid::build`] counting-sorts particle indices by cell: `cell_start`
//!   (`cells + 1` offsets) and `sorted` (particle indices, stable by index).
//!   All buffers are reused; a build allocates nothing once sizes are reached.
//! * [`Grid::sorted`] is also the space-filling-curve order the solver
//!   reorders the particle arrays by (every step by default); right after such a
//!   reorder the same grid stays valid with `sorted = 0, 1, 2, …`
//!   ([`Grid::mark_identity`]).
//! * [`Grid::for_each_within`] answers "which particles lie within `r` of an
//!   arbitrary point" through the same grid (for the control layer).

// Negated comparisons (`!(f >= 0.0)`) reject NaN on purpose.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

use crate::par::Par;
use thiserror::Error;

/// A particle outside the grid box.
#[derive(Debug, Error, PartialEq)]
#[error("particle {particle} at ({:.4}, {:.4}, {:.4}) is outside the grid box {lo:?} .. {hi:?}", position[0], position[1], position[2])]
pub struct OutsideGrid {
    pub particle: usize,
    pub position: [f32; 3],
    pub lo: [f32; 3],
    pub hi: [f32; 3],
}

/// Bits of a 0..8 coordinate spread to every third bit.
const fn spread3(v: usize) -> usize {
    (v & 1) | ((v & 2) << 2) | ((v & 4) << 4)
}
const MORTON: [usize; 8] = [
    spread3(0),
    spread3(1),
    spread3(2),
    spread3(3),
    spread3(4),
    spread3(5),
    spread3(6),
    spread3(7),
];
const BRICK: usize = 8;
const BRICK_CELLS: usize = BRICK * BRICK * BRICK;

/// Cell-linked lists over a box.
pub struct Grid {
    origin: [f32; 3],
    /// The support radius the grid was made for.
    radius: f32,
    /// Cells per axis the edge's rounding margin holds for (see [`Grid::spanning`]).
    margin_cells: usize,
    cell: f32,
    inv_cell: f32,
    dims: [usize; 3],
    bricks: [usize; 3],
    cell_start: Vec<u32>,
    sorted: Vec<u32>,
    cell_of: Vec<u32>,
    rank: Vec<u32>,
    /// Positions in `sorted` order, so a cell's candidates stream from memory.
    spos: [Vec<f32>; 3],
}

impl Grid {
    /// A grid over `[lo, hi]` for support radius `radius`.
    ///
    /// The cell edge is `radius · (1 + 1e-6 · (m + 1))` for `m` cells along the
    /// longest axis (two more than the box needs, see [`Grid::aligned`]): f32
    /// rounding of a cell coordinate is below ~2.4e-7·m cells, so two
    /// particles closer than `radius` are never two cells apart.
    pub fn new(lo: [f32; 3], hi: [f32; 3], radius: f32) -> Self {
        Self::spanning(lo, hi, radius, (lo, hi))
    }

    /// As [`Grid::new`], with the cell edge's rounding margin sized for the
    /// larger box `reach` (which should contain `[lo, hi]`), so that grids
    /// [`aligned`](Grid::aligned) with this one anywhere in `reach` keep it.
    pub fn spanning(lo: [f32; 3], hi: [f32; 3], radius: f32, reach: ([f32; 3], [f32; 3])) -> Self {
        assert!(
            radius > 0.0 && (0..3).all(|a| hi[a] > lo[a]),
            "empty grid box or radius"
        );
        let extent = |a: usize| (hi[a].max(reach.1[a]) - lo[a].min(reach.0[a])) / radius;
        // two cells more than the extent: an aligned grid's origin shift and its extra cell
        let m = (0..3).map(|a| extent(a).ceil() as usize + 2).max().unwrap_or(1);
        let cell = radius * (1.0 + 1e-6 * (m as f32 + 1.0));
        let dims: [usize; 3] = std::array::from_fn(|a| (((hi[a] - lo[a]) / cell).ceil() as usize).max(1));
        Self::with_cells(lo, cell, dims, radius, m)
    }

    /// A grid over at least `[lo, hi]` whose cells coincide with `anchor`'s:
    /// the same edge, and an origin a whole number of cells from `anchor`'s
    /// (up to rounding). A point then changes cells in both grids at the same
    /// places, so a search that walks particles in `anchor`'s cell order
    /// changes cells in this grid just as rarely (the boundary grid is
    /// aligned with the fluid grid this way). When the box is larger than
    /// `anchor`'s edge has the margin for (see [`Grid::spanning`]), this is
    /// [`Grid::new`] for `anchor`'s radius instead.
    pub fn aligned(lo: [f32; 3], hi: [f32; 3], anchor: &Grid) -> Self {
        assert!((0..3).all(|a| hi[a] > lo[a]), "empty grid box");
        let cell = anchor.cell;
        let origin: [f32; 3] = std::array::from_fn(|a| {
            let o = anchor.origin[a] + ((lo[a] - anchor.origin[a]) / cell).floor() * cell;
            if o > lo[a] {
                o - cell
            } else {
                o
            }
        });
        // one more cell than the extent needs, against rounding at `hi`
        let dims: [usize; 3] = std::array::from_fn(|a| (((hi[a] - origin[a]) / cell).ceil() as usize).max(1) + 1);
        if dims.iter().any(|&d| d > anchor.margin_cells) {
            return Self::new(lo, hi, anchor.radius);
        }
        Self::with_cells(origin, cell, dims, anchor.radius, anchor.margin_cells)
    }

    fn with_cells(origin: [f32; 3], cell: f32, dims: [usize; 3], radius: f32, margin_cells: usize) -> Self {
        let bricks: [usize; 3] = std::array::from_fn(|a| dims[a].div_ceil(BRICK));
        let ncells = bricks[0] * bricks[1] * bricks[2] * BRICK_CELLS;
        Self {
            origin,
            radius,
            margin_cells,
            cell,
            inv_cell: 1.0 / cell,
            dims,
            bricks,
            cell_start: vec![0; ncells + 1],
            sorted: Vec::new(),
            cell_of: Vec::new(),
            rank: Vec::new(),
            spos: Default::default(),
        }
    }

    /// Edge of one cell (≥ the support radius).
    pub fn cell_size(&self) -> f32 {
        self.cell
    }

    pub fn origin(&self) -> [f32; 3] {
        self.origin
    }

    /// Cells per axis.
    pub fn dims(&self) -> [usize; 3] {
        self.dims
    }

    /// Upper corner of the box the grid covers (exclusive).
    pub fn hi(&self) -> [f32; 3] {
        std::array::from_fn(|a| self.origin[a] + self.dims[a] as f32 * self.cell)
    }

    /// Number of cell slots along the curve (including padding).
    pub fn cell_count(&self) -> usize {
        self.cell_start.len() - 1
    }

    /// Bytes held by the grid's arrays.
    pub fn bytes(&self) -> usize {
        4 * (self.cell_start.capacity()
            + self.sorted.capacity()
            + self.cell_of.capacity()
            + self.rank.capacity()
            + 3 * self.spos[0].capacity())
    }

    /// Integer cell coordinates of a point, or `None` outside the box.
    #[inline(always)]
    pub fn coords(&self, p: [f32; 3]) -> Option<[usize; 3]> {
        let mut c = [0usize; 3];
        for a in 0..3 {
            let f = (p[a] - self.origin[a]) * self.inv_cell;
            // `!(f >= 0)` also rejects NaN.
            if !(f >= 0.0) || f >= self.dims[a] as f32 {
                return None;
            }
            c[a] = (f as usize).min(self.dims[a] - 1);
        }
        Some(c)
    }

    /// Position of cell `c` along the curve.
    #[inline(always)]
    pub fn linear(&self, c: [usize; 3]) -> usize {
        let b = (c[0] / BRICK) + self.bricks[0] * ((c[1] / BRICK) + self.bricks[1] * (c[2] / BRICK));
        b * BRICK_CELLS + (MORTON[c[0] % BRICK] | (MORTON[c[1] % BRICK] << 1) | (MORTON[c[2] % BRICK] << 2))
    }

    /// Particles of the cell at curve position `l`, as indices into [`Grid::sorted`].
    #[inline(always)]
    pub fn cell_range(&self, l: usize) -> std::ops::Range<usize> {
        self.cell_start[l] as usize..self.cell_start[l + 1] as usize
    }

    /// Particle indices sorted by cell along the curve.
    pub fn sorted(&self) -> &[u32] {
        &self.sorted
    }

    /// Positions in [`Grid::sorted`] order (x, y, z).
    pub fn sorted_positions(&self) -> [&[f32]; 3] {
        [&self.spos[0], &self.spos[1], &self.spos[2]]
    }

    /// Offsets of each cell's particles in [`Grid::sorted`] (`cell_count() + 1` entries).
    pub fn cell_starts(&self) -> &[u32] {
        &self.cell_start
    }

    /// Sort the particles at `pos` into cells.
    ///
    /// Cell numbers are computed in parallel; the histogram is one sequential
    /// pass that also records each particle's rank within its cell, so the
    /// scatter into `sorted` is parallel again.
    ///
    /// # Errors
    /// The first particle (lowest index) outside the box.
    pub fn build(&mut self, pos: [&[f32]; 3], par: &Par) -> Result<(), OutsideGrid> {
        let n = pos[0].len();
        assert!(pos[1].len() == n && pos[2].len() == n);
        assert!(n < u32::MAX as usize);
        self.cell_of.resize(n, 0);
        self.rank.resize(n, 0);
        self.sorted.resize(n, 0);
        for s in self.spos.iter_mut() {
            s.resize(n, 0.0);
        }
        let chunk = n.div_ceil(4 * par.thread_count()).max(4096);
        {
            let this = &*self;
            let cell_of = SyncPtr(self.cell_of.as_ptr() as *mut u32);
            par.for_each(n.div_ceil(chunk), |c| {
                let r = c * chunk..((c + 1) * chunk).min(n);
                for i in r {
                    let l = match this.coords([pos[0][i], pos[1][i], pos[2][i]]) {
                        Some(cc) => this.linear(cc) as u32,
                        None => u32::MAX,
                    };
                    // SAFETY: each index i is written by exactly one chunk; no
                    // one reads `cell_of` until `for_each` returns.
                    unsafe { *cell_of.get().add(i) = l };
                }
            });
        }
        if let Some(i) = self.cell_of.iter().position(|&l| l == u32::MAX) {
            return Err(OutsideGrid {
                particle: i,
                position: [pos[0][i], pos[1][i], pos[2][i]],
                lo: self.origin,
                hi: self.hi(),
            });
        }
        let starts = &mut self.cell_start;
        starts.fill(0);
        for (r, &l) in self.rank.iter_mut().zip(&self.cell_of) {
            let s = &mut starts[l as usize + 1];
            *r = *s;
            *s += 1;
        }
        let mut acc = 0u32;
        for s in starts.iter_mut() {
            acc += *s;
            *s = acc;
        }
        {
            let (cell_of, rank, starts) = (&self.cell_of, &self.rank, &self.cell_start);
            let sorted = SyncPtr(self.sorted.as_mut_ptr());
            let sp = [0, 1, 2].map(|a| SyncPtr(self.spos[a].as_mut_ptr()));
            par.for_each(n.div_ceil(chunk), |c| {
                for i in c * chunk..((c + 1) * chunk).min(n) {
                    let k = (starts[cell_of[i] as usize] + rank[i]) as usize;
                    // SAFETY: (cell, rank) pairs are distinct, so each slot k is
                    // written once; `sorted` and `spos` are not read until
                    // `for_each` returns.
                    unsafe {
                        *sorted.get().add(k) = i as u32;
                        for a in 0..3 {
                            *sp[a].get().add(k) = pos[a][i];
                        }
                    }
                }
            });
        }
        Ok(())
    }

    /// After the particle arrays were permuted by [`Grid::sorted`], particle
    /// `k` is the k-th along the curve: the cell offsets stay valid.
    pub fn mark_identity(&mut self) {
        for (k, s) in self.sorted.iter_mut().enumerate() {
            *s = k as u32;
        }
        // cell_of follows the permutation too
        let mut l = 0usize;
        for (k, c) in self.cell_of.iter_mut().enumerate() {
            while self.cell_start[l + 1] as usize <= k {
                l += 1;
            }
            *c = l as u32;
        }
    }

    /// Call `f(j, r²)` for every particle `j` with `|x_j − point|² < r²`
    /// (positions as of the last build). Any `r` works;
    /// the cells scanned are those within `ceil(r / cell)` of the point's cell.
    /// Points outside the box see only the particles of cells they reach.
    pub fn for_each_within(&self, point: [f32; 3], r: f32, mut f: impl FnMut(u32, f32)) {
        let r2 = r * r;
        let reach = (r * self.inv_cell).ceil() as i64;
        let mut lo = [0usize; 3];
        let mut hi = [0usize; 3];
        for a in 0..3 {
            let c = ((point[a] - self.origin[a]) * self.inv_cell).floor();
            if !c.is_finite() {
                return;
            }
            let c = c as i64;
            let l = (c - reach).max(0);
            let h = (c + reach).min(self.dims[a] as i64 - 1);
            if l > h {
                return;
            }
            lo[a] = l as usize;
            hi[a] = h as usize;
        }
        for cz in lo[2]..=hi[2] {
            for cy in lo[1]..=hi[1] {
                for cx in lo[0]..=hi[0] {
                    for k in self.cell_range(self.linear([cx, cy, cz])) {
                        let dx = self.spos[0][k] - point[0];
                        let dy = self.spos[1][k] - point[1];
                        let dz = self.spos[2][k] - point[2];
                        let d2 = dx * dx + dy * dy + dz * dz;
                        if d2 < r2 {
                            f(self.sorted[k], d2);
                        }
                    }
                }
            }
        }
    }
}

/// A raw pointer that may cross threads; users uphold disjointness (see the
/// `SAFETY` notes at each use).
#[derive(Clone, Copy)]
pub(crate) struct SyncPtr<T>(pub(crate) *mut T);
// SAFETY: only used for writes to disjoint indices from parallel chunks.
unsafe impl<T: Send> Send for SyncPtr<T> {}
unsafe impl<T: Send> Sync for SyncPtr<T> {}
impl<T> SyncPtr<T> {
    #[inline(always)]
    pub(crate) fn get(self) -> *mut T {
        self.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn curve_numbering_is_a_bijection() {
        let g = Grid::new([0.0; 3], [2.1, 0.9, 1.7], 0.1);
        let d = g.dims();
        let mut seen = vec![false; g.cell_count()];
        for z in 0..d[2] {
            for y in 0..d[1] {
                for x in 0..d[0] {
                    let l = g.linear([x, y, z]);
                    assert!(!seen[l]);
                    seen[l] = true;
                }
            }
        }
    }

    #[test]
    fn counting_sort_groups_by_cell() {
        let mut g = Grid::new([0.0; 3], [1.0; 3], 0.25);
        let xs: Vec<f32> = (0..50).map(|i| (i * 37 % 50) as f32 / 50.0).collect();
        let ys: Vec<f32> = (0..50).map(|i| (i * 11 % 50) as f32 / 50.0).collect();
        let zs: Vec<f32> = (0..50).map(|i| (i * 7 % 50) as f32 / 50.0).collect();
        g.build([&xs, &ys, &zs], &Par::Seq).unwrap();
        let mut prev = 0;
        for &i in g.sorted() {
            let i = i as usize;
            let l = g.linear(g.coords([xs[i], ys[i], zs[i]]).unwrap());
            assert!(l >= prev);
            prev = l;
        }
        let mut bad = xs.clone();
        bad[17] = 1.5;
        let e = g.build([&bad, &ys, &zs], &Par::Seq).unwrap_err();
        assert_eq!(e.particle, 17);
    }

    #[test]
    fn aligned_grids_share_cells() {
        let anchor = Grid::spanning([0.0; 3], [2.1, 0.9, 1.7], 0.1, ([-0.5; 3], [2.6, 1.4, 2.2]));
        let g = Grid::aligned([-0.33, -0.2, 0.45], [2.4, 0.7, 2.0], &anchor);
        assert_eq!(g.cell_size(), anchor.cell_size());
        let off: [i64; 3] =
            std::array::from_fn(|a| ((g.origin()[a] - anchor.origin()[a]) / g.cell_size()).round() as i64);
        // points away from cell faces fall in the same cell of both, up to the offset
        let mut checked = 0;
        for k in 0..2000 {
            let p: [f32; 3] = std::array::from_fn(|a| {
                [0.0f32, 0.0, 0.5][a] + ((k * [37, 53, 71][a]) % 997) as f32 / 997.0 * [2.0, 0.6, 1.1][a]
            });
            let f = |o: [f32; 3], a: usize| (p[a] - o[a]) / g.cell_size();
            if (0..3).any(|a| (f(anchor.origin(), a) - f(anchor.origin(), a).round()).abs() < 1e-3) {
                continue;
            }
            let (Some(ca), Some(cg)) = (anchor.coords(p), g.coords(p)) else {
                panic!("{p:?} inside both boxes");
            };
            for a in 0..3 {
                assert_eq!(ca[a] as i64 - off[a], cg[a] as i64, "point {p:?}, axis {a}");
            }
            checked += 1;
        }
        assert!(checked > 1500);
        // a box the anchor's margin does not cover gets its own edge
        let far = Grid::aligned([-40.0; 3], [40.0; 3], &anchor);
        assert_eq!(far.cell_size(), Grid::new([-40.0; 3], [40.0; 3], 0.1).cell_size());
        assert!(far.cell_size() > anchor.cell_size());
    }
}
