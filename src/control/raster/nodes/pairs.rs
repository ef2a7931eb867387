//! The particle × node pair bodies of the raster on nodes: the gather's
//! sums over a block's restricted fluid ([`gather_nodes`], eqs. 4 and the
//! §3.3 filtered velocity with the interpolated kernel of eq. 5) and the
//! scatter's element sums at the node vectors ([`scatter_node_sums`]), each
//! with its 8-lane twin (`*_v3`, equal bit for bit; tests in the parent
//! module).

use super::{NodeFluid, Nodes, NODE_LANES};
use crate::control::kernel::ControlKernel;
use crate::control::raster::{each3, ScatterAcc, Source, BLOCK};
use core::arch::x86_64::_CMP_GT_OQ;
use pulp::x86::{V3, V4};
use pulp::{cast, f32x8};

/// The position of the particle at `p` relative to the centre of the first
/// cell of the block at `o` (the frame of [`Nodes`]).
#[inline(always)]
pub fn relative(p: [f32; 3], o: [usize; 3]) -> [f32; 3] {
    [0, 1, 2].map(|a| p[a] - (o[a] as f32 + 0.5))
}

/// The gathered sums `[Σ V_e W̃, Σ V_e W̃ v(e)]` of the particle at `rel`
/// ([`relative`]) from a block's restricted fluid `q`, over the node vectors
/// `vectors` (bits), lanes summed left to right. Portable body;
/// [`gather_nodes_v3`] is its twin.
#[inline(always)]
pub fn gather_nodes(nodes: &Nodes, k: &ControlKernel, rel: [f32; 3], vectors: u64, q: &NodeFluid) -> [f32; 4] {
    let (h2, norm) = (k.radius2(), k.norm());
    let mut acc = [[0.0f32; BLOCK]; 4];
    let mut left = vectors;
    while left != 0 {
        let v = left.trailing_zeros() as usize;
        left &= left - 1;
        for l in 0..BLOCK {
            let i = v * BLOCK + l;
            let dx = rel[0] - nodes.at[0][i];
            let dy = rel[1] - nodes.at[1][i];
            let dz = rel[2] - nodes.at[2][i];
            let t = (h2 - (dx * dx + dy * dy + dz * dz)).max(0.0);
            let w = norm * t * t * t;
            for c in 0..4 {
                acc[c][l] += w * q[c][i];
            }
        }
    }
    acc.map(|a| a.iter().sum())
}

/// [`gather_nodes`] with the sums in registers (equal bit for bit).
#[inline(always)]
pub fn gather_nodes_v3(
    simd: V3,
    nodes: &Nodes,
    k: &ControlKernel,
    rel: [f32; 3],
    vectors: u64,
    q: &NodeFluid,
) -> [f32; 4] {
    let (h2, norm, zero) = (
        simd.splat_f32x8(k.radius2()),
        simd.splat_f32x8(k.norm()),
        simd.splat_f32x8(0.0),
    );
    let r = each3(rel, |c| simd.splat_f32x8(c));
    let lanes = |a: &[f32; NODE_LANES], v: usize| -> f32x8 {
        cast::<[f32; BLOCK], f32x8>(a[v * BLOCK..][..BLOCK].try_into().unwrap())
    };
    let mut acc = [zero; 4];
    let mut left = vectors;
    while left != 0 {
        let v = left.trailing_zeros() as usize;
        left &= left - 1;
        let d = each3([0, 1, 2], |a| simd.sub_f32x8(r[a], lanes(&nodes.at[a], v)));
        let d2 = simd.add_f32x8(
            simd.add_f32x8(simd.mul_f32x8(d[0], d[0]), simd.mul_f32x8(d[1], d[1])),
            simd.mul_f32x8(d[2], d[2]),
        );
        let t = simd.max_f32x8(simd.sub_f32x8(h2, d2), zero);
        let w = simd.mul_f32x8(simd.mul_f32x8(simd.mul_f32x8(norm, t), t), t);
        for c in 0..4 {
            acc[c] = simd.add_f32x8(acc[c], simd.mul_f32x8(w, lanes(&q[c], v)));
        }
    }
    acc.map(|a| cast::<f32x8, [f32; BLOCK]>(a).iter().sum())
}

/// The element sums at node vector `v` of the block whose first cell centre
/// is at `base` (`o + ½`) from the particles `list` (indices into
/// `sources`) whose `reach` (node-vector bits per list entry) holds `v`,
/// added in list order: per node the sums [`crate::control::raster::scatter_row`] gives a
/// cell there. Portable body; [`scatter_node_sums_v3`] is its twin.
#[inline(always)]
pub fn scatter_node_sums(
    nodes: &Nodes,
    k: &ControlKernel,
    base: [f32; 3],
    v: usize,
    list: &[u32],
    reach: &[u64],
    sources: &[Source],
) -> ScatterAcc {
    let (h2, norm) = (k.radius2(), k.norm());
    let mut acc = [[0.0f32; BLOCK]; 10];
    for (&i, &m) in list.iter().zip(reach) {
        if m >> v & 1 == 0 {
            continue;
        }
        let s = &sources[i as usize];
        let e = &s.e;
        let rel = [0, 1, 2].map(|a| s.p[a] - base[a]);
        let scale = e.weight * norm;
        for l in 0..BLOCK {
            let i = v * BLOCK + l;
            let d = [0, 1, 2].map(|a| rel[a] - nodes.at[a][i]);
            let d2 = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
            let t = (h2 - d2).max(0.0);
            let w = scale * t * t * t;
            acc[0][l] += w;
            for c in 0..3 {
                acc[1 + c][l] += w * e.v[c];
                acc[4 + c][l] += w * e.t[c];
            }
            if s.attract {
                // n̂ = (p − x_e)/|p − x_e|; zero at the particle itself
                let inv = if d2 > 0.0 { 1.0 / d2.sqrt() } else { 0.0 };
                let sc = w * e.alpha * inv;
                for c in 0..3 {
                    acc[7 + c][l] += sc * d[c];
                }
            }
        }
    }
    acc
}

/// [`scatter_node_sums`] with the ten sums in registers (equal bit for bit).
#[allow(clippy::too_many_arguments)]
#[inline(always)]
pub fn scatter_node_sums_v3(
    simd: V3,
    nodes: &Nodes,
    k: &ControlKernel,
    base: [f32; 3],
    v: usize,
    list: &[u32],
    reach: &[u64],
    sources: &[Source],
) -> ScatterAcc {
    let (h2, zero, one) = (
        simd.splat_f32x8(k.radius2()),
        simd.splat_f32x8(0.0),
        simd.splat_f32x8(1.0),
    );
    let norm = k.norm();
    let at = each3([0, 1, 2], |a| {
        cast::<[f32; BLOCK], f32x8>(nodes.at[a][v * BLOCK..][..BLOCK].try_into().unwrap())
    });
    let mut acc = [zero; 10];
    for (&i, &m) in list.iter().zip(reach) {
        if m >> v & 1 == 0 {
            continue;
        }
        let s = &sources[i as usize];
        let e = &s.e;
        let d = each3([0, 1, 2], |a| simd.sub_f32x8(simd.splat_f32x8(s.p[a] - base[a]), at[a]));
        let d2 = simd.add_f32x8(
            simd.add_f32x8(simd.mul_f32x8(d[0], d[0]), simd.mul_f32x8(d[1], d[1])),
            simd.mul_f32x8(d[2], d[2]),
        );
        let t = simd.max_f32x8(simd.sub_f32x8(h2, d2), zero);
        let w = simd.mul_f32x8(
            simd.mul_f32x8(simd.mul_f32x8(simd.splat_f32x8(e.weight * norm), t), t),
            t,
        );
        acc[0] = simd.add_f32x8(acc[0], w);
        for c in 0..3 {
            acc[1 + c] = simd.add_f32x8(acc[1 + c], simd.mul_f32x8(w, simd.splat_f32x8(e.v[c])));
            acc[4 + c] = simd.add_f32x8(acc[4 + c], simd.mul_f32x8(w, simd.splat_f32x8(e.t[c])));
        }
        if s.attract {
            let positive = simd.cmp_gt_f32x8(d2, zero);
            let inv = simd.select_f32x8(positive, simd.div_f32x8(one, simd.sqrt_f32x8(d2)), zero);
            let sc = simd.mul_f32x8(simd.mul_f32x8(w, simd.splat_f32x8(e.alpha)), inv);
            for c in 0..3 {
                acc[7 + c] = simd.add_f32x8(acc[7 + c], simd.mul_f32x8(sc, d[c]));
            }
        }
    }
    acc.map(cast::<f32x8, [f32; BLOCK]>)
}

/// [`scatter_node_sums`] for the node vectors `2p` and `2p + 1` at once in
/// sixteen AVX-512 lanes (equal bit for bit to the portable body of each):
/// a particle whose `reach` holds either vector is evaluated in both
/// halves, with `W` set to 0 in a half its `reach` leaves out, so that it
/// adds exact zeros there.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
pub fn scatter_node_sums_v4(
    simd: V4,
    nodes: &Nodes,
    k: &ControlKernel,
    base: [f32; 3],
    p: usize,
    list: &[u32],
    reach: &[u64],
    sources: &[Source],
) -> [[f32; 2 * BLOCK]; 10] {
    let a = simd.avx512f;
    let (h2, zero, one) = (
        a._mm512_set1_ps(k.radius2()),
        a._mm512_setzero_ps(),
        a._mm512_set1_ps(1.0),
    );
    let norm = k.norm();
    // SAFETY: lanes 16p..16p + 16 lie in the node arrays (NODE_LANES = 8 · 16).
    let at = each3([0, 1, 2], |c| unsafe {
        a._mm512_loadu_ps(nodes.at[c][2 * p * BLOCK..][..2 * BLOCK].as_ptr())
    });
    let mut acc = [zero; 10];
    for (&i, &m) in list.iter().zip(reach) {
        if m >> (2 * p) & 3 == 0 {
            continue;
        }
        let s = &sources[i as usize];
        let e = &s.e;
        let d = each3([0, 1, 2], |c| {
            a._mm512_sub_ps(a._mm512_set1_ps(s.p[c] - base[c]), at[c])
        });
        let d2 = a._mm512_add_ps(
            a._mm512_add_ps(a._mm512_mul_ps(d[0], d[0]), a._mm512_mul_ps(d[1], d[1])),
            a._mm512_mul_ps(d[2], d[2]),
        );
        let t = a._mm512_max_ps(a._mm512_sub_ps(h2, d2), zero);
        // W = 0 in a half the particle's reach leaves out (as the portable body skips it)
        let halves = (m >> (2 * p) & 1) as u16 * 0x00ff | (m >> (2 * p + 1) & 1) as u16 * 0xff00;
        let w = a._mm512_maskz_mul_ps(
            halves,
            a._mm512_mul_ps(a._mm512_mul_ps(a._mm512_set1_ps(e.weight * norm), t), t),
            t,
        );
        acc[0] = a._mm512_add_ps(acc[0], w);
        for c in 0..3 {
            acc[1 + c] = a._mm512_add_ps(acc[1 + c], a._mm512_mul_ps(w, a._mm512_set1_ps(e.v[c])));
            acc[4 + c] = a._mm512_add_ps(acc[4 + c], a._mm512_mul_ps(w, a._mm512_set1_ps(e.t[c])));
        }
        if s.attract {
            let positive = a._mm512_cmp_ps_mask::<_CMP_GT_OQ>(d2, zero);
            let inv = a._mm512_maskz_div_ps(positive, one, a._mm512_sqrt_ps(d2));
            let sc = a._mm512_mul_ps(a._mm512_mul_ps(w, a._mm512_set1_ps(e.alpha)), inv);
            for c in 0..3 {
                acc[7 + c] = a._mm512_add_ps(acc[7 + c], a._mm512_mul_ps(sc, d[c]));
            }
        }
    }
    acc.map(|v| {
        let mut out = [0.0f32; 2 * BLOCK];
        // SAFETY: 16 floats.
        unsafe { a._mm512_storeu_ps(out.as_mut_ptr(), v) };
        out
    })
}
