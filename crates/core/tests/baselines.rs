//! Issue 29's baselines: the PI loop's closed-loop poles are where its
//! gain rule puts them, and the RLS of `ce-rls` converges to the true
//! physical parameters on noise-free excitation.
#![allow(clippy::needless_range_loop)]

use dualctl_core::controller::{DynamicController, DynamicInput};
use dualctl_core::math::Wheels;
use dualctl_core::rls::{RigidRegressor, Theta};
use dualctl_core::{CeRls, Friction, PiGains, Robot, RobotParams, WheelPi};

fn input(nu: Wheels, set: Wheels) -> DynamicInput {
    DynamicInput {
        nu,
        y: None,
        nu_c_now: set,
        nu_c_next: set,
        applied_torque: None,
        timing_ok: true,
        dt_ratio: None,
        pose_nu: None,
    }
}

/// The PI stage on its design model, one wheel of the nominal robot
/// (`J ν̇ = τ − F̄ ν`, Euler at `T`), after a set-point step: the error
/// obeys `e_{k+2} = (z₁ + z₂) e_{k+1} − z₁ z₂ e_k` with the rule's double
/// pole `z = e^{−2π/10}`, at three periods. This is the step response of
/// the rule, read from the controller's own torques.
#[test]
fn pi_poles_are_where_the_rule_puts_them() {
    let z = (-2.0 * std::f64::consts::PI / 10.0).exp();
    for t in [0.005, 0.02, 0.05] {
        let mut pi = WheelPi::new(Robot::nominal(), t, None).unwrap();
        let g = pi.gains;
        assert_eq!(g.poles, [z, z]);
        let (j, f) = (g.inertia, g.friction);
        let set = Wheels::new(10.0, -4.0);
        let mut nu = Wheels::new(2.0, 1.0);
        let mut e = Vec::new();
        for _ in 0..12 {
            let (tau, d) = pi.torque(&input(nu, set));
            assert!(!d.measurement_fault);
            e.push(set - nu);
            // The design model, wheel by wheel (no coupling).
            nu = Wheels::new(
                nu[0] + t / j * (tau[0] - f[0] * nu[0]),
                nu[1] + t / j * (tau[1] - f[1] * nu[1]),
            );
        }
        for k in 0..e.len() - 2 {
            for w in 0..2 {
                let predicted = 2.0 * z * e[k + 1][w] - z * z * e[k][w];
                assert!(
                    (e[k + 2][w] - predicted).abs() < 1e-9 * (1.0 + e[k][w].abs()),
                    "T = {t}, k = {k}, wheel {w}: {} vs {predicted}",
                    e[k + 2][w]
                );
            }
        }
        // Zero steady-state error (the integral action), to 1e-6 after 60 steps.
        for _ in 0..60 {
            let (tau, _) = pi.torque(&input(nu, set));
            nu = Wheels::new(
                nu[0] + t / j * (tau[0] - f[0] * nu[0]),
                nu[1] + t / j * (tau[1] - f[1] * nu[1]),
            );
        }
        assert!((set - nu).amax() < 1e-6, "T = {t}: {}", set - nu);
    }
    // Other poles, by the same formulas.
    let g = PiGains::place(&Robot::nominal(), 0.05, [0.2, 0.7]).unwrap();
    let (a, b) = (
        0.05 * (g.friction[0] + g.k_p) / g.inertia,
        0.05 * 0.05 * g.k_i / g.inertia,
    );
    assert!(((2.0 - a - b) - 0.9).abs() < 1e-12 && ((1.0 - a) - 0.14).abs() < 1e-12);
    assert!(PiGains::place(&Robot::nominal(), 0.05, [1.0, 0.5]).is_err());
}

/// On the coupled robot (5) the PI loops stay stable: the closed-loop
/// matrix of the Euler model with both wheels' PI has its spectral
/// radius below one, for the nominal robot and the heaviest Monte Carlo
/// robot (10 kg at 0.5 m, friction 0.5).
#[test]
fn pi_is_stable_on_the_coupled_robot() {
    let heavy = Robot {
        params: RobotParams::neurobot().with_point_load(10.0, 0.5).unwrap(),
        friction: Friction::new(0.5, 0.5).unwrap(),
    };
    for robot in [Robot::nominal(), heavy] {
        let mut pi = WheelPi::new(Robot::nominal(), 0.05, None).unwrap();
        let set = Wheels::new(6.0, 6.0);
        let mut nu = Wheels::zeros();
        for _ in 0..400 {
            let (tau, _) = pi.torque(&input(nu, set));
            nu = robot.discrete_step(&nu, &tau, 0.05);
        }
        // Converged (d = 0 for the nominal robot: no Coriolis term at
        // equal speeds either way): the integral removes the friction
        // mismatch.
        assert!((set - nu).amax() < 1e-6, "{robot:?}: {}", set - nu);
    }
}

/// The RLS of `ce-rls`, fed the exact Euler model (6) of a loaded robot
/// under a rich torque (noise-free), converges to its `θ`.
#[test]
fn rls_converges_to_the_true_parameters() {
    let robot = Robot {
        params: RobotParams::neurobot().with_point_load(7.0, -0.3).unwrap(),
        friction: Friction::new(0.4, 0.1).unwrap(),
    };
    let truth = RigidRegressor::theta_of(&robot);
    let t = 0.05;
    let mut ce = CeRls::new(&Robot::nominal(), &robot.params, t, 0.0, 1e-4).unwrap();
    let start = (*ce.rls.estimate() - truth).amax();
    let mut nu = Wheels::new(1.0, -1.0);
    for k in 0..2000 {
        let s = k as f64 * t;
        let tau = Wheels::new(
            2.0 * (1.3 * s).sin() + 0.5 * (5.1 * s).cos(),
            2.0 * (0.7 * s).cos() - 0.8 * (3.3 * s).sin(),
        );
        let next = robot.discrete_step(&nu, &tau, t);
        let geometry = ce.geometry;
        let y = geometry.regressor(&nu, &((next - nu) / t));
        let target = tau - (next - nu) / t * geometry.i_w;
        ce.rls.update(&y, &target).expect("finite update");
        nu = next;
    }
    let err: Theta = *ce.rls.estimate() - truth;
    for i in 0..5 {
        assert!(
            err[i].abs() < 1e-6 * (1.0 + truth[i].abs()),
            "θ[{i}]: {} vs {} (start error {start})",
            ce.rls.estimate()[i],
            truth[i]
        );
    }
    // Bounded trace: P never exceeds its prior size.
    assert!(ce.rls.covariance().trace() <= ce.rls.p0.trace() * (1.0 + 1e-12));
}

/// In the closed loop (the stage's own torques, the exact Euler model of
/// the robot as plant, the set point moving) the estimate converges too.
#[test]
fn ce_rls_learns_in_the_loop() {
    let robot = Robot {
        params: RobotParams::neurobot().with_point_load(5.0, 0.2).unwrap(),
        friction: Friction::new(0.3, 0.05).unwrap(),
    };
    let truth = RigidRegressor::theta_of(&robot);
    let t = 0.05;
    let mut ce = CeRls::new(&Robot::nominal(), &robot.params, t, 0.0, 1e-4).unwrap();
    let mut nu = Wheels::zeros();
    for k in 0..3000 {
        let s = k as f64 * t;
        let set = |s: f64| {
            Wheels::new(
                8.0 * (0.9 * s).sin() + 4.0 * (2.3 * s).cos(),
                8.0 * (0.5 * s).cos() - 3.0 * (1.7 * s).sin(),
            )
        };
        let mut inp = input(nu, set(s + t));
        inp.nu_c_now = set(s);
        let (tau, _) = ce.torque(&inp);
        nu = robot.discrete_step(&nu, &tau, t);
    }
    let err = *ce.rls.estimate() - truth;
    for i in 0..5 {
        assert!(
            err[i].abs() < 1e-4 * (1.0 + truth[i].abs()),
            "θ[{i}]: {} vs {}",
            ce.rls.estimate()[i],
            truth[i]
        );
    }
}
