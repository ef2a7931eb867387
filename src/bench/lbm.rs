//! `lbm_fluid`: fused stream–collide on a periodic box (fluid-only fast path,
//! BGK, no force), against the memory roofline measured in the same run.

use super::membw::{self, Buffers};
use crate::io::json::Json;
use crate::lbm::{LbmConfig, LbmSolver};
use crate::metrics::{Stage, StageTimers};
use crate::par::Par;
use std::time::Instant;

/// Bytes moved per cell update by the in-place AA sweep in f32: 19 reads + 19 writes.
pub const BYTES_PER_CELL_UPDATE: usize = 19 * 4 * 2;

/// Edge of the benchmark cube: 256³ cells hold 1.27 GB of distributions
/// (past the 480 MiB L3); `quick` uses 64³ (in cache, indicative only).
pub fn edge(quick: bool) -> usize {
    if quick {
        64
    } else {
        256
    }
}

/// Run the case for each thread count.
///
/// # Errors
/// A failure to build a thread pool or the lattice.
pub fn fluid(quick: bool, threads: &[usize], log: &mut dyn FnMut(&str)) -> anyhow::Result<Vec<Json>> {
    let n = edge(quick);
    let mut solver = LbmSolver::new(LbmConfig::periodic([n, n, n], 0.6))?;
    // A gentle shear wave so the kernel works on non-trivial data.
    solver.initialise(|_, y, _| {
        (
            1.0,
            [0.05 * (y as f32 * std::f32::consts::TAU / n as f32).sin(), 0.0, 0.0],
        )
    });
    let cells = solver.fluid_cells();
    let lattice_bytes = solver.lattice().raw().len() * 4;
    let bw_bytes = if quick { 64 << 20 } else { 1 << 30 };
    log(&format!(
        "lbm_fluid: {n}^3 lattice ({:.2} GB of distributions), bandwidth buffers 2 x {} MiB",
        lattice_bytes as f64 / 1e9,
        bw_bytes >> 20
    ));
    let mut buffers = Buffers::new(bw_bytes);
    let min_time = if quick { 0.3 } else { 2.0 };
    let mut out = Vec::new();
    for &t in threads {
        let par = Par::threads(t)?;
        let bw = membw::measure(&mut buffers, &par, if quick { 3 } else { 5 });
        // warm-up: one even and one odd step
        solver.step(&par);
        solver.step(&par);
        let mut timers = StageTimers::default();
        let t0 = Instant::now();
        let mut steps = 0u64;
        while steps < 4 || t0.elapsed().as_secs_f64() < min_time {
            for _ in 0..2 {
                timers.time(Stage::StreamCollide, || solver.stream_collide(&par));
                timers.time(Stage::Boundaries, || solver.complete_boundaries(&par));
            }
            steps += 2;
        }
        let secs = t0.elapsed().as_secs_f64();
        let boundary_share = timers.share(Stage::Boundaries);
        let mlups = cells as f64 * steps as f64 / secs / 1e6;
        let roofline = mlups * 1e6 * BYTES_PER_CELL_UPDATE as f64 / (bw.best() * 1e9);
        log(&format!(
            "  {t} thread(s): {mlups:.1} MLUPS, memory {:.2} GB/s (copy {:.2}, update {:.2}) -> {:.1}% of roofline; \
             boundary passes {:.1}% of step time",
            bw.best(),
            bw.copy_gbs,
            bw.update_gbs,
            100.0 * roofline,
            100.0 * boundary_share
        ));
        out.push(
            Json::obj()
                .with("case", "lbm_fluid")
                .with("threads", t)
                .with("mlups", mlups)
                .with("bytes_per_cell", BYTES_PER_CELL_UPDATE)
                .with("bandwidth_gbs", bw.best())
                .with("roofline", roofline)
                .with("bandwidth_copy_gbs", bw.copy_gbs)
                .with("bandwidth_update_gbs", bw.update_gbs)
                .with("cells", cells)
                .with("lattice_bytes", lattice_bytes)
                .with("boundary_share", boundary_share)
                .with("steps", steps)
                .with("seconds", secs)
                .with("quick", quick),
        );
    }
    if solver.first_non_finite().is_some() {
        anyhow::bail!("lbm_fluid benchmark state diverged; figures are void");
    }
    Ok(out)
}

/// One alternated block of `steps` steps of the full tank, then of the dam
/// break (its stages timed into `timers`): `(full seconds, dam-break
/// seconds, liquid cell updates)`.
fn alternated_block(
    full: &mut LbmSolver,
    s: &mut LbmSolver,
    steps: usize,
    par: &Par,
    timers: &mut StageTimers,
) -> (f64, f64, u64) {
    let t0 = Instant::now();
    for _ in 0..steps {
        full.step(par);
    }
    let tf = t0.elapsed().as_secs_f64();
    let (t1, mut u) = (Instant::now(), 0u64);
    for _ in 0..steps {
        u += s.fluid_cells() as u64;
        timers.time(Stage::FreeSurface, || s.move_surface(par));
        timers.time(Stage::StreamCollide, || s.stream_collide(par));
        timers.time(Stage::Boundaries, || s.complete_boundaries(par));
    }
    (tf, t1.elapsed().as_secs_f64(), u)
}

/// `lbm_free_surface`: the 3D dam break on the free-surface LBM, MLUPS counted
/// per liquid (fluid + interface) cell, beside the fluid-only MLUPS of the same
/// tank completely full, measured in the same run.
///
/// The headline figures (`mlups`, `fluid_only_ratio`) time the collapsing
/// column at T = t √(2g/a) = 0.5. The run then goes on to T = 3, and blocks
/// at T = 1, 1.5, 2, 2.5 and 3 (each again alternated with the full tank)
/// give the cost as the surge spreads and the surface grows (`over_run_*`:
/// the six blocks together, `phases`: `[T, ratio, interface cells]` each), so
/// a batch run of the whole dam break can be costed, not only its first
/// moments.
///
/// # Errors
/// A failure to build a thread pool or the lattice.
pub fn free_surface(quick: bool, threads: &[usize], log: &mut dyn FnMut(&str)) -> anyhow::Result<Vec<Json>> {
    use crate::lbm::{Collision, Face, FreeSurfaceConfig, Phase};
    let a = if quick { 16 } else { 48 };
    let size = [4 * a, 5 * a / 2, 2 * a];
    let g = 0.0025 / a as f32;
    let cfg = LbmConfig {
        size,
        faces: [[Face::Wall; 2]; 3],
        collision: Collision::bgk(0.51).with_les(0.1),
        body_force: [0.0, -g, 0.0],
        force_field: false,
    };
    log(&format!(
        "lbm_free_surface: dam break {}x{}x{} cells, column {a} cells wide",
        size[0], size[1], size[2]
    ));
    let mut out = Vec::new();
    for &t in threads {
        let par = Par::threads(t)?;
        // fluid-only reference (the same tank, full) and the dam break, timed
        // in alternated rounds so that both see the same machine: a full tank
        // timed alone moved by ±30 % between runs on a shared machine
        let mut full = LbmSolver::new(cfg.clone())?;
        full.step(&par);
        full.step(&par);
        let mut s = LbmSolver::new(cfg.clone())?;
        s.enable_free_surface(FreeSurfaceConfig::default(), |x, y, _| {
            if x < a && y < 2 * a {
                Phase::Liquid
            } else {
                Phase::Gas
            }
        });
        // the dam break is timed after the column has started to fall
        let warm = (0.5 * (a as f32 / (2.0 * g)).sqrt()) as usize; // T = 0.5
        for _ in 0..warm {
            s.step(&par);
        }
        let mut timers = StageTimers::default();
        let (rounds, per_round) = if quick { (4, 10) } else { (5, 20) };
        let steps = rounds * per_round;
        let (mut full_secs, mut secs, mut updates) = (0.0f64, 0.0f64, 0u64);
        let mut ratios = Vec::with_capacity(rounds);
        for _ in 0..rounds {
            let (tf, ts, u) = alternated_block(&mut full, &mut s, per_round, &par, &mut timers);
            ratios.push((u as f64 / ts) / (full.fluid_cells() as f64 * per_round as f64 / tf));
            (full_secs, secs, updates) = (full_secs + tf, secs + ts, updates + u);
        }
        let fluid_mlups = full.fluid_cells() as f64 * steps as f64 / full_secs / 1e6;
        let mlups = updates as f64 / secs / 1e6;
        let (lo, hi) = ratios
            .iter()
            .fold((f64::INFINITY, 0.0f64), |(l, h), &r| (l.min(r), h.max(r)));
        let (liquid_cells, interface_cells) = (s.fluid_cells(), s.free_surface().map_or(0, |f| f.interface_cells()));
        log(&format!(
            "  {t} thread(s): {mlups:.1} MLUPS per liquid cell vs {fluid_mlups:.1} fluid-only ({:.0} %; {:.0}–{:.0} % over {rounds} alternated rounds); per step: surface {:.2} ms, sweep {:.2} ms, boundaries {:.2} ms; {liquid_cells} liquid, {interface_cells} interface cells",
            100.0 * mlups / fluid_mlups,
            100.0 * lo,
            100.0 * hi,
            1e3 * timers.seconds(Stage::FreeSurface) / steps as f64,
            1e3 * timers.seconds(Stage::StreamCollide) / steps as f64,
            1e3 * timers.seconds(Stage::Boundaries) / steps as f64,
        ));
        // The rest of the run: one block per phase, alternated with the full tank.
        let t_scale = (a as f32 / (2.0 * g)).sqrt();
        let full_rate = |cells: u64, secs: f64| cells as f64 / secs;
        let (mut run_full_secs, mut run_secs, mut run_updates) = (full_secs, secs, updates);
        let mut run_full_updates = full.fluid_cells() as u64 * steps as u64;
        let mut phases: Vec<Json> = vec![vec![0.5, mlups / fluid_mlups, interface_cells as f64].into()];
        for phase in [1.0f32, 1.5, 2.0, 2.5, 3.0] {
            while (s.time() as f32) < phase * t_scale {
                s.step(&par);
            }
            let (tf, ts, u) = alternated_block(&mut full, &mut s, per_round, &par, &mut StageTimers::default());
            let full_updates = full.fluid_cells() as u64 * per_round as u64;
            let ratio = full_rate(u, ts) / full_rate(full_updates, tf);
            let interface = s.free_surface().map_or(0, |f| f.interface_cells());
            log(&format!(
                "    T = {phase:.1}: {:.1} MLUPS per liquid cell, {:.0} % of the full tank; {} liquid, {interface} interface cells",
                u as f64 / ts / 1e6,
                100.0 * ratio,
                s.fluid_cells()
            ));
            phases.push(vec![phase as f64, ratio, interface as f64].into());
            run_full_secs += tf;
            run_secs += ts;
            run_updates += u;
            run_full_updates += full_updates;
        }
        // what each path allocates: the surface's mass and fill (8 B per cell) only in the dam break
        let (bytes, full_bytes) = (s.bytes_allocated(), full.bytes_allocated());
        drop(full);
        let over_run_mlups = run_updates as f64 / run_secs / 1e6;
        let over_run_ratio = full_rate(run_updates, run_secs) / full_rate(run_full_updates, run_full_secs);
        log(&format!(
            "    over the run (T = 0.5 … 3, the six blocks): {over_run_mlups:.1} MLUPS per liquid cell, {:.0} % of the full tank",
            100.0 * over_run_ratio
        ));
        log(&format!(
            "    allocated: {:.1} B per cell with the free surface, {:.1} B fluid-only",
            bytes as f64 / s.dims().cells() as f64,
            full_bytes as f64 / s.dims().cells() as f64
        ));
        out.push(
            Json::obj()
                .with("case", "lbm_free_surface")
                .with("threads", t)
                .with("mlups", mlups)
                .with("fluid_only_mlups", fluid_mlups)
                .with("fluid_only_ratio", mlups / fluid_mlups)
                .with("fluid_only_ratio_min", lo)
                .with("fluid_only_ratio_max", hi)
                .with("free_surface_share", timers.share(Stage::FreeSurface))
                .with("over_run_mlups", over_run_mlups)
                .with("over_run_ratio", over_run_ratio)
                .with("phases", phases)
                .with("liquid_cells", liquid_cells)
                .with("interface_cells", interface_cells)
                .with("cells", s.dims().cells())
                .with("bytes_per_cell", bytes as f64 / s.dims().cells() as f64)
                .with("fluid_only_bytes_per_cell", full_bytes as f64 / s.dims().cells() as f64)
                .with("steps", steps)
                .with("seconds", secs)
                .with("quick", quick),
        );
        if s.first_non_finite().is_some() {
            anyhow::bail!("lbm_free_surface benchmark state diverged; figures are void");
        }
    }
    Ok(out)
}
