//! [`Shape`]: the solids a scene names (a box, a sphere or a closed mesh),
//! with one inside rule for all of them: a point on the boundary is inside.

use super::grid::Grid;
use super::inside::ClosedMesh;
use super::mesh::{Aabb, TriMesh};
use super::voxelize::voxelize_mesh;
use crate::par::Par;
use glam::{DVec3, Vec3};
use std::sync::Arc;

/// A solid: box, sphere or closed mesh.
#[derive(Clone, Debug)]
pub enum Shape {
    /// The closed box `min ≤ p ≤ max`.
    Box(Aabb),
    /// The closed ball `|p − centre| ≤ radius`.
    Sphere { centre: Vec3, radius: f32 },
    /// A closed mesh (shared, since scenes may place one mesh several times).
    Mesh(Arc<ClosedMesh>),
}

impl Shape {
    /// True when `p` lies inside or on the boundary.
    pub fn contains(&self, p: Vec3) -> bool {
        self.contains_f64(p.as_dvec3())
    }

    pub(crate) fn contains_f64(&self, p: DVec3) -> bool {
        match self {
            Shape::Box(b) => p.cmpge(b.min.as_dvec3()).all() && p.cmple(b.max.as_dvec3()).all(),
            Shape::Sphere { centre, radius } => {
                let r = *radius as f64;
                (p - centre.as_dvec3()).length_squared() <= r * r
            }
            Shape::Mesh(m) => m.contains_f64(p),
        }
    }

    /// Bounding box.
    pub fn bounds(&self) -> Aabb {
        match self {
            Shape::Box(b) => *b,
            Shape::Sphere { centre, radius } => Aabb::new(*centre - *radius, *centre + *radius),
            Shape::Mesh(m) => m.bounds(),
        }
    }

    /// Exact volume of a box or sphere; enclosed volume of a mesh.
    pub fn volume(&self) -> f64 {
        match self {
            Shape::Box(b) => {
                let s = b.size().as_dvec3();
                s.x * s.y * s.z
            }
            Shape::Sphere { radius, .. } => 4.0 / 3.0 * std::f64::consts::PI * (*radius as f64).powi(3),
            Shape::Mesh(m) => m.volume(),
        }
    }

    /// The boundary as a mesh: a box's 12 triangles, a mesh's own triangles;
    /// `None` for a sphere (sampled analytically, see [`super::sample`]).
    pub fn surface_mesh(&self) -> Option<TriMesh> {
        match self {
            Shape::Box(b) => Some(TriMesh::cuboid(b.min, b.max)),
            Shape::Sphere { .. } => None,
            Shape::Mesh(m) => Some(m.mesh().clone()),
        }
    }

    /// Marks the cells of `grid` whose centres lie inside (index
    /// `i + nx·(j + ny·k)`); meshes go through [`voxelize_mesh`], boxes and
    /// spheres test each cell centre. One z-layer per work item.
    pub fn voxelize(&self, grid: &Grid, par: &Par) -> Vec<bool> {
        if let Shape::Mesh(m) = self {
            return voxelize_mesh(m, grid, par).0;
        }
        let [nx, ny, _] = grid.dims();
        let mut mask = vec![false; grid.cells()];
        par.for_each_chunk_mut(&mut mask, nx * ny, |first, layer| {
            let k = first / (nx * ny);
            let zc = grid.axis_centre(2, k);
            for j in 0..ny {
                let yc = grid.axis_centre(1, j);
                for i in 0..nx {
                    layer[i + nx * j] = self.contains_f64(DVec3::new(grid.axis_centre(0, i), yc, zc));
                }
            }
        });
        mask
    }
}
