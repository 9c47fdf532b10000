//! `dualctl calibrate` end to end on the toy file of examples/: its
//! outputs, a resume from a cut journal, and refusals before any file.

use crate::support::{all_exist, ok, refused, same_bytes, Scratch};
use std::path::PathBuf;

fn toy() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../examples/calibrations/toy.toml")
}

#[test]
fn the_toy_calibration_runs_and_resumes_from_a_cut_journal_to_the_same_files() {
    let t = Scratch::new();
    let toy = toy();
    let toy = toy.to_str().unwrap();
    let out = ok(&t.run_args(&["calibrate", toy, "--threads", "2", "--out", "a"]));
    assert!(out.contains("| `trajectory.v0` | [0, 2] |"), "{out}");
    assert!(out.contains("out of sample"), "{out}");
    let files = [
        "evaluations.csv",
        "calibrated.toml",
        "fit.json",
        "report.md",
        "calibration.json",
    ];
    all_exist(&t.join("a"), &files);
    // The fitted scenario is a scenario file dualctl reads.
    let fitted = t.join("a").join("calibrated.toml");
    ok(&t.run_args(&["scenario", "check", fitted.to_str().unwrap()]));
    // A run killed after its fourth evaluation: its journal holds them.
    let evals = std::fs::read_to_string(t.join("a").join("evaluations.csv")).unwrap();
    assert!(evals.lines().count() > 6, "{evals}");
    let b = t.join("b");
    let mut child = crate::support::bin()
        .current_dir(t.path())
        .args(["calibrate", toy, "--threads", "1", "--out", "b"])
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let stderr = std::io::BufReader::new(child.stderr.take().unwrap());
    for line in std::io::BufRead::lines(stderr) {
        if line.unwrap().starts_with("calibrate: evaluation 4,") {
            break;
        }
    }
    child.kill().unwrap();
    child.wait().unwrap();
    assert!(b.join("evaluations.partial.csv").is_file());
    assert!(!b.join("evaluations.csv").exists());
    // A fresh run there is refused, naming resume.
    refused(
        &t.run_args(&["calibrate", toy, "--out", "b"]),
        &["--resume"],
    );
    let resumed = ok(&t.run_args(&["calibrate", toy, "--threads", "2", "--out", "b", "--resume"]));
    // The summary line: `N evaluations (R points run, J from the journal)`.
    let counts = |out: &str| -> (usize, usize) {
        let last = out.lines().last().unwrap_or_default();
        let inner = last.split('(').nth(1).and_then(|s| s.split(')').next());
        let n: Vec<usize> = inner
            .unwrap_or_else(|| panic!("{last}"))
            .split(',')
            .map(|w| w.split_whitespace().next().unwrap().parse().unwrap())
            .collect();
        (n[0], n[1])
    };
    let (runs_a, from_a) = counts(&out);
    let (runs_b, from_b) = counts(&resumed);
    assert_eq!(from_a, 0);
    // The killed run had run three points at least (its fourth evaluation
    // may repeat one); none is run again.
    assert!(from_b >= 3, "{resumed}");
    assert_eq!(runs_b + from_b, runs_a, "{resumed}");
    same_bytes(&t.join("a"), &b, &["evaluations.csv", "calibrated.toml"]);
    assert!(!b.join("evaluations.partial.csv").exists());
    // Resuming with another file is refused by name.
    let other = t.write(
        "other.toml",
        &std::fs::read_to_string(toy)
            .unwrap()
            .replace("max_iterations = 6", "max_iterations = 7")
            .replace(
                "\"toy-scenario.toml\"",
                &format!(
                    "{:?}",
                    PathBuf::from(toy)
                        .parent()
                        .unwrap()
                        .join("toy-scenario.toml")
                ),
            ),
    );
    refused(
        &t.run_args(&[
            "calibrate",
            other.to_str().unwrap(),
            "--out",
            "b",
            "--resume",
        ]),
        &["calibration"],
    );
}

#[test]
fn a_bad_calibration_is_refused_in_one_line_and_writes_nothing() {
    let t = Scratch::new();
    let base = toy().parent().unwrap().join("toy-scenario.toml");
    let toy = std::fs::read_to_string(toy()).unwrap();
    let toy = toy.replace("\"toy-scenario.toml\"", &format!("{base:?}"));
    for (from, to, needle) in [
        (
            "key = \"trajectory.v0\"",
            "key = \"controller.period\"",
            "fit.key",
        ),
        ("bounds = [0.0, 2.0]", "bounds = [0.0, inf]", "bounds"),
        ("confirm_seed = 1", "confirm_seed = 0", "confirm_seed"),
        (
            "max_iterations = 6",
            "max_iterations = -1",
            "max_iterations",
        ),
        (
            "statistic = \"median\"",
            "statistic = \"mode\"",
            "statistic",
        ),
        (
            "quantity = \"reference-peak-speed\"",
            "quantity = \"speed\"",
            "quantity",
        ),
        ("trials = 8\n", "trials = \"8\"\n", "trials"),
    ] {
        assert!(toy.contains(from), "{from}");
        let f = t.write("bad.toml", &toy.replace(from, to));
        refused(
            &t.run_args(&["calibrate", f.to_str().unwrap(), "--out", "x"]),
            &[needle],
        );
        assert!(!t.join("x").exists(), "{to}");
    }
    refused(
        &t.run_args(&["calibrate", "missing.toml", "--out", "x"]),
        &["missing.toml"],
    );
    refused(
        &t.run_args(&["calibrate", "missing.toml", "--threads", "0", "--out", "x"]),
        &["--threads"],
    );
    assert!(!t.join("x").exists());
}
