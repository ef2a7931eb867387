//! Memory bandwidth measured in the same process as the kernel it judges.
//!
//! Two kernels over buffers far larger than the last-level cache:
//! * **copy** `b[i] = a[i]` (counted as 2 × size, the STREAM convention);
//! * **update** `a[i] = s·a[i] + t` in place (2 × size, no write-allocate):
//!   exactly the access pattern of the in-place AA lattice sweep.
//!
//! The roofline of a kernel is judged against the larger of the two.

use crate::mem::AlignedBuf;
use crate::par::Par;
use std::time::Instant;

/// Bandwidths in GB/s (1e9 bytes per second).
#[derive(Clone, Copy, Debug)]
pub struct Bandwidth {
    pub copy_gbs: f64,
    pub update_gbs: f64,
}

impl Bandwidth {
    /// The roofline bandwidth: the better of the two kernels.
    pub fn best(&self) -> f64 {
        self.copy_gbs.max(self.update_gbs)
    }
}

/// Buffers reused across thread counts (first touch happens once).
pub struct Buffers {
    a: AlignedBuf,
    b: AlignedBuf,
}

impl Buffers {
    /// Two buffers of `bytes` each.
    pub fn new(bytes: usize) -> Self {
        let n = bytes / 4;
        let mut a = AlignedBuf::zeroed(n);
        a.as_mut_slice()
            .iter_mut()
            .enumerate()
            .for_each(|(i, x)| *x = (i % 1024) as f32);
        let mut b = AlignedBuf::zeroed(n);
        b.as_mut_slice().fill(1.0);
        Self { a, b }
    }

    /// Bytes per buffer.
    pub fn bytes(&self) -> usize {
        self.a.len() * 4
    }
}

#[derive(Clone, Copy)]
struct Ptr(*mut f32);
// SAFETY: each chunk index addresses a disjoint range of the buffers.
unsafe impl Send for Ptr {}
unsafe impl Sync for Ptr {}

impl Ptr {
    /// Method access so closures capture the whole `Send + Sync` wrapper.
    fn get(self) -> *mut f32 {
        self.0
    }
}

const CHUNKS: usize = 64;

/// Best-of-`reps` bandwidth of both kernels with `par`.
pub fn measure(buf: &mut Buffers, par: &Par, reps: usize) -> Bandwidth {
    let n = buf.a.len();
    let chunk = n.div_ceil(CHUNKS);
    let pa = Ptr(buf.a.as_mut_slice().as_mut_ptr());
    let pb = Ptr(buf.b.as_mut_slice().as_mut_ptr());
    let range = move |c: usize| (c * chunk).min(n)..((c + 1) * chunk).min(n);
    let bytes = 2.0 * (n * 4) as f64;
    let mut copy_best = f64::INFINITY;
    let mut update_best = f64::INFINITY;
    for _ in 0..reps.max(1) {
        let t0 = Instant::now();
        par.for_each(CHUNKS, |c| {
            let r = range(c);
            // SAFETY: disjoint ranges of two distinct live buffers.
            let (src, dst) = unsafe {
                (
                    std::slice::from_raw_parts(pa.get().add(r.start), r.len()),
                    std::slice::from_raw_parts_mut(pb.get().add(r.start), r.len()),
                )
            };
            dst.copy_from_slice(src);
        });
        copy_best = copy_best.min(t0.elapsed().as_secs_f64());
        let t0 = Instant::now();
        par.for_each(CHUNKS, |c| {
            let r = range(c);
            // SAFETY: disjoint ranges of a live buffer.
            let a = unsafe { std::slice::from_raw_parts_mut(pa.get().add(r.start), r.len()) };
            pulp::Arch::new().dispatch(|| {
                for x in a.iter_mut() {
                    *x = *x * 0.999 + 0.001;
                }
            });
        });
        update_best = update_best.min(t0.elapsed().as_secs_f64());
    }
    std::hint::black_box(&buf.b);
    Bandwidth {
        copy_gbs: bytes / copy_best / 1e9,
        update_gbs: bytes / update_best / 1e9,
    }
}
