//! Recorded control particles (paper §3.1): LBM tracers and SPH particles written to frame dumps
//! and read back as [`Recording`]s.
//!
//! * LBM: tracer positions read back equal the in-memory positions bit for bit (f32 stored as is).
//! * SPH with `track_ids` and a reorder every 2 steps: the particles read back by id equal the
//!   in-memory positions looked up by id bit for bit, and each trajectory is continuous: the largest
//!   jump between frames (one per step) stays below d/2 for spacing d. The CFL step keeps
//!   `dt |v| ≤ 0.4 d` before the kick and the kick adds at most `0.4² d` more (measured: 0.17 d). The
//!   same rows taken by index jump by more than 4 d (measured: 11 d), since they are reordered.
//! * Selections, errors that name the file, frame and what to change, and a truncated dump.
//!
//! Each test runs well under a second at the test profile's opt-level 3.

use detailflow::control::recorded::{
    read_recording, read_recording_with, OnMissing, ReadOptions, RecordedError, Recording, Selection,
};
use detailflow::io::dump::{DumpError, DumpSpec, ElemType, FieldData, FieldSpec, FrameReader, FrameWriter};
use detailflow::io::frames::LbmFrames;
use detailflow::io::sph_frames::SphFrames;
use detailflow::lbm::{LbmConfig, LbmSolver, Tracers};
use detailflow::par::Par;
use detailflow::sph::{box_lattice, Boundary, CubicSpline, Dfsph, SphConfig, SphSolver};
use std::f32::consts::TAU;
use std::path::{Path, PathBuf};

fn temp(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("detailflow-control-recorded-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(name)
}

fn bits(p: [f32; 3]) -> [u32; 3] {
    p.map(f32::to_bits)
}

/// A periodic 16×12×8 lattice with a swirling flow, tracers in every second cell; a frame every
/// 10 steps. Returns the tracer positions and times of each frame as held in memory.
fn lbm_run(path: &Path) -> (Vec<Vec<[f32; 3]>>, Vec<f64>) {
    let size = [16, 12, 8];
    let mut s = LbmSolver::new(LbmConfig::periodic(size, 0.8)).unwrap();
    s.initialise(|x, y, _| {
        let (fx, fy) = (x as f32 / size[0] as f32, y as f32 / size[1] as f32);
        (1.0, [0.05 * (TAU * fy).sin(), 0.04 * (TAU * fx).cos(), 0.01])
    });
    let mut tracers = Tracers::seed_liquid(&s, 2);
    assert_eq!(tracers.len(), 8 * 6 * 4);
    let par = Par::threads(1).unwrap();
    let dt = 1e-3; // s per lattice step (any value: the times are stored as given)
    let mut frames = LbmFrames::create_with_tracers(path, &s, 7, 10, tracers.len()).unwrap();
    let mut held = Vec::new();
    let mut times = Vec::new();
    let snapshot = |t: &Tracers| (0..t.len()).map(|k| [t.x[k], t.y[k], t.z[k]]).collect::<Vec<_>>();
    frames.write(&s, Some(&tracers), 0.0).unwrap();
    held.push(snapshot(&tracers));
    times.push(0.0);
    for step in 1..=120u64 {
        s.step(&par);
        tracers.advect(&s);
        if frames.due(step) {
            frames.write(&s, Some(&tracers), step as f64 * dt).unwrap();
            held.push(snapshot(&tracers));
            times.push(step as f64 * dt);
        }
    }
    assert_eq!(frames.finish().unwrap(), 13);
    (held, times)
}

#[test]
fn lbm_tracers_read_back_exactly() {
    let path = temp("lbm.dfd");
    let (held, times) = lbm_run(&path);
    let rec = read_recording(&path, "tracers", &Selection::All).unwrap();
    assert_eq!(rec.times, times);
    assert_eq!(rec.len(), held.len());
    assert_eq!(rec.particles(), 192);
    for (f, (got, want)) in rec.frames.iter().zip(&held).enumerate() {
        for (k, (g, w)) in got.iter().zip(want).enumerate() {
            assert_eq!(bits(*g), bits(*w), "frame {f}, tracer {k}");
        }
    }
    // the tracers moved: the flow reaches 0.05 cells per step, 120 steps
    let moved = held[0]
        .iter()
        .zip(&held[12])
        .map(|(a, b)| (a[0] - b[0]).abs())
        .fold(0.0, f32::max);
    assert!(moved > 1.0, "tracers moved {moved} cells");

    // selections without ids work on indices
    let every = read_recording(&path, "tracers", &Selection::Every(5)).unwrap();
    assert_eq!(every.particles(), 192usize.div_ceil(5));
    assert_eq!(bits(every.frames[7][3]), bits(held[7][15]));
    let first = read_recording(&path, "tracers", &Selection::First(4)).unwrap();
    assert_eq!(first.particles(), 4);
    assert_eq!(bits(first.frames[12][3]), bits(held[12][3]));

    // cell units to metres: 1 cell = 0.01 m, corner at (1, 2, 3) m (|error| ≤ 1 ulp of ~1 m)
    let m = rec.clone().scaled(0.01, [1.0, 2.0, 3.0]);
    let (p, q) = (rec.frames[5][9], m.frames[5][9]);
    for a in 0..3 {
        assert!((q[a] - (p[a] * 0.01 + [1.0, 2.0, 3.0][a])).abs() <= 2e-7, "axis {a}");
    }
    assert_eq!(m.times, rec.times);
}

#[test]
fn lbm_frames_refuse_tracers_that_do_not_match_the_dump() {
    let s = LbmSolver::new(LbmConfig::periodic([4, 4, 4], 0.8)).unwrap();
    let t = Tracers::new(&[[0.5; 3], [1.5; 3]]);
    let mut with = LbmFrames::create_with_tracers(&temp("with.dfd"), &s, 0, 1, 3).unwrap();
    assert_eq!(with.tracer_count(), Some(3));
    let e = with.write(&s, None, 0.0).unwrap_err().to_string();
    assert!(e.contains("3 tracers") && e.contains("pass them"), "{e}");
    let e = with.write(&s, Some(&t), 0.0).unwrap_err().to_string();
    assert!(e.contains("3 tracers") && e.contains("2 (x)"), "{e}");
    assert_eq!(with.frames(), 0);
    let mut without = LbmFrames::create(&temp("without.dfd"), &s, 0, 1).unwrap();
    let e = without.write(&s, Some(&t), 0.0).unwrap_err().to_string();
    assert!(e.contains("create_with_tracers"), "{e}");
    without.write(&s, None, 0.0).unwrap();
    assert_eq!(without.finish().unwrap(), 1);
}

/// A column of water collapsing in a closed tank, ids tracked, reordered every 2 steps, a frame
/// every step. Returns, per frame, the in-memory positions indexed by id, and the particle count.
fn sph_run(path: &Path, steps: u64) -> (Vec<Vec<[f32; 3]>>, usize) {
    let d = 0.025;
    let par = Par::threads(1).unwrap();
    let mut walls = Boundary::new();
    walls.add_tank([0.0; 3], [0.4, 0.4, 0.2], d, 2, false);
    let mut cfg = SphConfig::water(d, ([-0.1; 3], [0.5, 0.5, 0.3]));
    cfg.track_ids = true;
    cfg.reorder_interval = 2;
    cfg.dt_max = 2e-3;
    let mut sph = SphSolver::<CubicSpline, _>::new(cfg, Dfsph::default(), walls, &par).unwrap();
    sph.add_fluid(&box_lattice([0.0; 3], [0.15, 0.3, 0.2], d), |_| [0.0; 3])
        .unwrap();
    let n = sph.particles().len();
    let by_id = |sph: &SphSolver<CubicSpline, Dfsph>| {
        let p = sph.particles();
        let mut out = vec![[f32::NAN; 3]; n];
        for (i, &id) in p.ids().unwrap().iter().enumerate() {
            out[id as usize] = p.position(i);
        }
        out
    };
    let mut frames = SphFrames::create(path, &sph, 9, 1).unwrap();
    assert!(frames.has_ids());
    frames.write(&sph).unwrap();
    let mut held = vec![by_id(&sph)];
    for step in 1..=steps {
        sph.step(&par).unwrap();
        if frames.due(step) {
            frames.write(&sph).unwrap();
            held.push(by_id(&sph));
        }
    }
    assert_eq!(sph.particles().len(), n);
    frames.finish().unwrap();
    (held, n)
}

#[test]
fn sph_particles_are_followed_by_id_through_reordering() {
    let path = temp("sph.dfd");
    let d = 0.025f32;
    let (held, n) = sph_run(&path, 60);
    assert_eq!(n, 6 * 12 * 8);
    let report = read_recording_with(&path, "positions", &Selection::All, &ReadOptions::default()).unwrap();
    let rec = &report.recording;
    assert_eq!(report.ids.as_deref(), Some(&(0..n as u32).collect::<Vec<_>>()[..]));
    assert_eq!((rec.len(), rec.particles()), (61, n));
    assert!(report.damage.is_none() && report.stopped.is_none());
    for (f, (got, want)) in rec.frames.iter().zip(&held).enumerate() {
        for (id, (g, w)) in got.iter().zip(want).enumerate() {
            assert_eq!(bits(*g), bits(*w), "frame {f}, id {id}");
        }
    }
    assert!(rec.times.windows(2).all(|t| t[1] > t[0]));

    // continuity by id; the same rows taken by index are scrambled by the reorders
    let jump =
        |a: [f32; 3], b: [f32; 3]| ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt();
    let by_id = rec
        .frames
        .windows(2)
        .flat_map(|w| w[0].iter().zip(&w[1]).map(|(a, b)| jump(*a, *b)));
    let max_by_id = by_id.fold(0.0, f32::max);
    let r = FrameReader::open(&path).unwrap();
    let mut max_by_index = 0.0f32;
    let mut reordered = 0;
    for f in 1..r.frames().len() as u64 {
        let (a, b) = (pos(&r, f - 1), pos(&r, f));
        max_by_index = a.iter().zip(&b).map(|(a, b)| jump(*a, *b)).fold(max_by_index, f32::max);
        let ids = match r.plane(f, r.field_index("ids").unwrap(), 0).unwrap() {
            detailflow::io::dump::Plane::U32(s) => s.to_vec(),
            _ => unreachable!(),
        };
        reordered += ids.windows(2).any(|w| w[1] < w[0]) as usize;
    }
    println!("largest jump between frames: by id {max_by_id:.4} m, by index {max_by_index:.4} m (d = {d} m)");
    assert!(reordered > 0, "the rows were never reordered: the test proves nothing");
    assert!(max_by_id > 0.0 && max_by_id < 0.5 * d, "by id: {max_by_id} m per frame");
    assert!(max_by_index > 4.0 * d, "by index: {max_by_index} m per frame");

    // selections with ids work on ascending ids
    let first = read_recording(&path, "positions", &Selection::First(10)).unwrap();
    let every = read_recording(&path, "positions", &Selection::Every(7)).unwrap();
    let list = read_recording(&path, "positions", &Selection::Ids(vec![500, 3, 17])).unwrap();
    assert_eq!(
        (first.particles(), every.particles(), list.particles()),
        (10, n.div_ceil(7), 3)
    );
    for f in [0, 31, 60] {
        assert_eq!(bits(first.frames[f][9]), bits(held[f][9]));
        assert_eq!(bits(every.frames[f][4]), bits(held[f][28]));
        assert_eq!(bits(list.frames[f][0]), bits(held[f][500]));
        assert_eq!(bits(list.frames[f][2]), bits(held[f][17]));
    }
    // another 3-component f32 field works the same way
    let v = read_recording(&path, "velocities", &Selection::First(1)).unwrap();
    assert_eq!(v.len(), 61);

    // errors
    let e = read_recording(&path, "tracers", &Selection::All).unwrap_err();
    assert!(matches!(e, RecordedError::NoField { .. }), "{e}");
    let m = e.to_string();
    assert!(m.contains("sph.dfd") && m.contains("`positions`"), "{m}");
    let e = read_recording(&path, "densities", &Selection::All)
        .unwrap_err()
        .to_string();
    assert!(e.contains("1 × f32") && e.contains("3 × f32"), "{e}");
    let e = read_recording(&path, "positions", &Selection::Ids(vec![3, 99_999]))
        .unwrap_err()
        .to_string();
    assert!(e.contains("id 99999") && e.contains("frame 0"), "{e}");
    let e = read_recording(&path, "positions", &Selection::Ids(vec![3, 3]))
        .unwrap_err()
        .to_string();
    assert!(e.contains("id 3 is listed twice"), "{e}");
    let e = read_recording(&path, "positions", &Selection::First(n + 1))
        .unwrap_err()
        .to_string();
    assert!(e.contains(&format!("at most {n}")), "{e}");
    let e = read_recording(&path, "positions", &Selection::Every(0))
        .unwrap_err()
        .to_string();
    assert!(e.contains("k ≥ 1"), "{e}");
}

fn pos(r: &FrameReader, f: u64) -> Vec<[f32; 3]> {
    let [x, y, z] = [0, 1, 2].map(|c| r.f32(f, "positions", c).unwrap());
    (0..x.len()).map(|i| [x[i], y[i], z[i]]).collect()
}

/// A synthetic SPH dump: per frame the particle xs (y = z = 0) and optionally ids.
fn synthetic(name: &str, frames: &[(&[f32], Option<&[u32]>)]) -> PathBuf {
    let path = temp(name);
    let mut spec = DumpSpec::sph(1, frames[0].0.len() as u64).with(FieldSpec::per_frame("positions", ElemType::F32, 3));
    if frames[0].1.is_some() {
        spec = spec.with(FieldSpec::per_frame("ids", ElemType::U32, 1));
    }
    let mut w = FrameWriter::create(&path, spec).unwrap();
    for (f, (x, ids)) in frames.iter().enumerate() {
        let zero = vec![0.0f32; x.len()];
        let mut fields = vec![FieldData::F32x3([x, &zero, &zero])];
        if let Some(ids) = ids {
            fields.push(FieldData::U32(ids));
        }
        w.append(f as f64 * 0.5, f as u64, &fields).unwrap();
    }
    w.finish().unwrap();
    path
}

#[test]
fn a_missing_id_is_named_or_ends_the_recording() {
    let path = synthetic(
        "missing.dfd",
        &[
            (&[0.0, 1.0, 2.0], Some(&[0, 1, 2])),
            (&[2.5, 1.5, 0.5], Some(&[2, 1, 0])),
            (&[3.0, 1.0], Some(&[2, 0])),
        ],
    );
    let e = read_recording(&path, "positions", &Selection::All).unwrap_err();
    assert!(matches!(e, RecordedError::MissingId { id: 1, frame: 2, .. }), "{e}");
    let m = e.to_string();
    assert!(
        m.contains("missing.dfd") && m.contains("frames 0–1 hold") && m.contains("OnMissing::Stop"),
        "{m}"
    );
    let stop = ReadOptions {
        on_missing: OnMissing::Stop,
    };
    let r = read_recording_with(&path, "positions", &Selection::All, &stop).unwrap();
    assert_eq!(
        r.recording.frames,
        vec![
            vec![[0.0; 3], [1.0, 0.0, 0.0], [2.0, 0.0, 0.0]],
            vec![[0.5, 0.0, 0.0], [1.5, 0.0, 0.0], [2.5, 0.0, 0.0]]
        ]
    );
    assert_eq!(r.recording.times, vec![0.0, 0.5]);
    assert_eq!(r.stopped.as_ref().map(|s| s.frame), Some(2));
    // the ids that stay are followed through every frame
    let r = read_recording(&path, "positions", &Selection::Ids(vec![2, 0])).unwrap();
    assert_eq!(r.frames[2], vec![[3.0, 0.0, 0.0], [1.0, 0.0, 0.0]]);
    // duplicate ids in a frame are refused
    let dup = synthetic("dup.dfd", &[(&[0.0, 1.0], Some(&[4, 4]))]);
    let e = read_recording(&dup, "positions", &Selection::All)
        .unwrap_err()
        .to_string();
    assert!(e.contains("id 4 twice in frame 0"), "{e}");
}

#[test]
fn without_ids_the_count_must_stay_constant() {
    let path = synthetic(
        "count.dfd",
        &[(&[0.0, 1.0, 2.0], None), (&[0.1, 1.1, 2.1], None), (&[0.2, 1.2], None)],
    );
    let e = read_recording(&path, "positions", &Selection::All).unwrap_err();
    assert!(
        matches!(
            e,
            RecordedError::CountChanged {
                frame: 2,
                count: 2,
                expected: 3,
                ..
            }
        ),
        "{e}"
    );
    let m = e.to_string();
    assert!(
        m.contains("count.dfd") && m.contains("frame 2") && m.contains("track_ids"),
        "{m}"
    );
    let stop = ReadOptions {
        on_missing: OnMissing::Stop,
    };
    let r = read_recording_with(&path, "positions", &Selection::First(2), &stop).unwrap();
    assert_eq!(r.recording.len(), 2);
    assert_eq!(r.recording.frames[1], vec![[0.1, 0.0, 0.0], [1.1, 0.0, 0.0]]);
    assert!(r.ids.is_none());
    let e = read_recording(&path, "positions", &Selection::Ids(vec![0]))
        .unwrap_err()
        .to_string();
    assert!(e.contains("needs an `ids` field"), "{e}");
}

#[test]
fn foreign_files_and_wrong_fields_are_refused() {
    let path = temp("foreign.dfd");
    std::fs::write(&path, b"solid,x,y,z\n0,1,2,3\n".repeat(20)).unwrap();
    let e = read_recording(&path, "tracers", &Selection::All).unwrap_err();
    assert!(matches!(e, RecordedError::Dump(DumpError::Foreign { .. })), "{e}");
    let m = e.to_string();
    assert!(
        m.contains("foreign.dfd") && m.contains("not a detailflow frame dump"),
        "{m}"
    );
    let e = read_recording(&temp("does-not-exist.dfd"), "tracers", &Selection::All)
        .unwrap_err()
        .to_string();
    assert!(e.contains("does-not-exist.dfd"), "{e}");

    // an LBM dump without tracers: the message says how to get them
    let s = LbmSolver::new(LbmConfig::periodic([4, 4, 4], 0.8)).unwrap();
    let lbm = temp("no-tracers.dfd");
    let mut f = LbmFrames::create(&lbm, &s, 0, 1).unwrap();
    f.write(&s, None, 0.0).unwrap();
    f.finish().unwrap();
    let e = read_recording(&lbm, "tracers", &Selection::All)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("create_with_tracers") && e.contains("density, velocity, flags"),
        "{e}"
    );
    let e = read_recording(&lbm, "density", &Selection::All)
        .unwrap_err()
        .to_string();
    assert!(e.contains("`density` holds 1 × f32"), "{e}");
    // `velocity` is 3 × f32 over cells: readable, though hardly a particle field
    assert_eq!(
        read_recording(&lbm, "velocity", &Selection::First(2))
            .unwrap()
            .particles(),
        2
    );
}

#[test]
fn a_truncated_dump_yields_its_intact_frames() {
    let path = temp("truncated.dfd");
    let (held, _) = lbm_run(&path);
    let r = FrameReader::open(&path).unwrap();
    let cut = r.frames()[5].offset + 200; // inside frame 5
    drop(r);
    let file = std::fs::OpenOptions::new().write(true).open(&path).unwrap();
    file.set_len(cut).unwrap();
    drop(file);
    let report = read_recording_with(&path, "tracers", &Selection::All, &ReadOptions::default()).unwrap();
    assert_eq!(report.intact_frames, 5);
    assert_eq!(report.recording.len(), 5);
    let damage = report.damage.unwrap();
    assert!(
        damage.contains("frame 5 is truncated") && damage.contains("frames 0–4 are intact"),
        "{damage}"
    );
    assert_eq!(report.recording.frames[..], held[..5]);
    // read_recording keeps the intact prefix too
    assert_eq!(read_recording(&path, "tracers", &Selection::All).unwrap().len(), 5);

    // cut inside frame 0: nothing to record, and the message says why
    let file = std::fs::OpenOptions::new().write(true).open(&path).unwrap();
    file.set_len(FrameReader::recover(&path).unwrap().frames()[0].offset + 100)
        .unwrap();
    drop(file);
    let e = read_recording(&path, "tracers", &Selection::All)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("no intact frame") && e.contains("frame 0 is truncated"),
        "{e}"
    );
}

#[test]
fn an_empty_recording_is_well_formed() {
    let r = Recording::default();
    assert!(r.is_empty());
    assert_eq!(r.particles(), 0);
    assert!(r.scaled(2.0, [1.0; 3]).is_empty());
}
