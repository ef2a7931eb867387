//! Boundary conditions as small passes over precomputed lists.
//!
//! With the AA pattern (see [`super::stream`]) every non-fluid cell owns a
//! fixed set of slots that the fluid sweep reads from or writes to as if the
//! cell were fluid. A boundary condition only has to fill those slots before
//! the sweep reads them, or move what the sweep wrote into them, so the fluid
//! kernel itself never branches on a neighbour's type:
//!
//! * **no-slip walls** (half-way bounce-back) and **moving walls**
//!   (bounce-back with the momentum correction `−6 w_i ρ₀ c_i·u_w`, ρ₀ = 1):
//!   one [`Link`] per fluid cell `x` and direction `i` with a wall at
//!   `n = x + c_i`. After an even sweep: `A[i][n] ← A[ī][x] + δ`; after an odd
//!   sweep: `A[ī][x] ← A[i][n] + δ`.
//! * **periodic** faces: halo cells are ghosts of their periodic image `g`;
//!   after an even sweep the slots the odd sweep will pull are copied in
//!   (`A[j][h] ← A[j][g]`), after an odd sweep what was pushed into the
//!   ghost is copied out (`A[j][g] ← A[j][h]`), for the slots `j` whose
//!   writer or reader `h − c_j` is an interior fluid cell.
//! * **velocity inlet** and **pressure outlet**: equilibrium cells. They emit
//!   `f_eq(ρ_b, u_b)` into the slots their fluid neighbours pull; an inlet
//!   uses ρ_b = 1 and its prescribed velocity, an outlet ρ_b = 1 and the
//!   velocity of the nearest interior cell (zero-gradient outflow).
//!
//! All lists are built once from the flag plane ([`Boundaries::build`]); a
//! domain with no walls, inlets or outlets has empty lists and its passes cost
//! nothing.

use super::d3q19::{C, OPP, Q, W};
use super::lattice::{cell, Lattice};

/// What lies beyond one face of the domain.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Face {
    /// Wraps around to the opposite face (both faces of the axis must say so).
    Periodic,
    /// No-slip wall.
    Wall,
    /// Wall moving tangentially with this velocity (lattice units), e.g. a lid.
    MovingWall([f32; 3]),
    /// Velocity inlet with this velocity (lattice units).
    Inflow([f32; 3]),
    /// Pressure outlet at ρ = 1.
    Outflow,
}

/// A bounce-back link from fluid cell `x` towards a wall in direction `i`.
#[derive(Clone, Copy, Debug)]
struct Link {
    x: u32,
    i: u8,
    /// Moving-wall momentum correction `−6 w_i c_i·u_w` (0 for a still wall).
    delta: f32,
}

/// Copy between a periodic ghost and its image, for the slots in `mask`.
#[derive(Clone, Copy, Debug)]
struct Ghost {
    halo: u32,
    image: u32,
    mask: u32,
}

/// An equilibrium cell (inlet or outlet).
#[derive(Clone, Copy, Debug)]
struct EqCell {
    cell: u32,
    /// For an outlet: the interior cell whose velocity is extrapolated.
    inward: Option<u32>,
    /// Prescribed velocity (inlet) or last extrapolated velocity (outlet).
    u: [f32; 3],
}

/// The boundary lists of one lattice.
#[derive(Default)]
pub struct Boundaries {
    links: Vec<Link>,
    ghosts: Vec<Ghost>,
    eq_cells: Vec<EqCell>,
}

/// Shifted equilibrium `f_eq_i(ρ, u) − w_i`.
#[inline(always)]
pub fn shifted_equilibrium(i: usize, rho: f32, u: [f32; 3]) -> f32 {
    let cu = C[i][0] as f32 * u[0] + C[i][1] as f32 * u[1] + C[i][2] as f32 * u[2];
    let usq = u[0] * u[0] + u[1] * u[1] + u[2] * u[2];
    W[i] * (rho - 1.0) + W[i] * rho * (3.0 * cu + 4.5 * cu * cu - 1.5 * usq)
}

impl Boundaries {
    /// Build the lists from the flag plane. `velocities[id]` is the velocity
    /// of moving-wall and inflow cells with boundary id `id`.
    pub fn build(lattice: &Lattice, velocities: &[[f32; 3]]) -> Self {
        let dims = lattice.dims;
        let off = dims.offsets();
        let [sx, sy, sz] = dims.padded();
        let mut b = Boundaries::default();
        for z in 0..sz {
            for y in 0..sy {
                for x in 0..sx {
                    let idx = dims.index(x, y, z);
                    let flag = lattice.flags[idx];
                    let interior = dims.is_interior([x, y, z]);
                    match cell::kind(flag) {
                        cell::FLUID if interior => {
                            for i in 1..Q {
                                let n = (idx as isize + off[i]) as usize;
                                let nf = lattice.flags[n];
                                let delta = match cell::kind(nf) {
                                    cell::SOLID => 0.0,
                                    cell::MOVING_WALL => {
                                        let uw = velocities[cell::id(nf)];
                                        let cu = C[i][0] as f32 * uw[0]
                                            + C[i][1] as f32 * uw[1]
                                            + C[i][2] as f32 * uw[2];
                                        -6.0 * W[i] * cu
                                    }
                                    _ => continue,
                                };
                                b.links.push(Link {
                                    x: idx as u32,
                                    i: i as u8,
                                    delta,
                                });
                            }
                        }
                        cell::GHOST => {
                            let wrap = |c: usize, n: usize| {
                                if c == 0 {
                                    n
                                } else if c == n + 1 {
                                    1
                                } else {
                                    c
                                }
                            };
                            let image =
                                dims.index(wrap(x, dims.nx), wrap(y, dims.ny), wrap(z, dims.nz));
                            let mut mask = 0u32;
                            for j in 0..Q {
                                let p = [
                                    x as isize - C[j][0] as isize,
                                    y as isize - C[j][1] as isize,
                                    z as isize - C[j][2] as isize,
                                ];
                                if p.iter().any(|&c| c < 0) {
                                    continue;
                                }
                                let p = [p[0] as usize, p[1] as usize, p[2] as usize];
                                if dims.is_interior(p)
                                    && lattice.kind(dims.index(p[0], p[1], p[2])) == cell::FLUID
                                {
                                    mask |= 1 << j;
                                }
                            }
                            if mask != 0 {
                                b.ghosts.push(Ghost {
                                    halo: idx as u32,
                                    image: image as u32,
                                    mask,
                                });
                            }
                        }
                        cell::INFLOW => b.eq_cells.push(EqCell {
                            cell: idx as u32,
                            inward: None,
                            u: velocities[cell::id(flag)],
                        }),
                        cell::OUTFLOW => {
                            let cl = |c: usize, n: usize| c.clamp(1, n);
                            let n = dims.index(cl(x, dims.nx), cl(y, dims.ny), cl(z, dims.nz));
                            let inward =
                                (n != idx && lattice.kind(n) == cell::FLUID).then_some(n as u32);
                            b.eq_cells.push(EqCell {
                                cell: idx as u32,
                                inward,
                                u: [0.0; 3],
                            })
                        }
                        _ => {}
                    }
                }
            }
        }
        b
    }

    /// Number of bounce-back links.
    pub fn link_count(&self) -> usize {
        self.links.len()
    }

    /// Bytes held by the lists.
    pub fn bytes(&self) -> usize {
        self.links.capacity() * std::mem::size_of::<Link>()
            + self.ghosts.capacity() * std::mem::size_of::<Ghost>()
            + self.eq_cells.capacity() * std::mem::size_of::<EqCell>()
    }

    /// Complete the lattice after an even sweep so the odd sweep can pull.
    pub fn after_even(&mut self, lattice: &mut Lattice) {
        let st = lattice.stride();
        let off = lattice.dims.offsets();
        let df = lattice.raw_mut();
        // 1. outlet velocities from the post-collision state of the inward cell: f*_i(n) = A[ī][n]
        for e in self.eq_cells.iter_mut() {
            if let Some(n) = e.inward {
                e.u = moments_of(|i| df[OPP[i] * st + n as usize]);
            }
        }
        // 2. equilibrium cells emit into their own slots: A[ī][e] = f_eq_i
        for e in &self.eq_cells {
            for i in 0..Q {
                df[OPP[i] * st + e.cell as usize] = shifted_equilibrium(i, 1.0, e.u);
            }
        }
        // 3. bounce-back: A[i][x + c_i] = A[ī][x] + δ
        for l in &self.links {
            let (x, i) = (l.x as usize, l.i as usize);
            let n = (x as isize + off[i]) as usize;
            df[i * st + n] = df[OPP[i] * st + x] + l.delta;
        }
        // 4. periodic ghosts pull their image's slots
        for g in &self.ghosts {
            let mut m = g.mask;
            while m != 0 {
                let j = m.trailing_zeros() as usize;
                m &= m - 1;
                df[j * st + g.halo as usize] = df[j * st + g.image as usize];
            }
        }
    }

    /// Complete the lattice after an odd sweep so the even sweep reads locally.
    pub fn after_odd(&mut self, lattice: &mut Lattice) {
        let st = lattice.stride();
        let off = lattice.dims.offsets();
        let (df, flags) = lattice.split_mut();
        // 1. outlet velocities: after the odd sweep f*_i(n) = A[i][n + c_i]
        for e in self.eq_cells.iter_mut() {
            if let Some(n) = e.inward {
                e.u = moments_of(|i| df[i * st + (n as isize + off[i]) as usize]);
            }
        }
        // 2. equilibrium cells push into their fluid neighbours: A[i][e + c_i] = f_eq_i
        for e in &self.eq_cells {
            for i in 0..Q {
                let n = (e.cell as isize + off[i]) as usize;
                if n < flags.len() && cell::kind(flags[n]) == cell::FLUID {
                    df[i * st + n] = shifted_equilibrium(i, 1.0, e.u);
                }
            }
        }
        // 3. bounce-back: A[ī][x] = A[i][x + c_i] + δ
        for l in &self.links {
            let (x, i) = (l.x as usize, l.i as usize);
            let n = (x as isize + off[i]) as usize;
            df[OPP[i] * st + x] = df[i * st + n] + l.delta;
        }
        // 4. what was pushed into a ghost goes to its image
        for g in &self.ghosts {
            let mut m = g.mask;
            while m != 0 {
                let j = m.trailing_zeros() as usize;
                m &= m - 1;
                df[j * st + g.image as usize] = df[j * st + g.halo as usize];
            }
        }
    }
}

/// Velocity `j/ρ` from shifted populations given by `g(i)`.
#[inline]
fn moments_of(g: impl Fn(usize) -> f32) -> [f32; 3] {
    let mut rho = 1.0f32;
    let mut j = [0.0f32; 3];
    for i in 0..Q {
        let v = g(i);
        rho += v;
        for a in 0..3 {
            j[a] += C[i][a] as f32 * v;
        }
    }
    j.map(|x| x / rho)
}
