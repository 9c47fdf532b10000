//! `dualctl probing` end to end: its files, their independence of the
//! threads, the runs equal to the Monte Carlo's, and refusals before any
//! file.

use crate::support::{all_exist, ok, refused, same_bytes, Scratch};

const FILES: [&str; 6] = [
    "probing.csv",
    "probing-trials.csv",
    "probing.json",
    "probing.md",
    "probing.svg",
    "probing.png",
];

#[test]
fn probing_writes_its_files_whatever_the_threads_on_the_monte_carlos_runs() {
    let t = Scratch::new();
    let common = ["--trials", "3", "--duration", "4", "--seed", "5"];
    let run = |threads: &str, out: &str| {
        let mut a = vec![
            "probing",
            "--bin",
            "0.5",
            "--threads",
            threads,
            "--out",
            out,
        ];
        a.extend(common);
        ok(&t.run_args(&a))
    };
    let printed = run("1", "a");
    assert!(printed.contains("| EKF-DUA | 3 (0) |"), "{printed}");
    assert!(printed.contains("| UT-DUA |"), "{printed}");
    run("2", "b");
    all_exist(&t.join("a"), &FILES);
    same_bytes(
        &t.join("a"),
        &t.join("b"),
        &[
            "probing.csv",
            "probing-trials.csv",
            "probing.json",
            "probing.md",
        ],
    );
    // 4 s in 0.5 s bins: 8 per controller.
    let bins = std::fs::read_to_string(t.join("a").join("probing.csv")).unwrap();
    assert_eq!(bins.lines().count(), 1 + 16, "{bins}");
    // Each dual and cautious cost is the Monte Carlo's row, as printed there.
    let mut a = vec!["montecarlo", "--threads", "2", "--out", "mc"];
    a.extend(common);
    ok(&t.run_args(&a));
    let costs = std::fs::read_to_string(t.join("mc").join("costs.csv")).unwrap();
    let header: Vec<&str> = costs.lines().next().unwrap().split(',').collect();
    let col = |name: &str| header.iter().position(|h| *h == name).unwrap();
    let (trial, controller, cost) = (col("trial"), col("controller"), col("cost"));
    let mc = |tr: &str, c: &str| -> String {
        costs
            .lines()
            .skip(1)
            .map(|l| l.split(',').collect::<Vec<_>>())
            .find(|f| f[trial] == tr && f[controller] == c)
            .map(|f| f[cost].to_string())
            .unwrap_or_else(|| panic!("{tr} {c}"))
    };
    let trials = std::fs::read_to_string(t.join("a").join("probing-trials.csv")).unwrap();
    assert_eq!(trials.lines().count(), 1 + 6);
    for line in trials.lines().skip(1) {
        let f: Vec<&str> = line.split(',').collect();
        let cautious = f[1].replace("-DUA", "-CAU");
        assert_eq!(f[8], mc(f[0], f[1]), "{line}");
        assert_eq!(f[9], mc(f[0], &cautious), "{line}");
    }
}

#[test]
fn probing_refuses_bad_input_before_any_file() {
    let t = Scratch::new();
    for bad in ["nan", "inf", "-inf", "0", "-1", "41", "1e300"] {
        refused(
            &t.run_args(&["probing", "--trials", "2", "--bin", bad, "--out", "x"]),
            &["--bin", "the run's duration (40 s)"],
        );
    }
    // Not a number: clap's parse error (exit 2, naming the flag).
    for bad in ["abc", ""] {
        let o = t.run_args(&["probing", "--trials", "2", "--bin", bad, "--out", "x"]);
        assert_eq!(o.status.code(), Some(2));
        assert!(String::from_utf8_lossy(&o.stderr).contains("'--bin <S>'"));
    }
    refused(
        &t.run_args(&["probing", "--trials", "0", "--out", "x"]),
        &["--trials 0"],
    );
    refused(
        &t.run_args(&["probing", "--trials", "2", "--threads", "0", "--out", "x"]),
        &["--threads"],
    );
    assert!(!t.join("x").exists());
    // A folder holding a user's file is not written into.
    std::fs::create_dir(t.join("y")).unwrap();
    t.write("y/notes.txt", "mine");
    refused(
        &t.run_args(&["probing", "--trials", "2", "--duration", "1", "--out", "y"]),
        &["--force"],
    );
    assert_eq!(
        std::fs::read_to_string(t.join("y/notes.txt")).unwrap(),
        "mine"
    );
}
