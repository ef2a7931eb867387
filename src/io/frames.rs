//! Frames of an LBM run into a frame dump (`run.dfd`): density, velocity,
//! cell flags and, with a free surface, the fill fraction, over the interior
//! cells (x fastest), every `every` steps.
//!
//! Created with [`LbmFrames::create_with_tracers`], every frame also holds the
//! field `tracers`: the positions of a fixed set of massless [`Tracers`]
//! (3 × f32, cell units of the interior, tracer `k` at element `k`), the
//! source of recorded control particles (paper §3.1; read them back with
//! [`crate::control::recorded`]).

use super::dump::{DumpError, DumpSpec, ElemType, FieldData, FieldSpec, FrameWriter};
use crate::lbm::{LbmSolver, Tracers};
use std::path::Path;

/// Name of the tracer field.
pub const TRACERS_FIELD: &str = "tracers";

/// Writes the frames of one run.
pub struct LbmFrames {
    writer: FrameWriter,
    every: u64,
    rho: Vec<f32>,
    u: [Vec<f32>; 3],
    flags: Vec<u8>,
    fill: Option<Vec<f32>>,
    /// Tracer count of the `tracers` field, when the dump has one.
    tracers: Option<usize>,
}

impl LbmFrames {
    /// Create `path` for the lattice of `solver`, a frame every `every` steps.
    ///
    /// # Errors
    /// [`DumpError`] when the file cannot be created.
    pub fn create(path: &Path, solver: &LbmSolver, scene_hash: u64, every: u64) -> Result<Self, DumpError> {
        Self::build(path, solver, scene_hash, every, None)
    }

    /// Like [`create`](Self::create), and every frame also stores the positions of
    /// `n_tracers` tracers (field `tracers`, 3 × f32, cell units); [`write`](Self::write) then
    /// needs exactly that many.
    ///
    /// # Errors
    /// [`DumpError`] when the file cannot be created.
    pub fn create_with_tracers(
        path: &Path,
        solver: &LbmSolver,
        scene_hash: u64,
        every: u64,
        n_tracers: usize,
    ) -> Result<Self, DumpError> {
        Self::build(path, solver, scene_hash, every, Some(n_tracers))
    }

    fn build(
        path: &Path,
        solver: &LbmSolver,
        scene_hash: u64,
        every: u64,
        tracers: Option<usize>,
    ) -> Result<Self, DumpError> {
        let size = solver.dims().size();
        let cells = solver.dims().cells();
        let with_fill = solver.free_surface().is_some();
        let mut spec = DumpSpec::lbm_standard(scene_hash, size.map(|n| n as u32));
        if with_fill {
            spec = spec.with(FieldSpec::fixed("fill", ElemType::F32, 1, cells as u64));
        }
        if let Some(n) = tracers {
            spec = spec.with(FieldSpec::fixed(TRACERS_FIELD, ElemType::F32, 3, n as u64));
        }
        Ok(Self {
            writer: FrameWriter::create(path, spec)?,
            every: every.max(1),
            rho: vec![0.0; cells],
            u: [vec![0.0; cells], vec![0.0; cells], vec![0.0; cells]],
            flags: vec![0; cells],
            fill: with_fill.then(|| vec![0.0; cells]),
            tracers,
        })
    }

    /// True when step `step` gets a frame.
    pub fn due(&self, step: u64) -> bool {
        step % self.every == 0
    }

    /// The tracer count of each frame, when the dump was created with tracers.
    pub fn tracer_count(&self) -> Option<usize> {
        self.tracers
    }

    /// Append the solver's current state as a frame at simulated time `time` (s), with the
    /// tracer positions when the dump was created with tracers (else pass `None`).
    ///
    /// # Errors
    /// [`DumpError`] when the file cannot grow, and [`DumpError::FieldMismatch`] (nothing
    /// written) when `tracers` does not match the dump: missing, present although the dump was
    /// created without tracers, or a different count.
    pub fn write(&mut self, solver: &LbmSolver, tracers: Option<&Tracers>, time: f64) -> Result<(), DumpError> {
        let mismatch = |reason: String| DumpError::FieldMismatch {
            field: TRACERS_FIELD.to_string(),
            reason,
        };
        match (self.tracers, tracers) {
            (None, None) => {}
            (None, Some(_)) => {
                return Err(mismatch(
                    "this dump was created without tracers: create it with `LbmFrames::create_with_tracers`".into(),
                ))
            }
            (Some(n), None) => {
                return Err(mismatch(format!(
                    "this dump records {n} tracers in every frame: pass them to `write`"
                )))
            }
            (Some(n), Some(t)) => {
                if t.x.len() != n || t.y.len() != n || t.z.len() != n {
                    return Err(mismatch(format!(
                        "this dump records {n} tracers in every frame, {} (x), {} (y), {} (z) given",
                        t.x.len(),
                        t.y.len(),
                        t.z.len()
                    )));
                }
            }
        }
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
        if let Some(t) = tracers {
            fields.push(FieldData::F32x3([&t.x, &t.y, &t.z]));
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
