//! Controllers written in Python (issue 29): `montecarlo(...,
//! controllers={"mine": Mine})`. Each value is a factory (a class or any
//! callable) called once per run; the object it returns gets
//! `reset(scenario, seed)` (the study's `Scenario`, the trial's seed) and
//! then `step(t, pose, nu, reference) -> torque` at every control instant:
//! `t` in s, `pose` the tuple `(x, y, phi)`, `nu` the measured wheel speeds
//! `(right, left)`, `reference` the tuple of the rows at `t` and `t + T`,
//! each `(x_r, y_r, phi_r, v_r, omega_r)` (the shape `Controller.step`
//! takes); the torque is any pair of numbers `(tau_r, tau_l)`.
//!
//! The runs happen on the study's worker threads, each holding the GIL
//! only around its Python calls (the eight built-ins' runs go on in
//! parallel; the Python calls of all threads take turns). A non-finite
//! torque is a divergence, as for the built-ins. A Python exception (in
//! the factory, `reset` or `step`) stops that run (its row marked
//! diverged at that instant) and is recorded with the trial; the study
//! finishes, then [`ControllerError`] is raised naming the first failed
//! trial and its message, with every failure and the whole result as
//! attributes.

use crate::scenario::Scenario;
use dualctl_core::math::Wheels;
use dualctl_core::{Controller, StepDiagnostics, StepInput, StepOutput};
use dualctl_sim::custom::{ControllerFactory, CustomControllers, TrialContext};
use pyo3::create_exception;
use pyo3::exceptions::{PyRuntimeError, PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use std::sync::{Arc, Mutex};

create_exception!(
    _dualctl,
    ControllerError,
    PyRuntimeError,
    "A Python controller raised in a Monte Carlo study (attributes controller, trial, failures: [(controller, trial, message)], result: the MonteCarloResult, the failed runs marked diverged)."
);

/// One failure: the controller's name, the point of a what-if study
/// (`None` in a Monte Carlo study), the trial, the message, the exception.
type Failure = (String, Option<usize>, u64, String, PyErr);

/// The failures of a study, shared by its factories.
#[derive(Default, Clone)]
pub(crate) struct Failures(Arc<Mutex<Vec<Failure>>>);

impl Failures {
    fn push(&self, name: &str, point: Option<usize>, trial: u64, e: PyErr, py: Python<'_>) {
        let msg = format!(
            "{}: {}",
            e.get_type(py)
                .name()
                .map(|n| n.to_string())
                .unwrap_or_else(|_| "Exception".into()),
            e.value(py)
        );
        self.0
            .lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner)
            .push((name.to_string(), point, trial, msg, e));
    }

    /// Whether no run failed.
    pub(crate) fn is_empty(&self) -> bool {
        self.0
            .lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner)
            .is_empty()
    }

    /// The [`ControllerError`] naming the first failed trial (the lowest
    /// index), every failure and `result` attached, the first failure's
    /// exception as its cause.
    pub(crate) fn error(&self, py: Python<'_>, result: Py<PyAny>) -> PyErr {
        let mut list = std::mem::take(
            &mut *self
                .0
                .lock()
                .unwrap_or_else(std::sync::PoisonError::into_inner),
        );
        list.sort_by(|a, b| (a.1, a.2, &a.0).cmp(&(b.1, b.2, &b.0)));
        let Some((name, point, trial, msg, cause)) = list.first() else {
            return crate::errors::internal_error("no controller failure to report");
        };
        let more = match list.len() {
            1 => String::new(),
            n => format!(" ({n} failed runs in all: see .failures)"),
        };
        let at = match point {
            Some(p) => format!("point {p}, trial {trial}"),
            None => format!("trial {trial}"),
        };
        let e =
            ControllerError::new_err(format!("controller {name:?} failed in {at}: {msg}{more}"));
        let v = e.value(py);
        let _ = v.setattr("controller", name);
        let _ = v.setattr("trial", trial);
        let _ = v.setattr("point", point);
        let failures: Vec<Py<PyAny>> = list
            .iter()
            .filter_map(|(n, p, t, m, _)| {
                match p {
                    Some(p) => (n.clone(), *p, *t, m.clone()).into_pyobject(py).ok(),
                    None => (n.clone(), *t, m.clone()).into_pyobject(py).ok(),
                }
                .map(|o| o.into_any().unbind())
            })
            .collect();
        let _ = v.setattr("failures", failures);
        let _ = v.setattr("result", result);
        e.set_cause(py, Some(cause.clone_ref(py)));
        e
    }
}

/// A Python factory registered under a name.
struct PyFactory {
    name: String,
    factory: Py<PyAny>,
    scenario: Py<Scenario>,
    point: Option<usize>,
    failures: Failures,
}

impl ControllerFactory for PyFactory {
    fn name(&self) -> &str {
        &self.name
    }

    fn build(&self, t: &TrialContext<'_>) -> Box<dyn Controller + Send> {
        let obj = Python::attach(|py| {
            let made = self.factory.bind(py).call0().and_then(|o| {
                o.call_method1("reset", (self.scenario.clone_ref(py), t.seed))?;
                Ok(o.unbind())
            });
            made.map_err(|e| self.failures.push(&self.name, self.point, t.trial, e, py))
                .ok()
        });
        Box::new(PyController {
            obj,
            name: self.name.clone(),
            point: self.point,
            trial: t.trial,
            period: t.period,
            k: 0,
            failures: self.failures.clone(),
        })
    }
}

/// One run's Python controller (`None` once it has failed: NaN torque,
/// so the run stops as diverged).
struct PyController {
    obj: Option<Py<PyAny>>,
    name: String,
    point: Option<usize>,
    trial: u64,
    period: f64,
    k: u64,
    failures: Failures,
}

fn row(r: &dualctl_core::RefSample) -> (f64, f64, f64, f64, f64) {
    (r.pose[0], r.pose[1], r.pose[2], r.v, r.omega)
}

impl PyController {
    fn call(&mut self, t: f64, input: &StepInput) -> Wheels {
        let nan = Wheels::new(f64::NAN, f64::NAN);
        let Some(obj) = &self.obj else {
            return nan;
        };
        let m = &input.measurement;
        let out = Python::attach(|py| {
            let r = obj
                .bind(py)
                .call_method1(
                    "step",
                    (
                        t,
                        (m.pose[0], m.pose[1], m.pose[2]),
                        (m.nu[0], m.nu[1]),
                        (row(&input.reference_now), row(&input.reference_next)),
                    ),
                )
                .and_then(|tau| torque(&tau));
            r.map_err(|e| {
                self.failures
                    .push(&self.name, self.point, self.trial, e, py)
            })
        });
        match out {
            Ok(w) => w,
            Err(()) => {
                self.obj = None;
                nan
            }
        }
    }
}

/// The torque a Python `step` returned: two numbers (NaN allowed: a
/// divergence).
fn torque(tau: &Bound<'_, PyAny>) -> PyResult<Wheels> {
    if let Ok((a, b)) = tau.extract::<(f64, f64)>() {
        return Ok(Wheels::new(a, b));
    }
    let v: Vec<f64> = if tau.hasattr("tolist")? {
        tau.call_method0("tolist")?.extract()
    } else {
        tau.extract()
    }
    .map_err(|_| {
        PyTypeError::new_err(format!(
            "step must return the torque (tau_r, tau_l): two numbers, not {}",
            tau.get_type()
                .name()
                .map(|n| n.to_string())
                .unwrap_or_default()
        ))
    })?;
    match v.as_slice() {
        [a, b] => Ok(Wheels::new(*a, *b)),
        _ => Err(PyValueError::new_err(format!(
            "step must return the torque (tau_r, tau_l): two numbers, not {}",
            v.len()
        ))),
    }
}

impl Controller for PyController {
    fn step(&mut self, input: &StepInput) -> StepOutput {
        let t = self.k as f64 * self.period;
        self.step_at(t, input)
    }

    fn step_at(&mut self, t: f64, input: &StepInput) -> StepOutput {
        self.k += 1;
        let torque = self.call(t, input);
        StepOutput {
            torque,
            nu_command: Wheels::new(f64::NAN, f64::NAN),
            diagnostics: StepDiagnostics::not_adaptive(),
        }
    }

    fn reset(&mut self) {
        self.k = 0;
    }
}

/// The registered controllers of `controllers` ({name: factory}), for a
/// study of `scenario` (point `point` of a what-if study), their failures
/// recorded in `failures`; names are checked (a ValueError in one line).
pub(crate) fn register(
    py: Python<'_>,
    controllers: Option<&Bound<'_, PyDict>>,
    scenario: &dualctl_study::Scenario,
    point: Option<usize>,
    failures: &Failures,
) -> PyResult<CustomControllers> {
    let mut custom = CustomControllers::new();
    let Some(d) = controllers else {
        return Ok(custom);
    };
    let sc = Py::new(
        py,
        Scenario {
            inner: scenario.clone(),
        },
    )?;
    for (k, v) in d.iter() {
        let name: String = k
            .extract()
            .map_err(|_| PyTypeError::new_err("controllers: keys must be str (the names)"))?;
        if !v.is_callable() {
            return Err(PyTypeError::new_err(format!(
                "controllers[{name:?}]: must be a factory (a class or a callable returning the controller)"
            )));
        }
        custom
            .register(Arc::new(PyFactory {
                name,
                factory: v.unbind(),
                scenario: sc.clone_ref(py),
                point,
                failures: failures.clone(),
            }))
            .map_err(|e| PyValueError::new_err(e.to_string()))?;
    }
    Ok(custom)
}
