//! A new user's first hour (issue 14, CLI items 1-7): full clap usage
//! errors, negative numbers as values, unique default folders, resuming
//! interrupted runs, one spelling per option, no silently ignored option,
//! per-command help.

use crate::support::{bin, dualctl, ok, refused, stderr, stdout, words, Scratch};
use std::process::{Output, Stdio};

/// Our own validation error: one line naming the value, exit 2.
fn assert_one_line(o: &Output, needle: &str) {
    refused(o, &[needle]);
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
    let t = Scratch::new();
    assert_one_line(
        &t.run("simulate --controller ut-dua --period -0.05 --out run"),
        "invalid --period -0.05: must be",
    );
    for cmd in ["simulate --controller ut-dua", "experiment tracking"] {
        for bad in ["-5", "0", "inf", "40000"] {
            let out = t.run(&format!("{cmd} --duration {bad} --out run"));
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
    assert!(!t.join("run").exists(), "an error wrote something");
}

/// Issue 25, item 18: values starting with `-` that are not plain numbers
/// (`-inf`, `-nan`, `-1/4`, `-0.05,1`) reach their range checks too (clap
/// read them as unknown flags `-i`, `-1`); each flag is covered by the
/// unit test walking the clap definition.
#[test]
fn hyphen_values_reach_their_range_checks() {
    let t = Scratch::new();
    for (args, needle) in [
        ("montecarlo --shard -1/4", "--shard -1/4: must be"),
        (
            "montecarlo --period -inf",
            "invalid --period -inf: must be in (0, 1] s",
        ),
        (
            "montecarlo --period -nan",
            "invalid --period NaN: must be in (0, 1] s",
        ),
        (
            "simulate --controller ut-dua --friction -0.05,1",
            "invalid --friction",
        ),
        ("sweep q3 --from -inf", "--from"),
    ] {
        let out = t.run(&format!("{args} --out run"));
        let err = stderr(&out);
        assert_eq!(out.status.code(), Some(2), "{args}: {err}");
        assert!(!err.contains("unexpected argument"), "{args}: {err}");
        assert!(
            err.lines().next().unwrap_or("").contains(needle),
            "{args}: '{needle}' not in {err}"
        );
    }
    assert!(!t.join("run").exists(), "an error wrote something");
}

#[test]
fn default_folders_do_not_clash() {
    let t = Scratch::new();
    for seed in ["1", "2", "3"] {
        let o = t.run(&format!(
            "simulate --controller ut-dua --seed {seed} --duration 1"
        ));
        assert!(o.status.success(), "seed {seed}: {}", stderr(&o));
    }
    let dirs: Vec<_> = std::fs::read_dir(t.join("runs"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .collect();
    assert_eq!(dirs.len(), 3, "{dirs:?}");
    for d in &dirs {
        assert!(d.join("timeseries.csv").is_file(), "{d:?}");
    }
}

/// Starts `dualctl LINE` in `t`, waits until its `file` holds more than
/// `lines` lines (an event, not a time), and kills the process.
fn kill_when(t: &Scratch, line: &str, file: &str, lines: usize) {
    let mut child = bin()
        .current_dir(t.path())
        .args(words(line))
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let file = t.join(file);
    loop {
        let n = std::fs::read_to_string(&file).map_or(0, |t| t.lines().count());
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
    let t = Scratch::new();
    let line = "montecarlo --trials 100000 --duration 1 --out m";
    kill_when(&t, line, "m/costs.partial.csv", 1);
    refused(&t.run(line), &["dualctl montecarlo --resume"]);
    // A command that cannot resume it names the one that can.
    let o = t.run("compare --out m");
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("`dualctl montecarlo --resume`"), "{err}");
}

/// The first line of stderr that starts with `prefix` (or "").
fn first_line(o: &Output, prefix: &str) -> String {
    let err = stderr(o);
    err.lines()
        .find(|l| l.starts_with(prefix))
        .unwrap_or_default()
        .to_string()
}

#[test]
fn experiment_shows_progress_and_resumes_per_seed() {
    let t = Scratch::new();
    let line = |out: &str| {
        format!("experiment line-reset --seeds 40 --duration 1 --reset-time 0.5 --out {out}")
    };
    // Uninterrupted, with progress on stderr.
    let o = t.run(&line("full"));
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("experiment line-reset: 40/40 seeds"),
        "no progress: {}",
        stderr(&o)
    );
    assert!(!t.join("full/seeds.partial.csv").exists());
    // Interrupted once a few seeds are in the journal (2 header lines, 7 rows a seed).
    kill_when(&t, &line("part"), "part/seeds.partial.csv", 2 + 3 * 7);
    let o = t.run(&line("part"));
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("--resume"), "{}", stderr(&o));
    let o = t.run(&format!("{} --resume", line("part")));
    assert!(o.status.success(), "{}", stderr(&o));
    // The first progress line counts the journal's seeds as done.
    let first = first_line(&o, "experiment line-reset: ");
    let done: u64 = first
        .trim_start_matches("experiment line-reset: ")
        .split('/')
        .next()
        .and_then(|n| n.parse().ok())
        .unwrap_or(0);
    assert!(done >= 3, "resume ran every seed again: {first}");
    let read = |dir: &str| std::fs::read_to_string(t.join(dir).join("seeds.csv")).unwrap();
    assert_eq!(read("full"), read("part"), "resumed seeds.csv differs");
}

/// `experiment all` interrupted in the line test resumes without running
/// the tracking seeds again (its journal is kept until the run is done).
#[test]
fn experiment_all_resumed_in_the_line_test_keeps_the_tracking_seeds() {
    let t = Scratch::new();
    let out = t.join("all");
    let line = "experiment all --seeds 30 --duration 1 --reset-time 0.5 --out all";
    kill_when(&t, line, "all/line-reset/seeds.partial.csv", 2 + 7);
    let r = t.run(&format!("{line} --resume"));
    assert!(r.status.success(), "{}", stderr(&r));
    let first = first_line(&r, "experiment tracking: ");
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
    let t = Scratch::new();
    let spellings = ["--safety Robust", "--safety ROBUST", "--robust"];
    for (i, flags) in spellings.iter().enumerate() {
        let dir = format!("s{i}");
        let o = t.run(&format!(
            "experiment tracking --duration 0.2 {flags} --out {dir}"
        ));
        assert!(o.status.success(), "{flags:?}: {}", stderr(&o));
        let j = std::fs::read_to_string(t.join(&dir).join("summary.json")).unwrap();
        assert!(j.contains("\"safety\": \"robust\""), "{flags:?}: {j}");
    }
    let help = stdout(&dualctl(&["experiment", "--help"]));
    assert!(help.contains("--safety"), "{help}");
    assert!(
        !help.contains("--robust"),
        "two spellings in the help: {help}"
    );
    // Other named values are case-insensitive too.
    ok(&t.run(
        "simulate --controller UT-DUA --trajectory Line --noise-mode Output \
         --duration 0.5 --out sim",
    ));
}

#[test]
fn line_test_columns_say_what_they_are_measured_from() {
    let t = Scratch::new();
    let text = ok(&t.run("experiment line-reset --seeds 2 --duration 1 --reset-time 0.5 --out e"));
    let csv = std::fs::read_to_string(t.join("e/seeds.csv")).unwrap();
    let header = csv.lines().next().unwrap();
    assert!(header.contains(",peak_error_time_s,"), "{header}");
    assert!(header.contains(",recovery_after_reset_s,"), "{header}");
    assert!(
        text.contains("[s, abs]") && text.contains("[s, after reset]"),
        "{text}"
    );
}

#[test]
fn options_are_never_silently_ignored() {
    let t = Scratch::new();
    assert_one_line(&t.run("sweep neurons --neurons 8 --out o"), "--neurons 8");
    for (section, text) in [
        ("robot", "[robot]\nload_mass = 2.0\n"),
        ("controller", "[controller]\nneurons = 8\n"),
    ] {
        let sc = format!("{section}.toml");
        t.write(&sc, text);
        let r = t.run(&format!("experiment tracking --scenario {sc} --out o"));
        assert_one_line(&r, &format!("[{section}]"));
        assert!(stderr(&r).contains(&sc), "{}", stderr(&r));
    }
    // An [experiment] section (and the default file's untouched sections) is fine.
    t.write("experiment.toml", "[experiment]\nduration = 0.2\n");
    ok(&t.run("experiment tracking --scenario experiment.toml --out o"));
    // A fault after the end of the run.
    for cmd in ["experiment tracking", "simulate --controller ut-dua"] {
        assert_one_line(
            &t.run(&format!("{cmd} --fault spike@1000 --out o2")),
            "spike@1000",
        );
    }
    assert!(!t.join("o2").exists());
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
    let t = Scratch::new();
    t.write(
        "s.toml",
        "faults = [\"spike@1\"]\n[trajectory]\nkind = \"figure-eight\"\n",
    );
    let text = ok(&t.run("scenario check s.toml"));
    assert!(text.contains("figure-eight trajectory"), "{text}");
    assert!(text.contains("1 fault)"), "{text}");
}
