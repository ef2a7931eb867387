//! The command-line front end: one file per command family.

pub mod batch;
pub mod caution;
pub mod progress;
pub mod render;
pub mod replay;
pub mod resume;
pub mod resume_dump;
pub mod resume_sph;
pub mod run;
pub mod run_sph;
pub mod summary;
