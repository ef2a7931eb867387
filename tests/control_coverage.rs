//! The run summary's coverage measure, `ControlStats::covered_share` (the
//! share of active control particles with α_i < 0.1, eq. 4: α_i = 1 −
//! min(1, Σ V_e W(x_i − x_e) φ_e)), under attraction and repulsion (the
//! control issue: "attraction fills an empty spherical target with fluid
//! (coverage rises above a stated level); w_a < 0 empties a region"), on the
//! lattice and on particles. On particles `V_e = m/ρ_e` with the particle's
//! summed density (`control/sph.rs`, "Volume").
//!
//! | case | covered share at the first update → end | bound |
//! |---|---|---|
//! | LBM, attraction w_a = 3e-2 into an empty sphere (r = 5, h = 5) touching the surface, 3000 steps | 0 → 0.815 (0.605 at step 2000) | > 0.5 |
//! | LBM, repulsion w_a = −3e-3 of a submerged sphere (r = 5, top one cell under the surface), 1500 steps | 1.0 → 0 (0 from step 1200 to 3000) | start ≥ 0.9, end < 0.1 |
//! | SPH, repulsion w_a = −300 m/s² of a submerged sphere (r = 8 cm, top at the surface), 200 steps | 0.970 → 0 (0 from step 100 to 600; 148 → 29 particles inside) | start ≥ 0.9, < 0.1 at every update from step 100 |
//! | SPH, attraction w_a = 3000 m/s² into an empty sphere touching the surface from above (r = 8 cm, h = 10 cm), 600 steps | 0 → 0.438 (0.406–0.531 from step 220; 0 → 114 particles inside) | > 0.3 at every update from step 300; each α_i within 0.06 of its ball's empty share |
//!
//! Measured with `cargo test --release --test control_coverage -- --nocapture --include-ignored`.

use detailflow::control::functions::MovingSphere;
use detailflow::control::{
    ControlConfig, ControlKernel, ControlSet, ControlStats, LbmControl, Motion, SetParams, SphControl,
};
use detailflow::lbm::{Collision, Face, FreeSurfaceConfig, LbmConfig, LbmSolver, Phase};
use detailflow::par::Par;
use detailflow::sph::{box_lattice, Boundary, CubicSpline, Dfsph, SphConfig, SphSolver};
use detailflow::world::World;

/// A still sphere of control particles at `c` (radius `r`, sampled every
/// `spacing`) that attracts (`w_a > 0`) or repels, without velocity force.
fn target(c: [f32; 3], r: f32, spacing: f32, w_a: f32) -> ControlSet {
    let sphere = MovingSphere::new(c, r, [0.0; 3], spacing).unwrap();
    ControlSet::new(
        "target",
        Motion::Function(Box::new(sphere)),
        SetParams {
            w_a,
            w_v: 0.0,
            ..SetParams::default()
        },
    )
    .unwrap()
}

/// A sphere of control particles every 2 cells (h = 5 cells) at `c` with
/// radius `r` and attraction `w_a`, in a closed 24 × 32 × 24 free-surface
/// tank without gravity, liquid below `level`. Checks that every cell inside
/// the sphere starts with fill `start_fill`, runs `steps` steps and returns
/// the control statistics after the first update and at the end, and the
/// covered share every 100 steps.
fn lbm_sphere(
    level: usize,
    c: [f32; 3],
    r: f32,
    w_a: f32,
    start_fill: f32,
    steps: usize,
) -> (ControlStats, ControlStats, Vec<f64>) {
    let n = [24, 32, 24];
    let mut lbm = LbmSolver::new(LbmConfig {
        size: n,
        faces: [[Face::Wall; 2]; 3],
        collision: Collision::bgk(0.55),
        body_force: [0.0; 3],
        force_field: true,
    })
    .unwrap();
    lbm.enable_free_surface(FreeSurfaceConfig::default(), |_, y, _| {
        if y < level {
            Phase::Liquid
        } else {
            Phase::Gas
        }
    });
    for z in 0..n[2] {
        for y in 0..n[1] {
            for x in 0..n[0] {
                let p = [x, y, z].map(|v| v as f32 + 0.5);
                if (0..3).map(|a| (p[a] - c[a]).powi(2)).sum::<f32>() < r * r {
                    assert_eq!(lbm.fill(x, y, z), start_fill, "cell ({x}, {y}, {z}) at the start");
                }
            }
        }
    }
    let set = target(c, r, 2.0, w_a);
    let ctl = LbmControl::new(vec![set], ControlConfig::lbm(), &lbm).unwrap();
    let mut world = World::new(lbm, Par::threads(2).unwrap()).with_control(ctl);
    let stats = |w: &World| w.control.as_ref().unwrap().stats;
    world.step().unwrap();
    let first = stats(&world);
    assert_eq!(first.updates, 1);
    let mut trace = vec![first.covered_share];
    for k in 1..steps {
        if let Err(e) = world.step() {
            panic!("w_a {w_a}: stopped at step {k}: {e}");
        }
        if k % 100 == 0 {
            trace.push(stats(&world).covered_share);
        }
    }
    assert!(world.lbm.first_non_finite().is_none());
    (first, stats(&world), trace)
}

/// Water 20 cm deep resting in a 40 cm tank (spacing 2.5 cm, DFSPH, gravity
/// faded inside attraction zones) and a sphere of control particles every
/// 4 cm (h = 10 cm) at `c` with radius `r` and attraction `w_a`; returns the
/// statistics after the first update and at the end, the covered share
/// every 20 steps, the fluid particles inside the sphere at the start and
/// at the end, and per control particle its α_i and the empty share of its
/// ball at the end ([`empty_share`]).
#[allow(clippy::type_complexity)]
fn sph_sphere(
    c: [f32; 3],
    r: f32,
    w_a: f32,
    steps: usize,
) -> (ControlStats, ControlStats, Vec<f64>, [usize; 2], Vec<(f32, f32)>) {
    let d = 0.025;
    let par = Par::threads(2).unwrap();
    let mut walls = Boundary::new();
    walls.add_tank([0.0; 3], [0.4, 0.6, 0.4], d, 2, false);
    let mut cfg = SphConfig::water(d, ([-0.2; 3], [0.6, 0.8, 0.6]));
    cfg.dt_max = 2e-3;
    let mut sph = SphSolver::<CubicSpline, _>::new(cfg, Dfsph::default(), walls, &par).unwrap();
    sph.add_fluid(&box_lattice([0.0; 3], [0.4, 0.2, 0.4], d), |_| [0.0; 3])
        .unwrap();
    let set = target(c, r, 0.04, w_a);
    let mut ctl = SphControl::new(
        vec![set],
        ControlConfig {
            fade_gravity: true,
            // every step, so α_i of the last update describes the state it is compared with
            interval: 1,
            ..ControlConfig::sph()
        },
        &sph,
    )
    .unwrap();
    let inside = |sph: &SphSolver<CubicSpline, Dfsph>| {
        let p = sph.particles();
        (0..p.len())
            .filter(|&i| (0..3).map(|a| (p.position(i)[a] - c[a]).powi(2)).sum::<f32>() < r * r)
            .count()
    };
    let start = inside(&sph);
    ctl.step(&mut sph, &par).unwrap();
    let first = ctl.stats;
    assert_eq!(first.updates, 1);
    let mut trace = vec![first.covered_share];
    for k in 1..steps {
        if let Err(e) = ctl.step(&mut sph, &par) {
            panic!("w_a {w_a}: step {k}: {e}");
        }
        if k % 20 == 0 {
            trace.push(ctl.stats.covered_share);
        }
    }
    let set = &ctl.sets()[0];
    let p = sph.particles();
    let fluid: Vec<[f32; 3]> = (0..p.len()).map(|i| p.position(i)).collect();
    let alphas = (0..set.len())
        .map(|i| {
            (
                set.alpha[i],
                empty_share([set.x[i], set.y[i], set.z[i]], set.kernel(), &fluid, d),
            )
        })
        .collect();
    (first, ctl.stats, trace, [start, inside(&sph)], alphas)
}

/// The share of the kernel weight of the ball of `k` at `x` (eq. 5, midpoint
/// sums on a lattice of spacing d/3) where no fluid particle lies within
/// 0.87 d (the farthest a point of a full lattice of spacing d is from its
/// nearest particle): what α_i should read.
fn empty_share(x: [f32; 3], k: &ControlKernel, fluid: &[[f32; 3]], d: f32) -> f32 {
    let h = k.radius();
    let dist2 = |a: [f32; 3], b: [f32; 3]| (0..3).map(|t| (a[t] - b[t]).powi(2)).sum::<f32>();
    let near: Vec<[f32; 3]> = fluid
        .iter()
        .copied()
        .filter(|&q| dist2(q, x) < (h + d).powi(2))
        .collect();
    let step = d / 3.0;
    let n = (h / step).ceil() as i32;
    let (mut all, mut empty) = (0.0f64, 0.0f64);
    for a in -n..=n {
        for b in -n..=n {
            for c in -n..=n {
                let q = [a, b, c].map(|o| o as f32 + 0.5);
                let q = [x[0] + q[0] * step, x[1] + q[1] * step, x[2] + q[2] * step];
                let w = k.w(dist2(q, x)) as f64;
                if w > 0.0 {
                    all += w;
                    if !near.iter().any(|&e| dist2(e, q) < (0.87 * d).powi(2)) {
                        empty += w;
                    }
                }
            }
        }
    }
    (empty / all) as f32
}

/// LBM: attraction (w_a = 3e-2 cells/step², ten times `control_lbm.rs`'s
/// target test) pulls the pool up into an empty sphere of radius 5 whose
/// lowest point touches the surface (pool 12 cells deep, centre at 17): the
/// covered share rises from 0 at the first update to above 0.5 after 3000
/// steps (measured 0.815; 0.605 at step 2000; mean coverage 0.034 → 0.929).
/// With h = r the particles next to the sphere's rim are covered only once
/// the liquid reaches a kernel radius beyond it, so the share rises slowly:
/// at w_a = 3e-3 and a 3-cell gap it was 0.148 after 3000 steps (mean
/// coverage 0.75), which is why the stronger pull is used here. Fails if the
/// attraction does not move liquid into the sphere (sign, α or the fill
/// weights of the gather wrong) or `covered_share` is not updated.
#[test]
fn lbm_attraction_raises_the_covered_share_of_an_empty_sphere() {
    let (first, last, trace) = lbm_sphere(12, [12.0, 17.0, 12.0], 5.0, 3e-2, 0.0, 3000);
    eprintln!(
        "LBM attraction: covered share {:.3} -> {:.3} (every 100 steps {trace:.3?}), mean coverage {:.3} -> {:.3}, {} particles",
        first.covered_share, last.covered_share, first.mean_coverage, last.mean_coverage, last.particles
    );
    assert!(first.particles > 50, "{first:?}");
    assert_eq!(first.covered_share, 0.0, "the empty sphere starts uncovered");
    assert!(
        last.covered_share > 0.5,
        "covered share after 3000 steps: {}",
        last.covered_share
    );
}

/// LBM: repulsion (w_a = −3e-3) of a sphere of radius 5 that starts full of
/// liquid (centre 12, its top one cell under the surface at 18): the covered
/// share falls from ≥ 0.9 (measured 1.0) to below 0.1 within 1500 steps
/// (measured 0: the share is 0 from step 1200 on, and stays so up to step
/// 3000; mean coverage 0.989 → 0.020). Fails if the repulsion does not push
/// liquid out (sign, or the gas cannot replace it) or the share is not
/// updated.
#[test]
fn lbm_repulsion_lowers_the_covered_share_of_a_full_sphere() {
    let (first, last, trace) = lbm_sphere(18, [12.0, 12.0, 12.0], 5.0, -3e-3, 1.0, 1500);
    eprintln!(
        "LBM repulsion: covered share {:.3} -> {:.3} (every 100 steps {trace:.3?}), mean coverage {:.3} -> {:.3}",
        first.covered_share, last.covered_share, first.mean_coverage, last.mean_coverage
    );
    assert!(first.covered_share >= 0.9, "the full sphere starts covered: {first:?}");
    assert!(
        last.covered_share < 0.1,
        "covered share after 1500 steps: {}",
        last.covered_share
    );
}

/// SPH: repulsion (w_a = −300 m/s²) of a sphere of radius 8 cm whose top
/// touches the surface (centre 12 cm, water 20 cm deep): the covered share
/// falls from ≥ 0.9 (measured 0.970, 32 of 33 particles) to below 0.1 by
/// step 100 and stays there at every update to step 200 (measured 0.121 at
/// step 80 and 0 from step 100 on, up to step 600, while water sloshes back
/// around the sphere: mean coverage 0.969 at the first update, 0.424 at step
/// 200, 0.348 at step 600; 148 particles inside at the start, 29 at step 200,
/// 10 at step 600). Fails if the repulsion does not push the particles out
/// or the share is not updated.
#[test]
fn sph_repulsion_lowers_the_covered_share_of_a_full_sphere() {
    let (first, last, trace, inside, _) = sph_sphere([0.2, 0.12, 0.2], 0.08, -300.0, 200);
    eprintln!(
        "SPH repulsion: covered share {:.3} -> {:.3} (every 20 steps {trace:.3?}), mean coverage {:.3} -> {:.3}, particles inside {inside:?}",
        first.covered_share, last.covered_share, first.mean_coverage, last.mean_coverage
    );
    assert!(first.covered_share >= 0.9, "the full sphere starts covered: {first:?}");
    // trace[k] is the share after step 20 k
    for (k, &share) in trace.iter().enumerate().skip(5) {
        assert!(share < 0.1, "covered share after step {}: {share}", 20 * k);
    }
    assert!(last.covered_share < 0.1, "{last:?}");
}

/// SPH: attraction (w_a = 3000 m/s², ten times `control_sph.rs`'s target
/// test, gravity faded) into an empty sphere of radius 8 cm whose lowest
/// point touches the surface (centre 28 cm; 32 control particles): the
/// covered share rises from 0 to above 0.3 by step 300 and stays there to
/// step 600 (measured 0.344 at step 200, 0.406–0.531 from step 220 on, 0.438
/// = 14 of 32 at step 600; mean coverage 0.047 → 0.874; 0 → 114 particles
/// inside against 137 at rest spacing). Every control particle's α_i is
/// within 0.06 of the empty share of its ball ([`empty_share`]; measured
/// worst 0.039, at the lowest particle next to the pool, 0.021 for the
/// others; the run with `V_e = m/ρ₀` read 0.125 at the centre after 600
/// steps, where the empty share was 0.000).
///
/// The bound is below the lattice test's 0.5 because h = 10 cm > r: the 13
/// particles 6.9 and 8 cm from the centre have balls reaching 17–18 cm from
/// it, and at step 600 11–25 % of their kernel weight lies where no fluid
/// particle is within 0.87 d (α 0.12–0.28; only the lowest, at the pool, is
/// covered), so at most 20 of 32 (0.625) can be covered unless the water
/// piles up far past the target; of the 19 inner ones, 6 on the upper side
/// read α 0.10–0.16.
///
/// With `V_e = m/ρ₀` instead the share stayed at 0.031 (one particle;
/// mean coverage 0.81, 120 particles inside): the water held up by the
/// attraction sits at 0.90 ρ₀ inside the sphere (DFSPH clamps negative
/// pressure), so even the centre particle, whose ball is inside the water,
/// read α = 0.125; the same state gives α = 0.020 there with `m/ρ_e` and a
/// share of 0.531. Fails if α does not measure the empty share of the ball
/// (`V_e` back to `m/ρ₀`: share 0.031, α 0.125 at the full centre), the
/// attraction does not fill the sphere, or the share is not updated.
#[test]
fn sph_attraction_raises_the_covered_share_of_an_empty_sphere() {
    let (first, last, trace, inside, alphas) = sph_sphere([0.2, 0.28, 0.2], 0.08, 3000.0, 600);
    let worst = alphas.iter().map(|&(a, e)| (a - e).abs()).fold(0.0f32, f32::max);
    eprintln!(
        "SPH attraction: covered share {:.3} -> {:.3} (every 20 steps {trace:.3?}), mean coverage {:.3} -> {:.3}, particles inside {inside:?}; (alpha, empty share) {alphas:.3?}, worst difference {worst:.3}",
        first.covered_share, last.covered_share, first.mean_coverage, last.mean_coverage
    );
    assert!(worst < 0.06, "alpha against the empty share of the ball: {alphas:?}");
    assert_eq!(inside[0], 0, "the sphere starts empty");
    assert_eq!(first.covered_share, 0.0, "the empty sphere starts uncovered");
    // trace[k] is the share after step 20 k
    for (k, &share) in trace.iter().enumerate().skip(15) {
        assert!(share > 0.3, "covered share after step {}: {share}", 20 * k);
    }
    assert!(
        last.covered_share > 0.3,
        "covered share after 600 steps: {}",
        last.covered_share
    );
}
