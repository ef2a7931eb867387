//! Scene files (TOML, schema version 1): what a run simulates, in physical
//! units, read with every unknown key, wrong type and out-of-range value
//! refused with the file, line, key and the accepted range.
//!
//! ```toml
//! solver = "lbm"            # the lattice Boltzmann solver ("sph": see [`super::sph_file`])
//! duration = 1.0            # simulated time in s
//!
//! [domain]
//! size = [2.4, 1.2, 1.2]    # m; the domain spans [0, size]
//! resolution = 120          # cells along x (cell size = size[0] / resolution)
//! faces = { x = "wall", y = "wall", z = "wall" }   # "wall" or "periodic" per axis
//!
//! [fluid]
//! viscosity = 1e-6          # m²/s
//! gravity = [0.0, -9.81, 0.0]   # m/s²
//! max_speed = 3.0           # m/s, the fastest flow expected: sets the time step
//! free_surface = true       # liquid only inside [[liquid]] shapes (false: the whole domain is fluid)
//! les = true                # Smagorinsky LES (default true with a free surface)
//!
//! [[liquid]]                # initial liquid: box, sphere or closed mesh (OBJ/STL, metres)
//! box = { min = [0.9, 0.6, 0.4], max = [1.5, 1.15, 0.8] }
//!
//! [[obstacle]]
//! sphere = { centre = [0.4, 0.2, 0.6], radius = 0.1 }
//!
//! [control]
//! mode = "detail_preserving"    # off | direct | detail_preserving
//! interval = 32                  # steps between force updates
//! fade_gravity = false
//! node_spacing = 0               # raster: 1 every cell, 2 kernel nodes two cells apart, 0 (default) 2 when every h ≥ 16 cells (≥ 24 for sets with w_a ≠ 0)
//!
//! [[control.set]]
//! name = "left"
//! points = [[0.3, 0.1, 0.6], [0.5, 0.1, 0.6]]   # or: grid = { min, max, count }, sphere = { centre, radius },
//!                                               # mesh = "target.obj", recording = { file, field, every, scale, offset },
//!                                               # rotating_column = { axis = [x, z], y = [y0, y1], radius, omega },
//!                                               # vortex_ring = { centre, axis, ring, core, swirl, travel }
//! velocity = [-1.0, 0.0, 0.0]   # m/s (points, grid and spheres without a path)
//! # path = { times = [0.0, 1.0], offsets = [[0.0, 0.0, 0.0], [0.2, 0.0, 0.0]] }   # s, m: moves the cloud of
//! #                             # points, grid, sphere or a still mesh along keyframes (velocities from the motion)
//! spacing = 0.1                 # m, sample spacing (default: measured); radius = 2.5 × spacing
//! w_a = 0.0                     # m/s², attraction (< 0 repels)
//! w_v = 20.0                    # 1/s, velocity strength
//! start = 0.0                   # s; also end, fade_in, fade_out, offset, scale, reverse
//!
//! [output]
//! fps = 25                  # frames per simulated second in DIR/run.dfd; 0: no dump (as `run --fps 0`)
//! tracers = 2               # optional: a tracer in every 2nd liquid cell per axis, written per frame
//! checkpoint = 2.0          # optional: a checkpoint frame every 2 s of simulated time (`run --resume`)
//! halves = true             # optional: report the liquid left and right of the x midplane (`left_share`)
//! ```
//!
//! `output.fps = 0` means what `run --fps 0` means: the run writes no frame
//! dump, only its summary; `output.checkpoint` and `output.tracers`, which
//! are written into the dump, are then refused at their line.
//!
//! Lengths are metres, times seconds, velocities m/s throughout; the
//! assembly ([`super::assemble`]) converts them to lattice units. Keys of SPH
//! scenes (`[sph]`, `domain.walls`) are refused here with a message saying
//! they apply only to `solver = "sph"`;
//! [`AnyScene::read`](super::AnyScene::read) reads either kind.
//!
//! **SPH scenes** (`solver = "sph"`, read by [`super::sph_file`], assembled by
//! [`super::assemble_sph`]): the same `duration`, `[[liquid]]`, `[[obstacle]]`,
//! `[control]`/`[[control.set]]` and `[output]` tables, a tank instead of a
//! lattice and the solver's own `[sph]` table:
//!
//! ```toml
//! solver = "sph"
//! duration = 1.0                # simulated time in s
//!
//! [domain]
//! size = [1.6, 0.8, 0.4]        # m; the inside of the tank spans [0, size]
//! walls = "closed"              # "closed" | "open_top" | "none": tank walls as boundary particles
//!
//! [fluid]
//! viscosity = 1e-6              # m²/s, kinematic (0 leaves the viscosity pass out)
//! gravity = [0.0, -9.81, 0.0]   # m/s²
//! density = 1000.0              # kg/m³, rest density ρ0
//!
//! [sph]
//! spacing = 0.02                # m, particle spacing d (support radius h = 2 d);
//!                               #   accepted 1e-4 ..= 1 m, 4 ..= 2048 spacings along each axis
//! pressure = "dfsph"            # "dfsph" (default) | "wcsph" (Tait) | "mueller" (Müller 2003 EOS)
//! density_error = 5e-4          # dfsph: mean compression tolerance (fraction, 5e-4 = 0.05 %)
//! wall_pressure = false         # dfsph: tank walls carry pressure rows of their own, solved with the
//!                               #   fluid's (Band et al. 2018; hydrostatic profile within 2–9 % instead of
//!                               #   10–21 %, 16–27 % dearer per step)
//! sound_speed = 30.0            # wcsph: numerical speed of sound in m/s (≈ 10 × the fastest flow;
//!                               #   default 10 √(2 |g| size[1]))
//! stiffness = 1000.0            # mueller: gas constant k in m²/s² (default the square of that speed)
//! cfl = 0.4                     # CFL number λ of the adaptive time step, (0, 1]
//! dt_min = 1e-5                 # s, smallest time step
//! dt_max = 5e-3                 # s, largest time step (wcsph, mueller: capped at 0.4 h / c,
//!                               #   c = sound_speed or √stiffness)
//! xsph = 0.0                    # XSPH velocity smoothing, 0 ..= 1 (0 leaves it out)
//! wall_viscosity = 0.0          # m²/s, viscosity ν_b of the fluid against the walls, 0 ..= 1: no-slip
//!                               #   walls with a boundary layer (0: free-slip walls, the pass left out)
//! surface_tension = 0.0         # Akinci 2013 cohesion + curvature γ, 0 ..= 10 (0 leaves it out;
//!                               #   the normals are then not allocated)
//!
//! [[liquid]]                    # initial liquid: box, sphere or closed mesh (OBJ/STL/PLY, metres),
//! box = { min = [0.0, 0.0, 0.0], max = [0.4, 0.8, 0.4] }   # sampled on the particle lattice
//! velocity = [0.0, 0.0, 0.0]    # m/s, initial velocity (optional)
//!
//! [[obstacle]]                  # box: a solid of boundary particles on the lattice, layers h deep;
//! box = { min = [0.7, 0.0, 0.15], max = [0.8, 0.2, 0.25] }  # sphere / closed mesh: surface samples
//!
//! [control]                     # as for LBM scenes (paper §3)
//! mode = "detail_preserving"    # off | direct | detail_preserving
//! interval = 4                  # steps between force updates (default 4 for SPH: the change over them at once)
//! fade_gravity = true           # fade gravity inside attraction zones
//!
//! [[control.set]]               # points | grid | sphere | mesh (+ sequence) | recording, as for LBM
//! name = "shape"
//! mesh = "../meshes/bend/bend_000.obj"
//! sequence = { pattern = "../meshes/bend/bend_{:03}.obj", frames = [0, 24], fps = 12 }
//! spacing = 0.02                # m, sample spacing (default 2 d); radius = 2.5 × spacing (m)
//! w_a = 300.0                   # m/s², attraction
//! w_v = 10.0                    # 1/s, velocity strength
//! start = 0.0                   # s; also end, fade_in, fade_out, offset, scale, reverse
//!
//! [output]
//! fps = 25                      # frames per simulated second in DIR/run.dfd; 0: no dump (as `run --fps 0`)
//! checkpoint = 0.2              # optional: every round(0.2 × fps)-th frame a checkpoint (`run --resume`)
//! ```
//!
//! Keys that apply only to LBM scenes are refused in SPH scenes, naming the
//! line and what to use instead: `domain.resolution` (→ `sph.spacing`),
//! `domain.faces` (→ `domain.walls`), `fluid.max_speed`, `fluid.dt` (→
//! `sph.cfl`, `sph.dt_min`, `sph.dt_max`), `fluid.free_surface`, `fluid.les`,
//! `[[inflow]]`, `[[outflow]]`, `output.tracers`; a pressure solver's key
//! (`density_error`, `wall_pressure`, `sound_speed`, `stiffness`) is refused for another
//! solver.

pub use super::file_control::{
    Control, GridSource, MeshSequence, PathSource, RecordingSource, RotatingColumnSource, SetEntry, SphereSource,
    VortexRingSource,
};
use serde::de::IgnoredAny;
use serde::Deserialize;
use std::path::{Path, PathBuf};
use thiserror::Error;
use toml::Spanned;

/// A scene file that cannot be used: the message names the file, the line
/// and the key, and what to change.
#[derive(Debug, Error)]
pub enum SceneError {
    // not `source`: the message holds the reason, and an error chain would repeat it
    #[error("{file}: cannot read: {reason}")]
    Read { file: String, reason: std::io::Error },
    #[error("{file}: {message}")]
    Parse { file: String, message: String },
    #[error("{file}:{line}: `{key}` = {value}: {what}")]
    Range {
        file: String,
        line: usize,
        key: String,
        value: String,
        what: String,
    },
    #[error("{file}: {what}")]
    Build { file: String, what: String },
    /// A key of the other solver's schema.
    #[error("{file}:{line}: `{key}`: {what}")]
    Misplaced {
        file: String,
        line: usize,
        key: String,
        what: String,
    },
}

/// `wall` or `periodic`.
#[derive(Clone, Copy, Debug, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum FaceKind {
    Wall,
    Periodic,
}

#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Faces {
    #[serde(default = "wall")]
    pub x: FaceKind,
    #[serde(default = "wall")]
    pub y: FaceKind,
    #[serde(default = "wall")]
    pub z: FaceKind,
}

fn wall() -> FaceKind {
    FaceKind::Wall
}

impl Default for Faces {
    fn default() -> Self {
        Self {
            x: FaceKind::Wall,
            y: FaceKind::Wall,
            z: FaceKind::Wall,
        }
    }
}

#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Domain {
    #[serde(deserialize_with = "super::exact::spanned_xyz")]
    pub size: Spanned<[f64; 3]>,
    pub resolution: Spanned<i64>,
    #[serde(default)]
    pub faces: Faces,
    /// SPH only (refused here).
    pub walls: Option<Spanned<IgnoredAny>>,
}

#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Fluid {
    pub viscosity: Spanned<f64>,
    #[serde(default = "no_gravity", deserialize_with = "super::exact::spanned_xyz")]
    pub gravity: Spanned<[f64; 3]>,
    pub max_speed: Spanned<f64>,
    #[serde(default)]
    pub dt: Option<Spanned<f64>>,
    #[serde(default = "no_free_surface")]
    pub free_surface: Spanned<bool>,
    #[serde(default)]
    pub les: Option<bool>,
}

/// `fluid.free_surface` left unset: none.
pub(crate) fn no_free_surface() -> Spanned<bool> {
    Spanned::new(0..0, false)
}

/// `fluid.gravity` left unset: none.
pub(crate) fn no_gravity() -> Spanned<[f64; 3]> {
    Spanned::new(0..0, [0.0; 3])
}

#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BoxShape {
    #[serde(deserialize_with = "super::exact::xyz")]
    pub min: [f64; 3],
    #[serde(deserialize_with = "super::exact::xyz")]
    pub max: [f64; 3],
}

#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SphereShape {
    #[serde(deserialize_with = "super::exact::xyz")]
    pub centre: [f64; 3],
    pub radius: Spanned<f64>,
}

/// One of `box`, `sphere`, `mesh` (exactly one).
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ShapeEntry {
    #[serde(rename = "box")]
    pub cuboid: Option<Spanned<BoxShape>>,
    pub sphere: Option<Spanned<SphereShape>>,
    pub mesh: Option<Spanned<String>>,
    /// Inflow velocity in m/s (`[[inflow]]` only).
    #[serde(default, deserialize_with = "super::exact::opt_xyz")]
    pub velocity: Option<[f64; 3]>,
}

#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Output {
    #[serde(default = "fps")]
    pub fps: Spanned<f64>,
    /// Record massless tracers, one in every `tracers`-th liquid cell along
    /// each axis at the start, advected each step and written with every
    /// frame (field `tracers`, cell units): a run whose dump can drive
    /// another through a `recording` control set (paper §3.1).
    #[serde(default)]
    pub tracers: Option<Spanned<i64>>,
    /// Simulated seconds between checkpoint frames (the state `run --resume` continues
    /// from); none by default.
    #[serde(default)]
    pub checkpoint: Option<Spanned<f64>>,
    /// Report the liquid in the lower and the upper half of the lattice along
    /// x at the end (`liquid_left`, `liquid_right`, `left_share` in
    /// `summary.json` and `batch.json`, as the built-in `t_junction` does), so a
    /// sweep over a T-junction scene file can compare where the liquid went.
    #[serde(default)]
    pub halves: Option<Spanned<bool>>,
}

fn fps() -> Spanned<f64> {
    Spanned::new(0..0, 25.0)
}

impl Default for Output {
    fn default() -> Self {
        Self {
            fps: fps(),
            tracers: None,
            checkpoint: None,
            halves: None,
        }
    }
}

/// A parsed scene file (schema version 1).
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SceneFile {
    pub solver: Spanned<String>,
    pub duration: Spanned<f64>,
    pub domain: Domain,
    pub fluid: Fluid,
    #[serde(default)]
    pub liquid: Vec<ShapeEntry>,
    #[serde(default)]
    pub obstacle: Vec<ShapeEntry>,
    #[serde(default)]
    pub inflow: Vec<ShapeEntry>,
    #[serde(default)]
    pub outflow: Vec<ShapeEntry>,
    pub control: Option<Control>,
    #[serde(default)]
    pub output: Output,
    /// SPH only (refused here).
    pub sph: Option<Spanned<IgnoredAny>>,
}

/// The scene, where it came from, and its source text (for line numbers).
#[derive(Clone, Debug)]
pub struct Scene {
    pub file: SceneFile,
    pub path: PathBuf,
    pub text: String,
}

pub(crate) use super::read::{line_of, parse_toml, range_error_at, read_shape, read_text, relative_to};

impl Scene {
    /// Read and check `path`.
    ///
    /// # Errors
    /// [`SceneError`] naming the file, line and key.
    pub fn read(path: &Path) -> Result<Self, SceneError> {
        let text = read_text(path)?;
        Self::parse(&text, path)
    }

    /// Parse and check scene text (`path` names it in messages and anchors relative files).
    ///
    /// # Errors
    /// [`SceneError`] naming the file, line and key.
    pub fn parse(text: &str, path: &Path) -> Result<Self, SceneError> {
        if let Some(s) = super::sph_file::solver_of(text).filter(|s| s.get_ref() == "sph") {
            return Err(SceneError::Range {
                file: path.display().to_string(),
                line: 1 + text[..s.span().start.min(text.len())].matches('\n').count(),
                key: "solver".into(),
                value: "\"sph\"".into(),
                what: "an SPH scene: read it with `scene::AnyScene::read` or `scene::SphScene::read`".into(),
            });
        }
        let file: SceneFile = parse_toml(text, path)?;
        let scene = Self {
            file,
            path: path.to_path_buf(),
            text: text.to_string(),
        };
        scene.check()?;
        Ok(scene)
    }

    /// Line (1-based) of a byte offset.
    pub fn line(&self, offset: usize) -> usize {
        line_of(&self.text, offset)
    }

    /// A range error at `span`.
    pub fn range_error(
        &self,
        span: std::ops::Range<usize>,
        key: &str,
        value: impl std::fmt::Display,
        what: &str,
    ) -> SceneError {
        range_error_at(&self.path, &self.text, span, key, value, what)
    }

    /// A file next to the scene file (absolute paths stay as they are).
    pub fn relative(&self, p: &str) -> PathBuf {
        relative_to(&self.path, p)
    }

    fn check(&self) -> Result<(), SceneError> {
        let f = &self.file;
        if f.solver.get_ref() != "lbm" {
            let what = if f.solver.get_ref() == "sph" {
                "an SPH scene: read it with `scene::AnyScene::read` or `scene::SphScene::read`"
            } else {
                "accepted: \"lbm\" or \"sph\""
            };
            return Err(self.range_error(f.solver.span(), "solver", format!("{:?}", f.solver.get_ref()), what));
        }
        let sph_only = |key: &str, span: std::ops::Range<usize>| SceneError::Misplaced {
            file: self.path.display().to_string(),
            line: self.line(span.start),
            key: key.to_string(),
            what: "applies only to SPH scenes (solver = \"sph\"); remove it from this LBM scene".into(),
        };
        if let Some(s) = &f.sph {
            return Err(sph_only("[sph]", s.span()));
        }
        if let Some(w) = &f.domain.walls {
            return Err(sph_only("domain.walls", w.span()));
        }
        let pos = |s: &Spanned<f64>, key: &str| -> Result<(), SceneError> {
            let v = *s.get_ref();
            if v > 0.0 && v.is_finite() {
                Ok(())
            } else {
                Err(self.range_error(s.span(), key, v, "must be a positive finite number"))
            }
        };
        pos(&f.duration, "duration")?;
        let size = f.domain.size.get_ref();
        if size.iter().any(|&c| !(c > 0.0 && c.is_finite())) {
            return Err(self.range_error(
                f.domain.size.span(),
                "domain.size",
                format!("{size:?}"),
                "every extent must be positive (m)",
            ));
        }
        let res = *f.domain.resolution.get_ref();
        if !(4..=4096).contains(&res) {
            return Err(self.range_error(
                f.domain.resolution.span(),
                "domain.resolution",
                res,
                "accepted range 4 ..= 4096 cells along x",
            ));
        }
        let dx = size[0] / res as f64;
        for (a, &c) in size.iter().enumerate().skip(1) {
            let n = (c / dx).round();
            if n < 1.0 || n > 4096.0 {
                return Err(self.range_error(
                    f.domain.size.span(),
                    "domain.size",
                    format!("{size:?}"),
                    &format!("axis {a} gives {n} cells at dx = {dx:.4e} m; accepted 1 ..= 4096"),
                ));
            }
        }
        pos(&f.fluid.viscosity, "fluid.viscosity")?;
        pos(&f.fluid.max_speed, "fluid.max_speed")?;
        if let Some(dt) = &f.fluid.dt {
            pos(dt, "fluid.dt")?;
        }
        if let Some(e) = super::read::gravity_error(&self.path, &self.text, &f.fluid.gravity) {
            return Err(e);
        }
        for (table, list) in [
            ("liquid", &f.liquid),
            ("obstacle", &f.obstacle),
            ("inflow", &f.inflow),
            ("outflow", &f.outflow),
        ] {
            for (i, e) in list.iter().enumerate() {
                let entry = super::read::entry_label(e, table, i, &self.text);
                let n =
                    usize::from(e.cuboid.is_some()) + usize::from(e.sphere.is_some()) + usize::from(e.mesh.is_some());
                if n != 1 {
                    return Err(SceneError::Build {
                        file: self.path.display().to_string(),
                        what: format!("{entry}: give exactly one of `box`, `sphere`, `mesh` (got {n})"),
                    });
                }
                if let Some(s) = &e.sphere {
                    pos(&s.get_ref().radius, &format!("{table}.sphere.radius"))?;
                }
                if (table == "inflow") != e.velocity.is_some() {
                    return Err(SceneError::Build {
                        file: self.path.display().to_string(),
                        what: format!("{entry}: `velocity` belongs to [[inflow]] entries (m/s) and is required there"),
                    });
                }
                // the time step is chosen for `fluid.max_speed`: an inflow must not outrun it
                if let Some(v) = e.velocity {
                    let max = *f.fluid.max_speed.get_ref();
                    let speed = v.iter().map(|c| c * c).sum::<f64>().sqrt();
                    if !(speed <= max) {
                        return Err(SceneError::Build {
                            file: self.path.display().to_string(),
                            what: format!(
                                "{entry}: `velocity` = {v:?} ({speed} m/s) is not a speed within \
                                 `fluid.max_speed` = {max} m/s, the speed the time step is chosen for; lower the \
                                 inflow or raise `fluid.max_speed`"
                            ),
                        });
                    }
                }
            }
        }
        if let Some(e) = f.liquid.first().filter(|_| !*f.fluid.free_surface.get_ref()) {
            return Err(SceneError::Build {
                file: self.path.display().to_string(),
                what: format!(
                    "{}: liquid shapes need `fluid.free_surface = true` (without a free surface the whole domain \
                     is fluid): set `free_surface = true` in [fluid], or remove the [[liquid]] entries",
                    super::read::entry_label(e, "liquid", 0, &self.text)
                ),
            });
        }
        super::read::check_output(&self.path, &self.text, &f.output)?;
        if let Some(t) = &f.output.tracers {
            let v = *t.get_ref();
            if !(1..=64).contains(&v) {
                return Err(self.range_error(
                    t.span(),
                    "output.tracers",
                    v,
                    "accepted range 1 ..= 64 (one tracer per that many cells along each axis)",
                ));
            }
        }
        if let Some(c) = &f.control {
            super::control_sets::check_control(c, &|s, k, v, w| self.range_error(s, k, v, w), &self.path, &self.text)?;
            // a control velocity beyond the speed the time step is chosen for drives the flow past it
            let max = *f.fluid.max_speed.get_ref();
            for (i, set) in c.set.iter().enumerate() {
                let speed = set.velocity.iter().map(|c| c * c).sum::<f64>().sqrt();
                if !(speed <= max) {
                    return Err(SceneError::Build {
                        file: self.path.display().to_string(),
                        what: format!(
                            "{}: `velocity` = {:?} ({speed} m/s) is beyond `fluid.max_speed` = {max} m/s \
                             (line {}), the speed the time step is chosen for; lower it or raise `fluid.max_speed`",
                            super::read::set_label(&set.name, i, &self.text),
                            set.velocity,
                            self.line(f.fluid.max_speed.span().start)
                        ),
                    });
                }
            }
        }
        Ok(())
    }
}
