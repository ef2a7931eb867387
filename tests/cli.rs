//! The command line: the main job, its machine-readable summary, the bench
//! contract and clear refusals of bad input.

use std::process::Command;

fn detailflow(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_detailflow"))
        .args(args)
        .output()
        .expect("binary runs")
}

#[test]
fn run_writes_a_summary_with_the_contract_fields() {
    let dir = std::env::temp_dir().join(format!("detailflow-cli-{}", std::process::id()));
    let out = detailflow(&[
        "run",
        "cavity",
        "--resolution",
        "12",
        "--until",
        "0.5",
        "--threads",
        "2",
        "--out",
        dir.to_str().unwrap(),
    ]);
    assert!(
        out.status.success(),
        "run failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(stdout.contains("outcome        completed"), "{stdout}");
    let summary = std::fs::read_to_string(dir.join("summary.json")).unwrap();
    for key in [
        "\"stages\"",
        "\"control_share\"",
        "\"bytes_allocated\"",
        "\"mass_drift\"",
        "\"outcome\":\"completed\"",
        "\"mlups\"",
    ] {
        assert!(summary.contains(key), "summary.json lacks {key}: {summary}");
    }
    // the frame dump: every frame intact, density of liquid cells near 1, nothing non-finite
    let dump = detailflow::io::dump::FrameReader::open(dir.join("run.dfd")).expect("run.dfd opens strictly");
    assert!(
        dump.frames().len() >= 2,
        "expected several frames, got {}",
        dump.frames().len()
    );
    let last = dump.frames().len() as u64 - 1;
    let rho = dump.f32(last, "density", 0).unwrap();
    assert_eq!(rho.len(), 12 * 12 * 12);
    assert!(
        rho.iter().all(|r| r.is_finite() && (*r - 1.0).abs() < 0.05),
        "density out of band"
    );
    assert!(summary.contains("\"frames\":"), "{summary}");
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn bad_input_is_refused_with_a_message_naming_it() {
    let cases: [(&[&str], &str); 5] = [
        (&["run", "nosuchscene"], "unknown scene `nosuchscene`"),
        (&["run", "--until=-1"], "--until must be a positive time"),
        (&["run", "--resolution", "2"], "--resolution 2 is too small"),
        (&["bench", "--case", "nope", "--quick"], "unknown benchmark case `nope`"),
        (
            &["report", "accuracy", "--case", "nope", "--quick"],
            "unknown accuracy case `nope`; known cases: poiseuille",
        ),
    ];
    for (args, msg) in cases {
        let out = detailflow(args);
        assert!(!out.status.success(), "{args:?} should fail");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.contains(msg), "{args:?}: expected `{msg}` in: {err}");
    }
    // a missing scene file: named once with its reason, the reason not repeated
    let out = detailflow(&["run", "no/such/scene.toml"]);
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("no/such/scene.toml: cannot read:"), "{err}");
    assert_eq!(err.matches("os error").count(), 1, "{err}");
}

#[test]
fn an_unstable_set_up_is_refused_before_running() {
    // Re = 1e6 on 16 cells: tau would sit within 1e-3 of 0.5 without LES.
    let out = detailflow(&["run", "cavity", "--resolution", "16", "--reynolds", "1000000"]);
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("relaxation time tau") && err.contains("les = true"),
        "{err}"
    );
}

#[test]
fn bench_json_follows_the_contract() {
    let out = detailflow(&["bench", "--case", "lbm_fluid", "--quick", "--threads", "1", "--json"]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let json = String::from_utf8_lossy(&out.stdout);
    let json = json.trim();
    assert!(json.starts_with('[') && json.ends_with(']'), "{json}");
    for key in [
        "\"case\":\"lbm_fluid\"",
        "\"threads\":1",
        "\"mlups\":",
        "\"bytes_per_cell\":152",
        "\"bandwidth_gbs\":",
        "\"roofline\":",
    ] {
        assert!(json.contains(key), "bench record lacks {key}: {json}");
    }
}

/// The free-surface record: the T = 0.5 figures, then one block per phase up to T = 3.
#[test]
fn free_surface_bench_json_follows_the_contract() {
    let out = detailflow(&[
        "bench",
        "--case",
        "lbm_free_surface",
        "--quick",
        "--threads",
        "1",
        "--json",
    ]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let json = String::from_utf8_lossy(&out.stdout);
    for key in [
        "\"case\":\"lbm_free_surface\"",
        "\"mlups\":",
        "\"fluid_only_mlups\":",
        "\"fluid_only_ratio\":",
        "\"over_run_mlups\":",
        "\"over_run_ratio\":",
        "\"bytes_per_cell\":",
        "\"fluid_only_bytes_per_cell\":",
        "\"phases\":[[0.5,",
    ] {
        assert!(json.contains(key), "bench record lacks {key}: {json}");
    }
    // the fluid-only path allocates none of the surface's arrays (mass and fill: 8 B per cell)
    let number = |key: &str| -> f64 {
        let rest = json.split(&format!("\"{key}\":")).nth(1).unwrap_or_default();
        rest.split([',', '}'])
            .next()
            .unwrap_or_default()
            .parse()
            .unwrap_or(f64::NAN)
    };
    let (fs, full) = (number("bytes_per_cell"), number("fluid_only_bytes_per_cell"));
    assert!(fs - full >= 8.0, "free surface {fs} B per cell, fluid-only {full}");
    // six blocks, T = 0.5 … 3, each [T, ratio, interface cells] with a ratio in (0, 2)
    let phases = json.split("\"phases\":[").nth(1).unwrap();
    let phases = &phases[..phases.find("]]").unwrap() + 1];
    let blocks: Vec<Vec<f64>> = phases
        .split("],")
        .map(|b| {
            b.trim_matches(|c| c == '[' || c == ']')
                .split(',')
                .map(|x| x.parse().unwrap())
                .collect()
        })
        .collect();
    assert_eq!(blocks.len(), 6, "{phases}");
    for (b, t) in blocks.iter().zip([0.5, 1.0, 1.5, 2.0, 2.5, 3.0]) {
        assert_eq!(b[0], t, "{phases}");
        assert!(b[1] > 0.0 && b[1] < 2.0, "ratio {} at T = {t}", b[1]);
        assert!(b[2] >= 1.0, "no interface at T = {t}");
    }
}

#[test]
fn sph_bench_json_follows_the_contract() {
    for (case, keys) in [
        (
            "sph_neighbours",
            &["\"us_per_particle\":", "\"neighbours_per_particle\":"][..],
        ),
        (
            "sph_dfsph_dam_break",
            &[
                "\"particle_steps_per_s\":",
                "\"density_error\":",
                "\"neighbours_share\":",
                "\"density_share\":",
                "\"pressure_share\":",
                "\"forces_share\":",
                "\"cfl_wall_per_simulated_s\":",
                "\"cfl_steps\":",
                "\"strict_particle_steps_per_s\":",
                "\"strict_density_error_actual_max\":",
            ][..],
        ),
    ] {
        let out = detailflow(&["bench", "--case", case, "--quick", "--threads", "1", "--json"]);
        assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
        let json = String::from_utf8_lossy(&out.stdout);
        assert!(
            json.contains(&format!("\"case\":\"{case}\"")) && json.contains("\"threads\":1"),
            "{json}"
        );
        for key in keys {
            assert!(json.contains(key), "{case} record lacks {key}: {json}");
        }
    }
}

/// `bench --help` names every case the `bench` subcommand accepts.
#[test]
fn bench_help_lists_every_case() {
    let out = detailflow(&["bench", "--help"]);
    assert!(out.status.success());
    let help = String::from_utf8_lossy(&out.stdout);
    for case in detailflow::bench::CASES {
        assert!(help.contains(case), "`bench --help` does not name case {case}:\n{help}");
    }
}

/// `report accuracy --help` names every case it accepts.
#[test]
fn report_help_lists_every_case() {
    let out = detailflow(&["report", "accuracy", "--help"]);
    assert!(out.status.success());
    let help = String::from_utf8_lossy(&out.stdout);
    for case in detailflow::report::Case::NAMES {
        assert!(
            help.contains(case),
            "`report accuracy --help` does not name case {case}:\n{help}"
        );
    }
}

/// A lattice that cannot fit in memory is refused before anything is
/// allocated or written, naming the size and what to change.
#[test]
fn a_lattice_too_large_for_the_machine_is_refused() {
    let dir = std::env::temp_dir().join(format!("detailflow-cli-huge-{}", std::process::id()));
    let out = detailflow(&[
        "run",
        "dam_break",
        "--resolution",
        "100000",
        "--out",
        dir.to_str().unwrap(),
    ]);
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("[400000, 250000, 100000]") && err.contains("lower the resolution"),
        "{err}"
    );
    assert!(!err.contains("panicked") && !err.contains("memory allocation"), "{err}");
    assert!(!dir.exists(), "nothing is written for a refused scene");
}

/// `--threads 0` is refused by every command that takes it, not run on one thread.
#[test]
fn zero_threads_are_refused() {
    for args in [
        &["run", "--threads", "0"][..],
        &["bench", "--threads", "0"],
        &["report", "accuracy", "--threads", "0"],
    ] {
        let out = detailflow(args);
        assert!(!out.status.success(), "{args:?} ran");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.contains("0 threads cannot run anything"), "{args:?}: {err}");
    }
}

/// `run` says which control raster a scene took, and cautions when nodes are
/// asked for at a radius below the automatic choice's (the T-junction scene
/// file at its 7.7-cell radius: the cell raster by default, nodes when
/// `[control] node_spacing = 2`).
#[test]
fn run_names_the_control_raster() {
    let scene = concat!(env!("CARGO_MANIFEST_DIR"), "/data/scenes/t_junction.toml");
    let out = detailflow(&["run", scene, "--until", "0.005", "--threads", "1"]);
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "{stdout}{}", String::from_utf8_lossy(&out.stderr));
    assert!(stdout.contains("smallest h 7.7 cells: cell raster"), "{stdout}");
    assert!(!stdout.contains("caution"), "{stdout}");
    let text = std::fs::read_to_string(scene)
        .unwrap()
        .replacen("[control]", "[control]\nnode_spacing = 2", 1);
    let path = std::env::temp_dir().join(format!("detailflow-cli-nodes-{}.toml", std::process::id()));
    std::fs::write(&path, text).unwrap();
    let out = detailflow(&["run", path.to_str().unwrap(), "--until", "0.005", "--threads", "1"]);
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "{stdout}{}", String::from_utf8_lossy(&out.stderr));
    assert!(stdout.contains("raster on nodes 2 cells apart"), "{stdout}");
    assert!(
        stdout.contains("caution        node_spacing = 2 with h = 7.7 cells"),
        "{stdout}"
    );
    let _ = std::fs::remove_file(&path);
}

/// An SPH scene asking for wall pressures without walls on the particle lattice is cautioned that the
/// option changes nothing; with its tank walls it is not.
#[test]
fn run_cautions_wall_pressure_without_lattice_walls() {
    let scene = concat!(env!("CARGO_MANIFEST_DIR"), "/data/scenes/dam_break_sph.toml");
    let base = std::fs::read_to_string(scene)
        .unwrap()
        .replacen("[sph]", "[sph]\nwall_pressure = true", 1);
    for (walls, cautioned) in [(false, true), (true, false)] {
        let text = if walls {
            base.clone()
        } else {
            base.replacen("walls = \"closed\"", "walls = \"none\"", 1)
        };
        assert!(
            walls || text.contains("walls = \"none\""),
            "the scene's walls line moved"
        );
        let path = std::env::temp_dir().join(format!("detailflow-cli-wallp-{walls}-{}.toml", std::process::id()));
        std::fs::write(&path, text).unwrap();
        let out = detailflow(&["run", path.to_str().unwrap(), "--until", "0.004", "--threads", "1"]);
        let stdout = String::from_utf8_lossy(&out.stdout);
        assert!(out.status.success(), "{stdout}{}", String::from_utf8_lossy(&out.stderr));
        assert_eq!(
            stdout.contains("caution        sph.wall_pressure = true, but the scene has no walls"),
            cautioned,
            "{stdout}"
        );
        let _ = std::fs::remove_file(&path);
    }
}

/// A run whose flow outgrows the time step stops with the scene key to change: a dam break
/// whose `fluid.max_speed` (0.01 m/s) sets a time step far too long for its surge front.
#[test]
fn a_run_faster_than_its_max_speed_names_the_key_to_raise() {
    let dir = std::env::temp_dir().join(format!("detailflow-cli-speed-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let base = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/data/scenes/dam_break.toml")).unwrap();
    let text = base.replace("max_speed = 4.0 ", "max_speed = 0.01");
    assert_ne!(text, base, "the scene's max_speed line changed");
    let scene = dir.join("slow.toml");
    std::fs::write(&scene, &text).unwrap();
    let o = detailflow(&["run", scene.to_str().unwrap(), "--fps", "0"]);
    assert!(!o.status.success(), "a stopped run fails");
    let stdout = String::from_utf8_lossy(&o.stdout);
    let line = 1 + text[..text.find("max_speed").unwrap()].matches('\n').count();
    let outcome = stdout.lines().find(|l| l.starts_with("outcome")).unwrap_or_default();
    assert!(
        outcome.contains("exceeds 0.35")
            && outcome.contains(&format!("slow.toml, line {line}"))
            && outcome.contains("raise `fluid.max_speed` to at least"),
        "{stdout}"
    );
    // the advised value is above the speed the flow reached
    let number_after = |key: &str| -> f64 {
        let rest = outcome.split(key).nth(1).unwrap_or_default();
        rest.split(' ').next().unwrap_or_default().parse().unwrap_or(f64::NAN)
    };
    let (reached, advised) = (number_after("reached "), number_after("at least "));
    assert!(reached > 1.0 && advised >= reached, "{outcome}");
    let _ = std::fs::remove_dir_all(&dir);
}

/// A frame rate above the step rate and a duration of more than 10¹² steps are refused with the
/// limit, instead of a frame per step or a step count saturated at 2⁶⁴.
#[test]
fn frame_rates_and_durations_past_the_step_count_are_refused() {
    let o = detailflow(&["run", "cavity", "--resolution", "16", "--fps", "1e9"]);
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(
        !o.status.success() && e.contains("more frames than the run has steps") && e.contains("at most"),
        "{e}"
    );
    let o = detailflow(&["run", "cavity", "--resolution", "16", "--until", "1e300"]);
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success() && e.contains("a run takes at most"), "{e}");
}

/// A built-in cavity at a Reynolds number too low for its lattice (τ = 10.1 at Re 2 on 64 cells)
/// is refused with the options of that scene, and the values it names run.
#[test]
fn a_cavity_too_viscous_for_its_lattice_names_its_own_options() {
    let o = detailflow(&["run", "cavity", "--reynolds", "2", "--until", "0.01"]);
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(
        !o.status.success()
            && e.contains("tau = 10.100 exceeds 5")
            && e.contains("raise --reynolds to at least 4.267 or lower --resolution to at most 30"),
        "{e}"
    );
    for args in [["--reynolds", "4.3"], ["--resolution", "30"]] {
        let mut a = vec!["run", "cavity", "--until", "0.01"];
        a.extend(args);
        if args[0] == "--resolution" {
            a.extend(["--reynolds", "2"]);
        }
        let o = detailflow(&a);
        assert!(o.status.success(), "{args:?}: {}", String::from_utf8_lossy(&o.stderr));
    }
}

/// An SPH scene whose particles leave the domain stops with advice in scene-file keys (the
/// solver's own message names `SphConfig::on_violation`, which a scene cannot set).
#[test]
fn an_sph_particle_leaving_the_domain_is_reported_in_scene_keys() {
    let dir = std::env::temp_dir().join(format!("detailflow-cli-left-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let scene = dir.join("left.toml");
    std::fs::write(
        &scene,
        "solver = \"sph\"\nduration = 0.05\n[domain]\nsize = [0.2, 0.2, 0.1]\nwalls = \"none\"\n\
         [fluid]\nviscosity = 1e-6\ngravity = [0.0, -9.81, 0.0]\n[sph]\nspacing = 0.02\n\
         [[liquid]]\nbox = { min = [0.0, 0.0, 0.0], max = [0.1, 0.1, 0.1] }\nvelocity = [1000.0, 0.0, 0.0]\n",
    )
    .unwrap();
    let out = detailflow(&["run", scene.to_str().unwrap(), "--fps", "0"]);
    let text = format!(
        "{}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(!out.status.success(), "{text}");
    assert!(
        text.contains("left the domain") && text.contains("domain.walls") && !text.contains("on_violation"),
        "{text}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

/// Paper §3.1 from the command line: a scene records tracers (`output.tracers`)
/// into its dump, and a second scene replays that recording reversed as a
/// control set (`recording = { file, field = "tracers", scale = dx }`).
#[test]
fn a_recorded_run_drives_a_second_scene_reversed() {
    let dir = std::env::temp_dir().join(format!("detailflow-cli-rec-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let base = "solver = \"lbm\"\nduration = 0.1\n[domain]\nsize = [0.32, 0.16, 0.16]\nresolution = 32\n\
                [fluid]\nviscosity = 1e-6\ngravity = [0.0, -9.81, 0.0]\nmax_speed = 2.0\nfree_surface = true\n\
                [[liquid]]\nbox = { min = [0.0, 0.0, 0.0], max = [0.1, 0.12, 0.16] }\n";
    let first = dir.join("down.toml");
    std::fs::write(&first, format!("{base}[output]\nfps = 100\ntracers = 2\n")).unwrap();
    let out1 = dir.join("down");
    let o = detailflow(&["run", first.to_str().unwrap(), "--out", out1.to_str().unwrap()]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let dump = out1.join("run.dfd");
    let o = detailflow(&["inspect", dump.to_str().unwrap()]);
    assert!(String::from_utf8_lossy(&o.stdout).contains("tracers"));
    let second = dir.join("up.toml");
    std::fs::write(
        &second,
        format!(
            "{base}[control]\n[[control.set]]\nname = \"reversed\"\nrecording = {{ file = \"{}\", field = \"tracers\", \
             every = 4, scale = 0.01 }}\nradius = 0.03\nw_v = 5.0\nreverse = true\n",
            dump.display()
        ),
    )
    .unwrap();
    let out2 = dir.join("up");
    let o = detailflow(&["run", second.to_str().unwrap(), "--out", out2.to_str().unwrap()]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let summary = std::fs::read_to_string(out2.join("summary.json")).unwrap();
    assert!(
        summary.contains("\"control\"") && summary.contains("\"updates\""),
        "{summary}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}
