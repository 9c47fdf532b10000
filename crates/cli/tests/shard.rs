//! `dualctl montecarlo --shard I/N` and `dualctl merge` (issue 18): four
//! shards merged equal the unsharded run byte for byte; merge refuses a
//! missing trial, a duplicate and a shard of another study, naming it, with
//! exit code 2 and nothing written.

use super::cli::assert_usage_error;
use std::fs;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn dualctl(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_dualctl"))
        .args(args)
        .output()
        .expect("run dualctl")
}

/// A 10-trial Monte Carlo of seed `seed` (short runs) into `dir`, with
/// `extra` flags.
fn mc(dir: &Path, seed: &str, extra: &[&str]) -> Output {
    let d = dir.to_str().unwrap();
    let mut args = vec![
        "montecarlo",
        "--trials",
        "10",
        "--duration",
        "3",
        "--seed",
        seed,
        "--threads",
        "2",
        "--out",
        d,
    ];
    args.extend_from_slice(extra);
    let o = dualctl(&args);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    o
}

fn merge(dirs: &[&Path], out: &Path) -> Output {
    let mut args: Vec<&str> = vec!["merge"];
    args.extend(dirs.iter().map(|d| d.to_str().unwrap()));
    args.extend(["--out", out.to_str().unwrap()]);
    dualctl(&args)
}

fn shards(root: &Path, seed: &str, n: u64) -> Vec<PathBuf> {
    (0..n)
        .map(|i| {
            let d = root.join(format!("shard{i}"));
            mc(&d, seed, &["--shard", &format!("{i}/{n}")]);
            d
        })
        .collect()
}

#[test]
fn four_shards_merged_equal_the_unsharded_run() {
    let tmp = tempfile::tempdir().unwrap();
    let whole = tmp.path().join("whole");
    mc(&whole, "5", &[]);
    let dirs = shards(tmp.path(), "5", 4);
    // Shard 1/4 of 10 trials: 1, 5, 9 (modulo), recorded in shard.json.
    let rec: serde_json::Value =
        serde_json::from_str(&fs::read_to_string(dirs[1].join("shard.json")).unwrap()).unwrap();
    assert_eq!(rec["index"], 1);
    assert_eq!(rec["count"], 4);
    assert_eq!(rec["trials"], 3);
    let costs1 = fs::read_to_string(dirs[1].join("costs.csv")).unwrap();
    let trials1: Vec<&str> = costs1
        .lines()
        .skip(1)
        .map(|l| l.split(',').next().unwrap())
        .collect();
    assert_eq!(trials1.len(), 24);
    assert!(trials1.iter().all(|t| ["1", "5", "9"].contains(t)));
    // In any order.
    let merged = tmp.path().join("merged");
    let refs: Vec<&Path> = [3, 0, 2, 1].iter().map(|&i| dirs[i].as_path()).collect();
    let o = merge(&refs, &merged);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    for f in [
        "costs.csv",
        "stats.json",
        "summary.csv",
        "montecarlo.json",
        "report.md",
        "boxplot.svg",
        "means.svg",
        "normality.svg",
    ] {
        assert_eq!(
            fs::read(whole.join(f)).unwrap(),
            fs::read(merged.join(f)).unwrap(),
            "{f} differs"
        );
    }
    // The printed Table II too.
    let table = |o: &Output| {
        String::from_utf8_lossy(&o.stdout)
            .lines()
            .filter(|l| l.starts_with('|') || l.contains("EKF"))
            .map(String::from)
            .collect::<Vec<_>>()
    };
    let w = dualctl(&[
        "montecarlo",
        "--trials",
        "10",
        "--duration",
        "3",
        "--seed",
        "5",
        "--resume",
        "--out",
        whole.to_str().unwrap(),
    ]);
    assert_eq!(table(&w), table(&o));
}

/// `montecarlo --trials N --duration 3 --seed 5` into `dir` with `extra`.
fn mc_trials(dir: &Path, trials: &str, extra: &[&str]) -> Output {
    let d = dir.to_str().unwrap();
    let mut args = vec![
        "montecarlo",
        "--trials",
        trials,
        "--duration",
        "3",
        "--seed",
        "5",
        "--threads",
        "2",
        "--out",
        d,
    ];
    args.extend_from_slice(extra);
    dualctl(&args)
}

/// Issue 25, item 8: a finished run grows. `--trials 12 --resume` on a
/// finished 6-trial shard runs only the new trials, and the grown shard
/// is byte-identical to a fresh 12-trial run's shard; the merged grown
/// shards and a grown unsharded run are byte-identical to a fresh 12-trial
/// run. Fewer trials are refused (finished trials would be lost).
#[test]
fn finished_runs_and_shards_grow() {
    let tmp = tempfile::tempdir().unwrap();
    let root = tmp.path();
    let ok = |o: Output| {
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        o
    };
    let whole = root.join("whole");
    ok(mc_trials(&whole, "12", &[]));
    let mut grown = Vec::new();
    for i in 0..2 {
        let shard = format!("{i}/2");
        let d = root.join(format!("grown{i}"));
        ok(mc_trials(&d, "6", &["--shard", &shard]));
        let o = ok(mc_trials(&d, "12", &["--shard", &shard, "--resume"]));
        assert!(
            String::from_utf8_lossy(&o.stdout).contains("6 of 12 trials"),
            "{}",
            String::from_utf8_lossy(&o.stdout)
        );
        let fresh = root.join(format!("fresh{i}"));
        ok(mc_trials(&fresh, "12", &["--shard", &shard]));
        for f in ["costs.csv", "shard.json", "montecarlo.json"] {
            assert_eq!(
                fs::read(d.join(f)).unwrap(),
                fs::read(fresh.join(f)).unwrap(),
                "shard {shard}: {f} differs from a fresh 12-trial shard"
            );
        }
        assert!(!d.join("costs.partial.csv").exists());
        grown.push(d);
    }
    let merged = root.join("merged");
    let refs: Vec<&Path> = grown.iter().map(PathBuf::as_path).collect();
    ok(merge(&refs, &merged));
    let unsharded = root.join("unsharded");
    ok(mc_trials(&unsharded, "6", &[]));
    ok(mc_trials(&unsharded, "12", &["--resume"]));
    for f in [
        "costs.csv",
        "stats.json",
        "summary.csv",
        "montecarlo.json",
        "report.md",
        "boxplot.svg",
    ] {
        let want = fs::read(whole.join(f)).unwrap();
        assert_eq!(
            want,
            fs::read(merged.join(f)).unwrap(),
            "merged {f} differs"
        );
        assert_eq!(
            want,
            fs::read(unsharded.join(f)).unwrap(),
            "grown {f} differs"
        );
    }
    let before = fs::read(unsharded.join("costs.csv")).unwrap();
    let o = mc_trials(&unsharded, "6", &["--resume"]);
    assert_usage_error(
        &o,
        "montecarlo.trials: journal has 12, this run 6 (a run can grow",
    );
    assert_eq!(fs::read(unsharded.join("costs.csv")).unwrap(), before);
}

#[test]
fn merge_refuses_missing_duplicate_and_foreign_shards() {
    let tmp = tempfile::tempdir().unwrap();
    let dirs = shards(tmp.path(), "5", 3);
    let out = tmp.path().join("out");
    // A missing shard: its first trial named, and the shard.
    let o = merge(&[&dirs[0], &dirs[2]], &out);
    assert_usage_error(&o, "trial 1 is in none of the shards given");
    assert!(String::from_utf8_lossy(&o.stderr).contains("shard 1/3"));
    assert!(!out.exists(), "merge wrote {}", out.display());
    // A duplicate: the trial and both folders.
    let copy = tmp.path().join("copy-of-shard1");
    fs::create_dir(&copy).unwrap();
    for f in ["montecarlo.json", "costs.csv", "shard.json"] {
        fs::copy(dirs[1].join(f), copy.join(f)).unwrap();
    }
    let o = merge(&[&dirs[0], &dirs[1], &dirs[2], &copy], &out);
    assert_usage_error(&o, "trial 1 is in two shards");
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("shard1") && err.contains("copy-of-shard1"),
        "{err}"
    );
    assert!(!out.exists());
    // A shard of another study (seed 6): named, with the differing setting.
    let other = tmp.path().join("seed6");
    mc(&other, "6", &["--shard", "1/3"]);
    let o = merge(&[&dirs[0], &other, &dirs[2]], &out);
    assert_usage_error(&o, "is a shard of another study");
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("seed6") && err.contains("seed"), "{err}");
    assert!(!out.exists());
    // An edited costs.csv.
    let path = dirs[2].join("costs.csv");
    let text = fs::read_to_string(&path).unwrap();
    let edited = text.replacen(",EKF-HCE,", ",EKF-HCE,0", 1);
    fs::write(&path, edited).unwrap();
    let o = merge(&[&dirs[0], &dirs[1], &dirs[2]], &out);
    assert_usage_error(&o, "was changed after the shard finished");
    assert!(!out.exists());
    fs::write(&path, text).unwrap();
    // An unfinished shard (a journal, no shard.json).
    fs::remove_file(dirs[1].join("shard.json")).unwrap();
    fs::write(dirs[1].join("costs.partial.csv"), "").unwrap();
    let o = merge(&[&dirs[0], &dirs[1], &dirs[2]], &out);
    assert_usage_error(&o, "holds an unfinished shard");
    assert!(!out.exists());
    // A bad --shard.
    let o = dualctl(&[
        "montecarlo",
        "--shard",
        "3/3",
        "--out",
        tmp.path().join("x").to_str().unwrap(),
    ]);
    assert_usage_error(&o, "--shard 3/3: must be I/N");
    assert!(!tmp.path().join("x").exists());
}

/// `study --shard I/N` at every point, merged: the unsharded study's files,
/// byte for byte (but timing.json); a shard of another study is refused.
#[test]
fn study_shards_merged_equal_the_unsharded_study() {
    let tmp = tempfile::tempdir().unwrap();
    let file = tmp.path().join("st.toml");
    fs::write(
        &file,
        "trials = 9\nseed = 1\n[[factor]]\nkey = \"trajectory.v0\"\nlevels = [0.0, 0.5]\n[[factor]]\nkey = \"trajectory.duration\"\nlevels = [3.0]\n",
    )
    .unwrap();
    let f = file.to_str().unwrap();
    let run = |out: &Path, extra: &[&str]| {
        let mut args = vec!["study", f, "--threads", "2", "--out", out.to_str().unwrap()];
        args.extend_from_slice(extra);
        let o = dualctl(&args);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    };
    let whole = tmp.path().join("whole");
    run(&whole, &[]);
    let dirs: Vec<PathBuf> = (0..3)
        .map(|i| {
            let d = tmp.path().join(format!("s{i}"));
            run(&d, &["--shard", &format!("{i}/3")]);
            d
        })
        .collect();
    let merged = tmp.path().join("merged");
    let refs: Vec<&Path> = dirs.iter().map(PathBuf::as_path).collect();
    let o = merge(&refs, &merged);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let mut compared = 0;
    for f in [
        "study.json",
        "study.csv",
        "pairs.csv",
        "claims.csv",
        "report.md",
    ] {
        assert_eq!(
            fs::read(whole.join(f)).unwrap(),
            fs::read(merged.join(f)).unwrap(),
            "{f}"
        );
        compared += 1;
    }
    for p in ["000", "001"] {
        for f in ["costs.csv", "stats.json", "summary.csv", "report.md"] {
            let (a, b) = (
                whole.join("points").join(p).join(f),
                merged.join("points").join(p).join(f),
            );
            assert_eq!(fs::read(a).unwrap(), fs::read(b).unwrap(), "points/{p}/{f}");
            compared += 1;
        }
    }
    assert_eq!(compared, 13);
    // Another study's shard (another seed): refused, named, nothing written.
    fs::write(
        &file,
        fs::read_to_string(&file)
            .unwrap()
            .replace("seed = 1", "seed = 2"),
    )
    .unwrap();
    let other = tmp.path().join("other");
    run(&other, &["--shard", "1/3"]);
    let out = tmp.path().join("out");
    let o = merge(&[&dirs[0], &other, &dirs[2]], &out);
    assert_usage_error(&o, "is a shard of another study");
    assert!(String::from_utf8_lossy(&o.stderr).contains("other"));
    assert!(!out.exists());
}
