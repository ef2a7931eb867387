//! The Python scripts in `tools/` refuse a wrong command line, a missing dump or binary and a
//! dump of another scene with one line naming what to change, never a Python traceback.

use std::path::Path;
use std::process::{Command, Output};

/// `tools/stairs_figure_fill.py ARGS` run with this build's binary, or `None` without python3.
fn stairs_figure_fill(args: &[&str]) -> Option<Output> {
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("tools/stairs_figure_fill.py");
    match Command::new("python3")
        .arg(script)
        .args(args)
        .env("DETAILFLOW", env!("CARGO_BIN_EXE_detailflow"))
        .output()
    {
        Ok(out) => Some(out),
        Err(e) => {
            eprintln!("python3 not runnable ({e}): the script is not tested here");
            None
        }
    }
}

/// `out` failed with exit status `code`, saying `expected` and no traceback.
fn refused(out: &Output, code: i32, expected: &str) {
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(code), "{stderr}");
    assert!(stderr.contains(expected) && !stderr.contains("Traceback"), "{stderr}");
}

#[test]
fn stairs_figure_fill_refuses_bad_input_without_a_traceback() {
    let Some(out) = stairs_figure_fill(&[]) else { return };
    refused(&out, 2, "usage: stairs_figure_fill.py DUMP FRAMES");
    refused(
        &stairs_figure_fill(&["run.dfd", "3,x"]).unwrap(),
        2,
        "is not a list of frame numbers",
    );
    let missing = std::env::temp_dir().join(format!("detailflow-no-dump-{}.dfd", std::process::id()));
    refused(
        &stairs_figure_fill(&[missing.to_str().unwrap(), "0"]).unwrap(),
        1,
        "inspect` failed on frame 0",
    );
    // a dump of a lattice that does not reach the figure (the small dam break lies below it)
    let dir = std::env::temp_dir().join(format!("detailflow-tools-{}", std::process::id()));
    let run = Command::new(env!("CARGO_BIN_EXE_detailflow"))
        .args(["run", "dam_break", "--resolution", "4", "--until", "0.01", "--out"])
        .arg(&dir)
        .output()
        .unwrap();
    assert!(run.status.success(), "{}", String::from_utf8_lossy(&run.stderr));
    let dump = dir.join("run.dfd");
    refused(
        &stairs_figure_fill(&[dump.to_str().unwrap(), "0"]).unwrap(),
        1,
        "no lattice cell inside the figure",
    );
    let _ = std::fs::remove_dir_all(&dir);
}
