//! The fault bench: `faultbench` (equal to `dualctl faultbench`) and its
//! `FaultBenchResult`, with controllers written in Python as columns of
//! the bench (issue 29).

use crate::convert::{data_frame, named, str_array};
use crate::detached::run_detached;
use crate::errors::{from_config, from_study, guard};
use crate::scenario::Scenario;
use dualctl_sim::ControllerKind;
use dualctl_study::config::check_threads;
use dualctl_study::faultbench::{self as bench, FaultBench, CELLS_HEADER, RUNS_HEADER};
use dualctl_study::output::prepare_out_dir;
use numpy::PyArray1;
use pyo3::exceptions::{PyRuntimeError, PyTypeError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyString};
use std::path::PathBuf;

/// The fault bench (dualctl faultbench).
#[pyclass(module = "dualctl._dualctl", frozen, get_all)]
pub struct FaultBenchResult {
    /// The controllers, in column order (kind names, registered names).
    controllers: Vec<&'static str>,
    /// Seeds per cell.
    seeds: u64,
    /// The blind stop every run had (s), or None.
    blind_stop: Option<f64>,
    /// Column (as faultbench.csv) -> numpy array: one row per cell.
    cells: Py<PyDict>,
    /// Column (as faultbench-runs.csv) -> numpy array: one row per run.
    runs: Py<PyDict>,
    /// The table as the CLI prints it (Markdown).
    table: String,
    /// The output folder, or None.
    out: Option<String>,
    /// Wall-clock seconds.
    wall_seconds: f64,
}

#[pymethods]
impl FaultBenchResult {
    /// cells (which="cells") or runs (which="runs") as a pandas.DataFrame:
    /// the rows of faultbench.csv or faultbench-runs.csv.
    #[pyo3(signature = (which = "cells"))]
    fn to_pandas<'py>(&self, py: Python<'py>, which: &str) -> PyResult<Bound<'py, PyAny>> {
        match which {
            "cells" => data_frame(py, &self.cells),
            "runs" => data_frame(py, &self.runs),
            other => Err(pyo3::exceptions::PyValueError::new_err(format!(
                "which = {other:?}: must be \"cells\" or \"runs\""
            ))),
        }
    }

    fn __repr__(&self) -> String {
        format!(
            "FaultBenchResult(controllers={:?}, seeds={})",
            self.controllers, self.seeds
        )
    }
}

/// A column of numbers, NaN where a value is absent (an empty CSV field).
fn floats<'py>(py: Python<'py>, v: Vec<Option<f64>>) -> Bound<'py, PyAny> {
    PyArray1::from_vec(py, v.into_iter().map(|x| x.unwrap_or(f64::NAN)).collect()).into_any()
}

fn ints<'py>(py: Python<'py>, v: impl Iterator<Item = u64>) -> Bound<'py, PyAny> {
    PyArray1::from_vec(py, v.map(|x| x as i64).collect()).into_any()
}

fn bools<'py>(py: Python<'py>, v: impl Iterator<Item = bool>) -> Bound<'py, PyAny> {
    PyArray1::from_vec(py, v.collect()).into_any()
}

/// The columns of faultbench.csv (the header's names, in its order).
fn cells_dict<'py>(py: Python<'py>, b: &FaultBench) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    let c = &b.cells;
    for name in CELLS_HEADER {
        let v = match name {
            "fault" => str_array(py, &c.iter().map(|c| c.place.row).collect::<Vec<_>>())?,
            "level" => str_array(
                py,
                &c.iter().map(|c| c.place.level.name()).collect::<Vec<_>>(),
            )?,
            "controller" => str_array(
                py,
                &c.iter().map(|c| c.place.controller).collect::<Vec<_>>(),
            )?,
            "seeds" => ints(py, c.iter().map(|c| c.seeds)),
            "diverged" => ints(py, c.iter().map(|c| c.diverged)),
            "peak_error_median_m" => floats(py, c.iter().map(|c| c.peak_error_median).collect()),
            "peak_error_max_m" => floats(py, c.iter().map(|c| c.peak_error_max).collect()),
            "recovery_median_s" => floats(py, c.iter().map(|c| c.recovery_median).collect()),
            "recovered" => ints(py, c.iter().map(|c| c.recovered)),
            "flagged" => ints(py, c.iter().map(|c| c.flagged)),
            other => {
                return Err(PyRuntimeError::new_err(format!(
                    "internal error: unknown faultbench.csv column {other}"
                )))
            }
        };
        d.set_item(name, v)?;
    }
    Ok(d)
}

/// The columns of faultbench-runs.csv (the header's names, in its order).
fn runs_dict<'py>(py: Python<'py>, b: &FaultBench) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    let r = &b.runs;
    for name in RUNS_HEADER {
        let v = match name {
            "fault" => str_array(py, &r.iter().map(|r| r.place.row).collect::<Vec<_>>())?,
            "level" => str_array(
                py,
                &r.iter().map(|r| r.place.level.name()).collect::<Vec<_>>(),
            )?,
            "controller" => str_array(
                py,
                &r.iter().map(|r| r.place.controller).collect::<Vec<_>>(),
            )?,
            "seed" => ints(py, r.iter().map(|r| r.seed)),
            "diverged" => bools(py, r.iter().map(|r| r.diverged)),
            "peak_error_m" => floats(py, r.iter().map(|r| Some(r.peak_error)).collect()),
            "recovery_s" => floats(py, r.iter().map(|r| r.recovery).collect()),
            "flagged" => bools(py, r.iter().map(|r| r.flagged)),
            "flags" => str_array(py, &r.iter().map(|r| r.flags.as_str()).collect::<Vec<_>>())?,
            "plant_changes" => ints(py, r.iter().map(|r| r.plant_changes)),
            "plant_change_delay_s" => floats(py, r.iter().map(|r| r.plant_change_delay).collect()),
            other => {
                return Err(PyRuntimeError::new_err(format!(
                    "internal error: unknown faultbench-runs.csv column {other}"
                )))
            }
        };
        d.set_item(name, v)?;
    }
    Ok(d)
}

/// The built-in kinds of `kinds` (None: the six adaptive ones); a str is
/// refused (it would be read as its characters).
fn kinds_of(kinds: Option<&Bound<'_, PyAny>>) -> PyResult<Vec<ControllerKind>> {
    let Some(k) = kinds else {
        return Ok(ControllerKind::ADAPTIVE.to_vec());
    };
    if k.is_instance_of::<PyString>() {
        return Err(PyTypeError::new_err(
            "kinds: must be a list of kind names (e.g. [\"ut-dua\", \"pi\"]), not a str",
        ));
    }
    let names: Vec<String> = k.extract().map_err(|_| {
        PyTypeError::new_err("kinds: must be a list of kind names (e.g. [\"ut-dua\", \"pi\"])")
    })?;
    names.iter().map(|n| named::<ControllerKind>(n)).collect()
}

/// The fault bench, equal to dualctl faultbench: a fixed matrix of faults
/// x the controllers under the robust protection layers, seeds seeds per
/// cell (None: the bench's 20; seed s: simulation.seed = s, the robot
/// compare draws from it, its noise and z0).
/// kinds: built-in kinds (default the six adaptive ones; pi and ce-rls
/// too); controllers: {name: factory} of Python controllers, each a column
/// after the kinds (flagged only by counters they report, which a Python
/// controller does not: it shows what the faults cost it and whether it
/// recovers; a reset fault does not reach it); blind_stop sets
/// controller.blind_stop for every run; out writes the CLI's files
/// (faultbench.csv, faultbench-runs.csv, faultbench.md, the heat map) into
/// a new or empty folder (force=True: replace a folder's results).
/// Releases the GIL; a controller's failure raises ControllerError once
/// the bench is done (its run marked diverged).
#[pyfunction]
#[pyo3(signature = (scenario = None, kinds = None, seeds = None, blind_stop = None, threads = None, out = None, force = false, progress = None, controllers = None))]
#[allow(clippy::too_many_arguments)]
pub(crate) fn faultbench(
    py: Python<'_>,
    scenario: Option<&Scenario>,
    kinds: Option<&Bound<'_, PyAny>>,
    seeds: Option<u64>,
    blind_stop: Option<f64>,
    threads: Option<usize>,
    out: Option<PathBuf>,
    force: bool,
    progress: Option<&Bound<'_, PyAny>>,
    controllers: Option<&Bound<'_, PyDict>>,
) -> PyResult<FaultBenchResult> {
    let threads = check_threads(threads).map_err(from_config)?;
    let kinds = kinds_of(kinds)?;
    let mut base = Scenario::of(scenario);
    if let Some(s) = blind_stop {
        base = base
            .with_values([("controller.blind_stop", toml::Value::Float(s))])
            .map_err(from_config)?;
    }
    // A Python controller's reset gets the scenario the built-ins run: the
    // bench sets the robust layers for every seed.
    let mut theirs = base.clone();
    theirs.controller.safety = dualctl_sim::SafetyPreset::Robust;
    let failures = crate::custom::Failures::default();
    let custom = crate::custom::register(py, controllers, &theirs, None, &failures)?;
    // The whole matrix is checked before the folder is touched.
    let plan = guard(|| {
        bench::prepare_with(
            &base,
            &kinds,
            &custom,
            seeds.unwrap_or(bench::SEEDS),
            threads,
        )
        .map_err(|e| match e {
            // The bench's list of built-in kinds is this function's `kinds`.
            dualctl_study::StudyError::Config(mut c) if c.key == "controllers" => {
                c.key = "kinds".into();
                from_study(dualctl_study::StudyError::Config(c))
            }
            e => from_study(e),
        })
    })?;
    let dir = match &out {
        Some(o) => Some(guard(|| {
            prepare_out_dir(Some(o), "faultbench", force).map_err(from_study)
        })?),
        None => None,
    };
    let started = std::time::Instant::now();
    let bench =
        run_detached(py, progress, |s| plan.run(&|done, _| s.report(done)))?.map_err(from_study)?;
    let wall_seconds = started.elapsed().as_secs_f64();
    if let Some(d) = &dir {
        guard(|| bench.write(d).map_err(from_study))?;
    }
    let result = FaultBenchResult {
        controllers: bench.controllers.clone(),
        seeds: bench.seeds,
        blind_stop: bench.blind_stop,
        cells: cells_dict(py, &bench)?.unbind(),
        runs: runs_dict(py, &bench)?.unbind(),
        table: bench.table_markdown(),
        out: dir.map(|d| d.display().to_string()),
        wall_seconds,
    };
    if failures.is_empty() {
        return Ok(result);
    }
    Err(failures.error(py, Py::new(py, result)?.into_any()))
}
