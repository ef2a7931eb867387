//! The progress line of long runs.

use std::io::{IsTerminal, Write};
use std::time::Instant;

/// One-line progress on stderr: a bar on a terminal, a line every 10 % otherwise.
pub struct Progress {
    total: u64,
    start: Instant,
    last: Instant,
    tty: bool,
    next_pct: u64,
}

impl Progress {
    pub fn new(total: u64) -> Self {
        let now = Instant::now();
        Self {
            total: total.max(1),
            start: now,
            last: now,
            tty: std::io::stderr().is_terminal(),
            next_pct: 10,
        }
    }

    pub fn update(&mut self, step: u64, sim_time: f64, cell_updates: u64) {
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

    pub fn finish(&self) {
        if self.tty {
            eprintln!();
        }
    }
}
