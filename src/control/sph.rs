//! Control on SPH (paper §3.2–3.3 on particles, §4: "the existing
//! acceleration structures can be used to efficiently query fluid particles
//! in the neighborhood of a control particle").
//!
//! One [`SphControl::update`] (after an SPH step, every `interval` steps):
//!
//! 1. **evaluate** each set's time track at the solver's time;
//! 2. **gather** per control particle through the SPH neighbour grid
//!    ([`crate::sph::Grid::for_each_within`]): coverage `α_i` (eq. 4 with
//!    `V_e` the particle volume `m/ρ₀`) and the filtered velocity
//!    `ṽ_i = Σ V_e W v_e / Σ V_e W` (§3.3). The grid holds the positions of
//!    the step's start, so the query reaches one spacing further and the
//!    distance is taken from the current positions;
//! 3. **scatter** per fluid particle through a cell grid over the control
//!    particles (cell = `h`, built per update, reused): the element sums of
//!    [`super::forces`], the bounded change of eqs. 6, 7, 9 over
//!    `span = interval · dt`, added to the particle's velocity ("integrating
//!    f(e) gives the new velocity v'(e) that is then used for the next SPH
//!    step", §3.2). With gravity fading, `−g min(1, χ) span` is added inside
//!    attraction zones.
//!
//! Units are SI: positions in metres, velocities in m/s, `w_a` in m/s²,
//! `w_v` in 1/s. With `interval > 1` the change of the whole interval is
//! applied at once (an impulse); the default is every step.

use super::config::{ControlConfig, ControlStats};
use super::error::ControlError;
use super::forces::{element_change, Combined, SetForce, Sums};
use super::set::ControlSet;
use crate::metrics::Stage;
use crate::par::Par;
use crate::sph::{core, Grid, Kernel, PressureSolver, SphError, SphSolver, StepReport};

/// The control layer of an SPH run.
pub struct SphControl {
    pub config: ControlConfig,
    sets: Vec<ControlSet>,
    /// Per set: a grid over the domain grown by `h`, cell `h`.
    grids: Vec<Grid>,
    /// Per set: indices of the particles inside that grid at the last update.
    inside: Vec<Vec<u32>>,
    active: Vec<bool>,
    scratch: [Vec<f32>; 3],
    gathered: Vec<[f32; 4]>,
    dv: Vec<[f32; 4]>,
    pub stats: ControlStats,
}

impl SphControl {
    /// # Errors
    /// [`ControlError::Config`] for a bad configuration.
    pub fn new<K: Kernel, P: PressureSolver>(
        sets: Vec<ControlSet>,
        config: ControlConfig,
        sph: &SphSolver<K, P>,
    ) -> Result<Self, ControlError> {
        config.validate()?;
        let (lo, hi) = sph.config().domain;
        let grids = sets
            .iter()
            .map(|s| {
                let h = s.kernel().radius();
                Grid::new(lo.map(|c| c - h), hi.map(|c| c + h), h)
            })
            .collect();
        Ok(Self {
            config,
            inside: sets.iter().map(|_| Vec::new()).collect(),
            active: vec![false; sets.len()],
            sets,
            grids,
            scratch: Default::default(),
            gathered: Vec::new(),
            dv: Vec::new(),
            stats: ControlStats::default(),
        })
    }

    pub fn sets(&self) -> &[ControlSet] {
        &self.sets
    }

    /// Bytes held by the control layer.
    pub fn bytes(&self) -> usize {
        self.sets.iter().map(ControlSet::bytes).sum::<usize>()
            + self.grids.iter().map(Grid::bytes).sum::<usize>()
            + self.inside.iter().map(|v| v.capacity() * 4).sum::<usize>()
            + self.scratch.iter().map(|v| v.capacity() * 4).sum::<usize>()
            + (self.gathered.capacity() + self.dv.capacity()) * 16
    }

    /// One SPH step followed by the control update when due; the update is
    /// charged to the solver's [`Stage::Control`] timer.
    ///
    /// # Errors
    /// The solver's [`SphError`].
    pub fn step<K: Kernel, P: PressureSolver>(
        &mut self,
        sph: &mut SphSolver<K, P>,
        par: &Par,
    ) -> Result<StepReport, SphError> {
        let r = sph.step(par)?;
        if sph.steps() % self.config.interval == 0 {
            let mut timers = std::mem::take(&mut sph.timers);
            timers.time(Stage::Control, || self.update(sph, par));
            sph.timers = timers;
        }
        Ok(r)
    }

    /// Compute the control change for the current state and add it to the
    /// fluid velocities (see the module docs).
    pub fn update<K: Kernel, P: PressureSolver>(&mut self, sph: &mut SphSolver<K, P>, par: &Par) {
        let t = sph.time();
        let span = sph.dt() * self.config.interval as f32;
        let volume = sph.volume();
        let spacing = sph.config().spacing;
        let gravity = sph.config().gravity;
        let mut covered = 0usize;
        let mut coverage = 0.0f64;
        let mut counted = 0usize;
        let clock = std::time::Instant::now();
        // 1–2: evaluate and gather.
        for (s, set) in self.sets.iter_mut().enumerate() {
            self.active[s] = set.evaluate(t);
            if !self.active[s] {
                continue;
            }
            let k = *set.kernel();
            let p = sph.particles();
            let [px, py, pz] = p.positions();
            let (vx, vy, vz) = (p.plane(core::VX), p.plane(core::VY), p.plane(core::VZ));
            let grid = sph.grid();
            self.gathered.clear();
            self.gathered.resize(set.len(), [0.0; 4]);
            let (cx, cy, cz) = (&set.x, &set.y, &set.z);
            par.for_each_chunk_mut(&mut self.gathered, 256, |first, out| {
                for (j, o) in out.iter_mut().enumerate() {
                    let i = first + j;
                    let c = [cx[i], cy[i], cz[i]];
                    let mut acc = [0.0f32; 4];
                    grid.for_each_within(c, k.radius() + spacing, |e, _| {
                        let e = e as usize;
                        let d2 = (px[e] - c[0]).powi(2) + (py[e] - c[1]).powi(2) + (pz[e] - c[2]).powi(2);
                        let w = volume * k.w(d2);
                        if w > 0.0 {
                            acc[0] += w;
                            acc[1] += w * vx[e];
                            acc[2] += w * vy[e];
                            acc[3] += w * vz[e];
                        }
                    });
                    *o = acc;
                }
            });
            for (i, g) in self.gathered.iter().enumerate() {
                set.alpha[i] = 1.0 - g[0].min(1.0);
                let tv = if g[0] > 0.0 {
                    [g[1] / g[0], g[2] / g[0], g[3] / g[0]]
                } else {
                    [set.vx[i], set.vy[i], set.vz[i]]
                };
                (set.tx[i], set.ty[i], set.tz[i]) = (tv[0], tv[1], tv[2]);
                covered += usize::from(set.alpha[i] < 0.1);
                coverage += 1.0 - set.alpha[i] as f64;
            }
            counted += set.len();
            // Control grid for the scatter: the particles that can reach the domain.
            let ins = &mut self.inside[s];
            ins.clear();
            for a in 0..3 {
                self.scratch[a].clear();
            }
            let (glo, ghi) = (self.grids[s].origin(), self.grids[s].hi());
            for i in 0..set.len() {
                let c = [set.x[i], set.y[i], set.z[i]];
                if (0..3).all(|a| c[a] >= glo[a] && c[a] < ghi[a]) {
                    ins.push(i as u32);
                    for a in 0..3 {
                        self.scratch[a].push(c[a]);
                    }
                }
            }
            let pos = [&self.scratch[0][..], &self.scratch[1][..], &self.scratch[2][..]];
            // Every position was checked against the box above.
            let _ = self.grids[s].build(pos, par);
        }
        self.stats.particles = counted;
        self.stats.covered_share = if counted > 0 {
            covered as f64 / counted as f64
        } else {
            0.0
        };
        self.stats.mean_coverage = if counted > 0 { coverage / counted as f64 } else { 0.0 };
        let gathered = clock.elapsed().as_secs_f64();
        // 3: scatter per fluid particle.
        let n = sph.particles().len();
        self.dv.clear();
        self.dv.resize(n, [0.0, 0.0, 0.0, -1.0]);
        {
            let p = sph.particles();
            let [px, py, pz] = p.positions();
            let (vx, vy, vz) = (p.plane(core::VX), p.plane(core::VY), p.plane(core::VZ));
            let mut dv = std::mem::take(&mut self.dv);
            let this = &*self;
            let (mode, attraction_speed, fade) =
                (this.config.mode, this.config.attraction_speed, this.config.fade_gravity);
            par.for_each_chunk_mut(&mut dv, 512, |first, out| {
                for (j, o) in out.iter_mut().enumerate() {
                    let e = first + j;
                    let x = [px[e], py[e], pz[e]];
                    let v_e = [vx[e], vy[e], vz[e]];
                    let mut comb = Combined::default();
                    let (mut chi_all, mut t_all, mut chi_att) = (0.0f32, [0.0f32; 3], 0.0f32);
                    for (s, set) in this.sets.iter().enumerate() {
                        if !this.active[s] || this.inside[s].is_empty() {
                            continue;
                        }
                        let k = *set.kernel();
                        let ins = &this.inside[s];
                        let mut sums = Sums::default();
                        this.grids[s].for_each_within(x, k.radius(), |q, d2| {
                            let i = ins[q as usize] as usize;
                            let w = set.volume() * set.influence[i] * k.w(d2);
                            sums.chi += w;
                            let r = [set.x[i] - x[0], set.y[i] - x[1], set.z[i] - x[2]];
                            let inv = if d2 > 0.0 { set.alpha[i] / d2.sqrt() } else { 0.0 };
                            for (a, (v, t)) in [(set.vx[i], set.tx[i]), (set.vy[i], set.ty[i]), (set.vz[i], set.tz[i])]
                                .into_iter()
                                .enumerate()
                            {
                                sums.v[a] += w * v;
                                sums.t[a] += w * t;
                                sums.a[a] += w * inv * r[a];
                            }
                        });
                        if !(sums.chi > 0.0) {
                            continue;
                        }
                        let force = SetForce {
                            w_a: set.params.w_a * set.strength(),
                            w_v: set.params.w_v * set.strength(),
                        };
                        comb.add(&element_change(&sums, v_e, mode, force, span, attraction_speed));
                        chi_all += sums.chi;
                        for a in 0..3 {
                            t_all[a] += sums.t[a];
                        }
                        if force.w_a > 0.0 {
                            chi_att += sums.chi;
                        }
                    }
                    if !(chi_all > 0.0) {
                        continue;
                    }
                    let mut d = comb.total();
                    if fade {
                        for a in 0..3 {
                            d[a] -= gravity[a] * chi_att.min(1.0) * span;
                        }
                    }
                    let hp: f32 = (0..3).map(|a| (v_e[a] - t_all[a] / chi_all).powi(2)).sum();
                    *o = [d[0], d[1], d[2], 0.5 * volume * hp];
                }
            });
            self.dv = dv;
        }
        let scattered = clock.elapsed().as_secs_f64();
        let p = sph.particles_mut();
        let mut energy = 0.0f64;
        let mut controlled = 0usize;
        for (a, plane) in [core::VX, core::VY, core::VZ].into_iter().enumerate() {
            let v = p.plane_mut(plane);
            for (v, d) in v.iter_mut().zip(&self.dv) {
                *v += d[a];
            }
        }
        for d in &self.dv {
            if d[3] >= 0.0 {
                energy += d[3] as f64;
                controlled += 1;
            }
        }
        let applied = clock.elapsed().as_secs_f64();
        self.stats.phase_seconds[1] += gathered;
        self.stats.phase_seconds[2] += scattered - gathered;
        self.stats.phase_seconds[3] += applied - scattered;
        let u = self.stats.updates as f64;
        self.stats.high_pass_energy = energy;
        self.stats.high_pass_energy_mean = (self.stats.high_pass_energy_mean * u + energy) / (u + 1.0);
        self.stats.controlled_elements = controlled;
        self.stats.updates += 1;
    }
}
