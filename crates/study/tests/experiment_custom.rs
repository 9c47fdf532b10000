//! Issue 29 in Section IV-B (`dualctl experiment`): registered custom
//! controllers and the baselines `pi`, `ce-rls` run in both tests beside
//! the test's own with common random numbers; the line test's reset does
//! not reach a custom controller; the seed journal refuses a resume with
//! other custom controllers; `experiment.baselines` is checked like
//! `montecarlo.baselines`.

use dualctl_core::math::ParamVec;
use dualctl_core::Controller;
use dualctl_sim::custom::{ControllerFactory, ControllerId, TrialContext};
use dualctl_sim::experiment::{line_reset_with, tracking_with, ExtraControllers};
use dualctl_sim::{AnyController, ControllerKind, CustomControllers};
use dualctl_study::experiment::{self, line_config, settings, tracking_config, RunOptions, Which};
use dualctl_study::{Plan, Scenario};
use std::path::Path;

fn plan(extra: &[(&str, toml::Value)]) -> Plan {
    let mut v = vec![
        ("experiment.duration", toml::Value::Float(2.0)),
        ("experiment.reset_time", toml::Value::Float(1.0)),
    ];
    v.extend(extra.iter().cloned());
    Scenario::default().with_values(v).unwrap().build().unwrap()
}

/// UT-DUA rebuilt from the experiment's context (the built-ins of
/// Section IV-B are built on the nominal robot) under another name.
struct Wrap(&'static str);

impl ControllerFactory for Wrap {
    fn name(&self) -> &str {
        self.0
    }
    fn build(&self, t: &TrialContext<'_>) -> Box<dyn Controller + Send> {
        assert_eq!(t.period, 0.005);
        assert_eq!(t.trial, t.seed);
        assert_eq!(t.z0.len(), 27);
        Box::new(
            AnyController::<5, 27>::build(
                ControllerKind::UtDua,
                t.settings,
                t.nominal,
                ParamVec::<27>::from_column_slice(t.z0),
            )
            .unwrap(),
        )
    }
}

fn debug<T: std::fmt::Debug + ?Sized>(v: &T) -> String {
    format!("{v:?}")
}

#[test]
fn a_wrapped_ut_dua_equals_ut_dua_in_tracking_and_is_not_reset_in_the_line_test() {
    let p = plan(&[]);
    let s = settings(&p).unwrap();
    let custom = CustomControllers::new().with(Wrap("my-ut-dua")).unwrap();
    let extra = ExtraControllers {
        baselines: &[],
        custom: &custom,
    };
    let t = tracking_with(&tracking_config(&p, s.clone()), &extra).unwrap();
    let ids: Vec<&str> = t.runs.iter().map(|r| r.kind.label()).collect();
    assert_eq!(ids, ["UT-DUA", "EKF-DUA", "NTNA", "my-ut-dua"]);
    let mine = t.run(ControllerId::custom("my-ut-dua").unwrap()).unwrap();
    let ut = t.run(ControllerKind::UtDua).unwrap();
    // Bit for bit (Debug prints every f64 exactly, NaN too).
    assert_eq!(debug(&mine.outcome), debug(&ut.outcome));
    assert_eq!(mine.summary.controller, "my-ut-dua");
    assert_eq!(
        mine.summary.peak_error.to_bits(),
        ut.summary.peak_error.to_bits()
    );
    assert_eq!(mine.summary.cost.to_bits(), ut.summary.cost.to_bits());

    // The line test: UT-DUA's estimate is reset at step 200, the custom
    // controller's is not: equal up to the reset, different after it.
    let cfg = line_config(&p, s);
    let k = cfg.reset_step();
    let l = line_reset_with(&cfg, &extra).unwrap();
    assert_eq!(l.runs.len(), 7);
    let mine = &l
        .run(ControllerId::custom("my-ut-dua").unwrap())
        .unwrap()
        .outcome
        .records;
    let ut = &l.run(ControllerKind::UtDua).unwrap().outcome.records;
    assert_eq!(debug(&mine[..k]), debug(&ut[..k]));
    assert_ne!(debug(&mine[k..]), debug(&ut[k..]));
    assert!(mine
        .iter()
        .all(|r| r.torque_requested.iter().all(|x| x.is_finite())));
}

#[test]
fn baselines_run_beside_the_tests_own_which_are_unchanged() {
    let base = plan(&[]);
    let with = plan(&[(
        "experiment.baselines",
        toml::Value::Array(vec!["ce-rls".into(), "pi".into()]),
    )]);
    assert_eq!(
        with.scenario.experiment.baselines,
        [ControllerKind::Pi, ControllerKind::CeRls]
    );
    let s = settings(&with).unwrap();
    let extra = ExtraControllers {
        baselines: &with.scenario.experiment.baselines,
        custom: &CustomControllers::new(),
    };
    let none = ExtraControllers::none();
    let t = tracking_with(&tracking_config(&with, s.clone()), &extra).unwrap();
    let t0 = tracking_with(&tracking_config(&base, settings(&base).unwrap()), &none).unwrap();
    let labels: Vec<&str> = t.runs.iter().map(|r| r.kind.label()).collect();
    assert_eq!(labels, ["UT-DUA", "EKF-DUA", "NTNA", "PI", "CE-RLS"]);
    assert_eq!(debug(&t.runs[..3]), debug(&t0.runs));
    for r in &t.runs[3..] {
        assert!(!r.summary.diverged && r.summary.cost.is_finite(), "{r:?}");
    }
    let l = line_reset_with(&line_config(&with, s), &extra).unwrap();
    let labels: Vec<&str> = l.runs.iter().map(|r| r.kind.label()).collect();
    assert_eq!(
        labels,
        ["EKF-HCE", "EKF-CAU", "EKF-DUA", "UT-HCE", "UT-CAU", "UT-DUA", "PI", "CE-RLS"]
    );
    // A paper kind among the baselines is refused by the simulator too.
    let bad = ExtraControllers {
        baselines: &[ControllerKind::Ntna],
        custom: &CustomControllers::new(),
    };
    let e = tracking_with(&tracking_config(&base, settings(&base).unwrap()), &bad).unwrap_err();
    assert!(e.to_string().contains("experiment.baselines"), "{e}");
}

#[test]
fn bad_baselines_are_refused_naming_the_key() {
    use toml::Value;
    let list = |v: &[&str]| Value::Array(v.iter().map(|&s| Value::from(s)).collect());
    for (value, needle) in [
        (list(&["ut-dua"]), "experiment.baselines = ut-dua"),
        (list(&["pi", "pi"]), "experiment.baselines = pi"),
        (list(&["pid"]), "pid"),
        (Value::Integer(3), "experiment.baselines = 3"),
        (Value::from("pi"), "experiment.baselines"),
        (
            Value::Array(vec![Value::Integer(1)]),
            "experiment.baselines",
        ),
    ] {
        let e = Scenario::default()
            .with_values([("experiment.baselines", value.clone())])
            .and_then(|s| s.validate().map(|()| s))
            .unwrap_err();
        assert_eq!(e.key, "experiment.baselines", "{value}: {e}");
        assert!(e.to_string().contains(needle), "{value}: {e}");
    }
    let ok = Scenario::from_toml("[experiment]\nbaselines = [\"pi\", \"ce-rls\"]\n").unwrap();
    ok.validate().unwrap();
    // The default writes no key: today's settings are unchanged.
    let doc = toml::Value::try_from(Scenario::default()).unwrap();
    assert!(doc["experiment"].get("baselines").is_none(), "{doc}");
}

fn read(p: &Path) -> String {
    std::fs::read_to_string(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

#[test]
fn the_files_hold_them_and_a_resume_with_other_custom_controllers_is_refused() {
    let p = plan(&[
        ("experiment.seeds", toml::Value::Integer(2)),
        (
            "experiment.baselines",
            toml::Value::Array(vec!["pi".into()]),
        ),
    ]);
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let a = CustomControllers::new().with(Wrap("mine")).unwrap();
    // Keep the journal as it was after the first seed: an interrupted run.
    let saved = d.join("saved.partial.csv");
    let keep = |_: &str, done: u64, _: u64| {
        if done == 1 {
            std::fs::copy(d.join(experiment::SEED_JOURNAL), &saved).unwrap();
        }
    };
    experiment::run_with(
        Which::Tracking,
        &p,
        d,
        &RunOptions {
            resume: false,
            progress: &keep,
            custom: &a,
        },
    )
    .unwrap();
    assert_eq!(
        read(&d.join("timeseries-mine.csv")),
        read(&d.join("timeseries-ut-dua.csv"))
    );
    assert!(d.join("timeseries-pi.csv").exists());
    let seeds = read(&d.join("seeds.csv"));
    for seed in [0, 1] {
        let row = |name: &str| {
            seeds
                .lines()
                .find(|l| l.starts_with(&format!("{seed},{name},")))
                .unwrap_or_else(|| panic!("{name} of seed {seed} in {seeds}"))
                .split_once(&format!("{name},"))
                .unwrap()
                .1
                .to_string()
        };
        assert_eq!(row("mine"), row("UT-DUA"));
        row("PI");
    }
    let j: serde_json::Value = serde_json::from_str(&read(&d.join("summary.json"))).unwrap();
    assert_eq!(j["custom_controllers"], serde_json::json!(["mine"]));
    let names: Vec<&str> = j["summaries"]
        .as_array()
        .unwrap()
        .iter()
        .map(|s| s["controller"].as_str().unwrap())
        .collect();
    assert_eq!(names, ["UT-DUA", "EKF-DUA", "NTNA", "PI", "mine"]);
    assert_eq!(j["seeds"]["medians"].as_array().unwrap().len(), 5);
    assert!(read(&d.join("report.md")).contains("mine"));

    // Resuming the interrupted run with another custom controller (the
    // same count of rows) is refused; with the same one it finishes.
    let b = CustomControllers::new().with(Wrap("yours")).unwrap();
    for (custom, refused) in [(&b, true), (&CustomControllers::new(), true), (&a, false)] {
        std::fs::copy(&saved, d.join(experiment::SEED_JOURNAL)).unwrap();
        let r = experiment::run_with(
            Which::Tracking,
            &p,
            d,
            &RunOptions {
                resume: true,
                custom,
                ..RunOptions::default()
            },
        );
        assert_eq!(r.is_err(), refused, "{custom:?}: {r:?}");
        if refused {
            let e = r.unwrap_err().to_string();
            assert!(e.contains("seeds.partial.csv"), "{e}");
        }
    }
    assert_eq!(read(&d.join("seeds.csv")), seeds);
}

/// Zero torque, then NaN from step 50.
struct NanAt50;

struct NanCtl(usize);

impl Controller for NanCtl {
    fn step(&mut self, _: &dualctl_core::StepInput) -> dualctl_core::StepOutput {
        self.0 += 1;
        let v = if self.0 > 50 { f64::NAN } else { 0.0 };
        dualctl_core::StepOutput {
            torque: dualctl_core::math::Wheels::new(v, 0.0),
            nu_command: dualctl_core::math::Wheels::zeros(),
            diagnostics: dualctl_core::StepDiagnostics::not_adaptive(),
        }
    }
    fn reset(&mut self) {
        self.0 = 0;
    }
}

impl ControllerFactory for NanAt50 {
    fn name(&self) -> &str {
        "nan-at-50"
    }
    fn build(&self, _: &TrialContext<'_>) -> Box<dyn Controller + Send> {
        Box::new(NanCtl(0))
    }
}

/// The realistic plant delivers a NaN request as zero torque; a custom
/// controller's NaN still ends its run as diverged, at that instant.
#[test]
fn a_non_finite_torque_ends_a_custom_run_as_diverged() {
    let p = plan(&[]);
    let s = settings(&p).unwrap();
    let custom = CustomControllers::new().with(NanAt50).unwrap();
    let extra = ExtraControllers {
        baselines: &[],
        custom: &custom,
    };
    for r in [
        tracking_with(&tracking_config(&p, s.clone()), &extra).unwrap(),
        line_reset_with(&line_config(&p, s.clone()), &extra).unwrap(),
    ] {
        let run = r.run(ControllerId::custom("nan-at-50").unwrap()).unwrap();
        let o = &run.outcome;
        assert!(o.diverged && run.summary.diverged, "{}", r.name);
        assert_eq!(o.records.len(), 51);
        assert_eq!(o.diverged_at, Some(o.records[50].t));
        assert!(o.cost.is_infinite() && o.partial_cost.is_finite());
        assert!(run.summary.cost.is_infinite() && run.summary.is_lost());
        // The built-ins are not affected.
        assert!(r
            .runs
            .iter()
            .filter(|x| x.kind.builtin().is_some())
            .all(|x| !x.summary.diverged));
    }
}
