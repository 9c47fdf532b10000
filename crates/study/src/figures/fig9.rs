//! Fig. 9 in simulation: tracking and the line test on the realistic plant.

use super::{path_panel, peak_signal, share_y, MarkFaults, MODE_COLOURS, SCHEMES};
use crate::analysis::is_lost;
use dualctl_plot::{Figure, LinePanel, Series, VLine};
use dualctl_sim::experiment::ExperimentResult;
use dualctl_sim::{ControllerKind, StepRecord};

fn pose_err(r: &StepRecord) -> f64 {
    r.pose_error
}

/// Fig. 9 a, b: the x-y paths of UT-DUA and EKF-DUA, and their pose error
/// against that of the nominal computed torque, on a linear scale (b.i, b.ii)
/// and a log scale (b.i′, b.ii′), each row on one y scale.
pub fn fig9ab(r: &ExperimentResult, faults: &[dualctl_sim::Fault]) -> Figure {
    let ntna = r
        .run(ControllerKind::Ntna)
        .map_or(&[][..], |c| c.outcome.records.as_slice());
    let recs_of = |k: ControllerKind| r.run(k).map_or(&[][..], |c| c.outcome.records.as_slice());
    let mut fig = Figure::new(
        "Fig. 9 (a, b) in simulation: tracking on the realistic Neurobot plant (200 Hz)",
    )
    .with_columns(2)
    .with_panel_size(640, 420);
    let schemes = [("i", ControllerKind::UtDua), ("ii", ControllerKind::EkfDua)];
    for (tag, k) in schemes {
        fig = fig.with_panel(path_panel(
            &format!("(a.{tag}) {}: reference and actual path", k.label()),
            &[(k.label(), recs_of(k))],
        ));
    }
    for log in [false, true] {
        let mut row: Vec<LinePanel> = schemes
            .iter()
            .map(|&(tag, k)| {
                LinePanel::new(
                    format!(
                        "(b.{tag}{}) pose error, {} vs computed torque{}",
                        if log { "′" } else { "" },
                        k.label(),
                        if log { ", log scale" } else { "" }
                    ),
                    "t [s]",
                    if log {
                        "‖pᵣ − p‖ [m, rad], log scale"
                    } else {
                        "‖pᵣ − p‖ [m, rad]"
                    },
                )
                .log_y(log)
                .with_vlines_for(faults)
                .with_series(
                    Series::line(k.label(), peak_signal(recs_of(k), pose_err))
                        .with_color((214, 39, 40)),
                )
                .with_series(
                    Series::line(
                        "NTNA: computed torque (Table I)",
                        peak_signal(ntna, pose_err),
                    )
                    .with_color((0, 0, 0)),
                )
            })
            .collect();
        share_y(&mut row);
        for p in row {
            fig = fig.with_panel(p);
        }
    }
    fig
}

/// Fig. 9 c, d: pose error and applied torque norm of the three modes of
/// each scheme in the line test, over the whole run (the pose error's y axis
/// zoomed on the reset's transient: the start-up transient is clipped) and
/// zoomed on [t_r − 0.5, t_r + 3] s (c.i′ … d.ii′); each row on one y scale.
///
/// A *lost* run ([`is_lost`]) does not set the pose error's y scale: the
/// axis is the extent of the runs that were not lost, the lost one is drawn
/// clipped at the frame, its legend entry says "lost, off scale" with its
/// peak and the panel's title names it. (A log axis would keep it on the
/// figure, but the lost run's metres and the others' tenths of a millimetre
/// lie four decades apart, and the log panels of (b′) already show decades;
/// on a linear axis the recovered runs' transients, what (c) compares, stay
/// readable.)
pub fn fig9cd(r: &ExperimentResult, faults: &[dualctl_sim::Fault]) -> Figure {
    let t_r = r.event_time;
    let schemes = SCHEMES;
    type Sig = (
        &'static str,
        &'static str,
        &'static str,
        fn(&StepRecord) -> f64,
    );
    let signals: [Sig; 2] = [
        ("c", "pose error", "‖pᵣ − p‖ [m, rad]", pose_err),
        ("d", "applied torque", "‖τ‖ applied [N m]", |r| {
            r.torque.norm()
        }),
    ];
    let (z0, z1) = (t_r - 0.5, t_r + 3.0);
    let mut fig = Figure::new(format!(
        "Fig. 9 (c, d) in simulation: line test at 0.1 m/s, estimate reset at t = {t_r} s"
    ))
    .with_columns(2)
    .with_panel_size(640, 380);
    for zoom in [false, true] {
        for (letter, what, ylabel, f) in &signals {
            let mut row: Vec<LinePanel> = Vec::new();
            for (tag, kinds) in &schemes {
                // The pose error of the whole run is scaled to what follows the
                // reset: the start-up transient would hide it.
                let clip_start = !zoom && *letter == "c";
                let title = if zoom {
                    format!("({letter}.{tag}′) {what}, zoom on [{z0:.1}, {z1:.1}] s")
                } else if clip_start {
                    format!("({letter}.{tag}) {what}, y scaled to t ≥ {z0:.1} s (start-up clipped)")
                } else {
                    format!("({letter}.{tag}) {what}")
                };
                let mut p = LinePanel::new(title, "t [s]", *ylabel)
                    .with_vline(VLine::new(t_r, format!("reset, t = {t_r} s")))
                    .with_vlines_for(faults);
                // The y extent of the pose error is set by the runs that were
                // not lost: a lost run is drawn clipped at the frame, named so.
                let mut kept = LinePanel::default();
                let mut lost_names = Vec::new();
                for (i, k) in kinds.iter().enumerate() {
                    let run = r.run(*k);
                    let all = run.map_or(&[][..], |c| c.outcome.records.as_slice());
                    let lost = *letter == "c" && run.is_some_and(|c| is_lost(&c.summary));
                    let recs: Vec<StepRecord> = if zoom {
                        all.iter()
                            .filter(|x| x.t >= z0 && x.t <= z1)
                            .copied()
                            .collect()
                    } else {
                        all.to_vec()
                    };
                    let pts = peak_signal(&recs, f);
                    let name = if lost {
                        // The peak after the reset (the summary's), in every panel.
                        let peak = run.map_or(f64::NAN, |c| c.summary.peak_error);
                        lost_names.push(k.label());
                        format!("{}: lost, off scale (peak {peak:.2} m, rad)", k.label())
                    } else {
                        kept = kept.with_series(Series::line(
                            "",
                            pts.iter()
                                .copied()
                                .filter(|q| !clip_start || q.0 >= z0)
                                .collect(),
                        ));
                        k.label().to_string()
                    };
                    p = p.with_series(Series::line(name, pts).with_color(MODE_COLOURS[i]));
                }
                if !lost_names.is_empty() {
                    p.title
                        .push_str(&format!(", {} lost", lost_names.join(" and ")));
                }
                if clip_start || !lost_names.is_empty() {
                    if let Some((lo, hi)) = kept.data_y_extent() {
                        p.y_range = Some((lo.min(0.0), hi));
                    }
                }
                row.push(p);
            }
            if zoom || *letter != "c" {
                share_y(&mut row);
            }
            for p in row {
                fig = fig.with_panel(p);
            }
        }
    }
    fig
}
