//! The raster on nodes: inside each `8³` block the kernel of eq. 5 is
//! replaced by its piecewise-linear interpolant from nodes `s` cells apart
//! (`s` = 2 or 4 here; the scene setting
//! [`crate::control::ControlConfig::node_spacing`] offers 2 only, since 4
//! measured 2.1 % rms and up to 17–77 % worst-case force error at h = 19.2).
//!
//! Along each axis a block's nodes sit at the cell centres `0, s, …, 8`
//! (the last one is the next block's first cell), `8/s + 1` per axis: 125
//! nodes for `s = 2`, 27 for `s = 4`, packed into vectors of 8 lanes
//! ([`NODE_LANES`]). A cell at local position `l` takes the hat weights
//! `λ_j(l)` of the two nodes around it (one where it sits on a node), and
//! the interpolated kernel is `W̃(x_i, e) = Σ_j λ_j(e) W(x_i − n_j)`.
//!
//! * **Scatter** (the element sums of [`super::super::forces::Sums`]): the
//!   sums depend on the particles alone, so they are computed at the nodes
//!   ([`scatter_node_sums`], one vector of nodes over the particles that
//!   reach it) and interpolated to the liquid rows ([`Nodes::interpolate`]).
//! * **Gather** (eq. 4 coverage and the §3.3 filtered velocity): with the
//!   same `W̃`, `Σ_e V_e W̃ v(e) = Σ_j W(x_i − n_j) Q_j` where
//!   `Q_j = Σ_e λ_j(e) V_e v(e)` is the fluid restricted to the nodes once
//!   per block ([`Nodes::restrict`]); each particle then visits nodes, not
//!   cells ([`gather_nodes`]).
//!
//! Gather and scatter therefore use one and the same approximate kernel,
//! each the other's transpose. The hat weights are non-negative, so every
//! interpolated sum is a convex blend of node sums and the ratios the forces
//! are made of (`Σ ω v / χ`, `Σ ω ṽ / χ`) stay within the nodes' values: the
//! bounds of eqs. 6–9 hold as on cells. The interpolation error of `W` is at
//! most `s²/8 · max |∂²W|` per axis, about `0.8 %` of the kernel's peak for
//! `s = 2` and `h = 19.2` (the paper's T-junction); `bench --case
//! control_lbm` measures the forces of one update against the cell raster
//! from the same state (`force_error_max`, `force_error_rms`), and
//! `tests/control_lbm.rs::nodes_approximate_brute_force` bounds them.
//! Attraction alone is the least accurate: its direction `n̂` turns within
//! a cell next to each particle, which the interpolant smooths
//! (`tests/control_nodes_edges.rs`).
//!
//! Per particle and block the cell raster evaluates up to 64 rows, the nodes
//! 16 vectors (`s = 2`) or 4 (`s = 4`). Vector bodies ([`gather_nodes_v3`],
//! [`scatter_node_sums_v3`], and [`scatter_node_sums_v4`], two node vectors
//! in the sixteen lanes of AVX-512) equal the portable ones bit for bit.

mod pairs;
pub use pairs::{
    gather_nodes, gather_nodes_v3, relative, scatter_node_sums, scatter_node_sums_v3, scatter_node_sums_v4,
};

use super::{sample_at, ScatterAcc, BLOCK};
use crate::control::kernel::ControlKernel;

/// Node lanes per block (125 nodes of `s = 2`, padded to 16 vectors).
pub const NODE_LANES: usize = 128;
/// Vectors of 8 nodes per block, at most.
pub const NODE_VECTORS: usize = NODE_LANES / BLOCK;
const MAX_AXIS: usize = BLOCK / 2 + 1;
/// Where padding lanes sit (far outside any kernel; `W = 0` there).
const FAR: f32 = 1.0e6;

/// Node sums of one block: ten per node (χ, v, ṽ, attraction; [`ScatterAcc`]'s order).
pub type NodeSums = [[f32; NODE_LANES]; 10];
/// The fluid of one block restricted to its nodes: `Σ λ V`, `Σ λ V u` (3).
pub type NodeFluid = [[f32; NODE_LANES]; 4];

/// The node layout and weights of one spacing.
#[derive(Clone, Debug)]
pub struct Nodes {
    spacing: usize,
    axis: usize,
    vectors: usize,
    /// Local position of each node lane per axis (cell `l`'s centre at `l`).
    at: [[f32; NODE_LANES]; 3],
    /// `column[j][l]`: the hat weight of node `j` for cell `l` along one
    /// axis (one vector of cells per node; the interpolation's spacing-4
    /// path, spacing 2 takes the stencil ½, 1, ½).
    column: [[f32; BLOCK]; MAX_AXIS],
    /// `across[l][j]` = `column[j][l]` (one vector of nodes per cell; lanes
    /// past the block's nodes 0; the restriction's spacing-4 path).
    across: [[f32; BLOCK]; BLOCK],
    /// Per node vector: the block rows (`ly + 8 lz`) its nodes weigh.
    rows_of: [u64; NODE_VECTORS],
    /// Per block row: the node rows (`j_y + n j_z`) around it with their
    /// weights `λ_y λ_z`, in the order (j_y, j_z), (j_y + 1, j_z),
    /// (j_y, j_z + 1), (j_y + 1, j_z + 1), those of weight zero left out.
    corners: [[(u8, f32); 4]; BLOCK * BLOCK],
    /// Per block row: how many of `corners` it has (1, 2 or 4).
    corner_count: [u8; BLOCK * BLOCK],
    /// Per block row: its node rows as bits.
    node_rows: [u32; BLOCK * BLOCK],
    /// Per axis and node vector: its nodes' bounding box, local (padding
    /// vectors far away).
    lo: [[f32; NODE_VECTORS]; 3],
    hi: [[f32; NODE_VECTORS]; 3],
}

impl Nodes {
    /// Nodes `spacing` cells apart (2 or 4).
    ///
    /// # Panics
    /// For another spacing (the configuration validates it first).
    pub fn new(spacing: usize) -> Self {
        assert!(spacing == 2 || spacing == 4, "node spacing 2 or 4");
        let axis = BLOCK / spacing + 1;
        let count = axis * axis * axis;
        let vectors = count.div_ceil(BLOCK);
        let mut at = [[FAR; NODE_LANES]; 3];
        for n in 0..count {
            let j = [n % axis, (n / axis) % axis, n / (axis * axis)];
            for a in 0..3 {
                at[a][n] = (j[a] * spacing) as f32;
            }
        }
        let mut weight = [[0.0f32; MAX_AXIS]; BLOCK];
        let mut column = [[0.0f32; BLOCK]; MAX_AXIS];
        let mut first = [0usize; BLOCK];
        for l in 0..BLOCK {
            let j = l / spacing;
            let f = (l % spacing) as f32 / spacing as f32;
            first[l] = j;
            weight[l][j] = 1.0 - f;
            weight[l][j + 1] = f;
            column[j][l] = 1.0 - f;
            column[j + 1][l] = f;
        }
        let mut across = [[0.0f32; BLOCK]; BLOCK];
        for (j, c) in column.iter().enumerate().take(axis.min(BLOCK)) {
            for (l, &w) in c.iter().enumerate() {
                across[l][j] = w;
            }
        }
        let mut rows_of = [0u64; NODE_VECTORS];
        let mut lo = [[FAR; NODE_VECTORS]; 3];
        let mut hi = [[FAR; NODE_VECTORS]; 3];
        for n in 0..count {
            let v = n / BLOCK;
            let j = [n % axis, (n / axis) % axis, n / (axis * axis)];
            for a in 0..3 {
                lo[a][v] = lo[a][v].min(at[a][n]);
                hi[a][v] = if n % BLOCK == 0 {
                    at[a][n]
                } else {
                    hi[a][v].max(at[a][n])
                };
            }
            // the rows whose cells give this node a weight along y and z
            for lz in 0..BLOCK {
                for ly in 0..BLOCK {
                    if weight[ly][j[1]] > 0.0 && weight[lz][j[2]] > 0.0 {
                        rows_of[v] |= 1 << (ly + BLOCK * lz);
                    }
                }
            }
        }
        let mut corners = [[(0u8, 0.0f32); 4]; BLOCK * BLOCK];
        let mut corner_count = [0u8; BLOCK * BLOCK];
        let mut node_rows = [0u32; BLOCK * BLOCK];
        let pair = |l: usize| {
            let j = first[l];
            let w = [weight[l][j], weight[l][j + 1]];
            [(j, w[0]), (j + 1, w[1])]
                .into_iter()
                .take(1 + usize::from(w[1] != 0.0))
        };
        for r in 0..BLOCK * BLOCK {
            for (jz, wz) in pair(r / BLOCK) {
                for (jy, wy) in pair(r % BLOCK) {
                    let row = jy + axis * jz;
                    corners[r][corner_count[r] as usize] = (row as u8, wy * wz);
                    corner_count[r] += 1;
                    node_rows[r] |= 1 << row;
                }
            }
        }
        Self {
            spacing,
            axis,
            vectors,
            at,
            column,
            across,
            rows_of,
            corners,
            corner_count,
            node_rows,
            lo,
            hi,
        }
    }

    /// Cells between nodes.
    pub fn spacing(&self) -> usize {
        self.spacing
    }

    /// Vectors of 8 node lanes per block.
    pub fn vectors(&self) -> usize {
        self.vectors
    }

    /// The node vectors the rows `rows` (bits `ly + 8 lz`) need: those with a
    /// node that weighs a cell of one of them.
    pub fn needed(&self, rows: u64) -> u64 {
        (0..self.vectors).fold(0, |m, v| m | (u64::from(self.rows_of[v] & rows != 0) << v))
    }

    /// The node vectors with a node closer than `h` to the particle at `rel`
    /// (its position relative to the centre of the block's first cell), as
    /// bits; the others have `W = 0` at every node.
    #[inline(always)]
    pub fn reach(&self, k: &ControlKernel, rel: [f32; 3]) -> u64 {
        // lanes over the vectors, for the vectoriser
        let mut d2 = [0.0f32; NODE_VECTORS];
        for a in 0..3 {
            for v in 0..NODE_VECTORS {
                let e = (self.lo[a][v] - rel[a]).max(rel[a] - self.hi[a][v]).max(0.0);
                d2[v] += e * e;
            }
        }
        let mut m = 0u64;
        for (v, &d) in d2.iter().enumerate() {
            m |= u64::from(d < k.radius2()) << v;
        }
        m
    }

    /// `Q_j = Σ_e λ_j(e) V_e (1, u(e))` over the rows `rows` of a block's
    /// samples `s` ([`sample_at`] planes u_x, u_y, u_z, fill) into `q`.
    /// Each liquid row is added, as lanes, to the node rows `(j_y, j_z)` it
    /// weighs; each node row is then summed along x over the cells of each node.
    #[inline(always)]
    pub fn restrict(&self, s: &[f32], rows: u64, q: &mut NodeFluid) {
        let n = self.axis;
        for plane in q.iter_mut() {
            plane.fill(0.0);
        }
        // per node row (j_y + n j_z): the weighted sum of the liquid rows, per lane
        let mut lanes = [[[0.0f32; BLOCK]; 4]; MAX_AXIS * MAX_AXIS];
        let mut touched = 0u32;
        let mut left = rows;
        while left != 0 {
            let r = left.trailing_zeros() as usize;
            left &= left - 1;
            let lane = |pl: usize| -> &[f32; BLOCK] { s[sample_at(pl, r)..][..BLOCK].try_into().unwrap() };
            let fill = lane(3);
            let vals: [[f32; BLOCK]; 4] = [
                *fill,
                std::array::from_fn(|l| fill[l] * lane(0)[l]),
                std::array::from_fn(|l| fill[l] * lane(1)[l]),
                std::array::from_fn(|l| fill[l] * lane(2)[l]),
            ];
            touched |= self.node_rows[r];
            for &(row, w) in self.row_corners(r) {
                for (acc, val) in lanes[row as usize].iter_mut().zip(&vals) {
                    for l in 0..BLOCK {
                        acc[l] += w * val[l];
                    }
                }
            }
        }
        while touched != 0 {
            let row = touched.trailing_zeros() as usize;
            touched &= touched - 1;
            for (qc, acc) in q.iter_mut().zip(&lanes[row]) {
                if self.spacing == 2 {
                    // node j at cell 2j weighs cells 2j − 1, 2j, 2j + 1 by ½, 1, ½: the
                    // sum below without its zero terms, in the same order
                    let out = &mut qc[n * row..][..n];
                    out[0] = acc[0] + 0.5 * acc[1];
                    for j in 1..BLOCK / 2 {
                        out[j] = (0.5 * acc[2 * j - 1] + acc[2 * j]) + 0.5 * acc[2 * j + 1];
                    }
                    out[BLOCK / 2] = 0.5 * acc[BLOCK - 1];
                    continue;
                }
                // node j's sum over the cells, in lanes j: the cells in
                // ascending order as the scalar sum Σ_l column[j][l] acc[l]
                // (the zero weights add exact zeros, so the bits are the same)
                let mut sum = [0.0f32; BLOCK];
                for (w, &a) in self.across.iter().zip(acc) {
                    for j in 0..BLOCK {
                        sum[j] += w[j] * a;
                    }
                }
                qc[n * row..][..n].copy_from_slice(&sum[..n]);
            }
        }
    }

    /// The node rows around block row `r` and their weights (`corners`).
    #[inline(always)]
    fn row_corners(&self, r: usize) -> &[(u8, f32)] {
        &self.corners[r][..self.corner_count[r] as usize]
    }

    /// The element sums of the rows `rows` interpolated from the node sums
    /// `s` into `out[r]` (only the rows in `rows` are written, and of each
    /// only the first `planes` sums: 7 leave out the attraction direction,
    /// which a set that does not attract never reads): each node row
    /// `(j_y, j_z)` the rows weigh is expanded along x to the cells, once,
    /// then each row is the weighted sum of its node rows: one where it
    /// sits on a node row, two on a node line, four in between (corners
    /// of weight zero are left out, which changes no bit of the sums).
    #[inline(always)]
    pub fn interpolate(&self, s: &NodeSums, rows: u64, planes: usize, out: &mut [ScatterAcc; BLOCK * BLOCK]) {
        let n = self.axis;
        let planes = planes.min(10);
        let mut need = 0u32;
        let mut left = rows;
        while left != 0 {
            let r = left.trailing_zeros() as usize;
            left &= left - 1;
            need |= self.node_rows[r];
        }
        let mut lanes = [[[0.0f32; BLOCK]; 10]; MAX_AXIS * MAX_AXIS];
        let mut left = need;
        while left != 0 {
            let row = left.trailing_zeros() as usize;
            left &= left - 1;
            for (e, sc) in lanes[row][..planes].iter_mut().zip(s) {
                let nodes = &sc[n * row..][..n];
                if self.spacing == 2 {
                    // cell 2j sits on node j, cell 2j + 1 halfway to node j + 1: the sum
                    // below without its zero terms, in the same order
                    *e = std::array::from_fn(|l| match l % 2 {
                        0 => nodes[l / 2],
                        _ => 0.5 * nodes[l / 2] + 0.5 * nodes[l / 2 + 1],
                    });
                    continue;
                }
                let mut a = [0.0f32; BLOCK];
                for (col, &node) in self.column.iter().zip(nodes) {
                    for l in 0..BLOCK {
                        a[l] += col[l] * node;
                    }
                }
                *e = a;
            }
        }
        let mut left = rows;
        while left != 0 {
            let r = left.trailing_zeros() as usize;
            left &= left - 1;
            let corner = self.row_corners(r);
            let acc = &mut out[r];
            for (c, a_out) in acc[..planes].iter_mut().enumerate() {
                let mut a = [0.0f32; BLOCK];
                for &(row, w) in corner {
                    let e = &lanes[row as usize][c];
                    for l in 0..BLOCK {
                        a[l] += w * e[l];
                    }
                }
                *a_out = a;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::super::{gather_block, scatter_row, Emitter, Source, BLOCK_CELLS, SAMPLE_PLANES};
    use super::*;
    use crate::test_rng::Rng;
    use pulp::x86::V3;

    fn random_sources(r: &mut Rng, n: usize, spread: f32) -> Vec<Source> {
        (0..n)
            .map(|i| Source {
                p: [0, 1, 2].map(|_| 4.0 + spread * (r.f() - 0.5)),
                e: Emitter {
                    weight: 0.5 + r.f(),
                    v: [r.f() - 0.5, r.f(), -r.f()],
                    t: [r.f(), r.f() - 0.5, 0.2],
                    alpha: r.f(),
                    dy: 0.0,
                    dz: 0.0,
                },
                attract: i % 3 != 0,
            })
            .collect()
    }

    #[test]
    fn vector_node_bodies_equal_the_portable_ones_bit_for_bit() {
        let Some(simd) = V3::try_new() else {
            return; // nothing to compare on this machine
        };
        let bits = |a: &[f32]| a.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        let mut r = Rng(21);
        for case in 0..300 {
            let nodes = Nodes::new([2, 4][case % 2]);
            let k = ControlKernel::new(2.0 + 20.0 * r.f());
            let o = [8usize, 16, 0];
            let base = o.map(|c| c as f32 + 0.5);
            let q: NodeFluid = std::array::from_fn(|_| std::array::from_fn(|_| r.f() - 0.3));
            let sources = random_sources(&mut r, 12, 3.0 * k.radius());
            let list: Vec<u32> = (0..12).collect();
            let reach: Vec<u64> = sources
                .iter()
                .map(|s| nodes.reach(&k, relative(s.p, o)) & if case % 5 == 0 { 0x5a5a } else { u64::MAX })
                .collect();
            for (s, &m) in sources.iter().zip(&reach) {
                let rel = relative(s.p, o);
                let a = gather_nodes(&nodes, &k, rel, m, &q);
                let b = simd.vectorize(|| gather_nodes_v3(simd, &nodes, &k, rel, m, &q));
                assert_eq!(bits(&a), bits(&b), "gather case {case}");
            }
            for v in 0..nodes.vectors() {
                let a = scatter_node_sums(&nodes, &k, base, v, &list, &reach, &sources);
                let b = simd.vectorize(|| scatter_node_sums_v3(simd, &nodes, &k, base, v, &list, &reach, &sources));
                assert_eq!(
                    bits(a.as_flattened()),
                    bits(b.as_flattened()),
                    "scatter case {case} vector {v}"
                );
            }
            // sixteen lanes: the two vectors of each pair, halves of one AVX-512 vector
            let Some(v4) = pulp::x86::V4::try_new() else {
                continue;
            };
            for pair in 0..nodes.vectors().div_ceil(2) {
                let wide = v4.vectorize(|| scatter_node_sums_v4(v4, &nodes, &k, base, pair, &list, &reach, &sources));
                for half in 0..2 {
                    let a = scatter_node_sums(&nodes, &k, base, 2 * pair + half, &list, &reach, &sources);
                    let b: Vec<f32> = wide.iter().flat_map(|p| p[half * BLOCK..][..BLOCK].to_vec()).collect();
                    assert_eq!(
                        bits(a.as_flattened()),
                        bits(&b),
                        "wide scatter case {case} pair {pair} half {half}"
                    );
                }
            }
        }
    }

    /// Every node vector left out of `reach` has `W = 0` at all its nodes,
    /// and the hat weights reproduce linear functions exactly.
    #[test]
    fn reach_and_weights_are_exact() {
        let mut r = Rng(4);
        for spacing in [2, 4] {
            let nodes = Nodes::new(spacing);
            for _ in 0..2000 {
                let k = ControlKernel::new(1.0 + 15.0 * r.f());
                let rel = [0, 1, 2].map(|_| 4.0 + (2.0 * k.radius() + 10.0) * (r.f() - 0.5));
                let m = nodes.reach(&k, rel);
                for v in (0..nodes.vectors()).filter(|v| m >> v & 1 == 0) {
                    for l in 0..BLOCK {
                        let i = v * BLOCK + l;
                        let d2: f32 = (0..3).map(|a| (rel[a] - nodes.at[a][i]).powi(2)).sum();
                        assert!(d2 >= k.radius2(), "node {i} within h left out");
                    }
                }
            }
            // S = 1 + 2x − y + 3z at the nodes: the interpolated rows give it at every cell
            let mut s: NodeSums = [[0.0; NODE_LANES]; 10];
            for i in 0..NODE_LANES {
                let [x, y, z] = [0, 1, 2].map(|a| nodes.at[a][i]);
                s[0][i] = 1.0 + 2.0 * x - y + 3.0 * z;
            }
            let mut out = [[[0.0f32; BLOCK]; 10]; BLOCK * BLOCK];
            nodes.interpolate(&s, u64::MAX, 10, &mut out);
            for (row, acc) in out.iter().enumerate() {
                let (y, z) = ((row % BLOCK) as f32, (row / BLOCK) as f32);
                for l in 0..BLOCK {
                    let want = 1.0 + 2.0 * l as f32 - y + 3.0 * z;
                    assert!((acc[0][l] - want).abs() < 1e-4, "spacing {spacing} row {row} lane {l}");
                }
            }
        }
    }

    /// Restriction is the transpose of interpolation: for any node sums `S`
    /// and cell values `V`, `Σ_cells V · interpolate(S) = Σ_nodes S · restrict(V)`
    /// (to f32 rounding, 1e-4 relative).
    #[test]
    fn restriction_is_the_transpose_of_interpolation() {
        let mut r = Rng(8);
        for spacing in [2, 4] {
            let nodes = Nodes::new(spacing);
            let rows = 0x0f0f_ffff_00ff_f0f0u64;
            let mut sample = vec![0.0f32; SAMPLE_PLANES * BLOCK_CELLS];
            for v in sample.iter_mut() {
                *v = r.f();
            }
            let mut q: NodeFluid = [[0.0; NODE_LANES]; 4];
            nodes.restrict(&sample, rows, &mut q);
            let mut s: NodeSums = [[0.0; NODE_LANES]; 10];
            for i in 0..nodes.vectors() * BLOCK {
                s[0][i] = if nodes.at[0][i] < FAR { r.f() } else { 0.0 };
            }
            let mut out = [[[0.0f32; BLOCK]; 10]; BLOCK * BLOCK];
            nodes.interpolate(&s, rows, 10, &mut out);
            for c in 0..4 {
                let mut fine = 0.0f64;
                for row in (0..BLOCK * BLOCK).filter(|row| rows >> row & 1 == 1) {
                    for l in 0..BLOCK {
                        let fill = sample[sample_at(3, row) + l];
                        let val = if c == 0 {
                            fill
                        } else {
                            fill * sample[sample_at(c - 1, row) + l]
                        };
                        fine += (val * out[row][0][l]) as f64;
                    }
                }
                let coarse: f64 = (0..NODE_LANES).map(|i| (s[0][i] * q[c][i]) as f64).sum();
                assert!(
                    (fine - coarse).abs() <= 1e-4 * fine.abs(),
                    "spacing {spacing} c {c}: {fine} vs {coarse}"
                );
            }
        }
    }

    /// Against the cell raster for the paper's T-junction radius (h = 19.2),
    /// uniform fluid. Measured: spacing 2 (4): gathered sums 0.43 % (2.1 %)
    /// off over 6³ blocks around each particle (the kernels cut by the
    /// region's faces, as by a free surface); scattered χ 1.5 % (4.9 %) of
    /// its peak; the velocity ratios `Σ ω v / χ` 0.0085 (0.042) off for
    /// velocities within ±1. Tolerances: 0.6 % (2.5 %), 2 % (6 %), 0.012 (0.05).
    #[test]
    fn nodes_approximate_the_cell_raster() {
        let mut r = Rng(17);
        let k = ControlKernel::new(19.2);
        let o = [0usize, 0, 0];
        let mut sample = vec![0.0f32; SAMPLE_PLANES * BLOCK_CELLS];
        for row in 0..BLOCK * BLOCK {
            for l in 0..BLOCK {
                sample[sample_at(0, row) + l] = 0.05;
                sample[sample_at(3, row) + l] = 1.0;
                sample[sample_at(4, row) + l] = 1.0;
            }
        }
        for (spacing, tol_gather, tol_chi, tol_ratio) in [(2, 6e-3, 2e-2, 1.2e-2), (4, 2.5e-2, 6e-2, 5e-2)] {
            let nodes = Nodes::new(spacing);
            let mut q: NodeFluid = [[0.0; NODE_LANES]; 4];
            nodes.restrict(&sample, u64::MAX, &mut q);
            let sources = random_sources(&mut r, 20, 2.0 * k.radius());
            let base = o.map(|c| c as f32 + 0.5);
            let reach: Vec<u64> = sources.iter().map(|s| nodes.reach(&k, relative(s.p, o))).collect();
            // each particle's totals over the 6³ blocks around it (uniform fluid)
            for src in &sources {
                let (mut exact, mut approx) = ([0.0f64; 4], [0.0f64; 4]);
                for b in 0..216 {
                    let ob = [b % 6, (b / 6) % 6, b / 36].map(|c| c * BLOCK);
                    let rel = relative([0, 1, 2].map(|a| src.p[a] + 24.0), ob);
                    let e = gather_block(&k, [0, 1, 2].map(|a| src.p[a] + 24.0), ob, u64::MAX, &sample);
                    let a = gather_nodes(&nodes, &k, rel, nodes.reach(&k, rel), &q);
                    for c in 0..4 {
                        exact[c] += e[c] as f64;
                        approx[c] += a[c] as f64;
                    }
                }
                for c in [0, 1] {
                    assert!(
                        (exact[c] - approx[c]).abs() <= tol_gather * exact[c].abs(),
                        "spacing {spacing}: sum {c} {} vs {}",
                        approx[c],
                        exact[c]
                    );
                }
            }
            let list: Vec<u32> = (0..sources.len() as u32).collect();
            let mut s: NodeSums = [[0.0; NODE_LANES]; 10];
            for v in 0..nodes.vectors() {
                let a = scatter_node_sums(&nodes, &k, base, v, &list, &reach, &sources);
                for c in 0..10 {
                    s[c][v * BLOCK..][..BLOCK].copy_from_slice(&a[c]);
                }
            }
            let mut out = [[[0.0f32; BLOCK]; 10]; BLOCK * BLOCK];
            nodes.interpolate(&s, u64::MAX, 10, &mut out);
            let mut worst = 0.0f32;
            let mut peak = 0.0f32;
            let mut worst_ratio = 0.0f32;
            for (row, got) in out.iter().enumerate() {
                let mut want = [[0.0f32; BLOCK]; 10];
                for src in &sources {
                    let (rp, dy, dz) = super::super::block_row(src.p, o, row);
                    let e = Emitter { dy, dz, ..src.e };
                    scatter_row(&k, rp, &e, src.attract, &mut want);
                }
                for l in 0..BLOCK {
                    worst = worst.max((got[0][l] - want[0][l]).abs());
                    peak = peak.max(want[0][l]);
                    if want[0][l] > 0.0 {
                        for c in 1..7 {
                            let (a, b) = (got[c][l] / got[0][l], want[c][l] / want[0][l]);
                            worst_ratio = worst_ratio.max((a - b).abs());
                        }
                    }
                }
            }
            assert!(peak > 0.0);
            assert!(
                worst <= tol_chi * peak,
                "spacing {spacing}: χ off by {worst:e} of {peak:e}"
            );
            // the velocity sums over χ (|v|, |ṽ| ≤ 1 here)
            assert!(
                worst_ratio <= tol_ratio,
                "spacing {spacing}: Σ ω v / χ off by {worst_ratio:e}"
            );
        }
    }
}
