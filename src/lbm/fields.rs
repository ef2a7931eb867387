//! The bulk field export of frames, spread over threads: density, velocity, flags and fill of
//! every interior cell, as [`LbmSolver::write_fields`] writes them, by z-slabs on the caller's
//! [`Par`]. Frames written this way store straight into the dump's mapped planes, so the pass
//! that computes the fields is also the one that touches the new pages, on every thread.

use super::solver::LbmSolver;
use crate::par::Par;

/// One z-slab of the output fields.
struct Slab<'a> {
    z0: usize,
    rho: &'a mut [f32],
    u: [&'a mut [f32]; 3],
    flags: &'a mut [u8],
    fill: Option<&'a mut [f32]>,
}

impl LbmSolver {
    /// [`write_fields`](Self::write_fields) on `par`'s threads, by z-slabs. Every buffer holds
    /// one value per interior cell (x fastest); the values are the same bit for bit.
    ///
    /// # Panics
    /// When a buffer does not hold one value per interior cell.
    pub fn write_fields_par(
        &self,
        rho: &mut [f32],
        u: [&mut [f32]; 3],
        flags: &mut [u8],
        fill: Option<&mut [f32]>,
        par: &Par,
    ) {
        let d = self.dims();
        let n = d.cells();
        assert!(
            rho.len() == n
                && u.iter().all(|c| c.len() == n)
                && flags.len() == n
                && fill.as_ref().is_none_or(|f| f.len() == n),
            "field buffers of {n} cells"
        );
        // a few slabs per thread, so uneven slabs (liquid here, gas there) still balance
        let layers = d.nz.div_ceil(4 * par.thread_count()).max(1);
        let per = layers * d.nx * d.ny;
        let [ux, uy, uz] = u;
        let mut fill_chunks = fill.map(|f| f.chunks_mut(per));
        let mut slabs: Vec<Slab> = rho
            .chunks_mut(per)
            .zip(ux.chunks_mut(per))
            .zip(uy.chunks_mut(per))
            .zip(uz.chunks_mut(per))
            .zip(flags.chunks_mut(per))
            .enumerate()
            .map(|(k, ((((rho, ux), uy), uz), flags))| Slab {
                z0: k * layers,
                rho,
                u: [ux, uy, uz],
                flags,
                fill: fill_chunks.as_mut().and_then(|c| c.next()),
            })
            .collect();
        par.for_each_chunk_mut(&mut slabs, 1, |_, s| {
            let s = &mut s[0];
            let nz = s.rho.len() / (d.nx * d.ny);
            for z in s.z0..s.z0 + nz {
                for y in 0..d.ny {
                    let out = (y + d.ny * (z - s.z0)) * d.nx;
                    let [ux, uy, uz] = &mut s.u;
                    self.visit_row(0, d.nx, y, z, |x, kind, r, v, phi| {
                        let o = out + x;
                        s.flags[o] = kind;
                        if let Some(fl) = s.fill.as_deref_mut() {
                            fl[o] = phi;
                        }
                        s.rho[o] = r;
                        ux[o] = v[0];
                        uy[o] = v[1];
                        uz[o] = v[2];
                    });
                }
            }
        });
    }
}
