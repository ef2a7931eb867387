//! The stability guard is never silent: a particle that leaves the domain, a
//! non-finite value or a density outside the band stops the step with an
//! error naming the particle, its position and the step; with
//! `OnViolation::Remove` the particle is removed and counted instead. Bad
//! configurations are refused with the value to change.

use detailflow::par::Par;
use detailflow::sph::{box_lattice, core, Boundary, CubicSpline, Dfsph, OnViolation, SphConfig, SphError, SphSolver};

fn blob(on_violation: OnViolation) -> SphSolver<CubicSpline, Dfsph> {
    let mut cfg = SphConfig::water(0.02, ([0.0; 3], [0.3; 3]));
    cfg.gravity = [0.0; 3];
    cfg.on_violation = on_violation;
    cfg.dt_min = 1e-3;
    cfg.dt_max = 1e-3;
    let mut sph = SphSolver::new(cfg, Dfsph::default(), Boundary::new(), &Par::Seq).unwrap();
    sph.add_fluid(&box_lattice([0.1; 3], [0.2; 3], 0.02), |_| [0.0; 3])
        .unwrap();
    sph
}

#[test]
fn a_particle_leaving_the_domain_stops_the_step() {
    let mut sph = blob(OnViolation::Stop);
    // particle 7 flies out through +x at 50 m/s: 5 cm per step
    sph.particles_mut().plane_mut(core::VX)[7] = 50.0;
    let err = (0..10)
        .find_map(|_| sph.step(&Par::Seq).err())
        .expect("the guard must fire");
    match &err {
        SphError::LeftDomain {
            particle,
            position,
            step,
            ..
        } => {
            assert!(position[0] >= 0.3, "{err}");
            assert!(*step >= 1, "{err}");
            assert_eq!(sph.particles().position(*particle), *position);
        }
        e => panic!("expected LeftDomain, got {e}"),
    }
    let msg = err.to_string();
    assert!(
        msg.contains("particle") && msg.contains("left the domain") && msg.contains("at step"),
        "{msg}"
    );
}

#[test]
fn with_remove_the_particle_is_dropped_and_counted() {
    let mut sph = blob(OnViolation::Remove);
    let n = sph.particles().len();
    sph.particles_mut().plane_mut(core::VX)[7] = 50.0;
    let mut removed = 0;
    for _ in 0..10 {
        removed += sph.step(&Par::Seq).unwrap().removed;
    }
    assert_eq!(removed, 1);
    assert_eq!(sph.removed(), 1);
    assert_eq!(sph.particles().len(), n - 1);
}

#[test]
fn a_non_finite_velocity_is_named() {
    let mut sph = blob(OnViolation::Stop);
    sph.particles_mut().plane_mut(core::VY)[3] = f32::NAN;
    let err = sph.step(&Par::Seq).unwrap_err();
    assert!(matches!(err, SphError::NonFinite { .. }), "{err}");
    assert!(err.to_string().contains("non-finite"), "{err}");
}

#[test]
fn a_density_outside_the_band_is_named() {
    // eight particles stacked within a few millimetres: density ≫ 1.5 ρ0
    let mut cfg = SphConfig::water(0.02, ([0.0; 3], [0.3; 3]));
    cfg.gravity = [0.0; 3];
    let mut sph = SphSolver::<CubicSpline, _>::new(cfg, Dfsph::default(), Boundary::new(), &Par::Seq).unwrap();
    let pts: Vec<[f32; 3]> = (0..8).map(|i| [0.15 + 0.001 * i as f32, 0.15, 0.15]).collect();
    sph.add_fluid(&pts, |_| [0.0; 3]).unwrap();
    let err = sph.step(&Par::Seq).unwrap_err();
    match err {
        SphError::DensityOutOfBand { ratio, step, .. } => {
            assert!(ratio > 1.5);
            assert_eq!(step, 0);
        }
        e => panic!("expected DensityOutOfBand, got {e}"),
    }
}

#[test]
fn bad_configurations_are_refused_with_the_value_to_change() {
    let base = SphConfig::water(0.02, ([0.0; 3], [0.3; 3]));
    let cases: Vec<(SphConfig, &str)> = vec![
        (
            SphConfig {
                spacing: -1.0,
                ..base.clone()
            },
            "spacing",
        ),
        (
            SphConfig {
                dt_min: 1.0,
                ..base.clone()
            },
            "dt_min",
        ),
        (
            SphConfig {
                cfl: 3.0,
                ..base.clone()
            },
            "cfl",
        ),
        (
            SphConfig {
                domain: ([0.0; 3], [0.0; 3]),
                ..base.clone()
            },
            "domain",
        ),
        (
            SphConfig {
                density_band: [1.1, 1.2],
                ..base.clone()
            },
            "density_band",
        ),
    ];
    for (cfg, what) in cases {
        let err = SphSolver::<CubicSpline, _>::new(cfg, Dfsph::default(), Boundary::new(), &Par::Seq)
            .err()
            .expect("refused");
        assert!(err.to_string().contains(what), "{what}: {err}");
    }
    let mut sph = SphSolver::<CubicSpline, _>::new(base, Dfsph::default(), Boundary::new(), &Par::Seq).unwrap();
    let err = sph.add_fluid(&[[0.5, 0.1, 0.1]], |_| [0.0; 3]).unwrap_err();
    assert!(err.to_string().contains("outside the domain"), "{err}");
}
