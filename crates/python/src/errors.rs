//! The exceptions: `ConfigError`, and the one mapping of the study
//! layer's errors (`dualctl_study::ConfigError`, `FileError`,
//! `StudyError`, `dualctl_core::RangeError`) to Python exceptions. A Rust
//! panic never crosses into Python: every entry point runs under [`guard`].

use dualctl_study::config::FileError;
use dualctl_study::{ConfigError as StudyConfigError, StudyError};
use pyo3::create_exception;
use pyo3::exceptions::{PyOSError, PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::Path;

create_exception!(
    _dualctl,
    ConfigError,
    PyValueError,
    "A rejected setting, with the study layer's message (attributes key, value, allowed, file)."
);

/// The message of a bug caught at the border (a panic, a worker lost).
pub(crate) fn internal_error(what: &str) -> PyErr {
    PyRuntimeError::new_err(format!("internal error in dualctl (please report): {what}"))
}

/// Runs `f`, turning a Rust panic (a bug) into a `RuntimeError` so that it
/// never crosses into Python as a `PanicException`.
pub(crate) fn guard<T>(f: impl FnOnce() -> PyResult<T>) -> PyResult<T> {
    match catch_unwind(AssertUnwindSafe(f)) {
        Ok(r) => r,
        Err(p) => {
            let what = p
                .downcast_ref::<&str>()
                .map(|s| (*s).to_string())
                .or_else(|| p.downcast_ref::<String>().cloned())
                .unwrap_or_else(|| "unknown".into());
            Err(internal_error(&what))
        }
    }
}

/// A `ConfigError` exception with its attributes.
fn config_error(message: String, c: Option<&StudyConfigError>, file: Option<&Path>) -> PyErr {
    Python::attach(|py| {
        let e = ConfigError::new_err(message);
        let v = e.value(py);
        let _ = v.setattr("key", c.map(|c| c.key.clone()));
        let _ = v.setattr("value", c.map(|c| c.value.clone()));
        let _ = v.setattr("allowed", c.map(|c| c.allowed.clone()));
        let _ = v.setattr("file", file.map(|p| p.display().to_string()));
        e
    })
}

/// A rejected setting: `ConfigError`.
pub(crate) fn from_config(e: StudyConfigError) -> PyErr {
    config_error(e.to_string(), Some(&e), None)
}

/// A rejected robot parameter: `ConfigError` on `robot.<key>`.
pub(crate) fn from_core_config(e: dualctl_core::RangeError) -> PyErr {
    from_config(StudyConfigError::from_core("robot", e))
}

/// A rejected setting of a file: `ConfigError` naming the file.
pub(crate) fn from_file(e: FileError) -> PyErr {
    config_error(e.to_string(), e.config.as_deref(), Some(&e.path))
}

/// A study error: `ConfigError` for a setting or a file that does not
/// parse, `OSError` for I/O, `ValueError` for other input, `RuntimeError`
/// for a failure while running.
pub(crate) fn from_study(e: StudyError) -> PyErr {
    match e {
        StudyError::Config(c) => from_config(c),
        StudyError::Parse { ref path, .. } => config_error(e.to_string(), None, Some(path)),
        e @ StudyError::Io { .. } => PyOSError::new_err(e.to_string()),
        e if e.is_input() => PyValueError::new_err(e.to_string()),
        e => PyRuntimeError::new_err(e.to_string()),
    }
}

/// A setting the simulation layer rejected, as the study layer reports it.
pub(crate) fn from_sim_config(e: dualctl_core::RangeError) -> PyErr {
    from_study(StudyError::from(e))
}

/// `steps` of a `Scenario` or a `Run`, kept for old code: `k_end`, with a
/// `DeprecationWarning` (run.json's `steps` is the instants, `k_end + 1`,
/// so the one name meant two numbers).
pub(crate) fn deprecated_steps(py: Python<'_>, class: &str, k_end: usize) -> PyResult<usize> {
    let message = format!(
        "{class}.steps is deprecated: it is k_end ({k_end}), one less than run.json's steps \
         ({}, the control instants); use .k_end or .instants",
        k_end + 1
    );
    let message = std::ffi::CString::new(message).map_err(|e| internal_error(&e.to_string()))?;
    let category = py.get_type::<pyo3::exceptions::PyDeprecationWarning>();
    PyErr::warn(py, category.as_any(), &message, 1)?;
    Ok(k_end)
}
