//! Frames of an LBM run into a frame dump (`run.dfd`): density, velocity,
//! cell flags and, with a free surface, the fill fraction, over the interior
//! cells (x fastest), every `every` steps.
//!
//! Created with [`LbmFrames::create_with_tracers`], every frame also holds the
//! field `tracers`: the positions of a fixed set of massless [`Tracers`]
//! (3 × f32, cell units of the interior, tracer `k` at element `k`), the
//! source of recorded control particles (paper §3.1; read them back with
//! [`crate::control::recorded`]).
//!
//! With [`FramesLayout::checkpoints`] the dump also declares the state fields of
//! [`super::checkpoint`]; [`LbmFrames::write_checkpoint`] fills them (a checkpoint frame, synced
//! to disk) and [`LbmFrames::reopen`] continues such a dump after its last checkpoint.

use super::checkpoint::{meta_words, state_data, state_fields, RunMeta};
use super::dump::{DumpError, DumpSpec, ElemType, FieldData, FieldSpec, FrameWriter};
use crate::control::LbmControl;
use crate::lbm::{LbmSolver, Tracers};
use std::path::Path;

/// Name of the tracer field.
pub const TRACERS_FIELD: &str = "tracers";

/// The optional fields of a run's dump.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct FramesLayout {
    /// Tracer count of the `tracers` field.
    pub tracers: Option<usize>,
    /// Declare the state fields of checkpoint frames ([`super::checkpoint`]).
    pub checkpoints: bool,
    /// The scene has control (its held state goes into checkpoints).
    pub control: bool,
}

/// Writes the frames of one run.
pub struct LbmFrames {
    writer: FrameWriter,
    every: u64,
    /// The state fields, when the dump has checkpoints.
    state: Vec<FieldSpec>,
    meta: Vec<u32>,
    forced: Vec<u8>,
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
        Self::create_with(path, solver, scene_hash, every, FramesLayout::default())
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
        let layout = FramesLayout {
            tracers: Some(n_tracers),
            ..FramesLayout::default()
        };
        Self::create_with(path, solver, scene_hash, every, layout)
    }

    /// The dump layout of a run of `solver` with `layout`.
    pub fn spec(solver: &LbmSolver, scene_hash: u64, layout: FramesLayout) -> DumpSpec {
        let size = solver.dims().size();
        let cells = solver.dims().cells();
        let mut spec = DumpSpec::lbm_standard(scene_hash, size.map(|n| n as u32));
        if solver.free_surface().is_some() {
            spec = spec.with(FieldSpec::fixed("fill", ElemType::F32, 1, cells as u64));
        }
        if let Some(n) = layout.tracers {
            spec = spec.with(FieldSpec::fixed(TRACERS_FIELD, ElemType::F32, 3, n as u64));
        }
        if layout.checkpoints {
            for f in state_fields(solver, layout.control) {
                spec = spec.with(f);
            }
        }
        spec
    }

    /// Create `path` with the fields of `layout`, a frame every `every` steps.
    ///
    /// # Errors
    /// [`DumpError`] when the file cannot be created.
    pub fn create_with(
        path: &Path,
        solver: &LbmSolver,
        scene_hash: u64,
        every: u64,
        layout: FramesLayout,
    ) -> Result<Self, DumpError> {
        let spec = Self::spec(solver, scene_hash, layout);
        Ok(Self::around(FrameWriter::create(path, spec)?, solver, every, layout))
    }

    /// Continue the dump at `path` after its first `keep` frames, which end at byte `end`
    /// (see [`FrameWriter::reopen`]); later frames are cut off.
    ///
    /// # Errors
    /// [`DumpError`] when the dump's header is not this layout's or the file cannot be reopened.
    pub fn reopen(
        path: &Path,
        solver: &LbmSolver,
        scene_hash: u64,
        every: u64,
        layout: FramesLayout,
        keep: u64,
        end: u64,
    ) -> Result<Self, DumpError> {
        let spec = Self::spec(solver, scene_hash, layout);
        Ok(Self::around(
            FrameWriter::reopen(path, spec, keep, end)?,
            solver,
            every,
            layout,
        ))
    }

    fn around(writer: FrameWriter, solver: &LbmSolver, every: u64, layout: FramesLayout) -> Self {
        let cells = solver.dims().cells();
        let with_fill = solver.free_surface().is_some();
        let tracers = layout.tracers;
        Self {
            state: if layout.checkpoints {
                state_fields(solver, layout.control)
            } else {
                Vec::new()
            },
            meta: Vec::new(),
            forced: Vec::new(),
            writer,
            every: every.max(1),
            rho: vec![0.0; cells],
            u: [vec![0.0; cells], vec![0.0; cells], vec![0.0; cells]],
            flags: vec![0; cells],
            fill: with_fill.then(|| vec![0.0; cells]),
            tracers,
        }
    }

    /// True when the dump declares checkpoint state fields.
    pub fn has_checkpoints(&self) -> bool {
        !self.state.is_empty()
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
        self.write_frame(solver, tracers, None, time)
    }

    /// Append a checkpoint frame: the fields of [`write`](Self::write) and the full state
    /// (solver, `control`'s held state, `meta`), synced to disk before this returns.
    ///
    /// # Errors
    /// As [`write`](Self::write); [`DumpError::FieldMismatch`] when the dump was created
    /// without checkpoints.
    pub fn write_checkpoint(
        &mut self,
        solver: &LbmSolver,
        tracers: Option<&Tracers>,
        control: Option<&LbmControl>,
        meta: &RunMeta,
        time: f64,
    ) -> Result<(), DumpError> {
        if self.state.is_empty() {
            return Err(DumpError::FieldMismatch {
                field: super::checkpoint::META.into(),
                reason: "this dump was created without checkpoint fields: create it with \
                         `FramesLayout { checkpoints: true, .. }`"
                    .into(),
            });
        }
        self.write_frame(solver, tracers, Some((control, meta)), time)
    }

    fn write_frame(
        &mut self,
        solver: &LbmSolver,
        tracers: Option<&Tracers>,
        checkpoint: Option<(Option<&LbmControl>, &RunMeta)>,
        time: f64,
    ) -> Result<(), DumpError> {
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
        let state = solver.state();
        let held = match checkpoint {
            Some((Some(c), _)) => Some(c.held(&mut self.forced)),
            _ => None,
        };
        if let Some((_, meta)) = checkpoint {
            meta_words(&mut self.meta, meta, state.surface, held.as_ref());
        }
        fields.extend(state_data(
            &state,
            &self.meta,
            held.as_ref(),
            &self.state,
            checkpoint.is_some(),
        ));
        if checkpoint.is_some() {
            self.writer.append_checkpoint(time, solver.time(), &fields)?;
        } else {
            self.writer.append(time, solver.time(), &fields)?;
        }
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
