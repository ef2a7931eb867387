//! Boundary particles (Akinci et al. 2012): static particles sampled on the
//! walls, each with a volume `V_b = 1 / Σ_k W(x_b − x_k)` summed over the
//! boundary particles near it (Akinci eq. 4; `ψ_b = ρ0 V_b`), so a densely
//! sampled patch of wall counts for as much fluid as a sparse one.
//!
//! Walls enter the density (`ρ0 Σ_b V_b W_ib`, Akinci eq. 6) and the
//! pressure forces (Akinci eq. 10); they are free-slip.
//!
//! Boxes are sampled here ([`Boundary::add_tank`]) on the fluid's lattice,
//! `layers ≥ ⌈h/d⌉` deep: such a wall is a frozen continuation of the fluid
//! lattice, so its particles take the fluid volume `V` ("lattice walls"),
//! which gives exactly `ρ0` next to flat walls, edges and corners. (Akinci's
//! sum over boundary neighbours only would see one side of the wall and
//! over-estimate `V_b`: a 2-layer wall then over-densifies the adjacent fluid
//! by ~3 %, corners by ~5 %.) Any other surface (a triangle mesh sampled
//! elsewhere) comes in as points and normals ([`Boundary::add_points`]) and
//! gets Akinci's volumes.

use super::grid::{Grid, OutsideGrid};
use super::kernels::Kernel;
use crate::par::Par;
use std::collections::HashSet;

/// Static boundary particles.
#[derive(Default)]
pub struct Boundary {
    x: Vec<f32>,
    y: Vec<f32>,
    z: Vec<f32>,
    /// Outward normals as given (kept for later wall models; Akinci's pressure
    /// coupling does not need them). Zero for sampled boxes' corners.
    normals: [Vec<f32>; 3],
    volume: Vec<f32>,
    /// Sampled on the fluid lattice (volume = fluid volume) rather than Akinci's sum.
    lattice: Vec<bool>,
    /// Per sample, the share of the wall viscosity it exerts (`SphConfig::wall_viscosity`):
    /// empty when every sample exerts all of it.
    friction: Vec<f32>,
    grid: Option<Grid>,
}

impl Boundary {
    pub fn new() -> Self {
        Self::default()
    }

    pub fn len(&self) -> usize {
        self.x.len()
    }

    pub fn is_empty(&self) -> bool {
        self.x.is_empty()
    }

    /// Add sampled surface points with their normals (one normal per point).
    ///
    /// # Panics
    /// When the two lists differ in length.
    pub fn add_points(&mut self, points: &[[f32; 3]], normals: &[[f32; 3]]) {
        self.add(points, normals, false);
    }

    /// Add points that lie on the fluid's lattice (a frozen continuation of
    /// it, like [`add_tank`](Self::add_tank)'s walls, e.g. a solid obstacle
    /// sampled `⌈h/d⌉` layers deep): they take the fluid volume V, not
    /// Akinci's sum. Normals are zero. A point already held as a lattice
    /// point (the same coordinates, e.g. where two obstacles overlap) is
    /// left out: a doubled site would count its volume twice.
    pub fn add_lattice_points(&mut self, points: &[[f32; 3]]) {
        let key = |p: [f32; 3]| p.map(f32::to_bits);
        let mut seen: HashSet<[u32; 3]> = (0..self.len())
            .filter(|&b| self.lattice[b])
            .map(|b| key(self.position(b)))
            .collect();
        let fresh: Vec<[f32; 3]> = points.iter().copied().filter(|&p| seen.insert(key(p))).collect();
        self.add(&fresh, &vec![[0.0; 3]; fresh.len()], true);
    }

    fn add(&mut self, points: &[[f32; 3]], normals: &[[f32; 3]], lattice: bool) {
        assert_eq!(points.len(), normals.len(), "one normal per boundary point");
        self.lattice.extend(std::iter::repeat_n(lattice, points.len()));
        if !self.friction.is_empty() {
            self.friction.extend(std::iter::repeat_n(1.0, points.len()));
        }
        for (p, n) in points.iter().zip(normals) {
            self.x.push(p[0]);
            self.y.push(p[1]);
            self.z.push(p[2]);
            for (plane, &v) in self.normals.iter_mut().zip(n) {
                plane.push(v);
            }
        }
        self.grid = None;
    }

    /// Walls of a tank whose *inside* is the box `[lo, hi]`: `layers` layers
    /// of particles at `spacing`, the first half a spacing outside each face
    /// (so fluid sampled from `lo + spacing/2` sits one spacing from the wall
    /// particles). With `open_top` the +y face is left out.
    pub fn add_tank(&mut self, lo: [f32; 3], hi: [f32; 3], spacing: f32, layers: usize, open_top: bool) {
        let n: [i64; 3] = std::array::from_fn(|a| ((hi[a] - lo[a]) / spacing).round() as i64);
        let l = layers as i64;
        let top = if open_top { n[1] } else { n[1] + l };
        let mut pts = Vec::new();
        let mut nrm = Vec::new();
        for k in -l..n[2] + l {
            for j in -l..top {
                for i in -l..n[0] + l {
                    let idx = [i, j, k];
                    let outside = (0..3).any(|a| idx[a] < 0 || idx[a] >= n[a]);
                    if !outside {
                        continue;
                    }
                    pts.push(std::array::from_fn(|a| lo[a] + (idx[a] as f32 + 0.5) * spacing));
                    nrm.push(std::array::from_fn(|a| {
                        if idx[a] < 0 {
                            1.0
                        } else if idx[a] >= n[a] {
                            -1.0
                        } else {
                            0.0
                        }
                    }));
                }
            }
        }
        self.add(&pts, &nrm, true);
    }

    /// Sort the particles along the grid's curve and compute their volumes
    /// (`fluid_volume` for lattice walls, Akinci's sum otherwise). The grid's
    /// cells coincide with `fluid`'s (see [`Grid::aligned`]), so a fluid
    /// particle's boundary candidates change exactly when its fluid cell does.
    pub(crate) fn prepare<K: Kernel>(
        &mut self,
        k: &K,
        fluid_volume: f32,
        fluid: &Grid,
        par: &Par,
    ) -> Result<(), OutsideGrid> {
        if self.is_empty() {
            self.grid = None;
            return Ok(());
        }
        let (lo, hi) = self.bounds();
        let pad = k.radius();
        let mut grid = Grid::aligned(lo.map(|v| v - pad), hi.map(|v| v + pad), fluid);
        grid.build([&self.x, &self.y, &self.z], par)?;
        let order = grid.sorted().to_vec();
        for v in [&mut self.x, &mut self.y, &mut self.z]
            .into_iter()
            .chain(self.normals.iter_mut())
        {
            let old = v.clone();
            for (d, &o) in v.iter_mut().zip(&order) {
                *d = old[o as usize];
            }
        }
        let old = self.lattice.clone();
        for (d, &o) in self.lattice.iter_mut().zip(&order) {
            *d = old[o as usize];
        }
        let old = self.friction.clone();
        for (d, &o) in self.friction.iter_mut().zip(&order) {
            *d = old[o as usize];
        }
        grid.mark_identity();
        self.volume.clear();
        for b in 0..self.len() {
            if self.lattice[b] {
                self.volume.push(fluid_volume);
                continue;
            }
            let mut sum = 0.0f32;
            grid.for_each_within(self.position(b), k.radius(), |_, d2| sum += k.w(d2.sqrt()));
            self.volume.push(1.0 / sum);
        }
        self.grid = Some(grid);
        Ok(())
    }

    /// The share (0 ..= 1) of the wall viscosity each sample exerts, from its
    /// position: 0 makes it free-slip, 1 (every sample's share without this
    /// call, and that of samples added later) no-slip. E.g. a slab between
    /// frictionless side walls over a no-slip floor.
    ///
    /// # Panics
    /// When `share` gives a value outside `0 ..= 1`.
    pub fn set_friction(&mut self, share: impl Fn([f32; 3]) -> f32) {
        self.friction = (0..self.len()).map(|b| share(self.position(b))).collect();
        assert!(
            self.friction.iter().all(|f| (0.0..=1.0).contains(f)),
            "friction shares lie in 0 ..= 1"
        );
    }

    /// Samples on the fluid's lattice ([`Boundary::add_lattice_points`] and
    /// [`Boundary::add_tank`]'s walls): the ones that can carry a pressure of
    /// their own (`DfsphConfig::wall_pressure`).
    pub fn lattice_samples(&self) -> usize {
        self.lattice.iter().filter(|&&l| l).count()
    }

    /// Per sample, the share of the wall viscosity it exerts; `None`: all of it.
    pub fn friction(&self) -> Option<&[f32]> {
        (!self.friction.is_empty()).then_some(&self.friction[..])
    }

    /// Bounding box of the particles.
    pub fn bounds(&self) -> ([f32; 3], [f32; 3]) {
        let mut lo = [f32::INFINITY; 3];
        let mut hi = [f32::NEG_INFINITY; 3];
        for b in 0..self.len() {
            let p = self.position(b);
            for a in 0..3 {
                lo[a] = lo[a].min(p[a]);
                hi[a] = hi[a].max(p[a]);
            }
        }
        (lo, hi)
    }

    pub fn position(&self, b: usize) -> [f32; 3] {
        [self.x[b], self.y[b], self.z[b]]
    }

    pub fn positions(&self) -> [&[f32]; 3] {
        [&self.x, &self.y, &self.z]
    }

    pub fn normal(&self, b: usize) -> [f32; 3] {
        [self.normals[0][b], self.normals[1][b], self.normals[2][b]]
    }

    /// Whether each particle was sampled on the fluid lattice (takes the fluid volume).
    pub(crate) fn lattice(&self) -> &[bool] {
        &self.lattice
    }

    /// Volumes `V_b` (after the solver prepared the boundary).
    pub fn volumes(&self) -> &[f32] {
        &self.volume
    }

    pub(crate) fn grid(&self) -> Option<&Grid> {
        self.grid.as_ref()
    }

    /// Bytes held.
    pub fn bytes(&self) -> usize {
        4 * 7 * self.x.capacity()
            + 4 * self.friction.capacity()
            + self.lattice.capacity()
            + self.grid.as_ref().map_or(0, Grid::bytes)
    }
}

/// Lattice points `lo + (i + ½) spacing` inside the box `[lo, hi]`: fluid
/// sampled from a box at the particle spacing.
pub fn box_lattice(lo: [f32; 3], hi: [f32; 3], spacing: f32) -> Vec<[f32; 3]> {
    let n: [usize; 3] = std::array::from_fn(|a| ((hi[a] - lo[a]) / spacing).round().max(0.0) as usize);
    let mut out = Vec::with_capacity(n[0] * n[1] * n[2]);
    for k in 0..n[2] {
        for j in 0..n[1] {
            for i in 0..n[0] {
                let idx = [i, j, k];
                out.push(std::array::from_fn(|a| lo[a] + (idx[a] as f32 + 0.5) * spacing));
            }
        }
    }
    out
}
