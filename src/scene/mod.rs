//! Scenes: what a run simulates. Until scene files land, the scenes are
//! built in ([`builtin`]).

pub mod builtin;
pub mod dam_break;
pub mod t_junction;

pub use builtin::{BuiltinScene, Cavity};
pub use dam_break::DamBreak;
pub use t_junction::TJunction;
