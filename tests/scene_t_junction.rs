//! The T-junction of paper Fig. 5 at a small resolution (64 × 32 × 32):
//! uncontrolled, the splash spreads symmetrically (left share of the liquid
//! within 0.5 ± 0.03 after 0.8 s); with 216 control particles in the left
//! arm asking for 1 m/s towards −x the left share passes 0.65 in both
//! control modes (measured 0.72–0.73), and the runs stay finite.

use detailflow::control::ControlMode;
use detailflow::par::Par;
use detailflow::scene::TJunction;
use detailflow::world::World;

fn left_share(control: Option<ControlMode>) -> f64 {
    let scene = TJunction {
        resolution: 32,
        duration: 0.8,
        control,
        ..TJunction::default()
    };
    let lbm = scene.solver().unwrap();
    let ctl = scene.control(&lbm).unwrap();
    assert_eq!(ctl.is_some(), control.is_some());
    let mut world = World::new(lbm, Par::threads(2).unwrap());
    if let Some(c) = ctl {
        world = world.with_control(c);
    }
    for _ in 0..scene.steps().unwrap() {
        world.step().unwrap();
    }
    let (l, r) = scene.left_right(&world.lbm);
    l / (l + r)
}

#[test]
fn control_steers_the_splash_left() {
    let free = left_share(None);
    assert!((free - 0.5).abs() < 0.03, "uncontrolled left share {free}");
    for mode in [ControlMode::Direct, ControlMode::DetailPreserving] {
        let s = left_share(Some(mode));
        assert!(s > 0.65, "{mode:?}: left share {s}");
    }
}
