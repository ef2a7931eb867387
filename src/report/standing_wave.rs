//! Standing gravity wave on the free-surface LBM (the set-up of `tests/lbm_free_surface.rs`): a periodic channel
//! of one wavelength L, depth h = L/2, amplitude L/64, surface η = h + A cos(kx). The period from the zero
//! crossings of the liquid-column difference between x = 0 and x = L/2 over about 3.5 periods is compared with
//! linear theory, ω² = g k tanh(k h).
//!
//! Acoustic scaling: g = 0.0128/L (lattice), so the wave speed √(gL) in lattice units and the steps per period
//! ∝ L; τ = 0.51 with Smagorinsky LES (C_s = 0.1) as in the engine's free-surface scenes.

use super::{Case, Measured, Spec};
use crate::lbm::{Collision, Face, FreeSurfaceConfig, LbmConfig, LbmSolver, Phase};
use crate::par::Par;

/// The error measure.
pub const METRIC: &str = "|measured period / (2π/ω) − 1|, ω² = g k tanh(k h)";

/// For `accuracy.md`.
pub const DESCRIPTION: &str = "Periodic channel L × (L/2 + L/8) × 1 cells, walls at top and bottom, still depth \
h = L/2, initial surface h + (L/64) cos(kx) at rest, g = 0.0128/L (lattice; 1e-4 at L = 128), τ = 0.51 with \
Smagorinsky C_s = 0.1, run for 3.8 periods. The period is twice the mean spacing of the zero crossings of the \
difference of the liquid columns at x = 0 and x = L/2. Error: relative difference from linear theory. At L = 32 \
the amplitude would be half a cell, which the cell-wise initial phase cannot represent (the run starts flat and \
does not oscillate), so the ladder starts at L = 64 (one cell). TRT uses the magic Λ = 3/16, which at τ = 0.51 \
puts the antisymmetric relaxation time at 0.5 + Λ/(τ − ½) = 19.25.";

/// Solver variants.
pub const VARIANTS: [&str; 2] = ["BGK+LES", "TRT+LES"];

/// L = 64, 128 (quick); up to 256 otherwise. L = 32 is left out: its amplitude of half a cell cannot be set by
/// the cell-wise initial phase, so it starts flat and does not oscillate.
pub fn ladder(quick: bool) -> Vec<Spec> {
    let res: &[usize] = if quick { &[64, 128] } else { &[64, 128, 256] };
    Spec::grid(Case::StandingWave, &VARIANTS, res)
}

/// Run one wave and measure its period.
///
/// # Errors
/// An unknown variant, a resolution below 16, a solver error, a non-finite state or a wave that does not
/// oscillate.
pub fn measure(spec: &Spec, par: &Par) -> anyhow::Result<Measured> {
    let l = spec.resolution;
    if l < 16 {
        anyhow::bail!("standing_wave: resolution must be at least 16 cells per wavelength");
    }
    let collision = match spec.variant {
        "BGK+LES" => Collision::bgk(0.51).with_les(0.1),
        "TRT+LES" => Collision::trt(0.51).with_les(0.1),
        v => anyhow::bail!("standing_wave: unknown variant `{v}`; known: {}", VARIANTS.join(", ")),
    };
    let h = l / 2;
    let ny = h + l / 8;
    let g = 0.0128 / l as f32;
    let amp = l as f32 / 64.0;
    let k = 2.0 * std::f64::consts::PI / l as f64;
    let cfg = LbmConfig {
        size: [l, ny, 1],
        faces: [[Face::Periodic; 2], [Face::Wall; 2], [Face::Periodic; 2]],
        collision,
        body_force: [0.0, -g, 0.0],
        force_field: false,
    };
    let mut s = LbmSolver::new(cfg)?;
    let kf = k as f32;
    s.enable_free_surface(FreeSurfaceConfig::default(), |x, y, _| {
        if (y as f32 + 0.5) < h as f32 + amp * (kf * (x as f32 + 0.5)).cos() {
            Phase::Liquid
        } else {
            Phase::Gas
        }
    });
    let period = 2.0 * std::f64::consts::PI / (g as f64 * k * (k * h as f64).tanh()).sqrt();
    let column = |s: &LbmSolver, x: usize| -> f64 { (0..ny).map(|y| s.fill(x, y, 0) as f64).sum() };
    let diff = |s: &LbmSolver| column(s, 0) - column(s, l / 2);
    let mut prev = diff(&s);
    let mut crossings = Vec::new();
    let steps = (3.8 * period) as u64;
    for t in 1..=steps {
        s.step(par);
        let d = diff(&s);
        if (d > 0.0) != (prev > 0.0) {
            crossings.push(t as f64 - 1.0 + prev / (prev - d));
        }
        prev = d;
        if (t % 500 == 0 || t == steps) && s.first_non_finite().is_some() {
            let reason = format!("non-finite state at step {t}");
            return Ok(Measured::stopped(reason, t, s.bytes_allocated()));
        }
    }
    let n = crossings.len();
    if n < 3 {
        let reason = format!("only {n} zero crossings in {steps} steps: the wave did not oscillate");
        return Ok(Measured::stopped(reason, steps, s.bytes_allocated()));
    }
    let measured = 2.0 * (crossings[n - 1] - crossings[0]) / (n - 1) as f64;
    Ok(Measured {
        error: (measured / period - 1.0).abs(),
        extra: vec![("period_steps", measured), ("theory_steps", period)],
        steps: s.time(),
        bytes: s.bytes_allocated(),
        note: String::new(),
        profile: Vec::new(),
    })
}
