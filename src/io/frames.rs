//! Frames of an LBM run into a frame dump (`run.dfd`): density, velocity,
//! cell flags and, with a free surface, the fill fraction, over the field
//! window (x fastest), every `every` steps. The window is the box of interior
//! cells that are not walls ([`LbmSolver::open_box`]): the slabs of a scene
//! that are solid for the whole run are left out of every frame (the dump
//! header records the window's origin and the whole lattice).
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
use crate::lbm::{CellBox, LbmSolver, Tracers};
use crate::par::Par;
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
    /// Scratch: the inflow/outflow counts of a checkpoint.
    open: Vec<u32>,
    forced: Vec<u8>,
    /// Seconds in the fields pass and in the dump writer (copy, checksum, checkpoint sync).
    seconds: [f64; 2],
    /// The dump has the `fill` field (a free surface).
    with_fill: bool,
    /// Threads of the fields pass.
    par: Par,
    /// Tracer count of the `tracers` field, when the dump has one.
    tracers: Option<usize>,
    /// The cells the lattice fields cover (the dump's field window).
    window: CellBox,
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
        let window = solver.open_box();
        let cells = window.cells();
        let lattice = solver.dims().size().map(|n| n as u32);
        let mut spec = DumpSpec::lbm_standard(scene_hash, window.size.map(|n| n as u32))
            .with_window(window.origin.map(|n| n as u32), lattice);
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
        let with_fill = solver.free_surface().is_some();
        let tracers = layout.tracers;
        Self {
            state: if layout.checkpoints {
                state_fields(solver, layout.control)
            } else {
                Vec::new()
            },
            meta: Vec::new(),
            open: Vec::new(),
            forced: Vec::new(),
            seconds: [0.0; 2],
            writer,
            every: every.max(1),
            with_fill,
            par: Par::Seq,
            tracers,
            window: solver.open_box(),
        }
    }

    /// Compute the fields of each frame on `par`'s threads (default: the calling thread).
    pub fn set_par(&mut self, par: Par) {
        self.par = par;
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
        let t0 = std::time::Instant::now();
        // The fields that are copied: tracers, then the checkpoint state (empty in other frames).
        let mut extra = Vec::new();
        if let Some(t) = tracers {
            extra.push(FieldData::F32x3([&t.x, &t.y, &t.z]));
        }
        let state = solver.state();
        let held = match checkpoint {
            Some((Some(c), _)) => Some(c.held(&mut self.forced)),
            _ => None,
        };
        if let Some((_, meta)) = checkpoint {
            meta_words(&mut self.meta, meta, state.surface, held.as_ref());
            solver.open_count_words(&mut self.open);
        }
        extra.extend(state_data(
            &state,
            &self.meta,
            &self.open,
            held.as_ref(),
            &self.state,
            checkpoint.is_some(),
        ));
        let lattice_fields = if self.with_fill { 4 } else { 3 };
        let cells = self.window.cells();
        let specs = &self.writer.spec().fields[lattice_fields..];
        let mut counts = vec![cells as u64; lattice_fields];
        for (d, f) in extra.iter().zip(specs) {
            counts.push(d.count(f.components as usize, &f.name)?);
        }
        let components: Vec<usize> = specs.iter().map(|f| f.components as usize).collect();
        let mut slot = self.writer.begin_frame(time, solver.time(), &counts)?;
        let mut planes = slot.planes_mut().into_iter();
        let mut f32s = || -> Result<&mut [f32], DumpError> {
            let p = planes.next().expect("one plane per component");
            bytemuck::try_cast_slice_mut(p).map_err(|e| DumpError::FieldMismatch {
                field: "*".into(),
                reason: format!("a mapped plane is not f32-aligned: {e}"),
            })
        };
        let rho = f32s()?;
        let u = [f32s()?, f32s()?, f32s()?];
        let flags = planes.next().expect("the flags plane");
        let fill = match self.with_fill {
            true => Some(
                bytemuck::try_cast_slice_mut(planes.next().expect("the fill plane")).map_err(|e| {
                    DumpError::FieldMismatch {
                        field: "fill".into(),
                        reason: format!("the mapped plane is not f32-aligned: {e}"),
                    }
                })?,
            ),
            false => None,
        };
        // the moments pass stores straight into the mapped planes, on every thread
        solver.write_box_par(self.window, rho, u, flags, fill, &self.par);
        let t1 = std::time::Instant::now();
        for ((d, comps), &count) in extra.iter().zip(components).zip(&counts[lattice_fields..]) {
            for c in 0..comps {
                planes
                    .next()
                    .expect("one plane per component")
                    .copy_from_slice(d.plane(c, count as usize));
            }
        }
        drop(planes);
        let done = if checkpoint.is_some() {
            slot.commit_checkpoint()
        } else {
            slot.commit()
        };
        self.seconds[0] += (t1 - t0).as_secs_f64();
        self.seconds[1] += t1.elapsed().as_secs_f64();
        done.map(|_| ())
    }

    /// Seconds spent so far computing the fields of frames (the moments pass) and writing
    /// them into the dump (copy into the map, checksum, and the sync of checkpoint frames).
    pub fn seconds(&self) -> [f64; 2] {
        self.seconds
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
