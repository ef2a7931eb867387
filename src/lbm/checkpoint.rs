//! The solver's state between two steps, to save and restore a run exactly.
//!
//! [`LbmSolver::state`] borrows everything a continued run reads that the
//! scene does not fix: the 19 distribution planes as stored (with the AA
//! pattern, the meaning of a slot depends on the parity of the step count, so
//! the step is part of the state), the flag of every padded cell, the
//! free-surface mass and fill planes and counters, and the per-cell force
//! field (control forces are held in it between updates).
//! [`LbmSolver::restore`] writes such a state into a solver built from the
//! same scene: the boundary lists of that build are kept (they depend on the
//! scene's walls, which a restore checks are unchanged), the sweep's fluid
//! runs and the interface list are rebuilt from the flags. Stepping on from
//! a restored state gives, bit for bit, what the saved run would have given.
//!
//! ```
//! use detailflow::lbm::{LbmConfig, LbmSolver};
//! use detailflow::par::Par;
//!
//! let mut a = LbmSolver::new(LbmConfig::periodic([8, 6, 4], 0.8)).unwrap();
//! a.initialise(|x, _, _| (1.0, [0.01 * x as f32, 0.0, 0.0]));
//! for _ in 0..3 { a.step(&Par::Seq); }
//! let mut b = LbmSolver::new(LbmConfig::periodic([8, 6, 4], 0.8)).unwrap();
//! b.restore(&a.state()).unwrap();
//! a.step(&Par::Seq);
//! b.step(&Par::Seq);
//! assert_eq!(a.lattice().raw(), b.lattice().raw());
//! ```

use super::d3q19::Q;
use super::lattice::cell;
use super::solver::LbmSolver;
use super::stream::Sweep;
use thiserror::Error;

/// Free-surface counters carried across a restore (they enter the run summary only).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct SurfaceCounters {
    pub lost: f64,
    pub redistributed: f64,
    pub conversions: u64,
}

/// A solver state, borrowed: what [`LbmSolver::state`] gives and [`LbmSolver::restore`] takes.
#[derive(Clone, Copy, Debug)]
pub struct SolverState<'a> {
    /// Steps since initialisation (its parity fixes the AA slot of each population).
    pub step: u64,
    /// The distribution planes as stored: `Q × stride` floats, plane `i` at `i · stride`.
    pub df: &'a [f32],
    /// One flag per padded cell.
    pub flags: &'a [u8],
    /// Free-surface mass and fill per padded cell, with a free surface.
    pub mass: Option<&'a [f32]>,
    pub fill: Option<&'a [f32]>,
    pub surface: SurfaceCounters,
    /// The per-cell force field (padded cells), when the solver has one.
    pub force: Option<[&'a [f32]; 3]>,
}

/// Why a state does not fit a solver.
#[derive(Debug, Error, PartialEq)]
pub enum RestoreError {
    #[error("the saved {part} holds {found} values, this lattice needs {expected}: the state is of another lattice")]
    Size {
        part: &'static str,
        found: usize,
        expected: usize,
    },
    #[error(
        "the saved state {saved} {part}, this scene {scene} one: the state is of another scene set-up \
         (free surface or control sets changed)"
    )]
    Presence {
        part: &'static str,
        saved: &'static str,
        scene: &'static str,
    },
    #[error(
        "cell {cell:?} (padded coordinates) has flag {saved:#04x} in the saved state but {scene:#04x} in this \
         scene: walls, inflows or outflows changed, so the state is of another scene"
    )]
    Boundary { cell: [usize; 3], saved: u8, scene: u8 },
}

fn has(b: bool) -> &'static str {
    if b {
        "has"
    } else {
        "has no"
    }
}

impl LbmSolver {
    /// The state between steps (see the module docs).
    pub fn state(&self) -> SolverState<'_> {
        let fs = self.free_surface.as_ref();
        SolverState {
            step: self.time,
            df: self.lattice.raw(),
            flags: &self.lattice.flags,
            mass: fs.map(|f| f.mass.as_slice()),
            fill: fs.map(|f| f.phi.as_slice()),
            surface: fs.map_or(SurfaceCounters::default(), |f| SurfaceCounters {
                lost: f.lost,
                redistributed: f.redistributed,
                conversions: f.conversions,
            }),
            force: self
                .force_field
                .as_ref()
                .map(|[x, y, z]| [x.as_slice(), y.as_slice(), z.as_slice()]),
        }
    }

    /// Continue from `state`, saved from a solver built the same way (same scene).
    ///
    /// # Errors
    /// [`RestoreError`] when the state does not fit this solver: other sizes, a free surface
    /// or force field present in one and not the other, or a boundary cell that differs.
    /// Nothing is changed then.
    pub fn restore(&mut self, state: &SolverState) -> Result<(), RestoreError> {
        let size = |part, found: usize, expected: usize| {
            if found == expected {
                Ok(())
            } else {
                Err(RestoreError::Size { part, found, expected })
            }
        };
        let cells = self.lattice.dims.padded_cells();
        size("distributions", state.df.len(), Q * self.lattice.stride())?;
        size("flags", state.flags.len(), cells)?;
        let fs = self.free_surface.is_some();
        if state.mass.is_some() != fs || state.fill.is_some() != fs {
            return Err(RestoreError::Presence {
                part: "free surface",
                saved: has(state.mass.is_some()),
                scene: has(fs),
            });
        }
        if state.force.is_some() != self.force_field.is_some() {
            return Err(RestoreError::Presence {
                part: "force field",
                saved: has(state.force.is_some()),
                scene: has(self.force_field.is_some()),
            });
        }
        for p in [state.mass, state.fill].into_iter().flatten() {
            size("free-surface plane", p.len(), cells)?;
        }
        for p in state.force.into_iter().flatten() {
            size("force plane", p.len(), cells)?;
        }
        // Boundary lists stay those of this build: every non-open cell must be the same.
        let flags = &self.lattice.flags;
        for (idx, (&saved, &scene)) in state.flags.iter().zip(flags).enumerate() {
            let open = |f: u8| cell::is_open(cell::kind(f));
            // an open cell may have become liquid or gas; any other cell must be unchanged
            let differs = if open(scene) { !open(saved) } else { saved != scene };
            if differs {
                return Err(RestoreError::Boundary {
                    cell: self.lattice.dims.coords(idx),
                    saved,
                    scene,
                });
            }
        }
        self.lattice.raw_mut().copy_from_slice(state.df);
        self.lattice.flags.copy_from_slice(state.flags);
        if let (Some(f), Some(mass), Some(fill)) = (self.free_surface.as_mut(), state.mass, state.fill) {
            f.mass.as_mut_slice().copy_from_slice(mass);
            f.phi.as_mut_slice().copy_from_slice(fill);
            f.lost = state.surface.lost;
            f.redistributed = state.surface.redistributed;
            f.conversions = state.surface.conversions;
            f.collect_interface(&self.lattice);
        }
        if let (Some(ff), Some(src)) = (self.force_field.as_mut(), state.force) {
            for (d, s) in ff.iter_mut().zip(src) {
                d.as_mut_slice().copy_from_slice(s);
            }
        }
        self.time = state.step;
        // the inflow/outflow counts start again unless restored too (`restore_open_counts`)
        self.bounds.clear_open_counts();
        self.open_counts_from_start = state.step == 0;
        self.sweep = Sweep::build(&self.lattice, &self.velocities);
        Ok(())
    }
}
