//! The computed-torque law (10) of Section III-B (NTNA and PTNA).

use crate::controller::{DynamicController, DynamicInput, StepDiagnostics};
use crate::error::{check, RangeError};
use crate::math::{all_finite, Wheels};
use crate::robot::Robot;
use crate::safety::check_max_wheel_speed;

/// Computed torque (10) on a model robot:
///
/// ```text
/// τ_k = G_k⁻¹ ( ν_{c,k+1} − ν_k − f_k + k_d (ν_{c,k} − ν_k) ),   −1 < k_d < 1,
/// ```
///
/// which, on the discrete model (6) of the same robot, gives
/// `ν_{k+1} = ν_{c,k+1} + k_d (ν_{c,k} − ν_k)` (deadbeat for `k_d = 0`).
/// With the nominal robot ([`Robot::nominal`]) this is the paper's NTNA
/// controller; with the simulated robot's exact parameters, PTNA.
///
/// A non-finite or out-of-bound wheel-speed measurement is replaced by the
/// model's own one-step prediction `ν_{k−1} + f_{k−1} + G τ_{k−1}`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ComputedTorque {
    /// The model the law cancels. Range: [`Robot::validate`].
    pub model: Robot,
    /// Control period `T` (s). Range: `period > 0`, finite.
    pub period: f64,
    /// The design parameter `k_d`. Range: `-1 < k_d < 1`.
    pub k_d: f64,
    /// Measurements with `|ν| >` this bound (rad/s) are rejected as absurd
    /// (default: no bound; only non-finite values are rejected). Range:
    /// `max_wheel_speed > 0`, `+∞` allowed (no bound).
    pub max_wheel_speed: f64,
    previous: Option<(Wheels, Wheels)>,
}

impl ComputedTorque {
    /// Validated constructor: `T > 0`, `−1 < k_d < 1`, and a valid model
    /// (see [`validate`](Self::validate)); no wheel-speed bound.
    pub fn new(model: Robot, period: f64, k_d: f64) -> Result<Self, RangeError> {
        let ct = Self {
            model,
            period,
            k_d,
            max_wheel_speed: f64::INFINITY,
            previous: None,
        };
        ct.validate()?;
        Ok(ct)
    }

    /// Checks `period > 0` (key `period`), `-1 < k_d < 1` ([`validate_k_d`](Self::validate_k_d)),
    /// the model ([`Robot::validate`]) and `max_wheel_speed > 0` (`+∞`
    /// allowed), in this order.
    pub fn validate(&self) -> Result<(), RangeError> {
        crate::error::check_period(self.period)?;
        Self::validate_k_d(self.k_d)?;
        self.model.validate()?;
        check_max_wheel_speed(self.max_wheel_speed)?;
        Ok(())
    }

    /// The range of the design parameter alone, for front-ends that hold
    /// `k_d` apart from a model: `-1 < k_d < 1` (key `k_d`).
    pub fn validate_k_d(k_d: f64) -> Result<(), RangeError> {
        check(k_d > -1.0 && k_d < 1.0, "k_d", "k_d", k_d, "in (-1, 1)").map(|_| ())
    }
}

/// Whether a wheel-speed measurement is usable.
pub(crate) fn measurement_ok(nu: &Wheels, bound: f64) -> bool {
    all_finite(nu) && nu.amax() <= bound
}

impl DynamicController for ComputedTorque {
    fn torque(&mut self, input: &DynamicInput) -> (Wheels, StepDiagnostics) {
        let mut diag = StepDiagnostics::not_adaptive();
        let nu = if measurement_ok(&input.nu, self.max_wheel_speed) {
            input.nu
        } else {
            diag.measurement_fault = true;
            match self.previous {
                Some((nu_p, tau_p)) => {
                    let tau_p = input.applied_torque.unwrap_or(tau_p);
                    self.model.discrete_step(&nu_p, &tau_p, self.period)
                }
                None => Wheels::zeros(),
            }
        };
        let t = self.period;
        let rhs =
            input.nu_c_next - nu - self.model.discrete_f(&nu, t) + (input.nu_c_now - nu) * self.k_d;
        // G⁻¹ = M̄ / T.
        let tau = self.model.params.mass_matrix() * rhs / t;
        self.previous = Some((nu, tau));
        (tau, diag)
    }

    fn reset(&mut self) {
        self.previous = None;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::robot::{Friction, RobotParams};

    #[test]
    fn closed_loop_identity_on_discrete_model() {
        let robot = Robot {
            params: RobotParams::neurobot().with_point_load(6.0, 0.2).unwrap(),
            friction: Friction::new(0.3, 0.05).unwrap(),
        };
        for &kd in &[0.0, 0.5, -0.7] {
            let mut ct = ComputedTorque::new(robot, 0.05, kd).unwrap();
            let nu = Wheels::new(5.0, 7.0);
            let input = DynamicInput {
                nu,
                y: None,
                nu_c_now: Wheels::new(6.0, 6.5),
                nu_c_next: Wheels::new(8.0, 4.0),
                applied_torque: None,
                timing_ok: true,
                dt_ratio: None,
                pose_nu: None,
            };
            let (tau, _) = ct.torque(&input);
            let next = robot.discrete_step(&nu, &tau, 0.05);
            let expect = input.nu_c_next + (input.nu_c_now - nu) * kd;
            assert!((next - expect).norm() < 1e-12, "kd={kd}");
        }
        assert!(ComputedTorque::new(robot, 0.05, 1.0).is_err());
        assert!(ComputedTorque::new(robot, 0.0, 0.0).is_err());
    }
}
