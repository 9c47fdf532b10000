//! Unit tests of the experiment room.

use super::*;
use crate::config::Scenario;
use dualctl_plot::Panel;
use dualctl_sim::experiment::{line_reset, tracking};

fn plan(duration: f64) -> Plan {
    Scenario::default()
        .with_values([
            ("experiment.duration", toml::Value::Float(duration)),
            ("experiment.reset_time", toml::Value::Float(1.0)),
        ])
        .unwrap()
        .build()
        .unwrap()
}

/// The panel titles of a figure, and every label of each line panel.
fn titles(fig: &dualctl_plot::Figure) -> Vec<String> {
    fig.panels
        .iter()
        .map(|p| match p {
            Panel::Lines(l) => l.title.clone(),
            _ => String::new(),
        })
        .collect()
}

/// Issue 14, item 11: Fig. 9's panels have distinct labels, no literal
/// underscores, the line test marks its reset, and the path panels
/// label both starts.
#[test]
fn fig9_panels_are_labelled_distinctly_and_mark_the_reset() {
    let p = plan(2.0);
    let s = settings(&p).unwrap();
    let track = tracking(&tracking_config(&p, s.clone())).unwrap();
    let line = line_reset(&line_config(&p, s.clone())).unwrap();
    for (fig, name) in [
        (fig9ab(&track, &s.faults), "fig9ab"),
        (fig9cd(&line, &s.faults), "fig9cd"),
    ] {
        let t = titles(&fig);
        let mut tags: Vec<&str> = t
            .iter()
            .map(|x| x.split(')').next().unwrap_or(""))
            .collect();
        tags.sort_unstable();
        let n = tags.len();
        tags.dedup();
        assert_eq!(tags.len(), n, "{name}: a panel label appears twice: {t:?}");
        for l in crate::figures::figure_labels(&fig) {
            assert!(!l.contains('_'), "{name}: literal underscore in {l:?}");
        }
    }
    let cd = fig9cd(&line, &s.faults);
    let resets = cd
        .panels
        .iter()
        .filter(|p| {
            matches!(p, Panel::Lines(l) if l.vlines.iter().any(|v| v.label.contains("reset") && (v.x - line.event_time).abs() < 1e-9))
        })
        .count();
    assert_eq!(
        resets,
        cd.panels.len(),
        "every Fig. 9 c, d panel marks the reset"
    );
    let ab = fig9ab(&track, &s.faults);
    let starts: Vec<String> = ab
        .panels
        .iter()
        .filter_map(|p| match p {
            Panel::Lines(l) => Some(l.markers.iter().map(|m| m.label.clone())),
            _ => None,
        })
        .flatten()
        .collect();
    for want in ["reference start", "robot start"] {
        assert!(starts.iter().any(|m| m == want), "{want}: {starts:?}");
    }
}

/// Issue 27, item 10: a lost run (EKF-HCE of seed 0) does not set Fig. 9
/// (c.ii)'s and (c.ii′)'s y scale: the axes are the extent of the runs that
/// were not lost, and the lost one is named so, off scale.
#[test]
fn fig9_lost_run_is_drawn_off_scale() {
    let p = plan(2.0);
    let s = settings(&p).unwrap();
    let mut line = line_reset(&line_config(&p, s.clone())).unwrap();
    let t_r = line.event_time;
    // The short run has not settled: call every other run recovered.
    for r in &mut line.runs {
        r.summary.steady_state_error = 1e-4;
    }
    let run = line
        .runs
        .iter_mut()
        .find(|r| r.kind == dualctl_sim::ControllerKind::EkfHce)
        .unwrap();
    for r in &mut run.outcome.records {
        if r.t >= t_r {
            r.pose_error = 6.77 * (r.t - t_r + 0.1);
        }
    }
    run.summary.steady_state_error = 6.0;
    assert!(crate::analysis::is_lost(&run.summary));
    let fig = fig9cd(&line, &s.faults);
    let c_panels: Vec<&dualctl_plot::LinePanel> = fig
        .panels
        .iter()
        .filter_map(|p| match p {
            Panel::Lines(l) if l.title.starts_with("(c.ii") => Some(l),
            _ => None,
        })
        .collect();
    assert_eq!(c_panels.len(), 2, "{:?}", titles(&fig));
    for l in c_panels {
        let (_, hi) = l.y_range.expect("a y range");
        assert!(hi < 1.0, "{}: y up to {hi}, set by the lost run", l.title);
        assert!(l.title.contains("EKF-HCE lost"), "{}", l.title);
        let names: Vec<&str> = l.series.iter().map(|s| s.name.as_str()).collect();
        assert!(
            names
                .iter()
                .any(|n| n.starts_with("EKF-HCE: lost, off scale")),
            "{names:?}"
        );
        assert!(names.contains(&"EKF-DUA"), "{names:?}");
    }
}
