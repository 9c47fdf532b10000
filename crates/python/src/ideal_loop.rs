//! `_IdealLoop`: the closed loop of `simulate` (and of a Monte Carlo
//! trial) on the ideal plant, one control instant at a time, with the
//! controller left to the caller (`dualctl.gym`'s environment: the
//! policy chooses the torque). The same plant, start, measurement-noise
//! stream, cost and divergence rule as `dualctl_sim::Session`, so that a
//! loop driven by a `Controller` of the same scenario equals `simulate`
//! (or the trial's row of `montecarlo`) bit for bit.
//!
//! `Session::step` does one instant whole (measure, control, advance);
//! here it is cut where the controller runs: `begin` is its part before
//! the control step (the reference, the noise draw, the pose error and the
//! cost, which do not depend on the torque), `step` the part after it (the
//! advance and the divergence check), then `begin` of the next instant.

use crate::built::{build, prior_estimate};
use crate::convert::{finite, reference_row, wheels};
use crate::errors::{from_config, from_sim_config, guard};
use crate::robot::Robot;
use crate::scenario::{plan_steps, Scenario};
use dualctl_core::math::Wheels;
use dualctl_core::tracking::pose_error;
use dualctl_core::{RefSample, ReferenceTrajectory, RobotParams};
use dualctl_sim::plant::PlantState;
use dualctl_sim::rng::{stream, trial_seed, Stream};
use dualctl_sim::run::InitialSpeed;
use dualctl_sim::session::Plant as _;
use dualctl_sim::{ControllerKind, IdealPlant, TrialParams};
use dualctl_study::config::Plan;
use dualctl_study::ConfigError as StudyConfigError;
use numpy::{PyArray1, PyArray2};
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use rand_chacha::ChaCha8Rng;

/// The closed loop of `simulate` on the ideal plant, stepped by the caller:
/// `_IdealLoop(scenario=None, trial=None, seed=None)`.
#[pyclass(module = "dualctl._dualctl", name = "_IdealLoop")]
pub struct IdealLoop {
    plan: Plan,
    plant: IdealPlant,
    state: PlantState,
    previous_nu: Wheels,
    applied: Option<Wheels>,
    noise: ChaCha8Rng,
    period: f64,
    steps: usize,
    k: usize,
    ref_now: RefSample,
    ref_next: RefSample,
    nu_meas: Wheels,
    y: Option<Wheels>,
    perr: f64,
    cost: f64,
    max_pose_error: f64,
    max_torque: f64,
    diverged_at: Option<f64>,
    finished: bool,
    seed: u64,
    trial: Option<TrialParams>,
    index: Option<u64>,
    z0: Option<Vec<f64>>,
}

/// `sc` with the robot of a Monte Carlo trial (`loaded_robot`: Neurobot's
/// Table I with the trial's load and friction) and zero initial error,
/// as `TrialSetup` runs it.
fn trial_scenario(sc: &dualctl_study::Scenario, t: &TrialParams) -> dualctl_study::Scenario {
    let mut s = sc.clone();
    let p = RobotParams::neurobot();
    let r = &mut s.robot;
    (r.r, r.b, r.d, r.m_c, r.m_w) = (p.r, p.b, p.d, p.m_c, p.m_w);
    (r.I_c, r.I_w, r.I_m) = (p.I_c, p.I_w, p.I_m);
    r.load_mass = t.load_mass;
    r.load_offset = t.load_offset;
    r.friction = [t.friction_r, t.friction_l];
    s.simulation.initial_error = [0.0; 3];
    s
}

impl IdealLoop {
    /// The part of instant `k` before its control step (`Session::step_with`
    /// up to the controller, and the cost it adds after it).
    fn begin(&mut self) {
        let t = self.k as f64 * self.period;
        self.ref_now = self.plan.trajectory.sample(t);
        self.ref_next = self.plan.trajectory.sample(t + self.period);
        let (nu, y) = self
            .plant
            .measure(&self.state, &self.previous_nu, &mut self.noise);
        self.nu_meas = nu;
        self.y = if self.k == 0 { None } else { y };
        let perr = pose_error(&self.ref_now.pose, &self.state.pose).norm();
        self.perr = perr;
        if self.k >= 1 {
            let cost = self.cost + perr * perr;
            if cost.is_finite() {
                self.cost = cost;
            } else {
                self.diverged_at = Some(t);
                self.finished = true;
            }
        }
        self.max_pose_error = self.max_pose_error.max(perr);
    }

    fn t(&self) -> f64 {
        self.k as f64 * self.period
    }
}

#[pymethods]
impl IdealLoop {
    /// The run of `simulate(kind, scenario, seed)` (`trial=None`: the
    /// scenario's robot, start and duration, noise of `seed`, default
    /// `simulation.seed`), or of Monte Carlo trial `trial` of `scenario`
    /// (its robot, seed and prior draw; zero initial error). A scenario
    /// with `faults` is refused (this loop injects none).
    #[new]
    #[pyo3(signature = (scenario = None, trial = None, seed = None))]
    fn new(scenario: Option<&Scenario>, trial: Option<u64>, seed: Option<u64>) -> PyResult<Self> {
        let mut sc = Scenario::of(scenario);
        if !sc.faults.is_empty() {
            return Err(from_config(StudyConfigError {
                key: "faults".into(),
                value: format!("{:?}", sc.faults),
                allowed: "empty: dualctl.gym's environments inject no faults (use dualctl.simulate or dualctl.montecarlo for fault studies)".into(),
            }));
        }
        if trial.is_some() && seed.is_some() {
            return Err(PyValueError::new_err(
                "_IdealLoop: give trial or seed, not both (a trial has its own seed)",
            ));
        }
        let (plan, seed, params) = match trial {
            None => {
                if let Some(s) = seed {
                    sc.simulation.seed = s;
                }
                let plan = sc.build().map_err(from_config)?;
                let seed = plan.sim().seed;
                (plan, seed, None)
            }
            Some(i) => {
                let base = sc.build().map_err(from_config)?;
                let seed = trial_seed(base.sim().seed, i);
                let t = TrialParams::draw(seed, &base.ranges());
                let plan = trial_scenario(&sc, &t).build().map_err(from_config)?;
                let robot = t.robot().map_err(from_sim_config)?;
                if plan.robot != robot {
                    return Err(PyRuntimeError::new_err(
                        "internal error in dualctl (please report): the trial's scenario robot is not its drawn robot",
                    ));
                }
                (plan, seed, Some(t))
            }
        };
        guard(|| {
            let steps = plan_steps(&plan)?;
            let sim = plan.sim();
            let plant = IdealPlant::new(
                plan.robot,
                sim.integrator,
                sim.period,
                sim.noise_std,
                sim.noise_mode,
            )
            .and_then(|p| p.with_divergence_speed(sim.divergence_speed))
            .map_err(from_sim_config)?;
            // Session::new and with_initial_speed.
            let r0 = plan.trajectory.sample(0.0);
            let mut state = plant.initial_state(r0.pose - sim.initial_error, Wheels::zeros());
            if sim.initial_speed == InitialSpeed::Reference {
                let nu = plant.robot().params.wheel_speeds(r0.v, r0.omega);
                state = plant.initial_state(state.pose, nu);
            }
            let z0 = match params {
                Some(_) => {
                    let c = build(ControllerKind::UtDua, &plan, seed)?;
                    Some(prior_estimate(&c).0)
                }
                None => None,
            };
            let mut l = Self {
                previous_nu: state.nu,
                state,
                plant,
                applied: None,
                noise: stream(seed, Stream::Noise),
                period: sim.period,
                steps,
                k: 0,
                ref_now: r0,
                ref_next: r0,
                nu_meas: Wheels::zeros(),
                y: None,
                perr: 0.0,
                cost: 0.0,
                max_pose_error: 0.0,
                max_torque: 0.0,
                diverged_at: None,
                finished: false,
                seed,
                trial: params,
                index: trial,
                z0,
                plan,
            };
            l.begin();
            Ok(l)
        })
    }

    /// Holds `torque` (tau_r, tau_l) N m over the period of instant k, then
    /// begins instant k + 1: returns the squared pose error it adds to the
    /// cost, or None when the run ended instead (diverged, or k was k_end).
    fn step(&mut self, torque: &Bound<'_, PyAny>) -> PyResult<Option<f64>> {
        let tau = wheels(torque, "torque")?;
        for v in tau.iter() {
            finite(*v, "torque", "finite (N m)")?;
        }
        if self.finished {
            return Err(PyRuntimeError::new_err(
                "the run is over (diverged or past k_end): make a new loop",
            ));
        }
        guard(|| {
            self.max_torque = self.max_torque.max(tau.norm());
            self.previous_nu = self.state.nu;
            let delivered = self.plant.advance(&mut self.state, &tau);
            self.applied = self.plant.report(&delivered);
            if self.k == self.steps {
                self.finished = true;
            } else if !self.plant.is_sane(&self.state) {
                self.diverged_at = Some(self.t() + self.period);
                self.finished = true;
            }
            self.k += 1;
            if self.finished {
                // The diverged (or past-the-end) state at its instant: the
                // reference and pose error of t_k, no noise drawn, no cost.
                let t = self.t();
                self.ref_now = self.plan.trajectory.sample(t);
                self.ref_next = self.plan.trajectory.sample(t + self.period);
                self.perr = pose_error(&self.ref_now.pose, &self.state.pose).norm();
                return Ok(None);
            }
            self.begin();
            Ok((!self.finished).then_some(self.perr * self.perr))
        })
    }

    /// The instant k (0 ..= k_end).
    #[getter]
    fn k(&self) -> usize {
        self.k
    }
    /// Its time t_k = k T (s).
    #[getter]
    fn get_t(&self) -> f64 {
        self.t()
    }
    /// The last instant's index.
    #[getter]
    fn k_end(&self) -> usize {
        self.steps
    }
    /// The control period T (s).
    #[getter]
    fn period(&self) -> f64 {
        self.period
    }
    /// Whether the run is over (diverged, or stepped past k_end).
    #[getter]
    fn finished(&self) -> bool {
        self.finished
    }
    /// Whether the run diverged.
    #[getter]
    fn diverged(&self) -> bool {
        self.diverged_at.is_some()
    }
    /// When it diverged (s), or None.
    #[getter]
    fn diverged_at(&self) -> Option<f64> {
        self.diverged_at
    }
    /// C(k) so far, inf once diverged.
    #[getter]
    fn cost(&self) -> f64 {
        if self.diverged_at.is_some() {
            f64::INFINITY
        } else {
            self.cost
        }
    }
    /// The finite sum so far.
    #[getter]
    fn partial_cost(&self) -> f64 {
        self.cost
    }
    /// ||p_r - p|| at instant k (heading wrapped).
    #[getter]
    fn pose_error(&self) -> f64 {
        self.perr
    }
    /// Largest pose error norm so far.
    #[getter]
    fn max_pose_error(&self) -> f64 {
        self.max_pose_error
    }
    /// Largest torque norm held so far (N m).
    #[getter]
    fn max_torque(&self) -> f64 {
        self.max_torque
    }
    /// The noise seed (a trial's own seed).
    #[getter]
    fn seed(&self) -> u64 {
        self.seed
    }
    /// The Monte Carlo trial's index, or None.
    #[getter]
    fn trial(&self) -> Option<u64> {
        self.index
    }
    /// The trial's draws (load_mass, load_offset, friction_r, friction_l), or None.
    #[getter]
    fn trial_params(&self) -> Option<(f64, f64, f64, f64)> {
        self.trial
            .map(|t| (t.load_mass, t.load_offset, t.friction_r, t.friction_l))
    }
    /// The trial's prior draw z0, or None (not a trial: the prior draw of
    /// the scenario's seed, as Controller(kind, scenario) makes it).
    #[getter]
    fn z0<'py>(&self, py: Python<'py>) -> Option<Bound<'py, PyArray1<f64>>> {
        self.z0.as_ref().map(|z| PyArray1::from_slice(py, z))
    }
    /// The scenario of the run's controllers (a trial's robot).
    #[getter]
    fn scenario(&self) -> Scenario {
        Scenario {
            inner: self.plan.scenario.clone(),
        }
    }
    /// The simulated robot.
    #[getter]
    fn robot(&self) -> Robot {
        Robot {
            inner: *self.plant.robot(),
        }
    }
    /// The true pose (x m, y m, phi rad) at instant k.
    #[getter]
    fn pose<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, self.state.pose.as_slice())
    }
    /// The true wheel speeds (right, left) rad/s.
    #[getter]
    fn nu<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, self.state.nu.as_slice())
    }
    /// The measured wheel speeds the controller sees at instant k.
    #[getter]
    fn nu_measured<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, self.nu_meas.as_slice())
    }
    /// The output measurement y_k (noise_mode = "output", k >= 1), or None.
    #[getter]
    fn y<'py>(&self, py: Python<'py>) -> Option<Bound<'py, PyArray1<f64>>> {
        self.y.map(|y| PyArray1::from_slice(py, y.as_slice()))
    }
    /// p_r - p at instant k (m, m, rad; heading wrapped to (-pi, pi]).
    #[getter]
    fn error<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        let e = pose_error(&self.ref_now.pose, &self.state.pose);
        PyArray1::from_slice(py, e.as_slice())
    }
    /// The reference at t_k and t_k + T, shape (2, 5).
    #[getter]
    fn reference<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let rows = vec![
            reference_row(&self.ref_now).to_vec(),
            reference_row(&self.ref_next).to_vec(),
        ];
        PyArray2::from_vec2(py, &rows).map_err(|e| PyRuntimeError::new_err(e.to_string()))
    }
    /// The torque the plant reports for the last period (N m), None at k = 0.
    #[getter]
    fn applied_torque<'py>(&self, py: Python<'py>) -> Option<Bound<'py, PyArray1<f64>>> {
        self.applied.map(|a| PyArray1::from_slice(py, a.as_slice()))
    }
    /// Whether the plant state is finite and plausible.
    fn is_sane(&self) -> bool {
        self.plant.is_sane(&self.state)
    }

    fn __repr__(&self) -> String {
        format!(
            "_IdealLoop(k={}, k_end={}, seed={}, trial={:?})",
            self.k, self.steps, self.seed, self.index
        )
    }
}
