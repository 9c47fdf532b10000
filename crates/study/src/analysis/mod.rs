//! The Table II analysis of a Monte Carlo study: descriptive statistics of
//! `C` and `ln C`, Levene, Welch, Brown–Forsythe, Kruskal–Wallis and
//! Games–Howell (conventions as in `dualctl-stats`), the paper's claims
//! checked against them, and the files: `summary.csv`, `stats.json`,
//! Figs. 6-7, the normality figure and `report.md`.
//!
//! The analysis room: this file holds the statistics of Table II, its
//! claims and its files; `figures` composes its figures (Figs. 6-7,
//! normality), `report` writes `report.md`, `json` is `stats.json`, and
//! [`claims`] checks the paper's claims about the single runs of Figs. 5
//! and 9, which are no part of Table II.

pub mod claims;
mod figures;
pub use figures::Reading;
mod report;

pub use claims::{fig5_claims, fig9_claims, is_lost, SAME_STEADY_STATE_RATIO};

mod json;
pub use json::*;

use crate::error::{Result, StudyError};
use crate::output::write_atomic;
use dualctl_sim::custom::ControllerId;
use dualctl_sim::montecarlo::CostRow;
use dualctl_sim::ControllerKind;
use dualctl_stats::{
    brown_forsythe_means, describe, games_howell, kruskal_wallis, levene, quantile_type6,
    welch_anova, ChiSquareTest, FTest, PairTest,
};
use serde::Serialize;
use serde_json::Value;
use std::fmt::Write as _;
use std::path::Path;

/// Table II of the paper: median, IQR, mean, variance, rank. The paper
/// prints PTNA's variance as "< 0.001"; it is 0.0 here and reported as
/// `<0.001` ([`paper_value`]).
pub const PAPER_TABLE_II: [(ControllerKind, f64, f64, f64, f64, Option<u32>); 8] = [
    (ControllerKind::EkfHce, 1.20, 4.16, 7.24, 471.12, Some(6)),
    (ControllerKind::EkfCau, 0.37, 0.87, 1.18, 14.07, Some(4)),
    (ControllerKind::EkfDua, 0.27, 0.85, 0.91, 5.06, Some(3)),
    (ControllerKind::UtHce, 0.44, 1.22, 4.65, 303.79, Some(5)),
    (ControllerKind::UtCau, 0.12, 0.13, 0.19, 0.14, Some(2)),
    (ControllerKind::UtDua, 0.09, 0.11, 0.15, 0.08, Some(1)),
    (ControllerKind::Ntna, 6.36, 7.38, 6.86, 21.06, None),
    (ControllerKind::Ptna, 0.003, 0.004, 0.004, 0.0, None),
];

/// A row of [`PAPER_TABLE_II`] without its controller.
type PaperRow = (f64, f64, f64, f64, Option<u32>);

/// The paper's Table II row of `id` (median, IQR, mean, variance, rank);
/// `None` for a baseline or a registered controller.
fn paper_row(id: ControllerId) -> Option<PaperRow> {
    PAPER_TABLE_II
        .iter()
        .find(|p| id == p.0)
        .map(|p| (p.1, p.2, p.3, p.4, p.5))
}

/// A value of [`PAPER_TABLE_II`] as the paper prints it: `<0.001` for the
/// 0.0 that stands for it, the number otherwise.
#[must_use]
pub fn paper_value(v: f64) -> String {
    paper_value_with(v, |x| x.to_string())
}

/// [`paper_value`] with the number formatted by `f`; `-` for a baseline's
/// row, which the paper does not have (NaN).
fn paper_value_with(v: f64, f: impl Fn(f64) -> String) -> String {
    if v.is_nan() {
        // No paper value (a baseline's or a registered controller's row).
        "-".into()
    } else if v == 0.0 {
        "<0.001".into()
    } else {
        f(v)
    }
}

/// Descriptive statistics of one controller's costs; serialized as an entry
/// of `stats.json`'s `controllers` (the controller as `name`, its label; the
/// costs left out).
///
/// # Diverged runs
/// A diverged run's cost is `+∞`. The order statistics (median, IQR) and
/// the median rank count it as the worst cost, so a median or quartile
/// that falls on a diverged run is `+∞` (`null` in JSON, `∞` in tables);
/// the mean, the variance and the moments of `ln C` use only the runs that
/// did not diverge (`NaN`, `null` in JSON, when fewer than two did not).
#[derive(Debug, Clone, Serialize)]
pub struct ControllerStats {
    /// The controller: a built-in kind, or a registered one (its row after
    /// the eight, with no rank: it takes no part in the tests).
    #[serde(rename = "name", serialize_with = "serialize_label")]
    pub kind: ControllerId,
    /// Its costs, by trial.
    #[serde(skip)]
    pub costs: Vec<f64>,
    /// Number of trials (diverged or not).
    pub n: usize,
    /// Median (SPSS HAVERAGE quantile), diverged runs as `+∞`.
    pub median: f64,
    /// Interquartile range, diverged runs as `+∞`.
    pub iqr: f64,
    /// Mean of the runs that did not diverge.
    pub mean: f64,
    /// Variance (n − 1) of the runs that did not diverge.
    pub variance: f64,
    /// Mean of ln C of the runs that did not diverge.
    pub log_mean: f64,
    /// SD of ln C of the runs that did not diverge.
    pub log_sd: f64,
    /// Skewness G1 of ln C.
    pub log_skewness: Option<f64>,
    /// Excess kurtosis G2 of ln C.
    pub log_kurtosis: Option<f64>,
    /// Rank among the six adaptive controllers by mean ln C (1 = best).
    pub rank: Option<usize>,
    /// Rank among the six adaptive controllers by median cost (1 = best;
    /// diverged runs are the worst costs).
    pub median_rank: Option<usize>,
    /// Trials in which the run diverged.
    pub n_diverged: usize,
}

/// The omnibus tests of Table II on the six adaptive controllers (the
/// same fields in [`Analysis`] and in `stats.json`).
#[derive(Debug, Clone, Copy, Serialize)]
pub struct OmnibusTests {
    /// Levene's test (mean-centred) on ln C of the six adaptive
    /// controllers' runs that did not diverge (`None` when a group has fewer
    /// than two).
    pub levene: Option<FTest>,
    /// Welch's F on ln C (runs that did not diverge).
    pub welch: Option<FTest>,
    /// Brown–Forsythe F* on ln C (runs that did not diverge).
    pub brown_forsythe: Option<FTest>,
    /// Kruskal–Wallis H on the raw costs, diverged runs tied as the worst.
    pub kruskal_wallis: Option<ChiSquareTest>,
}

/// Everything `montecarlo` reports.
#[derive(Debug, Clone)]
pub struct Analysis {
    /// Per controller, in Table II order, then the registered controllers
    /// by name (extra rows like NTNA's and PTNA's: no rank, in no test).
    pub controllers: Vec<ControllerStats>,
    /// The tests of all six adaptive controllers at once.
    pub tests: OmnibusTests,
    /// Games–Howell on ln C (runs that did not diverge), 15 pairs (indices
    /// into the adaptive six; empty when not computable).
    pub games_howell: Vec<PairTest>,
}

/// The type-6 (SPSS HAVERAGE) quantile of costs that may hold `+∞`
/// (diverged runs, sorted last): `+∞` when the quantile's interpolation
/// touches a diverged run; the all-finite case is
/// [`quantile_type6`] itself.
pub fn quantile_with_divergence(costs: &[f64], p: f64) -> Result<f64> {
    if costs.iter().all(|c| c.is_finite()) {
        return quantile_type6(costs, p).map_err(stats_err);
    }
    let n = costs.len();
    let h = (n as f64 + 1.0) * p;
    // The (0-based) order statistics the interpolation uses.
    let (lo, hi) = if h < 1.0 {
        (0, 0)
    } else if h >= n as f64 {
        (n - 1, n - 1)
    } else {
        let j = (h - 1.0).floor() as usize;
        let frac = (h - 1.0) - j as f64;
        (j, if frac == 0.0 { j } else { j + 1 })
    };
    finite_or_infinite(costs, hi.max(lo), |x| quantile_type6(x, p))
}

/// `f` of `costs` with the diverged runs (`+∞`, sorted last) replaced by
/// the largest finite `f64`, unless order statistic `highest` (0-based)
/// that `f` uses is a diverged run: then `+∞`. The replacement keeps every
/// order statistic below `highest` in place, so `f`'s arithmetic is the
/// stats crate's own.
fn finite_or_infinite(
    costs: &[f64],
    highest: usize,
    f: impl Fn(&[f64]) -> dualctl_stats::Result<f64>,
) -> Result<f64> {
    let n_finite = costs.iter().filter(|c| c.is_finite()).count();
    if highest >= n_finite {
        return Ok(f64::INFINITY);
    }
    let replaced: Vec<f64> = costs
        .iter()
        .map(|&c| if c.is_finite() { c } else { f64::MAX })
        .collect();
    f(&replaced).map_err(stats_err)
}

/// Average ranks (1-based, ties averaged) of all values of all groups, in
/// the groups' shape: Kruskal–Wallis on these equals Kruskal–Wallis on the
/// values, and `+∞` (diverged runs) are tied as the worst.
fn pooled_ranks(groups: &[&[f64]]) -> Vec<Vec<f64>> {
    let mut all: Vec<(f64, usize, usize)> = Vec::new();
    for (g, v) in groups.iter().enumerate() {
        for (i, x) in v.iter().enumerate() {
            all.push((*x, g, i));
        }
    }
    // A run of equal values shares one rank whichever order its members
    // are in.
    dualctl_stats::sort_by_total_key(&mut all, |e| e.0);
    let mut out: Vec<Vec<f64>> = groups.iter().map(|g| vec![0.0; g.len()]).collect();
    let mut i = 0;
    while i < all.len() {
        let mut j = i + 1;
        while j < all.len() && all[j].0 == all[i].0 {
            j += 1;
        }
        let rank = (i + 1 + j) as f64 / 2.0;
        for e in &all[i..j] {
            out[e.1][e.2] = rank;
        }
        i = j;
    }
    out
}

fn stats_err(e: dualctl_stats::StatsError) -> StudyError {
    StudyError::Stats(e)
}

/// Computes the analysis from all rows: the paper's eight, in Table II's
/// order, then any baselines and registered controllers the rows hold
/// (issue 29: extra rows like NTNA and PTNA, with no rank; the tests and
/// ranks are the six adaptive controllers' alone).
pub fn analyse(rows: &[CostRow]) -> Result<Analysis> {
    // The paper's eight, then the baselines the rows hold (in kind order),
    // then the registered controllers the rows hold, by name.
    let mut others: Vec<ControllerId> = rows
        .iter()
        .map(|r| r.controller)
        .filter(|c| {
            c.builtin()
                .is_none_or(|k| !ControllerKind::PAPER.contains(&k))
        })
        .collect();
    others.sort_unstable();
    others.dedup();
    let ids = ControllerKind::PAPER
        .iter()
        .map(|&k| ControllerId::from(k))
        .chain(others);
    // Each controller's statistics on its own worker (the sorts of 10⁶
    // costs dominate a large study); the result is the sequential one.
    use rayon::prelude::*;
    let ids: Vec<ControllerId> = ids.collect();
    // Collected in order, then the first error in that order (a parallel
    // `collect` into a `Result` would report any one of them).
    let mut controllers = ids
        .par_iter()
        .enumerate()
        .map(|(group, &kind)| controller_stats(rows, group, kind))
        .collect::<Vec<Result<ControllerStats>>>()
        .into_iter()
        .collect::<Result<Vec<ControllerStats>>>()?;
    let adaptive: Vec<usize> = (0..6).collect();
    let mut order = adaptive.clone();
    // NaN (no run survived) sorts last.
    order.sort_by(|&a, &b| controllers[a].log_mean.total_cmp(&controllers[b].log_mean));
    for (r, &i) in order.iter().enumerate() {
        // No rank by mean ln C for a controller none of whose runs survived.
        controllers[i].rank = (!controllers[i].log_mean.is_nan()).then_some(r + 1);
    }
    let mut order = adaptive.clone();
    order.sort_by(|&a, &b| controllers[a].median.total_cmp(&controllers[b].median));
    for (r, &i) in order.iter().enumerate() {
        controllers[i].median_rank = Some(r + 1);
    }
    // ln C of the runs that did not diverge.
    let logs: Vec<Vec<f64>> = adaptive
        .iter()
        .map(|&i| {
            controllers[i]
                .costs
                .iter()
                .filter(|c| c.is_finite())
                .map(|c| c.max(f64::MIN_POSITIVE).ln())
                .collect()
        })
        .collect();
    let log_refs: Vec<&[f64]> = logs.iter().map(Vec::as_slice).collect();
    let raw_refs: Vec<&[f64]> = adaptive
        .iter()
        .map(|&i| controllers[i].costs.as_slice())
        .collect();
    let any_diverged = raw_refs.iter().any(|g| g.iter().any(|c| !c.is_finite()));
    let kruskal = if any_diverged {
        let ranks = pooled_ranks(&raw_refs);
        let refs: Vec<&[f64]> = ranks.iter().map(Vec::as_slice).collect();
        kruskal_wallis(&refs).ok()
    } else {
        Some(kruskal_wallis(&raw_refs).map_err(stats_err)?)
    };
    // The tests are independent: each on its own worker.
    let ((levene, welch), (brown_forsythe, games_howell)) = rayon::join(
        || rayon::join(|| levene(&log_refs).ok(), || welch_anova(&log_refs).ok()),
        || {
            rayon::join(
                || brown_forsythe_means(&log_refs).ok(),
                || games_howell(&log_refs).unwrap_or_default(),
            )
        },
    );
    Ok(Analysis {
        tests: OmnibusTests {
            levene,
            welch,
            brown_forsythe,
            kruskal_wallis: kruskal,
        },
        games_howell,
        controllers,
    })
}

/// The statistics of controller `kind` (the `group`-th) over `rows`.
fn controller_stats(rows: &[CostRow], group: usize, kind: ControllerId) -> Result<ControllerStats> {
    let costs: Vec<f64> = rows
        .iter()
        .filter(|r| r.controller == kind)
        .map(|r| r.cost)
        .collect();
    let n_diverged = rows
        .iter()
        .filter(|r| r.controller == kind && r.diverged)
        .count();
    if costs.is_empty() {
        return Err(StudyError::Stats(
            dualctl_stats::StatsError::GroupTooSmall {
                test: "Table II",
                group,
                n: 0,
                required: 1,
            },
        ));
    }
    // SPSS Explore's HAVERAGE quartiles (R type 6), as in Table II;
    // diverged runs count as +∞.
    let q1 = quantile_with_divergence(&costs, 0.25)?;
    let q3 = quantile_with_divergence(&costs, 0.75)?;
    // The moments: the runs that did not diverge.
    let finite: Vec<f64> = costs.iter().copied().filter(|c| c.is_finite()).collect();
    let d = describe(&finite).ok();
    let logs: Vec<f64> = finite
        .iter()
        .map(|c| c.max(f64::MIN_POSITIVE).ln())
        .collect();
    let ld = describe(&logs).ok();
    let get = |d: &Option<dualctl_stats::Describe>, f: fn(&dualctl_stats::Describe) -> f64| {
        d.as_ref().map_or(f64::NAN, f)
    };
    // The usual median (R type 7 at ½); with divergences the order
    // statistics it averages may be +∞.
    let median = match (&d, n_diverged) {
        (Some(d), 0) => d.median,
        _ => finite_or_infinite(&costs, costs.len() / 2, |x| dualctl_stats::quantile(x, 0.5))?,
    };
    Ok(ControllerStats {
        kind,
        n: costs.len(),
        median,
        // An infinite upper quartile makes the spread unbounded.
        iqr: if q3.is_infinite() {
            f64::INFINITY
        } else {
            q3 - q1
        },
        mean: get(&d, |d| d.mean),
        variance: get(&d, |d| d.variance),
        log_mean: get(&ld, |d| d.mean),
        log_sd: get(&ld, |d| d.sd),
        log_skewness: ld.as_ref().and_then(|d| d.skewness),
        log_kurtosis: ld.as_ref().and_then(|d| d.kurtosis),
        rank: None,
        median_rank: None,
        n_diverged,
        costs,
    })
}

fn fmt_p(p: f64) -> String {
    if p == 0.0 {
        "< 1e-300".into()
    } else if p < 1e-4 {
        format!("{p:.2e}")
    } else {
        format!("{p:.4}")
    }
}

/// A statistic for a table: three significant digits (`9.516e-3`,
/// `0.028`, `445.741`), `∞` and `-` for infinite and missing values.
pub(crate) fn fmt_v(v: f64) -> String {
    if v == f64::INFINITY {
        return "∞".into();
    }
    if v.is_nan() {
        return "-".into();
    }
    if v != 0.0 && (v.abs() < 0.01 || v.abs() >= 1e4) {
        format!("{v:.3e}")
    } else {
        format!("{v:.3}")
    }
}

fn decision(p: f64) -> &'static str {
    if p < 0.05 {
        "reject H0"
    } else {
        "do not reject H0"
    }
}

impl Analysis {
    fn name(&self, i: usize) -> &'static str {
        self.controllers[i].kind.label()
    }

    /// Table II's rows: each controller with its median, IQR, mean and
    /// variance beside the paper's (`(ours, paper)`), and the paper's rank.
    fn table_ii_rows(
        &self,
    ) -> impl Iterator<Item = (&ControllerStats, [(f64, f64); 4], Option<u32>)> + '_ {
        // A registered controller has no paper value (`NaN`: `-`).
        const NONE: PaperRow = (f64::NAN, f64::NAN, f64::NAN, f64::NAN, None);
        self.controllers.iter().map(|c| {
            let p = paper_row(c.kind).unwrap_or(NONE);
            let stats = [
                (c.median, p.0),
                (c.iqr, p.1),
                (c.mean, p.2),
                (c.variance, p.3),
            ];
            (c, stats, p.4)
        })
    }

    /// Table II, ours beside the paper's, as plain text.
    pub fn table_text(&self) -> String {
        let mut s = String::new();
        let _ = writeln!(
            s,
            "Table II: statistics of the cost C(k_end) [m^2; heading errors in rad count alike] (ours | paper)"
        );
        // The label column: 8 wide, wider for a longer registered name.
        let lw = self
            .controllers
            .iter()
            .map(|c| c.kind.label().chars().count())
            .max()
            .unwrap_or(0)
            .max(8);
        let _ = writeln!(
            s,
            "{:<lw$} {:>21} {:>21} {:>21} {:>23} {:>9}",
            "", "median", "IQR", "mean", "variance", "rank"
        );
        let rank = |r: Option<usize>| r.map_or("-".to_string(), |r| r.to_string());
        for (c, stats, paper_rank) in self.table_ii_rows() {
            let _ = write!(s, "{:<lw$}", c.kind.label());
            for (i, (ours, paper)) in stats.into_iter().enumerate() {
                // The variance's two columns are one wider.
                let w = 10 + usize::from(i == 3);
                let _ = write!(
                    s,
                    " {:>w$} | {:>pw$}",
                    fmt_v(ours),
                    paper_value_with(paper, fmt_v),
                    pw = w - 2
                );
            }
            let _ = writeln!(
                s,
                " {:>4}|{:<4}{}",
                rank(c.rank),
                rank(paper_rank.map(|r| r as usize)),
                if c.n_diverged > 0 {
                    format!("  ({} diverged)", c.n_diverged)
                } else {
                    String::new()
                }
            );
        }
        s
    }

    fn pair(&self, a: ControllerKind, b: ControllerKind) -> Option<&PairTest> {
        let ia = ControllerKind::ADAPTIVE.iter().position(|k| *k == a)?;
        let ib = ControllerKind::ADAPTIVE.iter().position(|k| *k == b)?;
        self.games_howell
            .iter()
            .find(|p| (p.a == ia && p.b == ib) || (p.a == ib && p.b == ia))
    }

    /// Whether `a` has a lower mean ln C than `b`, and whether the difference
    /// is significant (Games–Howell, α = 0.05).
    fn better(&self, a: ControllerKind, b: ControllerKind) -> (bool, bool) {
        let la = self
            .controllers
            .iter()
            .find(|c| c.kind == a)
            .map(|c| c.log_mean);
        let lb = self
            .controllers
            .iter()
            .find(|c| c.kind == b)
            .map(|c| c.log_mean);
        let lower = matches!((la, lb), (Some(x), Some(y)) if x < y);
        let sig = self.pair(a, b).is_some_and(|p| p.p < 0.05);
        (lower, sig)
    }

    /// The verdict on "`a` is better than `b`": `Holds` if its mean ln C
    /// is lower and the Games–Howell difference significant, `Fails` if it
    /// is significantly higher, `NotSignificant` otherwise.
    fn compare(&self, a: ControllerKind, b: ControllerKind) -> (bool, bool, Verdict) {
        let (lower, sig) = self.better(a, b);
        let v = match (lower, sig) {
            (true, true) => Verdict::Holds,
            (false, true) => Verdict::Fails,
            _ => Verdict::NotSignificant,
        };
        (lower, sig, v)
    }

    /// The paper's claims, each with its verdict here.
    pub fn claims(&self) -> Vec<Claim> {
        use ControllerKind::*;
        let mut out = Vec::new();
        for (ut, ekf) in [(UtHce, EkfHce), (UtCau, EkfCau), (UtDua, EkfDua)] {
            let (lower, sig, verdict) = self.compare(ut, ekf);
            out.push(Claim {
                claim: format!("{} beats {}", ut.label(), ekf.label()),
                verdict,
                detail: format!(
                    "mean ln C {} vs {}; {}",
                    if lower { "lower" } else { "higher" },
                    ekf.label(),
                    if sig {
                        "significant"
                    } else {
                        "not significant"
                    }
                ),
            });
        }
        for (dua, cau, hce) in [(UtDua, UtCau, UtHce), (EkfDua, EkfCau, EkfHce)] {
            let (l1, s1, v1) = self.compare(dua, cau);
            let (l2, s2, v2) = self.compare(cau, hce);
            // Both steps must hold; one significantly reversed step fails it.
            let verdict = if v1 == Verdict::Fails || v2 == Verdict::Fails {
                Verdict::Fails
            } else if v1 == Verdict::Holds && v2 == Verdict::Holds {
                Verdict::Holds
            } else {
                Verdict::NotSignificant
            };
            out.push(Claim {
                claim: format!("{} < {} < {}", dua.label(), cau.label(), hce.label()),
                verdict,
                detail: format!(
                    "dual vs cautious: {} ({}); cautious vs HCE: {} ({})",
                    if l1 { "lower" } else { "higher" },
                    if s1 { "significant" } else { "n.s." },
                    if l2 { "lower" } else { "higher" },
                    if s2 { "significant" } else { "n.s." }
                ),
            });
        }
        let nsig = self.games_howell.iter().filter(|p| p.p < 0.05).count();
        out.push(Claim {
            claim: "all 15 pairwise differences of ln C significant".into(),
            verdict: if nsig == self.games_howell.len() {
                Verdict::Holds
            } else {
                Verdict::Fails
            },
            detail: format!(
                "{nsig} of {} pairs significant at 0.05",
                self.games_howell.len()
            ),
        });
        out
    }

    /// Whether each of the paper's claims ([`claims`](Self::claims), in
    /// that order) points the paper's way here, significant or not: the
    /// UT mode's mean ln C below its EKF counterpart's; dual below
    /// cautious below HCE in the scheme; all 15 pairwise differences
    /// significant (the last has no direction but its significance).
    #[must_use]
    pub fn claim_directions(&self) -> [bool; 6] {
        use ControllerKind::*;
        let lower = |a, b| self.better(a, b).0;
        [
            lower(UtHce, EkfHce),
            lower(UtCau, EkfCau),
            lower(UtDua, EkfDua),
            lower(UtDua, UtCau) && lower(UtCau, UtHce),
            lower(EkfDua, EkfCau) && lower(EkfCau, EkfHce),
            self.games_howell.iter().all(|p| p.p < 0.05) && !self.games_howell.is_empty(),
        ]
    }

    /// `stats.json`.
    #[must_use]
    pub fn to_json(&self) -> StatsJson<'_> {
        StatsJson {
            controllers: &self.controllers,
            tests: self.tests,
            games_howell: self
                .games_howell
                .iter()
                .map(|p| PairJson {
                    a: self.name(p.a),
                    b: self.name(p.b),
                    mean_diff: p.mean_diff,
                    se: p.se,
                    t: p.t,
                    df: p.df,
                    p: p.p,
                })
                .collect(),
            claims: self
                .claims()
                .into_iter()
                .map(|c| ClaimJson {
                    holds: c.holds(),
                    claim: c.claim,
                    detail: c.detail,
                })
                .collect(),
            conventions: Conventions::STATS,
            faults: Vec::new(),
        }
    }

    /// [`to_json`](Self::to_json) of a study that injected `faults` (the
    /// scenario's, as written): `stats.json` as every front-end writes or
    /// returns it.
    #[must_use]
    pub fn to_json_with_faults(&self, faults: &[String]) -> StatsJson<'_> {
        StatsJson {
            faults: faults.to_vec(),
            ..self.to_json()
        }
    }

    /// `summary.csv`.
    pub fn summary_csv(&self) -> String {
        let mut s = String::from("controller,n,median,iqr,mean,variance,log_mean,log_sd,log_skewness,log_kurtosis,rank,diverged,paper_median,paper_iqr,paper_mean,paper_variance,paper_rank\n");
        for c in &self.controllers {
            let o = |v: Option<f64>| v.map(|x| x.to_string()).unwrap_or_default();
            // A registered controller: the paper's columns empty.
            let p = paper_row(c.kind);
            let po = |f: fn(&PaperRow) -> f64| o(p.as_ref().map(f));
            let _ = writeln!(
                s,
                "{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{}",
                c.kind.label(),
                c.n,
                c.median,
                c.iqr,
                c.mean,
                c.variance,
                c.log_mean,
                c.log_sd,
                o(c.log_skewness),
                o(c.log_kurtosis),
                c.rank.map(|r| r.to_string()).unwrap_or_default(),
                c.n_diverged,
                po(|p| p.0),
                po(|p| p.1),
                po(|p| p.2),
                po(|p| p.3),
                p.and_then(|p| p.4)
                    .map(|r| r.to_string())
                    .unwrap_or_default()
            );
        }
        s
    }
}
/// One of the paper's claims, checked.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Claim {
    /// The claim.
    pub claim: String,
    /// Its verdict here.
    pub verdict: Verdict,
    /// The evidence, in words.
    pub detail: String,
}

impl Claim {
    /// Whether the claim holds here.
    #[must_use]
    pub fn holds(&self) -> bool {
        self.verdict == Verdict::Holds
    }
}

/// The scenario's `faults` of a study's settings (`montecarlo.json`).
pub(crate) fn faults_of(meta: &Value) -> Vec<String> {
    meta["scenario"]["faults"]
        .as_array()
        .map(|a| {
            a.iter()
                .filter_map(|f| f.as_str().map(str::to_string))
                .collect()
        })
        .unwrap_or_default()
}

/// Writes `summary.csv`, `stats.json` (with the faults of `meta`'s
/// scenario, when it has any), the figures and `report.md`: the files of
/// [`render_outputs`], rendered first.
pub fn write_outputs(dir: &Path, a: &Analysis, meta: &Value) -> Result<()> {
    render_outputs(a, meta)?.write(dir)
}

/// The files of [`write_outputs`], rendered and not yet written (a run
/// that must set up its folder first renders them beside other work):
/// each file's name and bytes, in the order they are written.
#[derive(Debug, Clone)]
pub struct RenderedOutputs(Vec<(&'static str, Vec<u8>)>);

/// Renders the files [`write_outputs`] writes.
pub fn render_outputs(a: &Analysis, meta: &Value) -> Result<RenderedOutputs> {
    let mut stats = serde_json::to_string_pretty(&a.to_json_with_faults(&faults_of(meta)))
        .map_err(|e| StudyError::Io {
            path: "stats.json".into(),
            source: e.into(),
        })?;
    stats.push('\n');
    let mut files = vec![
        ("summary.csv", a.summary_csv().into_bytes()),
        ("stats.json", stats.into_bytes()),
    ];
    files.extend(a.figure_files(meta)?);
    files.push(("report.md", a.report(meta).into_bytes()));
    Ok(RenderedOutputs(files))
}

impl RenderedOutputs {
    /// Writes each file into `dir` atomically ([`write_atomic`]).
    pub fn write(self, dir: &Path) -> Result<()> {
        for (name, bytes) in self.0 {
            write_atomic(&dir.join(name), &bytes)?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod claim_tests;
