//! Plane Poiseuille flow (the set-up of `tests/lbm_poiseuille.rs`): x and z periodic, half-way bounce-back walls
//! on both y faces, a uniform force along x, run to steady state; relative L2 error of the profile against
//! `u(y') = F / (2ν) · y' (H − y')`, `y' = y + ½`.
//!
//! Diffusive scaling: τ = 1 and the centre-line speed u_c = 0.03 are kept, so `F = 8 ν u_c / H²`. BGK leaves a
//! wall slip of second order in 1/H; TRT with Λ = 3/16 puts the wall exactly half-way, so its error is f32
//! rounding of the per-step force increment, which grows like H².

use super::{Case, Measured, Spec};
use crate::lbm::{Collision, Face, ForcingScheme, LbmConfig, LbmSolver};
use crate::metrics::{l2_relative, linf};
use crate::par::Par;

/// The error measure.
pub const METRIC: &str = "relative L2 error of the steady u_x(y) against the analytic parabola";

/// For `accuracy.md`.
pub const DESCRIPTION: &str = "Body-force-driven channel, 4 × H × 1 cells, periodic x and z, half-way bounce-back \
walls, τ = 1, centre-line speed 0.03 (diffusive scaling, F = 8νu_c/H²), Guo forcing, f32 populations, run until \
the profile changes by less than 1e-7 u_c per 200 steps. Error: relative L2 of the profile against the analytic \
parabola. TRT with Λ = 3/16 is exact in exact arithmetic: its error is the f32 rounding floor, which grows with \
H, so its observed order is not a convergence order. BGK's slip error falls towards the same floor, so on the \
full ladder its last order (H = 32 to 64) is not clean either.";

/// Solver variants.
pub const VARIANTS: [&str; 2] = ["BGK", "TRT"];

const TAU: f32 = 1.0;
const CENTRE_SPEED: f64 = 0.03;
const CHECK_EVERY: u64 = 200;
const STEADY_REL: f64 = 1e-7;

/// H = 8, 16, 32 (quick); up to 64 otherwise.
pub fn ladder(quick: bool) -> Vec<Spec> {
    let res: &[usize] = if quick { &[8, 16, 32] } else { &[8, 16, 32, 64] };
    Spec::grid(Case::Poiseuille, &VARIANTS, res)
}

/// Run one channel to steady state.
///
/// # Errors
/// An unknown variant, a zero resolution, a solver configuration error or a non-finite state.
pub fn measure(spec: &Spec, par: &Par) -> anyhow::Result<Measured> {
    let h = spec.resolution;
    if h == 0 {
        anyhow::bail!("poiseuille: resolution must be at least 1 cell");
    }
    let collision = match spec.variant {
        "BGK" => Collision::bgk(TAU),
        "TRT" => Collision::trt(TAU),
        v => anyhow::bail!("poiseuille: unknown variant `{v}`; known: {}", VARIANTS.join(", ")),
    }
    .with_forcing(ForcingScheme::Guo);
    let nu = collision.viscosity() as f64;
    let force = 8.0 * nu * CENTRE_SPEED / (h * h) as f64;
    let mut cfg = LbmConfig::periodic([4, h, 1], TAU);
    cfg.faces[1] = [Face::Wall, Face::Wall];
    cfg.collision = collision;
    cfg.body_force = [force as f32, 0.0, 0.0];
    let mut s = LbmSolver::new(cfg)?;
    // the slowest mode decays with time constant H²/(π²ν): 16 of them bring it below 1e-7
    let max_steps = (16.0 * (h * h) as f64 / (std::f64::consts::PI.powi(2) * nu)) as u64 + 20 * CHECK_EVERY;
    let sample = |s: &LbmSolver| -> Vec<f64> { (0..h).map(|y| s.moments(0, y, 0).u[0] as f64).collect() };
    let mut last = sample(&s);
    let mut note = String::new();
    loop {
        for _ in 0..CHECK_EVERY {
            s.step(par);
        }
        let now = sample(&s);
        let change = linf(&now, &last);
        last = now;
        if !change.is_finite() {
            let reason = format!("non-finite velocity after {} steps", s.time());
            return Ok(Measured::stopped(reason, s.time(), s.bytes_allocated()));
        }
        if change < STEADY_REL * CENTRE_SPEED {
            break;
        }
        if s.time() >= max_steps {
            note = format!("not steady after {} steps (last change {change:.2e})", s.time());
            break;
        }
    }
    let exact: Vec<f64> = (0..h)
        .map(|y| {
            let yp = y as f64 + 0.5;
            force / (2.0 * nu) * yp * (h as f64 - yp)
        })
        .collect();
    Ok(Measured {
        error: l2_relative(&last, &exact),
        extra: Vec::new(),
        steps: s.time(),
        bytes: s.bytes_allocated(),
        note,
        profile: Vec::new(),
    })
}
