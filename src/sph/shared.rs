//! Parallel loops over the chunks of [`NeighbourLists`]: each chunk writes
//! only its own particles' entries of per-particle arrays, while every chunk
//! may read any particle's entries of the arrays that loop does not write.
//!
//! [`Out`] is the one place that hands out those disjoint mutable ranges.

use super::neighbours::{Chunk, NeighbourLists, MAX_CHUNKS};
use crate::par::Par;
use std::marker::PhantomData;
use std::ops::Range;

/// Write access to a slice, split into disjoint ranges across threads.
pub(crate) struct Out<'a, T> {
    ptr: *mut T,
    len: usize,
    _borrow: PhantomData<&'a mut [T]>,
}

// SAFETY: an `Out` is a `&mut [T]` whose ranges are handed to different
// threads; `range` requires those ranges to be disjoint.
unsafe impl<T: Send> Send for Out<'_, T> {}
unsafe impl<T: Send> Sync for Out<'_, T> {}

impl<'a, T> Out<'a, T> {
    pub(crate) fn new(s: &'a mut [T]) -> Self {
        Self {
            ptr: s.as_mut_ptr(),
            len: s.len(),
            _borrow: PhantomData,
        }
    }

    /// The sub-slice `r`.
    ///
    /// # Safety
    /// Ranges obtained concurrently (from one `Out`) must not overlap, and no
    /// other access to those elements may happen while they are alive.
    #[inline(always)]
    #[allow(clippy::mut_from_ref)]
    pub(crate) unsafe fn range(&self, r: Range<usize>) -> &'a mut [T] {
        assert!(r.start <= r.end && r.end <= self.len);
        std::slice::from_raw_parts_mut(self.ptr.add(r.start), r.end - r.start)
    }

    /// Write `v` at `i` (scattered writes: element by element).
    ///
    /// # Safety
    /// No other thread may access element `i` while this call runs, and no
    /// range covering it may be alive.
    #[inline(always)]
    pub(crate) unsafe fn set(&self, i: usize, v: T)
    where
        T: Copy,
    {
        assert!(i < self.len);
        *self.ptr.add(i) = v;
    }
}

/// Run `f(chunk_number, chunk)` for every chunk of `lists`, in parallel.
#[inline]
pub(crate) fn for_chunks(par: &Par, lists: &NeighbourLists, f: impl Fn(usize, &Chunk) + Sync + Send) {
    let chunks = lists.chunks();
    par.for_each(chunks.len(), |c| f(c, &chunks[c]));
}

/// One value per chunk, reduced after the loop.
pub(crate) struct PerChunk<T: Copy> {
    vals: [T; MAX_CHUNKS],
}

impl<T: Copy + Send> PerChunk<T> {
    pub(crate) fn new(init: T) -> Self {
        Self {
            vals: [init; MAX_CHUNKS],
        }
    }

    pub(crate) fn out(&mut self) -> Out<'_, T> {
        Out::new(&mut self.vals)
    }

    pub(crate) fn values(&self, n: usize) -> &[T] {
        &self.vals[..n]
    }
}

/// Set chunk `c`'s slot of `out`.
#[inline(always)]
pub(crate) fn put<T>(out: &Out<'_, T>, c: usize, v: T) {
    // SAFETY: chunk c is the only writer of slot c.
    unsafe { out.range(c..c + 1)[0] = v };
}
