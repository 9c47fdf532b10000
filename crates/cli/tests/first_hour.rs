//! A new user's first hour (issue 14, CLI items 1-7): full clap usage
//! errors, negative numbers as values, unique default folders, resuming
//! interrupted runs, one spelling per option, no silently ignored option,
//! per-command help.

use std::path::Path;
use std::process::{Command, Output, Stdio};

fn dualctl_in(cwd: &Path, args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_dualctl"))
        .args(args)
        .current_dir(cwd)
        .output()
        .expect("run dualctl")
}

fn dualctl(args: &[&str]) -> Output {
    dualctl_in(Path::new("."), args)
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).to_string()
}

fn stdout(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).to_string()
}

/// Our own validation error: one line naming the value, exit 2.
fn assert_one_line(o: &Output, needle: &str) {
    let err = stderr(o);
    assert_eq!(o.status.code(), Some(2), "stderr: {err}");
    assert_eq!(err.trim_end().lines().count(), 1, "not one line: {err}");
    assert!(err.contains(needle), "'{needle}' not in: {err}");
}

/// A clap usage error: exit 2, what is wrong first, then the fix.
fn assert_usage(o: &Output, needles: &[&str]) {
    let err = stderr(o);
    assert_eq!(o.status.code(), Some(2), "stderr: {err}");
    assert!(err.lines().count() > 1, "cut to one line: {err}");
    for n in needles {
        assert!(err.contains(n), "'{n}' not in: {err}");
    }
    assert!(o.stdout.is_empty());
}

#[test]
fn clap_errors_keep_their_fix() {
    // `dualctl` alone: the help with the list of commands.
    assert_usage(
        &dualctl(&[]),
        &[
            "Usage: dualctl <COMMAND>",
            "simulate",
            "montecarlo",
            "experiment",
        ],
    );
    // The missing required argument is named.
    assert_usage(
        &dualctl(&["simulate"]),
        &[
            "required arguments were not provided",
            "--controller <CONTROLLER>",
        ],
    );
    // The similar-argument tip.
    assert_usage(
        &dualctl(&["simulate", "--controler", "ut-dua"]),
        &[
            "'--controler'",
            "a similar argument exists",
            "'--controller'",
            "Usage:",
        ],
    );
    // The allowed values, and the pointer to --help.
    assert_usage(
        &dualctl(&["experiment", "line-rest"]),
        &["'line-rest'", "tracking, line-reset, all", "--help"],
    );
    assert_usage(
        &dualctl(&["simulate", "--controller", "ut-dua", "--safety", "robustt"]),
        &["'robustt'", "paper", "robust", "--help"],
    );
    // Our own errors stay one line.
    assert_one_line(
        &dualctl(&["simulate", "--controller", "ntna", "--k-d", "1.5"]),
        "invalid --k-d 1.5",
    );
}

#[test]
fn negative_numbers_are_values_with_one_range() {
    let tmp = tempfile::tempdir().unwrap();
    let o = tmp.path().join("run");
    let o = o.to_str().unwrap();
    assert_one_line(
        &dualctl(&[
            "simulate",
            "--controller",
            "ut-dua",
            "--period",
            "-0.05",
            "--out",
            o,
        ]),
        "invalid --period -0.05: must be",
    );
    for cmd in [
        &["simulate", "--controller", "ut-dua"][..],
        &["experiment", "tracking"][..],
    ] {
        for bad in ["-5", "0", "inf", "40000"] {
            let mut args = cmd.to_vec();
            args.extend(["--duration", bad, "--out", o]);
            let out = dualctl(&args);
            assert_one_line(
                &out,
                &format!("invalid --duration {bad}: must be in (0, 36000] s"),
            );
            assert!(
                !stderr(&out).contains("trajectory's own"),
                "{}",
                stderr(&out)
            );
        }
    }
    assert!(!tmp.path().join("run").exists(), "an error wrote something");
}

/// Issue 25, item 18: values starting with `-` that are not plain numbers
/// (`-inf`, `-nan`, `-1/4`, `-0.05,1`) reach their range checks too (clap
/// read them as unknown flags `-i`, `-1`); each flag is covered by the
/// unit test walking the clap definition.
#[test]
fn hyphen_values_reach_their_range_checks() {
    let tmp = tempfile::tempdir().unwrap();
    let o = tmp.path().join("run");
    let o = o.to_str().unwrap();
    for (args, needle) in [
        (
            &["montecarlo", "--shard", "-1/4"][..],
            "--shard -1/4: must be",
        ),
        (
            &["montecarlo", "--period", "-inf"][..],
            "invalid --period -inf: must be in (0, 1] s",
        ),
        (
            &["montecarlo", "--period", "-nan"][..],
            "invalid --period NaN: must be in (0, 1] s",
        ),
        (
            &[
                "simulate",
                "--controller",
                "ut-dua",
                "--friction",
                "-0.05,1",
            ][..],
            "invalid --friction",
        ),
        (&["sweep", "q3", "--from", "-inf"][..], "--from"),
    ] {
        let mut a = args.to_vec();
        a.extend(["--out", o]);
        let out = dualctl(&a);
        let err = stderr(&out);
        assert_eq!(out.status.code(), Some(2), "{a:?}: {err}");
        assert!(!err.contains("unexpected argument"), "{a:?}: {err}");
        assert!(
            err.lines().next().unwrap_or("").contains(needle),
            "{a:?}: '{needle}' not in {err}"
        );
    }
    assert!(!tmp.path().join("run").exists(), "an error wrote something");
}

#[test]
fn default_folders_do_not_clash() {
    let tmp = tempfile::tempdir().unwrap();
    for seed in ["1", "2", "3"] {
        let o = dualctl_in(
            tmp.path(),
            &[
                "simulate",
                "--controller",
                "ut-dua",
                "--seed",
                seed,
                "--duration",
                "1",
            ],
        );
        assert!(o.status.success(), "seed {seed}: {}", stderr(&o));
    }
    let dirs: Vec<_> = std::fs::read_dir(tmp.path().join("runs"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .collect();
    assert_eq!(dirs.len(), 3, "{dirs:?}");
    for d in &dirs {
        assert!(d.join("timeseries.csv").is_file(), "{d:?}");
    }
}

/// Starts `args`, waits until `file` holds more than `lines` lines (an
/// event, not a time), and kills the process.
fn kill_when(args: &[&str], file: &Path, lines: usize) {
    let mut child = Command::new(env!("CARGO_BIN_EXE_dualctl"))
        .args(args)
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    loop {
        let n = std::fs::read_to_string(file).map_or(0, |t| t.lines().count());
        if n > lines {
            break;
        }
        if let Some(status) = child.try_wait().unwrap() {
            panic!("finished ({status}) before it could be interrupted");
        }
        std::thread::yield_now();
    }
    child.kill().unwrap();
    child.wait().unwrap();
}

#[test]
fn an_interrupted_montecarlo_suggests_resume() {
    let tmp = tempfile::tempdir().unwrap();
    let m = tmp.path().join("m");
    let ms = m.to_str().unwrap();
    let args = [
        "montecarlo",
        "--trials",
        "100000",
        "--duration",
        "1",
        "--out",
        ms,
    ];
    kill_when(&args, &m.join("costs.partial.csv"), 1);
    let o = dualctl(&args);
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("dualctl montecarlo --resume"), "{err}");
    assert_eq!(err.trim_end().lines().count(), 1, "{err}");
    // A command that cannot resume it names the one that can.
    let o = dualctl(&["compare", "--out", ms]);
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("`dualctl montecarlo --resume`"), "{err}");
}

#[test]
fn experiment_shows_progress_and_resumes_per_seed() {
    let tmp = tempfile::tempdir().unwrap();
    let d = |s: &str| tmp.path().join(s).to_string_lossy().to_string();
    let base = [
        "experiment",
        "line-reset",
        "--seeds",
        "40",
        "--duration",
        "1",
        "--reset-time",
        "0.5",
        "--out",
    ];
    let args = |out: &str| {
        let mut a = base.to_vec();
        a.push(out);
        a.iter().map(|s| s.to_string()).collect::<Vec<_>>()
    };
    let run = |a: &[String]| dualctl(&a.iter().map(String::as_str).collect::<Vec<_>>());
    // Uninterrupted, with progress on stderr.
    let full = d("full");
    let o = run(&args(&full));
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("experiment line-reset: 40/40 seeds"),
        "no progress: {}",
        stderr(&o)
    );
    assert!(!Path::new(&full).join("seeds.partial.csv").exists());
    // Interrupted once a few seeds are in the journal (2 header lines, 7 rows a seed).
    let part = d("part");
    let owned = args(&part);
    let borrowed: Vec<&str> = owned.iter().map(String::as_str).collect();
    kill_when(
        &borrowed,
        &tmp.path().join("part/seeds.partial.csv"),
        2 + 3 * 7,
    );
    let o = run(&owned);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("--resume"), "{}", stderr(&o));
    let mut resume = owned.clone();
    resume.push("--resume".into());
    let o = run(&resume);
    assert!(o.status.success(), "{}", stderr(&o));
    // The first progress line counts the journal's seeds as done.
    let first = stderr(&o)
        .lines()
        .find(|l| l.starts_with("experiment line-reset: "))
        .map(str::to_string)
        .unwrap_or_default();
    let done: u64 = first
        .trim_start_matches("experiment line-reset: ")
        .split('/')
        .next()
        .and_then(|n| n.parse().ok())
        .unwrap_or(0);
    assert!(done >= 3, "resume ran every seed again: {first}");
    let read = |dir: &str| std::fs::read_to_string(Path::new(dir).join("seeds.csv")).unwrap();
    assert_eq!(read(&full), read(&part), "resumed seeds.csv differs");
}

/// `experiment all` interrupted in the line test resumes without running
/// the tracking seeds again (its journal is kept until the run is done).
#[test]
fn experiment_all_resumed_in_the_line_test_keeps_the_tracking_seeds() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("all");
    let o = out.to_str().unwrap();
    let args = [
        "experiment",
        "all",
        "--seeds",
        "30",
        "--duration",
        "1",
        "--reset-time",
        "0.5",
        "--out",
        o,
    ];
    kill_when(&args, &out.join("line-reset/seeds.partial.csv"), 2 + 7);
    let mut resume = args.to_vec();
    resume.push("--resume");
    let r = dualctl(&resume);
    assert!(r.status.success(), "{}", stderr(&r));
    let first = stderr(&r)
        .lines()
        .find(|l| l.starts_with("experiment tracking: "))
        .map(str::to_string)
        .unwrap_or_default();
    assert!(
        first.starts_with("experiment tracking: 30/30"),
        "the tracking seeds ran again: {first:?}\n{}",
        stderr(&r)
    );
    for test in ["tracking", "line-reset"] {
        assert!(!out.join(test).join("seeds.partial.csv").exists(), "{test}");
        assert!(out.join(test).join("seeds.csv").exists(), "{test}");
    }
}

#[test]
fn experiment_takes_safety_like_the_other_commands() {
    let tmp = tempfile::tempdir().unwrap();
    for (flags, dir) in [
        (&["--safety", "Robust"][..], "a"),
        (&["--safety", "ROBUST"][..], "b"),
        (&["--robust"][..], "c"),
    ] {
        let out = tmp.path().join(dir);
        let mut args = vec!["experiment", "tracking", "--duration", "0.2"];
        args.extend(flags);
        args.extend(["--out", out.to_str().unwrap()]);
        let o = dualctl(&args);
        assert!(o.status.success(), "{flags:?}: {}", stderr(&o));
        let j = std::fs::read_to_string(out.join("summary.json")).unwrap();
        assert!(j.contains("\"safety\": \"robust\""), "{flags:?}: {j}");
    }
    let help = stdout(&dualctl(&["experiment", "--help"]));
    assert!(help.contains("--safety"), "{help}");
    assert!(
        !help.contains("--robust"),
        "two spellings in the help: {help}"
    );
    // Other named values are case-insensitive too.
    let out = tmp.path().join("sim");
    let o = dualctl(&[
        "simulate",
        "--controller",
        "UT-DUA",
        "--trajectory",
        "Line",
        "--noise-mode",
        "Output",
        "--duration",
        "0.5",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
}

#[test]
fn line_test_columns_say_what_they_are_measured_from() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("e");
    let o = dualctl(&[
        "experiment",
        "line-reset",
        "--seeds",
        "2",
        "--duration",
        "1",
        "--reset-time",
        "0.5",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let csv = std::fs::read_to_string(out.join("seeds.csv")).unwrap();
    let header = csv.lines().next().unwrap();
    assert!(header.contains(",peak_error_time_s,"), "{header}");
    assert!(header.contains(",recovery_after_reset_s,"), "{header}");
    let text = stdout(&o);
    assert!(
        text.contains("[s, abs]") && text.contains("[s, after reset]"),
        "{text}"
    );
}

#[test]
fn options_are_never_silently_ignored() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("o");
    let o = out.to_str().unwrap();
    assert_one_line(
        &dualctl(&["sweep", "neurons", "--neurons", "8", "--out", o]),
        "--neurons 8",
    );
    for (section, text) in [
        ("robot", "[robot]\nload_mass = 2.0\n"),
        ("controller", "[controller]\nneurons = 8\n"),
    ] {
        let sc = tmp.path().join(format!("{section}.toml"));
        std::fs::write(&sc, text).unwrap();
        let r = dualctl(&[
            "experiment",
            "tracking",
            "--scenario",
            sc.to_str().unwrap(),
            "--out",
            o,
        ]);
        assert_one_line(&r, &format!("[{section}]"));
        assert!(stderr(&r).contains(sc.to_str().unwrap()), "{}", stderr(&r));
    }
    // An [experiment] section (and the default file's untouched sections) is fine.
    let sc = tmp.path().join("experiment.toml");
    std::fs::write(&sc, "[experiment]\nduration = 0.2\n").unwrap();
    let r = dualctl(&[
        "experiment",
        "tracking",
        "--scenario",
        sc.to_str().unwrap(),
        "--out",
        o,
    ]);
    assert!(r.status.success(), "{}", stderr(&r));
    // A fault after the end of the run.
    let o2 = tmp.path().join("o2");
    assert_one_line(
        &dualctl(&[
            "experiment",
            "tracking",
            "--fault",
            "spike@1000",
            "--out",
            o2.to_str().unwrap(),
        ]),
        "spike@1000",
    );
    assert_one_line(
        &dualctl(&[
            "simulate",
            "--controller",
            "ut-dua",
            "--fault",
            "spike@1000",
            "--out",
            o2.to_str().unwrap(),
        ]),
        "spike@1000",
    );
    assert!(!o2.exists());
}

#[test]
fn help_and_summaries_read_right() {
    for (cmd, what) in [
        (&["montecarlo", "--help"][..], "Master seed of the trials"),
        (&["sweep", "q3", "--help"][..], "Master seed of the trials"),
        (&["simulate", "--help"][..], "Seed of the run"),
        (&["compare", "--help"][..], "Seed of the trial"),
    ] {
        let h = stdout(&dualctl(cmd));
        let seed = h.lines().find(|l| l.contains("--seed")).unwrap_or("");
        assert!(seed.contains(what), "{cmd:?}: {seed}");
        if cmd[0] != "compare" {
            assert!(!seed.contains("compare"), "{cmd:?}: {seed}");
        }
    }
    let h = stdout(&dualctl(&["reproduce", "--help"]));
    let trials = h.lines().find(|l| l.contains("--trials")).unwrap();
    assert_eq!(trials.matches("[default:").count(), 1, "{trials}");
    let tmp = tempfile::tempdir().unwrap();
    let sc = tmp.path().join("s.toml");
    std::fs::write(
        &sc,
        "faults = [\"spike@1\"]\n[trajectory]\nkind = \"figure-eight\"\n",
    )
    .unwrap();
    let o = dualctl(&["scenario", "check", sc.to_str().unwrap()]);
    let text = stdout(&o);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(text.contains("figure-eight trajectory"), "{text}");
    assert!(text.contains("1 fault)"), "{text}");
}
