//! The dump a `run --resume` continues, for LBM and SPH runs alike: DIR/run.dfd opened with its
//! intact prefix ([`FrameReader::recover`]), checked to be this scene's, and the checkpoint frame
//! to continue from.
//!
//! A dump whose tail is damaged (a frame cut short, a failed checksum, frames the header records
//! but the file lacks: a copy cut short, a power loss while frames after the last synced
//! checkpoint were being written) resumes from the last checkpoint before the damage: the frames
//! up to it are kept, every later one, intact or not, is cut and simulated again, and
//! [`Tail::lines`] says what was damaged and what was dropped. The dump is refused, and left as it
//! is, when no frame before the damage is a checkpoint, when its file header is damaged (nothing
//! in the file can be trusted then), and when it was written by another scene.

use anyhow::Result;
use detailflow::io::checkpoint::{self, CheckpointError};
use detailflow::io::dump::{DumpError, FrameReader};
use std::path::Path;

/// DIR/run.dfd for a resume: its intact prefix, when it exists, its header is sound and it was
/// written by the scene of `hash`. Damage after the header is kept in the reader's `damage()`
/// for [`checkpoint`] to judge.
///
/// # Errors
/// A message saying which of these fails and what to do instead.
pub fn open_dump(dir: &Path, hash: u64) -> Result<FrameReader> {
    let path = dir.join("run.dfd");
    let refuse = |why: String| anyhow::anyhow!("cannot resume from {}: {why}", path.display());
    if !path.is_file() {
        return Err(refuse(format!(
            "there is no dump in {}: run the scene first with `--out {} --checkpoint SECONDS`",
            dir.display(),
            dir.display()
        )));
    }
    let reader = FrameReader::recover(&path).map_err(|e| {
        let why = match e {
            DumpError::BadHeader { .. } => "the dump's file header is damaged, so no frame in it can be trusted",
            _ => "this file cannot be continued",
        };
        refuse(format!(
            "{e}; {why} and nothing was changed: run the scene again without --resume (it writes the dump \
             anew), or choose another --out folder"
        ))
    })?;
    let found = reader.spec().scene_hash;
    if found != hash {
        return Err(refuse(format!(
            "the dump was written by another scene or another version of the scene file (scene hash {found:016x}, \
             this scene {hash:016x}); run without --resume or choose another --out folder"
        )));
    }
    Ok(reader)
}

/// The checkpoint frame a resume continues from: the last checkpoint among the intact frames.
///
/// # Errors
/// With damage and no checkpoint before it: the damage and what to do, the dump left as it is;
/// without damage and no checkpoint at all: [`CheckpointError::None`].
pub fn checkpoint(reader: &FrameReader) -> Result<u64> {
    if let Some(k) = checkpoint::last_checkpoint(reader) {
        return Ok(k);
    }
    match reader.damage() {
        Some(damage) => Err(anyhow::anyhow!(
            "cannot resume from {}: {damage}; no intact frame before the damage is a checkpoint, so there is \
             nothing to continue from and the dump was left as it is: run the scene again without --resume (it \
             writes the dump anew), with --checkpoint SECONDS to be able to resume it",
            reader.path().display()
        )),
        None => Err(CheckpointError::None {
            path: reader.path().to_path_buf(),
            frames: reader.frames().len() as u64,
        }
        .into()),
    }
}

/// What a dump holds after the frames a resume keeps, taken before its reader is dropped.
pub struct Tail {
    /// Intact frames of the dump (frames `0..intact`).
    pub intact: u64,
    /// The reader's account of the damage after them.
    pub damage: Option<String>,
}

impl Tail {
    pub fn of(reader: &FrameReader) -> Self {
        Self {
            intact: reader.frames().len() as u64,
            damage: reader.damage().map(|d| d.to_string()),
        }
    }

    /// The lines `run` prints on resuming `path` from checkpoint frame `k` (solver step `step`,
    /// simulated time `time`) with frames `0..keep` kept.
    pub fn lines(&self, path: &Path, k: u64, step: u64, time: f64, keep: u64) -> Vec<String> {
        let from = format!(
            "resuming       {} from checkpoint frame {k} (step {step}, t = {time:.4} s)",
            path.display()
        );
        let Some(damage) = &self.damage else {
            return vec![format!("{from}; {} later frame(s) dropped", self.intact - keep)];
        };
        let intact = match self.intact - keep {
            0 => String::new(),
            1 => format!("frame {keep} (intact) and "),
            _ => format!("frames {keep}–{} (intact) and ", self.intact - 1),
        };
        vec![
            format!("damaged        {damage}"),
            format!(
                "{from}, the last checkpoint before the damage; dropped, to be simulated again: {intact}the damaged \
                 frame {} with anything after it",
                self.intact
            ),
        ]
    }
}
