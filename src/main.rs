//! `detailflow` command line: run a scene, benchmark the kernels, report accuracy against cost, inspect a frame
//! dump.

use anyhow::{bail, Context, Result};
use clap::{Parser, Subcommand};
use detailflow::io::frames::LbmFrames;
use detailflow::io::json::Json;
use detailflow::metrics::Stage;
use detailflow::par::Par;
use detailflow::scene::builtin::Prepared;
use detailflow::scene::BuiltinScene;
use detailflow::world::World;
use std::io::{IsTerminal, Write};
use std::path::PathBuf;
use std::time::Instant;

#[derive(Parser)]
#[command(
    name = "detailflow",
    version,
    about = "Detail-preserving fluid control on a SIMD lattice-Boltzmann engine"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Run a scene and print a summary (`--out DIR` also writes DIR/summary.json).
    Run {
        /// A scene file (`.toml`, see data/scenes/) or a built-in scene: cavity, dam_break, t_junction.
        #[arg(default_value = "cavity")]
        scene: String,
        /// Output folder: DIR/run.dfd (frame dump) and DIR/summary.json.
        #[arg(long)]
        out: Option<PathBuf>,
        /// Frames per simulated second written to DIR/run.dfd (default: 25
        /// frames over the run; 0 writes none).
        #[arg(long)]
        fps: Option<f64>,
        /// Worker threads (1 runs on the calling thread).
        #[arg(long, default_value_t = 2)]
        threads: usize,
        /// Simulated time to stop at, in s (default: the scene's duration).
        #[arg(long)]
        until: Option<f64>,
        /// Cells along each edge of the cavity, or across the dam-break column
        /// (default: 64 for the cavity, 24 for the dam break).
        #[arg(long)]
        resolution: Option<usize>,
        /// Reynolds number of the cavity.
        #[arg(long, default_value_t = 100.0)]
        reynolds: f64,
        /// Control of scenes with control particles (t_junction): none (no
        /// control particles), off, direct or detail_preserving (default).
        #[arg(long)]
        control: Option<String>,
    },
    /// Run several scenes one after the other (scene files or built-in names), each into
    /// OUT/NN_NAME/, with one result row each, a summary table and OUT/batch.json. A scene
    /// that fails or stops is reported and the others still run.
    Batch {
        /// Scene files (.toml) or built-in scene names.
        scenes: Vec<String>,
        /// Output folder.
        #[arg(long, default_value = "batch")]
        out: PathBuf,
        /// Worker threads per run.
        #[arg(long, default_value_t = 2)]
        threads: usize,
        /// Simulated time to stop each run at, in s (default: each scene's duration).
        #[arg(long)]
        until: Option<f64>,
        /// Frames per simulated second (default: each scene's).
        #[arg(long)]
        fps: Option<f64>,
    },
    /// Benchmark kernels against the memory roofline measured in the same run.
    Bench {
        /// One case (default: all). Available: lbm_fluid.
        #[arg(long)]
        case: Option<String>,
        /// Small sizes for a fast, indicative run.
        #[arg(long)]
        quick: bool,
        /// One thread count (default: 1 and 2).
        #[arg(long)]
        threads: Option<usize>,
        /// Print the records as one JSON array on stdout.
        #[arg(long)]
        json: bool,
    },
    /// Reports that run the validation cases (`report accuracy`).
    Report {
        #[command(subcommand)]
        report: ReportKind,
    },
    /// List a frame dump's frames and fields with per-field min/max/mean,
    /// or print one field of one frame (`--frame N --field NAME`).
    Inspect {
        /// The dump (`run.dfd`).
        dump: PathBuf,
        /// One frame (default: all).
        #[arg(long)]
        frame: Option<u64>,
        /// One field (default: all); with --frame, print its values.
        #[arg(long)]
        field: Option<String>,
        /// Print JSON.
        #[arg(long, conflicts_with = "csv")]
        json: bool,
        /// Print CSV.
        #[arg(long)]
        csv: bool,
    },
    /// Export frames of a dump: VTK ImageData (.vti, every field, for
    /// ParaView) or the liquid surface (.obj, marching cubes on `fill`), one
    /// numbered file per frame.
    Export {
        /// The dump (`run.dfd`).
        dump: PathBuf,
        /// Output folder.
        #[arg(long)]
        out: PathBuf,
        /// `vti` (lattice fields), `obj` (liquid surface), `ply` (SPH particles or LBM tracers as
        /// point clouds) or `vtu` (SPH particles for ParaView).
        #[arg(long, default_value = "vti")]
        format: String,
        /// One frame (default: all).
        #[arg(long)]
        frame: Option<u64>,
    },
    /// PNG previews of a dump: a slice of one field per frame, colour-mapped.
    Render {
        /// The dump (`run.dfd`).
        dump: PathBuf,
        /// Output folder.
        #[arg(long)]
        out: PathBuf,
        /// Field to show (vector fields by magnitude).
        #[arg(long, default_value = "density")]
        field: String,
        /// Axis normal to the slice: 0 (x), 1 (y) or 2 (z).
        #[arg(long, default_value_t = 2)]
        axis: usize,
        /// Cell index along the axis (default: the middle).
        #[arg(long)]
        index: Option<usize>,
        /// Pixels per cell.
        #[arg(long, default_value_t = 4)]
        scale: usize,
        /// One frame (default: all).
        #[arg(long)]
        frame: Option<u64>,
        /// One contact sheet of all frames (FIELD_sheet.png, one colour scale) instead of one image per frame.
        #[arg(long)]
        sheet: bool,
        /// Frames per row of the contact sheet.
        #[arg(long, default_value_t = 6)]
        columns: usize,
    },
    /// Compare two LBM dumps of one lattice frame by frame: DIR/compare.csv (RMS and maximum
    /// difference of a field per frame) and PNG triptychs of a slice (a | b | |a − b|).
    Compare {
        /// First dump.
        a: PathBuf,
        /// Second dump.
        b: PathBuf,
        /// Output folder.
        #[arg(long)]
        out: PathBuf,
        /// Field to compare (vector fields by magnitude in the images).
        #[arg(long, default_value = "velocity")]
        field: String,
        /// Axis normal to the slice: 0 (x), 1 (y) or 2 (z).
        #[arg(long, default_value_t = 2)]
        axis: usize,
        /// Cell index along the axis (default: the middle).
        #[arg(long)]
        index: Option<usize>,
        /// Pixels per cell.
        #[arg(long, default_value_t = 4)]
        scale: usize,
    },
    /// Developer tools (used by the test suite).
    #[command(hide = true)]
    Debug {
        #[command(subcommand)]
        tool: DebugTool,
    },
}

#[derive(Subcommand)]
enum ReportKind {
    /// Every accuracy figure next to what it cost: run each validation case
    /// for each solver variant over a ladder of resolutions (and time-step
    /// factors for SPH), and write the error against the reference beside
    /// the wall time and the bytes the solver allocated.
    ///
    /// Writes DIR/accuracy.csv (one line per run), DIR/accuracy.md (a table
    /// per case with observed orders of convergence) and DIR/CASE.svg (error
    /// against wall time, log-log, one line per variant, Pareto front
    /// marked). One progress line per run on stderr.
    Accuracy {
        /// Small ladder (the whole report in well under two minutes on two
        /// cores); the full ladder takes much longer.
        #[arg(long)]
        quick: bool,
        /// Output folder.
        #[arg(long, default_value = "report")]
        out: PathBuf,
        /// Worker threads of every run (1 runs on the calling thread).
        #[arg(long, default_value_t = 2)]
        threads: usize,
        /// Cases to run, comma-separated (default: all). Available:
        /// poiseuille, taylor_green, cavity, hydrostatic, standing_wave,
        /// dam_break.
        #[arg(long)]
        case: Option<String>,
    },
}

#[derive(Subcommand)]
enum DebugTool {
    /// Write a synthetic dump frame by frame, printing `frame K` after each.
    WriteDump {
        #[arg(long)]
        out: PathBuf,
        #[arg(long)]
        frames: u64,
        /// Pause after each frame, in ms.
        #[arg(long, default_value_t = 0)]
        delay_ms: u64,
        /// Cells per frame.
        #[arg(long, default_value_t = 4096)]
        cells: u32,
        /// Make every N-th frame a checkpoint (synced to disk).
        #[arg(long)]
        checkpoint_every: Option<u64>,
    },
}

fn main() {
    // Errors are for people: the message and its causes, no backtrace even
    // when RUST_BACKTRACE is set.
    if let Err(e) = dispatch(Cli::parse().command) {
        eprintln!("error: {e:#}");
        std::process::exit(1);
    }
}

fn dispatch(command: Command) -> Result<()> {
    match command {
        Command::Run {
            scene,
            out,
            fps,
            threads,
            until,
            resolution,
            reynolds,
            control,
        } => {
            let row = run(
                &scene,
                out,
                fps,
                threads,
                until,
                resolution,
                reynolds,
                control.as_deref(),
            )?;
            if row.outcome != "completed" {
                bail!("{}", row.outcome);
            }
            Ok(())
        }
        Command::Batch {
            scenes,
            out,
            threads,
            until,
            fps,
        } => batch(&scenes, out, threads, until, fps),
        Command::Bench {
            case,
            quick,
            threads,
            json,
        } => bench(case, quick, threads, json),
        Command::Report {
            report:
                ReportKind::Accuracy {
                    quick,
                    out,
                    threads,
                    case,
                },
        } => report_accuracy(quick, out, threads, case),
        Command::Inspect {
            dump,
            frame,
            field,
            json,
            csv,
        } => inspect(dump, frame, field, json, csv),
        Command::Export {
            dump,
            out,
            format,
            frame,
        } => export(dump, out, &format, frame),
        Command::Compare {
            a,
            b,
            out,
            field,
            axis,
            index,
            scale,
        } => {
            let slice = detailflow::io::render::Slice {
                field,
                axis,
                index,
                scale,
            };
            let rows = detailflow::io::compare::compare(&a, &b, &out, &slice).map_err(anyhow::Error::msg)?;
            println!("frame     time a     time b     rms diff     max diff        rms a");
            for r in &rows {
                println!(
                    "{:>5} {:>10.4} {:>10.4} {:>12.4e} {:>12.4e} {:>12.4e}",
                    r.frame, r.time_a, r.time_b, r.rms_diff, r.max_diff, r.rms_a
                );
            }
            println!("wrote {} and {} images", out.join("compare.csv").display(), rows.len());
            Ok(())
        }
        Command::Render {
            dump,
            out,
            field,
            axis,
            index,
            scale,
            frame,
            sheet,
            columns,
        } => {
            let slice = detailflow::io::render::Slice {
                field,
                axis,
                index,
                scale,
            };
            let frames = frame.map(|f| vec![f]);
            if sheet {
                let p = detailflow::io::render::contact_sheet(&dump, &out, &slice, frames.as_deref(), columns)
                    .map_err(anyhow::Error::msg)?;
                println!("wrote {}", p.display());
                return Ok(());
            }
            let written =
                detailflow::io::render::render(&dump, &out, &slice, frames.as_deref()).map_err(anyhow::Error::msg)?;
            println!("wrote {} image(s) to {}", written.len(), out.display());
            Ok(())
        }
        Command::Debug {
            tool:
                DebugTool::WriteDump {
                    out,
                    frames,
                    delay_ms,
                    cells,
                    checkpoint_every,
                },
        } => {
            let mut stdout = std::io::stdout();
            detailflow::io::dump::demo::write_demo(
                &out,
                frames,
                cells,
                std::time::Duration::from_millis(delay_ms),
                checkpoint_every,
                &mut |k| {
                    let _ = writeln!(stdout, "frame {k}");
                    let _ = stdout.flush();
                },
            )?;
            Ok(())
        }
    }
}

fn export(dump: PathBuf, out: PathBuf, format: &str, frame: Option<u64>) -> Result<()> {
    use detailflow::io::export::{export, Format};
    let format = match format {
        "vti" => Format::Vti,
        "obj" => Format::Obj,
        "ply" => Format::Ply,
        "vtu" => Format::Vtu,
        other => bail!(
            "unknown export format `{other}`: use `vti` (lattice fields), `obj` (liquid surface), `ply` (particles or \
             tracers as points) or `vtu` (particles)"
        ),
    };
    let frames = frame.map(|f| vec![f]);
    let (written, damage) = export(&dump, &out, format, frames.as_deref())?;
    println!("wrote {} file(s) to {}", written.len(), out.display());
    if let Some(d) = damage {
        bail!("{d}");
    }
    Ok(())
}

fn inspect(dump: PathBuf, frame: Option<u64>, field: Option<String>, json: bool, csv: bool) -> Result<()> {
    use detailflow::io::dump::inspect::{OutputFormat, Query};
    let format = match (json, csv) {
        (true, _) => OutputFormat::Json,
        (_, true) => OutputFormat::Csv,
        _ => OutputFormat::Text,
    };
    let q = Query { frame, field, format };
    let damage = detailflow::io::dump::inspect::inspect(&dump, &q, &mut std::io::stdout().lock())?;
    if let Some(d) = damage {
        bail!("{d}");
    }
    Ok(())
}

fn bench(case: Option<String>, quick: bool, threads: Option<usize>, json: bool) -> Result<()> {
    let opts = detailflow::bench::Options { case, quick, threads };
    let records = detailflow::bench::run(&opts, &mut |line| eprintln!("{line}"))?;
    if json {
        println!("{}", Json::Arr(records));
    } else {
        print!("{}", detailflow::bench::table(&records));
    }
    Ok(())
}

fn report_accuracy(quick: bool, out: PathBuf, threads: usize, case: Option<String>) -> Result<()> {
    use detailflow::report;
    if threads == 0 {
        bail!("--threads must be at least 1");
    }
    let opts = report::Options {
        quick,
        threads,
        cases: case.into_iter().collect(),
    };
    // refuse unknown names and an unusable folder before anything runs
    report::select(&opts.cases)?;
    std::fs::create_dir_all(&out).with_context(|| format!("cannot create output folder {}", out.display()))?;
    let t0 = Instant::now();
    let rows = report::run_accuracy(&opts, &mut |line| eprintln!("{line}"))?;
    let written = report::write_report(&out, &opts, &rows)?;
    let failed = rows.iter().filter(|r| !r.error.is_finite()).count();
    println!(
        "{} runs in {:.1} s{}",
        rows.len(),
        t0.elapsed().as_secs_f64(),
        if failed > 0 {
            format!(", {failed} stopped (see their notes)")
        } else {
            String::new()
        }
    );
    for p in written {
        println!("wrote {}", p.display());
    }
    Ok(())
}

fn run(
    scene: &str,
    out: Option<PathBuf>,
    fps: Option<f64>,
    threads: usize,
    until: Option<f64>,
    resolution: Option<usize>,
    reynolds: f64,
    control: Option<&str>,
) -> Result<RunRow> {
    let prepared = if scene.ends_with(".toml") || std::path::Path::new(scene).is_file() {
        if resolution.is_some() || control.is_some() {
            bail!("--resolution and --control apply to built-in scenes; set them in the scene file {scene}");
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
    let fps = fps.or(prepared.fps());
    if let Some(dir) = &out {
        std::fs::create_dir_all(dir).with_context(|| format!("cannot create output folder {}", dir.display()))?;
    }
    let units = prepared.units().map_err(anyhow::Error::msg)?;
    let steps = prepared.steps().map_err(anyhow::Error::msg)?;
    let par = Par::threads(threads).context("cannot start worker threads")?;
    let solver = prepared.solver(&par).map_err(anyhow::Error::msg)?;
    println!(
        "{}, {steps} steps, {} thread(s)",
        prepared.describe(&units),
        par.thread_count()
    );
    let mass0 = solver.total_mass();
    let frames_every = match fps {
        Some(f) if !(f.is_finite() && f >= 0.0) => bail!("--fps must be a non-negative number, got {f}"),
        Some(f) if f == 0.0 => None,
        Some(f) => Some(((1.0 / f) / units.dt).round().max(1.0) as u64),
        None => Some((steps / 25).max(1)),
    };
    let mut tracers = prepared
        .tracer_stride()
        .map(|stride| detailflow::lbm::Tracers::seed_liquid(&solver, stride));
    let mut frames = match (&out, frames_every) {
        (Some(dir), Some(every)) => {
            let path = dir.join("run.dfd");
            let hash = detailflow::io::dump::xxh64(prepared.describe(&units).as_bytes());
            let mut f = match &tracers {
                Some(t) => LbmFrames::create_with_tracers(&path, &solver, hash, every, t.len()),
                None => LbmFrames::create(&path, &solver, hash, every),
            }
            .with_context(|| format!("cannot create the frame dump {}", path.display()))?;
            f.write(&solver, tracers.as_ref(), 0.0)
                .with_context(|| format!("cannot write {}", path.display()))?;
            Some(f)
        }
        _ => None,
    };
    let control = prepared.control(&solver, &par).map_err(anyhow::Error::msg)?;
    let mut world = World::new(solver, par);
    if let Some(c) = control {
        world = world.with_control(c);
    }
    let mut progress = Progress::new(steps);
    let t0 = Instant::now();
    // The whole loop runs inside the pool: no per-step job hand-off, no allocation.
    let pool = world.par().clone();
    let mut cell_updates = 0u64;
    let mut outcome = pool.install(|| {
        for s in 1..=steps {
            cell_updates += world.lbm.fluid_cells() as u64;
            if let Err(e) = world.step() {
                return format!("stopped: {e}");
            }
            if let Some(t) = tracers.as_mut() {
                t.advect(&world.lbm);
            }
            if let Some(f) = frames.as_mut().filter(|f| f.due(s)) {
                // never a bad frame: the state is checked before it is written
                if let Err(e) = detailflow::world::check_with(&world.lbm, world.par()) {
                    return format!("stopped: {e}");
                }
                if let Err(e) = f.write(&world.lbm, tracers.as_ref(), s as f64 * units.dt) {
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
            outcome = format!("stopped: {e}");
        }
    }
    let done = world.lbm.time();
    let cells = world.lbm.fluid_cells();
    let mass1 = world.lbm.total_mass();
    let mass_drift = (mass1 - mass0) / mass0;
    let mlups = cell_updates as f64 / wall / 1e6;
    let bytes = world.lbm.bytes_allocated() + world.control.as_ref().map_or(0, |c| c.bytes());
    let lattice_cells = world.lbm.dims().cells();
    let results = prepared.report(&world.lbm, &units);

    println!("outcome        {outcome}");
    println!("steps          {done} in {wall:.2} s ({mlups:.1} MLUPS per liquid cell)");
    println!(
        "memory         {:.1} MB ({:.1} B per lattice cell)",
        bytes as f64 / 1e6,
        bytes as f64 / lattice_cells as f64
    );
    println!("mass drift     {mass_drift:.3e} (relative)");
    println!("max speed      {:.4} (lattice)", world.lbm.max_speed());
    for (k, v) in &results {
        println!("{k:<14} {v:.4}");
    }
    if let Some(c) = &world.control {
        let st = c.stats;
        println!(
            "control        {} ({} particles): {:.2} % of the run, {} updates, covered {:.1} %, mean coverage {:.3}, \
             high-pass energy {:.4e} (mean {:.4e})",
            c.config.mode.name(),
            st.particles,
            100.0 * world.timers.share(Stage::Control),
            st.updates,
            100.0 * st.covered_share,
            st.mean_coverage,
            st.high_pass_energy,
            st.high_pass_energy_mean
        );
    }
    println!("stage          seconds   share");
    for (stage, secs, _) in world.timers.rows() {
        println!(
            "{:<14} {secs:>8.3} {:>6.1}%",
            stage.name(),
            100.0 * world.timers.share(stage)
        );
    }
    let frames_written = match frames {
        Some(f) => Some(f.finish().context("cannot finish the frame dump")?),
        None => None,
    };
    if let Some(n) = frames_written {
        println!("frames         {n}");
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
            .with("outcome", outcome.as_str());
        for (k, v) in results {
            summary.set(k, v);
        }
        if let Some(c) = &world.control {
            let st = c.stats;
            summary.set(
                "control",
                Json::obj()
                    .with("mode", c.config.mode.name())
                    .with("particles", st.particles)
                    .with("updates", st.updates)
                    .with("interval", c.config.interval)
                    .with("covered_share", st.covered_share)
                    .with("mean_coverage", st.mean_coverage)
                    .with("high_pass_energy", st.high_pass_energy)
                    .with("high_pass_energy_mean", st.high_pass_energy_mean)
                    .with("controlled_cells", st.controlled_elements)
                    .with("bytes", c.bytes()),
            );
        }
        let path = dir.join("summary.json");
        std::fs::write(&path, format!("{summary}\n")).with_context(|| format!("cannot write {}", path.display()))?;
        println!("wrote          {}", path.display());
    }
    Ok(RunRow {
        scene: prepared.name().to_string(),
        outcome,
        steps: done,
        wall,
        mlups,
        control_share: world.timers.share(Stage::Control),
        mass_drift,
        bytes_per_cell: bytes as f64 / lattice_cells as f64,
        frames: frames_written.unwrap_or(0),
    })
}

/// What one run gives a batch.
struct RunRow {
    scene: String,
    outcome: String,
    steps: u64,
    wall: f64,
    mlups: f64,
    control_share: f64,
    mass_drift: f64,
    bytes_per_cell: f64,
    frames: u64,
}

/// `detailflow batch`: every scene in turn, each into its own folder; a
/// failed scene is reported and the others still run.
fn batch(scenes: &[String], out: PathBuf, threads: usize, until: Option<f64>, fps: Option<f64>) -> Result<()> {
    if scenes.is_empty() {
        bail!("batch: give at least one scene file or built-in scene name");
    }
    std::fs::create_dir_all(&out).with_context(|| format!("cannot create output folder {}", out.display()))?;
    let mut rows: Vec<(String, Result<RunRow, String>)> = Vec::new();
    for (k, scene) in scenes.iter().enumerate() {
        let stem = std::path::Path::new(scene)
            .file_stem()
            .and_then(|s| s.to_str())
            .unwrap_or("scene")
            .to_string();
        let dir = out.join(format!("{:02}_{stem}", k + 1));
        eprintln!("== batch {}/{}: {scene} -> {}", k + 1, scenes.len(), dir.display());
        let r = run(scene, Some(dir), fps, threads, until, None, 100.0, None).map_err(|e| format!("{e:#}"));
        if let Err(e) = &r {
            eprintln!("   failed: {e}");
        }
        rows.push((scene.clone(), r));
    }
    println!();
    println!(
        "{:<40} {:<10} {:>8} {:>9} {:>8} {:>9} {:>11} {:>7}",
        "scene", "outcome", "steps", "wall s", "MLUPS", "control", "mass drift", "frames"
    );
    let mut records = Vec::new();
    let mut failed = 0;
    for (scene, r) in &rows {
        match r {
            Ok(row) => {
                let short = if row.outcome == "completed" {
                    "completed"
                } else {
                    "stopped"
                };
                failed += usize::from(row.outcome != "completed");
                println!(
                    "{:<40} {:<10} {:>8} {:>9.2} {:>8.1} {:>8.2}% {:>11.2e} {:>7}",
                    scene,
                    short,
                    row.steps,
                    row.wall,
                    row.mlups,
                    100.0 * row.control_share,
                    row.mass_drift,
                    row.frames
                );
                records.push(
                    Json::obj()
                        .with("scene", scene.as_str())
                        .with("name", row.scene.as_str())
                        .with("outcome", row.outcome.as_str())
                        .with("steps", row.steps)
                        .with("wall_seconds", row.wall)
                        .with("mlups", row.mlups)
                        .with("control_share", row.control_share)
                        .with("mass_drift", row.mass_drift)
                        .with("bytes_per_cell", row.bytes_per_cell)
                        .with("frames", row.frames),
                );
            }
            Err(e) => {
                failed += 1;
                println!("{scene:<40} {:<10} {e}", "failed");
                records.push(
                    Json::obj()
                        .with("scene", scene.as_str())
                        .with("outcome", format!("failed: {e}").as_str()),
                );
            }
        }
    }
    let path = out.join("batch.json");
    std::fs::write(&path, format!("{}\n", Json::Arr(records)))
        .with_context(|| format!("cannot write {}", path.display()))?;
    println!("wrote {}", path.display());
    if failed > 0 {
        bail!("{failed} of {} scene(s) did not complete", rows.len());
    }
    Ok(())
}

/// One-line progress on stderr: a bar on a terminal, a line every 10 % otherwise.
struct Progress {
    total: u64,
    start: Instant,
    last: Instant,
    tty: bool,
    next_pct: u64,
}

impl Progress {
    fn new(total: u64) -> Self {
        let now = Instant::now();
        Self {
            total: total.max(1),
            start: now,
            last: now,
            tty: std::io::stderr().is_terminal(),
            next_pct: 10,
        }
    }

    fn update(&mut self, step: u64, sim_time: f64, cell_updates: u64) {
        let pct = step * 100 / self.total;
        let now = Instant::now();
        let due = if self.tty {
            now.duration_since(self.last).as_secs_f64() > 0.2
        } else {
            pct >= self.next_pct
        };
        if !due && step != self.total {
            return;
        }
        self.last = now;
        let el = now.duration_since(self.start).as_secs_f64();
        let eta = el / step as f64 * (self.total - step) as f64;
        let mlups = cell_updates as f64 / el.max(1e-9) / 1e6;
        let filled = (pct / 5) as usize;
        let bar = format!("[{}{}]", "#".repeat(filled), "-".repeat(20 - filled.min(20)));
        let line = format!(
            "{bar} {pct:>3}% step {step}/{} t={sim_time:.3} s {mlups:.1} MLUPS ETA {eta:.0} s",
            self.total
        );
        if self.tty {
            eprint!("\r{line}");
            let _ = std::io::stderr().flush();
        } else {
            eprintln!("{line}");
            while self.next_pct <= pct {
                self.next_pct += 10;
            }
        }
    }

    fn finish(&self) {
        if self.tty {
            eprintln!();
        }
    }
}
