//! The outputs of a finished study: `points.csv`, `study.json`, the
//! factor figures and `report.md`.

use super::*;

pub(super) fn write_outputs(
    study: &Study,
    results: &[(Analysis, Vec<CostRow>)],
    dir: &Path,
) -> Result<String> {
    let labels: Vec<String> = study.file.factors.iter().map(|f| f.key.label()).collect();
    let keys: Vec<&str> = labels.iter().map(String::as_str).collect();
    let head = |rest: &str| {
        let mut h = String::from("point");
        for k in &keys {
            h.push(',');
            h.push_str(k);
        }
        h.push(',');
        h.push_str(rest);
        h.push('\n');
        h
    };
    let prefix = |i: usize, p: &Point| {
        let mut s = i.to_string();
        for (_, v) in &p.values {
            s.push(',');
            s.push_str(&csv_field(&csv_value(v)));
        }
        s
    };
    let mut study_csv = head("controller,n,diverged,median,iqr,mean_log,median_lo,median_hi");
    let mut pairs_csv = head("first,second,wins_first,n,p_sign,median_ratio");
    let mut claims_csv = head("claim,verdict,detail");
    let mut report = String::from("# dualctl study\n\n");
    let _ = writeln!(
        report,
        "{} points ({} design), {} trials each, master seed {} (the same trials at every point).\n",
        study.points.len(),
        study.file.design,
        study.file.trials,
        study.file.seed
    );
    if !study.base.faults.is_empty() {
        let list: Vec<String> = study.base.faults.iter().map(|f| format!("`{f}`")).collect();
        let _ = writeln!(
            report,
            "Faults of the base scenario, injected at every point where a factor does not set `faults` (the same schedule in every trial and for every controller): {}.\n",
            list.join(", ")
        );
    }
    let _ = writeln!(
        report,
        "| point | {} | UT-HCE < EKF-HCE | UT-CAU < EKF-CAU | UT-DUA < EKF-DUA | claims holding |",
        keys.join(" | ")
    );
    let _ = writeln!(report, "|---|{}---|---|---|---|", "---|".repeat(keys.len()));
    let mut text = String::new();
    for (i, ((a, rows), p)) in results.iter().zip(&study.points).enumerate() {
        let pre = prefix(i, p);
        for c in &a.controllers {
            // The median's distribution-free 95 % interval (order
            // statistics; a diverged run's cost +∞ counts as the worst, as
            // in the median): empty when too few trials give one.
            let costs: Vec<f64> = rows
                .iter()
                .filter(|r| r.controller == c.kind)
                .map(|r| r.cost)
                .collect();
            let (lo, hi) = dualctl_stats::median_ci(&costs, MEDIAN_CI_LEVEL)
                .map_or((String::new(), String::new()), |(l, h)| {
                    (l.to_string(), h.to_string())
                });
            let _ = writeln!(
                study_csv,
                "{pre},{},{},{},{},{},{},{lo},{hi}",
                c.kind.label(),
                c.n,
                c.n_diverged,
                c.median,
                c.iqr,
                c.log_mean
            );
        }
        let mut cells = Vec::new();
        let mut named = Vec::new();
        for (x, y) in pairs_with(&p.scenario.montecarlo.baselines) {
            let pr = paired(rows, x, y);
            let _ = writeln!(
                pairs_csv,
                "{pre},{},{},{},{},{},{}",
                x.label(),
                y.label(),
                pr.wins,
                pr.n,
                pr.p,
                pr.median_ratio
            );
            if x.is_ekf() != y.is_ekf() && !ControllerKind::BASELINES.contains(&y) {
                cells.push(format!(
                    "{}/{} (p = {:.2e}, ratio {:.3})",
                    pr.wins, pr.n, pr.p, pr.median_ratio
                ));
                let mode = x.label().split_once('-').map_or(x.label(), |m| m.1);
                named.push(format!(
                    "{mode} {}/{} (p = {:.2e}, ratio {:.3})",
                    pr.wins, pr.n, pr.p, pr.median_ratio
                ));
            }
        }
        let claims = a.claims();
        let holding = claims.iter().filter(|c| c.holds()).count();
        for c in &claims {
            let _ = writeln!(
                claims_csv,
                "{pre},\"{}\",{},\"{}\"",
                c.claim,
                c.verdict,
                c.detail.replace('"', "'")
            );
        }
        let vals: Vec<String> = p.values.iter().map(|(_, v)| csv_value(v)).collect();
        let _ = writeln!(
            report,
            "| {i} | {} | {} | {holding} of {} |",
            vals.join(" | "),
            cells.join(" | "),
            claims.len()
        );
        let _ = writeln!(
            text,
            "point {i} ({}): UT < EKF in {}; {holding} of {} claims hold",
            p.values
                .iter()
                .map(|(k, v)| format!("{k} = {}", csv_value(v)))
                .collect::<Vec<_>>()
                .join(", "),
            named.join(", "),
            claims.len()
        );
    }
    let same = same_plans(&study.points);
    if !same.is_empty() {
        let _ = writeln!(report);
    }
    for line in &same {
        let _ = writeln!(text, "{line}");
        let _ = writeln!(report, "- {line}");
    }
    let _ = writeln!(report, "\nPer point and controller: `study.csv` (with the median's distribution-free 95 % interval, `median_lo`, `median_hi`); paired comparisons (wins of the first over the trials that are not ties, the two-sided sign test, the median paired cost ratio over trials in which neither diverged; with `montecarlo.baselines`, UT-DUA and EKF-DUA against each baseline too): `pairs.csv`; every claim's verdict: `claims.csv`.\n");
    for f in &study.file.factors {
        let name = figure_name(f);
        let _ = writeln!(report, "![{}]({name}.png)\n", f.key.label());
        let _ = writeln!(
            report,
            "![{}: the paired cost ratio UT/EKF]({name}-ratio.png)\n",
            f.key.label()
        );
    }
    write_atomic(&dir.join("study.csv"), study_csv.as_bytes())?;
    write_atomic(&dir.join("pairs.csv"), pairs_csv.as_bytes())?;
    write_atomic(&dir.join("claims.csv"), claims_csv.as_bytes())?;
    write_atomic(&dir.join("report.md"), report.as_bytes())?;
    factor_figures(study, results, dir)?;
    Ok(text)
}

/// `study-<key>` (keys joined with `+`; `.` and brackets as `-`).
pub(super) fn figure_name(f: &Factor) -> String {
    format!("study-{}", f.key.label().replace(['.', '[', ']'], "-"))
}

/// One figure per factor: median and quartiles of each adaptive controller
/// against the factor's level, the other factors at their base values
/// (the first point with that level if the base value is not a level).
pub(super) fn factor_figures(
    study: &Study,
    results: &[(Analysis, Vec<CostRow>)],
    dir: &Path,
) -> Result<()> {
    let base_of = |key: &str| study.base.value(key);
    for (fi, f) in study.file.factors.iter().enumerate() {
        let numeric: Option<Vec<f64>> = f
            .levels
            .iter()
            .map(|l| l.as_float().or_else(|| l.as_integer().map(|i| i as f64)))
            .collect();
        let x_of = |li: usize| numeric.as_ref().map_or(li as f64, |v| v[li]);
        let mut picks: Vec<(f64, usize)> = Vec::new();
        for (li, level) in f.levels.iter().enumerate() {
            let at_base = |p: &Point| {
                p.values
                    .iter()
                    .enumerate()
                    .all(|(j, (k, v))| j == fi || base_of(k).as_ref().is_none_or(|b| b == v))
            };
            let found = study
                .points
                .iter()
                .position(|p| p.values[fi].1 == *level && at_base(p))
                .or_else(|| study.points.iter().position(|p| p.values[fi].1 == *level));
            if let Some(pi) = found {
                picks.push((x_of(li), pi));
            }
        }
        let levels_note = if numeric.is_none() {
            format!(
                " (levels: {})",
                f.levels
                    .iter()
                    .map(csv_value)
                    .collect::<Vec<_>>()
                    .join(", ")
            )
        } else {
            String::new()
        };
        let mut fig = Figure::new(format!(
            "dualctl study: median cost and quartiles against {}{levels_note}",
            f.key.label()
        ))
        .with_columns(2)
        .with_panel_size(620, 460);
        // Median and quartiles of `kind` at each picked level, in `colour`.
        let with_kind = |panel: LinePanel, kind: ControllerKind, colour: (u8, u8, u8)| {
            let pick = |q: f64| -> Vec<(f64, f64)> {
                picks
                    .iter()
                    .filter_map(|(x, pi)| {
                        let costs: Vec<f64> = results[*pi]
                            .1
                            .iter()
                            .filter(|r| r.controller == kind)
                            .map(|r| r.cost)
                            .collect();
                        crate::analysis::quantile_with_divergence(&costs, q)
                            .ok()
                            .filter(|v| v.is_finite() && *v > 0.0)
                            .map(|v| (*x, v))
                    })
                    .collect()
            };
            panel
                .with_series(Series::line_and_points(kind.label(), pick(0.5)).with_color(colour))
                .with_series(
                    Series::dashed(
                        format!("{} lower, upper quartile", kind.label()),
                        pick(0.25),
                    )
                    .with_color(colour),
                )
                .with_series(Series::dashed("", pick(0.75)).with_color(colour))
        };
        let held = held_note(study, fi, &picks);
        let title = |what: String| {
            if held.is_empty() {
                what
            } else {
                format!("{what}; {held}")
            }
        };
        for (tag, kinds) in crate::figures::SCHEMES {
            let scheme = if tag == "i" { "UT-based" } else { "EKF-based" };
            let mut panel = LinePanel::new(
                title(format!("({tag}) {scheme} scheme")),
                factor_axis(f),
                "C(k_end) [m² + rad²], log scale",
            )
            .log_y(true);
            for (ci, kind) in kinds.iter().enumerate() {
                panel = with_kind(panel, *kind, crate::figures::MODE_COLOURS[ci]);
            }
            fig = fig.with_panel(panel);
        }
        // With baselines (`montecarlo.baselines`): the two dual laws against
        // them, on the same trials.
        let baselines: Vec<ControllerKind> = ControllerKind::BASELINES
            .into_iter()
            .filter(|b| {
                picks
                    .iter()
                    .any(|(_, pi)| results[*pi].1.iter().any(|r| r.controller == *b))
            })
            .collect();
        if !baselines.is_empty() {
            let mut panel = LinePanel::new(
                title("(iii) the dual laws against the baselines".into()),
                factor_axis(f),
                "C(k_end) [m² + rad²], log scale",
            )
            .log_y(true);
            let duals = [ControllerKind::UtDua, ControllerKind::EkfDua];
            for (ci, kind) in duals.into_iter().chain(baselines).enumerate() {
                panel = with_kind(
                    panel,
                    kind,
                    BASELINE_PANEL_COLOURS[ci % BASELINE_PANEL_COLOURS.len()],
                );
            }
            fig = fig.with_panel(panel);
        }
        crate::output::save_figure(&fig, &dir.join(figure_name(f)))?;
        crate::output::save_figure(
            &ratio_figure(f, &picks, results, &held, &levels_note),
            &dir.join(format!("{}-ratio", figure_name(f))),
        )?;
    }
    Ok(())
}

/// Colours of the dual laws and baselines panel: UT-DUA red (as the dual
/// mode's), EKF-DUA purple, then the baselines orange and grey.
const BASELINE_PANEL_COLOURS: [(u8, u8, u8); 4] = [
    (214, 39, 40),
    (148, 103, 189),
    (255, 127, 14),
    (127, 127, 127),
];

/// The paper's UT/EKF cost ratio (Table II: UT-DUA's mean 0.15 against
/// EKF-DUA's 0.91, medians 0.09 against 0.27): about a third.
pub const PAPER_UT_EKF_RATIO: f64 = 0.33;

/// The level of `study.csv`'s interval of each median (`median_lo`,
/// `median_hi`).
pub const MEDIAN_CI_LEVEL: f64 = 0.95;

/// The factor's axis label: its key with the unit of its range, when it
/// has one (`trajectory.v0 [m/s]`).
fn factor_axis(f: &Factor) -> String {
    let label = f.key.label();
    match crate::config::schema::find(&label).map(|k| k.allowed) {
        Some(crate::config::schema::Allowed::Range(r)) if !r.unit.is_empty() => {
            format!("{label} [{}]", r.unit)
        }
        _ => label,
    }
}

/// What the figures of factor `fi` hold the other factors at: the levels
/// of the points drawn (`picks`; those at the base's level of every other
/// factor, where there is one), e.g. `other factors held at
/// simulation.initial_speed = rest`; empty for a single factor.
fn held_note(study: &Study, fi: usize, picks: &[(f64, usize)]) -> String {
    let others: Vec<String> = study
        .file
        .factors
        .iter()
        .enumerate()
        .filter(|(j, _)| *j != fi)
        .map(|(j, g)| {
            let mut levels: Vec<String> = picks
                .iter()
                .map(|(_, pi)| csv_value(&study.points[*pi].values[j].1))
                .collect();
            levels.dedup();
            format!("{} = {}", g.key.label(), levels.join(" / "))
        })
        .collect();
    if others.is_empty() {
        String::new()
    } else {
        format!("other factors held at {}", others.join(", "))
    }
}

/// The study's question in one panel: the median paired cost ratio
/// UT/EKF of each mode with its 95 % interval ([`ratio_interval`])
/// against the factor, on one log axis, with the line ratio = 1 (UT and
/// EKF alike) and the paper's ratio of about a third marked.
fn ratio_figure(
    f: &Factor,
    picks: &[(f64, usize)],
    results: &[(Analysis, Vec<CostRow>)],
    held: &str,
    levels_note: &str,
) -> Figure {
    use ControllerKind::*;
    let title = if held.is_empty() {
        "median paired cost ratio, 95 % interval".to_string()
    } else {
        format!("median paired cost ratio, 95 % interval; {held}")
    };
    let mut panel = LinePanel::new(
        title,
        factor_axis(f),
        "C(UT) / C(EKF), same trial, log scale",
    )
    .log_y(true);
    let (x0, x1) = picks
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), (x, _)| {
            (a.min(*x), b.max(*x))
        });
    for (ci, (ut, ekf, mode)) in [
        (UtHce, EkfHce, "HCE"),
        (UtCau, EkfCau, "CAU"),
        (UtDua, EkfDua, "DUA"),
    ]
    .into_iter()
    .enumerate()
    {
        let iv: Vec<(f64, (f64, f64, f64, usize))> = picks
            .iter()
            .filter_map(|(x, pi)| ratio_interval(&results[*pi].1, ut, ekf).map(|r| (*x, r)))
            .filter(|(_, r)| r.0 > 0.0 && r.1 > 0.0)
            .collect();
        let colour = crate::figures::MODE_COLOURS[ci];
        panel = panel
            .with_series(
                Series::line_and_points(
                    format!("{mode}: {} / {}", ut.label(), ekf.label()),
                    iv.iter().map(|(x, r)| (*x, r.0)).collect(),
                )
                .with_color(colour),
            )
            .with_series(
                Series::dashed(
                    format!("{mode}: 95 % interval"),
                    iv.iter().map(|(x, r)| (*x, r.1)).collect(),
                )
                .with_color(colour),
            )
            .with_series(
                Series::dashed("", iv.iter().map(|(x, r)| (*x, r.2)).collect()).with_color(colour),
            );
    }
    if x0.is_finite() {
        panel = panel
            .with_series(
                Series::line("ratio 1: UT and EKF alike", vec![(x0, 1.0), (x1, 1.0)])
                    .with_color((0, 0, 0)),
            )
            .with_series(
                Series::dashed(
                    format!("the paper's ratio, about {PAPER_UT_EKF_RATIO}"),
                    vec![(x0, PAPER_UT_EKF_RATIO), (x1, PAPER_UT_EKF_RATIO)],
                )
                .with_color((120, 120, 120)),
            );
    }
    Figure::new(format!(
        "dualctl study: paired cost ratio UT/EKF of each mode against {}{levels_note}",
        f.key.label()
    ))
    .with_columns(1)
    .with_panel_size(900, 520)
    .with_panel(panel)
}

/// What a point's runs depend on: its scenario with the settings that do
/// not change the run brought to one form (`simulation.initial_speed =
/// "reference"` on a reference that starts at rest is `"rest"`: both start
/// the wheels at 0). Two points with the same text run the same plan.
fn effective_plan(p: &Point) -> String {
    use dualctl_core::ReferenceTrajectory as _;
    let mut sc = p.scenario.clone();
    if sc.simulation.initial_speed == dualctl_sim::run::InitialSpeed::Reference {
        if let Ok(plan) = sc.build() {
            let r0 = plan.trajectory.sample(0.0);
            if r0.v == 0.0 && r0.omega == 0.0 {
                sc.simulation.initial_speed = dualctl_sim::run::InitialSpeed::Rest;
            }
        }
    }
    format!("{sc:?}")
}

/// One line for each point whose plan equals an earlier point's
/// ([`effective_plan`]): `point 2 runs the same plan as point 0
/// (simulation.initial_speed = reference vs rest does not change the run)`.
pub(super) fn same_plans(points: &[Point]) -> Vec<String> {
    let plans: Vec<String> = points.iter().map(effective_plan).collect();
    let mut out = Vec::new();
    for (j, pj) in plans.iter().enumerate() {
        let Some(i) = plans[..j].iter().position(|pi| pi == pj) else {
            continue;
        };
        let moot: Vec<String> = points[j]
            .values
            .iter()
            .zip(&points[i].values)
            .filter(|(a, b)| a.1 != b.1)
            .map(|(a, b)| format!("{} = {} vs {}", a.0, csv_value(&a.1), csv_value(&b.1)))
            .collect();
        out.push(format!(
            "point {j} runs the same plan as point {i} ({} does not change the run): their results are the same",
            moot.join(", ")
        ));
    }
    out
}
