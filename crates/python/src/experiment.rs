//! Section IV-B in simulation (Fig. 9 on the realistic Neurobot plant):
//! `experiment`, equal to `dualctl experiment WHICH --out OUT`, with the
//! baselines of `experiment.baselines` and controllers written in Python
//! (issue 29) run beside the test's own.

use crate::convert::json_to_py;
use crate::detached::run_detached;
use crate::errors::{from_config, from_study, guard};
use crate::scenario::Scenario;
use dualctl_study::config::integer_value;
use dualctl_study::experiment::{RunOptions, Which};
use dualctl_study::output::{prepare_out, OutMode};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use std::path::PathBuf;

/// Runs experiment which ("tracking", "line-reset" or "all") of scenario
/// (its [experiment] section, simulation.seed and faults; seed and seeds
/// override simulation.seed and experiment.seeds) into folder out, as
/// dualctl experiment WHICH --out OUT does (resume continues an
/// interrupted multi-seed run, force writes into a non-empty folder), and
/// returns its summary.json as a dict. Releases the GIL.
///
/// controllers: {name: factory} of Python controllers, run in each test
/// after the test's own and the baselines, on the same plant, seed and
/// streams (reset(scenario, seed) gets the experiment's scenario and the
/// seed); the line test's estimator reset does not reach them. A failure
/// stops that run (diverged) and raises ControllerError, naming the seed as
/// the trial, once the experiment is done (.result: the summary dict).
#[pyfunction]
#[pyo3(signature = (which, out, scenario = None, seed = None, seeds = None, resume = false, force = false, controllers = None))]
#[allow(clippy::too_many_arguments)]
pub(crate) fn experiment(
    py: Python<'_>,
    which: &str,
    out: PathBuf,
    scenario: Option<&Scenario>,
    seed: Option<u64>,
    seeds: Option<u64>,
    resume: bool,
    force: bool,
    controllers: Option<&Bound<'_, PyDict>>,
) -> PyResult<Py<PyAny>> {
    let which: Which = which
        .parse()
        .map_err(|e: dualctl_sim::names::UnknownName| PyValueError::new_err(e.to_string()))?;
    let values = [("simulation.seed", seed), ("experiment.seeds", seeds)]
        .into_iter()
        .filter_map(|(key, v)| v.map(|v| integer_value(key, v).map(|v| (key, v))))
        .collect::<Result<Vec<_>, _>>()
        .map_err(from_config)?;
    // Every check of the CLI before anything is run or written.
    let plan = guard(|| {
        let sc = Scenario::of(scenario)
            .with_values(values)
            .map_err(from_config)?;
        dualctl_study::experiment::check_unused_sections(&sc).map_err(from_study)?;
        let plan = sc.build().map_err(from_config)?;
        dualctl_study::experiment::check(which, &plan).map_err(from_study)?;
        let e = &plan.scenario.experiment;
        for (test, duration) in [
            (Which::Tracking, e.tracking_duration()),
            (Which::LineReset, e.line_duration()),
        ] {
            if which == test || which == Which::All {
                plan.scenario
                    .check_faults_within(&plan.faults, duration)
                    .map_err(from_config)?;
            }
        }
        Ok(plan)
    })?;
    let failures = crate::custom::Failures::default();
    let custom = crate::custom::register(py, controllers, &plan.scenario, None, &failures)?;
    let mode = if resume {
        OutMode::Resume
    } else if force {
        OutMode::Force
    } else {
        OutMode::Fresh
    };
    let dir = guard(|| {
        prepare_out(Some(&out), &format!("experiment-{}", which.name()), mode).map_err(from_study)
    })?;
    run_detached(py, None, |_| {
        dualctl_study::experiment::run_with(
            which,
            &plan,
            &dir,
            &RunOptions {
                resume,
                custom: &custom,
                ..RunOptions::default()
            },
        )
    })?
    .map_err(from_study)?;
    let summary = dir.join("summary.json");
    let text = std::fs::read_to_string(&summary).map_err(|e| {
        PyValueError::new_err(format!("{}: cannot be read: {e}", summary.display()))
    })?;
    let json: serde_json::Value = serde_json::from_str(&text)
        .map_err(|e| PyValueError::new_err(format!("{}: not JSON: {e}", summary.display())))?;
    let result = json_to_py(py, &json)?.unbind();
    if failures.is_empty() {
        return Ok(result);
    }
    Err(failures.error(py, result))
}
