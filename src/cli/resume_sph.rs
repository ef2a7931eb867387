//! `run SCENE.toml --checkpoint SECONDS` and `run --resume` for SPH scenes: opening the frame
//! dump of an SPH run, fresh (frame 0) or continued after its last checkpoint frame
//! ([`detailflow::io::sph_checkpoint`]; of a dump damaged after it, the last intact one:
//! [`super::resume_dump`]).
//!
//! SPH frames fall on simulated times (the time step adapts), so checkpoints are counted in
//! frames: every `round(SECONDS · fps)`-th frame, and the last step of the run (a frame written
//! there, or else an extra checkpoint frame that a resume drops again, so a resumed run writes
//! the frames of an uninterrupted one).

use super::resume::Checkpointing;
use super::resume_dump::{self, Tail};
use anyhow::{bail, Context, Result};
use detailflow::io::sph_checkpoint::{self, RunState};
use detailflow::io::sph_frames::{SphFrames, SphLayout};
use detailflow::par::Par;
use detailflow::scene::SphWorld;
use detailflow::sph::PressureSolver;
use std::path::Path;

/// The frame dump of an SPH run, ready for the step loop.
pub struct Opened {
    pub frames: SphFrames,
    /// The run loop's state: fresh, or as the checkpoint left it.
    pub run: RunState,
    /// Simulated seconds between frames.
    pub frame_dt: f64,
    /// The checkpoint resumed from lay between two frame times and was dropped: the run must
    /// end on a checkpoint again even if it takes no step.
    pub dropped_end: bool,
}

/// Frames per checkpoint for `seconds` at `fps` frames per second.
pub fn checkpoint_frames(seconds: f64, fps: f64) -> Result<u64> {
    if !(seconds.is_finite() && seconds > 0.0) {
        bail!("--checkpoint must be a positive time in s, got {seconds}");
    }
    Ok((seconds * fps).round().max(1.0) as u64)
}

/// Create DIR/run.dfd and write frame 0, or with `ck.resume` restore the world from the dump's
/// last checkpoint and cut the frames after it. `fresh` is the run state of a new run.
#[allow(clippy::too_many_arguments)]
pub fn open<P: PressureSolver>(
    dir: &Path,
    hash: u64,
    world: &mut SphWorld<P>,
    ck: Checkpointing,
    fps: f64,
    fresh: RunState,
    par: &Par,
    scene: &Path,
) -> Result<Opened> {
    let path = dir.join("run.dfd");
    let mut layout = SphLayout {
        control: world.control.is_some(),
        checkpoints: fresh.checkpoint_frames > 0,
    };
    if !ck.resume {
        let mut frames = SphFrames::create_with(&path, &world.sph, hash, 1, layout)
            .with_context(|| format!("cannot create the frame dump {}", path.display()))?;
        // frame 0 with the initial densities
        world
            .sph
            .update_neighbours(par)
            .map_err(|e| anyhow::anyhow!("{}: {e}", scene.display()))?;
        world.sph.update_densities(par);
        super::run_sph::check_finite(&world.sph).map_err(anyhow::Error::msg)?;
        frames
            .write(&world.sph)
            .with_context(|| format!("cannot write {}", path.display()))?;
        return Ok(Opened {
            frames,
            run: fresh,
            frame_dt: 1.0 / fps,
            dropped_end: false,
        });
    }
    let refuse = |why: String| anyhow::anyhow!("cannot resume from {}: {why}", path.display());
    let reader = resume_dump::open_dump(dir, hash)?;
    layout.checkpoints = true;
    let expected = SphFrames::spec(&world.sph, hash, layout);
    if reader.spec().fields != expected.fields {
        let names = |f: &[detailflow::io::dump::FieldSpec]| f.iter().map(|f| f.name.clone()).collect::<Vec<_>>();
        return Err(refuse(format!(
            "its fields [{}] are not those this run writes [{}] (written without --checkpoint); run the scene \
             again with --checkpoint SECONDS",
            names(&reader.spec().fields).join(", "),
            names(&expected.fields).join(", ")
        )));
    }
    let k = resume_dump::checkpoint(&reader)?;
    let mut run = sph_checkpoint::restore(&reader, k, &mut world.sph, world.control.as_mut())?;
    let frame_dt = run.frame_dt;
    let asked = 1.0 / fps;
    if !ck.default_frames && (asked - frame_dt).abs() > 1e-9 * frame_dt {
        bail!(
            "cannot resume from {}: the dump has a frame every {frame_dt} s, this run asks for one every {asked} s; \
             pass the --fps the dump was written with ({})",
            path.display(),
            1.0 / frame_dt
        );
    }
    let entry = reader.frame(k)?;
    let time = entry.time;
    // a checkpoint between two frame times is not a frame of the uninterrupted run: drop it
    let dropped_end = run.between_frames;
    let (keep, end) = if run.between_frames {
        (k, entry.offset)
    } else {
        (k + 1, entry.offset + entry.len)
    };
    run.between_frames = false;
    let tail = Tail::of(&reader);
    drop(reader);
    let frames = SphFrames::reopen(&path, expected, &world.sph, layout, keep, end)
        .with_context(|| format!("cannot reopen {} for appending", path.display()))?;
    for line in tail.lines(&path, k, world.sph.steps(), time, keep) {
        println!("{line}");
    }
    Ok(Opened {
        frames,
        run,
        frame_dt,
        dropped_end,
    })
}
