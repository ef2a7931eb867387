//! The single-phase LBM solver: a lattice, its boundary lists, its fluid runs
//! and one collision operator, advanced by [`LbmSolver::step`].
//!
//! One step is: fluid sweep (stream + collide, [`super::stream`]) → boundary
//! passes that complete the state for the next parity ([`super::boundary`]).
//! Between steps the state is always complete, so the macroscopic fields can
//! be read at any step:
//! `f_i(x, t) = A[i][x]` for even `t` and `A[ī][x − c_i]` for odd `t`.

use super::boundary::{shifted_equilibrium, Boundaries, Face};
use super::collide::{Collision, ForcingScheme, KernelParams};
use super::d3q19::Q;
use super::free_surface::{FreeSurface, FreeSurfaceConfig, Phase};
use super::lattice::{cell, Dims, Lattice};
use super::stream::{sweep, ForcePlanes, Sweep};
use crate::mem::AlignedBuf;
use crate::par::Par;
use thiserror::Error;

/// Everything that fixes the lattice and its operator.
#[derive(Clone, Debug, PartialEq)]
pub struct LbmConfig {
    /// Interior cells `[nx, ny, nz]`.
    pub size: [usize; 3],
    /// `faces[axis] = [min face, max face]`.
    pub faces: [[Face; 2]; 3],
    pub collision: Collision,
    /// Uniform body force per cell (lattice units), e.g. gravity.
    pub body_force: [f32; 3],
    /// Allocate a per-cell force field (control forces write into it). The
    /// field then holds the whole force of each cell: it starts at
    /// `body_force`, which the sweep no longer adds on its own.
    pub force_field: bool,
}

impl LbmConfig {
    /// A fully periodic box with a BGK operator.
    pub fn periodic(size: [usize; 3], tau: f32) -> Self {
        Self {
            size,
            faces: [[Face::Periodic; 2]; 3],
            collision: Collision::bgk(tau),
            body_force: [0.0; 3],
            force_field: false,
        }
    }
}

/// A configuration the solver cannot run.
#[derive(Debug, Error, PartialEq)]
pub enum LbmError {
    #[error("lattice size {size:?} has a zero extent: every axis needs at least one cell")]
    EmptyAxis { size: [usize; 3] },
    #[error("axis {axis} is periodic on one face only: make both faces of the axis periodic or neither")]
    HalfPeriodic { axis: char },
    #[error("relaxation time tau = {tau} must be above 0.5 (tau = 3 nu + 0.5, nu > 0)")]
    TauTooSmall { tau: f32 },
    #[error("more than 15 moving walls or inflows with distinct velocities; merge faces with equal velocity")]
    TooManyBoundaryIds,
    #[error("Smagorinsky constant {cs} must be positive and finite")]
    BadSmagorinsky { cs: f32 },
    #[error(
        "a lattice of {size:?} cells needs at least {need:.1} GB, more than {have}: lower the resolution (memory \
         grows with its cube)",
        need = *bytes as f64 / 1e9,
        have = match available { Some(a) => format!("this machine's {:.1} GB", *a as f64 / 1e9), None => "can be addressed".into() }
    )]
    TooLarge {
        size: [usize; 3],
        /// A lower bound of what the lattice needs (populations and flags), saturated at `u64::MAX`.
        bytes: u64,
        /// The machine's physical memory, when known.
        available: Option<u64>,
    },
}

/// Refuse a lattice whose populations and flags alone would not fit in the
/// machine's memory (or in the address space), before allocating any of it.
fn check_fits(size: [usize; 3], force_field: bool) -> Result<(), LbmError> {
    let per_cell = (Q * 4 + 1 + if force_field { 12 } else { 0 }) as u64;
    let bytes = size
        .iter()
        .try_fold(per_cell, |b, &n| b.checked_mul(n as u64 + 2))
        .unwrap_or(u64::MAX);
    let available = crate::mem::physical_memory();
    let limit = available.unwrap_or(isize::MAX as u64);
    if bytes > limit {
        return Err(LbmError::TooLarge { size, bytes, available });
    }
    Ok(())
}

/// Density and velocity of one cell.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Moments {
    pub rho: f32,
    pub u: [f32; 3],
}

/// The solver.
pub struct LbmSolver {
    pub(super) config: LbmConfig,
    pub(super) lattice: Lattice,
    pub(super) bounds: Boundaries,
    pub(super) sweep: Sweep,
    pub(super) params: KernelParams,
    pub(super) force_field: Option<[AlignedBuf; 3]>,
    pub(super) free_surface: Option<FreeSurface>,
    /// Scratch: rows whose runs change in this step.
    dirty_rows: Vec<u32>,
    pub(super) velocities: Vec<[f32; 3]>,
    pub(super) time: u64,
    /// The inflow/outflow counts start at step 0 (see [`LbmSolver::open_flux_covers_run`]).
    pub(super) open_counts_from_start: bool,
}

impl LbmSolver {
    /// Build a lattice at rest (ρ = 1, u = 0) with the configured faces.
    ///
    /// # Errors
    /// [`LbmError`] for a configuration that cannot run.
    pub fn new(config: LbmConfig) -> Result<Self, LbmError> {
        let [nx, ny, nz] = config.size;
        if nx == 0 || ny == 0 || nz == 0 {
            return Err(LbmError::EmptyAxis { size: config.size });
        }
        for (a, f) in config.faces.iter().enumerate() {
            if (f[0] == Face::Periodic) != (f[1] == Face::Periodic) {
                return Err(LbmError::HalfPeriodic {
                    axis: ['x', 'y', 'z'][a],
                });
            }
        }
        if !(config.collision.tau > 0.5) || !config.collision.tau.is_finite() {
            return Err(LbmError::TauTooSmall {
                tau: config.collision.tau,
            });
        }
        if let Some(cs) = config.collision.smagorinsky {
            if !(cs > 0.0 && cs.is_finite()) {
                return Err(LbmError::BadSmagorinsky { cs });
            }
        }
        check_fits(config.size, config.force_field)?;
        let dims = Dims::new(nx, ny, nz);
        let mut lattice = Lattice::new(dims, config.faces[0][0] == Face::Periodic);
        let mut velocities = Vec::new();
        paint_halo(&mut lattice, &config.faces, &mut velocities)?;
        // The field holds the whole force per cell, the body force included.
        let force_field = config.force_field.then(|| {
            let n = dims.padded_cells();
            config.body_force.map(|g| {
                let mut b = AlignedBuf::zeroed(n);
                b.as_mut_slice().fill(g);
                b
            })
        });
        let params = config.collision.params();
        let mut s = Self {
            bounds: Boundaries::default(),
            sweep: Sweep::build(&lattice, &velocities),
            config,
            lattice,
            params,
            force_field,
            free_surface: None,
            dirty_rows: Vec::new(),
            velocities,
            time: 0,
            open_counts_from_start: true,
        };
        s.rebuild();
        s.initialise(|_, _, _| (1.0, [0.0; 3]));
        Ok(s)
    }

    /// Mark interior cells (0-based interior coordinates) as no-slip obstacles.
    pub fn add_obstacle(&mut self, inside: impl Fn(usize, usize, usize) -> bool) {
        self.mark(inside, cell::SOLID);
    }

    /// Mark interior cells (0-based interior coordinates) as an inflow
    /// object: equilibrium cells at ρ = 1 emitting `velocity` (lattice units)
    /// into their neighbours, a source of liquid. With a free surface, add
    /// inflows before [`enable_free_surface`](Self::enable_free_surface) (as
    /// the scene assembly does): it wets the gas cells around them, which an
    /// inflow into gas needs to pour; one added later feeds only liquid it
    /// already touches.
    ///
    /// # Errors
    /// [`LbmError::TooManyBoundaryIds`] past 15 distinct boundary velocities.
    pub fn add_inflow(
        &mut self,
        inside: impl Fn(usize, usize, usize) -> bool,
        velocity: [f32; 3],
    ) -> Result<(), LbmError> {
        let id = boundary_id(&mut self.velocities, velocity)?;
        self.mark(inside, cell::make(cell::INFLOW, id));
        Ok(())
    }

    /// Mark interior cells as an outflow region: equilibrium cells at ρ = 1
    /// and rest, a drain that holds the pressure.
    pub fn add_outflow(&mut self, inside: impl Fn(usize, usize, usize) -> bool) {
        self.mark(inside, cell::OUTFLOW);
    }

    fn mark(&mut self, inside: impl Fn(usize, usize, usize) -> bool, flag: u8) {
        let d = self.lattice.dims;
        for z in 0..d.nz {
            for y in 0..d.ny {
                for x in 0..d.nx {
                    if inside(x, y, z) {
                        self.lattice.flags[d.interior(x, y, z)] = flag;
                    }
                }
            }
        }
        self.repaint_halo();
        // new equilibrium cells emit for the coming step (both calls are
        // idempotent on a complete state)
        if self.time % 2 == 0 {
            self.bounds.emit_for_even(&mut self.lattice, &Par::Seq);
        } else {
            self.bounds
                .refresh_after_even(&mut self.lattice, &self.sweep, &Par::Seq);
        }
    }

    /// Turn the lattice into a free-surface liquid: open cells become liquid
    /// or gas by `phase(x, y, z)` (0-based interior coordinates), the
    /// surface layer becomes interface cells, and the lattice is set to rest
    /// (call [`initialise`](Self::initialise) afterwards for another state).
    /// Without this call no free-surface memory exists and no surface pass runs.
    /// Smagorinsky LES is switched on with `config.smagorinsky` when the
    /// collision does not have it yet (liquids are thin: τ sits near ½).
    pub fn enable_free_surface(&mut self, config: FreeSurfaceConfig, phase: impl Fn(usize, usize, usize) -> Phase) {
        // Smagorinsky LES is on for free surfaces unless the collision already has it
        // or the configuration turns it off (`smagorinsky: None`).
        if let (None, Some(cs)) = (self.config.collision.smagorinsky, config.smagorinsky) {
            self.config.collision = self.config.collision.with_les(cs);
            self.params = self.config.collision.params();
        }
        self.free_surface = Some(FreeSurface::new(&mut self.lattice, config, phase));
        self.repaint_halo();
        self.initialise(|_, _, _| (1.0, [0.0; 3]));
    }

    /// The lattice and the free surface, for tests that set up a surface state by hand.
    #[cfg(test)]
    pub(crate) fn surface_parts(&mut self) -> Option<(&mut Lattice, &mut FreeSurface)> {
        self.free_surface.as_mut().map(|fs| (&mut self.lattice, fs))
    }

    /// The free surface, when enabled.
    pub fn free_surface(&self) -> Option<&FreeSurface> {
        self.free_surface.as_ref()
    }

    /// Fill fraction of a cell (0-based interior coordinates): 1 for fluid,
    /// m/ρ for interface, 0 for gas and walls; 1 for every liquid cell when
    /// there is no free surface.
    pub fn fill(&self, x: usize, y: usize, z: usize) -> f32 {
        let idx = self.lattice.dims.interior(x, y, z);
        match &self.free_surface {
            Some(fs) => fs.fill(&self.lattice, idx),
            None => f32::from(u8::from(cell::is_liquid(self.lattice.kind(idx)))),
        }
    }

    /// Flag the halo again after interior cells changed (periodic ghosts mirror
    /// their image's type), then rebuild the runs and boundary lists.
    fn repaint_halo(&mut self) {
        let mut v = std::mem::take(&mut self.velocities);
        paint_halo(&mut self.lattice, &self.config.faces, &mut v).expect("ids were valid before");
        self.velocities = v;
        self.rebuild();
    }

    fn rebuild(&mut self) {
        self.sweep = Sweep::build(&self.lattice, &self.velocities);
        self.bounds = Boundaries::build(&self.lattice, &self.velocities);
    }

    /// Set every fluid cell to equilibrium with `(ρ, u) = state(x, y, z)`
    /// (0-based interior coordinates) and restart the step count.
    pub fn initialise(&mut self, state: impl Fn(usize, usize, usize) -> (f32, [f32; 3])) {
        let d = self.lattice.dims;
        let st = self.lattice.stride();
        let (df, flags) = self.lattice.split_mut();
        for z in 0..d.nz {
            for y in 0..d.ny {
                for x in 0..d.nx {
                    let idx = d.interior(x, y, z);
                    if !cell::is_open(cell::kind(flags[idx])) {
                        continue;
                    }
                    let (rho, u) = state(x, y, z);
                    for i in 0..Q {
                        df[i * st + idx] = shifted_equilibrium(i, rho, u);
                    }
                }
            }
        }
        self.time = 0;
        // An even step reads locally; boundaries fill what they emit into fluid cells.
        self.bounds.emit_for_even(&mut self.lattice, &Par::Seq);
        if let Some(fs) = &mut self.free_surface {
            fs.sync_mass(&self.lattice, false);
        }
    }

    /// Advance one time step: [`stream_collide`](Self::stream_collide) then
    /// [`complete_boundaries`](Self::complete_boundaries).
    pub fn step(&mut self, par: &Par) {
        self.move_surface(par);
        self.stream_collide(par);
        self.complete_boundaries(par);
    }

    /// The free-surface passes of one step (nothing without a free surface):
    /// mass exchange, reconstruction, conversions, fix-up, excess mass; the
    /// sweep's runs follow the cells that changed.
    pub fn move_surface(&mut self, par: &Par) {
        if let Some(fs) = &mut self.free_surface {
            let force = self
                .force_field
                .as_mut()
                .map(|[x, y, z]| [x.as_mut_slice(), y.as_mut_slice(), z.as_mut_slice()]);
            if fs.advance(&mut self.lattice, force, self.time % 2 == 1, par) {
                // rescan only the rows where cells changed type
                let d = self.lattice.dims;
                self.dirty_rows.clear();
                self.dirty_rows.extend(fs.changed().map(|idx| {
                    let [_, y, z] = d.coords(idx as usize);
                    ((y - 1) + d.ny * (z - 1)) as u32
                }));
                self.sweep
                    .update_rows(&self.lattice, &self.velocities, &mut self.dirty_rows);
            }
        }
    }

    /// The fluid sweep of one step (the state is incomplete until
    /// [`complete_boundaries`](Self::complete_boundaries) runs).
    pub fn stream_collide(&mut self, par: &Par) {
        let odd = self.time % 2 == 1;
        let force = match &self.force_field {
            Some([x, y, z]) => ForcePlanes::Field([x.as_slice(), y.as_slice(), z.as_slice()]),
            None if self.config.body_force != [0.0; 3] => ForcePlanes::Uniform(self.config.body_force),
            None => ForcePlanes::None,
        };
        sweep(&mut self.lattice, &self.sweep, odd, force, &self.params, par);
    }

    /// The boundary passes that complete a step and advance the step count.
    pub fn complete_boundaries(&mut self, par: &Par) {
        if self.time % 2 == 1 {
            self.bounds.after_odd(&mut self.lattice, &self.sweep, par);
        } else {
            self.bounds.after_even(&mut self.lattice, &self.sweep, par);
        }
        self.time += 1;
    }

    /// Mass the inflow and outflow cells have moved into and out of the
    /// liquid since the boundaries were last built (lattice units, as
    /// [`total_mass`](Self::total_mass)): `(in, out)`. With them the liquid's
    /// mass balance closes: `total_mass − initial + out − in` is the
    /// conservation error (`tests/lbm_open_mass_balance.rs`). Checkpoints
    /// keep them ([`open_count_words`](Self::open_count_words)); a state
    /// restored without them counts from the restore on
    /// ([`open_flux_covers_run`](Self::open_flux_covers_run) is then false).
    pub fn open_flux(&self) -> (f64, f64) {
        self.bounds.open_flux()
    }

    /// Whether [`open_flux`](Self::open_flux) counts from step 0: false after
    /// a [`restore`](Self::restore) until the counts are restored too.
    pub fn open_flux_covers_run(&self) -> bool {
        self.open_counts_from_start
    }

    /// Inflow and outflow cells of the lattice.
    pub fn open_cells(&self) -> usize {
        self.bounds.open_cells()
    }

    /// The inflow and outflow cells' counts as u32 words (for checkpoints).
    pub fn open_count_words(&self, out: &mut Vec<u32>) {
        self.bounds.open_count_words(out);
    }

    /// Whether `words` fit this lattice's counts (see [`restore_open_counts`](Self::restore_open_counts)).
    ///
    /// # Errors
    /// A message naming what does not fit.
    pub fn check_open_counts(&self, words: &[u32]) -> Result<(), String> {
        self.bounds.check_open_counts(words)
    }

    /// Restore the counts [`open_count_words`](Self::open_count_words) gave
    /// for this lattice, after [`restore`](Self::restore).
    ///
    /// # Errors
    /// A message naming what does not fit; nothing changes then.
    pub fn restore_open_counts(&mut self, words: &[u32]) -> Result<(), String> {
        self.bounds.restore_open_counts(words)?;
        self.open_counts_from_start = true;
        Ok(())
    }

    /// Steps taken since the last [`initialise`](Self::initialise).
    pub fn time(&self) -> u64 {
        self.time
    }

    pub fn dims(&self) -> Dims {
        self.lattice.dims
    }

    pub fn config(&self) -> &LbmConfig {
        &self.config
    }

    pub fn lattice(&self) -> &Lattice {
        &self.lattice
    }

    /// Fluid cells updated per step.
    pub fn fluid_cells(&self) -> usize {
        self.sweep.cells()
    }

    /// Bytes allocated by the solver's arrays (distributions, flags, force
    /// field if any, boundary lists, run lists).
    pub fn bytes_allocated(&self) -> usize {
        self.lattice.bytes()
            + self
                .force_field
                .as_ref()
                .map_or(0, |f| f.iter().map(AlignedBuf::bytes).sum())
            + self.bounds.bytes()
            + self.free_surface.as_ref().map_or(0, FreeSurface::bytes)
            + std::mem::size_of_val(self.sweep.runs())
    }

    /// Per-cell force field (padded layout), present when configured.
    pub fn force_field_mut(&mut self) -> Option<[&mut [f32]; 3]> {
        self.force_field
            .as_mut()
            .map(|[x, y, z]| [x.as_mut_slice(), y.as_mut_slice(), z.as_mut_slice()])
    }

    /// The forcing scheme in use.
    pub fn forcing(&self) -> ForcingScheme {
        self.config.collision.forcing
    }
}

/// The id of boundary velocity `v` in the table, registering it if new (at most 15).
fn boundary_id(velocities: &mut Vec<[f32; 3]>, v: [f32; 3]) -> Result<usize, LbmError> {
    if let Some(i) = velocities.iter().position(|&w| w == v) {
        return Ok(i);
    }
    if velocities.len() >= 15 {
        return Err(LbmError::TooManyBoundaryIds);
    }
    velocities.push(v);
    Ok(velocities.len() - 1)
}

/// Flag the halo layer from the face settings, registering boundary
/// velocities. Where faces meet, walls win over inflows over outflows, and a
/// wall cell beyond several wall faces moves with the sum of their velocities
/// (a still wall counts as zero): with tangential wall velocities, the
/// moving-wall corrections of an edge cell's links then cancel in pairs, so
/// edges neither make nor lose mass (a lid's corners move with the lid). A
/// halo cell beyond periodic faces only becomes a ghost, or takes its image's
/// type when the image is not fluid.
fn paint_halo(lattice: &mut Lattice, faces: &[[Face; 2]; 3], velocities: &mut Vec<[f32; 3]>) -> Result<(), LbmError> {
    let d = lattice.dims;
    let [sx, sy, sz] = d.padded();
    let n = [d.nx, d.ny, d.nz];
    let rank = |f: &Face| match f {
        Face::Wall | Face::MovingWall(_) => 3,
        Face::Inflow(_) => 2,
        Face::Outflow => 1,
        Face::Periodic => 0,
    };
    for z in 0..sz {
        for y in 0..sy {
            for x in 0..sx {
                let p = [x, y, z];
                if d.is_interior(p) {
                    continue;
                }
                let mut best: Option<Face> = None;
                // velocity of a wall cell: the sum over the wall faces it lies beyond
                let mut wall_u = [0.0f32; 3];
                for a in 0..3 {
                    let side = if p[a] == 0 {
                        0
                    } else if p[a] == n[a] + 1 {
                        1
                    } else {
                        continue;
                    };
                    let f = faces[a][side];
                    if let Face::MovingWall(v) = f {
                        wall_u = [wall_u[0] + v[0], wall_u[1] + v[1], wall_u[2] + v[2]];
                    }
                    if best.is_none_or(|b| rank(&f) > rank(&b)) {
                        best = Some(f);
                    }
                }
                let flag = match best.expect("halo cell lies beyond some face") {
                    Face::Wall | Face::MovingWall(_) if wall_u == [0.0; 3] => cell::SOLID,
                    Face::Wall | Face::MovingWall(_) => cell::make(cell::MOVING_WALL, boundary_id(velocities, wall_u)?),
                    Face::Inflow(v) => cell::make(cell::INFLOW, boundary_id(velocities, v)?),
                    Face::Outflow => cell::OUTFLOW,
                    Face::Periodic => {
                        let image = d.periodic_image([x, y, z]);
                        match lattice.kind(image) {
                            k if cell::is_open(k) => cell::GHOST,
                            _ => lattice.flags[image],
                        }
                    }
                };
                let idx = d.index(x, y, z);
                lattice.flags[idx] = flag;
            }
        }
    }
    Ok(())
}
