//! Paper Fig. 2 through the command line: an uncontrolled run of water
//! flowing down stairs (`data/scenes/stairs_down.toml`), recorded by tracers,
//! played backwards as control particles (`data/scenes/stairs_up.toml`)
//! drives water from the basin back up onto the platform.
//!
//! Both example scenes run here at half their resolution (48 × 24 × 12
//! cells, dx = 2 cm), a few seconds each. The measure is the share of the
//! liquid volume (Σ fill) standing on the platform (x < 0.2 m, y ≥ 0.24 m)
//! in the last frame. Tolerances: the recorded run leaves less than a
//! quarter on the platform, without control none climbs (< 2 %), and the
//! reversed run lifts more than a quarter back up.

use std::path::{Path, PathBuf};
use std::process::Command;

const DX: f64 = 0.02;

fn run(scene: &Path, out: &Path) {
    let o = Command::new(env!("CARGO_BIN_EXE_detailflow"))
        .args([
            "run",
            scene.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
            "--threads",
            "2",
        ])
        .output()
        .expect("binary runs");
    assert!(
        o.status.success(),
        "{} failed: {}{}",
        scene.display(),
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    );
}

/// An example scene at dx = 2 cm in `dir`, with `edit` applied to its text.
fn coarse(name: &str, dir: &Path, edit: impl Fn(String) -> String) -> PathBuf {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("data/scenes").join(name);
    let text = std::fs::read_to_string(&src).unwrap();
    let text = text.replace("resolution = 96", "resolution = 48");
    assert!(text.contains("resolution = 48"), "{name}: resolution line changed");
    let path = dir.join(name);
    std::fs::write(&path, edit(text)).unwrap();
    path
}

/// Share of the liquid on the platform in the last frame of a dump.
fn on_platform(dump: &Path) -> f64 {
    let r = detailflow::io::dump::FrameReader::open(dump).unwrap();
    let last = r.frames().len() as u64 - 1;
    let fill = r.f32(last, "fill", 0).unwrap();
    // the dump's field window: cells `origin + (x, y, z)` of the lattice
    let spec = r.spec();
    assert_eq!(spec.lattice, [48, 24, 12], "the coarse stairs lattice");
    let [nx, ny, _] = spec.dims.map(|d| d as usize);
    let [ox, oy, _] = spec.origin.map(|o| o as usize);
    let (mut top, mut all) = (0.0f64, 0.0f64);
    for (i, &f) in fill.iter().enumerate() {
        let (x, y) = (ox + i % nx, oy + (i / nx) % ny);
        all += f as f64;
        if (x as f64 + 0.5) * DX < 0.2 && (y as f64 + 0.5) * DX >= 0.24 {
            top += f as f64;
        }
    }
    top / all
}

#[test]
fn a_reversed_run_down_the_stairs_drives_water_up_them() {
    let dir = std::env::temp_dir().join(format!("detailflow-stairs-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let down = coarse("stairs_down.toml", &dir, |t| t);
    let recording = |t: String, mode: &str| {
        let t = t.replace(
            r#"file = "../../out/stairs_down/run.dfd", field = "tracers", scale = 0.01"#,
            r#"file = "down/run.dfd", field = "tracers", scale = 0.02"#,
        );
        assert!(t.contains("down/run.dfd"), "recording line changed");
        t.replace(r#"mode = "detail_preserving""#, &format!(r#"mode = "{mode}""#))
    };
    let up = coarse("stairs_up.toml", &dir, |t| recording(t, "detail_preserving"));
    let off = dir.join("stairs_off.toml");
    std::fs::write(&off, recording(std::fs::read_to_string(&up).unwrap(), "off")).unwrap();

    run(&down, &dir.join("down"));
    // the recorded run ends with its water off the platform
    let down_share = on_platform(&dir.join("down/run.dfd"));
    run(&up, &dir.join("up"));
    run(&off, &dir.join("off"));
    let up_share = on_platform(&dir.join("up/run.dfd"));
    let off_share = on_platform(&dir.join("off/run.dfd"));
    println!("on the platform at the end: recorded run {down_share:.3}, reversed control {up_share:.3}, control off {off_share:.3}");
    // (thin films stay behind: 0.16 at this resolution, 0.14 at the scene's)
    assert!(
        down_share < 0.25,
        "the recorded water stayed on the platform: {down_share:.3}"
    );
    assert!(
        off_share < 0.02,
        "without control water climbed the stairs: {off_share:.3}"
    );
    // measured 0.34 here and at the scene's resolution; all of it starts in the basin
    assert!(
        up_share > 0.25,
        "the reversed run lifted only {up_share:.3} of the water onto the platform"
    );
    let _ = std::fs::remove_dir_all(&dir);
}
