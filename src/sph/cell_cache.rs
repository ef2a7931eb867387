//! The candidates of one neighbour query cell, gathered once and tested by
//! every particle of that cell.
//!
//! A particle's neighbours lie in the 27 cells around its own. Consecutive
//! particles (in the space-filling-curve order the solver keeps them in)
//! mostly share a cell, so [`CellCache`] copies the positions and indices of
//! those 27 cells (in the grid's sorted order, cell after cell in z, y, x
//! order) into one contiguous buffer when the cell changes, and each particle
//! then runs the candidate test once over the whole buffer: about 14 full
//! vectors for ~216 candidates, instead of one short, mostly partial vector
//! run per cell (measured on the dam-break bench at step 150, particles in
//! curve order, 1 thread CPU time: fluid lists 2.24 → 1.58 ms). The
//! candidates and their order are those of the 27 cells, so the lists are the
//! same as a per-cell search.
//!
//! The buffer pays off only while consecutive particles share cells: the
//! solver reorders the particles along the curve every step by default
//! (`SphConfig::reorder_interval`; after 6 steps without one the refills per
//! particle rise from ~0.14 to ~0.4), and the boundary grid's cells coincide
//! with the fluid grid's ([`Grid::aligned`]; on cells of its own a boundary
//! search refilled for ~3 of 4 particles).
//!
//! The buffers live in their [`Chunk`](super::Chunk) from build to build, so
//! a build allocates nothing once they reached their size.

use super::grid::Grid;
use super::neighbours::{select_simd, select_v4, Candidates};
use pulp::x86::V4;
use pulp::Simd;

/// Candidates per call of the selection.
const BLOCK: usize = 64;

/// Positions and indices of the particles of the 27 cells around `key`.
#[derive(Default)]
pub(crate) struct CellCache {
    /// The cell the buffer holds the surroundings of (`None`: nothing yet).
    key: Option<[i64; 3]>,
    x: Vec<f32>,
    y: Vec<f32>,
    z: Vec<f32>,
    idx: Vec<u32>,
}

impl CellCache {
    /// Forget the buffer (the grid was rebuilt) and make room for `capacity`
    /// candidates: the largest buffer any chunk needed last time, so a chunk
    /// that reaches a denser region (or its first wall) later does not
    /// allocate then.
    pub(crate) fn reset(&mut self, capacity: usize) {
        self.key = None;
        self.idx.clear();
        if self.idx.capacity() < capacity {
            for v in [&mut self.x, &mut self.y, &mut self.z] {
                v.clear();
                v.reserve_exact(capacity);
            }
            self.idx.reserve_exact(capacity);
        }
    }

    /// Candidates the buffer holds room for.
    pub(crate) fn capacity(&self) -> usize {
        self.x
            .capacity()
            .min(self.y.capacity())
            .min(self.z.capacity())
            .min(self.idx.capacity())
    }

    pub(crate) fn bytes(&self) -> usize {
        4 * (self.x.capacity() + self.y.capacity() + self.z.capacity() + self.idx.capacity())
    }

    /// Append to `out` the particles of `grid` with `|x_j − p|² < r2`, except
    /// `skip`, in the grid's cell order.
    #[inline(always)]
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn gather<S: Simd>(
        &mut self,
        simd: S,
        v4: Option<V4>,
        grid: &Grid,
        p: [f32; 3],
        r2: f32,
        skip: u32,
        out: &mut Vec<u32>,
    ) {
        let o = grid.origin();
        let inv = 1.0 / grid.cell_size();
        let f = [0, 1, 2].map(|a| ((p[a] - o[a]) * inv).floor());
        if f.iter().any(|v| !v.is_finite()) {
            return;
        }
        let key = f.map(|v| v as i64);
        if self.key != Some(key) {
            self.refill(grid, key);
        }
        // in blocks, so the spare room the selection needs past the end of
        // `out` (a block plus one vector) stays small next to the lists
        let n = self.idx.len();
        let mut a = 0;
        while a < n {
            let b = (a + BLOCK).min(n);
            out.reserve(b - a + 16);
            let base = out.len();
            let c = Candidates {
                x: &self.x[a..],
                y: &self.y[a..],
                z: &self.z[a..],
                idx: &self.idx[a..b],
                p,
                r2,
                skip,
            };
            let m = match v4 {
                Some(v4) => select_v4(v4, c, out.spare_capacity_mut()),
                None => select_simd(simd, c, out.spare_capacity_mut()),
            };
            // SAFETY: the selection initialised the first m ≤ b − a spare slots.
            unsafe { out.set_len(base + m) };
            a = b;
        }
    }

    fn refill(&mut self, grid: &Grid, key: [i64; 3]) {
        self.key = Some(key);
        self.x.clear();
        self.y.clear();
        self.z.clear();
        self.idx.clear();
        let d = grid.dims();
        let mut lo = [0usize; 3];
        let mut hi = [0usize; 3];
        for a in 0..3 {
            // A point outside the box (only possible for the boundary grid,
            // which may be smaller than the fluid's) sees the cells it reaches.
            let l = (key[a] - 1).max(0);
            let h = (key[a] + 1).min(d[a] as i64 - 1);
            if l > h {
                return;
            }
            lo[a] = l as usize;
            hi[a] = h as usize;
        }
        let starts = grid.cell_starts();
        let [sx, sy, sz] = grid.sorted_positions();
        let sorted = grid.sorted();
        // consecutive cells along the curve are copied as one range
        let mut run: Option<(usize, usize)> = None;
        let flush = |run: (usize, usize), this: &mut Self| {
            let (a, b) = run;
            let need = this.idx.len() + (b - a);
            if this.idx.capacity() < need {
                // twice the need, so a slightly denser cell later does not grow it again
                for v in [&mut this.x, &mut this.y, &mut this.z] {
                    v.reserve_exact(2 * need - v.len());
                }
                this.idx.reserve_exact(2 * need - this.idx.len());
            }
            this.x.extend_from_slice(&sx[a..b]);
            this.y.extend_from_slice(&sy[a..b]);
            this.z.extend_from_slice(&sz[a..b]);
            this.idx.extend_from_slice(&sorted[a..b]);
        };
        for cz in lo[2]..=hi[2] {
            for cy in lo[1]..=hi[1] {
                for cx in lo[0]..=hi[0] {
                    let l = grid.linear([cx, cy, cz]);
                    let (a, b) = (starts[l] as usize, starts[l + 1] as usize);
                    if b == a {
                        continue;
                    }
                    run = match run {
                        Some((ra, rb)) if rb == a => Some((ra, b)),
                        Some(r) => {
                            flush(r, self);
                            Some((a, b))
                        }
                        None => Some((a, b)),
                    };
                }
            }
        }
        if let Some(r) = run {
            flush(r, self);
        }
    }
}
