//! Input and output: frame dumps ([`dump`]) and the small JSON writer behind
//! the machine-readable outputs (`bench --json`, `summary.json`, `inspect --json`).
//! Mesh input and exporters land here with their issues.

pub mod dump;
pub mod json;
