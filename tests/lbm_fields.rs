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
