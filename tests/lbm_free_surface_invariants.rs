//! Invariants of the free-surface step (`src/lbm/free_surface/`, Körner et
//! al. 2005, Thürey 2005) that hold at every step, observed through the cell
//! flags alone: the interface layer is closed (no gas cell is a D3Q19
//! neighbour of a fluid cell after the conversions and their fix-up), and
//! cells do not flicker between interface and fluid or gas from one step to
//! the next more than a stated share of the conversions.
//!
//! Conversions are read from the flags of the interior cells before and after
//! each step: interface → fluid (filled), interface → gas (emptied), gas →
//! interface (joined the surface next to a filled cell), fluid → interface
//! (exposed next to an emptied cell). A change of any other kind fails.
//!
//! | scene | steps | fills | empties | gas → interface | fluid → interface |
//! |---|---|---|---|---|---|
//! | dam break, 40 × 24 × 8 walled, column 10 × 18, g = 2e-4, τ = 0.5001 + LES | 2000 | 17 527 | 14 959 | 15 329 | 17 744 |
//! | the same, periodic in z | 2000 | 19 264 | 14 288 | 14 568 | 19 400 |
//! | drop of radius 4 falling 12 cells into a pool, 24 × 32 × 24, g = 2e-4, τ = 0.51 + LES | 1200 | 5 347 | 5 474 | 5 910 | 4 988 |
//! | pool sloshing gently, 32 × 20 × 8, g = 2e-4, τ = 0.51 + LES, u = 0.02 sin kx | 1000 | 1 276 | 1 100 | 1 292 | 1 176 |
//!
//! (measured with `cargo test --release --test lbm_free_surface_invariants -- --nocapture`.)

use detailflow::lbm::lattice::{cell, Lattice};
use detailflow::lbm::{Collision, Face, FreeSurfaceConfig, LbmConfig, LbmSolver, Phase};
use detailflow::par::Par;

/// Kind of every interior cell, x fastest.
fn kinds(lat: &Lattice) -> Vec<u8> {
    let d = lat.dims;
    let mut k = Vec::with_capacity(d.cells());
    for z in 0..d.nz {
        for y in 0..d.ny {
            for x in 0..d.nx {
                k.push(lat.kind(d.interior(x, y, z)));
            }
        }
    }
    k
}

/// Interior fluid cells with a gas cell among their 18 D3Q19 neighbours (a
/// periodic halo cell is read through the interior cell it is the image of).
fn fluid_touching_gas(lat: &Lattice) -> Vec<[usize; 3]> {
    let d = lat.dims;
    let mut bad = Vec::new();
    for z in 0..d.nz {
        for y in 0..d.ny {
            for x in 0..d.nx {
                let idx = d.interior(x, y, z);
                if lat.kind(idx) != cell::FLUID {
                    continue;
                }
                let touches = (1..19).any(|i| {
                    let mut n = lat.neighbour(idx, i);
                    if lat.kind(n) == cell::GHOST {
                        n = d.periodic_image(d.coords(n));
                    }
                    lat.kind(n) == cell::GAS
                });
                if touches {
                    bad.push([x, y, z]);
                }
            }
        }
    }
    bad
}

/// What a run did, counted from the flags of every step.
#[derive(Debug, Default)]
struct Tally {
    /// interface → fluid
    fills: usize,
    /// interface → gas
    empties: usize,
    /// gas → interface
    joined: usize,
    /// fluid → interface
    exposed: usize,
    /// fluid → interface within `window` steps after the same cell filled
    fill_flips: usize,
    /// gas → interface within `window` steps after the same cell emptied
    empty_flips: usize,
    /// interface → gas within `window` steps after the cell joined (reported, not bounded)
    joined_flips: usize,
    /// interface → fluid within `window` steps after the cell was exposed (reported, not bounded)
    exposed_flips: usize,
    /// fluid cells touching gas, summed over the steps, and the first such step
    open: usize,
    first_open: Option<(usize, [usize; 3])>,
}

impl Tally {
    /// Share of fills and empties undone within the window.
    fn flip_share(&self) -> f64 {
        (self.fill_flips + self.empty_flips) as f64 / (self.fills + self.empties).max(1) as f64
    }
}

/// Run `steps` steps; after each step's surface passes (conversions and
/// fix-up, before the sweep) look for fluid cells touching gas, and after
/// the whole step count the conversions and the flips within `window` steps.
fn run(mut s: LbmSolver, steps: usize, window: usize) -> Tally {
    let par = Par::threads(2).unwrap();
    let mut t = Tally::default();
    let n = s.dims().cells();
    let never = usize::MAX;
    let (mut filled_at, mut emptied_at, mut joined_at, mut exposed_at) =
        (vec![never; n], vec![never; n], vec![never; n], vec![never; n]);
    let bad = fluid_touching_gas(s.lattice());
    assert!(bad.is_empty(), "the initial surface is open at {:?}", bad[0]);
    let mut before = kinds(s.lattice());
    for step in 0..steps {
        s.move_surface(&par);
        let bad = fluid_touching_gas(s.lattice());
        if let Some(&c) = bad.first() {
            t.first_open.get_or_insert((step, c));
            t.open += bad.len();
        }
        s.stream_collide(&par);
        s.complete_boundaries(&par);
        let now = kinds(s.lattice());
        let recent = |at: usize| at != never && step - at <= window;
        for c in 0..n {
            match (before[c], now[c]) {
                (a, b) if a == b => {}
                (cell::INTERFACE, cell::FLUID) => {
                    t.fills += 1;
                    filled_at[c] = step;
                    t.exposed_flips += usize::from(recent(exposed_at[c]));
                }
                (cell::INTERFACE, cell::GAS) => {
                    t.empties += 1;
                    emptied_at[c] = step;
                    t.joined_flips += usize::from(recent(joined_at[c]));
                }
                (cell::GAS, cell::INTERFACE) => {
                    t.joined += 1;
                    joined_at[c] = step;
                    t.empty_flips += usize::from(recent(emptied_at[c]));
                }
                (cell::FLUID, cell::INTERFACE) => {
                    t.exposed += 1;
                    exposed_at[c] = step;
                    t.fill_flips += usize::from(recent(filled_at[c]));
                }
                (a, b) => panic!("step {step}: cell {c} changed from kind {a} to {b} in one step"),
            }
        }
        before = now;
        if step % 100 == 99 {
            assert!(s.first_non_finite().is_none(), "non-finite state at step {step}");
        }
    }
    t
}

fn surface_config(kappa: f32) -> FreeSurfaceConfig {
    FreeSurfaceConfig {
        kappa,
        ..FreeSurfaceConfig::default()
    }
}

/// A 10 × 18 column collapsing in a 40 × 24 tank 8 cells deep, nearly
/// inviscid: the surge runs up the far wall and breaks. Walled all round, or
/// periodic in z (then the flow stays uniform in z, and the closure is also
/// checked across a periodic face).
fn dam_break(kappa: f32, periodic_z: bool) -> LbmSolver {
    let z = if periodic_z { Face::Periodic } else { Face::Wall };
    let mut s = LbmSolver::new(LbmConfig {
        size: [40, 24, 8],
        faces: [[Face::Wall; 2], [Face::Wall; 2], [z; 2]],
        collision: Collision::bgk(0.5001),
        body_force: [0.0, -2e-4, 0.0],
        force_field: false,
    })
    .unwrap();
    s.enable_free_surface(surface_config(kappa), |x, y, _| {
        if x < 10 && y < 18 {
            Phase::Liquid
        } else {
            Phase::Gas
        }
    });
    s
}

fn walled(size: [usize; 3], tau: f32) -> LbmSolver {
    LbmSolver::new(LbmConfig {
        size,
        faces: [[Face::Wall; 2]; 3],
        collision: Collision::bgk(tau),
        body_force: [0.0, -2e-4, 0.0],
        force_field: false,
    })
    .unwrap()
}

/// A drop of radius 4 at height 22.5 over a pool 6 cells deep in a
/// 24 × 32 × 24 box: it hits the pool at about step 350 (≈ 0.07 cells/step)
/// and splashes, so liquid leaves the surface (emptying, exposing) as well
/// as joining it.
fn drop_into_pool(kappa: f32) -> LbmSolver {
    let mut s = walled([24, 32, 24], 0.51);
    s.enable_free_surface(surface_config(kappa), |x, y, z| {
        let r2 = (x as f32 - 11.5).powi(2) + (y as f32 - 22.5).powi(2) + (z as f32 - 11.5).powi(2);
        if y < 6 || r2 < 16.0 {
            Phase::Liquid
        } else {
            Phase::Gas
        }
    });
    s
}

/// A pool 8 cells deep in a 32 × 20 × 8 box, started with u = 0.02 sin(kx)
/// (one wavelength over the box): the surface rises and falls by about a cell.
fn gentle_slosh(kappa: f32) -> LbmSolver {
    let nx = 32;
    let mut s = walled([nx, 20, 8], 0.51);
    s.enable_free_surface(
        surface_config(kappa),
        |_, y, _| {
            if y < 8 {
                Phase::Liquid
            } else {
                Phase::Gas
            }
        },
    );
    let k = std::f32::consts::TAU / nx as f32;
    s.initialise(|x, _, _| (1.0, [0.02 * (k * (x as f32 + 0.5)).sin(), 0.0, 0.0]));
    s
}

fn report(name: &str, t: &Tally) {
    eprintln!(
        "{name}: fills {} empties {} joined {} exposed {}; undone within the window: fills {} empties {} \
         (share {:.3}); joined then emptied {}, exposed then filled {}; fluid cells touching gas {}",
        t.fills,
        t.empties,
        t.joined,
        t.exposed,
        t.fill_flips,
        t.empty_flips,
        t.flip_share(),
        t.joined_flips,
        t.exposed_flips,
        t.open
    );
}

/// After every step's conversions and fix-up no gas cell is a D3Q19
/// neighbour of a fluid cell (pass 4: gas neighbours of filled cells join
/// the surface, fluid neighbours of emptied cells become full interface
/// cells, an emptying cell next to a filled one stays). Checked at each of
/// 2000 steps of a dam break (walled, and periodic in z so that neighbours
/// across a periodic face are checked through their image) and 1200 of a
/// drop splashing into a pool, in which cells convert in both directions
/// (table in the module doc; measured: no open cell in any step of any of
/// them). Breaks if either half of the fix-up is left out or misses a
/// direction or a periodic image, or if a cell empties next to one filled in
/// the same step; also if the initial surface is not closed.
#[test]
fn no_gas_cell_touches_a_fluid_cell_after_any_step() {
    for (name, scene, steps) in [
        ("dam break", dam_break(1e-2, false), 2000),
        ("dam break, periodic in z", dam_break(1e-2, true), 2000),
        ("drop into a pool", drop_into_pool(1e-2), 1200),
    ] {
        let t = run(scene, steps, 2);
        report(name, &t);
        // the scene did exercise every kind of conversion
        assert!(
            t.fills > 1000 && t.empties > 1000 && t.joined > 1000 && t.exposed > 1000,
            "{name}: too few conversions to test the closure: {t:?}"
        );
        assert_eq!(
            t.open, 0,
            "{name}: fluid cells touching gas (first at step and cell {:?})",
            t.first_open
        );
    }
}

/// No flicker: of the fills and empties, the share undone within two steps
/// (a filled cell exposed again, an emptied cell joining the surface again,
/// in the next step or the one after) stays below a bound per scene.
///
/// Measured (window 2 steps; share = undone / (fills + empties); the test
/// runs the default κ = 0.01 and, as a check that the measure sees a
/// missing hysteresis, κ = 0 on the slosh and the dam break):
///
/// | scene | κ = 0.1 | κ = 0.05 | κ = 0.02 | κ = 0.01 (default) | κ = 3e-3 | κ = 1e-3 | κ = 0 | bound |
/// |---|---|---|---|---|---|---|---|---|
/// | gentle slosh | 0.000 | 0.006 | 0.007 | 0.101 | 0.220 | 0.385 | 0.750 | 0.18 |
/// | dam break (walled) | 0.025 | 0.077 | 0.233 | 0.329 | 0.569 | 0.688 | 0.756 | 0.45 |
/// | drop into a pool | 0.003 | 0.049 | 0.104 | 0.220 | 0.204 | 0.274 | 0.427 | 0.32 |
///
/// (κ ≥ 0.02 measured 2026-12-14 by a local edit; conversions at 0.1 / 0.05 / 0.02 / 0.01: slosh
/// 1 268 / 1 408 / 1 780 / 2 376, dam break 11 782 / 17 043 / 26 694 / 32 486, drop 7 000 /
/// 7 472 / 8 172 / 10 821. The wider bands are not the default because they hold less water in
/// attraction targets: ARCHITECTURE.md, "Flicker".)
///
/// (window 1, i.e. undone in the very next step: slosh 0.066, dam break
/// 0.202, drop 0.155 at the default κ; 0.514, 0.528, 0.334 at κ = 0.)
///
/// The shares are not small. In the nearly inviscid dam break a fifth of the
/// fills are undone in the very next step, nearly all because an interface
/// neighbour that still has a fluid neighbour falls below −κρ right after
/// the fill and empties, exposing the filled cell again; even the slosh,
/// whose surface moves by about a cell, undoes a tenth within two steps.
/// What the bounds check is the hysteresis: the κ band between the fill
/// (m > (1+κ)ρ) and empty (m < −κρ) thresholds and the excess a filled cell
/// passes on. Without it (κ = 0) three in four conversions of the slosh and
/// the dam break are undone within two steps and the conversions double
/// (slosh: 12 416 against 2 376) or triple (dam break: 94 798 against
/// 32 486); the slosh fails its bound already at κ = 3e-3, the dam break
/// too. So a threshold that ignores κ, a fix-up that leaves the neighbours
/// of a filled cell short of its excess, or a fill test that lets cells fill
/// at m ≈ ρ fails this test. (The drop separates κ = 0 only: its flips come
/// mostly from the splash, where they are real.)
#[test]
fn cells_do_not_flicker_between_interface_and_fluid_or_gas() {
    let window = 2;
    let cases: [(&str, LbmSolver, usize, f64); 3] = [
        ("gentle slosh", gentle_slosh(1e-2), 1000, 0.18),
        ("dam break", dam_break(1e-2, false), 2000, 0.45),
        ("drop into a pool", drop_into_pool(1e-2), 1200, 0.32),
    ];
    for (name, scene, steps, bound) in cases {
        let t = run(scene, steps, window);
        report(name, &t);
        assert!(t.fills + t.empties > 1000, "{name}: too few conversions: {t:?}");
        assert!(
            t.flip_share() < bound,
            "{name}: {:.3} of the conversions undone within {window} steps (bound {bound}): {t:?}",
            t.flip_share()
        );
    }
    // the measure sees a missing hysteresis: at κ = 0 the same scenes flicker beyond their bounds
    for (name, scene, steps, bound) in [
        ("gentle slosh at κ = 0", gentle_slosh(0.0), 1000, 0.18),
        ("dam break at κ = 0", dam_break(0.0, false), 2000, 0.45),
    ] {
        let t = run(scene, steps, window);
        report(name, &t);
        assert!(
            t.flip_share() > bound,
            "{name}: should flicker beyond the bound {bound}: {:.3}",
            t.flip_share()
        );
    }
}

/// The check itself sees an open surface: on a hand-made lattice a fluid
/// cell ringed by interface cells passes, and fails once any one of its 18
/// neighbours (a diagonal one included) is gas, or when the gas is the
/// periodic image of a halo cell next to it.
#[test]
fn the_closure_check_finds_a_fluid_cell_next_to_gas() {
    use detailflow::lbm::Dims;
    let d = Dims::new(6, 6, 6);
    let mut lat = Lattice::new(d, false);
    for idx in 0..d.padded_cells() {
        lat.flags[idx] = if d.is_interior(d.coords(idx)) {
            cell::GAS
        } else {
            cell::SOLID
        };
    }
    let centre = d.interior(2, 2, 2);
    lat.flags[centre] = cell::FLUID;
    for i in 1..19 {
        let n = lat.neighbour(centre, i);
        lat.flags[n] = cell::INTERFACE;
    }
    assert!(fluid_touching_gas(&lat).is_empty());
    for i in 1..19 {
        let n = lat.neighbour(centre, i);
        lat.flags[n] = cell::GAS;
        assert_eq!(fluid_touching_gas(&lat), vec![[2, 2, 2]], "direction {i}");
        lat.flags[n] = cell::INTERFACE;
    }
    // a fluid cell at x = 0 whose −x neighbour is a ghost of the gas cell at x = 5
    let edge = d.interior(0, 4, 4);
    lat.flags[edge] = cell::FLUID;
    for i in 1..19 {
        let n = lat.neighbour(edge, i);
        lat.flags[n] = if d.is_interior(d.coords(n)) {
            cell::INTERFACE
        } else {
            cell::GHOST
        };
    }
    // (the images of its halo neighbours: x = 5, y and z within one of 4)
    for (y, z) in (3..6).flat_map(|y| (3..6).map(move |z| (y, z))) {
        lat.flags[d.interior(5, y, z)] = cell::INTERFACE;
    }
    assert!(fluid_touching_gas(&lat).is_empty());
    lat.flags[d.interior(5, 4, 4)] = cell::GAS;
    assert_eq!(fluid_touching_gas(&lat), vec![[0, 4, 4]]);
}
