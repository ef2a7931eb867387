//! Parameter sweeps: a sweep file expands into the cartesian product (or the
//! zipped lists) of its values, each a resolved scene that parses with the
//! scene checks; every kind of bad sweep names the sweep file, the line and
//! the key; and a tiny sweep runs through `detailflow batch --sweep`, where a
//! combination that fails the scene checks is reported and the others run.

use detailflow::scene::{Scene, Sweep, SweepError, SweepValue};
use std::path::{Path, PathBuf};
use std::process::Command;

/// A small free-surface scene with one control set.
const BASE: &str = r#"solver = "lbm"
duration = 0.01

[domain]
size = [0.08, 0.08, 0.08]
resolution = 8

[fluid]
viscosity = 1e-6
gravity = [0.0, -9.81, 0.0]
max_speed = 1.0
free_surface = true

[[liquid]]
box = { min = [0.0, 0.0, 0.0], max = [0.04, 0.06, 0.08] }

[[obstacle]]
mesh = "cube.obj"

[control]
mode = "detail_preserving"
interval = 32

[[control.set]]
name = "left"
points = [[0.02, 0.02, 0.04]]
velocity = [-1.0, 0.0, 0.0]
w_v = 20.0
spacing = 0.02
"#;

fn dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("detailflow-sweep-{}-{name}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    std::fs::write(d.join("base.toml"), BASE).unwrap();
    d
}

fn sweep(d: &Path, text: &str) -> Result<Sweep, SweepError> {
    let p = d.join("sweep.toml");
    std::fs::write(&p, text).unwrap();
    Sweep::read(&p)
}

#[test]
fn the_product_of_the_lists_in_the_order_written() {
    let d = dir("product");
    let s = sweep(
        &d,
        "scene = \"base.toml\"\n[vary]\n\"control.mode\" = [\"off\", \"direct\", \"detail_preserving\"]\n\
         \"control.set.0.w_v\" = [1.0, 4]\n",
    )
    .unwrap();
    assert_eq!(s.keys, ["control.mode", "control.set.0.w_v"]);
    assert_eq!(s.runs.len(), 6);
    let modes = [
        "off",
        "off",
        "direct",
        "direct",
        "detail_preserving",
        "detail_preserving",
    ];
    for (k, r) in s.runs.iter().enumerate() {
        assert_eq!(r.values[0], SweepValue::Str(modes[k].into()));
        let wv = if k % 2 == 0 {
            SweepValue::Float(1.0)
        } else {
            SweepValue::Int(4)
        };
        assert_eq!(r.values[1], wv, "run {k}");
        // each resolved scene is a valid scene with these values
        let scene = Scene::parse(&r.text, &d.join(format!("run{k}.toml"))).unwrap();
        let c = scene.file.control.as_ref().unwrap();
        assert_eq!(c.mode.get_ref(), modes[k]);
        assert_eq!(*c.set[0].w_v.get_ref(), if k % 2 == 0 { 1.0 } else { 4.0 });
        // untouched keys keep their text, relative files become absolute
        assert!(r.text.contains("interval = 32"));
        let mesh = scene.file.obstacle[0].mesh.as_ref().unwrap().get_ref().clone();
        assert!(
            PathBuf::from(&mesh).is_absolute() && mesh.ends_with("cube.obj"),
            "{mesh}"
        );
    }
    // nested tables under [vary] are dotted keys too; a number indexes an array
    let s = sweep(&d, "scene = \"base.toml\"\n[vary]\ndomain.size.1 = [0.08, 0.16]\n").unwrap();
    assert_eq!(s.keys, ["domain.size.1"]);
    assert!(
        s.runs[1].text.contains("size = [0.08, 0.16, 0.08]"),
        "{}",
        s.runs[1].text
    );
}

#[test]
fn zip_pairs_the_lists() {
    let d = dir("zip");
    let s = sweep(
        &d,
        "scene = \"base.toml\"\nzip = true\n[vary]\n\"control.mode\" = [\"off\", \"direct\"]\n\
         \"control.interval\" = [8, 16]\n",
    )
    .unwrap();
    assert_eq!(s.runs.len(), 2);
    assert_eq!(
        s.runs[1].values,
        [SweepValue::Str("direct".into()), SweepValue::Int(16)]
    );
    let e = sweep(
        &d,
        "scene = \"base.toml\"\nzip = true\n[vary]\n\"control.mode\" = [\"off\", \"direct\"]\n\
         \"control.interval\" = [8, 16, 32]\n",
    )
    .unwrap_err()
    .to_string();
    assert!(
        e.contains("sweep.toml:5: `control.interval`: has 3 values but `control.mode` has 2"),
        "{e}"
    );
}

#[test]
fn each_bad_sweep_names_the_file_line_and_key() {
    let d = dir("errors");
    let cases: [(&str, &str); 8] = [
        (
            "scene = \"base.toml\"\n[vary]\n\"control.nope\" = [1.0]\n",
            "sweep.toml:3: `control.nope`: the base scene",
        ),
        (
            "scene = \"base.toml\"\n[vary]\n\"control.set.3.w_v\" = [1.0]\n",
            "does not set `control.set.3`",
        ),
        (
            "scene = \"base.toml\"\n[vary]\n\"control.mode\" = [\"off\",\n 2]\n",
            "sweep.toml:4: `control.mode`: value 2 is an integer but the base scene has a string there",
        ),
        (
            "scene = \"base.toml\"\n[vary]\n\"control.interval\" = []\n",
            "sweep.toml:3: `control.interval`: the list of values is empty",
        ),
        (
            "scene = \"base.toml\"\n[vary]\n\"control.interval\" = 8\n",
            "sweep.toml:3: `control.interval`: must be a list of values",
        ),
        (
            "# a sweep\nscene = \"missing.toml\"\n[vary]\n\"control.interval\" = [8]\n",
            "sweep.toml:2: `scene`: cannot read the base scene",
        ),
        (
            "scene = \"base.toml\"\n[vary]\n\"control.set\" = [1]\n",
            "sweep.toml:3: `control.set`: is a section or a list of sections",
        ),
        (
            "scene = \"base.toml\"\nsecne = 1\n[vary]\n\"control.interval\" = [8]\n",
            "sweep.toml:2: `secne`: unknown key",
        ),
    ];
    for (text, want) in cases {
        let e = sweep(&d, text).unwrap_err().to_string();
        assert!(e.contains(want), "expected `{want}` in: {e}");
    }
}

#[test]
fn a_tiny_sweep_runs_through_the_binary_and_reports_a_failing_combination() {
    let d = dir("run");
    std::fs::write(
        d.join("base.toml"),
        BASE.replace("[[obstacle]]\nmesh = \"cube.obj\"\n", ""),
    )
    .unwrap();
    let sweep_file = d.join("sweep.toml");
    std::fs::write(
        &sweep_file,
        "scene = \"base.toml\"\n[vary]\n\"domain.resolution\" = [2, 8]\n\"control.mode\" = [\"off\", \"direct\"]\n",
    )
    .unwrap();
    let out = d.join("out");
    let o = Command::new(env!("CARGO_BIN_EXE_detailflow"))
        .args([
            "batch",
            "--sweep",
            sweep_file.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
            "--threads",
            "1",
        ])
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&o.stdout);
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success(), "two combinations fail the scene checks");
    assert!(stderr.contains("2 of 4 run(s) did not complete"), "{stderr}");
    // one column per varied key, one row per combination
    assert!(
        stdout.contains("domain.resolution") && stdout.contains("control.mode"),
        "{stdout}"
    );
    let json = std::fs::read_to_string(out.join("batch.json")).unwrap();
    assert_eq!(json.matches("\"domain.resolution\":").count(), 4, "{json}");
    assert_eq!(json.matches("\"control.mode\":\"direct\"").count(), 2, "{json}");
    assert_eq!(json.matches("\"outcome\":\"completed\"").count(), 2, "{json}");
    // the failure names the resolved scene file, its line and the key
    assert!(json.contains("base.toml:6: `domain.resolution` = 2"), "{json}");
    // each combination's resolved scene is in its run folder and runs again as it is
    let again = out.join("04_base").join("base.toml");
    let text = std::fs::read_to_string(&again).unwrap();
    assert!(
        text.contains("resolution = 8") && text.contains("mode = \"direct\""),
        "{text}"
    );
    assert!(out.join("04_base").join("summary.json").is_file());
    std::fs::remove_dir_all(&d).ok();
}

#[test]
fn a_sweep_of_too_many_combinations_is_refused_before_it_expands() {
    let d = dir("explosion");
    let list = |k: &str| format!("\"{k}\" = [1, 2, 3, 4, 5, 6, 7, 8, 9, 10]\n");
    let text = format!(
        "scene = \"base.toml\"\n[vary]\n{}{}{}{}{}",
        list("control.set.0.w_v"),
        list("fluid.viscosity"),
        list("duration"),
        list("fluid.max_speed"),
        list("control.interval")
    );
    let e = sweep(&d, &text).err().unwrap().to_string();
    assert!(e.contains("100000 combinations") && e.contains("at most 10000"), "{e}");
}
