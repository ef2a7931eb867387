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

/// The summary's frames line: `total` frames in the dump, `during` of them written during the
/// run's steps in `seconds` (with the state check before each), `wall` the seconds of the step
/// loop, `split` the fields and dump seconds of those same frames (lattice runs), `resumed` when
/// the frames before the loop were kept from a resumed dump (else they are frame 0, written before
/// the first step). With none during the run there is no time or share to give.
pub fn frames_line(total: u64, during: u64, seconds: f64, wall: f64, split: Option<[f64; 2]>, resumed: bool) -> String {
    let before = total.saturating_sub(during);
    let before = match (resumed, during) {
        (true, _) => format!("{before} kept from before the resume"),
        (false, 0) => "frame 0, written before the first step".to_string(),
        (false, _) => "frame 0 before the first step".to_string(),
    };
    if during == 0 {
        return format!("frames         {total}: {before}; none during the run");
    }
    let split = split.map_or(String::new(), |[f, d]| format!("; fields {f:.3} s, dump {d:.3} s"));
    format!(
        "frames         {total}: {during} during the run, {seconds:.3} s ({:.2} % of it{split}), and {before}",
        100.0 * seconds / wall.max(1e-9)
    )
}

/// Write `DIR/summary.json` and say so.
pub fn write_summary(dir: &Path, summary: &Json) -> Result<()> {
    let path = dir.join("summary.json");
    std::fs::write(&path, format!("{summary}\n")).with_context(|| format!("cannot write {}", path.display()))?;
    println!("wrote          {}", path.display());
    Ok(())
}
