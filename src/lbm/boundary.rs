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
//!   sweep: `A[ī][x] ← A[i][n] + δ`. Links across a non-periodic x face are
//!   kept by the sweep itself (`stream::x_walls`), where they are cache hits.
//! * **periodic** faces: halo cells are ghosts of their periodic image `g`;
//!   after an even sweep the slots the odd sweep will pull are copied in
//!   (`A[j][h] ← A[j][g]`), after an odd sweep what was pushed into the
//!   ghost is copied out (`A[j][g] ← A[j][h]`), for the slots `j` whose
//!   writer or reader `h − c_j` is an interior fluid cell.
//! * **velocity inlet** and **pressure outlet**: equilibrium cells. They emit
//!   `f_eq(ρ_b, u_b)` into the slots their fluid neighbours pull; an inlet
//!   uses its prescribed velocity and the density of the nearest interior
//!   cell, an outlet ρ_b = 1 and the velocity of the nearest interior cell
//!   (zero-gradient outflow).
//!
//! All lists are built once from the flag plane ([`Boundaries::build`]); a
//! domain with no walls, inlets or outlets has empty lists and its passes cost
//! nothing. Links exist for gas cells too (so they stay valid as a free
//! surface moves) but only those of liquid cells are applied: each row's links
//! (in x order) are merged with the sweep's runs of that row, so no flag is
//! read per link and rows without liquid are passed over whole. Ghost copies are merged into spans of consecutive cells, and long
//! lists are split over the caller's threads.

use super::d3q19::{density_momentum, C, OPP, Q, W};
use super::lattice::{cell, Lattice};
use super::stream::{x_face_link, Sweep};
use crate::par::Par;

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
    /// The wall cell `x + c_i` (wrapped along a periodic x axis).
    n: u32,
    i: u8,
    /// Moving-wall momentum correction `−6 w_i c_i·u_w` (0 for a still wall).
    delta: f32,
}

/// Copy between `len` consecutive periodic ghosts and their (consecutive)
/// images, for the slots in `mask`.
#[derive(Clone, Copy, Debug)]
struct Ghost {
    halo: u32,
    image: u32,
    len: u32,
    mask: u32,
}

/// Value `k` of the (low, high) u32 pairs of [`Boundaries::open_count_words`].
fn count_value(words: &[u32], k: usize) -> f64 {
    f64::from_bits(words[2 * k] as u64 | (words[2 * k + 1] as u64) << 32)
}

/// An equilibrium cell (inlet or outlet).
#[derive(Clone, Copy, Debug)]
struct EqCell {
    cell: u32,
    /// The nearest interior fluid cell, whose density (inlet) or velocity
    /// (outlet) is extrapolated.
    inward: Option<u32>,
    /// Prescribed velocity of an inlet; `None` for an outlet.
    inflow: Option<[f32; 3]>,
    /// Density and velocity emitted at the last pass.
    rho: f32,
    u: [f32; 3],
    /// Mass this cell has given to its liquid neighbours and taken from them
    /// since the lattice was built (see [`Boundaries::open_flux`]).
    given: f64,
    taken: f64,
}

impl EqCell {
    /// Count one step's exchange with the liquid neighbours `x = e − c_j`:
    /// each sent it `f*_j(x)` in the sweep just done, read by `sent(j, x)`,
    /// and will pull `f_eq_j̄` of the state this cell now emits (call it after
    /// [`extrapolate`](Self::extrapolate); shifted values: the `w_j` cancel).
    /// The liquid's mass ([`super::LbmSolver::total_mass`]) sums the
    /// populations its cells will pull next, so it holds an emission from
    /// the moment it is written (the first one in the initial mass), and what
    /// a cell sent from the moment it left. The free surface's mass exchange
    /// weighs these links 1 for an interface cell (inflow and outflow cells
    /// are fluid-like there), so the liquid mass changes by `given − taken`.
    #[inline]
    fn count(&mut self, off: &[isize; Q], flags: &[u8], sent: impl Fn(usize, usize) -> f32) {
        let (mut given, mut taken) = (0.0f32, 0.0f32);
        for j in 1..Q {
            let x = self.cell as isize - off[j];
            if (0..flags.len() as isize).contains(&x) && cell::is_liquid(cell::kind(flags[x as usize])) {
                given += shifted_equilibrium(OPP[j], self.rho, self.u);
                taken += sent(j, x as usize);
            }
        }
        self.given += given as f64;
        self.taken += taken as f64;
    }

    /// Update the emitted state from the inward cell's `(ρ, u)`: an inlet
    /// keeps its velocity and takes the inner density (so the mass flux is
    /// ρ u_in whatever the pressure drop downstream); an outlet keeps ρ = 1
    /// and takes the inner velocity (zero-gradient outflow).
    #[inline]
    fn extrapolate(&mut self, inner: (f32, [f32; 3])) {
        match self.inflow {
            Some(u) => {
                self.rho = inner.0;
                self.u = u;
            }
            None => {
                self.rho = 1.0;
                self.u = inner.1;
            }
        }
    }
}

/// The boundary lists of one lattice.
#[derive(Default)]
pub struct Boundaries {
    /// Bounce-back links in cell order (so in row order, x ascending within a row).
    links: Vec<Link>,
    /// `row_links[r]..row_links[r + 1]` are the links of interior row
    /// `r = (y−1) + ny·(z−1)`.
    row_links: Vec<u32>,
    /// `link_groups[g]..link_groups[g + 1]` are the rows of parallel work item
    /// `g` (about [`CHUNK`] links each).
    link_groups: Vec<u32>,
    ghosts: Vec<Ghost>,
    eq_cells: Vec<EqCell>,
}

/// Bounce-back correction of a link in direction `i` towards a cell with flag
/// `flag`: `Some(0)` for a still wall, `Some(−6 w_i c_i·u_w)` for a moving
/// wall, `None` when the cell is no wall.
#[inline]
pub fn wall_delta(i: usize, flag: u8, velocities: &[[f32; 3]]) -> Option<f32> {
    match cell::kind(flag) {
        cell::SOLID => Some(0.0),
        cell::MOVING_WALL => {
            let uw = velocities[cell::id(flag)];
            Some(-6.0 * W[i] * (C[i][0] as f32 * uw[0] + C[i][1] as f32 * uw[1] + C[i][2] as f32 * uw[2]))
        }
        _ => None,
    }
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
        let [sx, sy, sz] = dims.padded();
        let mut b = Boundaries::default();
        for z in 0..sz {
            for y in 0..sy {
                if dims.is_interior([1, y, z]) {
                    b.row_links.push(b.links.len() as u32);
                }
                for x in 0..sx {
                    let idx = dims.index(x, y, z);
                    let flag = lattice.flags[idx];
                    let interior = dims.is_interior([x, y, z]);
                    match cell::kind(flag) {
                        k if interior && cell::is_open(k) => {
                            for i in 1..Q {
                                let n = lattice.neighbour(idx, i);
                                let Some(delta) = wall_delta(i, lattice.flags[n], velocities) else {
                                    continue;
                                };
                                if x_face_link(lattice, x, i) {
                                    continue; // kept by the sweep, see stream::x_walls
                                }
                                b.links.push(Link {
                                    x: idx as u32,
                                    n: n as u32,
                                    i: i as u8,
                                    delta,
                                });
                            }
                        }
                        // Along a periodic x axis the x halo of interior rows is kept by the sweep itself.
                        cell::GHOST
                            if lattice.periodic_x
                                && (x == 0 || x == sx - 1)
                                && (1..=dims.ny).contains(&y)
                                && (1..=dims.nz).contains(&z) => {}
                        cell::GHOST => {
                            let image = dims.periodic_image([x, y, z]);
                            let mut mask = 0u32;
                            for j in 0..Q {
                                // the cell r with neighbour(r, j) == this ghost reads and writes its slot j
                                let p = [
                                    x as isize - C[j][0] as isize,
                                    y as isize - C[j][1] as isize,
                                    z as isize - C[j][2] as isize,
                                ];
                                if p.iter().any(|&c| c < 0) {
                                    continue;
                                }
                                let p = [p[0] as usize, p[1] as usize, p[2] as usize];
                                if dims.is_interior(p) && cell::is_open(lattice.kind(dims.index(p[0], p[1], p[2]))) {
                                    mask |= 1 << j;
                                }
                            }
                            if mask != 0 {
                                let (halo, image) = (idx as u32, image as u32);
                                match b.ghosts.last_mut() {
                                    Some(g) if g.mask == mask && g.halo + g.len == halo && g.image + g.len == image => {
                                        g.len += 1
                                    }
                                    _ => b.ghosts.push(Ghost {
                                        halo,
                                        image,
                                        len: 1,
                                        mask,
                                    }),
                                }
                            }
                        }
                        cell::INFLOW | cell::OUTFLOW => {
                            let cl = |c: usize, n: usize| c.clamp(1, n);
                            let n = dims.index(cl(x, dims.nx), cl(y, dims.ny), cl(z, dims.nz));
                            let inward = (n != idx && cell::is_liquid(lattice.kind(n))).then_some(n as u32);
                            let inflow = (cell::kind(flag) == cell::INFLOW).then(|| velocities[cell::id(flag)]);
                            b.eq_cells.push(EqCell {
                                cell: idx as u32,
                                inward,
                                inflow,
                                rho: 1.0,
                                u: inflow.unwrap_or_default(),
                                given: 0.0,
                                taken: 0.0,
                            })
                        }
                        _ => {}
                    }
                }
            }
        }
        b.row_links.push(b.links.len() as u32);
        b.link_groups.push(0);
        for r in 0..b.row_links.len() - 1 {
            let start = b.row_links[*b.link_groups.last().unwrap() as usize];
            if (b.row_links[r + 1] - start) as usize >= CHUNK {
                b.link_groups.push(r as u32 + 1);
            }
        }
        let rows = (b.row_links.len() - 1) as u32;
        if *b.link_groups.last().unwrap() != rows {
            b.link_groups.push(rows);
        }
        b
    }

    /// Apply `f` to the links of the liquid cells, the cells in `sweep`'s
    /// runs; the links of gas cells are skipped (a gas cell that turns into
    /// interface starts from equilibrium in all directions). Rows without
    /// liquid are passed over whole, and within a row the links (in x order)
    /// are merged with the runs (in x order): no flag is read.
    fn liquid_links(&self, sweep: &Sweep, par: &Par, f: impl Fn(&Link) + Sync + Send) {
        let group = |g: usize| {
            for row in self.link_groups[g] as usize..self.link_groups[g + 1] as usize {
                let runs = sweep.row(row);
                let links = &self.links[self.row_links[row] as usize..self.row_links[row + 1] as usize];
                if runs.is_empty() || links.is_empty() {
                    continue;
                }
                let mut k = 0;
                for r in runs {
                    let end = r.start + r.len;
                    while k < links.len() && links[k].x < r.start {
                        k += 1;
                    }
                    while k < links.len() && links[k].x < end {
                        f(&links[k]);
                        k += 1;
                    }
                }
            }
        };
        let n = self.link_groups.len() - 1;
        if n <= 1 {
            (0..n).for_each(group);
        } else {
            par.for_each_costed(n, (sweep.cells() / n) as u64 * LINKS_NS_PER_CELL, group);
        }
    }

    /// Number of bounce-back links.
    /// Mass the inflow and outflow cells have given to the liquid and taken
    /// from it since the lattice was built, summed over those cells:
    /// `(into the domain, out of it)` (both `given − taken` of each cell, split
    /// by sign per cell: an inflow cell normally gives, an outflow cell takes).
    pub fn open_flux(&self) -> (f64, f64) {
        self.eq_cells.iter().fold((0.0, 0.0), |(i, o), e| {
            let net = e.given - e.taken;
            if net >= 0.0 {
                (i + net, o)
            } else {
                (i, o - net)
            }
        })
    }

    /// The inflow and outflow cells' counts as u32 words, four per cell in
    /// list order: `given` and `taken` as f64 bits in (low, high) pairs (for
    /// checkpoints).
    pub fn open_count_words(&self, out: &mut Vec<u32>) {
        out.clear();
        for e in &self.eq_cells {
            for v in [e.given.to_bits(), e.taken.to_bits()] {
                out.push(v as u32);
                out.push((v >> 32) as u32);
            }
        }
    }

    /// Whether `words` are counts [`open_count_words`](Self::open_count_words)
    /// could have given for this lattice: four per cell, each a finite number
    /// (the counts sum shifted populations, `f − w`, so either sign occurs).
    pub fn check_open_counts(&self, words: &[u32]) -> Result<(), String> {
        if words.len() != 4 * self.eq_cells.len() {
            return Err(format!(
                "the saved inflow/outflow counts hold {} words, this lattice's {} inflow and outflow cells need {}",
                words.len(),
                self.eq_cells.len(),
                4 * self.eq_cells.len()
            ));
        }
        if let Some(k) = (0..2 * self.eq_cells.len()).find(|&k| !count_value(words, k).is_finite()) {
            return Err(format!(
                "inflow/outflow cell {}: its saved {} mass {} is not a finite number",
                k / 2,
                ["given", "taken"][k % 2],
                count_value(words, k)
            ));
        }
        Ok(())
    }

    /// Set the counts from [`open_count_words`](Self::open_count_words) of
    /// the same lattice; nothing changes when [`check_open_counts`](Self::check_open_counts) fails.
    pub fn restore_open_counts(&mut self, words: &[u32]) -> Result<(), String> {
        self.check_open_counts(words)?;
        for (i, e) in self.eq_cells.iter_mut().enumerate() {
            e.given = count_value(words, 2 * i);
            e.taken = count_value(words, 2 * i + 1);
        }
        Ok(())
    }

    /// Start the counts again from zero.
    pub fn clear_open_counts(&mut self) {
        for e in &mut self.eq_cells {
            e.given = 0.0;
            e.taken = 0.0;
        }
    }

    /// Inflow and outflow cells.
    pub fn open_cells(&self) -> usize {
        self.eq_cells.len()
    }

    pub fn link_count(&self) -> usize {
        self.links.len()
    }

    /// Bytes held by the lists.
    pub fn bytes(&self) -> usize {
        self.links.capacity() * std::mem::size_of::<Link>()
            + (self.row_links.capacity() + self.link_groups.capacity()) * std::mem::size_of::<u32>()
            + self.ghosts.capacity() * std::mem::size_of::<Ghost>()
            + self.eq_cells.capacity() * std::mem::size_of::<EqCell>()
    }

    /// Complete the lattice after an even sweep so the odd sweep can pull;
    /// `sweep` holds the runs of the lattice's liquid cells.
    pub fn after_even(&mut self, lattice: &mut Lattice, sweep: &Sweep, par: &Par) {
        self.complete_even(lattice, sweep, par, true);
    }

    /// [`after_even`](Self::after_even) on a state that no sweep has just
    /// exchanged (new boundary cells mid-run): nothing is counted.
    pub fn refresh_after_even(&mut self, lattice: &mut Lattice, sweep: &Sweep, par: &Par) {
        self.complete_even(lattice, sweep, par, false);
    }

    fn complete_even(&mut self, lattice: &mut Lattice, sweep: &Sweep, par: &Par, counting: bool) {
        let st = lattice.stride();
        let off = lattice.dims.offsets();
        let (df, flags) = lattice.split_mut();
        let flags: &[u8] = flags;
        let df = SharedDf::new(df);
        // 1. outlet velocities from the post-collision state of the inward cell: f*_i(n) = A[ī][n]
        //    (reads only; the writes below come after); the sweep's exchange with the liquid:
        //    what x sent towards e = x + c_j is f*_j(x) = A[j̄][x]
        par.for_each_chunk_mut(&mut self.eq_cells, CHUNK, |_, cells| {
            for e in cells.iter_mut() {
                if let Some(n) = e.inward {
                    e.extrapolate(moments_of(|i| df.get(OPP[i] * st + n as usize)));
                }
                if counting {
                    e.count(&off, flags, |j, x| df.get(OPP[j] * st + x));
                }
            }
        });
        // 2. equilibrium cells emit into their own slots: A[ī][e] = f_eq_i
        par_chunks(par, &self.eq_cells, |cells| {
            for e in cells {
                for i in 0..Q {
                    df.set(OPP[i] * st + e.cell as usize, shifted_equilibrium(i, e.rho, e.u));
                }
            }
        });
        // 3. bounce-back: A[i][x + c_i] = A[ī][x] + δ for liquid cells x
        self.liquid_links(sweep, par, |l| {
            let (x, n, i) = (l.x as usize, l.n as usize, l.i as usize);
            df.set(i * st + n, df.get(OPP[i] * st + x) + l.delta);
        });
        // 4. periodic ghosts pull their image's slots
        par_chunks(par, &self.ghosts, |ghosts| {
            for g in ghosts {
                for_each_bit(g.mask, |j| {
                    df.copy(j * st + g.image as usize, j * st + g.halo as usize, g.len as usize)
                });
            }
        });
    }

    /// Equilibrium cells write what they emit into the slots their fluid
    /// neighbours read in an even sweep: `A[i][e + c_i] = f_eq_i`. This is all
    /// a freshly initialised lattice needs before its first (even) step.
    pub fn emit_for_even(&self, lattice: &mut Lattice, par: &Par) {
        let st = lattice.stride();
        let off = lattice.dims.offsets();
        let (df, flags) = lattice.split_mut();
        let df = SharedDf::new(df);
        par_chunks(par, &self.eq_cells, |cells| {
            for e in cells {
                for i in 0..Q {
                    let n = e.cell as isize + off[i];
                    if (0..flags.len() as isize).contains(&n) && cell::is_open(cell::kind(flags[n as usize])) {
                        df.set(i * st + n as usize, shifted_equilibrium(i, e.rho, e.u));
                    }
                }
            }
        });
    }

    /// Complete the lattice after an odd sweep so the even sweep reads locally;
    /// `sweep` holds the runs of the lattice's liquid cells.
    pub fn after_odd(&mut self, lattice: &mut Lattice, sweep: &Sweep, par: &Par) {
        let st = lattice.stride();
        let off = lattice.dims.offsets();
        let (df, flags) = lattice.split_mut();
        let flags: &[u8] = flags;
        let df = SharedDf::new(df);
        // 1. outlet velocities: after the odd sweep f*_i(n) = A[i][n + c_i]; what x sent towards
        //    e = x + c_j is f*_j(x) = A[j][e]
        par.for_each_chunk_mut(&mut self.eq_cells, CHUNK, |_, cells| {
            for e in cells.iter_mut() {
                if let Some(n) = e.inward {
                    e.extrapolate(moments_of(|i| df.get(i * st + (n as isize + off[i]) as usize)));
                }
                let at = e.cell as usize;
                e.count(&off, flags, |j, _| df.get(j * st + at));
            }
        });
        // 2. equilibrium cells push into their fluid neighbours
        self.emit_for_even(lattice, par);
        let df = SharedDf::new(lattice.raw_mut());
        // 3. bounce-back: A[ī][x] = A[i][x + c_i] + δ for liquid cells x (see after_even)
        self.liquid_links(sweep, par, |l| {
            let (x, n, i) = (l.x as usize, l.n as usize, l.i as usize);
            df.set(OPP[i] * st + x, df.get(i * st + n) + l.delta);
        });
        // 4. what was pushed into a ghost goes to its image
        par_chunks(par, &self.ghosts, |ghosts| {
            for g in ghosts {
                for_each_bit(g.mask, |j| {
                    df.copy(j * st + g.halo as usize, j * st + g.image as usize, g.len as usize)
                });
            }
        });
    }
}

/// Bounce-back time per liquid cell at one thread, for [`Par`]'s choice to
/// share it (the whole boundary stage measured 2.5–4.4 ns per liquid cell in
/// T-junctions of 8–100k liquid cells).
const LINKS_NS_PER_CELL: u64 = 3;

/// List entries per parallel work item; shorter lists run on the caller.
const CHUNK: usize = 2048;

fn par_chunks<T: Sync>(par: &Par, items: &[T], f: impl Fn(&[T]) + Sync + Send) {
    let n = items.len().div_ceil(CHUNK);
    if n <= 1 {
        f(items);
    } else {
        par.for_each(n, |c| f(&items[c * CHUNK..((c + 1) * CHUNK).min(items.len())]));
    }
}

#[inline(always)]
fn for_each_bit(mut mask: u32, mut f: impl FnMut(usize)) {
    while mask != 0 {
        f(mask.trailing_zeros() as usize);
        mask &= mask - 1;
    }
}

/// The distributions shared by the entries of one boundary sub-pass.
///
/// Within a sub-pass every entry writes slots no other entry reads or writes
/// (each slot belongs to exactly one non-fluid cell's AA set, see the module
/// docs), so entries may run on different threads.
#[derive(Clone, Copy)]
struct SharedDf {
    ptr: *mut f32,
    len: usize,
}
// SAFETY: see the type docs; every access is bounds-checked.
unsafe impl Send for SharedDf {}
unsafe impl Sync for SharedDf {}

impl SharedDf {
    fn new(df: &mut [f32]) -> Self {
        Self {
            ptr: df.as_mut_ptr(),
            len: df.len(),
        }
    }

    #[inline(always)]
    fn get(&self, i: usize) -> f32 {
        assert!(i < self.len);
        // SAFETY: in bounds; no entry of the running sub-pass writes a slot another reads.
        unsafe { *self.ptr.add(i) }
    }

    #[inline(always)]
    fn set(&self, i: usize, v: f32) {
        assert!(i < self.len);
        // SAFETY: in bounds; each slot has exactly one writer per sub-pass.
        unsafe { *self.ptr.add(i) = v }
    }

    /// Copy `len` floats from `src..` to `dst..` (non-overlapping ranges).
    #[inline(always)]
    fn copy(&self, src: usize, dst: usize, len: usize) {
        assert!(src + len <= self.len && dst + len <= self.len && (src + len <= dst || dst + len <= src));
        // SAFETY: in bounds and non-overlapping; `dst` has no other writer.
        unsafe {
            if len < 16 {
                // x-face ghosts are single cells: a library memcpy call would dominate
                for k in 0..len {
                    *self.ptr.add(dst + k) = *self.ptr.add(src + k);
                }
            } else {
                std::ptr::copy_nonoverlapping(self.ptr.add(src), self.ptr.add(dst), len)
            }
        }
    }
}

/// Density and velocity `j/ρ` from shifted populations given by `g(i)`.
#[inline]
fn moments_of(g: impl Fn(usize) -> f32) -> (f32, [f32; 3]) {
    let (rho, j) = density_momentum(&core::array::from_fn(g));
    (rho, j.map(|x| x / rho))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::lbm::lattice::Dims;

    /// The bounce-back sub-pass over the links of the sweep's runs writes
    /// exactly what a pass over every link with a flag test for gas writes,
    /// after even and odd sweeps, with still and moving walls and a random
    /// mix of fluid, interface and gas cells.
    #[test]
    fn liquid_links_equal_a_flag_tested_pass() {
        let d = Dims::new(21, 7, 6);
        let [sx, sy, sz] = d.padded();
        let mut lat = Lattice::new(d, false);
        let velocities = vec![[0.0; 3], [0.02, 0.0, -0.01]];
        let mut state = 99u64;
        let mut next = || {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (state >> 33) as u32
        };
        for z in 0..sz {
            for y in 0..sy {
                for x in 0..sx {
                    let idx = d.index(x, y, z);
                    lat.flags[idx] = if !d.is_interior([x, y, z]) {
                        if y == sy - 1 {
                            cell::make(cell::MOVING_WALL, 1)
                        } else {
                            cell::SOLID
                        }
                    } else {
                        [cell::FLUID, cell::INTERFACE, cell::GAS][next() as usize % 3]
                    };
                }
            }
        }
        for v in lat.raw_mut() {
            *v = (next() % 1000) as f32 * 1e-4;
        }
        let sweep = Sweep::build(&lat, &velocities);
        let mut b = Boundaries::build(&lat, &velocities);
        assert!(b.link_count() > 100);
        let st = lat.stride();
        for odd in [false, true] {
            let mut expected = lat.raw().to_vec();
            for l in &b.links {
                let (x, n, i) = (l.x as usize, l.n as usize, l.i as usize);
                if cell::kind(lat.flags[x]) == cell::GAS {
                    continue;
                }
                if odd {
                    expected[OPP[i] * st + x] = expected[i * st + n] + l.delta;
                } else {
                    expected[i * st + n] = expected[OPP[i] * st + x] + l.delta;
                }
            }
            let par = Par::threads(2).unwrap();
            let mut got = Lattice::new(d, false);
            got.flags.clone_from(&lat.flags);
            got.raw_mut().copy_from_slice(lat.raw());
            if odd {
                b.after_odd(&mut got, &sweep, &par);
            } else {
                b.after_even(&mut got, &sweep, &par);
            }
            let bits = |v: &[f32]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
            assert_eq!(bits(got.raw()), bits(&expected), "odd={odd}");
        }
    }
}
