//! Input and output. For now: the small JSON writer behind the
//! machine-readable outputs (`bench --json`, `summary.json`). Frame dumps,
//! mesh input and exporters land here with their issues.

pub mod json;
