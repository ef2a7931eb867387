//! Control particles from other sources replayed through time tracks
//! (paper §3.1 (b), (c); Fig. 2): a recorded run played backwards, and
//! samples of a mesh following an animated mesh through mean value
//! coordinates.

use detailflow::control::mesh_target::MeshTarget;
use detailflow::control::recorded::{read_recording, Selection};
use detailflow::control::{ControlSet, Motion, SetParams, Timing};
use detailflow::geometry::TriMesh;
use detailflow::io::frames::LbmFrames;
use detailflow::lbm::{LbmConfig, LbmSolver, Tracers};
use detailflow::par::Par;
use glam::Vec3;
use std::f32::consts::TAU;

/// A periodic lattice with a swirling flow advects tracers (one per 8
/// cells); a frame every 10 steps goes to a dump, timed in seconds
/// (dt = 1 ms per step). Read back and played **reversed** by a set whose
/// clock is lattice steps (`scale` = dt): at step `s` the set stands where
/// the recording stood at `t_last − s·dt`, exactly (f32, bit for bit) at
/// every frame time, and its velocities are the recording's motion
/// negated (to 1e-5 relative).
#[test]
fn reversed_recording_replays_backwards() {
    let dir = std::env::temp_dir().join(format!("detailflow-control-sources-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("down-the-stairs.dfd");
    let size = [16, 12, 8];
    let mut s = LbmSolver::new(LbmConfig::periodic(size, 0.8)).unwrap();
    s.initialise(|x, y, _| {
        let (fx, fy) = (x as f32 / size[0] as f32, y as f32 / size[1] as f32);
        (1.0, [0.05 * (TAU * fy).sin(), 0.04 * (TAU * fx).cos(), 0.01])
    });
    let mut tracers = Tracers::seed_liquid(&s, 2);
    let par = Par::Seq;
    let dt = 1e-3;
    let mut frames = LbmFrames::create_with_tracers(&path, &s, 1, 10, tracers.len()).unwrap();
    frames.write(&s, Some(&tracers), 0.0).unwrap();
    let mut held = vec![(0.0f64, tracers.clone())];
    for step in 1..=100u64 {
        s.step(&par);
        tracers.advect(&s);
        if frames.due(step) {
            frames.write(&s, Some(&tracers), step as f64 * dt).unwrap();
            held.push((step as f64 * dt, tracers.clone()));
        }
    }
    frames.finish().unwrap();
    let rec = read_recording(&path, "tracers", &Selection::All).unwrap();
    assert_eq!(rec.len(), held.len());
    let keys = rec.into_keys().unwrap();
    let t_last = held.last().unwrap().0;
    let mut set = ControlSet::new(
        "reversed",
        Motion::Keys(keys),
        SetParams {
            radius: Some(4.0),
            w_v: 0.1,
            timing: Timing {
                reverse: true,
                scale: dt,
                ..Timing::default()
            },
            ..SetParams::default()
        },
    )
    .unwrap();
    for (t, tr) in &held {
        let step = ((t_last - t) / dt).round();
        assert!(set.evaluate(step));
        for k in 0..tr.len() {
            assert_eq!(
                [set.x[k], set.y[k], set.z[k]].map(f32::to_bits),
                [tr.x[k], tr.y[k], tr.z[k]].map(f32::to_bits),
                "frame at {t} s, tracer {k}"
            );
        }
    }
    // Between the last two frames of the recording, played first: velocity
    // per step is minus the recorded displacement per step.
    let (a, b) = (&held[held.len() - 2].1, &held[held.len() - 1].1);
    assert!(set.evaluate(5.0));
    for k in 0..a.len() {
        let rec_v = [
            (b.x[k] - a.x[k]) / 10.0,
            (b.y[k] - a.y[k]) / 10.0,
            (b.z[k] - a.z[k]) / 10.0,
        ];
        let got = [set.vx[k], set.vy[k], set.vz[k]];
        for c in 0..3 {
            assert!(
                (got[c] + rec_v[c]).abs() <= 1e-5 * (1e-3 + rec_v[c].abs()) + 1e-7,
                "tracer {k} axis {c}: {} vs {}",
                got[c],
                -rec_v[c]
            );
        }
    }
    let _ = std::fs::remove_dir_all(&dir);
}

fn cube() -> TriMesh {
    let v: Vec<Vec3> = (0..8)
        .map(|i| Vec3::new((i & 1) as f32, ((i >> 1) & 1) as f32, ((i >> 2) & 1) as f32))
        .collect();
    let t = vec![
        [0, 2, 1],
        [1, 2, 3],
        [4, 5, 6],
        [5, 7, 6],
        [0, 1, 4],
        [1, 5, 4],
        [2, 6, 3],
        [3, 6, 7],
        [0, 4, 2],
        [2, 4, 6],
        [1, 3, 5],
        [3, 7, 5],
    ];
    TriMesh::new(v, t).unwrap()
}

/// Samples inside a cube follow three affinely deformed copies of it (keys
/// at 0, 1, 2): at a key time the set equals the affine map of the rest
/// samples (to 2e-5 of the cube size), halfway between keys the average of
/// the two maps, and velocities are the keys' difference.
#[test]
fn mesh_target_follows_an_animated_mesh() {
    let rest = cube();
    rest.validate_closed().unwrap();
    let par = Par::threads(2).unwrap();
    let target = MeshTarget::new(&rest, 0.2, 1.0, &par).unwrap();
    assert!(target.len() >= 27);
    let maps: Vec<Box<dyn Fn(Vec3) -> Vec3>> = vec![
        Box::new(|p| p),
        Box::new(|p| Vec3::new(2.0 * p.x + 0.5 * p.y, p.y + 1.0, 0.8 * p.z - 0.2 * p.x)),
        Box::new(|p| Vec3::new(p.x + 3.0, 1.5 * p.y, p.z + 0.3 * p.y)),
    ];
    let meshes: Vec<TriMesh> = maps
        .iter()
        .map(|m| {
            TriMesh::new(
                rest.positions().iter().map(|&p| m(p)).collect(),
                rest.triangles().to_vec(),
            )
            .unwrap()
        })
        .collect();
    let keys = target.keys(&meshes, &[0.0, 1.0, 2.0]).unwrap();
    let mut set = ControlSet::new("horse", Motion::Keys(keys), SetParams::default()).unwrap();
    for (k, m) in maps.iter().enumerate() {
        assert!(set.evaluate(k as f64));
        for (i, &p) in target.samples().iter().enumerate() {
            let want = m(p);
            let got = Vec3::new(set.x[i], set.y[i], set.z[i]);
            assert!((got - want).length() < 2e-5, "key {k} sample {i}: {got} vs {want}");
        }
    }
    assert!(set.evaluate(0.5));
    for (i, &p) in target.samples().iter().enumerate() {
        let want = 0.5 * (maps[0](p) + maps[1](p));
        let got = Vec3::new(set.x[i], set.y[i], set.z[i]);
        assert!((got - want).length() < 2e-5);
        let v = maps[1](p) - maps[0](p);
        assert!((Vec3::new(set.vx[i], set.vy[i], set.vz[i]) - v).length() < 5e-5);
    }
    // A mesh of another connectivity is refused.
    let mut tris = rest.triangles().to_vec();
    tris.swap(0, 1);
    let other = TriMesh::new(rest.positions().to_vec(), tris).unwrap();
    assert!(target.keys(&[rest.clone(), other], &[0.0, 1.0]).is_err());
}
