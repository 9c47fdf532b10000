//! Per-step costs at `L = 5` (`N = 27`), on inputs recorded from closed-loop
//! runs (trial 0 of the default Monte Carlo study, demanding trajectory):
//!
//! - `step/<controller>`: one full control step (kinematic law, estimator
//!   update, moments, dual law) of each of the eight controllers;
//! - `estimator/<ukf|ekf>/...`: `ParameterEstimator::update` and
//!   `ParameterEstimator::moments` alone;
//! - `parts/*`: the Cholesky factorisation of a 27 × 27 `P` (nalgebra's
//!   and the UKF's own `cholesky_lower`), the 95 exponentials of one
//!   sigma-point pass (`libm::exp` and `vexp::exp_in_place`, which the UKF
//!   uses) and one evaluation of the network,
//!   for the breakdown of the UKF's cost;
//! - `plant/advance`: the RK4 plant over one period.
//!
//! ```sh
//! CARGO_TARGET_DIR=/tmp/target-bench cargo bench -p dualctl-bench --bench step -- --warm-up-time 1 --measurement-time 3
//! ```
//!
//! See `docs/perf/README.md` for what each id measures.

mod common;

use common::{estimator_steps, plant_steps, record_default, EstimatorReplay, Scenario};
use criterion::{criterion_group, criterion_main, Criterion};
use dualctl_core::math::ParamVec;
use dualctl_core::mlp::Mlp;
use dualctl_core::{DualLaw, EkfPredictor, ParameterEstimator, UkfPredictor};
use dualctl_sim::{ControllerKind, ControllerSettings, Integrator};
use std::hint::black_box;

fn control_step(c: &mut Criterion) {
    let scenario = Scenario::trial(0);
    let mut group = c.benchmark_group("step");
    for kind in ControllerKind::PAPER {
        let rec = record_default(kind, &scenario);
        assert!(rec.replay_matches(), "{kind}: replay differs from the run");
        assert!(!rec.result.diverged, "{kind} diverged on the bench trial");
        let mut replay = rec.replayer();
        group.bench_function(kind.label(), |b| b.iter_custom(|iters| replay.run(iters)));
    }
    group.finish();
}

fn estimator_benches<E, F>(c: &mut Criterion, name: &str, kind: ControllerKind, make: F)
where
    E: ParameterEstimator<27> + Clone,
    F: Fn(&ControllerSettings, ParamVec<27>) -> E,
{
    let scenario = Scenario::trial(0);
    let settings = ControllerSettings::default();
    let rec = record_default(kind, &scenario);
    let steps = estimator_steps(&rec.inputs, &rec.outputs);
    let law =
        DualLaw::new(settings.q1, settings.q2, kind.mode().expect("adaptive")).expect("valid law");
    let q4 = law.q4();
    let est = make(&settings, scenario.z0::<27>());
    let mut group = c.benchmark_group("estimator");

    // `update` alone, along the run: each call factorises P and evaluates
    // the network itself (no preceding `moments` filled the cache).
    let mut replay = EstimatorReplay::new(est.clone(), steps.clone());
    group.bench_function(format!("{name}/update"), |b| {
        b.iter_custom(|iters| {
            replay.run(iters, |e, s| {
                black_box(e.update(&s.x_prev, &s.tau_prev, &s.y));
            })
        })
    });

    // What a control step does with the estimator: update (reusing the
    // cache of the previous step's moments), moments at x_k, the law.
    let mut replay = EstimatorReplay::new(est.clone(), steps.clone());
    // The torques must be those of the closed loop: the replay is genuine.
    {
        let mut e = est.clone();
        let _ = e.moments(&steps[0].x_prev, &q4);
        for (s, out) in steps.iter().zip(&rec.outputs[1..]) {
            e.update(&s.x_prev, &s.tau_prev, &s.y);
            let m = e.moments(&s.x, &q4);
            let tau = law.torque(&m, &s.y_d).expect("finite").0;
            assert_eq!(tau, out.torque, "{name}: replayed torque differs");
        }
    }
    group.bench_function(format!("{name}/update+moments+law"), |b| {
        b.iter_custom(|iters| {
            replay.run(iters, |e, s| {
                black_box(e.update(&s.x_prev, &s.tau_prev, &s.y));
                let m = e.moments(&s.x, &q4);
                black_box(law.torque(&m, &s.y_d));
            })
        })
    });

    // `moments` on a fixed mid-run state: with a new input every call (so it
    // factorises P and evaluates the network), and again at the same input
    // (cache hit: only the sums of (26) or of Definition III.9).
    let mid: E = replay.state_after(steps.len() / 2);
    let xs: Vec<_> = steps.iter().map(|s| s.x).collect();
    let mut e = mid.clone();
    let mut i = 0usize;
    group.bench_function(format!("{name}/moments"), |b| {
        b.iter(|| {
            i = (i + 1) % xs.len();
            black_box(e.moments(black_box(&xs[i]), &q4))
        })
    });
    let mut e = mid.clone();
    let x = xs[xs.len() / 2];
    group.bench_function(format!("{name}/moments_cached"), |b| {
        b.iter(|| black_box(e.moments(black_box(&x), &q4)))
    });
    group.finish();

    // Parts of the UKF's cost on the same mid-run state, for the breakdown:
    // the Cholesky factorisation of P and one evaluation of f̃ (the UKF does
    // 2N + 1 = 55 per input, sharing the exponentials of the centre point).
    if name == "ukf" {
        let mut parts = c.benchmark_group("parts");
        let p = *mid.covariance();
        parts.bench_function("cholesky_27", |b| {
            b.iter(|| black_box(nalgebra::Cholesky::new(black_box(p))))
        });
        // The factorisation the UKF uses.
        let mut l = p;
        parts.bench_function("cholesky_lower_27", |b| {
            b.iter(|| black_box(dualctl_core::math::cholesky_lower(black_box(&p), &mut l)))
        });
        // The exponentials of one sigma-point pass: 95 `libm::exp` on the
        // δ_ij of the mid-run state's range (|δ| < 2).
        let args: Vec<f64> = (0..95).map(|i| -1.9 + 0.04 * i as f64).collect();
        parts.bench_function("libm_exp_95", |b| {
            b.iter(|| {
                let mut acc = 0.0;
                for &a in black_box(&args) {
                    acc += libm::exp(a);
                }
                black_box(acc)
            })
        });
        // The same 95 arguments through the vectorisable exp the UKF uses.
        let mut buf = [0.0; 95];
        parts.bench_function("vexp_95", |b| {
            b.iter(|| {
                buf.copy_from_slice(black_box(&args));
                dualctl_core::vexp::exp_in_place(&mut buf);
                black_box(buf.iter().sum::<f64>())
            })
        });
        let z = *mid.estimate();
        parts.bench_function("mlp_f", |b| {
            b.iter(|| black_box(Mlp::<5, 27>::f(black_box(&z), black_box(&x))))
        });
        parts.finish();
    }
}

fn estimators(c: &mut Criterion) {
    estimator_benches(c, "ukf", ControllerKind::UtDua, |s, z0| {
        UkfPredictor::<5, 27>::new(s.estimator, s.ukf, z0).expect("valid estimator")
    });
    estimator_benches(c, "ekf", ControllerKind::EkfDua, |s, z0| {
        EkfPredictor::<5, 27>::new(s.estimator, z0).expect("valid estimator")
    });
}

fn plant(c: &mut Criterion) {
    let scenario = Scenario::trial(0);
    let rec = record_default(ControllerKind::UtDua, &scenario);
    let states = plant_steps(&rec.result);
    let integrator = Integrator::default();
    let period = scenario.sim.period;
    let mut i = 0usize;
    let mut group = c.benchmark_group("plant");
    group.bench_function("advance", |b| {
        b.iter(|| {
            i = (i + 1) % states.len();
            let (s, tau) = &states[i];
            black_box(integrator.advance(&scenario.robot, black_box(s), black_box(tau), period))
        })
    });
    group.finish();
}

criterion_group!(benches, control_step, estimators, plant);
criterion_main!(benches);
