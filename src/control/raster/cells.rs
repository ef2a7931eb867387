//! What a row of eight elements collects over the control sets before its
//! change is read out: the lattice raster's block rows
//! (`control/lbm/scatter.rs`) and the particles' slot groups
//! (`control/sph/combine.rs`) both run a set's row kernels and sum the
//! sets' row changes here ([`add_set_change`]), so eqs. 6, 7, 9 are
//! evaluated and combined over the sets by one piece of code. [`add_change`]'s
//! vector body performs the portable loop's operations in its order (tested
//! bit for bit in `control/lbm/scatter.rs`).

// Negated comparisons (`!(chi > 0.0)`) reject NaN on purpose.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

use super::{attraction_row, attraction_row_v3, velocity_change_row, velocity_change_row_v3, ScatterAcc, BLOCK};
use crate::control::forces::{ControlMode, SetForce};
use pulp::x86::V3;
use pulp::{cast, f32x8};

/// What one block row's cells collect over the sets, one lane per cell:
/// the [`Combined`](crate::control::forces::Combined) change (Δv, Δa, k), χ summed over the sets and over the
/// attracting sets, and Σ ω ṽ over the sets (for the high-pass measure).
#[derive(Clone, Copy)]
pub(crate) struct RowCells {
    pub(crate) dv: [[f32; BLOCK]; 3],
    pub(crate) da: [[f32; BLOCK]; 3],
    pub(crate) k: [f32; BLOCK],
    pub(crate) chi_all: [f32; BLOCK],
    pub(crate) chi_att: [f32; BLOCK],
    pub(crate) t_all: [[f32; BLOCK]; 3],
}

pub(crate) const EMPTY_ROW: RowCells = RowCells {
    dv: [[0.0; BLOCK]; 3],
    da: [[0.0; BLOCK]; 3],
    k: [0.0; BLOCK],
    chi_all: [0.0; BLOCK],
    chi_att: [0.0; BLOCK],
    t_all: [[0.0; BLOCK]; 3],
};

/// The parts of a row's change a set with `force` asks for in `mode`:
/// `(velocity, attraction)`, eq. 7 when `w_v > 0` and eq. 6 when `w_a ≠ 0`,
/// neither with control off.
#[inline(always)]
pub(crate) fn exerts(force: SetForce, mode: ControlMode) -> (bool, bool) {
    (
        force.w_v > 0.0 && mode != ControlMode::Off,
        force.w_a != 0.0 && mode != ControlMode::Off,
    )
}

/// One set's change of a row from its sums `a` (eqs. 6, 7, 9 through the
/// row kernels, vector bodies when `simd` is given) added to the row's
/// `cell` ([`add_change`]); `v_e` the elements' velocities, `span` the
/// interval the change is spread over.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
pub(crate) fn add_set_change(
    simd: Option<V3>,
    cell: &mut RowCells,
    a: &ScatterAcc,
    v_e: [&[f32; BLOCK]; 3],
    fill: &[f32; BLOCK],
    mode: ControlMode,
    force: SetForce,
    span: f32,
    speed: f32,
) {
    let detail = mode == ControlMode::DetailPreserving;
    let (velocity, attraction) = exerts(force, mode);
    let ch = match (velocity, simd) {
        (false, _) => [[0.0; BLOCK]; 4],
        (true, Some(v3)) => velocity_change_row_v3(v3, a, v_e, fill, detail, force.w_v, span),
        (true, None) => velocity_change_row(a, v_e, fill, detail, force.w_v, span),
    };
    let da = match (attraction, simd) {
        (false, _) => [[0.0; BLOCK]; 3],
        (true, Some(v3)) => attraction_row_v3(v3, a, v_e, fill, force.w_a, span, speed),
        (true, None) => attraction_row(a, v_e, fill, force.w_a, span, speed),
    };
    add_change(simd, cell, a, &ch, &da, fill, force.w_a > 0.0);
}

/// Add one set's change to a row's cells on the lanes the kernel controls
/// (χ > 0, fill > 0): the velocity change `ch` (`[Δv_x, Δv_y, Δv_z, k]`,
/// from [`super::velocity_change_row`]), the attraction change `da` (from
/// [`super::attraction_row`]), the set's sums `a` (χ, and χ again for an attracting
/// set when `attracts`, for the gravity fade), as the per-cell form did with
/// [`element_change`](crate::control::forces::element_change).
#[inline(always)]
pub(crate) fn add_change(
    simd: Option<V3>,
    cell: &mut RowCells,
    a: &ScatterAcc,
    ch: &[[f32; BLOCK]; 4],
    da: &[[f32; BLOCK]; 3],
    fill: &[f32; BLOCK],
    attracts: bool,
) {
    if let Some(simd) = simd {
        let v = |x: &[f32; BLOCK]| -> f32x8 { cast(*x) };
        let zero = simd.splat_f32x8(0.0);
        let on = simd.and_m32x8(simd.cmp_gt_f32x8(v(&a[0]), zero), simd.cmp_gt_f32x8(v(fill), zero));
        let add = |x: &mut [f32; BLOCK], y: f32x8| *x = cast(simd.add_f32x8(v(x), y));
        for q in 0..3 {
            add(&mut cell.dv[q], v(&ch[q]));
            add(&mut cell.da[q], v(&da[q]));
            add(&mut cell.t_all[q], simd.select_f32x8(on, v(&a[4 + q]), zero));
        }
        add(&mut cell.k, v(&ch[3]));
        let chi = simd.select_f32x8(on, v(&a[0]), zero);
        add(&mut cell.chi_all, chi);
        if attracts {
            add(&mut cell.chi_att, chi);
        }
        return;
    }
    for l in 0..BLOCK {
        let on = a[0][l] > 0.0 && fill[l] > 0.0;
        for q in 0..3 {
            cell.dv[q][l] += ch[q][l];
            cell.da[q][l] += da[q][l];
            cell.t_all[q][l] += if on { a[4 + q][l] } else { 0.0 };
        }
        cell.k[l] += ch[3][l];
        let chi = if on { a[0][l] } else { 0.0 };
        cell.chi_all[l] += chi;
        if attracts {
            cell.chi_att[l] += chi;
        }
    }
}
