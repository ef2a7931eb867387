//! `detailflow` command line: run a scene, benchmark the kernels.

use anyhow::{bail, Context, Result};
use clap::{Parser, Subcommand};
use detailflow::io::json::Json;
use detailflow::metrics::Stage;
use detailflow::par::Par;
use detailflow::scene::{BuiltinScene, Cavity};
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
        /// Built-in scene name (scene files come later). Available: cavity.
        #[arg(default_value = "cavity")]
        scene: String,
        /// Output folder for summary.json.
        #[arg(long)]
        out: Option<PathBuf>,
        /// Worker threads (1 runs on the calling thread).
        #[arg(long, default_value_t = 2)]
        threads: usize,
        /// Simulated time to stop at, in s (default: the scene's duration).
        #[arg(long)]
        until: Option<f64>,
        /// Cells along each edge of the cavity.
        #[arg(long, default_value_t = 64)]
        resolution: usize,
        /// Reynolds number of the cavity.
        #[arg(long, default_value_t = 100.0)]
        reynolds: f64,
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
}

fn main() -> Result<()> {
    match Cli::parse().command {
        Command::Run {
            scene,
            out,
            threads,
            until,
            resolution,
            reynolds,
        } => run(&scene, out, threads, until, resolution, reynolds),
        Command::Bench {
            case,
            quick,
            threads,
            json,
        } => bench(case, quick, threads, json),
    }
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

fn run(
    scene: &str,
    out: Option<PathBuf>,
    threads: usize,
    until: Option<f64>,
    resolution: usize,
    reynolds: f64,
) -> Result<()> {
    let Some(BuiltinScene::Cavity) = BuiltinScene::parse(scene) else {
        bail!(
            "unknown scene `{scene}`; built-in scenes: {}",
            BuiltinScene::NAMES.join(", ")
        );
    };
    if resolution < 4 {
        bail!("--resolution {resolution} is too small: use at least 4 cells");
    }
    if !(reynolds.is_finite() && reynolds > 0.0) {
        bail!("--reynolds must be a positive number, got {reynolds}");
    }
    let mut cavity = Cavity {
        resolution,
        depth: resolution,
        reynolds,
        ..Cavity::default()
    };
    if let Some(t) = until {
        if !(t.is_finite() && t > 0.0) {
            bail!("--until must be a positive time in s, got {t}");
        }
        cavity.duration = t;
    }
    if let Some(dir) = &out {
        std::fs::create_dir_all(dir).with_context(|| format!("cannot create output folder {}", dir.display()))?;
    }
    let units = cavity.units().context("scene `cavity`")?;
    let steps = cavity.steps()?;
    let solver = cavity.solver().map_err(anyhow::Error::msg).context("scene `cavity`")?;
    let par = Par::threads(threads).context("cannot start worker threads")?;
    let cells = solver.fluid_cells();
    println!(
        "cavity: {}^3 cells, Re {reynolds}, tau {:.4}, lid {:.3} (lattice), dt {:.3e} s, {steps} steps, {} thread(s)",
        resolution,
        units.tau,
        units.max_speed,
        units.dt,
        par.thread_count()
    );
    let mass0 = solver.total_mass();
    let mut world = World::new(solver, par);
    let mut progress = Progress::new(steps);
    let t0 = Instant::now();
    // The whole loop runs inside the pool: no per-step job hand-off, no allocation.
    let pool = world.par().clone();
    let mut outcome = pool.install(|| {
        for s in 1..=steps {
            if let Err(e) = world.step() {
                return format!("stopped: {e}");
            }
            progress.update(s, s as f64 * units.dt, cells);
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
    let mass1 = world.lbm.total_mass();
    let mass_drift = (mass1 - mass0) / mass0;
    let mlups = cells as f64 * done as f64 / wall / 1e6;
    let bytes = world.lbm.bytes_allocated();
    let n = resolution;
    let centre: Vec<f32> = (0..n)
        .map(|y| world.lbm.moments(n / 2, y, n / 2).u[0] / units.max_speed as f32)
        .collect();
    let umin = centre.iter().cloned().fold(f32::INFINITY, f32::min);

    println!("outcome        {outcome}");
    println!("steps          {done} in {wall:.2} s ({mlups:.1} MLUPS)");
    println!(
        "memory         {:.1} MB ({:.1} B per cell)",
        bytes as f64 / 1e6,
        bytes as f64 / cells as f64
    );
    println!("mass drift     {mass_drift:.3e} (relative)");
    println!("max speed      {:.4} (lattice)", world.lbm.max_speed());
    println!("centre line    min u/U = {umin:.4} on the vertical centre line");
    println!("stage          seconds   share");
    for (stage, secs, _) in world.timers.rows() {
        println!(
            "{:<14} {secs:>8.3} {:>6.1}%",
            stage.name(),
            100.0 * world.timers.share(stage)
        );
    }
    if let Some(dir) = out {
        let stages = Json::Obj(
            Stage::LBM
                .iter()
                .map(|&s| (s.name().to_string(), Json::from(world.timers.seconds(s))))
                .collect(),
        );
        let summary = Json::obj()
            .with("scene", "cavity")
            .with("solver", "lbm")
            .with("cells", cells)
            .with("steps", done)
            .with("threads", world.par().thread_count())
            .with("wall_seconds", wall)
            .with("mlups", mlups)
            .with("bytes_allocated", bytes)
            .with("bytes_per_cell", bytes as f64 / cells as f64)
            .with("stages", stages)
            .with("control_share", 0.0)
            .with("mass_drift", mass_drift)
            .with("outcome", outcome.as_str());
        let path = dir.join("summary.json");
        std::fs::write(&path, format!("{summary}\n")).with_context(|| format!("cannot write {}", path.display()))?;
        println!("wrote          {}", path.display());
    }
    if outcome != "completed" {
        bail!("{outcome}");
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

    fn update(&mut self, step: u64, sim_time: f64, cells: usize) {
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
        let mlups = cells as f64 * step as f64 / el.max(1e-9) / 1e6;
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
