//! `detailflow report accuracy`: every accuracy figure next to what it cost.
//!
//! For each validation case, each solver variant and a ladder of resolutions
//! (and, for SPH, of time-step factors) the case is run and its error against
//! the reference is recorded beside the wall time, the bytes the solver
//! allocated and the steps it took. Nothing is typed in: every figure of a
//! [`Row`] is measured by the run that produced it.
//!
//! | file | role |
//! |---|---|
//! | `cases.rs` | the case list, the plan (one [`Spec`] per run) and the runner |
//! | `poiseuille.rs` | body-force channel vs the analytic parabola (LBM BGK / TRT) |
//! | `taylor_green.rs` | Taylor–Green decay rate vs 2νk² (LBM BGK / TRT / BGK + LES) |
//! | `cavity.rs` | lid-driven cavity Re 100 vs Ghia et al. 1982 and vs the finest run (LBM TRT / BGK) |
//! | `hydrostatic.rs` | settled SPH tank: pressure vs ρg(H − y), mean compression (DFSPH, DFSPH with wall pressures / WCSPH / Müller) |
//! | `standing_wave.rs` | free-surface LBM standing wave period vs ω² = g k tanh(k h) |
//! | `dam_break.rs` | dam-break front vs Martin & Moyce 1952 (free-surface LBM, SPH DFSPH) |
//! | `control_interval.rs` | control forces updated every N steps vs every step (LBM T-junction, SPH block) |
//! | `pareto.rs` | points not dominated in both error and wall time |
//! | `table.rs` | observed orders of convergence, `accuracy.csv`, `accuracy.md` |
//! | `svg.rs` | the hand-written log–log plot of error against wall time |
//!
//! ```no_run
//! use detailflow::report::{run_accuracy, write_report, Options};
//!
//! let opts = Options { quick: true, threads: 2, cases: vec!["poiseuille".into()] };
//! let rows = run_accuracy(&opts, &mut |line| eprintln!("{line}")).unwrap();
//! write_report(std::path::Path::new("report"), &opts, &rows).unwrap();
//! ```

mod cases;
pub mod cavity;
pub mod control_interval;
pub mod dam_break;
pub mod hydrostatic;
pub mod pareto;
pub mod poiseuille;
pub mod standing_wave;
pub mod svg;
pub mod table;
pub mod taylor_green;

pub use cases::{Case, Measured, Spec};

use anyhow::Context;
use std::path::{Path, PathBuf};

/// What to run.
#[derive(Clone, Debug)]
pub struct Options {
    /// The small ladder (a few resolutions per variant; the whole report in well under two minutes on two cores).
    pub quick: bool,
    /// Worker threads of every run (1 runs on the calling thread).
    pub threads: usize,
    /// Case names to run ([`Case::NAMES`]); empty runs them all.
    pub cases: Vec<String>,
}

impl Default for Options {
    fn default() -> Self {
        Self {
            quick: false,
            threads: 2,
            cases: Vec::new(),
        }
    }
}

/// One measured run: a case, a solver variant, a rung of the ladder, its error and its cost.
#[derive(Clone, Debug, PartialEq)]
pub struct Row {
    /// Case name ([`Case::name`]).
    pub case: &'static str,
    /// Solver variant, e.g. `BGK`, `TRT`, `SPH DFSPH`.
    pub variant: &'static str,
    /// Cells (LBM) or particle spacings (SPH) across the case's reference length ([`Case::resolution_meaning`]).
    pub resolution: usize,
    /// Factor on the case's time-step limit (SPH); 1 for the LBM, whose time step follows from the resolution.
    pub dt_factor: f64,
    /// The case's error measure ([`Case::metric`]); NaN when the run stopped (see `note`).
    pub error: f64,
    /// Further named figures of the same run (a second error measure such as a mean density error, or the
    /// measured quantity itself).
    pub extra: Vec<(&'static str, f64)>,
    /// Observed order of convergence against the previous rung of the same variant (see [`table::fill_orders`]).
    pub order: Option<f64>,
    /// Wall time of the run in seconds: set-up, stepping and measuring.
    pub seconds: f64,
    /// Bytes allocated by the solver (`LbmSolver::bytes_allocated`, `SphSolver::bytes`) at the end of the run.
    pub bytes: usize,
    /// Time steps taken.
    pub steps: u64,
    /// Threads the run used.
    pub threads: usize,
    /// On the case's Pareto front of (wall time, error) over all its variants.
    pub pareto: bool,
    /// What went wrong or is worth knowing about this run; empty when nothing.
    pub note: String,
}

/// Unknown case name, with the known ones.
#[derive(Debug, thiserror::Error)]
#[error("unknown accuracy case `{0}`; known cases: {cases}", cases = Case::NAMES.join(", "))]
pub struct UnknownCase(pub String);

/// Run the selected cases' ladders; `log` receives one progress line per run.
///
/// A run that stops (divergence, instability) gives a row with a NaN error and the reason in its `note`; it does
/// not stop the report.
///
/// # Errors
/// An unknown case name (listing the known ones) or a failure to start worker threads.
pub fn run_accuracy(opts: &Options, log: &mut dyn FnMut(&str)) -> anyhow::Result<Vec<Row>> {
    let cases = select(&opts.cases)?;
    let par = crate::par::Par::threads(opts.threads.max(1)).context("cannot start worker threads")?;
    let mut rows = cases::run(&cases, opts.quick, &par, log);
    table::fill_orders(&mut rows);
    for case in &cases {
        let idx: Vec<usize> = (0..rows.len()).filter(|&i| rows[i].case == case.name()).collect();
        let pts: Vec<(f64, f64)> = idx.iter().map(|&i| (rows[i].seconds, rows[i].error)).collect();
        for (k, on) in pareto::front(&pts).into_iter().enumerate() {
            rows[idx[k]].pareto = on;
        }
    }
    Ok(rows)
}

/// The cases named (in the canonical order), or all of them for an empty list. Names may also be given as one
/// comma-separated string.
///
/// # Errors
/// [`UnknownCase`] for a name not in [`Case::NAMES`].
pub fn select(names: &[String]) -> Result<Vec<Case>, UnknownCase> {
    let mut wanted = Vec::new();
    for n in names.iter().flat_map(|n| n.split(',')).map(str::trim) {
        if n.is_empty() {
            continue;
        }
        wanted.push(Case::parse(n).ok_or_else(|| UnknownCase(n.to_string()))?);
    }
    if wanted.is_empty() {
        return Ok(Case::ALL.to_vec());
    }
    Ok(Case::ALL.into_iter().filter(|c| wanted.contains(c)).collect())
}

/// Write `accuracy.csv`, `accuracy.md` and one `CASE.svg` per case present in `rows` into `dir` (created if
/// missing). Returns the paths written.
///
/// # Errors
/// The folder cannot be created or a file cannot be written.
pub fn write_report(dir: &Path, opts: &Options, rows: &[Row]) -> anyhow::Result<Vec<PathBuf>> {
    std::fs::create_dir_all(dir).with_context(|| format!("cannot create output folder {}", dir.display()))?;
    let mut written = Vec::new();
    let mut put = |name: String, text: String| -> anyhow::Result<()> {
        let path = dir.join(name);
        std::fs::write(&path, text).with_context(|| format!("cannot write {}", path.display()))?;
        written.push(path);
        Ok(())
    };
    put("accuracy.csv".into(), table::csv(rows))?;
    put("accuracy.md".into(), table::markdown(rows, opts))?;
    for case in Case::ALL {
        let case_rows: Vec<&Row> = rows.iter().filter(|r| r.case == case.name()).collect();
        if !case_rows.is_empty() {
            put(format!("{}.svg", case.name()), svg::case_plot(case, &case_rows))?;
        }
    }
    Ok(written)
}
