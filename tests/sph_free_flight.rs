//! Free flight without boundaries or gravity: a blob of fluid thrown together
//! (converging, swirling velocity field, so pressure, viscosity and XSPH all
//! act) conserves total linear momentum to float rounding with every pressure
//! solver, at 1 and 2 threads. Tolerance: |ΔP| ≤ 2e-6 · Σ m|v| (f32 velocity
//! updates round at ~6e-8 relative per particle and step; 60 steps).

use detailflow::par::Par;
use detailflow::sph::{
    box_lattice, Boundary, CubicSpline, Dfsph, Muller, PressureSolver, SphConfig, SphSolver, StateEquation, Tait,
};

fn run<P: PressureSolver>(solver: P, threads: usize) {
    let par = Par::threads(threads).unwrap();
    let d = 0.02;
    let mut cfg = SphConfig::water(d, ([-1.0; 3], [1.0; 3]));
    cfg.gravity = [0.0; 3];
    cfg.viscosity = 1e-4;
    cfg.xsph = 0.1;
    cfg.dt_max = 1e-3;
    let name = solver.name();
    let mut sph = SphSolver::<CubicSpline, _>::new(cfg, solver, Boundary::new(), &par).unwrap();
    let c = 0.1;
    sph.add_fluid(&box_lattice([0.0; 3], [0.2, 0.2, 0.2], d), |p| {
        let r = [p[0] - c, p[1] - c, p[2] - c];
        [
            -0.5 * r[0] - 2.0 * r[1] + 0.3,
            -0.5 * r[1] + 2.0 * r[0],
            -0.5 * r[2] - 0.1,
        ]
    })
    .unwrap();
    let p0 = sph.momentum();
    let scale: f64 = {
        let p = sph.particles();
        (0..p.len())
            .map(|i| {
                let v = p.velocity(i);
                ((v[0] * v[0] + v[1] * v[1] + v[2] * v[2]) as f64).sqrt()
            })
            .sum::<f64>()
            * sph.mass() as f64
    };
    let mut iters = 0;
    for _ in 0..60 {
        iters += sph.step(&par).unwrap().solve.iterations;
    }
    let p1 = sph.momentum();
    let dp = ((p1[0] - p0[0]).powi(2) + (p1[1] - p0[1]).powi(2) + (p1[2] - p0[2]).powi(2)).sqrt();
    println!(
        "{name}, {threads} thread(s): |dP| / sum m|v| = {:.2e} ({iters} pressure iterations)",
        dp / scale
    );
    assert!(iters >= 60, "{name}: the pressure solve must have worked");
    assert!(dp <= 2e-6 * scale, "{name}: momentum drift {dp} vs scale {scale}");
}

#[test]
fn momentum_is_conserved_dfsph() {
    run(Dfsph::default(), 1);
    run(Dfsph::default(), 2);
}

#[test]
fn momentum_is_conserved_wcsph() {
    run(
        StateEquation::new(Tait {
            sound_speed: 20.0,
            gamma: 7,
        }),
        2,
    );
}

#[test]
fn momentum_is_conserved_muller() {
    run(
        StateEquation::new(Muller {
            k: 50.0,
            clamp_negative: false,
        }),
        2,
    );
}
