//! What-if studies (`dualctl study FILE.toml`): a set of points in scenario
//! space, each a Monte Carlo comparison over the *same* trials (one master
//! seed, so common random numbers across points), with per-point
//! statistics, paired comparisons and the paper's claims.
//!
//! # The study file
//! ```toml
//! base = "paper-simulation.toml"   # optional scenario, relative to this file
//! trials = 200
//! seed = 0
//! design = "full"                  # "full" factorial or "one-at-a-time"
//! [[factor]]
//! key = "trajectory.v0"            # any scenario key
//! levels = [0.0, 0.5, 1.0]
//! [[factor]]
//! key = "controller.alpha"
//! levels = [1.0, 0.1, 0.001]
//! ```
//! A full factorial runs every combination of levels; one-at-a-time runs
//! the base point and each level of each factor with the others at the
//! base. The scenario's `faults` are injected at every point (the same
//! schedule in every trial and for every controller) and may be a factor:
//! `key = "faults"`, `levels = [[], ["freeze@10,duration=2"]]`. Every level is checked against the scenario schema before
//! anything runs (errors name the study file and the factor's line).
//!
//! # Files
//! `points/NNN/` holds each point's Monte Carlo (its journal, so a study
//! resumes point by point and within a point), `study.json` the study's
//! identity, and:
//! - `study.csv`: one row per point and controller: the factor values, `n`,
//!   `diverged`, median, IQR, mean `ln C` (the conventions of
//!   [`crate::analysis`]: diverged runs cost `+∞`);
//! - `pairs.csv`: one row per point and pair (UT vs EKF per mode; dual vs
//!   cautious and cautious vs HCE per scheme): wins of the first (trials in
//!   which its cost is lower; ties, such as two diverged runs, are left
//!   out), `n` (trials that are not ties), the two-sided exact sign-test
//!   `p` and the median paired cost ratio (first / second, over trials in
//!   which neither diverged);
//! - `claims.csv`: per point, each claim of the paper: `holds`, `fails`
//!   (the opposite is significant) or `not significant`;
//! - `report.md` and one figure per factor, `study-<factor>.{svg,png}`:
//!   the median cost (and quartiles) per adaptive controller against the
//!   level, the other factors at their base values.

pub mod space;
pub mod sweep;

use crate::analysis::Analysis;
use crate::config::{ConfigError, Scenario, TRIALS, TRIALS_ALLOWED};
use crate::error::{Refusal, Result, StudyError};
use crate::journal::Existing;
use crate::montecarlo::shard::Shard;
use crate::output::{write_atomic, write_json};
use dualctl_plot::{Figure, LinePanel, Series};
use dualctl_sim::montecarlo::CostRow;
use dualctl_sim::ControllerKind;
use serde::{Deserialize, Serialize};
use statrs::distribution::{Binomial, DiscreteCDF};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

dualctl_sim::named_enum! {
    /// How the points of a study are laid out.
    #[derive(Default)]
    pub enum Design ("design") {
        /// Every combination of the factors' levels.
        #[default]
        Full = "full",
        /// The base point, then each level of each factor with the others
        /// at the base.
        OneAtATime = "one-at-a-time",
    }
}

/// The scenario key or keys a factor sets.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum Keys {
    /// One key (`section.key`); each level is its value.
    One(String),
    /// Several keys set together (e.g. `["controller.alpha",
    /// "controller.kappa"]`); each level is an array of their values.
    Many(Vec<String>),
}

impl Keys {
    /// The keys.
    #[must_use]
    pub fn list(&self) -> Vec<&str> {
        match self {
            Keys::One(k) => vec![k.as_str()],
            Keys::Many(v) => v.iter().map(String::as_str).collect(),
        }
    }

    /// The factor's name in files and figures: the keys joined with `+`.
    #[must_use]
    pub fn label(&self) -> String {
        self.list().join("+")
    }
}

/// One factor: a scenario key (or keys set together) and its levels.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Factor {
    /// The scenario key or keys.
    pub key: Keys,
    /// Its levels (values as in a scenario file; for several keys, an
    /// array of their values each).
    pub levels: Vec<toml::Value>,
}

impl Factor {
    /// The `(key, value)` pairs that `level` sets, or why it cannot.
    fn assignments(
        &self,
        level: &toml::Value,
    ) -> std::result::Result<Vec<(String, toml::Value)>, String> {
        match &self.key {
            Keys::One(k) => Ok(vec![(k.clone(), level.clone())]),
            Keys::Many(keys) => match level.as_array() {
                Some(values) if values.len() == keys.len() => {
                    Ok(keys.iter().cloned().zip(values.iter().cloned()).collect())
                }
                _ => Err(format!(
                    "level {level} must be an array of {} values (one per key)",
                    keys.len()
                )),
            },
        }
    }
}

fn default_trials() -> u64 {
    200
}

/// A study file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StudyFile {
    /// The base scenario (relative to the study file), or the defaults.
    #[serde(default)]
    pub base: Option<PathBuf>,
    /// Monte Carlo trials per point.
    #[serde(default = "default_trials")]
    pub trials: u64,
    /// Master seed (the same trials at every point).
    #[serde(default)]
    pub seed: u64,
    /// The layout of the points.
    #[serde(default)]
    pub design: Design,
    /// The factors.
    #[serde(rename = "factor", default)]
    pub factors: Vec<Factor>,
}

/// One point of a study: the factor values and its scenario.
#[derive(Debug, Clone, PartialEq)]
pub struct Point {
    /// `(factor label, level)` of every factor at this point.
    pub values: Vec<(String, toml::Value)>,
    /// The scenario of the point (trials and seed the study's).
    pub scenario: Scenario,
}

/// A validated study: its file, base scenario and points.
#[derive(Debug, Clone)]
pub struct Study {
    /// The file as read.
    pub file: StudyFile,
    /// The base scenario.
    pub base: Scenario,
    /// The points, in order.
    pub points: Vec<Point>,
}

fn parse_error(path: &Path, text: &str, offset: usize, message: String) -> StudyError {
    let before = &text[..offset.min(text.len())];
    let line = before.matches('\n').count() + 1;
    let column = before
        .rfind('\n')
        .map_or(before.len(), |i| before.len() - i - 1)
        + 1;
    StudyError::Parse {
        path: path.to_path_buf(),
        line,
        column,
        message,
    }
}

/// The byte offset of the `i`-th `[[factor]]` table's `key` line (or the
/// table header, or the start).
fn factor_offset(text: &str, i: usize) -> usize {
    let mut seen = 0;
    let mut offset = 0;
    for line in text.split_inclusive('\n') {
        let t = line.trim_start();
        if t.starts_with("[[factor]]") {
            let this = seen == i;
            seen += 1;
            if this {
                let header = offset;
                // The key line follows; fall back to the header.
                let rest = &text[offset + line.len()..];
                let mut o = offset + line.len();
                for l in rest.split_inclusive('\n') {
                    let lt = l.trim_start();
                    if lt.starts_with('[') {
                        break;
                    }
                    if lt.starts_with("key") {
                        return o + (l.len() - lt.len());
                    }
                    o += l.len();
                }
                return header;
            }
        }
        offset += line.len();
    }
    0
}

/// Checks the keys of factor `f` (the `i`-th, 0-based): at least one, each
/// a known leaf key of `base` (`section.key`, or a top-level key such as
/// `faults`), not a section; the error names the factor and the key.
fn check_keys(f: &Factor, i: usize, base: &Scenario) -> std::result::Result<(), String> {
    let which = format!("[[factor]] number {}", i + 1);
    let keys = f.key.list();
    if keys.is_empty() {
        return Err(format!(
            "{which}: key = []: must be a scenario key (\"section.key\") or a non-empty array of them"
        ));
    }
    for k in keys {
        let known = match value_of(base, k) {
            _ if k.trim().is_empty() => false,
            Some(toml::Value::Table(_)) | None => false,
            Some(_) => true,
        };
        if !known {
            let name = if f.key.label().trim().is_empty() || k.trim().is_empty() {
                which.clone()
            } else {
                format!("factor {}", f.key.label())
            };
            return Err(format!(
                "{name}: key = \"{k}\": must be a known scenario key such as \"controller.alpha\" (see `dualctl scenario default`)"
            ));
        }
    }
    Ok(())
}

/// The level of factor `f` in `sc` (an array for several keys).
fn level_of(sc: &Scenario, f: &Factor) -> Option<toml::Value> {
    match &f.key {
        Keys::One(k) => value_of(sc, k),
        Keys::Many(keys) => keys
            .iter()
            .map(|k| value_of(sc, k))
            .collect::<Option<Vec<_>>>()
            .map(toml::Value::Array),
    }
}

/// The value of scenario `key` in `sc`.
fn value_of(sc: &Scenario, key: &str) -> Option<toml::Value> {
    let mut v = toml::Value::try_from(sc).ok()?;
    for part in key.split('.') {
        v = v.as_table()?.get(part)?.clone();
    }
    Some(v)
}

impl Study {
    /// Reads and validates a study file: syntax, unknown keys, `trials`,
    /// every factor's key and every level (against the base scenario);
    /// errors name the file and line.
    pub fn load(path: &Path) -> Result<Self> {
        let text =
            crate::output::read::read_text(path, crate::output::read::SETTINGS_CAP, "study file")?;
        Self::from_text(path, &text)
    }

    /// [`load`](Self::load) from the file's text (`path` for messages and
    /// to resolve `base`).
    pub fn from_text(path: &Path, text: &str) -> Result<Self> {
        let file: StudyFile = toml::from_str(text).map_err(|e| {
            let offset = e.span().map_or(0, |s| s.start);
            let message = crate::config::translate_toml_error(text, &e).map_or_else(
                || e.message().trim().to_string(),
                |mut c| {
                    // The study's own keys state their own ranges.
                    match c.key.as_str() {
                        "trials" => c.allowed = format!("an integer {TRIALS_ALLOWED}"),
                        "seed" => c.allowed = crate::config::SEED_ALLOWED.into(),
                        "design" => {
                            let names: Vec<String> =
                                Design::NAMES.iter().map(|n| format!("\"{n}\"")).collect();
                            c.allowed = format!("one of {}", names.join(", "));
                        }
                        "factor.key" => {
                            c.allowed =
                                "a scenario key (\"section.key\") or an array of them".into();
                        }
                        _ => {}
                    }
                    c.to_string()
                },
            );
            parse_error(path, text, offset, message)
        })?;
        let at = |needle: &str| text.find(needle).unwrap_or(0);
        if let Err(e) = crate::config::check_seed("seed", file.seed) {
            return Err(parse_error(path, text, at("seed"), e.to_string()));
        }
        if !TRIALS.contains(&file.trials) {
            return Err(parse_error(
                path,
                text,
                at("trials"),
                format!("trials = {}: must be {TRIALS_ALLOWED}", file.trials),
            ));
        }
        if file.factors.is_empty() {
            return Err(parse_error(
                path,
                text,
                0,
                "a study needs at least one [[factor]] with a key and levels".into(),
            ));
        }
        let base = match &file.base {
            None => Scenario::default(),
            Some(b) => {
                let p = path.parent().unwrap_or(Path::new(".")).join(b);
                let btext = crate::output::read::read_text(
                    &p,
                    crate::output::read::SETTINGS_CAP,
                    "scenario file",
                )
                .map_err(|e| {
                    parse_error(
                        path,
                        text,
                        at("base"),
                        match e {
                            StudyError::Io { source, .. } => format!(
                                "base = \"{}\": cannot read '{}': {source}",
                                b.display(),
                                p.display()
                            ),
                            e => format!("base = \"{}\": {e}", b.display()),
                        },
                    )
                })?;
                Scenario::from_file_text(&p, &btext).map_err(|e| StudyError::Parse {
                    path: e.path,
                    line: e.line,
                    column: e.column,
                    message: e.message,
                })?
            }
        };
        Self::checked(file, base, &|i, message| {
            parse_error(path, text, factor_offset(text, i), message)
        })
    }

    /// A study of `file`'s factors from the scenario `base` (its `base`
    /// field is ignored), as the predefined studies (`dualctl sweep`) build
    /// it: every level checked, errors naming the factor's key.
    pub fn from_scenario(base: Scenario, file: StudyFile) -> Result<Self> {
        if !TRIALS.contains(&file.trials) {
            return Err(StudyError::Config(ConfigError {
                key: "study.trials".into(),
                value: file.trials.to_string(),
                allowed: TRIALS_ALLOWED.into(),
            }));
        }
        let keys: Vec<String> = file.factors.iter().map(|f| f.key.label()).collect();
        Self::checked(file, base, &|i, message| {
            StudyError::Config(ConfigError {
                key: keys.get(i).cloned().unwrap_or_else(|| "study".into()),
                value: String::new(),
                allowed: message,
            })
        })
    }

    /// Checks every factor and level against `base` (`locate(i, message)`
    /// words an error of factor `i`), then lays out the points.
    fn checked(
        file: StudyFile,
        base: Scenario,
        locate: &dyn Fn(usize, String) -> StudyError,
    ) -> Result<Self> {
        if file.factors.is_empty() {
            return Err(locate(0, "a study needs at least one factor".into()));
        }
        let mut seen: Vec<String> = Vec::new();
        for (i, f) in file.factors.iter().enumerate() {
            let label = f.key.label();
            let here = |message: String| locate(i, message);
            check_keys(f, i, &base).map_err(here)?;
            if f.levels.is_empty() {
                return Err(here(format!(
                    "factor {label}: levels = []: must be at least one level"
                )));
            }
            for k in f.key.list() {
                if seen.iter().any(|s| s == k) {
                    return Err(here(format!("factor {label}: the key {k} is given twice")));
                }
                if k == "montecarlo.trials" || k == "simulation.seed" {
                    return Err(here(format!(
                        "factor {label}: trials and seed are the study's own (`trials`, `seed`)"
                    )));
                }
                seen.push(k.to_string());
            }
            for level in &f.levels {
                let pairs = f
                    .assignments(level)
                    .map_err(|e| here(format!("factor {label}: {e}")))?;
                base.with_values(pairs.iter().map(|(k, v)| (k.as_str(), v.clone())))
                    .and_then(|s| s.validate().map(|()| s))
                    .and_then(|s| s.build().map(|_| ()))
                    .map_err(|e: ConfigError| here(format!("factor {label}: {e}")))?;
            }
        }
        let mut base = base;
        base.montecarlo.trials = file.trials;
        base.simulation.seed = file.seed;
        let points = Self::layout(&file, &base)?;
        Ok(Self { file, base, points })
    }

    fn layout(file: &StudyFile, base: &Scenario) -> Result<Vec<Point>> {
        let make = |values: Vec<(String, toml::Value)>| -> Result<Point> {
            let mut pairs = Vec::new();
            for (f, (_, level)) in file.factors.iter().zip(&values) {
                // Checked in `from_text`.
                pairs.extend(f.assignments(level).unwrap_or_default());
            }
            let scenario = base.with_values(pairs.iter().map(|(k, v)| (k.as_str(), v.clone())))?;
            scenario.validate()?;
            if !scenario.faults.is_empty() {
                // The point's fault schedule against every trial's robot,
                // before any point runs.
                let plan = scenario.build()?;
                let mc = crate::montecarlo::study(&plan);
                crate::montecarlo::check_faults(&mc, 0..mc.trials)?;
            }
            Ok(Point { values, scenario })
        };
        let base_values: Vec<(String, toml::Value)> = file
            .factors
            .iter()
            .map(|f| {
                let v = level_of(base, f).unwrap_or_else(|| f.levels[0].clone());
                (f.key.label(), v)
            })
            .collect();
        let mut points = Vec::new();
        match file.design {
            Design::Full => {
                let mut idx = vec![0usize; file.factors.len()];
                loop {
                    points.push(make(
                        file.factors
                            .iter()
                            .zip(&idx)
                            .map(|(f, &i)| (f.key.label(), f.levels[i].clone()))
                            .collect(),
                    )?);
                    // Odometer over the levels, last factor fastest.
                    let mut d = file.factors.len();
                    loop {
                        if d == 0 {
                            return Ok(points);
                        }
                        d -= 1;
                        idx[d] += 1;
                        if idx[d] < file.factors[d].levels.len() {
                            break;
                        }
                        idx[d] = 0;
                    }
                }
            }
            Design::OneAtATime => {
                points.push(make(base_values.clone())?);
                for (i, f) in file.factors.iter().enumerate() {
                    for level in &f.levels {
                        if *level == base_values[i].1 {
                            continue;
                        }
                        let mut v = base_values.clone();
                        v[i].1 = level.clone();
                        points.push(make(v)?);
                    }
                }
                Ok(points)
            }
        }
    }
}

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

/// The paired comparison of `a` against `b` in `rows`.
#[must_use]
pub fn paired(rows: &[CostRow], a: ControllerKind, b: ControllerKind) -> Paired {
    let cost = |k: ControllerKind| -> Vec<(u64, f64)> {
        rows.iter()
            .filter(|r| r.controller == k)
            .map(|r| (r.trial, r.cost))
            .collect()
    };
    let (ca, cb) = (cost(a), cost(b));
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

/// Options of a study run.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct StudyOptions {
    /// Worker threads (results do not depend on it).
    pub threads: Option<usize>,
    /// Continue an interrupted study in the folder.
    pub resume: bool,
    /// Discard the folder's earlier study.
    pub force: bool,
}

/// The outcome of a study.
#[derive(Debug, Clone)]
pub struct StudyOutcome {
    /// Per point, its analysis and rows.
    pub points: Vec<(Analysis, Vec<CostRow>)>,
    /// The printed summary.
    pub text: String,
    /// Journal lines dropped on resume, over all points (their trials were
    /// run again).
    pub warnings: Vec<crate::journal::JournalWarning>,
}

#[derive(Serialize)]
struct StudyJson<'a> {
    command: &'static str,
    file: &'a StudyFile,
    base: &'a Scenario,
    points: Vec<&'a [(String, toml::Value)]>,
}

/// A CSV field: quoted when it holds a comma or a quote.
fn csv_field(v: &str) -> String {
    if v.contains(',') || v.contains('"') {
        format!("\"{}\"", v.replace('"', "\"\""))
    } else {
        v.to_string()
    }
}

fn csv_value(v: &toml::Value) -> String {
    match v {
        toml::Value::String(s) => s.clone(),
        other => other.to_string(),
    }
}

/// `study.json`: the study's settings, checked on resume and by a merge.
fn study_json(study: &Study, dir: &Path) -> Result<serde_json::Value> {
    let meta = StudyJson {
        command: "study",
        file: &study.file,
        base: &study.base,
        points: study.points.iter().map(|p| p.values.as_slice()).collect(),
    };
    serde_json::to_value(&meta).map_err(|e| StudyError::Io {
        path: dir.join("study.json"),
        source: e.into(),
    })
}

/// Checks `dir` for `study` under `options` (a folder holding a study is
/// refused unless resumed with the same settings or forced) and writes
/// `study.json`; the journal mode of its points (for [`point_dir`]). The
/// first step of [`run`], public for a front-end that runs the points'
/// trials on its own workers (Python's Ray driver), then calls
/// [`finish`].
pub fn open_study(study: &Study, dir: &Path, options: &StudyOptions) -> Result<Existing> {
    let meta_value = study_json(study, dir)?;
    let meta_path = dir.join("study.json");
    // Refuse before anything runs if an output would overwrite a file
    // dualctl did not write.
    crate::output::check_claimable(
        dir,
        &[
            "study.json",
            "study.csv",
            "pairs.csv",
            "claims.csv",
            "report.md",
        ],
    )?;
    if meta_path.exists() {
        let old = crate::output::read::read_text(
            &meta_path,
            crate::output::read::SETTINGS_CAP,
            "settings file",
        )?;
        let same = serde_json::from_str::<serde_json::Value>(&old).ok() == Some(meta_value.clone());
        if !options.resume && !options.force {
            return Err(StudyError::Refused {
                dir: dir.to_path_buf(),
                kind: Refusal::HoldsStudy {
                    what: "study",
                    command: "study",
                },
            });
        }
        if options.resume && !same {
            return Err(StudyError::Refused {
                dir: dir.to_path_buf(),
                kind: study_difference(&old, &meta_value, study),
            });
        }
        if options.force {
            // Only what dualctl wrote there (the manifest's files, at any
            // depth): a user's file under points/ stays.
            crate::output::remove_listed(dir, "points")?;
        }
    }
    crate::output::set_identity(
        dir,
        "study",
        Some(crate::journal::settings_hash(&meta_value.to_string())),
    )?;
    write_json(&meta_path, &meta_value)?;
    Ok(if options.resume {
        Existing::Resume
    } else {
        Existing::Overwrite
    })
}

/// Why a resumed study's settings (`study.json` text `old`) are not this
/// run's `new`: the first differing setting with both values, named as the
/// study file names it (`trials`, `factor[0].levels[1]`) or, in the base
/// scenario, `base controller.alpha`.
fn study_difference(old: &str, new: &serde_json::Value, study: &Study) -> Refusal {
    let Ok(old_value) = serde_json::from_str::<serde_json::Value>(old) else {
        return Refusal::SettingsDiffer("study (its study.json cannot be read)");
    };
    // The study file's own keys first (its seed and trials are also in the
    // base scenario and the points).
    let in_file = match (old_value.get("file"), new.get("file")) {
        (Some(a), Some(b)) => {
            crate::journal::first_difference(a, b).map(|(k, x, y)| (format!("file.{k}"), x, y))
        }
        _ => None,
    };
    let Some((key, journal, this_run)) =
        in_file.or_else(|| crate::journal::first_difference(&old_value, new))
    else {
        return Refusal::SettingsDiffer("study");
    };
    let (key, scenario_key) = if let Some(k) = key.strip_prefix("file.") {
        (k.to_string(), None)
    } else if let Some(k) = key.strip_prefix("base.") {
        (format!("base {k}"), Some(k.to_string()))
    } else {
        (key, None)
    };
    let (journal, this_run) = match &scenario_key {
        Some(k) => {
            let old_base: Option<Scenario> = old_value
                .get("base")
                .and_then(|b| serde_json::from_value(b.clone()).ok());
            (
                crate::config::shown_setting(k, &journal, old_base.as_ref()),
                crate::config::shown_setting(k, &this_run, Some(&study.base)),
            )
        }
        None => (journal, this_run),
    };
    Refusal::SettingDiffers {
        key,
        journal,
        this_run,
    }
}

/// The folder of point `i` of the study in `dir`, created, and the journal
/// mode of its Monte Carlo run (a resumed point with no journal yet starts
/// fresh).
pub fn point_dir(
    dir: &Path,
    i: usize,
    existing: Existing,
) -> Result<(std::path::PathBuf, Existing)> {
    let pdir = dir.join("points").join(format!("{i:03}"));
    std::fs::create_dir_all(&pdir).map_err(StudyError::io(&pdir))?;
    let mode = if existing == Existing::Resume
        && !pdir.join("costs.csv").exists()
        && !pdir.join("costs.partial.csv").exists()
    {
        Existing::Overwrite
    } else {
        existing
    };
    Ok((pdir, mode))
}

/// Runs `study` into `dir`; `progress(point, points)` after each point.
pub fn run(
    study: &Study,
    dir: &Path,
    options: &StudyOptions,
    progress: &(dyn Fn(usize, usize) + Sync),
) -> Result<StudyOutcome> {
    let existing = open_study(study, dir, options)?;
    let mut results = Vec::new();
    let mut warnings = Vec::new();
    for (i, p) in study.points.iter().enumerate() {
        let (pdir, mode) = point_dir(dir, i, existing)?;
        let plan = p.scenario.build()?;
        let out = crate::montecarlo::run(&plan, &pdir, mode, options.threads, &|_, _| {})?;
        warnings.extend(out.warnings);
        results.push((out.analysis, out.rows));
        progress(i + 1, study.points.len());
    }
    let text = write_outputs(study, &results, dir)?;
    Ok(StudyOutcome {
        points: results,
        text,
        warnings,
    })
}

/// The last step of [`run`] for a front-end that ran every point's Monte
/// Carlo itself (into [`point_dir`]'s folders): reads each point's
/// `costs.csv`, analyses it and writes `study.csv`, `pairs.csv`,
/// `claims.csv`, `report.md` and the figures.
pub fn finish(study: &Study, dir: &Path) -> Result<StudyOutcome> {
    let mut results = Vec::with_capacity(study.points.len());
    for i in 0..study.points.len() {
        let path = dir.join("points").join(format!("{i:03}")).join("costs.csv");
        let bytes =
            crate::output::read::read_capped(&path, crate::output::read::TABLE_CAP, "costs.csv")?;
        crate::output::verify_checksum(&path, &bytes)?;
        let text = crate::output::read::utf8(&path, bytes)?;
        let rows: Vec<CostRow> = text.lines().skip(1).filter_map(CostRow::from_csv).collect();
        if rows.len() as u64 != study.file.trials * 8 {
            return Err(StudyError::Refused {
                dir: dir.to_path_buf(),
                kind: Refusal::Incomplete(path),
            });
        }
        results.push((crate::analysis::analyse(&rows)?, rows));
    }
    let text = write_outputs(study, &results, dir)?;
    Ok(StudyOutcome {
        points: results,
        text,
        warnings: Vec::new(),
    })
}

/// Runs shard `shard` of `study` into `dir` (`dualctl study --shard
/// I/N`): `study.json`, and at every point the trials `t mod N = I` as a
/// Monte Carlo shard (`points/NNN/`: its `costs.csv` and `shard.json`, see
/// [`crate::montecarlo::shard`]); [`merge_checked`] joins the shards. `progress(point,
/// points)` after each point.
pub fn run_shard(
    study: &Study,
    dir: &Path,
    options: &StudyOptions,
    shard: Shard,
    progress: &(dyn Fn(usize, usize) + Sync),
) -> Result<Vec<crate::montecarlo::ShardOutcome>> {
    let existing = open_study(study, dir, options)?;
    let mut out = Vec::new();
    for (i, p) in study.points.iter().enumerate() {
        let (pdir, mode) = point_dir(dir, i, existing)?;
        let plan = p.scenario.build()?;
        out.push(crate::montecarlo::run_shard(
            &plan,
            &pdir,
            shard,
            mode,
            options.threads,
            &|_, _| {},
        )?);
        progress(i + 1, study.points.len());
    }
    Ok(out)
}

/// Whether `dir` holds a study (its `study.json`) rather than one Monte
/// Carlo run.
#[must_use]
pub fn is_study(dir: &Path) -> bool {
    dir.join("study.json").exists()
}

/// The shards of one study (folders written by [`run_shard`]), checked
/// (one `study.json`; at every point one Monte Carlo study, every trial
/// exactly once, see [`crate::montecarlo::merge::check`]) before anything is written,
/// then merged into the folder `prepare()` returns (called once every
/// check has passed, e.g. [`crate::output::prepare_out`]): the same files as
/// [`run`] writes, byte for byte but `timing.json`.
pub fn merge_checked(
    dirs: &[std::path::PathBuf],
    prepare: &dyn Fn() -> Result<std::path::PathBuf>,
) -> Result<StudyOutcome> {
    let refuse = |m: String| StudyError::Merge(m);
    let Some(first) = dirs.first() else {
        return Err(refuse("no shard folders given".into()));
    };
    let read = |d: &Path| -> Result<serde_json::Value> {
        let p = d.join("study.json");
        let text =
            crate::output::read::read_text(&p, crate::output::read::SETTINGS_CAP, "settings file")
                .map_err(|e| match e {
                    StudyError::Io { source, .. } => refuse(format!(
                        "'{}' is not a study shard's folder (no readable study.json: {source})",
                        d.display()
                    )),
                    e => e,
                })?;
        serde_json::from_str(&text)
            .map_err(|e| refuse(format!("'{}' is not a study's settings: {e}", p.display())))
    };
    let meta = read(first)?;
    for d in &dirs[1..] {
        let other = read(d)?;
        if other != meta {
            let what = crate::journal::first_difference(&meta, &other)
                .map(|(k, a, b)| format!(": {k} is {b} there, {a} in '{}'", first.display()))
                .unwrap_or_default();
            return Err(refuse(format!(
                "'{}' is a shard of another study{what}; nothing was written",
                d.display()
            )));
        }
    }
    let file: StudyFile = serde_json::from_value(meta["file"].clone())
        .map_err(|e| refuse(format!("'{}/study.json': file: {e}", first.display())))?;
    let base: Scenario = serde_json::from_value(meta["base"].clone())
        .map_err(|e| refuse(format!("'{}/study.json': base: {e}", first.display())))?;
    let study = Study::from_scenario(base, file)?;
    if study_json(&study, first)? != meta {
        return Err(refuse(format!(
            "'{}/study.json' does not read back as the same study (written by another dualctl?)",
            first.display()
        )));
    }
    let mut merged = Vec::with_capacity(study.points.len());
    for i in 0..study.points.len() {
        let pdirs: Vec<std::path::PathBuf> = dirs
            .iter()
            .map(|d| d.join("points").join(format!("{i:03}")))
            .collect();
        merged.push(crate::montecarlo::merge::check(&pdirs)?);
    }
    let out_dir = prepare()?;
    let out = out_dir.as_path();
    crate::output::check_claimable(
        out,
        &[
            "study.json",
            "study.csv",
            "pairs.csv",
            "claims.csv",
            "report.md",
        ],
    )?;
    crate::output::set_identity(
        out,
        "study",
        Some(crate::journal::settings_hash(&meta.to_string())),
    )?;
    write_json(&out.join("study.json"), &meta)?;
    let mut results = Vec::with_capacity(merged.len());
    for (i, m) in merged.iter().enumerate() {
        let pdir = out.join("points").join(format!("{i:03}"));
        std::fs::create_dir_all(&pdir).map_err(StudyError::io(&pdir))?;
        let o = m.write(&pdir)?;
        results.push((o.analysis, o.rows));
    }
    let text = write_outputs(&study, &results, out)?;
    Ok(StudyOutcome {
        points: results,
        text,
        warnings: Vec::new(),
    })
}

fn write_outputs(
    study: &Study,
    results: &[(Analysis, Vec<CostRow>)],
    dir: &Path,
) -> Result<String> {
    let labels: Vec<String> = study.file.factors.iter().map(|f| f.key.label()).collect();
    let keys: Vec<&str> = labels.iter().map(String::as_str).collect();
    let head = |rest: &str| {
        let mut h = String::from("point");
        for k in &keys {
            h.push(',');
            h.push_str(k);
        }
        h.push(',');
        h.push_str(rest);
        h.push('\n');
        h
    };
    let prefix = |i: usize, p: &Point| {
        let mut s = i.to_string();
        for (_, v) in &p.values {
            s.push(',');
            s.push_str(&csv_field(&csv_value(v)));
        }
        s
    };
    let mut study_csv = head("controller,n,diverged,median,iqr,mean_log");
    let mut pairs_csv = head("first,second,wins_first,n,p_sign,median_ratio");
    let mut claims_csv = head("claim,verdict,detail");
    let mut report = String::from("# dualctl study\n\n");
    let _ = writeln!(
        report,
        "{} points ({} design), {} trials each, master seed {} (the same trials at every point).\n",
        study.points.len(),
        study.file.design,
        study.file.trials,
        study.file.seed
    );
    if !study.base.faults.is_empty() {
        let list: Vec<String> = study.base.faults.iter().map(|f| format!("`{f}`")).collect();
        let _ = writeln!(
            report,
            "Faults of the base scenario, injected at every point where a factor does not set `faults` (the same schedule in every trial and for every controller): {}.\n",
            list.join(", ")
        );
    }
    let _ = writeln!(
        report,
        "| point | {} | UT-HCE < EKF-HCE | UT-CAU < EKF-CAU | UT-DUA < EKF-DUA | claims holding |",
        keys.join(" | ")
    );
    let _ = writeln!(report, "|---|{}---|---|---|---|", "---|".repeat(keys.len()));
    let mut text = String::new();
    for (i, ((a, rows), p)) in results.iter().zip(&study.points).enumerate() {
        let pre = prefix(i, p);
        for c in &a.controllers {
            let _ = writeln!(
                study_csv,
                "{pre},{},{},{},{},{},{}",
                c.kind.label(),
                c.n,
                c.n_diverged,
                c.median,
                c.iqr,
                c.log_mean
            );
        }
        let mut cells = Vec::new();
        for (x, y) in PAIRS {
            let pr = paired(rows, x, y);
            let _ = writeln!(
                pairs_csv,
                "{pre},{},{},{},{},{},{}",
                x.label(),
                y.label(),
                pr.wins,
                pr.n,
                pr.p,
                pr.median_ratio
            );
            if x.is_ekf() != y.is_ekf() {
                cells.push(format!(
                    "{}/{} (p = {:.2e}, ratio {:.3})",
                    pr.wins, pr.n, pr.p, pr.median_ratio
                ));
            }
        }
        let claims = a.claims();
        let holding = claims.iter().filter(|c| c.holds()).count();
        for c in &claims {
            let _ = writeln!(
                claims_csv,
                "{pre},\"{}\",{},\"{}\"",
                c.claim,
                c.verdict,
                c.detail.replace('"', "'")
            );
        }
        let vals: Vec<String> = p.values.iter().map(|(_, v)| csv_value(v)).collect();
        let _ = writeln!(
            report,
            "| {i} | {} | {} | {holding} of {} |",
            vals.join(" | "),
            cells.join(" | "),
            claims.len()
        );
        let _ = writeln!(
            text,
            "point {i} ({}): UT < EKF in {} ; {holding} of {} claims hold",
            p.values
                .iter()
                .map(|(k, v)| format!("{k} = {}", csv_value(v)))
                .collect::<Vec<_>>()
                .join(", "),
            cells.join(", "),
            claims.len()
        );
    }
    let _ = writeln!(report, "\nPer point and controller: `study.csv`; paired comparisons (wins of the first over the trials that are not ties, the two-sided sign test, the median paired cost ratio over trials in which neither diverged): `pairs.csv`; every claim's verdict: `claims.csv`.\n");
    for f in &study.file.factors {
        let name = figure_name(f);
        let _ = writeln!(report, "![{}]({name}.png)\n", f.key.label());
    }
    write_atomic(&dir.join("study.csv"), study_csv.as_bytes())?;
    write_atomic(&dir.join("pairs.csv"), pairs_csv.as_bytes())?;
    write_atomic(&dir.join("claims.csv"), claims_csv.as_bytes())?;
    write_atomic(&dir.join("report.md"), report.as_bytes())?;
    factor_figures(study, results, dir)?;
    Ok(text)
}

/// `study-<key>` (keys joined with `+`; `.` and brackets as `-`).
fn figure_name(f: &Factor) -> String {
    format!("study-{}", f.key.label().replace(['.', '[', ']'], "-"))
}

/// One figure per factor: median and quartiles of each adaptive controller
/// against the factor's level, the other factors at their base values
/// (the first point with that level if the base value is not a level).
fn factor_figures(study: &Study, results: &[(Analysis, Vec<CostRow>)], dir: &Path) -> Result<()> {
    let base_of = |key: &str| value_of(&study.base, key);
    for (fi, f) in study.file.factors.iter().enumerate() {
        let numeric: Option<Vec<f64>> = f
            .levels
            .iter()
            .map(|l| l.as_float().or_else(|| l.as_integer().map(|i| i as f64)))
            .collect();
        let x_of = |li: usize| numeric.as_ref().map_or(li as f64, |v| v[li]);
        let mut picks: Vec<(f64, usize)> = Vec::new();
        for (li, level) in f.levels.iter().enumerate() {
            let at_base = |p: &Point| {
                p.values
                    .iter()
                    .enumerate()
                    .all(|(j, (k, v))| j == fi || base_of(k).as_ref().is_none_or(|b| b == v))
            };
            let found = study
                .points
                .iter()
                .position(|p| p.values[fi].1 == *level && at_base(p))
                .or_else(|| study.points.iter().position(|p| p.values[fi].1 == *level));
            if let Some(pi) = found {
                picks.push((x_of(li), pi));
            }
        }
        let levels_note = if numeric.is_none() {
            format!(
                " (levels: {})",
                f.levels
                    .iter()
                    .map(csv_value)
                    .collect::<Vec<_>>()
                    .join(", ")
            )
        } else {
            String::new()
        };
        let mut fig = Figure::new(format!(
            "dualctl study: median cost and quartiles against {}{levels_note}",
            f.key.label()
        ))
        .with_columns(2)
        .with_panel_size(620, 460);
        for (tag, kinds) in crate::output::figures::SCHEMES {
            let scheme = if tag == "i" { "UT-based" } else { "EKF-based" };
            let mut panel = LinePanel::new(
                format!("({tag}) {scheme} scheme"),
                f.key.label(),
                "C(k_end) [m² + rad²], log scale",
            )
            .log_y(true);
            for (ci, kind) in kinds.iter().enumerate() {
                let pick = |q: f64| -> Vec<(f64, f64)> {
                    picks
                        .iter()
                        .filter_map(|(x, pi)| {
                            let costs: Vec<f64> = results[*pi]
                                .1
                                .iter()
                                .filter(|r| r.controller == *kind)
                                .map(|r| r.cost)
                                .collect();
                            crate::analysis::quantile_with_divergence(&costs, q)
                                .ok()
                                .filter(|v| v.is_finite() && *v > 0.0)
                                .map(|v| (*x, v))
                        })
                        .collect()
                };
                let colour = crate::output::figures::MODE_COLOURS[ci];
                panel = panel
                    .with_series(
                        Series::line_and_points(kind.label(), pick(0.5)).with_color(colour),
                    )
                    .with_series(
                        Series::dashed(
                            format!("{} lower, upper quartile", kind.label()),
                            pick(0.25),
                        )
                        .with_color(colour),
                    )
                    .with_series(Series::dashed("", pick(0.75)).with_color(colour));
            }
            fig = fig.with_panel(panel);
        }
        crate::output::save_figure(&fig, &dir.join(figure_name(f)))?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// scipy.stats.binomtest(k, n, 0.5).pvalue (scipy 1.17.1).
    #[test]
    fn sign_test_matches_scipy() {
        for (k, n, p) in [
            (135, 200, 8.327913048391357e-07),
            (120, 200, 0.005685155996750306),
            (7, 10, 0.34375),
            (0, 5, 0.0625),
            (10, 20, 1.0),
            (1, 1, 1.0),
            (3, 12, 0.14599609375),
        ] {
            let ours = sign_test(k, n);
            assert!((ours - p).abs() <= 1e-9 * p, "{k}/{n}: {ours} vs {p}");
        }
        assert_eq!(sign_test(0, 0), 1.0);
    }

    #[test]
    fn layouts() {
        let text = "trials = 3\n[[factor]]\nkey = \"trajectory.v0\"\nlevels = [0.0, 0.5]\n[[factor]]\nkey = \"controller.alpha\"\nlevels = [1.0, 0.1, 0.001]\n";
        let s = Study::from_text(Path::new("s.toml"), text).unwrap();
        assert_eq!(s.points.len(), 6);
        assert_eq!(s.points[1].scenario.controller.alpha, 0.1);
        assert_eq!(s.points[3].scenario.trajectory.v0, 0.5);
        let one = text.replace("trials = 3", "trials = 3\ndesign = \"one-at-a-time\"");
        let s = Study::from_text(Path::new("s.toml"), &one).unwrap();
        // base (v0 = 0, alpha = 1), v0 = 0.5, alpha = 0.1, alpha = 0.001.
        assert_eq!(s.points.len(), 4);
        assert!(s.points.iter().all(|p| p.scenario.montecarlo.trials == 3));
        // A bad level is named with the factor's line.
        let bad = text.replace("[0.0, 0.5]", "[0.0, -1.0]");
        let e = Study::from_text(Path::new("s.toml"), &bad)
            .unwrap_err()
            .to_string();
        assert!(e.starts_with("s.toml:3:1: factor trajectory.v0"), "{e}");
        let bad = text.replace("controller.alpha", "controller.alfa");
        let e = Study::from_text(Path::new("s.toml"), &bad)
            .unwrap_err()
            .to_string();
        assert!(
            e.starts_with("s.toml:6:1:") && e.contains("controller.alfa"),
            "{e}"
        );
        let e = Study::from_text(Path::new("s.toml"), "trials = 1\n")
            .unwrap_err()
            .to_string();
        assert!(e.contains("trials = 1"), "{e}");
    }

    /// Issue 25, item 12: a factor with no key, an empty key, an unknown
    /// key, a section for a key or no levels is refused, naming the factor
    /// (by number when it has no name) and its line; nothing runs.
    #[test]
    fn factor_keys_and_levels_are_checked() {
        for (factor, needle) in [
            ("key = []\nlevels = [[]]", "[[factor]] number 1: key = []"),
            (
                "key = []\nlevels = [[], []]",
                "[[factor]] number 1: key = []",
            ),
            (
                "key = \"\"\nlevels = [1]",
                "[[factor]] number 1: key = \"\"",
            ),
            (
                "key = [\"robot.r\", \"\"]\nlevels = [[0.1, 1]]",
                "[[factor]] number 1: key = \"\"",
            ),
            (
                "key = \"robot.nope\"\nlevels = [1]",
                "factor robot.nope: key = \"robot.nope\": must be a known scenario key",
            ),
            (
                "key = \"robot\"\nlevels = [1]",
                "factor robot: key = \"robot\": must be a known scenario key",
            ),
            (
                "key = \"robot.r\"\nlevels = []",
                "factor robot.r: levels = []: must be at least one level",
            ),
        ] {
            let text = format!("trials = 3\n[[factor]]\n{factor}\n");
            let e = Study::from_text(Path::new("k.toml"), &text).unwrap_err();
            let shown = e.to_string();
            assert!(shown.starts_with("k.toml:3:1: "), "{factor}: {shown}");
            assert!(
                shown.contains(needle),
                "{factor}: '{needle}' not in {shown}"
            );
        }
        // The predefined studies' path names the factor too.
        let file = StudyFile {
            base: None,
            trials: 3,
            seed: 0,
            design: Design::Full,
            factors: vec![Factor {
                key: Keys::Many(Vec::new()),
                levels: vec![toml::Value::Array(Vec::new())],
            }],
        };
        let e = Study::from_scenario(Scenario::default(), file).unwrap_err();
        assert!(e.to_string().contains("key = []"), "{e}");
    }

    /// Issue 25, item 15: a study file's serde messages name the key, the
    /// value, what is allowed and the file's line (the study's own keys and
    /// a factor's scenario keys alike), as a scenario file's do.
    #[test]
    fn study_file_messages_name_key_value_and_allowed() {
        let factor = "[[factor]]\nkey = \"robot.r\"\nlevels = [0.1]\n";
        for (text, shown) in [
            (format!("trials = 3\nseed = 9223372036854775808\n{factor}"), "s.toml:2:1: seed = 9223372036854775808: must be an integer in [0, 9223372036854775807]"),
            (format!("trials = 3\nseed = -2\n{factor}"), "s.toml:2:8: seed = -2: must be an integer in [0, 9223372036854775807]"),
            (format!("trials = \"x\"\n{factor}"), "s.toml:1:10: trials = \"x\": must be an integer in [2, 1000000]"),
            (format!("design = 3\n{factor}"), "s.toml:1:10: design = 3: must be one of"),
            ("trials = 3\n[[factor]]\nkey = \"controller.safety\"\nlevels = [\"robustish\"]\n".into(), "s.toml:3:1: factor controller.safety: controller.safety = \"robustish\": must be one of \"paper\", \"robust\""),
            ("trials = 3\n[[factor]]\nkey = \"robot.r\"\nlevels = [\"x\"]\n".into(), "s.toml:3:1: factor robot.r: robot.r = \"x\": must be a number"),
            ("trials = 3\n[[factor]]\nkey = 5\nlevels = [1]\n".into(), "s.toml:3:7: factor.key = 5: must be a scenario key"),
        ] {
            let e = Study::from_text(Path::new("s.toml"), &text).unwrap_err();
            let m = e.to_string();
            assert!(m.starts_with(shown), "{text}\n'{shown}' vs\n{m}");
            assert!(!m.contains(" ?") && !m.contains("invalid type"), "{m}");
        }
    }

    #[test]
    fn factors_with_several_keys() {
        let text = "trials = 3\ndesign = \"one-at-a-time\"\n[[factor]]\nkey = [\"controller.alpha\", \"controller.kappa\"]\nlevels = [[1.0, 0.0], [0.001, -24.0]]\n[[factor]]\nkey = [\"controller.k1\", \"controller.k2\", \"controller.k3\"]\nlevels = [[1.5, 8.0, 4.0], [3.0, 16.0, 8.0]]\n";
        let s = Study::from_text(Path::new("m.toml"), text).unwrap();
        // base (alpha 1, kappa 0, gains 3/16/8), alpha 1e-3 with kappa −24,
        // the halved gains.
        assert_eq!(s.points.len(), 3);
        assert_eq!(s.points[0].values[0].0, "controller.alpha+controller.kappa");
        let c = &s.points[1].scenario.controller;
        assert_eq!((c.alpha, c.kappa), (0.001, -24.0));
        let c = &s.points[2].scenario.controller;
        assert_eq!((c.k1, c.k2, c.k3), (1.5, 8.0, 4.0));
        let bad = text.replace("[0.001, -24.0]", "[0.001]");
        let e = Study::from_text(Path::new("m.toml"), &bad)
            .unwrap_err()
            .to_string();
        assert!(e.contains("must be an array of 2 values"), "{e}");
        let bad = text.replace("-24.0]", "-27.0]");
        let e = Study::from_text(Path::new("m.toml"), &bad)
            .unwrap_err()
            .to_string();
        assert!(e.contains("controller.kappa"), "{e}");
        assert_eq!(csv_field("[1.5, 8.0]"), "\"[1.5, 8.0]\"");
    }

    #[test]
    fn paired_counts_ties_and_divergence() {
        let p = dualctl_sim::TrialParams {
            load_mass: 0.0,
            load_offset: 0.0,
            friction_r: 0.1,
            friction_l: 0.1,
        };
        let row = |trial, controller, cost: f64| CostRow {
            trial,
            controller,
            cost,
            params: p,
            max_torque: 0.0,
            diverged: cost.is_infinite(),
            diverged_at: cost.is_infinite().then_some(0.05),
            partial_cost: if cost.is_infinite() { 0.0 } else { cost },
        };
        use ControllerKind::{EkfDua, UtDua};
        let rows = vec![
            row(0, UtDua, 1.0),
            row(0, EkfDua, 2.0),
            row(1, UtDua, 3.0),
            row(1, EkfDua, 1.0),
            row(2, UtDua, f64::INFINITY),
            row(2, EkfDua, f64::INFINITY),
            row(3, UtDua, 1.0),
            row(3, EkfDua, f64::INFINITY),
        ];
        let pr = paired(&rows, UtDua, EkfDua);
        // Trial 2 is a tie (both diverged); UT wins 0 and 3.
        assert_eq!((pr.wins, pr.n), (2, 3));
        // Ratios over trials 0 and 1 only: 0.5 and 3 → median 1.75.
        assert_eq!(pr.median_ratio, 1.75);
        assert_eq!(pr.p, 1.0);
    }
}
