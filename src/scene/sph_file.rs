//! SPH scene files (`solver = "sph"`, schema version 1): a tank of boundary
//! particles, liquid blocks sampled on the particle lattice, obstacles,
//! control sets and output, in physical units. As for LBM scenes
//! ([`super::file`]), unknown keys and wrong types are refused with toml's
//! line and column, range errors name `file:line: key = value: accepted
//! range`, and keys that apply only to LBM scenes are refused with a message
//! saying so (and the LBM reader refuses `[sph]` and `domain.walls`).
//!
//! The keys, with their units, are documented with the LBM schema in
//! [`super::file`] (section "SPH scenes").
//!
//! LBM-only keys, refused here: `domain.resolution`, `domain.faces`,
//! `fluid.max_speed`, `fluid.dt` (SPH steps adapt: `sph.dt_min`, `sph.dt_max`,
//! `sph.cfl`), `fluid.free_surface`, `fluid.les`, `[[inflow]]`,
//! `[[outflow]]`, `output.tracers`. The assembly is
//! [`super::assemble_sph`].

// Negated comparisons (`!(x > 0.0)`) reject NaN on purpose.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

use super::control_sets::check_control;
use super::file::{
    line_of, parse_toml, range_error_at, read_text, relative_to, Control, Output, Scene, SceneError, ShapeEntry,
};
use serde::de::IgnoredAny;
use serde::Deserialize;
use std::ops::Range;
use std::path::{Path, PathBuf};
use toml::Spanned;

/// How the tank around the domain is walled.
#[derive(Clone, Copy, Debug, Deserialize, PartialEq, Eq, Default)]
#[serde(rename_all = "snake_case")]
pub enum Walls {
    /// Six walls.
    #[default]
    Closed,
    /// No wall at `y = size[1]`; the particle domain extends one tank height above.
    OpenTop,
    /// No walls: particles that leave the domain stop the run.
    None,
}

#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SphDomain {
    #[serde(deserialize_with = "super::exact::spanned_xyz")]
    pub size: Spanned<[f64; 3]>,
    #[serde(default)]
    pub walls: Walls,
    pub resolution: Option<Spanned<IgnoredAny>>,
    pub faces: Option<Spanned<IgnoredAny>>,
}

#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SphFluid {
    #[serde(default = "zero")]
    pub viscosity: Spanned<f64>,
    #[serde(default = "super::file::no_gravity", deserialize_with = "super::exact::spanned_xyz")]
    pub gravity: Spanned<[f64; 3]>,
    #[serde(default = "water")]
    pub density: Spanned<f64>,
    pub max_speed: Option<Spanned<IgnoredAny>>,
    pub dt: Option<Spanned<IgnoredAny>>,
    pub free_surface: Option<Spanned<IgnoredAny>>,
    pub les: Option<Spanned<IgnoredAny>>,
}

fn zero() -> Spanned<f64> {
    Spanned::new(0..0, 0.0)
}
fn water() -> Spanned<f64> {
    Spanned::new(0..0, 1000.0)
}

/// The `[sph]` table: the solver's parameters.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SphParams {
    pub spacing: Spanned<f64>,
    #[serde(default = "dfsph")]
    pub pressure: Spanned<String>,
    pub density_error: Option<Spanned<f64>>,
    /// DFSPH: lattice wall samples carry pressure rows of their own (`DfsphConfig::wall_pressure`).
    pub wall_pressure: Option<Spanned<bool>>,
    pub sound_speed: Option<Spanned<f64>>,
    pub stiffness: Option<Spanned<f64>>,
    #[serde(default = "cfl")]
    pub cfl: Spanned<f64>,
    #[serde(default = "dt_min")]
    pub dt_min: Spanned<f64>,
    #[serde(default = "dt_max")]
    pub dt_max: Spanned<f64>,
    #[serde(default = "zero")]
    pub xsph: Spanned<f64>,
    /// Kinematic viscosity against the walls, m²/s (`SphConfig::wall_viscosity`; 0: free-slip walls).
    #[serde(default = "zero")]
    pub wall_viscosity: Spanned<f64>,
    #[serde(default = "zero")]
    pub surface_tension: Spanned<f64>,
}

fn dfsph() -> Spanned<String> {
    Spanned::new(0..0, "dfsph".into())
}
fn cfl() -> Spanned<f64> {
    Spanned::new(0..0, 0.4)
}
fn dt_min() -> Spanned<f64> {
    Spanned::new(0..0, 1e-5)
}
fn dt_max() -> Spanned<f64> {
    Spanned::new(0..0, 5e-3)
}

/// A parsed SPH scene file.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SphSceneFile {
    pub solver: Spanned<String>,
    pub duration: Spanned<f64>,
    pub domain: SphDomain,
    #[serde(default = "still")]
    pub fluid: SphFluid,
    pub sph: SphParams,
    #[serde(default)]
    pub liquid: Vec<ShapeEntry>,
    #[serde(default)]
    pub obstacle: Vec<ShapeEntry>,
    pub inflow: Option<Spanned<IgnoredAny>>,
    pub outflow: Option<Spanned<IgnoredAny>>,
    pub control: Option<Control>,
    #[serde(default)]
    pub output: Output,
}

fn still() -> SphFluid {
    SphFluid {
        viscosity: zero(),
        gravity: super::file::no_gravity(),
        density: water(),
        max_speed: None,
        dt: None,
        free_surface: None,
        les: None,
    }
}

/// An SPH scene, where it came from, and its source text (for line numbers).
#[derive(Clone, Debug)]
pub struct SphScene {
    pub file: SphSceneFile,
    pub path: PathBuf,
    pub text: String,
}

/// A scene file of either solver.
#[derive(Clone, Debug)]
pub enum AnyScene {
    Lbm(Box<Scene>),
    Sph(Box<SphScene>),
}

#[derive(Deserialize)]
struct Header {
    solver: Option<Spanned<String>>,
}

/// The `solver` key of scene text, when the text is TOML and has one.
pub(crate) fn solver_of(text: &str) -> Option<Spanned<String>> {
    toml::from_str::<Header>(text).ok().and_then(|h| h.solver)
}

impl AnyScene {
    /// Read `path` and check it against the schema its `solver` names.
    ///
    /// # Errors
    /// [`SceneError`] naming the file, line and key.
    pub fn read(path: &Path) -> Result<Self, SceneError> {
        let text = read_text(path)?;
        Self::parse(&text, path)
    }

    /// Parse scene text of either solver (`path` names it in messages).
    ///
    /// # Errors
    /// [`SceneError`] naming the file, line and key.
    pub fn parse(text: &str, path: &Path) -> Result<Self, SceneError> {
        let header: Header = parse_toml(text, path)?;
        match header.solver.as_ref().map(|s| s.get_ref().as_str()) {
            Some("sph") => Ok(Self::Sph(Box::new(SphScene::parse(text, path)?))),
            _ => Ok(Self::Lbm(Box::new(Scene::parse(text, path)?))),
        }
    }
}

impl SphScene {
    /// Read and check `path`.
    ///
    /// # Errors
    /// [`SceneError`] naming the file, line and key.
    pub fn read(path: &Path) -> Result<Self, SceneError> {
        let text = read_text(path)?;
        Self::parse(&text, path)
    }

    /// Parse and check SPH scene text.
    ///
    /// # Errors
    /// [`SceneError`] naming the file, line and key.
    pub fn parse(text: &str, path: &Path) -> Result<Self, SceneError> {
        let file: SphSceneFile = parse_toml(text, path)?;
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
    pub fn range_error(&self, span: Range<usize>, key: &str, value: impl std::fmt::Display, what: &str) -> SceneError {
        range_error_at(&self.path, &self.text, span, key, value, what)
    }

    /// A file next to the scene file (absolute paths stay as they are).
    pub fn relative(&self, p: &str) -> PathBuf {
        relative_to(&self.path, p)
    }

    /// The scene's name (the file stem).
    pub fn name(&self) -> &str {
        self.path.file_stem().and_then(|s| s.to_str()).unwrap_or("scene")
    }

    /// Particle spacing d in m.
    pub fn spacing(&self) -> f64 {
        *self.file.sph.spacing.get_ref()
    }

    fn build(&self, what: String) -> SceneError {
        SceneError::Build {
            file: self.path.display().to_string(),
            what,
        }
    }

    fn lbm_only(&self, key: &str, span: Range<usize>, instead: &str) -> SceneError {
        SceneError::Misplaced {
            file: self.path.display().to_string(),
            line: self.line(span.start),
            key: key.to_string(),
            what: format!("applies only to LBM scenes (solver = \"lbm\"); {instead}"),
        }
    }

    fn check(&self) -> Result<(), SceneError> {
        let f = &self.file;
        let lbm_keys: [(&str, &Option<Spanned<IgnoredAny>>, &str); 8] = [
            (
                "domain.resolution",
                &f.domain.resolution,
                "SPH scenes set the particle spacing with `sph.spacing` (m)",
            ),
            (
                "domain.faces",
                &f.domain.faces,
                "SPH tanks are walled with `domain.walls`",
            ),
            (
                "fluid.max_speed",
                &f.fluid.max_speed,
                "the SPH time step adapts to the flow (`sph.cfl`, `sph.dt_min`, `sph.dt_max`)",
            ),
            (
                "fluid.dt",
                &f.fluid.dt,
                "bound the SPH time step with `sph.dt_min` and `sph.dt_max` (s)",
            ),
            (
                "fluid.free_surface",
                &f.fluid.free_surface,
                "SPH liquid always has a free surface; remove it",
            ),
            (
                "fluid.les",
                &f.fluid.les,
                "SPH has no LES; use `fluid.viscosity` or `sph.xsph`",
            ),
            ("[[inflow]]", &f.inflow, "SPH scenes have no inflows yet; remove it"),
            ("[[outflow]]", &f.outflow, "SPH scenes have no outflows yet; remove it"),
        ];
        for (key, v, instead) in lbm_keys {
            if let Some(v) = v {
                return Err(self.lbm_only(key, v.span(), instead));
            }
        }
        if let Some(t) = &f.output.tracers {
            return Err(self.lbm_only(
                "output.tracers",
                t.span(),
                "SPH frames hold the particles themselves (positions, velocities, densities)",
            ));
        }
        if let Some(h) = &f.output.halves {
            return Err(self.lbm_only(
                "output.halves",
                h.span(),
                "SPH frames hold the particles, so a script can count them per half (`inspect --csv`)",
            ));
        }
        let pos = |s: &Spanned<f64>, key: &str, unit: &str| -> Result<(), SceneError> {
            let v = *s.get_ref();
            if v > 0.0 && v.is_finite() {
                Ok(())
            } else {
                Err(self.range_error(s.span(), key, v, &format!("must be a positive finite number ({unit})")))
            }
        };
        pos(&f.duration, "duration", "s")?;
        let size = f.domain.size.get_ref();
        if size.iter().any(|&c| !(c > 0.0 && c.is_finite())) {
            return Err(self.range_error(
                f.domain.size.span(),
                "domain.size",
                format!("{size:?}"),
                "every extent must be positive (m)",
            ));
        }
        let d = self.spacing();
        let sp = &f.sph.spacing;
        if !(1e-4..=1.0).contains(&d) {
            return Err(self.range_error(sp.span(), "sph.spacing", d, "accepted range 1e-4 ..= 1 m"));
        }
        for (a, &c) in size.iter().enumerate() {
            let n = (c / d).round();
            if !(4.0..=2048.0).contains(&n) {
                return Err(self.range_error(
                    sp.span(),
                    "sph.spacing",
                    d,
                    &format!(
                        "domain axis {a} ({c} m) holds {n} spacings; accepted 4 ..= 2048 (spacing between {:.3e} and {:.3e} m)",
                        c / 2048.0,
                        c / 4.0
                    ),
                ));
            }
        }
        let visc = *f.fluid.viscosity.get_ref();
        if !(0.0..=1.0).contains(&visc) {
            return Err(self.range_error(
                f.fluid.viscosity.span(),
                "fluid.viscosity",
                visc,
                "accepted range 0 ..= 1 m²/s",
            ));
        }
        if let Some(e) = super::read::gravity_error(&self.path, &self.text, &f.fluid.gravity) {
            return Err(e);
        }
        let rho = *f.fluid.density.get_ref();
        if !(1.0..=1e5).contains(&rho) {
            return Err(self.range_error(
                f.fluid.density.span(),
                "fluid.density",
                rho,
                "accepted range 1 ..= 1e5 kg/m³",
            ));
        }
        let s = &f.sph;
        let pressure = s.pressure.get_ref().as_str();
        if !["dfsph", "wcsph", "mueller"].contains(&pressure) {
            return Err(self.range_error(
                s.pressure.span(),
                "sph.pressure",
                format!("{pressure:?}"),
                "accepted \"dfsph\", \"wcsph\", \"mueller\"",
            ));
        }
        for (key, v, owner) in [
            ("sph.density_error", &s.density_error, "dfsph"),
            ("sph.sound_speed", &s.sound_speed, "wcsph"),
            ("sph.stiffness", &s.stiffness, "mueller"),
        ] {
            if let Some(v) = v {
                if pressure != owner {
                    return Err(SceneError::Misplaced {
                        file: self.path.display().to_string(),
                        line: self.line(v.span().start),
                        key: key.into(),
                        what: format!("applies only to `sph.pressure = \"{owner}\"` (this scene uses \"{pressure}\")"),
                    });
                }
            }
        }
        if let Some(v) = s.wall_pressure.as_ref().filter(|_| pressure != "dfsph") {
            return Err(SceneError::Misplaced {
                file: self.path.display().to_string(),
                line: self.line(v.span().start),
                key: "sph.wall_pressure".into(),
                what: format!("applies only to `sph.pressure = \"dfsph\"` (this scene uses \"{pressure}\")"),
            });
        }
        if let Some(e) = &s.density_error {
            let v = *e.get_ref();
            if !(1e-6..=0.1).contains(&v) {
                return Err(self.range_error(
                    e.span(),
                    "sph.density_error",
                    v,
                    "accepted range 1e-6 ..= 0.1 (fraction of ρ0)",
                ));
            }
        }
        if let Some(c) = &s.sound_speed {
            pos(c, "sph.sound_speed", "m/s")?;
        }
        if let Some(k) = &s.stiffness {
            pos(k, "sph.stiffness", "m²/s²")?;
        }
        let cfl = *s.cfl.get_ref();
        if !(cfl > 0.0 && cfl <= 1.0) {
            return Err(self.range_error(s.cfl.span(), "sph.cfl", cfl, "accepted range (0, 1]"));
        }
        pos(&s.dt_min, "sph.dt_min", "s")?;
        pos(&s.dt_max, "sph.dt_max", "s")?;
        let (lo, hi) = (*s.dt_min.get_ref(), *s.dt_max.get_ref());
        if lo > hi || hi > 0.1 {
            return Err(self.range_error(
                s.dt_max.span(),
                "sph.dt_max",
                hi,
                &format!("must lie in [sph.dt_min = {lo}, 0.1] s"),
            ));
        }
        let x = *s.xsph.get_ref();
        if !(0.0..=1.0).contains(&x) {
            return Err(self.range_error(s.xsph.span(), "sph.xsph", x, "accepted range 0 ..= 1"));
        }
        let nu_b = *s.wall_viscosity.get_ref();
        if !(0.0..=1.0).contains(&nu_b) {
            return Err(self.range_error(
                s.wall_viscosity.span(),
                "sph.wall_viscosity",
                nu_b,
                "accepted range 0 ..= 1 m²/s (ν_b against the walls; 0 leaves them free-slip)",
            ));
        }
        let st = *s.surface_tension.get_ref();
        if !(0.0..=10.0).contains(&st) {
            return Err(self.range_error(
                s.surface_tension.span(),
                "sph.surface_tension",
                st,
                "accepted range 0 ..= 10 (Akinci 2013 γ; 0 leaves it out)",
            ));
        }
        if f.liquid.is_empty() {
            return Err(self.build(
                "an SPH scene needs at least one [[liquid]] shape: add a `[[liquid]]` table with a `box`, \
                 `sphere` or `mesh` (e.g. `[[liquid]]` and below it \
                 `box = { min = [0.0, 0.0, 0.0], max = [0.1, 0.05, 0.1] }`, in metres, inside the tank)"
                    .into(),
            ));
        }
        for (table, list) in [("liquid", &f.liquid), ("obstacle", &f.obstacle)] {
            for (i, e) in list.iter().enumerate() {
                let entry = super::read::entry_label(e, table, i, &self.text);
                let n =
                    usize::from(e.cuboid.is_some()) + usize::from(e.sphere.is_some()) + usize::from(e.mesh.is_some());
                if n != 1 {
                    return Err(self.build(format!(
                        "{entry}: give exactly one of `box`, `sphere`, `mesh` (got {n})"
                    )));
                }
                if let Some(sph) = &e.sphere {
                    pos(&sph.get_ref().radius, &format!("{table}.sphere.radius"), "m")?;
                }
                if table == "obstacle" && e.velocity.is_some() {
                    return Err(self.build(format!(
                        "{entry}: `velocity` belongs to [[liquid]] entries (initial velocity, m/s)"
                    )));
                }
            }
        }
        super::read::check_output(&self.path, &self.text, &f.output)?;
        if let Some(c) = &f.control {
            // before the shared checks, so that no value (in range or not, with
            // sets or without) reads as accepted here
            if let Some(n) = &c.node_spacing {
                return Err(self.lbm_only(
                    "control.node_spacing",
                    n.span(),
                    "SPH finds its pairs through the neighbour grid: remove it",
                ));
            }
            check_control(c, &|s, k, v, w| self.range_error(s, k, v, w), &self.path, &self.text)?;
        }
        Ok(())
    }
}
