//! Row reads for samplers: the moments of one 8-cell row ([`LbmSolver::row_moments8`], the
//! control raster's sampler) and the prefetch of the lines such a read touches
//! ([`LbmSolver::prefetch_row8`]); and the same rows from the moments a sweep wrote while it
//! collided ([`LbmSolver::stream_collide_with_moments`], [`LbmSolver::swept_runs`],
//! [`LbmSolver::liquid_fill`]), which reads the flags and fill of the liquid cells and
//! nothing else of the lattice.
//!
//! A sampler that visits scattered rows (the liquid rows of the blocks a control kernel
//! reaches) reads 19 population slots plus the force, flag and fill lines per row, each an
//! isolated 32-byte piece of a far plane: without prefetching it waits on memory for most of
//! its time, as the free-surface survey did ([`super::survey`]).

use super::d3q19::{C, OPP, Q};
use super::lattice::cell;
use super::solver::LbmSolver;
use super::stream::{sweep_with_moments, ForcePlanes};
use crate::par::Par;

/// Density and velocity of every swept cell as the collision of one step saw them
/// (`[ρ, u_x, u_y, u_z]` planes in the sweep's run order), written by
/// [`LbmSolver::stream_collide_with_moments`]. The planes grow to the liquid cell count
/// and are reused.
#[derive(Default)]
pub struct SweptMoments {
    planes: [Vec<f32>; 4],
    /// The step whose sweep wrote them.
    time: Option<u64>,
}

impl SweptMoments {
    /// Bytes held.
    pub fn bytes(&self) -> usize {
        self.planes.iter().map(|p| p.capacity() * 4).sum()
    }

    /// The step whose sweep wrote the planes, if any.
    pub fn time(&self) -> Option<u64> {
        self.time
    }
}

/// The swept cells `x0..x1` of one row (one run of liquid cells, interior x) with the
/// density and velocity the sweep wrote for them ([`LbmSolver::swept_runs`]).
pub struct SweptRun<'a> {
    pub x0: usize,
    pub x1: usize,
    pub rho: &'a [f32],
    pub u: [&'a [f32]; 3],
}

impl LbmSolver {
    /// Velocity, fill fraction and density of the 8 cells `x0..x0 + 8` of
    /// row `(y, z)` as `[u_x, u_y, u_z, fill, ρ]` lanes, with the values of
    /// [`visit_row`](Self::visit_row) for liquid cells and `u = 0`,
    /// `fill = 0`, `ρ = 1` for the others. Lane loops over the 19 plane
    /// slices, written for the vectoriser (the control raster's sampler).
    ///
    /// # Panics
    /// When the row does not hold 8 interior cells from `x0`.
    pub fn row_moments8(&self, x0: usize, y: usize, z: usize, out: &mut [[f32; 8]; 5]) {
        let d = self.lattice.dims;
        assert!(x0 + 8 <= d.nx && y < d.ny && z < d.nz, "row of 8 interior cells");
        let odd = self.time % 2 == 1;
        let first = d.interior(x0, y, z);
        let planes: [&[f32; 8]; Q] = core::array::from_fn(|i| {
            let from = if odd {
                self.lattice.pre_slot(true, first, i) - OPP[i] * self.lattice.stride()
            } else {
                first
            };
            let plane = if odd { OPP[i] } else { i };
            self.lattice.plane(plane)[from..from + 8].try_into().expect("8 cells")
        });
        let mut rho = [1.0f32; 8];
        let mut j = [[0.0f32; 8]; 3];
        for (i, p) in planes.iter().enumerate() {
            let c = C[i].map(|v| v as f32);
            for l in 0..8 {
                rho[l] += p[l];
                j[0][l] += c[0] * p[l];
                j[1][l] += c[1] * p[l];
                j[2][l] += c[2] * p[l];
            }
        }
        let force: [[f32; 8]; 3] = match &self.force_field {
            Some(ff) => core::array::from_fn(|a| ff[a].as_slice()[first..first + 8].try_into().expect("8 cells")),
            None => self.config().body_force.map(|g| [g; 8]),
        };
        let flags = &self.lattice.flags[first..first + 8];
        for l in 0..8 {
            let kind = cell::kind(flags[l]);
            let fill = match (kind, &self.free_surface) {
                (cell::FLUID, _) => 1.0,
                (cell::INTERFACE, Some(fs)) => fs.fill(&self.lattice, first + l),
                (cell::INTERFACE, None) => 1.0,
                _ => 0.0,
            };
            let liquid = fill > 0.0 || cell::is_liquid(kind);
            for a in 0..3 {
                out[a][l] = if liquid {
                    (j[a][l] + 0.5 * force[a][l]) / rho[l]
                } else {
                    0.0
                };
            }
            out[3][l] = if liquid { fill } else { 0.0 };
            out[4][l] = if liquid && fill > 0.0 { rho[l] } else { 1.0 };
        }
    }

    /// [`stream_collide`](Self::stream_collide) that also writes the density and velocity
    /// each liquid cell collided with into `m`: the values [`row_moments8`](Self::row_moments8)
    /// reads from the populations just before the sweep (to f32 rounding: the sums run in
    /// another order), for [`swept_runs`](Self::swept_runs) after it.
    ///
    /// # Panics
    /// Without a force field (the only lattices with control).
    pub fn stream_collide_with_moments(&mut self, par: &Par, m: &mut SweptMoments) {
        let odd = self.time % 2 == 1;
        let ff = self
            .force_field
            .as_ref()
            .expect("moments are written with a force field only");
        let force = ForcePlanes::Field([ff[0].as_slice(), ff[1].as_slice(), ff[2].as_slice()]);
        let n = self.sweep.cells();
        for p in &mut m.planes {
            if p.len() < n {
                p.resize(n, 0.0);
            }
        }
        let [a, b, c, d] = &mut m.planes;
        let planes = [a.as_mut_slice(), b.as_mut_slice(), c.as_mut_slice(), d.as_mut_slice()];
        sweep_with_moments(&mut self.lattice, &self.sweep, odd, force, &self.params, planes, par);
        m.time = Some(self.time);
    }

    /// The liquid runs of row `(y, z)` in x order with the moments `m` the sweep of this
    /// step wrote for their cells: every liquid cell of the row lies in exactly one run
    /// (the sweep's runs are the liquid cells).
    ///
    /// # Panics
    /// When `m` was not written by this step's sweep, or the row is out of range.
    pub fn swept_runs<'a>(
        &'a self,
        m: &'a SweptMoments,
        y: usize,
        z: usize,
    ) -> impl Iterator<Item = SweptRun<'a>> + 'a {
        let d = self.lattice.dims;
        assert!(y < d.ny && z < d.nz, "interior row");
        assert_eq!(m.time, Some(self.time), "moments written by this step's sweep");
        let row0 = d.interior(0, y, z);
        self.sweep.row_with_offsets(y + d.ny * z).map(move |(run, at)| {
            let (x0, n) = (run.start as usize - row0, run.len as usize);
            SweptRun {
                x0,
                x1: x0 + n,
                rho: &m.planes[0][at..at + n],
                u: [1, 2, 3].map(|p| &m.planes[p][at..at + n]),
            }
        })
    }

    /// Fill fractions of the cells `x0..x1` (at most 32) of row `(y, z)` into `out` (1 for
    /// fluid cells, `m/ρ` for interface cells, 0 for the others; the values of
    /// [`row_moments8`](Self::row_moments8)); returns bit `k` set for each liquid cell
    /// `x0 + k`, by the flags (a swept run may still hold a cell the surface has emptied).
    pub fn liquid_fill(&self, x0: usize, x1: usize, y: usize, z: usize, out: &mut [f32]) -> u32 {
        let first = self.lattice.dims.interior(x0, y, z);
        let mut liquid = 0u32;
        for (k, o) in out[..x1 - x0].iter_mut().enumerate() {
            let kind = cell::kind(self.lattice.flags[first + k]);
            *o = match (kind, &self.free_surface) {
                (cell::INTERFACE, Some(fs)) => fs.fill(&self.lattice, first + k),
                _ if cell::is_liquid(kind) => 1.0,
                _ => 0.0,
            };
            liquid |= u32::from(cell::is_liquid(kind)) << k;
        }
        liquid
    }

    /// Ask the memory system for the lines [`row_moments8`](Self::row_moments8) of the same
    /// row will read (a hint: no effect on results; out-of-range rows are not fetched).
    #[inline]
    pub fn prefetch_row8(&self, x0: usize, y: usize, z: usize) {
        let d = self.lattice.dims;
        if x0 + 8 > d.nx || y >= d.ny || z >= d.nz {
            return;
        }
        #[cfg(target_arch = "x86_64")]
        {
            use core::arch::x86_64::{_mm_prefetch, _MM_HINT_T0};
            let odd = self.time % 2 == 1;
            let first = d.interior(x0, y, z);
            let fetch = |p: *const f32| {
                // SAFETY: prefetching is a hint that never faults, whatever the address.
                unsafe {
                    _mm_prefetch(p.cast::<i8>(), _MM_HINT_T0);
                    _mm_prefetch(p.wrapping_add(7).cast::<i8>(), _MM_HINT_T0);
                }
            };
            let df = self.lattice.raw().as_ptr();
            for i in 0..Q {
                fetch(df.wrapping_add(self.lattice.pre_slot(odd, first, i)));
            }
            if let Some(ff) = &self.force_field {
                for plane in ff {
                    fetch(plane.as_slice().as_ptr().wrapping_add(first));
                }
            }
            // SAFETY: as above.
            unsafe {
                _mm_prefetch(
                    self.lattice.flags.as_ptr().wrapping_add(first).cast::<i8>(),
                    _MM_HINT_T0,
                )
            };
            if let Some(fs) = &self.free_surface {
                fetch(fs.phi.as_slice().as_ptr().wrapping_add(first));
            }
        }
    }
}
