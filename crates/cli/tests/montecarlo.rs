//! `dualctl montecarlo` end to end: outputs, determinism across thread
//! counts, refusal to overwrite, and resume after SIGKILL.

use crate::support::{all_exist, bin, json, ok, refused, same_bytes, words, Scratch};
use dualctl_study::montecarlo::OUTPUT_FILES;
use std::process::{Output, Stdio};
use std::time::{Duration, Instant};

/// An 8-trial run of seed 11 into `out` of `t`, with `extra` flags.
fn mc(t: &Scratch, out: &str, extra: &str) -> Output {
    t.run(&format!(
        "montecarlo --trials 8 --duration 4 --seed 11 --out {out} {extra}"
    ))
}

#[test]
fn outputs_thread_independence_and_no_overwrite() {
    let t = Scratch::new();
    let (a, b) = (t.join("a"), t.join("b"));
    let stdout = ok(&mc(&t, "a", "--threads 2"));
    ok(&mc(&t, "b", "--threads 1"));
    let costs = std::fs::read_to_string(a.join("costs.csv")).unwrap();
    assert_eq!(costs, std::fs::read_to_string(b.join("costs.csv")).unwrap());
    let lines: Vec<&str> = costs.lines().collect();
    assert_eq!(
        lines[0],
        "trial,controller,cost,load_mass,load_offset,friction_r,friction_l,max_torque,diverged,diverged_at,partial_cost"
    );
    assert_eq!(lines.len(), 1 + 8 * 8);
    let names: Vec<&str> = lines[1..9]
        .iter()
        .map(|l| l.split(',').nth(1).unwrap())
        .collect();
    assert_eq!(
        names,
        ["EKF-HCE", "EKF-CAU", "EKF-DUA", "UT-HCE", "UT-CAU", "UT-DUA", "NTNA", "PTNA"]
    );
    // Every file the study names is there but the journal, which a
    // finished run removes.
    let (journal, finished): (Vec<&str>, Vec<&str>) = OUTPUT_FILES
        .iter()
        .copied()
        .partition(|f| *f == "costs.partial.csv");
    all_exist(&a, &finished);
    assert_eq!(journal.len(), 1);
    assert!(!a.join(journal[0]).exists());
    // Table II in report.md: the paper's "< 0.001" (PTNA's variance) is
    // printed as the paper prints it, not as 0.
    let report = std::fs::read_to_string(a.join("report.md")).unwrap();
    let ptna = report.lines().find(|l| l.starts_with("| PTNA |")).unwrap();
    assert!(ptna.contains("(<0.001)"), "{ptna}");
    assert!(!ptna.contains("(0)"), "{ptna}");
    let stats = json(&a.join("stats.json"));
    let ctrl = stats["controllers"].as_array().unwrap();
    assert_eq!(ctrl.len(), 8);
    for key in
        words("name n median iqr mean variance log_mean log_sd log_skewness log_kurtosis rank")
    {
        assert!(ctrl[0].get(key).is_some(), "controllers[].{key} missing");
    }
    for t in ["levene", "welch", "brown_forsythe"] {
        for key in ["statistic", "df1", "df2", "p"] {
            assert!(stats[t][key].is_number(), "{t}.{key}");
        }
    }
    assert_eq!(stats["kruskal_wallis"]["df"].as_f64(), Some(5.0));
    let gh = stats["games_howell"].as_array().unwrap();
    assert_eq!(gh.len(), 15);
    for key in ["a", "b", "mean_diff", "se", "t", "df", "p"] {
        assert!(gh[0].get(key).is_some());
    }
    // mean_diff = mean(a) − mean(b) of ln C.
    let lm = |n: &str| {
        ctrl.iter().find(|c| c["name"] == n).unwrap()["log_mean"]
            .as_f64()
            .unwrap()
    };
    let d = gh[0]["mean_diff"].as_f64().unwrap();
    assert!(
        (d - (lm(gh[0]["a"].as_str().unwrap()) - lm(gh[0]["b"].as_str().unwrap()))).abs() < 1e-12
    );
    assert!(stdout.contains("Table II") && stdout.contains("UT-DUA"));
    // A finished run is not overwritten.
    refused(&mc(&t, "a", ""), &[]);
    assert_eq!(std::fs::read_to_string(a.join("costs.csv")).unwrap(), costs);
    // --resume on a finished run re-analyses it without change.
    ok(&mc(&t, "a", "--resume"));
    assert_eq!(std::fs::read_to_string(a.join("costs.csv")).unwrap(), costs);
}

/// A run killed with SIGKILL mid-way and resumed gives a `costs.csv`
/// identical to an uninterrupted run.
#[test]
fn resume_after_sigkill_is_identical() {
    let t = Scratch::new();
    let (full, killed) = (t.join("full"), t.join("killed"));
    let line = "montecarlo --trials 40 --duration 20 --seed 5 --threads 1 --out";
    ok(&t.run(&format!("{line} full")));
    let mut child = bin()
        .current_dir(t.path())
        .args(words(line))
        .arg("killed")
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let journal = killed.join("costs.partial.csv");
    let start = Instant::now();
    loop {
        let n = std::fs::read_to_string(&journal)
            .map(|s| s.lines().count())
            .unwrap_or(0);
        if n >= 8 * 3 || start.elapsed() > Duration::from_secs(60) {
            break;
        }
        std::thread::sleep(Duration::from_millis(5));
    }
    child.kill().unwrap(); // SIGKILL
    child.wait().unwrap();
    let partial = std::fs::read_to_string(&journal).unwrap();
    assert!(
        !killed.join("costs.csv").exists(),
        "the run finished before it was killed"
    );
    assert!(partial.lines().count() >= 24);
    ok(&t.run(&format!("{line} killed --resume")));
    same_bytes(&full, &killed, &["costs.csv"]);
}

/// Issue 25, item 19: a resume whose duration differs says what a duration
/// of 0 means (the trajectory's own), not a bare `0.0`.
#[test]
fn a_resume_names_what_the_default_duration_is() {
    let t = Scratch::new();
    ok(&t.run("montecarlo --trials 2 --duration 3 --out mc"));
    let o = t.run("montecarlo --trials 2 --resume --out mc");
    let err = crate::support::stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains("trajectory.duration: journal has 3.0, this run 0 (the trajectory's 40 s)"),
        "{err}"
    );
}
