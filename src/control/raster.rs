//! Row kernels of the control raster (paper §4: "control particles are
//! rasterized to the grid, using early reject tests").
//!
//! The lattice is tiled into blocks of `8 × 8 × 8` cells ([`BLOCK`]); a block
//! row is 8 cells along x, one vector of 8 `f32` lanes. The kernels below
//! evaluate one control particle against one block row with the kernel of
//! eq. 5 written branch-free (`W = norm · max(h² − d², 0)³`), so cells beyond
//! `h` contribute exactly zero and the lane loop compiles to vector code. The
//! caller does the early rejects: blocks no kernel reaches are never visited,
//! and inside a block only the rows of the particle's bounding box whose
//! `(y, z)` distance is below `h` are evaluated.
//!
//! * [`gather_row`] — the fluid sums of one control particle (eq. 4 coverage,
//!   §3.3 filtered velocity ṽ_i): `Σ V_e W` and `Σ V_e W v(e)`.
//! * [`scatter_row`] — one particle's share of the element sums of
//!   [`super::forces::Sums`] (χ, control velocity, filtered velocity,
//!   attraction direction) into a block row.
//!
//! Each has a scalar twin written directly from the equations, with a
//! branch per cell, and a test holds the two equal.

use super::kernel::ControlKernel;

mod avx2;
pub(crate) mod cells;
pub mod nodes;
pub use avx2::{attraction_row_v3, exp_v3, gather_block_v3, scatter_row_sums_v3, velocity_change_row_v3};

/// `[f(a[0]), f(a[1]), f(a[2])]`, always inlined. Inside the vector bodies
/// this replaces `array::map`, whose out-of-line `try_map` left the closure's
/// intrinsics as calls compiled without AVX2 (one call per lane operation in
/// the pair loops).
#[inline(always)]
pub(crate) fn each3<T: Copy, U>(a: [T; 3], mut f: impl FnMut(T) -> U) -> [U; 3] {
    [f(a[0]), f(a[1]), f(a[2])]
}

/// [`each3`] for four elements.
#[inline(always)]
pub(crate) fn each4<T: Copy, U>(a: [T; 4], mut f: impl FnMut(T) -> U) -> [U; 4] {
    [f(a[0]), f(a[1]), f(a[2]), f(a[3])]
}

/// Run `f` compiled for AVX2 + FMA when the machine has them (pulp's V3
/// level), else as it is; `f` gets the V3 token when there is one. The
/// 8-lane loops of the row kernels inlined into it then become single
/// 256-bit operations instead of pairs of SSE2 ones, and the explicit vector
/// bodies ([`gather_block_v3`]) can run. (AVX-512 brings nothing to 8-lane
/// rows.) Used by the lattice raster and the particles' combine pass.
#[inline(always)]
pub fn avx2<R>(f: impl FnOnce(Option<pulp::x86::V3>) -> R) -> R {
    match pulp::x86::V3::try_new() {
        Some(v3) => v3.vectorize(
            #[inline(always)]
            move || f(Some(v3)),
        ),
        None => f(None),
    }
}

/// Block edge in cells.
pub const BLOCK: usize = 8;
/// Cells per block.
pub const BLOCK_CELLS: usize = BLOCK * BLOCK * BLOCK;
/// Fluid samples per cell of a reached block: u_x, u_y, u_z, fill, ρ.
pub const SAMPLE_PLANES: usize = 5;

/// Where row `r` (`ly + BLOCK · lz`) of sample plane `plane` starts in a
/// block's samples. The planes of one row lie together (`[row][plane][lane]`,
/// 160 B per row), so the liquid rows of a block are written and read as one
/// stream rather than five lines 2 kB apart.
#[inline(always)]
pub const fn sample_at(plane: usize, r: usize) -> usize {
    (r * SAMPLE_PLANES + plane) * BLOCK
}

/// One control particle as the kernels see it; `x0` is the particle's x
/// relative to the centre of the row's first cell.
#[derive(Clone, Copy, Debug)]
pub struct RowParticle {
    pub x0: f32,
    /// Squared distance in y and z to the row's cell centres.
    pub dyz2: f32,
}

/// The rows of one block a control kernel reaches, with the particle as the
/// row kernels see it: calls `f(row, particle, dy, dz)` for each row
/// (`row = ly + BLOCK · lz`, `dy = p_y − y_c`, `dz = p_z − z_c` to the row's
/// cell centres) whose cells `0..BLOCK` come closer than `h` to `p`.
///
/// `p` is in cells, `o` the block's first cell. The nearest point of a row to
/// `p` is at x distance `e_x = max(0, −x₀, x₀ − 7)` (`x₀` as in
/// [`RowParticle`]), so the row is reached when `d_yz² < h² − e_x²`: per `z`,
/// one square root gives the interval of `y` (a disk in the block's `(y, z)`
/// plane), and no row is tested one by one. A row left out has kernel weight
/// zero in all its cells (to f32 rounding at the border, where `W` ≈ 0).
#[inline(always)]
pub fn reach_rows(k: &ControlKernel, p: [f32; 3], o: [usize; 3], mut f: impl FnMut(usize, RowParticle, f32, f32)) {
    let x0 = p[0] - (o[0] as f32 + 0.5);
    let ex = (-x0).max(x0 - (BLOCK - 1) as f32).max(0.0);
    let r2 = k.radius2() - ex * ex;
    if !(r2 > 0.0) {
        return;
    }
    let r = r2.sqrt();
    // the local rows l whose centre o + l + ½ lies within `half` of p along axis a
    let span = |a: usize, half: f32| {
        let c = p[a] - (o[a] as f32 + 0.5);
        let lo = (c - half).ceil().max(0.0);
        let hi = (c + half).floor().min((BLOCK - 1) as f32);
        (lo as usize..=hi as usize, lo <= hi, c)
    };
    let (zs, any, cz) = span(2, r);
    if !any {
        return;
    }
    for lz in zs {
        let dz = cz - lz as f32;
        let c2 = r2 - dz * dz;
        if !(c2 > 0.0) {
            continue;
        }
        let (ys, any, cy) = span(1, c2.sqrt());
        if !any {
            continue;
        }
        for ly in ys {
            let dy = cy - ly as f32;
            f(
                ly + BLOCK * lz,
                RowParticle {
                    x0,
                    dyz2: dy * dy + dz * dz,
                },
                dy,
                dz,
            );
        }
    }
}

/// Fluid samples of one block row: velocity and fill (0 for non-liquid or
/// out-of-domain lanes).
pub struct RowSample<'a> {
    pub u: [&'a [f32; BLOCK]; 3],
    pub fill: &'a [f32; BLOCK],
}

/// Gathered fluid sums of one particle over one row:
/// `[Σ V_e W, Σ V_e W u_x, Σ V_e W u_y, Σ V_e W u_z]` per lane.
pub type GatherAcc = [[f32; BLOCK]; 4];

/// Vector body of the gather.
#[inline(always)]
pub fn gather_row(k: &ControlKernel, p: RowParticle, s: &RowSample<'_>, acc: &mut GatherAcc) {
    let (h2, norm) = (k.radius2(), k.w(0.0) / (k.radius2() * k.radius2() * k.radius2()));
    for l in 0..BLOCK {
        let dx = l as f32 - p.x0;
        let t = (h2 - (dx * dx + p.dyz2)).max(0.0);
        let w = norm * t * t * t * s.fill[l];
        acc[0][l] += w;
        acc[1][l] += w * s.u[0][l];
        acc[2][l] += w * s.u[1][l];
        acc[3][l] += w * s.u[2][l];
    }
}

/// Scalar twin of [`gather_row`].
pub fn gather_row_scalar(k: &ControlKernel, p: RowParticle, s: &RowSample<'_>, acc: &mut GatherAcc) {
    for l in 0..BLOCK {
        let dx = l as f32 - p.x0;
        let d2 = dx * dx + p.dyz2;
        if d2 < k.radius2() && s.fill[l] > 0.0 {
            let w = k.w(d2) * s.fill[l];
            acc[0][l] += w;
            for a in 0..3 {
                acc[a + 1][l] += w * s.u[a][l];
            }
        }
    }
}

/// The rows of the block at `o` that [`reach_rows`] gives for the particle
/// at `p`, as bits `ly + BLOCK · lz`.
#[inline(always)]
pub fn reach_mask(k: &ControlKernel, p: [f32; 3], o: [usize; 3]) -> u64 {
    let mut m = 0u64;
    reach_rows(
        k,
        p,
        o,
        #[inline(always)]
        |r, _, _, _| m |= 1 << r,
    );
    m
}

/// Row `r` of the block at `o` as [`reach_rows`] gives it for the particle at
/// `p` (the same roundings): the particle as the row kernels see it, and
/// `dy`, `dz` from the row's cell centres to `p`.
#[inline(always)]
pub fn block_row(p: [f32; 3], o: [usize; 3], r: usize) -> (RowParticle, f32, f32) {
    let dy = (p[1] - (o[1] as f32 + 0.5)) - (r % BLOCK) as f32;
    let dz = (p[2] - (o[2] as f32 + 0.5)) - (r / BLOCK) as f32;
    let rp = RowParticle {
        x0: p[0] - (o[0] as f32 + 0.5),
        dyz2: dy * dy + dz * dz,
    };
    (rp, dy, dz)
}

/// The gathered sums `[Σ V_e W, Σ V_e W v(e)]` of the particle at `p` over
/// the rows `rows` (bits `ly + BLOCK · lz`: the liquid rows its kernel
/// reaches) of the block at `o`, from the block's samples `s` (planes of
/// [`sample_at`]: u_x, u_y, u_z, fill), rows in increasing order.
/// Portable body; [`gather_block_v3`] is its AVX2 twin (equal bit for bit).
#[inline(always)]
pub fn gather_block(k: &ControlKernel, p: [f32; 3], o: [usize; 3], rows: u64, s: &[f32]) -> [f32; 4] {
    let mut acc = [[0.0f32; BLOCK]; 4];
    let mut left = rows;
    while left != 0 {
        let r = left.trailing_zeros() as usize;
        left &= left - 1;
        let lane = |pl: usize| -> &[f32; BLOCK] { s[sample_at(pl, r)..][..BLOCK].try_into().unwrap() };
        let rs = RowSample {
            u: [lane(0), lane(1), lane(2)],
            fill: lane(3),
        };
        gather_row(k, block_row(p, o, r).0, &rs, &mut acc);
    }
    [0, 1, 2, 3].map(|c| acc[c].iter().sum())
}

/// One control particle for the scatter: its position, what it emits, and
/// whether it attracts (`α_i > 0` in a set with `w_a ≠ 0`).
#[derive(Clone, Copy, Debug, Default)]
pub struct Source {
    pub p: [f32; 3],
    pub e: Emitter,
    pub attract: bool,
}

/// The element sums ([`scatter_row`]) of row `r` of the block at `o` from the
/// particles `list` (indices into `sources`) whose `reach` (one row mask per
/// list entry) holds the row, added in list order. Portable body;
/// [`scatter_row_sums_v3`] is its AVX2 twin (equal bit for bit).
#[inline(always)]
pub fn scatter_row_sums(
    k: &ControlKernel,
    o: [usize; 3],
    r: usize,
    list: &[u32],
    reach: &[u64],
    sources: &[Source],
) -> ScatterAcc {
    let mut acc = [[0.0f32; BLOCK]; 10];
    for (&i, &m) in list.iter().zip(reach) {
        if m >> r & 1 == 0 {
            continue;
        }
        let s = &sources[i as usize];
        let (rp, dy, dz) = block_row(s.p, o, r);
        let e = Emitter { dy, dz, ..s.e };
        scatter_row(k, rp, &e, s.attract, &mut acc);
    }
    acc
}

/// What one control particle contributes to the element sums.
#[derive(Clone, Copy, Debug, Default)]
pub struct Emitter {
    /// `V_c · influence_i`.
    pub weight: f32,
    pub v: [f32; 3],
    /// Filtered velocity ṽ_i.
    pub t: [f32; 3],
    /// α_i (coverage factor of eq. 4); the attraction is skipped when 0.
    pub alpha: f32,
    /// Particle offset from the row's first cell centre in y and z (for n̂).
    pub dy: f32,
    pub dz: f32,
}

/// Element sums of one block row: χ, v (3), t (3), a (3).
pub type ScatterAcc = [[f32; BLOCK]; 10];

/// Vector body of the scatter. `attract` adds the attraction direction sums.
#[inline(always)]
pub fn scatter_row(k: &ControlKernel, p: RowParticle, e: &Emitter, attract: bool, acc: &mut ScatterAcc) {
    let (h2, norm) = (k.radius2(), k.w(0.0) / (k.radius2() * k.radius2() * k.radius2()));
    let mut w = [0.0f32; BLOCK];
    for l in 0..BLOCK {
        let dx = l as f32 - p.x0;
        let t = (h2 - (dx * dx + p.dyz2)).max(0.0);
        w[l] = e.weight * norm * t * t * t;
        acc[0][l] += w[l];
        for a in 0..3 {
            acc[1 + a][l] += w[l] * e.v[a];
            acc[4 + a][l] += w[l] * e.t[a];
        }
    }
    if attract {
        for l in 0..BLOCK {
            // n̂ = (p − x_e)/|p − x_e|; zero at the particle itself.
            let nx = p.x0 - l as f32;
            let d2 = nx * nx + p.dyz2;
            let inv = if d2 > 0.0 { 1.0 / d2.sqrt() } else { 0.0 };
            let s = w[l] * e.alpha * inv;
            acc[7][l] += s * nx;
            acc[8][l] += s * e.dy;
            acc[9][l] += s * e.dz;
        }
    }
}

/// Scalar twin of [`scatter_row`].
pub fn scatter_row_scalar(k: &ControlKernel, p: RowParticle, e: &Emitter, attract: bool, acc: &mut ScatterAcc) {
    for l in 0..BLOCK {
        let dx = p.x0 - l as f32;
        let d2 = dx * dx + p.dyz2;
        if d2 >= k.radius2() {
            continue;
        }
        let w = e.weight * k.w(d2);
        acc[0][l] += w;
        for a in 0..3 {
            acc[1 + a][l] += w * e.v[a];
            acc[4 + a][l] += w * e.t[a];
        }
        if attract && d2 > 0.0 {
            let d = d2.sqrt();
            for (a, n) in [dx, e.dy, e.dz].into_iter().enumerate() {
                acc[7 + a][l] += w * e.alpha * n / d;
            }
        }
    }
}

/// `e^x` per lane, branch-free (Cody–Waite reduction by `ln 2`, degree-7
/// Taylor polynomial on `|r| ≤ ln 2 / 2`, relative error below 2e-7 against
/// `f32::exp`); `x` is clamped to `[−87.3, 88]`, so very negative `x` give
/// about 1e-38 instead of 0 (a blend factor `1 − e^x` of 1 either way).
#[inline(always)]
pub fn exp_row(x: &[f32; BLOCK]) -> [f32; BLOCK] {
    let mut out = [0.0f32; BLOCK];
    for l in 0..BLOCK {
        let x = x[l].clamp(-87.3, 88.0);
        // round to nearest through the 1.5·2²³ shift (vectorises, unlike `round`)
        let n = (x * std::f32::consts::LOG2_E + 12_582_912.0) - 12_582_912.0;
        let r = (x - n * 0.693_145_75) - n * 1.428_606_8e-6;
        let mut p = 1.0 / 5040.0;
        for c in [1.0 / 720.0, 1.0 / 120.0, 1.0 / 24.0, 1.0 / 6.0, 0.5, 1.0, 1.0] {
            p = p * r + c;
        }
        out[l] = p * f32::from_bits(((n as i32 + 127) << 23) as u32);
    }
    out
}

/// The velocity part of eqs. 6, 7, 9 (one set, no attraction) over one
/// block row: per lane `k = 1 − exp(−w_v χ span)` and `Δv = k (v_χ − v_ref)`
/// with `v_χ = Σ ω v / χ` and `v_ref` = `ṽ_f = Σ ω ṽ / χ` (detail-preserving)
/// or `v(e)` (direct), detail-preserving pushes dropped where the element is
/// already at or past the control velocity; lanes with `χ ≤ 0` or no fill
/// get nothing. `acc` is a [`scatter_row`] accumulator, `v_e` and `fill` the
/// row's samples; returns `[Δv_x, Δv_y, Δv_z, k]`. The scalar twin is
/// [`super::forces::element_change`] (with `w_a = 0`), per cell.
#[inline(always)]
pub fn velocity_change_row(
    acc: &ScatterAcc,
    v_e: [&[f32; BLOCK]; 3],
    fill: &[f32; BLOCK],
    detail: bool,
    w_v: f32,
    span: f32,
) -> [[f32; BLOCK]; 4] {
    let mut arg = [0.0f32; BLOCK];
    for l in 0..BLOCK {
        arg[l] = -(w_v * acc[0][l] * span);
    }
    let e = exp_row(&arg);
    let mut out = [[0.0f32; BLOCK]; 4];
    for l in 0..BLOCK {
        let chi = acc[0][l];
        // NaN-rejecting like the scalar form: only lanes with χ > 0 and fill > 0
        let on = chi > 0.0 && fill[l] > 0.0;
        let inv = 1.0 / if on { chi } else { 1.0 };
        let k = 1.0 - e[l];
        let mut dv = [0.0f32; 3];
        let (mut m2, mut room) = (0.0f32, 0.0f32);
        for a in 0..3 {
            let vp = acc[1 + a][l] * inv;
            let v_ref = if detail { acc[4 + a][l] * inv } else { v_e[a][l] };
            dv[a] = k * (vp - v_ref);
            m2 += dv[a] * dv[a];
            room += (vp - v_e[a][l]) * dv[a];
        }
        let keep = on && !(detail && m2 > 0.0 && room <= 0.0);
        for a in 0..3 {
            out[a][l] = if keep { dv[a] } else { 0.0 };
        }
        out[3][l] = if on { k } else { 0.0 };
    }
    out
}

/// The attraction part of eq. 6 (one set) over one block row: per lane
/// `Δa = a_Σ · w_a span / max(χ, 1)` (`a_Σ` the attraction sums of a
/// [`scatter_row`] accumulator), shortened so that the element's speed along
/// the pull does not pass `speed`; lanes with `χ ≤ 0` or no fill get nothing.
/// The scalar twin is [`super::forces::element_change`] (its `da`), per cell;
/// [`attraction_row_v3`] the vector body (equal bit for bit).
#[inline(always)]
pub fn attraction_row(
    acc: &ScatterAcc,
    v_e: [&[f32; BLOCK]; 3],
    fill: &[f32; BLOCK],
    w_a: f32,
    span: f32,
    speed: f32,
) -> [[f32; BLOCK]; 3] {
    let scale = w_a * span;
    let mut out = [[0.0f32; BLOCK]; 3];
    for l in 0..BLOCK {
        let chi = acc[0][l];
        let on = chi > 0.0 && fill[l] > 0.0;
        let norm = scale / chi.max(1.0);
        let da = [acc[7][l] * norm, acc[8][l] * norm, acc[9][l] * norm];
        let m2 = da[0] * da[0] + da[1] * da[1] + da[2] * da[2];
        let m = m2.sqrt();
        let along = (v_e[0][l] * da[0] + v_e[1][l] * da[1] + v_e[2][l] * da[2]) / m;
        let allowed = (speed - along).max(0.0);
        let r = if m2 > 0.0 && m > allowed { allowed / m } else { 1.0 };
        for a in 0..3 {
            out[a][l] = if on { da[a] * r } else { 0.0 };
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    use crate::test_rng::Rng;

    fn close(a: f32, b: f32) -> bool {
        (a - b).abs() <= 2e-6 * (1.0 + a.abs().max(b.abs()))
    }

    #[test]
    fn rows_out_of_reach_get_no_weight() {
        let mut r = Rng(3);
        let (mut skipped, mut reached) = (0, 0);
        for _ in 0..3000 {
            let h = 0.5 + 20.0 * r.f();
            let k = ControlKernel::new(h);
            let o = [16usize, 8, 24];
            let p = [0, 1, 2].map(|a| o[a] as f32 + 4.0 + (2.0 * h + 8.0) * (r.f() - 0.5));
            let mut seen = [false; BLOCK * BLOCK];
            reach_rows(&k, p, o, |row, rp, dy, dz| {
                assert!(!seen[row], "row {row} twice");
                seen[row] = true;
                let (ly, lz) = (row % BLOCK, row / BLOCK);
                assert!((dy - (p[1] - (o[1] + ly) as f32 - 0.5)).abs() < 1e-4);
                assert!((dz - (p[2] - (o[2] + lz) as f32 - 0.5)).abs() < 1e-4);
                assert!((rp.dyz2 - (dy * dy + dz * dz)).abs() < 1e-4 * (1.0 + rp.dyz2));
            });
            let u = [[1.0f32; BLOCK]; 3];
            let fill = [1.0f32; BLOCK];
            let s = RowSample {
                u: [&u[0], &u[1], &u[2]],
                fill: &fill,
            };
            for (row, &seen) in seen.iter().enumerate() {
                let dy = (o[1] + row % BLOCK) as f32 + 0.5 - p[1];
                let dz = (o[2] + row / BLOCK) as f32 + 0.5 - p[2];
                let rp = RowParticle {
                    x0: p[0] - (o[0] as f32 + 0.5),
                    dyz2: dy * dy + dz * dz,
                };
                let mut acc = [[0.0; BLOCK]; 4];
                gather_row_scalar(&k, rp, &s, &mut acc);
                let w: f32 = acc[0].iter().sum();
                if seen {
                    reached += 1;
                } else {
                    skipped += 1;
                    assert!(w <= 1e-9 * k.peak(), "row {row} of {p:?}, h {h}: weight {w:e} left out");
                }
            }
        }
        assert!(skipped > 10_000 && reached > 10_000, "{skipped} {reached}");
    }

    #[test]
    fn exp_row_matches_exp() {
        let mut r = Rng(5);
        for _ in 0..2000 {
            let x: [f32; BLOCK] = std::array::from_fn(|_| -90.0 + 180.0 * r.f());
            let e = exp_row(&x);
            for l in 0..BLOCK {
                let want = x[l].clamp(-87.3, 88.0).exp();
                assert!((e[l] - want).abs() <= 2e-7 * want, "exp({}) = {} vs {want}", x[l], e[l]);
            }
        }
    }

    /// The row form of eqs. 6, 7, 9 equals the per-cell `element_change`.
    #[test]
    fn velocity_change_row_equals_element_change() {
        use crate::control::forces::{element_change, ControlMode, SetForce, Sums};
        let mut r = Rng(9);
        for case in 0..3000 {
            let acc: ScatterAcc = std::array::from_fn(|c| {
                std::array::from_fn(|l| match c {
                    0 if l == 3 => 0.0,
                    0 if l == 5 => f32::NAN,
                    0 => 2.0 * r.f() * r.f(),
                    _ => r.f() - 0.5,
                })
            });
            let v_e: [[f32; BLOCK]; 3] = std::array::from_fn(|_| std::array::from_fn(|_| 0.4 * (r.f() - 0.5)));
            let fill: [f32; BLOCK] = std::array::from_fn(|l| if l == 6 { 0.0 } else { r.f() });
            let w_v = [1e-4, 0.02, 0.6, 1e6][case % 4];
            let detail = case % 2 == 0;
            let mode = if detail {
                ControlMode::DetailPreserving
            } else {
                ControlMode::Direct
            };
            let got = velocity_change_row(&acc, [&v_e[0], &v_e[1], &v_e[2]], &fill, detail, w_v, 32.0);
            for l in 0..BLOCK {
                let sums = Sums {
                    chi: acc[0][l],
                    v: [acc[1][l], acc[2][l], acc[3][l]],
                    t: [acc[4][l], acc[5][l], acc[6][l]],
                    a: [0.0; 3],
                };
                let want = if fill[l] > 0.0 {
                    element_change(
                        &sums,
                        [v_e[0][l], v_e[1][l], v_e[2][l]],
                        mode,
                        SetForce { w_a: 0.0, w_v },
                        32.0,
                        0.05,
                    )
                } else {
                    Default::default()
                };
                let tol = |x: f32| 1e-6 * (1.0 + x.abs());
                assert!(
                    (got[3][l] - want.k).abs() <= tol(want.k),
                    "case {case} lane {l}: k {} vs {}",
                    got[3][l],
                    want.k
                );
                for a in 0..3 {
                    assert!(
                        (got[a][l] - want.dv[a]).abs() <= tol(want.dv[a]),
                        "case {case} lane {l} axis {a}: {} vs {}",
                        got[a][l],
                        want.dv[a]
                    );
                }
            }
        }
    }

    /// The row form of the attraction equals `element_change`'s `da`, with
    /// pulls below, at and above the speed limit, lanes with χ ≤ 0, NaN and no fill.
    #[test]
    fn attraction_row_equals_element_change() {
        use crate::control::forces::{element_change, ControlMode, SetForce, Sums};
        let mut r = Rng(13);
        let mut shortened = 0;
        for case in 0..3000 {
            let acc: ScatterAcc = std::array::from_fn(|c| {
                std::array::from_fn(|l| match c {
                    0 if l == 3 => 0.0,
                    0 if l == 5 => f32::NAN,
                    0 => 2.0 * r.f() * r.f(),
                    _ => 0.5 * (r.f() - 0.5),
                })
            });
            let v_e: [[f32; BLOCK]; 3] = std::array::from_fn(|_| std::array::from_fn(|_| 0.2 * (r.f() - 0.5)));
            let fill: [f32; BLOCK] = std::array::from_fn(|l| if l == 6 { 0.0 } else { r.f() });
            let w_a = [1e-5, 1e-3, -2e-3, 1e6][case % 4];
            let speed = 0.05;
            let got = attraction_row(&acc, [&v_e[0], &v_e[1], &v_e[2]], &fill, w_a, 32.0, speed);
            for l in 0..BLOCK {
                let sums = Sums {
                    chi: acc[0][l],
                    v: [0.0; 3],
                    t: [0.0; 3],
                    a: [acc[7][l], acc[8][l], acc[9][l]],
                };
                let want = if fill[l] > 0.0 {
                    element_change(
                        &sums,
                        [v_e[0][l], v_e[1][l], v_e[2][l]],
                        ControlMode::DetailPreserving,
                        SetForce { w_a, w_v: 0.0 },
                        32.0,
                        speed,
                    )
                    .da
                } else {
                    [0.0; 3]
                };
                let m = (want[0] * want[0] + want[1] * want[1] + want[2] * want[2]).sqrt();
                shortened += usize::from(m > 0.0 && (m - speed).abs() < 1e-3);
                for a in 0..3 {
                    assert!(
                        (got[a][l] - want[a]).abs() <= 1e-6 * (1.0 + want[a].abs()),
                        "case {case} lane {l} axis {a}: {} vs {}",
                        got[a][l],
                        want[a]
                    );
                }
            }
        }
        assert!(shortened > 20, "{shortened} pulls at the speed limit");
    }

    #[test]
    fn vector_and_scalar_rows_agree() {
        let mut r = Rng(7);
        for case in 0..400 {
            let h = 0.5 + 6.0 * r.f();
            let k = ControlKernel::new(h);
            let p = RowParticle {
                x0: -3.0 + 14.0 * r.f(),
                dyz2: if case % 5 == 0 { 0.0 } else { (h * r.f() * 1.2).powi(2) },
            };
            let u: [[f32; BLOCK]; 3] = std::array::from_fn(|_| std::array::from_fn(|_| r.f() - 0.5));
            let fill: [f32; BLOCK] = std::array::from_fn(|l| if l % 3 == 0 { 0.0 } else { r.f() });
            let s = RowSample {
                u: [&u[0], &u[1], &u[2]],
                fill: &fill,
            };
            let (mut a, mut b) = ([[0.0; BLOCK]; 4], [[0.0; BLOCK]; 4]);
            gather_row(&k, p, &s, &mut a);
            gather_row_scalar(&k, p, &s, &mut b);
            for c in 0..4 {
                for l in 0..BLOCK {
                    assert!(
                        close(a[c][l], b[c][l]),
                        "gather case {case} c {c} l {l}: {} vs {}",
                        a[c][l],
                        b[c][l]
                    );
                }
            }
            let e = Emitter {
                weight: 0.5 + r.f(),
                v: [r.f(), -r.f(), 0.3],
                t: [0.1, r.f(), -r.f()],
                alpha: r.f(),
                dy: r.f() - 0.5,
                dz: 0.0,
            };
            let p = RowParticle { dyz2: e.dy * e.dy, ..p };
            let (mut a, mut b) = ([[0.0; BLOCK]; 10], [[0.0; BLOCK]; 10]);
            scatter_row(&k, p, &e, true, &mut a);
            scatter_row_scalar(&k, p, &e, true, &mut b);
            for c in 0..10 {
                for l in 0..BLOCK {
                    assert!(
                        close(a[c][l], b[c][l]),
                        "scatter case {case} c {c} l {l}: {} vs {}",
                        a[c][l],
                        b[c][l]
                    );
                }
            }
        }
    }
}
