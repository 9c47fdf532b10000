//! What the bench measures in one run: the health counters that rose over
//! the fault-free run, the plant-change alarms, the peak error and the
//! recovery after the fault clears.

use super::*;

/// The health counters that flag a fault (all but `saturated`), by name.
pub const FLAG_COUNTERS: [&str; 19] = [
    "bad_measurement",
    "dropped",
    "frozen",
    "gated",
    "gate_reopened",
    "numerical",
    "timing",
    "gain_suspect",
    "law_singular",
    "torque_fault",
    "covariance",
    "resets",
    "resyncs",
    "hold_expired",
    "pose_rejected",
    "estimate_resets",
    "clipped",
    "blind_stops",
    "plant_changes",
];

/// The counts of [`FLAG_COUNTERS`], in order, read by name from the
/// counters' serialised form (the test `flag_counters_are_every_counter_but_saturated`
/// keeps the names those of every counter but `saturated`).
pub(super) fn flag_counts(c: &FaultCounters) -> [u64; 19] {
    let v = serde_json::to_value(c).expect("FaultCounters serialise");
    FLAG_COUNTERS.map(|name| v[name].as_u64().expect("a counter of FaultCounters"))
}

/// The rise of each of [`FLAG_COUNTERS`] from `onset` to the end of `r`.
pub(super) fn rise_after(r: &SimResult, onset: f64) -> [u64; 19] {
    let at = |pred: &dyn Fn(f64) -> bool| {
        r.records
            .iter()
            .rev()
            .find(|s| pred(s.t))
            .map_or([0; 19], |s| flag_counts(&s.diagnostics.counters))
    };
    let before = at(&|t| t < onset - 1e-9);
    let end = at(&|_| true);
    core::array::from_fn(|i| end[i].saturating_sub(before[i]))
}

/// The counters that rose more in `fault` than in `baseline`, joined by `+`.
pub(super) fn raised(fault: &[u64; 19], baseline: &[u64; 19]) -> String {
    FLAG_COUNTERS
        .iter()
        .zip(fault.iter().zip(baseline))
        .filter(|(_, (f, b))| f > b)
        .map(|(name, _)| *name)
        .collect::<Vec<_>>()
        .join("+")
}

/// The gradual-change alarms of `r` from `onset` on, and the time from
/// `onset` to the first.
pub(super) fn plant_alarms(r: &SimResult, onset: f64) -> (u64, Option<f64>) {
    let after = r.records.iter().filter(|s| s.t >= onset - 1e-9);
    let (mut n, mut first) = (0, None);
    for s in after {
        if s.diagnostics.plant_change {
            n += 1;
            first = first.or(Some(s.t - onset));
        }
    }
    (n, first)
}

pub(super) fn position_error(s: &dualctl_sim::StepRecord) -> f64 {
    (s.reference[0] - s.pose[0]).hypot(s.reference[1] - s.pose[1])
}

/// Peak error after `clears` and the recovery time of `r`.
pub(super) fn after_clearing(r: &SimResult, clears: f64, end: f64) -> (f64, Option<f64>) {
    if r.diverged {
        return (f64::INFINITY, None);
    }
    // A fault that never clears: the whole run counts.
    let from = if clears >= end - 1e-9 { 0.0 } else { clears };
    let after: Vec<_> = r.records.iter().filter(|s| s.t >= from - 1e-9).collect();
    let peak = after
        .iter()
        .map(|s| position_error(s))
        .fold(0.0_f64, f64::max);
    if clears >= end - 1e-9 {
        return (peak, None);
    }
    // The last instant outside the band; recovered if it is not the end.
    let last_out = after.iter().rposition(|s| {
        position_error(s).partial_cmp(&RECOVERY_BAND) != Some(std::cmp::Ordering::Less)
    });
    let recovery = match last_out {
        None => Some(0.0),
        Some(i) if i + 1 < after.len() => Some(after[i + 1].t - clears),
        Some(_) => None,
    };
    (peak, recovery)
}

pub(super) fn median(mut v: Vec<f64>) -> Option<f64> {
    if v.is_empty() {
        return None;
    }
    v.sort_by(f64::total_cmp);
    let n = v.len();
    Some(if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    })
}
