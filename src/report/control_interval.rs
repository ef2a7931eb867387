//! How far a control run strays from updating its forces every step when it
//! updates them every `N` steps (paper §4: 32 LBM steps; the lattice holds
//! its forces in between, SPH adds each update's change over the interval at
//! once), against what the interval saves. One rung per interval `N`; the
//! rung `N = 0` is the same scene without control forces.
//!
//! * **LBM** — the built-in T-junction (paper Fig. 5, `scene::t_junction`,
//!   2n × n × n cells with n = 24 quick, 48 otherwise; detail-preserving
//!   control of 216 particles towards the left arm, 0.8 s). Observed: the
//!   share of the liquid in the left half at the end, `s_N`.
//! * **SPH** — a block of water (16³ particles quick, 24³ otherwise, DFSPH)
//!   resting in a tank, with a lattice of control particles at 1.5 spacings
//!   filling it and turning about the vertical axis at 2 rad/s
//!   (detail-preserving, w_v = 5/s), as the `control_sph` bench at a smaller
//!   size; 0.4 s. Observed: the angular momentum of the fluid about the
//!   block's axis at the end, `s_N`.
//! * **SPH target** — `data/scenes/target_shape.toml` (paper Fig. 6 on
//!   particles: water drawn out of a pool into a bar by attraction, eq. 6,
//!   with gravity faded inside it, then made to follow the bar's bending by
//!   detail-preserving velocity control), to 1.5 s quick (the bar stands
//!   still: the fill) or its whole 4 s. Observed: the covered share of the
//!   target at the end ([`SphWorld::coverage`]), `s_N`; rung 0 runs with
//!   control mode off. The velocity-only block above barely tells apart
//!   how an update's change is applied (spread over the interval or at
//!   once); with attraction this scene does.
//!
//! Error of rung `N` (set after the ladder, [`finish`]):
//! `|s_N − s_1| / |s_1 − s_0|`, the deviation from the every-step run as a
//! fraction of what every-step control changed against no control (0: the
//! same outcome; 1: as far off as no control at all). The runs are
//! deterministic; the splash of the T-junction is chaotic, so part of its
//! deviation is the flow's sensitivity rather than the interval. The
//! outcomes are integrals on purpose: the SPH block's local velocities
//! decorrelate between any two runs (its settling motion, 0.066 m/s RMS
//! without control, is as large as the control's effect): per particle,
//! N = 2 already differs from N = 1 by 0.93 of what control changed, and
//! means over cubes of 4 spacings by 0.30 — as much as N = 16 (0.93, 0.25).

use super::{Case, Measured, Row, Spec};
use crate::control::ControlMode;
use crate::metrics::Stage;
use crate::par::Par;
use crate::scene::t_junction::TJunction;
use crate::scene::{Pressure, SphScene, SphWorld};
use crate::sph::{Dfsph, PressureSolver, StateEquation};
use crate::world::World;
use std::path::PathBuf;

/// The error measure.
pub const METRIC: &str = "|s_N − s_1| / |s_1 − s_0|: outcome s after N steps between updates, against every step \
(N = 1) and no control (N = 0)";

/// For `accuracy.md`.
pub const DESCRIPTION: &str = "The interval N between control-force updates (paper §4; LBM: forces held in between; \
SPH: each update adds the change over its interval at once) against the every-step run. LBM: the T-junction of Fig. 5 at 2n × n × n cells (n = 24 quick, 48 full), 216 \
detail-preserving control particles steering towards the left arm, 0.8 s; s = share of the liquid in the left \
half at the end. SPH: a DFSPH block of 16³ (quick) or 24³ particles in a tank, control particles at 1.5 spacings \
filling it and turning about the vertical axis at 2 rad/s (w_v = 5/s), 0.4 s; s = angular momentum of the fluid \
about that axis at the end. SPH target: data/scenes/target_shape.toml (paper Fig. 6: attraction fills a bar \
with water from a pool, gravity faded inside it, then the bar bends), to 1.5 s (quick: the fill) or 4 s; s = \
covered share of the target at the end. Rung N = 0 runs without control forces (error 1 by definition) and N = 1 is the \
reference (error 0). The `control_share` column is the control stage's share of the run's step time. The \
T-junction's splash is chaotic: part of its deviation is the flow's sensitivity to any change, not the interval.";

/// Variants: the two scenes, each at its quick and its full size.
pub const VARIANTS: [&str; 6] = [LBM_QUICK, LBM_FULL, SPH_QUICK, SPH_FULL, TARGET_QUICK, TARGET_FULL];
const LBM_QUICK: &str = "LBM T-junction 48×24×24";
const LBM_FULL: &str = "LBM T-junction 96×48×48";
const SPH_QUICK: &str = "SPH block 16³";
const SPH_FULL: &str = "SPH block 24³";
const TARGET_QUICK: &str = "SPH target 1.5 s";
const TARGET_FULL: &str = "SPH target 4 s";
/// The scene of the target variants, relative to the working folder or, failing that, to the crate.
const TARGET_SCENE: &str = "data/scenes/target_shape.toml";

/// Intervals of the ladder (0: no control forces).
pub fn ladder(quick: bool) -> Vec<Spec> {
    let mut out = match quick {
        true => Spec::grid(Case::ControlInterval, &[LBM_QUICK], &[0, 1, 8, 32, 128]),
        false => Spec::grid(Case::ControlInterval, &[LBM_FULL], &[0, 1, 4, 8, 16, 32, 64, 128]),
    };
    out.extend(match quick {
        true => Spec::grid(Case::ControlInterval, &[SPH_QUICK], &[0, 1, 4, 16]),
        false => Spec::grid(Case::ControlInterval, &[SPH_FULL], &[0, 1, 2, 4, 8, 16, 32]),
    });
    out.extend(match quick {
        true => Spec::grid(Case::ControlInterval, &[TARGET_QUICK], &[0, 1, 4, 16]),
        false => Spec::grid(Case::ControlInterval, &[TARGET_FULL], &[0, 1, 2, 4, 8, 16]),
    });
    out
}

/// Run one rung; the error is set by [`finish`] (NaN until then), the outcome
/// goes to `profile[0]` and to the extra `outcome`.
///
/// # Errors
/// An unknown variant, a set-up error, or an unstable run.
pub fn measure(spec: &Spec, par: &Par) -> anyhow::Result<Measured> {
    let interval = spec.resolution as u64;
    match spec.variant {
        LBM_QUICK => lbm(interval, par, 24),
        LBM_FULL => lbm(interval, par, 48),
        SPH_QUICK => sph(interval, par, 16),
        SPH_FULL => sph(interval, par, 24),
        TARGET_QUICK => target(interval, par, 1.5),
        TARGET_FULL => target(interval, par, 4.0),
        v => anyhow::bail!(
            "control_interval: unknown variant `{v}`; known: {}",
            VARIANTS.join(", ")
        ),
    }
}

fn outcome(s: f64, share: f64, steps: u64, bytes: usize) -> Measured {
    Measured {
        error: f64::NAN,
        extra: vec![("outcome", s), ("control_share", share)],
        steps,
        bytes,
        note: String::new(),
        profile: vec![s],
    }
}

fn lbm(interval: u64, par: &Par, n: usize) -> anyhow::Result<Measured> {
    let tj = TJunction {
        resolution: n,
        control: (interval > 0).then_some(ControlMode::DetailPreserving),
        interval: interval.max(1),
        duration: 0.8,
        ..TJunction::default()
    };
    let lbm = tj.solver().map_err(anyhow::Error::msg)?;
    let control = tj.control(&lbm).map_err(anyhow::Error::msg)?;
    let mut world = World::new(lbm, par.clone());
    if let Some(c) = control {
        world = world.with_control(c);
    }
    let steps = tj.steps()?;
    for _ in 0..steps {
        if let Err(e) = world.step() {
            return Ok(Measured::stopped(
                e.to_string(),
                world.lbm.time(),
                world.lbm.bytes_allocated(),
            ));
        }
    }
    let (l, r) = tj.left_right(&world.lbm);
    let share = world.timers.share(Stage::Control);
    Ok(outcome(l / (l + r), share, steps, world.lbm.bytes_allocated()))
}

fn sph(interval: u64, par: &Par, side: usize) -> anyhow::Result<Measured> {
    use crate::scene::turning_block::TurningBlock;
    use crate::sph::core;
    let block = TurningBlock {
        side,
        per_axis: ((side as f32 / 1.5) as usize).max(2),
        omega: 2.0,
        w_a: 0.0,
        w_v: 5.0,
        interval: interval.max(1),
        mode: ControlMode::DetailPreserving,
    };
    let mut sph = block.solver(par)?;
    let c = block.centre();
    // rung 0: the same scene without control
    let mut ctl = match interval {
        0 => None,
        _ => Some(block.control(&sph)?),
    };
    while sph.time() < 0.4 {
        let r = match &mut ctl {
            Some(c) => c.step(&mut sph, par).map(|_| ()),
            None => sph.step(par).map(|_| ()),
        };
        if let Err(e) = r {
            return Ok(Measured::stopped(e.to_string(), sph.steps(), sph.bytes()));
        }
    }
    let p = sph.particles();
    let (x, z, vx, vz) = (p.plane(core::X), p.plane(core::Z), p.plane(core::VX), p.plane(core::VZ));
    // L_y = Σ m ((z − c) v_x − (x − c) v_z), per unit particle mass
    let ly: f64 = (0..p.len())
        .map(|i| ((z[i] - c) * vx[i] - (x[i] - c) * vz[i]) as f64)
        .sum();
    let share = sph.timers.share(Stage::Control);
    Ok(outcome(-ly, share, sph.steps(), sph.bytes()))
}

/// The target scene's file: [`TARGET_SCENE`] under the working folder, else under the crate's own.
fn target_scene() -> anyhow::Result<PathBuf> {
    let here = PathBuf::from(TARGET_SCENE);
    let crate_dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join(TARGET_SCENE);
    [here, crate_dir.clone()]
        .into_iter()
        .find(|p| p.is_file())
        .ok_or_else(|| {
            anyhow::anyhow!(
            "control_interval: the SPH target variants need {TARGET_SCENE} (its meshes in data/meshes/bend): not found \
             under the working folder nor at {}; run the report from the repository's top folder",
            crate_dir.display()
        )
        })
}

fn target(interval: u64, par: &Par, until: f64) -> anyhow::Result<Measured> {
    let scene = SphScene::read(&target_scene()?)?;
    match scene.pressure() {
        Pressure::Dfsph(c) => target_run(&scene, Dfsph::new(c), interval, par, until),
        Pressure::Wcsph(t) => target_run(&scene, StateEquation::new(t), interval, par, until),
        Pressure::Mueller(m) => target_run(&scene, StateEquation::new(m), interval, par, until),
    }
}

fn target_run<P: PressureSolver>(
    scene: &SphScene,
    solver: P,
    interval: u64,
    par: &Par,
    until: f64,
) -> anyhow::Result<Measured> {
    let mut world: SphWorld<P> = scene.world(solver, par)?;
    let Some(control) = world.control.as_mut() else {
        anyhow::bail!("control_interval: {TARGET_SCENE} has no control sets");
    };
    control.config.interval = interval.max(1);
    if interval == 0 {
        // rung 0: the sets are evaluated (the coverage needs them), no forces act
        control.config.mode = ControlMode::Off;
    }
    while world.sph.time() < until {
        if let Err(e) = world.step(par) {
            return Ok(Measured::stopped(e.to_string(), world.sph.steps(), world.bytes()));
        }
    }
    let covered = world.coverage().unwrap_or(0.0);
    let share = world.sph.timers.share(Stage::Control);
    Ok(outcome(covered, share, world.sph.steps(), world.bytes()))
}

/// Set each rung's error from the rungs `N = 1` and `N = 0` of its variant
/// (`profiles[i]` belongs to `rows[i]`); rungs without both keep a NaN
/// error and say why.
pub(crate) fn finish(rows: &mut [Row], profiles: &[Vec<f64>]) {
    for variant in VARIANTS {
        let of = |r: &Row| r.case == Case::ControlInterval.name() && r.variant == variant;
        let find = |n: usize| {
            (0..rows.len())
                .find(|&i| of(&rows[i]) && rows[i].resolution == n)
                .and_then(|i| profiles[i].first().copied())
                .filter(|v| v.is_finite())
        };
        let (every, none) = (find(1), find(0));
        for i in 0..rows.len() {
            if !of(&rows[i]) {
                continue;
            }
            match (every, none, profiles[i].first()) {
                (Some(e), Some(n), Some(&s)) if (e - n).abs() > 0.0 => rows[i].error = (s - e).abs() / (e - n).abs(),
                (Some(_), Some(_), Some(_)) => {
                    rows[i].note = "every-step control changed nothing against no control: no scale".into()
                }
                _ if rows[i].note.is_empty() => {
                    rows[i].note = "the every-step or the uncontrolled rung did not finish".into()
                }
                _ => {}
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::{finish, LBM_QUICK, SPH_QUICK};
    use crate::report::{Case, Row};

    fn row(variant: &'static str, interval: usize) -> Row {
        Row {
            case: Case::ControlInterval.name(),
            variant,
            resolution: interval,
            dt_factor: 1.0,
            error: f64::NAN,
            extra: Vec::new(),
            order: None,
            seconds: 1.0,
            bytes: 0,
            steps: 0,
            threads: 1,
            pareto: false,
            note: String::new(),
        }
    }

    /// Errors are deviations from the every-step rung scaled by what control
    /// changed; a variant without its uncontrolled rung keeps NaN and says so.
    #[test]
    fn errors_come_from_the_every_step_and_uncontrolled_rungs() {
        let mut rows = vec![
            row(LBM_QUICK, 0),
            row(LBM_QUICK, 1),
            row(LBM_QUICK, 8),
            row(SPH_QUICK, 1),
            row(SPH_QUICK, 4),
        ];
        let profiles = vec![vec![0.5], vec![0.75], vec![0.70], vec![14.0], vec![13.0]];
        finish(&mut rows, &profiles);
        let e: Vec<f64> = rows.iter().map(|r| r.error).collect();
        assert_eq!(e[0], 1.0);
        assert_eq!(e[1], 0.0);
        assert!((e[2] - 0.2).abs() < 1e-12, "{}", e[2]);
        assert!(e[3].is_nan() && e[4].is_nan());
        assert!(rows[4].note.contains("did not finish"), "{}", rows[4].note);
    }
}
