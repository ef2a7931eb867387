//! Step 5 of an update: per reached block, the element sums of
//! [`crate::control::forces`] from the particles binned to it, and the cell
//! forces `ρ Δv / N + g` (eqs. 6, 7, 9) of its liquid cells.
//!
//! Work items are the blocks that hold liquid, and the blocks without liquid
//! that held forces (they get gravity back); a reached block with neither has
//! nothing to write. Inside a block only liquid rows are accumulated, read
//! out and cleared. A row's sums come from the particles whose kernel
//! reaches it (the gather's row masks, `Bins::reach`), with the row's
//! accumulators held in registers over the particles
//! ([`scatter_row_sums_v3`]; portable twin [`scatter_row_sums`]); the
//! particles are added in bin order, so every cell's sums are the same
//! whichever body runs. With nodes ([`crate::control::raster::nodes`]) the
//! sums are taken at the node vectors the liquid rows need, from the
//! particles whose node-vector mask holds them, and interpolated to the rows.
//! Liquid rows where no set has χ > 0 in any lane keep gravity alone and skip
//! the read-out (their change would be zero).

// Negated comparisons (`!(chi > 0.0)`) reject NaN on purpose.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

use super::{avx2, LbmControl, SyncPtr, SLOT};
use crate::control::forces::SetForce;
use crate::control::raster::cells::{add_set_change, exerts, RowCells, EMPTY_ROW};
use crate::control::raster::nodes::{
    scatter_node_sums, scatter_node_sums_v3, scatter_node_sums_v4, NodeSums, NODE_LANES,
};
use crate::control::raster::{sample_at, scatter_row_sums, scatter_row_sums_v3, Emitter, ScatterAcc, Source, BLOCK};
use crate::lbm::LbmSolver;
use crate::par::Par;
use pulp::x86::V3;
use pulp::{cast, f32x8};

/// Per-thread scratch of the scatter: the rows' collected changes and the
/// element sums of one set. Only the liquid rows of a block are cleared and
/// read, so the 45 kB are not zeroed per block (which took about a quarter of
/// the scatter on the paper's T-junction).
struct Scratch {
    cells: [RowCells; BLOCK * BLOCK],
    acc: [ScatterAcc; BLOCK * BLOCK],
    /// Node sums of one set (raster on nodes).
    nodes: NodeSums,
}

thread_local! {
    static SCRATCH: std::cell::UnsafeCell<Box<Scratch>> = std::cell::UnsafeCell::new(Box::new(Scratch {
        cells: [EMPTY_ROW; BLOCK * BLOCK],
        acc: [[[0.0; BLOCK]; 10]; BLOCK * BLOCK],
        nodes: [[0.0; NODE_LANES]; 10],
    }));
}

impl LbmControl {
    pub(super) fn scatter(&mut self, lbm: &mut LbmSolver, par: &Par) {
        let d = lbm.dims();
        let Some(field) = lbm.force_field_mut() else {
            return;
        };
        let fp = field.map(|f| SyncPtr(f.as_mut_ptr()));
        let g = self.gravity;
        // gravity alone into the rows `rows` of the block at `o`
        let write_gravity = |o: [usize; 3], size: [usize; 3], rows: u64| {
            for z in o[2]..(o[2] + BLOCK).min(size[2]) {
                for y in o[1]..(o[1] + BLOCK).min(size[1]) {
                    if rows >> ((y - o[1]) + BLOCK * (z - o[2])) & 1 == 0 {
                        continue;
                    }
                    for x in o[0]..(o[0] + BLOCK).min(size[0]) {
                        let idx = d.interior(x, y, z);
                        for a in 0..3 {
                            // SAFETY: idx is an interior cell of the padded planes; each block is
                            // written by one work item only.
                            unsafe { *fp[a].get().add(idx) = g[a] };
                        }
                    }
                }
            }
        };
        // Blocks reached last time but not now: back to gravity alone.
        for &b in &self.was_active {
            let held = self.held[b as usize];
            if self.slot[b as usize] != super::NONE || held == 0 {
                continue;
            }
            self.held[b as usize] = 0;
            write_gravity(self.block_coords(b as usize).map(|c| c * BLOCK), self.size, held);
        }
        // Reached blocks with liquid or with forces to take back.
        self.work.clear();
        for (s, &b) in self.active.iter().enumerate() {
            if self.rows[s] != 0 || self.held[b as usize] != 0 {
                self.work.push(s as u32);
            }
        }
        self.per_block.clear();
        self.per_block.resize(self.work.len(), [0.0; 2]);
        let pb = SyncPtr(self.per_block.as_mut_ptr());
        // what each particle emits, once per update (`Source`)
        self.sources.resize_with(self.sets.len(), Vec::new);
        for ((set, bins), out) in self.sets.iter().zip(&self.bins).zip(&mut self.sources) {
            out.clear();
            if !bins.active {
                continue;
            }
            let attract = set.params.w_a * set.strength() != 0.0;
            out.extend((0..set.len()).map(|i| {
                let e = Emitter {
                    weight: set.volume() * set.influence[i],
                    v: [set.vx[i], set.vy[i], set.vz[i]],
                    t: [set.tx[i], set.ty[i], set.tz[i]],
                    alpha: set.alpha[i],
                    dy: 0.0,
                    dz: 0.0,
                };
                Source {
                    p: [set.x[i], set.y[i], set.z[i]],
                    attract: attract && e.alpha > 0.0,
                    e,
                }
            }));
        }
        // AVX-512 node sums where the machine has them (the same bits as the 8-lane bodies)
        let wide = pulp::x86::V4::try_new();
        let this = &*self;
        let span = this.config.interval as f32;
        let per_step = 1.0 / span;
        par.for_each(this.work.len(), |w| {
            avx2(
                #[inline(always)]
                move |simd| {
                    let s_idx = this.work[w] as usize;
                    let b = this.active[s_idx] as usize;
                    let o = this.block_coords(b).map(|c| c * BLOCK);
                    let (mask, held) = (this.rows[s_idx], this.held[b]);
                    if mask == 0 {
                        // No liquid any more: gravity alone.
                        write_gravity(o, this.size, held);
                        return;
                    }
                    let sample = &this.sample[s_idx * SLOT..][..SLOT];
                    let liquid_rows = || (0..BLOCK * BLOCK).filter(move |r| mask >> r & 1 == 1);
                    // SAFETY: the scratch of this thread, used by this work item alone: nothing
                    // below enters the pool, so no other item runs on this thread meanwhile.
                    // (A closure through `LocalKey::with` would be compiled without the AVX2 around it.)
                    let Scratch {
                        cells,
                        acc,
                        nodes: node_sums,
                    } = unsafe { &mut **SCRATCH.with(|c| c.get()) };
                    let nodes = this.nodes.as_deref();
                    let need = nodes.map_or(0, |n| n.needed(mask));
                    let base = o.map(|c| c as f32 + 0.5);
                    // Rows no kernel reaches (χ ≤ 0 in every lane for every set) keep
                    // gravity alone: their change would be zero, so they skip the read-out
                    // (the same forces bit for bit).
                    let mut touched = 0u64;
                    let lane = |p: usize, r: usize| -> &[f32; BLOCK] {
                        sample[sample_at(p, r)..][..BLOCK].try_into().unwrap()
                    };
                    for (set_index, (set, bins)) in this.sets.iter().zip(&this.bins).enumerate() {
                        if !bins.active {
                            continue;
                        }
                        let entries = bins.start[b] as usize..bins.start[b + 1] as usize;
                        let list = &bins.items[entries.clone()];
                        if list.is_empty() {
                            continue;
                        }
                        let k = *set.kernel();
                        let force = SetForce {
                            w_a: set.params.w_a * set.strength(),
                            w_v: set.params.w_v * set.strength(),
                        };
                        let (sources, reach) = (&this.sources[set_index], &bins.reach[entries]);
                        let mode = this.config.mode;
                        let attraction = exerts(force, mode).1;
                        if let Some(nodes) = nodes {
                            // the sums at the nodes (sixteen at a time on AVX-512), interpolated
                            // to the liquid rows
                            if let Some(v4) = wide {
                                for pair in 0..nodes.vectors().div_ceil(2) {
                                    let sums = match need >> (2 * pair) & 3 {
                                        0 => [[0.0; 2 * BLOCK]; 10],
                                        _ => v4.vectorize(
                                            #[inline(always)]
                                            || scatter_node_sums_v4(v4, nodes, &k, base, pair, list, reach, sources),
                                        ),
                                    };
                                    for (plane, lanes) in node_sums.iter_mut().zip(&sums) {
                                        plane[2 * pair * BLOCK..][..2 * BLOCK].copy_from_slice(lanes);
                                    }
                                }
                            } else {
                                for v in 0..nodes.vectors() {
                                    let sums = match (need >> v & 1 == 1, simd) {
                                        (false, _) => [[0.0; BLOCK]; 10],
                                        (true, Some(v3)) => {
                                            scatter_node_sums_v3(v3, nodes, &k, base, v, list, reach, sources)
                                        }
                                        (true, None) => scatter_node_sums(nodes, &k, base, v, list, reach, sources),
                                    };
                                    for (plane, lanes) in node_sums.iter_mut().zip(&sums) {
                                        plane[v * BLOCK..][..BLOCK].copy_from_slice(lanes);
                                    }
                                }
                            }
                            nodes.interpolate(node_sums, mask, if attraction { 10 } else { 7 }, acc);
                        } else {
                            for r in liquid_rows() {
                                acc[r] = match simd {
                                    Some(v3) => scatter_row_sums_v3(v3, &k, o, r, list, reach, sources),
                                    None => scatter_row_sums(&k, o, r, list, reach, sources),
                                };
                            }
                        }
                        // eqs. 6, 7, 9 a row at a time
                        let speed = this.config.attraction_speed;
                        for r in liquid_rows() {
                            let (a, fill) = (&acc[r], lane(3, r));
                            if !a[0].iter().any(|&chi| chi > 0.0) {
                                continue;
                            }
                            if touched >> r & 1 == 0 {
                                touched |= 1 << r;
                                cells[r] = EMPTY_ROW;
                            }
                            let v_e = [lane(0, r), lane(1, r), lane(2, r)];
                            add_set_change(simd, &mut cells[r], a, v_e, fill, mode, force, span, speed);
                        }
                    }
                    let mut energy = [0.0f64; BLOCK];
                    let mut controlled = [0.0f64; BLOCK];
                    for lz in 0..BLOCK.min(this.size[2] - o[2]) {
                        for ly in 0..BLOCK.min(this.size[1] - o[1]) {
                            let r = ly + BLOCK * lz;
                            let liquid = mask >> r & 1 == 1;
                            if !liquid && held >> r & 1 == 0 {
                                continue; // a row without liquid that holds gravity already
                            }
                            // the row's cells are consecutive in the planes
                            let (idx0, nl) = (d.interior(o[0], o[1] + ly, o[2] + lz), BLOCK.min(this.size[0] - o[0]));
                            let mut f = g.map(|x| [x; BLOCK]);
                            if touched >> r & 1 == 1 {
                                let cell = &cells[r];
                                let (rho, fill) = (lane(4, r), lane(3, r));
                                let u = [lane(0, r), lane(1, r), lane(2, r)];
                                let e2 =
                                    row_force(simd, cell, rho, u, g, per_step, this.config.fades_gravity(), &mut f);
                                if this.config.measure {
                                    // per lane (a chain of f64 adds per cell was a tenth of the scatter)
                                    for l in 0..nl {
                                        let on = cell.chi_all[l] > 0.0 && fill[l] > 0.0;
                                        energy[l] += if on { 0.5 * (fill[l] * e2[l]) as f64 } else { 0.0 };
                                        controlled[l] += if on { 1.0 } else { 0.0 };
                                    }
                                }
                            }
                            for (a, fa) in f.iter().enumerate() {
                                // SAFETY: idx0..idx0 + nl are interior cells of this block's row;
                                // each block's cells are written by this block's item only.
                                let out = unsafe { std::slice::from_raw_parts_mut(fp[a].get().add(idx0), nl) };
                                match <&mut [f32; BLOCK]>::try_from(&mut *out) {
                                    // a whole row (all but the blocks cut by the far x face): a
                                    // fixed-size store rather than a library call
                                    Ok(row) => *row = *fa,
                                    Err(_) => out.copy_from_slice(&fa[..nl]),
                                }
                            }
                        }
                    }
                    // SAFETY: one writer per work item.
                    unsafe { *pb.get().add(w) = [energy.iter().sum(), controlled.iter().sum()] };
                },
            )
        });
        // The rows that hold forces after this update are the liquid ones.
        for &s in &self.work {
            self.held[self.active[s as usize] as usize] = self.rows[s as usize];
        }
        let (e, c) = self.per_block.iter().fold((0.0, 0.0), |(e, c), v| (e + v[0], c + v[1]));
        let n = self.stats.updates as f64;
        self.stats.high_pass_energy = e;
        self.stats.high_pass_energy_mean = (self.stats.high_pass_energy_mean * n + e) / (n + 1.0);
        self.stats.controlled_elements = c as usize;
    }
}

/// A liquid row's cell forces into `f`: `Combined::total` (a convex blend
/// of the sets' changes), then `ρ Δv / N + g` (gravity faded where asked);
/// returns the squared high-pass velocity `|v(e) − ṽ_f(e)|²` per lane. The
/// vector body performs the portable loop's operations in its order.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn row_force(
    simd: Option<V3>,
    cell: &RowCells,
    rho: &[f32; BLOCK],
    u: [&[f32; BLOCK]; 3],
    g: [f32; 3],
    per_step: f32,
    fade: bool,
    f: &mut [[f32; BLOCK]; 3],
) -> [f32; BLOCK] {
    if let Some(simd) = simd {
        let v = |x: &[f32; BLOCK]| -> f32x8 { cast(*x) };
        let s = |c: f32| simd.splat_f32x8(c);
        let (zero, one) = (s(0.0), s(1.0));
        let k = v(&cell.k);
        let sc = simd.select_f32x8(simd.cmp_gt_f32x8(k, one), simd.div_f32x8(one, k), one);
        let keep = if fade {
            simd.sub_f32x8(one, simd.min_f32x8(v(&cell.chi_att), one))
        } else {
            one
        };
        for a in 0..3 {
            let total = simd.add_f32x8(simd.mul_f32x8(v(&cell.dv[a]), sc), v(&cell.da[a]));
            let push = simd.mul_f32x8(simd.mul_f32x8(v(rho), total), s(per_step));
            f[a] = cast(simd.add_f32x8(push, simd.mul_f32x8(s(g[a]), keep)));
        }
        let chi_all = v(&cell.chi_all);
        let chi = simd.select_f32x8(simd.cmp_gt_f32x8(chi_all, zero), chi_all, one);
        let mut e2 = zero;
        for q in 0..3 {
            let hp = simd.sub_f32x8(v(u[q]), simd.div_f32x8(v(&cell.t_all[q]), chi));
            e2 = simd.add_f32x8(e2, simd.mul_f32x8(hp, hp));
        }
        return cast(e2);
    }
    let mut e2 = [0.0f32; BLOCK];
    for l in 0..BLOCK {
        let k = cell.k[l];
        let sc = if k > 1.0 { 1.0 / k } else { 1.0 };
        let keep = if fade { 1.0 - cell.chi_att[l].min(1.0) } else { 1.0 };
        for a in 0..3 {
            let total = cell.dv[a][l] * sc + cell.da[a][l];
            f[a][l] = rho[l] * total * per_step + g[a] * keep;
        }
        let chi = if cell.chi_all[l] > 0.0 { cell.chi_all[l] } else { 1.0 };
        for q in 0..3 {
            let hp = u[q][l] - cell.t_all[q][l] / chi;
            e2[l] += hp * hp;
        }
    }
    e2
}

#[cfg(test)]
mod tests {
    use super::*;

    use crate::control::raster::cells::add_change;
    use crate::test_rng::Rng;

    fn bits(x: &[[f32; BLOCK]]) -> Vec<u32> {
        x.iter().flatten().map(|v| v.to_bits()).collect()
    }

    /// The vector bodies of the row read-out give the portable loops' bits,
    /// with and without gravity fading, on lanes with χ ≤ 0, fill 0 and k > 1.
    #[test]
    fn vector_row_read_out_equals_the_portable_loops() {
        let Some(simd) = V3::try_new() else {
            return;
        };
        let mut r = Rng(21);
        for case in 0..2000 {
            let mut cell = RowCells {
                dv: [0; 3].map(|_| r.lanes(-0.01, 0.01)),
                da: [0; 3].map(|_| r.lanes(-0.01, 0.01)),
                k: r.lanes(0.0, 2.0),
                chi_all: r.lanes(-0.5, 2.0),
                chi_att: r.lanes(0.0, 1.5),
                t_all: [0; 3].map(|_| r.lanes(-0.1, 0.1)),
            };
            let a: ScatterAcc = std::array::from_fn(|c| r.lanes(if c == 0 { -0.3 } else { -0.1 }, 1.0));
            let ch: [[f32; BLOCK]; 4] = std::array::from_fn(|_| r.lanes(-0.01, 0.01));
            let mut fill = r.lanes(0.0, 1.0);
            fill[case % BLOCK] = 0.0;
            let mut other = cell;
            let da: [[f32; BLOCK]; 3] = std::array::from_fn(|_| r.lanes(-0.01, 0.01));
            add_change(Some(simd), &mut cell, &a, &ch, &da, &fill, case % 3 == 0);
            add_change(None, &mut other, &a, &ch, &da, &fill, case % 3 == 0);
            assert_eq!(bits(&cell.dv), bits(&other.dv), "case {case}");
            assert_eq!(bits(&cell.t_all), bits(&other.t_all), "case {case}");
            assert_eq!(
                bits(&[cell.k, cell.chi_all]),
                bits(&[other.k, other.chi_all]),
                "case {case}"
            );
            let rho = r.lanes(0.95, 1.05);
            let u = [0; 3].map(|_| r.lanes(-0.1, 0.1));
            let g = [0.0, -1e-4, 2e-5];
            let fade = case % 2 == 0;
            let (mut f1, mut f2) = ([[0.0; BLOCK]; 3], [[0.0; BLOCK]; 3]);
            let e1 = row_force(
                Some(simd),
                &cell,
                &rho,
                [&u[0], &u[1], &u[2]],
                g,
                1.0 / 24.0,
                fade,
                &mut f1,
            );
            let e2 = row_force(None, &cell, &rho, [&u[0], &u[1], &u[2]], g, 1.0 / 24.0, fade, &mut f2);
            assert_eq!(bits(&f1), bits(&f2), "case {case}");
            assert_eq!(bits(&[e1]), bits(&[e2]), "case {case}");
        }
    }
}
