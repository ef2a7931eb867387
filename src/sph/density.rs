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

use super::kernels::Kernel;
use super::neighbours::NeighbourLists;
use super::shared::Out;
use crate::par::Par;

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
    let (px, py, pz) = (pos[0], pos[1], pos[2]);
    par.for_each_chunk_mut(lists.chunks_mut(), 1, |_, chs| {
        for ch in chs {
            let np = ch.idx.len();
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
            for (kk, rho_i) in rho_c.iter_mut().enumerate() {
                let i = ch.begin + kk;
                let (xi, yi, zi) = (px[i], py[i], pz[i]);
                let mut sum = 0.0f32;
                let (mut g0, mut g1, mut g2, mut gq) = (0.0f32, 0.0f32, 0.0f32, 0.0f32);
                let fl = ch.fluid(kk);
                let (idx, gx, gy, gz) = (
                    &ch.idx[fl.clone()],
                    &mut ch.gx[fl.clone()],
                    &mut ch.gy[fl.clone()],
                    &mut ch.gz[fl],
                );
                for (q, &j) in idx.iter().enumerate() {
                    let j = j as usize;
                    let (dx, dy, dz) = (xi - px[j], yi - py[j], zi - pz[j]);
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
                ch.gsx[kk] = g0;
                ch.gsy[kk] = g1;
                ch.gsz[kk] = g2;
                ch.gsq[kk] = gq;
                let (mut bsum, mut b0, mut b1, mut b2) = (0.0f32, 0.0f32, 0.0f32, 0.0f32);
                if let Some(b) = boundary {
                    for &j in &ch.bidx[ch.boundary(kk)] {
                        let j = j as usize;
                        let (dx, dy, dz) = (xi - b.pos[0][j], yi - b.pos[1][j], zi - b.pos[2][j]);
                        let r = (dx * dx + dy * dy + dz * dz).sqrt();
                        let v = b.volume[j];
                        let (w, g) = k.w_and_grad(r);
                        bsum += v * w;
                        let g = v * g;
                        b0 += dx * g;
                        b1 += dy * g;
                        b2 += dz * g;
                    }
                }
                ch.bsx[kk] = b0;
                ch.bsy[kk] = b1;
                ch.bsz[kk] = b2;
                *rho_i = rho0 * (volume * (sum + w0) + bsum);
            }
        }
    });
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
