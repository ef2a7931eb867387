//! Time tracks of control particles (paper §3.1; the authors' solver did the
//! same, `../shared/reference.md` §1):
//!
//! * [`Keys`]: keyframed particle sets at increasing track times, linearly
//!   interpolated between the bracketing keys, **held** before the first and
//!   after the last key (velocity zero there). Velocities come from the
//!   motion (finite difference of the bracketing keys) unless given per key.
//! * [`Timing`]: when a set acts and how simulated time maps to track time —
//!   a start/end window outside which the set does nothing, an offset (track
//!   time at the start), a time scale and reversal (`τ → τ_first + τ_last − τ`,
//!   paper Fig. 2: fluid driven up the stairs by a reversed run flowing down),
//!   and fade-in/fade-out ramps of the set's strength, which blend one set
//!   into the next (paper Fig. 4: stairs → human figure → release).
//!
//! Units are the fluid solver's (LBM: cells and steps; SPH: metres and seconds).

use super::error::ControlError;

/// Keyframed positions (and optionally velocities) of one particle set.
#[derive(Clone, Debug, PartialEq)]
pub struct Keys {
    n: usize,
    times: Vec<f64>,
    /// Per key: x, y, z planes of `n` particles.
    pos: Vec<[Vec<f32>; 3]>,
    vel: Option<Vec<[Vec<f32>; 3]>>,
}

fn planes(points: &[[f32; 3]]) -> [Vec<f32>; 3] {
    [0, 1, 2].map(|a| points.iter().map(|p| p[a]).collect())
}

impl Keys {
    /// Keys at `times` (strictly increasing, finite), each with the same
    /// number of particles, all positions finite.
    ///
    /// # Errors
    /// [`ControlError::Keys`] naming the key and what is wrong.
    pub fn new(times: Vec<f64>, frames: Vec<Vec<[f32; 3]>>) -> Result<Self, ControlError> {
        let bad = |what: String| Err(ControlError::Keys(what));
        if times.is_empty() {
            return bad("a control set needs at least one key".into());
        }
        if times.len() != frames.len() {
            return bad(format!("{} key times but {} particle sets", times.len(), frames.len()));
        }
        let n = frames[0].len();
        for (k, (t, f)) in times.iter().zip(&frames).enumerate() {
            if !t.is_finite() {
                return bad(format!("key {k}: time {t} is not finite"));
            }
            if k > 0 && !(*t > times[k - 1]) {
                return bad(format!(
                    "key {k}: time {t} does not follow key {} at {}; key times must increase",
                    k - 1,
                    times[k - 1]
                ));
            }
            if f.len() != n {
                return bad(format!(
                    "key {k} has {} particles but key 0 has {n}; every key of a set holds the same particles",
                    f.len()
                ));
            }
            if let Some(i) = f.iter().position(|p| p.iter().any(|c| !c.is_finite())) {
                return bad(format!("key {k}: particle {i} has a non-finite position {:?}", f[i]));
            }
        }
        Ok(Self {
            n,
            pos: frames.iter().map(|f| planes(f)).collect(),
            times,
            vel: None,
        })
    }

    /// A set that does not move (one key at time 0).
    pub fn fixed(points: &[[f32; 3]]) -> Result<Self, ControlError> {
        Self::new(vec![0.0], vec![points.to_vec()])
    }

    /// Give velocities per key (same shape as the positions) instead of
    /// deriving them from the motion.
    ///
    /// # Errors
    /// [`ControlError::Keys`] when the shapes differ or a value is not finite.
    pub fn with_velocities(mut self, vels: Vec<Vec<[f32; 3]>>) -> Result<Self, ControlError> {
        if vels.len() != self.times.len() || vels.iter().any(|v| v.len() != self.n) {
            return Err(ControlError::Keys(format!(
                "velocities must be given for all {} keys × {} particles",
                self.times.len(),
                self.n
            )));
        }
        if vels.iter().flatten().flatten().any(|c| !c.is_finite()) {
            return Err(ControlError::Keys("a key velocity is not finite".into()));
        }
        self.vel = Some(vels.iter().map(|v| planes(v)).collect());
        Ok(self)
    }

    /// Particles per key.
    pub fn len(&self) -> usize {
        self.n
    }

    pub fn is_empty(&self) -> bool {
        self.n == 0
    }

    /// First and last key time.
    pub fn span(&self) -> (f64, f64) {
        (self.times[0], *self.times.last().unwrap_or(&self.times[0]))
    }

    /// Positions of key 0.
    pub fn first(&self) -> [&[f32]; 3] {
        [&self.pos[0][0], &self.pos[0][1], &self.pos[0][2]]
    }

    /// Positions and velocities at track time `tau`; velocities are per unit
    /// of track time times `dtau_dt` (per unit of simulated time).
    pub fn eval(&self, tau: f64, dtau_dt: f64, pos: [&mut [f32]; 3], vel: [&mut [f32]; 3]) {
        let (t0, t1) = self.span();
        let last = self.times.len() - 1;
        let (k, s, held) = if tau <= t0 {
            (0, 0.0, true)
        } else if tau >= t1 {
            (last, 0.0, true)
        } else {
            let k = self.times.partition_point(|&t| t <= tau) - 1;
            (k, (tau - self.times[k]) / (self.times[k + 1] - self.times[k]), false)
        };
        let [px, py, pz] = pos;
        let [vx, vy, vz] = vel;
        let (po, vo) = ([px, py, pz], [vx, vy, vz]);
        for a in 0..3 {
            let p0 = &self.pos[k][a];
            if held {
                po[a].copy_from_slice(p0);
                match &self.vel {
                    Some(v) => {
                        for (o, &v) in vo[a].iter_mut().zip(&v[k][a]) {
                            *o = (v as f64 * dtau_dt) as f32;
                        }
                    }
                    None => vo[a].fill(0.0),
                }
                continue;
            }
            let p1 = &self.pos[k + 1][a];
            let (sf, inv) = (s as f32, (dtau_dt / (self.times[k + 1] - self.times[k])) as f32);
            for i in 0..self.n {
                po[a][i] = p0[i] + sf * (p1[i] - p0[i]);
            }
            match &self.vel {
                Some(v) => {
                    let (v0, v1) = (&v[k][a], &v[k + 1][a]);
                    for i in 0..self.n {
                        vo[a][i] = ((v0[i] + sf * (v1[i] - v0[i])) as f64 * dtau_dt) as f32;
                    }
                }
                None => {
                    for i in 0..self.n {
                        vo[a][i] = (p1[i] - p0[i]) * inv;
                    }
                }
            }
        }
    }
}

/// When a set acts and how simulated time maps onto its track.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Timing {
    /// Simulated time the set starts acting.
    pub start: f64,
    /// Simulated time it stops acting (`f64::INFINITY`: never).
    pub end: f64,
    /// Track time at `start`; `None`: the track's first key time.
    pub offset: Option<f64>,
    /// Track time per unit of simulated time (> 0).
    pub scale: f64,
    /// Play the track backwards: track time `τ_first + τ_last − τ`.
    pub reverse: bool,
    /// Strength ramps from 0 at `start` to 1 at `start + fade_in`.
    pub fade_in: f64,
    /// Strength ramps from 1 at `end − fade_out` to 0 at `end`.
    pub fade_out: f64,
}

impl Default for Timing {
    fn default() -> Self {
        Self {
            start: 0.0,
            end: f64::INFINITY,
            offset: None,
            scale: 1.0,
            reverse: false,
            fade_in: 0.0,
            fade_out: 0.0,
        }
    }
}

impl Timing {
    /// # Errors
    /// [`ControlError::Timing`] for a window, scale or ramp that cannot work.
    pub fn validate(&self) -> Result<(), ControlError> {
        let bad = |m: String| Err(ControlError::Timing(m));
        if !self.start.is_finite() || self.end.is_nan() || !(self.end > self.start) {
            return bad(format!(
                "window start {} .. end {}: start must be finite and before end",
                self.start, self.end
            ));
        }
        if !(self.scale > 0.0 && self.scale.is_finite()) {
            return bad(format!(
                "time scale {} must be positive and finite (use `reverse` to play backwards)",
                self.scale
            ));
        }
        if self.offset.is_some_and(|o| !o.is_finite()) {
            return bad("time offset must be finite".into());
        }
        for (n, v) in [("fade_in", self.fade_in), ("fade_out", self.fade_out)] {
            if !(v >= 0.0 && v.is_finite()) {
                return bad(format!("{n} = {v} must be ≥ 0 and finite"));
            }
        }
        if self.end.is_finite() && self.fade_in + self.fade_out > self.end - self.start {
            return bad(format!(
                "fade_in + fade_out = {} exceeds the window length {}",
                self.fade_in + self.fade_out,
                self.end - self.start
            ));
        }
        Ok(())
    }

    /// Strength envelope in [0, 1] at simulated time `t` (0 outside the window).
    pub fn strength(&self, t: f64) -> f32 {
        if t < self.start || t > self.end {
            return 0.0;
        }
        let mut s = 1.0f64;
        if self.fade_in > 0.0 {
            s = s.min((t - self.start) / self.fade_in);
        }
        if self.fade_out > 0.0 && self.end.is_finite() {
            s = s.min((self.end - t) / self.fade_out);
        }
        s.clamp(0.0, 1.0) as f32
    }

    /// Track time at simulated time `t` and `dτ/dt`, for a track spanning
    /// `span = (τ_first, τ_last)`.
    pub fn track_time(&self, t: f64, span: (f64, f64)) -> (f64, f64) {
        let tau = self.offset.unwrap_or(span.0) + self.scale * (t - self.start);
        if self.reverse {
            (span.0 + span.1 - tau, -self.scale)
        } else {
            (tau, self.scale)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn line(k: usize) -> Keys {
        let times: Vec<f64> = (0..k).map(|i| i as f64).collect();
        let frames = (0..k)
            .map(|i| vec![[i as f32, 0.0, 0.0], [0.0, 2.0 * i as f32, 1.0]])
            .collect();
        Keys::new(times, frames).unwrap()
    }

    #[test]
    fn interpolates_holds_and_differentiates() {
        let k = line(3);
        let (mut p, mut v) = (
            [vec![0.0; 2], vec![0.0; 2], vec![0.0; 2]],
            [vec![0.0; 2], vec![0.0; 2], vec![0.0; 2]],
        );
        let run = |tau: f64, p: &mut [Vec<f32>; 3], v: &mut [Vec<f32>; 3]| {
            let [a, b, c] = p;
            let [d, e, f] = v;
            k.eval(tau, 1.0, [a, b, c], [d, e, f]);
        };
        run(0.25, &mut p, &mut v);
        assert_eq!((p[0][0], p[1][1], v[0][0], v[1][1]), (0.25, 0.5, 1.0, 2.0));
        run(-3.0, &mut p, &mut v);
        assert_eq!((p[0][0], v[0][0]), (0.0, 0.0));
        run(9.0, &mut p, &mut v);
        assert_eq!((p[0][0], p[1][1], v[1][1]), (2.0, 4.0, 0.0));
    }

    #[test]
    fn reversal_mirrors_track_time() {
        let t = Timing {
            start: 10.0,
            reverse: true,
            ..Timing::default()
        };
        assert_eq!(t.track_time(10.0, (0.0, 4.0)), (4.0, -1.0));
        assert_eq!(t.track_time(13.0, (0.0, 4.0)), (1.0, -1.0));
    }

    #[test]
    fn envelope_and_validation() {
        let t = Timing {
            start: 1.0,
            end: 5.0,
            fade_in: 1.0,
            fade_out: 2.0,
            ..Timing::default()
        };
        t.validate().unwrap();
        assert_eq!(
            [0.5, 1.5, 2.5, 4.0, 5.5].map(|x| t.strength(x)),
            [0.0, 0.5, 1.0, 0.5, 0.0]
        );
        assert!(Timing { scale: -1.0, ..t }.validate().is_err());
        assert!(Timing { fade_out: 3.5, ..t }.validate().is_err());
        assert!(Keys::new(vec![0.0, 0.0], vec![vec![[0.0; 3]], vec![[0.0; 3]]]).is_err());
        assert!(Keys::new(vec![0.0, 1.0], vec![vec![[0.0; 3]], vec![]]).is_err());
    }
}
