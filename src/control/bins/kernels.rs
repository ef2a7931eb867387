//! The pair kernels over [`FluidBins`] runs (see [`super`]): a control
//! particle's gather (eq. 4 coverage, §3.3 filtered velocity) and scatter
//! (its share of the element sums of [`crate::control::forces::Sums`]),
//! each over one run at a time or over a listed set of aligned vectors,
//! with [`inv_sqrt`] for the attraction direction.

use super::{block_index, FluidBins, RunVisitor, SumPlanes, ALIGN, SLOT_PLANES, VOL};
use crate::control::raster::{each3, each4};
use pulp::Simd;

/// A control particle's gather state: its position and `h²` splatted, and
/// the lane sums `[Σ r t³, Σ r t³ v_x, Σ r t³ v_y, Σ r t³ v_z]`,
/// `t = max(h² − d², 0)`, `r = ρ₀/ρ_e` the fluid particle's volume over the
/// rest volume (eq. 4's `V_e`).
pub struct Gathering<S: Simd> {
    p: [S::f32s; 3],
    h2: S::f32s,
    zero: S::f32s,
    acc: [S::f32s; 4],
}

impl<S: Simd> Gathering<S> {
    #[inline(always)]
    pub fn new(simd: S, p: [f32; 3], h2: f32) -> Self {
        let zero = simd.splat_f32s(0.0);
        Self {
            p: each3(p, |c| simd.splat_f32s(c)),
            h2: simd.splat_f32s(h2),
            zero,
            acc: [zero; 4],
        }
    }

    /// Add the run of aligned vectors `first..=last` (as from [`FluidBins::for_each_run`]).
    #[inline(always)]
    pub fn run(&mut self, simd: S, bins: &FluidBins, first: usize, last: usize) {
        let all = bins.data.all();
        let mut k = first;
        loop {
            let _ = self.vector(simd, all, k);
            if k >= last {
                break;
            }
            k += S::F32_LANES;
        }
    }

    /// Add the vector of slots `k..k + lanes` of the slot planes `all`;
    /// returns its `t = max(h² − d², 0)`.
    #[inline(always)]
    fn vector(&mut self, simd: S, all: &[f32], k: usize) -> S::f32s {
        let lanes = S::F32_LANES;
        let load = |p: usize| {
            let i = block_index(SLOT_PLANES, p, k);
            S::as_simd_f32s(&all[i..i + lanes]).0[0]
        };
        let dx = simd.sub_f32s(load(0), self.p[0]);
        let dy = simd.sub_f32s(load(1), self.p[1]);
        let dz = simd.sub_f32s(load(2), self.p[2]);
        let d2 = simd.mul_add_f32s(dz, dz, simd.mul_add_f32s(dy, dy, simd.mul_f32s(dx, dx)));
        let t = simd.max_f32s(simd.sub_f32s(self.h2, d2), self.zero);
        let w = simd.mul_f32s(simd.mul_f32s(simd.mul_f32s(t, t), t), load(VOL));
        self.acc[0] = simd.add_f32s(self.acc[0], w);
        self.acc[1] = simd.mul_add_f32s(w, load(3), self.acc[1]);
        self.acc[2] = simd.mul_add_f32s(w, load(4), self.acc[2]);
        self.acc[3] = simd.mul_add_f32s(w, load(5), self.acc[3]);
        t
    }

    /// The sums so far.
    #[inline(always)]
    pub fn sums(&self, simd: S) -> [f32; 4] {
        each4(self.acc, |a| simd.reduce_sum_f32s(a))
    }
}

/// One control particle's fluid sums `[Σ r t³, Σ r t³ v_x, Σ r t³ v_y, Σ r t³ v_z]`
/// with `t = max(h² − d², 0)` and `r = ρ₀/ρ_e`, over the fluid within `reach ≥ h`.
#[inline(always)]
pub fn gather<S: Simd>(simd: S, bins: &FluidBins, p: [f32; 3], h2: f32, reach: f32) -> [f32; 4] {
    /// The gather per run (a struct, not a closure: see [`RunVisitor`]).
    struct Runs<'a, S: Simd>(S, &'a FluidBins, Gathering<S>);
    impl<S: Simd> RunVisitor for Runs<'_, S> {
        #[inline(always)]
        fn visit(&mut self, first: usize, last: usize) {
            self.2.run(self.0, self.1, first, last);
        }
    }
    let mut runs = Runs(simd, bins, Gathering::new(simd, p, h2));
    bins.for_each_run(p, reach, S::F32_LANES, &mut runs);
    runs.2.sums(simd)
}

/// What one control particle adds to the element sums.
#[derive(Clone, Copy, Debug)]
pub struct Emitter {
    pub p: [f32; 3],
    /// `V_c · influence_i` times the kernel's normalisation: the weight is `weight · t³`.
    pub weight: f32,
    pub v: [f32; 3],
    /// Filtered velocity ṽ_i.
    pub t: [f32; 3],
    /// α_i; the attraction sums are skipped when 0.
    pub alpha: f32,
}

/// Number of element-sum planes: χ, v (3), t (3), a (3).
pub const PLANES: usize = 10;

/// An [`Emitter`] splatted for the scatter kernel.
pub struct Emitting<S: Simd> {
    p: [S::f32s; 3],
    h2: S::f32s,
    zero: S::f32s,
    weight: S::f32s,
    v: [S::f32s; 3],
    t: [S::f32s; 3],
    alpha: S::f32s,
    attract: bool,
}

impl<S: Simd> Emitting<S> {
    /// `attract` adds the attraction direction sums `Σ w α_i (p_i − x)/|p_i − x|`
    /// (skipped when `α_i = 0`).
    #[inline(always)]
    pub fn new(simd: S, e: &Emitter, h2: f32, attract: bool) -> Self {
        Self {
            p: each3(e.p, |c| simd.splat_f32s(c)),
            h2: simd.splat_f32s(h2),
            zero: simd.splat_f32s(0.0),
            weight: simd.splat_f32s(e.weight),
            v: each3(e.v, |c| simd.splat_f32s(c)),
            t: each3(e.t, |c| simd.splat_f32s(c)),
            alpha: simd.splat_f32s(e.alpha),
            attract: attract && e.alpha > 0.0,
        }
    }

    /// Add this particle's share over the run of aligned vectors `first..=last`
    /// to the planes at `acc` (in slot order, see [`scatter`]).
    ///
    /// # Safety
    /// As for [`scatter`]; `first..=last` is a run of `bins` for `lanes = S::F32_LANES`.
    #[inline(always)]
    pub unsafe fn run(&self, simd: S, bins: &FluidBins, first: usize, last: usize, acc: &SumPlanes) {
        let all = bins.data.all();
        let mut off = first;
        loop {
            // SAFETY: passed on from the caller.
            unsafe { self.vector(simd, all, off, acc) };
            if off >= last {
                break;
            }
            off += S::F32_LANES;
        }
    }

    /// # Safety
    /// `off` is the offset of an aligned vector of a run of the bins whose slot planes are `all`.
    #[inline(always)]
    unsafe fn vector(&self, simd: S, all: &[f32], off: usize, acc: &SumPlanes) {
        let lanes = S::F32_LANES;
        let load = |p: usize| {
            let i = block_index(SLOT_PLANES, p, off);
            S::as_simd_f32s(&all[i..i + lanes]).0[0]
        };
        let rx = simd.sub_f32s(self.p[0], load(0));
        let ry = simd.sub_f32s(self.p[1], load(1));
        let rz = simd.sub_f32s(self.p[2], load(2));
        let d2 = simd.mul_add_f32s(rz, rz, simd.mul_add_f32s(ry, ry, simd.mul_f32s(rx, rx)));
        let q = simd.max_f32s(simd.sub_f32s(self.h2, d2), self.zero);
        let w = simd.mul_f32s(simd.mul_f32s(simd.mul_f32s(q, q), q), self.weight);
        // SAFETY: off is a multiple of `lanes` (which divides ALIGN) below
        // the row's end rounded up to ALIGN, so the vector lies inside one
        // block of the planes; the caller owns this row's slots.
        let block = acc.base.get().wrapping_add(block_index(acc.count, acc.first, off));
        let add = |c: usize, x: S::f32s| unsafe {
            let ptr = block.add(c * ALIGN).cast::<S::f32s>();
            ptr.write_unaligned(simd.add_f32s(ptr.read_unaligned(), x));
        };
        let fma = |c: usize, a: S::f32s, b: S::f32s| unsafe {
            let ptr = block.add(c * ALIGN).cast::<S::f32s>();
            ptr.write_unaligned(simd.mul_add_f32s(a, b, ptr.read_unaligned()));
        };
        add(0, w);
        for a in 0..3 {
            fma(1 + a, w, self.v[a]);
            fma(4 + a, w, self.t[a]);
        }
        if self.attract {
            // n̂ = (p − x)/|p − x|, zero at the particle itself
            let pos = simd.greater_than_f32s(d2, self.zero);
            let inv = simd.select_f32s(pos, simd.mul_f32s(self.alpha, inv_sqrt(simd, d2)), self.zero);
            let sw = simd.mul_f32s(w, inv);
            fma(7, sw, rx);
            fma(8, sw, ry);
            fma(9, sw, rz);
        }
    }
}

/// `G` control particles gathered together (register blocking): each
/// vector of the union of their lists ([`FluidBins::vectors_around`] of their
/// bounding box) is loaded once for all of them. A particle's lanes outside
/// `h` weigh exactly 0, so the union adds the same pairs as each particle's
/// own list; only the f32 summation order differs.
pub struct GroupGathering<S: Simd, const G: usize> {
    p: [[S::f32s; 3]; G],
    h2: S::f32s,
    zero: S::f32s,
    acc: [[S::f32s; 4]; G],
}

/// Per particle of a group, the kept vectors (indices into the kept list
/// of [`GroupGathering::vectors_keeping_weights`]) with a lane within `h`
/// of it, in order.
pub struct Live<const G: usize> {
    pub list: [[u16; LIVE_CAP]; G],
    pub len: [usize; G],
}

/// Capacity of a [`Live`] list.
pub const LIVE_CAP: usize = 1024;

impl<const G: usize> Live<G> {
    pub fn new() -> Self {
        Self {
            list: [[0; LIVE_CAP]; G],
            len: [0; G],
        }
    }
}

impl<const G: usize> Default for Live<G> {
    fn default() -> Self {
        Self::new()
    }
}

impl<S: Simd, const G: usize> GroupGathering<S, G> {
    #[inline(always)]
    pub fn new(simd: S, p: [[f32; 3]; G], h2: f32) -> Self {
        // loops rather than `array::map`, whose closures lose the SIMD target features
        let zero = simd.splat_f32s(0.0);
        let mut ps = [[zero; 3]; G];
        for g in 0..G {
            ps[g] = each3(p[g], |c| simd.splat_f32s(c));
        }
        Self {
            p: ps,
            h2: simd.splat_f32s(h2),
            zero,
            acc: [[zero; 4]; G],
        }
    }

    /// Add the aligned vectors at `offsets` and keep, in order at its front,
    /// those with a lane within `h` of one of the particles; the kept vector
    /// `j`'s weights `t³` (`t = max(h² − d², 0)`) of particle `g` go to
    /// `t3[j G + g]` (`t3` holds at least `G · offsets.len()`), so the
    /// scatter need not compute distances again, and `live` lists per
    /// particle the kept vectors with a lane within `h` of it. Returns the
    /// number kept.
    #[inline(always)]
    pub fn vectors_keeping_weights(
        &mut self,
        simd: S,
        bins: &FluidBins,
        offsets: &mut [u32],
        t3: &mut [S::f32s],
        live: &mut Live<G>,
    ) -> usize {
        let all = bins.data.all();
        let lanes = S::F32_LANES;
        assert!(t3.len() >= G * offsets.len() && offsets.len() <= LIVE_CAP);
        live.len = [0; G];
        let mut kept = 0usize;
        for j in 0..offsets.len() {
            let k = offsets[j];
            let load = |p: usize| {
                let i = block_index(SLOT_PLANES, p, k as usize);
                S::as_simd_f32s(&all[i..i + lanes]).0[0]
            };
            let x = [load(0), load(1), load(2)];
            let mut any = self.zero;
            let mut ts = [self.zero; G];
            for g in 0..G {
                let dx = simd.sub_f32s(x[0], self.p[g][0]);
                let dy = simd.sub_f32s(x[1], self.p[g][1]);
                let dz = simd.sub_f32s(x[2], self.p[g][2]);
                let d2 = simd.mul_add_f32s(dz, dz, simd.mul_add_f32s(dy, dy, simd.mul_f32s(dx, dx)));
                ts[g] = simd.max_f32s(simd.sub_f32s(self.h2, d2), self.zero);
                any = simd.max_f32s(any, ts[g]);
            }
            if simd.first_true_m32s(simd.greater_than_f32s(any, self.zero)) >= lanes {
                // no lane within `h` of any member: every weight is 0, nothing to add or keep
                continue;
            }
            let v = [load(3), load(4), load(5)];
            let vol = load(VOL);
            for g in 0..G {
                let t = ts[g];
                let w = simd.mul_f32s(simd.mul_f32s(t, t), t);
                // the gather weighs by the volume ratio, the scatter (below) by t³ alone
                let wv = simd.mul_f32s(w, vol);
                let acc = &mut self.acc[g];
                acc[0] = simd.add_f32s(acc[0], wv);
                for a in 0..3 {
                    acc[1 + a] = simd.mul_add_f32s(wv, v[a], acc[1 + a]);
                }
                // kept ≤ j: in place
                t3[kept * G + g] = w;
                let n = live.len[g];
                live.list[g][n] = kept as u16;
                live.len[g] = n + usize::from(simd.first_true_m32s(simd.greater_than_f32s(t, self.zero)) < lanes);
            }
            offsets[kept] = k;
            kept += 1;
        }
        kept
    }

    /// Each particle's sums `[Σ r t³, Σ r t³ v_x, Σ r t³ v_y, Σ r t³ v_z]` so far.
    #[inline(always)]
    pub fn sums(&self, simd: S) -> [[f32; 4]; G] {
        let mut out = [[0.0; 4]; G];
        for g in 0..G {
            out[g] = each4(self.acc[g], |a| simd.reduce_sum_f32s(a));
        }
        out
    }
}

/// `G` [`Emitter`]s scattered together over the vectors and weights kept by
/// [`GroupGathering::vectors_keeping_weights`]: the χ, velocity and
/// filtered-velocity sums of a vector are read and written once for all of
/// them; the attraction direction sums (which need the distance again),
/// per particle over the vectors with a lane within its `h` only.
pub struct GroupEmitting<S: Simd, const G: usize> {
    p: [[S::f32s; 3]; G],
    zero: S::f32s,
    weight: [S::f32s; G],
    v: [[S::f32s; 3]; G],
    t: [[S::f32s; 3]; G],
    alpha: [S::f32s; G],
    attract: [bool; G],
}

impl<S: Simd, const G: usize> GroupEmitting<S, G> {
    /// `attract` adds the attraction direction sums `Σ w α_i (p_i − x)/|p_i − x|`
    /// (skipped for a particle with `α_i = 0`).
    #[inline(always)]
    pub fn new(simd: S, e: &[Emitter; G], attract: bool) -> Self {
        // loops rather than `array::map` (see `GroupGathering::new`)
        let zero = simd.splat_f32s(0.0);
        let mut s = Self {
            p: [[zero; 3]; G],
            zero,
            weight: [zero; G],
            v: [[zero; 3]; G],
            t: [[zero; 3]; G],
            alpha: [zero; G],
            attract: [false; G],
        };
        for g in 0..G {
            s.p[g] = each3(e[g].p, |c| simd.splat_f32s(c));
            s.weight[g] = simd.splat_f32s(e[g].weight);
            s.v[g] = each3(e[g].v, |c| simd.splat_f32s(c));
            s.t[g] = each3(e[g].t, |c| simd.splat_f32s(c));
            s.alpha[g] = simd.splat_f32s(e[g].alpha);
            s.attract[g] = attract && e[g].alpha > 0.0;
        }
        s
    }

    /// Add the particles' shares over the kept vectors `offsets` with the
    /// gather's weights `t3` and lists `live` (see
    /// [`GroupGathering::vectors_keeping_weights`]) to the planes at `acc`.
    ///
    /// # Safety
    /// As for [`scatter`] for each particle; `offsets` are from
    /// [`FluidBins::vectors_around`] of `bins` for `lanes = S::F32_LANES`.
    #[inline(always)]
    pub unsafe fn vectors(
        &self,
        simd: S,
        bins: &FluidBins,
        offsets: &[u32],
        t3: &[S::f32s],
        live: &Live<G>,
        acc: &SumPlanes,
    ) {
        assert!(t3.len() >= G * offsets.len());
        // The vector at `off` lies inside one block of the planes (`off` is
        // a multiple of `lanes`, which divides ALIGN, below the row's end
        // rounded up to ALIGN), and the caller owns its slots.
        let planes = |off: usize| {
            let block = acc.base.get().wrapping_add(block_index(acc.count, acc.first, off));
            move |c: usize| block.wrapping_add(c * ALIGN).cast::<S::f32s>()
        };
        for (j, &off) in offsets.iter().enumerate() {
            let plane = planes(off as usize);
            let mut w = [self.zero; G];
            for g in 0..G {
                w[g] = simd.mul_f32s(t3[j * G + g], self.weight[g]);
            }
            // SAFETY (each read and write below): see above.
            let mut x = unsafe { plane(0).read_unaligned() };
            for wg in w {
                x = simd.add_f32s(x, wg);
            }
            unsafe { plane(0).write_unaligned(x) };
            for a in 0..3 {
                let (mut xv, mut xt) = unsafe { (plane(1 + a).read_unaligned(), plane(4 + a).read_unaligned()) };
                for g in 0..G {
                    xv = simd.mul_add_f32s(w[g], self.v[g][a], xv);
                    xt = simd.mul_add_f32s(w[g], self.t[g][a], xt);
                }
                unsafe {
                    plane(1 + a).write_unaligned(xv);
                    plane(4 + a).write_unaligned(xt);
                }
            }
        }
        let all = bins.data.all();
        let lanes = S::F32_LANES;
        for g in 0..G {
            if !self.attract[g] {
                continue;
            }
            for &j in &live.list[g][..live.len[g]] {
                let j = j as usize;
                let off = offsets[j] as usize;
                let load = |p: usize| {
                    let i = block_index(SLOT_PLANES, p, off);
                    S::as_simd_f32s(&all[i..i + lanes]).0[0]
                };
                let plane = planes(off);
                // n̂ = (p − x)/|p − x|, zero at the particle itself
                let r = [
                    simd.sub_f32s(self.p[g][0], load(0)),
                    simd.sub_f32s(self.p[g][1], load(1)),
                    simd.sub_f32s(self.p[g][2], load(2)),
                ];
                let d2 = simd.mul_add_f32s(r[2], r[2], simd.mul_add_f32s(r[1], r[1], simd.mul_f32s(r[0], r[0])));
                let pos = simd.greater_than_f32s(d2, self.zero);
                let inv = simd.select_f32s(pos, simd.mul_f32s(self.alpha[g], inv_sqrt(simd, d2)), self.zero);
                let sw = simd.mul_f32s(simd.mul_f32s(t3[j * G + g], self.weight[g]), inv);
                for a in 0..3 {
                    // SAFETY: as above.
                    unsafe { plane(7 + a).write_unaligned(simd.mul_add_f32s(sw, r[a], plane(7 + a).read_unaligned())) };
                }
            }
        }
    }
}

/// `1/√x` for finite `x > 0` to ~2e-7 relative: the integer estimate of the
/// bits' halved exponent, then three Newton steps `y ← y (3/2 − x y²/2)`
/// (the divide-and-square-root unit takes longer than the few multiplies).
/// `x` below 1e-30 is taken as 1e-30 (finite for 0 and subnormals; the
/// caller masks `x = 0`).
///
/// With 16 lanes (AVX-512, pulp's only 16-lane level) the estimate is the
/// hardware's 14-bit `vrsqrt14ps` and one Newton step brings it to f32
/// rounding.
#[inline(always)]
pub fn inv_sqrt<S: Simd>(simd: S, x: S::f32s) -> S::f32s {
    let x = simd.max_f32s(x, simd.splat_f32s(1e-30));
    #[cfg(target_arch = "x86_64")]
    if S::F32_LANES == 16 && core::mem::size_of::<S::f32s>() == 64 {
        use core::arch::x86_64::{__m512, _mm512_rsqrt14_ps};
        // SAFETY: pulp dispatches 16 f32 lanes only where AVX-512F runs, and
        // `S::f32s` is then 64 bytes of 16 f32 lanes, as `__m512` is.
        let y: S::f32s = unsafe {
            let e: __m512 = core::mem::transmute_copy(&x);
            core::mem::transmute_copy(&_mm512_rsqrt14_ps(e))
        };
        let t = simd.mul_f32s(simd.mul_f32s(x, simd.splat_f32s(0.5)), simd.mul_f32s(y, y));
        return simd.mul_f32s(y, simd.sub_f32s(simd.splat_f32s(1.5), t));
    }
    let bits = simd.transmute_u32s_f32s(x);
    let est = simd.sub_u32s(
        simd.splat_u32s(0x5f37_5a86),
        simd.wrapping_dyn_shr_u32s(bits, simd.splat_u32s(1)),
    );
    let mut y = simd.transmute_f32s_u32s(est);
    let half = simd.mul_f32s(x, simd.splat_f32s(0.5));
    let three_halves = simd.splat_f32s(1.5);
    for _ in 0..3 {
        let t = simd.mul_f32s(half, simd.mul_f32s(y, y));
        y = simd.mul_f32s(y, simd.sub_f32s(three_halves, t));
    }
    y
}

/// Add one control particle's share of the element sums to the planes
/// `acc` (of a [`super::Planes`] at least [`FluidBins::slots`] long, in slot
/// order). `attract` adds the attraction direction sums
/// `Σ w α_i (p_i − x)/|p_i − x|`.
///
/// # Safety
/// `acc` is live, and no other thread reads or writes the slots of the rows
/// of cells within `reach` of `e.p` meanwhile.
#[inline(always)]
pub unsafe fn scatter<S: Simd>(
    simd: S,
    bins: &FluidBins,
    e: &Emitter,
    h2: f32,
    reach: f32,
    attract: bool,
    acc: &SumPlanes,
) {
    /// The scatter per run (a struct, not a closure: see [`RunVisitor`]).
    struct Runs<'a, S: Simd>(S, &'a FluidBins, Emitting<S>, &'a SumPlanes);
    impl<S: Simd> RunVisitor for Runs<'_, S> {
        #[inline(always)]
        fn visit(&mut self, first: usize, last: usize) {
            // SAFETY: passed on from `scatter`'s caller.
            unsafe { self.2.run(self.0, self.1, first, last, self.3) }
        }
    }
    bins.for_each_run(
        e.p,
        reach,
        S::F32_LANES,
        &mut Runs(simd, bins, Emitting::new(simd, e, h2, attract), acc),
    );
}
