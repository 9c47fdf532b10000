//! What-if studies: `study` (equal to `dualctl study FILE --out OUT`),
//! its `StudyResult`, and `StudyJournal`, a study whose points' trials a
//! front-end's own workers run (dualctl.distributed.study).

use crate::built::resume_or_force;
use crate::convert::json_to_py;
use crate::detached::run_detached;
use crate::errors::{from_config, from_study, guard};
use crate::journal::MonteCarloJournal;
use crate::montecarlo::costs_dict;
use crate::scenario::Scenario;
use dualctl_study::config::check_threads;
use dualctl_study::design::{Study, StudyOptions, StudyOutcome};
use dualctl_study::output::{prepare_out, OutMode};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use std::path::{Path, PathBuf};

/// A what-if study (dualctl study).
#[pyclass(module = "dualctl._dualctl", frozen, get_all)]
pub struct StudyResult {
    /// Per point: {"values", "stats", "costs"}.
    points: Py<PyList>,
    /// The summary the CLI prints.
    text: String,
    /// The output folder.
    out: String,
}

/// The study file `file`, loaded and checked.
fn load(file: &Path) -> PyResult<Study> {
    guard(|| Study::load(file).map_err(from_study))
}

/// The output folder `out` of a study, prepared as `dualctl study` does:
/// a folder that holds a study is resumed unless `force`.
fn study_dir(out: &Path, resume: bool, force: bool) -> PyResult<PathBuf> {
    let mode = if force {
        OutMode::Force
    } else if resume || out.join("study.json").exists() {
        OutMode::Resume
    } else {
        OutMode::Fresh
    };
    prepare_out(Some(out), "study", mode).map_err(from_study)
}

/// A what-if study file run into folder out, as dualctl study FILE --out
/// OUT (journaled: resume=True continues it). Releases the GIL; Ctrl-C is
/// seen when the study returns (its journal keeps the finished trials).
#[pyfunction]
///
/// controllers: {name: factory} of Python controllers, run at every point
/// (reset gets the point's scenario); a failure raises ControllerError
/// (naming the point and trial) once the study is done.
#[pyo3(signature = (file, out, threads = None, resume = false, force = false, progress = None, controllers = None))]
#[allow(clippy::too_many_arguments)]
pub(crate) fn study(
    py: Python<'_>,
    file: PathBuf,
    out: PathBuf,
    threads: Option<usize>,
    resume: bool,
    force: bool,
    progress: Option<&Bound<'_, PyAny>>,
    controllers: Option<&Bound<'_, PyDict>>,
) -> PyResult<Py<PyAny>> {
    let threads = check_threads(threads).map_err(from_config)?;
    let st = load(&file)?;
    // The names and factories, checked before anything runs or is written.
    let failures = crate::custom::Failures::default();
    crate::custom::register(py, controllers, &st.base, None, &failures)?;
    let controllers: Option<Py<PyDict>> = controllers.map(|d| d.clone().unbind());
    let dir = guard(|| study_dir(&out, resume, force))?;
    let options = StudyOptions {
        threads,
        resume,
        force,
    };
    let per_point = |i: usize, p: &dualctl_study::design::Point| {
        Python::attach(|py| {
            crate::custom::register(
                py,
                controllers.as_ref().map(|d| d.bind(py)),
                &p.scenario,
                Some(i),
                &failures,
            )
        })
        // Checked above: the same names and factories at every point.
        .unwrap_or_default()
    };
    let outcome = run_detached(py, progress, |s| {
        dualctl_study::design::run_with(&st, &per_point, &dir, &options, &|n, _| s.report(n as u64))
    })?
    .map_err(from_study)?;
    let result = study_result(py, &st, &outcome, &dir)?;
    let result = Py::new(py, result)?.into_any();
    if failures.is_empty() {
        return Ok(result);
    }
    Err(failures.error(py, result))
}

/// A what-if study in folder out whose points' trials a front-end runs on
/// its own workers (dualctl.distributed.study): as dualctl study FILE --out
/// OUT, each point a MonteCarloJournal (open_point) in points/NNN, then
/// finish() writes study.csv, pairs.csv, claims.csv, report.md and the
/// figures, byte-identical to the CLI's.
#[pyclass(module = "dualctl._dualctl", frozen)]
pub struct StudyJournal {
    study: Study,
    dir: PathBuf,
    existing: dualctl_study::journal::Existing,
}

impl StudyJournal {
    /// Point `i`, or a ValueError naming the study's points.
    fn point(&self, i: usize) -> PyResult<&dualctl_study::design::Point> {
        self.study.points.get(i).ok_or_else(|| {
            PyValueError::new_err(format!(
                "point {i}: the study has {}",
                self.study.points.len()
            ))
        })
    }
}

#[pymethods]
impl StudyJournal {
    #[new]
    #[pyo3(signature = (file, out, resume = false, force = false))]
    fn new(file: PathBuf, out: PathBuf, resume: bool, force: bool) -> PyResult<Self> {
        resume_or_force(resume, force, "study")?;
        let study = load(&file)?;
        guard(|| {
            let dir = study_dir(&out, resume, force)?;
            let options = StudyOptions {
                threads: None,
                resume,
                force,
            };
            let existing =
                dualctl_study::design::open_study(&study, &dir, &options).map_err(|e| {
                    dualctl_study::output::release(&dir);
                    from_study(e)
                })?;
            Ok(Self {
                study,
                dir,
                existing,
            })
        })
    }

    /// The number of points.
    #[getter]
    fn points(&self) -> usize {
        self.study.points.len()
    }

    /// The scenario of point `i` (its trials and seed the study's).
    fn point_scenario(&self, i: usize) -> PyResult<Scenario> {
        Ok(Scenario {
            inner: self.point(i)?.scenario.clone(),
        })
    }

    /// The Monte Carlo journal of point `i` (points/NNN), resumed when the
    /// study is.
    fn open_point(&self, i: usize) -> PyResult<MonteCarloJournal> {
        let p = self.point(i)?;
        guard(|| {
            let (pdir, mode) = dualctl_study::design::point_dir(&self.dir, i, self.existing)
                .map_err(from_study)?;
            let plan = p.scenario.build().map_err(from_config)?;
            let run = dualctl_study::montecarlo::MonteCarloRun::open(&plan, &pdir, mode, None)
                .map_err(from_study)?;
            Ok(MonteCarloJournal::of_run(run, pdir))
        })
    }

    /// Once every point is finished: the study's outputs; returns a
    /// StudyResult (as study). Releases the folder.
    fn finish(&self, py: Python<'_>) -> PyResult<StudyResult> {
        let outcome = py.detach(|| {
            guard(|| dualctl_study::design::finish(&self.study, &self.dir).map_err(from_study))
        });
        dualctl_study::output::release(&self.dir);
        study_result(py, &self.study, &outcome?, &self.dir)
    }

    /// Releases the folder without finishing (the points' journals stay).
    fn close(&self) {
        dualctl_study::output::release(&self.dir);
    }
}

/// The StudyResult of `outcome`.
fn study_result(
    py: Python<'_>,
    st: &Study,
    outcome: &StudyOutcome,
    dir: &Path,
) -> PyResult<StudyResult> {
    let points = PyList::empty(py);
    for (p, (analysis, rows)) in st.points.iter().zip(&outcome.points) {
        let d = PyDict::new(py);
        let values = PyDict::new(py);
        for (k, v) in &p.values {
            values.set_item(k, json_to_py(py, v)?)?;
        }
        d.set_item("values", values)?;
        d.set_item(
            "stats",
            json_to_py(py, &analysis.to_json_with_faults(&p.scenario.faults))?,
        )?;
        d.set_item("costs", costs_dict(py, rows)?)?;
        points.append(d)?;
    }
    Ok(StudyResult {
        points: points.unbind(),
        text: outcome.text.clone(),
        out: dir.display().to_string(),
    })
}
