//! Memory: what a run kept in memory (`simulate`'s `Run.timeseries`)
//! costs, and what the system can still give this process, so that a run
//! whose result would not fit is refused before it starts (as the CLI's
//! disk check refuses a `timeseries.csv` that would not fit on the disk).

use dualctl_study::output::{ColumnKind, TIMESERIES_KINDS};

/// The most characters of an estimator status name (the `update` column:
/// `"bad-measurement"` has 15); numpy's fixed-width str stores 4 bytes a
/// character.
pub const UPDATE_NAME_CHARS: u64 = 16;

/// Memory left to the rest of the process and the system beside the kept
/// time series (bytes): the interpreter, numpy and the run itself.
pub const MEMORY_MARGIN: u64 = 64 * 1024 * 1024;

/// The bytes of one step kept in `Run.timeseries`: 8 for each float
/// (`float64`) and counter (`int64`) column, 1 for each flag (`bool`);
/// for the text column its
/// 2-byte code while the run goes plus numpy's fixed-width str at the end.
#[must_use]
pub fn bytes_per_step() -> u64 {
    TIMESERIES_KINDS
        .iter()
        .map(|k| match k {
            ColumnKind::Float | ColumnKind::Count => 8,
            ColumnKind::Flag => 1,
            ColumnKind::Text => 2 + 4 * UPDATE_NAME_CHARS,
        })
        .sum()
}

/// The bytes this process can still allocate, where the system tells: the
/// least of `MemAvailable` (`/proc/meminfo`), the cgroup's limit less its
/// usage (reclaimable page cache not counted) and the address-space limit
/// (`ulimit -v`) less the process's size. `None` where none can be read
/// (the run then goes ahead).
#[must_use]
pub fn available_bytes() -> Option<u64> {
    let read = |p: &str| std::fs::read_to_string(p).ok();
    [
        read("/proc/meminfo").and_then(|t| kb_field(&t, "MemAvailable:")),
        cgroup_available(&read),
        address_space_available(&read),
    ]
    .into_iter()
    .flatten()
    .min()
}

/// The value of a `Name:   123 kB` line of a `/proc` file, in bytes.
fn kb_field(text: &str, name: &str) -> Option<u64> {
    let line = text.lines().find(|l| l.starts_with(name))?;
    let kb: u64 = line[name.len()..].split_whitespace().next()?.parse().ok()?;
    Some(kb.saturating_mul(1024))
}

/// cgroup v2: `memory.max` less (`memory.current` less `inactive_file`)
/// of this process's cgroup; `None` without a limit.
fn cgroup_available(read: &dyn Fn(&str) -> Option<String>) -> Option<u64> {
    let own = read("/proc/self/cgroup").and_then(|t| {
        t.lines()
            .find_map(|l| l.strip_prefix("0::").map(|p| p.trim().to_string()))
    });
    let dirs = own
        .map(|p| format!("/sys/fs/cgroup{}", p.trim_end_matches('/')))
        .into_iter()
        .chain(["/sys/fs/cgroup".to_string()]);
    for dir in dirs {
        let Some(max) = read(&format!("{dir}/memory.max")) else {
            continue;
        };
        let max: u64 = max.trim().parse().ok()?; // "max": no limit
        let current: u64 = read(&format!("{dir}/memory.current"))?
            .trim()
            .parse()
            .ok()?;
        let inactive = read(&format!("{dir}/memory.stat"))
            .and_then(|t| {
                t.lines()
                    .find_map(|l| l.strip_prefix("inactive_file ")?.trim().parse().ok())
            })
            .unwrap_or(0u64);
        return Some(max.saturating_sub(current.saturating_sub(inactive)));
    }
    None
}

/// The address-space limit (`/proc/self/limits`, "Max address space")
/// less the process's virtual size (`VmSize`); `None` when unlimited.
fn address_space_available(read: &dyn Fn(&str) -> Option<String>) -> Option<u64> {
    let limits = read("/proc/self/limits")?;
    let line = limits
        .lines()
        .find(|l| l.starts_with("Max address space"))?;
    let soft: u64 = line["Max address space".len()..]
        .split_whitespace()
        .next()?
        .parse()
        .ok()?; // "unlimited"
    let size = read("/proc/self/status").and_then(|t| kb_field(&t, "VmSize:"))?;
    Some(soft.saturating_sub(size))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_step_costs_about_its_fifty_numbers() {
        // 47 numeric columns of 8 bytes (30 floats, 17 counters), 5 flags
        // of 1 byte and the status column: well under the 1 KB a step of
        // the record-per-step representation.
        assert_eq!(bytes_per_step(), 47 * 8 + 5 + 2 + 4 * UPDATE_NAME_CHARS);
        assert!(bytes_per_step() < 500);
    }

    #[test]
    fn every_status_name_fits_the_width_counted() {
        use dualctl_core::UpdateStatus as U;
        // A new status is a compile error here until it is listed.
        let all = |u: U| match u {
            U::NotAdaptive
            | U::FirstStep
            | U::Ran
            | U::SkippedBadMeasurement
            | U::SkippedNumerical
            | U::SkippedDropped
            | U::SkippedFrozen
            | U::SkippedGated
            | U::SkippedTiming
            | U::GateReopened
            | U::Clipped
            | U::Reanchored => u.name().chars().count() as u64,
        };
        for u in [
            U::NotAdaptive,
            U::FirstStep,
            U::Ran,
            U::SkippedBadMeasurement,
            U::SkippedNumerical,
            U::SkippedDropped,
            U::SkippedFrozen,
            U::SkippedGated,
            U::SkippedTiming,
            U::GateReopened,
            U::Clipped,
            U::Reanchored,
        ] {
            assert!(all(u) <= UPDATE_NAME_CHARS, "{}", u.name());
        }
    }

    #[test]
    fn proc_fields_are_read_in_bytes() {
        let meminfo = "MemTotal:       24683520 kB\nMemAvailable:    2000 kB\n";
        assert_eq!(kb_field(meminfo, "MemAvailable:"), Some(2000 * 1024));
        assert_eq!(kb_field(meminfo, "VmSize:"), None);
        let files = |p: &str| -> Option<String> {
            match p {
                "/proc/self/limits" => Some(
                    "Limit                     Soft Limit           Hard Limit           Units\n\
                     Max address space         1073741824           unlimited            bytes\n"
                        .into(),
                ),
                "/proc/self/status" => Some("Name: python\nVmSize:   102400 kB\n".into()),
                "/proc/self/cgroup" => Some("0::/user/a\n".into()),
                "/sys/fs/cgroup/user/a/memory.max" => Some("1000000\n".into()),
                "/sys/fs/cgroup/user/a/memory.current" => Some("700000\n".into()),
                "/sys/fs/cgroup/user/a/memory.stat" => {
                    Some("anon 1\ninactive_file 100000\n".into())
                }
                _ => None,
            }
        };
        assert_eq!(
            address_space_available(&files),
            Some(1_073_741_824 - 102_400 * 1024)
        );
        assert_eq!(cgroup_available(&files), Some(1_000_000 - 600_000));
        let unlimited = |p: &str| -> Option<String> {
            match p {
                "/proc/self/limits" => {
                    Some("Max address space         unlimited  unlimited  bytes\n".into())
                }
                "/proc/self/cgroup" => Some("0::/\n".into()),
                "/sys/fs/cgroup/memory.max" => Some("max\n".into()),
                _ => None,
            }
        };
        assert_eq!(address_space_available(&unlimited), None);
        assert_eq!(cgroup_available(&unlimited), None);
    }

    #[test]
    fn this_machine_reports_some_memory() {
        // Linux always has /proc/meminfo.
        if cfg!(target_os = "linux") {
            assert!(available_bytes().is_some_and(|b| b > 0));
        }
    }
}
