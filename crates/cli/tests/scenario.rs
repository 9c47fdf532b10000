//! Scenario files, sweeps and `reproduce` from the command line.

use std::process::{Command, Output};

fn dualctl(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_dualctl"))
        .args(args)
        .output()
        .unwrap()
}

fn stderr_line(o: &Output) -> String {
    let e = String::from_utf8_lossy(&o.stderr).to_string();
    assert_eq!(o.status.code(), Some(2), "{e}");
    assert_eq!(e.trim_end().lines().count(), 1, "{e}");
    e
}

#[test]
fn default_scenario_round_trips_and_bad_files_are_located() {
    let tmp = tempfile::tempdir().unwrap();
    let out = dualctl(&["scenario", "default"]);
    assert!(out.status.success());
    let def = tmp.path().join("default.toml");
    std::fs::write(&def, &out.stdout).unwrap();
    let ok = dualctl(&["scenario", "check", def.to_str().unwrap()]);
    assert!(
        ok.status.success(),
        "{}",
        String::from_utf8_lossy(&ok.stderr)
    );
    // A value out of range: file, line, column, key and range.
    let bad = tmp.path().join("bad.toml");
    std::fs::write(
        &bad,
        "[robot]\nload_mass = 2.0\n\n[controller]\nperiod = 0.05\n  k_d = 1.5\n",
    )
    .unwrap();
    let e = stderr_line(&dualctl(&["scenario", "check", bad.to_str().unwrap()]));
    assert!(
        e.contains("bad.toml:6:3:") && e.contains("controller.k_d") && e.contains("(-1, 1)"),
        "{e}"
    );
    // An unknown key.
    std::fs::write(&bad, "[trajectory]\nkind = \"line\"\nsped = 0.2\n").unwrap();
    let e = stderr_line(&dualctl(&["scenario", "check", bad.to_str().unwrap()]));
    assert!(e.contains("bad.toml:3:1:") && e.contains("sped"), "{e}");
    // A syntax error.
    std::fs::write(&bad, "[controller\nperiod = 1\n").unwrap();
    let e = stderr_line(&dualctl(&["scenario", "check", bad.to_str().unwrap()]));
    assert!(e.contains("bad.toml:1:"), "{e}");
    // The same errors stop a run before anything is written.
    std::fs::write(&bad, "[montecarlo]\ntrials = 1\n").unwrap();
    let dir = tmp.path().join("mc");
    let e = stderr_line(&dualctl(&[
        "montecarlo",
        "--scenario",
        bad.to_str().unwrap(),
        "--out",
        dir.to_str().unwrap(),
    ]));
    assert!(
        e.contains("montecarlo.trials") && e.contains("[2, 1000000]"),
        "{e}"
    );
    assert!(!dir.exists());
    // The shipped examples are valid.
    for f in std::fs::read_dir(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../examples/scenarios"
    ))
    .unwrap()
    {
        let p = f.unwrap().path();
        let o = dualctl(&["scenario", "check", p.to_str().unwrap()]);
        assert!(
            o.status.success(),
            "{}: {}",
            p.display(),
            String::from_utf8_lossy(&o.stderr)
        );
    }
}

#[test]
fn flags_override_the_scenario() {
    let tmp = tempfile::tempdir().unwrap();
    let sc = tmp.path().join("s.toml");
    std::fs::write(&sc, "[controller]\nperiod = 0.02\nneurons = 3\n\n[robot]\nload_mass = 4.0\n\n[trajectory]\nkind = \"line\"\nduration = 2.0\n").unwrap();
    let dir = tmp.path().join("run");
    let o = dualctl(&[
        "simulate",
        "--controller",
        "ut-dua",
        "--scenario",
        sc.to_str().unwrap(),
        "--period",
        "0.05",
        "--out",
        dir.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let j: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("run.json")).unwrap()).unwrap();
    assert_eq!(j["settings"]["period"], 0.05); // flag wins
    assert_eq!(j["settings"]["neurons"], 3); // file value kept
    assert_eq!(j["load"]["mass"], 4.0);
    assert_eq!(j["settings"]["steps"], 41); // 2 s at 50 ms
                                            // A bad flag is named as the flag.
    let e = stderr_line(&dualctl(&[
        "simulate",
        "--controller",
        "ut-dua",
        "--scenario",
        sc.to_str().unwrap(),
        "--neurons",
        "7",
        "--out",
        tmp.path().join("x").to_str().unwrap(),
    ]));
    assert!(e.contains("--neurons 7"), "{e}");
}

#[test]
fn sweep_writes_resumes_and_refuses_to_overwrite() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("sw");
    let d = dir.to_str().unwrap();
    let args = [
        "sweep",
        "q3",
        "--points",
        "3",
        "--trials",
        "4",
        "--duration",
        "3",
        "--out",
        d,
    ];
    let o = dualctl(&args);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    // A predefined study of controller.q3_ratio: 3 points x 8 controllers.
    let csv = std::fs::read_to_string(dir.join("study.csv")).unwrap();
    assert_eq!(csv.lines().count(), 1 + 3 * 8);
    assert!(
        csv.lines().nth(1).unwrap().starts_with("0,-1.0,EKF-HCE,4,"),
        "{csv}"
    );
    assert!(dir.join("study-controller-q3_ratio.svg").exists());
    assert!(dir.join("pairs.csv").exists() && dir.join("claims.csv").exists());
    stderr_line(&dualctl(&args));
    // Resume: a point whose journal is gone is recomputed, identical.
    std::fs::remove_dir_all(dir.join("points/001")).unwrap();
    let mut resume = args.to_vec();
    resume.push("--resume");
    let r = dualctl(&resume);
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    assert_eq!(std::fs::read_to_string(dir.join("study.csv")).unwrap(), csv);
    let e = stderr_line(&dualctl(&[
        "sweep",
        "neurons",
        "--values",
        "2,7",
        "--out",
        tmp.path().join("n").to_str().unwrap(),
    ]));
    assert!(e.contains("7"), "{e}");
}

#[test]
fn reproduce_writes_everything_into_one_folder() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("paper");
    let o = dualctl(&["reproduce", "--trials", "4", "--out", dir.to_str().unwrap()]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    for f in [
        "fig5/fig5.png",
        "montecarlo/stats.json",
        "montecarlo/boxplot.png",
        "montecarlo/means.png",
        "experiments/tracking/fig9ab.png",
        "experiments/line-reset/fig9cd.png",
        "report.md",
    ] {
        assert!(dir.join(f).exists(), "{f} missing");
    }
    let report = std::fs::read_to_string(dir.join("report.md")).unwrap();
    for needle in ["## Fig. 5", "## Table II", "claims", "## Fig. 9"] {
        assert!(report.contains(needle), "{needle} missing from report.md");
    }
}

#[test]
fn element_errors_of_vector_keys_are_located_at_the_vector() {
    let tmp = tempfile::tempdir().unwrap();
    let bad = tmp.path().join("bad.toml");
    // The core reports vectors element-wise; the line is the vector's.
    std::fs::write(
        &bad,
        "[controller]\nperiod = 0.05\n q1 = [1.0, -1.0]\n\n[robot]\nfriction = [0.2, 0.2]\n",
    )
    .unwrap();
    let e = stderr_line(&dualctl(&["scenario", "check", bad.to_str().unwrap()]));
    assert!(
        e.contains("bad.toml:3:2:") && e.contains("controller.q1[1] = -1: must be > 0"),
        "{e}"
    );
    std::fs::write(
        &bad,
        "[robot]\nr = 0.0625\nfriction = [-0.5, 0.25]\n\n[nominal]\nfriction = [0.25, 0.25]\n",
    )
    .unwrap();
    let e = stderr_line(&dualctl(&["scenario", "check", bad.to_str().unwrap()]));
    assert!(
        e.contains("bad.toml:3:1:") && e.contains("robot.friction[0] = -0.5: must be >= 0"),
        "{e}"
    );
    // A study bound, stricter than the core's range, is located too.
    std::fs::write(&bad, "[nominal]\nm_c = 26.0\nd = 12.0\n").unwrap();
    let e = stderr_line(&dualctl(&["scenario", "check", bad.to_str().unwrap()]));
    assert!(
        e.contains("bad.toml:3:1:") && e.contains("nominal.d = 12: must be in [-10, 10] m"),
        "{e}"
    );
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
