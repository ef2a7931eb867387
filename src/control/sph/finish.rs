//! The per-element passes of an SPH control update ([`super::SphControl`]):
//! combining the sets' element sums into each fluid particle's velocity change
//! (eqs. 6–9, [`Finish`]) and the α_i and ṽ_i of each control particle from
//! its gathered sums (eq. 4, §3.3); the SIMD pass over a tile of binned fluid
//! particles is `tile.rs`.

#![allow(clippy::neg_cmp_op_on_partial_ord)]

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
