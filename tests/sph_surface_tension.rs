//! Surface tension of Akinci et al. 2013: a 10³ cube of fluid (d = 2 cm) without gravity or walls, DFSPH, 0.5 s.
//!
//! * with γ = 0.05 it rounds up towards a sphere: the ratio of the largest to the mean distance from the centroid
//!   (1.63 for the 10³ lattice cube, 4/3 for a uniform ball) falls by more than 0.3 (measured 1.63 → 1.27), while with
//!   γ = 0 it changes by less than 0.02 (measured 0; γ = 1 is too strong at this resolution: it throws single particles off
//!   the surface at ~2 m/s);
//! * momentum stays zero to float rounding with surface tension on: |Σ m v| below 1e-5 of Σ m |v| in every step
//!   (the pass is pairwise antisymmetric; `f32` sums per particle in list order);
//! * the normal attributes exist only when surface tension is on; a negative or non-finite γ is refused.

use detailflow::par::Par;
use detailflow::sph::{box_lattice, Attr, CubicSpline, Dfsph, SphConfig, SphError, SphSolver};

const D: f32 = 0.02;

fn solver(gamma: Option<f32>) -> SphSolver<CubicSpline, Dfsph> {
    let mut cfg = SphConfig::water(D, ([-0.5; 3], [0.7; 3]));
    cfg.gravity = [0.0; 3];
    cfg.viscosity = 1e-3;
    cfg.surface_tension = gamma;
    let par = Par::Seq;
    let mut sph = SphSolver::new(cfg, Dfsph::default(), Default::default(), &par).unwrap();
    sph.add_fluid(&box_lattice([0.0; 3], [0.2; 3], D), |_| [0.0; 3])
        .unwrap();
    sph
}

/// Largest over mean distance from the centroid.
fn roundness(sph: &SphSolver<CubicSpline, Dfsph>) -> f64 {
    let p = sph.particles();
    let n = p.len() as f64;
    let mut c = [0.0f64; 3];
    for i in 0..p.len() {
        for (a, v) in c.iter_mut().zip(p.position(i)) {
            *a += v as f64 / n;
        }
    }
    let d: Vec<f64> = (0..p.len())
        .map(|i| {
            let x = p.position(i);
            (0..3).map(|a| (x[a] as f64 - c[a]).powi(2)).sum::<f64>().sqrt()
        })
        .collect();
    d.iter().copied().fold(0.0, f64::max) / (d.iter().sum::<f64>() / n)
}

/// Run to 0.5 s; returns (roundness before, after, worst |Σ m v| / Σ m |v|).
fn run(gamma: Option<f32>) -> (f64, f64, f64) {
    let par = Par::threads(2).unwrap();
    let mut sph = solver(gamma);
    let before = roundness(&sph);
    let mut worst = 0.0f64;
    while sph.time() < 0.5 {
        sph.step(&par).unwrap();
        let p = sph.particles();
        let mom = sph.momentum();
        let speed: f64 = (0..p.len())
            .map(|i| p.velocity(i).iter().map(|&v| (v as f64).powi(2)).sum::<f64>().sqrt())
            .sum::<f64>()
            * sph.mass() as f64;
        let m = (mom[0].powi(2) + mom[1].powi(2) + mom[2].powi(2)).sqrt();
        if speed > 0.0 {
            worst = worst.max(m / speed);
        }
    }
    println!(
        "gamma {gamma:?}: {} steps, max/mean distance from the centroid {before:.4} -> {:.4}, worst |P| / Σ m|v| \
         {worst:.2e}",
        sph.steps(),
        roundness(&sph)
    );
    (before, roundness(&sph), worst)
}

#[test]
fn a_cube_rounds_up_with_surface_tension_only() {
    let (b1, a1, worst) = run(Some(0.05));
    let (b0, a0, _) = run(Some(0.0));
    assert!(b1 - a1 > 0.3, "with surface tension {b1} -> {a1}");
    assert!((b0 - a0).abs() < 0.02, "without surface tension {b0} -> {a0}");
    assert!(worst < 1e-5, "momentum / Σ m|v| = {worst}");
}

#[test]
fn normals_only_when_asked_and_bad_gamma_refused() {
    assert!(solver(Some(0.5)).particles().has(Attr::NormalX));
    assert!(!solver(None).particles().has(Attr::NormalX));
    assert!(!solver(Some(0.0)).particles().has(Attr::NormalX));
    for g in [-1.0, f32::NAN] {
        let mut cfg = SphConfig::water(D, ([-0.5; 3], [0.7; 3]));
        cfg.surface_tension = Some(g);
        let e = SphSolver::<CubicSpline, _>::new(cfg, Dfsph::default(), Default::default(), &Par::Seq)
            .err()
            .unwrap();
        assert!(
            matches!(&e, SphError::Config(m) if m.contains("surface_tension")),
            "{e}"
        );
    }
}
