//! Droplets and films of the free surface that have no fluid cells
//! (`src/lbm/free_surface/`, "stranded" interface cells): a droplet of such
//! cells is removed and its mass goes to the surface; a stranded cell never
//! hoards liquid beyond its density.
//!
//! | case | outcome |
//! |---|---|
//! | two-cell droplet (cells side by side along z) thrown at (0.08, 0.06, 0) through gas over a pool, g = 1e-4, τ = 0.5001 + LES | finite for 3000 steps, mass within 1e-4 (measured 2e-5), the pool left at rest, the droplet's two cells of liquid on the pool's surface. It used to stay in place at full fill while gravity sped it up: stopped as too fast (0.411) at step 2450 |
//! | a dam break in a channel periodic in x and z (48 × 24 × 8), whose surge runs across the x face into the column's back | every interior interface cell listed once and every listed cell an interface cell after each of 3000 steps, mass within 1e-6 every 100 steps. An emptying cell next to a cell filled in the same step across a periodic face used to miss that neighbour, so the filled cell was listed twice |
//! | a 12 × 22 column collapsing in a 48 × 24 × 12 tank (g = 2e-4), splashing up the far wall into sheets and drops | finite for 4000 steps, mass within 1e-4, no stranded cell above 1.5 ρ two steps running (single steps reach 4.3 ρ: a neighbour's excess, passed on in the next step; such cells held up to 14 ρ in the large dam break). It used to stop with a non-finite value at step 1350 |

use detailflow::lbm::lattice::cell;
use detailflow::lbm::{Collision, Face, FreeSurfaceConfig, LbmConfig, LbmSolver, Phase};
use detailflow::par::Par;
use detailflow::world::World;

fn tank(size: [usize; 3], g: f32) -> LbmSolver {
    LbmSolver::new(LbmConfig {
        size,
        faces: [[Face::Wall; 2]; 3],
        collision: Collision::bgk(0.5001),
        body_force: [0.0, -g, 0.0],
        force_field: false,
    })
    .unwrap()
}

#[test]
fn a_two_cell_droplet_thrown_through_gas_stays_finite_and_conserves_mass() {
    let (nx, ny, nz) = (32usize, 24usize, 12usize);
    let droplet = |x: usize, y: usize, z: usize| x == 8 && y == 14 && (z == 5 || z == 6);
    let mut s = tank([nx, ny, nz], 1e-4);
    s.enable_free_surface(FreeSurfaceConfig::default(), |x, y, z| {
        if y < 4 || droplet(x, y, z) {
            Phase::Liquid
        } else {
            Phase::Gas
        }
    });
    s.initialise(|x, y, z| {
        if droplet(x, y, z) {
            (1.0, [0.08, 0.06, 0.0])
        } else {
            (1.0, [0.0; 3])
        }
    });
    let m0 = s.total_mass();
    let mut w = World::new(s, Par::threads(2).unwrap());
    w.check_interval = 50;
    for step in 0..3000 {
        if let Err(e) = w.step() {
            panic!("step {step}: {e}");
        }
    }
    let s = &w.lbm;
    let m1 = s.total_mass();
    assert!(((m1 - m0) / m0).abs() < 1e-4, "mass {m0} -> {m1}");
    // the pool is left at rest (the droplet's speed went with it)
    assert!(s.max_speed() < 0.01, "max speed {}", s.max_speed());
    // nothing liquid is left above the pool's surface layer
    let above = (0..nz)
        .flat_map(|z| (6..ny).flat_map(move |y| (0..nx).map(move |x| (x, y, z))))
        .filter(|&(x, y, z)| s.fill(x, y, z) > 0.0)
        .count();
    assert_eq!(above, 0, "cells holding liquid above the pool");
    let fs = s.free_surface().unwrap();
    assert!(
        fs.redistributed_mass() > 1.9,
        "the droplet's mass should have gone to the surface: {}",
        fs.redistributed_mass()
    );
    assert_eq!(fs.lost_mass(), 0.0);
}

#[test]
fn a_collapsing_column_splashing_into_drops_stays_finite_and_no_stranded_cell_hoards_liquid() {
    // a tall column collapsing in a short tank: the surge runs up the far wall
    // and into the lid, and the splash breaks into sheets and drops
    let (nx, ny, nz) = (48usize, 24usize, 12usize);
    let mut s = tank([nx, ny, nz], 2e-4);
    s.enable_free_surface(FreeSurfaceConfig::default(), |x, y, _| {
        if x < 12 && y < 22 {
            Phase::Liquid
        } else {
            Phase::Gas
        }
    });
    let m0 = s.total_mass();
    let mut w = World::new(s, Par::threads(2).unwrap());
    w.check_interval = 50;
    // stranded cells (a gas neighbour, no fluid neighbour) above 1.5 ρ after the last step
    let (mut over, mut before) = (Vec::new(), Vec::new());
    let mut worst = (0.0f32, 0usize);
    for step in 0..4000 {
        if let Err(e) = w.step() {
            panic!("step {step}: {e}");
        }
        let s = &w.lbm;
        let (fs, lat) = (s.free_surface().unwrap(), s.lattice());
        std::mem::swap(&mut over, &mut before);
        over.clear();
        for z in 0..nz {
            for y in 0..ny {
                for x in 0..nx {
                    let idx = lat.dims.interior(x, y, z);
                    if lat.kind(idx) != cell::INTERFACE {
                        continue;
                    }
                    let kinds = (1..19).map(|i| lat.kind(lat.neighbour(idx, i)));
                    if kinds.clone().any(|k| k == cell::FLUID) || !kinds.clone().any(|k| k == cell::GAS) {
                        continue;
                    }
                    let ratio = fs.mass(idx) / s.moments(x, y, z).rho;
                    if ratio > worst.0 {
                        worst = (ratio, step);
                    }
                    if ratio > 1.5 {
                        over.push(idx);
                    }
                }
            }
        }
        // one step above (a share of a neighbour's excess) passes on in the next
        if let Some(idx) = over.iter().find(|i| before.contains(i)) {
            panic!(
                "step {step}: stranded cell {:?} held over 1.5 ρ for two steps",
                lat.dims.coords(*idx)
            );
        }
    }
    eprintln!("largest m/ρ of a stranded cell: {:.3} (step {})", worst.0, worst.1);
    let m1 = w.lbm.total_mass();
    assert!(((m1 - m0) / m0).abs() < 1e-4, "mass {m0} -> {m1}");
}

#[test]
fn a_surge_across_a_periodic_face_keeps_each_interface_cell_listed_once() {
    let (nx, ny, nz) = (48usize, 24usize, 8usize);
    let mut s = LbmSolver::new(LbmConfig {
        size: [nx, ny, nz],
        faces: [[Face::Periodic; 2], [Face::Wall; 2], [Face::Periodic; 2]],
        collision: Collision::bgk(0.5001),
        body_force: [0.0, -2e-4, 0.0],
        force_field: false,
    })
    .unwrap();
    // a column against the x face, over a shallow pool: the surge leaves
    // through x = nx − 1 and comes back in at x = 0, into the column's foot
    s.enable_free_surface(FreeSurfaceConfig::default(), |x, y, _| {
        if (x < 12 && y < 20) || y < 2 {
            Phase::Liquid
        } else {
            Phase::Gas
        }
    });
    let m0 = s.total_mass();
    let mut w = World::new(s, Par::threads(2).unwrap());
    w.check_interval = 50;
    let mut across = 0usize;
    for step in 0..3000 {
        if let Err(e) = w.step() {
            panic!("step {step}: {e}");
        }
        let s = &w.lbm;
        let (fs, lat) = (s.free_surface().unwrap(), s.lattice());
        let listed: Vec<usize> = fs.interface_list().iter().map(|&x| x as usize).collect();
        assert!(
            listed.windows(2).all(|w| w[0] < w[1]),
            "step {step}: the interface list holds a cell twice or is out of order"
        );
        let mut flagged = 0usize;
        for z in 0..nz {
            for y in 0..ny {
                for x in 0..nx {
                    let idx = lat.dims.interior(x, y, z);
                    if lat.kind(idx) == cell::INTERFACE {
                        flagged += 1;
                        if x == nx - 1 && lat.kind(lat.dims.interior(0, y, z)) != cell::GAS {
                            across += 1;
                        }
                    }
                }
            }
        }
        assert_eq!(flagged, listed.len(), "step {step}: interface cells flagged vs listed");
        assert!(
            listed.iter().all(|&x| lat.kind(x) == cell::INTERFACE),
            "step {step}: a listed cell is not an interface cell"
        );
        // the total counts what is in flight through the surface, so it holds
        // at every step, also while the surge runs (f32 masses: rounding only)
        if step % 100 == 99 {
            let m = s.total_mass();
            assert!(((m - m0) / m0).abs() < 1e-6, "step {step}: mass {m0} -> {m}");
        }
    }
    // the surface did cross the periodic face
    assert!(across > 100, "interface cells at the x face next to liquid: {across}");
}

/// A free surface restored from a saved state continues exactly as the run it
/// was saved from (`LbmSolver::state` / `restore`): every step's fill
/// fractions, masses and populations are bit-equal. Fill fractions used to be
/// set again, in every step without conversions, for the cells that joined
/// the surface in the last step with conversions, from that step's density:
/// a restored run, which has no such cells, then drifted from the original
/// by up to 0.5 % in φ from its first step on.
#[test]
fn a_restored_surface_continues_bit_for_bit() {
    // a pool sloshing gently: cells convert now and then, not in every step
    let (nx, ny, nz) = (32usize, 20usize, 8usize);
    let pool = |_x: usize, y: usize, _z: usize| if y < 8 { Phase::Liquid } else { Phase::Gas };
    let build = || {
        let mut s = tank([nx, ny, nz], 2e-4);
        s.enable_free_surface(FreeSurfaceConfig::default(), pool);
        let k = std::f32::consts::TAU / nx as f32;
        s.initialise(|x, _, _| (1.0, [0.02 * (k * (x as f32 + 0.5)).sin(), 0.0, 0.0]));
        s
    };
    let par = Par::Seq;
    let mut a = build();
    for _ in 0..300 {
        a.step(&par);
    }
    // restored before each of 200 steps (some convert cells, most do not),
    // the next step must be the same as the original's
    let same = |x: &[f32], y: &[f32]| x.iter().zip(y).all(|(p, q)| p.to_bits() == q.to_bits());
    let conversions = |s: &LbmSolver| s.free_surface().unwrap().conversions();
    let mut quiet = 0;
    for step in 300..500 {
        let mut b = build();
        b.restore(&a.state()).unwrap();
        let before = conversions(&a);
        a.step(&par);
        b.step(&par);
        quiet += usize::from(conversions(&a) == before);
        let (sa, sb) = (a.state(), b.state());
        assert!(
            same(sa.fill.unwrap(), sb.fill.unwrap()),
            "step {step}: fill fractions differ"
        );
        assert!(same(sa.mass.unwrap(), sb.mass.unwrap()), "step {step}: masses differ");
        assert!(same(sa.df, sb.df), "step {step}: populations differ");
        assert_eq!(sa.flags, sb.flags, "step {step}: cell types differ");
    }
    assert!(quiet > 20, "steps without conversions: {quiet}");
}
