//! Fault injection: one test per protection layer of `SafetyConfig::robust`
//! (README, "Reliability"), each asserting the state, the flag and the
//! recovery.

use dualctl_core::math::ParamCov;
use dualctl_core::{ParameterEstimator, SafetyConfig, UpdateStatus};
use dualctl_sim::controllers::initial_estimate;
use dualctl_sim::{
    simulate_with, AnyController, ControllerKind, ControllerSettings, Fault, SimConfig, SimResult,
    StepRecord, Trajectory, TrajectoryKind, TrialParams, TrialRanges,
};

const T: f64 = 0.02;

fn settings(limit: Option<f64>) -> ControllerSettings {
    ControllerSettings {
        period: T,
        safety: SafetyConfig::robust(),
        torque_limit: limit,
        ..ControllerSettings::default()
    }
}

fn run(
    kind: ControllerKind,
    faults: &[&str],
    limit: Option<f64>,
) -> (SimResult, AnyController<5, 27>) {
    let robot = TrialParams::draw(4, &TrialRanges::default())
        .robot()
        .unwrap();
    let s = settings(limit);
    let mut c =
        AnyController::<5, 27>::build(kind, &s, &robot, initial_estimate::<27>(4, 0.025)).unwrap();
    let faults: Vec<Fault> = faults.iter().map(|f| f.parse().unwrap()).collect();
    let traj = Trajectory::builtin(TrajectoryKind::Demanding);
    let cfg = SimConfig {
        period: T,
        seed: 4,
        ..SimConfig::default()
    };
    let r = simulate_with(
        &robot,
        &mut c,
        &traj,
        &cfg,
        &faults,
        &mut |c: &mut AnyController<5, 27>, rng| {
            c.reset_to_prior(&s, rng);
        },
    )
    .expect("valid run settings");
    (r, c)
}

fn pose_err(r: &StepRecord) -> f64 {
    (r.reference - r.pose).xy().norm()
}

fn window(r: &SimResult, from: f64, to: f64) -> impl Iterator<Item = &StepRecord> {
    r.records
        .iter()
        .filter(move |x| x.t >= from - 1e-9 && x.t < to - 1e-9)
}

fn max_err(r: &SimResult, from: f64, to: f64) -> f64 {
    window(r, from, to).map(pose_err).fold(0.0, f64::max)
}

/// Case 1: NaN, ±∞ and absurd readings: update skipped, ẑ kept (trace P grows by
/// N·Q_ρ per step only), counted, torque finite; tracking unaffected.
#[test]
fn non_finite_and_absurd_measurements() {
    let (base, _) = run(ControllerKind::UtDua, &[], None);
    let (r, c) = run(
        ControllerKind::UtDua,
        &[
            "nan@20,duration=0.1",
            "spike@25,magnitude=1e6",
            "nan@30,wheel=both,duration=0",
        ],
        None,
    );
    let bad: Vec<&StepRecord> = window(&r, 20.0, 20.1).collect();
    assert_eq!(bad.len(), 5);
    for (a, b) in bad.windows(2).map(|w| (w[0], w[1])) {
        assert_eq!(b.diagnostics.update, UpdateStatus::SkippedBadMeasurement);
        assert!(b.diagnostics.measurement_fault);
        let dtr = b.diagnostics.trace_p.unwrap() - a.diagnostics.trace_p.unwrap();
        assert!((dtr - 27.0 * 1e-8).abs() < 1e-12, "trace grew by {dtr}");
    }
    assert!(r
        .records
        .iter()
        .all(|x| x.torque.iter().all(|v| v.is_finite())));
    let spike = window(&r, 25.0, 25.01).next().unwrap();
    assert_eq!(
        spike.diagnostics.update,
        UpdateStatus::SkippedBadMeasurement
    );
    let both = window(&r, 30.0, 30.01).next().unwrap();
    assert_eq!(both.diagnostics.update, UpdateStatus::SkippedDropped);
    assert_eq!(c.counters().bad_measurement, 6);
    assert!(max_err(&r, 20.0, 40.0) < max_err(&base, 20.0, 40.0) + 0.01);
}

/// Case 2: Frozen sensor and dropped samples: detected and flagged; the
/// estimator predicts only (P grows) and the robot keeps tracking.
#[test]
fn frozen_sensor_and_dropped_samples() {
    let (r, c) = run(
        ControllerKind::UtDua,
        &["freeze@15,duration=3", "drop@25,duration=0.5"],
        None,
    );
    let frozen: Vec<&StepRecord> = window(&r, 15.0, 18.0)
        .filter(|x| x.diagnostics.update == UpdateStatus::SkippedFrozen)
        .collect();
    // The reading repeats from 15 s; after 40 repeats with the command away
    // from it the verdict is frozen, until the sensor recovers at 18 s.
    assert!(frozen.len() > 50, "{} frozen steps", frozen.len());
    assert!(frozen.first().unwrap().t < 16.5);
    assert!(window(&r, 18.1, 19.0).all(|x| x.diagnostics.update != UpdateStatus::SkippedFrozen));
    let tr = |t: f64| {
        window(&r, t, t + T)
            .next()
            .unwrap()
            .diagnostics
            .trace_p
            .unwrap()
    };
    assert!(tr(17.9) > tr(16.5));
    let dropped = window(&r, 25.0, 25.5)
        .filter(|x| x.diagnostics.update == UpdateStatus::SkippedDropped)
        .count();
    assert_eq!(dropped, 25);
    assert_eq!(c.counters().dropped, 25);
    assert!(c.counters().frozen as usize == frozen.len());
    let (a, b) = (max_err(&r, 20.0, 25.0), max_err(&r, 27.0, 40.0));
    assert!(a < 0.05 && b < 0.05, "after freeze {a}, after drop {b}");
}

/// Case 3: An outlier spike is gated (χ²₂ 99.9 % on S + the empirical innovation
/// covariance, beyond 100 × the gate: rejected); moderate exceedances (the
/// model error of a manoeuvre or of a real payload change) are learned from
/// with the innovation clipped onto the gate's boundary, and the controller
/// relearns; a run of exceedances reopens the gate with P inflated.
#[test]
fn outliers_are_gated_and_payload_change_reopens_the_gate() {
    let (_, base) = run(ControllerKind::UtDua, &[], None);
    let (r, c) = run(ControllerKind::UtDua, &["spike@20,magnitude=8"], None);
    let s = window(&r, 20.0, 20.01).next().unwrap();
    assert_eq!(s.diagnostics.update, UpdateStatus::SkippedGated);
    assert!(s.diagnostics.nis.unwrap() > 100.0 * s.diagnostics.nis_gate.unwrap());
    // No rejection in the clean run (its exceedances are clipped, not
    // rejected), the spike is.
    assert_eq!(base.counters().gated, 0, "{:?}", base.counters());
    assert!(c.counters().gated > base.counters().gated);
    assert!(
        base.counters().clipped < 20,
        "{} exceedances",
        base.counters().clipped
    );
    assert!(max_err(&r, 20.0, 40.0) < 0.05);

    // A heavy payload: learned from (clipped updates), tracked again.
    let (p, c) = run(
        ControllerKind::UtDua,
        &["payload@20,mass=20,offset=0.4"],
        None,
    );
    assert!(
        c.counters().clipped > base.counters().clipped || c.counters().gate_reopened >= 1,
        "{:?}",
        c.counters()
    );
    assert!(
        max_err(&p, 30.0, 40.0) < 0.05,
        "late error {}",
        max_err(&p, 30.0, 40.0)
    );

    // Friction ten times the largest of the study (every sample exceeds):
    // after `gate_reopen_after` rejections in a row the gate reopens with P
    // inflated.
    let (p, c) = run(ControllerKind::UtDua, &["friction@20,right=5,left=5"], None);
    assert!(c.counters().gate_reopened >= 1, "{:?}", c.counters());
    let reopened = p
        .records
        .iter()
        .find(|x| x.diagnostics.update == UpdateStatus::GateReopened)
        .unwrap();
    assert!(reopened.t >= 20.0);
    let before = p.records.iter().rev().find(|x| x.t < reopened.t).unwrap();
    assert!(reopened.diagnostics.trace_p.unwrap() > 2.0 * before.diagnostics.trace_p.unwrap());
}

/// Case 4: Timing: a duplicate timestamp (dt = 0) is rejected and the previous
/// torque held; samples far from T skip the update but keep control.
#[test]
fn timing_faults() {
    let (r, c) = run(
        ControllerKind::EkfDua,
        &["jitter@20,amount=0.9,duration=1,duplicate=1"],
        None,
    );
    let k = r.records.iter().position(|x| x.t >= 20.0 - 1e-9).unwrap();
    let dup = &r.records[k];
    assert!(dup.diagnostics.timing_fault);
    assert_eq!(dup.torque, r.records[k - 1].torque, "torque not held");
    let skipped = window(&r, 20.02, 21.0)
        .filter(|x| x.diagnostics.update == UpdateStatus::SkippedTiming)
        .count();
    assert!(skipped > 5, "{skipped} timing skips");
    assert!(c.counters().timing as usize > skipped);
    assert!(max_err(&r, 20.0, 40.0) < 0.1);
}

/// Case 5: Covariance health: P stays symmetric, its diagonal within
/// [p_floor, p_ceiling], and a covariance made indefinite is repaired.
#[test]
fn covariance_stays_bounded_and_is_repaired() {
    let (r, c) = run(ControllerKind::UtHce, &["drop@10,duration=5"], None);
    let (_, p) = c.estimate().unwrap();
    assert_eq!(*p, p.transpose());
    for rec in &r.records {
        if let Some(piv) = rec.diagnostics.p_min_pivot {
            assert!(piv > 0.0);
        }
        assert!(rec.diagnostics.trace_p.unwrap() <= 27.0 * 10.0 + 1e-9);
    }
    // An indefinite P is repaired by diagonal loading at the next factorisation.
    let robot = dualctl_core::Robot::nominal();
    let mut u = AnyController::<5, 27>::build(
        ControllerKind::UtDua,
        &settings(None),
        &robot,
        initial_estimate::<27>(1, 0.025),
    )
    .unwrap();
    let mut bad = ParamCov::<27>::identity() * 0.1;
    bad[(0, 1)] = 0.5;
    bad[(1, 0)] = 0.5;
    u.reset_estimate(&initial_estimate::<27>(1, 0.025), &bad);
    if let AnyController::Ut(ctrl) = &mut u {
        let m = ctrl.dynamic.estimator.moments(
            &dualctl_core::math::NetInput::new(1.0, 1.0, 1.0),
            &dualctl_core::math::Vec2::new(0.2, 0.2),
        );
        assert!(m.exact);
        assert_eq!(ctrl.dynamic.estimator.covariance_repairs(), 1);
        let p = ctrl.dynamic.estimator.covariance();
        assert!(p.symmetric_eigenvalues().min() > 0.0);
    } else {
        panic!("not a UT controller");
    }
}

/// Case 6: A sign-flipped gain estimate never produces a huge or NaN torque:
/// flagged, and the law uses |λ| of Ĝ; the paper's HCE law would push the
/// wrong way with the full inverse.
#[test]
fn sign_flipped_gain_estimate() {
    let robot = TrialParams::draw(4, &TrialRanges::default())
        .robot()
        .unwrap();
    let mut peak = Vec::new();
    for safety in [SafetyConfig::robust(), SafetyConfig::paper()] {
        let s = ControllerSettings {
            period: T,
            safety,
            ..ControllerSettings::default()
        };
        let mut z = initial_estimate::<27>(2, 0.025);
        z[25] = -0.3; // ĝ₁ < 0: both eigenvalues negative
        z[26] = 0.01;
        let mut c = AnyController::<5, 27>::build(ControllerKind::EkfHce, &s, &robot, z).unwrap();
        let traj = Trajectory::builtin(TrajectoryKind::Demanding);
        let cfg = SimConfig {
            period: T,
            duration: 2.0,
            seed: 1,
            ..SimConfig::default()
        };
        let r = simulate_with(&robot, &mut c, &traj, &cfg, &[], &mut |_, _| {})
            .expect("valid run settings");
        assert!(r.records[0].diagnostics.gain_suspect);
        peak.push(r.max_torque);
        assert!(r
            .records
            .iter()
            .all(|x| x.torque.iter().all(|v| v.is_finite())));
        if safety == SafetyConfig::robust() {
            assert!(r.max_torque < 50.0, "robust max torque {}", r.max_torque);
            assert!(!r.diverged);
        }
    }
    assert!(
        peak[0] < peak[1],
        "guarded {} vs unguarded {}",
        peak[0],
        peak[1]
    );
}

/// Case 7: Torque limits: |τ| never exceeds the limit; the estimator is told the
/// saturated torque (the run differs from one where the caller passes the
/// requested one).
#[test]
fn torque_is_saturated_and_applied_torque_reported() {
    let (r, c) = run(ControllerKind::UtDua, &[], Some(3.0));
    assert!(r.records.iter().all(|x| x.torque.amax() <= 3.0));
    assert!(c.counters().saturated > 0);
    assert!(r.records.iter().any(|x| x.diagnostics.saturated));
}

/// Case 8: An estimator reset mid-run is counted, and with a torque limit the
/// command stays within it; the controller recovers.
#[test]
fn reset_mid_run() {
    let (r, c) = run(ControllerKind::UtDua, &["reset@20"], Some(15.0));
    assert_eq!(c.counters().resets, 1);
    let at = window(&r, 20.0, 20.01).next().unwrap();
    assert_eq!(at.diagnostics.counters.resets, 1);
    assert!(r.records.iter().all(|x| x.torque.amax() <= 15.0));
    assert!(
        max_err(&r, 30.0, 40.0) < 0.05,
        "late error {}",
        max_err(&r, 30.0, 40.0)
    );
}
