//! A new user's first hour II (issue 27): what the console says is what
//! the results say.

use crate::support::{stderr, stdout, Scratch};

/// Item 13: `simulate` prints the largest torque on one wheel (what
/// `--torque-limit` bounds), not the norm of both wheels, and the pose
/// error with its unit.
#[test]
fn simulate_prints_the_per_wheel_torque_and_units() {
    let t = Scratch::new();
    let o = t.run(
        "simulate --controller ut-hce --duration 2 --torque-limit 6 --initial-error 0.5,0.5,0.5 --out run",
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let out = stdout(&o);
    assert!(out.contains("max pose error "), "{out}");
    assert!(
        out.contains(" m, rad, "),
        "no unit of the pose error: {out}"
    );
    let tau: f64 = out
        .split("max |tau| per wheel ")
        .nth(1)
        .and_then(|r| r.split_whitespace().next())
        .and_then(|v| v.parse().ok())
        .unwrap_or_else(|| panic!("no per-wheel torque: {out}"));
    assert!(tau <= 6.0 + 1e-9, "{tau} above the 6 N m limit: {out}");
    assert!(tau > 5.0, "the limit should be reached here: {out}");
    assert!(out.contains("N m (limit 6 N m)"), "{out}");
}
