//! The control kernel of paper eq. 5: the normalised poly6 spline of
//! Müller et al. 2003 with support `h`,
//!
//! ```text
//! W(d, h) = 315 / (64 π h⁹) · (h² − d²)³   for d < h,   0 otherwise.
//! ```
//!
//! It is evaluated from `d²` (no square root) and integrates to 1 over the
//! ball of radius `h`.

/// Eq. 5 with its constants precomputed for one radius.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ControlKernel {
    h: f32,
    h2: f32,
    norm: f32,
}

impl ControlKernel {
    /// The kernel of support `h` (> 0, finite; checked by the caller's validation).
    pub fn new(h: f32) -> Self {
        let h2 = h * h;
        let norm = (315.0 / (64.0 * std::f64::consts::PI * (h as f64).powi(9))) as f32;
        Self { h, h2, norm }
    }

    /// Support radius.
    #[inline(always)]
    pub fn radius(&self) -> f32 {
        self.h
    }

    /// Squared support radius.
    #[inline(always)]
    pub fn radius2(&self) -> f32 {
        self.h2
    }

    /// The normalisation `315 / (64 π h⁹)`: `W = norm · (h² − d²)³` inside `h`.
    #[inline(always)]
    pub fn norm(&self) -> f32 {
        self.norm
    }

    /// `W(d, h)` from `d²`.
    #[inline(always)]
    pub fn w(&self, d2: f32) -> f32 {
        if d2 < self.h2 {
            let t = self.h2 - d2;
            self.norm * t * t * t
        } else {
            0.0
        }
    }

    /// `W(0, h)`, the kernel's peak.
    pub fn peak(&self) -> f32 {
        self.norm * self.h2 * self.h2 * self.h2
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn integrates_to_one_and_vanishes_at_the_support() {
        // Midpoint sum over a fine grid: within 1e-3 of the exact integral 1.
        for h in [0.3f32, 1.0, 2.5, 7.0] {
            let k = ControlKernel::new(h);
            let n = 80;
            let dx = 2.0 * h / n as f32;
            let mut s = 0.0f64;
            for i in 0..n {
                for j in 0..n {
                    for l in 0..n {
                        let p = [i, j, l].map(|c| -h + (c as f32 + 0.5) * dx);
                        s += k.w(p[0] * p[0] + p[1] * p[1] + p[2] * p[2]) as f64;
                    }
                }
            }
            s *= (dx as f64).powi(3);
            assert!((s - 1.0).abs() < 1e-3, "h = {h}: ∫W = {s}");
            assert_eq!(k.w(h * h), 0.0);
            assert!(k.w(0.0) == k.peak());
        }
    }
}
