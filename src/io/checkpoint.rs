//! Checkpoint frames of LBM runs: the state a run needs to continue exactly, stored as extra
//! fields of the frame dump (`run --checkpoint SECONDS`, `run --resume`).
//!
//! A dump written with checkpoints declares, after the user's fields, these per-frame fields.
//! Ordinary frames store them with zero elements; a checkpoint frame (frame flag bit 0) stores
//! them in full. Tools that do not know them read the other fields as before.
//!
//! | field | type | elements | what |
//! |---|---|---|---|
//! | `state.meta` | u32 | [`META_WORDS`] | layout version, step, frame interval, initial mass, counters (below) |
//! | `state.df` | f32 | 19 × stride | the distribution planes as stored (AA pattern: their meaning follows the step's parity) |
//! | `state.flags` | u8 | padded cells | every cell's flag, halo included |
//! | `state.mass`, `state.fill` | f32 | padded cells | free-surface mass and fill (scenes with a free surface) |
//! | `state.force` | 3 × f32 | padded cells | the per-cell force field, holding control forces between updates (scenes with control) |
//! | `state.ctl_active` | u32 | varies | blocks the last control update reached |
//! | `state.ctl_forced` | u8 | blocks | 1 for blocks whose cells hold control forces |
//! | `state.open` | u32 | 4 × open cells | what each inflow and outflow cell gave to the liquid and took from it (two f64, bits as (low, high) pairs; scenes with such cells), so a resumed run's mass balance covers the whole run |
//!
//! Tracer positions are the frame's own `tracers` field (exact f32 copies), not repeated.
//! `state.meta` holds 64-bit values as (low, high) u32 pairs: word 0 the layout version
//! ([`LAYOUT`]), then at word `1 + 2k` value `k`: step, steps per frame, initial mass (f64
//! bits), free-surface lost mass, redistributed mass (f64 bits), conversions, control updates,
//! control high-pass energy and its mean (f64 bits), steps per checkpoint.

use super::dump::{DumpError, ElemType, FieldData, FieldSpec, FrameReader, Plane};
use crate::control::{HeldState, LbmControl};
use crate::lbm::{LbmSolver, RestoreError, SolverState, SurfaceCounters, Tracers};
use std::path::PathBuf;
use thiserror::Error;

pub const META: &str = "state.meta";
pub const DF: &str = "state.df";
pub const FLAGS: &str = "state.flags";
pub const MASS: &str = "state.mass";
pub const FILL: &str = "state.fill";
pub const FORCE: &str = "state.force";
pub const CONTROL_ACTIVE: &str = "state.ctl_active";
pub const CONTROL_FORCED: &str = "state.ctl_forced";
pub const OPEN: &str = "state.open";
/// Layout version of the state fields (word 0 of `state.meta`).
pub const LAYOUT: u32 = 1;
/// Words of `state.meta`.
pub const META_WORDS: usize = 1 + 2 * 10;

/// What a run loop keeps besides the solver.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RunMeta {
    /// Solver step of the checkpoint.
    pub step: u64,
    /// Steps between frames.
    pub frame_every: u64,
    /// Liquid mass at the start of the run (for the mass drift).
    pub mass0: f64,
    /// Steps between checkpoint frames.
    pub checkpoint_every: u64,
}

/// The state fields a checkpointing dump of `solver` declares (`control`: the scene has control).
pub fn state_fields(solver: &LbmSolver, control: bool) -> Vec<FieldSpec> {
    let pf = FieldSpec::per_frame;
    let mut f = vec![
        pf(META, ElemType::U32, 1),
        pf(DF, ElemType::F32, 1),
        pf(FLAGS, ElemType::U8, 1),
    ];
    if solver.free_surface().is_some() {
        f.push(pf(MASS, ElemType::F32, 1));
        f.push(pf(FILL, ElemType::F32, 1));
    }
    if solver.config().force_field {
        f.push(pf(FORCE, ElemType::F32, 3));
    }
    if control {
        f.push(pf(CONTROL_ACTIVE, ElemType::U32, 1));
        f.push(pf(CONTROL_FORCED, ElemType::U8, 1));
    }
    if solver.open_cells() > 0 {
        f.push(pf(OPEN, ElemType::U32, 1));
    }
    f
}

/// Encode `state.meta` into `out`.
pub fn meta_words(out: &mut Vec<u32>, meta: &RunMeta, surface: SurfaceCounters, held: Option<&HeldState>) {
    out.clear();
    out.push(LAYOUT);
    let values = [
        meta.step,
        meta.frame_every,
        meta.mass0.to_bits(),
        surface.lost.to_bits(),
        surface.redistributed.to_bits(),
        surface.conversions,
        held.map_or(0, |h| h.updates),
        held.map_or(0.0, |h| h.high_pass_energy).to_bits(),
        held.map_or(0.0, |h| h.high_pass_energy_mean).to_bits(),
        meta.checkpoint_every,
    ];
    for v in values {
        out.push(v as u32);
        out.push((v >> 32) as u32);
    }
}

/// The state fields' data for one frame, in [`state_fields`] order: the full state for a
/// checkpoint (`Some`), empty fields otherwise.
pub fn state_data<'a>(
    solver: &'a SolverState<'a>,
    meta: &'a [u32],
    open: &'a [u32],
    held: Option<&'a HeldState<'a>>,
    declared: &[FieldSpec],
    checkpoint: bool,
) -> Vec<FieldData<'a>> {
    declared
        .iter()
        .map(|f| match (checkpoint, f.name.as_str()) {
            (false, _) => match (f.elem, f.components) {
                (ElemType::F32, 3) => FieldData::F32x3([&[], &[], &[]]),
                (ElemType::F32, _) => FieldData::F32(&[]),
                (ElemType::U8, _) => FieldData::U8(&[]),
                (ElemType::U32, _) => FieldData::U32(&[]),
            },
            (true, META) => FieldData::U32(meta),
            (true, DF) => FieldData::F32(solver.df),
            (true, FLAGS) => FieldData::U8(solver.flags),
            (true, MASS) => FieldData::F32(solver.mass.unwrap_or(&[])),
            (true, FILL) => FieldData::F32(solver.fill.unwrap_or(&[])),
            (true, FORCE) => FieldData::F32x3(solver.force.unwrap_or([&[], &[], &[]])),
            (true, CONTROL_ACTIVE) => FieldData::U32(held.map_or(&[], |h| h.active)),
            (true, CONTROL_FORCED) => FieldData::U8(held.map_or(&[], |h| h.forced)),
            (true, OPEN) => FieldData::U32(open),
            (true, _) => FieldData::U8(&[]),
        })
        .collect()
}

/// A checkpoint that cannot be used.
#[derive(Debug, Error)]
pub enum CheckpointError {
    #[error(transparent)]
    Dump(#[from] DumpError),
    #[error(
        "{}: no checkpoint frame ({frames} frames): this run cannot be resumed; run the scene again with \
         `--checkpoint SECONDS` (or `checkpoint = SECONDS` under [output])",
        path.display()
    )]
    None { path: PathBuf, frames: u64 },
    #[error("{}: frame {frame}: {reason}", path.display())]
    Bad { path: PathBuf, frame: u64, reason: String },
}

/// The last checkpoint frame of a dump, if any.
pub fn last_checkpoint(r: &FrameReader) -> Option<u64> {
    r.frames().iter().rev().find(|e| e.is_checkpoint()).map(|e| e.index)
}

/// The 64-bit values of the state-meta field `name` (u32 words: `layout`, then (low, high)
/// pairs, `words` in all) of checkpoint frame `frame`, whose value 0 is the frame's step.
///
/// # Errors
/// [`CheckpointError::Bad`] when the frame is not a checkpoint, the field is missing, not u32,
/// of another length or layout, or its step is not the frame header's.
pub(crate) fn meta_values(
    r: &FrameReader,
    frame: u64,
    name: &str,
    layout: u32,
    words: usize,
) -> Result<Vec<u64>, CheckpointError> {
    let bad = |reason: String| CheckpointError::Bad {
        path: r.path().to_path_buf(),
        frame,
        reason,
    };
    let e = r.frame(frame)?;
    if !e.is_checkpoint() {
        return Err(bad("not a checkpoint frame".into()));
    }
    let k = r
        .field_index(name)
        .map_err(|_| bad(format!("the dump has no field `{name}`")))?;
    let Plane::U32(w) = r.plane(frame, k, 0)? else {
        return Err(bad(format!("field `{name}` is not u32")));
    };
    if w.len() != words || w[0] != layout {
        return Err(bad(format!(
            "`{name}` has {} words of layout {}; this build reads {words} words of layout {layout}",
            w.len(),
            w.first().copied().unwrap_or(0)
        )));
    }
    let values: Vec<u64> = w[1..]
        .chunks_exact(2)
        .map(|p| p[0] as u64 | (p[1] as u64) << 32)
        .collect();
    if values[0] != e.step {
        return Err(bad(format!(
            "`{name}` says step {}, the frame header {}",
            values[0], e.step
        )));
    }
    Ok(values)
}

/// Restore `solver` (built from the same scene), the tracers and the control layer from
/// checkpoint frame `frame` of `r`. Returns the run's [`RunMeta`].
///
/// # Errors
/// [`CheckpointError::Bad`] naming the file, the frame and what does not fit; nothing is
/// changed then except on a failure inside the control restore (after the solver's).
pub fn restore(
    r: &FrameReader,
    frame: u64,
    solver: &mut LbmSolver,
    tracers: Option<&mut Tracers>,
    control: Option<&mut LbmControl>,
) -> Result<RunMeta, CheckpointError> {
    let bad = |reason: String| CheckpointError::Bad {
        path: r.path().to_path_buf(),
        frame,
        reason,
    };
    let values = meta_values(r, frame, META, LAYOUT, META_WORDS)?;
    let has = |name: &str| r.spec().fields.iter().any(|f| f.name == name);
    let plane = |name: &str, c: usize| -> Result<Option<Plane<'_>>, CheckpointError> {
        if !has(name) {
            return Ok(None);
        }
        Ok(Some(r.plane(frame, r.field_index(name)?, c)?))
    };
    let f32s = |name: &str, c: usize| -> Result<Option<&[f32]>, CheckpointError> {
        match plane(name, c)? {
            None => Ok(None),
            Some(Plane::F32(s)) => Ok(Some(s)),
            Some(_) => Err(bad(format!("field `{name}` is not f32"))),
        }
    };
    let missing = |name: &str| bad(format!("the dump has no field `{name}`"));
    let v = |k: usize| values[k];
    let meta = RunMeta {
        step: v(0),
        frame_every: v(1),
        mass0: f64::from_bits(v(2)),
        checkpoint_every: v(9),
    };
    // frames fall on whole frame intervals (the distributions' meaning follows the step's parity)
    if meta.frame_every == 0 || meta.step % meta.frame_every != 0 || meta.step > u64::MAX / 2 {
        return Err(bad(format!(
            "step {} is not a frame step of a run with a frame every {} steps",
            meta.step, meta.frame_every
        )));
    }
    if !(meta.mass0.is_finite() && meta.mass0 > 0.0) {
        return Err(bad(format!("the initial liquid mass {} is not a mass", meta.mass0)));
    }
    let Plane::U8(flags) = plane(FLAGS, 0)?.ok_or_else(|| missing(FLAGS))? else {
        return Err(bad(format!("field `{FLAGS}` is not u8")));
    };
    let df = f32s(DF, 0)?.ok_or_else(|| missing(DF))?;
    let force = match (f32s(FORCE, 0)?, f32s(FORCE, 1)?, f32s(FORCE, 2)?) {
        (Some(x), Some(y), Some(z)) => Some([x, y, z]),
        _ => None,
    };
    let state = SolverState {
        step: meta.step,
        df,
        flags,
        mass: f32s(MASS, 0)?,
        fill: f32s(FILL, 0)?,
        surface: SurfaceCounters {
            lost: f64::from_bits(v(3)),
            redistributed: f64::from_bits(v(4)),
            conversions: v(5),
        },
        force,
    };
    // Check what can fail before the solver changes: values first (a foreign or damaged writer
    // whose checksums hold), then what must fit the scene.
    let finite = |name: &str, v: &[f32]| match v.iter().position(|x| !x.is_finite()) {
        Some(i) => Err(bad(format!("`{name}` value {i} is {}, not a finite number", v[i]))),
        None => Ok(()),
    };
    finite(DF, df)?;
    for (name, plane) in [(MASS, state.mass), (FILL, state.fill)] {
        if let Some(p) = plane {
            finite(name, p)?;
        }
    }
    if let Some(i) = state.fill.and_then(|f| f.iter().position(|v| !(0.0..=1.0).contains(v))) {
        return Err(bad(format!(
            "`{FILL}` value {i} is {}, outside the fill range 0 to 1",
            state.fill.unwrap_or_default()[i]
        )));
    }
    for p in state.force.into_iter().flatten() {
        finite(FORCE, p)?;
    }
    if !(state.surface.lost.is_finite() && state.surface.redistributed.is_finite()) {
        return Err(bad(format!(
            "`{META}`: the free surface's mass counters are not finite"
        )));
    }
    let tracer_planes = match &tracers {
        Some(t) => {
            let p = (0..3)
                .map(|c| f32s(super::frames::TRACERS_FIELD, c))
                .collect::<Result<Option<Vec<_>>, _>>()?
                .ok_or_else(|| bad("the scene records tracers, the dump has no `tracers` field".into()))?;
            if p[0].len() != t.len() {
                return Err(bad(format!(
                    "the dump records {} tracers, this scene seeds {}",
                    p[0].len(),
                    t.len()
                )));
            }
            // tracers live inside the lattice (cell units)
            let n = solver.dims().size();
            for (a, plane) in p.iter().enumerate() {
                if let Some(i) = plane
                    .iter()
                    .position(|v| !(v.is_finite() && *v >= -1.0 && *v <= n[a] as f32 + 1.0))
                {
                    return Err(bad(format!(
                        "tracer {i} has coordinate {} along axis {a}, outside the lattice (0 to {} cells)",
                        plane[i], n[a]
                    )));
                }
            }
            Some(p)
        }
        None => None,
    };
    let held = match &control {
        Some(c) => {
            let active = match plane(CONTROL_ACTIVE, 0)? {
                Some(Plane::U32(s)) => s,
                _ => {
                    return Err(bad(format!(
                        "the scene has control, the dump no u32 field `{CONTROL_ACTIVE}`"
                    )))
                }
            };
            let forced = match plane(CONTROL_FORCED, 0)? {
                Some(Plane::U8(s)) => s,
                _ => {
                    return Err(bad(format!(
                        "the scene has control, the dump no u8 field `{CONTROL_FORCED}`"
                    )))
                }
            };
            if forced.len() != c.block_count() {
                return Err(bad(format!(
                    "the control state has {} blocks, this lattice {}",
                    forced.len(),
                    c.block_count()
                )));
            }
            Some(HeldState {
                active,
                forced,
                updates: v(6),
                high_pass_energy: f64::from_bits(v(7)),
                high_pass_energy_mean: f64::from_bits(v(8)),
            })
        }
        None if has(CONTROL_ACTIVE) => {
            return Err(bad("the dump holds control state, this scene has no control".into()))
        }
        None => None,
    };
    let open = match plane(OPEN, 0)? {
        Some(Plane::U32(w)) => Some(w),
        Some(_) => return Err(bad(format!("field `{OPEN}` is not u32"))),
        None if solver.open_cells() > 0 => {
            return Err(bad(format!(
                "the scene has inflow or outflow cells, the dump no field `{OPEN}` (their mass counts)"
            )))
        }
        None => None,
    };
    if let Some(w) = open {
        // checked before anything changes
        solver.check_open_counts(w).map_err(bad)?;
    }
    solver.restore(&state).map_err(|e: RestoreError| bad(e.to_string()))?;
    if let Some(w) = open {
        solver.restore_open_counts(w).map_err(bad)?;
    }
    if let (Some(t), Some(p)) = (tracers, tracer_planes) {
        t.x.copy_from_slice(p[0]);
        t.y.copy_from_slice(p[1]);
        t.z.copy_from_slice(p[2]);
    }
    if let (Some(c), Some(h)) = (control, held) {
        c.restore_held(&h).map_err(bad)?;
    }
    Ok(meta)
}
