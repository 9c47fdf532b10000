//! # dualctl-ffi
//!
//! dualctl's C ABI: any of the paper's eight controllers (UT-DUA, …) in a C
//! or C++ control loop on a host — a ros2_control controller's `update()`
//! or any program with an operating system: it is built on `std` (not a
//! firmware or micro-ROS library; only `dualctl-core` is `no_std`). The header
//! `include/dualctl.h` is generated from this crate's modules (and the
//! core's `counters.rs`) by cbindgen (`scripts/header.sh`; CI fails when
//! it differs), and
//! `include/dualctl.hpp` is a header-only C++17 wrapper over it.
//!
//! ## What this crate owns, and what it must not do
//! It converts: C structs to the study layer's [`Scenario`] and the core's
//! [`StepInput`], and the core's [`StepOutput`] back to a C struct. Every
//! setting is validated by `dualctl_study` ([`Scenario::build`], the same
//! keys, ranges and messages as a scenario file); every controller is
//! `dualctl_sim`'s [`DynController`], built exactly as the Python package
//! and the CLI build it. It keeps no second copy of a default, a range or a
//! message.
//!
//! ## Contract of every function
//! - Every fallible call returns a [`dualctl_status`]; [`DUALCTL_OK`]
//!   is 0. On an error, [`dualctl_last_error`] gives this thread's message
//!   (thread-local; a successful call leaves it as it was).
//! - A NULL pointer, a struct whose `size` is neither `sizeof` of this
//!   version's struct nor an older version's (`dualctl_config` of ABI 1:
//!   the fields it lacks take their defaults), or a rejected setting is an
//!   error code, never a crash. No Rust panic crosses the boundary: a panic (a bug) becomes
//!   [`DUALCTL_ERR_INTERNAL`], and the handle it happened on refuses
//!   every later step.
//! - Outputs are written only on `DUALCTL_OK`.
//!
//! ## Threads and real time
//! A handle is not synchronised: calls on **one** handle must not overlap
//! (one control thread, or your own lock). Calls on **different** handles
//! may run concurrently on any threads, and a handle may move between
//! threads. [`dualctl_config_default`], [`dualctl_version`] and
//! [`dualctl_last_error`] may be called from any thread at any time.
//!
//! [`dualctl_controller_step`], [`dualctl_controller_reset`],
//! [`dualctl_controller_reset_estimate`], [`dualctl_controller_estimate`],
//! [`dualctl_trajectory_sample`] and [`dualctl_trajectory_reference`]
//! allocate nothing (tested with a counting allocator, `tests/alloc.rs`),
//! take no lock, make no system call and run in a bounded time: they are
//! safe on a real-time thread. [`dualctl_controller_new`],
//! [`dualctl_controller_free`], [`dualctl_trajectory_new`] and
//! [`dualctl_trajectory_free`] allocate: call them outside the loop.
//!
//! ## Modules
//! `config` (`dualctl_config`, kinds, presets, defaults), `step` (the
//! structs of a step and their conversions), `handle` (the calls on a
//! handle), `trajectory` (the reference sampler: a scenario's
//! `[trajectory]` as a handle), `error` (status codes, the thread-local
//! last error, the panic guard, struct sizes and versions), `version`.
//!
//! [`Scenario`]: dualctl_study::Scenario
//! [`Scenario::build`]: dualctl_study::Scenario::build
//! [`StepInput`]: dualctl_core::StepInput
//! [`StepOutput`]: dualctl_core::StepOutput
//! [`DynController`]: dualctl_sim::DynController
//! [`DUALCTL_OK`]: dualctl_status::DUALCTL_OK
//! [`DUALCTL_ERR_INTERNAL`]: dualctl_status::DUALCTL_ERR_INTERNAL
#![deny(missing_docs)]
#![allow(non_camel_case_types)]
// The C ABI is unsafe by nature; every unsafe block states why it is sound.
#![allow(unsafe_code)]

// The modules in the order of the header (cbindgen writes the constants
// and the functions in the order it reads them; keep the blank lines, they
// stop rustfmt from sorting the list).
mod config;

mod step;

mod handle;

mod trajectory;

mod error;

mod version;

pub use config::{
    dualctl_config, dualctl_config_default, dualctl_kind, dualctl_safety, DUALCTL_CONFIG_SIZE_V1,
};
pub use error::{dualctl_last_error, dualctl_status};
pub use handle::{
    dualctl_controller, dualctl_controller_estimate, dualctl_controller_free,
    dualctl_controller_new, dualctl_controller_parameters, dualctl_controller_reset,
    dualctl_controller_reset_estimate, dualctl_controller_step,
};
pub use step::*;
pub use trajectory::{
    dualctl_trajectory, dualctl_trajectory_config, dualctl_trajectory_default,
    dualctl_trajectory_duration, dualctl_trajectory_free, dualctl_trajectory_kind,
    dualctl_trajectory_new, dualctl_trajectory_reference, dualctl_trajectory_sample,
};
pub use version::{dualctl_abi_version, dualctl_version, DUALCTL_ABI_VERSION};
