//! The surge front of a liquid spreading along +x over a row of columns,
//! shared by the lattice dam break (`scene::dam_break::DamBreak::front`) and
//! the particle one (`sph::surge_front`), so both solvers are held to
//! Martin & Moyce 1952 by one definition.
//!
//! Column `k` spans `[x0 + k w, x0 + (k + 1) w)` and holds liquid `t_k` thick
//! (its liquid volume over its floor area). With `k` the furthest column
//! whose thickness reaches `t*` (half a resolution length), the front is
//! where the thickness, linear between the column centres `c_k` and
//! `c_{k+1}`, falls to `t*`: `c_k + w (t_k − t*) / (t_k − t_{k+1})`, in
//! `[c_k, c_{k+1})`. This is exact where the thickness thins linearly over
//! the two columns (their means lie on the line) and reads up to half a
//! column ahead of a front that ends abruptly: a block of full columns ending
//! at a column face reads `w (1/2 − t*/t_k)` beyond it (test below; an
//! undisturbed dam-break column of 16 columns reads Z = 1.03). The far edge
//! `c_k + w/2` of column `k`, which an earlier version took, is exact for
//! that abrupt front and reads up to half a column ahead of a thinning one.
//! Either way the front is known to about half a column (2 % of Z = 1.5 at
//! 16 columns per column width a); the dam-break tests quote both readings.

/// Front (in the units of `x0` and `width`) over columns `0..n` of `width`
/// from `x0`, column `k` holding `thickness(k)`; `need` is the thickness
/// that counts as liquid. `x0` when no column reaches `need`.
pub fn column_front(n: usize, x0: f64, width: f64, need: f64, thickness: impl Fn(usize) -> f64) -> f64 {
    let Some(k) = (0..n).rev().find(|&k| thickness(k) >= need) else {
        return x0;
    };
    let (t0, t1) = (thickness(k), if k + 1 < n { thickness(k + 1) } else { 0.0 });
    let s = ((t0 - need) / (t0 - t1)).clamp(0.0, 1.0);
    x0 + width * (k as f64 + 0.5 + s.min(1.0 - f64::EPSILON))
}

#[cfg(test)]
mod tests {
    use super::column_front;

    #[test]
    fn the_front_is_where_the_thickness_falls_to_the_threshold() {
        // thickness 2, 2, 1, 0.25, 0, 0.3 (a lone drop ahead): 0.5 is crossed two thirds of the way from
        // centre 2 to centre 3
        let t = [2.0, 2.0, 1.0, 0.25, 0.0, 0.3];
        let f = column_front(t.len(), 0.0, 1.0, 0.5, |k| t[k]);
        assert!((f - (2.5 + 2.0 / 3.0)).abs() < 1e-12, "front {f}");
        // the last column reaching the threshold: its next neighbour counts as empty
        let f = column_front(3, 10.0, 2.0, 0.5, |k| t[k]);
        assert!((f - (10.0 + 2.0 * (2.5 + 0.5))).abs() < 1e-12, "front {f}");
        // exactly at the threshold: the column's centre
        let f = column_front(4, 0.0, 1.0, 1.0, |k| t[k]);
        assert!((f - 2.5).abs() < 1e-12, "front {f}");
        assert_eq!(column_front(4, 7.0, 1.0, 5.0, |k| t[k]), 7.0);
    }

    #[test]
    fn an_abrupt_front_reads_up_to_half_a_column_ahead() {
        // 16 full columns 32 thick, then nothing: the threshold 0.5 is crossed 31.5/32 of the way to the next centre
        let f = column_front(20, 0.0, 1.0, 0.5, |k| if k < 16 { 32.0 } else { 0.0 });
        assert!((f - (15.5 + 31.5 / 32.0)).abs() < 1e-12, "front {f}");
        // a linear thinning is read exactly: thickness 10 − 2 (x − 0.5) at the centres crosses 0.5 at x = 5.25
        let f = column_front(20, 0.0, 1.0, 0.5, |k| (10.0 - 2.0 * k as f64).max(0.0));
        assert!((f - 5.25).abs() < 1e-12, "front {f}");
    }
}
