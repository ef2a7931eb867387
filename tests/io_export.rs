//! Exports of a run's frame dump: VTK ImageData with every field, the liquid
//! surface as OBJ, and clear refusals.

use std::process::Command;

fn detailflow(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_detailflow"))
        .args(args)
        .output()
        .expect("binary runs")
}

#[test]
fn a_dam_break_dump_exports_to_vti_and_obj() {
    let dir = std::env::temp_dir().join(format!("detailflow-export-{}", std::process::id()));
    let d = dir.to_str().unwrap();
    let run = detailflow(&["run", "dam_break", "--resolution", "6", "--until", "0.03", "--out", d]);
    assert!(run.status.success(), "{}", String::from_utf8_lossy(&run.stderr));
    let dump = dir.join("run.dfd");
    let out = dir.join("export");
    let o = out.to_str().unwrap();
    let vti = detailflow(&["export", dump.to_str().unwrap(), "--out", o, "--frame", "1"]);
    assert!(vti.status.success(), "{}", String::from_utf8_lossy(&vti.stderr));
    let text = std::fs::read_to_string(out.join("frame_0001.vti")).unwrap();
    // tank 4a x 2.5a x a with a = 6 cells: 24 x 15 x 6
    let cells = 24 * 15 * 6;
    assert!(text.contains("WholeExtent=\"0 23 0 14 0 5\""), "{}", &text[..300]);
    for name in ["density", "velocity", "flags", "fill"] {
        let start = text
            .find(&format!("Name=\"{name}\""))
            .unwrap_or_else(|| panic!("no {name} array"));
        let body = &text[start..];
        let body = &body[body.find('>').unwrap() + 1..body.find("</DataArray>").unwrap()];
        let comps = if name == "velocity" { 3 } else { 1 };
        let values: Vec<f64> = body.split_whitespace().map(|v| v.parse().unwrap()).collect();
        assert_eq!(values.len(), cells * comps, "{name}");
        assert!(values.iter().all(|v| v.is_finite()), "{name}");
    }
    let obj = detailflow(&["export", dump.to_str().unwrap(), "--out", o, "--format", "obj"]);
    assert!(obj.status.success(), "{}", String::from_utf8_lossy(&obj.stderr));
    let mesh = detailflow::geometry::read_obj(out.join("surface_0000.obj")).expect("surface parses back");
    assert!(!mesh.triangles().is_empty(), "the initial column has a surface");
    // PNG previews: one per frame, size = lattice slice × scale
    let png = detailflow(&[
        "render",
        dump.to_str().unwrap(),
        "--out",
        o,
        "--field",
        "fill",
        "--scale",
        "3",
    ]);
    assert!(png.status.success(), "{}", String::from_utf8_lossy(&png.stderr));
    let bytes = std::fs::read(out.join("fill_0001.png")).unwrap();
    assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n");
    let (w, h) = (
        u32::from_be_bytes(bytes[16..20].try_into().unwrap()),
        u32::from_be_bytes(bytes[20..24].try_into().unwrap()),
    );
    assert_eq!(
        (w, h),
        (24 * 3, 15 * 3),
        "a z-slice of 24 x 15 cells at 3 pixels per cell"
    );
    let bad = detailflow(&["render", dump.to_str().unwrap(), "--out", o, "--field", "nope"]);
    assert!(!bad.status.success() && String::from_utf8_lossy(&bad.stderr).contains("no field `nope`"));
    // an image too large to hold is refused before anything is allocated
    let bad = detailflow(&["render", dump.to_str().unwrap(), "--out", o, "--scale", "1000000"]);
    let e = String::from_utf8_lossy(&bad.stderr);
    assert!(!bad.status.success() && e.contains("lower --scale"), "{e}");
    let bad = detailflow(&[
        "render",
        dump.to_str().unwrap(),
        "--out",
        o,
        "--scale",
        "1000000",
        "--sheet",
    ]);
    assert!(!bad.status.success() && String::from_utf8_lossy(&bad.stderr).contains("lower --scale"));
    // refusals
    let bad = detailflow(&["export", dump.to_str().unwrap(), "--out", o, "--frame", "999"]);
    assert!(!bad.status.success() && String::from_utf8_lossy(&bad.stderr).contains("frame 999 does not exist"));
    let bad = detailflow(&["export", dump.to_str().unwrap(), "--out", o, "--format", "png"]);
    assert!(!bad.status.success() && String::from_utf8_lossy(&bad.stderr).contains("unknown export format `png`"));
    std::fs::remove_dir_all(&dir).ok();
}

/// Slices need a field with one value per cell: the tracers and checkpoint state of an intact dump are
/// refused by name (they once indexed past their planes), for render, the contact sheet and compare.
#[test]
fn slices_of_fields_that_are_not_per_cell_are_refused() {
    let dir = std::env::temp_dir().join(format!("detailflow-export-slices-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let scene = dir.join("t.toml");
    std::fs::write(
        &scene,
        "solver = \"lbm\"\nduration = 0.02\n[domain]\nsize = [0.16, 0.1, 0.04]\nresolution = 16\n[fluid]\n\
         viscosity = 1e-6\ngravity = [0.0, -9.81, 0.0]\nmax_speed = 1.0\nfree_surface = true\n[[liquid]]\n\
         box = { min = [0.0, 0.0, 0.0], max = [0.06, 0.08, 0.04] }\n[output]\nfps = 100\ntracers = 4\n",
    )
    .unwrap();
    let out = dir.join("run");
    let (s, o) = (scene.to_str().unwrap(), out.to_str().unwrap());
    let run = detailflow(&["run", s, "--out", o, "--checkpoint", "0.01"]);
    assert!(run.status.success(), "{}", String::from_utf8_lossy(&run.stderr));
    let dump = out.join("run.dfd");
    let d = dump.to_str().unwrap();
    let png = dir.join("png");
    let p = png.to_str().unwrap();
    for field in ["tracers", "state.df"] {
        for extra in [&[][..], &["--sheet"][..]] {
            let mut args = vec!["render", d, "--out", p, "--field", field];
            args.extend_from_slice(extra);
            let r = detailflow(&args);
            let e = String::from_utf8_lossy(&r.stderr);
            assert!(
                !r.status.success() && e.contains(&format!("field `{field}`")) && e.contains("one value per cell"),
                "{args:?}: {e}"
            );
        }
    }
    let r = detailflow(&["compare", d, d, "--out", p, "--field", "tracers"]);
    let e = String::from_utf8_lossy(&r.stderr);
    assert!(!r.status.success() && e.contains("one value per cell"), "{e}");
    // the per-cell fields still render
    let r = detailflow(&["render", d, "--out", p, "--field", "fill"]);
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    std::fs::remove_dir_all(&dir).ok();
}
