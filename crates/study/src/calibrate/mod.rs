//! `dualctl calibrate`: fit the parameters a paper leaves open to the table
//! it publishes, and see how much of the fit holds on fresh trials
//! (issue 30).
//!
//! # The file
//! A calibration file (`examples/calibrations/*.toml`) names
//! - `base`: the scenario the fit starts from (relative to the file; the
//!   defaults without it);
//! - `[[fit]]`: each key to fit, its `bounds = [lo, hi]` and an optional
//!   `start` (default: the base's value, clamped into the bounds); a key
//!   must hold a number (`trajectory.v0`, `controller.k1`, …);
//! - `[[target]]`: a Table II `statistic` (`median`, `iqr`, `mean`,
//!   `variance`) for `controllers` (names or labels; default the eight whose
//!   paper value is positive: PTNA's variance is printed `< 0.001`), each
//!   against its `value` (default the paper's, [`PAPER_TABLE_II`]; a
//!   `value` needs one controller), with a `weight` (default 1);
//! - `claims_weight` (default 1): the weight of each of the paper's six
//!   claims that does not point the paper's way
//!   ([`Analysis::claim_directions`]); `ranks_weight` (default 0): of the
//!   summed distance between the six adaptive controllers' ranks and the
//!   paper's;
//! - `[[constraint]]`: a `quantity` (`reference-peak-speed`, m/s: the
//!   largest `|v_r|` of the reference over the run; `diverged-fraction`:
//!   the largest fraction of diverged runs of any of the eight) and its
//!   `bounds`;
//! - `fixed`: keys that must not move (default [`STATED_KEYS`], the
//!   settings Section IV-A states); a `[[fit]]` key among them is refused,
//!   naming it;
//! - `trials`, `seed`: the Monte Carlo of every evaluation (the same trials
//!   at every evaluation: common random numbers); `confirm_trials`,
//!   `confirm_seed`: the confirmation run on fresh trials (`confirm_seed`
//!   must differ from `seed`); `max_iterations`, `tolerance`: the
//!   optimiser's budget and stop.
//!
//! # The loss
//! For the Table II `s(x)` of an evaluation at `x`:
//!
//! `L(x) = Σ_t w_t (ln s_t(x) − ln s̄_t)² + w_c · #{claims against the paper}
//!        + w_r · Σ_k |rank_k(x) − rank̄_k| + Σ_c p_c(x)`,
//!
//! a statistic that is not finite (a median of which half the runs
//! diverged) counting [`INFINITE_TERM`] `· w_t`, and a constraint outside
//! its bounds `p_c = `[`CONSTRAINT_PENALTY`]` · (1 + distance / width)`.
//!
//! # The optimiser
//! Nelder–Mead (crate `argmin`, `NelderMead`) over the unit cube of the
//! bounds: a point outside the cube is clamped onto it for the evaluation,
//! plus a penalty of its distance, so every evaluated scenario is inside
//! the bounds. The initial simplex is the start and a step of a quarter of
//! each range along each axis (inward from a bound). Nelder–Mead draws
//! nothing at random, so a file reproduces its fit bit for bit (the
//! evaluations' Monte Carlo is seeded like any other).
//!
//! # Journal, resume, outputs
//! Every evaluation is saved to `evaluations.partial.csv` as it finishes.
//! Resumed, the optimiser replays the same path and takes each evaluation
//! the journal holds instead of running it again (the file and base must be
//! the ones the journal was made with: `calibration.json`). At the end:
//! `evaluations.csv` (every evaluation, in order), `calibrated.toml` (the
//! base with the best point's values: a scenario file), `fit.json` and
//! `report.md` (Table II of the fit, in sample, and of the confirmation,
//! out of sample, beside the paper's; the claims, constraints and loss of
//! both).
//!
//! The calibration room: this file reads and checks the file and runs the
//! fit; `files` writes the journal and the outputs.

mod files;
pub use files::*;

use crate::analysis::{analyse, Analysis, PAPER_TABLE_II};
use crate::config::{ConfigError, Plan, Scenario};
use crate::error::{Result, StudyError};
use dualctl_core::ReferenceTrajectory;
use dualctl_sim::{ControllerId, ControllerKind, CustomControllers};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;
use std::sync::Mutex;

/// The settings Section IV-A states (PAPER-NOTES, "Simulation settings of
/// Section IV-A", Table I and the randomisation): fixed unless the file's
/// `fixed` says otherwise.
pub const STATED_KEYS: [&str; 24] = [
    "robot.r",
    "robot.b",
    "robot.d",
    "robot.m_c",
    "robot.m_w",
    "robot.I_c",
    "robot.I_w",
    "robot.I_m",
    "nominal.d",
    "nominal.m_c",
    "nominal.I_c",
    "controller.period",
    "controller.neurons",
    "controller.p0",
    "controller.q_rho",
    "controller.r_eps",
    "controller.alpha",
    "controller.beta",
    "controller.kappa",
    "controller.k_d",
    "controller.z0_variance",
    "controller.q3_ratio",
    "simulation.noise_std",
    "montecarlo.trials",
];

/// What a statistic that is not finite counts in the loss, times its
/// weight (about `(ln 2·10⁴)²`: worse than any finite miss of Table II).
pub const INFINITE_TERM: f64 = 100.0;
/// The penalty of a constraint outside its bounds, plus its distance.
pub const CONSTRAINT_PENALTY: f64 = 100.0;

dualctl_sim::named_enum! {
    /// A statistic of Table II.
    pub enum Statistic ("statistic") {
        /// The median cost.
        Median = "median",
        /// The interquartile range.
        Iqr = "iqr",
        /// The mean cost.
        Mean = "mean",
        /// The variance of the cost.
        Variance = "variance",
    }
}

dualctl_sim::named_enum! {
    /// A quantity a constraint bounds.
    pub enum Quantity ("quantity") {
        /// The largest `|v_r|` of the reference over the run (m/s).
        ReferencePeakSpeed = "reference-peak-speed",
        /// The largest fraction of diverged runs of any of the eight.
        DivergedFraction = "diverged-fraction",
    }
}

impl Statistic {
    /// Its column of [`PAPER_TABLE_II`] for `kind`.
    #[must_use]
    pub fn paper(self, kind: ControllerKind) -> Option<f64> {
        PAPER_TABLE_II
            .iter()
            .find(|p| p.0 == kind)
            .map(|p| match self {
                Statistic::Median => p.1,
                Statistic::Iqr => p.2,
                Statistic::Mean => p.3,
                Statistic::Variance => p.4,
            })
    }

    /// Its value in `a` for `kind`.
    #[must_use]
    pub fn of(self, a: &Analysis, kind: ControllerKind) -> Option<f64> {
        a.controllers
            .iter()
            .find(|c| c.kind == kind)
            .map(|c| match self {
                Statistic::Median => c.median,
                Statistic::Iqr => c.iqr,
                Statistic::Mean => c.mean,
                Statistic::Variance => c.variance,
            })
    }
}

/// One key to fit.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FitKey {
    /// The scenario key (`section.key`), holding a number.
    pub key: String,
    /// `[lo, hi]`, `lo < hi`, within the key's own range.
    pub bounds: [f64; 2],
    /// Where the fit starts (default: the base's value, clamped).
    #[serde(default)]
    pub start: Option<f64>,
}

/// One target of the loss.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Target {
    /// The statistic.
    pub statistic: Statistic,
    /// The controllers (names or labels; default: the eight whose paper
    /// value is positive).
    #[serde(default)]
    pub controllers: Option<Vec<String>>,
    /// The target value (default: the paper's); only with one controller.
    #[serde(default)]
    pub value: Option<f64>,
    /// The weight.
    #[serde(default = "one")]
    pub weight: f64,
}

/// One constraint.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Constraint {
    /// The quantity.
    pub quantity: Quantity,
    /// `[lo, hi]`.
    pub bounds: [f64; 2],
}

fn one() -> f64 {
    1.0
}
fn default_trials() -> u64 {
    100
}
fn default_confirm_seed() -> u64 {
    1
}
fn default_iterations() -> u64 {
    60
}
fn default_tolerance() -> f64 {
    1e-3
}

/// A calibration file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CalibrationFile {
    /// The base scenario (relative to the file), or the defaults.
    #[serde(default)]
    pub base: Option<PathBuf>,
    /// Monte Carlo trials per evaluation.
    #[serde(default = "default_trials")]
    pub trials: u64,
    /// The evaluations' seed (the same trials at every evaluation).
    #[serde(default)]
    pub seed: u64,
    /// Trials of the confirmation run (default: the base's
    /// `montecarlo.trials`).
    #[serde(default)]
    pub confirm_trials: Option<u64>,
    /// The confirmation's seed: fresh trials, not `seed`.
    #[serde(default = "default_confirm_seed")]
    pub confirm_seed: u64,
    /// Nelder–Mead iterations at most.
    #[serde(default = "default_iterations")]
    pub max_iterations: u64,
    /// Stop when the standard deviation of the simplex's losses is below
    /// this.
    #[serde(default = "default_tolerance")]
    pub tolerance: f64,
    /// Keys that must not move (default [`STATED_KEYS`]).
    #[serde(default)]
    pub fixed: Option<Vec<String>>,
    /// The weight of each claim against the paper's direction.
    #[serde(default = "one")]
    pub claims_weight: f64,
    /// The weight of the ranks' distance from the paper's.
    #[serde(default)]
    pub ranks_weight: f64,
    /// The keys to fit.
    #[serde(rename = "fit", default)]
    pub fit: Vec<FitKey>,
    /// The targets.
    #[serde(rename = "target", default)]
    pub targets: Vec<Target>,
    /// The constraints.
    #[serde(rename = "constraint", default)]
    pub constraints: Vec<Constraint>,
}

/// One term of the statistics' loss: a statistic of a controller and its
/// target.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Term {
    /// The statistic.
    pub statistic: Statistic,
    /// The controller.
    pub controller: ControllerKind,
    /// Its target.
    pub value: f64,
    /// Its weight.
    pub weight: f64,
}

/// A checked calibration: its file, base scenario and loss terms.
#[derive(Debug, Clone)]
pub struct Calibration {
    /// The file as read.
    pub file: CalibrationFile,
    /// The base scenario.
    pub base: Scenario,
    /// The statistics' terms of the loss.
    pub terms: Vec<Term>,
    /// The starting point (one value per fit key).
    pub start: Vec<f64>,
}

/// What one evaluation found.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Evaluation {
    /// Its index (0: the first evaluated).
    pub index: usize,
    /// The fit keys' values.
    pub values: Vec<f64>,
    /// The loss.
    pub loss: f64,
    /// The statistics' part of it.
    pub statistics_loss: f64,
    /// Claims pointing the paper's way, of six.
    pub claims_in_direction: usize,
    /// Claims that hold (significant), of six.
    pub claims_held: usize,
    /// `Σ |rank − paper rank|` of the six adaptive controllers.
    pub rank_distance: u64,
    /// The reference's peak speed (m/s).
    pub peak_speed: f64,
    /// The largest fraction of diverged runs of any of the eight.
    pub diverged_fraction: f64,
    /// The eight's medians, in [`ControllerKind::PAPER`] order.
    pub medians: Vec<f64>,
}

fn config_error(key: &str, value: impl ToString, allowed: impl Into<String>) -> StudyError {
    StudyError::Config(ConfigError {
        key: key.into(),
        value: value.to_string(),
        allowed: allowed.into(),
    })
}

/// The built-in kind a target names (`ut-dua` or `UT-DUA`), one of the
/// eight.
fn paper_kind(name: &str) -> Option<ControllerKind> {
    name.parse::<ControllerKind>()
        .ok()
        .or_else(|| ControllerKind::from_label(name))
        .filter(|k| ControllerKind::PAPER.contains(k))
}

impl Calibration {
    /// Reads and checks the calibration file `path`.
    pub fn load(path: &Path) -> Result<Self> {
        let text = crate::output::read::read_text(
            path,
            crate::output::read::SETTINGS_CAP,
            "calibration file",
        )?;
        let file: CalibrationFile = toml::from_str(&text).map_err(|e| {
            let offset = e.span().map_or(0, |s| s.start);
            let before = &text[..offset.min(text.len())];
            let message = crate::config::translate_toml_error(&text, &e).map_or_else(
                || e.message().trim().to_string(),
                |mut c| {
                    // The calibration's own keys state their own ranges.
                    if let Some(allowed) = own_range(&c.key) {
                        c.allowed = allowed;
                    }
                    c.to_string()
                },
            );
            StudyError::Parse {
                path: path.to_path_buf(),
                line: before.matches('\n').count() + 1,
                column: before
                    .rfind('\n')
                    .map_or(before.len(), |i| before.len() - i - 1)
                    + 1,
                message,
            }
        })?;
        let base = match &file.base {
            None => Scenario::default(),
            Some(b) => {
                let p = path.parent().unwrap_or(Path::new(".")).join(b);
                let btext = crate::output::read::read_text(
                    &p,
                    crate::output::read::SETTINGS_CAP,
                    "scenario file",
                )?;
                Scenario::from_file_text(&p, &btext).map_err(|e| StudyError::Parse {
                    path: e.path,
                    line: e.line,
                    column: e.column,
                    message: e.message,
                })?
            }
        };
        Self::new(file, base)
    }

    /// Checks `file` against `base`: every error names its key, value and
    /// what is allowed.
    pub fn new(file: CalibrationFile, base: Scenario) -> Result<Self> {
        crate::config::check_seed("seed", file.seed)?;
        crate::config::check_seed("confirm_seed", file.confirm_seed)?;
        if file.confirm_seed == file.seed {
            return Err(config_error(
                "confirm_seed",
                file.confirm_seed,
                format!(
                    "a seed other than seed = {} (the confirmation runs on fresh trials)",
                    file.seed
                ),
            ));
        }
        if !(2..=100_000).contains(&file.trials) {
            return Err(config_error("trials", file.trials, "in [2, 100000]"));
        }
        if let Some(t) = file.confirm_trials {
            if !(2..=1_000_000).contains(&t) {
                return Err(config_error("confirm_trials", t, "in [2, 1000000]"));
            }
        }
        if !(1..=10_000).contains(&file.max_iterations) {
            return Err(config_error(
                "max_iterations",
                file.max_iterations,
                "in [1, 10000]",
            ));
        }
        if !(file.tolerance.is_finite() && file.tolerance >= 0.0) {
            return Err(config_error(
                "tolerance",
                file.tolerance,
                "a finite number >= 0",
            ));
        }
        for (key, w) in [
            ("claims_weight", file.claims_weight),
            ("ranks_weight", file.ranks_weight),
        ] {
            if !(w.is_finite() && w >= 0.0) {
                return Err(config_error(key, w, "a finite number >= 0"));
            }
        }
        if file.fit.is_empty() {
            return Err(config_error(
                "fit",
                "[]",
                "at least one [[fit]] key with its bounds",
            ));
        }
        if file.fit.len() > 20 {
            return Err(config_error("fit", file.fit.len(), "at most 20 keys"));
        }
        let fixed: Vec<String> = file
            .fixed
            .clone()
            .unwrap_or_else(|| STATED_KEYS.iter().map(|k| (*k).to_string()).collect());
        for k in &fixed {
            if base.value(k).is_none() {
                return Err(config_error(
                    "fixed",
                    format!("\"{k}\""),
                    format!(
                        "known scenario keys{} (see `dualctl scenario keys`)",
                        crate::config::schema::did_you_mean(k)
                    ),
                ));
            }
        }
        let mut start = Vec::new();
        for (i, f) in file.fit.iter().enumerate() {
            let key = format!("fit.{}", f.key);
            let Some(v) = base.value(&f.key).filter(|v| !v.is_table()) else {
                return Err(config_error(
                    "fit.key",
                    format!("\"{}\"", f.key),
                    format!(
                        "a known scenario key{} such as \"trajectory.v0\"",
                        crate::config::schema::did_you_mean(&f.key)
                    ),
                ));
            };
            let Some(now) = v.as_float().or_else(|| v.as_integer().map(|i| i as f64)) else {
                return Err(config_error(
                    "fit.key",
                    format!("\"{}\"", f.key),
                    format!("a key holding a number (it holds {v})"),
                ));
            };
            if fixed.iter().any(|k| k == &f.key) {
                return Err(config_error(
                    "fit.key",
                    format!("\"{}\"", f.key),
                    "a key not in `fixed` (by default the settings Section IV-A states: set `fixed` to fit it anyway)",
                ));
            }
            if file.fit[..i].iter().any(|g| g.key == f.key) {
                return Err(config_error(
                    "fit.key",
                    format!("\"{}\"", f.key),
                    "each key once",
                ));
            }
            if matches!(f.key.as_str(), "simulation.seed" | "montecarlo.trials") {
                return Err(config_error(
                    "fit.key",
                    format!("\"{}\"", f.key),
                    "a key other than the seed and trials (the calibration's own `seed`, `trials`)",
                ));
            }
            let [lo, hi] = f.bounds;
            if !(lo.is_finite() && hi.is_finite() && lo < hi) {
                return Err(config_error(
                    &format!("{key}.bounds"),
                    format!("[{lo}, {hi}]"),
                    "[lo, hi] with finite lo < hi",
                ));
            }
            for b in [lo, hi] {
                let mut s = base.clone();
                set_value(&mut s, &f.key, b, now_is_integer(&v))
                    .and_then(|()| s.validate())
                    .and_then(|()| s.build().map(|_| ()))
                    .map_err(|e| {
                        config_error(
                            &format!("{key}.bounds"),
                            format!("[{lo}, {hi}]"),
                            e.to_string(),
                        )
                    })?;
            }
            let x = f.start.unwrap_or(now);
            if !x.is_finite() || (f.start.is_some() && !(lo..=hi).contains(&x)) {
                return Err(config_error(
                    &format!("{key}.start"),
                    x,
                    format!("in the bounds [{lo}, {hi}]"),
                ));
            }
            start.push(x.clamp(lo, hi));
        }
        let mut terms = Vec::new();
        for t in &file.targets {
            if !(t.weight.is_finite() && t.weight >= 0.0) {
                return Err(config_error(
                    "target.weight",
                    t.weight,
                    "a finite number >= 0",
                ));
            }
            let kinds: Vec<ControllerKind> = match &t.controllers {
                None => ControllerKind::PAPER
                    .iter()
                    .copied()
                    .filter(|k| t.statistic.paper(*k).is_some_and(|v| v > 0.0))
                    .collect(),
                Some(list) => list
                    .iter()
                    .map(|n| {
                        paper_kind(n).ok_or_else(|| {
                            config_error(
                                "target.controllers",
                                format!("\"{n}\""),
                                format!(
                                    "the paper's eight ({})",
                                    ControllerKind::PAPER.map(|k| k.name()).join(", ")
                                ),
                            )
                        })
                    })
                    .collect::<Result<_>>()?,
            };
            if kinds.is_empty() {
                return Err(config_error(
                    "target.controllers",
                    "[]",
                    "at least one controller",
                ));
            }
            if t.value.is_some() && kinds.len() != 1 {
                return Err(config_error(
                    "target.value",
                    t.value.unwrap_or(f64::NAN),
                    "a value needs exactly one controller (`controllers = [\"ut-dua\"]`)",
                ));
            }
            for k in kinds {
                let value = t.value.or_else(|| t.statistic.paper(k)).unwrap_or(f64::NAN);
                if !(value.is_finite() && value > 0.0) {
                    return Err(config_error(
                        "target.value",
                        value,
                        format!(
                            "a finite number > 0 for {} (the paper prints PTNA's variance as < 0.001: give `value`)",
                            k.label()
                        ),
                    ));
                }
                terms.push(Term {
                    statistic: t.statistic,
                    controller: k,
                    value,
                    weight: t.weight,
                });
            }
        }
        for c in &file.constraints {
            let [lo, hi] = c.bounds;
            if !(lo.is_finite() && hi.is_finite() && lo <= hi) {
                return Err(config_error(
                    "constraint.bounds",
                    format!("[{lo}, {hi}]"),
                    "[lo, hi] with finite lo <= hi",
                ));
            }
        }
        if terms.is_empty() && file.claims_weight == 0.0 && file.ranks_weight == 0.0 {
            return Err(config_error(
                "target",
                "[]",
                "at least one [[target]], or a positive claims_weight or ranks_weight",
            ));
        }
        let mut base = base;
        base.simulation.seed = file.seed;
        Ok(Self {
            file,
            base,
            terms,
            start,
        })
    }

    /// The scenario at `values` (one per fit key), with `trials` trials at
    /// `seed`.
    pub fn scenario_at(&self, values: &[f64], trials: u64, seed: u64) -> Result<Scenario> {
        let mut s = self.base.clone();
        for (f, &x) in self.file.fit.iter().zip(values) {
            let integer = self.base.value(&f.key).is_some_and(|v| now_is_integer(&v));
            set_value(&mut s, &f.key, x, integer)?;
        }
        s.montecarlo.trials = trials;
        s.simulation.seed = seed;
        s.validate()?;
        Ok(s)
    }

    /// The trials of the confirmation run.
    #[must_use]
    pub fn confirm_trials(&self) -> u64 {
        self.file
            .confirm_trials
            .unwrap_or(self.base.montecarlo.trials)
    }

    /// The loss and its parts of the analysis `a` of the plan `plan`.
    #[must_use]
    pub fn judge(&self, plan: &Plan, a: &Analysis, index: usize, values: &[f64]) -> Evaluation {
        let mut statistics_loss = 0.0;
        for t in &self.terms {
            let s = t.statistic.of(a, t.controller).unwrap_or(f64::NAN);
            statistics_loss += if s.is_finite() && s > 0.0 {
                t.weight * (s.ln() - t.value.ln()).powi(2)
            } else {
                t.weight * INFINITE_TERM
            };
        }
        let directions = a.claim_directions();
        let claims_in_direction = directions.iter().filter(|d| **d).count();
        let claims_held = a.claims().iter().filter(|c| c.holds()).count();
        let rank_distance: u64 = PAPER_TABLE_II
            .iter()
            .filter_map(|(k, .., rank)| {
                let ours = a.controllers.iter().find(|c| c.kind == *k)?.rank?;
                Some((ours as i64 - i64::from((*rank)?)).unsigned_abs())
            })
            .sum();
        let peak_speed = peak_speed(plan);
        let diverged_fraction = a
            .controllers
            .iter()
            .filter(|c| {
                c.kind
                    .builtin()
                    .is_some_and(|k| ControllerKind::PAPER.contains(&k))
            })
            .map(|c| c.n_diverged as f64 / c.n.max(1) as f64)
            .fold(0.0, f64::max);
        let mut loss = statistics_loss
            + self.file.claims_weight * (6 - claims_in_direction) as f64
            + self.file.ranks_weight * rank_distance as f64;
        for c in &self.file.constraints {
            let q = match c.quantity {
                Quantity::ReferencePeakSpeed => peak_speed,
                Quantity::DivergedFraction => diverged_fraction,
            };
            loss += constraint_penalty(q, c.bounds);
        }
        let medians = ControllerKind::PAPER
            .iter()
            .map(|&k| Statistic::Median.of(a, k).unwrap_or(f64::NAN))
            .collect();
        Evaluation {
            index,
            values: values.to_vec(),
            loss,
            statistics_loss,
            claims_in_direction,
            claims_held,
            rank_distance,
            peak_speed,
            diverged_fraction,
            medians,
        }
    }

    /// The Monte Carlo of `values` with `trials` trials at `seed`, and its
    /// analysis.
    pub fn run_at(
        &self,
        values: &[f64],
        trials: u64,
        seed: u64,
        threads: Option<usize>,
    ) -> Result<(Plan, Analysis)> {
        let plan = self.scenario_at(values, trials, seed)?.build()?;
        let cancel = AtomicBool::new(false);
        let rows = crate::montecarlo::run_rows_with(
            &plan,
            &CustomControllers::new(),
            threads,
            &cancel,
            &|_, _| {},
        )?
        .ok_or_else(|| config_error("calibrate", "cancelled", "not cancelled"))?;
        let a = analyse(&rows)?;
        Ok((plan, a))
    }
}

/// What the calibration file's own keys allow, in words (for a value of
/// the wrong type).
fn own_range(key: &str) -> Option<String> {
    let names = |n: &[&str]| {
        let v: Vec<String> = n.iter().map(|x| format!("\"{x}\"")).collect();
        format!("one of {}", v.join(", "))
    };
    Some(match key {
        "trials" => "an integer in [2, 100000]".into(),
        "confirm_trials" => "an integer in [2, 1000000]".into(),
        "seed" | "confirm_seed" => crate::config::SEED_ALLOWED.into(),
        "max_iterations" => "an integer in [1, 10000]".into(),
        "tolerance" | "claims_weight" | "ranks_weight" | "target.weight" => {
            "a finite number >= 0".into()
        }
        "target.statistic" => names(&Statistic::NAMES),
        "constraint.quantity" => names(&Quantity::NAMES),
        "fit.bounds" | "constraint.bounds" => "[lo, hi], two numbers".into(),
        "fit.key" => "a scenario key (\"section.key\")".into(),
        "target.controllers" | "fixed" => "an array of names".into(),
        _ => return None,
    })
}

fn now_is_integer(v: &toml::Value) -> bool {
    v.is_integer()
}

/// Sets `key` of `s` to `x` (rounded for a key holding an integer).
fn set_value(
    s: &mut Scenario,
    key: &str,
    x: f64,
    integer: bool,
) -> std::result::Result<(), ConfigError> {
    let v = if integer {
        toml::Value::Integer(x.round() as i64)
    } else {
        toml::Value::Float(x)
    };
    *s = s.with_values([(key, v)])?;
    Ok(())
}

/// The largest `|v_r|` of `plan`'s reference at its control instants (m/s).
#[must_use]
pub fn peak_speed(plan: &Plan) -> f64 {
    let sim = plan.sim();
    let steps = (sim.duration / sim.period).round() as u64;
    (0..=steps)
        .map(|k| plan.trajectory.sample(k as f64 * sim.period).v.abs())
        .fold(0.0, f64::max)
}

/// The penalty of `q` against `[lo, hi]`: 0 inside, else
/// [`CONSTRAINT_PENALTY`] `· (1 + distance / width)`.
#[must_use]
pub fn constraint_penalty(q: f64, [lo, hi]: [f64; 2]) -> f64 {
    if !q.is_finite() {
        return 2.0 * CONSTRAINT_PENALTY;
    }
    let d = if q < lo {
        lo - q
    } else if q > hi {
        q - hi
    } else {
        return 0.0;
    };
    CONSTRAINT_PENALTY * (1.0 + d / (hi - lo).max(1e-9))
}

/// The whole calibration: the fit and its confirmation.
#[derive(Debug, Clone)]
pub struct Outcome {
    /// Every evaluation, in order.
    pub evaluations: Vec<Evaluation>,
    /// The best evaluation (lowest loss; the first of equals).
    pub best: Evaluation,
    /// The analysis of the best point on the fit's trials (in sample).
    pub fit: Analysis,
    /// The confirmation: the best point on fresh trials (out of sample).
    pub confirmation: Evaluation,
    /// Its analysis.
    pub confirmation_analysis: Analysis,
    /// The fitted scenario (the base with the best values).
    pub scenario: Scenario,
    /// Nelder–Mead iterations run.
    pub iterations: u64,
    /// Points taken from the journal instead of run (a resume).
    pub replayed: usize,
    /// Points run (a Monte Carlo each).
    pub runs: usize,
}

/// The cost function Nelder–Mead minimises: the unit cube mapped onto the
/// bounds, evaluations journaled and replayed.
struct Problem<'a> {
    cal: &'a Calibration,
    threads: Option<usize>,
    journal: &'a Journal,
    progress: &'a (dyn Fn(usize, f64) + Sync),
    failure: &'a Mutex<Option<StudyError>>,
}

impl Problem<'_> {
    /// The point of the unit-cube coordinates `u`, and the distance `u`
    /// lies outside the cube.
    fn point(&self, u: &[f64]) -> (Vec<f64>, f64) {
        let mut outside = 0.0;
        let x = self
            .cal
            .file
            .fit
            .iter()
            .zip(u)
            .map(|(f, &ui)| {
                let c = ui.clamp(0.0, 1.0);
                outside += (ui - c).abs();
                let [lo, hi] = f.bounds;
                lo + (hi - lo) * c
            })
            .collect();
        (x, outside)
    }
}

impl argmin::core::CostFunction for Problem<'_> {
    type Param = Vec<f64>;
    type Output = f64;

    fn cost(&self, u: &Self::Param) -> std::result::Result<f64, argmin::core::Error> {
        // argmin's Nelder-Mead unwraps some of its cost calls: a failed
        // evaluation is recorded and every later one returns +inf without
        // running, until the iterations run out; `run` then returns the
        // failure.
        let failed = || {
            self.failure
                .lock()
                .unwrap_or_else(std::sync::PoisonError::into_inner)
                .is_some()
        };
        if failed() {
            return Ok(f64::INFINITY);
        }
        let (x, outside) = self.point(u);
        let e = match self.journal.evaluate(
            &x,
            &|| {
                let (plan, a) =
                    self.cal
                        .run_at(&x, self.cal.file.trials, self.cal.file.seed, self.threads)?;
                Ok((plan, a))
            },
            self.cal,
        ) {
            Ok(e) => e,
            Err(err) => {
                *self
                    .failure
                    .lock()
                    .unwrap_or_else(std::sync::PoisonError::into_inner) = Some(err);
                return Ok(f64::INFINITY);
            }
        };
        (self.progress)(e.index + 1, e.loss);
        Ok(e.loss + CONSTRAINT_PENALTY * outside)
    }
}

/// Runs the calibration into `dir` (resuming its journal when `resume`),
/// calling `progress(evaluations, loss)` after each evaluation.
pub fn run(
    cal: &Calibration,
    dir: &Path,
    resume: bool,
    threads: Option<usize>,
    progress: &(dyn Fn(usize, f64) + Sync),
) -> Result<Outcome> {
    use argmin::core::{Executor, State};
    use argmin::solver::neldermead::NelderMead;
    crate::config::check_threads(threads)?;
    let journal = Journal::open(cal, dir, resume)?;
    let d = cal.file.fit.len();
    let u0: Vec<f64> = cal
        .file
        .fit
        .iter()
        .zip(&cal.start)
        .map(|(f, &x)| (x - f.bounds[0]) / (f.bounds[1] - f.bounds[0]))
        .collect();
    let mut simplex = vec![u0.clone()];
    for i in 0..d {
        let mut v = u0.clone();
        v[i] = if v[i] + 0.25 <= 1.0 {
            v[i] + 0.25
        } else {
            v[i] - 0.25
        };
        simplex.push(v);
    }
    let failure = Mutex::new(None);
    let problem = Problem {
        cal,
        threads,
        journal: &journal,
        progress,
        failure: &failure,
    };
    let solver = NelderMead::new(simplex)
        .with_sd_tolerance(cal.file.tolerance)
        .map_err(|e| config_error("tolerance", cal.file.tolerance, e.to_string()))?;
    let result = Executor::new(problem, solver)
        .configure(|state| state.max_iters(cal.file.max_iterations))
        .run();
    let failure = failure
        .lock()
        .unwrap_or_else(std::sync::PoisonError::into_inner)
        .take();
    if let Some(err) = failure {
        return Err(err);
    }
    let iterations = match result {
        Ok(r) => r.state().get_iter(),
        Err(e) => {
            return Err(config_error(
                "calibrate",
                e.to_string(),
                "an optimiser run without error",
            ))
        }
    };
    let evaluations = journal.evaluations();
    let best = evaluations
        .iter()
        .min_by(|a, b| a.loss.total_cmp(&b.loss).then(a.index.cmp(&b.index)))
        .cloned()
        .ok_or_else(|| config_error("calibrate", "no evaluation", "at least one"))?;
    let (_, fit) = cal.run_at(&best.values, cal.file.trials, cal.file.seed, threads)?;
    let confirm_trials = cal.confirm_trials();
    let (cplan, confirmation_analysis) =
        cal.run_at(&best.values, confirm_trials, cal.file.confirm_seed, threads)?;
    let confirmation = cal.judge(
        &cplan,
        &confirmation_analysis,
        evaluations.len(),
        &best.values,
    );
    let scenario = cal.scenario_at(&best.values, cal.base.montecarlo.trials, 0)?;
    let outcome = Outcome {
        replayed: journal.replayed(),
        runs: journal.runs(),
        evaluations,
        best,
        fit,
        confirmation,
        confirmation_analysis,
        scenario,
        iterations,
    };
    write_outputs(cal, dir, &outcome)?;
    journal.finish()?;
    Ok(outcome)
}

/// The label of a built-in kind as an id.
pub(crate) fn id(k: ControllerKind) -> ControllerId {
    k.into()
}

#[cfg(test)]
mod tests;
