//! Cost of `DfsphConfig::wall_pressure` on the bench's dam break
//! (`sph_dfsph_dam_break`: 16 000 fluid + 33 024 wall particles, dt 2 ms,
//! 300 steps): the scene with the option off and with it on, stepped in one
//! process, alternating blocks of steps so both see the same load from
//! other jobs. Each round starts both from the initial state and runs the
//! bench's 300 steps. Prints per round and configuration the ms per step
//! (wall time, and the process's CPU time), M fluid-particle-steps/s, the
//! density and pressure stages per step (the density stage builds the wall
//! pairs too), iterations per step and the density errors the bench reports;
//! then the median and range over the blocks of the on / off time ratio of
//! blocks run back to back (the figure least disturbed by other jobs).
//!
//! `cargo run --release --example wall_pressure_cost -- [THREADS ...] [--rounds R] [--quick]`
//! (default threads 1 2, 3 rounds).

use detailflow::bench::sph::dam_break_scene_with;
use detailflow::metrics::Stage;
use detailflow::par::Par;
use detailflow::sph::DfsphConfig;
use std::time::Instant;

const BLOCK: usize = 25;

#[derive(Default, Clone)]
struct Tally {
    secs: f64,
    /// Wall time of each block.
    blocks: Vec<f64>,
    /// Process CPU time (user + system, all threads).
    cpu: f64,
    density: f64,
    pressure: f64,
    iters: u64,
    div_iters: u64,
    worst_pred: f64,
    worst_act: f64,
    sum_act: f64,
}

fn main() -> anyhow::Result<()> {
    let mut threads = Vec::new();
    let (mut rounds, mut quick) = (3usize, false);
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        match a.as_str() {
            "--rounds" => rounds = args.next().and_then(|r| r.parse().ok()).unwrap_or(rounds),
            "--quick" => quick = true,
            t => threads.push(t.parse::<usize>()?),
        }
    }
    if threads.is_empty() {
        threads = vec![1, 2];
    }
    let steps = if quick { 60 } else { 300 };
    let configs = [
        ("off", DfsphConfig::default()),
        (
            "on ",
            DfsphConfig {
                wall_pressure: true,
                ..DfsphConfig::default()
            },
        ),
    ];
    println!("dam break, {steps} steps, blocks of {BLOCK} alternated (off, on)");
    for round in 0..rounds {
        for &t in &threads {
            let par = Par::threads(t)?;
            let mut solvers = configs
                .iter()
                .map(|(_, c)| dam_break_scene_with(quick, *c, &par))
                .collect::<anyhow::Result<Vec<_>>>()?;
            let n = solvers[0].particles().len();
            let mut tally = [Tally::default(), Tally::default()];
            par.install(|| -> anyhow::Result<()> {
                let mut done = 0;
                while done < steps {
                    let m = BLOCK.min(steps - done);
                    for (sph, tl) in solvers.iter_mut().zip(&mut tally) {
                        let (d0, p0) = (
                            sph.timers.seconds(Stage::SphDensity),
                            sph.timers.seconds(Stage::SphPressure),
                        );
                        let (t0, c0) = (Instant::now(), cpu_seconds());
                        for _ in 0..m {
                            let r = sph.step(&par)?;
                            tl.worst_pred = tl.worst_pred.max(r.solve.density_error);
                            tl.worst_act = tl.worst_act.max(r.density_error);
                            tl.sum_act += r.density_error;
                            tl.iters += r.solve.iterations as u64;
                            tl.div_iters += r.solve.divergence_iterations as u64;
                        }
                        let b = t0.elapsed().as_secs_f64();
                        tl.secs += b;
                        tl.blocks.push(b);
                        tl.cpu += cpu_seconds() - c0;
                        tl.density += sph.timers.seconds(Stage::SphDensity) - d0;
                        tl.pressure += sph.timers.seconds(Stage::SphPressure) - p0;
                    }
                    done += m;
                }
                Ok(())
            })?;
            for ((name, _), tl) in configs.iter().zip(&tally) {
                let s = steps as f64;
                println!(
                    "round {round} {t} thread(s) wall_pressure {name}: {:.2} ms/step (CPU {:.2}), {:.3} M particle-steps/s, \
                     density {:.2} ms, pressure {:.2} ms, {:.2} + {:.2} iterations/step, \
                     density error {:.4}% (actual max {:.4}%, mean {:.4}%)",
                    1e3 * tl.secs / s,
                    1e3 * tl.cpu / s,
                    n as f64 * s / tl.secs / 1e6,
                    1e3 * tl.density / s,
                    1e3 * tl.pressure / s,
                    tl.iters as f64 / s,
                    tl.div_iters as f64 / s,
                    100.0 * tl.worst_pred,
                    100.0 * tl.worst_act,
                    100.0 * tl.sum_act / s,
                );
            }
            // blocks run back to back see the same load from other jobs
            let mut r: Vec<f64> = tally[1]
                .blocks
                .iter()
                .zip(&tally[0].blocks)
                .map(|(on, off)| on / off)
                .collect();
            r.sort_by(f64::total_cmp);
            println!(
                "round {round} {t} thread(s): on / off per block of {BLOCK} steps: median {:.3} (range {:.3}–{:.3})",
                r[r.len() / 2],
                r[0],
                r[r.len() - 1]
            );
        }
    }
    Ok(())
}

/// User + system CPU time of this process so far (Linux `/proc/self/stat`,
/// in clock ticks of 10 ms; 0 elsewhere).
fn cpu_seconds() -> f64 {
    let Ok(stat) = std::fs::read_to_string("/proc/self/stat") else {
        return 0.0;
    };
    // fields after the command name (which ends with the last ')'): state is
    // field 3, utime 14, stime 15
    let rest = stat.rsplit_once(')').map_or("", |(_, r)| r);
    let f: Vec<&str> = rest.split_whitespace().collect();
    let tick = |i: usize| f.get(i).and_then(|v| v.parse::<f64>().ok()).unwrap_or(0.0);
    (tick(11) + tick(12)) / 100.0
}
