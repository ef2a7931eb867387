//! Fused stream–collide sweep with the in-place **AA pattern**.
//!
//! ## Why AA
//! D3Q19 in f32 must read 19 and write 19 populations per cell update. With
//! two grids (read A, write B) the writes to B first pull B's lines into cache
//! (write-allocate): 76 + 76 + 76 = 228 B per cell update. The AA pattern
//! (Bailey et al. 2009) keeps a single grid and reads and writes the same
//! memory locations within each step, so each cache line is loaded once and
//! written back once: **152 B per cell update**, and half the memory of two
//! grids. Esoteric pull has the same budget; AA is simpler to combine with
//! row-wise SIMD because every access of a row is a contiguous, unit-stride
//! slice.
//!
//! ## The two steps
//! * **even** step: cell `x` reads `f_i` from `A[i][x]`, collides, and writes
//!   `f*_i` to `A[ī][x]` — purely local;
//! * **odd** step: cell `x` reads `f_i` from `A[ī][x − c_i]` (what its
//!   neighbour wrote last step), collides, and writes `f*_i` to
//!   `A[i][x + c_i]` — where the next even step expects it.
//!
//! For each plane `p` the cells a row touches are the row itself (even) or the
//! row shifted by `c_p` (odd), read and then written at the same place, so the
//! collision kernel ([`super::collide`]) gets 19 disjoint contiguous slices.
//! Different rows touch disjoint locations in every plane, so any partition of
//! the rows over threads is race-free.
//!
//! Only runs of fluid cells are swept; everything that is not fluid is a
//! boundary whose slots the passes in [`super::boundary`] fill or empty.
//!
//! ## Threads
//! Runs are grouped into coarse chunks of about equal cell count (slabs of
//! consecutive rows); the chunks go to the caller's [`Par`]. Nothing is
//! allocated during a sweep.

use super::boundary::wall_delta;
use super::collide::{collide_run_simd, collide_run_simd_moments, force_kind, Force, KernelParams};
use super::d3q19::{C, OPP, Q};
use super::lattice::{cell, Lattice};
use crate::par::Par;
use pulp::Simd;

/// A run of consecutive fluid cells along x: `start .. start + len` (padded indices).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Run {
    pub start: u32,
    pub len: u32,
    /// Along a periodic x axis: bit 0 set when the run starts at the first
    /// cell of its row, bit 1 when it ends at the last (see [`wrap_x`]).
    pub wrap: u8,
    /// Index into [`Sweep`]'s x-wall table when an end cell of the run touches
    /// an x-face wall (see [`x_walls`]), `u32::MAX` otherwise.
    pub walls: u32,
}

/// Bounce-back of a run's end cells against x-face walls, kept by the sweep.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EndWalls {
    /// Moving-wall corrections δ of the first cell's links in the directions
    /// [`X_NEG`], `NaN` where the neighbour is not a wall.
    pub first: [f32; 5],
    /// The same for the last cell and [`X_POS`].
    pub last: [f32; 5],
}

/// Directions with `c_x = −1` and `c_x = +1`.
pub const X_NEG: [usize; 5] = [2, 8, 10, 12, 14];
pub const X_POS: [usize; 5] = [1, 7, 9, 11, 13];

/// True when the link from the fluid cell at padded x coordinate `x` in
/// direction `i` crosses an x face that the sweep closes itself (a non-periodic
/// x axis): such wall links are handled by [`x_walls`], not by the link list.
#[inline]
pub fn x_face_link(lattice: &Lattice, x: usize, i: usize) -> bool {
    !lattice.periodic_x && ((x == 1 && C[i][0] == -1) || (x == lattice.dims.nx && C[i][0] == 1))
}

/// Runs of fluid cells and their split into chunks for threads.
pub struct Sweep {
    runs: Vec<Run>,
    walls: Vec<EndWalls>,
    /// `row_runs[r]..row_runs[r + 1]` are the runs of interior row `r = (y−1) + ny·(z−1)`.
    row_runs: Vec<u32>,
    next_runs: Vec<Run>,
    next_walls: Vec<EndWalls>,
    next_row_runs: Vec<u32>,
    /// `chunks[c]..chunks[c + 1]` are the runs of chunk `c`.
    chunks: Vec<usize>,
    /// Cells before run `r` (`runs.len() + 1` entries): where a sweep that
    /// writes moments ([`sweep_with_moments`]) puts run `r`'s cells.
    offsets: Vec<u32>,
    cells: usize,
}

/// Sweep time per liquid cell at one thread, for [`Par`]'s choice to share
/// it (13–15 ns measured in free-surface T-junctions, 9–10 in a full tank).
const SWEEP_NS: u64 = 12;

/// Cells per chunk below which a lattice is not split further.
const MIN_CHUNK_CELLS: usize = 16 * 1024;
/// Upper bound on chunks (coarse work items for 1–2 threads, a few per thread
/// so that an uneven chunk still balances).
const MAX_CHUNKS: usize = 64;

impl Sweep {
    /// Collect the runs of interior liquid cells of `lattice`; `velocities`
    /// are the moving-wall velocities by boundary id.
    pub fn build(lattice: &Lattice, velocities: &[[f32; 3]]) -> Self {
        let mut s = Self {
            runs: Vec::new(),
            walls: Vec::new(),
            row_runs: Vec::new(),
            chunks: Vec::new(),
            offsets: Vec::new(),
            cells: 0,
            next_runs: Vec::new(),
            next_walls: Vec::new(),
            next_row_runs: Vec::new(),
        };
        s.rebuild(lattice, velocities);
        s
    }

    /// Collect the runs again after cells changed type, reusing the buffers
    /// (no allocation once they have grown to the lattice's needs).
    pub fn rebuild(&mut self, lattice: &Lattice, velocities: &[[f32; 3]]) {
        let d = lattice.dims;
        self.runs.clear();
        self.walls.clear();
        self.row_runs.clear();
        let mut cells = 0;
        for z in 1..=d.nz {
            for y in 1..=d.ny {
                self.row_runs.push(self.runs.len() as u32);
                cells += scan_row(lattice, velocities, y, z, &mut self.runs, &mut self.walls);
            }
        }
        self.row_runs.push(self.runs.len() as u32);
        self.cells = cells;
        self.split_chunks();
    }

    /// Rescan only the interior rows in `dirty` (row `(y−1) + ny·(z−1)`,
    /// any order, duplicates allowed; sorted here) and keep every other row's
    /// runs: O(runs + dirty rows × nx) instead of a scan of the whole lattice.
    pub fn update_rows(&mut self, lattice: &Lattice, velocities: &[[f32; 3]], dirty: &mut Vec<u32>) {
        dirty.sort_unstable();
        dirty.dedup();
        let d = lattice.dims;
        self.next_runs.clear();
        self.next_walls.clear();
        self.next_row_runs.clear();
        let mut cells = 0;
        let mut next_dirty = dirty.iter().copied().peekable();
        for row in 0..(d.ny * d.nz) as u32 {
            self.next_row_runs.push(self.next_runs.len() as u32);
            if next_dirty.peek() == Some(&row) {
                next_dirty.next();
                let (y, z) = (row as usize % d.ny + 1, row as usize / d.ny + 1);
                cells += scan_row(lattice, velocities, y, z, &mut self.next_runs, &mut self.next_walls);
                continue;
            }
            let (a, b) = (
                self.row_runs[row as usize] as usize,
                self.row_runs[row as usize + 1] as usize,
            );
            for r in &self.runs[a..b] {
                let mut r = *r;
                if r.walls != u32::MAX {
                    self.next_walls.push(self.walls[r.walls as usize]);
                    r.walls = (self.next_walls.len() - 1) as u32;
                }
                cells += r.len as usize;
                self.next_runs.push(r);
            }
        }
        self.next_row_runs.push(self.next_runs.len() as u32);
        std::mem::swap(&mut self.runs, &mut self.next_runs);
        std::mem::swap(&mut self.walls, &mut self.next_walls);
        std::mem::swap(&mut self.row_runs, &mut self.next_row_runs);
        self.cells = cells;
        self.split_chunks();
    }

    /// Split the runs into chunks of about equal cell count.
    fn split_chunks(&mut self) {
        self.offsets.clear();
        self.offsets.push(0);
        let mut at = 0u32;
        for run in &self.runs {
            at += run.len;
            self.offsets.push(at);
        }
        let cells = self.cells;
        let n_chunks = (cells / MIN_CHUNK_CELLS).clamp(1, MAX_CHUNKS);
        let chunks = &mut self.chunks;
        chunks.clear();
        chunks.push(0);
        let mut acc = 0;
        for (r, run) in self.runs.iter().enumerate() {
            acc += run.len as usize;
            if acc * n_chunks >= cells * chunks.len() && chunks.len() < n_chunks {
                chunks.push(r + 1);
            }
        }
        if *chunks.last().unwrap() != self.runs.len() {
            chunks.push(self.runs.len());
        }
    }

    /// Fluid cells swept per step.
    pub fn cells(&self) -> usize {
        self.cells
    }

    /// Number of runs.
    pub fn runs(&self) -> &[Run] {
        &self.runs
    }

    /// The runs of interior row `r = (y−1) + ny·(z−1)`, in x order.
    pub fn row(&self, r: usize) -> &[Run] {
        &self.runs[self.row_runs[r] as usize..self.row_runs[r + 1] as usize]
    }

    /// The runs of interior row `r` as [`row`](Self::row) gives them, with
    /// where each run's cells start in the planes of [`sweep_with_moments`].
    pub fn row_with_offsets(&self, r: usize) -> impl Iterator<Item = (&Run, usize)> + '_ {
        let a = self.row_runs[r] as usize;
        self.row(r)
            .iter()
            .enumerate()
            .map(move |(k, run)| (run, self.offsets[a + k] as usize))
    }

    /// Number of chunks handed to threads.
    pub fn chunk_count(&self) -> usize {
        self.chunks.len() - 1
    }
}

/// Append the runs of interior row `(y, z)` (padded coordinates) and their
/// x-wall tables; returns the row's liquid cells.
fn scan_row(
    lattice: &Lattice,
    velocities: &[[f32; 3]],
    y: usize,
    z: usize,
    runs: &mut Vec<Run>,
    walls: &mut Vec<EndWalls>,
) -> usize {
    let d = lattice.dims;
    // the row's flags, x = 1..=nx at row[1..=nx]; rows without liquid are skipped
    // with one branch-free (vectorised) test
    let row0 = d.index(0, y, z);
    let row = &lattice.flags[row0..row0 + d.nx + 2];
    let liquid = |f: u8| cell::is_liquid(cell::kind(f));
    if !row[1..=d.nx].iter().fold(false, |acc, &f| acc | liquid(f)) {
        return 0;
    }
    let mut cells = 0;
    let mut x = 1;
    while x <= d.nx {
        if !liquid(row[x]) {
            x += 1;
            continue;
        }
        let start = x;
        while x <= d.nx && liquid(row[x]) {
            x += 1;
        }
        let px = lattice.periodic_x;
        let wrap = u8::from(px && start == 1) | (u8::from(px && x == d.nx + 1) << 1);
        let (first, last) = (d.index(start, y, z), d.index(x - 1, y, z));
        let ends = |cell: usize, xc: usize, dirs: [usize; 5]| {
            dirs.map(|i| {
                let n = lattice.neighbour(cell, i);
                match wall_delta(i, lattice.flags[n], velocities) {
                    Some(delta) if x_face_link(lattice, xc, i) => delta,
                    _ => f32::NAN,
                }
            })
        };
        let end = EndWalls {
            first: ends(first, start, X_NEG),
            last: ends(last, x - 1, X_POS),
        };
        let walls_at = if end.first.iter().chain(&end.last).any(|d| !d.is_nan()) {
            walls.push(end);
            (walls.len() - 1) as u32
        } else {
            u32::MAX
        };
        runs.push(Run {
            start: first as u32,
            len: (x - start) as u32,
            wrap,
            walls: walls_at,
        });
        cells += x - start;
    }
    cells
}

/// Body force over the padded lattice.
#[derive(Clone, Copy, Debug)]
pub enum ForcePlanes<'a> {
    None,
    Uniform([f32; 3]),
    /// One padded plane per component.
    Field([&'a [f32]; 3]),
}

impl ForcePlanes<'_> {
    fn kind(&self) -> u8 {
        match self {
            ForcePlanes::None => force_kind::NONE,
            ForcePlanes::Uniform(_) => force_kind::UNIFORM,
            ForcePlanes::Field(_) => force_kind::FIELD,
        }
    }
}

#[derive(Clone, Copy)]
struct Shared<'a> {
    walls: &'a [EndWalls],
    /// Planes `[ρ, u_x, u_y, u_z]` of `Sweep::cells()` floats, or null (no moments written).
    moments: [*mut f32; 4],
    /// `Sweep::offsets`.
    run_at: &'a [u32],
    base: *mut f32,
    stride: usize,
    offsets: [isize; Q],
    padded: [usize; 3],
    nx: isize,
    ny: isize,
    nz: isize,
}
// SAFETY: the pointer is only used to build the disjoint per-run slices
// described in the module docs; see `run_chunk`.
unsafe impl Send for Shared<'_> {}
unsafe impl Sync for Shared<'_> {}

/// One stream–collide step over all fluid runs.
pub fn sweep(lattice: &mut Lattice, sweep: &Sweep, odd: bool, force: ForcePlanes<'_>, k: &KernelParams, par: &Par) {
    sweep_impl(lattice, sweep, odd, force, k, [std::ptr::null_mut(); 4], par);
}

/// [`sweep`] that also writes the density and velocity each cell collided
/// with (`[ρ, u_x, u_y, u_z]`, `u = (j + F/2)/ρ`, see
/// [`collide_run_simd_moments`]) into `moments`, four planes of at least
/// [`Sweep::cells`] floats, the cells of run `r` from [`Sweep::row_with_offsets`]'s
/// offset on. The control raster samples the fluid this way on the steps it
/// updates, instead of reading the 19 populations again (`control::lbm`).
///
/// # Panics
/// When a plane is shorter than [`Sweep::cells`] or `force` is not a field.
pub fn sweep_with_moments(
    lattice: &mut Lattice,
    sweep: &Sweep,
    odd: bool,
    force: ForcePlanes<'_>,
    k: &KernelParams,
    moments: [&mut [f32]; 4],
    par: &Par,
) {
    assert!(
        moments.iter().all(|m| m.len() >= sweep.cells),
        "moment planes of Sweep::cells()"
    );
    assert_eq!(
        force.kind(),
        force_kind::FIELD,
        "moments are written with a force field only"
    );
    let m = moments.map(|m| m.as_mut_ptr());
    sweep_impl(lattice, sweep, odd, force, k, m, par);
}

fn sweep_impl(
    lattice: &mut Lattice,
    sweep: &Sweep,
    odd: bool,
    force: ForcePlanes<'_>,
    k: &KernelParams,
    moments: [*mut f32; 4],
    par: &Par,
) {
    let shared = Shared {
        walls: &sweep.walls,
        moments,
        run_at: &sweep.offsets,
        base: lattice.raw_mut().as_mut_ptr(),
        stride: lattice.stride(),
        offsets: lattice.dims.offsets(),
        padded: lattice.dims.padded(),
        nx: lattice.dims.nx as isize,
        ny: lattice.dims.ny as isize,
        nz: lattice.dims.nz as isize,
    };
    let chunk = |c: usize| {
        let runs = &sweep.runs[sweep.chunks[c]..sweep.chunks[c + 1]];
        pulp::Arch::new().dispatch(ChunkOp {
            shared,
            first: sweep.chunks[c],
            runs,
            odd,
            force,
            k,
        });
    };
    let per_chunk = (sweep.cells / sweep.chunk_count().max(1)) as u64 * SWEEP_NS;
    par.for_each_costed(sweep.chunk_count(), per_chunk, chunk);
}

struct ChunkOp<'a> {
    shared: Shared<'a>,
    /// Index of the chunk's first run.
    first: usize,
    runs: &'a [Run],
    odd: bool,
    force: ForcePlanes<'a>,
    k: &'a KernelParams,
}

impl pulp::WithSimd for ChunkOp<'_> {
    type Output = ();
    #[inline(always)]
    fn with_simd<S: Simd>(self, simd: S) {
        use force_kind::*;
        let Self {
            shared,
            first,
            runs,
            odd,
            force,
            k,
        } = self;
        let moments = !shared.moments[0].is_null();
        match (odd, force.kind(), moments) {
            (false, _, true) => run_chunk::<S, false, FIELD, true>(simd, shared, first, runs, force, k),
            (true, _, true) => run_chunk::<S, true, FIELD, true>(simd, shared, first, runs, force, k),
            (false, NONE, _) => run_chunk::<S, false, NONE, false>(simd, shared, first, runs, force, k),
            (false, UNIFORM, _) => run_chunk::<S, false, UNIFORM, false>(simd, shared, first, runs, force, k),
            (false, _, _) => run_chunk::<S, false, FIELD, false>(simd, shared, first, runs, force, k),
            (true, NONE, _) => run_chunk::<S, true, NONE, false>(simd, shared, first, runs, force, k),
            (true, UNIFORM, _) => run_chunk::<S, true, UNIFORM, false>(simd, shared, first, runs, force, k),
            (true, _, _) => run_chunk::<S, true, FIELD, false>(simd, shared, first, runs, force, k),
        }
    }
}

#[inline(always)]
fn run_chunk<S: Simd, const ODD: bool, const FORCE: u8, const MOMENTS: bool>(
    simd: S,
    sh: Shared<'_>,
    first: usize,
    runs: &[Run],
    force: ForcePlanes<'_>,
    k: &KernelParams,
) {
    for (ri, r) in runs.iter().enumerate() {
        // short runs only: long ones stream well on the hardware prefetchers
        if let Some(next) = runs.get(ri + 1).filter(|n| n.len < PREFETCH_BELOW) {
            prefetch_run::<ODD>(sh, next);
        }
        let start = r.start as usize;
        let len = r.len as usize;
        // SAFETY: plane p of this run covers `start + o .. start + o + len`
        // with o = 0 (even) or o = offset[p] (odd). Runs are interior cells,
        // so with one halo layer these ranges stay inside plane p. By the AA
        // argument in the module docs, the ranges of different runs in one
        // plane are disjoint, and different planes never overlap, so the 19
        // slices are disjoint from each other and from every other run's
        // slices, including those of runs on other threads.
        let mut f: [&mut [f32]; Q] = core::array::from_fn(|p| unsafe {
            let o = if ODD { sh.offsets[p] } else { 0 };
            let first = (p * sh.stride) as isize + start as isize + o;
            std::slice::from_raw_parts_mut(sh.base.offset(first), len)
        });
        let fr = match force {
            ForcePlanes::None => Force::None,
            ForcePlanes::Uniform(g) => Force::Uniform(g),
            ForcePlanes::Field([x, y, z]) => {
                Force::Field([&x[start..start + len], &y[start..start + len], &z[start..start + len]])
            }
        };
        if MOMENTS {
            let at = sh.run_at[first + ri] as usize;
            // SAFETY: the moment planes hold `Sweep::cells` floats (checked by
            // `sweep_with_moments`) and runs own disjoint ranges `offsets[r]..offsets[r + 1]`.
            let mut m = sh
                .moments
                .map(|p| unsafe { std::slice::from_raw_parts_mut(p.add(at), len) });
            collide_run_simd_moments::<S, ODD, FORCE>(simd, &mut f, fr, k, &mut m);
        } else {
            collide_run_simd::<S, ODD, FORCE>(simd, &mut f, fr, k);
        }
        if r.wrap != 0 {
            wrap_x::<ODD>(sh, r);
        }
        if r.walls != u32::MAX {
            x_walls::<ODD>(sh, r);
        }
    }
}

/// Runs shorter than this many cells get their first lines prefetched.
const PREFETCH_BELOW: u32 = 128;

/// Ask for the lines of the next run in all 19 planes while this one is
/// swept. Long runs stream well on the hardware prefetchers alone; short ones
/// (free surfaces, obstacles) would otherwise start every row with 19 cold
/// misses in a row. A run rarely starts on a line boundary, so its `len`
/// cells span up to one line more than `len / 16`: every line it touches is
/// asked for (planes start on a line, so lines are counted from the float
/// index).
#[inline(always)]
fn prefetch_run<const ODD: bool>(sh: Shared<'_>, r: &Run) {
    #[cfg(target_arch = "x86_64")]
    {
        use core::arch::x86_64::{_mm_prefetch, _MM_HINT_T0};
        for p in 0..Q {
            let o = if ODD { sh.offsets[p] } else { 0 };
            let first = (p * sh.stride) as isize + r.start as isize + o;
            let last = first + r.len as isize - 1;
            let line0 = first & !15;
            for l in 0..=(last / 16 - first / 16) {
                // SAFETY: a prefetch never faults; the address is inside the buffer anyway.
                unsafe { _mm_prefetch::<_MM_HINT_T0>(sh.base.offset(line0 + 16 * l) as *const i8) };
            }
        }
    }
}

/// Periodic x, kept by the rows themselves.
///
/// * After an **even** run, the end cells copy the populations their wrapped
///   neighbours will pull in the odd step into the x-halo slot of their own
///   row: `A[j][(nx+1, y, z)] ← A[j][(1, y, z)]` for `c_jx = +1` and
///   `A[j][(0, y, z)] ← A[j][(nx, y, z)]` for `c_jx = −1`.
/// * After an **odd** run, what the end cells pushed across the x face into
///   the halo of a neighbouring interior row is moved to its wrapped place:
///   `A[i][(nx, y', z')] ← A[i][(0, y', z')]` for `c_ix = −1` and
///   `A[i][(1, y', z')] ← A[i][(nx+1, y', z')]` for `c_ix = +1`.
///
/// Every slot touched belongs to the AA set of the run's own end cells, so
/// rows on different threads never share one, and the lines touched are the
/// ones the run has just streamed through (a few cached copies per row instead
/// of a strided ghost pass over two halo faces). The x halo of the y/z halo
/// rows (edges and corners) is left to the ghost pass of [`super::boundary`].
#[inline(always)]
fn wrap_x<const ODD: bool>(sh: Shared<'_>, r: &Run) {
    let first = r.start as isize;
    let last = first + r.len as isize - 1;
    let [sx, sy, _] = sh.padded;
    let row = r.start as usize / sx;
    let (y, z) = ((row % sy) as isize, (row / sy) as isize);
    for i in 1..Q {
        let cx = C[i][0];
        // even: slot i of the first cell (c_ix = +1) or the last (c_ix = −1) goes to the row's halo;
        // odd: the first cell pushed f*_i across x = 0 (c_ix = −1), the last across x = nx + 1 (c_ix = +1)
        let uses_first = if ODD { cx == -1 } else { cx == 1 };
        if cx == 0 || (uses_first && r.wrap & 1 == 0) || (!uses_first && r.wrap & 2 == 0) {
            continue;
        }
        let base = (i * sh.stride) as isize;
        // SAFETY: all locations lie inside plane i of the padded box and belong to
        // the AA set of this run's end cells (see above).
        unsafe {
            if !ODD {
                let cell = if uses_first { first } else { last };
                *sh.base.offset(base + cell + cx as isize * sh.nx) = *sh.base.offset(base + cell);
            } else {
                let cell = if uses_first { first } else { last };
                let (ty, tz) = (y + C[i][1] as isize, z + C[i][2] as isize);
                if (1..=sh.ny).contains(&ty) && (1..=sh.nz).contains(&tz) {
                    let halo = cell + sh.offsets[i];
                    *sh.base.offset(base + halo - cx as isize * sh.nx) = *sh.base.offset(base + halo);
                }
            }
        }
    }
}

/// Bounce-back against x-face walls, kept by the rows themselves.
///
/// The same links as in [`super::boundary`] (`A[i][n] ← A[ī][x] + δ` after an
/// even run, `A[ī][x] ← A[i][n] + δ` after an odd one, `n = x + c_i` a wall),
/// for the end cells of a run next to an x face. Done here, right after the
/// run, both slots sit in lines the run has just streamed; done in a pass over
/// a list they would be strided one line per cell. Both slots belong to the
/// AA set of the run's end cell, so rows on different threads never share one.
#[inline(always)]
fn x_walls<const ODD: bool>(sh: Shared<'_>, r: &Run) {
    let w = &sh.walls[r.walls as usize];
    let first = r.start as isize;
    let last = first + r.len as isize - 1;
    for (cell, dirs, deltas) in [(first, X_NEG, &w.first), (last, X_POS, &w.last)] {
        for (k, &i) in dirs.iter().enumerate() {
            let delta = deltas[k];
            if delta.is_nan() {
                continue;
            }
            let n = cell + sh.offsets[i];
            let (a, b) = ((i * sh.stride) as isize + n, (OPP[i] * sh.stride) as isize + cell);
            // SAFETY: both slots lie inside the buffer (n is in the padded box)
            // and belong to the AA set of this end cell (see above).
            unsafe {
                if ODD {
                    *sh.base.offset(b) = *sh.base.offset(a) + delta;
                } else {
                    *sh.base.offset(a) = *sh.base.offset(b) + delta;
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::lbm::lattice::Dims;

    /// Rescanning only the rows that changed gives the same runs and chunks as
    /// a full rebuild.
    #[test]
    fn update_rows_equals_rebuild() {
        let d = Dims::new(40, 6, 5);
        let mut lat = Lattice::new(d, false);
        let vel: Vec<[f32; 3]> = Vec::new();
        // walls on the x faces so runs carry x-wall tables
        for z in 0..d.nz + 2 {
            for y in 0..d.ny + 2 {
                lat.flags[d.index(0, y, z)] = cell::SOLID;
                lat.flags[d.index(d.nx + 1, y, z)] = cell::SOLID;
            }
        }
        let mut sweep = Sweep::build(&lat, &vel);
        let mut state = 12345u64;
        for round in 0..20 {
            let mut dirty = Vec::new();
            for _ in 0..7 {
                state = state
                    .wrapping_mul(6364136223846793005)
                    .wrapping_add(1442695040888963407);
                let (x, y, z) = (
                    (state >> 20) as usize % d.nx,
                    (state >> 40) as usize % d.ny,
                    (state >> 50) as usize % d.nz,
                );
                let idx = d.interior(x, y, z);
                lat.flags[idx] = if lat.kind(idx) == cell::GAS {
                    cell::INTERFACE
                } else {
                    cell::GAS
                };
                dirty.push((y + d.ny * z) as u32);
            }
            sweep.update_rows(&lat, &vel, &mut dirty);
            let fresh = Sweep::build(&lat, &vel);
            assert_eq!(sweep.runs, fresh.runs, "round {round}");
            // NaN marks "no wall": compare bit patterns
            let bits = |w: &[EndWalls]| -> Vec<u32> {
                w.iter()
                    .flat_map(|e| e.first.iter().chain(&e.last).map(|v| v.to_bits()))
                    .collect()
            };
            assert_eq!(bits(&sweep.walls), bits(&fresh.walls), "round {round}");
            assert_eq!(sweep.row_runs, fresh.row_runs, "round {round}");
            assert_eq!(
                (sweep.cells, &sweep.chunks),
                (fresh.cells, &fresh.chunks),
                "round {round}"
            );
        }
    }
}
