//! Iso-surfaces: a sphere's field gives a closed, outward-oriented mesh whose
//! volume and area converge to 4/3 π r³ and 4 π r²; topology of a torus and
//! of two spheres; fields on one side give empty meshes; a surface cut by
//! the border is open there; smoothing a staircase; errors.

use detailflow::geometry::{marching_cubes, Grid, IsoError, IsoOptions, Shape, TriMesh};
use detailflow::par::Par;
use glam::Vec3;
use std::f64::consts::PI;

/// Field `f(p)` sampled at the grid's cell centres.
fn sample(grid: &Grid, f: impl Fn(Vec3) -> f32) -> Vec<f32> {
    (0..grid.cells()).map(|i| f(grid.centre_of(i))).collect()
}

/// Vertices − edges + faces.
fn euler(m: &TriMesh) -> i64 {
    let mut e: Vec<(u32, u32)> = m
        .triangles()
        .iter()
        .flat_map(|t| (0..3).map(move |k| (t[k].min(t[(k + 1) % 3]), t[k].max(t[(k + 1) % 3]))))
        .collect();
    e.sort_unstable();
    e.dedup();
    m.positions().len() as i64 - e.len() as i64 + m.triangles().len() as i64
}

/// Sphere of radius r in the unit cube, signed distance (inside positive), n³ samples.
fn sphere_mesh(n: usize, r: f32) -> TriMesh {
    let grid = Grid::new(Vec3::ZERO, 1.0 / n as f32, [n, n, n]).unwrap();
    let c = Vec3::splat(0.5);
    let field = sample(&grid, |p| r - p.distance(c));
    marching_cubes(
        &field,
        &grid,
        &IsoOptions {
            level: 0.0,
            smoothing: 0,
        },
    )
    .unwrap()
}

#[test]
fn sphere_field_gives_a_closed_mesh_with_the_sphere_volume_and_area() {
    let r = 0.35f64;
    let (v_exact, a_exact) = (4.0 / 3.0 * PI * r.powi(3), 4.0 * PI * r * r);
    let mut errs = Vec::new();
    for n in [24, 48] {
        let m = sphere_mesh(n, r as f32);
        assert_eq!(m.check().first, None, "n = {n}: {:?}", m.check());
        assert_eq!(euler(&m), 2, "sphere topology");
        let (v, a) = (m.signed_volume(), m.area());
        let (ev, ea) = ((v - v_exact) / v_exact, (a - a_exact) / a_exact);
        println!(
            "n = {n}: {} triangles, volume error {ev:.2e}, area error {ea:.2e}",
            m.triangles().len()
        );
        // Outward: every face normal points away from the centre.
        for t in 0..m.triangles().len() {
            let [a, b, c] = m.corners(t);
            assert!(m.face_normal(t).dot((a + b + c) / 3.0 - Vec3::splat(0.5)) > 0.0);
        }
        errs.push((ev.abs(), ea.abs()));
    }
    // Tolerances at r/h = 16.8 (n = 48): volume within 0.3 %, area within 0.2 % (measured
    // 0.18 % and 0.09 %); both errors fall by at least 3× from n = 24 (second order: 4×).
    assert!(errs[1].0 < 3e-3 && errs[1].1 < 2e-3, "{errs:?}");
    assert!(errs[1].0 < errs[0].0 / 3.0 && errs[1].1 < errs[0].1 / 3.0, "{errs:?}");
}

#[test]
fn torus_and_two_spheres_have_the_right_topology() {
    let n = 40;
    let grid = Grid::new(Vec3::ZERO, 1.0 / n as f32, [n, n, n]).unwrap();
    let torus = sample(&grid, |p| {
        let q = p - Vec3::splat(0.5);
        let ring = ((q.x * q.x + q.y * q.y).sqrt() - 0.28).hypot(q.z);
        0.1 - ring
    });
    let m = marching_cubes(
        &torus,
        &grid,
        &IsoOptions {
            level: 0.0,
            smoothing: 0,
        },
    )
    .unwrap();
    assert_eq!(m.check().first, None);
    assert_eq!(euler(&m), 0, "torus: genus 1");
    let v = m.signed_volume();
    let exact = 2.0 * PI * PI * 0.28 * 0.1 * 0.1;
    assert!((v / exact - 1.0).abs() < 0.02, "torus volume {v} vs {exact}"); // tube r/h = 4: 2 %
    let two = sample(&grid, |p| {
        let a = 0.2 - p.distance(Vec3::new(0.3, 0.5, 0.5));
        let b = 0.15 - p.distance(Vec3::new(0.75, 0.5, 0.5));
        a.max(b)
    });
    let m = marching_cubes(
        &two,
        &grid,
        &IsoOptions {
            level: 0.0,
            smoothing: 0,
        },
    )
    .unwrap();
    assert_eq!(m.check().first, None);
    assert_eq!(euler(&m), 4, "two spheres");
}

#[test]
fn fields_on_one_side_give_empty_meshes() {
    let grid = Grid::new(Vec3::ZERO, 0.1, [7, 5, 6]).unwrap();
    for value in [0.0f32, 0.49, 0.5, 1.0] {
        let m = marching_cubes(&vec![value; grid.cells()], &grid, &IsoOptions::default()).unwrap();
        assert!(m.is_empty() && m.positions().is_empty(), "value {value}");
    }
    // A grid one sample thick has no cubes.
    let flat = Grid::new(Vec3::ZERO, 0.1, [7, 5, 1]).unwrap();
    let f: Vec<f32> = (0..flat.cells()).map(|i| (i % 2) as f32).collect();
    assert!(marching_cubes(&f, &flat, &IsoOptions::default()).unwrap().is_empty());
}

#[test]
fn a_surface_cut_by_the_border_is_open_only_there() {
    // A sphere poking out through the x = max face.
    let n = 24;
    let grid = Grid::new(Vec3::ZERO, 1.0 / n as f32, [n, n, n]).unwrap();
    let field = sample(&grid, |p| 0.3 - p.distance(Vec3::new(0.9, 0.5, 0.5)));
    let m = marching_cubes(
        &field,
        &grid,
        &IsoOptions {
            level: 0.0,
            smoothing: 0,
        },
    )
    .unwrap();
    let c = m.check();
    assert!(
        c.open_edges > 0 && c.non_manifold_edges == 0 && c.inconsistent_edges == 0,
        "{c:?}"
    );
    // Every open edge lies on the last sample plane x = (n − ½) h.
    let x_last = grid.centre(n - 1, 0, 0).x;
    let mut e: Vec<(u32, u32)> = m
        .triangles()
        .iter()
        .flat_map(|t| (0..3).map(move |k| (t[k], t[(k + 1) % 3])))
        .collect();
    let set: std::collections::HashSet<(u32, u32)> = e.iter().copied().collect();
    e.retain(|&(a, b)| !set.contains(&(b, a)));
    assert_eq!(e.len(), c.open_edges);
    for (a, b) in e {
        for v in [a, b] {
            assert!((m.positions()[v as usize].x - x_last).abs() < 1e-6);
        }
    }
}

#[test]
fn smoothing_a_voxel_staircase_keeps_it_closed_and_improves_the_area() {
    // A binary fill (0 or 1 per cell) of a sphere, as a free surface's fill fraction looks at
    // its coarsest: the raw iso-surface is terraced.
    let (r, n) = (0.3f32, 32);
    let grid = Grid::new(Vec3::ZERO, 1.0 / n as f32, [n, n, n]).unwrap();
    let s = Shape::Sphere {
        centre: Vec3::splat(0.5),
        radius: r,
    };
    let fill: Vec<f32> = s.voxelize(&grid, &Par::Seq).iter().map(|&b| b as u8 as f32).collect();
    let a_exact = 4.0 * PI * (r as f64).powi(2);
    let v_exact = s.volume();
    let raw = marching_cubes(
        &fill,
        &grid,
        &IsoOptions {
            level: 0.5,
            smoothing: 0,
        },
    )
    .unwrap();
    let smooth = marching_cubes(
        &fill,
        &grid,
        &IsoOptions {
            level: 0.5,
            smoothing: 5,
        },
    )
    .unwrap();
    assert_eq!(raw.check().first, None);
    assert_eq!(smooth.check().first, None);
    let (ea_raw, ea_s) = (raw.area() / a_exact - 1.0, smooth.area() / a_exact - 1.0);
    let ev_s = smooth.signed_volume() / v_exact - 1.0;
    println!("staircase: area error raw {ea_raw:.3}, smoothed {ea_s:.3}; smoothed volume error {ev_s:.3}");
    // Tolerances: 5 rounds cut the area error by at least 40 % (measured: 25.5 % -> 12.5 %);
    // volume kept within 3 % (measured 1.8 %).
    assert!(ea_s.abs() < 0.6 * ea_raw.abs(), "{ea_raw} -> {ea_s}");
    assert!(ev_s.abs() < 0.03, "{ev_s}");
}

#[test]
fn bad_input_is_refused() {
    let grid = Grid::new(Vec3::ZERO, 0.1, [4, 4, 4]).unwrap();
    let e = marching_cubes(&[0.0; 10], &grid, &IsoOptions::default()).unwrap_err();
    assert_eq!(
        e,
        IsoError::FieldLength {
            expected: 64,
            found: 10,
            dims: [4, 4, 4]
        }
    );
    let mut f = vec![0.0f32; 64];
    f[17] = f32::NAN;
    assert!(matches!(
        marching_cubes(&f, &grid, &IsoOptions::default()),
        Err(IsoError::NonFinite { index: 17, .. })
    ));
    let opts = IsoOptions {
        level: f32::INFINITY,
        smoothing: 0,
    };
    assert_eq!(
        marching_cubes(&[0.0; 64], &grid, &opts),
        Err(IsoError::Level(f32::INFINITY))
    );
}
