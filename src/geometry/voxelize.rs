//! Voxelisation: which cells of a [`Grid`] have their centre inside a closed
//! mesh (or a [`super::Shape`]).
//!
//! ## Rows of sorted crossings
//! Every row of cells along x is a ray at the row's `(y, z)` centre. The
//! triangles whose y–z bounding box reaches the row are binned to it once
//! (a counting sort into one flat array). Per row, each binned triangle the
//! ray passes through gives a crossing `x` with a sign from its normal
//! (entering +1, leaving −1); the crossings are sorted and a running winding
//! number fills the cells between them whose winding is not zero. That is
//! the winding-number rule of [`ClosedMesh::contains`] along a line, at the
//! cost of the triangles near the row instead of all triangles per cell.
//!
//! ## Robust fallback
//! A ray that passes within the mesh tolerance of a triangle's edge or
//! vertex (seen along x), or whose crossings do not sum to zero, is not
//! trusted: every cell of that row is decided by [`ClosedMesh::contains`]
//! (winding number with on-surface test). So rays that hit edges, vertices or
//! faces parallel to x never decide anything; [`VoxelStats::fallback_rows`]
//! counts them. Centres on the surface count as inside, as in
//! `ClosedMesh::contains` (within the tolerance; a centre within the
//! tolerance of the surface may be decided either way).
//!
//! ## Threads
//! One z-layer of cells is one work item of the caller's [`Par`].

use super::grid::Grid;
use super::inside::{edge, segment_distance2, ClosedMesh};
use crate::par::Par;
use glam::DVec3;
use std::sync::atomic::{AtomicUsize, Ordering};

/// What a mesh voxelisation did.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct VoxelStats {
    /// Cells marked inside.
    pub inside_cells: usize,
    /// Rows decided cell by cell by the winding-number fallback.
    pub fallback_rows: usize,
}

/// Marks the cells of `grid` whose centres lie inside `mesh` (index
/// `i + nx·(j + ny·k)`).
pub fn voxelize_mesh(mesh: &ClosedMesh, grid: &Grid, par: &Par) -> (Vec<bool>, VoxelStats) {
    let [nx, ny, _] = grid.dims();
    let tol = mesh.tolerance();
    let (start, ids) = bin_rows(mesh, grid);
    let mut mask = vec![false; grid.cells()];
    let fallback = AtomicUsize::new(0);
    let inside = AtomicUsize::new(0);
    par.for_each_chunk_mut(&mut mask, nx * ny, |first, layer| {
        // The layer's z index from its place in the mask.
        let k = first / (nx * ny);
        let mut cross: Vec<(f64, i32)> = Vec::new();
        let (mut fb, mut count) = (0, 0);
        for j in 0..ny {
            let r = j + ny * k;
            let row = &mut layer[j * nx..(j + 1) * nx];
            let ids = &ids[start[r]..start[r + 1]];
            if ids.is_empty() {
                continue;
            }
            let (yc, zc) = (grid.axis_centre(1, j), grid.axis_centre(2, k));
            if !fill_row(mesh, grid, ids, yc, zc, tol, &mut cross, row) {
                fb += 1;
                let b = mesh.bounds();
                for i in grid.centres_within(0, b.min.x as f64 - tol, b.max.x as f64 + tol) {
                    row[i] = mesh.contains_f64(DVec3::new(grid.axis_centre(0, i), yc, zc));
                }
            }
            count += row.iter().filter(|&&v| v).count();
        }
        fallback.fetch_add(fb, Ordering::Relaxed);
        inside.fetch_add(count, Ordering::Relaxed);
    });
    let stats = VoxelStats {
        inside_cells: inside.into_inner(),
        fallback_rows: fallback.into_inner(),
    };
    (mask, stats)
}

/// Triangles per row `j + ny·k` whose y–z bounds (widened by the tolerance)
/// reach the row centre, as CSR offsets and triangle ids.
fn bin_rows(mesh: &ClosedMesh, grid: &Grid) -> (Vec<usize>, Vec<u32>) {
    let [_, ny, nz] = grid.dims();
    let tol = mesh.tolerance();
    let ranges: Vec<_> = mesh
        .triangles_f64()
        .iter()
        .map(|t| {
            let lo = t[0].min(t[1]).min(t[2]);
            let hi = t[0].max(t[1]).max(t[2]);
            (
                grid.centres_within(1, lo.y - tol, hi.y + tol),
                grid.centres_within(2, lo.z - tol, hi.z + tol),
            )
        })
        .collect();
    let mut start = vec![0usize; ny * nz + 1];
    for (jr, kr) in &ranges {
        for k in kr.clone() {
            for j in jr.clone() {
                start[j + ny * k + 1] += 1;
            }
        }
    }
    for r in 0..ny * nz {
        start[r + 1] += start[r];
    }
    let mut fill = start.clone();
    let mut ids = vec![0u32; start[ny * nz]];
    for (t, (jr, kr)) in ranges.iter().enumerate() {
        for k in kr.clone() {
            for j in jr.clone() {
                let r = j + ny * k;
                ids[fill[r]] = t as u32;
                fill[r] += 1;
            }
        }
    }
    (start, ids)
}

/// Fills one row from its sorted crossings; false when the row must be
/// decided by the fallback (see the module docs).
#[allow(clippy::too_many_arguments)]
fn fill_row(
    mesh: &ClosedMesh,
    grid: &Grid,
    ids: &[u32],
    yc: f64,
    zc: f64,
    tol: f64,
    cross: &mut Vec<(f64, i32)>,
    row: &mut [bool],
) -> bool {
    cross.clear();
    let tris = mesh.triangles_f64();
    let tol2 = tol * tol;
    for &t in ids {
        let [a, b, c] = tris[t as usize];
        let p = [(a.y, a.z), (b.y, b.z), (c.y, c.z)];
        for e in 0..3 {
            if segment_distance2((yc, zc), p[e], p[(e + 1) % 3]) <= tol2 {
                return false;
            }
        }
        let n = (b - a).cross(c - a);
        if n.x == 0.0 {
            continue; // parallel to x and (checked above) not touching the ray
        }
        let s = n.x.signum();
        let inside = (0..3).all(|e| edge(p[e], p[(e + 1) % 3], (yc, zc)) * s > 0.0);
        if inside {
            let x = a.x - (n.y * (yc - a.y) + n.z * (zc - a.z)) / n.x;
            let x = x.clamp(a.x.min(b.x).min(c.x), a.x.max(b.x).max(c.x));
            cross.push((x, if n.x > 0.0 { -1 } else { 1 }));
        }
    }
    if cross.iter().map(|c| c.1).sum::<i32>() != 0 {
        return false;
    }
    cross.sort_unstable_by(|u, v| u.0.total_cmp(&v.0));
    let mut w = 0;
    for pair in cross.windows(2) {
        w += pair[0].1;
        if w != 0 {
            for i in grid.centres_within(0, pair[0].0 - tol, pair[1].0 + tol) {
                row[i] = true;
            }
        }
    }
    true
}
