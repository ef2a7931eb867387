//! Dam break: a column of width a and height 2a collapsing along a dry floor, surge front Z = x/a against
//! Martin & Moyce 1952 (the a = 2.25 in series of `data/martin_moyce_1952.csv`) at every tabulated
//! T = t √(2g/a) in [0.5, 3.0], the simulated front interpolated linearly between steps.
//!
//! * LBM (the set-up of `tests/lbm_free_surface.rs`): 2D slab 6a × 3a × 1 cells, walls all round, g = 0.0025/a
//!   (lattice, so √(2g·2a) = 0.1), τ = 0.51 with Smagorinsky C_s = 0.1; front: where the liquid column
//!   thickness, linear between column centres, falls to half a cell (`metrics::column_front`).
//! * SPH (the set-up of `tests/sph_dam_break.rs`): a = 0.1 m, quasi-2D slab four particles deep between
//!   frictionless walls, tank 5a × 2.5a, DFSPH (tolerance 0.05 %), cubic spline; front: where the thickness of
//!   columns d wide falls to d/2 (`sph::surge_front`, the LBM criterion with the spacing for the cell). `dt_max = 0.32 s/m · d` (2 ms at d = a/16) and CFL 0.4, both times the dt factor.

use super::{Case, Measured, Spec};
use crate::lbm::{Collision, Face, FreeSurfaceConfig, LbmConfig, LbmSolver, Phase};
use crate::par::Par;
use crate::scene::dam_break::martin_moyce_points;
use crate::sph::{box_lattice, core, surge_front, Boundary, CubicSpline, Dfsph, SphConfig, SphSolver};

/// The error measure.
pub const METRIC: &str = "max |Z / Z_Martin&Moyce − 1| over the tabulated T in [0.5, 3.0]";

/// For `accuracy.md`.
pub const DESCRIPTION: &str = "Column a × 2a released at rest. LBM: 2D slab 6a × 3a × 1 cells, walls all round, \
g = 0.0025/a (lattice), τ = 0.51 with Smagorinsky C_s = 0.1, front = where the liquid column thickness, linear \
between column centres, falls to half a cell. SPH: a = 0.1 m, slab four particles deep between frictionless walls, tank 5a × 2.5a, \
DFSPH (tolerance 0.05 %), cubic spline, front = where the thickness of columns d wide falls to \
d/2 (the LBM criterion with the spacing for the cell), dt_max = 0.32 s/m · d and CFL 0.4, both times the dt \
factor. Error: the largest relative difference of Z from Martin & Moyce 1952 (a = 2.25 in series) at \
their tabulated T in [0.5, 3.0]; `rms_err`: the RMS of the same differences. Neither model has a gate or floor \
friction, so the error against the experiment does not vanish with resolution: read the order column as a trend, \
not as an asymptotic order. `SPH DFSPH no-slip Re 300`: the same slab at the LBM's Reynolds number \
√(g a) a / ν = 300 (ν for the fluid and, through `wall_viscosity`, a no-slip floor and end walls; the side walls stay \
free-slip as the LBM's periodic z), as `tests/sph_dam_break.rs` asserts at a/d = 16. Only these variants are run \
(the LBM TRT+LES and the state-equation SPH solvers are left out to keep the report short).";

/// Solver variants.
pub const VARIANTS: [&str; 3] = ["LBM BGK+LES", "SPH DFSPH", "SPH DFSPH no-slip Re 300"];

/// Martin & Moyce's column, in inches.
const A_INCH: f64 = 2.25;

/// LBM a = 10, 20, 40 and SPH a/d = 8, 16 with dt factor 0.5 at 8 (quick); LBM up to 80 and SPH up to 32 with dt
/// factors 0.5, 0.25 at 16 otherwise.
pub fn ladder(quick: bool) -> Vec<Spec> {
    let mut out;
    if quick {
        out = Spec::grid(Case::DamBreak, &VARIANTS[..1], &[10, 20, 40]);
        out.extend(Spec::grid_with_dt(Case::DamBreak, &VARIANTS[1..2], &[8, 16], 8, &[0.5]));
        out.extend(Spec::grid(Case::DamBreak, &VARIANTS[2..], &[8, 16]));
    } else {
        out = Spec::grid(Case::DamBreak, &VARIANTS[..1], &[10, 20, 40, 80]);
        out.extend(Spec::grid_with_dt(
            Case::DamBreak,
            &VARIANTS[1..2],
            &[8, 16, 32],
            16,
            &[0.5, 0.25],
        ));
        out.extend(Spec::grid(Case::DamBreak, &VARIANTS[2..], &[8, 16, 32]));
    }
    out
}

/// Run one dam break.
///
/// # Errors
/// An unknown variant, a resolution below 4 or a time-step factor outside (0, 1], a solver error or a
/// non-finite / unstable state.
pub fn measure(spec: &Spec, par: &Par) -> anyhow::Result<Measured> {
    if spec.resolution < 4 {
        anyhow::bail!("dam_break: resolution must be at least 4 across the column");
    }
    let run = match spec.variant {
        "LBM BGK+LES" => lbm(spec.resolution, par)?,
        "SPH DFSPH" | "SPH DFSPH no-slip Re 300" => {
            let f = spec.dt_factor as f32;
            if !(f > 0.0 && f <= 1.0) {
                anyhow::bail!("dam_break: time-step factor {f} must lie in (0, 1]");
            }
            sph(spec.resolution, f, spec.variant != "SPH DFSPH", par)?
        }
        v => anyhow::bail!("dam_break: unknown variant `{v}`; known: {}", VARIANTS.join(", ")),
    };
    if let Some(reason) = run.stopped {
        return Ok(Measured::stopped(reason, run.steps, run.bytes));
    }
    let (max, rms) = compare(&run.front)?;
    Ok(Measured {
        error: max,
        extra: vec![("rms_err", rms)],
        steps: run.steps,
        bytes: run.bytes,
        note: String::new(),
        profile: Vec::new(),
    })
}

/// Largest and RMS relative difference of a (T, Z) record from Martin & Moyce in T ∈ [0.5, 3.0].
fn compare(front: &[(f64, f64)]) -> anyhow::Result<(f64, f64)> {
    let at = |t: f64| -> Option<f64> {
        let k = front.iter().position(|p| p.0 >= t)?;
        if k == 0 {
            return Some(front[0].1);
        }
        let ((t0, z0), (t1, z1)) = (front[k - 1], front[k]);
        Some(z0 + (z1 - z0) * (t - t0) / (t1 - t0))
    };
    let mut rel = Vec::new();
    for (t, z) in martin_moyce_points(A_INCH)
        .into_iter()
        .filter(|p| (0.5..=3.0).contains(&p.0))
    {
        let sim = at(t).ok_or_else(|| anyhow::anyhow!("the run ended before T = {t}"))?;
        rel.push(sim / z - 1.0);
    }
    if rel.is_empty() {
        anyhow::bail!("no Martin & Moyce points in T = [0.5, 3.0]");
    }
    let max = rel.iter().fold(0.0f64, |m, r| m.max(r.abs()));
    let rms = (rel.iter().map(|r| r * r).sum::<f64>() / rel.len() as f64).sqrt();
    Ok((max, rms))
}

/// What a dam-break run recorded.
struct Record {
    /// (T, Z) after every step.
    front: Vec<(f64, f64)>,
    steps: u64,
    bytes: usize,
    /// Why the run stopped early, if it did.
    stopped: Option<String>,
}

/// The free-surface LBM slab.
fn lbm(a: usize, par: &Par) -> anyhow::Result<Record> {
    let (nx, ny) = (6 * a, 3 * a);
    let g = 0.0025 / a as f32;
    let cfg = LbmConfig {
        size: [nx, ny, 1],
        faces: [[Face::Wall; 2], [Face::Wall; 2], [Face::Periodic; 2]],
        collision: Collision::bgk(0.51).with_les(0.1),
        body_force: [0.0, -g, 0.0],
        force_field: false,
    };
    let mut s = LbmSolver::new(cfg)?;
    s.enable_free_surface(FreeSurfaceConfig::default(), |x, y, _| {
        if x < a && y < 2 * a {
            Phase::Liquid
        } else {
            Phase::Gas
        }
    });
    let t_scale = (a as f64 / (2.0 * g as f64)).sqrt();
    let mut record = vec![(0.0, 1.0)];
    let steps = (3.05 * t_scale).ceil() as u64;
    for t in 1..=steps {
        s.step(par);
        let thick = |x: usize| (0..ny).map(|y| s.fill(x, y, 0)).sum::<f32>() as f64;
        let front = crate::metrics::column_front(nx, 0.0, 1.0, 0.5, thick);
        record.push((t as f64 / t_scale, front / a as f64));
        if (t % 200 == 0 || t == steps) && s.first_non_finite().is_some() {
            return Ok(Record {
                front: record,
                steps: t,
                bytes: s.bytes_allocated(),
                stopped: Some(format!("non-finite state at step {t}")),
            });
        }
    }
    Ok(Record {
        front: record,
        steps: s.time(),
        bytes: s.bytes_allocated(),
        stopped: None,
    })
}

/// The DFSPH slab; `no_slip`: at `√(g a) a / ν` = 300 with a no-slip floor and end walls (side walls free-slip).
fn sph(res: usize, f: f32, no_slip: bool, par: &Par) -> anyhow::Result<Record> {
    const A: f32 = 0.1;
    const G: f32 = 9.81;
    let d = A / res as f32;
    let depth = 4.0 * d;
    let tank = [5.0 * A, 2.5 * A, depth];
    let mut walls = Boundary::new();
    walls.add_tank([0.0; 3], tank, d, 2, false);
    let mut cfg = SphConfig::water(d, ([-0.1; 3], [tank[0] + 0.1, tank[1] + 0.1, depth + 0.1]));
    if no_slip {
        walls.set_friction(|p| if p[2] < 0.0 || p[2] > depth { 0.0 } else { 1.0 });
        let nu = (G * A).sqrt() * A / 300.0;
        cfg.viscosity = nu;
        cfg.wall_viscosity = nu;
    }
    cfg.dt_max = f * 0.32 * d;
    cfg.dt_min = cfg.dt_min.min(cfg.dt_max);
    cfg.cfl *= f;
    let mut sph = SphSolver::<CubicSpline, _>::new(cfg, Dfsph::default(), walls, par)?;
    sph.add_fluid(&box_lattice([0.0; 3], [A, 2.0 * A, depth], d), |_| [0.0; 3])?;
    let t_scale = (2.0 * G / A).sqrt() as f64;
    let mut record = vec![(0.0, 1.0)];
    let mut stopped = None;
    let mut bins = Vec::new();
    while sph.time() * t_scale < 3.2 {
        if let Err(e) = sph.step(par) {
            stopped = Some(e.to_string());
            break;
        }
        let front = surge_front(sph.particles().plane(core::X), sph.volume(), 0.0, d, depth, &mut bins);
        record.push((sph.time() * t_scale, (front / A) as f64));
    }
    Ok(Record {
        front: record,
        steps: sph.steps(),
        bytes: sph.bytes(),
        stopped,
    })
}
