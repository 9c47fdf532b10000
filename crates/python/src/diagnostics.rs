//! `Diagnostics`: what one control step did, the core's
//! [`StepDiagnostics`] read-only.

use crate::convert::{json_to_py, py_opt};
use dualctl_core::StepDiagnostics;
use numpy::PyArray1;
use pyo3::prelude::*;

/// What one control step did (read-only; the core's StepDiagnostics).
#[pyclass(module = "dualctl._dualctl", frozen)]
pub struct Diagnostics {
    pub(crate) d: StepDiagnostics,
}

pymethods_with_getters! {
    impl Diagnostics {
        getters(d) {
            /// Normalised innovation squared of this step's update attempt.
            nis: Option<f64>,
            /// The NIS gate in force.
            nis_gate: Option<f64>,
            /// trace(P_{k+1}) of an adaptive controller.
            trace_p: Option<f64>,
            /// Smallest Cholesky pivot of P (UKF).
            p_min_pivot: Option<f64>,
            /// Condition number of the law's 2x2 matrix.
            gain_condition: Option<f64>,
            /// The measurement was rejected and replaced by a prediction.
            measurement_fault: bool,
            /// The law's 2x2 system was singular (minimum-norm solution used).
            law_singular: bool,
            /// The torque came out non-finite and was replaced by zero.
            torque_fault: bool,
            /// The gain estimate was not positive definite.
            gain_suspect: bool,
            /// The covariance was bounded or repaired this step.
            covariance_bounded: bool,
            /// The torque was saturated to the limit.
            saturated: bool,
            /// The sample time was bad.
            timing_fault: bool,
            /// The controller re-anchored on a new clock.
            resynced: bool,
            /// The held torque passed the hold timeout (zero torque).
            hold_expired: bool,
            /// No trusted sample for `blind_stop` (zero torque).
            blind_stop: bool,
            /// The gradual-change detector alarmed (the plant has likely changed).
            plant_change: bool,
            /// The pose reading was rejected.
            pose_rejected: bool,
            /// The estimate left its sane bounds and was reset to the prior.
            estimate_reset: bool,
        }

        /// The estimator's update status (the `update` column of timeseries.csv).
        #[getter]
        fn update(&self) -> &'static str {
            self.d.update.name()
        }
        /// The innovation y_k - yhat_k (rad/s), shape (2,).
        #[getter]
        fn innovation<'py>(&self, py: Python<'py>) -> Option<Bound<'py, PyArray1<f64>>> {
            self.d
                .innovation
                .map(|i| PyArray1::from_slice(py, &[i[0], i[1]]))
        }
        /// The cumulative fault counters (the core's FaultCounters fields).
        #[getter]
        fn counters<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
            json_to_py(py, &self.d.counters)
        }
        /// Every field as a dict.
        fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
            json_to_py(py, &self.d)
        }
        fn __repr__(&self) -> String {
            format!(
                "Diagnostics(update={:?}, nis={}, trace_p={})",
                self.d.update.name(),
                py_opt(self.d.nis),
                py_opt(self.d.trace_p)
            )
        }
    }
}
