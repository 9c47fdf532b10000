//! The cumulative fault counters of a controller: one `#[repr(C)]` struct,
//! stated once, that the C ABI exports as is (`dualctl_counters` of
//! `include/dualctl.h`, generated from this file by cbindgen). The field
//! order is the C layout: append new counters at the end.

/// Cumulative counts of each fault kind since the controller was built (or
/// reset).
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct FaultCounters {
    /// Non-finite or out-of-bound wheel-speed or pose readings.
    pub bad_measurement: u64,
    /// Dropped samples (both wheel speeds NaN).
    pub dropped: u64,
    /// Steps with a frozen-sensor verdict.
    pub frozen: u64,
    /// Measurements rejected by the NIS gate.
    pub gated: u64,
    /// Gate reopenings (covariance inflated).
    pub gate_reopened: u64,
    /// Updates refused for numerical reasons.
    pub numerical: u64,
    /// Steps with bad timing (rejected or update skipped).
    pub timing: u64,
    /// Steps whose torque was saturated.
    pub saturated: u64,
    /// Steps whose gain estimate was not positive definite.
    pub gain_suspect: u64,
    /// Steps whose law was singular (minimum-norm solution used).
    pub law_singular: u64,
    /// Non-finite torques replaced by zero.
    pub torque_fault: u64,
    /// Covariance bounded or repaired.
    pub covariance: u64,
    /// Estimator resets.
    pub resets: u64,
    /// Re-anchorings on a new clock after consecutive rejected timestamps.
    pub resyncs: u64,
    /// Rejected steps whose held torque had passed the hold timeout (zero
    /// torque).
    pub hold_expired: u64,
    /// Pose readings rejected as out of range or as an impossible jump
    /// (finite ones; a non-finite pose counts in `bad_measurement` only).
    pub pose_rejected: u64,
    /// Resets of `(ẑ, P)` to the prior because they left their sane bounds.
    pub estimate_resets: u64,
    /// Updates whose innovation exceeded the gate moderately and was clipped
    /// onto its boundary.
    pub clipped: u64,
    /// Steps stopped (zero torque) by the blind stop: no trusted sample for
    /// `blind_stop`.
    pub blind_stops: u64,
    /// Alarms of the gradual-change detector (`change_threshold`).
    pub plant_changes: u64,
}

impl FaultCounters {
    /// All counters zero: the [`Default`], as a `const fn`.
    #[must_use]
    pub const fn zero() -> Self {
        Self {
            bad_measurement: 0,
            dropped: 0,
            frozen: 0,
            gated: 0,
            gate_reopened: 0,
            numerical: 0,
            timing: 0,
            saturated: 0,
            gain_suspect: 0,
            law_singular: 0,
            torque_fault: 0,
            covariance: 0,
            resets: 0,
            resyncs: 0,
            hold_expired: 0,
            pose_rejected: 0,
            estimate_resets: 0,
            clipped: 0,
            blind_stops: 0,
            plant_changes: 0,
        }
    }
}
