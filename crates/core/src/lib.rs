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
//! [`ConfigError::key`]). It must not allocate, do I/O, draw random numbers
//! or know of files, scenarios or front-ends: it builds `no_std`, and its
//! optional `serde` feature only derives (de)serialisation of the
//! configuration and diagnostic types.
#![cfg_attr(not(feature = "std"), no_std)]
#![deny(missing_docs)]
#![warn(clippy::std_instead_of_core, clippy::std_instead_of_alloc)]

pub mod adaptive;
pub mod computed_torque;
pub mod controller;
pub mod error;
pub mod estimator;
pub mod kinematic;
pub mod law;
pub mod math;
pub mod mlp;
pub mod robot;
pub mod safety;
pub mod tracking;

pub use adaptive::{AdaptiveController, AdaptiveDynamics, EkfController, UtController};
pub use computed_torque::ComputedTorque;
pub use controller::{
    Controller, DynamicController, DynamicInput, Measurement, RefSample, ReferenceTrajectory,
    StepDiagnostics, StepInput, StepOutput, TrackingController, UpdateStatus,
};
pub use error::ConfigError;
pub use estimator::{
    EkfPredictor, EstimatorConfig, Gate, ParameterEstimator, UkfParams, UkfPredictor,
};
pub use kinematic::{KinematicController, KinematicGains};
pub use law::{DualLaw, Mode, PredictiveMoments};
pub use mlp::Mlp;
pub use robot::{Friction, Robot, RobotParams};
pub use safety::{FaultCounters, SafetyConfig};
