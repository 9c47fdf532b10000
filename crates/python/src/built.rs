//! What several classes share and no class owns: the controller a plan
//! builds and its prior estimate (`Controller`, `Scenario.trial`), the
//! settings hash as Python shows it and the `resume`/`force` rule
//! (`MonteCarloJournal`, `montecarlo`, `study`). Below every class module,
//! so that no two of them import each other.

use crate::errors::from_sim_config;
use dualctl_sim::{ControllerKind, DynController};
use dualctl_study::config::Plan;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

/// Controller `kind` of `plan` with the prior draw of `seed`.
pub(crate) fn build(kind: ControllerKind, plan: &Plan, seed: u64) -> PyResult<DynController> {
    DynController::build_seeded(kind, &plan.settings, &plan.robot, seed).map_err(from_sim_config)
}

/// The estimate (z, P) of `c` as built (empty for NTNA and PTNA).
pub(crate) fn prior_estimate(c: &DynController) -> (Vec<f64>, Vec<f64>) {
    c.estimate()
        .map(|(z, p)| (z.to_vec(), p.to_vec()))
        .unwrap_or_default()
}

/// A settings hash as `_run_trials` and `settings_hash` show it (16 hex
/// digits).
pub(crate) fn hash_text(hash: u64) -> String {
    format!("{hash:016x}")
}

/// A ValueError unless at most one of `resume` and `force` is set;
/// `what`: what resume continues ("run", "study").
pub(crate) fn resume_or_force(resume: bool, force: bool, what: &str) -> PyResult<()> {
    if resume && force {
        return Err(PyValueError::new_err(format!(
            "resume and force exclude each other (continue the folder's {what}, or discard it)"
        )));
    }
    Ok(())
}
