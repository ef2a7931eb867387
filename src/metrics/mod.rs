//! Stage timers (the per-stage table every run reports) and error norms.

pub mod norms;
pub mod timers;

pub use norms::{l2_relative, linf};
pub use timers::{Stage, StageTimers};
