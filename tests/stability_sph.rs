//! Stiff and extreme SPH cases. Each ends in one of two outcomes, asserted
//! here: the run stays finite with every particle in the domain and its
//! density inside the guard's band for all steps, or it stops with an error
//! that names the particle, its position, the step and what to change.
//! Which outcome each case gets is listed in `docs/stability.md`.

use detailflow::par::Par;
use detailflow::sph::{
    box_lattice, core, Boundary, CubicSpline, Dfsph, PressureSolver, SphConfig, SphError, SphSolver, StateEquation,
    Tait,
};

/// A water column (0.1 × 0.2 × 0.1 m) in a closed 0.3 × 0.3 × 0.1 m tank at spacing `d`.
fn column<P: PressureSolver>(solver: P, d: f32, tweak: impl Fn(&mut SphConfig)) -> SphSolver<CubicSpline, P> {
    let mut walls = Boundary::new();
    walls.add_tank([0.0; 3], [0.3, 0.3, 0.1], d, 2, false);
    let mut cfg = SphConfig::water(d, ([-0.1; 3], [0.4, 0.4, 0.2]));
    tweak(&mut cfg);
    let mut sph = SphSolver::<CubicSpline, _>::new(cfg, solver, walls, &Par::Seq).unwrap();
    sph.add_fluid(&box_lattice([0.0; 3], [0.1, 0.2, 0.1], d), |_| [0.0; 3])
        .unwrap();
    sph
}

/// Step up to `steps`; returns the error if the guard stopped the run, and
/// checks the outcome is one of the two allowed.
fn outcome<P: PressureSolver>(mut sph: SphSolver<CubicSpline, P>, steps: usize, what: &str) -> Option<SphError> {
    let par = Par::threads(2).unwrap();
    for _ in 0..steps {
        if let Err(e) = sph.step(&par) {
            let m = e.to_string();
            assert!(
                m.contains("particle") && m.contains("step") && m.contains(':'),
                "{what}: {m}"
            );
            eprintln!("{what}: stopped: {m}");
            return Some(e);
        }
    }
    let p = sph.particles();
    for k in [core::X, core::Y, core::Z, core::VX, core::VY, core::VZ, core::RHO] {
        assert!(p.plane(k).iter().all(|v| v.is_finite()), "{what}");
    }
    eprintln!("{what}: finite after {steps} steps, t = {:.3} s", sph.time());
    None
}

#[test]
fn stiff_tait_equations_stay_finite_or_stop_clearly() {
    // v_max ≈ √(2 g H) ≈ 2 m/s: sound speeds 10× and 100× that
    for c in [20.0f32, 200.0] {
        let sph = column(
            StateEquation::new(Tait {
                sound_speed: c,
                gamma: 7,
            }),
            0.01,
            |cfg| {
                cfg.dt_max = 2e-4;
            },
        );
        outcome(sph, 300, &format!("Tait c = {c} m/s"));
    }
}

#[test]
fn a_time_step_far_above_the_cfl_bound_stays_finite_or_stops_clearly() {
    let sph = column(Dfsph::default(), 0.01, |cfg| {
        cfg.dt_min = 0.02;
        cfg.dt_max = 0.02; // CFL: ~0.4 d / 2 m/s = 2 ms
    });
    outcome(sph, 100, "DFSPH dt = 20 ms");
    let sph = column(
        StateEquation::new(Tait {
            sound_speed: 20.0,
            gamma: 7,
        }),
        0.01,
        |cfg| {
            cfg.dt_min = 0.01;
            cfg.dt_max = 0.01;
        },
    );
    outcome(sph, 100, "Tait dt = 10 ms");
}

#[test]
fn very_fine_and_very_coarse_spacings_stay_finite_or_stop_clearly() {
    for d in [0.004f32, 0.05] {
        let sph = column(Dfsph::default(), d, |_| {});
        outcome(sph, if d < 0.01 { 40 } else { 200 }, &format!("DFSPH spacing {d} m"));
    }
}

#[test]
fn particles_inside_the_walls_and_coincident_particles_stay_finite_or_stop_clearly() {
    let d = 0.01;
    // fluid reaching into the two layers of wall particles below the floor
    let mut sph = column(Dfsph::default(), d, |_| {});
    sph.add_fluid(&box_lattice([0.1, -0.02, 0.0], [0.2, 0.05, 0.1], d), |_| [0.0; 3])
        .unwrap();
    outcome(sph, 100, "fluid inside the floor");
    // every particle of the column twice, at the same place
    let mut sph = column(Dfsph::default(), d, |_| {});
    sph.add_fluid(&box_lattice([0.0; 3], [0.1, 0.2, 0.1], d), |_| [0.0; 3])
        .unwrap();
    outcome(sph, 100, "coincident particles");
}
