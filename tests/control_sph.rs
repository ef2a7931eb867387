//! Control particles on SPH (paper §3, §4): eq. 9 on particles, attraction
//! into a target through the neighbour grid, and extreme strengths.

use detailflow::control::functions::MovingSphere;
use detailflow::control::{ControlConfig, ControlMode, ControlSet, Keys, Motion, SetParams, SphControl, SphMethod};
use detailflow::par::Par;
use detailflow::sph::{box_lattice, core, Boundary, CubicSpline, Dfsph, SphConfig, SphSolver};

/// Mean velocity and the energy of the deviation from it over the particles
/// inside `[lo, hi)³`.
fn coarse_and_detail(sph: &SphSolver<CubicSpline, Dfsph>, lo: f32, hi: f32) -> ([f64; 3], f64) {
    let p = sph.particles();
    let inside: Vec<usize> = (0..p.len())
        .filter(|&i| p.position(i).iter().all(|&c| c >= lo && c < hi))
        .collect();
    let n = inside.len() as f64;
    let mut mean = [0.0f64; 3];
    for &i in &inside {
        let v = p.velocity(i);
        for a in 0..3 {
            mean[a] += v[a] as f64 / n;
        }
    }
    let energy = inside
        .iter()
        .map(|&i| {
            let v = p.velocity(i);
            (0..3).map(|a| (v[a] as f64 - mean[a]).powi(2)).sum::<f64>() * 0.5
        })
        .sum();
    (mean, energy)
}

/// A block of 32³ particles (spacing 2 cm) moving with U0 plus 2D
/// Taylor–Green vortices of wavelength 8 cm, and control particles every
/// 6 cm (h = 15 cm) asking for V. One control update with a strength that
/// blends fully (w_v = 1e6 /s). In the central 32 cm cube (four whole
/// wavelengths, ≥ h from the block's faces):
///
/// * detail-preserving: the mean velocity reaches V within 10 % of |U0 − V|
///   and the vortex energy keeps ≥ 90 % (eq. 9);
/// * direct: the mean reaches V too and ≤ 30 % of the vortex energy is left.
#[test]
fn eq9_on_particles() {
    let d = 0.02f32;
    let (u0, v) = ([0.2f32, 0.0, 0.0], [0.0f32, 0.0, 0.3]);
    let k = std::f32::consts::TAU / 0.08;
    let par = Par::threads(2).unwrap();
    let run = |mode: ControlMode| {
        let mut cfg = SphConfig::water(d, ([-0.5; 3], [1.2; 3]));
        cfg.gravity = [0.0; 3];
        let mut sph = SphSolver::<CubicSpline, _>::new(cfg, Dfsph::default(), Boundary::new(), &par).unwrap();
        sph.add_fluid(&box_lattice([0.0; 3], [0.64; 3], d), |p| {
            [
                u0[0] + 0.2 * (k * p[0]).sin() * (k * p[1]).cos(),
                -0.2 * (k * p[0]).cos() * (k * p[1]).sin(),
                0.0,
            ]
        })
        .unwrap();
        sph.update_neighbours(&par).unwrap();
        let mut pts = Vec::new();
        for z in 0..11 {
            for y in 0..11 {
                for x in 0..11 {
                    pts.push([x, y, z].map(|c| 0.02 + 0.06 * c as f32));
                }
            }
        }
        let vel = vec![v; pts.len()];
        let set = ControlSet::new(
            "uniform",
            Motion::Keys(Keys::fixed(&pts).unwrap().with_velocities(vec![vel]).unwrap()),
            SetParams {
                w_v: 1e6,
                ..SetParams::default()
            },
        )
        .unwrap();
        assert!((set.kernel().radius() - 0.15).abs() < 1e-5);
        let before = coarse_and_detail(&sph, 0.16, 0.48);
        let mut ctl = SphControl::new(
            vec![set],
            ControlConfig {
                mode,
                ..ControlConfig::sph()
            },
            &sph,
        )
        .unwrap();
        ctl.update(&mut sph, &par);
        (before, coarse_and_detail(&sph, 0.16, 0.48), ctl.stats)
    };
    let ((m0, e0), (dp_mean, dp_energy), stats) = run(ControlMode::DetailPreserving);
    let (_, (direct_mean, direct_energy), _) = run(ControlMode::Direct);
    let gap = |m: [f64; 3]| ((0..3).map(|a| (m[a] - v[a] as f64).powi(2)).sum::<f64>()).sqrt();
    eprintln!(
        "before: mean {m0:?} energy {e0:.4e}; detail-preserving: mean {dp_mean:?} {:.1} %; direct: mean {direct_mean:?} \
         {:.1} %; {stats:?}",
        100.0 * dp_energy / e0,
        100.0 * direct_energy / e0
    );
    let start = gap(m0);
    assert!(start > 0.3);
    assert!(gap(dp_mean) < 0.1 * start && gap(direct_mean) < 0.1 * start);
    assert!(dp_energy >= 0.9 * e0, "detail-preserving kept {dp_energy:e} of {e0:e}");
    assert!(direct_energy <= 0.3 * e0, "direct kept {direct_energy:e} of {e0:e}");
}

/// Water 20 cm deep resting in a 40 cm tank (spacing 2.5 cm, DFSPH, dt ≤ 2 ms).
fn water_tank(par: &Par) -> SphSolver<CubicSpline, Dfsph> {
    let d = 0.025;
    let mut walls = Boundary::new();
    walls.add_tank([0.0; 3], [0.4, 0.6, 0.4], d, 2, false);
    let mut cfg = SphConfig::water(d, ([-0.2; 3], [0.6, 0.8, 0.6]));
    cfg.dt_max = 2e-3;
    let mut sph = SphSolver::<CubicSpline, _>::new(cfg, Dfsph::default(), walls, par).unwrap();
    sph.add_fluid(&box_lattice([0.0; 3], [0.4, 0.2, 0.4], d), |_| [0.0; 3])
        .unwrap();
    sph
}

/// [`water_tank`] and a target sphere (radius 8 cm, centre 10 cm above the
/// surface) sampled every 4 cm. Returns the particles inside the target after
/// `steps`.
fn tank_target(w_a: f32, w_v: f32, mode: ControlMode, steps: usize, interval: u64) -> usize {
    let par = Par::threads(2).unwrap();
    let mut sph = water_tank(&par);
    let c = [0.2f32, 0.3, 0.2];
    let target = MovingSphere::new(c, 0.08, [0.0; 3], 0.04).unwrap();
    let set = ControlSet::new(
        "target",
        Motion::Function(Box::new(target)),
        SetParams {
            w_a,
            w_v,
            ..SetParams::default()
        },
    )
    .unwrap();
    let mut ctl = SphControl::new(
        vec![set],
        ControlConfig {
            mode,
            interval,
            fade_gravity: true,
            ..ControlConfig::sph()
        },
        &sph,
    )
    .unwrap();
    for k in 0..steps {
        if let Err(e) = ctl.step(&mut sph, &par) {
            panic!("w_a {w_a} w_v {w_v} {mode:?}: step {k}: {e}");
        }
    }
    let p = sph.particles();
    assert!(p.plane(core::VX).iter().all(|v| v.is_finite()));
    (0..p.len())
        .filter(|&i| {
            let x = p.position(i);
            (0..3).map(|a| (x[a] - c[a]).powi(2)).sum::<f32>() < 0.08 * 0.08
        })
        .count()
}

/// Attraction (w_a = 300 m/s², gravity faded inside the target) lifts water
/// into the empty target touching the surface from above: after 200 steps
/// (≈ 0.4 s) more than 40 particles sit inside it (its volume holds ~137 at
/// rest spacing), with updates every step and every 4 steps (the change over
/// the four steps applied at once).
#[test]
fn attraction_draws_particles_into_a_target() {
    for interval in [1, 4] {
        let inside = tank_target(300.0, 0.0, ControlMode::DetailPreserving, 200, interval);
        eprintln!("interval {interval}: {inside} particles in the target");
        assert!(inside > 40, "interval {interval}: {inside} particles in the target");
    }
}

/// Control mode off with `fade_gravity` asked for is the uncontrolled run:
/// with an attracting target reaching into the water, 60 steps leave every
/// particle's position and velocity as plain steps leave them, to the bit
/// (gravity faded inside the target's zone would be control).
#[test]
fn mode_off_is_the_uncontrolled_run() {
    let par = Par::threads(2).unwrap();
    let (mut free, mut off) = (water_tank(&par), water_tank(&par));
    // the target's kernel zone (radius 0.08 + h) reaches 0.05 m into the water
    let target = MovingSphere::new([0.2, 0.27, 0.2], 0.08, [0.0; 3], 0.04).unwrap();
    let set = ControlSet::new(
        "target",
        Motion::Function(Box::new(target)),
        SetParams {
            w_a: 300.0,
            w_v: 5.0,
            ..SetParams::default()
        },
    )
    .unwrap();
    let config = ControlConfig {
        mode: ControlMode::Off,
        fade_gravity: true,
        ..ControlConfig::sph()
    };
    let mut ctl = SphControl::new(vec![set], config, &off).unwrap();
    for _ in 0..60 {
        free.step(&par).unwrap();
        ctl.step(&mut off, &par).unwrap();
    }
    assert!(
        ctl.stats.controlled_elements > 0,
        "the target's zone reached no particle"
    );
    for k in [core::X, core::Y, core::Z, core::VX, core::VY, core::VZ] {
        let (a, b) = (free.particles().plane(k), off.particles().plane(k));
        assert!(
            a.iter().zip(b).all(|(x, y)| x == y),
            "plane {k} differs from the uncontrolled run"
        );
    }
}

/// Strengths up to 1e6 in both modes run 120 steps without tripping the
/// SPH stability guard (finite, in the domain, density in band), also with
/// updates every 4 steps (the change over four steps at once).
#[test]
fn extreme_strengths_on_particles_stay_finite() {
    for (w_a, w_v, mode, interval) in [
        (1e6, 1e6, ControlMode::Direct, 1),
        (-1e6, 1e6, ControlMode::DetailPreserving, 1),
        (1e6, 1e6, ControlMode::DetailPreserving, 4),
    ] {
        tank_target(w_a, w_v, mode, 120, interval);
    }
}

/// A small linear congruential generator (uniform in [0, 1)).
struct Rng(u64);
impl Rng {
    fn f(&mut self) -> f32 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((self.0 >> 40) as f32) / (1u64 << 24) as f32
    }
}

/// Per particle velocity change, per set `[α_i, ṽ_i]`, controlled count, high-pass energy.
type Outcome = (Vec<[f32; 3]>, Vec<Vec<[f32; 4]>>, usize, f64);

/// A random configuration: a jittered block of 24³ fluid particles (spacing
/// 2 cm) with holes and random velocities, moved by two DFSPH steps, and 3000
/// control particles scattered over a box that pokes out of the fluid (a
/// corner of the fluid is out of reach), with
/// random velocities, influences and two kernel radii (two sets, one
/// repelling), built afresh per call. Returns what one update with
/// `method` did; with `warm`, after an earlier update and three steps, the
/// first set moving (the fluid rebinned, the moved set sorted again, the
/// still one not).
fn random_changes(method: SphMethod, mode: ControlMode, interval: u64, warm: bool) -> Outcome {
    let d = 0.02f32;
    let par = Par::threads(2).unwrap();
    let mut rng = Rng(2024);
    let mut cfg = SphConfig::water(d, ([-0.3; 3], [0.8; 3]));
    cfg.gravity = [0.0; 3];
    let mut sph = SphSolver::<CubicSpline, _>::new(cfg, Dfsph::default(), Boundary::new(), &par).unwrap();
    let mut pts = Vec::new();
    for p in box_lattice([0.0; 3], [0.48; 3], d) {
        if rng.f() < 0.15 {
            continue; // holes: coverage below 1, attraction acts
        }
        pts.push(p.map(|c| c + 0.2 * d * (rng.f() - 0.5)));
    }
    let vel: Vec<[f32; 3]> = (0..pts.len())
        .map(|_| [0; 3].map(|_: i32| 0.2 * (rng.f() - 0.5)))
        .collect();
    let index = std::cell::Cell::new(0usize);
    sph.add_fluid(&pts, |_| {
        let i = index.get();
        index.set(i + 1);
        vel[i]
    })
    .unwrap();
    for _ in 0..2 {
        sph.step(&par).unwrap();
    }
    let mut sets = Vec::new();
    for (name, n, h, w_a) in [("a", 2000usize, 0.07f32, 30.0f32), ("b", 1000, 0.11, -10.0)] {
        let cp: Vec<[f32; 3]> = (0..n).map(|_| [0; 3].map(|_: i32| 0.15 + 0.6 * rng.f())).collect();
        let cv: Vec<[f32; 3]> = (0..n).map(|_| [0; 3].map(|_: i32| rng.f() - 0.5)).collect();
        let keys = if name == "a" {
            let moved: Vec<[f32; 3]> = cp.iter().map(|p| [p[0] + 0.3, p[1] - 0.1, p[2]]).collect();
            Keys::new(vec![0.0, 1.0], vec![cp, moved])
                .unwrap()
                .with_velocities(vec![cv.clone(), cv])
        } else {
            Keys::fixed(&cp).unwrap().with_velocities(vec![cv])
        };
        let mut set = ControlSet::new(
            name,
            Motion::Keys(keys.unwrap()),
            SetParams {
                radius: Some(h),
                spacing: Some(0.03),
                w_a,
                w_v: 8.0,
                ..SetParams::default()
            },
        )
        .unwrap();
        for v in set.influence.iter_mut() {
            *v = 0.5 + rng.f();
        }
        sets.push(set);
    }
    let config = ControlConfig {
        mode,
        interval,
        fade_gravity: true,
        ..ControlConfig::sph()
    };
    let mut ctl = SphControl::with_method(sets, config, &sph, method).unwrap();
    if warm {
        ctl.update(&mut sph, &par);
        for _ in 0..3 {
            sph.step(&par).unwrap();
        }
    }
    let before: Vec<[f32; 3]> = (0..sph.particles().len())
        .map(|i| sph.particles().velocity(i))
        .collect();
    ctl.update(&mut sph, &par);
    let p = sph.particles();
    let change = (0..p.len())
        .map(|i| {
            let v = p.velocity(i);
            [0, 1, 2].map(|a| v[a] - before[i][a])
        })
        .collect();
    let per_set = ctl
        .sets()
        .iter()
        .map(|s| (0..s.len()).map(|i| [s.alpha[i], s.tx[i], s.ty[i], s.tz[i]]).collect())
        .collect();
    (
        change,
        per_set,
        ctl.stats.controlled_elements,
        ctl.stats.high_pass_energy,
    )
}

/// The binned pair search (the default) against the pairwise reference on a
/// random configuration, both modes, every step and every 4 steps, and a
/// second update after the fluid and one set moved: both
/// visit the same pairs with the same weights and differ only in f32
/// summation order. Every particle's velocity change agrees within 1e-4 of
/// the largest change (plus 1e-7 m/s), every α_i and ṽ_i within 1e-4, the
/// controlled count within 0.1 % and the high-pass energy within 1e-3.
#[test]
fn binned_matches_pairwise_on_a_random_configuration() {
    for (mode, interval, warm) in [
        (ControlMode::DetailPreserving, 1, false),
        (ControlMode::Direct, 1, false),
        (ControlMode::DetailPreserving, 4, false),
        (ControlMode::DetailPreserving, 1, true),
    ] {
        let (fast, fast_sets, fast_n, fast_e) = random_changes(SphMethod::Binned, mode, interval, warm);
        let (exact, exact_sets, exact_n, exact_e) = random_changes(SphMethod::Pairwise, mode, interval, warm);
        let norm = |v: &[f32; 3]| (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
        let largest = exact.iter().map(norm).fold(0.0f32, f32::max);
        let worst = fast
            .iter()
            .zip(&exact)
            .map(|(a, b)| norm(&[a[0] - b[0], a[1] - b[1], a[2] - b[2]]))
            .fold(0.0f32, f32::max);
        let moved = exact.iter().filter(|v| norm(v) > 0.0).count();
        eprintln!(
            "{mode:?} interval {interval} warm {warm}: {moved} of {} particles changed, largest change {largest:.3e} m/s, worst \
             deviation {worst:.3e} ({:.2e} of it); controlled {fast_n} vs {exact_n}; energy {fast_e:.5e} vs {exact_e:.5e}",
            exact.len(),
            worst / largest
        );
        assert!(
            largest > 1e-3 && moved > exact.len() / 2 && moved < exact.len(),
            "the configuration must be partly controlled"
        );
        assert!(worst <= 1e-4 * largest + 1e-7, "worst deviation {worst} of {largest}");
        let mut set_worst = 0.0f32;
        for (a, b) in fast_sets.iter().flatten().zip(exact_sets.iter().flatten()) {
            for c in 0..4 {
                set_worst = set_worst.max((a[c] - b[c]).abs());
            }
        }
        assert!(set_worst <= 1e-4, "alpha / filtered velocity deviate by {set_worst}");
        assert!(fast_n.abs_diff(exact_n) * 1000 <= exact_n, "{fast_n} vs {exact_n}");
        assert!((fast_e - exact_e).abs() <= 1e-3 * exact_e, "{fast_e} vs {exact_e}");
    }
}
