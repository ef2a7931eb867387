//! Kernels: normalisation `∫ W dV = 1`, gradients against finite differences,
//! compact support, and the discrete consistency of the calibrated lattice
//! volume. Each tolerance is stated next to its check.

use detailflow::sph::kernels::lattice_volume;
use detailflow::sph::{CubicSpline, Kernel, MullerKernels, Poly6, Spiky, ViscosityKernel, WendlandC2};

/// `4π ∫_0^h W(r) r² dr` by the midpoint rule (f64 accumulation).
fn radial_integral<K: Kernel>(k: &K) -> f64 {
    let n = 200_000;
    let h = k.radius() as f64;
    let dr = h / n as f64;
    (0..n)
        .map(|i| {
            let r = (i as f64 + 0.5) * dr;
            4.0 * std::f64::consts::PI * k.w(r as f32) as f64 * r * r * dr
        })
        .sum()
}

/// `Σ W(x) dx³` over a fine lattice offset from the origin.
fn lattice_integral<K: Kernel>(k: &K) -> f64 {
    let h = k.radius();
    let m = 60;
    let dx = h / m as f32;
    let mut s = 0.0f64;
    for z in -m..m {
        for y in -m..m {
            for x in -m..m {
                let p = [x, y, z].map(|v| (v as f32 + 0.5) * dx);
                s += k.w((p[0] * p[0] + p[1] * p[1] + p[2] * p[2]).sqrt()) as f64;
            }
        }
    }
    s * (dx as f64).powi(3)
}

fn check_normalised<K: Kernel>(h: f32) {
    let k = K::with_radius(h);
    let radial = radial_integral(&k);
    // midpoint rule with 2e5 intervals: error ~1e-9, f32 kernel values ~1e-6
    assert!((radial - 1.0).abs() < 1e-5, "{}: radial integral {radial}", k.name());
    // 3D lattice sum, 120³ points over the support: cubature error below 1e-3
    let cube = lattice_integral(&k);
    assert!((cube - 1.0).abs() < 1e-3, "{}: lattice integral {cube}", k.name());
    assert_eq!(k.w(h * 1.0001), 0.0, "{}: support", k.name());
    assert_eq!(k.grad_over_r(h * 1.0001), 0.0, "{}: gradient support", k.name());
}

#[test]
fn kernels_are_normalised() {
    for h in [0.1f32, 0.037] {
        check_normalised::<Poly6>(h);
        check_normalised::<Spiky>(h);
        check_normalised::<CubicSpline>(h);
        check_normalised::<WendlandC2>(h);
        check_normalised::<MullerKernels>(h);
    }
}

#[test]
fn viscosity_kernel_is_normalised_and_its_laplacian_matches() {
    // W ~ 1/r at 0 (integrable): the radial integral with r² converges.
    let k = ViscosityKernel::with_radius(0.1);
    let radial = radial_integral(&k);
    assert!((radial - 1.0).abs() < 1e-4, "viscosity kernel integral {radial}");
    // ∇²W = W'' + 2W'/r from finite differences of W, relative 2e-2 (f32
    // values: rounding ~W·6e-8/e², truncation ~e²W''''/12, both below 1 % here)
    for &q in &[0.3f32, 0.5, 0.7, 0.9] {
        let r = q * 0.1;
        let e = 5e-3 * 0.1;
        let (wm, w0, wp) = (k.w(r - e) as f64, k.w(r) as f64, k.w(r + e) as f64);
        let d2 = (wp - 2.0 * w0 + wm) / (e as f64 * e as f64);
        let d1 = (wp - wm) / (2.0 * e as f64);
        let lap = d2 + 2.0 * d1 / r as f64;
        let want = k.laplacian(r) as f64;
        assert!(
            (lap - want).abs() < 2e-2 * want.abs(),
            "laplacian at q={q}: fd {lap} vs {want}"
        );
    }
}

fn check_gradient<K: Kernel>(h: f32) {
    let k = K::with_radius(h);
    // W'(r)·r̂ against central differences of W along a skew direction;
    // tolerance 1e-3 of the largest |∇W| (f32 differences over 1e-4 h).
    let scale = (1..100)
        .map(|i| (k.grad_over_r(i as f32 * h / 100.0) * i as f32 * h / 100.0).abs())
        .fold(0.0f32, f32::max);
    let dir = {
        let d = [0.3f32, -0.5, 0.8];
        let n = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
        d.map(|v| v / n)
    };
    for i in 1..50 {
        let r = i as f32 * h / 50.0;
        if (r - 0.5 * h).abs() < 1e-3 * h {
            continue; // the cubic spline's joint (C2: fine, but skip the exact node)
        }
        let x = dir.map(|d| d * r);
        let g = k.grad_over_r(r);
        let e = 1e-4 * h;
        for a in 0..3 {
            let mut xp = x;
            let mut xm = x;
            xp[a] += e;
            xm[a] -= e;
            let len = |p: [f32; 3]| (p[0] * p[0] + p[1] * p[1] + p[2] * p[2]).sqrt();
            let fd = (k.w(len(xp)) as f64 - k.w(len(xm)) as f64) / (2.0 * e as f64);
            let an = (x[a] * g) as f64;
            assert!(
                (fd - an).abs() < 1e-3 * scale as f64,
                "{}: d/dx{a} at r = {r}: fd {fd} vs {an}",
                k.name()
            );
        }
    }
}

#[test]
fn gradients_match_finite_differences() {
    check_gradient::<Poly6>(0.1);
    check_gradient::<Spiky>(0.1);
    check_gradient::<CubicSpline>(0.1);
    check_gradient::<WendlandC2>(0.1);
    check_gradient::<ViscosityKernel>(0.1);
    // Müller pairing: gradient is spiky's, not poly6's
    let m = MullerKernels::with_radius(0.1);
    let s = Spiky::with_radius(0.1);
    assert_eq!(m.grad_over_r(0.05), s.grad_over_r(0.05));
}

#[test]
fn lattice_volume_reproduces_rest_density_and_first_order_consistency() {
    // On a full lattice with the calibrated volume, V Σ_j W_ij = 1 (exactly by
    // construction, to f32 rounding 1e-6), and the discrete gradient moment
    // V Σ_j (x_j − x_i) ⊗ ∇W_ij = I within 5 % (kernel-dependent lattice error).
    for (name, v, moment) in [
        (
            "cubic",
            lattice_volume(&CubicSpline::with_radius(0.1), 0.05),
            moment(&CubicSpline::with_radius(0.1), 0.05),
        ),
        (
            "wendland",
            lattice_volume(&WendlandC2::with_radius(0.1), 0.05),
            moment(&WendlandC2::with_radius(0.1), 0.05),
        ),
    ] {
        let sum = sum_w(name, 0.05);
        assert!((v as f64 * sum - 1.0).abs() < 1e-6, "{name}: {}", v as f64 * sum);
        let m = moment * v as f64;
        assert!((m - 1.0).abs() < 0.05, "{name}: gradient moment {m}");
    }
}

fn sum_w(name: &str, dx: f32) -> f64 {
    match name {
        "cubic" => lattice_sum(&CubicSpline::with_radius(0.1), dx, |k, r, _| k.w(r) as f64),
        _ => lattice_sum(&WendlandC2::with_radius(0.1), dx, |k, r, _| k.w(r) as f64),
    }
}

/// `Σ_j (x_j − x_i)_x ∂W_ij/∂x_i` over the lattice, = 1/V in the continuum.
fn moment<K: Kernel>(k: &K, dx: f32) -> f64 {
    lattice_sum(k, dx, |k, r, x| {
        // x_ij = x_i − x_j = −x, ∇W_ij = x_ij g; (x_j − x_i)_x (∇W_ij)_x = x (−x g)
        -(x * x * k.grad_over_r(r)) as f64
    })
}

fn lattice_sum<K: Kernel>(k: &K, dx: f32, f: impl Fn(&K, f32, f32) -> f64) -> f64 {
    let reach = (k.radius() / dx).ceil() as i32;
    let mut s = 0.0;
    for z in -reach..=reach {
        for y in -reach..=reach {
            for x in -reach..=reach {
                let p = [x, y, z].map(|v| v as f32 * dx);
                let r = (p[0] * p[0] + p[1] * p[1] + p[2] * p[2]).sqrt();
                s += f(k, r, p[0]);
            }
        }
    }
    s
}

#[test]
fn combined_evaluation_equals_separate() {
    // w_and_grad is an optimised path of the density pass: exactly (w, grad_over_r), r in [0, 1.1 h]
    fn check<K: Kernel>() {
        let k = K::with_radius(0.1);
        for i in 0..=1100 {
            let r = i as f32 * 1e-4;
            assert_eq!(k.w_and_grad(r), (k.w(r), k.grad_over_r(r)), "{} at r = {r}", k.name());
        }
    }
    check::<Poly6>();
    check::<Spiky>();
    check::<CubicSpline>();
    check::<WendlandC2>();
    check::<MullerKernels>();
}
