//! Issue 13, items 5-9: bounds on the size of a run and on every value,
//! checked before anything is written.

use std::path::Path;
use std::process::{Command, Output};

fn dualctl(dir: &Path, args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_dualctl"))
        .current_dir(dir)
        .args(args)
        .output()
        .expect("run dualctl")
}

/// Exit 2, one line naming `needle`, and nothing in `dir` but what the
/// test put there.
fn refused(dir: &Path, args: &[&str], needle: &str) {
    let before: Vec<_> = std::fs::read_dir(dir).unwrap().collect();
    let out = dualctl(dir, args);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
    assert_eq!(err.trim_end().lines().count(), 1, "not one line: {err}");
    assert!(err.contains(needle), "'{needle}' not in: {err}");
    let after: Vec<_> = std::fs::read_dir(dir).unwrap().collect();
    assert_eq!(
        before.len(),
        after.len(),
        "{args:?} wrote into {}",
        dir.display()
    );
}

#[test]
fn too_many_steps_are_refused_before_any_file() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    // Used to abort with a 14 TB allocation, leaving an empty folder.
    refused(
        d,
        &[
            "simulate",
            "--controller",
            "ekf-dua",
            "--period",
            "1e-9",
            "--out",
            "o",
        ],
        "--period 1e-9",
    );
    // 4e7 steps: beyond the 1e7 a run may have (1e-5 s, 4e6 steps, runs,
    // streamed: see the data tests).
    refused(
        d,
        &[
            "simulate",
            "--controller",
            "ekf-dua",
            "--period",
            "1e-6",
            "--out",
            "o",
        ],
        "at most 10000000 control periods",
    );
}

#[test]
fn scenario_check_refuses_what_a_run_refuses() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    for (name, text, needle) in [
        (
            "eight.toml",
            "[trajectory]\nkind = \"figure-eight\"\nperiod = 1e9\n",
            "trajectory.period",
        ),
        (
            "far.toml",
            "[trajectory]\nkind = \"waypoints\"\nwaypoints = [[0,0,0],[1e11,1,0],[2e11,2,1]]\n",
            "trajectory.waypoints",
        ),
        (
            "long.toml",
            "[trajectory]\nkind = \"waypoints\"\nwaypoints = [[0,0,0],[50000,1,0],[100000,2,1]]\n",
            "trajectory.waypoints",
        ),
    ] {
        std::fs::write(d.join(name), text).unwrap();
        refused(d, &["scenario", "check", name], needle);
        refused(
            d,
            &[
                "simulate",
                "--controller",
                "ut-dua",
                "--scenario",
                name,
                "--out",
                "o",
            ],
            needle,
        );
    }
}

#[test]
fn threads_beyond_the_machine_are_refused() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    refused(
        d,
        &[
            "montecarlo",
            "--trials",
            "4",
            "--threads",
            "1000000000",
            "--out",
            "o",
        ],
        "--threads 1000000000",
    );
    refused(
        d,
        &["reproduce", "--trials", "2", "--threads", "0", "--out", "o"],
        "--threads 0",
    );
}

#[test]
fn absurd_values_are_refused() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    for (args, needle) in [
        (&["--friction", "1e308,0.25"][..], "1e308"),
        (&["--noise-std", "1e300"][..], "--noise-std 1e300"),
    ] {
        let mut all = vec!["simulate", "--controller", "ut-dua", "--out", "o"];
        all.extend_from_slice(args);
        refused(d, &all, needle);
    }
    for (name, text, needle) in [
        (
            "a.toml",
            "[controller]\nalpha = 1e-300\n",
            "controller.alpha = 1e-300",
        ),
        (
            "p.toml",
            "[controller]\np0 = 1e300\nq_rho = 1e300\n",
            "controller.p0 = 1e300",
        ),
    ] {
        std::fs::write(d.join(name), text).unwrap();
        refused(d, &["scenario", "check", name], needle);
    }
}
