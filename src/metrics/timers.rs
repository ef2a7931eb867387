//! Wall-clock time per named stage of `World::step`.
//!
//! The stage table is a first-class output: the run summary and the
//! benchmarks report each stage's share, in particular the control-force
//! share the paper quotes (§4: 2–4 % for LBM, 14 % for SPH).

use std::time::{Duration, Instant};

/// The stages of one step, in the order they run.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Stage {
    /// Free-surface passes before the sweep.
    FreeSurface,
    /// Fused stream + collide sweep over fluid cells.
    StreamCollide,
    /// Boundary passes (walls, periodic ghosts, inlets/outlets).
    Boundaries,
    /// Stability scan for non-finite values.
    StabilityCheck,
    /// Control forces (paper §3): evaluate tracks, raster/gather, forces.
    Control,
    /// SPH: cell grid, reorder, neighbour lists.
    SphNeighbours,
    /// SPH: densities and per-pair kernel gradients.
    SphDensity,
    /// SPH: pressure solve (DFSPH: factor, divergence-free and constant-density solves).
    SphPressure,
    /// SPH: non-pressure forces, time step, XSPH.
    SphForces,
    /// SPH: position update.
    SphIntegrate,
    /// LBM: tracer particles advected with the lattice velocity (runs that record them).
    Tracers,
}

impl Stage {
    /// The stages of an LBM step.
    pub const LBM: [Stage; 6] = [
        Stage::FreeSurface,
        Stage::Control,
        Stage::StreamCollide,
        Stage::Boundaries,
        Stage::StabilityCheck,
        Stage::Tracers,
    ];
    /// The stages of an SPH step.
    pub const SPH: [Stage; 7] = [
        Stage::SphNeighbours,
        Stage::Control,
        Stage::SphDensity,
        Stage::SphPressure,
        Stage::SphForces,
        Stage::SphIntegrate,
        Stage::StabilityCheck,
    ];
    pub const ALL: [Stage; 11] = [
        Stage::FreeSurface,
        Stage::Control,
        Stage::StreamCollide,
        Stage::Boundaries,
        Stage::StabilityCheck,
        Stage::SphNeighbours,
        Stage::SphDensity,
        Stage::SphPressure,
        Stage::SphForces,
        Stage::SphIntegrate,
        Stage::Tracers,
    ];

    /// Stable name used in summaries and JSON.
    pub fn name(self) -> &'static str {
        match self {
            Stage::FreeSurface => "free_surface",
            Stage::StreamCollide => "stream_collide",
            Stage::Boundaries => "boundaries",
            Stage::StabilityCheck => "stability_check",
            Stage::Control => "control",
            Stage::SphNeighbours => "neighbours",
            Stage::SphDensity => "density",
            Stage::SphPressure => "pressure",
            Stage::SphForces => "forces",
            Stage::SphIntegrate => "integrate",
            Stage::Tracers => "tracers",
        }
    }
}

/// Accumulated time and call count per stage.
#[derive(Clone, Debug, Default)]
pub struct StageTimers {
    entries: Vec<(Stage, Duration, u64)>,
}

impl StageTimers {
    /// Run `f`, charging its wall time to `stage`.
    #[inline]
    pub fn time<R>(&mut self, stage: Stage, f: impl FnOnce() -> R) -> R {
        let t0 = Instant::now();
        let r = f();
        self.add(stage, t0.elapsed());
        r
    }

    /// Charge `d` to `stage`.
    pub fn add(&mut self, stage: Stage, d: Duration) {
        match self.entries.iter_mut().find(|e| e.0 == stage) {
            Some(e) => {
                e.1 += d;
                e.2 += 1;
            }
            None => self.entries.push((stage, d, 1)),
        }
    }

    /// Total time of all stages.
    pub fn total(&self) -> Duration {
        self.entries.iter().map(|e| e.1).sum()
    }

    /// Seconds spent in `stage`.
    pub fn seconds(&self, stage: Stage) -> f64 {
        self.entries
            .iter()
            .find(|e| e.0 == stage)
            .map_or(0.0, |e| e.1.as_secs_f64())
    }

    /// Share of the total time spent in `stage` (0 when nothing ran).
    pub fn share(&self, stage: Stage) -> f64 {
        let t = self.total().as_secs_f64();
        if t > 0.0 {
            self.seconds(stage) / t
        } else {
            0.0
        }
    }

    /// `(stage, seconds, calls)` for the stages that ran, in order of first use.
    pub fn rows(&self) -> impl Iterator<Item = (Stage, f64, u64)> + '_ {
        self.entries.iter().map(|e| (e.0, e.1.as_secs_f64(), e.2))
    }

    /// The stage table of the run summary: a heading line, then per stage that ran its name,
    /// seconds and share of the stages' total, in lines without a final newline. Each column is
    /// as wide as its widest entry, heading included (names left-aligned, numbers right-aligned
    /// under their headings), two spaces apart.
    pub fn table(&self) -> String {
        let mut cells = vec![["stage".to_string(), "seconds".into(), "share".into()]];
        for (stage, secs, _) in self.rows() {
            cells.push([
                stage.name().into(),
                format!("{secs:.3}"),
                format!("{:.1}%", 100.0 * self.share(stage)),
            ]);
        }
        let width = |c: usize| cells.iter().map(|r| r[c].len()).max().unwrap_or(0);
        let (w0, w1, w2) = (width(0), width(1), width(2));
        let lines: Vec<String> = cells
            .iter()
            .map(|[name, secs, share]| format!("{name:<w0$}  {secs:>w1$}  {share:>w2$}"))
            .collect();
        lines.join("\n")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shares_add_up() {
        let mut t = StageTimers::default();
        t.add(Stage::StreamCollide, Duration::from_millis(30));
        t.add(Stage::Boundaries, Duration::from_millis(10));
        t.add(Stage::StreamCollide, Duration::from_millis(60));
        assert!((t.share(Stage::StreamCollide) - 0.9).abs() < 1e-9);
        assert_eq!(t.share(Stage::StabilityCheck), 0.0);
        assert_eq!(t.rows().map(|r| r.2).sum::<u64>(), 3);
    }

    /// Every column of the stage table lines up for every stage name (`stability_check`, the
    /// longest, had pushed its row one column right) and for long times: the names left-aligned,
    /// the seconds and shares right-aligned under their headings.
    #[test]
    fn the_stage_table_lines_up() {
        let mut t = StageTimers::default();
        for (k, s) in Stage::ALL.into_iter().enumerate() {
            t.add(s, Duration::from_millis([3, 70_000, 123_456_789][k % 3]));
        }
        let table = t.table();
        let lines: Vec<&str> = table.lines().collect();
        assert_eq!(lines.len(), 1 + Stage::ALL.len(), "{table}");
        assert!(
            table.contains("stability_check ") && table.contains("123456.789"),
            "{table}"
        );
        // the byte after each field's last character
        let ends = |l: &str| -> Vec<usize> {
            let b = l.as_bytes();
            (1..=b.len())
                .filter(|&i| b[i - 1] != b' ' && (i == b.len() || b[i] == b' '))
                .collect()
        };
        let head = ends(lines[0]);
        for l in &lines {
            assert!(!l.starts_with(' ') && l.split_whitespace().count() == 3, "{table}");
            assert_eq!(ends(l)[1..], head[1..], "{table}");
        }
    }
}
