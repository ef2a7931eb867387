//! Periodic boxes: exact invariants of streaming across every face.

use detailflow::lbm::{LbmConfig, LbmSolver};
use detailflow::par::Par;

/// A uniform flow through a fully periodic box must stay uniform to float
/// rounding: every population leaving one face re-enters at the other.
#[test]
fn uniform_flow_stays_uniform_across_periodic_faces() {
    for size in [[1, 1, 1], [1, 5, 3], [7, 4, 5], [20, 3, 2]] {
        let mut s = LbmSolver::new(LbmConfig::periodic(size, 0.7)).unwrap();
        let u0 = [0.05f32, -0.03, 0.02];
        s.initialise(|_, _, _| (1.0, u0));
        let par = Par::threads(1).unwrap();
        for _ in 0..7 {
            s.step(&par);
        }
        for z in 0..size[2] {
            for y in 0..size[1] {
                for x in 0..size[0] {
                    let m = s.moments(x, y, z);
                    assert!((m.rho - 1.0).abs() < 1e-6, "{size:?} ({x},{y},{z}) rho {}", m.rho);
                    for a in 0..3 {
                        assert!((m.u[a] - u0[a]).abs() < 1e-6, "{size:?} ({x},{y},{z}) u {:?}", m.u);
                    }
                }
            }
        }
    }
}

/// A density bump advected by a uniform flow through a periodic box: total
/// mass and momentum are conserved to f32 rounding over many wraps.
#[test]
fn periodic_box_conserves_mass_and_momentum() {
    let size = [12, 9, 7];
    let mut s = LbmSolver::new(LbmConfig::periodic(size, 0.6)).unwrap();
    s.initialise(|x, y, z| {
        let r2 = (x as f32 - 6.0).powi(2) + (y as f32 - 4.0).powi(2) + (z as f32 - 3.0).powi(2);
        (1.0 + 0.01 * (-r2 / 4.0).exp(), [0.08, 0.05, -0.04])
    });
    let par = Par::threads(2).unwrap();
    let momentum = |s: &LbmSolver| {
        let mut p = [0.0f64; 3];
        for z in 0..size[2] {
            for y in 0..size[1] {
                for x in 0..size[0] {
                    let m = s.moments(x, y, z);
                    for a in 0..3 {
                        p[a] += (m.rho * m.u[a]) as f64;
                    }
                }
            }
        }
        p
    };
    let (m0, p0) = (s.total_mass(), momentum(&s));
    for _ in 0..301 {
        s.step(&par);
    }
    let (m1, p1) = (s.total_mass(), momentum(&s));
    assert!(((m1 - m0) / m0).abs() < 1e-6, "mass {m0} -> {m1}");
    for a in 0..3 {
        assert!(
            (p1[a] - p0[a]).abs() < 1e-4 * p0[a].abs().max(1.0),
            "momentum {p0:?} -> {p1:?}"
        );
    }
}
