//! Stability of the control layer on stiff and extreme settings (issue
//! "error against run time, and stability"): every case either runs to the
//! end with every step passing the stability check (finite, lattice speed ≤
//! 0.35) or is refused before it runs with a message naming the parameter.
//! Scene: a closed 32 × 40 × 32 free-surface tank without gravity, liquid
//! below y = 12, control particles on a sphere of radius 6 above it, 800
//! steps. The outcome of each case is listed in `docs/stability.md`.

use detailflow::control::functions::MovingSphere;
use detailflow::control::{ControlConfig, ControlMode, ControlSet, Keys, LbmControl, Motion, SetParams};
use detailflow::lbm::{Collision, Face, FreeSurfaceConfig, LbmConfig, LbmSolver, Phase};
use detailflow::par::Par;
use detailflow::world::World;

fn tank() -> LbmSolver {
    let cfg = LbmConfig {
        size: [32, 40, 32],
        faces: [[Face::Wall; 2]; 3],
        collision: Collision::bgk(0.55),
        body_force: [0.0, -1e-5, 0.0],
        force_field: true,
    };
    let mut lbm = LbmSolver::new(cfg).unwrap();
    lbm.enable_free_surface(FreeSurfaceConfig::default(), |_, y, _| {
        if y < 12 {
            Phase::Liquid
        } else {
            Phase::Gas
        }
    });
    lbm
}

fn sphere(params: SetParams) -> ControlSet {
    let s = MovingSphere::new([16.0, 18.0, 16.0], 6.0, [0.0, 0.01, 0.0], 2.0).unwrap();
    ControlSet::new("sphere", Motion::Function(Box::new(s)), params).unwrap()
}

/// Runs to the end; panics with the stability message otherwise.
fn runs_clean(sets: Vec<ControlSet>, config: ControlConfig, what: &str) {
    let lbm = tank();
    let ctl = LbmControl::new(sets, config, &lbm).unwrap();
    let mut world = World::new(lbm, Par::threads(2).unwrap()).with_control(ctl);
    world.check_interval = 10;
    for k in 0..800 {
        if let Err(e) = world.step() {
            panic!("{what}: stopped at step {k}: {e}");
        }
    }
    assert!(world.lbm.first_non_finite().is_none(), "{what}");
    assert!(world.lbm.max_speed() <= 0.35, "{what}");
}

#[test]
fn strengths_from_zero_to_1e6_stay_finite() {
    for w in [0.0f32, 1e-6, 1e-3, 1.0, 1e3, 1e6] {
        for mode in [ControlMode::Direct, ControlMode::DetailPreserving] {
            let p = SetParams {
                w_a: w,
                w_v: w,
                ..SetParams::default()
            };
            runs_clean(
                vec![sphere(p)],
                ControlConfig {
                    mode,
                    ..ControlConfig::lbm()
                },
                &format!("w_a = w_v = {w} {mode:?}"),
            );
        }
    }
}

#[test]
fn radii_below_a_cell_and_above_the_domain_stay_finite() {
    for radius in [0.3f32, 0.9, 100.0] {
        let p = SetParams {
            radius: Some(radius),
            w_a: 1e-2,
            w_v: 1.0,
            ..SetParams::default()
        };
        runs_clean(vec![sphere(p)], ControlConfig::lbm(), &format!("radius {radius}"));
    }
}

#[test]
fn particles_outside_the_domain_and_an_empty_set_do_nothing_harmful() {
    let far: Vec<[f32; 3]> = (0..20).map(|i| [-50.0 - i as f32, 200.0, 1e4]).collect();
    let edge: Vec<[f32; 3]> = (0..20).map(|i| [-2.0, 1.0 + 2.0 * i as f32, 33.0]).collect();
    let mut sets = Vec::new();
    for (name, pts) in [("far", far), ("edge", edge), ("empty", Vec::new())] {
        sets.push(
            ControlSet::new(
                name,
                Motion::Keys(Keys::fixed(&pts).unwrap()),
                SetParams {
                    radius: Some(4.0),
                    w_a: 1e-2,
                    w_v: 1.0,
                    ..SetParams::default()
                },
            )
            .unwrap(),
        );
    }
    runs_clean(sets, ControlConfig::lbm(), "outside / empty");
}

#[test]
fn update_intervals_of_one_and_ten_thousand_stay_finite() {
    for interval in [1u64, 10_000] {
        let p = SetParams {
            w_a: 1e-2,
            w_v: 1e3,
            ..SetParams::default()
        };
        runs_clean(
            vec![sphere(p)],
            ControlConfig {
                interval,
                ..ControlConfig::lbm()
            },
            &format!("interval {interval}"),
        );
    }
}

#[test]
fn settings_that_cannot_work_are_refused_with_the_parameter() {
    let lbm = tank();
    let e = LbmControl::new(
        vec![],
        ControlConfig {
            interval: 0,
            ..ControlConfig::lbm()
        },
        &lbm,
    )
    .err()
    .unwrap();
    assert!(e.to_string().contains("interval"), "{e}");
    let e = LbmControl::new(
        vec![],
        ControlConfig {
            attraction_speed: f32::NAN,
            ..ControlConfig::lbm()
        },
        &lbm,
    )
    .err()
    .unwrap();
    assert!(e.to_string().contains("attraction_speed"), "{e}");
    let pts = [[1.0, 2.0, 3.0], [2.0, 2.0, 3.0]];
    for (p, key) in [
        (
            SetParams {
                w_v: -1.0,
                ..SetParams::default()
            },
            "w_v",
        ),
        (
            SetParams {
                w_a: f32::INFINITY,
                ..SetParams::default()
            },
            "w_a",
        ),
        (
            SetParams {
                radius: Some(0.0),
                ..SetParams::default()
            },
            "radius",
        ),
    ] {
        let e = ControlSet::new("bad", Motion::Keys(Keys::fixed(&pts).unwrap()), p)
            .err()
            .unwrap();
        assert!(e.to_string().contains(key) && e.to_string().contains("bad"), "{e}");
    }
    let no_field = LbmSolver::new(LbmConfig::periodic([8; 3], 0.6)).unwrap();
    let e = LbmControl::new(vec![], ControlConfig::lbm(), &no_field).err().unwrap();
    assert!(e.to_string().contains("force_field"), "{e}");
}
