//! Bring your own controller (issue 29): a controller registered from
//! outside runs in the Monte Carlo study beside the eight with common
//! random numbers, and reaches `costs.csv`, Table II, the figures and
//! `report.md` as an extra row.

use dualctl_core::math::ParamVec;
use dualctl_core::{Controller, StepInput, StepOutput};
use dualctl_sim::custom::{ControllerFactory, TrialContext};
use dualctl_sim::montecarlo::CostRow;
use dualctl_sim::{AnyController, ControllerKind, CustomControllers};
use dualctl_study::journal::Existing;
use dualctl_study::montecarlo::{run, run_rows, run_rows_with, run_with, MonteCarloRun};
use dualctl_study::{Plan, Scenario};
use std::sync::atomic::AtomicBool;
use std::sync::Arc;

fn plan(trials: i64) -> Plan {
    Scenario::default()
        .with_values([
            ("montecarlo.trials", toml::Value::Integer(trials)),
            ("trajectory.duration", toml::Value::Float(3.0)),
        ])
        .unwrap()
        .build()
        .unwrap()
}

/// UT-DUA rebuilt from the trial's context by dualctl's own controller.
struct Delegate;

impl ControllerFactory for Delegate {
    fn name(&self) -> &str {
        "my-ut-dua"
    }
    fn build(&self, t: &TrialContext<'_>) -> Box<dyn Controller + Send> {
        assert_eq!(t.settings.neurons, 5);
        assert_eq!(t.period, t.settings.period);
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

/// NTNA whose torque is NaN from the sixth step.
struct NanAfter(u32, Box<dyn Controller + Send>);

fn nan_after(t: &TrialContext<'_>) -> NanAfter {
    let ntna = AnyController::<5, 27>::build(
        ControllerKind::Ntna,
        t.settings,
        t.robot,
        ParamVec::<27>::from_column_slice(t.z0),
    )
    .unwrap();
    NanAfter(0, Box::new(ntna))
}

struct NanFactory;

impl Controller for NanAfter {
    fn step(&mut self, input: &StepInput) -> StepOutput {
        self.0 += 1;
        let mut out = self.1.step(input);
        if self.0 > 5 {
            out.torque = dualctl_core::math::Wheels::new(f64::NAN, 0.0);
        }
        out
    }
    fn reset(&mut self) {
        self.0 = 0;
        self.1.reset();
    }
}

impl ControllerFactory for NanFactory {
    fn name(&self) -> &str {
        "nan"
    }
    fn build(&self, t: &TrialContext<'_>) -> Box<dyn Controller + Send> {
        Box::new(nan_after(t))
    }
}

fn custom() -> CustomControllers {
    CustomControllers::new()
        .with(Delegate)
        .unwrap()
        .with(NanFactory)
        .unwrap()
}

fn of<'a>(rows: &'a [CostRow], label: &str) -> Vec<&'a CostRow> {
    rows.iter()
        .filter(|r| r.controller.label() == label)
        .collect()
}

/// The delegating controller's costs equal UT-DUA's bit for bit (the same
/// robot, noise, reference and ẑ₀: common random numbers); the eight's
/// rows are those of the study without registered controllers; a NaN
/// torque is a divergence.
#[test]
fn a_delegate_equals_the_builtin_and_nan_diverges() {
    let p = plan(3);
    let cancel = AtomicBool::new(false);
    let plain = run_rows(&p, Some(2), &cancel, &|_, _| {}).unwrap().unwrap();
    let rows = run_rows_with(&p, &custom(), Some(2), &cancel, &|_, _| {})
        .unwrap()
        .unwrap();
    assert_eq!(rows.len(), 3 * 10);
    let builtin: Vec<CostRow> = rows
        .iter()
        .filter(|r| r.controller.builtin().is_some())
        .copied()
        .collect();
    assert_eq!(builtin, plain);
    let ut = of(&rows, "UT-DUA");
    let mine = of(&rows, "my-ut-dua");
    assert_eq!(mine.len(), 3);
    for (a, b) in ut.iter().zip(&mine) {
        assert_eq!(a.cost.to_bits(), b.cost.to_bits());
        assert_eq!(a.max_torque.to_bits(), b.max_torque.to_bits());
        assert_eq!(a.params, b.params);
    }
    for r in of(&rows, "nan") {
        assert!(r.diverged && r.cost.is_infinite(), "{r:?}");
        assert!(r.diverged_at.unwrap() < 0.5, "{r:?}");
    }
    // Rows sort by trial, the eight first, then the names.
    let labels: Vec<&str> = rows[..10].iter().map(|r| r.controller.label()).collect();
    assert_eq!(&labels[8..], ["my-ut-dua", "nan"]);
}

/// The journaled run writes the custom rows into every output; its
/// Table II has them as extra rows without rank, the tests untouched; a
/// resume with other registered controllers is refused; a finished folder
/// resumes with them.
#[test]
fn the_outputs_carry_the_custom_rows() {
    let p = plan(4);
    let d = tempfile::tempdir().unwrap();
    let out = run_with(
        &p,
        &custom(),
        d.path(),
        Existing::Refuse,
        Some(2),
        &|_, _| {},
    )
    .unwrap();
    let plain_dir = tempfile::tempdir().unwrap();
    let plain = run(&p, plain_dir.path(), Existing::Refuse, Some(2), &|_, _| {}).unwrap();
    let names: Vec<&str> = out
        .analysis
        .controllers
        .iter()
        .map(|c| c.kind.label())
        .collect();
    assert_eq!(&names[8..], ["my-ut-dua", "nan"]);
    let (a, b) = (&out.analysis.controllers[5], &out.analysis.controllers[8]);
    assert_eq!(
        (a.median, a.mean, a.log_mean),
        (b.median, b.mean, b.log_mean)
    );
    assert_eq!(b.rank, None);
    assert_eq!(out.analysis.controllers[9].n_diverged, 4);
    // The tests on the six adaptive controllers are the plain study's.
    assert_eq!(
        format!("{:?}", out.analysis.tests),
        format!("{:?}", plain.analysis.tests)
    );
    assert_eq!(out.analysis.games_howell, plain.analysis.games_howell);
    let read = |f: &str| std::fs::read_to_string(d.path().join(f)).unwrap();
    let costs = read("costs.csv");
    assert!(costs.contains(",my-ut-dua,") && costs.contains(",nan,inf,"));
    let summary = read("summary.csv");
    assert!(
        summary
            .lines()
            .any(|l| l.starts_with("my-ut-dua,4,") && l.ends_with(",,,,,")),
        "{summary}"
    );
    let stats: serde_json::Value = serde_json::from_str(&read("stats.json")).unwrap();
    let c = stats["controllers"].as_array().unwrap();
    assert_eq!(c.len(), 10);
    assert_eq!(c[8]["name"], "my-ut-dua");
    assert!(c[8]["rank"].is_null());
    let report = read("report.md");
    assert!(
        report.contains("| my-ut-dua |") && report.contains("`my-ut-dua`, `nan`"),
        "{report}"
    );
    let meta: serde_json::Value = serde_json::from_str(&read("montecarlo.json")).unwrap();
    assert_eq!(
        meta["custom_controllers"],
        serde_json::json!(["my-ut-dua", "nan"])
    );
    // The plain study's files do not name any.
    assert!(
        !std::fs::read_to_string(plain_dir.path().join("montecarlo.json"))
            .unwrap()
            .contains("custom_controllers")
    );
    // A resume of the finished folder with the same controllers reads it back.
    let again = run_with(
        &p,
        &custom(),
        d.path(),
        Existing::Resume,
        Some(1),
        &|_, _| {},
    )
    .unwrap();
    assert_eq!(again.rows, out.rows);
    // With other ones (or none) it is refused.
    let e = MonteCarloRun::open(&p, d.path(), Existing::Resume, None).unwrap_err();
    assert!(e.to_string().contains("custom_controllers"), "{e}");
}

/// The shards of a study with a registered controller merge into the
/// whole study's outputs, byte for byte.
#[test]
fn shards_with_custom_rows_merge() {
    use dualctl_study::montecarlo::merge;
    use dualctl_study::montecarlo::shard::Shard;
    let p = plan(4);
    let c = CustomControllers::new().with(Delegate).unwrap();
    let whole = tempfile::tempdir().unwrap();
    run_with(&p, &c, whole.path(), Existing::Refuse, Some(1), &|_, _| {}).unwrap();
    let mut dirs = Vec::new();
    let keep: Vec<tempfile::TempDir> = (0..2).map(|_| tempfile::tempdir().unwrap()).collect();
    for (i, d) in keep.iter().enumerate() {
        let run = MonteCarloRun::open_with(
            &p,
            d.path(),
            Existing::Refuse,
            Some(Shard::new(i as u64, 2).unwrap()),
            &c,
        )
        .unwrap();
        run.run_missing(Some(1), &|_, _| {}).unwrap();
        run.finish(1).unwrap();
        dirs.push(d.path().to_path_buf());
    }
    let merged = merge::check(&dirs).unwrap();
    let out = tempfile::tempdir().unwrap();
    merged.write(out.path()).unwrap();
    for f in [
        "costs.csv",
        "stats.json",
        "summary.csv",
        "report.md",
        "montecarlo.json",
    ] {
        assert_eq!(
            std::fs::read(whole.path().join(f)).unwrap(),
            std::fs::read(out.path().join(f)).unwrap(),
            "{f}"
        );
    }
}

/// A name that clashes with a built-in, an empty one, one with a comma
/// and a second registration are refused in one line.
#[test]
fn bad_names_are_refused() {
    struct Named(&'static str);
    impl ControllerFactory for Named {
        fn name(&self) -> &str {
            self.0
        }
        fn build(&self, t: &TrialContext<'_>) -> Box<dyn Controller + Send> {
            Box::new(nan_after(t))
        }
    }
    for (n, why) in [
        ("UT-DUA", "built-in"),
        ("ptna", "built-in"),
        ("", "empty"),
        ("a,b", "comma"),
    ] {
        let e = CustomControllers::new()
            .with(Named(n))
            .unwrap_err()
            .to_string();
        assert!(e.contains(why) && !e.contains('\n'), "{e}");
    }
    let mut c = CustomControllers::new();
    c.register(Arc::new(Named("x"))).unwrap();
    for again in ["x", "X"] {
        let e = c.register(Arc::new(Named(again))).unwrap_err().to_string();
        assert_eq!(
            e,
            format!(
                "controller name \"{again}\": is registered twice (names are compared in any case)"
            )
        );
    }
}

/// docs/own-controller.md's Rust block is the example crate's code (which
/// CI builds and runs).
#[test]
fn the_docs_rust_recipe_is_the_example() {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let doc = std::fs::read_to_string(root.join("docs/own-controller.md")).unwrap();
    let block = doc
        .split("<!-- own-controller:rust -->\n```rust\n")
        .nth(1)
        .and_then(|b| b.split("```\n<!-- /own-controller:rust -->").next())
        .expect("the Rust block between its markers");
    let example =
        std::fs::read_to_string(root.join("examples/own-controller/src/main.rs")).unwrap();
    assert!(
        example.contains(block),
        "docs/own-controller.md's Rust block differs from examples/own-controller/src/main.rs"
    );
}

/// A what-if study runs a registered controller at every point: each
/// point's costs have its rows (equal to UT-DUA's for the delegate), and
/// `study.csv` its row; the rest is the built-ins' study.
#[test]
fn a_what_if_study_runs_it_at_every_point() {
    use dualctl_study::design::{run, run_with, Study, StudyOptions};
    let text = "trials = 2\n[[factor]]\nkey = \"trajectory.duration\"\nlevels = [2.0, 3.0]\n";
    let study = Study::from_text(std::path::Path::new("s.toml"), text).unwrap();
    let options = StudyOptions {
        threads: Some(2),
        resume: false,
        force: false,
    };
    let c = CustomControllers::new().with(Delegate).unwrap();
    let d = tempfile::tempdir().unwrap();
    let out = run_with(&study, &|_, _| c.clone(), d.path(), &options, &|_, _| {}).unwrap();
    let plain_dir = tempfile::tempdir().unwrap();
    let plain = run(&study, plain_dir.path(), &options, &|_, _| {}).unwrap();
    assert_eq!(out.points.len(), 2);
    for ((_, rows), (_, plain_rows)) in out.points.iter().zip(&plain.points) {
        let ut: Vec<u64> = of(rows, "UT-DUA")
            .iter()
            .map(|r| r.cost.to_bits())
            .collect();
        let mine: Vec<u64> = of(rows, "my-ut-dua")
            .iter()
            .map(|r| r.cost.to_bits())
            .collect();
        assert_eq!((ut.len(), &ut), (2, &mine));
        let builtin: Vec<CostRow> = rows
            .iter()
            .filter(|r| r.controller.builtin().is_some())
            .copied()
            .collect();
        assert_eq!(&builtin, plain_rows);
    }
    let csv = std::fs::read_to_string(d.path().join("study.csv")).unwrap();
    assert_eq!(
        csv.lines().filter(|l| l.contains(",my-ut-dua,")).count(),
        2,
        "{csv}"
    );
    // The finish of a front-end that ran the points itself reads them back.
    let again = dualctl_study::design::finish(&study, d.path()).unwrap();
    assert_eq!(again.points.len(), 2);
}

/// `compare` runs a registered controller beside the eight on the same
/// robot, noise, reference and ẑ₀: the delegate's run is UT-DUA's, its
/// time series and cost are written; Fig. 5 is the paper's.
#[test]
fn compare_runs_it_beside_the_eight() {
    use dualctl_study::compare::{run as compare, run_with, trial_scenario, DEFAULT_INITIAL_ERROR};
    let sc = Scenario::default()
        .with_values([("trajectory.duration", toml::Value::Float(3.0))])
        .unwrap();
    let plan = trial_scenario(&sc).unwrap().build().unwrap();
    let c = CustomControllers::new().with(Delegate).unwrap();
    let d = tempfile::tempdir().unwrap();
    let out = run_with(&plan, &c, DEFAULT_INITIAL_ERROR, None, d.path()).unwrap();
    let plain_dir = tempfile::tempdir().unwrap();
    let plain = compare(&plan, DEFAULT_INITIAL_ERROR, None, plain_dir.path()).unwrap();
    let ut = &out
        .results
        .iter()
        .find(|(k, _)| *k == ControllerKind::UtDua)
        .unwrap()
        .1;
    let (id, mine) = &out.custom_runs[0];
    assert_eq!(id.label(), "my-ut-dua");
    assert_eq!(mine.cost.to_bits(), ut.cost.to_bits());
    assert_eq!(mine.records.len(), ut.records.len());
    assert!(out.table_text().contains("my-ut-dua"));
    let read = |dir: &std::path::Path, f: &str| std::fs::read(dir.join(f)).unwrap();
    assert_eq!(
        read(d.path(), "timeseries-my-ut-dua.csv"),
        read(d.path(), "timeseries-ut-dua.csv")
    );
    assert_eq!(
        read(d.path(), "fig5.png"),
        read(plain_dir.path(), "fig5.png")
    );
    let run: serde_json::Value = serde_json::from_slice(&read(d.path(), "run.json")).unwrap();
    assert_eq!(run["costs"].as_array().unwrap().len(), 9);
    assert_eq!(run["costs"][8]["controller"], "my-ut-dua");
    assert_eq!(plain.custom_runs.len(), 0);
}

/// The journal of a study with a registered controller: a trial is whole
/// with its rows too (the eight alone are refused), and a resume keeps
/// the whole trials and runs the rest.
#[test]
fn the_journal_counts_the_custom_rows() {
    let p = plan(3);
    let c = CustomControllers::new().with(Delegate).unwrap();
    let d = tempfile::tempdir().unwrap();
    let run = MonteCarloRun::open_with(&p, d.path(), Existing::Refuse, None, &c).unwrap();
    let rows = run.study().run_trial(0).unwrap();
    assert_eq!(rows.len(), 9);
    let e = run.append(&rows[..8]).unwrap_err().to_string();
    assert!(e.contains("one row of each of the 9 controllers"), "{e}");
    run.append(&rows).unwrap();
    drop(run);
    let again = MonteCarloRun::open_with(&p, d.path(), Existing::Resume, None, &c).unwrap();
    assert_eq!(again.missing(), vec![1, 2]);
    again.run_missing(Some(1), &|_, _| {}).unwrap();
    let whole = tempfile::tempdir().unwrap();
    let out = run_with(&p, &c, whole.path(), Existing::Refuse, Some(2), &|_, _| {}).unwrap();
    let dualctl_study::montecarlo::Finished::Study(done) = again.finish(1).unwrap() else {
        panic!("a whole study")
    };
    assert_eq!(done.rows, out.rows);
}

/// A study's faults reach a registered controller as they reach the
/// eight (the delegate equals UT-DUA under a sensor freeze), except a
/// `reset` fault, which redraws only the built-ins' estimates.
#[test]
fn faults_reach_it_except_a_reset() {
    let with_faults = |faults: &[&str]| {
        Scenario::default()
            .with_values([
                ("montecarlo.trials", toml::Value::Integer(2)),
                ("trajectory.duration", toml::Value::Float(3.0)),
                (
                    "faults",
                    toml::Value::Array(
                        faults
                            .iter()
                            .map(|f| toml::Value::String((*f).into()))
                            .collect(),
                    ),
                ),
            ])
            .unwrap()
            .build()
            .unwrap()
    };
    let cancel = AtomicBool::new(false);
    let c = CustomControllers::new().with(Delegate).unwrap();
    let rows = |p: &Plan| {
        run_rows_with(p, &c, Some(1), &cancel, &|_, _| {})
            .unwrap()
            .unwrap()
    };
    let plain = rows(&plan(2));
    let frozen = rows(&with_faults(&["freeze@1,duration=30"]));
    let costs = |rows: &[CostRow], l: &str| -> Vec<u64> {
        of(rows, l).iter().map(|r| r.cost.to_bits()).collect()
    };
    assert_eq!(costs(&frozen, "my-ut-dua"), costs(&frozen, "UT-DUA"));
    assert_ne!(costs(&frozen, "my-ut-dua"), costs(&plain, "my-ut-dua"));
    let reset = rows(&with_faults(&["reset@1"]));
    assert_ne!(costs(&reset, "UT-DUA"), costs(&plain, "UT-DUA"));
    assert_eq!(costs(&reset, "my-ut-dua"), costs(&plain, "my-ut-dua"));
}
