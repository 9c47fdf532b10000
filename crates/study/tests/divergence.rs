//! The Table II analysis of a study with diverged runs (issue 12): a
//! diverged run's cost is +∞; order statistics and Kruskal–Wallis count it
//! as the worst cost, the moments and the parametric tests use only the runs
//! that did not diverge. Checked against numpy, scipy and pingouin
//! (`tests/reference/divergence_reference.py` wrote `tests/data/divergence_reference.json`).

use dualctl_sim::montecarlo::CostRow;
use dualctl_sim::{ControllerKind, TrialParams};
use dualctl_study::analysis::analyse;
use serde_json::Value;

fn reference() -> Value {
    serde_json::from_str(include_str!("data/divergence_reference.json")).unwrap()
}

/// The robot of every row (the analysis does not read it).
const PARAMS: TrialParams = TrialParams {
    load_mass: 1.0,
    load_offset: 0.0,
    friction_r: 0.1,
    friction_l: 0.1,
};

fn rows(r: &Value) -> Vec<CostRow> {
    let mut out = Vec::new();
    for kind in ControllerKind::PAPER {
        // NTNA and PTNA: finite costs (not part of the tests).
        let source = if kind.is_adaptive() {
            kind.label()
        } else {
            "UT-DUA"
        };
        for (trial, v) in r["groups"][source].as_array().unwrap().iter().enumerate() {
            let cost = v.as_f64().unwrap_or(f64::INFINITY);
            let diverged = cost.is_infinite();
            out.push(CostRow {
                trial: trial as u64,
                controller: kind.into(),
                cost,
                params: PARAMS,
                max_torque: 1.0,
                diverged,
                diverged_at: diverged.then_some(0.05),
                partial_cost: if diverged { 0.0 } else { cost },
            });
        }
    }
    out
}

/// `got` is the number `want` of the reference to `tol`.
fn close_to(got: f64, want: &Value, tol: f64, what: &str) {
    close(got, want.as_f64().unwrap(), tol, what);
}

fn close(a: f64, b: f64, rel: f64, what: &str) {
    assert!(
        (a - b).abs() <= rel * b.abs().max(1e-300),
        "{what}: ours {a}, reference {b}"
    );
}

/// `None` in the reference is +∞.
fn inf_or(v: &Value) -> f64 {
    v.as_f64().unwrap_or(f64::INFINITY)
}

#[test]
fn statistics_with_divergences_match_the_reference_libraries() {
    let r = reference();
    let a = analyse(&rows(&r)).unwrap();
    for c in &a.controllers[..6] {
        let e = &r["controllers"][c.kind.label()];
        let name = c.kind.label();
        assert_eq!(c.n, e["n"].as_u64().unwrap() as usize, "{name} n");
        assert_eq!(c.n_diverged, e["n_diverged"].as_u64().unwrap() as usize);
        let median = inf_or(&e["median"]);
        if median.is_infinite() {
            assert_eq!(c.median, f64::INFINITY, "{name} median");
        } else {
            close(c.median, median, 1e-12, &format!("{name} median"));
        }
        let (q1, q3) = (inf_or(&e["q1"]), inf_or(&e["q3"]));
        let iqr = if q3.is_infinite() {
            f64::INFINITY
        } else {
            q3 - q1
        };
        if iqr.is_infinite() {
            assert_eq!(c.iqr, f64::INFINITY, "{name} IQR");
        } else {
            close(c.iqr, iqr, 1e-9, &format!("{name} IQR"));
        }
        close_to(c.mean, &e["mean"], 1e-12, "mean");
        close_to(c.variance, &e["variance"], 1e-10, "variance");
        close_to(c.log_mean, &e["log_mean"], 1e-12, "log mean");
        close_to(c.log_sd, &e["log_sd"], 1e-10, "log sd");
    }
    let (kw, lv, w) = (
        a.tests.kruskal_wallis.unwrap(),
        a.tests.levene.unwrap(),
        a.tests.welch.unwrap(),
    );
    for (got, test, key, tol, what) in [
        (kw.statistic, "kruskal_wallis", "statistic", 1e-10, "H"),
        (kw.p, "kruskal_wallis", "p", 1e-6, "KW p"),
        (lv.statistic, "levene", "statistic", 1e-10, "Levene"),
        (lv.p, "levene", "p", 1e-6, "Levene p"),
        (w.statistic, "welch", "statistic", 1e-10, "Welch F"),
        (w.df2, "welch", "df2", 1e-10, "Welch df2"),
        (w.p, "welch", "p", 1e-6, "Welch p"),
    ] {
        close_to(got, &r[test][key], tol, what);
    }
    let gh = r["games_howell"].as_array().unwrap();
    assert_eq!(a.games_howell.len(), gh.len());
    for pair in &a.games_howell {
        let (x, y) = (
            ControllerKind::ADAPTIVE[pair.a].label(),
            ControllerKind::ADAPTIVE[pair.b].label(),
        );
        let e = gh
            .iter()
            .find(|e| (e["a"] == x && e["b"] == y) || (e["a"] == y && e["b"] == x))
            .unwrap();
        close_to(pair.p, &e["p"], 1e-5, &format!("GH {x}-{y}"));
    }
}

/// Walks every number of a JSON document.
fn numbers(v: &Value, out: &mut Vec<f64>) {
    match v {
        Value::Number(n) => out.extend(n.as_f64()),
        Value::Array(a) => a.iter().for_each(|x| numbers(x, out)),
        Value::Object(o) => o.values().for_each(|x| numbers(x, out)),
        _ => {}
    }
}

/// HCE diverging in most trials at the first step is the worst controller
/// by median, not the best; no ln(0) = −708 appears anywhere; a median on
/// diverged runs is null in stats.json and ∞ in the tables.
#[test]
fn runs_that_diverge_at_the_first_step_are_the_worst_not_the_cheapest() {
    let a = analyse(&rows(&reference())).unwrap();
    let hce = &a.controllers[0];
    assert_eq!(hce.kind, ControllerKind::EkfHce);
    assert_eq!(hce.median_rank, Some(6));
    assert_eq!(hce.median, f64::INFINITY);
    let json = serde_json::to_value(a.to_json()).unwrap();
    assert!(json["controllers"][0]["median"].is_null());
    assert_eq!(json["controllers"][0]["n_diverged"], 9);
    assert_eq!(json["controllers"][0]["n"], 15);
    let mut all = Vec::new();
    numbers(&json, &mut all);
    assert!(all.iter().all(|v| *v > -700.0), "a ln(0) leaked");
    let table = a.table_text();
    assert!(table.lines().nth(2).unwrap().contains('∞'), "{table}");
    assert!(table.contains("(9 diverged)"));
    let report = a.report(&serde_json::json!({}));
    assert!(report.contains("its cost is +∞"));
}
