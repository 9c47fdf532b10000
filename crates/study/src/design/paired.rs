//! Paired comparisons between controllers over the same trials: wins and
//! the sign test.

use super::*;

/// The pairs of `pairs.csv`: UT vs EKF per mode, then dual vs cautious and
/// cautious vs HCE per scheme (the paper's claims).
pub const PAIRS: [(ControllerKind, ControllerKind); 7] = {
    use ControllerKind::*;
    [
        (UtHce, EkfHce),
        (UtCau, EkfCau),
        (UtDua, EkfDua),
        (UtDua, UtCau),
        (UtCau, UtHce),
        (EkfDua, EkfCau),
        (EkfCau, EkfHce),
    ]
};

/// The pairs of `pairs.csv` at a point whose scenario runs `baselines`
/// (`montecarlo.baselines`, issue 29): [`PAIRS`], then each dual law
/// against each baseline (UT-DUA, then EKF-DUA, against it): whether dual
/// control beats what one would use instead, on the same trials.
#[must_use]
pub fn pairs_with(baselines: &[ControllerKind]) -> Vec<(ControllerKind, ControllerKind)> {
    let mut out = PAIRS.to_vec();
    for &b in baselines {
        out.push((ControllerKind::UtDua, b));
        out.push((ControllerKind::EkfDua, b));
    }
    out
}

/// The two-sided exact sign test: `wins` successes in `n` trials under
/// `H0: p = ½`, `p = min(1, 2 P(X ≤ min(wins, n − wins)))` (scipy's
/// `binomtest` for `p = ½`); 1 for `n = 0`.
#[must_use]
pub fn sign_test(wins: u64, n: u64) -> f64 {
    if n == 0 {
        return 1.0;
    }
    let k = wins.min(n - wins);
    match Binomial::new(0.5, n) {
        Ok(b) => (2.0 * b.cdf(k)).min(1.0),
        Err(_) => f64::NAN,
    }
}

/// One paired comparison of two controllers over the same trials.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Paired {
    /// Trials in which the first has the lower cost.
    pub wins: u64,
    /// Trials that are not ties.
    pub n: u64,
    /// Two-sided sign-test p.
    pub p: f64,
    /// Median of first / second over trials in which neither diverged
    /// (`NaN` if none).
    pub median_ratio: f64,
}

/// The `(trial, cost)` pairs of controller `k` in `rows`.
fn trial_costs(rows: &[CostRow], k: ControllerKind) -> Vec<(u64, f64)> {
    rows.iter()
        .filter(|r| r.controller == k)
        .map(|r| (r.trial, r.cost))
        .collect()
}

/// The paired comparison of `a` against `b` in `rows`.
#[must_use]
pub fn paired(rows: &[CostRow], a: ControllerKind, b: ControllerKind) -> Paired {
    let (ca, cb) = (trial_costs(rows, a), trial_costs(rows, b));
    let (mut wins, mut n) = (0u64, 0u64);
    let mut ratios = Vec::new();
    for (t, x) in &ca {
        let Some((_, y)) = cb.iter().find(|(u, _)| u == t) else {
            continue;
        };
        if x != y {
            n += 1;
            if x < y {
                wins += 1;
            }
        }
        if x.is_finite() && y.is_finite() && *y > 0.0 {
            ratios.push(x / y);
        }
    }
    let median_ratio = dualctl_stats::quantile(&ratios, 0.5).unwrap_or(f64::NAN);
    Paired {
        wins,
        n,
        p: sign_test(wins, n),
        median_ratio,
    }
}

/// The median of `a`'s cost over `b`'s in the trials in which neither
/// diverged, with its distribution-free 95 % interval (the order
/// statistics of ranks `⌊(n − 1.96√n)/2⌋` and `⌈1 + (n + 1.96√n)/2⌉`, the
/// sign test's interval for a median): `(median, lower, upper, n)`; `None`
/// with no such trial.
#[must_use]
pub fn ratio_interval(
    rows: &[CostRow],
    a: ControllerKind,
    b: ControllerKind,
) -> Option<(f64, f64, f64, usize)> {
    let (ca, cb) = (trial_costs(rows, a), trial_costs(rows, b));
    let mut ratios: Vec<f64> = ca
        .iter()
        .filter_map(|(t, x)| {
            let (_, y) = cb.iter().find(|(u, _)| u == t)?;
            (x.is_finite() && y.is_finite() && *y > 0.0).then(|| x / y)
        })
        .collect();
    if ratios.is_empty() {
        return None;
    }
    ratios.sort_by(f64::total_cmp);
    let n = ratios.len();
    let median = dualctl_stats::quantile(&ratios, 0.5).ok()?;
    let h = 1.96 * (n as f64).sqrt();
    let lo = (((n as f64 - h) / 2.0).floor() as usize).clamp(1, n);
    let hi = ((1.0 + (n as f64 + h) / 2.0).ceil() as usize).clamp(1, n);
    Some((median, ratios[lo - 1], ratios[hi - 1], n))
}
