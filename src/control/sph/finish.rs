//! The per-element passes of an SPH control update ([`super::SphControl`]):
//! combining the sets' element sums into each fluid particle's velocity change
//! (eqs. 6–9, [`Finish`]), the SIMD pass over a tile of binned fluid particles
//! ([`TileOp`]), and the α_i and ṽ_i of each control particle from its
//! gathered sums (eq. 4, §3.3).

#![allow(clippy::neg_cmp_op_on_partial_ord)]

use crate::control::bins::{self, Emitter, FluidBins, SumPlanes, SyncPtr};
use crate::control::forces::{element_change, Combined, ControlMode, SetForce, Sums};
use crate::control::set::ControlSet;

/// What the per-element combination of the sets needs.
#[derive(Clone, Copy)]
pub(super) struct Finish {
    pub(super) mode: ControlMode,
    pub(super) span: f32,
    pub(super) attraction_speed: f32,
    pub(super) fade: bool,
    pub(super) gravity: [f32; 3],
}

impl Finish {
    /// The velocity change of one element and its high-pass energy density
    /// `|v_e − ṽ_f|²`, or `None` outside every set's reach. `sums(s)` gives
    /// set `s`'s element sums.
    #[inline(always)]
    pub(super) fn element(
        &self,
        forces: &[SetForce],
        active: &[bool],
        v_e: [f32; 3],
        mut sums: impl FnMut(usize) -> Sums,
    ) -> Option<([f32; 3], f32)> {
        let mut comb = Combined::default();
        let (mut chi_all, mut t_all, mut chi_att) = (0.0f32, [0.0f32; 3], 0.0f32);
        for (s, &force) in forces.iter().enumerate() {
            if !active[s] {
                continue;
            }
            let sums = sums(s);
            if !(sums.chi > 0.0) {
                continue;
            }
            comb.add(&element_change(
                &sums,
                v_e,
                self.mode,
                force,
                self.span,
                self.attraction_speed,
            ));
            chi_all += sums.chi;
            for a in 0..3 {
                t_all[a] += sums.t[a];
            }
            if force.w_a > 0.0 {
                chi_att += sums.chi;
            }
        }
        if !(chi_all > 0.0) {
            return None;
        }
        let mut d = comb.total();
        if self.fade {
            for a in 0..3 {
                d[a] -= self.gravity[a] * chi_att.min(1.0) * self.span;
            }
        }
        let hp: f32 = (0..3).map(|a| (v_e[a] - t_all[a] / chi_all).powi(2)).sum();
        Some((d, hp))
    }
}

/// Coverage `α_i` and filtered velocity `ṽ_i` from the gathered fluid sums
/// `[Σ V_e W, Σ V_e W v_e]` per control particle; returns the well-covered count
/// and the coverage sum.
pub(super) fn take_gathered(set: &mut ControlSet, gathered: &[[f32; 4]]) -> (usize, f64) {
    let (mut covered, mut coverage) = (0usize, 0.0f64);
    for (i, g) in gathered.iter().enumerate() {
        let (alpha, tv) = alpha_and_filtered(set, i, g);
        set.alpha[i] = alpha;
        (set.tx[i], set.ty[i], set.tz[i]) = (tv[0], tv[1], tv[2]);
        covered += usize::from(set.alpha[i] < 0.1);
        coverage += 1.0 - set.alpha[i] as f64;
    }
    (covered, coverage)
}

/// Vector offsets listed per control particle (more are enumerated run by run).
const MAX_VECTORS: usize = 1024;

/// Gather and scatter of one tile's control particles, in one SIMD
/// dispatch: each particle's gather gives its `α_i`, `ṽ_i` (also written to
/// `gathered`), then its scatter goes over the same runs.
pub(super) struct TileOp<'a> {
    pub(super) bins: &'a FluidBins,
    pub(super) set: &'a ControlSet,
    pub(super) ids: &'a [u32],
    pub(super) acc: SumPlanes,
    /// `[Σ V_e W, Σ V_e W v_e]` per control particle.
    pub(super) gathered: SyncPtr,
    /// `V_e` times the kernel normalisation.
    pub(super) scale: f32,
    pub(super) h2: f32,
    pub(super) reach: f32,
    pub(super) attract: bool,
}

impl pulp::WithSimd for TileOp<'_> {
    type Output = ();
    #[inline(always)]
    fn with_simd<S: pulp::Simd>(self, simd: S) {
        let (set, bins) = (self.set, self.bins);
        let weight = set.volume() * set.kernel().norm();
        let lanes = S::F32_LANES;
        let mut offsets = [0u32; MAX_VECTORS];
        for &i in self.ids {
            let i = i as usize;
            let p = [set.x[i], set.y[i], set.z[i]];
            let listed = bins.vectors(p, self.reach, lanes, &mut offsets);
            let mut g = bins::Gathering::new(simd, p, self.h2);
            // the vectors with a pair: a third of those listed have none
            let live = match listed {
                Some(n) => Some(g.vectors_keeping_live(simd, bins, &mut offsets[..n])),
                None => {
                    bins.for_each_run(p, self.reach, lanes, |first, last| g.run(simd, bins, first, last));
                    None
                }
            };
            let sums = g.sums(simd).map(|x| x * self.scale);
            // SAFETY: control particle i belongs to this tile only, so entry i
            // is written once; `gathered` holds 4 floats per particle.
            unsafe {
                for (c, x) in sums.into_iter().enumerate() {
                    *self.gathered.get().add(4 * i + c) = x;
                }
            }
            let (alpha, t) = alpha_and_filtered(set, i, &sums);
            let e = Emitter {
                p,
                weight: weight * set.influence[i],
                v: [set.vx[i], set.vy[i], set.vz[i]],
                t,
                alpha,
            };
            let em = bins::Emitting::new(simd, &e, self.h2, self.attract);
            // SAFETY: see `SphControl::tiles`: tiles of one colour run
            // together and reach disjoint rows of cells; the offsets are this
            // particle's vectors.
            unsafe {
                match live {
                    Some(n) => em.vectors(simd, bins, &offsets[..n], &self.acc),
                    None => bins.for_each_run(p, self.reach, lanes, |first, last| {
                        em.run(simd, bins, first, last, &self.acc)
                    }),
                }
            }
        }
    }
}

/// Coverage `α_i` (eq. 4) and filtered velocity `ṽ_i` (§3.3) of control
/// particle `i` from its fluid sums `[Σ V_e W, Σ V_e W v_e]`; with no fluid
/// around, `ṽ_i` is the particle's own velocity.
#[inline(always)]
pub(super) fn alpha_and_filtered(set: &ControlSet, i: usize, g: &[f32; 4]) -> (f32, [f32; 3]) {
    let alpha = 1.0 - g[0].min(1.0);
    let t = if g[0] > 0.0 {
        [g[1] / g[0], g[2] / g[0], g[3] / g[0]]
    } else {
        [set.vx[i], set.vy[i], set.vz[i]]
    };
    (alpha, t)
}
