//! How much the dual laws probe: `probing` (equal to `dualctl probing`)
//! and its `ProbingResult` (issue 30).

use crate::convert::{data_frame, json_to_py, str_array};
use crate::detached::run_detached;
use crate::errors::{from_config, from_study, guard};
use crate::montecarlo::mc_plan;
use crate::scenario::Scenario;
use dualctl_study::config::check_threads;
use dualctl_study::output::prepare_out_dir;
use dualctl_study::probing::{self as pr, Probing, BINS_HEADER, TRIALS_HEADER};
use numpy::PyArray1;
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use std::path::PathBuf;

/// How much the dual laws probe, and when (dualctl probing).
#[pyclass(module = "dualctl._dualctl", frozen, get_all)]
pub struct ProbingResult {
    /// Trials.
    trials: u64,
    /// The master seed (simulation.seed).
    seed: u64,
    /// The bin width (s).
    bin: f64,
    /// Q3 / Q1 of the dual mode (controller.q3_ratio).
    q3_ratio: f64,
    /// Per dual controller, as probing.json's "summaries": a list of dicts.
    summaries: Py<PyAny>,
    /// Column (as probing.csv) -> numpy array: one row per controller and bin.
    bins: Py<PyDict>,
    /// Column (as probing-trials.csv) -> numpy array: one row per trial and controller.
    per_trial: Py<PyDict>,
    /// The summary table as the CLI prints it (Markdown).
    table: String,
    /// The output folder, or None.
    out: Option<String>,
    /// Wall-clock seconds.
    wall_seconds: f64,
}

#[pymethods]
impl ProbingResult {
    /// bins (which="bins") or per_trial (which="trials") as a
    /// pandas.DataFrame: the rows of probing.csv or probing-trials.csv.
    #[pyo3(signature = (which = "bins"))]
    fn to_pandas<'py>(&self, py: Python<'py>, which: &str) -> PyResult<Bound<'py, PyAny>> {
        match which {
            "bins" => data_frame(py, &self.bins),
            "trials" => data_frame(py, &self.per_trial),
            other => Err(PyValueError::new_err(format!(
                "which = {other:?}: must be \"bins\" or \"trials\""
            ))),
        }
    }

    fn __repr__(&self) -> String {
        format!(
            "ProbingResult(trials={}, seed={}, bin={})",
            self.trials, self.seed, self.bin
        )
    }
}

fn floats<'py>(py: Python<'py>, v: impl Iterator<Item = f64>) -> Bound<'py, PyAny> {
    PyArray1::from_vec(py, v.collect()).into_any()
}

fn unknown(file: &str, name: &str) -> PyErr {
    PyRuntimeError::new_err(format!("internal error: unknown {file} column {name}"))
}

/// The columns of probing.csv (the header's names, in its order).
fn bins_dict<'py>(py: Python<'py>, p: &Probing) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    let b = &p.bins;
    for name in BINS_HEADER {
        let v = match name {
            "controller" => str_array(
                py,
                &b.iter().map(|b| b.controller.label()).collect::<Vec<_>>(),
            )?,
            "t_start_s" => floats(py, b.iter().map(|b| b.t_start)),
            "t_end_s" => floats(py, b.iter().map(|b| b.t_end)),
            "runs" => PyArray1::from_vec(py, b.iter().map(|b| b.runs as i64).collect()).into_any(),
            "probing_median_nm" => floats(py, b.iter().map(|b| b.probing_median)),
            "probing_q1_nm" => floats(py, b.iter().map(|b| b.probing_q1)),
            "probing_q3_nm" => floats(py, b.iter().map(|b| b.probing_q3)),
            "caution_median_nm" => floats(py, b.iter().map(|b| b.caution_median)),
            "torque_median_nm" => floats(py, b.iter().map(|b| b.torque_median)),
            "probing_share_median" => floats(py, b.iter().map(|b| b.probing_share_median)),
            "probing_over_caution_median" => {
                floats(py, b.iter().map(|b| b.probing_over_caution_median))
            }
            other => return Err(unknown("probing.csv", other)),
        };
        d.set_item(name, v)?;
    }
    Ok(d)
}

/// The columns of probing-trials.csv (the header's names, in its order).
fn trials_dict<'py>(py: Python<'py>, p: &Probing) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    let t = &p.per_trial;
    let nan = |v: Option<f64>| v.unwrap_or(f64::NAN);
    for name in TRIALS_HEADER {
        let v = match name {
            "trial" => {
                PyArray1::from_vec(py, t.iter().map(|t| t.trial as i64).collect()).into_any()
            }
            "controller" => str_array(
                py,
                &t.iter().map(|t| t.controller.label()).collect::<Vec<_>>(),
            )?,
            "diverged" => PyArray1::from_vec(py, t.iter().map(|t| t.diverged).collect()).into_any(),
            "probing_rms_nm" => floats(py, t.iter().map(|t| t.probing_rms)),
            "caution_rms_nm" => floats(py, t.iter().map(|t| t.caution_rms)),
            "torque_rms_nm" => floats(py, t.iter().map(|t| t.torque_rms)),
            "probing_half_s" => floats(py, t.iter().map(|t| nan(t.probing_half))),
            "probing_ninety_s" => floats(py, t.iter().map(|t| nan(t.probing_ninety))),
            "cost" => floats(py, t.iter().map(|t| t.cost)),
            "cost_cautious" => floats(py, t.iter().map(|t| t.cost_cautious)),
            "diverged_cautious" => {
                PyArray1::from_vec(py, t.iter().map(|t| t.diverged_cautious).collect()).into_any()
            }
            other => return Err(unknown("probing-trials.csv", other)),
        };
        d.set_item(name, v)?;
    }
    Ok(d)
}

/// `bin` as seconds (None: the default [`pr::BIN`]); a bool, a str or
/// anything not a real number is refused naming `bin` (its range is
/// checked by the study, with the run's duration).
fn bin_of(bin: Option<&Bound<'_, PyAny>>) -> PyResult<f64> {
    let Some(b) = bin else {
        return Ok(pr::BIN);
    };
    let kind = || {
        b.get_type()
            .name()
            .map(|n| n.to_string())
            .unwrap_or_default()
    };
    if b.is_instance_of::<pyo3::types::PyBool>() {
        return Err(pyo3::exceptions::PyTypeError::new_err(
            "bin: must be a number of seconds, not bool",
        ));
    }
    b.extract::<f64>().map_err(|_| {
        pyo3::exceptions::PyTypeError::new_err(format!(
            "bin: must be a number of seconds, not {}",
            kind()
        ))
    })
}

/// How much the dual laws probe, and when, equal to dualctl probing: each
/// trial's EKF-DUA and UT-DUA run (the Monte Carlo's) beside the cautious
/// and HCE laws' torques from the same state. trials overrides
/// montecarlo.trials, seed simulation.seed; bin is the time bin (s, > 0,
/// at most the run's duration; None: 1 s); out writes the CLI's files into a new or
/// empty folder (force=True: replace a folder's results). Releases the GIL.
#[pyfunction]
#[pyo3(signature = (scenario = None, trials = None, seed = None, bin = None, threads = None, out = None, force = false, progress = None))]
#[allow(clippy::too_many_arguments)]
pub(crate) fn probing(
    py: Python<'_>,
    scenario: Option<&Scenario>,
    trials: Option<u64>,
    seed: Option<u64>,
    bin: Option<&Bound<'_, PyAny>>,
    threads: Option<usize>,
    out: Option<PathBuf>,
    force: bool,
    progress: Option<&Bound<'_, PyAny>>,
) -> PyResult<ProbingResult> {
    let bin = bin_of(bin)?;
    let plan = mc_plan(scenario, trials, seed)?;
    let threads = check_threads(threads).map_err(from_config)?;
    // The bin and the faults are checked before the folder is touched.
    let study = guard(|| pr::prepare(&plan, bin, threads).map_err(from_study))?;
    let dir = match &out {
        Some(o) => Some(guard(|| {
            prepare_out_dir(Some(o), "probing", force).map_err(from_study)
        })?),
        None => None,
    };
    let started = std::time::Instant::now();
    let result = run_detached(py, progress, |s| study.run(&|done, _| s.report(done)))?
        .map_err(from_study)?;
    let wall_seconds = started.elapsed().as_secs_f64();
    if let Some(d) = &dir {
        guard(|| result.write(d).map_err(from_study))?;
    }
    let summaries = serde_json::to_value(&result.summaries)
        .map_err(|e| PyRuntimeError::new_err(e.to_string()))?;
    Ok(ProbingResult {
        trials: result.trials,
        seed: result.seed,
        bin: result.bin,
        q3_ratio: result.q3_ratio,
        summaries: json_to_py(py, &summaries)?.unbind(),
        bins: bins_dict(py, &result)?.unbind(),
        per_trial: trials_dict(py, &result)?.unbind(),
        table: result.table_markdown(),
        out: dir.map(|d| d.display().to_string()),
        wall_seconds,
    })
}
