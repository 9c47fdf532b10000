//! The structs of a step (measurement, reference, output) and their
//! conversion to and from the core's [`StepInput`] and [`StepOutput`].

use dualctl_core::math::{Pose, Wheels};
use dualctl_core::{
    FaultCounters, Measurement, RefSample, StepDiagnostics, StepInput, StepOutput, UpdateStatus,
};

/// `dualctl_counters`, the cumulative fault counts since the controller was
/// built: the core's `#[repr(C)]` [`FaultCounters`] itself (cbindgen reads
/// `crates/core/src/counters.rs` and renames it).
pub use dualctl_core::FaultCounters as dualctl_counters;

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

pub(crate) fn update_code(u: UpdateStatus) -> dualctl_update {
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

/// The index of the right wheel in every wheel pair of this header (`nu`,
/// `y`, `applied_torque`, `torque`, `nu_command`, `innovation`): pairs are
/// [right, left], the core's order (ν = [ν_r, ν_l]ᵀ). ros2_control's
/// diff_drive_controller lists the left wheels first: map joints by name,
/// never by position.
pub const DUALCTL_WHEEL_RIGHT: usize = 0;
/// The index of the left wheel in every wheel pair (see
/// `DUALCTL_WHEEL_RIGHT`).
pub const DUALCTL_WHEEL_LEFT: usize = 1;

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

/// The measurements at a step.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct dualctl_measurement {
    /// `sizeof(dualctl_measurement)`, set by the caller.
    pub size: usize,
    /// Measured pose: x (m), y (m), φ (rad).
    pub pose: [f64; 3],
    /// Measured wheel speeds ν [right, left] (rad/s); both NaN: no sample
    /// (dropped).
    pub nu: [f64; 2],
    /// The output y_k = ν_k − ν_{k−1} [right, left] (rad/s) when a sensor
    /// gives it directly; read only if `has_y` is non-zero.
    pub y: [f64; 2],
    /// The torque really applied over the last period [right, left] (N m, after any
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

/// The result of a step: the torque and the health record.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct dualctl_output {
    /// `sizeof(dualctl_output)`, set by the caller.
    pub size: usize,
    /// The torque τ [right, left] (N m) to hold until the next step;
    /// always finite.
    pub torque: [f64; 2],
    /// The kinematic law's wheel-speed command ν_c [right, left] (rad/s).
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
    /// The innovation y − ŷ [right, left] (rad/s) when the update ran (NaN
    /// otherwise).
    pub innovation: [f64; 2],
    /// Smallest Cholesky pivot of P (UKF; NaN otherwise).
    pub p_min_pivot: f64,
    /// Condition number of the law's 2 × 2 matrix (NaN: none).
    pub gain_condition: f64,
    /// The cumulative fault counters.
    pub counters: FaultCounters,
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

/// The C output of a step's output.
pub(crate) fn output(o: &StepOutput) -> dualctl_output {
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
        counters: d.counters,
    }
}

/// The core's step input of the C structs.
pub(crate) fn input(m: &dualctl_measurement, r: &dualctl_reference) -> StepInput {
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
impl crate::error::SizedStruct for dualctl_measurement {
    const NAME: &'static str = "dualctl_measurement";
}

impl crate::error::SizedStruct for dualctl_reference {
    const NAME: &'static str = "dualctl_reference";
}

impl crate::error::SizedStruct for dualctl_output {
    const NAME: &'static str = "dualctl_output";
}
