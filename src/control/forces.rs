//! The control force on one fluid element (paper eqs. 6–9), shared by the
//! LBM raster and the SPH coupling.
//!
//! The passes gather, per set, the sums over the control particles `i`
//! around an element `e` (with `ω_i = V_c · influence_i · W(d_ie, h)`,
//! eq. 5, see [`super::set`] for `V_c`):
//!
//! ```text
//! χ = Σ ω_i            v = Σ ω_i v_i       t = Σ ω_i ṽ_i       a = Σ ω_i α_i n̂_ie
//! ```
//!
//! From them, over the time `span` the force is held (LBM: the update
//! interval; SPH: the step):
//!
//! * **velocity force** (eq. 7), `f_v = w_v Σ ω_i (v_i − v_ref) = w_v χ (v_p − v_ref)`
//!   with `v_p = v/χ` the interpolated control velocity. It relaxes the
//!   element towards `v_p` at rate `w_v χ`; integrated exactly over `span`
//!   with `v_ref` frozen, the velocity change is `k (v_p − v_ref)` with
//!   `k = 1 − exp(−w_v χ span)` ∈ [0, 1): an unbounded `w_v` gives full
//!   blending (`k → 1` in eq. 9), never an overshoot.
//!   `v_ref` is the element's velocity `v(e)` in [`ControlMode::Direct`] and
//!   the low-pass filtered `ṽ_f(e) = t/χ` in [`ControlMode::DetailPreserving`]
//!   (§3.3): the change `k (v_p − ṽ_f)` is smooth at scale `h`, so the
//!   high-frequency part `Δv_f = v − ṽ_f` passes unchanged (eq. 9). Since
//!   that change ignores the element's own velocity, an element already at
//!   or past `v_p` along the push gets none: without that rule a drop
//!   flying ahead of a lagging bulk gains `k (v_p − ṽ_f)` at every update,
//!   without limit; with it no element passes `v_p` by more than its own
//!   detail plus one push.
//! * **attraction** (eq. 6), `f_a = w_a a`, divided by `χ` where `χ > 1`
//!   (as the paper's authors did), so `|f_a| ≤ |w_a|`; its velocity change
//!   over `span` is capped so the element's speed along the pull does not
//!   pass `attraction_speed` (a terminal speed: no strength can accelerate
//!   fluid past it, however many updates follow).
//!
//! Several sets acting on one element (layers, blends) add their changes;
//! where their blend factors sum past 1 the velocity changes are scaled so
//! the result stays a convex blend.

/// Which velocity eq. 7 compares the control velocity with.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum ControlMode {
    /// No control forces (the sets are still evaluated for the record).
    Off,
    /// Eq. 7 with the element's own velocity `v(e)`.
    Direct,
    /// §3.3: eq. 7 with the filtered velocity `ṽ_f(e)`, preserving detail.
    #[default]
    DetailPreserving,
}

impl ControlMode {
    pub fn name(self) -> &'static str {
        match self {
            ControlMode::Off => "off",
            ControlMode::Direct => "direct",
            ControlMode::DetailPreserving => "detail_preserving",
        }
    }
}

/// Sums over one set's control particles around an element (see the module docs).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Sums {
    pub chi: f32,
    pub v: [f32; 3],
    pub t: [f32; 3],
    pub a: [f32; 3],
}

/// One set's force parameters for an update.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SetForce {
    /// `w_a` times the set's strength envelope.
    pub w_a: f32,
    /// `w_v` times the set's strength envelope.
    pub w_v: f32,
}

/// The change one set asks for.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Change {
    /// Velocity-force change over the span, `k (v_p − v_ref)`.
    pub dv: [f32; 3],
    /// Blend factor `k`.
    pub k: f32,
    /// Attraction change over the span.
    pub da: [f32; 3],
}

/// Eqs. 6, 7 (and 9) for one element and one set; see the module docs.
#[inline(always)]
pub fn element_change(
    s: &Sums,
    v_e: [f32; 3],
    mode: ControlMode,
    f: SetForce,
    span: f32,
    attraction_speed: f32,
) -> Change {
    let mut c = Change::default();
    if !(s.chi > 0.0) || mode == ControlMode::Off {
        return c;
    }
    let inv = 1.0 / s.chi;
    if f.w_v > 0.0 {
        c.k = 1.0 - (-(f.w_v * s.chi * span)).exp();
        for a in 0..3 {
            let v_ref = match mode {
                ControlMode::DetailPreserving => s.t[a] * inv,
                _ => v_e[a],
            };
            c.dv[a] = c.k * (s.v[a] * inv - v_ref);
        }
        if mode == ControlMode::DetailPreserving {
            // No push for an element already at or past the control
            // velocity along the push: with ṽ_f in place of v(e) the change
            // ignores the element's own velocity, so a drop flying ahead of
            // a lagging bulk would otherwise gain k (v_p − ṽ_f) at every
            // update. One push can still carry an element past v_p by its
            // own detail, never further.
            let m2 = c.dv[0] * c.dv[0] + c.dv[1] * c.dv[1] + c.dv[2] * c.dv[2];
            let room: f32 = (0..3).map(|a| (s.v[a] * inv - v_e[a]) * c.dv[a]).sum();
            if m2 > 0.0 && room <= 0.0 {
                c.dv = [0.0; 3];
            }
        }
    }
    if f.w_a != 0.0 {
        let norm = f.w_a * span / s.chi.max(1.0);
        let mut da = s.a.map(|x| x * norm);
        let m2 = da[0] * da[0] + da[1] * da[1] + da[2] * da[2];
        if m2 > 0.0 {
            // Attraction accelerates the element along its pull only up to
            // `attraction_speed`: the part of v_e already moving that way
            // uses up the allowance, so repeated updates cannot pile up speed.
            let m = m2.sqrt();
            let along = (v_e[0] * da[0] + v_e[1] * da[1] + v_e[2] * da[2]) / m;
            let allowed = (attraction_speed - along).max(0.0);
            if m > allowed {
                let r = allowed / m;
                da = da.map(|x| x * r);
            }
        }
        c.da = da;
    }
    c
}

/// The sum of several sets' changes on one element, kept a convex blend.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Combined {
    pub dv: [f32; 3],
    pub k: f32,
    pub da: [f32; 3],
}

impl Combined {
    #[inline]
    pub fn add(&mut self, c: &Change) {
        for a in 0..3 {
            self.dv[a] += c.dv[a];
            self.da[a] += c.da[a];
        }
        self.k += c.k;
    }

    /// Total velocity change over the span.
    #[inline]
    pub fn total(&self) -> [f32; 3] {
        let s = if self.k > 1.0 { 1.0 / self.k } else { 1.0 };
        [0, 1, 2].map(|a| self.dv[a] * s + self.da[a])
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sums(chi: f32, v: [f32; 3], t: [f32; 3]) -> Sums {
        Sums {
            chi,
            v: v.map(|x| x * chi),
            t: t.map(|x| x * chi),
            a: [0.0; 3],
        }
    }

    #[test]
    fn velocity_force_is_a_bounded_blend() {
        let s = sums(0.8, [1.0, 0.0, 0.0], [0.2, 0.0, 0.0]);
        let v_e = [0.5, 0.1, 0.0];
        for w_v in [0.0, 1e-3, 1.0, 1e3, 1e6, f32::MAX] {
            let f = SetForce { w_a: 0.0, w_v };
            let d = element_change(&s, v_e, ControlMode::Direct, f, 32.0, 0.05);
            assert!(d.k >= 0.0 && d.k <= 1.0 && d.dv.iter().all(|x| x.is_finite()));
            // direct: v_e + dv lies between v_e and v_p
            let x = v_e[0] + d.dv[0];
            assert!((0.5..=1.0).contains(&x), "w_v {w_v}: {x}");
            let p = element_change(&s, v_e, ControlMode::DetailPreserving, f, 32.0, 0.05);
            // detail-preserving: the change is k (v_p − ṽ_f), independent of v_e
            assert!((p.dv[0] - p.k * 0.8).abs() < 1e-6 && p.dv[1] == 0.0);
            // ... except for an element already past v_p along the push
            let past = element_change(&s, [1.2, 0.0, 0.0], ControlMode::DetailPreserving, f, 32.0, 0.05);
            assert_eq!(past.dv, [0.0; 3]);
        }
        let full = element_change(&s, v_e, ControlMode::Direct, SetForce { w_a: 0.0, w_v: 1e9 }, 1.0, 0.05);
        assert!((full.k - 1.0).abs() < 1e-6 && (v_e[0] + full.dv[0] - 1.0).abs() < 1e-6);
    }

    #[test]
    fn attraction_is_normalised_and_capped() {
        let s = Sums {
            chi: 3.0,
            a: [1.5, 0.0, 0.0],
            ..Sums::default()
        };
        let f = SetForce { w_a: 1e-3, w_v: 0.0 };
        let d = element_change(&s, [0.0; 3], ControlMode::DetailPreserving, f, 10.0, 1.0);
        assert!((d.da[0] - 1e-3 * 10.0 * 0.5).abs() < 1e-9);
        let huge = element_change(
            &s,
            [0.0; 3],
            ControlMode::Direct,
            SetForce { w_a: -1e6, w_v: 0.0 },
            10.0,
            0.05,
        );
        assert!((huge.da[0] + 0.05).abs() < 1e-7, "{:?}", huge.da);
        assert_eq!(
            element_change(&s, [0.0; 3], ControlMode::Off, f, 10.0, 1.0),
            Change::default()
        );
    }

    #[test]
    fn layers_stay_a_convex_blend() {
        let mut c = Combined::default();
        let s = sums(1.0, [1.0, 0.0, 0.0], [0.0; 3]);
        let f = SetForce { w_a: 0.0, w_v: 1e6 };
        for _ in 0..3 {
            c.add(&element_change(&s, [0.0; 3], ControlMode::Direct, f, 1.0, 0.05));
        }
        assert!((c.total()[0] - 1.0).abs() < 1e-6);
    }
}
