//! A synthetic dump whose every value is a known function of (frame, element),
//! so a test can check a dump written by another process value by value.
//! Behind `detailflow debug write-dump` (the kill test) and the benches.

use super::{DumpError, DumpSpec, ElemType, FieldData, FieldSpec, FrameWriter};
use std::path::Path;
use std::time::Duration;

/// Scene hash recorded in demo dumps.
pub const DEMO_SCENE_HASH: u64 = 0xDEAD_BEEF_0BAD_F00D;

/// The demo layout: an LBM row of `cells` cells with `density`, `velocity`, `flags`
/// and a per-frame `tracer_ids` field (its length changes from frame to frame).
pub fn demo_spec(cells: u32) -> DumpSpec {
    let n = cells as u64;
    DumpSpec::lbm(DEMO_SCENE_HASH, [cells, 1, 1])
        .with(FieldSpec::fixed("density", ElemType::F32, 1, n))
        .with(FieldSpec::fixed("velocity", ElemType::F32, 3, n))
        .with(FieldSpec::fixed("flags", ElemType::U8, 1, n))
        .with(FieldSpec::per_frame("tracer_ids", ElemType::U32, 1))
}

/// Field values of demo frame `k`.
#[derive(Clone, Debug, PartialEq)]
pub struct DemoFrame {
    pub density: Vec<f32>,
    /// Three planes back to back.
    pub velocity: Vec<f32>,
    pub flags: Vec<u8>,
    pub tracer_ids: Vec<u32>,
}

impl DemoFrame {
    /// The fields in the order of [`demo_spec`].
    pub fn fields(&self) -> [FieldData<'_>; 4] {
        [
            FieldData::F32(&self.density),
            FieldData::F32(&self.velocity),
            FieldData::U8(&self.flags),
            FieldData::U32(&self.tracer_ids),
        ]
    }
}

fn mix(k: u64, i: u64) -> u64 {
    let mut z = k.wrapping_mul(0x9E37_79B9_7F4A_7C15) ^ i.wrapping_add(0x632B_E59B_D9B4_E019);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// Frame-independent base values; a frame is a cheap function of them, so a writer spends
/// its time writing (the kill test wants its kills to land inside `append`).
fn base(cells: usize) -> DemoFrame {
    let n = cells as u64;
    DemoFrame {
        density: (0..n).map(|i| 1.0 + (mix(0, i) % 1000) as f32 * 1e-5).collect(),
        velocity: (0..3 * n)
            .map(|i| ((mix(1, i) % 2001) as f32 - 1000.0) * 1e-4)
            .collect(),
        flags: (0..n).map(|i| (mix(2, i) % 7) as u8).collect(),
        tracer_ids: Vec::new(),
    }
}

/// Fill `f` with frame `k` from the base values `b`.
fn fill(f: &mut DemoFrame, b: &DemoFrame, k: u64) {
    let dk = k as f32 * 1e-3;
    let s = 1.0 + k as f32 * 1e-2;
    for (d, &x) in f.density.iter_mut().zip(&b.density) {
        *d = x + dk;
    }
    for (v, &x) in f.velocity.iter_mut().zip(&b.velocity) {
        *v = x * s;
    }
    for (g, &x) in f.flags.iter_mut().zip(&b.flags) {
        *g = x ^ (k as u8 & 0x70);
    }
    f.tracer_ids.clear();
    f.tracer_ids.extend((0..(k * 7 % 13)).map(|i| mix(k, i) as u32));
}

/// Frame `k` of the demo over `cells` cells.
pub fn demo_frame(k: u64, cells: usize) -> DemoFrame {
    let b = base(cells);
    let mut f = b.clone();
    fill(&mut f, &b, k);
    f
}

/// Simulated time of demo frame `k` (25 frames per simulated second).
pub fn demo_time(k: u64) -> f64 {
    k as f64 / 25.0
}

/// Solver step of demo frame `k`.
pub fn demo_step(k: u64) -> u64 {
    48 * k
}

/// Write `frames` demo frames over `cells` cells to `path`, sleeping `delay` after each and
/// calling `on_frame(k)` once frame `k` is appended. Every `checkpoint_every`-th frame is a
/// checkpoint. Returns the number of frames.
pub fn write_demo(
    path: &Path,
    frames: u64,
    cells: u32,
    delay: Duration,
    checkpoint_every: Option<u64>,
    on_frame: &mut dyn FnMut(u64),
) -> Result<u64, DumpError> {
    let mut w = FrameWriter::create(path, demo_spec(cells))?;
    let b = base(cells as usize);
    let mut f = b.clone();
    for k in 0..frames {
        fill(&mut f, &b, k);
        let checkpoint = checkpoint_every.is_some_and(|c| c > 0 && (k + 1) % c == 0);
        if checkpoint {
            w.append_checkpoint(demo_time(k), demo_step(k), &f.fields())?;
        } else {
            w.append(demo_time(k), demo_step(k), &f.fields())?;
        }
        on_frame(k);
        if !delay.is_zero() {
            std::thread::sleep(delay);
        }
    }
    w.finish()
}
