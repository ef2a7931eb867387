//! Frames of an SPH run into a frame dump, every `every` steps:
//!
//! | field | type | meaning |
//! |---|---|---|
//! | `positions` | 3 × f32 | particle positions (m) |
//! | `velocities` | 3 × f32 | particle velocities (m/s) |
//! | `densities` | f32 | particle densities (kg/m³) |
//! | `ids` | u32 | stable particle ids, only when [`SphConfig::track_ids`](crate::sph::SphConfig) is set |
//! | `control_positions` | 3 × f32 | positions of the active control particles (m), only in dumps made by [`SphFrames::create_with_control`] |
//!
//! All fields are per-frame (the stability check may remove particles). Element
//! `k` of every field is the same particle within a frame; across frames the
//! order changes (the solver reorders along a space-filling curve), so a
//! particle is followed by its `ids` entry
//! ([`crate::control::recorded`] does that). Planes are written straight from
//! the particle arrays: no copy besides the one into the map.

use super::dump::{DumpError, DumpSpec, ElemType, FieldData, FieldSpec, FrameWriter};
use crate::control::ControlSet;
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

/// Writes the frames of one SPH run.
pub struct SphFrames {
    writer: FrameWriter,
    every: u64,
    ids: bool,
    /// Control positions gathered per frame (`create_with_control` only).
    control: Option<[Vec<f32>; 3]>,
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
        Self::make(path, solver, scene_hash, every, false)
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
        Self::make(path, solver, scene_hash, every, true)
    }

    fn make<K: Kernel, P: PressureSolver>(
        path: &Path,
        solver: &SphSolver<K, P>,
        scene_hash: u64,
        every: u64,
        control: bool,
    ) -> Result<Self, DumpError> {
        let p = solver.particles();
        let ids = p.ids().is_some();
        let mut spec = DumpSpec::sph(scene_hash, p.len() as u64)
            .with(FieldSpec::per_frame(POSITIONS_FIELD, ElemType::F32, 3))
            .with(FieldSpec::per_frame(VELOCITIES_FIELD, ElemType::F32, 3))
            .with(FieldSpec::per_frame(DENSITIES_FIELD, ElemType::F32, 1));
        if ids {
            spec = spec.with(FieldSpec::per_frame(IDS_FIELD, ElemType::U32, 1));
        }
        if control {
            spec = spec.with(FieldSpec::per_frame(CONTROL_FIELD, ElemType::F32, 3));
        }
        Ok(Self {
            writer: FrameWriter::create(path, spec)?,
            every: every.max(1),
            ids,
            control: control.then(Default::default),
        })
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
        self.writer.append(solver.time(), solver.steps(), &fields)?;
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
