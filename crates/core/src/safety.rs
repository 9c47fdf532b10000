//! Protection layers of the adaptive controller, and the counters that
//! report them.
//!
//! The paper's algorithms assume clean data. A controller on a robot meets
//! NaN encoder readings, frozen sensors, dropped samples, outliers, payload
//! changes, timing jitter and covariance drift. Each protection below is
//! documented where it acts and can be switched off; [`SafetyConfig::paper`]
//! switches all of them off except the handling of non-finite data (used by
//! the simulation study, so that it runs the paper's algorithms unchanged),
//! [`SafetyConfig::robust`] is the setting for a real loop.
//!
//! | fault | detection | action | status |
//! |---|---|---|---|
//! | NaN / ±∞ / beyond `max_wheel_speed` wheel speed (one or both wheels, not both NaN); a sensor's own `y` beyond `2 · max_wheel_speed` | finiteness and bound; a finite reading beyond the bound is *accepted* when the robot's motion confirms it: `\|ν_k − (2p − ν_{k−1})\| ≤ ½\|ν_k\|` per wheel, `p` the wheel speeds the last two accepted poses imply ([`DynamicInput::pose_nu`](crate::DynamicInput::pose_nu)) (the bound stops spikes and offsets, it does not blind the controller of a robot that really moves that fast) | update skipped, `P ← P + Q_ρ`, model prediction of `ν_k` used | [`SkippedBadMeasurement`](crate::UpdateStatus::SkippedBadMeasurement) |
//! | dropped sample | both wheel speeds NaN | as above | [`SkippedDropped`](crate::UpdateStatus::SkippedDropped) |
//! | frozen sensor | the reading repeats `freeze_samples` times while the model predicts a change of more than `freeze_gap`, or while the command moves more than `freeze_gap` away from its value when the reading was first seen (this catches a sensor frozen from the first sample) | as above (the repeated reading never drives the law once frozen) | [`SkippedFrozen`](crate::UpdateStatus::SkippedFrozen) |
//! | outlier | `iᵀ(S + C)⁻¹i > 100 · nis_gate` (χ²₂), `C` the running innovation covariance (window `gate_window`), after `gate_warmup` updates, and the change not confirmed (next row) | update skipped; the model prediction replaces the reading for control | [`SkippedGated`](crate::UpdateStatus::SkippedGated) |
//! | abrupt real change (friction, a collision, the end of a freeze) | a gross outlier whose jump the pose confirms (`\|ν_k − (2p − ν_{k−1})\| ≤ ½\|ν_k − ν_{k−1}\|` per wheel), or, failing that, continued by the next reading (`‖e − d‖ < ½‖e‖`, `d` the rejected reading minus its substitute, `e` the next reading minus the model's prediction) | learned from at once, as the paper's filter would (no `P` inflation: in the fault bench it made the relearning overshoot), then the gate stays open (never rejects) for up to `gate_reopen_after` updates, until the statistic is back below `nis_gate` | [`GateReopened`](crate::UpdateStatus::GateReopened) |
//! | moderate exceedance (a manoeuvre's model error, a real change) | `nis_gate < iᵀ(S + C)⁻¹i ≤ 100 · nis_gate` | update runs with `i` scaled onto the gate's boundary (Huber-type, bounded influence); `i` widens `C`; the reading drives the law | [`Clipped`](crate::UpdateStatus::Clipped) |
//! | gradual real change (payload) | `gate_reopen_after` consecutive exceedances (clipped or rejected) | `P ← c · P`, `c = min(reopen_inflation, tr P₀ / tr P)`, then the update runs ungated | [`GateReopened`](crate::UpdateStatus::GateReopened) |
//! | timing | `dt ≤ 0` | step rejected, previous torque held | `timing_fault` |
//! | clock jump | `resync_after` (`K`) consecutive `dt ≤ 0` rejections ([`TrackingController`](crate::TrackingController)) | re-anchored on the new clock: that sample drives the law, the next updates | `resynced`, `resyncs` |
//! | stale torque | a torque held for `hold_timeout` (default 0.5 s), counted from the last sample at a trusted timestamp (re-anchorings do not restart it) | torque zero at once (as ros2_control's `diff_drive_controller` on `cmd_vel_timeout`) | `hold_expired` |
//! | gradual plant change (payload, wear) | a two-sided CUSUM of a ±20 % change of the acceleration scale, against a least-squares fit of the wheel dynamics on the readings and applied torques (not the network), exceeds `change_threshold` (see the field and [`crate::change`]) | none (a flag; the clipped updates and the reopening learn the change) | `plant_change`, `plant_changes` |
//! | timestamp too coarse | `ulp(t) > T/8` ([`TIMESTAMP_RESOLUTION`](crate::controller::TIMESTAMP_RESOLUTION)): `t + T` may round to `t` | rejected as `dt ≤ 0`, never re-anchored on; zero after `hold_timeout` | `timing_fault` |
//! | blind | no trusted sample (one not rejected, replaced, dropped or frozen) for `blind_stop` (opt-in, [`TrackingController::blind_stop`](crate::TrackingController::blind_stop)) | torque zero until a trusted sample | `blind_stop`, `blind_stops` |
//! | timing | `\|dt − T\| > timing_tolerance · T` | with `timing_noise` (robust): update with the timing's uncertainty as extra measurement noise (see the field); without: update skipped (the model assumes period `T`); the law runs | `timing_fault`; without `timing_noise` [`SkippedTiming`](crate::UpdateStatus::SkippedTiming) |
//! | pose out of range | `\|x\|` or `\|y\|` beyond `max_position` | extrapolated pose used | `pose_rejected`, `measurement_fault` |
//! | pose jump | farther from the last accepted pose than `pose_jump_margin · n · T · r · max(max_wheel_speed, \|ν_k\|∞)` (heading: that over `b`; the wheel reading, an independent sensor, widens the reach); accepted after `gate_reopen_after` in a row | extrapolated pose used | `pose_rejected`, `measurement_fault` |
//! | estimate | an entry of `ẑ` beyond `max_estimate` or non-finite, or a non-finite diagonal of `P` | `(ẑ, P) ← (ẑ₀, P₀)`, gate warm-up restarted | `estimate_reset`, `estimate_resets` |
//! | estimate replaced from outside (a reset: [`AdaptiveDynamics::reset_estimate`](crate::AdaptiveDynamics::reset_estimate)) | the call | gate warm-up restarted (the fresh estimate relearns ungated, its innovations not judged by the old filter's window) | `resets` |
//! | covariance | diagonal beyond `[p_floor, p_ceiling]`; failed factorisation (UKF) | scaled / raised / diagonal loading | `covariance_bounded`, repairs counter |
//! | gain estimate | `Ĝ` not positive definite (true `G = T M̄⁻¹` is) | with `gain_floor`, for the HCE law: eigenvalues `λ` of `Ĝ` replaced by `max(\|λ\|, floor·max\|λ\|)` for the law | `gain_suspect` |
//! | torque | beyond `torque_limit` | saturated per wheel; the estimator gets the applied torque | `saturated` |
//!
//! Configuration errors are caught at construction: the builders of
//! [`TrackingController`](crate::TrackingController) and the predictors'
//! constructors (including a zero `ẑ₀` gain, key `z0`) return a
//! [`RangeError`]; fields set directly to bad values never make a step
//! panic.

pub use crate::counters::FaultCounters;
use crate::error::{check, check_bound, RangeError};

/// The range of a wheel-speed bound (key `max_wheel_speed`): `> 0`, `+∞`
/// (no bound) allowed.
pub(crate) fn check_max_wheel_speed(v: f64) -> Result<f64, RangeError> {
    check_bound(v > 0.0, "max_wheel_speed", v, "> 0 rad/s (inf: no bound)")
}

/// Settings of the protection layers (see the module docs).
///
/// [`validate`](Self::validate) checks the range given on each field; the
/// error's key is the field name. Counts (`u32`) other than
/// `gate_reopen_after` accept any value.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct SafetyConfig {
    /// Wheel-speed readings with `|ν| >` this (rad/s) are rejected.
    /// Range: `max_wheel_speed > 0`; `+∞` (no bound) allowed.
    pub max_wheel_speed: f64,
    /// Gate on the normalised innovation squared (χ² with 2 degrees of
    /// freedom); `None` disables gating. The statistic is `iᵀ (S + C)⁻¹ i`
    /// with `C` the running covariance of the accepted innovations: the
    /// paper's filter is overconfident (with `Q_ρ = 10⁻⁸` its `S` falls far
    /// below the innovations' actual spread: median `iᵀS⁻¹i` ≈ 470 in our
    /// simulation), and a gate on `S` alone would reject almost every sample.
    /// Range: `None`, or `Some(g)` with `g > 0`, finite.
    pub nis_gate: Option<f64>,
    /// Updates before the gate is armed: while the network is still far from
    /// the plant the filter's innovation covariance is not yet calibrated.
    /// Range: any.
    pub gate_warmup: u32,
    /// Window `W` (updates) of the running innovation covariance `C` of the
    /// gate: `C ← (1 − w) C + w i iᵀ`, `w = 1 / min(n, W)`, over the accepted
    /// innovations and the gated ones below the gross-outlier level (100 ×
    /// the gate). Range: `gate_window >= 1`.
    pub gate_window: u32,
    /// Consecutive gate rejections after which the gate reopens.
    /// Range: `gate_reopen_after >= 1` (0 would reopen the gate at every
    /// update, i.e. never gate).
    pub gate_reopen_after: u32,
    /// Factor applied to `P` when the gate reopens, capped so that
    /// `trace(P)` does not exceed `trace(P₀)`.
    /// Range: `reopen_inflation >= 1`, finite.
    pub reopen_inflation: f64,
    /// Consecutive repeats of a reading that count as a frozen sensor (0: off).
    /// Range: any.
    pub freeze_samples: u32,
    /// A repeat counts only while the model predicts a change of the wheel
    /// speeds over the period larger than this (rad/s): at constant speed,
    /// repeated quantised readings are normal.
    /// Range: `freeze_gap >= 0`, finite.
    pub freeze_gap: f64,
    /// Floor on the diagonal of `P`. Range: `p_floor >= 0`, finite.
    pub p_floor: f64,
    /// Ceiling on the diagonal of `P` (scales `P` down as a whole).
    /// Range: `p_ceiling > 0` and `p_ceiling >= p_floor`; `+∞` (no ceiling)
    /// allowed.
    pub p_ceiling: f64,
    /// Gain-estimate guard: when `Ĝ` is not positive definite, the law uses
    /// `Ĝ` with its eigenvalues `ĝ₁ ± ĝ₂` replaced by `max(|λ|, floor · max|λ|)`
    /// (the true `G = T M̄⁻¹` is positive definite, so a negative eigenvalue is
    /// a sign error, and a vanishing one would make the law divide by zero);
    /// `None`: use `Ĝ` as is. It acts for the certainty-equivalence law only
    /// (`Q₁ + Q₃ = 0`, HCE): the cautious and dual laws are regularised by
    /// their `P_GG` term already (`gain_suspect` is flagged for all).
    /// Range: `None`, or `Some(f)` with `0 < f <= 1`.
    pub gain_floor: Option<f64>,
    /// Pose readings with `|x|` or `|y|` beyond this (m) are rejected like a
    /// non-finite pose (the extrapolated pose replaces them).
    /// Range: `max_position > 0`; `+∞` (no bound) allowed.
    pub max_position: f64,
    /// Pose jump gate: a pose reading farther from the last accepted pose
    /// than `margin · n · T · r · max_wheel_speed` (m; heading: that over
    /// `b`, rad) is rejected, `n` the number of periods since the last
    /// accepted pose, `r`, `b` the wheel radius and half axle of the
    /// kinematic law. `r · max_wheel_speed` bounds the speed of every point
    /// of the rim, so no real motion exceeds it with `margin >= 1`; the margin
    /// absorbs pose noise and timing jitter. After `gate_reopen_after`
    /// consecutive rejections the reading is accepted (a real relocation,
    /// e.g. a localisation reset). Needs a finite `max_wheel_speed` and a
    /// period; `None` disables it.
    /// Range: `None`, or `Some(m)` with `m >= 1`, finite.
    pub pose_jump_margin: Option<f64>,
    /// Sanity bound on the estimate: when an entry of `ẑ` exceeds this in
    /// magnitude or is non-finite, or `P` has a non-finite diagonal, `(ẑ, P)`
    /// are reset to the prior `(ẑ₀, P₀)`, counted
    /// ([`estimate_resets`](FaultCounters::estimate_resets)) and flagged
    /// ([`estimate_reset`](crate::StepDiagnostics::estimate_reset)).
    /// `+∞`: no check (the paper's setting).
    /// Range: `max_estimate > 0`; `+∞` allowed.
    pub max_estimate: f64,
    /// Threshold `h` (nats) of the gradual-change detector
    /// ([`crate::change`]): a recursive least-squares fit (window 400
    /// updates) of the wheels' summed speed increment on the applied torque
    /// and the wheel speeds, `y_s ≈ ŷ = θᵀφ`, and a two-sided CUSUM of the
    /// log-likelihood ratio of its residual `e` against `e = ±ρ ŷ` (the
    /// accelerations scaled by `1 ± ρ`, `ρ = 0.2`, as a payload put on or
    /// taken off scales them), `ℓ = min(2, (±ρ ŷ e − ½ ρ² ŷ²) / σ²)`, `σ²`
    /// the residual's running spread, `e` clipped at `±3σ`. It is armed
    /// after 200 updates and folds the updates that ran or were clipped,
    /// on time. When `g > h` the step is flagged
    /// ([`plant_change`](crate::StepDiagnostics::plant_change), counted in
    /// [`plant_changes`](FaultCounters::plant_changes)) and `g` restarts
    /// from 0. A flag only (torques and estimates are unchanged); it runs
    /// with the gate (`nis_gate`), so it is inert under
    /// [`paper`](Self::paper). `+∞`: off. The default (120) is 1.5 × the
    /// largest `g` of the 600 fault-free runs of Monte Carlo trials
    /// 100-199 under `robust` (six adaptive controllers, the demanding
    /// trajectory), a calibration set apart from the fault bench's seeds.
    /// Range: `change_threshold > 0`; `+∞` allowed.
    pub change_threshold: f64,
    /// A sample off its period by more than the timing tolerance
    /// (`|dt − T| > timing_tolerance · T`, `dt > 0`) still updates the
    /// estimator, with the increment's uncertainty from its timing as extra
    /// measurement noise: `y_k` spans `dt`, not `T`, so it may differ from
    /// the one-period model's `ŷ_k` by up to `(dt/T − 1) ŷ_k`, and
    /// `R ← R_ε + e eᵀ`, `e = (dt/T − 1)(f̂ + Ĝ τ_{k−1})` (the model's
    /// increment scaled by the timing error). Whether the sample was taken
    /// late or only stamped late, the update weighs it by what its timing
    /// leaves known, instead of not learning from it; a fresh estimate (a
    /// reset) that must learn during timing jitter is not left to drive
    /// the law uncorrected. `false`: the update is skipped (the model
    /// assumes period `T`).
    pub timing_noise: bool,
}

/// Default of [`SafetyConfig::change_threshold`] (nats): 1.5 × the
/// largest CUSUM of 600 fault-free calibration runs (see the field).
pub const DEFAULT_CHANGE_THRESHOLD: f64 = 120.0;

/// `χ²₂` quantile at 99.9 %: `−2 ln(0.001)`.
pub const CHI2_2_999: f64 = 13.815_510_557_964_274;

impl SafetyConfig {
    /// The paper's algorithms unchanged: only non-finite data are handled.
    #[must_use]
    pub const fn paper() -> Self {
        Self {
            max_wheel_speed: f64::INFINITY,
            nis_gate: None,
            gate_warmup: 0,
            gate_window: 200,
            gate_reopen_after: 5,
            reopen_inflation: 10.0,
            freeze_samples: 0,
            freeze_gap: 0.5,
            p_floor: 0.0,
            p_ceiling: f64::INFINITY,
            gain_floor: None,
            max_position: f64::INFINITY,
            pose_jump_margin: None,
            max_estimate: f64::INFINITY,
            change_threshold: DEFAULT_CHANGE_THRESHOLD,
            timing_noise: false,
        }
    }

    /// The protections for a real control loop: wheel speeds beyond
    /// 100 rad/s rejected (6 m/s at the rim of a 6.25 cm wheel), NIS gate at
    /// χ²₂ 99.9 % on a 10-update innovation window, armed after 400 updates
    /// and reopening after 5 exceedances with `P` inflated tenfold (at most
    /// back to `trace(P₀)`), frozen after 5 repeats while a change above
    /// 0.02 rad/s is predicted or commanded, `P` diagonal within
    /// `[10⁻¹², 10]`, gain guard at 5 % (HCE), positions within 10⁴ m, pose
    /// jumps gated at twice the reach of the wheels, `ẑ` within ±10³.
    ///
    /// With no fault it costs at most ~1.06 × the paper setting (median of
    /// 100 trials, every adaptive controller; the HCE laws gain 15–30 %),
    /// rejects 0–0.01 % of the samples and clips 0.2–0.5 % (the example
    /// `robust_overhead` of dualctl-sim).
    #[must_use]
    pub const fn robust() -> Self {
        Self {
            max_wheel_speed: 100.0,
            nis_gate: Some(CHI2_2_999),
            gate_warmup: 400,
            gate_window: 10,
            gate_reopen_after: 5,
            reopen_inflation: 10.0,
            freeze_samples: 5,
            freeze_gap: 0.02,
            p_floor: 1e-12,
            p_ceiling: 10.0,
            gain_floor: Some(0.05),
            max_position: 1e4,
            pose_jump_margin: Some(2.0),
            max_estimate: 1e3,
            change_threshold: DEFAULT_CHANGE_THRESHOLD,
            timing_noise: true,
        }
    }
}

impl SafetyConfig {
    /// Checks every field against the range in its documentation, in field
    /// order; the first bad value is returned, keyed by its field name.
    pub fn validate(&self) -> Result<(), RangeError> {
        check_max_wheel_speed(self.max_wheel_speed)?;
        if let Some(g) = self.nis_gate {
            check(g > 0.0, "nis_gate", "nis_gate", g, "> 0 (or none)")?;
        }
        if self.gate_window == 0 {
            return Err(RangeError::keyed("gate_window", "gate_window", 0.0, ">= 1"));
        }
        if self.gate_reopen_after == 0 {
            return Err(RangeError::keyed(
                "gate_reopen_after",
                "gate_reopen_after",
                0.0,
                ">= 1",
            ));
        }
        check(
            self.reopen_inflation >= 1.0,
            "reopen_inflation",
            "reopen_inflation",
            self.reopen_inflation,
            ">= 1",
        )?;
        check(
            self.freeze_gap >= 0.0,
            "freeze_gap",
            "freeze_gap",
            self.freeze_gap,
            ">= 0 rad/s",
        )?;
        check(
            self.p_floor >= 0.0,
            "p_floor",
            "p_floor",
            self.p_floor,
            ">= 0",
        )?;
        check_bound(
            self.p_ceiling > 0.0,
            "p_ceiling",
            self.p_ceiling,
            "> 0 (inf: no ceiling)",
        )?;
        check_bound(
            self.p_ceiling >= self.p_floor,
            "p_ceiling",
            self.p_ceiling,
            ">= p_floor",
        )?;
        if let Some(f) = self.gain_floor {
            check(
                f > 0.0 && f <= 1.0,
                "gain_floor",
                "gain_floor",
                f,
                "in (0, 1] (or none)",
            )?;
        }
        check_bound(
            self.max_position > 0.0,
            "max_position",
            self.max_position,
            "> 0 m (inf: no bound)",
        )?;
        if let Some(m) = self.pose_jump_margin {
            check(
                m >= 1.0,
                "pose_jump_margin",
                "pose_jump_margin",
                m,
                ">= 1 (or none)",
            )?;
        }
        check_bound(
            self.max_estimate > 0.0,
            "max_estimate",
            self.max_estimate,
            "> 0 (inf: no check)",
        )?;
        check_bound(
            self.change_threshold > 0.0,
            "change_threshold",
            self.change_threshold,
            "> 0 nats (inf: off)",
        )?;
        Ok(())
    }
}

impl Default for SafetyConfig {
    fn default() -> Self {
        Self::paper()
    }
}
