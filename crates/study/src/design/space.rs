//! Disk space: the predicted size of a run's outputs, checked against the
//! free space of the output folder's file system before anything is written.
//!
//! Only the per-step files grow with the run (`timeseries.csv`: one row per
//! control period); everything else is a few kilobytes. The prediction uses
//! [`TIMESERIES_ROW_BYTES`], a measured upper bound of a row, so a run that
//! passes the check does not fill the disk with its own time series.

use crate::error::{Refusal, Result, StudyError};
use std::path::Path;

/// Upper bound of the bytes of one `timeseries.csv` row (53 columns): a
/// row of the default run is about 450 bytes, floats printed in their
/// shortest round-trip form are at most 24 characters, and 30 of the
/// columns are floats (the rest are counters and flags of a few digits).
pub const TIMESERIES_ROW_BYTES: u64 = 800;

/// Room left on the file system beside the predicted outputs (bytes): a run
/// does not leave the disk completely full (the small files of a run, its
/// manifest and figures, fit in it).
pub const SPACE_MARGIN: u64 = 1024 * 1024;

/// The predicted bytes of a `timeseries.csv` of `steps` control periods
/// (header and the `k = 0` row included).
#[must_use]
pub fn timeseries_bytes(steps: usize) -> u64 {
    (steps as u64 + 2).saturating_mul(TIMESERIES_ROW_BYTES)
}

/// The predicted bytes of the `timeseries-*.csv` files of `experiment`
/// `which` on `plan` (one per controller of each test, at the
/// experiments' period `T = 5 ms`).
#[must_use]
pub fn experiment_bytes(which: crate::experiment::Which, plan: &crate::config::Plan) -> u64 {
    use crate::experiment::Which;
    use dualctl_sim::experiment::{
        section_iv_b_controller, LINE_RESET_CONTROLLERS, TRACKING_CONTROLLERS,
    };
    let period = section_iv_b_controller(plan.robot).period;
    let e = &plan.scenario.experiment;
    let bytes = |duration: f64, runs: usize| {
        timeseries_bytes((duration / period).round() as usize).saturating_mul(runs as u64)
    };
    // The baselines add a time series each to both tests (the custom
    // controllers of a library call are not counted: the command line has
    // none).
    let extra = e.baselines.len();
    let tracking = bytes(e.tracking_duration(), TRACKING_CONTROLLERS.len() + extra);
    let line = bytes(e.line_duration(), LINE_RESET_CONTROLLERS.len() + extra);
    match which {
        Which::Tracking => tracking,
        Which::LineReset => line,
        Which::All => tracking.saturating_add(line),
    }
}

/// Free bytes available to this user on the file system holding `path`
/// (or its nearest existing ancestor), where the platform tells.
#[must_use]
pub fn available_bytes(path: &Path) -> Option<u64> {
    space_of(path).map(|s| s.available)
}

/// What the file system holding a folder offers a run.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Space {
    /// Free bytes available to this user.
    pub available: u64,
    /// Whether it is mounted read-only (nothing can be written, whatever
    /// [`available`](Self::available) says).
    pub read_only: bool,
}

/// [`Space`] of the file system holding `path` (or its nearest existing
/// ancestor), where the platform tells.
#[must_use]
pub fn space_of(path: &Path) -> Option<Space> {
    let mut probe = if path.as_os_str().is_empty() {
        Path::new(".")
    } else {
        path
    };
    while !probe.exists() {
        probe = match probe.parent() {
            Some(p) if !p.as_os_str().is_empty() => p,
            _ => Path::new("."),
        };
    }
    available_on(probe)
}

#[cfg(unix)]
fn available_on(path: &Path) -> Option<Space> {
    let s = rustix::fs::statvfs(path).ok()?;
    Some(Space {
        available: s.f_bavail.saturating_mul(s.f_frsize),
        read_only: s.f_flag.contains(rustix::fs::StatVfsMountFlags::RDONLY),
    })
}

#[cfg(not(unix))]
fn available_on(_path: &Path) -> Option<Space> {
    None
}

/// Refuses when `needed` bytes of `file` cannot be written in `dir`: its
/// file system is read-only ([`Refusal::Unusable`], saying so), or
/// `needed` plus [`SPACE_MARGIN`] do not fit in its free space
/// ([`Refusal::NoSpace`], whose words state the margin). Where the file
/// system cannot be read, the run goes ahead (a write that then fails
/// still names its file and leaves no partial file).
pub fn check_space(dir: &Path, file: &str, needed: u64) -> Result<()> {
    check_space_in(dir, file, needed, space_of(dir))
}

/// [`check_space`] against `space`, the file system's [`Space`].
fn check_space_in(dir: &Path, file: &str, needed: u64, space: Option<Space>) -> Result<()> {
    let refuse = |kind| {
        Err(StudyError::Refused {
            dir: dir.to_path_buf(),
            kind,
        })
    };
    match space {
        Some(s) if s.read_only => refuse(Refusal::Unusable(
            "it is on a read-only file system (nothing was written)".into(),
        )),
        Some(s) if needed.saturating_add(SPACE_MARGIN) > s.available => refuse(Refusal::NoSpace {
            file: file.to_string(),
            needed,
            margin: SPACE_MARGIN,
            available: s.available,
        }),
        _ => Ok(()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_run_larger_than_the_disk_is_refused_naming_its_file() {
        let dir = tempfile::tempdir().unwrap();
        let free = available_bytes(dir.path()).expect("statvfs works here");
        assert!(free > 0);
        check_space(dir.path(), "timeseries.csv", 1000).unwrap();
        match check_space(dir.path(), "timeseries.csv", free) {
            Err(StudyError::Refused {
                kind: Refusal::NoSpace { file, needed, .. },
                ..
            }) => {
                assert_eq!(file, "timeseries.csv");
                assert_eq!(needed, free);
            }
            other => panic!("expected a refusal, got {other:?}"),
        }
    }

    /// Issue 25 #13: the refusal states the margin, and a read-only file
    /// system is called read-only, whatever its free space.
    #[test]
    fn the_refusal_states_the_margin_and_read_only_is_read_only() {
        let dir = Path::new("out");
        let space = |available, read_only| {
            Some(Space {
                available,
                read_only,
            })
        };
        let e = check_space_in(dir, "timeseries.csv", 18_000, space(205_000, false)).unwrap_err();
        let text = e.to_string();
        assert!(
            text.contains("18 kB") && text.contains("205 kB") && text.contains("1.0 MB"),
            "{text}"
        );
        assert!(text.contains("kept free"), "{text}");
        let e = check_space_in(dir, "timeseries.csv", 18_000, space(1 << 40, true)).unwrap_err();
        assert!(
            matches!(&e, StudyError::Refused { kind: Refusal::Unusable(w), .. } if w.contains("read-only file system")),
            "{e}"
        );
        check_space_in(
            dir,
            "timeseries.csv",
            18_000,
            space(18_000 + SPACE_MARGIN, false),
        )
        .unwrap();
        check_space_in(dir, "timeseries.csv", 18_000, None).unwrap();
    }

    #[test]
    fn a_folder_not_yet_created_is_measured_on_its_ancestor() {
        let dir = tempfile::tempdir().unwrap();
        let deep = dir.path().join("a/b/c");
        assert_eq!(
            available_bytes(&deep).map(|b| b > 0),
            Some(true),
            "the nearest existing ancestor is measured"
        );
        assert!(!deep.exists());
    }

    #[test]
    fn the_row_bound_holds_for_the_rows_of_a_real_run() {
        // Every adaptive controller on the default run, robust layers on
        // (every diagnostics column filled): the longest row is within the
        // bound the prediction uses.
        let s = crate::config::Scenario::default()
            .with_values([("controller.safety", toml::Value::String("robust".into()))])
            .unwrap();
        let plan = s.build().unwrap();
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("timeseries.csv");
        let mut longest = 0;
        for kind in [
            dualctl_sim::ControllerKind::UtDua,
            dualctl_sim::ControllerKind::EkfHce,
        ] {
            let result = crate::simulate::run(&plan, kind, &[]).unwrap();
            crate::output::write_timeseries(&path, &result.records).unwrap();
            let text = std::fs::read_to_string(&path).unwrap();
            longest = longest.max(text.lines().map(str::len).max().unwrap());
        }
        assert!(
            (longest as u64) < TIMESERIES_ROW_BYTES,
            "longest row {longest} bytes"
        );
        assert!(longest > 200, "the rows were written: {longest}");
        assert_eq!(timeseries_bytes(0), 2 * TIMESERIES_ROW_BYTES);
    }
}
