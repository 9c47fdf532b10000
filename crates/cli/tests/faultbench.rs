//! `dualctl faultbench` end to end, on one seed and two controllers.

use std::process::Command;

#[test]
fn faultbench_writes_the_matrix_and_refuses_bad_input_before_any_file() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("fb");
    let o = out.to_str().unwrap();
    let run = |args: &[&str]| {
        Command::new(env!("CARGO_BIN_EXE_dualctl"))
            .args(args)
            .output()
            .unwrap()
    };
    for (args, needle) in [
        (
            &["faultbench", "--controllers", "ntna", "--out", o][..],
            "--controllers ntna",
        ),
        (&["faultbench", "--seeds", "0", "--out", o][..], "--seeds 0"),
        (
            &["faultbench", "--threads", "0", "--out", o][..],
            "--threads 0",
        ),
        (
            &["faultbench", "--blind-stop", "-1", "--out", o][..],
            "--blind-stop",
        ),
    ] {
        let r = run(args);
        let err = String::from_utf8_lossy(&r.stderr);
        assert_eq!(r.status.code(), Some(2), "{err}");
        assert!(err.contains(needle), "{needle}: {err}");
        assert!(!out.exists());
    }
    let r = run(&[
        "faultbench",
        "--seeds",
        "1",
        "--controllers",
        "ekf-dua,ut-dua",
        "--out",
        o,
    ]);
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    for f in [
        "faultbench.csv",
        "faultbench-runs.csv",
        "faultbench.md",
        "faultbench.svg",
        "faultbench.png",
    ] {
        assert!(out.join(f).is_file(), "{f}");
    }
    let cells = std::fs::read_to_string(out.join("faultbench.csv")).unwrap();
    // Header + (the fault-free row + 9 rows x 2 levels) x 2 controllers.
    assert_eq!(cells.lines().count(), 1 + (1 + 9 * 2) * 2);
    assert!(cells.starts_with("fault,level,controller,seeds,diverged,"));
    let runs = std::fs::read_to_string(out.join("faultbench-runs.csv")).unwrap();
    assert_eq!(runs.lines().count(), 1 + (1 + 9 * 2) * 2);
    // Every run of a reset row raised the `resets` flag (the counter is
    // the controller's own record of the reset).
    assert!(
        runs.starts_with(
            "fault,level,controller,seed,diverged,peak_error_m,recovery_s,flagged,flags,plant_changes,plant_change_delay_s\n"
        ),
        "{runs}"
    );
    for line in runs.lines().filter(|l| l.starts_with("resets,")) {
        let flags = line.split(',').nth(8).unwrap();
        assert!(flags.split('+').any(|f| f == "resets"), "{line}");
    }
    let md = std::fs::read_to_string(out.join("faultbench.md")).unwrap();
    assert!(md.contains("| storm | extreme |"), "{md}");
    assert!(md.contains("| none | fault-free |"), "{md}");
    // A second run into the same folder is refused.
    let r = run(&["faultbench", "--seeds", "1", "--out", o]);
    assert_eq!(r.status.code(), Some(2));
}
