//! `detailflow batch`: several scenes in turn, one result row each.

use super::run::{run, RunRow};
use anyhow::{bail, Context, Result};
use detailflow::io::json::Json;
use std::path::PathBuf;

/// `detailflow batch`: every scene in turn, each into its own folder; a
/// failed scene is reported and the others still run.
pub fn batch(scenes: &[String], out: PathBuf, threads: usize, until: Option<f64>, fps: Option<f64>) -> Result<()> {
    if scenes.is_empty() {
        bail!("batch: give at least one scene file or built-in scene name");
    }
    std::fs::create_dir_all(&out).with_context(|| format!("cannot create output folder {}", out.display()))?;
    let mut rows: Vec<(String, Result<RunRow, String>)> = Vec::new();
    for (k, scene) in scenes.iter().enumerate() {
        let stem = std::path::Path::new(scene)
            .file_stem()
            .and_then(|s| s.to_str())
            .unwrap_or("scene")
            .to_string();
        let dir = out.join(format!("{:02}_{stem}", k + 1));
        eprintln!("== batch {}/{}: {scene} -> {}", k + 1, scenes.len(), dir.display());
        let r = run(scene, Some(dir), fps, threads, until, None, 100.0, None).map_err(|e| format!("{e:#}"));
        if let Err(e) = &r {
            eprintln!("   failed: {e}");
        }
        rows.push((scene.clone(), r));
    }
    println!();
    println!(
        "{:<40} {:<10} {:>8} {:>9} {:>8} {:>9} {:>11} {:>7}",
        "scene", "outcome", "steps", "wall s", "rate", "control", "mass drift", "frames"
    );
    let mut records = Vec::new();
    let mut failed = 0;
    for (scene, r) in &rows {
        match r {
            Ok(row) => {
                let short = if row.outcome == "completed" {
                    "completed"
                } else {
                    "stopped"
                };
                failed += usize::from(row.outcome != "completed");
                // the rate column: MLUPS (LBM) or M particle-steps/s (SPH, "Mps")
                let unit = if row.solver == "sph" { "Mps" } else { "" };
                println!(
                    "{:<40} {:<10} {:>8} {:>9.2} {:>5.1}{unit:<3} {:>8.2}% {:>11.2e} {:>7}",
                    scene,
                    short,
                    row.steps,
                    row.wall,
                    row.rate,
                    100.0 * row.control_share,
                    row.mass_drift,
                    row.frames
                );
                let mut rec = Json::obj()
                    .with("scene", scene.as_str())
                    .with("name", row.scene.as_str())
                    .with("solver", row.solver)
                    .with("outcome", row.outcome.as_str())
                    .with("steps", row.steps)
                    .with("wall_seconds", row.wall);
                if row.solver == "sph" {
                    rec.set("particle_steps_per_s", row.rate * 1e6);
                } else {
                    rec.set("mlups", row.rate);
                }
                rec.set("control_share", row.control_share);
                rec.set("mass_drift", row.mass_drift);
                if row.solver == "sph" {
                    rec.set("bytes_per_particle", row.bytes_per_element);
                } else {
                    rec.set("bytes_per_cell", row.bytes_per_element);
                }
                rec.set("frames", row.frames);
                records.push(rec);
            }
            Err(e) => {
                failed += 1;
                println!("{scene:<40} {:<10} {e}", "failed");
                records.push(
                    Json::obj()
                        .with("scene", scene.as_str())
                        .with("outcome", format!("failed: {e}").as_str()),
                );
            }
        }
    }
    let path = out.join("batch.json");
    std::fs::write(&path, format!("{}\n", Json::Arr(records)))
        .with_context(|| format!("cannot write {}", path.display()))?;
    println!("wrote {}", path.display());
    if failed > 0 {
        bail!("{failed} of {} scene(s) did not complete", rows.len());
    }
    Ok(())
}
