//! What an SPH run carries from one step to the next, for checkpoints
//! (`run --checkpoint` / `run --resume`, [`crate::io::sph_checkpoint`]).
//!
//! A step starts from the particle planes alone: the neighbour grid, the
//! lists and the densities are rebuilt from the positions (the permutation
//! along the space-filling curve too), and every other plane a step reads is
//! either one of the planes (velocities, the DFSPH stiffnesses of the warm
//! start, the held control change, ids) or written before it is read. So a
//! snapshot is every allocated plane in the current particle order, the step
//! counters, the last time step (the divergence solve and the held control
//! change use it) and what the pressure solver keeps outside the planes
//! ([`PressureSolver::carried`]); the boundary is static and rebuilt from the
//! scene. Restoring it into a solver built from the same scene continues the
//! run bit for bit.

use super::particles::Attr;
use super::solver::SphSolver;
use super::{Kernel, PressureSolver};

/// An SPH solver's state between two steps.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct SphSnapshot {
    pub steps: u64,
    /// Simulated time (s).
    pub time: f64,
    /// Time step of the last step (s).
    pub dt: f32,
    /// Particles removed by the stability check so far.
    pub removed: u64,
    /// The id the next pushed particle would get.
    pub next_id: u32,
    /// Fluid particles.
    pub count: usize,
    /// The allocated particle attributes ([`Attr::index`]), in [`Attr::ALL`] order.
    pub attrs: Vec<u32>,
    /// The core planes, then the attributes of `attrs`, `count` values each.
    pub planes: Vec<f32>,
    /// The pressure solver's carried state ([`PressureSolver::carried`]).
    pub solver: Vec<f32>,
}

impl<K: Kernel, P: PressureSolver> SphSolver<K, P> {
    /// The state between two steps into `out` (its buffers are reused).
    pub fn snapshot(&self, out: &mut SphSnapshot) {
        let p = self.particles();
        out.steps = self.steps();
        out.time = self.time();
        out.dt = self.dt();
        out.removed = self.removed();
        out.next_id = p.next_id();
        out.count = p.len();
        out.attrs.clear();
        out.attrs.extend(p.allocated().into_iter().map(Attr::index));
        out.planes.clear();
        for plane in p.planes() {
            out.planes.extend_from_slice(plane);
        }
        self.pressure_solver().carried(&mut out.solver);
    }

    /// Continue from `s`, a snapshot of a solver built from the same scene.
    ///
    /// # Errors
    /// A message naming what does not fit (an unknown or missing attribute,
    /// planes of another size, pressure-solver state of another solver);
    /// the solver is unchanged then.
    pub fn restore(&mut self, s: &SphSnapshot) -> Result<(), String> {
        let attrs = s
            .attrs
            .iter()
            .map(|&i| Attr::from_index(i).ok_or_else(|| format!("unknown particle attribute number {i}")))
            .collect::<Result<Vec<_>, _>>()?;
        if !(s.time.is_finite() && s.time >= 0.0 && s.dt.is_finite() && s.dt >= 0.0) {
            return Err(format!("time {} s and time step {} s are not a run's", s.time, s.dt));
        }
        // the pressure solver first on a copy, so a refusal leaves everything as it was
        let mut solver_state = Vec::new();
        self.pressure_solver().carried(&mut solver_state);
        self.pressure_solver_mut().restore_carried(&s.solver)?;
        if let Err(e) = self.particles_mut().restore(s.count, &attrs, &s.planes, s.next_id) {
            self.pressure_solver_mut()
                .restore_carried(&solver_state)
                .expect("the solver takes back its own state");
            return Err(e);
        }
        self.set_counters(s.steps, s.time, s.dt, s.removed);
        Ok(())
    }
}
