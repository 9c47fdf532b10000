//! The controller interface driven by a simulator or a real control loop,
//! and the cascade of Fig. 3: kinematic law (9) → dynamic controller.
//!
//! One step at instant `k` (period `T`):
//! 1. read the pose `p_k` and wheel speeds `ν_k`;
//! 2. extrapolate `p_{k+1} ≈ 2p_k − p_{k−1}` (Remark III.1), form
//!    `e_{k+1}` from (8) and the command `ν_{c,k+1}` from (9) with
//!    `v_{r,k+1}`, `ω_{r,k+1}`;
//! 3. the [`DynamicController`] turns `(ν_k, ν_{c,k}, ν_{c,k+1})` into `τ_k`.
//!
//! At `k = 0` there is no `p_{−1}`: the robot is taken to be at rest, i.e.
//! `p_{−1} = p_0`, and `ν_{c,0}` is computed from `e_0` directly.

use crate::error::{check_bound, check_period, RangeError};
use crate::kinematic::KinematicController;
use crate::math::{all_finite, Pose, Wheels};
use crate::tracking::{extrapolate_pose, tracking_error};

/// One sample of a reference (virtual-vehicle) trajectory.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RefSample {
    /// Reference pose `p_r` (m, m, rad).
    pub pose: Pose,
    /// Translational velocity `v_r` (m/s).
    pub v: f64,
    /// Angular velocity `ω_r` (rad/s).
    pub omega: f64,
}

/// A smooth, time-indexed reference trajectory (the virtual vehicle of
/// Section II-B), known at least one period ahead.
pub trait ReferenceTrajectory {
    /// The reference at time `t` (s). `t` may exceed [`duration`](Self::duration)
    /// by one period (the law looks one step ahead).
    fn sample(&self, t: f64) -> RefSample;
    /// Nominal duration of the trajectory (s).
    fn duration(&self) -> f64;
}

/// What the controller measures at instant `k`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Measurement {
    /// Measured pose `p_k`.
    pub pose: Pose,
    /// Measured wheel speeds `ν_k` (rad/s).
    pub nu: Wheels,
    /// The measured output `y_k = ν_k − ν_{k−1}` of (13) when the sensor
    /// provides it directly; `None` means `y_k` is formed from consecutive
    /// `ν` measurements (the default, Definition III.5).
    pub y: Option<Wheels>,
}

/// Everything a control step needs at instant `k`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepInput {
    /// The measurements at `k`.
    pub measurement: Measurement,
    /// Reference at `k`.
    pub reference_now: RefSample,
    /// Reference at `k + 1` (Remark III.1).
    pub reference_next: RefSample,
    /// The torque actually applied over `[t_{k−1}, t_k)` (after saturation),
    /// if known; otherwise the controller assumes its own last command was
    /// applied.
    pub applied_torque: Option<Wheels>,
}

/// Why the estimator did or did not update at this step.
///
/// With the `serde` feature each variant is spelled as its
/// [`name`](Self::name) (`"ran"`, `"bad-measurement"`, …).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "kebab-case"))]
pub enum UpdateStatus {
    /// The controller has no estimator (computed torque).
    NotAdaptive,
    /// First step: no previous measurement, no `y_0`.
    FirstStep,
    /// The measurement update ran.
    Ran,
    /// The measurement was non-finite or beyond its physical bound: the update
    /// was skipped (`ẑ` kept, `P ← P + Q_ρ`) and the model's prediction of `ν_k`
    /// used in its place.
    #[cfg_attr(feature = "serde", serde(rename = "bad-measurement"))]
    SkippedBadMeasurement,
    /// The update was refused for numerical reasons (non-PD innovation
    /// covariance or a failed Cholesky factorisation): `ẑ` kept, `P ← P + Q_ρ`.
    #[cfg_attr(feature = "serde", serde(rename = "numerical"))]
    SkippedNumerical,
    /// No sample arrived (both wheel speeds NaN): predicted only.
    #[cfg_attr(feature = "serde", serde(rename = "dropped"))]
    SkippedDropped,
    /// The sensor is frozen (see [`SafetyConfig`](crate::SafetyConfig)): predicted only.
    #[cfg_attr(feature = "serde", serde(rename = "frozen"))]
    SkippedFrozen,
    /// The NIS gate rejected the measurement as an outlier: predicted only.
    #[cfg_attr(feature = "serde", serde(rename = "gated"))]
    SkippedGated,
    /// The sample was not one period after the last: predicted only.
    #[cfg_attr(feature = "serde", serde(rename = "timing"))]
    SkippedTiming,
    /// After a run of gate rejections `P` was inflated and the update ran ungated.
    GateReopened,
    /// The statistic exceeded the gate, but by less than the gross-outlier
    /// factor (100): the update ran with the innovation scaled onto the
    /// gate's boundary (bounded influence), and the reading drives the law.
    #[cfg_attr(feature = "serde", serde(rename = "clipped"))]
    Clipped,
    /// The first reading after a gap (dropped, frozen, bad or grossly gated
    /// samples): `y_k` would span the gap, so it is not learned from; the
    /// reading re-anchors the difference for the next step.
    Reanchored,
}

impl UpdateStatus {
    /// A short name for logs (`ran`, `gated`, …).
    #[must_use]
    pub fn name(&self) -> &'static str {
        match self {
            UpdateStatus::NotAdaptive => "not-adaptive",
            UpdateStatus::FirstStep => "first-step",
            UpdateStatus::Ran => "ran",
            UpdateStatus::SkippedBadMeasurement => "bad-measurement",
            UpdateStatus::SkippedNumerical => "numerical",
            UpdateStatus::SkippedDropped => "dropped",
            UpdateStatus::SkippedFrozen => "frozen",
            UpdateStatus::SkippedGated => "gated",
            UpdateStatus::SkippedTiming => "timing",
            UpdateStatus::GateReopened => "gate-reopened",
            UpdateStatus::Reanchored => "reanchored",
            UpdateStatus::Clipped => "clipped",
        }
    }
}

/// Per-step diagnostics.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct StepDiagnostics {
    /// What happened to the estimator.
    pub update: UpdateStatus,
    /// `trace(P_{k+1})`, for adaptive controllers.
    pub trace_p: Option<f64>,
    /// The innovation `i_k = y_k − ŷ_k`, when the update ran.
    pub innovation: Option<Wheels>,
    /// The pose or wheel-speed measurement was rejected and replaced by a prediction.
    pub measurement_fault: bool,
    /// The 2 × 2 system of the law was singular and its minimum-norm
    /// minimiser was used (see [`crate::math::solve_sym2`]).
    pub law_singular: bool,
    /// The torque came out non-finite and was replaced by zero.
    pub torque_fault: bool,
    /// Normalised innovation squared of this step's update attempt.
    pub nis: Option<f64>,
    /// The NIS gate in force.
    pub nis_gate: Option<f64>,
    /// Smallest Cholesky pivot of `P` (UKF).
    pub p_min_pivot: Option<f64>,
    /// Condition number of the law's 2 × 2 matrix `ĜᵀQ₁Ĝ + Q₂ + N`.
    pub gain_condition: Option<f64>,
    /// `Ĝ` was not positive definite (sign-flipped or singular).
    pub gain_suspect: bool,
    /// The covariance was bounded or repaired this step.
    pub covariance_bounded: bool,
    /// The torque was saturated to the limit.
    pub saturated: bool,
    /// The sample time was bad (`dt ≤ 0`: step rejected; far from `T`: update skipped).
    pub timing_fault: bool,
    /// The controller re-anchored on a new clock after
    /// [`resync_after`](TrackingController::resync_after) consecutive rejected
    /// timestamps (see [`TrackingController`]).
    pub resynced: bool,
    /// The step was rejected and the previous torque had been held for
    /// [`hold_timeout`](TrackingController::hold_timeout): the torque is zero.
    pub hold_expired: bool,
    /// No trusted sample (a reading that was neither rejected, replaced,
    /// dropped nor frozen, at a timestamp that was not rejected) for
    /// [`blind_stop`](TrackingController::blind_stop): the torque is zero.
    pub blind_stop: bool,
    /// The gradual-change detector (a CUSUM of the acceleration scale, see
    /// [`SafetyConfig::change_threshold`](crate::SafetyConfig::change_threshold))
    /// raised an alarm at this step: the plant has likely changed (a
    /// payload, wear). A flag only: the controller acts as before.
    pub plant_change: bool,
    /// The pose reading was rejected (beyond
    /// [`max_position`](crate::SafetyConfig::max_position), or a jump larger
    /// than the robot can make in one period) and replaced by the
    /// extrapolated pose.
    pub pose_rejected: bool,
    /// `ẑ` or `P` left their sane bounds
    /// ([`max_estimate`](crate::SafetyConfig::max_estimate)) and were reset
    /// to the prior `(ẑ₀, P₀)`.
    pub estimate_reset: bool,
    /// Cumulative fault counts.
    pub counters: crate::safety::FaultCounters,
}

impl StepDiagnostics {
    /// Diagnostics of a non-adaptive step.
    #[must_use]
    pub const fn not_adaptive() -> Self {
        Self {
            update: UpdateStatus::NotAdaptive,
            trace_p: None,
            innovation: None,
            measurement_fault: false,
            law_singular: false,
            torque_fault: false,
            nis: None,
            nis_gate: None,
            p_min_pivot: None,
            gain_condition: None,
            gain_suspect: false,
            covariance_bounded: false,
            saturated: false,
            timing_fault: false,
            resynced: false,
            hold_expired: false,
            blind_stop: false,
            plant_change: false,
            pose_rejected: false,
            estimate_reset: false,
            counters: crate::safety::FaultCounters::zero(),
        }
    }
}

/// The output of one control step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepOutput {
    /// The torque `τ_k` to hold over `[t_k, t_{k+1})` (N m). Always finite.
    pub torque: Wheels,
    /// The wheel-speed command `ν_{c,k+1}` of the kinematic law (rad/s).
    pub nu_command: Wheels,
    /// Diagnostics.
    pub diagnostics: StepDiagnostics,
}

/// A trajectory-tracking controller driven once per period.
pub trait Controller {
    /// One control step at instant `k`. Never allocates; the returned torque is
    /// always finite, whatever the input.
    fn step(&mut self, input: &StepInput) -> StepOutput;
    /// [`step`](Self::step) with the sample's timestamp `t` (s), so that the
    /// controller can reject samples with `dt ≤ 0` and skip the update for
    /// samples far from one period apart (see [`TrackingController`]).
    fn step_at(&mut self, t: f64, input: &StepInput) -> StepOutput {
        let _ = t;
        self.step(input)
    }
    /// Forgets all history (back to the state before the first step).
    fn reset(&mut self);
}

/// What a [`DynamicController`] receives from the kinematic stage.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DynamicInput {
    /// Measured wheel speeds `ν_k` (possibly faulty).
    pub nu: Wheels,
    /// Directly measured `y_k`, if the sensor provides it.
    pub y: Option<Wheels>,
    /// `ν_{c,k}`, the command computed at the previous step.
    pub nu_c_now: Wheels,
    /// `ν_{c,k+1}`, the command for the next instant.
    pub nu_c_next: Wheels,
    /// Torque actually applied over the last period, if known.
    pub applied_torque: Option<Wheels>,
    /// Whether this sample came one period after the last (the estimator
    /// update is skipped otherwise, unless
    /// [`timing_noise`](crate::SafetyConfig::timing_noise)).
    pub timing_ok: bool,
    /// `dt / T` of a sample that was not one period after the last but
    /// after it (`dt > 0`, finite); `None` when on time, unknown or
    /// re-anchored.
    pub dt_ratio: Option<f64>,
    /// The wheel speeds the pose readings imply over the last period,
    /// `C [v, ω]ᵀ` with `(v, ω)` from the displacement between the last two
    /// accepted poses over `T` (the average over the period, not the speed
    /// at `t_k`); `None` when either pose was rejected, the timing is off or
    /// no period is set. It lets a wheel-speed reading beyond
    /// [`max_wheel_speed`](crate::SafetyConfig::max_wheel_speed) that the
    /// robot's motion confirms be accepted (see [`crate::safety`]).
    pub pose_nu: Option<Wheels>,
}

/// The dynamic (torque) stage of Fig. 3: computed torque (10) or a dual
/// adaptive law.
pub trait DynamicController {
    /// Computes `τ_k` (may be non-finite only on pathological input; the
    /// caller replaces a non-finite torque by zero and flags it).
    fn torque(&mut self, input: &DynamicInput) -> (Wheels, StepDiagnostics);
    /// Forgets all history.
    fn reset(&mut self);
    /// The protection layers of this stage, if it has any: the
    /// [`TrackingController`] applies their pose checks
    /// ([`max_position`](crate::SafetyConfig::max_position),
    /// [`pose_jump_margin`](crate::SafetyConfig::pose_jump_margin)). `None`
    /// (the default): only non-finite poses are rejected.
    fn safety(&self) -> Option<&crate::safety::SafetyConfig> {
        None
    }
}

/// The cascade of Fig. 3: [`KinematicController`] feeding a
/// [`DynamicController`]. The eight controllers of the paper are this type
/// with different dynamic stages.
///
/// # Limits and timing
/// - [`torque_limit`](Self::torque_limit): each wheel torque is saturated to
///   `±limit` (N m); the saturated torque is what the estimator is told was
///   applied unless the caller reports the applied torque itself.
/// - [`period`](Self::period): with [`Controller::step_at`], a sample with
///   `dt ≤ 0` (duplicate or out of order) is rejected and the previous torque
///   held; a sample with `|dt − T| > timing_tolerance · T` is used for the
///   law but not for the estimator, whose model (6) assumes period `T`.
/// - Re-synchronisation: after [`resync_after`](Self::resync_after) (`K`,
///   default 5) consecutive rejected samples with finite timestamps, the
///   controller re-anchors on the new clock: the `K`-th such sample is
///   accepted (it drives the law, the estimator update is skipped because
///   its `dt` is unknown) and the next sample one period later updates
///   normally. One timestamp in the future (`t + 10⁹`) therefore costs `K`
///   samples, not the rest of the run.
/// - Timestamps too coarse for the period: a finite `t` whose ulp exceeds
///   [`TIMESTAMP_RESOLUTION`] `· T` (`t + T` might round to `t`) is
///   rejected like `dt ≤ 0` and never re-anchored on (`timing_fault`,
///   counted in `timing`).
/// - Hold timeout: while samples are rejected the previous torque is held;
///   once it has been held for [`hold_timeout`](Self::hold_timeout)
///   (default 0.5 s, measured as `T` × the samples since the last one at a
///   trusted timestamp, so a re-anchoring does not restart it, and a
///   re-anchored sample's own torque is zero too once that age is past the
///   timeout) the torque is
///   **zero at once** (no ramp), as ros2_control's `diff_drive_controller`
///   sets its command to zero when the last one is older than its
///   `cmd_vel_timeout` (default 0.5 s): a command computed from a state
///   that old is not known to be safe, and zero torque is the one command
///   that adds no energy (a ramp would keep pushing in a direction chosen
///   blind). Needs a valid [`period`](Self::period); flagged
///   [`hold_expired`](StepDiagnostics::hold_expired).
/// - Blind stop (opt-in, [`blind_stop`](Self::blind_stop) = `S` s): after
///   `S` s (`T` × samples) without a *trusted* sample (one at a timestamp
///   that was not rejected whose wheel reading was not dropped, frozen,
///   bad or gated, and whose pose was not rejected) the torque is zero
///   until a trusted sample arrives; the controller keeps estimating.
///   Flagged [`blind_stop`](StepDiagnostics::blind_stop), counted in
///   `blind_stops`. Off by default: a controller running on its model
///   through a short sensor fault tracks better than a stopped one.
///
/// A public field set directly to a value outside its range never makes
/// [`step`](Controller::step) panic: a torque limit that is NaN or `≤ 0`
/// saturates to zero torque, a period that is not finite and positive is
/// ignored (no timing check), a NaN or negative timing tolerance counts as
/// 0. The builders ([`with_torque_limit`](Self::with_torque_limit), …)
/// reject such values with a [`RangeError`].
#[derive(Debug, Clone)]
pub struct TrackingController<D> {
    /// The kinematic law (9).
    pub kinematic: KinematicController,
    /// The dynamic stage.
    pub dynamic: D,
    /// Per-wheel torque limit (N m); `None`: no saturation (the paper's simulation).
    /// Range: `None`, or `Some(l)` with `l > 0` (`+∞` allowed).
    pub torque_limit: Option<f64>,
    /// Nominal period `T` (s) for the timing checks of [`Controller::step_at`].
    /// Range: `None`, or `Some(t)` with `t > 0`, finite.
    pub period: Option<f64>,
    /// Relative tolerance on `dt` (default 0.5). Range: `timing_tolerance >= 0`
    /// (`+∞` allowed: no timing check beyond `dt > 0`).
    pub timing_tolerance: f64,
    /// How long a held torque may be applied before it is replaced by zero
    /// (s; default [`DEFAULT_HOLD_TIMEOUT`] = 0.5 s, see the type docs).
    /// Range: `hold_timeout > 0`; `+∞` (hold forever) allowed.
    pub hold_timeout: f64,
    /// `K`: consecutive rejected timestamps after which the controller
    /// re-anchors on the new clock (default [`DEFAULT_RESYNC_AFTER`] = 5).
    /// Range: `resync_after >= 1`.
    pub resync_after: u32,
    /// Blind stop (s): after this long without a trusted sample (see the
    /// type docs) the torque is zero until one arrives; `None` (the
    /// default): off. Range: `None`, or `Some(s)` with `s > 0` (`+∞`
    /// allowed: off).
    pub blind_stop: Option<f64>,
    previous_pose: Option<Pose>,
    rejected_run: u32,
    /// Samples since the last one accepted at a trusted timestamp (not
    /// rejected, not re-anchored on): the age of the torque being held.
    stale_run: u32,
    /// Samples since the last trusted one (for the blind stop).
    blind_run: u32,
    pose_rejections: u32,
    predicted_pose: Option<Pose>,
    nu_c_now: Option<Wheels>,
    last_time: Option<f64>,
    last_output: Option<StepOutput>,
    counters: crate::safety::FaultCounters,
}

impl<D: DynamicController> TrackingController<D> {
    /// Composes a kinematic law and a dynamic stage.
    #[must_use]
    pub fn new(kinematic: KinematicController, dynamic: D) -> Self {
        Self {
            kinematic,
            dynamic,
            torque_limit: None,
            period: None,
            timing_tolerance: 0.5,
            hold_timeout: DEFAULT_HOLD_TIMEOUT,
            resync_after: DEFAULT_RESYNC_AFTER,
            blind_stop: None,
            previous_pose: None,
            rejected_run: 0,
            stale_run: 0,
            blind_run: 0,
            pose_rejections: 0,
            predicted_pose: None,
            nu_c_now: None,
            last_time: None,
            last_output: None,
            counters: crate::safety::FaultCounters::default(),
        }
    }

    /// Checks the kinematic law ([`KinematicController::validate`]) and the
    /// ranges of [`torque_limit`](Self::torque_limit) (key `torque_limit`),
    /// [`period`](Self::period) (key `period`),
    /// [`timing_tolerance`](Self::timing_tolerance) (key `timing_tolerance`),
    /// [`hold_timeout`](Self::hold_timeout) (key `hold_timeout`) and
    /// [`resync_after`](Self::resync_after) (key `resync_after`) and
    /// [`blind_stop`](Self::blind_stop) (key `blind_stop`), in this
    /// order. The dynamic stage validates itself (e.g.
    /// [`ComputedTorque::validate`](crate::ComputedTorque::validate)).
    pub fn validate(&self) -> Result<(), RangeError> {
        self.kinematic.validate()?;
        if let Some(l) = self.torque_limit {
            check_torque_limit(l)?;
        }
        if let Some(t) = self.period {
            check_period(t)?;
        }
        check_bound(
            self.timing_tolerance >= 0.0,
            "timing_tolerance",
            self.timing_tolerance,
            ">= 0",
        )?;
        check_hold_timeout(self.hold_timeout)?;
        check_resync_after(self.resync_after)?;
        if let Some(s) = self.blind_stop {
            check_blind_stop(s)?;
        }
        Ok(())
    }

    /// The ranges of the loop settings alone, for front-ends that hold
    /// them apart from a controller: [`hold_timeout`](Self::hold_timeout)
    /// (key `hold_timeout`), [`resync_after`](Self::resync_after) (key
    /// `resync_after`) then [`blind_stop`](Self::blind_stop) (key
    /// `blind_stop`).
    pub fn validate_loop_settings(
        hold_timeout: f64,
        resync_after: u32,
        blind_stop: Option<f64>,
    ) -> Result<(), RangeError> {
        check_hold_timeout(hold_timeout)?;
        check_resync_after(resync_after)?;
        if let Some(s) = blind_stop {
            check_blind_stop(s)?;
        }
        Ok(())
    }

    /// Sets the per-wheel torque limit (N m; `None`: no saturation).
    /// Errors (key `torque_limit`) unless `None` or `Some(l)` with `l > 0`
    /// (`+∞` allowed).
    pub fn with_torque_limit(mut self, limit: Option<f64>) -> Result<Self, RangeError> {
        if let Some(l) = limit {
            check_torque_limit(l)?;
        }
        self.torque_limit = limit;
        Ok(self)
    }

    /// Sets the nominal period `T` for the timing checks. Errors (key
    /// `period`) unless `T > 0` and finite.
    pub fn with_period(mut self, period: f64) -> Result<Self, RangeError> {
        self.period = Some(check_period(period)?);
        Ok(self)
    }

    /// Sets the [`hold_timeout`](Self::hold_timeout) (s). Errors (key
    /// `hold_timeout`) unless `> 0` (`+∞` allowed).
    pub fn with_hold_timeout(mut self, timeout: f64) -> Result<Self, RangeError> {
        self.hold_timeout = check_hold_timeout(timeout)?;
        Ok(self)
    }

    /// Sets [`resync_after`](Self::resync_after) (`K`). Errors (key
    /// `resync_after`) for 0.
    pub fn with_resync_after(mut self, k: u32) -> Result<Self, RangeError> {
        self.resync_after = check_resync_after(k)?;
        Ok(self)
    }

    /// Sets the [`blind_stop`](Self::blind_stop) (s; `None`: off). Errors
    /// (key `blind_stop`) unless `None` or `Some(s)` with `s > 0` (`+∞`
    /// allowed).
    pub fn with_blind_stop(mut self, stop: Option<f64>) -> Result<Self, RangeError> {
        if let Some(s) = stop {
            check_blind_stop(s)?;
        }
        self.blind_stop = stop;
        Ok(self)
    }

    /// Whether `run` samples of the period span at least `limit` (s); never
    /// without a valid period.
    fn spans(&self, run: u32, limit: f64) -> bool {
        self.valid_period()
            .is_some_and(|p| f64::from(run) * p >= limit)
    }

    /// The period if it is usable (finite, positive).
    fn valid_period(&self) -> Option<f64> {
        self.period.filter(|t| *t > 0.0 && t.is_finite())
    }

    /// The cumulative fault counters.
    #[must_use]
    pub fn counters(&self) -> &crate::safety::FaultCounters {
        &self.counters
    }

    /// Counts an estimator reset (called by the adaptive controllers).
    pub(crate) fn count_reset(&mut self) {
        self.counters.resets += 1;
    }

    /// Whether the pose reading is plausible: finite, within
    /// `max_position`, and (with a jump margin, a bound on the wheel speeds
    /// and a period) no farther from the last pose than the robot can
    /// travel in the periods since (see
    /// [`SafetyConfig::pose_jump_margin`](crate::SafetyConfig::pose_jump_margin)).
    fn pose_ok(&self, pose: &Pose, nu: &Wheels) -> bool {
        if !all_finite(pose) {
            return false;
        }
        let Some(s) = self.dynamic.safety() else {
            return true;
        };
        if !(pose[0].abs() <= s.max_position && pose[1].abs() <= s.max_position) {
            return false;
        }
        let (Some(margin), Some(t), Some(last)) =
            (s.pose_jump_margin, self.valid_period(), self.previous_pose)
        else {
            return true;
        };
        if !s.max_wheel_speed.is_finite()
            || self.pose_rejections >= s.gate_reopen_after
            || !(self.kinematic.r > 0.0 && self.kinematic.b > 0.0)
        {
            // No physical bound, or the pose has been rejected often enough
            // that it is the last accepted pose that is wrong: re-anchor.
            return true;
        }
        // The farthest the robot can go since the last accepted pose: each
        // wheel's rim at most `r · max_wheel_speed`, for as many periods as
        // readings were rejected plus one.
        // A wheel-speed reading beyond the bound widens the reach: the two
        // sensors are independent, and a pose that follows the wheels'
        // reading confirms it (see `DynamicInput::pose_nu`).
        let periods = f64::from(self.pose_rejections) + 1.0;
        let speed = if all_finite(nu) {
            s.max_wheel_speed.max(nu.amax())
        } else {
            s.max_wheel_speed
        };
        let reach = margin * periods * t * self.kinematic.r * speed;
        let turn = reach / self.kinematic.b;
        let d = *pose - last;
        let dphi = crate::math::wrap_angle(d[2]).abs();
        libm::hypot(d[0], d[1]) <= reach && dphi <= turn
    }

    /// The wheel speeds implied by the motion from `last` to `pose` over
    /// one period `t`: the body speeds at the mid heading, through `C`.
    fn wheels_from_motion(&self, last: &Pose, pose: &Pose, t: f64) -> Wheels {
        let d = *pose - *last;
        let dphi = crate::math::wrap_angle(d[2]);
        let mid = last[2] + 0.5 * dphi;
        let v = (d[0] * libm::cos(mid) + d[1] * libm::sin(mid)) / t;
        let w = dphi / t;
        let (r, b) = (self.kinematic.r, self.kinematic.b);
        Wheels::new((v + b * w) / r, (v - b * w) / r)
    }

    fn run_step(
        &mut self,
        input: &StepInput,
        timing_ok: bool,
        dt_ratio: Option<f64>,
    ) -> StepOutput {
        let mut pose_fault = false;
        let mut pose_rejected = false;
        let last_pose_accepted = self.pose_rejections == 0;
        let pose = if self.pose_ok(&input.measurement.pose, &input.measurement.nu) {
            self.pose_rejections = 0;
            input.measurement.pose
        } else {
            pose_fault = true;
            pose_rejected = all_finite(&input.measurement.pose);
            self.pose_rejections = self.pose_rejections.saturating_add(1);
            self.predicted_pose
                .or(self.previous_pose)
                .unwrap_or_else(Pose::zeros)
        };
        // A non-finite reference cannot be tracked: hold the last command.
        let refs_ok = finite_ref(&input.reference_now) && finite_ref(&input.reference_next);
        let previous = self.previous_pose.unwrap_or(pose);
        let predicted = extrapolate_pose(&pose, &previous);
        let nu_c_now = self.nu_c_now.unwrap_or_else(|| {
            if refs_ok {
                let e0 = tracking_error(&input.reference_now.pose, &pose);
                self.kinematic
                    .command(input.reference_now.v, input.reference_now.omega, &e0)
            } else {
                Wheels::zeros()
            }
        });
        let mut nu_c_next = if refs_ok {
            let e1 = tracking_error(&input.reference_next.pose, &predicted);
            self.kinematic
                .command(input.reference_next.v, input.reference_next.omega, &e1)
        } else {
            nu_c_now
        };
        if !all_finite(&nu_c_next) {
            nu_c_next = Wheels::zeros();
        }
        let applied = input
            .applied_torque
            .filter(all_finite)
            .or(self.last_output.map(|o| o.torque));
        let pose_nu = match (self.valid_period(), self.previous_pose) {
            (Some(t), Some(last)) if timing_ok && !pose_fault && last_pose_accepted => {
                Some(self.wheels_from_motion(&last, &pose, t)).filter(all_finite)
            }
            _ => None,
        };
        let (mut torque, mut diagnostics) = self.dynamic.torque(&DynamicInput {
            nu: input.measurement.nu,
            y: input.measurement.y,
            nu_c_now,
            nu_c_next,
            applied_torque: applied,
            timing_ok,
            dt_ratio: dt_ratio.filter(|_| !timing_ok),
            pose_nu,
        });
        diagnostics.measurement_fault |= pose_fault;
        diagnostics.pose_rejected = pose_rejected;
        diagnostics.timing_fault |= !timing_ok;
        if !all_finite(&torque) {
            torque = Wheels::zeros();
            diagnostics.torque_fault = true;
        }
        if let Some(limit) = self.torque_limit {
            // A limit outside its range (set directly on the field) is the
            // safe side: zero torque. `clamp` would panic on NaN or `< 0`.
            let limit = if limit > 0.0 { limit } else { 0.0 };
            let clamped = Wheels::new(
                torque[0].clamp(-limit, limit),
                torque[1].clamp(-limit, limit),
            );
            diagnostics.saturated = clamped != torque;
            torque = clamped;
        }
        // The blind stop: a reading that was replaced (bad, gated, pose
        // rejected), dropped or frozen is not trusted.
        let trusted = !diagnostics.measurement_fault
            && !matches!(
                diagnostics.update,
                UpdateStatus::SkippedDropped | UpdateStatus::SkippedFrozen
            );
        self.blind_run = if trusted {
            0
        } else {
            self.blind_run.saturating_add(1)
        };
        if self.blind_expired() {
            torque = Wheels::zeros();
            diagnostics.blind_stop = true;
        }
        self.count(&diagnostics);
        diagnostics.counters = self.counters;
        self.previous_pose = Some(pose);
        self.predicted_pose = Some(predicted);
        self.nu_c_now = Some(nu_c_next);
        let out = StepOutput {
            torque,
            nu_command: nu_c_next,
            diagnostics,
        };
        self.last_output = Some(out);
        out
    }

    fn count(&mut self, d: &StepDiagnostics) {
        let c = &mut self.counters;
        let inc = |v: &mut u64, on: bool| *v += u64::from(on);
        inc(
            &mut c.bad_measurement,
            d.measurement_fault
                && d.update != UpdateStatus::SkippedDropped
                && d.update != UpdateStatus::SkippedFrozen
                && d.update != UpdateStatus::SkippedGated,
        );
        inc(&mut c.dropped, d.update == UpdateStatus::SkippedDropped);
        inc(&mut c.frozen, d.update == UpdateStatus::SkippedFrozen);
        inc(&mut c.gated, d.update == UpdateStatus::SkippedGated);
        inc(&mut c.clipped, d.update == UpdateStatus::Clipped);
        inc(&mut c.gate_reopened, d.update == UpdateStatus::GateReopened);
        inc(&mut c.numerical, d.update == UpdateStatus::SkippedNumerical);
        inc(&mut c.timing, d.timing_fault);
        inc(&mut c.saturated, d.saturated);
        inc(&mut c.gain_suspect, d.gain_suspect);
        inc(&mut c.law_singular, d.law_singular);
        inc(&mut c.torque_fault, d.torque_fault);
        inc(&mut c.covariance, d.covariance_bounded);
        inc(&mut c.pose_rejected, d.pose_rejected);
        inc(&mut c.estimate_resets, d.estimate_reset);
        inc(&mut c.blind_stops, d.blind_stop);
        inc(&mut c.plant_changes, d.plant_change);
    }

    /// Whether the blind stop is due: no trusted sample for
    /// [`blind_stop`](Self::blind_stop).
    fn blind_expired(&self) -> bool {
        self.blind_stop
            .is_some_and(|s| self.blind_run > 0 && self.spans(self.blind_run, s))
    }
}

/// Default of [`TrackingController::hold_timeout`] (s): ros2_control's
/// `diff_drive_controller` default `cmd_vel_timeout`.
pub const DEFAULT_HOLD_TIMEOUT: f64 = 0.5;

/// Default of [`TrackingController::resync_after`] (`K`).
pub const DEFAULT_RESYNC_AFTER: u32 = 5;

fn check_torque_limit(l: f64) -> Result<f64, RangeError> {
    check_bound(l > 0.0, "torque_limit", l, "> 0 N m (or none)")
}

fn check_hold_timeout(t: f64) -> Result<f64, RangeError> {
    check_bound(t > 0.0, "hold_timeout", t, "> 0 s (inf: hold forever)")
}

fn check_blind_stop(s: f64) -> Result<f64, RangeError> {
    check_bound(s > 0.0, "blind_stop", s, "> 0 s (none or 0: off)")
}

/// A timestamp `t` is refused when the spacing of doubles at `t` (its ulp)
/// exceeds this fraction of the period `T`: `dt` could not be told to
/// better than an eighth of a period (with `T = 50 ms`, from `|t| ≥ 2⁴⁵ s
/// ≈ 3.5·10¹³ s`; a Unix time in seconds has an ulp of 2.4·10⁻⁷ s). Such a
/// clock cannot be re-anchored on either: every sample is rejected, and the
/// held torque becomes zero after the hold timeout.
pub const TIMESTAMP_RESOLUTION: f64 = 0.125;

/// The spacing of doubles at `t` (`+∞` at the largest finite magnitude).
fn ulp(t: f64) -> f64 {
    let a = t.abs();
    f64::from_bits(a.to_bits() + 1) - a
}

fn check_resync_after(k: u32) -> Result<u32, RangeError> {
    if k == 0 {
        return Err(RangeError::keyed("resync_after", "K", 0.0, ">= 1"));
    }
    Ok(k)
}

fn finite_ref(r: &RefSample) -> bool {
    all_finite(&r.pose) && r.v.is_finite() && r.omega.is_finite()
}

impl<D: DynamicController> Controller for TrackingController<D> {
    fn step(&mut self, input: &StepInput) -> StepOutput {
        self.run_step(input, true, None)
    }

    fn step_at(&mut self, t: f64, input: &StepInput) -> StepOutput {
        // A timestamp too coarse to resolve the period (see
        // `TIMESTAMP_RESOLUTION`): `t + T` may round to `t`.
        let coarse = t.is_finite()
            && self
                .valid_period()
                .is_some_and(|p| ulp(t) > TIMESTAMP_RESOLUTION * p);
        let dt = self.last_time.map(|last| t - last);
        let bad_order = !t.is_finite() || coarse || dt.is_some_and(|d| d <= 0.0 || !d.is_finite());
        let mut resynced = false;
        if bad_order {
            if let Some(mut out) = self.last_output {
                self.rejected_run = self.rejected_run.saturating_add(1);
                self.stale_run = self.stale_run.saturating_add(1);
                self.blind_run = self.blind_run.saturating_add(1);
                self.counters.timing += 1;
                if t.is_finite() && !coarse && self.rejected_run >= self.resync_after.max(1) {
                    // K rejections in a row: it is the clock that moved, not
                    // the samples. Re-anchor on this one.
                    resynced = true;
                    self.counters.resyncs += 1;
                } else {
                    // Rejected: hold the previous torque, leave every state
                    // untouched; once the torque is older than the hold
                    // timeout (counted from the last sample at a trusted
                    // timestamp, so re-anchorings do not restart it), or
                    // with no trusted sample for the blind stop, zero.
                    out.diagnostics.hold_expired = false;
                    out.diagnostics.blind_stop = false;
                    out.diagnostics.plant_change = false;
                    if self.spans(self.stale_run, self.hold_timeout) {
                        out.torque = Wheels::zeros();
                        out.diagnostics.hold_expired = true;
                        self.counters.hold_expired += 1;
                    } else if self.blind_expired() {
                        out.torque = Wheels::zeros();
                        out.diagnostics.blind_stop = true;
                        self.counters.blind_stops += 1;
                    }
                    out.diagnostics.timing_fault = true;
                    out.diagnostics.resynced = false;
                    out.diagnostics.update = if out.diagnostics.update == UpdateStatus::NotAdaptive
                    {
                        UpdateStatus::NotAdaptive
                    } else {
                        UpdateStatus::SkippedTiming
                    };
                    out.diagnostics.innovation = None;
                    out.diagnostics.counters = self.counters;
                    self.last_output = Some(out);
                    return out;
                }
            }
        }
        self.rejected_run = 0;
        if !resynced {
            self.stale_run = 0;
        }
        let timing_ok = match (dt, self.valid_period()) {
            (Some(d), Some(p)) => (d - p).abs() <= self.timing_tolerance.max(0.0) * p,
            _ => true,
        };
        if t.is_finite() && !coarse {
            self.last_time = Some(t);
        }
        // A re-anchored sample's `dt` is meaningless: the law runs, the
        // estimator update does not (counted as a timing fault above).
        let dt_ratio = match (dt, self.valid_period()) {
            (Some(d), Some(p)) if !bad_order && d > 0.0 && d.is_finite() => Some(d / p),
            _ => None,
        };
        let mut out = self.run_step(input, timing_ok && !bad_order, dt_ratio);
        if resynced {
            out.diagnostics.resynced = true;
            out.diagnostics.timing_fault = true;
            // A re-anchoring does not make the torque younger: without a
            // sample at a trusted timestamp for the hold timeout, zero.
            if self.spans(self.stale_run, self.hold_timeout) {
                out.torque = Wheels::zeros();
                out.diagnostics.hold_expired = true;
                self.counters.hold_expired += 1;
            }
            out.diagnostics.counters = self.counters;
            if let Some(o) = self.last_output.as_mut() {
                o.torque = out.torque;
                o.diagnostics = out.diagnostics;
            }
        }
        out
    }

    fn reset(&mut self) {
        self.previous_pose = None;
        self.rejected_run = 0;
        self.stale_run = 0;
        self.blind_run = 0;
        self.pose_rejections = 0;
        self.predicted_pose = None;
        self.nu_c_now = None;
        self.last_time = None;
        self.last_output = None;
        self.counters = crate::safety::FaultCounters::default();
        self.dynamic.reset();
    }
}

#[cfg(all(test, feature = "serde"))]
mod serde_tests {
    use super::UpdateStatus;

    #[derive(serde::Serialize, serde::Deserialize)]
    struct Wrap {
        v: UpdateStatus,
    }

    /// The serde spelling of every status is its [`UpdateStatus::name`].
    #[test]
    fn serde_names_are_the_log_names() {
        use UpdateStatus::*;
        for s in [
            NotAdaptive,
            FirstStep,
            Ran,
            SkippedBadMeasurement,
            SkippedNumerical,
            SkippedDropped,
            SkippedFrozen,
            SkippedGated,
            SkippedTiming,
            GateReopened,
            Reanchored,
            Clipped,
        ] {
            // Exhaustive: a new variant must be listed here.
            match s {
                NotAdaptive
                | FirstStep
                | Ran
                | SkippedBadMeasurement
                | SkippedNumerical
                | SkippedDropped
                | SkippedFrozen
                | SkippedGated
                | SkippedTiming
                | GateReopened
                | Reanchored
                | Clipped => {}
            }
            let text = toml::to_string(&Wrap { v: s }).unwrap();
            assert_eq!(text.trim(), format!("v = \"{}\"", s.name()));
            let back: Wrap = toml::from_str(&text).unwrap();
            assert_eq!(back.v, s);
        }
    }
}
