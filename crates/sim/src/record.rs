//! The record of a run, below the loop that makes it ([`crate::session`])
//! and the entry points that start it ([`crate::run`],
//! [`crate::experiment`]): the record of one control instant
//! ([`StepRecord`]), the outcome ([`SimResult`]), the run's options that
//! the loop reads ([`NoiseMode`], [`InitialSpeed`]) and its time grid
//! ([`step_count`]).

use dualctl_core::math::{Pose, Wheels};
use dualctl_core::{RangeError, StepDiagnostics};

crate::named_enum! {
    /// Where the velocity measurement noise enters (the paper is ambiguous;
    /// see docs/decisions.md).
    #[derive(Default)]
    pub enum NoiseMode ("noise mode") {
        /// White noise `N(0, σ² I)` on the measured wheel speeds `ν_k` (default);
        /// `y_k = ν_k − ν_{k−1}` then carries noise of variance `2σ²`, correlated
        /// from step to step.
        #[default]
        WheelSpeeds = "wheel-speeds",
        /// White noise `ε_k ~ N(0, σ² I)` added to `y_k` exactly as in (13); the
        /// wheel speeds used as network input are noise-free.
        Output = "output",
    }
}

crate::named_enum! {
    /// The robot's wheel speeds at `t = 0` (the paper does not say).
    #[derive(Default)]
    pub enum InitialSpeed ("initial speed") {
        /// At rest (default): a reference that starts at speed then begins
        /// with a velocity error.
        #[default]
        Rest = "rest",
        /// The reference's own wheel speeds at `t = 0`
        /// (`ν = [(v + bω)/r, (v − bω)/r]` of `p_r(0)`), so a run can start
        /// at speed without a velocity error.
        Reference = "reference",
    }
}

/// One control instant `k` of a run, on any plant ([`crate::session`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepRecord {
    /// `t_k` (s).
    pub t: f64,
    /// True pose `p_k`.
    pub pose: Pose,
    /// True wheel speeds `ν_k`.
    pub nu: Wheels,
    /// Measured wheel speeds.
    pub nu_meas: Wheels,
    /// Reference pose `p_{r,k}`.
    pub reference: Pose,
    /// The command `ν_{c,k+1}` issued at `t_k`.
    pub nu_command: Wheels,
    /// The (mean) torque delivered on `[t_k, t_{k+1})` (N m); on the ideal
    /// plant the controller's torque, held.
    pub torque: Wheels,
    /// The torque the controller requested at `t_k` (N m).
    pub torque_requested: Wheels,
    /// The mean saturated command fed to the drive over the period (N m;
    /// the request on the ideal plant).
    pub torque_command: Wheels,
    /// Whether the plant clipped the request during the period (never on
    /// the ideal plant).
    pub plant_saturated: bool,
    /// Tracking error `e_k` (8).
    pub error: Pose,
    /// `‖p_{r,k} − p_k‖` (heading wrapped).
    pub pose_error: f64,
    /// Controller diagnostics.
    pub diagnostics: StepDiagnostics,
}

/// The outcome of a run; serialized (for provenance) without its records,
/// a `+∞` cost as `null`.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct SimResult {
    /// Per-step records (empty unless kept).
    #[serde(skip)]
    pub records: Vec<StepRecord>,
    /// `C(k_end) = Σ_{k=1}^{k_end} ‖p_{r,k} − p_k‖²`; **+∞ for a run that
    /// diverged** (a diverged run is never a cheap run; the sum up to the
    /// divergence is [`partial_cost`](Self::partial_cost)).
    pub cost: f64,
    /// The sum up to the last instant taken (equal to `cost` unless the run
    /// diverged).
    pub partial_cost: f64,
    /// When the run diverged (s): `t_{k+1}` after the period from the last
    /// instant `t_k` taken when the plant state left the plausible set, or
    /// `t_k` of the first instant whose term made the cost non-finite (a
    /// NaN or infinite pose error, an overflowing sum); `None` unless
    /// diverged.
    pub diverged_at: Option<f64>,
    /// Largest pose error norm over the run.
    pub max_pose_error: f64,
    /// Largest torque norm over the run (N m).
    pub max_torque: f64,
    /// Whether the plant state became non-finite or implausible, or the
    /// cost non-finite.
    pub diverged: bool,
    /// Number of control instants taken.
    pub steps: usize,
}

/// The most control steps a run may have: `10⁷` (at `T = 5 ms`, 13.9 hours;
/// a 10⁷-step `timeseries.csv` is about 2.5 GB).
pub const MAX_STEPS: usize = 10_000_000;

/// The number of control steps `k_end = round(duration / T)` of a run, or
/// an error naming the bad setting (a zero or non-finite period would make
/// it unbounded; more than [`MAX_STEPS`] steps are refused, key `duration`).
pub fn step_count(period: f64, duration: f64) -> Result<usize, RangeError> {
    dualctl_core::error::check_period(period)?;
    if !(duration >= 0.0 && duration.is_finite()) {
        return Err(RangeError::keyed("duration", "t_end", duration, ">= 0 s"));
    }
    let steps = (duration / period).round();
    if steps > MAX_STEPS as f64 {
        return Err(RangeError::keyed(
            "duration",
            "t_end",
            duration,
            "at most 1e7 control periods",
        ));
    }
    Ok(steps as usize)
}
