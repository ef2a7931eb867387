//! Passes 1–2 for 16 interface cells at once (AVX-512, [`survey_lanes`]):
//! the lanes are cells, the directions run one after the other as in
//! [`survey_cell`], so every lane performs the scalar cell's operations in
//! the scalar cell's order and the results are bit for bit its results
//! (tested against it in `tests` below, and through the free-surface tests).
//!
//! Why lanes of cells: the survey of one cell is ~19 short dependent sums
//! over values loaded from 57 scattered slots; done per cell it cost about
//! 120 ns per cell with every line already in L2 (half of its time in the
//! dam break), and the prefetches that fed it stalled on the core's fill
//! buffers. Sixteen cells share every instruction here: a direction costs
//! four gathers (what the cells received, what they sent, their neighbours'
//! flags and fill) and a dozen vector operations, and the gathers' loads,
//! whose addresses depend only on the cells' indices, are all in flight at
//! once.
//!
//! A lane falls back to [`survey_cell`] when its cell has a periodic ghost
//! among its neighbours (the scalar survey looks through it to the image) or
//! lies too near the ends of the box for the 4-byte flag gathers; the
//! normal-based reconstruction always takes the scalar path.

use super::super::d3q19::{C, OPP, Q, W};
use super::super::free_surface::{class_of, CLASS, NO_FLUID, NO_GAS, STANDARD};
use super::super::lattice::cell;
use super::{survey_cell, verdict_code, Seen, Surface, FLUID_NB, GAS_NB, LIQUID_NB, RECLASS};
use core::arch::x86_64::*;

/// Cells per group: the lanes of one vector.
pub(in crate::lbm) const LANES: usize = 16;

/// True when [`survey_lanes`] may run on this machine.
#[inline]
pub(in crate::lbm) fn available() -> bool {
    std::arch::is_x86_feature_detected!("avx512f")
}

/// Passes 1–2 for the interface cells `cells` (at most [`LANES`]), the
/// `first`-th on of the interface list, into `out` (one note per cell):
/// what [`survey_cell`] does for each, with the same writes and notes.
///
/// # Safety
/// AVX-512F must be available ([`available`]); `out.len() == cells.len() ≤ LANES`.
#[target_feature(enable = "avx512f")]
pub(in crate::lbm) unsafe fn survey_lanes<const ODD: bool>(s: &Surface, cells: &[u32], first: usize, out: &mut [Seen]) {
    let n = cells.len();
    assert!(n <= LANES && out.len() == n && !s.normal_reconstruction);
    let live: __mmask16 = if n == LANES { 0xFFFF } else { (1u16 << n) - 1 };
    let len = s.flags.len();
    let x = _mm512_maskz_loadu_epi32(live, cells.as_ptr().cast());
    // lanes whose whole neighbourhood (and 3 bytes past its last flag) lies in the box
    let lo = _mm512_set1_epi32(s.reach as i32);
    let hi = _mm512_set1_epi32(len.saturating_sub(s.reach + 4).min(i32::MAX as usize) as i32);
    let inside = _mm512_mask_cmpge_epi32_mask(live, x, lo) & _mm512_mask_cmple_epi32_mask(live, x, hi);
    let zero = _mm512_setzero_ps();
    let zi = _mm512_setzero_si512();
    let flags = s.flags.as_ptr().cast::<i32>();
    let phi = s.phi.as_ptr();
    let df = s.df.cast_const();
    let byte = _mm512_set1_epi32(0xFF);
    let nibble = _mm512_set1_epi32(0x0F);
    let kind_of = |f: __m512i| _mm512_and_epi32(f, nibble);
    let is = |k: __m512i, kind: u8| _mm512_cmpeq_epi32_mask(k, _mm512_set1_epi32(kind as i32));
    // neighbour flags (the kinds of the neighbourhood), the ghost test, and φ
    let own = _mm512_and_epi32(_mm512_mask_i32gather_epi32::<1>(zi, inside, x, flags), byte);
    let mut flag = [zi; Q];
    let mut phi_n = [zero; Q];
    let mut ghost: __mmask16 = 0;
    each_direction!(I in 1 => {
        let nb = _mm512_add_epi32(x, _mm512_set1_epi32(s.offsets[I] as i32));
        flag[I] = _mm512_and_epi32(_mm512_mask_i32gather_epi32::<1>(zi, inside, nb, flags), byte);
        phi_n[I] = _mm512_mask_i32gather_ps::<4>(zero, inside, nb, phi);
        ghost |= is(kind_of(flag[I]), cell::GHOST);
    });
    let valid = inside & !ghost;
    // what each cell received (f_i(x)) and sent (f*_i(x) = f_i(x + c_i)), from the
    // planes of the AA step: even, plane i at x and at x + c_i; odd, plane ī at
    // x − c_i and at x
    let mut sent = [zero; Q];
    let mut received = [zero; Q];
    each_direction!(I in 0 => {
        if ODD {
            let plane = df.add(OPP[I] * s.stride);
            let from = _mm512_add_epi32(x, _mm512_set1_epi32(s.offsets[OPP[I]] as i32));
            received[I] = _mm512_mask_i32gather_ps::<4>(zero, valid, from, plane);
            sent[I] = _mm512_mask_i32gather_ps::<4>(zero, valid, x, plane);
        } else {
            let plane = df.add(I * s.stride);
            let to = _mm512_add_epi32(x, _mm512_set1_epi32(s.offsets[I] as i32));
            received[I] = _mm512_mask_i32gather_ps::<4>(zero, valid, x, plane);
            sent[I] = _mm512_mask_i32gather_ps::<4>(zero, valid, to, plane);
        }
    });
    let neg = |v: __m512| _mm512_castsi512_ps(_mm512_xor_si512(_mm512_castps_si512(v), _mm512_set1_epi32(i32::MIN)));
    // 1. mass exchange (the class bits only, as in `survey_cell`)
    let own_id = _mm512_srli_epi32::<4>(own);
    let class_bits = _mm512_set1_epi32(CLASS as i32);
    let own_class = _mm512_and_epi32(own_id, class_bits);
    let own_standard = _mm512_cmpeq_epi32_mask(own_class, _mm512_set1_epi32(STANDARD as i32));
    let own_no_gas = _mm512_cmpeq_epi32_mask(own_class, _mm512_set1_epi32(NO_GAS as i32));
    let phi_x = _mm512_mask_i32gather_ps::<4>(zero, valid, x, phi);
    let half = _mm512_set1_ps(0.5);
    let mut dm = zero;
    each_direction!(I in 1 => {
        let (inflow, outflow) = (received[OPP[I]], sent[I]);
        let class = _mm512_and_epi32(_mm512_srli_epi32::<4>(flag[I]), class_bits);
        let same = _mm512_cmpeq_epi32_mask(own_class, class);
        let takes = (own_standard & _mm512_cmpeq_epi32_mask(class, _mm512_set1_epi32(NO_FLUID as i32))) | own_no_gas;
        let both = _mm512_sub_ps(inflow, outflow);
        let exchange = _mm512_mask_blend_ps(same, _mm512_mask_blend_ps(takes, neg(outflow), inflow), both);
        let interface = _mm512_mul_ps(_mm512_mul_ps(half, _mm512_add_ps(phi_x, phi_n[I])), exchange);
        let k = kind_of(flag[I]);
        let fluid_like = is(k, cell::FLUID) | is(k, cell::INFLOW) | is(k, cell::OUTFLOW);
        let term = _mm512_mask_blend_ps(fluid_like, _mm512_maskz_mov_ps(is(k, cell::INTERFACE), interface), both);
        dm = _mm512_add_ps(dm, term);
    });
    // 2. reconstruction at the velocity after the last collision
    let mut rho_out = _mm512_set1_ps(1.0);
    let mut j = [zero; 3];
    each_direction!(I in 0 => {
        rho_out = _mm512_add_ps(rho_out, sent[I]);
        for (a, j) in j.iter_mut().enumerate() {
            match C[I][a] {
                1 => *j = _mm512_add_ps(*j, sent[I]),
                -1 => *j = _mm512_sub_ps(*j, sent[I]),
                _ => {}
            }
        }
    });
    let u = j.map(|v| _mm512_div_ps(v, rho_out));
    let usq = _mm512_add_ps(
        _mm512_add_ps(_mm512_mul_ps(u[0], u[0]), _mm512_mul_ps(u[1], u[1])),
        _mm512_mul_ps(u[2], u[2]),
    );
    // the shifted equilibria at ρ = 1 as `shifted_equilibrium_at_rest_density` computes them
    let mut eq = [zero; Q];
    each_direction!(I in 0 => {
        let mut cu: Option<__m512> = None;
        for (a, &ua) in u.iter().enumerate() {
            let c = match C[I][a] {
                1 => ua,
                -1 => neg(ua),
                _ => continue,
            };
            cu = Some(cu.map_or(c, |p| _mm512_add_ps(p, c)));
        }
        let cu = cu.unwrap_or(zero);
        let poly = _mm512_sub_ps(
            _mm512_add_ps(
                _mm512_mul_ps(_mm512_set1_ps(3.0), cu),
                _mm512_mul_ps(_mm512_mul_ps(_mm512_set1_ps(4.5), cu), cu),
            ),
            _mm512_mul_ps(_mm512_set1_ps(1.5), usq),
        );
        eq[I] = _mm512_add_ps(zero, _mm512_mul_ps(_mm512_set1_ps(W[I]), poly));
    });
    let mut seen = zi;
    each_direction!(I in 1 => {
        let k = kind_of(flag[I]);
        // an inflow cell feeds its neighbours like a fluid cell (see `survey_cell`)
        let fed = is(k, cell::FLUID) | is(k, cell::INFLOW);
        let bits = _mm512_or_epi32(
            _mm512_maskz_set1_epi32(fed, FLUID_NB as i32),
            _mm512_or_epi32(
                _mm512_maskz_set1_epi32(is(k, cell::GAS), GAS_NB as i32),
                _mm512_maskz_set1_epi32(fed | is(k, cell::INTERFACE), LIQUID_NB as i32),
            ),
        );
        seen = _mm512_or_epi32(seen, bits);
    });
    let mut rho = _mm512_add_ps(_mm512_set1_ps(1.0), received[0]);
    each_direction!(I in 1 => {
        // f_i comes from the source x − c_i = the neighbour in direction ī
        let gas = valid & is(kind_of(flag[OPP[I]]), cell::GAS);
        let rebuilt = _mm512_sub_ps(_mm512_add_ps(eq[I], eq[OPP[I]]), sent[OPP[I]]);
        let g = _mm512_mask_blend_ps(gas, received[I], rebuilt);
        // f_i(x) with a gas source is read by no other survey (module docs of `survey`)
        if ODD {
            let from = _mm512_add_epi32(x, _mm512_set1_epi32(s.offsets[OPP[I]] as i32));
            _mm512_mask_i32scatter_ps::<4>(s.df.add(OPP[I] * s.stride), gas, from, g);
        } else {
            _mm512_mask_i32scatter_ps::<4>(s.df.add(I * s.stride), gas, x, g);
        }
        rho = _mm512_add_ps(rho, g);
    });
    // m(x) is written by this cell only and read by no survey
    let m = _mm512_add_ps(_mm512_mask_i32gather_ps::<4>(zero, valid, x, s.mass.cast_const()), dm);
    _mm512_mask_i32scatter_ps::<4>(s.mass, valid, x, m);
    let mut lanes = ([0.0f32; LANES], [0.0f32; LANES], [0i32; LANES], [0i32; LANES]);
    _mm512_storeu_ps(lanes.0.as_mut_ptr(), rho);
    _mm512_storeu_ps(lanes.1.as_mut_ptr(), m);
    _mm512_storeu_epi32(lanes.2.as_mut_ptr(), seen);
    _mm512_storeu_epi32(lanes.3.as_mut_ptr(), own_id);
    for (l, note) in out.iter_mut().enumerate() {
        *note = if valid & (1 << l) != 0 {
            let (rho, m, seen, own_id) = (lanes.0[l], lanes.1[l], lanes.2[l] as u8, lanes.3[l] as u8);
            Seen {
                rho,
                code: seen | verdict_code(seen, m, rho, s.kappa) | (u8::from(class_of(seen) != own_id) * RECLASS),
            }
        } else {
            survey_cell::<ODD>(s, cells[l] as usize, first + l)
        };
    }
}

#[cfg(test)]
mod tests {
    use super::super::{survey_cell, Seen, Surface};
    use super::{available, survey_lanes, LANES};
    use crate::lbm::d3q19::Q;
    use crate::lbm::free_surface::{NO_FLUID, NO_GAS, STANDARD, STRANDED};
    use crate::lbm::lattice::{cell, Dims};

    /// A random neighbourhood of every kind in a small box: the lanes give
    /// the scalar survey's notes, masses and rebuilt populations bit for bit,
    /// at both parities, for full and partial groups (with ghost neighbours
    /// and cells at the box's ends taking the scalar path).
    #[test]
    fn lanes_are_the_scalar_survey_bit_for_bit() {
        if !available() {
            return;
        }
        let dims = Dims::new(9, 7, 6);
        let cells = dims.padded_cells();
        let offsets = dims.offsets();
        let stride = cells.div_ceil(16) * 16;
        let mut state = 0x9e37_79b9_u32;
        let mut next = move || {
            state ^= state << 13;
            state ^= state >> 17;
            state ^= state << 5;
            state
        };
        let mut ghosts_seen = false;
        for round in 0..40 {
            let kinds = [
                cell::FLUID,
                cell::INTERFACE,
                cell::INTERFACE,
                cell::GAS,
                cell::GAS,
                cell::SOLID,
                cell::INFLOW,
                cell::OUTFLOW,
                cell::MOVING_WALL,
            ];
            let classes = [STANDARD, NO_FLUID, NO_GAS, NO_FLUID | STRANDED];
            let mut flags: Vec<u8> = (0..cells)
                .map(|_| {
                    let k = kinds[next() as usize % kinds.len()];
                    let id = if k == cell::INTERFACE {
                        classes[next() as usize % 4] as usize
                    } else {
                        0
                    };
                    cell::make(k, id)
                })
                .collect();
            // halo cells: walls, or ghosts in some rounds
            for (i, f) in flags.iter_mut().enumerate() {
                if !dims.is_interior(dims.coords(i)) {
                    *f = if round % 3 == 0 && next() % 4 == 0 {
                        cell::GHOST
                    } else {
                        cell::SOLID
                    };
                }
            }
            let value = |r: u32| (r as f32 / u32::MAX as f32 - 0.5) * 0.2;
            // (in some rounds half the populations are exact zeros, as in liquid at rest)
            let df0: Vec<f32> = (0..Q * stride)
                .map(|_| {
                    if round % 4 == 1 && next() % 2 == 0 {
                        0.0
                    } else {
                        value(next())
                    }
                })
                .collect();
            let phi: Vec<f32> = (0..cells).map(|_| (next() % 1000) as f32 / 999.0).collect();
            let mass0: Vec<f32> = (0..cells).map(|_| value(next()) * 12.0 + 0.5).collect();
            let list: Vec<u32> = (0..cells as u32)
                .filter(|&i| cell::kind(flags[i as usize]) == cell::INTERFACE)
                .collect();
            // both paths are taken: cells next to a ghost (scalar) and cells with gas sources (lanes)
            let near_ghost = |x: u32| offsets.iter().any(|&o| flags[(x as isize + o) as usize] == cell::GHOST);
            let from_gas = |x: u32| {
                offsets
                    .iter()
                    .any(|&o| cell::kind(flags[(x as isize + o) as usize]) == cell::GAS)
            };
            assert!(list.iter().any(|&x| !near_ghost(x) && from_gas(x)));
            ghosts_seen |= list.iter().any(|&x| near_ghost(x));
            let parts = if round % 2 == 0 { LANES } else { 7 };
            for odd in [false, true] {
                let run = |lanes: bool| {
                    let (mut df, mut mass) = (df0.clone(), mass0.clone());
                    let mut notes = vec![Seen::default(); list.len()];
                    {
                        let s = Surface::new(
                            dims,
                            offsets,
                            stride,
                            &mut df,
                            &flags,
                            &phi,
                            &mut mass,
                            &mut [],
                            0.01,
                            false,
                        );
                        for (c, (cells, out)) in list.chunks(parts).zip(notes.chunks_mut(parts)).enumerate() {
                            let first = c * parts;
                            if lanes {
                                // SAFETY: available (checked above), one note per cell
                                unsafe {
                                    if odd {
                                        survey_lanes::<true>(&s, cells, first, out)
                                    } else {
                                        survey_lanes::<false>(&s, cells, first, out)
                                    }
                                }
                            } else {
                                for (k, (&x, o)) in cells.iter().zip(out.iter_mut()).enumerate() {
                                    *o = if odd {
                                        survey_cell::<true>(&s, x as usize, first + k)
                                    } else {
                                        survey_cell::<false>(&s, x as usize, first + k)
                                    };
                                }
                            }
                        }
                    }
                    (df, mass, notes)
                };
                let (df_a, mass_a, notes_a) = run(false);
                let (df_b, mass_b, notes_b) = run(true);
                let bits = |v: &[f32]| v.iter().map(|f| f.to_bits()).collect::<Vec<_>>();
                assert_eq!(bits(&df_a), bits(&df_b), "round {round}, odd {odd}: populations");
                assert_eq!(bits(&mass_a), bits(&mass_b), "round {round}, odd {odd}: masses");
                for (k, (a, b)) in notes_a.iter().zip(&notes_b).enumerate() {
                    assert_eq!(
                        (a.rho.to_bits(), a.code),
                        (b.rho.to_bits(), b.code),
                        "round {round}, odd {odd}, cell {}",
                        list[k]
                    );
                }
            }
        }
        assert!(ghosts_seen);
    }
}
