//! Point-cloud export: SPH dumps to binary PLY (position, velocity,
//! density; the values read back equal the dump's, bit for bit) and to VTU;
//! an LBM dump without tracers is refused for PLY, and VTU refuses lattices.

use detailflow::io::dump::FrameReader;
use detailflow::io::export::{export, ExportError, Format};
use detailflow::io::frames::LbmFrames;
use detailflow::io::sph_frames::SphFrames;
use detailflow::lbm::{LbmConfig, LbmSolver};
use detailflow::par::Par;
use detailflow::sph::{box_lattice, Boundary, CubicSpline, Dfsph, SphConfig, SphSolver};
use std::path::PathBuf;

fn temp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("detailflow-points-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d.join(name)
}

#[test]
fn sph_particles_export_as_ply_and_vtu() {
    let d = 0.05;
    let par = Par::Seq;
    let mut walls = Boundary::new();
    walls.add_tank([0.0; 3], [0.4, 0.4, 0.4], d, 2, false);
    let cfg = SphConfig::water(d, ([-0.2; 3], [0.6; 3]));
    let mut sph = SphSolver::<CubicSpline, _>::new(cfg, Dfsph::default(), walls, &par).unwrap();
    sph.add_fluid(&box_lattice([0.0; 3], [0.4, 0.2, 0.4], d), |_| [0.0; 3])
        .unwrap();
    let dump = temp("sph.dfd");
    let mut frames = SphFrames::create(&dump, &sph, 3, 2).unwrap();
    frames.write(&sph).unwrap();
    for _ in 0..4 {
        sph.step(&par).unwrap();
    }
    frames.write(&sph).unwrap();
    frames.finish().unwrap();
    let out = temp("ply");
    let (files, damage) = export(&dump, &out, Format::Ply, None).unwrap();
    assert!(damage.is_none() && files.len() == 2);
    let bytes = std::fs::read(&files[1]).unwrap();
    let end = b"end_header\n";
    let at = bytes.windows(end.len()).position(|w| w == end).unwrap() + end.len();
    let head = String::from_utf8_lossy(&bytes[..at]);
    let n = sph.particles().len();
    assert!(
        head.contains(&format!("element vertex {n}")) && head.contains("property float density"),
        "{head}"
    );
    assert_eq!(bytes.len() - at, n * 7 * 4);
    let r = FrameReader::open(&dump).unwrap();
    let (x, rho) = (r.f32(1, "positions", 0).unwrap(), r.f32(1, "densities", 0).unwrap());
    for i in [0, n / 2, n - 1] {
        let rec = &bytes[at + i * 28..at + (i + 1) * 28];
        let f = |k: usize| f32::from_le_bytes(rec[4 * k..4 * k + 4].try_into().unwrap());
        assert_eq!(f(0).to_bits(), x[i].to_bits());
        assert_eq!(f(6).to_bits(), rho[i].to_bits());
    }
    let (vtu, _) = export(&dump, &temp("vtu"), Format::Vtu, Some(&[0])).unwrap();
    let text = std::fs::read_to_string(&vtu[0]).unwrap();
    assert!(text.contains(&format!("NumberOfPoints=\"{n}\"")) && text.contains("Name=\"density\""));
    assert_eq!(text.matches("<DataArray").count(), text.matches("</DataArray>").count());
    assert!(matches!(
        export(&dump, &temp("vti"), Format::Vti, None),
        Err(ExportError::NotLattice(_))
    ));
}

#[test]
fn lattice_dumps_without_tracers_refuse_point_export() {
    let s = LbmSolver::new(LbmConfig::periodic([8, 8, 8], 0.7)).unwrap();
    let dump = temp("lbm.dfd");
    let mut f = LbmFrames::create(&dump, &s, 1, 1).unwrap();
    f.write(&s, None, 0.0).unwrap();
    f.finish().unwrap();
    let e = export(&dump, &temp("x"), Format::Ply, None).unwrap_err();
    assert!(e.to_string().contains("tracers"), "{e}");
    assert!(matches!(
        export(&dump, &temp("y"), Format::Vtu, None),
        Err(ExportError::NotParticles(_))
    ));
}

/// A frame whose velocities or densities hold fewer particles than its positions (a foreign or
/// damaged writer; the plane lengths are valid) is refused naming the frame and the fields.
#[test]
fn point_fields_of_other_lengths_are_refused() {
    use detailflow::io::dump::{DumpSpec, ElemType, FieldData, FieldSpec, FrameWriter};
    let pf = FieldSpec::per_frame;
    for (name, short_v, short_rho) in [("short_v.dfd", 5, 10), ("short_rho.dfd", 10, 3)] {
        let path = temp(name);
        let spec = DumpSpec::sph(1, 10)
            .with(pf("positions", ElemType::F32, 3))
            .with(pf("velocities", ElemType::F32, 3))
            .with(pf("densities", ElemType::F32, 1));
        let mut w = FrameWriter::create(&path, spec).unwrap();
        let p = vec![0.5f32; 10];
        let v = vec![0.0f32; short_v];
        let rho = vec![1000.0f32; short_rho];
        let fields = [
            FieldData::F32x3([&p, &p, &p]),
            FieldData::F32x3([&v, &v, &v]),
            FieldData::F32(&rho),
        ];
        w.append(0.0, 0, &fields).unwrap();
        w.finish().unwrap();
        for format in [Format::Ply, Format::Vtu] {
            let e = export(&path, &temp("short_out"), format, None).unwrap_err();
            assert!(matches!(e, ExportError::Counts { .. }), "{e}");
            let text = e.to_string();
            assert!(text.contains("frame 0") && text.contains("`positions` 10"), "{text}");
        }
    }
}

/// An LBM dump header whose field window has an empty axis is refused by the writer and by the
/// reader (it once reached the surface export and the slice render as a panic).
#[test]
fn an_lbm_window_with_an_empty_axis_is_refused() {
    use detailflow::io::dump::{DumpSpec, ElemType, FieldSpec, FrameWriter};
    let spec = DumpSpec::lbm(1, [0, 10, 4]).with(FieldSpec::per_frame("fill", ElemType::F32, 1));
    let e = FrameWriter::create(temp("empty_axis.dfd"), spec)
        .err()
        .unwrap()
        .to_string();
    assert!(e.contains("empty axis"), "{e}");
}
