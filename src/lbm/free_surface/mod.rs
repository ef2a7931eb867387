//! Free-surface LBM (Körner et al. 2005; Thürey 2005/2007), the liquid the
//! paper controls (§2).
//!
//! Cells are fluid, interface or gas. Interface cells carry a mass `m` and a
//! fill fraction `φ = m/ρ`; fluid cells have `m = ρ`; gas cells hold nothing
//! and are never swept. Fluid and interface cells are collided and streamed by
//! the ordinary sweep ([`super::stream`]) with gravity as a body force; this
//! module runs, between two sweeps, the passes that move the surface. They
//! stand here in the order they run ([`FreeSurface::advance`]):
//!
//! 1. **mass exchange** — across each link of an interface cell `x` to a
//!    neighbour `n = x + c_i`, the mass that streamed in minus the mass that
//!    streamed out, `Δm_i = f_ī(x) − f_i(n)`, weighted by 1 for a fluid
//!    neighbour and by `½(φ(x) + φ(n))` for an interface neighbour (0 for gas
//!    and walls). Between two interface cells Thürey's neighbourhood classes
//!    steer the exchange: a cell without fluid neighbours only gives mass to
//!    a standard or gas-free neighbour, a cell without gas neighbours only
//!    takes from them (Thürey 2007, Table 4.1), so stray films drain and
//!    enclosed cells fill instead of lingering nearly empty (such cells
//!    otherwise pick up speed from gravity until the run diverges). The class
//!    is kept in the interface cell's flag id (with a bit for stranded cells,
//!    see 3.), set by the conversion pass of the previous step;
//! 2. **reconstruction** — the populations an interface cell would receive
//!    from gas are rebuilt as `f_i = f_eq_i(ρ_A, u) + f_eq_ī(ρ_A, u) − f*_ī(x)`
//!    at atmospheric density ρ_A = 1, with `u` the cell's velocity after its
//!    last collision (from all it sent out); optionally also those arriving
//!    from the gas side of the surface normal `n = −∇φ` (`n · c_ī > 0`, see
//!    [`FreeSurfaceConfig::normal_reconstruction`]);
//! 3. **conversions** — interface cells with `m > (1 + κ) ρ` fill, those with
//!    `m < −κ ρ` empty; so do cells without a fluid neighbour below `0.1 ρ`
//!    (empty) and cells without a gas neighbour above `0.9 ρ` (fill), after
//!    Thürey; an emptying cell next to a filling one stays. Cells with a gas
//!    neighbour but no fluid neighbour are *stranded* (a film, a jet tip, a
//!    droplet): they do not fill (a filled droplet cell is ringed by empty
//!    cells that empty again and hand its mass back, a cycle that speeds it
//!    up), so they cannot move liquid into the gas. Two rules keep them from
//!    running away: a stranded cell whose liquid neighbours are all stranded
//!    too (a droplet or a detached piece of film) empties, and a stranded
//!    cell above `(1 + κ) ρ` keeps `ρ` and passes the rest to its interface
//!    neighbours that are not stranded, which may fill (with none, to the
//!    whole surface as below). Without them the cells at the tip of a jet
//!    hoarded the liquid running into it (up to 14 ρ in one cell) and a
//!    detached pair kept its momentum, since the rebuilt populations return
//!    what a cell sent to the gas, while gravity added more, until the large
//!    dam break diverged (`tests/lbm_free_surface_droplets.rs`);
//! 4. **fix-up** — gas neighbours of filled cells become interface cells
//!    initialised with `f_eq` of the neighbours' mean `(ρ, u)` and no mass;
//!    fluid neighbours of emptied cells become interface cells with `m = ρ`, so
//!    no gas cell ever touches a fluid cell;
//! 5. **excess mass** — what a converted cell holds beyond its new state
//!    (`m − ρ` when filled, `m` when emptied) is shared equally among its
//!    interface neighbours. Excess with no interface neighbour to go to (an
//!    isolated droplet that empties, a filled cell deep in the liquid, the
//!    surplus of a stranded cell with no neighbour that may fill) is
//!    spread evenly over every interface cell of the new surface, so the
//!    passes conserve mass to float rounding; the amount moved that way is
//!    counted ([`FreeSurface::redistributed_mass`]; in the T-junction splash
//!    it is ~2.5 % of the liquid, which would otherwise be lost).
//!
//! Gas cells keep their slots in the boundary lists, so walls, ghosts and
//! inflows stay valid as the surface moves; the fluid runs of the sweep are
//! rebuilt after each conversion. The arrays of this module (mass, φ: 8 B per
//! cell) exist only in scenes with a free surface.

use super::boundary::shifted_equilibrium;
use super::d3q19::{density_momentum, OPP, Q};
use super::lattice::{cell, Lattice};
#[cfg(target_arch = "x86_64")]
use super::survey::lanes::{self, LANES};
use super::survey::{
    phi_of, prefetch_cell, resolve, survey_cell, Rebuilt, Seen, Surface, Verdict, CHECK, FLUID_NB, GAS_NB,
    PREFETCH_AHEAD,
};
use crate::mem::AlignedBuf;

mod conversions;
use crate::par::Par;

/// Free-surface settings.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FreeSurfaceConfig {
    /// Conversion threshold κ (Thürey: 1e-3 … 1e-2).
    pub kappa: f32,
    /// Also rebuild populations arriving from liquid neighbours on the gas
    /// side of the surface normal (`n · c_ī > 0`, Körner et al. 2005). Off by
    /// default: in a still tank at τ = 0.51 with LES it feeds lateral
    /// fill-fraction noise back into the flow until the surface breaks up
    /// (`tests/lbm_free_surface.rs` keeps that case), while rebuilding only
    /// what comes from gas cells leaves the tank at rest.
    pub normal_reconstruction: bool,
    /// Smagorinsky constant switched on with the free surface when the
    /// collision has no LES yet (`None`: leave the collision as it is).
    pub smagorinsky: Option<f32>,
}

impl Default for FreeSurfaceConfig {
    fn default() -> Self {
        Self {
            kappa: 1e-2,
            normal_reconstruction: false,
            smagorinsky: Some(0.1),
        }
    }
}

/// Mass, fill fraction and the work lists of the surface passes.
pub struct FreeSurface {
    config: FreeSurfaceConfig,
    pub(super) mass: AlignedBuf,
    pub(super) phi: AlignedBuf,
    /// Interface cells (padded indices).
    interface: Vec<u32>,
    /// Per interface cell: the density after the rebuild, neighbour kinds and verdict.
    seen: Vec<Seen>,
    /// Per interface cell, with the normal-based reconstruction only: the rebuilt populations.
    deferred: Vec<Rebuilt>,
    filled: Vec<u32>,
    emptied: Vec<u32>,
    /// Gas cells turning into interface cells in this step.
    fresh: Vec<u32>,
    /// Fluid cells turning into interface cells in this step.
    exposed: Vec<u32>,
    /// Densities the fresh and exposed cells start from.
    fresh_rho: Vec<f32>,
    exposed_rho: Vec<f32>,
    /// Scratch of [`Self::update_interface_list`]: the joining cells, and the merged list.
    joined: Vec<u32>,
    merged: Vec<u32>,
    /// Excess mass of converted cells, parallel to the conversion lists.
    excess: Vec<(u32, f32)>,
    /// Stranded cells that held more than (1 + κ)ρ, with what they held beyond ρ.
    surplus: Vec<(u32, f32)>,
    pub(super) lost: f64,
    pub(super) redistributed: f64,
    /// Excess of this step with no interface neighbour (spread after the conversions).
    stray: f64,
    pub(super) conversions: u64,
}

/// Neighbourhood classes of interface cells (Thürey 2007), in the flag id.
pub(super) const STANDARD: u8 = 0;
/// No fluid neighbour (a film or droplet): gives mass, takes none.
pub(super) const NO_FLUID: u8 = 1;
/// No gas neighbour (enclosed): takes mass, gives none.
pub(super) const NO_GAS: u8 = 2;
/// Added to [`NO_FLUID`] when the cell also has a gas neighbour: it may not
/// fill (a droplet or film cell, "stranded").
pub(super) const STRANDED: u8 = 4;
/// The class bits the mass exchange reads.
pub(super) const CLASS: u8 = 3;

/// The neighbourhood class of an interface cell from the kinds its survey saw.
#[inline(always)]
pub(super) fn class_of(seen: u8) -> u8 {
    match (seen & FLUID_NB != 0, seen & GAS_NB != 0) {
        (false, true) => NO_FLUID | STRANDED,
        (false, false) => NO_FLUID,
        (true, false) => NO_GAS,
        (true, true) => STANDARD,
    }
}

/// The state a cell starts in.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Phase {
    Liquid,
    Gas,
}

impl FreeSurface {
    /// Mark interior open cells liquid or gas by `phase(x, y, z)` (0-based
    /// interior coordinates); liquid cells with a gas neighbour become full
    /// interface cells (`φ = 1`), so the initial volume is the count of liquid
    /// cells. Call before the lattice is initialised.
    pub fn new(lattice: &mut Lattice, config: FreeSurfaceConfig, phase: impl Fn(usize, usize, usize) -> Phase) -> Self {
        let d = lattice.dims;
        let n = d.padded_cells();
        let mut fs = Self {
            config,
            mass: AlignedBuf::zeroed(n),
            phi: AlignedBuf::zeroed(n),
            interface: Vec::new(),
            seen: Vec::new(),
            deferred: Vec::new(),
            filled: Vec::new(),
            emptied: Vec::new(),
            fresh: Vec::new(),
            exposed: Vec::new(),
            fresh_rho: Vec::new(),
            exposed_rho: Vec::new(),
            joined: Vec::new(),
            merged: Vec::new(),
            excess: Vec::new(),
            surplus: Vec::new(),
            lost: 0.0,
            redistributed: 0.0,
            stray: 0.0,
            conversions: 0,
        };
        for z in 0..d.nz {
            for y in 0..d.ny {
                for x in 0..d.nx {
                    let idx = d.interior(x, y, z);
                    if cell::is_open(lattice.kind(idx)) {
                        lattice.flags[idx] = match phase(x, y, z) {
                            Phase::Liquid => cell::FLUID,
                            Phase::Gas => cell::GAS,
                        };
                    }
                }
            }
        }
        // The mouth of an inflow into gas starts wet: its gas neighbours are liquid, so the
        // inflow has cells to feed (a gas cell would never receive what it emits).
        let mouth: Vec<usize> = (0..n)
            .filter(|&i| {
                lattice.kind(i) == cell::GAS
                    && d.is_interior(d.coords(i))
                    && (1..Q).any(|k| resolve(lattice, lattice.neighbour(i, k)).1 == cell::INFLOW)
            })
            .collect();
        for idx in mouth {
            lattice.flags[idx] = cell::FLUID;
        }
        let liquid: Vec<usize> = (0..n).filter(|&i| lattice.kind(i) == cell::FLUID).collect();
        for idx in liquid {
            if (1..Q).any(|i| resolve(lattice, lattice.neighbour(idx, i)).1 == cell::GAS) {
                lattice.flags[idx] = cell::INTERFACE;
            }
            fs.phi.as_mut_slice()[idx] = 1.0;
            fs.mass.as_mut_slice()[idx] = 1.0;
        }
        fs.collect_interface(lattice);
        fs
    }

    /// Set the mass of liquid cells to their density after the lattice was
    /// initialised (interface cells start full).
    pub fn sync_mass(&mut self, lattice: &Lattice, odd: bool) {
        let n = lattice.dims.padded_cells();
        for idx in 0..n {
            if cell::is_liquid(lattice.kind(idx)) {
                let rho = density(lattice, odd, idx);
                self.mass.as_mut_slice()[idx] = rho;
                self.phi.as_mut_slice()[idx] = 1.0;
            }
        }
    }

    /// Bytes held by the free-surface arrays.
    pub fn bytes(&self) -> usize {
        self.mass.bytes() + self.phi.bytes()
    }

    /// Fill fraction of a padded cell (1 fluid, 0 gas, m/ρ interface).
    pub fn fill(&self, lattice: &Lattice, idx: usize) -> f32 {
        phi_of(lattice, self.phi.as_slice(), idx)
    }

    /// Mass of a padded cell (ρ for fluid cells is not stored; see [`total_mass`](Self::total_mass)).
    pub fn mass(&self, idx: usize) -> f32 {
        self.mass.as_slice()[idx]
    }

    /// Cells whose type changed in the last [`advance`](Self::advance) that
    /// returned true (filled, emptied, and the cells that joined the surface).
    pub fn changed(&self) -> impl Iterator<Item = u32> + '_ {
        self.filled
            .iter()
            .chain(&self.emptied)
            .chain(&self.fresh)
            .chain(&self.exposed)
            .copied()
    }

    /// Number of interface cells.
    pub fn interface_cells(&self) -> usize {
        self.interface.len()
    }

    /// The interface cells' lattice indices, in memory order.
    pub fn interface_list(&self) -> &[u32] {
        &self.interface
    }

    /// Excess mass that found no interface neighbour and was spread over
    /// the whole surface instead, summed (by magnitude) over the run.
    pub fn redistributed_mass(&self) -> f64 {
        self.redistributed
    }

    /// Mass lost by the passes: zero unless a step had excess but no
    /// interface cell at all to spread it over.
    pub fn lost_mass(&self) -> f64 {
        self.lost
    }

    /// Cell conversions (filled + emptied) so far.
    pub fn conversions(&self) -> u64 {
        self.conversions
    }

    /// Liquid mass: ρ of fluid cells plus m of interface cells, plus what the
    /// last sweep moved between interface cells and their fluid-like
    /// neighbours, which the fluid cells' ρ already holds but the interface
    /// cells' m receives only in the next mass exchange (pass 1). With that
    /// in-flight part the sum is conserved exactly (to rounding) from step to
    /// step, also while the liquid moves; without it, it swings by the net
    /// flux through the surface in one step.
    pub fn total_mass(&self, lattice: &Lattice, odd: bool) -> f64 {
        let n = lattice.dims.padded_cells();
        let df = lattice.raw();
        let mut m = 0.0f64;
        for idx in 0..n {
            match lattice.kind(idx) {
                cell::FLUID if lattice.dims.is_interior(lattice.dims.coords(idx)) => {
                    m += density(lattice, odd, idx) as f64
                }
                cell::INTERFACE => {
                    m += self.mass.as_slice()[idx] as f64;
                    // pass 1's fluid-like terms: in f_ī(x) from n = x + c_i, out f_i(n)
                    for i in 1..Q {
                        let (nb, k) = resolve(lattice, lattice.neighbour(idx, i));
                        if matches!(k, cell::FLUID | cell::INFLOW | cell::OUTFLOW) {
                            m += (df[lattice.pre_slot(odd, idx, OPP[i])] - df[lattice.pre_slot(odd, nb, i)]) as f64;
                        }
                    }
                }
                _ => {}
            }
        }
        m
    }

    /// Run the surface passes on the complete state at a step of parity
    /// `odd`, before the sweep. Returns true when cells changed type (the
    /// sweep's runs must then be rebuilt). `force`: the per-cell force field,
    /// when the lattice has one (joining cells take their neighbours' mean).
    pub fn advance(&mut self, lattice: &mut Lattice, force: Option<[&mut [f32]; 3]>, odd: bool, par: &Par) -> bool {
        self.exchange_and_reconstruct(lattice, odd, par);
        self.find_conversions(lattice);
        if self.filled.is_empty() && self.emptied.is_empty() {
            // no cell joins the surface in this step: the joining lists of the
            // last step with conversions must not reach `update_fill` (it would
            // give those cells their fill from that step's density again)
            self.fresh.clear();
            self.exposed.clear();
            self.share_surplus(lattice);
            self.spread_stray_excess(lattice);
            self.update_fill();
            return false;
        }
        self.convert(lattice, force, odd);
        self.share_excess(lattice);
        self.share_surplus(lattice);
        self.spread_stray_excess(lattice);
        self.update_fill();
        self.update_interface_list(lattice);
        true
    }

    /// 1.–2. Mass exchange and reconstruction. Both read the same populations
    /// of each interface cell and its neighbours, so one parallel pass over
    /// the interface cells ([`survey_cell`]) computes and applies the mass
    /// change and the rebuilt populations of each (each cell writes only its
    /// own mass and incoming slots, which no other cell's survey reads), and
    /// notes what the conversions need: density, neighbour kinds, verdict.
    fn exchange_and_reconstruct(&mut self, lattice: &mut Lattice, odd: bool, par: &Par) {
        let interface = &self.interface;
        let normal_reconstruction = self.config.normal_reconstruction;
        self.seen.resize(interface.len(), Seen::default());
        if normal_reconstruction {
            self.deferred.resize(interface.len(), Rebuilt::default());
        }
        let (dims, offsets, stride) = (lattice.dims, lattice.dims.offsets(), lattice.stride());
        let (df, flags) = lattice.split_mut();
        let surface = Surface::new(
            dims,
            offsets,
            stride,
            df,
            flags,
            self.phi.as_slice(),
            self.mass.as_mut_slice(),
            &mut self.deferred,
            self.config.kappa,
            normal_reconstruction,
        );
        // a few work items per thread however small the surface, so both threads share it
        let chunk = interface
            .len()
            .div_ceil(4 * par.thread_count())
            .clamp(MIN_CHUNK, MAX_CHUNK);
        let run = |first: usize, out: &mut [Seen]| {
            if odd {
                survey_chunk::<true>(&surface, interface, first, out);
            } else {
                survey_chunk::<false>(&surface, interface, first, out);
            }
        };
        par.for_each_chunk_mut_costed(&mut self.seen, chunk, SURVEY_NS, run);
        drop(surface);
        if normal_reconstruction {
            let df = lattice.raw_mut();
            let slot = |x: usize, i: usize| {
                if odd {
                    OPP[i] * stride + (x as isize + offsets[OPP[i]]) as usize
                } else {
                    i * stride + x
                }
            };
            for (&x, r) in self.interface.iter().zip(&self.deferred) {
                let mut m = r.mask;
                while m != 0 {
                    let i = m.trailing_zeros() as usize;
                    m &= m - 1;
                    df[slot(x as usize, i)] = r.values[i];
                }
            }
        }
    }

    /// The interface list after conversions: the old cells still interface,
    /// then the gas cells that joined and the fluid cells that were exposed.
    ///
    /// The list stays in memory order, so neighbouring interface cells share
    /// cache lines in every plane: the cells that stay keep their order, and
    /// the few that join are sorted and merged in (no full sort per step).
    fn update_interface_list(&mut self, lattice: &Lattice) {
        // (a cell the conversion pass let stay is still an interface cell: only
        // those that may have converted are looked up)
        let mut seen = self.seen.iter();
        self.interface.retain(|&x| {
            let s = seen.next().expect("one note per listed cell");
            let stays = s.code & CHECK == 0 && matches!(s.verdict(), Verdict::Stay | Verdict::Surplus);
            debug_assert!(!stays || lattice.kind(x as usize) == cell::INTERFACE);
            stays || lattice.kind(x as usize) == cell::INTERFACE
        });
        self.joined.clear();
        self.joined.extend_from_slice(&self.fresh);
        self.joined.extend_from_slice(&self.exposed);
        self.joined.sort_unstable();
        merge_sorted(&self.interface, &self.joined, &mut self.merged);
        std::mem::swap(&mut self.interface, &mut self.merged);
    }

    pub(super) fn collect_interface(&mut self, lattice: &Lattice) {
        self.interface.clear();
        let n = lattice.dims.padded_cells();
        self.interface
            .extend((0..n as u32).filter(|&i| lattice.kind(i as usize) == cell::INTERFACE));
    }

    /// Fill fractions after the passes: φ = m/ρ on interface cells, clamped
    /// to [0, 1] (only the neighbour weights and normals read φ; mass is
    /// tracked in `m`), with ρ the density after reconstruction, or the one a
    /// cell joined the surface with in this step. Runs before the interface
    /// list is updated, while it still matches the reconstruction.
    fn update_fill(&mut self) {
        let phi = self.phi.as_mut_slice();
        let mass = self.mass.as_slice();
        for (&x, s) in self.interface.iter().zip(&self.seen) {
            phi[x as usize] = (mass[x as usize] / s.rho).clamp(0.0, 1.0);
        }
        // cells that joined the surface in this step, with the densities they started from
        for (&x, &rho) in self
            .fresh
            .iter()
            .zip(&self.fresh_rho)
            .chain(self.exposed.iter().zip(&self.exposed_rho))
        {
            phi[x as usize] = (mass[x as usize] / rho).clamp(0.0, 1.0);
        }
    }
}

/// `out` = the sorted union of the sorted, disjoint lists `a` and `b`.
fn merge_sorted(a: &[u32], b: &[u32], out: &mut Vec<u32>) {
    out.clear();
    out.reserve(a.len() + b.len());
    let (mut i, mut j) = (0, 0);
    while i < a.len() && j < b.len() {
        if a[i] < b[j] {
            out.push(a[i]);
            i += 1;
        } else {
            out.push(b[j]);
            j += 1;
        }
    }
    out.extend_from_slice(&a[i..]);
    out.extend_from_slice(&b[j..]);
}

/// Passes 1–2 for the interface cells `first..first + out.len()` of the list.
fn survey_chunk<const ODD: bool>(surface: &Surface, interface: &[u32], first: usize, out: &mut [Seen]) {
    // sixteen cells at a time where the machine has AVX-512 (bit for bit the
    // cell-by-cell survey below), with the next group's lines fetched ahead
    #[cfg(target_arch = "x86_64")]
    if !surface.normal_reconstruction() && surface.cells() <= i32::MAX as usize && lanes::available() {
        let cells = &interface[first..first + out.len()];
        for (g, (group, notes)) in cells.chunks(LANES).zip(out.chunks_mut(LANES)).enumerate() {
            let ahead = first + (g + 1) * LANES;
            for &c in interface.get(ahead..interface.len().min(ahead + LANES)).unwrap_or(&[]) {
                prefetch_cell::<ODD>(surface, c as usize);
            }
            // SAFETY: AVX-512F is available (checked above), one note per cell
            unsafe { lanes::survey_lanes::<ODD>(surface, group, first + g * LANES, notes) };
        }
        return;
    }
    for (k, r) in out.iter_mut().enumerate() {
        // the cells are scattered over the surface: their populations are
        // fetched a few cells ahead, so the loads overlap
        if let Some(&ahead) = interface.get(first + k + PREFETCH_AHEAD) {
            prefetch_cell::<ODD>(surface, ahead as usize);
        }
        *r = survey_cell::<ODD>(surface, interface[first + k] as usize, first + k);
    }
}

/// Survey time per interface cell at one thread, for [`Par`]'s choice to
/// share it (the whole surface stage measured 77–130 ns per interface cell
/// in T-junctions of 4–31k interface cells).
const SURVEY_NS: u64 = 80;

/// Interface cells per parallel work item: at least (the hand-off costs a
/// few microseconds) ...
const MIN_CHUNK: usize = 128;
/// ... and at most.
const MAX_CHUNK: usize = 1024;

/// Density of a cell from its pre-collision populations.
#[inline]
fn density(lattice: &Lattice, odd: bool, idx: usize) -> f32 {
    let df = lattice.raw();
    1.0 + (0..Q).map(|i| df[lattice.pre_slot(odd, idx, i)]).sum::<f32>()
}

/// Density and velocity `j/ρ` of a cell from its pre-collision populations.
#[inline]
fn moments(lattice: &Lattice, odd: bool, idx: usize) -> (f32, [f32; 3]) {
    let df = lattice.raw();
    let g: [f32; Q] = core::array::from_fn(|i| df[lattice.pre_slot(odd, idx, i)]);
    let (rho, j) = density_momentum(&g);
    (rho, j.map(|v| v / rho))
}

#[cfg(test)]
impl FreeSurface {
    pub(crate) fn mass_mut(&mut self) -> &mut [f32] {
        self.mass.as_mut_slice()
    }
}

#[cfg(test)]
mod tests {
    use super::merge_sorted;
    use crate::lbm::lattice::cell;
    use crate::lbm::{Collision, Face, FreeSurfaceConfig, LbmConfig, LbmSolver, Phase};
    use crate::par::Par;

    /// An interface cell that would empty next to one that fills in the same
    /// step stays (it is part of the new surface), also when the two meet
    /// across a periodic face: the rule must look through the ghost to its
    /// image. Otherwise the emptied cell's fix-up turns the filled cell back
    /// into an interface cell that is listed twice.
    #[test]
    fn an_emptying_cell_next_to_a_filling_one_across_a_periodic_face_stays() {
        let (nx, ny) = (6usize, 3usize);
        let mut s = LbmSolver::new(LbmConfig {
            size: [nx, ny, 1],
            faces: [[Face::Periodic; 2], [Face::Wall; 2], [Face::Periodic; 2]],
            collision: Collision::bgk(0.6),
            body_force: [0.0; 3],
            force_field: false,
        })
        .unwrap();
        // y = 0 fluid, y = 1 the interface row, y = 2 gas
        s.enable_free_surface(FreeSurfaceConfig::default(), |_, y, _| {
            if y <= 1 {
                Phase::Liquid
            } else {
                Phase::Gas
            }
        });
        let d = s.dims();
        let (filling, emptying) = (d.interior(0, 1, 0), d.interior(nx - 1, 1, 0));
        {
            let (lattice, fs) = s.surface_parts().unwrap();
            assert_eq!(lattice.kind(filling), cell::INTERFACE);
            assert_eq!(lattice.kind(emptying), cell::INTERFACE);
            fs.mass_mut()[filling] = 2.0;
            fs.mass_mut()[emptying] = -1.0;
        }
        s.move_surface(&Par::Seq);
        let (lattice, fs) = s.surface_parts().unwrap();
        assert_eq!(lattice.kind(filling), cell::FLUID, "the full cell fills");
        assert_eq!(
            lattice.kind(emptying),
            cell::INTERFACE,
            "its neighbour across the face stays"
        );
        let list = fs.interface_list();
        assert!(list.windows(2).all(|w| w[0] < w[1]), "a cell listed twice: {list:?}");
        let flagged = (0..lattice.flags.len())
            .filter(|&i| lattice.kind(i) == cell::INTERFACE)
            .count();
        assert_eq!(list.len(), flagged);
    }

    #[test]
    fn merging_keeps_memory_order() {
        let mut out = Vec::new();
        merge_sorted(&[1, 4, 9, 10], &[0, 5, 11], &mut out);
        assert_eq!(out, [0, 1, 4, 5, 9, 10, 11]);
        merge_sorted(&[], &[3], &mut out);
        assert_eq!(out, [3]);
        merge_sorted(&[2, 7], &[], &mut out);
        assert_eq!(out, [2, 7]);
    }
}
