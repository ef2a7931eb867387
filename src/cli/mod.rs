//! The command-line front end: one file per command family.

pub mod batch;
pub mod progress;
pub mod replay;
pub mod run;
pub mod run_sph;
