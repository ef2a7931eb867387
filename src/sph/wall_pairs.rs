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
//!   wall sample (or the zero slot, one past the last active one, where the
//!   sample carries no pressure) and `g_fb`;
//! * wall side, for every *active* sample (a lattice sample with a fluid
//!   neighbour), compressed rows of `(f, g_fb)`, the density ratio, the
//!   Jacobi factor `α_b = −1 / Σ_f |g_fb|²` and the neighbour count.
//!
//! Samples off the lattice (Akinci volumes) are never active: they keep
//! Akinci's one-sided term only. Nor is a lattice sample whose wall part is
//! not that of a lattice continuation: one with an off-lattice sample in
//! reach, or with a wall part above 1 (sites given twice). The fluid cannot
//! meet such a constraint (a mesh cube resting on the lattice floor lost 970
//! of its 972 fluid particles in 40 steps, `tests/sph_wall_pressure_edges.rs`).

use super::boundary::Boundary;
use super::kernels::Kernel;
use super::neighbours::NeighbourLists;
use super::shared::Out;
use crate::par::Par;

/// Smallest `(Σ_f |g_fb|²)^½` of a row, relative to `|g|` of a fluid
/// particle one spacing away.
const MIN_GRADIENT: f32 = 0.02;

/// Largest fixed wall part of an eligible sample's density ratio.
const MAX_WALL_RATIO: f32 = 1.0 + 1e-4;

/// Slot of a wall sample that carries no pressure (while building).
pub const NONE: u32 = u32::MAX;

/// Active slots per work item of the wall-side pass.
const SLOTS: usize = 256;

/// Fluid side of one chunk's wall pairs (aligned with its `bidx`).
#[derive(Default)]
pub struct ChunkWalls {
    /// Active slot of the pair's wall sample, or the zero slot
    /// ([`WallPairs::zero_slot`]).
    pub slot: Vec<u32>,
    pub gx: Vec<f32>,
    pub gy: Vec<f32>,
    pub gz: Vec<f32>,
    /// `V_b W_fb` (summed into the sample's density).
    w: Vec<f32>,
}

/// One work item of the transposition: consecutive chunks.
#[derive(Default)]
struct Group {
    /// The eligible samples the group's pairs touch, each once, in the
    /// order of their first touch.
    touched: Vec<u32>,
    /// Per wall sample: touched by the group in this build (cleared after).
    seen: Vec<bool>,
    /// Per slot (zero slot included): the group's pairs, then its cursor.
    count: Vec<u32>,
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
    groups: Vec<Group>,
    /// Wall sample of each active slot.
    pub active: Vec<u32>,
    /// Rows of the active samples: pairs `off[s]..off[s + 1]`.
    pub off: Vec<u32>,
    pub fluid: Vec<u32>,
    pub gx: Vec<f32>,
    pub gy: Vec<f32>,
    pub gz: Vec<f32>,
    /// `V_b W_fb` per wall-side pair.
    w: Vec<f32>,
    /// Density ratio `ρ_b/ρ0` per active slot.
    pub ratio: Vec<f32>,
    /// `α_b` per active slot.
    pub alpha: Vec<f32>,
    /// Fluid + wall neighbours per active slot.
    pub neighbours: Vec<u32>,
    /// Fluid particles of the lists the pairs were built from.
    particles: usize,
}

impl WallPairs {
    /// The pairs of the current lists (after the density pass: the lists'
    /// `bidx` must be those of `pos`).
    ///
    /// The transposition is a stable counting sort of the fluid-side pairs
    /// by slot, in groups of consecutive chunks (one work item each): the
    /// samples each group touches first, merged in group order, give the
    /// slots (in the order the fluid particles first touch the samples);
    /// per group and slot pair counts give each group its cursor in every
    /// row. Rows, slots and sums are the same for any number of groups, so
    /// for any thread count.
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
        let nc = chunks.len();
        self.particles = lists.particles();
        self.chunks.resize_with(nc, ChunkWalls::default);
        // groups: one on one thread, else a few per thread for balance
        let threads = par.thread_count();
        let ng = if threads > 1 { nc.min(4 * threads) } else { nc.min(1) };
        let per = nc.div_ceil(ng.max(1)).max(1);
        let ng = nc.div_ceil(per);
        self.groups.resize_with(ng, Group::default);
        let rest = &self.rest;
        let ochunks = Out::new(&mut self.chunks[..nc]);
        let ogroups = Out::new(&mut self.groups[..ng]);
        // gradients per pair, and the eligible samples each group touches
        par.for_each(ng, |g| {
            let cr = g * per..((g + 1) * per).min(nc);
            // SAFETY: group g alone owns its chunks and its entry.
            let (cws, grp) = unsafe { (ochunks.range(cr.clone()), &mut ogroups.range(g..g + 1)[0]) };
            grp.seen.resize(nb, false);
            grp.touched.clear();
            for (ch, cw) in chunks[cr].iter().zip(cws) {
                let np = ch.bidx.len();
                for v in [&mut cw.gx, &mut cw.gy, &mut cw.gz, &mut cw.w] {
                    v.resize(np, 0.0);
                }
                cw.slot.resize(np, 0);
                for kk in 0..ch.end - ch.begin {
                    let i = ch.begin + kk;
                    for q in ch.boundary(kk) {
                        let b = ch.bidx[q] as usize;
                        let (dx, dy, dz) = (pos[0][i] - bpos[0][b], pos[1][i] - bpos[1][b], pos[2][i] - bpos[2][b]);
                        let r = (dx * dx + dy * dy + dz * dz).sqrt();
                        let (w, gr) = k.w_and_grad(r);
                        let gr = bvol[b] * gr;
                        cw.gx[q] = dx * gr;
                        cw.gy[q] = dy * gr;
                        cw.gz[q] = dz * gr;
                        cw.w[q] = bvol[b] * w;
                        if rest[b] >= 0.0 && !grp.seen[b] {
                            grp.seen[b] = true;
                            grp.touched.push(b as u32);
                        }
                    }
                }
            }
            for &b in &grp.touched {
                grp.seen[b as usize] = false;
            }
        });
        // slots, in the order the fluid particles first touch the samples
        for &b in &self.active {
            self.slot_of[b as usize] = NONE;
        }
        self.active.clear();
        for grp in &self.groups[..ng] {
            for &b in &grp.touched {
                if self.slot_of[b as usize] == NONE {
                    self.slot_of[b as usize] = self.active.len() as u32;
                    self.active.push(b);
                }
            }
        }
        let na = self.active.len();
        let zero = na as u32;
        // fluid side: the slot of every pair; pairs per group and slot
        let slot_of = &self.slot_of;
        let ochunks = Out::new(&mut self.chunks[..nc]);
        let ogroups = Out::new(&mut self.groups[..ng]);
        par.for_each(ng, |g| {
            let cr = g * per..((g + 1) * per).min(nc);
            // SAFETY: as above.
            let (cws, grp) = unsafe { (ochunks.range(cr.clone()), &mut ogroups.range(g..g + 1)[0]) };
            grp.count.clear();
            grp.count.resize(na + 1, 0);
            for (ch, cw) in chunks[cr].iter().zip(cws) {
                for (q, &b) in ch.bidx.iter().enumerate() {
                    // the zero slot: the pair sums need no branch
                    let s = if rest[b as usize] < 0.0 {
                        zero
                    } else {
                        slot_of[b as usize]
                    };
                    cw.slot[q] = s;
                    grp.count[s as usize] += 1;
                }
            }
        });
        // row offsets, and each group's cursor in every row
        self.off.clear();
        self.off.push(0);
        let mut total = 0u32;
        for s in 0..na {
            for grp in &mut self.groups[..ng] {
                let n = grp.count[s];
                grp.count[s] = total;
                total += n;
            }
            self.off.push(total);
        }
        let total = total as usize;
        self.fluid.resize(total, 0);
        for v in [&mut self.gx, &mut self.gy, &mut self.gz, &mut self.w] {
            v.resize(total, 0.0);
        }
        // wall side: every group writes its pairs at its cursors
        let (ofluid, ogx, ogy, ogz, ow) = (
            Out::new(&mut self.fluid),
            Out::new(&mut self.gx),
            Out::new(&mut self.gy),
            Out::new(&mut self.gz),
            Out::new(&mut self.w),
        );
        let cws = &self.chunks[..nc];
        let ogroups = Out::new(&mut self.groups[..ng]);
        par.for_each(ng, |g| {
            let cr = g * per..((g + 1) * per).min(nc);
            // SAFETY: group g alone owns its entry.
            let grp = unsafe { &mut ogroups.range(g..g + 1)[0] };
            for (ch, cw) in chunks[cr.clone()].iter().zip(&cws[cr]) {
                for kk in 0..ch.end - ch.begin {
                    let i = (ch.begin + kk) as u32;
                    for q in ch.boundary(kk) {
                        let s = cw.slot[q];
                        if s == zero {
                            continue;
                        }
                        let at = grp.count[s as usize] as usize;
                        grp.count[s as usize] += 1;
                        // SAFETY: `at` lies in this group's part of row s
                        // (the cursors above), which no other group writes.
                        unsafe {
                            ofluid.set(at, i);
                            ogx.set(at, cw.gx[q]);
                            ogy.set(at, cw.gy[q]);
                            ogz.set(at, cw.gz[q]);
                            ow.set(at, cw.w[q]);
                        }
                    }
                }
            }
        });
        // per row: density ratio (wall part + fluid part, in fluid order),
        // α_b and the neighbour count. A row whose fluid neighbours all sit
        // at the edge of the support cannot be corrected by them (α_b
        // unbounded): no row.
        for v in [&mut self.ratio, &mut self.alpha] {
            v.resize(na, 0.0);
        }
        self.neighbours.resize(na, 0);
        let d = volume.cbrt();
        let gd = volume * d * k.grad_over_r(d).abs();
        let floor = (MIN_GRADIENT * gd) * (MIN_GRADIENT * gd);
        let (oratio, oalpha, onb) = (
            Out::new(&mut self.ratio),
            Out::new(&mut self.alpha),
            Out::new(&mut self.neighbours),
        );
        let (active, off, wall_count) = (&self.active, &self.off, &self.wall_count);
        let (gx, gy, gz, ww) = (&self.gx, &self.gy, &self.gz, &self.w);
        let items = na.div_ceil(SLOTS);
        par.for_each(items, |c| {
            let sr = c * SLOTS..((c + 1) * SLOTS).min(na);
            // SAFETY: disjoint slot ranges per work item.
            let (ra, al, nn) = unsafe {
                (
                    oratio.range(sr.clone()),
                    oalpha.range(sr.clone()),
                    onb.range(sr.clone()),
                )
            };
            for (k, s) in sr.enumerate() {
                let r = off[s] as usize..off[s + 1] as usize;
                let b = active[s] as usize;
                let (mut rho, mut sq) = (rest[b], 0.0f32);
                for p in r.clone() {
                    rho += ww[p];
                    sq += gx[p] * gx[p] + gy[p] * gy[p] + gz[p] * gz[p];
                }
                ra[k] = rho;
                al[k] = if sq > floor { -1.0 / sq } else { 0.0 };
                nn[k] = r.len() as u32 + wall_count[b];
            }
        });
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
            let (mut sum, mut n, mut mixed) = (0.0f32, 0u32, false);
            if let Some(g) = grid {
                g.for_each_within(walls.position(b), k.radius(), |j, d2| {
                    sum += k.w(d2.sqrt());
                    n += 1;
                    mixed |= !lattice[j as usize];
                });
            }
            // the wall part must be that of a lattice continuation: no
            // off-lattice sample in reach, and not above 1 (overlapping
            // lattice sites), else the row cannot be met by the fluid
            let eligible =
                lattice[b] && (vol[b] - volume).abs() <= 1e-6 * volume && !mixed && volume * sum <= MAX_WALL_RATIO;
            self.rest.push(if eligible { volume * sum } else { -1.0 });
            self.wall_count.push(n);
        }
    }

    /// The slot of the pairs whose sample carries no pressure: one past the
    /// last active slot (a solver keeps a 0 stiffness there).
    pub fn zero_slot(&self) -> u32 {
        self.active.len() as u32
    }

    /// Fluid particles of the last build (every fluid index of a row is below).
    pub fn particles(&self) -> usize {
        self.particles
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
            + self.w.capacity())
            + self
                .groups
                .iter()
                .map(|g| 4 * (g.touched.capacity() + g.count.capacity()) + g.seen.capacity())
                .sum::<usize>()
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
                    if cw.slot[q] != w.zero_slot() {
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

    /// The transposition in groups (two threads: here one per chunk) gives the
    /// rows, slots and sums of a plain serial transposition bit for bit, and
    /// the pairs of off-lattice samples go to the zero slot.
    #[test]
    fn grouped_transposition_equals_serial() {
        let d = 0.05;
        let mut walls = Boundary::new();
        walls.add_tank([0.0; 3], [0.8, 0.6, 0.6], d, 2, false);
        // an off-lattice plate inside the fluid: no rows, zero slot
        let plate: Vec<[f32; 3]> = (0..4)
            .flat_map(|i| (0..4).map(move |k| [0.23 + 0.1 * i as f32, 0.17, 0.21 + 0.1 * k as f32]))
            .collect();
        walls.add_points(&plate, &vec![[0.0, 1.0, 0.0]; plate.len()]);
        let cfg = SphConfig::water(d, ([-0.3; 3], [1.1, 0.9, 0.9]));
        let par = Par::Seq;
        let mut sph = SphSolver::<CubicSpline, _>::new(cfg, Dfsph::default(), walls, &par).unwrap();
        sph.add_fluid(&box_lattice([0.0; 3], [0.8, 0.4, 0.6], d), |_| [0.0; 3])
            .unwrap();
        sph.update_neighbours(&par).unwrap();
        sph.update_densities(&par);
        assert!(sph.lists().chunks().len() >= 4, "{} chunks", sph.lists().chunks().len());
        let pos = sph.particles().positions();
        let build = |par: &Par| {
            let mut w = WallPairs::default();
            w.build(sph.kernel(), pos, sph.boundary(), sph.lists(), sph.volume(), par);
            w
        };
        let seq = build(&Par::Seq);
        let two = build(&Par::threads(2).unwrap());
        // the serial transposition, from the fluid side of `seq`
        let (mut active, mut slot_of) = (Vec::new(), vec![NONE; sph.boundary().len()]);
        let mut rows: Vec<Vec<(u32, [u32; 3], u32)>> = Vec::new();
        let mut zero_pairs = 0;
        for (ch, cw) in sph.lists().chunks().iter().zip(&seq.chunks) {
            for k in 0..ch.end - ch.begin {
                for q in ch.boundary(k) {
                    let b = ch.bidx[q] as usize;
                    if seq.rest[b] < 0.0 {
                        assert_eq!(cw.slot[q], seq.zero_slot());
                        zero_pairs += 1;
                        continue;
                    }
                    if slot_of[b] == NONE {
                        slot_of[b] = active.len() as u32;
                        active.push(b as u32);
                        rows.push(Vec::new());
                    }
                    assert_eq!(cw.slot[q], slot_of[b]);
                    let g = [cw.gx[q], cw.gy[q], cw.gz[q]].map(f32::to_bits);
                    rows[slot_of[b] as usize].push(((ch.begin + k) as u32, g, cw.w[q].to_bits()));
                }
            }
        }
        assert!(zero_pairs > 0);
        for w in [&seq, &two] {
            assert_eq!(w.active, active);
            assert_eq!(w.off.len(), active.len() + 1);
            for (s, row) in rows.iter().enumerate() {
                let r = w.off[s] as usize..w.off[s + 1] as usize;
                let got: Vec<_> = r
                    .clone()
                    .map(|p| {
                        (
                            w.fluid[p],
                            [w.gx[p], w.gy[p], w.gz[p]].map(f32::to_bits),
                            w.w[p].to_bits(),
                        )
                    })
                    .collect();
                assert_eq!(&got, row, "row {s}");
                let ratio = row
                    .iter()
                    .fold(w.rest[active[s] as usize], |a, p| a + f32::from_bits(p.2));
                assert_eq!(w.ratio[s].to_bits(), ratio.to_bits());
            }
            assert_eq!(
                w.alpha.iter().map(|a| a.to_bits()).collect::<Vec<_>>(),
                seq.alpha.iter().map(|a| a.to_bits()).collect::<Vec<_>>()
            );
            assert_eq!(w.neighbours, seq.neighbours);
            for (a, b) in w.chunks.iter().zip(&seq.chunks) {
                assert_eq!(a.slot, b.slot);
            }
        }
    }
}
