//! The paper's claims about the runs of Figs. 5 and 9 (one run per
//! controller, not a Monte Carlo study), checked against those runs: the
//! dual controllers settle no later and no worse than the others.

use super::{Claim, Verdict};
use dualctl_sim::ControllerKind;
use std::fmt::Write as _;

/// Steady state of a run for the figure claims: the mean `‖pᵣ − p‖` over its
/// last quarter.
fn steady_error(recs: &[dualctl_sim::StepRecord]) -> f64 {
    let tail = &recs[recs.len() - recs.len() / 4..];
    if tail.is_empty() {
        return f64::NAN;
    }
    tail.iter().map(|r| r.pose_error).sum::<f64>() / tail.len() as f64
}

/// Settling time of a run for the figure claims (s): the first `t` from which
/// `‖pᵣ − p‖` stays within twice its steady state ([`steady_error`]).
fn settling_time(recs: &[dualctl_sim::StepRecord]) -> f64 {
    let band = 2.0 * steady_error(recs);
    recs.iter()
        .rposition(|r| r.pose_error > band)
        .and_then(|i| recs.get(i + 1))
        .map_or(0.0, |r| r.t)
}

/// The modes of one scheme "converge to the same steady state" when their
/// steady-state errors are within this factor of one another.
pub const SAME_STEADY_STATE_RATIO: f64 = 3.0;

fn verdict(holds: bool) -> Verdict {
    if holds {
        Verdict::Holds
    } else {
        Verdict::Fails
    }
}

/// The paper's Fig. 5 story checked on the runs of `compare` (from zero
/// initial error), per scheme: HCE has the highest peak torque and the
/// largest peak pose error; cautious is the most sluggish (the latest
/// settling time, `settling_time`); dual lies in between (peak torque
/// below HCE's, settling no later than cautious); all three modes converge
/// to the same steady state (within [`SAME_STEADY_STATE_RATIO`]). One run
/// each, so a verdict is holds or fails (no significance).
#[must_use]
pub fn fig5_claims(results: &[(ControllerKind, dualctl_sim::SimResult)]) -> Vec<Claim> {
    use ControllerKind::*;
    let mut out = Vec::new();
    for [hce, cau, dua] in [[UtHce, UtCau, UtDua], [EkfHce, EkfCau, EkfDua]] {
        let get = |k: ControllerKind| results.iter().find(|(kk, _)| *kk == k).map(|r| &r.1);
        let (Some(h), Some(c), Some(d)) = (get(hce), get(cau), get(dua)) else {
            continue;
        };
        let (lh, lc, ld) = (hce.label(), cau.label(), dua.label());
        out.push(Claim {
            claim: format!("{lh} has the highest transient torque of {lh}, {lc}, {ld}"),
            verdict: verdict(h.max_torque > c.max_torque && h.max_torque > d.max_torque),
            detail: format!(
                "peak ‖τ‖ {:.2} vs {:.2} and {:.2} N m",
                h.max_torque, c.max_torque, d.max_torque
            ),
        });
        out.push(Claim {
            claim: format!("{lh} has the largest transient error of {lh}, {lc}, {ld}"),
            verdict: verdict(
                h.max_pose_error > c.max_pose_error && h.max_pose_error > d.max_pose_error,
            ),
            detail: format!(
                "peak ‖pᵣ − p‖ {:.4} vs {:.4} and {:.4} m, rad",
                h.max_pose_error, c.max_pose_error, d.max_pose_error
            ),
        });
        let [sh, sc, sd] = [h, c, d].map(|r| settling_time(&r.records));
        out.push(Claim {
            claim: format!("{lc} is the most sluggish of {lh}, {lc}, {ld}"),
            verdict: verdict(sc > sh && sc > sd),
            detail: format!(
                "settled (within 2× the steady state for good) at {sc:.2} s vs {sh:.2} and {sd:.2} s"
            ),
        });
        out.push(Claim {
            claim: format!("{ld} lies in between: less torque than {lh}, settled before {lc}"),
            verdict: verdict(d.max_torque < h.max_torque && sd <= sc),
            detail: format!(
                "peak ‖τ‖ {:.2} vs {:.2} N m; settled at {sd:.2} vs {sc:.2} s",
                d.max_torque, h.max_torque
            ),
        });
        let ss = [h, c, d].map(|r| steady_error(&r.records));
        let (lo, hi) = ss
            .iter()
            .fold((f64::INFINITY, 0.0f64), |(a, b), &v| (a.min(v), b.max(v)));
        out.push(Claim {
            claim: format!("{lh}, {lc}, {ld} converge to the same steady state"),
            verdict: verdict(hi.is_finite() && lo > 0.0 && hi / lo <= SAME_STEADY_STATE_RATIO),
            detail: format!(
                "mean ‖pᵣ − p‖ over the last quarter {:.2e}, {:.2e}, {:.2e} m, rad (ratio {:.1}, at most {SAME_STEADY_STATE_RATIO} allowed)",
                ss[0], ss[1], ss[2], hi / lo
            ),
        });
    }
    out
}

/// Whether a run of an experiment is *lost*
/// ([`Summary::is_lost`](dualctl_sim::experiment::Summary::is_lost), the one
/// definition).
#[must_use]
pub fn is_lost(s: &dualctl_sim::experiment::Summary) -> bool {
    s.is_lost()
}

/// `value` formatted `{:.2e}`, followed by " (lost)" when `s` is lost.
fn with_lost(value: f64, s: &dualctl_sim::experiment::Summary) -> String {
    if is_lost(s) {
        format!("{value:.2e} (lost)")
    } else {
        format!("{value:.2e}")
    }
}

/// The Fig. 9 statements of docs/results.md ("What holds") checked on the drawn
/// run (seed 0) of each experiment, from their summaries: the dual
/// controllers beat the nominal computed torque (NTNA) in steady state in the
/// tracking test; dual has the best transient after the reset in each scheme
/// (lowest peak error and cost of its three modes); UT is below EKF (lower
/// line-test cost in every mode and lower tracking steady-state error).
#[must_use]
pub fn fig9_claims(
    tracking: &[dualctl_sim::experiment::Summary],
    line: &[dualctl_sim::experiment::Summary],
) -> Vec<Claim> {
    use ControllerKind::*;
    let find = |s: &'_ [dualctl_sim::experiment::Summary], k: ControllerKind| {
        s.iter().find(|x| x.controller == k.label()).cloned()
    };
    let mut out = Vec::new();
    if let (Some(u), Some(e), Some(n)) = (
        find(tracking, UtDua),
        find(tracking, EkfDua),
        find(tracking, Ntna),
    ) {
        out.push(Claim {
            claim: "UT-DUA and EKF-DUA beat the nominal computed torque (NTNA) in steady state (tracking)".into(),
            verdict: verdict(
                u.steady_state_error < n.steady_state_error
                    && e.steady_state_error < n.steady_state_error,
            ),
            detail: format!(
                "steady-state ‖pᵣ − p‖ {:.2e} and {:.2e} vs {:.2e} m, rad",
                u.steady_state_error, e.steady_state_error, n.steady_state_error
            ),
        });
    }
    for kinds in [[UtHce, UtCau, UtDua], [EkfHce, EkfCau, EkfDua]] {
        let s: Vec<_> = kinds.iter().filter_map(|&k| find(line, k)).collect();
        if s.len() < 3 {
            continue;
        }
        let best_peak = s[2].peak_error <= s[0].peak_error && s[2].peak_error <= s[1].peak_error;
        let best_cost = s[2].cost <= s[0].cost && s[2].cost <= s[1].cost;
        out.push(Claim {
            claim: format!(
                "{} has the best transient after the reset of {}, {}, {}",
                kinds[2].label(),
                kinds[0].label(),
                kinds[1].label(),
                kinds[2].label()
            ),
            verdict: verdict(best_peak && best_cost),
            detail: {
                let lost: Vec<&str> = s
                    .iter()
                    .filter(|x| is_lost(x))
                    .map(|x| x.controller.as_str())
                    .collect();
                let mut d = format!(
                    "peak error {} vs {}, {} m, rad; cost {} vs {}, {} m² + rad²",
                    with_lost(s[2].peak_error, &s[2]),
                    with_lost(s[0].peak_error, &s[0]),
                    with_lost(s[1].peak_error, &s[1]),
                    with_lost(s[2].cost, &s[2]),
                    with_lost(s[0].cost, &s[0]),
                    with_lost(s[1].cost, &s[1])
                );
                if !lost.is_empty() {
                    let _ = write!(
                        d,
                        "; {} lost the robot (steady-state error above {} m, rad: it did not recover)",
                        lost.join(" and "),
                        dualctl_sim::experiment::LOST_ERROR
                    );
                }
                d
            },
        });
    }
    let pairs = [(UtHce, EkfHce), (UtCau, EkfCau), (UtDua, EkfDua)];
    let mut parts = Vec::new();
    let mut all = true;
    for (u, e) in pairs {
        if let (Some(a), Some(b)) = (find(line, u), find(line, e)) {
            all &= a.cost < b.cost;
            parts.push(format!("{} {:.2e} vs {:.2e}", u.label(), a.cost, b.cost));
        }
    }
    if let (Some(a), Some(b)) = (find(tracking, UtDua), find(tracking, EkfDua)) {
        all &= a.steady_state_error < b.steady_state_error;
        parts.push(format!(
            "tracking steady state {:.2e} vs {:.2e}",
            a.steady_state_error, b.steady_state_error
        ));
    }
    if !parts.is_empty() {
        out.push(Claim {
            claim: "UT below EKF (line-test cost of each mode, tracking steady state)".into(),
            verdict: verdict(all),
            detail: parts.join("; "),
        });
    }
    out
}

#[cfg(test)]
mod figure_claim_tests {
    use super::*;
    use dualctl_sim::experiment::Summary;

    pub(super) fn summary(name: &str, peak: f64, steady: f64, cost: f64) -> Summary {
        Summary {
            controller: name.into(),
            event_time: 0.0,
            peak_error: peak,
            peak_error_time: 0.0,
            steady_state_error: steady,
            steady_window: 5.0,
            recovery_time: None,
            peak_applied_torque: 1.0,
            peak_requested_torque: 1.0,
            time_saturated: 0.0,
            cost,
            diverged: false,
        }
    }

    /// Issue 14, item 13: each Fig. 9 verdict follows the numbers it is
    /// computed from (and flips when they do).
    #[test]
    fn fig9_verdicts_follow_the_data() {
        let tracking = vec![
            summary("UT-DUA", 0.4, 1e-4, 1.0),
            summary("EKF-DUA", 0.4, 2e-4, 1.0),
            summary("NTNA", 0.4, 5e-3, 1.0),
        ];
        let line: Vec<Summary> = [
            ("UT-HCE", 4e-4, 1e-5),
            ("UT-CAU", 8e-4, 7e-5),
            ("UT-DUA", 2e-4, 5e-6),
            ("EKF-HCE", 3e-4, 9e-6),
            ("EKF-CAU", 2e-4, 3e-5),
            ("EKF-DUA", 4e-4, 8e-6),
        ]
        .iter()
        .map(|&(n, p, c)| summary(n, p, 1e-6, c))
        .collect();
        let v = |t: &[Summary], l: &[Summary]| -> Vec<(String, Verdict)> {
            fig9_claims(t, l)
                .into_iter()
                .map(|c| (c.claim, c.verdict))
                .collect()
        };
        let got = v(&tracking, &line);
        assert_eq!(got.len(), 4, "{got:?}");
        assert_eq!(got[0].1, Verdict::Holds, "dual beat NTNA");
        assert_eq!(got[1].1, Verdict::Holds, "UT-DUA best after the reset");
        assert_eq!(got[2].1, Verdict::Fails, "EKF-DUA's peak is the highest");
        assert_eq!(got[3].1, Verdict::Fails, "UT-HCE costs more than EKF-HCE");
        // Flip the data, flip the verdicts.
        let mut t2 = tracking.clone();
        t2[2].steady_state_error = 1e-5;
        let mut l2 = line.clone();
        l2[5].peak_error = 1e-4;
        l2[0].cost = 1e-6;
        l2[1].cost = 1e-6;
        l2[2].cost = 1e-6;
        l2[0].cost = 2e-6;
        let got = v(&t2, &l2);
        assert_eq!(got[0].1, Verdict::Fails);
        assert_eq!(got[2].1, Verdict::Holds);
        assert_eq!(got[3].1, Verdict::Holds, "{got:?}");
    }
}

#[cfg(test)]
mod lost_tests {
    use super::*;
    use dualctl_sim::experiment::Summary;

    /// A line-test summary: reset at 10 s, the peak at 12 s.
    fn summary(name: &str, peak: f64, steady: f64) -> Summary {
        Summary {
            event_time: 10.0,
            peak_error_time: 12.0,
            ..super::figure_claim_tests::summary(name, peak, steady, peak * peak)
        }
    }

    /// Issue 27, item 10: the report says a lost run (seed 0's EKF-HCE,
    /// its error growing to 6.77 m) was lost, not only its peak.
    #[test]
    fn a_lost_run_is_said_to_be_lost() {
        let line = vec![
            summary("EKF-HCE", 6.77, 6.0),
            summary("EKF-CAU", 5e-4, 1e-5),
            summary("EKF-DUA", 4.47e-4, 1e-5),
        ];
        assert!(is_lost(&line[0]) && !is_lost(&line[1]));
        let c = fig9_claims(&[], &line);
        let d = &c
            .iter()
            .find(|c| c.claim.starts_with("EKF-DUA has the best transient"))
            .unwrap()
            .detail;
        assert!(d.contains("6.77e0 (lost)"), "{d}");
        assert!(d.contains("EKF-HCE lost the robot"), "{d}");
        assert!(!d.contains("4.47e-4 (lost)"), "{d}");
    }
}
