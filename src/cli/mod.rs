//! The command-line front end: one file per command family.

pub mod batch;
pub mod progress;
pub mod replay;
pub mod resume;
pub mod run;
