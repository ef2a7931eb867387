//! The engine against a naive reference.
//!
//! The reference below is a textbook D3Q19 lattice-Boltzmann code in f64:
//! one array of populations per cell, collide, then pull-stream into a second
//! array with `f_new[i][x] = f_post[i][x − c_i]`, periodic axes by modulo
//! indexing, and half-way bounce-back whenever the pull source is a wall. It
//! shares nothing with the engine but its public configuration types: it
//! builds its own velocity set, weights and opposite table, knows nothing of
//! the AA pattern, the shifted storage, halos, ghosts or SIMD, and runs every
//! step the same way.
//!
//! Each case builds one scene twice (engine and reference), steps both and
//! compares ρ and u of every fluid cell after **every** step, so odd and even
//! AA parities are both checked. The engine runs in f32, the reference in
//! f64; for speeds |u| ≤ 0.1 the two agree to about 1e-6, and every case
//! asserts a maximum absolute difference below [`TOL`] = 1e-5.

// Index loops over directions and axes read like the equations they implement.
#![allow(clippy::needless_range_loop)]

use detailflow::lbm::d3q19;
use detailflow::lbm::{Collision, Face, ForcingScheme, LbmConfig, LbmSolver, Model};
use detailflow::par::Par;

/// Largest accepted |engine − reference| for ρ and every velocity component
/// (f32 engine vs f64 reference, speeds up to 0.1, up to 30 steps).
const TOL: f64 = 1e-5;

mod reference;
use reference::*;

fn no_obstacle(_: usize, _: usize, _: usize) -> bool {
    false
}

/// Largest |Δρ| and |Δu_a| over all fluid cells (and check the cell types agree).
fn max_difference(label: &str, s: &LbmSolver, r: &Reference) -> (f64, f64) {
    let n = r.n;
    let (mut dr, mut du) = (0.0f64, 0.0f64);
    for z in 0..n[2] {
        for y in 0..n[1] {
            for x in 0..n[0] {
                assert_eq!(
                    s.is_fluid(x, y, z),
                    r.is_fluid(x, y, z),
                    "{label}: cell type at ({x},{y},{z})"
                );
                if !r.is_fluid(x, y, z) {
                    continue;
                }
                let m = s.moments(x, y, z);
                let (rho, u) = r.moments(x, y, z);
                assert!(
                    m.rho.is_finite() && m.u.iter().all(|c| c.is_finite()),
                    "{label}: non-finite at ({x},{y},{z})"
                );
                dr = dr.max((m.rho as f64 - rho).abs());
                for a in 0..3 {
                    du = du.max((m.u[a] as f64 - u[a]).abs());
                }
            }
        }
    }
    (dr, du)
}

/// Build `cfg` in the engine and the reference, step both `steps` times and
/// compare after every step (both AA parities). Returns the largest
/// difference seen over all steps.
fn run_case(
    label: &str,
    cfg: LbmConfig,
    obstacle: &dyn Fn(usize, usize, usize) -> bool,
    init: &InitState,
    steps: u64,
    par: &Par,
) -> f64 {
    assert_eq!(init.n, cfg.size);
    let mut r = Reference::new(&cfg, obstacle, init);
    let mut s = LbmSolver::new(cfg).unwrap();
    s.add_obstacle(obstacle);
    s.initialise(|x, y, z| init.get(x, y, z));
    let mut worst = 0.0f64;
    for t in 0..=steps {
        if t > 0 {
            s.step(par);
            r.step();
        }
        assert_eq!(s.time(), t);
        let (dr, du) = max_difference(label, &s, &r);
        // tolerance: TOL = 1e-5 absolute on ρ and on each component of u
        assert!(
            dr < TOL && du < TOL,
            "{label}: step {t}: max |Δρ| = {dr:.3e}, max |Δu| = {du:.3e}, tolerance {TOL:e}"
        );
        worst = worst.max(dr).max(du);
    }
    eprintln!("{label}: max difference over {steps} steps {worst:.2e}");
    worst
}

fn models() -> [(&'static str, Collision); 3] {
    [
        ("BGK tau=0.8", Collision::bgk(0.8)),
        ("TRT tau=0.6", Collision::trt(0.6)),
        ("TRT tau=1.3", Collision::trt(1.3)),
    ]
}

// ---------------------------------------------------------------------------
// Tests
// ---------------------------------------------------------------------------

/// The reference's self-built velocity set is the one the engine numbers.
#[test]
fn engine_velocity_set_matches_reference_set() {
    let v = VelocitySet::d3q19();
    assert_eq!(d3q19::Q, v.len());
    for i in 0..d3q19::Q {
        let k =
            v.c.iter()
                .position(|c| *c == d3q19::C[i])
                .expect("engine direction in reference set");
        assert!(
            (d3q19::W[i] as f64 - v.w[k]).abs() < 1e-7,
            "weight of {:?}",
            d3q19::C[i]
        );
        assert_eq!(v.c[v.opp[k]], d3q19::C[d3q19::OPP[i]]);
    }
}

/// Fully periodic boxes, including thin and single-cell axes, random smooth
/// initial field with |u| ≤ 0.05, 14 steps (odd step 13 and even step 14 and
/// all others compared). Tolerance: max |Δρ|, |Δu| < 1e-5.
#[test]
fn periodic_box_matches_reference() {
    let par = Par::threads(1).unwrap();
    let sizes = [
        [1, 1, 1],
        [1, 5, 3],
        [7, 4, 5],
        [17, 3, 2],
        [20, 9, 6],
        [3, 1, 8],
        [2, 2, 2],
    ];
    let mut worst = 0.0f64;
    for (k, size) in sizes.into_iter().enumerate() {
        for (name, collision) in models() {
            let mut cfg = LbmConfig::periodic(size, collision.tau);
            cfg.collision = collision;
            let init = InitState::random(size, 100 + k as u64, 0.02, 0.05);
            worst = worst.max(run_case(
                &format!("periodic {size:?} {name}"),
                cfg,
                &no_obstacle,
                &init,
                14,
                &par,
            ));
        }
    }
    eprintln!("periodic: worst {worst:.2e}");
}

/// Closed box, no-slip walls on all six faces, random initial velocity
/// (|u| ≤ 0.05), 15 steps (14 and 15 both compared). Tolerance: 1e-5.
#[test]
fn closed_box_matches_reference() {
    let par = Par::threads(1).unwrap();
    let sizes = [[1, 1, 1], [1, 4, 3], [6, 5, 7], [13, 8, 5], [4, 1, 9]];
    let mut worst = 0.0f64;
    for (k, size) in sizes.into_iter().enumerate() {
        for (name, collision) in models() {
            let mut cfg = LbmConfig::periodic(size, collision.tau);
            cfg.collision = collision;
            cfg.faces = [[Face::Wall; 2]; 3];
            let init = InitState::random(size, 200 + k as u64, 0.02, 0.05);
            worst = worst.max(run_case(
                &format!("closed {size:?} {name}"),
                cfg,
                &no_obstacle,
                &init,
                15,
                &par,
            ));
        }
    }
    eprintln!("closed box: worst {worst:.2e}");
}

/// Lid-driven cavity from rest: walls everywhere but the +y face, which
/// moves; a variant with z periodic, and a lid with a z component. 30 steps.
/// Tolerance: 1e-5.
#[test]
fn lid_driven_cavity_matches_reference() {
    let par = Par::threads(1).unwrap();
    let lids = [[0.08f32, 0.0, 0.0], [0.06, 0.0, -0.05]];
    let sizes = [[10, 9, 8], [7, 6, 1], [12, 5, 3]];
    let mut worst = 0.0f64;
    for size in sizes {
        for z_periodic in [false, true] {
            for lid in lids {
                for (name, collision) in models() {
                    let mut cfg = LbmConfig::periodic(size, collision.tau);
                    cfg.collision = collision;
                    cfg.faces = [
                        [Face::Wall, Face::Wall],
                        [Face::Wall, Face::MovingWall(lid)],
                        if z_periodic {
                            [Face::Periodic, Face::Periodic]
                        } else {
                            [Face::Wall, Face::Wall]
                        },
                    ];
                    let init = InitState::rest(size);
                    let label = format!("lid {size:?} z periodic {z_periodic} lid {lid:?} {name}");
                    worst = worst.max(run_case(&label, cfg, &no_obstacle, &init, 30, &par));
                }
            }
        }
    }
    eprintln!("lid-driven: worst {worst:.2e}");
}

/// Moving walls on both x faces, with velocity components along y and z,
/// meeting still walls on y and z: an edge cell moves with the sum of its
/// faces' velocities. 20 steps. Tolerance: 1e-5.
#[test]
fn moving_walls_meeting_walls_match_reference() {
    let par = Par::threads(1).unwrap();
    let size = [6, 7, 5];
    let mut worst = 0.0f64;
    for (name, collision) in models() {
        let mut cfg = LbmConfig::periodic(size, collision.tau);
        cfg.collision = collision;
        cfg.faces = [
            [
                Face::MovingWall([0.0, 0.05, 0.03]),
                Face::MovingWall([0.0, -0.02, 0.06]),
            ],
            [Face::Wall, Face::Wall],
            [Face::Wall, Face::Wall],
        ];
        let init = InitState::random(size, 300, 0.01, 0.03);
        worst = worst.max(run_case(
            &format!("two lids {size:?} {name}"),
            cfg,
            &no_obstacle,
            &init,
            20,
            &par,
        ));
    }
    eprintln!("two lids: worst {worst:.2e}");
}

/// Obstacles of the mixed scenes: a sphere inside and a block that straddles
/// the periodic x face (so its image lies in the halo).
fn sphere_and_straddling_block(x: usize, y: usize, z: usize) -> bool {
    let r2 = (x as f64 - 8.0).powi(2) + (y as f64 - 4.5).powi(2) + (z as f64 - 3.0).powi(2);
    let block = (x == 0 || x == 15) && (2..5).contains(&y) && (1..3).contains(&z);
    r2 <= 2.6 * 2.6 || block
}

/// Obstacle straddling the periodic y and z faces of the second mixed scene.
fn corner_block(x: usize, y: usize, z: usize) -> bool {
    let near = |c: usize, n: usize| c == 0 || c == n - 1;
    (near(y, 8) && (2..5).contains(&x)) || (near(z, 6) && (y == 3 || y == 4) && x >= 3) || (x == 5 && y == 5 && z == 2)
}

/// Mixed faces, an interior obstacle and a uniform body force, for both
/// forcing schemes and both collision models. Tolerance: 1e-5.
#[test]
fn obstacle_with_body_force_matches_reference() {
    let par = Par::threads(1).unwrap();
    let forces = [[1e-4f32, 0.0, 0.0], [2e-4, -1e-4, 1.5e-4]];
    let mut worst = 0.0f64;
    for force in forces {
        for scheme in [ForcingScheme::VelocityShift, ForcingScheme::Guo] {
            for (name, collision) in models() {
                // x periodic, y walls, z periodic, sphere + block across the x face
                let size = [16, 9, 7];
                let mut cfg = LbmConfig::periodic(size, collision.tau);
                cfg.collision = collision.with_forcing(scheme);
                cfg.faces[1] = [Face::Wall, Face::Wall];
                cfg.body_force = force;
                let init = InitState::random(size, 400, 0.01, 0.04);
                let label = format!("mixed A {size:?} {name} {scheme:?} F={force:?}");
                worst = worst.max(run_case(&label, cfg, &sphere_and_straddling_block, &init, 30, &par));

                // x walls, y and z periodic, blocks across the y and z faces
                let size = [9, 8, 6];
                let mut cfg = LbmConfig::periodic(size, collision.tau);
                cfg.collision = collision.with_forcing(scheme);
                cfg.faces[0] = [Face::Wall, Face::Wall];
                cfg.body_force = force;
                let init = InitState::random(size, 401, 0.01, 0.04);
                let label = format!("mixed B {size:?} {name} {scheme:?} F={force:?}");
                worst = worst.max(run_case(&label, cfg, &corner_block, &init, 30, &par));
            }
        }
    }
    eprintln!("mixed with force: worst {worst:.2e}");
}

/// The comparison resolves the forcing term at F = 1e-4: the exact
/// reference agrees with the engine (< 1e-5), and each deliberately wrong
/// forcing variant of the reference that applies to the scene misses it by
/// more than that tolerance. (Guo and velocity shift themselves agree to
/// first order in F for a uniform force and cannot be told apart this way.)
#[test]
fn comparison_resolves_the_forcing_term() {
    use ForcingFault::*;
    let par = Par::threads(1).unwrap();
    let size = [8, 7, 5];
    for collision in [Collision::bgk(0.8), Collision::trt(0.6), Collision::trt(1.3)] {
        for scheme in [ForcingScheme::VelocityShift, ForcingScheme::Guo] {
            let trt = collision.model != Model::Bgk;
            let faults: Vec<ForcingFault> = match scheme {
                ForcingScheme::VelocityShift if trt => vec![ShiftByOmegaPlus, ShiftWithoutOmega, NoForce],
                ForcingScheme::VelocityShift => vec![ShiftWithoutOmega, NoForce],
                ForcingScheme::Guo if trt => vec![GuoWithoutSource, GuoUnsplitSource, NoForce],
                ForcingScheme::Guo => vec![GuoWithoutSource, NoForce],
            };
            let mut cfg = LbmConfig::periodic(size, collision.tau);
            cfg.collision = collision.with_forcing(scheme);
            cfg.faces[1] = [Face::Wall, Face::Wall];
            cfg.body_force = [1e-4, 0.0, -1e-4];
            let init = InitState::random(size, 500, 0.01, 0.04);
            let mut s = LbmSolver::new(cfg.clone()).unwrap();
            s.initialise(|x, y, z| init.get(x, y, z));
            let mut exact = Reference::new(&cfg, &no_obstacle, &init);
            let mut wrong: Vec<Reference> = faults
                .iter()
                .map(|&f| {
                    let mut r = Reference::new(&cfg, &no_obstacle, &init);
                    r.fault = Some(f);
                    r
                })
                .collect();
            for _ in 0..20 {
                s.step(&par);
                exact.step();
                wrong.iter_mut().for_each(Reference::step);
            }
            let label = format!("{:?} {scheme:?}", collision.model);
            let (dr, du) = max_difference(&label, &s, &exact);
            eprintln!("{label}: exact reference {:.2e}", dr.max(du));
            // tolerance: exact reference within 1e-5
            assert!(
                dr.max(du) < TOL,
                "{label}: exact reference differs by {:.3e} (tolerance {TOL:e})",
                dr.max(du)
            );
            for r in &wrong {
                let (dr, du) = max_difference(&label, &s, r);
                let fault = r.fault.unwrap();
                eprintln!("{label}: {fault:?} reference {:.2e}", dr.max(du));
                // tolerance: a wrong forcing must miss by more than 1e-5
                assert!(
                    dr.max(du) > TOL,
                    "{label}: {fault:?} only differs by {:.3e} (needs > {TOL:e})",
                    dr.max(du)
                );
            }
        }
    }
}

/// One and two threads give bitwise identical moments. The scenes have
/// more than 32 768 fluid cells and thousands of wall links, so both the
/// fluid sweep and the boundary passes are split over the threads.
#[test]
fn one_and_two_threads_agree_bitwise() {
    let size = [48, 30, 30];
    let sphere = |x: usize, y: usize, z: usize| {
        (x as f64 - 20.0).powi(2) + (y as f64 - 14.0).powi(2) + (z as f64 - 15.0).powi(2) <= 16.0
            || (x == 47 && y < 6 && z < 6)
    };
    let mut scenes = Vec::new();
    // x periodic, y walls with a lid, z periodic, obstacle, TRT + Guo force
    let mut cfg = LbmConfig::periodic(size, 0.7);
    cfg.collision = Collision::trt(0.7).with_forcing(ForcingScheme::Guo);
    cfg.faces[1] = [Face::Wall, Face::MovingWall([0.05, 0.0, 0.02])];
    cfg.body_force = [1e-4, 0.0, -5e-5];
    scenes.push(cfg);
    // closed box with a lid, BGK + velocity-shift force
    let mut cfg = LbmConfig::periodic(size, 0.6);
    cfg.faces = [
        [Face::Wall; 2],
        [Face::Wall, Face::MovingWall([0.08, 0.0, 0.0])],
        [Face::Wall; 2],
    ];
    cfg.body_force = [0.0, -1e-4, 0.0];
    scenes.push(cfg);
    // fully periodic, TRT, no force
    let mut cfg = LbmConfig::periodic(size, 0.55);
    cfg.collision = Collision::trt(0.55);
    scenes.push(cfg);

    let init = InitState::random(size, 600, 0.02, 0.05);
    let one = Par::threads(1).unwrap();
    // every stage shared, however small its work estimate
    let two = Par::threads(2).unwrap().sharing_from(0);
    for (k, cfg) in scenes.into_iter().enumerate() {
        let build = || {
            let mut s = LbmSolver::new(cfg.clone()).unwrap();
            s.add_obstacle(sphere);
            s.initialise(|x, y, z| init.get(x, y, z));
            s
        };
        let (mut a, mut b) = (build(), build());
        assert!(a.fluid_cells() > 2 * 16 * 1024, "scene {k} too small to be split");
        for t in 1..=7 {
            a.step(&one);
            b.step(&two);
            for z in 0..size[2] {
                for y in 0..size[1] {
                    for x in 0..size[0] {
                        if !a.is_fluid(x, y, z) {
                            continue;
                        }
                        let (ma, mb) = (a.moments(x, y, z), b.moments(x, y, z));
                        // tolerance: exact (bitwise) equality
                        assert!(
                            ma.rho.to_bits() == mb.rho.to_bits()
                                && (0..3).all(|c| ma.u[c].to_bits() == mb.u[c].to_bits()),
                            "scene {k} step {t} ({x},{y},{z}): 1 thread {ma:?} vs 2 threads {mb:?} (must be bitwise equal)"
                        );
                    }
                }
            }
        }
        assert_eq!(
            a.total_mass().to_bits(),
            b.total_mass().to_bits(),
            "scene {k}: total mass"
        );
    }
}
