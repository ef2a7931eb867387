//! Passes 3–5 of the free surface ([`super`]): which interface cells fill
//! or empty, the fix-up around them, and where their excess mass goes.
//! The survey (passes 1–2, [`crate::lbm::survey`]) has already decided every
//! cell's verdict but one rule, so these passes work on short lists.

use super::{class_of, density, moments, shifted_equilibrium, FreeSurface, STRANDED};
use crate::lbm::d3q19::Q;
use crate::lbm::lattice::{cell, Lattice};
use crate::lbm::survey::{resolve, Verdict, CHECK, RECLASS};

/// True when every liquid neighbour of the stranded cell `x` is a stranded
/// interface cell (classes of this step), so no cell nearby may fill (an
/// inflow or outflow neighbour counts as liquid that is not stranded).
fn stranded_neighbourhood(lattice: &Lattice, x: usize) -> bool {
    (1..Q).all(|i| {
        let (n, k) = resolve(lattice, lattice.neighbour(x, i));
        match k {
            _ if n == x => true,
            cell::INTERFACE => cell::id(lattice.flags[n]) as u8 & STRANDED != 0,
            cell::FLUID | cell::INFLOW | cell::OUTFLOW => false,
            _ => true,
        }
    })
}

impl FreeSurface {
    /// 3. Interface cells that fill or empty, and the surplus of stranded
    /// cells, from the survey's notes ([`Seen`]: it applied every rule but one).
    /// First every interface cell gets its neighbourhood class of this step
    /// (kept in its flag id for the next mass exchange; written only where it
    /// changed), so the second loop can ask whether a stranded cell's liquid
    /// neighbours are stranded too, then the notes are walked in list order.
    pub(super) fn find_conversions(&mut self, lattice: &mut Lattice) {
        self.filled.clear();
        self.emptied.clear();
        self.surplus.clear();
        // (only the few cells whose neighbourhood changed get a new class)
        for (s, &x) in self.seen.iter().zip(&self.interface) {
            if s.code & RECLASS != 0 {
                lattice.flags[x as usize] = cell::make(cell::INTERFACE, class_of(s.code) as usize);
            }
        }
        let mass = self.mass.as_mut_slice();
        // The rules, in the order they apply (the survey tested all but the second):
        // - a cell without liquid neighbours empties whatever its mass. A one-cell
        //   droplet goes to the surface as stray excess, counted in
        //   `redistributed_mass`. Were it allowed to fill when m > (1+κ)ρ, its gas
        //   neighbours would join as empty interface cells, empty again and hand
        //   their mass back: a three-step cycle fluid → interface → isolated
        //   interface in which the droplet never empties and gains speed every
        //   cycle until the run diverges (it stopped the large dam break at step 2600);
        // - a droplet or film of stranded cells only (gas, no fluid, and the same for
        //   every liquid neighbour) empties: it cannot fill, so it can never move, yet
        //   it keeps its momentum (the rebuilt populations return what it sent to the
        //   gas) and gains more from gravity and from the flow that runs into it (the
        //   large dam break diverged in such a pair);
        // - above (1+κ)ρ a cell fills, but a stranded one does not: its gas
        //   neighbours would join empty and the same cycle would start; what it holds
        //   beyond ρ goes to the neighbours that may fill, so it never hoards liquid
        //   that has no density (such cells held up to 14ρ);
        // - below −κρ a cell empties;
        // - Thürey's neighbourhood rules: a cell with no fluid neighbour and little
        //   mass (< 0.1ρ: a thin film, a stray droplet) empties, one with no gas
        //   neighbour and nearly full (> 0.9ρ) fills. Without them an isolated cell
        //   keeps gaining speed from gravity: it exchanges no mass, so nothing moves
        //   it and nothing stops it.
        for (s, &x) in self.seen.iter().zip(&self.interface) {
            if s.code & CHECK != 0 && stranded_neighbourhood(lattice, x as usize) {
                self.emptied.push(x);
                continue;
            }
            match s.verdict() {
                Verdict::Stay => {}
                Verdict::Fill => self.filled.push(x),
                Verdict::Empty => self.emptied.push(x),
                Verdict::Surplus => {
                    self.surplus.push((x, mass[x as usize] - s.rho));
                    mass[x as usize] = s.rho;
                }
            }
        }
    }

    /// 4. Flag changes with their fix-ups, recording each converted cell's excess mass.
    ///
    /// With a per-cell force field (`force`, scenes with control), a gas cell
    /// that joins the surface also takes the mean force of its liquid
    /// neighbours, as the paper authors' solver did between control updates:
    /// otherwise it would keep whatever its slot held (gravity, or a force of
    /// an update when it was last liquid) until the next update, and inside
    /// an attraction zone with gravity faded it would fall.
    pub(super) fn convert(&mut self, lattice: &mut Lattice, mut force: Option<[&mut [f32]; 3]>, odd: bool) {
        self.excess.clear();
        self.fresh.clear();
        self.fresh_rho.clear();
        self.exposed.clear();
        self.exposed_rho.clear();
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
        // (a neighbour across a periodic face is seen through its image: the
        // ghost's flag is never the filled mark)
        let just_filled = cell::make(cell::FLUID, 1);
        self.emptied.retain(|&x| {
            !(1..Q).any(|i| {
                let (n, _) = resolve(lattice, lattice.neighbour(x as usize, i));
                lattice.flags[n] == just_filled
            })
        });
        for &x in &self.filled {
            lattice.flags[x as usize] = cell::FLUID;
        }
        self.conversions += (self.filled.len() + self.emptied.len()) as u64;
        // new interface cells start at equilibrium with their liquid neighbours' mean (ρ, u), and no mass
        for &n in &self.fresh {
            let n = n as usize;
            let (mut rho, mut u, mut f, mut count) = (0.0f32, [0.0f32; 3], [0.0f32; 3], 0);
            for i in 1..Q {
                let (m, k) = resolve(lattice, lattice.neighbour(n, i));
                if cell::is_liquid(k) {
                    let (r, v) = moments(lattice, odd, m);
                    rho += r;
                    u = [u[0] + v[0], u[1] + v[1], u[2] + v[2]];
                    if let Some(planes) = &force {
                        f = [0, 1, 2].map(|a| f[a] + planes[a][m]);
                    }
                    count += 1;
                }
            }
            let (rho, u) = if count > 0 {
                if let Some(planes) = &mut force {
                    for (plane, fa) in planes.iter_mut().zip(f) {
                        plane[n] = fa / count as f32;
                    }
                }
                (rho / count as f32, u.map(|v| v / count as f32))
            } else {
                (1.0, [0.0; 3])
            };
            for i in 0..Q {
                let slot = lattice.pre_slot(odd, n, i);
                lattice.raw_mut()[slot] = shifted_equilibrium(i, rho, u);
            }
            self.mass.as_mut_slice()[n] = 0.0;
            self.fresh_rho.push(rho);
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
                    let rho = density(lattice, odd, n);
                    self.mass.as_mut_slice()[n] = rho;
                    self.exposed.push(n as u32);
                    self.exposed_rho.push(rho);
                }
            }
        }
    }

    /// 5. Share each converted cell's excess mass among its interface neighbours.
    pub(super) fn share_excess(&mut self, lattice: &Lattice) {
        let mass = self.mass.as_mut_slice();
        for &(x, ex) in &self.excess {
            if !share_among_neighbours(lattice, mass, x as usize, ex, |_, k| k == cell::INTERFACE) {
                self.stray += ex as f64;
            }
        }
    }

    /// The surplus of stranded cells (what they held beyond ρ), shared
    /// equally among their interface neighbours that are not stranded (which
    /// may fill); with none, it is stray excess.
    pub(super) fn share_surplus(&mut self, lattice: &Lattice) {
        let mass = self.mass.as_mut_slice();
        for &(x, ex) in &self.surplus {
            let may_fill = |n: usize, k: u8| {
                k == cell::INTERFACE && n != x as usize && cell::id(lattice.flags[n]) as u8 & STRANDED == 0
            };
            if !share_among_neighbours(lattice, mass, x as usize, ex, may_fill) {
                self.stray += ex as f64;
            }
        }
    }

    /// Excess that found no interface neighbour, spread evenly over the
    /// interface cells that stay interface through this step's conversions.
    pub(super) fn spread_stray_excess(&mut self, lattice: &Lattice) {
        if self.stray == 0.0 {
            return;
        }
        let stays = |x: &&u32| lattice.kind(**x as usize) == cell::INTERFACE;
        let n = self.interface.iter().filter(stays).count();
        if n == 0 {
            self.lost += self.stray;
        } else {
            let share = (self.stray / n as f64) as f32;
            let mass = self.mass.as_mut_slice();
            for &x in self.interface.iter().filter(stays) {
                mass[x as usize] += share;
            }
            self.redistributed += self.stray.abs();
        }
        self.stray = 0.0;
    }
}

/// Add `ex` in equal shares to the neighbours of `x` (through periodic
/// ghosts) for which `takes(index, kind)` holds; false when there is none.
fn share_among_neighbours(
    lattice: &Lattice,
    mass: &mut [f32],
    x: usize,
    ex: f32,
    takes: impl Fn(usize, u8) -> bool,
) -> bool {
    let mut targets = [0usize; Q];
    let mut count = 0;
    for i in 1..Q {
        let (n, k) = resolve(lattice, lattice.neighbour(x, i));
        if takes(n, k) {
            targets[count] = n;
            count += 1;
        }
    }
    if count == 0 {
        return false;
    }
    let share = ex / count as f32;
    for &t in &targets[..count] {
        mass[t] += share;
    }
    true
}
