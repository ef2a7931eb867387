//! Boundary particles sampled on closed triangle meshes (Akinci et al. 2012) and fluid sampled inside them.
//!
//! * sample density: on the unit cube and the icosphere of `data/meshes/` the mean nearest-neighbour distance of
//!   the wall samples lies within [1.0, 1.2] × the spacing (no two are closer than the spacing);
//! * a tank made from the unit-cube mesh (a container: normals inwards, 2 layers) holds a settled DFSPH column
//!   whose mean density over the last 0.2 s is within 0.5 % of the same column in an `add_tank` lattice-walled tank
//!   (measured −0.14 %), and in no step (250, to 1 s) does a particle get more than half a spacing beyond the
//!   mesh's surface, i.e. the first sheet of wall particles (measured: 0.21 spacings; a few particles do cross the
//!   first sheet by that much, the lattice walls let none; the second sheet lies one spacing out);
//! * a sphere obstacle (the icosphere mesh) under a falling column: no particle is ever inside it, and the
//!   particles that fall onto it are pushed sideways (their mean distance from the vertical axis through the
//!   sphere grows by more than half the radius);
//! * an open or degenerate mesh is refused with the defect and the repair to try;
//! * fluid sampled in a closed mesh: the count is volume / spacing³ within 3 %.

use detailflow::geometry::{read_mesh, ClosedMesh, TriMesh};
use detailflow::par::Par;
use detailflow::sph::{
    box_lattice, core, mesh_lattice, Boundary, CubicSpline, Dfsph, MeshSampleError, MeshWall, SphConfig, SphSolver,
};
use glam::{Affine3A, Vec3};

fn mesh(name: &str) -> TriMesh {
    read_mesh(format!("{}/data/meshes/{name}", env!("CARGO_MANIFEST_DIR"))).unwrap()
}

/// Mean and minimum nearest-neighbour distance (brute force).
fn nearest_neighbours(b: &Boundary) -> (f64, f64) {
    let n = b.len();
    let (mut sum, mut min) = (0.0f64, f64::INFINITY);
    for i in 0..n {
        let p = Vec3::from(b.position(i));
        let d = (0..n)
            .filter(|&j| j != i)
            .map(|j| p.distance(Vec3::from(b.position(j))))
            .fold(f32::INFINITY, f32::min) as f64;
        sum += d;
        min = min.min(d);
    }
    (sum / n as f64, min)
}

#[test]
fn wall_samples_are_about_one_spacing_apart() {
    for (name, h) in [("unit_cube.obj", 0.05f32), ("icosphere2.obj", 0.08)] {
        let m = mesh(name);
        for side in [MeshWall::Obstacle, MeshWall::Container] {
            let mut b = Boundary::new();
            let n = b.add_mesh(&m, h, side, 1).unwrap();
            let (mean, min) = nearest_neighbours(&b);
            let per_area = n as f64 * (h * h) as f64 / m.area();
            println!(
                "{name} {side:?} h {h}: {n} samples, {per_area:.3} per h², nearest neighbour mean {:.4} h, min {:.4} h",
                mean / h as f64,
                min / h as f64
            );
            assert!(min >= h as f64 * (1.0 - 1e-5), "samples closer than the spacing: {min}");
            assert!(
                (1.0..1.2).contains(&(mean / h as f64)),
                "mean nearest neighbour {mean} for h {h}"
            );
            // normals point into the fluid: out of the mesh for an obstacle, into it for a container
            let centre = m.bounding_box().unwrap().centre();
            let sign = if side == MeshWall::Obstacle { 1.0 } else { -1.0 };
            for k in 0..n {
                let (p, nrm) = (Vec3::from(b.position(k)), Vec3::from(b.normal(k)));
                assert!(sign * nrm.dot(p - centre) > 0.0, "{name} {side:?}: normal {nrm} at {p}");
            }
        }
    }
}

#[test]
fn open_and_degenerate_meshes_are_refused() {
    let mut b = Boundary::new();
    let e = b
        .add_mesh_file(
            format!("{}/data/meshes/open_box.obj", env!("CARGO_MANIFEST_DIR")),
            0.1,
            MeshWall::Container,
            2,
        )
        .unwrap_err();
    let msg = e.to_string();
    println!("{msg}");
    assert!(matches!(e, MeshSampleError::NotClosed { .. }), "{e:?}");
    assert!(
        msg.contains("open_box.obj") && msg.contains("open") && msg.contains("repair"),
        "{msg}"
    );
    assert!(b.is_empty());
    // a flat triangle pair: degenerate
    let flat = TriMesh::new(vec![Vec3::ZERO, Vec3::X, 2.0 * Vec3::X], vec![[0, 1, 2], [0, 2, 1]]).unwrap();
    let e = b.add_mesh(&flat, 0.1, MeshWall::Obstacle, 1).unwrap_err();
    assert!(e.to_string().contains("degenerate"), "{e}");
    let e = b
        .add_mesh(&mesh("unit_cube.obj"), 0.0, MeshWall::Obstacle, 1)
        .unwrap_err();
    assert!(matches!(e, MeshSampleError::Sample { .. }), "{e:?}");
    assert!(b.is_empty());
    assert!(mesh_lattice(&mesh("open_box.obj"), 0.1, &Par::Seq).is_err());
}

#[test]
fn fluid_count_in_a_mesh_matches_its_volume() {
    for (name, scale, h) in [("icosphere2.obj", 0.2f32, 0.02f32), ("unit_cube.obj", 0.3, 0.02)] {
        let m = mesh(name).transformed(Affine3A::from_scale(Vec3::splat(scale)));
        let pts = mesh_lattice(&m, h, &Par::Seq).unwrap();
        let want = m.signed_volume() / (h as f64).powi(3);
        let rel = pts.len() as f64 / want - 1.0;
        println!(
            "{name} × {scale}, h {h}: {} particles, volume / h³ = {want:.1} ({rel:+.4})",
            pts.len()
        );
        assert!(rel.abs() < 0.03, "{name}: {} particles for {want:.1}", pts.len());
        let inside = ClosedMesh::new(m).unwrap();
        assert!(pts.iter().all(|&p| inside.contains(Vec3::from(p))));
    }
}

const D: f32 = 0.02;
const W: f32 = 0.2;
const H: f32 = 0.24;
const DEPTH: f32 = 0.12;

/// Settle a 10 × 12 × 6 column in `walls`; returns the mean ρ/ρ0 over the last 0.2 s, the particles outside
/// the box `[lo, hi]` summed over all steps and the deepest any particle got beyond it.
fn settle(walls: Boundary, lo: Vec3, hi: Vec3) -> (f64, usize, f32) {
    let par = Par::threads(2).unwrap();
    let mut cfg = SphConfig::water(D, ([-0.1; 3], [W + 0.1, H + 0.3, DEPTH + 0.1]));
    cfg.viscosity = 1e-3;
    cfg.dt_max = 4e-3;
    let mut sph = SphSolver::<CubicSpline, _>::new(cfg, Dfsph::default(), walls, &par).unwrap();
    sph.add_fluid(&box_lattice([0.0; 3], [W, H, DEPTH], D), |_| [0.0; 3])
        .unwrap();
    let (mut rho, mut samples, mut leaks, mut deepest) = (0.0f64, 0usize, 0usize, 0.0f32);
    while sph.time() < 1.0 {
        let s = (sph.time() / 0.4).min(1.0) as f32;
        sph.set_gravity([0.0, -9.81 * s, 0.0]);
        sph.step(&par).unwrap();
        let p = sph.particles();
        for i in 0..p.len() {
            let x = Vec3::from(p.position(i));
            let beyond = (lo - x).max(x - hi).max_element();
            if beyond > 0.0 {
                leaks += 1;
                deepest = deepest.max(beyond);
            }
        }
        if sph.time() > 0.8 {
            rho += p.plane(core::RHO).iter().map(|&r| r as f64).sum::<f64>() / (1000.0 * p.len() as f64);
            samples += 1;
        }
    }
    (rho / samples as f64, leaks, deepest)
}

#[test]
fn mesh_tank_holds_a_column_like_a_lattice_tank() {
    // the container's inside is half a spacing larger than the fluid box, as add_tank's first layer sits
    let (lo, hi) = (Vec3::splat(-D / 2.0), Vec3::new(W, H + 0.1, DEPTH) + D / 2.0);
    let box_mesh = mesh("unit_cube.obj").transformed(Affine3A::from_scale_rotation_translation(
        hi - lo,
        glam::Quat::IDENTITY,
        lo,
    ));
    let mut mesh_walls = Boundary::new();
    let n = mesh_walls.add_mesh(&box_mesh, D, MeshWall::Container, 2).unwrap();
    let mut lattice_walls = Boundary::new();
    lattice_walls.add_tank([0.0; 3], [W, H + 0.1, DEPTH], D, 2, false);
    let (rho_mesh, leaks, deep) = settle(mesh_walls, lo, hi);
    let (rho_lattice, lattice_leaks, lattice_deep) = settle(lattice_walls, lo, hi);
    let rel = rho_mesh / rho_lattice - 1.0;
    println!(
        "mesh tank ({n} wall particles): mean rho/rho0 {rho_mesh:.5}, lattice tank: {rho_lattice:.5} ({rel:+.5}); \
         particle-steps beyond the first wall sheet: mesh {leaks} (deepest {:.3} d), lattice {lattice_leaks} \
         (deepest {:.3} d)",
        deep / D,
        lattice_deep / D
    );
    assert!(
        deep < 0.5 * D,
        "a particle got {deep} m beyond the first sheet (the second lies one spacing out)"
    );
    assert!(rel.abs() < 5e-3, "mean density {rho_mesh} vs {rho_lattice}");
}

#[test]
fn sphere_obstacle_deflects_a_falling_column() {
    let par = Par::threads(2).unwrap();
    let (r, c) = (0.08f32, Vec3::new(0.2, 0.15, 0.2));
    let sphere = mesh("icosphere2.obj").transformed(Affine3A::from_scale_rotation_translation(
        Vec3::splat(r),
        glam::Quat::IDENTITY,
        c,
    ));
    let solid = ClosedMesh::new(sphere.clone()).unwrap();
    let mut walls = Boundary::new();
    walls.add_tank([0.0; 3], [0.4, 0.6, 0.4], D, 2, true);
    let n = walls.add_mesh(&sphere, D, MeshWall::Obstacle, 2).unwrap();
    let cfg = SphConfig::water(D, ([-0.1; 3], [0.5, 0.8, 0.5]));
    let mut sph = SphSolver::<CubicSpline, _>::new(cfg, Dfsph::default(), walls, &par).unwrap();
    let column = box_lattice([0.14, 0.3, 0.14], [0.26, 0.5, 0.26], D);
    sph.add_fluid(&column, |_| [0.0; 3]).unwrap();
    let radial = |p: [f32; 3]| ((p[0] - c.x).powi(2) + (p[2] - c.z).powi(2)).sqrt() as f64;
    let start = column.iter().map(|&p| radial(p)).sum::<f64>() / column.len() as f64;
    let mut inside = 0usize;
    let mut steps = 0;
    while sph.time() < 0.35 {
        sph.step(&par).unwrap();
        steps += 1;
        let p = sph.particles();
        inside += (0..p.len())
            .filter(|&i| solid.contains(Vec3::from(p.position(i))))
            .count();
    }
    let p = sph.particles();
    let end = (0..p.len()).map(|i| radial(p.position(i))).sum::<f64>() / p.len() as f64;
    println!(
        "sphere ({n} wall particles), {} fluid particles, {steps} steps to 0.35 s: mean distance from the axis \
         {start:.4} m -> {end:.4} m (+{:.2} r); particles inside the sphere over all steps: {inside}",
        p.len(),
        (end - start) / r as f64
    );
    assert_eq!(inside, 0, "particles entered the obstacle");
    assert!(
        end - start > 0.5 * r as f64,
        "mean distance from the axis {start} -> {end}"
    );
}
