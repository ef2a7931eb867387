//! Surface tension of Akinci, Akinci & Teschner 2013 ("Versatile surface
//! tension and adhesion for SPH fluids"), computed only when the
//! configuration sets [`SphConfig::surface_tension`](super::SphConfig) γ > 0.
//!
//! Per fluid pair, with `x_ij = x_i − x_j`, `r = |x_ij|`, support radius `h`
//! and the particle mass `m = ρ0 V`:
//!
//! * cohesion (eq. 1): `a_i ← −γ m C(r) x_ij / r`, with the cohesion kernel
//!   (eq. 2) `C(r) = 32/(π h⁹) · (h − r)³ r³` for `h/2 < r ≤ h`,
//!   `2 (h − r)³ r³ − h⁶/64` for `0 < r ≤ h/2` (repulsive there), 0 beyond;
//! * curvature (eq. 5): `a_i ← −γ (n_i − n_j)` with the scaled normals
//!   (eq. 4) `n_i = h Σ_j (m/ρ_j) ∇W(x_j − x_i)`, which point out of the fluid
//!   at its surface and vanish inside (stored in [`Attr::NormalX`]…`Z`, which
//!   exist only when surface tension is on);
//! * both scaled by the symmetric correction `K_ij = 2ρ0/(ρ_i + ρ_j)` (eq. 6),
//!   which strengthens the pull where the surface is under-dense.
//!
//! Every term is antisymmetric in `i, j` (equal masses), so the pass
//! conserves linear momentum. Walls take no part (Akinci's adhesion term,
//! eq. 7, is not implemented): near a wall the normals see only the fluid.

use super::neighbours::NeighbourLists;
use super::particles::{Attr, Particles};
use super::shared::{for_chunks, put, Out, PerChunk};
use crate::par::Par;
use std::f32::consts::PI;

/// The particle attributes surface tension needs.
pub const ATTRS: [Attr; 3] = [Attr::NormalX, Attr::NormalY, Attr::NormalZ];

/// Akinci 2013's cohesion kernel `C(r)` (eq. 2) for support radius `h`.
#[derive(Clone, Copy, Debug)]
pub struct Cohesion {
    h: f32,
    c: f32,
    tail: f32,
}

impl Cohesion {
    pub fn new(h: f32) -> Self {
        Self {
            h,
            c: 32.0 / (PI * h.powi(9)),
            tail: h.powi(6) / 64.0,
        }
    }

    /// `C(r)` for `r ≥ 0`.
    #[inline]
    pub fn c(&self, r: f32) -> f32 {
        if r > self.h || r <= 0.0 {
            return 0.0;
        }
        let s = (self.h - r).powi(3) * r.powi(3);
        if 2.0 * r > self.h {
            self.c * s
        } else {
            self.c * (2.0 * s - self.tail)
        }
    }
}

/// Add the surface-tension acceleration to every particle's `a` (densities
/// and pair gradients of this step must be in place); returns the largest
/// `|a|²` afterwards. `volume` is the fluid particle volume V.
pub fn add(p: &mut Particles, lists: &NeighbourLists, gamma: f32, rho0: f32, volume: f32, h: f32, par: &Par) -> f32 {
    let m = rho0 * volume;
    let (core, extra) = p.split_mut();
    let [x, y, z, _, _, _, ax, ay, az, rho] = core;
    let (x, y, z, rho) = (&*x, &*y, &*z, &*rho);
    let mut extra = extra;
    let [nx, ny, nz] = ATTRS.map(|a| {
        extra[a as usize]
            .take()
            .expect("surface-tension normals allocated with the solver")
    });
    {
        let (onx, ony, onz) = (Out::new(nx), Out::new(ny), Out::new(nz));
        for_chunks(par, lists, |_, ch| {
            // SAFETY: chunks cover disjoint particle ranges.
            let (nx, ny, nz) = unsafe {
                (
                    onx.range(ch.begin..ch.end),
                    ony.range(ch.begin..ch.end),
                    onz.range(ch.begin..ch.end),
                )
            };
            for k in 0..ch.end - ch.begin {
                let (mut s0, mut s1, mut s2) = (0.0f32, 0.0f32, 0.0f32);
                for q in ch.fluid(k) {
                    let w = m / rho[ch.idx[q] as usize];
                    // the lists hold ∇W(x_i − x_j) = −∇W(x_j − x_i)
                    s0 -= w * ch.gx[q];
                    s1 -= w * ch.gy[q];
                    s2 -= w * ch.gz[q];
                }
                nx[k] = h * s0;
                ny[k] = h * s1;
                nz[k] = h * s2;
            }
        });
    }
    let (nx, ny, nz) = (&*nx, &*ny, &*nz);
    let kernel = Cohesion::new(h);
    let (oax, oay, oaz) = (Out::new(ax), Out::new(ay), Out::new(az));
    let mut amax = PerChunk::new(0.0f32);
    let oam = amax.out();
    for_chunks(par, lists, |ci, ch| {
        // SAFETY: chunks cover disjoint particle ranges.
        let (ax, ay, az) = unsafe {
            (
                oax.range(ch.begin..ch.end),
                oay.range(ch.begin..ch.end),
                oaz.range(ch.begin..ch.end),
            )
        };
        let mut am = 0.0f32;
        for k in 0..ch.end - ch.begin {
            let i = ch.begin + k;
            let (mut s0, mut s1, mut s2) = (0.0f32, 0.0f32, 0.0f32);
            for q in ch.fluid(k) {
                let j = ch.idx[q] as usize;
                let (dx, dy, dz) = (x[i] - x[j], y[i] - y[j], z[i] - z[j]);
                let r = (dx * dx + dy * dy + dz * dz).sqrt();
                let kij = 2.0 * rho0 / (rho[i] + rho[j]);
                let coh = if r > 0.0 { m * kernel.c(r) / r } else { 0.0 };
                s0 += kij * (coh * dx + (nx[i] - nx[j]));
                s1 += kij * (coh * dy + (ny[i] - ny[j]));
                s2 += kij * (coh * dz + (nz[i] - nz[j]));
            }
            ax[k] -= gamma * s0;
            ay[k] -= gamma * s1;
            az[k] -= gamma * s2;
            am = am.max(ax[k] * ax[k] + ay[k] * ay[k] + az[k] * az[k]);
        }
        put(&oam, ci, am);
    });
    amax.values(lists.chunks().len()).iter().copied().fold(0.0, f32::max)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cohesion_kernel_matches_akinci_2013() {
        let h = 0.04f32;
        let c = Cohesion::new(h);
        // continuous at h/2, zero at 0+ limit −h⁶/64 · 32/(π h⁹), zero at and beyond h
        let below = c.c(0.5 * h * (1.0 - 1e-4));
        let above = c.c(0.5 * h * (1.0 + 1e-4));
        assert!((below - above).abs() < 1e-3 * above.abs(), "{below} vs {above}");
        assert_eq!(c.c(h), 0.0);
        assert_eq!(c.c(2.0 * h), 0.0);
        assert!(c.c(0.1 * h) < 0.0, "repulsive at short range");
        assert!(c.c(0.75 * h) > 0.0, "attractive at long range");
        let peak = (h - 0.5 * h).powi(3) * (0.5 * h).powi(3) * 32.0 / (PI * h.powi(9));
        assert!((c.c(0.5 * h) - peak).abs() < 1e-4 * peak);
    }
}
