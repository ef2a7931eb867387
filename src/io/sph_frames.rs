//! Frames of an SPH run into a frame dump, every `every` steps:
//!
//! | field | type | meaning |
//! |---|---|---|
//! | `positions` | 3 × f32 | particle positions (m) |
//! | `velocities` | 3 × f32 | particle velocities (m/s) |
//! | `densities` | f32 | particle densities (kg/m³) |
//! | `ids` | u32 | stable particle ids, only when [`SphConfig::track_ids`](crate::sph::SphConfig) is set |
//! | `control_positions` | 3 × f32 | positions of the active control particles (m), only in dumps made by [`SphFrames::create_with_control`] |
//! | `state.sph.*` | | the checkpoint state, only in dumps made with [`SphLayout::checkpoints`] ([`super::sph_checkpoint`]) |
//!
//! All fields are per-frame (the stability check may remove particles). Element
//! `k` of every field is the same particle within a frame; across frames the
//! order changes (the solver reorders along a space-filling curve), so a
//! particle is followed by its `ids` entry
//! ([`crate::control::recorded`] does that). Planes are written straight from
//! the particle arrays: no copy besides the one into the map.

use super::dump::{DumpError, DumpSpec, ElemType, FieldData, FieldSpec, FrameWriter};
use super::sph_checkpoint::{self, Encoded, RunState};
use crate::control::{ControlSet, SphControl};
use crate::sph::{core, Kernel, PressureSolver, SphSolver};
use std::path::Path;

/// Name of the position field.
pub const POSITIONS_FIELD: &str = "positions";
/// Name of the velocity field.
pub const VELOCITIES_FIELD: &str = "velocities";
/// Name of the density field.
pub const DENSITIES_FIELD: &str = "densities";
/// Name of the id field.
pub const IDS_FIELD: &str = "ids";
/// Name of the control-particle field.
pub const CONTROL_FIELD: &str = "control_positions";

/// Which optional fields an SPH dump declares.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct SphLayout {
    /// `control_positions` in every frame.
    pub control: bool,
    /// The checkpoint state fields (`state.sph.*`), full in checkpoint frames.
    pub checkpoints: bool,
}

/// Writes the frames of one SPH run.
pub struct SphFrames {
    writer: FrameWriter,
    every: u64,
    ids: bool,
    /// Control positions gathered per frame (`create_with_control` only).
    control: Option<[Vec<f32>; 3]>,
    /// The checkpoint state (dumps with checkpoint fields only).
    state: Option<Box<Encoded>>,
}

impl SphFrames {
    /// Create `path` for the particles of `solver`, a frame every `every` steps; the dump has
    /// an `ids` field when the solver tracks ids.
    ///
    /// # Errors
    /// [`DumpError`] when the file cannot be created.
    pub fn create<K: Kernel, P: PressureSolver>(
        path: &Path,
        solver: &SphSolver<K, P>,
        scene_hash: u64,
        every: u64,
    ) -> Result<Self, DumpError> {
        Self::create_with(path, solver, scene_hash, every, SphLayout::default())
    }

    /// As [`create`](Self::create), with a `control_positions` field that
    /// [`write_with_control`](Self::write_with_control) fills with the
    /// active control particles of each frame.
    ///
    /// # Errors
    /// [`DumpError`] when the file cannot be created.
    pub fn create_with_control<K: Kernel, P: PressureSolver>(
        path: &Path,
        solver: &SphSolver<K, P>,
        scene_hash: u64,
        every: u64,
    ) -> Result<Self, DumpError> {
        let layout = SphLayout {
            control: true,
            ..SphLayout::default()
        };
        Self::create_with(path, solver, scene_hash, every, layout)
    }

    /// Create `path` with the fields of `layout`.
    ///
    /// # Errors
    /// [`DumpError`] when the file cannot be created.
    pub fn create_with<K: Kernel, P: PressureSolver>(
        path: &Path,
        solver: &SphSolver<K, P>,
        scene_hash: u64,
        every: u64,
        layout: SphLayout,
    ) -> Result<Self, DumpError> {
        let spec = Self::spec(solver, scene_hash, layout);
        Ok(Self::around(FrameWriter::create(path, spec)?, solver, every, layout))
    }

    /// Continue the dump at `path`, whose header is `spec` (the [`spec`](Self::spec) of the run's
    /// fresh solver: a restored one may hold fewer particles), after its first `keep` frames,
    /// which end at byte `end` (see [`FrameWriter::reopen`]); later frames are cut off.
    ///
    /// # Errors
    /// [`DumpError`] when the dump's header is not `spec` or the file cannot be reopened.
    pub fn reopen<K: Kernel, P: PressureSolver>(
        path: &Path,
        spec: DumpSpec,
        solver: &SphSolver<K, P>,
        layout: SphLayout,
        keep: u64,
        end: u64,
    ) -> Result<Self, DumpError> {
        Ok(Self::around(
            FrameWriter::reopen(path, spec, keep, end)?,
            solver,
            1,
            layout,
        ))
    }

    /// The header of a dump of `solver`'s particles with the fields of `layout` (the particle
    /// count is the solver's at the start of its run).
    pub fn spec<K: Kernel, P: PressureSolver>(
        solver: &SphSolver<K, P>,
        scene_hash: u64,
        layout: SphLayout,
    ) -> DumpSpec {
        let p = solver.particles();
        let mut spec = DumpSpec::sph(scene_hash, p.len() as u64)
            .with(FieldSpec::per_frame(POSITIONS_FIELD, ElemType::F32, 3))
            .with(FieldSpec::per_frame(VELOCITIES_FIELD, ElemType::F32, 3))
            .with(FieldSpec::per_frame(DENSITIES_FIELD, ElemType::F32, 1));
        if p.ids().is_some() {
            spec = spec.with(FieldSpec::per_frame(IDS_FIELD, ElemType::U32, 1));
        }
        if layout.control {
            spec = spec.with(FieldSpec::per_frame(CONTROL_FIELD, ElemType::F32, 3));
        }
        if layout.checkpoints {
            for f in sph_checkpoint::state_fields() {
                spec = spec.with(f);
            }
        }
        spec
    }

    fn around<K: Kernel, P: PressureSolver>(
        writer: FrameWriter,
        solver: &SphSolver<K, P>,
        every: u64,
        layout: SphLayout,
    ) -> Self {
        Self {
            writer,
            every: every.max(1),
            ids: solver.particles().ids().is_some(),
            control: layout.control.then(Default::default),
            state: layout.checkpoints.then(Default::default),
        }
    }

    /// True when the dump declares the checkpoint state fields.
    pub fn has_checkpoints(&self) -> bool {
        self.state.is_some()
    }

    /// True when step `step` gets a frame.
    pub fn due(&self, step: u64) -> bool {
        step % self.every == 0
    }

    /// Whether the frames carry the `ids` field.
    pub fn has_ids(&self) -> bool {
        self.ids
    }

    /// Append the solver's current particles as a frame at its simulated time and step.
    ///
    /// # Errors
    /// [`DumpError`] when the file cannot grow, and [`DumpError::FieldMismatch`] when the dump
    /// has an `ids` field but the solver no longer tracks ids (a different solver).
    pub fn write<K: Kernel, P: PressureSolver>(&mut self, solver: &SphSolver<K, P>) -> Result<(), DumpError> {
        self.write_with_control(solver, &[])
    }

    /// [`write`](Self::write), with the positions of the active control
    /// particles of `sets` (strength > 0 at their last evaluation) when the
    /// dump has a `control_positions` field (else `sets` is ignored).
    ///
    /// # Errors
    /// As [`write`](Self::write).
    pub fn write_with_control<K: Kernel, P: PressureSolver>(
        &mut self,
        solver: &SphSolver<K, P>,
        sets: &[ControlSet],
    ) -> Result<(), DumpError> {
        self.write_frame(solver, sets, None)
    }

    /// Append a checkpoint frame: the fields of [`write_with_control`](Self::write_with_control)
    /// and the state of `solver`, `control` and the run loop (`run`), synced to disk before this
    /// returns.
    ///
    /// # Errors
    /// As [`write`](Self::write); [`DumpError::FieldMismatch`] (nothing written) when the dump
    /// was created without checkpoint fields.
    pub fn write_checkpoint<K: Kernel, P: PressureSolver>(
        &mut self,
        solver: &SphSolver<K, P>,
        control: Option<&SphControl>,
        run: &RunState,
    ) -> Result<(), DumpError> {
        let Some(mut state) = self.state.take() else {
            return Err(DumpError::FieldMismatch {
                field: sph_checkpoint::META.into(),
                reason: "this dump was created without checkpoint fields: create it with \
                         `SphLayout { checkpoints: true, .. }`"
                    .into(),
            });
        };
        state.take(solver, control, run);
        let sets = control.map_or(&[][..], |c| c.sets());
        let r = self.write_frame(solver, sets, Some(&state));
        self.state = Some(state);
        r
    }

    fn write_frame<K: Kernel, P: PressureSolver>(
        &mut self,
        solver: &SphSolver<K, P>,
        sets: &[ControlSet],
        checkpoint: Option<&Encoded>,
    ) -> Result<(), DumpError> {
        if let Some(c) = self.control.as_mut() {
            for v in c.iter_mut() {
                v.clear();
            }
            for set in sets.iter().filter(|s| s.strength() > 0.0) {
                c[0].extend_from_slice(&set.x);
                c[1].extend_from_slice(&set.y);
                c[2].extend_from_slice(&set.z);
            }
        }
        let p = solver.particles();
        let mut fields = vec![
            FieldData::F32x3(p.positions()),
            FieldData::F32x3([p.plane(core::VX), p.plane(core::VY), p.plane(core::VZ)]),
            FieldData::F32(p.plane(core::RHO)),
        ];
        if self.ids {
            let ids = p.ids().ok_or_else(|| DumpError::FieldMismatch {
                field: IDS_FIELD.to_string(),
                reason: "the dump records particle ids but the solver does not track them (set `track_ids`)".into(),
            })?;
            fields.push(FieldData::U32(ids));
        }
        if let Some(c) = &self.control {
            fields.push(FieldData::F32x3([&c[0], &c[1], &c[2]]));
        }
        match (checkpoint, self.state.is_some()) {
            (Some(state), _) => {
                fields.extend(state.fields());
                self.writer.append_checkpoint(solver.time(), solver.steps(), &fields)?;
            }
            (None, declared) => {
                if declared {
                    fields.extend(sph_checkpoint::empty_fields());
                }
                self.writer.append(solver.time(), solver.steps(), &fields)?;
            }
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
