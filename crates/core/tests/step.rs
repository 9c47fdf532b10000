//! The composed adaptive controller's step: no heap allocation, and bad
//! input never yields a NaN torque nor poisons ẑ or P.
#![allow(unsafe_code)]

use dualctl_core::adaptive::AdaptiveDynamics;
use dualctl_core::math::{ParamVec, Pose, Wheels};
use dualctl_core::{
    Controller, DualLaw, EkfController, EkfPredictor, EstimatorConfig, KinematicController,
    KinematicGains, Measurement, Mode, ParameterEstimator, RefSample, RobotParams, StepInput,
    TrackingController, UkfParams, UkfPredictor, UpdateStatus, UtController,
};

#[path = "counting_alloc.rs"]
mod counting_alloc;
use counting_alloc::allocations;

fn z0() -> ParamVec<27> {
    ParamVec::<27>::from_fn(|i, _| 0.1 * ((i as f64) * 1.7).sin())
}

fn ekf(mode: Mode) -> EkfController<5, 27> {
    let kin = KinematicController::new(KinematicGains::default(), &RobotParams::neurobot());
    let est = EkfPredictor::<5, 27>::new(EstimatorConfig::default(), z0()).unwrap();
    let mut d = AdaptiveDynamics::new(est, DualLaw::paper(mode).unwrap());
    d.safety.max_wheel_speed = 1e6;
    TrackingController::new(kin, d)
}

fn ut(mode: Mode, params: UkfParams) -> UtController<5, 27> {
    let kin = KinematicController::new(KinematicGains::default(), &RobotParams::neurobot());
    let est = UkfPredictor::<5, 27>::new(EstimatorConfig::default(), params, z0()).unwrap();
    let mut d = AdaptiveDynamics::new(est, DualLaw::paper(mode).unwrap());
    d.safety.max_wheel_speed = 1e6;
    TrackingController::new(kin, d)
}

fn input(k: usize, nu: Wheels) -> StepInput {
    let t = k as f64 * 0.05;
    let r = |t: f64| RefSample {
        pose: Pose::new(0.5 * t, 0.0, 0.0),
        v: 0.5,
        omega: 0.0,
    };
    StepInput {
        measurement: Measurement {
            pose: Pose::new(0.5 * t - 0.01, 0.005, 0.01),
            nu,
            y: None,
        },
        reference_now: r(t),
        reference_next: r(t + 0.05),
        applied_torque: None,
    }
}

fn run_steps<C: Controller>(c: &mut C, from: usize, n: usize) -> u64 {
    let before = allocations();
    for k in from..from + n {
        let nu = Wheels::new(8.0 + 0.01 * (k as f64).sin(), 8.0 - 0.01 * (k as f64).cos());
        let out = c.step(&input(k, nu));
        assert!(out.torque.iter().all(|v| v.is_finite()));
    }
    allocations() - before
}

#[test]
fn a_control_step_allocates_nothing() {
    let mut e = ekf(Mode::Dual);
    let mut u = ut(Mode::Dual, UkfParams::SIMULATION);
    let mut x = ut(Mode::Hce, UkfParams::experiment(27));
    // Warm up (first step included) then count.
    assert_eq!(run_steps(&mut e, 0, 50), 0, "EKF-DUA allocated");
    assert_eq!(run_steps(&mut u, 0, 50), 0, "UT-DUA allocated");
    assert_eq!(
        run_steps(&mut x, 0, 50),
        0,
        "UT-HCE (experimental weights) allocated"
    );
    // The counter works.
    let before = allocations();
    let v: Vec<u8> = std::iter::repeat_n(1u8, 16).collect();
    assert!(allocations() > before && v.len() == 16);
}

fn bad_measurement_is_skipped<C: Controller>(
    c: &mut C,
    est: impl Fn(&C) -> (ParamVec<27>, nalgebra::SMatrix<f64, 27, 27>),
) {
    for k in 0..20 {
        c.step(&input(k, Wheels::new(8.0, 8.0)));
    }
    for (i, bad) in [
        Wheels::new(f64::NAN, 8.0),
        Wheels::new(8.0, f64::INFINITY),
        Wheels::new(f64::NEG_INFINITY, f64::NAN),
        Wheels::new(1e9, 8.0),
    ]
    .into_iter()
    .enumerate()
    {
        let (z_before, p_before) = est(c);
        let out = c.step(&input(20 + i, bad));
        let (z_after, p_after) = est(c);
        assert!(
            out.torque.iter().all(|v| v.is_finite()),
            "torque {:?}",
            out.torque
        );
        assert_eq!(out.diagnostics.update, UpdateStatus::SkippedBadMeasurement);
        assert!(out.diagnostics.measurement_fault);
        assert_eq!(z_before, z_after, "ẑ changed on a bad measurement");
        // P only grows by Q_ρ on the diagonal.
        let dp = p_after - p_before;
        for r in 0..27 {
            for col in 0..27 {
                let expect = if r == col { 1e-8 } else { 0.0 };
                assert!((dp[(r, col)] - expect).abs() < 1e-15);
            }
        }
        assert!(p_after.iter().all(|v| v.is_finite()));
    }
    // A NaN pose is replaced by the extrapolation; still finite.
    let mut inp = input(30, Wheels::new(8.0, 8.0));
    inp.measurement.pose = Pose::new(f64::NAN, 0.0, 0.0);
    let out = c.step(&inp);
    assert!(out.torque.iter().all(|v| v.is_finite()));
    assert!(out.diagnostics.measurement_fault);
    // And the controller carries on normally afterwards.
    let out = c.step(&input(31, Wheels::new(8.0, 8.0)));
    assert_eq!(out.diagnostics.update, UpdateStatus::Ran);
}

#[test]
fn nan_and_absurd_measurements_never_poison_the_estimate() {
    bad_measurement_is_skipped(&mut ekf(Mode::Dual), |c| {
        (
            *c.dynamic.estimator.estimate(),
            *c.dynamic.estimator.covariance(),
        )
    });
    bad_measurement_is_skipped(&mut ut(Mode::Dual, UkfParams::SIMULATION), |c| {
        (
            *c.dynamic.estimator.estimate(),
            *c.dynamic.estimator.covariance(),
        )
    });
}

#[test]
fn nan_reference_gives_finite_torque() {
    let mut c = ut(Mode::Cautious, UkfParams::SIMULATION);
    for k in 0..5 {
        c.step(&input(k, Wheels::new(8.0, 8.0)));
    }
    let mut inp = input(5, Wheels::new(8.0, 8.0));
    inp.reference_next.v = f64::NAN;
    inp.applied_torque = Some(Wheels::new(f64::NAN, 1.0));
    let out = c.step(&inp);
    assert!(out.torque.iter().all(|v| v.is_finite()));
    assert!(out.nu_command.iter().all(|v| v.is_finite()));
}

/// A dynamic stage that demands a huge torque and records what it is told
/// was applied.
#[derive(Default)]
struct Spy {
    seen: Vec<Option<Wheels>>,
}

impl dualctl_core::DynamicController for Spy {
    fn torque(
        &mut self,
        input: &dualctl_core::DynamicInput,
    ) -> (Wheels, dualctl_core::StepDiagnostics) {
        self.seen.push(input.applied_torque);
        (
            Wheels::new(100.0, -250.0),
            dualctl_core::StepDiagnostics::not_adaptive(),
        )
    }
    fn reset(&mut self) {}
}

#[test]
fn saturation_reports_the_applied_torque_to_the_dynamic_stage() {
    let kin = KinematicController::new(KinematicGains::default(), &RobotParams::neurobot());
    let mut c = TrackingController::new(kin, Spy::default())
        .with_torque_limit(Some(5.0))
        .unwrap();
    let out = c.step(&input(0, Wheels::new(1.0, 1.0)));
    assert_eq!(out.torque, Wheels::new(5.0, -5.0));
    assert!(out.diagnostics.saturated);
    c.step(&input(1, Wheels::new(1.0, 1.0)));
    assert_eq!(c.dynamic.seen, vec![None, Some(Wheels::new(5.0, -5.0))]);
    // A torque reported by the caller takes precedence.
    let mut inp = input(2, Wheels::new(1.0, 1.0));
    inp.applied_torque = Some(Wheels::new(4.0, -3.0));
    c.step(&inp);
    assert_eq!(c.dynamic.seen[2], Some(Wheels::new(4.0, -3.0)));
    assert_eq!(c.counters().saturated, 3);
}

mod properties {
    use super::*;
    use dualctl_core::SafetyConfig;
    use proptest::prelude::*;

    fn any_f64() -> impl Strategy<Value = f64> + Clone {
        prop_oneof![
            4 => -50.0f64..50.0,
            1 => Just(f64::NAN),
            1 => Just(f64::INFINITY),
            1 => Just(f64::NEG_INFINITY),
            1 => Just(1e300),
            1 => Just(-1e-300),
            1 => proptest::num::f64::ANY,
        ]
    }

    fn finite_f64() -> impl Strategy<Value = f64> + Clone {
        -30.0f64..30.0
    }

    fn step_input(v: impl Strategy<Value = f64> + Clone) -> impl Strategy<Value = StepInput> {
        (
            proptest::collection::vec(v.clone(), 12),
            proptest::option::of((v.clone(), v)),
        )
            .prop_map(|(x, applied)| StepInput {
                measurement: Measurement {
                    pose: Pose::new(x[0], x[1], x[2]),
                    nu: Wheels::new(x[3], x[4]),
                    y: None,
                },
                reference_now: RefSample {
                    pose: Pose::new(x[5], x[6], x[7]),
                    v: x[8],
                    omega: x[9],
                },
                reference_next: RefSample {
                    pose: Pose::new(x[5] + 0.01, x[6], x[7]),
                    v: x[10],
                    omega: x[11],
                },
                applied_torque: applied.map(|(a, b)| Wheels::new(a, b)),
            })
    }

    fn controllers() -> Vec<Box<dyn Controller>> {
        let mut v: Vec<Box<dyn Controller>> = vec![
            Box::new(ekf(Mode::Dual)),
            Box::new(ut(Mode::Hce, UkfParams::SIMULATION)),
            Box::new(ut(Mode::Dual, UkfParams::experiment(27))),
        ];
        let mut robust = ut(Mode::Cautious, UkfParams::SIMULATION);
        robust.dynamic.safety = SafetyConfig::robust();
        v.push(Box::new(
            robust
                .with_torque_limit(Some(10.0))
                .and_then(|c| c.with_period(0.05))
                .unwrap(),
        ));
        v.push(Box::new(super::baselines::pi(Some(10.0))));
        v.push(Box::new(super::baselines::pi(None)));
        v.push(Box::new(super::baselines::ce_rls()));
        v
    }

    proptest! {
        #![proptest_config(ProptestConfig { cases: 64, ..ProptestConfig::default() })]

        /// Any finite inputs give a finite torque.
        #[test]
        fn finite_inputs_give_finite_torque(seq in proptest::collection::vec(step_input(finite_f64()), 1..30)) {
            for mut c in controllers() {
                for (k, inp) in seq.iter().enumerate() {
                    let out = c.step_at(k as f64 * 0.05, inp);
                    prop_assert!(out.torque.iter().all(|t| t.is_finite()));
                    prop_assert!(out.nu_command.iter().all(|t| t.is_finite()));
                }
            }
        }

        /// Any input at all (NaN, ±∞, huge, subnormal, bad timestamps) never
        /// panics and never yields a non-finite torque.
        #[test]
        fn any_input_never_panics(seq in proptest::collection::vec((step_input(any_f64()), any_f64()), 1..30)) {
            for mut c in controllers() {
                for (inp, t) in &seq {
                    let out = c.step_at(*t, inp);
                    prop_assert!(out.torque.iter().all(|t| t.is_finite()));
                }
            }
        }
    }
}

/// Issue 13: hostile inputs to the timing, limits, output and pose.
mod hostile {
    use super::*;
    use dualctl_core::math::ParamCov;
    use dualctl_core::SafetyConfig;

    pub(super) const T: f64 = 0.05;

    pub(super) fn robust_ut() -> UtController<5, 27> {
        let mut c = ut(Mode::Dual, UkfParams::SIMULATION);
        c.dynamic.safety = SafetyConfig::robust();
        c.with_period(T).unwrap()
    }

    pub(super) fn nu(k: usize) -> Wheels {
        Wheels::new(8.0 + 0.01 * (k as f64).sin(), 8.0 - 0.01 * (k as f64).cos())
    }

    /// Item 10: one timestamp 10⁹ s in the future used to freeze the
    /// controller for good (every later sample rejected as dt ≤ 0). After
    /// `resync_after` (K) rejections it re-anchors: the law runs at the K-th
    /// sample, the update at the next.
    #[test]
    fn a_future_timestamp_resynchronises_within_k_steps() {
        let mut c = robust_ut();
        let k_resync = c.resync_after as usize;
        assert_eq!(k_resync, 5);
        for k in 0..20 {
            c.step_at(k as f64 * T, &input(k, nu(k)));
        }
        let jump = c.step_at(20.0 * T + 1e9, &input(20, nu(20)));
        assert!(jump.diagnostics.timing_fault);
        let mut statuses = Vec::new();
        for k in 21..21 + 2 * k_resync {
            let out = c.step_at(k as f64 * T, &input(k, nu(k)));
            assert!(out.torque.iter().all(|v| v.is_finite()));
            statuses.push((out.diagnostics.update, out.diagnostics.resynced));
        }
        // K − 1 samples held, the K-th re-anchors, then normal updates.
        for s in &statuses[..k_resync - 1] {
            assert_eq!(*s, (UpdateStatus::SkippedTiming, false));
        }
        assert_eq!(statuses[k_resync - 1], (UpdateStatus::SkippedTiming, true));
        for s in &statuses[k_resync..] {
            assert_eq!(*s, (UpdateStatus::Ran, false), "{statuses:?}");
        }
        assert_eq!(c.counters().resyncs, 1);
        // A clock that steps 10 s back is caught the same way.
        let t0 = 31.0 * T;
        for k in 0..2 * k_resync {
            c.step_at(t0 - 10.0 + k as f64 * T, &input(31 + k, nu(31 + k)));
        }
        let out = c.step_at(t0 - 10.0 + 10.0 * T, &input(41, nu(41)));
        assert_eq!(out.diagnostics.update, UpdateStatus::Ran);
        assert_eq!(c.counters().resyncs, 2);
    }

    /// Item 10: a torque held past `hold_timeout` (0.5 s) is zero.
    #[test]
    fn a_held_torque_is_zero_after_the_hold_timeout() {
        let mut c = robust_ut();
        assert_eq!(c.hold_timeout, 0.5);
        for k in 0..20 {
            c.step_at(k as f64 * T, &input(k, nu(k)));
        }
        let last = c.step_at(20.0 * T, &input(20, nu(20))).torque;
        assert!(last.amax() > 0.0);
        // NaN timestamps can never re-anchor: held, then zero after 0.5 s.
        let held: Vec<(Wheels, bool)> = (21..40)
            .map(|k| {
                let o = c.step_at(f64::NAN, &input(k, nu(k)));
                (o.torque, o.diagnostics.hold_expired)
            })
            .collect();
        let n = (0.5 / T).round() as usize; // 10 samples = 0.5 s
        for (tau, expired) in &held[..n - 1] {
            assert_eq!((*tau, *expired), (last, false));
        }
        for (tau, expired) in &held[n - 1..] {
            assert_eq!((*tau, *expired), (Wheels::zeros(), true));
        }
        assert_eq!(c.counters().hold_expired as usize, held.len() - (n - 1));
        // With a large K the same holds for finite, backward timestamps.
        let mut c = robust_ut().with_resync_after(1000).unwrap();
        for k in 0..20 {
            c.step_at(k as f64 * T, &input(k, nu(k)));
        }
        for k in 0..n {
            let o = c.step_at(0.0, &input(20 + k, nu(20 + k)));
            assert_eq!(o.torque == Wheels::zeros(), k + 1 >= n, "k = {k}");
        }
    }

    /// Item 11: fields set directly to out-of-range values never make
    /// `step` panic (a negative or NaN limit used to panic in `f64::clamp`),
    /// and a bad period does not stop the updates.
    #[test]
    fn bad_public_fields_never_panic() {
        for limit in [-1.0, f64::NAN, 0.0, f64::NEG_INFINITY] {
            let mut c = robust_ut();
            c.torque_limit = Some(limit);
            for k in 0..5 {
                let o = c.step_at(k as f64 * T, &input(k, nu(k)));
                assert_eq!(o.torque, Wheels::zeros(), "limit {limit}");
            }
        }
        for period in [f64::NAN, 0.0, -T, f64::INFINITY] {
            let mut c = robust_ut();
            c.period = Some(period);
            c.timing_tolerance = f64::NAN;
            let mut ran = 0;
            for k in 0..10 {
                let o = c.step_at(k as f64 * T, &input(k, nu(k)));
                assert!(o.torque.iter().all(|v| v.is_finite()));
                ran += usize::from(o.diagnostics.update == UpdateStatus::Ran);
            }
            assert!(ran >= 8, "period {period}: {ran} updates");
        }
        let mut c = robust_ut();
        c.hold_timeout = f64::NAN;
        c.resync_after = 0;
        for k in 0..5 {
            c.step_at(1.0, &input(k, nu(k)));
        }
    }

    /// Item 13: y = 10³⁰⁰ for 400 steps used to reopen the gate and drive ẑ
    /// to 10³⁰¹. y is bounded like ν (|y| ≤ 2 max_wheel_speed) and ẑ, P stay
    /// finite and bounded.
    #[test]
    fn absurd_y_is_rejected_and_the_estimate_stays_sane() {
        let mut c = robust_ut();
        for k in 0..20 {
            c.step_at(k as f64 * T, &input(k, nu(k)));
        }
        for k in 20..420 {
            let mut inp = input(k, nu(k));
            inp.measurement.y = Some(Wheels::new(1e300, -1e300));
            let o = c.step_at(k as f64 * T, &inp);
            assert_eq!(o.diagnostics.update, UpdateStatus::SkippedBadMeasurement);
            assert!(o.torque.iter().all(|v| v.is_finite()));
        }
        let z = c.dynamic.estimator.estimate();
        assert!(z.iter().all(|v| v.abs() <= 1e3), "{z}");
        assert_eq!(c.counters().gate_reopened, 0);
        let o = c.step_at(420.0 * T, &input(420, nu(420)));
        assert!(o.torque.amax() < 100.0, "{}", o.torque);
    }

    /// Item 13: an estimate driven beyond its sane bound is reset to the
    /// prior, counted and flagged.
    #[test]
    fn an_insane_estimate_is_reset_to_the_prior() {
        let mut c = robust_ut();
        for k in 0..5 {
            c.step_at(k as f64 * T, &input(k, nu(k)));
        }
        let z_bad = ParamVec::<27>::repeat(1e301);
        c.reset_estimate(&z_bad, &(ParamCov::<27>::identity() * 0.5));
        let o = c.step_at(5.0 * T, &input(5, nu(5)));
        assert!(o.diagnostics.estimate_reset);
        assert_eq!(c.counters().estimate_resets, 1);
        assert_eq!(*c.dynamic.estimator.estimate(), z0());
        assert!(o.torque.iter().all(|v| v.is_finite()));
        // The paper's setting has no such check.
        let mut p = ut(Mode::Dual, UkfParams::SIMULATION);
        p.reset_estimate(
            &ParamVec::<27>::repeat(1e4),
            &(ParamCov::<27>::identity() * 0.5),
        );
        let o = p.step(&input(0, nu(0)));
        assert!(!o.diagnostics.estimate_reset);
    }

    /// Item 14: one pose sample of 10⁶ m used to give 1.4·10⁹ N m. It is
    /// out of range; a jump of 5 m in one period is beyond what the wheels
    /// can do; both are replaced by the extrapolated pose and flagged, and a
    /// real relocation is accepted after `gate_reopen_after` samples.
    #[test]
    fn absurd_poses_are_rejected() {
        for bad in [Pose::new(1e6, 0.0, 0.0), Pose::new(5.0, 0.0, 0.0)] {
            let mut c = robust_ut();
            let mut normal = robust_ut();
            for k in 0..20 {
                c.step_at(k as f64 * T, &input(k, nu(k)));
                normal.step_at(k as f64 * T, &input(k, nu(k)));
            }
            let mut inp = input(20, nu(20));
            inp.measurement.pose += bad;
            let o = c.step_at(20.0 * T, &inp);
            let n = normal.step_at(20.0 * T, &input(20, nu(20)));
            assert!(o.diagnostics.pose_rejected && o.diagnostics.measurement_fault);
            assert!(
                (o.torque - n.torque).amax() < 1.0,
                "{} vs {}",
                o.torque,
                n.torque
            );
            assert_eq!(c.counters().pose_rejected, 1);
        }
        // A relocation by 5 m that persists is accepted after 5 samples.
        let mut c = robust_ut();
        for k in 0..20 {
            c.step_at(k as f64 * T, &input(k, nu(k)));
        }
        let rejected: Vec<bool> = (20..30)
            .map(|k| {
                let mut inp = input(k, nu(k));
                inp.measurement.pose[1] += 5.0;
                c.step_at(k as f64 * T, &inp).diagnostics.pose_rejected
            })
            .collect();
        assert_eq!(&rejected[..5], &[true; 5]);
        assert!(rejected[5..].iter().all(|r| !r), "{rejected:?}");
        // The paper's setting only checks finiteness.
        let mut p = ut(Mode::Dual, UkfParams::SIMULATION);
        let mut inp = input(0, nu(0));
        inp.measurement.pose[0] = 1e6;
        assert!(!p.step(&inp).diagnostics.pose_rejected);
    }
}

/// Issue 25: the clock, the hold timeout, the blind stop, late samples.
mod issue25 {
    use super::hostile::{nu, robust_ut, T};
    use super::*;

    fn warm(c: &mut UtController<5, 27>) -> Wheels {
        let mut last = Wheels::zeros();
        for k in 0..20 {
            last = c.step_at(k as f64 * T, &input(k, nu(k))).torque;
        }
        last
    }

    /// Item 9: a clock offset of 1e300 s (`t + T` rounds to `t`) used to
    /// re-anchor every 5th sample and hold the torque without end
    /// (`hold_expired` stayed 0). Such timestamps are refused (never
    /// re-anchored on) and the torque is zero after the hold timeout.
    #[test]
    fn a_timestamp_too_coarse_for_the_period_is_refused_and_the_hold_expires() {
        let mut c = robust_ut();
        let last = warm(&mut c);
        assert!(last.amax() > 0.0);
        let n = (c.hold_timeout / T).round() as usize;
        for k in 20..60 {
            let o = c.step_at(1e300 + k as f64 * T, &input(k, nu(k)));
            assert!(o.diagnostics.timing_fault && !o.diagnostics.resynced);
            let expired = k + 1 - 20 >= n;
            assert_eq!(o.diagnostics.hold_expired, expired, "k = {k}");
            if expired {
                assert_eq!(o.torque, Wheels::zeros(), "k = {k}");
            }
        }
        assert_eq!(c.counters().resyncs, 0);
        assert_eq!(c.counters().hold_expired as usize, 40 - (n - 1));
        // The same offset on a clock whose ulp still resolves T is accepted.
        let mut c = robust_ut();
        warm(&mut c);
        for k in 20..40 {
            c.step_at(1e9 + k as f64 * T, &input(k, nu(k)));
        }
        let o = c.step_at(1e9 + 40.0 * T, &input(40, nu(40)));
        assert_eq!(o.diagnostics.update, UpdateStatus::Ran);
        assert_eq!(c.counters().hold_expired, 0);
    }

    /// Item 9: re-anchorings do not restart the hold timeout. A clock stuck
    /// at one value (every `dt = 0`) re-anchors every K-th sample; the torque
    /// used to be held for ever (K × T = 0.25 s < 0.5 s each time).
    #[test]
    fn re_anchoring_on_a_stuck_clock_does_not_restart_the_hold() {
        let mut c = robust_ut();
        warm(&mut c);
        let n = (c.hold_timeout / T).round() as usize;
        let mut zero_from = None;
        for k in 20..80 {
            let o = c.step_at(20.0 * T, &input(k, nu(k)));
            if o.diagnostics.hold_expired && zero_from.is_none() {
                zero_from = Some(k);
            }
            if zero_from.is_some() {
                assert_eq!(o.torque, Wheels::zeros(), "k = {k}");
                assert!(o.diagnostics.hold_expired, "k = {k}");
            }
        }
        // The first sample at 20 T is accepted (dt = T), the next ones are
        // rejected: zero from the n-th rejection on.
        assert_eq!(zero_from, Some(20 + n));
        assert!(c.counters().resyncs >= 5);
        // A good sample restores control.
        let o = c.step_at(21.0 * T, &input(80, nu(80)));
        assert!(!o.diagnostics.hold_expired && o.torque != Wheels::zeros());
    }

    /// Fault bench (c): the opt-in blind stop zeroes the torque after S s
    /// without a trusted sample (here a frozen sensor), not before, and
    /// lets go at the next trusted sample; off by default.
    #[test]
    fn the_blind_stop_zeroes_the_torque_after_s_without_a_trusted_sample() {
        let frozen = |c: &mut UtController<5, 27>| -> Vec<(bool, Wheels, UpdateStatus)> {
            warm(c);
            (20..60)
                .map(|k| {
                    let o = c.step_at(k as f64 * T, &input(k, nu(20)));
                    (o.diagnostics.blind_stop, o.torque, o.diagnostics.update)
                })
                .collect()
        };
        let mut off = robust_ut();
        assert_eq!(off.blind_stop, None);
        let runs = frozen(&mut off);
        assert!(runs
            .iter()
            .all(|(stop, tau, _)| !stop && *tau != Wheels::zeros()));
        assert_eq!(off.counters().blind_stops, 0);
        let mut on = robust_ut().with_blind_stop(Some(0.5)).unwrap();
        let runs = frozen(&mut on);
        let first_frozen = runs
            .iter()
            .position(|r| r.2 == UpdateStatus::SkippedFrozen)
            .expect("the freeze is detected");
        let n = (0.5 / T).round() as usize;
        for (i, (stop, tau, _)) in runs.iter().enumerate() {
            let due = i + 1 >= first_frozen + n;
            assert_eq!(*stop, due, "sample {i}");
            if due {
                assert_eq!(*tau, Wheels::zeros());
            }
        }
        assert!(on.counters().blind_stops > 0);
        let o = on.step_at(60.0 * T, &input(60, nu(60)));
        assert!(!o.diagnostics.blind_stop && o.torque != Wheels::zeros());
        assert_eq!(
            robust_ut().with_blind_stop(Some(0.0)).unwrap_err().key,
            "blind_stop"
        );
        assert_eq!(
            robust_ut().with_blind_stop(Some(f64::NAN)).unwrap_err().key,
            "blind_stop"
        );
    }

    /// Fault bench (a): a sample more than `timing_tolerance · T` off its
    /// period updates the estimator under `robust` (its timing error as
    /// extra measurement noise) instead of being skipped; `paper` skips it.
    #[test]
    fn a_late_sample_updates_with_its_timing_as_noise() {
        let late = |c: &mut UtController<5, 27>| {
            warm(c);
            c.step_at(20.0 * T + 0.8 * T, &input(20, nu(20)))
        };
        let o = late(&mut robust_ut());
        assert!(o.diagnostics.timing_fault);
        assert_eq!(o.diagnostics.update, UpdateStatus::Ran);
        let mut paper = ut(Mode::Dual, UkfParams::SIMULATION)
            .with_period(T)
            .unwrap();
        assert!(!paper.dynamic.safety.timing_noise);
        let o = late(&mut paper);
        assert_eq!(o.diagnostics.update, UpdateStatus::SkippedTiming);
        // The extra noise weakens the update: ẑ moves less than on time.
        let moved = |dt: f64| {
            let mut c = robust_ut();
            warm(&mut c);
            let z = *c.dynamic.estimator.estimate();
            c.step_at(19.0 * T + dt, &input(20, nu(20)));
            (c.dynamic.estimator.estimate() - z).norm()
        };
        assert!(moved(1.8 * T) < moved(T), "{} {}", moved(1.8 * T), moved(T));
    }

    /// A late sample whose timing noise `e eᵀ` overflows (a reported
    /// applied torque of 1e200 N m) is never learned from without it: the
    /// update is skipped as without `timing_noise`, `ẑ` is kept, and the
    /// torque stays finite; on time, the same torque does not skip.
    #[test]
    fn a_late_sample_whose_timing_noise_overflows_is_not_learned_from() {
        let mut c = robust_ut();
        warm(&mut c);
        let z = *c.dynamic.estimator.estimate();
        let mut i = input(20, nu(20));
        i.applied_torque = Some(Wheels::new(1e200, -1e200));
        let o = c.step_at(20.0 * T + 0.8 * T, &i);
        assert_eq!(o.diagnostics.update, UpdateStatus::SkippedTiming);
        assert_eq!(*c.dynamic.estimator.estimate(), z);
        assert!(o.torque.iter().all(|v| v.is_finite()));
        let mut c = robust_ut();
        warm(&mut c);
        let o = c.step_at(20.0 * T, &i);
        assert_ne!(o.diagnostics.update, UpdateStatus::SkippedTiming);
    }
}

/// Issue 29: the baselines keep the same contract as the eight: no
/// allocation in a step, a finite torque whatever the input, and bad
/// readings never poison the integrator or the RLS estimate.
mod baselines {
    use super::*;
    use dualctl_core::{CeRls, Robot, WheelPi};

    pub(super) fn pi(limit: Option<f64>) -> TrackingController<WheelPi> {
        let kin = KinematicController::new(KinematicGains::default(), &RobotParams::neurobot());
        TrackingController::new(kin, WheelPi::new(Robot::nominal(), 0.05, limit).unwrap())
            .with_torque_limit(limit)
            .unwrap()
    }

    pub(super) fn ce_rls() -> TrackingController<CeRls> {
        let kin = KinematicController::new(KinematicGains::default(), &RobotParams::neurobot());
        let ce = CeRls::new(
            &Robot::nominal(),
            &RobotParams::neurobot(),
            0.05,
            0.0,
            EstimatorConfig::default().r_eps,
        )
        .unwrap();
        TrackingController::new(kin, ce)
    }

    #[test]
    fn a_baseline_step_allocates_nothing() {
        let mut p = pi(Some(10.0));
        let mut q = pi(None);
        let mut c = ce_rls();
        assert_eq!(run_steps(&mut p, 0, 50), 0, "pi allocated");
        assert_eq!(run_steps(&mut q, 0, 50), 0, "pi (no limit) allocated");
        assert_eq!(run_steps(&mut c, 0, 50), 0, "ce-rls allocated");
        assert_eq!(c.dynamic.rls.estimate().len(), 5);
    }

    /// NaN, ±∞ and absurd readings, references and applied torques: the
    /// torque stays finite, the reading is flagged and replaced, and the
    /// integrator and `(θ̂, P)` stay finite (the RLS skips the update).
    #[test]
    fn garbage_never_gives_a_nan_torque_nor_poisons_the_state() {
        let bad = [f64::NAN, f64::INFINITY, f64::NEG_INFINITY, 1e300, -1e308];
        let mut p = pi(Some(10.0));
        let mut q = pi(None);
        let mut c = ce_rls();
        for k in 0..200 {
            let v = bad[k % bad.len()];
            let nu = if k % 3 == 0 {
                Wheels::new(v, 8.0)
            } else {
                Wheels::new(8.0, 8.0 + 0.01 * k as f64)
            };
            let mut inp = input(k, nu);
            if k % 7 == 0 {
                inp.reference_next.v = v;
            }
            if k % 5 == 0 {
                inp.applied_torque = Some(Wheels::new(v, 0.0));
            }
            if k % 11 == 0 {
                inp.measurement.y = Some(Wheels::new(v, v));
            }
            let t = if k % 13 == 0 { v } else { k as f64 * 0.05 };
            for out in [p.step_at(t, &inp), q.step_at(t, &inp), c.step_at(t, &inp)] {
                assert!(out.torque.iter().all(|x| x.is_finite()), "k = {k}: {out:?}");
                if k % 3 == 0 && v.is_nan() && k < 13 {
                    assert!(out.diagnostics.measurement_fault, "k = {k}");
                }
            }
            assert!(p.dynamic.integral().iter().all(|x| x.is_finite()));
            assert!(q.dynamic.integral().iter().all(|x| x.is_finite()));
            let rls = &c.dynamic.rls;
            assert!(rls.estimate().iter().all(|x| x.is_finite()), "k = {k}");
            assert!(rls.covariance().iter().all(|x| x.is_finite()), "k = {k}");
        }
        // A NaN reading after good ones is not learned from.
        let mut c = ce_rls();
        for k in 0..5 {
            c.step(&input(k, Wheels::new(8.0, 8.0)));
        }
        let before = *c.dynamic.rls.estimate();
        let out = c.step(&input(5, Wheels::new(f64::NAN, 8.0)));
        assert_eq!(out.diagnostics.update, UpdateStatus::SkippedBadMeasurement);
        assert_eq!(*c.dynamic.rls.estimate(), before);
        let out = c.step(&input(6, Wheels::new(8.0, 8.0)));
        assert_eq!(out.diagnostics.update, UpdateStatus::Reanchored);
        assert_eq!(*c.dynamic.rls.estimate(), before);
    }
}
