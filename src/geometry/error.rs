//! [`MeshError`]: what went wrong reading or writing a mesh file, with the
//! file, the place (line, or byte offset in binary files) and what to change.

use super::mesh::MeshDefect;
use thiserror::Error;

/// A mesh file could not be read, parsed or written.
///
/// Every message starts with the file name and, where it applies, the line
/// (`mesh.obj:12:`) or byte offset (`mesh.stl: byte 84:`) of the problem.
#[derive(Debug, Error)]
pub enum MeshError {
    /// The operating system refused to open, read or write the file.
    #[error("{file}: {source}; check that the path exists and is readable (or writable)")]
    Io {
        file: String,
        #[source]
        source: std::io::Error,
    },
    /// A text line that does not follow the format.
    #[error("{file}:{line}: {what}")]
    Syntax { file: String, line: usize, what: String },
    /// A face refers to a vertex that is not (yet) defined.
    #[error(
        "{file}:{line}: face refers to vertex {index} but only {count} vertices are defined{}; \
         fix the index or define the vertex before the face",
        if *.index < 0 { " before this line" } else { "" }
    )]
    IndexOutOfRange {
        file: String,
        line: usize,
        index: i64,
        count: usize,
    },
    /// A binary file whose bytes do not follow the format (truncated, wrong
    /// triangle count, non-finite number).
    #[error("{file}: byte {offset}: {what}")]
    Binary { file: String, offset: u64, what: String },
    /// The file parsed but holds no triangle.
    #[error("{file}: no triangles found; {hint}")]
    Empty { file: String, hint: &'static str },
    /// The file name does not say which format it is.
    #[error("{file}: unknown mesh format; name the file .obj, .stl or .ply")]
    UnknownFormat { file: String },
    /// The mesh read from the file fails validation (e.g. it is open where a
    /// closed mesh is needed).
    #[error("{file}: {defect}")]
    Defect { file: String, defect: MeshDefect },
}

impl MeshError {
    pub(crate) fn io(file: &str, source: std::io::Error) -> Self {
        MeshError::Io {
            file: file.to_owned(),
            source,
        }
    }
}
