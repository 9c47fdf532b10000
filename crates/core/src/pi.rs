//! A wheel-speed PI loop with viscous feed-forward: the dynamic stage of the
//! `pi` baseline (issue 29), what a ros2 `diff_drive_controller` feeding a
//! motor driver's velocity PID does. It is not in the paper: it is the
//! controller a user would pick instead of an adaptive one.
//!
//! The kinematic stage is the paper's Kanayama law (9), as for the eight
//! controllers of Section IV; its command `ν_{c,k+1}` is the set point of
//! two independent PI loops, one per wheel, with the same gains:
//!
//! ```text
//! e_k = ν_{c,k+1} − ν_k,
//! x_k = x_{k−1} + T e_k                      (integrator, frozen by the anti-windup),
//! τ_k = F̄ ν_{c,k+1} + K_p e_k + K_i x_k      (viscous feed-forward + PI).
//! ```
//!
//! # The gain rule: pole placement on the nominal wheel
//! The design model is one wheel of the nominal robot ([`Robot::nominal`],
//! NTNA's model: Table I with `m̄_c = 26 kg`, `Ī_c = 0.87 kg m²`,
//! `F̄ = 0.25 N m s/rad`) with the other wheel's coupling treated as a
//! disturbance, `J ν̇ = τ − F̄ ν`, `J = M̄₁₁` (the diagonal of (5)),
//! discretised as the paper's Euler model (6) at the control period `T`:
//! `ν_{k+1} = ν_k + (T/J)(τ_k − F̄ ν_k)`. With a constant set point the
//! error `e` and the integrator `x` then obey
//!
//! ```text
//! [e_{k+1}]   [1 − a − b   −(T/J) K_i] [e_k    ]      a = T (F̄ + K_p) / J,
//! [x_k    ] = [T            1        ] [x_{k−1}],     b = T² K_i / J,
//! ```
//!
//! whose characteristic polynomial is `z² − (2 − a − b) z + (1 − a)`. Poles
//! at `z₁, z₂` therefore need
//!
//! ```text
//! K_p = J (1 − z₁ z₂) / T − F̄,      K_i = J (1 − z₁)(1 − z₂) / T².
//! ```
//!
//! The rule puts a double real pole at `z₁ = z₂ = e^{−ω_c T}` with the
//! closed-loop bandwidth `ω_c = 2π / (10 T)`, a tenth of the sampling
//! frequency (the usual rule of thumb for a digital speed loop: ten samples
//! per closed-loop period; [`BANDWIDTH_SAMPLES`]). The pole is thus
//! `z = e^{−π/5} ≈ 0.533` at any `T`; at `T = 50 ms` the nominal wheel
//! (`J ≈ 0.0484 kg m²`) gets `K_p ≈ 0.442 N m s/rad`,
//! `K_i ≈ 4.21 N m/rad`. Nothing is tuned on the Monte Carlo trials.
//! On the coupled robot the common and differential modes see the
//! inertias `J ± M̄₁₂` instead of `J`, so their poles move off the design
//! point (both stay inside the unit circle for the robots of Section IV;
//! tested on the nominal and the heaviest Monte Carlo robot).
//!
//! # Anti-windup
//! The integrator of a wheel is frozen (conditional integration) when its
//! unsaturated torque exceeds [`torque_limit`](WheelPi::torque_limit) and
//! the error pushes it further, or when the torque actually applied over
//! the last period ([`DynamicInput::applied_torque`], after the loop's
//! saturation) differed from the command in the direction the error
//! pushes. The integral term `K_i x` is also clamped to
//! `±`[`integral_limit`](WheelPi::integral_limit) (default: the torque
//! limit, or none) and reset to zero if it is ever non-finite.
//!
//! # Bad measurements
//! As [`ComputedTorque`](crate::ComputedTorque): a non-finite or
//! out-of-bound `ν_k` is replaced by the design model's one-step
//! prediction `ν_{k−1} + f(ν_{k−1}) + G τ_{k−1}` (nominal robot, (6)),
//! flagged `measurement_fault`, and the integrator does not move on it.
//! The integrator does not move on a sample that came off the period
//! either (`timing_ok` false), unless its `dt/T` is known (then `T dt/T`).

use crate::computed_torque::measurement_ok;
use crate::controller::{DynamicController, DynamicInput, StepDiagnostics};
use crate::error::{check, check_bound, RangeError};
use crate::math::{all_finite, Wheels};
use crate::robot::Robot;
use crate::safety::check_max_wheel_speed;

/// Samples per closed-loop period of the PI rule: `ω_c = 2π / (BANDWIDTH_SAMPLES · T)`.
pub const BANDWIDTH_SAMPLES: f64 = 10.0;

/// The PI gains of one wheel and the design they come from.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PiGains {
    /// Proportional gain `K_p` (N m s/rad).
    pub k_p: f64,
    /// Integral gain `K_i` (N m/rad).
    pub k_i: f64,
    /// The design inertia `J = M̄₁₁` of the model (kg m²).
    pub inertia: f64,
    /// The design (and feed-forward) viscous friction `F̄` (N m s/rad),
    /// per wheel `[F̄_r, F̄_l]`; the gains use their mean.
    pub friction: Wheels,
    /// The closed-loop poles `z₁, z₂` the gains place on the design model.
    pub poles: [f64; 2],
}

impl PiGains {
    /// Gains that place the single-wheel Euler model's closed-loop poles at
    /// `z₁, z₂` (real, in `[0, 1)`): `K_p = J(1 − z₁z₂)/T − F̄`,
    /// `K_i = J(1 − z₁)(1 − z₂)/T²` (see the [module](self) text).
    pub fn place(model: &Robot, period: f64, poles: [f64; 2]) -> Result<Self, RangeError> {
        crate::error::check_period(period)?;
        model.validate()?;
        for z in poles {
            check(
                (0.0..1.0).contains(&z),
                "pi_pole",
                "z",
                z,
                "in [0, 1) (a stable real pole)",
            )?;
        }
        let j = model.params.mass_matrix()[(0, 0)];
        let friction = Wheels::new(model.friction.right, model.friction.left);
        let f = 0.5 * (friction[0] + friction[1]);
        let [z1, z2] = poles;
        Ok(Self {
            k_p: j * (1.0 - z1 * z2) / period - f,
            k_i: j * (1.0 - z1) * (1.0 - z2) / (period * period),
            inertia: j,
            friction,
            poles,
        })
    }

    /// The rule: a double pole at `e^{−ω_c T}`, `ω_c = 2π / (10 T)`, on the
    /// nominal wheel `model` at period `T`.
    pub fn bandwidth_rule(model: &Robot, period: f64) -> Result<Self, RangeError> {
        let z = libm::exp(-2.0 * core::f64::consts::PI / BANDWIDTH_SAMPLES);
        Self::place(model, period, [z, z])
    }
}

/// The wheel-speed PI stage (see the [module](self) text for the law, the
/// gain rule and the anti-windup).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WheelPi {
    /// The gains (from [`PiGains::bandwidth_rule`] by default).
    pub gains: PiGains,
    /// The design model (its friction is the feed-forward; its Euler step
    /// replaces a bad measurement).
    pub model: Robot,
    /// Control period `T` (s). Range: `> 0`, finite.
    pub period: f64,
    /// The torque limit the anti-windup works against (N m; `None`: only
    /// what the applied torque reports). Range: `> 0`.
    pub torque_limit: Option<f64>,
    /// Bound on the integral term `|K_i x|` per wheel (N m; default the
    /// torque limit, `+∞` for none). Range: `> 0`, `+∞` allowed.
    pub integral_limit: f64,
    /// Measurements with `|ν| >` this bound (rad/s) are rejected (default:
    /// no bound). Range: `> 0`, `+∞` allowed.
    pub max_wheel_speed: f64,
    integral: Wheels,
    /// `(ν_{k−1}, unsaturated τ_{k−1})`.
    previous: Option<(Wheels, Wheels)>,
}

impl WheelPi {
    /// The PI stage with the gain rule on `model` (the nominal robot) at
    /// period `T`, anti-windup against `torque_limit`.
    pub fn new(model: Robot, period: f64, torque_limit: Option<f64>) -> Result<Self, RangeError> {
        let pi = Self {
            gains: PiGains::bandwidth_rule(&model, period)?,
            model,
            period,
            torque_limit,
            integral_limit: torque_limit.unwrap_or(f64::INFINITY),
            max_wheel_speed: f64::INFINITY,
            integral: Wheels::zeros(),
            previous: None,
        };
        pi.validate()?;
        Ok(pi)
    }

    /// Checks the period, the model, the limits and that the gains are
    /// finite with `K_p > −F̄`, `K_i ≥ 0`.
    pub fn validate(&self) -> Result<(), RangeError> {
        crate::error::check_period(self.period)?;
        self.model.validate()?;
        if let Some(l) = self.torque_limit {
            check_bound(l > 0.0, "torque_limit", l, "> 0 N m (or none)")?;
        }
        check_bound(
            self.integral_limit > 0.0,
            "integral_limit",
            self.integral_limit,
            "> 0 N m",
        )?;
        check_max_wheel_speed(self.max_wheel_speed)?;
        check(self.gains.k_i >= 0.0, "k_i", "K_i", self.gains.k_i, ">= 0")?;
        let f = 0.5 * (self.gains.friction[0] + self.gains.friction[1]);
        check(
            self.gains.k_p > -f,
            "k_p",
            "K_p",
            self.gains.k_p,
            "> -F (a damped wheel)",
        )?;
        Ok(())
    }

    /// The integrator state `x` (rad) of each wheel.
    #[must_use]
    pub fn integral(&self) -> Wheels {
        self.integral
    }
}

impl DynamicController for WheelPi {
    fn torque(&mut self, input: &DynamicInput) -> (Wheels, StepDiagnostics) {
        let mut diag = StepDiagnostics::not_adaptive();
        let good = measurement_ok(&input.nu, self.max_wheel_speed);
        let nu = if good {
            input.nu
        } else {
            diag.measurement_fault = true;
            match self.previous {
                Some((nu_p, tau_p)) => {
                    let tau_p = input.applied_torque.filter(all_finite).unwrap_or(tau_p);
                    let p = self.model.discrete_step(&nu_p, &tau_p, self.period);
                    if all_finite(&p) {
                        p
                    } else {
                        nu_p
                    }
                }
                None => Wheels::zeros(),
            }
        };
        let g = self.gains;
        let set = input.nu_c_next;
        let e = set - nu;
        // The integration step: T on time, T dt/T when known (at most two
        // periods), nothing on a replaced reading or an unknown dt.
        let dt = if !good {
            0.0
        } else if input.timing_ok {
            self.period
        } else {
            input
                .dt_ratio
                .filter(|r| r.is_finite() && *r > 0.0)
                .map_or(0.0, |r| self.period * r.min(2.0))
        };
        let limit = self.torque_limit.filter(|l| *l > 0.0);
        let mut tau = Wheels::zeros();
        for w in 0..2 {
            let ff = g.friction[w] * set[w];
            let trial = self.integral[w] + dt * e[w];
            let unsat = ff + g.k_p * e[w] + g.k_i * trial;
            let pushes_limit = limit.is_some_and(|l| unsat.abs() > l && e[w] * unsat > 0.0);
            let pushed_applied = match (self.previous, input.applied_torque) {
                (Some((_, cmd)), Some(applied)) if applied[w].is_finite() => {
                    let cut = cmd[w] - applied[w];
                    cut.abs() > 1e-12 * (1.0 + cmd[w].abs()) && e[w] * cut > 0.0
                }
                _ => false,
            };
            if !pushes_limit && !pushed_applied && trial.is_finite() {
                self.integral[w] = trial;
            }
            // |K_i x| ≤ integral_limit (NaN-safe: a bad bound is no bound).
            if g.k_i > 0.0 && self.integral_limit > 0.0 && self.integral_limit.is_finite() {
                let x_max = self.integral_limit / g.k_i;
                if self.integral[w].abs() > x_max {
                    self.integral[w] = x_max.copysign(self.integral[w]);
                }
            }
            if !self.integral[w].is_finite() {
                self.integral[w] = 0.0;
            }
            tau[w] = ff + g.k_p * e[w] + g.k_i * self.integral[w];
        }
        self.previous = Some((nu, tau));
        (tau, diag)
    }

    fn reset(&mut self) {
        self.integral = Wheels::zeros();
        self.previous = None;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_rule_gives_the_documented_numbers() {
        let g = PiGains::bandwidth_rule(&Robot::nominal(), 0.05).unwrap();
        assert!((g.inertia - 0.0484).abs() < 1e-4, "{g:?}");
        assert!((g.k_p - 0.442).abs() < 1e-3, "{g:?}");
        assert!((g.k_i - 4.21).abs() < 1e-2, "{g:?}");
        assert!((g.poles[0] - 0.533).abs() < 1e-3);
    }
}
