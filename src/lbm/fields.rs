//! The bulk field export of frames, spread over threads: density, velocity, flags and fill of
//! every interior cell, as [`LbmSolver::write_fields`] writes them, by z-slabs on the caller's
//! [`Par`]. Frames written this way store straight into the dump's mapped planes, so the pass
//! that computes the fields is also the one that touches the new pages, on every thread.
//! [`LbmSolver::open_box`] bounds the cells that are not walls: frames store only that box
//! (the dump's field window), since walls never change during a run.

use super::lattice::cell;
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

/// A box of interior cells: first cell and size per axis.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct CellBox {
    pub origin: [usize; 3],
    pub size: [usize; 3],
}

impl CellBox {
    /// Cells in the box.
    pub fn cells(&self) -> usize {
        self.size.iter().product()
    }
}

impl LbmSolver {
    /// The smallest box of interior cells holding every cell that is not a wall (solid or
    /// moving): walls never change during a run, so frames need only this box (the field
    /// window of a dump). The whole interior when every cell is a wall.
    pub fn open_box(&self) -> CellBox {
        let d = self.dims();
        let lat = self.lattice();
        let mut lo = [usize::MAX; 3];
        let mut hi = [0usize; 3];
        for z in 0..d.nz {
            for y in 0..d.ny {
                let first = d.interior(0, y, z);
                let row = (0..d.nx).filter(|&x| {
                    let k = cell::kind(lat.kind(first + x));
                    k != cell::SOLID && k != cell::MOVING_WALL
                });
                let mut row = row.peekable();
                let Some(&x0) = row.peek() else { continue };
                let x1 = row.last().unwrap_or(x0);
                lo = [lo[0].min(x0), lo[1].min(y), lo[2].min(z)];
                hi = [hi[0].max(x1), hi[1].max(y), hi[2].max(z)];
            }
        }
        if lo[0] == usize::MAX {
            return CellBox {
                origin: [0; 3],
                size: d.size(),
            };
        }
        CellBox {
            origin: lo,
            size: std::array::from_fn(|a| hi[a] + 1 - lo[a]),
        }
    }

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
        let whole = CellBox {
            origin: [0; 3],
            size: self.dims().size(),
        };
        self.write_box_par(whole, rho, u, flags, fill, par);
    }

    /// [`write_fields_par`](Self::write_fields_par) over the cells of `b` only: every buffer
    /// holds one value per cell of the box (x fastest, element `x + sx (y + sy z)` for cell
    /// `origin + (x, y, z)`).
    ///
    /// # Panics
    /// When a buffer does not hold one value per cell of `b`, or `b` leaves the interior.
    pub fn write_box_par(
        &self,
        b: CellBox,
        rho: &mut [f32],
        u: [&mut [f32]; 3],
        flags: &mut [u8],
        fill: Option<&mut [f32]>,
        par: &Par,
    ) {
        let d = self.dims();
        let full = d.size();
        assert!(
            (0..3).all(|a| b.origin[a] + b.size[a] <= full[a]),
            "box {b:?} inside the interior {full:?}"
        );
        let n = b.cells();
        assert!(
            rho.len() == n
                && u.iter().all(|c| c.len() == n)
                && flags.len() == n
                && fill.as_ref().is_none_or(|f| f.len() == n),
            "field buffers of {n} cells"
        );
        if n == 0 {
            return;
        }
        let [sx, sy, sz] = b.size;
        let [ox, oy, oz] = b.origin;
        // a few slabs per thread, so uneven slabs (liquid here, gas there) still balance
        let layers = sz.div_ceil(4 * par.thread_count()).max(1);
        let per = layers * sx * sy;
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
            let nz = s.rho.len() / (sx * sy);
            for z in s.z0..s.z0 + nz {
                for y in 0..sy {
                    let out = (y + sy * (z - s.z0)) * sx;
                    let [ux, uy, uz] = &mut s.u;
                    self.visit_row(ox, ox + sx, oy + y, oz + z, |x, kind, r, v, phi| {
                        let o = out + x - ox;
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
