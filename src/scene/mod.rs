//! Scenes: what a run simulates — built in ([`builtin`]) or read from a
//! TOML scene file ([`file`] for the lattice, [`sph_file`] for SPH; assembled
//! by [`assemble`] and [`assemble_sph`]); parameter sweeps over a scene file
//! ([`sweep`]).

pub mod assemble;
pub mod assemble_sph;
pub mod builtin;
mod control_sets;
pub mod dam_break;
mod exact;
pub mod file;
mod file_control;
mod file_units;
mod read;
pub use read::read_text;
pub mod sph_file;
pub mod sweep;
pub mod t_junction;
pub mod turning_block;

pub use assemble_sph::{Pressure, SphWorld};
pub use builtin::{BuiltinScene, Cavity};
pub use dam_break::DamBreak;
pub use file::{Scene, SceneError};
pub use sph_file::{AnyScene, SphScene};
pub use sweep::{Sweep, SweepError, SweepRun, SweepValue};
pub use t_junction::TJunction;
