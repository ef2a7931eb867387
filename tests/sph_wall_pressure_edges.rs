//! Edge cases of `DfsphConfig::wall_pressure` (`sph.wall_pressure`, Band et al. 2018 pressure boundaries):
//!
//! * two overlapping `[[obstacle]]` boxes: the overlap's lattice sites are held once (they were doubled, their
//!   wall part above 1, and with wall pressures the first step threw a particle out of the domain); the scene runs
//!   like the same solid given without overlap;
//! * a mesh obstacle resting on the lattice floor: lattice samples with mesh samples in reach carry no row (their
//!   wall part is not a lattice continuation, a constraint the fluid cannot meet), so wall pressures lose no more
//!   particles than Akinci's term alone (before: 970 of 972 lost in 40 steps, none without);
//! * mesh obstacle + removal on a stability violation + reorders (`reorder_interval` 0 and 3): finite, and 1 and 2
//!   threads agree bit for bit (positions, velocities, wall pressures);
//! * an empty fluid, and fluid out of the walls' reach: no row, wall pressures 0, the same run as without;
//! * walls of a mesh container only (no lattice sample): the same run as without, bit for bit;
//! * control forces on top (a scene with a sphere control set): 1 and 2 threads agree bit for bit;
//! * `sph.wall_pressure` with `pressure = "mueller"`, and an `output.checkpoint` that is not a positive time, are
//!   refused naming file and line.

use detailflow::geometry::TriMesh;
use detailflow::par::Par;
use detailflow::scene::{Pressure, SphScene};
use detailflow::sph::{
    box_lattice, Boundary, CubicSpline, Dfsph, DfsphConfig, MeshWall, OnViolation, SphConfig, SphSolver,
};
use glam::Vec3;
use std::path::Path;

const D: f32 = 0.02;

fn dfsph(wall_pressure: bool) -> Dfsph {
    Dfsph::new(DfsphConfig {
        wall_pressure,
        ..DfsphConfig::default()
    })
}

/// Positions, velocities and wall pressures, as bits.
fn state<P: detailflow::sph::PressureSolver>(sph: &SphSolver<CubicSpline, P>) -> (Vec<[u32; 6]>, Vec<u32>) {
    let p = sph.particles();
    let pv = (0..p.len())
        .map(|i| {
            let (x, v) = (p.position(i), p.velocity(i));
            [x[0], x[1], x[2], v[0], v[1], v[2]].map(f32::to_bits)
        })
        .collect();
    let mut pb = Vec::new();
    sph.boundary_pressures(&mut pb);
    (pv, pb.iter().map(|v| v.to_bits()).collect())
}

/// Lattice fluid in `[0, hi]` but not within 0.6 d of the box `[lo, hi]` of a mesh cube (its faces lie half a
/// spacing from lattice points: the nearest fluid starts 1.5 d from them).
fn fluid_around(hi: [f32; 3], cube: ([f32; 3], [f32; 3])) -> Vec<[f32; 3]> {
    let m = 0.6 * D;
    box_lattice([0.0; 3], hi, D)
        .into_iter()
        .filter(|p| !(0..3).all(|a| p[a] > cube.0[a] - m && p[a] < cube.1[a] + m))
        .collect()
}

fn all_finite(s: &(Vec<[u32; 6]>, Vec<u32>)) -> bool {
    s.0.iter().flatten().chain(&s.1).all(|&b| f32::from_bits(b).is_finite())
}

const L_SCENE: &str = r#"
solver = "sph"
duration = 0.5
[domain]
size = [0.24, 0.24, 0.24]
[fluid]
viscosity = 1e-6
gravity = [0.0, -9.81, 0.0]
[sph]
spacing = 0.02
wall_pressure = true
[[liquid]]
box = { min = [0.0, 0.0, 0.0], max = [0.24, 0.16, 0.24] }
[[obstacle]]
box = { min = [0.06, 0.0, 0.06], max = [0.18, 0.06, 0.18] }
[[obstacle]]
box = { min = [0.06, Y0, 0.06], max = [0.12, 0.12, 0.18] }
"#;

/// An L-shaped solid made of two overlapping boxes, with wall pressures, 60 steps: no error, no particle lost,
/// max speed below 0.5 m/s (measured 0.146, as for the same solid without overlap; 0.595 with Akinci's term
/// alone). Before the fix: step 0 failed (a particle left the domain).
#[test]
fn overlapping_box_obstacles_run_with_wall_pressure() {
    let par = Par::Seq;
    let text = |y0: &str| L_SCENE.replace("Y0", y0);
    let path = Path::new("l.toml");
    let (s, apart) = (
        SphScene::parse(&text("0.0"), path).unwrap(),
        SphScene::parse(&text("0.06"), path).unwrap(),
    );
    // the overlap is held once
    assert_eq!(s.boundary().unwrap().len(), apart.boundary().unwrap().len());
    let Pressure::Dfsph(c) = s.pressure() else {
        unreachable!()
    };
    assert!(c.wall_pressure);
    let mut w = s.world(Dfsph::new(c), &par).unwrap();
    let n = w.sph.particles().len();
    let mut vmax = 0.0f32;
    for step in 0..60 {
        w.step(&par).unwrap_or_else(|e| panic!("step {step}: {e}"));
        let p = w.sph.particles();
        for i in 0..p.len() {
            let v = p.velocity(i);
            vmax = vmax.max((v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt());
        }
    }
    assert_eq!(w.sph.particles().len(), n);
    assert!(vmax < 0.5, "max speed {vmax} m/s");
}

/// `Boundary::add_lattice_points` leaves out sites it already holds.
#[test]
fn doubled_lattice_sites_are_held_once() {
    let pts = box_lattice([0.0; 3], [0.1, 0.04, 0.1], D);
    let mut b = Boundary::new();
    b.add_lattice_points(&pts);
    b.add_lattice_points(&pts[pts.len() / 2..]);
    assert_eq!(b.len(), pts.len());
}

/// Zero gravity, 972 particles at rest around a mesh cube whose bottom face lies on the lattice floor, 40 steps
/// with `on_violation = remove` (density band widened to 3 ρ0): wall pressures lose no more particles than
/// Akinci's term alone (measured 0 and 0; before the fix 970 and 0).
#[test]
fn mesh_on_lattice_floor_is_no_worse_with_wall_pressure() {
    let par = Par::Seq;
    let run = |wp: bool| {
        let mut walls = Boundary::new();
        walls.add_tank([0.0; 3], [0.24; 3], D, 2, false);
        let (lo, hi) = ([0.08, 0.0, 0.08], [0.16, 0.08, 0.16]);
        let cube = TriMesh::cuboid(Vec3::from(lo), Vec3::from(hi));
        walls.add_mesh(&cube, D, MeshWall::Obstacle, 2).unwrap();
        let mut cfg = SphConfig::water(D, ([-0.1; 3], [0.34; 3]));
        cfg.gravity = [0.0; 3];
        cfg.density_band = [0.05, 3.0];
        cfg.on_violation = OnViolation::Remove;
        let mut sph = SphSolver::<CubicSpline, _>::new(cfg, dfsph(wp), walls, &par).unwrap();
        sph.add_fluid(&fluid_around([0.24, 0.16, 0.24], (lo, hi)), |_| [0.0; 3])
            .unwrap();
        assert_eq!(sph.particles().len(), 972);
        for _ in 0..40 {
            sph.step(&par).unwrap();
        }
        sph.removed()
    };
    let (off, on) = (run(false), run(true));
    eprintln!("removed: {off} with Akinci's term alone, {on} with wall pressures");
    assert!(on <= off, "{on} removed with wall pressures, {off} without");
}

/// A floating mesh cube in an open lattice tank, a few particles thrown out of the top (removed), reorders every
/// step (default), never and every 3 steps: 1 and 2 threads agree bit for bit and everything stays finite.
#[test]
fn mesh_removal_reorder_threads_agree() {
    let run = |threads: usize, reorder: u64| {
        let par = Par::threads(threads).unwrap();
        let mut walls = Boundary::new();
        walls.add_tank([0.0; 3], [0.24, 0.2, 0.24], D, 2, true);
        let (lo, hi) = ([0.08, 0.06, 0.08], [0.16, 0.12, 0.16]);
        let cube = TriMesh::cuboid(Vec3::from(lo), Vec3::from(hi));
        walls.add_mesh(&cube, D, MeshWall::Obstacle, 2).unwrap();
        let mut cfg = SphConfig::water(D, ([-0.1; 3], [0.34, 0.26, 0.34]));
        cfg.on_violation = OnViolation::Remove;
        cfg.reorder_interval = reorder;
        let mut sph = SphSolver::<CubicSpline, _>::new(cfg, dfsph(true), walls, &par).unwrap();
        sph.add_fluid(&fluid_around([0.24, 0.16, 0.24], (lo, hi)), |_| [0.0; 3])
            .unwrap();
        let jet = [[0.03, 0.19, 0.03], [0.21, 0.19, 0.21], [0.03, 0.19, 0.21]];
        sph.add_fluid(&jet, |_| [0.0, 3.0, 0.0]).unwrap();
        for _ in 0..30 {
            sph.step(&par).unwrap();
        }
        assert_eq!(sph.removed(), 3, "the jet leaves the domain");
        state(&sph)
    };
    for reorder in [1, 0, 3] {
        let one = run(1, reorder);
        assert!(all_finite(&one), "reorder {reorder}");
        assert!(one.1.iter().any(|&b| f32::from_bits(b) > 0.0), "walls carry pressure");
        assert!(one == run(2, reorder), "reorder {reorder}: 1 and 2 threads differ");
    }
}

/// No fluid, and then a droplet in free flight far from the walls: no wall row, wall pressures 0, and the droplet
/// moves exactly as without wall pressures.
#[test]
fn empty_fluid_and_fluid_out_of_reach() {
    let par = Par::threads(2).unwrap();
    let run = |wp: bool, droplet: bool| {
        let mut walls = Boundary::new();
        walls.add_tank([0.0; 3], [0.4; 3], D, 2, false);
        let mut cfg = SphConfig::water(D, ([-0.1; 3], [0.5; 3]));
        cfg.gravity = [0.0; 3];
        let mut sph = SphSolver::<CubicSpline, _>::new(cfg, dfsph(wp), walls, &par).unwrap();
        if droplet {
            sph.add_fluid(&box_lattice([0.14; 3], [0.26; 3], D), |_| [0.1, 0.0, 0.0])
                .unwrap();
        }
        for _ in 0..10 {
            sph.step(&par).unwrap();
        }
        state(&sph)
    };
    let empty = run(true, false);
    assert!(empty.0.is_empty() && empty.1.iter().all(|&b| f32::from_bits(b) == 0.0));
    let (on, off) = (run(true, true), run(false, true));
    assert!(on.1.iter().all(|&b| f32::from_bits(b) == 0.0));
    assert_eq!(on.0, off.0);
}

/// A tank made of a mesh (Akinci volumes, no lattice sample): wall pressures change nothing (positions and
/// velocities equal as values, tolerance 0).
#[test]
fn mesh_container_alone_is_unchanged() {
    let par = Par::Seq;
    let run = |wp: bool| {
        let mut walls = Boundary::new();
        let tank = TriMesh::cuboid(Vec3::splat(-0.5 * D), Vec3::splat(0.2 + 0.5 * D));
        walls.add_mesh(&tank, D, MeshWall::Container, 2).unwrap();
        let cfg = SphConfig::water(D, ([-0.1; 3], [0.3; 3]));
        let mut sph = SphSolver::<CubicSpline, _>::new(cfg, dfsph(wp), walls, &par).unwrap();
        sph.add_fluid(&box_lattice([0.0; 3], [0.2, 0.1, 0.2], D), |_| [0.0; 3])
            .unwrap();
        for _ in 0..20 {
            sph.step(&par).unwrap();
        }
        let p = sph.particles();
        (0..p.len())
            .flat_map(|i| p.position(i).into_iter().chain(p.velocity(i)))
            .collect::<Vec<f32>>()
    };
    assert_eq!(run(true), run(false));
}

const CONTROL_SCENE: &str = r#"
solver = "sph"
duration = 0.5
[domain]
size = [0.2, 0.2, 0.2]
[fluid]
viscosity = 1e-6
gravity = [0.0, -9.81, 0.0]
[sph]
spacing = 0.02
wall_pressure = true
[[liquid]]
box = { min = [0.0, 0.0, 0.0], max = [0.2, 0.1, 0.2] }
[control]
mode = "detail_preserving"
[[control.set]]
name = "ball"
sphere = { centre = [0.1, 0.12, 0.1], radius = 0.05 }
w_a = 300.0
w_v = 10.0
"#;

/// Control forces on top of wall pressures, 30 steps: finite, and 1 and 2 threads agree bit for bit.
#[test]
fn control_on_wall_pressure_threads_agree() {
    let s = SphScene::parse(CONTROL_SCENE, Path::new("c.toml")).unwrap();
    let run = |threads: usize| {
        let par = Par::threads(threads).unwrap();
        let Pressure::Dfsph(c) = s.pressure() else {
            unreachable!()
        };
        let mut w = s.world(Dfsph::new(c), &par).unwrap();
        assert!(w.control.is_some());
        for _ in 0..30 {
            w.step(&par).unwrap();
        }
        state(&w.sph)
    };
    let one = run(1);
    assert!(all_finite(&one));
    assert!(one == run(2), "1 and 2 threads differ");
}

#[test]
fn wall_pressure_with_mueller_is_refused() {
    let text = CONTROL_SCENE.replace("spacing = 0.02\n", "spacing = 0.02\npressure = \"mueller\"\n");
    let e = SphScene::parse(&text, Path::new("m.toml")).unwrap_err().to_string();
    assert!(
        e.contains("m.toml:12: `sph.wall_pressure`") && e.contains("dfsph"),
        "{e}"
    );
}

/// `output.checkpoint` in an SPH scene is read (checkpoint frames for `run --resume`); a value that is not a
/// positive time is refused naming file and line.
#[test]
fn checkpoint_key_must_be_a_positive_time() {
    let text = format!("{CONTROL_SCENE}[output]\ncheckpoint = 0.1\n");
    let s = SphScene::parse(&text, Path::new("k.toml")).unwrap();
    assert_eq!(s.file.output.checkpoint.as_ref().map(|c| *c.get_ref()), Some(0.1));
    for bad in ["0.0", "-0.1", "nan", "inf"] {
        let text = format!("{CONTROL_SCENE}[output]\ncheckpoint = {bad}\n");
        let e = SphScene::parse(&text, Path::new("k.toml")).unwrap_err().to_string();
        assert!(
            e.contains("k.toml:22: `output.checkpoint") && e.contains("positive"),
            "{bad}: {e}"
        );
    }
}
