//! Edges of the control raster on nodes (`ControlConfig::node_spacing`,
//! `control/raster/nodes.rs`; paper eqs. 4–9 with the kernel of eq. 5
//! interpolated from nodes two cells apart): lattices whose sizes are not
//! multiples of the 8³ blocks (partial blocks at the far faces), kernels
//! reaching past the domain, a periodic axis (kernels do not wrap), the
//! choice of `node_spacing = 0`, sets of each kind (velocity only,
//! attraction only, repulsion, radii mixed), empty and inactive sets, and
//! rows a kernel left since the last update (they must hold gravity alone,
//! with the gravity fade on). Every comparison is against the brute force
//! `LbmControl::reference_forces`.

use detailflow::control::{ControlConfig, ControlMode, ControlSet, Keys, LbmControl, Motion, SetParams, Timing};
use detailflow::lbm::{Face, FreeSurfaceConfig, LbmConfig, LbmSolver, Phase};
use detailflow::par::Par;

mod common;
use common::{compare, field, wavy, Error, Rng, G};

/// A lattice with a free surface (liquid below `level` and in a column), x
/// periodic or walled, gravity `G`.
fn lattice(size: [usize; 3], level: usize, periodic_x: bool) -> LbmSolver {
    let mut cfg = LbmConfig::periodic(size, 0.6);
    cfg.faces = [[Face::Wall; 2]; 3];
    if periodic_x {
        cfg.faces[0] = [Face::Periodic; 2];
    }
    cfg.force_field = true;
    cfg.body_force = G;
    let mut lbm = LbmSolver::new(cfg).unwrap();
    let [nx, _, nz] = size;
    lbm.enable_free_surface(FreeSurfaceConfig::default(), |x, y, z| {
        if y < level || (x > nx / 3 && x < 2 * nx / 3 && z > nz / 4 && z < 3 * nz / 4) {
            Phase::Liquid
        } else {
            Phase::Gas
        }
    });
    lbm.initialise(wavy);
    lbm
}

fn cloud_set(name: &str, pts: &[[f32; 3]], vel: &[[f32; 3]], h: f32, w_a: f32, w_v: f32) -> ControlSet {
    let keys = Keys::fixed(pts).unwrap().with_velocities(vec![vel.to_vec()]).unwrap();
    ControlSet::new(
        name,
        Motion::Keys(keys),
        SetParams {
            radius: Some(h),
            spacing: Some(h / 2.5),
            w_a,
            w_v,
            ..SetParams::default()
        },
    )
    .unwrap()
}

/// `n` particles uniformly in the box `lo..hi` with small velocities.
fn cloud(rng: &mut Rng, n: usize, lo: [f32; 3], hi: [f32; 3]) -> (Vec<[f32; 3]>, Vec<[f32; 3]>) {
    let pts = (0..n)
        .map(|_| [0, 1, 2].map(|a| lo[a] + (hi[a] - lo[a]) * rng.f()))
        .collect();
    let vel = (0..n)
        .map(|_| [-0.03 * rng.f(), 0.01 + 0.01 * rng.f(), 0.02 * rng.f()])
        .collect();
    (pts, vel)
}

fn control(lbm: &LbmSolver, sets: Vec<ControlSet>, mode: ControlMode, spacing: usize, fade: bool) -> LbmControl {
    let config = ControlConfig {
        mode,
        interval: 8,
        fade_gravity: fade,
        node_spacing: spacing,
        ..ControlConfig::lbm()
    };
    LbmControl::new(sets, config, lbm).unwrap()
}

/// Forces against the reference over all cells: (largest control force
/// `|f − g|` of the reference, rms and largest difference, the share of the
/// cells with control or difference off by more than 5 % of the largest force).

/// Cells farther than `reach` from every particle of `pts` hold gravity
/// exactly; returns how many were checked.
fn far_cells_hold_gravity(got: &[Vec<f32>; 3], size: [usize; 3], pts: &[[f32; 3]], reach: f32, what: &str) -> usize {
    let [nx, ny, _] = size;
    let mut checked = 0;
    for (i, &fx) in got[0].iter().enumerate() {
        let c = [i % nx, (i / nx) % ny, i / (nx * ny)].map(|c| c as f32 + 0.5);
        let near = pts
            .iter()
            .any(|p| (0..3).map(|a| (p[a] - c[a]).powi(2)).sum::<f32>() < reach * reach);
        if near {
            continue;
        }
        checked += 1;
        let f = [fx, got[1][i], got[2][i]];
        assert_eq!(
            f, G,
            "{what}: cell {c:?}, beyond {reach} of every particle, holds {f:?}"
        );
    }
    checked
}

/// Lattice 45 × 29 × 19 (every axis ends in a partial block: 5, 5 and 3
/// cells), h = 16, particles spread over and up to 6 cells beyond the far
/// corner (kernels cut by three far faces), x periodic. Nodes against brute
/// force, with and without attraction and gravity fade. Direct mode: rms
/// within 1 % of the largest control force and the largest difference within
/// 10 %, over all cells and over the partial blocks alone (measured: rms
/// 0.22–0.38 %, 0.22–0.51 % in the partial blocks, worst 1.3–4.8 %).
/// Detail-preserving: rms within 2.5 %, at most 1 % of the cells off by more
/// than 5 % (measured: rms 1.6–1.8 %, 0.10–0.43 % of the cells, worst 80–91 %,
/// where eq. 9's rule "no push past the control velocity" switches and the
/// nodes move the switch by a cell). Cells farther than h + √3 from every
/// particle (no node within h weighs them) hold gravity exactly, so no kernel
/// wraps the periodic x faces; one and two threads bit for bit; the update
/// right after the sweep (`update_swept`, against the state the sweep
/// collided with) within the same bounds.
#[test]
fn partial_blocks_at_the_far_faces() {
    let size = [45usize, 29, 19];
    let [nx, ny, nz] = size;
    let mut rng = Rng(41);
    let (pts, vel) = cloud(&mut rng, 40, [22.0, 10.0, 6.0], [51.0, 35.0, 25.0]);
    let partial = |i: usize| i % nx >= 40 || (i / nx) % ny >= 24 || i / (nx * ny) >= 16;
    for (mode, w_a, fade) in [
        (ControlMode::DetailPreserving, 1e-3f32, true),
        (ControlMode::DetailPreserving, 0.0, false),
        (ControlMode::Direct, 1e-3, true),
        (ControlMode::Direct, 0.0, false),
    ] {
        let bounds = |e: &Error, scale: f32, what: &str| match mode {
            ControlMode::Direct => {
                assert!(
                    e.rms <= 0.01 * scale,
                    "{mode:?} w_a {w_a} {what}: rms {:e} of {scale:e}",
                    e.rms
                );
                assert!(
                    e.worst <= 0.1 * scale,
                    "{mode:?} w_a {w_a} {what}: worst {:e} of {scale:e}",
                    e.worst
                );
            }
            _ => {
                assert!(
                    e.rms <= 0.025 * scale,
                    "{mode:?} w_a {w_a} {what}: rms {:e} of {scale:e}",
                    e.rms
                );
                assert!(e.off <= 0.01, "{mode:?} w_a {w_a} {what}: {} of the cells off", e.off);
            }
        };
        let make = |lbm: &LbmSolver, spacing| {
            control(
                lbm,
                vec![cloud_set("corner", &pts, &vel, 16.0, w_a, 0.05)],
                mode,
                spacing,
                fade,
            )
        };
        let (mut one, mut two) = (lattice(size, 12, true), lattice(size, 12, true));
        let mut a = make(&one, 2);
        assert_eq!(a.node_spacing(), 2);
        let reference = a.reference_forces(&one);
        a.update(&mut one, &Par::Seq);
        let mut b = make(&two, 2);
        b.update(&mut two, &Par::threads(2).unwrap());
        let (got, got2) = (field(&mut one), field(&mut two));
        assert!(got == got2, "{mode:?} w_a {w_a}: one and two threads differ");
        let all = compare(&got, &reference, |_| true);
        let edge = compare(&got, &reference, partial);
        println!(
            "{mode:?} w_a {w_a} fade {fade}: rms {:.2e} worst {:.2e} off {:.3} %; partial blocks rms {:.2e} worst {:.2e}; of {:.2e}",
            all.rms / all.scale,
            all.worst / all.scale,
            100.0 * all.off,
            edge.rms / all.scale,
            edge.worst / all.scale,
            all.scale
        );
        assert!(
            all.scale > 1e-5 && edge.scale > 0.1 * all.scale,
            "real forces, in the partial blocks too"
        );
        bounds(&all, all.scale, "all cells");
        bounds(&edge, all.scale, "partial blocks");
        let checked = far_cells_hold_gravity(&got, size, &pts, 16.0 + 3f32.sqrt(), "nodes");
        assert!(checked > nx * ny * nz / 10, "{checked} far cells");
        // particles reach x = 51, so a kernel wrapping the periodic x faces would reach x = 0
        let wrapped = (0..ny * nz).map(|r| r * nx).any(|i| got[1][i] != G[1]);
        assert!(!wrapped, "a kernel wrapped the periodic x faces");

        // right after the sweep, from the moments it collided with: the state
        // before it (the populations in between are not a complete step)
        let mut swept = lattice(size, 12, true);
        let mut c = make(&swept, 2);
        let reference = c.reference_forces(&swept);
        swept.stream_collide_with_moments(&Par::Seq, c.swept_mut());
        c.update_swept(&mut swept, &Par::Seq);
        let e = compare(&field(&mut swept), &reference, |_| true);
        bounds(&e, e.scale, "after the sweep");
    }
}

/// `node_spacing = 0` puts the raster on nodes only when there are sets and
/// every radius is at least 16 cells, 24 for a set that attracts or repels
/// (inactive sets count, as their radius is known before they act); 1 and 2
/// are taken as given; 3 and 4 are refused.
#[test]
fn the_automatic_choice() {
    let lbm = lattice([16, 16, 16], 8, false);
    let p = [[8.0f32, 8.0, 8.0], [9.0, 8.0, 8.0]];
    let v = [[0.0f32; 3]; 2];
    let set = |h: f32| cloud_set("s", &p, &v, h, 0.0, 0.1);
    let mut later = set(20.0);
    later.params.timing = Timing {
        start: 1e9,
        ..Timing::default()
    };
    let spacing =
        |sets: Vec<ControlSet>, s: usize| control(&lbm, sets, ControlMode::DetailPreserving, s, false).node_spacing();
    assert_eq!(spacing(vec![], 0), 1, "no sets");
    assert_eq!(spacing(vec![set(15.99)], 0), 1, "h below 16");
    assert_eq!(spacing(vec![set(1.0)], 0), 1, "tiny h");
    assert_eq!(spacing(vec![set(16.0)], 0), 2);
    assert_eq!(spacing(vec![set(16.0), set(4.0)], 0), 1, "mixed radii");
    assert_eq!(spacing(vec![set(16.0), set(30.0)], 0), 2);
    assert_eq!(spacing(vec![set(16.0), later], 0), 2, "an inactive set counts");
    let pull = |h: f32, w_a: f32| cloud_set("a", &p, &v, h, w_a, 0.1);
    assert_eq!(spacing(vec![pull(16.0, 1e-3)], 0), 1, "attracting, h below 24");
    assert_eq!(spacing(vec![pull(23.9, -1e-3)], 0), 1, "repelling, h below 24");
    assert_eq!(spacing(vec![pull(24.0, 1e-3)], 0), 2);
    assert_eq!(spacing(vec![set(16.0), pull(24.0, -1e-3)], 0), 2);
    assert_eq!(
        spacing(vec![set(30.0), pull(20.0, 1e-3)], 0),
        1,
        "one attracting set of h < 24"
    );
    assert_eq!(spacing(vec![set(40.0)], 1), 1);
    assert_eq!(spacing(vec![set(3.0)], 2), 2);
    for s in [3, 4] {
        let config = ControlConfig {
            node_spacing: s,
            ..ControlConfig::lbm()
        };
        let e = LbmControl::new(vec![set(16.0)], config, &lbm).err().expect("refused");
        assert!(e.to_string().contains("node_spacing"), "{e}");
    }
}

/// The sets of one case of [`sets_of_each_kind`] from a sphere maker and a cloud.
type Build = fn(&dyn Fn(&str, f32, f32) -> ControlSet, &[[f32; 3]], &[[f32; 3]]) -> Vec<ControlSet>;

/// Sets of each kind on nodes, h = 16, on a 45 × 29 × 19 lattice: a
/// sampled sphere (radius 12, spacing h / 2.5) around (34, 18, 12), cut by
/// the far x face, velocity only, attraction only (w_v = 0) or repulsion
/// only (w_a < 0); and three layers with a second radius (h = 22, a random
/// cloud) beside it. Nodes against brute force, gravity fade on, both modes.
/// Tolerances: velocity only and the layers rms within 1.5 % of the largest
/// control force, at most 1 % of the cells off by more than 5 % (measured:
/// rms 0.19–0.46 %, at most 0.016 % of the cells); attraction or repulsion
/// alone rms within 3 %, at most 4 % of the cells off (measured: rms 1.9 %,
/// 2.4 % of the cells, worst 30 %: the pull's direction turns within a cell
/// next to each particle, and the nodes smooth it).
#[test]
fn sets_of_each_kind() {
    use detailflow::control::functions::MovingSphere;
    let size = [45usize, 29, 19];
    let sphere = |name: &str, w_a: f32, w_v: f32| {
        let f = MovingSphere::new([34.0, 18.0, 12.0], 12.0, [0.01, 0.0, 0.0], 6.4).unwrap();
        ControlSet::new(
            name,
            Motion::Function(Box::new(f)),
            SetParams {
                radius: Some(16.0),
                w_a,
                w_v,
                ..SetParams::default()
            },
        )
        .unwrap()
    };
    let mut rng = Rng(7);
    let (p2, v2) = cloud(&mut rng, 12, [0.0, 0.0, 0.0], [45.0, 29.0, 19.0]);
    let cases: [(&str, Build, f32, f32); 4] = [
        ("velocity", |s, _, _| vec![s("velocity", 0.0, 0.05)], 0.015, 0.01),
        ("attraction", |s, _, _| vec![s("attraction", 2e-3, 0.0)], 0.03, 0.04),
        ("repulsion", |s, _, _| vec![s("repulsion", -2e-3, 0.0)], 0.03, 0.04),
        (
            "layers, h 16 and 22",
            |s, p, v| {
                vec![
                    s("velocity", 0.0, 0.05),
                    cloud_set("repulsion", p, v, 22.0, -1e-3, 0.0),
                    cloud_set("attraction", p, v, 22.0, 1e-3, 0.02),
                ]
            },
            0.015,
            0.01,
        ),
    ];
    for (name, build, tol_rms, tol_off) in cases {
        for mode in [ControlMode::DetailPreserving, ControlMode::Direct] {
            let mut lbm = lattice(size, 12, false);
            // asked for explicitly: the automatic choice keeps attracting sets of h < 24 on cells
            let mut ctl = control(&lbm, build(&sphere, &p2, &v2), mode, 2, true);
            assert_eq!(ctl.node_spacing(), 2, "{name}");
            let reference = ctl.reference_forces(&lbm);
            ctl.update(&mut lbm, &Par::Seq);
            compare(&field(&mut lbm), &reference, |_| true).check(&format!("{name} {mode:?}"), tol_rms, tol_off);
        }
    }
}

/// The radius from which the automatic choice puts an attracting set on
/// nodes (h = 24): an attraction-only (and a repulsion-only) sampled sphere
/// of radius 18 (spacing h / 2.5) on a 72 × 48 × 40 pool, gravity fade on,
/// both modes, meets the bounds the velocity sets meet at h = 16: rms within
/// 1.5 % of the largest control force, at most 1 % of the cells off by more
/// than 5 %.
#[test]
fn attracting_sets_at_the_automatic_radius() {
    use detailflow::control::functions::MovingSphere;
    let size = [72usize, 48, 40];
    for w_a in [2e-3f32, -2e-3] {
        for mode in [ControlMode::DetailPreserving, ControlMode::Direct] {
            let f = MovingSphere::new([40.0, 22.0, 20.0], 18.0, [0.01, 0.0, 0.0], 9.6).unwrap();
            let set = ControlSet::new(
                "pull",
                Motion::Function(Box::new(f)),
                SetParams {
                    radius: Some(24.0),
                    w_a,
                    w_v: 0.0,
                    ..SetParams::default()
                },
            )
            .unwrap();
            let mut lbm = lattice(size, 20, false);
            let mut ctl = control(&lbm, vec![set], mode, 0, true);
            assert_eq!(ctl.node_spacing(), 2, "h = 24 goes on nodes");
            let reference = ctl.reference_forces(&lbm);
            ctl.update(&mut lbm, &Par::Seq);
            compare(&field(&mut lbm), &reference, |_| true).check(&format!("w_a {w_a} {mode:?}"), 0.015, 0.01);
        }
    }
}

/// Three updates of one set (h = 16, attraction and velocity, gravity
/// fade on) that jumps between them: at t = 1 the kernel has left rows of
/// blocks it still reaches (liquid rows that held forces, now χ = 0 at every
/// node around them), at t = 2 the set's window has closed. Each update
/// equals brute force (cells: 2e-5 of the largest force; nodes: the rms
/// bound above), the rows left behind hold gravity exactly, and after the
/// window closes every cell does. Both rasters; one and two threads bit
/// for bit at each update.
#[test]
fn rows_left_behind_get_gravity_alone() {
    let size = [64usize, 48, 48];
    let [nx, ny, _] = size;
    let a = vec![[26.0f32, 12.0, 12.0], [30.0, 14.0, 11.0]];
    let b = vec![[44.0f32, 28.0, 28.0], [46.0, 30.0, 29.0]];
    for spacing in [1usize, 2] {
        let mut lbm = lattice(size, 48, false); // all liquid
        let mut seq = lattice(size, 48, false); // the same on one thread
        let make = || {
            let keys = Keys::new(vec![0.0, 1.0], vec![a.clone(), b.clone()])
                .unwrap()
                .with_velocities(vec![vec![[0.02, 0.01, 0.0]; 2]; 2])
                .unwrap();
            ControlSet::new(
                "jump",
                Motion::Keys(keys),
                SetParams {
                    radius: Some(16.0),
                    spacing: Some(6.4),
                    w_a: 2e-3,
                    w_v: 0.05,
                    timing: Timing {
                        end: 1.5,
                        ..Timing::default()
                    },
                },
            )
            .unwrap()
        };
        let mut ctl = control(&lbm, vec![make()], ControlMode::DetailPreserving, spacing, true);
        let mut ctl_seq = control(&seq, vec![make()], ControlMode::DetailPreserving, spacing, true);
        assert_eq!(ctl.node_spacing(), spacing);
        let par = Par::threads(2).unwrap();
        // the row y = 8, z = 8 of the block at (24, 8, 8): reached from a, not from b
        let row = |f: &[Vec<f32>; 3]| {
            (24..32)
                .map(|x| [0, 1, 2].map(|c| f[c][x + nx * (8 + ny * 8)]))
                .collect::<Vec<_>>()
        };
        for (t, pts) in [(0u64, Some(&a)), (1, Some(&b)), (2, None)] {
            while lbm.time() < t {
                lbm.step(&par);
                seq.step(&Par::Seq);
            }
            let reference = ctl.reference_forces(&lbm);
            ctl.update(&mut lbm, &par);
            ctl_seq.update(&mut seq, &Par::Seq);
            let got = field(&mut lbm);
            assert!(
                got == field(&mut seq),
                "spacing {spacing} t {t}: one and two threads differ"
            );
            let e = compare(&got, &reference, |_| true);
            let what = format!("spacing {spacing} t {t}");
            match spacing {
                1 => assert!(
                    e.worst <= 2e-5 * e.scale + 1e-9,
                    "{what}: worst {:e} of {:e}",
                    e.worst,
                    e.scale
                ),
                _ => assert!(e.rms <= 0.015 * e.scale, "{what}: rms {:e} of {:e}", e.rms, e.scale),
            }
            match (t, pts) {
                (0, _) => assert!(
                    row(&got).iter().all(|f| *f != G),
                    "{what}: the row is controlled at first"
                ),
                (_, Some(p)) => {
                    assert!(row(&got).iter().all(|f| *f == G), "{what}: {:?}", row(&got));
                    far_cells_hold_gravity(&got, size, p, 16.0 + 3f32.sqrt(), &what);
                }
                (_, None) => {
                    assert!(e.scale == 0.0, "{what}: the closed window leaves no control");
                    far_cells_hold_gravity(&got, size, &[], 0.0, &what);
                }
            }
        }
    }
}

/// No sets, an empty set, or a set wholly outside the lattice: the update
/// on nodes leaves gravity in every cell.
#[test]
fn nothing_to_control() {
    let size = [21usize, 13, 11];
    for sets in [
        vec![],
        vec![cloud_set("empty", &[], &[], 16.0, 1e-3, 0.1)],
        vec![cloud_set(
            "outside",
            &[[-20.0, 5.0, 5.0]],
            &[[0.1, 0.0, 0.0]],
            16.0,
            1e-3,
            0.1,
        )],
    ] {
        let mut lbm = lattice(size, 6, false);
        let mut ctl = control(&lbm, sets, ControlMode::DetailPreserving, 2, true);
        ctl.update(&mut lbm, &Par::threads(2).unwrap());
        far_cells_hold_gravity(&field(&mut lbm), size, &[], 0.0, "no control");
        assert_eq!(ctl.stats.controlled_elements, 0);
    }
}

/// `node_spacing = 2` asked for explicitly is taken at any radius, and its
/// error falls with h: a sampled sphere (radius 10, spacing h / 2.5),
/// velocity and attraction, detail-preserving, h = 3, 5, 8, 16. The rms
/// difference from brute force (share of the largest control force) falls
/// at each larger h and is within 1.5 % at h = 16 (measured: 6.7 %, 3.5 %,
/// 2.2 %, 0.74 %; with 44 %, 14 %, 5.9 %, 0.42 % of the cells off by more
/// than 5 %): below h = 16 the automatic choice keeps every cell.
#[test]
fn explicit_nodes_at_small_radii() {
    use detailflow::control::functions::MovingSphere;
    let size = [48usize, 40, 40];
    let mut last = f32::INFINITY;
    for h in [3.0f32, 5.0, 8.0, 16.0] {
        let mut lbm = lattice(size, 16, false);
        let sphere = MovingSphere::new([24.0, 20.0, 20.0], 10.0, [0.01, 0.0, 0.0], h / 2.5).unwrap();
        let set = ControlSet::new(
            "s",
            Motion::Function(Box::new(sphere)),
            SetParams {
                radius: Some(h),
                w_a: 2e-3,
                w_v: 0.05,
                ..SetParams::default()
            },
        )
        .unwrap();
        let mut ctl = control(&lbm, vec![set], ControlMode::DetailPreserving, 2, false);
        assert_eq!(ctl.node_spacing(), 2);
        let reference = ctl.reference_forces(&lbm);
        ctl.update(&mut lbm, &Par::Seq);
        let e = compare(&field(&mut lbm), &reference, |_| true);
        let rms = e.rms / e.scale;
        println!(
            "h {h}: rms {rms:.2e} worst {:.2e}, {:.3} % of the cells off by more than 5 %",
            e.worst / e.scale,
            100.0 * e.off
        );
        assert!(e.scale > 1e-5);
        assert!(rms < last, "h {h}: rms {rms:e} not below {last:e}");
        last = rms;
    }
    assert!(last <= 0.015, "h 16: rms {last:e}");
}

/// Axes shorter than one block (13 × 6 × 5: every block is partial, two
/// axes hold a single one), h = 16, 12 particles in and up to 4 cells around
/// it, attraction and velocity, gravity fade. Nodes against brute force:
/// direct rms within 2 % of the largest control force and worst within 10 %
/// (measured 1.3 %, 4.4 %: twelve kernels crowded into a few hundred cells),
/// detail-preserving rms within 3 % and worst within 15 % (measured 1.75 %,
/// 6.0 %); one and two threads bit for bit.
#[test]
fn axes_shorter_than_a_block() {
    let size = [13usize, 6, 5];
    let mut rng = Rng(3);
    let (pts, vel) = cloud(&mut rng, 12, [-4.0, -4.0, -4.0], [17.0, 10.0, 9.0]);
    for mode in [ControlMode::Direct, ControlMode::DetailPreserving] {
        let (mut one, mut two) = (lattice(size, 3, false), lattice(size, 3, false));
        let make = |lbm: &LbmSolver| control(lbm, vec![cloud_set("c", &pts, &vel, 16.0, 1e-3, 0.05)], mode, 2, true);
        let mut a = make(&one);
        assert_eq!(a.node_spacing(), 2);
        let reference = a.reference_forces(&one);
        a.update(&mut one, &Par::Seq);
        make(&two).update(&mut two, &Par::threads(2).unwrap());
        let got = field(&mut one);
        assert!(got == field(&mut two), "{mode:?}: one and two threads differ");
        let e = compare(&got, &reference, |_| true);
        e.print(&format!("{mode:?}"));
        assert!(e.scale > 1e-5);
        match mode {
            ControlMode::Direct => assert!(e.rms <= 0.02 * e.scale && e.worst <= 0.1 * e.scale),
            _ => assert!(e.rms <= 0.03 * e.scale && e.worst <= 0.15 * e.scale),
        }
    }
}
