//! # dualctl-ffi
//!
//! dualctl's C ABI: any of the paper's eight controllers (UT-DUA, …) in a C
//! or C++ control loop — a ros2_control controller's `update()`, a
//! micro-ROS node, a motor-controller firmware loop. The header
//! `include/dualctl.h` is generated from this file by cbindgen
//! (`scripts/header.sh`; CI fails when it differs), and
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
//! - A NULL pointer, a struct whose `size` is not `sizeof` of this
//!   version's struct, or a rejected setting is an error code, never a
//!   crash. No Rust panic crosses the boundary: a panic (a bug) becomes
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
//! [`dualctl_controller_step`], [`dualctl_controller_reset`] and
//! [`dualctl_controller_reset_estimate`] allocate nothing (tested with a
//! counting allocator, `tests/alloc.rs`), take no lock, make no system
//! call and run in a time bounded by the network size: they are safe on a
//! real-time thread. [`dualctl_controller_new`] and
//! [`dualctl_controller_free`] allocate: call them outside the loop.
#![deny(missing_docs)]
#![allow(non_camel_case_types)]
// The C ABI is unsafe by nature; every unsafe block states why it is sound.
#![allow(unsafe_code)]

use dualctl_core::math::{Pose, Wheels};
use dualctl_core::{
    Controller as _, Measurement, RefSample, StepDiagnostics, StepInput, StepOutput, UpdateStatus,
};
use dualctl_sim::{ControllerKind, DynController, SafetyPreset};
use dualctl_study::{ConfigError, Scenario};
use std::cell::RefCell;
use std::ffi::c_char;
use std::fmt::{self, Write as _};
use std::panic::{catch_unwind, AssertUnwindSafe};

// ------------------------------------------------------------------ status

/// The result of every fallible call.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum dualctl_status {
    /// Success.
    DUALCTL_OK = 0,
    /// A required pointer was NULL.
    DUALCTL_ERR_NULL = 1,
    /// A struct's `size` field is not `sizeof` of this version's struct.
    DUALCTL_ERR_SIZE = 2,
    /// A setting of `dualctl_config` was rejected (the message names the
    /// scenario key, the value and the allowed range).
    DUALCTL_ERR_CONFIG = 3,
    /// An argument of a call was rejected (a wrong length, a non-finite
    /// estimate).
    DUALCTL_ERR_ARGUMENT = 4,
    /// The controller has no estimate (NTNA and PTNA).
    DUALCTL_ERR_NOT_ADAPTIVE = 5,
    /// An internal error (a bug; please report it). The handle it happened
    /// on is unusable from then on: free it.
    DUALCTL_ERR_INTERNAL = 6,
}

use dualctl_status::*;

// ------------------------------------------------------------ enumerations

/// The controller kinds of Section IV (values of `dualctl_config.kind`).
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum dualctl_kind {
    /// EKF-based scheme, HCE mode (`ekf-hce`).
    DUALCTL_KIND_EKF_HCE = 0,
    /// EKF-based scheme, cautious mode (`ekf-cau`).
    DUALCTL_KIND_EKF_CAU = 1,
    /// EKF-based scheme, dual mode (`ekf-dua`).
    DUALCTL_KIND_EKF_DUA = 2,
    /// UT-based scheme, HCE mode (`ut-hce`).
    DUALCTL_KIND_UT_HCE = 3,
    /// UT-based scheme, cautious mode (`ut-cau`).
    DUALCTL_KIND_UT_CAU = 4,
    /// UT-based scheme, dual mode (`ut-dua`, the default).
    DUALCTL_KIND_UT_DUA = 5,
    /// Nominally tuned nonadaptive computed torque (`ntna`).
    DUALCTL_KIND_NTNA = 6,
    /// Perfectly tuned nonadaptive computed torque (`ptna`).
    DUALCTL_KIND_PTNA = 7,
}

/// The controller kinds in the order of their `dualctl_kind` values.
const KINDS: [ControllerKind; 8] = [
    ControllerKind::EkfHce,
    ControllerKind::EkfCau,
    ControllerKind::EkfDua,
    ControllerKind::UtHce,
    ControllerKind::UtCau,
    ControllerKind::UtDua,
    ControllerKind::Ntna,
    ControllerKind::Ptna,
];

/// The protection presets (values of `dualctl_config.safety`).
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum dualctl_safety {
    /// The paper's algorithms unchanged, only non-finite data handled (the
    /// default; scenario value `paper`).
    DUALCTL_SAFETY_PAPER = 0,
    /// NIS gate, frozen-sensor detection, covariance bounds, gain guard
    /// (for a real loop; scenario value `robust`).
    DUALCTL_SAFETY_ROBUST = 1,
}

/// The safety presets in the order of their `dualctl_safety` values.
const SAFETIES: [SafetyPreset; 2] = [SafetyPreset::Paper, SafetyPreset::Robust];

/// What the estimator did at a step (values of `dualctl_output.update`).
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum dualctl_update {
    /// No estimator (NTNA, PTNA).
    DUALCTL_UPDATE_NOT_ADAPTIVE = 0,
    /// First step: no previous measurement.
    DUALCTL_UPDATE_FIRST_STEP = 1,
    /// The measurement update ran.
    DUALCTL_UPDATE_RAN = 2,
    /// Non-finite or out-of-bound measurement: predicted only.
    DUALCTL_UPDATE_BAD_MEASUREMENT = 3,
    /// Refused for numerical reasons: predicted only.
    DUALCTL_UPDATE_NUMERICAL = 4,
    /// No sample (both wheel speeds NaN): predicted only.
    DUALCTL_UPDATE_DROPPED = 5,
    /// Frozen sensor: predicted only.
    DUALCTL_UPDATE_FROZEN = 6,
    /// Rejected by the NIS gate: predicted only.
    DUALCTL_UPDATE_GATED = 7,
    /// The sample was not one period after the last: predicted only.
    DUALCTL_UPDATE_TIMING = 8,
    /// The gate reopened (covariance inflated) and the update ran ungated.
    DUALCTL_UPDATE_GATE_REOPENED = 9,
    /// The innovation was clipped onto the gate's boundary.
    DUALCTL_UPDATE_CLIPPED = 10,
    /// First reading after a gap: not learned from, re-anchors.
    DUALCTL_UPDATE_REANCHORED = 11,
}

fn update_code(u: UpdateStatus) -> dualctl_update {
    use dualctl_update::*;
    match u {
        UpdateStatus::NotAdaptive => DUALCTL_UPDATE_NOT_ADAPTIVE,
        UpdateStatus::FirstStep => DUALCTL_UPDATE_FIRST_STEP,
        UpdateStatus::Ran => DUALCTL_UPDATE_RAN,
        UpdateStatus::SkippedBadMeasurement => DUALCTL_UPDATE_BAD_MEASUREMENT,
        UpdateStatus::SkippedNumerical => DUALCTL_UPDATE_NUMERICAL,
        UpdateStatus::SkippedDropped => DUALCTL_UPDATE_DROPPED,
        UpdateStatus::SkippedFrozen => DUALCTL_UPDATE_FROZEN,
        UpdateStatus::SkippedGated => DUALCTL_UPDATE_GATED,
        UpdateStatus::SkippedTiming => DUALCTL_UPDATE_TIMING,
        UpdateStatus::GateReopened => DUALCTL_UPDATE_GATE_REOPENED,
        UpdateStatus::Clipped => DUALCTL_UPDATE_CLIPPED,
        UpdateStatus::Reanchored => DUALCTL_UPDATE_REANCHORED,
    }
}

/// `dualctl_output.flags`: the pose or wheel-speed reading was rejected and
/// replaced by a prediction.
pub const DUALCTL_FLAG_MEASUREMENT_FAULT: u32 = 1 << 0;
/// `dualctl_output.flags`: the law's 2 × 2 system was singular (minimum-norm
/// solution used).
pub const DUALCTL_FLAG_LAW_SINGULAR: u32 = 1 << 1;
/// `dualctl_output.flags`: the torque came out non-finite and was replaced
/// by zero.
pub const DUALCTL_FLAG_TORQUE_FAULT: u32 = 1 << 2;
/// `dualctl_output.flags`: the gain estimate Ĝ was not positive definite.
pub const DUALCTL_FLAG_GAIN_SUSPECT: u32 = 1 << 3;
/// `dualctl_output.flags`: the covariance was bounded or repaired.
pub const DUALCTL_FLAG_COVARIANCE_BOUNDED: u32 = 1 << 4;
/// `dualctl_output.flags`: the torque was saturated to the limit.
pub const DUALCTL_FLAG_SATURATED: u32 = 1 << 5;
/// `dualctl_output.flags`: bad sample time (dt <= 0: step rejected; far
/// from T: update skipped).
pub const DUALCTL_FLAG_TIMING_FAULT: u32 = 1 << 6;
/// `dualctl_output.flags`: the controller re-anchored on a new clock.
pub const DUALCTL_FLAG_RESYNCED: u32 = 1 << 7;
/// `dualctl_output.flags`: a held torque passed the hold timeout: zero
/// torque.
pub const DUALCTL_FLAG_HOLD_EXPIRED: u32 = 1 << 8;
/// `dualctl_output.flags`: the pose reading was rejected (out of range or an
/// impossible jump) and extrapolated.
pub const DUALCTL_FLAG_POSE_REJECTED: u32 = 1 << 9;
/// `dualctl_output.flags`: the estimate left its sane bounds and was reset
/// to the prior.
pub const DUALCTL_FLAG_ESTIMATE_RESET: u32 = 1 << 10;
/// `dualctl_output.flags`: no trusted sample for `blind_stop`: zero torque.
pub const DUALCTL_FLAG_BLIND_STOP: u32 = 1 << 11;
/// `dualctl_output.flags`: the gradual-change detector alarmed (the plant
/// has likely changed: a payload, wear).
pub const DUALCTL_FLAG_PLANT_CHANGE: u32 = 1 << 12;

/// The version of this C ABI: changes whenever a struct, a function or a
/// value of the header changes incompatibly.
pub const DUALCTL_ABI_VERSION: u32 = 2;

// ----------------------------------------------------------------- structs

/// Every controller setting of a scenario's `[controller]` section, plus
/// the robot geometry and the seed of the initial estimate. Each field is
/// the scenario key named in its comment and is validated by the same code
/// as a scenario file (the error names that key). Fill it with
/// `dualctl_config_default` (which needs `size` set first), then change
/// what you need.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct dualctl_config {
    /// `sizeof(dualctl_config)`, set by the caller.
    pub size: usize,
    /// The controller, a `dualctl_kind` (default `DUALCTL_KIND_UT_DUA`).
    pub kind: u32,
    /// `controller.neurons`: hidden neurons L, one of 1, 2, 3, 4, 5, 6, 8,
    /// 10, 12, 16, 20 (N = 5 L + 2 parameters).
    pub neurons: u32,
    /// `controller.period`: control period T (s).
    pub period: f64,
    /// `controller.p0`: P₀ = p0 I.
    pub p0: f64,
    /// `controller.q_rho`: Q_ρ = q_rho I.
    pub q_rho: f64,
    /// `controller.r_eps`: R_ε = r_eps I.
    pub r_eps: f64,
    /// `controller.q1`: diagonal of Q₁.
    pub q1: [f64; 2],
    /// `controller.q2`: diagonal of Q₂.
    pub q2: [f64; 2],
    /// `controller.alpha`: UKF α.
    pub alpha: f64,
    /// `controller.beta`: UKF β.
    pub beta: f64,
    /// `controller.kappa`: UKF κ.
    pub kappa: f64,
    /// `controller.k1`: Kanayama k₁ (1/s).
    pub k1: f64,
    /// `controller.k2`: Kanayama k₂ (1/m²).
    pub k2: f64,
    /// `controller.k3`: Kanayama k₃ (1/m).
    pub k3: f64,
    /// `controller.k_d`: computed-torque k_d.
    pub k_d: f64,
    /// `controller.z0_variance`: variance of ẑ₀'s entries.
    pub z0_variance: f64,
    /// `controller.z0_mean`: mean of ẑ₀'s entries.
    pub z0_mean: f64,
    /// `controller.q3_ratio`: the dual mode's Q₃ = q3_ratio Q₁.
    pub q3_ratio: f64,
    /// `controller.torque_limit`: per-wheel torque limit (N m; 0 = none).
    pub torque_limit: f64,
    /// `controller.hold_timeout`: a torque held while samples are rejected
    /// becomes zero after this (s).
    pub hold_timeout: f64,
    /// `controller.safety`: a `dualctl_safety` (default paper).
    pub safety: u32,
    /// `controller.resync_after`: consecutive rejected timestamps before the
    /// controller re-anchors on the new clock.
    pub resync_after: u32,
    /// `robot.r`: wheel radius r (m).
    pub robot_r: f64,
    /// `robot.b`: half the axle length b (m).
    pub robot_b: f64,
    /// `simulation.seed`: the seed of the prior draw ẑ₀ (as in a simulated
    /// run with that seed), in [0, 2^63 - 1] as everywhere (a larger one is
    /// `DUALCTL_ERR_CONFIG`, the last error naming `simulation.seed`).
    pub seed: u64,
    /// `controller.blind_stop`: zero torque after this long without a
    /// trusted sample (s; 0 = off).
    pub blind_stop: f64,
    /// `controller.change_threshold`: threshold (nats) of the
    /// gradual-change detector's CUSUM on the acceleration scale (robust
    /// safety; `inf`: off).
    pub change_threshold: f64,
}

/// The measurements at a step.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct dualctl_measurement {
    /// `sizeof(dualctl_measurement)`, set by the caller.
    pub size: usize,
    /// Measured pose: x (m), y (m), φ (rad).
    pub pose: [f64; 3],
    /// Measured wheel speeds ν (right, left) (rad/s); both NaN: no sample
    /// (dropped).
    pub nu: [f64; 2],
    /// The output y_k = ν_k − ν_{k−1} (rad/s) when a sensor gives it
    /// directly; read only if `has_y` is non-zero.
    pub y: [f64; 2],
    /// The torque really applied over the last period (N m, after any
    /// saturation downstream); read only if `has_applied_torque` is
    /// non-zero, otherwise the controller assumes its own last command.
    pub applied_torque: [f64; 2],
    /// Non-zero: `y` holds a measurement.
    pub has_y: u32,
    /// Non-zero: `applied_torque` holds a measurement.
    pub has_applied_torque: u32,
}

/// One sample of the reference trajectory.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct dualctl_ref_sample {
    /// Reference pose: x_r (m), y_r (m), φ_r (rad).
    pub pose: [f64; 3],
    /// Translational velocity v_r (m/s).
    pub v: f64,
    /// Angular velocity ω_r (rad/s).
    pub omega: f64,
}

/// The reference at this step and one period ahead (Remark III.1).
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct dualctl_reference {
    /// `sizeof(dualctl_reference)`, set by the caller.
    pub size: usize,
    /// The reference at t.
    pub now: dualctl_ref_sample,
    /// The reference at t + T.
    pub next: dualctl_ref_sample,
}

/// Cumulative fault counts since the controller was built.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct dualctl_counters {
    /// Non-finite or out-of-bound wheel-speed or pose readings.
    pub bad_measurement: u64,
    /// Dropped samples (both wheel speeds NaN).
    pub dropped: u64,
    /// Steps with a frozen-sensor verdict.
    pub frozen: u64,
    /// Measurements rejected by the NIS gate.
    pub gated: u64,
    /// Gate reopenings.
    pub gate_reopened: u64,
    /// Updates refused for numerical reasons.
    pub numerical: u64,
    /// Steps with bad timing.
    pub timing: u64,
    /// Steps whose torque was saturated.
    pub saturated: u64,
    /// Steps whose gain estimate was not positive definite.
    pub gain_suspect: u64,
    /// Steps whose law was singular.
    pub law_singular: u64,
    /// Non-finite torques replaced by zero.
    pub torque_fault: u64,
    /// Covariance bounded or repaired.
    pub covariance: u64,
    /// Estimator resets.
    pub resets: u64,
    /// Re-anchorings on a new clock.
    pub resyncs: u64,
    /// Rejected steps past the hold timeout (zero torque).
    pub hold_expired: u64,
    /// Pose readings rejected as out of range or an impossible jump.
    pub pose_rejected: u64,
    /// Resets of (ẑ, P) to the prior after leaving their sane bounds.
    pub estimate_resets: u64,
    /// Updates whose innovation was clipped onto the gate.
    pub clipped: u64,
    /// Steps stopped (zero torque) by the blind stop.
    pub blind_stops: u64,
    /// Alarms of the gradual-change detector.
    pub plant_changes: u64,
}

/// The result of a step: the torque and the health record.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct dualctl_output {
    /// `sizeof(dualctl_output)`, set by the caller.
    pub size: usize,
    /// The torque τ (right, left) (N m) to hold until the next step;
    /// always finite.
    pub torque: [f64; 2],
    /// The kinematic law's wheel-speed command ν_c (right, left) (rad/s).
    pub nu_command: [f64; 2],
    /// What the estimator did, a `dualctl_update`.
    pub update: u32,
    /// `DUALCTL_FLAG_*` bits.
    pub flags: u32,
    /// Normalised innovation squared of this step's update (NaN: none).
    pub nis: f64,
    /// The NIS gate in force (NaN: none).
    pub nis_gate: f64,
    /// trace(P) after the step (NaN: not adaptive).
    pub trace_p: f64,
    /// The innovation y − ŷ (rad/s) when the update ran (NaN otherwise).
    pub innovation: [f64; 2],
    /// Smallest Cholesky pivot of P (UKF; NaN otherwise).
    pub p_min_pivot: f64,
    /// Condition number of the law's 2 × 2 matrix (NaN: none).
    pub gain_condition: f64,
    /// The cumulative fault counters.
    pub counters: dualctl_counters,
}

/// A controller (opaque): built by `dualctl_controller_new`, released by
/// `dualctl_controller_free`.
pub struct dualctl_controller {
    inner: DynController,
    /// The initial estimate and covariance (empty for NTNA and PTNA).
    z0: Vec<f64>,
    p0: Vec<f64>,
    /// A panic happened on this handle: its state is unknown.
    poisoned: bool,
}

// -------------------------------------------------------------- last error

const ERROR_CAPACITY: usize = 1024;

/// This thread's last error message (fixed capacity: setting it allocates
/// nothing, so `step` may fail on a real-time thread).
struct LastError {
    buf: [u8; ERROR_CAPACITY],
    len: usize,
}

impl fmt::Write for LastError {
    fn write_str(&mut self, s: &str) -> fmt::Result {
        let room = ERROR_CAPACITY - self.len;
        let mut n = s.len().min(room);
        while !s.is_char_boundary(n) {
            n -= 1;
        }
        self.buf[self.len..self.len + n].copy_from_slice(&s.as_bytes()[..n]);
        self.len += n;
        Ok(())
    }
}

thread_local! {
    static LAST_ERROR: RefCell<LastError> = const {
        RefCell::new(LastError { buf: [0; ERROR_CAPACITY], len: 0 })
    };
}

/// Records `args` as this thread's last error and returns `status`.
fn fail(status: dualctl_status, args: fmt::Arguments<'_>) -> dualctl_status {
    let _ = LAST_ERROR.try_with(|e| {
        if let Ok(mut e) = e.try_borrow_mut() {
            e.len = 0;
            let _ = e.write_fmt(args);
        }
    });
    status
}

fn config_failed(e: &ConfigError) -> dualctl_status {
    fail(DUALCTL_ERR_CONFIG, format_args!("{e}"))
}

/// Runs `f`; a panic becomes `DUALCTL_ERR_INTERNAL` with its message.
fn guarded(what: &str, f: impl FnOnce() -> dualctl_status) -> dualctl_status {
    match catch_unwind(AssertUnwindSafe(f)) {
        Ok(s) => s,
        Err(p) => {
            let msg = p
                .downcast_ref::<&str>()
                .copied()
                .or_else(|| p.downcast_ref::<String>().map(String::as_str))
                .unwrap_or("unknown");
            fail(
                DUALCTL_ERR_INTERNAL,
                format_args!("{what}: internal error in dualctl (please report): {msg}"),
            )
        }
    }
}

/// A struct carrying `size` as its first field.
trait SizedStruct {
    const NAME: &'static str;
}
impl SizedStruct for dualctl_config {
    const NAME: &'static str = "dualctl_config";
}
impl SizedStruct for dualctl_measurement {
    const NAME: &'static str = "dualctl_measurement";
}
impl SizedStruct for dualctl_reference {
    const NAME: &'static str = "dualctl_reference";
}
impl SizedStruct for dualctl_output {
    const NAME: &'static str = "dualctl_output";
}

/// Checks `p` (non-NULL, `size` field equal to `sizeof(T)`), reading only
/// its first field.
///
/// # Safety
/// `p` is NULL or points to at least a `size_t` that is readable, and, if
/// that field equals `sizeof(T)`, to a whole readable `T`.
unsafe fn checked<T: SizedStruct>(
    p: *const T,
    arg: &str,
    call: &str,
) -> Result<(), dualctl_status> {
    if p.is_null() {
        return Err(fail(
            DUALCTL_ERR_NULL,
            format_args!("{call}: {arg} is NULL"),
        ));
    }
    // SAFETY: every checked struct is #[repr(C)] with `size: usize` first,
    // so the first field is at offset 0; the caller guarantees it is
    // readable. `read_unaligned` does not assume the C side aligned it.
    let size = unsafe { p.cast::<usize>().read_unaligned() };
    let want = std::mem::size_of::<T>();
    if size != want {
        return Err(fail(
            DUALCTL_ERR_SIZE,
            format_args!(
                "{call}: {arg}->size = {size}: must be sizeof({}) = {want} (set it to sizeof of the struct of the header you compiled against)",
                T::NAME
            ),
        ));
    }
    Ok(())
}

// ----------------------------------------------------------------- config

/// The scenario a config stands for, and its kind.
fn scenario(cfg: &dualctl_config) -> Result<(ControllerKind, Scenario), ConfigError> {
    let kind = *KINDS.get(cfg.kind as usize).ok_or_else(|| ConfigError {
        key: "kind".into(),
        value: cfg.kind.to_string(),
        allowed: allowed_list(&KINDS.map(|k| k.name())),
    })?;
    let safety = *SAFETIES
        .get(cfg.safety as usize)
        .ok_or_else(|| ConfigError {
            key: "controller.safety".into(),
            value: cfg.safety.to_string(),
            allowed: allowed_list(&SAFETIES.map(|s| s.name())),
        })?;
    let mut sc = Scenario::default();
    let c = &mut sc.controller;
    c.period = cfg.period;
    c.neurons = cfg.neurons as usize;
    c.p0 = cfg.p0;
    c.q_rho = cfg.q_rho;
    c.r_eps = cfg.r_eps;
    c.q1 = cfg.q1;
    c.q2 = cfg.q2;
    c.alpha = cfg.alpha;
    c.beta = cfg.beta;
    c.kappa = cfg.kappa;
    c.k1 = cfg.k1;
    c.k2 = cfg.k2;
    c.k3 = cfg.k3;
    c.k_d = cfg.k_d;
    c.z0_variance = cfg.z0_variance;
    c.z0_mean = cfg.z0_mean;
    c.q3_ratio = cfg.q3_ratio;
    c.safety = safety;
    c.torque_limit = cfg.torque_limit;
    c.hold_timeout = cfg.hold_timeout;
    c.resync_after = cfg.resync_after;
    c.blind_stop = cfg.blind_stop;
    c.change_threshold = cfg.change_threshold;
    sc.robot.r = cfg.robot_r;
    sc.robot.b = cfg.robot_b;
    sc.simulation.seed = cfg.seed;
    Ok((kind, sc))
}

/// `one of 0 (a), 1 (b), …`: the C values of named options.
fn allowed_list(names: &[&str]) -> String {
    let mut s = String::from("one of ");
    for (i, n) in names.iter().enumerate() {
        if i > 0 {
            s.push_str(", ");
        }
        let _ = write!(s, "{i} ({n})");
    }
    s
}

/// The config of scenario `sc` (its `[controller]`, `robot.r`, `robot.b`,
/// `simulation.seed`) for controller `kind`.
fn config_of(kind: ControllerKind, sc: &Scenario) -> dualctl_config {
    let c = &sc.controller;
    dualctl_config {
        size: std::mem::size_of::<dualctl_config>(),
        kind: KINDS.iter().position(|k| *k == kind).unwrap_or(5) as u32,
        neurons: c.neurons as u32,
        period: c.period,
        p0: c.p0,
        q_rho: c.q_rho,
        r_eps: c.r_eps,
        q1: c.q1,
        q2: c.q2,
        alpha: c.alpha,
        beta: c.beta,
        kappa: c.kappa,
        k1: c.k1,
        k2: c.k2,
        k3: c.k3,
        k_d: c.k_d,
        z0_variance: c.z0_variance,
        z0_mean: c.z0_mean,
        q3_ratio: c.q3_ratio,
        torque_limit: c.torque_limit,
        hold_timeout: c.hold_timeout,
        safety: SAFETIES.iter().position(|s| *s == c.safety).unwrap_or(0) as u32,
        resync_after: c.resync_after,
        robot_r: sc.robot.r,
        robot_b: sc.robot.b,
        seed: sc.simulation.seed,
        blind_stop: c.blind_stop,
        change_threshold: c.change_threshold,
    }
}

/// Fills `*out` with the defaults (Section IV-A of the paper, the
/// scenario defaults of `dualctl scenario default`) and `kind` UT-DUA.
/// Set `out->size = sizeof(dualctl_config)` first.
///
/// # Safety
/// `out` is NULL or points to a writable `dualctl_config` whose `size`
/// field is initialised.
#[no_mangle]
pub unsafe extern "C" fn dualctl_config_default(out: *mut dualctl_config) -> dualctl_status {
    guarded("dualctl_config_default", || {
        // SAFETY: the caller's contract (NULL or a readable size field).
        if let Err(s) = unsafe { checked(out, "out", "dualctl_config_default") } {
            return s;
        }
        let cfg = config_of(ControllerKind::UtDua, &Scenario::default());
        // SAFETY: `out` is non-NULL and, by its size field, a whole
        // dualctl_config; `write_unaligned` assumes no alignment.
        unsafe { out.write_unaligned(cfg) };
        DUALCTL_OK
    })
}

/// Builds a controller from `*config` into `*out` (a new handle, to be
/// released by `dualctl_controller_free`). A rejected setting is
/// `DUALCTL_ERR_CONFIG` with the scenario layer's message
/// (`controller.period = -1: must be in (0, 1] s`), and `*out` is left as
/// it was. Allocates: not for a real-time thread.
///
/// The adaptive kinds model nothing of the robot but its geometry (`r`,
/// `b`); NTNA models the scenario's nominal robot with that geometry, PTNA
/// the Neurobot of Table I with it.
///
/// # Safety
/// `config` is NULL or points to a readable `dualctl_config` (its `size`
/// field at least); `out` is NULL or points to a writable pointer.
#[no_mangle]
pub unsafe extern "C" fn dualctl_controller_new(
    config: *const dualctl_config,
    out: *mut *mut dualctl_controller,
) -> dualctl_status {
    guarded("dualctl_controller_new", || {
        const CALL: &str = "dualctl_controller_new";
        // SAFETY: the caller's contract.
        if let Err(s) = unsafe { checked(config, "config", CALL) } {
            return s;
        }
        if out.is_null() {
            return fail(DUALCTL_ERR_NULL, format_args!("{CALL}: out is NULL"));
        }
        // SAFETY: non-NULL and, by its size field, a whole readable
        // dualctl_config (plain numbers: any bit pattern is valid).
        let cfg = unsafe { config.read_unaligned() };
        let (kind, sc) = match scenario(&cfg) {
            Ok(v) => v,
            Err(e) => return config_failed(&e),
        };
        let plan = match sc.build() {
            Ok(p) => p,
            Err(e) => return config_failed(&e),
        };
        let inner =
            match DynController::build_seeded(kind, &plan.settings, &plan.robot, plan.sim.seed) {
                Ok(c) => c,
                Err(e) => return config_failed(&ConfigError::from_core("controller", e)),
            };
        let (z0, p0) = inner
            .estimate()
            .map(|(z, p)| (z.to_vec(), p.to_vec()))
            .unwrap_or_default();
        let handle = Box::into_raw(Box::new(dualctl_controller {
            inner,
            z0,
            p0,
            poisoned: false,
        }));
        // SAFETY: `out` is non-NULL and writable by the caller's contract.
        unsafe { out.write_unaligned(handle) };
        DUALCTL_OK
    })
}

/// The handle behind `c`, or the error of a NULL or poisoned one.
///
/// # Safety
/// `c` is NULL or a live handle of `dualctl_controller_new` not used by
/// another thread during the call.
unsafe fn handle<'a>(
    c: *mut dualctl_controller,
    call: &str,
) -> Result<&'a mut dualctl_controller, dualctl_status> {
    // SAFETY: the caller's contract: NULL or a live, unshared handle.
    let Some(h) = (unsafe { c.as_mut() }) else {
        return Err(fail(
            DUALCTL_ERR_NULL,
            format_args!("{call}: controller is NULL"),
        ));
    };
    if h.poisoned {
        return Err(fail(
            DUALCTL_ERR_INTERNAL,
            format_args!("{call}: this controller had an internal error; free it"),
        ));
    }
    Ok(h)
}

fn opt(v: Option<f64>) -> f64 {
    v.unwrap_or(f64::NAN)
}

fn flags(d: &StepDiagnostics) -> u32 {
    [
        (d.measurement_fault, DUALCTL_FLAG_MEASUREMENT_FAULT),
        (d.law_singular, DUALCTL_FLAG_LAW_SINGULAR),
        (d.torque_fault, DUALCTL_FLAG_TORQUE_FAULT),
        (d.gain_suspect, DUALCTL_FLAG_GAIN_SUSPECT),
        (d.covariance_bounded, DUALCTL_FLAG_COVARIANCE_BOUNDED),
        (d.saturated, DUALCTL_FLAG_SATURATED),
        (d.timing_fault, DUALCTL_FLAG_TIMING_FAULT),
        (d.resynced, DUALCTL_FLAG_RESYNCED),
        (d.hold_expired, DUALCTL_FLAG_HOLD_EXPIRED),
        (d.pose_rejected, DUALCTL_FLAG_POSE_REJECTED),
        (d.estimate_reset, DUALCTL_FLAG_ESTIMATE_RESET),
        (d.blind_stop, DUALCTL_FLAG_BLIND_STOP),
        (d.plant_change, DUALCTL_FLAG_PLANT_CHANGE),
    ]
    .iter()
    .filter(|(on, _)| *on)
    .fold(0, |acc, (_, bit)| acc | bit)
}

fn counters(c: &dualctl_core::FaultCounters) -> dualctl_counters {
    dualctl_counters {
        bad_measurement: c.bad_measurement,
        dropped: c.dropped,
        frozen: c.frozen,
        gated: c.gated,
        gate_reopened: c.gate_reopened,
        numerical: c.numerical,
        timing: c.timing,
        saturated: c.saturated,
        gain_suspect: c.gain_suspect,
        law_singular: c.law_singular,
        torque_fault: c.torque_fault,
        covariance: c.covariance,
        resets: c.resets,
        resyncs: c.resyncs,
        hold_expired: c.hold_expired,
        pose_rejected: c.pose_rejected,
        estimate_resets: c.estimate_resets,
        clipped: c.clipped,
        blind_stops: c.blind_stops,
        plant_changes: c.plant_changes,
    }
}

/// The C output of a step's output.
fn output(o: &StepOutput) -> dualctl_output {
    let d = &o.diagnostics;
    let innovation = d.innovation.map_or([f64::NAN; 2], |i| [i[0], i[1]]);
    dualctl_output {
        size: std::mem::size_of::<dualctl_output>(),
        torque: [o.torque[0], o.torque[1]],
        nu_command: [o.nu_command[0], o.nu_command[1]],
        update: update_code(d.update) as u32,
        flags: flags(d),
        nis: opt(d.nis),
        nis_gate: opt(d.nis_gate),
        trace_p: opt(d.trace_p),
        innovation,
        p_min_pivot: opt(d.p_min_pivot),
        gain_condition: opt(d.gain_condition),
        counters: counters(&d.counters),
    }
}

/// The core's step input of the C structs.
fn input(m: &dualctl_measurement, r: &dualctl_reference) -> StepInput {
    let sample = |s: &dualctl_ref_sample| RefSample {
        pose: Pose::new(s.pose[0], s.pose[1], s.pose[2]),
        v: s.v,
        omega: s.omega,
    };
    StepInput {
        measurement: Measurement {
            pose: Pose::new(m.pose[0], m.pose[1], m.pose[2]),
            nu: Wheels::new(m.nu[0], m.nu[1]),
            y: (m.has_y != 0).then(|| Wheels::new(m.y[0], m.y[1])),
        },
        reference_now: sample(&r.now),
        reference_next: sample(&r.next),
        applied_torque: (m.has_applied_torque != 0)
            .then(|| Wheels::new(m.applied_torque[0], m.applied_torque[1])),
    }
}

/// One control step at time `t` (s, the sample's timestamp): the measured
/// pose and wheel speeds in, the torque to hold until the next step and the
/// health record out (`*out`, written only on `DUALCTL_OK`). Any numbers
/// are accepted (NaN, infinities, a clock going backwards): the torque is
/// always finite, and `out->update` / `out->flags` say what was rejected.
/// Allocates nothing, takes no lock: real-time safe.
///
/// # Safety
/// `c` is NULL or a live handle not used by another thread during the
/// call; `m`, `r` and `out` are NULL or point to their structs (a readable
/// `size` field at least; `out` writable).
#[no_mangle]
pub unsafe extern "C" fn dualctl_controller_step(
    c: *mut dualctl_controller,
    t: f64,
    m: *const dualctl_measurement,
    r: *const dualctl_reference,
    out: *mut dualctl_output,
) -> dualctl_status {
    const CALL: &str = "dualctl_controller_step";
    // SAFETY (all three): the caller's contract.
    if let Err(s) = unsafe { checked(m, "measurement", CALL) } {
        return s;
    }
    // SAFETY: as above.
    if let Err(s) = unsafe { checked(r, "reference", CALL) } {
        return s;
    }
    // SAFETY: as above.
    if let Err(s) = unsafe { checked(out.cast_const(), "out", CALL) } {
        return s;
    }
    // SAFETY: the caller's contract on `c`.
    let h = match unsafe { handle(c, CALL) } {
        Ok(h) => h,
        Err(s) => return s,
    };
    // SAFETY: non-NULL, sizes checked: whole readable structs of plain
    // numbers (any bit pattern is valid).
    let (m, r) = unsafe { (m.read_unaligned(), r.read_unaligned()) };
    let step = catch_unwind(AssertUnwindSafe(|| h.inner.step_at(t, &input(&m, &r))));
    match step {
        Ok(o) => {
            // SAFETY: non-NULL, size checked, writable by the contract.
            unsafe { out.write_unaligned(output(&o)) };
            DUALCTL_OK
        }
        Err(_) => {
            h.poisoned = true;
            fail(
                DUALCTL_ERR_INTERNAL,
                format_args!(
                    "{CALL}: internal error in dualctl (please report); free this controller"
                ),
            )
        }
    }
}

/// Forgets all history (back to the state just after
/// `dualctl_controller_new`, estimate included): for a restart, e.g. a
/// ros2_control `on_activate`. Real-time safe.
///
/// # Safety
/// `c` is NULL or a live handle not used by another thread during the call.
#[no_mangle]
pub unsafe extern "C" fn dualctl_controller_reset(c: *mut dualctl_controller) -> dualctl_status {
    const CALL: &str = "dualctl_controller_reset";
    // SAFETY: the caller's contract on `c`.
    let h = match unsafe { handle(c, CALL) } {
        Ok(h) => h,
        Err(s) => return s,
    };
    guarded(CALL, || {
        h.inner.reset();
        if !h.z0.is_empty() {
            let _ = h.inner.reset_estimate(&h.z0, &h.p0);
        }
        DUALCTL_OK
    })
}

/// The number N = 5 L + 2 of estimated parameters into `*n` (0 for NTNA
/// and PTNA): the length of ẑ, and P is N × N.
///
/// # Safety
/// `c` is NULL or a live handle not used by another thread during the
/// call; `n` is NULL or writable.
#[no_mangle]
pub unsafe extern "C" fn dualctl_controller_parameters(
    c: *mut dualctl_controller,
    n: *mut usize,
) -> dualctl_status {
    const CALL: &str = "dualctl_controller_parameters";
    // SAFETY: the caller's contract on `c`.
    let h = match unsafe { handle(c, CALL) } {
        Ok(h) => h,
        Err(s) => return s,
    };
    if n.is_null() {
        return fail(DUALCTL_ERR_NULL, format_args!("{CALL}: n is NULL"));
    }
    // SAFETY: non-NULL and writable by the contract.
    unsafe { n.write_unaligned(h.z0.len()) };
    DUALCTL_OK
}

/// Resets the estimate of an adaptive controller to ẑ = `z` (`z_len` = N
/// entries) and P = `p` (`p_len` = N × N entries, column-major, symmetric),
/// both finite; with `z` and `p` both NULL, to its initial (ẑ₀, P₀).
/// `DUALCTL_ERR_NOT_ADAPTIVE` for NTNA and PTNA, `DUALCTL_ERR_ARGUMENT` for
/// a wrong length or a non-finite entry (nothing changed). Real-time safe.
///
/// # Safety
/// `c` is NULL or a live handle not used by another thread during the
/// call; `z` is NULL or points to `z_len` readable doubles, `p` to `p_len`.
#[no_mangle]
pub unsafe extern "C" fn dualctl_controller_reset_estimate(
    c: *mut dualctl_controller,
    z: *const f64,
    z_len: usize,
    p: *const f64,
    p_len: usize,
) -> dualctl_status {
    const CALL: &str = "dualctl_controller_reset_estimate";
    // SAFETY: the caller's contract on `c`.
    let h = match unsafe { handle(c, CALL) } {
        Ok(h) => h,
        Err(s) => return s,
    };
    if h.z0.is_empty() {
        return fail(
            DUALCTL_ERR_NOT_ADAPTIVE,
            format_args!("{CALL}: NTNA and PTNA have no estimate"),
        );
    }
    let (z, p): (&[f64], &[f64]) = match (z.is_null(), p.is_null()) {
        (true, true) => {
            let (z0, p0) = (&h.z0, &h.p0);
            // Borrow the stored prior: the controller is a separate field.
            return guarded(CALL, || match h.inner.reset_estimate(z0, p0) {
                Ok(_) => DUALCTL_OK,
                Err(e) => fail(DUALCTL_ERR_ARGUMENT, format_args!("{CALL}: {e}")),
            });
        }
        (false, false) => {
            let n = h.z0.len();
            if z_len != n || p_len != n * n {
                return fail(
                    DUALCTL_ERR_ARGUMENT,
                    format_args!(
                        "{CALL}: z_len = {z_len}, p_len = {p_len}: must be N = {n} and N * N = {}",
                        n * n
                    ),
                );
            }
            // SAFETY: non-NULL, and the caller guarantees `z_len` and
            // `p_len` readable doubles (checked equal to N and N × N).
            unsafe {
                (
                    std::slice::from_raw_parts(z, z_len),
                    std::slice::from_raw_parts(p, p_len),
                )
            }
        }
        _ => {
            return fail(
                DUALCTL_ERR_NULL,
                format_args!(
                    "{CALL}: z and p must be both NULL (the initial estimate) or both given"
                ),
            )
        }
    };
    for (name, v) in [("z", z), ("p", p)] {
        if let Some(i) = v.iter().position(|x| !x.is_finite()) {
            return fail(
                DUALCTL_ERR_ARGUMENT,
                format_args!("{CALL}: {name}[{i}] = {}: must be finite", v[i]),
            );
        }
    }
    guarded(CALL, || match h.inner.reset_estimate(z, p) {
        Ok(_) => DUALCTL_OK,
        Err(e) => fail(DUALCTL_ERR_ARGUMENT, format_args!("{CALL}: {e}")),
    })
}

/// Releases `*handle` and sets it to NULL, so that a second call on the
/// same variable does nothing (`handle` NULL or `*handle` NULL: nothing to
/// do, `DUALCTL_OK`). Freeing another copy of a freed pointer is undefined
/// behaviour, as with `free()`: keep one owner (the C++ wrapper does).
///
/// # Safety
/// `handle` is NULL or points to a pointer that is NULL or a live handle
/// of `dualctl_controller_new` not in use by another thread.
#[no_mangle]
pub unsafe extern "C" fn dualctl_controller_free(
    handle: *mut *mut dualctl_controller,
) -> dualctl_status {
    if handle.is_null() {
        return DUALCTL_OK;
    }
    // SAFETY: non-NULL and readable/writable by the contract.
    let c = unsafe { handle.read_unaligned() };
    if c.is_null() {
        return DUALCTL_OK;
    }
    // SAFETY: by the contract, the pointee is writable.
    unsafe { handle.write_unaligned(std::ptr::null_mut()) };
    guarded("dualctl_controller_free", || {
        // SAFETY: `c` came from Box::into_raw in dualctl_controller_new and,
        // by the contract, was not freed before.
        drop(unsafe { Box::from_raw(c) });
        DUALCTL_OK
    })
}

/// Copies this thread's last error message into `buf` (at most `len - 1`
/// bytes and a NUL, cut at a UTF-8 character boundary) and returns the
/// full message's length in bytes (as `snprintf`: a result `>= len` means
/// it was cut). Returns 0 and writes `""` when no call on this thread has
/// failed. `buf` may be NULL (or `len` 0) to ask for the length only.
///
/// # Safety
/// `buf` is NULL or points to `len` writable bytes.
#[no_mangle]
pub unsafe extern "C" fn dualctl_last_error(buf: *mut c_char, len: usize) -> usize {
    let copy = |msg: &[u8]| {
        if buf.is_null() || len == 0 {
            return;
        }
        let mut n = msg.len().min(len - 1);
        while n > 0 && n < msg.len() && (msg[n] & 0xC0) == 0x80 {
            n -= 1;
        }
        // SAFETY: `buf` has `len` writable bytes and `n + 1 <= len`; the
        // source is our own buffer, which does not overlap the caller's.
        unsafe {
            std::ptr::copy_nonoverlapping(msg.as_ptr(), buf.cast::<u8>(), n);
            buf.add(n).write(0);
        }
    };
    LAST_ERROR
        .try_with(|e| match e.try_borrow() {
            Ok(e) => {
                copy(&e.buf[..e.len]);
                e.len
            }
            Err(_) => {
                copy(b"");
                0
            }
        })
        .unwrap_or_else(|_| {
            copy(b"");
            0
        })
}

/// The library's version, `"MAJOR.MINOR.PATCH"` (a static string; never
/// free it).
#[no_mangle]
pub extern "C" fn dualctl_version() -> *const c_char {
    concat!(env!("CARGO_PKG_VERSION"), "\0").as_ptr().cast()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_c_kinds_and_presets_are_the_named_ones_in_order() {
        use dualctl_kind::*;
        let c = [
            DUALCTL_KIND_EKF_HCE,
            DUALCTL_KIND_EKF_CAU,
            DUALCTL_KIND_EKF_DUA,
            DUALCTL_KIND_UT_HCE,
            DUALCTL_KIND_UT_CAU,
            DUALCTL_KIND_UT_DUA,
            DUALCTL_KIND_NTNA,
            DUALCTL_KIND_PTNA,
        ];
        for (i, k) in c.iter().enumerate() {
            assert_eq!(*k as usize, i);
            let name = format!("{k:?}")
                .trim_start_matches("DUALCTL_KIND_")
                .replace('_', "-");
            assert_eq!(KINDS[i].name(), name.to_lowercase());
        }
        assert_eq!(KINDS.len(), ControllerKind::ALL.len());
        assert_eq!(dualctl_safety::DUALCTL_SAFETY_ROBUST as usize, 1);
        assert_eq!(SAFETIES[1].name(), "robust");
        assert_eq!(SAFETIES.len(), SafetyPreset::ALL.len());
    }

    #[test]
    fn the_default_config_is_the_default_scenario() {
        let cfg = config_of(ControllerKind::UtDua, &Scenario::default());
        let (kind, sc) = scenario(&cfg).unwrap();
        assert_eq!(kind, ControllerKind::UtDua);
        assert_eq!(sc, Scenario::default());
    }

    fn message() -> String {
        let mut buf = [0 as c_char; 256];
        // SAFETY: 256 writable bytes.
        unsafe { dualctl_last_error(buf.as_mut_ptr(), buf.len()) };
        // SAFETY: NUL-terminated by dualctl_last_error.
        let s = unsafe { std::ffi::CStr::from_ptr(buf.as_ptr()) };
        s.to_str().unwrap().to_string()
    }

    /// A panic inside an entry point is an error code with its message,
    /// and the handle it happened on refuses every later call.
    #[test]
    fn a_panic_is_an_internal_error_and_poisons_the_handle() {
        let s = guarded("dualctl_test", || panic!("boom"));
        assert_eq!(s, DUALCTL_ERR_INTERNAL);
        assert_eq!(
            message(),
            "dualctl_test: internal error in dualctl (please report): boom"
        );
        let plan = Scenario::default().build().unwrap();
        let inner = DynController::build_seeded(
            ControllerKind::UtDua,
            &plan.settings,
            &plan.robot,
            plan.sim.seed,
        )
        .unwrap();
        let mut h = Box::into_raw(Box::new(dualctl_controller {
            inner,
            z0: vec![0.0; 27],
            p0: vec![0.0; 27 * 27],
            poisoned: true,
        }));
        // SAFETY: all-zero structs of plain numbers, sizes set; `h` is live.
        unsafe {
            let mut m: dualctl_measurement = std::mem::zeroed();
            m.size = std::mem::size_of::<dualctl_measurement>();
            let mut r: dualctl_reference = std::mem::zeroed();
            r.size = std::mem::size_of::<dualctl_reference>();
            let mut o: dualctl_output = std::mem::zeroed();
            o.size = std::mem::size_of::<dualctl_output>();
            assert_eq!(
                dualctl_controller_step(h, 0.0, &m, &r, &mut o),
                DUALCTL_ERR_INTERNAL
            );
            assert_eq!(
                message(),
                "dualctl_controller_step: this controller had an internal error; free it"
            );
            assert_eq!(dualctl_controller_reset(h), DUALCTL_ERR_INTERNAL);
            assert_eq!(
                dualctl_controller_reset_estimate(h, std::ptr::null(), 0, std::ptr::null(), 0),
                DUALCTL_ERR_INTERNAL
            );
            assert_eq!(dualctl_controller_free(&mut h), DUALCTL_OK);
        }
        assert!(h.is_null());
    }

    #[test]
    fn an_error_longer_than_the_buffer_is_cut_at_a_character() {
        let long = "ẑ".repeat(ERROR_CAPACITY);
        fail(DUALCTL_ERR_ARGUMENT, format_args!("{long}"));
        let mut buf = [0 as c_char; 8];
        // SAFETY: 8 writable bytes.
        let n = unsafe { dualctl_last_error(buf.as_mut_ptr(), buf.len()) };
        assert_eq!(n, ERROR_CAPACITY - ERROR_CAPACITY % 3);
        // SAFETY: NUL-terminated by dualctl_last_error.
        let s = unsafe { std::ffi::CStr::from_ptr(buf.as_ptr()) };
        assert_eq!(s.to_str().unwrap(), "ẑẑ");
    }
}
