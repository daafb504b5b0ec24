//! A small deterministic generator for the unit tests' random states.

/// Uniform numbers in [-1, 1) from a xorshift64 generator with the given seed.
pub fn uniform_pm1(mut seed: u64) -> impl FnMut() -> f64 {
    move || {
        seed ^= seed << 13;
        seed ^= seed >> 7;
        seed ^= seed << 17;
        (seed >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
    }
}
