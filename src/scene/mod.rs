//! Scenes: what a run simulates — built in ([`builtin`]) or read from a
//! TOML scene file ([`file`], assembled by [`assemble`]).

pub mod assemble;
pub mod builtin;
pub mod dam_break;
pub mod file;
pub mod t_junction;

pub use builtin::{BuiltinScene, Cavity};
pub use dam_break::DamBreak;
pub use file::{Scene, SceneError};
pub use t_junction::TJunction;
