//! SPH cases of `detailflow bench`.
//!
//! * `sph_neighbours`: 125 000 particles (50³) on a lattice of spacing d jittered by ±0.25 d per axis, support
//!   radius 2d (~28 neighbours each). One step's neighbour search is timed: the cell grid (counting sort) plus
//!   the per-particle lists; the particles are reordered along the grid's curve once beforehand, as the solver
//!   does every few steps. Figure: `us_per_particle` (wall time / particles), plus `grid_share`.
//! * `sph_dfsph_dam_break`: a 1 × 2 × 1 m water column (16 000 particles at d = 5 cm) in a closed
//!   4 × 3 × 1 m tank (lattice walls 2 layers deep), DFSPH with the cubic spline, fixed dt = 2 ms. Figures:
//!   `particle_steps_per_s` (fluid particles × steps / wall time), `density_error` (largest per-step mean
//!   compression the solver reached, its convergence criterion), `density_error_actual_max` and
//!   `density_error_actual_mean` (mean compression of the summed densities at the start of each step), stage
//!   shares `neighbours_share`, `density_share`, `pressure_share`, `forces_share`, `integrate_share`,
//!   `check_share`, and `iterations_per_step`, `divergence_iterations_per_step`. The same 300 steps again at the
//!   solver tolerance [`STRICT_TOLERANCE`] (0.035 %), which keeps the *summed* densities within 0.05 %:
//!   `strict_max_density_error`, `strict_particle_steps_per_s`, `strict_density_error_actual_max`,
//!   `strict_iterations_per_step`. The same scene then runs
//!   with the CFL step (cfl 0.4, dt ≤ 5 ms) over 0.6 s (0.12 s quick): `cfl_wall_per_simulated_s` (wall
//!   seconds per simulated second), `cfl_simulated_s`, `cfl_steps`, `cfl_density_error_actual_max`.

use crate::io::json::Json;
use crate::metrics::{Stage, StageTimers};
use crate::par::Par;
use crate::sph::{
    box_lattice, Boundary, CubicSpline, Dfsph, DfsphConfig, Grid, NeighbourLists, Particles, SphConfig, SphSolver,
};
use std::time::Instant;

/// The jittered lattice of the neighbour case: positions and the box.
pub fn jittered_lattice(n: usize, spacing: f32) -> (Particles, [f32; 3], [f32; 3]) {
    let mut p = Particles::new(n * n * n, &[]);
    let mut state = 0x9e3779b97f4a7c15u64;
    let mut rnd = || {
        state = state
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((state >> 40) as f32) / (1u64 << 24) as f32 - 0.5
    };
    for k in 0..n {
        for j in 0..n {
            for i in 0..n {
                let pos = [i, j, k].map(|c| (c as f32 + 0.5) * spacing);
                let pos = pos.map(|c| c + 0.5 * spacing * rnd());
                p.push(pos, [0.0; 3]);
            }
        }
    }
    let lo = [-spacing; 3];
    let hi = [(n as f32 + 1.0) * spacing; 3];
    (p, lo, hi)
}

/// `sph_neighbours` for each thread count.
///
/// # Errors
/// A failure to start threads.
pub fn neighbours(quick: bool, threads: &[usize], log: &mut dyn FnMut(&str)) -> anyhow::Result<Vec<Json>> {
    let n = if quick { 30 } else { 50 };
    let d = 0.01f32;
    let r = 2.0 * d;
    let (mut p, lo, hi) = jittered_lattice(n, d);
    let count = p.len();
    let mut grid = Grid::new(lo, hi, r);
    let mut lists = NeighbourLists::default();
    {
        let par = Par::Seq;
        grid.build(p.positions(), &par)?;
        p.permute(grid.sorted());
    }
    log(&format!(
        "sph_neighbours: {count} particles (jittered {n}^3 lattice), support radius 2 d"
    ));
    let min_time = if quick { 0.3 } else { 2.0 };
    let mut out = Vec::new();
    for &t in threads {
        let par = Par::threads(t)?;
        let (mut reps, mut grid_s, mut total_s) = (0u64, 0.0f64, 0.0f64);
        par.install(|| -> anyhow::Result<()> {
            // warm-up: buffers reach their sizes
            grid.build(p.positions(), &par)?;
            lists.build(p.positions(), &grid, r, None, &par);
            let t0 = Instant::now();
            while reps < 5 || t0.elapsed().as_secs_f64() < min_time {
                let a = Instant::now();
                grid.build(p.positions(), &par)?;
                let b = Instant::now();
                lists.build(p.positions(), &grid, r, None, &par);
                grid_s += (b - a).as_secs_f64();
                total_s += a.elapsed().as_secs_f64();
                reps += 1;
            }
            Ok(())
        })?;
        let per = total_s / reps as f64;
        let us = per * 1e6 / count as f64;
        let mean_nb = lists.fluid_pairs() as f64 / count as f64;
        log(&format!(
            "  {t} thread(s): {:.2} ms per search, {us:.3} us per particle, {mean_nb:.1} neighbours each, grid {:.1}%",
            per * 1e3,
            100.0 * grid_s / total_s
        ));
        out.push(
            Json::obj()
                .with("case", "sph_neighbours")
                .with("threads", t)
                .with("us_per_particle", us)
                .with("particles", count)
                .with("neighbours_per_particle", mean_nb)
                .with("ms_per_search", per * 1e3)
                .with("grid_share", grid_s / total_s)
                .with("repetitions", reps)
                .with("quick", quick),
        );
    }
    Ok(out)
}

/// The dam-break scene of the DFSPH case.
pub fn dam_break_scene(quick: bool, par: &Par) -> anyhow::Result<SphSolver<CubicSpline, Dfsph>> {
    dam_break_scene_with(quick, DfsphConfig::default(), par)
}

/// [`dam_break_scene`] with other DFSPH settings (`examples/wall_pressure_cost.rs`).
pub fn dam_break_scene_with(
    quick: bool,
    config: DfsphConfig,
    par: &Par,
) -> anyhow::Result<SphSolver<CubicSpline, Dfsph>> {
    dam_break_stepped(quick, config, (2e-3, 2e-3), par)
}

/// The dam break with the step bounds `dt` (`(dt_min, dt_max)`, s).
fn dam_break_stepped(
    quick: bool,
    config: DfsphConfig,
    dt: (f32, f32),
    par: &Par,
) -> anyhow::Result<SphSolver<CubicSpline, Dfsph>> {
    let d = if quick { 0.08 } else { 0.05 };
    let tank = [4.0, 3.0, 1.0];
    let mut walls = Boundary::new();
    walls.add_tank([0.0; 3], tank, d, 2, false);
    let mut cfg = SphConfig::water(d, ([-0.2; 3], [tank[0] + 0.2, tank[1] + 0.2, tank[2] + 0.2]));
    (cfg.dt_min, cfg.dt_max) = dt;
    let mut sph = SphSolver::new(cfg, Dfsph::new(config), walls, par)?;
    sph.add_fluid(&box_lattice([0.0; 3], [1.0, 2.0, 1.0], d), |_| [0.0; 3])?;
    Ok(sph)
}

/// Largest step of the CFL run: SPlisHSPlasH's default upper bound.
const CFL_DT_MAX: f32 = 5e-3;

/// The same dam break with the CFL step (`cfl` 0.4, at most [`CFL_DT_MAX`]) over at least
/// `seconds` of simulated time: wall seconds, the simulated time reached (the last step may pass
/// `seconds`), steps, and the largest actual mean compression.
fn cfl_run(quick: bool, seconds: f64, par: &Par) -> anyhow::Result<(f64, f64, u64, f64)> {
    let mut sph = dam_break_stepped(quick, DfsphConfig::default(), (1e-5, CFL_DT_MAX), par)?;
    let (mut steps, mut worst) = (0u64, 0.0f64);
    let t0 = Instant::now();
    par.install(|| -> anyhow::Result<()> {
        while sph.time() < seconds {
            let r = sph.step(par)?;
            worst = worst.max(r.density_error);
            steps += 1;
        }
        Ok(())
    })?;
    Ok((t0.elapsed().as_secs_f64(), sph.time(), steps, worst))
}

/// Solver tolerance of the bench's second fixed-step run: the largest of 5, 4, 3.5, 3 and 2.5 · 10⁻⁴ whose
/// summed densities stay within 0.05 % mean compression on this dam break (actual max 0.0604, 0.0506, 0.0457,
/// 0.0410, 0.0293 %; the solver's prediction stops at the tolerance, the summed densities of the next step read
/// about 0.01 points more).
pub const STRICT_TOLERANCE: f64 = 3.5e-4;

/// What a fixed-step run of the dam break measured.
#[derive(Default)]
struct FixedRun {
    secs: f64,
    worst_pred: f64,
    worst_act: f64,
    sum_act: f64,
    iters: u64,
    div_iters: u64,
}

/// `steps` steps of `sph`, timed.
fn fixed_run(sph: &mut SphSolver<CubicSpline, Dfsph>, steps: usize, par: &Par) -> anyhow::Result<FixedRun> {
    let mut r = FixedRun::default();
    let t0 = Instant::now();
    par.install(|| -> anyhow::Result<()> {
        for _ in 0..steps {
            let s = sph.step(par)?;
            r.worst_pred = r.worst_pred.max(s.solve.density_error);
            r.worst_act = r.worst_act.max(s.density_error);
            r.sum_act += s.density_error;
            r.iters += s.solve.iterations as u64;
            r.div_iters += s.solve.divergence_iterations as u64;
        }
        Ok(())
    })?;
    r.secs = t0.elapsed().as_secs_f64();
    Ok(r)
}

/// `sph_dfsph_dam_break` for each thread count.
///
/// # Errors
/// A failure to start threads or an unstable step.
pub fn dfsph_dam_break(quick: bool, threads: &[usize], log: &mut dyn FnMut(&str)) -> anyhow::Result<Vec<Json>> {
    let steps = if quick { 60 } else { 300 };
    let mut out = Vec::new();
    for &t in threads {
        let par = Par::threads(t)?;
        let mut sph = dam_break_scene(quick, &par)?;
        let n = sph.particles().len();
        if t == threads[0] {
            log(&format!(
                "sph_dfsph_dam_break: {n} fluid + {} boundary particles, dt 2 ms, {steps} steps ({:.1} s)",
                sph.boundary().len(),
                steps as f64 * 2e-3
            ));
        }
        let FixedRun {
            secs,
            worst_pred,
            worst_act,
            sum_act,
            iters,
            div_iters,
        } = fixed_run(&mut sph, steps, &par)?;
        // the same steps at the tighter tolerance that keeps the summed densities' compression, not only the
        // solver's prediction, within 0.05 %
        let strict_config = DfsphConfig {
            max_density_error: STRICT_TOLERANCE,
            ..DfsphConfig::default()
        };
        let strict = fixed_run(&mut dam_break_scene_with(quick, strict_config, &par)?, steps, &par)?;
        let (cfl_secs, simulated, cfl_steps, cfl_worst) = cfl_run(quick, if quick { 0.12 } else { 0.6 }, &par)?;
        let timers: &StageTimers = &sph.timers;
        let rate = n as f64 * steps as f64 / secs;
        log(&format!(
            "  {t} thread(s): {:.2} ms per step, {:.3} M particle-steps/s, density error {:.3}% (actual max {:.3}%), \
             {:.1} + {:.1} iterations per step; neighbours {:.0}%, density {:.0}%, pressure {:.0}%, forces {:.0}%",
            1e3 * secs / steps as f64,
            rate / 1e6,
            100.0 * worst_pred,
            100.0 * worst_act,
            iters as f64 / steps as f64,
            div_iters as f64 / steps as f64,
            100.0 * timers.share(Stage::SphNeighbours),
            100.0 * timers.share(Stage::SphDensity),
            100.0 * timers.share(Stage::SphPressure),
            100.0 * timers.share(Stage::SphForces),
        ));
        let strict_rate = n as f64 * steps as f64 / strict.secs;
        log(&format!(
            "  {t} thread(s) at tolerance {:.3}%: {:.3} M particle-steps/s, actual density error max {:.3}%{}, \
             {:.1} iterations per step",
            100.0 * STRICT_TOLERANCE,
            strict_rate / 1e6,
            100.0 * strict.worst_act,
            if strict.worst_act <= 5e-4 {
                ""
            } else {
                " (above 0.05 %)"
            },
            strict.iters as f64 / steps as f64,
        ));
        log(&format!(
            "  {t} thread(s), CFL step (cfl 0.4, dt ≤ {:.0} ms) over {simulated:.4} s: {cfl_steps} steps (mean dt {:.2} ms), \
             {:.2} wall s per simulated s, actual density error max {:.3}%",
            1e3 * CFL_DT_MAX,
            1e3 * simulated / cfl_steps as f64,
            cfl_secs / simulated,
            100.0 * cfl_worst
        ));
        out.push(
            Json::obj()
                .with("case", "sph_dfsph_dam_break")
                .with("threads", t)
                .with("particle_steps_per_s", rate)
                .with("density_error", worst_pred)
                .with("density_error_actual_max", worst_act)
                .with("density_error_actual_mean", sum_act / steps as f64)
                .with("strict_max_density_error", STRICT_TOLERANCE)
                .with("strict_particle_steps_per_s", strict_rate)
                .with("strict_density_error_actual_max", strict.worst_act)
                .with("strict_iterations_per_step", strict.iters as f64 / steps as f64)
                .with("fluid_particles", n)
                .with("boundary_particles", sph.boundary().len())
                .with("steps", steps)
                .with("seconds", secs)
                .with("dt", 2e-3)
                .with("iterations_per_step", iters as f64 / steps as f64)
                .with("divergence_iterations_per_step", div_iters as f64 / steps as f64)
                .with("neighbours_share", timers.share(Stage::SphNeighbours))
                .with("density_share", timers.share(Stage::SphDensity))
                .with("pressure_share", timers.share(Stage::SphPressure))
                .with("forces_share", timers.share(Stage::SphForces))
                .with("integrate_share", timers.share(Stage::SphIntegrate))
                .with("check_share", timers.share(Stage::StabilityCheck))
                .with("bytes", sph.bytes())
                .with("cfl_wall_per_simulated_s", cfl_secs / simulated)
                .with("cfl_simulated_s", simulated)
                .with("cfl_steps", cfl_steps)
                .with("cfl_density_error_actual_max", cfl_worst)
                .with("quick", quick),
        );
    }
    Ok(out)
}
