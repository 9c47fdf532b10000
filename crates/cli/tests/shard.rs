//! `dualctl montecarlo --shard I/N` and `dualctl merge` (issue 18): four
//! shards merged equal the unsharded run byte for byte; merge refuses a
//! missing trial, a duplicate and a shard of another study, naming it, with
//! exit code 2 and nothing written.

use super::cli::assert_usage_error;
use crate::support::{json, ok, same_bytes, stderr, Scratch};
use std::fs;
use std::process::Output;

/// `montecarlo --trials TRIALS --duration 3 --seed SEED` (short runs) into
/// `out` of `t`, with `extra` flags.
fn mc(t: &Scratch, trials: &str, seed: &str, out: &str, extra: &str) -> Output {
    t.run(&format!(
        "montecarlo --trials {trials} --duration 3 --seed {seed} --threads 2 --out {out} {extra}"
    ))
}

/// Files of a Monte Carlo run that a merge of its shards writes the same.
const RUN_FILES: [&str; 6] = [
    "costs.csv",
    "stats.json",
    "summary.csv",
    "montecarlo.json",
    "report.md",
    "boxplot.svg",
];

/// `merge` of the folders `dirs` of `t` into `out`.
fn merge(t: &Scratch, dirs: &[&str], out: &str) -> Output {
    t.run(&format!("merge {} --out {out}", dirs.join(" ")))
}

/// The `n` shards `shard0`.. of a 10-trial run of seed `seed` in `t`.
fn shards(t: &Scratch, seed: &str, n: u64) -> Vec<String> {
    (0..n)
        .map(|i| {
            let d = format!("shard{i}");
            ok(&mc(t, "10", seed, &d, &format!("--shard {i}/{n}")));
            d
        })
        .collect()
}

#[test]
fn four_shards_merged_equal_the_unsharded_run() {
    let t = Scratch::new();
    ok(&mc(&t, "10", "5", "whole", ""));
    let dirs = shards(&t, "5", 4);
    // Shard 1/4 of 10 trials: 1, 5, 9 (modulo), recorded in shard.json.
    let rec = json(&t.join(&dirs[1]).join("shard.json"));
    assert_eq!(rec["index"], 1);
    assert_eq!(rec["count"], 4);
    assert_eq!(rec["trials"], 3);
    let costs1 = fs::read_to_string(t.join(&dirs[1]).join("costs.csv")).unwrap();
    let trials1: Vec<&str> = costs1
        .lines()
        .skip(1)
        .map(|l| l.split(',').next().unwrap())
        .collect();
    assert_eq!(trials1.len(), 24);
    assert!(trials1.iter().all(|t| ["1", "5", "9"].contains(t)));
    // In any order.
    let order: Vec<&str> = [3, 0, 2, 1].iter().map(|&i| dirs[i].as_str()).collect();
    let o = merge(&t, &order, "merged");
    ok(&o);
    same_bytes(
        &t.join("whole"),
        &t.join("merged"),
        &[&RUN_FILES[..], &["means.svg", "normality.svg"]].concat(),
    );
    // The printed Table II too.
    let table = |o: &Output| {
        String::from_utf8_lossy(&o.stdout)
            .lines()
            .filter(|l| l.starts_with('|') || l.contains("EKF"))
            .map(String::from)
            .collect::<Vec<_>>()
    };
    let w = t.run("montecarlo --trials 10 --duration 3 --seed 5 --resume --out whole");
    assert_eq!(table(&w), table(&o));
}

/// Issue 25, item 8: a finished run grows. `--trials 12 --resume` on a
/// finished 6-trial shard runs only the new trials, and the grown shard
/// is byte-identical to a fresh 12-trial run's shard; the merged grown
/// shards and a grown unsharded run are byte-identical to a fresh 12-trial
/// run. Fewer trials are refused (finished trials would be lost).
#[test]
fn finished_runs_and_shards_grow() {
    let t = Scratch::new();
    let run = |trials: &str, out: &str, extra: &str| ok(&mc(&t, trials, "5", out, extra));
    run("12", "whole", "");
    let mut grown = Vec::new();
    for i in 0..2 {
        let shard = format!("--shard {i}/2");
        let d = format!("grown{i}");
        run("6", &d, &shard);
        let stdout = run("12", &d, &format!("{shard} --resume"));
        assert!(stdout.contains("6 of 12 trials"), "{stdout}");
        let fresh = format!("fresh{i}");
        run("12", &fresh, &shard);
        same_bytes(
            &t.join(&d),
            &t.join(&fresh),
            &["costs.csv", "shard.json", "montecarlo.json"],
        );
        assert!(!t.join(&d).join("costs.partial.csv").exists());
        grown.push(d);
    }
    let grown: Vec<&str> = grown.iter().map(String::as_str).collect();
    ok(&merge(&t, &grown, "merged"));
    run("6", "unsharded", "");
    run("12", "unsharded", "--resume");
    for out in ["merged", "unsharded"] {
        same_bytes(&t.join("whole"), &t.join(out), &RUN_FILES);
    }
    let costs = t.join("unsharded/costs.csv");
    let before = fs::read(&costs).unwrap();
    assert_usage_error(
        &mc(&t, "6", "5", "unsharded", "--resume"),
        "montecarlo.trials: journal has 12, this run 6 (a run can grow",
    );
    assert_eq!(fs::read(&costs).unwrap(), before);
}

#[test]
fn merge_refuses_missing_duplicate_and_foreign_shards() {
    let t = Scratch::new();
    let dirs = shards(&t, "5", 3);
    let [s0, s1, s2] = [0, 1, 2].map(|i| dirs[i].as_str());
    let out = t.join("out");
    // A missing shard: its first trial named, and the shard.
    let o = merge(&t, &[s0, s2], "out");
    assert_usage_error(&o, "trial 1 is in none of the shards given");
    assert!(stderr(&o).contains("shard 1/3"));
    assert!(!out.exists(), "merge wrote {}", out.display());
    // A duplicate: the trial and both folders.
    let copy = t.join("copy-of-shard1");
    fs::create_dir(&copy).unwrap();
    for f in ["montecarlo.json", "costs.csv", "shard.json"] {
        fs::copy(t.join(s1).join(f), copy.join(f)).unwrap();
    }
    let o = merge(&t, &[s0, s1, s2, "copy-of-shard1"], "out");
    assert_usage_error(&o, "trial 1 is in two shards");
    let err = stderr(&o);
    assert!(
        err.contains("shard1") && err.contains("copy-of-shard1"),
        "{err}"
    );
    assert!(!out.exists());
    // A shard of another study (seed 6): named, with the differing setting.
    ok(&mc(&t, "10", "6", "seed6", "--shard 1/3"));
    let o = merge(&t, &[s0, "seed6", s2], "out");
    assert_usage_error(&o, "is a shard of another study");
    let err = stderr(&o);
    assert!(err.contains("seed6") && err.contains("seed"), "{err}");
    assert!(!out.exists());
    // An edited costs.csv.
    let path = t.join(s2).join("costs.csv");
    let text = fs::read_to_string(&path).unwrap();
    let edited = text.replacen(",EKF-HCE,", ",EKF-HCE,0", 1);
    fs::write(&path, edited).unwrap();
    let o = merge(&t, &[s0, s1, s2], "out");
    assert_usage_error(&o, "was changed after the shard finished");
    assert!(!out.exists());
    fs::write(&path, text).unwrap();
    // An unfinished shard (a journal, no shard.json).
    fs::remove_file(t.join(s1).join("shard.json")).unwrap();
    fs::write(t.join(s1).join("costs.partial.csv"), "").unwrap();
    let o = merge(&t, &[s0, s1, s2], "out");
    assert_usage_error(&o, "holds an unfinished shard");
    assert!(!out.exists());
    // A bad --shard.
    assert_usage_error(
        &t.run("montecarlo --shard 3/3 --out x"),
        "--shard 3/3: must be I/N",
    );
    assert!(!t.join("x").exists());
}

/// `study --shard I/N` at every point, merged: the unsharded study's files,
/// byte for byte (but timing.json); a shard of another study is refused.
#[test]
fn study_shards_merged_equal_the_unsharded_study() {
    let t = Scratch::new();
    let study = "trials = 9\nseed = 1\n[[factor]]\nkey = \"trajectory.v0\"\nlevels = [0.0, 0.5]\n[[factor]]\nkey = \"trajectory.duration\"\nlevels = [3.0]\n";
    t.write("st.toml", study);
    let run = |out: &str, extra: &str| {
        ok(&t.run(&format!("study st.toml --threads 2 --out {out} {extra}")))
    };
    run("whole", "");
    for i in 0..3 {
        run(&format!("s{i}"), &format!("--shard {i}/3"));
    }
    ok(&merge(&t, &["s0", "s1", "s2"], "merged"));
    let (whole, merged) = (t.join("whole"), t.join("merged"));
    let top = [
        "study.json",
        "study.csv",
        "pairs.csv",
        "claims.csv",
        "report.md",
    ];
    same_bytes(&whole, &merged, &top);
    let mut compared = top.len();
    for p in ["000", "001"] {
        let point = format!("points/{p}");
        let files = ["costs.csv", "stats.json", "summary.csv", "report.md"];
        same_bytes(&whole.join(&point), &merged.join(&point), &files);
        compared += files.len();
    }
    assert_eq!(compared, 13);
    // Another study's shard (another seed): refused, named, nothing written.
    t.write("st.toml", &study.replace("seed = 1", "seed = 2"));
    run("other", "--shard 1/3");
    let o = merge(&t, &["s0", "other", "s2"], "out");
    assert_usage_error(&o, "is a shard of another study");
    assert!(stderr(&o).contains("other"));
    assert!(!t.join("out").exists());
}
