//! Frames of an LBM run into a frame dump (`run.dfd`): density, velocity,
//! cell flags and, with a free surface, the fill fraction, over the interior
//! cells (x fastest), every `every` steps.

use super::dump::{DumpError, DumpSpec, ElemType, FieldData, FieldSpec, FrameWriter};
use crate::lbm::LbmSolver;
use std::path::Path;

/// Writes the frames of one run.
pub struct LbmFrames {
    writer: FrameWriter,
    every: u64,
    rho: Vec<f32>,
    u: [Vec<f32>; 3],
    flags: Vec<u8>,
    fill: Option<Vec<f32>>,
}

impl LbmFrames {
    /// Create `path` for the lattice of `solver`, a frame every `every` steps.
    ///
    /// # Errors
    /// [`DumpError`] when the file cannot be created.
    pub fn create(path: &Path, solver: &LbmSolver, scene_hash: u64, every: u64) -> Result<Self, DumpError> {
        let size = solver.dims().size();
        let cells = solver.dims().cells();
        let with_fill = solver.free_surface().is_some();
        let mut spec = DumpSpec::lbm_standard(scene_hash, size.map(|n| n as u32));
        if with_fill {
            spec = spec.with(FieldSpec::fixed("fill", ElemType::F32, 1, cells as u64));
        }
        Ok(Self {
            writer: FrameWriter::create(path, spec)?,
            every: every.max(1),
            rho: vec![0.0; cells],
            u: [vec![0.0; cells], vec![0.0; cells], vec![0.0; cells]],
            flags: vec![0; cells],
            fill: with_fill.then(|| vec![0.0; cells]),
        })
    }

    /// True when step `step` gets a frame.
    pub fn due(&self, step: u64) -> bool {
        step % self.every == 0
    }

    /// Append the solver's current state as a frame at simulated time `time` (s).
    ///
    /// # Errors
    /// [`DumpError`] when the file cannot grow.
    pub fn write(&mut self, solver: &LbmSolver, time: f64) -> Result<(), DumpError> {
        let [ux, uy, uz] = &mut self.u;
        solver.write_fields(&mut self.rho, [ux, uy, uz], &mut self.flags, self.fill.as_deref_mut());
        let mut fields = vec![
            FieldData::F32(&self.rho),
            FieldData::F32x3([ux, uy, uz]),
            FieldData::U8(&self.flags),
        ];
        if let Some(fill) = &self.fill {
            fields.push(FieldData::F32(fill));
        }
        self.writer.append(time, solver.time(), &fields)?;
        Ok(())
    }

    /// Frames written so far.
    pub fn frames(&self) -> u64 {
        self.writer.frames()
    }

    /// Flush and close; returns the number of frames.
    ///
    /// # Errors
    /// [`DumpError`] when the final flush fails.
    pub fn finish(self) -> Result<u64, DumpError> {
        self.writer.finish()
    }
}
