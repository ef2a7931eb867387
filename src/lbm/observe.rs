//! Reading the state of an [`LbmSolver`] between steps: the moments of a
//! cell, whole fields for frames, rows for samplers, the liquid mass, the
//! fastest speed and the stability scan (first non-finite value).

use super::d3q19::{density_momentum, C, OPP, Q};
use super::lattice::cell;
use super::solver::{LbmSolver, Moments};
use crate::par::Par;

/// Stability-scan time per liquid cell at one thread, for [`Par`]'s choice to
/// share it (about 20 ns measured in the default T-junction, 7k liquid cells).
const SCAN_NS: u64 = 20;

impl LbmSolver {
    /// True when `(x, y, z)` (0-based interior) is a fluid cell.
    pub fn is_fluid(&self, x: usize, y: usize, z: usize) -> bool {
        cell::is_liquid(self.lattice.kind(self.lattice.dims.interior(x, y, z)))
    }

    /// Pre-collision population `f_i − w_i` of a fluid cell at the current step.
    #[inline]
    fn population(&self, idx: usize, i: usize) -> f32 {
        self.lattice.raw()[self.lattice.pre_slot(self.time % 2 == 1, idx, i)]
    }

    /// Density and velocity of a fluid cell (0-based interior coordinates).
    /// The velocity includes half the body force, `u = (Σ c f + F/2)/ρ`,
    /// which is the physical velocity under both forcing schemes.
    pub fn moments(&self, x: usize, y: usize, z: usize) -> Moments {
        let idx = self.lattice.dims.interior(x, y, z);
        let mut rho = 1.0f32;
        let mut j = [0.0f32; 3];
        for i in 0..Q {
            let g = self.population(idx, i);
            rho += g;
            for a in 0..3 {
                j[a] += C[i][a] as f32 * g;
            }
        }
        let f = self.cell_force(idx);
        Moments {
            rho,
            u: core::array::from_fn(|a| (j[a] + 0.5 * f[a]) / rho),
        }
    }

    fn cell_force(&self, idx: usize) -> [f32; 3] {
        match &self.force_field {
            Some(ff) => [ff[0].as_slice()[idx], ff[1].as_slice()[idx], ff[2].as_slice()[idx]],
            None => self.config.body_force,
        }
    }

    /// The pre-collision populations of each fluid run at the current step,
    /// as 19 unit-stride slices (`f_i` of the run's cells is `slices[i]`).
    fn run_populations(&self) -> impl Iterator<Item = (usize, [&[f32]; Q])> + '_ {
        let odd = self.time % 2 == 1;
        self.sweep.runs().iter().map(move |r| {
            let (start, len) = (r.start as usize, r.len as usize);
            let slices = core::array::from_fn(|i| {
                if odd {
                    let from = self.lattice.neighbour(start, OPP[i]);
                    &self.lattice.plane(OPP[i])[from..from + len]
                } else {
                    &self.lattice.plane(i)[start..start + len]
                }
            });
            (start, slices)
        })
    }

    /// Density, velocity, cell type and fill fraction of every interior cell,
    /// x fastest (index `x + nx·(y + ny·z)`), as written into frame dumps.
    /// Non-liquid cells get density and velocity 0. Row by row over unit-stride
    /// plane slices, so it runs at memory speed.
    pub fn write_fields(&self, rho: &mut [f32], u: [&mut [f32]; 3], flags: &mut [u8], mut fill: Option<&mut [f32]>) {
        let d = self.lattice.dims;
        let n = d.cells();
        assert!(
            rho.len() == n && u.iter().all(|c| c.len() == n) && flags.len() == n,
            "field buffers of {n} cells"
        );
        let [ux, uy, uz] = u;
        for z in 0..d.nz {
            for y in 0..d.ny {
                let out = (y + d.ny * z) * d.nx;
                self.visit_row(0, d.nx, y, z, |x, kind, r, v, phi| {
                    let o = out + x;
                    flags[o] = kind;
                    if let Some(fl) = fill.as_deref_mut() {
                        fl[o] = phi;
                    }
                    rho[o] = r;
                    ux[o] = v[0];
                    uy[o] = v[1];
                    uz[o] = v[2];
                });
            }
        }
    }

    /// Call `f(x, kind, ρ, u, fill)` for the cells `x0..x1` of row `(y, z)`
    /// (0-based interior coordinates), reading the 19 planes as unit-stride
    /// slices. Non-liquid cells get ρ = 0, u = 0; the fill fraction is 1 for
    /// fluid, m/ρ for interface and 0 otherwise. The velocity includes half
    /// the cell's force, like [`moments`](Self::moments).
    #[inline]
    pub fn visit_row(
        &self,
        x0: usize,
        x1: usize,
        y: usize,
        z: usize,
        mut f: impl FnMut(usize, u8, f32, [f32; 3], f32),
    ) {
        let d = self.lattice.dims;
        debug_assert!(x0 <= x1 && x1 <= d.nx && y < d.ny && z < d.nz);
        let odd = self.time % 2 == 1;
        let first = d.interior(x0, y, z);
        let len = x1 - x0;
        let planes: [&[f32]; Q] = core::array::from_fn(|i| {
            let from = if odd {
                self.lattice.pre_slot(true, first, i) - OPP[i] * self.lattice.stride()
            } else {
                first
            };
            let plane = if odd { OPP[i] } else { i };
            &self.lattice.plane(plane)[from..from + len]
        });
        for k in 0..len {
            let idx = first + k;
            let kind = self.lattice.kind(idx);
            if !cell::is_liquid(kind) {
                f(x0 + k, kind, 0.0, [0.0; 3], 0.0);
                continue;
            }
            let phi = match &self.free_surface {
                Some(fs) => fs.fill(&self.lattice, idx),
                None => 1.0,
            };
            let g: [f32; Q] = core::array::from_fn(|i| planes[i][k]);
            let (r, j) = density_momentum(&g);
            let fo = self.cell_force(idx);
            let u = [0, 1, 2].map(|a| (j[a] + 0.5 * fo[a]) / r);
            f(x0 + k, kind, r, u, phi);
        }
    }

    /// Total liquid mass, summed in f64: Σρ over fluid cells, plus Σm over
    /// interface cells with a free surface.
    pub fn total_mass(&self) -> f64 {
        if let Some(fs) = &self.free_surface {
            return fs.total_mass(&self.lattice, self.time % 2 == 1);
        }
        let mut m = 0.0f64;
        for (_, f) in self.run_populations() {
            m += f[0].len() as f64;
            for plane in f {
                m += plane.iter().map(|&g| g as f64).sum::<f64>();
            }
        }
        m
    }

    /// Largest |u|² over the run starting at cell `start` with populations `f`,
    /// with the force each of its cells feels.
    fn run_speed2(&self, start: usize, f: [&[f32]; Q]) -> f32 {
        let len = f[0].len();
        match &self.force_field {
            Some([x, y, z]) => {
                let (x, y, z) = (
                    &x.as_slice()[start..start + len],
                    &y.as_slice()[start..],
                    &z.as_slice()[start..],
                );
                run_max_speed2(f, |k| [x[k], y[k], z[k]])
            }
            None => run_max_speed2(f, |_| self.config.body_force),
        }
    }

    /// Largest speed |u| over fluid cells (u as in [`moments`](Self::moments)).
    /// Non-finite cells are not seen here; [`first_non_finite`](Self::first_non_finite) finds them.
    pub fn max_speed(&self) -> f32 {
        let mut m2 = 0.0f32;
        for (start, f) in self.run_populations() {
            m2 = m2.max(self.run_speed2(start, f));
        }
        m2.sqrt()
    }

    /// The stability scan in one parallel pass over the fluid runs: the
    /// largest lattice speed, and the first fluid cell (0-based interior
    /// coordinates, in run order) holding a non-finite population. A
    /// non-finite population makes the cell's density non-finite, so the
    /// speed pass finds it; the cell is located only then.
    pub fn scan(&self, par: &Par) -> (f32, Option<[usize; 3]>) {
        let runs = self.sweep.runs();
        let odd = self.time % 2 == 1;
        let chunk = runs.len().div_ceil(8 * par.thread_count()).max(64);
        let mut parts = [(0.0f32, u32::MAX); 64];
        let n = runs.len().div_ceil(chunk);
        let parts = &mut parts[..n.min(64)];
        let per = runs.len().div_ceil(parts.len().max(1)).max(1);
        let per_part = (self.sweep.cells() / parts.len().max(1)) as u64 * SCAN_NS;
        par.for_each_chunk_mut_costed(parts, 1, per_part, |k, out| {
            let (mut m2, mut bad) = (0.0f32, u32::MAX);
            for (j, r) in runs.iter().enumerate().skip(k * per).take(per) {
                let (start, len) = (r.start as usize, r.len as usize);
                let f: [&[f32]; Q] = core::array::from_fn(|i| {
                    if odd {
                        let from = self.lattice.neighbour(start, OPP[i]);
                        &self.lattice.plane(OPP[i])[from..from + len]
                    } else {
                        &self.lattice.plane(i)[start..start + len]
                    }
                });
                let v = self.run_speed2(start, f);
                if !v.is_finite() && bad == u32::MAX {
                    bad = j as u32;
                }
                m2 = m2.max(v);
            }
            out[0] = (m2, bad);
        });
        let m2 = parts
            .iter()
            .fold(0.0f32, |m, p| if p.0.is_finite() { m.max(p.0) } else { m });
        let bad = parts.iter().map(|p| p.1).min().filter(|&b| b != u32::MAX);
        let cell = bad.map(|j| {
            let r = &runs[j as usize];
            let (start, len) = (r.start as usize, r.len as usize);
            let d = self.lattice.dims;
            // the first slot of the run that is not finite (any plane, AA slot of this parity)
            let k = (0..len)
                .find(|&k| (0..Q).any(|i| !self.population(start + k, i).is_finite()))
                .unwrap_or(0);
            let p = d.coords(start + k);
            [p[0] - 1, p[1] - 1, p[2] - 1]
        });
        (m2.sqrt(), cell)
    }

    /// First fluid cell (0-based interior coordinates) whose slots hold a
    /// non-finite value, or `None` when the whole fluid state is finite.
    pub fn first_non_finite(&self) -> Option<[usize; 3]> {
        let d = self.lattice.dims;
        let bad = |v: &f32| v.to_bits() & 0x7f80_0000 == 0x7f80_0000;
        for r in self.sweep.runs() {
            let (start, len) = (r.start as usize, r.len as usize);
            for i in 0..Q {
                let slots = &self.lattice.plane(i)[start..start + len];
                // branch-free scan (vectorises); locate only when something is found
                if slots.iter().fold(false, |acc, v| acc | bad(v)) {
                    let k = slots.iter().position(bad).expect("found above");
                    let p = d.coords(start + k);
                    return Some([p[0] - 1, p[1] - 1, p[2] - 1]);
                }
            }
        }
        None
    }
}

/// Largest |u|² over one run given its populations and the force per cell.
#[inline]
fn run_max_speed2(f: [&[f32]; Q], force: impl Fn(usize) -> [f32; 3]) -> f32 {
    let len = f[0].len();
    // equal, known lengths let the cell loop run without bounds checks and vectorise
    let f: [&[f32]; Q] = f.map(|p| &p[..len]);
    let mut m2 = 0.0f32;
    let mut bad = false;
    for k in 0..len {
        let g: [f32; Q] = core::array::from_fn(|i| f[i][k]);
        let (rho, [jx, jy, jz]) = density_momentum(&g);
        let fo = force(k);
        let (ux, uy, uz) = (
            (jx + 0.5 * fo[0]) / rho,
            (jy + 0.5 * fo[1]) / rho,
            (jz + 0.5 * fo[2]) / rho,
        );
        let u2 = ux * ux + uy * uy + uz * uz;
        // `max` drops NaN: count non-finite cells apart, branch-free
        bad |= !u2.is_finite();
        m2 = m2.max(u2);
    }
    if bad {
        f32::NAN
    } else {
        m2
    }
}
