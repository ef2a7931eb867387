//! Hydrostatic SPH tank (the set-up of `tests/sph_hydrostatic.rs`): water W × H × D = 0.24 × 0.4 × 0.12 m on a
//! cubic lattice of spacing d = H / resolution in an open tank (lattice walls 2 layers deep), gravity ramped over
//! 0.5 s, viscosity 1e-3 m²/s to damp the settling, run to 1.5 s. Over the last 0.25 s the pressure is averaged
//! per layer of thickness d and compared with ρ0 g (H − y) (the top two layers, where the kernel support is cut by
//! the surface, are left out); the mean compression ⟨max(ρ/ρ0 − 1, 0)⟩ of the summed densities is averaged too.
//!
//! Time steps: DFSPH `dt_max = 0.2 s/m · d` (4 ms at d = 2 cm) and CFL 0.4; the state-equation solvers
//! `dt_max = 0.4 d / c` with c = 20 m/s (Δρ/ρ0 ≈ gH/c² = 1 % at the floor). The time-step factor multiplies both
//! `dt_max` and the CFL number.

use super::{Case, Measured, Spec};
use crate::par::Par;
use crate::sph::{
    box_lattice, core, Boundary, CubicSpline, Dfsph, DfsphConfig, Muller, PressureSolver, SphConfig, SphSolver,
    StateEquation, Tait,
};

/// The error measure.
pub const METRIC: &str = "relative L2 error of the layer-averaged pressure against ρ0 g (H − y)";

/// For `accuracy.md`.
pub const DESCRIPTION: &str = "Water 0.24 × 0.4 × 0.12 m in an open tank (lattice walls 2 layers deep), cubic \
spline kernel, support 2d, d = 0.4 m / (H/d), gravity ramped over 0.5 s, viscosity 1e-3 m²/s, 1.5 s simulated; \
the last 0.25 s are averaged. Error: relative L2 of the layer-averaged pressure (layers of thickness d, the top \
two left out) against ρ0 g (H − y). `bulk_l2`: the same without the floor layer. `mean_compression`: time average of ⟨max(ρ/ρ0 − 1, 0)⟩ over the window; \
`max_layer_err`: the worst layer. DFSPH: tolerance 0.05 %, dt_max = 0.2 s/m · d; WCSPH: Tait γ = 7, c = 20 m/s; \
Müller: p = c²(ρ − ρ0), c = 20 m/s, negative pressure clamped; both dt_max = 0.4 d/c. The dt factor multiplies \
dt_max and the CFL number (0.4). The DFSPH pressure is that of both solves, −(κ + κ_V/dt) ρ²/ρ0. A known miss \
of the engine (ARCHITECTURE.md, SPH): settled DFSPH pressures run 10–21 % above ρ0 g (H − y) in layers 1–14 (carried by the \
particles next to the side walls, whose wall neighbours take Akinci's p_b = p_i and so carry no pressure \
difference; the particles 2d from every side wall are 1–7 % below the weight above them in the lower half) and \
about 2× in the floor layer (one-sided wall term). `DFSPH wall p`: the same with `DfsphConfig::wall_pressure` (lattice wall samples with pressure rows of their own, solved with the fluid's: Band et al. 2018 pressure boundaries).";

/// Solver variants.
pub const VARIANTS: [&str; 4] = ["DFSPH", "DFSPH wall p", "WCSPH", "Muller"];

const W: f32 = 0.24;
const H: f32 = 0.4;
const DEPTH: f32 = 0.12;
const G: f32 = 9.81;
const SOUND_SPEED: f32 = 20.0;

/// H/d = 10, 20 and dt factor 0.5 at 10 (quick); H/d up to 40 and dt factors 0.5, 0.25 at 20 otherwise.
pub fn ladder(quick: bool) -> Vec<Spec> {
    if quick {
        Spec::grid_with_dt(Case::Hydrostatic, &VARIANTS, &[10, 20], 10, &[0.5])
    } else {
        Spec::grid_with_dt(Case::Hydrostatic, &VARIANTS, &[10, 20, 40], 20, &[0.5, 0.25])
    }
}

/// Settle one tank and compare its pressure.
///
/// # Errors
/// An unknown variant, a resolution below 5 or a time-step factor outside (0, 1], an SPH configuration error or
/// an unstable step.
pub fn measure(spec: &Spec, par: &Par) -> anyhow::Result<Measured> {
    if spec.resolution < 5 {
        anyhow::bail!("hydrostatic: resolution must be at least 5 particle spacings");
    }
    let f = spec.dt_factor as f32;
    if !(f > 0.0 && f <= 1.0) {
        anyhow::bail!("hydrostatic: time-step factor {f} must lie in (0, 1]");
    }
    let d = H / spec.resolution as f32;
    let eos_dt = f * 0.4 * d / SOUND_SPEED;
    match spec.variant {
        "DFSPH" => settle(Dfsph::default(), d, f * 0.2 * d, f, par),
        "DFSPH wall p" => {
            let wall = Dfsph::new(DfsphConfig {
                wall_pressure: true,
                ..DfsphConfig::default()
            });
            settle(wall, d, f * 0.2 * d, f, par)
        }
        "WCSPH" => settle(
            StateEquation::new(Tait {
                sound_speed: SOUND_SPEED,
                gamma: 7,
            }),
            d,
            eos_dt,
            f,
            par,
        ),
        "Muller" => settle(
            StateEquation::new(Muller {
                k: SOUND_SPEED * SOUND_SPEED,
                clamp_negative: true,
            }),
            d,
            eos_dt,
            f,
            par,
        ),
        v => anyhow::bail!("hydrostatic: unknown variant `{v}`; known: {}", VARIANTS.join(", ")),
    }
}

fn settle<P: PressureSolver>(solver: P, d: f32, dt_max: f32, f: f32, par: &Par) -> anyhow::Result<Measured> {
    let mut walls = Boundary::new();
    walls.add_tank([0.0; 3], [W, H + 0.1, DEPTH], d, 2, true);
    let mut cfg = SphConfig::water(d, ([-0.1; 3], [W + 0.1, H + 0.3, DEPTH + 0.1]));
    cfg.viscosity = 1e-3;
    cfg.dt_max = dt_max;
    cfg.dt_min = cfg.dt_min.min(dt_max);
    cfg.cfl *= f;
    let mut sph = SphSolver::<CubicSpline, _>::new(cfg, solver, walls, par)?;
    sph.add_fluid(&box_lattice([0.0; 3], [W, H, DEPTH], d), |_| [0.0; 3])?;
    let layers = ((H / d).round() as usize).max(3);
    let (mut psum, mut cnt) = (vec![0.0f64; layers], vec![0u64; layers]);
    let (mut compression, mut samples) = (0.0f64, 0u64);
    let mut p = Vec::new();
    while sph.time() < 1.5 {
        let ramp = (sph.time() / 0.5).min(1.0) as f32;
        sph.set_gravity([0.0, -G * ramp, 0.0]);
        let rep = match sph.step(par) {
            Ok(r) => r,
            Err(e) => return Ok(Measured::stopped(e.to_string(), sph.steps(), sph.bytes())),
        };
        if sph.time() <= 1.25 {
            continue;
        }
        compression += rep.density_error;
        samples += 1;
        sph.pressures(&mut p);
        let ys = sph.particles().plane(core::Y);
        for (&y, &pi) in ys.iter().zip(&p) {
            let l = ((y / d).floor().max(0.0) as usize).min(layers - 1);
            psum[l] += pi as f64;
            cnt[l] += 1;
        }
    }
    let (mut num, mut den, mut worst) = (0.0f64, 0.0f64, 0.0f64);
    let (mut bulk_num, mut bulk_den) = (0.0f64, 0.0f64);
    for l in 0..layers - 2 {
        let want = 1000.0 * G as f64 * (H as f64 - (l as f64 + 0.5) * d as f64);
        let got = psum[l] / cnt[l].max(1) as f64;
        num += (got - want).powi(2);
        den += want * want;
        if l > 0 {
            bulk_num += (got - want).powi(2);
            bulk_den += want * want;
        }
        worst = worst.max((got / want - 1.0).abs());
    }
    Ok(Measured {
        error: (num / den).sqrt(),
        extra: vec![
            ("bulk_l2", (bulk_num / bulk_den).sqrt()),
            ("mean_compression", compression / samples.max(1) as f64),
            ("max_layer_err", worst),
        ],
        steps: sph.steps(),
        bytes: sph.bytes(),
        note: String::new(),
        profile: Vec::new(),
    })
}
