//! [`TriMesh::repair`]: the few fixes that are safe to make without asking,
//! each counted in a [`RepairReport`] so nothing changes silently.
//!
//! In order:
//! 1. **weld**: a vertex within `weld_distance` (Euclidean) of an earlier
//!    kept vertex is replaced by it; otherwise it is kept. Vertices are taken
//!    in order, so the result is deterministic; welding is not transitive (a
//!    chain of near points may keep more than one). `weld_distance = 0`
//!    welds bitwise-equal positions only (`-0.0` equals `0.0`).
//! 2. **drop** triangles that touch a non-finite vertex, that are degenerate
//!    after welding (see [`super::mesh`]), or that repeat an earlier triangle
//!    with the same three vertices (in either winding).
//! 3. **compact**: vertices no triangle uses are removed; the others keep
//!    their order.
//!
//! It never reorients triangles, closes holes or resolves self-intersections:
//! run [`TriMesh::check`] afterwards to see whether the result is closed.

use super::mesh::TriMesh;
use glam::Vec3;
use std::collections::{HashMap, HashSet};

/// What [`TriMesh::repair`] changed.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct RepairReport {
    pub welded_vertices: usize,
    pub dropped_non_finite: usize,
    pub dropped_degenerate: usize,
    pub dropped_duplicate: usize,
    pub removed_unused_vertices: usize,
}

impl RepairReport {
    /// True when repair changed nothing.
    pub fn is_noop(&self) -> bool {
        *self == RepairReport::default()
    }
}

impl TriMesh {
    /// Welds, drops and compacts as the module docs describe.
    pub fn repair(&self, weld_distance: f32) -> (TriMesh, RepairReport) {
        let mut report = RepairReport::default();
        let remap = weld(self.positions(), weld_distance.max(0.0), &mut report);
        let welded = TriMesh::new(
            self.positions().to_vec(),
            self.triangles().iter().map(|t| t.map(|i| remap[i as usize])).collect(),
        )
        .expect("welded indices point at kept vertices");
        let mut seen: HashSet<[u32; 3]> = HashSet::new();
        let mut kept = Vec::with_capacity(welded.triangles().len());
        for (t, tri) in welded.triangles().iter().enumerate() {
            if tri.iter().any(|&i| !welded.positions()[i as usize].is_finite()) {
                report.dropped_non_finite += 1;
            } else if welded.is_degenerate(t) {
                report.dropped_degenerate += 1;
            } else {
                let mut key = *tri;
                key.sort_unstable();
                if seen.insert(key) {
                    kept.push(*tri);
                } else {
                    report.dropped_duplicate += 1;
                }
            }
        }
        // Compact, keeping the order of the vertices that stay.
        let mut used = vec![false; welded.positions().len()];
        kept.iter().flatten().for_each(|&i| used[i as usize] = true);
        let mut new_index = vec![u32::MAX; used.len()];
        let mut positions = Vec::new();
        for (i, _) in used.iter().enumerate().filter(|u| *u.1) {
            new_index[i] = positions.len() as u32;
            positions.push(welded.positions()[i]);
        }
        kept.iter_mut().flatten().for_each(|i| *i = new_index[*i as usize]);
        report.removed_unused_vertices = self.positions().len() - report.welded_vertices - positions.len();
        (
            TriMesh::new(positions, kept).expect("compacted indices are in range"),
            report,
        )
    }
}

/// Index of the kept vertex each vertex maps to.
fn weld(positions: &[Vec3], eps: f32, report: &mut RepairReport) -> Vec<u32> {
    let mut remap: Vec<u32> = (0..positions.len() as u32).collect();
    if eps == 0.0 || !eps.is_finite() {
        let mut first: HashMap<[u32; 3], u32> = HashMap::new();
        for (i, p) in positions.iter().enumerate() {
            if !p.is_finite() {
                continue;
            }
            let key = (*p + Vec3::ZERO).to_array().map(f32::to_bits); // -0 == +0
            let keep = *first.entry(key).or_insert(i as u32);
            if keep != i as u32 {
                remap[i] = keep;
                report.welded_vertices += 1;
            }
        }
        return remap;
    }
    let cell = |p: Vec3| (p / eps).floor().as_i64vec3().to_array();
    let mut buckets: HashMap<[i64; 3], Vec<u32>> = HashMap::new();
    for (i, p) in positions.iter().enumerate() {
        if !p.is_finite() {
            continue;
        }
        let c = cell(*p);
        let mut found = None;
        'search: for dz in -1..=1 {
            for dy in -1..=1 {
                for dx in -1..=1 {
                    if let Some(list) = buckets.get(&[
                        c[0].saturating_add(dx),
                        c[1].saturating_add(dy),
                        c[2].saturating_add(dz),
                    ]) {
                        if let Some(&k) = list.iter().find(|&&k| positions[k as usize].distance(*p) <= eps) {
                            found = Some(k);
                            break 'search;
                        }
                    }
                }
            }
        }
        match found {
            Some(k) => {
                remap[i] = k;
                report.welded_vertices += 1;
            }
            None => buckets.entry(c).or_default().push(i as u32),
        }
    }
    remap
}
