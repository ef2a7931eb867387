//! Interior and surface sampling: counts, spacing, coverage and normals,
//! determinism. Tolerances are stated next to each check.

use detailflow::geometry::{
    sample_interior, sample_mesh_surface, sample_surface, Aabb, ClosedMesh, Location, SampleError, Shape,
    SurfaceSamples, TriMesh,
};
use detailflow::par::Par;
use glam::Vec3;
use std::sync::Arc;

/// Smallest distance between two samples (brute force).
fn min_distance(p: &[Vec3]) -> f32 {
    let mut d = f32::INFINITY;
    for i in 0..p.len() {
        for j in i + 1..p.len() {
            d = d.min(p[i].distance(p[j]));
        }
    }
    d
}

fn nearest(p: &[Vec3], q: Vec3) -> f32 {
    p.iter().map(|s| s.distance(q)).fold(f32::INFINITY, f32::min)
}

struct Lcg(u64);
impl Lcg {
    fn next(&mut self) -> f32 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (self.0 >> 40) as f32 / (1u64 << 24) as f32
    }
}

/// Checks the documented guarantees of a surface sampling and returns its
/// density (samples per h² of area).
fn check_surface(s: &SurfaceSamples, h: f32, area: f64, on_surface: impl Fn(&mut Lcg) -> Vec3) -> f64 {
    assert_eq!(s.points.len(), s.normals.len());
    let dmin = min_distance(&s.points);
    // Guarantee: no two samples closer than the spacing (f32 rounding: 1e-5 relative).
    assert!(dmin >= h * (1.0 - 1e-5), "min distance {dmin} < {h}");
    // Guarantee: every surface point within 1.15 h of a sample; checked on 2000 points.
    let mut rng = Lcg(3);
    let worst = (0..2000)
        .map(|_| nearest(&s.points, on_surface(&mut rng)))
        .fold(0.0, f32::max);
    assert!(worst <= 1.15 * h, "coverage {worst} > 1.15 h");
    for n in &s.normals {
        assert!((n.length() - 1.0).abs() < 1e-5, "normal {n}");
    }
    let density = s.points.len() as f64 * (h as f64).powi(2) / area;
    // Between random-sequential (≈ 0.7) and hexagonal (≈ 1.15) packing.
    assert!((0.6..1.2).contains(&density), "density {density}");
    println!(
        "  {} samples, min distance {:.3} h, coverage {:.3} h, density {density:.3}/h²",
        s.points.len(),
        dmin / h,
        worst / h
    );
    density
}

#[test]
fn interior_of_a_box_is_an_exact_lattice() {
    let b = Shape::Box(Aabb::new(Vec3::new(0.0, 0.0, 0.0), Vec3::new(1.0, 0.5, 2.0)));
    let h = 0.1;
    let pts = sample_interior(&b, h, &Par::Seq).unwrap();
    assert_eq!(pts.len(), 10 * 5 * 20);
    // First point half a spacing in from the corner, x fastest; f32 rounding 1e-6.
    assert!(pts[0].distance(Vec3::splat(0.05)) < 1e-6, "{}", pts[0]);
    assert!((pts[1] - pts[0] - Vec3::new(h, 0.0, 0.0)).length() < 1e-6);
    assert!((pts[10] - pts[0] - Vec3::new(0.0, h, 0.0)).length() < 1e-6);
    assert!(pts.iter().all(|&p| b.contains(p)));
}

#[test]
fn interior_of_a_sphere_fills_its_volume() {
    let s = Shape::Sphere {
        centre: Vec3::new(1.0, 2.0, 3.0),
        radius: 0.5,
    };
    let h = 0.025; // r/h = 20
    let par = Par::threads(2).unwrap();
    let pts = sample_interior(&s, h, &par).unwrap();
    let v = pts.len() as f64 * (h as f64).powi(3);
    println!(
        "sphere r/h = 20: {} points, volume {v:.5} vs {:.5}",
        pts.len(),
        s.volume()
    );
    // Tolerance: lattice counting at r/h = 20 within 1 % of the volume.
    assert!((v / s.volume() - 1.0).abs() < 0.01);
    assert!(pts.iter().all(|&p| s.contains(p)));
    assert_eq!(pts, sample_interior(&s, h, &Par::Seq).unwrap());
    // A mesh shape samples its enclosed volume the same way.
    let m = Shape::Mesh(Arc::new(
        ClosedMesh::new(TriMesh::icosphere(Vec3::new(1.0, 2.0, 3.0), 0.5, 4)).unwrap(),
    ));
    let mp = sample_interior(&m, h, &par).unwrap();
    let mv = mp.len() as f64 * (h as f64).powi(3);
    assert!((mv / m.volume() - 1.0).abs() < 0.01, "{mv} vs {}", m.volume());
}

#[test]
fn surface_of_a_box() {
    let (lo, hi) = (Vec3::new(-0.5, 0.0, 0.0), Vec3::new(0.5, 1.0, 0.6));
    let b = Shape::Box(Aabb::new(lo, hi));
    let h = 0.1;
    let s = sample_surface(&b, h).unwrap();
    let area = 2.0 * (1.0 * 1.0 + 1.0 * 0.6 + 1.0 * 0.6);
    check_surface(&s, h, area, |r| {
        // A random point on a random face.
        let (u, v, f) = (r.next(), r.next(), (r.next() * 6.0) as usize % 6);
        let axis = f / 2;
        let mut p = [0.0f32; 3];
        let (a1, a2) = ((axis + 1) % 3, (axis + 2) % 3);
        p[axis] = if f % 2 == 0 { lo[axis] } else { hi[axis] };
        p[a1] = lo[a1] + u * (hi[a1] - lo[a1]);
        p[a2] = lo[a2] + v * (hi[a2] - lo[a2]);
        Vec3::from_array(p)
    });
    // Every corner is a sample; every sample lies on the box surface with an outward normal.
    for i in 0..8 {
        let c = Vec3::new([lo.x, hi.x][i & 1], [lo.y, hi.y][(i >> 1) & 1], [lo.z, hi.z][i >> 2]);
        assert!(nearest(&s.points, c) == 0.0, "corner {c}");
    }
    let centre = b.bounds().centre();
    for (p, n) in s.points.iter().zip(&s.normals) {
        let d = (*p - lo).min(hi - *p).min_element();
        assert!(d.abs() < 1e-6, "{p} off the surface");
        assert!(n.dot(*p - centre) > 0.0, "{p}: normal {n} points in");
    }
    assert_eq!(s, sample_surface(&b, h).unwrap(), "deterministic");
}

#[test]
fn surface_of_a_sphere_and_a_sphere_mesh() {
    let (c, r, h) = (Vec3::new(0.2, 0.0, -0.4), 1.0f32, 0.08f32);
    let s = sample_surface(&Shape::Sphere { centre: c, radius: r }, h).unwrap();
    let area = 4.0 * std::f64::consts::PI * (r as f64).powi(2);
    let on_sphere = |g: &mut Lcg| {
        let z = 2.0 * g.next() - 1.0;
        let phi = 2.0 * std::f32::consts::PI * g.next();
        let s = (1.0 - z * z).sqrt();
        c + r * Vec3::new(s * phi.cos(), s * phi.sin(), z)
    };
    check_surface(&s, h, area, on_sphere);
    for (p, n) in s.points.iter().zip(&s.normals) {
        assert!(((*p - c).length() - r).abs() < 1e-6);
        assert!(n.dot((*p - c).normalize()) > 1.0 - 1e-6);
    }
    let mesh = TriMesh::icosphere(c, r, 4);
    let ms = sample_mesh_surface(&mesh, h).unwrap();
    let closed = ClosedMesh::new(mesh.clone()).unwrap();
    // The mesh lies within 1.2e-3 r of the sphere, so sphere points are covered within 1.15 h + 1.2e-3.
    check_surface(&ms, h, mesh.area(), |g| {
        let q = on_sphere(g);
        c + (q - c) * (1.0 - 1.2e-3)
    });
    for (p, n) in ms.points.iter().zip(&ms.normals) {
        assert_eq!(closed.locate(*p), Location::OnSurface, "{p}");
        assert!(n.dot((*p - c).normalize()) > 0.99, "{n}");
    }
}

#[test]
fn open_meshes_sample_and_bad_spacings_are_refused() {
    let open = detailflow::geometry::read_obj("data/meshes/open_box.obj").unwrap();
    let s = sample_mesh_surface(&open, 0.1).unwrap();
    assert!(min_distance(&s.points) >= 0.1 * (1.0 - 1e-5));
    assert!(s
        .points
        .iter()
        .all(|p| p.z < 1.0 || p.x == 0.0 || p.x == 1.0 || p.y == 0.0 || p.y == 1.0));
    let b = Shape::Box(Aabb::new(Vec3::ZERO, Vec3::ONE));
    assert_eq!(sample_surface(&b, 0.0), Err(SampleError::Spacing(0.0)));
    assert!(matches!(sample_surface(&b, f32::NAN), Err(SampleError::Spacing(_))));
    assert!(matches!(
        sample_interior(&b, -1.0, &Par::Seq),
        Err(SampleError::Spacing(_))
    ));
    let nan = Shape::Sphere {
        centre: Vec3::ZERO,
        radius: f32::NAN,
    };
    assert!(matches!(sample_surface(&nan, 0.1), Err(SampleError::Sphere { .. })));
    assert!(sample_interior(&nan, 0.1, &Par::Seq).is_err());
    let e = sample_surface(&b, 1e-6).unwrap_err();
    assert!(matches!(e, SampleError::TooMany(_)), "{e:?}");
    assert!(e.to_string().contains("coarser"));
    assert!(matches!(
        sample_interior(&b, 1e-5, &Par::Seq),
        Err(SampleError::Grid(_))
    ));
}
