//! `run SCENE.toml --checkpoint` / `--resume` for SPH scenes: a run stopped after a checkpoint
//! (by `--until`, between two frame times or on one) and resumed writes, frame for frame and
//! byte for byte, the dump an uninterrupted run writes: every field of every frame, the
//! checkpoint state included. The scenes carry what a step takes over from the one before:
//! DFSPH warm starts with wall rows (`sph.wall_pressure`), a control change held over several
//! steps, removed particles' counts, and the WCSPH state equation. Resume refuses dumps it cannot
//! continue, saying why.

mod resume_common;
use detailflow::io::dump::FrameReader;
use resume_common::{assert_same_frames, checkpoints, damage, run_err, run_ok, scene, Damage};
use std::path::PathBuf;

fn scratch(name: &str) -> PathBuf {
    resume_common::scratch("resume-sph", name)
}

/// 500 particles in a 0.2 m box, DFSPH with wall rows, a sphere of control particles updated
/// every 3 steps (so checkpoints fall between two updates); frames every 0.04 s.
const CONTROL: &str = r#"
solver = "sph"
duration = 0.3
[domain]
size = [0.2, 0.2, 0.2]
[fluid]
viscosity = 1e-6
gravity = [0.0, -9.81, 0.0]
[sph]
spacing = 0.02
wall_pressure = true
[[liquid]]
box = { min = [0.0, 0.0, 0.0], max = [0.2, 0.1, 0.2] }
[control]
mode = "detail_preserving"
interval = 3
[[control.set]]
name = "ball"
sphere = { centre = [0.1, 0.12, 0.1], radius = 0.05 }
w_a = 300.0
w_v = 10.0
[output]
fps = 25
checkpoint = 0.08
"#;

/// A WCSPH column collapsing in a tank, no control.
const WCSPH: &str = r#"
solver = "sph"
duration = 0.25
[domain]
size = [0.3, 0.2, 0.1]
[fluid]
viscosity = 1e-6
gravity = [0.0, -9.81, 0.0]
[sph]
spacing = 0.02
pressure = "wcsph"
[[liquid]]
box = { min = [0.0, 0.0, 0.0], max = [0.1, 0.16, 0.1] }
[output]
fps = 25
"#;

fn path(p: &std::path::Path) -> &str {
    p.to_str().unwrap()
}

/// Stopped between two frame times (0.14 s: the end checkpoint is dropped on resume) and on
/// a frame time (0.16 s), resumed at another thread count: the uninterrupted run's frames.
#[test]
fn resumed_sph_runs_write_the_frames_of_an_uninterrupted_run() {
    let dir = scratch("control");
    let s = scene(&dir, "c", CONTROL);
    let whole = dir.join("whole");
    run_ok(&["run", path(&s), "--out", path(&whole), "--threads", "2"]);
    let marks = checkpoints(&whole.join("run.dfd"));
    // every second frame (0.08 s at 25 fps) and the last step
    assert!(
        marks.len() >= 4 && marks.contains(&2) && marks.contains(&4),
        "{marks:?}"
    );
    for stop in ["0.14", "0.16"] {
        let part = dir.join(format!("part-{stop}"));
        run_ok(&["run", path(&s), "--out", path(&part), "--until", stop, "--threads", "1"]);
        let cut = checkpoints(&part.join("run.dfd"));
        assert!(cut.last().is_some(), "the stopped run ends on a checkpoint");
        let text = run_ok(&["run", path(&s), "--out", path(&part), "--resume", "--threads", "2"]);
        assert!(text.contains("resuming") && text.contains("completed"), "{text}");
        let n = assert_same_frames(&whole.join("run.dfd"), &part.join("run.dfd"));
        assert!(n >= 8, "{n} frames");
    }
    // resuming a finished run that ended between two frame times takes no step and keeps its
    // end checkpoint (dropped on reopening, written again)
    let again = dir.join("again");
    std::fs::create_dir_all(&again).unwrap();
    std::fs::copy(whole.join("run.dfd"), again.join("run.dfd")).unwrap();
    let text = run_ok(&["run", path(&s), "--out", path(&again), "--resume"]);
    assert!(text.contains("resuming"), "{text}");
    assert_same_frames(&whole.join("run.dfd"), &again.join("run.dfd"));
    assert_eq!(checkpoints(&again.join("run.dfd")), marks);
}

/// A state-equation solver (nothing carried outside the planes), checkpoints from the command line.
#[test]
fn resume_of_a_wcsph_run() {
    let dir = scratch("wcsph");
    let s = scene(&dir, "w", WCSPH);
    let (whole, part) = (dir.join("whole"), dir.join("part"));
    run_ok(&["run", path(&s), "--out", path(&whole), "--checkpoint", "0.04"]);
    run_ok(&[
        "run",
        path(&s),
        "--out",
        path(&part),
        "--checkpoint",
        "0.04",
        "--until",
        "0.1",
    ]);
    run_ok(&["run", path(&s), "--out", path(&part), "--resume"]);
    assert_same_frames(&whole.join("run.dfd"), &part.join("run.dfd"));
}

#[test]
fn sph_resume_refuses_what_it_cannot_continue() {
    let dir = scratch("refuse");
    let s = scene(&dir, "w", WCSPH);
    let out = dir.join("out");
    // nothing to resume
    let e = run_err(&["run", path(&s), "--out", path(&out), "--resume"]);
    assert!(e.contains("there is no dump") && e.contains("--checkpoint"), "{e}");
    // a dump without checkpoint fields
    run_ok(&["run", path(&s), "--out", path(&out), "--until", "0.05"]);
    let e = run_err(&["run", path(&s), "--out", path(&out), "--resume"]);
    assert!(e.contains("fields") && e.contains("--checkpoint SECONDS"), "{e}");
    // another scene file
    run_ok(&[
        "run",
        path(&s),
        "--out",
        path(&out),
        "--until",
        "0.05",
        "--checkpoint",
        "0.04",
    ]);
    let other = scene(&dir, "w", &WCSPH.replace("duration = 0.25", "duration = 0.3"));
    let e = run_err(&["run", path(&other), "--out", path(&out), "--resume"]);
    assert!(e.contains("another scene"), "{e}");
    let s = scene(&dir, "w", WCSPH);
    // another frame rate
    let e = run_err(&["run", path(&s), "--out", path(&out), "--resume", "--fps", "50"]);
    assert!(e.contains("--fps the dump was written with"), "{e}");
    // frames are needed
    let e = run_err(&["run", path(&s), "--checkpoint", "0.04"]);
    assert!(e.contains("need frames"), "{e}");
    // and a checkpoint interval must be a positive time
    let e = run_err(&["run", path(&s), "--out", path(&out), "--checkpoint=-1"]);
    assert!(e.contains("positive"), "{e}");
    // after the refusals the dump still resumes
    let text = run_ok(&["run", path(&s), "--out", path(&out), "--resume", "--until", "0.1"]);
    assert!(text.contains("resuming"), "{text}");
}

/// A dump damaged after a checkpoint resumes from the last checkpoint before the damage to the
/// frames of an uninterrupted run: the end checkpoint (between two frame times) cut in the
/// middle, a flipped byte in the frame of a checkpoint, the file cut before a frame the header
/// records.
#[test]
fn a_damaged_sph_dump_resumes_from_its_last_intact_checkpoint() {
    let dir = scratch("damaged");
    let s = scene(&dir, "w", WCSPH);
    let whole = dir.join("whole");
    run_ok(&["run", path(&s), "--out", path(&whole), "--checkpoint", "0.08"]);
    let full = whole.join("run.dfd");
    // frames at 0, 0.04, …, 0.24 s and the end checkpoint at 0.25 s
    assert_eq!(checkpoints(&full), vec![2, 4, 6, 7]);
    for (k, how, damaged, from, dropped) in [
        (
            7,
            Damage::CutMidFrame,
            "frame 7 is truncated",
            "frame 6 ",
            ": the damaged frame 7",
        ),
        (
            6,
            Damage::FlippedByte,
            "frame 6 at byte",
            "frame 4 ",
            "frame 5 (intact) and the damaged frame 6",
        ),
        (
            5,
            Damage::CutBeforeFrame,
            "records 8 frames but only 5",
            "frame 4 ",
            ": the damaged frame 5",
        ),
    ] {
        let part = dir.join(format!("part-{k}"));
        std::fs::create_dir_all(&part).unwrap();
        let dump = part.join("run.dfd");
        std::fs::copy(&full, &dump).unwrap();
        damage(&dump, k, how);
        assert!(FrameReader::open(&dump).is_err(), "{how:?} damages the dump");
        let text = run_ok(&["run", path(&s), "--out", path(&part), "--resume", "--threads", "1"]);
        assert!(
            text.contains("damaged ")
                && text.contains(damaged)
                && text.contains(&format!("from checkpoint {from}"))
                && text.contains(dropped),
            "frame {k} {how:?}: {text}"
        );
        assert_eq!(assert_same_frames(&full, &dump), 8, "frame {k} {how:?}");
    }
    std::fs::remove_dir_all(&dir).ok();
}

/// A dump whose only checkpoint is damaged, or whose file header is, is refused with the damage
/// named and left as it is.
#[test]
fn sph_resume_refuses_a_dump_without_an_intact_checkpoint() {
    let dir = scratch("no-intact");
    let s = scene(&dir, "w", WCSPH);
    let out = dir.join("out");
    run_ok(&[
        "run",
        path(&s),
        "--out",
        path(&out),
        "--checkpoint",
        "0.08",
        "--until",
        "0.05",
    ]);
    let dump = out.join("run.dfd");
    // frames at 0 and 0.04 s, the end checkpoint at 0.05 s
    assert_eq!(checkpoints(&dump), vec![2]);
    let before = std::fs::read(&dump).unwrap();
    let bad = damage(&dump, 2, Damage::CutMidFrame);
    let e = run_err(&["run", path(&s), "--out", path(&out), "--resume"]);
    assert!(
        e.contains("frame 2 is truncated")
            && e.contains("frames 0–1 are intact")
            && e.contains("no intact frame before the damage is a checkpoint")
            && e.contains("without --resume"),
        "{e}"
    );
    assert_eq!(std::fs::read(&dump).unwrap(), bad, "a refused dump is left as it was");
    let mut bad = before.clone();
    bad[40] ^= 0x01;
    std::fs::write(&dump, &bad).unwrap();
    let e = run_err(&["run", path(&s), "--out", path(&out), "--resume"]);
    assert!(e.contains("file header is damaged"), "{e}");
    assert_eq!(std::fs::read(&dump).unwrap(), bad, "a refused dump is left as it was");
    std::fs::remove_dir_all(&dir).ok();
}

/// SIGKILL in the middle of the shipped SPH dam break (after its second checkpoint), then
/// `--resume`: the frames of an uninterrupted run.
#[test]
fn a_killed_sph_run_resumes_to_the_frames_of_an_uninterrupted_run() {
    let dir = scratch("kill");
    let s = concat!(env!("CARGO_MANIFEST_DIR"), "/data/scenes/dam_break_sph.toml");
    let (a, b) = (dir.join("a"), dir.join("b"));
    let dump = b.join("run.dfd");
    let args = ["run", s, "--out", path(&b), "--checkpoint", "0.08", "--until", "0.4"];
    let (frames, total) = (resume_common::killed_after_checkpoints(&args, &dump, 2), 11);
    assert!(frames < total, "killed after {frames} of {total} frames");
    run_ok(&["run", s, "--out", path(&b), "--resume", "--until", "0.4"]);
    run_ok(&["run", s, "--out", path(&a), "--checkpoint", "0.08", "--until", "0.4"]);
    assert_eq!(assert_same_frames(&a.join("run.dfd"), &dump), total);
    std::fs::remove_dir_all(&dir).ok();
}

/// A checkpoint of a build that spread each control change over the update interval holds
/// `ControlX` planes (the rest of the spread change); this build applies a change at once, so
/// it refuses such a checkpoint, saying why, and takes the same checkpoint without them.
#[test]
fn a_checkpoint_holding_a_spread_control_change_is_refused() {
    use detailflow::io::sph_checkpoint::{self, RunState};
    use detailflow::io::sph_frames::{SphFrames, SphLayout};
    use detailflow::par::Par;
    use detailflow::sph::{box_lattice, Attr, Boundary, CubicSpline, Dfsph, SphConfig, SphSolver};
    let par = Par::Seq;
    let d = 0.05;
    let solver = || {
        let mut walls = Boundary::new();
        walls.add_tank([0.0; 3], [0.4, 0.4, 0.4], d, 2, false);
        let cfg = SphConfig::water(d, ([-0.2; 3], [0.6, 0.6, 0.6]));
        let mut sph = SphSolver::<CubicSpline, _>::new(cfg, Dfsph::default(), walls, &par).unwrap();
        sph.add_fluid(&box_lattice([0.0; 3], [0.2, 0.2, 0.2], d), |_| [0.0; 3])
            .unwrap();
        sph
    };
    let dir = scratch("spread_control_checkpoint");
    let run = RunState {
        frame_dt: 0.01,
        ..RunState::default()
    };
    let layout = SphLayout {
        checkpoints: true,
        ..SphLayout::default()
    };
    for spread in [false, true] {
        let mut sph = solver();
        sph.step(&par).unwrap();
        if spread {
            sph.particles_mut().ensure(Attr::ControlX);
        }
        let path = dir.join(format!("spread_{spread}.dfd"));
        let mut frames = SphFrames::create_with(&path, &sph, 0, 1, layout).unwrap();
        frames.write_checkpoint(&sph, None, &run).unwrap();
        frames.finish().unwrap();
        let reader = FrameReader::open(&path).unwrap();
        let restored = sph_checkpoint::restore(&reader, 0, &mut solver(), None);
        match (spread, restored) {
            (false, Ok(_)) => {}
            (true, Err(e)) => assert!(
                e.to_string()
                    .contains("earlier build, which spread each control change"),
                "{e}"
            ),
            (s, r) => panic!("spread {s}: {:?}", r.map(|_| ())),
        }
    }
    let _ = std::fs::remove_dir_all(&dir);
}
