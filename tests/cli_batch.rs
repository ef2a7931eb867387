//! `batch`: runs of several scenes or of a sweep, its table and `batch.json` (the scenes' own
//! results beside the run figures), a failing scene among others, recordings that must exist
//! before the first run, an SPH scene in a batch.

use std::process::Command;

fn detailflow(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_detailflow"))
        .args(args)
        .output()
        .expect("binary runs")
}

/// `batch` runs every scene, reports a failing one and still runs the rest;
/// `batch.json` has one record per scene; a scene file with control writes
/// its control block into `summary.json`.
#[test]
fn batch_reports_a_failed_scene_and_runs_the_others() {
    let dir = std::env::temp_dir().join(format!("detailflow-cli-batch-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let bad = dir.join("bad.toml");
    std::fs::write(&bad, "solver = \"lbm\"\nduration = 0.1\nresolutoin = 3\n").unwrap();
    let scene = concat!(env!("CARGO_MANIFEST_DIR"), "/data/scenes/t_junction.toml");
    let out = dir.join("out");
    let o = detailflow(&[
        "batch",
        scene,
        bad.to_str().unwrap(),
        "cavity",
        "--until",
        "0.02",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(!o.status.success(), "one scene failed, so the batch reports failure");
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(stdout.contains("failed") && stdout.contains("resolutoin"), "{stdout}");
    // the bad file is found before the first run starts, and is not run
    let stderr = String::from_utf8_lossy(&o.stderr);
    let (refused, first) = (
        stderr.find("== batch: 1 of 3 scene(s) refused before any run:"),
        stderr.find("== batch 1/3"),
    );
    assert!(refused.is_some() && refused < first, "{stderr}");
    assert!(
        !stderr.contains("== batch 2/3"),
        "the refused scene is not run: {stderr}"
    );
    let json = std::fs::read_to_string(out.join("batch.json")).unwrap();
    assert_eq!(json.matches("\"scene\"").count(), 3, "{json}");
    assert_eq!(json.matches("\"outcome\":\"completed\"").count(), 2, "{json}");
    let summary = std::fs::read_to_string(out.join("01_t_junction").join("summary.json")).unwrap();
    assert!(
        summary.contains("\"control\"") && summary.contains("\"detail_preserving\""),
        "{summary}"
    );
    // the raster the automatic choice took (the T-junction's h of 7.7 cells: every cell)
    assert!(summary.contains("\"node_spacing\":1"), "{summary}");
    let _ = std::fs::remove_dir_all(&dir);
}

/// With inflows or outflows the liquid's mass changes by what they move: `run` calls that a change,
/// not a drift, and the batch table shows the mass balance's error (marked `b`) and writes it to
/// `batch.json` beside `mass_drift`; a closed scene keeps its drift.
#[test]
fn open_scenes_report_their_mass_balance_not_a_drift() {
    let dir = std::env::temp_dir().join(format!("detailflow-cli-batch-open-{}", std::process::id()));
    let tap = concat!(env!("CARGO_MANIFEST_DIR"), "/data/scenes/tap.toml");
    let run = detailflow(&["run", tap, "--until", "0.05"]);
    let stdout = String::from_utf8_lossy(&run.stdout);
    assert!(run.status.success(), "{}", String::from_utf8_lossy(&run.stderr));
    assert!(
        stdout.contains("mass change") && !stdout.contains("mass drift") && stdout.contains("mass balance"),
        "{stdout}"
    );
    let out = dir.join("out");
    let o = detailflow(&[
        "batch",
        tap,
        "dam_break",
        "--until",
        "0.05",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let table = String::from_utf8_lossy(&o.stdout);
    // the table closes the output (each run prints its own summary before it)
    let row = |name: &str| {
        table
            .lines()
            .filter(|l| l.starts_with(name) && l.contains("completed"))
            .last()
            .expect("a table row")
    };
    let (tap_row, dam_row) = (row(tap), row("dam_break"));
    assert!(
        tap_row
            .split_whitespace()
            .any(|w| w.ends_with('b') && w[..w.len() - 1].parse::<f64>().is_ok()),
        "{table}"
    );
    assert!(!dam_row.split_whitespace().any(|w| w.ends_with('b')), "{table}");
    assert!(table.contains("(b: a scene with inflows or outflows"), "{table}");
    let json = std::fs::read_to_string(out.join("batch.json")).unwrap();
    assert_eq!(json.matches("\"mass_balance_error\"").count(), 1, "{json}");
    assert_eq!(json.matches("\"mass_drift\"").count(), 2, "{json}");
    let _ = std::fs::remove_dir_all(&dir);
}

/// The top-level records of `batch.json` (an array of objects), each as its text.
fn batch_records(json: &str) -> Vec<String> {
    let (mut out, mut depth, mut start, mut in_str, mut esc) = (Vec::new(), 0, 0, false, false);
    for (i, c) in json.char_indices() {
        match (in_str, esc, c) {
            (true, true, _) => esc = false,
            (true, false, '\\') => esc = true,
            (true, false, '"') => in_str = false,
            (true, false, _) => {}
            (false, _, '"') => in_str = true,
            (false, _, '{') => {
                if depth == 0 {
                    start = i;
                }
                depth += 1;
            }
            (false, _, '}') => {
                depth -= 1;
                if depth == 0 {
                    out.push(json[start..=i].to_string());
                }
            }
            _ => {}
        }
    }
    out
}

/// The text of the value of the top-level `key` of the JSON object text `record` (a number, or a
/// nested object without nested objects), if it has that key.
fn json_value<'a>(record: &'a str, key: &str) -> Option<&'a str> {
    let pattern = format!("\"{key}\":");
    let (mut depth, mut in_str, mut esc) = (0, false, false);
    for (i, c) in record.char_indices() {
        match (in_str, esc, c) {
            (true, true, _) => esc = false,
            (true, false, '\\') => esc = true,
            (true, false, '"') => in_str = false,
            (true, false, _) => {}
            (false, _, '"') => {
                if depth == 1 && record[i..].starts_with(&pattern) {
                    let rest = &record[i + pattern.len()..];
                    let end = if rest.starts_with('{') {
                        rest.find('}')? + 1
                    } else {
                        rest.find([',', '}'])?
                    };
                    return Some(&rest[..end]);
                }
                in_str = true;
            }
            (false, _, '{') => depth += 1,
            (false, _, '}') => depth -= 1,
            _ => {}
        }
    }
    None
}

/// `batch.json` rows carry the scene's own results as its `summary.json` has them: the
/// T-junction's left share and its `control` record, the dam break's front; a scene file without
/// results or control has none of these fields, the same file with `[output] halves = true` has
/// the left share, and every row keeps the fields it had.
#[test]
fn batch_rows_carry_the_scenes_own_results() {
    let dir = std::env::temp_dir().join(format!("detailflow-cli-batch-results-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let plain = dir.join("plain.toml");
    std::fs::write(
        &plain,
        "solver = \"lbm\"\nduration = 0.05\n[domain]\nsize = [0.2, 0.1, 0.1]\nresolution = 20\n[fluid]\n\
         viscosity = 1e-6\ngravity = [0.0, -9.81, 0.0]\nmax_speed = 2.0\nfree_surface = true\n[[liquid]]\n\
         box = { min = [0.0, 0.0, 0.0], max = [0.05, 0.08, 0.1] }\n",
    )
    .unwrap();
    let halves = dir.join("halves.toml");
    let text = std::fs::read_to_string(&plain).unwrap() + "[output]\nhalves = true\n";
    std::fs::write(&halves, text).unwrap();
    let out = dir.join("out");
    let o = detailflow(&[
        "batch",
        "t_junction",
        "dam_break",
        plain.to_str().unwrap(),
        halves.to_str().unwrap(),
        "--until",
        "0.02",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let json = std::fs::read_to_string(out.join("batch.json")).unwrap();
    let records = batch_records(&json);
    assert_eq!(records.len(), 4, "{json}");
    for r in &records {
        for key in [
            "scene",
            "name",
            "solver",
            "outcome",
            "steps",
            "wall_seconds",
            "mlups",
            "control_share",
            "mass_drift",
            "bytes_per_cell",
            "frames",
        ] {
            assert!(r.contains(&format!("\"{key}\":")), "a row lacks `{key}`: {r}");
        }
    }
    let summary = |folder: &str| std::fs::read_to_string(out.join(folder).join("summary.json")).unwrap();
    // each result equals its summary.json value, to the digit written
    let (tj, tj_summary) = (&records[0], summary("01_t_junction"));
    for key in ["liquid_left", "liquid_right", "left_share", "control"] {
        let v = json_value(tj, key).unwrap_or_else(|| panic!("the T-junction row lacks `{key}`: {tj}"));
        assert_eq!(Some(v), json_value(&tj_summary, key), "{key}");
    }
    assert!(
        json_value(tj, "control").unwrap().contains("\"covered_share\":"),
        "{tj}"
    );
    let (db, db_summary) = (&records[1], summary("02_dam_break"));
    for key in ["time_T", "front_Z"] {
        let v = json_value(db, key).unwrap_or_else(|| panic!("the dam-break row lacks `{key}`: {db}"));
        assert_eq!(Some(v), json_value(&db_summary, key), "{key}");
    }
    let (hv, hv_summary) = (&records[3], summary("04_halves"));
    for key in ["liquid_left", "liquid_right", "left_share"] {
        let v = json_value(hv, key).unwrap_or_else(|| panic!("the halves row lacks `{key}`: {hv}"));
        assert_eq!(Some(v), json_value(&hv_summary, key), "{key}");
    }
    // the column starts in the left quarter: after 0.02 s nearly all of it is still left
    let share: f64 = json_value(hv, "left_share").unwrap().parse().unwrap();
    assert!(share > 0.9 && share <= 1.0, "left share {share}: {hv}");
    let plain_row = &records[2];
    for (r, absent) in [
        (db, &["left_share", "control", "coverage"][..]),
        (
            plain_row,
            &["left_share", "front_Z", "time_T", "control", "coverage"][..],
        ),
    ] {
        for key in absent {
            assert!(json_value(r, key).is_none(), "`{key}` in a row without it: {r}");
        }
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// A scene that replays a recording which does not exist is refused before the batch's first
/// run, naming the file, the line and the scene to run first (the batch's own runs write to
/// `OUT/NN_NAME/`, so no run of the batch could provide it); the other scenes still run.
#[test]
fn batch_refuses_a_missing_recording_before_the_first_run() {
    let dir = std::env::temp_dir().join(format!("detailflow-cli-batch-rec-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let up = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/data/scenes/stairs_up.toml")).unwrap();
    let from = "file = \"../../out/stairs_down/run.dfd\"";
    assert!(up.contains(from), "stairs_up.toml names its recording");
    let line = 1 + up[..up.find(from).unwrap()].matches('\n').count();
    let scene = dir.join("up.toml");
    std::fs::write(&scene, up.replace(from, "file = \"nowhere/run.dfd\"")).unwrap();
    let out = dir.join("out");
    let o = detailflow(&[
        "batch",
        scene.to_str().unwrap(),
        "cavity",
        "--until",
        "0.02",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(!o.status.success(), "one scene refused, so the batch reports failure");
    let stderr = String::from_utf8_lossy(&o.stderr);
    let (refused, first) = (
        stderr.find("== batch: 1 of 2 scene(s) refused before any run:"),
        stderr.find("== batch 2/2: cavity"),
    );
    assert!(refused.is_some() && first.is_some() && refused < first, "{stderr}");
    assert!(
        !stderr.contains("== batch 1/2"),
        "the refused scene is not run: {stderr}"
    );
    assert!(
        stderr.contains(&format!("up.toml:{line}: `recording.file` names"))
            && stderr.contains("nowhere/run.dfd")
            && stderr.contains("stairs_down.toml --out out/stairs_down"),
        "{stderr}"
    );
    let json = std::fs::read_to_string(out.join("batch.json")).unwrap();
    assert_eq!(json.matches("\"outcome\":\"completed\"").count(), 1, "{json}");
    let _ = std::fs::remove_dir_all(&dir);
}

/// An SPH scene file through `run`: summary keys of the contract, a frame
/// per 1/fps simulated seconds with finite values, control coverage; and the
/// same scene in a `batch` next to an LBM scene (rate in particle-steps/s).
#[test]
fn run_and_batch_an_sph_scene() {
    let dir = std::env::temp_dir().join(format!("detailflow-cli-sph-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let scene = dir.join("tiny_sph.toml");
    std::fs::write(
        &scene,
        "solver = \"sph\"\nduration = 0.1\n[domain]\nsize = [0.2, 0.2, 0.2]\n[fluid]\nviscosity = 1e-6\n\
         gravity = [0.0, -9.81, 0.0]\n[sph]\nspacing = 0.02\n[[liquid]]\n\
         box = { min = [0.0, 0.0, 0.0], max = [0.2, 0.1, 0.2] }\n[control]\nfade_gravity = true\n\
         [[control.set]]\nname = \"ball\"\nsphere = { centre = [0.1, 0.12, 0.1], radius = 0.04 }\nw_a = 100.0\n\
         [output]\nfps = 50\n",
    )
    .unwrap();
    let out = dir.join("run");
    let o = detailflow(&["run", scene.to_str().unwrap(), "--out", out.to_str().unwrap()]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let summary = std::fs::read_to_string(out.join("summary.json")).unwrap();
    for key in [
        "\"solver\":\"sph\"",
        "\"particles\":500",
        "\"particle_steps_per_s\"",
        "\"bytes_per_particle\"",
        "\"stages\"",
        "\"density_error\"",
        "\"control_share\"",
        "\"coverage\"",
        "\"frames\":6",
        "\"outcome\":\"completed\"",
    ] {
        assert!(summary.contains(key), "summary.json lacks {key}: {summary}");
    }
    let dump = detailflow::io::dump::FrameReader::open(out.join("run.dfd")).expect("run.dfd opens strictly");
    assert_eq!(dump.frames().len(), 6, "frames at t = 0, 0.02, ..., 0.1 s");
    let last = dump.frames().len() as u64 - 1;
    let rho = dump.f32(last, "densities", 0).unwrap();
    assert_eq!(rho.len(), 500);
    assert!(
        rho.iter().all(|r| r.is_finite() && *r > 0.0 && *r < 1500.0),
        "densities within the band (0, 1.5 rho0)"
    );
    // the control particles (a sphere of radius 4 cm at the default spacing 2 d = 4 cm)
    let ctl = dump.f32(last, "control_positions", 0).unwrap();
    assert!(
        !ctl.is_empty() && ctl.iter().all(|x| x.is_finite()),
        "control positions"
    );
    let b = dir.join("batch");
    let o = detailflow(&[
        "batch",
        scene.to_str().unwrap(),
        "cavity",
        "--until",
        "0.02",
        "--out",
        b.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let json = std::fs::read_to_string(b.join("batch.json")).unwrap();
    assert!(
        json.contains("\"solver\":\"sph\"") && json.contains("\"particle_steps_per_s\"") && json.contains("\"mlups\""),
        "{json}"
    );
    // the SPH row carries its coverage and control record as summary.json has them; the cavity its result
    let records = batch_records(&json);
    let sph_summary = std::fs::read_to_string(b.join("01_tiny_sph").join("summary.json")).unwrap();
    for key in ["coverage", "control"] {
        let v = json_value(&records[0], key).unwrap_or_else(|| panic!("the SPH row lacks `{key}`: {json}"));
        assert_eq!(Some(v), json_value(&sph_summary, key), "{key}");
    }
    assert!(json_value(&records[1], "centre_line_min_u").is_some(), "{json}");
    assert!(
        !records[1].contains("\"coverage\"") && !records[1].contains("\"control\""),
        "{json}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

/// `batch --help` names the file a sweep writes each resolved scene to, as the batch writes it.
#[test]
fn batch_help_names_the_resolved_scene_file() {
    let out = detailflow(&["batch", "--help"]);
    assert!(out.status.success());
    let help = String::from_utf8_lossy(&out.stdout);
    assert!(
        help.contains("OUT/NN_NAME/NAME.toml") && !help.contains("as scene.toml"),
        "{help}"
    );
}
