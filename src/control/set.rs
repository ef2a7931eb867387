//! A control set (paper §3.2): particles with position `p_i`, velocity `v_i`
//! and influence, one radius `h` (default 2.5 × the mean sample spacing), the
//! strengths `w_a` (attraction, eq. 6; negative repels) and `w_v` (velocity,
//! eq. 7), and a time track ([`Motion`] + [`Timing`]).
//!
//! State is structure of arrays. Per update the set is evaluated at the
//! current time into `x, y, z, vx, vy, vz`; the force passes then fill the
//! per-particle coverage factor `α_i` (eq. 4) and filtered fluid velocity
//! `ṽ_i` (§3.3).
//!
//! **Strength units.** Sums over control particles are taken with the
//! particle volume `V_c = s³` (`s` the sample spacing), so
//! `χ(e) = Σ_i V_c W(d_ie, h)` is ≈ 1 inside a well-sampled set whatever `h`
//! and `s` are. Eq. 6 and eq. 7 then read `f_a = w_a Σ α_i n̂ V_c W` and
//! `f_v = w_v Σ (v_i − v(e)) V_c W` per unit mass: `w_a` is an acceleration
//! and `w_v` a rate (1 / time), in the solver's units — the paper's global
//! constants with `V_c/ρ` folded in.

use super::error::ControlError;
use super::kernel::ControlKernel;
use super::track::{Keys, Timing};

/// A motion given by a function of track time (paper §3.1 (a)).
pub trait ControlFunction: Send + Sync {
    /// Number of particles (constant).
    fn len(&self) -> usize;
    /// Positions and velocities (per unit of track time) at track time `tau`.
    fn eval(&self, tau: f64, pos: [&mut [f32]; 3], vel: [&mut [f32]; 3]);
    /// Mean spacing of the samples, when the function knows it.
    fn spacing(&self) -> Option<f32> {
        None
    }
    /// Track-time span the function is meant for (`(0, 0)`: unbounded).
    fn span(&self) -> (f64, f64) {
        (0.0, 0.0)
    }
}

/// How a set's particles move over track time.
pub enum Motion {
    /// Keyframed particle sets (shapes, recordings, paths).
    Keys(Keys),
    /// A built-in or user function of time.
    Function(Box<dyn ControlFunction>),
}

impl Motion {
    pub fn len(&self) -> usize {
        match self {
            Motion::Keys(k) => k.len(),
            Motion::Function(f) => f.len(),
        }
    }

    fn span(&self) -> (f64, f64) {
        match self {
            Motion::Keys(k) => k.span(),
            Motion::Function(f) => f.span(),
        }
    }
}

/// User parameters of a set.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SetParams {
    /// Kernel support `h`; `None`: 2.5 × the sample spacing (paper §3.2).
    pub radius: Option<f32>,
    /// Sample spacing `s` (sets `V_c = s³`); `None`: measured as the mean
    /// nearest-neighbour distance of the first key.
    pub spacing: Option<f32>,
    /// Attraction strength `w_a` (acceleration; < 0 repels).
    pub w_a: f32,
    /// Velocity strength `w_v` (rate, ≥ 0).
    pub w_v: f32,
    pub timing: Timing,
}

impl Default for SetParams {
    fn default() -> Self {
        Self {
            radius: None,
            spacing: None,
            w_a: 0.0,
            w_v: 0.0,
            timing: Timing::default(),
        }
    }
}

/// What [`ControlSet::survey`] found.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Survey {
    /// The set acts at some surveyed time.
    pub active: bool,
    /// Some particle comes within `h` of the box at some surveyed time.
    pub reaches: bool,
    /// The largest particle speed seen (solver units).
    pub speed: f32,
    /// The particle and the time of that speed.
    pub fastest: (usize, f64),
    /// The kernel radius `h` exceeds the box's diagonal: every element the
    /// set reaches sits near its particles' centres, where the kernel is
    /// nearly flat.
    pub wider: bool,
}

/// One control set and its per-update state.
pub struct ControlSet {
    pub name: String,
    pub params: SetParams,
    motion: Motion,
    kernel: ControlKernel,
    /// `V_c`, the volume one control particle stands for.
    volume: f32,
    /// Per-particle influence multiplier (default 1).
    pub influence: Vec<f32>,
    pub x: Vec<f32>,
    pub y: Vec<f32>,
    pub z: Vec<f32>,
    pub vx: Vec<f32>,
    pub vy: Vec<f32>,
    pub vz: Vec<f32>,
    /// Coverage factor α_i of eq. 4 (1: no fluid around the particle).
    pub alpha: Vec<f32>,
    /// Filtered fluid velocity ṽ_i (§3.3).
    pub tx: Vec<f32>,
    pub ty: Vec<f32>,
    pub tz: Vec<f32>,
    /// Strength envelope at the last evaluation.
    strength: f32,
}

impl ControlSet {
    /// # Errors
    /// [`ControlError`] for strengths, radius, spacing or timing that cannot work.
    pub fn new(name: &str, motion: Motion, params: SetParams) -> Result<Self, ControlError> {
        let bad = |what: String| ControlError::Set {
            set: name.to_string(),
            what,
        };
        params.timing.validate().map_err(|e| bad(e.to_string()))?;
        if !params.w_a.is_finite() {
            return Err(bad(format!("w_a = {} must be finite", params.w_a)));
        }
        if !(params.w_v >= 0.0 && params.w_v.is_finite()) {
            return Err(bad(format!(
                "w_v = {} must be ≥ 0 and finite (0 turns the velocity force off)",
                params.w_v
            )));
        }
        for (n, v) in [("radius", params.radius), ("spacing", params.spacing)] {
            if let Some(v) = v {
                if !(v > 0.0 && v.is_finite()) {
                    return Err(bad(format!("{n} = {v} must be positive and finite")));
                }
            }
        }
        let n = motion.len();
        let mut set = Self {
            name: name.to_string(),
            params,
            motion,
            kernel: ControlKernel::new(1.0),
            volume: 1.0,
            influence: vec![1.0; n],
            x: vec![0.0; n],
            y: vec![0.0; n],
            z: vec![0.0; n],
            vx: vec![0.0; n],
            vy: vec![0.0; n],
            vz: vec![0.0; n],
            alpha: vec![1.0; n],
            tx: vec![0.0; n],
            ty: vec![0.0; n],
            tz: vec![0.0; n],
            strength: 0.0,
        };
        let (t0, _) = set.motion.span();
        set.eval_raw(t0, 1.0);
        let spacing = match (params.spacing, &set.motion) {
            (Some(s), _) => Some(s),
            (None, Motion::Function(f)) => f.spacing().or_else(|| mean_spacing(&set.x, &set.y, &set.z)),
            (None, Motion::Keys(_)) => mean_spacing(&set.x, &set.y, &set.z),
        };
        let (h, s) = match (params.radius, spacing) {
            (Some(h), Some(s)) => (h, s),
            (None, Some(s)) => (2.5 * s, s),
            (Some(h), None) => (h, h / 2.5),
            (None, None) if n == 0 => (1.0, 0.4),
            (None, None) => {
                return Err(bad(
                    "a set of one particle (or coincident ones) has no sample spacing: give `radius` or `spacing`"
                        .into(),
                ))
            }
        };
        // h², 1/h² and the particle volume s³ enter every weight: past f32's
        // range they turn into inf or 0 and the kernel into a flat 1 or nothing
        if !((h * h).is_finite() && (s * s * s).is_finite() && (1.0 / (h * h)).is_normal() && (s * s * s).is_normal()) {
            return Err(bad(format!(
                "radius h = {h:e} and sample spacing s = {s:e} (solver units) put h² or s³ outside single \
                 precision: give a `radius` and `spacing` of the order of the fluid's features"
            )));
        }
        set.kernel = ControlKernel::new(h);
        set.volume = s * s * s;
        Ok(set)
    }

    /// Particles in the set.
    pub fn len(&self) -> usize {
        self.x.len()
    }

    pub fn is_empty(&self) -> bool {
        self.x.is_empty()
    }

    pub fn kernel(&self) -> &ControlKernel {
        &self.kernel
    }

    /// `V_c` (see the module docs).
    pub fn volume(&self) -> f32 {
        self.volume
    }

    /// Strength envelope at the last [`evaluate`](Self::evaluate) (0: inactive).
    pub fn strength(&self) -> f32 {
        self.strength
    }

    /// Evaluate the track at simulated time `t`: positions, velocities and the
    /// strength envelope. Returns false (and leaves the particles) when the set
    /// does not act at `t`.
    pub fn evaluate(&mut self, t: f64) -> bool {
        self.strength = self.params.timing.strength(t);
        if self.strength == 0.0 || self.is_empty() {
            return false;
        }
        let (tau, rate) = self.params.timing.track_time(t, self.motion.span());
        self.eval_raw(tau, rate);
        true
    }

    fn eval_raw(&mut self, tau: f64, rate: f64) {
        let pos = [&mut self.x[..], &mut self.y[..], &mut self.z[..]];
        let vel = [&mut self.vx[..], &mut self.vy[..], &mut self.vz[..]];
        match &self.motion {
            Motion::Keys(k) => k.eval(tau, rate, pos, vel),
            Motion::Function(f) => {
                f.eval(tau, pos, [&mut self.vx[..], &mut self.vy[..], &mut self.vz[..]]);
                for v in [&mut self.vx, &mut self.vy, &mut self.vz] {
                    v.iter_mut().for_each(|c| *c = (*c as f64 * rate) as f32);
                }
            }
        }
    }

    /// Where and how fast the set moves over the simulated times `t0 ..= t1`,
    /// from `samples` evaluations spread evenly over them (the window's ends
    /// included): the fastest particle, and whether any particle ever comes
    /// within `h` of the box `lo ..= hi` (a set that never does exerts no
    /// force). The set's particles are left as they were.
    pub fn survey(&mut self, t0: f64, t1: f64, lo: [f32; 3], hi: [f32; 3], samples: usize) -> Survey {
        let saved = [&self.x, &self.y, &self.z, &self.vx, &self.vy, &self.vz].map(|v| v.clone());
        let strength = self.strength;
        let h = self.kernel.radius();
        let mut out = Survey {
            wider: (0..3).map(|c| (hi[c] - lo[c]).powi(2)).sum::<f32>() < h * h,
            ..Survey::default()
        };
        let w = &self.params.timing;
        let (a, b) = (t0.max(w.start), t1.min(w.end));
        let samples = samples.max(2);
        if a <= b {
            for k in 0..samples {
                let t = a + (b - a) * k as f64 / (samples - 1) as f64;
                if !self.evaluate(t) {
                    continue;
                }
                out.active = true;
                for i in 0..self.len() {
                    let p = [self.x[i], self.y[i], self.z[i]];
                    let d2: f32 = (0..3).map(|c| (lo[c] - p[c]).max(p[c] - hi[c]).max(0.0).powi(2)).sum();
                    out.reaches |= d2 < h * h;
                    let v2 = self.vx[i] * self.vx[i] + self.vy[i] * self.vy[i] + self.vz[i] * self.vz[i];
                    if v2 > out.speed * out.speed {
                        out.speed = v2.sqrt();
                        out.fastest = (i, t);
                    }
                }
            }
        }
        let [x, y, z, vx, vy, vz] = saved;
        (self.x, self.y, self.z, self.vx, self.vy, self.vz) = (x, y, z, vx, vy, vz);
        self.strength = strength;
        out
    }

    /// Bytes held by the set's per-particle arrays.
    pub fn bytes(&self) -> usize {
        self.len() * 11 * 4
    }
}

pub use super::spacing::mean_spacing;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn spacing_of_a_lattice_and_default_radius() {
        let mut pts = Vec::new();
        for k in 0..5 {
            for j in 0..4 {
                for i in 0..6 {
                    pts.push([i as f32 * 0.5, j as f32 * 0.5 + 3.0, k as f32 * 0.5]);
                }
            }
        }
        let keys = Keys::fixed(&pts).unwrap();
        let set = ControlSet::new("lattice", Motion::Keys(keys), SetParams::default()).unwrap();
        assert!((set.kernel().radius() - 1.25).abs() < 1e-6);
        assert!((set.volume() - 0.125).abs() < 1e-6);
    }

    #[test]
    fn survey_finds_the_fastest_particle_and_the_reach() {
        // two particles 1 apart (h = 2.5) moving +x at 3 per time unit from x = −20
        let keys = Keys::new(
            vec![0.0, 10.0],
            vec![
                vec![[-20.0, 0.0, 0.0], [-20.0, 1.0, 0.0]],
                vec![[10.0, 0.0, 0.0], [10.0, 1.0, 0.0]],
            ],
        )
        .unwrap();
        let mut set = ControlSet::new("moving", Motion::Keys(keys), SetParams::default()).unwrap();
        let before = (set.x.clone(), set.vx.clone());
        let s = set.survey(0.0, 10.0, [0.0; 3], [5.0; 3], 11);
        assert!(s.active && s.reaches);
        assert!((s.speed - 3.0).abs() < 1e-5, "{s:?}");
        assert_eq!(
            (set.x.clone(), set.vx.clone()),
            before,
            "the survey leaves the particles"
        );
        // only the first two time units: x ≤ −14, farther than h from the box
        let s = set.survey(0.0, 2.0, [0.0; 3], [5.0; 3], 11);
        assert!(s.active && !s.reaches, "{s:?}");
        // a window after the run: never active
        set.params.timing.start = 50.0;
        let s = set.survey(0.0, 10.0, [0.0; 3], [5.0; 3], 11);
        assert!(!s.active && !s.reaches);
    }

    #[test]
    fn refusals_name_the_set_and_value() {
        let one = Keys::fixed(&[[1.0, 2.0, 3.0]]).unwrap();
        let e = ControlSet::new("single", Motion::Keys(one), SetParams::default())
            .err()
            .unwrap();
        assert!(
            e.to_string().contains("single") && e.to_string().contains("radius"),
            "{e}"
        );
        let two = Keys::fixed(&[[0.0; 3], [1.0; 3]]).unwrap();
        let p = SetParams {
            w_v: -1.0,
            ..SetParams::default()
        };
        let e = ControlSet::new("neg", Motion::Keys(two), p).err().unwrap();
        assert!(e.to_string().contains("w_v = -1"), "{e}");
    }
}
