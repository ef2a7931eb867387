//! Built-in scenes, runnable without a scene file.

use crate::control::{ControlMode, LbmControl};
use crate::lbm::{Collision, Face, LatticeUnits, LbmConfig, LbmSolver, Limits, PhysicalParams, UnitsError};
use crate::par::Par;

/// Names accepted by `detailflow run`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum BuiltinScene {
    /// Lid-driven cubic cavity (the default).
    Cavity,
    /// Free-surface dam break (Martin & Moyce 1952).
    DamBreak,
    /// Column splashing into a T-junction, steered left by control particles (paper Fig. 5).
    TJunction,
}

impl BuiltinScene {
    pub const NAMES: [&'static str; 3] = ["cavity", "dam_break", "t_junction"];

    pub fn parse(name: &str) -> Option<Self> {
        match name {
            "cavity" => Some(BuiltinScene::Cavity),
            "dam_break" => Some(BuiltinScene::DamBreak),
            "t_junction" => Some(BuiltinScene::TJunction),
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

/// `--control` values: `none` (no control particles), `off`, `direct`, `detail_preserving`.
///
/// # Errors
/// An unknown name, with the accepted ones.
pub fn parse_control(name: &str) -> Result<Option<ControlMode>, String> {
    match name {
        "none" => Ok(None),
        "off" => Ok(Some(ControlMode::Off)),
        "direct" => Ok(Some(ControlMode::Direct)),
        "detail_preserving" | "detail" => Ok(Some(ControlMode::DetailPreserving)),
        _ => Err(format!("--control {name}: use none, off, direct or detail_preserving")),
    }
}

/// Cells across the built-in T-junction when no resolution is given (the
/// lattice is 2n × n × n; the paper's is n = 120).
pub const DEFAULT_T_JUNCTION_RESOLUTION: usize = 48;

/// A built-in scene ready to run: its solver, units, length and how to report it.
pub enum Prepared {
    Cavity(Cavity),
    DamBreak(super::DamBreak),
    TJunction(super::TJunction),
    /// A scene file.
    File(Box<super::Scene>),
}

impl Prepared {
    /// Set up `scene` with `resolution` cells (and for scenes with control
    /// particles a control choice: `Some(None)` leaves them out, `None` keeps
    /// the scene's default) (across the cavity, or across the
    /// dam-break column; `None`: the scene's default), optional end time and
    /// the cavity's Reynolds number.
    ///
    /// # Errors
    /// A message naming the parameter to change.
    pub fn new(
        scene: BuiltinScene,
        resolution: Option<usize>,
        until: Option<f64>,
        reynolds: f64,
        control: Option<Option<ControlMode>>,
    ) -> Result<Self, String> {
        if control.is_some() && scene != BuiltinScene::TJunction {
            return Err("--control applies to scenes with control particles (t_junction)".into());
        }
        let control = control.unwrap_or(Some(ControlMode::DetailPreserving));
        if let Some(r) = resolution {
            if r < 4 {
                return Err(format!("--resolution {r} is too small: use at least 4 cells"));
            }
        }
        check_until(until)?;
        if !(reynolds.is_finite() && reynolds > 0.0) {
            return Err(format!("--reynolds must be a positive number, got {reynolds}"));
        }
        Ok(match scene {
            BuiltinScene::Cavity => {
                let mut c = Cavity {
                    reynolds,
                    ..Cavity::default()
                };
                if let Some(r) = resolution {
                    c.resolution = r;
                    c.depth = r;
                }
                if let Some(t) = until {
                    c.duration = t;
                }
                Prepared::Cavity(c)
            }
            BuiltinScene::DamBreak => {
                let mut d = super::DamBreak::default();
                if let Some(r) = resolution {
                    d.resolution = r;
                    d.depth = r;
                }
                if let Some(t) = until {
                    d.duration = t;
                }
                Prepared::DamBreak(d)
            }
            BuiltinScene::TJunction => {
                // the command's default: 96 × 48 × 48 cells for 0.8 s (seconds on two
                // cores); `--resolution 120` is the paper's 240 × 120 × 120
                let mut t = super::TJunction {
                    control,
                    resolution: DEFAULT_T_JUNCTION_RESOLUTION,
                    duration: 0.8,
                    ..super::TJunction::default()
                };
                if let Some(r) = resolution {
                    t.resolution = r;
                }
                if let Some(d) = until {
                    t.duration = d;
                }
                Prepared::TJunction(t)
            }
        })
    }

    /// The control layer the scene declares (`None`: the scene has none, and
    /// its lattice no force field).
    ///
    /// # Errors
    /// A control set-up error, as text.
    pub fn control(&self, s: &LbmSolver, par: &Par) -> Result<Option<LbmControl>, String> {
        match self {
            Prepared::TJunction(t) => t.control(s),
            Prepared::File(f) => f.control(s, par).map_err(|e| e.to_string()),
            _ => Ok(None),
        }
    }

    /// A scene file; `until` overrides its duration.
    ///
    /// # Errors
    /// The file's [`SceneError`](super::SceneError), as text.
    pub fn from_file(path: &std::path::Path, until: Option<f64>) -> Result<Self, String> {
        let scene = super::Scene::read(path).map_err(|e| e.to_string())?;
        Self::from_scene(scene, until)
    }

    /// A parsed scene file, `until` overriding its duration.
    ///
    /// # Errors
    /// A message for an `until` that is not a positive time.
    pub fn from_scene(mut scene: super::Scene, until: Option<f64>) -> Result<Self, String> {
        check_until(until)?;
        if let Some(t) = until {
            scene.file.duration = toml::Spanned::new(0..0, t);
        }
        Ok(Prepared::File(Box::new(scene)))
    }

    /// Tracer stride the scene asks for (scene files with `output.tracers`).
    pub fn tracer_stride(&self) -> Option<usize> {
        match self {
            Prepared::File(f) => f.file.output.tracers.as_ref().map(|t| *t.get_ref() as usize),
            _ => None,
        }
    }

    /// Frames per simulated second the scene asks for (scene files).
    pub fn fps(&self) -> Option<f64> {
        match self {
            Prepared::File(f) => Some(*f.file.output.fps.get_ref()),
            _ => None,
        }
    }

    /// Simulated seconds between checkpoint frames the scene asks for (scene files).
    pub fn checkpoint(&self) -> Option<f64> {
        match self {
            Prepared::File(f) => f.file.output.checkpoint.as_ref().map(|c| *c.get_ref()),
            _ => None,
        }
    }

    /// The scene file, for scenes read from one.
    pub fn file(&self) -> Option<&std::path::Path> {
        match self {
            Prepared::File(f) => Some(&f.path),
            _ => None,
        }
    }

    /// Scene name (a scene file's stem).
    pub fn name(&self) -> &str {
        match self {
            Prepared::File(f) => f.path.file_stem().and_then(|s| s.to_str()).unwrap_or("scene"),
            Prepared::Cavity(_) => "cavity",
            Prepared::DamBreak(_) => "dam_break",
            Prepared::TJunction(_) => "t_junction",
        }
    }

    /// Lattice units.
    ///
    /// # Errors
    /// A units error, as text.
    pub fn units(&self) -> Result<LatticeUnits, String> {
        match self {
            // τ = 0.3 N / Re + ½ with the chosen step: the scene's own options are what to change
            Prepared::Cavity(c) => {
                return c.units().map_err(|e| match e {
                    UnitsError::TauTooLarge { tau, limit, .. } => format!(
                        "scene `cavity`: relaxation time tau = {tau:.3} exceeds {limit} at Reynolds number {} on {} \
                         cells (the lid's viscosity is too high for the lattice): raise --reynolds to at least {:.3} \
                         or lower --resolution to at most {}",
                        c.reynolds,
                        c.resolution,
                        0.3 * c.resolution as f64 / (limit - 0.5),
                        ((limit - 0.5) * c.reynolds / 0.3).floor().max(1.0)
                    ),
                    e => format!("scene `cavity`: {e}"),
                })
            }
            Prepared::DamBreak(d) => d.units(),
            Prepared::TJunction(t) => t.units(),
            Prepared::File(f) => return f.units().map_err(|e| e.to_string()),
        }
        .map_err(|e| format!("scene `{}`: {e}", self.name()))
    }

    /// Steps to run.
    ///
    /// # Errors
    /// A units error, as text.
    pub fn steps(&self) -> Result<u64, String> {
        Ok(self.units()?.steps_for(match self {
            Prepared::Cavity(c) => c.duration,
            Prepared::DamBreak(d) => d.duration,
            Prepared::TJunction(t) => t.duration,
            Prepared::File(f) => *f.file.duration.get_ref(),
        }))
    }

    /// A solver at the initial state.
    ///
    /// # Errors
    /// A units or configuration error, as text.
    pub fn solver(&self, par: &Par) -> Result<LbmSolver, String> {
        match self {
            Prepared::Cavity(c) => c.solver(),
            Prepared::DamBreak(d) => d.solver(),
            Prepared::TJunction(t) => t.solver(),
            Prepared::File(f) => return f.solver(par).map_err(|e| e.to_string()),
        }
        .map_err(|e| format!("scene `{}`: {e}", self.name()))
    }

    /// What to change after a run stopped because the flow reached `lattice_speed`
    /// (see [`crate::world::Unstable::TooFast`]): the speed in m/s and the scene key that
    /// set the time step, with a value that keeps the lattice speed at the target 0.1
    /// ([`Limits`]). A scene file is named with the key's line.
    /// What to change so the time step allows a flow of `speed` m/s: the scene key that sets
    /// the step (`fluid.dt` when given, else `fluid.max_speed`), or for a built-in scene, that it
    /// cannot (its options do not set the step).
    pub fn step_advice(&self, units: &LatticeUnits, speed: f64) -> String {
        let target = Limits::default().target_lattice_speed;
        match self {
            Prepared::File(f) => match &f.file.fluid.dt {
                Some(dt) => format!(
                    "set `fluid.dt` (now {:.3e} s, line {}) to at most {:.3e} s",
                    dt.get_ref(),
                    f.line(dt.span().start),
                    target * units.dx / speed
                ),
                None => format!(
                    "raise `fluid.max_speed` (line {}) to at least {:.2} m/s",
                    f.line(f.file.fluid.max_speed.span().start),
                    (speed * 1.25 * 100.0).ceil() / 100.0
                ),
            },
            _ => "this built-in scene's options do not set the time step: slow the track".into(),
        }
    }

    pub fn speed_advice(&self, units: &LatticeUnits, lattice_speed: f32) -> String {
        let reached = f64::from(lattice_speed) * units.dx / units.dt;
        let target = Limits::default().target_lattice_speed;
        match self {
            Prepared::File(f) => {
                let path = f.path.display();
                match &f.file.fluid.dt {
                    Some(dt) => format!(
                        "the flow reached {reached:.3} m/s, which `fluid.dt` = {:.3e} s ({path}, line {}) turns into \
                         lattice speed {lattice_speed:.3} at dx {:.3e} m: set `fluid.dt` to at most {:.3e} s",
                        dt.get_ref(),
                        f.line(dt.span().start),
                        units.dx,
                        target * units.dx / reached
                    ),
                    None => {
                        let m = &f.file.fluid.max_speed;
                        format!(
                            "the flow reached {reached:.3} m/s, above `fluid.max_speed` = {} m/s ({path}, line {}) that \
                             the time step was chosen for: raise `fluid.max_speed` to at least {:.2} m/s",
                            m.get_ref(),
                            f.line(m.span().start),
                            (reached * 1.25 * 100.0).ceil() / 100.0
                        )
                    }
                }
            }
            _ => format!(
                "the flow reached {reached:.3} m/s, above the {:.3} m/s this built-in scene chose its time step for",
                units.max_speed * units.dx / units.dt
            ),
        }
    }

    /// One line describing the set-up.
    pub fn describe(&self, units: &LatticeUnits) -> String {
        match self {
            Prepared::Cavity(c) => format!(
                "cavity: {}x{}x{} cells, Re {}, tau {:.4}, lid {:.3} (lattice), dt {:.3e} s",
                c.resolution, c.resolution, c.depth, c.reynolds, units.tau, units.max_speed, units.dt
            ),
            Prepared::DamBreak(d) => {
                let [nx, ny, nz] = d.size();
                format!(
                    "dam_break: {nx}x{ny}x{nz} cells, column {} cells wide (a = {:.4} m), tau {:.5} + LES, dt {:.3e} s",
                    d.resolution, d.width, units.tau, units.dt
                )
            }
            Prepared::File(f) => {
                let [nx, ny, nz] = f.cells();
                let sets = f.file.control.as_ref().map_or(0, |c| c.set.len());
                format!(
                    "{}: {nx}x{ny}x{nz} cells, dx {:.3e} m, tau {:.5}{}, dt {:.3e} s, {sets} control set(s)",
                    f.path.display(),
                    units.dx,
                    units.tau,
                    if *f.file.fluid.free_surface.get_ref() {
                        ", free surface"
                    } else {
                        ""
                    },
                    units.dt
                )
            }
            Prepared::TJunction(t) => {
                let [nx, ny, nz] = t.size();
                format!(
                    "t_junction: {nx}x{ny}x{nz} cells, {} control particles ({}), tau {:.5} + LES, dt {:.3e} s",
                    if t.control.is_some() { t.per_axis.pow(3) } else { 0 },
                    t.control.map_or("no control", |m| m.name()),
                    units.tau,
                    units.dt
                )
            }
        }
    }

    /// Scene-specific results: (label, value) pairs for the summary.
    pub fn report(&self, s: &LbmSolver, units: &LatticeUnits) -> Vec<(&'static str, f64)> {
        match self {
            Prepared::Cavity(c) => {
                let n = c.resolution;
                let lid = units.max_speed as f32;
                let umin = (0..n)
                    .map(|y| s.moments(n / 2, y, c.depth / 2).u[0] / lid)
                    .fold(f32::INFINITY, f32::min);
                vec![("centre_line_min_u", umin as f64)]
            }
            Prepared::DamBreak(d) => {
                let t = s.time() as f64 * units.dt;
                let tt = d.dimensionless_time(t);
                let z = d.front(s);
                let mut v = vec![("time_T", tt), ("front_Z", z)];
                if let Some(mm) = super::dam_break::martin_moyce(2.25, tt) {
                    v.push(("martin_moyce_Z", mm));
                }
                v
            }
            Prepared::File(f) if f.file.output.halves.as_ref().is_some_and(|h| *h.get_ref()) => {
                halves_results(super::t_junction::liquid_halves(s))
            }
            Prepared::File(_) => vec![],
            Prepared::TJunction(t) => halves_results(t.left_right(s)),
        }
    }
}

/// The liquid left and right of the x midplane as results (the T-junction's, and a scene file's
/// with `[output] halves = true`).
fn halves_results((l, r): (f64, f64)) -> Vec<(&'static str, f64)> {
    vec![
        ("liquid_left", l),
        ("liquid_right", r),
        ("left_share", l / (l + r).max(1e-30)),
    ]
}

/// `--until`: a positive, finite simulated time in s (shared by `run`, its SPH path and `batch`).
///
/// # Errors
/// The message naming the flag and the value.
pub fn check_until(until: Option<f64>) -> Result<(), String> {
    match until {
        Some(t) if !(t.is_finite() && t > 0.0) => Err(format!("--until must be a positive time in s, got {t}")),
        _ => Ok(()),
    }
}

/// `--fps` (or a scene's frame rate): finite and ≥ 0, 0 writing no frames.
///
/// # Errors
/// The message naming the flag and the value.
pub fn check_fps(fps: Option<f64>) -> Result<(), String> {
    match fps {
        Some(f) if !(f.is_finite() && f >= 0.0) => Err(format!("--fps must be a non-negative number, got {f}")),
        _ => Ok(()),
    }
}
