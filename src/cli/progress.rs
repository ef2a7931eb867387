//! The progress line of long runs.

use std::io::{IsTerminal, Write};
use std::time::Instant;

/// One-line progress on stderr: a bar on a terminal, a line every 10 % otherwise.
/// The rate is the work count passed to [`update`](Self::update) per second
/// in millions, labelled `unit` (MLUPS for the lattice, M particle-steps/s for SPH).
pub struct Progress {
    total: u64,
    /// Progress by simulated time (runs with an adaptive step) instead of steps.
    duration: Option<f64>,
    unit: &'static str,
    start: Instant,
    last: Instant,
    tty: bool,
    next_pct: u64,
}

impl Progress {
    /// Progress over `total` steps, rate in MLUPS.
    pub fn new(total: u64) -> Self {
        let now = Instant::now();
        Self {
            total: total.max(1),
            duration: None,
            unit: "MLUPS",
            start: now,
            last: now,
            tty: std::io::stderr().is_terminal(),
            next_pct: 10,
        }
    }

    /// Progress over `duration` s of simulated time, rate labelled `unit`.
    pub fn timed(duration: f64, unit: &'static str) -> Self {
        Self {
            duration: Some(duration.max(1e-30)),
            unit,
            ..Self::new(1)
        }
    }

    pub fn update(&mut self, step: u64, sim_time: f64, cell_updates: u64) {
        let frac = match self.duration {
            Some(d) => (sim_time / d).clamp(0.0, 1.0),
            None => step as f64 / self.total as f64,
        };
        let pct = (frac * 100.0) as u64;
        let last = match self.duration {
            Some(_) => frac >= 1.0,
            None => step == self.total,
        };
        let now = Instant::now();
        let due = if self.tty {
            now.duration_since(self.last).as_secs_f64() > 0.2
        } else {
            pct >= self.next_pct
        };
        if !due && !last {
            return;
        }
        self.last = now;
        let el = now.duration_since(self.start).as_secs_f64();
        let eta = el / frac.max(1e-9) * (1.0 - frac);
        let rate = cell_updates as f64 / el.max(1e-9) / 1e6;
        let filled = (pct / 5) as usize;
        let bar = format!("[{}{}]", "#".repeat(filled), "-".repeat(20 - filled.min(20)));
        let steps = match self.duration {
            Some(_) => format!("{step}"),
            None => format!("{step}/{}", self.total),
        };
        let line = format!(
            "{bar} {pct:>3}% step {steps} t={sim_time:.3} s {rate:.2} {} ETA {eta:.0} s",
            self.unit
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

    pub fn finish(&self) {
        if self.tty {
            eprintln!();
        }
    }
}
