//! The liquid's mass balance with open boundaries: every step's exchange of
//! the inflow and outflow cells with their liquid neighbours is counted
//! (`LbmSolver::open_flux`), and `m(t) − m(0) = in − out` then holds to
//! float rounding, where before only the direction of the change could be
//! checked ("mass is conserved up to what leaves through outflows").
//!
//! Tolerance: 1e-5 of the mass the boundaries moved, plus 1e-6 of the
//! liquid's mass (f32 populations summed in f64 over a few thousand steps).

use detailflow::lbm::{Collision, Face, FreeSurfaceConfig, LbmConfig, LbmSolver, Phase};
use detailflow::par::Par;

/// A closed 32 × 48 slab (periodic in z, one cell deep) with a free-surface pool 12 cells deep.
fn pool() -> LbmSolver {
    let mut s = LbmSolver::new(LbmConfig {
        size: [32, 48, 1],
        faces: [[Face::Wall; 2], [Face::Wall; 2], [Face::Periodic; 2]],
        collision: Collision::bgk(0.55),
        body_force: [0.0, -1e-4, 0.0],
        force_field: false,
    })
    .unwrap();
    s.enable_free_surface(FreeSurfaceConfig::default(), |_, y, _| {
        if y < 12 {
            Phase::Liquid
        } else {
            Phase::Gas
        }
    });
    s
}

/// Run `steps` steps; return (initial mass, final mass, in, out) and check the balance.
fn balance(s: &mut LbmSolver, steps: usize, threads: usize) -> (f64, f64, f64, f64) {
    let par = Par::threads(threads).unwrap();
    let m0 = s.total_mass();
    for k in 0..steps {
        s.step(&par);
        if k % 100 == 99 {
            let (i, o) = s.open_flux();
            let err = s.total_mass() - m0 - (i - o);
            assert!(
                err.abs() <= 1e-5 * (i + o) + 1e-6 * m0,
                "step {}: mass {} from {m0}, in {i}, out {o}: off by {err}",
                k + 1,
                s.total_mass()
            );
        }
    }
    assert!(s.first_non_finite().is_none());
    let (i, o) = s.open_flux();
    (m0, s.total_mass(), i, o)
}

/// An inflow object at the bottom of a pool (4 cells wide, u = 0.02) fills the tank: the mass
/// grows by what the inflow cells gave less what they took back, which is within 15 % of the
/// nominal flux ρ u per face cell (measured 209.6 against 240 over 3000 steps; the balance itself
/// holds to 1.1e-4, about 5e-7 of what moved).
#[test]
fn a_free_surface_inflow_adds_what_it_gives() {
    let mut s = pool();
    let u_in = 0.02f32;
    s.add_inflow(|x, y, _| (14..18).contains(&x) && y < 2, [0.0, u_in, 0.0])
        .unwrap();
    let (m0, m1, i, o) = balance(&mut s, 3000, 1);
    let nominal = 4.0 * u_in as f64 * 3000.0;
    println!("inflow: mass {m0:.2} -> {m1:.2}, in {i:.3}, out {o:.3}, nominal {nominal:.1}");
    // some inflow cells take back more than they give (measured out 3.3): in − out is the net
    assert!(i > 0.0 && o < 0.05 * i, "an inflow gives: in {i}, out {o}");
    assert!(
        (i - o - nominal).abs() < 0.15 * nominal,
        "in − out = {} against the nominal {nominal}",
        i - o
    );
}

/// An outflow region in the corner of a pool drains it: the mass falls by what the outflow
/// cells took; with two threads the mass and the counts are those of one thread (to 1e-9
/// relative: the passes do the same sums, split differently).
#[test]
fn a_free_surface_outflow_takes_what_leaves() {
    let runs: Vec<(f64, f64, f64, f64)> = [1, 2]
        .into_iter()
        .map(|threads| {
            let mut s = pool();
            s.add_outflow(|x, y, _| x < 3 && y < 3);
            let r = balance(&mut s, 3000, threads);
            println!(
                "outflow, {threads} thread(s): mass {:.2} -> {:.2}, in {:.3}, out {:.3}",
                r.0, r.1, r.2, r.3
            );
            r
        })
        .collect();
    let (m0, m1, _, o) = runs[0];
    assert!(m0 - m1 > 1.0 && o > 1.0, "the drain took {}", m0 - m1);
    let same = |a: f64, b: f64| (a - b).abs() <= 1e-9 * a.abs().max(1.0);
    let (a, b) = (runs[0], runs[1]);
    assert!(
        same(a.1, b.1) && same(a.2, b.2) && same(a.3, b.3),
        "1 thread {a:?}, 2 threads {b:?}"
    );
}

/// A channel of liquid (no free surface) between an inflow face and an outflow face, in 3D:
/// the balance holds while the flow develops, and the two fluxes come to match.
#[test]
fn a_channel_between_inflow_and_outflow_faces_balances() {
    let mut s = LbmSolver::new(LbmConfig {
        size: [48, 12, 8],
        faces: [
            [Face::Inflow([0.03, 0.0, 0.0]), Face::Outflow],
            [Face::Wall; 2],
            [Face::Wall; 2],
        ],
        collision: Collision::bgk(0.8),
        body_force: [0.0; 3],
        force_field: false,
    })
    .unwrap();
    s.initialise(|_, _, _| (1.0, [0.0; 3]));
    let (m0, m1, i, o) = balance(&mut s, 3000, 2);
    println!("channel: mass {m0:.3} -> {m1:.3}, in {i:.3}, out {o:.3}");
    assert!(i > 100.0 && o > 100.0, "both faces move mass: in {i}, out {o}");
    assert!(
        (i - o).abs() < 0.05 * i,
        "in steady flow what enters leaves: in {i}, out {o}"
    );
}

/// A tap: an inflow object in the air (4 × 2 × 4 cells at y = 36..38, u = −0.03 downwards) above an
/// empty closed 24 × 40 × 24 tank. Its mouth starts wet and the inflow pours: after 2000 steps the
/// liquid has reached the floor, and the mass grew by what the inflow gave, within 25 % of the
/// nominal flux ρ |u| per mouth cell (4 × 4 cells across the jet), with the balance closed.
#[test]
fn an_inflow_into_gas_pours() {
    let mut s = LbmSolver::new(LbmConfig {
        size: [24, 40, 24],
        faces: [[Face::Wall; 2], [Face::Wall; 2], [Face::Wall; 2]],
        collision: Collision::bgk(0.55),
        body_force: [0.0, -1e-4, 0.0],
        force_field: false,
    })
    .unwrap();
    let u = 0.03f32;
    s.add_inflow(
        |x, y, z| (10..14).contains(&x) && (36..38).contains(&y) && (10..14).contains(&z),
        [0.0, -u, 0.0],
    )
    .unwrap();
    s.enable_free_surface(FreeSurfaceConfig::default(), |_, _, _| Phase::Gas);
    let m_start = s.total_mass();
    // the 104 gas cells around the 4 × 2 × 4 object (D3Q19 neighbours, no corners), plus what
    // is in flight from the inflow cells
    assert!((m_start - 104.0).abs() < 0.1, "only the mouth starts wet: {m_start}");
    let (m0, m1, i, o) = balance(&mut s, 2000, 2);
    let nominal = 16.0 * u as f64 * 2000.0;
    println!("tap: mass {m0:.2} -> {m1:.2}, in {i:.2}, out {o:.2}, nominal {nominal:.1}");
    assert!(
        (i - o - nominal).abs() < 0.25 * nominal,
        "in − out = {} against {nominal}",
        i - o
    );
    let floor: f32 = (0..24)
        .flat_map(|x| (0..24).map(move |z| (x, z)))
        .map(|(x, z)| s.fill(x, 0, z))
        .sum();
    assert!(floor > 4.0, "liquid on the floor: {floor}");
}
