//! The fluid–wall pairs of one step in both directions, for solvers that give
//! wall samples a pressure of their own (Band, Gissler, Peer & Teschner 2018,
//! "pressure boundaries": every wall sample near the fluid carries a density
//! constraint, solved with the fluid's).
//!
//! A lattice wall sample `b` (volume `V`, see [`Boundary::add_tank`]) has the
//! density ratio `ρ_b/ρ0 = V Σ_f W_bf + V Σ_b' W_bb'` (the wall part, self
//! included, is fixed and computed once), exactly 1 next to fluid at rest on
//! the lattice. Its constraint `C_b = ρ_b/ρ0 − 1` moves only with the fluid:
//! `∂C_b/∂x_f = V ∇W(x_f − x_b) = g_fb`, the same volume-weighted gradient
//! the fluid row of `f` holds for that pair. Per step this module stores
//!
//! * fluid side, aligned with each chunk's `bidx`: the active slot of the
//!   wall sample (or [`NONE`]) and `g_fb`;
//! * wall side, for every *active* sample (a lattice sample with a fluid
//!   neighbour), compressed rows of `(f, g_fb)`, the density ratio, the
//!   Jacobi factor `α_b = −1 / Σ_f |g_fb|²` and the neighbour count.
//!
//! Samples off the lattice (Akinci volumes) are never active: they keep
//! Akinci's one-sided term only.

use super::boundary::Boundary;
use super::kernels::Kernel;
use super::neighbours::NeighbourLists;
use crate::par::Par;

/// Smallest `(Σ_f |g_fb|²)^½` of a row, relative to `|g|` of a fluid
/// particle one spacing away.
const MIN_GRADIENT: f32 = 0.02;

/// Slot of a wall pair whose sample carries no pressure.
pub const NONE: u32 = u32::MAX;

/// Fluid side of one chunk's wall pairs (aligned with its `bidx`).
#[derive(Default)]
pub struct ChunkWalls {
    /// Active slot of the pair's wall sample, or [`NONE`].
    pub slot: Vec<u32>,
    pub gx: Vec<f32>,
    pub gy: Vec<f32>,
    pub gz: Vec<f32>,
    /// `V_b W_fb` (summed into the sample's density).
    w: Vec<f32>,
}

/// Both directions of the fluid–wall pairs of one step.
#[derive(Default)]
pub struct WallPairs {
    /// Per wall sample: the fixed wall part of its density ratio (lattice
    /// samples), or a negative value (not eligible).
    rest: Vec<f32>,
    /// Per wall sample: wall neighbours within the support, self included.
    wall_count: Vec<u32>,
    /// Per wall sample: its active slot this step, or [`NONE`].
    slot_of: Vec<u32>,
    pub chunks: Vec<ChunkWalls>,
    /// Wall sample of each active slot.
    pub active: Vec<u32>,
    /// Rows of the active samples: pairs `off[s]..off[s + 1]`.
    pub off: Vec<u32>,
    pub fluid: Vec<u32>,
    pub gx: Vec<f32>,
    pub gy: Vec<f32>,
    pub gz: Vec<f32>,
    /// Density ratio `ρ_b/ρ0` per active slot.
    pub ratio: Vec<f32>,
    /// `α_b` per active slot.
    pub alpha: Vec<f32>,
    /// Fluid + wall neighbours per active slot.
    pub neighbours: Vec<u32>,
    /// Cursor per active slot while filling the rows.
    cursor: Vec<u32>,
}

impl WallPairs {
    /// The pairs of the current lists (after the density pass: the lists'
    /// `bidx` must be those of `pos`).
    pub(crate) fn build<K: Kernel>(
        &mut self,
        k: &K,
        pos: [&[f32]; 3],
        walls: &Boundary,
        lists: &NeighbourLists,
        volume: f32,
        par: &Par,
    ) {
        let nb = walls.len();
        if self.rest.len() != nb {
            self.prepare(k, walls, volume);
        }
        let bpos = walls.positions();
        let bvol = walls.volumes();
        let chunks = lists.chunks();
        self.chunks.resize_with(chunks.len(), ChunkWalls::default);
        par.for_each_chunk_mut(&mut self.chunks[..chunks.len()], 1, |c0, cws| {
            for (c, cw) in cws.iter_mut().enumerate() {
                let ch = &chunks[c0 + c];
                let np = ch.bidx.len();
                for v in [&mut cw.gx, &mut cw.gy, &mut cw.gz, &mut cw.w] {
                    v.resize(np, 0.0);
                }
                cw.slot.resize(np, NONE);
                for kk in 0..ch.end - ch.begin {
                    let i = ch.begin + kk;
                    for q in ch.boundary(kk) {
                        let b = ch.bidx[q] as usize;
                        let (dx, dy, dz) = (pos[0][i] - bpos[0][b], pos[1][i] - bpos[1][b], pos[2][i] - bpos[2][b]);
                        let r = (dx * dx + dy * dy + dz * dz).sqrt();
                        let (w, g) = k.w_and_grad(r);
                        let g = bvol[b] * g;
                        cw.gx[q] = dx * g;
                        cw.gy[q] = dy * g;
                        cw.gz[q] = dz * g;
                        cw.w[q] = bvol[b] * w;
                    }
                }
            }
        });
        // slots, in the order the fluid particles first touch the samples
        for &b in &self.active {
            self.slot_of[b as usize] = NONE;
        }
        self.active.clear();
        self.cursor.clear();
        for (ch, cw) in chunks.iter().zip(&mut self.chunks) {
            for (q, &b) in ch.bidx.iter().enumerate() {
                let b = b as usize;
                if self.rest[b] < 0.0 {
                    cw.slot[q] = NONE;
                    continue;
                }
                if self.slot_of[b] == NONE {
                    self.slot_of[b] = self.active.len() as u32;
                    self.active.push(b as u32);
                    self.cursor.push(0);
                }
                let s = self.slot_of[b];
                cw.slot[q] = s;
                self.cursor[s as usize] += 1;
            }
        }
        let na = self.active.len();
        self.off.clear();
        self.off.push(0);
        let mut total = 0u32;
        for c in &mut self.cursor {
            let n = *c;
            *c = total;
            total += n;
            self.off.push(total);
        }
        let total = total as usize;
        self.fluid.resize(total, 0);
        for v in [&mut self.gx, &mut self.gy, &mut self.gz] {
            v.resize(total, 0.0);
        }
        self.ratio.clear();
        self.ratio.extend(self.active.iter().map(|&b| self.rest[b as usize]));
        for (ch, cw) in chunks.iter().zip(&self.chunks) {
            for kk in 0..ch.end - ch.begin {
                let i = (ch.begin + kk) as u32;
                for q in ch.boundary(kk) {
                    let s = cw.slot[q];
                    if s == NONE {
                        continue;
                    }
                    let s = s as usize;
                    let at = self.cursor[s] as usize;
                    self.cursor[s] += 1;
                    self.fluid[at] = i;
                    self.gx[at] = cw.gx[q];
                    self.gy[at] = cw.gy[q];
                    self.gz[at] = cw.gz[q];
                    self.ratio[s] += cw.w[q];
                }
            }
        }
        self.alpha.clear();
        self.neighbours.clear();
        // a row whose fluid neighbours all sit at the edge of the support
        // cannot be corrected by them (α_b unbounded): no row
        let d = volume.cbrt();
        let gd = volume * d * k.grad_over_r(d).abs();
        let floor = (MIN_GRADIENT * gd) * (MIN_GRADIENT * gd);
        for s in 0..na {
            let r = self.off[s] as usize..self.off[s + 1] as usize;
            let mut sq = 0.0f32;
            for p in r.clone() {
                sq += self.gx[p] * self.gx[p] + self.gy[p] * self.gy[p] + self.gz[p] * self.gz[p];
            }
            self.alpha.push(if sq > floor { -1.0 / sq } else { 0.0 });
            self.neighbours
                .push(r.len() as u32 + self.wall_count[self.active[s] as usize]);
        }
    }

    /// The fixed wall part of every lattice sample's density ratio.
    fn prepare<K: Kernel>(&mut self, k: &K, walls: &Boundary, volume: f32) {
        let nb = walls.len();
        self.rest.clear();
        self.wall_count.clear();
        self.slot_of.clear();
        self.slot_of.resize(nb, NONE);
        self.active.clear();
        let vol = walls.volumes();
        let lattice = walls.lattice();
        let grid = walls.grid();
        for b in 0..nb {
            let (mut sum, mut n) = (0.0f32, 0u32);
            if let Some(g) = grid {
                g.for_each_within(walls.position(b), k.radius(), |_, d2| {
                    sum += k.w(d2.sqrt());
                    n += 1;
                });
            }
            let eligible = lattice[b] && (vol[b] - volume).abs() <= 1e-6 * volume;
            self.rest.push(if eligible { volume * sum } else { -1.0 });
            self.wall_count.push(n);
        }
    }

    /// Wall samples (0 before the first build).
    pub fn samples(&self) -> usize {
        self.rest.len()
    }

    /// Active slot of wall sample `b` this step, or [`NONE`].
    pub fn slot_of(&self, b: usize) -> u32 {
        self.slot_of.get(b).copied().unwrap_or(NONE)
    }

    pub fn bytes(&self) -> usize {
        4 * (self.rest.capacity()
            + self.wall_count.capacity()
            + self.slot_of.capacity()
            + self.active.capacity()
            + self.off.capacity()
            + self.fluid.capacity()
            + 3 * self.gx.capacity()
            + self.ratio.capacity()
            + self.alpha.capacity()
            + self.neighbours.capacity()
            + self.cursor.capacity())
            + self
                .chunks
                .iter()
                .map(|c| 4 * (c.slot.capacity() + 4 * c.gx.capacity()))
                .sum::<usize>()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sph::{box_lattice, CubicSpline, Dfsph, SphConfig, SphSolver};

    #[test]
    fn pairs_agree_both_ways_and_rest_density_is_one() {
        let d = 0.1;
        let par = Par::Seq;
        let mut walls = Boundary::new();
        walls.add_tank([0.0; 3], [0.6; 3], d, 2, false);
        let cfg = SphConfig::water(d, ([-0.3; 3], [0.9; 3]));
        let mut sph = SphSolver::<CubicSpline, _>::new(cfg, Dfsph::default(), walls, &par).unwrap();
        sph.add_fluid(&box_lattice([0.0; 3], [0.6, 0.3, 0.6], d), |_| [0.0; 3])
            .unwrap();
        sph.update_neighbours(&par).unwrap();
        sph.update_densities(&par);
        let mut w = WallPairs::default();
        let pos = sph.particles().positions();
        w.build(sph.kernel(), pos, sph.boundary(), sph.lists(), sph.volume(), &par);
        assert!(!w.active.is_empty());
        // fluid side: the pairs sum to the density pass's Σ_b V_b ∇W_ib
        let (mut fluid_pairs, mut fluid_sum) = (0usize, [0.0f64; 3]);
        for (ch, cw) in sph.lists().chunks().iter().zip(&w.chunks) {
            for k in 0..ch.end - ch.begin {
                let mut s = [0.0f32; 3];
                for q in ch.boundary(k) {
                    s[0] += cw.gx[q];
                    s[1] += cw.gy[q];
                    s[2] += cw.gz[q];
                    if cw.slot[q] != NONE {
                        fluid_pairs += 1;
                        fluid_sum[0] += cw.gx[q] as f64;
                        fluid_sum[1] += cw.gy[q] as f64;
                        fluid_sum[2] += cw.gz[q] as f64;
                    }
                }
                let b = [ch.bsx[k], ch.bsy[k], ch.bsz[k]];
                for a in 0..3 {
                    assert!((s[a] - b[a]).abs() <= 1e-4 * (1.0 + b[a].abs()), "{s:?} vs {b:?}");
                }
            }
        }
        // wall side: the same pairs, transposed
        assert_eq!(fluid_pairs, *w.off.last().unwrap() as usize);
        let wall_sum = [&w.gx, &w.gy, &w.gz].map(|g| g.iter().map(|&v| v as f64).sum::<f64>());
        for a in 0..3 {
            assert!((wall_sum[a] - fluid_sum[a]).abs() <= 1e-6 * (1.0 + fluid_sum[a].abs()));
        }
        // fluid at rest on the lattice: no wall sample is compressed, and the
        // floor's first layer (under the fluid, away from the edges) is at ρ0
        let bp = sph.boundary().positions();
        let mut floor = 0;
        for (s, &b) in w.active.iter().enumerate() {
            let b = b as usize;
            assert!(w.ratio[s] <= 1.0 + 1e-5, "sample {b}: {}", w.ratio[s]);
            let (x, y, z) = (bp[0][b], bp[1][b], bp[2][b]);
            if (y + 0.5 * d).abs() < 1e-4 && (0.2..0.4).contains(&x) && (0.2..0.4).contains(&z) {
                assert!((w.ratio[s] - 1.0).abs() < 1e-5, "floor sample {b}: {}", w.ratio[s]);
                assert!(w.alpha[s] < 0.0);
                floor += 1;
            }
        }
        assert!(floor > 0);
    }
}
