//! Pressure solvers behind one small trait, [`PressureSolver`].
//!
//! The step of [`SphSolver`](super::SphSolver) calls a solver at two points:
//!
//! 1. [`PressureSolver::before_forces`], after densities and pair gradients
//!    (DFSPH: the factor α and the divergence-free solve);
//! 2. [`PressureSolver::pressure`], after the non-pressure forces have been
//!    applied (`v* = v + dt a`): correct `v*` so that the positions
//!    `x + dt v` keep the rest density.
//!
//! The solver type is a generic parameter of the step, so its loops are
//! monomorphised: there is no dynamic dispatch inside a particle loop.
//!
//! | solver | file | pressure |
//! |---|---|---|
//! | [`StateEquation<Muller>`] | `state_equation.rs` | Müller et al. 2003: `p = k (ρ − ρ0)` |
//! | [`StateEquation<Tait>`] (WCSPH) | `state_equation.rs` | Becker & Teschner 2007: `p = B ((ρ/ρ0)^γ − 1)` |
//! | [`Dfsph`] | `dfsph.rs` | Bender & Koschier 2015: divergence-free + constant-density solves |

mod dfsph;
pub mod jacobi;
mod state_equation;
mod wall_rows;

pub use dfsph::{Dfsph, DfsphConfig};
pub use state_equation::{Eos, Muller, StateEquation, Tait};

use super::neighbours::NeighbourLists;
use super::particles::{Attr, Particles};
use super::wall_pairs::WallPairs;
use crate::par::Par;

/// What a solver sees of one step.
pub struct SolveCtx<'a> {
    pub lists: &'a NeighbourLists,
    /// Rest density ρ0.
    pub rho0: f32,
    /// Fluid particle volume V = m / ρ0.
    pub volume: f32,
    /// Support radius.
    pub radius: f32,
    /// This step's time step (known in [`PressureSolver::pressure`]; the
    /// previous step's in [`PressureSolver::before_forces`]).
    pub dt: f32,
    pub par: &'a Par,
    /// The fluid–wall pairs both ways, when the solver asked for them
    /// ([`PressureSolver::wall_pairs`]) and there are walls.
    pub walls: Option<&'a WallPairs>,
}

/// What a solve did.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct SolveStats {
    /// Iterations of the (constant-density) pressure solve.
    pub iterations: u32,
    /// Mean predicted compression after the solve, `⟨max(ρ*/ρ0 − 1, 0)⟩`.
    pub density_error: f64,
    /// Iterations of the divergence solve (DFSPH).
    pub divergence_iterations: u32,
    /// Mean predicted divergence × dt after the divergence solve (DFSPH).
    pub divergence_error: f64,
}

/// A pressure solver; see the module docs for when each method runs.
pub trait PressureSolver: Send {
    /// Short name for summaries.
    fn name(&self) -> &'static str;
    /// Particle attributes the solver needs allocated.
    fn attrs(&self) -> &'static [Attr];
    /// After densities; before non-pressure forces. Default: nothing.
    fn before_forces(&mut self, _p: &mut Particles, _ctx: &SolveCtx<'_>, _stats: &mut SolveStats) {}
    /// Correct the velocities `v*` for pressure over `ctx.dt`.
    fn pressure(&mut self, p: &mut Particles, ctx: &SolveCtx<'_>, stats: &mut SolveStats);
    /// Pressure of every particle into `out` (Pa).
    fn pressure_field(&self, p: &Particles, rho0: f32, out: &mut Vec<f32>);
    /// Whether the solver needs [`SolveCtx::walls`] (wall samples with a
    /// pressure of their own). Default: no.
    fn wall_pairs(&self) -> bool {
        false
    }
    /// Pressure of each of the `n` wall samples into `out` (Pa). Default: 0
    /// (Akinci's one-sided term: walls carry no pressure of their own).
    fn wall_pressure_field(&self, n: usize, _rho0: f32, out: &mut Vec<f32>) {
        out.clear();
        out.resize(n, 0.0);
    }
    /// What the solver carries from one step to the next outside the particle
    /// planes (warm starts, the last time step), into `out` for a checkpoint.
    /// Default: nothing.
    fn carried(&self, out: &mut Vec<f32>) {
        out.clear();
    }
    /// Take back what [`carried`](Self::carried) gave.
    ///
    /// # Errors
    /// A message when `values` is not what this solver gives (nothing changes then).
    fn restore_carried(&mut self, values: &[f32]) -> Result<(), String> {
        if values.is_empty() {
            Ok(())
        } else {
            Err(format!(
                "the checkpoint carries {} values of pressure-solver state; the {} solver keeps none",
                values.len(),
                self.name()
            ))
        }
    }
}
