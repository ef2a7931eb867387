//! `detailflow run SCENE.toml` for SPH scenes: assembly, the step loop
//! (inside the pool, nothing allocated per step), a frame every `1/fps`
//! simulated seconds after a stability check, and the summary (stdout and
//! `DIR/summary.json`). With control sets the frames also hold
//! `control_positions` (the active control particles; frame 0 has none yet,
//! the sets are first evaluated at the first update).
//!
//! The time step adapts (CFL), so frames and the end are by simulated time:
//! a frame is written at the first step that reaches its time, and the run
//! ends at the first step that reaches the duration (overshooting it by less
//! than one step). `summary.json` keys: `scene`, `solver` ("sph"),
//! `pressure_solver`, `particles` (fluid, at the end), `boundary_particles`,
//! `particles_lost`, `steps`, `simulated_time`, `threads`, `wall_seconds`,
//! `particle_steps_per_s` (fluid particles × steps / wall time),
//! `bytes_allocated`, `bytes_per_particle` (per fluid particle), `stages`
//! (seconds per SPH stage), `control_share`, `density_error` (mean over steps
//! of the mean compression `⟨max(ρ/ρ0 − 1, 0)⟩`), `density_error_max`,
//! `mass_drift` (relative change of the fluid mass: particles lost),
//! `frames`, `frame_seconds` and `frame_share` (the checks before frames and the frames, of the wall time), `outcome`; with control sets also `coverage` (at the end: the
//! share of active control particles with water filling at least half of the
//! ball of one sample spacing around them, see [`SphWorld::coverage`]) and a
//! `control` object (mode, particles, updates, interval, `coverage`,
//! `coverage_start` (after the first update), `coverage_max` (over the
//! samples, one per frame time), `covered_share` and `mean_coverage` (the
//! control layer's own: share with `α_i < 0.1`, mean `1 − α_i`, eq. 4),
//! high-pass energies, `controlled_particles`, bytes).

use super::progress::Progress;
use super::resume::Checkpointing;
use super::resume_sph;
use super::run::RunRow;
use super::summary;
use anyhow::{bail, Context, Result};
use detailflow::io::json::Json;
use detailflow::io::sph_checkpoint::RunState;
use detailflow::metrics::Stage;
use detailflow::par::Par;
use detailflow::scene::{Pressure, SphScene, SphWorld};
use detailflow::sph::{core, CubicSpline, Dfsph, PressureSolver, SphError, SphSolver, StateEquation};
use std::path::PathBuf;
use std::time::Instant;

/// Run an SPH scene; `until` overrides its duration, `fps` its frame rate; `ck` asks for
/// checkpoint frames or a resume ([`super::resume_sph`]).
pub fn run_sph(
    mut scene: SphScene,
    out: Option<PathBuf>,
    fps: Option<f64>,
    threads: usize,
    until: Option<f64>,
    ck: Checkpointing,
) -> Result<RunRow> {
    detailflow::scene::builtin::check_until(until).map_err(anyhow::Error::msg)?;
    if let Some(t) = until {
        scene.file.duration = toml::Spanned::new(0..0, t);
    }
    let par = Par::threads(threads).context("cannot start worker threads")?;
    match scene.pressure() {
        Pressure::Dfsph(c) => drive(&scene, Dfsph::new(c), out, fps, par, ck),
        Pressure::Wcsph(t) => drive(&scene, StateEquation::new(t), out, fps, par, ck),
        Pressure::Mueller(m) => drive(&scene, StateEquation::new(m), out, fps, par, ck),
    }
}

/// The first non-finite position, velocity or density, named.
pub(super) fn check_finite<P: PressureSolver>(sph: &SphSolver<CubicSpline, P>) -> Result<(), String> {
    let p = sph.particles();
    for (plane, what) in [
        (core::X, "position"),
        (core::Y, "position"),
        (core::Z, "position"),
        (core::VX, "velocity"),
        (core::VY, "velocity"),
        (core::VZ, "velocity"),
        (core::RHO, "density"),
    ] {
        if let Some(i) = p.plane(plane).iter().position(|v| !v.is_finite()) {
            return Err(format!(
                "non-finite {what} of particle {i} at step {} (t = {:.4} s): the run diverged; lower `sph.dt_max` or `sph.cfl`",
                sph.steps(),
                sph.time()
            ));
        }
    }
    Ok(())
}

/// Sample the coverage of the control particles ([`SphWorld::coverage`]) into `run`.
fn sample_coverage<P: PressureSolver>(run: &mut RunState, world: &SphWorld<P>) {
    if let Some(f) = world.coverage() {
        run.coverage_start.get_or_insert(f);
        run.coverage_last = f;
        run.coverage_max = run.coverage_max.max(f);
    }
}

fn drive<P: PressureSolver>(
    scene: &SphScene,
    solver: P,
    out: Option<PathBuf>,
    fps: Option<f64>,
    par: Par,
    ck: Checkpointing,
) -> Result<RunRow> {
    let duration = *scene.file.duration.get_ref();
    let ck = Checkpointing {
        default_frames: fps.is_none(),
        ..ck
    };
    let fps = fps.unwrap_or(*scene.file.output.fps.get_ref());
    detailflow::scene::builtin::check_fps(Some(fps)).map_err(anyhow::Error::msg)?;
    let ck_every = ck.every.or(scene.file.output.checkpoint.as_ref().map(|c| *c.get_ref()));
    if (ck.resume || ck.every.is_some()) && (out.is_none() || fps == 0.0) {
        bail!("--checkpoint and --resume need frames: give --out DIR and a frame rate above 0");
    }
    // the scene is built before its folder is made: a refused scene leaves nothing behind
    let mut world: SphWorld<P> = scene.world(solver, &par)?;
    if let Some(dir) = &out {
        std::fs::create_dir_all(dir).with_context(|| format!("cannot create output folder {}", dir.display()))?;
    }
    let n0 = world.sph.particles().len();
    let cfg = world.sph.config().clone();
    let describe = format!(
        "{}: {n0} fluid + {} boundary particles, spacing {} m, {}, dt {:.1e} .. {:.1e} s, {} control set(s)",
        scene.path.display(),
        world.sph.boundary().len(),
        cfg.spacing,
        world.sph.pressure_solver().name(),
        cfg.dt_min,
        cfg.dt_max,
        world.control.as_ref().map_or(0, |c| c.sets().len())
    );
    // named only when set, so scenes without it keep their description (and dump hash)
    let describe = if cfg.wall_viscosity > 0.0 {
        format!("{describe}, no-slip walls ν_b = {} m²/s", cfg.wall_viscosity)
    } else {
        describe
    };
    println!("{describe}, {duration} s, {} thread(s)", par.thread_count());
    if let Pressure::Dfsph(c) = scene.pressure() {
        if c.wall_pressure && world.sph.boundary().lattice_samples() == 0 {
            println!(
                "caution        sph.wall_pressure = true, but the scene has no walls on the particle lattice (tank walls \
                 or [[obstacle]] boxes): mesh walls keep Akinci's term, so the option changes nothing here"
            );
        }
    }
    let frame_dt = if fps > 0.0 { 1.0 / fps } else { f64::INFINITY };
    if out.is_some() {
        if let Some(c) = super::caution::frames(frame_dt, duration) {
            println!("{c}");
        }
    }
    if let Some(c) = world.control.as_mut() {
        let (lo, hi) = cfg.domain;
        let frame = super::caution::SetFrame {
            len: 1.0,
            time: 1.0,
            lo,
            hi,
            t0: 0.0,
            t1: duration,
            max_speed: None,
        };
        for line in super::caution::sets(c.sets_mut(), &frame) {
            println!("{line}");
        }
    }
    // coverage is sampled at every frame time (25 times per run without frames)
    let sample_dt = if fps > 0.0 { frame_dt } else { duration / 25.0 };
    let fresh = RunState {
        particles0: n0 as u64,
        next_frame: frame_dt,
        next_sample: sample_dt,
        checkpoint_frames: ck_every
            .map(|s| resume_sph::checkpoint_frames(s, fps))
            .transpose()?
            .unwrap_or(0),
        frame_dt,
        ..RunState::default()
    };
    let (mut frames, mut run, frame_dt, dropped_end) = match &out {
        Some(dir) if fps > 0.0 => {
            // the description and the scene file's bytes: a resume refuses another scene's dump
            let hash = super::resume::file_hash(&describe, &scene.path)?;
            let o = resume_sph::open(dir, hash, &mut world, ck, fps, fresh, &par, &scene.path)?;
            (Some(o.frames), o.run, o.frame_dt, o.dropped_end)
        }
        _ => (None, fresh, frame_dt, false),
    };
    if ck.resume {
        // the checkpoint's interval unless --checkpoint gives another
        if let Some(s) = ck.every {
            run.checkpoint_frames = resume_sph::checkpoint_frames(s, 1.0 / frame_dt)?;
        }
    }
    let sample_dt = if fps > 0.0 { frame_dt } else { sample_dt };
    // what the dump held before the loop: frame 0, or the frames a resume kept
    let frames_before = frames.as_ref().map_or(0, |f| f.frames());
    let n0 = run.particles0 as usize;
    let mut progress = Progress::timed(duration, "M particle-steps/s");
    let t0 = Instant::now();
    let pool = par.clone();
    // Frame writing: the state check before each frame and the frame itself.
    let mut frame_seconds = 0.0f64;
    let mut outcome = pool.install(|| {
        // whether the run's last step wrote a frame (a dropped end checkpoint must be written again)
        let mut framed = !dropped_end;
        while world.sph.time() < duration {
            let n = world.sph.particles().len() as u64;
            match world.step(&par) {
                Ok(r) => {
                    run.density_error_sum += r.density_error;
                    run.density_error_max = run.density_error_max.max(r.density_error);
                }
                Err(e) => return format!("stopped: {}", in_scene_terms(&e)),
            }
            run.particle_steps += n;
            let t = world.sph.time();
            if run.coverage_start.is_none() || t >= run.next_sample {
                sample_coverage(&mut run, &world);
                while run.next_sample <= t {
                    run.next_sample += sample_dt;
                }
            }
            framed = false;
            if let Some(f) = frames.as_mut().filter(|_| t >= run.next_frame) {
                // never a bad frame: the state is checked before it is written
                let tf = Instant::now();
                if let Err(e) = check_finite(&world.sph) {
                    return format!("stopped: {e}");
                }
                while run.next_frame <= t {
                    run.next_frame += frame_dt;
                }
                // a checkpoint every `checkpoint_frames` frames and at the run's last step
                let k = run.checkpoint_frames;
                let written = if k > 0 && (f.frames() % k == 0 || t >= duration) {
                    f.write_checkpoint(&world.sph, world.control.as_ref(), &run)
                } else {
                    let sets = world.control.as_ref().map_or(&[][..], |c| c.sets());
                    f.write_with_control(&world.sph, sets)
                };
                frame_seconds += tf.elapsed().as_secs_f64();
                if let Err(e) = written {
                    return format!("stopped: frame dump: {e}");
                }
                framed = true;
            }
            progress.update(world.sph.steps(), t, run.particle_steps);
        }
        // a run that ends between two frame times ends on a checkpoint all the same
        if let Some(f) = frames.as_mut().filter(|f| !framed && f.has_checkpoints()) {
            let tf = Instant::now();
            if let Err(e) = check_finite(&world.sph) {
                return format!("stopped: {e}");
            }
            let end = RunState {
                between_frames: true,
                ..run
            };
            let written = f.write_checkpoint(&world.sph, world.control.as_ref(), &end);
            frame_seconds += tf.elapsed().as_secs_f64();
            if let Err(e) = written {
                return format!("stopped: frame dump: {e}");
            }
        }
        "completed".to_string()
    });
    progress.finish();
    let wall = t0.elapsed().as_secs_f64();
    if outcome == "completed" {
        if let Err(e) = check_finite(&world.sph) {
            outcome = format!("stopped: {e}");
        }
    }
    sample_coverage(&mut run, &world);
    let sph = &world.sph;
    let steps = sph.steps();
    let n1 = sph.particles().len();
    let particle_steps = run.particle_steps;
    let (de_sum, de_max) = (run.density_error_sum, run.density_error_max);
    let rate = particle_steps as f64 / wall.max(1e-9);
    let bytes = world.bytes();
    let per_particle = bytes as f64 / n1.max(1) as f64;
    let de_mean = de_sum / steps.max(1) as f64;
    let coverage = (run.coverage_start, run.coverage_last, run.coverage_max);
    let mass_drift = (n1 as f64 - n0 as f64) / n0.max(1) as f64;
    let share = sph.timers.share(Stage::Control);
    println!("outcome        {outcome}");
    println!(
        "steps          {steps} to t = {:.4} s in {wall:.2} s ({:.3} M particle-steps/s)",
        sph.time(),
        rate / 1e6
    );
    println!(
        "memory         {:.1} MB ({per_particle:.0} B per fluid particle)",
        bytes as f64 / 1e6
    );
    println!("particles      {n1} fluid ({} lost)", n0 - n1.min(n0));
    println!("density error  mean {de_mean:.3e}, max {de_max:.3e} (mean compression)");
    if let Some(c) = &world.control {
        let st = c.stats;
        println!(
            "control        {} ({} particles): {:.2} % of the run, {} updates; coverage {:.1} % (first update {:.1} %, max {:.1} %); alpha < 0.1: {:.1} %, mean 1 - alpha {:.3}",
            c.config.mode.name(),
            st.particles,
            100.0 * share,
            st.updates,
            100.0 * coverage.1,
            100.0 * coverage.0.unwrap_or(0.0),
            100.0 * coverage.2,
            100.0 * st.covered_share,
            st.mean_coverage
        );
    }
    println!("{}", sph.timers.table());
    let frames_written = match frames {
        Some(f) => f.finish().context("cannot finish the frame dump")?,
        None => 0,
    };
    if frames_written > 0 {
        let during = frames_written - frames_before;
        println!(
            "{}",
            summary::frames_line(frames_written, during, frame_seconds, wall, None, ck.resume)
        );
    }
    // the control results, for summary.json and a batch's row alike
    let control = world.control.as_ref().map(|c| {
        let mut record = summary::control_record(&c.config, &c.stats, c.bytes(), "controlled_particles");
        record.set("coverage", coverage.1);
        record.set("coverage_start", coverage.0.unwrap_or(0.0));
        record.set("coverage_max", coverage.2);
        record
    });
    let results = match &control {
        Some(record) => vec![
            ("coverage".to_string(), Json::from(coverage.1)),
            ("control".to_string(), record.clone()),
        ],
        None => Vec::new(),
    };
    if let Some(dir) = out {
        let stages = Json::Obj(
            Stage::SPH
                .iter()
                .map(|&s| (s.name().to_string(), Json::from(sph.timers.seconds(s))))
                .collect(),
        );
        let mut summary = Json::obj()
            .with("scene", scene.name())
            .with("solver", "sph")
            .with("pressure_solver", sph.pressure_solver().name())
            .with("particles", n1)
            .with("boundary_particles", sph.boundary().len())
            .with("particles_lost", n0 - n1.min(n0))
            .with("steps", steps)
            .with("simulated_time", sph.time())
            .with("threads", par.thread_count())
            .with("wall_seconds", wall)
            .with("particle_steps_per_s", rate)
            .with("bytes_allocated", bytes)
            .with("bytes_per_particle", per_particle)
            .with("stages", stages)
            .with("control_share", share)
            .with("density_error", de_mean)
            .with("density_error_max", de_max)
            .with("mass_drift", mass_drift)
            .with("frames", frames_written)
            .with("frame_seconds", frame_seconds)
            .with("frame_share", frame_seconds / wall)
            .with("outcome", outcome.as_str());
        if let Some(record) = control {
            summary.set("coverage", coverage.1);
            summary.set("control", record);
        }
        summary::write_summary(&dir, &summary)?;
    }
    Ok(RunRow {
        scene: scene.name().to_string(),
        solver: "sph",
        outcome,
        steps,
        wall,
        rate: rate / 1e6,
        control_share: share,
        mass_drift,
        mass_balance_error: None,
        bytes_per_element: per_particle,
        frames: frames_written,
        results,
    })
}

/// A solver error in the scene file's terms: the solver's advice for a particle that left the
/// domain names the library's `SphConfig::on_violation`, which a scene file cannot set.
fn in_scene_terms(e: &SphError) -> String {
    match e {
        SphError::LeftDomain {
            step,
            particle,
            position: p,
            lo,
            hi,
        } => format!(
            "particle {particle} at ({:.4}, {:.4}, {:.4}) left the domain {lo:?} .. {hi:?} at step {step}: \
             enlarge `domain.size`, close the tank with `domain.walls = \"closed\"` (or \"open_top\"), or lower the \
             liquid's initial `velocity`",
            p[0], p[1], p[2]
        ),
        e => e.to_string(),
    }
}
