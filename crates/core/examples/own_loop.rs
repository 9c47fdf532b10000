//! Using a dual adaptive controller in your own control loop, with your own
//! plant and no simulator: here a crude Euler model of a differential-drive
//! robot stands in for the real hardware. Each period you read the pose and
//! the wheel speeds, call `step_at`, and apply the returned torque.
//!
//! `cargo run -p dualctl-core --example own_loop`

use dualctl_core::adaptive::AdaptiveDynamics;
use dualctl_core::math::{ParamVec, Pose, Wheels};
use dualctl_core::{
    Controller, DualLaw, EstimatorConfig, KinematicController, KinematicGains, Measurement, Mode,
    RefSample, Robot, RobotParams, SafetyConfig, StepInput, TrackingController, UkfParams,
    UkfPredictor,
};

fn main() {
    let period = 0.005; // 200 Hz
                        // The controller: Kanayama kinematics + UKF estimator + UT dual law.
    let geometry = RobotParams::neurobot();
    let kinematic = KinematicController::new(KinematicGains::default(), &geometry);
    let z0 = ParamVec::<27>::from_fn(|i, _| 0.05 * ((i as f64) * 2.3).sin());
    let estimator =
        UkfPredictor::<5, 27>::new(EstimatorConfig::default(), UkfParams::experiment(27), z0)
            .expect("valid estimator");
    let law = DualLaw::paper(Mode::Dual).expect("valid weights");
    let dynamics = AdaptiveDynamics::new(estimator, law).with_safety(SafetyConfig::robust());
    let mut controller = TrackingController::new(kinematic, dynamics)
        .with_torque_limit(Some(6.0))
        .and_then(|c| c.with_period(period))
        .expect("valid limit and period");

    // "Your" robot: a loaded Neurobot, advanced by Euler steps of the
    // dynamics at 1 kHz between control instants.
    let robot = Robot {
        params: geometry.with_point_load(4.0, 0.1).expect("valid load"),
        friction: dualctl_core::Friction::new(0.2, 0.3).expect("valid friction"),
    };
    let mut pose = Pose::new(0.0, -0.1, 0.0);
    let mut nu = Wheels::zeros();
    // Reference: a circle of radius 1 m at 0.3 m/s, known one period ahead.
    let reference = |t: f64| {
        let (r, v) = (1.0, 0.3);
        let a = v / r * t;
        RefSample {
            pose: Pose::new(r * a.sin(), r * (1.0 - a.cos()), a),
            v,
            omega: v / r,
        }
    };
    let mut worst_late = 0.0f64;
    for k in 0..6000 {
        let t = k as f64 * period;
        let out = controller.step_at(
            t,
            &StepInput {
                measurement: Measurement { pose, nu, y: None },
                reference_now: reference(t),
                reference_next: reference(t + period),
                applied_torque: None, // the controller assumes its saturated command was applied
            },
        );
        for _ in 0..5 {
            let h = period / 5.0;
            pose += robot.params.pose_rate(&pose, &nu) * h;
            nu += robot.wheel_acceleration(&nu, &out.torque) * h;
        }
        let err = (reference(t + period).pose - pose).xy().norm();
        if t > 20.0 {
            worst_late = worst_late.max(err);
        }
        if k % 1000 == 0 {
            println!(
                "t = {t:5.1} s  |xy error| = {err:.4} m  tau = [{:+.3}, {:+.3}] N m  update: {}",
                out.torque[0],
                out.torque[1],
                out.diagnostics.update.name()
            );
        }
    }
    println!(
        "worst position error after 20 s: {worst_late:.4} m; fault counters: {:?}",
        controller.counters()
    );
    assert!(worst_late < 0.05, "the controller did not converge");
}
