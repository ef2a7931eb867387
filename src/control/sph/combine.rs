//! The combine pass of an SPH control update: each fluid particle's velocity
//! change from the sets' element sums (eqs. 6–9, combined over the sets as
//! [`Finish::element`] does), eight binned slots at a time with the lattice
//! raster's row kernels ([`velocity_change_row`], [`attraction_row`] and
//! their AVX2 bodies), summed over the sets in the lattice's row cells
//! ([`crate::control::raster::cells`]), so both solvers share one vector form
//! of the equations. [`Finish::element`] is the scalar twin (test below); the two
//! differ by the row kernels' `exp` (2e-7 relative) and nothing else.

// Negated comparisons (`!(chi > 0.0)`) reject NaN on purpose.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

use super::finish::Finish;
use crate::control::forces::SetForce;
use crate::control::raster::cells::{add_set_change, EMPTY_ROW};
use crate::control::raster::{ScatterAcc, BLOCK};
use pulp::x86::V3;

/// Slots per group (the row kernels' lanes).
pub(super) const LANES: usize = BLOCK;

/// What a group of slots gets: per lane the velocity change over the span,
/// `|v_e − ṽ_f|²`, and whether any set reaches the lane (`χ > 0`; only those
/// lanes change).
pub(super) struct GroupChange {
    pub(super) d: [[f32; LANES]; 3],
    pub(super) hp: [f32; LANES],
    pub(super) on: [bool; LANES],
}

/// The velocity changes of one group of slots: `v_e` their velocities,
/// `fill` 1 for a fluid particle and 0 for padding, `sums(s, acc)` writes set
/// `s`'s element sums of the group into `acc` (`[χ, Σ v (3), Σ ṽ (3), Σ α n̂
/// (3)][lane]`) and returns false when no lane has `χ > 0` (the set is then
/// skipped). `None` when no set reaches the group.
#[inline(always)]
pub(super) fn combine_group(
    simd: Option<V3>,
    fin: &Finish,
    forces: &[SetForce],
    active: &[bool],
    v_e: [&[f32; LANES]; 3],
    fill: &[f32; LANES],
    mut sums: impl FnMut(usize, &mut ScatterAcc) -> bool,
) -> Option<GroupChange> {
    let mut cell = EMPTY_ROW;
    let mut acc: ScatterAcc = [[0.0; LANES]; 10];
    let mut any = false;
    for (s, &force) in forces.iter().enumerate() {
        if !active[s] || !sums(s, &mut acc) {
            continue;
        }
        any = true;
        let (mode, span, speed) = (fin.mode, fin.span, fin.attraction_speed);
        add_set_change(simd, &mut cell, &acc, v_e, fill, mode, force, span, speed);
    }
    if !any {
        return None;
    }
    let mut out = GroupChange {
        d: [[0.0; LANES]; 3],
        hp: [0.0; LANES],
        on: [false; LANES],
    };
    // branch-free per lane (the loops vectorise): `Combined::total`, the sets' blend kept convex,
    // the gravity fade, and the high-pass energy density
    let fade = if fin.fade { fin.span } else { 0.0 };
    for l in 0..LANES {
        let scale = if cell.k[l] > 1.0 { 1.0 / cell.k[l] } else { 1.0 };
        let chi = if cell.chi_all[l] > 0.0 { cell.chi_all[l] } else { 1.0 };
        let keep = cell.chi_att[l].min(1.0) * fade;
        let mut hp = 0.0f32;
        for q in 0..3 {
            out.d[q][l] = cell.dv[q][l] * scale + cell.da[q][l] - fin.gravity[q] * keep;
            let h = v_e[q][l] - cell.t_all[q][l] / chi;
            hp += h * h;
        }
        out.hp[l] = hp;
    }
    for l in 0..LANES {
        out.on[l] = cell.chi_all[l] > 0.0;
    }
    Some(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::control::forces::{ControlMode, Sums};
    use crate::control::raster::avx2;
    use crate::test_rng::Rng;

    /// The group form equals [`Finish::element`] lane by lane (within the row
    /// kernels' `exp`, 1e-5 relative to the change's scale) on random sums of
    /// two sets (one attracting, one repelling or velocity only), in every
    /// mode, with lanes no set reaches, padding, sets that reach no lane, and
    /// the gravity fade on and off; on the vector and the portable bodies.
    #[test]
    fn groups_equal_the_per_particle_combination() {
        let mut r = Rng(11);
        for case in 0..400 {
            let mode = [ControlMode::DetailPreserving, ControlMode::Direct, ControlMode::Off][case % 3];
            let fin = Finish {
                mode,
                span: [1.0, 8.0, 32.0][(case / 3) % 3],
                attraction_speed: 0.5,
                fade: case % 2 == 0,
                gravity: [0.0, -9.81, 0.0],
            };
            let forces = [
                SetForce {
                    w_a: 2.0 * r.f(),
                    w_v: 10.0 * r.f(),
                },
                SetForce {
                    w_a: if case % 4 == 0 { -r.f() } else { 0.0 },
                    w_v: if case % 5 == 0 { 0.0 } else { 1e3 * r.f() },
                },
            ];
            let active = [true, case % 7 != 0];
            let v_e: [[f32; LANES]; 3] = std::array::from_fn(|_| std::array::from_fn(|_| r.f() - 0.5));
            // padding in two of five cases, independent of the fade (even cases) and of repelling (case % 4 == 0)
            let padded = matches!(case % 5, 2 | 3);
            let fill: [f32; LANES] = std::array::from_fn(|l| if l == 3 && padded { 0.0 } else { 1.0 });
            let sums: [[Sums; LANES]; 2] = std::array::from_fn(|s| {
                std::array::from_fn(|l| {
                    let chi = if (l + s + case) % 5 == 0 { 0.0 } else { 2.0 * r.f() };
                    let v = std::array::from_fn(|_| chi * (r.f() - 0.5));
                    let t = std::array::from_fn(|_| chi * (r.f() - 0.5));
                    let a = std::array::from_fn(|_| chi * (r.f() - 0.5));
                    if case % 9 == 0 && s == 1 {
                        Sums::default()
                    } else {
                        Sums { chi, v, t, a }
                    }
                })
            });
            let fill_acc = |s: usize, acc: &mut ScatterAcc| {
                for l in 0..LANES {
                    let x = &sums[s][l];
                    let planes = [
                        x.chi, x.v[0], x.v[1], x.v[2], x.t[0], x.t[1], x.t[2], x.a[0], x.a[1], x.a[2],
                    ];
                    for (c, v) in planes.into_iter().enumerate() {
                        acc[c][l] = v;
                    }
                }
                (0..LANES).any(|l| acc[0][l] > 0.0)
            };
            let ve = [&v_e[0], &v_e[1], &v_e[2]];
            for vector in [true, false] {
                let got = avx2(|simd| {
                    let simd = if vector { simd } else { None };
                    combine_group(simd, &fin, &forces, &active, ve, &fill, fill_acc)
                });
                for l in 0..LANES {
                    let want = if fill[l] > 0.0 {
                        fin.element(&forces, &active, [v_e[0][l], v_e[1][l], v_e[2][l]], |s| sums[s][l])
                    } else {
                        None
                    };
                    let lane = got
                        .as_ref()
                        .filter(|g| g.on[l])
                        .map(|g| ([0, 1, 2].map(|q| g.d[q][l]), g.hp[l]));
                    match (want, lane) {
                        (None, None) => {}
                        (Some((wd, whp)), Some((gd, ghp))) => {
                            let scale = 1.0 + wd.iter().fold(0.0f32, |m, x| m.max(x.abs()));
                            for q in 0..3 {
                                assert!(
                                    (gd[q] - wd[q]).abs() <= 1e-5 * scale,
                                    "case {case} lane {l} axis {q} ({mode:?}, vector {vector}): {} vs {}",
                                    gd[q],
                                    wd[q]
                                );
                            }
                            assert!((ghp - whp).abs() <= 1e-5 * (1.0 + whp), "case {case} lane {l}: hp");
                        }
                        (w, g) => panic!("case {case} lane {l}: reached {} vs {}", w.is_some(), g.is_some()),
                    }
                }
            }
        }
    }
}
