//! Tests of the collision kernels: SIMD against the scalar twin (full vectors
//! and every tail length), conservation, fixed point.

use super::*;

/// Small deterministic generator (no dependency for tests).
pub(crate) struct Lcg(u64);
impl Lcg {
    pub fn next_f32(&mut self) -> f32 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((self.0 >> 40) as f32) / (1u64 << 24) as f32
    }
}

/// Populations near equilibrium with random perturbations.
fn random_planes(n: usize, seed: u64) -> Vec<Vec<f32>> {
    let mut r = Lcg(seed);
    let mut planes = vec![vec![0.0f32; n]; Q];
    for c in 0..n {
        let u = [
            0.1 * (r.next_f32() - 0.5),
            0.1 * (r.next_f32() - 0.5),
            0.1 * (r.next_f32() - 0.5),
        ];
        let rho = 1.0 + 0.05 * (r.next_f32() - 0.5);
        let usq = u[0] * u[0] + u[1] * u[1] + u[2] * u[2];
        for i in 0..Q {
            let cu = C[i][0] as f32 * u[0] + C[i][1] as f32 * u[1] + C[i][2] as f32 * u[2];
            let feq = W[i] * rho * (1.0 + 3.0 * cu + 4.5 * cu * cu - 1.5 * usq);
            planes[i][c] = feq - W[i] + 0.002 * W[i] * (r.next_f32() - 0.5) * 10.0;
        }
    }
    planes
}

fn run(planes: &mut [Vec<f32>], simd: bool, odd: bool, force: Force<'_>, k: &KernelParams) {
    let mut it = planes.iter_mut();
    let mut f: [&mut [f32]; Q] = core::array::from_fn(|_| it.next().unwrap().as_mut_slice());
    match (simd, odd) {
        (true, true) => collide_run::<true>(&mut f, force, k),
        (true, false) => collide_run::<false>(&mut f, force, k),
        (false, true) => collide_run_scalar::<true>(&mut f, force, k),
        (false, false) => collide_run_scalar::<false>(&mut f, force, k),
    }
}

#[test]
fn simd_equals_scalar_on_random_input() {
    let n = 16 * 5 + 7; // full vectors plus a scalar tail
    let mut r = Lcg(7);
    let fx: Vec<f32> = (0..n).map(|_| 1e-3 * (r.next_f32() - 0.5)).collect();
    let fy: Vec<f32> = (0..n).map(|_| 1e-3 * (r.next_f32() - 0.5)).collect();
    let fz: Vec<f32> = (0..n).map(|_| 1e-3 * (r.next_f32() - 0.5)).collect();
    let forces = [
        Force::None,
        Force::Uniform([1e-4, -2e-4, 3e-4]),
        Force::Field([&fx, &fy, &fz]),
    ];
    let mut cases = 0;
    for base in [
        Collision::bgk(0.6),
        Collision::trt(0.53),
        Collision::bgk(0.9).with_les(0.1),
        Collision::trt(0.5005).with_les(0.17),
    ] {
        for scheme in [ForcingScheme::VelocityShift, ForcingScheme::Guo] {
            for force in forces {
                for odd in [false, true] {
                    let k = base.with_forcing(scheme).params();
                    let mut a = random_planes(n, 11);
                    let mut b = a.clone();
                    run(&mut a, true, odd, force, &k);
                    run(&mut b, false, odd, force, &k);
                    let mut worst = 0.0f32;
                    for i in 0..Q {
                        for c in 0..n {
                            worst = worst.max((a[i][c] - b[i][c]).abs());
                        }
                    }
                    // Float rounding of values of order 1e-2: a few ulps of 1.
                    assert!(
                        worst < 2e-6,
                        "{base:?} {scheme:?} {force:?} odd={odd}: max diff {worst}"
                    );
                    cases += 1;
                }
            }
        }
    }
    assert_eq!(cases, 48);
}

/// Every remainder length (masked tail of 1..15 cells for 16 lanes, 1..7
/// for 8) agrees with the scalar twin, and a cell's result does not depend
/// on where its run ends: the first `m` cells of a run collide bit for bit
/// as in the whole run, whether they fall in full vectors or the tail.
#[test]
fn tail_agrees_with_scalar_and_does_not_depend_on_run_length() {
    let n = 40;
    let mut r = Lcg(5);
    let field: Vec<Vec<f32>> = (0..3)
        .map(|_| (0..n).map(|_| 1e-3 * (r.next_f32() - 0.5)).collect())
        .collect();
    for coll in [
        Collision::bgk(0.51).with_les(0.1),
        Collision::trt(0.6).with_forcing(ForcingScheme::Guo),
    ] {
        let k = coll.params();
        for odd in [false, true] {
            let whole = {
                let mut p = random_planes(n, 9);
                run(&mut p, true, odd, Force::Field([&field[0], &field[1], &field[2]]), &k);
                p
            };
            for m in 1..=n {
                let force = Force::Field([&field[0][..m], &field[1][..m], &field[2][..m]]);
                let mut a: Vec<Vec<f32>> = random_planes(n, 9).into_iter().map(|p| p[..m].to_vec()).collect();
                let mut b = a.clone();
                run(&mut a, true, odd, force, &k);
                run(&mut b, false, odd, force, &k);
                for i in 0..Q {
                    for c in 0..m {
                        assert_eq!(
                            a[i][c].to_bits(),
                            whole[i][c].to_bits(),
                            "{coll:?} odd={odd} m={m} slot {i} cell {c}"
                        );
                        assert!(
                            (a[i][c] - b[i][c]).abs() < 2e-6,
                            "{coll:?} odd={odd} m={m}: simd vs scalar"
                        );
                    }
                }
            }
        }
    }
}

#[test]
fn collision_conserves_mass_and_gains_exactly_the_force() {
    let n = 33;
    let g = [2e-4f32, -1e-4, 5e-5];
    for coll in [
        Collision::bgk(0.7),
        Collision::trt(0.6),
        Collision::bgk(0.52).with_les(0.2),
    ] {
        for scheme in [ForcingScheme::VelocityShift, ForcingScheme::Guo] {
            let k = coll.with_forcing(scheme).params();
            let before = random_planes(n, 3);
            let mut after = before.clone();
            run(&mut after, true, false, Force::Uniform(g), &k);
            for c in 0..n {
                let m0: f64 = (0..Q).map(|i| before[i][c] as f64).sum();
                // even step: f*_i sits in slot opp(i)
                let m1: f64 = (0..Q).map(|i| after[OPP[i]][c] as f64).sum();
                assert!((m0 - m1).abs() < 1e-6, "mass {m0} -> {m1}");
                for a in 0..3 {
                    let j0: f64 = (0..Q).map(|i| C[i][a] as f64 * before[i][c] as f64).sum();
                    let j1: f64 = (0..Q).map(|i| C[i][a] as f64 * after[OPP[i]][c] as f64).sum();
                    // momentum gained per step equals F Δt (within f32 rounding)
                    assert!(
                        (j1 - j0 - g[a] as f64).abs() < 2e-6,
                        "{coll:?} {scheme:?}: dj={} F={}",
                        j1 - j0,
                        g[a]
                    );
                }
            }
        }
    }
}

#[test]
fn equilibrium_is_a_fixed_point() {
    let u = [0.05f32, -0.02, 0.03];
    let rho = 1.01f32;
    let n = 20;
    let usq = u[0] * u[0] + u[1] * u[1] + u[2] * u[2];
    let mut planes = vec![vec![0.0f32; n]; Q];
    for i in 0..Q {
        let cu = C[i][0] as f32 * u[0] + C[i][1] as f32 * u[1] + C[i][2] as f32 * u[2];
        let g = W[i] * (rho - 1.0) + W[i] * rho * (3.0 * cu + 4.5 * cu * cu - 1.5 * usq);
        planes[i].iter_mut().for_each(|x| *x = g);
    }
    let before = planes.clone();
    run(
        &mut planes,
        true,
        false,
        Force::None,
        &Collision::trt(0.8).with_les(0.1).params(),
    );
    for i in 0..Q {
        for c in 0..n {
            // even step: f*_i is stored in slot opp(i)
            assert!((planes[OPP[i]][c] - before[i][c]).abs() < 1e-7, "dir {i}");
        }
    }
}

/// The kernel that also writes the moments relaxes the populations bit for bit
/// as the plain one, and writes `ρ` and `(j + F/2)/ρ` of each cell before its
/// collision as the scalar definition gives them (to f32 rounding), for every
/// tail length and both parities.
#[test]
fn moments_kernel_relaxes_the_same_and_writes_the_moments() {
    struct Op<'a, 'b, const ODD: bool> {
        f: &'a mut [&'b mut [f32]; Q],
        force: Force<'a>,
        k: &'a KernelParams,
        m: &'a mut [&'b mut [f32]; 4],
    }
    impl<const ODD: bool> pulp::WithSimd for Op<'_, '_, ODD> {
        type Output = ();
        fn with_simd<S: Simd>(self, simd: S) {
            collide_run_simd_moments::<S, ODD, { force_kind::FIELD }>(simd, self.f, self.force, self.k, self.m);
        }
    }
    let k = Collision::bgk(0.7).params();
    for n in [1, 5, 16, 16 * 3 + 11] {
        let mut r = Lcg(n as u64);
        let fv: Vec<Vec<f32>> = (0..3)
            .map(|_| (0..n).map(|_| 1e-3 * (r.next_f32() - 0.5)).collect())
            .collect();
        let force = Force::Field([&fv[0], &fv[1], &fv[2]]);
        for odd in [false, true] {
            let before = random_planes(n, 3 + n as u64);
            let mut plain = before.clone();
            run(&mut plain, true, odd, force, &k);
            let mut with = before.clone();
            let mut moments = vec![vec![f32::NAN; n]; 4];
            {
                let mut it = with.iter_mut();
                let f: &mut [&mut [f32]; Q] = &mut core::array::from_fn(|_| it.next().unwrap().as_mut_slice());
                let mut it = moments.iter_mut();
                let m: &mut [&mut [f32]; 4] = &mut core::array::from_fn(|_| it.next().unwrap().as_mut_slice());
                match odd {
                    true => pulp::Arch::new().dispatch(Op::<true> { f, force, k: &k, m }),
                    false => pulp::Arch::new().dispatch(Op::<false> { f, force, k: &k, m }),
                }
            }
            assert!(plain == with, "n {n} odd {odd}: populations differ");
            for c in 0..n {
                let g: [f32; Q] =
                    core::array::from_fn(|i| before[if odd { super::super::d3q19::OPP[i] } else { i }][c]);
                let (rho, j) = super::super::d3q19::density_momentum(&g);
                let want = [rho, 0.0, 0.0, 0.0];
                assert!((moments[0][c] - want[0]).abs() <= 1e-6, "n {n} odd {odd} cell {c}: ρ");
                for a in 0..3 {
                    let u = (j[a] + 0.5 * fv[a][c]) / rho;
                    assert!(
                        (moments[1 + a][c] - u).abs() <= 1e-6,
                        "n {n} odd {odd} cell {c}: u[{a}] {} vs {u}",
                        moments[1 + a][c]
                    );
                }
            }
        }
    }
}
