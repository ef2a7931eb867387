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
//!    and walls);
//! 2. **reconstruction** — the populations an interface cell would receive
//!    from gas are rebuilt as `f_i = f_eq_i(ρ_A, u) + f_eq_ī(ρ_A, u) − f*_ī(x)`
//!    at atmospheric density ρ_A = 1, with `u` the cell's velocity after its
//!    last collision (from all it sent out); optionally also those arriving
//!    from the gas side of the surface normal `n = −∇φ` (`n · c_ī > 0`, see
//!    [`FreeSurfaceConfig::normal_reconstruction`]);
//! 3. **conversions** — interface cells with `m > (1 + κ) ρ` fill, those with
//!    `m < −κ ρ` empty; an emptying cell next to a filling one stays;
//! 4. **fix-up** — gas neighbours of filled cells become interface cells
//!    initialised with `f_eq` of the neighbours' mean `(ρ, u)` and no mass;
//!    fluid neighbours of emptied cells become interface cells with `m = ρ`, so
//!    no gas cell ever touches a fluid cell;
//! 5. **excess mass** — what a converted cell holds beyond its new state
//!    (`m − ρ` when filled, `m` when emptied) is shared equally among its
//!    interface neighbours. Mass is conserved exactly by these passes; only
//!    excess with no interface neighbour to go to is counted as lost
//!    ([`FreeSurface::lost_mass`]).
//!
//! Gas cells keep their slots in the boundary lists, so walls, ghosts and
//! inflows stay valid as the surface moves; the fluid runs of the sweep are
//! rebuilt after each conversion. The arrays of this module (mass, φ: 8 B per
//! cell) exist only in scenes with a free surface.

use super::boundary::shifted_equilibrium;
use super::d3q19::{C, OPP, Q};
use super::lattice::{cell, Lattice};
use crate::mem::AlignedBuf;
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
}

impl Default for FreeSurfaceConfig {
    fn default() -> Self {
        Self {
            kappa: 1e-2,
            normal_reconstruction: false,
        }
    }
}

/// Mass, fill fraction and the work lists of the surface passes.
pub struct FreeSurface {
    config: FreeSurfaceConfig,
    mass: AlignedBuf,
    phi: AlignedBuf,
    /// Interface cells (padded indices).
    interface: Vec<u32>,
    /// Per interface cell: its mass change in this step.
    dm: Vec<f32>,
    /// Per interface cell: rebuilt populations and the density after them.
    recon: Vec<Rebuilt>,
    filled: Vec<u32>,
    emptied: Vec<u32>,
    /// Gas cells turning into interface cells in this step.
    fresh: Vec<u32>,
    /// Fluid cells turning into interface cells in this step.
    exposed: Vec<u32>,
    /// Excess mass of converted cells, parallel to the conversion lists.
    excess: Vec<(u32, f32)>,
    lost: f64,
    conversions: u64,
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
            dm: Vec::new(),
            recon: Vec::new(),
            filled: Vec::new(),
            emptied: Vec::new(),
            fresh: Vec::new(),
            exposed: Vec::new(),
            excess: Vec::new(),
            lost: 0.0,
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

    /// Number of interface cells.
    pub fn interface_cells(&self) -> usize {
        self.interface.len()
    }

    /// Excess mass that found no interface neighbour, summed over the run.
    pub fn lost_mass(&self) -> f64 {
        self.lost
    }

    /// Cell conversions (filled + emptied) so far.
    pub fn conversions(&self) -> u64 {
        self.conversions
    }

    /// Liquid mass: ρ of fluid cells plus m of interface cells.
    pub fn total_mass(&self, lattice: &Lattice, odd: bool) -> f64 {
        let n = lattice.dims.padded_cells();
        let mut m = 0.0f64;
        for idx in 0..n {
            match lattice.kind(idx) {
                cell::FLUID if lattice.dims.is_interior(lattice.dims.coords(idx)) => {
                    m += density(lattice, odd, idx) as f64
                }
                cell::INTERFACE => m += self.mass.as_slice()[idx] as f64,
                _ => {}
            }
        }
        m
    }

    /// Run the surface passes on the complete state at a step of parity
    /// `odd`, before the sweep. Returns true when cells changed type (the
    /// sweep's runs must then be rebuilt).
    pub fn advance(&mut self, lattice: &mut Lattice, odd: bool, par: &Par) -> bool {
        self.exchange_mass(lattice, odd, par);
        self.reconstruct(lattice, odd, par);
        self.find_conversions(lattice);
        if self.filled.is_empty() && self.emptied.is_empty() {
            self.update_fill(lattice, odd, true);
            return false;
        }
        self.convert(lattice, odd);
        self.share_excess(lattice);
        self.update_interface_list(lattice);
        self.update_fill(lattice, odd, false);
        true
    }

    /// 1. Mass exchange across the links of every interface cell.
    fn exchange_mass(&mut self, lattice: &Lattice, odd: bool, par: &Par) {
        let phi = self.phi.as_slice();
        let interface = &self.interface;
        self.dm.resize(interface.len(), 0.0);
        par.for_each_chunk_mut(&mut self.dm, CHUNK, |first, dm| {
            let df = lattice.raw();
            for (k, out) in dm.iter_mut().enumerate() {
                let x = interface[first + k] as usize;
                let mut sum = 0.0f32;
                for i in 1..Q {
                    let (n, kind) = resolve(lattice, lattice.neighbour(x, i));
                    let weight = match kind {
                        cell::FLUID => 1.0,
                        cell::INTERFACE => 0.5 * (phi[x] + phi[n]),
                        _ => continue,
                    };
                    // in: f_ī(x), sent by n; out: f_i(n), sent by x
                    sum += weight * (df[lattice.pre_slot(odd, x, OPP[i])] - df[lattice.pre_slot(odd, n, i)]);
                }
                *out = sum;
            }
        });
        let mass = self.mass.as_mut_slice();
        for (&x, &dm) in self.interface.iter().zip(&self.dm) {
            mass[x as usize] += dm;
        }
    }

    /// 2. Rebuild the populations an interface cell receives from the gas side.
    fn reconstruct(&mut self, lattice: &mut Lattice, odd: bool, par: &Par) {
        let phi = self.phi.as_slice();
        let interface = &self.interface;
        let normal_reconstruction = self.config.normal_reconstruction;
        self.recon.resize(interface.len(), Rebuilt::default());
        let (stride, offsets) = (lattice.stride(), lattice.dims.offsets());
        let view: &Lattice = lattice;
        par.for_each_chunk_mut(&mut self.recon, CHUNK, |first, out| {
            for (k, r) in out.iter_mut().enumerate() {
                *r = rebuild_cell(view, phi, odd, interface[first + k] as usize, normal_reconstruction);
            }
        });
        // each interface cell writes only its own incoming slots
        let df = lattice.raw_mut();
        let view_slots = |x: usize, i: usize| {
            if odd {
                OPP[i] * stride + (x as isize + offsets[OPP[i]]) as usize
            } else {
                i * stride + x
            }
        };
        for (&x, r) in self.interface.iter().zip(&self.recon) {
            let mut m = r.mask;
            while m != 0 {
                let i = m.trailing_zeros() as usize;
                m &= m - 1;
                df[view_slots(x as usize, i)] = r.values[i];
            }
        }
    }

    /// 3. Interface cells that fill or empty.
    fn find_conversions(&mut self, lattice: &Lattice) {
        self.filled.clear();
        self.emptied.clear();
        let kappa = self.config.kappa;
        let mass = self.mass.as_slice();
        for (k, &x) in self.interface.iter().enumerate() {
            let rho = self.recon[k].rho;
            let m = mass[x as usize];
            if m > (1.0 + kappa) * rho {
                self.filled.push(x);
            } else if m < -kappa * rho {
                self.emptied.push(x);
            } else {
                // an interface cell with no liquid left around it is a stray droplet: empty it
                let lonely = (1..Q).all(|i| !cell::is_liquid(resolve(lattice, lattice.neighbour(x as usize, i)).1));
                if lonely {
                    self.emptied.push(x);
                }
            }
        }
    }

    /// 4. Flag changes with their fix-ups, recording each converted cell's excess mass.
    fn convert(&mut self, lattice: &mut Lattice, odd: bool) {
        self.excess.clear();
        self.fresh.clear();
        self.exposed.clear();
        // filled cells become fluid
        for &x in &self.filled {
            let x = x as usize;
            let rho = density(lattice, odd, x);
            self.excess.push((x as u32, self.mass.as_slice()[x] - rho));
            self.mass.as_mut_slice()[x] = rho;
            // marked (id 1) as filled in this step until the fix-ups are done
            lattice.flags[x] = cell::make(cell::FLUID, 1);
        }
        // their gas neighbours will become interface cells (marked, still gas, while their state is averaged)
        for &x in &self.filled {
            for i in 1..Q {
                let (n, k) = resolve(lattice, lattice.neighbour(x as usize, i));
                if k == cell::GAS && lattice.flags[n] == cell::GAS {
                    lattice.flags[n] = cell::make(cell::GAS, 1);
                    self.fresh.push(n as u32);
                }
            }
        }
        // an emptying cell next to a cell filled in this step stays: it is part of the new surface
        let flags = &lattice.flags;
        let just_filled = cell::make(cell::FLUID, 1);
        self.emptied
            .retain(|&x| !(1..Q).any(|i| flags[lattice.neighbour(x as usize, i)] == just_filled));
        for &x in &self.filled {
            lattice.flags[x as usize] = cell::FLUID;
        }
        self.conversions += (self.filled.len() + self.emptied.len()) as u64;
        // new interface cells start at equilibrium with their liquid neighbours' mean (ρ, u), and no mass
        for &n in &self.fresh {
            let n = n as usize;
            let (mut rho, mut u, mut count) = (0.0f32, [0.0f32; 3], 0);
            for i in 1..Q {
                let (m, k) = resolve(lattice, lattice.neighbour(n, i));
                if cell::is_liquid(k) {
                    let (r, v) = moments(lattice, odd, m);
                    rho += r;
                    u = [u[0] + v[0], u[1] + v[1], u[2] + v[2]];
                    count += 1;
                }
            }
            let (rho, u) = if count > 0 {
                (rho / count as f32, u.map(|v| v / count as f32))
            } else {
                (1.0, [0.0; 3])
            };
            for i in 0..Q {
                let slot = lattice.pre_slot(odd, n, i);
                lattice.raw_mut()[slot] = shifted_equilibrium(i, rho, u);
            }
            self.mass.as_mut_slice()[n] = 0.0;
        }
        for &n in &self.fresh {
            lattice.flags[n as usize] = cell::INTERFACE;
        }
        // emptied cells become gas; their fluid neighbours become full interface cells
        for &x in &self.emptied {
            let x = x as usize;
            self.excess.push((x as u32, self.mass.as_slice()[x]));
            self.mass.as_mut_slice()[x] = 0.0;
            lattice.flags[x] = cell::GAS;
        }
        for &x in &self.emptied {
            for i in 1..Q {
                let (n, k) = resolve(lattice, lattice.neighbour(x as usize, i));
                if k == cell::FLUID {
                    lattice.flags[n] = cell::INTERFACE;
                    self.mass.as_mut_slice()[n] = density(lattice, odd, n);
                    self.exposed.push(n as u32);
                }
            }
        }
    }

    /// 5. Share each converted cell's excess mass among its interface neighbours.
    fn share_excess(&mut self, lattice: &Lattice) {
        let mass = self.mass.as_mut_slice();
        for &(x, ex) in &self.excess {
            let mut targets = [0usize; Q];
            let mut count = 0;
            for i in 1..Q {
                let n = lattice.neighbour(x as usize, i);
                let n = if lattice.kind(n) == cell::GHOST {
                    lattice.dims.periodic_image(lattice.dims.coords(n))
                } else {
                    n
                };
                if lattice.kind(n) == cell::INTERFACE {
                    targets[count] = n;
                    count += 1;
                }
            }
            if count == 0 {
                self.lost += ex as f64;
                continue;
            }
            let share = ex / count as f32;
            for &t in &targets[..count] {
                mass[t] += share;
            }
        }
    }

    /// The interface list after conversions: the old cells still interface,
    /// then the gas cells that joined and the fluid cells that were exposed.
    fn update_interface_list(&mut self, lattice: &Lattice) {
        self.interface.retain(|&x| lattice.kind(x as usize) == cell::INTERFACE);
        self.interface.extend_from_slice(&self.fresh);
        self.interface.extend_from_slice(&self.exposed);
    }

    fn collect_interface(&mut self, lattice: &Lattice) {
        self.interface.clear();
        let n = lattice.dims.padded_cells();
        self.interface
            .extend((0..n as u32).filter(|&i| lattice.kind(i as usize) == cell::INTERFACE));
    }

    /// Fill fractions after the passes: φ = m/ρ on interface cells, clamped
    /// to [0, 1] (only the neighbour weights and normals read φ; mass is
    /// tracked in `m`). `rho_known`: the densities of [`reconstruct`] are
    /// still those of the interface list.
    fn update_fill(&mut self, lattice: &Lattice, odd: bool, rho_known: bool) {
        let phi = self.phi.as_mut_slice();
        let mass = self.mass.as_slice();
        for (k, &x) in self.interface.iter().enumerate() {
            let x = x as usize;
            let rho = if rho_known {
                self.recon[k].rho
            } else {
                density(lattice, odd, x)
            };
            phi[x] = (mass[x] / rho).clamp(0.0, 1.0);
        }
    }
}

/// Interface cells per parallel work item.
const CHUNK: usize = 1024;

/// The reconstruction of one interface cell: which incoming populations are
/// rebuilt (`mask`), their values, and the cell's density after them.
#[derive(Clone, Copy, Debug, Default)]
struct Rebuilt {
    rho: f32,
    mask: u32,
    values: [f32; Q],
}

/// Reconstruction of interface cell `x` (pass 2), reading only.
fn rebuild_cell(lattice: &Lattice, phi: &[f32], odd: bool, x: usize, normal_reconstruction: bool) -> Rebuilt {
    let df = lattice.raw();
    // surface normal n = −∇φ (central differences), pointing into the gas
    let mut normal = [0.0f32; 3];
    if normal_reconstruction {
        for a in 0..3 {
            let plus = resolve(lattice, lattice.neighbour(x, 2 * a + 1)).0;
            let minus = resolve(lattice, lattice.neighbour(x, 2 * a + 2)).0;
            normal[a] = 0.5 * (phi_of(lattice, phi, minus) - phi_of(lattice, phi, plus));
        }
    }
    // the cell's velocity after its last collision, from all it sent out: f*_i(x) = f_i(x + c_i)
    let mut rho_out = 1.0f32;
    let mut j = [0.0f32; 3];
    let mut sent = [0.0f32; Q];
    for i in 0..Q {
        let n = resolve(lattice, lattice.neighbour(x, i)).0;
        sent[i] = df[lattice.pre_slot(odd, n, i)];
        rho_out += sent[i];
        for a in 0..3 {
            j[a] += C[i][a] as f32 * sent[i];
        }
    }
    let u = j.map(|v| v / rho_out);
    let mut r = Rebuilt {
        rho: 1.0,
        ..Rebuilt::default()
    };
    for i in 0..Q {
        let mut g = df[lattice.pre_slot(odd, x, i)];
        if i > 0 {
            let k = resolve(lattice, lattice.neighbour(x, OPP[i])).1;
            let towards_gas = normal_reconstruction
                && cell::is_liquid(k)
                && (0..3).map(|a| normal[a] * C[OPP[i]][a] as f32).sum::<f32>() > 0.0;
            if k == cell::GAS || towards_gas {
                // f_i = f_eq_i + f_eq_ī − f*_ī with f*_ī = sent[ī] (the weights cancel when shifted)
                g = shifted_equilibrium(i, 1.0, u) + shifted_equilibrium(OPP[i], 1.0, u) - sent[OPP[i]];
                r.mask |= 1 << i;
                r.values[i] = g;
            }
        }
        r.rho += g;
    }
    r
}

/// A neighbour's index and kind, looking through periodic ghosts to their image.
#[inline]
fn resolve(lattice: &Lattice, n: usize) -> (usize, u8) {
    let k = lattice.kind(n);
    if k == cell::GHOST {
        let img = lattice.dims.periodic_image(lattice.dims.coords(n));
        (img, lattice.kind(img))
    } else {
        (n, k)
    }
}

/// φ of a cell by kind (interface: stored value).
#[inline]
fn phi_of(lattice: &Lattice, phi: &[f32], idx: usize) -> f32 {
    match lattice.kind(idx) {
        cell::FLUID => 1.0,
        cell::INTERFACE => phi[idx],
        _ => 0.0,
    }
}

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
    let mut rho = 1.0f32;
    let mut j = [0.0f32; 3];
    for i in 0..Q {
        let g = df[lattice.pre_slot(odd, idx, i)];
        rho += g;
        for a in 0..3 {
            j[a] += C[i][a] as f32 * g;
        }
    }
    (rho, j.map(|v| v / rho))
}
