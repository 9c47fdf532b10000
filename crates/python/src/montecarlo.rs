//! The Monte Carlo study: `montecarlo` (equal to `dualctl montecarlo`),
//! its `MonteCarloResult`, and `_run_trials`, one Ray task's trials for
//! dualctl.distributed.

use crate::convert::{data_frame, json_to_py, str_array};
use crate::detached::run_detached;
use crate::errors::{from_config, from_study, guard};
use crate::scenario::Scenario;
use dualctl_sim::montecarlo::{CostRow, COSTS_HEADER};
use dualctl_study::config::{check_threads, Plan};
use dualctl_study::StudyError;
use numpy::PyArray1;
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;

/// A Monte Carlo study (dualctl montecarlo).
#[pyclass(module = "dualctl._dualctl", frozen)]
pub struct MonteCarloResult {
    /// Trials.
    #[pyo3(get)]
    trials: u64,
    /// Column (as costs.csv) -> numpy array.
    #[pyo3(get)]
    costs: Py<PyDict>,
    /// stats.json as a dict.
    #[pyo3(get)]
    stats: Py<PyAny>,
    /// Table II as the CLI prints it.
    #[pyo3(get)]
    table: String,
    /// Wall-clock seconds.
    #[pyo3(get)]
    wall_seconds: f64,
    /// The analysis and the study's settings (montecarlo.json) its
    /// figures are drawn from (not a Python attribute).
    drawn: std::sync::Arc<(dualctl_study::analysis::Analysis, serde_json::Value)>,
}

#[pymethods]
impl MonteCarloResult {
    /// costs as a pandas.DataFrame (the rows of costs.csv).
    fn to_pandas<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        data_frame(py, &self.costs)
    }

    /// One of the figures `dualctl montecarlo` writes (boxplot, means,
    /// normality), drawn by the same code: its PNG is the CLI's KIND.png
    /// byte for byte. Releases the GIL while drawing.
    #[pyo3(signature = (kind = None))]
    fn plot(&self, py: Python<'_>, kind: Option<&str>) -> PyResult<crate::figure::Figure> {
        let kind = kind.unwrap_or("boxplot");
        crate::figure::analysis_figure(py, &self.drawn.0, &self.drawn.1, kind)
    }

    /// The boxplot's PNG (Fig. 6): a notebook shows a study by evaluating it.
    fn _repr_png_<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, pyo3::types::PyBytes>> {
        self.plot(py, Some("boxplot")).map(|f| f.png_bytes(py))
    }

    fn __repr__(&self) -> String {
        format!("MonteCarloResult(trials={})", self.trials)
    }
}

/// The costs.csv column names.
pub(crate) fn costs_columns() -> Vec<&'static str> {
    COSTS_HEADER.split(',').collect()
}

/// The costs.csv columns of `rows` (names from the header).
pub(crate) fn costs_dict<'py>(py: Python<'py>, rows: &[CostRow]) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    let f = |g: &dyn Fn(&CostRow) -> f64| -> Bound<'py, PyAny> {
        PyArray1::from_vec(py, rows.iter().map(g).collect()).into_any()
    };
    let labels: Vec<&str> = rows.iter().map(|r| r.controller.label()).collect();
    for name in costs_columns() {
        let v: Bound<'py, PyAny> = match name {
            "trial" => {
                PyArray1::from_vec(py, rows.iter().map(|r| r.trial as i64).collect()).into_any()
            }
            "controller" => str_array(py, &labels)?,
            "cost" => f(&|r| r.cost),
            "load_mass" => f(&|r| r.params.load_mass),
            "load_offset" => f(&|r| r.params.load_offset),
            "friction_r" => f(&|r| r.params.friction_r),
            "friction_l" => f(&|r| r.params.friction_l),
            "max_torque" => f(&|r| r.max_torque),
            "diverged" => {
                PyArray1::from_vec(py, rows.iter().map(|r| r.diverged).collect()).into_any()
            }
            "diverged_at" => f(&|r| r.diverged_at.unwrap_or(f64::NAN)),
            "partial_cost" => f(&|r| r.partial_cost),
            other => {
                return Err(PyRuntimeError::new_err(format!(
                    "internal error: unknown costs.csv column {other}"
                )))
            }
        };
        d.set_item(name, v)?;
    }
    Ok(d)
}

/// The Monte Carlo study of Section IV-A2, equal to dualctl montecarlo.
/// trials overrides montecarlo.trials, seed simulation.seed;
/// threads workers (default all cores). Releases the GIL; Ctrl-C stops
/// between trials (KeyboardInterrupt, nothing kept); progress(done) is
/// called with the number of finished trials.
///
/// controllers: {name: factory} of controllers written in Python, each
/// run in every trial after the eight on the same robot, noise,
/// reference and z0 (see crate::custom); a failure raises
/// ControllerError once the study is done.
#[pyfunction]
#[pyo3(signature = (scenario = None, trials = None, seed = None, threads = None, progress = None, controllers = None))]
pub(crate) fn montecarlo(
    py: Python<'_>,
    scenario: Option<&Scenario>,
    trials: Option<u64>,
    seed: Option<u64>,
    threads: Option<usize>,
    progress: Option<&Bound<'_, PyAny>>,
    controllers: Option<&Bound<'_, PyDict>>,
) -> PyResult<MonteCarloResult> {
    let plan = mc_plan(scenario, trials, seed)?;
    let threads = check_threads(threads).map_err(from_config)?;
    let failures = crate::custom::Failures::default();
    let custom = crate::custom::register(py, controllers, &plan.scenario, None, &failures)?;
    let started = std::time::Instant::now();
    let rows = run_detached(py, progress, |s| {
        dualctl_study::montecarlo::run_rows_with(&plan, &custom, threads, &s.cancel, &|n, _| {
            s.report(n)
        })
    })?
    .map_err(from_study)?;
    let Some(rows) = rows else {
        return Err(pyo3::exceptions::PyKeyboardInterrupt::new_err(
            "montecarlo cancelled",
        ));
    };
    if let Some(cb) = progress {
        cb.call1((plan.scenario.montecarlo.trials,))?;
    }
    let analysis = guard(|| dualctl_study::analysis::analyse(&rows).map_err(from_study))?;
    let wall_seconds = started.elapsed().as_secs_f64();
    let meta = dualctl_study::montecarlo::fingerprint_with(&plan, &custom).map_err(from_study)?;
    let result = mc_result(
        py,
        plan.scenario.montecarlo.trials,
        &rows,
        &analysis,
        (&plan.scenario.faults, meta),
        wall_seconds,
    )?;
    if failures.is_empty() {
        return Ok(result);
    }
    Err(failures.error(py, Py::new(py, result)?.into_any()))
}

/// The result object of a Monte Carlo study; `meta`: its settings
/// (montecarlo.json), which its figures name.
pub(crate) fn mc_result(
    py: Python<'_>,
    trials: u64,
    rows: &[CostRow],
    analysis: &dualctl_study::analysis::Analysis,
    (faults, meta): (&[String], serde_json::Value),
    wall_seconds: f64,
) -> PyResult<MonteCarloResult> {
    Ok(MonteCarloResult {
        drawn: std::sync::Arc::new((analysis.clone(), meta)),
        trials,
        costs: costs_dict(py, rows)?.unbind(),
        stats: json_to_py(py, &analysis.to_json_with_faults(faults))?.unbind(),
        table: analysis.table_text(),
        wall_seconds,
    })
}

/// The plan of a Monte Carlo study: `scenario` (default: the default
/// scenario) with trials and seed overriding montecarlo.trials and
/// simulation.seed.
pub(crate) fn mc_plan(
    scenario: Option<&Scenario>,
    trials: Option<u64>,
    seed: Option<u64>,
) -> PyResult<Plan> {
    use dualctl_study::config::integer_value;
    let values = [("montecarlo.trials", trials), ("simulation.seed", seed)]
        .into_iter()
        .filter_map(|(key, v)| v.map(|v| integer_value(key, v).map(|v| (key, v))))
        .collect::<Result<Vec<_>, _>>()
        .map_err(from_config)?;
    guard(|| {
        let sc = Scenario::of(scenario)
            .with_values(values)
            .map_err(from_config)?;
        sc.build().map_err(from_config)
    })
}

/// For dualctl.distributed (one Ray task): runs trials `indices` of the
/// Monte Carlo study of scenario/trials/seed (as montecarlo) on `threads`
/// workers; returns (dualctl version, settings hash in 16 hex digits, the
/// trials' costs.csv rows without header), for MonteCarloJournal.append.
/// Releases the GIL.
#[pyfunction]
#[pyo3(
    signature = (scenario, trials, seed, indices, threads = Some(1)),
    text_signature = "(scenario, trials, seed, indices, threads=1)"
)]
pub(crate) fn _run_trials(
    py: Python<'_>,
    scenario: Option<&Scenario>,
    trials: Option<u64>,
    seed: Option<u64>,
    indices: Vec<u64>,
    threads: Option<usize>,
) -> PyResult<(String, String, String)> {
    use rayon::prelude::*;
    let plan = mc_plan(scenario, trials, seed)?;
    let threads = check_threads(threads).map_err(from_config)?;
    let study = dualctl_study::montecarlo::study(&plan);
    if let Some(t) = indices.iter().find(|t| **t >= study.trials) {
        return Err(PyValueError::new_err(format!(
            "indices: trial {t} is beyond the study's {} trials",
            study.trials
        )));
    }
    dualctl_study::montecarlo::check_faults(&study, indices.iter().copied()).map_err(from_study)?;
    let meta = dualctl_study::montecarlo::fingerprint(&plan).map_err(from_study)?;
    let hash = dualctl_study::journal::settings_hash(
        &serde_json::to_string_pretty(&meta).unwrap_or_default(),
    );
    let rows = run_detached(py, None, |s| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads.unwrap_or(0))
            .build()
            .map_err(|e| StudyError::Pool(e.to_string()))?;
        pool.install(|| {
            indices
                .par_iter()
                .map(|&t| {
                    if s.cancelled() {
                        return Ok(Vec::new());
                    }
                    study.run_trial(t).map_err(StudyError::from)
                })
                .collect::<Result<Vec<_>, StudyError>>()
        })
    })?
    .map_err(from_study)?;
    let mut text = String::new();
    for r in rows.iter().flatten() {
        text.push_str(&r.to_csv());
        text.push('\n');
    }
    Ok((
        env!("CARGO_PKG_VERSION").to_string(),
        crate::built::hash_text(hash),
        text,
    ))
}
