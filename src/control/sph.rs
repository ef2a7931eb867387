//! Control on SPH (paper §3.2–3.3 on particles, §4: "the existing
//! acceleration structures can be used to efficiently query fluid particles
//! in the neighborhood of a control particle").
//!
//! One [`SphControl::update`] (after the first SPH step, then every
//! `interval` steps):
//!
//! 1. **evaluate** each set's time track at the solver's time;
//! 2. **bin** the fluid particles within reach of the sets (their bounding
//!    box grown by `h`) into padded rows of cells along x, positions and
//!    velocities copied in row order ([`super::bins`]; cells `d/2 × 3d × 3d`,
//!    `d` the fluid spacing). Particles outside the box are rejected there;
//! 3. **sort** the control particles into tiles of `≥ 2h + 4d` in (y, z),
//!    and inside a tile into bricks of ~`h`. Tiles of one of four colours
//!    (tile parity) reach disjoint rows of cells and run in parallel. A set
//!    whose positions did not move since the last update keeps its order
//!    and bounding box (`tiling.rs`);
//! 4. **gather, then scatter** per control particle, over the fluid within
//!    `h` taken as a few contiguous runs of the rows its kernel ball
//!    reaches, listed as one array of aligned SIMD vectors
//!    ([`super::bins::FluidBins::vectors`]): first its coverage `α_i` (eq. 4
//!    with `V_e = m/ρ_e`, see "Volume" below) and filtered velocity
//!    `ṽ_i = Σ V_e W v_e / Σ V_e W` (§3.3), keeping the vectors with a lane
//!    within `h`; then — needing only its own `α_i`, `ṽ_i` — its share of
//!    the element sums of [`super::forces`] (χ, control velocity, filtered
//!    velocity, attraction direction) added over those vectors into
//!    per-particle planes in row order (the others would add exact zeros).
//!    Three consecutive particles of the tile order go together over the
//!    union of their vectors (`tile.rs`: each vector loaded, and each
//!    vector's element sums read and written, once for the three);
//! 5. **combine** per fluid particle: the bounded change of eqs. 6, 7, 9
//!    over `span = interval · dt` (sets combined as a convex blend; eight
//!    slots at a time with the lattice raster's row kernels, `combine.rs`,
//!    whose scalar twin is [`super::forces::element_change`] through
//!    `Finish::element`), added to the particle's velocity
//!    ("integrating f(e) gives the new velocity v'(e) that is then used for
//!    the next SPH step", §3.2). With gravity fading, `−g min(1, χ) span` is
//!    added inside attraction zones.
//!
//! **Volume.** Eq. 4 sums the volumes of "mollified particles": `V_e = m/ρ_e`
//! with `ρ_e` the particle's summed density of the last step (fluid and
//! walls, `core::RHO`), the volume of eq. 1, so `Σ V_e W ≈ 1` wherever the
//! ball is full (Shepard) and `α_i` is the empty share of the ball, however
//! dense the fluid. The rest volume `m/ρ₀` measured number density instead:
//! DFSPH clamps negative pressure, and water held up by attraction without
//! gravity sits below rest density (0.90 ρ₀ in `tests/control_coverage.rs`'s
//! target, where the centre particle read α = 0.125 with `m/ρ₀` and 0.020
//! with `m/ρ_e` with its ball inside the water), so no particle got under
//! the covered threshold of 0.1 and the attraction kept pulling. The bins
//! carry `ρ₀/ρ_e` per slot ([`super::bins::volume_ratio`]; 1 for a particle
//! without a density yet); the scatter's weights are the control particles'
//! and do not change. A lone particle (only its own kernel in `ρ_e`) counts
//! `1/(V W_SPH(0))` rest volumes, 3.1 for the cubic spline at `h = 2d`, as
//! SPH interpolation does. The high-pass energy keeps `m/ρ₀`: it is the
//! kinetic energy `½ Σ m |v − ṽ_f|²` over `ρ₀`, mass-weighted, so it does
//! not grow when the same particles spread out.
//!
//! **Exactness.** Nothing is approximated: the binned search visits exactly
//! the pairs with `d < h` (current positions) with the weights of eq. 5, so
//! it differs from the pairwise reference ([`SphMethod::Pairwise`]: per
//! control particle through the SPH grid, per fluid particle through a cell
//! grid over the control particles) only in f32 summation order — on a
//! random configuration every particle's change agrees within ~1e-6 of the
//! largest change (`tests/control_sph.rs` asserts 1e-4).
//!
//! **Cost** (`bench --case control_sph`: 262k fluid and 69k control
//! particles, `h` = 3.75 d, so each fluid particle sees ~65 control
//! particles and each control particle ~220 fluid particles). The reference
//! scans ~2700 SPH-grid candidates per control particle in the gather and
//! ~420 per fluid particle in the scatter: 430–630 ms per update, 66–71 % of
//! a step. The binned path, timed alone at 1 thread on a loaded machine
//! (min of 20 updates): bin 5 ms, tile sort 2.6, gather + scatter 54,
//! combine 6.4. The balls' runs cover ~3.1 M vectors of 16 lanes per update
//! holding 15 M pairs (30 % of the lanes); a third of the vectors hold none
//! and are skipped by the scatter. What remains is the run enumeration
//! (scalar, per row of cells), SIMD arithmetic and element-sum traffic (10
//! sums read and written per vector); the slot and sum planes are
//! interleaved in blocks of 16 slots so that traffic stays within few
//! pages. Per update at 2 threads on 2026-12-14 (ARCHITECTURE.md, "Where
//! an update's time went"): bin 2.5 ms, tile sort 0 (a still set; 1 ms
//! when it moved), gather + scatter 22–25, combine 1.5. Updated every 4
//! steps (the default, below) the control costs about 5–6 % of a step,
//! every 8 steps about 3 %.
//!
//! **Interval.** With `interval > 1` the change over `span = interval · dt`
//! is computed at an update and added to the velocities at once; the steps
//! until the next update get none (an impulse, not a held force). Spreading
//! the same change over the interval, `1/interval` of it at each step as the
//! lattice holds its forces, weakened attraction on SPH: on
//! `data/scenes/target_shape.toml` N = 4, 8, 16 covered 0.900, 0.778, 0.647
//! of the target against 0.977 every step, in 25–66 % more steps (the water
//! moved faster), while the impulse covers 0.972, 0.961, 0.869; a turning
//! block (velocity only) deviates from every step by ≤ 0.0065 of the
//! control's effect up to N = 16 (spread: ≤ 0.0082; `report accuracy --case
//! control_interval`, ARCHITECTURE.md). The impulse also needs no particle
//! planes and no pass between updates.
//!
//! Units are SI: positions in metres, velocities in m/s, `w_a` in m/s²,
//! `w_v` in 1/s. Memory once warm: the bins (8 floats per binned particle),
//! [`PLANES`] floats per binned particle and set, per set the tile order
//! with its keys and buckets and a copy of the positions it was sorted from
//! (up to 9 integers per control particle, plus 4096), and nothing allocated
//! per step.

// Negated comparisons (`!(x > 0.0)`) reject NaN on purpose.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

use super::bins::{self, block_index, FluidBins, Planes, SumPlanes, SyncPtr, NONE, PLANES};
use super::config::{ControlConfig, ControlStats};
use super::error::ControlError;
use super::forces::SetForce;
use super::raster::ScatterAcc;
use super::set::ControlSet;
use crate::metrics::Stage;
use crate::par::Par;
use crate::sph::{core, Grid, Kernel, PressureSolver, SphError, SphSolver, StepReport};
use std::time::Instant;

mod combine;
mod finish;
mod pairwise;
mod tile;
mod tiling;

use finish::{take_gathered, Finish};

/// How [`SphControl`] finds the pairs of fluid and control particles.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum SphMethod {
    /// Fluid binned into padded rows of cells each update, SIMD runs per
    /// control particle for both passes ([`super::bins`]).
    #[default]
    Binned,
    /// The reference: per control particle through the SPH neighbour grid,
    /// per fluid particle through a cell grid over the control particles.
    Pairwise,
}

/// Row cells are this many fluid spacings across in y and z (x: [`X_CELL`]).
const ROW_CELL: f32 = 3.0;
/// Edge along x of the bins' cells, in fluid spacings: finer than the rows'
/// `ROW_CELL`, so the chord of a ball over a row starts and ends nearer its
/// true ends (`bench --case control_sph --threads 1`, 2026-12-14, five runs
/// alternated by a switch: gather + scatter 0.5–3 % faster than with cells of
/// one spacing, not resolvable at 2 threads; 1/3 no better).
const X_CELL: f32 = 0.5;
/// Slots per work item of the final pass.
const FINISH_CHUNK: usize = 4096;

/// The control layer of an SPH run.
pub struct SphControl {
    pub config: ControlConfig,
    /// Pair search; both give the same result to f32 rounding.
    pub method: SphMethod,
    sets: Vec<ControlSet>,
    active: Vec<bool>,
    forces: Vec<SetForce>,
    gathered: Vec<[f32; 4]>,
    // binned
    bins: FluidBins,
    /// Per set: [`PLANES`] planes of element sums in slot order.
    acc: Planes,
    /// Per set: its tile order and the positions it was sorted from.
    tilings: Vec<tiling::Tiling>,
    partials: Vec<(f64, usize)>,
    // pairwise
    /// Per set: a grid over the domain grown by `h`, cell `h` (built on first use).
    grids: Vec<Grid>,
    /// Per set: indices of the particles inside that grid at the last update.
    inside: Vec<Vec<u32>>,
    scratch: [Vec<f32>; 3],
    dv: Vec<[f32; 4]>,
    /// The solver's step count and time at the last update.
    last_update: Option<u64>,
    last_time: f64,
    pub stats: ControlStats,
}

/// What the SPH control layer carries between updates, for checkpoints: when the last update
/// was, and the run's statistics. The sets are functions of time, evaluated
/// again at the last update's time on restore; phase timings are not kept.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct SphControlSnapshot {
    /// Step of the last update (`None` before the first).
    pub last_update: Option<u64>,
    /// Simulated time of the last update (s).
    pub last_time: f64,
    pub updates: u64,
    pub particles: u64,
    pub covered_share: f64,
    pub mean_coverage: f64,
    pub high_pass_energy: f64,
    pub high_pass_energy_mean: f64,
    pub controlled_elements: u64,
}

impl SphControl {
    /// # Errors
    /// [`ControlError::Config`] for a bad configuration.
    pub fn new<K: Kernel, P: PressureSolver>(
        sets: Vec<ControlSet>,
        config: ControlConfig,
        _sph: &SphSolver<K, P>,
    ) -> Result<Self, ControlError> {
        config.validate()?;
        Ok(Self {
            config,
            method: SphMethod::default(),
            inside: sets.iter().map(|_| Vec::new()).collect(),
            active: vec![false; sets.len()],
            forces: vec![SetForce { w_a: 0.0, w_v: 0.0 }; sets.len()],
            tilings: sets.iter().map(|_| tiling::Tiling::default()).collect(),
            sets,
            gathered: Vec::new(),
            bins: FluidBins::default(),
            acc: Planes::default(),
            partials: Vec::new(),
            grids: Vec::new(),
            scratch: Default::default(),
            dv: Vec::new(),
            last_update: None,
            last_time: 0.0,
            stats: ControlStats::default(),
        })
    }

    /// The same with pair search `method`.
    ///
    /// # Errors
    /// [`ControlError::Config`] for a bad configuration.
    pub fn with_method<K: Kernel, P: PressureSolver>(
        sets: Vec<ControlSet>,
        config: ControlConfig,
        sph: &SphSolver<K, P>,
        method: SphMethod,
    ) -> Result<Self, ControlError> {
        let mut c = Self::new(sets, config, sph)?;
        c.method = method;
        Ok(c)
    }

    pub fn sets(&self) -> &[ControlSet] {
        &self.sets
    }

    pub fn sets_mut(&mut self) -> &mut [ControlSet] {
        &mut self.sets
    }

    /// Bytes held by the control layer.
    pub fn bytes(&self) -> usize {
        self.sets.iter().map(ControlSet::bytes).sum::<usize>()
            + self.bins.bytes()
            + self.acc.bytes()
            + self.tilings.iter().map(tiling::Tiling::bytes).sum::<usize>()
            + self.grids.iter().map(Grid::bytes).sum::<usize>()
            + self.inside.iter().map(|v| v.capacity() * 4).sum::<usize>()
            + self.scratch.iter().map(|v| v.capacity() * 4).sum::<usize>()
            + (self.gathered.capacity() + self.dv.capacity()) * 16
    }

    /// One SPH step followed by the control update when due (after the
    /// first step, then every `interval` steps), charged to the solver's
    /// [`Stage::Control`] timer.
    ///
    /// # Errors
    /// The solver's [`SphError`].
    pub fn step<K: Kernel, P: PressureSolver>(
        &mut self,
        sph: &mut SphSolver<K, P>,
        par: &Par,
    ) -> Result<StepReport, SphError> {
        let r = sph.step(par)?;
        let due = self
            .last_update
            .is_none_or(|s| sph.steps() < s || sph.steps() - s >= self.config.interval);
        if due {
            let mut timers = std::mem::take(&mut sph.timers);
            timers.time(Stage::Control, || self.update(sph, par));
            sph.timers = timers;
        }
        Ok(r)
    }

    /// Compute the control change for the current state over
    /// `span = interval · dt` and add it to the fluid velocities at once
    /// (see "Interval" in the module docs).
    pub fn update<K: Kernel, P: PressureSolver>(&mut self, sph: &mut SphSolver<K, P>, par: &Par) {
        let clock = Instant::now();
        self.last_update = Some(sph.steps());
        let t = sph.time();
        self.last_time = t;
        self.evaluate(t);
        let fin = Finish {
            mode: self.config.mode,
            span: sph.dt() * self.config.interval as f32,
            attraction_speed: self.config.attraction_speed,
            fade: self.config.fades_gravity(),
            gravity: sph.config().gravity,
        };
        let (energy, controlled) = match self.method {
            SphMethod::Binned => self.update_binned(sph, par, fin, clock),
            SphMethod::Pairwise => self.update_pairwise(sph, par, fin, clock),
        };
        let u = self.stats.updates as f64;
        self.stats.high_pass_energy = energy;
        self.stats.high_pass_energy_mean = (self.stats.high_pass_energy_mean * u + energy) / (u + 1.0);
        self.stats.controlled_elements = controlled;
        self.stats.updates += 1;
    }

    /// Each set's track at time `t`: positions, velocities, strength, forces.
    fn evaluate(&mut self, t: f64) {
        for (s, set) in self.sets.iter_mut().enumerate() {
            self.active[s] = set.evaluate(t);
            self.forces[s] = SetForce {
                w_a: set.params.w_a * set.strength(),
                w_v: set.params.w_v * set.strength(),
            };
        }
    }

    /// When the last update was and the statistics, for a checkpoint.
    pub fn snapshot(&self) -> SphControlSnapshot {
        let st = &self.stats;
        SphControlSnapshot {
            last_update: self.last_update,
            last_time: self.last_time,
            updates: st.updates,
            particles: st.particles as u64,
            covered_share: st.covered_share,
            mean_coverage: st.mean_coverage,
            high_pass_energy: st.high_pass_energy,
            high_pass_energy_mean: st.high_pass_energy_mean,
            controlled_elements: st.controlled_elements as u64,
        }
    }

    /// Continue from `s` (taken from a control layer built from the same
    /// scene): the sets are evaluated at the last update's time again, so they
    /// stand where that update left them until the next one.
    pub fn restore(&mut self, s: &SphControlSnapshot) {
        self.last_update = s.last_update;
        self.last_time = s.last_time;
        if s.last_update.is_some() {
            self.evaluate(s.last_time);
        }
        let st = &mut self.stats;
        st.updates = s.updates;
        st.particles = s.particles as usize;
        st.covered_share = s.covered_share;
        st.mean_coverage = s.mean_coverage;
        st.high_pass_energy = s.high_pass_energy;
        st.high_pass_energy_mean = s.high_pass_energy_mean;
        st.controlled_elements = s.controlled_elements as usize;
    }

    fn record_coverage(&mut self, covered: usize, coverage: f64) {
        let counted: usize = (0..self.sets.len())
            .filter(|&s| self.active[s])
            .map(|s| self.sets[s].len())
            .sum();
        self.stats.particles = counted;
        self.stats.covered_share = if counted > 0 {
            covered as f64 / counted as f64
        } else {
            0.0
        };
        self.stats.mean_coverage = if counted > 0 { coverage / counted as f64 } else { 0.0 };
    }

    /// [`SphMethod::Binned`]; returns the high-pass energy and the controlled count.
    fn update_binned<K: Kernel, P: PressureSolver>(
        &mut self,
        sph: &mut SphSolver<K, P>,
        par: &Par,
        fin: Finish,
        clock: Instant,
    ) -> (f64, usize) {
        let volume = sph.volume();
        let spacing = sph.config().spacing;
        let margin = 1e-3 * spacing;
        // 1: bin the fluid inside the sets' reach.
        let (mut lo, mut hi) = ([f32::INFINITY; 3], [f32::NEG_INFINITY; 3]);
        for (s, set) in self.sets.iter().enumerate() {
            if !self.active[s] {
                continue;
            }
            let h = set.kernel().radius() + margin;
            let tiling = &mut self.tilings[s];
            tiling.track(set);
            for a in 0..3 {
                lo[a] = lo[a].min(tiling.lo[a] - h);
                hi[a] = hi[a].max(tiling.hi[a] + h);
            }
        }
        let (dlo, dhi) = sph.config().domain;
        for a in 0..3 {
            lo[a] = lo[a].max(dlo[a]);
            hi[a] = hi[a].min(dhi[a]);
        }
        let built = {
            let p = sph.particles();
            let vel = [p.plane(core::VX), p.plane(core::VY), p.plane(core::VZ)];
            let cell = [X_CELL * spacing, ROW_CELL * spacing, ROW_CELL * spacing];
            let rho = (p.plane(core::RHO), sph.config().rest_density);
            self.bins.build(lo, hi, cell, p.positions(), vel, rho, par)
        };
        let t_bin = clock.elapsed().as_secs_f64();
        // 2–3: per control particle, tile by tile: gather α_i, ṽ_i, then
        // scatter the element sums.
        let reached = built && self.bins.binned() > 0;
        if reached {
            self.acc.resize(self.sets.len() * PLANES, self.bins.slots());
            par.for_each_chunk_mut(self.acc.all_mut(), 1 << 16, |_, b| b.fill(0.0));
        }
        let (mut covered, mut coverage, mut t_sort) = (0usize, 0.0f64, 0.0f64);
        for s in 0..self.sets.len() {
            if !self.active[s] {
                continue;
            }
            self.gathered.clear();
            self.gathered.resize(self.sets[s].len(), [0.0; 4]);
            if reached {
                t_sort += self.tiles(s, lo, hi, margin, spacing, volume, par);
            }
            let (c, v) = take_gathered(&mut self.sets[s], &self.gathered);
            covered += c;
            coverage += v;
        }
        self.record_coverage(covered, coverage);
        if !reached {
            let ps = &mut self.stats.phase_seconds;
            ps[0] += t_bin;
            ps[2] += clock.elapsed().as_secs_f64() - t_bin;
            return (0.0, 0);
        }
        let t_scatter = clock.elapsed().as_secs_f64();
        let slots = self.bins.slots();
        // 4: combine per fluid particle and apply.
        let mut partials = std::mem::take(&mut self.partials);
        partials.clear();
        partials.resize(slots.div_ceil(FINISH_CHUNK), (0.0, 0));
        {
            // the velocities: the change over the whole span at once
            let (mut c, _) = sph.particles_mut().split_mut();
            let out = [core::VX, core::VY, core::VZ].map(|k| SyncPtr(c[k].as_mut_ptr()));
            let (bins, acc, forces, active) = (&self.bins, &self.acc, &self.forces[..], &self.active[..]);
            let (data, sums, nplanes) = (bins.data.all(), acc.all(), acc.count());
            par.for_each_chunk_mut(&mut partials, 1, |c, part| {
                part[0] = super::raster::avx2(
                    #[inline(always)]
                    |simd| {
                        let (mut energy, mut count) = (0.0f64, 0usize);
                        let end = ((c + 1) * FINISH_CHUNK).min(slots);
                        // groups of `LANES` slots (FINISH_CHUNK and `slots` are multiples of ALIGN)
                        for g in (c * FINISH_CHUNK..end).step_by(combine::LANES) {
                            let ids: &[u32; combine::LANES] = bins.idx[g..g + combine::LANES].try_into().unwrap();
                            if ids.iter().all(|&e| e == NONE) {
                                continue;
                            }
                            let lanes = |k: usize| -> &[f32; combine::LANES] {
                                let at = block_index(bins::SLOT_PLANES, k, g);
                                data[at..at + combine::LANES].try_into().unwrap()
                            };
                            let v_e = [lanes(bins::VX), lanes(bins::VX + 1), lanes(bins::VX + 2)];
                            let fill = ids.map(|e| if e == NONE { 0.0 } else { 1.0 });
                            let at_group = block_index(nplanes, 0, g);
                            let set_sums = |s: usize, acc: &mut ScatterAcc| {
                                // the attraction sums only for sets that attract or repel
                                let planes = if forces[s].w_a != 0.0 { PLANES } else { 7 };
                                for (p, lanes) in acc.iter_mut().enumerate() {
                                    if p < planes {
                                        let at = at_group + (s * PLANES + p) * bins::ALIGN;
                                        lanes.copy_from_slice(&sums[at..at + combine::LANES]);
                                    } else {
                                        *lanes = [0.0; combine::LANES];
                                    }
                                }
                                acc[0].iter().any(|&chi| chi > 0.0)
                            };
                            let Some(ch) = combine::combine_group(simd, &fin, forces, active, v_e, &fill, set_sums)
                            else {
                                continue;
                            };
                            let mut hp = 0.0f32;
                            for l in 0..combine::LANES {
                                if !ch.on[l] || ids[l] == NONE {
                                    continue;
                                }
                                for a in 0..3 {
                                    let x = v_e[a][l] + ch.d[a][l];
                                    // SAFETY: every particle has at most one slot, so
                                    // each index is written by one work item only.
                                    unsafe { *out[a].get().add(ids[l] as usize) = x };
                                }
                                hp += ch.hp[l];
                                count += 1;
                            }
                            energy += (0.5 * volume * hp) as f64;
                        }
                        (energy, count)
                    },
                );
            });
        }
        let (energy, controlled) = partials.iter().fold((0.0, 0), |a, p| (a.0 + p.0, a.1 + p.1));
        self.partials = partials;
        let t_finish = clock.elapsed().as_secs_f64();
        let ps = &mut self.stats.phase_seconds;
        ps[0] += t_bin;
        ps[1] += t_sort;
        ps[2] += t_scatter - t_bin - t_sort;
        ps[3] += t_finish - t_scatter;
        (energy, controlled)
    }

    /// Gather and scatter set `s` (into `gathered` and its element-sum
    /// planes, zeroed before); returns the seconds spent sorting into tiles.
    ///
    /// Control particles go in tile order ([`tiling::Tiling`]); the tiles
    /// of one colour run in parallel. Two tiles of one colour are at least
    /// one tile apart in y or z, so the rows of cells their particles reach
    /// (within `reach + c_yz` of the tile) are disjoint, and so are the slots
    /// they write. Inside a tile the particles go brick by brick (edge ~`h`),
    /// so consecutive ones update the same slots while they are in cache.
    #[allow(clippy::too_many_arguments)]
    fn tiles(
        &mut self,
        s: usize,
        lo: [f32; 3],
        hi: [f32; 3],
        margin: f32,
        spacing: f32,
        volume: f32,
        par: &Par,
    ) -> f64 {
        let clock = Instant::now();
        let set = &self.sets[s];
        let k = *set.kernel();
        let reach = k.radius() + margin;
        let attract = self.forces[s].w_a != 0.0;
        let tiling = &mut self.tilings[s];
        tiling.sort(set, (lo, hi), (reach, ROW_CELL * spacing), par);
        let sorted = clock.elapsed().as_secs_f64();
        let planes = SumPlanes::of(&mut self.acc, s * PLANES);
        let gathered = SyncPtr(self.gathered.as_mut_ptr().cast());
        let (bins, tiling) = (&self.bins, &self.tilings[s]);
        for colour in 0..4 {
            par.for_each(tiling.ntiles, |t| {
                let ids = tiling.tile(colour, t);
                if !ids.is_empty() {
                    pulp::Arch::new().dispatch(tile::GroupTileOp::<{ tile::GROUP }> {
                        bins,
                        set,
                        ids,
                        acc: planes,
                        gathered,
                        scale: volume * k.norm(),
                        h2: k.radius2(),
                        reach,
                        attract,
                    });
                }
            });
        }
        sorted
    }
}
