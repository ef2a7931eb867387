//! Free-surface LBM validation: dam break against Martin & Moyce 1952,
//! standing gravity wave against linear theory, still water, mass, and the
//! free-surface paths against the fluid-only path.

use detailflow::lbm::{Collision, Face, FreeSurfaceConfig, LbmConfig, LbmSolver, Phase};
use detailflow::par::Par;

/// Slab of one periodic cell in z: 2D flows on the 3D lattice.
fn slab(nx: usize, ny: usize, x_faces: [Face; 2], collision: Collision, g: f32) -> LbmSolver {
    let cfg = LbmConfig {
        size: [nx, ny, 1],
        faces: [x_faces, [Face::Wall; 2], [Face::Periodic; 2]],
        collision,
        body_force: [0.0, -g, 0.0],
        force_field: false,
    };
    LbmSolver::new(cfg).unwrap()
}

/// Liquid volume of a column (sum of fill fractions).
fn column(s: &LbmSolver, x: usize, ny: usize) -> f32 {
    (0..ny).map(|y| s.fill(x, y, 0)).sum()
}

/// Martin & Moyce 1952, column of width a and height 2a: (T, Z) points.
fn martin_moyce(a_inch: &str) -> Vec<(f32, f32)> {
    let text = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/data/martin_moyce_1952.csv")).unwrap();
    text.lines()
        .filter(|l| !l.starts_with('#') && !l.starts_with("a_inch"))
        .filter_map(|l| {
            let f: Vec<&str> = l.split(',').collect();
            (f[0] == a_inch).then(|| (f[1].parse().unwrap(), f[2].parse().unwrap()))
        })
        .collect()
}

/// Dam break: column a × 2a released in a tank 6a × 3a (walls all round),
/// a = 20 cells, g chosen so that √(2g·2a) = 0.1 (lattice), BGK τ = 0.51 with
/// Smagorinsky LES. The surge front (where the column thickness, linear between
/// column centres, falls to half a cell: `metrics::column_front`) is compared
/// with Martin & Moyce's a = 2.25 in series for T = t·√(2g/a) in [0.5, 3.0]:
/// within ±10 % (measured: +7.1 % and +7.0 % at T = 0.83 and 1.22, +3.1 % and
/// +0.5 % at T = 2.0 and 2.55; at the far edge of the last column holding half
/// a cell, the earlier definition: +6.8, +8.5, +2.5, +0.2 %; the early lead is
/// the usual one of an instantaneous release without wall friction). The liquid mass changes by less than 0.1 %.
#[test]
fn dam_break_front_follows_martin_and_moyce() {
    let a = 20usize;
    let (nx, ny) = (6 * a, 3 * a);
    let g = 0.0025 / a as f32;
    let mut s = slab(nx, ny, [Face::Wall; 2], Collision::bgk(0.51).with_les(0.1), g);
    s.enable_free_surface(FreeSurfaceConfig::default(), |x, y, _| {
        if x < a && y < 2 * a {
            Phase::Liquid
        } else {
            Phase::Gas
        }
    });
    let par = Par::threads(2).unwrap();
    let m0 = s.total_mass();
    let t_scale = (a as f32 / (2.0 * g)).sqrt();
    let mut record = Vec::new();
    let mut worst_mass = 0.0f64;
    for t in 1..=(3.05 * t_scale) as usize {
        s.step(&par);
        let front = detailflow::metrics::column_front(nx, 0.0, 1.0, 0.5, |x| column(&s, x, ny) as f64) as f32;
        record.push((t as f32 / t_scale, front / a as f32));
        if t % 50 == 0 {
            assert!(s.first_non_finite().is_none(), "non-finite state at step {t}");
            worst_mass = worst_mass.max(((s.total_mass() - m0) / m0).abs());
        }
    }
    let z_at = |tt: f32| record.iter().find(|r| r.0 >= tt).unwrap().1;
    for (tt, zz) in martin_moyce("2.25").into_iter().filter(|p| (0.5..=3.0).contains(&p.0)) {
        let z = z_at(tt);
        let err = (z - zz) / zz;
        eprintln!(
            "T = {tt:.3}: Z = {z:.3}, Martin & Moyce {zz:.3} ({:+.1} %)",
            100.0 * err
        );
        assert!(err.abs() <= 0.10, "front at T = {tt}: Z = {z} vs {zz} (±10 % band)");
    }
    eprintln!("largest mass change {worst_mass:.2e}");
    assert!(worst_mass < 1e-3, "liquid mass changed by {worst_mass} (bound 0.1 %)");
}

/// Standing gravity wave in a periodic channel: wavelength 128, depth 64,
/// amplitude 2 cells, g = 1e-4. The period from the zero crossings of the
/// surface difference between x = 0 and x = λ/2 over about 3.5 periods is
/// within 3 % of 2π/ω with ω² = g k tanh(k h) (measured +0.37 %).
#[test]
fn standing_wave_period_matches_linear_theory() {
    let (l, h) = (128usize, 64usize);
    let ny = h + 16;
    let g = 1e-4f32;
    let amp = 2.0f32;
    let k = 2.0 * std::f32::consts::PI / l as f32;
    let mut s = slab(l, ny, [Face::Periodic; 2], Collision::bgk(0.51).with_les(0.1), g);
    let eta = |x: usize| h as f32 + amp * (k * (x as f32 + 0.5)).cos();
    s.enable_free_surface(FreeSurfaceConfig::default(), |x, y, _| {
        if (y as f32 + 0.5) < eta(x) {
            Phase::Liquid
        } else {
            Phase::Gas
        }
    });
    let par = Par::threads(2).unwrap();
    let period = 2.0 * std::f32::consts::PI / (g * k * (k * h as f32).tanh()).sqrt();
    let diff = |s: &LbmSolver| column(s, 0, ny) - column(s, l / 2, ny);
    let mut prev = diff(&s);
    let mut crossings = Vec::new();
    for t in 1..=(3.8 * period) as usize {
        s.step(&par);
        let d = diff(&s);
        if (d > 0.0) != (prev > 0.0) {
            crossings.push(t as f32 - 1.0 + prev / (prev - d));
        }
        prev = d;
    }
    assert!(
        crossings.len() >= 6,
        "only {} zero crossings: the wave did not oscillate",
        crossings.len()
    );
    let n = crossings.len();
    let measured = 2.0 * (crossings[n - 1] - crossings[0]) / (n - 1) as f32;
    let err = (measured - period) / period;
    eprintln!("period {measured:.1} steps vs {period:.1} ({:+.2} %)", 100.0 * err);
    assert!(
        err.abs() < 0.03,
        "period {measured} vs linear theory {period} (3 % band)"
    );
}

/// Still water in a tank stays still and flat: after 6000 steps the largest
/// lattice speed is below 1e-4 and every column holds the same liquid volume
/// to 0.01 cell. Started at the hydrostatic density with ρ = 1 at the surface
/// cells; τ = 0.55 with LES.
#[test]
fn still_water_stays_still_and_flat() {
    let (nx, ny, h) = (40usize, 40usize, 20usize);
    let g = 1.25e-4f32;
    let mut s = slab(nx, ny, [Face::Wall; 2], Collision::bgk(0.55).with_les(0.1), g);
    s.enable_free_surface(FreeSurfaceConfig::default(), |_, y, _| {
        if y < h {
            Phase::Liquid
        } else {
            Phase::Gas
        }
    });
    s.initialise(|_, y, _| (1.0 + 3.0 * g * (h as f32 - 1.0 - y as f32), [0.0; 3]));
    let par = Par::threads(1).unwrap();
    for _ in 0..6000 {
        s.step(&par);
    }
    let vmax = s.max_speed();
    let levels: Vec<f32> = (0..nx).map(|x| column(&s, x, ny)).collect();
    let (lo, hi) = levels
        .iter()
        .fold((f32::MAX, f32::MIN), |(a, b), &v| (a.min(v), b.max(v)));
    eprintln!("max speed {vmax:.2e}, column volumes {lo:.4} .. {hi:.4}");
    assert!(vmax < 1e-4, "still water moves at {vmax} (bound 1e-4)");
    assert!(
        hi - lo < 0.01,
        "surface not flat: column volumes {lo} .. {hi} (bound 0.01)"
    );
}

/// The normal-based reconstruction kept off by default: in the same still
/// tank at τ = 0.51 it drives the surface into motion. This records why the
/// default is what it is; if the option ever stops doing so, revisit it.
#[test]
fn normal_based_reconstruction_destabilises_still_water() {
    let (nx, ny, h) = (40usize, 40usize, 20usize);
    let g = 1.25e-4f32;
    let run = |normal_reconstruction: bool| {
        let mut s = slab(nx, ny, [Face::Wall; 2], Collision::bgk(0.51).with_les(0.1), g);
        let cfg = FreeSurfaceConfig {
            normal_reconstruction,
            ..FreeSurfaceConfig::default()
        };
        s.enable_free_surface(cfg, |_, y, _| if y < h { Phase::Liquid } else { Phase::Gas });
        s.initialise(|_, y, _| (1.0 + 3.0 * g * (h as f32 - 1.0 - y as f32), [0.0; 3]));
        let par = Par::threads(1).unwrap();
        for _ in 0..4000 {
            s.step(&par);
        }
        s.max_speed()
    };
    let (off, on) = (run(false), run(true));
    eprintln!("max speed after 4000 steps: gas-only reconstruction {off:.2e}, with normal-based {on:.2e}");
    assert!(off < 1e-3 && on > 10.0 * off, "gas-only {off}, normal-based {on}");
}

/// With no interface anywhere (a closed box full of liquid), the free-surface
/// solver is the fluid-only solver: same state after 50 steps to float rounding.
#[test]
fn free_surface_paths_agree_with_fluid_only_without_an_interface() {
    let cfg = LbmConfig {
        size: [12, 10, 8],
        faces: [[Face::Wall; 2]; 3],
        collision: Collision::trt(0.6).with_les(0.1),
        body_force: [0.0, -1e-4, 0.0],
        force_field: false,
    };
    let stir = |x: usize, y: usize, z: usize| {
        (
            1.0,
            [0.02 * ((y + z) as f32 * 0.5).sin(), 0.01 * (x as f32 * 0.7).cos(), 0.0],
        )
    };
    let mut plain = LbmSolver::new(cfg.clone()).unwrap();
    plain.initialise(stir);
    let mut fs = LbmSolver::new(cfg).unwrap();
    fs.enable_free_surface(FreeSurfaceConfig::default(), |_, _, _| Phase::Liquid);
    fs.initialise(stir);
    assert_eq!(fs.free_surface().unwrap().interface_cells(), 0);
    let par = Par::threads(2).unwrap();
    for _ in 0..50 {
        plain.step(&par);
        fs.step(&par);
    }
    for z in 0..8 {
        for y in 0..10 {
            for x in 0..12 {
                let (a, b) = (plain.moments(x, y, z), fs.moments(x, y, z));
                assert!(
                    (a.rho - b.rho).abs() < 1e-7 && (0..3).all(|k| (a.u[k] - b.u[k]).abs() < 1e-7),
                    "({x},{y},{z})"
                );
            }
        }
    }
}

/// An inflow object at the bottom of a pool fills the tank: the liquid mass
/// grows steadily (by at least half the inflow's nominal volume flux, ρ u per
/// face cell, over 3000 steps), the run stays finite, and an outflow region
/// drains it again.
#[test]
fn an_inflow_object_fills_the_tank_and_an_outflow_drains_it() {
    let (nx, ny) = (32usize, 48usize);
    let mut s = slab(nx, ny, [Face::Wall; 2], Collision::bgk(0.55), 1e-4);
    s.enable_free_surface(FreeSurfaceConfig::default(), |_, y, _| {
        if y < 12 {
            Phase::Liquid
        } else {
            Phase::Gas
        }
    });
    let u_in = 0.02f32;
    s.add_inflow(|x, y, _| (14..18).contains(&x) && y < 2, [0.0, u_in, 0.0])
        .unwrap();
    let par = Par::threads(1).unwrap();
    let m0 = s.total_mass();
    for _ in 0..3000 {
        s.step(&par);
    }
    assert!(s.first_non_finite().is_none());
    let m1 = s.total_mass();
    let nominal = 4.0 * u_in as f64 * 3000.0; // 4 cells wide, ρ ≈ 1
    eprintln!("mass {m0:.1} -> {m1:.1} (nominal inflow {nominal:.1})");
    assert!(
        m1 - m0 > 0.5 * nominal,
        "the inflow added {} (nominal {nominal})",
        m1 - m0
    );
    // a drain at the bottom corner takes liquid out
    let mut t = slab(nx, ny, [Face::Wall; 2], Collision::bgk(0.55), 1e-4);
    t.enable_free_surface(FreeSurfaceConfig::default(), |_, y, _| {
        if y < 12 {
            Phase::Liquid
        } else {
            Phase::Gas
        }
    });
    t.add_outflow(|x, y, _| x < 3 && y < 3);
    let m0 = t.total_mass();
    for _ in 0..3000 {
        t.step(&par);
    }
    assert!(t.first_non_finite().is_none());
    let m1 = t.total_mass();
    eprintln!("drained: mass {m0:.1} -> {m1:.1}");
    assert!(m1 < m0 - 1.0, "the outflow region took out {} only", m0 - m1);
}
