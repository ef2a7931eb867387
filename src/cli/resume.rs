//! `run --checkpoint SECONDS` and `run --resume`: opening the frame dump of an LBM run, fresh
//! or continued after its last checkpoint frame (of a dump damaged after it, the last intact one:
//! [`super::resume_dump`]).

use super::resume_dump::{self, Tail};
use anyhow::{bail, Context, Result};
use detailflow::control::LbmControl;
use detailflow::io::checkpoint::{self, RunMeta};
use detailflow::io::frames::{FramesLayout, LbmFrames};
use detailflow::lbm::{LatticeUnits, LbmSolver, Tracers};
use detailflow::scene::builtin::Prepared;
use std::path::Path;

/// The checkpoint options of one run.
#[derive(Clone, Copy, Debug, Default)]
pub struct Checkpointing {
    /// Simulated seconds between checkpoint frames (`--checkpoint`; else the scene's
    /// `output.checkpoint`; else none, or on resume the interval the dump was written with).
    pub every: Option<f64>,
    /// Continue DIR/run.dfd after its last checkpoint.
    pub resume: bool,
    /// The frame interval is the default one (no `--fps`, none in the scene): on resume, the
    /// dump's own interval is used.
    pub default_frames: bool,
}

/// The frame dump of a run, ready for the step loop.
pub struct Opened {
    pub frames: LbmFrames,
    /// First step the loop runs (1 for a fresh run).
    pub first_step: u64,
    /// Liquid mass at the start of the run.
    pub mass0: f64,
    /// Steps between checkpoint frames (a multiple of the frame interval), if any.
    pub checkpoint_every: Option<u64>,
    /// Steps between frames.
    pub every: u64,
}

/// The scene's identity in the dump header: its description and, for a scene file, its bytes,
/// so a dump of another scene (or of an edited scene file) is refused on resume.
pub fn scene_hash(prepared: &Prepared, units: &LatticeUnits) -> Result<u64> {
    let describe = prepared.describe(units);
    Ok(match prepared.file() {
        Some(path) => file_hash(&describe, path)?,
        None => detailflow::io::dump::xxh64(describe.as_bytes()),
    })
}

/// The hash of a scene file's run: its description, with the path as written replaced by the
/// canonical one (so `./s.toml` and `s.toml` are one scene), and the file's bytes.
pub fn file_hash(describe: &str, path: &Path) -> Result<u64> {
    let canonical = std::fs::canonicalize(path).with_context(|| format!("cannot read {}", path.display()))?;
    let mut bytes = describe
        .replacen(&path.display().to_string(), &canonical.display().to_string(), 1)
        .into_bytes();
    bytes.extend(std::fs::read(path).with_context(|| format!("cannot read {}", path.display()))?);
    Ok(detailflow::io::dump::xxh64(&bytes))
}

/// Steps between checkpoints for `seconds`, rounded to whole frames of `every` steps.
fn checkpoint_steps(seconds: f64, every: u64, dt: f64) -> Result<u64> {
    if !(seconds.is_finite() && seconds > 0.0) {
        bail!("--checkpoint must be a positive time in s, got {seconds}");
    }
    let frames = (seconds / (every as f64 * dt)).round().max(1.0);
    Ok(every * frames as u64)
}

/// Create DIR/run.dfd and write frame 0, or with `ck.resume` restore the solver, tracers and
/// control from the dump's last checkpoint and cut the frames after it.
#[allow(clippy::too_many_arguments)]
pub fn open(
    dir: &Path,
    prepared: &Prepared,
    units: &LatticeUnits,
    solver: &mut LbmSolver,
    tracers: Option<&mut Tracers>,
    control: Option<&mut LbmControl>,
    every: u64,
    ck: Checkpointing,
) -> Result<Opened> {
    let path = dir.join("run.dfd");
    let hash = scene_hash(prepared, units)?;
    let mut ck_steps = ck.every.map(|s| checkpoint_steps(s, every, units.dt)).transpose()?;
    let mut layout = FramesLayout {
        tracers: tracers.as_ref().map(|t| t.len()),
        checkpoints: ck_steps.is_some(),
        control: control.is_some(),
    };
    if !ck.resume {
        let mut frames = LbmFrames::create_with(&path, solver, hash, every, layout)
            .with_context(|| format!("cannot create the frame dump {}", path.display()))?;
        frames
            .write(solver, tracers.as_deref(), 0.0)
            .with_context(|| format!("cannot write {}", path.display()))?;
        return Ok(Opened {
            frames,
            first_step: 1,
            mass0: solver.total_mass(),
            checkpoint_every: ck_steps,
            every,
        });
    }
    let refuse = |why: String| anyhow::anyhow!("cannot resume from {}: {why}", path.display());
    let reader = resume_dump::open_dump(dir, hash)?;
    layout.checkpoints = true;
    let expected = LbmFrames::spec(solver, hash, layout);
    if reader.spec().fields != expected.fields {
        let names = |f: &[detailflow::io::dump::FieldSpec]| f.iter().map(|f| f.name.clone()).collect::<Vec<_>>();
        let has = |f: &[detailflow::io::dump::FieldSpec]| f.iter().any(|f| f.name == checkpoint::OPEN);
        let why = if has(&expected.fields) && !has(&reader.spec().fields) {
            "written by an earlier build, whose checkpoints lack the inflow and outflow mass counts"
        } else {
            "written without --checkpoint, or with other tracers or control"
        };
        return Err(refuse(format!(
            "its fields [{}] are not those this run writes [{}] ({why}); run the scene again with \
             --checkpoint SECONDS",
            names(&reader.spec().fields).join(", "),
            names(&expected.fields).join(", ")
        )));
    }
    let k = resume_dump::checkpoint(&reader)?;
    let meta: RunMeta = checkpoint::restore(&reader, k, solver, tracers, control)?;
    let every = if ck.default_frames { meta.frame_every } else { every };
    ck_steps = ck.every.map(|s| checkpoint_steps(s, every, units.dt)).transpose()?;
    if meta.frame_every != every {
        bail!(
            "cannot resume from {}: the dump has a frame every {} steps, this run asks for one every {every} \
             steps; pass the --fps the dump was written with",
            path.display(),
            meta.frame_every
        );
    }
    let entry = reader.frame(k)?;
    let end = entry.offset + entry.len;
    let time = entry.time;
    let tail = Tail::of(&reader);
    drop(reader);
    ck_steps = ck_steps.or((meta.checkpoint_every > 0).then_some(meta.checkpoint_every));
    let frames = LbmFrames::reopen(&path, solver, hash, every, layout, k + 1, end)
        .with_context(|| format!("cannot reopen {} for appending", path.display()))?;
    for line in tail.lines(&path, k, meta.step, time, k + 1) {
        println!("{line}");
    }
    Ok(Opened {
        frames,
        first_step: meta.step + 1,
        mass0: meta.mass0,
        checkpoint_every: ck_steps,
        every,
    })
}
