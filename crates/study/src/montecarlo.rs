//! The Monte Carlo comparison of Section IV-A2 end to end (`dualctl
//! montecarlo`): the journaled trials, then Table II with its statistics,
//! Figs. 6-7 and `report.md`.

use crate::analysis::{analyse, write_outputs, Analysis};
use crate::config::{Plan, Scenario};
use crate::error::Result;
use crate::journal::{run_study, settings_hash, Existing, JournalWarning};
use crate::write::{check_claimable, set_identity, write_json};
use dualctl_core::ReferenceTrajectory;
use dualctl_sim::montecarlo::{CostRow, MonteCarlo};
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

/// The study of `plan`: its trials, seed, trajectory and settings.
#[must_use]
pub fn study(plan: &Plan) -> MonteCarlo {
    MonteCarlo {
        trials: plan.scenario.montecarlo.trials,
        seed: plan.sim.seed,
        trajectory: plan.trajectory.clone(),
        settings: plan.settings,
        sim: plan.sim,
        ranges: plan.ranges,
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
            seed: plan.sim.seed,
            trajectory: plan.scenario.trajectory.kind,
            duration: plan.trajectory.duration(),
            period: plan.sim.period,
            noise_std: plan.sim.noise_std,
            noise_mode: plan.sim.noise_mode,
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

#[derive(Serialize)]
struct Timing {
    wall_seconds: f64,
    threads: usize,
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
    let study = study(plan);
    let meta = fingerprint(plan)?;
    let meta_text = serde_json::to_string_pretty(&meta).unwrap_or_default();
    // Refuse before any trial runs if an output would overwrite a file
    // dualctl did not write.
    check_claimable(dir, &OUTPUT_FILES)?;
    set_identity(dir, "montecarlo", Some(settings_hash(&meta_text)))?;
    let started = Instant::now();
    let run = run_study(&study, dir, &meta_text, existing, threads, progress)?;
    let rows = run.rows;
    let wall_seconds = started.elapsed().as_secs_f64();
    let analysis = analyse(&rows)?;
    write_outputs(dir, &analysis, &meta)?;
    let threads = threads.unwrap_or_else(|| {
        std::thread::available_parallelism()
            .map(|n| n.get())
            .unwrap_or(1)
    });
    write_json(
        &dir.join("timing.json"),
        &Timing {
            wall_seconds,
            threads,
        },
    )?;
    Ok(MonteCarloOutcome {
        rows,
        analysis,
        wall_seconds,
        threads,
        warnings: run.warnings,
    })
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
    use rayon::prelude::*;
    let study = study(plan);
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
