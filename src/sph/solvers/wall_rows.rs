//! DFSPH rows of the wall samples (Band et al. 2018, pressure boundaries, in
//! the constraint form of `dfsph.rs`): an active lattice wall sample `b`
//! (see [`WallPairs`]) has the constraint `C_b = ρ_b/ρ0 − 1` with
//! `∂C_b/∂x_f = g_fb`, so its stiffness `k_b` pushes each fluid neighbour by
//! `dt k_b g_fb` and the pair force becomes the symmetric `(k_f + k_b) g_fb`
//! (Akinci's one-sided `k_f g_fb` is the fluid row's own part). Jacobi as
//! for the fluid:
//!
//! * constant density: `ρ*_b/ρ0 = ρ_b/ρ0 + dt Σ_f g_fb · v_f`,
//!   `k_b = max(ρ*_b/ρ0 − 1, 0) α_b / dt²`, `α_b = −1 / Σ_f |g_fb|²`;
//! * divergence: `k_b = max(Σ_f g_fb · v_f, 0) α_b / dt` (0 below 20
//!   neighbours, fluid and wall, as for the fluid);
//! * warm start and accumulators per wall sample (`κ_b`, `κ_V,b` as an
//!   impulse), pressure `p_b = −(κ_b + κ_V,b/dt) ρ0` (the sample at ρ0).
//!
//! The solve (`dfsph.rs`) runs these rows after the fluid rows in every
//! iteration (block Gauss–Seidel) and also stops only when their mean error
//! (over the rows with `α_b ≠ 0`) is below the tolerance;
//! `SolveStats::density_error` stays the fluid's.

use crate::par::Par;
use crate::sph::neighbours::NeighbourLists;
use crate::sph::shared::Out;
use crate::sph::wall_pairs::{WallPairs, NONE};

/// Density ratio below which a wall row takes no part in the divergence
/// solve: a sample that the fluid does not fill (the second wall layer, or
/// wall above the free surface) has only fluid neighbours at the edge of the
/// support, whose tiny gradients would make `α_b` unbounded.
const MIN_RATIO_DIVERGENCE: f32 = 0.999;

/// Active slots per work item.
const SLOTS: usize = 256;

/// Per wall sample accumulators and per active slot iterates.
#[derive(Clone, Debug, Default)]
pub(super) struct WallState {
    /// `κ_b` per wall sample.
    pub kappa: Vec<f32>,
    /// `κ_V,b · dt` per wall sample.
    pub kappa_v: Vec<f32>,
    /// Stiffness per active slot.
    stiff: Vec<f32>,
    /// Per work item: sum of the predicted errors, rows.
    sums: Vec<(f64, u32)>,
}

/// Which accumulator a solve uses.
#[derive(Clone, Copy, PartialEq)]
pub(super) enum Acc {
    Density,
    Divergence,
}

impl WallState {
    fn acc(&mut self, a: Acc) -> &mut Vec<f32> {
        match a {
            Acc::Density => &mut self.kappa,
            Acc::Divergence => &mut self.kappa_v,
        }
    }

    /// New stiffnesses of the active wall rows from the fluid velocities `v`.
    /// With `warm = Some(share)` they are `share ×` the accumulator where the
    /// row is compressed now, and every accumulator is reset. Returns the mean
    /// error of the rows with `α_b ≠ 0` (compression, or divergence for the
    /// divergence solve).
    #[allow(clippy::too_many_arguments)]
    pub fn predict(
        &mut self,
        w: &WallPairs,
        v: [&[f32]; 3],
        acc: Acc,
        dt: f32,
        warm: Option<f32>,
        min_neighbours: u32,
        par: &Par,
    ) -> f64 {
        let n = w.active.len();
        let nb = w.samples();
        for a in [&mut self.kappa, &mut self.kappa_v] {
            if a.len() != nb {
                a.clear();
                a.resize(nb, 0.0);
            }
        }
        self.stiff.resize(n, 0.0);
        let (divergence, scale) = match acc {
            Acc::Density => (false, 1.0 / (dt * dt)),
            Acc::Divergence => (true, 1.0 / dt),
        };
        let accv = match acc {
            Acc::Density => &self.kappa,
            Acc::Divergence => &self.kappa_v,
        };
        let items = n.div_ceil(SLOTS);
        self.sums.resize(items, (0.0, 0));
        let ost = Out::new(&mut self.stiff);
        let osum = Out::new(&mut self.sums);
        par.for_each(items, |c| {
            let r = c * SLOTS..((c + 1) * SLOTS).min(n);
            // SAFETY: disjoint slot ranges per work item.
            let st = unsafe { ost.range(r.clone()) };
            // SAFETY: item c is the only writer of slot c.
            let sum = unsafe { &mut osum.range(c..c + 1)[0] };
            *sum = (0.0, 0);
            for (k, s) in r.enumerate() {
                let mut div = 0.0f32;
                for p in w.off[s] as usize..w.off[s + 1] as usize {
                    let f = w.fluid[p] as usize;
                    div += w.gx[p] * v[0][f] + w.gy[p] * v[1][f] + w.gz[p] * v[2][f];
                }
                let pred = if divergence {
                    if w.ratio[s] < MIN_RATIO_DIVERGENCE || w.neighbours[s] < min_neighbours {
                        0.0
                    } else {
                        div.max(0.0)
                    }
                } else {
                    (w.ratio[s] + dt * div - 1.0).max(0.0)
                };
                if w.alpha[s] != 0.0 {
                    sum.0 += pred as f64;
                    sum.1 += 1;
                }
                st[k] = match warm {
                    None => pred * w.alpha[s] * scale,
                    Some(share) if pred > 0.0 => share * accv[w.active[s] as usize],
                    Some(_) => 0.0,
                };
            }
        });
        if warm.is_some() {
            self.acc(acc).fill(0.0);
        }
        let (e, m) = self.sums[..items]
            .iter()
            .fold((0.0, 0u32), |a, b| (a.0 + b.0, a.1 + b.1));
        if m > 0 {
            e / m as f64
        } else {
            0.0
        }
    }

    /// `v_f += dt k_b g_fb` over every wall pair, and `acc_b += k_b`.
    pub fn apply(&mut self, w: &WallPairs, lists: &NeighbourLists, v: [&mut [f32]; 3], acc: Acc, dt: f32, par: &Par) {
        let [vx, vy, vz] = v;
        let (ovx, ovy, ovz) = (Out::new(vx), Out::new(vy), Out::new(vz));
        let stiff = &self.stiff;
        let chunks = lists.chunks();
        par.for_each(chunks.len(), |c| {
            let (ch, cw) = (&chunks[c], &w.chunks[c]);
            // SAFETY: chunks cover disjoint particle ranges.
            let (vx, vy, vz) = unsafe {
                (
                    ovx.range(ch.begin..ch.end),
                    ovy.range(ch.begin..ch.end),
                    ovz.range(ch.begin..ch.end),
                )
            };
            for k in 0..ch.end - ch.begin {
                let (mut s0, mut s1, mut s2) = (0.0f32, 0.0f32, 0.0f32);
                for q in ch.boundary(k) {
                    let s = cw.slot[q];
                    if s == NONE {
                        continue;
                    }
                    let kb = stiff[s as usize];
                    s0 += kb * cw.gx[q];
                    s1 += kb * cw.gy[q];
                    s2 += kb * cw.gz[q];
                }
                vx[k] += dt * s0;
                vy[k] += dt * s1;
                vz[k] += dt * s2;
            }
        });
        let active = &w.active;
        let a = match acc {
            Acc::Density => &mut self.kappa,
            Acc::Divergence => &mut self.kappa_v,
        };
        for (s, &b) in active.iter().enumerate() {
            a[b as usize] += self.stiff[s];
        }
    }

    /// Reset the accumulator of a solve that starts cold.
    pub fn reset(&mut self, acc: Acc) {
        self.acc(acc).fill(0.0);
    }

    /// `κ_V` as an impulse (after the divergence solve of length `dt`).
    pub fn scale_divergence(&mut self, dt: f32) {
        for k in &mut self.kappa_v {
            *k *= dt;
        }
    }

    /// Pressure of every wall sample (0 where none acted).
    pub fn pressure_field(&self, nb: usize, rho0: f32, inv_dt: f32, out: &mut Vec<f32>) {
        out.clear();
        if self.kappa.len() != nb {
            out.resize(nb, 0.0);
            return;
        }
        out.extend(
            self.kappa
                .iter()
                .zip(&self.kappa_v)
                .map(|(k, kv)| -(k + kv * inv_dt) * rho0),
        );
    }
}
