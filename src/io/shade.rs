//! A small software rasteriser for the shaded previews of `detailflow render
//! --view surface|particles`: a z-buffered RGB canvas, triangles with
//! per-pixel interpolated normals, and spheres drawn as shaded discs, lit by
//! one directional light (Lambert) plus a little ambient light.
//!
//! * A pixel is drawn when its centre `(i + ½, j + ½)` lies inside the
//!   projected triangle (edges included) or within the disc of a sphere, and
//!   is nearer than what the pixel holds.
//! * Triangles are lit from both sides: a normal facing away from the camera
//!   is flipped, so open surfaces (a liquid cut by the domain's border) look
//!   solid from inside too.
//! * Everything is deterministic: the same input draws the same bytes.

use super::camera::Camera;
use glam::Vec3;

/// Background colour of every preview.
pub const BACKGROUND: [u8; 3] = [236, 238, 242];

/// One directional light in view space plus ambient light.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Light {
    /// Unit vector towards the light, view space (x right, y up, z towards the camera).
    pub towards: Vec3,
    /// Share of the base colour seen where the light does not reach (0 ..= 1).
    pub ambient: f32,
}

impl Default for Light {
    /// From the upper left, in front: the upper left of a sphere is brightest.
    fn default() -> Self {
        Self {
            towards: Vec3::new(-0.45, 0.6, 0.66).normalize(),
            ambient: 0.15,
        }
    }
}

impl Light {
    /// Brightness factor for a unit view-space normal: `ambient + (1 − ambient)·max(0, n·l)`.
    pub fn lambert(&self, n: Vec3) -> f32 {
        self.ambient + (1.0 - self.ambient) * n.dot(self.towards).max(0.0)
    }
}

/// A z-buffered RGB image, rows top to bottom.
#[derive(Clone, Debug, PartialEq)]
pub struct Canvas {
    pub width: usize,
    pub height: usize,
    /// `width × height × 3` bytes.
    pub rgb: Vec<u8>,
    /// Depth per pixel; `f32::INFINITY` where nothing was drawn.
    pub depth: Vec<f32>,
}

impl Canvas {
    /// An empty canvas of [`BACKGROUND`].
    pub fn new(width: usize, height: usize) -> Self {
        let mut rgb = Vec::with_capacity(width * height * 3);
        for _ in 0..width * height {
            rgb.extend_from_slice(&BACKGROUND);
        }
        Self {
            width,
            height,
            rgb,
            depth: vec![f32::INFINITY; width * height],
        }
    }

    /// Pixels something was drawn on.
    pub fn covered(&self) -> usize {
        self.depth.iter().filter(|d| d.is_finite()).count()
    }

    /// Write `colour × light` at pixel `p` when `depth` is nearer than what it holds.
    fn put(&mut self, p: usize, depth: f32, colour: [f32; 3], light: f32) {
        if depth < self.depth[p] {
            self.depth[p] = depth;
            for (out, c) in self.rgb[3 * p..3 * p + 3].iter_mut().zip(colour) {
                *out = (c * light * 255.0).round().clamp(0.0, 255.0) as u8;
            }
        }
    }
}

/// Draw the triangles `triangles` over `positions` (world space) with
/// per-vertex `normals` (world space, any length; zero normals take the
/// face's), base colour `colour` (0 ..= 1 per channel).
///
/// Triangles with an index out of range, a corner behind a perspective eye,
/// or a non-finite corner are skipped.
pub fn draw_triangles(
    canvas: &mut Canvas,
    camera: &Camera,
    light: &Light,
    positions: &[Vec3],
    normals: &[Vec3],
    triangles: &[[u32; 3]],
    colour: [f32; 3],
) {
    let projected: Vec<Option<[f32; 3]>> = positions
        .iter()
        .map(|&p| {
            camera
                .project(p)
                .filter(|q| q.x.is_finite() && q.y.is_finite() && q.depth.is_finite())
                .map(|q| [q.x, q.y, q.depth])
        })
        .collect();
    let view_normal = |i: usize| -> Vec3 { camera.to_view(normals.get(i).copied().unwrap_or(Vec3::ZERO)) };
    for t in triangles {
        let idx = t.map(|i| i as usize);
        if idx.iter().any(|&i| i >= positions.len()) {
            continue;
        }
        let (Some(a), Some(b), Some(c)) = (projected[idx[0]], projected[idx[1]], projected[idx[2]]) else {
            continue;
        };
        let area = edge(a, b, c);
        if area.abs() < 1e-12 {
            continue;
        }
        let face = camera.to_view(
            (positions[idx[1]] - positions[idx[0]])
                .cross(positions[idx[2]] - positions[idx[0]])
                .normalize_or_zero(),
        );
        let n = idx.map(|i| {
            let v = view_normal(i);
            if v.length_squared() > 0.0 {
                v.normalize()
            } else {
                face
            }
        });
        let x0 = a[0].min(b[0]).min(c[0]).floor().max(0.0) as usize;
        let y0 = a[1].min(b[1]).min(c[1]).floor().max(0.0) as usize;
        let x1 = (a[0].max(b[0]).max(c[0]).ceil().max(0.0) as usize).min(canvas.width);
        let y1 = (a[1].max(b[1]).max(c[1]).ceil().max(0.0) as usize).min(canvas.height);
        for y in y0..y1 {
            for x in x0..x1 {
                let p = [x as f32 + 0.5, y as f32 + 0.5, 0.0];
                let (wa, wb, wc) = (edge(b, c, p) / area, edge(c, a, p) / area, edge(a, b, p) / area);
                if wa < 0.0 || wb < 0.0 || wc < 0.0 {
                    continue;
                }
                let depth = wa * a[2] + wb * b[2] + wc * c[2];
                let mut normal = (wa * n[0] + wb * n[1] + wc * n[2]).normalize_or_zero();
                if normal.z < 0.0 {
                    normal = -normal;
                }
                canvas.put(x + canvas.width * y, depth, colour, light.lambert(normal));
            }
        }
    }
}

/// Draw spheres of world radius `radius` at `centres` (x, y, z planes of
/// equal length) as shaded discs, base colour `colour`. Non-finite centres
/// are skipped.
pub fn draw_spheres(
    canvas: &mut Canvas,
    camera: &Camera,
    light: &Light,
    centres: [&[f32]; 3],
    radius: f32,
    colour: [f32; 3],
) {
    let [xs, ys, zs] = centres;
    for ((&x, &y), &z) in xs.iter().zip(ys).zip(zs) {
        let c = Vec3::new(x, y, z);
        if !c.is_finite() {
            continue;
        }
        let Some(q) = camera.project(c) else {
            continue;
        };
        let r = radius * camera.pixels_per_unit(q.depth);
        if !(r.is_finite() && r > 0.0) {
            continue;
        }
        let x0 = (q.x - r).floor().max(0.0) as usize;
        let y0 = (q.y - r).floor().max(0.0) as usize;
        let x1 = ((q.x + r).ceil().max(0.0) as usize).min(canvas.width);
        let y1 = ((q.y + r).ceil().max(0.0) as usize).min(canvas.height);
        for y in y0..y1 {
            for x in x0..x1 {
                let dx = (x as f32 + 0.5 - q.x) / r;
                let dy = (q.y - (y as f32 + 0.5)) / r;
                let d2 = dx * dx + dy * dy;
                if d2 > 1.0 {
                    continue;
                }
                let dz = (1.0 - d2).sqrt();
                let normal = Vec3::new(dx, dy, dz);
                canvas.put(
                    x + canvas.width * y,
                    q.depth - dz * radius,
                    colour,
                    light.lambert(normal),
                );
            }
        }
    }
}

/// Twice the signed area of `(a, b, p)` in the image plane.
fn edge(a: [f32; 3], b: [f32; 3], p: [f32; 3]) -> f32 {
    (b[0] - a[0]) * (p[1] - a[1]) - (b[1] - a[1]) * (p[0] - a[0])
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::Aabb;
    use crate::io::camera::Projection;

    #[test]
    fn the_nearer_of_two_triangles_wins_whatever_the_order() {
        let cam = Camera::fit(
            Aabb::new(Vec3::ZERO, Vec3::ONE),
            0.0,
            0.0,
            20,
            20,
            Projection::Orthographic,
        )
        .unwrap();
        let quad = |z: f32| {
            vec![
                Vec3::new(0.0, 0.0, z),
                Vec3::new(1.0, 0.0, z),
                Vec3::new(1.0, 1.0, z),
                Vec3::new(0.0, 1.0, z),
            ]
        };
        let tris = [[0u32, 1, 2], [0, 2, 3]];
        let (near, far) = (quad(1.0), quad(0.0));
        let mut one = Canvas::new(20, 20);
        let mut two = Canvas::new(20, 20);
        let light = Light::default();
        draw_triangles(&mut one, &cam, &light, &far, &[], &tris, [1.0, 0.0, 0.0]);
        draw_triangles(&mut one, &cam, &light, &near, &[], &tris, [0.0, 0.0, 1.0]);
        draw_triangles(&mut two, &cam, &light, &near, &[], &tris, [0.0, 0.0, 1.0]);
        draw_triangles(&mut two, &cam, &light, &far, &[], &tris, [1.0, 0.0, 0.0]);
        assert_eq!(one, two);
        let mid = 3 * (10 + 20 * 10);
        assert!(one.rgb[mid + 2] > 0 && one.rgb[mid] == 0, "blue (near) in front");
        // shared diagonal: no pixel left out between the two halves
        assert_eq!(one.covered(), 18 * 18);
    }
}
