//! Pieces of `summary.json` that the lattice and the SPH runs share.

use anyhow::{Context, Result};
use detailflow::control::{ControlConfig, ControlStats};
use detailflow::io::json::Json;
use std::path::Path;

/// The `control` record: mode, particles, updates, coverage and high-pass energy;
/// `elements` names what the control touched (`controlled_cells`, `controlled_particles`).
pub fn control_record(config: &ControlConfig, st: &ControlStats, bytes: usize, elements: &str) -> Json {
    Json::obj()
        .with("mode", config.mode.name())
        .with("particles", st.particles)
        .with("updates", st.updates)
        .with("interval", config.interval)
        .with("covered_share", st.covered_share)
        .with("mean_coverage", st.mean_coverage)
        .with("high_pass_energy", st.high_pass_energy)
        .with("high_pass_energy_mean", st.high_pass_energy_mean)
        .with(elements, st.controlled_elements)
        .with("bytes", bytes)
}

/// Write `DIR/summary.json` and say so.
pub fn write_summary(dir: &Path, summary: &Json) -> Result<()> {
    let path = dir.join("summary.json");
    std::fs::write(&path, format!("{summary}\n")).with_context(|| format!("cannot write {}", path.display()))?;
    println!("wrote          {}", path.display());
    Ok(())
}
