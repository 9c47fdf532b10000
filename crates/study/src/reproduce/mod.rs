//! Every result of the paper, regenerated with the built-in defaults into
//! one folder (`dualctl reproduce`), by plain calls of the study functions,
//! with a report tying them together.

use crate::config::{ConfigError, Scenario, TRIALS, TRIALS_ALLOWED};
use crate::error::{Result, StudyError};
use crate::experiment::Which;
use crate::journal::Existing;
use crate::output::{prepare_out_dir, write_atomic};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Options of `reproduce`.
#[derive(Debug, Clone, PartialEq)]
pub struct ReproduceOptions {
    /// Monte Carlo trials (500 in the paper).
    pub trials: u64,
    /// Worker threads of the Monte Carlo.
    pub threads: Option<usize>,
    /// Replace the results of an earlier reproduction in the folder.
    pub force: bool,
}

/// What `reproduce` did: each stage with its wall time, and the tables.
#[derive(Debug, Clone)]
pub struct Reproduction {
    /// The folder.
    pub dir: PathBuf,
    /// `(stage, seconds)`.
    pub timings: Vec<(String, f64)>,
    /// Total wall time (s).
    pub total: f64,
    /// The printed tables of each stage.
    pub text: String,
    /// The paper's claims checked, as `report.md` lists them.
    pub claims: ReproducedClaims,
}

/// The paper's claims checked by a reproduction, the objects `report.md`
/// lists (one source for the report and the console).
#[derive(Debug, Clone, Default)]
pub struct ReproducedClaims {
    /// Fig. 5 (one run per controller, the default reading).
    pub fig5: Vec<crate::analysis::Claim>,
    /// Table II's claims (Remark IV.1) in the default reading.
    pub table_ii: Vec<crate::analysis::Claim>,
    /// Table II's claims in the calibrated reading.
    pub table_ii_calibrated: Vec<crate::analysis::Claim>,
    /// Table II's claims in the fitted reading ([`Scenario::paper_fitted`]).
    pub table_ii_fitted: Vec<crate::analysis::Claim>,
    /// Fig. 9 (the drawn run, seed 0, the default reading).
    pub fig9: Vec<crate::analysis::Claim>,
}

/// `k of n` of `claims` hold.
fn hold_count(claims: &[crate::analysis::Claim]) -> (usize, usize) {
    (claims.iter().filter(|c| c.holds()).count(), claims.len())
}

impl ReproducedClaims {
    /// One line per reading: how many of the paper's claims hold in it,
    /// in total and by result, e.g. `default reading: 7 of 17 claims hold
    /// (Fig. 5: 6 of 10, Table II: 1 of 5, Fig. 9: 0 of 2)`; the
    /// calibrated and fitted readings check only Table II's.
    #[must_use]
    pub fn summary_lines(&self) -> Vec<String> {
        let line = |reading: &str, parts: &[(&str, &[crate::analysis::Claim])]| {
            let (k, n) = parts.iter().fold((0, 0), |(k, n), (_, c)| {
                let (a, b) = hold_count(c);
                (k + a, n + b)
            });
            let by: Vec<String> = parts
                .iter()
                .filter(|(_, c)| !c.is_empty())
                .map(|(what, c)| {
                    let (a, b) = hold_count(c);
                    format!("{what}: {a} of {b}")
                })
                .collect();
            format!(
                "{reading} reading: {k} of {n} claims hold ({})",
                by.join(", ")
            )
        };
        vec![
            line(
                "default",
                &[
                    ("Fig. 5", &self.fig5),
                    ("Table II", &self.table_ii),
                    ("Fig. 9", &self.fig9),
                ],
            ),
            line("calibrated", &[("Table II", &self.table_ii_calibrated)]),
            line("fitted", &[("Table II", &self.table_ii_fitted)]),
        ]
    }
}

/// The stages of a reproduction, as reported to `on_stage`.
pub const STAGES: [&str; 5] = [
    "Fig. 5 (compare)",
    "Table II, Figs. 6-7 (montecarlo)",
    "Table II, the calibrated reading (montecarlo-calibrated)",
    "Table II, the fitted reading (montecarlo-fitted)",
    "Fig. 9 (experiment all)",
];

/// Regenerates Fig. 5, Table II with Figs. 6-7 and Fig. 9 into `fig5/`,
/// `montecarlo/` and `experiments/` below `out` (default
/// `runs/<timestamp>-reproduce`), then `report.md`. `on_stage(label)` is
/// called before each stage, `progress` during the Monte Carlo.
pub fn reproduce(
    out: Option<&Path>,
    options: &ReproduceOptions,
    on_stage: &dyn Fn(&str),
    progress: &(dyn Fn(u64, u64) + Sync),
) -> Result<Reproduction> {
    if !TRIALS.contains(&options.trials) {
        return Err(StudyError::Config(ConfigError {
            key: "montecarlo.trials".into(),
            value: options.trials.to_string(),
            allowed: TRIALS_ALLOWED.into(),
        }));
    }
    crate::config::check_threads(options.threads)?;
    // Every stage's settings are built before the first file is written
    // (issue 13: a bad setting of a later stage used to leave `fig5/`).
    let fig5_plan = crate::compare::trial_scenario(&Scenario::default())?.build()?;
    let mut sc = Scenario::default();
    sc.montecarlo.trials = options.trials;
    let mc_plan = sc.build()?;
    let mut sc = Scenario::paper_calibrated();
    sc.montecarlo.trials = options.trials;
    let calibrated_plan = sc.build()?;
    let mut sc = Scenario::paper_fitted();
    sc.montecarlo.trials = options.trials;
    let fitted_plan = sc.build()?;
    let experiment_plan = Scenario::default().build()?;
    let dir = prepare_out_dir(out, "reproduce", options.force)?;
    let started = Instant::now();
    let mut timings = Vec::new();
    let mut text = String::new();
    let sub = |name: &str| -> Result<PathBuf> {
        prepare_out_dir(Some(&dir.join(name)), name, options.force)
    };

    // Fig. 5: the compare command's defaults (the robot of the seed's trial).
    on_stage(STAGES[0]);
    let t0 = Instant::now();
    let c = crate::compare::run(
        &fig5_plan,
        crate::compare::DEFAULT_INITIAL_ERROR,
        None,
        &sub("fig5")?,
    )?;
    text.push_str(&c.table_text());
    let fig5_claims = crate::analysis::fig5_claims(&c.results);
    timings.push((STAGES[0].to_string(), t0.elapsed().as_secs_f64()));

    on_stage(STAGES[1]);
    let t0 = Instant::now();
    let existing = if options.force {
        Existing::Overwrite
    } else {
        Existing::Refuse
    };
    let mc = crate::montecarlo::run(
        &mc_plan,
        &sub("montecarlo")?,
        existing,
        options.threads,
        progress,
    )?;
    text.push_str(&mc.analysis.table_text());
    let table_ii_claims = mc.analysis.claims();
    timings.push((STAGES[1].to_string(), t0.elapsed().as_secs_f64()));

    on_stage(STAGES[2]);
    let t0 = Instant::now();
    let mc = crate::montecarlo::run(
        &calibrated_plan,
        &sub("montecarlo-calibrated")?,
        existing,
        options.threads,
        progress,
    )?;
    text.push_str("Calibrated reading (examples/scenarios/paper-calibrated.toml):\n");
    text.push_str(&mc.analysis.table_text());
    let calibrated_claims = mc.analysis.claims();
    timings.push((STAGES[2].to_string(), t0.elapsed().as_secs_f64()));

    on_stage(STAGES[3]);
    let t0 = Instant::now();
    let mc = crate::montecarlo::run(
        &fitted_plan,
        &sub("montecarlo-fitted")?,
        existing,
        options.threads,
        progress,
    )?;
    text.push_str("Fitted reading (examples/scenarios/paper-fitted-rest.toml):\n");
    text.push_str(&mc.analysis.table_text());
    let fitted_claims = mc.analysis.claims();
    timings.push((STAGES[3].to_string(), t0.elapsed().as_secs_f64()));

    on_stage(STAGES[4]);
    let t0 = Instant::now();
    let e = crate::experiment::run(Which::All, &experiment_plan, &sub("experiments")?)?;
    text.push_str(&e.text);
    timings.push((STAGES[4].to_string(), t0.elapsed().as_secs_f64()));

    let claims = ReproducedClaims {
        fig5: fig5_claims,
        table_ii: table_ii_claims,
        table_ii_calibrated: calibrated_claims,
        table_ii_fitted: fitted_claims,
        fig9: crate::analysis::fig9_claims(
            &summaries(&dir.join("experiments/tracking/summary.json")),
            &summaries(&dir.join("experiments/line-reset/summary.json")),
        ),
    };
    let total = started.elapsed().as_secs_f64();
    write_atomic(
        &dir.join("report.md"),
        report(&dir, &timings, total, &claims).as_bytes(),
    )?;
    Ok(Reproduction {
        dir,
        timings,
        total,
        text,
        claims,
    })
}

fn read_json(path: &Path) -> Option<serde_json::Value> {
    serde_json::from_slice(
        &crate::output::read::read_capped(path, crate::output::read::SETTINGS_CAP, "settings file")
            .ok()?,
    )
    .ok()
}

/// The claims as a markdown list with their verdicts.
fn claims_list(s: &mut String, claims: &[crate::analysis::Claim]) {
    for c in claims {
        let _ = writeln!(s, "- {} — **{}** ({}).", c.claim, c.verdict, c.detail);
    }
    let _ = writeln!(s);
}

/// The per-controller summaries of an experiment's `summary.json`.
fn summaries(path: &Path) -> Vec<dualctl_sim::experiment::Summary> {
    let Some(j) = read_json(path) else {
        return Vec::new();
    };
    let f = |v: &serde_json::Value, k: &str| v[k].as_f64().unwrap_or(f64::NAN);
    j["summaries"]
        .as_array()
        .into_iter()
        .flatten()
        .map(|v| dualctl_sim::experiment::Summary {
            controller: v["controller"].as_str().unwrap_or("?").to_string(),
            event_time: f(v, "event_time"),
            peak_error: f(v, "peak_error"),
            peak_error_time: f(v, "peak_error_time"),
            steady_state_error: f(v, "steady_state_error"),
            steady_window: f(v, "steady_window"),
            recovery_time: v["recovery_time"].as_f64(),
            peak_applied_torque: f(v, "peak_applied_torque"),
            peak_requested_torque: f(v, "peak_requested_torque"),
            time_saturated: f(v, "time_saturated"),
            cost: f(v, "cost"),
            diverged: v["diverged"].as_bool().unwrap_or(false),
        })
        .collect()
}

fn report(dir: &Path, timings: &[(String, f64)], total: f64, claims: &ReproducedClaims) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "# dualctl reproduce: Bugeja & Fabri, UT-based dual adaptive control\n"
    );
    let _ = writeln!(s, "Everything below was regenerated with the built-in defaults (the paper's Section IV settings; the choices the paper leaves open are listed in docs/decisions.md) in {total:.1} s:\n");
    for (label, t) in timings {
        let _ = writeln!(s, "- {label}: {t:.1} s");
    }
    let _ = writeln!(s, "\nThe paper's claims checked below, how many hold:\n");
    for line in claims.summary_lines() {
        let _ = writeln!(s, "- {line}");
    }
    let _ = writeln!(
        s,
        "\n## Fig. 5: one trial, the three modes of each scheme\n"
    );
    let _ = writeln!(s, "![Fig. 5](fig5/fig5.png)\n");
    if let Some(j) = read_json(&dir.join("fig5/run.json")) {
        let _ = writeln!(
            s,
            "| Controller | cost C [m²] | max ‖pᵣ − p‖ [m, rad] | max ‖τ‖ [N m] |\n|---|---|---|---|"
        );
        for c in j["costs"].as_array().into_iter().flatten() {
            let _ = writeln!(
                s,
                "| {} | {} | {} | {} |",
                c["controller"].as_str().unwrap_or("?"),
                c["cost"]
                    .as_f64()
                    .map_or_else(|| "∞ (diverged)".to_string(), crate::analysis::fmt_v),
                crate::analysis::fmt_v(c["max_pose_error"].as_f64().unwrap_or(f64::NAN)),
                crate::analysis::fmt_v(c["max_torque"].as_f64().unwrap_or(f64::NAN))
            );
        }
        let _ = writeln!(s, "\nThe paper's Fig. 5 story: HCE issues very high transient torques and has the largest transient errors; cautious is the most sluggish; dual strikes the balance; all modes converge to the same steady state. Checked on these runs (one run each: holds or fails, no significance; settling = the first time from which ‖pᵣ − p‖ stays within twice its steady state, the mean over the last quarter of the run):\n");
    }
    claims_list(&mut s, &claims.fig5);
    let _ = writeln!(s, "## Table II and Figs. 6-7: the Monte Carlo comparison\n");
    let _ = writeln!(
        s,
        "The full analysis, each test in words: [montecarlo/report.md](montecarlo/report.md).\n"
    );
    let _ = writeln!(
        s,
        "![Fig. 6](montecarlo/boxplot.png)\n\n![Fig. 7](montecarlo/means.png)\n"
    );
    let default = read_json(&dir.join("montecarlo/stats.json"));
    let calibrated = read_json(&dir.join("montecarlo-calibrated/stats.json"));
    let fitted = read_json(&dir.join("montecarlo-fitted/stats.json"));
    if let (Some(d), Some(c), Some(f)) = (&default, &calibrated, &fitted) {
        let _ = writeln!(
            s,
            "Three readings of what the paper leaves open: the built-in defaults (a demanding trajectory from rest), the calibrated reading (`examples/scenarios/paper-calibrated.toml`: the trajectory starts at 2 m/s and the robot at the reference's speed; the analysis of [montecarlo-calibrated/report.md](montecarlo-calibrated/report.md)) and the fitted reading (`examples/scenarios/paper-fitted-rest.toml`: every open key fitted by `dualctl calibrate` to the whole of Table II with the peak speed of about 1 m/s the paper states, docs/calibrate.md; [montecarlo-fitted/report.md](montecarlo-fitted/report.md)). Medians (∞ where half the runs diverged), rank by mean ln C, diverged runs:\n"
        );
        let _ = writeln!(
            s,
            "| Controller | median [m²], default | median [m²], calibrated | median [m²], fitted | median [m²], paper | rank, default | rank, calibrated | rank, fitted | rank, paper | diverged, default | diverged, calibrated | diverged, fitted |\n|---|---|---|---|---|---|---|---|---|---|---|---|"
        );
        let cs = |j: &serde_json::Value| j["controllers"].as_array().cloned().unwrap_or_default();
        let med = |v: &serde_json::Value| {
            v["median"]
                .as_f64()
                .map_or("∞".into(), crate::analysis::fmt_v)
        };
        let rank = |v: &serde_json::Value| v["rank"].as_u64().map_or("-".into(), |r| r.to_string());
        for (((a, b), g), p) in cs(d)
            .iter()
            .zip(cs(c).iter())
            .zip(cs(f).iter())
            .zip(crate::analysis::PAPER_TABLE_II.iter())
        {
            let _ = writeln!(
                s,
                "| {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} |",
                a["name"].as_str().unwrap_or("?"),
                med(a),
                med(b),
                med(g),
                p.1,
                rank(a),
                rank(b),
                rank(g),
                p.5.map_or("-".into(), |r| r.to_string()),
                a["n_diverged"],
                b["n_diverged"],
                g["n_diverged"]
            );
        }
        let _ = writeln!(
            s,
            "\n### The paper's claims (Remark IV.1), checked in the three readings\n"
        );
        let _ = writeln!(
            s,
            "| claim | default | calibrated | fitted |\n|---|---|---|---|"
        );
        let verdict = |v: &crate::analysis::Claim| {
            format!(
                "**{}** ({})",
                if v.holds() { "holds" } else { "does not hold" },
                v.detail
            )
        };
        for ((a, b), g) in claims
            .table_ii
            .iter()
            .zip(&claims.table_ii_calibrated)
            .zip(&claims.table_ii_fitted)
        {
            let _ = writeln!(
                s,
                "| {} | {} | {} | {} |",
                a.claim,
                verdict(a),
                verdict(b),
                verdict(g)
            );
        }
    }
    let _ = writeln!(s, "\n## Fig. 9: Section IV-B on the simulated Neurobot\n");
    let _ = writeln!(s, "The realistic plant (torque lag, saturation, Coulomb friction, quantised encoders, parameter mismatch) and both experiments: [experiments/](experiments/).\n");
    let fig9 = &claims.fig9;
    if !fig9.is_empty() {
        let _ = writeln!(s, "The Fig. 9 statements of docs/results.md, checked on the drawn run (seed 0; its medians over seeds are `experiment --seeds 20`):\n");
        claims_list(&mut s, fig9);
    }
    for (sub, title) in [
        ("tracking", "Fig. 9 a, b: tracking"),
        (
            "line-reset",
            "Fig. 9 c, d: the line test with the estimator reset",
        ),
    ] {
        let base = dir.join("experiments").join(sub);
        if let Ok(entries) = std::fs::read_dir(&base) {
            let mut pngs: Vec<String> = entries
                .filter_map(|e| e.ok())
                .map(|e| e.file_name().to_string_lossy().to_string())
                .filter(|n| n.ends_with(".png"))
                .collect();
            pngs.sort();
            let _ = writeln!(s, "### {title}\n");
            for p in pngs {
                let _ = writeln!(s, "![{p}](experiments/{sub}/{p})\n");
            }
            if let Ok(text) = crate::output::read::read_text(
                &base.join("summary.txt"),
                crate::output::read::SETTINGS_CAP,
                "summary",
            ) {
                let _ = writeln!(s, "```\n{}\n```\n", text.trim_end());
            }
        }
    }
    s
}

#[cfg(test)]
mod tests;
