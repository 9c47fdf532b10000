//! Runtime dispatch of the estimators' hot methods to a copy compiled for
//! AVX2.
//!
//! The portable build targets the x86-64 baseline (SSE2: two `f64` lanes).
//! With the `std` feature on x86-64, the update and the moments of both
//! estimators (with the Cholesky factorisation, the sigma-point pass and the
//! EKF's products, all inlined into them) also exist as a copy compiled
//! with `#[target_feature(enable = "avx2")]` (four lanes), chosen per call by
//! [`avx2_in_use`]: a CPUID test that `std` caches.
//!
//! **The copy computes the same bits.** Rust never contracts `a * b + c`
//! into a fused multiply–add without an explicit `mul_add`, and never
//! reassociates a floating-point sum; the vectoriser only runs more of the
//! same lane-wise operations at once. Every result is therefore the
//! portable code's, bit for bit (tested: both copies of both estimators
//! compared bit for bit over 400 steps, and the golden runs, made with the
//! portable code, pass with the AVX2 copy; FMA is not enabled, so not even
//! an explicit `mul_add` would differ).
//!
//! Hand-written rather than from a crate (`multiversion`, `pulp`): the
//! dispatch is four methods and one cached test, and it must build
//! `no_std` (where it is compiled out: without `std` the portable code
//! runs, or whatever `-C target-feature` the build was given).

#[cfg(all(feature = "std", target_arch = "x86_64"))]
use core::sync::atomic::{AtomicBool, Ordering};

#[cfg(all(feature = "std", target_arch = "x86_64"))]
static PORTABLE: AtomicBool = AtomicBool::new(false);

/// Whether the estimators run their AVX2 copy: `std` on x86-64, a CPU (and
/// OS) with AVX2, and [`force_portable`] not set.
#[inline]
#[must_use]
pub fn avx2_in_use() -> bool {
    #[cfg(all(feature = "std", target_arch = "x86_64"))]
    {
        std::is_x86_feature_detected!("avx2") && !PORTABLE.load(Ordering::Relaxed)
    }
    #[cfg(not(all(feature = "std", target_arch = "x86_64")))]
    {
        false
    }
}

/// Makes every estimator in the process run its portable copy (`true`) or
/// the fastest copy the CPU has (`false`, the default). For benchmarks and
/// tests that compare the two: the results are the same bits either way.
pub fn force_portable(portable: bool) {
    #[cfg(all(feature = "std", target_arch = "x86_64"))]
    PORTABLE.store(portable, Ordering::Relaxed);
    #[cfg(not(all(feature = "std", target_arch = "x86_64")))]
    let _ = portable;
}

/// The body of a dispatched method: `$self.$avx(args)` (the copy compiled
/// for AVX2) when [`avx2_in_use`], else `$self.$body(args)`.
macro_rules! dispatch {
    ($self:ident, $body:ident, $avx:ident, ($($arg:expr),*)) => {{
        #[cfg(all(feature = "std", target_arch = "x86_64"))]
        {
            if $crate::simd::avx2_in_use() {
                // The crate's only `unsafe`: calling a function compiled for
                // a CPU feature is undefined behaviour on a CPU without it.
                // SAFETY: `$avx` only differs from `$body` by being compiled
                // with AVX2, which the CPU was just checked to have.
                #[allow(unsafe_code)]
                return unsafe { $self.$avx($($arg),*) };
            }
        }
        $self.$body($($arg),*)
    }};
}
pub(crate) use dispatch;
