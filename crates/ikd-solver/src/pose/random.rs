//! The restarts' random joint positions: SplitMix64 (Steele, Lea & Flood 2014), seeded from
//! the request. Written here rather than taken from a crate because its sequence is part of
//! pose IK's contract (the same request gives the same answer, on every machine and after
//! every dependency update), and the generator is five lines.

/// SplitMix64: 64 bits of state, full period, passes BigCrush; ample for restart positions.
#[derive(Debug, Clone)]
pub(crate) struct SplitMix64(u64);

impl SplitMix64 {
    /// A generator whose state is mixed from `words` (the request's numbers as bits), so that
    /// every input bit changes the sequence.
    pub(crate) fn from_words(words: impl IntoIterator<Item = u64>) -> Self {
        // Any fixed start will do; this is the fraction of √2 (SHA-512's first word).
        let mut state = Self(0x6A09_E667_F3BC_C908);
        for word in words {
            state.0 ^= word;
            state.next();
        }
        state
    }

    pub(crate) fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in [0, 1): the top 53 bits.
    pub(crate) fn unit(&mut self) -> f64 {
        (self.next() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }
}
