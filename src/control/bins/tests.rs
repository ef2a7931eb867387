//! Tests of the fluid bins and the pair kernels: run and group passes against brute force,
//! `inv_sqrt` against `1/√x`.

use super::*;
use pulp::Simd;

use crate::test_rng::Rng;

/// [`inv_sqrt`] against `1/√x` on scalar and SIMD lanes, over the range
/// the scatter sees (squared distances from 1e-12 to padding's 1e36).
#[test]
fn inv_sqrt_agrees_on_scalar_and_simd_lanes() {
    struct R<'a>(&'a [f32]);
    impl pulp::WithSimd for R<'_> {
        type Output = Vec<f32>;
        #[inline(always)]
        fn with_simd<S: Simd>(self, simd: S) -> Vec<f32> {
            let lanes = S::F32_LANES;
            self.0
                .chunks_exact(lanes)
                .flat_map(|c| {
                    let y = inv_sqrt(simd, S::as_simd_f32s(c).0[0]);
                    bytemuck::cast_slice::<S::f32s, f32>(&[y]).to_vec()
                })
                .collect()
        }
    }
    let xs: Vec<f32> = (0..4800)
        .map(|i| 10f32.powf(-12.0 + 48.0 * i as f32 / 4800.0))
        .collect();
    let simd = pulp::Arch::new().dispatch(R(&xs));
    let scalar = pulp::WithSimd::with_simd(R(&xs), pulp::Scalar::new());
    assert_eq!(simd.len(), xs.len());
    for ((&x, &a), &b) in xs.iter().zip(&simd).zip(&scalar) {
        let want = 1.0 / (x as f64).sqrt();
        for (got, what) in [(a, "simd"), (b, "scalar")] {
            let rel = (got as f64 / want - 1.0).abs();
            assert!(rel < 1e-6, "{what}: 1/sqrt({x}) = {got}, want {want} ({rel:e})");
        }
    }
    for x in [0.0, 1e-40, 1e-31] {
        let y = inv_sqrt(pulp::Scalar::new(), x);
        assert!((y as f64 * 1e-15 - 1.0).abs() < 1e-6, "1/sqrt({x}) = {y}");
    }
}

/// One control particle `e` and fluid particle `i` (volume ratio `vol[i]`),
/// in f64: the gather's sums into `want`, the particle's share of the
/// element sums into `acc`.
#[allow(clippy::type_complexity)]
fn brute_force_pair(
    e: &Emitter,
    h2: f32,
    (pos, vel, vol): (&[Vec<f32>; 3], &[Vec<f32>; 3], &[f32]),
    i: usize,
    want: &mut [f64; 4],
    acc: &mut [f64; PLANES],
) {
    let p = e.p;
    let rr = [p[0] - pos[0][i], p[1] - pos[1][i], p[2] - pos[2][i]];
    let d2 = rr[0] * rr[0] + rr[1] * rr[1] + rr[2] * rr[2];
    if d2 >= h2 {
        return;
    }
    let w = ((h2 - d2) as f64).powi(3);
    // the gather weighs by the fluid particle's volume, the scatter does not
    let wv = w * vol[i] as f64;
    want[0] += wv;
    for a in 0..3 {
        want[1 + a] += wv * vel[a][i] as f64;
    }
    let w = w * e.weight as f64;
    acc[0] += w;
    for a in 0..3 {
        acc[1 + a] += w * e.v[a] as f64;
        acc[4 + a] += w * e.t[a] as f64;
        if d2 > 0.0 && e.alpha > 0.0 {
            acc[7 + a] += w * e.alpha as f64 * rr[a] as f64 / (d2 as f64).sqrt();
        }
    }
}

/// The binned box of [`random_bins`]: it cuts through the particles, so
/// those outside are left out.
const BOX: ([f32; 3], [f32; 3]) = ([0.1, 0.0, 0.05], [0.9, 1.0, 1.0]);

/// 3000 random fluid particles in the unit cube, binned within [`BOX`],
/// with densities from 0.3 to 1.5 ρ₀ (one in 50 without one: 0); returns
/// their volume ratios `ρ₀/ρ_e` (1 for those) too.
#[allow(clippy::type_complexity)]
fn random_bins(r: &mut Rng) -> ([Vec<f32>; 3], [Vec<f32>; 3], Vec<f32>, FluidBins) {
    let n = 3000;
    let rho0 = 1000.0;
    let pos: [Vec<f32>; 3] = std::array::from_fn(|_| (0..n).map(|_| r.f()).collect());
    let vel: [Vec<f32>; 3] = std::array::from_fn(|_| (0..n).map(|_| r.f() - 0.5).collect());
    let rho: Vec<f32> = (0..n)
        .map(|i| if i % 50 == 7 { 0.0 } else { rho0 * (0.3 + 1.2 * r.f()) })
        .collect();
    let vol: Vec<f32> = rho.iter().map(|&d| if d > 0.0 { rho0 / d } else { 1.0 }).collect();
    let mut bins = FluidBins::default();
    let (pv, vv) = ([&pos[0][..], &pos[1], &pos[2]], [&vel[0][..], &vel[1], &vel[2]]);
    assert!(bins.build(BOX.0, BOX.1, [0.05, 0.08, 0.08], pv, vv, (&rho, rho0), &Par::Seq));
    (pos, vel, vol, bins)
}

/// Groups of 1–4 nearby control particles through
/// [`FluidBins::vectors_around`], [`GroupGathering`] and [`GroupEmitting`]
/// against brute force, on the machine's SIMD level and on scalar lanes;
/// the box's vectors hold every point's, once each, in order.
#[test]
fn groups_visit_exactly_the_pairs_within_h() {
    let mut r = Rng(17);
    let (pos, vel, vol, bins) = random_bins(&mut r);
    let inside = |i: usize| (0..3).all(|a| pos[a][i] >= BOX.0[a] && pos[a][i] < BOX.1[a]);
    let slots = bins.slots();

    /// Gather then scatter one group; returns its sums and the kept count.
    struct Run<'a, const G: usize>(&'a FluidBins, [Emitter; G], f32, f32, SumPlanes);
    impl<const G: usize> pulp::WithSimd for Run<'_, G> {
        type Output = [[f32; 4]; G];
        #[inline(always)]
        fn with_simd<S: Simd>(self, simd: S) -> [[f32; 4]; G] {
            let Run(bins, e, h2, reach, acc) = self;
            let (mut a, mut b) = (e[0].p, e[0].p);
            for e in &e {
                for k in 0..3 {
                    a[k] = a[k].min(e.p[k]);
                    b[k] = b[k].max(e.p[k]);
                }
            }
            let mut out = [0u32; 4096];
            let n = bins.vectors_around(a, b, reach, S::F32_LANES, &mut out).expect("fits");
            // every point's vectors are among the box's, which increase
            assert!(out[..n].windows(2).all(|w| w[0] < w[1]));
            for e in &e {
                let mut own = [0u32; 4096];
                let m = bins.vectors(e.p, reach, S::F32_LANES, &mut own).expect("fits");
                assert!(own[..m].iter().all(|o| out[..n].binary_search(o).is_ok()));
            }
            let n = n.min(LIVE_CAP);
            let mut t3 = vec![simd.splat_f32s(0.0); G * n];
            let mut live = Live::<G>::new();
            let p = std::array::from_fn(|g| e[g].p);
            let mut g = GroupGathering::<S, G>::new(simd, p, h2);
            let kept = g.vectors_keeping_weights(simd, bins, &mut out[..n], &mut t3, &mut live);
            let em = GroupEmitting::<S, G>::new(simd, &e, true);
            // SAFETY: the planes hold PLANES + 2 planes of slots; one thread.
            unsafe { em.vectors(simd, bins, &out[..kept], &t3[..G * kept], &live, &acc) };
            g.sums(simd)
        }
    }

    #[allow(clippy::too_many_arguments)]
    fn case<const G: usize>(
        r: &mut Rng,
        bins: &FluidBins,
        pos: &[Vec<f32>; 3],
        vel: &[Vec<f32>; 3],
        vol: &[f32],
        inside: &dyn Fn(usize) -> bool,
        slots: usize,
        case: usize,
    ) {
        let n = pos[0].len();
        let h = 0.03 + 0.15 * r.f();
        let (h2, reach) = (h * h, h * (1.0 + 1e-5));
        let c = [r.f() * 1.2 - 0.1, r.f(), r.f() * 1.2 - 0.1];
        let e: [Emitter; G] = std::array::from_fn(|g| Emitter {
            // a lattice-like cluster about 0.4 h across
            p: std::array::from_fn(|a| c[a] + 0.4 * h * (r.f() - 0.5)),
            weight: 1.0 + g as f32,
            v: [0.3, -0.2, 0.1 * g as f32],
            t: [0.05, 0.4 - 0.1 * g as f32, -0.3],
            alpha: if (case + g) % 3 == 0 { 0.0 } else { r.f() },
        });
        let mut want = [[0.0f64; 4]; G];
        let mut want_acc = vec![[0.0f64; PLANES]; n];
        for (g, e) in e.iter().enumerate() {
            for i in (0..n).filter(|&i| inside(i)) {
                brute_force_pair(e, h2, (pos, vel, vol), i, &mut want[g], &mut want_acc[i]);
            }
        }
        let scale = h2.powi(3) as f64;
        for simd in [true, false] {
            let what = if simd { "simd" } else { "scalar" };
            let mut planes = Planes::default();
            planes.resize(PLANES + 2, slots);
            planes.all_mut().fill(0.0);
            let acc = SumPlanes::of(&mut planes, 2);
            let run = Run(bins, e, h2, reach, acc);
            let got = if simd {
                pulp::Arch::new().dispatch(run)
            } else {
                pulp::Arch::new().dispatch(|| pulp::WithSimd::with_simd(run, pulp::Scalar::new()))
            };
            for g in 0..G {
                for c in 0..4 {
                    assert!(
                        (got[g][c] as f64 - want[g][c]).abs() <= 1e-4 * scale * (1.0 + want[g][0] / scale),
                        "{what} G {G} case {case} particle {g} c {c}: {} vs {}",
                        got[g][c],
                        want[g][c]
                    );
                }
            }
            for s in 0..slots {
                let i = bins.idx[s];
                for c in 0..PLANES {
                    let want = if i == NONE { 0.0 } else { want_acc[i as usize][c] };
                    let got = planes.get(2 + c, s) as f64;
                    assert!(
                        (got - want).abs() <= 1e-5 * scale * 10.0,
                        "{what} scatter G {G} case {case} slot {s} c {c}: {got} vs {want}"
                    );
                }
            }
        }
    }
    for k in 0..15 {
        case::<1>(&mut r, &bins, &pos, &vel, &vol, &inside, slots, k);
        case::<2>(&mut r, &bins, &pos, &vel, &vol, &inside, slots, k);
        case::<3>(&mut r, &bins, &pos, &vel, &vol, &inside, slots, k);
        case::<4>(&mut r, &bins, &pos, &vel, &vol, &inside, slots, k);
    }
}

/// Gather and scatter against brute force over every fluid particle, on
/// the machine's SIMD level and on scalar lanes.
#[test]
fn runs_visit_exactly_the_pairs_within_h() {
    let mut r = Rng(11);
    let (pos, vel, vol, bins) = random_bins(&mut r);
    let n = pos[0].len();
    let inside = |i: usize| (0..3).all(|a| pos[a][i] >= BOX.0[a] && pos[a][i] < BOX.1[a]);
    assert_eq!(bins.binned(), (0..n).filter(|&i| inside(i)).count());
    let slots = bins.slots();
    for case in 0..60 {
        let h = 0.03 + 0.2 * r.f();
        let p = [r.f() * 1.2 - 0.1, r.f(), r.f() * 1.2 - 0.1];
        let h2 = h * h;
        let reach = h * (1.0 + 1e-5);
        let mut want = [0.0f64; 4];
        let e = Emitter {
            p,
            weight: 2.0,
            v: [0.3, -0.2, 0.1],
            t: [0.05, 0.4, -0.3],
            alpha: if case % 3 == 0 { 0.0 } else { r.f() },
        };
        let mut want_acc = vec![[0.0f64; PLANES]; n];
        for i in (0..n).filter(|&i| inside(i)) {
            brute_force_pair(&e, h2, (&pos, &vel, &vol), i, &mut want, &mut want_acc[i]);
        }
        let scale = h2.powi(3) as f64;
        let check = |got: &[f32; 4], what: &str| {
            for c in 0..4 {
                assert!(
                    (got[c] as f64 - want[c]).abs() <= 1e-4 * scale * (1.0 + want[0] / scale),
                    "{what} case {case} c {c}: {} vs {}",
                    got[c],
                    want[c]
                );
            }
        };
        check(
            &pulp::Arch::new().dispatch(|| gather(pulp::Scalar::new(), &bins, p, h2, reach)),
            "scalar",
        );
        struct G<'a>(&'a FluidBins, [f32; 3], f32, f32);
        impl pulp::WithSimd for G<'_> {
            type Output = [f32; 4];
            #[inline(always)]
            fn with_simd<S: Simd>(self, simd: S) -> [f32; 4] {
                gather(simd, self.0, self.1, self.2, self.3)
            }
        }
        check(&pulp::Arch::new().dispatch(G(&bins, p, h2, reach)), "simd");
        // the same through the listed vectors (refused when they do not fit) and the
        // one-member group a lone tile particle takes
        struct L<'a>(&'a FluidBins, [f32; 3], f32, f32);
        impl pulp::WithSimd for L<'_> {
            type Output = [f32; 4];
            #[inline(always)]
            fn with_simd<S: Simd>(self, simd: S) -> [f32; 4] {
                let mut out = [0u32; 4096];
                let lanes = S::F32_LANES;
                let n = self.0.vectors(self.1, self.3, lanes, &mut out).expect("fits");
                if n > 0 {
                    assert_eq!(self.0.vectors(self.1, self.3, lanes, &mut out[..n - 1]), None);
                }
                assert_eq!(self.0.vectors(self.1, self.3, lanes, &mut out[..n + 4]), Some(n));
                let mut g = GroupGathering::<S, 1>::new(simd, [self.1], self.2);
                let mut t3 = vec![simd.splat_f32s(0.0); n];
                g.vectors_keeping_weights(simd, self.0, &mut out[..n], &mut t3, &mut Live::new());
                g.sums(simd)[0]
            }
        }
        check(&pulp::Arch::new().dispatch(L(&bins, p, h2, reach)), "listed");
        let scalar =
            pulp::Arch::new().dispatch(|| pulp::WithSimd::with_simd(L(&bins, p, h2, reach), pulp::Scalar::new()));
        check(&scalar, "listed scalar");
        let mut planes = Planes::default();
        planes.resize(2 * PLANES + 2, slots);
        planes.all_mut().fill(0.0);
        let ptrs = SumPlanes::of(&mut planes, 2);
        struct Sc<'a>(&'a FluidBins, Emitter, f32, f32, SumPlanes);
        impl pulp::WithSimd for Sc<'_> {
            type Output = ();
            #[inline(always)]
            fn with_simd<S: Simd>(self, simd: S) {
                // SAFETY: the planes hold PLANES × slots values; one thread.
                unsafe { scatter(simd, self.0, &self.1, self.2, self.3, true, &self.4) }
            }
        }
        pulp::Arch::new().dispatch(Sc(&bins, e, h2, reach, ptrs));
        // planes 2.. by runs, planes 2 + PLANES.. through the listed vectors
        let listed = SumPlanes::of(&mut planes, 2 + PLANES);
        struct Sl<'a>(&'a FluidBins, Emitter, f32, f32, SumPlanes);
        impl pulp::WithSimd for Sl<'_> {
            type Output = ();
            #[inline(always)]
            fn with_simd<S: Simd>(self, simd: S) {
                let mut out = [0u32; 4096];
                let n = self.0.vectors(self.1.p, self.3, S::F32_LANES, &mut out).expect("fits");
                let (mut t3, mut live) = (vec![simd.splat_f32s(0.0); n], Live::new());
                let mut g = GroupGathering::<S, 1>::new(simd, [self.1.p], self.2);
                let kept = g.vectors_keeping_weights(simd, self.0, &mut out[..n], &mut t3, &mut live);
                let em = GroupEmitting::<S, 1>::new(simd, &[self.1], true);
                // SAFETY: the planes hold 2 PLANES + 2 planes of slots; one thread.
                unsafe { em.vectors(simd, self.0, &out[..kept], &t3[..kept], &live, &self.4) }
            }
        }
        pulp::Arch::new().dispatch(Sl(&bins, e, h2, reach, listed));
        for s in 0..slots {
            let i = bins.idx[s];
            for c in 0..PLANES {
                let want = if i == NONE { 0.0 } else { want_acc[i as usize][c] };
                for (first, what) in [(2, "scatter"), (2 + PLANES, "listed scatter")] {
                    let got = planes.get(first + c, s) as f64;
                    assert!(
                        (got - want).abs() <= 1e-5 * scale * e.weight as f64,
                        "{what} case {case} slot {s} c {c}: {got} vs {want}"
                    );
                }
            }
        }
    }
}

/// The branch-free cell numbers of a build equal the one-point-at-a-time
/// [`FluidBins::cell_index`], inside, outside, on the box's faces and for NaN.
#[test]
fn cell_indices_agree_with_cell_index() {
    let mut rng = Rng(17);
    let n = 3000;
    let mut pos: [Vec<f32>; 3] = Default::default();
    for i in 0..n {
        for (a, p) in pos.iter_mut().enumerate() {
            let v = match i % 50 {
                0 => f32::NAN,
                1 => [0.0, -0.5, 1.0][a],
                2 => [2.0, 1.5, 3.0][a],
                3 => f32::INFINITY,
                _ => [0.0, -0.5, 1.0][a] - 0.1 + 2.2 * rng.f(),
            };
            p.push(v);
        }
    }
    let vel: [Vec<f32>; 3] = [vec![0.0; n], vec![0.0; n], vec![0.0; n]];
    let rho = vec![1000.0; n];
    let mut b = FluidBins::default();
    let pos_ref = [&pos[0][..], &pos[1][..], &pos[2][..]];
    let vel_ref = [&vel[0][..], &vel[1][..], &vel[2][..]];
    assert!(b.build(
        [0.0, -0.5, 1.0],
        [2.0, 1.5, 3.0],
        [0.1, 0.3, 0.3],
        pos_ref,
        vel_ref,
        (&rho, 1000.0),
        &Par::Seq
    ));
    let mut got = vec![0u32; n];
    b.cell_indices(pos_ref, &mut got);
    let mut inside = 0;
    for i in 0..n {
        let want = b.cell_index([pos[0][i], pos[1][i], pos[2][i]]);
        assert_eq!(got[i], want, "point {i}: {:?}", [pos[0][i], pos[1][i], pos[2][i]]);
        inside += usize::from(want != NONE);
    }
    assert!(inside > n / 3 && inside < n, "{inside} of {n} inside");
}
