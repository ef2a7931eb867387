//! The orchestrator. [`World::step`] reads like the algorithm of one time
//! step; each stage is timed ([`crate::metrics::StageTimers`]):
//!
//! 0. **free surface** (scenes with one) — mass exchange, reconstruction,
//!    conversions (`lbm::free_surface`);
//! 1. **stream + collide** — the fluid sweep (paper eq. 3 with the force of eq. 8);
//! 2. **control** (scenes with control particles) — every `interval` steps,
//!    right after the sweep (which then also wrote the density and velocity it
//!    collided with), the control forces of paper eqs. 4–9 rasterized into the
//!    force field (`control::lbm`), acting from the next step's sweep on; a
//!    scene without control sets has no such stage;
//! 3. **boundaries** — walls, moving walls, periodic ghosts, inlets/outlets;
//! 4. **stability check** — every `check_interval` steps, stop on the first
//!    non-finite value or a lattice speed past the stable range.

use crate::control::LbmControl;
use crate::lbm::LbmSolver;
use crate::metrics::{Stage, StageTimers};
use crate::par::Par;
use thiserror::Error;

/// Lattice speed past which results are no longer meaningful (the lattice
/// speed of sound is 1/√3 ≈ 0.577; errors grow as u²).
pub const MAX_LATTICE_SPEED: f32 = 0.35;

/// Why a run stopped early.
#[derive(Debug, Error, PartialEq)]
pub enum Unstable {
    #[error(
        "non-finite value in cell {cell:?} at step {step}: the run diverged; lower the flow speed (lid/inflow \
         velocity or `dt`), raise `tau` (viscosity) or turn LES on"
    )]
    NonFinite { step: u64, cell: [usize; 3] },
    #[error(
        "lattice speed {speed:.3} at step {step} exceeds {limit}: results are no longer meaningful; lower the flow \
         speed or `dt`, or raise the resolution"
    )]
    TooFast { step: u64, speed: f32, limit: f32 },
}

/// A simulation and the resources it runs with.
pub struct World {
    pub lbm: LbmSolver,
    /// Control particles, when the scene has any.
    pub control: Option<LbmControl>,
    par: Par,
    pub timers: StageTimers,
    /// Steps between stability checks (0: never).
    pub check_interval: u64,
}

impl World {
    pub fn new(lbm: LbmSolver, par: Par) -> Self {
        Self {
            lbm,
            control: None,
            par,
            timers: StageTimers::default(),
            check_interval: 100,
        }
    }

    /// One time step.
    ///
    /// # Errors
    /// [`Unstable`] when the stability check finds a diverged or meaningless state;
    /// the state is then not to be written out.
    pub fn step(&mut self) -> Result<(), Unstable> {
        let (lbm, par, timers) = (&mut self.lbm, &self.par, &mut self.timers);
        if lbm.free_surface().is_some() {
            timers.time(Stage::FreeSurface, || lbm.move_surface(par));
        }
        match &mut self.control {
            // the sweep of an update step also writes the density and velocity
            // it collided with, and the update samples those (its forces act
            // from the next sweep on)
            Some(control) if control.due(lbm.time()) => {
                timers.time(Stage::StreamCollide, || {
                    lbm.stream_collide_with_moments(par, control.swept_mut())
                });
                timers.time(Stage::Control, || control.update_swept(lbm, par));
            }
            _ => timers.time(Stage::StreamCollide, || lbm.stream_collide(par)),
        }
        timers.time(Stage::Boundaries, || lbm.complete_boundaries(par));
        if self.check_interval > 0 && lbm.time() % self.check_interval == 0 {
            timers.time(Stage::StabilityCheck, || check_with(lbm, par))?;
        }
        Ok(())
    }

    /// Add control particles (the lattice must have been built with a force field).
    pub fn with_control(mut self, control: LbmControl) -> Self {
        self.control = Some(control);
        self
    }

    pub fn par(&self) -> &Par {
        &self.par
    }
}

/// Scan the fluid state in one parallel pass; see [`Unstable`].
pub fn check_with(lbm: &LbmSolver, par: &Par) -> Result<(), Unstable> {
    let (speed, bad) = lbm.scan(par);
    if let Some(cell) = bad {
        return Err(Unstable::NonFinite { step: lbm.time(), cell });
    }
    if speed > MAX_LATTICE_SPEED {
        return Err(Unstable::TooFast {
            step: lbm.time(),
            speed,
            limit: MAX_LATTICE_SPEED,
        });
    }
    Ok(())
}

/// Scan the fluid state on the calling thread; see [`Unstable`].
pub fn check(lbm: &LbmSolver) -> Result<(), Unstable> {
    check_with(lbm, &Par::Seq)
}
