//! `detailflow batch`: several scenes in turn, or the combinations of a
//! parameter sweep, one result row each.

use super::run::{run, RunRow};
use anyhow::{bail, Context, Result};
use detailflow::io::json::Json;
use detailflow::scene::builtin::{check_fps, check_until, Prepared};
use detailflow::scene::{AnyScene, BuiltinScene, Sweep, SweepValue};
use std::path::{Path, PathBuf};

/// One run of a batch: what the table calls it, the folder name, the scene
/// to run (a file or a built-in name) and the swept values.
struct Entry {
    label: String,
    stem: String,
    /// A sweep's resolved scene text, written into the run folder first.
    text: Option<String>,
    scene: String,
    values: Vec<SweepValue>,
}

/// `detailflow batch`: every scene in turn (or every combination of
/// `sweep`), each into its own folder; a failed run is reported and the
/// others still run.
pub fn batch(
    scenes: &[String],
    sweep: Option<&Path>,
    out: PathBuf,
    threads: usize,
    until: Option<f64>,
    fps: Option<f64>,
) -> Result<()> {
    // flags that apply to every run are checked once, before any folder is made
    check_until(until).map_err(anyhow::Error::msg)?;
    check_fps(fps).map_err(anyhow::Error::msg)?;
    let (keys, entries) = match sweep {
        Some(_) if !scenes.is_empty() => bail!("batch: give scene files or --sweep FILE, not both"),
        Some(file) => {
            let sw = Sweep::read(file)?;
            let stem = sw
                .base
                .file_stem()
                .and_then(|s| s.to_str())
                .unwrap_or("scene")
                .to_string();
            let entries: Vec<Entry> = sw
                .runs
                .into_iter()
                .map(|r| Entry {
                    label: stem.clone(),
                    stem: stem.clone(),
                    text: Some(r.text),
                    scene: String::new(),
                    values: r.values,
                })
                .collect();
            (sw.keys, entries)
        }
        None if scenes.is_empty() => {
            bail!("batch: give at least one scene file or built-in scene name, or --sweep FILE")
        }
        None => {
            let entries: Vec<Entry> = scenes
                .iter()
                .map(|s| Entry {
                    label: s.clone(),
                    stem: Path::new(s)
                        .file_stem()
                        .and_then(|s| s.to_str())
                        .unwrap_or("scene")
                        .to_string(),
                    text: None,
                    scene: s.clone(),
                    values: Vec::new(),
                })
                .collect();
            (Vec::new(), entries)
        }
    };
    std::fs::create_dir_all(&out).with_context(|| format!("cannot create output folder {}", out.display()))?;
    // Every scene is read and its units checked before the first run starts, so a slip in the
    // last of a long batch shows at once; refused scenes are not run, the others still are.
    let refused: Vec<Option<String>> = entries
        .iter()
        .enumerate()
        .map(|(k, e)| preflight(e, &out.join(format!("{:02}_{}", k + 1, e.stem)), until).err())
        .collect();
    let count = refused.iter().flatten().count();
    if count > 0 {
        eprintln!(
            "== batch: {count} of {} scene(s) refused before any run:",
            entries.len()
        );
        for (k, (e, r)) in entries.iter().zip(&refused).enumerate() {
            if let Some(r) = r {
                let values: Vec<String> = keys.iter().zip(&e.values).map(|(k, v)| format!("{k} = {v}")).collect();
                let swept = if values.is_empty() {
                    String::new()
                } else {
                    format!(" ({})", values.join(", "))
                };
                eprintln!("   {}/{}: {}{swept}: {r}", k + 1, entries.len(), e.label);
            }
        }
    }
    let mut rows: Vec<(Entry, Result<RunRow, String>)> = Vec::new();
    let n = entries.len();
    for ((k, mut e), refusal) in entries.into_iter().enumerate().zip(refused) {
        let dir = out.join(format!("{:02}_{}", k + 1, e.stem));
        if let Some(r) = refusal {
            rows.push((e, Err(r)));
            continue;
        }
        if let Some(text) = e.text.take() {
            // the resolved scene goes into the run folder, so the run can be repeated from it
            let path = dir.join(format!("{}.toml", e.stem));
            let written = std::fs::create_dir_all(&dir).and_then(|()| std::fs::write(&path, text));
            if let Err(err) = written {
                rows.push((e, Err(format!("cannot write {}: {err}", path.display()))));
                continue;
            }
            e.scene = path.display().to_string();
        }
        let values: Vec<String> = keys.iter().zip(&e.values).map(|(k, v)| format!("{k} = {v}")).collect();
        eprintln!(
            "== batch {}/{n}: {}{} -> {}",
            k + 1,
            e.label,
            if values.is_empty() {
                String::new()
            } else {
                format!(" ({})", values.join(", "))
            },
            dir.display()
        );
        let r = run(
            &e.scene,
            Some(dir),
            fps,
            threads,
            until,
            None,
            100.0,
            None,
            Default::default(),
        )
        .map_err(|e| format!("{e:#}"));
        if let Err(e) = &r {
            eprintln!("   failed: {e}");
        }
        rows.push((e, r));
    }
    println!();
    let widths: Vec<usize> = keys
        .iter()
        .enumerate()
        .map(|(i, k)| {
            rows.iter()
                .map(|(e, _)| e.values[i].to_string().len())
                .chain([k.len()])
                .max()
                .unwrap_or(0)
        })
        .collect();
    let swept = |e: &Entry| -> String {
        e.values
            .iter()
            .zip(&widths)
            .map(|(v, &w)| format!(" {:<w$}", v.to_string()))
            .collect()
    };
    let head: String = keys.iter().zip(&widths).map(|(k, &w)| format!(" {k:<w$}")).collect();
    println!(
        "{:<40}{head} {:<10} {:>8} {:>9} {:>8} {:>9} {:>11} {:>7}",
        "scene", "outcome", "steps", "wall s", "rate", "control", "mass drift", "frames"
    );
    let mut records = Vec::new();
    let (mut failed, mut balanced) = (0, false);
    for (e, r) in &rows {
        let mut record = Json::obj().with("scene", e.scene.as_str());
        for (k, v) in keys.iter().zip(&e.values) {
            record.set(k, json_of(v));
        }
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
                // with inflows or outflows the drift is what they moved: show the balance's error, marked
                let mass = match row.mass_balance_error {
                    Some(e) => {
                        balanced = true;
                        format!("{e:.2e}b")
                    }
                    None => format!("{:.2e}", row.mass_drift),
                };
                println!(
                    "{:<40}{} {:<10} {:>8} {:>9.2} {:>5.1}{unit:<3} {:>8.2}% {:>11} {:>7}",
                    e.label,
                    swept(e),
                    short,
                    row.steps,
                    row.wall,
                    row.rate,
                    100.0 * row.control_share,
                    mass,
                    row.frames
                );
                let mut rec = record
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
                if let Some(e) = row.mass_balance_error {
                    rec.set("mass_balance_error", e);
                }
                if row.solver == "sph" {
                    rec.set("bytes_per_particle", row.bytes_per_element);
                } else {
                    rec.set("bytes_per_cell", row.bytes_per_element);
                }
                rec.set("frames", row.frames);
                // the scene's own results (`left_share`, `front_Z`, `coverage`, the `control` record) as
                // its summary.json has them; absent for a scene without them
                for (k, v) in &row.results {
                    rec.set(k, v.clone());
                }
                records.push(rec);
            }
            Err(err) => {
                failed += 1;
                println!("{:<40}{} {:<10} {err}", e.label, swept(e), "failed");
                records.push(record.with("outcome", format!("failed: {err}").as_str()));
            }
        }
    }
    if balanced {
        println!("(b: a scene with inflows or outflows; its mass column is the mass balance's error, the change not moved through them)");
    }
    let path = out.join("batch.json");
    std::fs::write(&path, format!("{}\n", Json::Arr(records)))
        .with_context(|| format!("cannot write {}", path.display()))?;
    println!("wrote {}", path.display());
    if failed > 0 {
        bail!("{failed} of {} run(s) did not complete", rows.len());
    }
    Ok(())
}

/// Read an entry's scene (a file, a sweep's resolved text that will go into `dir`, or a
/// built-in name) and, for a lattice scene, check its units and duration; what `run` would
/// refuse before allocating anything. Meshes are read when the scene runs; a recording the
/// scene replays must exist already, since the batch's own runs write into their run folders
/// (`OUT/NN_NAME/run.dfd`), never to the path a scene names.
fn preflight(e: &Entry, dir: &Path, until: Option<f64>) -> Result<(), String> {
    // the scene's text, the path messages name it by, and the folder its file references are relative to
    // (a sweep's text has them made absolute already)
    let file_text;
    let (text, path, folder) = match &e.text {
        Some(text) => (text, dir.join(format!("{}.toml", e.stem)), dir.to_path_buf()),
        None if e.scene.ends_with(".toml") || Path::new(&e.scene).is_file() => {
            let path = PathBuf::from(&e.scene);
            file_text = detailflow::scene::read_text(&path).map_err(|err| err.to_string())?;
            let folder = path.parent().map_or_else(PathBuf::new, Path::to_path_buf);
            (&file_text, path, folder)
        }
        None => {
            return match BuiltinScene::parse(&e.scene) {
                Some(_) => Ok(()),
                None => Err(format!(
                    "unknown scene `{}`: not a scene file (.toml) and not a built-in scene ({})",
                    e.scene,
                    BuiltinScene::NAMES.join(", ")
                )),
            }
        }
    };
    let scene = AnyScene::parse(text, &path).map_err(|err| err.to_string())?;
    if let Some((line, missing)) = detailflow::scene::sweep::missing_recordings(text, &folder).first() {
        return Err(format!(
            "{}:{line}: `recording.file` names {}, which does not exist: run the scene that records it first, on \
             its own with that output folder (e.g. `detailflow run data/scenes/stairs_down.toml --out \
             out/stairs_down` for the stairs scenes); a batch writes its runs to OUT/NN_NAME/",
            e.label,
            missing.display()
        ));
    }
    if let AnyScene::Lbm(scene) = scene {
        let prepared = Prepared::from_scene(*scene, until)?;
        if let Some(e) = super::run::too_many_steps(prepared.steps()?, prepared.units()?.dt) {
            return Err(e);
        }
    }
    Ok(())
}

fn json_of(v: &SweepValue) -> Json {
    match v {
        SweepValue::Str(s) | SweepValue::Literal(s) => Json::from(s.as_str()),
        SweepValue::Int(i) => Json::from(*i as f64),
        SweepValue::Float(x) => Json::from(*x),
        SweepValue::Bool(b) => Json::from(*b),
    }
}
