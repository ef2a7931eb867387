//! The density pass (paper eq. 1 with `A = ρ`, Akinci et al. 2012 eq. 6):
//!
//! `ρ_i = ρ0 ( V Σ_j W_ij + V W(0) + Σ_b V_b W_ib )`
//!
//! with `V = m/ρ0` the fluid particle volume (calibrated so that a full
//! lattice at the particle spacing has exactly `ρ0`, see
//! [`kernels::lattice_volume`](super::kernels::lattice_volume)) and
//! `V_b = ψ_b/ρ0` the boundary particle volumes. The same pass stores, per
//! pair, the kernel gradients the solver loops reuse: `∇W_ij` for fluid
//! pairs, and per particle `Σ_b V_b ∇W_ib`.
//!
//! Each particle's pair sums have a scalar body ([`fluid_row_scalar`],
//! [`boundary_row_scalar`]) and an AVX-512 body ([`fluid_row_v4`],
//! [`boundary_row_v4`]: sixteen pairs a vector, neighbour positions
//! gathered, the kernel through [`Kernel::w_and_grad_v4`], the last vector
//! masked), dispatched once per chunk; the test below holds them equal within
//! float rounding. The vector body computes each pair's `r` from the same
//! `x_i − x_j` in both directions, so `∇W_ji = −∇W_ij` holds exactly.

use super::kernels::Kernel;
use super::neighbours::NeighbourLists;
use super::shared::Out;
use crate::par::Par;
use pulp::x86::V4;
use std::arch::x86_64::{__m512, __m512i};

/// Positions and volumes of the boundary particles, as the pass reads them.
#[derive(Clone, Copy)]
pub struct BoundaryView<'a> {
    pub pos: [&'a [f32]; 3],
    pub volume: &'a [f32],
}

/// Densities into `rho` and pair gradients into `lists`.
#[allow(clippy::too_many_arguments)]
pub fn densities<K: Kernel>(
    k: &K,
    pos: [&[f32]; 3],
    boundary: Option<BoundaryView<'_>>,
    lists: &mut NeighbourLists,
    rho0: f32,
    volume: f32,
    rho: &mut [f32],
    par: &Par,
) {
    let w0 = k.w(0.0);
    let rho_out = Out::new(rho);
    let n = pos[0].len();
    assert!(pos[1].len() == n && pos[2].len() == n, "position planes of one length");
    assert_eq!(lists.particles(), n, "neighbour lists of other particles");
    if let Some(b) = boundary {
        let nb = b.volume.len();
        assert!(b.pos.iter().all(|p| p.len() == nb), "boundary planes of one length");
    }
    let simd = V4::try_new();
    par.for_each_chunk_mut(lists.chunks_mut(), 1, |_, chs| {
        for ch in chs {
            let np = ch.idx.len();
            // as much room as the index list has (the list build gives every
            // chunk the room the largest needed), so no chunk grows later
            let room = ch.idx.capacity();
            for g in [&mut ch.gx, &mut ch.gy, &mut ch.gz] {
                if g.capacity() < room {
                    g.reserve_exact(room - g.len());
                }
            }
            ch.gx.resize(np, 0.0);
            ch.gy.resize(np, 0.0);
            ch.gz.resize(np, 0.0);
            let nl = ch.end - ch.begin;
            ch.bsx.resize(nl, 0.0);
            ch.bsy.resize(nl, 0.0);
            ch.bsz.resize(nl, 0.0);
            for v in [&mut ch.gsx, &mut ch.gsy, &mut ch.gsz, &mut ch.gsq] {
                v.resize(nl, 0.0);
            }
            // SAFETY: chunks cover disjoint particle ranges.
            let rho_c = unsafe { rho_out.range(ch.begin..ch.end) };
            // the particle loop, expanded once per pair of row bodies
            macro_rules! rows {
                (|$pi:ident, $idx:ident, $g:ident| $fluid:expr, |$bi:ident, $bidx:ident, $b:ident| $wall:expr) => {{
                    for (kk, rho_i) in rho_c.iter_mut().enumerate() {
                        let i = ch.begin + kk;
                        let pi = [pos[0][i], pos[1][i], pos[2][i]];
                        let fl = ch.fluid(kk);
                        let g = [
                            &mut ch.gx[fl.clone()],
                            &mut ch.gy[fl.clone()],
                            &mut ch.gz[fl.clone()],
                        ];
                        let [sum, g0, g1, g2, gq] = {
                            let ($pi, $idx, $g) = (pi, &ch.idx[fl], g);
                            $fluid
                        };
                        ch.gsx[kk] = g0;
                        ch.gsy[kk] = g1;
                        ch.gsz[kk] = g2;
                        ch.gsq[kk] = gq;
                        let [bsum, b0, b1, b2] = match boundary {
                            Some(b) => {
                                let ($bi, $bidx, $b) = (pi, &ch.bidx[ch.boundary(kk)], b);
                                $wall
                            }
                            None => [0.0; 4],
                        };
                        ch.bsx[kk] = b0;
                        ch.bsy[kk] = b1;
                        ch.bsz[kk] = b2;
                        *rho_i = rho0 * (volume * (sum + w0) + bsum);
                    }
                }};
            }
            match simd {
                // SAFETY: the lists were built for these particles (fluid
                // indices < n, asserted above) and the boundary particles of
                // `boundary` (indices < its length); the gradient rows were
                // sized to the pairs just above.
                Some(simd) => simd.vectorize(|| {
                    rows!(
                        |pi, idx, g| unsafe { fluid_row_v4(simd, k, pi, idx, pos, g) },
                        |pi, idx, b| unsafe { boundary_row_v4(simd, k, pi, idx, b) }
                    )
                }),
                None => rows!(|pi, idx, g| fluid_row_scalar(k, pi, idx, pos, g), |pi, idx, b| {
                    boundary_row_scalar(k, pi, idx, b)
                }),
            }
        }
    });
}

/// One particle at `pi` and its fluid neighbours `idx`: writes
/// `g_q = ∇W(x_i − x_j)` into `g` and returns
/// `[Σ_j W_ij, Σ_j g_q (x, y, z), Σ_j |g_q|²]`.
///
/// # Panics
/// When an index is out of range of `pos`, or a gradient slice is shorter than `idx`.
#[inline(always)]
pub fn fluid_row_scalar<K: Kernel>(k: &K, pi: [f32; 3], idx: &[u32], pos: [&[f32]; 3], g: [&mut [f32]; 3]) -> [f32; 5] {
    let n = idx.len();
    let [gx, gy, gz] = g;
    let (gx, gy, gz) = (&mut gx[..n], &mut gy[..n], &mut gz[..n]);
    let mut sum = 0.0f32;
    let (mut g0, mut g1, mut g2, mut gq) = (0.0f32, 0.0f32, 0.0f32, 0.0f32);
    for (q, &j) in idx.iter().enumerate() {
        let j = j as usize;
        let (dx, dy, dz) = (pi[0] - pos[0][j], pi[1] - pos[1][j], pi[2] - pos[2][j]);
        let r = (dx * dx + dy * dy + dz * dz).sqrt();
        let (w, g) = k.w_and_grad(r);
        sum += w;
        let (ex, ey, ez) = (dx * g, dy * g, dz * g);
        gx[q] = ex;
        gy[q] = ey;
        gz[q] = ez;
        g0 += ex;
        g1 += ey;
        g2 += ez;
        gq += ex * ex + ey * ey + ez * ez;
    }
    [sum, g0, g1, g2, gq]
}

/// One particle at `pi` and its boundary neighbours `idx`: returns
/// `[Σ_b V_b W_ib, Σ_b V_b ∇W_ib (x, y, z)]`.
///
/// # Panics
/// When an index is out of range of the boundary's slices.
#[inline(always)]
pub fn boundary_row_scalar<K: Kernel>(k: &K, pi: [f32; 3], idx: &[u32], b: BoundaryView<'_>) -> [f32; 4] {
    let (mut bsum, mut b0, mut b1, mut b2) = (0.0f32, 0.0f32, 0.0f32, 0.0f32);
    for &j in idx {
        let j = j as usize;
        let (dx, dy, dz) = (pi[0] - b.pos[0][j], pi[1] - b.pos[1][j], pi[2] - b.pos[2][j]);
        let r = (dx * dx + dy * dy + dz * dz).sqrt();
        let v = b.volume[j];
        let (w, g) = k.w_and_grad(r);
        bsum += v * w;
        let g = v * g;
        b0 += dx * g;
        b1 += dy * g;
        b2 += dz * g;
    }
    [bsum, b0, b1, b2]
}

/// Lane mask of the vector starting at pair `q` of `n`.
#[inline(always)]
pub(crate) fn lanes(q: usize, n: usize) -> u16 {
    let rem = n - q;
    if rem >= 16 {
        u16::MAX
    } else {
        ((1u32 << rem) - 1) as u16
    }
}

/// `(r, 1/r)` of sixteen squared distances: reciprocal square root estimate
/// and one Newton step (relative error ~1e-7); both 0 where `r² = 0` or the
/// lane is off.
#[inline(always)]
fn r_and_inv(simd: V4, r2: __m512, m: u16) -> (__m512, __m512) {
    let a = simd.avx512f;
    let on = m & a._mm512_cmplt_ps_mask(a._mm512_setzero_ps(), r2);
    let y = a._mm512_rsqrt14_ps(r2);
    // y ← y (3/2 − r²/2 · y²)
    let h = a._mm512_mul_ps(a._mm512_mul_ps(a._mm512_set1_ps(0.5), r2), a._mm512_mul_ps(y, y));
    let y = a._mm512_maskz_mul_ps(on, y, a._mm512_sub_ps(a._mm512_set1_ps(1.5), h));
    (a._mm512_mul_ps(r2, y), y)
}

/// Offsets `x_i − x_j` of the sixteen neighbours `ids` (lanes `m`) and their squared lengths.
///
/// # Safety
/// Every index of an active lane is `< len` of each slice of `pos`.
#[inline(always)]
unsafe fn offsets(simd: V4, pi: [__m512; 3], ids: __m512i, m: u16, pos: [&[f32]; 3]) -> ([__m512; 3], __m512) {
    let a = simd.avx512f;
    let zero = a._mm512_setzero_ps();
    let d: [__m512; 3] =
        std::array::from_fn(|c| a._mm512_sub_ps(pi[c], a._mm512_mask_i32gather_ps::<4>(zero, m, ids, pos[c].as_ptr())));
    let r2 = a._mm512_fmadd_ps(d[2], d[2], a._mm512_fmadd_ps(d[1], d[1], a._mm512_mul_ps(d[0], d[0])));
    (d, r2)
}

/// AVX-512 body of [`fluid_row_scalar`] (sixteen pairs a vector, the last one
/// masked; sums in another order, fused multiply-adds, `r` from a
/// reciprocal square root).
///
/// # Safety
/// Every `idx[q]` is `< len` of each slice of `pos`, and each gradient slice
/// is at least as long as `idx`.
#[inline(always)]
pub unsafe fn fluid_row_v4<K: Kernel>(
    simd: V4,
    k: &K,
    pi: [f32; 3],
    idx: &[u32],
    pos: [&[f32]; 3],
    g: [&mut [f32]; 3],
) -> [f32; 5] {
    let a = simd.avx512f;
    let n = idx.len();
    let piv = pi.map(|c| a._mm512_set1_ps(c));
    let zero = a._mm512_setzero_ps();
    let (mut sw, mut s0, mut s1, mut s2, mut sq) = (zero, zero, zero, zero, zero);
    let mut q = 0;
    while q < n {
        let m = lanes(q, n);
        let ids = a._mm512_maskz_loadu_epi32(m, idx.as_ptr().add(q) as *const i32);
        let (d, r2) = offsets(simd, piv, ids, m, pos);
        let (r, inv_r) = r_and_inv(simd, r2, m);
        let (w, gr) = k.w_and_grad_v4(simd, r, inv_r);
        let (w, gr) = (a._mm512_maskz_mov_ps(m, w), a._mm512_maskz_mov_ps(m, gr));
        let e = d.map(|d| a._mm512_mul_ps(d, gr));
        a._mm512_mask_storeu_ps(g[0].as_mut_ptr().add(q), m, e[0]);
        a._mm512_mask_storeu_ps(g[1].as_mut_ptr().add(q), m, e[1]);
        a._mm512_mask_storeu_ps(g[2].as_mut_ptr().add(q), m, e[2]);
        sw = a._mm512_add_ps(sw, w);
        s0 = a._mm512_add_ps(s0, e[0]);
        s1 = a._mm512_add_ps(s1, e[1]);
        s2 = a._mm512_add_ps(s2, e[2]);
        sq = a._mm512_fmadd_ps(e[0], e[0], sq);
        sq = a._mm512_fmadd_ps(e[1], e[1], sq);
        sq = a._mm512_fmadd_ps(e[2], e[2], sq);
        q += 16;
    }
    [sw, s0, s1, s2, sq].map(|v| a._mm512_reduce_add_ps(v))
}

/// AVX-512 body of [`boundary_row_scalar`].
///
/// # Safety
/// Every `idx[q]` is `< len` of each slice of `b`.
#[inline(always)]
pub unsafe fn boundary_row_v4<K: Kernel>(simd: V4, k: &K, pi: [f32; 3], idx: &[u32], b: BoundaryView<'_>) -> [f32; 4] {
    let a = simd.avx512f;
    let n = idx.len();
    let piv = pi.map(|c| a._mm512_set1_ps(c));
    let zero = a._mm512_setzero_ps();
    let (mut sw, mut s0, mut s1, mut s2) = (zero, zero, zero, zero);
    let mut q = 0;
    while q < n {
        let m = lanes(q, n);
        let ids = a._mm512_maskz_loadu_epi32(m, idx.as_ptr().add(q) as *const i32);
        let (d, r2) = offsets(simd, piv, ids, m, b.pos);
        // off lanes gather V_b = 0, so they add nothing
        let v = a._mm512_mask_i32gather_ps::<4>(zero, m, ids, b.volume.as_ptr());
        let (r, inv_r) = r_and_inv(simd, r2, m);
        let (w, gr) = k.w_and_grad_v4(simd, r, inv_r);
        sw = a._mm512_fmadd_ps(v, w, sw);
        let gv = a._mm512_mul_ps(v, gr);
        s0 = a._mm512_fmadd_ps(d[0], gv, s0);
        s1 = a._mm512_fmadd_ps(d[1], gv, s1);
        s2 = a._mm512_fmadd_ps(d[2], gv, s2);
        q += 16;
    }
    [sw, s0, s1, s2].map(|v| a._mm512_reduce_add_ps(v))
}

/// Mean compression `⟨max(ρ_i/ρ0 − 1, 0)⟩` and the largest `|ρ_i/ρ0 − 1|`
/// among compressed particles (the error measure of DFSPH, Bender & Koschier
/// 2015 §4: rarefied particles at the free surface are not errors).
pub fn compression(rho: &[f32], rho0: f32) -> (f64, f64) {
    if rho.is_empty() {
        return (0.0, 0.0);
    }
    let mut sum = 0.0f64;
    let mut max = 0.0f64;
    for &r in rho {
        let e = (r / rho0 - 1.0).max(0.0) as f64;
        sum += e;
        max = max.max(e);
    }
    (sum / rho.len() as f64, max)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sph::kernels::{CubicSpline, Poly6, WendlandC2};

    fn agree<K: Kernel>(simd: V4) {
        let h = 0.1f32;
        let k = K::with_radius(h);
        let mut state = 246813579u64;
        let mut rnd = || {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((state >> 40) as f32) / (1u64 << 24) as f32 - 0.5
        };
        // neighbours within the support of a particle at pi (and one on top of it)
        let np = 300;
        let pi = [1.0f32, 2.0, 0.5];
        let pos: Vec<Vec<f32>> = (0..3)
            .map(|c| {
                (0..np)
                    .map(|q| if q == 7 { pi[c] } else { pi[c] + 1.1 * h * rnd() })
                    .collect()
            })
            .collect();
        let vol: Vec<f32> = (0..np).map(|_| 1e-4 * (1.5 + rnd())).collect();
        let p = [&pos[0][..], &pos[1][..], &pos[2][..]];
        let b = BoundaryView { pos: p, volume: &vol };
        let (ws, gs) = (k.w(0.0), k.w_and_grad(1e-3 * h).1.abs() * h);
        for n in [0usize, 1, 15, 16, 17, 31, 33, 48, 70] {
            let idx: Vec<u32> = (0..n).map(|q| ((q * 37 + 7) % np) as u32).collect();
            let mut ga = vec![vec![0.0f32; n]; 3];
            let mut gb = vec![vec![7.0f32; n + 3]; 3];
            let [a0, a1, a2] = &mut ga[..] else { unreachable!() };
            let fa = fluid_row_scalar(&k, pi, &idx, p, [a0, a1, a2]);
            let [b0, b1, b2] = &mut gb[..] else { unreachable!() };
            // SAFETY: indices < np, gradient slices longer than idx.
            let fb = simd.vectorize(|| unsafe { fluid_row_v4(simd, &k, pi, &idx, p, [b0, b1, b2]) });
            // sums of n terms: rounding bound ~ n · 2⁻²⁴ of the term scale
            let tol = 2e-6 * (n as f32 + 1.0);
            assert!(
                (fa[0] - fb[0]).abs() <= tol * ws,
                "{} ΣW n = {n}: {fa:?} vs {fb:?}",
                k.name()
            );
            for c in 1..4 {
                assert!(
                    (fa[c] - fb[c]).abs() <= tol * gs,
                    "{} Σ∇W n = {n}: {fa:?} vs {fb:?}",
                    k.name()
                );
            }
            assert!(
                (fa[4] - fb[4]).abs() <= tol * gs * gs,
                "{} Σ|∇W|² n = {n}: {fa:?} vs {fb:?}",
                k.name()
            );
            for c in 0..3 {
                for q in 0..n {
                    assert!(
                        (ga[c][q] - gb[c][q]).abs() <= 1e-5 * gs,
                        "{} gradient {q}: {} vs {}",
                        k.name(),
                        ga[c][q],
                        gb[c][q]
                    );
                }
                assert_eq!(&gb[c][n..], &[7.0; 3], "masked stores stay in the row");
            }
            let ba = boundary_row_scalar(&k, pi, &idx, b);
            // SAFETY: indices < np.
            let bb = simd.vectorize(|| unsafe { boundary_row_v4(simd, &k, pi, &idx, b) });
            assert!(
                (ba[0] - bb[0]).abs() <= tol * ws * 2e-4,
                "{} ΣVW n = {n}: {ba:?} vs {bb:?}",
                k.name()
            );
            for c in 1..4 {
                assert!(
                    (ba[c] - bb[c]).abs() <= tol * gs * 2e-4,
                    "{} ΣV∇W n = {n}: {ba:?} vs {bb:?}",
                    k.name()
                );
            }
        }
    }

    #[test]
    fn simd_rows_equal_scalar() {
        let Some(simd) = V4::try_new() else {
            return; // no AVX-512 here: only the scalar bodies run
        };
        agree::<CubicSpline>(simd);
        agree::<WendlandC2>(simd);
        agree::<Poly6>(simd);
    }
}
