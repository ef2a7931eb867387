//! Divergence-free SPH (Bender & Koschier 2015; 2017), in the volume form of
//! SPlisHSPlasH, with Akinci et al. 2012 boundary particles.
//!
//! With `V` the fluid volume and `g_ij = ∇W_ij` (stored by the density pass),
//! `B_ib = V_b ∇W_ib`:
//!
//! * factor (B&K 2015 eq. 11): `α_i = −1 / (|V Σ_j g_ij + Σ_b B_ib|² + Σ_j |V g_ij|²)`
//!   (0 when the denominator vanishes: isolated particles);
//! * velocity update from stiffnesses `k` (B&K eqs. 9–10, Jacobi form):
//!   `v_i ← v_i + dt [V Σ_j (k_i + k_j) g_ij + k_i Σ_b B_ib]`;
//! * constant-density solve (B&K Alg. 3): predicted density ratio
//!   `ρ*_i/ρ0 = ρ_i/ρ0 + dt (V Σ_j v_ij · g_ij + Σ_b v_i · B_ib)`,
//!   `k_i = max(ρ*_i/ρ0 − 1, 0) α_i / dt²`, iterated until the mean
//!   compression is below `max_density_error` (at least 2 iterations);
//! * divergence-free solve (B&K Alg. 2): `k_i = max(Dρ_i/Dt / ρ0, 0) α_i / dt`
//!   (0 for particles with fewer than 20 neighbours: the free surface),
//!   iterated until the mean divergence × dt is below `max_divergence_error`;
//! * warm start: each solve starts by applying half of the previous step's
//!   accumulated stiffness `κ` (B&K 2017 §3.4).
//! * pressure: both solves are pressure projections, so the pressure whose
//!   force acted over a step of length `dt` is made of both accumulated
//!   stiffnesses, `p_i = −(κ_i + κ_V,i / dt) ρ_i² / ρ0` (`κ_V` is stored as an
//!   impulse, see `before_forces`). In a settled tank the divergence part is
//!   0.6–2.4 % of the whole (`tests/sph_hydrostatic.rs`).
//! * wall pressures (opt-in, [`DfsphConfig::wall_pressure`]): lattice wall
//!   samples get rows of their own (`wall_rows.rs`, Band et al. 2018
//!   pressure boundaries). Each iteration is a block Gauss–Seidel step: the
//!   fluid rows' update, then the wall rows predicted from the velocities it
//!   left and applied (updating both blocks from the same velocities, Jacobi
//!   style, over-corrects a fluid particle that its own row and several wall
//!   rows all push, and the resting tank jitters at 4.7 cm/s instead of
//!   1.6). A solve stops when both blocks' mean errors are below tolerance.

use super::jacobi::{divergence_scalar, divergence_v4, stiffness_scalar, stiffness_v4, Row};
use super::wall_rows::{Acc, WallState};
use super::{PressureSolver, SolveCtx, SolveStats};
use crate::par::Par;
use crate::sph::neighbours::Chunk;
use crate::sph::neighbours::NeighbourLists;
use crate::sph::particles::{core, Attr, Particles};
use crate::sph::shared::{for_chunks, put, Out, PerChunk};
use pulp::x86::V4;
use std::ops::Range;

/// The fluid pairs `r` of a chunk.
#[inline(always)]
fn row(ch: &Chunk, r: Range<usize>) -> Row<'_> {
    Row {
        idx: &ch.idx[r.clone()],
        gx: &ch.gx[r.clone()],
        gy: &ch.gy[r.clone()],
        gz: &ch.gz[r],
    }
}

/// DFSPH settings.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DfsphConfig {
    /// Mean compression tolerance of the constant-density solve (5e-4 = 0.05 %).
    pub max_density_error: f64,
    /// Tolerance on mean divergence × dt (1e-3 = 0.1 % per step).
    pub max_divergence_error: f64,
    /// Run the divergence-free solve.
    pub divergence: bool,
    pub min_iterations: u32,
    pub max_iterations: u32,
    /// Share of the previous step's stiffness applied first (0 disables).
    pub warm_start: f32,
    /// Lattice wall samples carry a pressure of their own, solved with the
    /// fluid's (`wall_rows.rs`, Band et al. 2018 pressure boundaries);
    /// false: Akinci's one-sided term only.
    pub wall_pressure: bool,
}

impl Default for DfsphConfig {
    fn default() -> Self {
        Self {
            max_density_error: 5e-4,
            max_divergence_error: 1e-3,
            divergence: true,
            min_iterations: 2,
            max_iterations: 100,
            warm_start: 0.5,
            wall_pressure: false,
        }
    }
}

/// The DFSPH pressure solver.
#[derive(Clone, Debug, Default)]
pub struct Dfsph {
    pub config: DfsphConfig,
    /// Time step of the last constant-density solve (the step the stored
    /// stiffnesses belong to); 0 before the first.
    dt: f32,
    /// Wall rows (with [`DfsphConfig::wall_pressure`]).
    walls: WallState,
}

impl Dfsph {
    pub fn new(config: DfsphConfig) -> Self {
        Self {
            config,
            dt: 0.0,
            walls: WallState::default(),
        }
    }

    /// New stiffnesses of the wall rows (when walls carry pressure).
    fn walls_predict(&mut self, p: &Particles, ctx: &SolveCtx<'_>, acc: Acc, dt: f32, warm: Option<f32>) -> f64 {
        if let Some(w) = ctx.walls.filter(|_| self.config.wall_pressure) {
            let v = [core::VX, core::VY, core::VZ].map(|k| p.plane(k));
            let min = MIN_NEIGHBOURS_DIVERGENCE as u32;
            self.walls.predict(w, v, acc, dt, warm, min, V4::try_new(), ctx.par)
        } else {
            0.0
        }
    }

    /// One block step of the wall rows after the fluid's: new stiffnesses
    /// from the velocities the fluid rows have just corrected, then their
    /// velocity update (block Gauss–Seidel between fluid and wall rows).
    /// Returns the wall rows' mean error before the step.
    fn walls_step(&mut self, p: &mut Particles, ctx: &SolveCtx<'_>, acc: Acc, dt: f32, warm: Option<f32>) -> f64 {
        let e = self.walls_predict(p, ctx, acc, dt, warm);
        self.walls_apply(p, ctx, acc, dt);
        e
    }

    /// Fluid velocity update of the wall rows' stiffnesses.
    fn walls_apply(&mut self, p: &mut Particles, ctx: &SolveCtx<'_>, acc: Acc, dt: f32) {
        if let Some(w) = ctx.walls.filter(|_| self.config.wall_pressure) {
            let (c, _) = p.split_mut();
            let [_, _, _, vx, vy, vz, ..] = c;
            self.walls
                .apply(w, ctx.lists, [vx, vy, vz], acc, dt, V4::try_new(), ctx.par);
        }
    }
}

/// Neighbour count below which a particle's divergence is not corrected.
const MIN_NEIGHBOURS_DIVERGENCE: usize = 20;

impl PressureSolver for Dfsph {
    fn name(&self) -> &'static str {
        "dfsph"
    }

    fn attrs(&self) -> &'static [Attr] {
        &[
            Attr::Factor,
            Attr::Kappa,
            Attr::KappaV,
            Attr::Predicted,
            Attr::Stiffness,
        ]
    }

    fn before_forces(&mut self, p: &mut Particles, ctx: &SolveCtx<'_>, stats: &mut SolveStats) {
        if !self.config.divergence {
            factor(p, ctx.lists, ctx.volume, ctx.radius, ctx.par);
            return;
        }
        let c = self.config;
        let dt = ctx.dt;
        let n = p.len().max(1) as f64;
        // the first pass also computes α; with a warm start it sets the
        // stiffness to half the previous κ_V where compressed. κ_V is stored
        // as κ_V·dt (an impulse), so a changed dt rescales it.
        let warm = (c.warm_start > 0.0).then_some((Attr::KappaV, c.warm_start / dt));
        let d = Acc::Divergence;
        let mut err = predict(p, ctx, Mode::Divergence, dt, First { factor: true, warm }) / n;
        let mut werr = 0.0;
        if warm.is_some() {
            apply(p, ctx.lists, Attr::KappaV, ctx.volume, dt, ctx.par);
            werr = self.walls_step(p, ctx, d, dt, Some(c.warm_start / dt));
            err = predict(p, ctx, Mode::Divergence, dt, First::NONE) / n;
        } else {
            p.attr_mut(Attr::KappaV).fill(0.0);
            self.walls.reset(d);
        }
        let mut it = 0;
        while (err.max(werr) * dt as f64 > c.max_divergence_error || it < 1) && it < c.max_iterations {
            apply(p, ctx.lists, Attr::KappaV, ctx.volume, dt, ctx.par);
            werr = self.walls_step(p, ctx, d, dt, None);
            err = predict(p, ctx, Mode::Divergence, dt, First::NONE) / n;
            it += 1;
        }
        for k in p.attr_mut(Attr::KappaV) {
            *k *= dt;
        }
        self.walls.scale_divergence(dt);
        stats.divergence_iterations = it;
        stats.divergence_error = err * dt as f64;
    }

    fn pressure(&mut self, p: &mut Particles, ctx: &SolveCtx<'_>, stats: &mut SolveStats) {
        let c = self.config;
        let dt = ctx.dt;
        self.dt = dt;
        let n = p.len().max(1) as f64;
        let warm = (c.warm_start > 0.0).then_some((Attr::Kappa, c.warm_start));
        let d = Acc::Density;
        let mut err = predict(p, ctx, Mode::Density, dt, First { factor: false, warm }) / n;
        let mut werr = 0.0;
        if warm.is_some() {
            apply(p, ctx.lists, Attr::Kappa, ctx.volume, dt, ctx.par);
            werr = self.walls_step(p, ctx, d, dt, Some(c.warm_start));
            err = predict(p, ctx, Mode::Density, dt, First::NONE) / n;
        } else {
            p.attr_mut(Attr::Kappa).fill(0.0);
            self.walls.reset(d);
        }
        let mut it = 0;
        while (err.max(werr) > c.max_density_error || it < c.min_iterations) && it < c.max_iterations {
            apply(p, ctx.lists, Attr::Kappa, ctx.volume, dt, ctx.par);
            werr = self.walls_step(p, ctx, d, dt, None);
            err = predict(p, ctx, Mode::Density, dt, First::NONE) / n;
            it += 1;
        }
        stats.iterations = it;
        stats.density_error = err;
    }

    fn pressure_field(&self, p: &Particles, rho0: f32, out: &mut Vec<f32>) {
        out.clear();
        let rho = p.plane(crate::sph::particles::core::RHO);
        // before the first step nothing has acted (and κ_V is 0)
        let inv_dt = if self.dt > 0.0 { 1.0 / self.dt } else { 0.0 };
        let (kappa, kappa_v) = (p.attr(Attr::Kappa), p.attr(Attr::KappaV));
        let k = kappa.iter().zip(kappa_v).map(|(k, kv)| k + kv * inv_dt);
        out.extend(k.zip(rho).map(|(k, r)| -k * r * r / rho0));
    }

    fn wall_pairs(&self) -> bool {
        self.config.wall_pressure
    }

    fn wall_pressure_field(&self, n: usize, rho0: f32, out: &mut Vec<f32>) {
        let inv_dt = if self.dt > 0.0 { 1.0 / self.dt } else { 0.0 };
        self.walls.pressure_field(n, rho0, inv_dt, out);
    }

    /// The last constant-density step and, with wall rows, their accumulated
    /// stiffnesses (the warm start of the next solves): `[dt, κ_b…, κ_V,b·dt…]`.
    fn carried(&self, out: &mut Vec<f32>) {
        out.clear();
        out.push(self.dt);
        out.extend_from_slice(&self.walls.kappa);
        out.extend_from_slice(&self.walls.kappa_v);
    }

    fn restore_carried(&mut self, values: &[f32]) -> Result<(), String> {
        let Some((&dt, rows)) = values.split_first().filter(|(_, r)| r.len() % 2 == 0) else {
            return Err(format!(
                "the checkpoint carries {} values of DFSPH state: expected the time step and two \
                 stiffnesses per wall row",
                values.len()
            ));
        };
        let (k, kv) = rows.split_at(rows.len() / 2);
        self.dt = dt;
        self.walls.kappa.clear();
        self.walls.kappa.extend_from_slice(k);
        self.walls.kappa_v.clear();
        self.walls.kappa_v.extend_from_slice(kv);
        Ok(())
    }
}

/// What the first prediction of a solve does besides predicting.
#[derive(Clone, Copy)]
struct First {
    /// Compute the factor α of every particle first (in the same pass).
    factor: bool,
    /// Warm start: the stiffness is `share ×` the accumulator `acc` where the
    /// particle is compressed now (prediction > 0), else 0; `acc` is reset.
    warm: Option<(Attr, f32)>,
}

impl First {
    const NONE: First = First {
        factor: false,
        warm: None,
    };
}

/// The factor α of every particle (when the divergence solve, which computes
/// it in its first pass, is off).
fn factor(p: &mut Particles, lists: &NeighbourLists, volume: f32, radius: f32, par: &Par) {
    let eps = 1e-6 / (radius * radius);
    let out = Out::new(p.attr_mut(Attr::Factor));
    for_chunks(par, lists, |_, ch| {
        // SAFETY: chunks cover disjoint particle ranges.
        let a = unsafe { out.range(ch.begin..ch.end) };
        factor_rows(ch, 0, a, volume, eps);
    });
}

/// α of the chunk's particles `k0..k0 + a.len()` into `a`.
#[inline(always)]
fn factor_rows(ch: &Chunk, k0: usize, a: &mut [f32], volume: f32, eps: f32) {
    let n = a.len();
    let r = k0..k0 + n;
    let (s0, s1, s2, sq) = (
        &ch.gsx[r.clone()],
        &ch.gsy[r.clone()],
        &ch.gsz[r.clone()],
        &ch.gsq[r.clone()],
    );
    let (b0, b1, b2) = (&ch.bsx[r.clone()], &ch.bsy[r.clone()], &ch.bsz[r]);
    for k in 0..n {
        let (t0, t1, t2) = (volume * s0[k] + b0[k], volume * s1[k] + b1[k], volume * s2[k] + b2[k]);
        let d = t0 * t0 + t1 * t1 + t2 * t2 + volume * volume * sq[k];
        a[k] = if d > eps { -1.0 / d } else { 0.0 };
    }
}

#[derive(Clone, Copy, PartialEq)]
enum Mode {
    Density,
    Divergence,
}

/// Rows per block of a Jacobi pass: the pair sums of a block's particles are
/// taken first (one SIMD row body each), then the per-particle updates run
/// over the block as one loop the compiler vectorises across particles.
const BLOCK: usize = 64;

/// Predicted error per particle into `Predicted`, stiffness into `Stiffness`;
/// returns the sum of the errors.
fn predict(p: &mut Particles, ctx: &SolveCtx<'_>, mode: Mode, dt: f32, first: First) -> f64 {
    let (core, mut extra) = p.split_mut();
    let [_, _, _, vx, vy, vz, _, _, _, rho] = core;
    let (vx, vy, vz, rho) = (&*vx, &*vy, &*vz, &*rho);
    let oalpha = Out::new(extra[Attr::Factor as usize].take().unwrap());
    let opred = Out::new(extra[Attr::Predicted as usize].take().unwrap());
    let ostiff = Out::new(extra[Attr::Stiffness as usize].take().unwrap());
    let (oacc, share) = match first.warm {
        Some((acc, share)) => (Some(Out::new(extra[acc as usize].take().unwrap())), share),
        None => (None, 0.0),
    };
    let mut sums = PerChunk::new(0.0f64);
    let osum = sums.out();
    let (volume, inv_rho0) = (ctx.volume, 1.0 / ctx.rho0);
    let eps = 1e-6 / (ctx.radius * ctx.radius);
    let scale = match mode {
        Mode::Density => 1.0 / (dt * dt),
        Mode::Divergence => 1.0 / dt,
    };
    let simd = V4::try_new();
    assert_eq!(ctx.lists.particles(), vx.len(), "neighbour lists of other particles");
    for_chunks(ctx.par, ctx.lists, |ci, ch| {
        // SAFETY: chunks cover disjoint particle ranges; each pass reads α,
        // the accumulator and its outputs only at its own particles.
        let (alpha, pred, stiff) = unsafe {
            (
                oalpha.range(ch.begin..ch.end),
                opred.range(ch.begin..ch.end),
                ostiff.range(ch.begin..ch.end),
            )
        };
        // SAFETY: as above.
        let mut acc = oacc.as_ref().map(|o| unsafe { o.range(ch.begin..ch.end) });
        // the block loop, expanded once per body of the pair sum
        macro_rules! rows {
            ($div_of:expr) => {{
                let div_of = $div_of;
                let len = ch.end - ch.begin;
                let mut s = [0.0f32; BLOCK];
                let mut sum = 0.0f64;
                let mut k0 = 0;
                while k0 < len {
                    let m = BLOCK.min(len - k0);
                    let i0 = ch.begin + k0;
                    for q in 0..m {
                        let (i, fl) = (i0 + q, ch.fluid(k0 + q));
                        // a free-surface particle's divergence is not used
                        let surface = mode == Mode::Divergence
                            && fl.len() + ch.boundary(k0 + q).len() < MIN_NEIGHBOURS_DIVERGENCE;
                        s[q] = if surface {
                            0.0
                        } else {
                            div_of(row(ch, fl), [vx[i], vy[i], vz[i]])
                        };
                    }
                    let r = k0..k0 + m;
                    let (al, pr, st) = (&mut alpha[r.clone()], &mut pred[r.clone()], &mut stiff[r.clone()]);
                    if first.factor {
                        factor_rows(ch, k0, al, volume, eps);
                    }
                    let v = (&vx[i0..i0 + m], &vy[i0..i0 + m], &vz[i0..i0 + m]);
                    let bs = (&ch.bsx[r.clone()], &ch.bsy[r.clone()], &ch.bsz[r.clone()]);
                    match mode {
                        Mode::Density => {
                            let rh = &rho[i0..i0 + m];
                            for q in 0..m {
                                let sb = v.0[q] * bs.0[q] + v.1[q] * bs.1[q] + v.2[q] * bs.2[q];
                                let div = volume * s[q] + sb;
                                pr[q] = (rh[q] * inv_rho0 + dt * div - 1.0).max(0.0);
                            }
                        }
                        Mode::Divergence => {
                            let (off, boff) = (&ch.off[k0..k0 + m + 1], &ch.boff[k0..k0 + m + 1]);
                            for q in 0..m {
                                let sb = v.0[q] * bs.0[q] + v.1[q] * bs.1[q] + v.2[q] * bs.2[q];
                                let div = volume * s[q] + sb;
                                let nn = (off[q + 1] - off[q]) + (boff[q + 1] - boff[q]);
                                pr[q] = if (nn as usize) < MIN_NEIGHBOURS_DIVERGENCE {
                                    0.0
                                } else {
                                    div.max(0.0)
                                };
                            }
                        }
                    }
                    match acc.as_mut() {
                        None => {
                            for q in 0..m {
                                st[q] = pr[q] * al[q] * scale;
                            }
                        }
                        Some(acc) => {
                            let ac = &mut acc[r];
                            for q in 0..m {
                                st[q] = if pr[q] > 0.0 { share * ac[q] } else { 0.0 };
                                ac[q] = 0.0;
                            }
                        }
                    }
                    for &b in pr.iter() {
                        sum += b as f64;
                    }
                    k0 += m;
                }
                sum
            }};
        }
        let sum = match simd {
            // SAFETY: the lists were built for these particles (every index <
            // n), and the density pass sized the gradients to the pairs.
            Some(simd) => simd.vectorize(|| rows!(|r, vi| unsafe { divergence_v4(simd, r, vi, [vx, vy, vz]) })),
            None => rows!(|r, vi| divergence_scalar(r, vi, [vx, vy, vz])),
        };
        put(&osum, ci, sum);
    });
    sums.values(ctx.lists.chunks().len()).iter().sum()
}

/// `v_i += dt [V Σ_j (k_i + k_j) g_ij + k_i Σ_b B_ib]` and `acc_i += k_i`.
fn apply(p: &mut Particles, lists: &NeighbourLists, acc: Attr, volume: f32, dt: f32, par: &Par) {
    let (core, mut extra) = p.split_mut();
    let [_, _, _, vx, vy, vz, ..] = core;
    let stiff = &*extra[Attr::Stiffness as usize].take().unwrap();
    let oacc = Out::new(extra[acc as usize].take().unwrap());
    let (ovx, ovy, ovz) = (Out::new(vx), Out::new(vy), Out::new(vz));
    let simd = V4::try_new();
    assert_eq!(lists.particles(), stiff.len(), "neighbour lists of other particles");
    for_chunks(par, lists, |_, ch| {
        // SAFETY: chunks cover disjoint particle ranges; v is only written here.
        let (vx, vy, vz, acc) = unsafe {
            (
                ovx.range(ch.begin..ch.end),
                ovy.range(ch.begin..ch.end),
                ovz.range(ch.begin..ch.end),
                oacc.range(ch.begin..ch.end),
            )
        };
        macro_rules! rows {
            ($sum_of:expr) => {{
                let sum_of = $sum_of;
                let len = ch.end - ch.begin;
                let (mut s0, mut s1, mut s2) = ([0.0f32; BLOCK], [0.0f32; BLOCK], [0.0f32; BLOCK]);
                let mut k0 = 0;
                while k0 < len {
                    let m = BLOCK.min(len - k0);
                    let ks = &stiff[ch.begin + k0..ch.begin + k0 + m];
                    for q in 0..m {
                        [s0[q], s1[q], s2[q]] = sum_of(row(ch, ch.fluid(k0 + q)), ks[q]);
                    }
                    let r = k0..k0 + m;
                    let (b0, b1, b2) = (&ch.bsx[r.clone()], &ch.bsy[r.clone()], &ch.bsz[r.clone()]);
                    let (vx, vy, vz, ac) = (
                        &mut vx[r.clone()],
                        &mut vy[r.clone()],
                        &mut vz[r.clone()],
                        &mut acc[r],
                    );
                    for q in 0..m {
                        let ki = ks[q];
                        vx[q] += dt * (volume * s0[q] + ki * b0[q]);
                        vy[q] += dt * (volume * s1[q] + ki * b1[q]);
                        vz[q] += dt * (volume * s2[q] + ki * b2[q]);
                        ac[q] += ki;
                    }
                    k0 += m;
                }
            }};
        }
        match simd {
            // SAFETY: as in `predict`; `stiff` has one entry per particle.
            Some(simd) => simd.vectorize(|| rows!(|r, ki| unsafe { stiffness_v4(simd, r, ki, stiff) })),
            None => rows!(|r, ki| stiffness_scalar(r, ki, stiff)),
        }
    });
}
