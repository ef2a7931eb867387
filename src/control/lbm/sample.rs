//! Step 3 of an update: which rows of the reached blocks hold liquid, and the
//! velocity, fill and density of those rows.
//!
//! The rows are read in memory order. The reached blocks are kept sorted by
//! block index, so the blocks of one *block line* (the blocks sharing
//! `(b_y, b_z)`) are consecutive; one work item takes one line and walks its
//! cells `z`, then `y`, then `x` across all its blocks. Each plane is then
//! read along lattice rows of up to the line's whole reached length and the
//! next `y` row follows one padded row further, a pattern the hardware
//! prefetcher follows. (Block by block, each 8-cell row of the 19 planes is
//! an isolated 32-byte read: the pass was latency-bound at about 0.5 µs per
//! row on the paper's T-junction, the share it had of the update.)
//!
//! Each row's liquid test and sample are one visit: the row's flags, then,
//! when it holds liquid, its moments ([`LbmSolver::row_moments8`]; a block
//! cut by the domain's far x face goes cell by cell through
//! [`LbmSolver::visit_row`] with the same values). Rows without liquid are
//! neither sampled nor read again this update.

use super::{LbmControl, SyncPtr, SLOT};
use crate::control::raster::{sample_at, BLOCK};
use crate::lbm::lattice::cell;
use crate::lbm::LbmSolver;
use crate::par::Par;

/// Group `active` (sorted by block index) into ranges that share a block
/// line (`b / nb_x`), written to `lines` as `[first, end)` of `active`.
pub(super) fn block_lines(active: &[u32], nb_x: usize, lines: &mut Vec<[u32; 2]>) {
    lines.clear();
    let mut first = 0usize;
    for k in 1..=active.len() {
        if k == active.len() || active[k] as usize / nb_x != active[first] as usize / nb_x {
            lines.push([first as u32, k as u32]);
            first = k;
        }
    }
}

impl LbmControl {
    /// Liquid rows of the reached blocks (`rows`), their samples, and the
    /// reached blocks that hold liquid (`wet`, in slot order).
    /// `swept`: from the moments of this step's sweep (`self.swept`), else
    /// from the populations.
    pub(super) fn sample(&mut self, lbm: &LbmSolver, par: &Par, swept: bool) {
        let (nb, size) = (self.nb, self.size);
        block_lines(&self.active, nb[0], &mut self.lines);
        self.rows.clear();
        self.rows.resize(self.active.len(), 0);
        let n = self.active.len() * SLOT;
        if self.sample.len() < n {
            self.sample.resize(n, 0.0);
        }
        let (active, lines) = (&self.active, &self.lines);
        let rows = SyncPtr(self.rows.as_mut_ptr());
        let sample = SyncPtr(self.sample.as_mut_ptr());
        let lat = lbm.lattice();
        let ahead = self.config.prefetch_rows;
        let (moments, slot_of) = (&self.swept, &self.slot);
        par.for_each(lines.len(), |li| {
            let [s0, s1] = lines[li].map(|s| s as usize);
            let line = active[s0] as usize / nb[0];
            let (oy, oz) = ((line % nb[1]) * BLOCK, (line / nb[1]) * BLOCK);
            let (ny, nz) = (BLOCK.min(size[1] - oy), BLOCK.min(size[2] - oz));
            let x_range = |s: usize| {
                let o0 = (active[s] as usize % nb[0]) * BLOCK;
                (o0, (o0 + BLOCK).min(size[0]))
            };
            // SAFETY: slots s0..s1 belong to this line alone (lines are disjoint ranges of
            // slots); `rows` has one entry per slot, `sample` SLOT floats per slot.
            let masks = unsafe { std::slice::from_raw_parts_mut(rows.get().add(s0), s1 - s0) };
            if swept {
                // SAFETY: as above.
                let slots = unsafe { std::slice::from_raw_parts_mut(sample.get().add(s0 * SLOT), (s1 - s0) * SLOT) };
                let first = |s: usize| active[s] as usize % nb[0] * BLOCK;
                let sl = SweptLine {
                    first_block: line * nb[0],
                    s0,
                    slot_of,
                    masks,
                    slots,
                };
                sample_swept_line(lbm, moments, sl, oy, oz, ny, nz, first);
                return;
            }
            for lz in 0..nz {
                for ly in 0..ny {
                    for (s, m) in (s0..s1).zip(masks.iter_mut()) {
                        let (x0, x1) = x_range(s);
                        let first = lat.dims.interior(x0, oy + ly, oz + lz);
                        let flags = &lat.flags[first..first + (x1 - x0)];
                        if flags.iter().fold(false, |a, &f| a | cell::is_liquid(cell::kind(f))) {
                            *m |= 1 << (ly + BLOCK * lz);
                        }
                    }
                }
            }
            let masks = &*masks;
            // The liquid rows of the line in memory order: (slot, y, z, row).
            let liquid = || {
                (0..nz).flat_map(move |lz| {
                    (0..ny).flat_map(move |ly| {
                        let r = ly + BLOCK * lz;
                        (s0..s1)
                            .filter(move |&s| masks[s - s0] >> r & 1 == 1)
                            .map(move |s| (s, oy + ly, oz + lz, r))
                    })
                })
            };
            let mut next = liquid();
            for (s, y, z, _) in next.by_ref().take(ahead) {
                lbm.prefetch_row8(x_range(s).0, y, z);
            }
            for (s, y, z, r) in liquid() {
                let (x0, x1) = x_range(s);
                // SAFETY: as above.
                let slot = unsafe { std::slice::from_raw_parts_mut(sample.get().add(s * SLOT), SLOT) };
                if let Some((sa, ya, za, _)) = next.next() {
                    lbm.prefetch_row8(x_range(sa).0, ya, za);
                }
                sample_row(lbm, x0, x1, y, z, r, slot);
            }
        });
        self.wet.clear();
        self.wet
            .extend((0..self.active.len() as u32).filter(|&s| self.rows[s as usize] != 0));
    }
}

/// The block line one work item of [`LbmControl::sample`] writes.
struct SweptLine<'a> {
    /// Index of the line's block at `b_x = 0`.
    first_block: usize,
    /// Slot of the line's first reached block.
    s0: usize,
    slot_of: &'a [u32],
    /// Liquid-row masks of the line's slots `s0..`.
    masks: &'a mut [u64],
    /// Samples of the line's slots `s0..`.
    slots: &'a mut [f32],
}

/// Samples and liquid rows of one block line from the moments the sweep of
/// this step wrote: per lattice row of the line, its swept runs
/// ([`LbmSolver::swept_runs`]) clipped to the reached blocks, of which the
/// cells the flags call liquid ([`LbmSolver::liquid_fill`]; a run can still
/// hold a cell the surface emptied). A row's other lanes hold `u = 0`,
/// `fill = 0`, `ρ = 1` (as [`LbmSolver::row_moments8`] gives for cells that
/// are not liquid); rows without liquid are not written. No population is read.
#[allow(clippy::too_many_arguments)]
fn sample_swept_line(
    lbm: &LbmSolver,
    m: &crate::lbm::SweptMoments,
    sl: SweptLine<'_>,
    oy: usize,
    oz: usize,
    ny: usize,
    nz: usize,
    first: impl Fn(usize) -> usize,
) {
    let SweptLine {
        first_block,
        s0,
        slot_of,
        masks,
        slots,
    } = sl;
    let mut fill = [0.0f32; BLOCK];
    for lz in 0..nz {
        for ly in 0..ny {
            let r = ly + BLOCK * lz;
            for run in lbm.swept_runs(m, oy + ly, oz + lz) {
                for bx in run.x0 / BLOCK..=(run.x1 - 1) / BLOCK {
                    let s = slot_of[first_block + bx];
                    if s == super::NONE {
                        continue; // a block no kernel reaches
                    }
                    let k = s as usize - s0;
                    let o = first(s as usize);
                    debug_assert_eq!(o, bx * BLOCK);
                    let slot = &mut slots[k * SLOT..][..SLOT];
                    let (a, b) = (run.x0.max(o), run.x1.min(o + BLOCK));
                    let liquid = lbm.liquid_fill(a, b, oy + ly, oz + lz, &mut fill);
                    if liquid == 0 {
                        continue;
                    }
                    if masks[k] >> r & 1 == 0 {
                        masks[k] |= 1 << r;
                        // this slot's row two ahead (the same block, most likely liquid too):
                        // its lines are cold after the sweeps since the last update
                        if r + 2 < BLOCK * BLOCK {
                            prefetch_row(&slot[sample_at(0, r + 2)..]);
                        }
                        for p in 0..4 {
                            slot[sample_at(p, r)..][..BLOCK].fill(0.0);
                        }
                        slot[sample_at(4, r)..][..BLOCK].fill(1.0);
                    }
                    // the overlap in one copy per plane, then the cells the surface emptied
                    // (not liquid by the flags; rare) back to u = 0 (their fill is 0, ρ 1)
                    let (n, i0) = (b - a, a - run.x0);
                    let at = |p: usize| sample_at(p, r) + a - o;
                    if n == BLOCK {
                        // the whole block row (most rows inside a run): fixed-size copies, no
                        // library calls
                        let row = |v: &[f32]| -> [f32; BLOCK] { v[i0..i0 + BLOCK].try_into().unwrap() };
                        for p in 0..3 {
                            slot[at(p)..][..BLOCK].copy_from_slice(&row(run.u[p]));
                        }
                        slot[at(3)..][..BLOCK].copy_from_slice(&fill);
                        let rho = row(run.rho);
                        let out: &mut [f32; BLOCK] = (&mut slot[at(4)..][..BLOCK]).try_into().unwrap();
                        for k in 0..BLOCK {
                            out[k] = if fill[k] > 0.0 { rho[k] } else { 1.0 };
                        }
                    } else {
                        for p in 0..3 {
                            slot[at(p)..][..n].copy_from_slice(&run.u[p][i0..i0 + n]);
                        }
                        slot[at(3)..][..n].copy_from_slice(&fill[..n]);
                        for (k, rho) in slot[at(4)..][..n].iter_mut().enumerate() {
                            *rho = if fill[k] > 0.0 { run.rho[i0 + k] } else { 1.0 };
                        }
                    }
                    let mut dry = !liquid & ((1u32 << n) - 1);
                    while dry != 0 {
                        let k = dry.trailing_zeros() as usize;
                        dry &= dry - 1;
                        for p in 0..3 {
                            slot[at(p) + k] = 0.0;
                        }
                    }
                }
            }
        }
    }
}

/// Ask for the lines of one block row's samples (160 B from `row`): a hint,
/// no effect on results.
#[inline(always)]
fn prefetch_row(row: &[f32]) {
    #[cfg(target_arch = "x86_64")]
    {
        use core::arch::x86_64::{_mm_prefetch, _MM_HINT_T0};
        let p = row.as_ptr() as *const i8;
        for off in [0, 64, 128, 159] {
            // SAFETY: a prefetch never faults; the addresses lie in the slice (a row is 160 B).
            unsafe { _mm_prefetch::<_MM_HINT_T0>(p.add(off.min(4 * row.len() - 1))) };
        }
    }
}

/// Write the samples `[u_x, u_y, u_z, fill, ρ]` of the cells `x0..x1` of
/// row `(y, z)` into block row `r` of `slot` ([`sample_at`]).
#[inline]
fn sample_row(lbm: &LbmSolver, x0: usize, x1: usize, y: usize, z: usize, r: usize, slot: &mut [f32]) {
    if x1 - x0 == BLOCK {
        let mut m = [[0.0f32; BLOCK]; 5];
        lbm.row_moments8(x0, y, z, &mut m);
        for (p, lanes) in m.iter().enumerate() {
            slot[sample_at(p, r)..][..BLOCK].copy_from_slice(lanes);
        }
        return;
    }
    for l in 0..BLOCK {
        for p in 0..4 {
            slot[sample_at(p, r) + l] = 0.0;
        }
        slot[sample_at(4, r) + l] = 1.0;
    }
    lbm.visit_row(x0, x1, y, z, |x, _kind, rho, u, fill| {
        let at = |p: usize| sample_at(p, r) + x - x0;
        slot[at(0)] = u[0];
        slot[at(1)] = u[1];
        slot[at(2)] = u[2];
        slot[at(3)] = fill;
        if fill > 0.0 {
            slot[at(4)] = rho;
        }
    });
}

#[cfg(test)]
mod tests {
    use super::block_lines;

    #[test]
    fn lines_group_blocks_sharing_y_and_z() {
        let mut lines = Vec::new();
        block_lines(&[0, 1, 3, 4, 5, 9, 12], 4, &mut lines);
        assert_eq!(lines, vec![[0, 3], [3, 5], [5, 6], [6, 7]]);
        block_lines(&[], 4, &mut lines);
        assert!(lines.is_empty());
    }
}
