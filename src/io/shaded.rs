//! `detailflow render --view surface|particles`: shaded previews of a frame
//! dump, one PNG per frame (`surface_0000.png`, `particles_0000.png`) or a
//! contact sheet (`surface_sheet.png`, `particles_sheet.png`).
//!
//! * **surface**: the liquid surface of an LBM dump, marching cubes on `fill`
//!   at ½ (as `export --format obj`, but closed at the domain's faces), in
//!   cell units;
//! * **particles**: an SPH dump's `positions` (metres) or an LBM dump's
//!   `tracers` (cell units), as shaded spheres.
//!
//! One camera ([`super::camera`]) serves every frame, so frames compare: it
//! frames the lattice box (LBM) or the particles' bounding box over the frames
//! shown (SPH). The sphere radius defaults to half the spacing of the first
//! frame's particles as if they filled their bounding box (LBM tracers: a
//! quarter cell).
//!
//! The dump is read through the validating reader in recovery mode, as the
//! slice view and `export` read it: a foreign or unreadable file is refused;
//! a damaged one renders its intact frames and the damage, naming the
//! intact frames, comes back beside the images.

use super::camera::{Camera, Projection};
use super::dump::{FrameReader, SolverKind};
use super::png;
use super::shade::{draw_spheres, draw_triangles, Canvas, Light};
use crate::geometry::Aabb;
use crate::geometry::{marching_cubes, Grid, IsoOptions, TriMesh};
use glam::Vec3;
use std::path::{Path, PathBuf};

/// Which shaded view.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ViewKind {
    Surface,
    Particles,
}

impl ViewKind {
    /// File stem of the images.
    pub fn name(self) -> &'static str {
        match self {
            ViewKind::Surface => "surface",
            ViewKind::Particles => "particles",
        }
    }
}

/// What to draw and from where.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct View {
    pub kind: ViewKind,
    /// Degrees about +y (0: looking along −z).
    pub azimuth: f32,
    /// Degrees above the x–z plane.
    pub elevation: f32,
    pub width: usize,
    pub height: usize,
    pub projection: Projection,
    /// Sphere radius in the dump's units (cells or metres); `None`: from the particles.
    pub radius: Option<f32>,
}

impl View {
    /// The default camera: a three-quarter view from above.
    pub fn new(kind: ViewKind) -> Self {
        Self {
            kind,
            azimuth: 30.0,
            elevation: 25.0,
            width: 640,
            height: 480,
            projection: Projection::Orthographic,
            radius: None,
        }
    }
}

/// Base colour of the liquid surface.
pub const SURFACE_COLOUR: [f32; 3] = [0.30, 0.56, 0.86];
/// Base colour of particles.
pub const PARTICLE_COLOUR: [f32; 3] = [0.22, 0.48, 0.88];

/// Images written and the damage found in the dump, if any (as text).
#[derive(Debug)]
pub struct Rendered {
    pub files: Vec<PathBuf>,
    pub damage: Option<String>,
}

/// Render `frames` (all intact ones when `None`) of `dump` into
/// `out/{surface|particles}_{frame:04}.png`.
///
/// # Errors
/// A message naming the dump and what is wrong (solver, missing field,
/// frame, camera parameter, output file).
pub fn render_view(dump: &Path, out: &Path, view: &View, frames: Option<&[u64]>) -> Result<Rendered, String> {
    let scene = Opened::open(dump, view, frames)?;
    std::fs::create_dir_all(out).map_err(|e| format!("{}: {e}", out.display()))?;
    let mut files = Vec::new();
    for &k in &scene.frames {
        let canvas = scene.draw(k)?;
        let path = out.join(format!("{}_{k:04}.png", view.kind.name()));
        png::write_rgb(&path, canvas.width as u32, canvas.height as u32, &canvas.rgb)
            .map_err(|e| format!("{}: {e}", path.display()))?;
        files.push(path);
    }
    Ok(Rendered {
        files,
        damage: scene.reader.damage().map(|d| d.to_string()),
    })
}

/// Draw one frame of `dump` (for callers that want the pixels, e.g. tests).
///
/// # Errors
/// As [`render_view`].
pub fn draw_frame(dump: &Path, view: &View, frame: u64) -> Result<Canvas, String> {
    Opened::open(dump, view, Some(&[frame]))?.draw(frame)
}

/// The frames of `dump` as one contact sheet `out/{surface|particles}_sheet.png`,
/// `columns` per row, one camera for all.
///
/// # Errors
/// As [`render_view`], and a dump without frames.
pub fn view_sheet(
    dump: &Path,
    out: &Path,
    view: &View,
    frames: Option<&[u64]>,
    columns: usize,
) -> Result<Rendered, String> {
    let scene = Opened::open(dump, view, frames)?;
    if scene.frames.is_empty() {
        return Err(format!("{}: no frames to show", dump.display()));
    }
    let cols = columns.clamp(1, scene.frames.len());
    let rows = scene.frames.len().div_ceil(cols);
    let gap = 2;
    let (tw, th) = (view.width + gap, view.height + gap);
    let (iw, ih) = (cols * tw - gap, rows * th - gap);
    let mut rgb = vec![255u8; iw * ih * 3];
    for (t, &k) in scene.frames.iter().enumerate() {
        let tile = scene.draw(k)?;
        let (x0, y0) = ((t % cols) * tw, (t / cols) * th);
        for y in 0..view.height {
            let src = &tile.rgb[3 * view.width * y..3 * view.width * (y + 1)];
            let o = 3 * (x0 + iw * (y0 + y));
            rgb[o..o + src.len()].copy_from_slice(src);
        }
    }
    std::fs::create_dir_all(out).map_err(|e| format!("{}: {e}", out.display()))?;
    let path = out.join(format!("{}_sheet.png", view.kind.name()));
    png::write_rgb(&path, iw as u32, ih as u32, &rgb).map_err(|e| format!("{}: {e}", path.display()))?;
    Ok(Rendered {
        files: vec![path],
        damage: scene.reader.damage().map(|d| d.to_string()),
    })
}

/// A dump opened and checked for a view, with its camera and radius.
struct Opened {
    reader: FrameReader,
    view: View,
    frames: Vec<u64>,
    camera: Camera,
    dims: [usize; 3],
    /// First cell of the field window in the lattice.
    origin: Vec3,
    /// Field holding the points (particles view).
    points: &'static str,
    radius: f32,
}

impl Opened {
    fn open(dump: &Path, view: &View, frames: Option<&[u64]>) -> Result<Self, String> {
        let reader = FrameReader::recover(dump).map_err(|e| e.to_string())?;
        let spec = reader.spec();
        let lattice = spec.solver == SolverKind::Lbm;
        let dims = spec.dims.map(|d| d as usize);
        // the field window's first cell: surfaces sit where the tracers are, in lattice cells
        let origin = Vec3::new(spec.origin[0] as f32, spec.origin[1] as f32, spec.origin[2] as f32);
        let has = |name: &str| spec.fields.iter().any(|f| f.name == name);
        let points = match view.kind {
            ViewKind::Surface if !lattice => {
                return Err(format!(
                    "{}: not an LBM dump; the surface view needs a lattice with a `fill` field (use --view particles)",
                    dump.display()
                ))
            }
            ViewKind::Surface if !has("fill") => {
                return Err(format!(
                    "{}: the dump has no `fill` field (a run without a free surface has no liquid surface to show)",
                    dump.display()
                ))
            }
            ViewKind::Surface => "",
            ViewKind::Particles if lattice && !has("tracers") => {
                return Err(format!(
                    "{}: the dump has no `tracers` field (record them with `output.tracers` in the scene file), \
                     or use --view surface",
                    dump.display()
                ))
            }
            ViewKind::Particles if lattice => "tracers",
            ViewKind::Particles if !has("positions") => {
                return Err(format!("{}: the dump has no `positions` field", dump.display()))
            }
            ViewKind::Particles => "positions",
        };
        let available = reader.frames().len() as u64;
        let list: Vec<u64> = frames.map_or_else(|| (0..available).collect(), <[u64]>::to_vec);
        if let Some(&k) = list.iter().find(|&&k| k >= available) {
            let why = reader
                .damage()
                .map_or_else(String::new, |d| format!("; the dump is damaged: {d}"));
            return Err(format!(
                "{}: frame {k} does not exist (the dump has {available} intact frames){why}",
                dump.display()
            ));
        }
        let point_planes = |k: u64| -> Result<[&[f32]; 3], String> {
            let p: Vec<&[f32]> = (0..3)
                .map(|c| reader.f32(k, points, c))
                .collect::<Result<_, _>>()
                .map_err(|e| e.to_string())?;
            Ok([p[0], p[1], p[2]])
        };
        let bounds = if lattice {
            Aabb::new(
                origin,
                origin + Vec3::new(dims[0] as f32, dims[1] as f32, dims[2] as f32),
            )
        } else {
            let mut b: Option<Aabb> = None;
            for &k in &list {
                if let Some(fb) = bounds_of(point_planes(k)?) {
                    b = Some(b.map_or(fb, |b| Aabb::new(b.min.min(fb.min), b.max.max(fb.max))));
                }
            }
            b.unwrap_or(Aabb::new(Vec3::ZERO, Vec3::ONE))
        };
        let radius = match view.radius {
            Some(r) if !(r.is_finite() && r > 0.0) => {
                return Err(format!("--radius {r}: must be a positive length in the dump's units"))
            }
            Some(r) => r,
            None if lattice => 0.25,
            None => match list.first() {
                Some(&k) => default_radius(point_planes(k)?),
                None => 1.0,
            },
        };
        // particles: the spheres, not just their centres, stay in the picture
        let bounds = if lattice {
            bounds
        } else {
            Aabb::new(bounds.min - Vec3::splat(radius), bounds.max + Vec3::splat(radius))
        };
        let camera = Camera::fit(
            bounds,
            view.azimuth,
            view.elevation,
            view.width,
            view.height,
            view.projection,
        )?;
        Ok(Self {
            view: *view,
            reader,
            frames: list,
            camera,
            dims,
            origin,
            points,
            radius,
        })
    }

    fn draw(&self, k: u64) -> Result<Canvas, String> {
        let mut canvas = Canvas::new(self.view.width, self.view.height);
        let light = Light::default();
        match self.view.kind {
            ViewKind::Surface => {
                let fill = self.reader.f32(k, "fill", 0).map_err(|e| e.to_string())?;
                let mesh = closed_surface(fill, self.dims, self.origin)
                    .map_err(|e| format!("{}: {e}", self.reader.path().display()))?;
                let normals = mesh.vertex_normals();
                draw_triangles(
                    &mut canvas,
                    &self.camera,
                    &light,
                    mesh.positions(),
                    &normals,
                    mesh.triangles(),
                    SURFACE_COLOUR,
                );
            }
            ViewKind::Particles => {
                let p: Vec<&[f32]> = (0..3)
                    .map(|c| self.reader.f32(k, self.points, c))
                    .collect::<Result<_, _>>()
                    .map_err(|e| e.to_string())?;
                draw_spheres(
                    &mut canvas,
                    &self.camera,
                    &light,
                    [p[0], p[1], p[2]],
                    self.radius,
                    PARTICLE_COLOUR,
                );
            }
        }
        Ok(canvas)
    }
}

/// The liquid surface of `fill` closed at the domain's faces: the field
/// padded by one empty cell on every side, so liquid against a wall gets a
/// face on the wall (where `export --format obj`, on the field itself, leaves
/// the mesh open). Marching cubes at ½ with light smoothing, cell units.
fn closed_surface(fill: &[f32], [nx, ny, nz]: [usize; 3], origin: Vec3) -> Result<TriMesh, String> {
    if fill.len() != nx * ny * nz {
        return Err(format!(
            "`fill` has {} values but the lattice {nx}×{ny}×{nz} has {} cells",
            fill.len(),
            nx * ny * nz
        ));
    }
    let (px, py) = (nx + 2, ny + 2);
    let mut padded = vec![0.0f32; px * py * (nz + 2)];
    for z in 0..nz {
        for y in 0..ny {
            let row = &fill[nx * (y + ny * z)..nx * (y + 1 + ny * z)];
            let o = 1 + px * (y + 1 + py * (z + 1));
            padded[o..o + nx].copy_from_slice(row);
        }
    }
    let grid = Grid::new(origin - Vec3::splat(0.5), 1.0, [px, py, nz + 2]).map_err(|e| e.to_string())?;
    marching_cubes(
        &padded,
        &grid,
        &IsoOptions {
            level: 0.5,
            smoothing: 2,
        },
    )
    .map_err(|e| e.to_string())
}

/// Bounding box of the finite points, `None` when there are none.
fn bounds_of(p: [&[f32]; 3]) -> Option<Aabb> {
    let mut b: Option<Aabb> = None;
    for ((&x, &y), &z) in p[0].iter().zip(p[1]).zip(p[2]) {
        let v = Vec3::new(x, y, z);
        if v.is_finite() {
            b = Some(b.map_or(Aabb::new(v, v), |b| Aabb::new(b.min.min(v), b.max.max(v))));
        }
    }
    b
}

/// Half the spacing of `n` points filling their bounding box (flat boxes:
/// the area, or the length, they span).
fn default_radius(p: [&[f32]; 3]) -> f32 {
    let n = p[0].len().max(1) as f32;
    let Some(b) = bounds_of(p) else {
        return 1.0;
    };
    let s = b.size();
    let sides: Vec<f32> = [s.x, s.y, s.z].into_iter().filter(|&v| v > 1e-9).collect();
    let spacing = match sides.len() {
        0 => 1.0,
        d => (sides.iter().product::<f32>() / n).powf(1.0 / d as f32),
    };
    0.5 * spacing
}
