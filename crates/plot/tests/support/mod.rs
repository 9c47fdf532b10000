//! Deterministic test data shared by the integration tests and the `sample` example
//! (which includes this file with `#[path]`).

// Each test crate (and the example) uses only part of this module.
#![allow(dead_code)]

/// A stream of uniform numbers in `[0, 1)` from a 64-bit LCG started at `seed`.
pub fn uniform(seed: u64) -> impl FnMut() -> f64 {
    let mut s = seed;
    move || {
        s = s
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (s >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// A deterministic, roughly normal sample: each value is the sum of twelve
/// [`uniform`] numbers minus 6.
pub fn normal_sample(n: usize, seed: u64) -> Vec<f64> {
    let mut u = uniform(seed);
    (0..n)
        .map(|_| (0..12).map(|_| u()).sum::<f64>() - 6.0)
        .collect()
}
