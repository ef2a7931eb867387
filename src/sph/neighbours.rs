//! Per-particle neighbour lists, built from the cell grid in parallel.
//!
//! Particles are split into at most [`MAX_CHUNKS`] consecutive ranges
//! ("chunks"); each chunk owns flat buffers for its particles' lists
//! (`off`, `idx`, compressed-row style with chunk-local offsets), reused from
//! step to step, so a build allocates nothing once the lists have reached
//! their size. The same chunks are the work items of every later particle
//! loop (density, solver iterations, forces), and hold the per-pair data
//! those loops reuse: the kernel gradient of each fluid pair and the
//! volume-weighted kernel gradient of each boundary pair.
//!
//! A pair `(i, j)` is listed when `|x_j − x_i|² < r²` in f32, `j ≠ i`.

use super::grid::Grid;
use crate::par::Par;

/// Upper bound on the number of chunks (work items) per particle loop.
pub const MAX_CHUNKS: usize = 64;
/// Smallest chunk worth a work item.
const MIN_CHUNK: usize = 256;

/// The lists of one consecutive range of fluid particles.
#[derive(Default)]
pub struct Chunk {
    pub begin: usize,
    pub end: usize,
    /// Fluid neighbours of particle `begin + k`: `idx[off[k]..off[k + 1]]`.
    pub off: Vec<u32>,
    pub idx: Vec<u32>,
    /// ∇W(x_i − x_j) per fluid pair (filled by the density pass).
    pub gx: Vec<f32>,
    pub gy: Vec<f32>,
    pub gz: Vec<f32>,
    /// Boundary neighbours: `bidx[boff[k]..boff[k + 1]]`.
    pub boff: Vec<u32>,
    pub bidx: Vec<u32>,
    /// V_b ∇W(x_i − x_b) per boundary pair (filled by the density pass).
    pub bgx: Vec<f32>,
    pub bgy: Vec<f32>,
    pub bgz: Vec<f32>,
}

impl Chunk {
    /// Range of fluid pairs of local particle `k`.
    #[inline(always)]
    pub fn fluid(&self, k: usize) -> std::ops::Range<usize> {
        self.off[k] as usize..self.off[k + 1] as usize
    }

    /// Range of boundary pairs of local particle `k`.
    #[inline(always)]
    pub fn boundary(&self, k: usize) -> std::ops::Range<usize> {
        self.boff[k] as usize..self.boff[k + 1] as usize
    }

    fn bytes(&self) -> usize {
        4 * (self.off.capacity()
            + self.idx.capacity()
            + self.gx.capacity()
            + self.gy.capacity()
            + self.gz.capacity()
            + self.boff.capacity()
            + self.bidx.capacity()
            + self.bgx.capacity()
            + self.bgy.capacity()
            + self.bgz.capacity())
    }
}

/// Neighbour lists of all fluid particles, by chunk.
#[derive(Default)]
pub struct NeighbourLists {
    chunks: Vec<Chunk>,
    used: usize,
}

/// Chunk ranges for `n` particles.
fn split(n: usize) -> usize {
    n.div_ceil(MIN_CHUNK).clamp(1, MAX_CHUNKS)
}

impl NeighbourLists {
    /// The chunks in use.
    pub fn chunks(&self) -> &[Chunk] {
        &self.chunks[..self.used]
    }

    pub fn chunks_mut(&mut self) -> &mut [Chunk] {
        &mut self.chunks[..self.used]
    }

    /// Total number of fluid pairs (each unordered pair counts twice).
    pub fn fluid_pairs(&self) -> usize {
        self.chunks().iter().map(|c| c.idx.len()).sum()
    }

    /// Total number of fluid–boundary pairs.
    pub fn boundary_pairs(&self) -> usize {
        self.chunks().iter().map(|c| c.bidx.len()).sum()
    }

    /// Bytes held by all chunk buffers.
    pub fn bytes(&self) -> usize {
        self.chunks.iter().map(Chunk::bytes).sum()
    }

    /// Fluid neighbours of particle `i` (after [`NeighbourLists::build`]).
    pub fn of(&self, i: usize) -> &[u32] {
        let c = self
            .chunks()
            .iter()
            .find(|c| c.begin <= i && i < c.end)
            .expect("particle index in range");
        &c.idx[c.fluid(i - c.begin)]
    }

    /// Boundary neighbours of particle `i`.
    pub fn boundary_of(&self, i: usize) -> &[u32] {
        let c = self
            .chunks()
            .iter()
            .find(|c| c.begin <= i && i < c.end)
            .expect("particle index in range");
        &c.bidx[c.boundary(i - c.begin)]
    }

    /// List, for every particle at `pos`, the particles of `grid` (built from
    /// the same `pos`) within `radius`, and, when given, the boundary
    /// particles of `boundary` (a grid and the positions it was built from).
    ///
    /// Every position must lie inside `grid`'s box (the grid build checks it).
    pub fn build(
        &mut self,
        pos: [&[f32]; 3],
        grid: &Grid,
        radius: f32,
        boundary: Option<(&Grid, [&[f32]; 3])>,
        par: &Par,
    ) {
        let n = pos[0].len();
        let nc = split(n);
        if self.chunks.len() < nc {
            self.chunks.resize_with(nc, Chunk::default);
        }
        self.used = nc;
        for (c, ch) in self.chunks[..nc].iter_mut().enumerate() {
            ch.begin = c * n / nc;
            ch.end = (c + 1) * n / nc;
        }
        let r2 = radius * radius;
        par.for_each_chunk_mut(&mut self.chunks[..nc], 1, |chs| {
            for ch in chs {
                ch.off.clear();
                ch.idx.clear();
                ch.off.push(0);
                ch.boff.clear();
                ch.bidx.clear();
                ch.boff.push(0);
                for i in ch.begin..ch.end {
                    let p = [pos[0][i], pos[1][i], pos[2][i]];
                    gather(grid, pos, p, r2, Some(i as u32), &mut ch.idx);
                    ch.off.push(ch.idx.len() as u32);
                    if let Some((bg, bpos)) = boundary {
                        gather(bg, bpos, p, r2, None, &mut ch.bidx);
                    }
                    ch.boff.push(ch.bidx.len() as u32);
                }
            }
        });
    }
}

/// Append to `out` the particles of `grid` (positions `pos`) in the 27 cells
/// around `p` with `|x_j − p|² < r2`, except `skip`.
#[inline(always)]
fn gather(grid: &Grid, pos: [&[f32]; 3], p: [f32; 3], r2: f32, skip: Option<u32>, out: &mut Vec<u32>) {
    let d = grid.dims();
    let o = grid.origin();
    let inv = 1.0 / grid.cell_size();
    let mut lo = [0usize; 3];
    let mut hi = [0usize; 3];
    for a in 0..3 {
        let f = ((p[a] - o[a]) * inv).floor();
        // A point outside the box (only possible for the boundary grid, which
        // may be smaller than the fluid's) clamps to the cells it can reach.
        let c = if f.is_finite() { f as i64 } else { return };
        let l = (c - 1).max(0);
        let h = (c + 1).min(d[a] as i64 - 1);
        if l > h {
            return;
        }
        lo[a] = l as usize;
        hi[a] = h as usize;
    }
    let sorted = grid.sorted();
    let (px, py, pz) = (pos[0], pos[1], pos[2]);
    let skip = skip.unwrap_or(u32::MAX);
    for cz in lo[2]..=hi[2] {
        for cy in lo[1]..=hi[1] {
            for cx in lo[0]..=hi[0] {
                for &j in &sorted[grid.cell_range(grid.linear([cx, cy, cz]))] {
                    let ju = j as usize;
                    let dx = px[ju] - p[0];
                    let dy = py[ju] - p[1];
                    let dz = pz[ju] - p[2];
                    if dx * dx + dy * dy + dz * dz < r2 && j != skip {
                        out.push(j);
                    }
                }
            }
        }
    }
}
