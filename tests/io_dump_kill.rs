//! A writer killed with SIGKILL in the middle of a frame leaves a dump whose
//! every finished frame is intact: the dump opens strictly, every checksum
//! holds, and every value is the one the writer was given.

#![cfg(unix)]

use detailflow::io::dump::demo::{demo_frame, demo_step, demo_time};
use detailflow::io::dump::{FrameReader, Plane};
use std::io::{BufRead, BufReader};
use std::process::{Command, Stdio};
use std::time::Duration;

/// Start `detailflow debug write-dump`, wait until it reports frame `after`, wait `extra` more,
/// kill it, and return how many frames it had reported as written.
fn write_then_kill(path: &std::path::Path, cells: u32, after: u64, extra: Duration, checkpoint: bool) -> u64 {
    let cells_s = cells.to_string();
    let mut args = vec![
        "debug",
        "write-dump",
        "--out",
        path.to_str().unwrap(),
        "--frames",
        "1000000",
        "--cells",
        &cells_s,
    ];
    if checkpoint {
        args.extend(["--checkpoint-every", "3"]);
    }
    let mut child = Command::new(env!("CARGO_BIN_EXE_detailflow"))
        .args(&args)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("writer starts");
    let mut lines = BufReader::new(child.stdout.take().unwrap()).lines();
    let mut reported = 0;
    while reported <= after {
        let line = lines.next().expect("writer reports frames").unwrap();
        let k: u64 = line.strip_prefix("frame ").unwrap().parse().unwrap();
        assert_eq!(k, reported);
        reported += 1;
    }
    std::thread::sleep(extra);
    child.kill().expect("SIGKILL"); // Child::kill sends SIGKILL on Unix
                                    // Frames reported while we slept are finished too.
    let status = child.wait().unwrap();
    assert!(!status.success(), "the writer was killed, not finished");
    for line in lines.map_while(Result::ok) {
        if line.starts_with("frame ") {
            reported += 1;
        }
    }
    reported
}

#[test]
fn a_killed_writer_leaves_every_finished_frame_readable() {
    let dir = std::env::temp_dir().join(format!("detailflow-kill-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    // ~1.7 MB frames take about a millisecond each, so the kill lands inside a frame's copy
    // almost always; the pauses vary where.
    let cells = 100_000u32;
    let cases = [
        (1, 0u64, false),
        (3, 350, false),
        (6, 1_100, true),
        (10, 2_600, false),
        (4, 5_300, true),
    ];
    let mut mid_frame = 0;
    for (i, &(after, extra_us, checkpoint)) in cases.iter().enumerate() {
        let path = dir.join(format!("killed-{i}.dfd"));
        let reported = write_then_kill(&path, cells, after, Duration::from_micros(extra_us), checkpoint);
        let r = FrameReader::open(&path).unwrap_or_else(|e| panic!("case {i}: {e}"));
        let found = r.frames().len() as u64;
        assert!(
            found >= reported,
            "case {i}: {reported} frames reported written, {found} readable"
        );
        // At most the frame in flight when the kill came was finished but not yet reported.
        assert!(
            found <= reported + 1,
            "case {i}: {found} frames for {reported} reported"
        );
        assert!(r.header().frames_hint <= found);
        let n = cells as usize;
        for k in 0..found {
            let f = demo_frame(k, n);
            let e = r.frame(k).unwrap();
            assert_eq!((e.time, e.step), (demo_time(k), demo_step(k)));
            assert_eq!(e.is_checkpoint(), checkpoint && (k + 1) % 3 == 0);
            assert_eq!(r.f32(k, "density", 0).unwrap(), &f.density[..], "case {i} frame {k}");
            for c in 0..3 {
                assert_eq!(r.f32(k, "velocity", c).unwrap(), &f.velocity[c * n..(c + 1) * n]);
            }
            assert_eq!(r.plane(k, 2, 0).unwrap(), Plane::U8(&f.flags));
            assert_eq!(r.plane(k, 3, 0).unwrap(), Plane::U32(&f.tracer_ids));
        }
        // Was a frame half-written when the kill came? (Its bytes follow the last frame.)
        let end = r
            .frames()
            .last()
            .map_or(r.header().header_len as u64, |e| e.offset + e.len) as usize;
        let bytes = std::fs::read(&path).unwrap();
        let partial = bytes.get(end..).is_some_and(|b| b.iter().any(|&x| x != 0));
        mid_frame += partial as usize;
        std::fs::remove_file(&path).ok();
    }
    eprintln!("{mid_frame} of {} kills landed inside a frame", cases.len());
    std::fs::remove_dir_all(&dir).ok();
}
