//! [`SphSolver`]: one SPH time step as a list of named, timed stages.
//!
//! 1. **neighbours** — cell grid (every `reorder_interval` steps the particle
//!    arrays are permuted along the grid's space-filling curve), then lists;
//! 2. **density** — densities and per-pair kernel gradients;
//! 3. **pressure** (first part) — the solver's `before_forces` (DFSPH: α and
//!    the divergence-free solve);
//! 4. **forces** — gravity, viscosity and (when asked) surface tension, the CFL time step, `v ← v + dt a`,
//!    then (when asked) the wall friction, implicitly;
//! 5. **pressure** — the solver corrects `v` (constant density / state equation);
//! 6. **forces** — XSPH when asked;
//! 7. **integrate** — `x ← x + dt v`;
//! 8. **stability check** — see [`SphError`] and [`OnViolation`].

// Negated comparisons (`!(x > 0.0)`) reject NaN on purpose.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

use super::boundary::Boundary;
use super::density::{compression, densities, BoundaryView};
use super::forces;
use super::grid::Grid;
use super::kernels::{lattice_volume, Kernel};
use super::neighbours::NeighbourLists;
use super::particles::{core, Attr, Particles};
use super::solvers::{PressureSolver, SolveCtx, SolveStats};
use super::surface_tension;
use super::wall_pairs::WallPairs;
use crate::metrics::{Stage, StageTimers};
use crate::par::Par;
use thiserror::Error;

/// What to do with a particle that fails the stability check.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum OnViolation {
    /// Stop the step with an error naming the particle.
    Stop,
    /// Remove the particle and count it ([`SphSolver::removed`]).
    Remove,
}

/// The smallest lattice factor `α` ([`forces::viscosity_lattice_factor`])
/// a solver with viscosity accepts (0.26–0.70 for the kernels at radius
/// factor 1.75, 0.53–0.95 at 2, 0.01–0.16 at 1.5).
pub const MIN_VISCOSITY_FACTOR: f32 = 0.25;

/// SPH settings (SI units).
#[derive(Clone, Debug, PartialEq)]
pub struct SphConfig {
    /// Particle spacing d (m).
    pub spacing: f32,
    /// Support radius in spacings (2: ~30 neighbours in 3D).
    pub radius_factor: f32,
    /// Rest density ρ0 (kg/m³).
    pub rest_density: f32,
    pub gravity: [f32; 3],
    /// Kinematic viscosity ν (m²/s); 0 leaves the viscosity pass out.
    pub viscosity: f32,
    /// XSPH strength; 0 leaves XSPH out.
    pub xsph: f32,
    /// Kinematic viscosity ν_b (m²/s) of the fluid against the boundary
    /// samples (`forces::wall_friction`): no-slip walls, the flow along a
    /// wall slowed in a boundary layer. 0 (the default) leaves walls
    /// free-slip and the pass out.
    pub wall_viscosity: f32,
    /// CFL number λ.
    pub cfl: f32,
    pub dt_min: f32,
    pub dt_max: f32,
    /// The box particles must stay in (m).
    pub domain: ([f32; 3], [f32; 3]),
    /// Steps between reorders along the space-filling curve (0: never).
    /// Default 1: the neighbour search reuses one candidate buffer per cell
    /// only while consecutive particles share cells, and a reorder costs less
    /// than a few steps of drifted order (ARCHITECTURE.md, "SPH").
    pub reorder_interval: u64,
    /// Allowed density band as a ratio to ρ0.
    pub density_band: [f32; 2],
    pub on_violation: OnViolation,
    /// Give every particle a stable id ([`Attr::Id`], insertion order of
    /// [`SphSolver::add_fluid`]) that survives reordering and removal; needed to record a
    /// subset of the particles as control particles (paper §3.1). Default false.
    pub track_ids: bool,
    /// Surface tension γ of Akinci et al. 2013 (`surface_tension.rs`); `None` or 0
    /// leaves the pass and its normal attributes out. Default `None`.
    pub surface_tension: Option<f32>,
}

impl SphConfig {
    /// Water at spacing `d` in `domain`, gravity −9.81 y, no viscosity.
    pub fn water(spacing: f32, domain: ([f32; 3], [f32; 3])) -> Self {
        Self {
            spacing,
            radius_factor: 2.0,
            rest_density: 1000.0,
            gravity: [0.0, -9.81, 0.0],
            viscosity: 0.0,
            xsph: 0.0,
            wall_viscosity: 0.0,
            cfl: 0.4,
            dt_min: 1e-5,
            dt_max: 5e-3,
            domain,
            reorder_interval: 1,
            density_band: [0.05, 1.5],
            on_violation: OnViolation::Stop,
            track_ids: false,
            surface_tension: None,
        }
    }

    /// Support radius h.
    pub fn radius(&self) -> f32 {
        self.radius_factor * self.spacing
    }

    fn validate(&self) -> Result<(), SphError> {
        let bad = |what: String| Err(SphError::Config(what));
        let (lo, hi) = self.domain;
        if !(self.spacing > 0.0 && self.spacing.is_finite()) {
            return bad(format!(
                "spacing = {} must be a positive length in metres",
                self.spacing
            ));
        }
        if !(1.0..=4.0).contains(&self.radius_factor) {
            return bad(format!(
                "radius_factor = {} should lie in [1, 4] (2 is usual)",
                self.radius_factor
            ));
        }
        if !(self.rest_density > 0.0) {
            return bad(format!("rest_density = {} must be positive", self.rest_density));
        }
        if !(self.dt_min > 0.0 && self.dt_min <= self.dt_max) {
            return bad(format!("need 0 < dt_min ({}) <= dt_max ({})", self.dt_min, self.dt_max));
        }
        if !(self.cfl > 0.0 && self.cfl <= 1.0) {
            return bad(format!("cfl = {} should lie in (0, 1] (0.4 is usual)", self.cfl));
        }
        if (0..3).any(|a| !(hi[a] > lo[a])) {
            return bad(format!("domain {lo:?} .. {hi:?} is empty"));
        }
        if !(self.density_band[0] < 1.0 && self.density_band[1] > 1.0) {
            return bad(format!("density_band {:?} must contain 1", self.density_band));
        }
        if let Some(g) = self.surface_tension {
            if !(g >= 0.0 && g.is_finite()) {
                return bad(format!("surface_tension = {g} must be a finite γ >= 0 (or left out)"));
            }
        }
        if !(self.wall_viscosity >= 0.0 && self.wall_viscosity.is_finite()) {
            return bad(format!(
                "wall_viscosity = {} must be a finite ν_b >= 0 in m²/s (0: free-slip walls)",
                self.wall_viscosity
            ));
        }
        if self.viscosity < 0.0 || self.xsph < 0.0 {
            return bad("viscosity and xsph must not be negative".into());
        }
        Ok(())
    }
}

/// Why a step stopped (or a set-up was refused).
#[derive(Debug, Error, PartialEq)]
pub enum SphError {
    #[error("invalid SPH configuration: {0}")]
    Config(String),
    #[error(
        "non-finite {what} of particle {particle} at ({:.4}, {:.4}, {:.4}) at step {step}: the run diverged; lower \
         `dt_max` or `cfl`", position[0], position[1], position[2]
    )]
    NonFinite {
        step: u64,
        particle: usize,
        position: [f32; 3],
        what: &'static str,
    },
    #[error(
        "particle {particle} at ({:.4}, {:.4}, {:.4}) left the domain {lo:?} .. {hi:?} at step {step}: enlarge the \
         domain, close the tank, or set `on_violation = remove`", position[0], position[1], position[2]
    )]
    LeftDomain {
        step: u64,
        particle: usize,
        position: [f32; 3],
        lo: [f32; 3],
        hi: [f32; 3],
    },
    #[error(
        "density of particle {particle} at ({:.4}, {:.4}, {:.4}) is {ratio:.3} rho0 at step {step}, outside \
         {band:?}: {}", position[0], position[1], position[2],
        if *step == 0 {
            "the particle starts inside a wall or on top of another particle; place the fluid at least one spacing \
             from the walls and without overlaps"
        } else {
            "the pressure solve failed there (tunnelled through a wall?); lower `dt_max` (for WCSPH below 0.4 h / c)"
        }
    )]
    DensityOutOfBand {
        step: u64,
        particle: usize,
        position: [f32; 3],
        ratio: f32,
        band: [f32; 2],
    },
}

/// What one step did.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct StepReport {
    pub dt: f32,
    /// Mean compression `⟨max(ρ_i/ρ0 − 1, 0)⟩` of the densities this step
    /// started from (the result of the previous step).
    pub density_error: f64,
    pub solve: SolveStats,
    /// Particles removed by the stability check this step.
    pub removed: usize,
}

/// An SPH fluid with kernel `K` and pressure solver `P`.
pub struct SphSolver<K: Kernel, P: PressureSolver> {
    config: SphConfig,
    kernel: K,
    solver: P,
    particles: Particles,
    boundary: Boundary,
    grid: Grid,
    lists: NeighbourLists,
    /// Fluid–wall pairs both ways (built only when the solver asks).
    walls: WallPairs,
    volume: f32,
    /// `α` of [`forces::viscosity_lattice_factor`] (1 when no viscosity
    /// acts): the viscosity terms take `ν / α` so that the fluid diffuses
    /// momentum at the `ν` the scene asks for.
    viscosity_factor: f32,
    /// The explicit viscosity's time-step bound `d² α / (8 ν)` (∞ without viscosity).
    viscous_dt: f32,
    steps: u64,
    time: f64,
    dt: f32,
    removed: u64,
    doomed: Vec<usize>,
    pub timers: StageTimers,
}

impl<K: Kernel, P: PressureSolver> SphSolver<K, P> {
    /// A solver with no fluid yet; `boundary` is prepared (sorted, volumes).
    ///
    /// # Errors
    /// [`SphError::Config`] for an invalid configuration.
    pub fn new(config: SphConfig, solver: P, mut boundary: Boundary, par: &Par) -> Result<Self, SphError> {
        config.validate()?;
        let kernel = K::with_radius(config.radius());
        let volume = lattice_volume(&kernel, config.spacing);
        let viscosity_factor = if config.viscosity > 0.0 || config.wall_viscosity > 0.0 {
            let a = forces::viscosity_lattice_factor(&kernel, config.spacing, volume);
            // Below MIN_VISCOSITY_FACTOR the support holds too few neighbours for the term to
            // diffuse: dividing by α would stiffen it many times over (α = 3.7e-4 for the cubic
            // spline at radius factor 1.42), past what the time step allows.
            if !(a.is_finite() && a >= MIN_VISCOSITY_FACTOR) {
                return Err(SphError::Config(format!(
                    "viscosity needs more neighbours: at SphConfig::radius_factor = {} the viscosity term keeps \
                     only {a:.3} of ν ∇²v on the particle lattice (at least {MIN_VISCOSITY_FACTOR} needed); use a \
                     radius factor of 2 (the default) or more, or set the viscosity and wall viscosity to 0",
                    config.radius_factor
                )));
            }
            a
        } else {
            1.0
        };
        // explicit viscosity is stable for dt ≤ d² / (8 ν_eff), ν_eff = ν/α the coefficient it acts with
        let viscous_dt = if config.viscosity > 0.0 {
            0.125 * config.spacing * config.spacing * viscosity_factor / config.viscosity
        } else {
            f32::INFINITY
        };
        if viscous_dt < config.dt_min {
            return Err(SphError::Config(format!(
                "viscosity = {} m²/s is too large for spacing {} m: the explicit viscosity term needs dt ≤ {viscous_dt:.3e} s \
                 (d² α / 8ν, α = {viscosity_factor:.3}), below dt_min = {:.3e} s; lower the viscosity or dt_min, or use a \
                 coarser spacing",
                config.viscosity, config.spacing, config.dt_min
            )));
        }
        let (lo, hi) = config.domain;
        // the fluid grid's edge keeps its margin over the boundary's box too,
        // so the boundary grid can share its cells
        let r = config.radius();
        let mut reach = (lo, hi);
        if !boundary.is_empty() {
            let (blo, bhi) = boundary.bounds();
            for a in 0..3 {
                reach.0[a] = reach.0[a].min(blo[a] - r);
                reach.1[a] = reach.1[a].max(bhi[a] + r);
            }
        }
        let grid = Grid::spanning(lo, hi, r, reach);
        boundary
            .prepare(&kernel, volume, &grid, par)
            .map_err(|e| SphError::Config(format!("boundary: {e}")))?;
        let mut attrs: Vec<Attr> = solver.attrs().to_vec();
        if config.xsph > 0.0 {
            attrs.extend([Attr::XsphX, Attr::XsphY, Attr::XsphZ]);
        }
        if config.track_ids {
            attrs.push(Attr::Id);
        }
        if config.surface_tension.is_some_and(|g| g > 0.0) {
            attrs.extend(surface_tension::ATTRS);
        }
        Ok(Self {
            volume,
            viscosity_factor,
            viscous_dt,
            grid,
            particles: Particles::new(1024, &attrs),
            lists: NeighbourLists::default(),
            walls: WallPairs::default(),
            dt: config.dt_max.min(viscous_dt),
            kernel,
            solver,
            boundary,
            config,
            steps: 0,
            time: 0.0,
            removed: 0,
            doomed: Vec::new(),
            timers: StageTimers::default(),
        })
    }

    /// Add fluid particles at `positions` with velocity `vel(position)`. With
    /// [`SphConfig::track_ids`] they get the next ids in the order given.
    ///
    /// # Errors
    /// [`SphError::Config`] when a position lies outside the domain (then none is added).
    pub fn add_fluid(&mut self, positions: &[[f32; 3]], vel: impl Fn([f32; 3]) -> [f32; 3]) -> Result<(), SphError> {
        let (lo, hi) = self.config.domain;
        for (i, &p) in positions.iter().enumerate() {
            if (0..3).any(|a| !(p[a] >= lo[a] && p[a] < hi[a])) {
                return Err(SphError::Config(format!(
                    "fluid particle {i} at {p:?} lies outside the domain {lo:?} .. {hi:?}"
                )));
            }
        }
        for &p in positions {
            self.particles.push(p, vel(p));
        }
        Ok(())
    }

    pub fn config(&self) -> &SphConfig {
        &self.config
    }
    /// Change gravity between steps (e.g. a ramp while a scene settles).
    pub fn set_gravity(&mut self, g: [f32; 3]) {
        self.config.gravity = g;
    }
    pub fn particles(&self) -> &Particles {
        &self.particles
    }
    pub fn particles_mut(&mut self) -> &mut Particles {
        &mut self.particles
    }
    pub fn boundary(&self) -> &Boundary {
        &self.boundary
    }
    pub fn kernel(&self) -> &K {
        &self.kernel
    }
    pub fn pressure_solver(&self) -> &P {
        &self.solver
    }
    pub(super) fn pressure_solver_mut(&mut self) -> &mut P {
        &mut self.solver
    }
    /// Set the step counters (restoring a snapshot, [`super::snapshot`]).
    pub(super) fn set_counters(&mut self, steps: u64, time: f64, dt: f32, removed: u64) {
        self.steps = steps;
        self.time = time;
        self.dt = dt;
        self.removed = removed;
    }
    /// The fluid grid as of the last step (for radius queries, e.g. by the control layer).
    pub fn grid(&self) -> &Grid {
        &self.grid
    }
    pub fn lists(&self) -> &NeighbourLists {
        &self.lists
    }
    /// The lattice factor `α` the viscosity terms are divided by
    /// ([`forces::viscosity_lattice_factor`]; 1 when the scene has no
    /// viscosity): Monaghan's term gives `α ν ∇²v` on the particles' rest
    /// lattice, so `ν / α` makes the fluid diffuse at `ν`.
    pub fn viscosity_factor(&self) -> f32 {
        self.viscosity_factor
    }

    /// Fluid particle volume V (m³); mass = ρ0 V.
    pub fn volume(&self) -> f32 {
        self.volume
    }
    pub fn mass(&self) -> f32 {
        self.config.rest_density * self.volume
    }
    pub fn steps(&self) -> u64 {
        self.steps
    }
    pub fn time(&self) -> f64 {
        self.time
    }
    /// Time step of the last step.
    pub fn dt(&self) -> f32 {
        self.dt
    }
    /// Particles removed by the stability check so far.
    pub fn removed(&self) -> u64 {
        self.removed
    }

    /// Pressure of every fluid particle (Pa).
    pub fn pressures(&self, out: &mut Vec<f32>) {
        self.solver
            .pressure_field(&self.particles, self.config.rest_density, out);
    }

    /// Pressure of every boundary particle (Pa; 0 unless the solver gives
    /// walls a pressure of their own, see [`PressureSolver::wall_pairs`]).
    pub fn boundary_pressures(&self, out: &mut Vec<f32>) {
        self.solver
            .wall_pressure_field(self.boundary.len(), self.config.rest_density, out);
    }

    /// Bytes allocated by particles, boundary, grid and lists.
    pub fn bytes(&self) -> usize {
        self.particles.bytes() + self.boundary.bytes() + self.grid.bytes() + self.lists.bytes() + self.walls.bytes()
    }

    /// Neighbour grid and lists (stage 1).
    ///
    /// # Errors
    /// [`SphError::LeftDomain`] for a particle outside the domain.
    pub fn update_neighbours(&mut self, par: &Par) -> Result<(), SphError> {
        let step = self.steps;
        self.grid
            .build(self.particles.positions(), par)
            .map_err(|e| SphError::LeftDomain {
                step,
                particle: e.particle,
                position: e.position,
                lo: e.lo,
                hi: e.hi,
            })?;
        let ri = self.config.reorder_interval;
        if ri > 0 && step % ri == 0 {
            self.particles.permute(self.grid.sorted());
            self.grid.mark_identity();
        }
        let b = self.boundary.grid().map(|g| (g, self.boundary.positions()));
        self.lists
            .build(self.particles.positions(), &self.grid, self.config.radius(), b, par);
        Ok(())
    }

    /// Densities and pair gradients (stage 2); needs fresh neighbour lists.
    pub fn update_densities(&mut self, par: &Par) {
        let bview = self.boundary.grid().map(|_| BoundaryView {
            pos: self.boundary.positions(),
            volume: self.boundary.volumes(),
        });
        let (c, _) = self.particles.split_mut();
        let [x, y, z, _, _, _, _, _, _, rho] = c;
        densities(
            &self.kernel,
            [&*x, &*y, &*z],
            bview,
            &mut self.lists,
            self.config.rest_density,
            self.volume,
            rho,
            par,
        );
        if self.solver.wall_pairs() && !self.boundary.is_empty() {
            let pos = self.particles.positions();
            self.walls
                .build(&self.kernel, pos, &self.boundary, &self.lists, self.volume, par);
        }
    }

    /// One time step.
    ///
    /// # Errors
    /// See [`SphError`]; with [`OnViolation::Remove`] only a non-finite time step stops it.
    pub fn step(&mut self, par: &Par) -> Result<StepReport, SphError> {
        let mut timers = std::mem::take(&mut self.timers);
        let r = self.step_timed(par, &mut timers);
        self.timers = timers;
        r
    }

    fn step_timed(&mut self, par: &Par, t: &mut StageTimers) -> Result<StepReport, SphError> {
        let mut report = StepReport::default();
        t.time(Stage::SphNeighbours, || self.update_neighbours(par))?;
        t.time(Stage::SphDensity, || self.update_densities(par));
        report.density_error = compression(self.particles.plane(core::RHO), self.config.rest_density).0;

        let c = &self.config;
        let mut ctx = SolveCtx {
            lists: &self.lists,
            rho0: c.rest_density,
            volume: self.volume,
            radius: c.radius(),
            dt: self.dt,
            par,
            walls: (self.solver.wall_pairs() && !self.boundary.is_empty()).then_some(&self.walls),
        };
        let (particles, solver) = (&mut self.particles, &mut self.solver);
        t.time(Stage::SphPressure, || {
            solver.before_forces(particles, &ctx, &mut report.solve)
        });
        let dt = t.time(Stage::SphForces, || {
            let (mut a2, v2) = forces::non_pressure(
                particles,
                ctx.lists,
                c.gravity,
                c.viscosity / self.viscosity_factor,
                self.volume,
                c.radius(),
                par,
            );
            if let Some(gamma) = c.surface_tension.filter(|&g| g > 0.0) {
                let h = c.radius();
                a2 = surface_tension::add(particles, ctx.lists, gamma, c.rest_density, self.volume, h, par);
            }
            let dt = forces::cfl_dt(c.cfl, c.spacing, v2, a2, c.dt_min, c.dt_max.min(self.viscous_dt));
            forces::kick(particles, dt, par);
            if c.wall_viscosity > 0.0 && !self.boundary.is_empty() {
                let k = self.kernel;
                let nu_b = c.wall_viscosity / self.viscosity_factor;
                forces::wall_friction(particles, ctx.lists, &self.boundary, &k, nu_b, dt, par);
            }
            dt
        });
        if !dt.is_finite() {
            return Err(SphError::NonFinite {
                step: self.steps,
                particle: 0,
                position: particles.position(0),
                what: "time step",
            });
        }
        ctx.dt = dt;
        t.time(Stage::SphPressure, || {
            solver.pressure(particles, &ctx, &mut report.solve)
        });
        if c.xsph > 0.0 {
            let k = self.kernel;
            t.time(Stage::SphForces, || {
                forces::xsph(particles, ctx.lists, &k, c.xsph, self.volume, par)
            });
        }
        t.time(Stage::SphIntegrate, || forces::drift(particles, dt, par));
        report.dt = dt;
        report.removed = t.time(Stage::StabilityCheck, || self.guard())?;
        self.dt = dt;
        self.steps += 1;
        self.time += dt as f64;
        Ok(report)
    }

    /// The stability check: non-finite values, particles out of the domain,
    /// densities out of the band. Stops or removes per [`OnViolation`].
    fn guard(&mut self) -> Result<usize, SphError> {
        let (lo, hi) = self.config.domain;
        let rho0 = self.config.rest_density;
        let band = self.config.density_band;
        let p = &self.particles;
        let [x, y, z] = p.positions();
        let (vx, vy, vz, rho) = (
            p.plane(core::VX),
            p.plane(core::VY),
            p.plane(core::VZ),
            p.plane(core::RHO),
        );
        self.doomed.clear();
        for i in 0..p.len() {
            let pos = [x[i], y[i], z[i]];
            let err = if !(pos.iter().all(|v| v.is_finite())) {
                Some(SphError::NonFinite {
                    step: self.steps,
                    particle: i,
                    position: pos,
                    what: "position",
                })
            } else if !(vx[i].is_finite() && vy[i].is_finite() && vz[i].is_finite()) {
                Some(SphError::NonFinite {
                    step: self.steps,
                    particle: i,
                    position: pos,
                    what: "velocity",
                })
            } else if (0..3).any(|a| !(pos[a] >= lo[a] && pos[a] < hi[a])) {
                Some(SphError::LeftDomain {
                    step: self.steps,
                    particle: i,
                    position: pos,
                    lo,
                    hi,
                })
            } else {
                let ratio = rho[i] / rho0;
                if !(ratio >= band[0] && ratio <= band[1]) {
                    Some(SphError::DensityOutOfBand {
                        step: self.steps,
                        particle: i,
                        position: pos,
                        ratio,
                        band,
                    })
                } else {
                    None
                }
            };
            if let Some(e) = err {
                match self.config.on_violation {
                    OnViolation::Stop => return Err(e),
                    OnViolation::Remove => self.doomed.push(i),
                }
            }
        }
        for &i in self.doomed.iter().rev() {
            self.particles.swap_remove(i);
        }
        self.removed += self.doomed.len() as u64;
        Ok(self.doomed.len())
    }

    /// Total linear momentum `Σ m v` (f64).
    pub fn momentum(&self) -> [f64; 3] {
        let m = self.mass() as f64;
        [core::VX, core::VY, core::VZ].map(|k| self.particles.plane(k).iter().map(|&v| v as f64).sum::<f64>() * m)
    }
}
