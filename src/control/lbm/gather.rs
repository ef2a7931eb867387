//! Step 4 of an update: coverage `α_i` (eq. 4) and filtered velocity `ṽ_i`
//! (§3.3) of each control particle, gathered block by block.
//!
//! The work items are the reached blocks that hold liquid (`wet`): each takes
//! the particles binned to its block and sums, per particle, the kernel
//! weights of the block's liquid rows ([`gather_block`], in explicit AVX2
//! vectors where the machine has them: [`gather_block_v3`]) into that particle's
//! entry of the bins (`partial[j]` for bin entry `j`, so items never share an
//! output). The particles' totals are then the entries added up in block
//! order, one sequential pass over a few thousand entries: the result does
//! not depend on the thread count. Blocks without liquid are never visited
//! (their fill is zero, so they add nothing).
//!
//! Inside a block a particle visits only the liquid rows its kernel ball
//! reaches ([`reach_mask`], from [`crate::control::raster::reach_rows`]);
//! every skipped row has kernel weight zero in all its cells. Those rows are
//! kept per bin entry (`Bins::reach`) for the scatter.
//!
//! With nodes (`node_spacing` > 1, [`crate::control::raster::nodes`]) a
//! block's fluid is first restricted to its nodes, and a particle visits the
//! node vectors its kernel reaches that weigh liquid rows (kept per bin entry
//! the same way).

use super::{avx2, is_empty, LbmControl, SyncPtr, SLOT};
use crate::control::raster::nodes::{gather_nodes, gather_nodes_v3, relative, NodeFluid, NODE_LANES};
use crate::control::raster::{gather_block, gather_block_v3, reach_mask, BLOCK};
use crate::par::Par;

impl LbmControl {
    pub(super) fn gather(&mut self, par: &Par) {
        let mut covered = 0usize;
        let mut coverage = 0.0f64;
        let mut counted = 0usize;
        for (set, bins) in self.sets.iter_mut().zip(&mut self.bins) {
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
            // like `partial`: the entries of wet blocks are written below and only those read
            if bins.reach.len() < bins.items.len() {
                bins.reach.resize(bins.items.len(), 0);
            }
            let reach_out = SyncPtr(bins.reach.as_mut_ptr());
            let bins = &*bins;
            let (k, sample, rows, active, wet) = (*set.kernel(), &self.sample, &self.rows, &self.active, &self.wet);
            let (nb, reject, nodes) = (self.nb, self.config.early_reject, self.nodes.as_deref());
            let (x, y, z) = (&set.x, &set.y, &set.z);
            par.for_each(wet.len(), |w| {
                avx2(
                    #[inline(always)]
                    move |simd| {
                        let s_idx = wet[w] as usize;
                        let b = active[s_idx] as usize;
                        let mask = rows[s_idx];
                        let s = &sample[s_idx * SLOT..][..SLOT];
                        let o = [b % nb[0], (b / nb[0]) % nb[1], b / (nb[0] * nb[1])].map(|c| c * BLOCK);
                        let entries = bins.start[b] as usize..bins.start[b + 1] as usize;
                        if let Some(nodes) = nodes {
                            // the block's fluid on its nodes, then each particle over the nodes
                            let mut q: NodeFluid = [[0.0; NODE_LANES]; 4];
                            nodes.restrict(s, mask, &mut q);
                            let need = nodes.needed(mask);
                            for j in entries {
                                let i = bins.items[j] as usize;
                                let rel = relative([x[i], y[i], z[i]], o);
                                let vectors = need & if reject { nodes.reach(&k, rel) } else { u64::MAX };
                                let sums = match simd {
                                    Some(v3) => gather_nodes_v3(v3, nodes, &k, rel, vectors, &q),
                                    None => gather_nodes(nodes, &k, rel, vectors, &q),
                                };
                                // SAFETY: as below.
                                unsafe {
                                    *out.get().add(j) = sums;
                                    *reach_out.get().add(j) = vectors;
                                }
                            }
                            return;
                        }
                        for j in entries {
                            let i = bins.items[j] as usize;
                            debug_assert!(!is_empty(&bins.boxes[i]));
                            let p = [x[i], y[i], z[i]];
                            let reach = if reject { reach_mask(&k, p, o) } else { u64::MAX };
                            let rows = reach & mask;
                            let sums = match simd {
                                Some(v3) => gather_block_v3(v3, &k, p, o, rows, s),
                                None => gather_block(&k, p, o, rows, s),
                            };
                            // SAFETY: bin entry j belongs to block b, and each block is one work item.
                            unsafe {
                                *out.get().add(j) = sums;
                                *reach_out.get().add(j) = rows;
                            }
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
