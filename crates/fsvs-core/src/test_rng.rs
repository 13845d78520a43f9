//! The seeded generator of the unit tests: Knuth's MMIX linear congruential step,
//! so that a test's pseudo-random inputs are the same on every machine.

/// `state ← 6364136223846793005·state + 1442695040888963407 (mod 2⁶⁴)`.
pub(crate) struct Lcg(u64);

impl Lcg {
    pub(crate) fn new(seed: u64) -> Self {
        Self(seed)
    }

    /// The next state.
    pub(crate) fn next_u64(&mut self) -> u64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        self.0
    }

    /// Uniform in `[0, 1)`: the high 53 bits of the next state.
    pub(crate) fn unit(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }

    /// The high 31 bits of the next state.
    pub(crate) fn high(&mut self) -> u64 {
        self.next_u64() >> 33
    }
}
