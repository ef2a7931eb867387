//! Smagorinsky LES: a lid-driven cavity at a Reynolds number far past what
//! the bare collision can hold at this resolution stays finite and bounded
//! with LES on, and LES leaves a laminar flow essentially unchanged.

use detailflow::lbm::{Collision, Face, LbmConfig, LbmSolver};
use detailflow::par::Par;

fn cavity(n: usize, collision: Collision) -> LbmSolver {
    let lid = 0.1f32;
    let cfg = LbmConfig {
        size: [n, n, 1],
        faces: [
            [Face::Wall; 2],
            [Face::Wall, Face::MovingWall([lid, 0.0, 0.0])],
            [Face::Periodic; 2],
        ],
        collision,
        body_force: [0.0; 3],
        force_field: false,
    };
    LbmSolver::new(cfg).unwrap()
}

/// Steps until the first non-finite value (None if the run stays finite).
fn steps_to_blow_up(s: &mut LbmSolver, steps: u64, par: &Par) -> Option<u64> {
    for t in 1..=steps {
        s.step(par);
        if t % 200 == 0 && s.first_non_finite().is_some() {
            return Some(t);
        }
    }
    None
}

#[test]
fn les_holds_a_high_reynolds_cavity_that_bgk_cannot() {
    // n = 64, lid 0.1, tau = 0.5003: nu = 1e-4, Re = U n / nu = 64 000.
    let n = 64;
    let tau = 0.5003;
    let par = Par::threads(2).unwrap();
    let mut bare = cavity(n, Collision::bgk(tau));
    let blown = steps_to_blow_up(&mut bare, 20_000, &par);
    assert!(
        blown.is_some(),
        "bare BGK at Re 64 000 on 64² was expected to diverge within 20 000 steps"
    );
    let mut les = cavity(n, Collision::bgk(tau).with_les(0.17));
    assert_eq!(steps_to_blow_up(&mut les, 20_000, &par), None, "LES run diverged");
    // Bounded. Under-resolved at Re 64 000 the flow is noisy along the lid
    // (measured up to ≈ 1.5 × the lid speed) and spikes at the two singular lid
    // corners (measured up to ≈ 3 × the lid), yet stays inside the range the
    // run's stability check accepts (0.35).
    let vmax = les.max_speed();
    let mut away = 0.0f32;
    for y in 0..n {
        for x in 0..n {
            if y >= n - 3 && (x < 3 || x >= n - 3) {
                continue;
            }
            let u = les.moments(x, y, 0).u;
            away = away.max((u[0] * u[0] + u[1] * u[1]).sqrt());
        }
    }
    eprintln!("bare BGK diverged after {blown:?} steps; LES max speed {vmax}, away from the lid corners {away}");
    assert!(
        vmax < detailflow::world::MAX_LATTICE_SPEED,
        "LES cavity max speed {vmax} (stability limit 0.35)"
    );
    assert!(
        away < 0.2,
        "LES cavity max speed away from the lid corners {away} (lid 0.1, bound 0.2)"
    );
}

#[test]
fn les_barely_changes_a_laminar_flow() {
    // Re = 100 on 32²: the eddy viscosity is a small fraction of the molecular one.
    let n = 32;
    let tau = 0.5 + 3.0 * 0.1 * 32.0 / 100.0;
    let par = Par::threads(2).unwrap();
    let mut a = cavity(n, Collision::trt(tau));
    let mut b = cavity(n, Collision::trt(tau).with_les(0.1));
    for _ in 0..6000 {
        a.step(&par);
        b.step(&par);
    }
    let mut worst = 0.0f32;
    for y in 0..n {
        for x in 0..n {
            let (ua, ub) = (a.moments(x, y, 0).u, b.moments(x, y, 0).u);
            worst = worst.max((ua[0] - ub[0]).abs().max((ua[1] - ub[1]).abs()));
        }
    }
    eprintln!("largest velocity difference LES vs none: {worst}");
    // within 2 % of the lid speed
    assert!(
        worst < 0.002,
        "LES changed the laminar cavity by {worst} (lid 0.1, bound 0.002)"
    );
}
