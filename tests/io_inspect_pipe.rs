//! `inspect` writing into a pipe whose reader has gone (`inspect run.dfd | head`
//! with `head` already done): the command stops with one line that states the
//! cause once, exits with failure, and does not panic.

use detailflow::io::dump::demo::write_demo;
use std::process::{Command, Stdio};
use std::time::Duration;

#[test]
fn inspect_into_a_closed_pipe_fails_with_one_clear_line() {
    let path = std::env::temp_dir().join(format!("detailflow-pipe-{}.dfd", std::process::id()));
    write_demo(&path, 3, 24, Duration::ZERO, Some(2), &mut |_| {}).unwrap();
    let mut child = Command::new(env!("CARGO_BIN_EXE_detailflow"))
        .args([
            "inspect",
            path.to_str().unwrap(),
            "--frame",
            "1",
            "--field",
            "density",
            "--csv",
        ])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("binary runs");
    // Close the reading end before the child has opened the dump: its first write meets EPIPE
    // (the Rust runtime ignores SIGPIPE, so the write returns the error).
    drop(child.stdout.take());
    let out = child.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success(), "a failed write is a failure: {err}");
    assert!(!err.contains("panicked"), "{err}");
    assert_eq!(err.matches("Broken pipe").count(), 1, "the cause once: {err}");
    assert!(err.contains("cannot write output: Broken pipe"), "{err}");
    let _ = std::fs::remove_file(&path);
}
