//! Checkpoint frames of SPH runs (`run SCENE.toml --checkpoint SECONDS`, `run --resume`): the
//! state an SPH run needs to continue exactly, as extra per-frame fields of its frame dump,
//! after the user's fields (the LBM counterpart is [`super::checkpoint`]).
//!
//! Ordinary frames store these fields with zero elements; a checkpoint frame (frame flag bit 0)
//! stores them in full.
//!
//! | field | type | elements | what |
//! |---|---|---|---|
//! | `state.sph.meta` | u32 | [`META_WORDS`] | layout version, then 64-bit values as (low, high) pairs (below) |
//! | `state.sph.attrs` | u32 | allocated attributes | the particle attributes held ([`Attr::index`](crate::sph::Attr::index)), in order |
//! | `state.sph.planes` | f32 | (10 + attributes) × particles | every particle plane in the current particle order: x, y, z, vx, vy, vz, ax, ay, az, ρ, then the attributes |
//! | `state.sph.solver` | f32 | varies | the pressure solver's carried state (DFSPH: the last step's dt and the wall rows' stiffnesses) |
//!
//! `state.sph.meta`, value `k` at words `1 + 2k`, `2 + 2k`: 0 steps, 1 time (f64 bits), 2 last
//! time step (f32 bits), 3 particles removed, 4 next particle id, 5 particles; control: 6 step
//! of the last update (`u64::MAX`: none yet), 7 its time (f64), 8 updates, 9 active control
//! particles, 10 covered share (f64), 11 mean coverage (f64), 12 high-pass energy (f64), 13 its
//! mean (f64), 14 controlled particles; the run loop: 15 fluid particles at the start, 16
//! particle-steps, 17 sum and 18 maximum of the steps' density errors (f64), 19 next frame time
//! and 20 next coverage sample time (f64), 21 coverage at the first sample (f64, NaN: none yet),
//! 22 at the last, 23 its maximum (f64), 24 frames per checkpoint, 25 1 for a checkpoint written
//! at the end of a run between two frame times (resume drops it, see [`RunState::between_frames`]),
//! 26 simulated seconds between frames (f64).

use super::checkpoint::{self, CheckpointError};
use super::dump::{ElemType, FieldData, FieldSpec, FrameReader, Plane};
use crate::control::{SphControl, SphControlSnapshot};
use crate::sph::{Attr, Kernel, PressureSolver, SphSnapshot, SphSolver};

pub const META: &str = "state.sph.meta";
pub const ATTRS: &str = "state.sph.attrs";
pub const PLANES: &str = "state.sph.planes";
pub const SOLVER: &str = "state.sph.solver";
/// Layout version of the state fields (word 0 of `state.sph.meta`).
pub const LAYOUT: u32 = 1;
/// Values of `state.sph.meta`.
const VALUES: usize = 27;
/// Words of `state.sph.meta`.
pub const META_WORDS: usize = 1 + 2 * VALUES;

/// What the run loop of an SPH run keeps besides the solver and the control layer.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct RunState {
    /// Fluid particles at the start (for the mass drift).
    pub particles0: u64,
    /// Fluid particles × steps so far.
    pub particle_steps: u64,
    /// Sum and maximum of the steps' mean compressions.
    pub density_error_sum: f64,
    pub density_error_max: f64,
    /// Simulated times of the next frame and of the next coverage sample (s).
    pub next_frame: f64,
    pub next_sample: f64,
    /// Coverage at the first sample (`None` before it), the last and the largest.
    pub coverage_start: Option<f64>,
    pub coverage_last: f64,
    pub coverage_max: f64,
    /// Frames per checkpoint.
    pub checkpoint_frames: u64,
    /// The checkpoint was written at the end of the run, between two frame times: an
    /// uninterrupted run has no frame there, so a resume drops it and continues after the
    /// frame before it.
    pub between_frames: bool,
    /// Simulated seconds between frames.
    pub frame_dt: f64,
}

/// The state fields a checkpointing SPH dump declares.
pub fn state_fields() -> Vec<FieldSpec> {
    let pf = FieldSpec::per_frame;
    vec![
        pf(META, ElemType::U32, 1),
        pf(ATTRS, ElemType::U32, 1),
        pf(PLANES, ElemType::F32, 1),
        pf(SOLVER, ElemType::F32, 1),
    ]
}

/// The state of one checkpoint, encoded for the frame's state fields (buffers reused).
#[derive(Default)]
pub struct Encoded {
    pub meta: Vec<u32>,
    pub snapshot: SphSnapshot,
}

impl Encoded {
    /// Take the state of `solver`, `control` and the run loop.
    pub fn take<K: Kernel, P: PressureSolver>(
        &mut self,
        solver: &SphSolver<K, P>,
        control: Option<&SphControl>,
        run: &RunState,
    ) {
        solver.snapshot(&mut self.snapshot);
        let s = &self.snapshot;
        let c = control.map(SphControl::snapshot).unwrap_or_default();
        let values: [u64; VALUES] = [
            s.steps,
            s.time.to_bits(),
            s.dt.to_bits() as u64,
            s.removed,
            s.next_id as u64,
            s.count as u64,
            c.last_update.unwrap_or(u64::MAX),
            c.last_time.to_bits(),
            c.updates,
            c.particles,
            c.covered_share.to_bits(),
            c.mean_coverage.to_bits(),
            c.high_pass_energy.to_bits(),
            c.high_pass_energy_mean.to_bits(),
            c.controlled_elements,
            run.particles0,
            run.particle_steps,
            run.density_error_sum.to_bits(),
            run.density_error_max.to_bits(),
            run.next_frame.to_bits(),
            run.next_sample.to_bits(),
            run.coverage_start.unwrap_or(f64::NAN).to_bits(),
            run.coverage_last.to_bits(),
            run.coverage_max.to_bits(),
            run.checkpoint_frames,
            run.between_frames as u64,
            run.frame_dt.to_bits(),
        ];
        self.meta.clear();
        self.meta.push(LAYOUT);
        for v in values {
            self.meta.push(v as u32);
            self.meta.push((v >> 32) as u32);
        }
    }

    /// The state fields' data, in [`state_fields`] order.
    pub fn fields(&self) -> [FieldData<'_>; 4] {
        [
            FieldData::U32(&self.meta),
            FieldData::U32(&self.snapshot.attrs),
            FieldData::F32(&self.snapshot.planes),
            FieldData::F32(&self.snapshot.solver),
        ]
    }
}

/// The state fields of an ordinary frame: declared, with no elements.
pub fn empty_fields() -> [FieldData<'static>; 4] {
    [
        FieldData::U32(&[]),
        FieldData::U32(&[]),
        FieldData::F32(&[]),
        FieldData::F32(&[]),
    ]
}

/// Restore `solver` (built from the same scene) and `control` from checkpoint frame `frame`
/// of `r`. Returns the run loop's [`RunState`].
///
/// # Errors
/// [`CheckpointError::Bad`] naming the file, the frame and what does not fit; the solver and
/// the control layer are unchanged then.
pub fn restore<K: Kernel, P: PressureSolver>(
    r: &FrameReader,
    frame: u64,
    solver: &mut SphSolver<K, P>,
    control: Option<&mut SphControl>,
) -> Result<RunState, CheckpointError> {
    let bad = |reason: String| CheckpointError::Bad {
        path: r.path().to_path_buf(),
        frame,
        reason,
    };
    let values = checkpoint::meta_values(r, frame, META, LAYOUT, META_WORDS)?;
    let plane = |name: &str| -> Result<Plane<'_>, CheckpointError> {
        let i = r
            .field_index(name)
            .map_err(|_| bad(format!("the dump has no field `{name}`")))?;
        Ok(r.plane(frame, i, 0)?)
    };
    let u32s = |name: &str| match plane(name)? {
        Plane::U32(s) => Ok(s),
        _ => Err(bad(format!("field `{name}` is not u32"))),
    };
    let f32s = |name: &str| match plane(name)? {
        Plane::F32(s) => Ok(s),
        _ => Err(bad(format!("field `{name}` is not f32"))),
    };
    let v = |k: usize| values[k];
    let f = |k: usize| f64::from_bits(v(k));
    let (Ok(dt_bits), Ok(next_id), Ok(count)) = (u32::try_from(v(2)), u32::try_from(v(4)), usize::try_from(v(5)))
    else {
        return Err(bad(format!("`{META}` holds values out of range")));
    };
    let snapshot = SphSnapshot {
        steps: v(0),
        time: f(1),
        dt: f32::from_bits(dt_bits),
        removed: v(3),
        next_id,
        count,
        attrs: u32s(ATTRS)?.to_vec(),
        planes: f32s(PLANES)?.to_vec(),
        solver: f32s(SOLVER)?.to_vec(),
    };
    let held = SphControlSnapshot {
        last_update: (v(6) != u64::MAX).then_some(v(6)),
        last_time: f(7),
        updates: v(8),
        particles: v(9),
        covered_share: f(10),
        mean_coverage: f(11),
        high_pass_energy: f(12),
        high_pass_energy_mean: f(13),
        controlled_elements: v(14),
    };
    let run = RunState {
        particles0: v(15),
        particle_steps: v(16),
        density_error_sum: f(17),
        density_error_max: f(18),
        next_frame: f(19),
        next_sample: f(20),
        coverage_start: Some(f(21)).filter(|c| !c.is_nan()),
        coverage_last: f(22),
        coverage_max: f(23),
        checkpoint_frames: v(24),
        between_frames: v(25) != 0,
        frame_dt: f(26),
    };
    if !(run.frame_dt.is_finite() && run.frame_dt > 0.0) {
        return Err(bad(format!("`{META}` gives {} s between frames", run.frame_dt)));
    }
    // every plane but the ids (u32 bit patterns) holds finite numbers
    let id = snapshot
        .attrs
        .iter()
        .position(|&a| a == Attr::Id.index())
        .map(|k| 10 + k);
    let per = snapshot.count.max(1);
    let not_finite = snapshot
        .planes
        .iter()
        .enumerate()
        .position(|(i, v)| Some(i / per) != id && !v.is_finite());
    if let Some(i) = not_finite {
        return Err(bad(format!(
            "`{PLANES}` value {i} is {}, not a finite number",
            snapshot.planes[i]
        )));
    }
    if snapshot.steps > u64::MAX / 2 || !run.next_frame.is_finite() || !run.next_sample.is_finite() {
        return Err(bad(format!("`{META}` holds values out of range")));
    }
    // builds that spread a control change over the interval held it in these planes; this build
    // applies it at once, so continuing such a state would drop the rest of a spread change
    if snapshot.attrs.contains(&Attr::ControlX.index()) {
        return Err(bad(
            "the checkpoint was written by an earlier build, which spread each control change over the \
             update interval (this build applies it at once): run the scene again without --resume"
                .into(),
        ));
    }
    if control.is_none() && held.updates > 0 {
        return Err(bad(
            "the dump holds control state, this scene has no control sets".into()
        ));
    }
    solver.restore(&snapshot).map_err(bad)?;
    if let Some(c) = control {
        c.restore(&held);
    }
    Ok(run)
}
