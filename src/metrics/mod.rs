//! Stage timers (the per-stage table every run reports), error norms and the
//! surge front of a spreading liquid.

pub mod front;
pub mod norms;
pub mod timers;

pub use front::column_front;
pub use norms::{l2_relative, linf};
pub use timers::{Stage, StageTimers};
