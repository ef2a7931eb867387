//! The gather and scatter of one tile's control particles ([`super::SphControl`],
//! step 4 of the update), `G` at a time (register blocking): `G`
//! consecutive particles of the tile order (neighbours on the set's
//! lattice, the tile order being brick by brick) share one list of aligned
//! vectors, the union of their runs ([`FluidBins::vectors_around`] of their
//! bounding box). Each vector of it is loaded once for the `G` gathers
//! (eq. 4 coverage `α_i`, §3.3 filtered velocity `ṽ_i`), which also keep
//! the vectors with a lane within `h` of one of them and each particle's
//! weights `t³` there; the scatter then reads and writes each kept vector's
//! χ and velocity sums once for the `G` particles, from those weights, and
//! adds each particle's attraction direction (which needs the distance
//! again) over only the vectors with a lane within its own `h`. A particle's
//! lanes outside `h` weigh exactly 0, so the pairs are those of the
//! pairwise reference; only the f32 summation order differs.

use super::finish::alpha_and_filtered;
use crate::control::bins::{self, Emitter, FluidBins, GroupEmitting, GroupGathering, Live, SumPlanes, SyncPtr};
use crate::control::raster::each4;
use crate::control::set::ControlSet;
use pulp::Simd;

/// Control particles per group: three consecutive ones of the tile order
/// share ~66 vectors where one lists ~45 (`bench --case control_sph`); four
/// need more registers than AVX-512 has and list ~80.
pub(super) const GROUP: usize = 3;

/// Vector offsets listed per group; a group whose union does not fit goes
/// particle by particle, a particle whose list does not fit run by run.
const MAX_VECTORS: usize = 1024;

/// Gather and scatter of one tile's control particles, `G` at a time, in
/// one SIMD dispatch.
pub(super) struct GroupTileOp<'a, const G: usize> {
    pub(super) bins: &'a FluidBins,
    pub(super) set: &'a ControlSet,
    pub(super) ids: &'a [u32],
    pub(super) acc: SumPlanes,
    /// `[Σ V_e W, Σ V_e W v_e]` per control particle.
    pub(super) gathered: SyncPtr,
    /// The rest volume `V = m/ρ₀` times the kernel normalisation (the
    /// bins carry each particle's `V_e / V`).
    pub(super) scale: f32,
    pub(super) h2: f32,
    pub(super) reach: f32,
    pub(super) attract: bool,
}

impl<const G: usize> pulp::WithSimd for GroupTileOp<'_, G> {
    type Output = ();
    #[inline(always)]
    fn with_simd<S: Simd>(self, simd: S) {
        let mut offsets = [0u32; MAX_VECTORS];
        let mut t3 = [simd.splat_f32s(0.0); MAX_VECTORS];
        let (mut live, mut live1) = (Live::<G>::new(), Live::<1>::new());
        let mut groups = self.ids.chunks_exact(G);
        for ids in &mut groups {
            let ids: [u32; G] = ids.try_into().unwrap();
            if !self.group(simd, ids, &mut offsets, &mut t3, &mut live) {
                for i in ids {
                    self.single(simd, i, &mut offsets, &mut t3, &mut live1);
                }
            }
        }
        for &i in groups.remainder() {
            self.single(simd, i, &mut offsets, &mut t3, &mut live1);
        }
    }
}

impl<const G: usize> GroupTileOp<'_, G> {
    /// Gather and scatter the particles `ids` over their union of vectors;
    /// false (and nothing done) when it does not fit.
    #[inline(always)]
    fn group<S: Simd, const N: usize>(
        &self,
        simd: S,
        ids: [u32; N],
        offsets: &mut [u32; MAX_VECTORS],
        t3: &mut [S::f32s; MAX_VECTORS],
        live: &mut Live<N>,
    ) -> bool {
        let (set, bins) = (self.set, self.bins);
        let mut p = [[0.0f32; 3]; N];
        for g in 0..N {
            let i = ids[g] as usize;
            p[g] = [set.x[i], set.y[i], set.z[i]];
        }
        let (mut a, mut b) = (p[0], p[0]);
        for q in &p[1..] {
            for k in 0..3 {
                a[k] = a[k].min(q[k]);
                b[k] = b[k].max(q[k]);
            }
        }
        let Some(n) = bins
            .vectors_around(a, b, self.reach, S::F32_LANES, offsets)
            .filter(|&n| n * N <= MAX_VECTORS)
        else {
            return false;
        };
        let mut g = GroupGathering::<S, N>::new(simd, p, self.h2);
        let kept = g.vectors_keeping_weights(simd, bins, &mut offsets[..n], &mut t3[..], live);
        let sums = g.sums(simd);
        let weight = set.volume() * set.kernel().norm();
        let mut e = [Emitter {
            p: [0.0; 3],
            weight: 0.0,
            v: [0.0; 3],
            t: [0.0; 3],
            alpha: 0.0,
        }; N];
        for g in 0..N {
            let i = ids[g] as usize;
            let sums = each4(sums[g], |x| x * self.scale);
            // SAFETY: control particle i belongs to this tile only, so entry
            // i is written once; `gathered` holds 4 floats per particle.
            unsafe {
                for (c, x) in sums.into_iter().enumerate() {
                    *self.gathered.get().add(4 * i + c) = x;
                }
            }
            let (alpha, t) = alpha_and_filtered(set, i, &sums);
            e[g] = Emitter {
                p: p[g],
                weight: weight * set.influence[i],
                v: [set.vx[i], set.vy[i], set.vz[i]],
                t,
                alpha,
            };
        }
        let em = GroupEmitting::<S, N>::new(simd, &e, self.attract);
        // SAFETY: see `SphControl::tiles`: tiles of one colour run together
        // and reach disjoint rows of cells; the offsets are these particles'
        // vectors.
        unsafe { em.vectors(simd, bins, &offsets[..kept], &t3[..kept * N], live, &self.acc) };
        true
    }

    /// Particle `i` alone: through its list, or run by run when it does not fit.
    #[inline(always)]
    fn single<S: Simd>(
        &self,
        simd: S,
        i: u32,
        offsets: &mut [u32; MAX_VECTORS],
        t3: &mut [S::f32s; MAX_VECTORS],
        live1: &mut Live<1>,
    ) {
        if self.group(simd, [i], offsets, t3, live1) {
            return;
        }
        let (set, bins) = (self.set, self.bins);
        let i = i as usize;
        let p = [set.x[i], set.y[i], set.z[i]];
        let sums = bins::gather(simd, bins, p, self.h2, self.reach).map(|x| x * self.scale);
        // SAFETY: as in `group`.
        unsafe {
            for (c, x) in sums.into_iter().enumerate() {
                *self.gathered.get().add(4 * i + c) = x;
            }
        }
        let (alpha, t) = alpha_and_filtered(set, i, &sums);
        let e = Emitter {
            p,
            weight: set.volume() * set.kernel().norm() * set.influence[i],
            v: [set.vx[i], set.vy[i], set.vz[i]],
            t,
            alpha,
        };
        // SAFETY: as in `group`.
        unsafe { bins::scatter(simd, bins, &e, self.h2, self.reach, self.attract, &self.acc) };
    }
}
