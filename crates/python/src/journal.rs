//! `MonteCarloJournal`: the journal of a Monte Carlo study whose trials a
//! front-end's own workers run (dualctl.distributed), the one `dualctl
//! montecarlo --out` writes.

use crate::built::{hash_text, resume_or_force};
use crate::errors::{from_study, guard, internal_error};
use crate::montecarlo::{mc_plan, mc_result, MonteCarloResult};
use crate::scenario::Scenario;
use dualctl_sim::montecarlo::CostRow;
use dualctl_study::montecarlo::MonteCarloRun;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use std::path::PathBuf;
use std::sync::{Mutex, PoisonError};

/// The journal of a Monte Carlo study in folder out, the one dualctl
/// montecarlo --out OUT writes (costs.partial.csv, then every output): for
/// a front-end whose own workers run the trials (dualctl.distributed).
/// resume=True continues the folder's run (only missing() trials are left),
/// force=True discards it. append() records finished trials (one synced
/// write each); finish() writes costs.csv, summary.csv, stats.json, the
/// figures and report.md, byte-identical to the CLI's, and returns the
/// MonteCarloResult. The folder is locked until finish() or close().
#[pyclass(module = "dualctl._dualctl", frozen)]
pub struct MonteCarloJournal {
    run: Mutex<Option<MonteCarloRun>>,
    dir: PathBuf,
    trials: u64,
    hash: u64,
}

impl MonteCarloJournal {
    /// The journal of `run`, opened in folder `dir`.
    pub(crate) fn of_run(run: MonteCarloRun, dir: PathBuf) -> Self {
        Self {
            trials: run.total(),
            hash: run.settings_hash(),
            run: Mutex::new(Some(run)),
            dir,
        }
    }

    /// The run, taken out: the journal is closed after.
    fn take(&self) -> Option<MonteCarloRun> {
        self.run
            .lock()
            .unwrap_or_else(PoisonError::into_inner)
            .take()
    }

    fn with_run<T>(&self, f: impl FnOnce(&MonteCarloRun) -> PyResult<T>) -> PyResult<T> {
        let guard = self.run.lock().unwrap_or_else(PoisonError::into_inner);
        match guard.as_ref() {
            Some(r) => f(r),
            None => Err(PyValueError::new_err(
                "the journal is closed (finish() or close() was called)",
            )),
        }
    }
}

#[pymethods]
impl MonteCarloJournal {
    #[new]
    #[pyo3(signature = (out, scenario = None, trials = None, seed = None, resume = false, force = false))]
    fn new(
        out: PathBuf,
        scenario: Option<&Scenario>,
        trials: Option<u64>,
        seed: Option<u64>,
        resume: bool,
        force: bool,
    ) -> PyResult<Self> {
        use dualctl_study::journal::Existing;
        use dualctl_study::output::{prepare_out, OutMode};
        resume_or_force(resume, force, "run")?;
        let plan = mc_plan(scenario, trials, seed)?;
        let (mode, existing) = if resume {
            (OutMode::Resume, Existing::Resume)
        } else if force {
            (OutMode::Force, Existing::Overwrite)
        } else {
            (OutMode::Fresh, Existing::Refuse)
        };
        guard(|| {
            let dir = prepare_out(Some(&out), "montecarlo", mode).map_err(from_study)?;
            let run = MonteCarloRun::open(&plan, &dir, existing, None).map_err(|e| {
                dualctl_study::output::release(&dir);
                from_study(e)
            })?;
            Ok(Self::of_run(run, dir))
        })
    }

    /// The trials still to run, ascending.
    fn missing(&self) -> PyResult<Vec<u64>> {
        self.with_run(|r| Ok(r.missing()))
    }

    /// The journal lines dropped on opening (their trials are missing), as
    /// the CLI's warnings.
    fn warnings(&self) -> PyResult<Vec<String>> {
        self.with_run(|r| Ok(r.warnings().iter().map(ToString::to_string).collect()))
    }

    /// The study's trials.
    #[getter]
    fn trials(&self) -> u64 {
        self.trials
    }

    /// The study's settings hash (16 hex digits), as _run_trials returns it.
    #[getter]
    fn settings_hash(&self) -> String {
        hash_text(self.hash)
    }

    /// The folder.
    #[getter]
    fn out(&self) -> String {
        self.dir.display().to_string()
    }

    /// Records the trials of costs.csv rows `rows` (text, no header, whole
    /// trials of eight rows) computed by _run_trials with settings hash
    /// `settings_hash`, in one synced write; a trial already recorded is
    /// ignored. Returns the number of trials in `rows`.
    fn append(&self, py: Python<'_>, settings_hash: &str, rows: &str) -> PyResult<usize> {
        if settings_hash != hash_text(self.hash) {
            return Err(PyValueError::new_err(format!(
                "rows of another study (settings hash {settings_hash}, this journal {}): a worker runs another scenario or dualctl version",
                hash_text(self.hash)
            )));
        }
        let mut parsed: Vec<CostRow> = Vec::new();
        for (i, line) in rows.lines().enumerate() {
            let r = CostRow::from_csv(line).ok_or_else(|| {
                PyValueError::new_err(format!("rows: line {} is not a costs.csv row", i + 1))
            })?;
            parsed.push(r);
        }
        self.with_run(|run| {
            py.detach(|| {
                let trials: Vec<&[CostRow]> = parsed.chunk_by(|a, b| a.trial == b.trial).collect();
                run.append_many(&trials).map(|()| trials.len())
            })
            .map_err(from_study)
        })
    }

    /// Writes every output once all trials are recorded and returns the
    /// MonteCarloResult (as montecarlo); `threads`: the workers that ran
    /// the trials, for timing.json. Closes the journal.
    #[pyo3(signature = (threads = 1))]
    fn finish(&self, py: Python<'_>, threads: usize) -> PyResult<MonteCarloResult> {
        let run = self
            .take()
            .ok_or_else(|| PyValueError::new_err("the journal is closed"))?;
        let meta = run.meta().clone();
        let finished = py.detach(|| guard(|| run.finish(threads).map_err(from_study)));
        dualctl_study::output::release(&self.dir);
        match finished? {
            dualctl_study::montecarlo::Finished::Study(out) => mc_result(
                py,
                self.trials,
                &out.rows,
                &out.analysis,
                (&out.faults, meta),
                out.wall_seconds,
            ),
            dualctl_study::montecarlo::Finished::Shard(_) => Err(internal_error(
                "a journal opened as a study finished as a shard",
            )),
        }
    }

    /// Releases the folder without finishing (the journal keeps the
    /// recorded trials for a resume).
    fn close(&self) {
        drop(self.take());
        dualctl_study::output::release(&self.dir);
    }

    fn __repr__(&self) -> String {
        format!(
            "MonteCarloJournal(out={:?}, trials={})",
            self.dir.display().to_string(),
            self.trials
        )
    }
}
