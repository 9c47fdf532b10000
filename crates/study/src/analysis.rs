//! The Table II analysis of a Monte Carlo study: descriptive statistics of
//! `C` and `ln C`, Levene, Welch, Brown–Forsythe, Kruskal–Wallis and
//! Games–Howell (conventions as in `dualctl-stats`), the paper's claims
//! checked against them, and the files: `summary.csv`, `stats.json`,
//! Figs. 6-7, the normality figure and `report.md`.

use crate::error::{Result, StudyError};
use crate::write::{write_atomic, write_json};
use dualctl_plot::{BoxPanel, Figure, HistogramPanel, MeanCi, MeansPanel, QqPanel};
use dualctl_sim::montecarlo::CostRow;
use dualctl_sim::ControllerKind;
use dualctl_stats::{
    brown_forsythe_means, describe, games_howell, kruskal_wallis, levene, quantile_type6,
    welch_anova, ChiSquareTest, FTest, PairTest,
};
use serde::Serialize;
use serde_json::Value;
use statrs::distribution::{ContinuousCDF, StudentsT};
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

/// A value of [`PAPER_TABLE_II`] as the paper prints it: `<0.001` for the
/// 0.0 that stands for it, the number otherwise.
#[must_use]
pub fn paper_value(v: f64) -> String {
    paper_value_with(v, |x| x.to_string())
}

/// [`paper_value`] with the number formatted by `f`.
fn paper_value_with(v: f64, f: impl Fn(f64) -> String) -> String {
    if v == 0.0 {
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
    /// The controller.
    #[serde(rename = "name", serialize_with = "serialize_label")]
    pub kind: ControllerKind,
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

/// Everything `montecarlo` reports.
#[derive(Debug, Clone)]
pub struct Analysis {
    /// Per controller, in Table II order.
    pub controllers: Vec<ControllerStats>,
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
    all.sort_by(|a, b| a.0.total_cmp(&b.0));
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

/// Computes the analysis from all rows.
pub fn analyse(rows: &[CostRow]) -> Result<Analysis> {
    let mut controllers = Vec::new();
    for kind in ControllerKind::ALL {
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
                    group: controllers.len(),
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
        controllers.push(ControllerStats {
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
        });
    }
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
    Ok(Analysis {
        levene: levene(&log_refs).ok(),
        welch: welch_anova(&log_refs).ok(),
        brown_forsythe: brown_forsythe_means(&log_refs).ok(),
        kruskal_wallis: kruskal,
        games_howell: games_howell(&log_refs).unwrap_or_default(),
        controllers,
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

    /// Table II, ours beside the paper's, as plain text.
    pub fn table_text(&self) -> String {
        let mut s = String::new();
        let _ = writeln!(
            s,
            "Table II: statistics of the cost C(k_end) [m^2; heading errors in rad count alike] (ours | paper)"
        );
        let _ = writeln!(
            s,
            "{:<8} {:>21} {:>21} {:>21} {:>23} {:>9}",
            "", "median", "IQR", "mean", "variance", "rank"
        );
        for (c, p) in self.controllers.iter().zip(PAPER_TABLE_II.iter()) {
            let rank = |r: Option<usize>| r.map_or("-".to_string(), |r| r.to_string());
            let _ = writeln!(
                s,
                "{:<8} {:>10} | {:>8} {:>10} | {:>8} {:>10} | {:>8} {:>11} | {:>9} {:>4}|{:<4}{}",
                c.kind.label(),
                fmt_v(c.median),
                fmt_v(p.1),
                fmt_v(c.iqr),
                fmt_v(p.2),
                fmt_v(c.mean),
                fmt_v(p.3),
                fmt_v(c.variance),
                paper_value_with(p.4, fmt_v),
                rank(c.rank),
                rank(p.5.map(|r| r as usize)),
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

    /// `stats.json`.
    #[must_use]
    pub fn to_json(&self) -> StatsJson<'_> {
        StatsJson {
            controllers: &self.controllers,
            levene: self.levene,
            welch: self.welch,
            brown_forsythe: self.brown_forsythe,
            kruskal_wallis: self.kruskal_wallis,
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
        for (c, p) in self.controllers.iter().zip(PAPER_TABLE_II.iter()) {
            let o = |v: Option<f64>| v.map(|x| x.to_string()).unwrap_or_default();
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
                p.1,
                p.2,
                p.3,
                p.4,
                p.5.map(|r| r.to_string()).unwrap_or_default()
            );
        }
        s
    }

    fn means_ci(&self) -> Vec<MeanCi> {
        self.controllers[..6]
            .iter()
            .map(|c| {
                // The runs that did not diverge, as for the mean itself.
                let n = (c.n - c.n_diverged) as f64;
                let t = StudentsT::new(0.0, 1.0, n - 1.0)
                    .map(|d| d.inverse_cdf(0.975))
                    .unwrap_or(1.96);
                let h = t * c.log_sd / n.sqrt();
                MeanCi::new(c.kind.label(), c.log_mean, c.log_mean - h, c.log_mean + h)
            })
            .collect()
    }

    /// Fig. 6: Tukey boxplots of C per controller on a log axis (the box statistics
    /// on that scale, see [`dualctl_plot::box_stats_log10`]).
    #[must_use]
    pub fn boxplot_figure(&self) -> Figure {
        let diverged: usize = self.controllers.iter().map(|c| c.n_diverged).sum();
        let title = if diverged > 0 {
            "Fig. 6: boxplot of the cost distributions (a diverged run costs +∞: not drawn; \"div.\" counts them)"
        } else {
            "Fig. 6: boxplot of the cost distributions"
        };
        let mut bx = BoxPanel::new(
            "",
            "cost C(k_end) = Σₖ ‖pᵣ(k) − p(k)‖² [m² + rad²], log scale",
        )
        .log_y(true);
        for c in &self.controllers {
            bx = bx.with_group(Self::group_label(c), c.costs.clone());
        }
        Figure::new(title)
            .with_columns(1)
            .with_panel_size(1000, 560)
            .with_panel(bx)
    }

    fn group_label(c: &ControllerStats) -> String {
        if c.n_diverged > 0 {
            format!("{} ({} div.)", c.kind.label(), c.n_diverged)
        } else {
            c.kind.label().to_string()
        }
    }

    /// Fig. 7: the mean of ln C of the six adaptive controllers with its 95 %
    /// confidence interval, one line per scheme (EKF-based, UT-based), none across.
    #[must_use]
    pub fn means_figure(&self) -> Figure {
        let mut mp = MeansPanel::new("", "mean of ln C(k_end), C in m² + rad²")
            .with_x_label("controller (a line joins the three modes of one scheme)");
        for m in self.means_ci() {
            mp = mp.with_group(m);
        }
        for ut in [false, true] {
            let line: Vec<usize> = self.controllers[..6]
                .iter()
                .enumerate()
                .filter(|(_, c)| c.kind.label().starts_with("UT-") == ut)
                .map(|(i, _)| i)
                .collect();
            mp = mp.with_line(line);
        }
        Figure::new("Fig. 7: mean of ln C with its 95 % confidence interval")
            .with_columns(1)
            .with_panel_size(900, 520)
            .with_panel(mp)
    }

    /// Histograms with a normal fit and normal Q-Q plots of ln C per controller.
    #[must_use]
    pub fn normality_figure(&self) -> Figure {
        let mut fig = Figure::new("Normality of ln C: histograms and normal Q-Q plots")
            .with_columns(4)
            .with_panel_size(420, 320);
        for c in &self.controllers {
            // ln C of the runs that did not diverge.
            let logs: Vec<f64> = c
                .costs
                .iter()
                .filter(|x| x.is_finite())
                .map(|x| x.max(f64::MIN_POSITIVE).ln())
                .collect();
            fig = fig
                .with_panel(
                    HistogramPanel::new(
                        format!("{}: histogram", Self::group_label(c)),
                        "ln C",
                        logs.clone(),
                    )
                    .normal_overlay(true),
                )
                .with_panel(QqPanel::new(
                    format!("{}: normal Q-Q", c.kind.label()),
                    logs,
                ));
        }
        fig
    }

    fn figures(&self, dir: &Path) -> Result<()> {
        crate::write::save_figure(&self.boxplot_figure(), &dir.join("boxplot"))?;
        crate::write::save_figure(&self.means_figure(), &dir.join("means"))?;
        crate::write::save_figure(&self.normality_figure(), &dir.join("normality"))?;
        Ok(())
    }

    /// `report.md`.
    pub fn report(&self, meta: &Value) -> String {
        let mut s = String::new();
        let _ = writeln!(s, "# Monte Carlo comparison (Section IV-A2)\n");
        let _ = writeln!(
            s,
            "{} trials, master seed {}, trajectory `{}` ({} s at T = {} s), noise σ = {} rad/s on {}. \
             Each trial draws a point load m_p ~ U(0, 10) kg at d_p ~ U(−0.5, 0.5) m, friction F_r, F_l ~ U(0.001, 0.5), \
             one noise sequence and one ẑ₀ ~ N(0, 0.025 I); the eight controllers run on exactly these, from zero initial tracking error.\n",
            meta["trials"], meta["seed"], meta["trajectory"].as_str().unwrap_or("?"), meta["duration"], meta["period"],
            meta["noise_std"], meta["noise_mode"].as_str().unwrap_or("?")
        );
        let faults = faults_of(meta);
        if !faults.is_empty() {
            let list: Vec<String> = faults.iter().map(|f| format!("`{f}`")).collect();
            let _ = writeln!(
                s,
                "Faults injected, the same schedule in every trial and for every controller: {}.\n",
                list.join(", ")
            );
        }
        let _ = writeln!(s, "## Table II\n");
        let _ = writeln!(s, "Ours, with the paper's values in brackets. C(k_end) = Σₖ ‖pᵣ(k) − p(k)‖² over the run's control instants, in m² (the heading error, in rad, counts alike); its variance in m⁴. Quantiles are SPSS's HAVERAGE (R type 6); the variance uses n − 1; the rank orders the six adaptive controllers by the mean of ln C.\n");
        let _ = writeln!(
            s,
            "| Controller | Median [m²] | IQR [m²] | Mean [m²] | Variance [m⁴] | Rank | diverged runs |"
        );
        let _ = writeln!(s, "|---|---|---|---|---|---|---|");
        for (c, p) in self.controllers.iter().zip(PAPER_TABLE_II.iter()) {
            let _ = writeln!(
                s,
                "| {} | {} ({}) | {} ({}) | {} ({}) | {} ({}) | {} ({}) | {} |",
                c.kind.label(),
                fmt_v(c.median),
                paper_value(p.1),
                fmt_v(c.iqr),
                paper_value(p.2),
                fmt_v(c.mean),
                paper_value(p.3),
                fmt_v(c.variance),
                paper_value(p.4),
                c.rank.map_or("-".into(), |r| r.to_string()),
                p.5.map_or("-".into(), |r| r.to_string()),
                c.n_diverged
            );
        }
        let div: usize = self.controllers.iter().map(|c| c.n_diverged).sum();
        if div > 0 {
            let _ = writeln!(s, "\nA diverged run (wheel speed beyond the divergence threshold or the robot 10 km away) is stopped and marked; its cost is +∞ (∞ above). Medians, quartiles and the Kruskal–Wallis ranks count it as the worst cost; means, variances, the moments of ln C and the parametric tests use only the runs that did not diverge.");
        }
        let _ = writeln!(s, "\n![boxplot](boxplot.png)\n\n*Fig. 6: boxplot of the cost distributions (log axis; ○ outliers beyond 1.5, ✱ extremes beyond 3 box lengths).*\n");
        let _ = writeln!(s, "## Normality of the log costs\n");
        let _ = writeln!(s, "As in the paper, the skewed costs are log-transformed before the parametric tests. Skewness and excess kurtosis of ln C (the paper found both within ±1):\n");
        let _ = writeln!(
            s,
            "| Controller | mean ln C | sd ln C | skewness | excess kurtosis |"
        );
        let _ = writeln!(s, "|---|---|---|---|---|");
        for c in &self.controllers {
            let o = |v: Option<f64>| v.map_or("-".into(), |x| format!("{x:.3}"));
            let _ = writeln!(
                s,
                "| {} | {:.3} | {:.3} | {} | {} |",
                c.kind.label(),
                c.log_mean,
                c.log_sd,
                o(c.log_skewness),
                o(c.log_kurtosis)
            );
        }
        let _ = writeln!(s, "\n![normality](normality.png)\n");
        let _ = writeln!(s, "## Tests on the six adaptive controllers (α = 0.05)\n");
        let ft = |name: &str, h0: &str, t: &Option<FTest>| {
            match t {
            Some(t) => format!(
                "- **{name}**. H0: {h0}. F({:.0}, {:.2}) = {:.4}, p = {}: {}.\n",
                t.df1,
                t.df2,
                t.statistic,
                fmt_p(t.p),
                decision(t.p)
            ),
            None => format!(
                "- **{name}**: not computable (a controller has fewer than two runs that did not diverge).\n"
            ),
        }
        };
        s.push_str(&ft(
            "Levene's test (mean-centred, on ln C)",
            "the six populations of ln C have equal variances",
            &self.levene,
        ));
        s.push_str(&ft(
            "Welch's F (on ln C)",
            "the six controllers have the same mean ln C",
            &self.welch,
        ));
        s.push_str(&ft(
            "Brown–Forsythe F* (on ln C)",
            "the six controllers have the same mean ln C",
            &self.brown_forsythe,
        ));
        match &self.kruskal_wallis {
            Some(kw) => {
                let _ = writeln!(s, "- **Kruskal–Wallis H (on C)**. H0: the six cost distributions are identical. H({:.0}) = {:.4}, p = {}: {}.\n", kw.df, kw.statistic, fmt_p(kw.p), decision(kw.p));
            }
            None => {
                let _ = writeln!(s, "- **Kruskal–Wallis H (on C)**: not computable.\n");
            }
        }
        let _ = writeln!(s, "### Games–Howell post hoc (on ln C)\n");
        let _ = writeln!(
            s,
            "| A | B | mean ln C(A) − mean ln C(B) | SE | t | df | p | decision |"
        );
        let _ = writeln!(s, "|---|---|---|---|---|---|---|---|");
        for p in &self.games_howell {
            let _ = writeln!(
                s,
                "| {} | {} | {:.4} | {:.4} | {:.3} | {:.1} | {} | {} |",
                self.name(p.a),
                self.name(p.b),
                p.mean_diff,
                p.se,
                p.t,
                p.df,
                fmt_p(p.p),
                if p.p < 0.05 {
                    "different"
                } else {
                    "not different"
                }
            );
        }
        let mut order: Vec<usize> = (0..6).collect();
        order.sort_by_key(|&i| self.controllers[i].rank);
        let _ = writeln!(
            s,
            "\n**Ranking** by mean ln C (best first): {}.",
            order
                .iter()
                .map(|&i| self.name(i))
                .collect::<Vec<_>>()
                .join(" < ")
        );
        let mut neigh = Vec::new();
        for w in order.windows(2) {
            let p = self
                .games_howell
                .iter()
                .find(|p| (p.a == w[0] && p.b == w[1]) || (p.a == w[1] && p.b == w[0]));
            if let Some(p) = p {
                neigh.push(format!(
                    "{} vs {}: p = {} ({})",
                    self.name(w[0]),
                    self.name(w[1]),
                    fmt_p(p.p),
                    if p.p < 0.05 {
                        "significant"
                    } else {
                        "not significant"
                    }
                ));
            }
        }
        let _ = writeln!(s, "Neighbours in the ranking: {}.\n", neigh.join("; "));
        let _ = writeln!(s, "![means](means.png)\n\n*Fig. 7: mean of ln C with its 95 % confidence interval (x̄ ± t₀.₉₇₅,ₙ₋₁ s/√n).*\n");
        let _ = writeln!(s, "## The paper's claims, checked\n");
        for c in self.claims() {
            let _ = writeln!(
                s,
                "- {} — **{}** ({}).",
                c.claim,
                if c.holds() { "holds" } else { "does not hold" },
                c.detail
            );
        }
        s
    }
}

fn serialize_label<S: serde::Serializer>(
    kind: &ControllerKind,
    serializer: S,
) -> std::result::Result<S::Ok, S::Error> {
    serializer.serialize_str(kind.label())
}

dualctl_sim::named_enum! {
    /// The verdict on one of the paper's claims.
    pub enum Verdict ("verdict") {
        /// The claimed difference is there and significant (Games–Howell,
        /// α = 0.05).
        Holds = "holds",
        /// The opposite is significant.
        Fails = "fails",
        /// Neither is significant.
        NotSignificant = "not significant",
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

/// `stats.json`: the per-controller statistics, the tests, the paper's
/// claims and the conventions used.
#[derive(Debug, Clone, Serialize)]
pub struct StatsJson<'a> {
    /// Per controller, in Table II order.
    pub controllers: &'a [ControllerStats],
    /// Levene's test (mean-centred) on ln C.
    pub levene: Option<FTest>,
    /// Welch's F on ln C.
    pub welch: Option<FTest>,
    /// Brown–Forsythe F* on ln C.
    pub brown_forsythe: Option<FTest>,
    /// Kruskal–Wallis H on the raw costs.
    pub kruskal_wallis: Option<ChiSquareTest>,
    /// Games–Howell on ln C, the controllers by label.
    pub games_howell: Vec<PairJson>,
    /// The paper's claims ([`Analysis::claims`]).
    pub claims: Vec<ClaimJson>,
    /// How the statistics are computed.
    pub conventions: Conventions,
    /// The faults injected in every trial, for every controller, as
    /// written in the scenario (absent when none were).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub faults: Vec<String>,
}

/// One Games–Howell pair of `stats.json` ([`PairTest`] with the
/// controllers' labels in place of their indices).
#[derive(Debug, Clone, Copy, Serialize)]
pub struct PairJson {
    /// Label of the first controller.
    pub a: &'static str,
    /// Label of the second controller.
    pub b: &'static str,
    /// Difference of the mean ln C, `a − b`.
    pub mean_diff: f64,
    /// Standard error of the difference.
    pub se: f64,
    /// The `t` statistic.
    pub t: f64,
    /// Welch–Satterthwaite degrees of freedom.
    pub df: f64,
    /// The p-value.
    pub p: f64,
}

/// One of the paper's claims in `stats.json`.
#[derive(Debug, Clone, Serialize)]
pub struct ClaimJson {
    /// The claim.
    pub claim: String,
    /// Whether it holds here.
    pub holds: bool,
    /// Why.
    pub detail: String,
}

/// The conventions of `stats.json`.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct Conventions {
    /// Quantile definition.
    pub quantiles: &'static str,
    /// Logarithm.
    pub log: &'static str,
    /// Levene's centring.
    pub levene: &'static str,
    /// Which tests run on which data.
    pub tests_on: &'static str,
}

impl Conventions {
    /// The conventions of this analysis.
    pub const STATS: Self = Self {
        quantiles: "SPSS HAVERAGE (R type 6)",
        log: "natural",
        levene: "mean-centred",
        tests_on: "the six adaptive controllers; Levene, Welch, Brown-Forsythe and Games-Howell on ln C, Kruskal-Wallis on C",
    };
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
/// scenario, when it has any), the figures and `report.md`.
pub fn write_outputs(dir: &Path, a: &Analysis, meta: &Value) -> Result<()> {
    write_atomic(&dir.join("summary.csv"), a.summary_csv().as_bytes())?;
    write_json(
        &dir.join("stats.json"),
        &a.to_json_with_faults(&faults_of(meta)),
    )?;
    a.figures(dir)?;
    write_atomic(&dir.join("report.md"), a.report(meta).as_bytes())?;
    Ok(())
}

#[cfg(test)]
mod claim_tests {
    use super::*;
    use dualctl_sim::TrialParams;

    /// Costs `exp(μ + spread)` per controller, 30 trials each.
    fn rows(mu: [f64; 8]) -> Vec<CostRow> {
        let params = TrialParams {
            load_mass: 0.0,
            load_offset: 0.0,
            friction_r: 0.1,
            friction_l: 0.1,
        };
        let mut out = Vec::new();
        for (k, kind) in ControllerKind::ALL.into_iter().enumerate() {
            for t in 0..30u64 {
                let cost = (mu[k] + 0.1 * ((t * 7 + k as u64) % 11) as f64 - 0.5).exp();
                out.push(CostRow {
                    trial: t,
                    controller: kind,
                    cost,
                    params,
                    max_torque: 0.0,
                    diverged: false,
                    diverged_at: None,
                    partial_cost: cost,
                });
            }
        }
        out
    }

    /// A claim holds when its difference is significant in its direction,
    /// fails when a step is significant the other way, and is not
    /// significant otherwise.
    #[test]
    fn verdicts_follow_direction_and_significance() {
        // EKF-HCE, EKF-CAU, EKF-DUA, UT-HCE, UT-CAU, UT-DUA, NTNA, PTNA.
        let a = analyse(&rows([-2.0, -2.0, -2.0, -3.0, -1.0, -4.0, 0.0, -6.0])).unwrap();
        let v: Vec<(String, Verdict)> = a
            .claims()
            .into_iter()
            .map(|c| (c.claim, c.verdict))
            .collect();
        let get = |name: &str| v.iter().find(|(c, _)| c == name).unwrap().1;
        assert_eq!(get("UT-HCE beats EKF-HCE"), Verdict::Holds);
        assert_eq!(get("UT-CAU beats EKF-CAU"), Verdict::Fails);
        assert_eq!(get("UT-DUA beats EKF-DUA"), Verdict::Holds);
        // Dual < cautious holds, but cautious is significantly worse than HCE.
        assert_eq!(get("UT-DUA < UT-CAU < UT-HCE"), Verdict::Fails);
        // Three identical EKF groups: no difference either way.
        assert_eq!(get("EKF-DUA < EKF-CAU < EKF-HCE"), Verdict::NotSignificant);
        assert_eq!(
            get("all 15 pairwise differences of ln C significant"),
            Verdict::Fails
        );
        assert_eq!(Verdict::NotSignificant.to_string(), "not significant");
    }

    /// Issue 14, item 10: the means figure joins the modes of one scheme only
    /// (no segment from EKF-DUA to UT-HCE) and names its x axis; item 9: the
    /// boxplot's axis says what C is, and no label has a literal underscore
    /// other than C(k_end)'s.
    #[test]
    fn means_lines_stay_within_a_scheme() {
        let a = analyse(&rows([-2.0, -2.0, -2.0, -3.0, -1.0, -4.0, 0.0, -6.0])).unwrap();
        let fig = a.means_figure();
        let dualctl_plot::Panel::Means(p) = &fig.panels[0] else {
            panic!("a means panel")
        };
        assert!(!p.x_label.is_empty());
        assert_eq!(p.lines.len(), 2, "{:?}", p.lines);
        for line in &p.lines {
            let schemes: std::collections::BTreeSet<bool> = line
                .iter()
                .map(|&i| p.groups[i].name.starts_with("UT-"))
                .collect();
            assert_eq!(schemes.len(), 1, "a line across schemes: {line:?}");
            // Consecutive groups: the line never jumps over another group.
            assert!(line.windows(2).all(|w| w[1] == w[0] + 1), "{line:?}");
        }
        let covered: usize = p.lines.iter().map(Vec::len).sum();
        assert_eq!(covered, 6);
        let fig = a.boxplot_figure();
        let dualctl_plot::Panel::Box(b) = &fig.panels[0] else {
            panic!("a box panel")
        };
        assert!(b.log_y && b.y_label.contains("Σ") && b.y_label.contains("log scale"));
        // The figure title is not repeated as the panel title.
        assert!(b.title.is_empty() || b.title != fig.title);
    }
}

/// Steady state of a run for the figure claims: the mean `‖pᵣ − p‖` over its
/// last quarter.
fn steady_error(recs: &[dualctl_sim::StepRecord]) -> f64 {
    let tail = &recs[recs.len() - recs.len() / 4..];
    if tail.is_empty() {
        return f64::NAN;
    }
    tail.iter().map(|r| r.pose_error).sum::<f64>() / tail.len() as f64
}

/// Settling time of a run for the figure claims (s): the first `t` from which
/// `‖pᵣ − p‖` stays within twice its steady state ([`steady_error`]).
fn settling_time(recs: &[dualctl_sim::StepRecord]) -> f64 {
    let band = 2.0 * steady_error(recs);
    recs.iter()
        .rposition(|r| r.pose_error > band)
        .and_then(|i| recs.get(i + 1))
        .map_or(0.0, |r| r.t)
}

/// The modes of one scheme "converge to the same steady state" when their
/// steady-state errors are within this factor of one another.
pub const SAME_STEADY_STATE_RATIO: f64 = 3.0;

fn verdict(holds: bool) -> Verdict {
    if holds {
        Verdict::Holds
    } else {
        Verdict::Fails
    }
}

/// The paper's Fig. 5 story checked on the runs of `compare` (from zero
/// initial error), per scheme: HCE has the highest peak torque and the
/// largest peak pose error; cautious is the most sluggish (the latest
/// settling time, `settling_time`); dual lies in between (peak torque
/// below HCE's, settling no later than cautious); all three modes converge
/// to the same steady state (within [`SAME_STEADY_STATE_RATIO`]). One run
/// each, so a verdict is holds or fails (no significance).
#[must_use]
pub fn fig5_claims(results: &[(ControllerKind, dualctl_sim::SimResult)]) -> Vec<Claim> {
    use ControllerKind::*;
    let mut out = Vec::new();
    for [hce, cau, dua] in [[UtHce, UtCau, UtDua], [EkfHce, EkfCau, EkfDua]] {
        let get = |k: ControllerKind| results.iter().find(|(kk, _)| *kk == k).map(|r| &r.1);
        let (Some(h), Some(c), Some(d)) = (get(hce), get(cau), get(dua)) else {
            continue;
        };
        let (lh, lc, ld) = (hce.label(), cau.label(), dua.label());
        out.push(Claim {
            claim: format!("{lh} has the highest transient torque of {lh}, {lc}, {ld}"),
            verdict: verdict(h.max_torque > c.max_torque && h.max_torque > d.max_torque),
            detail: format!(
                "peak ‖τ‖ {:.2} vs {:.2} and {:.2} N m",
                h.max_torque, c.max_torque, d.max_torque
            ),
        });
        out.push(Claim {
            claim: format!("{lh} has the largest transient error of {lh}, {lc}, {ld}"),
            verdict: verdict(
                h.max_pose_error > c.max_pose_error && h.max_pose_error > d.max_pose_error,
            ),
            detail: format!(
                "peak ‖pᵣ − p‖ {:.4} vs {:.4} and {:.4} m, rad",
                h.max_pose_error, c.max_pose_error, d.max_pose_error
            ),
        });
        let [sh, sc, sd] = [h, c, d].map(|r| settling_time(&r.records));
        out.push(Claim {
            claim: format!("{lc} is the most sluggish of {lh}, {lc}, {ld}"),
            verdict: verdict(sc > sh && sc > sd),
            detail: format!(
                "settled (within 2× the steady state for good) at {sc:.2} s vs {sh:.2} and {sd:.2} s"
            ),
        });
        out.push(Claim {
            claim: format!("{ld} lies in between: less torque than {lh}, settled before {lc}"),
            verdict: verdict(d.max_torque < h.max_torque && sd <= sc),
            detail: format!(
                "peak ‖τ‖ {:.2} vs {:.2} N m; settled at {sd:.2} vs {sc:.2} s",
                d.max_torque, h.max_torque
            ),
        });
        let ss = [h, c, d].map(|r| steady_error(&r.records));
        let (lo, hi) = ss
            .iter()
            .fold((f64::INFINITY, 0.0f64), |(a, b), &v| (a.min(v), b.max(v)));
        out.push(Claim {
            claim: format!("{lh}, {lc}, {ld} converge to the same steady state"),
            verdict: verdict(hi.is_finite() && lo > 0.0 && hi / lo <= SAME_STEADY_STATE_RATIO),
            detail: format!(
                "mean ‖pᵣ − p‖ over the last quarter {:.2e}, {:.2e}, {:.2e} m, rad (ratio {:.1}, at most {SAME_STEADY_STATE_RATIO} allowed)",
                ss[0], ss[1], ss[2], hi / lo
            ),
        });
    }
    out
}

/// The Fig. 9 statements of the README ("What holds") checked on the drawn
/// run (seed 0) of each experiment, from their summaries: the dual
/// controllers beat the nominal computed torque (NTNA) in steady state in the
/// tracking test; dual has the best transient after the reset in each scheme
/// (lowest peak error and cost of its three modes); UT is below EKF (lower
/// line-test cost in every mode and lower tracking steady-state error).
#[must_use]
pub fn fig9_claims(
    tracking: &[dualctl_sim::experiment::Summary],
    line: &[dualctl_sim::experiment::Summary],
) -> Vec<Claim> {
    use ControllerKind::*;
    let find = |s: &'_ [dualctl_sim::experiment::Summary], k: ControllerKind| {
        s.iter().find(|x| x.controller == k.label()).cloned()
    };
    let mut out = Vec::new();
    if let (Some(u), Some(e), Some(n)) = (
        find(tracking, UtDua),
        find(tracking, EkfDua),
        find(tracking, Ntna),
    ) {
        out.push(Claim {
            claim: "UT-DUA and EKF-DUA beat the nominal computed torque (NTNA) in steady state (tracking)".into(),
            verdict: verdict(
                u.steady_state_error < n.steady_state_error
                    && e.steady_state_error < n.steady_state_error,
            ),
            detail: format!(
                "steady-state ‖pᵣ − p‖ {:.2e} and {:.2e} vs {:.2e} m, rad",
                u.steady_state_error, e.steady_state_error, n.steady_state_error
            ),
        });
    }
    for kinds in [[UtHce, UtCau, UtDua], [EkfHce, EkfCau, EkfDua]] {
        let s: Vec<_> = kinds.iter().filter_map(|&k| find(line, k)).collect();
        if s.len() < 3 {
            continue;
        }
        let best_peak = s[2].peak_error <= s[0].peak_error && s[2].peak_error <= s[1].peak_error;
        let best_cost = s[2].cost <= s[0].cost && s[2].cost <= s[1].cost;
        out.push(Claim {
            claim: format!(
                "{} has the best transient after the reset of {}, {}, {}",
                kinds[2].label(),
                kinds[0].label(),
                kinds[1].label(),
                kinds[2].label()
            ),
            verdict: verdict(best_peak && best_cost),
            detail: format!(
                "peak error {:.2e} vs {:.2e}, {:.2e} m, rad; cost {:.2e} vs {:.2e}, {:.2e} m² + rad²",
                s[2].peak_error, s[0].peak_error, s[1].peak_error, s[2].cost, s[0].cost, s[1].cost
            ),
        });
    }
    let pairs = [(UtHce, EkfHce), (UtCau, EkfCau), (UtDua, EkfDua)];
    let mut parts = Vec::new();
    let mut all = true;
    for (u, e) in pairs {
        if let (Some(a), Some(b)) = (find(line, u), find(line, e)) {
            all &= a.cost < b.cost;
            parts.push(format!("{} {:.2e} vs {:.2e}", u.label(), a.cost, b.cost));
        }
    }
    if let (Some(a), Some(b)) = (find(tracking, UtDua), find(tracking, EkfDua)) {
        all &= a.steady_state_error < b.steady_state_error;
        parts.push(format!(
            "tracking steady state {:.2e} vs {:.2e}",
            a.steady_state_error, b.steady_state_error
        ));
    }
    if !parts.is_empty() {
        out.push(Claim {
            claim: "UT below EKF (line-test cost of each mode, tracking steady state)".into(),
            verdict: verdict(all),
            detail: parts.join("; "),
        });
    }
    out
}

#[cfg(test)]
mod figure_claim_tests {
    use super::*;
    use dualctl_sim::experiment::Summary;

    fn summary(name: &str, peak: f64, steady: f64, cost: f64) -> Summary {
        Summary {
            controller: name.into(),
            event_time: 0.0,
            peak_error: peak,
            peak_error_time: 0.0,
            steady_state_error: steady,
            steady_window: 5.0,
            recovery_time: None,
            peak_applied_torque: 1.0,
            peak_requested_torque: 1.0,
            time_saturated: 0.0,
            cost,
            diverged: false,
        }
    }

    /// Issue 14, item 13: each Fig. 9 verdict follows the numbers it is
    /// computed from (and flips when they do).
    #[test]
    fn fig9_verdicts_follow_the_data() {
        let tracking = vec![
            summary("UT-DUA", 0.4, 1e-4, 1.0),
            summary("EKF-DUA", 0.4, 2e-4, 1.0),
            summary("NTNA", 0.4, 5e-3, 1.0),
        ];
        let line: Vec<Summary> = [
            ("UT-HCE", 4e-4, 1e-5),
            ("UT-CAU", 8e-4, 7e-5),
            ("UT-DUA", 2e-4, 5e-6),
            ("EKF-HCE", 3e-4, 9e-6),
            ("EKF-CAU", 2e-4, 3e-5),
            ("EKF-DUA", 4e-4, 8e-6),
        ]
        .iter()
        .map(|&(n, p, c)| summary(n, p, 1e-6, c))
        .collect();
        let v = |t: &[Summary], l: &[Summary]| -> Vec<(String, Verdict)> {
            fig9_claims(t, l)
                .into_iter()
                .map(|c| (c.claim, c.verdict))
                .collect()
        };
        let got = v(&tracking, &line);
        assert_eq!(got.len(), 4, "{got:?}");
        assert_eq!(got[0].1, Verdict::Holds, "dual beat NTNA");
        assert_eq!(got[1].1, Verdict::Holds, "UT-DUA best after the reset");
        assert_eq!(got[2].1, Verdict::Fails, "EKF-DUA's peak is the highest");
        assert_eq!(got[3].1, Verdict::Fails, "UT-HCE costs more than EKF-HCE");
        // Flip the data, flip the verdicts.
        let mut t2 = tracking.clone();
        t2[2].steady_state_error = 1e-5;
        let mut l2 = line.clone();
        l2[5].peak_error = 1e-4;
        l2[0].cost = 1e-6;
        l2[1].cost = 1e-6;
        l2[2].cost = 1e-6;
        l2[0].cost = 2e-6;
        let got = v(&t2, &l2);
        assert_eq!(got[0].1, Verdict::Fails);
        assert_eq!(got[2].1, Verdict::Holds);
        assert_eq!(got[3].1, Verdict::Holds, "{got:?}");
    }
}
