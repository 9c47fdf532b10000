//! `Scenario`: every setting of a study, built and validated by
//! `dualctl_study::config` (the CLI's keys, ranges and messages), and the
//! MuJoCo plant's view of it (`experiment_setup`).

use crate::built::prior_estimate;
use crate::convert::{finite, json_to_py, named, numbers, reference_row, to_toml};
use crate::errors::{from_config, from_file, from_sim_config, from_study, guard};
use crate::robot::Robot;
use dualctl_core::ReferenceTrajectory;
use dualctl_sim::ControllerKind;
use dualctl_study::config::Plan;
use dualctl_study::Scenario as StudyScenario;
use numpy::{PyArray1, PyArray2};
use pyo3::exceptions::{PyOSError, PyRuntimeError, PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use std::path::{Path, PathBuf};

/// A scenario: every setting of a study (the TOML schema of `dualctl
/// scenario default`), validated with the same ranges and messages as the
/// CLI. Immutable: `with_values` returns a new scenario.
#[pyclass(module = "dualctl._dualctl", frozen, eq)]
#[derive(Clone, PartialEq)]
pub struct Scenario {
    pub(crate) inner: StudyScenario,
}

impl Scenario {
    /// The plan of this scenario.
    pub(crate) fn plan(&self) -> PyResult<Plan> {
        self.inner.build().map_err(from_config)
    }

    /// `s`, or the default scenario.
    pub(crate) fn of(s: Option<&Scenario>) -> StudyScenario {
        s.map(|s| s.inner.clone()).unwrap_or_default()
    }

    /// A scenario file's text, read and validated; errors name `name`.
    fn from_text(name: &Path, text: &str) -> PyResult<Self> {
        guard(|| {
            StudyScenario::from_file_text(name, text)
                .map(|inner| Self { inner })
                .map_err(from_file)
        })
    }
}

/// k_end of `plan`: a run has steps + 1 control instants.
pub(crate) fn plan_steps(plan: &Plan) -> PyResult<usize> {
    dualctl_sim::session::step_count(plan.settings.period, plan.sim().duration)
        .map_err(from_sim_config)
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
        let text = dualctl_study::output::read::read_text(
            &path,
            dualctl_study::output::read::SETTINGS_CAP,
            "scenario file",
        )
        .map_err(|e| PyOSError::new_err(format!("cannot read scenario: {e}")))?;
        Self::from_text(&path, &text)
    }

    /// Parses and validates TOML text; errors name `name` as the file.
    #[staticmethod]
    #[pyo3(signature = (text, name = "<string>"))]
    fn from_toml_str(text: &str, name: &str) -> PyResult<Self> {
        Self::from_text(Path::new(name), text)
    }

    /// A scenario from a nested dict shaped like the TOML file; missing keys
    /// take their defaults, unknown keys are errors.
    #[staticmethod]
    fn from_dict(d: &Bound<'_, PyDict>) -> PyResult<Self> {
        let v = to_toml(d.as_any(), "")?;
        // Through the TOML text, so that the messages are a file's.
        let text = toml::to_string(&v).map_err(|e| PyValueError::new_err(e.to_string()))?;
        Self::from_text(Path::new("<dict>"), &text)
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
            sc.validate().map_err(from_config)?;
            Ok(Scenario { inner: sc })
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
        Ok(PyArray1::from_slice(py, &reference_row(&traj.sample(t))))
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
            .map(|&t| reference_row(&traj.sample(t)).to_vec())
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
        Ok(self.plan()?.sim().duration)
    }

    /// k_end, the last step's index: a run has k_end + 1 control instants.
    #[getter]
    fn k_end(&self) -> PyResult<usize> {
        plan_steps(&self.plan()?)
    }

    /// The control instants of a run, k_end + 1: run.json's
    /// `settings.steps`.
    #[getter]
    fn instants(&self) -> PyResult<usize> {
        Ok(plan_steps(&self.plan()?)? + 1)
    }

    /// Deprecated: k_end (run.json's steps is instants); use k_end or
    /// instants.
    #[getter]
    fn steps(&self, py: Python<'_>) -> PyResult<usize> {
        crate::errors::deprecated_steps(py, "Scenario", plan_steps(&self.plan()?)?)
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
        dualctl_study::experiment::mujoco_setup::check_no_faults(&self.inner)
            .map_err(from_config)?;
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
        let seed = dualctl_sim::rng::trial_seed(plan.sim().seed, index);
        let t = dualctl_sim::TrialParams::draw(seed, &plan.ranges());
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
        let c = crate::built::build(ControllerKind::UtDua, &plan, seed)?;
        let (z0, _) = prior_estimate(&c);
        d.set_item("z0", PyArray1::from_vec(py, z0))?;
        Ok(d)
    }

    /// The prior draw z0 (N = 5 L + 2 entries) of a run seeded `seed`, any
    /// 64-bit seed (a Monte Carlo trial's, as a Python controller's
    /// `reset(scenario, seed)` gets it): the adaptive controllers' initial
    /// estimate, as `Controller(kind, scenario, seed=seed)` draws it for a
    /// seed up to 2^63 - 1.
    fn prior_draw<'py>(&self, py: Python<'py>, seed: u64) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let plan = self.plan()?;
        let c = crate::built::build(ControllerKind::UtDua, &plan, seed)?;
        let (z0, _) = prior_estimate(&c);
        Ok(PyArray1::from_vec(py, z0))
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
/// `dualctl_study::experiment::mujoco_setup::MujocoExperiment`, with `scenario` a Scenario,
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
        dualctl_study::experiment::mujoco_setup::experiment_setup(
            sc,
            w,
            seed.unwrap_or(sc.simulation.seed),
        )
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
