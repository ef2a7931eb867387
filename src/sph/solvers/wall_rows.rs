//! DFSPH rows of the wall samples (Band et al. 2018, pressure boundaries, in
//! the constraint form of `dfsph.rs`): an active lattice wall sample `b`
//! (see [`WallPairs`]) has the constraint `C_b = ρ_b/ρ0 − 1` with
//! `∂C_b/∂x_f = g_fb`, so its stiffness `k_b` pushes each fluid neighbour by
//! `dt k_b g_fb` and the pair force becomes the symmetric `(k_f + k_b) g_fb`
//! (Akinci's one-sided `k_f g_fb` is the fluid row's own part). Jacobi as
//! for the fluid:
//!
//! * constant density: `ρ*_b/ρ0 = ρ_b/ρ0 + dt Σ_f g_fb · v_f`,
//!   `k_b = max(ρ*_b/ρ0 − 1, 0) α_b / dt²`, `α_b = −1 / Σ_f |g_fb|²`;
//! * divergence: `k_b = max(Σ_f g_fb · v_f, 0) α_b / dt` (0 below 20
//!   neighbours, fluid and wall, as for the fluid);
//! * warm start and accumulators per wall sample (`κ_b`, `κ_V,b` as an
//!   impulse), pressure `p_b = −(κ_b + κ_V,b/dt) ρ0` (the sample at ρ0).
//!
//! The solve (`dfsph.rs`) runs these rows after the fluid rows in every
//! iteration (block Gauss–Seidel) and also stops only when their mean error
//! (over the rows with `α_b ≠ 0`) is below the tolerance;
//! `SolveStats::density_error` stays the fluid's.
//!
//! The pair sums are [`rows_divergence_scalar`] (wall side, per row) and
//! [`rows_stiffness_scalar`] (fluid side, per particle, over the zero slot
//! too) with AVX-512 twins that put sixteen rows in a vector, one per lane:
//! rows are short (the bench's dam break: 6.8 fluid pairs per wall row, 2.2
//! wall pairs per fluid particle on average) and each lane sums its row in
//! the scalar order, so both bodies agree bit for bit (test below) and
//! results do not depend on the CPU.
//! The fluid rows' bodies (`jacobi.rs`, sixteen pairs of one row a vector)
//! were not reused: summing in their order moved the settled tank of
//! `tests/sph_hydrostatic.rs` (`wall_pressures_match_rho_g_depth`) from
//! +1.95 % to +6.5 % in the floor layer.

use super::jacobi::Row;
use crate::par::Par;
use crate::sph::density::lanes;
use crate::sph::neighbours::NeighbourLists;
use crate::sph::shared::Out;
use crate::sph::wall_pairs::WallPairs;
use pulp::x86::V4;

/// Density ratio below which a wall row takes no part in the divergence
/// solve: a sample that the fluid does not fill (the second wall layer, or
/// wall above the free surface) has only fluid neighbours at the edge of the
/// support, whose tiny gradients would make `α_b` unbounded.
const MIN_RATIO_DIVERGENCE: f32 = 0.999;

/// Active slots per work item.
const SLOTS: usize = 256;

/// `out[r] = Σ_p (g_p · v_{idx[p]})` over the rows `p ∈ off[r]..off[r + 1]`
/// of `pairs` (a wall row's `Σ_f g_fb · v_f`), each row summed in its order.
///
/// # Panics
/// When `off` has fewer than `out.len() + 1` entries, or a pair or index is
/// out of range.
#[inline(always)]
pub fn rows_divergence_scalar(pairs: Row<'_>, off: &[u32], v: [&[f32]; 3], out: &mut [f32]) {
    for (r, o) in out.iter_mut().enumerate() {
        let mut div = 0.0f32;
        for p in off[r] as usize..off[r + 1] as usize {
            let f = pairs.idx[p] as usize;
            div += pairs.gx[p] * v[0][f] + pairs.gy[p] * v[1][f] + pairs.gz[p] * v[2][f];
        }
        *o = div;
    }
}

/// AVX-512 body of [`rows_divergence_scalar`]: sixteen rows a vector, one
/// row per lane, pair `p` of every row at once (indices, gradients and
/// velocities gathered, lanes past their row's end masked). Each lane makes
/// the scalar twin's operations in its order (no fused multiply-adds), so
/// the results are equal bit for bit.
///
/// # Safety
/// `off` has at least `out.len() + 1` entries, every `off[r + 1]` is at most
/// the length of the slices of `pairs`, every index is below the length of
/// each slice of `v`, and all of them fit in an `i32`.
#[inline(always)]
pub unsafe fn rows_divergence_v4(simd: V4, pairs: Row<'_>, off: &[u32], v: [&[f32]; 3], out: &mut [f32]) {
    let a = simd.avx512f;
    let n = out.len();
    debug_assert!(off.len() > n);
    let (zero, zi) = (a._mm512_setzero_ps(), a._mm512_setzero_si512());
    let mut r = 0;
    while r < n {
        let m = lanes(r, n);
        let start = a._mm512_maskz_loadu_epi32(m, off.as_ptr().add(r) as *const i32);
        let end = a._mm512_maskz_loadu_epi32(m, off.as_ptr().add(r + 1) as *const i32);
        let len = a._mm512_sub_epi32(end, start);
        let longest = a._mm512_reduce_max_epi32(len);
        let mut acc = zero;
        for p in 0..longest {
            let pv = a._mm512_set1_epi32(p);
            let mk = a._mm512_cmpgt_epi32_mask(len, pv);
            let at = a._mm512_add_epi32(start, pv);
            let f = a._mm512_mask_i32gather_epi32::<4>(zi, mk, at, pairs.idx.as_ptr() as *const i32);
            let gx = a._mm512_mask_i32gather_ps::<4>(zero, mk, at, pairs.gx.as_ptr());
            let gy = a._mm512_mask_i32gather_ps::<4>(zero, mk, at, pairs.gy.as_ptr());
            let gz = a._mm512_mask_i32gather_ps::<4>(zero, mk, at, pairs.gz.as_ptr());
            let vx = a._mm512_mask_i32gather_ps::<4>(zero, mk, f, v[0].as_ptr());
            let vy = a._mm512_mask_i32gather_ps::<4>(zero, mk, f, v[1].as_ptr());
            let vz = a._mm512_mask_i32gather_ps::<4>(zero, mk, f, v[2].as_ptr());
            let t = a._mm512_add_ps(
                a._mm512_add_ps(a._mm512_mul_ps(gx, vx), a._mm512_mul_ps(gy, vy)),
                a._mm512_mul_ps(gz, vz),
            );
            acc = a._mm512_mask_add_ps(acc, mk, acc, t);
        }
        a._mm512_mask_storeu_ps(out.as_mut_ptr().add(r), m, acc);
        r += 16;
    }
}

/// `v[r] += dt Σ_p k_{idx[p]} g_p` over the rows `p ∈ off[r]..off[r + 1]` of
/// `pairs` (a fluid particle's wall pairs, `idx` the slots), each row summed
/// in its order.
///
/// # Panics
/// When `off` has fewer than `v[0].len() + 1` entries, the planes of `v`
/// differ in length, or a pair or slot is out of range.
#[inline(always)]
pub fn rows_stiffness_scalar(pairs: Row<'_>, off: &[u32], k: &[f32], dt: f32, v: [&mut [f32]; 3]) {
    let [vx, vy, vz] = v;
    let n = vx.len();
    let (vy, vz) = (&mut vy[..n], &mut vz[..n]);
    for r in 0..n {
        let (mut s0, mut s1, mut s2) = (0.0f32, 0.0f32, 0.0f32);
        for p in off[r] as usize..off[r + 1] as usize {
            let kb = k[pairs.idx[p] as usize];
            s0 += kb * pairs.gx[p];
            s1 += kb * pairs.gy[p];
            s2 += kb * pairs.gz[p];
        }
        vx[r] += dt * s0;
        vy[r] += dt * s1;
        vz[r] += dt * s2;
    }
}

/// AVX-512 body of [`rows_stiffness_scalar`] (sixteen rows a vector, as
/// [`rows_divergence_v4`]); equal to it bit for bit.
///
/// # Safety
/// `off` has at least `v[0].len() + 1` entries, the planes of `v` are equally
/// long, every `off[r + 1]` is at most the length of the slices of `pairs`,
/// every index is below `k.len()`, and all of them fit in an `i32`.
#[inline(always)]
pub unsafe fn rows_stiffness_v4(simd: V4, pairs: Row<'_>, off: &[u32], k: &[f32], dt: f32, v: [&mut [f32]; 3]) {
    let a = simd.avx512f;
    let [vx, vy, vz] = v;
    let n = vx.len();
    debug_assert!(off.len() > n && vy.len() == n && vz.len() == n);
    let (zero, zi) = (a._mm512_setzero_ps(), a._mm512_setzero_si512());
    let dtv = a._mm512_set1_ps(dt);
    let mut r = 0;
    while r < n {
        let m = lanes(r, n);
        let start = a._mm512_maskz_loadu_epi32(m, off.as_ptr().add(r) as *const i32);
        let end = a._mm512_maskz_loadu_epi32(m, off.as_ptr().add(r + 1) as *const i32);
        let len = a._mm512_sub_epi32(end, start);
        let longest = a._mm512_reduce_max_epi32(len);
        let (mut s0, mut s1, mut s2) = (zero, zero, zero);
        for p in 0..longest {
            let pv = a._mm512_set1_epi32(p);
            let mk = a._mm512_cmpgt_epi32_mask(len, pv);
            let at = a._mm512_add_epi32(start, pv);
            let slot = a._mm512_mask_i32gather_epi32::<4>(zi, mk, at, pairs.idx.as_ptr() as *const i32);
            let gx = a._mm512_mask_i32gather_ps::<4>(zero, mk, at, pairs.gx.as_ptr());
            let gy = a._mm512_mask_i32gather_ps::<4>(zero, mk, at, pairs.gy.as_ptr());
            let gz = a._mm512_mask_i32gather_ps::<4>(zero, mk, at, pairs.gz.as_ptr());
            let kb = a._mm512_mask_i32gather_ps::<4>(zero, mk, slot, k.as_ptr());
            s0 = a._mm512_mask_add_ps(s0, mk, s0, a._mm512_mul_ps(kb, gx));
            s1 = a._mm512_mask_add_ps(s1, mk, s1, a._mm512_mul_ps(kb, gy));
            s2 = a._mm512_mask_add_ps(s2, mk, s2, a._mm512_mul_ps(kb, gz));
        }
        for (c, s) in [(vx.as_mut_ptr(), s0), (vy.as_mut_ptr(), s1), (vz.as_mut_ptr(), s2)] {
            let c = c.add(r);
            let old = a._mm512_maskz_loadu_ps(m, c);
            a._mm512_mask_storeu_ps(c, m, a._mm512_add_ps(old, a._mm512_mul_ps(dtv, s)));
        }
        r += 16;
    }
}

/// Per wall sample accumulators and per active slot iterates.
#[derive(Clone, Debug, Default)]
pub(super) struct WallState {
    /// `κ_b` per wall sample.
    pub kappa: Vec<f32>,
    /// `κ_V,b · dt` per wall sample.
    pub kappa_v: Vec<f32>,
    /// Stiffness per active slot, and 0 in the zero slot after them.
    stiff: Vec<f32>,
    /// Per work item: sum of the predicted errors, rows.
    sums: Vec<(f64, u32)>,
}

/// Which accumulator a solve uses.
#[derive(Clone, Copy, PartialEq)]
pub(super) enum Acc {
    Density,
    Divergence,
}

impl WallState {
    fn acc(&mut self, a: Acc) -> &mut Vec<f32> {
        match a {
            Acc::Density => &mut self.kappa,
            Acc::Divergence => &mut self.kappa_v,
        }
    }

    /// New stiffnesses of the active wall rows from the fluid velocities `v`.
    /// With `warm = Some(share)` they are `share ×` the accumulator where the
    /// row is compressed now, and every accumulator is reset. Returns the mean
    /// error of the rows with `α_b ≠ 0` (compression, or divergence for the
    /// divergence solve). `simd`: the AVX-512 row bodies, else the scalar
    /// twins (which sum in the order of the rows).
    #[allow(clippy::too_many_arguments)]
    pub fn predict(
        &mut self,
        w: &WallPairs,
        v: [&[f32]; 3],
        acc: Acc,
        dt: f32,
        warm: Option<f32>,
        min_neighbours: u32,
        simd: Option<V4>,
        par: &Par,
    ) -> f64 {
        let n = w.active.len();
        let nb = w.samples();
        for a in [&mut self.kappa, &mut self.kappa_v] {
            if a.len() != nb {
                a.clear();
                a.resize(nb, 0.0);
            }
        }
        // one more: the zero slot of the pairs without a row
        self.stiff.resize(n + 1, 0.0);
        self.stiff[n] = 0.0;
        let (divergence, scale) = match acc {
            Acc::Density => (false, 1.0 / (dt * dt)),
            Acc::Divergence => (true, 1.0 / dt),
        };
        let accv = match acc {
            Acc::Density => &self.kappa,
            Acc::Divergence => &self.kappa_v,
        };
        let items = n.div_ceil(SLOTS);
        self.sums.resize(items, (0.0, 0));
        let ost = Out::new(&mut self.stiff[..n]);
        let osum = Out::new(&mut self.sums);
        for c in v {
            assert_eq!(w.particles(), c.len(), "wall pairs of other particles");
        }
        par.for_each(items, |c| {
            let r = c * SLOTS..((c + 1) * SLOTS).min(n);
            // SAFETY: disjoint slot ranges per work item.
            let st = unsafe { ost.range(r.clone()) };
            // SAFETY: item c is the only writer of slot c.
            let sum = unsafe { &mut osum.range(c..c + 1)[0] };
            let pairs = Row {
                idx: &w.fluid,
                gx: &w.gx,
                gy: &w.gy,
                gz: &w.gz,
            };
            let off = &w.off[r.start..r.end + 1];
            let mut divs = [0.0f32; SLOTS];
            let divs = &mut divs[..r.len()];
            match simd {
                // SAFETY: the rows hold fluid indices below the velocity
                // planes' length (asserted above) and one gradient per index;
                // `off` ends at the pairs' length.
                Some(simd) => simd.vectorize(|| unsafe { rows_divergence_v4(simd, pairs, off, v, divs) }),
                None => rows_divergence_scalar(pairs, off, v, divs),
            }
            *sum = (0.0, 0);
            for ((k, s), &div) in r.enumerate().zip(divs.iter()) {
                let pred = if divergence {
                    if w.ratio[s] < MIN_RATIO_DIVERGENCE || w.neighbours[s] < min_neighbours {
                        0.0
                    } else {
                        div.max(0.0)
                    }
                } else {
                    (w.ratio[s] + dt * div - 1.0).max(0.0)
                };
                if w.alpha[s] != 0.0 {
                    sum.0 += pred as f64;
                    sum.1 += 1;
                }
                st[k] = match warm {
                    None => pred * w.alpha[s] * scale,
                    Some(share) if pred > 0.0 => share * accv[w.active[s] as usize],
                    Some(_) => 0.0,
                };
            }
        });
        if warm.is_some() {
            self.acc(acc).fill(0.0);
        }
        let (e, m) = self.sums[..items]
            .iter()
            .fold((0.0, 0u32), |a, b| (a.0 + b.0, a.1 + b.1));
        if m > 0 {
            e / m as f64
        } else {
            0.0
        }
    }

    /// `v_f += dt k_b g_fb` over every wall pair, and `acc_b += k_b`. `simd`
    /// as in [`predict`](Self::predict).
    #[allow(clippy::too_many_arguments)]
    pub fn apply(
        &mut self,
        w: &WallPairs,
        lists: &NeighbourLists,
        v: [&mut [f32]; 3],
        acc: Acc,
        dt: f32,
        simd: Option<V4>,
        par: &Par,
    ) {
        let [vx, vy, vz] = v;
        let (ovx, ovy, ovz) = (Out::new(vx), Out::new(vy), Out::new(vz));
        let stiff = &self.stiff;
        assert_eq!(stiff.len(), w.zero_slot() as usize + 1, "stiffnesses of other pairs");
        let chunks = lists.chunks();
        par.for_each(chunks.len(), |c| {
            let (ch, cw) = (&chunks[c], &w.chunks[c]);
            // SAFETY: chunks cover disjoint particle ranges.
            let (vx, vy, vz) = unsafe {
                (
                    ovx.range(ch.begin..ch.end),
                    ovy.range(ch.begin..ch.end),
                    ovz.range(ch.begin..ch.end),
                )
            };
            let pairs = Row {
                idx: &cw.slot,
                gx: &cw.gx,
                gy: &cw.gy,
                gz: &cw.gz,
            };
            let off = &ch.boff[..];
            assert!(off.len() == vx.len() + 1 && *off.last().unwrap() as usize <= cw.slot.len());
            match simd {
                // SAFETY: every slot is < the stiffness length (the zero slot
                // is its last entry, asserted above), one gradient per slot,
                // `boff` has one entry more than the chunk has particles.
                Some(simd) => {
                    simd.vectorize(|| unsafe { rows_stiffness_v4(simd, pairs, off, stiff, dt, [vx, vy, vz]) })
                }
                None => rows_stiffness_scalar(pairs, off, stiff, dt, [vx, vy, vz]),
            }
        });
        let active = &w.active;
        let a = match acc {
            Acc::Density => &mut self.kappa,
            Acc::Divergence => &mut self.kappa_v,
        };
        for (s, &b) in active.iter().enumerate() {
            a[b as usize] += self.stiff[s];
        }
    }

    /// Reset the accumulator of a solve that starts cold.
    pub fn reset(&mut self, acc: Acc) {
        self.acc(acc).fill(0.0);
    }

    /// `κ_V` as an impulse (after the divergence solve of length `dt`).
    pub fn scale_divergence(&mut self, dt: f32) {
        for k in &mut self.kappa_v {
            *k *= dt;
        }
    }

    /// Pressure of every wall sample (0 where none acted).
    pub fn pressure_field(&self, nb: usize, rho0: f32, inv_dt: f32, out: &mut Vec<f32>) {
        out.clear();
        if self.kappa.len() != nb {
            out.resize(nb, 0.0);
            return;
        }
        out.extend(
            self.kappa
                .iter()
                .zip(&self.kappa_v)
                .map(|(k, kv)| -(k + kv * inv_dt) * rho0),
        );
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Rows of random lengths (0–40, so some blocks of sixteen are empty and
    /// most are ragged) over random indices: the AVX-512 bodies equal the
    /// scalar twins bit for bit.
    #[test]
    fn simd_rows_equal_scalar_bit_for_bit() {
        let Some(simd) = V4::try_new() else {
            return; // no AVX-512 here: only the scalar bodies run
        };
        let mut rng = crate::test_rng::Rng(123456789);
        let mut next = || rng.bits();
        let np = 700;
        for rows in [0usize, 1, 15, 16, 17, 40, 97] {
            let mut off = vec![0u32];
            for r in 0..rows {
                // runs of empty rows, as interior fluid particles have
                let len = if (r / 16) % 3 == 1 { 0 } else { next() % 41 };
                off.push(off[r] + len as u32);
            }
            let pairs = *off.last().unwrap() as usize;
            let mut rnd = || (next() % (1 << 24)) as f32 / (1u32 << 24) as f32 - 0.5;
            let idx: Vec<u32> = (0..pairs).map(|q| ((q * 53 + 7) % np) as u32).collect();
            let g: Vec<Vec<f32>> = (0..3).map(|_| (0..pairs).map(|_| rnd()).collect()).collect();
            let v: Vec<Vec<f32>> = (0..3).map(|_| (0..np).map(|_| rnd()).collect()).collect();
            let k: Vec<f32> = (0..np).map(|_| rnd()).collect();
            let row = Row {
                idx: &idx,
                gx: &g[0],
                gy: &g[1],
                gz: &g[2],
            };
            let vs = [&v[0][..], &v[1][..], &v[2][..]];
            let (mut a, mut b) = (vec![0.0f32; rows], vec![0.0f32; rows]);
            rows_divergence_scalar(row, &off, vs, &mut a);
            // SAFETY: indices < np, rows within the pairs, off has rows + 1 entries.
            simd.vectorize(|| unsafe { rows_divergence_v4(simd, row, &off, vs, &mut b) });
            for r in 0..rows {
                assert_eq!(
                    a[r].to_bits(),
                    b[r].to_bits(),
                    "divergence, {rows} rows, row {r}: {} vs {}",
                    a[r],
                    b[r]
                );
            }
            let mut va: Vec<Vec<f32>> = (0..3).map(|_| (0..rows).map(|_| rnd()).collect()).collect();
            let mut vb = va.clone();
            let [x, y, z] = &mut va[..] else { unreachable!() };
            rows_stiffness_scalar(row, &off, &k, 0.01, [x, y, z]);
            let [x, y, z] = &mut vb[..] else { unreachable!() };
            // SAFETY: as above, indices < k.len().
            simd.vectorize(|| unsafe { rows_stiffness_v4(simd, row, &off, &k, 0.01, [x, y, z]) });
            for c in 0..3 {
                for r in 0..rows {
                    assert_eq!(
                        va[c][r].to_bits(),
                        vb[c][r].to_bits(),
                        "stiffness, {rows} rows, axis {c}, row {r}"
                    );
                }
            }
        }
    }
}
