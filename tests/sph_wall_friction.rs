//! No-slip walls (`SphConfig::wall_viscosity`) against Stokes' first problem: a slab of fluid sliding at
//! speed U over a floor at rest, no gravity, free surfaces everywhere else, so the floor's friction alone
//! shapes the flow. Far from the slab's ends the velocity along the floor is the viscous boundary layer
//! `u(y, t) = U erf(y / (2 √(ν t)))`, y the height above the floor's surface (half a spacing below the
//! first fluid layer, half a spacing above the first boundary layer).
//!
//! * `no_slip_floor_grows_the_stokes_boundary_layer`: with ν_b = ν, at t = 0.1 s (δ = 2 √(ν t) ≈ 5.7
//!   spacings), the layer-mean velocity of the slab's middle (16 × 12 of its 40 × 24 columns) is within
//!   0.03 U of the profile in every layer (measured: −0.0003 U in the first layer, −0.014 U at worst, in the
//!   third), every one of the seven lowest layers fits a viscosity within 10 % of ν (measured 1.00–1.09 ν),
//!   and the floor does not slip: the ν that the first layer's velocity fits is within 15 % of the median fit
//!   of the six layers above it (measured 1.007 ν against 1.04 ν; with the walls' term at `v_ib = v_i`
//!   instead of the mirrored `2 v_i`, before the correction below, 0.22 ν against 0.46–0.62 ν). Monaghan's term
//!   with the factor 2(d + 2), exact for the continuous kernel, gives `α ν ∇²v` on the rest lattice, `α` =
//!   `viscosity_lattice_factor` ≈ 0.70 for the cubic spline at h = 2 spacings; the solver divides ν and ν_b
//!   by `α` (without it the layers fitted 0.70–0.77 ν and the worst was 0.080 U off).
//! * `free_slip_floor_leaves_the_slab_sliding`: with ν_b = 0 (the default) every layer keeps at least
//!   0.98 U: the fluid's own viscosity does not act against the floor.
//! * `stiff_wall_viscosity_slows_and_never_reverses`: ν_b = 1 m²/s, the largest a scene accepts (ν_b dt/d² =
//!   200 at dt = 5 ms): the run stays finite and the first layer comes to rest without its flow turning
//!   back (the term is taken implicitly; explicitly, ν_b = 0.01 m²/s already reversed it to −1.2 U and
//!   1 m²/s threw particles out of the domain).
//! * `friction_shares_make_part_of_a_floor_free_slip`: `Boundary::set_friction` per sample, kept through
//!   the solver's reordering of the samples.

use detailflow::par::Par;
use detailflow::sph::{
    box_lattice, core, viscosity_lattice_factor, Boundary, CubicSpline, Dfsph, DfsphConfig, Kernel, SphConfig,
    SphSolver,
};

const D: f32 = 0.005;
const U: f32 = 0.05;
const NU: f32 = 0.002;
const T_END: f64 = 0.1;
const LAYERS: usize = 12;

/// Layer-mean velocity along x of the slab's middle at `T_END`, per layer of height `D` above the floor.
fn slide(wall_viscosity: f32) -> Vec<f64> {
    slide_over(wall_viscosity, None, 12.0 * D..28.0 * D)
}

/// [`slide`] with the floor's friction shares set by `share` (all 1 when `None`), averaged over the slab
/// columns whose start position (x at t = 0) lies in `columns`.
fn slide_over(wall_viscosity: f32, share: Option<fn([f32; 3]) -> f32>, columns: std::ops::Range<f32>) -> Vec<f64> {
    let par = Par::threads(2).unwrap();
    // explicit viscosity: dt well below d²/(8ν) = 1.6 ms
    let mut sph = slab(NU, wall_viscosity, share, 1e-3, &par);
    while sph.time() < T_END {
        sph.step(&par).unwrap();
    }
    let p = sph.particles();
    let (x, y, z, vx) = (p.plane(core::X), p.plane(core::Y), p.plane(core::Z), p.plane(core::VX));
    let shift = (sph.time() as f32) * U;
    let (mut sum, mut n) = (vec![0.0f64; LAYERS], vec![0usize; LAYERS]);
    for i in 0..p.len() {
        let (xm, zm) = (x[i] - shift, z[i]);
        if !columns.contains(&xm) || !(6.0 * D..18.0 * D).contains(&zm) {
            continue;
        }
        let l = (y[i] / D).floor();
        if (0.0..LAYERS as f32).contains(&l) {
            sum[l as usize] += vx[i] as f64;
            n[l as usize] += 1;
        }
    }
    (0..LAYERS).map(|l| sum[l] / n[l].max(1) as f64).collect()
}

/// The slab of `LAYERS` × 40 × 24 particles at rest density sliding at `U` over a floor of lattice samples
/// (friction shares `share`), no gravity, fluid viscosity `nu`, wall viscosity `wall_viscosity`.
fn slab(
    nu: f32,
    wall_viscosity: f32,
    share: Option<fn([f32; 3]) -> f32>,
    dt_max: f32,
    par: &Par,
) -> SphSolver<CubicSpline, Dfsph> {
    let (nx, nz) = (40.0 * D, 24.0 * D);
    let mut walls = Boundary::new();
    walls.add_lattice_points(&box_lattice(
        [-10.0 * D, -2.0 * D, -6.0 * D],
        [nx + 10.0 * D, 0.0, nz + 6.0 * D],
        D,
    ));
    if let Some(share) = share {
        walls.set_friction(share);
    }
    let mut cfg = SphConfig::water(D, ([-0.1, -0.05, -0.1], [nx + 0.1, 0.2, nz + 0.1]));
    cfg.gravity = [0.0; 3];
    cfg.viscosity = nu;
    cfg.wall_viscosity = wall_viscosity;
    cfg.dt_max = dt_max;
    let mut sph = SphSolver::new(cfg, Dfsph::new(DfsphConfig::default()), walls, par).unwrap();
    sph.add_fluid(&box_lattice([0.0; 3], [nx, LAYERS as f32 * D, nz], D), |_| {
        [U, 0.0, 0.0]
    })
    .unwrap();
    sph
}

/// `erf` to 1.5e-7 (Abramowitz & Stegun 7.1.26).
fn erf(x: f64) -> f64 {
    let t = 1.0 / (1.0 + 0.327_591_1 * x.abs());
    let poly =
        t * (0.254_829_592 + t * (-0.284_496_736 + t * (1.421_413_741 + t * (-1.453_152_027 + t * 1.061_405_429))));
    (1.0 - poly * (-x * x).exp()).copysign(x)
}

/// The ν for which `U erf(y / (2 √(ν t)))` gives `u` at height `y` (bisection).
fn fitted_nu(u: f64, y: f64) -> f64 {
    let (mut lo, mut hi) = (1e-9f64, 1.0f64);
    for _ in 0..200 {
        let mid = (lo * hi).sqrt();
        if U as f64 * erf(y / (2.0 * (mid * T_END).sqrt())) > u {
            lo = mid; // too steep: more viscosity lowers u
        } else {
            hi = mid;
        }
    }
    (lo * hi).sqrt()
}

#[test]
fn no_slip_floor_grows_the_stokes_boundary_layer() {
    let u = slide(NU);
    let delta = 2.0 * (NU as f64 * T_END).sqrt();
    let mut worst = 0.0f64;
    let mut fits = Vec::new();
    for (l, &ul) in u.iter().enumerate() {
        let y = (l as f64 + 0.5) * D as f64;
        let want = U as f64 * erf(y / delta);
        let off = (ul - want) / U as f64;
        let fit = fitted_nu(ul, y) / NU as f64;
        println!("layer {l:2}: u {ul:.5} m/s, U erf(y/δ) {want:.5} ({off:+.4} U), fitted ν {fit:.3} ν");
        worst = worst.max(off.abs());
        if l <= 6 {
            fits.push(fit);
        }
    }
    assert!(worst <= 0.03, "boundary layer off Stokes' profile by {worst} U");
    // the solver divides ν by the lattice factor α, so each layer diffuses at ν
    let k = CubicSpline::with_radius(2.0 * D);
    let alpha = viscosity_lattice_factor(&k, D, sph_volume(&k)) as f64;
    println!("lattice factor α = {alpha:.3}");
    for (l, f) in fits.iter().enumerate() {
        assert!((f - 1.0).abs() <= 0.10, "layer {l} diffuses at {f} ν (α = {alpha})");
    }
    // no slip: the layer next to the floor fits the same ν as the layers above it
    let mut outer = fits[1..].to_vec();
    outer.sort_by(f64::total_cmp);
    let median = outer[outer.len() / 2];
    assert!(
        (fits[0] / median - 1.0).abs() <= 0.15,
        "first layer fits ν = {:.3} ν against {median:.3} ν above it: the floor slips",
        fits[0]
    );
}

#[test]
fn free_slip_floor_leaves_the_slab_sliding() {
    let u = slide(0.0);
    for (l, &ul) in u.iter().enumerate() {
        println!("layer {l:2}: u {ul:.5} m/s");
        assert!(
            ul >= 0.98 * U as f64,
            "layer {l} slowed to {ul} m/s on a free-slip floor"
        );
    }
}

/// Friction shares follow the samples through the solver's reordering: a floor free-slip where x < 20
/// spacings and no-slip beyond leaves the first layer, 8–16 spacings either side of the change, sliding
/// over the first half (≥ 0.85 U; measured 0.90 U: the slowed fluid ahead holds it back through the
/// pressure and the fluid's viscosity) and nearly stopped over the second (≤ 0.2 U; measured 0.10 U, as in
/// the middle of a floor no-slip everywhere). Shares left in the samples' first order would mix both halves.
#[test]
fn friction_shares_make_part_of_a_floor_free_slip() {
    let half: fn([f32; 3]) -> f32 = |p| if p[0] < 20.0 * D { 0.0 } else { 1.0 };
    let free = slide_over(NU, Some(half), 4.0 * D..12.0 * D);
    let stuck = slide_over(NU, Some(half), 28.0 * D..36.0 * D);
    println!(
        "first layer: {:.5} m/s over the free-slip part, {:.5} m/s over the no-slip part",
        free[0], stuck[0]
    );
    assert!(free[0] >= 0.85 * U as f64, "free-slip part: {} m/s", free[0]);
    assert!(stuck[0] <= 0.2 * U as f64, "no-slip part: {} m/s", stuck[0]);
}

/// The particle volume the solver uses (`lattice_volume`: 1 / Σ W over the rest lattice).
fn sph_volume(k: &CubicSpline) -> f32 {
    detailflow::sph::kernels::lattice_volume(k, D)
}

#[test]
fn stiff_wall_viscosity_slows_and_never_reverses() {
    let par = Par::threads(2).unwrap();
    let mut sph = slab(0.0, 1.0, None, 5e-3, &par);
    while sph.time() < 0.02 {
        sph.step(&par).expect("a stiff wall viscosity must not stop the run");
    }
    let p = sph.particles();
    let (y, vx) = (p.plane(core::Y), p.plane(core::VX));
    let (mut lo, mut hi, mut sum, mut n) = (f32::MAX, f32::MIN, 0.0f64, 0usize);
    for i in 0..p.len() {
        assert!(
            vx[i].is_finite() && (-0.05 * U..=1.05 * U).contains(&vx[i]),
            "particle {i}: vx {}",
            vx[i]
        );
        if y[i] < D {
            (lo, hi, sum, n) = (lo.min(vx[i]), hi.max(vx[i]), sum + vx[i] as f64, n + 1);
        }
    }
    println!(
        "first layer: vx {lo:.5} … {hi:.5} m/s, mean {:.5} m/s after {} steps",
        sum / n as f64,
        sph.steps()
    );
    assert!(
        sum / n as f64 <= 0.1 * U as f64,
        "first layer still at {} m/s",
        sum / n as f64
    );
}

/// A support too small for the viscosity term to diffuse (lattice factor α below
/// `sph::MIN_VISCOSITY_FACTOR`, 3.7e-4 … 0.06 for the cubic spline at radius factors 1.42–1.5) is
/// refused with viscosity, naming the radius factor, rather than divided by a tiny α; without viscosity it is
/// accepted, and radius factor 2 with viscosity is.
#[test]
fn viscosity_on_a_support_too_small_is_refused() {
    let par = Par::threads(1).unwrap();
    let build = |radius_factor: f32, nu: f32| {
        let mut cfg = SphConfig::water(D, ([-0.1; 3], [0.1; 3]));
        cfg.radius_factor = radius_factor;
        cfg.viscosity = nu;
        SphSolver::<CubicSpline, _>::new(cfg, Dfsph::new(DfsphConfig::default()), Boundary::new(), &par)
    };
    let err = match build(1.5, NU) {
        Err(e) => e.to_string(),
        Ok(_) => panic!("radius factor 1.5 with viscosity was accepted"),
    };
    println!("{err}");
    assert!(err.contains("radius_factor = 1.5"), "{err}");
    assert!(build(1.5, 0.0).is_ok());
    let sph = build(2.0, NU).unwrap();
    assert!(
        (sph.viscosity_factor() - 0.698).abs() < 0.01,
        "α = {}",
        sph.viscosity_factor()
    );
}

/// The explicit viscosity's time-step bound `d² α / (8 ν)`: a viscosity whose bound lies below `dt_min` is refused
/// with the bound in the message; one whose bound lies between `dt_min` and `dt_max` caps the step there.
#[test]
fn explicit_viscosity_caps_the_time_step() {
    let par = Par::threads(1).unwrap();
    let build = |nu: f32| {
        let mut cfg = SphConfig::water(D, ([-0.1; 3], [0.1; 3]));
        cfg.viscosity = nu;
        cfg.dt_min = 1e-5;
        cfg.dt_max = 5e-3;
        SphSolver::<CubicSpline, _>::new(cfg, Dfsph::new(DfsphConfig::default()), Boundary::new(), &par)
    };
    // bound at ν = 0.5: 25e-6 · 0.698 / 4 = 4.4e-6 s < dt_min
    let err = match build(0.5) {
        Err(e) => e.to_string(),
        Ok(_) => panic!("ν = 0.5 m²/s at d = 5 mm was accepted"),
    };
    println!("{err}");
    assert!(err.contains("dt_min"), "{err}");
    // bound at ν = 0.01: 2.2e-4 s, between dt_min and dt_max
    let mut sph = build(0.01).unwrap();
    sph.add_fluid(&box_lattice([0.0; 3], [8.0 * D; 3], D), |_| [0.0; 3])
        .unwrap();
    sph.step(&par).unwrap();
    let bound = 0.125 * D * D * sph.viscosity_factor() / 0.01;
    let dt = sph.dt();
    println!("dt {dt:e} s, bound {bound:e} s");
    assert!(
        dt <= bound * (1.0 + 1e-6) && dt > 0.5 * bound,
        "dt {dt} against the bound {bound}"
    );
}
