//! SplitMix64 (Steele, Lea and Flood 2014): a small, fast generator of 64-bit
//! words, and the finaliser used as a hash for index-addressed designs.

/// The SplitMix64 output function: a bijective mix of a 64-bit word, used as the
/// hash of index-addressed designs and keyed samples.
pub fn mix(mut z: u64) -> u64 {
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

/// A uniform number in [0, 1) from the top 53 bits of `x`.
pub(crate) fn unit(x: u64) -> f64 {
    (x >> 11) as f64 / (1u64 << 53) as f64
}

/// A SplitMix64 stream (the tests' source of random numbers).
#[cfg(test)]
pub(crate) struct SplitMix(u64);

#[cfg(test)]
impl SplitMix {
    pub(crate) fn new(seed: u64) -> Self {
        Self(seed)
    }

    pub(crate) fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        mix(self.0)
    }
}
