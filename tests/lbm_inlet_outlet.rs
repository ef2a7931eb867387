//! Velocity inlet and pressure outlet: a plane channel fed through its −x
//! face and drained through its +x face must carry the inflow rate through
//! every cross-section and develop the Poiseuille profile downstream.

use detailflow::lbm::{Collision, Face, LbmConfig, LbmSolver};
use detailflow::par::Par;

const NX: usize = 64;
const H: usize = 16;
const U_IN: f32 = 0.04;

fn channel() -> LbmSolver {
    let cfg = LbmConfig {
        size: [NX, H, 1],
        faces: [
            [Face::Inflow([U_IN, 0.0, 0.0]), Face::Outflow],
            [Face::Wall, Face::Wall],
            [Face::Periodic; 2],
        ],
        collision: Collision::trt(0.8),
        body_force: [0.0; 3],
        force_field: false,
    };
    LbmSolver::new(cfg).unwrap()
}

/// Volume flux Σ_y ρ u_x through the section at `x`.
fn flux(s: &LbmSolver, x: usize) -> f64 {
    (0..H)
        .map(|y| {
            let m = s.moments(x, y, 0);
            (m.rho * m.u[0]) as f64
        })
        .sum()
}

#[test]
fn channel_carries_the_inflow_and_develops_poiseuille_flow() {
    let mut s = channel();
    let par = Par::threads(2).unwrap();
    // ν = 0.1, H = 16: viscous time H²/ν ≈ 2600 steps; run several of them.
    for _ in 0..12_000 {
        s.step(&par);
    }
    assert!(s.first_non_finite().is_none());
    let q_in = U_IN as f64 * H as f64;
    // Every section carries the inflow: within 2 % (equilibrium inlet at ρ = 1,
    // ρ varies by the pressure drop along the channel).
    for x in [4, 16, 32, 48, 60] {
        let q = flux(&s, x);
        eprintln!(
            "flux at x = {x}: {q:.5} (inflow {q_in:.5}, {:+.3} %)",
            100.0 * (q - q_in) / q_in
        );
        assert!(
            ((q - q_in) / q_in).abs() < 0.02,
            "flux at x = {x}: {q} vs inflow {q_in} (2 % band)"
        );
    }
    // Steady: the flux pattern no longer changes.
    let before: Vec<f64> = (0..NX).map(|x| flux(&s, x)).collect();
    for _ in 0..500 {
        s.step(&par);
    }
    let after: Vec<f64> = (0..NX).map(|x| flux(&s, x)).collect();
    let drift = before
        .iter()
        .zip(&after)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    assert!(drift < 1e-4 * q_in, "flux still changing by {drift}");
    // Developed profile downstream: parabola with the same flux, within 3 % (L2, relative).
    let x = 40;
    let q = flux(&s, x);
    let num: Vec<f64> = (0..H).map(|y| s.moments(x, y, 0).u[0] as f64).collect();
    let hh = H as f64;
    let refp: Vec<f64> = (0..H)
        .map(|y| {
            let yy = y as f64 + 0.5;
            6.0 * q / (hh * hh * hh) * yy * (hh - yy)
        })
        .collect();
    let err = detailflow::metrics::l2_relative(&num, &refp);
    eprintln!("profile at x = {x}: relative L2 error {err:.4} against the parabola of the same flux");
    assert!(
        err < 0.03,
        "profile at x = {x}: relative L2 error {err} against the parabola (3 % band)"
    );
}
