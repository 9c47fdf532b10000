//! One-way tests across `k ≥ 2` independent groups.
//!
//! Notation used in every formula below: group `i` has `nᵢ` observations
//! `x_ij`, mean `x̄ᵢ` and variance `sᵢ²` (denominator `nᵢ − 1`);
//! `N = Σnᵢ`, `k` is the number of groups and `x̄ = Σnᵢx̄ᵢ/N` the grand mean.

use crate::describe::{mean, mean_var};
use crate::dist::{chi2_sf, f_sf};
use crate::error::{Result, StatsError};
use crate::validate::{check_groups, with_safe_scale};
use serde::Serialize;

/// Result of a test whose statistic is referred to an `F(df1, df2)`
/// distribution. `p = P(F > statistic)`, floored at 0 on underflow.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct FTest {
    /// The F statistic.
    pub statistic: f64,
    /// Numerator degrees of freedom.
    pub df1: f64,
    /// Denominator degrees of freedom (non-integer for Welch and
    /// Brown–Forsythe).
    pub df2: f64,
    /// Upper-tail p-value.
    pub p: f64,
}

/// Result of a test whose statistic is referred to a `χ²(df)` distribution.
/// `p = P(χ² > statistic)`, floored at 0 on underflow.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ChiSquareTest {
    /// The test statistic.
    pub statistic: f64,
    /// Degrees of freedom.
    pub df: f64,
    /// Upper-tail p-value.
    pub p: f64,
}

struct GroupStats {
    n: Vec<f64>,
    mean: Vec<f64>,
    var: Vec<f64>,
    total: f64,
}

fn group_stats(groups: &[&[f64]]) -> GroupStats {
    let mut st = GroupStats {
        n: Vec::with_capacity(groups.len()),
        mean: Vec::with_capacity(groups.len()),
        var: Vec::with_capacity(groups.len()),
        total: 0.0,
    };
    for g in groups {
        let (m, v) = mean_var(g);
        st.n.push(g.len() as f64);
        st.mean.push(m);
        st.var.push(v);
        st.total += g.len() as f64;
    }
    st
}

/// Grand mean `Σnᵢx̄ᵢ/N`, itself corrected once for rounding.
fn grand_mean(st: &GroupStats) -> f64 {
    let m0: f64 = st.n.iter().zip(&st.mean).map(|(n, m)| n * m).sum::<f64>() / st.total;
    let corr: f64 =
        st.n.iter()
            .zip(&st.mean)
            .map(|(n, m)| n * (m - m0))
            .sum::<f64>()
            / st.total;
    m0 + corr
}

/// Checks `groups` (at least two, each of at least two finite values) for
/// `test`, then runs `f` on their [`GroupStats`], computed on a safe scale
/// ([`with_safe_scale`]).
fn on_group_stats<T>(
    test: &'static str,
    groups: &[&[f64]],
    f: impl FnOnce(&GroupStats) -> Result<T>,
) -> Result<T> {
    check_groups(test, groups, 2)?;
    with_safe_scale(groups, |groups, _scale| f(&group_stats(groups)))
}

/// The between-group sum of squares `Σ nᵢ (x̄ᵢ − x̄)²`, `x̄` the grand
/// mean ([`grand_mean`]): the numerator of the ANOVA and Brown-Forsythe `F`.
fn between_squares(st: &GroupStats) -> f64 {
    let xbar = grand_mean(st);
    st.n.iter()
        .zip(&st.mean)
        .map(|(n, m)| n * (m - xbar) * (m - xbar))
        .sum()
}

fn ftest(test: &'static str, statistic: f64, df1: f64, df2: f64) -> Result<FTest> {
    finite(test, statistic)?;
    if df2.is_nan() || df2 <= 0.0 {
        return Err(overflow(test));
    }
    Ok(FTest {
        statistic,
        df1,
        df2,
        p: f_sf(statistic, df1, df2)?,
    })
}

fn overflow(test: &'static str) -> StatsError {
    StatsError::Degenerate {
        test,
        reason: "the statistic over- or underflowed (rescale the data)",
    }
}

/// Guards against non-finite intermediate results (a last line of defence:
/// extreme magnitudes are rescaled before the tests run).
pub(crate) fn finite(test: &'static str, x: f64) -> Result<f64> {
    if x.is_finite() {
        Ok(x)
    } else {
        Err(overflow(test))
    }
}

/// Levene's test for equality of variances, mean-centred (Levene 1960), as
/// `scipy.stats.levene(*groups, center='mean')` and SPSS's "Based on Mean"
/// row.
///
/// # Formula
///
/// With `z_ij = |x_ij − x̄ᵢ|`, group means `z̄ᵢ` and overall mean `z̄`:
///
/// ```text
/// W = (N − k) Σ nᵢ (z̄ᵢ − z̄)²  /  ((k − 1) Σᵢ Σⱼ (z_ij − z̄ᵢ)²),
/// W ~ F(k − 1, N − k) under H₀.
/// ```
///
/// Reference: Levene, H. (1960), in *Contributions to Probability and
/// Statistics*, Stanford Univ. Press, 278–292.
///
/// # Errors
///
/// * [`StatsError::TooFewGroups`] for fewer than 2 groups.
/// * [`StatsError::GroupTooSmall`] for a group with `n < 2`.
/// * [`StatsError::NonFinite`] for NaN/infinite data.
/// * [`StatsError::Degenerate`] if `Σ(z_ij − z̄ᵢ)² = 0` up to rounding
///   (below `(64ε)²·Σz_ij²`; e.g. every group has two values, or every group
///   is constant).
pub fn levene(groups: &[&[f64]]) -> Result<FTest> {
    const TEST: &str = "Levene";
    check_groups(TEST, groups, 2)?;
    with_safe_scale(groups, |groups, _scale| {
        let k = groups.len() as f64;
        let mut zbar = Vec::with_capacity(groups.len());
        let mut nn = Vec::with_capacity(groups.len());
        let mut within = 0.0;
        let mut z_sq = 0.0;
        let mut total_n = 0.0;
        for g in groups {
            let m = mean(g);
            let z: Vec<f64> = g.iter().map(|x| (x - m).abs()).collect();
            let zm = mean(&z);
            within += z.iter().map(|v| (v - zm) * (v - zm)).sum::<f64>();
            z_sq += z.iter().map(|v| v * v).sum::<f64>();
            zbar.push(zm);
            nn.push(g.len() as f64);
            total_n += g.len() as f64;
        }
        // Zero up to rounding (e.g. groups of two values, whose two
        // deviations are equal in exact arithmetic) counts as zero.
        let tiny = 64.0 * f64::EPSILON;
        if within <= tiny * tiny * z_sq {
            return Err(StatsError::Degenerate {
                test: TEST,
                reason: "the absolute deviations have no within-group spread",
            });
        }
        let zall: f64 = nn.iter().zip(&zbar).map(|(n, z)| n * z).sum::<f64>() / total_n;
        let between: f64 = nn
            .iter()
            .zip(&zbar)
            .map(|(n, z)| n * (z - zall) * (z - zall))
            .sum();
        let df1 = k - 1.0;
        let df2 = total_n - k;
        ftest(TEST, df2 * between / (df1 * within), df1, df2)
    })
}

/// Welch's (1951) heteroscedastic one-way ANOVA, as R's
/// `oneway.test(var.equal = FALSE)`, `pingouin.welch_anova` and SPSS's
/// "Welch" row of *Robust Tests of Equality of Means*.
///
/// # Formula
///
/// ```text
/// wᵢ = nᵢ / sᵢ²,   W = Σwᵢ,   x̃ = Σwᵢx̄ᵢ / W
/// Λ  = 3 Σ (1 − wᵢ/W)² / (nᵢ − 1)  /  (k² − 1)
/// F  = [Σwᵢ(x̄ᵢ − x̃)² / (k − 1)]  /  [1 + 2(k − 2)Λ/3]
/// F ~ F(k − 1, 1/Λ) under H₀.
/// ```
///
/// Reference: Welch, B. L. (1951), "On the comparison of several mean
/// values: an alternative approach", *Biometrika* 38, 330–336.
///
/// # Errors
///
/// * [`StatsError::TooFewGroups`], [`StatsError::GroupTooSmall`] (`n < 2`),
///   [`StatsError::NonFinite`].
/// * [`StatsError::ZeroVariance`] if a group is constant (its weight
///   `nᵢ/sᵢ²` is infinite).
pub fn welch_anova(groups: &[&[f64]]) -> Result<FTest> {
    const TEST: &str = "Welch ANOVA";
    on_group_stats(TEST, groups, |st| {
        if let Some(g) = st.var.iter().position(|&v| v <= 0.0) {
            return Err(StatsError::ZeroVariance {
                test: TEST,
                group: g,
            });
        }
        let k = groups.len() as f64;
        let w: Vec<f64> = st.n.iter().zip(&st.var).map(|(n, v)| n / v).collect();
        let wsum: f64 = w.iter().sum();
        let xt: f64 = w.iter().zip(&st.mean).map(|(w, m)| w * m).sum::<f64>() / wsum;
        let ss: f64 = w
            .iter()
            .zip(&st.mean)
            .map(|(w, m)| w * (m - xt) * (m - xt))
            .sum();
        let lam_sum: f64 = w
            .iter()
            .zip(&st.n)
            .map(|(w, n)| {
                let r = 1.0 - w / wsum;
                r * r / (n - 1.0)
            })
            .sum();
        let lambda = 3.0 * lam_sum / (k * k - 1.0);
        let df1 = k - 1.0;
        let df2 = if lambda > 0.0 {
            1.0 / lambda
        } else {
            f64::INFINITY
        };
        let f = (ss / df1) / (1.0 + 2.0 * (k - 2.0) * lambda / 3.0);
        ftest(TEST, f, df1, df2)
    })
}

/// Brown–Forsythe (1974) test for equality of **means** (the `F*` statistic;
/// SPSS's "Brown-Forsythe" row of *Robust Tests of Equality of Means*, R's
/// `onewaytests::bf.test`). This is *not* the median-centred Levene test of
/// variances that is also called "Brown–Forsythe".
///
/// # Formula
///
/// ```text
/// F* = Σ nᵢ (x̄ᵢ − x̄)²  /  Σ (1 − nᵢ/N) sᵢ²,          df1 = k − 1
/// cᵢ = (1 − nᵢ/N) sᵢ² / Σⱼ (1 − nⱼ/N) sⱼ²
/// 1/df2 = Σ cᵢ² / (nᵢ − 1)                           (Satterthwaite)
/// F* ~ F(df1, df2) under H₀.
/// ```
///
/// For equal `nᵢ`, `F*` equals the classical ANOVA `F` (only `df2`
/// differs).
///
/// Reference: Brown, M. B. & Forsythe, A. B. (1974), "The small sample
/// behavior of some statistics which test the equality of several means",
/// *Technometrics* 16, 129–132.
///
/// # Errors
///
/// * [`StatsError::TooFewGroups`], [`StatsError::GroupTooSmall`] (`n < 2`),
///   [`StatsError::NonFinite`].
/// * [`StatsError::Degenerate`] if every group is constant (zero
///   denominator). A single constant group is allowed by the formula (its
///   `cᵢ` is 0); note that SPSS declines to print the robust tests when any
///   group has zero variance.
pub fn brown_forsythe_means(groups: &[&[f64]]) -> Result<FTest> {
    const TEST: &str = "Brown-Forsythe (means)";
    on_group_stats(TEST, groups, |st| {
        let num = between_squares(st);
        let terms: Vec<f64> =
            st.n.iter()
                .zip(&st.var)
                .map(|(n, v)| (1.0 - n / st.total) * v)
                .collect();
        let den: f64 = terms.iter().sum();
        if den <= 0.0 {
            return Err(StatsError::Degenerate {
                test: TEST,
                reason: "every group has zero variance",
            });
        }
        let inv_df2: f64 = terms
            .iter()
            .zip(&st.n)
            .map(|(t, n)| {
                let c = t / den;
                c * c / (n - 1.0)
            })
            .sum();
        let df1 = groups.len() as f64 - 1.0;
        ftest(TEST, num / den, df1, 1.0 / inv_df2)
    })
}

/// Classical one-way ANOVA (Fisher), as `scipy.stats.f_oneway`.
///
/// # Formula
///
/// ```text
/// F = [Σ nᵢ (x̄ᵢ − x̄)² / (k − 1)]  /  [Σ (nᵢ − 1) sᵢ² / (N − k)],
/// F ~ F(k − 1, N − k) under H₀.
/// ```
///
/// Reference: Fisher, R. A. (1925), *Statistical Methods for Research
/// Workers*, §44; any ANOVA text.
///
/// # Errors
///
/// * [`StatsError::TooFewGroups`], [`StatsError::GroupTooSmall`] (`n < 2`),
///   [`StatsError::NonFinite`].
/// * [`StatsError::Degenerate`] if every group is constant.
pub fn one_way_anova(groups: &[&[f64]]) -> Result<FTest> {
    const TEST: &str = "one-way ANOVA";
    on_group_stats(TEST, groups, |st| {
        let ssb = between_squares(st);
        let ssw: f64 = st.n.iter().zip(&st.var).map(|(n, v)| (n - 1.0) * v).sum();
        if ssw <= 0.0 {
            return Err(StatsError::Degenerate {
                test: TEST,
                reason: "every group has zero variance",
            });
        }
        let df1 = groups.len() as f64 - 1.0;
        let df2 = st.total - groups.len() as f64;
        ftest(TEST, (ssb / df1) / (ssw / df2), df1, df2)
    })
}

/// Kruskal–Wallis rank test with the tie correction, as
/// `scipy.stats.kruskal` and SPSS's independent-samples Kruskal–Wallis.
///
/// # Formula
///
/// All `N` values are ranked together (ties get the average rank); `R̄ᵢ` is
/// the mean rank of group `i` and `tₘ` the size of the `m`-th tie group.
///
/// ```text
/// H  = 12 / (N(N + 1)) · Σ nᵢ (R̄ᵢ − (N + 1)/2)²
///    ( = 12/(N(N+1)) Σ Rᵢ²/nᵢ − 3(N + 1) )
/// C  = 1 − Σ (tₘ³ − tₘ) / (N³ − N)
/// H' = H / C  ~  χ²(k − 1) under H₀.
/// ```
///
/// Reference: Kruskal, W. H. & Wallis, W. A. (1952), "Use of ranks in
/// one-criterion variance analysis", *JASA* 47, 583–621, eqs. (1.1), (1.5).
///
/// # Errors
///
/// * [`StatsError::TooFewGroups`], [`StatsError::NonFinite`].
/// * [`StatsError::GroupTooSmall`] for an empty group (a group of one value
///   is allowed).
/// * [`StatsError::Degenerate`] if all `N` values are equal (`C = 0`).
pub fn kruskal_wallis(groups: &[&[f64]]) -> Result<ChiSquareTest> {
    const TEST: &str = "Kruskal-Wallis";
    check_groups(TEST, groups, 1)?;
    with_safe_scale(groups, |groups, _scale| {
        let mut pooled: Vec<(f64, usize)> = groups
            .iter()
            .enumerate()
            .flat_map(|(g, d)| d.iter().map(move |&x| (x, g)))
            .collect();
        // A run of equal values shares one rank whichever order its members
        // are in, so each group's rank sum is the same bits.
        crate::sort_by_total_key(&mut pooled, |p| p.0);
        let n_total = pooled.len();
        let nf = n_total as f64;
        let mut rank_sum = vec![0.0; groups.len()];
        let mut ties = 0.0;
        let mut i = 0;
        while i < n_total {
            let mut j = i + 1;
            while j < n_total && pooled[j].0 == pooled[i].0 {
                j += 1;
            }
            // positions i..j (0-based) share the average of ranks i+1..=j.
            let avg = 0.5 * ((i + 1) + j) as f64;
            for item in &pooled[i..j] {
                rank_sum[item.1] += avg;
            }
            let t = (j - i) as f64;
            ties += t * t * t - t;
            i = j;
        }
        let c = 1.0 - ties / (nf * nf * nf - nf);
        if c <= 0.0 {
            return Err(StatsError::Degenerate {
                test: TEST,
                reason: "all observations are equal",
            });
        }
        let centre = 0.5 * (nf + 1.0);
        let s: f64 = groups
            .iter()
            .zip(&rank_sum)
            .map(|(g, r)| {
                let ni = g.len() as f64;
                let d = r / ni - centre;
                ni * d * d
            })
            .sum();
        let h = finite(TEST, 12.0 / (nf * (nf + 1.0)) * s / c)?;
        let df = groups.len() as f64 - 1.0;
        Ok(ChiSquareTest {
            statistic: h,
            df,
            p: chi2_sf(h, df)?,
        })
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn balanced_bf_equals_anova_f() {
        let a = [1.0, 2.0, 4.0, 7.0];
        let b = [2.0, 2.5, 3.0, 9.0];
        let c = [5.0, 6.0, 6.5, 8.0];
        let g: [&[f64]; 3] = [&a, &b, &c];
        let bf = brown_forsythe_means(&g).unwrap();
        let an = one_way_anova(&g).unwrap();
        assert!((bf.statistic / an.statistic - 1.0).abs() < 1e-13);
        assert_eq!(bf.df1, 2.0);
        assert_eq!(an.df2, 9.0);
    }

    #[test]
    fn kruskal_hand_example() {
        // ranks: a = {1, 2}, b = {3, 4}; H = 12/20·(2·1 + 2·1) = 2.4, no ties.
        let a = [1.0, 2.0];
        let b = [3.0, 4.0];
        let r = kruskal_wallis(&[&a, &b]).unwrap();
        assert!((r.statistic - 2.4).abs() < 1e-14);
        assert_eq!(r.df, 1.0);
    }

    #[test]
    fn welch_two_groups_is_welch_t_squared() {
        let a = [3.1, 4.7, 2.2, 5.9, 4.0];
        let b = [6.3, 8.8, 7.1, 12.4, 5.0, 9.9];
        let w = welch_anova(&[&a, &b]).unwrap();
        let t = crate::posthoc::welch_t(&a, &b).unwrap();
        assert!((w.statistic / (t.statistic * t.statistic) - 1.0).abs() < 1e-12);
        assert!((w.df2 / t.df - 1.0).abs() < 1e-12);
        assert!((w.p / t.p - 1.0).abs() < 1e-10);
    }
}
