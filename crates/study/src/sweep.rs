//! Sweeps beyond the paper (`dualctl sweep q3 | neurons | gains`): median
//! and IQR of the cost of EKF-DUA and UT-DUA against one setting, the same
//! trials at every point, each point kept in `points/` so a resumed sweep
//! keeps what is finished.

use crate::analysis::quantile_with_divergence;
use crate::config::{ConfigError, Plan, Scenario, TRIALS, TRIALS_ALLOWED};
use crate::error::{Refusal, Result, StudyError};
use crate::write::{write_atomic, write_json};
use dualctl_core::{KinematicGains, Mode};
use dualctl_plot::{Figure, LinePanel, Series};
use dualctl_sim::controllers::{NEURONS_ALLOWED, SUPPORTED_NEURONS};
use dualctl_sim::sweep::{PointResult, SweepPoint, SweepStudy};
use dualctl_stats::describe;
use serde::Serialize;
use std::fmt::Write as _;
use std::path::Path;

/// The swept setting and its values.
#[derive(Debug, Clone, PartialEq)]
pub enum Sweep {
    /// `Q₃ = c Q₁` for `points` values of `c` from `from` to `to`, each in
    /// `[−1, 0]` (−1: HCE, 0: cautious, −0.8: the paper's dual).
    Q3 {
        /// First `c`.
        from: f64,
        /// Last `c`.
        to: f64,
        /// Number of points, in `[2, 1000]`.
        points: usize,
    },
    /// The network size `L` (dual mode); `κ` follows `3 − N` when the
    /// scenario's `κ` is not 0.
    Neurons(Vec<usize>),
    /// A common factor in `(0, 100]` on the kinematic gains (dual mode).
    Gains(Vec<f64>),
}

/// Options of a sweep.
#[derive(Debug, Clone, PartialEq)]
pub struct SweepOptions {
    /// Trials per point.
    pub trials: u64,
    /// Worker threads (results do not depend on it).
    pub threads: Option<usize>,
    /// Keep the finished points of an interrupted sweep in the folder.
    pub resume: bool,
    /// Discard the folder's earlier sweep.
    pub force: bool,
}

fn bad(key: &str, value: impl std::fmt::Display, allowed: &str) -> StudyError {
    StudyError::Config(ConfigError {
        key: key.to_string(),
        value: value.to_string(),
        allowed: allowed.to_string(),
    })
}

impl Sweep {
    /// The command name (`q3`, `neurons`, `gains`).
    #[must_use]
    pub fn name(&self) -> &'static str {
        match self {
            Sweep::Q3 { .. } => "q3",
            Sweep::Neurons(_) => "neurons",
            Sweep::Gains(_) => "gains",
        }
    }

    /// The axis label.
    #[must_use]
    pub fn label(&self) -> &'static str {
        match self {
            Sweep::Q3 { .. } => "Q3/Q1",
            Sweep::Neurons(_) => "neurons L",
            Sweep::Gains(_) => "gain factor on (k1, k2, k3)",
        }
    }

    /// The validated points on the plan's settings (keys `sweep.from`,
    /// `sweep.to`, `sweep.points`, `sweep.values` in errors).
    pub fn points(&self, plan: &Plan) -> Result<Vec<SweepPoint>> {
        let base = plan.settings;
        let points: Vec<SweepPoint> = match self {
            Sweep::Q3 { from, to, points } => {
                if *points < 2 || *points > 1000 {
                    return Err(bad("sweep.points", points, "in [2, 1000]"));
                }
                for (key, v) in [("sweep.from", from), ("sweep.to", to)] {
                    if !(-1.0..=0.0).contains(v) {
                        return Err(bad(key, v, "in [-1, 0]"));
                    }
                }
                (0..*points)
                    .map(|i| {
                        let c = from + (to - from) * i as f64 / (*points - 1) as f64;
                        SweepPoint {
                            value: c,
                            settings: base,
                            mode: Mode::Weighted(-c),
                        }
                    })
                    .collect()
            }
            Sweep::Neurons(values) => {
                let mut v = Vec::new();
                for &l in values {
                    if !SUPPORTED_NEURONS.contains(&l) {
                        return Err(bad("sweep.values", l, &format!("each {NEURONS_ALLOWED}")));
                    }
                    let mut s = base;
                    s.neurons = l;
                    s.ukf.kappa = if plan.scenario.controller.kappa == 0.0 {
                        0.0
                    } else {
                        3.0 - (5 * l + 2) as f64
                    };
                    v.push(SweepPoint {
                        value: l as f64,
                        settings: s,
                        mode: s.dual_mode(),
                    });
                }
                v
            }
            Sweep::Gains(values) => {
                let mut v = Vec::new();
                for &f in values {
                    if !(f > 0.0 && f.is_finite() && f <= 100.0) {
                        return Err(bad("sweep.values", f, "each in (0, 100]"));
                    }
                    let mut s = base;
                    s.gains = KinematicGains::new(
                        base.gains.k1 * f,
                        base.gains.k2 * f,
                        base.gains.k3 * f,
                    )?;
                    v.push(SweepPoint {
                        value: f,
                        settings: s,
                        mode: s.dual_mode(),
                    });
                }
                v
            }
        };
        if points.is_empty() {
            return Err(bad("sweep.values", "(none)", "at least one value"));
        }
        Ok(points)
    }
}

/// Checks the options (keys `sweep.trials`, `sweep.threads`).
pub fn check_options(o: &SweepOptions) -> Result<()> {
    if !TRIALS.contains(&o.trials) {
        return Err(bad("sweep.trials", o.trials, TRIALS_ALLOWED));
    }
    if o.threads == Some(0) {
        return Err(bad("sweep.threads", 0, ">= 1"));
    }
    Ok(())
}

/// The outcome of a sweep.
#[derive(Debug, Clone)]
pub struct SweepOutcome {
    /// The printed table.
    pub text: String,
    /// Points run.
    pub points: usize,
}

/// `sweep.json`: the settings identity of a sweep, checked on resume (as
/// a JSON value, so key order does not matter).
#[derive(Debug, Clone, Serialize)]
pub struct SweepJson<'a> {
    /// `"sweep q3"`, `"sweep neurons"` or `"sweep gains"`.
    pub command: &'a str,
    /// Trials per point.
    pub trials: u64,
    /// The swept values.
    pub points: Vec<f64>,
    /// The whole scenario.
    pub scenario: &'a Scenario,
}

/// Runs `sweep` of `plan` into `dir`; `progress(i, n, value)` after each point.
pub fn run(
    sweep: &Sweep,
    plan: &Plan,
    options: &SweepOptions,
    dir: &Path,
    progress: &dyn Fn(usize, usize, f64),
) -> Result<SweepOutcome> {
    check_options(options)?;
    let points = sweep.points(plan)?;
    let name = sweep.name();
    let study = SweepStudy {
        trials: options.trials,
        seed: plan.sim.seed,
        trajectory: plan.trajectory.clone(),
        sim: plan.sim,
        ranges: plan.ranges,
    };
    let command = format!("sweep {name}");
    let meta = SweepJson {
        command: &command,
        trials: options.trials,
        points: points.iter().map(|p| p.value).collect(),
        scenario: &plan.scenario,
    };
    let meta_path = dir.join("sweep.json");
    if meta_path.exists() {
        let old = std::fs::read_to_string(&meta_path).map_err(StudyError::io(&meta_path))?;
        let same = match (
            serde_json::from_str::<serde_json::Value>(&old),
            serde_json::to_value(&meta),
        ) {
            (Ok(old), Ok(new)) => old == new,
            _ => false,
        };
        if !options.resume && !options.force {
            return Err(StudyError::Refused {
                dir: dir.to_path_buf(),
                kind: Refusal::HoldsStudy("sweep"),
            });
        }
        if options.resume && !same {
            return Err(StudyError::Refused {
                dir: dir.to_path_buf(),
                kind: Refusal::SettingsDiffer("sweep"),
            });
        }
        if options.force {
            let _ = std::fs::remove_dir_all(dir.join("points"));
        }
    }
    write_json(&meta_path, &meta)?;
    let points_dir = dir.join("points");
    std::fs::create_dir_all(&points_dir).map_err(StudyError::io(&points_dir))?;
    let mut results = Vec::new();
    for (i, p) in points.iter().enumerate() {
        let file = points_dir.join(format!("{i:03}.csv"));
        let res = match read_point(&file, options.trials) {
            Some(res) => res,
            None => {
                let res = study.run_point(p, options.threads)?;
                write_point(&file, &res)?;
                res
            }
        };
        progress(i + 1, points.len(), p.value);
        results.push((p.value, res));
    }
    let table = summarise(name, &results)?;
    write_atomic(&dir.join("sweep.csv"), table.csv.as_bytes())?;
    dualctl_plot::save(&figure(name, sweep.label(), &table), &dir.join("sweep"))?;
    Ok(SweepOutcome {
        text: table.text,
        points: points.len(),
    })
}

fn write_point(path: &Path, r: &PointResult) -> Result<()> {
    let mut s = String::from("trial,ekf_dua,ut_dua\n");
    for (i, (a, b)) in r.ekf.iter().zip(&r.ut).enumerate() {
        let _ = writeln!(s, "{i},{a},{b}");
    }
    let _ = writeln!(s, "# diverged,{},{}", r.diverged.0, r.diverged.1);
    write_atomic(path, s.as_bytes())
}

fn read_point(path: &Path, trials: u64) -> Option<PointResult> {
    let text = std::fs::read_to_string(path).ok()?;
    let mut ekf = Vec::new();
    let mut ut = Vec::new();
    let mut diverged = (0, 0);
    for line in text.lines().skip(1) {
        let f: Vec<&str> = line.split(',').collect();
        if f.first() == Some(&"# diverged") && f.len() == 3 {
            diverged = (f[1].parse().ok()?, f[2].parse().ok()?);
        } else if f.len() == 3 {
            ekf.push(f[1].parse().ok()?);
            ut.push(f[2].parse().ok()?);
        }
    }
    (ekf.len() as u64 == trials).then_some(PointResult { ekf, ut, diverged })
}

struct Row {
    value: f64,
    scheme: &'static str,
    median: f64,
    q1: f64,
    q3: f64,
}

struct Table {
    rows: Vec<Row>,
    csv: String,
    text: String,
}

fn summarise(name: &str, results: &[(f64, PointResult)]) -> Result<Table> {
    let mut rows = Vec::new();
    let mut csv =
        String::from("parameter,value,scheme,n,median,q1,q3,iqr,mean_log,sd_log,diverged\n");
    let mut text = format!(
        "sweep {name}: median [Q1, Q3] of C(k_end)\n{:>10} {:>34} {:>34}\n",
        "value", "EKF-DUA", "UT-DUA"
    );
    for (v, r) in results {
        let mut line = format!("{v:>10.4}");
        for (scheme, costs, div) in [("EKF", &r.ekf, r.diverged.0), ("UT", &r.ut, r.diverged.1)] {
            // Diverged runs are +∞ in the quartiles; the log moments use
            // the runs that did not diverge.
            let (q1, med, q3) = (
                quantile_with_divergence(costs, 0.25)?,
                quantile_with_divergence(costs, 0.5)?,
                quantile_with_divergence(costs, 0.75)?,
            );
            let logs: Vec<f64> = costs
                .iter()
                .filter(|c| c.is_finite())
                .map(|c| c.max(f64::MIN_POSITIVE).ln())
                .collect();
            let d = describe(&logs).ok();
            let (mean_log, sd_log) = d.map_or((f64::NAN, f64::NAN), |d| (d.mean, d.sd));
            let _ = writeln!(
                csv,
                "{name},{v},{scheme},{},{med},{q1},{q3},{},{},{},{div}",
                costs.len(),
                q3 - q1,
                mean_log,
                sd_log
            );
            let _ = write!(line, "   {med:>10.4e} [{q1:>9.3e}, {q3:>9.3e}]");
            rows.push(Row {
                value: *v,
                scheme,
                median: med,
                q1,
                q3,
            });
        }
        text.push_str(&line);
        text.push('\n');
    }
    Ok(Table { rows, csv, text })
}

fn figure(name: &str, label: &str, t: &Table) -> Figure {
    let mut p = LinePanel::new(
        format!("Cost against {label}: median with the interquartile range"),
        label,
        "C(k_end)",
    )
    .log_y(true);
    for (scheme, colour) in [("EKF", (31, 119, 180)), ("UT", (214, 39, 40))] {
        let pick = |f: &dyn Fn(&Row) -> f64| {
            t.rows
                .iter()
                .filter(|r| r.scheme == scheme)
                .map(|r| (r.value, f(r)))
                .collect::<Vec<_>>()
        };
        p = p
            .with_series(
                Series::line_and_points(format!("{scheme}-DUA median"), pick(&|r| r.median))
                    .with_color(colour),
            )
            .with_series(Series::dashed(format!("{scheme} Q1"), pick(&|r| r.q1)).with_color(colour))
            .with_series(
                Series::dashed(format!("{scheme} Q3"), pick(&|r| r.q3)).with_color(colour),
            );
    }
    Figure::new(format!("dualctl sweep {name}"))
        .with_columns(1)
        .with_panel_size(900, 520)
        .with_panel(p)
}
