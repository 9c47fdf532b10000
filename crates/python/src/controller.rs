//! `Controller`: one of the paper's eight controllers for a loop written
//! in Python, and `_time_steps`, the Rust-only time of its step (for
//! crates/bench/python). Both step exactly as [`step_input`] says.

use crate::built::{build, prior_estimate};
use crate::convert::{json_to_py, matrix, named, pose, reference_rows, vector, wheels};
use crate::diagnostics::Diagnostics;
use crate::errors::{from_config, from_sim_config, guard};
use crate::scenario::Scenario;
use dualctl_core::math::{Pose, Wheels};
use dualctl_core::{Controller as _, Measurement, RefSample, ReferenceTrajectory, StepInput};
use dualctl_sim::{ControllerKind, DynController, SafetyPreset};
use dualctl_study::config::Plan;
use numpy::{PyArray1, PyArray2};
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;

/// The scenario's reference at t and t + T (T the control period).
fn scenario_reference(plan: &Plan, t: f64) -> (RefSample, RefSample) {
    (
        plan.trajectory.sample(t),
        plan.trajectory.sample(t + plan.settings.period),
    )
}

/// The input of one step: `measurement`, the reference now and next, the
/// torque applied over the last period.
fn step_input(
    measurement: Measurement,
    (now, next): (RefSample, RefSample),
    applied_torque: Option<Wheels>,
) -> StepInput {
    StepInput {
        measurement,
        reference_now: now,
        reference_next: next,
        applied_torque,
    }
}

/// One of the paper's eight controllers, for a loop you write yourself.
///
/// Controller(kind, scenario=None, safety=None, seed=None): kind one of
/// KINDS; settings, period and reference trajectory from scenario
/// (default Scenario.default()); safety ("paper" or "robust") overrides
/// controller.safety (default "paper"); the initial estimate is the prior
/// draw of seed (default simulation.seed), as in simulate.
///
/// step(t, pose, nu_measured, reference=None) -> (torque, Diagnostics):
/// t in s, pose (x m, y m, phi rad), nu_measured (right, left) rad/s;
/// returns the torque (tau_r, tau_l) N m to hold until the next step.
#[pyclass(module = "dualctl._dualctl")]
pub struct Controller {
    inner: DynController,
    kind: ControllerKind,
    plan: Plan,
    z0: Vec<f64>,
    p0: Vec<f64>,
    last_torque: Option<Wheels>,
}

#[pymethods]
impl Controller {
    #[new]
    #[pyo3(signature = (kind, scenario = None, safety = None, seed = None))]
    fn new(
        kind: &str,
        scenario: Option<&Scenario>,
        safety: Option<&str>,
        seed: Option<u64>,
    ) -> PyResult<Self> {
        let kind: ControllerKind = named(kind)?;
        let mut sc = Scenario::of(scenario);
        if let Some(s) = safety {
            sc.controller.safety = named::<SafetyPreset>(s)?;
        }
        if let Some(s) = seed {
            sc.simulation.seed = s;
        }
        guard(|| {
            let plan = sc.build().map_err(from_config)?;
            let inner = build(kind, &plan, plan.sim().seed)?;
            let (z0, p0) = prior_estimate(&inner);
            Ok(Self {
                inner,
                kind,
                plan,
                z0,
                p0,
                last_torque: None,
            })
        })
    }

    /// One control step at time t (s). pose: measured (x m, y m, phi rad);
    /// nu_measured: measured wheel speeds (right, left) rad/s (NaN: no
    /// sample). reference: None samples the scenario's trajectory at t and
    /// t + T, else shape (2, 5): rows t and t + T, columns x_r, y_r, phi_r,
    /// v_r, omega_r. applied_torque: the torque really applied over the
    /// last period (N m; default: the last torque returned). y: a direct
    /// output measurement nu_k - nu_{k-1} (rad/s). Returns the torque
    /// (tau_r, tau_l) N m, shape (2,), always finite, and the Diagnostics.
    #[pyo3(signature = (t, pose, nu_measured, reference = None, *, applied_torque = None, y = None))]
    #[allow(clippy::too_many_arguments)]
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        t: f64,
        pose: &Bound<'py, PyAny>,
        nu_measured: &Bound<'py, PyAny>,
        reference: Option<&Bound<'py, PyAny>>,
        applied_torque: Option<&Bound<'py, PyAny>>,
        y: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<(Bound<'py, PyArray1<f64>>, Diagnostics)> {
        let p = self::pose(pose, "pose")?;
        let nu = wheels(nu_measured, "nu_measured")?;
        let reference = match reference {
            None => {
                // The scenario's reference is known over its run (sampling far
                // beyond it integrates the trajectory up to t); a clock in
                // other units (ms, epoch seconds) is an error, not a hang.
                let end = self.plan.sim().duration + self.plan.settings.period;
                let slack = 1e-9 * end.max(1.0);
                if !(t.is_finite() && t <= end + slack) {
                    return Err(PyValueError::new_err(format!(
                        "t = {}: must be a finite time <= {end} s (the scenario's run) to sample the scenario's reference; pass reference= beyond it",
                        dualctl_study::config::show_number(t)
                    )));
                }
                scenario_reference(&self.plan, t)
            }
            Some(r) => reference_rows(r)?,
        };
        let applied = match applied_torque {
            Some(a) => Some(wheels(a, "applied_torque")?),
            None => self.last_torque,
        };
        let y = y.map(|v| wheels(v, "y")).transpose()?;
        let input = step_input(Measurement { pose: p, nu, y }, reference, applied);
        let out = guard(|| Ok(self.inner.step_at(t, &input)))?;
        self.last_torque = Some(out.torque);
        Ok((
            PyArray1::from_slice(py, &[out.torque[0], out.torque[1]]),
            Diagnostics { d: out.diagnostics },
        ))
    }

    /// Resets the estimate of an adaptive controller to (z, P) (default:
    /// its initial z_0 and P_0); False for NTNA and PTNA.
    #[pyo3(signature = (z = None, P = None))]
    #[allow(non_snake_case)]
    fn reset_estimate(
        &mut self,
        z: Option<&Bound<'_, PyAny>>,
        P: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<bool> {
        if self.z0.is_empty() {
            return Ok(false);
        }
        let n = self.z0.len();
        let z = match z {
            Some(z) => vector(z, n, "z")?,
            None => self.z0.clone(),
        };
        let p = match P {
            Some(p) => matrix(p, n, "P")?,
            None => self.p0.clone(),
        };
        if let Some(bad) = z.iter().chain(p.iter()).find(|v| !v.is_finite()) {
            return Err(PyValueError::new_err(format!(
                "reset_estimate: {bad} is not finite (z and P must be finite)"
            )));
        }
        guard(|| self.inner.reset_estimate(&z, &p).map_err(from_sim_config))
    }

    /// Forgets all history (back to the state before the first step).
    fn reset(&mut self) {
        self.inner.reset();
        self.last_torque = None;
    }

    /// The parameter estimate z (shape (N,), a copy); None for NTNA/PTNA.
    #[getter]
    fn estimate<'py>(&self, py: Python<'py>) -> Option<Bound<'py, PyArray1<f64>>> {
        self.inner
            .estimate()
            .map(|(z, _)| PyArray1::from_slice(py, z))
    }

    /// The covariance P (shape (N, N), a copy); None for NTNA/PTNA.
    #[getter]
    fn covariance<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyArray2<f64>>>> {
        let Some((z, p)) = self.inner.estimate() else {
            return Ok(None);
        };
        let n = z.len();
        // Column-major N x N; P is symmetric but copy it exactly.
        let rows: Vec<Vec<f64>> = (0..n)
            .map(|i| (0..n).map(|j| p[j * n + i]).collect())
            .collect();
        PyArray2::from_vec2(py, &rows)
            .map(Some)
            .map_err(|e| PyRuntimeError::new_err(e.to_string()))
    }

    /// The estimate z as filterpy names it: an alias of `estimate`
    /// (read-only; a copy, None for NTNA/PTNA).
    #[getter]
    fn x<'py>(&self, py: Python<'py>) -> Option<Bound<'py, PyArray1<f64>>> {
        self.estimate(py)
    }

    /// The covariance P as filterpy names it: an alias of `covariance`
    /// (read-only; a copy, None for NTNA/PTNA).
    #[getter(P)]
    fn p_alias<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyArray2<f64>>>> {
        self.covariance(py)
    }

    /// The kind's name ("ut-dua").
    #[getter]
    fn kind(&self) -> &'static str {
        self.kind.name()
    }
    /// The paper's name ("UT-DUA").
    #[getter]
    fn label(&self) -> &'static str {
        self.kind.label()
    }
    /// The control period T (s).
    #[getter]
    fn period(&self) -> f64 {
        self.plan.settings.period
    }
    /// Hidden neurons L.
    #[getter]
    fn neurons(&self) -> usize {
        self.inner.neurons()
    }
    /// The cumulative fault counters.
    #[getter]
    fn counters<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        json_to_py(py, self.inner.counters())
    }
    /// The scenario it was built from.
    #[getter]
    fn scenario(&self) -> Scenario {
        Scenario {
            inner: self.plan.scenario.clone(),
        }
    }
    fn __repr__(&self) -> String {
        format!(
            "Controller({:?}, neurons={}, period={})",
            self.kind.name(),
            self.inner.neurons(),
            self.period()
        )
    }
}

/// For crates/bench/python: the Rust-only time of `Controller.step` (s per call,
/// the median over `repeats` passes) on `inputs`, shape (n, 6): rows
/// [t, x, y, phi, nu_r, nu_l], each pass a fresh controller of `kind`
/// (built outside the timing), the reference sampled from the scenario and
/// the last torque taken as applied, exactly as `Controller.step` does.
#[pyfunction]
#[pyo3(signature = (kind, inputs, repeats = 5, scenario = None))]
pub(crate) fn _time_steps(
    py: Python<'_>,
    kind: &str,
    inputs: &Bound<'_, PyAny>,
    repeats: usize,
    scenario: Option<&Scenario>,
) -> PyResult<f64> {
    let kind: ControllerKind = named(kind)?;
    let plan = Scenario::of(scenario).build().map_err(from_config)?;
    let rows: Vec<Vec<f64>> = py
        .import("numpy")?
        .call_method1("asarray", (inputs, "float64"))?
        .call_method0("tolist")?
        .extract()
        .map_err(|_| PyValueError::new_err("inputs: expected shape (n, 6) of real numbers"))?;
    if let Some(r) = rows.iter().find(|r| r.len() != 6) {
        return Err(crate::convert::shape_error(
            "inputs",
            "(n, 6)",
            &[rows.len(), r.len()],
        ));
    }
    if rows.is_empty() {
        return Err(crate::convert::shape_error("inputs", "(n, 6)", &[0]));
    }
    let mut times = Vec::with_capacity(repeats.max(1));
    for _ in 0..repeats.max(1) {
        let mut c = build(kind, &plan, plan.sim().seed)?;
        let t = py.detach(|| {
            let started = std::time::Instant::now();
            let mut last: Option<Wheels> = None;
            for r in &rows {
                let measurement = Measurement {
                    pose: Pose::new(r[1], r[2], r[3]),
                    nu: Wheels::new(r[4], r[5]),
                    y: None,
                };
                let input = step_input(measurement, scenario_reference(&plan, r[0]), last);
                let out = c.step_at(r[0], &input);
                last = Some(std::hint::black_box(out).torque);
            }
            started.elapsed().as_secs_f64() / rows.len() as f64
        });
        times.push(t);
    }
    times.sort_by(f64::total_cmp);
    Ok(times[times.len() / 2])
}
