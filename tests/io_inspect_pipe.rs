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
    // A pipe whose reading end is closed before the child starts: its first write meets EPIPE
    // whatever the timing (the Rust runtime ignores SIGPIPE, so the write returns the error).
    let (reader, writer) = std::io::pipe().unwrap();
    drop(reader);
    let out = Command::new(env!("CARGO_BIN_EXE_detailflow"))
        .args([
            "inspect",
            path.to_str().unwrap(),
            "--frame",
            "1",
            "--field",
            "density",
            "--csv",
        ])
        .stdout(Stdio::from(writer))
        .stderr(Stdio::piped())
        .output()
        .expect("binary runs");
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success(), "a failed write is a failure: {err}");
    assert!(!err.contains("panicked"), "{err}");
    assert_eq!(err.matches("Broken pipe").count(), 1, "the cause once: {err}");
    assert!(err.contains("cannot write output: Broken pipe"), "{err}");
    let _ = std::fs::remove_file(&path);
}
