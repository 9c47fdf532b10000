//! Unit tests of the calibration: the loss's parts, the refusals, and a fit
//! whose minimiser is known.

use super::*;

/// An 8 s calibrated reading (the robot at the reference's speed).
fn base() -> Scenario {
    Scenario::default()
        .with_values([
            ("trajectory.duration", toml::Value::Float(8.0)),
            ("trajectory.v0", toml::Value::Float(2.0)),
            (
                "simulation.initial_speed",
                toml::Value::String("reference".into()),
            ),
        ])
        .unwrap()
}

fn file(text: &str) -> CalibrationFile {
    toml::from_str(text).unwrap()
}

const TOY: &str = r#"
trials = 6
confirm_trials = 6
max_iterations = 30
claims_weight = 0.0
[[fit]]
key = "trajectory.v0"
bounds = [0.0, 2.0]
start = 0.0
[[target]]
statistic = "median"
controllers = ["ntna"]
value = 1.0
"#;

fn refused(text: &str) -> (String, String, String) {
    match Calibration::new(file(text), base()) {
        Err(StudyError::Config(c)) => (c.key, c.value, c.allowed),
        other => panic!("{text}: {other:?}"),
    }
}

#[test]
fn a_constraint_costs_nothing_inside_and_grows_with_the_distance_outside() {
    assert_eq!(constraint_penalty(1.0, [0.9, 1.2]), 0.0);
    assert_eq!(constraint_penalty(0.9, [0.9, 1.2]), 0.0);
    let w = 1.2 - 0.9;
    assert_eq!(
        constraint_penalty(1.5, [0.9, 1.2]),
        CONSTRAINT_PENALTY * (1.0 + (1.5 - 1.2) / w)
    );
    assert_eq!(
        constraint_penalty(0.6, [0.9, 1.2]),
        CONSTRAINT_PENALTY * (1.0 + (0.9 - 0.6) / w)
    );
    assert!(constraint_penalty(2.0, [0.9, 1.2]) > constraint_penalty(1.5, [0.9, 1.2]));
    assert_eq!(
        constraint_penalty(f64::NAN, [0.9, 1.2]),
        2.0 * CONSTRAINT_PENALTY
    );
}

#[test]
fn the_peak_speed_is_the_references_own() {
    // A line at 0.3 m/s: every instant at that speed.
    let line = Scenario::default()
        .with_values([
            ("trajectory.kind", toml::Value::String("line".into())),
            ("trajectory.speed", toml::Value::Float(0.3)),
        ])
        .unwrap()
        .build()
        .unwrap();
    assert_eq!(peak_speed(&line), 0.3);
    // The demanding trajectory started at 2 m/s: its speed at t = 0.
    let plan = base().build().unwrap();
    assert_eq!(peak_speed(&plan), plan.trajectory.sample(0.0).v.abs());
    assert!(peak_speed(&plan) >= 2.0 - 1e-12);
}

#[test]
fn the_loss_is_its_parts() {
    let mut text = TOY.replace(
        "claims_weight = 0.0",
        "claims_weight = 0.5\nranks_weight = 0.25",
    );
    text.push_str("[[constraint]]\nquantity = \"reference-peak-speed\"\nbounds = [0.9, 1.2]\n");
    let cal = Calibration::new(file(&text), base()).unwrap();
    let (plan, a) = cal.run_at(&[2.0], 6, 0, Some(1)).unwrap();
    let e = cal.judge(&plan, &a, 0, &[2.0]);
    let ntna = Statistic::Median.of(&a, ControllerKind::Ntna).unwrap();
    assert_eq!(e.statistics_loss, (ntna.ln() - 1.0_f64.ln()).powi(2));
    assert_eq!(e.medians[6], ntna);
    assert!(e.peak_speed >= 2.0 - 1e-12);
    let expected = e.statistics_loss
        + 0.5 * (6 - e.claims_in_direction) as f64
        + 0.25 * e.rank_distance as f64
        + constraint_penalty(e.peak_speed, [0.9, 1.2]);
    assert_eq!(e.loss, expected);
    assert!(constraint_penalty(e.peak_speed, [0.9, 1.2]) > CONSTRAINT_PENALTY);
}

#[test]
fn the_fit_finds_a_minimiser_it_is_given() {
    // The target is NTNA's median at v0 = 1.5 on the fit's own trials:
    // the loss is 0 there, and the fit from v0 = 0 must find it.
    let probe = Calibration::new(file(TOY), base()).unwrap();
    let (_, a) = probe.run_at(&[1.5], 6, 0, Some(2)).unwrap();
    let target = Statistic::Median.of(&a, ControllerKind::Ntna).unwrap();
    let text = TOY.replace("value = 1.0", &format!("value = {target}"));
    let cal = Calibration::new(file(&text), base()).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let o = run(&cal, dir.path(), false, Some(2), &|_, _| {}).unwrap();
    assert_eq!(o.evaluations.first().unwrap().values, vec![0.0]);
    assert!(o.best.loss < 1e-3, "{:?}", o.best);
    assert!((o.best.values[0] - 1.5).abs() < 0.05, "{:?}", o.best);
    // The fitted scenario is the base with that value.
    assert_eq!(o.scenario.trajectory.v0, o.best.values[0]);
    // The confirmation runs the same point on other trials.
    assert_eq!(o.confirmation.values, o.best.values);
    assert_ne!(o.confirmation.medians, o.best.medians);
    for f in [
        "evaluations.csv",
        "calibrated.toml",
        "fit.json",
        "report.md",
    ] {
        assert!(dir.path().join(f).is_file(), "{f}");
    }
    assert!(!dir.path().join(PARTIAL).exists());
}

#[test]
fn a_bad_file_is_refused_by_key() {
    let cases: [(&str, &str, &str, &str); 14] = [
        (
            "key = \"trajectory.v0\"",
            "key = \"controller.period\"",
            "fit.key",
            "not in `fixed`",
        ),
        (
            "key = \"trajectory.v0\"",
            "key = \"trajectory.nope\"",
            "fit.key",
            "known scenario key",
        ),
        (
            "key = \"trajectory.v0\"",
            "key = \"trajectory.kind\"",
            "fit.key",
            "holding a number",
        ),
        (
            "key = \"trajectory.v0\"",
            "key = \"simulation.seed\"",
            "fit.key",
            "seed and trials",
        ),
        (
            "bounds = [0.0, 2.0]",
            "bounds = [2.0, 1.0]",
            "fit.trajectory.v0.bounds",
            "lo < hi",
        ),
        (
            "bounds = [0.0, 2.0]",
            "bounds = [0.0, nan]",
            "fit.trajectory.v0.bounds",
            "finite",
        ),
        (
            "bounds = [0.0, 2.0]",
            "bounds = [-1.0, 2.0]",
            "fit.trajectory.v0.bounds",
            "trajectory.v0",
        ),
        (
            "start = 0.0",
            "start = 3.0",
            "fit.trajectory.v0.start",
            "in the bounds",
        ),
        (
            "max_iterations = 30",
            "max_iterations = 0",
            "max_iterations",
            "[1, 10000]",
        ),
        ("\ntrials = 6", "\ntrials = 1", "trials", "[2, 100000]"),
        (
            "controllers = [\"ntna\"]",
            "controllers = [\"pi\"]",
            "target.controllers",
            "the paper's eight",
        ),
        (
            "controllers = [\"ntna\"]",
            "controllers = [\"ntna\", \"ptna\"]",
            "target.value",
            "exactly one controller",
        ),
        ("value = 1.0", "value = -1.0", "target.value", "> 0"),
        (
            "claims_weight = 0.0",
            "claims_weight = -1.0",
            "claims_weight",
            ">= 0",
        ),
    ];
    for (from, to, key, needle) in cases {
        assert!(TOY.contains(from), "{from}");
        let (k, _, allowed) = refused(&TOY.replace(from, to));
        assert_eq!(k, key, "{to}");
        assert!(allowed.contains(needle), "{to}: {allowed}");
    }
    let (k, v, _) = refused(&TOY.replace("\ntrials = 6", "\ntrials = 6\nconfirm_seed = 0"));
    assert_eq!((k.as_str(), v.as_str()), ("confirm_seed", "0"));
    let (k, _, _) = refused(&TOY.replace("\ntrials = 6", "\ntrials = 6\nfixed = [\"robot.nope\"]"));
    assert_eq!(k, "fixed");
    // With the stated settings unfixed, a stated key may be fitted.
    let ok = TOY
        .replace("\ntrials = 6", "\ntrials = 6\nfixed = []")
        .replace("key = \"trajectory.v0\"", "key = \"controller.period\"")
        .replace("bounds = [0.0, 2.0]\nstart = 0.0", "bounds = [0.01, 0.1]");
    assert!(Calibration::new(file(&ok), base()).is_ok());
    // No target and no weight: nothing to fit to.
    let none =
        "trials = 6\nclaims_weight = 0.0\n[[fit]]\nkey = \"trajectory.v0\"\nbounds = [0.0, 2.0]\n";
    assert_eq!(refused(none).0, "target");
    // PTNA's variance (printed < 0.001) is left out of a default target.
    let var = Calibration::new(
        file("[[fit]]\nkey = \"trajectory.v0\"\nbounds = [0.0, 2.0]\n[[target]]\nstatistic = \"variance\"\n"),
        base(),
    )
    .unwrap();
    assert_eq!(var.terms.len(), 7);
    assert!(var
        .terms
        .iter()
        .all(|t| t.controller != ControllerKind::Ptna));
}

#[test]
fn every_calibration_file_of_examples_is_valid() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/calibrations");
    let mut n = 0;
    for e in std::fs::read_dir(&dir).unwrap() {
        let p = e.unwrap().path();
        let text = std::fs::read_to_string(&p).unwrap();
        // The calibration files hold [[fit]]; the others are their bases.
        if text.contains("[[fit]]") {
            Calibration::load(&p).unwrap_or_else(|e| panic!("{}: {e}", p.display()));
            n += 1;
        }
    }
    assert_eq!(
        n, 4,
        "toy, table-ii, table-ii-at-speed, table-ii-output-noise"
    );
}
