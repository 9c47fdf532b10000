//! How the costs scale:
//!
//! - `scaling/ekf/<L>`, `scaling/ukf/<L>`: one full control step of EKF-DUA
//!   and UT-DUA with `L = 1..=20` neurons (`N = 5L + 2` parameters), on
//!   inputs recorded from a closed-loop run of that very controller
//!   (trial 0 of the default study, demanding trajectory);
//! - `trial/<seconds>`: one Monte Carlo trial (the eight controllers, with
//!   the plant) against the length of the demanding trajectory.
//!
//! ```sh
//! CARGO_TARGET_DIR=/tmp/target-bench cargo bench -p dualctl-bench --bench scaling -- --warm-up-time 1 --measurement-time 3
//! CARGO_TARGET_DIR=/tmp/target-bench cargo run --release -p dualctl --example perf_figure
//! ```
//!
//! The second command reads criterion's estimates, fits the log-log slopes
//! and draws `docs/perf/scaling.{svg,png}`.

mod common;

use common::{record, Scenario};
use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, SamplingMode};
use dualctl_core::adaptive::AdaptiveDynamics;
use dualctl_core::{
    Controller, DualLaw, EkfPredictor, KinematicController, Mode, TrackingController, UkfPredictor,
};
use dualctl_sim::montecarlo::MonteCarlo;
use dualctl_sim::{ControllerSettings, SimConfig, Trajectory, TrajectoryKind, TrialRanges};
use std::hint::black_box;

/// Records a closed-loop run of `controller` and benchmarks its steps as `id`.
fn bench_steps<C: Controller + Clone>(
    group: &mut criterion::BenchmarkGroup<'_, criterion::measurement::WallTime>,
    scheme: &str,
    l: usize,
    controller: C,
    scenario: &Scenario,
) {
    let rec = record(controller, scenario);
    assert!(rec.replay_matches(), "{scheme} L = {l}: replay differs");
    assert!(
        rec.inputs.len() > 100,
        "{scheme} L = {l}: the run diverged after {} steps",
        rec.inputs.len()
    );
    let mut replay = rec.replayer();
    group.bench_function(BenchmarkId::new(scheme, l), |b| {
        b.iter_custom(|iters| replay.run(iters))
    });
}

fn bench_l<const L: usize, const N: usize>(
    group: &mut criterion::BenchmarkGroup<'_, criterion::measurement::WallTime>,
    scenario: &Scenario,
) {
    let s = ControllerSettings::default();
    let kin = KinematicController::new(s.gains, &scenario.robot.params);
    let law = DualLaw::new(s.q1, s.q2, Mode::Dual).expect("valid law");
    let z0 = scenario.z0::<N>();
    let ekf = EkfPredictor::<L, N>::new(s.estimator, z0).expect("valid estimator");
    bench_steps(
        group,
        "ekf",
        L,
        TrackingController::new(kin, AdaptiveDynamics::new(ekf, law)),
        scenario,
    );
    let ukf = UkfPredictor::<L, N>::new(s.estimator, s.ukf, z0).expect("valid estimator");
    bench_steps(
        group,
        "ukf",
        L,
        TrackingController::new(kin, AdaptiveDynamics::new(ukf, law)),
        scenario,
    );
}

/// `bench_l::<L, {5L + 2}>` for each listed `L` (const generics need the
/// literal `N`; the macro computes it and checks nothing is mistyped).
macro_rules! for_each_l {
    ($group:expr, $scenario:expr; $($l:literal),* $(,)?) => {
        $( bench_l::<$l, { 5 * $l + 2 }>($group, $scenario); )*
    };
}

fn per_neuron_count(c: &mut Criterion) {
    let scenario = Scenario::trial(0);
    let mut group = c.benchmark_group("scaling");
    for_each_l!(&mut group, &scenario; 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15, 16, 17, 18, 19, 20);
    group.finish();
}

fn per_trajectory_length(c: &mut Criterion) {
    let base = Trajectory::builtin(TrajectoryKind::Demanding);
    let mut group = c.benchmark_group("trial");
    group.sampling_mode(SamplingMode::Flat).sample_size(10);
    for seconds in [10u32, 20, 40, 80] {
        let study = MonteCarlo {
            trials: 1,
            seed: 0,
            trajectory: base.with_duration(f64::from(seconds)),
            settings: ControllerSettings::default(),
            sim: SimConfig::default(),
            ranges: TrialRanges::default(),
            faults: Vec::new(),
            baselines: Vec::new(),
            custom: Default::default(),
        };
        let rows = study.run_trial(0).expect("valid study");
        assert!(
            rows.iter().all(|r| !r.diverged),
            "trial 0 diverged at {seconds} s"
        );
        group.bench_function(BenchmarkId::from_parameter(seconds), |b| {
            b.iter(|| black_box(study.run_trial(black_box(0)).expect("valid study")))
        });
    }
    group.finish();
}

criterion_group!(benches, per_neuron_count, per_trajectory_length);
criterion_main!(benches);
