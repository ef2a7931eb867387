//! Tracers follow the lattice velocity.

use detailflow::lbm::{Collision, Face, LbmConfig, LbmSolver, Tracers};
use detailflow::par::Par;

/// In a uniform periodic flow every tracer moves by u per step, wrapping
/// around the faces: after 500 steps within 1e-3 cell of u·t (f32 positions).
#[test]
fn tracers_move_with_a_uniform_flow_and_wrap() {
    let size = [16, 12, 8];
    let u0 = [0.03f32, -0.02, 0.01];
    let mut s = LbmSolver::new(LbmConfig::periodic(size, 0.7)).unwrap();
    s.initialise(|_, _, _| (1.0, u0));
    let start = [[1.3f32, 2.7, 0.2], [15.9, 0.1, 7.9], [8.0, 6.0, 4.0]];
    let mut t = Tracers::new(&start);
    let par = Par::threads(1).unwrap();
    let steps = 500;
    for _ in 0..steps {
        s.step(&par);
        t.advect(&s);
    }
    for (k, p) in start.iter().enumerate() {
        for (a, pos) in [&t.x, &t.y, &t.z].iter().enumerate() {
            let want = (p[a] + u0[a] * steps as f32).rem_euclid(size[a] as f32);
            let got = pos[k];
            let d = (got - want).abs().min(size[a] as f32 - (got - want).abs());
            assert!(d < 1e-3, "tracer {k} axis {a}: {got} vs {want}");
        }
    }
}

/// In a force-driven channel at steady state a tracer on the centre line moves
/// at the centre-line speed and one near the wall much slower (interpolated
/// from the profile within 1 %).
#[test]
fn tracers_sample_the_channel_profile() {
    let h = 16;
    let cfg = LbmConfig {
        size: [8, h, 1],
        faces: [[Face::Periodic; 2], [Face::Wall; 2], [Face::Periodic; 2]],
        collision: Collision::trt(0.8),
        body_force: [1e-5, 0.0, 0.0],
        force_field: false,
    };
    let mut s = LbmSolver::new(cfg).unwrap();
    let par = Par::threads(1).unwrap();
    for _ in 0..6000 {
        s.step(&par);
    }
    let centre = 0.5 * h as f32;
    let mut t = Tracers::new(&[[1.0, centre, 0.5], [1.0, 1.0, 0.5]]);
    let steps = 200;
    for _ in 0..steps {
        s.step(&par);
        t.advect(&s);
    }
    // expected speeds: the profile interpolated at the tracer heights
    let u = |y: usize| s.moments(0, y, 0).u[0];
    let u_centre = 0.5 * (u(h / 2 - 1) + u(h / 2));
    let u_wall = 0.5 * (u(0) + u(1));
    let v0 = (t.x[0] - 1.0) / steps as f32;
    let v1 = (t.x[1] - 1.0) / steps as f32;
    assert!(
        (v0 - u_centre).abs() < 0.01 * u_centre,
        "centre tracer {v0} vs {u_centre}"
    );
    assert!((v1 - u_wall).abs() < 0.01 * u_centre, "wall tracer {v1} vs {u_wall}");
    assert!(v1 < 0.5 * v0);
}

/// The threaded advection is the serial one, bit for bit, on a flow with
/// structure (a decaying shear wave) and more tracers than one work chunk.
#[test]
fn threaded_advection_equals_serial() {
    let size = [24, 20, 12];
    let mut s = LbmSolver::new(LbmConfig::periodic(size, 0.6)).unwrap();
    s.initialise(|_, y, z| {
        let k = std::f32::consts::TAU / 20.0;
        (1.0, [0.04 * (k * y as f32).sin(), 0.0, 0.02 * (k * z as f32).cos()])
    });
    let pts: Vec<[f32; 3]> = (0..1500)
        .map(|i| {
            let f = i as f32;
            [(f * 0.37) % 24.0, (f * 0.53) % 20.0, (f * 0.71) % 12.0]
        })
        .collect();
    let (mut a, mut b) = (Tracers::new(&pts), Tracers::new(&pts));
    let seq = Par::threads(1).unwrap();
    let two = Par::threads(2).unwrap();
    for _ in 0..50 {
        s.step(&seq);
        a.advect(&s);
        b.advect_with(&s, &two);
    }
    assert_eq!(a, b);
    assert!(
        a.x.iter().zip(&pts).any(|(x, p)| (x - p[0]).abs() > 0.1),
        "the tracers moved"
    );
}
