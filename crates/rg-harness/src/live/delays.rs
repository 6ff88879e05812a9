//! The random send delays of `--stream-jitter-us`.

/// Uniform random send delays for `--stream-jitter-us` (splitmix64: reproducible per start
/// time, and not worth a dependency).
pub(crate) struct SendDelays(u64);

impl SendDelays {
    pub(crate) fn new(seed: u64) -> Self {
        Self(seed)
    }

    /// A delay in `[0, max_us]` µs, in ns.
    pub(crate) fn next_ns(&mut self, max_us: f64) -> u64 {
        if max_us <= 0.0 {
            return 0;
        }
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^= z >> 31;
        ((z >> 11) as f64 / (1u64 << 53) as f64 * max_us * 1e3) as u64
    }
}
