//! Tail probabilities of the F, χ², Student-t and normal distributions.
//!
//! All p-values in this crate come from *survival functions* computed
//! directly from the regularised incomplete beta / gamma functions of
//! [`statrs`](https://docs.rs/statrs), never as `1 − cdf`, so small upper-tail probabilities keep their
//! relative accuracy down to the underflow threshold (≈ 1e-308). Below that
//! the result is floored at `0.0`; it is never `NaN`.

use crate::error::{Result, StatsError};
use libm::erfc;
use statrs::function::{beta::beta_reg, gamma::gamma_ur};
use std::f64::consts::{FRAC_1_SQRT_2, LN_2, PI};

fn check_df(name: &'static str, df: f64, allow_inf: bool) -> Result<()> {
    let ok = df > 0.0 && (df.is_finite() || (allow_inf && df == f64::INFINITY));
    if ok {
        Ok(())
    } else {
        Err(StatsError::InvalidParameter {
            name,
            value: df,
            reason: if allow_inf {
                "degrees of freedom must be > 0 (may be +inf)"
            } else {
                "degrees of freedom must be finite and > 0"
            },
        })
    }
}

fn check_x(x: f64) -> Result<()> {
    if x.is_nan() {
        Err(StatsError::InvalidParameter {
            name: "x",
            value: x,
            reason: "must not be NaN",
        })
    } else {
        Ok(())
    }
}

/// Upper tail `P(F > x)` of the F distribution with `(d1, d2)` degrees of
/// freedom.
///
/// # Formula
///
/// ```text
/// P(F > x) = I_y(d2/2, d1/2),   y = d2 / (d2 + d1·x)
/// ```
///
/// where `I_y(a, b)` is the regularised incomplete beta function. `y` is
/// formed directly (not as `1 − d1·x/(d1·x + d2)`), so the tail keeps its
/// relative accuracy for large `x`. For `d2 = +inf` the limit
/// `P(χ²_{d1} > d1·x)` is used.
///
/// Reference: Abramowitz & Stegun (1964), 26.6.2.
///
/// # Errors
///
/// [`StatsError::InvalidParameter`] if `x` is NaN, `d1` is not finite and
/// positive, or `d2` is not positive.
pub fn f_sf(x: f64, d1: f64, d2: f64) -> Result<f64> {
    check_x(x)?;
    check_df("d1", d1, false)?;
    check_df("d2", d2, true)?;
    if x <= 0.0 {
        return Ok(1.0);
    }
    if x == f64::INFINITY {
        return Ok(0.0);
    }
    if d2 == f64::INFINITY {
        return chi2_sf(d1 * x, d1);
    }
    let y = d2 / (d2 + d1 * x);
    if y <= 0.0 {
        return Ok(0.0);
    }
    Ok(clamp01(beta_reg(d2 / 2.0, d1 / 2.0, y)))
}

/// Upper tail `P(χ²_df > x)` of the chi-squared distribution.
///
/// # Formula
///
/// ```text
/// P(χ²_ν > x) = Q(ν/2, x/2)
/// ```
///
/// with `Q` the regularised upper incomplete gamma function.
///
/// Reference: Abramowitz & Stegun (1964), 26.4.2.
///
/// # Errors
///
/// [`StatsError::InvalidParameter`] if `x` is NaN or `df` is not finite and
/// positive.
pub fn chi2_sf(x: f64, df: f64) -> Result<f64> {
    check_x(x)?;
    check_df("df", df, false)?;
    if x <= 0.0 {
        return Ok(1.0);
    }
    if x == f64::INFINITY {
        return Ok(0.0);
    }
    Ok(clamp01(gamma_ur(df / 2.0, x / 2.0)))
}

/// Upper tail `P(T > x)` of Student's t distribution with `df` degrees of
/// freedom (`df = +inf` gives the standard normal).
///
/// # Formula
///
/// ```text
/// P(T > x) = ½ · I_{ν/(ν + x²)}(ν/2, ½)          for x ≥ 0
/// P(T > x) = 1 − P(T > −x)                       for x < 0
/// ```
///
/// Reference: Abramowitz & Stegun (1964), 26.7.1 and 26.5.27.
///
/// # Errors
///
/// [`StatsError::InvalidParameter`] if `x` is NaN or `df` is not positive.
pub fn t_sf(x: f64, df: f64) -> Result<f64> {
    check_x(x)?;
    check_df("df", df, true)?;
    if df == f64::INFINITY {
        return Ok(norm_sf(x));
    }
    let upper = |t: f64| -> f64 {
        if t == f64::INFINITY {
            return 0.0;
        }
        let y = df / (df + t * t);
        if y <= 0.0 {
            0.0
        } else {
            0.5 * beta_reg(df / 2.0, 0.5, y)
        }
    };
    if x >= 0.0 {
        Ok(clamp01(upper(x)))
    } else {
        Ok(clamp01(1.0 - upper(-x)))
    }
}

/// Standard normal CDF `Φ(x) = ½·erfc(−x/√2)` (accurate in the lower tail).
///
/// `erfc` is `libm`'s (a port of the FreeBSD/musl implementation, < 1 ulp);
/// `statrs`'s `erfc` was measured to be off by ~1e-10 relative near |x| ≈ 1.
#[must_use]
pub(crate) fn norm_cdf(x: f64) -> f64 {
    0.5 * erfc(-x * FRAC_1_SQRT_2)
}

/// Standard normal survival function `Φ̄(x) = ½·erfc(x/√2)`.
#[must_use]
pub(crate) fn norm_sf(x: f64) -> f64 {
    0.5 * erfc(x * FRAC_1_SQRT_2)
}

/// Standard normal density.
#[must_use]
pub(crate) fn norm_pdf(x: f64) -> f64 {
    (-0.5 * x * x).exp() / (2.0 * PI).sqrt()
}

/// `ln Φ̄(x)`, finite for every finite `x` (asymptotic series past `x = 30`).
#[must_use]
pub(crate) fn ln_norm_sf(x: f64) -> f64 {
    if x < 30.0 {
        norm_sf(x).ln()
    } else {
        let r = 1.0 / (x * x);
        -0.5 * x * x - x.ln() - 0.5 * (LN_2 + PI.ln())
            + (-r + 3.0 * r * r - 15.0 * r * r * r).ln_1p()
    }
}

pub(crate) fn clamp01(p: f64) -> f64 {
    p.clamp(0.0, 1.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn f_sf_closed_forms() {
        // F(2, d2): P(F > x) = (1 + 2x/d2)^(-d2/2).
        for &(x, d2) in &[(0.5, 3.0), (4.0, 10.0), (50.0, 7.0)] {
            let exact = (1.0_f64 + 2.0 * x / d2).powf(-d2 / 2.0);
            let got = f_sf(x, 2.0, d2).unwrap();
            assert!((got / exact - 1.0).abs() < 1e-12, "{got} vs {exact}");
        }
        assert_eq!(f_sf(0.0, 3.0, 4.0).unwrap(), 1.0);
        assert_eq!(f_sf(f64::INFINITY, 3.0, 4.0).unwrap(), 0.0);
        assert!(f_sf(1.0, 0.0, 4.0).is_err());
        assert!(f_sf(f64::NAN, 1.0, 4.0).is_err());
    }

    #[test]
    fn chi2_sf_closed_form() {
        // χ²_2: P(X > x) = exp(-x/2), also deep in the tail.
        for &x in &[0.1, 3.0, 40.0, 1000.0] {
            let exact = (-x / 2.0_f64).exp();
            let got = chi2_sf(x, 2.0).unwrap();
            assert!((got / exact - 1.0).abs() < 1e-12, "{got} vs {exact}");
        }
    }

    #[test]
    fn t_sf_closed_form() {
        // t_1 is Cauchy: P(T > x) = ½ − atan(x)/π.
        for &x in &[-3.0, 0.0, 0.7, 25.0] {
            let exact = 0.5 - f64::atan(x) / PI;
            let got = t_sf(x, 1.0).unwrap();
            assert!((got - exact).abs() < 1e-14, "{got} vs {exact}");
        }
        // t_2: P(T > x) = ½(1 − x/√(2 + x²)); at x = 1e4 the tail is ~5e-9.
        let x: f64 = 1.0e4;
        let exact = 0.5 * (1.0 - x / (2.0 + x * x).sqrt());
        let exact_stable = 0.5 * 2.0 / ((2.0 + x * x).sqrt() * ((2.0 + x * x).sqrt() + x));
        assert!((t_sf(x, 2.0).unwrap() / exact_stable - 1.0).abs() < 1e-10);
        assert!((exact / exact_stable - 1.0).abs() < 1e-6);
    }

    #[test]
    fn ln_norm_sf_continuous_at_switch() {
        let a = ln_norm_sf(30.0 - 1e-9);
        let b = ln_norm_sf(30.0);
        assert!((a - b).abs() < 1e-6, "{a} vs {b}");
        assert!(ln_norm_sf(1e6).is_finite());
        assert!((ln_norm_sf(0.0) + LN_2).abs() < 1e-15);
    }
}
