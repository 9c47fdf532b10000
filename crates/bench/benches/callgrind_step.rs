//! A fixed amount of work for `valgrind --tool=callgrind`: instruction
//! counts are repeatable on a loaded machine, wall-clock times are not.
//!
//! ```sh
//! # the profiling profile (root Cargo.toml): release's code with symbols
//! cargo bench --profile profiling -p dualctl-bench --bench callgrind_step --no-run
//! valgrind --tool=callgrind --toggle-collect='*callgrind_step*replay*' \
//!     --callgrind-out-file=/tmp/cg.out target/profiling/deps/callgrind_step-<hash> \
//!     --controller ut-dua --scope full --passes 3
//! callgrind_annotate --inclusive=yes /tmp/cg.out
//! ```
//!
//! Records trial 0 of the default Monte Carlo study (the setting of every
//! step benchmark, `common::Scenario`) and replays all 800 steps after the
//! first `--passes` times inside `replay` (the only code callgrind collects
//! with the toggle above): `--scope full` replays `Controller::step` of the
//! controller, `--scope estimator` the estimator's update, moments and the
//! law (the scope of the peers in `crates/bench/peer/` and
//! `crates/bench/peer-cpp/`). It prints the number of steps replayed, so
//! that `Ir / steps` is the instruction count of one step.

mod common;

use common::{estimator_steps, record_default, EstimatorStep, Scenario};
use dualctl_core::{Controller, DualLaw, ParameterEstimator, StepInput};
use dualctl_sim::{ControllerKind, ControllerSettings};
use std::hint::black_box;
use std::process::ExitCode;

#[inline(never)]
fn replay_full<C: Controller + Clone>(start: &C, inputs: &[StepInput], passes: usize) {
    for _ in 0..passes {
        let mut c = start.clone();
        for input in inputs {
            black_box(c.step(black_box(input)));
        }
    }
}

#[inline(never)]
fn replay_estimator<E: ParameterEstimator<27> + Clone>(
    start: &E,
    law: &DualLaw,
    steps: &[EstimatorStep],
    passes: usize,
) {
    let q4 = law.q4();
    for _ in 0..passes {
        let mut e = start.clone();
        for s in steps {
            black_box(e.update(&s.x_prev, &s.tau_prev, &s.y));
            let m = e.moments(&s.x, &q4);
            black_box(law.torque(&m, &s.y_d));
        }
    }
}

fn main() -> ExitCode {
    let mut kind = ControllerKind::UtDua;
    let mut full = true;
    let mut passes = 3usize;
    let mut it = std::env::args().skip(1);
    while let Some(flag) = it.next() {
        let value = it.next();
        let bad = |what: &str| {
            eprintln!(
                "callgrind_step: {flag} {}: {what}",
                value.as_deref().unwrap_or("")
            );
            ExitCode::from(2)
        };
        match (flag.as_str(), value.as_deref()) {
            ("--controller", Some(v)) => match v.parse::<ControllerKind>() {
                Ok(k) if k.mode().is_some() => kind = k,
                _ => return bad("an adaptive controller (ekf-dua, ut-dua, ...)"),
            },
            ("--scope", Some("full")) => full = true,
            ("--scope", Some("estimator")) => full = false,
            ("--scope", _) => return bad("full or estimator"),
            ("--passes", Some(v)) => match v.parse::<usize>() {
                Ok(n) if n >= 1 => passes = n,
                _ => return bad("an integer >= 1"),
            },
            ("--bench", _) => {}
            _ => return bad("unknown argument; --controller K --scope full|estimator --passes N"),
        }
    }
    let scenario = Scenario::trial(0);
    let settings = ControllerSettings::default();
    let rec = record_default(kind, &scenario);
    assert!(rec.replay_matches() && !rec.result.diverged);
    let n = rec.inputs.len() - 1;
    if full {
        replay_full(&rec.start, &rec.inputs[1..], passes);
    } else {
        let steps = estimator_steps(&rec.inputs, &rec.outputs);
        let law = DualLaw::new(settings.q1, settings.q2, kind.mode().expect("adaptive"))
            .expect("valid law");
        let z0 = scenario.z0::<27>();
        if kind.label().starts_with("EKF") {
            let e = dualctl_core::EkfPredictor::<5, 27>::new(settings.estimator, z0)
                .expect("valid estimator");
            replay_estimator(&e, &law, &steps, passes);
        } else {
            let e = dualctl_core::UkfPredictor::<5, 27>::new(settings.estimator, settings.ukf, z0)
                .expect("valid estimator");
            replay_estimator(&e, &law, &steps, passes);
        }
    }
    println!(
        "{{\"controller\":\"{}\",\"scope\":\"{}\",\"steps\":{}}}",
        kind.label(),
        if full { "full" } else { "estimator" },
        n * passes
    );
    ExitCode::SUCCESS
}
