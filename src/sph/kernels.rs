//! SPH smoothing kernels in 3D, each with compact support radius `h`
//! (`W(r) = 0` for `r ≥ h`) and normalised so that `∫ W dV = 1`.
//!
//! | kernel | W(r), q = r/h | use |
//! |---|---|---|
//! | [`Poly6`] (Müller et al. 2003, eq. 20) | `315/(64π h⁹) (h² − r²)³` | density |
//! | [`Spiky`] (Müller et al. 2003, eq. 21) | `15/(π h⁶) (h − r)³` | pressure gradient |
//! | [`ViscosityKernel`] (Müller et al. 2003, eq. 22) | `15/(2π h³) (−r³/2h³ + r²/h² + h/2r − 1)`, `∇²W = 45/(π h⁶)(h − r)` | viscosity Laplacian |
//! | [`CubicSpline`] (Monaghan; support h) | `8/(π h³)`·{`6q³ − 6q² + 1` (q ≤ ½), `2(1 − q)³` (q ≤ 1)} | DFSPH default |
//! | [`WendlandC2`] (Wendland 1995; Dehnen & Aly 2012) | `21/(2π h³) (1 − q)⁴ (1 + 4q)` | smooth alternative |
//! | [`MullerKernels`] | poly6 for `W`, spiky for `∇W` | the Müller 2003 baseline |
//!
//! A kernel gives `W(r)` and `∇W` as `x_ij · grad_over_r(r)` (with
//! `x_ij = x_i − x_j`), so a loop computes the gradient from the pair's offset
//! without a division by `r` of its own.
//!
//! [`Kernel::w_and_grad_v4`] evaluates sixteen distances in one AVX-512
//! vector for the density pass: branch-free bodies (both pieces computed,
//! lanes selected by mask) for [`CubicSpline`] and [`WendlandC2`]; the other
//! kernels go lane by lane through their scalar [`Kernel::w_and_grad`]. The
//! test at the end holds each vector body to its scalar twin.

use pulp::x86::V4;
use std::arch::x86_64::__m512;
use std::f32::consts::PI;

/// A radially symmetric smoothing kernel with compact support.
pub trait Kernel: Copy + Send + Sync + 'static {
    /// Kernel for support radius `h`.
    fn with_radius(h: f32) -> Self;
    /// Support radius.
    fn radius(&self) -> f32;
    /// `W(r)` for `r ≥ 0`.
    fn w(&self, r: f32) -> f32;
    /// `W'(r) / r`, so that `∇W(x) = x · grad_over_r(|x|)`; 0 at r = 0 and beyond the support.
    fn grad_over_r(&self, r: f32) -> f32;
    /// Short name.
    fn name(&self) -> &'static str;
    /// `(W(r), W'(r)/r)` in one evaluation (the density pass needs both).
    #[inline(always)]
    fn w_and_grad(&self, r: f32) -> (f32, f32) {
        (self.w(r), self.grad_over_r(r))
    }
    /// [`Kernel::w_and_grad`] of sixteen distances `r ≥ 0` (AVX-512), given
    /// also `inv_r = 1/r` (0 where `r = 0`). The default evaluates lane by lane.
    #[inline(always)]
    fn w_and_grad_v4(&self, simd: V4, r: __m512, inv_r: __m512) -> (__m512, __m512) {
        let _ = (simd, inv_r);
        // SAFETY: `__m512` and `[f32; 16]` have the same size and every bit
        // pattern is valid for both.
        let rs: [f32; 16] = unsafe { std::mem::transmute(r) };
        let (mut w, mut g) = ([0.0f32; 16], [0.0f32; 16]);
        for l in 0..16 {
            (w[l], g[l]) = self.w_and_grad(rs[l]);
        }
        // SAFETY: as above.
        unsafe { (std::mem::transmute(w), std::mem::transmute(g)) }
    }
}

/// Müller et al. 2003 poly6.
#[derive(Clone, Copy, Debug)]
pub struct Poly6 {
    h: f32,
    h2: f32,
    c: f32,
}

impl Kernel for Poly6 {
    fn with_radius(h: f32) -> Self {
        Self {
            h,
            h2: h * h,
            c: 315.0 / (64.0 * PI * h.powi(9)),
        }
    }
    fn radius(&self) -> f32 {
        self.h
    }
    #[inline(always)]
    fn w(&self, r: f32) -> f32 {
        let d = self.h2 - r * r;
        if d > 0.0 {
            self.c * d * d * d
        } else {
            0.0
        }
    }
    #[inline(always)]
    fn grad_over_r(&self, r: f32) -> f32 {
        let d = self.h2 - r * r;
        if d > 0.0 {
            -6.0 * self.c * d * d
        } else {
            0.0
        }
    }
    fn name(&self) -> &'static str {
        "poly6"
    }
}

/// Müller et al. 2003 spiky kernel (non-vanishing gradient at r → 0).
#[derive(Clone, Copy, Debug)]
pub struct Spiky {
    h: f32,
    c: f32,
}

impl Kernel for Spiky {
    fn with_radius(h: f32) -> Self {
        Self {
            h,
            c: 15.0 / (PI * h.powi(6)),
        }
    }
    fn radius(&self) -> f32 {
        self.h
    }
    #[inline(always)]
    fn w(&self, r: f32) -> f32 {
        let d = self.h - r;
        if d > 0.0 {
            self.c * d * d * d
        } else {
            0.0
        }
    }
    #[inline(always)]
    fn grad_over_r(&self, r: f32) -> f32 {
        let d = self.h - r;
        if d > 0.0 && r > 0.0 {
            -3.0 * self.c * d * d / r
        } else {
            0.0
        }
    }
    fn name(&self) -> &'static str {
        "spiky"
    }
}

/// Müller et al. 2003 viscosity kernel (positive Laplacian everywhere).
#[derive(Clone, Copy, Debug)]
pub struct ViscosityKernel {
    h: f32,
    c: f32,
}

impl ViscosityKernel {
    /// `∇²W(r) = 45/(π h⁶) (h − r)`.
    #[inline(always)]
    pub fn laplacian(&self, r: f32) -> f32 {
        if r < self.h {
            45.0 / (PI * self.h.powi(6)) * (self.h - r)
        } else {
            0.0
        }
    }
}

impl Kernel for ViscosityKernel {
    fn with_radius(h: f32) -> Self {
        Self {
            h,
            c: 15.0 / (2.0 * PI * h * h * h),
        }
    }
    fn radius(&self) -> f32 {
        self.h
    }
    #[inline(always)]
    fn w(&self, r: f32) -> f32 {
        if r <= 0.0 || r >= self.h {
            return 0.0; // singular at 0 (integrable); only the Laplacian is used
        }
        let h = self.h;
        self.c * (-r * r * r / (2.0 * h * h * h) + r * r / (h * h) + h / (2.0 * r) - 1.0)
    }
    #[inline(always)]
    fn grad_over_r(&self, r: f32) -> f32 {
        if r <= 0.0 || r >= self.h {
            return 0.0;
        }
        let h = self.h;
        self.c * (-3.0 * r / (2.0 * h * h * h) + 2.0 / (h * h) - h / (2.0 * r * r * r))
    }
    fn name(&self) -> &'static str {
        "viscosity"
    }
}

/// Cubic spline with support `h` (the M4 B-spline, as in SPlisHSPlasH).
#[derive(Clone, Copy, Debug)]
pub struct CubicSpline {
    h: f32,
    inv_h: f32,
    k: f32,
    l: f32,
}

impl Kernel for CubicSpline {
    fn with_radius(h: f32) -> Self {
        let k = 8.0 / (PI * h * h * h);
        Self {
            h,
            inv_h: 1.0 / h,
            k,
            l: 48.0 / (PI * h * h * h),
        }
    }
    fn radius(&self) -> f32 {
        self.h
    }
    #[inline(always)]
    fn w(&self, r: f32) -> f32 {
        let q = r * self.inv_h;
        if q <= 0.5 {
            self.k * (6.0 * q * q * (q - 1.0) + 1.0)
        } else if q < 1.0 {
            let d = 1.0 - q;
            self.k * 2.0 * d * d * d
        } else {
            0.0
        }
    }
    #[inline(always)]
    fn grad_over_r(&self, r: f32) -> f32 {
        // W'(r) = l/h · {q(3q − 2) (q ≤ ½), −(1 − q)² (q < 1)}, l = 6k
        let q = r * self.inv_h;
        if r <= 0.0 || q >= 1.0 {
            0.0
        } else if q <= 0.5 {
            self.l * self.inv_h * self.inv_h * (3.0 * q - 2.0)
        } else {
            let d = 1.0 - q;
            -self.l * self.inv_h * d * d / r
        }
    }
    fn name(&self) -> &'static str {
        "cubic_spline"
    }
    #[inline(always)]
    fn w_and_grad(&self, r: f32) -> (f32, f32) {
        let q = r * self.inv_h;
        if q <= 0.5 {
            let w = self.k * (6.0 * q * q * (q - 1.0) + 1.0);
            let g = if r > 0.0 {
                self.l * self.inv_h * self.inv_h * (3.0 * q - 2.0)
            } else {
                0.0
            };
            (w, g)
        } else if q < 1.0 {
            let d = 1.0 - q;
            (self.k * 2.0 * d * d * d, -self.l * self.inv_h * d * d / r)
        } else {
            (0.0, 0.0)
        }
    }
    #[inline(always)]
    fn w_and_grad_v4(&self, simd: V4, r: __m512, inv_r: __m512) -> (__m512, __m512) {
        let a = simd.avx512f;
        let s = |v: f32| a._mm512_set1_ps(v);
        let one = s(1.0);
        let q = a._mm512_mul_ps(r, s(self.inv_h));
        let inner = a._mm512_cmple_ps_mask(q, s(0.5));
        let inside = a._mm512_cmplt_ps_mask(q, one);
        let away = a._mm512_cmplt_ps_mask(a._mm512_setzero_ps(), r);
        // q ≤ ½: W = k (6 q² (q − 1) + 1), W'/r = l/h² (3q − 2)
        let q6 = a._mm512_mul_ps(s(6.0), a._mm512_mul_ps(q, q));
        let w1 = a._mm512_mul_ps(s(self.k), a._mm512_fmadd_ps(q6, a._mm512_sub_ps(q, one), one));
        let c = self.l * self.inv_h * self.inv_h;
        let g1 = a._mm512_fmadd_ps(s(3.0 * c), q, s(-2.0 * c));
        // ½ < q < 1: W = 2k (1 − q)³, W'/r = −l/h (1 − q)² / r
        let d = a._mm512_sub_ps(one, q);
        let d2 = a._mm512_mul_ps(d, d);
        let w2 = a._mm512_mul_ps(s(2.0 * self.k), a._mm512_mul_ps(d2, d));
        let g2 = a._mm512_mul_ps(s(-self.l * self.inv_h), a._mm512_mul_ps(d2, inv_r));
        let w = a._mm512_maskz_mov_ps(inside, a._mm512_mask_blend_ps(inner, w2, w1));
        let g = a._mm512_maskz_mov_ps(inside & away, a._mm512_mask_blend_ps(inner, g2, g1));
        (w, g)
    }
}

/// Wendland C2 with support `h`.
#[derive(Clone, Copy, Debug)]
pub struct WendlandC2 {
    h: f32,
    inv_h: f32,
    c: f32,
}

impl Kernel for WendlandC2 {
    fn with_radius(h: f32) -> Self {
        Self {
            h,
            inv_h: 1.0 / h,
            c: 21.0 / (2.0 * PI * h * h * h),
        }
    }
    fn radius(&self) -> f32 {
        self.h
    }
    #[inline(always)]
    fn w(&self, r: f32) -> f32 {
        let q = r * self.inv_h;
        if q < 1.0 {
            let d = 1.0 - q;
            let d2 = d * d;
            self.c * d2 * d2 * (1.0 + 4.0 * q)
        } else {
            0.0
        }
    }
    #[inline(always)]
    fn grad_over_r(&self, r: f32) -> f32 {
        // W'(r) = −20 c q (1 − q)³ / h  →  W'/r = −20 c (1 − q)³ / h²
        let q = r * self.inv_h;
        if q < 1.0 {
            let d = 1.0 - q;
            -20.0 * self.c * d * d * d * self.inv_h * self.inv_h
        } else {
            0.0
        }
    }
    fn name(&self) -> &'static str {
        "wendland_c2"
    }
    #[inline(always)]
    fn w_and_grad(&self, r: f32) -> (f32, f32) {
        let q = r * self.inv_h;
        if q < 1.0 {
            let d = 1.0 - q;
            let d2 = d * d;
            (
                self.c * d2 * d2 * (1.0 + 4.0 * q),
                -20.0 * self.c * d * d * d * self.inv_h * self.inv_h,
            )
        } else {
            (0.0, 0.0)
        }
    }
    #[inline(always)]
    fn w_and_grad_v4(&self, simd: V4, r: __m512, _inv_r: __m512) -> (__m512, __m512) {
        let a = simd.avx512f;
        let s = |v: f32| a._mm512_set1_ps(v);
        let q = a._mm512_mul_ps(r, s(self.inv_h));
        let inside = a._mm512_cmplt_ps_mask(q, s(1.0));
        let d = a._mm512_sub_ps(s(1.0), q);
        let d3 = a._mm512_mul_ps(a._mm512_mul_ps(d, d), d);
        let w = a._mm512_mul_ps(
            a._mm512_mul_ps(s(self.c), a._mm512_mul_ps(d3, d)),
            a._mm512_fmadd_ps(s(4.0), q, s(1.0)),
        );
        let g = a._mm512_mul_ps(s(-20.0 * self.c * self.inv_h * self.inv_h), d3);
        (a._mm512_maskz_mov_ps(inside, w), a._mm512_maskz_mov_ps(inside, g))
    }
}

/// Müller et al. 2003's pairing: poly6 for densities, spiky for gradients.
#[derive(Clone, Copy, Debug)]
pub struct MullerKernels {
    pub poly6: Poly6,
    pub spiky: Spiky,
}

impl Kernel for MullerKernels {
    fn with_radius(h: f32) -> Self {
        Self {
            poly6: Poly6::with_radius(h),
            spiky: Spiky::with_radius(h),
        }
    }
    fn radius(&self) -> f32 {
        self.poly6.h
    }
    #[inline(always)]
    fn w(&self, r: f32) -> f32 {
        self.poly6.w(r)
    }
    #[inline(always)]
    fn grad_over_r(&self, r: f32) -> f32 {
        self.spiky.grad_over_r(r)
    }
    fn name(&self) -> &'static str {
        "muller_poly6_spiky"
    }
}

/// `1 / Σ_j W(x_i − x_j)` over a simple cubic lattice of spacing `dx`
/// (including the particle itself): the particle volume at which a full
/// lattice has exactly the rest density.
pub fn lattice_volume<K: Kernel>(k: &K, dx: f32) -> f32 {
    let reach = (k.radius() / dx).ceil() as i32;
    let mut sum = 0.0f64;
    for z in -reach..=reach {
        for y in -reach..=reach {
            for x in -reach..=reach {
                let r = dx * ((x * x + y * y + z * z) as f32).sqrt();
                sum += k.w(r) as f64;
            }
        }
    }
    (1.0 / sum) as f32
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Each kernel's vector body against its scalar `w_and_grad` over the
    /// support (and past it, and at r = 0): within a few float roundings of
    /// the values' scale (the vector bodies fuse multiply-adds).
    fn agrees<K: Kernel>(simd: V4, h: f32) {
        let k = K::with_radius(h);
        // scales: W and W'/r are largest near r = 0 for every kernel tested
        let (ws, gs) = (k.w_and_grad(0.0).0.abs(), k.w_and_grad(1e-3 * h).1.abs());
        for b in 0..40 {
            let rs: [f32; 16] = std::array::from_fn(|l| h * (b * 16 + l) as f32 / 500.0);
            let inv: [f32; 16] = rs.map(|r| if r > 0.0 { 1.0 / r } else { 0.0 });
            // SAFETY: same size, every bit pattern valid.
            let (w, g): ([f32; 16], [f32; 16]) = unsafe {
                let (w, g) =
                    simd.vectorize(|| k.w_and_grad_v4(simd, std::mem::transmute(rs), std::mem::transmute(inv)));
                (std::mem::transmute(w), std::mem::transmute(g))
            };
            for l in 0..16 {
                let (we, ge) = k.w_and_grad(rs[l]);
                assert!(
                    (w[l] - we).abs() <= 1e-6 * ws,
                    "{} W({}) = {} vs {we}",
                    k.name(),
                    rs[l],
                    w[l]
                );
                assert!(
                    (g[l] - ge).abs() <= 1e-5 * gs,
                    "{} W'/r({}) = {} vs {ge}",
                    k.name(),
                    rs[l],
                    g[l]
                );
            }
        }
    }

    #[test]
    fn vector_bodies_equal_scalar() {
        let Some(simd) = V4::try_new() else {
            return; // no AVX-512 here: only the scalar bodies run
        };
        agrees::<CubicSpline>(simd, 0.1);
        agrees::<WendlandC2>(simd, 0.1);
        agrees::<Poly6>(simd, 0.1);
        agrees::<MullerKernels>(simd, 0.1);
    }
}
