//! `stats.json`: the analysis as written, with its conventions.

use super::*;

pub(super) fn serialize_label<S: serde::Serializer>(
    kind: &ControllerId,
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

/// `stats.json`: the per-controller statistics, the tests, the paper's
/// claims and the conventions used.
#[derive(Debug, Clone, Serialize)]
pub struct StatsJson<'a> {
    /// Per controller, in Table II order.
    pub controllers: &'a [ControllerStats],
    /// Levene's test, Welch's F and Brown–Forsythe F* on ln C, Kruskal–Wallis
    /// H on the raw costs (keys `levene`, `welch`, `brown_forsythe`,
    /// `kruskal_wallis`).
    #[serde(flatten)]
    pub tests: OmnibusTests,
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
