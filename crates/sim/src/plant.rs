//! The continuous-time plant (1)+(5), integrated between control instants
//! with the torque held constant (zero-order hold, Assumption II.1).
//!
//! The state is `s = [x, y, φ, ν_r, ν_l]` with
//!
//! ```text
//! ẋ = (r/2)(ν_r + ν_l) cos φ,  ẏ = (r/2)(ν_r + ν_l) sin φ,  φ̇ = (r/2b)(ν_r − ν_l),
//! ν̇ = M̄⁻¹ (τ − V̄(ν) − F̄(ν)).
//! ```
//!
//! The integrator is the classical fourth-order Runge–Kutta method with a
//! fixed number of substeps per control period (default 10: 5 ms substeps at
//! `T = 50 ms`). Its local error is `O(h⁵)`; against the `O(T²)` error of the
//! Euler model (6) that the controllers assume, it is many orders of
//! magnitude smaller (see the tests).
//!
//! The number of substeps is raised automatically when the state is fast:
//! the Coriolis term makes the wheel-speed dynamics rotate at a rate
//! proportional to `|ν|`, and an HCE transient can briefly drive the wheels
//! to thousands of rad/s, where fixed 5 ms steps would be numerically
//! unstable. Each period uses `max(substeps, ⌈T λ / 0.2⌉)` steps (capped at
//! 10⁴), with `λ = (4 |m_c d r³/(4b²)| ‖ν‖∞ + max F_c)/λ_min(M̄) + r ‖ν‖∞ / b`
//! a bound on the Jacobian's spectral radius, so that `h λ ≤ 0.2`.

use dualctl_core::math::{wrap_angle, Pose, Wheels};
use dualctl_core::{Dynamics, Robot};

/// Wheel speed beyond which a run counts as diverged (rad/s).
pub const MAX_WHEEL_SPEED: f64 = 2000.0;

/// The plant state at a control instant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlantState {
    /// Pose `[x, y, φ]` (φ wrapped to (−π, π]).
    pub pose: Pose,
    /// Wheel speeds `ν` (rad/s).
    pub nu: Wheels,
}

impl PlantState {
    /// Whether the state is finite and physically plausible: `|ν| < 2000`
    /// rad/s (125 m/s at the rim of a 6.25 cm wheel, far beyond any drive
    /// train) and `|x|, |y| < 10 km`. A run whose state leaves this set has
    /// diverged; it is stopped and marked.
    #[must_use]
    pub fn is_sane(&self) -> bool {
        self.is_sane_below(MAX_WHEEL_SPEED)
    }

    /// [`is_sane`](Self::is_sane) with the wheel-speed threshold
    /// `max_wheel_speed` (rad/s) in place of [`MAX_WHEEL_SPEED`].
    #[must_use]
    pub fn is_sane_below(&self, max_wheel_speed: f64) -> bool {
        self.pose
            .iter()
            .chain(self.nu.iter())
            .all(|v| v.is_finite())
            && self.nu.amax() < max_wheel_speed
            && self.pose[0].abs() < 1e4
            && self.pose[1].abs() < 1e4
    }
}

/// Fixed-step RK4 over one control period.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Integrator {
    /// RK4 substeps per period (≥ 1).
    pub substeps: usize,
}

impl Default for Integrator {
    fn default() -> Self {
        Self { substeps: 10 }
    }
}

type State5 = nalgebra::Vector5<f64>;

/// `(x, y, φ, ν_R, ν_L)` of `state`: the vector RK4 integrates.
fn to_state5(state: &PlantState) -> State5 {
    State5::new(
        state.pose[0],
        state.pose[1],
        state.pose[2],
        state.nu[0],
        state.nu[1],
    )
}

/// The plant state of an integrated vector, the heading wrapped
/// ([`wrap_angle`]).
fn from_state5(s: &State5) -> PlantState {
    PlantState {
        pose: Pose::new(s[0], s[1], wrap_angle(s[2])),
        nu: Wheels::new(s[3], s[4]),
    }
}

/// The right-hand side of (1)+(5) at `s`: bit-identical to
/// [`RobotParams::pose_rate`](dualctl_core::RobotParams::pose_rate) and
/// [`Robot::wheel_acceleration`] (see [`Dynamics`]), with the robot's
/// coefficients computed once per period instead of once per evaluation.
#[inline]
fn rate(dynamics: &Dynamics, s: &State5, tau: &Wheels) -> State5 {
    let nu = Wheels::new(s[3], s[4]);
    let pr = dynamics.pose_rate(s[2], &nu);
    let acc = dynamics.wheel_acceleration(&nu, tau);
    State5::new(pr[0], pr[1], pr[2], acc[0], acc[1])
}

impl Integrator {
    /// The number of RK4 steps needed over `dt` to keep `h λ ≤ 0.2` (see
    /// the module docs).
    #[must_use]
    pub fn stiffness_steps(robot: &Robot, state: &PlantState, dt: f64) -> usize {
        let p = &robot.params;
        let nu_max = state.nu.amax();
        if !nu_max.is_finite() {
            return 1;
        }
        let kv = p.coriolis_coefficient().abs();
        let m = p.mass_matrix();
        let lambda_min = m[(0, 0)] - m[(0, 1)].abs();
        let f_max = robot.friction.right.max(robot.friction.left);
        let rate = (4.0 * kv * nu_max + f_max) / lambda_min + p.r * nu_max / p.b;
        ((dt * rate / 0.2).ceil() as usize).clamp(1, 10_000)
    }

    /// Advances the plant by `dt` seconds with the torque `tau` held.
    #[must_use]
    pub fn advance(&self, robot: &Robot, state: &PlantState, tau: &Wheels, dt: f64) -> PlantState {
        let n = self
            .substeps
            .max(1)
            .max(Self::stiffness_steps(robot, state, dt));
        let h = dt / n as f64;
        let (half_h, sixth_h) = (0.5 * h, h / 6.0);
        let dynamics = robot.dynamics();
        let mut s = to_state5(state);
        for _ in 0..n {
            let k1 = rate(&dynamics, &s, tau);
            let k2 = rate(&dynamics, &(s + k1 * half_h), tau);
            let k3 = rate(&dynamics, &(s + k2 * half_h), tau);
            let k4 = rate(&dynamics, &(s + k3 * h), tau);
            s += (k1 + (k2 + k3) * 2.0 + k4) * sixth_h;
        }
        from_state5(&s)
    }

    /// [`advance`](Self::advance) of `M` plants over the same `dt`, in one
    /// loop: each plant's operations are the ones `advance` performs, in
    /// its order, so each result is bit-identical to its own `advance`
    /// (tested). The RK4 stages of one plant are a chain (each stage's
    /// `sin` and `cos` wait for the last stage), so one plant runs at the
    /// latency of that chain; `M` chains side by side fill the time each
    /// waits. When the plants need different numbers of steps (see
    /// [`stiffness_steps`](Self::stiffness_steps)) they are advanced one
    /// after the other.
    #[must_use]
    pub fn advance_lanes<const M: usize>(
        &self,
        lanes: [(&Robot, &PlantState, &Wheels); M],
        dt: f64,
    ) -> [PlantState; M] {
        let steps = |robot: &Robot, state: &PlantState| {
            self.substeps
                .max(1)
                .max(Self::stiffness_steps(robot, state, dt))
        };
        let n = match lanes.first() {
            Some((robot, state, _)) => steps(robot, state),
            None => return lanes.map(|(_, state, _)| *state),
        };
        if lanes
            .iter()
            .any(|(robot, state, _)| steps(robot, state) != n)
        {
            return lanes.map(|(robot, state, tau)| self.advance(robot, state, tau, dt));
        }
        let h = dt / n as f64;
        let (half_h, sixth_h) = (0.5 * h, h / 6.0);
        let dynamics = lanes.map(|(robot, _, _)| robot.dynamics());
        let tau = lanes.map(|(_, _, tau)| tau);
        let mut s = lanes.map(|(_, state, _)| to_state5(state));
        for _ in 0..n {
            // Stage by stage, every plant's stage before the next stage.
            let k1: [State5; M] = core::array::from_fn(|l| rate(&dynamics[l], &s[l], tau[l]));
            let k2: [State5; M] =
                core::array::from_fn(|l| rate(&dynamics[l], &(s[l] + k1[l] * half_h), tau[l]));
            let k3: [State5; M] =
                core::array::from_fn(|l| rate(&dynamics[l], &(s[l] + k2[l] * half_h), tau[l]));
            let k4: [State5; M] =
                core::array::from_fn(|l| rate(&dynamics[l], &(s[l] + k3[l] * h), tau[l]));
            for l in 0..M {
                s[l] += (k1[l] + (k2[l] + k3[l]) * 2.0 + k4[l]) * sixth_h;
            }
        }
        s.map(|s| from_state5(&s))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use dualctl_core::{Friction, RobotParams};

    fn loaded_robot(friction: f64) -> Robot {
        Robot {
            params: RobotParams::neurobot().with_point_load(8.0, 0.4).unwrap(),
            friction: Friction::new(friction, friction * 0.5).unwrap(),
        }
    }

    /// With τ = 0 and F̄ = 0 the kinetic energy ½νᵀM̄ν is conserved
    /// (νᵀV̄(ν) = 0), to relative 1e-9 over 10 s.
    #[test]
    fn energy_is_conserved_without_torque_and_friction() {
        let robot = loaded_robot(0.0);
        let integ = Integrator { substeps: 10 };
        let mut s = PlantState {
            pose: Pose::zeros(),
            nu: Wheels::new(12.0, -4.0),
        };
        let e0 = robot.kinetic_energy(&s.nu);
        let mut worst = 0.0f64;
        for _ in 0..200 {
            s = integ.advance(&robot, &s, &Wheels::zeros(), 0.05);
            worst = worst.max(((robot.kinetic_energy(&s.nu) - e0) / e0).abs());
        }
        assert!(worst < 1e-9, "relative energy drift {worst}");
        // The Coriolis term is active: the wheel speeds did change.
        assert!((s.nu - Wheels::new(12.0, -4.0)).norm() > 1e-3);
    }

    /// The integrator's error over one period is far below the error of the
    /// Euler model (6) that the controllers assume.
    #[test]
    fn integration_error_far_below_euler_error() {
        let robot = loaded_robot(0.4);
        let s0 = PlantState {
            pose: Pose::new(0.0, 0.0, 0.3),
            nu: Wheels::new(15.0, 5.0),
        };
        let tau = Wheels::new(2.0, -1.5);
        let t = 0.05;
        let reference = Integrator { substeps: 2000 }.advance(&robot, &s0, &tau, t);
        let rk4 = Integrator::default().advance(&robot, &s0, &tau, t);
        let euler = robot.discrete_step(&s0.nu, &tau, t);
        let err_rk4 = (rk4.nu - reference.nu).norm();
        let err_euler = (euler - reference.nu).norm();
        assert!(err_euler > 1e-3, "Euler error {err_euler}");
        assert!(
            err_rk4 < 1e-6 * err_euler,
            "RK4 {err_rk4} vs Euler {err_euler}"
        );
    }

    /// The period as integrated before [`Dynamics`]: each evaluation of
    /// the right-hand side through `RobotParams::pose_rate` and
    /// `Robot::wheel_acceleration`, every step size recomputed in place.
    fn advance_direct(robot: &Robot, state: &PlantState, tau: &Wheels, dt: f64) -> PlantState {
        let rate = |s: &State5| {
            let nu = Wheels::new(s[3], s[4]);
            let pr = robot.params.pose_rate(&Pose::new(s[0], s[1], s[2]), &nu);
            let acc = robot.wheel_acceleration(&nu, tau);
            State5::new(pr[0], pr[1], pr[2], acc[0], acc[1])
        };
        let n = 10usize.max(Integrator::stiffness_steps(robot, state, dt));
        let h = dt / n as f64;
        let mut s = to_state5(state);
        for _ in 0..n {
            let k1 = rate(&s);
            let k2 = rate(&(s + k1 * (0.5 * h)));
            let k3 = rate(&(s + k2 * (0.5 * h)));
            let k4 = rate(&(s + k3 * h));
            s += (k1 + (k2 + k3) * 2.0 + k4) * (h / 6.0);
        }
        from_state5(&s)
    }

    proptest::proptest! {
        /// `advance` gives the bits of the direct integration, from rest to
        /// the stiff states where the step count is raised (|ν| up to the
        /// divergence threshold).
        #[test]
        fn advance_is_bitwise_the_direct_integration(
            mass in 0.0f64..10.0, off in -0.5f64..0.5, fr in 0.001f64..0.5, fl in 0.001f64..0.5,
            x in -50.0f64..50.0, y in -50.0f64..50.0, phi in -3.2f64..3.2,
            nr in -2000.0f64..2000.0, nl in -2000.0f64..2000.0, scale in 0u32..4,
            tr in -20.0f64..20.0, tl in -20.0f64..20.0, dt in 0.001f64..0.1,
        ) {
            let robot = Robot {
                params: RobotParams::neurobot().with_point_load(mass, off).unwrap(),
                friction: Friction::new(fr, fl).unwrap(),
            };
            // Wheel speeds spread over decades: ≤ 2, 20, 200 and 2000 rad/s.
            let f = 10f64.powi(scale as i32 - 3);
            let state = PlantState { pose: Pose::new(x, y, phi), nu: Wheels::new(nr * f, nl * f) };
            let tau = Wheels::new(tr, tl);
            let got = Integrator::default().advance(&robot, &state, &tau, dt);
            let want = advance_direct(&robot, &state, &tau, dt);
            let bits = |s: &PlantState| {
                [s.pose[0], s.pose[1], s.pose[2], s.nu[0], s.nu[1]].map(f64::to_bits)
            };
            proptest::prop_assert_eq!(bits(&got), bits(&want), "{:?} vs {:?}", got, want);
        }

        /// `advance_lanes` is each plant's own `advance`, bit for bit, for
        /// one to four plants: robots, states and torques drawn apart, with
        /// wheel speeds whose decades differ in most cases, so that both the
        /// loop over the lanes (the same number of steps) and the fallback
        /// (different numbers) run.
        #[test]
        fn advance_lanes_is_bitwise_each_advance(
            mass in proptest::collection::vec(0.0f64..10.0, 4),
            phi in proptest::collection::vec(-3.2f64..3.2, 4),
            nu in proptest::collection::vec(-2000.0f64..2000.0, 4),
            scale in proptest::collection::vec(0u32..4, 4),
            off in -0.5f64..0.5, fr in 0.001f64..0.5,
            tr in -20.0f64..20.0, tl in -20.0f64..20.0, dt in 0.001f64..0.1, substeps in 1usize..12,
        ) {
            let robot = |l: usize| Robot {
                params: RobotParams::neurobot().with_point_load(mass[l], off).unwrap(),
                friction: Friction::new(fr, 0.5 * fr).unwrap(),
            };
            let robots: [Robot; 4] = core::array::from_fn(robot);
            let states: [PlantState; 4] = core::array::from_fn(|l| {
                let f = 10f64.powi(scale[l] as i32 - 3);
                PlantState {
                    pose: Pose::new(1.0, -2.0, phi[l]),
                    nu: Wheels::new(nu[l] * f, -0.7 * nu[l] * f),
                }
            });
            let taus: [Wheels; 4] = core::array::from_fn(|l| Wheels::new(tr - l as f64, tl * 0.5 * l as f64));
            let integ = Integrator { substeps };
            let bits = |s: &PlantState| {
                [s.pose[0], s.pose[1], s.pose[2], s.nu[0], s.nu[1]].map(f64::to_bits)
            };
            let alone: [PlantState; 4] =
                core::array::from_fn(|l| integ.advance(&robots[l], &states[l], &taus[l], dt));
            let lane = |l: usize| (&robots[l], &states[l], &taus[l]);
            let four = integ.advance_lanes(core::array::from_fn::<_, 4, _>(lane), dt);
            let three = integ.advance_lanes(core::array::from_fn::<_, 3, _>(lane), dt);
            let two = integ.advance_lanes(core::array::from_fn::<_, 2, _>(lane), dt);
            let one = integ.advance_lanes([lane(0)], dt);
            for (l, want) in alone.iter().enumerate() {
                proptest::prop_assert_eq!(bits(&four[l]), bits(want));
                if l < 3 {
                    proptest::prop_assert_eq!(bits(&three[l]), bits(want));
                }
                if l < 2 {
                    proptest::prop_assert_eq!(bits(&two[l]), bits(want));
                }
            }
            proptest::prop_assert_eq!(bits(&one[0]), bits(&alone[0]));
        }
    }

    #[test]
    fn sanity_check_flags_divergence() {
        let s = PlantState {
            pose: Pose::new(f64::NAN, 0.0, 0.0),
            nu: Wheels::zeros(),
        };
        assert!(!s.is_sane());
        let s = PlantState {
            pose: Pose::zeros(),
            nu: Wheels::new(2500.0, 0.0),
        };
        assert!(!s.is_sane());
    }
}
