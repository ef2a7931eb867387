//! `detailflow run`: one scene from set-up to summary (progress bar, frame dump, summary.json).

use super::progress::Progress;
use super::resume::{self, Checkpointing};
use super::run_sph::run_sph;
use super::summary;
use anyhow::{bail, Context, Result};
use detailflow::io::checkpoint::RunMeta;
use detailflow::io::json::Json;
use detailflow::lbm::LatticeUnits;
use detailflow::metrics::Stage;
use detailflow::par::Par;
use detailflow::scene::builtin::Prepared;
use detailflow::scene::{AnyScene, BuiltinScene};
use detailflow::world::{Unstable, World};
use std::path::PathBuf;
use std::time::Instant;

/// The outcome line of a run the stability check stopped: the check's message and, when
/// the flow outran the time step, the scene key to change ([`Prepared::speed_advice`]).
fn stopped(e: &Unstable, prepared: &Prepared, units: &LatticeUnits) -> String {
    match e {
        Unstable::TooFast { step, speed, limit } => format!(
            "stopped: lattice speed {speed:.3} at step {step} exceeds {limit}: results are no longer meaningful; {}",
            prepared.speed_advice(units, *speed)
        ),
        _ => format!("stopped: {e}"),
    }
}

/// Most steps one lattice run takes (beyond, the duration is surely a slip: 10¹² steps of the
/// smallest lattice take weeks).
pub const MAX_STEPS: u64 = 1_000_000_000_000;

/// The refusal of a run of `steps` steps of `dt` s, when that is [`MAX_STEPS`] or more.
pub fn too_many_steps(steps: u64, dt: f64) -> Option<String> {
    (steps >= MAX_STEPS).then(|| {
        format!(
            "the run's duration needs {} steps of dt = {dt:.3e} s: a run takes at most {MAX_STEPS}; shorten the \
             duration (--until or `duration`)",
            if steps == u64::MAX {
                "more than 2^64".to_string()
            } else {
                steps.to_string()
            }
        )
    })
}

#[allow(clippy::too_many_arguments)]
pub fn run(
    scene: &str,
    out: Option<PathBuf>,
    fps: Option<f64>,
    threads: usize,
    until: Option<f64>,
    resolution: Option<usize>,
    reynolds: f64,
    control: Option<&str>,
    checkpointing: Checkpointing,
) -> Result<RunRow> {
    let prepared = if scene.ends_with(".toml") || std::path::Path::new(scene).is_file() {
        if resolution.is_some() || control.is_some() {
            bail!("--resolution and --control apply to built-in scenes; set them in the scene file {scene}");
        }
        let path = std::path::Path::new(scene);
        if let AnyScene::Sph(s) = AnyScene::read(path)? {
            return run_sph(*s, out, fps, threads, until, checkpointing);
        }
        Prepared::from_file(std::path::Path::new(scene), until).map_err(anyhow::Error::msg)?
    } else {
        let Some(kind) = BuiltinScene::parse(scene) else {
            bail!(
                "unknown scene `{scene}`: not a scene file (.toml) and not a built-in scene ({})",
                BuiltinScene::NAMES.join(", ")
            );
        };
        let control = control
            .map(detailflow::scene::builtin::parse_control)
            .transpose()
            .map_err(anyhow::Error::msg)?;
        Prepared::new(kind, resolution, until, reynolds, control).map_err(anyhow::Error::msg)?
    };
    let default_frames = fps.is_none() && prepared.fps().is_none();
    let fps = fps.or(prepared.fps());
    let units = prepared.units().map_err(anyhow::Error::msg)?;
    let steps = prepared.steps().map_err(anyhow::Error::msg)?;
    if steps == 0 {
        bail!(
            "the run is shorter than half a time step (dt = {:.3e} s) and would take no step: give a simulated time \
             (--until or the scene's `duration`) of at least {:.3e} s",
            units.dt,
            units.dt
        );
    }
    let par = Par::threads(threads).context("cannot start worker threads")?;
    let mut solver = prepared.solver(&par).map_err(anyhow::Error::msg)?;
    // the folder is made once the lattice is built: a refused scene leaves nothing behind
    if let Some(dir) = &out {
        std::fs::create_dir_all(dir).with_context(|| format!("cannot create output folder {}", dir.display()))?;
    }
    println!(
        "{}, {steps} steps, {} thread(s)",
        prepared.describe(&units),
        par.thread_count()
    );
    let mass0 = solver.total_mass();
    if let Some(e) = too_many_steps(steps, units.dt) {
        bail!(e);
    }
    detailflow::scene::builtin::check_fps(fps).map_err(anyhow::Error::msg)?;
    let frames_every = match fps {
        Some(f) if f == 0.0 => None,
        // a frame rate above the step rate would silently give a frame per step
        Some(f) if f * units.dt > 1.5 => bail!(
            "a frame rate of {} per second asks for more frames than the run has steps (dt = {:.3e} s): \
             give at most {:.0} (--fps or `output.fps`)",
            if f < 1e6 { f.to_string() } else { format!("{f:.3e}") },
            units.dt,
            1.0 / units.dt
        ),
        Some(f) => Some(((1.0 / f) / units.dt).round().max(1.0) as u64),
        // 25 frames over the run besides the first (⌊steps/25⌋ had given up to 49 for short runs)
        None => Some(steps.div_ceil(25).max(1)),
    };
    let mut tracers = prepared
        .tracer_stride()
        .map(|stride| detailflow::lbm::Tracers::seed_liquid(&solver, stride));
    if let (Some(_), Some(every)) = (&out, frames_every) {
        if let Some(c) = super::caution::frames(every as f64 * units.dt, steps as f64 * units.dt) {
            println!("{c}");
        }
    }
    let mut control = prepared.control(&solver, &par).map_err(anyhow::Error::msg)?;
    if let Some(c) = control.as_mut() {
        describe_raster(c);
        let d = solver.dims();
        let advice = |v: f64| prepared.step_advice(&units, v);
        let frame = super::caution::SetFrame {
            len: units.dx,
            time: units.dt,
            lo: [0.0; 3],
            hi: [d.nx, d.ny, d.nz].map(|n| n as f32),
            t0: 0.0,
            t1: steps as f64,
            max_speed: Some((units.max_speed * units.dx / units.dt, &advice)),
        };
        for line in super::caution::sets(c.sets_mut(), &frame) {
            println!("{line}");
        }
    }
    // the scene's `output.checkpoint` applies when there are frames; the flags need them
    let asked = checkpointing.resume || checkpointing.every.is_some();
    let checkpointing = Checkpointing {
        every: checkpointing.every.or(prepared.checkpoint()),
        default_frames,
        ..checkpointing
    };
    let (mut frames, first_step, mass0, checkpoint_every) = match (&out, frames_every) {
        (Some(dir), Some(every)) => {
            let o = resume::open(
                dir,
                &prepared,
                &units,
                &mut solver,
                tracers.as_mut(),
                control.as_mut(),
                every,
                checkpointing,
            )?;
            (
                Some(o.frames),
                o.first_step,
                o.mass0,
                o.checkpoint_every.map(|c| (c, o.every)),
            )
        }
        _ if asked => {
            bail!("--checkpoint and --resume need frames: give --out DIR and a frame rate above 0")
        }
        _ => (None, 1, mass0, None),
    };
    if let Some(f) = frames.as_mut() {
        f.set_par(par.clone());
    }
    // what the dump held before the loop (frame 0, or the frames a resume kept), and their cost
    let (frames_before, split_before) = frames.as_ref().map_or((0, [0.0; 2]), |f| (f.frames(), f.seconds()));
    let mut world = World::new(solver, par);
    if let Some(c) = control {
        world = world.with_control(c);
    }
    let mut progress = Progress::new(steps);
    let t0 = Instant::now();
    // The whole loop runs inside the pool: no per-step job hand-off, no allocation.
    let pool = world.par().clone();
    let par = pool.clone();
    let mut cell_updates = 0u64;
    // Frame writing (the state check before each frame, the fields pass, copy, checksum, and
    // the sync of checkpoints).
    let mut frame_seconds = 0.0f64;
    let mut outcome = pool.install(|| {
        for s in first_step..=steps {
            cell_updates += world.lbm.fluid_cells() as u64;
            if let Err(e) = world.step() {
                return stopped(&e, &prepared, &units);
            }
            if let Some(t) = tracers.as_mut() {
                world.timers.time(Stage::Tracers, || t.advect_with(&world.lbm, &par));
            }
            if let Some(f) = frames.as_mut().filter(|f| f.due(s)) {
                // never a bad frame: the state is checked before it is written (and the check
                // counts as frame cost)
                let tf = Instant::now();
                if let Err(e) = detailflow::world::check_with(&world.lbm, world.par()) {
                    return stopped(&e, &prepared, &units);
                }
                let time = s as f64 * units.dt;
                let written = match checkpoint_every {
                    Some((c, every)) if s % c == 0 || s == steps => {
                        let meta = RunMeta {
                            step: s,
                            frame_every: every,
                            mass0,
                            checkpoint_every: c,
                        };
                        f.write_checkpoint(&world.lbm, tracers.as_ref(), world.control.as_ref(), &meta, time)
                    }
                    _ => f.write(&world.lbm, tracers.as_ref(), time),
                };
                frame_seconds += tf.elapsed().as_secs_f64();
                if let Err(e) = written {
                    return format!("stopped: frame dump: {e}");
                }
            }
            progress.update(s, s as f64 * units.dt, cell_updates);
        }
        "completed".to_string()
    });
    progress.finish();
    let wall = t0.elapsed().as_secs_f64();
    // Final state is checked before anything is reported as a result.
    if outcome == "completed" {
        if let Err(e) = detailflow::world::check(&world.lbm) {
            outcome = stopped(&e, &prepared, &units);
        }
    }
    let done = world.lbm.time();
    let cells = world.lbm.fluid_cells();
    let mass1 = world.lbm.total_mass();
    let mass_drift = (mass1 - mass0) / mass0;
    // With inflows or outflows the drift is mostly what they moved: the balance closes it. Their
    // counts cover the run (checkpoints carry them) unless restored from a state without them.
    let (mass_in, mass_out) = world.lbm.open_flux();
    let balance = (mass_in + mass_out > 0.0 && world.lbm.open_flux_covers_run())
        .then(|| (mass_in, mass_out, (mass1 - mass0 - (mass_in - mass_out)) / mass0));
    let mlups = cell_updates as f64 / wall / 1e6;
    let bytes = world.lbm.bytes_allocated() + world.control.as_ref().map_or(0, |c| c.bytes());
    let lattice_cells = world.lbm.dims().cells();
    // Scene results only from a state that passed the check: a stopped run reports none.
    let results = if outcome == "completed" {
        prepared.report(&world.lbm, &units)
    } else {
        Vec::new()
    };

    println!("outcome        {outcome}");
    println!("steps          {done} in {wall:.2} s ({mlups:.1} MLUPS per liquid cell)");
    println!(
        "memory         {:.1} MB ({:.1} B per lattice cell)",
        bytes as f64 / 1e6,
        bytes as f64 / lattice_cells as f64
    );
    if balance.is_some() {
        // what the inflows and outflows moved, not a drift: the balance below is the conservation error
        println!("mass change    {mass_drift:.3e} of the initial mass, through inflows and outflows");
    } else {
        println!("mass drift     {mass_drift:.3e} (relative)");
    }
    if let Some((i, o, e)) = balance {
        println!("mass balance   in {i:.4e}, out {o:.4e} through inflows and outflows (lattice units): error {e:.3e} of the initial mass");
    }
    println!("max speed      {:.4} (lattice)", world.lbm.max_speed());
    if outcome != "completed" {
        println!("results        none: the run stopped before the end");
    }
    // under one label, so keys of any length keep the value column of the other lines
    for (k, v) in &results {
        println!("results        {k} = {v:.4}");
    }
    if let Some(c) = &world.control {
        let st = c.stats;
        println!(
            "control        {} ({} particles, {}): {:.2} % of the run, {} updates, covered {:.1} %, mean coverage {:.3}, \
             high-pass energy {:.4e} (mean {:.4e})",
            c.config.mode.name(),
            st.particles,
            raster_name(c),
            100.0 * world.timers.share(Stage::Control),
            st.updates,
            100.0 * st.covered_share,
            st.mean_coverage,
            st.high_pass_energy,
            st.high_pass_energy_mean
        );
    }
    println!("{}", world.timers.table());
    let frame_split = frames.as_ref().map_or([0.0; 2], |f| f.seconds());
    let frames_written = match frames {
        Some(f) => Some(f.finish().context("cannot finish the frame dump")?),
        None => None,
    };
    if let Some(n) = frames_written {
        let split = [0, 1].map(|k| frame_split[k] - split_before[k]);
        let resumed = checkpointing.resume;
        println!(
            "{}",
            summary::frames_line(n, n - frames_before, frame_seconds, wall, Some(split), resumed)
        );
    }
    // the scene's own results and its control record, for summary.json and a batch's row alike
    let control = world.control.as_ref().map(|c| {
        let mut record = summary::control_record(&c.config, &c.stats, c.bytes(), "controlled_cells");
        record.set("node_spacing", c.node_spacing());
        record
    });
    let mut scene_results: Vec<(String, Json)> = results.iter().map(|&(k, v)| (k.to_string(), Json::from(v))).collect();
    if let Some(record) = &control {
        scene_results.push(("control".to_string(), record.clone()));
    }
    if let Some(dir) = out {
        let stages = Json::Obj(
            Stage::LBM
                .iter()
                .map(|&s| (s.name().to_string(), Json::from(world.timers.seconds(s))))
                .collect(),
        );
        let mut summary = Json::obj()
            .with("scene", prepared.name())
            .with("solver", "lbm")
            .with("cells", lattice_cells)
            .with("liquid_cells", cells)
            .with("steps", done)
            .with("threads", world.par().thread_count())
            .with("wall_seconds", wall)
            .with("mlups", mlups)
            .with("bytes_allocated", bytes)
            .with("bytes_per_cell", bytes as f64 / lattice_cells as f64)
            .with("stages", stages)
            .with("control_share", world.timers.share(Stage::Control))
            .with("mass_drift", mass_drift)
            .with("frames", frames_written.unwrap_or(0))
            .with("frame_seconds", frame_seconds)
            .with("frame_share", frame_seconds / wall)
            .with("frame_fields_seconds", frame_split[0])
            .with("frame_dump_seconds", frame_split[1])
            .with("first_step", first_step)
            .with("outcome", outcome.as_str());
        for (k, v) in &results {
            summary.set(k, *v);
        }
        if let Some((i, o, e)) = balance {
            summary.set("mass_in", i);
            summary.set("mass_out", o);
            summary.set("mass_balance_error", e);
        }
        if let Some(record) = control {
            summary.set("control", record);
        }
        summary::write_summary(&dir, &summary)?;
    }
    Ok(RunRow {
        scene: prepared.name().to_string(),
        solver: "lbm",
        outcome,
        steps: done,
        wall,
        rate: mlups,
        control_share: world.timers.share(Stage::Control),
        mass_drift,
        mass_balance_error: balance.map(|b| b.2),
        bytes_per_element: bytes as f64 / lattice_cells as f64,
        frames: frames_written.unwrap_or(0),
        results: scene_results,
    })
}

/// What one run gives a batch.
pub struct RunRow {
    pub scene: String,
    /// "lbm" or "sph".
    pub solver: &'static str,
    pub outcome: String,
    pub steps: u64,
    pub wall: f64,
    /// Millions of updates per second: liquid cells (LBM, MLUPS) or fluid particles (SPH).
    pub rate: f64,
    pub control_share: f64,
    /// Relative change of the liquid mass (SPH: of the particle count).
    pub mass_drift: f64,
    /// With inflows or outflows: the mass balance's error relative to the initial mass (the
    /// conservation error; `mass_drift` is then mostly what they moved).
    pub mass_balance_error: Option<f64>,
    /// Bytes allocated per lattice cell (LBM) or per fluid particle (SPH).
    pub bytes_per_element: f64,
    pub frames: u64,
    /// The scene's own results under their `summary.json` keys (LBM: [`Prepared::report`], e.g.
    /// `left_share`, `front_Z`; SPH: `coverage`) and, with control, the `control` record; empty
    /// for a scene without them.
    pub results: Vec<(String, Json)>,
}

/// Say which raster the control took, and caution when nodes were asked for
/// at radii where they are inaccurate (ARCHITECTURE.md, "Raster on nodes").
fn describe_raster(c: &detailflow::control::LbmControl) {
    if c.sets().is_empty() {
        return;
    }
    let h = c
        .sets()
        .iter()
        .map(|s| s.kernel().radius())
        .fold(f32::INFINITY, f32::min);
    let raster = raster_name(c);
    println!(
        "control        {} set(s), smallest h {h:.1} cells: {raster}",
        c.sets().len()
    );
    if c.node_spacing() > 1 && h < detailflow::control::config::AUTO_NODES_FROM_H {
        println!(
            "caution        node_spacing = 2 with h = {h:.1} cells: the forces are off by about 2 % rms at h = 8 and 7 % at \
             h = 3 (tests/control_nodes_edges.rs); node_spacing = 0 or 1 keeps the cell raster"
        );
    }
}

/// The control raster a lattice run took, in words.
fn raster_name(c: &detailflow::control::LbmControl) -> &'static str {
    if c.node_spacing() > 1 {
        "raster on nodes 2 cells apart"
    } else {
        "cell raster"
    }
}
