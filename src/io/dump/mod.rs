//! Frame dumps: one append-only, memory-mapped `.dfd` file per run.
//!
//! * [`format`] — the byte layout (`Pod` headers, field table, frame blocks);
//! * [`FrameWriter`] — appends checksummed frames; a killed run leaves every finished frame readable;
//! * [`FrameReader`] — validates everything, then hands out zero-copy planes;
//! * [`inspect`] — the `detailflow inspect` tool (listing, statistics, one field as JSON or CSV);
//! * [`demo`] — a synthetic dump for tests and benchmarks.
//!
//! ```
//! use detailflow::io::dump::{DumpSpec, FieldData, FrameReader, FrameWriter};
//!
//! let path = std::env::temp_dir().join(format!("doc-{}.dfd", std::process::id()));
//! let cells = 4 * 3 * 2;
//! let spec = DumpSpec::lbm_standard(0xC0FFEE, [4, 3, 2]);
//! let mut w = FrameWriter::create(&path, spec).unwrap();
//! let rho = vec![1.0f32; cells];
//! let u = vec![0.0f32; 3 * cells];
//! let flags = vec![0u8; cells];
//! w.append(0.04, 48, &[FieldData::F32(&rho), FieldData::F32(&u), FieldData::U8(&flags)]).unwrap();
//! w.finish().unwrap();
//!
//! let r = FrameReader::open(&path).unwrap();
//! assert_eq!(r.frames().len(), 1);
//! assert_eq!(r.f32(0, "density", 0).unwrap(), &rho[..]);
//! # std::fs::remove_file(&path).ok();
//! ```

mod checksum;
pub mod demo;
mod error;
pub mod format;
pub mod inspect;
mod reader;
mod slot;
mod writer;

pub use checksum::{xxh64, Xxh64};
pub use error::{DumpError, Intact};
pub use format::{DumpSpec, ElemType, FieldCount, FieldSpec, SolverKind};
pub use reader::{FrameEntry, FrameReader, Plane};
pub use slot::FrameSlot;
pub use writer::{FieldData, FrameInfo, FrameWriter};
