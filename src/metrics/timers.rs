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
}
