//! The provenance JSON files of the study crate (issue 11: typed,
//! `Serialize` structs in place of `json!` blocks) have their documented
//! keys: `stats.json` and `montecarlo.json` of a Monte Carlo study, the
//! `summary.json` files of `experiment all`, `sweep.json`, and the robot
//! object of `RobotJson`. Small settings throughout (short runs, 3 trials).

use dualctl_study::design::sweep::{self, Sweep};
use dualctl_study::design::StudyOptions;
use dualctl_study::experiment::{self, Which};
use dualctl_study::journal::Existing;
use dualctl_study::output::RobotJson;
use dualctl_study::{montecarlo, Plan, Refusal, Scenario, StudyError};
use serde_json::Value;
use std::path::Path;

fn read(path: &Path) -> Value {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{path:?}: {e}"));
    serde_json::from_str(&text).unwrap_or_else(|e| panic!("{path:?}: {e}"))
}

fn keys(v: &Value) -> Vec<&str> {
    v.as_object()
        .unwrap_or_else(|| panic!("not an object: {v}"))
        .keys()
        .map(String::as_str)
        .collect()
}

/// Asserts that `v` is an object with exactly the keys `expected` (any order).
fn has_keys(v: &Value, expected: &[&str]) {
    let mut got = keys(v);
    got.sort_unstable();
    let mut want = expected.to_vec();
    want.sort_unstable();
    assert_eq!(got, want, "keys of {v}");
}

const ROBOT_KEYS: [&str; 9] = ["r", "b", "d", "m_c", "m_w", "I_c", "I_w", "I_m", "friction"];

fn check_robot(v: &Value) {
    has_keys(v, &ROBOT_KEYS);
    for k in &ROBOT_KEYS[..8] {
        assert!(v[k].is_f64(), "{k} in {v}");
    }
    assert_eq!(v["friction"].as_array().map(Vec::len), Some(2), "{v}");
}

/// A short line-trajectory plan.
fn short_plan() -> Plan {
    let mut s = Scenario::default();
    s.trajectory.kind = dualctl_sim::TrajectoryKind::Line;
    s.trajectory.duration = 3.0;
    s.montecarlo.trials = 3;
    s.experiment.seeds = 2;
    s.experiment.duration = 4.0;
    s.experiment.reset_time = 2.0;
    s.build().expect("valid scenario")
}

#[test]
fn robot_json_is_the_params_and_the_friction() {
    let robot = dualctl_core::Robot::nominal();
    let v = serde_json::to_value(RobotJson::from(&robot)).unwrap();
    check_robot(&v);
    assert_eq!(v["r"], robot.params.r);
    assert_eq!(v["I_m"], robot.params.I_m);
    assert_eq!(v["friction"][0], robot.friction.right);
    assert_eq!(v["friction"][1], robot.friction.left);
}

#[test]
fn montecarlo_stats_and_identity() {
    let plan = short_plan();
    let dir = tempfile::tempdir().unwrap();
    montecarlo::run(&plan, dir.path(), Existing::Refuse, Some(1), &|_, _| {}).unwrap();

    let stats = read(&dir.path().join("stats.json"));
    has_keys(
        &stats,
        &[
            "controllers",
            "levene",
            "welch",
            "brown_forsythe",
            "kruskal_wallis",
            "games_howell",
            "claims",
            "conventions",
        ],
    );
    let controllers = stats["controllers"].as_array().unwrap();
    assert_eq!(controllers.len(), 8);
    let labels: Vec<&str> = controllers
        .iter()
        .map(|c| c["name"].as_str().unwrap())
        .collect();
    let want: Vec<&str> = dualctl_sim::ControllerKind::PAPER
        .iter()
        .map(|k| k.label())
        .collect();
    assert_eq!(labels, want);
    for c in controllers {
        has_keys(
            c,
            &[
                "name",
                "n",
                "median",
                "iqr",
                "mean",
                "variance",
                "log_mean",
                "log_sd",
                "log_skewness",
                "log_kurtosis",
                "rank",
                "median_rank",
                "n_diverged",
            ],
        );
        assert_eq!(c["n"], 3);
        assert_eq!(c["n_diverged"], 0);
    }
    for t in ["levene", "welch", "brown_forsythe"] {
        has_keys(&stats[t], &["statistic", "df1", "df2", "p"]);
    }
    assert!(stats["levene"]["p"].is_number() || stats["levene"]["p"].is_null());
    has_keys(&stats["kruskal_wallis"], &["statistic", "df", "p"]);
    let gh = stats["games_howell"].as_array().unwrap();
    assert_eq!(gh.len(), 15);
    for p in gh {
        has_keys(p, &["a", "b", "mean_diff", "se", "t", "df", "p"]);
        assert!(want.contains(&p["a"].as_str().unwrap()), "{p}");
        assert!(want.contains(&p["b"].as_str().unwrap()), "{p}");
    }
    let claims = stats["claims"].as_array().unwrap();
    assert_eq!(claims.len(), 6);
    for c in claims {
        has_keys(c, &["claim", "holds", "detail"]);
        assert!(c["holds"].is_boolean());
    }
    has_keys(
        &stats["conventions"],
        &["quantiles", "log", "levene", "tests_on"],
    );
    assert_eq!(
        stats["conventions"]["quantiles"],
        "SPSS HAVERAGE (R type 6)"
    );

    let meta = read(&dir.path().join("montecarlo.json"));
    has_keys(
        &meta,
        &[
            "command",
            "trials",
            "seed",
            "trajectory",
            "duration",
            "period",
            "noise_std",
            "noise_mode",
            "neurons",
            "scenario",
        ],
    );
    assert_eq!(meta["command"], "montecarlo");
    assert_eq!(meta["trials"], 3);
    assert_eq!(meta["trajectory"], "line");
    assert_eq!(meta["duration"], 3.0);
    assert_eq!(meta["noise_mode"], plan.sim().noise_mode.name());
    assert_eq!(
        meta["scenario"],
        serde_json::to_value(&plan.scenario).unwrap()
    );
    // The identity is the canonical (sorted-key) text, and a resume accepts it.
    let text = std::fs::read_to_string(dir.path().join("montecarlo.json")).unwrap();
    let fp = montecarlo::fingerprint(&plan).unwrap();
    assert_eq!(text.trim(), serde_json::to_string_pretty(&fp).unwrap());
    montecarlo::run(&plan, dir.path(), Existing::Resume, Some(1), &|_, _| {}).unwrap();
}

fn check_experiment(j: &Value, test: &str) {
    let mut want = vec![
        "dualctl_version",
        "command",
        "seed",
        "controller_settings",
        "plant",
        "steady_window",
        "summaries",
        "seeds",
        test,
    ];
    want.sort_unstable();
    has_keys(j, &want);
    assert_eq!(j["dualctl_version"], env!("CARGO_PKG_VERSION"));
    let cs = &j["controller_settings"];
    has_keys(
        cs,
        &[
            "period",
            "neurons",
            "ukf",
            "estimator",
            "Q1",
            "Q2",
            "k_d",
            "kinematic_gains",
            "z0_variance",
            "applied_torque_report",
            "safety",
            "nominal_robot (computed torque, labelled NTNA)",
        ],
    );
    assert_eq!(cs["neurons"], 5);
    has_keys(&cs["ukf"], &["alpha", "beta", "kappa"]);
    has_keys(&cs["estimator"], &["P0", "Q_rho", "R_eps"]);
    has_keys(&cs["kinematic_gains"], &["k1", "k2", "k3"]);
    assert!(cs["applied_torque_report"].is_string());
    assert!(cs["safety"] == "robust" || cs["safety"] == "paper", "{cs}");
    check_robot(&cs["nominal_robot (computed torque, labelled NTNA)"]);
    let p = &j["plant"];
    has_keys(
        p,
        &[
            "effects",
            "drive_train",
            "torque_limit",
            "no_load_wheel_speed",
            "lag_time_constant",
            "inner_rate",
            "coulomb",
            "coulomb_smoothing",
            "encoder_mode",
            "encoder_counts_per_wheel_rev",
            "speed_quantum",
            "speed_noise_std",
            "mismatch",
            "nominal_robot",
            "true_robot",
        ],
    );
    assert_eq!(p["encoder_mode"], "x4");
    assert_eq!(p["coulomb"].as_array().map(Vec::len), Some(2));
    check_robot(&p["nominal_robot"]);
    check_robot(&p["true_robot"]);
    assert!(!j["summaries"].as_array().unwrap().is_empty());
    let seeds = &j["seeds"];
    has_keys(seeds, &["seeds", "lost_error", "medians", "file"]);
    assert_eq!(seeds["seeds"].as_array().map(Vec::len), Some(2));
    assert_eq!(seeds["file"], "seeds.csv");
}

#[test]
fn experiment_summaries() {
    let plan = short_plan();
    let dir = tempfile::tempdir().unwrap();
    experiment::run(Which::All, &plan, dir.path()).unwrap();

    let tracking = read(&dir.path().join("tracking/summary.json"));
    check_experiment(&tracking, "tracking");
    assert_eq!(tracking["command"], "experiment tracking");
    let t = &tracking["tracking"];
    has_keys(t, &["trajectory", "initial_error"]);
    has_keys(
        &t["trajectory"],
        &[
            "kind",
            "v0",
            "v_max",
            "ramp",
            "speed_period",
            "kappa_max",
            "curvature_period",
            "duration",
        ],
    );
    assert_eq!(t["trajectory"]["duration"], 4.0);
    assert_eq!(t["initial_error"].as_array().map(Vec::len), Some(3));

    let line = read(&dir.path().join("line-reset/summary.json"));
    check_experiment(&line, "line_reset");
    let l = &line["line_reset"];
    has_keys(
        l,
        &[
            "trajectory",
            "reset_time",
            "reset_step",
            "reset_variance",
            "reset_estimate",
            "reset_covariance",
            "initial_error",
        ],
    );
    has_keys(&l["trajectory"], &["kind", "speed", "duration"]);
    assert_eq!(l["trajectory"]["kind"], "line along x");
    assert_eq!(l["reset_time"], 2.0);
    assert!(l["reset_step"].is_u64());
    assert!(l["reset_estimate"].is_array() || l["reset_estimate"].is_null());

    let all = read(&dir.path().join("summary.json"));
    has_keys(&all, &["tracking", "line_reset"]);
    assert_eq!(all["tracking"], tracking);
    assert_eq!(all["line_reset"], line);
}

#[test]
fn sweep_identity() {
    let plan = short_plan();
    let dir = tempfile::tempdir().unwrap();
    let sw = Sweep::Q3 {
        from: -1.0,
        to: 0.0,
        points: 2,
    };
    let mut options = StudyOptions {
        threads: Some(1),
        resume: false,
        force: false,
    };
    sweep::run(&sw, &plan.scenario, 3, &options, dir.path(), &|_, _| {}).unwrap();
    // A sweep is a predefined study: study.json names its factor and points.
    let meta = read(&dir.path().join("study.json"));
    has_keys(&meta, &["command", "file", "base", "points"]);
    assert_eq!(meta["command"], "study");
    assert_eq!(meta["file"]["trials"], 3);
    assert_eq!(meta["file"]["factor"][0]["key"], "controller.q3_ratio");
    assert_eq!(
        meta["file"]["factor"][0]["levels"],
        serde_json::json!([-1.0, 0.0])
    );
    // The same sweep resumes; a different one is refused.
    options.resume = true;
    sweep::run(&sw, &plan.scenario, 3, &options, dir.path(), &|_, _| {}).unwrap();
    let err = sweep::run(&sw, &plan.scenario, 4, &options, dir.path(), &|_, _| {}).unwrap_err();
    assert!(
        matches!(
            err,
            StudyError::Refused {
                kind: Refusal::SettingDiffers { ref key, ref journal, ref this_run },
                ..
            } if key == "trials" && journal == "3" && this_run == "4"
        ),
        "{err}"
    );
}
