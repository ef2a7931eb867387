//! 2D Taylor–Green vortex in a fully periodic one-cell-thick box.
//!
//! `u = U0 (−cos kx sin ky, sin kx cos ky) e^{−2νk²t}`, `k = 2π/N`, with the
//! matching pressure `p = −ρ0 U0²/4 (cos 2kx + cos 2ky)` (`ρ = ρ0 + 3p`,
//! c_s² = 1/3). The nonlinear term is balanced by the pressure, so the
//! amplitude decays exactly as `e^{−2νk²t}` in incompressible flow. Cell `x`
//! sits at position `x + 0.5` in the formulas (any shift works in a periodic
//! box, as long as velocity and density use the same one).

use detailflow::lbm::{Collision, LbmConfig, LbmSolver};
use detailflow::par::Par;
use std::f64::consts::PI;

const N: usize = 64;
const U0: f64 = 0.02;

/// Relative L2 difference between the simulated velocity field and the
/// analytic one at the solver's current time.
fn field_error(s: &LbmSolver, nu: f64) -> f64 {
    let k = 2.0 * PI / N as f64;
    let a = U0 * (-2.0 * nu * k * k * s.time() as f64).exp();
    let (mut num, mut den) = (0.0, 0.0);
    for y in 0..N {
        for x in 0..N {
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

/// Projection of the velocity field onto the Taylor–Green mode (its current
/// amplitude) and the kinetic energy `½ Σ ρ|u|²`.
fn amplitude_and_energy(s: &LbmSolver) -> (f64, f64) {
    let k = 2.0 * PI / N as f64;
    let (mut num, mut den, mut energy) = (0.0, 0.0, 0.0);
    for y in 0..N {
        for x in 0..N {
            let (px, py) = (x as f64 + 0.5, y as f64 + 0.5);
            let mx = -(k * px).cos() * (k * py).sin();
            let my = (k * px).sin() * (k * py).cos();
            let m = s.moments(x, y, 0);
            let (ux, uy) = (m.u[0] as f64, m.u[1] as f64);
            num += ux * mx + uy * my;
            den += mx * mx + my * my;
            energy += 0.5 * m.rho as f64 * (ux * ux + uy * uy);
        }
    }
    (num / den, energy)
}

struct Decay {
    /// Rate fitted from the mode amplitude.
    amplitude_rate: f64,
    /// Rate fitted from the kinetic energy (half the energy's decay rate).
    energy_rate: f64,
    /// 2νk².
    expected: f64,
    /// Relative L2 error of the velocity field against the analytic one at the end of the fit window.
    field_error: f64,
}

fn decay(collision: Collision) -> Decay {
    let tau = collision.tau as f64;
    let nu = (tau - 0.5) / 3.0;
    let k = 2.0 * PI / N as f64;
    let expected = 2.0 * nu * k * k;
    let mut cfg = LbmConfig::periodic([N, N, 1], collision.tau);
    cfg.collision = collision;
    let mut s = LbmSolver::new(cfg).unwrap();
    s.initialise(|x, y, _| {
        let (px, py) = (x as f64 + 0.5, y as f64 + 0.5);
        let p = -U0 * U0 / 4.0 * ((2.0 * k * px).cos() + (2.0 * k * py).cos());
        let rho = 1.0 + 3.0 * p;
        let ux = -U0 * (k * px).cos() * (k * py).sin();
        let uy = U0 * (k * px).sin() * (k * py).cos();
        (rho as f32, [ux as f32, uy as f32, 0.0])
    });
    let par = Par::threads(2).unwrap();
    // Fit window: after a short transient (the initial state has no
    // non-equilibrium part), over about one and a half e-folding times.
    let e_fold = (1.0 / expected).round() as u64;
    let (t1, t2) = (e_fold / 5, e_fold / 5 + 3 * e_fold / 2);
    let at = |t: u64, s: &mut LbmSolver| {
        while s.time() < t {
            s.step(&par);
        }
        amplitude_and_energy(s)
    };
    let (a1, e1) = at(t1, &mut s);
    let (a2, e2) = at(t2, &mut s);
    assert!(s.first_non_finite().is_none(), "{collision:?}: non-finite state");
    let dt = (t2 - t1) as f64;
    Decay {
        amplitude_rate: (a1 / a2).ln() / dt,
        energy_rate: (e1 / e2).ln() / (2.0 * dt),
        expected,
        field_error: field_error(&s, nu),
    }
}

/// Tolerances: the fitted rates within 1 % of 2νk² (amplitude and energy
/// fits), and the velocity field at the end of the window within 1 %
/// (relative L2) of the analytic field.
///
/// Measured at N = 64, U0 = 0.02 (rate error relative to 2νk², field error):
/// BGK τ = 0.6, 0.8, 1.0: −0.007 %, +0.022 %, +0.073 %; 1.4e-3, 1.4e-3, 1.2e-3.
/// TRT τ = 0.6, 0.8, 1.0: −0.066 %, −0.010 %, +0.093 %; 3.9e-4, 8.3e-4, 1.6e-3.
fn check(name: &str, collision: Collision) {
    let tol = 0.01;
    let d = decay(collision);
    let ra = d.amplitude_rate / d.expected - 1.0;
    let re = d.energy_rate / d.expected - 1.0;
    eprintln!(
        "{name} tau={}: 2 nu k^2 = {:.6e}, amplitude rate {:.6e} ({:+.3e} rel), energy rate {:.6e} ({:+.3e} rel), field L2 error {:.3e}",
        collision.tau, d.expected, d.amplitude_rate, ra, d.energy_rate, re, d.field_error
    );
    assert!(
        d.field_error < tol,
        "{name}, tau = {}: velocity field differs from the analytic one by {:.3e} (relative L2), tolerance 1e-2",
        collision.tau,
        d.field_error
    );
    assert!(
        ra.abs() < tol,
        "{name}, tau = {}: amplitude decay rate {:.5e} differs from 2 nu k^2 = {:.5e} by {:+.3} %, tolerance 1 %",
        collision.tau,
        d.amplitude_rate,
        d.expected,
        100.0 * ra
    );
    assert!(
        re.abs() < tol,
        "{name}, tau = {}: energy decay rate / 2 = {:.5e} differs from 2 nu k^2 = {:.5e} by {:+.3} %, tolerance 1 %",
        collision.tau,
        d.energy_rate,
        d.expected,
        100.0 * re
    );
}

#[test]
fn bgk_decay_rate_matches_viscosity() {
    for tau in [0.6f32, 0.8, 1.0] {
        check("BGK", Collision::bgk(tau));
    }
}

#[test]
fn trt_decay_rate_matches_viscosity() {
    for tau in [0.6f32, 0.8, 1.0] {
        check("TRT", Collision::trt(tau));
    }
}
