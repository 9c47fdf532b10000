//! Unit tests of the Table II analysis and its claims.

use super::*;
use dualctl_sim::TrialParams;

/// Costs `exp(μ + spread)` per controller, 30 trials each.
fn rows(mu: [f64; 8]) -> Vec<CostRow> {
    let params = TrialParams {
        load_mass: 0.0,
        load_offset: 0.0,
        friction_r: 0.1,
        friction_l: 0.1,
    };
    let mut out = Vec::new();
    for (k, kind) in ControllerKind::PAPER.into_iter().enumerate() {
        for t in 0..30u64 {
            let cost = (mu[k] + 0.1 * ((t * 7 + k as u64) % 11) as f64 - 0.5).exp();
            out.push(CostRow {
                trial: t,
                controller: kind.into(),
                cost,
                params,
                max_torque: 0.0,
                diverged: false,
                diverged_at: None,
                partial_cost: cost,
            });
        }
    }
    out
}

/// A claim holds when its difference is significant in its direction,
/// fails when a step is significant the other way, and is not
/// significant otherwise.
#[test]
fn verdicts_follow_direction_and_significance() {
    // EKF-HCE, EKF-CAU, EKF-DUA, UT-HCE, UT-CAU, UT-DUA, NTNA, PTNA.
    let a = analyse(&rows([-2.0, -2.0, -2.0, -3.0, -1.0, -4.0, 0.0, -6.0])).unwrap();
    let v: Vec<(String, Verdict)> = a
        .claims()
        .into_iter()
        .map(|c| (c.claim, c.verdict))
        .collect();
    let get = |name: &str| v.iter().find(|(c, _)| c == name).unwrap().1;
    assert_eq!(get("UT-HCE beats EKF-HCE"), Verdict::Holds);
    assert_eq!(get("UT-CAU beats EKF-CAU"), Verdict::Fails);
    assert_eq!(get("UT-DUA beats EKF-DUA"), Verdict::Holds);
    // Dual < cautious holds, but cautious is significantly worse than HCE.
    assert_eq!(get("UT-DUA < UT-CAU < UT-HCE"), Verdict::Fails);
    // Three identical EKF groups: no difference either way.
    assert_eq!(get("EKF-DUA < EKF-CAU < EKF-HCE"), Verdict::NotSignificant);
    assert_eq!(
        get("all 15 pairwise differences of ln C significant"),
        Verdict::Fails
    );
    assert_eq!(Verdict::NotSignificant.to_string(), "not significant");
}

/// Issue 14, item 10: the means figure joins the modes of one scheme only
/// (no segment from EKF-DUA to UT-HCE) and names its x axis; item 9: the
/// boxplot's axis says what C is, and no label has a literal underscore
/// other than C(k_end)'s.
#[test]
fn means_lines_stay_within_a_scheme() {
    let a = analyse(&rows([-2.0, -2.0, -2.0, -3.0, -1.0, -4.0, 0.0, -6.0])).unwrap();
    let fig = a.means_figure();
    let dualctl_plot::Panel::Means(p) = &fig.panels[0] else {
        panic!("a means panel")
    };
    assert!(!p.x_label.is_empty());
    assert_eq!(p.lines.len(), 2, "{:?}", p.lines);
    for line in &p.lines {
        let schemes: std::collections::BTreeSet<bool> = line
            .iter()
            .map(|&i| p.groups[i].name.starts_with("UT-"))
            .collect();
        assert_eq!(schemes.len(), 1, "a line across schemes: {line:?}");
        // Consecutive groups: the line never jumps over another group.
        assert!(line.windows(2).all(|w| w[1] == w[0] + 1), "{line:?}");
    }
    let covered: usize = p.lines.iter().map(Vec::len).sum();
    assert_eq!(covered, 6);
    let fig = a.boxplot_figure();
    let dualctl_plot::Panel::Box(b) = &fig.panels[0] else {
        panic!("a box panel")
    };
    assert!(b.log_y && b.y_label.contains("Σ") && b.y_label.contains("log scale"));
    // The figure title is not repeated as the panel title.
    assert!(b.title.is_empty() || b.title != fig.title);
}

/// Issue 27, item 15: the default and the calibrated boxplots (and means)
/// each say their reading, in the title and with its settings.
#[test]
fn each_reading_has_its_own_title() {
    use crate::config::Scenario;
    let a = analyse(&rows([-2.0, -2.0, -2.0, -3.0, -1.0, -4.0, 0.0, -6.0])).unwrap();
    let meta = |mut s: Scenario| {
        s.montecarlo.trials = 40;
        s.simulation.seed = 7;
        serde_json::json!({ "scenario": s, "trials": 40 })
    };
    let d = Reading::of(&meta(Scenario::default()));
    let c = Reading::of(&meta(Scenario::paper_calibrated()));
    assert_eq!(d.name, Some("default reading"));
    assert_eq!(c.name, Some("calibrated reading"));
    assert!(
        c.settings.contains("v0 = 2.0 m/s") && c.settings.contains("reference's speed"),
        "{}",
        c.settings
    );
    assert!(
        d.settings.contains("v0 = 0.0 m/s") && d.settings.contains("at rest"),
        "{}",
        d.settings
    );
    let mut other = Scenario::default();
    other.trajectory.v0 = 1.0;
    assert_eq!(Reading::of(&meta(other)).name, None);
    let (bd, bc) = (a.boxplot_figure_of(&d), a.boxplot_figure_of(&c));
    assert_ne!(bd.title, bc.title);
    assert!(bc.title.contains("calibrated reading"), "{}", bc.title);
    let panel = |f: &dualctl_plot::Figure| crate::figures::figure_labels(f).join(" | ");
    assert!(panel(&bc).contains(&c.settings), "{}", panel(&bc));
    let (md, mc) = (a.means_figure_of(&d), a.means_figure_of(&c));
    assert_ne!(md.title, mc.title);
    assert!(panel(&mc).contains(&c.settings));
}
