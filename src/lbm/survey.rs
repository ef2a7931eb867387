//! Passes 1–2 of the free surface for one interface cell ([`survey_cell`]):
//! mass exchange and reconstruction, reading only, plus the prefetch that
//! keeps the pass from waiting on memory ([`prefetch_cell`]). The writes and
//! the order of the passes stand in [`super::free_surface`].

use super::boundary::shifted_equilibrium;
use super::d3q19::{C, OPP, Q};
use super::free_surface::{CLASS, NO_FLUID, NO_GAS, STANDARD};
use super::lattice::{cell, Lattice};

/// How many interface cells ahead [`prefetch_cell`] runs.
pub(super) const PREFETCH_AHEAD: usize = 6;

/// Ask for the cache lines [`survey_cell`] will read for cell `x`: what it
/// received, what its neighbours hold of what it sent, and the flags and
/// fill fractions of its neighbourhood (a hint only: nothing is read, and
/// ghosts are fetched where they lie). Without it the pass waits on memory
/// for most of its time: interface cells lie scattered over the lattice.
#[inline(always)]
pub(super) fn prefetch_cell(lattice: &Lattice, phi: &[f32], odd: bool, x: usize) {
    #[cfg(target_arch = "x86_64")]
    {
        use core::arch::x86_64::{_mm_prefetch, _MM_HINT_T0};
        let df = lattice.raw().as_ptr();
        let flags = lattice.flags.as_ptr();
        let phi = phi.as_ptr();
        for i in 0..Q {
            let n = lattice.neighbour(x, i);
            let received = lattice.pre_slot(odd, x, i);
            let sent = lattice.pre_slot(odd, n, i);
            // SAFETY: prefetching is a hint that never faults, whatever the address
            unsafe {
                _mm_prefetch(df.wrapping_add(received).cast::<i8>(), _MM_HINT_T0);
                _mm_prefetch(df.wrapping_add(sent).cast::<i8>(), _MM_HINT_T0);
                // the x-neighbours share these lines: one per row of the neighbourhood
                if C[i][0] == 0 {
                    _mm_prefetch(flags.wrapping_add(n).cast::<i8>(), _MM_HINT_T0);
                    _mm_prefetch(phi.wrapping_add(n).cast::<i8>(), _MM_HINT_T0);
                }
            }
        }
    }
    #[cfg(not(target_arch = "x86_64"))]
    let _ = (lattice, phi, odd, x);
}

/// What the surface passes 1–2 find for one interface cell: its mass change,
/// which incoming populations are rebuilt (`mask`) with their values, and the
/// cell's density after the rebuild.
#[derive(Clone, Copy, Debug, Default)]
pub(super) struct Rebuilt {
    pub dm: f32,
    pub rho: f32,
    pub mask: u32,
    /// Which kinds the cell has among its neighbours ([`FLUID_NB`], [`GAS_NB`], [`LIQUID_NB`]).
    pub neighbours: u8,
    pub values: [f32; Q],
}

/// [`Rebuilt::neighbours`]: a fluid neighbour.
pub(super) const FLUID_NB: u8 = 1;
/// [`Rebuilt::neighbours`]: a gas neighbour.
pub(super) const GAS_NB: u8 = 2;
/// [`Rebuilt::neighbours`]: a liquid (fluid, interface, inflow or outflow) neighbour.
pub(super) const LIQUID_NB: u8 = 4;

/// Passes 1–2 for interface cell `x`, reading only.
pub(super) fn survey_cell(lattice: &Lattice, phi: &[f32], odd: bool, x: usize, normal_reconstruction: bool) -> Rebuilt {
    let df = lattice.raw();
    // neighbours through ghosts, what x sent to each after its last collision
    // (f*_i(x) = f_i(x + c_i)), and what it received (f_i(x), from x − c_i)
    let mut nb = [(0usize, 0u8); Q];
    let mut sent = [0.0f32; Q];
    let mut received = [0.0f32; Q];
    for i in 0..Q {
        nb[i] = if i == 0 {
            (x, cell::INTERFACE)
        } else {
            resolve(lattice, lattice.neighbour(x, i))
        };
        sent[i] = df[lattice.pre_slot(odd, nb[i].0, i)];
        received[i] = df[lattice.pre_slot(odd, x, i)];
    }
    // 1. mass exchange: across link i, in f_ī(x) (from n = x + c_i), out f_i(n)
    // (the class bits only: the stranded bit matters to the conversions, not here)
    let own_class = cell::id(lattice.flags[x]) as u8 & CLASS;
    let mut dm = 0.0f32;
    for i in 1..Q {
        let (n, k) = nb[i];
        let (inflow, outflow) = (received[OPP[i]], sent[i]);
        dm += match k {
            // inflow and outflow cells exchange liquid like fluid cells
            cell::FLUID | cell::INFLOW | cell::OUTFLOW => inflow - outflow,
            cell::INTERFACE => {
                let exchange = match (own_class, cell::id(lattice.flags[n]) as u8 & CLASS) {
                    (a, b) if a == b => inflow - outflow,
                    (STANDARD, NO_FLUID) | (NO_GAS, _) => inflow,
                    _ => -outflow,
                };
                0.5 * (phi[x] + phi[n]) * exchange
            }
            _ => continue,
        };
    }
    // 2. reconstruction at the velocity after the last collision
    let mut rho_out = 1.0f32;
    let mut j = [0.0f32; 3];
    for i in 0..Q {
        rho_out += sent[i];
        for a in 0..3 {
            j[a] += C[i][a] as f32 * sent[i];
        }
    }
    let u = j.map(|v| v / rho_out);
    // surface normal n = −∇φ (central differences), pointing into the gas
    let mut normal = [0.0f32; 3];
    if normal_reconstruction {
        for a in 0..3 {
            let (plus, minus) = (nb[2 * a + 1].0, nb[2 * a + 2].0);
            normal[a] = 0.5 * (phi_of(lattice, phi, minus) - phi_of(lattice, phi, plus));
        }
    }
    let mut neighbours = 0u8;
    for &(n, k) in &nb[1..] {
        // its own periodic image (a one-cell-thick periodic axis) is no neighbour
        if n != x {
            neighbours |= (u8::from(k == cell::FLUID) * FLUID_NB)
                | (u8::from(k == cell::GAS) * GAS_NB)
                | (u8::from(cell::is_liquid(k)) * LIQUID_NB);
        }
    }
    let mut r = Rebuilt {
        dm,
        rho: 1.0,
        neighbours,
        ..Rebuilt::default()
    };
    for i in 0..Q {
        let mut g = received[i];
        if i > 0 {
            // f_i comes from the source x − c_i = the neighbour in direction ī
            let k = nb[OPP[i]].1;
            let towards_gas = normal_reconstruction
                && cell::is_liquid(k)
                && (0..3).map(|a| normal[a] * C[OPP[i]][a] as f32).sum::<f32>() > 0.0;
            if k == cell::GAS || towards_gas {
                // f_i = f_eq_i + f_eq_ī − f*_ī (the weights cancel when shifted)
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
pub(super) fn resolve(lattice: &Lattice, n: usize) -> (usize, u8) {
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
pub(super) fn phi_of(lattice: &Lattice, phi: &[f32], idx: usize) -> f32 {
    match lattice.kind(idx) {
        cell::FLUID => 1.0,
        cell::INTERFACE => phi[idx],
        _ => 0.0,
    }
}
