//! Passes 1–2 of the free surface for one interface cell ([`survey_cell`]):
//! mass exchange and reconstruction with their writes, and what the
//! conversion pass needs to know of the cell (its density, its neighbours'
//! kinds and its verdict), plus the prefetch that keeps the pass from waiting
//! on memory ([`prefetch_cell`]). The order of the passes stands in
//! [`super::free_surface`]. [`lanes`] does the same for 16 cells at once on
//! AVX-512 machines, bit for bit (the survey of the bench's dam break: 3.6–3.8
//! → 2.3–2.5 ms per step at 1 thread; ARCHITECTURE.md, "Free surface").
//!
//! The survey of a cell writes while other cells are surveyed in parallel,
//! and that is safe and deterministic because no interface cell reads what
//! another one writes: a cell `x` adds its own mass change to `m(x)` (no
//! survey reads `m`) and rebuilds only the populations `f_i(x)` whose source
//! `x − c_i` is gas; the only cell that reads `f_i(x)` besides `x` itself is
//! that source (as what it sent), and a gas cell is not surveyed. The
//! normal-based reconstruction also rebuilds populations coming from liquid
//! cells, which their surveys read, so with it the rebuilt populations are
//! kept ([`Rebuilt`]) and written after the pass.

use super::d3q19::{C, OPP, Q, W};
use super::free_surface::{class_of, CLASS, NO_FLUID, NO_GAS, STANDARD};
use super::lattice::{cell, Dims, Lattice};
use std::marker::PhantomData;

/// Run `$body` once per direction from `$from` on, with `$i` a constant
/// (`const $i: usize`), so the components of `c_i` are known when compiling:
/// the zero ones drop out and nothing branches on them.
macro_rules! each_direction {
    ($i:ident in 0 => $body:block) => {
        each_direction!(@ $i $body 0 1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16 17 18)
    };
    ($i:ident in 1 => $body:block) => {
        each_direction!(@ $i $body 1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16 17 18)
    };
    (@ $i:ident $body:block $($n:literal)*) => {
        $({
            const $i: usize = $n;
            $body
        })*
    };
}

#[cfg(target_arch = "x86_64")]
pub(super) mod lanes;

/// How many interface cells ahead [`prefetch_cell`] runs.
pub(super) const PREFETCH_AHEAD: usize = 6;

/// What the passes 1–2 read and write, with the populations and masses held
/// as pointers: parallel surveys write disjoint slots of them (see the
/// module docs). Holds the exclusive borrows of both for its lifetime.
pub(super) struct Surface<'a> {
    pub flags: &'a [u8],
    pub phi: &'a [f32],
    dims: Dims,
    offsets: [isize; Q],
    stride: usize,
    /// Cells whose whole neighbourhood lies in the padded box: `reach..cells − reach`.
    reach: usize,
    df: *mut f32,
    mass: *mut f32,
    /// Rebuilt populations per interface cell, written after the pass (only
    /// with the normal-based reconstruction; null otherwise).
    deferred: *mut Rebuilt,
    deferred_len: usize,
    kappa: f32,
    normal_reconstruction: bool,
    _borrows: PhantomData<(&'a mut [f32], &'a mut [Rebuilt])>,
}

// SAFETY: the pointers are only written at slots no other interface cell's
// survey reads or writes (module docs); everything else is read only.
unsafe impl Sync for Surface<'_> {}

impl<'a> Surface<'a> {
    /// `deferred` must hold one entry per interface cell with the
    /// normal-based reconstruction, and may be empty without it.
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        dims: Dims,
        offsets: [isize; Q],
        stride: usize,
        df: &'a mut [f32],
        flags: &'a [u8],
        phi: &'a [f32],
        mass: &'a mut [f32],
        deferred: &'a mut [Rebuilt],
        kappa: f32,
        normal_reconstruction: bool,
    ) -> Self {
        // every slot of a cell in the padded box lies inside the planes, and the
        // per-cell arrays cover the box: checked once here, not per load
        let cells = flags.len();
        assert!(stride >= cells && df.len() >= Q * stride && phi.len() == cells && mass.len() == cells);
        assert!(dims.padded_cells() == cells && offsets == dims.offsets());
        Self {
            reach: offsets.iter().map(|o| o.unsigned_abs()).max().unwrap_or(0),
            flags,
            phi,
            dims,
            offsets,
            stride,
            df: df.as_mut_ptr(),
            mass: mass.as_mut_ptr(),
            deferred_len: deferred.len(),
            deferred: if normal_reconstruction {
                deferred.as_mut_ptr()
            } else {
                std::ptr::null_mut()
            },
            kappa,
            normal_reconstruction,
            _borrows: PhantomData,
        }
    }

    /// True when the normal-based reconstruction is on.
    pub fn normal_reconstruction(&self) -> bool {
        self.normal_reconstruction
    }

    /// Cells of the padded box.
    pub fn cells(&self) -> usize {
        self.flags.len()
    }

    /// Slot of the pre-collision population `f_i` of cell `idx` ([`Lattice::pre_slot`]).
    #[inline(always)]
    fn slot<const ODD: bool>(&self, idx: usize, i: usize) -> usize {
        if ODD {
            OPP[i] * self.stride + (idx as isize + self.offsets[OPP[i]]) as usize
        } else {
            i * self.stride + idx
        }
    }

    /// # Safety
    /// `slot` of a cell in the padded box (see [`Self::new`]).
    #[inline(always)]
    unsafe fn read(&self, slot: usize) -> f32 {
        // SAFETY: in bounds (caller); no survey writes a slot another one reads (module docs)
        unsafe { self.df.add(slot).read() }
    }

    /// # Safety
    /// `n` in the padded box.
    #[inline(always)]
    unsafe fn flag(&self, n: usize) -> u8 {
        // SAFETY: in bounds (caller)
        unsafe { *self.flags.get_unchecked(n) }
    }

    /// # Safety
    /// `n` in the padded box.
    #[inline(always)]
    unsafe fn phi(&self, n: usize) -> f32 {
        // SAFETY: in bounds (caller)
        unsafe { *self.phi.get_unchecked(n) }
    }

    /// A neighbour's index and flag, looking through periodic ghosts to their
    /// image (an interior cell).
    ///
    /// # Safety
    /// `n` in the padded box.
    #[inline(always)]
    unsafe fn resolve(&self, n: usize) -> (usize, u8) {
        // SAFETY: in bounds (caller), and images are interior cells
        unsafe {
            let f = self.flag(n);
            if cell::kind(f) == cell::GHOST {
                let img = self.dims.periodic_image(self.dims.coords(n));
                (img, self.flag(img))
            } else {
                (n, f)
            }
        }
    }
}

/// Ask for the cache lines [`survey_cell`] will read for cell `x`: what it
/// received, what its neighbours hold of what it sent, and the flags and
/// fill fractions of its neighbourhood (a hint only: nothing is read, and
/// ghosts are fetched where they lie). Without it the pass waits on memory
/// for most of its time: interface cells lie scattered over the lattice.
#[inline(always)]
pub(super) fn prefetch_cell<const ODD: bool>(s: &Surface, x: usize) {
    #[cfg(target_arch = "x86_64")]
    {
        use core::arch::x86_64::{_mm_prefetch, _MM_HINT_T0};
        let flags = s.flags.as_ptr();
        let phi = s.phi.as_ptr();
        // SAFETY (all below): prefetching is a hint that never faults, whatever the address
        unsafe { _mm_prefetch(s.mass.wrapping_add(x).cast::<i8>(), _MM_HINT_T0) };
        each_direction!(I in 0 => {
            let n = (x as isize + s.offsets[I]) as usize;
            let received = s.slot::<ODD>(x, I);
            let sent = s.slot::<ODD>(n, I);
            unsafe {
                _mm_prefetch(s.df.wrapping_add(received).cast::<i8>(), _MM_HINT_T0);
                _mm_prefetch(s.df.wrapping_add(sent).cast::<i8>(), _MM_HINT_T0);
                // the x-neighbours share these lines: one per row of the neighbourhood
                if C[I][0] == 0 {
                    _mm_prefetch(flags.wrapping_add(n).cast::<i8>(), _MM_HINT_T0);
                    _mm_prefetch(phi.wrapping_add(n).cast::<i8>(), _MM_HINT_T0);
                }
            }
        });
    }
    #[cfg(not(target_arch = "x86_64"))]
    let _ = (s, x);
}

/// Populations of one interface cell rebuilt by the normal-based
/// reconstruction, written after the pass: which (`mask`), and their values.
#[derive(Clone, Copy, Debug, Default)]
pub(super) struct Rebuilt {
    pub mask: u32,
    pub values: [f32; Q],
}

/// What the later passes need of one surveyed interface cell: its density
/// after the rebuild and [`Seen::code`].
#[derive(Clone, Copy, Debug, Default)]
pub(super) struct Seen {
    pub rho: f32,
    /// Which kinds the cell has among its neighbours ([`FLUID_NB`],
    /// [`GAS_NB`], [`LIQUID_NB`]), its [`Verdict`] (bits [`VERDICT`]), and
    /// [`CHECK`], [`RECLASS`].
    pub code: u8,
}

/// [`Seen::code`]: a fluid (or inflow) neighbour.
pub(super) const FLUID_NB: u8 = 1;
/// [`Seen::code`]: a gas neighbour.
pub(super) const GAS_NB: u8 = 2;
/// [`Seen::code`]: a liquid (fluid, interface or inflow) neighbour.
pub(super) const LIQUID_NB: u8 = 4;
/// [`Seen::code`]: the bits of the verdict.
const VERDICT: u8 = 0x18;
/// [`Seen::code`]: a stranded cell with liquid neighbours, which empties when
/// they are all stranded too (asked after every class is set), else follows its verdict.
pub(super) const CHECK: u8 = 0x20;
/// [`Seen::code`]: the cell's neighbourhood class differs from the one in its flag.
pub(super) const RECLASS: u8 = 0x40;

/// What the conversion rules make of an interface cell, but for the rule
/// about stranded neighbourhoods ([`CHECK`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum Verdict {
    Stay,
    Fill,
    Empty,
    /// A stranded cell above (1 + κ)ρ: keeps ρ, passes the rest on.
    Surplus,
}

impl Seen {
    #[inline]
    pub fn verdict(self) -> Verdict {
        match (self.code & VERDICT) >> 3 {
            0 => Verdict::Stay,
            1 => Verdict::Fill,
            2 => Verdict::Empty,
            _ => Verdict::Surplus,
        }
    }
}

/// Passes 1–2 for interface cell `x`, the `k`-th of the interface list, at a
/// step of parity `ODD`: adds its mass change to `m(x)`, writes (or, with the
/// normal-based reconstruction, keeps) its rebuilt populations, and returns
/// what the conversions need.
///
/// The directions are constants ([`each_direction`]), the neighbour kinds
/// choose among computed values instead of branching, and the sums run in
/// direction order, as they always have: the results are those of the plain
/// loops bit for bit while the state is finite (the terms left out are
/// zeros, whose sign never reaches a sum that starts at +0).
#[inline(always)]
pub(super) fn survey_cell<const ODD: bool>(s: &Surface, x: usize, k: usize) -> Seen {
    // neighbours through ghosts with their flags, what x sent to each after
    // its last collision (f*_i(x) = f_i(x + c_i)), and what it received (f_i(x), from x − c_i)
    // (the one bounds check: x and all its neighbours lie in the padded box,
    // so do the images of ghosts, and all their slots lie in the planes)
    assert!(x >= s.reach && x + s.reach < s.flags.len());
    let mut nb = [(x, 0u8); Q];
    let mut sent = [0.0f32; Q];
    let mut received = [0.0f32; Q];
    // SAFETY (all of this function's unchecked reads): in bounds, see the assertion
    unsafe {
        nb[0].1 = s.flag(x);
        each_direction!(I in 1 => {
            nb[I] = s.resolve((x as isize + s.offsets[I]) as usize);
        });
        each_direction!(I in 0 => {
            sent[I] = s.read(s.slot::<ODD>(nb[I].0, I));
            received[I] = s.read(s.slot::<ODD>(x, I));
        });
    }
    // 1. mass exchange: across link i, in f_ī(x) (from n = x + c_i), out f_i(n),
    // weighted 1 for fluid-like neighbours, ½(φ(x) + φ(n)) for interface cells
    // (the class bits only: the stranded bit matters to the conversions, not here)
    let own_id = cell::id(nb[0].1) as u8;
    let own_class = own_id & CLASS;
    let phi_x = unsafe { s.phi(x) };
    let mut dm = 0.0f32;
    each_direction!(I in 1 => {
        let (n, f) = nb[I];
        let (inflow, outflow) = (received[OPP[I]], sent[I]);
        let class = cell::id(f) as u8 & CLASS;
        let exchange = if own_class == class {
            inflow - outflow
        } else if (own_class == STANDARD && class == NO_FLUID) || own_class == NO_GAS {
            inflow
        } else {
            -outflow
        };
        let interface = 0.5 * (phi_x + unsafe { s.phi(n) }) * exchange;
        let kind = cell::kind(f);
        // inflow and outflow cells exchange liquid like fluid cells
        let fluid_like = kind == cell::FLUID || kind == cell::INFLOW || kind == cell::OUTFLOW;
        dm += if fluid_like {
            inflow - outflow
        } else if kind == cell::INTERFACE {
            interface
        } else {
            0.0
        };
    });
    // 2. reconstruction at the velocity after the last collision
    let mut rho_out = 1.0f32;
    let mut j = [0.0f32; 3];
    each_direction!(I in 0 => {
        rho_out += sent[I];
        for a in 0..3 {
            match C[I][a] {
                1 => j[a] += sent[I],
                -1 => j[a] -= sent[I],
                _ => {}
            }
        }
    });
    let u = j.map(|v| v / rho_out);
    let usq = u[0] * u[0] + u[1] * u[1] + u[2] * u[2];
    // surface normal n = −∇φ (central differences), pointing into the gas
    let mut normal = [0.0f32; 3];
    if s.normal_reconstruction {
        for a in 0..3 {
            let (plus, minus) = (nb[2 * a + 1], nb[2 * a + 2]);
            normal[a] = 0.5 * (phi_of_flag(s.phi, minus) - phi_of_flag(s.phi, plus));
        }
    }
    let mut seen = 0u8;
    each_direction!(I in 1 => {
        let (n, f) = nb[I];
        let k = cell::kind(f);
        // An inflow cell feeds its neighbours like a fluid cell: a cell at the mouth of an inflow
        // into gas is neither stranded nor without liquid around it, so it fills instead of
        // emptying, and the inflow pours (an outflow only takes, and counts as neither).
        let fed = k == cell::FLUID || k == cell::INFLOW;
        // its own periodic image (a one-cell-thick periodic axis) is no neighbour
        seen |= u8::from(n != x)
            * ((u8::from(fed) * FLUID_NB)
                | (u8::from(k == cell::GAS) * GAS_NB)
                | (u8::from(fed || k == cell::INTERFACE) * LIQUID_NB));
    });
    let mut rebuilt = Rebuilt::default();
    let mut rho = 1.0f32 + received[0];
    each_direction!(I in 1 => {
        // f_i comes from the source x − c_i = the neighbour in direction ī
        let k = cell::kind(nb[OPP[I]].1);
        let towards_gas = s.normal_reconstruction
            && cell::is_liquid(k)
            && (0..3).map(|a| normal[a] * C[OPP[I]][a] as f32).sum::<f32>() > 0.0;
        let g = if k == cell::GAS || towards_gas {
            // f_i = f_eq_i + f_eq_ī − f*_ī (the weights cancel when shifted)
            let g = shifted_equilibrium_at_rest_density::<I>(u, usq)
                + shifted_equilibrium_at_rest_density::<{ OPP[I] }>(u, usq)
                - sent[OPP[I]];
            if s.normal_reconstruction {
                rebuilt.mask |= 1 << I;
                rebuilt.values[I] = g;
            } else {
                // SAFETY: in bounds; f_i(x) with a gas source is read by no other survey
                unsafe { s.df.add(s.slot::<ODD>(x, I)).write(g) };
            }
            g
        } else {
            received[I]
        };
        rho += g;
    });
    if s.normal_reconstruction {
        assert!(k < s.deferred_len);
        // SAFETY: in bounds; entry k belongs to this cell only
        unsafe { s.deferred.add(k).write(rebuilt) };
    }
    // SAFETY: in bounds; m(x) is written by this cell only and read by no survey
    let m = unsafe {
        let m = s.mass.add(x);
        m.write(m.read() + dm);
        m.read()
    };
    Seen {
        rho,
        code: seen | verdict_code(seen, m, rho, s.kappa) | (u8::from(class_of(seen) != own_id) * RECLASS),
    }
}

/// [`shifted_equilibrium`](super::boundary::shifted_equilibrium)`(I, 1, u)` with `usq = |u|²`, the same value
/// while `u` is finite: `c_I · u` sums only the non-zero components.
#[inline(always)]
fn shifted_equilibrium_at_rest_density<const I: usize>(u: [f32; 3], usq: f32) -> f32 {
    let mut cu: Option<f32> = None;
    for a in 0..3 {
        let c = match C[I][a] {
            1 => u[a],
            -1 => -u[a],
            _ => continue,
        };
        cu = Some(cu.map_or(c, |s| s + c));
    }
    let cu = cu.unwrap_or(0.0);
    0.0 + W[I] * (3.0 * cu + 4.5 * cu * cu - 1.5 * usq)
}

/// The conversion rules for a cell of mass `m` and density `rho` with the
/// neighbour kinds `seen` (pass 3, see [`super::free_surface`]), as bits of
/// [`Seen::code`].
#[inline(always)]
fn verdict_code(seen: u8, m: f32, rho: f32, kappa: f32) -> u8 {
    let (fluid_nb, gas_nb, liquid_nb) = (seen & FLUID_NB != 0, seen & GAS_NB != 0, seen & LIQUID_NB != 0);
    let stranded = gas_nb && !fluid_nb;
    let verdict = if !liquid_nb {
        Verdict::Empty
    } else if m > (1.0 + kappa) * rho {
        if stranded {
            Verdict::Surplus
        } else {
            Verdict::Fill
        }
    } else if m < -kappa * rho || (!fluid_nb && m < 0.1 * rho) {
        Verdict::Empty
    } else if !gas_nb && m > 0.9 * rho {
        Verdict::Fill
    } else {
        Verdict::Stay
    };
    ((verdict as u8) << 3) | (u8::from(liquid_nb && stranded) * CHECK)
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
    phi_of_flag(phi, (idx, lattice.flags[idx]))
}

/// φ of a cell `(index, flag)`.
#[inline(always)]
fn phi_of_flag(phi: &[f32], (idx, flag): (usize, u8)) -> f32 {
    match cell::kind(flag) {
        cell::FLUID => 1.0,
        cell::INTERFACE => phi[idx],
        _ => 0.0,
    }
}

#[cfg(test)]
mod tests {
    use super::shifted_equilibrium_at_rest_density as at_rest;
    use crate::lbm::boundary::shifted_equilibrium;

    /// The equilibrium the reconstruction uses is the general one at ρ = 1, bit for bit.
    #[test]
    fn equilibrium_at_rest_density_is_the_general_one() {
        let mut state = 0x2545_f491_u32;
        let mut next = || {
            state ^= state << 13;
            state ^= state >> 17;
            state ^= state << 5;
            (state as f32 / u32::MAX as f32 - 0.5) * 0.4
        };
        for n in 0..2000 {
            // with exact zeros among the components too
            let mut u = [next(), next(), next()];
            if n % 4 == 1 {
                u[n % 3] = 0.0;
            }
            if n % 8 == 3 {
                u = [0.0, -0.0, 0.0];
            }
            let usq = u[0] * u[0] + u[1] * u[1] + u[2] * u[2];
            let fast = [
                at_rest::<0>(u, usq),
                at_rest::<1>(u, usq),
                at_rest::<2>(u, usq),
                at_rest::<3>(u, usq),
                at_rest::<4>(u, usq),
                at_rest::<5>(u, usq),
                at_rest::<6>(u, usq),
                at_rest::<7>(u, usq),
                at_rest::<8>(u, usq),
                at_rest::<9>(u, usq),
                at_rest::<10>(u, usq),
                at_rest::<11>(u, usq),
                at_rest::<12>(u, usq),
                at_rest::<13>(u, usq),
                at_rest::<14>(u, usq),
                at_rest::<15>(u, usq),
                at_rest::<16>(u, usq),
                at_rest::<17>(u, usq),
                at_rest::<18>(u, usq),
            ];
            for (i, f) in fast.iter().enumerate() {
                assert_eq!(
                    f.to_bits(),
                    shifted_equilibrium(i, 1.0, u).to_bits(),
                    "i = {i}, u = {u:?}"
                );
            }
        }
    }
}
