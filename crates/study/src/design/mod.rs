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
//!
//! The design room owns the what-if studies: this file runs, resumes,
//! shards and merges them; `file` parses the study file into its
//! points, `paired` holds the paired comparisons and the sign test,
//! `files` writes a finished study's outputs and factor figures,
//! [`space`] sizes a study before it runs, and [`sweep`] the sweeps beyond
//! the paper.

pub mod space;
pub mod sweep;

mod file;
pub use file::*;
mod paired;
pub use paired::*;
mod files;
use files::*;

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

/// The files of a study's own (beside its points' folders), each claimed
/// before the study writes anything.
const STUDY_FILES: [&str; 5] = [
    "study.json",
    "study.csv",
    "pairs.csv",
    "claims.csv",
    "report.md",
];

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
    crate::output::check_claimable(dir, &STUDY_FILES)?;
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
    run_with(
        study,
        &|_, _| dualctl_sim::CustomControllers::new(),
        dir,
        options,
        progress,
    )
}

/// [`run`] with the controllers `custom(i, point)` registered at point `i`
/// (docs/own-controller.md; the same for every point in most uses:
/// `&|_, _| custom.clone()`): every point's Monte Carlo runs them after the
/// eight ([`crate::montecarlo::run_with`]), so each point's files carry
/// them, and `study.csv` has their rows; the pairs, the claims and the
/// per-scheme figures are the built-ins'.
pub fn run_with(
    study: &Study,
    custom: &dyn Fn(usize, &Point) -> dualctl_sim::CustomControllers,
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
        let custom = custom(i, p);
        let out =
            crate::montecarlo::run_with(&plan, &custom, &pdir, mode, options.threads, &|_, _| {})?;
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
        // One row per trial of each controller: the eight and any the
        // point's run registered.
        let per_trial = dualctl_sim::custom::roster_of(rows.iter().map(|r| r.controller)).len();
        if rows.len() as u64 != study.file.trials * per_trial as u64 {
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
    crate::output::check_claimable(out, &STUDY_FILES)?;
    crate::output::set_identity(
        out,
        "study",
        Some(crate::journal::settings_hash(&meta.to_string())),
    )?;
    write_json(&out.join("study.json"), &meta)?;
    let mut results = Vec::with_capacity(merged.len());
    for (i, m) in merged.into_iter().enumerate() {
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

#[cfg(test)]
mod tests;
