//! The small deterministic generator the unit tests draw their random cases
//! from (a 64-bit LCG; the top 24 bits give a float in [0, 1)).

pub struct Rng(pub u64);

impl Rng {
    /// Advance the state.
    fn step(&mut self) -> u64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        self.0
    }

    /// The next value in [0, 1).
    pub fn f(&mut self) -> f32 {
        ((self.step() >> 40) as f32) / (1u64 << 24) as f32
    }

    /// The next 31 random bits.
    pub fn bits(&mut self) -> u64 {
        self.step() >> 33
    }

    /// Eight values in [lo, hi).
    pub fn lanes(&mut self, lo: f32, hi: f32) -> [f32; 8] {
        std::array::from_fn(|_| lo + (hi - lo) * self.f())
    }
}
