//! The bench's files: `cells.csv`, `runs.csv`, the heat map and
//! `report.md`.

use super::*;

/// The header of `faultbench.csv`.
pub const CELLS_HEADER: [&str; 10] = [
    "fault",
    "level",
    "controller",
    "seeds",
    "diverged",
    "peak_error_median_m",
    "peak_error_max_m",
    "recovery_median_s",
    "recovered",
    "flagged",
];

/// The header of `faultbench-runs.csv`.
pub const RUNS_HEADER: [&str; 11] = [
    "fault",
    "level",
    "controller",
    "seed",
    "diverged",
    "peak_error_m",
    "recovery_s",
    "flagged",
    "flags",
    "plant_changes",
    "plant_change_delay_s",
];

/// The paper's name (`UT-DUA`) of a controller named `ut-dua`.
pub(super) fn label(name: &str) -> &str {
    name.parse::<ControllerKind>().map_or(name, |k| k.label())
}

pub(super) fn opt(v: Option<f64>) -> String {
    v.map(|x| x.to_string()).unwrap_or_default()
}

impl FaultBench {
    /// The controllers in words: `The six adaptive controllers`, or their
    /// labels (`UT-DUA, PI and kanayama-pd`), with what a baseline or a
    /// registered controller lacks.
    pub(super) fn controllers_note(&self) -> String {
        let labels: Vec<&str> = self.controllers.iter().map(|c| label(c)).collect();
        let adaptive = ControllerKind::ADAPTIVE.map(|k| k.name());
        if self.controllers.len() == adaptive.len()
            && self.controllers.iter().zip(adaptive).all(|(a, b)| *a == b)
        {
            return "The six adaptive controllers".into();
        }
        let mut s = match labels.split_last() {
            Some((last, [])) => (*last).to_string(),
            Some((last, rest)) => format!("{} and {last}", rest.join(", ")),
            None => String::new(),
        };
        let others = self
            .controllers
            .iter()
            .filter(|c| !ControllerKind::ADAPTIVE.iter().any(|k| k.name() == **c))
            .count();
        if others > 0 {
            s.push_str(" (a baseline has no estimator layers, the NIS gate, gain guard or change detector, and a registered controller only the counters it reports itself; either is flagged only by a counter it raises, a reset fault sends CE-RLS back to its prior and does not reach a registered controller)");
        }
        s
    }

    /// ` with a blind stop of 0.5 s` when the runs had one, else nothing.
    pub(super) fn blind_stop_note(&self) -> String {
        self.blind_stop
            .map_or_else(String::new, |s| format!(" with a blind stop of {s} s"))
    }

    /// The cell of `row`, `level` and `controller`.
    #[must_use]
    pub fn cell(&self, row: &str, level: Level, controller: &str) -> Option<&BenchCell> {
        self.cells
            .iter()
            .find(|c| c.place.is(row, level, controller))
    }

    /// The short text of a cell: `3/20 div` or `0.12 m, 1.4 s` (peak error,
    /// recovery; `never` when fewer than half the runs recovered), with ` ·
    /// no flag` when some run raised none.
    #[must_use]
    pub fn cell_text(c: &BenchCell) -> String {
        let mut s = if c.diverged > 0 {
            format!("{}/{} div", c.diverged, c.seeds)
        } else {
            let peak = c
                .peak_error_median
                .map_or("-".into(), |p| format!("{p:.2} m"));
            let rec = if 2 * c.recovered >= c.seeds {
                c.recovery_median
                    .map_or("-".into(), |r| format!("{r:.1} s"))
            } else {
                "never".to_string()
            };
            format!("{peak}, {rec}")
        };
        if c.flagged < c.seeds && c.place.level != Level::FaultFree {
            let _ = write!(s, ", flag {}/{}", c.flagged, c.seeds);
        }
        s
    }

    /// The severity of a cell for the heat map: 1 if a run diverged, 0.5 if
    /// a run raised no flag or fewer than half recovered, 0 otherwise.
    #[must_use]
    pub fn severity(c: &BenchCell) -> f64 {
        if c.diverged > 0 {
            1.0
        } else if (c.flagged < c.seeds && c.place.level != Level::FaultFree)
            || 2 * c.recovered < c.seeds
        {
            0.5
        } else {
            0.0
        }
    }

    /// The table as Markdown (rows × controllers, [`cell_text`](Self::cell_text)).
    #[must_use]
    pub fn table_markdown(&self) -> String {
        let mut s = String::from("| fault | level |");
        for c in &self.controllers {
            let _ = write!(s, " {} |", label(c));
        }
        s.push_str("\n|---|---|");
        s.push_str(&"---|".repeat(self.controllers.len()));
        s.push('\n');
        for (row, level) in rows_and_levels() {
            let _ = write!(s, "| {row} | {} |", level.name());
            for c in &self.controllers {
                let text = self
                    .cell(row, level, c)
                    .map_or_else(String::new, Self::cell_text);
                let _ = write!(s, " {text} |");
            }
            s.push('\n');
        }
        s
    }

    /// The heat map figure.
    #[must_use]
    pub fn figure(&self) -> Figure {
        let rows: Vec<String> = rows_and_levels()
            .iter()
            .map(|(r, l)| format!("{r}, {}", l.name()))
            .collect();
        let columns: Vec<String> = self
            .controllers
            .iter()
            .map(|c| label(c).to_string())
            .collect();
        let mut values = Vec::new();
        let mut labels = Vec::new();
        for (row, level) in rows_and_levels() {
            let cells: Vec<Option<&BenchCell>> = self
                .controllers
                .iter()
                .map(|c| self.cell(row, level, c))
                .collect();
            values.push(
                cells
                    .iter()
                    .map(|c| c.map_or(f64::NAN, Self::severity))
                    .collect(),
            );
            labels.push(
                cells
                    .iter()
                    .map(|c| c.map_or_else(String::new, Self::cell_text))
                    .collect(),
            );
        }
        Figure::new(format!(
            "Fault bench: robust layers{}, demanding trajectory, {} seeds per cell",
            self.blind_stop_note(),
            self.seeds
        ))
        .with_columns(1)
        .with_panel_size(1200, 760)
        .with_panel(
            HeatmapPanel::new(
                "median peak position error after the fault clears, median time back within 5 cm",
                rows,
                columns,
            )
            .with_cells(values, labels)
            .with_caption(
                "green: no divergence, every run flagged, most recovered; yellow: a run not flagged or most not recovered; red: a run diverged",
            ),
        )
    }

    /// Writes `faultbench.csv` (the cells), `faultbench-runs.csv` (every
    /// run), `faultbench.md` (the table and the definitions) and the heat map
    /// `faultbench.{svg,png}` into `dir`.
    pub fn write(&self, dir: &Path) -> Result<()> {
        write_csv(
            &dir.join("faultbench.csv"),
            &CELLS_HEADER,
            self.cells.iter().map(|c| {
                c.place.fields().into_iter().chain([
                    c.seeds.to_string(),
                    c.diverged.to_string(),
                    opt(c.peak_error_median),
                    opt(c.peak_error_max),
                    opt(c.recovery_median),
                    c.recovered.to_string(),
                    c.flagged.to_string(),
                ])
            }),
        )?;
        write_csv(
            &dir.join("faultbench-runs.csv"),
            &RUNS_HEADER,
            self.runs.iter().map(|r| {
                r.place.fields().into_iter().chain([
                    r.seed.to_string(),
                    u8::from(r.diverged).to_string(),
                    if r.peak_error.is_finite() {
                        r.peak_error.to_string()
                    } else {
                        "inf".to_string()
                    },
                    opt(r.recovery),
                    u8::from(r.flagged).to_string(),
                    r.flags.clone(),
                    r.plant_changes.to_string(),
                    opt(r.plant_change_delay),
                ])
            }),
        )?;
        let mut md = String::from("# Fault bench\n\n");
        let _ = writeln!(
            md,
            "{} under the robust protection layers{} on the demanding trajectory; {} seeds per cell (seed s: simulation.seed = s, the robot `compare --seed s` draws, its noise and initial estimate). Faults start at {ONSET} s unless the row says otherwise (the matrix: `dualctl_study::faultbench`). A cell gives the median peak position error from the instant the fault clears to the end, the median time from the clearing until the error stays within {} cm (`never`: fewer than half the runs settled), `k/{} div` when runs diverged, and `flag k/{}` when only k runs raised a health flag beyond the fault-free run's.\n",
            self.controllers_note(),
            self.blind_stop_note(),
            self.seeds,
            RECOVERY_BAND * 100.0,
            self.seeds,
            self.seeds
        );
        md.push_str(&self.table_markdown());
        let goal = self
            .cells
            .iter()
            .filter(|c| c.place.level == Level::Moderate)
            .filter(|c| !c.meets_goal())
            .count();
        let _ = writeln!(
            md,
            "\nModerate cells missing the goal (no divergence, every run flagged): {goal}.\n\n![heat map](faultbench.png)"
        );
        write_atomic(&dir.join("faultbench.md"), md.as_bytes())?;
        crate::output::save_figure(&self.figure(), &dir.join("faultbench"))?;
        Ok(())
    }
}
