//! Control particles from functions of time (paper §3.1 (a), as in Foster &
//! Metaxas 1997 and Fattal & Lischinski 2004): a moving sphere, a rotating
//! column, a vortex ring, and a rigid particle cloud moved along keyframed
//! offsets. Each samples its shape on a regular lattice of spacing `s`
//! (centred on the shape) and reports that spacing, so the set's default
//! radius is 2.5 s (paper §3.2). Velocities are exact (analytic).

use super::error::ControlError;
use super::set::ControlFunction;
use super::track::Keys;

/// Regular points of spacing `s` inside `inside` over the box `c ± half`.
fn lattice_in(c: [f32; 3], half: [f32; 3], s: f32, inside: impl Fn([f32; 3]) -> bool) -> Vec<[f32; 3]> {
    let n = half.map(|h| (h / s).floor() as i64);
    let mut pts = Vec::new();
    for k in -n[2]..=n[2] {
        for j in -n[1]..=n[1] {
            for i in -n[0]..=n[0] {
                let p = [c[0] + i as f32 * s, c[1] + j as f32 * s, c[2] + k as f32 * s];
                if inside(p) {
                    pts.push(p);
                }
            }
        }
    }
    pts
}

fn check(name: &str, values: &[(&str, f32)]) -> Result<(), ControlError> {
    for &(k, v) in values {
        if !(v > 0.0 && v.is_finite()) {
            return Err(ControlError::Config(format!(
                "{name}: {k} = {v} must be positive and finite"
            )));
        }
    }
    Ok(())
}

/// A sample spacing coarser than the shape it samples leaves at most one
/// particle, a set with no shape at all.
fn fits(name: &str, spacing: f32, size: f32, what: &str) -> Result<(), ControlError> {
    if spacing > size {
        return Err(ControlError::Config(format!(
            "{name}: spacing {spacing} is larger than its {what} {size}, so it samples at most one particle; \
             give a spacing below {size} (a few samples across at least)"
        )));
    }
    Ok(())
}

fn finite(name: &str, v: &[f32]) -> Result<(), ControlError> {
    if v.iter().all(|c| c.is_finite()) {
        Ok(())
    } else {
        Err(ControlError::Config(format!("{name}: {v:?} must be finite")))
    }
}

const MAX_PARTICLES: usize = 50_000_000;

fn too_many(name: &str, n: usize) -> Result<(), ControlError> {
    if n > MAX_PARTICLES {
        return Err(ControlError::Config(format!(
            "{name}: {n} samples exceed {MAX_PARTICLES}; raise the spacing"
        )));
    }
    Ok(())
}

fn estimate(volume: f32, s: f32) -> usize {
    (volume / (s * s * s)) as usize
}

/// A solid sphere of particles moving with constant velocity:
/// `p(τ) = p₀ + u τ`.
pub struct MovingSphere {
    rest: [Vec<f32>; 3],
    velocity: [f32; 3],
    spacing: f32,
}

impl MovingSphere {
    /// # Errors
    /// [`ControlError::Config`] for a non-positive radius/spacing or too many samples.
    pub fn new(centre: [f32; 3], radius: f32, velocity: [f32; 3], spacing: f32) -> Result<Self, ControlError> {
        check("moving sphere", &[("radius", radius), ("spacing", spacing)])?;
        fits("moving sphere", spacing, 2.0 * radius, "diameter")?;
        finite("moving sphere centre/velocity", &[centre, velocity].concat())?;
        too_many("moving sphere", estimate(4.2 * radius.powi(3), spacing))?;
        let pts = lattice_in(centre, [radius; 3], spacing, |p| {
            (0..3).map(|a| (p[a] - centre[a]).powi(2)).sum::<f32>() <= radius * radius
        });
        Ok(Self {
            rest: [0, 1, 2].map(|a| pts.iter().map(|p| p[a]).collect()),
            velocity,
            spacing,
        })
    }
}

impl ControlFunction for MovingSphere {
    fn len(&self) -> usize {
        self.rest[0].len()
    }
    fn eval(&self, tau: f64, pos: [&mut [f32]; 3], vel: [&mut [f32]; 3]) {
        for (a, (p, v)) in pos.into_iter().zip(vel).enumerate() {
            let d = (self.velocity[a] as f64 * tau) as f32;
            for (o, &r) in p.iter_mut().zip(&self.rest[a]) {
                *o = r + d;
            }
            v.fill(self.velocity[a]);
        }
    }
    fn spacing(&self) -> Option<f32> {
        Some(self.spacing)
    }
}

/// A vertical (y) column of particles spinning about its axis with angular
/// speed `omega`: `v = ω ŷ × (p − axis)`.
pub struct RotatingColumn {
    /// Polar rest coordinates: radius, angle, height.
    r: Vec<f32>,
    phi: Vec<f32>,
    y: Vec<f32>,
    axis: [f32; 2],
    omega: f32,
    spacing: f32,
}

impl RotatingColumn {
    /// Axis through `(axis_x, ·, axis_z)`, from height `y0` to `y1`.
    ///
    /// # Errors
    /// [`ControlError::Config`] for a bad radius, height or spacing.
    pub fn new(axis: [f32; 2], y0: f32, y1: f32, radius: f32, omega: f32, spacing: f32) -> Result<Self, ControlError> {
        check(
            "rotating column",
            &[("radius", radius), ("spacing", spacing), ("height", y1 - y0)],
        )?;
        fits("rotating column", spacing, 2.0 * radius, "diameter")?;
        finite("rotating column axis/omega", &[axis[0], axis[1], y0, omega])?;
        too_many("rotating column", estimate(3.2 * radius * radius * (y1 - y0), spacing))?;
        let c = [axis[0], 0.5 * (y0 + y1), axis[1]];
        let pts = lattice_in(c, [radius, 0.5 * (y1 - y0), radius], spacing, |p| {
            (p[0] - c[0]).powi(2) + (p[2] - c[2]).powi(2) <= radius * radius
        });
        Ok(Self {
            r: pts.iter().map(|p| (p[0] - c[0]).hypot(p[2] - c[2])).collect(),
            phi: pts.iter().map(|p| (p[2] - c[2]).atan2(p[0] - c[0])).collect(),
            y: pts.iter().map(|p| p[1]).collect(),
            axis,
            omega,
            spacing,
        })
    }
}

impl ControlFunction for RotatingColumn {
    fn len(&self) -> usize {
        self.r.len()
    }
    fn eval(&self, tau: f64, pos: [&mut [f32]; 3], vel: [&mut [f32]; 3]) {
        let [px, py, pz] = pos;
        let [vx, vy, vz] = vel;
        let turn = (self.omega as f64 * tau).rem_euclid(std::f64::consts::TAU);
        for i in 0..self.r.len() {
            let a = self.phi[i] as f64 + turn;
            let (s, c) = a.sin_cos();
            let (rx, rz) = ((self.r[i] as f64 * c) as f32, (self.r[i] as f64 * s) as f32);
            px[i] = self.axis[0] + rx;
            py[i] = self.y[i];
            pz[i] = self.axis[1] + rz;
            // ω ŷ × r with the angle measured from x towards z: d/dτ (r cos, r sin) = ω(−r sin, r cos)
            vx[i] = -self.omega * rz;
            vy[i] = 0.0;
            vz[i] = self.omega * rx;
        }
    }
    fn spacing(&self) -> Option<f32> {
        Some(self.spacing)
    }
}

/// A vortex ring: particles filling a torus (ring radius `ring`, core radius
/// `core`) around `axis` (unit vector), swirling about the core circle with
/// speed `swirl` at the core's edge (solid-body inside the core) and
/// travelling along the axis with speed `travel`.
pub struct VortexRing {
    rest: Vec<[f32; 3]>,
    centre: [f32; 3],
    axis: [f32; 3],
    ring: f32,
    core: f32,
    swirl: f32,
    travel: f32,
    spacing: f32,
}

fn dot(a: [f32; 3], b: [f32; 3]) -> f32 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

impl VortexRing {
    /// # Errors
    /// [`ControlError::Config`] for a degenerate axis, radii with `core ≥ ring`, or a bad spacing.
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        centre: [f32; 3],
        axis: [f32; 3],
        ring: f32,
        core: f32,
        swirl: f32,
        travel: f32,
        spacing: f32,
    ) -> Result<Self, ControlError> {
        check(
            "vortex ring",
            &[("ring radius", ring), ("core radius", core), ("spacing", spacing)],
        )?;
        finite(
            "vortex ring centre/axis/speeds",
            &[centre[0], centre[1], centre[2], swirl, travel],
        )?;
        let len = dot(axis, axis).sqrt();
        if !(len > 0.0 && len.is_finite()) {
            return Err(ControlError::Config(format!(
                "vortex ring: axis {axis:?} must be a non-zero vector"
            )));
        }
        if core >= ring {
            return Err(ControlError::Config(format!(
                "vortex ring: core radius {core} must be below the ring radius {ring}"
            )));
        }
        fits("vortex ring", spacing, 2.0 * core, "core diameter")?;
        let axis = axis.map(|c| c / len);
        too_many("vortex ring", estimate(20.0 * ring * core * core, spacing))?;
        let reach = ring + core;
        let rest = lattice_in([0.0; 3], [reach; 3], spacing, |p| {
            let h = dot(p, axis);
            let q = (dot(p, p) - h * h).max(0.0).sqrt();
            (q - ring).powi(2) + h * h <= core * core
        });
        Ok(Self {
            rest,
            centre,
            axis,
            ring,
            core,
            swirl,
            travel,
            spacing,
        })
    }

    /// Velocity of a ring-frame offset `p` (relative to the centre).
    fn velocity(&self, p: [f32; 3]) -> [f32; 3] {
        let h = dot(p, self.axis);
        let radial = [0, 1, 2].map(|a| p[a] - h * self.axis[a]);
        let q = dot(radial, radial).sqrt();
        let mut v = self.axis.map(|c| c * self.travel);
        if q > 0.0 {
            let e_r = radial.map(|c| c / q);
            // offset from the core circle, in the (e_r, axis) plane
            let (dr, dh) = (q - self.ring, h);
            let d = (dr * dr + dh * dh).sqrt();
            if d > 0.0 {
                let speed = self.swirl * (d / self.core).min(1.0);
                // tangent of the circle around the core, oriented so the fluid
                // through the ring's hole moves along +axis (as in a ring
                // travelling that way)
                let t = [0, 1, 2].map(|a| (dh * e_r[a] - dr * self.axis[a]) / d);
                for a in 0..3 {
                    v[a] += speed * t[a];
                }
            }
        }
        v
    }
}

impl ControlFunction for VortexRing {
    fn len(&self) -> usize {
        self.rest.len()
    }
    fn eval(&self, tau: f64, pos: [&mut [f32]; 3], vel: [&mut [f32]; 3]) {
        let shift = (self.travel as f64 * tau) as f32;
        let [px, py, pz] = pos;
        let [vx, vy, vz] = vel;
        for (i, &r) in self.rest.iter().enumerate() {
            let v = self.velocity(r);
            px[i] = self.centre[0] + r[0] + shift * self.axis[0];
            py[i] = self.centre[1] + r[1] + shift * self.axis[1];
            pz[i] = self.centre[2] + r[2] + shift * self.axis[2];
            vx[i] = v[0];
            vy[i] = v[1];
            vz[i] = v[2];
        }
    }
    fn spacing(&self) -> Option<f32> {
        Some(self.spacing)
    }
}

/// A rigid particle cloud moved along a keyframed path: key `k` holds the
/// cloud translated by `offsets[k]` at `times[k]` (linear in between, held
/// outside, velocities from the motion).
///
/// # Errors
/// [`ControlError::Keys`] for times that do not increase or non-finite values.
pub fn path_keys(cloud: &[[f32; 3]], times: &[f64], offsets: &[[f32; 3]]) -> Result<Keys, ControlError> {
    if times.len() != offsets.len() {
        return Err(ControlError::Keys(format!(
            "path: {} times but {} offsets",
            times.len(),
            offsets.len()
        )));
    }
    let frames = offsets
        .iter()
        .map(|o| cloud.iter().map(|p| [p[0] + o[0], p[1] + o[1], p[2] + o[2]]).collect())
        .collect();
    Keys::new(times.to_vec(), frames)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn eval(f: &dyn ControlFunction, tau: f64) -> ([Vec<f32>; 3], [Vec<f32>; 3]) {
        let n = f.len();
        let mut p = [vec![0.0; n], vec![0.0; n], vec![0.0; n]];
        let mut v = [vec![0.0; n], vec![0.0; n], vec![0.0; n]];
        {
            let [a, b, c] = &mut p;
            let [d, e, g] = &mut v;
            f.eval(tau, [a, b, c], [d, e, g]);
        }
        (p, v)
    }

    /// Velocities equal the finite difference of positions (central, step 1e-3;
    /// tolerance 1e-2 relative to the largest speed).
    fn velocities_match_motion(f: &dyn ControlFunction, tau: f64) {
        let e = 1e-3;
        let (a, _) = eval(f, tau - e);
        let (b, _) = eval(f, tau + e);
        let (_, v) = eval(f, tau);
        let vmax = v.iter().flatten().fold(0.0f32, |m, c| m.max(c.abs())).max(1e-6);
        for ax in 0..3 {
            for i in 0..f.len() {
                let fd = ((b[ax][i] - a[ax][i]) as f64 / (2.0 * e)) as f32;
                assert!(
                    (fd - v[ax][i]).abs() < 1e-2 * vmax,
                    "axis {ax} particle {i}: {fd} vs {}",
                    v[ax][i]
                );
            }
        }
    }

    #[test]
    fn sphere_column_and_path_move_as_their_velocities_say() {
        let s = MovingSphere::new([5.0, 5.0, 5.0], 2.0, [0.5, 0.0, -0.25], 0.5).unwrap();
        assert!(s.len() > 100);
        velocities_match_motion(&s, 3.0);
        let c = RotatingColumn::new([4.0, 4.0], 0.0, 3.0, 2.0, 0.7, 0.5).unwrap();
        velocities_match_motion(&c, 1.3);
        let k = path_keys(&[[0.0; 3], [1.0, 0.0, 0.0]], &[0.0, 2.0], &[[0.0; 3], [4.0, 2.0, 0.0]]).unwrap();
        assert_eq!(k.len(), 2);
        assert!(MovingSphere::new([0.0; 3], -1.0, [0.0; 3], 0.5).is_err());
        // sampled coarser than the shape: at most one particle, refused
        assert!(MovingSphere::new([0.0; 3], 2.0, [0.0; 3], 4.0).is_ok());
        let e = MovingSphere::new([0.0; 3], 2.0, [0.0; 3], 4.5).err().unwrap();
        assert!(e.to_string().contains("larger than its diameter 4"), "{e}");
        assert!(RotatingColumn::new([4.0, 4.0], 0.0, 3.0, 2.0, 0.7, 4.5).is_err());
        assert!(VortexRing::new([0.0; 3], [0.0, 0.0, 1.0], 4.0, 1.5, 1.0, 0.0, 3.5).is_err());
    }

    #[test]
    fn vortex_ring_travels_and_swirls_about_its_core() {
        let r = VortexRing::new([0.0; 3], [0.0, 0.0, 2.0], 4.0, 1.5, 1.0, 0.25, 0.5).unwrap();
        assert!(r.len() > 100);
        let (p, v) = eval(&r, 0.0);
        // the fluid through the ring's hole moves forward, the outside backward
        let (mut inner, mut outer) = ((0.0f32, 0), (0.0f32, 0));
        for i in 0..r.len() {
            let q = (p[0][i].powi(2) + p[1][i].powi(2)).sqrt();
            if p[2][i].abs() < 0.3 {
                let acc = if q < 4.0 { &mut inner } else { &mut outer };
                acc.0 += v[2][i];
                acc.1 += 1;
            }
        }
        assert!(inner.0 / inner.1 as f32 > 0.25 && outer.0 / (outer.1 as f32) < 0.25);
        // swirl: velocity minus travel is perpendicular to the offset from the core circle
        for i in 0..r.len() {
            let q = (p[0][i].powi(2) + p[1][i].powi(2)).sqrt();
            let (dr, dh) = (q - 4.0, p[2][i]);
            let e_r = if q > 0.0 {
                [p[0][i] / q, p[1][i] / q]
            } else {
                [0.0, 0.0]
            };
            let w_r = v[0][i] * e_r[0] + v[1][i] * e_r[1];
            let w_h = v[2][i] - 0.25;
            assert!((w_r * dr + w_h * dh).abs() < 1e-4, "particle {i}");
        }
        assert!(VortexRing::new([0.0; 3], [0.0; 3], 4.0, 1.0, 1.0, 0.0, 0.5).is_err());
        assert!(VortexRing::new([0.0; 3], [0.0, 1.0, 0.0], 1.0, 2.0, 1.0, 0.0, 0.5).is_err());
    }
}
