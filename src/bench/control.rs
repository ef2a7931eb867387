//! Control benchmarks (paper §4: "the computation of the control forces took
//! 2–4 % of the total computation time").
//!
//! * `control_lbm`: the T-junction of Fig. 5 (240 × 120 × 120, 216 control
//!   particles, update every 32 steps, detail-preserving), timed from just
//!   before the column reaches the junction; `control_share` is the control
//!   stage's share of the step time, `control_ms_per_update` its cost per
//!   update, `blocks_visited` the raster's reached blocks, and `bin_ms`,
//!   `sample_ms`, `gather_ms`, `scatter_ms` the update's phases (ms per update).
//! * `control_raster`: one update of the raster against particle count and
//!   radius on a full liquid lattice, with and without the early reject
//!   (without: every particle visits every block), to show what it saves.
//! * `control_sph`: see [`super::sph`].

use crate::control::{ControlConfig, ControlMode, ControlSet, Keys, LbmControl, Motion, SetParams};
use crate::io::json::Json;
use crate::lbm::LbmConfig;
use crate::metrics::Stage;
use crate::par::Par;
use crate::scene::TJunction;
use crate::world::World;
use std::time::Instant;

/// `control_lbm` at 1 and/or 2 threads.
///
/// # Errors
/// Thread start-up, scene set-up, or a run that goes unstable.
pub fn lbm(quick: bool, threads: &[usize], log: &mut dyn FnMut(&str)) -> anyhow::Result<Vec<Json>> {
    let mut out = Vec::new();
    let scene = TJunction {
        resolution: if quick { 48 } else { 120 },
        ..TJunction::default()
    };
    let units = scene.units().map_err(anyhow::Error::msg)?;
    let [nx, ny, nz] = scene.size();
    log(&format!(
        "control_lbm: T-junction {nx}x{ny}x{nz}, {} control particles, update every {} steps",
        scene.per_axis.pow(3),
        scene.interval
    ));
    for (&t, spacing) in threads.iter().flat_map(|t| [1usize, 2].map(move |s| (t, s))) {
        let scene = TJunction {
            node_spacing: spacing,
            ..scene
        };
        let par = Par::threads(t)?;
        let lbm = scene.solver().map_err(anyhow::Error::msg)?;
        let control = scene.control(&lbm).map_err(anyhow::Error::msg)?;
        let mut world = World::new(lbm, par.clone());
        if let Some(c) = control {
            world = world.with_control(c);
        }
        // the column falls ~0.4 n cells: reach the junction first
        let fall = 0.45 * ny as f64;
        let warm = (2.0 * fall / units.gravity[1].abs()).sqrt() as u64;
        let steps = if quick { 128 } else { 256 };
        let pool = par.clone();
        let (secs, updates) = pool.install(|| -> anyhow::Result<(f64, u64)> {
            for _ in 0..warm {
                world.step()?;
            }
            world.timers = Default::default();
            if let Some(c) = world.control.as_mut() {
                c.stats.phase_seconds = [0.0; 4];
                c.stats.updates = 0;
            }
            let t0 = Instant::now();
            let mut updates = 0u64;
            for _ in 0..steps {
                updates += world.lbm.fluid_cells() as u64;
                world.step()?;
            }
            Ok((t0.elapsed().as_secs_f64(), updates))
        })?;
        let ctl = world.control.as_ref().expect("controlled scene");
        let stats = ctl.stats;
        let share = world.timers.share(Stage::Control);
        let calls = world.timers.rows().find(|r| r.0 == Stage::Control).map_or(0, |r| r.2);
        let per_update = 1e3 * world.timers.seconds(Stage::Control) / calls.max(1) as f64;
        let phases = stats.phase_seconds.map(|p| 1e3 * p / stats.updates.max(1) as f64);
        log(&format!(
            "  per update: bin {:.2} ms, sample {:.2} ms, gather {:.2} ms, scatter {:.2} ms",
            phases[0], phases[1], phases[2], phases[3]
        ));
        let step_ms = 1e3 * secs / steps as f64;
        let error = match spacing {
            1 => NodeError::default(),
            _ => node_error(&scene, &mut world)?,
        };
        log(&format!(
            "  {t} thread(s), node spacing {spacing}: force error {:.2e} max, {:.2e} rms of the largest control force; \
             {:.2e} max over the cells both rasters push, {} cell(s) pushed by one raster only",
            error.max, error.rms, error.max_both, error.one_sided
        ));
        log(&format!(
            "  {t} thread(s): control {:.2} % of the step time ({per_update:.2} ms per update, {:.2} ms per step); \
             {} of {} blocks reached; {} liquid cells; {:.1} MLUPS",
            100.0 * share,
            step_ms,
            stats.blocks_visited,
            stats.blocks_total,
            world.lbm.fluid_cells(),
            updates as f64 / secs / 1e6
        ));
        out.push(
            Json::obj()
                .with("case", "control_lbm")
                .with("threads", t)
                .with("node_spacing", spacing)
                .with("force_error_max", error.max)
                .with("force_error_rms", error.rms)
                .with("force_error_max_both_pushed", error.max_both)
                .with("force_one_sided_cells", error.one_sided)
                .with("control_share", share)
                .with("control_ms_per_update", per_update)
                .with("step_ms", step_ms)
                .with("mlups", updates as f64 / secs / 1e6)
                .with("control_particles", stats.particles)
                .with("blocks_visited", stats.blocks_visited)
                .with("blocks_total", stats.blocks_total)
                .with("bin_ms", phases[0])
                .with("sample_ms", phases[1])
                .with("gather_ms", phases[2])
                .with("scatter_ms", phases[3])
                .with("liquid_cells", world.lbm.fluid_cells())
                .with("cells", world.lbm.dims().cells())
                .with("steps", steps)
                .with("warm_up_steps", warm)
                .with("quick", quick),
        );
        if world.lbm.first_non_finite().is_some() {
            anyhow::bail!("control_lbm benchmark state diverged; figures are void");
        }
    }
    Ok(out)
}

/// The control forces of `world`'s raster on nodes against the cell raster,
/// one update each from the same state: the largest and the root-mean-square
/// difference over the controlled cells, as fractions of the largest control
/// force (force minus gravity) of the cell raster.
fn node_error(scene: &TJunction, world: &mut World) -> anyhow::Result<NodeError> {
    let exact = TJunction {
        node_spacing: 1,
        ..*scene
    };
    let mut cells = exact
        .control(&world.lbm)
        .map_err(anyhow::Error::msg)?
        .expect("controlled scene");
    let par = world.par().clone();
    let g = world.lbm.config().body_force;
    let copy = |lbm: &mut crate::lbm::LbmSolver| -> Vec<Vec<f32>> {
        lbm.force_field_mut().expect("force field").map(|p| p.to_vec()).to_vec()
    };
    world
        .control
        .as_mut()
        .expect("controlled scene")
        .update(&mut world.lbm, &par);
    let approx = copy(&mut world.lbm);
    cells.update(&mut world.lbm, &par);
    let want = copy(&mut world.lbm);
    let (mut peak, mut worst, mut sq, mut n) = (0.0f64, 0.0f64, 0.0f64, 0usize);
    let (mut worst_both, mut one_sided) = (0.0f64, 0usize);
    for i in 0..want[0].len() {
        let c: [f64; 3] = [0, 1, 2].map(|a| (want[a][i] - g[a]) as f64);
        let d: [f64; 3] = [0, 1, 2].map(|a| (approx[a][i] - want[a][i]) as f64);
        let (cm, dm) = (
            c.iter().map(|x| x * x).sum::<f64>().sqrt(),
            d.iter().map(|x| x * x).sum::<f64>().sqrt(),
        );
        if cm > 0.0 || dm > 0.0 {
            peak = peak.max(cm);
            worst = worst.max(dm);
            sq += dm * dm;
            n += 1;
            // one raster pushes the cell and the other leaves it at gravity: the kernel's edge,
            // or eq. 9's "no push past the control velocity" decided the other way
            let pushed = (0..3).any(|a| approx[a][i] != g[a]);
            if (cm > 0.0) != pushed {
                one_sided += 1;
            } else {
                worst_both = worst_both.max(dm);
            }
        }
    }
    if peak == 0.0 {
        anyhow::bail!("no control force to compare the nodes against");
    }
    Ok(NodeError {
        max: worst / peak,
        rms: (sq / n.max(1) as f64).sqrt() / peak,
        max_both: worst_both / peak,
        one_sided,
    })
}

/// The raster on nodes against the cell raster, one update from the same state, relative to the
/// largest control force: the worst cell, the root mean square, the worst cell that both rasters
/// push, and the cells only one of them pushes.
#[derive(Clone, Copy, Debug, Default)]
struct NodeError {
    max: f64,
    rms: f64,
    max_both: f64,
    one_sided: usize,
}

/// `control_raster`: particles × radius, early reject on and off.
///
/// # Errors
/// Thread start-up or set-up errors.
pub fn raster(quick: bool, threads: &[usize], log: &mut dyn FnMut(&str)) -> anyhow::Result<Vec<Json>> {
    let n = if quick { 48 } else { 96 };
    let mut out = Vec::new();
    let t = *threads.last().unwrap_or(&2);
    let par = Par::threads(t)?;
    let mut cfg = LbmConfig::periodic([n; 3], 0.6);
    cfg.force_field = true;
    let mut lbm = crate::lbm::LbmSolver::new(cfg)?;
    lbm.initialise(|x, y, _| (1.0, [0.01 * (x as f32 * 0.1).sin(), 0.01 * (y as f32 * 0.1).cos(), 0.0]));
    log(&format!(
        "control_raster: {n}³ liquid lattice, one update, {t} thread(s)"
    ));
    for per_axis in [3usize, 6, 12] {
        for radius in [4.0f32, 8.0, 16.0] {
            for reject in [true, false] {
                if !reject && (per_axis > 6 || quick && per_axis > 3) {
                    continue; // brute force grows as particles × cells
                }
                let c = n as f32 / 2.0;
                let s = 2.0 * radius / 2.5;
                let pts: Vec<[f32; 3]> = (0..per_axis.pow(3))
                    .map(|i| {
                        let q = [i % per_axis, (i / per_axis) % per_axis, i / (per_axis * per_axis)];
                        q.map(|k| c + (k as f32 - (per_axis - 1) as f32 / 2.0) * s)
                    })
                    .collect();
                let set = ControlSet::new(
                    "grid",
                    Motion::Keys(Keys::fixed(&pts)?),
                    SetParams {
                        radius: Some(radius),
                        w_v: 0.01,
                        w_a: 1e-4,
                        ..SetParams::default()
                    },
                )?;
                let mut ctl = LbmControl::new(
                    vec![set],
                    ControlConfig {
                        mode: ControlMode::DetailPreserving,
                        early_reject: reject,
                        ..ControlConfig::lbm()
                    },
                    &lbm,
                )?;
                ctl.update(&mut lbm, &par);
                let reps = 3;
                let t0 = Instant::now();
                for _ in 0..reps {
                    ctl.update(&mut lbm, &par);
                }
                let ms = 1e3 * t0.elapsed().as_secs_f64() / reps as f64;
                log(&format!(
                    "  {:>5} particles, h {radius:>4}: {ms:>9.3} ms per update, early reject {}, {} of {} blocks",
                    pts.len(),
                    if reject { "on " } else { "off" },
                    ctl.stats.blocks_visited,
                    ctl.stats.blocks_total
                ));
                out.push(
                    Json::obj()
                        .with("case", "control_raster")
                        .with("threads", t)
                        .with("control_particles", pts.len())
                        .with("radius", radius as f64)
                        .with("early_reject", reject)
                        .with("ms_per_update", ms)
                        .with("blocks_visited", ctl.stats.blocks_visited)
                        .with("blocks_total", ctl.stats.blocks_total)
                        .with("cells", lbm.dims().cells())
                        .with("quick", quick),
                );
            }
        }
    }
    Ok(out)
}

/// Update interval of the second `control_sph` measurement.
const HELD_INTERVAL: u64 = 8;

/// What one `control_sph` run measured.
struct SphRun {
    share: f64,
    control_ms: f64,
    step_ms: f64,
    particle_steps: f64,
    seconds: f64,
    coverage: f64,
    /// Per update: bin, tile sort, gather + scatter, combine + apply (ms).
    phases: [f64; 4],
    fluid: usize,
    boundary: usize,
}

/// One `control_sph` run: set up, one step, then `steps` timed steps.
fn sph_run(quick: bool, par: &Par, interval: u64, steps: usize) -> anyhow::Result<SphRun> {
    use crate::scene::turning_block::TurningBlock;
    let block = TurningBlock {
        side: if quick { 32 } else { 64 },
        per_axis: if quick { 21 } else { 41 },
        omega: 0.5,
        w_a: 5.0,
        w_v: 5.0,
        interval,
        mode: ControlConfig::sph().mode,
    };
    let mut sph = block.solver(par)?;
    let mut ctl = block.control(&sph)?;
    let t0 = Instant::now();
    par.install(|| -> anyhow::Result<()> {
        ctl.step(&mut sph, par)?;
        sph.timers = Default::default();
        ctl.stats.phase_seconds = [0.0; 4];
        ctl.stats.updates = 0;
        for _ in 0..steps {
            ctl.step(&mut sph, par)?;
        }
        Ok(())
    })?;
    let total = sph.timers.total().as_secs_f64();
    Ok(SphRun {
        share: sph.timers.share(Stage::Control),
        control_ms: 1e3 * sph.timers.seconds(Stage::Control) / steps as f64,
        step_ms: 1e3 * total / steps as f64,
        particle_steps: sph.particles().len() as f64 * steps as f64 / total,
        seconds: t0.elapsed().as_secs_f64(),
        coverage: ctl.stats.mean_coverage,
        phases: ctl
            .stats
            .phase_seconds
            .map(|p| 1e3 * p / ctl.stats.updates.max(1) as f64),
        fluid: sph.particles().len(),
        boundary: sph.boundary().len(),
    })
}

/// `control_sph`: the horse of paper Fig. 6 in numbers — 262k fluid
/// particles (a 64³ block resting in a tank, DFSPH) and 69k control
/// particles (41³ at 1.5 spacings, h = 3.75 spacings) filling the block and
/// turning slowly about the vertical axis, forces every step.
/// `control_share` is the control stage's share of the step time; the
/// per-update pass times are `bin_ms`, `sort_ms` (control particles into
/// tiles), `gather_scatter_ms` and `combine_ms` (combine and apply). A second run of the same scene updates every
/// `held_interval` steps, each update adding the change over that interval at once (`held_control_share`,
/// `held_control_ms_per_step`), and a third at the SPH default interval (`default_interval`,
/// `default_control_share`); the runs time the same steps (after one warm-up step, before the block starts
/// to settle), but their step costs differ, so their shares compare within a run.
///
/// # Errors
/// Thread start-up, set-up, or an unstable step.
pub fn sph(quick: bool, threads: &[usize], log: &mut dyn FnMut(&str)) -> anyhow::Result<Vec<Json>> {
    let steps = if quick { 6 } else { 8 };
    let control_particles = if quick { 21usize.pow(3) } else { 41usize.pow(3) };
    let mut out = Vec::new();
    for &t in threads {
        let par = Par::threads(t)?;
        let every = sph_run(quick, &par, 1, steps)?;
        let held = sph_run(quick, &par, HELD_INTERVAL, HELD_INTERVAL as usize)?;
        // the SPH default interval, over as many steps as the held run (a multiple of it)
        let default_interval = ControlConfig::sph().interval;
        let default = sph_run(quick, &par, default_interval, HELD_INTERVAL as usize)?;
        log(&format!(
            "control_sph: {} fluid + {} boundary particles, {control_particles} control particles (h 3.75 \
             spacings), {steps} steps",
            every.fluid, every.boundary
        ));
        log(&format!(
            "  {t} thread(s): control {:.1} % of the step time ({:.1} ms of {:.1} ms per step), mean coverage {:.3}",
            100.0 * every.share,
            every.control_ms,
            every.step_ms,
            every.coverage
        ));
        let p = every.phases;
        log(&format!(
            "  per update: bin {:.2} ms, tile sort {:.2} ms, gather + scatter {:.2} ms, combine + apply {:.2} ms",
            p[0], p[1], p[2], p[3]
        ));
        log(&format!(
            "  update every {HELD_INTERVAL} steps, the change over them at once: control {:.1} % of the step time \
             ({:.1} ms of {:.1} ms per step)",
            100.0 * held.share,
            held.control_ms,
            held.step_ms
        ));
        log(&format!(
            "  update every {default_interval} steps (the SPH default): control {:.1} % of the step time \
             ({:.1} ms of {:.1} ms per step)",
            100.0 * default.share,
            default.control_ms,
            default.step_ms
        ));
        out.push(
            Json::obj()
                .with("case", "control_sph")
                .with("threads", t)
                .with("control_share", every.share)
                .with("control_ms_per_step", every.control_ms)
                .with("step_ms", every.step_ms)
                .with("particle_steps_per_s", every.particle_steps)
                .with("fluid_particles", every.fluid)
                .with("control_particles", control_particles)
                .with("steps", steps)
                .with("seconds", every.seconds)
                .with("quick", quick)
                .with("bin_ms", p[0])
                .with("sort_ms", p[1])
                .with("gather_scatter_ms", p[2])
                .with("combine_ms", p[3])
                .with("held_interval", HELD_INTERVAL)
                .with("held_control_share", held.share)
                .with("held_control_ms_per_step", held.control_ms)
                .with("default_interval", default_interval)
                .with("default_control_share", default.share),
        );
    }
    Ok(out)
}
