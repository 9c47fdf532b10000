//! Output folders and the writers of every result file: CSV time series,
//! JSON provenance, all written to a temporary name and renamed when
//! complete (never a half-written file under its real name).

use crate::error::{Refusal, Result, StudyError};
use dualctl_core::Robot;
use dualctl_sim::StepRecord;
use serde::Serialize;
use std::fs;
use std::io::Write as _;
use std::path::{Path, PathBuf};

/// Writes `bytes` to `path` atomically: a temporary file beside it, synced,
/// then renamed over `path` (and the folder synced), so `path` holds either
/// its old content or the new, never a part.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().to_string())
        .unwrap_or_default();
    let tmp = path.with_file_name(format!(".{name}.tmp-{}", std::process::id()));
    let write = || -> std::io::Result<()> {
        let mut f = fs::File::create(&tmp)?;
        f.write_all(bytes)?;
        f.sync_all()?;
        fs::rename(&tmp, path)?;
        if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
            // Persist the rename; not every platform can open a directory.
            if let Ok(d) = fs::File::open(dir) {
                let _ = d.sync_all();
            }
        }
        Ok(())
    };
    write().map_err(|e| {
        let _ = fs::remove_file(&tmp);
        StudyError::Io {
            path: path.to_path_buf(),
            source: e,
        }
    })
}

/// Writes CSV rows (header first) atomically.
pub fn write_csv<R, I>(path: &Path, header: &[&str], rows: I) -> Result<()>
where
    I: IntoIterator<Item = R>,
    R: IntoIterator,
    R::Item: AsRef<[u8]>,
{
    let mut w = csv::Writer::from_writer(Vec::new());
    let io = |e: csv::Error| StudyError::Io {
        path: path.to_path_buf(),
        source: e.into(),
    };
    w.write_record(header).map_err(io)?;
    for r in rows {
        w.write_record(r).map_err(io)?;
    }
    let bytes = w.into_inner().map_err(|e| StudyError::Io {
        path: path.to_path_buf(),
        source: e.into_error(),
    })?;
    write_atomic(path, &bytes)
}

/// `YYYYmmdd-HHMMSS` (UTC) of the current time.
pub fn timestamp() -> String {
    let secs = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map(|d| d.as_secs() as i64)
        .unwrap_or(0);
    let (days, rem) = (secs.div_euclid(86_400), secs.rem_euclid(86_400));
    // Civil-from-days (H. Hinnant's algorithm).
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z - era * 146_097;
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = doy - (153 * mp + 2) / 5 + 1;
    let m = if mp < 10 { mp + 3 } else { mp - 9 };
    let y = yoe + era * 400 + i64::from(m <= 2);
    format!(
        "{y:04}{m:02}{d:02}-{:02}{:02}{:02}",
        rem / 3600,
        (rem / 60) % 60,
        rem % 60
    )
}

/// Resolves and creates the output directory (`runs/<timestamp>-<name>`
/// by default). Refuses a non-empty directory unless `force`, and a path
/// that is not a directory; a refusal leaves the file system untouched.
pub fn prepare_out_dir(out: Option<&Path>, default_name: &str, force: bool) -> Result<PathBuf> {
    let dir = match out {
        Some(p) => p.to_path_buf(),
        None => PathBuf::from("runs").join(format!("{}-{default_name}", timestamp())),
    };
    let refuse = |kind| StudyError::Refused {
        dir: dir.clone(),
        kind,
    };
    if dir.exists() {
        if !dir.is_dir() {
            return Err(refuse(Refusal::NotADirectory));
        }
        let non_empty = fs::read_dir(&dir)
            .map_err(|e| refuse(Refusal::Unusable(e.to_string())))?
            .next()
            .is_some();
        if non_empty && !force {
            return Err(refuse(Refusal::NotEmpty));
        }
    }
    fs::create_dir_all(&dir).map_err(|e| refuse(Refusal::Unusable(e.to_string())))?;
    // Probe that the directory is writable before any real output.
    let probe = dir.join(".dualctl-write-test");
    fs::write(&probe, b"").map_err(|e| refuse(Refusal::Unusable(format!("not writable: {e}"))))?;
    let _ = fs::remove_file(&probe);
    Ok(dir)
}

/// The column header of every `timeseries*.csv`, on any plant: the run
/// (21 columns), what the plant did with the torque (6: the request, the
/// saturated command, whether it clipped, and `‖p_r − p‖`; on the ideal
/// plant the request is what was delivered), then the per-step health
/// record.
#[rustfmt::skip]
pub const TIMESERIES_HEADER: [&str; 46] = [
    "t", "x", "y", "phi", "nu_r", "nu_l", "nu_r_meas", "nu_l_meas", "x_ref", "y_ref", "phi_ref",
    "nu_c_r", "nu_c_l", "tau_r", "tau_l", "e1", "e2", "e3", "trace_p", "innov_r", "innov_l",
    "tau_req_r", "tau_req_l", "tau_cmd_r", "tau_cmd_l", "plant_saturated", "pose_error",
    "update", "nis", "nis_gate", "p_min_pivot", "gain_cond", "gain_suspect", "saturated",
    "timing_fault", "measurement_fault", "n_bad", "n_dropped", "n_frozen", "n_gated",
    "n_reopened", "n_numerical", "n_timing", "n_saturated", "n_covariance", "n_resets",
];

fn opt(v: Option<f64>) -> String {
    v.map(|x| x.to_string()).unwrap_or_default()
}

/// Writes the per-step records as CSV (floats in shortest round-trip form).
pub fn write_timeseries(path: &Path, records: &[StepRecord]) -> Result<()> {
    write_csv(path, &TIMESERIES_HEADER, records.iter().map(timeseries_row))
}

fn timeseries_row(r: &StepRecord) -> [String; 46] {
    {
        let d = &r.diagnostics;
        [
            r.t.to_string(),
            r.pose[0].to_string(),
            r.pose[1].to_string(),
            r.pose[2].to_string(),
            r.nu[0].to_string(),
            r.nu[1].to_string(),
            r.nu_meas[0].to_string(),
            r.nu_meas[1].to_string(),
            r.reference[0].to_string(),
            r.reference[1].to_string(),
            r.reference[2].to_string(),
            r.nu_command[0].to_string(),
            r.nu_command[1].to_string(),
            r.torque[0].to_string(),
            r.torque[1].to_string(),
            r.error[0].to_string(),
            r.error[1].to_string(),
            r.error[2].to_string(),
            opt(d.trace_p),
            opt(d.innovation.map(|i| i[0])),
            opt(d.innovation.map(|i| i[1])),
            r.torque_requested[0].to_string(),
            r.torque_requested[1].to_string(),
            r.torque_command[0].to_string(),
            r.torque_command[1].to_string(),
            u8::from(r.plant_saturated).to_string(),
            r.pose_error.to_string(),
            d.update.name().to_string(),
            opt(d.nis),
            opt(d.nis_gate),
            opt(d.p_min_pivot),
            opt(d.gain_condition),
            u8::from(d.gain_suspect).to_string(),
            u8::from(d.saturated).to_string(),
            u8::from(d.timing_fault).to_string(),
            u8::from(d.measurement_fault).to_string(),
            d.counters.bad_measurement.to_string(),
            d.counters.dropped.to_string(),
            d.counters.frozen.to_string(),
            d.counters.gated.to_string(),
            d.counters.gate_reopened.to_string(),
            d.counters.numerical.to_string(),
            d.counters.timing.to_string(),
            d.counters.saturated.to_string(),
            d.counters.covariance.to_string(),
            d.counters.resets.to_string(),
        ]
    }
}

/// The robot as written in provenance JSON: the fields of
/// [`RobotParams`](dualctl_core::RobotParams) (`r`, `b`, `d`, `m_c`, `m_w`,
/// `I_c`, `I_w`, `I_m`) beside `"friction": [F_r, F_l]`.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct RobotJson {
    /// The physical parameters, flattened into the object.
    #[serde(flatten)]
    pub params: dualctl_core::RobotParams,
    /// `[F_r, F_l]`.
    pub friction: [f64; 2],
}

impl From<&Robot> for RobotJson {
    fn from(robot: &Robot) -> Self {
        Self {
            params: robot.params,
            friction: [robot.friction.right, robot.friction.left],
        }
    }
}

/// Writes `value` as pretty JSON (with a final newline), atomically.
pub fn write_json<T: Serialize + ?Sized>(path: &Path, value: &T) -> Result<()> {
    let mut s = serde_json::to_string_pretty(value).map_err(|e| StudyError::Io {
        path: path.to_path_buf(),
        source: e.into(),
    })?;
    s.push('\n');
    write_atomic(path, s.as_bytes())
}
