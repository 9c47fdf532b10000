//! Registered controllers in the fault bench (issue 29): a controller
//! registered by name runs every case on the built-ins' robots, noise,
//! references and `ẑ₀`, is flagged by the counters it reports itself, and
//! a `reset` fault does not reach it.

use dualctl_core::math::ParamVec;
use dualctl_core::{Controller, StepDiagnostics, StepInput, StepOutput};
use dualctl_sim::custom::{ControllerFactory, TrialContext};
use dualctl_sim::{AnyController, ControllerKind, CustomControllers};
use dualctl_study::faultbench::{prepare, prepare_with, BenchRun, Level};
use dualctl_study::{Scenario, StudyError};

/// UT-DUA rebuilt from the bench's context by dualctl's own controller:
/// its health counters are UT-DUA's.
struct SameAsUtDua;

impl ControllerFactory for SameAsUtDua {
    fn name(&self) -> &str {
        "same-as-ut-dua"
    }
    fn build(&self, t: &TrialContext<'_>) -> Box<dyn Controller + Send> {
        Box::new(
            AnyController::<5, 27>::build(
                ControllerKind::UtDua,
                t.settings,
                t.robot,
                ParamVec::<27>::from_column_slice(t.z0),
            )
            .unwrap(),
        )
    }
}

/// UT-DUA behind a wrapper that reports no health counters.
struct Silent(Box<dyn Controller + Send>);

impl Controller for Silent {
    fn step(&mut self, input: &StepInput) -> StepOutput {
        let mut o = self.0.step(input);
        o.diagnostics = StepDiagnostics::not_adaptive();
        o
    }
    fn step_at(&mut self, t: f64, input: &StepInput) -> StepOutput {
        let mut o = self.0.step_at(t, input);
        o.diagnostics = StepDiagnostics::not_adaptive();
        o
    }
    fn reset(&mut self) {
        self.0.reset();
    }
}

struct SilentFactory;

impl ControllerFactory for SilentFactory {
    fn name(&self) -> &str {
        "silent"
    }
    fn build(&self, t: &TrialContext<'_>) -> Box<dyn Controller + Send> {
        Box::new(Silent(SameAsUtDua.build(t)))
    }
}

fn runs<'a>(all: &'a [BenchRun], controller: &str) -> Vec<&'a BenchRun> {
    all.iter()
        .filter(|r| r.place.controller == controller)
        .collect()
}

#[test]
fn a_registered_controller_runs_the_bench_on_the_builtins_trials() {
    let custom = CustomControllers::new()
        .with(SilentFactory)
        .unwrap()
        .with(SameAsUtDua)
        .unwrap();
    let bench = prepare_with(
        &Scenario::default(),
        &[ControllerKind::UtDua],
        &custom,
        1,
        Some(2),
    )
    .unwrap()
    .run(&|_, _| {})
    .unwrap();
    // Columns: the built-ins as given, then the registered names sorted.
    assert_eq!(bench.controllers, ["ut-dua", "same-as-ut-dua", "silent"]);
    let builtin = runs(&bench.runs, "ut-dua");
    let same = runs(&bench.runs, "same-as-ut-dua");
    let silent = runs(&bench.runs, "silent");
    assert_eq!(builtin.len(), 19);
    assert_eq!(same.len(), 19);
    let mut compared = 0;
    for ((b, s), q) in builtin.iter().zip(&same).zip(&silent) {
        assert_eq!((b.place.row, b.place.level), (s.place.row, s.place.level));
        if b.place.row == "resets" || b.place.row == "storm" {
            // A reset fault redraws UT-DUA's estimate (its `resets` counter
            // rises) and does not reach a registered controller.
            assert!(b.flags.split('+').any(|f| f == "resets"), "{b:?}");
            assert!(!s.flags.split('+').any(|f| f == "resets"), "{s:?}");
            continue;
        }
        // Same robot, noise, reference and ẑ₀: the same run, measured the
        // same, flags included (the counters are UT-DUA's own).
        assert_eq!(b.diverged, s.diverged, "{b:?}");
        assert_eq!(b.peak_error.to_bits(), s.peak_error.to_bits(), "{b:?}");
        assert_eq!(b.recovery, s.recovery, "{b:?}");
        assert_eq!(b.flags, s.flags, "{b:?}");
        assert_eq!(b.plant_changes, s.plant_changes, "{b:?}");
        // The silent one drives the same torques (its peak errors equal)
        // and reports no counter: it is never flagged.
        assert_eq!(b.peak_error.to_bits(), q.peak_error.to_bits(), "{b:?}");
        assert!(!q.flagged, "{q:?}");
        compared += 1;
    }
    assert_eq!(compared, 15);
    // UT-DUA raises a flag somewhere the silent copy cannot.
    assert!(builtin.iter().any(|r| r.flagged));
    let cell = bench
        .cell("spike", Level::Moderate, "silent")
        .expect("the silent controller's spike cell");
    assert_eq!(cell.flagged, 0);
    let md = bench.table_markdown();
    assert!(
        md.contains("| fault | level | UT-DUA | same-as-ut-dua | silent |"),
        "{md}"
    );
}

#[test]
fn the_bench_takes_the_baselines_and_refuses_what_learns_nothing() {
    let refused = |kinds: &[ControllerKind]| match prepare(&Scenario::default(), kinds, 1, None) {
        Err(StudyError::Config(c)) => (c.key, c.value, c.allowed),
        other => panic!("{kinds:?}: {other:?}"),
    };
    let (key, value, allowed) = refused(&[ControllerKind::Ntna]);
    assert_eq!((key.as_str(), value.as_str()), ("controllers", "ntna"));
    assert!(allowed.contains("pi, ce-rls"), "{allowed}");
    let (_, value, allowed) = refused(&[ControllerKind::Pi, ControllerKind::Pi]);
    assert_eq!(
        (value.as_str(), allowed.as_str()),
        ("pi", "each controller once")
    );
    let (_, value, _) = refused(&[]);
    assert_eq!(value, "[]");
    let bench = prepare(
        &Scenario::default(),
        &[ControllerKind::Pi, ControllerKind::CeRls],
        1,
        Some(2),
    )
    .unwrap()
    .run(&|_, _| {})
    .unwrap();
    assert_eq!(bench.controllers, ["pi", "ce-rls"]);
    // A reset fault sends CE-RLS back to its prior (its `resets` counter
    // records it); PI has nothing to reset.
    let resets = |c: &str| {
        bench
            .runs
            .iter()
            .filter(|r| r.place.controller == c && r.place.row == "resets")
            .all(|r| r.flags.split('+').any(|f| f == "resets"))
    };
    assert!(resets("ce-rls"));
    assert!(!resets("pi"));
}
