//! The format of `timeseries*.csv`: the 53 columns of one step, their
//! kinds, and the writers of a whole run or a streamed one.

use crate::atomic::CsvFile;
use crate::error::Result;
use dualctl_sim::StepRecord;
use std::path::Path;

/// The column header of every `timeseries*.csv`, on any plant: the run
/// (21 columns), what the plant did with the torque (6: the request, the
/// saturated command, whether it clipped, and `‖p_r − p‖`; on the ideal
/// plant the request is what was delivered), then the per-step health
/// record under the core's names (one name per concept, issue 28): a
/// value or flag of [`StepDiagnostics`](dualctl_core::StepDiagnostics) by
/// its field name (`gain_condition`, `saturated`), a cumulative counter of
/// [`FaultCounters`](dualctl_core::FaultCounters) by its path
/// `counters.<field>` (`counters.saturated`, as `pandas.json_normalize`
/// flattens the diagnostics' JSON): the names of Python's `Diagnostics`,
/// `run.json`'s `counters` and C's `dualctl_counters`.
#[rustfmt::skip]
pub const TIMESERIES_HEADER: [&str; 53] = [
    "t", "x", "y", "phi", "nu_r", "nu_l", "nu_r_meas", "nu_l_meas", "x_ref", "y_ref", "phi_ref",
    "nu_c_r", "nu_c_l", "tau_r", "tau_l", "e1", "e2", "e3", "trace_p", "innov_r", "innov_l",
    "tau_req_r", "tau_req_l", "tau_cmd_r", "tau_cmd_l", "plant_saturated", "pose_error",
    "update", "nis", "nis_gate", "p_min_pivot", "gain_condition", "gain_suspect", "saturated",
    "timing_fault", "measurement_fault", "counters.bad_measurement", "counters.dropped",
    "counters.frozen", "counters.gated", "counters.gate_reopened", "counters.numerical",
    "counters.timing", "counters.saturated", "counters.covariance", "counters.resets",
    "counters.clipped", "counters.pose_rejected", "counters.estimate_resets", "counters.resyncs",
    "counters.hold_expired", "counters.blind_stops", "counters.plant_changes",
];

/// What a column of `timeseries*.csv` holds, for front-ends that load it
/// into typed arrays (Python): [`TIMESERIES_KINDS`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ColumnKind {
    /// A float in shortest round-trip form; empty when absent (NaN).
    Float,
    /// `0` or `1`.
    Flag,
    /// A non-negative integer count.
    Count,
    /// A name (the `update` status).
    Text,
}

/// The kind of each column of [`TIMESERIES_HEADER`], in order.
pub const TIMESERIES_KINDS: [ColumnKind; 53] = {
    use ColumnKind::{Count as C, Flag as B, Float as F, Text as S};
    [
        F, F, F, F, F, F, F, F, F, F, F, F, F, F, F, F, F, F, F, F, F, // the run
        F, F, F, F, B, F, // the plant
        S, F, F, F, F, B, B, B, B, // the step's health
        C, C, C, C, C, C, C, C, C, C, C, C, C, C, C, C, C, // the counters
    ]
};

/// One typed cell of a `timeseries*.csv` row ([`timeseries_values`]); its
/// variant is its column's [`ColumnKind`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Cell {
    /// A float, written in shortest round-trip form ([`ColumnKind::Float`]).
    Real(f64),
    /// A float that may be absent: an empty cell, NaN in an array
    /// ([`ColumnKind::Float`]).
    Opt(Option<f64>),
    /// `0` or `1` ([`ColumnKind::Flag`]).
    Flag(bool),
    /// A counter ([`ColumnKind::Count`]).
    Count(u64),
    /// A name ([`ColumnKind::Text`]).
    Text(&'static str),
}

impl Cell {
    /// The kind of the column the cell belongs to.
    #[must_use]
    pub fn kind(&self) -> ColumnKind {
        match self {
            Self::Real(_) | Self::Opt(_) => ColumnKind::Float,
            Self::Flag(_) => ColumnKind::Flag,
            Self::Count(_) => ColumnKind::Count,
            Self::Text(_) => ColumnKind::Text,
        }
    }

    /// The cell as written in the CSV file.
    #[must_use]
    pub fn text(&self) -> String {
        match self {
            Self::Real(x) => x.to_string(),
            Self::Opt(v) => v.map(|x| x.to_string()).unwrap_or_default(),
            Self::Flag(b) => u8::from(*b).to_string(),
            Self::Count(n) => n.to_string(),
            Self::Text(s) => (*s).to_string(),
        }
    }
}

/// The cells of one `timeseries*.csv` row (see [`TIMESERIES_HEADER`]).
#[must_use]
pub fn timeseries_cells(r: &StepRecord) -> [String; 53] {
    timeseries_row(r)
}

/// Writes the per-step records as CSV (floats in shortest round-trip form).
pub fn write_timeseries(path: &Path, records: &[StepRecord]) -> Result<()> {
    let mut w = TimeseriesFile::create(path)?;
    for r in records {
        w.push(r)?;
    }
    w.commit()
}

/// A `timeseries*.csv` written step by step (memory does not grow with the
/// steps), under a temporary name until [`commit`](Self::commit).
#[derive(Debug)]
pub struct TimeseriesFile(CsvFile);

impl TimeseriesFile {
    /// Claims `path` and writes the header ([`TIMESERIES_HEADER`]).
    pub fn create(path: &Path) -> Result<Self> {
        Ok(Self(CsvFile::create(path, &TIMESERIES_HEADER)?))
    }

    /// Writes the row of one step.
    pub fn push(&mut self, r: &StepRecord) -> Result<()> {
        self.0.row(timeseries_row(r))
    }

    /// Flushes and renames the file over its target.
    pub fn commit(self) -> Result<()> {
        self.0.commit()
    }
}

/// The typed cells of one `timeseries*.csv` row, in the order of
/// [`TIMESERIES_HEADER`]: the one mapping from a [`StepRecord`] to the
/// columns, which the CSV text ([`timeseries_cells`]) and the typed arrays
/// of a front-end (Python's `Run.timeseries`) are both made from.
#[must_use]
pub fn timeseries_values(r: &StepRecord) -> [Cell; 53] {
    let d = &r.diagnostics;
    [
        Cell::Real(r.t),
        Cell::Real(r.pose[0]),
        Cell::Real(r.pose[1]),
        Cell::Real(r.pose[2]),
        Cell::Real(r.nu[0]),
        Cell::Real(r.nu[1]),
        Cell::Real(r.nu_meas[0]),
        Cell::Real(r.nu_meas[1]),
        Cell::Real(r.reference[0]),
        Cell::Real(r.reference[1]),
        Cell::Real(r.reference[2]),
        Cell::Real(r.nu_command[0]),
        Cell::Real(r.nu_command[1]),
        Cell::Real(r.torque[0]),
        Cell::Real(r.torque[1]),
        Cell::Real(r.error[0]),
        Cell::Real(r.error[1]),
        Cell::Real(r.error[2]),
        Cell::Opt(d.trace_p),
        Cell::Opt(d.innovation.map(|i| i[0])),
        Cell::Opt(d.innovation.map(|i| i[1])),
        Cell::Real(r.torque_requested[0]),
        Cell::Real(r.torque_requested[1]),
        Cell::Real(r.torque_command[0]),
        Cell::Real(r.torque_command[1]),
        Cell::Flag(r.plant_saturated),
        Cell::Real(r.pose_error),
        Cell::Text(d.update.name()),
        Cell::Opt(d.nis),
        Cell::Opt(d.nis_gate),
        Cell::Opt(d.p_min_pivot),
        Cell::Opt(d.gain_condition),
        Cell::Flag(d.gain_suspect),
        Cell::Flag(d.saturated),
        Cell::Flag(d.timing_fault),
        Cell::Flag(d.measurement_fault),
        Cell::Count(d.counters.bad_measurement),
        Cell::Count(d.counters.dropped),
        Cell::Count(d.counters.frozen),
        Cell::Count(d.counters.gated),
        Cell::Count(d.counters.gate_reopened),
        Cell::Count(d.counters.numerical),
        Cell::Count(d.counters.timing),
        Cell::Count(d.counters.saturated),
        Cell::Count(d.counters.covariance),
        Cell::Count(d.counters.resets),
        Cell::Count(d.counters.clipped),
        Cell::Count(d.counters.pose_rejected),
        Cell::Count(d.counters.estimate_resets),
        Cell::Count(d.counters.resyncs),
        Cell::Count(d.counters.hold_expired),
        Cell::Count(d.counters.blind_stops),
        Cell::Count(d.counters.plant_changes),
    ]
}

fn timeseries_row(r: &StepRecord) -> [String; 53] {
    timeseries_values(r).map(|c| c.text())
}

#[cfg(test)]
mod tests {
    use super::*;
    use dualctl_scenario::Plan;
    use dualctl_sim::{with_neurons, AnyController, ControllerKind};

    /// The records of a run of `kind` on the plan (as `dualctl_study::simulate::run`
    /// makes them, without faults).
    fn records_of<const L: usize, const N: usize>(
        plan: &Plan,
        kind: ControllerKind,
    ) -> Vec<StepRecord> {
        let z0 = plan.settings.prior_draw::<N>(plan.sim().seed);
        let mut c = AnyController::<L, N>::build(kind, &plan.settings, &plan.robot, z0).unwrap();
        dualctl_sim::run::simulate(&plan.robot, &mut c, &plan.trajectory, &plan.sim())
            .unwrap()
            .records
    }

    /// The health columns are named as the core's fields (issue 28): a
    /// value or flag column holds the [`StepDiagnostics`] field of its
    /// name, a `counters.<field>` column the [`FaultCounters`] field of
    /// that name, checked on a record whose every counter differs.
    ///
    /// [`StepDiagnostics`]: dualctl_core::StepDiagnostics
    /// [`FaultCounters`]: dualctl_core::FaultCounters
    #[test]
    fn health_columns_are_named_as_the_cores_fields() {
        let plan = dualctl_scenario::Scenario::default()
            .with_values([("trajectory.duration", toml::Value::Float(0.2))])
            .unwrap()
            .build()
            .unwrap();
        let mut rec = with_neurons!(
            plan.settings.neurons,
            records_of(&plan, ControllerKind::UtDua)
        )
        .unwrap()
        .pop()
        .unwrap();
        let mut counters = serde_json::to_value(rec.diagnostics.counters).unwrap();
        for (i, v) in counters.as_object_mut().unwrap().values_mut().enumerate() {
            *v = serde_json::Value::from(100 + i as u64);
        }
        rec.diagnostics.counters = serde_json::from_value(counters.clone()).unwrap();
        rec.diagnostics.saturated = true;
        rec.diagnostics.gain_condition = Some(12.5);
        let diagnostics = serde_json::to_value(rec.diagnostics).unwrap();
        let start = TIMESERIES_HEADER
            .iter()
            .position(|h| *h == "update")
            .unwrap();
        let mut seen = 0;
        for ((name, kind), cell) in TIMESERIES_HEADER
            .iter()
            .zip(TIMESERIES_KINDS)
            .zip(timeseries_values(&rec))
            .skip(start)
        {
            let want = match name.strip_prefix("counters.") {
                Some(field) => &counters[field],
                None => &diagnostics[name],
            };
            let got = match cell {
                Cell::Count(n) => serde_json::Value::from(n),
                Cell::Flag(b) => serde_json::Value::from(b),
                Cell::Opt(x) => serde_json::to_value(x).unwrap(),
                Cell::Text(_) => continue, // `update`: the status's name
                Cell::Real(_) => panic!("{name}: no float of the health record is always there"),
            };
            assert_eq!(&got, want, "{name}");
            assert_eq!(
                kind == ColumnKind::Count,
                name.starts_with("counters."),
                "{name}"
            );
            seen += 1;
        }
        assert_eq!(seen, TIMESERIES_HEADER.len() - start - 1);
    }

    /// Every cell of a real run parses as its column's kind, and every
    /// typed value is of its column's kind.
    #[test]
    fn timeseries_cells_parse_as_their_kinds() {
        let plan = dualctl_scenario::Scenario::default()
            .with_values([("trajectory.duration", toml::Value::Float(1.0))])
            .unwrap()
            .build()
            .unwrap();
        for kind in [ControllerKind::UtDua, ControllerKind::Ntna] {
            let records = with_neurons!(plan.settings.neurons, records_of(&plan, kind)).unwrap();
            for rec in &records {
                for (value, k) in timeseries_values(rec).iter().zip(TIMESERIES_KINDS) {
                    assert_eq!(value.kind(), k, "{value:?}");
                }
                for (cell, k) in timeseries_cells(rec).iter().zip(TIMESERIES_KINDS) {
                    match k {
                        ColumnKind::Float => {
                            assert!(cell.is_empty() || cell.parse::<f64>().is_ok(), "{cell}")
                        }
                        ColumnKind::Flag => assert!(cell == "0" || cell == "1", "{cell}"),
                        ColumnKind::Count => assert!(cell.parse::<u64>().is_ok(), "{cell}"),
                        ColumnKind::Text => {
                            assert!(!cell.is_empty() && cell.parse::<f64>().is_err(), "{cell}")
                        }
                    }
                }
            }
        }
    }
}
