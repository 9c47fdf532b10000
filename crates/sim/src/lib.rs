//! # dualctl-sim
//!
//! The simulation side of dualctl: the continuous-time plant (1)+(5)
//! integrated between control instants with the torque held (zero-order
//! hold), the realistic Neurobot plant of Section IV-B, the reference
//! trajectories, injected faults, the eight controllers of the paper as
//! configurations, closed-loop runs with seeded measurement noise, and the
//! per-trial draws of the Monte Carlo study and the sweeps.
//!
//! ## What this crate owns, and what it must not do
//! It owns everything that *computes* a run: plants, trajectories, faults,
//! controllers as configurations of `dualctl-core`, the closed loop, the
//! seeded random streams and the trial draws. It does **no file I/O** and
//! knows nothing of scenario files, output folders, statistics, figures or
//! command-line flags: those belong to `dualctl-study` (configuration
//! schema, journals, analysis, writers, figures) and `dualctl` (the CLI).
//! Option enums get their names from one place ([`named_enum!`]).
#![deny(missing_docs)]

pub mod controllers;
pub mod custom;
pub mod experiment;
pub mod faults;
pub mod fixed;
pub mod montecarlo;
pub mod names;
pub mod overhead;
pub mod plant;
pub mod probing;
pub mod realistic;
pub mod record;
pub mod rng;
pub mod run;
pub mod session;
pub mod trajectory;
pub mod trial;

pub use controllers::{
    AnyController, ControllerKind, ControllerSettings, DynController, SafetyPreset,
};
pub use custom::{ControllerFactory, ControllerId, CustomControllers, TrialContext};
pub use faults::{Fault, FaultKind};
pub use plant::{Integrator, PlantState};
pub use run::{
    simulate, simulate_observed, simulate_until, simulate_with, NoiseMode, SimConfig, SimResult,
    StepRecord,
};
pub use session::{Delivered, Hook, IdealPlant, Plant, RealisticLoop, Session};
pub use trajectory::{SampledReference, Trajectory, TrajectoryKind};
pub use trial::{TrialParams, TrialRanges, TrialSetup};
