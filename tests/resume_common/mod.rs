//! Helpers the resume tests share: scratch folders, running the binary, and frame dumps
//! compared field by field, byte for byte.
#![allow(dead_code)] // each test crate uses its own part

use detailflow::io::dump::{FrameReader, Plane};
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// A fresh scratch folder `detailflow-{kind}-{pid}-{name}` in the temporary directory.
pub fn scratch(kind: &str, name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("detailflow-{kind}-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

pub fn scene(dir: &Path, name: &str, text: &str) -> PathBuf {
    let p = dir.join(format!("{name}.toml"));
    std::fs::write(&p, text).unwrap();
    p
}

pub fn detailflow(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_detailflow"))
        .args(args)
        .output()
        .expect("detailflow runs")
}

pub fn run_ok(args: &[&str]) -> String {
    let o = detailflow(args);
    let text = String::from_utf8_lossy(&o.stdout).to_string();
    assert!(
        o.status.success(),
        "detailflow {args:?} failed:\n{text}\n{}",
        String::from_utf8_lossy(&o.stderr)
    );
    text
}

pub fn run_err(args: &[&str]) -> String {
    let o = detailflow(args);
    assert!(!o.status.success(), "detailflow {args:?} should fail");
    String::from_utf8_lossy(&o.stderr).to_string()
}

pub fn bytes(p: Plane<'_>) -> Vec<u8> {
    match p {
        Plane::F32(s) => bytemuck::cast_slice(s).to_vec(),
        Plane::U8(s) => s.to_vec(),
        Plane::U32(s) => bytemuck::cast_slice(s).to_vec(),
    }
}

/// Every frame's time, step, flags and every field's every component, byte for byte.
pub fn assert_same_frames(a: &Path, b: &Path) -> usize {
    let (ra, rb) = (FrameReader::open(a).unwrap(), FrameReader::open(b).unwrap());
    assert_eq!(ra.spec(), rb.spec());
    assert_eq!(ra.frames().len(), rb.frames().len(), "frame counts");
    for (fa, fb) in ra.frames().iter().zip(rb.frames()) {
        assert_eq!(
            (fa.time, fa.step, fa.flags),
            (fb.time, fb.step, fb.flags),
            "frame {}",
            fa.index
        );
        assert_eq!(fa.counts, fb.counts, "frame {}", fa.index);
        for (k, f) in ra.spec().fields.iter().enumerate() {
            for c in 0..f.components as usize {
                let (pa, pb) = (ra.plane(fa.index, k, c).unwrap(), rb.plane(fb.index, k, c).unwrap());
                assert!(
                    bytes(pa) == bytes(pb),
                    "frame {} field {} component {c} differs",
                    fa.index,
                    f.name
                );
            }
        }
    }
    ra.frames().len()
}

pub fn checkpoints(p: &Path) -> Vec<u64> {
    let r = FrameReader::open(p).unwrap();
    r.frames()
        .iter()
        .filter(|e| e.is_checkpoint())
        .map(|e| e.index)
        .collect()
}

/// Start `detailflow args`, SIGKILL it once its dump `dump` holds `checkpoints` checkpoint frames,
/// and return how many frames the killed run's dump holds (it must open strictly).
pub fn killed_after_checkpoints(args: &[&str], dump: &Path, checkpoints: usize) -> usize {
    use std::process::Stdio;
    use std::time::{Duration, Instant};
    let mut child = Command::new(env!("CARGO_BIN_EXE_detailflow"))
        .args(args)
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .expect("detailflow starts");
    let t0 = Instant::now();
    loop {
        let n = FrameReader::recover(dump).map_or(0, |r| r.frames().iter().filter(|e| e.is_checkpoint()).count());
        if n >= checkpoints {
            break;
        }
        if let Ok(Some(status)) = child.try_wait() {
            panic!("the run ended ({status}) before it could be killed");
        }
        assert!(t0.elapsed() < Duration::from_secs(60), "no checkpoint within 60 s");
        std::thread::sleep(Duration::from_millis(10));
    }
    child.kill().expect("SIGKILL");
    assert!(!child.wait().unwrap().success(), "the run was killed, not finished");
    let killed = FrameReader::open(dump).expect("a killed run's dump opens strictly");
    killed.frames().len()
}

/// How [`damage`] damages a frame of a dump.
#[derive(Clone, Copy, Debug)]
pub enum Damage {
    /// The file ends in the middle of the frame's payload (a copy cut short, a power loss).
    CutMidFrame,
    /// One byte in the middle of the frame's payload flipped: its checksum fails.
    FlippedByte,
    /// The file ends where the frame starts, while the header still records the frames written.
    CutBeforeFrame,
}

/// Damage frame `k` of `dump` (which must open strictly) as `how` says; returns the bytes left.
pub fn damage(dump: &Path, k: u64, how: Damage) -> Vec<u8> {
    let e = FrameReader::open(dump).unwrap().frame(k).unwrap().clone();
    let mut b = std::fs::read(dump).unwrap();
    let (off, len) = (e.offset as usize, e.len as usize);
    match how {
        Damage::CutMidFrame => b.truncate(off + 64 + (len - 64) / 2),
        Damage::FlippedByte => b[off + 64 + (len - 64) / 2] ^= 0x10,
        Damage::CutBeforeFrame => b.truncate(off),
    }
    std::fs::write(dump, &b).unwrap();
    b
}
