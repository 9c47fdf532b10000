//! `Robot`: the parameters of Table I and viscous wheel friction. The
//! parameters are listed once (`robot_methods!`): the constructor's
//! arguments, the getters and the repr are written from that list.

use crate::convert::{json_to_py, wheels};
use crate::errors::from_core_config;
use dualctl_core::{Robot as CoreRobot, RobotParams};
use dualctl_study::Scenario as StudyScenario;
use pyo3::prelude::*;

/// A differential-drive robot: the parameters of Table I (m, kg, kg m^2)
/// and viscous wheel friction (N m s/rad). Immutable.
#[pyclass(module = "dualctl._dualctl", frozen, eq)]
#[derive(Clone, PartialEq)]
pub struct Robot {
    pub(crate) inner: CoreRobot,
}

impl Robot {
    /// `params` with `friction` (F_r, F_l), default Neurobot's, validated.
    fn with_params(params: RobotParams, friction: Option<&Bound<'_, PyAny>>) -> PyResult<Self> {
        let friction = friction
            .map(|f| wheels(f, "friction").map(|w| (w[0], w[1])))
            .transpose()?;
        let base = Self::neurobot().inner.friction;
        let friction = friction.unwrap_or((base.right, base.left));
        params.validate().map_err(from_core_config)?;
        let friction =
            dualctl_core::Friction::new(friction.0, friction.1).map_err(from_core_config)?;
        Ok(Self {
            inner: CoreRobot { params, friction },
        })
    }
}

/// The `#[pymethods]` of `Robot`: for each parameter of `params { .. }`
/// (a field of [`RobotParams`], with its doc) a constructor argument
/// (default: Neurobot's), a getter and a field of the repr; then the
/// methods that follow.
macro_rules! robot_methods {
    (
        params { $( $(#[doc = $doc:literal])* $name:ident, )* }
        $($methods:tt)*
    ) => {
        #[pymethods]
        impl Robot {
            #[new]
            #[allow(non_snake_case, clippy::too_many_arguments)]
            #[pyo3(signature = ($($name = None,)* friction = None))]
            fn new($($name: Option<f64>,)* friction: Option<&Bound<'_, PyAny>>) -> PyResult<Self> {
                // A parameter left out is Neurobot's (the default scenario's
                // robot): Table I is written once, in the core and the
                // scenario defaults.
                let base = Self::neurobot().inner.params;
                let params = RobotParams {
                    $($name: $name.unwrap_or(base.$name),)*
                };
                Self::with_params(params, friction)
            }

            $(
                $(#[doc = $doc])*
                #[getter]
                #[allow(non_snake_case)]
                fn $name(&self) -> f64 {
                    self.inner.params.$name
                }
            )*

            fn __repr__(&self) -> String {
                let p = &self.inner.params;
                let (fr, fl) = self.friction();
                let fields = [$(format!(concat!(stringify!($name), "={}"), p.$name)),*];
                format!("Robot({}, friction=({fr}, {fl}))", fields.join(", "))
            }

            $($methods)*
        }
    };
}

robot_methods! {
    params {
        /// Wheel radius (m).
        r,
        /// Half axle length (m).
        b,
        /// Axle midpoint to centre of mass, forward positive (m).
        d,
        /// Platform mass (kg).
        m_c,
        /// Mass of each wheel (kg).
        m_w,
        /// Platform inertia about its centre of mass (kg m^2).
        I_c,
        /// Wheel inertia about the axle (kg m^2).
        I_w,
        /// Wheel inertia about a diameter (kg m^2).
        I_m,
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

    /// Viscous friction (F_r, F_l) (N m s/rad).
    #[getter]
    fn friction(&self) -> (f64, f64) {
        let f = self.inner.friction;
        (f.right, f.left)
    }

    /// The robot as a dict (the fields of run.json's robot).
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        json_to_py(py, &dualctl_study::output::RobotJson::from(&self.inner))
    }
}
