//! Section IV-B in simulation: the realistic plant and the two experiments.

use dualctl_core::math::{ParamCov, Pose, Wheels};
use dualctl_core::{Controller, StepInput, StepOutput, UpdateStatus};
use dualctl_sim::experiment::{
    line_reset_run, run_realistic, tracking, tracking_run, tracking_trajectory,
    AppliedTorqueReport, ExperimentController, LineResetConfig, RunSettings, TrackingConfig, N,
};
use dualctl_sim::realistic::{EncoderMode, RealisticConfig, RealisticEffects, RealisticPlant};
use dualctl_sim::{ControllerKind, StepRecord, Trajectory};
use nalgebra::{Cholesky, SymmetricEigen};

/// Checks `(ẑ, P)` of an adaptive controller: finite, `P` exactly symmetric
/// (the estimators symmetrise after each update), Cholesky succeeds, and
/// (every `eig_every` calls) the smallest eigenvalue is at least
/// `−1e-12 ·` the largest.
fn check_estimate(c: &ExperimentController, k: usize, eig: bool) {
    let (z, p) = c.estimate().expect("adaptive");
    assert!(z.iter().all(|v| v.is_finite()), "non-finite ẑ at k = {k}");
    assert!(p.iter().all(|v| v.is_finite()), "non-finite P at k = {k}");
    assert_eq!(*p, p.transpose(), "P not symmetric at k = {k}");
    assert!(
        Cholesky::new(*p).is_some(),
        "P not PD (Cholesky failed) at k = {k}"
    );
    if eig {
        let e = SymmetricEigen::new(*p).eigenvalues;
        let (lo, hi) = (e.min(), e.max());
        assert!(
            lo >= -1e-12 * hi,
            "λ_min(P) = {lo}, λ_max = {hi} at k = {k}"
        );
    }
}

fn check_records_finite(recs: &[StepRecord]) {
    for r in recs {
        let vals = [
            r.pose[0],
            r.pose[1],
            r.pose[2],
            r.nu[0],
            r.nu[1],
            r.nu_meas[0],
            r.nu_meas[1],
            r.torque_requested[0],
            r.torque_requested[1],
            r.torque[0],
            r.torque[1],
            r.pose_error,
        ];
        assert!(
            vals.iter().all(|v| v.is_finite()),
            "non-finite record at t = {}",
            r.t
        );
        if let Some(tp) = r.diagnostics.trace_p {
            assert!(tp.is_finite() && tp > 0.0, "trace(P) = {tp} at t = {}", r.t);
        }
    }
}

/// 60 s at 200 Hz (12 001 steps) with the experimental UKF weights
/// (`α = 10⁻³`, `κ = 3 − N`, `β = 2`: `W_m0 ≈ −9·10⁶`) in closed loop on the
/// realistic plant: P stays symmetric and positive definite and nothing is
/// NaN, checked at every step (Cholesky) and every 100 steps (eigenvalues),
/// and the UKF never refuses an update. Two runs: UT-DUA on the tracking
/// trajectory with an extra estimator reset at 30 s, and UT-HCE on the line
/// with the reset at 5 s for seed 1, whose HCE transient saturates the
/// drives for seconds.
#[test]
fn ukf_with_experimental_weights_stays_psd_for_60_s() {
    let mut cfg = TrackingConfig::new(0);
    cfg.trajectory = tracking_trajectory(0.2, 60.0);
    let p0: ParamCov<N> = cfg.settings.controller.estimator.initial_covariance();
    let z_reset = dualctl_sim::experiment::reset_estimate_draw(7, 0.025);
    let mut checked = 0usize;
    let run = tracking_run::<5, 27, _>(&cfg, ControllerKind::UtDua, |k, c| {
        if k == 0 {
            let ExperimentController::Ut(u) = c else {
                panic!("not a UT controller")
            };
            let w = u.dynamic.estimator.weights();
            assert!(w.wm0 < -8.9e6 && w.wm0 > -9.1e6, "W_m0 = {}", w.wm0);
        }
        if k == 6000 {
            c.reset_estimate(&z_reset, &p0);
        }
        check_estimate(c, k, k % 100 == 0);
        checked += 1;
    })
    .unwrap();
    assert_eq!(checked, 12_001);
    let recs = &run.outcome.records;
    assert_eq!(recs.len(), 12_001);
    assert!(!run.outcome.diverged);
    check_records_finite(recs);
    assert!(recs[1..]
        .iter()
        .all(|r| r.diagnostics.update == UpdateStatus::Ran));
    // The run is in closed loop and tracks (a broken filter would not).
    assert!(run.summary.steady_state_error < 2e-3, "{:?}", run.summary);

    let mut line = LineResetConfig::new(1);
    line.duration = 60.0;
    let mut checked = 0usize;
    let run = line_reset_run::<5, 27, _>(&line, ControllerKind::UtHce, |k, c| {
        check_estimate(c, k, k % 100 == 0);
        checked += 1;
    })
    .unwrap();
    assert_eq!(checked, 12_001);
    check_records_finite(&run.outcome.records);
    assert!(run.outcome.records[1..]
        .iter()
        .all(|r| r.diagnostics.update == UpdateStatus::Ran));
    assert!(run.summary.time_saturated > 0.5, "{:?}", run.summary);
}

/// Records what the controller is told.
struct Spy {
    inner: ExperimentController,
    seen: Vec<Option<Wheels>>,
}

impl Controller for Spy {
    fn step(&mut self, input: &StepInput) -> StepOutput {
        self.seen.push(input.applied_torque);
        self.inner.step(input)
    }
    fn reset(&mut self) {
        self.inner.reset();
    }
}

fn spy_run(
    cfg: &LineResetConfig,
    kind: ControllerKind,
    report: AppliedTorqueReport,
) -> (Spy, Vec<StepRecord>, f64) {
    let s = &cfg.settings;
    let plant = s.build_plant().unwrap();
    let mut spy = Spy {
        inner: s.build_controller(kind).unwrap(),
        seen: Vec::new(),
    };
    let (z, p, kr) = (
        cfg.reset_estimate::<27>(),
        cfg.reset_covariance::<27>(),
        cfg.reset_step(),
    );
    let out = run_realistic(
        &plant,
        &mut spy,
        &Trajectory::Line {
            speed: cfg.speed,
            duration: cfg.duration,
        },
        &RunSettings {
            duration: cfg.duration,
            initial_error: Pose::zeros(),
            report,
            speed_noise_std: 0.0,
            seed: s.seed,
            faults: Vec::new(),
        },
        |k, spy: &mut Spy| {
            if k == kr {
                spy.inner.reset_estimate(&z, &p);
            }
        },
    )
    .expect("valid run settings");
    (spy, out.records, s.plant.torque_limit)
}

/// The applied torque never exceeds the limit, and the controller (hence
/// its estimator, which uses `StepInput::applied_torque` as `τ_{k−1}`) is
/// told the torque delivered, not the one it requested: at every step
/// `applied_torque == Some(τ_applied,k−1)`, which in saturated periods is far
/// from the request. With the lag off (so that an unsaturated request is
/// delivered exactly), a run told nothing is identical to the reporting run
/// until the first saturated period and differs after it.
#[test]
fn saturated_torque_is_bounded_and_reaches_the_estimator() {
    let cfg = LineResetConfig::new(0);
    for kind in [ControllerKind::EkfHce, ControllerKind::UtCau] {
        let (spy, recs, limit) = spy_run(&cfg, kind, AppliedTorqueReport::MeanDelivered);
        let tol = limit * (1.0 + 1e-12);
        assert!(recs.iter().all(|r| r.torque.amax() <= tol));
        assert!(recs.iter().all(|r| r.torque_command.amax() <= tol));
        let saturated: Vec<usize> = (0..recs.len())
            .filter(|&k| recs[k].plant_saturated)
            .collect();
        assert!(
            saturated.len() >= 10,
            "{kind}: only {} saturated",
            saturated.len()
        );
        assert!(recs.iter().any(|r| r.torque_requested.amax() > 2.0 * limit));
        assert_eq!(spy.seen.len(), recs.len());
        assert_eq!(spy.seen[0], None);
        for k in 1..recs.len() {
            assert_eq!(spy.seen[k], Some(recs[k - 1].torque), "{kind} k = {k}");
        }
        for &k in saturated.iter().filter(|&&k| k + 1 < recs.len()) {
            let told = spy.seen[k + 1].unwrap();
            assert!(
                (told - recs[k].torque_requested).amax() > 1e-3,
                "{kind}: told the request at k = {k}"
            );
        }
    }

    let mut cfg = LineResetConfig::new(0);
    cfg.settings.plant.effects.torque_lag = false;
    let (_, told, _) = spy_run(
        &cfg,
        ControllerKind::EkfHce,
        AppliedTorqueReport::MeanDelivered,
    );
    let (_, blind, _) = spy_run(&cfg, ControllerKind::EkfHce, AppliedTorqueReport::Omitted);
    let first_sat = told
        .iter()
        .position(|r| r.plant_saturated)
        .expect("saturates");
    // Unsaturated periods deliver what was requested (up to the rounding
    // of the period mean), so the blind run can only drift from the first
    // saturated period on.
    assert!(told[..first_sat].iter().all(|r| {
        (r.torque - r.torque_requested).amax() <= 1e-12 * (1.0 + r.torque_requested.amax())
    }));
    let first_diff = told
        .iter()
        .zip(&blind)
        .position(|(a, b)| {
            (a.torque_requested - b.torque_requested).amax()
                > 1e-6 * (1.0 + a.torque_requested.amax())
        })
        .expect("the runs differ");
    assert_eq!(
        first_diff,
        first_sat + 1,
        "first saturated period {first_sat}"
    );
}

/// The encoder speeds are exact multiples of `2π/(C T)` with
/// `C = 500 · m · 113` counts per wheel revolution (`m` = 4 for quadrature
/// ×4 counting, 1 for ×1), and within one quantum of the true mean speed
/// over the period `(θ_k − θ_{k−1}) / T`.
#[test]
fn encoder_speeds_are_multiples_of_the_quantum() {
    let t = 0.005;
    for (mode, m) in [(EncoderMode::X4, 4.0), (EncoderMode::X1, 1.0)] {
        let plant = RealisticPlant::new(
            RealisticConfig {
                encoder_mode: mode,
                ..RealisticConfig::default()
            },
            t,
        )
        .unwrap();
        let q = 2.0 * std::f64::consts::PI / (500.0 * m * 113.0 * t);
        assert!((plant.speed_quantum() - q).abs() <= 1e-15 * q);
        let mut s = plant.initial_state(Pose::zeros());
        let mut nonzero = 0;
        for k in 0..600 {
            let tk = k as f64 * t;
            let theta_prev = s.theta;
            let tau = Wheels::new(1.5 * (0.7 * tk).sin(), 1.2 * (1.1 * tk).cos() - 0.3);
            plant.advance(&mut s, &tau);
            let meas = plant.measure(&s);
            for w in 0..2 {
                let n = (meas[w] / q).round();
                assert_eq!(
                    n * q,
                    meas[w],
                    "{mode}: {} is not a multiple of {q}",
                    meas[w]
                );
                let mean = (s.theta[w] - theta_prev[w]) / t;
                assert!(
                    (meas[w] - mean).abs() <= q * (1.0 + 1e-9),
                    "{mode}: {} vs {mean}",
                    meas[w]
                );
                nonzero += usize::from(n != 0.0);
            }
        }
        assert!(nonzero > 1000, "{mode}: the wheels hardly moved");
    }
    let exact = RealisticPlant::new(
        RealisticConfig {
            effects: RealisticEffects {
                encoder: false,
                ..RealisticEffects::ALL
            },
            ..RealisticConfig::default()
        },
        t,
    )
    .unwrap();
    let mut s = exact.initial_state(Pose::zeros());
    exact.advance(&mut s, &Wheels::new(1.0, 2.0));
    assert_eq!(exact.measure(&s), s.nu);
}

/// Right after `reset_estimate`, `ẑ` is the seed's draw and `P = P₀`
/// exactly (`trace = 13.5`); the reset step's update then leaves
/// `trace(P) ≤ 13.5 + 27 Q_ρ`. In dual mode both schemes recover: the
/// pose error stays below 5 mm after the reset and below 1 mm from 2 s
/// after it to the end (measured, seed 0: peaks 0.25 mm UT-DUA, 0.41 mm
/// EKF-DUA).
#[test]
fn reset_restores_p0_and_dual_mode_recovers() {
    let cfg = LineResetConfig::new(0);
    let kr = cfg.reset_step();
    assert_eq!(kr, 1000);
    let (z_reset, p0) = (cfg.reset_estimate::<27>(), cfg.reset_covariance::<27>());
    assert_eq!(p0.trace(), 13.5);
    for kind in [ControllerKind::UtDua, ControllerKind::EkfDua] {
        let mut seen = false;
        let run = line_reset_run::<5, 27, _>(&cfg, kind, |k, c| {
            let (z, p) = c.estimate().unwrap();
            if k == kr {
                assert_eq!(*z, z_reset);
                assert_eq!(*p, p0);
                assert_eq!(p.trace(), 13.5);
                seen = true;
            } else if k == kr - 1 {
                // The filter had learned: the reset is a real jump.
                assert!(
                    p.trace() < 5.0,
                    "{kind}: trace before the reset {}",
                    p.trace()
                );
            }
        })
        .unwrap();
        assert!(seen);
        let recs = &run.outcome.records;
        let tr = recs[kr].diagnostics.trace_p.unwrap();
        assert!(tr <= 13.5 + 27.0 * 1e-8 && tr > 0.0, "{kind}: {tr}");
        let t_r = recs[kr].t;
        assert!((t_r - 5.0).abs() < 1e-12);
        let after = |from: f64| {
            recs.iter()
                .filter(|r| r.t >= from)
                .map(|r| r.pose_error)
                .fold(0.0, f64::max)
        };
        assert!(after(t_r) < 5e-3, "{kind}: peak {}", after(t_r));
        assert!(after(t_r + 2.0) < 1e-3, "{kind}: {}", after(t_r + 2.0));
        assert!(!run.summary.diverged);
        assert!((run.summary.peak_error - after(t_r)).abs() < 1e-15);
    }
}

/// The tracking experiment: both dual adaptive controllers end with a
/// steady-state pose error several times below that of computed torque
/// tuned to Table I (measured, seed 0: 0.37 mm UT-DUA, 0.087 mm EKF-DUA,
/// 4.6 mm computed torque); on the ideal plant (every effect off) the same
/// computed torque is perfectly tuned and its error is far smaller.
#[test]
fn tracking_adaptive_beats_nominal_computed_torque_in_steady_state() {
    let r = tracking(&TrackingConfig::new(0)).unwrap();
    let ss = |k| r.run(k).unwrap().summary.steady_state_error;
    let ct = ss(ControllerKind::Ntna);
    for k in [ControllerKind::UtDua, ControllerKind::EkfDua] {
        assert!(ss(k) < ct / 4.0, "{k}: {} vs {ct}", ss(k));
        assert!(!r.run(k).unwrap().summary.diverged);
    }
    let mut ideal = TrackingConfig::new(0);
    ideal.settings.plant.effects = RealisticEffects::NONE;
    let run = tracking_run::<5, 27, _>(&ideal, ControllerKind::Ntna, |_, _| {}).unwrap();
    assert!(
        run.summary.steady_state_error < ct / 20.0,
        "ideal {} vs realistic {ct}",
        run.summary.steady_state_error
    );
}
