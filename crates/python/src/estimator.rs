//! `Estimator`: the MLP estimator of the unknown dynamics alone (the EKF
//! of Algorithm III.1 or the UKF of Algorithm III.2, in prediction mode),
//! for system identification from a recorded run, with filterpy's names.
//!
//! It holds the core's own `EkfPredictor` / `UkfPredictor`, configured from
//! a scenario exactly as a `Controller` configures its estimator (the same
//! `P₀`, `Q_ρ`, `R_ε`, UKF `(α, β, κ)`, network size and prior draw of
//! `ẑ₀`), so that fed the data a controller learned from it ends bit for bit
//! where the controller's estimator ends.

use crate::convert::{finite, numbers, shape_error, str_array, vector, wheels};
use crate::errors::{from_config, from_sim_config, guard};
use crate::scenario::Scenario;
use dualctl_core::estimator::UpdateOutcome;
use dualctl_core::math::{NetInput, ParamCov, ParamVec, Vec2, Wheels};
use dualctl_core::{
    EkfPredictor, EstimatorConfig, ParameterEstimator, PredictiveMoments, RangeError, UkfParams,
    UkfPredictor, UpdateStatus,
};
use dualctl_study::config::Plan;
use dualctl_study::ConfigError as StudyConfigError;
use numpy::{PyArray1, PyArray2, PyArrayMethods};
use pyo3::exceptions::{PyRuntimeError, PyTypeError};
use pyo3::prelude::*;
use pyo3::types::PyDict;

/// The two filters, by name.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Kind {
    Ekf,
    Ukf,
}

impl Kind {
    /// The names `Estimator(kind)` accepts (case-insensitive).
    const NAMES: [&'static str; 2] = ["ekf", "ukf"];

    fn parse(s: &str) -> PyResult<Self> {
        match s.to_ascii_lowercase().as_str() {
            "ekf" => Ok(Self::Ekf),
            "ukf" => Ok(Self::Ukf),
            _ => Err(from_config(StudyConfigError {
                key: "kind".into(),
                value: format!("{s:?}"),
                allowed: "one of \"ekf\" (Algorithm III.1, the EKF-* controllers' estimator), \
                          \"ukf\" (Algorithm III.2, the UT-* controllers')"
                    .into(),
            })),
        }
    }

    fn name(self) -> &'static str {
        Self::NAMES[self as usize]
    }
}

/// A predictor of any compiled network size, behind slices (what a
/// front-end without const generics holds). Every method is the core
/// predictor's own; nothing here computes a filter step.
trait AnyEstimator: Send + Sync {
    fn update(&mut self, x: &NetInput, tau: &Wheels, y: &Wheels) -> UpdateOutcome;
    fn predict_only(&mut self);
    fn moments(&mut self, x: &NetInput, q4: &Vec2) -> PredictiveMoments;
    /// `ẑ` (`N` entries).
    fn estimate(&self) -> &[f64];
    /// `P` (`N × N`, column-major).
    fn covariance(&self) -> &[f64];
    /// `trace P`, as the controller's diagnostics compute it.
    fn trace_p(&self) -> f64;
    /// `(ẑ, P)` from slices of the right sizes (checked by the caller).
    fn reset(&mut self, z: &[f64], p: &[f64]);
    fn last_nis(&self) -> Option<f64>;
    fn clone_box(&self) -> Box<dyn AnyEstimator>;
}

/// A core predictor with `N` parameters.
#[derive(Clone)]
struct Fixed<E, const N: usize>(E);

impl<E, const N: usize> AnyEstimator for Fixed<E, N>
where
    E: ParameterEstimator<N> + Clone + Send + Sync + 'static,
{
    fn update(&mut self, x: &NetInput, tau: &Wheels, y: &Wheels) -> UpdateOutcome {
        self.0.update(x, tau, y)
    }
    fn predict_only(&mut self) {
        self.0.predict_only();
    }
    fn moments(&mut self, x: &NetInput, q4: &Vec2) -> PredictiveMoments {
        self.0.moments(x, q4)
    }
    fn estimate(&self) -> &[f64] {
        self.0.estimate().as_slice()
    }
    fn covariance(&self) -> &[f64] {
        self.0.covariance().as_slice()
    }
    fn trace_p(&self) -> f64 {
        self.0.covariance().trace()
    }
    fn reset(&mut self, z: &[f64], p: &[f64]) {
        self.0.reset(
            &ParamVec::<N>::from_column_slice(z),
            &ParamCov::<N>::from_column_slice(p),
        );
    }
    fn last_nis(&self) -> Option<f64> {
        self.0.last_nis()
    }
    fn clone_box(&self) -> Box<dyn AnyEstimator> {
        Box::new(self.clone())
    }
}

/// What a built estimator needs: its filter and settings, and `ẑ₀` (`None`:
/// the prior draw of `seed`, as `DynController::build_seeded` draws it).
struct Build<'a> {
    kind: Kind,
    config: EstimatorConfig,
    ukf: UkfParams,
    plan: &'a Plan,
    z0: Option<&'a [f64]>,
    seed: u64,
}

/// The predictor of `b` with `L` neurons, `N = 5L + 2` parameters.
fn build_sized<const L: usize, const N: usize>(
    b: &Build<'_>,
) -> Result<Box<dyn AnyEstimator>, RangeError> {
    let z0 = match b.z0 {
        Some(z) => ParamVec::<N>::from_column_slice(z),
        None => b.plan.settings.prior_draw::<N>(b.seed),
    };
    Ok(match b.kind {
        Kind::Ekf => Box::new(Fixed::<_, N>(EkfPredictor::<L, N>::new(b.config, z0)?)),
        Kind::Ukf => Box::new(Fixed::<_, N>(UkfPredictor::<L, N>::new(
            b.config, b.ukf, z0,
        )?)),
    })
}

/// The update status names, as the `update` column of `Run.timeseries`
/// writes them: `ran`, or `numerical` for an update refused for numerical
/// reasons (`ẑ` kept, `P ← P + Q_ρ`); `first-step` for the first row of
/// `fit`, which has no `y`.
fn outcome_name(o: &UpdateOutcome) -> &'static str {
    match o {
        UpdateOutcome::Ran(_) => UpdateStatus::Ran.name(),
        UpdateOutcome::Clipped(_) => UpdateStatus::Clipped.name(),
        UpdateOutcome::Gated(_) => UpdateStatus::SkippedGated.name(),
        UpdateOutcome::Refused => UpdateStatus::SkippedNumerical.name(),
    }
}

/// The innovation of an update that used its measurement.
fn innovation(o: &UpdateOutcome) -> Option<Vec2> {
    match o {
        UpdateOutcome::Ran(i) | UpdateOutcome::Clipped(i) => Some(*i),
        UpdateOutcome::Gated(_) | UpdateOutcome::Refused => None,
    }
}

/// `v` (finite entries), or a ValueError naming `what[i]` and what it must be.
fn all_finite(v: &[f64], what: &str, allowed: &str) -> PyResult<()> {
    match v.iter().position(|x| !x.is_finite()) {
        None => Ok(()),
        Some(i) => finite(v[i], &format!("{what}[{i}]"), allowed).map(|_| ()),
    }
}

/// A pair of finite wheel values.
fn finite_wheels(obj: &Bound<'_, PyAny>, what: &str, allowed: &str) -> PyResult<Wheels> {
    let w = wheels(obj, what)?;
    all_finite(w.as_slice(), what, allowed)?;
    Ok(w)
}

/// The rows of a `(K, 2)` array of real numbers (any layout, any real
/// dtype, or nested lists), flattened row by row; the messages name `what`.
fn rows2(obj: &Bound<'_, PyAny>, what: &str) -> PyResult<Vec<f64>> {
    let np = obj.py().import("numpy")?;
    let a = np.call_method1("asarray", (obj,)).map_err(|_| {
        PyTypeError::new_err(format!(
            "{what}: expected shape (K, 2) of real numbers (one row a control instant: right, left)"
        ))
    })?;
    let kind: String = a.getattr("dtype")?.getattr("kind")?.extract()?;
    if !matches!(kind.as_str(), "f" | "i" | "u" | "b") {
        return Err(PyTypeError::new_err(format!(
            "{what}: expected real numbers, got an array of dtype {}",
            a.getattr("dtype")?
        )));
    }
    let shape: Vec<usize> = a.getattr("shape")?.extract()?;
    if shape.len() != 2 || shape[1] != 2 {
        return Err(shape_error(what, "(K, 2)", &shape));
    }
    let c = np
        .call_method1("ascontiguousarray", (a, "float64"))?
        .cast_into::<PyArray2<f64>>()
        .map_err(|e| PyRuntimeError::new_err(e.to_string()))?;
    let ro = c.readonly();
    Ok(ro
        .as_slice()
        .map_err(|e| PyRuntimeError::new_err(format!("{what}: {e}")))?
        .to_vec())
}

/// The first non-finite entry of the `(K, 2)` rows `v`, as a ValueError
/// naming `what[k, j]`.
fn rows_finite(v: &[f64], what: &str, allowed: &str) -> PyResult<()> {
    match v.iter().position(|x| !x.is_finite()) {
        None => Ok(()),
        Some(i) => finite(v[i], &format!("{what}[{}, {}]", i / 2, i % 2), allowed).map(|_| ()),
    }
}

/// The network input `x = (ν_r, ν_l, 1)` of the wheel speeds `nu`.
fn net_input(nu: &Wheels) -> NetInput {
    NetInput::new(nu[0], nu[1], 1.0)
}

/// A 2 × 2 matrix as a numpy array.
fn mat2<'py>(py: Python<'py>, m: &dualctl_core::math::Mat2) -> PyResult<Bound<'py, PyAny>> {
    Ok(
        PyArray1::from_vec(py, vec![m[(0, 0)], m[(0, 1)], m[(1, 0)], m[(1, 1)]])
            .reshape([2, 2])?
            .into_any(),
    )
}

/// Steps of `fit` between two checks of Python's signals (Ctrl-C).
const FIT_CHUNK: usize = 1 << 16;

/// What `fit` records at each row.
struct FitRows {
    innovation: Vec<f64>,
    nis: Vec<f64>,
    trace_p: Vec<f64>,
    update: Vec<&'static str>,
}

/// The estimator of the unknown dynamics alone, for system identification.
///
/// Estimator(kind, scenario=None, z0=None, *, seed=None): kind "ekf"
/// (Algorithm III.1, the estimator of the EKF-* controllers) or "ukf"
/// (Algorithm III.2, the UT-* controllers'); the settings (controller.neurons,
/// p0, q_rho, r_eps, alpha, beta, kappa) from scenario (default
/// Scenario.default()); z0 (shape (N,), N = 5 neurons + 2) default the
/// scenario's prior draw for seed (default simulation.seed), as a
/// Controller's.
///
/// The model (13), in prediction mode: the network input is
/// x = (nu_r, nu_l, 1) (rad/s), the output y_k = nu_k - nu_{k-1}. update(x_prev,
/// tau_prev, y) is one step of a controller's estimator: the measurement
/// update with y_k, the input x_{k-1} and the torque tau_{k-1} applied over
/// the last period, then the time update (P += Q_rho). x and P are
/// filterpy's names of estimate and covariance.
#[pyclass(module = "dualctl._dualctl")]
pub struct Estimator {
    inner: Box<dyn AnyEstimator>,
    kind: Kind,
    neurons: usize,
    config: EstimatorConfig,
    plan: Plan,
    z0: Vec<f64>,
    p0: Vec<f64>,
}

impl Estimator {
    fn n(&self) -> usize {
        self.z0.len()
    }

    /// An `N × N` column-major matrix as a numpy array (row-major copy).
    fn square<'py>(&self, py: Python<'py>, p: &[f64]) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let n = self.n();
        let rows: Vec<f64> = (0..n * n).map(|k| p[(k % n) * n + k / n]).collect();
        PyArray1::from_vec(py, rows).reshape([n, n])
    }

    /// The outcome of `update` / `update_from` as Python returns it.
    fn outcome<'py>(
        py: Python<'py>,
        o: &UpdateOutcome,
    ) -> (&'static str, Option<Bound<'py, PyArray1<f64>>>) {
        (
            outcome_name(o),
            innovation(o).map(|i| PyArray1::from_slice(py, &[i[0], i[1]])),
        )
    }
}

const NU_ALLOWED: &str = "finite (wheel speeds, rad/s)";
const TAU_ALLOWED: &str = "finite (the torque applied over the period, N m)";

#[pymethods]
impl Estimator {
    #[new]
    #[pyo3(signature = (kind, scenario = None, z0 = None, *, seed = None))]
    fn new(
        kind: &str,
        scenario: Option<&Scenario>,
        z0: Option<&Bound<'_, PyAny>>,
        seed: Option<u64>,
    ) -> PyResult<Self> {
        let kind = Kind::parse(kind)?;
        let mut sc = Scenario::of(scenario);
        if let Some(s) = seed {
            sc.simulation.seed = s;
        }
        let plan = sc.build().map_err(from_config)?;
        let neurons = plan.settings.neurons;
        let n = 5 * neurons + 2;
        let z0 = z0.map(|z| vector(z, n, "z0")).transpose()?;
        if let Some(z) = &z0 {
            all_finite(
                z,
                "z0",
                "finite (the initial estimate of the network's weights)",
            )?;
        }
        guard(|| {
            let b = Build {
                kind,
                config: plan.settings.estimator,
                ukf: plan.settings.ukf,
                plan: &plan,
                z0: z0.as_deref(),
                seed: plan.sim().seed,
            };
            let inner = dualctl_sim::with_neurons!(neurons, build_sized(&b))
                .and_then(|r| r)
                .map_err(from_sim_config)?;
            let z0 = inner.estimate().to_vec();
            let p0 = inner.covariance().to_vec();
            Ok(Self {
                inner,
                kind,
                neurons,
                config: plan.settings.estimator,
                plan,
                z0,
                p0,
            })
        })
    }

    /// A step without measurement: z kept, P += Q_rho (and P made exactly
    /// symmetric), as a controller's estimator does on a dropped sample.
    fn predict(&mut self) -> PyResult<()> {
        guard(|| {
            self.inner.predict_only();
            Ok(())
        })
    }

    /// One step of the estimator with the measurement y = nu_k - nu_{k-1}
    /// (rad/s, shape (2,)), the network input x_prev = (nu_r, nu_l, 1) of
    /// the last instant (shape (3,)) and tau_prev, the torque (right, left)
    /// N m applied over the last period: the measurement update, then the
    /// time update. Returns (status, innovation): "ran" and the innovation
    /// y - y_hat (shape (2,)), or "numerical" and None when the update was
    /// refused for numerical reasons (z kept, P += Q_rho), the names of
    /// Run.timeseries' update column.
    fn update<'py>(
        &mut self,
        py: Python<'py>,
        x_prev: &Bound<'py, PyAny>,
        tau_prev: &Bound<'py, PyAny>,
        y: &Bound<'py, PyAny>,
    ) -> PyResult<(&'static str, Option<Bound<'py, PyArray1<f64>>>)> {
        let x = vector(x_prev, 3, "x_prev")?;
        all_finite(
            &x,
            "x_prev",
            "finite (the network input (nu_r, nu_l, 1), rad/s)",
        )?;
        let tau = finite_wheels(tau_prev, "tau_prev", TAU_ALLOWED)?;
        let y = finite_wheels(y, "y", "finite (the output nu_k - nu_{k-1}, rad/s)")?;
        let o = guard(|| {
            Ok(self
                .inner
                .update(&NetInput::new(x[0], x[1], x[2]), &tau, &y))
        })?;
        Ok(Self::outcome(py, &o))
    }

    /// update() with x_prev and y formed from two readings exactly as a
    /// controller forms them: x_prev = (nu_prev_r, nu_prev_l, 1),
    /// y = nu - nu_prev (rad/s, shape (2,) each); tau_prev the torque
    /// applied between them (N m).
    fn update_from<'py>(
        &mut self,
        py: Python<'py>,
        nu_prev: &Bound<'py, PyAny>,
        nu: &Bound<'py, PyAny>,
        tau_prev: &Bound<'py, PyAny>,
    ) -> PyResult<(&'static str, Option<Bound<'py, PyArray1<f64>>>)> {
        let nu_prev = finite_wheels(nu_prev, "nu_prev", NU_ALLOWED)?;
        let nu = finite_wheels(nu, "nu", NU_ALLOWED)?;
        let tau = finite_wheels(tau_prev, "tau_prev", TAU_ALLOWED)?;
        let o = guard(|| {
            Ok(self
                .inner
                .update(&net_input(&nu_prev), &tau, &(nu - nu_prev)))
        })?;
        Ok(Self::outcome(py, &o))
    }

    /// The moments of the prediction of y_{k+1} at the network input
    /// x = (nu_r, nu_l, 1) (shape (3,)) for the weight Q4 = diag(q4)
    /// (shape (2,), finite): Lemma III.2 / Definition III.9 (EKF), Lemma
    /// III.4 / (26) (UKF). A dict: f_hat (2,) and g_hat (2, 2), the mean
    /// E{y} = f_hat + g_hat tau for a torque tau; n_gg (2, 2) and n_gf (2,),
    /// tr(Q4 Cov{y}) = tau' n_gg tau + 2 n_gf' tau + const; exact (False
    /// when P could not be factorised and only the mean was used).
    fn moments<'py>(
        &mut self,
        py: Python<'py>,
        x: &Bound<'py, PyAny>,
        q4: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let x = vector(x, 3, "x")?;
        all_finite(&x, "x", "finite (the network input (nu_r, nu_l, 1), rad/s)")?;
        let q4 = finite_wheels(q4, "q4", "finite (the diagonal of Q4)")?;
        let m = guard(|| Ok(self.inner.moments(&NetInput::new(x[0], x[1], x[2]), &q4)))?;
        let d = PyDict::new(py);
        d.set_item("f_hat", PyArray1::from_slice(py, m.f_hat.as_slice()))?;
        d.set_item("g_hat", mat2(py, &m.g_hat)?)?;
        d.set_item("n_gg", mat2(py, &m.n_gg)?)?;
        d.set_item("n_gf", PyArray1::from_slice(py, m.n_gf.as_slice()))?;
        d.set_item("exact", m.exact)?;
        Ok(d)
    }

    /// Runs the estimator over a recorded run: nu, the measured wheel
    /// speeds (rad/s), and tau, the torque applied from each instant to the
    /// next (N m), shape (K, 2) each, one row a control instant (e.g.
    /// Run.timeseries' nu_r_meas, nu_l_meas and tau_r, tau_l columns). Row k
    /// >= 1 is update_from(nu[k-1], nu[k], tau[k-1]), as a controller steps
    /// (the last row of tau is not used). Returns a dict of arrays aligned
    /// with the rows, row 0 (no y) NaN and "first-step": innovation (K, 2),
    /// nis (K,), trace_p (K,) (trace P after the row), update (K,) (str,
    /// the names of Run.timeseries' update column). The GIL is released;
    /// Ctrl-C stops it with the estimator unchanged.
    fn fit<'py>(
        &mut self,
        py: Python<'py>,
        nu: &Bound<'py, PyAny>,
        tau: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let nu = rows2(nu, "nu")?;
        let tau_rows = rows2(tau, "tau")?;
        let k = nu.len() / 2;
        if tau_rows.len() != nu.len() {
            return Err(shape_error(
                "tau",
                &format!("({k}, 2) (the rows of nu)"),
                &[tau_rows.len() / 2, 2],
            ));
        }
        rows_finite(
            &nu,
            "nu",
            "finite (measured wheel speeds, rad/s; a dropped sample is not supported)",
        )?;
        rows_finite(&tau_rows, "tau", TAU_ALLOWED)?;
        let mut work = self.inner.clone_box();
        let mut rows = FitRows {
            innovation: vec![f64::NAN; 2 * k],
            nis: vec![f64::NAN; k],
            trace_p: vec![f64::NAN; k],
            update: Vec::with_capacity(k),
        };
        if k > 0 {
            rows.trace_p[0] = work.trace_p();
            rows.update.push(UpdateStatus::FirstStep.name());
        }
        let wheel = |v: &[f64], i: usize| Wheels::new(v[2 * i], v[2 * i + 1]);
        let mut next = 1;
        while next < k {
            let end = (next + FIT_CHUNK).min(k);
            let (w, r) = (&mut work, &mut rows);
            let (nu, tau_rows) = (&nu, &tau_rows);
            py.detach(move || {
                guard(|| {
                    for i in next..end {
                        let (prev, now) = (wheel(nu, i - 1), wheel(nu, i));
                        let o = w.update(&net_input(&prev), &wheel(tau_rows, i - 1), &(now - prev));
                        if let Some(inn) = innovation(&o) {
                            r.innovation[2 * i] = inn[0];
                            r.innovation[2 * i + 1] = inn[1];
                        }
                        r.nis[i] = w.last_nis().unwrap_or(f64::NAN);
                        r.trace_p[i] = w.trace_p();
                        r.update.push(outcome_name(&o));
                    }
                    Ok(())
                })
            })?;
            py.check_signals()?;
            next = end;
        }
        self.inner = work;
        let d = PyDict::new(py);
        d.set_item(
            "innovation",
            PyArray1::from_vec(py, rows.innovation).reshape([k, 2])?,
        )?;
        d.set_item("nis", PyArray1::from_vec(py, rows.nis))?;
        d.set_item("trace_p", PyArray1::from_vec(py, rows.trace_p))?;
        d.set_item("update", str_array(py, &rows.update)?)?;
        Ok(d)
    }

    /// Replaces (z, P) (default: the initial z_0 and P_0 = p0 I); shapes
    /// (N,) and (N, N), finite.
    #[pyo3(signature = (z = None, P = None))]
    #[allow(non_snake_case)]
    fn reset(
        &mut self,
        z: Option<&Bound<'_, PyAny>>,
        P: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<()> {
        let n = self.n();
        let z = match z {
            Some(z) => numbers(z, Some(n), "z")?,
            None => self.z0.clone(),
        };
        all_finite(&z, "z", "finite")?;
        let p = match P {
            Some(p) => crate::convert::matrix(p, n, "P")?,
            None => self.p0.clone(),
        };
        // Column-major: entry i is P[i % n, i / n].
        if let Some(i) = p.iter().position(|v| !v.is_finite()) {
            finite(p[i], &format!("P[{}, {}]", i % n, i / n), "finite")?;
        }
        guard(|| {
            self.inner.reset(&z, &p);
            Ok(())
        })
    }

    /// The parameter estimate z_hat (shape (N,), a copy).
    #[getter]
    fn estimate<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, self.inner.estimate())
    }

    /// Its covariance P (shape (N, N), a copy).
    #[getter]
    fn covariance<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        self.square(py, self.inner.covariance())
    }

    /// filterpy's name of `estimate` (read-only; a copy).
    #[getter]
    fn x<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        self.estimate(py)
    }

    /// filterpy's name of `covariance` (read-only; a copy).
    #[getter(P)]
    fn p_alias<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        self.covariance(py)
    }

    /// The process noise Q_rho = q_rho I (shape (N, N), filterpy's Q; a copy).
    #[getter(Q)]
    fn q_matrix<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let n = self.n();
        let q: Vec<f64> = (0..n * n)
            .map(|k| {
                if k % (n + 1) == 0 {
                    self.config.q_rho
                } else {
                    0.0
                }
            })
            .collect();
        self.square(py, &q)
    }

    /// The measurement noise R_eps = r_eps I (shape (2, 2), filterpy's R; a copy).
    #[getter(R)]
    fn r_matrix<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let r = self.config.r_eps;
        mat2(py, &dualctl_core::math::Mat2::new(r, 0.0, 0.0, r))
    }

    /// The normalised innovation squared i' S^-1 i of the last update
    /// (None before the first, or when S was not positive definite).
    #[getter]
    fn nis(&self) -> Option<f64> {
        self.inner.last_nis()
    }

    /// "ekf" or "ukf".
    #[getter]
    fn kind(&self) -> &'static str {
        self.kind.name()
    }

    /// Hidden neurons L.
    #[getter]
    fn neurons(&self) -> usize {
        self.neurons
    }

    /// The number of parameters N = 5 L + 2.
    #[getter]
    fn dim(&self) -> usize {
        self.n()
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
            "Estimator({:?}, neurons={}, dim={})",
            self.kind.name(),
            self.neurons,
            self.n()
        )
    }
}
