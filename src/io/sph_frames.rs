//! Frames of an SPH run into a frame dump, every `every` steps:
//!
//! | field | type | meaning |
//! |---|---|---|
//! | `positions` | 3 × f32 | particle positions (m) |
//! | `velocities` | 3 × f32 | particle velocities (m/s) |
//! | `densities` | f32 | particle densities (kg/m³) |
//! | `ids` | u32 | stable particle ids, only when [`SphConfig::track_ids`](crate::sph::SphConfig) is set |
//!
//! All fields are per-frame (the stability check may remove particles). Element
//! `k` of every field is the same particle within a frame; across frames the
//! order changes (the solver reorders along a space-filling curve), so a
//! particle is followed by its `ids` entry
//! ([`crate::control::recorded`] does that). Planes are written straight from
//! the particle arrays: no copy besides the one into the map.

use super::dump::{DumpError, DumpSpec, ElemType, FieldData, FieldSpec, FrameWriter};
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

/// Writes the frames of one SPH run.
pub struct SphFrames {
    writer: FrameWriter,
    every: u64,
    ids: bool,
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
        let p = solver.particles();
        let ids = p.ids().is_some();
        let mut spec = DumpSpec::sph(scene_hash, p.len() as u64)
            .with(FieldSpec::per_frame(POSITIONS_FIELD, ElemType::F32, 3))
            .with(FieldSpec::per_frame(VELOCITIES_FIELD, ElemType::F32, 3))
            .with(FieldSpec::per_frame(DENSITIES_FIELD, ElemType::F32, 1));
        if ids {
            spec = spec.with(FieldSpec::per_frame(IDS_FIELD, ElemType::U32, 1));
        }
        Ok(Self {
            writer: FrameWriter::create(path, spec)?,
            every: every.max(1),
            ids,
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
