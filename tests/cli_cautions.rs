//! Cautions `run` prints before the first step for set-ups that run but not as
//! meant: a frame interval longer than the run, control sets that never reach
//! the domain or are never active, and tracks faster than the speed the
//! lattice's time step is chosen for.

use std::path::{Path, PathBuf};
use std::process::Command;

fn detailflow(args: &[&str]) -> (bool, String) {
    let o = Command::new(env!("CARGO_BIN_EXE_detailflow"))
        .args(args)
        .output()
        .expect("binary runs");
    let text = format!(
        "{}{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    );
    (o.status.success(), text)
}

fn scene(name: &str) -> String {
    std::fs::read_to_string(format!("{}/data/scenes/{name}", env!("CARGO_MANIFEST_DIR"))).unwrap()
}

/// A scene file in its own temporary folder (relative mesh paths point back into `data/`).
fn write(tag: &str, text: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("detailflow-cautions-{tag}-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("scene.toml");
    std::fs::write(&path, text).unwrap();
    path
}

/// `run SCENE --until SECONDS --threads 1 [--out DIR]`, which must succeed; its output.
fn run_into(scene: &Path, until: &str, out: Option<&Path>) -> String {
    let mut args = vec!["run", scene.to_str().unwrap(), "--until", until, "--threads", "1"];
    if let Some(dir) = out {
        args.extend(["--out", dir.to_str().unwrap()]);
    }
    let (ok, text) = detailflow(&args);
    assert!(ok, "{text}");
    text
}

/// [`run_into`] without frames.
fn run_short(scene: &Path, until: &str) -> String {
    run_into(scene, until, None)
}

fn cautions(text: &str) -> Vec<&str> {
    text.lines().filter(|l| l.starts_with("caution")).collect()
}

#[test]
fn a_frame_interval_longer_than_the_run_is_cautioned() {
    let dir = std::env::temp_dir().join(format!("detailflow-cautions-frames-{}", std::process::id()));
    let t = Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/data/scenes/t_junction.toml"));
    let out = dir.join("lbm");
    // 25 frames per second over 5 ms: frame 0 only
    let text = run_into(t, "0.005", Some(&out));
    assert!(
        text.contains("caution        a frame every 0.04")
            && text.contains("frame 0 only")
            && text.contains("give a frame rate of at least 197.2 per second"),
        "{text}"
    );
    // 0.1 s holds frames: no caution
    let text = run_into(t, "0.1", Some(&out));
    assert!(cautions(&text).is_empty(), "{text}");
    let s = Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/data/scenes/dam_break_sph.toml"));
    let text = run_into(s, "0.004", Some(&dir.join("sph")));
    assert!(
        text.contains("caution        a frame every") && text.contains("frame 0 only"),
        "{text}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn control_sets_that_never_act_are_cautioned() {
    // the T-junction's grid moved 10 m along x: never within h of the lattice
    let base = scene("t_junction.toml");
    let far = base.replace(
        "grid = { min = [0.09, 0.024, 0.18], max = [0.69, 0.216, 0.42]",
        "grid = { min = [10.09, 0.024, 0.18], max = [10.69, 0.216, 0.42]",
    );
    assert_ne!(far, base, "the scene's grid line changed");
    let path = write("far", &far);
    let text = run_short(&path, "0.005");
    assert_eq!(
        cautions(&text),
        [
            "caution        control set `left_arm` never comes within its radius of the domain during the run: it \
          exerts no force; move its particles inside the domain"
        ],
        "{text}"
    );
    // a window after the run
    let late = base.replace("w_v = 20.0 ", "start = 5.0\nw_v = 20.0 ");
    assert_ne!(late, base, "the scene's w_v line changed");
    let path = write("late", &late);
    let text = run_short(&path, "0.005");
    assert!(
        text.contains("caution        control set `left_arm` is not active during the run"),
        "{text}"
    );
    // an SPH set outside its domain
    let sph = scene("dam_break_sph.toml")
        + "\n[control]\nmode = \"detail_preserving\"\n\n[[control.set]]\nname = \"away\"\n\
           sphere = { centre = [5.0, 5.0, 5.0], radius = 0.05 }\nw_v = 1.0\n";
    let path = write("sph", &sph);
    let text = run_short(&path, "0.004");
    assert!(
        text.contains("caution        control set `away` never comes within its radius of the domain"),
        "{text}"
    );
}

/// The bend sequence of `target_shape.toml` (25 meshes, the bar bends by up to 8 cm) played at
/// 60 000 instead of 6 meshes per second in the T-junction's lattice (max_speed 6.9 m/s) moves its
/// samples far faster than the time step allows.
#[test]
fn a_track_faster_than_max_speed_is_cautioned() {
    let base = scene("t_junction.toml");
    let start = base.find("[[control.set]]").unwrap();
    let end = base.find("[output]").unwrap();
    let meshes = concat!(env!("CARGO_MANIFEST_DIR"), "/data/meshes/bend");
    let set = |fps: f64| {
        format!(
            "[[control.set]]\nname = \"bend\"\nmesh = \"{meshes}/bend_000.obj\"\nsequence = {{ pattern = \
             \"{meshes}/bend_{{:03}}.obj\", frames = [0, 24], fps = {fps} }}\nspacing = 0.04\nw_v = 10.0\n\n"
        )
    };
    let fast = format!("{}{}{}", &base[..start], set(60000.0), &base[end..]);
    let path = write("fast", &fast);
    let text = run_short(&path, "0.005");
    let c = cautions(&text);
    assert!(
        c.len() == 1
            && c[0].contains("control set `bend` moves its particles at up to")
            && c[0].contains("above the 6.900 m/s the time step is chosen for")
            && c[0].contains("raise `fluid.max_speed` (line 18) to at least"),
        "{text}"
    );
    // the advised speed is the one found, above the limit
    let advised: f64 = c[0]
        .split("at least ")
        .nth(1)
        .and_then(|r| r.split(' ').next())
        .and_then(|v| v.parse().ok())
        .unwrap_or(f64::NAN);
    assert!(advised > 6.9, "{}", c[0]);
    // with the step given in the file, that is the key to change
    let given = fast.replace("max_speed = 6.9 ", "max_speed = 6.9\ndt = 1.5e-4 ");
    assert_ne!(given, fast, "the scene's max_speed line changed");
    let path = write("given", &given);
    let text = run_short(&path, "0.005");
    let c = cautions(&text);
    assert!(
        c.len() == 1 && c[0].contains("set `fluid.dt` (now 1.500e-4 s, line 19) to at most"),
        "{text}"
    );
    // at the sequence's own 6 frames per second it stays below: no caution
    let slow = format!("{}{}{}", &base[..start], set(6.0), &base[end..]);
    let path = write("slow", &slow);
    let text = run_short(&path, "0.005");
    assert!(cautions(&text).is_empty(), "{text}");
}

/// A set whose kernel is wider than the whole domain runs with a caution; a
/// sphere sampled coarser than its diameter (one particle) and a spacing
/// whose cube overflows single precision are refused naming the set.
#[test]
fn a_kernel_wider_than_the_domain_is_cautioned_and_one_particle_sets_are_refused() {
    let base = scene("lift_into_sphere.toml");
    let wide = base.replace(
        "spacing = 0.02                 # m: h = 5 cm",
        "spacing = 0.02\nradius = 1.0",
    );
    assert_ne!(wide, base, "the scene's spacing line changed");
    let path = write("wide", &wide);
    let text = run_short(&path, "0.01");
    assert_eq!(
        cautions(&text),
        [
            "caution        control set `target` has a kernel radius of 1.000 m, wider than the whole domain \
             (0.831 m across): its weights barely vary over the fluid, so it steers everything at once; give a \
             smaller `radius` or `spacing`"
        ],
        "{text}"
    );
    for (spacing, says) in [
        (
            "0.2",
            "`spacing` = 0.2 m is larger than the sphere's diameter (0.16 m), so the set would hold at most one \
             particle: give a `spacing` below 0.16 m",
        ),
        (
            "1e18",
            "`spacing` = 1000000000000000000 m is larger than the sphere's diameter (0.16 m)",
        ),
    ] {
        let coarse = base.replace(
            "spacing = 0.02                 # m: h = 5 cm",
            &format!("spacing = {spacing}"),
        );
        let path = write("coarse", &coarse);
        let (ok, text) = detailflow(&["run", path.to_str().unwrap(), "--until", "0.01"]);
        assert!(
            !ok && text.contains("[[control.set]] `target`") && text.contains(says),
            "{text}"
        );
    }
    // a grid of one point with a radius past single precision
    let huge = base.replace(
        "sphere = { centre = [0.24, 0.25, 0.24], radius = 0.08 }\nspacing = 0.02                 # m: h = 5 cm",
        "points = [[0.24, 0.25, 0.24]]\nradius = 1e30",
    );
    assert_ne!(huge, base, "the scene's sphere lines changed");
    let path = write("huge", &huge);
    let (ok, text) = detailflow(&["run", path.to_str().unwrap(), "--until", "0.01"]);
    assert!(
        !ok && text.contains("`target`") && text.contains("outside single precision"),
        "{text}"
    );
}
