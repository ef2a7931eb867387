//! Control particles on the lattice (paper §3, eqs. 4–9): the raster with
//! early reject equals brute force; eq. 9 holds (detail-preserving control
//! moves the coarse flow and keeps the small vortices, direct control removes
//! them); attraction fills a target and repulsion empties one; extreme
//! strengths stay finite.

use detailflow::control::functions::MovingSphere;
use detailflow::control::{ControlConfig, ControlMode, ControlSet, Keys, LbmControl, Motion, SetParams};
use detailflow::lbm::{Face, FreeSurfaceConfig, LbmConfig, LbmSolver, Phase};
use detailflow::par::Par;
use detailflow::world::World;

mod common;
use common::{compare, field, wavy, Rng};

fn sets(rng: &mut Rng, size: [usize; 3]) -> Vec<ControlSet> {
    // A loose cloud, partly outside the domain, with given velocities.
    let pts: Vec<[f32; 3]> = (0..60)
        .map(|_| [0, 1, 2].map(|a| -4.0 + (size[a].min(24) as f32 + 8.0) * rng.f()))
        .collect();
    let vel: Vec<[f32; 3]> = (0..60).map(|_| [0.02 * rng.f(), -0.01, 0.03 * rng.f()]).collect();
    let keys = Keys::fixed(&pts).unwrap().with_velocities(vec![vel]).unwrap();
    let cloud = ControlSet::new(
        "cloud",
        Motion::Keys(keys),
        SetParams {
            radius: Some(3.7),
            spacing: Some(1.5),
            w_a: 2e-3,
            w_v: 0.05,
            ..SetParams::default()
        },
    )
    .unwrap();
    // A sampled sphere moving in x, coarser radius (a second layer), repelling.
    let sphere = MovingSphere::new([10.3, 8.7, 6.1], 4.0, [0.01, 0.0, 0.0], 2.0).unwrap();
    let sphere = ControlSet::new(
        "sphere",
        Motion::Function(Box::new(sphere)),
        SetParams {
            w_a: -1e-3,
            w_v: 0.02,
            ..SetParams::default()
        },
    )
    .unwrap();
    vec![cloud, sphere]
}

/// The raster (blocks, early reject, vector rows) gives the forces of the
/// brute-force sum over all cells and all particles, for both modes, with a
/// free surface (fill-weighted samples, gas cells) and with gravity fading.
/// Tolerance: 2e-5 of the largest control force plus 1e-9 absolute (f32 sums
/// in a different order).

/// A walled lattice of `size` with a free surface: liquid below `floor` and
/// in the column `x0 < x < x1`, `z0 < z < z1` above it, gravity, the `wavy`
/// start.
fn pool(size: [usize; 3], floor: usize, [x0, x1, z0, z1]: [usize; 4]) -> LbmSolver {
    let mut cfg = LbmConfig::periodic(size, 0.6);
    cfg.faces = [[Face::Wall; 2]; 3];
    cfg.force_field = true;
    cfg.body_force = [0.0, -1e-5, 0.0];
    let mut lbm = LbmSolver::new(cfg).unwrap();
    lbm.enable_free_surface(FreeSurfaceConfig::default(), |x, y, z| {
        if y < floor || (x > x0 && x < x1 && z > z0 && z < z1) {
            Phase::Liquid
        } else {
            Phase::Gas
        }
    });
    lbm.initialise(wavy);
    lbm
}

/// One set of `n` drifting particles at random positions, some reaching past
/// the lattice's faces, with radius `h` and sample spacing `spacing`.
fn wide_set(seed: u64, n: usize, size: [usize; 3], h: f32, spacing: f32, w_a: f32) -> ControlSet {
    let mut rng = Rng(seed);
    let pts: Vec<[f32; 3]> = (0..n)
        .map(|_| [0, 1, 2].map(|a| -3.0 + (size[a] as f32 + 6.0) * rng.f()))
        .collect();
    let vel: Vec<[f32; 3]> = (0..n).map(|_| [-0.03 * rng.f(), 0.01, 0.02 * rng.f()]).collect();
    let keys = Keys::fixed(&pts).unwrap().with_velocities(vec![vel]).unwrap();
    ControlSet::new(
        "wide",
        Motion::Keys(keys),
        SetParams {
            radius: Some(h),
            spacing: Some(spacing),
            w_a,
            w_v: 0.05,
            ..SetParams::default()
        },
    )
    .unwrap()
}

#[test]
fn raster_with_early_reject_equals_brute_force() {
    let size = [45, 18, 13];
    let par = Par::threads(2).unwrap();
    for (mode, fade, free_surface) in [
        (ControlMode::DetailPreserving, false, false),
        (ControlMode::Direct, true, false),
        (ControlMode::DetailPreserving, true, true),
    ] {
        let mut cfg = LbmConfig::periodic(size, 0.6);
        cfg.force_field = true;
        cfg.body_force = [0.0, -1e-5, 0.0];
        if free_surface {
            cfg.faces = [[Face::Wall; 2]; 3];
        }
        let make = || {
            let mut lbm = LbmSolver::new(cfg.clone()).unwrap();
            if free_surface {
                lbm.enable_free_surface(FreeSurfaceConfig::default(), |_, y, _| {
                    if y < 9 {
                        Phase::Liquid
                    } else {
                        Phase::Gas
                    }
                });
            }
            lbm.initialise(wavy);
            let config = ControlConfig {
                mode,
                fade_gravity: fade,
                interval: 8,
                ..ControlConfig::lbm()
            };
            let ctl = LbmControl::new(sets(&mut Rng(11), size), config, &lbm).unwrap();
            (lbm, ctl)
        };
        let (mut lbm, mut ctl) = make();
        let reference = ctl.reference_forces(&lbm);
        ctl.update(&mut lbm, &par);
        // The same update right after the step's sweep, from the density and
        // velocity the sweep wrote while it collided (what a World does).
        let (mut swept, mut ctl_swept) = make();
        swept.stream_collide_with_moments(&par, ctl_swept.swept_mut());
        ctl_swept.update_swept(&mut swept, &par);
        let scale = reference
            .iter()
            .flatten()
            .fold(0.0f32, |m, &f| m.max((f - (-1e-5f32)).abs()))
            .max(1e-6);
        for (how, got) in [("before the sweep", field(&mut lbm)), ("after it", field(&mut swept))] {
            let mut worst = 0.0f32;
            for a in 0..3 {
                for c in 0..got[a].len() {
                    worst = worst.max((got[a][c] - reference[a][c]).abs());
                }
            }
            assert!(
                worst <= 2e-5 * scale + 1e-9,
                "{mode:?} fade {fade} fs {free_surface} {how}: worst difference {worst:e} of scale {scale:e}"
            );
        }
        let stats = ctl.stats;
        assert!(stats.blocks_visited < stats.blocks_total, "{stats:?}");
        assert!(scale > 1e-5, "the test must exercise real forces: {scale:e}");
    }
}

/// A kernel much wider than a raster block (h = 11 cells against blocks of
/// 8, as in the paper's T-junction, where h = 19.2): the rows each particle
/// reaches in a block are found per z as one interval of y, and the blocks
/// are gathered and scattered one work item each. Same forces as brute
/// force (tolerance as above), on a partly filled lattice with a free
/// surface, and bit for bit the same forces on one and on two threads; with
/// attraction and without it (the row form of eqs. 6, 7, 9).
#[test]
fn wide_kernels_equal_brute_force_on_any_thread_count() {
    let size = [44, 27, 21];
    let build = || pool(size, 12, [20, 30, 6, 14]);
    // with attraction, and without (the paper's T-junction: eqs. 6, 7, 9 a row at a time)
    for w_a in [1e-3f32, 0.0] {
        let (mut lbm, mut lbm2) = (build(), build());
        let make = |lbm: &LbmSolver| {
            let config = ControlConfig {
                mode: ControlMode::DetailPreserving,
                interval: 8,
                ..ControlConfig::lbm()
            };
            LbmControl::new(vec![wide_set(5, 40, size, 11.0, 4.4, w_a)], config, lbm).unwrap()
        };
        let mut one = make(&lbm);
        let reference = one.reference_forces(&lbm);
        one.update(&mut lbm, &Par::Seq);
        let mut two = make(&lbm2);
        two.update(&mut lbm2, &Par::threads(2).unwrap());
        let (got, got2) = (field(&mut lbm), field(&mut lbm2));
        assert!(got == got2, "one and two threads differ");
        let scale = reference
            .iter()
            .flatten()
            .fold(0.0f32, |m, &f| m.max((f - (-1e-5f32)).abs()))
            .max(1e-6);
        let worst = (0..3)
            .flat_map(|a| (0..got[a].len()).map(move |i| (a, i)))
            .map(|(a, i)| (got[a][i] - reference[a][i]).abs())
            .fold(0.0f32, f32::max);
        assert!(
            worst <= 2e-5 * scale + 1e-9,
            "w_a {w_a}: worst difference {worst:e} of scale {scale:e}"
        );
        assert!(scale > 1e-5, "the test must exercise real forces: {scale:e}");
        assert_eq!(one.stats.controlled_elements, two.stats.controlled_elements);
        assert!(one.stats.high_pass_energy == two.stats.high_pass_energy);
    }
}

/// A second update after the sets moved gives gravity back to the blocks no
/// kernel reaches any more.
#[test]
fn blocks_left_behind_return_to_gravity() {
    let size = [40, 16, 16];
    let mut cfg = LbmConfig::periodic(size, 0.6);
    cfg.force_field = true;
    cfg.body_force = [0.0, -1e-5, 0.0];
    let mut lbm = LbmSolver::new(cfg).unwrap();
    lbm.initialise(|_, _, _| (1.0, [0.01, 0.0, 0.0]));
    let keys = Keys::new(vec![0.0, 1.0], vec![vec![[5.0, 8.0, 8.0]], vec![[35.0, 8.0, 8.0]]]).unwrap();
    let set = ControlSet::new(
        "jump",
        Motion::Keys(keys),
        SetParams {
            radius: Some(3.0),
            w_v: 0.1,
            w_a: 1e-3,
            ..SetParams::default()
        },
    )
    .unwrap();
    let mut ctl = LbmControl::new(
        vec![set],
        ControlConfig {
            interval: 1,
            ..ControlConfig::lbm()
        },
        &lbm,
    )
    .unwrap();
    let par = Par::Seq;
    ctl.update(&mut lbm, &par);
    let before = field(&mut lbm);
    let c = 5 + size[0] * (8 + size[1] * 8);
    assert!(before[0][c] != 0.0);
    lbm.step(&par);
    let reference = ctl.reference_forces(&lbm);
    ctl.update(&mut lbm, &par);
    let after = field(&mut lbm);
    assert_eq!([after[0][c], after[1][c], after[2][c]], [0.0, -1e-5, 0.0]);
    let worst = (0..3)
        .flat_map(|a| (0..after[a].len()).map(move |i| (a, i)))
        .map(|(a, i)| (after[a][i] - reference[a][i]).abs())
        .fold(0.0f32, f32::max);
    assert!(worst < 1e-8, "worst {worst:e}");
}

/// Control mode off with `fade_gravity` asked for: no force but gravity acts,
/// inside the attraction zone too (gravity faded there would be control).
#[test]
fn mode_off_leaves_gravity_unfaded() {
    let size = [24, 16, 16];
    let g = [0.0, -1e-5, 0.0];
    let mut cfg = LbmConfig::periodic(size, 0.6);
    cfg.force_field = true;
    cfg.body_force = g;
    let mut lbm = LbmSolver::new(cfg).unwrap();
    lbm.initialise(|_, _, _| (1.0, [0.01, 0.0, 0.0]));
    let par = Par::Seq;
    for (mode, faded) in [(ControlMode::Off, false), (ControlMode::DetailPreserving, true)] {
        let target = MovingSphere::new([12.0, 8.0, 8.0], 4.0, [0.0; 3], 2.0).unwrap();
        let set = ControlSet::new(
            "target",
            Motion::Function(Box::new(target)),
            SetParams {
                w_a: 1e-3,
                w_v: 0.1,
                ..SetParams::default()
            },
        )
        .unwrap();
        let mut ctl = LbmControl::new(
            vec![set],
            ControlConfig {
                mode,
                interval: 1,
                fade_gravity: true,
                ..ControlConfig::lbm()
            },
            &lbm,
        )
        .unwrap();
        ctl.update(&mut lbm, &par);
        let f = field(&mut lbm);
        let centre = 12 + size[0] * (8 + size[1] * 8);
        if faded {
            assert!(
                f[1][centre] > g[1],
                "{mode:?}: gravity not faded at the target's centre: {}",
                f[1][centre]
            );
        } else {
            for a in 0..3 {
                assert!(
                    f[a].iter().all(|&x| x == g[a]),
                    "{mode:?}: axis {a} holds a force other than gravity"
                );
            }
        }
    }
}

/// Periodic 64³ box: a uniform coarse flow U0 plus 2D Taylor–Green vortices
/// of wavelength 8 cells, far below the control radius h = 10 (control
/// particles every 4 cells, target velocity V). One force update held over
/// 32 steps with a strength that blends fully (k ≈ 1). Measured in the
/// central 32³ (four whole wavelengths, ≥ h from the unwrapped faces):
/// the mean (coarse) velocity and the energy of the deviation from it, each
/// against an uncontrolled run over the same 32 steps.
///
/// * detail-preserving: the coarse velocity reaches V within 10 % of
///   |U0 − V|, and the vortex energy keeps ≥ 90 % of the free run's (eq. 9);
/// * direct: the coarse velocity reaches V too, but ≤ 30 % of the vortex
///   energy is left ("removes most of it").
#[test]
fn eq9_detail_preserving_keeps_small_vortices_direct_removes_them() {
    let n = 64;
    let (u0, v) = ([0.02f32, 0.0, 0.0], [0.0f32, 0.0, 0.03]);
    let k = std::f32::consts::TAU / 8.0;
    let amp = 0.02;
    let par = Par::threads(2).unwrap();
    let run = |mode: Option<ControlMode>| -> ([f64; 3], f64) {
        let mut cfg = LbmConfig::periodic([n; 3], 0.52);
        cfg.force_field = mode.is_some();
        let mut lbm = LbmSolver::new(cfg).unwrap();
        lbm.initialise(|x, y, _| {
            let (x, y) = (x as f32 + 0.5, y as f32 + 0.5);
            (
                1.0,
                [
                    u0[0] + amp * (k * x).sin() * (k * y).cos(),
                    -amp * (k * x).cos() * (k * y).sin(),
                    0.0,
                ],
            )
        });
        let mut world = World::new(lbm, par.clone());
        if let Some(mode) = mode {
            let mut pts = Vec::new();
            for z in 0..16 {
                for y in 0..16 {
                    for x in 0..16 {
                        pts.push([x, y, z].map(|c| 4.0 * c as f32 + 2.0));
                    }
                }
            }
            let vel = vec![v; pts.len()];
            let keys = Keys::fixed(&pts).unwrap().with_velocities(vec![vel]).unwrap();
            let set = ControlSet::new(
                "uniform",
                Motion::Keys(keys),
                SetParams {
                    w_v: 1.0,
                    ..SetParams::default()
                },
            )
            .unwrap();
            assert!((set.kernel().radius() - 10.0).abs() < 1e-4);
            let ctl = LbmControl::new(
                vec![set],
                ControlConfig {
                    mode,
                    ..ControlConfig::lbm()
                },
                &world.lbm,
            )
            .unwrap();
            world = world.with_control(ctl);
        }
        for _ in 0..32 {
            world.step().unwrap();
        }
        let (lo, hi) = (16, 48);
        let cells = ((hi - lo) as f64).powi(3);
        let mut mean = [0.0f64; 3];
        for z in lo..hi {
            for y in lo..hi {
                for x in lo..hi {
                    let m = world.lbm.moments(x, y, z);
                    for a in 0..3 {
                        mean[a] += m.u[a] as f64 / cells;
                    }
                }
            }
        }
        let mut energy = 0.0f64;
        for z in lo..hi {
            for y in lo..hi {
                for x in lo..hi {
                    let m = world.lbm.moments(x, y, z);
                    energy += (0..3).map(|a| (m.u[a] as f64 - mean[a]).powi(2)).sum::<f64>() * 0.5;
                }
            }
        }
        (mean, energy)
    };
    let (free_mean, free_energy) = run(None);
    let (dp_mean, dp_energy) = run(Some(ControlMode::DetailPreserving));
    let (direct_mean, direct_energy) = run(Some(ControlMode::Direct));
    let gap = |m: [f64; 3]| ((0..3).map(|a| (m[a] - v[a] as f64).powi(2)).sum::<f64>()).sqrt();
    let start_gap = gap(u0.map(|c| c as f64));
    eprintln!(
        "free: mean {free_mean:?} energy {free_energy:.4e}; detail-preserving: mean {dp_mean:?} energy {dp_energy:.4e} \
         ({:.1} %); direct: mean {direct_mean:?} energy {direct_energy:.4e} ({:.1} %)",
        100.0 * dp_energy / free_energy,
        100.0 * direct_energy / free_energy
    );
    assert!(gap(free_mean) > 0.9 * start_gap);
    assert!(
        gap(dp_mean) < 0.1 * start_gap,
        "detail-preserving coarse flow: {dp_mean:?}"
    );
    assert!(
        gap(direct_mean) < 0.1 * start_gap,
        "direct coarse flow: {direct_mean:?}"
    );
    assert!(
        dp_energy >= 0.9 * free_energy,
        "detail-preserving kept {dp_energy:e} of {free_energy:e}"
    );
    assert!(
        direct_energy <= 0.3 * free_energy,
        "direct kept {direct_energy:e} of {free_energy:e}"
    );
}

/// A closed 32 × 40 × 32 free-surface tank without gravity, liquid below
/// `level`; a target sphere of radius 6 cells sampled every 2 cells
/// (h = 5) at height `cy`. Returns the mean fill fraction inside the sphere
/// before and after `steps`, the control statistics, and the outcome.
fn target_run(w_a: f32, w_v: f32, mode: ControlMode, level: usize, cy: f32, steps: usize) -> (f32, f32, f64, f64) {
    let n = [32, 40, 32];
    let cfg = LbmConfig {
        size: n,
        faces: [[Face::Wall; 2]; 3],
        collision: detailflow::lbm::Collision::bgk(0.55),
        body_force: [0.0; 3],
        force_field: true,
    };
    let mut lbm = LbmSolver::new(cfg).unwrap();
    lbm.enable_free_surface(FreeSurfaceConfig::default(), |_, y, _| {
        if y < level {
            Phase::Liquid
        } else {
            Phase::Gas
        }
    });
    let sphere = MovingSphere::new([16.0, cy, 16.0], 6.0, [0.0; 3], 2.0).unwrap();
    let set = ControlSet::new(
        "target",
        Motion::Function(Box::new(sphere)),
        SetParams {
            w_a,
            w_v,
            ..SetParams::default()
        },
    )
    .unwrap();
    let ctl = LbmControl::new(
        vec![set],
        ControlConfig {
            mode,
            ..ControlConfig::lbm()
        },
        &lbm,
    )
    .unwrap();
    let mut world = World::new(lbm, Par::threads(2).unwrap()).with_control(ctl);
    let fill_in = |w: &World| {
        let (mut s, mut c) = (0.0, 0.0);
        for z in 0..n[2] {
            for y in 0..n[1] {
                for x in 0..n[0] {
                    let d2 = (x as f32 + 0.5 - 16.0).powi(2)
                        + (y as f32 + 0.5 - cy).powi(2)
                        + (z as f32 + 0.5 - 16.0).powi(2);
                    if d2 < 36.0 {
                        s += w.lbm.fill(x, y, z);
                        c += 1.0;
                    }
                }
            }
        }
        s / c
    };
    let before = fill_in(&world);
    let first_coverage = {
        world.step().unwrap();
        world.control.as_ref().unwrap().stats.mean_coverage
    };
    for k in 1..steps {
        if let Err(e) = world.step() {
            panic!("w_a {w_a} w_v {w_v} {mode:?}: stopped at step {k}: {e}");
        }
    }
    assert!(world.lbm.first_non_finite().is_none());
    let stats = world.control.as_ref().unwrap().stats;
    (before, fill_in(&world), first_coverage, stats.mean_coverage)
}

/// Attraction (w_a = 3e-3 cells/step²) pulls liquid up into an empty target
/// 3 cells above the surface: after 2000 steps the target is more than half
/// full (mean fill > 0.5; measured 0.74) and the mean coverage 1 − α_i of
/// its particles rose by more than 0.3 from its start.
#[test]
fn attraction_fills_an_empty_target() {
    let (before, after, cov0, cov1) = target_run(3e-3, 0.0, ControlMode::DetailPreserving, 12, 21.0, 2000);
    assert!(before == 0.0, "{before}");
    assert!(after > 0.5, "target fill {after}");
    assert!(cov1 > cov0 + 0.3, "coverage {cov0} -> {cov1}");
}

/// Repulsion (w_a = −3e-3) empties a target straddling the surface: its
/// mean fill falls from 0.5 to below 0.1 within 2000 steps.
#[test]
fn repulsion_empties_a_region() {
    let (before, after, _, _) = target_run(-3e-3, 0.0, ControlMode::DetailPreserving, 22, 22.0, 2000);
    assert!((before - 0.5).abs() < 0.05, "{before}");
    assert!(after < 0.1, "target fill {after}");
}

/// Strengths up to 1e6 in both modes: every step passes the stability check
/// (finite, lattice speed ≤ 0.35), the velocity force blends instead of
/// overshooting and the attraction stops at its terminal speed; a huge
/// attraction still fills the target (> 0.5).
#[test]
fn extreme_strengths_stay_finite_and_meaningful() {
    for (w_a, w_v, mode) in [
        (1e6, 0.0, ControlMode::DetailPreserving),
        (1e6, 1e6, ControlMode::Direct),
        (-1e6, 1e6, ControlMode::DetailPreserving),
        (0.0, 1e6, ControlMode::Direct),
    ] {
        let (_, after, _, _) = target_run(w_a, w_v, mode, 12, 21.0, 1500);
        if w_a > 0.0 {
            assert!(after > 0.5, "w_a {w_a} w_v {w_v}: target fill {after}");
        }
    }
}

/// The raster on nodes two cells apart (chosen by default for h ≥ 16 cells):
/// against the brute-force sum over every cell, on a partly filled lattice
/// with a free surface, both modes, with and without attraction.
/// Tolerances: rms within 1.5 % of the largest control force, at most 1 % of
/// the controlled cells off by more than 5 % of it, and in direct mode the
/// largest difference within 10 %. (Measured, h = 16: rms 0.3–0.9 %; direct
/// worst 2.5 % without attraction, 7.2 % with it, next to particles, where
/// the pull's direction turns within a cell; detail-preserving worst 27–34 %
/// in 0.3 % of the cells, where eq. 9's rule "no push past the control
/// velocity" switches the force on or off and the nodes move the switch by a
/// cell.) Bit for bit the same forces on one and two threads.
#[test]
fn nodes_approximate_brute_force() {
    let size = [64, 40, 36];
    let build = || pool(size, 15, [25, 45, 8, 26]);
    for (mode, w_a) in [
        (ControlMode::DetailPreserving, 0.0f32),
        (ControlMode::DetailPreserving, 1e-3),
        (ControlMode::Direct, 0.0),
        (ControlMode::Direct, 1e-3),
    ] {
        let (mut lbm, mut lbm2) = (build(), build());
        let make = |lbm: &LbmSolver, spacing: usize| {
            let config = ControlConfig {
                mode,
                interval: 8,
                node_spacing: spacing,
                ..ControlConfig::lbm()
            };
            LbmControl::new(vec![wide_set(29, 60, size, 16.0, 6.4, w_a)], config, lbm).unwrap()
        };
        // the automatic choice takes nodes at h = 16 for velocity sets, cells for attracting ones
        let auto = if w_a == 0.0 { 2 } else { 1 };
        assert_eq!(make(&lbm, 0).node_spacing(), auto, "h = 16, w_a {w_a}");
        assert_eq!(make(&lbm, 1).node_spacing(), 1);
        let mut one = make(&lbm, 2);
        let reference = one.reference_forces(&lbm);
        one.update(&mut lbm, &Par::Seq);
        let mut two = make(&lbm2, 2);
        two.update(&mut lbm2, &Par::threads(2).unwrap());
        let (got, got2) = (field(&mut lbm), field(&mut lbm2));
        assert!(got == got2, "one and two threads differ");
        let e = compare(&got, &reference, |_| true);
        e.check(&format!("{mode:?} w_a {w_a}: nodes against cells"), 0.015, 0.01);
        if mode == ControlMode::Direct {
            assert!(
                e.worst <= 0.1 * e.scale,
                "{mode:?} w_a {w_a}: worst {:e} of {:e}",
                e.worst,
                e.scale
            );
        }
        assert_eq!(one.stats.controlled_elements, two.stats.controlled_elements);
    }
}
