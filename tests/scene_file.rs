//! Scene files: the examples in `data/scenes/` assemble; unknown keys, wrong
//! types, missing keys and out-of-range values are refused with the file,
//! the line and the key; assembly builds only what the scene declares.

use detailflow::par::Par;
use detailflow::scene::{AnyScene, Scene};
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
"#;

fn parse(text: &str) -> Result<Scene, String> {
    Scene::parse(text, Path::new("test.toml")).map_err(|e| e.to_string())
}

#[test]
fn example_scenes_assemble() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("data/scenes");
    let small = Scene::read(&root.join("t_junction.toml")).unwrap();
    assert_eq!(small.cells(), [96, 48, 48]);
    let par = Par::threads(2).unwrap();
    let lbm = small.solver(&par).unwrap();
    assert!(lbm.free_surface().is_some() && lbm.config().force_field);
    let ctl = small.control(&lbm, &par).unwrap().unwrap();
    assert_eq!(ctl.sets()[0].len(), 216);
    let large = Scene::read(&root.join("t_junction_large.toml")).unwrap();
    assert_eq!(large.cells(), [240, 120, 120]);
    assert!(large.steps().unwrap() > small.steps().unwrap());
    for entry in std::fs::read_dir(&root).unwrap() {
        let p = entry.unwrap().path();
        if p.extension().is_some_and(|e| e == "toml") {
            // SPH scenes: tests/scene_sph.rs
            if let AnyScene::Lbm(s) = AnyScene::read(&p).unwrap_or_else(|e| panic!("{e}")) {
                s.units().unwrap_or_else(|e| panic!("{e}"));
            }
        }
    }
}

#[test]
fn a_scene_without_control_or_free_surface_builds_neither() {
    let s = parse(BASE).unwrap();
    let lbm = s.solver(&Par::Seq).unwrap();
    assert!(!lbm.config().force_field, "no control sets: no force field");
    assert!(s.control(&lbm, &Par::Seq).unwrap().is_none());
    let full = BASE
        .replace("free_surface = true", "free_surface = false\nles = true")
        .replace(
            "[[liquid]]\nbox = { min = [0.0, 0.0, 0.0], max = [0.1, 0.15, 0.2] }\n",
            "",
        );
    let s = parse(&full).unwrap();
    let lbm = s.solver(&Par::Seq).unwrap();
    assert!(lbm.free_surface().is_none());
    let with_fs = parse(BASE).unwrap().solver(&Par::Seq).unwrap();
    assert!(with_fs.bytes_allocated() > lbm.bytes_allocated());
}

#[test]
fn unknown_keys_are_refused_with_line_and_key() {
    let e = parse(&BASE.replace("viscosity = 1e-6", "viscosty = 1e-6")).unwrap_err();
    assert!(
        e.contains("test.toml") && e.contains("viscosty") && e.contains("line 10"),
        "{e}"
    );
    let e = parse(&format!("{BASE}\n[output]\nfps = 25\nformat = \"vtk\"\n")).unwrap_err();
    assert!(e.contains("format") && e.contains("line 20"), "{e}");
}

#[test]
fn wrong_types_and_missing_keys_are_refused() {
    let e = parse(&BASE.replace("resolution = 32", "resolution = \"32\"")).unwrap_err();
    assert!(e.contains("line 7") && e.contains("resolution"), "{e}");
    let e = parse(&BASE.replace("max_speed = 2.0\n", "")).unwrap_err();
    assert!(e.contains("max_speed"), "{e}");
}

#[test]
fn out_of_range_values_name_the_line_and_the_range() {
    let e = parse(&BASE.replace("resolution = 32", "resolution = 2")).unwrap_err();
    assert!(
        e.contains("test.toml:7:") && e.contains("domain.resolution") && e.contains("4 ..= 4096"),
        "{e}"
    );
    let e = parse(&BASE.replace("duration = 0.1", "duration = -1.0")).unwrap_err();
    assert!(e.contains("test.toml:3:") && e.contains("duration"), "{e}");
    let e = parse(&BASE.replace("viscosity = 1e-6", "viscosity = 0.0")).unwrap_err();
    assert!(e.contains("test.toml:10:") && e.contains("fluid.viscosity"), "{e}");
    let ctl = format!(
        "{BASE}\n[control]\ninterval = 0\n[[control.set]]\nname = \"a\"\npoints = [[0.1, 0.1, 0.1]]\nradius = 0.05\n"
    );
    let e = parse(&ctl).unwrap_err();
    assert!(e.contains("control.interval") && e.contains("test.toml:19:"), "{e}");
    let e = parse(&BASE.replace("solver = \"lbm\"", "solver = \"fem\"")).unwrap_err();
    assert!(e.contains("test.toml:2:") && e.contains("\"lbm\""), "{e}");
}

#[test]
fn shapes_and_sets_need_exactly_one_source() {
    let two = BASE.replace(
        "box = { min = [0.0, 0.0, 0.0], max = [0.1, 0.15, 0.2] }",
        "box = { min = [0.0, 0.0, 0.0], max = [0.1, 0.15, 0.2] }\nsphere = { centre = [0.1, 0.1, 0.1], radius = 0.05 }",
    );
    let e = parse(&two).unwrap_err();
    assert!(e.contains("[[liquid]] entry 1") && e.contains("exactly one"), "{e}");
    let none = format!("{BASE}\n[control]\n[[control.set]]\nname = \"empty\"\nw_v = 1.0\n");
    let e = parse(&none).unwrap_err();
    assert!(e.contains("`empty`") && e.contains("exactly one source"), "{e}");
}

#[test]
fn shapes_that_would_do_nothing_are_refused() {
    // a liquid box beyond the domain's far x face: no cell, so no liquid at all
    let outside = BASE
        .replace("max = [0.1, 0.15, 0.2]", "max = [0.9, 0.15, 0.2]")
        .replace("min = [0.0, 0.0, 0.0]", "min = [0.5, 0.0, 0.0]");
    let e = parse(&outside).unwrap().solver(&Par::Seq).err().unwrap().to_string();
    assert!(
        e.contains("[[liquid]] entry 1 (line 16): the shape holds no cell centre") && e.contains("32×16×16"),
        "{e}"
    );
    // an obstacle thinner than a cell between two cell centres
    let thin = format!("{BASE}\n[[obstacle]]\nbox = {{ min = [0.2, 0.0, 0.0], max = [0.201, 0.2, 0.2] }}\n");
    let e = parse(&thin).unwrap().solver(&Par::Seq).err().unwrap().to_string();
    assert!(
        e.contains("[[obstacle]] entry 1 (line 19):") && e.contains("one cell thick"),
        "{e}"
    );
    // liquid entirely inside an obstacle: no liquid cell is left
    let buried = format!("{BASE}\n[[obstacle]]\nbox = {{ min = [0.0, 0.0, 0.0], max = [0.2, 0.2, 0.2] }}\n");
    let e = parse(&buried).unwrap().solver(&Par::Seq).err().unwrap().to_string();
    assert!(e.contains("no liquid cell"), "{e}");
}

#[test]
fn a_gravity_or_step_that_leaves_no_usable_time_step_is_refused() {
    // as for SPH scenes: finite components within ±1000 m/s²
    for g in ["[0.0, -1e300, 1e300]", "[0.0, -1e39, 0.0]", "[0.0, -2e3, 0.0]"] {
        let e = parse(&BASE.replace("[0.0, -9.81, 0.0]", g)).unwrap_err();
        assert!(e.contains("fluid.gravity") && e.contains("±1000"), "{g}: {e}");
    }
    // a step so small that τ rounds to ½ in single precision (LES is on, so the margin check is off)
    let e = parse(&BASE.replace("max_speed = 2.0", "max_speed = 2.0\ndt = 1e-30"))
        .unwrap()
        .units()
        .unwrap_err()
        .to_string();
    assert!(e.contains("`dt` as given") && e.contains("tau"), "{e}");
}

#[test]
fn a_missing_mesh_names_the_file() {
    let s = parse(&format!("{BASE}\n[[obstacle]]\nmesh = \"no_such_mesh.obj\"\n")).unwrap();
    let e = s.solver(&Par::Seq).err().unwrap().to_string();
    assert!(
        e.contains("no_such_mesh.obj") && e.contains("[[obstacle]] entry 1"),
        "{e}"
    );
}

#[test]
fn control_strengths_convert_to_lattice_units() {
    let s = parse(&format!(
        "{BASE}\n[control]\n[[control.set]]\nname = \"p\"\npoints = [[0.1, 0.1, 0.1], [0.15, 0.1, 0.1]]\n\
         velocity = [1.0, 0.0, 0.0]\nw_v = 10.0\nw_a = 2.0\n"
    ))
    .unwrap();
    let u = s.units().unwrap();
    let lbm = s.solver(&Par::Seq).unwrap();
    let mut ctl = s.control(&lbm, &Par::Seq).unwrap().unwrap();
    let set = &mut ctl.sets_mut()[0];
    assert!((set.params.w_v as f64 - 10.0 * u.dt).abs() < 1e-9);
    let w_a = 2.0 * u.dt * u.dt / u.dx;
    assert!((set.params.w_a as f64 - w_a).abs() < 1e-6 * w_a);
    assert!(set.evaluate(0.0));
    // positions in cells, velocity in cells per step
    assert!((set.x[0] as f64 - 0.1 / u.dx).abs() < 1e-4);
    assert!((set.vx[0] as f64 - u.dt / u.dx).abs() < 1e-7);
}

#[test]
fn arrays_of_another_length_are_refused_not_cut() {
    for (from, to) in [
        ("size = [0.4, 0.2, 0.2]", "size = [0.4, 0.2, 0.2, 9.0]"),
        ("gravity = [0.0, -9.81, 0.0]", "gravity = [0.0, -9.81]"),
        ("max = [0.1, 0.15, 0.2] }", "max = [0.1, 0.15, 0.2, 1.0] }"),
    ] {
        let e = parse(&BASE.replace(from, to)).unwrap_err();
        assert!(e.contains("test.toml") && e.contains("exactly 3"), "{to}: {e}");
    }
    let set = |source: &str| format!("{BASE}\n[control]\n[[control.set]]\nname = \"s\"\n{source}\nradius = 0.05\n");
    for source in [
        "points = [[0.1, 0.1, 0.1], [0.1, 0.1, 0.1, 5.0]]",
        "grid = { min = [0.1, 0.1, 0.1], max = [0.2, 0.2, 0.2], count = [2, 2, 2, 1000000] }",
    ] {
        let e = parse(&set(source)).unwrap_err();
        assert!(e.contains("test.toml") && e.contains("exactly 3"), "{source}: {e}");
    }
    // each axis within 1..=1000, but 10⁹ points in all
    let huge = set("grid = { min = [0.1, 0.1, 0.1], max = [0.2, 0.2, 0.2], count = [1000, 1000, 1000] }");
    let s = parse(&huge).unwrap();
    let lbm = s.solver(&Par::Seq).unwrap();
    let e = s.control(&lbm, &Par::Seq).err().unwrap().to_string();
    assert!(e.contains("`grid.count`") && e.contains("at most"), "{e}");
}

#[test]
fn inflows_faster_than_the_time_step_and_empty_point_sets_are_refused() {
    let inflow = |v: &str| {
        format!("{BASE}\n[[inflow]]\nbox = {{ min = [0.0, 0.0, 0.0], max = [0.05, 0.2, 0.2] }}\nvelocity = {v}\n")
    };
    assert!(parse(&inflow("[0.5, 0.0, 0.0]")).is_ok());
    for v in ["[3.0, 0.0, 0.0]", "[nan, 0.0, 0.0]", "[1e30, 0.0, 0.0]"] {
        let e = parse(&inflow(v)).unwrap_err();
        assert!(
            e.contains("[[inflow]] entry 1") && e.contains("fluid.max_speed"),
            "{v}: {e}"
        );
    }
    let empty = format!("{BASE}\n[control]\n[[control.set]]\nname = \"none\"\npoints = []\nradius = 0.05\n");
    let e = parse(&empty).unwrap_err();
    assert!(e.contains("`none`") && e.contains("no control particle"), "{e}");
}

#[test]
fn a_recording_scale_must_be_a_positive_length() {
    for scale in ["-1.0", "0.0", "nan"] {
        let text = format!(
            "{BASE}\n[control]\n[[control.set]]\nname = \"rec\"\nrecording = {{ file = \"r.dfd\", scale = {scale} }}\n"
        );
        let s = parse(&text).unwrap();
        let lbm = s.solver(&Par::Seq).unwrap();
        let e = s.control(&lbm, &Par::Seq).err().unwrap().to_string();
        assert!(e.contains("`rec`") && e.contains("`recording.scale`"), "{scale}: {e}");
    }
}

#[test]
fn a_control_velocity_beyond_the_time_step_is_refused() {
    let set = |v: &str| {
        format!("{BASE}\n[control]\n[[control.set]]\nname = \"fast\"\npoints = [[0.1, 0.1, 0.1]]\nradius = 0.05\nvelocity = {v}\n")
    };
    assert!(parse(&set("[1.0, 0.0, 0.0]")).is_ok());
    for v in ["[1e18, 0.0, 0.0]", "[0.0, nan, 0.0]"] {
        let e = parse(&set(v)).unwrap_err();
        assert!(e.contains("`fast`") && e.contains("fluid.max_speed"), "{v}: {e}");
    }
}

/// The second layer of the Fig. 4 scene (`stairs_figure.toml`): the figure mesh sampled 1 cm
/// apart (its six boxes hold 596 lattice cells at dx = 1 cm, so between 400 and 800 samples),
/// radius 5 cm, acting from 2.1 s to its release at 3.6 s. The first layer needs a recorded
/// run and is left out here (`tests/scene_stairs.rs` runs one).
#[test]
fn the_figure_layer_of_the_stairs_scene_samples_its_mesh() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("data/scenes/stairs_figure.toml");
    let text = std::fs::read_to_string(&path).unwrap();
    let (a, b) = (text.find("# layer 1").unwrap(), text.find("# layer 2").unwrap());
    let s = Scene::parse(&format!("{}{}", &text[..a], &text[b..]), &path).unwrap();
    let u = s.units().unwrap();
    let lbm = s.solver(&Par::Seq).unwrap();
    let mut ctl = s.control(&lbm, &Par::Seq).unwrap().unwrap();
    let set = &mut ctl.sets_mut()[0];
    assert_eq!(set.name, "figure");
    assert!((400..=800).contains(&set.len()), "{} samples", set.len());
    assert!((set.kernel().radius() as f64 * u.dx - 0.05).abs() < 1e-6);
    for (t, acts) in [(2.0, false), (2.5, true), (3.5, true), (3.7, false)] {
        assert_eq!(set.evaluate(t / u.dt), acts, "at {t} s");
    }
}

/// A `[[liquid]]` shape that covers no open cell is refused even when an inflow's wet mouth
/// gives the lattice liquid; a scene of an inflow alone runs from that mouth, unless the inflow
/// touches no open cell.
#[test]
fn liquid_and_inflow_starts_are_checked_apart() {
    let inflow =
        "\n[[inflow]]\nbox = { min = [0.2, 0.15, 0.08], max = [0.23, 0.18, 0.12] }\nvelocity = [0.5, 0.0, 0.0]\n";
    let buried = BASE.replace(
        "[[liquid]]\nbox = { min = [0.0, 0.0, 0.0], max = [0.1, 0.15, 0.2] }",
        "[[obstacle]]\nbox = { min = [0.0, 0.0, 0.0], max = [0.1, 0.15, 0.2] }\n\n\
         [[liquid]]\nbox = { min = [0.02, 0.02, 0.02], max = [0.08, 0.1, 0.18] }",
    );
    assert_ne!(buried, BASE, "the base scene's liquid line changed");
    let s = parse(&format!("{buried}{inflow}")).unwrap();
    let e = s.solver(&Par::Seq).err().unwrap().to_string();
    assert!(e.contains("the [[liquid]] shapes leave no liquid cell"), "{e}");
    // an inflow alone: its mouth is the liquid to start from
    let alone = BASE.replace(
        "[[liquid]]\nbox = { min = [0.0, 0.0, 0.0], max = [0.1, 0.15, 0.2] }",
        "",
    );
    let s = parse(&format!("{alone}{inflow}")).unwrap();
    let lbm = s.solver(&Par::Seq).unwrap();
    assert!(lbm.fluid_cells() > 0);
    // ... unless it lies inside an obstacle
    let inside = "\n[[obstacle]]\nbox = { min = [0.15, 0.1, 0.03], max = [0.3, 0.2, 0.17] }\n";
    let s = parse(&format!("{alone}{inside}{inflow}")).unwrap();
    let e = s.solver(&Par::Seq).err().unwrap().to_string();
    assert!(e.contains("the [[inflow]] objects touch no open cell"), "{e}");
}

#[test]
fn a_box_with_min_not_below_max_names_its_line() {
    let flat = BASE.replace("max = [0.1, 0.15, 0.2]", "max = [0.0, 0.15, 0.2]");
    let e = parse(&flat).unwrap().solver(&Par::Seq).err().unwrap().to_string();
    assert!(
        e.contains("[[liquid]] entry 1 (line 16): box min") && e.contains("must lie below max"),
        "{e}"
    );
    let nan = format!("{BASE}\n[[obstacle]]\nbox = {{ min = [0.2, 0.0, 0.0], max = [nan, 0.2, 0.2] }}\n");
    let e = parse(&nan).unwrap().solver(&Par::Seq).err().unwrap().to_string();
    assert!(e.contains("[[obstacle]] entry 1 (line 19): box min"), "{e}");
}

#[test]
fn control_timing_is_checked_in_seconds_at_its_line() {
    let set = |timing: &str| {
        format!(
            "{BASE}\n[control]\n[[control.set]]\nname = \"a\"\npoints = [[0.1, 0.1, 0.1]]\nradius = 0.05\n{timing}\n"
        )
    };
    // the set's keys start at line 19: start/end/fades on lines 23 and 24
    let e = parse(&set("start = 1.0\nend = 0.5")).unwrap_err();
    assert!(
        e.contains("test.toml:24:") && e.contains("end` = 0.5") && e.contains("after `start` = 1 s"),
        "{e}"
    );
    let e = parse(&set("fade_in = -1.0")).unwrap_err();
    assert!(
        e.contains("test.toml:23:") && e.contains("fade_in` = -1") && e.contains("(s)"),
        "{e}"
    );
    let e = parse(&set("start = nan")).unwrap_err();
    assert!(e.contains("test.toml:23:") && e.contains("start` = NaN"), "{e}");
    let e = parse(&set("end = 1.0\nfade_in = 0.8\nfade_out = 0.8")).unwrap_err();
    assert!(e.contains("fade_in + fade_out` = 1.6") && e.contains("= 1 s"), "{e}");
    // an open end is no end
    parse(&set("end = inf")).unwrap();
}

/// Two control sets of one name are refused, naming both (messages and cautions name sets by it).
#[test]
fn control_sets_need_distinct_names() {
    let set = |name: &str| format!("[[control.set]]\nname = \"{name}\"\npoints = [[0.1, 0.1, 0.1]]\nradius = 0.05\n");
    let e = parse(&format!("{BASE}\n[control]\n{}{}{}", set("a"), set("b"), set("a"))).unwrap_err();
    assert!(
        e.contains("`a` is the name of sets 1 (line 19) and 3 (line 27)") && e.contains("its own name"),
        "{e}"
    );
    parse(&format!("{BASE}\n[control]\n{}{}", set("a"), set("b"))).unwrap();
}

#[test]
fn shape_entry_errors_name_the_line_of_the_entry() {
    let two = BASE.replace(
        "box = { min = [0.0, 0.0, 0.0], max = [0.1, 0.15, 0.2] }",
        "box = { min = [0.0, 0.0, 0.0], max = [0.1, 0.15, 0.2] }\nsphere = { centre = [0.1, 0.1, 0.1], radius = 0.05 }",
    );
    let e = parse(&two).unwrap_err();
    assert!(e.contains("[[liquid]] entry 1 (line 16): give exactly one"), "{e}");
    let fast = format!(
        "{BASE}\n[[inflow]]\nbox = {{ min = [0.0, 0.0, 0.0], max = [0.02, 0.02, 0.02] }}\nvelocity = [100.0, 0.0, 0.0]\n"
    );
    let e = parse(&fast).unwrap_err();
    assert!(e.contains("[[inflow]] entry 1 (line 19): `velocity`"), "{e}");
    let missing = format!("{BASE}\n[[inflow]]\nbox = {{ min = [0.0, 0.0, 0.0], max = [0.02, 0.02, 0.02] }}\n");
    let e = parse(&missing).unwrap_err();
    assert!(e.contains("[[inflow]] entry 1 (line 19): `velocity` belongs"), "{e}");
}

/// Errors about keys that hold no shape name their line too: a gravity out of range, an unknown
/// control mode, liquid shapes in a scene without a free surface, an entry with no shape at all.
#[test]
fn errors_without_a_shape_key_name_their_line() {
    let e = parse(&BASE.replace("[0.0, -9.81, 0.0]", "[0.0, -2e3, 0.0]")).unwrap_err();
    assert!(
        e.starts_with("test.toml:11: `fluid.gravity` = [0.0, -2000.0, 0.0]:") && e.contains("±1000 m/s²"),
        "{e}"
    );
    let ctl =
        format!("{BASE}\n[control]\nmode = \"fast\"\n[[control.set]]\nname = \"a\"\npoints = [[0.1, 0.1, 0.1]]\n");
    let e = parse(&ctl).unwrap_err();
    assert!(
        e.starts_with("test.toml:19: `control.mode` = \"fast\":") && e.contains("\"detail_preserving\""),
        "{e}"
    );
    let e = parse(&BASE.replace("free_surface = true", "free_surface = false")).unwrap_err();
    assert!(
        e.starts_with("test.toml: [[liquid]] entry 1 (line 16):")
            && e.contains("`fluid.free_surface = true`")
            && e.contains("remove the [[liquid]]"),
        "{e}"
    );
    // an entry with no shape: the line of its header
    let e = parse(&format!("{BASE}\n[[obstacle]]\n")).unwrap_err();
    assert!(
        e.starts_with("test.toml: [[obstacle]] entry 1 (line 18): give exactly one of `box`, `sphere`, `mesh` (got 0)"),
        "{e}"
    );
    let e = parse(&format!(
        "{BASE}\n[[obstacle]]\nsphere = {{ centre = [0.1, 0.1, 0.1], radius = 0.05 }}\n\n[[obstacle]]\n# none\n"
    ))
    .unwrap_err();
    assert!(
        e.starts_with("test.toml: [[obstacle]] entry 2 (line 21): give exactly one"),
        "{e}"
    );
}

/// Errors about a `[[control.set]]` entry name the entry's line (its header, or its `{ … }` in an
/// inline array), from the file's checks and from building the set.
#[test]
fn control_set_errors_name_the_line_of_the_entry() {
    let set = |name: &str, body: &str| format!("[[control.set]]\nname = \"{name}\"\n{body}");
    let ok = set("a", "points = [[0.1, 0.1, 0.1]]\nradius = 0.05\n");
    // the second entry, at line 23: no source
    let e = parse(&format!("{BASE}\n[control]\n{ok}{}", set("none", "w_v = 1.0\n"))).unwrap_err();
    assert!(
        e.starts_with("test.toml: [[control.set]] `none` (line 23): give exactly one source"),
        "{e}"
    );
    let e = parse(&format!(
        "{BASE}\n[control]\n{}",
        set("empty", "points = []\nradius = 0.05\n")
    ))
    .unwrap_err();
    assert!(
        e.starts_with("test.toml: [[control.set]] `empty` (line 19): `points = []`"),
        "{e}"
    );
    // a velocity beyond the time step names the set's line and `fluid.max_speed`'s
    let fast = set(
        "fast",
        "points = [[0.1, 0.1, 0.1]]\nradius = 0.05\nvelocity = [1e18, 0.0, 0.0]\n",
    );
    let e = parse(&format!("{BASE}\n[control]\n{fast}")).unwrap_err();
    assert!(
        e.starts_with("test.toml: [[control.set]] `fast` (line 19): `velocity`")
            && e.contains("`fluid.max_speed` = 2 m/s (line 12)"),
        "{e}"
    );
    // refused while building the set (the recording's scale)
    let rec = set("rec", "recording = { file = \"r.dfd\", scale = -1.0 }\n");
    let s = parse(&format!("{BASE}\n[control]\n{ok}{rec}")).unwrap();
    let lbm = s.solver(&Par::Seq).unwrap();
    let e = s.control(&lbm, &Par::Seq).err().unwrap().to_string();
    assert!(e.starts_with("test.toml: [[control.set]] `rec` (line 23): "), "{e}");
    // an inline array of sets: the line of the entry's `{ … }`
    let inline = format!(
        "{BASE}\n[control]\nset = [\n  {{ name = \"a\", points = [[0.1, 0.1, 0.1]] }},\n  {{ name = \"b\" }},\n]\n"
    );
    let e = parse(&inline).unwrap_err();
    assert!(
        e.starts_with("test.toml: [[control.set]] `b` (line 21): give exactly one source"),
        "{e}"
    );
}

/// A free surface with neither liquid nor inflow says what to add, and names the line that asks
/// for the free surface.
#[test]
fn a_free_surface_without_liquid_says_what_to_add() {
    let dry = BASE.replace(
        "[[liquid]]\nbox = { min = [0.0, 0.0, 0.0], max = [0.1, 0.15, 0.2] }\n",
        "",
    );
    let line = 1 + dry[..dry.find("free_surface = true").unwrap()].matches('\n').count();
    let e = parse(&dry).unwrap().solver(&Par::Seq).err().unwrap().to_string();
    assert!(
        e.starts_with(&format!(
            "test.toml: a free surface (`fluid.free_surface = true`, line {line}) needs liquid to start from"
        )) && e.contains("add a `[[liquid]]` table with a `box`")
            && e.contains("or an `[[inflow]]`"),
        "{e}"
    );
}

/// The units check's refusals name the scene key behind them at its line, and the keys to change
/// by their scene names (dx = 0.4 m / 32 = 0.0125 m; the chosen step 6.25e-4 s).
#[test]
fn units_refusals_name_the_line_of_their_key() {
    let units = |text: String| parse(&text).unwrap().units().unwrap_err().to_string();
    // too viscous for the lattice: τ = 12.5
    let e = units(BASE.replace("viscosity = 1e-6", "viscosity = 1.0"));
    assert!(
        e.starts_with("test.toml:10: `fluid.viscosity` = 1e0: relaxation time tau = 12.500 exceeds 5")
            && e.contains("set `fluid.dt` (add it under [fluid]) to at most"),
        "{e}"
    );
    // too little viscosity without LES: τ − ½ = 1.2e-5
    let e = units(BASE.replace("free_surface = true", "free_surface = true\nles = false"));
    assert!(
        e.starts_with("test.toml:10: `fluid.viscosity` = 1e-6: relaxation time tau")
            && e.contains("set `fluid.les = true`")
            && e.contains("raise `domain.resolution` (line 7) to at least"),
        "{e}"
    );
    // a given step too long for `fluid.max_speed`
    let e = units(BASE.replace("max_speed = 2.0", "max_speed = 2.0\ndt = 0.01"));
    assert!(
        e.starts_with("test.toml:13: `fluid.dt` = 1e-2: lattice speed 1.600")
            && e.contains("`fluid.max_speed` = 2 m/s, line 12")
            && e.contains("set `fluid.dt` to at most 1.250e-3 s"),
        "{e}"
    );
    // a given step too long for the gravity (lattice speed 0.192 passes; force 1.13e-3 does not)
    let e = units(BASE.replace("max_speed = 2.0", "max_speed = 2.0\ndt = 1.2e-3"));
    assert!(
        e.starts_with("test.toml:13: `fluid.dt` = 1.2e-3: `fluid.gravity` (line 11) gives"),
        "{e}"
    );
}
