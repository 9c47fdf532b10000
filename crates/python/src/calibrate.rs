//! `calibrate` (equal to `dualctl calibrate FILE --out OUT`): fit the
//! scenario keys a paper leaves open to its Table II (issue 30).

use crate::built::resume_or_force;
use crate::convert::json_to_py;
use crate::detached::run_detached;
use crate::errors::{from_config, from_study, guard};
use dualctl_study::calibrate::{self as cal_room, Calibration};
use dualctl_study::config::check_threads;
use dualctl_study::output::{prepare_out, OutMode};
use pyo3::prelude::*;
use std::path::PathBuf;

/// A calibration file run into folder out, as dualctl calibrate FILE --out
/// OUT: Nelder-Mead over its [[fit]] keys, each evaluation a Monte Carlo
/// on the same trials, journaled (resume=True continues an interrupted
/// one; force=True discards the folder's earlier one), then a confirmation
/// on fresh trials. Releases the GIL; progress(evaluations), if given, is
/// called after each evaluation. Returns the contents of fit.json as a
/// dict (the fitted values, the fit's and the confirmation's loss, claims,
/// Table II beside the paper's) with "report" (report.md) and "out".
#[pyfunction]
#[pyo3(signature = (file, out, threads = None, resume = false, force = false, progress = None))]
pub(crate) fn calibrate(
    py: Python<'_>,
    file: PathBuf,
    out: PathBuf,
    threads: Option<usize>,
    resume: bool,
    force: bool,
    progress: Option<&Bound<'_, PyAny>>,
) -> PyResult<Py<PyAny>> {
    resume_or_force(resume, force, "calibrate")?;
    let threads = check_threads(threads).map_err(from_config)?;
    let cal = guard(|| Calibration::load(&file).map_err(from_study))?;
    let mode = if force {
        OutMode::Force
    } else if resume {
        OutMode::Resume
    } else {
        OutMode::Fresh
    };
    let dir = guard(|| prepare_out(Some(&out), "calibrate", mode).map_err(from_study))?;
    let outcome = run_detached(py, progress, |s| {
        cal_room::run(&cal, &dir, resume, threads, &|n, _| s.report(n as u64))
    })?
    .map_err(from_study)?;
    let text = guard(|| {
        dualctl_study::output::read::read_text(
            &dir.join("fit.json"),
            dualctl_study::output::read::SETTINGS_CAP,
            "fit.json",
        )
        .map_err(from_study)
    })?;
    let mut v: serde_json::Value = serde_json::from_str(&text)
        .map_err(|e| pyo3::exceptions::PyRuntimeError::new_err(format!("fit.json: {e}")))?;
    v["report"] = cal_room::report(&cal, &outcome).into();
    v["out"] = dir.display().to_string().into();
    Ok(json_to_py(py, &v)?.unbind())
}
