//! `analyse` and `write_montecarlo`: Table II's statistics of a costs
//! table (a costs.csv file, a pandas DataFrame, a dict of columns) by the
//! CLI's own analysis (`dualctl_study::analysis`), as its `Analysis`
//! (stats.json, summary.csv, Table II, the figures), and the CLI's
//! Monte Carlo outputs written from it. This room only reads the table
//! into the study layer's rows; every statistic is the study layer's.

use crate::convert::json_to_py;
use crate::errors::{from_study, guard};
use crate::scenario::Scenario;
use dualctl_sim::montecarlo::CostRow;
use dualctl_sim::ControllerKind;
use dualctl_sim::TrialParams;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyFloat, PyInt, PyString};
use std::path::PathBuf;

/// One cell of a costs table, as read.
#[derive(Debug, Clone)]
enum Cell {
    Missing,
    Bool(bool),
    Int(i128),
    Float(f64),
    Text(String),
}

impl Cell {
    fn of(v: &Bound<'_, PyAny>) -> Self {
        if v.is_none() {
            Cell::Missing
        } else if v.is_instance_of::<PyBool>() {
            Cell::Bool(v.extract().unwrap_or(false))
        } else if v.is_instance_of::<PyInt>() {
            v.extract().map_or(Cell::Missing, Cell::Int)
        } else if v.is_instance_of::<PyFloat>() {
            v.extract().map_or(Cell::Missing, Cell::Float)
        } else if v.is_instance_of::<PyString>() {
            Cell::Text(v.extract().unwrap_or_default())
        } else if let Ok(b) = v.extract::<bool>() {
            // numpy.bool_
            Cell::Bool(b)
        } else if let Ok(f) = v.extract::<f64>() {
            Cell::Float(f)
        } else {
            Cell::Text(v.repr().map(|r| r.to_string()).unwrap_or_default())
        }
    }

    fn text(&self) -> String {
        match self {
            Cell::Missing => "None".into(),
            Cell::Bool(b) => if *b { "True" } else { "False" }.into(),
            Cell::Int(i) => i.to_string(),
            Cell::Float(f) => f.to_string(),
            Cell::Text(s) => format!("'{s}'"),
        }
    }
}

/// The columns of a costs table, by name, in order.
struct Table {
    names: Vec<String>,
    columns: Vec<Vec<Cell>>,
}

/// A one-line ValueError about the costs table.
fn bad(text: String) -> PyErr {
    PyValueError::new_err(format!("costs: {text}"))
}

/// The columns `analyse` needs; the others of costs.csv are optional.
const REQUIRED: [&str; 4] = ["trial", "controller", "cost", "diverged"];

impl Table {
    /// A costs.csv file (the CLI's, or any with its header's names; more
    /// columns are allowed).
    fn read(path: &std::path::Path) -> PyResult<Self> {
        use dualctl_study::output::read::{read_text, TABLE_CAP};
        let text = read_text(path, TABLE_CAP, "costs table").map_err(from_study)?;
        let mut lines = text.lines();
        let header = lines.next().ok_or_else(|| {
            bad(format!(
                "'{}' is empty (no header, no rows)",
                path.display()
            ))
        })?;
        let names: Vec<String> = header.split(',').map(|s| s.trim().to_string()).collect();
        let mut columns = vec![Vec::new(); names.len()];
        for (i, line) in lines.enumerate().filter(|(_, l)| !l.trim().is_empty()) {
            let cells: Vec<&str> = line.split(',').collect();
            if cells.len() != names.len() {
                return Err(bad(format!(
                    "'{}' line {}: {} cells, the header has {} columns",
                    path.display(),
                    i + 2,
                    cells.len(),
                    names.len()
                )));
            }
            for (c, cell) in columns.iter_mut().zip(cells) {
                let cell = cell.trim();
                c.push(if cell.is_empty() {
                    Cell::Missing
                } else {
                    Cell::Text(cell.to_string())
                });
            }
        }
        Ok(Self { names, columns })
    }

    /// A pandas DataFrame or a mapping of column name -> sequence (a
    /// MonteCarloResult's costs).
    fn of(obj: &Bound<'_, PyAny>) -> PyResult<Self> {
        let names: Vec<String> = if let Ok(d) = obj.cast::<PyDict>() {
            d.keys()
                .iter()
                .map(|k| k.str().map(|s| s.to_string()))
                .collect::<PyResult<_>>()?
        } else if let Ok(cols) = obj.getattr("columns") {
            cols.try_iter()
                .map_err(|_| bad("its columns cannot be listed".into()))?
                .map(|k| k.and_then(|k| k.str().map(|s| s.to_string())))
                .collect::<PyResult<_>>()?
        } else {
            let t = obj
                .get_type()
                .name()
                .map(|s| s.to_string())
                .unwrap_or_default();
            return Err(bad(format!(
                "got a {t}; must be a pandas DataFrame, a dict of columns or the path of a costs.csv file"
            )));
        };
        let mut columns = Vec::with_capacity(names.len());
        for n in &names {
            if !REQUIRED.contains(&n.as_str()) && !OPTIONAL.contains(&n.as_str()) {
                columns.push(Vec::new());
                continue;
            }
            let col = obj.get_item(n)?;
            let col = match col.getattr("tolist") {
                Ok(f) => f.call0()?,
                Err(_) => col,
            };
            let cells: Vec<Cell> = col
                .try_iter()
                .map_err(|_| bad(format!("column '{n}' is not a sequence")))?
                .map(|v| v.map(|v| Cell::of(&v)))
                .collect::<PyResult<_>>()?;
            columns.push(cells);
        }
        Ok(Self { names, columns })
    }

    fn column(&self, name: &str) -> Option<&[Cell]> {
        self.names
            .iter()
            .position(|n| n == name)
            .map(|i| self.columns[i].as_slice())
    }

    /// The study layer's rows, each cell checked; `custom`: the registered
    /// controllers' names the table may hold besides the built-ins.
    fn rows(&self, custom: &[dualctl_sim::ControllerId]) -> PyResult<Vec<CostRow>> {
        for r in REQUIRED {
            if self.column(r).is_none() {
                return Err(bad(format!(
                    "no column '{r}' (columns: {}; needed: {}, as costs.csv)",
                    self.names.join(", "),
                    REQUIRED.join(", ")
                )));
            }
        }
        let col = |n: &str| self.column(n).unwrap_or(&[]);
        let n = col("trial").len();
        if n == 0 {
            return Err(bad("no rows (an empty table)".into()));
        }
        for c in REQUIRED.iter().chain(OPTIONAL.iter()) {
            if let Some(v) = self.column(c) {
                if v.len() != n {
                    return Err(bad(format!(
                        "column '{c}' has {} rows, 'trial' has {n}",
                        v.len()
                    )));
                }
            }
        }
        let at = |name: &str, i: usize, what: &str, v: &Cell| {
            bad(format!(
                "column '{name}', row {i}: {} is not {what}",
                v.text()
            ))
        };
        let real = |name: &str, i: usize, v: &Cell| -> PyResult<f64> {
            match v {
                Cell::Float(f) => Ok(*f),
                Cell::Int(k) => Ok(*k as f64),
                Cell::Text(s) => s.parse::<f64>().map_err(|_| at(name, i, "a number", v)),
                Cell::Missing => Ok(f64::NAN),
                Cell::Bool(_) => Err(at(name, i, "a number", v)),
            }
        };
        let optional = |name: &str, i: usize| -> PyResult<f64> {
            self.column(name)
                .map_or(Ok(f64::NAN), |c| real(name, i, &c[i]))
        };
        let mut rows = Vec::with_capacity(n);
        for i in 0..n {
            let t = &col("trial")[i];
            let trial = match t {
                Cell::Int(k) => u64::try_from(*k).ok(),
                Cell::Float(f) if f.fract() == 0.0 && *f >= 0.0 && *f < 2f64.powi(63) => {
                    Some(*f as u64)
                }
                Cell::Text(s) => s.parse::<u64>().ok(),
                _ => None,
            }
            .ok_or_else(|| at("trial", i, "a trial number (an integer >= 0)", t))?;
            let c = &col("controller")[i];
            // A built-in's label or name, else a registered controller's
            // name (docs/own-controller.md: an extra row of Table II).
            let controller = match c {
                Cell::Text(s) => ControllerKind::from_label(s)
                    .or_else(|| s.parse().ok())
                    .map(dualctl_sim::ControllerId::from)
                    .or_else(|| custom.iter().find(|c| c.label() == s.as_str()).copied()),
                _ => None,
            }
            .ok_or_else(|| {
                let labels: Vec<&str> = ControllerKind::ALL.iter().map(|k| k.label()).collect();
                at(
                    "controller",
                    i,
                    &format!(
                        "a controller (one of {}{})",
                        labels.join(", "),
                        if custom.is_empty() {
                            String::new()
                        } else {
                            let names: Vec<&str> = custom.iter().map(|c| c.label()).collect();
                            format!(", or of controllers= {}", names.join(", "))
                        }
                    ),
                    c,
                )
            })?;
            let d = &col("diverged")[i];
            let diverged = match d {
                Cell::Bool(b) => Some(*b),
                Cell::Int(0) => Some(false),
                Cell::Int(1) => Some(true),
                Cell::Float(f) if *f == 0.0 => Some(false),
                Cell::Float(f) if *f == 1.0 => Some(true),
                Cell::Text(s) => match s.to_ascii_lowercase().as_str() {
                    "true" | "1" => Some(true),
                    "false" | "0" => Some(false),
                    _ => None,
                },
                _ => None,
            }
            .ok_or_else(|| at("diverged", i, "a flag (true or false)", d))?;
            let cost = real("cost", i, &col("cost")[i])?;
            let who = format!("row {i} (trial {trial}, {})", controller.label());
            if cost.is_nan() {
                return Err(bad(format!(
                    "{who}: cost = nan; must be a number (inf for a diverged run)"
                )));
            }
            if diverged && cost != f64::INFINITY {
                return Err(bad(format!(
                    "{who}: cost = {cost} with diverged = True; a diverged run's cost must be inf (its sum up to the divergence is partial_cost), as in costs.csv"
                )));
            }
            if !diverged && !cost.is_finite() {
                return Err(bad(format!(
                    "{who}: cost = {cost} with diverged = False; must be finite (or diverged = True)"
                )));
            }
            let diverged_at = optional("diverged_at", i)?;
            let partial_cost = match self.column("partial_cost") {
                Some(_) => optional("partial_cost", i)?,
                None => cost,
            };
            rows.push(CostRow {
                trial,
                controller,
                cost,
                params: TrialParams {
                    load_mass: optional("load_mass", i)?,
                    load_offset: optional("load_offset", i)?,
                    friction_r: optional("friction_r", i)?,
                    friction_l: optional("friction_l", i)?,
                },
                max_torque: optional("max_torque", i)?,
                diverged,
                diverged_at: (diverged && diverged_at.is_finite()).then_some(diverged_at),
                partial_cost,
            });
        }
        // The CLI's order (costs.csv is sorted by trial and controller).
        rows.sort_by_key(|r| (r.trial, r.controller));
        if let Some(w) = rows
            .windows(2)
            .find(|w| (w[0].trial, w[0].controller) == (w[1].trial, w[1].controller))
        {
            return Err(bad(format!(
                "trial {} of {} appears twice; must be one row per trial and controller",
                w[0].trial,
                w[0].controller.label()
            )));
        }
        Ok(rows)
    }
}

/// The optional columns of costs.csv (read when present).
const OPTIONAL: [&str; 7] = [
    "load_mass",
    "load_offset",
    "friction_r",
    "friction_l",
    "max_torque",
    "diverged_at",
    "partial_cost",
];

/// The rows of `costs`: a path (str or os.PathLike) of a costs.csv file,
/// a pandas DataFrame or a dict of columns.
fn rows_of(
    costs: &Bound<'_, PyAny>,
    custom: &[dualctl_sim::ControllerId],
) -> PyResult<Vec<CostRow>> {
    let table = if costs.is_instance_of::<PyString>() || costs.hasattr("__fspath__")? {
        let path: PathBuf = costs.extract()?;
        Table::read(&path)?
    } else {
        Table::of(costs)?
    };
    table.rows(custom)
}

/// The names of `controllers=` (registered controllers a costs table may
/// hold), checked as a registration checks them (a ValueError).
fn custom_ids(controllers: Option<Vec<String>>) -> PyResult<Vec<dualctl_sim::ControllerId>> {
    controllers
        .unwrap_or_default()
        .iter()
        .map(|n| {
            dualctl_sim::ControllerId::custom(n)
                .map_err(|e| pyo3::exceptions::PyValueError::new_err(format!("controllers: {e}")))
        })
        .collect()
}

/// Table II's statistics of a costs table (dualctl.analyse).
#[pyclass(module = "dualctl._dualctl", frozen, name = "Analysis")]
pub struct PyAnalysis {
    analysis: dualctl_study::analysis::Analysis,
    meta: serde_json::Value,
    faults: Vec<String>,
    /// The number of trials in the table.
    #[pyo3(get)]
    trials: u64,
}

impl PyAnalysis {
    fn stats_value(&self) -> serde_json::Value {
        serde_json::to_value(self.analysis.to_json_with_faults(&self.faults))
            .unwrap_or(serde_json::Value::Null)
    }
}

#[pymethods]
impl PyAnalysis {
    /// stats.json as a dict (the CLI's schema).
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        json_to_py(py, &self.stats_value())
    }

    /// stats.json's text, byte for byte as dualctl montecarlo writes it.
    fn to_json(&self) -> String {
        let mut s = serde_json::to_string_pretty(&self.analysis.to_json_with_faults(&self.faults))
            .unwrap_or_default();
        s.push('\n');
        s
    }

    /// Table II as dualctl montecarlo prints it.
    #[getter]
    fn table(&self) -> String {
        self.analysis.table_text()
    }

    /// summary.csv's text.
    #[getter]
    fn summary_csv(&self) -> String {
        self.analysis.summary_csv()
    }

    /// report.md's text.
    #[getter]
    fn report(&self) -> String {
        self.analysis.report(&self.meta)
    }

    /// One of dualctl montecarlo's figures (boxplot, means, normality).
    #[pyo3(signature = (kind = None))]
    fn plot(&self, py: Python<'_>, kind: Option<&str>) -> PyResult<crate::figure::Figure> {
        let kind = kind.unwrap_or("boxplot");
        crate::figure::analysis_figure(py, &self.analysis, &self.meta, kind)
    }

    fn _repr_png_<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, pyo3::types::PyBytes>> {
        self.plot(py, Some("boxplot")).map(|f| f.png_bytes(py))
    }

    fn __repr__(&self) -> String {
        format!("Analysis(trials={})", self.trials)
    }
}

/// The analysis of `costs` for the study of `scenario` (its faults and
/// settings, as montecarlo.json, with the table's trials).
fn analysis_of(
    costs: &Bound<'_, PyAny>,
    scenario: Option<&Scenario>,
    controllers: Option<Vec<String>>,
) -> PyResult<PyAnalysis> {
    let rows = rows_of(costs, &custom_ids(controllers)?)?;
    let trials = rows
        .iter()
        .map(|r| r.trial)
        .collect::<std::collections::BTreeSet<_>>()
        .len() as u64;
    let plan = crate::montecarlo::mc_plan(scenario, Some(trials), None)?;
    guard(|| {
        let analysis = dualctl_study::analysis::analyse(&rows).map_err(|e| bad(e.to_string()))?;
        let meta = dualctl_study::montecarlo::fingerprint(&plan).map_err(from_study)?;
        Ok(PyAnalysis {
            analysis,
            meta,
            faults: plan.scenario.faults.clone(),
            trials,
        })
    })
}

/// Table II's statistics of costs (a costs.csv path, a pandas DataFrame
/// or a dict of its columns), by the CLI's analysis: to_dict() is
/// stats.json's dict, to_json() its text; scenario (default: the default
/// one) gives the faults stats.json names and the settings the figures
/// and report name. A bad table: ValueError naming the column, row and
/// value.
#[pyfunction]
#[pyo3(signature = (costs, scenario = None, *, controllers = None))]
pub(crate) fn analyse(
    costs: &Bound<'_, PyAny>,
    scenario: Option<&Scenario>,
    controllers: Option<Vec<String>>,
) -> PyResult<PyAnalysis> {
    analysis_of(costs, scenario, controllers)
}

/// Writes dualctl montecarlo's outputs of costs into folder out (created
/// if missing): summary.csv, stats.json, the boxplot, means and normality
/// figures and report.md, each atomically, as the CLI writes them
/// (costs.csv itself is the caller's). Returns the Analysis. Releases
/// the GIL while writing.
#[pyfunction]
#[pyo3(signature = (costs, out, scenario = None, *, controllers = None))]
pub(crate) fn write_montecarlo(
    py: Python<'_>,
    costs: &Bound<'_, PyAny>,
    out: PathBuf,
    scenario: Option<&Scenario>,
    controllers: Option<Vec<String>>,
) -> PyResult<PyAnalysis> {
    let a = analysis_of(costs, scenario, controllers)?;
    py.detach(|| {
        guard(|| {
            std::fs::create_dir_all(&out).map_err(|e| {
                pyo3::exceptions::PyOSError::new_err(format!(
                    "out = '{}': cannot create the folder: {e}",
                    out.display()
                ))
            })?;
            // The meta with the faults analysis_of read (montecarlo.json's).
            dualctl_study::analysis::write_outputs(&out, &a.analysis, &a.meta).map_err(from_study)
        })
    })?;
    Ok(a)
}
