//! `run --checkpoint` / `run --resume`: a run stopped after a checkpoint (by `--until`, or by
//! SIGKILL in the middle of the run) and resumed writes, frame for frame and byte for byte, the
//! dump an uninterrupted run writes: every field of every frame, the checkpoint state included,
//! for a free surface with tracers, with control forces held between updates, and across thread
//! counts. Resume refuses dumps it cannot continue, saying why and which frames are intact.

mod resume_common;
use common::{assert_same_frames, checkpoints, damage, run_err, run_ok, scene, Damage};
use detailflow::io::dump::FrameReader;
use resume_common as common;
use std::path::{Path, PathBuf};
use std::process::Command;

/// A free-surface dam break with tracers, 40 × 25 × 10 cells, a frame every 60 steps.
const FREE_SURFACE: &str = r#"
solver = "lbm"
duration = 0.4
[domain]
size = [0.4, 0.25, 0.1]
resolution = 40
[fluid]
viscosity = 1e-6
gravity = [0.0, -9.81, 0.0]
max_speed = 3.0
free_surface = true
[[liquid]]
box = { min = [0.0, 0.0, 0.0], max = [0.1, 0.2, 0.1] }
[output]
fps = 50
tracers = 3
"#;

/// Attraction into a sphere (control every 32 steps; frames every 40 steps, so checkpoints fall
/// between control updates and the held forces must survive).
const CONTROL: &str = r#"
solver = "lbm"
duration = 0.3
[domain]
size = [0.48, 0.48, 0.48]
resolution = 24
[fluid]
viscosity = 1e-6
gravity = [0.0, -9.81, 0.0]
max_speed = 2.0
free_surface = true
[[liquid]]
box = { min = [0.0, 0.0, 0.0], max = [0.48, 0.16, 0.48] }
[control]
mode = "detail_preserving"
interval = 32
fade_gravity = true
[[control.set]]
name = "target"
sphere = { centre = [0.24, 0.25, 0.24], radius = 0.08 }
spacing = 0.04
w_a = 200.0
w_v = 5.0
[output]
fps = 25
"#;

/// A tap over an empty tank with a drain (a smaller `data/scenes/tap.toml`): inflow and outflow
/// cells, whose mass counts the checkpoints carry.
const TAP: &str = r#"
solver = "lbm"
duration = 0.3
[domain]
size = [0.2, 0.15, 0.1]
resolution = 20
[fluid]
viscosity = 1e-6
gravity = [0.0, -9.81, 0.0]
max_speed = 3.0
free_surface = true
[[inflow]]
box = { min = [0.0, 0.1, 0.04], max = [0.02, 0.13, 0.06] }
velocity = [1.0, 0.0, 0.0]
[[outflow]]
box = { min = [0.16, 0.0, 0.0], max = [0.2, 0.02, 0.04] }
[output]
fps = 25
"#;

/// `summary.json`'s number under `key`.
fn summary_number(dir: &Path, key: &str) -> f64 {
    let text = std::fs::read_to_string(dir.join("summary.json")).unwrap();
    let at = text
        .find(&format!("\"{key}\""))
        .unwrap_or_else(|| panic!("no `{key}` in {text}"));
    let rest = text[at + key.len() + 2..].trim_start_matches([':', ' ']);
    let end = rest.find([',', '\n', '}']).unwrap();
    rest[..end].trim().parse().unwrap()
}

/// The inflow/outflow counts survive a checkpoint: the resumed run reports the same mass balance
/// (mass in, mass out, balance error) as the uninterrupted one, to the bit, and the same frames.
#[test]
fn resume_keeps_the_mass_balance_of_inflows_and_outflows() {
    let dir = scratch("tap");
    let s = scene(&dir, "tap", TAP);
    let (s, a, b) = (s.to_str().unwrap(), dir.join("a"), dir.join("b"));
    let (a_s, b_s) = (a.to_str().unwrap(), b.to_str().unwrap());
    run_ok(&["run", s, "--out", a_s, "--checkpoint", "0.08"]);
    run_ok(&["run", s, "--out", b_s, "--checkpoint", "0.08", "--until", "0.17"]);
    let out = run_ok(&["run", s, "--out", b_s, "--resume", "--threads", "1"]);
    assert!(out.contains("mass balance"), "{out}");
    let r = FrameReader::open(b.join("run.dfd")).unwrap();
    assert!(r.spec().fields.iter().any(|f| f.name == "state.open"));
    drop(r);
    assert_same_frames(&a.join("run.dfd"), &b.join("run.dfd"));
    let mass_in = summary_number(&a, "mass_in");
    assert!(mass_in > 10.0, "the tap pours: {mass_in}");
    for key in ["mass_in", "mass_out", "mass_balance_error"] {
        assert_eq!(
            summary_number(&a, key).to_bits(),
            summary_number(&b, key).to_bits(),
            "{key}"
        );
    }
    std::fs::remove_dir_all(&dir).ok();
}

fn scratch(name: &str) -> PathBuf {
    common::scratch("resume", name)
}

#[test]
fn resume_after_until_gives_the_frames_of_an_uninterrupted_run_free_surface_tracers() {
    let dir = scratch("fs");
    let s = scene(&dir, "fs", FREE_SURFACE);
    let (s, a, b) = (s.to_str().unwrap(), dir.join("a"), dir.join("b"));
    let (a_s, b_s) = (a.to_str().unwrap(), b.to_str().unwrap());
    run_ok(&["run", s, "--out", a_s, "--checkpoint", "0.1", "--threads", "2"]);
    // stopped at 0.25 s: the checkpoint of 0.2 s is the last; frames at 0.22 and 0.24 s come after
    run_ok(&[
        "run",
        s,
        "--out",
        b_s,
        "--checkpoint",
        "0.1",
        "--until",
        "0.25",
        "--threads",
        "1",
    ]);
    let out = run_ok(&["run", s, "--out", b_s, "--resume", "--threads", "2"]);
    assert!(
        out.contains("from checkpoint frame 10 (step 600") && out.contains("2 later frame(s) dropped"),
        "{out}"
    );
    assert_eq!(assert_same_frames(&a.join("run.dfd"), &b.join("run.dfd")), 21);
    // 0.1 s = 5 frames; the last frame is a checkpoint too
    assert_eq!(checkpoints(&a.join("run.dfd")), vec![5, 10, 15, 20]);
    // a completed run resumes from its last frame and, with a later end, continues
    run_ok(&["run", s, "--out", b_s, "--resume", "--until", "0.5"]);
    assert_eq!(FrameReader::open(b.join("run.dfd")).unwrap().frames().len(), 26);
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn resume_keeps_held_control_forces() {
    let dir = scratch("ctl");
    let s = scene(&dir, "ctl", CONTROL);
    let (s, a, b) = (s.to_str().unwrap(), dir.join("a"), dir.join("b"));
    let (a_s, b_s) = (a.to_str().unwrap(), b.to_str().unwrap());
    run_ok(&["run", s, "--out", a_s, "--checkpoint", "0.04"]);
    run_ok(&[
        "run",
        s,
        "--out",
        b_s,
        "--checkpoint",
        "0.04",
        "--until",
        "0.13",
        "--threads",
        "1",
    ]);
    let out = run_ok(&["run", s, "--out", b_s, "--resume"]);
    assert!(out.contains("from checkpoint frame 3"), "{out}");
    let r = FrameReader::open(b.join("run.dfd")).unwrap();
    let step = r.frame(3).unwrap().step;
    assert!(
        step % 32 != 0,
        "the checkpoint at step {step} lies between control updates"
    );
    assert!(r.spec().fields.iter().any(|f| f.name == "state.ctl_forced"));
    drop(r);
    assert_same_frames(&a.join("run.dfd"), &b.join("run.dfd"));
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn a_killed_run_resumes_to_the_frames_of_an_uninterrupted_run() {
    let dir = scratch("kill");
    // 50 × 31 × 12 cells, 0.8 s: a few seconds of stepping, a checkpoint every 0.1 s
    let text = FREE_SURFACE
        .replace("duration = 0.4", "duration = 0.8")
        .replace("resolution = 40", "resolution = 50");
    let s = scene(&dir, "kill", &text);
    let (s, a, b) = (s.to_str().unwrap(), dir.join("a"), dir.join("b"));
    let (a_s, b_s) = (a.to_str().unwrap(), b.to_str().unwrap());
    // kill the run after its second checkpoint (frame 10)
    let dump = b.join("run.dfd");
    let frames = common::killed_after_checkpoints(&["run", s, "--out", b_s, "--checkpoint", "0.1"], &dump, 2);
    let total = 41;
    assert!(frames < total, "killed after {frames} of {total} frames");
    run_ok(&["run", s, "--out", b_s, "--resume"]);
    run_ok(&["run", s, "--out", a_s, "--checkpoint", "0.1"]);
    assert_eq!(assert_same_frames(&a.join("run.dfd"), &dump), total);
    std::fs::remove_dir_all(&dir).ok();
}

/// A dump damaged after its last checkpoint (cut in the middle of a frame, a flipped byte, cut
/// before a frame the header records) resumes from that checkpoint, saying what was damaged and
/// what is simulated again, to the frames of an uninterrupted run; damage to the last checkpoint
/// itself resumes from the one before.
#[test]
fn a_dump_damaged_after_a_checkpoint_resumes_to_the_frames_of_an_uninterrupted_run() {
    let dir = scratch("damaged");
    let s = scene(&dir, "fs", FREE_SURFACE);
    let (s, a) = (s.to_str().unwrap(), dir.join("a"));
    run_ok(&["run", s, "--out", a.to_str().unwrap(), "--checkpoint", "0.1"]);
    // stopped at 0.25 s: frames 0–12, checkpoints at 0.1 and 0.2 s
    let stopped = dir.join("stopped");
    let stopped_s = stopped.to_str().unwrap();
    run_ok(&["run", s, "--out", stopped_s, "--checkpoint", "0.1", "--until", "0.25"]);
    let stopped = stopped.join("run.dfd");
    assert_eq!(checkpoints(&stopped), vec![5, 10]);
    assert_eq!(FrameReader::open(&stopped).unwrap().frames().len(), 13);
    for (k, how, damaged, from, dropped) in [
        (
            12,
            Damage::CutMidFrame,
            "frame 12 is truncated",
            "frame 10 (step 600",
            "frame 11 (intact) and the damaged frame 12",
        ),
        (
            12,
            Damage::FlippedByte,
            "frame 12 at byte",
            "frame 10 (step 600",
            "frame 11 (intact) and the damaged frame 12",
        ),
        (
            12,
            Damage::CutBeforeFrame,
            "records 13 frames but only 12",
            "frame 10 (step 600",
            "frame 11 (intact) and the damaged frame 12",
        ),
        (
            10,
            Damage::FlippedByte,
            "frame 10 at byte",
            "frame 5 (step 300",
            "frames 6–9 (intact) and the damaged frame 10",
        ),
    ] {
        let b = dir.join(format!("b-{k}-{how:?}"));
        std::fs::create_dir_all(&b).unwrap();
        let dump = b.join("run.dfd");
        std::fs::copy(&stopped, &dump).unwrap();
        damage(&dump, k, how);
        assert!(FrameReader::open(&dump).is_err(), "{how:?} damages the dump");
        let out = run_ok(&["run", s, "--out", b.to_str().unwrap(), "--resume"]);
        assert!(
            out.contains("damaged ")
                && out.contains(damaged)
                && out.contains(&format!("from checkpoint {from}"))
                && out.contains(dropped),
            "frame {k} {how:?}: {out}"
        );
        assert_eq!(assert_same_frames(&a.join("run.dfd"), &dump), 21, "frame {k} {how:?}");
    }
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn resume_refuses_what_it_cannot_continue() {
    let dir = scratch("refuse");
    let s = scene(&dir, "fs", FREE_SURFACE);
    let other = scene(&dir, "other", &FREE_SURFACE.replace("tracers = 3", "tracers = 4"));
    let (s, other) = (s.to_str().unwrap(), other.to_str().unwrap());
    let (a, a_s) = (dir.join("a"), dir.join("a").to_str().unwrap().to_string());
    // nothing there yet
    let e = run_err(&["run", s, "--out", &a_s, "--resume"]);
    assert!(e.contains("no dump") && e.contains("--checkpoint"), "{e}");
    // a dump without checkpoints
    run_ok(&["run", s, "--out", &a_s, "--until", "0.1"]);
    let e = run_err(&["run", s, "--out", &a_s, "--resume"]);
    assert!(e.contains("--checkpoint SECONDS"), "{e}");
    // a dump of another scene (here: another scene file)
    run_ok(&["run", s, "--out", &a_s, "--until", "0.05", "--checkpoint", "0.04"]);
    let dump = a.join("run.dfd");
    assert_eq!(checkpoints(&dump), vec![2], "one checkpoint");
    let before = std::fs::read(&dump).unwrap();
    let e = run_err(&["run", other, "--out", &a_s, "--resume"]);
    assert!(e.contains("another scene"), "{e}");
    // its only checkpoint damaged (cut short, a flipped byte): the message names the damage, the
    // intact frames and that none of them is a checkpoint
    for (how, says) in [
        (Damage::CutMidFrame, "frame 2 is truncated"),
        (Damage::FlippedByte, "checksum mismatch"),
    ] {
        std::fs::write(&dump, &before).unwrap();
        let bad = damage(&dump, 2, how);
        let e = run_err(&["run", s, "--out", &a_s, "--resume"]);
        assert!(
            e.contains(says)
                && e.contains("frames 0–1 are intact")
                && e.contains("no intact frame before the damage is a checkpoint")
                && e.contains("without --resume"),
            "{how:?}: {e}"
        );
        assert_eq!(std::fs::read(&dump).unwrap(), bad, "a refused dump is left as it was");
    }
    // a damaged file header (a byte of the scene hash): nothing in the file can be trusted
    let mut bad = before.clone();
    bad[17] ^= 0x01;
    std::fs::write(&dump, &bad).unwrap();
    let e = run_err(&["run", s, "--out", &a_s, "--resume"]);
    assert!(
        e.contains("header checksum mismatch") && e.contains("file header is damaged"),
        "{e}"
    );
    assert_eq!(std::fs::read(&dump).unwrap(), bad, "a refused dump is left as it was");
    // not a dump at all
    std::fs::write(&dump, b"hello, world, this is no frame dump").unwrap();
    let e = run_err(&["run", s, "--out", &a_s, "--resume"]);
    assert!(e.contains("not a detailflow frame dump"), "{e}");
    std::fs::remove_dir_all(&dir).ok();
}

/// Overwrite `value` at the first float of field `field` (component 0) of checkpoint frame `k`,
/// with the frame's checksum recomputed, as a foreign or faulty writer would leave it.
fn poison(dump: &Path, k: u64, field: &str, value: f32) {
    use detailflow::io::dump::format::FrameHeader;
    use detailflow::io::dump::format::{plane_offset, FRAME_HEADER_LEN};
    use detailflow::io::dump::Xxh64;
    let (at, off, len) = {
        let r = FrameReader::open(dump).unwrap();
        let e = r.frame(k).unwrap().clone();
        let f = r.field_index(field).unwrap();
        let (rel, _) = plane_offset(&r.spec().fields, &e.counts, f, 0).unwrap();
        let at = (e.offset + FRAME_HEADER_LEN as u64 + rel) as usize;
        (at, e.offset as usize, e.len as usize)
    };
    let mut b = std::fs::read(dump).unwrap();
    b[at..at + 4].copy_from_slice(&value.to_le_bytes());
    let mut h: FrameHeader = bytemuck::pod_read_unaligned(&b[off..off + 64]);
    h.checksum = 0;
    let mut x = Xxh64::new();
    x.update(bytemuck::bytes_of(&h));
    x.update(&b[off + 64..off + len]);
    h.checksum = x.finish();
    b[off..off + 64].copy_from_slice(bytemuck::bytes_of(&h));
    std::fs::write(dump, b).unwrap();
}

/// A checkpoint whose values are not a state (its checksums hold): refused naming the field,
/// the dump left as it was, instead of a run that completes with a NaN mass drift.
#[test]
fn resume_refuses_checkpoint_values_that_are_not_a_state() {
    let dir = scratch("values");
    let s = scene(&dir, "fs", FREE_SURFACE);
    let s = s.to_str().unwrap();
    for (field, value, says) in [
        ("state.df", f32::NAN, "not a finite number"),
        ("state.fill", 2.0, "outside the fill range"),
        ("tracers", f32::INFINITY, "outside the lattice"),
    ] {
        let out = dir.join(field.replace('.', "_"));
        let o = out.to_str().unwrap();
        run_ok(&["run", s, "--out", o, "--until", "0.1", "--checkpoint", "0.04"]);
        let dump = out.join("run.dfd");
        let k = *checkpoints(&dump).last().unwrap();
        poison(&dump, k, field, value);
        let before = std::fs::read(&dump).unwrap();
        let e = run_err(&["run", s, "--out", o, "--resume"]);
        assert!(e.contains(&format!("frame {k}")) && e.contains(says), "{field}: {e}");
        assert_eq!(std::fs::read(&dump).unwrap(), before, "the dump is left as it was");
    }
}

/// The scene path as written is not part of the scene's identity: a run started as `fs.toml`
/// resumes as `./fs.toml`.
#[test]
fn resume_takes_the_scene_file_under_another_spelling() {
    let dir = scratch("spelling");
    scene(&dir, "fs", FREE_SURFACE);
    let run = |s: &str, extra: &[&str]| {
        let mut args = vec!["run", s, "--out", "out", "--checkpoint", "0.04"];
        args.extend_from_slice(extra);
        let o = Command::new(env!("CARGO_BIN_EXE_detailflow"))
            .args(&args)
            .current_dir(&dir)
            .output()
            .unwrap();
        assert!(o.status.success(), "{args:?}: {}", String::from_utf8_lossy(&o.stderr));
        String::from_utf8_lossy(&o.stdout).to_string()
    };
    run("fs.toml", &["--until", "0.08"]);
    let text = run("./fs.toml", &["--resume", "--until", "0.12"]);
    assert!(text.contains("resuming"), "{text}");
}
