//! Table II's figures: Fig. 6 (box plots of `ln C`), Fig. 7 (the means
//! of `ln C` with their confidence intervals) and the normality figure.

use super::{Analysis, ControllerStats};
use crate::error::Result;
use dualctl_plot::{BoxPanel, Figure, HistogramPanel, MeanCi, MeansPanel, QqPanel};
use statrs::distribution::{ContinuousCDF, StudentsT};
use std::path::Path;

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
    /// on that scale, see [`dualctl_plot::box_stats_log10`]).
    #[must_use]
    pub fn boxplot_figure(&self) -> Figure {
        let diverged: usize = self.controllers.iter().map(|c| c.n_diverged).sum();
        let title = if diverged > 0 {
            "Fig. 6: boxplot of the cost distributions (a diverged run costs +∞: not drawn; \"div.\" counts them)"
        } else {
            "Fig. 6: boxplot of the cost distributions"
        };
        let mut bx = BoxPanel::new(
            "",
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
    /// confidence interval, one line per scheme (EKF-based, UT-based), none across.
    #[must_use]
    pub fn means_figure(&self) -> Figure {
        let mut mp = MeansPanel::new("", "mean of ln C(k_end), C in m² + rad²")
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
        Figure::new("Fig. 7: mean of ln C with its 95 % confidence interval")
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

    pub(super) fn figures(&self, dir: &Path) -> Result<()> {
        crate::output::save_figure(&self.boxplot_figure(), &dir.join("boxplot"))?;
        crate::output::save_figure(&self.means_figure(), &dir.join("means"))?;
        crate::output::save_figure(&self.normality_figure(), &dir.join("normality"))?;
        Ok(())
    }
}
