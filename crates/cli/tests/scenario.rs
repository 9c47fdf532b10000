//! Scenario files, sweeps and `reproduce` from the command line.

use crate::support::{all_exist, dualctl, json, ok, refused, Scratch};

#[test]
fn default_scenario_round_trips_and_bad_files_are_located() {
    let t = Scratch::new();
    t.write("default.toml", &ok(&t.run("scenario default")));
    ok(&t.run("scenario check default.toml"));
    let check = |text: &str, needles: &[&str]| {
        t.write("bad.toml", text);
        refused(&t.run("scenario check bad.toml"), needles);
    };
    // A value out of range: file, line, column, key and range.
    check(
        "[robot]\nload_mass = 2.0\n\n[controller]\nperiod = 0.05\n  k_d = 1.5\n",
        &["bad.toml:6:3:", "controller.k_d", "(-1, 1)"],
    );
    // An unknown key.
    check(
        "[trajectory]\nkind = \"line\"\nsped = 0.2\n",
        &["bad.toml:3:1:", "sped", "did you mean `speed`?"],
    );
    // A syntax error.
    check("[controller\nperiod = 1\n", &["bad.toml:1:"]);
    // The same errors stop a run before anything is written.
    t.write("bad.toml", "[montecarlo]\ntrials = 1\n");
    refused(
        &t.run("montecarlo --scenario bad.toml --out mc"),
        &["montecarlo.trials", "[2, 1000000]"],
    );
    assert!(!t.join("mc").exists());
    // The shipped examples are valid.
    for f in std::fs::read_dir(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../examples/scenarios"
    ))
    .unwrap()
    {
        let p = f.unwrap().path();
        ok(&t.run_args(&["scenario", "check", p.to_str().unwrap()]));
    }
}

#[test]
fn flags_override_the_scenario() {
    let t = Scratch::new();
    t.write("s.toml", "[controller]\nperiod = 0.02\nneurons = 3\n\n[robot]\nload_mass = 4.0\n\n[trajectory]\nkind = \"line\"\nduration = 2.0\n");
    ok(&t.run("simulate --controller ut-dua --scenario s.toml --period 0.05 --out run"));
    let j = json(&t.join("run/run.json"));
    assert_eq!(j["settings"]["period"], 0.05); // flag wins
    assert_eq!(j["settings"]["neurons"], 3); // file value kept
    assert_eq!(j["load"]["mass"], 4.0);
    assert_eq!(j["settings"]["steps"], 41); // 2 s at 50 ms
                                            // A bad flag is named as the flag.
    refused(
        &t.run("simulate --controller ut-dua --scenario s.toml --neurons 7 --out x"),
        &["--neurons 7"],
    );
}

#[test]
fn sweep_writes_resumes_and_refuses_to_overwrite() {
    let t = Scratch::new();
    let dir = t.join("sw");
    let line = "sweep q3 --points 3 --trials 4 --duration 3 --out sw";
    ok(&t.run(line));
    // A predefined study of controller.q3_ratio: 3 points x 8 controllers.
    let csv = std::fs::read_to_string(dir.join("study.csv")).unwrap();
    assert_eq!(csv.lines().count(), 1 + 3 * 8);
    assert!(
        csv.lines().nth(1).unwrap().starts_with("0,-1.0,EKF-HCE,4,"),
        "{csv}"
    );
    all_exist(
        &dir,
        &["study-controller-q3_ratio.svg", "pairs.csv", "claims.csv"],
    );
    refused(&t.run(line), &[]);
    // Resume: a point whose journal is gone is recomputed, identical.
    std::fs::remove_dir_all(dir.join("points/001")).unwrap();
    ok(&t.run(&format!("{line} --resume")));
    assert_eq!(std::fs::read_to_string(dir.join("study.csv")).unwrap(), csv);
    refused(&t.run("sweep neurons --values 2,7 --out n"), &["7"]);
}

#[test]
fn reproduce_writes_everything_into_one_folder() {
    let t = Scratch::new();
    ok(&t.run("reproduce --trials 4 --out paper"));
    let dir = t.join("paper");
    all_exist(
        &dir,
        &[
            "fig5/fig5.png",
            "montecarlo/stats.json",
            "montecarlo/boxplot.png",
            "montecarlo/means.png",
            "experiments/tracking/fig9ab.png",
            "experiments/line-reset/fig9cd.png",
            "report.md",
        ],
    );
    let report = std::fs::read_to_string(dir.join("report.md")).unwrap();
    for needle in ["## Fig. 5", "## Table II", "claims", "## Fig. 9"] {
        assert!(report.contains(needle), "{needle} missing from report.md");
    }
}

#[test]
fn element_errors_of_vector_keys_are_located_at_the_vector() {
    let t = Scratch::new();
    let check = |text: &str, needles: &[&str]| {
        t.write("bad.toml", text);
        refused(&t.run("scenario check bad.toml"), needles);
    };
    // The core reports vectors element-wise; the line is the vector's.
    check(
        "[controller]\nperiod = 0.05\n q1 = [1.0, -1.0]\n\n[robot]\nfriction = [0.2, 0.2]\n",
        &["bad.toml:3:2:", "controller.q1[1] = -1: must be > 0"],
    );
    check(
        "[robot]\nr = 0.0625\nfriction = [-0.5, 0.25]\n\n[nominal]\nfriction = [0.25, 0.25]\n",
        &["bad.toml:3:1:", "robot.friction[0] = -0.5: must be >= 0"],
    );
    // A study bound, stricter than the core's range, is located too.
    check(
        "[nominal]\nm_c = 26.0\nd = 12.0\n",
        &["bad.toml:3:1:", "nominal.d = 12: must be in [-10, 10] m"],
    );
}

/// The fitted reading (docs/calibrate.md) is its scenario file, byte for
/// byte the one built into the library, and moves only keys the paper
/// leaves open: Section IV-A's stated settings are the defaults'.
#[test]
fn the_fitted_reading_is_its_scenario_file() {
    let root = concat!(env!("CARGO_MANIFEST_DIR"), "/../..");
    let example =
        std::fs::read(format!("{root}/examples/scenarios/paper-fitted-rest.toml")).unwrap();
    let built_in = std::fs::read(format!(
        "{root}/crates/scenario/src/readings/paper-fitted-rest.toml"
    ))
    .unwrap();
    assert!(example == built_in, "crates/scenario/src/readings/paper-fitted-rest.toml differs from examples/scenarios/ (bash scripts/calibrate-docs.sh writes both)");
    let sc = dualctl_study::Scenario::from_toml(std::str::from_utf8(&example).unwrap()).unwrap();
    let fitted = dualctl_study::Scenario::paper_fitted();
    assert_eq!(sc, fitted);
    let d = dualctl_study::Scenario::default();
    assert_eq!(fitted.randomisation, d.randomisation);
    assert_eq!(fitted.robot, d.robot);
    assert_eq!(fitted.nominal, d.nominal);
    assert_eq!(fitted.simulation.noise_std, d.simulation.noise_std);
    assert_eq!(fitted.controller.period, d.controller.period);
    assert_eq!(fitted.controller.q3_ratio, d.controller.q3_ratio);
    assert_ne!(fitted.trajectory, d.trajectory);
    // The fit is the committed calibration's (docs/data/calibrate-rest).
    let fit: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(format!("{root}/docs/data/calibrate-rest/fit.json")).unwrap(),
    )
    .unwrap();
    let keys = fit["keys"].as_array().unwrap();
    let at = |k: &str| {
        fit["fitted"][keys.iter().position(|x| x == k).unwrap()]
            .as_f64()
            .unwrap()
    };
    assert_eq!(fitted.trajectory.v0, at("trajectory.v0"));
    assert_eq!(fitted.controller.k1, at("controller.k1"));
    assert_eq!(fitted.controller.z0_mean, at("controller.z0_mean"));
}

/// The calibrated reading's scenario file is `Scenario::paper_calibrated()`
/// and differs from the defaults only in settings the paper leaves open.
#[test]
fn the_calibrated_scenario_file_is_the_library_reading() {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../examples/scenarios/paper-calibrated.toml"
    );
    let text = std::fs::read_to_string(path).unwrap();
    let sc = dualctl_study::Scenario::from_toml(&text).unwrap();
    assert_eq!(sc, dualctl_study::Scenario::paper_calibrated());
    let d = dualctl_study::Scenario::default();
    // Section IV-A's settings stay as given.
    assert_eq!(sc.controller, d.controller);
    assert_eq!(sc.randomisation, d.randomisation);
    assert_eq!(sc.robot, d.robot);
    assert_eq!(sc.nominal, d.nominal);
    assert_eq!(sc.simulation.noise_std, d.simulation.noise_std);
    assert_ne!(sc, d);
}

/// `scenario keys` prints the schema's key table, the one in
/// docs/scenario-keys.md, with every key of `scenario default`.
#[test]
fn scenario_keys_prints_the_documented_table() {
    let out = dualctl(&["scenario", "keys"]);
    assert!(out.status.success());
    let table = String::from_utf8(out.stdout).unwrap();
    let doc = std::fs::read_to_string(
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../docs/scenario-keys.md"),
    )
    .unwrap();
    assert_eq!(table.trim_end(), doc.trim_end());
    let default = String::from_utf8(dualctl(&["scenario", "default"]).stdout).unwrap();
    let mut section = String::new();
    for line in default.lines() {
        if let Some(h) = line.strip_prefix('[') {
            section = h.split(']').next().unwrap().to_string();
        } else if let Some((name, _)) = line.split_once(" = ") {
            let key = if section.is_empty() {
                name.trim().to_string()
            } else {
                format!("{section}.{}", name.trim())
            };
            assert!(
                table.contains(&format!("| `{key}` |")),
                "{key} not in the table"
            );
        }
    }
}

/// A mistyped key in a study's factor gets the nearest key (issue 27,
/// item 12), as a scenario file's does.
#[test]
fn a_mistyped_factor_key_is_answered_with_the_nearest_one() {
    let t = Scratch::new();
    t.write(
        "study.toml",
        "trials = 2\n[[factor]]\nkey = \"trajectory.vo\"\nlevels = [0.0, 1.0]\n",
    );
    refused(
        &t.run("study study.toml --out s"),
        &["trajectory.vo", "did you mean `trajectory.v0`?"],
    );
}
