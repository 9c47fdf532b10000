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
//! `dualctl_study` (the same [`Scenario`] keys, ranges and messages as the
//! CLI); every run is `dualctl_study`'s or `dualctl_sim`'s. It keeps no
//! second copy of a key, a range, a message or a column name. No Rust
//! panic crosses into Python: every entry point runs under `guard` (a panic becomes a `RuntimeError`).
#![deny(missing_docs)]

mod memory;

use dualctl_core::math::{Pose, Wheels};
use dualctl_core::{
    Controller as _, Measurement, RefSample, ReferenceTrajectory, Robot as CoreRobot, RobotParams,
    StepDiagnostics, StepInput,
};
use dualctl_sim::plant::{Integrator, PlantState};
use dualctl_sim::run::InitialSpeed;
use dualctl_sim::{ControllerKind, DynController, Fault, SafetyPreset};
use dualctl_study::config::{check_threads, parse_fault, FileError, Plan};
use dualctl_study::write::{
    timeseries_values, Cell, ColumnKind, TIMESERIES_HEADER, TIMESERIES_KINDS,
};
use dualctl_study::{ConfigError as StudyConfigError, Scenario as StudyScenario, StudyError};
use numpy::{
    PyArray1, PyArray2, PyArrayDescrMethods, PyArrayMethods, PyUntypedArray, PyUntypedArrayMethods,
};
use pyo3::create_exception;
use pyo3::exceptions::{PyOSError, PyRuntimeError, PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyFloat, PyInt, PyList, PyString, PyTuple};
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::time::Duration;

create_exception!(
    _dualctl,
    ConfigError,
    PyValueError,
    "A rejected setting, with the study layer's message (attributes key, value, allowed, file)."
);

/// Runs `f`, turning a Rust panic (a bug) into a `RuntimeError` so that it
/// never crosses into Python as a `PanicException`.
fn guard<T>(f: impl FnOnce() -> PyResult<T>) -> PyResult<T> {
    match catch_unwind(AssertUnwindSafe(f)) {
        Ok(r) => r,
        Err(p) => {
            let what = p
                .downcast_ref::<&str>()
                .map(|s| (*s).to_string())
                .or_else(|| p.downcast_ref::<String>().cloned())
                .unwrap_or_else(|| "unknown".into());
            Err(PyRuntimeError::new_err(format!(
                "internal error in dualctl (please report): {what}"
            )))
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

fn from_config(e: StudyConfigError) -> PyErr {
    config_error(e.to_string(), Some(&e), None)
}

fn from_core_config(e: dualctl_core::RangeError) -> PyErr {
    from_config(StudyConfigError::from_core("robot", e))
}

fn from_file(e: FileError) -> PyErr {
    config_error(e.to_string(), e.config.as_deref(), Some(&e.path))
}

fn from_study(e: StudyError) -> PyErr {
    match e {
        StudyError::Config(c) => from_config(c),
        e @ StudyError::Parse { .. } => {
            let path = match &e {
                StudyError::Parse { path, .. } => path.clone(),
                _ => PathBuf::new(),
            };
            config_error(e.to_string(), None, Some(&path))
        }
        e @ StudyError::Io { .. } => PyOSError::new_err(e.to_string()),
        e if e.is_input() => PyValueError::new_err(e.to_string()),
        e => PyRuntimeError::new_err(e.to_string()),
    }
}

fn from_sim_config(e: dualctl_core::RangeError) -> PyErr {
    from_study(StudyError::from(e))
}

/// A name of an option enum (case-insensitive), as the CLI parses it.
fn named<T: std::str::FromStr<Err = dualctl_sim::names::UnknownName>>(s: &str) -> PyResult<T> {
    s.parse()
        .map_err(|e: dualctl_sim::names::UnknownName| PyValueError::new_err(e.to_string()))
}

/// `n` real numbers from a numpy array or a sequence; `what` names them.
fn reals(obj: &Bound<'_, PyAny>, n: usize, what: &str) -> PyResult<[f64; 3]> {
    let mut out = [0.0; 3];
    if let Ok(a) = obj.cast::<PyArray1<f64>>() {
        let a = if a.readonly().as_slice().is_ok() {
            a.clone()
        } else {
            // A strided view (a[::2]), a reversed or a misaligned array:
            // read through a fresh (contiguous, aligned) copy.
            let kw = PyDict::new(obj.py());
            kw.set_item("copy", true)?;
            kw.set_item("order", "C")?;
            obj.py()
                .import("numpy")?
                .getattr("array")?
                .call((obj, "float64"), Some(&kw))?
                .cast_into::<PyArray1<f64>>()?
        };
        let ro = a.readonly();
        let s = ro
            .as_slice()
            .map_err(|e| PyValueError::new_err(format!("{what}: {e}")))?;
        return fill(&mut out, s, n, what);
    }
    if let Ok(a) = obj.cast::<PyUntypedArray>() {
        let kind = a.dtype().kind();
        if !matches!(kind, b'f' | b'i' | b'u' | b'b') {
            return Err(PyTypeError::new_err(format!(
                "{what}: expected real numbers, got an array of dtype {}",
                a.dtype()
            )));
        }
        if a.shape() != [n] {
            return Err(PyValueError::new_err(format!(
                "{what}: expected shape ({n},), got shape {}",
                shape_text(a.shape())
            )));
        }
        let f = obj.call_method1("astype", ("float64",))?;
        return reals(&f, n, what);
    }
    if obj.is_instance_of::<PyString>() {
        return Err(PyTypeError::new_err(format!(
            "{what}: expected {n} real numbers, got a str"
        )));
    }
    let v: Vec<f64> = obj.extract().map_err(|_| {
        PyTypeError::new_err(format!(
            "{what}: expected {n} real numbers, got {}",
            obj.get_type()
                .name()
                .map(|s| s.to_string())
                .unwrap_or_else(|_| "?".into())
        ))
    })?;
    if v.len() != n {
        return Err(PyValueError::new_err(format!(
            "{what}: expected {n} values, got {}",
            v.len()
        )));
    }
    out[..n].copy_from_slice(&v);
    Ok(out)
}

/// A shape as Python writes it: `(3,)`, `(2, 5)`.
fn shape_text(shape: &[usize]) -> String {
    match shape {
        [n] => format!("({n},)"),
        _ => format!(
            "({})",
            shape
                .iter()
                .map(ToString::to_string)
                .collect::<Vec<_>>()
                .join(", ")
        ),
    }
}

/// `s` (shape (n,)) into `out`, or a ValueError naming the shape.
fn fill(out: &mut [f64; 3], s: &[f64], n: usize, what: &str) -> PyResult<[f64; 3]> {
    if s.len() != n {
        return Err(PyValueError::new_err(format!(
            "{what}: expected shape ({n},), got shape ({},)",
            s.len()
        )));
    }
    out[..n].copy_from_slice(s);
    Ok(*out)
}

fn wheels(obj: &Bound<'_, PyAny>, what: &str) -> PyResult<Wheels> {
    let v = reals(obj, 2, what)?;
    Ok(Wheels::new(v[0], v[1]))
}

fn pose(obj: &Bound<'_, PyAny>, what: &str) -> PyResult<Pose> {
    let v = reals(obj, 3, what)?;
    Ok(Pose::new(v[0], v[1], v[2]))
}

/// A finite number, or a `ValueError` naming it and its range.
fn finite(v: f64, what: &str, allowed: &str) -> PyResult<f64> {
    if v.is_finite() {
        Ok(v)
    } else {
        Err(PyValueError::new_err(format!(
            "{what} = {v}: must be {allowed}"
        )))
    }
}

/// A Python value as a TOML value (dict, list, bool, int, float, str).
fn to_toml(obj: &Bound<'_, PyAny>, key: &str) -> PyResult<toml::Value> {
    if obj.is_instance_of::<PyBool>() {
        return Ok(toml::Value::Boolean(obj.extract()?));
    }
    if obj.is_instance_of::<PyInt>() {
        if let Ok(i) = obj.extract::<i64>() {
            return Ok(toml::Value::Integer(i));
        }
        // Above i64::MAX: the key's own range (a seed's is 2^63 - 1).
        let e = match obj.extract::<u64>() {
            Ok(u) => dualctl_study::config::integer_value(key, u).err(),
            Err(_) => None,
        };
        return Err(from_config(e.unwrap_or_else(|| StudyConfigError {
            key: key.into(),
            value: obj.to_string(),
            allowed: if key.ends_with("seed") {
                dualctl_study::config::SEED_ALLOWED.into()
            } else {
                "an integer that fits in 64 bits".into()
            },
        })));
    }
    if obj.is_instance_of::<PyFloat>() {
        return Ok(toml::Value::Float(obj.extract()?));
    }
    if let Ok(s) = obj.cast::<PyString>() {
        return Ok(toml::Value::String(s.extract::<String>()?));
    }
    if let Ok(d) = obj.cast::<PyDict>() {
        let mut t = toml::map::Map::new();
        for (k, v) in d.iter() {
            let k: String = k
                .extract()
                .map_err(|_| PyTypeError::new_err(format!("{key}: keys must be str")))?;
            let sub = if key.is_empty() {
                k.clone()
            } else {
                format!("{key}.{k}")
            };
            t.insert(k, to_toml(&v, &sub)?);
        }
        return Ok(toml::Value::Table(t));
    }
    if let Ok(a) = obj.cast::<PyUntypedArray>() {
        let l = a.call_method0("tolist")?;
        return to_toml(&l, key);
    }
    if obj.is_instance_of::<PyList>() || obj.is_instance_of::<PyTuple>() {
        let items: Vec<Bound<'_, PyAny>> = obj.extract()?;
        return items
            .iter()
            .enumerate()
            .map(|(i, v)| to_toml(v, &format!("{key}[{i}]")))
            .collect::<PyResult<Vec<_>>>()
            .map(toml::Value::Array);
    }
    // numpy integer scalars (np.int64(5)) are integers, as an int is.
    if obj.hasattr("__index__")? {
        if let Ok(i) = obj.extract::<i64>() {
            return Ok(toml::Value::Integer(i));
        }
    }
    // numpy float scalars and other numbers.
    if let Ok(f) = obj.extract::<f64>() {
        return Ok(toml::Value::Float(f));
    }
    Err(PyTypeError::new_err(format!(
        "{key}: a {} is not a scenario value (bool, int, float, str, list or dict)",
        obj.get_type()
            .name()
            .map(|s| s.to_string())
            .unwrap_or_default()
    )))
}

/// A JSON value as a Python object (via `json.loads`, exact for floats).
fn json_to_py<'py>(py: Python<'py>, v: &impl serde::Serialize) -> PyResult<Bound<'py, PyAny>> {
    let text = serde_json::to_string(v).map_err(|e| PyRuntimeError::new_err(e.to_string()))?;
    py.import("json")?.call_method1("loads", (text,))
}

// ---------------------------------------------------------------- Scenario

/// A scenario: every setting of a study (the TOML schema of `dualctl
/// scenario default`), validated with the same ranges and messages as the
/// CLI. Immutable: `with_values` returns a new scenario.
#[pyclass(module = "dualctl._dualctl", frozen, eq)]
#[derive(Clone, PartialEq)]
pub struct Scenario {
    inner: StudyScenario,
}

impl Scenario {
    fn plan(&self) -> PyResult<Plan> {
        self.inner.build().map_err(from_config)
    }

    fn of(s: Option<&Scenario>) -> StudyScenario {
        s.map(|s| s.inner.clone()).unwrap_or_default()
    }
}

fn validated(sc: StudyScenario) -> PyResult<Scenario> {
    sc.validate().map_err(from_config)?;
    Ok(Scenario { inner: sc })
}

#[pymethods]
impl Scenario {
    /// The built-in defaults (Section IV-A of the paper).
    #[staticmethod]
    fn default() -> Self {
        Self {
            inner: StudyScenario::default(),
        }
    }

    /// The calibrated reading of the paper's simulation
    /// (examples/scenarios/paper-calibrated.toml).
    #[staticmethod]
    fn paper_calibrated() -> Self {
        Self {
            inner: StudyScenario::paper_calibrated(),
        }
    }

    /// Reads and validates a scenario file; ConfigError names the file,
    /// line, column, key and allowed range (the CLI's message).
    #[staticmethod]
    fn from_toml(path: PathBuf) -> PyResult<Self> {
        let text = dualctl_study::read::read_text(
            &path,
            dualctl_study::read::SETTINGS_CAP,
            "scenario file",
        )
        .map_err(|e| PyOSError::new_err(format!("cannot read scenario: {e}")))?;
        guard(|| {
            StudyScenario::from_file_text(&path, &text)
                .map(|inner| Self { inner })
                .map_err(from_file)
        })
    }

    /// Parses and validates TOML text; errors name `name` as the file.
    #[staticmethod]
    #[pyo3(signature = (text, name = "<string>"))]
    fn from_toml_str(text: &str, name: &str) -> PyResult<Self> {
        guard(|| {
            StudyScenario::from_file_text(Path::new(name), text)
                .map(|inner| Self { inner })
                .map_err(from_file)
        })
    }

    /// A scenario from a nested dict shaped like the TOML file; missing keys
    /// take their defaults, unknown keys are errors.
    #[staticmethod]
    fn from_dict(d: &Bound<'_, PyDict>) -> PyResult<Self> {
        let v = to_toml(d.as_any(), "")?;
        // Through the TOML text, so that the messages are a file's.
        let text = toml::to_string(&v).map_err(|e| PyValueError::new_err(e.to_string()))?;
        guard(|| {
            StudyScenario::from_file_text(Path::new("<dict>"), &text)
                .map(|inner| Self { inner })
                .map_err(from_file)
        })
    }

    /// This scenario with keys set by path ({"trajectory.v0": 1.0}),
    /// validated; unknown keys and values out of range raise ConfigError
    /// naming the key and range.
    fn with_values(&self, values: &Bound<'_, PyDict>) -> PyResult<Self> {
        let mut pairs: Vec<(String, toml::Value)> = Vec::new();
        for (k, v) in values.iter() {
            let k: String = k
                .extract()
                .map_err(|_| PyTypeError::new_err("with_values: keys must be str"))?;
            let tv = to_toml(&v, &k)?;
            pairs.push((k, tv));
        }
        guard(|| {
            let sc = self
                .inner
                .with_values(pairs.iter().map(|(k, v)| (k.as_str(), v.clone())))
                .map_err(from_config)?;
            validated(sc)
        })
    }

    /// Pickling (e.g. to a Ray task): through the TOML text, read back
    /// equal.
    fn __reduce__<'py>(
        slf: &Bound<'py, Self>,
    ) -> PyResult<(Bound<'py, PyAny>, (String, &'static str))> {
        let f = slf.get_type().getattr("from_toml_str")?;
        Ok((f, (slf.get().to_toml()?, "<pickle>")))
    }

    /// The scenario as a TOML document.
    fn to_toml(&self) -> PyResult<String> {
        toml::to_string(&self.inner).map_err(|e| PyRuntimeError::new_err(e.to_string()))
    }

    /// The scenario as a nested dict (from_dict reads it back equal).
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        json_to_py(py, &self.inner)
    }

    /// The simulated robot ([robot]).
    fn robot(&self) -> PyResult<Robot> {
        Ok(Robot {
            inner: self.inner.robot().map_err(from_config)?,
        })
    }

    /// NTNA's nominal model ([nominal]).
    fn nominal(&self) -> PyResult<Robot> {
        Ok(Robot {
            inner: self.inner.nominal().map_err(from_config)?,
        })
    }

    /// The reference at time t (s): [x_r m, y_r m, phi_r rad, v_r m/s,
    /// omega_r rad/s].
    fn reference<'py>(&self, py: Python<'py>, t: f64) -> PyResult<Bound<'py, PyArray1<f64>>> {
        finite(t, "t", "a finite time in s")?;
        let traj = self.inner.trajectory().map_err(from_config)?;
        let r = traj.sample(t);
        Ok(PyArray1::from_slice(
            py,
            &[r.pose[0], r.pose[1], r.pose[2], r.v, r.omega],
        ))
    }

    /// The reference at each of `times` (s), shape (n, 5), the rows of
    /// `reference` (the trajectory is built once: issue 16's loops).
    fn references<'py>(
        &self,
        py: Python<'py>,
        times: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let times = numbers(times, None, "times")?;
        for t in &times {
            finite(*t, "t", "a finite time in s")?;
        }
        let traj = self.inner.trajectory().map_err(from_config)?;
        let rows: Vec<Vec<f64>> = times
            .iter()
            .map(|&t| {
                let r = traj.sample(t);
                vec![r.pose[0], r.pose[1], r.pose[2], r.v, r.omega]
            })
            .collect();
        PyArray2::from_vec2(py, &rows).map_err(|e| PyRuntimeError::new_err(e.to_string()))
    }

    /// The control period T (s).
    #[getter]
    fn period(&self) -> f64 {
        self.inner.controller.period
    }

    /// The run's duration (s).
    #[getter]
    fn duration(&self) -> PyResult<f64> {
        Ok(self.plan()?.sim.duration)
    }

    /// k_end: a run has steps + 1 control instants.
    #[getter]
    fn steps(&self) -> PyResult<usize> {
        let p = self.plan()?;
        dualctl_sim::session::step_count(p.sim.period, p.sim.duration).map_err(from_sim_config)
    }

    /// simulation.seed.
    #[getter]
    fn seed(&self) -> u64 {
        self.inner.simulation.seed
    }

    /// Hidden neurons L (N = 5 L + 2 parameters).
    #[getter]
    fn neurons(&self) -> usize {
        self.inner.controller.neurons
    }

    /// The [mujoco] section with every key (defaults filled in), as a dict
    /// (issue 16; read by dualctl.mujoco).
    #[getter]
    fn mujoco<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        json_to_py(py, &self.inner.mujoco)
    }

    /// The MuJoCo Monte Carlo's check: controller.period a whole number of
    /// `[mujoco] timestep`s, and no faults (the MuJoCo loop injects none);
    /// ConfigError otherwise (the CLI does not need it).
    fn check_mujoco_period(&self) -> PyResult<()> {
        dualctl_study::mujoco_setup::check_no_faults(&self.inner).map_err(from_config)?;
        self.inner
            .mujoco
            .check_period(self.inner.controller.period)
            .map_err(from_config)
    }

    /// Section IV-B test `which` ("tracking" or "line-reset") of this
    /// scenario with seed `seed` (default simulation.seed), as the MuJoCo
    /// plant needs it: a dict (see mujoco_experiment_dict).
    #[pyo3(signature = (which, seed = None))]
    fn experiment_setup<'py>(
        &self,
        py: Python<'py>,
        which: &str,
        seed: Option<u64>,
    ) -> PyResult<Bound<'py, PyDict>> {
        mujoco_experiment_dict(py, &self.inner, which, seed)
    }

    /// Monte Carlo trial `index`: a dict with its seed and its robot's load
    /// and friction (keys of costs.csv), as `dualctl montecarlo` draws them.
    fn trial<'py>(&self, py: Python<'py>, index: u64) -> PyResult<Bound<'py, PyDict>> {
        let plan = self.plan()?;
        let seed = dualctl_sim::rng::trial_seed(plan.sim.seed, index);
        let t = dualctl_sim::TrialParams::draw(seed, &plan.ranges);
        let d = PyDict::new(py);
        d.set_item("trial", index)?;
        d.set_item("seed", seed)?;
        d.set_item("load_mass", t.load_mass)?;
        d.set_item("load_offset", t.load_offset)?;
        d.set_item("friction_r", t.friction_r)?;
        d.set_item("friction_l", t.friction_l)?;
        // The trial's z0 (the prior draw of its seed, the same for every
        // adaptive controller): a seed above 2^63 - 1 is no TOML integer,
        // so `Controller(seed=...)` cannot take it.
        let c =
            DynController::build_seeded(ControllerKind::UtDua, &plan.settings, &plan.robot, seed)
                .map_err(from_sim_config)?;
        let z0 = c.estimate().map(|(z, _)| z.to_vec()).unwrap_or_default();
        d.set_item("z0", PyArray1::from_vec(py, z0))?;
        Ok(d)
    }

    fn __repr__(&self) -> String {
        format!(
            "Scenario(trajectory={}, period={}, neurons={}, seed={})",
            self.inner.trajectory.kind,
            self.inner.controller.period,
            self.inner.controller.neurons,
            self.inner.simulation.seed
        )
    }
}

/// The dict of `Scenario.experiment_setup` (issue 16): the keys of
/// `dualctl_study::mujoco_setup::MujocoExperiment`, with `scenario` a Scenario,
/// `controllers` kind names, `true_robot` a Robot and `reset_estimate` a
/// numpy array (or None).
fn mujoco_experiment_dict<'py>(
    py: Python<'py>,
    sc: &StudyScenario,
    which: &str,
    seed: Option<u64>,
) -> PyResult<Bound<'py, PyDict>> {
    use dualctl_study::experiment::Which;
    let w: Which = named(which)?;
    if w == Which::All {
        return Err(PyValueError::new_err(
            "experiment_setup: which must be 'tracking' or 'line-reset'",
        ));
    }
    let e = guard(|| {
        dualctl_study::mujoco_setup::experiment_setup(sc, w, seed.unwrap_or(sc.simulation.seed))
            .map_err(from_study)
    })?;
    let d = PyDict::new(py);
    d.set_item(
        "scenario",
        Scenario { inner: e.scenario }.into_pyobject(py)?,
    )?;
    let kinds: Vec<&str> = e.controllers.iter().map(|k| k.name()).collect();
    d.set_item("controllers", kinds)?;
    d.set_item(
        "true_robot",
        Robot {
            inner: e.true_robot,
        }
        .into_pyobject(py)?,
    )?;
    d.set_item("torque_limit", e.torque_limit)?;
    d.set_item("coulomb", (e.coulomb[0], e.coulomb[1]))?;
    d.set_item("counts_per_rev", e.counts_per_rev)?;
    d.set_item("duration", e.duration)?;
    d.set_item("period", e.period)?;
    d.set_item("event_time", e.event_time)?;
    d.set_item("reset_step", e.reset_step)?;
    d.set_item(
        "reset_estimate",
        e.reset_estimate.map(|z| PyArray1::from_vec(py, z)),
    )?;
    d.set_item("steady_window", e.steady_window)?;
    d.set_item("speed_noise_std", e.speed_noise_std)?;
    Ok(d)
}

// ------------------------------------------------------------------- Robot

/// A differential-drive robot: the parameters of Table I (m, kg, kg m^2)
/// and viscous wheel friction (N m s/rad). Immutable.
#[pyclass(module = "dualctl._dualctl", frozen, eq)]
#[derive(Clone, PartialEq)]
pub struct Robot {
    inner: CoreRobot,
}

#[pymethods]
impl Robot {
    #[new]
    #[allow(non_snake_case, clippy::too_many_arguments)]
    #[pyo3(signature = (r=None, b=None, d=None, m_c=None, m_w=None, I_c=None, I_w=None, I_m=None, friction=None))]
    fn new(
        r: Option<f64>,
        b: Option<f64>,
        d: Option<f64>,
        m_c: Option<f64>,
        m_w: Option<f64>,
        I_c: Option<f64>,
        I_w: Option<f64>,
        I_m: Option<f64>,
        friction: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        let friction = friction
            .map(|f| wheels(f, "friction").map(|w| (w[0], w[1])))
            .transpose()?;
        // A parameter left out is Neurobot's (the default scenario's robot):
        // Table I is written once, in the core and the scenario defaults.
        let base = Self::neurobot().inner;
        let p = base.params;
        let params = RobotParams {
            r: r.unwrap_or(p.r),
            b: b.unwrap_or(p.b),
            d: d.unwrap_or(p.d),
            m_c: m_c.unwrap_or(p.m_c),
            m_w: m_w.unwrap_or(p.m_w),
            I_c: I_c.unwrap_or(p.I_c),
            I_w: I_w.unwrap_or(p.I_w),
            I_m: I_m.unwrap_or(p.I_m),
        };
        let friction = friction.unwrap_or((base.friction.right, base.friction.left));
        params.validate().map_err(from_core_config)?;
        let friction = dualctl_core::Friction::new(friction.0, friction.1)
            .map_err(|e| from_config(StudyConfigError::from_core("robot", e)))?;
        Ok(Self {
            inner: CoreRobot { params, friction },
        })
    }

    /// Neurobot without load (Table I).
    #[staticmethod]
    fn neurobot() -> Self {
        Self {
            inner: StudyScenario::default()
                .robot()
                .unwrap_or_else(|_| CoreRobot::nominal()),
        }
    }

    /// The nominal model of the NTNA controller (Section IV-A).
    #[staticmethod]
    fn nominal() -> Self {
        Self {
            inner: CoreRobot::nominal(),
        }
    }

    /// This robot with a point mass `mass` kg at `offset` m ahead of the
    /// axle midpoint.
    fn with_point_load(&self, mass: f64, offset: f64) -> PyResult<Self> {
        let params = self
            .inner
            .params
            .with_point_load(mass, offset)
            .map_err(from_core_config)?;
        Ok(Self {
            inner: CoreRobot {
                params,
                friction: self.inner.friction,
            },
        })
    }

    /// Wheel radius (m).
    #[getter]
    fn r(&self) -> f64 {
        self.inner.params.r
    }
    /// Half axle length (m).
    #[getter]
    fn b(&self) -> f64 {
        self.inner.params.b
    }
    /// Axle midpoint to centre of mass, forward positive (m).
    #[getter]
    fn d(&self) -> f64 {
        self.inner.params.d
    }
    /// Platform mass (kg).
    #[getter]
    fn m_c(&self) -> f64 {
        self.inner.params.m_c
    }
    /// Mass of each wheel (kg).
    #[getter]
    fn m_w(&self) -> f64 {
        self.inner.params.m_w
    }
    /// Platform inertia about its centre of mass (kg m^2).
    #[getter]
    #[allow(non_snake_case)]
    fn I_c(&self) -> f64 {
        self.inner.params.I_c
    }
    /// Wheel inertia about the axle (kg m^2).
    #[getter]
    #[allow(non_snake_case)]
    fn I_w(&self) -> f64 {
        self.inner.params.I_w
    }
    /// Wheel inertia about a diameter (kg m^2).
    #[getter]
    #[allow(non_snake_case)]
    fn I_m(&self) -> f64 {
        self.inner.params.I_m
    }
    /// Viscous friction (F_r, F_l) (N m s/rad).
    #[getter]
    fn friction(&self) -> (f64, f64) {
        let f = self.inner.friction;
        (f.right, f.left)
    }

    /// The robot as a dict (the fields of run.json's robot).
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        json_to_py(py, &dualctl_study::write::RobotJson::from(&self.inner))
    }

    fn __repr__(&self) -> String {
        let p = &self.inner.params;
        let (fr, fl) = self.friction();
        format!(
            "Robot(r={}, b={}, d={}, m_c={}, m_w={}, I_c={}, I_w={}, I_m={}, friction=({fr}, {fl}))",
            p.r, p.b, p.d, p.m_c, p.m_w, p.I_c, p.I_w, p.I_m
        )
    }
}

// ------------------------------------------------------------- Diagnostics

/// What one control step did (read-only; the core's StepDiagnostics).
#[pyclass(module = "dualctl._dualctl", frozen)]
pub struct Diagnostics {
    d: StepDiagnostics,
}

#[pymethods]
impl Diagnostics {
    /// The estimator's update status (the `update` column of timeseries.csv).
    #[getter]
    fn update(&self) -> &'static str {
        self.d.update.name()
    }
    /// Normalised innovation squared of this step's update attempt.
    #[getter]
    fn nis(&self) -> Option<f64> {
        self.d.nis
    }
    /// The NIS gate in force.
    #[getter]
    fn nis_gate(&self) -> Option<f64> {
        self.d.nis_gate
    }
    /// trace(P_{k+1}) of an adaptive controller.
    #[getter]
    fn trace_p(&self) -> Option<f64> {
        self.d.trace_p
    }
    /// The innovation y_k - yhat_k (rad/s), shape (2,).
    #[getter]
    fn innovation<'py>(&self, py: Python<'py>) -> Option<Bound<'py, PyArray1<f64>>> {
        self.d
            .innovation
            .map(|i| PyArray1::from_slice(py, &[i[0], i[1]]))
    }
    /// Smallest Cholesky pivot of P (UKF).
    #[getter]
    fn p_min_pivot(&self) -> Option<f64> {
        self.d.p_min_pivot
    }
    /// Condition number of the law's 2x2 matrix.
    #[getter]
    fn gain_condition(&self) -> Option<f64> {
        self.d.gain_condition
    }
    /// The measurement was rejected and replaced by a prediction.
    #[getter]
    fn measurement_fault(&self) -> bool {
        self.d.measurement_fault
    }
    /// The law's 2x2 system was singular (minimum-norm solution used).
    #[getter]
    fn law_singular(&self) -> bool {
        self.d.law_singular
    }
    /// The torque came out non-finite and was replaced by zero.
    #[getter]
    fn torque_fault(&self) -> bool {
        self.d.torque_fault
    }
    /// The gain estimate was not positive definite.
    #[getter]
    fn gain_suspect(&self) -> bool {
        self.d.gain_suspect
    }
    /// The covariance was bounded or repaired this step.
    #[getter]
    fn covariance_bounded(&self) -> bool {
        self.d.covariance_bounded
    }
    /// The torque was saturated to the limit.
    #[getter]
    fn saturated(&self) -> bool {
        self.d.saturated
    }
    /// The sample time was bad.
    #[getter]
    fn timing_fault(&self) -> bool {
        self.d.timing_fault
    }
    /// The controller re-anchored on a new clock.
    #[getter]
    fn resynced(&self) -> bool {
        self.d.resynced
    }
    /// The held torque passed the hold timeout (zero torque).
    #[getter]
    fn hold_expired(&self) -> bool {
        self.d.hold_expired
    }
    /// No trusted sample for `blind_stop` (zero torque).
    #[getter]
    fn blind_stop(&self) -> bool {
        self.d.blind_stop
    }
    /// The gradual-change detector alarmed (the plant has likely changed).
    #[getter]
    fn plant_change(&self) -> bool {
        self.d.plant_change
    }
    /// The pose reading was rejected.
    #[getter]
    fn pose_rejected(&self) -> bool {
        self.d.pose_rejected
    }
    /// The estimate left its sane bounds and was reset to the prior.
    #[getter]
    fn estimate_reset(&self) -> bool {
        self.d.estimate_reset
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

fn py_opt(v: Option<f64>) -> String {
    v.map_or_else(|| "None".into(), |x| x.to_string())
}

// -------------------------------------------------------------- Controller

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
            let inner =
                DynController::build_seeded(kind, &plan.settings, &plan.robot, plan.sim.seed)
                    .map_err(from_sim_config)?;
            let (z0, p0) = inner
                .estimate()
                .map(|(z, p)| (z.to_vec(), p.to_vec()))
                .unwrap_or_default();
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
        let (now, next) = match reference {
            None => {
                // The scenario's reference is known over its run (sampling far
                // beyond it integrates the trajectory up to t); a clock in
                // other units (ms, epoch seconds) is an error, not a hang.
                let end = self.plan.sim.duration + self.plan.settings.period;
                let slack = 1e-9 * end.max(1.0);
                if !(t.is_finite() && t <= end + slack) {
                    return Err(PyValueError::new_err(format!(
                        "t = {}: must be a finite time <= {end} s (the scenario's run) to sample the scenario's reference; pass reference= beyond it",
                        dualctl_study::config::show_number(t)
                    )));
                }
                (
                    self.plan.trajectory.sample(t),
                    self.plan.trajectory.sample(t + self.plan.settings.period),
                )
            }
            Some(r) => reference_rows(r)?,
        };
        let applied = match applied_torque {
            Some(a) => Some(wheels(a, "applied_torque")?),
            None => self.last_torque,
        };
        let y = y.map(|v| wheels(v, "y")).transpose()?;
        let input = StepInput {
            measurement: Measurement { pose: p, nu, y },
            reference_now: now,
            reference_next: next,
            applied_torque: applied,
        };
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
            self.plan.settings.period
        )
    }
}

fn reference_rows(r: &Bound<'_, PyAny>) -> PyResult<(RefSample, RefSample)> {
    let flat = r.call_method0("__iter__").ok().and_then(|_| {
        let rows: Option<Vec<Bound<'_, PyAny>>> = r.extract().ok();
        rows
    });
    let rows = flat.ok_or_else(|| {
        PyTypeError::new_err("reference: expected shape (2, 5): rows t and t + T, columns x_r, y_r, phi_r, v_r, omega_r")
    })?;
    if rows.len() != 2 {
        return Err(PyValueError::new_err(format!(
            "reference: expected shape (2, 5), got {} rows",
            rows.len()
        )));
    }
    let row = |o: &Bound<'_, PyAny>| -> PyResult<RefSample> {
        let v = vector(o, 5, "reference row")?;
        Ok(RefSample {
            pose: Pose::new(v[0], v[1], v[2]),
            v: v[3],
            omega: v[4],
        })
    };
    Ok((row(&rows[0])?, row(&rows[1])?))
}

/// `n` real numbers (any length check included).
fn vector(obj: &Bound<'_, PyAny>, n: usize, what: &str) -> PyResult<Vec<f64>> {
    numbers(obj, Some(n), what)
}

/// Real numbers from a 1-D array of any layout and real dtype, a list or
/// a tuple; `n`: the length required, if any. A wrong dtype or type is a
/// TypeError, a wrong shape or length a ValueError, each naming `what`.
fn numbers(obj: &Bound<'_, PyAny>, n: Option<usize>, what: &str) -> PyResult<Vec<f64>> {
    let want = n.map_or_else(|| "n".to_string(), |n| n.to_string());
    if let Ok(a) = obj.cast::<PyUntypedArray>() {
        let kind = a.dtype().kind();
        if !matches!(kind, b'f' | b'i' | b'u' | b'b') {
            return Err(PyTypeError::new_err(format!(
                "{what}: expected real numbers, got an array of dtype {}",
                a.dtype()
            )));
        }
        if a.ndim() != 1 || n.is_some_and(|n| a.shape() != [n]) {
            return Err(PyValueError::new_err(format!(
                "{what}: expected shape ({want},), got shape {}",
                shape_text(a.shape())
            )));
        }
        // tolist() reads any strides; astype converts any real dtype.
        return obj
            .call_method1("astype", ("float64",))?
            .call_method0("tolist")?
            .extract();
    }
    if obj.is_instance_of::<PyString>() {
        return Err(PyTypeError::new_err(format!(
            "{what}: expected {want} real numbers, got a str"
        )));
    }
    let v: Vec<f64> = obj
        .extract()
        .map_err(|_| PyTypeError::new_err(format!("{what}: expected {want} real numbers")))?;
    if let Some(n) = n.filter(|n| v.len() != *n) {
        return Err(PyValueError::new_err(format!(
            "{what}: expected {n} values, got {}",
            v.len()
        )));
    }
    Ok(v)
}

/// An `n x n` matrix, returned column-major.
fn matrix(obj: &Bound<'_, PyAny>, n: usize, what: &str) -> PyResult<Vec<f64>> {
    let np = obj.py().import("numpy")?;
    let a = np.call_method1("asarray", (obj, "float64")).map_err(|_| {
        PyTypeError::new_err(format!(
            "{what}: expected an {n} x {n} array of real numbers"
        ))
    })?;
    let shape: Vec<usize> = a.getattr("shape")?.extract()?;
    if shape != [n, n] {
        return Err(PyValueError::new_err(format!(
            "{what}: expected shape ({n}, {n}), got shape {}",
            shape_text(&shape)
        )));
    }
    // Fortran order is column-major.
    a.call_method1("flatten", ("F",))?
        .call_method0("tolist")?
        .extract()
}

// ------------------------------------------------------------------- Plant

/// The ideal Lagrangian plant (1)+(5), integrated with RK4 and the torque
/// held: Plant(robot, pose=(0, 0, 0), nu=(0, 0), substeps=10). Pose in
/// (m, m, rad), wheel speeds (right, left) in rad/s.
#[pyclass(module = "dualctl._dualctl")]
pub struct Plant {
    robot: CoreRobot,
    integrator: Integrator,
    state: PlantState,
    divergence_speed: f64,
}

fn plant_state(p: Pose, nu: Wheels) -> PyResult<PlantState> {
    for v in p.iter().chain(nu.iter()) {
        finite(*v, "plant state", "finite")?;
    }
    let mut s = PlantState { pose: p, nu };
    s.pose[2] = dualctl_core::math::wrap_angle(s.pose[2]);
    Ok(s)
}

#[pymethods]
impl Plant {
    #[new]
    #[pyo3(signature = (robot, pose = None, nu = None, substeps = 10))]
    fn new(
        robot: &Robot,
        pose: Option<&Bound<'_, PyAny>>,
        nu: Option<&Bound<'_, PyAny>>,
        substeps: usize,
    ) -> PyResult<Self> {
        let p = pose
            .map(|p| self::pose(p, "pose"))
            .transpose()?
            .unwrap_or_else(Pose::zeros);
        let n = nu
            .map(|n| wheels(n, "nu"))
            .transpose()?
            .unwrap_or_else(Wheels::zeros);
        let sc = StudyScenario::default()
            .with_values([(
                "simulation.substeps",
                dualctl_study::config::integer_value("simulation.substeps", substeps as u64)
                    .map_err(from_config)?,
            )])
            .map_err(from_config)?;
        sc.validate().map_err(from_config)?;
        Ok(Self {
            robot: robot.inner,
            integrator: Integrator { substeps },
            state: plant_state(p, n)?,
            divergence_speed: sc.simulation.divergence_speed,
        })
    }

    /// The plant simulate runs: the scenario's robot and substeps, starting
    /// at p_r(0) - initial_error, at rest or at the reference's speed.
    #[staticmethod]
    #[pyo3(signature = (scenario = None))]
    fn for_scenario(scenario: Option<&Scenario>) -> PyResult<Self> {
        let plan = Scenario::of(scenario).build().map_err(from_config)?;
        let r0 = plan.trajectory.sample(0.0);
        let nu = match plan.sim.initial_speed {
            InitialSpeed::Rest => Wheels::zeros(),
            InitialSpeed::Reference => plan.robot.params.wheel_speeds(r0.v, r0.omega),
        };
        Ok(Self {
            robot: plan.robot,
            integrator: plan.sim.integrator,
            state: plant_state(r0.pose - plan.sim.initial_error, nu)?,
            divergence_speed: plan.sim.divergence_speed,
        })
    }

    /// Advances the plant by dt s (> 0) with torque (tau_r, tau_l) N m held.
    fn advance(&mut self, torque: &Bound<'_, PyAny>, dt: f64) -> PyResult<()> {
        let tau = wheels(torque, "torque")?;
        for v in tau.iter() {
            finite(*v, "torque", "finite (N m)")?;
        }
        if !(dt > 0.0 && dt.is_finite()) {
            return Err(PyValueError::new_err(format!(
                "dt = {dt}: must be > 0 s and finite"
            )));
        }
        let next = guard(|| Ok(self.integrator.advance(&self.robot, &self.state, &tau, dt)))?;
        self.state = next;
        Ok(())
    }

    /// (pose (3,), nu (2,)): pose (m, m, rad) and true wheel speeds (rad/s).
    #[getter]
    fn state<'py>(
        &self,
        py: Python<'py>,
    ) -> (Bound<'py, PyArray1<f64>>, Bound<'py, PyArray1<f64>>) {
        (self.pose(py), self.nu(py))
    }
    /// The pose (x m, y m, phi rad), shape (3,).
    #[getter]
    fn pose<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, self.state.pose.as_slice())
    }
    /// The true wheel speeds (right, left) rad/s, shape (2,).
    #[getter]
    fn nu<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, self.state.nu.as_slice())
    }
    /// The simulated robot.
    #[getter]
    fn robot(&self) -> Robot {
        Robot { inner: self.robot }
    }
    /// Puts the robot at pose with wheel speeds nu.
    #[pyo3(signature = (pose, nu = None))]
    fn reset(&mut self, pose: &Bound<'_, PyAny>, nu: Option<&Bound<'_, PyAny>>) -> PyResult<()> {
        let p = self::pose(pose, "pose")?;
        let n = nu
            .map(|n| wheels(n, "nu"))
            .transpose()?
            .unwrap_or_else(Wheels::zeros);
        self.state = plant_state(p, n)?;
        Ok(())
    }
    /// Whether the state is finite and plausible (simulate's divergence test).
    fn is_sane(&self) -> bool {
        self.state.is_sane_below(self.divergence_speed)
    }
}

// --------------------------------------------------------------------- Run

/// One closed-loop run (dualctl simulate).
#[pyclass(module = "dualctl._dualctl", frozen, get_all)]
pub struct Run {
    /// The kind's name.
    kind: String,
    /// The paper's name.
    label: String,
    /// C(k_end), inf if diverged.
    cost: f64,
    /// The cost up to the divergence.
    partial_cost: f64,
    /// Whether the run diverged.
    diverged: bool,
    /// When (s).
    diverged_at: Option<f64>,
    /// Largest pose error norm.
    max_pose_error: f64,
    /// Largest torque norm (N m).
    max_torque: f64,
    /// k_end.
    steps: usize,
    /// The simulated robot.
    robot: Robot,
    /// The last step's fault counters (run.json's fault_counters).
    counters: Py<PyAny>,
    /// Column -> numpy array (every `every`-th step), None for keep="summary".
    timeseries: Option<Py<PyDict>>,
    /// The timeseries.csv written (out=), or None.
    out: Option<String>,
}

/// What `simulate` keeps of the time series in memory.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Keep {
    /// Every `every`-th step, in `Run.timeseries`.
    All,
    /// No time series: the cost, the divergence and the counters.
    Summary,
}

/// The allowed values of `keep=`.
const KEEP_ALLOWED: &str =
    "\"all\" (the time series in Run.timeseries, every every-th step) or \"summary\" (no time series)";

/// One column of `Run.timeseries` while the run goes: floats, integers
/// (flags and counters) or the codes of a text column (indices into the
/// names seen). Contiguous, one number a step.
enum Column {
    Real(Vec<f64>),
    Int(Vec<i64>),
    Code(Vec<u16>),
}

/// What `simulate` keeps of a run as its records stream by: every
/// `every`-th step's cells as typed columns (none for keep="summary"),
/// and the last step's counters.
struct Kept {
    every: usize,
    k: usize,
    columns: Vec<Column>,
    names: Vec<&'static str>,
    last: Option<dualctl_core::FaultCounters>,
}

impl Kept {
    /// Room for `rows` kept steps when `keep` is all.
    fn new(keep: Keep, every: usize, rows: usize) -> Self {
        let columns = match keep {
            Keep::Summary => Vec::new(),
            Keep::All => TIMESERIES_KINDS
                .iter()
                .map(|k| match k {
                    ColumnKind::Float => Column::Real(Vec::with_capacity(rows)),
                    ColumnKind::Flag | ColumnKind::Count => Column::Int(Vec::with_capacity(rows)),
                    ColumnKind::Text => Column::Code(Vec::with_capacity(rows)),
                })
                .collect(),
        };
        Self {
            every,
            k: 0,
            columns,
            names: Vec::new(),
            last: None,
        }
    }

    fn push(&mut self, r: &dualctl_sim::StepRecord) {
        self.last = Some(r.diagnostics.counters);
        if !self.columns.is_empty() && self.k.is_multiple_of(self.every) {
            for (col, cell) in self.columns.iter_mut().zip(timeseries_values(r)) {
                match (col, cell) {
                    (Column::Real(v), Cell::Real(x)) => v.push(x),
                    (Column::Real(v), Cell::Opt(x)) => v.push(x.unwrap_or(f64::NAN)),
                    (Column::Int(v), Cell::Flag(b)) => v.push(i64::from(b)),
                    (Column::Int(v), Cell::Count(n)) => {
                        v.push(i64::try_from(n).unwrap_or(i64::MAX))
                    }
                    (Column::Code(v), Cell::Text(s)) => {
                        let i = match self.names.iter().position(|n| *n == s) {
                            Some(i) => i,
                            None => {
                                self.names.push(s);
                                self.names.len() - 1
                            }
                        };
                        v.push(u16::try_from(i).unwrap_or(u16::MAX));
                    }
                    // A cell not of its column's kind (TIMESERIES_KINDS and
                    // timeseries_values agree: dualctl-study tests it).
                    (Column::Real(v), _) => v.push(f64::NAN),
                    (Column::Int(v), _) => v.push(-1),
                    (Column::Code(v), _) => v.push(u16::MAX),
                }
            }
        }
        self.k += 1;
    }

    /// The kept columns as numpy arrays (moved, not copied), or None for
    /// keep="summary".
    fn into_dict(self, py: Python<'_>) -> PyResult<Option<Bound<'_, PyDict>>> {
        if self.columns.is_empty() {
            return Ok(None);
        }
        let d = PyDict::new(py);
        let np = py.import("numpy")?;
        let names = np.call_method1("array", (PyList::new(py, &self.names)?, "U"))?;
        for (name, col) in TIMESERIES_HEADER.iter().zip(self.columns) {
            match col {
                Column::Real(mut v) => {
                    v.shrink_to_fit();
                    d.set_item(name, PyArray1::from_vec(py, v))?;
                }
                Column::Int(mut v) => {
                    v.shrink_to_fit();
                    d.set_item(name, PyArray1::from_vec(py, v))?;
                }
                Column::Code(v) => {
                    let codes = PyArray1::from_vec(py, v);
                    d.set_item(name, names.get_item(codes)?)?;
                }
            }
        }
        Ok(Some(d))
    }
}

/// `every=`: None, or an integer >= 1 (a bool is not one).
fn every_of(every: Option<&Bound<'_, PyAny>>) -> PyResult<Option<usize>> {
    let Some(e) = every else {
        return Ok(None);
    };
    let bad = || {
        from_config(StudyConfigError {
            key: "every".into(),
            value: e
                .repr()
                .map(|r| r.to_string())
                .unwrap_or_else(|_| "?".into()),
            allowed: format!(
                "an integer in [1, {}] (keep every N-th step: 1 keeps them all)",
                usize::MAX
            ),
        })
    };
    if e.is_instance_of::<PyBool>() {
        return Err(bad());
    }
    let n: i128 = e.extract().map_err(|_| bad())?;
    match usize::try_from(n) {
        Ok(n) if n >= 1 => Ok(Some(n)),
        _ => Err(bad()),
    }
}

/// Refuses a run whose kept time series (`rows` steps of `per_step`
/// bytes) would not fit in `available` bytes less [`memory::MEMORY_MARGIN`]:
/// a ConfigError on `every` naming the numbers and the ways out.
fn check_memory(
    rows: u64,
    instants: u64,
    every: usize,
    per_step: u64,
    available: Option<u64>,
) -> PyResult<()> {
    use dualctl_study::error::bytes_text;
    let Some(available) = available else {
        return Ok(());
    };
    let needed = rows.saturating_mul(per_step);
    if needed.saturating_add(memory::MEMORY_MARGIN) <= available {
        return Ok(());
    }
    let room = available.saturating_sub(memory::MEMORY_MARGIN) / per_step.max(1);
    let fits = if room == 0 {
        "no every= fits".to_string()
    } else {
        format!("every >= {} fits", instants.div_ceil(room))
    };
    Err(from_config(StudyConfigError {
        key: "every".into(),
        value: every.to_string(),
        allowed: format!(
            "large enough for the kept time series to fit in memory: {rows} of the run's {instants} steps at {per_step} B a step take about {}, but only {} are available less a {} margin ({fits}; or pass out= to stream every step to a file, or keep=\"summary\"; nothing was run)",
            bytes_text(needed),
            bytes_text(available),
            bytes_text(memory::MEMORY_MARGIN)
        ),
    }))
}

/// The output file of `out=`: refused if it is a folder, or a file that
/// exists unless `force`; its folder must have room for the whole
/// time series (the CLI's disk check).
fn check_out(out: &Path, force: bool, steps: usize) -> PyResult<()> {
    if out.as_os_str().is_empty() || out.file_name().is_none() {
        return Err(from_config(StudyConfigError {
            key: "out".into(),
            value: format!("'{}'", out.display()),
            allowed: "the path of the timeseries CSV file to write (nothing was run)".into(),
        }));
    }
    if out.is_dir() {
        return Err(pyo3::exceptions::PyIsADirectoryError::new_err(format!(
            "out = '{}': is a folder; must be the path of the timeseries CSV file to write (nothing was run)",
            out.display()
        )));
    }
    if let Ok(m) = std::fs::symlink_metadata(out) {
        if !m.file_type().is_file() {
            // A device (/dev/null), a pipe or a symbolic link is never
            // replaced by the file renamed over it.
            return Err(PyValueError::new_err(format!(
                "out = '{}': is not a regular file; must be the path of a new or an existing regular file (nothing was run or written)",
                out.display()
            )));
        }
        if !force {
            return Err(pyo3::exceptions::PyFileExistsError::new_err(format!(
                "out = '{}': the file exists; must be a new file, or pass force=True to replace it (nothing was run or written)",
                out.display()
            )));
        }
    }
    let dir = out.parent().unwrap_or(Path::new(""));
    let name = out
        .file_name()
        .map(|n| n.to_string_lossy().to_string())
        .unwrap_or_default();
    dualctl_study::space::check_space(dir, &name, dualctl_study::space::timeseries_bytes(steps))
        .map_err(from_study)
}

/// `columns` as a pandas DataFrame (pandas imported only here).
fn data_frame<'py>(py: Python<'py>, columns: &Py<PyDict>) -> PyResult<Bound<'py, PyAny>> {
    py.import("pandas")?
        .call_method1("DataFrame", (columns.bind(py).copy()?,))
}

#[pymethods]
impl Run {
    /// timeseries as a pandas.DataFrame (pandas imported only here).
    fn to_pandas<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        match &self.timeseries {
            Some(ts) => data_frame(py, ts),
            None => Err(PyValueError::new_err(match &self.out {
                Some(f) => format!("this run kept no time series (keep=\"summary\"); it is in '{f}': pandas.read_csv reads it"),
                None => "this run kept no time series (keep=\"summary\"); run it with keep=\"all\" or out=".to_string(),
            })),
        }
    }

    fn __repr__(&self) -> String {
        format!(
            "Run({:?}, cost={}, diverged={}, steps={})",
            self.kind,
            self.cost,
            if self.diverged { "True" } else { "False" },
            self.steps
        )
    }
}

/// Waits for `work` on a worker thread with the GIL released, checking
/// Python's signals (Ctrl-C) every 50 ms and reporting `done` to
/// `progress`; on a signal or a progress error sets `cancel`, waits for the
/// worker to stop and returns the error.
fn run_detached<T: Send>(
    py: Python<'_>,
    cancel: &AtomicBool,
    done: &AtomicU64,
    progress: Option<&Bound<'_, PyAny>>,
    work: impl FnOnce() -> T + Send,
) -> PyResult<T> {
    std::thread::scope(|s| {
        let (tx, rx) = std::sync::mpsc::channel();
        let rx = std::sync::Mutex::new(rx);
        let handle = s.spawn(move || {
            let r = catch_unwind(AssertUnwindSafe(work));
            let _ = tx.send(());
            r
        });
        let mut failure: Option<PyErr> = None;
        let mut reported = u64::MAX;
        loop {
            let finished = py.detach(|| {
                rx.lock()
                    .map(|r| r.recv_timeout(Duration::from_millis(50)).is_ok())
                    .unwrap_or(true)
            });
            if failure.is_none() {
                if let Some(cb) = progress {
                    let n = done.load(Ordering::SeqCst);
                    if n != reported {
                        reported = n;
                        if let Err(e) = cb.call1((n,)) {
                            failure = Some(e);
                        }
                    }
                }
                if let Err(e) = py.check_signals() {
                    failure = Some(e);
                }
                if failure.is_some() {
                    cancel.store(true, Ordering::SeqCst);
                }
            }
            if finished || handle.is_finished() {
                break;
            }
        }
        let joined = py.detach(|| handle.join());
        if let Some(e) = failure {
            return Err(e);
        }
        match joined {
            Ok(Ok(v)) => Ok(v),
            _ => Err(PyRuntimeError::new_err(
                "internal error in dualctl (please report): a worker panicked",
            )),
        }
    })
}

/// One run of controller `kind` on `scenario`, bit-identical to `dualctl
/// simulate`; seed overrides simulation.seed; faults ("spike@10,magnitude=40",
/// as --fault) are added to the scenario's. out: a path to stream every
/// step to, as the CLI's timeseries.csv (atomically; an existing file only
/// with force=True); every: keep every N-th step in Run.timeseries; keep:
/// "all" or "summary" (default "all", or "summary" when out is given and
/// every is not). A kept time series that would not fit in the memory
/// available is refused before the run. Releases the GIL.
#[pyfunction]
#[pyo3(signature = (kind, scenario = None, seed = None, faults = Vec::new(), *, out = None, every = None, keep = None, force = false))]
#[allow(clippy::too_many_arguments)]
fn simulate(
    py: Python<'_>,
    kind: &str,
    scenario: Option<&Scenario>,
    seed: Option<u64>,
    faults: Vec<String>,
    out: Option<PathBuf>,
    every: Option<&Bound<'_, PyAny>>,
    keep: Option<&str>,
    force: bool,
) -> PyResult<Run> {
    let kind: ControllerKind = named(kind)?;
    let every = every_of(every)?;
    let keep = match keep {
        None if out.is_some() && every.is_none() => Keep::Summary,
        None | Some("all") => Keep::All,
        Some("summary") => Keep::Summary,
        Some(other) => {
            return Err(from_config(StudyConfigError {
                key: "keep".into(),
                value: format!("{other:?}"),
                allowed: KEEP_ALLOWED.into(),
            }))
        }
    };
    if let (Keep::Summary, Some(n)) = (keep, every) {
        return Err(from_config(StudyConfigError {
            key: "every".into(),
            value: n.to_string(),
            allowed: "left out with keep=\"summary\" (no time series is kept to decimate)".into(),
        }));
    }
    let every = every.unwrap_or(1);
    let mut sc = Scenario::of(scenario);
    if let Some(s) = seed {
        sc.simulation.seed = s;
    }
    let plan = guard(|| sc.build().map_err(from_config))?;
    let mut all: Vec<Fault> = plan.faults.clone();
    for f in &faults {
        all.push(parse_fault(f).map_err(from_config)?);
    }
    guard(|| {
        plan.scenario.check_faults(&all).map_err(from_config)?;
        dualctl_study::simulate::check(&plan, kind).map_err(from_study)
    })?;
    let steps = dualctl_sim::session::step_count(plan.sim.period, plan.sim.duration)
        .map_err(from_sim_config)?;
    let instants = steps + 1;
    let rows = match keep {
        Keep::All => instants.div_ceil(every),
        Keep::Summary => 0,
    };
    check_memory(
        rows as u64,
        instants as u64,
        every,
        memory::bytes_per_step(),
        memory::available_bytes(),
    )?;
    if let Some(o) = &out {
        check_out(o, force, steps)?;
    }
    let mut kept = Kept::new(keep, every, rows);
    let cancel = AtomicBool::new(false);
    let done = AtomicU64::new(0);
    let result = run_detached(py, &cancel, &done, None, || {
        // Ctrl-C (or any signal handler's exception) stops the run at the
        // next step: no file is left, the exception is raised.
        dualctl_study::simulate::run_streamed(&plan, kind, &all, out.as_deref(), &mut |r| {
            kept.push(r);
            !cancel.load(Ordering::Relaxed)
        })
    })?
    .map_err(from_study)?;
    let counters = json_to_py(py, &kept.last.unwrap_or_default())?.unbind();
    let ts = kept.into_dict(py)?;
    Ok(Run {
        kind: kind.name().into(),
        label: kind.label().into(),
        cost: result.cost,
        partial_cost: result.partial_cost,
        diverged: result.diverged_at.is_some(),
        diverged_at: result.diverged_at,
        max_pose_error: result.max_pose_error,
        max_torque: result.max_torque,
        steps: result.steps.saturating_sub(1),
        robot: Robot { inner: plan.robot },
        counters,
        timeseries: ts.map(Bound::unbind),
        out: out.map(|o| o.display().to_string()),
    })
}

// -------------------------------------------------------------- Monte Carlo

/// A Monte Carlo study (dualctl montecarlo).
#[pyclass(module = "dualctl._dualctl", frozen, get_all)]
pub struct MonteCarloResult {
    /// Trials.
    trials: u64,
    /// Column (as costs.csv) -> numpy array.
    costs: Py<PyDict>,
    /// stats.json as a dict.
    stats: Py<PyAny>,
    /// Table II as the CLI prints it.
    table: String,
    /// Wall-clock seconds.
    wall_seconds: f64,
}

#[pymethods]
impl MonteCarloResult {
    /// costs as a pandas.DataFrame (the rows of costs.csv).
    fn to_pandas<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        data_frame(py, &self.costs)
    }

    fn __repr__(&self) -> String {
        format!("MonteCarloResult(trials={})", self.trials)
    }
}

/// The costs.csv columns of `rows` (names from the header).
fn costs_dict<'py>(
    py: Python<'py>,
    rows: &[dualctl_sim::montecarlo::CostRow],
) -> PyResult<Bound<'py, PyDict>> {
    let names: Vec<&str> = dualctl_sim::montecarlo::COSTS_HEADER.split(',').collect();
    let d = PyDict::new(py);
    let f = |g: &dyn Fn(&dualctl_sim::montecarlo::CostRow) -> f64| -> Vec<f64> {
        rows.iter().map(g).collect()
    };
    let labels: Vec<&str> = rows.iter().map(|r| r.controller.label()).collect();
    let np = py.import("numpy")?;
    for name in names {
        let v: Bound<'py, PyAny> = match name {
            "trial" => {
                PyArray1::from_vec(py, rows.iter().map(|r| r.trial as i64).collect()).into_any()
            }
            "controller" => np.call_method1("array", (PyList::new(py, &labels)?, "U"))?,
            "cost" => PyArray1::from_vec(py, f(&|r| r.cost)).into_any(),
            "load_mass" => PyArray1::from_vec(py, f(&|r| r.params.load_mass)).into_any(),
            "load_offset" => PyArray1::from_vec(py, f(&|r| r.params.load_offset)).into_any(),
            "friction_r" => PyArray1::from_vec(py, f(&|r| r.params.friction_r)).into_any(),
            "friction_l" => PyArray1::from_vec(py, f(&|r| r.params.friction_l)).into_any(),
            "max_torque" => PyArray1::from_vec(py, f(&|r| r.max_torque)).into_any(),
            "diverged" => {
                PyArray1::from_vec(py, rows.iter().map(|r| r.diverged).collect()).into_any()
            }
            "diverged_at" => {
                PyArray1::from_vec(py, f(&|r| r.diverged_at.unwrap_or(f64::NAN))).into_any()
            }
            "partial_cost" => PyArray1::from_vec(py, f(&|r| r.partial_cost)).into_any(),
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
/// trials overrides montecarlo.trials (default 500), seed simulation.seed;
/// threads workers (default all cores). Releases the GIL; Ctrl-C stops
/// between trials (KeyboardInterrupt, nothing kept); progress(done) is
/// called with the number of finished trials.
#[pyfunction]
#[pyo3(signature = (scenario = None, trials = None, seed = None, threads = None, progress = None))]
fn montecarlo(
    py: Python<'_>,
    scenario: Option<&Scenario>,
    trials: Option<u64>,
    seed: Option<u64>,
    threads: Option<usize>,
    progress: Option<&Bound<'_, PyAny>>,
) -> PyResult<MonteCarloResult> {
    let plan = mc_plan(scenario, trials, seed)?;
    let threads = check_threads(threads).map_err(from_config)?;
    let cancel = AtomicBool::new(false);
    let done = AtomicU64::new(0);
    let started = std::time::Instant::now();
    let rows = run_detached(py, &cancel, &done, progress, || {
        dualctl_study::montecarlo::run_rows(&plan, threads, &cancel, &|n, _| {
            done.store(n, Ordering::SeqCst)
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
    mc_result(
        py,
        plan.scenario.montecarlo.trials,
        &rows,
        &analysis,
        &plan.scenario.faults,
        wall_seconds,
    )
}

/// The result object of a Monte Carlo study.
fn mc_result(
    py: Python<'_>,
    trials: u64,
    rows: &[dualctl_sim::montecarlo::CostRow],
    analysis: &dualctl_study::analysis::Analysis,
    faults: &[String],
    wall_seconds: f64,
) -> PyResult<MonteCarloResult> {
    Ok(MonteCarloResult {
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
fn mc_plan(scenario: Option<&Scenario>, trials: Option<u64>, seed: Option<u64>) -> PyResult<Plan> {
    let mut values = Vec::new();
    use dualctl_study::config::integer_value;
    if let Some(t) = trials {
        let t = integer_value("montecarlo.trials", t).map_err(from_config)?;
        values.push(("montecarlo.trials", t));
    }
    if let Some(s) = seed {
        let s = integer_value("simulation.seed", s).map_err(from_config)?;
        values.push(("simulation.seed", s));
    }
    guard(|| {
        let sc = Scenario::of(scenario)
            .with_values(values)
            .map_err(from_config)?;
        sc.build().map_err(from_config)
    })
}

// ------------------------------------------------------------ distributed

/// For dualctl.distributed (one Ray task): runs trials `indices` of the
/// Monte Carlo study of scenario/trials/seed (as montecarlo) on `threads`
/// workers; returns (dualctl version, settings hash in 16 hex digits, the
/// trials' costs.csv rows without header), for MonteCarloJournal.append.
/// Releases the GIL.
#[pyfunction]
#[pyo3(signature = (scenario, trials, seed, indices, threads = Some(1)))]
fn _run_trials(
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
    let cancel = AtomicBool::new(false);
    let done = AtomicU64::new(0);
    let rows = run_detached(py, &cancel, &done, None, || {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads.unwrap_or(0))
            .build()
            .map_err(|e| StudyError::Pool(e.to_string()))?;
        pool.install(|| {
            indices
                .par_iter()
                .map(|&t| {
                    if cancel.load(Ordering::Relaxed) {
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
        format!("{hash:016x}"),
        text,
    ))
}

/// The journal of a Monte Carlo study in folder out, the one dualctl
/// montecarlo --out OUT writes (costs.partial.csv, then every output): for
/// a front-end whose own workers run the trials (dualctl.distributed).
/// resume=True continues the folder's run (only missing() trials are left),
/// force=True discards it. append() records finished trials (one synced
/// write each); finish() writes costs.csv, summary.csv, stats.json, the
/// figures and report.md, byte-identical to the CLI's, and returns the
/// MonteCarloResult. The folder is locked until finish() or close().
#[pyclass(module = "dualctl._dualctl", frozen)]
pub struct MonteCarloJournal {
    run: std::sync::Mutex<Option<dualctl_study::montecarlo::MonteCarloRun>>,
    dir: PathBuf,
    trials: u64,
    hash: u64,
}

impl MonteCarloJournal {
    fn with_run<T>(
        &self,
        f: impl FnOnce(&dualctl_study::montecarlo::MonteCarloRun) -> PyResult<T>,
    ) -> PyResult<T> {
        let guard = self
            .run
            .lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner);
        match guard.as_ref() {
            Some(r) => f(r),
            None => Err(PyValueError::new_err(
                "the journal is closed (finish() or close() was called)",
            )),
        }
    }
}

#[pymethods]
impl MonteCarloJournal {
    #[new]
    #[pyo3(signature = (out, scenario = None, trials = None, seed = None, resume = false, force = false))]
    fn new(
        out: PathBuf,
        scenario: Option<&Scenario>,
        trials: Option<u64>,
        seed: Option<u64>,
        resume: bool,
        force: bool,
    ) -> PyResult<Self> {
        use dualctl_study::journal::Existing;
        use dualctl_study::write::{prepare_out, OutMode};
        if resume && force {
            return Err(PyValueError::new_err(
                "resume and force exclude each other (continue the folder's run, or discard it)",
            ));
        }
        let plan = mc_plan(scenario, trials, seed)?;
        let (mode, existing) = if resume {
            (OutMode::Resume, Existing::Resume)
        } else if force {
            (OutMode::Force, Existing::Overwrite)
        } else {
            (OutMode::Fresh, Existing::Refuse)
        };
        guard(|| {
            let dir = prepare_out(Some(&out), "montecarlo", mode).map_err(from_study)?;
            let run = dualctl_study::montecarlo::MonteCarloRun::open(&plan, &dir, existing, None)
                .map_err(|e| {
                dualctl_study::write::release(&dir);
                from_study(e)
            })?;
            Ok(Self {
                trials: run.total(),
                hash: run.settings_hash(),
                run: std::sync::Mutex::new(Some(run)),
                dir,
            })
        })
    }

    /// The trials still to run, ascending.
    fn missing(&self) -> PyResult<Vec<u64>> {
        self.with_run(|r| Ok(r.missing()))
    }

    /// The journal lines dropped on opening (their trials are missing), as
    /// the CLI's warnings.
    fn warnings(&self) -> PyResult<Vec<String>> {
        self.with_run(|r| Ok(r.warnings().iter().map(ToString::to_string).collect()))
    }

    /// The study's trials.
    #[getter]
    fn trials(&self) -> u64 {
        self.trials
    }

    /// The study's settings hash (16 hex digits), as _run_trials returns it.
    #[getter]
    fn settings_hash(&self) -> String {
        format!("{:016x}", self.hash)
    }

    /// The folder.
    #[getter]
    fn out(&self) -> String {
        self.dir.display().to_string()
    }

    /// Records the trials of costs.csv rows `rows` (text, no header, whole
    /// trials of eight rows) computed by _run_trials with settings hash
    /// `settings_hash`, in one synced write; a trial already recorded is
    /// ignored. Returns the number of trials in `rows`.
    fn append(&self, py: Python<'_>, settings_hash: &str, rows: &str) -> PyResult<usize> {
        if settings_hash != format!("{:016x}", self.hash) {
            return Err(PyValueError::new_err(format!(
                "rows of another study (settings hash {settings_hash}, this journal {:016x}): a worker runs another scenario or dualctl version",
                self.hash
            )));
        }
        let mut parsed: Vec<dualctl_sim::montecarlo::CostRow> = Vec::new();
        for (i, line) in rows.lines().enumerate() {
            let r = dualctl_sim::montecarlo::CostRow::from_csv(line).ok_or_else(|| {
                PyValueError::new_err(format!("rows: line {} is not a costs.csv row", i + 1))
            })?;
            parsed.push(r);
        }
        self.with_run(|run| {
            py.detach(|| {
                let trials: Vec<&[dualctl_sim::montecarlo::CostRow]> =
                    parsed.chunk_by(|a, b| a.trial == b.trial).collect();
                run.append_many(&trials).map(|()| trials.len())
            })
            .map_err(from_study)
        })
    }

    /// Writes every output once all trials are recorded and returns the
    /// MonteCarloResult (as montecarlo); `threads`: the workers that ran
    /// the trials, for timing.json. Closes the journal.
    #[pyo3(signature = (threads = 1))]
    fn finish(&self, py: Python<'_>, threads: usize) -> PyResult<MonteCarloResult> {
        let run = self
            .run
            .lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner)
            .take()
            .ok_or_else(|| PyValueError::new_err("the journal is closed"))?;
        let finished = py.detach(|| guard(|| run.finish(threads).map_err(from_study)));
        dualctl_study::write::release(&self.dir);
        match finished? {
            dualctl_study::montecarlo::Finished::Study(out) => {
                mc_result(
                    py,
                    self.trials,
                    &out.rows,
                    &out.analysis,
                    &out.faults,
                    out.wall_seconds,
                )
            }
            dualctl_study::montecarlo::Finished::Shard(_) => Err(PyRuntimeError::new_err(
                "internal error in dualctl (please report): a journal opened as a study finished as a shard",
            )),
        }
    }

    /// Releases the folder without finishing (the journal keeps the
    /// recorded trials for a resume).
    fn close(&self) {
        let run = self
            .run
            .lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner)
            .take();
        drop(run);
        dualctl_study::write::release(&self.dir);
    }

    fn __repr__(&self) -> String {
        format!(
            "MonteCarloJournal(out={:?}, trials={})",
            self.dir.display().to_string(),
            self.trials
        )
    }
}

// ------------------------------------------------------------------- Study

/// A what-if study (dualctl study).
#[pyclass(module = "dualctl._dualctl", frozen, get_all)]
pub struct StudyResult {
    /// Per point: {"values", "stats", "costs"}.
    points: Py<PyList>,
    /// The summary the CLI prints.
    text: String,
    /// The output folder.
    out: String,
}

/// A what-if study file run into folder out, as dualctl study FILE --out
/// OUT (journaled: resume=True continues it). Releases the GIL; Ctrl-C is
/// seen when the study returns (its journal keeps the finished trials).
#[pyfunction]
#[pyo3(signature = (file, out, threads = None, resume = false, force = false, progress = None))]
fn study(
    py: Python<'_>,
    file: PathBuf,
    out: PathBuf,
    threads: Option<usize>,
    resume: bool,
    force: bool,
    progress: Option<&Bound<'_, PyAny>>,
) -> PyResult<StudyResult> {
    use dualctl_study::design::{Study, StudyOptions};
    use dualctl_study::write::{prepare_out, OutMode};
    let threads = check_threads(threads).map_err(from_config)?;
    let st = guard(|| Study::load(&file).map_err(from_study))?;
    let holds_study = out.join("study.json").exists();
    let mode = if force {
        OutMode::Force
    } else if resume || holds_study {
        OutMode::Resume
    } else {
        OutMode::Fresh
    };
    let dir = guard(|| prepare_out(Some(&out), "study", mode).map_err(from_study))?;
    let cancel = AtomicBool::new(false);
    let done = AtomicU64::new(0);
    let outcome = run_detached(py, &cancel, &done, progress, || {
        dualctl_study::design::run(
            &st,
            &dir,
            &StudyOptions {
                threads,
                resume,
                force,
            },
            &|n, _| done.store(n as u64, Ordering::SeqCst),
        )
    })?
    .map_err(from_study)?;
    study_result(py, &st, &outcome, &dir)
}

/// A what-if study in folder out whose points' trials a front-end runs on
/// its own workers (dualctl.distributed.study): as dualctl study FILE --out
/// OUT, each point a MonteCarloJournal (open_point) in points/NNN, then
/// finish() writes study.csv, pairs.csv, claims.csv, report.md and the
/// figures, byte-identical to the CLI's.
#[pyclass(module = "dualctl._dualctl", frozen)]
pub struct StudyJournal {
    study: dualctl_study::design::Study,
    dir: PathBuf,
    existing: dualctl_study::journal::Existing,
}

#[pymethods]
impl StudyJournal {
    #[new]
    #[pyo3(signature = (file, out, resume = false, force = false))]
    fn new(file: PathBuf, out: PathBuf, resume: bool, force: bool) -> PyResult<Self> {
        use dualctl_study::design::{Study, StudyOptions};
        use dualctl_study::write::{prepare_out, OutMode};
        if resume && force {
            return Err(PyValueError::new_err(
                "resume and force exclude each other (continue the folder's study, or discard it)",
            ));
        }
        let study = guard(|| Study::load(&file).map_err(from_study))?;
        let holds_study = out.join("study.json").exists();
        let mode = if force {
            OutMode::Force
        } else if resume || holds_study {
            OutMode::Resume
        } else {
            OutMode::Fresh
        };
        guard(|| {
            let dir = prepare_out(Some(&out), "study", mode).map_err(from_study)?;
            let options = StudyOptions {
                threads: None,
                resume,
                force,
            };
            let existing =
                dualctl_study::design::open_study(&study, &dir, &options).map_err(|e| {
                    dualctl_study::write::release(&dir);
                    from_study(e)
                })?;
            Ok(Self {
                study,
                dir,
                existing,
            })
        })
    }

    /// The number of points.
    #[getter]
    fn points(&self) -> usize {
        self.study.points.len()
    }

    /// The scenario of point `i` (its trials and seed the study's).
    fn point_scenario(&self, i: usize) -> PyResult<Scenario> {
        self.study
            .points
            .get(i)
            .map(|p| Scenario {
                inner: p.scenario.clone(),
            })
            .ok_or_else(|| {
                PyValueError::new_err(format!(
                    "point {i}: the study has {}",
                    self.study.points.len()
                ))
            })
    }

    /// The Monte Carlo journal of point `i` (points/NNN), resumed when the
    /// study is.
    fn open_point(&self, i: usize) -> PyResult<MonteCarloJournal> {
        let p = self.study.points.get(i).ok_or_else(|| {
            PyValueError::new_err(format!(
                "point {i}: the study has {}",
                self.study.points.len()
            ))
        })?;
        guard(|| {
            let (pdir, mode) = dualctl_study::design::point_dir(&self.dir, i, self.existing)
                .map_err(from_study)?;
            let plan = p.scenario.build().map_err(from_config)?;
            let run = dualctl_study::montecarlo::MonteCarloRun::open(&plan, &pdir, mode, None)
                .map_err(from_study)?;
            Ok(MonteCarloJournal {
                trials: run.total(),
                hash: run.settings_hash(),
                run: std::sync::Mutex::new(Some(run)),
                dir: pdir,
            })
        })
    }

    /// Once every point is finished: the study's outputs; returns a
    /// StudyResult (as study). Releases the folder.
    fn finish(&self, py: Python<'_>) -> PyResult<StudyResult> {
        let outcome = py.detach(|| {
            guard(|| dualctl_study::design::finish(&self.study, &self.dir).map_err(from_study))
        });
        dualctl_study::write::release(&self.dir);
        study_result(py, &self.study, &outcome?, &self.dir)
    }

    /// Releases the folder without finishing (the points' journals stay).
    fn close(&self) {
        dualctl_study::write::release(&self.dir);
    }
}

/// The StudyResult of `outcome`.
fn study_result(
    py: Python<'_>,
    st: &dualctl_study::design::Study,
    outcome: &dualctl_study::design::StudyOutcome,
    dir: &Path,
) -> PyResult<StudyResult> {
    let points = PyList::empty(py);
    for (p, (analysis, rows)) in st.points.iter().zip(&outcome.points) {
        let d = PyDict::new(py);
        let values = PyDict::new(py);
        for (k, v) in &p.values {
            values.set_item(k, json_to_py(py, v)?)?;
        }
        d.set_item("values", values)?;
        d.set_item(
            "stats",
            json_to_py(py, &analysis.to_json_with_faults(&p.scenario.faults))?,
        )?;
        d.set_item("costs", costs_dict(py, rows)?)?;
        points.append(d)?;
    }
    Ok(StudyResult {
        points: points.unbind(),
        text: outcome.text.clone(),
        out: dir.display().to_string(),
    })
}

// ------------------------------------------------------------------- bench

/// For bench/python: the Rust-only time of `Controller.step` (s per call,
/// the median over `repeats` passes) on `inputs`, shape (n, 6): rows
/// [t, x, y, phi, nu_r, nu_l], each pass a fresh controller of `kind`
/// (built outside the timing), the reference sampled from the scenario and
/// the last torque taken as applied, exactly as `Controller.step` does.
#[pyfunction]
#[pyo3(signature = (kind, inputs, repeats = 5, scenario = None))]
fn _time_steps(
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
        .map_err(|_| PyValueError::new_err("inputs: expected shape (n, 6)"))?;
    if rows.iter().any(|r| r.len() != 6) || rows.is_empty() {
        return Err(PyValueError::new_err("inputs: expected shape (n, 6)"));
    }
    let build = || {
        DynController::build_seeded(kind, &plan.settings, &plan.robot, plan.sim.seed)
            .map_err(from_sim_config)
    };
    let mut times = Vec::with_capacity(repeats.max(1));
    for _ in 0..repeats.max(1) {
        let mut c = build()?;
        let t = py.detach(|| {
            let started = std::time::Instant::now();
            let mut last: Option<Wheels> = None;
            for r in &rows {
                let input = StepInput {
                    measurement: Measurement {
                        pose: Pose::new(r[1], r[2], r[3]),
                        nu: Wheels::new(r[4], r[5]),
                        y: None,
                    },
                    reference_now: plan.trajectory.sample(r[0]),
                    reference_next: plan.trajectory.sample(r[0] + plan.settings.period),
                    applied_torque: last,
                };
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

// ------------------------------------------------------------------ module

/// dualctl's compiled core.
#[pymodule]
fn _dualctl(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add("KINDS", PyTuple::new(py, ControllerKind::NAMES)?)?;
    m.add("SAFETY_PRESETS", PyTuple::new(py, SafetyPreset::NAMES)?)?;
    m.add("TIMESERIES_COLUMNS", PyTuple::new(py, TIMESERIES_HEADER)?)?;
    m.add(
        "COSTS_COLUMNS",
        PyTuple::new(
            py,
            dualctl_sim::montecarlo::COSTS_HEADER
                .split(',')
                .collect::<Vec<_>>(),
        )?,
    )?;
    m.add("ConfigError", py.get_type::<ConfigError>())?;
    m.add_class::<Scenario>()?;
    m.add_class::<Robot>()?;
    m.add_class::<Diagnostics>()?;
    m.add_class::<Controller>()?;
    m.add_class::<Plant>()?;
    m.add_class::<Run>()?;
    m.add_class::<MonteCarloResult>()?;
    m.add_class::<StudyResult>()?;
    m.add_class::<MonteCarloJournal>()?;
    m.add_class::<StudyJournal>()?;
    m.add_function(wrap_pyfunction!(_run_trials, m)?)?;
    m.add_function(wrap_pyfunction!(simulate, m)?)?;
    m.add_function(wrap_pyfunction!(montecarlo, m)?)?;
    m.add_function(wrap_pyfunction!(study, m)?)?;
    m.add_function(wrap_pyfunction!(_time_steps, m)?)?;
    Ok(())
}
