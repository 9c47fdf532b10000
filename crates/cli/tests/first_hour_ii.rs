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

/// `k` and `n` of the line of `out` that starts (after blanks) with
/// `prefix` and goes on `k of n claims hold`.
fn hold_counts(out: &str, prefix: &str) -> (usize, usize) {
    let line = out
        .lines()
        .map(str::trim)
        .find(|l| l.starts_with(prefix))
        .unwrap_or_else(|| panic!("no line {prefix:?} in: {out}"));
    let rest = &line[prefix.len()..];
    let mut w = rest.split_whitespace();
    let k = w.next().and_then(|v| v.parse().ok());
    assert_eq!(w.next(), Some("of"), "{line}");
    let n = w.next().and_then(|v| v.parse().ok());
    assert!(rest.contains("claims hold"), "{line}");
    (k.unwrap(), n.unwrap())
}

/// Item 2: `reproduce` does not say "reproduced the paper's results"; it
/// says what it regenerated and how many of the claims hold in each
/// reading, the counts of report.md.
#[test]
fn reproduce_counts_the_claims_report_md_checks() {
    let t = Scratch::new();
    let o = t.run("reproduce --trials 4 --out paper");
    assert!(o.status.success(), "{}", stderr(&o));
    let out = stdout(&o);
    assert!(!out.contains("reproduced the paper's results"), "{out}");
    assert!(out.contains("regenerated "), "{out}");
    let report = std::fs::read_to_string(t.join("paper/report.md")).unwrap();
    // The Fig. 5 and Fig. 9 lists, and Table II's default column.
    let (mut k_def, mut n_def) = (0, 0);
    let (mut k_cal, mut n_cal) = (0, 0);
    let (mut k_fit, mut n_fit) = (0, 0);
    for l in report.lines() {
        if l.starts_with("- ") && l.contains(" — **") {
            n_def += 1;
            k_def += usize::from(l.contains(" — **holds**"));
        } else if l.starts_with("| ") && l.matches("| **").count() == 3 {
            let cells: Vec<&str> = l.split(" | ").collect();
            n_def += 1;
            n_cal += 1;
            n_fit += 1;
            k_def += usize::from(cells[1].starts_with("**holds**"));
            k_cal += usize::from(cells[2].starts_with("**holds**"));
            k_fit += usize::from(cells[3].starts_with("**holds**"));
        }
    }
    assert!(
        n_def > 10 && n_cal >= 5 && n_fit == n_cal,
        "{n_def} {n_cal} {n_fit}: {report}"
    );
    assert_eq!(
        hold_counts(&out, "fitted reading: "),
        (k_fit, n_fit),
        "{out}"
    );
    assert_eq!(
        hold_counts(&out, "default reading: "),
        (k_def, n_def),
        "{out}"
    );
    assert_eq!(
        hold_counts(&out, "calibrated reading: "),
        (k_cal, n_cal),
        "{out}"
    );
    assert!(out.contains("report.md"), "{out}");
    // report.md says the same.
    for line in out
        .lines()
        .map(str::trim)
        .filter(|l| l.contains(" reading: "))
    {
        assert!(
            report.contains(&format!("- {line}")),
            "{line} not in report.md"
        );
    }
}

/// The elapsed seconds of the first progress line `PHASE: 0/…`.
fn first_clock(err: &str, phase: &str) -> f64 {
    let line = err
        .lines()
        .find(|l| l.starts_with(&format!("{phase}: 0/")))
        .unwrap_or_else(|| panic!("no {phase} progress from 0 in: {err}"));
    line.rsplit(", ")
        .next()
        .and_then(|t| t.strip_suffix(" s"))
        .and_then(|t| t.parse().ok())
        .unwrap_or_else(|| panic!("no clock in {line}"))
}

/// Item 17: each Monte Carlo of `reproduce` counts its progress from its
/// own start (the calibrated one started at the whole command's clock),
/// and a finished folder, however the command ended, keeps no lock file.
#[test]
fn each_phase_has_its_clock_and_no_lock_is_left() {
    let t = Scratch::new();
    let o = t.run("reproduce --trials 4 --out paper");
    assert!(o.status.success(), "{}", stderr(&o));
    let err = stderr(&o);
    assert_eq!(first_clock(&err, "montecarlo"), 0.0, "{err}");
    assert_eq!(first_clock(&err, "montecarlo-calibrated"), 0.0, "{err}");
    assert_eq!(first_clock(&err, "montecarlo-fitted"), 0.0, "{err}");
    let lock = dualctl_study::output::LOCK_FILE;
    let locks: Vec<_> = walk(&t.join("paper"))
        .into_iter()
        .filter(|p| p.ends_with(lock))
        .collect();
    assert!(locks.is_empty(), "{locks:?}");
    let o = t.run("simulate --controller ut-dua --duration 1 --out run");
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(!t.join("run").join(lock).exists());
    // A stale lock of a killed run (a dead pid) is taken over as before:
    // refused (the folder holds results), the lock file goes.
    std::fs::write(t.join("run").join(lock), "999999999\n").unwrap();
    let o = t.run("simulate --controller ut-dua --duration 1 --out run");
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("not empty"), "{}", stderr(&o));
    assert!(!t.join("run").join(lock).exists(), "{}", stderr(&o));
    std::fs::write(t.join("run").join(lock), "999999999\n").unwrap();
    let o = t.run("simulate --controller ut-dua --duration 1 --out run --force");
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(!t.join("run").join(lock).exists());
}

fn walk(dir: &std::path::Path) -> Vec<std::path::PathBuf> {
    let mut out = Vec::new();
    for e in std::fs::read_dir(dir).unwrap().flatten() {
        let p = e.path();
        if p.is_dir() {
            out.extend(walk(&p));
        } else {
            out.push(p);
        }
    }
    out
}

/// Item 14: the study console names the mode of each UT < EKF count and
/// says which points run the same plan (v0 = 0 makes the initial speed
/// moot: the reference starts at rest either way).
#[test]
fn study_console_names_modes_and_equal_points() {
    let t = Scratch::new();
    t.write("base.toml", "[trajectory]\nduration = 3.0\n");
    t.write(
        "s.toml",
        "base = \"base.toml\"\ntrials = 3\nseed = 5\ndesign = \"full\"\n[[factor]]\nkey = \"trajectory.v0\"\nlevels = [0.0, 1.0]\n[[factor]]\nkey = \"simulation.initial_speed\"\nlevels = [\"rest\", \"reference\"]\n",
    );
    let o = t.run("study s.toml --out out");
    assert!(o.status.success(), "{}", stderr(&o));
    let out = stdout(&o);
    let point0 = out
        .lines()
        .find(|l| l.starts_with("point 0 "))
        .unwrap_or_else(|| panic!("{out}"));
    for m in ["UT < EKF in HCE ", ", CAU ", ", DUA "] {
        assert!(point0.contains(m), "{m:?} not in {point0}");
    }
    // Points: (0, rest), (0, reference), (1, rest), (1, reference).
    let same: Vec<&str> = out
        .lines()
        .filter(|l| l.contains("the same plan"))
        .collect();
    assert_eq!(same.len(), 1, "{out}");
    assert!(
        same[0].starts_with("point 1 runs the same plan as point 0")
            && same[0].contains("simulation.initial_speed = reference vs rest"),
        "{}",
        same[0]
    );
    let report = std::fs::read_to_string(t.join("out/report.md")).unwrap();
    assert!(report.contains(same[0]), "{report}");
    // They are the same: the same costs.
    let costs = |i: usize| {
        std::fs::read_to_string(t.join(&format!("out/points/{i:03}/costs.csv"))).unwrap()
    };
    assert_eq!(costs(0), costs(1));
    assert_ne!(costs(0), costs(3));
}

/// Item 14 (figure): a study draws what it asks, UT against EKF: the
/// median paired cost ratio UT/EKF of each mode with its 95 % interval
/// against the factor on one axis, the lines ratio = 1 and the paper's
/// ~0.33 marked; the factor's axis has its unit and the figures say what
/// the other factors are held at.
#[test]
fn study_draws_the_ut_ekf_ratio_against_the_factor() {
    let t = Scratch::new();
    t.write("base.toml", "[trajectory]\nduration = 3.0\n");
    t.write(
        "s.toml",
        "base = \"base.toml\"\ntrials = 4\nseed = 5\ndesign = \"full\"\n[[factor]]\nkey = \"trajectory.v0\"\nlevels = [0.0, 1.0]\n[[factor]]\nkey = \"simulation.initial_speed\"\nlevels = [\"rest\", \"reference\"]\n",
    );
    let o = t.run("study s.toml --out out");
    assert!(o.status.success(), "{}", stderr(&o));
    let svg = std::fs::read_to_string(t.join("out/study-trajectory-v0-ratio.svg")).unwrap();
    for want in [
        "paired cost ratio UT/EKF",
        "HCE: UT-HCE / EKF-HCE",
        "CAU: 95 % interval",
        "DUA: UT-DUA / EKF-DUA",
        "ratio 1: UT and EKF alike",
        "about 0.33",
        "trajectory.v0 [m/s]",
        "other factors held at simulation.initial_speed = rest",
    ] {
        assert!(svg.contains(want), "{want:?} not in the ratio figure");
    }
    assert!(t.join("out/study-trajectory-v0-ratio.png").is_file());
    let costs = std::fs::read_to_string(t.join("out/study-trajectory-v0.svg")).unwrap();
    assert!(costs.contains("trajectory.v0 [m/s]"));
    assert!(costs.contains("other factors held at simulation.initial_speed = rest"));
}
