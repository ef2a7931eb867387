//! Step 4 of an update: coverage `α_i` (eq. 4) and filtered velocity `ṽ_i`
//! (§3.3) of each control particle, gathered block by block.
//!
//! The work items are the reached blocks that hold liquid (`wet`): each takes
//! the particles binned to its block and sums, per particle, the kernel
//! weights of the block's liquid rows ([`gather_row`]) into that particle's
//! entry of the bins (`partial[j]` for bin entry `j`, so items never share an
//! output). The particles' totals are then the entries added up in block
//! order, one sequential pass over a few thousand entries: the result does
//! not depend on the thread count. Blocks without liquid are never visited
//! (their fill is zero, so they add nothing).
//!
//! Inside a block a particle visits only the liquid rows its kernel ball
//! reaches ([`reach_rows`]); every skipped row has kernel weight zero in all
//! its cells.

use super::{avx2, is_empty, LbmControl, SyncPtr, SLOT};
use crate::control::raster::{gather_row, reach_rows, RowParticle, RowSample, BLOCK, BLOCK_CELLS};
use crate::par::Par;

impl LbmControl {
    pub(super) fn gather(&mut self, par: &Par) {
        let mut covered = 0usize;
        let mut coverage = 0.0f64;
        let mut counted = 0usize;
        for (set, bins) in self.sets.iter_mut().zip(&self.bins) {
            if !bins.active {
                continue;
            }
            let n = set.len();
            // Entries of wet blocks are all written below and only those are read:
            // grown, never cleared.
            if self.partial.len() < bins.items.len() {
                self.partial.resize(bins.items.len(), [0.0; 4]);
            }
            let out = SyncPtr(self.partial.as_mut_ptr());
            let (k, sample, rows, active, wet) = (*set.kernel(), &self.sample, &self.rows, &self.active, &self.wet);
            let (nb, reject) = (self.nb, self.config.early_reject);
            let (x, y, z) = (&set.x, &set.y, &set.z);
            par.for_each(wet.len(), |w| {
                avx2(
                    #[inline(always)]
                    move || {
                        let s_idx = wet[w] as usize;
                        let b = active[s_idx] as usize;
                        let mask = rows[s_idx];
                        let s = &sample[s_idx * SLOT..][..SLOT];
                        let o = [b % nb[0], (b / nb[0]) % nb[1], b / (nb[0] * nb[1])].map(|c| c * BLOCK);
                        for j in bins.start[b] as usize..bins.start[b + 1] as usize {
                            let i = bins.items[j] as usize;
                            debug_assert!(!is_empty(&bins.boxes[i]));
                            let p = [x[i], y[i], z[i]];
                            let mut acc = [[0.0f32; BLOCK]; 4];
                            // inlined, so the row kernel is compiled with the caller's AVX2
                            let mut row = super::inlined(
                                #[inline(always)]
                                |r: usize, rp: RowParticle| {
                                    if mask >> r & 1 == 0 {
                                        return; // no liquid in the row
                                    }
                                    let lane = |pl: usize| -> &[f32; BLOCK] {
                                        s[pl * BLOCK_CELLS + BLOCK * r..][..BLOCK].try_into().unwrap()
                                    };
                                    let rs = RowSample {
                                        u: [lane(0), lane(1), lane(2)],
                                        fill: lane(3),
                                    };
                                    gather_row(&k, rp, &rs, &mut acc);
                                },
                            );
                            if reject {
                                reach_rows(
                                    &k,
                                    p,
                                    o,
                                    #[inline(always)]
                                    |r, rp, _, _| row(r, rp),
                                );
                            } else {
                                for r in 0..BLOCK * BLOCK {
                                    let dy = (o[1] + r % BLOCK) as f32 + 0.5 - p[1];
                                    let dz = (o[2] + r / BLOCK) as f32 + 0.5 - p[2];
                                    row(
                                        r,
                                        RowParticle {
                                            x0: p[0] - (o[0] as f32 + 0.5),
                                            dyz2: dy * dy + dz * dz,
                                        },
                                    );
                                }
                            }
                            // SAFETY: bin entry j belongs to block b, and each block is one work item.
                            unsafe { *out.get().add(j) = [0, 1, 2, 3].map(|c| acc[c].iter().sum()) };
                        }
                    },
                )
            });
            self.gathered.clear();
            self.gathered.resize(n, [0.0; 4]);
            for &s_idx in wet {
                let b = active[s_idx as usize] as usize;
                for j in bins.start[b] as usize..bins.start[b + 1] as usize {
                    let (g, p) = (&mut self.gathered[bins.items[j] as usize], self.partial[j]);
                    for c in 0..4 {
                        g[c] += p[c];
                    }
                }
            }
            for (i, g) in self.gathered.iter().enumerate() {
                set.alpha[i] = 1.0 - g[0].min(1.0);
                if g[0] > 0.0 {
                    set.tx[i] = g[1] / g[0];
                    set.ty[i] = g[2] / g[0];
                    set.tz[i] = g[3] / g[0];
                } else {
                    // No fluid within h: ṽ_i = v_i, so the particle asks for no velocity change.
                    set.tx[i] = set.vx[i];
                    set.ty[i] = set.vy[i];
                    set.tz[i] = set.vz[i];
                }
                covered += usize::from(set.alpha[i] < 0.1);
                coverage += 1.0 - set.alpha[i] as f64;
            }
            counted += n;
        }
        let share = |x: f64| if counted > 0 { x / counted as f64 } else { 0.0 };
        self.stats.covered_share = share(covered as f64);
        self.stats.mean_coverage = share(coverage);
    }
}
