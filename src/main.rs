//! `detailflow` command line: run a scene, benchmark the kernels, report accuracy against cost, inspect a frame
//! dump.

mod cli;

use anyhow::{bail, Result};
use clap::{Parser, Subcommand};
use cli::batch::batch;
use cli::replay::{bench, export, inspect, report_accuracy};
use cli::run::run;
use std::io::Write;
use std::path::PathBuf;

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
        /// A scene file (`.toml`, see data/scenes/) or a built-in scene: t_junction (the paper's
        /// Fig. 5 with detail-preserving control, the default), cavity, dam_break.
        #[arg(default_value = "t_junction")]
        scene: String,
        /// Output folder: DIR/run.dfd (frame dump) and DIR/summary.json.
        #[arg(long)]
        out: Option<PathBuf>,
        /// Frames per simulated second written to DIR/run.dfd (default: the
        /// first frame and at most 25 more over the run, a frame every
        /// ⌈steps/25⌉ steps; 0 writes no frame dump, only the summary).
        #[arg(long, allow_negative_numbers = true)]
        fps: Option<f64>,
        /// Worker threads (1 runs on the calling thread).
        #[arg(long, default_value_t = 2, value_parser = thread_count)]
        threads: usize,
        /// Simulated time to stop at, in s (default: the scene's duration).
        #[arg(long, allow_negative_numbers = true)]
        until: Option<f64>,
        /// Cells along each edge of the cavity, across the dam-break column, or
        /// n of the 2n × n × n T-junction (default: 64 for the cavity, 24 for
        /// the dam break, 48 for the T-junction; the paper's is 120).
        #[arg(long)]
        resolution: Option<usize>,
        /// Reynolds number of the cavity.
        #[arg(long, default_value_t = 100.0, allow_negative_numbers = true)]
        reynolds: f64,
        /// Control of scenes with control particles (t_junction): none (no
        /// control particles), off, direct or detail_preserving (default).
        #[arg(long)]
        control: Option<String>,
        /// Write a checkpoint frame (the full solver state, synced to disk) every SECONDS of
        /// simulated time, rounded to whole frames, and with the last frame (default: the
        /// scene's `output.checkpoint`, else none).
        #[arg(long, value_name = "SECONDS", allow_negative_numbers = true)]
        checkpoint: Option<f64>,
        /// Continue the run in --out DIR from the last checkpoint frame of DIR/run.dfd (same
        /// scene and frame rate; in a dump damaged after it, the last intact one); later frames
        /// are dropped and simulated again.
        #[arg(long, requires = "out")]
        resume: bool,
    },
    /// Run several scenes one after the other (scene files or built-in names), or every
    /// combination of a parameter sweep (`--sweep FILE`), each into OUT/NN_NAME/, with one
    /// result row each, a summary table and OUT/batch.json. A run that fails or stops is
    /// reported and the others still run.
    Batch {
        /// Scene files (.toml) or built-in scene names.
        scenes: Vec<String>,
        /// A sweep file: `scene = "base.toml"` and `[vary]` lists of values for dotted scene
        /// keys (see data/sweeps/t_junction_modes.toml); each combination's resolved scene is
        /// written to its run folder as OUT/NN_NAME/NAME.toml (NAME: the base scene's file stem).
        #[arg(long)]
        sweep: Option<PathBuf>,
        /// Output folder.
        #[arg(long, default_value = "batch")]
        out: PathBuf,
        /// Worker threads per run.
        #[arg(long, default_value_t = 2, value_parser = thread_count)]
        threads: usize,
        /// Simulated time to stop each run at, in s (default: each scene's duration).
        #[arg(long, allow_negative_numbers = true)]
        until: Option<f64>,
        /// Frames per simulated second (default: each scene's; 0 writes no frame dump).
        #[arg(long, allow_negative_numbers = true)]
        fps: Option<f64>,
    },
    /// Benchmark kernels against the memory roofline measured in the same run.
    Bench {
        /// One case (default: all). Available: lbm_fluid, lbm_free_surface,
        /// sph_neighbours, sph_dfsph_dam_break, control_lbm, control_raster,
        /// control_sph.
        #[arg(long)]
        case: Option<String>,
        /// Small sizes for a fast, indicative run.
        #[arg(long)]
        quick: bool,
        /// One thread count (default: 1 and 2).
        #[arg(long, value_parser = thread_count)]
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
    /// PNG previews of a dump, one per frame or a contact sheet: a colour-mapped slice of one
    /// field (`--view slice`, the default), the shaded liquid surface of an LBM dump (`--view
    /// surface`) or shaded particles of an SPH dump or an LBM dump's tracers (`--view particles`).
    Render {
        /// The dump (`run.dfd`).
        dump: PathBuf,
        /// Output folder.
        #[arg(long)]
        out: PathBuf,
        /// `slice` (FIELD_0000.png), `surface` (surface_0000.png) or `particles` (particles_0000.png).
        #[arg(long, default_value = "slice")]
        view: String,
        /// Shaded views: camera angle about the vertical (+y) axis in degrees; 0 looks along −z.
        #[arg(long, default_value_t = 30.0, allow_negative_numbers = true)]
        azimuth: f32,
        /// Shaded views: camera angle above the horizontal in degrees (−90 ..= 90).
        #[arg(long, default_value_t = 25.0, allow_negative_numbers = true)]
        elevation: f32,
        /// Shaded views: image width in pixels (default 640, 320 per tile of a sheet).
        #[arg(long)]
        width: Option<usize>,
        /// Shaded views: image height in pixels (default 480, 240 per tile of a sheet).
        #[arg(long)]
        height: Option<usize>,
        /// Shaded views: perspective camera with this vertical field of view in degrees
        /// (default: orthographic).
        #[arg(long)]
        fov: Option<f32>,
        /// Particles view: sphere radius in the dump's units (cells for tracers, m for SPH;
        /// default: a quarter cell, or half the particles' initial spacing).
        #[arg(long, allow_negative_numbers = true)]
        radius: Option<f32>,
        /// Slice view: field to show (vector fields by magnitude).
        #[arg(long, default_value = "density")]
        field: String,
        /// Slice view: axis normal to the slice: 0 (x), 1 (y) or 2 (z).
        #[arg(long, default_value_t = 2)]
        axis: usize,
        /// Slice view: cell index along the axis (default: the middle).
        #[arg(long)]
        index: Option<usize>,
        /// Slice view: pixels per cell (1 or more).
        #[arg(long, default_value_t = 4, value_parser = pixels_per_cell)]
        scale: usize,
        /// One frame (default: all).
        #[arg(long)]
        frame: Option<u64>,
        /// One contact sheet of all frames (VIEW_sheet.png; slices on one colour scale) instead of one image per frame.
        #[arg(long)]
        sheet: bool,
        /// Frames per row of the contact sheet (1 or more).
        #[arg(long, default_value_t = 6, value_parser = sheet_columns)]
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
        /// Pixels per cell (1 or more).
        #[arg(long, default_value_t = 4, value_parser = pixels_per_cell)]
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
        #[arg(long, default_value_t = 2, value_parser = thread_count)]
        threads: usize,
        /// Cases to run, comma-separated (default: all). Available:
        /// poiseuille, taylor_green, cavity, hydrostatic, standing_wave,
        /// dam_break, control_interval.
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

/// `--threads N`: at least one (1 runs on the calling thread), at most four per hardware
/// thread of the machine (a pool of a million threads had started and stalled the machine).
fn thread_count(s: &str) -> Result<usize, String> {
    let hardware = std::thread::available_parallelism().map_or(1, usize::from);
    let most = 4 * hardware;
    match s.parse::<usize>() {
        Ok(0) => Err("0 threads cannot run anything: give 1 (the calling thread) or more".into()),
        Ok(n) if n > most => Err(format!(
            "{n} threads on a machine that runs {hardware} at once: more only add start-up and switching \
             cost; give at most {most} ({hardware} is usually fastest)"
        )),
        Ok(n) => Ok(n),
        Err(e) => Err(format!("{e}: give a whole number of threads, 1 or more")),
    }
}

/// `--scale N`: pixels per cell, at least one (0 had been taken as 1 without a word).
fn pixels_per_cell(s: &str) -> Result<usize, String> {
    match s.parse::<usize>() {
        Ok(0) => Err("0 pixels per cell draw nothing: give 1 or more".into()),
        Ok(n) => Ok(n),
        Err(e) => Err(format!("{e}: give a whole number of pixels per cell, 1 or more")),
    }
}

/// `--columns N`: frames per row of a contact sheet, at least one.
fn sheet_columns(s: &str) -> Result<usize, String> {
    match s.parse::<usize>() {
        Ok(0) => Err("a contact sheet needs at least 1 frame per row: give 1 or more".into()),
        Ok(n) => Ok(n),
        Err(e) => Err(format!("{e}: give a whole number of frames per row, 1 or more")),
    }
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
            checkpoint,
            resume,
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
                cli::resume::Checkpointing {
                    every: checkpoint,
                    resume,
                    default_frames: false,
                },
            )?;
            if row.outcome != "completed" {
                bail!("{}", row.outcome);
            }
            Ok(())
        }
        Command::Batch {
            scenes,
            sweep,
            out,
            threads,
            until,
            fps,
        } => batch(&scenes, sweep.as_deref(), out, threads, until, fps),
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
            let (rows, damage) = detailflow::io::compare::compare(&a, &b, &out, &slice).map_err(anyhow::Error::msg)?;
            println!("frame     time a     time b     rms diff     max diff        rms a");
            for r in &rows {
                println!(
                    "{:>5} {:>10.4} {:>10.4} {:>12.4e} {:>12.4e} {:>12.4e}",
                    r.frame, r.time_a, r.time_b, r.rms_diff, r.max_diff, r.rms_a
                );
            }
            println!("wrote {} and {} images", out.join("compare.csv").display(), rows.len());
            if let Some(d) = damage {
                anyhow::bail!("{d}");
            }
            Ok(())
        }
        Command::Render {
            dump,
            out,
            view,
            azimuth,
            elevation,
            width,
            height,
            fov,
            radius,
            field,
            axis,
            index,
            scale,
            frame,
            sheet,
            columns,
        } => {
            if view != "slice" {
                let camera = cli::render::Camera {
                    azimuth,
                    elevation,
                    width,
                    height,
                    fov,
                    radius,
                };
                return cli::render::render_shaded(dump, out, &view, &camera, frame, sheet, columns);
            }
            let slice = detailflow::io::render::Slice {
                field,
                axis,
                index,
                scale,
            };
            let frames = frame.map(|f| vec![f]);
            let done = if sheet {
                detailflow::io::render::contact_sheet(&dump, &out, &slice, frames.as_deref(), columns)
            } else {
                detailflow::io::render::render(&dump, &out, &slice, frames.as_deref())
            }
            .map_err(anyhow::Error::msg)?;
            match done.files.as_slice() {
                [one] if sheet => println!("wrote {}", one.display()),
                files => println!("wrote {} image(s) to {}", files.len(), out.display()),
            }
            // what the intact frames give is written; a damaged dump still fails the command
            if let Some(d) = done.damage {
                anyhow::bail!("{d}");
            }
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
