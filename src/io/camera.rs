//! The camera of the shaded previews ([`super::shade`]): it looks at a box
//! from a direction given by azimuth and elevation and maps world points to
//! pixels and depths.
//!
//! * **Direction.** +y is up. Azimuth 0° looks along −z (x to the right),
//!   positive azimuth turns the camera about +y towards +x; elevation is the
//!   angle above the x–z plane (90° looks straight down).
//! * **Orthographic** (default): the box's eight corners fit the image with a
//!   margin of 5 % on each side; one world unit is [`Camera::pixels_per_unit`]
//!   pixels everywhere, so areas can be read off an image.
//! * **Perspective**: a pinhole with vertical field of view `fov` degrees, far
//!   enough back that the box's bounding sphere fits.
//!
//! Pixel `(i, j)` covers `[i, i+1) × [j, j+1)`, rows top to bottom; depth
//! grows away from the camera.

use crate::geometry::Aabb;
use glam::Vec3;

/// How world points reach the image plane.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Projection {
    Orthographic,
    /// Vertical field of view in degrees (1 ..= 120).
    Perspective {
        fov: f32,
    },
}

/// A camera fitted to a box.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Camera {
    width: usize,
    height: usize,
    right: Vec3,
    up: Vec3,
    forward: Vec3,
    /// Orthographic: the look-at point; perspective: the eye.
    origin: Vec3,
    /// Orthographic: pixels per world unit; perspective: focal length in pixels.
    focal: f32,
    perspective: bool,
}

/// A projected point: pixel coordinates (x right, y down) and depth.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Projected {
    pub x: f32,
    pub y: f32,
    pub depth: f32,
}

impl Camera {
    /// A `width × height` camera looking at `bounds` from `azimuth`,
    /// `elevation` (degrees).
    ///
    /// # Errors
    /// A message naming the bad parameter: an image side of 0 or above 16384,
    /// an elevation outside −90 ..= 90, a non-finite angle or box, a field of
    /// view outside 1 ..= 120.
    pub fn fit(
        bounds: Aabb,
        azimuth: f32,
        elevation: f32,
        width: usize,
        height: usize,
        projection: Projection,
    ) -> Result<Self, String> {
        if !(1..=16384).contains(&width) || !(1..=16384).contains(&height) {
            return Err(format!(
                "image size {width} × {height}: each side must be 1 ..= 16384 pixels"
            ));
        }
        if !azimuth.is_finite() {
            return Err(format!("--azimuth {azimuth}: must be a finite angle in degrees"));
        }
        if !(elevation.is_finite() && (-90.0..=90.0).contains(&elevation)) {
            return Err(format!("--elevation {elevation}: accepted range −90 ..= 90 degrees"));
        }
        if !(bounds.min.is_finite() && bounds.max.is_finite()) {
            return Err("the scene's bounding box is not finite".into());
        }
        let (az, el) = (azimuth.to_radians(), elevation.to_radians());
        let towards_eye = Vec3::new(el.cos() * az.sin(), el.sin(), el.cos() * az.cos());
        let forward = -towards_eye;
        let right = Vec3::new(az.cos(), 0.0, -az.sin());
        let up = right.cross(forward).normalize();
        let centre = bounds.centre();
        let (w, h) = (width as f32, height as f32);
        match projection {
            Projection::Orthographic => {
                let (mut ex, mut ey) = (0.0f32, 0.0f32);
                for c in corners(&bounds) {
                    let d = c - centre;
                    ex = ex.max(d.dot(right).abs());
                    ey = ey.max(d.dot(up).abs());
                }
                let sx = if ex > 0.0 { 0.45 * w / ex } else { f32::INFINITY };
                let sy = if ey > 0.0 { 0.45 * h / ey } else { f32::INFINITY };
                let focal = sx.min(sy);
                let focal = if focal.is_finite() { focal } else { 1.0 };
                Ok(Self {
                    width,
                    height,
                    right,
                    up,
                    forward,
                    origin: centre,
                    focal,
                    perspective: false,
                })
            }
            Projection::Perspective { fov } => {
                if !(fov.is_finite() && (1.0..=120.0).contains(&fov)) {
                    return Err(format!("field of view {fov}: accepted range 1 ..= 120 degrees"));
                }
                let half = 0.5 * fov.to_radians();
                // the bounding sphere fits the smaller image side
                let radius = (0.5 * bounds.size().length()).max(1e-6);
                let aspect = (w / h).min(1.0);
                let dist = radius / (half.tan() * aspect).atan().sin() * 1.05;
                Ok(Self {
                    width,
                    height,
                    right,
                    up,
                    forward,
                    origin: centre + towards_eye * dist,
                    focal: 0.5 * h / half.tan(),
                    perspective: true,
                })
            }
        }
    }

    /// Image width in pixels.
    pub fn width(&self) -> usize {
        self.width
    }

    /// Image height in pixels.
    pub fn height(&self) -> usize {
        self.height
    }

    /// Pixels per world unit at `depth` (the same everywhere for orthographic).
    pub fn pixels_per_unit(&self, depth: f32) -> f32 {
        if self.perspective {
            self.focal / depth.max(1e-6)
        } else {
            self.focal
        }
    }

    /// Where `p` lands; `None` behind a perspective eye.
    pub fn project(&self, p: Vec3) -> Option<Projected> {
        let d = p - self.origin;
        let (x, y, z) = (d.dot(self.right), d.dot(self.up), d.dot(self.forward));
        let s = if self.perspective {
            if z <= 1e-6 {
                return None;
            }
            self.focal / z
        } else {
            self.focal
        };
        Some(Projected {
            x: 0.5 * self.width as f32 + x * s,
            y: 0.5 * self.height as f32 - y * s,
            depth: z,
        })
    }

    /// A world direction in view space: x right, y up, z towards the camera.
    pub fn to_view(&self, n: Vec3) -> Vec3 {
        Vec3::new(n.dot(self.right), n.dot(self.up), -n.dot(self.forward))
    }
}

fn corners(b: &Aabb) -> [Vec3; 8] {
    core::array::from_fn(|k| {
        Vec3::new(
            if k & 1 == 0 { b.min.x } else { b.max.x },
            if k & 2 == 0 { b.min.y } else { b.max.y },
            if k & 4 == 0 { b.min.z } else { b.max.z },
        )
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn front_view_maps_the_box_centre_to_the_image_centre_and_x_to_the_right() {
        let b = Aabb::new(Vec3::ZERO, Vec3::new(2.0, 1.0, 1.0));
        let c = Camera::fit(b, 0.0, 0.0, 200, 100, Projection::Orthographic).unwrap();
        let p = c.project(b.centre()).unwrap();
        assert!((p.x - 100.0).abs() < 1e-4 && (p.y - 50.0).abs() < 1e-4);
        let q = c.project(Vec3::new(2.0, 1.0, 0.5)).unwrap();
        assert!(q.x > p.x && q.y < p.y, "+x right, +y up");
        // the nearer face (+z) is closer
        assert!(c.project(Vec3::new(1.0, 0.5, 1.0)).unwrap().depth < p.depth);
        assert!(
            (c.pixels_per_unit(0.0) - 90.0).abs() < 1e-3,
            "2 units over 90 % of 200 px"
        );
    }

    #[test]
    fn bad_parameters_are_refused_by_name() {
        let b = Aabb::new(Vec3::ZERO, Vec3::ONE);
        assert!(Camera::fit(b, 0.0, 95.0, 10, 10, Projection::Orthographic)
            .unwrap_err()
            .contains("--elevation"));
        assert!(Camera::fit(b, 0.0, 0.0, 0, 10, Projection::Orthographic)
            .unwrap_err()
            .contains("image size"));
        assert!(Camera::fit(b, 0.0, 0.0, 10, 10, Projection::Perspective { fov: 0.0 })
            .unwrap_err()
            .contains("field of view"));
    }

    #[test]
    fn perspective_sees_the_whole_box() {
        let b = Aabb::new(Vec3::ZERO, Vec3::new(3.0, 1.0, 2.0));
        let c = Camera::fit(b, 30.0, 25.0, 160, 120, Projection::Perspective { fov: 40.0 }).unwrap();
        for k in corners(&b) {
            let p = c.project(k).unwrap();
            assert!(p.x >= 0.0 && p.x <= 160.0 && p.y >= 0.0 && p.y <= 120.0, "{p:?}");
        }
    }
}
