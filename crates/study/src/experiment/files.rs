//! The files of an experiment: `seeds.csv`, the time series of each run,
//! `summary.json` and the tables of `report.md`.

use super::*;

/// Writes `seeds.csv` (one row per seed and controller), adds the table
/// of per-controller medians to `tables` and returns them as JSON.
pub(super) fn seeds_json(
    dir: &Path,
    per: &[SeedSummaries],
    tables: &mut Vec<Table>,
    which: Which,
) -> Result<SeedsJson> {
    let mut rows = Vec::new();
    for p in per {
        for s in &p.summaries {
            rows.push([
                p.seed.to_string(),
                s.controller.clone(),
                s.peak_error.to_string(),
                s.peak_error_time.to_string(),
                opt(s.recovery_time),
                s.steady_state_error.to_string(),
                s.peak_applied_torque.to_string(),
                s.peak_requested_torque.to_string(),
                s.time_saturated.to_string(),
                s.cost.to_string(),
                s.diverged.to_string(),
            ]);
        }
    }
    write_csv(
        &dir.join("seeds.csv"),
        &[
            "seed",
            "controller",
            "peak_error",
            "peak_error_time_s",
            match which {
                Which::LineReset => "recovery_after_reset_s",
                _ => "recovery_time_s",
            },
            "steady_state_error",
            "peak_applied_torque",
            "peak_requested_torque",
            "time_saturated",
            "cost",
            "diverged",
        ],
        rows,
    )?;
    let agg = aggregate(per);
    let (first, last) = (per[0].seed, per[per.len() - 1].seed);
    tables.push(Table {
        title: format!(
            "Medians over seeds {first}..={last} ({} runs each; lost = steady-state error > {LOST_ERROR} m):",
            per.len()
        ),
        columns: vec![
            ("", ""),
            ("peak err", "[m, rad]"),
            ("steady err", "[m, rad]"),
            ("cost", "[m², rad²]"),
            ("peak ‖τ‖", "[N m]"),
            ("saturated", "[s]"),
            ("lost", ""),
            ("best peak", "in scheme"),
        ],
        rows: agg
            .iter()
            .map(|g| {
                vec![
                    g.controller.clone(),
                    format!("{:.3e}", g.median_peak_error),
                    format!("{:.3e}", g.median_steady_state_error),
                    format!("{:.3e}", g.median_cost),
                    format!("{:.3}", g.median_peak_applied_torque),
                    format!("{:.3}", g.median_time_saturated),
                    g.lost.to_string(),
                    g.best_peak_in_scheme
                        .map_or_else(|| "-".to_string(), |b| b.to_string()),
                ]
            })
            .collect(),
    });
    Ok(SeedsJson {
        seeds: per.iter().map(|p| p.seed).collect(),
        lost_error: LOST_ERROR,
        medians: agg,
        file: "seeds.csv",
    })
}

/// Appends a test's tables to the console text and to the markdown of
/// `experiment all`, and writes them to the test's `report.md`.
pub(super) fn report(
    dir: &Path,
    tables: &[Table],
    text: &mut String,
    markdown: &mut String,
) -> Result<()> {
    if !text.is_empty() {
        text.push('\n');
    }
    let mut md = String::new();
    for t in tables {
        text.push_str(&t.text());
        if !md.is_empty() {
            md.push('\n');
        }
        md.push_str(&t.markdown());
    }
    if !markdown.is_empty() {
        markdown.push('\n');
    }
    markdown.push_str(&md);
    crate::output::write_atomic(&dir.join("report.md"), md.as_bytes())
}

pub(super) fn opt(v: Option<f64>) -> String {
    v.map(|x| x.to_string()).unwrap_or_default()
}

pub(super) fn write_runs(dir: &Path, r: &ExperimentResult) -> Result<()> {
    for run in &r.runs {
        write_timeseries(
            &dir.join(format!("timeseries-{}.csv", file_name(run.kind))),
            &run.outcome.records,
        )?;
    }
    Ok(())
}

/// A run's name in its file name: a built-in's (`ut-dua`, `ce-rls`), a
/// custom controller's as registered.
pub(super) fn file_name(id: ControllerId) -> &'static str {
    match id {
        ControllerId::Builtin(k) => k.name(),
        ControllerId::Custom(n) => n,
    }
}

pub(super) fn pose_array(p: &Pose) -> [f64; 3] {
    [p[0], p[1], p[2]]
}

/// `summary.json` of an experiment: its settings (common to both tests),
/// the test's own block and, with several seeds, their medians.
#[derive(Debug, Clone, Serialize)]
pub(super) struct ExperimentJson {
    pub(super) dualctl_version: &'static str,
    pub(super) command: String,
    pub(super) seed: u64,
    pub(super) controller_settings: ControllerSettingsJson,
    pub(super) plant: PlantJson,
    pub(super) steady_window: f64,
    pub(super) summaries: Vec<Summary>,
    /// The custom controllers' names (issue 29), sorted; not written when
    /// none ran.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub(super) custom_controllers: Vec<&'static str>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub(super) tracking: Option<TrackingJson>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub(super) line_reset: Option<LineResetJson>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub(super) seeds: Option<SeedsJson>,
}

/// The top-level `summary.json` of `experiment all`.
#[derive(Debug, Clone, Default, Serialize)]
pub(super) struct AllSummaries {
    #[serde(skip_serializing_if = "Option::is_none")]
    pub(super) tracking: Option<ExperimentJson>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub(super) line_reset: Option<ExperimentJson>,
}

#[derive(Debug, Clone, Serialize)]
#[allow(non_snake_case)]
pub(super) struct ControllerSettingsJson {
    pub(super) period: f64,
    pub(super) neurons: usize,
    pub(super) ukf: dualctl_core::UkfParams,
    pub(super) estimator: crate::simulate::EstimatorJson,
    Q1: [f64; 2],
    Q2: [f64; 2],
    pub(super) k_d: f64,
    pub(super) kinematic_gains: dualctl_core::KinematicGains,
    pub(super) z0_variance: f64,
    pub(super) applied_torque_report: AppliedTorqueReport,
    /// `"robust"` or `"paper"`.
    pub(super) safety: &'static str,
    #[serde(rename = "nominal_robot (computed torque, labelled NTNA)")]
    pub(super) nominal_robot: RobotJson,
}

#[derive(Debug, Clone, Serialize)]
pub(super) struct PlantJson {
    pub(super) effects: RealisticEffects,
    pub(super) drive_train: DriveTrain,
    pub(super) torque_limit: f64,
    pub(super) no_load_wheel_speed: f64,
    pub(super) lag_time_constant: f64,
    pub(super) inner_rate: f64,
    pub(super) coulomb: [f64; 2],
    pub(super) coulomb_smoothing: f64,
    pub(super) encoder_mode: EncoderMode,
    pub(super) encoder_counts_per_wheel_rev: f64,
    pub(super) speed_quantum: f64,
    pub(super) speed_noise_std: f64,
    pub(super) mismatch: ParameterMismatch,
    pub(super) nominal_robot: RobotJson,
    pub(super) true_robot: RobotJson,
}

#[derive(Debug, Clone, Serialize)]
pub(super) struct TrackingJson {
    pub(super) trajectory: DemandingJson,
    pub(super) initial_error: [f64; 3],
}

#[derive(Debug, Clone, Serialize)]
pub(super) struct DemandingJson {
    pub(super) kind: &'static str,
    #[serde(flatten)]
    pub(super) params: DemandingParams,
}

#[derive(Debug, Clone, Serialize)]
pub(super) struct LineResetJson {
    pub(super) trajectory: LineJson,
    pub(super) reset_time: f64,
    pub(super) reset_step: usize,
    pub(super) reset_variance: f64,
    pub(super) reset_estimate: Option<Vec<f64>>,
    pub(super) reset_covariance: String,
    pub(super) initial_error: [f64; 3],
}

#[derive(Debug, Clone, Serialize)]
pub(super) struct LineJson {
    pub(super) kind: &'static str,
    pub(super) speed: f64,
    pub(super) duration: f64,
}

#[derive(Debug, Clone, Serialize)]
pub(super) struct SeedsJson {
    pub(super) seeds: Vec<u64>,
    pub(super) lost_error: f64,
    pub(super) medians: Vec<Aggregate>,
    pub(super) file: &'static str,
}

impl ExperimentJson {
    pub(super) fn new(
        seed: u64,
        s: &ExperimentSettings,
        plant: &RealisticPlant,
        r: &ExperimentResult,
    ) -> Self {
        let c = &s.controller;
        let p = &s.plant;
        Self {
            dualctl_version: env!("CARGO_PKG_VERSION"),
            command: format!("experiment {}", r.name),
            seed,
            controller_settings: ControllerSettingsJson {
                period: c.period,
                neurons: c.neurons,
                ukf: c.ukf,
                estimator: (&c.estimator).into(),
                Q1: [c.q1[0], c.q1[1]],
                Q2: [c.q2[0], c.q2[1]],
                k_d: c.k_d,
                kinematic_gains: c.gains,
                z0_variance: c.z0_variance,
                applied_torque_report: s.report,
                safety: if c.safety == dualctl_core::SafetyConfig::robust() {
                    "robust"
                } else {
                    "paper"
                },
                nominal_robot: RobotJson::from(&c.nominal),
            },
            plant: PlantJson {
                effects: p.effects,
                drive_train: p.drive,
                torque_limit: p.torque_limit,
                no_load_wheel_speed: p.drive.no_load_wheel_speed(),
                lag_time_constant: p.lag_time_constant,
                inner_rate: p.inner_rate,
                coulomb: [p.coulomb.0, p.coulomb.1],
                coulomb_smoothing: p.coulomb_smoothing,
                encoder_mode: p.encoder_mode,
                encoder_counts_per_wheel_rev: plant.counts_per_wheel_rev(),
                speed_quantum: plant.speed_quantum(),
                speed_noise_std: s.speed_noise_std,
                mismatch: p.mismatch,
                nominal_robot: RobotJson::from(&p.nominal),
                true_robot: RobotJson::from(&r.true_robot),
            },
            steady_window: s.steady_window,
            summaries: r.runs.iter().map(|run| run.summary.clone()).collect(),
            custom_controllers: Vec::new(),
            tracking: None,
            line_reset: None,
            seeds: None,
        }
    }
}

pub(super) fn fmt_opt(v: Option<f64>) -> String {
    v.map_or_else(|| "never".to_string(), |x| format!("{x:.2}"))
}

/// A table of an experiment, printed on the console ([`Table::text`],
/// aligned) and written to the test's `report.md` ([`Table::markdown`]):
/// one header and one set of units for both.
pub(super) struct Table {
    pub(super) title: String,
    /// Column names and units (the first column, the controller, has none).
    pub(super) columns: Vec<(&'static str, &'static str)>,
    pub(super) rows: Vec<Vec<String>>,
}

impl Table {
    pub(super) fn text(&self) -> String {
        let mut width: Vec<usize> = self
            .columns
            .iter()
            .map(|(n, u)| n.chars().count().max(u.chars().count()))
            .collect();
        width[0] = width[0].max(8);
        for r in &self.rows {
            for (w, c) in width.iter_mut().zip(r) {
                *w = (*w).max(c.chars().count());
            }
        }
        let line = |cells: &mut dyn Iterator<Item = &str>| -> String {
            let mut l = String::new();
            for (i, (c, w)) in cells.zip(&width).enumerate() {
                let pad = w.saturating_sub(c.chars().count());
                if i == 0 {
                    l.push_str(c);
                    l.push_str(&" ".repeat(pad));
                } else {
                    l.push(' ');
                    l.push_str(&" ".repeat(pad));
                    l.push_str(c);
                }
            }
            l.trim_end().to_string()
        };
        let mut t = format!("{}\n", self.title);
        t.push_str(&line(&mut self.columns.iter().map(|c| c.0)));
        t.push('\n');
        t.push_str(&line(&mut self.columns.iter().map(|c| c.1)));
        t.push('\n');
        for r in &self.rows {
            t.push_str(&line(&mut r.iter().map(String::as_str)));
            t.push('\n');
        }
        t
    }

    pub(super) fn markdown(&self) -> String {
        let head: Vec<String> = self
            .columns
            .iter()
            .map(|(n, u)| {
                if u.is_empty() {
                    (*n).to_string()
                } else {
                    format!("{n} {u}")
                }
            })
            .collect();
        let mut t = format!("{}\n\n| {} |\n|", self.title, head.join(" | "));
        t.push_str(&"---|".repeat(head.len()));
        t.push('\n');
        for r in &self.rows {
            let _ = writeln!(t, "| {} |", r.join(" | "));
        }
        t
    }
}

/// The table of one test: `t_peak` is the time of the peak from the start
/// of the run; `recover` is measured from the event (the reset of the line
/// test, t = 0 of the tracking test), and both say so.
pub(super) fn run_table(title: &str, r: &ExperimentResult) -> Table {
    let reset = r.runs.first().is_some_and(|x| x.summary.event_time > 0.0);
    Table {
        title: title.to_string(),
        columns: vec![
            ("", ""),
            ("peak err", "[m, rad]"),
            ("t_peak", "[s, abs]"),
            ("recover", if reset { "[s, after reset]" } else { "[s]" }),
            ("steady err", "[m, rad]"),
            ("cost", "[m², rad²]"),
            ("peak ‖τ‖", "[N m]"),
            ("saturated", "[s]"),
        ],
        rows: r
            .runs
            .iter()
            .map(|run| {
                let s = &run.summary;
                let name = if s.diverged {
                    format!("{} (DIVERGED)", s.controller)
                } else {
                    s.controller.clone()
                };
                vec![
                    name,
                    format!("{:.3e}", s.peak_error),
                    format!("{:.2}", s.peak_error_time),
                    fmt_opt(s.recovery_time),
                    format!("{:.3e}", s.steady_state_error),
                    format!("{:.3e}", s.cost),
                    format!("{:.3}", s.peak_applied_torque),
                    format!("{:.3}", s.time_saturated),
                ]
            })
            .collect(),
    }
}
