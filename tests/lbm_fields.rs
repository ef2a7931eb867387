//! The bulk field export (frame dumps) equals the per-cell moments, and the threaded export
//! equals the sequential one bit for bit.

use detailflow::lbm::{Collision, Face, FreeSurfaceConfig, LbmConfig, LbmSolver, Phase};
use detailflow::par::Par;

#[test]
fn write_fields_equals_per_cell_moments_at_both_parities() {
    let cfg = LbmConfig {
        size: [10, 9, 7],
        faces: [[Face::Periodic; 2], [Face::Wall; 2], [Face::Periodic; 2]],
        collision: Collision::trt(0.7),
        body_force: [0.0, -1e-4, 0.0],
        force_field: false,
    };
    let mut s = LbmSolver::new(cfg).unwrap();
    s.enable_free_surface(FreeSurfaceConfig::default(), |x, y, _| {
        if y < 4 + x % 3 {
            Phase::Liquid
        } else {
            Phase::Gas
        }
    });
    let par = Par::threads(1).unwrap();
    let n = 10 * 9 * 7;
    for steps in [3, 4] {
        while s.time() < steps {
            s.step(&par);
        }
        let (mut rho, mut ux, mut uy, mut uz, mut flags, mut fill) = (
            vec![0.0; n],
            vec![0.0; n],
            vec![0.0; n],
            vec![0.0; n],
            vec![0u8; n],
            vec![0.0; n],
        );
        s.write_fields(&mut rho, [&mut ux, &mut uy, &mut uz], &mut flags, Some(&mut fill));
        for threads in [1, 2] {
            let (mut r2, mut x2, mut y2, mut z2, mut f2, mut p2) = (
                vec![9.0; n],
                vec![9.0; n],
                vec![9.0; n],
                vec![9.0; n],
                vec![9u8; n],
                vec![9.0; n],
            );
            let par = Par::threads(threads).unwrap();
            s.write_fields_par(&mut r2, [&mut x2, &mut y2, &mut z2], &mut f2, Some(&mut p2), &par);
            let bits = |v: &[f32]| v.iter().map(|f| f.to_bits()).collect::<Vec<_>>();
            for (a, b) in [(&rho, &r2), (&ux, &x2), (&uy, &y2), (&uz, &z2), (&fill, &p2)] {
                assert_eq!(bits(a), bits(b), "{threads} thread(s)");
            }
            assert_eq!(flags, f2);
        }
        for z in 0..7 {
            for y in 0..9 {
                for x in 0..10 {
                    let k = x + 10 * (y + 9 * z);
                    assert_eq!(fill[k], s.fill(x, y, z));
                    if s.is_fluid(x, y, z) {
                        let m = s.moments(x, y, z);
                        assert!((rho[k] - m.rho).abs() < 1e-6, "t={steps} ({x},{y},{z}) rho");
                        for (a, c) in [&ux, &uy, &uz].iter().enumerate() {
                            assert!((c[k] - m.u[a]).abs() < 1e-6, "t={steps} ({x},{y},{z}) u{a}");
                        }
                    } else {
                        assert_eq!(rho[k], 0.0);
                    }
                }
            }
        }
    }
}

/// Walls that never change are left out of frames: the dump's field window is the box of
/// non-wall cells, its values equal the whole-lattice export at the same cells bit for bit, and
/// the header records where the window sits in the lattice.
#[test]
fn frames_store_the_box_of_cells_that_are_not_walls() {
    use detailflow::io::dump::FrameReader;
    use detailflow::io::frames::LbmFrames;
    let (nx, ny, nz) = (12usize, 9usize, 10usize);
    let cfg = LbmConfig {
        size: [nx, ny, nz],
        faces: [[Face::Wall; 2]; 3],
        collision: Collision::trt(0.7),
        body_force: [0.0, -1e-4, 0.0],
        force_field: false,
    };
    let mut s = LbmSolver::new(cfg).unwrap();
    // solid slabs: x < 2, z < 3 and z ≥ 8; a solid block inside the open box does not shrink it
    s.add_obstacle(|x, _, z| x < 2 || !(3..8).contains(&z) || (x == 6 && z == 5));
    s.enable_free_surface(FreeSurfaceConfig::default(), |_, y, _| {
        if y < 4 {
            Phase::Liquid
        } else {
            Phase::Gas
        }
    });
    let b = s.open_box();
    assert_eq!((b.origin, b.size), ([2, 0, 3], [10, 9, 5]));
    let par = Par::threads(2).unwrap();
    for _ in 0..5 {
        s.step(&par);
    }
    let n = nx * ny * nz;
    let (mut rho, mut ux, mut uy, mut uz, mut flags, mut fill) = (
        vec![0.0; n],
        vec![0.0; n],
        vec![0.0; n],
        vec![0.0; n],
        vec![0u8; n],
        vec![0.0; n],
    );
    s.write_fields(&mut rho, [&mut ux, &mut uy, &mut uz], &mut flags, Some(&mut fill));
    let path = std::env::temp_dir().join(format!("detailflow-window-{}.dfd", std::process::id()));
    let mut f = LbmFrames::create(&path, &s, 7, 1).unwrap();
    f.set_par(par.clone());
    par.install(|| f.write(&s, None, 0.5)).unwrap();
    f.finish().unwrap();
    let r = FrameReader::open(&path).unwrap();
    let spec = r.spec();
    assert_eq!(
        (spec.dims, spec.origin, spec.lattice),
        ([10, 9, 5], [2, 0, 3], [12, 9, 10])
    );
    let planes = [
        (r.f32(0, "density", 0).unwrap(), &rho),
        (r.f32(0, "velocity", 0).unwrap(), &ux),
        (r.f32(0, "velocity", 1).unwrap(), &uy),
        (r.f32(0, "velocity", 2).unwrap(), &uz),
        (r.f32(0, "fill", 0).unwrap(), &fill),
    ];
    let flags_field = r.field_index("flags").unwrap();
    let detailflow::io::dump::Plane::U8(stored_flags) = r.plane(0, flags_field, 0).unwrap() else {
        panic!("flags are u8")
    };
    for (i, &flag) in stored_flags.iter().enumerate() {
        let (x, y, z) = (2 + i % 10, i / 10 % 9, 3 + i / 90);
        let k = x + nx * (y + ny * z);
        assert_eq!(flag, flags[k], "flags at ({x},{y},{z})");
        for (p, (got, want)) in planes.iter().enumerate() {
            assert_eq!(got[i].to_bits(), want[k].to_bits(), "plane {p} at ({x},{y},{z})");
        }
    }
    // the tools place the window in the lattice: VTK origin at its first cell centre, slices
    // indexed in lattice cells, and an index outside the stored cells named as such
    let out = std::env::temp_dir().join(format!("detailflow-window-{}", std::process::id()));
    let (files, _) = detailflow::io::export::export(&path, &out, detailflow::io::export::Format::Vti, None).unwrap();
    let vti = std::fs::read_to_string(&files[0]).unwrap();
    assert!(
        vti.contains("Origin=\"2.5 0.5 3.5\"") && vti.contains("WholeExtent=\"0 9 0 8 0 4\""),
        "{}",
        &vti[..300]
    );
    let slice = |index| detailflow::io::render::Slice {
        field: "fill".into(),
        axis: 2,
        index: Some(index),
        scale: 1,
    };
    assert!(detailflow::io::render::render(&path, &out, &slice(5), None).is_ok());
    let msg = detailflow::io::render::render(&path, &out, &slice(1), None)
        .err()
        .unwrap();
    assert!(
        msg.contains("cells 3 to 7 along axis 2") && msg.contains("walls"),
        "{msg}"
    );
    let msg = detailflow::io::render::render(&path, &out, &slice(10), None)
        .err()
        .unwrap();
    assert!(msg.contains("outside the lattice") && msg.contains("10 cells"), "{msg}");
    std::fs::remove_dir_all(&out).ok();
    std::fs::remove_file(&path).ok();
}
