//! `compare`: two dumps of the same run differ by exactly zero; two runs that
//! differ give the RMS and maximum of the difference (checked against a
//! direct computation from the readers, to 1e-9); lattices of different
//! sizes are refused with both names.

use detailflow::io::compare::compare;
use detailflow::io::dump::FrameReader;
use detailflow::io::frames::LbmFrames;
use detailflow::io::render::Slice;
use detailflow::lbm::{LbmConfig, LbmSolver};
use detailflow::par::Par;
use std::path::{Path, PathBuf};

fn dump(path: &Path, size: [usize; 3], speed: f32) {
    let mut s = LbmSolver::new(LbmConfig::periodic(size, 0.7)).unwrap();
    s.initialise(|x, y, _| (1.0, [speed * (x as f32 * 0.5).sin(), 0.01 * (y as f32).cos(), 0.0]));
    let mut f = LbmFrames::create(path, &s, 1, 5).unwrap();
    f.write(&s, None, 0.0).unwrap();
    for step in 1..=10u64 {
        s.step(&Par::Seq);
        if f.due(step) {
            f.write(&s, None, step as f64).unwrap();
        }
    }
    f.finish().unwrap();
}

fn temp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("detailflow-compare-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d.join(name)
}

#[test]
fn differences_are_measured_and_written() {
    let (a, b, c) = (temp("a.dfd"), temp("b.dfd"), temp("c.dfd"));
    dump(&a, [12, 10, 4], 0.02);
    dump(&b, [12, 10, 4], 0.03);
    dump(&c, [12, 10, 4], 0.02);
    let slice = Slice {
        field: "velocity".into(),
        axis: 2,
        index: None,
        scale: 2,
    };
    let (same, damage) = compare(&a, &c, &temp("same"), &slice).unwrap();
    assert!(damage.is_none());
    assert_eq!(same.len(), 3);
    assert!(same.iter().all(|r| r.rms_diff == 0.0 && r.max_diff == 0.0));
    let out = temp("diff");
    let (rows, _) = compare(&a, &b, &out, &slice).unwrap();
    let (ra, rb) = (FrameReader::open(&a).unwrap(), FrameReader::open(&b).unwrap());
    for r in &rows {
        let (mut s, mut m, mut n) = (0.0f64, 0.0f64, 0usize);
        for comp in 0..3 {
            let (x, y) = (
                ra.f32(r.frame, "velocity", comp).unwrap(),
                rb.f32(r.frame, "velocity", comp).unwrap(),
            );
            for (p, q) in x.iter().zip(y) {
                let d = *p as f64 - *q as f64;
                s += d * d;
                m = m.max(d.abs());
                n += 1;
            }
        }
        assert!(((s / n as f64).sqrt() - r.rms_diff).abs() < 1e-9 && (m - r.max_diff).abs() < 1e-9);
        assert!(r.rms_diff > 0.0);
    }
    assert!(out.join("compare.csv").is_file() && out.join("compare_velocity_0002.png").is_file());
    let d = temp("d.dfd");
    dump(&d, [10, 10, 4], 0.02);
    let e = compare(&a, &d, &temp("bad"), &slice).unwrap_err();
    assert!(
        e.contains("a.dfd") && e.contains("d.dfd") && e.contains("same lattice"),
        "{e}"
    );
}

/// A dump cut inside its last frame: the frames both hold intact are compared
/// and written, and the damage is reported beside them, naming the damaged
/// dump (`detailflow compare` then fails with it).
#[test]
fn a_damaged_dump_is_compared_up_to_its_damage_and_fails() {
    let (a, b) = (temp("da.dfd"), temp("db.dfd"));
    dump(&a, [12, 10, 4], 0.02);
    dump(&b, [12, 10, 4], 0.02);
    let bytes = std::fs::read(&b).unwrap();
    std::fs::write(&b, &bytes[..bytes.len() - 10]).unwrap();
    let slice = Slice {
        field: "density".into(),
        axis: 2,
        index: None,
        scale: 1,
    };
    let out = temp("damaged");
    let (rows, damage) = compare(&a, &b, &out, &slice).unwrap();
    assert_eq!(rows.len(), 2, "the frames both hold intact");
    let e = damage.expect("the damage is reported");
    assert!(
        e.contains("db.dfd") && e.contains("truncated") && e.contains("frames 0–1 are intact"),
        "{e}"
    );
    let csv = std::fs::read_to_string(out.join("compare.csv")).unwrap();
    assert_eq!(csv.lines().count(), 3, "header and the two intact frames: {csv}");
}

/// The contact sheet tiles every frame's slice: 3 frames of a 12 × 10
/// slice at 2 pixels per cell in 2 columns give a 2 × 2 grid with 2-pixel
/// gaps (50 × 42 pixels, read from the PNG header).
#[test]
fn contact_sheet_tiles_the_frames() {
    let a = temp("sheet.dfd");
    dump(&a, [12, 10, 4], 0.02);
    let slice = Slice {
        field: "density".into(),
        axis: 2,
        index: None,
        scale: 2,
    };
    let done = detailflow::io::render::contact_sheet(&a, &temp("sheet"), &slice, None, 2).unwrap();
    assert!(done.damage.is_none());
    let p = &done.files[0];
    let png = std::fs::read(&p).unwrap();
    let w = u32::from_be_bytes(png[16..20].try_into().unwrap());
    let h = u32::from_be_bytes(png[20..24].try_into().unwrap());
    assert_eq!((w, h), (2 * 24 + 2, 2 * 20 + 2));
    let e = detailflow::io::render::contact_sheet(&a, &temp("sheet2"), &slice, Some(&[7]), 2).unwrap_err();
    assert!(e.contains("frame 7"), "{e}");
}
