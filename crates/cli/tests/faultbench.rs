//! `dualctl faultbench` end to end, on one seed and two controllers.

use crate::support::{ok, stderr, Scratch};

#[test]
fn faultbench_writes_the_matrix_and_refuses_bad_input_before_any_file() {
    let t = Scratch::new();
    let out = t.join("fb");
    for (args, needle) in [
        ("--controllers ntna", "--controllers ntna"),
        ("--seeds 0", "--seeds 0"),
        ("--threads 0", "--threads 0"),
        ("--blind-stop -1", "--blind-stop"),
    ] {
        let r = t.run(&format!("faultbench {args} --out fb"));
        let err = stderr(&r);
        assert_eq!(r.status.code(), Some(2), "{err}");
        assert!(err.contains(needle), "{needle}: {err}");
        assert!(!out.exists());
    }
    ok(&t.run("faultbench --seeds 1 --controllers ekf-dua,ut-dua --out fb"));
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
    let r = t.run("faultbench --seeds 1 --out fb");
    assert_eq!(r.status.code(), Some(2));
}
