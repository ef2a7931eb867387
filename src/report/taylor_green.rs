//! 2D Taylor–Green vortex (the set-up of `tests/lbm_taylor_green.rs`) in a fully periodic N × N × 1 box:
//! `u = U0 (−cos kx sin ky, sin kx cos ky) e^{−2νk²t}`, `k = 2π/N`, with the matching pressure. The amplitude of
//! the mode is fitted over 1.5 e-folding times after a short transient; the error is the relative difference of
//! the fitted rate from 2νk².
//!
//! Diffusive scaling: τ = 0.8 and `U0 = 1.28/N` (Re = U0 N/ν = 12.8, Mach 0.14 at N = 16), so one physical
//! problem is refined and both the lattice and the compressibility errors fall as N⁻².

use super::{Case, Measured, Spec};
use crate::lbm::{Collision, LbmConfig, LbmSolver};
use crate::par::Par;
use std::f64::consts::PI;

/// The error measure.
pub const METRIC: &str = "|fitted amplitude decay rate / 2νk² − 1|";

/// For `accuracy.md`.
pub const DESCRIPTION: &str = "Periodic N × N × 1 box, τ = 0.8, U0 = 1.28/N (diffusive scaling: Reynolds number \
12.8 at every N), initial state at equilibrium with the matching pressure. The mode amplitude is projected at \
t1 = T/5 and t2 = t1 + 1.5 T (T = 1/(2νk²)); the error is the relative difference of the fitted rate from 2νk². \
`rate_err_signed` is the same difference with its sign (an error that changes sign between rungs gives a \
spuriously high observed order); `field_l2` is the relative L2 error of the velocity field against the analytic field at t2. LES: Smagorinsky \
C_s = 0.1 on BGK (its eddy viscosity is counted as error: the reference is the laminar decay). U0 falls with N, \
so past the quick ladder (N > 64) the error meets the f32 rounding floor and stops falling: the orders there are \
not convergence orders.";

/// Solver variants.
pub const VARIANTS: [&str; 3] = ["BGK", "TRT", "BGK+LES"];

const TAU: f32 = 0.8;

/// N = 16, 32, 64 (quick); up to 256 otherwise.
pub fn ladder(quick: bool) -> Vec<Spec> {
    let res: &[usize] = if quick { &[16, 32, 64] } else { &[16, 32, 64, 128, 256] };
    Spec::grid(Case::TaylorGreen, &VARIANTS, res)
}

/// Projection of the velocity onto the Taylor–Green mode (its amplitude).
fn amplitude(s: &LbmSolver, n: usize) -> f64 {
    let k = 2.0 * PI / n as f64;
    let (mut num, mut den) = (0.0, 0.0);
    for y in 0..n {
        for x in 0..n {
            let (px, py) = (x as f64 + 0.5, y as f64 + 0.5);
            let mx = -(k * px).cos() * (k * py).sin();
            let my = (k * px).sin() * (k * py).cos();
            let m = s.moments(x, y, 0);
            num += m.u[0] as f64 * mx + m.u[1] as f64 * my;
            den += mx * mx + my * my;
        }
    }
    num / den
}

/// Relative L2 error of the velocity field against the analytic one.
fn field_error(s: &LbmSolver, n: usize, u0: f64, nu: f64) -> f64 {
    let k = 2.0 * PI / n as f64;
    let a = u0 * (-2.0 * nu * k * k * s.time() as f64).exp();
    let (mut num, mut den) = (0.0, 0.0);
    for y in 0..n {
        for x in 0..n {
            let (px, py) = (x as f64 + 0.5, y as f64 + 0.5);
            let ex = -a * (k * px).cos() * (k * py).sin();
            let ey = a * (k * px).sin() * (k * py).cos();
            let m = s.moments(x, y, 0);
            num += (m.u[0] as f64 - ex).powi(2) + (m.u[1] as f64 - ey).powi(2) + (m.u[2] as f64).powi(2);
            den += ex * ex + ey * ey;
        }
    }
    (num / den).sqrt()
}

/// Run one decay and fit its rate.
///
/// # Errors
/// An unknown variant, a resolution below 4, a solver configuration error or a non-finite state.
pub fn measure(spec: &Spec, par: &Par) -> anyhow::Result<Measured> {
    let n = spec.resolution;
    if n < 4 {
        anyhow::bail!("taylor_green: resolution must be at least 4 cells");
    }
    let collision = match spec.variant {
        "BGK" => Collision::bgk(TAU),
        "TRT" => Collision::trt(TAU),
        "BGK+LES" => Collision::bgk(TAU).with_les(0.1),
        v => anyhow::bail!("taylor_green: unknown variant `{v}`; known: {}", VARIANTS.join(", ")),
    };
    let u0 = 1.28 / n as f64;
    let nu = collision.viscosity() as f64;
    let k = 2.0 * PI / n as f64;
    let expected = 2.0 * nu * k * k;
    let mut cfg = LbmConfig::periodic([n, n, 1], TAU);
    cfg.collision = collision;
    let mut s = LbmSolver::new(cfg)?;
    s.initialise(|x, y, _| {
        let (px, py) = (x as f64 + 0.5, y as f64 + 0.5);
        let p = -u0 * u0 / 4.0 * ((2.0 * k * px).cos() + (2.0 * k * py).cos());
        let ux = -u0 * (k * px).cos() * (k * py).sin();
        let uy = u0 * (k * px).sin() * (k * py).cos();
        ((1.0 + 3.0 * p) as f32, [ux as f32, uy as f32, 0.0])
    });
    let e_fold = (1.0 / expected).round().max(1.0) as u64;
    let (t1, t2) = (e_fold / 5, e_fold / 5 + 3 * e_fold / 2);
    while s.time() < t1 {
        s.step(par);
    }
    let a1 = amplitude(&s, n);
    while s.time() < t2 {
        s.step(par);
    }
    let a2 = amplitude(&s, n);
    if s.first_non_finite().is_some() || !(a1 > 0.0 && a2 > 0.0) {
        let reason = format!("non-finite or vanished mode after {} steps", s.time());
        return Ok(Measured::stopped(reason, s.time(), s.bytes_allocated()));
    }
    let rate = (a1 / a2).ln() / (t2 - t1) as f64;
    Ok(Measured {
        error: (rate / expected - 1.0).abs(),
        extra: vec![
            ("rate_err_signed", rate / expected - 1.0),
            ("field_l2", field_error(&s, n, u0, nu)),
        ],
        steps: s.time(),
        bytes: s.bytes_allocated(),
        note: String::new(),
        profile: Vec::new(),
    })
}
