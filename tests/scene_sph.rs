//! SPH scene files: the examples parse and assemble; each kind of bad input
//! gives its own error naming the file and line; a tiny scene runs finite
//! and keeps its particles; the target-shape scene fills its shape.

use detailflow::par::Par;
use detailflow::scene::{AnyScene, Pressure, Scene, SphScene};
use detailflow::sph::{Attr, Dfsph, StateEquation};
use std::path::{Path, PathBuf};

const BASE: &str = r#"
solver = "sph"
duration = 0.05

[domain]
size = [0.2, 0.2, 0.2]

[fluid]
viscosity = 1e-6
gravity = [0.0, -9.81, 0.0]

[sph]
spacing = 0.02

[[liquid]]
box = { min = [0.0, 0.0, 0.0], max = [0.2, 0.1, 0.2] }
"#;

fn parse(text: &str) -> Result<SphScene, String> {
    SphScene::parse(text, Path::new("test.toml")).map_err(|e| e.to_string())
}

fn scenes() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("data/scenes")
}

#[test]
fn example_scenes_parse_and_assemble() {
    let par = Par::threads(2).unwrap();
    for (name, fluid) in [
        ("dam_break_sph.toml", 16 * 32 * 16),
        ("dam_break_sph_large.toml", 32 * 64 * 32),
        ("target_shape.toml", 40 * 10 * 20),
        ("stairs_sph.toml", 14 * 20 * 24),
    ] {
        let path = scenes().join(name);
        let AnyScene::Sph(s) = AnyScene::read(&path).unwrap_or_else(|e| panic!("{e}")) else {
            panic!("{name} is not read as an SPH scene");
        };
        let liquid: usize = s.liquid().unwrap().iter().map(|(p, _)| p.len()).sum();
        assert_eq!(liquid, fluid, "{name}");
        assert!(matches!(s.pressure(), Pressure::Dfsph(_)), "{name}");
        assert!(!s.boundary().unwrap().is_empty(), "{name}: tank walls");
        if name == "target_shape.toml" {
            let Pressure::Dfsph(c) = s.pressure() else {
                unreachable!()
            };
            let w = s.world(Dfsph::new(c), &par).unwrap();
            let ctl = w.control.as_ref().expect("target_shape has a control set");
            assert!(ctl.sets()[0].len() > 300, "{} samples", ctl.sets()[0].len());
            // a control change acts at once: no particle planes carry it between updates
            assert!(!w.sph.particles().has(Attr::ControlX));
        }
    }
    // the LBM reader names the right one
    let e = Scene::read(&scenes().join("dam_break_sph.toml"))
        .unwrap_err()
        .to_string();
    assert!(e.contains("SPH scene") && e.contains("dam_break_sph.toml:7:"), "{e}");
}

#[test]
fn unknown_key_names_file_and_line() {
    let e = parse(&BASE.replace("spacing = 0.02", "spacing = 0.02\nspacng = 0.01")).unwrap_err();
    assert!(
        e.contains("test.toml") && e.contains("line 14") && e.contains("spacng"),
        "{e}"
    );
}

#[test]
fn lbm_only_keys_are_refused_in_sph_scenes() {
    for (from, to, key, line) in [
        ("[domain]\n", "[domain]\nresolution = 32\n", "domain.resolution", 6),
        ("[fluid]\n", "[fluid]\nmax_speed = 2.0\n", "fluid.max_speed", 9),
        ("[fluid]\n", "[fluid]\nfree_surface = true\n", "fluid.free_surface", 9),
        ("[fluid]\n", "[fluid]\ndt = 1e-3\n", "fluid.dt", 9),
    ] {
        let e = parse(&BASE.replace(from, to)).unwrap_err();
        assert!(
            e.contains(&format!("test.toml:{line}: `{key}`")) && e.contains("applies only to LBM scenes"),
            "{key}: {e}"
        );
    }
    // the lattice raster's node spacing, at any value, with control sets or without
    for (value, set) in [("2", true), ("7", true), ("0", false)] {
        let sets = if set {
            "[[control.set]]\nname = \"a\"\npoints = [[0.1, 0.1, 0.1]]\nradius = 0.05\n"
        } else {
            ""
        };
        let e = parse(&format!("{BASE}\n[control]\nnode_spacing = {value}\n{sets}")).unwrap_err();
        assert!(
            e.contains("test.toml:19: `control.node_spacing`")
                && e.contains("only to LBM scenes")
                && e.contains("remove it"),
            "node_spacing = {value}: {e}"
        );
    }
    let e = parse(&format!("{BASE}\n[output]\ntracers = 2\n")).unwrap_err();
    assert!(e.contains("`output.tracers`") && e.contains("only to LBM"), "{e}");
    let e = parse(&format!("{BASE}\n[output]\nhalves = true\n")).unwrap_err();
    assert!(e.contains("`output.halves`") && e.contains("only to LBM"), "{e}");
    let e = parse(&format!(
        "{BASE}\n[[inflow]]\nbox = {{ min = [0.0, 0.0, 0.0], max = [0.1, 0.1, 0.1] }}\nvelocity = [1.0, 0.0, 0.0]\n"
    ))
    .unwrap_err();
    assert!(e.contains("`[[inflow]]`") && e.contains("only to LBM"), "{e}");
    // and the other way round
    let lbm = "solver = \"lbm\"\nduration = 0.1\n[domain]\nsize = [0.4, 0.2, 0.2]\nresolution = 32\n\
               [fluid]\nviscosity = 1e-6\nmax_speed = 2.0\n[sph]\nspacing = 0.01\n";
    let e = Scene::parse(lbm, Path::new("lbm.toml")).unwrap_err().to_string();
    assert!(
        e.contains("lbm.toml:9: `[sph]`") && e.contains("only to SPH scenes"),
        "{e}"
    );
    // a key of another pressure solver
    let e = parse(&BASE.replace("spacing = 0.02", "spacing = 0.02\nsound_speed = 20.0")).unwrap_err();
    assert!(
        e.contains("test.toml:14: `sph.sound_speed`") && e.contains("wcsph"),
        "{e}"
    );
    let e = parse(&BASE.replace(
        "spacing = 0.02",
        "spacing = 0.02
pressure = \"wcsph\"
wall_pressure = true",
    ))
    .unwrap_err();
    assert!(
        e.contains("test.toml:15: `sph.wall_pressure`") && e.contains("dfsph"),
        "{e}"
    );
    match parse(&BASE.replace(
        "spacing = 0.02",
        "spacing = 0.02
wall_pressure = true",
    ))
    .unwrap()
    .pressure()
    {
        Pressure::Dfsph(c) => assert!(c.wall_pressure),
        _ => panic!("dfsph expected"),
    }
}

#[test]
fn out_of_range_spacing_names_the_range() {
    let e = parse(&BASE.replace("spacing = 0.02", "spacing = 2.0")).unwrap_err();
    assert!(
        e.contains("test.toml:13: `sph.spacing` = 2: accepted range 1e-4 ..= 1 m"),
        "{e}"
    );
    let e = parse(
        &BASE
            .replace("spacing = 0.02", "spacing = 0.0001")
            .replace("size = [0.2, 0.2, 0.2]", "size = [0.3, 0.2, 0.2]"),
    )
    .unwrap_err();
    assert!(
        e.contains("test.toml:13: `sph.spacing`") && e.contains("3000 spacings"),
        "{e}"
    );
    let e = parse(&BASE.replace("spacing = 0.02", "spacing = -0.02")).unwrap_err();
    assert!(e.contains("`sph.spacing` = -0.02"), "{e}");
    let e = parse(&BASE.replace("[sph]\n", "[sph]\nsurface_tension = -1.0\n")).unwrap_err();
    assert!(
        e.contains("test.toml:13: `sph.surface_tension` = -1: accepted range 0 ..= 10"),
        "{e}"
    );
    let e = parse(&BASE.replace("[sph]\n", "[sph]\nwall_viscosity = -1e-3\n")).unwrap_err();
    assert!(
        e.contains("test.toml:13: `sph.wall_viscosity` = -0.001: accepted range 0 ..= 1 m²/s"),
        "{e}"
    );
    // in range, it reaches the solver's configuration (default 0: free-slip walls)
    let s = parse(&BASE.replace("[sph]\n", "[sph]\nwall_viscosity = 2e-3\n")).unwrap();
    assert_eq!(s.config().wall_viscosity, 2e-3);
    assert_eq!(parse(BASE).unwrap().config().wall_viscosity, 0.0);
    let e = parse(&BASE.replace("[sph]\n", "[sph]\ncfl = 1.5\n")).unwrap_err();
    assert!(
        e.contains("test.toml:13: `sph.cfl` = 1.5: accepted range (0, 1]"),
        "{e}"
    );
}

#[test]
fn missing_mesh_files_name_file_and_line() {
    let text = BASE.replace(
        "box = { min = [0.0, 0.0, 0.0], max = [0.2, 0.1, 0.2] }",
        "mesh = \"no_such_liquid.obj\"",
    );
    let e = parse(&text).unwrap().liquid().unwrap_err().to_string();
    assert!(
        e.contains("test.toml") && e.contains("(line 16)") && e.contains("no_such_liquid.obj"),
        "{e}"
    );
    let text =
        format!("{BASE}\n[control]\n[[control.set]]\nname = \"shape\"\nmesh = \"no_such_target.obj\"\nw_a = 10.0\n");
    let s = parse(&text).unwrap();
    let Pressure::Dfsph(c) = s.pressure() else {
        unreachable!()
    };
    let e = s.world(Dfsph::new(c), &Par::Seq).err().unwrap().to_string();
    assert!(
        e.contains("test.toml") && e.contains("`shape`") && e.contains("line 21") && e.contains("no_such_target.obj"),
        "{e}"
    );
}

/// 500 particles in a closed 20 cm tank, 30 steps with each pressure solver:
/// every position, velocity and density finite, no particle lost, and only
/// the arrays the scene uses (no control, XSPH or id planes).
#[test]
fn tiny_scene_runs_finite_and_keeps_its_particles() {
    let par = Par::threads(2).unwrap();
    let with_walls = "wall_pressure = true\n";
    for (pressure, extra) in [("dfsph", ""), ("dfsph", with_walls), ("wcsph", ""), ("mueller", "")] {
        let s = parse(&BASE.replace("[sph]\n", &format!("[sph]\npressure = \"{pressure}\"\n{extra}"))).unwrap();
        macro_rules! check {
            ($solver:expr) => {{
                let mut w = s.world($solver, &par).unwrap();
                assert!(w.control.is_none());
                let p = w.sph.particles();
                assert_eq!(p.len(), 10 * 5 * 10, "{pressure}");
                assert!(
                    !p.has(Attr::ControlX) && !p.has(Attr::XsphX) && !p.has(Attr::Id),
                    "{pressure}"
                );
                for k in 0..30 {
                    w.step(&par)
                        .unwrap_or_else(|e| panic!("{pressure}: step {k}: {e}"));
                }
                let p = w.sph.particles();
                assert_eq!(p.len(), 500, "{pressure}: particle count");
                for i in 0..p.len() {
                    let ok = p.position(i).iter().chain(&p.velocity(i)).all(|v| v.is_finite());
                    assert!(ok, "{pressure}: particle {i}");
                }
                assert!(w.sph.time() > 0.0);
            }};
        }
        match s.pressure() {
            Pressure::Dfsph(c) => check!(Dfsph::new(c)),
            Pressure::Wcsph(t) => check!(StateEquation::new(t)),
            Pressure::Mueller(m) => check!(StateEquation::new(m)),
        }
    }
}

/// `target_shape.toml` at spacing 2 cm (3600 particles) for its first 1.5 s,
/// while the bar stands still: about a fifth of the bar starts under water
/// (coverage after the first update ≤ 0.3; measured 0.18); attraction fills
/// it (coverage ≥ 0.75; measured 0.88), while without control and without
/// the gravity fade the water stays in the pool (≤ 0.35; measured 0.20).
#[test]
fn target_shape_fills_its_shape() {
    let path = scenes().join("target_shape.toml");
    let full = std::fs::read_to_string(&path).unwrap();
    let small = full
        .replace("spacing = 0.015 ", "spacing = 0.02 ")
        .replace("duration = 4.0 ", "duration = 1.5 ");
    assert_ne!(small, full);
    let off = small
        .replace("mode = \"detail_preserving\"", "mode = \"off\"")
        .replace("fade_gravity = true", "fade_gravity = false");
    let par = Par::threads(2).unwrap();
    let run = |text: &str| {
        let s = SphScene::parse(text, &path).unwrap();
        let Pressure::Dfsph(c) = s.pressure() else {
            unreachable!()
        };
        let mut w = s.world(Dfsph::new(c), &par).unwrap();
        assert_eq!(w.sph.particles().len(), 30 * 8 * 15);
        w.step(&par).unwrap();
        let start = w.coverage().unwrap();
        while w.sph.time() < 1.5 {
            w.step(&par).unwrap();
        }
        (start, w.coverage().unwrap())
    };
    let (start, filled) = par.install(|| run(&small));
    eprintln!("controlled: coverage {start:.3} -> {filled:.3}");
    assert!(start <= 0.3, "start {start}");
    assert!(filled >= 0.75, "filled {filled}");
    let (_, still) = par.install(|| run(&off));
    eprintln!("uncontrolled: coverage -> {still:.3}");
    assert!(still <= 0.35, "uncontrolled {still}");
}

/// A closed mesh as liquid is sampled on the particle lattice (the bar of
/// `data/meshes/bend/`, 4.75 l: ~1407 particles at 1.5 cm, within 10 %);
/// a box obstacle becomes two lattice layers of boundary particles and
/// takes its points out of the liquid; a sphere obstacle adds surface samples.
#[test]
fn mesh_liquid_and_obstacles_are_sampled() {
    let text = "solver = \"sph\"\nduration = 0.1\n[domain]\nsize = [0.6, 0.6, 0.3]\n[sph]\nspacing = 0.015\n\
                [[liquid]]\nmesh = \"../meshes/bend/bend_000.obj\"\n";
    let path = scenes().join("inline.toml");
    let s = SphScene::parse(text, &path).unwrap();
    let n: usize = s.liquid().unwrap().iter().map(|(p, _)| p.len()).sum();
    assert!((n as f64 - 1407.0).abs() < 141.0, "{n} particles in the bar");
    let walls = s.boundary().unwrap().len();
    let with = format!(
        "{text}[[obstacle]]\nbox = {{ min = [0.27, 0.0, 0.12], max = [0.33, 0.3, 0.18] }}\n\
         [[obstacle]]\nsphere = {{ centre = [0.1, 0.4, 0.1], radius = 0.05 }}\n"
    );
    let s = SphScene::parse(&with, &path).unwrap();
    let m: usize = s.liquid().unwrap().iter().map(|(p, _)| p.len()).sum();
    assert!(m < n, "the box obstacle takes points out of the liquid: {m} of {n}");
    let added = s.boundary().unwrap().len() - walls;
    // box: 4 × 20 × 4 lattice points, all within two layers of a face; sphere: ~4π r² / d² samples
    assert!(
        added > 4 * 20 * 4 && added < 4 * 20 * 4 + 200,
        "{added} obstacle particles"
    );
}

/// `sph.surface_tension` switches the Akinci 2013 pass on, and only then are
/// the particle normals allocated.
#[test]
fn surface_tension_is_allocated_only_when_asked_for() {
    let par = Par::Seq;
    for (gamma, want) in [(0.0, false), (0.05, true)] {
        let s = parse(&BASE.replace("[sph]\n", &format!("[sph]\nsurface_tension = {gamma}\n"))).unwrap();
        let Pressure::Dfsph(c) = s.pressure() else {
            panic!("dfsph is the default")
        };
        let mut w = s.world(Dfsph::new(c), &par).unwrap();
        for _ in 0..5 {
            w.step(&par).unwrap();
        }
        assert_eq!(w.sph.particles().has(Attr::NormalX), want, "gamma {gamma}");
    }
}

/// A box of liquid far too fine for the machine's memory is refused from its lattice count,
/// before a particle is sampled: the message counts the whole box (less its face layers), not
/// the part sampled up to the point where the memory ran out (a multiple of 2²⁰ near
/// memory / 256 B).
#[test]
fn a_liquid_box_too_fine_for_the_memory_is_refused_from_its_count() {
    let memory = detailflow::mem::physical_memory().expect("the machine reports its memory") as f64;
    // a spacing giving memory / 20 lattice sites over the 0.2 m cube: the half-full box then
    // holds memory / 40 particles, 6.4 × the memory at 256 B each
    let d = 0.2 / (memory / 20.0).cbrt();
    let text = BASE.replace("spacing = 0.02", &format!("spacing = {d}"));
    let scene = parse(&text).unwrap();
    let e = scene.liquid().err().expect("refused").to_string();
    assert!(e.contains("raise `sph.spacing`"), "{e}");
    let count: f64 = e
        .split("the liquid at least ")
        .nth(1)
        .and_then(|r| r.split(' ').next())
        .and_then(|v| v.parse().ok())
        .unwrap_or(f64::NAN);
    let n = |len: f64| (len / d).round() - 2.0;
    let whole = n(0.2) * n(0.1) * n(0.2);
    assert!(
        count >= 0.99 * whole && count <= whole * 1.01,
        "{count} against {whole}: {e}"
    );
}

/// A gravity out of range names its line, as in lattice scenes.
#[test]
fn a_bad_gravity_names_its_line() {
    let e = parse(&BASE.replace("[0.0, -9.81, 0.0]", "[0.0, nan, 0.0]")).unwrap_err();
    assert!(
        e.starts_with("test.toml:10: `fluid.gravity` = [0.0, NaN, 0.0]:") && e.contains("±1000 m/s²"),
        "{e}"
    );
}

/// Shapes that hold no particle name their entry's line, as in lattice scenes.
#[test]
fn shapes_that_hold_no_particle_name_their_line() {
    let outside = BASE
        .replace("max = [0.2, 0.1, 0.2]", "max = [0.9, 0.1, 0.2]")
        .replace("min = [0.0, 0.0, 0.0]", "min = [0.5, 0.0, 0.0]");
    let e = parse(&outside).unwrap().liquid().unwrap_err().to_string();
    assert!(
        e.contains("[[liquid]] entry 1 (line 16): no particle at spacing"),
        "{e}"
    );
    let thin = format!("{BASE}\n[[obstacle]]\nbox = {{ min = [0.1, 0.0, 0.0], max = [0.1001, 0.2, 0.2] }}\n");
    let e = parse(&thin).unwrap().boundary().err().unwrap().to_string();
    assert!(
        e.contains("[[obstacle]] entry 1 (line 19): the box holds no lattice point"),
        "{e}"
    );
}

/// A scene without liquid says what to add: no single line is at fault.
#[test]
fn a_scene_without_liquid_says_what_to_add() {
    let dry = BASE.replace(
        "[[liquid]]\nbox = { min = [0.0, 0.0, 0.0], max = [0.2, 0.1, 0.2] }\n",
        "",
    );
    let e = parse(&dry).unwrap_err();
    assert!(
        e.starts_with(
            "test.toml: an SPH scene needs at least one [[liquid]] shape: add a `[[liquid]]` table with a `box`"
        ),
        "{e}"
    );
}
