//! Fault injection: one test per protection layer of `SafetyConfig::robust`
//! (README, "Reliability"), each asserting the state, the flag and the
//! recovery.

use dualctl_core::math::{ParamCov, Wheels};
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
    let mut c = controller(kind, &s, &robot);
    let faults: Vec<Fault> = faults.iter().map(|f| f.parse().unwrap()).collect();
    let traj = Trajectory::builtin(TrajectoryKind::Demanding);
    let cfg = SimConfig {
        period: T,
        seed: 4,
        ..SimConfig::default()
    };
    let mut reset = |c: &mut AnyController<5, 27>, rng: &mut _| {
        c.reset_to_prior(&s, rng);
    };
    let r = simulate_with(&robot, &mut c, &traj, &cfg, &faults, &mut reset)
        .expect("valid run settings");
    (r, c)
}

/// The controller `kind` with the settings `s` for `robot`, from the
/// initial estimate of seed 4.
fn controller(
    kind: ControllerKind,
    s: &ControllerSettings,
    robot: &dualctl_core::Robot,
) -> AnyController<5, 27> {
    AnyController::<5, 27>::build(kind, s, robot, initial_estimate::<27>(4, 0.025)).unwrap()
}

/// The first step whose estimator update was `status`.
fn first_with(r: &SimResult, status: UpdateStatus) -> &StepRecord {
    r.records
        .iter()
        .find(|x| x.diagnostics.update == status)
        .unwrap_or_else(|| panic!("no {status:?} step"))
}

/// Whether the estimator's update of `x` was one of `statuses`.
fn update_was(x: &StepRecord, statuses: &[UpdateStatus]) -> bool {
    statuses.contains(&x.diagnostics.update)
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

    // Friction ten times the largest of the study: a real change, confirmed
    // within a sample or two (the pose moves with the rejected reading, or
    // the next reading continues it) and learned from at once; the gate
    // reopens. (Before issue 13's fault bench the change was detected only
    // after `gate_reopen_after` consecutive exceedances, with `P` inflated.)
    let (p, c) = run(ControllerKind::UtDua, &["friction@20,right=5,left=5"], None);
    assert!(c.counters().gate_reopened >= 1, "{:?}", c.counters());
    let reopened = first_with(&p, UpdateStatus::GateReopened);
    assert!(
        reopened.t >= 20.0 && reopened.t <= 20.0 + 3.0 * T + 1e-9,
        "reopened at {}",
        reopened.t
    );
    assert!(!p.diverged);
}

/// Case 4: Timing: a duplicate timestamp (dt = 0) is rejected and the previous
/// torque held; samples far from T keep control and (robust, issue 25)
/// update with their timing error as measurement noise.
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
    let late = window(&r, 20.02, 21.0)
        .filter(|x| {
            x.diagnostics.timing_fault
                && matches!(
                    x.diagnostics.update,
                    UpdateStatus::Ran | UpdateStatus::Clipped
                )
        })
        .count();
    assert!(late > 5, "{late} late samples updated");
    assert!(c.counters().timing as usize > late);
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

/// Case 9 (issue 13, item 10): a clock jump, from the command line's
/// `--fault clock@T,offset=S`: one sample 10⁹ s ahead used to make every
/// later sample a dt ≤ 0 rejection (the torque held for the rest of the
/// run); a clock stepping 10 s back used to blind the controller for 10 s.
/// Both re-anchor within `resync_after` samples and keep tracking.
#[test]
fn clock_jumps_resynchronise() {
    for fault in ["clock@20,offset=1e9,duration=0", "clock@20,offset=-10"] {
        let (r, c) = run(ControllerKind::UtDua, &[fault], None);
        assert_eq!(c.counters().resyncs, 1, "{fault}: {:?}", c.counters());
        let updated_after = window(&r, 20.0, 40.0)
            .position(|x| update_was(x, &[UpdateStatus::Ran, UpdateStatus::Clipped]))
            .unwrap();
        // The jump, K − 1 = 4 held samples, the re-anchoring sample, then
        // the estimator updates again.
        let seen: Vec<_> = window(&r, 20.0, 20.6)
            .map(|x| x.diagnostics.update)
            .collect();
        assert!(
            updated_after <= 6,
            "{fault}: first update {updated_after}: {seen:?}"
        );
        let late = window(&r, 21.0, 40.0)
            .filter(|x| x.diagnostics.update == UpdateStatus::SkippedTiming)
            .count();
        assert_eq!(late, 0, "{fault}");
        assert!(max_err(&r, 20.0, 40.0) < 0.05, "{fault}");
    }
}

/// Issue 25, item 9: `--fault clock@10,offset=1e300` made every run
/// diverge (t + T rounds to t: every sample rejected with dt = 0, a
/// re-anchoring every 5th, up to 523 N m held, `counters.hold_expired` 0). The
/// timestamps are refused as too coarse for the period, never re-anchored
/// on, and the torque is zero from the hold timeout on: the robot stops.
#[test]
fn a_clock_offset_beyond_the_resolution_stops_the_robot() {
    for fault in ["clock@10,offset=1e300", "clock@10,offset=1e15"] {
        let (r, c) = run(ControllerKind::UtDua, &[fault], None);
        assert!(!r.diverged, "{fault}: diverged at {:?}", r.diverged_at);
        assert_eq!(c.counters().resyncs, 0, "{fault}");
        assert!(c.counters().hold_expired > 0, "{fault}");
        assert!(
            window(&r, 10.5, 40.0).all(|x| x.torque == Wheels::zeros()),
            "{fault}"
        );
        assert!(window(&r, 10.0, 10.5).all(|x| x.torque.amax() < 20.0));
    }
}

/// Case 10 (issue 13, item 12): a sensor frozen from the first sample
/// (`freeze@0,duration=40`) used to go undetected (`counters.frozen = 0`): the
/// model had not learned anything, so it predicted no change. The command
/// moving away while the reading stays put is detected within a second.
#[test]
fn a_sensor_frozen_from_the_start_is_detected() {
    for kind in [ControllerKind::UtDua, ControllerKind::EkfDua] {
        let (r, c) = run(kind, &["freeze@0,duration=40"], None);
        assert!(c.counters().frozen > 0, "{kind:?}: {:?}", c.counters());
        let first = first_with(&r, UpdateStatus::SkippedFrozen);
        assert!(
            first.t < 1.0,
            "{kind:?}: first frozen verdict at {}",
            first.t
        );
        assert!(r
            .records
            .iter()
            .all(|x| x.torque.iter().all(|v| v.is_finite())));
    }
}

/// Case 11 (issue 13, item 16): fault schedules that cannot run are errors
/// before the run, naming the value: taking off the whole platform mass
/// (21 kg on Table I's robot), a fault at or after the end of the run.
#[test]
fn impossible_fault_schedules_are_refused() {
    let robot = dualctl_core::Robot {
        params: dualctl_core::RobotParams::neurobot(),
        friction: dualctl_core::Friction::nominal(),
    };
    let s = settings(None);
    let traj = Trajectory::builtin(TrajectoryKind::Demanding);
    let cfg = SimConfig {
        period: T,
        duration: 10.0,
        ..SimConfig::default()
    };
    for (fault, value) in [
        ("payload@5,mass=-21", -21.0),
        ("nan@10", 10.0),
        ("spike@12", 12.0),
    ] {
        let mut c = controller(ControllerKind::UtDua, &s, &robot);
        let faults = vec![fault.parse::<Fault>().unwrap()];
        let e = simulate_with(&robot, &mut c, &traj, &cfg, &faults, &mut |_, _| {}).unwrap_err();
        assert_eq!((e.key, e.value), ("faults", value), "{fault}: {e}");
    }
}

/// Case 12 (issue 13, item 15): with no fault, `robust` used to cost up to
/// 5 × the paper setting (false gate alarms made the filter skip the very
/// samples it had to learn from). Now: the median cost of a Monte Carlo
/// (here 12 trials; the 100-trial measurement is the example
/// `robust_overhead`) is at most 1.2 × the paper's for every adaptive
/// controller, no robust run diverges, measurements are rejected at far
/// below the gate's nominal 0.1 %, and moderate exceedances (clipped,
/// learned from) stay near that rate.
#[test]
fn robust_costs_at_most_the_paper_setting_with_no_fault() {
    use dualctl_sim::overhead::safety_tally;
    for kind in ControllerKind::ADAPTIVE {
        let p = safety_tally(kind, SafetyConfig::paper(), 0, 12).unwrap();
        let r = safety_tally(kind, SafetyConfig::robust(), 0, 12).unwrap();
        assert_eq!((p.diverged, r.diverged), (0, 0), "{kind:?} diverged");
        let (p, q) = (p.median_cost(), r.median_cost());
        assert!(q <= 1.2 * p, "{kind:?}: robust {q} vs paper {p}");
        assert!(r.armed > 4000, "{kind:?}: gate armed {} samples", r.armed);
        let (rejected, exceeded) = (r.rejected_rate(), r.clipped_rate());
        assert!(rejected <= 0.001, "{kind:?}: {rejected} rejected");
        assert!(exceeded <= 0.006, "{kind:?}: {exceeded} clipped");
    }
}

/// The robot, `ẑ₀` and noise of the fault bench's seed `seed` (Monte Carlo
/// trial `seed`, `T = 50 ms`, the demanding trajectory) under `robust`.
fn bench_run(kind: ControllerKind, seed: u64, faults: &[String]) -> SimResult {
    use dualctl_core::ReferenceTrajectory;
    let s = ControllerSettings {
        safety: SafetyConfig::robust(),
        ..ControllerSettings::default()
    };
    let robot = TrialParams::draw(seed, &TrialRanges::default())
        .robot()
        .unwrap();
    let mut c = AnyController::<5, 27>::build(kind, &s, &robot, s.prior_draw::<27>(seed)).unwrap();
    let faults: Vec<Fault> = faults.iter().map(|f| f.parse().unwrap()).collect();
    let traj = Trajectory::builtin(TrajectoryKind::Demanding);
    let cfg = SimConfig {
        seed,
        duration: traj.duration(),
        ..SimConfig::default()
    };
    simulate_with(&robot, &mut c, &traj, &cfg, &faults, &mut |c, rng| {
        c.reset_to_prior(&s, rng);
    })
    .unwrap()
}

/// Issue 13, fault bench: friction × 4 at 25 s on the robot of trial 17.
/// Before: the first sample after the change was rejected as a gross
/// outlier, the next ones clipped, the gate reopened late with `P`
/// inflated, the torques oscillated and the wheel speeds beyond
/// `max_wheel_speed` were rejected: EKF-CAU diverged (C = 420; the paper's
/// algorithm: C = 0.066). Now the rejected sample, continued by the next
/// reading, is a confirmed change (learned from, the gate kept open), and
/// readings beyond the bound that the pose's motion confirms are used.
#[test]
fn a_real_friction_change_is_learned_from_not_gated() {
    let p = TrialParams::draw(17, &TrialRanges::default());
    let fault = format!(
        "friction@25,right={},left={}",
        4.0 * p.friction_r,
        4.0 * p.friction_l
    );
    for kind in [
        ControllerKind::EkfCau,
        ControllerKind::UtCau,
        ControllerKind::UtDua,
    ] {
        let r = bench_run(kind, 17, std::slice::from_ref(&fault));
        assert!(!r.diverged, "{kind:?} diverged, C = {}", r.cost);
        assert!(r.cost < 1.0, "{kind:?}: C = {}", r.cost);
        // The change leaves a trace: a confirmed change reopens the gate.
        let reopened = r
            .records
            .iter()
            .filter(|x| x.t >= 25.0)
            .any(|x| x.diagnostics.update == UpdateStatus::GateReopened);
        assert!(reopened, "{kind:?}: no gate reopening after the change");
    }
}

/// Issue 13, fault bench, fault-free row: UT-DUA on seed 17 diverged at
/// 11.5 s under `robust` (the paper's algorithm: C = 0.43): a transient
/// took a wheel to 147 rad/s, beyond `max_wheel_speed`; the reading was
/// rejected and the controller ran blind. Now the pose's motion confirms
/// it.
#[test]
fn seed_17_ut_dua_does_not_diverge_without_faults() {
    let r = bench_run(ControllerKind::UtDua, 17, &[]);
    assert!(!r.diverged, "diverged, C = {}", r.cost);
    assert!(r.cost < 1.0, "C = {}", r.cost);
}

/// A spike beyond `max_wheel_speed` that the pose does not follow is still
/// rejected (the bound's purpose), also for the 2 s offset of the bench's
/// extreme spike.
#[test]
fn a_spike_beyond_the_bound_is_still_rejected() {
    let r = bench_run(
        ControllerKind::UtDua,
        3,
        &["spike@25,magnitude=1e6,duration=2".to_string()],
    );
    let w: Vec<_> = window(&r, 25.0, 27.0).collect();
    assert!(w
        .iter()
        .all(|x| x.diagnostics.update == UpdateStatus::SkippedBadMeasurement));
    assert!(!r.diverged);
}

/// Issue 13, fault bench, moderate storm: friction × 4 at 27 s, then the
/// estimate reset to a fresh prior draw at 33 s (the storm's `reset`).
/// Before: the reset kept the gate's state (armed, its innovation window
/// calibrated on the converged filter), so the relearning of the fresh `ẑ`
/// was clipped and rejected as outliers: EKF-HCE diverged on seeds 0 and
/// 16, EKF-DUA on 4, 11 and 16, UT-CAU on 4, 5, 10 and 12 (the paper's
/// setting: none of these). Now a reset of the estimate restarts the gate's
/// warm-up, as the sanity reset does: the fresh filter learns ungated.
///
/// The bug's mechanism is asserted for every run (no update of the
/// relearning is clipped or gated), and at most one of the nine runs may
/// diverge (the bug made all nine diverge). A single run is chaotic in
/// rounding (issue 4): since issue 19's rounding-level changes (the
/// vectorised `exp`, the EKF's lower-triangle update) EKF-DUA seed 16
/// diverges 1.1 s after the reset with its relearning ungated, which it did
/// not before. Across the fault bench's storms the divergences went from 18
/// to 21 (moderate) and 98 to 103 (extreme) of 120 runs with the same
/// changes, each cell by at most two of 20 (EKF-DUA's: 4 to 3, 15 to 16).
#[test]
fn a_reset_after_a_plant_change_relearns_ungated() {
    let mut diverged = Vec::new();
    for (kind, seeds) in [
        (ControllerKind::EkfHce, &[0u64, 16][..]),
        (ControllerKind::EkfDua, &[4, 11, 16][..]),
        (ControllerKind::UtCau, &[4, 5, 10, 12][..]),
    ] {
        for &seed in seeds {
            let p = TrialParams::draw(seed, &TrialRanges::default());
            let faults = [
                format!(
                    "friction@27,right={},left={}",
                    4.0 * p.friction_r,
                    4.0 * p.friction_l
                ),
                "reset@33".to_string(),
            ];
            let r = bench_run(kind, seed, &faults);
            if r.diverged {
                diverged.push(format!("{kind:?} seed {seed}"));
            }
            let gated = window(&r, 33.0, 43.0)
                .filter(|x| update_was(x, &[UpdateStatus::Clipped, UpdateStatus::SkippedGated]))
                .count();
            assert_eq!(gated, 0, "{kind:?} seed {seed}: the relearning was gated");
        }
    }
    assert!(diverged.len() <= 1, "diverged: {diverged:?}");
}

/// Issue 25, fault bench (b): the gradual-change detector (a CUSUM of the
/// acceleration scale on a least-squares fit of the wheel dynamics)
/// flags a 100 kg payload put on at 25 s, after the onset, and never
/// flags the same robot, noise and `ẑ₀` without it. Before, the detector
/// (a CUSUM on the gate's NIS) flagged none of the fault bench's payload
/// runs: the network absorbs a payload within a few samples.
#[test]
fn the_change_detector_flags_a_payload_and_not_a_fault_free_run() {
    for kind in [ControllerKind::EkfDua, ControllerKind::UtCau] {
        for seed in [0u64, 7] {
            let alarms = |r: &SimResult| -> Vec<f64> {
                r.records
                    .iter()
                    .filter(|x| x.diagnostics.plant_change)
                    .map(|x| x.t)
                    .collect()
            };
            let clean = bench_run(kind, seed, &[]);
            assert!(!clean.diverged);
            assert_eq!(alarms(&clean), Vec::<f64>::new(), "{kind:?} seed {seed}");
            let loaded = bench_run(kind, seed, &["payload@25,mass=100".to_string()]);
            let a = alarms(&loaded);
            assert!(
                a.first().is_some_and(|&t| t >= 25.0),
                "{kind:?} seed {seed}: alarms {a:?}"
            );
        }
    }
}
