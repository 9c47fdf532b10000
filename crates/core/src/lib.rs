//! # dualctl-core
//!
//! The allocation-free, `no_std` heart of **dualctl**, a reference
//! implementation of
//!
//! > M. K. Bugeja and S. G. Fabri, "Unscented Transform-based Dual Adaptive
//! > Control for Mobile Robots: Comparative Analysis and Experimental
//! > Validation".
//!
//! Everything a control step needs lives here, in fixed-size
//! [`nalgebra`] types:
//!
//! | paper | item |
//! |---|---|
//! | robot model (1)–(7), Table I | [`robot`] |
//! | tracking error (8) | [`tracking`] |
//! | Kanayama kinematic law (9), Remark III.1 | [`kinematic`] |
//! | computed torque (10) | [`computed_torque`] |
//! | MLP (11)–(12), model (13)–(15) | [`mlp`] |
//! | EKF predictor (Algorithm III.1), UKF predictor (Algorithm III.2) | [`estimator`] |
//! | dual laws (18), (25) and modes (Remark III.4) | [`law`] |
//! | the composed adaptive controller | [`adaptive`], [`controller`] |
//! | baselines beyond the paper: wheel-speed PI, CE computed torque with RLS (issue 29) | [`pi`], [`rls`] |
//!
//! ## Quick start
//! A UT-DUA controller (Kanayama kinematics, the UKF predictor of
//! Algorithm III.2, the dual law (25)) in your own 200 Hz loop, here on a
//! toy plant (Euler steps of the Lagrangian model (1)+(5) of a loaded
//! Neurobot) tracking a 1 m circle at 0.3 m/s:
//!
//! ```
//! use dualctl_core::math::{ParamVec, Pose, Wheels};
//! use dualctl_core::*;
//!
//! let period = 0.005;
//! let geometry = RobotParams::neurobot();
//! let z0 = ParamVec::<27>::from_fn(|i, _| 0.05 * (i as f64 * 2.3).sin());
//! let estimator = UkfPredictor::<5, 27>::new(EstimatorConfig::default(), UkfParams::experiment(27), z0)?;
//! let dynamics = AdaptiveDynamics::new(estimator, DualLaw::paper(Mode::Dual)?)
//!     .with_safety(SafetyConfig::robust());
//! let kinematic = KinematicController::new(KinematicGains::default(), &geometry);
//! let mut controller = TrackingController::new(kinematic, dynamics)
//!     .with_torque_limit(Some(6.0))?
//!     .with_period(period)?;
//!
//! // The plant: the Neurobot with a 4 kg load (your hardware in a real loop).
//! let robot = Robot { params: geometry.with_point_load(4.0, 0.1)?, friction: Friction::new(0.2, 0.3)? };
//! let reference = |t: f64| RefSample {
//!     pose: Pose::new((0.3 * t).sin(), 1.0 - (0.3 * t).cos(), 0.3 * t),
//!     v: 0.3,
//!     omega: 0.3,
//! };
//! let (mut pose, mut nu) = (Pose::new(0.0, -0.1, 0.0), Wheels::zeros());
//! for k in 0..4000 {
//!     let t = k as f64 * period;
//!     let measurement = Measurement { pose, nu, y: None };
//!     let input = StepInput { measurement, reference_now: reference(t), reference_next: reference(t + period), applied_torque: None };
//!     let tau = controller.step_at(t, &input).torque; // always finite
//!     for _ in 0..5 {
//!         pose += robot.params.pose_rate(&pose, &nu) * (period / 5.0);
//!         nu += robot.wheel_acceleration(&nu, &tau) * (period / 5.0);
//!     }
//! }
//! let error = (reference(20.0).pose - pose).xy().norm();
//! assert!(error < 0.05, "tracking error after 20 s: {error} m");
//! # Ok::<(), dualctl_core::RangeError>(())
//! ```
//!
//! `cargo run -p dualctl-core --example own_loop` is the same loop with
//! printing; the simulator, scenarios and studies are in `dualctl-sim` and
//! `dualctl-study`.
//!
//! ## Glossary of symbols
//! - `ν = [ν_r, ν_l]ᵀ` wheel angular velocities (rad/s), `τ` wheel torques (N m);
//! - `p = [x, y, φ]ᵀ` pose (m, m, rad), `e` tracking error (8);
//! - `T` control period (s); `f`, `G` the discrete model (7);
//! - `x = [ν_r, ν_l, 1]ᵀ` MLP input, `z = [ŵ₁, ŵ₂, â, ĝ₁, ĝ₂]` its parameters,
//!   `L` neurons, `N = 5L + 2` parameters;
//! - `P` parameter covariance, `Q_ρ`, `R_ε` process and measurement noise;
//! - `Q₁`, `Q₂`, `Q₃` the weights of the innovation cost (17), `Q₄ = Q₁ + Q₃`.
//!
//! All quantities are SI; angles are radians, wrapped to `(−π, π]`.
//!
//! ## What this crate owns, and what it must not do
//! It owns the control mathematics of one step: the model, the network,
//! the estimators, the laws, the protection layers and the configuration
//! types with their ranges (`validate()` on each, the field named in
//! [`RangeError::key`]). It must not allocate, do I/O, draw random numbers
//! or know of files, scenarios or front-ends: it builds `no_std`, and its
//! optional `serde` feature only derives (de)serialisation of the
//! configuration and diagnostic types.
#![cfg_attr(not(feature = "std"), no_std)]
#![deny(missing_docs)]
#![warn(clippy::std_instead_of_core, clippy::std_instead_of_alloc)]

pub mod adaptive;
pub mod change;
pub mod computed_torque;
pub mod controller;
pub mod counters;
pub mod error;
pub mod estimator;
pub mod kinematic;
pub mod law;
pub mod math;
pub mod mlp;
pub mod pi;
pub mod rls;
pub mod robot;
pub mod safety;
pub mod simd;
pub mod tracking;
pub mod vexp;

pub use adaptive::{AdaptiveController, AdaptiveDynamics, EkfController, UtController};
pub use computed_torque::ComputedTorque;
pub use controller::{
    Controller, DynamicController, DynamicInput, Measurement, RefSample, ReferenceTrajectory,
    StepDiagnostics, StepInput, StepOutput, TrackingController, UpdateStatus,
};
pub use error::RangeError;
pub use estimator::{
    EkfPredictor, EstimatorConfig, Gate, ParameterEstimator, UkfParams, UkfPredictor,
};
pub use kinematic::{KinematicController, KinematicGains};
pub use law::{DualLaw, Mode, PredictiveMoments};
pub use mlp::Mlp;
pub use pi::{PiGains, WheelPi};
pub use rls::{CeRls, RigidRegressor, Rls};
pub use robot::{Dynamics, Friction, Robot, RobotParams};
pub use safety::{FaultCounters, SafetyConfig};
