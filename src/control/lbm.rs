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
//!    kernel reaches are never touched again this update; the reached ones
//!    are kept sorted by block index;
//! 3. **sample** (`lbm/sample.rs`) the fluid (velocity, fill fraction, density) of
//!    the liquid rows of the reached blocks, block line by block line in
//!    memory order: from the populations, with the rows ahead prefetched
//!    ([`LbmControl::update`]), or from the density and velocity the sweep of
//!    this step wrote while it collided ([`LbmControl::update_swept`]);
//! 4. **gather** (`lbm/gather.rs`) per control particle, block by block: coverage
//!    `α_i` (eq. 4, `V_e` = fill fraction, one cell of volume 1) and filtered
//!    velocity `ṽ_i = Σ V_e W v(e) / Σ V_e W` (§3.3, fill-weighted);
//! 5. **scatter** (`lbm/scatter.rs`) per reached block: the element sums of
//!    [`super::forces`] from the particles binned to it, over the rows their
//!    kernels reach ([`super::raster::reach_rows`]); the velocity change of
//!    eqs. 6, 7, 9 per cell, divided over the interval, becomes the cell's
//!    force `ρ Δv / N` on top of gravity (faded inside attraction zones when
//!    asked). Only liquid cells (fluid and interface, as in the paper
//!    authors' solver) are controlled: blocks and rows without liquid are
//!    skipped like those no kernel reaches, and a gas cell that joins the
//!    surface between updates takes the mean force of its liquid neighbours
//!    (the free surface's conversion pass does it, as the paper authors'
//!    solver did; `tests/lbm_force_of_joining_cells.rs`). Rows that held
//!    forces and hold no liquid now, and blocks reached last update but not
//!    now, get gravity back.
//!
//! With `node_spacing` 2 ([`ControlConfig::node_spacing`]) gather and
//! scatter evaluate the kernel at nodes two cells apart and interpolate
//! inside each block ([`super::raster::nodes`]); the other steps are the same.
//!
//! Gather and scatter take one block per work item and give the same
//! result, bit for bit, on any number of threads.
//!
//! **When.** The World runs [`LbmControl::update_swept`] right after the
//! sweep of an update step, which then also wrote the density and velocity
//! each liquid cell collided with ([`LbmSolver::stream_collide_with_moments`]):
//! the update sees the state to f32 rounding without reading the 19
//! populations again, and its forces act from the next step's sweep on.
//! [`LbmControl::update`] reads the populations the next sweep will collide
//! (forces act from that sweep on); tests compare both with brute force.
//! Runs driven by the swept update resume from a checkpoint to the frames of
//! an uninterrupted run (`tests/io_resume.rs`); that once failed in the last
//! bit, through a free-surface fault since fixed (fill fractions of cells that
//! had joined the surface in an earlier step were set again from that step's
//! density, so a restored run, which lacked those lists, drifted).
//!
//! Units are lattice units: positions in cells (cell `(x, y, z)` has its
//! centre at `x + ½`, as for tracers), time in steps, velocities in cells
//! per step, `w_a` in cells/step², `w_v` per step. Memory: the solver's
//! force field (3 planes), plus the samples of reached blocks, the bins and
//! the swept density and velocity (16 B per liquid cell, only for
//! [`LbmControl::update_swept`]); a run without
//! control sets builds none of it.

use super::config::{ControlConfig, ControlStats};
use super::error::ControlError;
use super::raster::{BLOCK, BLOCK_CELLS, SAMPLE_PLANES};
use super::set::ControlSet;
use crate::lbm::{LbmSolver, SweptMoments};
use crate::par::Par;

mod checkpoint;
mod gather;
mod reference;
mod sample;
mod scatter;

pub use checkpoint::HeldState;

const NONE: u32 = u32::MAX;

use super::raster::avx2;

/// Samples per reached block ([`super::raster::sample_at`]).
const SLOT: usize = SAMPLE_PLANES * BLOCK_CELLS;

/// Particles binned to blocks for one set.
#[derive(Default)]
struct Bins {
    active: bool,
    /// Inclusive cell box `[lo; 3], [hi; 3]` per particle (empty when lo > hi).
    boxes: Vec<[i32; 6]>,
    start: Vec<u32>,
    items: Vec<u32>,
    /// Per entry of a block with liquid: the liquid rows of that block the
    /// particle's kernel reaches, or with nodes the node vectors it reaches
    /// that weigh liquid rows (written by the gather, read by the scatter).
    reach: Vec<u64>,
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
    /// Per block: its index in `active` (its slot), or `NONE`.
    slot: Vec<u32>,
    /// The reached blocks, sorted by block index.
    active: Vec<u32>,
    was_active: Vec<u32>,
    /// Ranges of `active` that share a block line (`(b_y, b_z)`).
    lines: Vec<[u32; 2]>,
    /// Slots of the reached blocks that hold liquid.
    wet: Vec<u32>,
    /// Slots the scatter visits (liquid, or forces to take back).
    work: Vec<u32>,
    sample: Vec<f32>,
    /// Per scatter item: high-pass energy, controlled elements.
    per_block: Vec<[f64; 2]>,
    /// Per reached block: bit `ly + 8 lz` set when that row holds liquid.
    rows: Vec<u64>,
    /// Per block: bit `ly + 8 lz` set when that row's cells hold control
    /// forces (0: the block holds gravity alone).
    held: Vec<u64>,
    /// Per set: what each particle emits in the scatter.
    sources: Vec<Vec<super::raster::Source>>,
    /// Per bin entry: the gathered sums of its particle over its block.
    partial: Vec<[f32; 4]>,
    gathered: Vec<[f32; 4]>,
    /// Density and velocity from the sweep of an update step ([`Self::update_swept`]).
    swept: SweptMoments,
    /// The raster's nodes when it interpolates the kernel (`node_spacing` > 1).
    nodes: Option<Box<super::raster::nodes::Nodes>>,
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
        let nodes = match config.node_spacing {
            0 if !sets.is_empty()
                && sets
                    .iter()
                    .all(|s| s.kernel().radius() >= super::config::auto_nodes_from_h(s.params.w_a)) =>
            {
                Some(Box::new(super::raster::nodes::Nodes::new(2)))
            }
            0 | 1 => None,
            s => Some(Box::new(super::raster::nodes::Nodes::new(s))),
        };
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
            lines: Vec::new(),
            wet: Vec::new(),
            work: Vec::new(),
            partial: Vec::new(),
            sources: Vec::new(),
            sample: Vec::new(),
            per_block: Vec::new(),
            rows: Vec::new(),
            held: vec![0; blocks],
            gathered: Vec::new(),
            swept: SweptMoments::default(),
            nodes,
            stats: ControlStats {
                blocks_total: blocks,
                ..ControlStats::default()
            },
        })
    }

    /// Cells between the raster's nodes (1: every cell; see
    /// [`ControlConfig::node_spacing`]).
    pub fn node_spacing(&self) -> usize {
        self.nodes.as_ref().map_or(1, |n| n.spacing())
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
                .map(|b| {
                    b.boxes.capacity() * 24 + (b.start.capacity() + b.items.capacity()) * 4 + b.reach.capacity() * 8
                })
                .sum::<usize>()
            + self.sample.capacity() * 4
            + (self.slot.capacity() + self.active.capacity() + self.was_active.capacity() + self.cursor.capacity()) * 4
            + (self.gathered.capacity() + self.partial.capacity()) * 16
            + self
                .sources
                .iter()
                .map(|s| s.capacity() * std::mem::size_of::<super::raster::Source>())
                .sum::<usize>()
            + (self.wet.capacity() + self.work.capacity() + self.lines.capacity() * 2) * 4
            + self.per_block.capacity() * 16
            + (self.held.capacity() + self.rows.capacity()) * 8
            + self.swept.bytes()
    }

    /// Where the sweep of an update step writes the density and velocity
    /// [`update_swept`](Self::update_swept) samples
    /// ([`LbmSolver::stream_collide_with_moments`]).
    pub fn swept_mut(&mut self) -> &mut SweptMoments {
        &mut self.swept
    }

    fn block_coords(&self, b: usize) -> [usize; 3] {
        [
            b % self.nb[0],
            (b / self.nb[0]) % self.nb[1],
            b / (self.nb[0] * self.nb[1]),
        ]
    }

    /// Recompute the control forces for the solver's current step (see the
    /// module docs), sampling the populations before the step's sweep.
    pub fn update(&mut self, lbm: &mut LbmSolver, par: &Par) {
        self.update_from(lbm, par, false);
    }

    /// [`update`](Self::update) right after the sweep of the solver's current
    /// step, sampling the density and velocity that sweep wrote into
    /// [`swept_mut`](Self::swept_mut) (see the module docs, "When").
    ///
    /// # Panics
    /// When this step's sweep did not write them.
    pub fn update_swept(&mut self, lbm: &mut LbmSolver, par: &Par) {
        assert_eq!(self.swept.time(), Some(lbm.time()), "moments of this step's sweep");
        self.update_from(lbm, par, true);
    }

    fn update_from(&mut self, lbm: &mut LbmSolver, par: &Par, swept: bool) {
        let t = lbm.time() as f64;
        let t0 = std::time::Instant::now();
        self.bin(t);
        let t1 = std::time::Instant::now();
        self.sample(lbm, par, swept);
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
                    self.slot[b] = 0;
                    self.active.push(b as u32);
                }
            }
        }
        // Sorted by block index, so the blocks of a block line are consecutive (`sample`).
        self.active.sort_unstable();
        for (s, &b) in self.active.iter().enumerate() {
            self.slot[b as usize] = s as u32;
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
}
