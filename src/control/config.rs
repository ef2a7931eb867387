//! Settings of the control layer for one run, and what it measured.

use super::error::ControlError;
use super::forces::ControlMode;

/// The smallest kernel radius (cells) at which `node_spacing = 0` puts the
/// raster on nodes two cells apart: there the interpolation error of the
/// kernel is at most `(19.2/16)²` = 1.44 times the 1.6 % measured at the
/// paper's h = 19.2.
pub const AUTO_NODES_FROM_H: f32 = 16.0;

/// The same for a set that attracts or repels (`w_a ≠ 0`): its pull turns
/// direction within a cell next to each particle, which the nodes smooth
/// (`tests/control_nodes_edges.rs`: at h = 16 an attraction-only sphere is
/// off by 1.9 % rms, 2.4 % of the cells by more than 5 %; at this radius it
/// meets the bounds of the velocity sets).
pub const AUTO_NODES_ATTRACTING_FROM_H: f32 = 24.0;

/// The radius from which `node_spacing = 0` lets a set of attraction
/// strength `w_a` go on nodes.
pub(crate) fn auto_nodes_from_h(w_a: f32) -> f32 {
    if w_a != 0.0 {
        AUTO_NODES_ATTRACTING_FROM_H
    } else {
        AUTO_NODES_FROM_H
    }
}

/// How and how often control forces are applied.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ControlConfig {
    pub mode: ControlMode,
    /// Steps between force updates (paper §4: 32 LBM steps, the lattice
    /// holding its forces in between; SPH every 4 steps by default, each
    /// update adding the change over its interval at once: on
    /// `data/scenes/target_shape.toml` that covers the target as every step
    /// does within 0.5 points in less wall time, `report accuracy --case
    /// control_interval`).
    pub interval: u64,
    /// Fade gravity by `1 − min(1, χ)` inside attraction zones (as the
    /// paper's authors did), so a target can hold fluid up.
    pub fade_gravity: bool,
    /// Terminal speed of the attraction: it accelerates fluid towards the
    /// control particles only while the fluid's speed along the pull is
    /// below this (solver units; LBM default 0.1 cells/step, well inside the
    /// stable range; SPH default 1 m/s).
    pub attraction_speed: f32,
    /// Measure coverage and high-pass energy at each update.
    pub measure: bool,
    /// LBM raster: skip the blocks and rows no kernel reaches (always on in
    /// runs; off only to measure what it saves, `bench --case control_raster`).
    pub early_reject: bool,
    /// LBM raster: liquid rows the sampler prefetches ahead of the one it
    /// reads (0: none). A memory hint only: results do not depend on it.
    pub prefetch_rows: usize,
    /// LBM raster: cells between the nodes the kernel is interpolated from
    /// inside each block (`raster::nodes`). 1 evaluates it at every cell (the
    /// paper's raster, exact); 2 at nodes two cells apart, with up to 4 times
    /// fewer kernel evaluations, for an error that falls as `1/h²` (measured on
    /// the paper's T-junction, h = 19.2: 1.6 % of the largest control force
    /// at worst, 0.5 % rms; `bench --case control_lbm` measures it each run;
    /// at h = 16 an attraction-only set is off by 1.9 % rms and up to 30 % in
    /// cells next to a particle, `tests/control_nodes_edges.rs`). 2 is taken
    /// at any radius when asked for (h = 5: 3.5 % rms). 0 (the default)
    /// chooses 2 when there are sets and every set's radius (active or not)
    /// is at least [`AUTO_NODES_FROM_H`] cells ([`AUTO_NODES_ATTRACTING_FROM_H`]
    /// for a set with `w_a ≠ 0`), else 1.
    pub node_spacing: usize,
}

impl ControlConfig {
    /// Defaults for the lattice (lattice units).
    pub fn lbm() -> Self {
        Self {
            mode: ControlMode::DetailPreserving,
            interval: 32,
            fade_gravity: false,
            attraction_speed: 0.1,
            measure: true,
            early_reject: true,
            prefetch_rows: 4,
            node_spacing: 0,
        }
    }

    /// Defaults for SPH (SI units).
    pub fn sph() -> Self {
        Self {
            interval: 4,
            attraction_speed: 1.0,
            ..Self::lbm()
        }
    }

    /// Gravity is faded inside attraction zones: asked for, and control on
    /// (with mode off the run is the uncontrolled one, gravity included).
    pub fn fades_gravity(&self) -> bool {
        self.fade_gravity && self.mode != ControlMode::Off
    }

    /// # Errors
    /// [`ControlError::Config`] naming the value and the accepted range.
    pub fn validate(&self) -> Result<(), ControlError> {
        if self.interval == 0 {
            return Err(ControlError::Config(
                "interval = 0: forces need updating at least every step (interval ≥ 1)".into(),
            ));
        }
        if !(self.attraction_speed > 0.0 && self.attraction_speed.is_finite()) {
            return Err(ControlError::Config(format!(
                "attraction_speed = {} must be positive and finite",
                self.attraction_speed
            )));
        }
        if self.node_spacing > 2 {
            return Err(ControlError::Config(format!(
                "node_spacing = {}: the raster takes 0 (chosen from the radii), 1 (every cell) or 2",
                self.node_spacing
            )));
        }
        Ok(())
    }
}

/// Per-run measurements of the control layer (issue: run summary).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ControlStats {
    /// Force updates done.
    pub updates: u64,
    /// Active control particles at the last update.
    pub particles: usize,
    /// Share of active control particles with α_i < 0.1 (well covered) at the last update.
    pub covered_share: f64,
    /// Mean coverage `1 − α_i` over the active control particles at the last update.
    pub mean_coverage: f64,
    /// High-pass kinetic energy `½ Σ V_e |v − ṽ_f|²` inside the controlled
    /// region (elements with χ > 0) at the last update, and its mean over
    /// updates; on particles with the rest volume `V_e = m/ρ₀` (the
    /// mass-weighted energy over `ρ₀`), unlike the coverage's `m/ρ_e`.
    pub high_pass_energy: f64,
    pub high_pass_energy_mean: f64,
    /// Elements inside the controlled region at the last update.
    pub controlled_elements: usize,
    /// Lattice blocks (LBM) the raster visited at the last update, of all blocks.
    pub blocks_visited: usize,
    pub blocks_total: usize,
    /// Seconds spent per phase over all updates: evaluate + bin, sample,
    /// gather, scatter (LBM); SPH binned: evaluate + bin, tile sort, gather +
    /// scatter, combine + apply; SPH pairwise: —, evaluate + gather, scatter,
    /// apply.
    pub phase_seconds: [f64; 4],
}
