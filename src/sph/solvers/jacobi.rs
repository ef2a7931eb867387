//! The two pair sums of a DFSPH Jacobi iteration, per particle, over its
//! fluid pairs `q` (neighbour `idx[q]`, stored gradient `g_q = ∇W_ij`):
//!
//! * [`divergence_scalar`] / [`divergence_v4`]: `Σ_q (v_i − v_j) · g_q`
//!   (the velocity divergence the density prediction is made of);
//! * [`stiffness_scalar`] / [`stiffness_v4`]: `Σ_q (k_i + k_j) g_q`
//!   (the pressure acceleration of a stiffness field `k`).
//!
//! Each has a scalar body and an AVX-512 body (pulp's [`V4`]: sixteen pairs a
//! vector, neighbour values gathered, the last vector masked); the test below
//! holds them equal within float rounding (the SIMD body sums in another
//! order and fuses multiply-adds). Both read a particle's pairs at unit
//! stride; the gathers of `v_j` / `k_j` hit particles that sit close in
//! memory after the reorder along the grid's curve.

use crate::sph::density::lanes;
use pulp::x86::V4;

/// The fluid pairs of one particle.
#[derive(Clone, Copy)]
pub struct Row<'a> {
    pub idx: &'a [u32],
    pub gx: &'a [f32],
    pub gy: &'a [f32],
    pub gz: &'a [f32],
}

/// `Σ_q (v_i − v_j) · g_q`.
///
/// # Panics
/// When a neighbour index is out of range of `v`, or the gradient slices are
/// shorter than `idx`.
#[inline(always)]
pub fn divergence_scalar(row: Row<'_>, vi: [f32; 3], v: [&[f32]; 3]) -> f32 {
    let n = row.idx.len();
    let (gx, gy, gz) = (&row.gx[..n], &row.gy[..n], &row.gz[..n]);
    let mut s = 0.0f32;
    for q in 0..n {
        let j = row.idx[q] as usize;
        s += (vi[0] - v[0][j]) * gx[q] + (vi[1] - v[1][j]) * gy[q] + (vi[2] - v[2][j]) * gz[q];
    }
    s
}

/// `Σ_q (k_i + k_j) g_q`.
///
/// # Panics
/// As [`divergence_scalar`].
#[inline(always)]
pub fn stiffness_scalar(row: Row<'_>, ki: f32, k: &[f32]) -> [f32; 3] {
    let n = row.idx.len();
    let (gx, gy, gz) = (&row.gx[..n], &row.gy[..n], &row.gz[..n]);
    let (mut s0, mut s1, mut s2) = (0.0f32, 0.0f32, 0.0f32);
    for q in 0..n {
        let f = ki + k[row.idx[q] as usize];
        s0 += f * gx[q];
        s1 += f * gy[q];
        s2 += f * gz[q];
    }
    [s0, s1, s2]
}

/// AVX-512 body of [`divergence_scalar`].
///
/// # Safety
/// Every `row.idx[q]` is `< len` of each slice of `v`, and the gradient
/// slices are at least as long as `row.idx` (a [`Chunk`](crate::sph::Chunk)
/// built for these particles guarantees both).
#[inline(always)]
pub unsafe fn divergence_v4(simd: V4, row: Row<'_>, vi: [f32; 3], v: [&[f32]; 3]) -> f32 {
    let a = simd.avx512f;
    let n = row.idx.len();
    let (vix, viy, viz) = (
        a._mm512_set1_ps(vi[0]),
        a._mm512_set1_ps(vi[1]),
        a._mm512_set1_ps(vi[2]),
    );
    let zero = a._mm512_setzero_ps();
    let mut acc = zero;
    let mut q = 0;
    while q < n {
        let m = lanes(q, n);
        let ids = a._mm512_maskz_loadu_epi32(m, row.idx.as_ptr().add(q) as *const i32);
        let gx = a._mm512_maskz_loadu_ps(m, row.gx.as_ptr().add(q));
        let gy = a._mm512_maskz_loadu_ps(m, row.gy.as_ptr().add(q));
        let gz = a._mm512_maskz_loadu_ps(m, row.gz.as_ptr().add(q));
        let vx = a._mm512_mask_i32gather_ps::<4>(zero, m, ids, v[0].as_ptr());
        let vy = a._mm512_mask_i32gather_ps::<4>(zero, m, ids, v[1].as_ptr());
        let vz = a._mm512_mask_i32gather_ps::<4>(zero, m, ids, v[2].as_ptr());
        // masked lanes: g = 0, so they add (v_i − 0) · 0 = 0
        acc = a._mm512_fmadd_ps(a._mm512_sub_ps(vix, vx), gx, acc);
        acc = a._mm512_fmadd_ps(a._mm512_sub_ps(viy, vy), gy, acc);
        acc = a._mm512_fmadd_ps(a._mm512_sub_ps(viz, vz), gz, acc);
        q += 16;
    }
    a._mm512_reduce_add_ps(acc)
}

/// AVX-512 body of [`stiffness_scalar`].
///
/// # Safety
/// Every `row.idx[q]` is `< k.len()`, and the gradient slices are at least as
/// long as `row.idx`.
#[inline(always)]
pub unsafe fn stiffness_v4(simd: V4, row: Row<'_>, ki: f32, k: &[f32]) -> [f32; 3] {
    let a = simd.avx512f;
    let n = row.idx.len();
    let kiv = a._mm512_set1_ps(ki);
    let zero = a._mm512_setzero_ps();
    let (mut s0, mut s1, mut s2) = (zero, zero, zero);
    let mut q = 0;
    while q < n {
        let m = lanes(q, n);
        let ids = a._mm512_maskz_loadu_epi32(m, row.idx.as_ptr().add(q) as *const i32);
        let gx = a._mm512_maskz_loadu_ps(m, row.gx.as_ptr().add(q));
        let gy = a._mm512_maskz_loadu_ps(m, row.gy.as_ptr().add(q));
        let gz = a._mm512_maskz_loadu_ps(m, row.gz.as_ptr().add(q));
        let kj = a._mm512_mask_i32gather_ps::<4>(zero, m, ids, k.as_ptr());
        let f = a._mm512_add_ps(kiv, kj);
        s0 = a._mm512_fmadd_ps(f, gx, s0);
        s1 = a._mm512_fmadd_ps(f, gy, s1);
        s2 = a._mm512_fmadd_ps(f, gz, s2);
        q += 16;
    }
    [
        a._mm512_reduce_add_ps(s0),
        a._mm512_reduce_add_ps(s1),
        a._mm512_reduce_add_ps(s2),
    ]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn simd_rows_equal_scalar() {
        let Some(simd) = V4::try_new() else {
            return; // no AVX-512 here: only the scalar bodies run
        };
        let mut rng = crate::test_rng::Rng(987654321);
        let mut rnd = || rng.f() - 0.5;
        let np = 500;
        let v: Vec<Vec<f32>> = (0..3).map(|_| (0..np).map(|_| rnd()).collect()).collect();
        let k: Vec<f32> = (0..np).map(|_| rnd()).collect();
        for n in [0usize, 1, 15, 16, 17, 31, 33, 48, 70] {
            let idx: Vec<u32> = (0..n).map(|q| ((q * 37 + 11) % np) as u32).collect();
            let g: Vec<Vec<f32>> = (0..3).map(|_| (0..n).map(|_| rnd()).collect()).collect();
            let row = Row {
                idx: &idx,
                gx: &g[0],
                gy: &g[1],
                gz: &g[2],
            };
            let vs = [&v[0][..], &v[1][..], &v[2][..]];
            let vi = [0.3, -0.2, 0.1];
            // sums of n terms of size ≤ ~1: rounding bound ~ n · 2⁻²⁴
            let tol = 1e-6 * (n as f32 + 1.0);
            let a = divergence_scalar(row, vi, vs);
            // SAFETY: indices < np, gradients as long as idx.
            let b = simd.vectorize(|| unsafe { divergence_v4(simd, row, vi, vs) });
            assert!((a - b).abs() <= tol, "divergence n = {n}: {a} vs {b}");
            let a = stiffness_scalar(row, 0.7, &k);
            // SAFETY: as above.
            let b = simd.vectorize(|| unsafe { stiffness_v4(simd, row, 0.7, &k) });
            for c in 0..3 {
                assert!(
                    (a[c] - b[c]).abs() <= tol,
                    "stiffness n = {n}, axis {c}: {a:?} vs {b:?}"
                );
            }
        }
    }
}
