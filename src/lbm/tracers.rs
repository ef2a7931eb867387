//! Massless tracer particles advected with the lattice velocity (paper §3.1:
//! a coarse LBM run traced by particles drives a finer run as control
//! particles).
//!
//! Positions are in cell units of the interior (cell `(x, y, z)` spans
//! `[x, x+1) × [y, y+1) × [z, z+1)`, its centre at `x + ½`). Each step moves a
//! tracer with the trilinearly interpolated velocity of the eight surrounding
//! cell centres (midpoint rule: the velocity is sampled at the half-step
//! position). Non-liquid cells contribute zero velocity, so tracers stop at
//! walls and in gas; periodic axes wrap.

use super::solver::LbmSolver;
use crate::lbm::Face;
use crate::par::Par;

/// Tracers in structure of arrays.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Tracers {
    pub x: Vec<f32>,
    pub y: Vec<f32>,
    pub z: Vec<f32>,
}

impl Tracers {
    /// Tracers at the given positions (cell units).
    pub fn new(points: &[[f32; 3]]) -> Self {
        Self {
            x: points.iter().map(|p| p[0]).collect(),
            y: points.iter().map(|p| p[1]).collect(),
            z: points.iter().map(|p| p[2]).collect(),
        }
    }

    /// One tracer in every `stride`-th liquid cell along each axis, at its centre
    /// (the paper's authors used about one tracer per 8 fluid cells: stride 2).
    pub fn seed_liquid(s: &LbmSolver, stride: usize) -> Self {
        let [nx, ny, nz] = s.dims().size();
        let stride = stride.max(1);
        let mut pts = Vec::new();
        for z in (0..nz).step_by(stride) {
            for y in (0..ny).step_by(stride) {
                for x in (0..nx).step_by(stride) {
                    if s.is_fluid(x, y, z) && s.fill(x, y, z) >= 0.5 {
                        pts.push([x as f32 + 0.5, y as f32 + 0.5, z as f32 + 0.5]);
                    }
                }
            }
        }
        Self::new(&pts)
    }

    pub fn len(&self) -> usize {
        self.x.len()
    }

    pub fn is_empty(&self) -> bool {
        self.x.is_empty()
    }

    /// Advance every tracer by one lattice time step with the solver's current velocity.
    pub fn advect(&mut self, s: &LbmSolver) {
        advect_slices(s, &mut self.x, &mut self.y, &mut self.z);
    }

    /// [`advect`](Self::advect) with the tracers spread over `par`'s threads
    /// (each tracer reads 16 cells' moments per step: in a run with a few
    /// thousand tracers this is otherwise a serial tenth of the step). The
    /// result is the same as the serial pass, bit for bit.
    pub fn advect_with(&mut self, s: &LbmSolver, par: &Par) {
        const CHUNK: usize = 256;
        match par {
            Par::Rayon(pool, _) if self.len() > CHUNK => pool.install(|| {
                use rayon::prelude::*;
                self.x
                    .par_chunks_mut(CHUNK)
                    .zip(self.y.par_chunks_mut(CHUNK))
                    .zip(self.z.par_chunks_mut(CHUNK))
                    .for_each(|((x, y), z)| advect_slices(s, x, y, z));
            }),
            _ => self.advect(s),
        }
    }
}

/// One midpoint step of the tracers at `(x[k], y[k], z[k])`.
fn advect_slices(s: &LbmSolver, xs: &mut [f32], ys: &mut [f32], zs: &mut [f32]) {
    let periodic = s.config().faces.map(|f| f[0] == Face::Periodic);
    let size = s.dims().size().map(|n| n as f32);
    for ((x, y), z) in xs.iter_mut().zip(ys.iter_mut()).zip(zs.iter_mut()) {
        let p = [*x, *y, *z];
        let u0 = velocity_at(s, p);
        let mid = [p[0] + 0.5 * u0[0], p[1] + 0.5 * u0[1], p[2] + 0.5 * u0[2]];
        let u = velocity_at(s, mid);
        let mut q = [p[0] + u[0], p[1] + u[1], p[2] + u[2]];
        for a in 0..3 {
            if periodic[a] {
                q[a] = q[a].rem_euclid(size[a]);
            } else {
                q[a] = q[a].clamp(0.0, size[a] - 1e-4);
            }
        }
        [*x, *y, *z] = q;
    }
}

/// Trilinear interpolation of the velocity of liquid cell centres at `p`.
pub fn velocity_at(s: &LbmSolver, p: [f32; 3]) -> [f32; 3] {
    let size = s.dims().size();
    let periodic = s.config().faces.map(|f| f[0] == Face::Periodic);
    let mut base = [0i64; 3];
    let mut frac = [0.0f32; 3];
    for a in 0..3 {
        let c = p[a] - 0.5;
        base[a] = c.floor() as i64;
        frac[a] = c - c.floor();
    }
    let mut u = [0.0f32; 3];
    for corner in 0..8 {
        let mut idx = [0usize; 3];
        let mut w = 1.0f32;
        let mut inside = true;
        for a in 0..3 {
            let bit = (corner >> a) & 1;
            let mut c = base[a] + bit as i64;
            let n = size[a] as i64;
            if periodic[a] {
                c = c.rem_euclid(n);
            } else if c < 0 || c >= n {
                inside = false;
            }
            idx[a] = c.max(0) as usize;
            w *= if bit == 1 { frac[a] } else { 1.0 - frac[a] };
        }
        if inside && w > 0.0 && s.is_fluid(idx[0], idx[1], idx[2]) {
            let v = s.moments(idx[0], idx[1], idx[2]).u;
            for a in 0..3 {
                u[a] += w * v[a];
            }
        }
    }
    u
}
