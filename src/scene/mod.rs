//! Scenes: what a run simulates — built in ([`builtin`]) or read from a
//! TOML scene file ([`file`], assembled by [`assemble`]); parameter sweeps
//! over a scene file ([`sweep`]).

pub mod assemble;
pub mod builtin;
pub mod dam_break;
pub mod file;
pub mod sweep;
pub mod t_junction;

pub use builtin::{BuiltinScene, Cavity};
pub use dam_break::DamBreak;
pub use file::{Scene, SceneError};
pub use sweep::{Sweep, SweepError, SweepRun, SweepValue};
pub use t_junction::TJunction;
