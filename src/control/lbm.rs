//! Control on the lattice (paper §3.2–3.3 on LBM, §4): control particles are
//! rasterized onto the lattice with early-reject bounds, and the resulting
//! velocity change enters the collision as the equilibrium velocity shift
//! (eq. 8, `f_eq(ρ, v')`) through the solver's per-cell force field.
//!
//! One [`LbmControl::update`] (every `interval` steps; forces are held in
//! between):
//!
//! 1. **evaluate** each set's time track at the current step;
//! 2. **bin**: each particle's kernel bounding box (cells within `h` per axis)
//!    is tested against the `8³` blocks of the lattice ([`super::raster`]); a
//!    counting sort gives each block the particles that reach it. Blocks no
//!    kernel reaches are never touched again this update;
//! 3. **sample** the fluid (velocity, fill fraction, density) of the reached
//!    blocks, row by row at memory speed;
//! 4. **gather** per control particle: coverage `α_i` (eq. 4, `V_e` = fill
//!    fraction, one cell of volume 1) and filtered velocity
//!    `ṽ_i = Σ V_e W v(e) / Σ V_e W` (§3.3, fill-weighted);
//! 5. **scatter** per reached block: the element sums of
//!    [`super::forces`] from the particles binned to it, rows outside `h`
//!    skipped; the velocity change of eqs. 6, 7, 9 per cell, divided over
//!    the interval, becomes the cell's force `ρ Δv / N` on top of gravity
//!    (faded inside attraction zones when asked). Only liquid cells (fluid
//!    and interface, as in the paper authors' solver) are controlled: blocks
//!    and rows without liquid are skipped like those no kernel reaches, and
//!    a cell that fills between updates moves under gravity alone until the
//!    next one. Blocks reached last update but not now get gravity back.
//!
//! Units are lattice units: positions in cells (cell `(x, y, z)` has its
//! centre at `x + ½`, as for tracers), time in steps, velocities in cells
//! per step, `w_a` in cells/step², `w_v` per step. Memory: the solver's
//! force field (3 planes), plus the samples of reached blocks and the bins;
//! a run without control sets builds none of it.

use super::config::{ControlConfig, ControlStats};
use super::error::ControlError;
use super::forces::{element_change, Combined, SetForce, Sums};
use super::raster::{gather_row, scatter_row, Emitter, RowParticle, RowSample, ScatterAcc, BLOCK, BLOCK_CELLS};
use super::set::ControlSet;
use crate::lbm::lattice::cell;
use crate::lbm::LbmSolver;
use crate::par::Par;

mod checkpoint;
mod reference;

pub use checkpoint::HeldState;

const NONE: u32 = u32::MAX;

/// Run `f` compiled for AVX2 + FMA when the machine has them (pulp's V3
/// level), else as it is: the 8-lane loops of the row kernels inlined into
/// it then become single 256-bit operations instead of pairs of SSE2 ones.
/// (AVX-512 brings nothing to 8-lane rows.)
#[inline(always)]
fn avx2<R>(f: impl FnOnce() -> R) -> R {
    match pulp::x86::V3::try_new() {
        Some(v3) => v3.vectorize(f),
        None => f(),
    }
}
/// Sample planes per block: u_x, u_y, u_z, fill, ρ.
const SAMPLE_PLANES: usize = 5;
const SLOT: usize = SAMPLE_PLANES * BLOCK_CELLS;

/// Particles binned to blocks for one set.
#[derive(Default)]
struct Bins {
    active: bool,
    /// Inclusive cell box `[lo; 3], [hi; 3]` per particle (empty when lo > hi).
    boxes: Vec<[i32; 6]>,
    start: Vec<u32>,
    items: Vec<u32>,
}

#[derive(Clone, Copy)]
struct SyncPtr<T>(*mut T);
unsafe impl<T> Send for SyncPtr<T> {}
unsafe impl<T> Sync for SyncPtr<T> {}
impl<T> SyncPtr<T> {
    fn get(self) -> *mut T {
        self.0
    }
}

/// The control layer of an LBM run.
pub struct LbmControl {
    pub config: ControlConfig,
    sets: Vec<ControlSet>,
    size: [usize; 3],
    nb: [usize; 3],
    gravity: [f32; 3],
    bins: Vec<Bins>,
    cursor: Vec<u32>,
    slot: Vec<u32>,
    active: Vec<u32>,
    was_active: Vec<u32>,
    sample: Vec<f32>,
    per_block: Vec<[f64; 3]>,
    /// Per reached block: bit `ly + 8 lz` set when that row holds liquid.
    rows: Vec<u64>,
    /// Per block: its cells hold control forces (else gravity alone).
    forced: Vec<bool>,
    gathered: Vec<[f32; 4]>,
    pub stats: ControlStats,
}

fn cell_box(p: [f32; 3], h: f32, size: [usize; 3]) -> [i32; 6] {
    let mut b = [0, 0, 0, -1, -1, -1];
    if p.iter().any(|c| !c.is_finite()) {
        return b;
    }
    for a in 0..3 {
        let lo = (p[a] - h - 0.5).ceil().max(0.0);
        let hi = (p[a] + h - 0.5).floor().min(size[a] as f32 - 1.0);
        if lo > hi {
            return [0, 0, 0, -1, -1, -1];
        }
        b[a] = lo as i32;
        b[3 + a] = hi as i32;
    }
    b
}

fn is_empty(b: &[i32; 6]) -> bool {
    b[0] > b[3] || b[1] > b[4] || b[2] > b[5]
}

impl LbmControl {
    /// Control over `lbm` with `sets`.
    ///
    /// # Errors
    /// [`ControlError::Config`] for a bad configuration or a lattice built
    /// without a force field.
    pub fn new(sets: Vec<ControlSet>, config: ControlConfig, lbm: &LbmSolver) -> Result<Self, ControlError> {
        config.validate()?;
        if !lbm.config().force_field {
            return Err(ControlError::Config(
                "the lattice has no force field: build it with `LbmConfig { force_field: true, .. }`".into(),
            ));
        }
        let size = lbm.dims().size();
        let nb = size.map(|n| n.div_ceil(BLOCK));
        let blocks = nb[0] * nb[1] * nb[2];
        Ok(Self {
            config,
            bins: sets.iter().map(|_| Bins::default()).collect(),
            sets,
            size,
            nb,
            gravity: lbm.config().body_force,
            cursor: Vec::new(),
            slot: vec![NONE; blocks],
            active: Vec::new(),
            was_active: Vec::new(),
            sample: Vec::new(),
            per_block: Vec::new(),
            rows: Vec::new(),
            forced: vec![false; blocks],
            gathered: Vec::new(),
            stats: ControlStats {
                blocks_total: blocks,
                ..ControlStats::default()
            },
        })
    }

    pub fn sets(&self) -> &[ControlSet] {
        &self.sets
    }

    pub fn sets_mut(&mut self) -> &mut [ControlSet] {
        &mut self.sets
    }

    /// Is a force update due before step `step`?
    pub fn due(&self, step: u64) -> bool {
        step % self.config.interval == 0
    }

    /// Bytes held by the control layer (sets, bins, samples), not counting
    /// the solver's force field.
    pub fn bytes(&self) -> usize {
        self.sets.iter().map(ControlSet::bytes).sum::<usize>()
            + self
                .bins
                .iter()
                .map(|b| b.boxes.capacity() * 24 + (b.start.capacity() + b.items.capacity()) * 4)
                .sum::<usize>()
            + self.sample.capacity() * 4
            + (self.slot.capacity() + self.active.capacity() + self.was_active.capacity() + self.cursor.capacity()) * 4
            + self.gathered.capacity() * 16
            + self.per_block.capacity() * 24
            + self.forced.capacity()
            + self.rows.capacity() * 8
    }

    fn block_coords(&self, b: usize) -> [usize; 3] {
        [
            b % self.nb[0],
            (b / self.nb[0]) % self.nb[1],
            b / (self.nb[0] * self.nb[1]),
        ]
    }

    /// Recompute the control forces for the solver's current step (see the module docs).
    pub fn update(&mut self, lbm: &mut LbmSolver, par: &Par) {
        let t = lbm.time() as f64;
        let t0 = std::time::Instant::now();
        self.bin(t);
        let t1 = std::time::Instant::now();
        self.sample(lbm, par);
        let t2 = std::time::Instant::now();
        self.gather(par);
        let t3 = std::time::Instant::now();
        self.scatter(lbm, par);
        let t4 = std::time::Instant::now();
        for (k, (a, b)) in [(t0, t1), (t1, t2), (t2, t3), (t3, t4)].into_iter().enumerate() {
            self.stats.phase_seconds[k] += (b - a).as_secs_f64();
        }
        self.stats.updates += 1;
    }

    /// Steps 1–2: evaluate tracks, bin particles to blocks, choose the reached blocks.
    fn bin(&mut self, t: f64) {
        let blocks = self.slot.len();
        self.slot.fill(NONE);
        std::mem::swap(&mut self.active, &mut self.was_active);
        self.active.clear();
        for (set, bins) in self.sets.iter_mut().zip(&mut self.bins) {
            bins.active = set.evaluate(t);
            if !bins.active {
                continue;
            }
            let h = set.kernel().radius();
            bins.boxes.clear();
            let everything = [
                0,
                0,
                0,
                self.size[0] as i32 - 1,
                self.size[1] as i32 - 1,
                self.size[2] as i32 - 1,
            ];
            let reject = self.config.early_reject;
            bins.boxes.extend((0..set.len()).map(|i| {
                let p = [set.x[i], set.y[i], set.z[i]];
                match reject {
                    true => cell_box(p, h, self.size),
                    false if p.iter().all(|c| c.is_finite()) => everything,
                    false => cell_box(p, h, self.size),
                }
            }));
            bins.start.clear();
            bins.start.resize(blocks + 1, 0);
            let nb = self.nb;
            let block_range = |b: &[i32; 6]| {
                let lo = [0, 1, 2].map(|a| b[a] as usize / BLOCK);
                let hi = [0, 1, 2].map(|a| b[3 + a] as usize / BLOCK);
                (lo, hi)
            };
            for b in bins.boxes.iter().filter(|b| !is_empty(b)) {
                let (lo, hi) = block_range(b);
                for bz in lo[2]..=hi[2] {
                    for by in lo[1]..=hi[1] {
                        for bx in lo[0]..=hi[0] {
                            bins.start[bx + nb[0] * (by + nb[1] * bz) + 1] += 1;
                        }
                    }
                }
            }
            for k in 0..blocks {
                bins.start[k + 1] += bins.start[k];
            }
            self.cursor.clear();
            self.cursor.extend_from_slice(&bins.start[..blocks]);
            bins.items.resize(bins.start[blocks] as usize, 0);
            for (i, b) in bins.boxes.iter().enumerate().filter(|(_, b)| !is_empty(b)) {
                let (lo, hi) = block_range(b);
                for bz in lo[2]..=hi[2] {
                    for by in lo[1]..=hi[1] {
                        for bx in lo[0]..=hi[0] {
                            let c = &mut self.cursor[bx + nb[0] * (by + nb[1] * bz)];
                            bins.items[*c as usize] = i as u32;
                            *c += 1;
                        }
                    }
                }
            }
            for b in 0..blocks {
                if bins.start[b + 1] > bins.start[b] && self.slot[b] == NONE {
                    self.slot[b] = self.active.len() as u32;
                    self.active.push(b as u32);
                }
            }
        }
        self.stats.blocks_visited = self.active.len();
        self.stats.particles = self
            .sets
            .iter()
            .zip(&self.bins)
            .filter(|(_, b)| b.active)
            .map(|(s, _)| s.len())
            .sum();
    }

    /// Step 3: which rows of the reached blocks hold liquid, then velocity,
    /// fill and density of those rows (rows without liquid are neither
    /// sampled nor read again this update).
    fn sample(&mut self, lbm: &LbmSolver, par: &Par) {
        let (active, nb, size) = (&self.active, self.nb, self.size);
        let lat = lbm.lattice();
        let origin = move |b: usize| [b % nb[0], (b / nb[0]) % nb[1], b / (nb[0] * nb[1])].map(|c| c * BLOCK);
        self.rows.clear();
        self.rows.resize(active.len(), 0);
        par.for_each_chunk_mut(&mut self.rows, 16, |first, masks| {
            for (k, m) in masks.iter_mut().enumerate() {
                let o = origin(active[first + k] as usize);
                let x1 = (o[0] + BLOCK).min(size[0]);
                for r in 0..BLOCK * BLOCK {
                    let (y, z) = (o[1] + r % BLOCK, o[2] + r / BLOCK);
                    if y >= size[1] || z >= size[2] {
                        continue;
                    }
                    let first = lat.dims.interior(o[0], y, z);
                    let row = &lat.flags[first..first + (x1 - o[0])];
                    if row.iter().fold(false, |a, &f| a | cell::is_liquid(cell::kind(f))) {
                        *m |= 1 << r;
                    }
                }
            }
        });
        let n = active.len() * SLOT;
        if self.sample.len() < n {
            self.sample.resize(n, 0.0);
        }
        let rows = &self.rows;
        par.for_each_chunk_mut(&mut self.sample[..n], SLOT, |first, s| {
            let slot = first / SLOT;
            let mask = rows[slot];
            if mask == 0 {
                return;
            }
            let o = origin(active[slot] as usize);
            let x1 = (o[0] + BLOCK).min(size[0]);
            for r in (0..BLOCK * BLOCK).filter(|r| mask >> r & 1 == 1) {
                let row = BLOCK * r;
                if x1 - o[0] == BLOCK {
                    let mut m = [[0.0f32; BLOCK]; 5];
                    lbm.row_moments8(o[0], o[1] + r % BLOCK, o[2] + r / BLOCK, &mut m);
                    for (p, lanes) in m.iter().enumerate() {
                        s[p * BLOCK_CELLS + row..][..BLOCK].copy_from_slice(lanes);
                    }
                    continue;
                }
                for l in 0..BLOCK {
                    for p in 0..4 {
                        s[p * BLOCK_CELLS + row + l] = 0.0;
                    }
                    s[4 * BLOCK_CELLS + row + l] = 1.0;
                }
                lbm.visit_row(
                    o[0],
                    x1,
                    o[1] + r % BLOCK,
                    o[2] + r / BLOCK,
                    |x, _kind, rho, u, fill| {
                        let c = row + x - o[0];
                        s[c] = u[0];
                        s[BLOCK_CELLS + c] = u[1];
                        s[2 * BLOCK_CELLS + c] = u[2];
                        s[3 * BLOCK_CELLS + c] = fill;
                        if fill > 0.0 {
                            s[4 * BLOCK_CELLS + c] = rho;
                        }
                    },
                );
            }
        });
    }

    /// Step 4: coverage α_i and filtered velocity ṽ_i of each control particle.
    fn gather(&mut self, par: &Par) {
        let mut covered = 0usize;
        let mut coverage = 0.0f64;
        let mut counted = 0usize;
        for (set, bins) in self.sets.iter_mut().zip(&self.bins) {
            if !bins.active {
                continue;
            }
            let n = set.len();
            self.gathered.clear();
            self.gathered.resize(n, [0.0; 4]);
            let (k, sample, slot, nb, rows) = (*set.kernel(), &self.sample, &self.slot, self.nb, &self.rows);
            let reject = self.config.early_reject;
            let (x, y, z) = (&set.x, &set.y, &set.z);
            par.for_each_chunk_mut(&mut self.gathered, 256, |first, out| {
                avx2(
                    #[inline(always)]
                    move || {
                        for (j, o) in out.iter_mut().enumerate() {
                            let i = first + j;
                            let bx = &bins.boxes[i];
                            if is_empty(bx) {
                                continue;
                            }
                            let p = [x[i], y[i], z[i]];
                            let mut acc = [[0.0f32; BLOCK]; 4];
                            for bz in bx[2] as usize / BLOCK..=bx[5] as usize / BLOCK {
                                for by in bx[1] as usize / BLOCK..=bx[4] as usize / BLOCK {
                                    for bxx in bx[0] as usize / BLOCK..=bx[3] as usize / BLOCK {
                                        let b = bxx + nb[0] * (by + nb[1] * bz);
                                        let mask = rows[slot[b] as usize];
                                        if mask == 0 {
                                            continue; // no liquid in the block
                                        }
                                        let s = &sample[slot[b] as usize * SLOT..][..SLOT];
                                        let o3 = [bxx, by, bz].map(|c| c * BLOCK);
                                        let x0 = p[0] - (o3[0] as f32 + 0.5);
                                        for cz in (bx[2] as usize).max(o3[2])..=(bx[5] as usize).min(o3[2] + BLOCK - 1)
                                        {
                                            let dz = cz as f32 + 0.5 - p[2];
                                            for cy in
                                                (bx[1] as usize).max(o3[1])..=(bx[4] as usize).min(o3[1] + BLOCK - 1)
                                            {
                                                let dy = cy as f32 + 0.5 - p[1];
                                                let dyz2 = dy * dy + dz * dz;
                                                if reject && dyz2 >= k.radius2() {
                                                    continue;
                                                }
                                                let r = (cy - o3[1]) + BLOCK * (cz - o3[2]);
                                                if mask >> r & 1 == 0 {
                                                    continue;
                                                }
                                                let row = BLOCK * r;
                                                let lane = |pl: usize| -> &[f32; BLOCK] {
                                                    s[pl * BLOCK_CELLS + row..][..BLOCK].try_into().unwrap()
                                                };
                                                let rs = RowSample {
                                                    u: [lane(0), lane(1), lane(2)],
                                                    fill: lane(3),
                                                };
                                                gather_row(&k, RowParticle { x0, dyz2 }, &rs, &mut acc);
                                            }
                                        }
                                    }
                                }
                            }
                            *o = [0, 1, 2, 3].map(|c| acc[c].iter().sum());
                        }
                    },
                )
            });
            for (i, g) in self.gathered.iter().enumerate() {
                set.alpha[i] = 1.0 - g[0].min(1.0);
                if g[0] > 0.0 {
                    set.tx[i] = g[1] / g[0];
                    set.ty[i] = g[2] / g[0];
                    set.tz[i] = g[3] / g[0];
                } else {
                    // No fluid within h: ṽ_i = v_i, so the particle asks for no velocity change.
                    set.tx[i] = set.vx[i];
                    set.ty[i] = set.vy[i];
                    set.tz[i] = set.vz[i];
                }
                covered += usize::from(set.alpha[i] < 0.1);
                coverage += 1.0 - set.alpha[i] as f64;
            }
            counted += n;
        }
        let share = |x: f64| if counted > 0 { x / counted as f64 } else { 0.0 };
        self.stats.covered_share = share(covered as f64);
        self.stats.mean_coverage = share(coverage);
    }

    /// Step 5: per reached block, the element sums and the cell forces.
    fn scatter(&mut self, lbm: &mut LbmSolver, par: &Par) {
        let d = lbm.dims();
        let Some(field) = lbm.force_field_mut() else {
            return;
        };
        let fp = field.map(|f| SyncPtr(f.as_mut_ptr()));
        let g = self.gravity;
        // Blocks reached last time but not now: back to gravity alone.
        for &b in &self.was_active {
            if self.slot[b as usize] != NONE || !self.forced[b as usize] {
                continue;
            }
            self.forced[b as usize] = false;
            let o = self.block_coords(b as usize).map(|c| c * BLOCK);
            for z in o[2]..(o[2] + BLOCK).min(self.size[2]) {
                for y in o[1]..(o[1] + BLOCK).min(self.size[1]) {
                    for x in o[0]..(o[0] + BLOCK).min(self.size[0]) {
                        let idx = d.interior(x, y, z);
                        for a in 0..3 {
                            // SAFETY: idx is an interior cell of the padded planes; no other writer runs.
                            unsafe { *fp[a].get().add(idx) = g[a] };
                        }
                    }
                }
            }
        }
        self.per_block.clear();
        self.per_block.resize(self.active.len(), [0.0; 3]);
        let pb = SyncPtr(self.per_block.as_mut_ptr());
        let this = &*self;
        let span = this.config.interval as f32;
        par.for_each(this.active.len(), |s_idx| {
            avx2(
                #[inline(always)]
                move || {
                    let b = this.active[s_idx] as usize;
                    let o = this.block_coords(b).map(|c| c * BLOCK);
                    let sample = &this.sample[s_idx * SLOT..][..SLOT];
                    let mask = this.rows[s_idx];
                    if mask == 0 {
                        // No liquid: gravity alone, written only if forces were there.
                        if this.forced[b] {
                            for z in o[2]..(o[2] + BLOCK).min(this.size[2]) {
                                for y in o[1]..(o[1] + BLOCK).min(this.size[1]) {
                                    for x in o[0]..(o[0] + BLOCK).min(this.size[0]) {
                                        let idx = d.interior(x, y, z);
                                        for a in 0..3 {
                                            // SAFETY: each block's cells are written by this block's item only.
                                            unsafe { *fp[a].get().add(idx) = g[a] };
                                        }
                                    }
                                }
                            }
                        }
                        return;
                    }
                    let mut comb = [Combined::default(); BLOCK_CELLS];
                    let mut chi_all = [0.0f32; BLOCK_CELLS];
                    let mut t_all = [[0.0f32; 3]; BLOCK_CELLS];
                    let mut chi_att = [0.0f32; BLOCK_CELLS];
                    let mut acc: [[ScatterAcc; BLOCK]; BLOCK] = [[[[0.0; BLOCK]; 10]; BLOCK]; BLOCK];
                    for (set, bins) in this.sets.iter().zip(&this.bins) {
                        if !bins.active || mask == 0 {
                            continue;
                        }
                        let list = &bins.items[bins.start[b] as usize..bins.start[b + 1] as usize];
                        if list.is_empty() {
                            continue;
                        }
                        for plane in acc.iter_mut().flatten() {
                            *plane = [[0.0; BLOCK]; 10];
                        }
                        let k = *set.kernel();
                        let force = SetForce {
                            w_a: set.params.w_a * set.strength(),
                            w_v: set.params.w_v * set.strength(),
                        };
                        let attract = force.w_a != 0.0;
                        for &i in list {
                            let i = i as usize;
                            let bx = &bins.boxes[i];
                            let p = [set.x[i], set.y[i], set.z[i]];
                            let x0 = p[0] - (o[0] as f32 + 0.5);
                            let mut e = Emitter {
                                weight: set.volume() * set.influence[i],
                                v: [set.vx[i], set.vy[i], set.vz[i]],
                                t: [set.tx[i], set.ty[i], set.tz[i]],
                                alpha: set.alpha[i],
                                dy: 0.0,
                                dz: 0.0,
                            };
                            let attract = attract && e.alpha > 0.0;
                            for cz in (bx[2] as usize).max(o[2])..=(bx[5] as usize).min(o[2] + BLOCK - 1) {
                                e.dz = p[2] - (cz as f32 + 0.5);
                                for cy in (bx[1] as usize).max(o[1])..=(bx[4] as usize).min(o[1] + BLOCK - 1) {
                                    e.dy = p[1] - (cy as f32 + 0.5);
                                    let dyz2 = e.dy * e.dy + e.dz * e.dz;
                                    if this.config.early_reject && dyz2 >= k.radius2() {
                                        continue;
                                    }
                                    if mask >> ((cy - o[1]) + BLOCK * (cz - o[2])) & 1 == 0 {
                                        continue; // no liquid in the row
                                    }
                                    scatter_row(
                                        &k,
                                        RowParticle { x0, dyz2 },
                                        &e,
                                        attract,
                                        &mut acc[cz - o[2]][cy - o[1]],
                                    );
                                }
                            }
                        }
                        for lz in 0..BLOCK {
                            for ly in 0..BLOCK {
                                let a = &acc[lz][ly];
                                for l in 0..BLOCK {
                                    let chi = a[0][l];
                                    if !(chi > 0.0) {
                                        continue;
                                    }
                                    let c = l + BLOCK * (ly + BLOCK * lz);
                                    let sums = Sums {
                                        chi,
                                        v: [a[1][l], a[2][l], a[3][l]],
                                        t: [a[4][l], a[5][l], a[6][l]],
                                        a: [a[7][l], a[8][l], a[9][l]],
                                    };
                                    let fill = sample[3 * BLOCK_CELLS + c];
                                    if !(fill > 0.0) {
                                        continue; // only liquid cells are controlled
                                    }
                                    let v_e = [sample[c], sample[BLOCK_CELLS + c], sample[2 * BLOCK_CELLS + c]];
                                    let ch = element_change(
                                        &sums,
                                        v_e,
                                        this.config.mode,
                                        force,
                                        span,
                                        this.config.attraction_speed,
                                    );
                                    comb[c].add(&ch);
                                    chi_all[c] += chi;
                                    for q in 0..3 {
                                        t_all[c][q] += sums.t[q];
                                    }
                                    if force.w_a > 0.0 {
                                        chi_att[c] += chi;
                                    }
                                }
                            }
                        }
                    }
                    let mut energy = 0.0f64;
                    let mut cells = 0.0f64;
                    for lz in 0..BLOCK.min(this.size[2] - o[2]) {
                        for ly in 0..BLOCK.min(this.size[1] - o[1]) {
                            if mask >> (ly + BLOCK * lz) & 1 == 0 && !this.forced[b] {
                                continue; // a row without liquid that holds gravity already
                            }
                            for l in 0..BLOCK.min(this.size[0] - o[0]) {
                                let c = l + BLOCK * (ly + BLOCK * lz);
                                let total = comb[c].total();
                                let rho = sample[4 * BLOCK_CELLS + c];
                                let keep = if this.config.fade_gravity {
                                    1.0 - chi_att[c].min(1.0)
                                } else {
                                    1.0
                                };
                                let idx = d.interior(o[0] + l, o[1] + ly, o[2] + lz);
                                for a in 0..3 {
                                    let f = rho * total[a] / span + g[a] * keep;
                                    // SAFETY: each block's cells are written by this block's item only.
                                    unsafe { *fp[a].get().add(idx) = f };
                                }
                                let fill = sample[3 * BLOCK_CELLS + c];
                                if this.config.measure && chi_all[c] > 0.0 && fill > 0.0 {
                                    let mut e2 = 0.0f32;
                                    for q in 0..3 {
                                        let hp = sample[q * BLOCK_CELLS + c] - t_all[c][q] / chi_all[c];
                                        e2 += hp * hp;
                                    }
                                    energy += 0.5 * (fill * e2) as f64;
                                    cells += 1.0;
                                }
                            }
                        }
                    }
                    // SAFETY: one writer per slot.
                    unsafe { *pb.get().add(s_idx) = [energy, cells, 1.0] };
                },
            )
        });
        for (k, v) in self.per_block.iter().enumerate() {
            self.forced[self.active[k] as usize] = v[2] > 0.0;
        }
        let (e, c) = self.per_block.iter().fold((0.0, 0.0), |(e, c), v| (e + v[0], c + v[1]));
        let n = self.stats.updates as f64;
        self.stats.high_pass_energy = e;
        self.stats.high_pass_energy_mean = (self.stats.high_pass_energy_mean * n + e) / (n + 1.0);
        self.stats.controlled_elements = c as usize;
    }
}
