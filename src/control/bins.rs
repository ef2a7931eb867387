//! Fluid particles binned for the SPH control passes ([`super::sph`]).
//!
//! Each update counting-sorts the fluid particles inside the control sets'
//! reach into rows of cells along x (cells `c_x × c_yz × c_yz`, `c_x` the
//! fluid spacing) and copies their positions, velocities and SPH volumes
//! (as `ρ₀/ρ_e`, [`volume_ratio`]) in that order ("slots", 64-byte aligned planes interleaved in blocks, [`Planes`]). Every row starts on a
//! multiple of [`ALIGN`] slots; the gap after its last particle is padding
//! far away. The fluid within `h` of a control particle is then one
//! contiguous run per row of cells its kernel ball reaches: the row's cells
//! from `x_p − c` to `x_p + c`, `c` the ball's half chord at the row's
//! nearest point.
//!
//! The kernels take a run as the aligned SIMD vectors it touches. The lanes
//! outside the run hold particles of the same row beyond the chord (so
//! farther than `h`), or padding: their kernel weight `max(h² − d², 0)³` is exactly 0, so no lane
//! masks are needed, and a scatter that adds those zeros touches only slots
//! of the same row. Aligned vectors also mean that consecutive control
//! particles update the same vectors, never overlapping halves of them.
//!
//! * [`gather`] — one control particle's fluid sums (eq. 4 coverage, §3.3
//!   filtered velocity): `Σ r_e (h² − d²)³` and `Σ r_e (h² − d²)³ v_e` over
//!   `d < h`, `r_e = ρ₀/ρ_e` the particle's volume over the rest volume;
//! * [`scatter`] — one control particle's share of the element sums of
//!   [`super::forces::Sums`] added into per-slot planes.
//!
//! The control pass lists the runs of a few nearby control particles as one
//! array of vector offsets, those of their bounding box
//! ([`FluidBins::vectors_around`]; one particle's: [`FluidBins::vectors`]),
//! so each pass is one loop with one exit rather than one short loop per
//! run. [`GroupGathering::vectors_keeping_weights`] loads each vector once
//! for all of them and keeps the vectors with a lane within `h` of one of
//! them, with each particle's `t³` there, for [`GroupEmitting::vectors`]
//! (the other vectors would add exact zeros: the scatter's weight is the
//! gather's `t³` times a constant). [`Gathering`] and [`Emitting`] are the
//! one-particle forms, run by run, for lists that do not fit.
//!
//! Both visit exactly the pairs with `d² < h²` (to f32 rounding of `d²` at
//! the border, where the weight is ~0), the same pairs as the pairwise
//! reference; a test checks them against brute force on scalar and SIMD
//! lanes.

// Negated comparisons (`!(f >= 0.0)`) reject NaN on purpose.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

use crate::mem::{round_to_line, AlignedBuf, LINE_F32};
use crate::par::Par;

/// Rows start on multiples of this many slots (one cache line of `f32`, the
/// widest SIMD vector), and runs are taken as the aligned vectors they touch.
pub const ALIGN: usize = LINE_F32;
/// Coordinate of padding slots (its squared distance stays finite).
const FAR: f32 = 1e18;
/// Slot index of padding.
pub const NONE: u32 = u32::MAX;

/// A raw pointer that may cross threads; users uphold disjointness (see the
/// `SAFETY` notes at each use).
#[derive(Clone, Copy)]
pub struct SyncPtr(pub *mut f32);
// SAFETY: only used for writes to disjoint slots from parallel work items.
unsafe impl Send for SyncPtr {}
unsafe impl Sync for SyncPtr {}
impl SyncPtr {
    /// The pointer (a method, so closures capture the whole `SyncPtr`).
    #[inline(always)]
    pub fn get(self) -> *mut f32 {
        self.0
    }
}

/// `count` planes of `len` slots (rounded up to [`ALIGN`]) interleaved in
/// blocks of [`ALIGN`] slots: slot `i` of plane `k` is at
/// `(i / ALIGN) · ALIGN · count + k · ALIGN + i % ALIGN`. A SIMD vector of
/// one plane is contiguous, and the vectors of all planes at one slot
/// share a few cache lines and one page (so a kernel touching all planes
/// along a run stays within a few pages). Grows (reallocates) only when
/// asked for more than it holds.
#[derive(Default)]
pub struct Planes {
    buf: Option<AlignedBuf>,
    count: usize,
    len: usize,
}

impl Planes {
    /// Resize to `count` planes of at least `len` slots: the contents are kept
    /// while the buffer holds them, and zero when it grows.
    pub fn resize(&mut self, count: usize, len: usize) {
        let len = round_to_line(len);
        let need = count * len;
        let have = self.buf.as_ref().map_or(0, AlignedBuf::len);
        if need > have {
            self.buf = Some(AlignedBuf::zeroed(need + need / 4));
        }
        (self.count, self.len) = (count, len);
    }

    /// Planes.
    pub fn count(&self) -> usize {
        self.count
    }

    /// Slots per plane (a multiple of [`ALIGN`]).
    pub fn len(&self) -> usize {
        self.len
    }

    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    pub fn bytes(&self) -> usize {
        self.buf.as_ref().map_or(0, AlignedBuf::bytes)
    }

    /// Position of slot `i` of plane `k` in [`Planes::all`].
    #[inline(always)]
    pub fn index(&self, k: usize, i: usize) -> usize {
        block_index(self.count, k, i)
    }

    /// Everything, in block order.
    #[inline(always)]
    pub fn all(&self) -> &[f32] {
        match &self.buf {
            Some(b) => &b.as_slice()[..self.count * self.len],
            None => &[],
        }
    }

    pub fn all_mut(&mut self) -> &mut [f32] {
        let n = self.count * self.len;
        match &mut self.buf {
            Some(b) => &mut b.as_mut_slice()[..n],
            None => &mut [],
        }
    }

    /// Slot `i` of plane `k`.
    #[inline(always)]
    pub fn get(&self, k: usize, i: usize) -> f32 {
        self.all()[self.index(k, i)]
    }
}

/// Position of slot `i` of plane `k` among `count` blocked planes (see [`Planes`]).
#[inline(always)]
pub fn block_index(count: usize, k: usize, i: usize) -> usize {
    (i / ALIGN) * ALIGN * count + k * ALIGN + i % ALIGN
}

/// Element-sum planes of one set inside a [`Planes`]: planes
/// `first..first + PLANES` of `count`, from `base`.
#[derive(Clone, Copy)]
pub struct SumPlanes {
    pub base: SyncPtr,
    pub count: usize,
    pub first: usize,
}

impl SumPlanes {
    /// The set's planes in `planes`, starting at plane `first`.
    pub fn of(planes: &mut Planes, first: usize) -> Self {
        assert!(
            first + PLANES <= planes.count(),
            "planes {first}.. of {}",
            planes.count()
        );
        Self {
            base: SyncPtr(planes.all_mut().as_mut_ptr()),
            count: planes.count(),
            first,
        }
    }
}

/// Slot planes: x, y, z, vx, vy, vz, and the volume ratio `V_e / V`
/// ([`volume_ratio`]).
pub const X: usize = 0;
pub const VX: usize = 3;
pub const VOL: usize = 6;
/// Planes per slot.
pub const SLOT_PLANES: usize = 7;

/// A fluid particle's SPH volume `V_e = m/ρ_e` relative to the rest volume
/// `V = m/ρ₀`: `ρ₀/ρ_e` for its summed density `ρ_e`, 1 when it has none
/// (`ρ_e` not positive or not finite: added since the last density pass).
#[inline(always)]
pub fn volume_ratio(rho: f32, rho0: f32) -> f32 {
    if rho > 0.0 && rho.is_finite() {
        rho0 / rho
    } else {
        1.0
    }
}

/// Fluid particles in padded rows of cells (see the module docs).
#[derive(Default)]
pub struct FluidBins {
    lo: [f32; 3],
    cell: [f32; 3],
    inv: [f32; 3],
    /// Cells along x (without the pad cell), rows along y and z.
    dims: [usize; 3],
    /// Slot offset of cell `x` of row `(y, z)` at `(z · ny + y) · (nx + 1) + x`;
    /// entry `nx` of a row is its padding (up to the next multiple of [`ALIGN`]).
    start: Vec<u32>,
    cell_of: Vec<u32>,
    rank: Vec<u32>,
    /// Positions, velocities and volume ratios per slot ([`X`] + axis,
    /// [`VX`] + axis, [`VOL`]).
    pub data: Planes,
    /// Particle index of each slot ([`NONE`] for padding).
    pub idx: Vec<u32>,
    binned: usize,
}

impl FluidBins {
    /// Slots (binned particles plus padding).
    pub fn slots(&self) -> usize {
        self.idx.len()
    }

    /// Particles binned at the last build.
    pub fn binned(&self) -> usize {
        self.binned
    }

    /// Cells per axis at the last build (x without padding).
    pub fn dims(&self) -> [usize; 3] {
        self.dims
    }

    pub fn bytes(&self) -> usize {
        4 * (self.start.capacity() + self.cell_of.capacity() + self.rank.capacity() + self.idx.capacity())
            + self.data.bytes()
    }

    /// Bin the particles at `pos` (velocities `vel`, summed densities `rho`,
    /// stored as [`volume_ratio`]`(ρ_e, rho0)`) inside `[lo, hi)` with
    /// cell edges `cell`; the cells grow when the box would hold more than
    /// `4 n + 2¹⁶` of them. Particles outside the box (or not finite) are
    /// left out. Returns false (and bins nothing) for an empty or
    /// non-finite box.
    #[allow(clippy::too_many_arguments)]
    pub fn build(
        &mut self,
        lo: [f32; 3],
        hi: [f32; 3],
        cell: [f32; 3],
        pos: [&[f32]; 3],
        vel: [&[f32]; 3],
        (rho, rho0): (&[f32], f32),
        par: &Par,
    ) -> bool {
        let n = pos[0].len();
        self.binned = 0;
        self.idx.clear();
        let ok = (0..3).all(|a| lo[a].is_finite() && hi[a].is_finite() && hi[a] > lo[a] && cell[a] > 0.0);
        if !ok || n >= (NONE as usize) / 2 {
            self.dims = [0; 3];
            return false;
        }
        let count =
            |c: [f32; 3]| -> [f64; 3] { std::array::from_fn(|a| ((hi[a] - lo[a]) / c[a]).ceil().max(1.0) as f64) };
        let mut cell = cell;
        let cap = 4.0 * n as f64 + 65536.0;
        let d = count(cell);
        let total = d[0] * d[1] * d[2];
        if total > cap {
            let f = (total / cap).cbrt() as f32 * 1.01;
            cell = cell.map(|c| c * f);
        }
        let d = count(cell);
        self.dims = d.map(|v| v as usize);
        self.lo = lo;
        self.cell = cell;
        self.inv = cell.map(|c| 1.0 / c);
        let [nx, ny, nz] = self.dims;
        let rows = ny * nz;
        let cells = rows * (nx + 1);
        self.cell_of.resize(n, 0);
        self.rank.resize(n, 0);
        let chunk = n.div_ceil(4 * par.thread_count()).max(4096);
        {
            let out = SyncPtr(self.cell_of.as_mut_ptr().cast());
            let this = &*self;
            par.for_each(n.div_ceil(chunk), |c| {
                let r = c * chunk..((c + 1) * chunk).min(n);
                // SAFETY: each index i is written by exactly one chunk; no
                // one reads `cell_of` until `for_each` returns.
                let out = unsafe { std::slice::from_raw_parts_mut(out.get().cast::<u32>().add(r.start), r.len()) };
                this.cell_indices([&pos[0][r.clone()], &pos[1][r.clone()], &pos[2][r]], out);
            });
        }
        self.start.clear();
        self.start.resize(cells + 1, 0);
        let starts = &mut self.start;
        let mut binned = 0usize;
        for (r, &l) in self.rank.iter_mut().zip(&self.cell_of) {
            if l != NONE {
                let s = &mut starts[l as usize];
                *r = *s;
                *s += 1;
                binned += 1;
            }
        }
        // counts to offsets, each row padded to a multiple of ALIGN
        let mut acc = 0usize;
        for row in 0..rows {
            let cells = &mut starts[row * (nx + 1)..(row + 1) * (nx + 1)];
            let first = acc;
            for c in cells[..nx].iter_mut() {
                let k = *c as usize;
                *c = acc as u32;
                acc += k;
            }
            cells[nx] = acc as u32;
            acc = first + round_to_line(acc - first);
        }
        starts[cells] = acc as u32;
        self.binned = binned;
        let slots = acc;
        self.data.resize(SLOT_PLANES, slots);
        self.idx.resize(slots, NONE);
        {
            let (cell_of, rank, starts) = (&self.cell_of, &self.rank, &self.start);
            let dst = SyncPtr(self.data.all_mut().as_mut_ptr());
            let idx = SyncPtr(self.idx.as_mut_ptr().cast());
            par.for_each(n.div_ceil(chunk), |c| {
                for i in c * chunk..((c + 1) * chunk).min(n) {
                    let l = cell_of[i];
                    if l == NONE {
                        continue;
                    }
                    let k = (starts[l as usize] + rank[i]) as usize;
                    let src = [
                        pos[0][i],
                        pos[1][i],
                        pos[2][i],
                        vel[0][i],
                        vel[1][i],
                        vel[2][i],
                        volume_ratio(rho[i], rho0),
                    ];
                    // SAFETY: (cell, rank) pairs are distinct, so each slot k is
                    // written once; the slot arrays are not read until
                    // `for_each` returns.
                    unsafe {
                        for (p, v) in src.into_iter().enumerate() {
                            *dst.get().add(block_index(SLOT_PLANES, p, k)) = v;
                        }
                        *idx.get().cast::<u32>().add(k) = i as u32;
                    }
                }
            });
        }
        // padding, and the planes' tails past the last slot
        let len = self.data.len();
        let data = self.data.all_mut();
        let mut fill = |s: usize, e: usize| {
            for k in s..e {
                for p in 0..SLOT_PLANES {
                    data[block_index(SLOT_PLANES, p, k)] = if p < VX { FAR } else { 0.0 };
                }
            }
        };
        for row in 0..rows {
            let (s, e) = (
                self.start[row * (nx + 1) + nx] as usize,
                self.start[(row + 1) * (nx + 1)] as usize,
            );
            fill(s, e);
            self.idx[s..e].fill(NONE);
        }
        fill(slots, len);
        true
    }

    /// The cell number of each point (`cell_index`, kept as the unit test's
    /// twin, one point at a time), without branches (the loop
    /// vectorises; one point at a time it was 1 ms of a 4 ms bin at 2
    /// threads on 262k particles, `bench --case control_sph`).
    fn cell_indices(&self, pos: [&[f32]; 3], out: &mut [u32]) {
        let dims = self.dims.map(|d| d as f32);
        let top = self.dims.map(|d| (d - 1) as f32);
        let (lo, inv) = (self.lo, self.inv);
        let (row, plane) = ((self.dims[0] + 1) as i32, ((self.dims[0] + 1) * self.dims[1]) as i32);
        let n = out.len();
        let (x, y, z) = (&pos[0][..n], &pos[1][..n], &pos[2][..n]);
        for i in 0..n {
            let f = [
                (x[i] - lo[0]) * inv[0],
                (y[i] - lo[1]) * inv[1],
                (z[i] - lo[2]) * inv[2],
            ];
            // `f >= 0 && f < dims` is false for NaN too; `max` takes 0 for NaN.
            let inside = (0..3).all(|a| f[a] >= 0.0 && f[a] < dims[a]);
            // SAFETY: the clamped value lies in `[0, dims − 1]`, finite and within i32.
            let c = [0, 1, 2].map(|a| unsafe { f[a].max(0.0).min(top[a]).to_int_unchecked::<i32>() });
            let l = (c[2] * plane + c[1] * row + c[0]) as u32;
            out[i] = if inside { l } else { NONE };
        }
    }

    /// Cell number of a point, [`NONE`] outside the box.
    #[cfg(test)]
    #[inline(always)]
    fn cell_index(&self, p: [f32; 3]) -> u32 {
        let mut c = [0usize; 3];
        for a in 0..3 {
            let f = (p[a] - self.lo[a]) * self.inv[a];
            // `!(f >= 0)` also rejects NaN.
            if !(f >= 0.0) || f >= self.dims[a] as f32 {
                return NONE;
            }
            c[a] = (f as usize).min(self.dims[a] - 1);
        }
        ((c[2] * self.dims[1] + c[1]) * (self.dims[0] + 1) + c[0]) as u32
    }

    /// Call `f.visit(first, last)` for the run of each row of cells that may hold
    /// particles within `r` of `p` (see the module docs): the slots of the
    /// row's cells within the ball's chord, as the first and last
    /// multiple of `lanes` (a power of two ≤ [`ALIGN`]) of the vectors they
    /// touch; rows whose nearest point is farther than `r` are skipped.
    #[inline(always)]
    pub fn for_each_run(&self, p: [f32; 3], r: f32, lanes: usize, f: &mut impl RunVisitor) {
        self.for_each_run_around(p, p, r, lanes, f);
    }

    /// [`FluidBins::for_each_run`] for every point of the box `[a, b]` at
    /// once: per row of cells within `r` of the box, one run from the
    /// chord's start at `a_x` to its end at `b_x` (the chord taken at the
    /// row's point nearest to the box). It holds the run of each point of
    /// the box (f32 rounding is monotone, so a point's chord is never wider
    /// than the box's), and with `a = b = p` it is `p`'s.
    #[inline(always)]
    pub fn for_each_run_around(&self, a: [f32; 3], b: [f32; 3], r: f32, lanes: usize, f: &mut impl RunVisitor) {
        let [nx, ny, nz] = self.dims;
        if nx == 0 || !(r > 0.0) {
            return;
        }
        let range = |k: usize, n: usize| -> Option<(usize, usize)> {
            let l = ((a[k] - r - self.lo[k]) * self.inv[k]).floor();
            let h = ((b[k] + r - self.lo[k]) * self.inv[k]).floor();
            // also false for NaN
            if !(l <= h && h >= 0.0 && l < n as f32) {
                return None;
            }
            Some((l.max(0.0) as usize, h.min((n - 1) as f32) as usize))
        };
        let (Some((x0, x1)), Some((y0, y1)), Some((z0, z1))) = (range(0, nx), range(1, ny), range(2, nz)) else {
            return;
        };
        let r2 = r * r;
        let [_, ly, lz] = self.lo;
        let [_, cy, cz] = self.cell;
        let stride = nx + 1;
        let mask = !(lanes - 1);
        for iz in z0..=z1 {
            let zl = lz + iz as f32 * cz;
            let dz = (zl - b[2]).max(a[2] - (zl + cz)).max(0.0);
            let rz = r2 - dz * dz;
            let row = iz * ny;
            for iy in y0..=y1 {
                let yl = ly + iy as f32 * cy;
                let dy = (yl - b[1]).max(a[1] - (yl + cy)).max(0.0);
                let rem = rz - dy * dy;
                if rem < 0.0 {
                    continue;
                }
                // the ball's chord at the row's nearest point
                let hx = rem.sqrt();
                let ca = ((a[0] - hx - self.lo[0]) * self.inv[0]).floor().max(x0 as f32) as usize;
                let cb = ((b[0] + hx - self.lo[0]) * self.inv[0]).floor().min(x1 as f32) as usize;
                if ca > cb {
                    continue;
                }
                let base = (row + iy) * stride;
                let (s, e) = (self.start[base + ca] as usize, self.start[base + cb + 1] as usize);
                if e > s {
                    f.visit(s & mask, (e - 1) & mask);
                }
            }
        }
    }
}

impl FluidBins {
    /// The offsets of the aligned vectors of every run [`FluidBins::for_each_run`]
    /// gives for `(p, r, lanes)`, in its order, written to `out`; their number,
    /// or `None` when they do not fit (the last 4 entries of `out` are
    /// scratch). A run of up to 4 vectors is written without a loop, so one
    /// control particle's vectors become one list with one loop exit per pass.
    #[inline(always)]
    pub fn vectors(&self, p: [f32; 3], r: f32, lanes: usize, out: &mut [u32]) -> Option<usize> {
        self.vectors_around(p, p, r, lanes, out)
    }

    /// [`FluidBins::vectors`] of the runs [`FluidBins::for_each_run_around`]
    /// gives for the box `[a, b]`: every vector of each of its points' runs,
    /// once, in increasing order.
    #[inline(always)]
    pub fn vectors_around(&self, a: [f32; 3], b: [f32; 3], r: f32, lanes: usize, out: &mut [u32]) -> Option<usize> {
        let cap = out.len().checked_sub(4)?;
        let (mut n, mut fits) = (0usize, true);
        self.for_each_run_around(a, b, r, lanes, &mut |first: usize, last: usize| {
            if n > cap {
                fits = false;
                return;
            }
            let count = (last - first) / lanes + 1;
            for (j, o) in out[n..n + 4].iter_mut().enumerate() {
                *o = (first + j * lanes) as u32;
            }
            if count > 4 {
                for j in 4..count {
                    match out.get_mut(n + j) {
                        Some(o) => *o = (first + j * lanes) as u32,
                        None => fits = false,
                    }
                }
            }
            n += count;
        });
        (fits && n <= out.len()).then_some(n)
    }
}

mod kernels;
pub use kernels::{
    gather, inv_sqrt, scatter, Emitter, Emitting, Gathering, GroupEmitting, GroupGathering, Live, LIVE_CAP, PLANES,
};

/// What [`FluidBins::for_each_run_around`] hands each run `(first, last)` to:
/// any `FnMut(usize, usize)`, or a struct whose always-inlined `visit` runs a
/// SIMD body (`kernels.rs`). A closure is a function of its own that the
/// compiler may leave out of line, compiled without the SIMD level's target
/// features, and every vector operation in it then becomes a call
/// (ARCHITECTURE.md, "Control"); the run-by-run passes therefore use structs.
pub trait RunVisitor {
    fn visit(&mut self, first: usize, last: usize);
}

impl<F: FnMut(usize, usize)> RunVisitor for F {
    #[inline(always)]
    fn visit(&mut self, first: usize, last: usize) {
        self(first, last)
    }
}

#[cfg(test)]
mod tests;
