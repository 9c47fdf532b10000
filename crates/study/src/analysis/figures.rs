//! Table II's figures: Fig. 6 (box plots of `ln C`), Fig. 7 (the means
//! of `ln C` with their confidence intervals) and the normality figure.

use super::{Analysis, ControllerStats};
use crate::error::Result;
use dualctl_plot::{BoxPanel, Figure, HistogramPanel, MeanCi, MeansPanel, QqPanel};
use statrs::distribution::{ContinuousCDF, StudentsT};

impl Analysis {
    fn means_ci(&self) -> Vec<MeanCi> {
        self.controllers[..6]
            .iter()
            .map(|c| {
                // The runs that did not diverge, as for the mean itself.
                let n = (c.n - c.n_diverged) as f64;
                let t = StudentsT::new(0.0, 1.0, n - 1.0)
                    .map(|d| d.inverse_cdf(0.975))
                    .unwrap_or(1.96);
                let h = t * c.log_sd / n.sqrt();
                MeanCi::new(c.kind.label(), c.log_mean, c.log_mean - h, c.log_mean + h)
            })
            .collect()
    }

    /// Fig. 6: Tukey boxplots of C per controller on a log axis (the box statistics
    /// on that scale, see [`dualctl_plot::box_stats_log10`]), without its
    /// reading ([`Analysis::boxplot_figure_of`]).
    #[must_use]
    pub fn boxplot_figure(&self) -> Figure {
        self.boxplot_figure_of(&Reading::default())
    }

    /// Fig. 6 of the study of `reading`: its name in the title, its
    /// settings as the panel's.
    #[must_use]
    pub fn boxplot_figure_of(&self, reading: &Reading) -> Figure {
        let diverged: usize = self.controllers.iter().map(|c| c.n_diverged).sum();
        let title = format!("Fig. 6{}: boxplot of the cost distributions", reading.tag());
        let mut panel = reading.settings.clone();
        if diverged > 0 {
            if !panel.is_empty() {
                panel.push_str("; ");
            }
            panel.push_str("diverged runs (C = +∞) not drawn, \"div.\" counts them");
        }
        let mut bx = BoxPanel::new(
            panel,
            "cost C(k_end) = Σₖ ‖pᵣ(k) − p(k)‖² [m² + rad²], log scale",
        )
        .log_y(true);
        for c in &self.controllers {
            bx = bx.with_group(Self::group_label(c), c.costs.clone());
        }
        Figure::new(title)
            .with_columns(1)
            .with_panel_size(1000, 560)
            .with_panel(bx)
    }

    fn group_label(c: &ControllerStats) -> String {
        if c.n_diverged > 0 {
            format!("{} ({} div.)", c.kind.label(), c.n_diverged)
        } else {
            c.kind.label().to_string()
        }
    }

    /// Fig. 7: the mean of ln C of the six adaptive controllers with its 95 %
    /// confidence interval, one line per scheme (EKF-based, UT-based), none across;
    /// without its reading ([`Analysis::means_figure_of`]).
    #[must_use]
    pub fn means_figure(&self) -> Figure {
        self.means_figure_of(&Reading::default())
    }

    /// Fig. 7 of the study of `reading`: its name in the title, its
    /// settings as the panel's.
    #[must_use]
    pub fn means_figure_of(&self, reading: &Reading) -> Figure {
        let mut mp = MeansPanel::new(
            reading.settings.clone(),
            "mean of ln C(k_end), C in m² + rad²",
        )
        .with_x_label("controller (a line joins the three modes of one scheme)");
        for m in self.means_ci() {
            mp = mp.with_group(m);
        }
        for ut in [false, true] {
            let line: Vec<usize> = self.controllers[..6]
                .iter()
                .enumerate()
                .filter(|(_, c)| c.kind.label().starts_with("UT-") == ut)
                .map(|(i, _)| i)
                .collect();
            mp = mp.with_line(line);
        }
        Figure::new(format!(
            "Fig. 7{}: mean of ln C with its 95 % confidence interval",
            reading.tag()
        ))
        .with_columns(1)
        .with_panel_size(900, 520)
        .with_panel(mp)
    }

    /// Histograms with a normal fit and normal Q-Q plots of ln C per controller.
    #[must_use]
    pub fn normality_figure(&self) -> Figure {
        let mut fig = Figure::new("Normality of ln C: histograms and normal Q-Q plots")
            .with_columns(4)
            .with_panel_size(420, 320);
        for c in &self.controllers {
            // ln C of the runs that did not diverge.
            let logs: Vec<f64> = c
                .costs
                .iter()
                .filter(|x| x.is_finite())
                .map(|x| x.max(f64::MIN_POSITIVE).ln())
                .collect();
            fig = fig
                .with_panel(
                    HistogramPanel::new(
                        format!("{}: histogram", Self::group_label(c)),
                        "ln C",
                        logs.clone(),
                    )
                    .normal_overlay(true),
                )
                .with_panel(QqPanel::new(
                    format!("{}: normal Q-Q", c.kind.label()),
                    logs,
                ));
        }
        fig
    }

    /// The three figures' files, rendered on the workers (each file the
    /// same either way): `boxplot`, `means` and `normality`, each `.svg`
    /// then `.png`, as [`save_figure`](crate::output::save_figure) names
    /// them.
    pub(super) fn figure_files(
        &self,
        meta: &serde_json::Value,
    ) -> Result<Vec<(&'static str, Vec<u8>)>> {
        use crate::output::render_figure;
        let reading = Reading::of(meta);
        let (boxplot, (means, normality)) = rayon::join(
            || render_figure(&self.boxplot_figure_of(&reading)),
            || {
                rayon::join(
                    || render_figure(&self.means_figure_of(&reading)),
                    || render_figure(&self.normality_figure()),
                )
            },
        );
        let mut files = Vec::with_capacity(6);
        for (svg_name, png_name, figure) in [
            ("boxplot.svg", "boxplot.png", boxplot),
            ("means.svg", "means.png", means),
            ("normality.svg", "normality.png", normality),
        ] {
            let (svg, png) = figure?;
            files.push((svg_name, svg.into_bytes()));
            files.push((png_name, png));
        }
        Ok(files)
    }
}

/// Which reading of the paper a Monte Carlo study is, as its figures say:
/// the name of a built-in one and the settings that make it one.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct Reading {
    /// `default reading` (the built-in defaults) or `calibrated reading`
    /// (`examples/scenarios/paper-calibrated.toml`); `None` for any other
    /// scenario.
    pub name: Option<&'static str>,
    /// The trials and the settings that tell the readings apart: the
    /// trajectory, its initial speed and the robot's, e.g. `500 trials,
    /// demanding trajectory from v0 = 2 m/s, robot at the reference's
    /// speed` (empty when unknown).
    pub settings: String,
}

impl Reading {
    /// The reading of the study whose settings (`montecarlo.json`) are
    /// `meta`: named when its scenario is a built-in reading's (trials and
    /// seeds aside).
    #[must_use]
    pub fn of(meta: &serde_json::Value) -> Self {
        use crate::config::Scenario;
        let sc = &meta["scenario"];
        if sc.is_null() {
            return Self::default();
        }
        let name = [
            (Scenario::default(), "default reading"),
            (Scenario::paper_calibrated(), "calibrated reading"),
        ]
        .into_iter()
        .find_map(|(s, name)| {
            let mut v = serde_json::to_value(&s).ok()?;
            v["montecarlo"] = sc["montecarlo"].clone();
            v["simulation"]["seed"] = sc["simulation"]["seed"].clone();
            (&v == sc).then_some(name)
        });
        let t = &sc["trajectory"];
        let kind = t["kind"].as_str().unwrap_or("?");
        let trajectory = if kind == "demanding" {
            format!("demanding trajectory from v0 = {} m/s", t["v0"])
        } else {
            format!("{kind} trajectory")
        };
        let start = match sc["simulation"]["initial_speed"].as_str() {
            Some("reference") => "robot at the reference's speed",
            _ => "robot at rest",
        };
        Self {
            name,
            settings: format!("{} trials, {trajectory}, {start}", meta["trials"]),
        }
    }

    /// ` (calibrated reading)`, or nothing without a name.
    fn tag(&self) -> String {
        self.name.map_or(String::new(), |n| format!(" ({n})"))
    }
}
