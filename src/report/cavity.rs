//! 2D lid-driven cavity at Re 100 (`Cavity::two_d`, the set-up of `tests/lbm_cavity.rs`), run to steady state;
//! the u-velocity on the vertical centre line is interpolated (cubic, walls included) to the 15 interior points
//! of Ghia, Ghia & Shin 1982, Table I (`data/ghia1982_re100_u.csv`).
//!
//! Ghia's own solution (129² multigrid) has an error of the order of the finer lattices' differences, so the
//! error against it levels off; `max_vs_finest` (the same points against the finest run of the variant) shows
//! the convergence itself.

use super::{Case, Measured, Row, Spec};
use crate::lbm::LbmSolver;
use crate::metrics::linf;
use crate::par::Par;
use crate::scene::Cavity;

/// The error measure.
pub const METRIC: &str = "max |u − u_Ghia| / U at Ghia's 15 interior centre-line points";

/// For `accuracy.md`.
pub const DESCRIPTION: &str = "2D cavity n × n × 1 (periodic z), lid speed 0.1 (lattice), τ from Re = 100, run \
until the centre-line profile changes by less than 1e-6 U per 250 steps. Error: largest difference from Ghia, \
Ghia & Shin 1982 (Table I) at their 15 interior points, cubic interpolation of the lattice profile with the wall \
values. `rms_vs_ghia`: the RMS of the same differences; `max_vs_finest`: the largest difference at the same points \
from the finest run of the same variant (convergence without Ghia's own error).";

/// Solver variants.
pub const VARIANTS: [&str; 2] = ["TRT", "BGK"];

/// Ghia et al. 1982, Re = 100, `y,u` rows.
const GHIA: &str = include_str!("../../data/ghia1982_re100_u.csv");
const CHECK_EVERY: u64 = 250;
const STEADY: f64 = 1e-6;

/// n = 16, 32, 64 (quick); up to 128 otherwise.
pub fn ladder(quick: bool) -> Vec<Spec> {
    let res: &[usize] = if quick { &[16, 32, 64] } else { &[16, 32, 64, 128] };
    Spec::grid(Case::Cavity, &VARIANTS, res)
}

/// Ghia's interior (y, u/U) points.
pub fn ghia_points() -> Vec<(f64, f64)> {
    GHIA.lines()
        .map(str::trim)
        .filter(|l| !l.is_empty() && !l.starts_with('#') && !l.starts_with("y,"))
        .filter_map(|l| {
            let v: Vec<f64> = l.split(',').filter_map(|x| x.trim().parse().ok()).collect();
            (v.len() == 2).then(|| (v[0], v[1]))
        })
        .filter(|&(y, _)| y > 0.0 && y < 1.0)
        .collect()
}

/// u_x/U on the vertical centre line (mean of the two middle columns for even n).
fn centre_line(s: &LbmSolver, n: usize, lid: f64) -> Vec<f64> {
    (0..n)
        .map(|y| {
            let u = if n % 2 == 0 {
                0.5 * (s.moments(n / 2 - 1, y, 0).u[0] as f64 + s.moments(n / 2, y, 0).u[0] as f64)
            } else {
                s.moments(n / 2, y, 0).u[0] as f64
            };
            u / lid
        })
        .collect()
}

/// Cubic (4-point Lagrange) interpolation at `t` of the profile with its wall values (0 at y = 0, 1 at y = 1).
fn interpolate(u: &[f64], t: f64) -> f64 {
    let n = u.len() as f64;
    let mut ys = vec![0.0];
    ys.extend((0..u.len()).map(|j| (j as f64 + 0.5) / n));
    ys.push(1.0);
    let mut us = vec![0.0];
    us.extend(u);
    us.push(1.0);
    let i = ys.iter().position(|&v| v >= t).unwrap_or(ys.len() - 1).max(1) - 1;
    let lo = i.saturating_sub(1).min(ys.len() - 4);
    (lo..lo + 4)
        .map(|a| {
            let w: f64 = (lo..lo + 4)
                .filter(|&b| b != a)
                .map(|b| (t - ys[b]) / (ys[a] - ys[b]))
                .product();
            w * us[a]
        })
        .sum()
}

/// Run one cavity to steady state.
///
/// # Errors
/// An unknown variant, a resolution below 4, a units or solver error, or a non-finite state.
pub fn measure(spec: &Spec, par: &Par) -> anyhow::Result<Measured> {
    let n = spec.resolution;
    if n < 4 {
        anyhow::bail!("cavity: resolution must be at least 4 cells");
    }
    let mut cavity = Cavity::two_d(n, 100.0);
    cavity.trt = match spec.variant {
        "TRT" => true,
        "BGK" => false,
        v => anyhow::bail!("cavity: unknown variant `{v}`; known: {}", VARIANTS.join(", ")),
    };
    let units = cavity.units()?;
    let lid = units.max_speed;
    let mut s = cavity.solver().map_err(anyhow::Error::msg)?;
    let max_steps = 1000 * n as u64 + 20_000;
    let mut last = centre_line(&s, n, lid);
    let mut note = String::new();
    loop {
        for _ in 0..CHECK_EVERY {
            s.step(par);
        }
        let now = centre_line(&s, n, lid);
        let change = linf(&now, &last);
        last = now;
        if !change.is_finite() {
            let reason = format!("non-finite velocity after {} steps", s.time());
            return Ok(Measured::stopped(reason, s.time(), s.bytes_allocated()));
        }
        if change < STEADY {
            break;
        }
        if s.time() >= max_steps {
            note = format!("not steady after {} steps (last change {change:.2e} U)", s.time());
            break;
        }
    }
    let ghia = ghia_points();
    let profile: Vec<f64> = ghia.iter().map(|&(y, _)| interpolate(&last, y)).collect();
    let diffs: Vec<f64> = profile.iter().zip(&ghia).map(|(u, g)| u - g.1).collect();
    let max = diffs.iter().fold(0.0f64, |m, d| m.max(d.abs()));
    let rms = (diffs.iter().map(|d| d * d).sum::<f64>() / diffs.len().max(1) as f64).sqrt();
    Ok(Measured {
        error: max,
        extra: vec![("rms_vs_ghia", rms)],
        steps: s.time(),
        bytes: s.bytes_allocated(),
        note,
        profile,
    })
}

/// Add `max_vs_finest` to every cavity row but the finest of its variant (`profiles[i]` belongs to `rows[i]`).
pub(crate) fn finish(rows: &mut [Row], profiles: &[Vec<f64>]) {
    for variant in VARIANTS {
        let of_variant = |r: &Row| r.case == Case::Cavity.name() && r.variant == variant;
        let finest = (0..rows.len())
            .filter(|&i| of_variant(&rows[i]) && !profiles[i].is_empty() && profiles[i].iter().all(|v| v.is_finite()))
            .max_by_key(|&i| rows[i].resolution);
        let Some(f) = finest else { continue };
        for i in 0..rows.len() {
            if i != f && of_variant(&rows[i]) && profiles[i].len() == profiles[f].len() {
                let d = linf(&profiles[i], &profiles[f]);
                rows[i].extra.push(("max_vs_finest", d));
            }
        }
    }
}
