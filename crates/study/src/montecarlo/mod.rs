//! The Monte Carlo comparison of Section IV-A2 end to end (`dualctl
//! montecarlo`): the journaled trials, then Table II with its statistics,
//! Figs. 6-7 and `report.md`.
//!
//! The Monte Carlo room: this file runs a study or one of its shards;
//! [`shard`] splits a study into shards (`t mod N = I`) and [`merge`] joins
//! them back into the outputs of the whole study, byte-identical.

pub mod merge;
pub mod shard;

use crate::analysis::{analyse, write_outputs, Analysis};
use crate::config::{Plan, Scenario};
use crate::error::{Result, StudyError};
use crate::journal::{settings_hash, Existing, Journal, JournalWarning, Opened};
use crate::montecarlo::shard::{Shard, ShardRecord};
use crate::output::{check_claimable, set_identity, write_json};
use dualctl_core::ReferenceTrajectory;
use dualctl_sim::montecarlo::{CostRow, MonteCarlo};
use dualctl_sim::CustomControllers;
use dualctl_sim::{NoiseMode, TrajectoryKind};
use serde::Serialize;
use std::path::Path;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::time::Instant;

/// The outcome of a Monte Carlo study.
#[derive(Debug, Clone)]
pub struct MonteCarloOutcome {
    /// Every row, sorted by trial and controller.
    pub rows: Vec<CostRow>,
    /// The analysis.
    pub analysis: Analysis,
    /// Wall-clock time of the trials and the analysis (s).
    pub wall_seconds: f64,
    /// Worker threads used.
    pub threads: usize,
    /// Journal lines dropped on resume (their trials were run again), for
    /// the front-end to show.
    pub warnings: Vec<JournalWarning>,
    /// The faults injected in every trial (the scenario's `faults`, as
    /// written; `stats.json` names them).
    pub faults: Vec<String>,
}

/// The files a Monte Carlo study writes into its folder (the figures as
/// `<stem>.svg` and `<stem>.png`).
pub const OUTPUT_FILES: [&str; 13] = [
    "montecarlo.json",
    "costs.partial.csv",
    "costs.csv",
    "summary.csv",
    "stats.json",
    "report.md",
    "timing.json",
    "boxplot.svg",
    "boxplot.png",
    "means.svg",
    "means.png",
    "normality.svg",
    "normality.png",
];

/// Checks `study`'s fault schedule against the robot of each of `trials`
/// ([`MonteCarlo::check_faults`]) before anything runs or is written; key
/// `faults`, the value naming the fault and the trial.
pub fn check_faults(study: &MonteCarlo, trials: impl IntoIterator<Item = u64>) -> Result<()> {
    study.check_faults(trials).map_err(|e| {
        crate::StudyError::Config(crate::config::ConfigError {
            key: "faults".into(),
            value: e.value,
            allowed: e.allowed,
        })
    })
}

/// The study of `plan`: its trials, seed, trajectory, settings and faults
/// (the scenario's `faults`, the same schedule in every trial and for
/// every controller).
#[must_use]
pub fn study(plan: &Plan) -> MonteCarlo {
    MonteCarlo {
        trials: plan.scenario.montecarlo.trials,
        seed: plan.sim().seed,
        trajectory: plan.trajectory.clone(),
        settings: plan.settings,
        sim: plan.sim(),
        ranges: plan.ranges(),
        faults: plan.faults.clone(),
        baselines: plan.scenario.montecarlo.baselines.clone(),
        custom: dualctl_sim::CustomControllers::new(),
    }
}

/// A resume refused for a differing setting, with what each value means
/// ([`shown_setting`](crate::config::shown_setting): a duration of 0 is the
/// trajectory's own, named with it); the folder's scenario is read from its
/// `montecarlo.json`.
fn explain_difference(e: StudyError, dir: &Path, plan: &Plan) -> StudyError {
    let StudyError::Refused {
        dir: at,
        kind:
            crate::error::Refusal::SettingDiffers {
                key,
                journal,
                this_run,
            },
    } = e
    else {
        return e;
    };
    let old: Option<Scenario> = std::fs::read_to_string(dir.join("montecarlo.json"))
        .ok()
        .and_then(|t| serde_json::from_str::<serde_json::Value>(&t).ok())
        .and_then(|v| serde_json::from_value(v.get("scenario")?.clone()).ok());
    StudyError::Refused {
        dir: at,
        kind: crate::error::Refusal::SettingDiffers {
            journal: crate::config::shown_setting(&key, &journal, old.as_ref()),
            this_run: crate::config::shown_setting(&key, &this_run, Some(&plan.scenario)),
            key,
        },
    }
}

/// The settings identity of a study: `montecarlo.json`, checked on resume.
#[derive(Debug, Clone, Serialize)]
pub struct MonteCarloJson<'a> {
    /// Always `"montecarlo"`.
    pub command: &'static str,
    /// Trials.
    pub trials: u64,
    /// Seed of the study.
    pub seed: u64,
    /// The reference trajectory's kind.
    pub trajectory: TrajectoryKind,
    /// Its duration (s).
    pub duration: f64,
    /// Control period (s).
    pub period: f64,
    /// Measurement noise standard deviation.
    pub noise_std: f64,
    /// How the noise enters.
    pub noise_mode: NoiseMode,
    /// Hidden neurons `L`.
    pub neurons: usize,
    /// The whole scenario.
    pub scenario: &'a Scenario,
}

impl<'a> MonteCarloJson<'a> {
    /// The identity of the study of `plan`.
    #[must_use]
    pub fn new(plan: &'a Plan) -> Self {
        Self {
            command: "montecarlo",
            trials: plan.scenario.montecarlo.trials,
            seed: plan.sim().seed,
            trajectory: plan.scenario.trajectory.kind,
            duration: plan.trajectory.duration(),
            period: plan.sim().period,
            noise_std: plan.sim().noise_std,
            noise_mode: plan.sim().noise_mode,
            neurons: plan.settings.neurons,
            scenario: &plan.scenario,
        }
    }
}

/// The settings identity of a study ([`MonteCarloJson`] as a JSON value,
/// keys sorted at every level, so `montecarlo.json`'s text, which a resume
/// compares, does not depend on field order).
pub fn fingerprint(plan: &Plan) -> Result<serde_json::Value> {
    serde_json::to_value(MonteCarloJson::new(plan)).map_err(|e| crate::StudyError::Io {
        path: "montecarlo.json".into(),
        source: e.into(),
    })
}

/// [`fingerprint`] of the study of `plan` with the controllers `custom`
/// registered: with none, `fingerprint(plan)` itself; otherwise that with
/// `custom_controllers`, their names sorted (a resume with other
/// registered controllers is refused naming it).
pub fn fingerprint_with(plan: &Plan, custom: &CustomControllers) -> Result<serde_json::Value> {
    let mut v = fingerprint(plan)?;
    if !custom.is_empty() {
        if let Some(m) = v.as_object_mut() {
            m.insert(CUSTOM_KEY.into(), serde_json::Value::from(custom.names()));
        }
    }
    Ok(v)
}

/// The key of `montecarlo.json` naming the registered controllers.
pub const CUSTOM_KEY: &str = "custom_controllers";

#[derive(Serialize)]
struct Timing {
    wall_seconds: f64,
    threads: usize,
}

/// The files a shard of a Monte Carlo study writes into its folder
/// (`dualctl montecarlo --shard I/N`): the journal, its trials' `costs.csv`
/// and the shard record [`crate::montecarlo::shard::SHARD_FILE`].
pub const SHARD_FILES: [&str; 5] = [
    "montecarlo.json",
    "costs.partial.csv",
    "costs.csv",
    crate::montecarlo::shard::SHARD_FILE,
    "timing.json",
];

/// The outcome of one shard of a Monte Carlo study.
#[derive(Debug, Clone)]
pub struct ShardOutcome {
    /// The shard's rows, sorted by trial and controller.
    pub rows: Vec<CostRow>,
    /// The shard's record (also `shard.json`).
    pub record: ShardRecord,
    /// Wall-clock time of the trials (s).
    pub wall_seconds: f64,
    /// Journal lines dropped on resume.
    pub warnings: Vec<JournalWarning>,
}

/// What [`MonteCarloRun::finish`] wrote.
#[derive(Debug, Clone)]
pub enum Finished {
    /// The whole study: every output.
    Study(MonteCarloOutcome),
    /// One shard: its `costs.csv` and `shard.json`.
    Shard(ShardOutcome),
}

impl Finished {
    /// The outcome of the whole study or of one shard, whichever the run
    /// was opened as.
    fn split(self) -> (Option<MonteCarloOutcome>, Option<ShardOutcome>) {
        match self {
            Self::Study(out) => (Some(out), None),
            Self::Shard(out) => (None, Some(out)),
        }
    }
}

/// A Monte Carlo study (or one shard of it) open in its folder: the
/// journal's trials done so far, the missing ones run by
/// [`run_missing`](Self::run_missing) on this machine's threads or by a
/// front-end's own workers (Ray tasks) through [`append`](Self::append),
/// then [`finish`](Self::finish)ed into the outputs. This is the one path
/// of `dualctl montecarlo`, its `--shard` and the Python front-ends, so
/// their files are byte-identical.
#[derive(Debug)]
pub struct MonteCarloRun {
    study: MonteCarlo,
    meta: serde_json::Value,
    hash: u64,
    dir: std::path::PathBuf,
    shard: Option<Shard>,
    trials: u64,
    opened: Opened,
    started: Instant,
    faults: Vec<String>,
}

impl MonteCarloRun {
    /// Opens the study of `plan` (all its trials, or `shard`'s) in the
    /// prepared folder `dir`: refuses before any trial runs if an output
    /// would overwrite a file dualctl did not write, a resume with other
    /// settings, a foreign journal (see [`crate::journal`]).
    pub fn open(plan: &Plan, dir: &Path, existing: Existing, shard: Option<Shard>) -> Result<Self> {
        Self::open_with(plan, dir, existing, shard, &CustomControllers::new())
    }

    /// [`open`](Self::open) with the controllers `custom` registered: each
    /// trial runs them after the eight (on the same robot, noise, reference
    /// and `ẑ₀`), and `montecarlo.json` names them ([`fingerprint_with`]).
    pub fn open_with(
        plan: &Plan,
        dir: &Path,
        existing: Existing,
        shard: Option<Shard>,
        custom: &CustomControllers,
    ) -> Result<Self> {
        let mut study = study(plan);
        study.custom = custom.clone();
        let trials: Vec<u64> = match shard {
            Some(s) => s.trials(study.trials),
            None => (0..study.trials).collect(),
        };
        check_faults(&study, trials.iter().copied())?;
        let meta = fingerprint_with(plan, custom)?;
        let meta_text = serde_json::to_string_pretty(&meta).unwrap_or_default();
        let hash = settings_hash(&meta_text);
        match shard {
            Some(_) => check_claimable(dir, &SHARD_FILES)?,
            None => check_claimable(dir, &OUTPUT_FILES)?,
        }
        set_identity(dir, "montecarlo", Some(hash))?;
        let opened = Journal::open_with_roster(
            dir,
            &meta_text,
            study.trials,
            &trials,
            existing,
            &custom.roster(&study.baselines),
        )
        .map_err(|e| explain_difference(e, dir, plan))?;
        Ok(Self {
            study,
            meta,
            hash,
            dir: dir.to_path_buf(),
            shard,
            trials: trials.len() as u64,
            opened,
            started: Instant::now(),
            faults: plan.scenario.faults.clone(),
        })
    }

    /// The study (its trials run with [`MonteCarlo::run_trial`]).
    #[must_use]
    pub fn study(&self) -> &MonteCarlo {
        &self.study
    }

    /// The study's settings identity ([`fingerprint`], `montecarlo.json`),
    /// which its figures and report name.
    #[must_use]
    pub fn meta(&self) -> &serde_json::Value {
        &self.meta
    }

    /// The settings hash of the study ([`settings_hash`] of
    /// `montecarlo.json`).
    #[must_use]
    pub fn settings_hash(&self) -> u64 {
        self.hash
    }

    /// The number of trials of this run (the study's, or the shard's).
    #[must_use]
    pub fn total(&self) -> u64 {
        self.trials
    }

    /// The trials still to run, ascending (none for a finished folder).
    #[must_use]
    pub fn missing(&self) -> Vec<u64> {
        match &self.opened {
            Opened::Finished(_) => Vec::new(),
            Opened::Journal(j) => j.missing(),
        }
    }

    /// The journal lines dropped on opening (their trials are missing).
    #[must_use]
    pub fn warnings(&self) -> &[JournalWarning] {
        match &self.opened {
            Opened::Finished(_) => &[],
            Opened::Journal(j) => j.warnings(),
        }
    }

    /// Records one finished trial's eight rows in the journal (one synced
    /// write; a trial already done is ignored). See [`Journal::append`].
    pub fn append(&self, rows: &[CostRow]) -> Result<()> {
        match &self.opened {
            Opened::Finished(_) => Err(crate::StudyError::Rows(
                "the folder's run is finished; there is nothing to append".into(),
            )),
            Opened::Journal(j) => j.append(rows),
        }
    }

    /// Records finished trials (each its eight rows) in one synced write.
    /// See [`Journal::append_many`].
    pub fn append_many(&self, trials: &[&[CostRow]]) -> Result<()> {
        match &self.opened {
            Opened::Finished(_) => Err(crate::StudyError::Rows(
                "the folder's run is finished; there is nothing to append".into(),
            )),
            Opened::Journal(j) => j.append_many(trials),
        }
    }

    /// Runs the missing trials on `threads` workers (all cores when
    /// `None`), each appended as it finishes; `progress(done, total)` after
    /// each trial.
    pub fn run_missing(
        &self,
        threads: Option<usize>,
        progress: &(dyn Fn(u64, u64) + Sync),
    ) -> Result<()> {
        let append = |rows: &[CostRow]| self.append(rows);
        let missing = self.missing();
        crate::journal::run_missing(
            &self.study,
            &missing,
            self.trials,
            threads,
            &append,
            progress,
        )
    }

    /// Runs the missing trials ([`run_missing`](Self::run_missing)), then
    /// [`finish`](Self::finish)es on the same workers.
    fn run_to_end(
        self,
        threads: Option<usize>,
        progress: &(dyn Fn(u64, u64) + Sync),
    ) -> Result<Finished> {
        self.run_missing(threads, progress)?;
        self.finish(threads_used(threads))
    }

    /// Once every trial is done: writes `costs.csv` and removes the
    /// journal, then, for the whole study, the analysis and every output
    /// (`summary.csv`, `stats.json`, the figures, `report.md`), for a shard
    /// its record `shard.json`; and `timing.json` (`threads`: the workers
    /// that ran the trials, for the record). Refuses while a trial is
    /// missing.
    pub fn finish(self, threads: usize) -> Result<Finished> {
        let run = match self.opened {
            Opened::Finished(run) => run,
            Opened::Journal(j) => j.finish()?,
        };
        // `timing.json`, written last.
        let timing = |wall_seconds: f64| {
            let timing = Timing {
                wall_seconds,
                threads,
            };
            write_json(&self.dir.join("timing.json"), &timing)
        };
        let wall_seconds = self.started.elapsed().as_secs_f64();
        if let Some(shard) = self.shard {
            let record = ShardRecord::new(self.hash, shard, self.study.trials, &run.rows);
            write_json(
                &self.dir.join(crate::montecarlo::shard::SHARD_FILE),
                &record,
            )?;
            timing(wall_seconds)?;
            return Ok(Finished::Shard(ShardOutcome {
                rows: run.rows,
                record,
                wall_seconds,
                warnings: run.warnings,
            }));
        }
        let analysis = analyse(&run.rows)?;
        write_outputs(&self.dir, &analysis, &self.meta)?;
        let wall_seconds = self.started.elapsed().as_secs_f64();
        timing(wall_seconds)?;
        Ok(Finished::Study(MonteCarloOutcome {
            rows: run.rows,
            analysis,
            wall_seconds,
            threads,
            warnings: run.warnings,
            faults: self.faults,
        }))
    }
}

/// The workers of `threads` (all cores when `None`).
fn threads_used(threads: Option<usize>) -> usize {
    threads.unwrap_or_else(|| {
        std::thread::available_parallelism()
            .map(|n| n.get())
            .unwrap_or(1)
    })
}

/// Runs (or resumes) the Monte Carlo study of `plan` into `dir` and writes
/// every output; `progress(done, total)` after each trial.
pub fn run(
    plan: &Plan,
    dir: &Path,
    existing: Existing,
    threads: Option<usize>,
    progress: &(dyn Fn(u64, u64) + Sync),
) -> Result<MonteCarloOutcome> {
    run_with(
        plan,
        &CustomControllers::new(),
        dir,
        existing,
        threads,
        progress,
    )
}

/// [`run`] with the controllers `custom` registered (see
/// [`MonteCarloRun::open_with`]): their rows join `costs.csv`, Table II,
/// the figures and `report.md`.
pub fn run_with(
    plan: &Plan,
    custom: &CustomControllers,
    dir: &Path,
    existing: Existing,
    threads: Option<usize>,
    progress: &(dyn Fn(u64, u64) + Sync),
) -> Result<MonteCarloOutcome> {
    MonteCarloRun::open_with(plan, dir, existing, None, custom)?
        .run_to_end(threads, progress)?
        .split()
        .0
        .ok_or_else(|| StudyError::Rows("a run opened without a shard finished as one".into()))
}

/// Runs (or resumes) shard `shard` of the Monte Carlo study of `plan` into
/// `dir`: its trials' `costs.csv` and `shard.json`, for
/// [`crate::montecarlo::merge::check`] and [`crate::montecarlo::merge::Merged::write`]. `progress(done, total)` counts the shard's
/// trials.
pub fn run_shard(
    plan: &Plan,
    dir: &Path,
    shard: Shard,
    existing: Existing,
    threads: Option<usize>,
    progress: &(dyn Fn(u64, u64) + Sync),
) -> Result<ShardOutcome> {
    let run = MonteCarloRun::open(plan, dir, existing, Some(shard))?;
    let (_, shard) = run.run_to_end(threads, progress)?.split();
    shard
        .ok_or_else(|| StudyError::Rows("a run opened as a shard finished as a whole study".into()))
}

/// The trials of `plan`'s study in memory, without files (the journal-free
/// run of a front-end that keeps the rows itself, e.g. Python): the same
/// rows as [`run`] writes to `costs.csv`, sorted by trial and controller.
/// `progress(done, total)` after each trial. Once `cancel` is set no
/// further trial starts and the call returns `Ok(None)` (nothing kept).
pub fn run_rows(
    plan: &Plan,
    threads: Option<usize>,
    cancel: &AtomicBool,
    progress: &(dyn Fn(u64, u64) + Sync),
) -> Result<Option<Vec<CostRow>>> {
    run_rows_with(plan, &CustomControllers::new(), threads, cancel, progress)
}

/// [`run_rows`] with the controllers `custom` registered (their rows
/// after the eight's in each trial, sorted as [`run_with`] writes them).
pub fn run_rows_with(
    plan: &Plan,
    custom: &CustomControllers,
    threads: Option<usize>,
    cancel: &AtomicBool,
    progress: &(dyn Fn(u64, u64) + Sync),
) -> Result<Option<Vec<CostRow>>> {
    use rayon::prelude::*;
    let mut study = study(plan);
    study.custom = custom.clone();
    check_faults(&study, 0..study.trials)?;
    let done = AtomicU64::new(0);
    progress(0, study.trials);
    let pool = crate::journal::thread_pool(threads)?;
    let trials: Vec<Option<Vec<CostRow>>> = pool.install(|| {
        (0..study.trials)
            .into_par_iter()
            .map(|t| {
                if cancel.load(Ordering::Relaxed) {
                    return Ok(None);
                }
                let rows = study.run_trial(t)?;
                let n = done.fetch_add(1, Ordering::SeqCst) + 1;
                progress(n, study.trials);
                Ok(Some(rows))
            })
            .collect::<Result<_>>()
    })?;
    if cancel.load(Ordering::SeqCst) {
        return Ok(None);
    }
    let mut rows: Vec<CostRow> = trials.into_iter().flatten().flatten().collect();
    rows.sort_by_key(|r| (r.trial, r.controller));
    Ok(Some(rows))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn plan(trials: u64) -> Plan {
        Scenario::default()
            .with_values([
                ("montecarlo.trials", toml::Value::Integer(trials as i64)),
                ("trajectory.duration", toml::Value::Float(2.0)),
            ])
            .unwrap()
            .build()
            .unwrap()
    }

    /// The in-memory rows are the journaled run's (`costs.csv`), whatever the threads.
    #[test]
    fn run_rows_equals_the_journaled_run() {
        let p = plan(3);
        let d = tempfile::tempdir().unwrap();
        let out = run(&p, d.path(), Existing::Refuse, Some(2), &|_, _| {}).unwrap();
        let cancel = AtomicBool::new(false);
        for threads in [Some(1), Some(2)] {
            let rows = run_rows(&p, threads, &cancel, &|_, _| {}).unwrap().unwrap();
            assert_eq!(rows, out.rows);
        }
    }

    /// Issue 25, item 6: the in-memory rows (Python's `montecarlo`) and the
    /// journaled run inject the scenario's faults alike; a resume with
    /// other faults is refused naming `faults`.
    #[test]
    fn faults_reach_the_rows_of_every_front_end() {
        let faulty = Scenario::default()
            .with_values([
                ("montecarlo.trials", toml::Value::Integer(2)),
                ("trajectory.duration", toml::Value::Float(2.0)),
                (
                    "faults",
                    toml::Value::Array(vec![toml::Value::String("freeze@1,duration=30".into())]),
                ),
            ])
            .unwrap()
            .build()
            .unwrap();
        assert_eq!(faulty.faults.len(), 1);
        let cancel = AtomicBool::new(false);
        let rows = run_rows(&faulty, Some(1), &cancel, &|_, _| {})
            .unwrap()
            .unwrap();
        let plain = run_rows(&plan(2), Some(1), &cancel, &|_, _| {})
            .unwrap()
            .unwrap();
        assert_ne!(rows, plain);
        let d = tempfile::tempdir().unwrap();
        let out = run(&faulty, d.path(), Existing::Refuse, Some(2), &|_, _| {}).unwrap();
        assert_eq!(out.rows, rows);
        let e = MonteCarloRun::open(&plan(2), d.path(), Existing::Resume, None).unwrap_err();
        assert!(e.to_string().contains("faults"), "{e}");
    }

    /// A set cancel flag runs nothing and keeps nothing.
    #[test]
    fn run_rows_cancelled_returns_none() {
        let cancel = AtomicBool::new(true);
        let calls = AtomicU64::new(0);
        let r = run_rows(&plan(4), Some(1), &cancel, &|n, _| {
            calls.fetch_add(n, Ordering::SeqCst);
        })
        .unwrap();
        assert!(r.is_none());
        assert_eq!(calls.load(Ordering::SeqCst), 0);
    }
}
