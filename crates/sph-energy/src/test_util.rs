//! Helpers shared by the unit tests.

/// A 64-bit linear congruential generator (Knuth's MMIX constants): uniform in [0, 1), the same
/// sequence on every machine, so that tests on random particles are reproducible.
pub fn lcg(s: &mut u64) -> f64 {
    *s = s
        .wrapping_mul(6364136223846793005)
        .wrapping_add(1442695040888963407);
    (*s >> 11) as f64 / (1u64 << 53) as f64
}
