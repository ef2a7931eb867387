//! AVX2 bodies of the per-block raster loops, written with explicit 8-lane
//! vectors (pulp's `V3`, one `f32x8` per block row).
//!
//! The lane-array loops of [`super::gather_row`] are left to the compiler's
//! vectoriser, and in the gather's per-particle loop it gave up: the four
//! accumulators went to the stack and each lane was computed in scalar code
//! (about 25 ns per block row on the paper's T-junction). Here the
//! accumulators are four registers for the whole block.
//!
//! Each function performs the same operations in the same order as its
//! portable twin ([`super::gather_block`]): separate multiplies and adds, no
//! fused multiply-add, lanes summed left to right at the end. The results are
//! therefore equal bit for bit, which a test checks, and a run gives the same
//! frames with or without AVX2.

use super::{block_row, each3, sample_at, ScatterAcc, Source, BLOCK};
use crate::control::kernel::ControlKernel;
use pulp::x86::V3;
use pulp::{cast, f32x8};

#[inline(always)]
fn row(s: &[f32], plane: usize, r: usize) -> f32x8 {
    let lanes: [f32; BLOCK] = s[sample_at(plane, r)..][..BLOCK].try_into().unwrap();
    cast(lanes)
}

/// [`super::gather_block`] with the block's accumulators in registers.
#[inline(always)]
pub fn gather_block_v3(simd: V3, k: &ControlKernel, p: [f32; 3], o: [usize; 3], rows: u64, s: &[f32]) -> [f32; 4] {
    let (h2, norm) = (k.radius2(), k.w(0.0) / (k.radius2() * k.radius2() * k.radius2()));
    let iota: f32x8 = cast([0.0f32, 1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0]);
    let (h2v, normv, zero) = (simd.splat_f32x8(h2), simd.splat_f32x8(norm), simd.splat_f32x8(0.0));
    let mut acc = [zero; 4];
    let mut left = rows;
    while left != 0 {
        let r = left.trailing_zeros() as usize;
        left &= left - 1;
        let rp = block_row(p, o, r).0;
        let dx = simd.sub_f32x8(iota, simd.splat_f32x8(rp.x0));
        let d2 = simd.add_f32x8(simd.mul_f32x8(dx, dx), simd.splat_f32x8(rp.dyz2));
        let t = simd.max_f32x8(simd.sub_f32x8(h2v, d2), zero);
        let w = simd.mul_f32x8(
            simd.mul_f32x8(simd.mul_f32x8(simd.mul_f32x8(normv, t), t), t),
            row(s, 3, r),
        );
        acc[0] = simd.add_f32x8(acc[0], w);
        for a in 0..3 {
            acc[1 + a] = simd.add_f32x8(acc[1 + a], simd.mul_f32x8(w, row(s, a, r)));
        }
    }
    acc.map(|a| cast::<f32x8, [f32; BLOCK]>(a).iter().sum())
}

/// [`super::scatter_row_sums`] with the row's ten sums in registers.
#[inline(always)]
pub fn scatter_row_sums_v3(
    simd: V3,
    k: &ControlKernel,
    o: [usize; 3],
    r: usize,
    list: &[u32],
    reach: &[u64],
    sources: &[Source],
) -> ScatterAcc {
    let (h2, norm) = (k.radius2(), k.w(0.0) / (k.radius2() * k.radius2() * k.radius2()));
    let iota: f32x8 = cast([0.0f32, 1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0]);
    let (h2v, zero, one) = (simd.splat_f32x8(h2), simd.splat_f32x8(0.0), simd.splat_f32x8(1.0));
    let mut a = [zero; 10];
    for (&i, &m) in list.iter().zip(reach) {
        if m >> r & 1 == 0 {
            continue;
        }
        let src = &sources[i as usize];
        let (rp, dy, dz) = block_row(src.p, o, r);
        let e = &src.e;
        let x0 = simd.splat_f32x8(rp.x0);
        let dyz2 = simd.splat_f32x8(rp.dyz2);
        let dx = simd.sub_f32x8(iota, x0);
        let d2 = simd.add_f32x8(simd.mul_f32x8(dx, dx), dyz2);
        let t = simd.max_f32x8(simd.sub_f32x8(h2v, d2), zero);
        // `e.weight * norm * t * t * t` multiplies left to right: the first product is a scalar
        let w = simd.mul_f32x8(
            simd.mul_f32x8(simd.mul_f32x8(simd.splat_f32x8(e.weight * norm), t), t),
            t,
        );
        a[0] = simd.add_f32x8(a[0], w);
        for c in 0..3 {
            a[1 + c] = simd.add_f32x8(a[1 + c], simd.mul_f32x8(w, simd.splat_f32x8(e.v[c])));
            a[4 + c] = simd.add_f32x8(a[4 + c], simd.mul_f32x8(w, simd.splat_f32x8(e.t[c])));
        }
        if src.attract {
            let nx = simd.sub_f32x8(x0, iota);
            let d2 = simd.add_f32x8(simd.mul_f32x8(nx, nx), dyz2);
            let positive = simd.cmp_gt_f32x8(d2, zero);
            let inv = simd.select_f32x8(positive, simd.div_f32x8(one, simd.sqrt_f32x8(d2)), zero);
            let s = simd.mul_f32x8(simd.mul_f32x8(w, simd.splat_f32x8(e.alpha)), inv);
            a[7] = simd.add_f32x8(a[7], simd.mul_f32x8(s, nx));
            a[8] = simd.add_f32x8(a[8], simd.mul_f32x8(s, simd.splat_f32x8(dy)));
            a[9] = simd.add_f32x8(a[9], simd.mul_f32x8(s, simd.splat_f32x8(dz)));
        }
    }
    a.map(cast::<f32x8, [f32; BLOCK]>)
}

/// [`super::exp_row`] in one vector, the same operations in the same order.
#[inline(always)]
pub fn exp_v3(simd: V3, x: f32x8) -> f32x8 {
    let s = |c: f32| simd.splat_f32x8(c);
    // lanes are finite here or masked out by the caller (a NaN lane may differ)
    let x = simd.min_f32x8(simd.max_f32x8(x, s(-87.3)), s(88.0));
    let shift = s(12_582_912.0);
    let n = simd.sub_f32x8(
        simd.add_f32x8(simd.mul_f32x8(x, s(std::f32::consts::LOG2_E)), shift),
        shift,
    );
    let r = simd.sub_f32x8(
        simd.sub_f32x8(x, simd.mul_f32x8(n, s(0.693_145_75))),
        simd.mul_f32x8(n, s(1.428_606_8e-6)),
    );
    let mut p = s(1.0 / 5040.0);
    for c in [1.0 / 720.0, 1.0 / 120.0, 1.0 / 24.0, 1.0 / 6.0, 0.5, 1.0, 1.0] {
        p = simd.add_f32x8(simd.mul_f32x8(p, r), s(c));
    }
    let e = simd.wrapping_add_i32x8(simd.convert_f32x8_to_i32x8(n), simd.splat_i32x8(127));
    let scale: f32x8 = cast(simd.shl_const_i32x8::<23>(e));
    simd.mul_f32x8(p, scale)
}

/// [`super::velocity_change_row`] in explicit vectors (equal bit for bit on
/// every lane the caller keeps: `χ > 0`, `fill > 0`).
#[inline(always)]
pub fn velocity_change_row_v3(
    simd: V3,
    acc: &ScatterAcc,
    v_e: [&[f32; BLOCK]; 3],
    fill: &[f32; BLOCK],
    detail: bool,
    w_v: f32,
    span: f32,
) -> [[f32; BLOCK]; 4] {
    let s = |c: f32| simd.splat_f32x8(c);
    let a: &[f32x8; 10] = bytemuck::cast_ref(acc);
    let v_e = each3(v_e, |v| cast::<[f32; BLOCK], f32x8>(*v));
    let fill: f32x8 = cast(*fill);
    let zero = s(0.0);
    let chi = a[0];
    let arg = simd.xor_f32x8(simd.mul_f32x8(simd.mul_f32x8(s(w_v), chi), s(span)), s(-0.0));
    let e = exp_v3(simd, arg);
    let on = simd.and_m32x8(simd.cmp_gt_f32x8(chi, zero), simd.cmp_gt_f32x8(fill, zero));
    let inv = simd.div_f32x8(s(1.0), simd.select_f32x8(on, chi, s(1.0)));
    let k = simd.sub_f32x8(s(1.0), e);
    let mut dv = [zero; 3];
    let (mut m2, mut room) = (zero, zero);
    for c in 0..3 {
        let vp = simd.mul_f32x8(a[1 + c], inv);
        let v_ref = if detail { simd.mul_f32x8(a[4 + c], inv) } else { v_e[c] };
        dv[c] = simd.mul_f32x8(k, simd.sub_f32x8(vp, v_ref));
        m2 = simd.add_f32x8(m2, simd.mul_f32x8(dv[c], dv[c]));
        room = simd.add_f32x8(room, simd.mul_f32x8(simd.sub_f32x8(vp, v_e[c]), dv[c]));
    }
    let keep = if detail {
        let spent = simd.and_m32x8(simd.cmp_gt_f32x8(m2, zero), simd.cmp_le_f32x8(room, zero));
        simd.and_m32x8(on, simd.not_m32x8(spent))
    } else {
        on
    };
    let mut out = [[0.0f32; BLOCK]; 4];
    for c in 0..3 {
        out[c] = cast(simd.select_f32x8(keep, dv[c], zero));
    }
    out[3] = cast(simd.select_f32x8(on, k, zero));
    out
}

/// [`super::attraction_row`] in explicit vectors, the same operations in
/// the same order.
#[inline(always)]
pub fn attraction_row_v3(
    simd: V3,
    acc: &ScatterAcc,
    v_e: [&[f32; BLOCK]; 3],
    fill: &[f32; BLOCK],
    w_a: f32,
    span: f32,
    speed: f32,
) -> [[f32; BLOCK]; 3] {
    let s = |c: f32| simd.splat_f32x8(c);
    let a: &[f32x8; 10] = bytemuck::cast_ref(acc);
    let v = each3(v_e, |x| cast::<[f32; BLOCK], f32x8>(*x));
    let (zero, one) = (s(0.0), s(1.0));
    let chi = a[0];
    let on = simd.and_m32x8(simd.cmp_gt_f32x8(chi, zero), simd.cmp_gt_f32x8(cast(*fill), zero));
    let norm = simd.div_f32x8(s(w_a * span), simd.max_f32x8(chi, one));
    let da = each3([7, 8, 9], |c| simd.mul_f32x8(a[c], norm));
    let m2 = simd.add_f32x8(
        simd.add_f32x8(simd.mul_f32x8(da[0], da[0]), simd.mul_f32x8(da[1], da[1])),
        simd.mul_f32x8(da[2], da[2]),
    );
    let m = simd.sqrt_f32x8(m2);
    let dot = simd.add_f32x8(
        simd.add_f32x8(simd.mul_f32x8(v[0], da[0]), simd.mul_f32x8(v[1], da[1])),
        simd.mul_f32x8(v[2], da[2]),
    );
    let along = simd.div_f32x8(dot, m);
    let allowed = simd.max_f32x8(simd.sub_f32x8(s(speed), along), zero);
    let shorten = simd.and_m32x8(simd.cmp_gt_f32x8(m2, zero), simd.cmp_gt_f32x8(m, allowed));
    let r = simd.select_f32x8(shorten, simd.div_f32x8(allowed, m), one);
    each3(da, |x| cast(simd.select_f32x8(on, simd.mul_f32x8(x, r), zero)))
}

#[cfg(test)]
mod tests {
    use super::super::{
        attraction_row, exp_row, gather_block, reach_mask, scatter_row_sums, velocity_change_row, Emitter, BLOCK_CELLS,
        SAMPLE_PLANES,
    };
    use super::*;

    use crate::test_rng::Rng;

    fn same(a: &[f32], b: &[f32]) -> bool {
        a.iter().zip(b).all(|(x, y)| x.to_bits() == y.to_bits())
    }

    /// Samples of one block: u in [−0.1, 0.1], fill 0 on a third of the cells.
    fn block_samples(r: &mut Rng) -> Vec<f32> {
        (0..SAMPLE_PLANES * BLOCK_CELLS)
            .map(|i| match (i / BLOCK) % SAMPLE_PLANES {
                3 if i % 3 == 0 => 0.0,
                3 => r.f(),
                4 => 1.0 + 0.01 * r.f(),
                _ => 0.2 * (r.f() - 0.5),
            })
            .collect()
    }

    #[test]
    fn vector_block_loops_equal_the_portable_ones_bit_for_bit() {
        let Some(simd) = V3::try_new() else {
            eprintln!("no AVX2 on this machine: nothing to compare");
            return;
        };
        let mut r = Rng(11);
        let o = [24usize, 8, 40];
        let mut reached = 0;
        for case in 0..300 {
            let h = 0.7 + 22.0 * r.f();
            let k = ControlKernel::new(h);
            let s = block_samples(&mut r);
            let liquid = (r.f() * u32::MAX as f32) as u64 | ((r.f() * u32::MAX as f32) as u64) << 32;
            let n = 1 + case % 7;
            let sources: Vec<Source> = (0..n)
                .map(|_| Source {
                    p: [0, 1, 2].map(|a| o[a] as f32 + 4.0 + (2.0 * h + 8.0) * (r.f() - 0.5)),
                    e: Emitter {
                        weight: 0.5 + r.f(),
                        v: [r.f() - 0.5, r.f(), -r.f()],
                        t: [r.f(), 0.1, r.f() - 0.5],
                        alpha: if case % 3 == 0 { 0.0 } else { r.f() },
                        dy: 0.0,
                        dz: 0.0,
                    },
                    attract: case % 2 == 0,
                })
                .collect();
            let list: Vec<u32> = (0..n as u32).collect();
            let reach: Vec<u64> = sources.iter().map(|q| reach_mask(&k, q.p, o) & liquid).collect();
            for (q, &m) in sources.iter().zip(&reach) {
                let (a, b) = (
                    gather_block_v3(simd, &k, q.p, o, m, &s),
                    gather_block(&k, q.p, o, m, &s),
                );
                assert!(same(&a, &b), "gather case {case}: {a:?} vs {b:?}");
                reached += m.count_ones();
            }
            for row in 0..BLOCK * BLOCK {
                let a = scatter_row_sums_v3(simd, &k, o, row, &list, &reach, &sources);
                let b = scatter_row_sums(&k, o, row, &list, &reach, &sources);
                assert!(
                    same(a.as_flattened(), b.as_flattened()),
                    "scatter case {case} row {row}"
                );
                let lane = |pl: usize| -> &[f32; BLOCK] { s[sample_at(pl, row)..][..BLOCK].try_into().unwrap() };
                let (v_e, fill) = ([lane(0), lane(1), lane(2)], lane(3));
                let w_v = [1e-4, 0.02, 0.6, 1e6][row % 4];
                for detail in [false, true] {
                    let x = velocity_change_row_v3(simd, &a, v_e, fill, detail, w_v, 32.0);
                    let y = velocity_change_row(&a, v_e, fill, detail, w_v, 32.0);
                    assert!(
                        same(x.as_flattened(), y.as_flattened()),
                        "velocity change case {case} row {row}"
                    );
                }
                let w_a = [1e-4, -3e-3, 0.5, 1e6][row % 4];
                let x = attraction_row_v3(simd, &a, v_e, fill, w_a, 24.0, 0.05);
                let y = attraction_row(&a, v_e, fill, w_a, 24.0, 0.05);
                assert!(
                    same(x.as_flattened(), y.as_flattened()),
                    "attraction case {case} row {row}"
                );
            }
        }
        assert!(reached > 5_000, "{reached} rows reached");
    }

    #[test]
    fn vector_exp_equals_the_row_exp_bit_for_bit() {
        let Some(simd) = V3::try_new() else {
            return;
        };
        let mut r = Rng(5);
        for _ in 0..5000 {
            let x: [f32; BLOCK] = std::array::from_fn(|_| -100.0 + 200.0 * r.f());
            let a: [f32; BLOCK] = cast(exp_v3(simd, cast(x)));
            assert!(same(&a, &exp_row(&x)), "{x:?}");
        }
    }
}
