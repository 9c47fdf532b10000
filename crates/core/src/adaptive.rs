//! The dual adaptive dynamic controller: an estimator of Section III-C and
//! the [`DualLaw`], composed. With [`EkfPredictor`] it is the EKF-based
//! scheme (Algorithm III.1 + (18)); with [`UkfPredictor`] the UT-based scheme
//! (Algorithm III.2 + (25)); the [`Mode`](crate::law::Mode) of the law picks
//! HCE, cautious or dual. The six adaptive controllers of the paper are
//! therefore six values of one type.

use crate::change::ChangeDetector;
use crate::computed_torque::measurement_ok;
use crate::controller::{
    DynamicController, DynamicInput, StepDiagnostics, TrackingController, UpdateStatus,
};
use crate::estimator::{EkfPredictor, Gate, ParameterEstimator, UkfPredictor, UpdateOutcome};
use crate::law::DualLaw;
use crate::math::{all_finite, Mat2, NetInput, ParamCov, ParamVec, Vec2, Wheels};
use crate::safety::SafetyConfig;

/// What the controller remembers of instant `k − 1`.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Previous {
    x: NetInput,
    nu: Wheels,
    tau: Wheels,
    f_hat: Vec2,
    g_hat: Mat2,
    repairs: u64,
    /// Whether `nu` is an accepted reading (not a model prediction).
    measured: bool,
}

/// A reading rejected as a gross outlier, kept for one step: if the next
/// reading continues it, it was a real change of the plant and is learned
/// from after all (see [`AdaptiveDynamics::change_confirmed`]).
#[derive(Debug, Clone, Copy, PartialEq)]
struct Pending {
    /// The update's input `x_{k−1}`, torque `τ_{k−1}` and `y_k`.
    x: NetInput,
    tau: Wheels,
    y: Wheels,
    /// The rejected reading `ν_k`.
    nu: Wheels,
}

/// The dual adaptive dynamic stage: estimator `E` + [`DualLaw`].
///
/// One step at instant `k`:
/// 1. `y_k = ν_k − ν_{k−1}` (or the sensor's own `y_k`);
/// 2. the estimator update with `(x_{k−1}, τ_{k−1}, y_k)` gives
///    `(ẑ_{k+1}, P_{k+1})`, where `τ_{k−1}` is the torque actually applied
///    (reported by the caller, or the saturated command);
/// 3. the moments of `y_{k+1}` at `x_k` and the law give `τ_k`.
///
/// # Bad data
/// The protections of [`SafetyConfig`] (see [`crate::safety`]) act here:
/// whenever the measurement cannot be used (non-finite or out of bound,
/// dropped, frozen, gated, bad timing) the update is skipped (`ẑ` kept,
/// `P ← P + Q_ρ`) and the model's own prediction
/// `ν̂_k = ν_{k−1} + f̂_{k−1} + Ĝ_{k−1} τ_{k−1}` stands in for `ν_k`.
#[derive(Debug, Clone)]
pub struct AdaptiveDynamics<E, const N: usize> {
    /// The parameter estimator.
    pub estimator: E,
    /// The control law.
    pub law: DualLaw,
    /// The protection layers (default [`SafetyConfig::paper`]).
    pub safety: SafetyConfig,
    initial: (ParamVec<N>, ParamCov<N>),
    previous: Option<Previous>,
    last_reading: Option<Wheels>,
    /// The command `ν_{c,k+1}` when the current reading was first seen.
    freeze_anchor: Option<Wheels>,
    repeats: u32,
    rejections: u32,
    updates: u32,
    innovation_cov: Mat2,
    resets: u64,
    pending: Option<Pending>,
    /// Updates left with the gate open after a confirmed plant change.
    open_for: u32,
    /// The gradual-change detector.
    change: ChangeDetector,
}

impl<E: ParameterEstimator<N>, const N: usize> AdaptiveDynamics<E, N> {
    /// Composes an estimator and a law.
    #[must_use]
    pub fn new(estimator: E, law: DualLaw) -> Self {
        let initial = (*estimator.estimate(), *estimator.covariance());
        Self {
            estimator,
            law,
            safety: SafetyConfig::paper(),
            initial,
            previous: None,
            last_reading: None,
            freeze_anchor: None,
            repeats: 0,
            rejections: 0,
            updates: 0,
            innovation_cov: Mat2::zeros(),
            resets: 0,
            pending: None,
            open_for: 0,
            change: ChangeDetector::new(),
        }
    }

    /// Sets the protection layers.
    #[must_use]
    pub fn with_safety(mut self, safety: SafetyConfig) -> Self {
        self.safety = safety;
        self
    }

    /// Replaces the estimate `(ẑ_{k+1}, P_{k+1})` mid-run (the line test of
    /// Section IV-B); the controller carries on from the next step.
    ///
    /// The gate's warm-up restarts, as after the sanity reset of
    /// [`SafetyConfig::max_estimate`]: its innovation window was calibrated
    /// on the filter before the reset, and the fresh estimate's innovations
    /// would be clipped and rejected as outliers while it relearns (in the
    /// fault bench's moderate storm, a reset after a plant change then
    /// diverged where the paper's ungated filter did not). No effect
    /// without a gate ([`SafetyConfig::paper`]).
    pub fn reset_estimate(&mut self, z: &ParamVec<N>, p: &ParamCov<N>) {
        self.restart(z, p);
        self.resets += 1;
    }

    /// `(ẑ, P) ← (z, p)` with the gate restarted: warm-up, innovation
    /// window, pending reading and open-gate count (a fresh estimate is not
    /// judged by the window of the old one).
    fn restart(&mut self, z: &ParamVec<N>, p: &ParamCov<N>) {
        self.estimator.reset(z, p);
        self.rejections = 0;
        self.updates = 0;
        self.innovation_cov = Mat2::zeros();
        self.pending = None;
        self.open_for = 0;
    }

    /// How many times [`reset_estimate`](Self::reset_estimate) was called.
    #[must_use]
    pub fn resets(&self) -> u64 {
        self.resets
    }

    /// Classifies the wheel-speed reading: `Ok(())` if usable, or the status
    /// explaining why not.
    fn classify(&mut self, input: &DynamicInput) -> Result<(), UpdateStatus> {
        let nu = &input.nu;
        if nu[0].is_nan() && nu[1].is_nan() {
            return Err(UpdateStatus::SkippedDropped);
        }
        // `y_k = ν_k − ν_{k−1}` is bounded by twice the wheel-speed bound.
        if !((measurement_ok(nu, self.safety.max_wheel_speed) || self.motion_confirms(input))
            && input
                .y
                .is_none_or(|y| measurement_ok(&y, 2.0 * self.safety.max_wheel_speed)))
        {
            return Err(UpdateStatus::SkippedBadMeasurement);
        }
        if self.safety.freeze_samples > 0 {
            // A repeat counts when the wheels should have changed speed:
            // the model predicts a change over the last period, or the
            // command has moved away from where it was when the reading was
            // first seen (this catches a sensor frozen from the first
            // sample, before the model has learned anything).
            let predicted_change = self
                .previous
                .map(|p| {
                    let tau = input.applied_torque.filter(all_finite).unwrap_or(p.tau);
                    (p.f_hat + p.g_hat * tau).amax()
                })
                .unwrap_or(0.0);
            if self.last_reading == Some(*nu) {
                let command_moved = self
                    .freeze_anchor
                    .map_or(0.0, |c| (input.nu_c_next - c).amax());
                if predicted_change > self.safety.freeze_gap
                    || command_moved > self.safety.freeze_gap
                {
                    self.repeats = self.repeats.saturating_add(1);
                }
            } else {
                self.repeats = 0;
                self.freeze_anchor = Some(input.nu_c_next).filter(all_finite);
            }
            self.last_reading = Some(*nu);
            if self.repeats >= self.safety.freeze_samples {
                return Err(UpdateStatus::SkippedFrozen);
            }
        }
        let usable_late = self.safety.timing_noise && input.dt_ratio.is_some();
        if !(input.timing_ok || usable_late) {
            return Err(UpdateStatus::SkippedTiming);
        }
        Ok(())
    }

    /// Whether the robot's motion confirms a finite wheel-speed reading
    /// beyond [`SafetyConfig::max_wheel_speed`]: the pose readings give the
    /// average speed `p` of each wheel over the last period
    /// ([`DynamicInput::pose_nu`]); with the speed `ν_{k−1}` the controller
    /// used at the last step, a reading `ν_k` of a wheel beyond the bound is
    /// confirmed when `|ν_k − (2p − ν_{k−1})| ≤ ½ |ν_k|` (the end point of a
    /// change at constant acceleration, with room for any other shape). A
    /// spike or a sensor offset does not move the robot and is rejected;
    /// the readings of a robot that really moves that fast are not (rejecting
    /// them would blind the controller just when it must act).
    fn motion_confirms(&self, input: &DynamicInput) -> bool {
        let bound = self.safety.max_wheel_speed;
        let (Some(p), Some(prev)) = (input.pose_nu, self.previous) else {
            return false;
        };
        all_finite(&input.nu)
            && (0..2).all(|j| {
                let v = input.nu[j];
                v.abs() <= bound || (v - (2.0 * p[j] - prev.nu[j])).abs() <= 0.5 * v.abs()
            })
    }

    /// Whether the robot's motion confirms the jump of a reading the gate
    /// rejects as a gross outlier: with `p` the wheels' average speed over
    /// the period from the pose and `ν_{k−1}` the speed used at the last
    /// step, `|ν_k − (2p − ν_{k−1})| ≤ ½ |ν_k − ν_{k−1}|` for both wheels. A
    /// spike does not move the robot (`2p − ν_{k−1} ≈ ν_{k−1}`).
    fn motion_confirms_jump(&self, input: &DynamicInput, prev_nu: &Wheels) -> bool {
        let Some(p) = input.pose_nu else {
            return false;
        };
        all_finite(&input.nu)
            && (0..2).all(|j| {
                let (v, u) = (input.nu[j], prev_nu[j]);
                (v - (2.0 * p[j] - u)).abs() <= 0.5 * (v - u).abs()
            })
    }

    /// Whether the reading `nu` continues the gross outlier `pending`
    /// rejected at the last step rather than the model's substitute for it:
    /// with `d = ν_pending − ν̂` (the rejected reading minus the prediction
    /// that replaced it) and `e = ν − ν̂'` (this reading minus the model's
    /// prediction from the substitute), the change is real when
    /// `‖e − d‖ < ½ ‖e‖`. A spike returns to the trend (`e ≈ 0`); a change of
    /// the plant (friction, a collision) stays where the rejected reading
    /// went (`e ≈ d`).
    fn change_confirmed(
        pending: &Pending,
        substitute: &Wheels,
        predicted: &Wheels,
        nu: &Wheels,
    ) -> bool {
        let d = pending.nu - substitute;
        let e = nu - predicted;
        all_finite(&d) && all_finite(&e) && (e - d).norm() < 0.5 * e.norm()
    }

    /// Folds the innovation `i` into the running innovation covariance `C`
    /// of the gate: an exponentially weighted mean of `i iᵀ` with weight
    /// `1 / min(n, gate_window)`, `n` the updates so far.
    fn track_innovation(&mut self, i: &Vec2) {
        if all_finite(i) {
            let window = self.safety.gate_window.max(1);
            let w = 1.0 / f64::from(self.updates.clamp(1, window));
            self.innovation_cov = self.innovation_cov * (1.0 - w) + i * i.transpose() * w;
        }
    }

    /// With a finite [`SafetyConfig::max_estimate`]: when an entry of `ẑ` is
    /// beyond it or non-finite, or a diagonal entry of `P` is non-finite,
    /// resets `(ẑ, P)` to the prior `(ẑ₀, P₀)` and restarts the gate's
    /// warm-up. Returns whether it did.
    fn reset_if_insane(&mut self) -> bool {
        let bound = self.safety.max_estimate;
        if !bound.is_finite() {
            return false;
        }
        let z = self.estimator.estimate();
        let p = self.estimator.covariance();
        let insane = z.iter().any(|v| v.is_nan() || v.abs() > bound)
            || (0..N).any(|i| !p[(i, i)].is_finite());
        if insane {
            let (z0, p0) = self.initial;
            self.restart(&z0, &p0);
        }
        insane
    }

    /// The gain matrix the law uses: `Ĝ`, or with a gain floor its eigenvalues
    /// `ĝ₁ ± ĝ₂` raised to at least the floor. Returns whether `Ĝ` was not
    /// positive definite.
    ///
    /// The floor acts only for a law without caution (`Q₄ = Q₁ + Q₃ = 0`,
    /// HCE): the cautious and dual laws' `P_GG` term keeps their 2 × 2
    /// system regular on its own, and in a 100-trial Monte Carlo with no
    /// fault the floor changed their cost by chance (median ±30 % over 20
    /// trials) more than it helped, while for HCE it prevents divergence and
    /// lowers the median cost by 15–30 % (see the example
    /// `robust_overhead` of dualctl-sim).
    fn safe_gain(&self, g: &Mat2) -> (Mat2, bool) {
        let (g1, g2) = (g[(0, 0)], g[(0, 1)]);
        let (l1, l2) = (g1 + g2, g1 - g2);
        let suspect = !(l1 > 0.0 && l2 > 0.0);
        let cautious = self.law.q4().iter().any(|q| *q != 0.0);
        match self.safety.gain_floor {
            Some(floor) if suspect && !cautious => {
                let m = l1.abs().max(l2.abs());
                let lo = if m > 0.0 { floor * m } else { floor };
                let (l1, l2) = (l1.abs().max(lo), l2.abs().max(lo));
                let (a, b) = (0.5 * (l1 + l2), 0.5 * (l1 - l2));
                (Mat2::new(a, b, b, a), suspect)
            }
            _ => (*g, suspect),
        }
    }
}

impl<E: ParameterEstimator<N>, const N: usize> DynamicController for AdaptiveDynamics<E, N> {
    fn torque(&mut self, input: &DynamicInput) -> (Wheels, StepDiagnostics) {
        let mut diag = StepDiagnostics::not_adaptive();
        let verdict = self.classify(input);
        let nu = match self.previous {
            None => {
                diag.update = UpdateStatus::FirstStep;
                match verdict {
                    Ok(()) | Err(UpdateStatus::SkippedTiming) => input.nu,
                    Err(_) => {
                        diag.measurement_fault = true;
                        Wheels::zeros()
                    }
                }
            }
            Some(prev) => {
                let tau_prev = input.applied_torque.filter(all_finite).unwrap_or(prev.tau);
                let predicted = prev.nu + prev.f_hat + prev.g_hat * tau_prev;
                // Fail safe: a late sample whose timing noise is not finite
                // (an absurd `dt` or torque) is not learned from, as without
                // `timing_noise`; never an update without its noise.
                let late = input.dt_ratio.filter(|_| !input.timing_ok);
                let verdict = match (verdict, late) {
                    (Ok(()), Some(r))
                        if !all_finite(&timing_noise(&(prev.f_hat + prev.g_hat * tau_prev), r)) =>
                    {
                        Err(UpdateStatus::SkippedTiming)
                    }
                    (v, _) => v,
                };
                let fallback = if measurement_ok(&predicted, self.safety.max_wheel_speed) {
                    predicted
                } else {
                    prev.nu
                };
                let confirmed = self.pending.take().filter(|pd| {
                    verdict.is_ok()
                        && !prev.measured
                        && input.y.is_none()
                        && Self::change_confirmed(pd, &prev.nu, &predicted, &input.nu)
                });
                match (verdict, confirmed) {
                    // The gross outlier of the last step was a real change:
                    // learn from it and from this reading (the difference to
                    // it), and keep the gate open while the model catches up.
                    (Ok(()), Some(pd)) => {
                        let _ = self.estimator.update_gated(&pd.x, &pd.tau, &pd.y, None);
                        let x_real = NetInput::new(pd.nu[0], pd.nu[1], 1.0);
                        let y = input.nu - pd.nu;
                        let outcome = self.estimator.update_gated(&x_real, &tau_prev, &y, None);
                        diag.nis = self.estimator.last_nis();
                        self.rejections = 0;
                        self.updates = self.updates.saturating_add(2);
                        self.open_for = self.safety.gate_reopen_after;
                        diag.update = UpdateStatus::GateReopened;
                        if let UpdateOutcome::Ran(i) = outcome {
                            self.track_innovation(&i);
                            diag.innovation = Some(i);
                        }
                        input.nu
                    }
                    // The first reading after a gap: `y_k = ν_k − ν_{k−1}` would
                    // span the gap with a predicted `ν_{k−1}`, so it is not
                    // learned from; the reading re-anchors the difference.
                    (Ok(()), None) if !prev.measured && input.y.is_none() => {
                        self.estimator.predict_only();
                        diag.update = UpdateStatus::Reanchored;
                        input.nu
                    }
                    (Ok(()), None) => {
                        let y = input.y.unwrap_or(input.nu - prev.nu);
                        let reopen = self.rejections >= self.safety.gate_reopen_after
                            && self.safety.nis_gate.is_some();
                        if reopen {
                            let tr0 = self.initial.1.trace();
                            let tr = self.estimator.covariance().trace();
                            let cap = if tr > 0.0 { tr0 / tr } else { 1.0 };
                            self.estimator
                                .inflate(self.safety.reopen_inflation.min(cap));
                        }
                        let armed = self.updates >= self.safety.gate_warmup;
                        let open = self.open_for > 0;
                        let gate = match self.safety.nis_gate {
                            Some(threshold) if armed && !reopen && !open => Some(Gate {
                                threshold,
                                extra: self.innovation_cov,
                                clip: GROSS_OUTLIER,
                            }),
                            // Open after a confirmed change: the statistic
                            // is measured (it closes the gate) but never
                            // rejects.
                            Some(_) if open => Some(Gate {
                                threshold: f64::INFINITY,
                                extra: self.innovation_cov,
                                clip: 1.0,
                            }),
                            _ => None,
                        };
                        diag.nis_gate = gate.map(|g| g.threshold).filter(|g| g.is_finite());
                        if let Some(r) = late {
                            // Off its period: the increment spans `dt`, the
                            // model `T` (see `SafetyConfig::timing_noise`).
                            self.estimator.add_noise_once(&timing_noise(
                                &(prev.f_hat + prev.g_hat * tau_prev),
                                r,
                            ));
                        }
                        let outcome = self.estimator.update_gated(&prev.x, &tau_prev, &y, gate);
                        diag.nis = self.estimator.last_nis();
                        if open {
                            let caught_up = match (diag.nis, self.safety.nis_gate) {
                                (Some(v), Some(g)) => v <= g,
                                _ => true,
                            };
                            self.open_for = if caught_up { 0 } else { self.open_for - 1 };
                        }
                        // The gradual-change detector: on the readings and
                        // the applied torque of a period that ran or was
                        // clipped (not a rejected outlier), on time, with the
                        // gate (so inert under the paper's setting).
                        if self.safety.nis_gate.is_some()
                            && input.timing_ok
                            && prev.measured
                            && matches!(outcome, UpdateOutcome::Ran(_) | UpdateOutcome::Clipped(_))
                        {
                            diag.plant_change = self.change.update(
                                [prev.nu[0], prev.nu[1]],
                                [tau_prev[0], tau_prev[1]],
                                [y[0], y[1]],
                                self.safety.change_threshold,
                            );
                        }
                        match outcome {
                            UpdateOutcome::Ran(i) => {
                                self.rejections = 0;
                                self.updates = self.updates.saturating_add(1);
                                if self.safety.nis_gate.is_some() {
                                    self.track_innovation(&i);
                                }
                                diag.update = if reopen {
                                    UpdateStatus::GateReopened
                                } else {
                                    UpdateStatus::Ran
                                };
                                diag.innovation = Some(i);
                                input.nu
                            }
                            UpdateOutcome::Clipped(i) => {
                                // Most often the model error of a manoeuvre,
                                // not a sensor fault: learned from with bounded
                                // influence, and it widens `C`. A run of them
                                // still reopens the gate (a real change).
                                self.rejections += 1;
                                self.updates = self.updates.saturating_add(1);
                                self.track_innovation(&i);
                                diag.update = UpdateStatus::Clipped;
                                diag.innovation = Some(i);
                                input.nu
                            }
                            UpdateOutcome::Gated(_)
                                if self.motion_confirms_jump(input, &prev.nu) =>
                            {
                                // The pose moved with the reading: a real
                                // change of the plant, learned from at once.
                                let _ = self.estimator.update_gated(&prev.x, &tau_prev, &y, None);
                                self.rejections = 0;
                                self.updates = self.updates.saturating_add(1);
                                self.open_for = self.safety.gate_reopen_after;
                                diag.update = UpdateStatus::GateReopened;
                                input.nu
                            }
                            UpdateOutcome::Gated(_) => {
                                self.rejections += 1;
                                self.pending = Some(Pending {
                                    x: prev.x,
                                    tau: tau_prev,
                                    y,
                                    nu: input.nu,
                                });
                                diag.update = UpdateStatus::SkippedGated;
                                diag.measurement_fault = true;
                                // Not learned from; kept for control unless
                                // grossly inconsistent (a false alarm must not
                                // blind the controller).
                                let gross = match (diag.nis, gate) {
                                    (Some(v), Some(g)) => v > GROSS_OUTLIER * g.threshold,
                                    _ => true,
                                };
                                if gross {
                                    fallback
                                } else {
                                    input.nu
                                }
                            }
                            UpdateOutcome::Refused => {
                                diag.update = UpdateStatus::SkippedNumerical;
                                input.nu
                            }
                        }
                    }
                    (Err(status), _) => {
                        self.estimator.predict_only();
                        diag.update = status;
                        if status == UpdateStatus::SkippedTiming {
                            input.nu
                        } else {
                            diag.measurement_fault = status != UpdateStatus::SkippedDropped;
                            fallback
                        }
                    }
                }
            }
        };
        let measured = all_finite(&nu) && nu == input.nu;
        let nu = if all_finite(&nu) { nu } else { Wheels::zeros() };
        diag.estimate_reset = self.reset_if_insane();
        diag.covariance_bounded = self
            .estimator
            .bound_covariance(self.safety.p_floor, self.safety.p_ceiling);
        let x = NetInput::new(nu[0], nu[1], 1.0);
        let mut moments = self.estimator.moments(&x, &self.law.q4());
        let (g_law, suspect) = self.safe_gain(&moments.g_hat);
        diag.gain_suspect = suspect;
        moments.g_hat = g_law;
        let y_d = input.nu_c_next - nu;
        let (h, _) = self.law.normal_equations(&moments, &y_d);
        diag.gain_condition = Some(condition2(&h));
        let tau = match self.law.torque(&moments, &y_d) {
            Some((tau, singular)) => {
                diag.law_singular = singular;
                tau
            }
            None => Wheels::new(f64::NAN, f64::NAN),
        };
        diag.trace_p = Some(self.estimator.covariance().trace());
        diag.p_min_pivot = self.estimator.min_pivot();
        diag.covariance_bounded |= self.estimator.covariance_repairs() > 0
            && self
                .previous
                .is_some_and(|p| p.repairs != self.estimator.covariance_repairs());
        self.previous = Some(Previous {
            x,
            nu,
            tau: if all_finite(&tau) {
                tau
            } else {
                Wheels::zeros()
            },
            f_hat: moments.f_hat,
            g_hat: moments.g_hat,
            repairs: self.estimator.covariance_repairs(),
            measured,
        });
        (tau, diag)
    }

    fn safety(&self) -> Option<&SafetyConfig> {
        Some(&self.safety)
    }

    fn reset(&mut self) {
        let (z, p) = self.initial;
        self.estimator.reset(&z, &p);
        self.previous = None;
        self.last_reading = None;
        self.freeze_anchor = None;
        self.repeats = 0;
        self.rejections = 0;
        self.updates = 0;
        self.innovation_cov = Mat2::zeros();
        self.pending = None;
        self.open_for = 0;
        self.change = ChangeDetector::new();
    }
}

/// A reading whose statistic exceeds this multiple of the gate is rejected
/// (not learned from) and replaced by the model's prediction for control;
/// below it, an exceedance is learned from with its innovation clipped to
/// the gate's boundary ([`Gate::clip`]).
const GROSS_OUTLIER: f64 = 100.0;

/// The 2-norm condition number of a symmetric 2 × 2 matrix (∞ if singular).
fn condition2(h: &Mat2) -> f64 {
    let (a, d) = (h[(0, 0)], h[(1, 1)]);
    let c = 0.5 * (h[(0, 1)] + h[(1, 0)]);
    let m = 0.5 * (a + d);
    let r = libm::hypot(0.5 * (a - d), c);
    let (l1, l2) = ((m + r).abs(), (m - r).abs());
    let (hi, lo) = (l1.max(l2), l1.min(l2));
    if lo > 0.0 {
        hi / lo
    } else {
        f64::INFINITY
    }
}

/// A complete adaptive tracking controller (kinematic law + estimator + law).
pub type AdaptiveController<E, const N: usize> = TrackingController<AdaptiveDynamics<E, N>>;
/// The EKF-based dual adaptive controller (EKF-HCE, EKF-CAU, EKF-DUA).
pub type EkfController<const L: usize, const N: usize> = AdaptiveController<EkfPredictor<L, N>, N>;
/// The UT-based dual adaptive controller (UT-HCE, UT-CAU, UT-DUA).
pub type UtController<const L: usize, const N: usize> = AdaptiveController<UkfPredictor<L, N>, N>;

impl<E: ParameterEstimator<N>, const N: usize> AdaptiveController<E, N> {
    /// Replaces the estimate mid-run; see [`AdaptiveDynamics::reset_estimate`].
    /// Counted in the fault counters.
    pub fn reset_estimate(&mut self, z: &ParamVec<N>, p: &ParamCov<N>) {
        self.dynamic.reset_estimate(z, p);
        self.count_reset();
    }
}

/// The measurement noise of a sample `dt = r·T` after the last
/// ([`SafetyConfig::timing_noise`](crate::SafetyConfig::timing_noise)):
/// the model's increment `Δν̂ = f̂ + Ĝτ` spans `T`, the reading `dt`, so
/// the reading is off by about `e = (r − 1) Δν̂`, taken as `R_t = e eᵀ`.
fn timing_noise(increment: &Wheels, r: f64) -> crate::math::Mat2 {
    let e = increment * (r - 1.0);
    e * e.transpose()
}
