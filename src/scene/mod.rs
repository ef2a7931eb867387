//! Scenes: what a run simulates. Until scene files land, the scenes are
//! built in ([`builtin`]).

pub mod builtin;

pub use builtin::{BuiltinScene, Cavity};
