//! `Plant`: the ideal Lagrangian plant (1)+(5) of `dualctl_sim`, for a
//! loop written in Python.

use crate::convert::{finite, pose, wheels, wheels_or_zero};
use crate::errors::{from_config, guard};
use crate::robot::Robot;
use crate::scenario::Scenario;
use dualctl_core::math::{Pose, Wheels};
use dualctl_core::{ReferenceTrajectory, Robot as CoreRobot};
use dualctl_sim::plant::{Integrator, PlantState};
use dualctl_sim::run::InitialSpeed;
use dualctl_study::Scenario as StudyScenario;
use numpy::PyArray1;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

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

/// A finite state, the heading wrapped.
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
    // substeps' default is simulation.substeps' (a Python test checks it).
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
        let n = wheels_or_zero(nu, "nu")?;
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
        let nu = match plan.sim().initial_speed {
            InitialSpeed::Rest => Wheels::zeros(),
            InitialSpeed::Reference => plan.robot.params.wheel_speeds(r0.v, r0.omega),
        };
        Ok(Self {
            robot: plan.robot,
            integrator: plan.sim().integrator,
            state: plant_state(r0.pose - plan.sim().initial_error, nu)?,
            divergence_speed: plan.sim().divergence_speed,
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
        self.state = plant_state(self::pose(pose, "pose")?, wheels_or_zero(nu, "nu")?)?;
        Ok(())
    }
    /// Whether the state is finite and plausible (simulate's divergence test).
    fn is_sane(&self) -> bool {
        self.state.is_sane_below(self.divergence_speed)
    }
}
