//! Assembly of a scene file into a lattice, its control layer and its
//! units: only what the scene declares is built (no force field without
//! control sets, no free-surface arrays without a free surface).
//!
//! Conversions (dx the cell size, dt the time step from the units check):
//! positions `p / dx` (cell `(i, j, k)` has its centre at `(i + ½) dx`),
//! velocities `v dt / dx`, `w_a dt² / dx`, `w_v dt`; control tracks run in
//! seconds of track time (`scale` = track seconds per step), windows and
//! fades in steps.

use super::control_sets::{build_sets, SceneRef, SetUnits};
use super::file::{read_shape, FaceKind, Scene, SceneError, ShapeEntry};
use crate::control::{ControlConfig, LbmControl};
use crate::geometry::Shape;
use crate::lbm::shapes::shape_mask;
use crate::lbm::{
    Collision, Face, FreeSurfaceConfig, LatticeUnits, LbmConfig, LbmSolver, Limits, Phase, PhysicalParams,
};
use crate::par::Par;
use glam::Vec3;

impl Scene {
    fn build_error(&self, what: impl Into<String>) -> SceneError {
        SceneError::Build {
            file: self.path.display().to_string(),
            what: what.into(),
        }
    }

    /// Cell size in m.
    pub fn dx(&self) -> f64 {
        self.file.domain.size.get_ref()[0] / *self.file.domain.resolution.get_ref() as f64
    }

    /// Interior cells.
    pub fn cells(&self) -> [usize; 3] {
        let size = self.file.domain.size.get_ref();
        let dx = self.dx();
        [0, 1, 2].map(|a| ((size[a] / dx).round() as usize).max(1))
    }

    fn les(&self) -> bool {
        self.file.fluid.les.unwrap_or(*self.file.fluid.free_surface.get_ref())
    }

    /// Lattice units, or the units check's refusal with the file named.
    ///
    /// # Errors
    /// [`SceneError::Build`] with the parameter to change.
    pub fn units(&self) -> Result<LatticeUnits, SceneError> {
        let f = &self.file.fluid;
        let p = PhysicalParams {
            domain_length: self.file.domain.size.get_ref()[0],
            resolution: *self.file.domain.resolution.get_ref() as usize,
            viscosity: *f.viscosity.get_ref(),
            gravity: *f.gravity.get_ref(),
            max_speed: *f.max_speed.get_ref(),
            dt: f.dt.as_ref().map(|d| *d.get_ref()),
            les: self.les(),
        };
        LatticeUnits::from_physical(&p, &Limits::default()).map_err(|e| self.units_error(e))
    }

    /// Steps for the scene's duration.
    ///
    /// # Errors
    /// As [`units`](Self::units).
    pub fn steps(&self) -> Result<u64, SceneError> {
        Ok(self.units()?.steps_for(*self.file.duration.get_ref()))
    }

    fn shape(&self, e: &ShapeEntry, table: &str, i: usize) -> Result<Shape, SceneError> {
        read_shape(e, table, i, self.dx(), &self.path, &self.text)
    }

    fn mask(&self, s: &LbmSolver, e: &ShapeEntry, table: &str, i: usize, par: &Par) -> Result<Vec<bool>, SceneError> {
        let shape = self.shape(e, table, i)?;
        // cell units: origin 0, cell size 1
        let m = shape_mask(s, &shape, Vec3::ZERO, 1.0, par).map_err(|e| self.build_error(e.to_string()))?;
        if !m.iter().any(|&c| c) {
            // an entry that would silently do nothing
            let [nx, ny, nz] = self.cells();
            let size = self.file.domain.size.get_ref();
            return Err(self.build_error(format!(
                "{}: the shape holds no cell centre of the {nx}×{ny}×{nz} lattice (domain [0, {}] × [0, {}] × \
                 [0, {}] m, dx = {:.4e} m); move it inside the domain or make it at least one cell thick",
                super::read::entry_label(e, table, i, &self.text),
                size[0],
                size[1],
                size[2],
                self.dx()
            )));
        }
        Ok(m)
    }

    /// The lattice at its initial state.
    ///
    /// # Errors
    /// [`SceneError`] naming the entry that cannot be built.
    pub fn solver(&self, par: &Par) -> Result<LbmSolver, SceneError> {
        let u = self.units()?;
        let f = &self.file;
        let face = |k: FaceKind| match k {
            FaceKind::Wall => [Face::Wall; 2],
            FaceKind::Periodic => [Face::Periodic; 2],
        };
        let mut collision = Collision::bgk(u.tau as f32);
        if self.les() {
            collision = collision.with_les(0.1);
        }
        let cfg = LbmConfig {
            size: self.cells(),
            faces: [face(f.domain.faces.x), face(f.domain.faces.y), face(f.domain.faces.z)],
            collision,
            body_force: u.gravity.map(|g| g as f32),
            force_field: f.control.as_ref().is_some_and(|c| !c.set.is_empty()),
        };
        let mut s = LbmSolver::new(cfg).map_err(|e| self.build_error(e.to_string()))?;
        let [nx, ny, _] = self.cells();
        let at = |m: &[bool], x: usize, y: usize, z: usize| m[x + nx * (y + ny * z)];
        for (i, e) in f.obstacle.iter().enumerate() {
            let m = self.mask(&s, e, "obstacle", i, par)?;
            s.add_obstacle(|x, y, z| at(&m, x, y, z));
        }
        for (i, e) in f.inflow.iter().enumerate() {
            let m = self.mask(&s, e, "inflow", i, par)?;
            let v = e.velocity.expect("checked").map(|c| u.speed_to_lattice(c) as f32);
            s.add_inflow(|x, y, z| at(&m, x, y, z), v).map_err(|err| {
                self.build_error(format!(
                    "{}: {err}",
                    super::read::entry_label(e, "inflow", i, &self.text)
                ))
            })?;
        }
        for (i, e) in f.outflow.iter().enumerate() {
            let m = self.mask(&s, e, "outflow", i, par)?;
            s.add_outflow(|x, y, z| at(&m, x, y, z));
        }
        if *f.fluid.free_surface.get_ref() {
            let masks = f
                .liquid
                .iter()
                .enumerate()
                .map(|(i, e)| self.mask(&s, e, "liquid", i, par))
                .collect::<Result<Vec<_>, _>>()?;
            if masks.is_empty() && f.inflow.is_empty() {
                return Err(self.build_error(format!(
                    "a free surface (`fluid.free_surface = true`, line {}) needs liquid to start from: add a \
                     `[[liquid]]` table with a `box`, `sphere` or `mesh` (e.g. `[[liquid]]` and below it \
                     `box = {{ min = [0.0, 0.0, 0.0], max = [0.1, 0.05, 0.1] }}`, in metres) or an `[[inflow]]`",
                    super::read::line_of(&self.text, f.fluid.free_surface.span().start)
                )));
            }
            // the cells the shapes make liquid (asked for open cells only), before an inflow's mouth is wetted
            let shaped = std::cell::Cell::new(0usize);
            s.enable_free_surface(FreeSurfaceConfig::default(), |x, y, z| {
                if masks.iter().any(|m| at(m, x, y, z)) {
                    shaped.set(shaped.get() + 1);
                    Phase::Liquid
                } else {
                    Phase::Gas
                }
            });
            if !masks.is_empty() && shaped.get() == 0 {
                return Err(self.build_error(
                    "the [[liquid]] shapes leave no liquid cell: every cell they cover is an obstacle, inflow or \
                     outflow cell; move them out of the [[obstacle]], [[inflow]] and [[outflow]] shapes",
                ));
            }
            if s.fluid_cells() == 0 {
                return Err(self.build_error(
                    "no liquid to start from: the [[inflow]] objects touch no open cell (they lie inside obstacles \
                     or other inflow and outflow cells) and there is no [[liquid]] shape; move an inflow next to open \
                     space or add a [[liquid]] shape",
                ));
            }
        }
        Ok(s)
    }

    /// The control layer, when the scene declares control sets.
    ///
    /// # Errors
    /// [`SceneError`] naming the set that cannot be built.
    pub fn control(&self, lbm: &LbmSolver, par: &Par) -> Result<Option<LbmControl>, SceneError> {
        let Some(c) = &self.file.control else {
            return Ok(None);
        };
        if c.set.is_empty() {
            return Ok(None);
        }
        let u = self.units()?;
        let units = SetUnits {
            len: u.dx,
            time: u.dt,
            default_spacing: 2.0 * u.dx,
        };
        let line = |o: usize| self.line(o);
        let at = SceneRef {
            path: &self.path,
            line: &line,
            text: &self.text,
        };
        let (sets, mode) = build_sets(c, &units, &at, par)?;
        let config = ControlConfig {
            mode,
            interval: c.interval_or(32),
            fade_gravity: c.fade_gravity,
            node_spacing: c.node_spacing.as_ref().map_or(0, |n| *n.get_ref() as usize),
            ..ControlConfig::lbm()
        };
        LbmControl::new(sets, config, lbm)
            .map(Some)
            .map_err(|e| self.build_error(e.to_string()))
    }
}
