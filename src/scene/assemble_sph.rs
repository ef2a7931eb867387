//! Assembly of an SPH scene file into an [`SphWorld`]: the solver with the
//! pressure solver the scene names, its boundary particles, the liquid, and
//! a control layer only when the scene declares control sets (no control
//! planes otherwise; XSPH planes only with `sph.xsph > 0`; no particle ids).
//!
//! * **Lattice.** Every particle of the scene sits on one cubic lattice of
//!   the spacing `d`, points `(i + ½) d` from the domain's origin: liquid is
//!   the lattice points inside its shapes (each point once, none inside an
//!   obstacle), tank walls ([`Boundary::add_tank`]) and box obstacles are the
//!   same lattice continued `⌈h/d⌉ = 2` layers into the solid, so they take
//!   the fluid volume V (exact ρ0 next to them). Sphere and mesh obstacles
//!   are shells of surface samples at `d`, `WALL_LAYERS` deep, with Akinci's
//!   volumes.
//! * **Domain.** Particles must stay inside the tank grown by its walls and
//!   one support radius (`walls = "open_top"`: one more tank height above;
//!   `"none"`: the box `[0, size]`); a particle that leaves stops the run.
//! * **Control.** Sets in SI units (positions m, `w_a` m/s², `w_v` 1/s,
//!   windows s); default sample spacing `2 d`, update every step.

// Negated comparisons (`!(x > 0.0)`) reject NaN on purpose.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

use super::control_sets::{build_sets, SceneRef, SetUnits};
use super::file::{read_shape, SceneError, ShapeEntry};
use super::read::entry_label;
use super::sph_file::{SphScene, Walls};
use crate::control::{ControlConfig, SphControl};
use crate::geometry::{sample_surface, Shape};
use crate::par::Par;
use crate::sph::{
    Boundary, CubicSpline, DfsphConfig, MeshWall, Muller, PressureSolver, SphConfig, SphError, SphSolver, StepReport,
    Tait,
};
use glam::Vec3;

/// A lower bound of what a fluid particle costs the solver (its planes, the
/// DFSPH scratch and ~30 neighbours in the pair lists; runs measure about
/// 1 kB per particle, `summary.json`'s `bytes_per_particle`).
const MIN_BYTES_PER_PARTICLE: u64 = 256;

/// Liquid particles of one `[[liquid]]` entry and their initial velocity.
pub type LiquidBlock = (Vec<[f32; 3]>, [f32; 3]);

/// Boundary layers of walls and box obstacles (`⌈h/d⌉` with h = 2 d).
pub const WALL_LAYERS: usize = 2;

/// The pressure solver a scene names, with its parameters.
#[derive(Clone, Copy, Debug)]
pub enum Pressure {
    Dfsph(DfsphConfig),
    Wcsph(Tait),
    Mueller(Muller),
}

/// An assembled SPH scene: the solver and, when the scene has control sets,
/// its control layer. [`SphWorld::step`] is one solver step followed by the
/// control update (paper §3.2: the new velocities are used by the next step).
pub struct SphWorld<P: PressureSolver> {
    pub sph: SphSolver<CubicSpline, P>,
    pub control: Option<SphControl>,
}

impl<P: PressureSolver> SphWorld<P> {
    /// One step (and the control update when due).
    ///
    /// # Errors
    /// The solver's [`SphError`] (stability check).
    pub fn step(&mut self, par: &Par) -> Result<StepReport, SphError> {
        match &mut self.control {
            Some(c) => c.step(&mut self.sph, par),
            None => self.sph.step(par),
        }
    }

    /// Coverage of the target: the share of the active control particles
    /// around which water fills at least half of the ball of radius `s` (the
    /// set's sample spacing, `V_c = s³`), counted as fluid particles within
    /// `s` (positions of the last grid build) against `½ · (4π/3) s³ / V`
    /// (V the fluid particle volume). Samples lie on a lattice of spacing `s`
    /// inside the shape, so a shape full of water at rest has every sample
    /// covered but those at its corners, a splash or a thin film few.
    /// `None` without control sets or before the first control update.
    pub fn coverage(&self) -> Option<f64> {
        let control = self.control.as_ref().filter(|c| c.stats.updates > 0)?;
        let (mut hit, mut n) = (0usize, 0usize);
        for set in control.sets().iter().filter(|s| s.strength() > 0.0) {
            let s = set.volume().cbrt();
            let need = 0.5 * (4.0 / 3.0) * std::f32::consts::PI * s * s * s / self.sph.volume();
            for i in 0..set.len() {
                let mut count = 0usize;
                self.sph
                    .grid()
                    .for_each_within([set.x[i], set.y[i], set.z[i]], s, |_, _| count += 1);
                n += 1;
                hit += usize::from(count as f32 >= need);
            }
        }
        Some(if n > 0 { hit as f64 / n as f64 } else { 0.0 })
    }

    /// Bytes held by the solver and the control layer.
    pub fn bytes(&self) -> usize {
        self.sph.bytes() + self.control.as_ref().map_or(0, SphControl::bytes)
    }
}

impl SphScene {
    fn err(&self, what: impl Into<String>) -> SceneError {
        SceneError::Build {
            file: self.path.display().to_string(),
            what: what.into(),
        }
    }

    /// Lattice points along each axis of the domain.
    pub fn lattice(&self) -> [usize; 3] {
        let d = self.spacing();
        self.file.domain.size.get_ref().map(|c| (c / d).round() as usize)
    }

    /// A speed scale for defaults: the free-fall speed over the domain height.
    fn speed_scale(&self) -> f64 {
        let g = self.file.fluid.gravity.get_ref();
        let g = g.iter().map(|g| g * g).sum::<f64>().sqrt();
        (2.0 * g * self.file.domain.size.get_ref()[1]).sqrt().max(1.0)
    }

    /// The pressure solver of `sph.pressure` (WCSPH: speed of sound default
    /// 10 × the free-fall speed over the domain height; Müller: `k` default
    /// that speed squared).
    pub fn pressure(&self) -> Pressure {
        let s = &self.file.sph;
        let c = 10.0 * self.speed_scale();
        match s.pressure.get_ref().as_str() {
            "wcsph" => Pressure::Wcsph(Tait {
                sound_speed: s.sound_speed.as_ref().map_or(c, |v| *v.get_ref()) as f32,
                gamma: 7,
            }),
            "mueller" => Pressure::Mueller(Muller {
                k: s.stiffness.as_ref().map_or(c * c, |v| *v.get_ref()) as f32,
                clamp_negative: true,
            }),
            _ => {
                let mut cfg = DfsphConfig::default();
                if let Some(e) = &s.density_error {
                    cfg.max_density_error = *e.get_ref();
                }
                if let Some(w) = &s.wall_pressure {
                    cfg.wall_pressure = *w.get_ref();
                }
                Pressure::Dfsph(cfg)
            }
        }
    }

    /// The solver settings (WCSPH and Müller: `dt_max` capped at `0.4 h / c`,
    /// `c` the speed of sound, `√k` for Müller's EOS).
    pub fn config(&self) -> SphConfig {
        let f = &self.file;
        let d = self.spacing() as f32;
        let size = f.domain.size.get_ref().map(|c| c as f32);
        let h = 2.0 * d;
        let wall = WALL_LAYERS as f32 * d + h;
        let domain = match f.domain.walls {
            Walls::None => ([0.0; 3], size),
            Walls::Closed => ([-wall; 3], size.map(|c| c + wall)),
            Walls::OpenTop => ([-wall; 3], [size[0] + wall, 2.0 * size[1] + wall, size[2] + wall]),
        };
        let mut cfg = SphConfig::water(d, domain);
        cfg.gravity = f.fluid.gravity.get_ref().map(|g| g as f32);
        cfg.viscosity = *f.fluid.viscosity.get_ref() as f32;
        cfg.rest_density = *f.fluid.density.get_ref() as f32;
        cfg.cfl = *f.sph.cfl.get_ref() as f32;
        cfg.dt_min = *f.sph.dt_min.get_ref() as f32;
        cfg.dt_max = *f.sph.dt_max.get_ref() as f32;
        cfg.xsph = *f.sph.xsph.get_ref() as f32;
        cfg.wall_viscosity = *f.sph.wall_viscosity.get_ref() as f32;
        let gamma = *f.sph.surface_tension.get_ref() as f32;
        cfg.surface_tension = (gamma > 0.0).then_some(gamma);
        // state equations are explicit in the pressure: dt ≤ 0.4 h / c
        let c = match self.pressure() {
            Pressure::Dfsph(_) => None,
            Pressure::Wcsph(t) => Some(t.sound_speed),
            Pressure::Mueller(m) => Some(m.k.sqrt()),
        };
        if let Some(c) = c {
            cfg.dt_max = cfg.dt_max.min(0.4 * h / c);
            cfg.dt_min = cfg.dt_min.min(cfg.dt_max);
        }
        cfg
    }

    fn shape(&self, e: &ShapeEntry, table: &str, i: usize) -> Result<Shape, SceneError> {
        read_shape(e, table, i, 1.0, &self.path, &self.text)
    }

    /// Index range `lo..hi` of the lattice points whose coordinate lies in `[a, b]`.
    fn index_range(&self, a: f32, b: f32, n: usize) -> std::ops::Range<usize> {
        let d = self.spacing() as f32;
        let lo = ((a / d - 0.5).ceil().max(0.0) as usize).min(n);
        let hi = (((b / d - 0.5).floor() + 1.0).max(0.0) as usize).min(n);
        lo..hi.max(lo)
    }

    fn point(&self, i: usize, j: usize, k: usize) -> [f32; 3] {
        let d = self.spacing() as f32;
        [(i as f32 + 0.5) * d, (j as f32 + 0.5) * d, (k as f32 + 0.5) * d]
    }

    /// Boundary particles: tank walls and obstacles.
    ///
    /// # Errors
    /// [`SceneError`] naming the obstacle that cannot be built.
    pub fn boundary(&self) -> Result<Boundary, SceneError> {
        let f = &self.file;
        let d = self.spacing() as f32;
        let size = f.domain.size.get_ref().map(|c| c as f32);
        let mut b = Boundary::new();
        match f.domain.walls {
            Walls::Closed => b.add_tank([0.0; 3], size, d, WALL_LAYERS, false),
            Walls::OpenTop => b.add_tank([0.0; 3], size, d, WALL_LAYERS, true),
            Walls::None => {}
        }
        let n = self.lattice();
        for (i, e) in f.obstacle.iter().enumerate() {
            match self.shape(e, "obstacle", i)? {
                Shape::Box(bx) => {
                    let r: [std::ops::Range<usize>; 3] =
                        std::array::from_fn(|a| self.index_range(bx.min[a], bx.max[a], n[a]));
                    let mut pts = Vec::new();
                    for k in r[2].clone() {
                        for j in r[1].clone() {
                            for ii in r[0].clone() {
                                let idx = [ii, j, k];
                                let depth = (0..3)
                                    .map(|a| (idx[a] - r[a].start).min(r[a].end - 1 - idx[a]))
                                    .min()
                                    .unwrap_or(0);
                                if depth < WALL_LAYERS {
                                    pts.push(self.point(ii, j, k));
                                }
                            }
                        }
                    }
                    if pts.is_empty() {
                        return Err(self.err(format!(
                            "{}: the box holds no lattice point at spacing {d} m inside the domain; make it at least one spacing thick",
                            entry_label(e, "obstacle", i, &self.text)
                        )));
                    }
                    b.add_lattice_points(&pts);
                }
                // Curved obstacles are shells of surface samples, WALL_LAYERS deep into the
                // solid: one sheet lets particles through (the fluid next to it starts ~15 %
                // too dense, and the pressure solve throws it at the sheet).
                Shape::Mesh(m) => {
                    b.add_mesh(m.mesh(), d, MeshWall::Obstacle, WALL_LAYERS)
                        .map_err(|err| self.err(format!("{}: {err}", entry_label(e, "obstacle", i, &self.text))))?;
                }
                Shape::Sphere { centre, radius } => {
                    let (mut pts, mut nrm) = (Vec::new(), Vec::new());
                    for k in 0..WALL_LAYERS {
                        let r = radius - k as f32 * d;
                        if r <= 0.0 {
                            break;
                        }
                        let s = sample_surface(&Shape::Sphere { centre, radius: r }, d)
                            .map_err(|err| self.err(format!("{}: {err}", entry_label(e, "obstacle", i, &self.text))))?;
                        pts.extend(s.points.iter().map(|p| p.to_array()));
                        nrm.extend(s.normals.iter().map(|p| p.to_array()));
                    }
                    b.add_points(&pts, &nrm);
                }
            }
        }
        Ok(b)
    }

    /// The liquid's particles: lattice points inside the `[[liquid]]` shapes
    /// (each once, in entry order), none inside an obstacle, with their
    /// entries' initial velocities.
    ///
    /// # Errors
    /// [`SceneError`] naming the entry that cannot be built or holds no particle.
    pub fn liquid(&self) -> Result<Vec<LiquidBlock>, SceneError> {
        let f = &self.file;
        let n = self.lattice();
        let obstacles = f
            .obstacle
            .iter()
            .enumerate()
            .map(|(i, e)| self.shape(e, "obstacle", i))
            .collect::<Result<Vec<_>, _>>()?;
        // Refuse a liquid the machine cannot hold before it is sampled out of memory.
        let memory = crate::mem::physical_memory().unwrap_or(u64::MAX);
        let sites = (n[0] * n[1] * n[2]) as u64;
        let too_large = |particles: u64| {
            let need = sites + particles * MIN_BYTES_PER_PARTICLE;
            (need > memory).then(|| {
                self.err(format!(
                    "at spacing {} m the domain has {sites} lattice sites and the liquid at least {particles} particles, \
                     at least {:.1} GB, more than this machine's {:.1} GB: raise `sph.spacing` (memory grows with its \
                     inverse cube)",
                    self.spacing(),
                    need as f64 / 1e9,
                    memory as f64 / 1e9
                ))
            })
        };
        if let Some(e) = too_large(0) {
            return Err(e);
        }
        // A box's lattice points are counted without sampling them: the largest box less every
        // obstacle's bounding box (each index range less its two end layers, against rounding at
        // the faces) is a lower bound of the particles, so a far too fine spacing is refused at
        // once instead of after sampling gigabytes.
        let count = |bb: &crate::geometry::Aabb, inner: bool| -> u64 {
            (0..3)
                .map(|a| {
                    let r = self.index_range(bb.min[a], bb.max[a], n[a]);
                    let len = r.len() as u64;
                    if inner {
                        len.saturating_sub(2)
                    } else {
                        len
                    }
                })
                .product()
        };
        let blocked: u64 = obstacles.iter().map(|o| count(&o.bounds(), false)).sum();
        for (i, e) in f.liquid.iter().enumerate().filter(|(_, e)| e.cuboid.is_some()) {
            if let Shape::Box(bb) = self.shape(e, "liquid", i)? {
                if let Some(err) = too_large(count(&bb, true).saturating_sub(blocked)) {
                    return Err(err);
                }
            }
        }
        let mut taken = vec![false; n[0] * n[1] * n[2]];
        let mut total = 0u64;
        let mut out = Vec::new();
        for (i, e) in f.liquid.iter().enumerate() {
            let shape = self.shape(e, "liquid", i)?;
            let bb = shape.bounds();
            let r: [std::ops::Range<usize>; 3] = std::array::from_fn(|a| self.index_range(bb.min[a], bb.max[a], n[a]));
            let mut pts = Vec::new();
            for k in r[2].clone() {
                for j in r[1].clone() {
                    for ii in r[0].clone() {
                        let cell = ii + n[0] * (j + n[1] * k);
                        let p = self.point(ii, j, k);
                        let v = Vec3::from_array(p);
                        if taken[cell] || !shape.contains(v) || obstacles.iter().any(|o| o.contains(v)) {
                            continue;
                        }
                        taken[cell] = true;
                        pts.push(p);
                        total += 1;
                        if total % (1 << 20) == 0 {
                            if let Some(e) = too_large(total) {
                                return Err(e);
                            }
                        }
                    }
                }
            }
            if pts.is_empty() {
                return Err(self.err(format!(
                    "{}: no particle at spacing {} m lies inside it (and inside the domain, outside obstacles and earlier entries)",
                    entry_label(e, "liquid", i, &self.text),
                    self.spacing()
                )));
            }
            out.push((pts, e.velocity.unwrap_or([0.0; 3]).map(|c| c as f32)));
        }
        Ok(out)
    }

    /// The world at its initial state, with pressure solver `solver`
    /// (match [`pressure`](Self::pressure) to choose it).
    ///
    /// # Errors
    /// [`SceneError`] naming what cannot be built.
    pub fn world<P: PressureSolver>(&self, solver: P, par: &Par) -> Result<SphWorld<P>, SceneError> {
        let mut sph = SphSolver::<CubicSpline, P>::new(self.config(), solver, self.boundary()?, par)
            .map_err(|e| self.err(e.to_string()))?;
        for (pts, v) in self.liquid()? {
            sph.add_fluid(&pts, |_| v).map_err(|e| self.err(e.to_string()))?;
        }
        let control = self.control(&sph, par)?;
        Ok(SphWorld { sph, control })
    }

    /// The control layer, when the scene declares control sets.
    ///
    /// # Errors
    /// [`SceneError`] naming the set that cannot be built.
    pub fn control<P: PressureSolver>(
        &self,
        sph: &SphSolver<CubicSpline, P>,
        par: &Par,
    ) -> Result<Option<SphControl>, SceneError> {
        let Some(c) = &self.file.control else {
            return Ok(None);
        };
        if c.set.is_empty() {
            return Ok(None);
        }
        let units = SetUnits {
            len: 1.0,
            time: 1.0,
            default_spacing: 2.0 * self.spacing(),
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
            interval: c.interval_or(ControlConfig::sph().interval),
            fade_gravity: c.fade_gravity,
            ..ControlConfig::sph()
        };
        SphControl::new(sets, config, sph)
            .map(Some)
            .map_err(|e| self.err(e.to_string()))
    }
}
