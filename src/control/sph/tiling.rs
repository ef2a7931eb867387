//! The tile order of one control set ([`super::SphControl`], step 3 of the
//! update) and when the last one still holds.
//!
//! Control particles are counting-sorted into tiles of edge
//! `T ≥ 2 reach + 2 c_yz` in (y, z), coloured by tile parity, and inside a
//! tile brick by brick (edge ~`h`, x fastest). The order depends only on the
//! set's positions, the box the fluid was binned in and the reach; a target
//! shape holds still, so most updates of the paper's Fig. 6 would sort the
//! same 69k particles into the same order again (1.5 ms of a 31 ms update at
//! 2 threads, `bench --case control_sph`, serial). [`Tiling`] keeps the
//! positions it sorted (their bits: a moved particle, however little, sorts
//! again) together with the box, and sorts only when one of them changed.
//! The set's bounding box is kept with them, so a still set's box is not
//! recomputed either.

use crate::control::set::ControlSet;
use crate::par::Par;

/// One set's tile order and what it was computed from.
#[derive(Default)]
pub(super) struct Tiling {
    /// The positions (bits) of the last sort, per axis.
    pos: [Vec<u32>; 3],
    /// Whether [`Tiling::track`] has seen the set.
    tracked: bool,
    /// Bounding box of `pos`.
    pub(super) lo: [f32; 3],
    pub(super) hi: [f32; 3],
    /// The box, reach and row cell (bits) the order was sorted for; `None`
    /// before the first sort and once the positions moved.
    sorted_for: Option<[u32; 8]>,
    /// Tiles in (y, z), per tile bricks, particle order, bucket starts.
    pub(super) ntiles: usize,
    pub(super) per_tile: usize,
    pub(super) order: Vec<u32>,
    pub(super) start: Vec<u32>,
    keys: Vec<u32>,
}

impl Tiling {
    /// Bytes held.
    pub(super) fn bytes(&self) -> usize {
        4 * (self.pos.iter().map(Vec::capacity).sum::<usize>()
            + self.order.capacity()
            + self.start.capacity()
            + self.keys.capacity())
    }

    /// Compare the set's positions with the last ones; when they differ keep
    /// the new ones and their bounding box. Returns whether they were the same.
    pub(super) fn track(&mut self, set: &ControlSet) -> bool {
        let now = [&set.x[..], &set.y[..], &set.z[..]];
        let still = self.tracked && (0..3).all(|a| bytemuck::cast_slice::<f32, u32>(now[a]) == &self.pos[a][..]);
        self.tracked = true;
        if !still {
            for a in 0..3 {
                self.pos[a].clear();
                self.pos[a].extend_from_slice(bytemuck::cast_slice(now[a]));
                let (lo, hi) = bounds(now[a]);
                (self.lo[a], self.hi[a]) = (lo, hi);
            }
            self.sorted_for = None;
        }
        still
    }

    /// Sort the set (its positions as last [`Tiling::track`]ed) into tiles for
    /// the fluid box `lo ..= hi`, unless the last sort was for the same
    /// positions and inputs. Returns whether it sorted.
    ///
    /// Tiles (at least `2 reach + 2 row_cell`) and bricks inside them (about
    /// `reach`, x fastest) are both grown until the buckets number at most
    /// `4 len + 4096`.
    pub(super) fn sort(
        &mut self,
        set: &ControlSet,
        (lo, hi): ([f32; 3], [f32; 3]),
        (reach, row_cell): (f32, f32),
        par: &Par,
    ) -> bool {
        let inputs = [lo[0], lo[1], lo[2], hi[0], hi[1], hi[2], reach, row_cell].map(f32::to_bits);
        if self.sorted_for == Some(inputs) {
            return false;
        }
        let cap = 4 * set.len() + 4096;
        let extent = [0, 1, 2].map(|a| (hi[a] - lo[a]).max(0.0));
        let mut tile = 2.0 * reach + 2.0 * row_cell;
        let count = |e: f32, c: f32| ((e / c).ceil().max(1.0) as usize).min(1 << 16);
        while count(extent[1], tile).saturating_mul(4 * count(extent[2], tile)) > cap {
            tile *= 1.5;
        }
        let nt = [count(extent[1], tile), count(extent[2], tile)];
        let ntiles = nt[0] * nt[1];
        let mut brick = reach;
        let bricks = |b: f32| [count(extent[0], b), count(tile, b), count(tile, b)];
        while bricks(brick).iter().fold(4 * ntiles, |p, &n| p.saturating_mul(n)) > cap {
            brick *= 1.5;
        }
        let nb = bricks(brick);
        let per_tile = nb[0] * nb[1] * nb[2];
        (self.ntiles, self.per_tile) = (ntiles, per_tile);
        self.keys.clear();
        self.start.clear();
        self.start.resize(4 * ntiles * per_tile + 1, 0);
        // The bucket of a coordinate `f` (in cells) is `⌊f⌋` clamped to `[0, n − 1]`: for `f ≥ 0` the
        // cast truncates to `⌊f⌋`, and `f < 0` (NaN too) gives 0, so no `floor` is needed (outside the
        // SIMD kernels it is a library call).
        let clamp = |f: f32, n: usize| if f >= 0.0 { f.min((n - 1) as f32) as usize } else { 0 };
        let key_of = |i: usize| {
            let c = [set.x[i], set.y[i], set.z[i]];
            let t = [1, 2].map(|a| clamp((c[a] - lo[a]) / tile, nt[a - 1]));
            let colour = (t[0] & 1) + 2 * (t[1] & 1);
            let tile_key = colour * ntiles + t[0] + nt[0] * t[1];
            let bx = clamp((c[0] - lo[0]) / brick, nb[0]);
            let b = [1, 2].map(|a| {
                let origin = lo[a] + t[a - 1] as f32 * tile;
                clamp((c[a] - origin) / brick, nb[a])
            });
            (tile_key * per_tile + bx + nb[0] * (b[0] + nb[1] * b[1])) as u32
        };
        // the keys in parallel (three divisions each), the counting sort after
        self.keys.resize(set.len(), 0);
        par.for_each_chunk_mut_costed(&mut self.keys, 8192, 20, |first, keys| {
            for (j, k) in keys.iter_mut().enumerate() {
                *k = key_of(first + j);
            }
        });
        for &key in &self.keys {
            self.start[key as usize + 1] += 1;
        }
        let mut acc = 0u32;
        for v in self.start.iter_mut() {
            acc += *v;
            *v = acc;
        }
        self.order.clear();
        self.order.resize(set.len(), 0);
        for (i, &key) in self.keys.iter().enumerate() {
            let slot = &mut self.start[key as usize];
            self.order[*slot as usize] = i as u32;
            *slot += 1;
        }
        // start[key] now holds the end of bucket `key`: shift back.
        for key in (1..self.start.len()).rev() {
            self.start[key] = self.start[key - 1];
        }
        self.start[0] = 0;
        self.sorted_for = Some(inputs);
        true
    }

    /// The particles of bucket range `key .. key + per_tile` (one tile).
    pub(super) fn tile(&self, colour: usize, t: usize) -> &[u32] {
        let key = (colour * self.ntiles + t) * self.per_tile;
        &self.order[self.start[key] as usize..self.start[key + self.per_tile] as usize]
    }
}

/// Smallest and largest of `v` (NaN ignored), in a form the compiler
/// vectorises: eight running minima and maxima.
fn bounds(v: &[f32]) -> (f32, f32) {
    let (mut lo, mut hi) = ([f32::INFINITY; 8], [f32::NEG_INFINITY; 8]);
    let mut chunks = v.chunks_exact(8);
    for c in &mut chunks {
        for l in 0..8 {
            lo[l] = if c[l] < lo[l] { c[l] } else { lo[l] };
            hi[l] = if c[l] > hi[l] { c[l] } else { hi[l] };
        }
    }
    for &x in chunks.remainder() {
        lo[0] = if x < lo[0] { x } else { lo[0] };
        hi[0] = if x > hi[0] { x } else { hi[0] };
    }
    (
        lo.into_iter().fold(f32::INFINITY, f32::min),
        hi.into_iter().fold(f32::NEG_INFINITY, f32::max),
    )
}

#[cfg(test)]
mod tests {
    use super::{bounds, Tiling};
    use crate::control::set::{ControlSet, Motion, SetParams};
    use crate::control::track::Keys;
    use crate::par::Par;
    use crate::test_rng::Rng;

    fn set(pts: &[[f32; 3]]) -> ControlSet {
        ControlSet::new("t", Motion::Keys(Keys::fixed(pts).unwrap()), SetParams::default()).unwrap()
    }

    /// A still set keeps its order; any moved particle sorts again, into the
    /// order a fresh sort gives; a changed box sorts again.
    #[test]
    fn the_order_is_kept_only_while_nothing_moved() {
        let mut r = Rng(5);
        let mut pts: Vec<[f32; 3]> = (0..4000).map(|_| [r.f(), r.f(), r.f()]).collect();
        let (lo, hi, reach, cell) = ([-0.2; 3], [1.2; 3], 0.1, 0.03);
        let mut t = Tiling::default();
        let s = set(&pts);
        assert!(!t.track(&s));
        assert!(t.sort(&s, (lo, hi), (reach, cell), &Par::Seq));
        assert_eq!((t.lo, t.hi), (bounds3(&pts).0, bounds3(&pts).1));
        assert!(t.track(&s));
        assert!(
            !t.sort(&s, (lo, hi), (reach, cell), &Par::Seq),
            "still set, same box: no sort"
        );
        assert!(
            t.sort(&s, (lo, [1.3; 3]), (reach, cell), &Par::Seq),
            "a changed box sorts again"
        );
        assert!(t.track(&s) && !t.sort(&s, (lo, [1.3; 3]), (reach, cell), &Par::Seq));
        // one particle moved by one ulp across nothing, one moved across tiles
        pts[17][1] = f32::from_bits(pts[17][1].to_bits() + 1);
        pts[3000] = [0.99, 0.01, 0.99];
        let moved = set(&pts);
        assert!(!t.track(&moved));
        assert!(t.sort(&moved, (lo, [1.3; 3]), (reach, cell), &Par::Seq));
        let mut fresh = Tiling::default();
        fresh.track(&moved);
        fresh.sort(&moved, (lo, [1.3; 3]), (reach, cell), &Par::threads(2).unwrap());
        assert_eq!((&t.order, &t.start), (&fresh.order, &fresh.start));
        assert_eq!((t.lo, t.hi), (fresh.lo, fresh.hi));
        let mut seen = Vec::new();
        for c in 0..4 {
            for k in 0..t.ntiles {
                seen.extend_from_slice(t.tile(c, k));
            }
        }
        seen.sort_unstable();
        assert_eq!(
            seen,
            (0..pts.len() as u32).collect::<Vec<_>>(),
            "every particle in one tile"
        );
    }

    fn bounds3(pts: &[[f32; 3]]) -> ([f32; 3], [f32; 3]) {
        let mut b = ([f32::INFINITY; 3], [f32::NEG_INFINITY; 3]);
        for p in pts {
            for a in 0..3 {
                b.0[a] = b.0[a].min(p[a]);
                b.1[a] = b.1[a].max(p[a]);
            }
        }
        b
    }

    #[test]
    fn bounds_are_the_extremes() {
        let v: Vec<f32> = (0..37).map(|i| ((i * 7919) % 101) as f32 - 50.0).collect();
        let want = (
            v.iter().copied().fold(f32::INFINITY, f32::min),
            v.iter().copied().fold(f32::NEG_INFINITY, f32::max),
        );
        assert_eq!(bounds(&v), want);
        assert_eq!(bounds(&[]), (f32::INFINITY, f32::NEG_INFINITY));
        assert_eq!(bounds(&[f32::NAN, 2.0, -1.0]), (-1.0, 2.0));
    }
}
