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
    // refusals
    let bad = detailflow(&["export", dump.to_str().unwrap(), "--out", o, "--frame", "999"]);
    assert!(!bad.status.success() && String::from_utf8_lossy(&bad.stderr).contains("frame 999 does not exist"));
    let bad = detailflow(&["export", dump.to_str().unwrap(), "--out", o, "--format", "png"]);
    assert!(!bad.status.success() && String::from_utf8_lossy(&bad.stderr).contains("unknown export format `png`"));
    std::fs::remove_dir_all(&dir).ok();
}
