//! Particles in structure of arrays: one 64-byte aligned `f32` plane per
//! component. Positions, velocities, non-pressure accelerations and densities
//! always exist; every other attribute ([`Attr`]) is allocated only when the
//! solver configuration asks for it.
//!
//! Particle order is not stable: the solver permutes the arrays along the
//! grid's space-filling curve and removes particles by swapping the last one
//! in. [`Attr::Id`] gives each particle a stable identity (insertion order,
//! stored as `u32` bit patterns in an `f32` plane so every permutation carries
//! it); [`Particles::ids`] views it as `u32`.
//!
//! Storage is `f32` (positions in metres: a 10 m domain keeps ~1 µm
//! resolution); sums over neighbours are taken per particle in `f32` (a few
//! dozen terms of one sign, relative error ~1e-6, far below the 5e-4 density
//! tolerance) and reductions over all particles in `f64`.

use crate::mem::AlignedBuf;

/// Optional per-particle attributes.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Attr {
    /// Pressure (state-equation solvers).
    Pressure,
    /// DFSPH factor α (Bender & Koschier 2015, eq. 11, sign folded in).
    Factor,
    /// DFSPH accumulated stiffness of the constant-density solve (warm start; with `KappaV`, the pressure).
    Kappa,
    /// DFSPH accumulated stiffness of the divergence-free solve, times dt (warm start).
    KappaV,
    /// Solver scratch: predicted density ratio or divergence per particle.
    Predicted,
    /// Solver scratch: per-iteration stiffness.
    Stiffness,
    /// XSPH velocity correction, x/y/z.
    XsphX,
    XsphY,
    XsphZ,
    /// Stable particle id: a `u32` stored as its bit pattern (`f32::from_bits`), assigned in
    /// insertion order by [`Particles::push`]; read it through [`Particles::ids`].
    Id,
    /// Control velocity change applied at every step until the next control
    /// update, x/y/z, of builds that spread the change over the interval; no
    /// longer allocated (the change now acts at once), kept so the numbers of
    /// the attributes after it stay those checkpoints store.
    ControlX,
    ControlY,
    ControlZ,
    /// Surface normal of Akinci et al. 2013, x/y/z (only with surface tension).
    NormalX,
    NormalY,
    NormalZ,
}

impl Attr {
    pub const COUNT: usize = 16;
    pub const ALL: [Attr; Attr::COUNT] = [
        Attr::Pressure,
        Attr::Factor,
        Attr::Kappa,
        Attr::KappaV,
        Attr::Predicted,
        Attr::Stiffness,
        Attr::XsphX,
        Attr::XsphY,
        Attr::XsphZ,
        Attr::Id,
        Attr::ControlX,
        Attr::ControlY,
        Attr::ControlZ,
        Attr::NormalX,
        Attr::NormalY,
        Attr::NormalZ,
    ];
    fn slot(self) -> usize {
        self as usize
    }
    /// The attribute's number in [`Attr::ALL`] (stable: checkpoints store it).
    pub fn index(self) -> u32 {
        self as u32
    }
    /// The attribute numbered `i` in [`Attr::ALL`].
    pub fn from_index(i: u32) -> Option<Attr> {
        Attr::ALL.get(i as usize).copied()
    }
}

/// Number of always-present planes: x, y, z, vx, vy, vz, ax, ay, az, ρ.
pub const CORE_PLANES: usize = 10;

/// Index of each core plane.
pub mod core {
    pub const X: usize = 0;
    pub const Y: usize = 1;
    pub const Z: usize = 2;
    pub const VX: usize = 3;
    pub const VY: usize = 4;
    pub const VZ: usize = 5;
    pub const AX: usize = 6;
    pub const AY: usize = 7;
    pub const AZ: usize = 8;
    pub const RHO: usize = 9;
}

/// Fluid particles, structure of arrays.
pub struct Particles {
    n: usize,
    planes: Vec<AlignedBuf>,
    extra: [Option<AlignedBuf>; Attr::COUNT],
    /// Spare plane for permutations (allocated on first reorder).
    spare: Option<AlignedBuf>,
    /// The id the next pushed particle gets (when [`Attr::Id`] is allocated).
    next_id: u32,
}

impl Particles {
    /// An empty set with room for `capacity` particles and the listed attributes.
    pub fn new(capacity: usize, attrs: &[Attr]) -> Self {
        let cap = capacity.max(16);
        let mut extra: [Option<AlignedBuf>; Attr::COUNT] = Default::default();
        for a in attrs {
            extra[a.slot()] = Some(AlignedBuf::zeroed(cap));
        }
        Self {
            n: 0,
            planes: (0..CORE_PLANES).map(|_| AlignedBuf::zeroed(cap)).collect(),
            extra,
            spare: None,
            next_id: 0,
        }
    }

    pub fn len(&self) -> usize {
        self.n
    }

    pub fn is_empty(&self) -> bool {
        self.n == 0
    }

    pub fn capacity(&self) -> usize {
        self.planes[0].len()
    }

    /// Whether attribute `a` is allocated.
    pub fn has(&self, a: Attr) -> bool {
        self.extra[a.slot()].is_some()
    }

    /// Allocate attribute `a` (zeros) if it is not yet. [`Attr::Id`] allocated this way numbers
    /// the existing particles `next_id, next_id + 1, …` in their current order.
    pub fn ensure(&mut self, a: Attr) {
        if self.extra[a.slot()].is_none() {
            let mut b = AlignedBuf::zeroed(self.capacity());
            if a == Attr::Id {
                for v in &mut b.as_mut_slice()[..self.n] {
                    *v = f32::from_bits(self.next_id);
                    self.next_id = self.next_id.wrapping_add(1);
                }
            }
            self.extra[a.slot()] = Some(b);
        }
    }

    /// The stable ids of the particles, in their current order, when [`Attr::Id`] is allocated.
    /// Ids are assigned 0, 1, 2, … in insertion order (they wrap after 2³² insertions).
    pub fn ids(&self) -> Option<&[u32]> {
        self.extra[Attr::Id.slot()]
            .as_ref()
            .map(|b| bytemuck::cast_slice(&b.as_slice()[..self.n]))
    }

    /// The stable id of particle `i`, when [`Attr::Id`] is allocated and `i < len()`.
    pub fn id(&self, i: usize) -> Option<u32> {
        self.ids().and_then(|ids| ids.get(i).copied())
    }

    /// The id the next pushed particle gets.
    pub fn next_id(&self) -> u32 {
        self.next_id
    }

    /// The allocated attributes, in [`Attr::ALL`] order.
    pub fn allocated(&self) -> Vec<Attr> {
        Attr::ALL.into_iter().filter(|&a| self.has(a)).collect()
    }

    /// Every plane of every particle, core planes first, then the allocated attributes in
    /// [`Attr::ALL`] order, `len()` values each: what [`restore`](Self::restore) takes back.
    pub fn planes(&self) -> impl Iterator<Item = &[f32]> {
        let n = self.n;
        self.planes
            .iter()
            .chain(self.extra.iter().flatten())
            .map(move |b| &b.as_slice()[..n])
    }

    /// Replace every particle by the `n` of a snapshot: `planes` holds the core planes and then
    /// the attributes `attrs` (in [`Attr::ALL`] order), `n` values each, as
    /// [`planes`](Self::planes) gives them. Attributes of `attrs` not yet allocated are
    /// allocated; `next_id` is the id the next pushed particle gets.
    ///
    /// # Errors
    /// A message when an allocated attribute is missing from `attrs` (the snapshot is of
    /// another configuration) or `planes` does not hold `n` values per plane; nothing changes
    /// then.
    pub fn restore(&mut self, n: usize, attrs: &[Attr], planes: &[f32], next_id: u32) -> Result<(), String> {
        if let Some(a) = Attr::ALL.into_iter().find(|&a| self.has(a) && !attrs.contains(&a)) {
            return Err(format!(
                "the snapshot has no particle attribute {a:?}, which this configuration keeps"
            ));
        }
        let count = CORE_PLANES + attrs.len();
        if planes.len() != n.saturating_mul(count) {
            return Err(format!(
                "the snapshot holds {} values, not {count} planes of {n} particles",
                planes.len()
            ));
        }
        if n > self.capacity() {
            self.grow(n);
        }
        for &a in attrs {
            self.ensure(a);
        }
        let mut chunks = planes.chunks_exact(n.max(1));
        let mut copy = |b: &mut AlignedBuf| {
            if n > 0 {
                b.as_mut_slice()[..n].copy_from_slice(chunks.next().expect("one chunk per plane"));
            }
        };
        for b in self.planes.iter_mut() {
            copy(b);
        }
        for &a in Attr::ALL.iter().filter(|a| attrs.contains(a)) {
            copy(self.extra[a.slot()].as_mut().expect("allocated above"));
        }
        self.n = n;
        self.next_id = next_id;
        Ok(())
    }

    /// Bytes allocated by all planes.
    pub fn bytes(&self) -> usize {
        self.planes
            .iter()
            .chain(self.extra.iter().flatten())
            .map(AlignedBuf::bytes)
            .sum()
    }

    /// Append a particle at rest-state values (zero acceleration and density); with
    /// [`Attr::Id`] allocated it gets the next id.
    pub fn push(&mut self, pos: [f32; 3], vel: [f32; 3]) {
        if self.n == self.capacity() {
            self.grow(2 * self.capacity());
        }
        let i = self.n;
        for (k, v) in pos.iter().chain(vel.iter()).enumerate() {
            self.planes[k].as_mut_slice()[i] = *v;
        }
        for k in 6..CORE_PLANES {
            self.planes[k].as_mut_slice()[i] = 0.0;
        }
        for b in self.extra.iter_mut().flatten() {
            b.as_mut_slice()[i] = 0.0;
        }
        if let Some(b) = &mut self.extra[Attr::Id.slot()] {
            b.as_mut_slice()[i] = f32::from_bits(self.next_id);
            self.next_id = self.next_id.wrapping_add(1);
        }
        self.n += 1;
    }

    fn grow(&mut self, cap: usize) {
        let n = self.n;
        let regrow = |b: &AlignedBuf| {
            let mut nb = AlignedBuf::zeroed(cap);
            nb.as_mut_slice()[..n].copy_from_slice(&b.as_slice()[..n]);
            nb
        };
        for b in self.planes.iter_mut() {
            *b = regrow(b);
        }
        for b in self.extra.iter_mut().flatten() {
            *b = regrow(b);
        }
        self.spare = None;
    }

    /// Core plane `k` (see [`core`]), `len()` values.
    #[inline]
    pub fn plane(&self, k: usize) -> &[f32] {
        &self.planes[k].as_slice()[..self.n]
    }

    #[inline]
    pub fn plane_mut(&mut self, k: usize) -> &mut [f32] {
        let n = self.n;
        &mut self.planes[k].as_mut_slice()[..n]
    }

    /// Optional attribute `a`.
    ///
    /// # Panics
    /// When `a` was not allocated (a solver asked for an attribute it did not declare).
    #[inline]
    pub fn attr(&self, a: Attr) -> &[f32] {
        match &self.extra[a.slot()] {
            Some(b) => &b.as_slice()[..self.n],
            None => panic!("particle attribute {a:?} was not allocated"),
        }
    }

    #[inline]
    pub fn attr_mut(&mut self, a: Attr) -> &mut [f32] {
        let n = self.n;
        match &mut self.extra[a.slot()] {
            Some(b) => &mut b.as_mut_slice()[..n],
            None => panic!("particle attribute {a:?} was not allocated"),
        }
    }

    /// All core planes and the allocated attributes as disjoint mutable slices.
    pub fn split_mut(&mut self) -> ([&mut [f32]; CORE_PLANES], [Option<&mut [f32]>; Attr::COUNT]) {
        let n = self.n;
        let mut it = self.planes.iter_mut();
        let core: [&mut [f32]; CORE_PLANES] = std::array::from_fn(|_| &mut it.next().unwrap().as_mut_slice()[..n]);
        let mut et = self.extra.iter_mut();
        let extra = std::array::from_fn(|_| et.next().unwrap().as_mut().map(|b| &mut b.as_mut_slice()[..n]));
        (core, extra)
    }

    /// Position of particle `i`.
    pub fn position(&self, i: usize) -> [f32; 3] {
        [self.plane(core::X)[i], self.plane(core::Y)[i], self.plane(core::Z)[i]]
    }

    /// Velocity of particle `i`.
    pub fn velocity(&self, i: usize) -> [f32; 3] {
        [
            self.plane(core::VX)[i],
            self.plane(core::VY)[i],
            self.plane(core::VZ)[i],
        ]
    }

    /// The three position planes.
    pub fn positions(&self) -> [&[f32]; 3] {
        [self.plane(core::X), self.plane(core::Y), self.plane(core::Z)]
    }

    /// Remove particle `i` by moving the last particle into its place.
    pub fn swap_remove(&mut self, i: usize) {
        assert!(i < self.n);
        let last = self.n - 1;
        for b in self.planes.iter_mut().chain(self.extra.iter_mut().flatten()) {
            let s = b.as_mut_slice();
            s[i] = s[last];
        }
        self.n -= 1;
    }

    /// Reorder every allocated plane so that new particle `k` is old particle
    /// `order[k]`. One spare plane is reused across calls (no allocation after
    /// the first).
    pub fn permute(&mut self, order: &[u32]) {
        let n = self.n;
        assert_eq!(order.len(), n);
        let cap = self.capacity();
        let mut spare = self.spare.take().unwrap_or_else(|| AlignedBuf::zeroed(cap));
        for b in self.planes.iter_mut().chain(self.extra.iter_mut().flatten()) {
            {
                let (src, dst) = (b.as_slice(), &mut spare.as_mut_slice()[..n]);
                for (d, &o) in dst.iter_mut().zip(order) {
                    *d = src[o as usize];
                }
            }
            std::mem::swap(b, &mut spare);
        }
        self.spare = Some(spare);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn restore_takes_back_what_planes_gives() {
        let mut a = Particles::new(4, &[Attr::Kappa, Attr::Id]);
        for i in 0..9 {
            let f = i as f32;
            a.push([f, -f, 0.5 * f], [1.0, f, 2.0]);
            a.attr_mut(Attr::Kappa)[i] = f * f;
        }
        a.swap_remove(3);
        let flat: Vec<f32> = a.planes().flatten().copied().collect();
        let mut b = Particles::new(2, &[Attr::Kappa, Attr::Id]);
        b.push([9.0; 3], [9.0; 3]);
        b.restore(a.len(), &a.allocated(), &flat, a.next_id()).unwrap();
        assert_eq!(b.len(), 8);
        assert_eq!(b.planes().flatten().copied().collect::<Vec<_>>(), flat);
        assert_eq!(b.ids(), a.ids());
        b.push([0.0; 3], [0.0; 3]);
        assert_eq!(b.id(8), Some(9));
        // an attribute the snapshot lacks, or a short snapshot, changes nothing
        let mut c = Particles::new(2, &[Attr::Pressure]);
        assert!(c.restore(a.len(), &a.allocated(), &flat, 0).is_err());
        assert!(b.restore(a.len(), &a.allocated(), &flat[1..], 0).is_err());
        assert_eq!(b.len(), 9);
    }

    #[test]
    fn push_permute_remove_keep_rows_together() {
        let mut p = Particles::new(2, &[Attr::Kappa]);
        for i in 0..40 {
            let f = i as f32;
            p.push([f, 2.0 * f, 3.0 * f], [-f, 0.0, 1.0]);
            p.attr_mut(Attr::Kappa)[i] = 10.0 * f;
        }
        assert!(!p.has(Attr::Pressure));
        let order: Vec<u32> = (0..40).rev().collect();
        p.permute(&order);
        assert_eq!(p.position(0), [39.0, 78.0, 117.0]);
        assert_eq!(p.attr(Attr::Kappa)[0], 390.0);
        p.swap_remove(0);
        assert_eq!(p.len(), 39);
        assert_eq!(p.position(0), [0.0, 0.0, 0.0]);
        assert_eq!(p.velocity(0), [0.0, 0.0, 1.0]);
        assert_eq!(p.attr(Attr::Kappa)[0], 0.0);
        assert_eq!(p.ids(), None);
    }

    #[test]
    fn ids_follow_their_particles_through_permute_grow_and_remove() {
        let mut p = Particles::new(2, &[Attr::Id]);
        for i in 0..40 {
            p.push([i as f32, 0.0, 0.0], [0.0; 3]);
        }
        assert_eq!(p.ids().unwrap(), (0..40).collect::<Vec<u32>>());
        // ids 0..40 are denormal bit patterns as f32: every copy must keep the bits
        let order: Vec<u32> = (0..40).map(|k| (k * 7) % 40).collect();
        p.permute(&order);
        p.swap_remove(3);
        for i in 0..p.len() {
            assert_eq!(p.id(i).unwrap() as f32, p.position(i)[0], "row {i}");
        }
        p.push([40.0, 0.0, 0.0], [0.0; 3]);
        assert_eq!(p.id(p.len() - 1), Some(40));
        let mut q = Particles::new(4, &[]);
        q.push([0.0; 3], [0.0; 3]);
        q.push([1.0, 0.0, 0.0], [0.0; 3]);
        q.ensure(Attr::Id);
        q.push([2.0, 0.0, 0.0], [0.0; 3]);
        assert_eq!(q.ids().unwrap(), &[0, 1, 2]);
    }
}
