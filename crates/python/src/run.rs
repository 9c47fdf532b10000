//! `simulate` and its `Run`: one closed-loop run of `dualctl_study`,
//! bit-identical to `dualctl simulate`, with what it keeps in memory
//! (`Kept`) checked against the memory available before it starts.

use crate::convert::{data_frame, json_to_py, named, str_array};
use crate::detached::run_detached;
use crate::errors::{from_config, from_study, guard};
use crate::memory;
use crate::robot::Robot;
use crate::scenario::{plan_steps, Scenario};
use dualctl_sim::{ControllerKind, Fault};
use dualctl_study::config::parse_fault;
use dualctl_study::output::{
    timeseries_values, Cell, ColumnKind, TIMESERIES_HEADER, TIMESERIES_KINDS,
};
use dualctl_study::ConfigError as StudyConfigError;
use numpy::PyArray1;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict};
use std::path::{Path, PathBuf};

/// One closed-loop run (dualctl simulate).
#[pyclass(module = "dualctl._dualctl", frozen)]
pub struct Run {
    /// The kind's name.
    #[pyo3(get)]
    kind: String,
    /// The paper's name.
    #[pyo3(get)]
    label: String,
    /// C(k_end), inf if diverged.
    #[pyo3(get)]
    cost: f64,
    /// The cost up to the divergence.
    #[pyo3(get)]
    partial_cost: f64,
    /// Whether the run diverged.
    #[pyo3(get)]
    diverged: bool,
    /// When (s).
    #[pyo3(get)]
    diverged_at: Option<f64>,
    /// Largest pose error norm.
    #[pyo3(get)]
    max_pose_error: f64,
    /// Largest torque norm (N m).
    #[pyo3(get)]
    max_torque: f64,
    /// k_end, the last step's index (the run has k_end + 1 instants).
    #[pyo3(get)]
    k_end: usize,
    /// The control instants taken, k_end + 1: run.json's `steps`.
    #[pyo3(get)]
    instants: usize,
    /// The simulated robot.
    #[pyo3(get)]
    robot: Robot,
    /// The last step's fault counters (run.json's counters).
    #[pyo3(get)]
    counters: Py<PyAny>,
    /// Column -> numpy array (every `every`-th step), None for keep="summary".
    #[pyo3(get)]
    timeseries: Option<Py<PyDict>>,
    /// The timeseries.csv written (out=), or None.
    #[pyo3(get)]
    out: Option<String>,
    /// What the run's figures are drawn from (not a Python attribute).
    drawn: std::sync::Arc<Drawn>,
}

#[pymethods]
impl Run {
    /// timeseries as a pandas.DataFrame (pandas imported only here).
    fn to_pandas<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        match &self.timeseries {
            Some(ts) => data_frame(py, ts),
            None => Err(PyValueError::new_err(match &self.out {
                Some(f) => format!("this run kept no time series (keep=\"summary\"); it is in '{f}': pandas.read_csv reads it"),
                None => "this run kept no time series (keep=\"summary\"); run it with keep=\"all\" or out=".to_string(),
            })),
        }
    }

    /// Deprecated: k_end (run.json's steps is instants); use k_end or
    /// instants.
    #[getter]
    fn steps(&self, py: Python<'_>) -> PyResult<usize> {
        crate::errors::deprecated_steps(py, "Run", self.k_end)
    }

    /// One of the figures `dualctl simulate` writes for this run
    /// (trajectory, errors, health), drawn by the same code: its PNG is
    /// the CLI's KIND.png byte for byte. Releases the GIL while drawing.
    #[pyo3(signature = (kind = None))]
    fn plot(&self, py: Python<'_>, kind: Option<&str>) -> PyResult<crate::figure::Figure> {
        let kind = kind.unwrap_or("trajectory");
        use dualctl_study::simulate::{run_figure, RUN_FIGURES};
        let d = &self.drawn;
        let fig = run_figure(kind, &d.plan, d.kind, &d.faults, &d.records, d.diverged_at)
            .ok_or_else(|| crate::figure::bad_kind(kind, &RUN_FIGURES))?;
        crate::figure::render(py, kind, fig)
    }

    /// The trajectory figure's PNG: a notebook shows a run by evaluating it.
    fn _repr_png_<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, pyo3::types::PyBytes>> {
        self.plot(py, Some("trajectory")).map(|f| f.png_bytes(py))
    }

    fn __repr__(&self) -> String {
        format!(
            "Run({:?}, cost={}, diverged={}, instants={})",
            self.kind,
            self.cost,
            if self.diverged { "True" } else { "False" },
            self.instants
        )
    }
}

/// What a `Run`'s figures are drawn from: the plan, the faults and the
/// records `dualctl simulate` keeps for its figures
/// ([`FigureRecords`](dualctl_study::simulate::FigureRecords)).
pub(crate) struct Drawn {
    plan: dualctl_study::config::Plan,
    kind: ControllerKind,
    faults: Vec<Fault>,
    records: Vec<dualctl_sim::StepRecord>,
    diverged_at: Option<f64>,
}

/// What `simulate` keeps of the time series in memory.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Keep {
    /// Every `every`-th step, in `Run.timeseries`.
    All,
    /// No time series: the cost, the divergence and the counters.
    Summary,
}

/// The allowed values of `keep=`.
const KEEP_ALLOWED: &str =
    "\"all\" (the time series in Run.timeseries, every every-th step) or \"summary\" (no time series)";

/// One column of `Run.timeseries` while the run goes: floats, flags,
/// integers (counters) or the codes of a text column (indices into the
/// names seen). Contiguous, one value a step.
enum Column {
    Real(Vec<f64>),
    Bool(Vec<bool>),
    Int(Vec<i64>),
    Code(Vec<u16>),
}

/// What `simulate` keeps of a run as its records stream by: every
/// `every`-th step's cells as typed columns (none for keep="summary"),
/// and the last step's counters.
struct Kept {
    every: usize,
    k: usize,
    columns: Vec<Column>,
    names: Vec<&'static str>,
    last: Option<dualctl_core::FaultCounters>,
}

impl Kept {
    /// Room for `rows` kept steps when `keep` is all.
    fn new(keep: Keep, every: usize, rows: usize) -> Self {
        let columns = match keep {
            Keep::Summary => Vec::new(),
            Keep::All => TIMESERIES_KINDS
                .iter()
                .map(|k| match k {
                    ColumnKind::Float => Column::Real(Vec::with_capacity(rows)),
                    ColumnKind::Flag => Column::Bool(Vec::with_capacity(rows)),
                    ColumnKind::Count => Column::Int(Vec::with_capacity(rows)),
                    ColumnKind::Text => Column::Code(Vec::with_capacity(rows)),
                })
                .collect(),
        };
        Self {
            every,
            k: 0,
            columns,
            names: Vec::new(),
            last: None,
        }
    }

    fn push(&mut self, r: &dualctl_sim::StepRecord) {
        self.last = Some(r.diagnostics.counters);
        if !self.columns.is_empty() && self.k.is_multiple_of(self.every) {
            for (col, cell) in self.columns.iter_mut().zip(timeseries_values(r)) {
                match (col, cell) {
                    (Column::Real(v), Cell::Real(x)) => v.push(x),
                    (Column::Real(v), Cell::Opt(x)) => v.push(x.unwrap_or(f64::NAN)),
                    (Column::Bool(v), Cell::Flag(b)) => v.push(b),
                    (Column::Int(v), Cell::Count(n)) => {
                        v.push(i64::try_from(n).unwrap_or(i64::MAX))
                    }
                    (Column::Code(v), Cell::Text(s)) => {
                        let i = match self.names.iter().position(|n| *n == s) {
                            Some(i) => i,
                            None => {
                                self.names.push(s);
                                self.names.len() - 1
                            }
                        };
                        v.push(u16::try_from(i).unwrap_or(u16::MAX));
                    }
                    // A cell not of its column's kind (TIMESERIES_KINDS and
                    // timeseries_values agree: dualctl-study tests it).
                    (Column::Real(v), _) => v.push(f64::NAN),
                    (Column::Bool(v), _) => v.push(false),
                    (Column::Int(v), _) => v.push(-1),
                    (Column::Code(v), _) => v.push(u16::MAX),
                }
            }
        }
        self.k += 1;
    }

    /// The kept columns as numpy arrays (moved, not copied), or None for
    /// keep="summary".
    fn into_dict(self, py: Python<'_>) -> PyResult<Option<Bound<'_, PyDict>>> {
        if self.columns.is_empty() {
            return Ok(None);
        }
        let d = PyDict::new(py);
        let names = str_array(py, &self.names)?;
        for (name, col) in TIMESERIES_HEADER.iter().zip(self.columns) {
            match col {
                Column::Real(mut v) => {
                    v.shrink_to_fit();
                    d.set_item(name, PyArray1::from_vec(py, v))?;
                }
                Column::Bool(mut v) => {
                    v.shrink_to_fit();
                    d.set_item(name, PyArray1::from_vec(py, v))?;
                }
                Column::Int(mut v) => {
                    v.shrink_to_fit();
                    d.set_item(name, PyArray1::from_vec(py, v))?;
                }
                Column::Code(v) => {
                    let codes = PyArray1::from_vec(py, v);
                    d.set_item(name, names.get_item(codes)?)?;
                }
            }
        }
        Ok(Some(d))
    }
}

/// A `ConfigError` on argument `key` of `simulate`.
fn refused(key: &str, value: String, allowed: String) -> PyErr {
    from_config(StudyConfigError {
        key: key.into(),
        value,
        allowed,
    })
}

/// `every=`: None, or an integer >= 1 (a bool is not one).
fn every_of(every: Option<&Bound<'_, PyAny>>) -> PyResult<Option<usize>> {
    let Some(e) = every else {
        return Ok(None);
    };
    let bad = || {
        refused(
            "every",
            e.repr()
                .map(|r| r.to_string())
                .unwrap_or_else(|_| "?".into()),
            format!(
                "an integer in [1, {}] (keep every N-th step: 1 keeps them all)",
                usize::MAX
            ),
        )
    };
    if e.is_instance_of::<PyBool>() {
        return Err(bad());
    }
    let n: i128 = e.extract().map_err(|_| bad())?;
    match usize::try_from(n) {
        Ok(n) if n >= 1 => Ok(Some(n)),
        _ => Err(bad()),
    }
}

/// `keep=` (default: "summary" when the run streams to `out=` and keeps
/// no `every`-th step, else "all").
fn keep_of(keep: Option<&str>, out: bool, every: Option<usize>) -> PyResult<Keep> {
    let keep = match keep {
        None if out && every.is_none() => Keep::Summary,
        None | Some("all") => Keep::All,
        Some("summary") => Keep::Summary,
        Some(other) => return Err(refused("keep", format!("{other:?}"), KEEP_ALLOWED.into())),
    };
    if let (Keep::Summary, Some(n)) = (keep, every) {
        return Err(refused(
            "every",
            n.to_string(),
            "left out with keep=\"summary\" (no time series is kept to decimate)".into(),
        ));
    }
    Ok(keep)
}

/// Refuses a run whose kept time series (`rows` steps of `per_step`
/// bytes) would not fit in `available` bytes less [`memory::MEMORY_MARGIN`]:
/// a ConfigError on `every` naming the numbers and the ways out.
fn check_memory(
    rows: u64,
    instants: u64,
    every: usize,
    per_step: u64,
    available: Option<u64>,
) -> PyResult<()> {
    use dualctl_study::error::bytes_text;
    let Some(available) = available else {
        return Ok(());
    };
    let needed = rows.saturating_mul(per_step);
    if needed.saturating_add(memory::MEMORY_MARGIN) <= available {
        return Ok(());
    }
    let room = available.saturating_sub(memory::MEMORY_MARGIN) / per_step.max(1);
    let fits = if room == 0 {
        "no every= fits".to_string()
    } else {
        format!("every >= {} fits", instants.div_ceil(room))
    };
    Err(refused(
        "every",
        every.to_string(),
        format!(
            "large enough for the kept time series to fit in memory: {rows} of the run's {instants} steps at {per_step} B a step take about {}, but only {} are available less a {} margin ({fits}; or pass out= to stream every step to a file, or keep=\"summary\"; nothing was run)",
            bytes_text(needed),
            bytes_text(available),
            bytes_text(memory::MEMORY_MARGIN)
        ),
    ))
}

/// The output file of `out=`: refused if it is a folder, or a file that
/// exists unless `force`; its folder must have room for the whole
/// time series (the CLI's disk check).
fn check_out(out: &Path, force: bool, steps: usize) -> PyResult<()> {
    if out.as_os_str().is_empty() || out.file_name().is_none() {
        return Err(refused(
            "out",
            format!("'{}'", out.display()),
            "the path of the timeseries CSV file to write (nothing was run)".into(),
        ));
    }
    if out.is_dir() {
        return Err(pyo3::exceptions::PyIsADirectoryError::new_err(format!(
            "out = '{}': is a folder; must be the path of the timeseries CSV file to write (nothing was run)",
            out.display()
        )));
    }
    if let Ok(m) = std::fs::symlink_metadata(out) {
        if !m.file_type().is_file() {
            // A device (/dev/null), a pipe or a symbolic link is never
            // replaced by the file renamed over it.
            return Err(PyValueError::new_err(format!(
                "out = '{}': is not a regular file; must be the path of a new or an existing regular file (nothing was run or written)",
                out.display()
            )));
        }
        if !force {
            return Err(pyo3::exceptions::PyFileExistsError::new_err(format!(
                "out = '{}': the file exists; must be a new file, or pass force=True to replace it (nothing was run or written)",
                out.display()
            )));
        }
    }
    let dir = out.parent().unwrap_or(Path::new(""));
    let name = out
        .file_name()
        .map(|n| n.to_string_lossy().to_string())
        .unwrap_or_default();
    dualctl_study::design::space::check_space(
        dir,
        &name,
        dualctl_study::design::space::timeseries_bytes(steps),
    )
    .map_err(from_study)
}

/// One run of controller `kind` on `scenario`, bit-identical to `dualctl
/// simulate`; seed overrides simulation.seed; faults ("spike@10,magnitude=40",
/// as --fault) are added to the scenario's. out: a path to stream every
/// step to, as the CLI's timeseries.csv (atomically; an existing file only
/// with force=True); every: keep every N-th step in Run.timeseries; keep:
/// "all" or "summary" (default "all", or "summary" when out is given and
/// every is not). A kept time series that would not fit in the memory
/// available is refused before the run. Releases the GIL.
#[pyfunction]
#[pyo3(
    signature = (kind, scenario = None, seed = None, faults = Vec::new(), *, out = None, every = None, keep = None, force = false),
    text_signature = "(kind, scenario=None, seed=None, faults=(), *, out=None, every=None, keep=None, force=False)"
)]
#[allow(clippy::too_many_arguments)]
pub(crate) fn simulate(
    py: Python<'_>,
    kind: &str,
    scenario: Option<&Scenario>,
    seed: Option<u64>,
    faults: Vec<String>,
    out: Option<PathBuf>,
    every: Option<&Bound<'_, PyAny>>,
    keep: Option<&str>,
    force: bool,
) -> PyResult<Run> {
    let kind: ControllerKind = named(kind)?;
    let every = every_of(every)?;
    let keep = keep_of(keep, out.is_some(), every)?;
    let every = every.unwrap_or(1);
    let mut sc = Scenario::of(scenario);
    if let Some(s) = seed {
        sc.simulation.seed = s;
    }
    let plan = guard(|| sc.build().map_err(from_config))?;
    let mut all: Vec<Fault> = plan.faults.clone();
    for f in &faults {
        all.push(parse_fault(f).map_err(from_config)?);
    }
    guard(|| {
        plan.scenario.check_faults(&all).map_err(from_config)?;
        dualctl_study::simulate::check(&plan, kind).map_err(from_study)
    })?;
    let steps = plan_steps(&plan)?;
    let instants = steps + 1;
    let rows = match keep {
        Keep::All => instants.div_ceil(every),
        Keep::Summary => 0,
    };
    check_memory(
        rows as u64,
        instants as u64,
        every,
        memory::bytes_per_step(),
        memory::available_bytes(),
    )?;
    if let Some(o) = &out {
        check_out(o, force, steps)?;
    }
    let mut kept = Kept::new(keep, every, rows);
    let mut drawn = dualctl_study::simulate::FigureRecords::new(steps);
    let result = run_detached(py, None, |s| {
        // Ctrl-C (or any signal handler's exception) stops the run at the
        // next step: no file is left, the exception is raised.
        dualctl_study::simulate::run_streamed(&plan, kind, &all, out.as_deref(), &mut |r| {
            kept.push(r);
            drawn.push(r);
            !s.cancelled()
        })
    })?
    .map_err(from_study)?;
    let counters = json_to_py(py, &kept.last.unwrap_or_default())?.unbind();
    let ts = kept.into_dict(py)?;
    Ok(Run {
        kind: kind.name().into(),
        label: kind.label().into(),
        cost: result.cost,
        partial_cost: result.partial_cost,
        diverged: result.diverged_at.is_some(),
        diverged_at: result.diverged_at,
        max_pose_error: result.max_pose_error,
        max_torque: result.max_torque,
        k_end: result.steps.saturating_sub(1),
        instants: result.steps,
        robot: Robot { inner: plan.robot },
        counters,
        timeseries: ts.map(Bound::unbind),
        out: out.map(|o| o.display().to_string()),
        drawn: std::sync::Arc::new(Drawn {
            kind,
            faults: all,
            records: drawn.finish(),
            diverged_at: result.diverged_at,
            plan,
        }),
    })
}
