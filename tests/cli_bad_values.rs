//! Bad values on the command line reach the check that names them and says what to give,
//! instead of a parser message or a silent clamp.

use std::process::Command;

fn detailflow(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_detailflow"))
        .args(args)
        .output()
        .expect("binary runs")
}

/// `args` fails with a message holding `expected`, and no clap "unexpected argument".
fn refused_with(args: &[&str], expected: &str) {
    let out = detailflow(args);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success(), "{args:?} ran");
    assert!(
        stderr.contains(expected) && !stderr.contains("unexpected argument"),
        "{args:?}: expected `{expected}`, got: {stderr}"
    );
}

#[test]
fn negative_numbers_are_values_not_flags() {
    refused_with(
        &["run", "dam_break", "--until", "-1"],
        "--until must be a positive time in s, got -1",
    );
    refused_with(
        &["run", "cavity", "--reynolds", "-5"],
        "--reynolds must be a positive number, got -5",
    );
    refused_with(
        &[
            "run",
            "dam_break",
            "--resolution",
            "4",
            "--until",
            "0.01",
            "--fps",
            "-1",
        ],
        "--fps must be a non-negative number, got -1",
    );
    let dir = std::env::temp_dir().join(format!("detailflow-negative-{}", std::process::id()));
    refused_with(
        &[
            "run",
            "dam_break",
            "--resolution",
            "4",
            "--until",
            "0.01",
            "--out",
            dir.to_str().unwrap(),
            "--checkpoint",
            "-1",
        ],
        "--checkpoint must be a positive time in s, got -1",
    );
    let batch = std::env::temp_dir().join(format!("detailflow-negative-batch-{}", std::process::id()));
    refused_with(
        &["batch", "dam_break", "--out", batch.to_str().unwrap(), "--until", "-1"],
        "--until must be a positive time in s, got -1",
    );
    let _ = std::fs::remove_dir_all(&dir);
    let _ = std::fs::remove_dir_all(&batch);
}

#[test]
fn zero_pixels_per_cell_and_zero_sheet_columns_are_refused() {
    // the values are checked before the dump is opened, so any path serves
    refused_with(
        &["render", "no.dfd", "--out", "unused", "--scale", "0"],
        "invalid value '0' for '--scale <SCALE>': 0 pixels per cell draw nothing: give 1 or more",
    );
    refused_with(
        &["compare", "a.dfd", "b.dfd", "--out", "unused", "--scale", "0"],
        "invalid value '0' for '--scale <SCALE>'",
    );
    refused_with(
        &["render", "no.dfd", "--out", "unused", "--sheet", "--columns", "0"],
        "invalid value '0' for '--columns <COLUMNS>': a contact sheet needs at least 1 frame per row",
    );
}

#[test]
fn a_run_shorter_than_a_time_step_is_refused() {
    refused_with(
        &["run", "dam_break", "--resolution", "4", "--until", "1e-9"],
        "shorter than half a time step",
    );
}

/// A thread count far beyond the machine is refused before any pool starts (a million threads
/// had been started and stalled the machine), naming the most it takes; every command that takes
/// `--threads` goes through the same check.
#[test]
fn thread_counts_beyond_four_per_hardware_thread_are_refused() {
    let hardware = std::thread::available_parallelism().map_or(1, usize::from);
    let most = 4 * hardware;
    let too_many = (most + 1).to_string();
    let expected = format!("give at most {most}");
    refused_with(&["run", "dam_break", "--threads", "1000000"], &expected);
    refused_with(&["run", "dam_break", "--threads", &too_many], &expected);
    refused_with(&["bench", "--quick", "--threads", &too_many], &expected);
    refused_with(
        &["batch", "dam_break", "--out", "unused", "--threads", &too_many],
        &expected,
    );
    // the most it takes still runs
    let out = detailflow(&[
        "run",
        "dam_break",
        "--resolution",
        "8",
        "--until",
        "0.01",
        "--threads",
        &most.to_string(),
    ]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
}

/// A batch checks `--until` and `--fps` before it makes any run folder: a built-in scene in the
/// batch had been refused only at its turn, after its folder existed.
#[test]
fn a_batch_refuses_bad_until_and_fps_before_any_run() {
    let dir = std::env::temp_dir().join(format!("detailflow-bad-batch-{}", std::process::id()));
    let out = dir.join("out");
    for (flag, value, expected) in [
        ("--until", "-1", "--until must be a positive time in s, got -1"),
        ("--fps", "-2", "--fps must be a non-negative number, got -2"),
    ] {
        refused_with(
            &[
                "batch",
                "dam_break",
                "cavity",
                "--out",
                out.to_str().unwrap(),
                flag,
                value,
            ],
            expected,
        );
        assert!(
            !out.join("01_dam_break").exists(),
            "{flag} {value}: a run folder was made"
        );
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// Without `--fps` a run writes its first frame and at most 25 more: a frame every ⌈steps/25⌉
/// steps (⌊steps/25⌋ had given 31 frames for this run of 120 steps, against the 25 the help says).
#[test]
fn the_default_frame_rate_writes_at_most_25_frames_after_the_first() {
    let dir = std::env::temp_dir().join(format!("detailflow-default-frames-{}", std::process::id()));
    let out = detailflow(&[
        "run",
        "cavity",
        "--resolution",
        "24",
        "--until",
        "0.5",
        "--out",
        dir.to_str().unwrap(),
    ]);
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    assert!(
        stdout.contains("steps          120 "),
        "the run this test sizes: {stdout}"
    );
    assert!(stdout.contains("frames         25:"), "{stdout}");
    let _ = std::fs::remove_dir_all(&dir);
}

/// `output.fps = 0` in a scene file means what `--fps 0` means: the run writes no frame dump, only
/// its summary (LBM and SPH scenes); it had been refused as not positive.
#[test]
fn a_scene_frame_rate_of_0_writes_no_dump_like_fps_0() {
    let dir = std::env::temp_dir().join(format!("detailflow-fps-0-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let lbm = "solver = \"lbm\"\nduration = 0.02\n[domain]\nsize = [0.4, 0.2, 0.2]\nresolution = 16\n\
               [fluid]\nviscosity = 1e-6\ngravity = [0.0, -9.81, 0.0]\nmax_speed = 2.0\nfree_surface = true\n\
               [[liquid]]\nbox = { min = [0.0, 0.0, 0.0], max = [0.1, 0.15, 0.2] }\n";
    let sph = "solver = \"sph\"\nduration = 0.01\n[domain]\nsize = [0.2, 0.2, 0.2]\n[fluid]\n\
               gravity = [0.0, -9.81, 0.0]\n[sph]\nspacing = 0.02\n\
               [[liquid]]\nbox = { min = [0.0, 0.0, 0.0], max = [0.2, 0.1, 0.2] }\n";
    for (name, text) in [("lbm", lbm), ("sph", sph)] {
        let plain = dir.join(format!("{name}.toml"));
        std::fs::write(&plain, text).unwrap();
        let none = dir.join(format!("{name}_fps0.toml"));
        std::fs::write(&none, format!("{text}[output]\nfps = 0\n")).unwrap();
        let by_flag = dir.join(format!("{name}_flag"));
        let by_key = dir.join(format!("{name}_key"));
        for (scene, out, extra) in [(&plain, &by_flag, &["--fps", "0"][..]), (&none, &by_key, &[][..])] {
            let mut args = vec!["run", scene.to_str().unwrap(), "--out", out.to_str().unwrap()];
            args.extend(extra);
            let o = detailflow(&args);
            assert!(o.status.success(), "{args:?}: {}", String::from_utf8_lossy(&o.stderr));
            assert!(!out.join("run.dfd").exists(), "{args:?} wrote a dump");
            let summary = std::fs::read_to_string(out.join("summary.json")).unwrap();
            assert!(summary.contains("\"frames\":0"), "{args:?}: {summary}");
        }
        // checkpoints and tracers are frames of the dump: with none they are refused at their line
        let ck = dir.join(format!("{name}_ck.toml"));
        std::fs::write(&ck, format!("{text}[output]\nfps = 0\ncheckpoint = 0.01\n")).unwrap();
        refused_with(
            &["run", ck.to_str().unwrap()],
            &format!(
                "{name}_ck.toml:{}: `output.checkpoint` = 0.01",
                text.lines().count() + 3
            ),
        );
    }
    let tracers = dir.join("tracers.toml");
    std::fs::write(&tracers, format!("{lbm}[output]\nfps = 0\ntracers = 2\n")).unwrap();
    refused_with(
        &["run", tracers.to_str().unwrap()],
        "tracers.toml:15: `output.tracers` = 2",
    );
    let negative = dir.join("negative.toml");
    std::fs::write(&negative, format!("{lbm}[output]\nfps = -1\n")).unwrap();
    refused_with(
        &["run", negative.to_str().unwrap()],
        "negative.toml:14: `output.fps` = -1",
    );
    let _ = std::fs::remove_dir_all(&dir);
}

/// The summary's frames line says what was written: with frame 0 alone (written before the
/// first step) no time or share of the run, which had read `1: 0.000 s, 0.00 % of the run (fields
/// 0.006 s, …)`, a whole smaller than its part; with frames in the run their count, time and
/// split, the split within the time (LBM and SPH).
#[test]
fn the_frames_line_says_what_the_run_wrote() {
    let dir = std::env::temp_dir().join(format!("detailflow-frames-line-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let sph = dir.join("sph.toml");
    std::fs::write(
        &sph,
        "solver = \"sph\"\nduration = 0.02\n[domain]\nsize = [0.2, 0.2, 0.2]\n[fluid]\n\
         gravity = [0.0, -9.81, 0.0]\n[sph]\nspacing = 0.02\n\
         [[liquid]]\nbox = { min = [0.0, 0.0, 0.0], max = [0.2, 0.1, 0.2] }\n",
    )
    .unwrap();
    let out = dir.join("out");
    let frames_line = |scene: &[&str], fps: &str| -> String {
        let mut args = vec!["run"];
        args.extend(scene);
        args.extend(["--until", "0.02", "--fps", fps, "--out", out.to_str().unwrap()]);
        let o = detailflow(&args);
        let stdout = String::from_utf8_lossy(&o.stdout).to_string();
        assert!(o.status.success(), "{stdout}{}", String::from_utf8_lossy(&o.stderr));
        let _ = std::fs::remove_dir_all(&out);
        stdout
            .lines()
            .find(|l| l.starts_with("frames "))
            .unwrap_or_default()
            .to_string()
    };
    for scene in [&["dam_break", "--resolution", "16"][..], &[sph.to_str().unwrap()][..]] {
        let only = frames_line(scene, "1");
        assert_eq!(
            only, "frames         1: frame 0, written before the first step; none during the run",
            "{scene:?}"
        );
        let some = frames_line(scene, "100");
        let count = |at: &str| -> u64 {
            let rest = some.split(at).nth(1).unwrap_or_default();
            rest.trim_start()
                .split([' ', ':'])
                .next()
                .unwrap_or_default()
                .parse()
                .unwrap_or(0)
        };
        let (total, during) = (count("frames"), count(": "));
        assert!(
            total >= 2
                && during == total - 1
                && some.contains(" during the run, ")
                && some.ends_with(" and frame 0 before the first step"),
            "{scene:?}: {some}"
        );
        if scene[0] == "dam_break" {
            // the fields and dump seconds are those of the frames in the run: within their time
            let number = |key: &str| -> f64 {
                let rest = some.split(key).nth(1).unwrap_or_default();
                rest.split(' ').next().unwrap_or_default().parse().unwrap_or(f64::NAN)
            };
            let (seconds, fields, dump) = (number("the run, "), number("fields "), number("dump "));
            assert!(fields + dump <= seconds + 0.0015, "{some}");
        }
    }
    let _ = std::fs::remove_dir_all(&dir);
}
