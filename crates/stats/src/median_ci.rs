//! A distribution-free confidence interval of the median from order
//! statistics.

use statrs::distribution::{Binomial, DiscreteCDF};

/// The ranks `(l, u)` (1-based) of the distribution-free confidence
/// interval `[x_(l), x_(u)]` of the median of `n` observations at level
/// `level` (e.g. 0.95): with `X ~ Bin(n, ½)`, `l` is the largest rank with
/// `P(X ≤ l − 1) ≤ (1 − level)/2` and `u = n + 1 − l`, so that
/// `P(x_(l) ≤ median ≤ x_(u)) = 1 − 2 P(X ≤ l − 1) ≥ level` for any
/// continuous distribution (Conover, *Practical Nonparametric Statistics*,
/// 3rd ed., §3.2; the ranks of his Table A3). `None` when no interval
/// reaches `level` (`n` too small: below 6 at 95 %) or `level` is not in
/// `(0, 1)`.
#[must_use]
pub fn median_ci_ranks(n: usize, level: f64) -> Option<(usize, usize)> {
    if n == 0 || !(level > 0.0 && level < 1.0) {
        return None;
    }
    let b = Binomial::new(0.5, n as u64).ok()?;
    let tail = (1.0 - level) / 2.0;
    // P(X ≤ l − 1) grows with l: the largest l at or below the tail.
    let mut l = 0usize;
    while l < n.div_ceil(2) && b.cdf(l as u64) <= tail {
        l += 1;
    }
    (l >= 1).then_some((l, n + 1 - l))
}

/// The distribution-free confidence interval `[x_(l), x_(u)]` of the median
/// of `data` at `level` ([`median_ci_ranks`]). `data` may hold `+∞` (a
/// diverged run's cost: the worst), never `NaN`; `None` for too few
/// observations or a `NaN`.
#[must_use]
pub fn median_ci(data: &[f64], level: f64) -> Option<(f64, f64)> {
    if data.iter().any(|v| v.is_nan()) {
        return None;
    }
    let (l, u) = median_ci_ranks(data.len(), level)?;
    let mut sorted = data.to_vec();
    crate::sort_total(&mut sorted);
    Some((sorted[l - 1], sorted[u - 1]))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Conover's Table A3 and `scipy.stats.binom.ppf(0.025, n, 0.5)` (l − 1 + 1):
    /// the 95 % ranks for n = 6, 10, 20, 50, 100, 500.
    #[test]
    fn the_ranks_are_the_tables() {
        for (n, l, u) in [
            (6, 1, 6),
            (10, 2, 9),
            (20, 6, 15),
            (50, 18, 33),
            (100, 40, 61),
            (500, 228, 273),
        ] {
            assert_eq!(median_ci_ranks(n, 0.95), Some((l, u)), "n = {n}");
        }
        assert_eq!(median_ci_ranks(5, 0.95), None);
        assert_eq!(median_ci_ranks(0, 0.95), None);
        assert_eq!(median_ci_ranks(10, f64::NAN), None);
        assert_eq!(median_ci_ranks(10, 1.0), None);
    }

    /// The coverage `1 − 2 P(X ≤ l − 1)` reaches the level, and one rank
    /// further in would not.
    #[test]
    fn the_interval_is_the_narrowest_that_covers() {
        for n in 6..300usize {
            let (l, u) = median_ci_ranks(n, 0.95).unwrap();
            let b = Binomial::new(0.5, n as u64).unwrap();
            assert!(2.0 * b.cdf(l as u64 - 1) <= 0.05, "n = {n}");
            assert!(
                2.0 * b.cdf(l as u64) > 0.05 || l == n.div_ceil(2),
                "n = {n}"
            );
            assert_eq!(u, n + 1 - l);
        }
    }

    #[test]
    fn the_interval_holds_infinities_and_refuses_nan() {
        let mut v: Vec<f64> = (1..=20).map(f64::from).collect();
        assert_eq!(median_ci(&v, 0.95), Some((6.0, 15.0)));
        v[19] = f64::INFINITY;
        v[18] = f64::INFINITY;
        assert_eq!(median_ci(&v, 0.95), Some((6.0, 15.0)));
        v.reverse();
        assert_eq!(median_ci(&v, 0.95), Some((6.0, 15.0)));
        v[0] = f64::NAN;
        assert_eq!(median_ci(&v, 0.95), None);
    }
}
