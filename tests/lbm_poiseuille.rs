//! Body-force-driven plane Poiseuille flow against the analytic parabola.
//!
//! Channel: x and z periodic, half-way bounce-back walls on both y faces, a
//! uniform force density `F` along x. With the walls half a cell outside the
//! first and last nodes the width is `H = ny` and node `y` sits at
//! `y' = y + 0.5` from the lower wall; the steady profile is
//! `u(y') = F / (2 ρ ν) · y' (H − y')`, `ν = (τ − ½)/3`, ρ = 1.
//!
//! The profile is read with `LbmSolver::moments`, whose velocity includes
//! half the body force (the physical velocity under both forcing schemes).

use detailflow::lbm::{Collision, Face, ForcingScheme, LbmConfig, LbmSolver};
use detailflow::metrics::{l2_relative, linf};
use detailflow::par::Par;

/// Steps between two steady-state checks.
const CHECK_EVERY: u64 = 200;
/// Steady when `max_y |u_x(t) − u_x(t − CHECK_EVERY)|` falls below this
/// fraction of the centreline speed. The slowest mode decays with time
/// constant H²/(π²ν) ≤ 3100 steps here, so the remaining transient is then
/// below ~2e-6 of the centreline speed, far below every tolerance below.
const STEADY_REL: f64 = 1e-7;
/// Step cap: a run that is not steady by then fails its test.
const MAX_STEPS: u64 = 200_000;

struct Profile {
    /// Simulated `u_x(y)` (column x = 0, z = 0).
    sim: Vec<f64>,
    /// Analytic `u_x(y)`.
    exact: Vec<f64>,
    steps: u64,
}

/// Run a channel of width `h` to steady state and return its profile.
fn channel(h: usize, collision: Collision, centre_speed: f64) -> Profile {
    let nx = 4;
    let tau = collision.tau as f64;
    let nu = (tau - 0.5) / 3.0;
    // u_c = F H² / (8 ν)
    let force = 8.0 * nu * centre_speed / (h * h) as f64;
    let mut cfg = LbmConfig::periodic([nx, h, 1], collision.tau);
    cfg.faces[1] = [Face::Wall, Face::Wall];
    cfg.collision = collision;
    cfg.body_force = [force as f32, 0.0, 0.0];
    let mut s = LbmSolver::new(cfg).unwrap();
    s.initialise(|_, _, _| (1.0, [0.0; 3]));
    let par = Par::threads(2).unwrap();

    let sample = |s: &LbmSolver| -> Vec<f64> { (0..h).map(|y| s.moments(0, y, 0).u[0] as f64).collect() };
    let mut last = sample(&s);
    loop {
        for _ in 0..CHECK_EVERY {
            s.step(&par);
        }
        let now = sample(&s);
        let change = linf(&now, &last);
        last = now;
        if change < STEADY_REL * centre_speed {
            break;
        }
        assert!(
            s.time() < MAX_STEPS,
            "H = {h}, {collision:?}: not steady after {} steps (last change {change:.3e})",
            s.time()
        );
    }

    // Every column must carry the same profile (the flow is x-invariant).
    for x in 1..nx {
        for (y, &ux) in last.iter().enumerate() {
            let u = s.moments(x, y, 0).u;
            assert!(
                (u[0] as f64 - ux).abs() < 1e-6 * centre_speed && u[1].abs() < 1e-6 && u[2].abs() < 1e-6,
                "H = {h}: column {x} differs at y = {y}: {u:?} vs u_x = {ux}"
            );
        }
    }

    let exact = (0..h)
        .map(|y| {
            let yp = y as f64 + 0.5;
            force / (2.0 * nu) * yp * (h as f64 - yp)
        })
        .collect();
    Profile {
        sim: last,
        exact,
        steps: s.time(),
    }
}

/// TRT with the magic Λ = 3/16 puts the bounce-back wall exactly half-way, and
/// Guo forcing adds the force without a discrete-lattice error: in exact
/// arithmetic the parabola is reproduced exactly. What remains is f32
/// rounding of the per-step force increment (F/u_c = 8ν/H² ≈ 1e-3 here), a
/// few 1e-5 at H = 32 (measured 0.7–4.6e-5 for τ = 0.6, 0.8, 1.2).
/// Tolerance: relative L2 error < 1e-3.
#[test]
fn trt_guo_reproduces_the_parabola() {
    let tol = 1e-3;
    for tau in [0.6f32, 0.8, 1.2] {
        let p = channel(32, Collision::trt(tau).with_forcing(ForcingScheme::Guo), 0.05);
        let e = l2_relative(&p.sim, &p.exact);
        eprintln!("TRT+Guo tau={tau} H=32: L2 rel error {e:.3e} after {} steps", p.steps);
        assert!(
            e < tol,
            "TRT+Guo, tau = {tau}, H = 32: relative L2 error {e:.3e} exceeds the tolerance {tol:.0e}"
        );
    }
}

/// The velocity-shift scheme (paper eq. 8) with TRT. Its odd (momentum) part
/// is identical to Guo's; its even part differs only by a factor ω⁺/ω⁻ on the
/// `u_x F_x` term of Π_xx, which does not enter the x-momentum balance of a
/// channel. So it is exact here too up to f32 rounding, which is somewhat
/// larger than with Guo: measured relative L2 errors at H = 32 are 1.2e-4
/// (τ = 0.6), 7.4e-5 (τ = 0.8) and 2.1e-5 (τ = 1.2); the error grows like H²
/// (it is rounding of an increment F ∝ 1/H²) and changes erratically with τ
/// and u_c. Tolerance: relative L2 error < 3e-4, about 2.5× the largest
/// measured value (headroom for a different SIMD path rounding differently).
#[test]
fn trt_velocity_shift_reproduces_the_parabola() {
    let tol = 3e-4;
    for tau in [0.6f32, 0.8, 1.2] {
        let p = channel(32, Collision::trt(tau).with_forcing(ForcingScheme::VelocityShift), 0.05);
        let e = l2_relative(&p.sim, &p.exact);
        eprintln!("TRT+shift tau={tau} H=32: L2 rel error {e:.3e} after {} steps", p.steps);
        assert!(
            e < tol,
            "TRT+velocity shift, tau = {tau}, H = 32: relative L2 error {e:.3e} exceeds the tolerance {tol:.0e}"
        );
    }
}

/// Least-squares fit of `(u_sim − u_exact)/u_c = a + b · u_exact/u_c`: `a` is
/// a uniform slip, `b` a relative error of the force/viscosity balance.
fn fit_slip(p: &Profile, centre_speed: f64) -> (f64, f64) {
    let (mut n, mut sq, mut sqq, mut se, mut seq) = (0.0, 0.0, 0.0, 0.0, 0.0);
    for (u, x) in p.sim.iter().zip(&p.exact) {
        let (e, q) = ((u - x) / centre_speed, x / centre_speed);
        n += 1.0;
        sq += q;
        sqq += q * q;
        se += e;
        seq += e * q;
    }
    let det = n * sqq - sq * sq;
    ((sqq * se - sq * seq) / det, (n * seq - sq * se) / det)
}

/// BGK bounce-back leaves a τ-dependent wall slip, second order in the cell
/// size: with Λ = (τ − ½)² the steady solution is the exact parabola plus
/// `u_s = F (16 Λ − 3) / (24 ν)` (zero at the TRT magic Λ = 3/16). Under
/// diffusive scaling (fixed τ, centreline speed u_c = 0.03 fixed, so
/// F ∝ 1/H²) the relative error must fall as H⁻²: observed order
/// p = log2(e_H / e_2H) ≥ 1.8 between H = 8, 16 and 32.
///
/// τ = 1.0 (Λ = 1/4) is used: its slip is 3.3e-4 u_c at H = 32, well above
/// the f32 rounding floor of a few 1e-5 u_c seen at that width. At τ = 0.9
/// Λ = 0.16 is close to 3/16, the slip is only 1.4e-4 u_c at H = 32 and the
/// rounding floor spoils the observed order (1.91 with Guo, 1.52 with the
/// velocity shift between H = 16 and 32). With BGK at τ = 1 the two forcing
/// schemes coincide in exact arithmetic; both code paths are checked.
/// Measured: errors 7.13e-3, 1.78e-3, 4.45e-4, orders 2.01 and 2.00.
///
/// The fitted slip is also checked against `u_s` at H = 8 and 16 (tolerance
/// 1 % of u_s; measured agreement better than 0.1 %).
#[test]
fn bgk_converges_at_second_order() {
    let min_order = 1.8;
    let tau = 1.0f32;
    let centre_speed = 0.03;
    for scheme in [ForcingScheme::Guo, ForcingScheme::VelocityShift] {
        let mut errs = Vec::new();
        for h in [8usize, 16, 32] {
            let p = channel(h, Collision::bgk(tau).with_forcing(scheme), centre_speed);
            errs.push(l2_relative(&p.sim, &p.exact));
            let (slip, _) = fit_slip(&p, centre_speed);
            let lambda = (tau as f64 - 0.5).powi(2);
            let nu = (tau as f64 - 0.5) / 3.0;
            let force = 8.0 * nu * centre_speed / (h * h) as f64;
            let expected = force * (16.0 * lambda - 3.0) / (24.0 * nu) / centre_speed;
            eprintln!("BGK {scheme:?} tau={tau} H={h}: slip/u_c {slip:.5e}, analytic {expected:.5e}");
            if h <= 16 {
                assert!(
                    (slip - expected).abs() < 0.01 * expected.abs(),
                    "BGK {scheme:?}, tau = {tau}, H = {h}: wall slip {slip:.4e} u_c differs from the analytic \
                     {expected:.4e} u_c by more than the tolerance of 1 %"
                );
            }
        }
        let orders: Vec<f64> = errs.windows(2).map(|w| (w[0] / w[1]).log2()).collect();
        eprintln!("BGK {scheme:?} tau={tau}: errors {}, orders {orders:.3?}", sci(&errs));
        for (k, p) in orders.iter().enumerate() {
            assert!(
                *p >= min_order,
                "BGK {scheme:?}, tau = {tau}: observed order {p:.3} between H = {} and {} is below the required \
                 {min_order} (errors {})",
                8 << k,
                16 << k,
                sci(&errs)
            );
        }
    }
}

/// `[1.234e-3, ...]` for messages.
fn sci(v: &[f64]) -> String {
    let parts: Vec<String> = v.iter().map(|x| format!("{x:.3e}")).collect();
    format!("[{}]", parts.join(", "))
}
