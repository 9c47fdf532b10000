//! # dualctl-python
//!
//! The `dualctl` Python package's compiled core (`dualctl._dualctl`): the
//! paper's eight controllers, the ideal plant (1)+(5), one run, the Monte
//! Carlo study and the what-if studies, as Python classes and functions
//! with numpy arrays in and out. Its API contract is the stub file
//! `python/dualctl/_dualctl.pyi`.
//!
//! ## What this crate owns, and what it must not do
//! It converts: Python objects to the study layer's types and back, study
//! errors to Python exceptions. Every setting is built and validated by
//! `dualctl_study` (the same [`Scenario`] keys, ranges
//! and messages as the CLI); every run is `dualctl_study`'s or
//! `dualctl_sim`'s. It keeps no second copy of a key, a range, a message or
//! a column name. No Rust panic crosses into Python: every entry point runs
//! under `guard` (a panic becomes a `RuntimeError`).
//!
//! ## Rooms
//! One module a class (`scenario`, `robot`, `diagnostics`, `controller`,
//! `estimator` (a controller's estimator alone),
//! `plant`, `run`, `montecarlo`, `journal`, `study`, `ideal_loop`: `dualctl.gym`'s
//! stepped loop), `convert` (Python
//! values, numpy arrays, pandas), `errors` (the exceptions and the one
//! mapping of the study layer's errors), `detached` (work with the GIL
//! released), `memory` (what a kept time series costs), `figure` (a
//! figure drawn by the CLI's renderer), `analyse` (Table II of a costs
//! table, the CLI's Monte Carlo outputs of it); this file only registers
//! them.
#![deny(missing_docs)]

#[macro_use]
mod fields;

mod analyse;
mod built;
mod calibrate;
mod controller;
mod convert;
mod custom;
mod detached;
mod diagnostics;
mod errors;
mod estimator;
mod faultbench;
mod probing;
// Section IV-B (`dualctl experiment`) with baselines and Python controllers.
mod experiment;
mod figure;
mod ideal_loop;
mod journal;
mod memory;
mod montecarlo;
mod plant;
mod robot;
mod run;
mod scenario;
mod study;

use dualctl_sim::{ControllerKind, SafetyPreset};
use dualctl_study::output::TIMESERIES_HEADER;
use pyo3::prelude::*;
use pyo3::types::PyTuple;

pub use controller::Controller;
pub use diagnostics::Diagnostics;
pub use estimator::Estimator;
pub use journal::MonteCarloJournal;
pub use montecarlo::MonteCarloResult;
pub use plant::Plant;
pub use robot::Robot;
pub use run::Run;
pub use scenario::Scenario;
pub use study::{StudyJournal, StudyResult};

/// dualctl's compiled core.
#[pymodule]
fn _dualctl(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    // The paper's eight (what the Monte Carlo loops run); the baselines
    // (issue 29) are kind strings too, listed apart so no default set grows.
    m.add(
        "KINDS",
        PyTuple::new(py, ControllerKind::PAPER.map(|k| k.name()))?,
    )?;
    m.add(
        "BASELINES",
        PyTuple::new(py, ControllerKind::BASELINES.map(|k| k.name()))?,
    )?;
    m.add("SAFETY_PRESETS", PyTuple::new(py, SafetyPreset::NAMES)?)?;
    m.add("TIMESERIES_COLUMNS", PyTuple::new(py, TIMESERIES_HEADER)?)?;
    m.add(
        "COSTS_COLUMNS",
        PyTuple::new(py, montecarlo::costs_columns())?,
    )?;
    m.add("ConfigError", py.get_type::<errors::ConfigError>())?;
    m.add("ControllerError", py.get_type::<custom::ControllerError>())?;
    m.add_class::<Scenario>()?;
    m.add_class::<Robot>()?;
    m.add_class::<Diagnostics>()?;
    m.add_class::<Controller>()?;
    m.add_class::<Estimator>()?;
    m.add_class::<Plant>()?;
    m.add_class::<Run>()?;
    m.add_class::<MonteCarloResult>()?;
    m.add_class::<StudyResult>()?;
    m.add_class::<MonteCarloJournal>()?;
    m.add_class::<StudyJournal>()?;
    m.add_class::<figure::Figure>()?;
    m.add_class::<analyse::PyAnalysis>()?;
    m.add_function(wrap_pyfunction!(analyse::analyse, m)?)?;
    m.add_function(wrap_pyfunction!(analyse::write_montecarlo, m)?)?;
    m.add_class::<ideal_loop::IdealLoop>()?;
    m.add_function(wrap_pyfunction!(montecarlo::_run_trials, m)?)?;
    m.add_function(wrap_pyfunction!(run::simulate, m)?)?;
    m.add_function(wrap_pyfunction!(montecarlo::montecarlo, m)?)?;
    m.add_function(wrap_pyfunction!(study::study, m)?)?;
    m.add_class::<faultbench::FaultBenchResult>()?;
    m.add_function(wrap_pyfunction!(calibrate::calibrate, m)?)?;
    m.add_function(wrap_pyfunction!(faultbench::faultbench, m)?)?;
    m.add_class::<probing::ProbingResult>()?;
    m.add_function(wrap_pyfunction!(probing::probing, m)?)?;
    // `dualctl experiment` (Section IV-B, issue 29's controllers in it).
    m.add_function(wrap_pyfunction!(experiment::experiment, m)?)?;
    m.add_function(wrap_pyfunction!(controller::_time_steps, m)?)?;
    // `__all__` (pyo3 lists every name added) is the public API only: not
    // the helpers of dualctl.distributed and crates/bench (`_run_trials`,
    // `_time_steps`).
    let all: Vec<String> = m.index()?.extract()?;
    let public: Vec<String> = all
        .into_iter()
        .filter(|n| n.starts_with("__") || !n.starts_with('_'))
        .collect();
    m.setattr("__all__", public)?;
    Ok(())
}
