//! Descriptive statistics of one sample.

use crate::error::{Result, StatsError};
use crate::validate::check_finite;
use serde::Serialize;

/// Descriptive statistics of one sample (see [`describe`]).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Describe {
    /// Number of observations.
    pub n: usize,
    /// Arithmetic mean.
    pub mean: f64,
    /// Sample variance with the `n − 1` denominator.
    pub variance: f64,
    /// Sample standard deviation, `√variance`.
    pub sd: f64,
    /// Smallest value.
    pub min: f64,
    /// First quartile (R type 7, see [`quantile`]).
    pub q1: f64,
    /// Median (R type 7 at `p = ½`, the usual median).
    pub median: f64,
    /// Third quartile (R type 7).
    pub q3: f64,
    /// Interquartile range `q3 − q1`.
    pub iqr: f64,
    /// Largest value.
    pub max: f64,
    /// Bias-corrected skewness `G1`; `None` if `n < 3` or all values are equal.
    pub skewness: Option<f64>,
    /// Bias-corrected excess kurtosis `G2`; `None` if `n < 4` or all values
    /// are equal.
    pub kurtosis: Option<f64>,
}

/// Descriptive statistics of `data`.
///
/// # Formulas
///
/// With `x̄ = Σx/n` and the central moments `m_r = Σ(x − x̄)^r / n`:
///
/// ```text
/// variance = Σ(x − x̄)² / (n − 1)           sd = √variance
/// g1 = m3 / m2^(3/2)                         G1 = g1 · √(n(n−1)) / (n − 2)
/// g2 = m4 / m2² − 3                          G2 = (n−1) / ((n−2)(n−3)) · ((n+1)·g2 + 6)
/// ```
///
/// `G1` and `G2` are the bias-corrected sample skewness and excess kurtosis
/// reported by SPSS, Excel `SKEW`/`KURT`, and
/// `scipy.stats.skew(x, bias=False)` / `scipy.stats.kurtosis(x, bias=False)`.
/// The quartiles, median and IQR use the linear-interpolation quantile
/// (Hyndman & Fan type 7: R's default `quantile(type = 7)` and numpy's default
/// `percentile`), see [`quantile`]. Note that SPSS's *Explore* procedure
/// prints type-6 ("HAVERAGE") percentiles by default, which differ slightly
/// from type 7 for small `n`.
///
/// The mean is computed with a correction pass (`x̄ += Σ(x − x̄)/n`) and the
/// moments about that mean, so shifted data keep their precision; the data
/// are first scaled by a power of two (exactly) so that the power sums
/// cannot overflow.
///
/// Reference: Joanes, D. N. & Gill, C. A. (1998), "Comparing measures of
/// sample skewness and kurtosis", *The Statistician* 47, 183–189 (`G1`,
/// `G2`); Hyndman, R. J. & Fan, Y. (1996), "Sample quantiles in statistical
/// packages", *The American Statistician* 50, 361–365 (type 7).
///
/// # Errors
///
/// * [`StatsError::GroupTooSmall`] if `data.len() < 2`.
/// * [`StatsError::NonFinite`] if a value is NaN or infinite.
/// * [`StatsError::Degenerate`] if the variance itself overflows `f64`
///   (data spread beyond ~1e154).
pub fn describe(data: &[f64]) -> Result<Describe> {
    check_finite(0, data)?;
    let n = data.len();
    if n < 2 {
        return Err(StatsError::GroupTooSmall {
            test: "describe",
            group: 0,
            n,
            required: 2,
        });
    }
    let nf = n as f64;
    // Work on y = x / 2^e (exact) with max|y| in [1, 2), so sums of squares
    // and fourth powers cannot overflow or underflow for any finite data.
    let amax = data.iter().fold(0.0_f64, |m, x| m.max(x.abs()));
    let scale = if amax > 0.0 {
        2.0_f64.powi(amax.log2().floor() as i32)
    } else {
        1.0
    };
    let y: Vec<f64> = data.iter().map(|x| x / scale).collect();
    let mean_y = mean(&y);
    let (mut m2, mut m3, mut m4) = (0.0, 0.0, 0.0);
    for &v in &y {
        let d = v - mean_y;
        let d2 = d * d;
        m2 += d2;
        m3 += d2 * d;
        m4 += d2 * d2;
    }
    let mean = mean_y * scale;
    let variance = m2 / (nf - 1.0) * scale * scale;
    let sd = (m2 / (nf - 1.0)).sqrt() * scale;
    if !variance.is_finite() {
        return Err(StatsError::Degenerate {
            test: "describe",
            reason: "the variance is not representable in f64 (rescale the data)",
        });
    }
    m2 /= nf;
    m3 /= nf;
    m4 /= nf;

    let mut sorted = data.to_vec();
    crate::sort_total(&mut sorted);
    let min = sorted[0];
    let max = sorted[n - 1];
    let constant = min == max;
    let (q1, median, q3) = (
        quantile_sorted(&sorted, 0.25),
        quantile_sorted(&sorted, 0.5),
        quantile_sorted(&sorted, 0.75),
    );

    let skewness = (n >= 3 && !constant && m2 > 0.0).then(|| {
        let g1 = m3 / m2.powf(1.5);
        g1 * (nf * (nf - 1.0)).sqrt() / (nf - 2.0)
    });
    let iqr = q3 - q1;
    if !iqr.is_finite() {
        return Err(StatsError::Degenerate {
            test: "describe",
            reason: "the interquartile range overflows f64",
        });
    }
    let kurtosis = (n >= 4 && !constant && m2 > 0.0).then(|| {
        let g2 = m4 / (m2 * m2) - 3.0;
        (nf - 1.0) / ((nf - 2.0) * (nf - 3.0)) * ((nf + 1.0) * g2 + 6.0)
    });

    Ok(Describe {
        n,
        mean: if constant { min } else { mean },
        variance: if constant { 0.0 } else { variance },
        sd: if constant { 0.0 } else { sd },
        min,
        q1,
        median,
        q3,
        iqr,
        max,
        skewness,
        kurtosis,
    })
}

/// The `p`-quantile of `data` by linear interpolation (Hyndman & Fan type 7,
/// R's default, numpy's default `method="linear"`).
///
/// # Formula
///
/// With the sorted values `x₍₁₎ ≤ … ≤ x₍ₙ₎`, `h = (n − 1)·p` and
/// `j = ⌊h⌋`:
///
/// ```text
/// Q(p) = x₍ⱼ₊₁₎ + (h − j)·(x₍ⱼ₊₂₎ − x₍ⱼ₊₁₎)
/// ```
///
/// Reference: Hyndman & Fan (1996), definition 7.
///
/// # Errors
///
/// * [`StatsError::GroupTooSmall`] if `data` is empty.
/// * [`StatsError::NonFinite`] for NaN or infinite data.
/// * [`StatsError::InvalidParameter`] if `p` is not in `[0, 1]`.
pub fn quantile(data: &[f64], p: f64) -> Result<f64> {
    let sorted = sorted_for_quantile("quantile", data, p)?;
    Ok(quantile_sorted(&sorted, p))
}

/// Validates a quantile request and returns the data sorted.
fn sorted_for_quantile(test: &'static str, data: &[f64], p: f64) -> Result<Vec<f64>> {
    check_finite(0, data)?;
    if data.is_empty() {
        return Err(StatsError::GroupTooSmall {
            test,
            group: 0,
            n: 0,
            required: 1,
        });
    }
    if !(0.0..=1.0).contains(&p) {
        return Err(StatsError::InvalidParameter {
            name: "p",
            value: p,
            reason: "probability must be in [0, 1]",
        });
    }
    let mut sorted = data.to_vec();
    crate::sort_total(&mut sorted);
    Ok(sorted)
}

/// The `p`-quantile by Hyndman & Fan type 6 (`x₍(n+1)p₎`, numpy
/// `method="weibull"`, R `quantile(type = 6)`), the definition behind SPSS's
/// default *Explore* percentiles (`HAVERAGE`). Provided to reproduce SPSS
/// quartiles; [`describe`] itself uses type 7.
///
/// # Formula
///
/// With `h = (n + 1)·p` and `j = ⌊h⌋` (1-based order statistics):
///
/// ```text
/// Q(p) = x₍₁₎                               if h < 1
/// Q(p) = x₍ₙ₎                               if h ≥ n
/// Q(p) = x₍ⱼ₎ + (h − j)·(x₍ⱼ₊₁₎ − x₍ⱼ₎)       otherwise
/// ```
///
/// Reference: Hyndman & Fan (1996), definition 6.
///
/// # Errors
///
/// As [`quantile`].
pub fn quantile_type6(data: &[f64], p: f64) -> Result<f64> {
    let sorted = sorted_for_quantile("quantile_type6", data, p)?;
    let n = sorted.len();
    let h = (n as f64 + 1.0) * p;
    if h < 1.0 {
        return Ok(sorted[0]);
    }
    if h >= n as f64 {
        return Ok(sorted[n - 1]);
    }
    // h in [1, n): 0-based position h − 1 in [0, n − 1).
    Ok(quantile_sorted_at(&sorted, h - 1.0))
}

fn quantile_sorted(sorted: &[f64], p: f64) -> f64 {
    quantile_sorted_at(sorted, (sorted.len() - 1) as f64 * p)
}

/// Linear interpolation at 0-based fractional position `h ∈ [0, n − 1]`.
fn quantile_sorted_at(sorted: &[f64], h: f64) -> f64 {
    let n = sorted.len();
    let j = h.floor();
    let frac = h - j;
    let j = j as usize;
    if j + 1 >= n {
        return sorted[n - 1];
    }
    let (lo, hi) = (sorted[j], sorted[j + 1]);
    if frac == 0.0 {
        return lo;
    }
    // numpy's `_lerp`: interpolate from the nearer end (exact at both ends,
    // monotone); halve first if hi − lo would overflow.
    let diff = hi - lo;
    if diff.is_finite() {
        if frac < 0.5 {
            lo + diff * frac
        } else {
            hi - diff * (1.0 - frac)
        }
    } else {
        lo + 2.0 * frac * (0.5 * hi - 0.5 * lo)
    }
}

/// Mean with one correction pass (`x̄ = s/n`, then `x̄ += Σ(x − x̄)/n`).
pub(crate) fn mean(data: &[f64]) -> f64 {
    let nf = data.len() as f64;
    let m0 = data.iter().sum::<f64>() / nf;
    let corr = data.iter().map(|x| x - m0).sum::<f64>() / nf;
    m0 + corr
}

/// `(mean, variance with n − 1)`; variance is exactly 0 for constant data.
pub(crate) fn mean_var(data: &[f64]) -> (f64, f64) {
    let m = mean(data);
    let first = data[0];
    if data.iter().all(|&x| x == first) {
        return (first, 0.0);
    }
    let ss: f64 = data.iter().map(|x| (x - m) * (x - m)).sum();
    (m, ss / (data.len() as f64 - 1.0))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hand_computed_example() {
        // 1..=5: mean 3, variance 2.5, symmetric → G1 = 0;
        // g2 = (34/5)/(2²) − 3 = −1.3, G2 = 4/(3·2)·(6·(−1.3) + 6) = −1.2.
        let d = describe(&[5.0, 1.0, 4.0, 2.0, 3.0]).unwrap();
        assert_eq!(d.n, 5);
        assert_eq!(d.mean, 3.0);
        assert!((d.variance - 2.5).abs() < 1e-15);
        assert_eq!(
            (d.min, d.q1, d.median, d.q3, d.max),
            (1.0, 2.0, 3.0, 4.0, 5.0)
        );
        assert!(d.skewness.unwrap().abs() < 1e-15);
        assert!((d.kurtosis.unwrap() + 1.2).abs() < 1e-13);
    }

    /// R types 7 and 6 on `x = [10, 20, 30, 40]` (n = 4). Type 7: `h = 3p`,
    /// `p = 0.25` between x1 and x2 at 0.75. Type 6: `h = 5p`, `p = 0.25`
    /// gives `h = 1.25`, x1 + 0.25 (x2 − x1).
    #[test]
    fn type7_and_type6_examples() {
        type Quantile = fn(&[f64], f64) -> Result<f64>;
        let x = [10.0, 20.0, 30.0, 40.0];
        let cases: [(Quantile, &[(f64, f64)]); 2] = [
            (
                quantile,
                &[(0.25, 17.5), (0.5, 25.0), (1.0, 40.0), (0.0, 10.0)],
            ),
            (
                quantile_type6,
                &[
                    (0.25, 12.5),
                    (0.75, 37.5),
                    (0.1, 10.0),
                    (0.9, 40.0),
                    (0.5, 25.0),
                ],
            ),
        ];
        for (q, points) in cases {
            for &(p, want) in points {
                assert_eq!(q(&x, p).unwrap(), want, "p = {p}");
            }
        }
        assert!(quantile(&x, 1.5).is_err());
    }

    #[test]
    fn constant_sample_has_no_shape() {
        let d = describe(&[0.1, 0.1, 0.1, 0.1]).unwrap();
        assert_eq!(d.variance, 0.0);
        assert_eq!(d.mean, 0.1);
        assert_eq!(d.skewness, None);
        assert_eq!(d.kurtosis, None);
    }

    #[test]
    fn small_samples() {
        let d = describe(&[1.0, 2.0]).unwrap();
        assert_eq!(d.skewness, None);
        assert_eq!(d.kurtosis, None);
        let d = describe(&[1.0, 2.0, 4.0]).unwrap();
        assert!(d.skewness.is_some());
        assert_eq!(d.kurtosis, None);
        assert!(matches!(
            describe(&[1.0]),
            Err(StatsError::GroupTooSmall { n: 1, .. })
        ));
    }
}
