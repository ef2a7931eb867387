//! Scenes: what a run simulates. Until scene files land, the scenes are
//! built in ([`builtin`]).

pub mod builtin;
pub mod dam_break;

pub use builtin::{BuiltinScene, Cavity};
pub use dam_break::DamBreak;
