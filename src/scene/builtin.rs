//! Built-in scenes, runnable without a scene file.

use crate::lbm::{Collision, Face, LatticeUnits, LbmConfig, LbmSolver, Limits, PhysicalParams, UnitsError};

/// Names accepted by `detailflow run`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum BuiltinScene {
    /// Lid-driven cubic cavity (the default).
    Cavity,
}

impl BuiltinScene {
    pub const NAMES: [&'static str; 1] = ["cavity"];

    pub fn parse(name: &str) -> Option<Self> {
        match name {
            "cavity" => Some(BuiltinScene::Cavity),
            _ => None,
        }
    }
}

/// Lid-driven cavity: a closed box whose top (y = max) wall slides along +x.
///
/// Physical set-up: edge `length` m, lid speed `lid_speed` m/s, viscosity from
/// the Reynolds number `Re = U L / ν`; the time step follows from the units
/// checks ([`LatticeUnits::from_physical`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Cavity {
    /// Cells along x and y.
    pub resolution: usize,
    /// Cells along z (1 with periodic z gives the 2D cavity).
    pub depth: usize,
    pub reynolds: f64,
    pub length: f64,
    pub lid_speed: f64,
    /// Simulated time in s.
    pub duration: f64,
    /// TRT instead of BGK.
    pub trt: bool,
}

impl Default for Cavity {
    fn default() -> Self {
        Self {
            resolution: 64,
            depth: 64,
            reynolds: 100.0,
            length: 1.0,
            lid_speed: 1.0,
            duration: 10.0,
            trt: true,
        }
    }
}

impl Cavity {
    /// The 2D cavity on a one-cell periodic slab.
    pub fn two_d(resolution: usize, reynolds: f64) -> Self {
        Self {
            resolution,
            depth: 1,
            reynolds,
            ..Self::default()
        }
    }

    /// Physical parameters of the set-up.
    pub fn physical(&self) -> PhysicalParams {
        PhysicalParams {
            domain_length: self.length,
            resolution: self.resolution,
            viscosity: self.lid_speed * self.length / self.reynolds,
            gravity: [0.0; 3],
            max_speed: self.lid_speed,
            dt: None,
            les: false,
        }
    }

    /// Lattice units of the set-up.
    ///
    /// # Errors
    /// A [`UnitsError`] when the set-up would be unstable or inaccurate.
    pub fn units(&self) -> Result<LatticeUnits, UnitsError> {
        LatticeUnits::from_physical(&self.physical(), &Limits::default())
    }

    /// Solver configuration.
    ///
    /// # Errors
    /// A [`UnitsError`] when the set-up would be unstable or inaccurate.
    pub fn config(&self) -> Result<LbmConfig, UnitsError> {
        let u = self.units()?;
        let lid = u.speed_to_lattice(self.lid_speed) as f32;
        let tau = u.tau as f32;
        let z = if self.depth == 1 {
            [Face::Periodic; 2]
        } else {
            [Face::Wall; 2]
        };
        Ok(LbmConfig {
            size: [self.resolution, self.resolution, self.depth],
            faces: [[Face::Wall; 2], [Face::Wall, Face::MovingWall([lid, 0.0, 0.0])], z],
            collision: if self.trt {
                Collision::trt(tau)
            } else {
                Collision::bgk(tau)
            },
            body_force: [0.0; 3],
            force_field: false,
        })
    }

    /// A solver at rest, ready to step.
    ///
    /// # Errors
    /// A units error, or a solver configuration error, as text.
    pub fn solver(&self) -> Result<LbmSolver, String> {
        let c = self.config().map_err(|e| e.to_string())?;
        LbmSolver::new(c).map_err(|e| e.to_string())
    }

    /// Steps for `duration`.
    ///
    /// # Errors
    /// As [`Cavity::units`].
    pub fn steps(&self) -> Result<u64, UnitsError> {
        Ok(self.units()?.steps_for(self.duration))
    }
}
