//! The composition of the paper's run figures from the simulator's
//! records: the shared panels (paths, error signals, the colours and
//! schemes of Figs. 5 and 9), the figures of one run (`simulate`), Fig. 5
//! ([`fig5`](fig5::fig5), `compare`) and Fig. 9 in simulation
//! ([`fig9`], `experiment`). The figures of a study's own results (Table
//! II's box plots, a design's factor plots, the fault bench's heat map)
//! are composed beside the results they draw, in [`crate::analysis`],
//! [`crate::design`] and [`crate::faultbench`]. A figure is composed here
//! and written by [`crate::output::save_figure`]: this room draws, the file
//! layer writes.

pub mod fig5;
pub mod fig9;

pub use fig5::fig5;
pub use fig9::{fig9ab, fig9cd};

use dualctl_core::math::wrap_angle;
use dualctl_plot::{Figure, LinePanel, Marker, MarkerShape, Series};
use dualctl_sim::StepRecord;

/// The two schemes of Figs. 5 and 9 with their three modes, labelled
/// (i) UT-based and (ii) EKF-based as in the paper.
pub const SCHEMES: [(&str, [dualctl_sim::ControllerKind; 3]); 2] = {
    use dualctl_sim::ControllerKind::*;
    [
        ("i", [UtHce, UtCau, UtDua]),
        ("ii", [EkfHce, EkfCau, EkfDua]),
    ]
};

/// Colours of the three modes (HCE blue, cautious green, dual red, as in the paper).
pub const MODE_COLOURS: [(u8, u8, u8); 3] = [(31, 119, 180), (44, 160, 44), (214, 39, 40)];

fn xy_err(r: &StepRecord) -> f64 {
    ((r.reference[0] - r.pose[0]).powi(2) + (r.reference[1] - r.pose[1]).powi(2)).sqrt()
}
fn heading_err(r: &StepRecord) -> f64 {
    wrap_angle(r.reference[2] - r.pose[2]).abs()
}
fn pose_err(r: &StepRecord) -> f64 {
    (xy_err(r).powi(2) + heading_err(r).powi(2)).sqrt()
}
fn torque_norm(r: &StepRecord) -> f64 {
    r.torque.norm()
}

/// The error signals plotted against t: (title, y label, extractor).
type Signal = (&'static str, &'static str, fn(&StepRecord) -> f64);
/// ‖xy error‖, |heading error|, pose error, ‖τ‖ (Fig. 5 b–e).
pub const SIGNALS: [Signal; 4] = [
    ("Position error", "‖xy error‖ [m]", xy_err),
    ("Orientation error", "|φᵣ − φ| [rad]", heading_err),
    ("Pose error", "‖pᵣ − p‖ [m, rad]", pose_err),
    ("Control input", "‖τ‖ [N m]", torque_norm),
];

/// At most this many points per plotted path or signal.
pub const MAX_POINTS: usize = 4000;

/// Every `stride`-th record, the stride keeping at most [`MAX_POINTS`].
fn thinned(recs: &[StepRecord]) -> impl Iterator<Item = &StepRecord> {
    recs.iter().step_by(recs.len().div_ceil(MAX_POINTS).max(1))
}

/// `(t, f(record))` decimated to at most [`MAX_POINTS`] by keeping each
/// chunk's maximum (the signals are norms, so peaks survive).
pub fn peak_signal(recs: &[StepRecord], f: impl Fn(&StepRecord) -> f64) -> Vec<(f64, f64)> {
    let stride = recs.len().div_ceil(MAX_POINTS).max(1);
    recs.chunks(stride)
        .filter_map(|c| {
            c.iter()
                .max_by(|a, b| f(a).total_cmp(&f(b)))
                .map(|best| (best.t, f(best)))
        })
        .collect()
}

/// The x-y path panel of Figs. 5 and 9: reference and actual paths (at
/// most [`MAX_POINTS`] points each), start and end marked, equal axes.
pub fn path_panel(title: &str, runs: &[(&str, &[StepRecord])]) -> LinePanel {
    let mut p = LinePanel::new(title, "x [m]", "y [m]").equal_axes(true);
    if let Some((_, recs)) = runs.first() {
        p = p.with_series(
            Series::dashed(
                "reference",
                thinned(recs)
                    .map(|r| (r.reference[0], r.reference[1]))
                    .collect(),
            )
            .with_color((0, 150, 0)),
        );
        if let (Some(a), Some(b)) = (recs.first(), recs.last()) {
            p = p
                .with_marker(Marker::new(
                    a.reference[0],
                    a.reference[1],
                    "reference start",
                    MarkerShape::Square,
                ))
                .with_marker(Marker::new(
                    b.reference[0],
                    b.reference[1],
                    "reference end",
                    MarkerShape::Triangle,
                ));
        }
    }
    for (i, (name, recs)) in runs.iter().enumerate() {
        let colour = [(214, 39, 40), (31, 119, 180), (148, 103, 189)][i % 3];
        p = p.with_series(
            Series::line(
                *name,
                thinned(recs).map(|r| (r.pose[0], r.pose[1])).collect(),
            )
            .with_color(colour),
        );
        if let Some(a) = recs.first() {
            let label = if runs.len() == 1 {
                "robot start".to_string()
            } else {
                format!("{name} start")
            };
            p = p.with_marker(Marker::new(
                a.pose[0],
                a.pose[1],
                label,
                MarkerShape::Circle,
            ));
        }
    }
    p
}

/// Panels whose data spans differ by more than this factor keep their own y
/// scales in [`share_y`]: on the larger one's scale the smaller would be
/// drawn flat (a lost run beside settled ones, e.g. Fig. 9 (c′) when one
/// controller of a scheme does not recover from the reset).
pub const SHARE_Y_MAX_RATIO: f64 = 20.0;

/// Gives every panel of `panels` the same y extent, the union of their data's
/// (a panel's own `y_range` when it has one: e.g. Fig. 9 (c′)'s extent of
/// the runs that were not lost) (so that the columns of one row compare at a glance), unless their data
/// spans differ by more than [`SHARE_Y_MAX_RATIO`]: then each keeps its own
/// scale and its title says so (" (own y scale)"). Returns whether the
/// extent was shared.
pub fn share_y(panels: &mut [LinePanel]) -> bool {
    let extents: Vec<(f64, f64)> = panels
        .iter()
        .filter_map(|p| p.y_range.or_else(|| p.data_y_extent()))
        .collect();
    let Some(union) = extents
        .iter()
        .copied()
        .reduce(|a, b| (a.0.min(b.0), a.1.max(b.1)))
    else {
        return false;
    };
    let spans = extents.iter().map(|(lo, hi)| hi - lo).filter(|s| *s > 0.0);
    let (min_span, max_span) =
        spans.fold((f64::INFINITY, 0.0_f64), |(a, b), s| (a.min(s), b.max(s)));
    if max_span > SHARE_Y_MAX_RATIO * min_span {
        for p in panels {
            p.title.push_str(" (own y scale)");
        }
        return false;
    }
    for p in panels {
        p.y_range = Some(union);
    }
    true
}

/// Every text of a figure a reader sees as a label: the title, and each
/// panel's title, axis labels, series names, marker and line labels.
#[must_use]
pub fn figure_labels(fig: &Figure) -> Vec<String> {
    use dualctl_plot::Panel;
    let mut out = vec![fig.title.clone()];
    for p in &fig.panels {
        match p {
            Panel::Lines(l) => {
                out.extend([l.title.clone(), l.x_label.clone(), l.y_label.clone()]);
                out.extend(l.series.iter().map(|s| s.name.clone()));
                out.extend(l.markers.iter().map(|m| m.label.clone()));
                out.extend(l.vlines.iter().map(|v| v.label.clone()));
            }
            Panel::Box(b) => out.extend([b.title.clone(), b.y_label.clone()]),
            Panel::Means(m) => out.extend([m.title.clone(), m.x_label.clone(), m.y_label.clone()]),
            Panel::Histogram(h) => out.extend([h.title.clone(), h.x_label.clone()]),
            Panel::QQ(q) => out.push(q.title.clone()),
            Panel::Heatmap(h) => out.extend([h.title.clone(), h.caption.clone()]),
        }
    }
    out.retain(|s| !s.is_empty());
    out
}

/// A named run with an optional colour.
pub type Run<'a> = (&'a str, &'a [StepRecord], Option<(u8, u8, u8)>);

/// One signal against t for several runs.
pub fn signal_panel(title: &str, signal: &Signal, runs: &[Run<'_>]) -> LinePanel {
    let mut p = LinePanel::new(title, "t [s]", signal.1);
    for (name, recs, colour) in runs {
        let mut s = Series::line(*name, recs.iter().map(|r| (r.t, (signal.2)(r))).collect());
        if let Some(c) = colour {
            s = s.with_color(*c);
        }
        p = p.with_series(s);
    }
    p
}

/// `trajectory` figure of one run.
pub fn trajectory_figure(name: &str, recs: &[StepRecord]) -> Figure {
    Figure::new(format!("{name}: reference and actual path"))
        .with_columns(1)
        .with_panel_size(800, 700)
        .with_panel(path_panel("x-y path", &[(name, recs)]))
}

/// Dashed vertical lines marking injected faults.
pub trait MarkFaults {
    /// One labelled line per fault onset.
    fn with_vlines_for(self, faults: &[dualctl_sim::Fault]) -> Self;
}

impl MarkFaults for LinePanel {
    fn with_vlines_for(self, faults: &[dualctl_sim::Fault]) -> Self {
        faults.iter().fold(self, |p, f| {
            p.with_vline(dualctl_plot::VLine::new(
                f.at,
                format!("fault: {}", f.kind.name()),
            ))
        })
    }
}

/// `errors` figure of one run, with a dashed line at each injected fault.
pub fn errors_figure(name: &str, recs: &[StepRecord], faults: &[dualctl_sim::Fault]) -> Figure {
    let mut f = Figure::new(format!("{name}: tracking errors and control input")).with_columns(2);
    for s in &SIGNALS {
        f = f.with_panel(signal_panel(s.0, s, &[(name, recs, None)]).with_vlines_for(faults));
    }
    f
}

/// The update statuses of the estimator in the order the `health`
/// figure's status panel stacks them (the row of a status is its index):
/// the updates that learned from the reading first, then the skips.
pub const UPDATE_ROWS: [&str; 12] = [
    "ran",
    "clipped",
    "gate-reopened",
    "reanchored",
    "first-step",
    "gated",
    "dropped",
    "frozen",
    "bad-measurement",
    "numerical",
    "timing",
    "not-adaptive",
];

/// The limits the `health` figure draws against the wheel torques and
/// speeds (`None`: no limit, nothing drawn).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct HealthLimits {
    /// `controller.torque_limit` (N m per wheel).
    pub torque: Option<f64>,
    /// The safety preset's `max_wheel_speed` (rad/s), when finite.
    pub wheel_speed: Option<f64>,
}

/// `±limit` as two dashed grey lines across `recs`' time span.
fn limit_lines(p: LinePanel, recs: &[StepRecord], limit: Option<f64>, what: &str) -> LinePanel {
    let (Some(l), Some(a), Some(b)) = (limit, recs.first(), recs.last()) else {
        return p;
    };
    [(l, format!("{what} limit ±{l}")), (-l, String::new())]
        .into_iter()
        .fold(p, |p, (y, name)| {
            p.with_series(Series::dashed(name, vec![(a.t, y), (b.t, y)]).with_color((90, 90, 90)))
        })
}

/// `health` figure of one run: the estimator's normalised innovation
/// squared against its gate, `trace P`, the update status of every step,
/// and the torque and speed of each wheel against their limits, with a
/// dashed line at each injected fault. A run without an estimator (NTNA,
/// PTNA) shows "no data" in the estimator's panels.
pub fn health_figure(
    name: &str,
    recs: &[StepRecord],
    faults: &[dualctl_sim::Fault],
    limits: HealthLimits,
) -> Figure {
    let opt = |v: Option<f64>| v.unwrap_or(f64::NAN);
    let nis = LinePanel::new("NIS against its gate", "t [s]", "NIS, log scale")
        .log_y(true)
        .with_series(
            Series::line(
                "NIS",
                recs.iter().map(|r| (r.t, opt(r.diagnostics.nis))).collect(),
            )
            .with_color(MODE_COLOURS[0]),
        )
        .with_series(
            Series::dashed(
                if recs.iter().any(|r| r.diagnostics.nis_gate.is_some()) {
                    "gate"
                } else {
                    "gate (none in force)"
                },
                recs.iter()
                    .map(|r| (r.t, opt(r.diagnostics.nis_gate)))
                    .collect(),
            )
            .with_color(MODE_COLOURS[2]),
        )
        .with_vlines_for(faults);
    let trace = LinePanel::new("Estimator covariance", "t [s]", "trace P, log scale")
        .log_y(true)
        .with_series(
            Series::line(
                "trace P",
                recs.iter()
                    .map(|r| (r.t, opt(r.diagnostics.trace_p)))
                    .collect(),
            )
            .with_color(MODE_COLOURS[0]),
        )
        .with_vlines_for(faults);
    let mut status = LinePanel::new(
        "Estimator update status (one row a status, see legend)",
        "t [s]",
        "status row",
    );
    for (row, s) in UPDATE_ROWS.iter().enumerate() {
        let pts: Vec<(f64, f64)> = recs
            .iter()
            .filter(|r| r.diagnostics.update.name() == *s)
            .map(|r| (r.t, row as f64))
            .collect();
        if !pts.is_empty() {
            status = status.with_series(Series::points(format!("{row}: {s}"), pts));
        }
    }
    let status = status.with_vlines_for(faults);
    let wheels = |title: &str, y: &str, f: fn(&StepRecord) -> dualctl_core::math::Wheels| {
        LinePanel::new(title, "t [s]", y)
            .with_series(
                Series::line("right", recs.iter().map(|r| (r.t, f(r)[0])).collect())
                    .with_color(MODE_COLOURS[0]),
            )
            .with_series(
                Series::line("left", recs.iter().map(|r| (r.t, f(r)[1])).collect())
                    .with_color(MODE_COLOURS[1]),
            )
    };
    let torque = limit_lines(
        wheels("Wheel torques", "τ [N m]", |r| r.torque),
        recs,
        limits.torque,
        "torque",
    )
    .with_vlines_for(faults);
    let speed = limit_lines(
        wheels("Wheel speeds", "ν [rad/s]", |r| r.nu),
        recs,
        limits.wheel_speed,
        "speed",
    )
    .with_vlines_for(faults);
    Figure::new(format!("{name}: estimator health and wheel limits"))
        .with_columns(2)
        .with_panel(nis)
        .with_panel(trace)
        .with_panel(torque)
        .with_panel(speed)
        .with_panel(status)
}

#[cfg(test)]
mod share_y_tests {
    use super::*;

    fn panel(hi: f64) -> LinePanel {
        LinePanel::new("p", "t [s]", "y")
            .with_series(Series::line("s", vec![(0.0, 0.0), (1.0, hi)]))
    }

    #[test]
    fn comparable_panels_share_the_union_and_disparate_ones_keep_their_own() {
        let mut row = vec![panel(1.0), panel(3.0)];
        assert!(share_y(&mut row));
        assert_eq!(row[0].y_range, Some((0.0, 3.0)));
        assert_eq!(row[1].y_range, Some((0.0, 3.0)));
        let mut row = vec![panel(1.0), panel(1.0 + SHARE_Y_MAX_RATIO)];
        assert!(!share_y(&mut row));
        assert_eq!(row[0].y_range, None);
        assert!(row[1].title.ends_with("(own y scale)"));
        // A flat panel (all zero) does not prevent sharing.
        let mut row = vec![panel(0.0), panel(5.0)];
        assert!(share_y(&mut row));
        assert_eq!(row[0].y_range, Some((0.0, 5.0)));
    }
}

#[cfg(test)]
mod health_tests {
    use super::*;
    use dualctl_plot::Panel;

    fn lines(f: &Figure, i: usize) -> &LinePanel {
        match &f.panels[i] {
            Panel::Lines(l) => l,
            other => panic!("panel {i} is not a line panel: {other:?}"),
        }
    }

    #[test]
    fn health_draws_the_limits_that_are_set_and_every_status_seen() {
        use dualctl_core::math::Pose;
        let blank = StepRecord {
            t: 0.0,
            pose: Pose::zeros(),
            nu: Default::default(),
            nu_meas: Default::default(),
            reference: Pose::zeros(),
            nu_command: Default::default(),
            torque: Default::default(),
            torque_requested: Default::default(),
            torque_command: Default::default(),
            plant_saturated: false,
            error: Pose::zeros(),
            pose_error: 0.0,
            diagnostics: dualctl_core::StepDiagnostics::not_adaptive(),
        };
        let mut recs = vec![blank; 4];
        for (k, r) in recs.iter_mut().enumerate() {
            r.t = k as f64 * 0.05;
            r.torque = dualctl_core::math::Wheels::new(1.0, -2.0);
            r.diagnostics.nis = Some(1.0 + k as f64);
            r.diagnostics.nis_gate = Some(9.21);
            r.diagnostics.update = if k == 0 {
                dualctl_core::UpdateStatus::FirstStep
            } else {
                dualctl_core::UpdateStatus::Ran
            };
        }
        let limits = HealthLimits {
            torque: Some(6.24),
            wheel_speed: None,
        };
        let f = health_figure("UT-DUA", &recs, &[], limits);
        assert_eq!(f.panels.len(), 5);
        assert_eq!(lines(&f, 0).series[1].name, "gate");
        // Torque: right, left, +limit (named), -limit (no legend entry).
        let torque = lines(&f, 2);
        assert_eq!(torque.series.len(), 4);
        assert_eq!(torque.series[2].points[0].1, 6.24);
        assert_eq!(torque.series[3].points[1].1, -6.24);
        assert!(torque.series[3].name.is_empty());
        // No speed limit: the two wheels only.
        assert_eq!(lines(&f, 3).series.len(), 2);
        let status: Vec<&str> = lines(&f, 4)
            .series
            .iter()
            .map(|s| s.name.as_str())
            .collect();
        assert_eq!(status, ["0: ran", "4: first-step"]);
        for r in &mut recs {
            r.diagnostics.nis_gate = None;
        }
        let f = health_figure("UT-DUA", &recs, &[], HealthLimits::default());
        assert_eq!(lines(&f, 0).series[1].name, "gate (none in force)");
        assert_eq!(lines(&f, 2).series.len(), 2);
    }
}
