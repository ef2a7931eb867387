//! 64-byte aligned `f32` storage for structure-of-arrays planes.
//!
//! Every lattice plane and every per-cell field starts on a cache-line
//! boundary so SIMD loads of a row never straddle more lines than they must.

use bytemuck::{Pod, Zeroable};

/// One cache line of `f32`s; the allocation unit of [`AlignedBuf`].
#[derive(Clone, Copy, Pod, Zeroable)]
#[repr(C, align(64))]
struct Line([f32; 16]);

/// Floats per cache line.
pub const LINE_F32: usize = 16;

/// A zero-initialised, 64-byte aligned buffer of `f32`.
///
/// Allocation goes through `alloc_zeroed`, so untouched pages cost nothing
/// until first written (the solver first-touches them from its worker threads).
pub struct AlignedBuf {
    lines: Vec<Line>,
    len: usize,
}

impl AlignedBuf {
    /// A buffer of `len` zeros.
    pub fn zeroed(len: usize) -> Self {
        let lines = vec![Line::zeroed(); len.div_ceil(LINE_F32)];
        Self { lines, len }
    }

    /// Number of floats.
    pub fn len(&self) -> usize {
        self.len
    }

    /// True when the buffer holds no floats.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// Bytes allocated (rounded up to whole lines).
    pub fn bytes(&self) -> usize {
        self.lines.len() * std::mem::size_of::<Line>()
    }

    pub fn as_slice(&self) -> &[f32] {
        &bytemuck::cast_slice::<Line, f32>(&self.lines)[..self.len]
    }

    pub fn as_mut_slice(&mut self) -> &mut [f32] {
        &mut bytemuck::cast_slice_mut::<Line, f32>(&mut self.lines)[..self.len]
    }
}

/// Round `n` floats up to a whole number of cache lines.
pub fn round_to_line(n: usize) -> usize {
    n.div_ceil(LINE_F32) * LINE_F32
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn buffer_is_aligned_and_zeroed() {
        let mut b = AlignedBuf::zeroed(1000);
        assert_eq!(b.len(), 1000);
        assert_eq!(b.as_slice().as_ptr() as usize % 64, 0);
        assert!(b.as_slice().iter().all(|&x| x == 0.0));
        b.as_mut_slice()[999] = 1.0;
        assert_eq!(b.as_slice()[999], 1.0);
        assert_eq!(round_to_line(17), 32);
    }
}
