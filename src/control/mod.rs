//! Fluid control (paper §3): control particles and their sources.

pub mod recorded;
