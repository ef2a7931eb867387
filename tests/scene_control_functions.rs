//! Control sets given as functions of time in scene files (paper §3.1 (a)):
//! a cloud moved along keyframes (`path`), a rotating column and a vortex
//! ring, converted to the lattice's units (cells, steps) and played by the
//! set's timing; and the combinations that cannot mean anything refused
//! naming the set.

use detailflow::control::ControlSet;
use detailflow::lbm::LatticeUnits;
use detailflow::par::Par;
use detailflow::scene::Scene;
use std::path::Path;

const BASE: &str = r#"
solver = "lbm"
duration = 0.1

[domain]
size = [0.4, 0.2, 0.2]
resolution = 32

[fluid]
viscosity = 1e-6
gravity = [0.0, -9.81, 0.0]
max_speed = 2.0
free_surface = true

[[liquid]]
box = { min = [0.0, 0.0, 0.0], max = [0.1, 0.15, 0.2] }

[control]
"#;

fn parse(text: &str) -> Result<Scene, String> {
    Scene::parse(text, Path::new("test.toml")).map_err(|e| e.to_string())
}

/// The scene's first control set and its units, evaluated at `seconds` of simulated time.
fn set_at(text: &str, seconds: &[f64], mut check: impl FnMut(f64, &ControlSet, &LatticeUnits)) {
    let s = parse(text).unwrap();
    let u = s.units().unwrap();
    let lbm = s.solver(&Par::Seq).unwrap();
    let mut ctl = s.control(&lbm, &Par::Seq).unwrap().unwrap();
    let set = &mut ctl.sets_mut()[0];
    for &t in seconds {
        assert!(set.evaluate(t / u.dt), "active at {t} s");
        check(t, set, &u);
    }
}

/// Two points moved by the path's offsets: at each key time the cloud stands at its source
/// positions plus the offset (to f32 rounding of the cell coordinates), halfway between keys
/// halfway along, and its velocity is the offset's rate (in cells per step); before the first
/// and after the last key it holds still.
#[test]
fn a_path_moves_a_still_cloud_through_its_keys() {
    let text = format!(
        "{BASE}[[control.set]]\nname = \"p\"\npoints = [[0.1, 0.1, 0.1], [0.15, 0.1, 0.1]]\nw_v = 5.0\n\
         path = {{ times = [0.02, 0.06], offsets = [[0.0, 0.0, 0.0], [0.08, 0.04, 0.0]] }}\n"
    );
    let cases = [
        (0.01, [0.0, 0.0], Some(false)),
        (0.02, [0.0, 0.0], None),
        (0.04, [0.04, 0.02], Some(true)),
        (0.06, [0.08, 0.04], None),
        (0.09, [0.08, 0.04], Some(false)),
    ];
    let times: Vec<f64> = cases.iter().map(|c| c.0).collect();
    let mut k = 0;
    set_at(&text, &times, |t, set, u| {
        let (_, [ox, oy], moving) = cases[k];
        k += 1;
        for (i, x0) in [0.1, 0.15].into_iter().enumerate() {
            let (x, y) = ((x0 + ox) / u.dx, (0.1 + oy) / u.dx);
            assert!(
                (set.x[i] as f64 - x).abs() < 1e-4 && (set.y[i] as f64 - y).abs() < 1e-4,
                "t = {t}: {} {}",
                set.x[i],
                set.y[i]
            );
            // 2 m/s along x and 1 m/s along y between the keys, in cells per step (at a key
            // time either side's velocity is right: not checked)
            let Some(moving) = moving else { continue };
            let (vx, vy) = if moving {
                (2.0 * u.dt / u.dx, u.dt / u.dx)
            } else {
                (0.0, 0.0)
            };
            assert!(
                (set.vx[i] as f64 - vx).abs() < 1e-5 && (set.vy[i] as f64 - vy).abs() < 1e-5,
                "t = {t}: v {} {}",
                set.vx[i],
                set.vy[i]
            );
        }
    });
}

/// A column of radius 3 cm about the axis x = z = 0.1 m turning at 2 rad/s: every particle
/// keeps its distance from the axis and its height, moves at ω r tangentially (cells per
/// step), and has turned by ω t about the axis (checked on the particle farthest from it).
#[test]
fn a_rotating_column_turns_about_its_axis() {
    let text = format!(
        "{BASE}[[control.set]]\nname = \"col\"\nrotating_column = {{ axis = [0.1, 0.1], y = [0.05, 0.15], radius = 0.03, omega = 2.0 }}\n\
         spacing = 0.0125\nw_v = 5.0\n"
    );
    let mut first: Option<(usize, f64)> = None;
    set_at(&text, &[0.0, 0.05, 0.1], |t, set, u| {
        let c = 0.1 / u.dx;
        let mut far = (0, 0.0);
        for i in 0..set.len() {
            let (rx, rz) = (set.x[i] as f64 - c, set.z[i] as f64 - c);
            let r = rx.hypot(rz);
            assert!(r <= 0.03 / u.dx + 1e-3, "inside the column: {r}");
            let y = set.y[i] as f64 * u.dx;
            assert!((0.05 - 1e-6..=0.15 + 1e-6).contains(&y), "{y}");
            // turning x towards z: v = (−ω r_z, 0, ω r_x) per step, i.e. −ω ŷ × r (clockwise seen from +y)
            let w = 2.0 * u.dt;
            assert!((set.vx[i] as f64 + w * rz).abs() < 1e-6 && (set.vz[i] as f64 - w * rx).abs() < 1e-6);
            assert_eq!(set.vy[i], 0.0);
            if r > far.1 {
                far = (i, r);
            }
        }
        let (i, _) = *first.get_or_insert(far);
        let angle = (set.z[i] as f64 - c).atan2(set.x[i] as f64 - c);
        if t == 0.0 {
            first = Some((i, angle));
        } else {
            let turned = (angle - first.unwrap().1).rem_euclid(std::f64::consts::TAU);
            assert!((turned - 2.0 * t).abs() < 1e-3, "turned {turned} at {t} s");
        }
    });
}

/// A ring of radius 4 cm (core 1.5 cm) about the x axis travelling at 0.5 m/s: its particles
/// stay within the torus about the moving centre, the cloud's centroid moves by 0.5 m/s · t
/// along the axis (rigidly: to f32 rounding of the cell coordinates), and no particle moves
/// faster than travel + swirl.
#[test]
fn a_vortex_ring_travels_along_its_axis() {
    let text = format!(
        "{BASE}[[control.set]]\nname = \"ring\"\nvortex_ring = {{ centre = [0.15, 0.1, 0.1], axis = [1.0, 0.0, 0.0], \
         ring = 0.04, core = 0.015, swirl = 0.3, travel = 0.5 }}\nspacing = 0.00625\nw_v = 5.0\n"
    );
    let mut centroid0 = None;
    set_at(&text, &[0.0, 0.08], |t, set, u| {
        let centre = [(0.15 + 0.5 * t) / u.dx, 0.1 / u.dx, 0.1 / u.dx];
        let n = set.len() as f64;
        assert!(n > 100.0, "{n} particles");
        let mut centroid = [0.0f64; 3];
        for i in 0..set.len() {
            let p = [set.x[i] as f64, set.y[i] as f64, set.z[i] as f64];
            let r = [p[0] - centre[0], p[1] - centre[1], p[2] - centre[2]];
            let d = (r[1].hypot(r[2]) - 0.04 / u.dx).hypot(r[0]);
            assert!(d <= 0.015 / u.dx + 1e-3, "within the core of the torus: {d}");
            let v = (set.vx[i] as f64).hypot(set.vy[i] as f64).hypot(set.vz[i] as f64);
            assert!(v <= (0.5 + 0.3) * u.dt / u.dx * (1.0 + 1e-5), "{v}");
            for (c, x) in centroid.iter_mut().zip(p) {
                *c += x / n;
            }
        }
        let c0 = *centroid0.get_or_insert(centroid);
        let moved = [0.5 * t / u.dx, 0.0, 0.0];
        for a in 0..3 {
            assert!(
                (centroid[a] - c0[a] - moved[a]).abs() < 1e-4,
                "axis {a}: {:?} from {c0:?} at {t} s",
                centroid
            );
        }
    });
}

#[test]
fn meaningless_combinations_are_refused_naming_the_set() {
    let set = |body: &str| format!("{BASE}[[control.set]]\nname = \"s\"\n{body}\nradius = 0.05\n");
    let col = "rotating_column = { axis = [0.1, 0.1], y = [0.05, 0.15], radius = 0.03, omega = 2.0 }";
    let path = "path = { times = [0.0, 1.0], offsets = [[0.0, 0.0, 0.0], [0.1, 0.0, 0.0]] }";
    for (body, says) in [
        (format!("{col}\n{path}"), "this source moves by itself: remove `path`"),
        (
            format!("points = [[0.1, 0.1, 0.1]]\nvelocity = [1.0, 0.0, 0.0]\n{path}"),
            "along a `path` the velocities come from the motion",
        ),
        (
            format!("{col}\nvelocity = [1.0, 0.0, 0.0]"),
            "this source gives its own velocities",
        ),
        (format!("{col}\npoints = [[0.1, 0.1, 0.1]]"), "give exactly one source"),
    ] {
        let e = parse(&set(&body)).unwrap_err();
        assert!(e.contains("`s`") && e.contains(says), "{body}: {e}");
    }
    // the column's axis is [x, z]: three values are refused, not cut
    let e = parse(&set(
        "rotating_column = { axis = [0.1, 0.1, 0.1], y = [0.05, 0.15], radius = 0.03, omega = 2.0 }",
    ))
    .unwrap_err();
    assert!(
        e.contains("test.toml") && e.contains("3 values where exactly 2 belong"),
        "{e}"
    );
    // keys that do not increase, and offsets of another count, name the set and the path's line
    for bad in [
        "path = { times = [1.0, 0.5], offsets = [[0.0, 0.0, 0.0], [0.1, 0.0, 0.0]] }",
        "path = { times = [0.0, 1.0], offsets = [[0.0, 0.0, 0.0]] }",
    ] {
        let s = parse(&set(&format!("points = [[0.1, 0.1, 0.1], [0.12, 0.1, 0.1]]\n{bad}"))).unwrap();
        let lbm = s.solver(&Par::Seq).unwrap();
        let e = s.control(&lbm, &Par::Seq).err().unwrap().to_string();
        assert!(e.contains("`s`") && e.contains("path (line 22)"), "{bad}: {e}");
    }
    // a degenerate ring is refused by its function, naming the set
    let s = parse(&set(
        "vortex_ring = { centre = [0.15, 0.1, 0.1], axis = [0.0, 0.0, 0.0], ring = 0.04, core = 0.015 }",
    ))
    .unwrap();
    let lbm = s.solver(&Par::Seq).unwrap();
    let e = s.control(&lbm, &Par::Seq).err().unwrap().to_string();
    assert!(e.contains("`s`") && e.contains("non-zero vector"), "{e}");
}
