//! `dualctl study`: a what-if study end to end.

use std::process::{Command, Output};

fn dualctl(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_dualctl"))
        .args(args)
        .output()
        .expect("run dualctl")
}

const STUDY: &str = "base = \"base.toml\"\ntrials = 3\nseed = 5\ndesign = \"full\"\n[[factor]]\nkey = \"trajectory.v0\"\nlevels = [0.0, 1.0]\n[[factor]]\nkey = \"simulation.initial_speed\"\nlevels = [\"rest\", \"reference\"]\n";

fn setup() -> (tempfile::TempDir, String) {
    let tmp = tempfile::tempdir().unwrap();
    std::fs::write(
        tmp.path().join("base.toml"),
        "[trajectory]\nduration = 3.0\n",
    )
    .unwrap();
    let f = tmp.path().join("s.toml");
    std::fs::write(&f, STUDY).unwrap();
    let f = f.to_string_lossy().to_string();
    (tmp, f)
}

#[test]
fn a_full_factorial_writes_every_file_and_resumes() {
    let (tmp, f) = setup();
    let out = tmp.path().join("out");
    let o = out.to_str().unwrap();
    let r = dualctl(&["study", &f, "--out", o]);
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    for name in [
        "study.csv",
        "pairs.csv",
        "claims.csv",
        "report.md",
        "study.json",
        "study-trajectory-v0.svg",
        "study-trajectory-v0.png",
        "study-simulation-initial_speed.png",
    ] {
        assert!(out.join(name).exists(), "{name} missing");
    }
    let lines = |n: &str| {
        std::fs::read_to_string(out.join(n))
            .unwrap()
            .lines()
            .count()
    };
    // 4 points: 8 controllers, 7 pairs, 6 claims each (plus the header).
    assert_eq!(lines("study.csv"), 1 + 4 * 8);
    assert_eq!(lines("pairs.csv"), 1 + 4 * 7);
    assert_eq!(lines("claims.csv"), 1 + 4 * 6);
    let head = std::fs::read_to_string(out.join("study.csv")).unwrap();
    assert!(head.starts_with(
        "point,trajectory.v0,simulation.initial_speed,controller,n,diverged,median,iqr,mean_log\n0,0.0,rest,EKF-HCE,3,"
    ), "{head}");
    // The same trials at every point: the first point's robots are the last's.
    let costs =
        |i: usize| std::fs::read_to_string(out.join(format!("points/{i:03}/costs.csv"))).unwrap();
    let robot = |t: &str| -> Vec<String> {
        t.lines()
            .skip(1)
            .map(|l| l.split(',').skip(3).take(4).collect::<Vec<_>>().join(","))
            .collect()
    };
    assert_eq!(robot(&costs(0)), robot(&costs(3)));
    // Refused without --resume or --force; resumed without rerunning.
    let again = dualctl(&["study", &f, "--out", o]);
    assert_eq!(again.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&again.stderr).contains("--resume"));
    let before = costs(2);
    let resumed = dualctl(&["study", &f, "--out", o, "--resume"]);
    assert!(resumed.status.success());
    assert_eq!(costs(2), before);
    assert_eq!(lines("pairs.csv"), 1 + 4 * 7);
}

#[test]
fn bad_study_files_are_one_line_exit_2_with_file_and_line() {
    let (tmp, f) = setup();
    let out = tmp.path().join("out");
    let o = out.to_str().unwrap();
    for (bad, needle) in [
        (
            STUDY.replace("[0.0, 1.0]", "[0.0, -1.0]"),
            "s.toml:6:1: factor trajectory.v0",
        ),
        (
            STUDY.replace("trajectory.v0", "trajectory.v00"),
            "trajectory.v00",
        ),
        (
            STUDY.replace("\"reference\"", "\"fast\""),
            "simulation.initial_speed",
        ),
        (STUDY.replace("trials = 3", "trials = 1"), "trials = 1"),
        (
            STUDY.replace("design = \"full\"", "design = \"random\""),
            "random",
        ),
    ] {
        std::fs::write(&f, &bad).unwrap();
        let r = dualctl(&["study", &f, "--out", o]);
        let err = String::from_utf8_lossy(&r.stderr);
        assert_eq!(r.status.code(), Some(2), "{err}");
        assert_eq!(err.trim_end().lines().count(), 1, "{err}");
        assert!(err.contains(needle), "'{needle}' not in {err}");
        assert!(!out.exists(), "wrote output for a bad study");
    }
}

/// Issue 25, item 21: resuming a study whose file changed names the first
/// differing setting with both values (it said only "the settings differ").
#[test]
fn a_resume_with_a_changed_study_names_the_setting() {
    let (tmp, f) = setup();
    let out = tmp.path().join("out");
    let o = out.to_str().unwrap();
    let r = dualctl(&["study", &f, "--out", o]);
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    for (changed, needle) in [
        (
            STUDY.replace("seed = 5", "seed = 6"),
            "seed: journal has 5, this run 6",
        ),
        (
            STUDY.replace("[0.0, 1.0]", "[0.0, 2.0]"),
            "factor[0].levels[1]: journal has 1.0, this run 2.0",
        ),
    ] {
        std::fs::write(&f, &changed).unwrap();
        let r = dualctl(&["study", &f, "--out", o, "--resume"]);
        let err = String::from_utf8_lossy(&r.stderr);
        assert_eq!(r.status.code(), Some(2), "{err}");
        assert_eq!(err.trim_end().lines().count(), 1, "{err}");
        assert!(err.contains(needle), "'{needle}' not in {err}");
    }
}
