//! What can go wrong with a frame dump. Every variant about a file names it;
//! every variant about a damaged frame says which frames are still intact.

use std::fmt;
use std::path::PathBuf;
use thiserror::Error;

/// "frames 0–6 are intact", "frame 0 is intact", "no frame is intact".
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Intact(pub u64);

impl fmt::Display for Intact {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.0 {
            0 => f.write_str("no frame is intact"),
            1 => f.write_str("frame 0 is intact"),
            n => write!(f, "frames 0–{} are intact", n - 1),
        }
    }
}

/// A frame-dump error.
#[derive(Debug, Error)]
pub enum DumpError {
    #[error("{}: cannot {op}: {source}", path.display())]
    Io {
        path: PathBuf,
        op: &'static str,
        #[source]
        source: std::io::Error,
    },
    #[error("{}: not a detailflow frame dump (starts with {found:02x?}, expected \"DFLWDUMP\")", path.display())]
    Foreign { path: PathBuf, found: Vec<u8> },
    #[error(
        "{}: written in frame-dump format version {found}; this build reads versions 1 to {supported}: \
         use a newer detailflow",
        path.display()
    )]
    UnsupportedVersion { path: PathBuf, found: u32, supported: u32 },
    #[error("{}: bad file header: {reason}", path.display())]
    BadHeader { path: PathBuf, reason: String },
    #[error("invalid dump layout: {0}")]
    BadSpec(String),
    /// The file ends at `file_len`, before the `frame_end` the frame needs.
    #[error("{}: frame {frame} is truncated (ends at byte {file_len} of {frame_end}); {intact}", path.display())]
    Truncated {
        path: PathBuf,
        frame: u64,
        file_len: u64,
        frame_end: u64,
        intact: Intact,
    },
    #[error("{}: frame {frame} at byte {offset} is corrupt: {reason}; {intact}", path.display())]
    Corrupt {
        path: PathBuf,
        frame: u64,
        offset: u64,
        reason: String,
        intact: Intact,
    },
    #[error(
        "{}: the header records {hint} frames but only {found} are present (file cut short?); {intact}",
        path.display(),
        intact = Intact(*found)
    )]
    MissingFrames { path: PathBuf, hint: u64, found: u64 },
    #[error("field `{field}`: {reason}")]
    FieldMismatch { field: String, reason: String },
    #[error("{}: frame {frame} does not exist ({count} frames)", path.display())]
    NoSuchFrame { path: PathBuf, frame: u64, count: u64 },
    #[error("{}: no field `{field}`; fields: {available}", path.display())]
    NoSuchField {
        path: PathBuf,
        field: String,
        available: String,
    },
    #[error("{}: frame is {len} bytes, larger than this machine can map", path.display())]
    TooLarge { path: PathBuf, len: u64 },
    /// Writing a report (e.g. `inspect` to a closed pipe). The cause is part of the message, not
    /// a source, so a report of the error chain states it once.
    #[error("cannot write output: {0}")]
    Output(std::io::Error),
}

impl From<std::io::Error> for DumpError {
    fn from(e: std::io::Error) -> Self {
        DumpError::Output(e)
    }
}

impl DumpError {
    pub(crate) fn io(path: &std::path::Path, op: &'static str, source: std::io::Error) -> Self {
        DumpError::Io {
            path: path.to_path_buf(),
            op,
            source,
        }
    }

    /// For damage found while scanning frames: how many frames before it are intact.
    pub fn intact_frames(&self) -> Option<u64> {
        match self {
            DumpError::Truncated { intact, .. } | DumpError::Corrupt { intact, .. } => Some(intact.0),
            DumpError::MissingFrames { found, .. } => Some(*found),
            _ => None,
        }
    }
}
