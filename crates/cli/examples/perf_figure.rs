//! Reads criterion's results (`<target>/criterion/**/new/{benchmark,estimates}.json`),
//! prints every benchmark's median as a Markdown table, fits the log-log
//! slopes of the scaling benchmarks and draws them:
//!
//! ```sh
//! CARGO_TARGET_DIR=/tmp/target-bench cargo bench -p dualctl-bench --bench scaling -- --warm-up-time 1 --measurement-time 3
//! CARGO_TARGET_DIR=/tmp/target-bench cargo run --release -p dualctl --example perf_figure [-- --criterion DIR --out docs/perf]
//! ```
//!
//! writes `docs/perf/scaling.{svg,png}` and `docs/perf/scaling.csv`. The
//! criterion directory defaults to `$CARGO_TARGET_DIR/criterion`, else the
//! workspace's `target/criterion`.

use dualctl_plot::{save, Figure, LinePanel, Series};
use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

/// One benchmark's result: criterion's median point estimate and the 10th
/// percentile of its per-sample means (`sample.json`), both in ns.
#[derive(Debug, Clone, Copy)]
struct Estimate {
    median: f64,
    p10: f64,
}

/// `full_id → estimate` of every benchmark under `dir`.
fn medians(dir: &Path, out: &mut BTreeMap<String, Estimate>) {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return;
    };
    for e in entries.flatten() {
        let p = e.path();
        if !p.is_dir() {
            continue;
        }
        if p.file_name().is_some_and(|n| n == "new") {
            let read = |f: &str| -> Option<serde_json::Value> {
                serde_json::from_str(&std::fs::read_to_string(p.join(f)).ok()?).ok()
            };
            let (Some(b), Some(est)) = (read("benchmark.json"), read("estimates.json")) else {
                continue;
            };
            let (Some(id), Some(median)) = (
                b["full_id"].as_str(),
                est["median"]["point_estimate"].as_f64(),
            ) else {
                continue;
            };
            let p10 = read("sample.json")
                .and_then(|s| {
                    let iters = s["iters"].as_array()?;
                    let times = s["times"].as_array()?;
                    let mut per: Vec<f64> = iters
                        .iter()
                        .zip(times)
                        .filter_map(|(i, t)| Some(t.as_f64()? / i.as_f64()?))
                        .collect();
                    per.sort_by(f64::total_cmp);
                    per.get(per.len() / 10).copied()
                })
                .unwrap_or(median);
            out.insert(id.to_string(), Estimate { median, p10 });
        } else if p.file_name().is_some_and(|n| n != "base" && n != "report") {
            medians(&p, out);
        }
    }
}

/// Least-squares slope and intercept of `ln y` on `ln x`.
fn loglog_fit(points: &[(f64, f64)]) -> Option<(f64, f64)> {
    if points.len() < 2 {
        return None;
    }
    let n = points.len() as f64;
    let (lx, ly): (Vec<f64>, Vec<f64>) = points.iter().map(|(x, y)| (x.ln(), y.ln())).unzip();
    let mx = lx.iter().sum::<f64>() / n;
    let my = ly.iter().sum::<f64>() / n;
    let sxy: f64 = lx.iter().zip(&ly).map(|(x, y)| (x - mx) * (y - my)).sum();
    let sxx: f64 = lx.iter().map(|x| (x - mx) * (x - mx)).sum();
    let b = sxy / sxx;
    Some((b, my - b * mx))
}

/// Relative least squares `t ≈ Σ_i c_i N^{p_i}` (minimising `Σ ((model − t)/t)²`)
/// through 3 × 3 normal equations; `None` if they are singular.
fn power_fit(points: &[(f64, f64)], powers: [f64; 3]) -> Option<[f64; 3]> {
    let mut a = [[0.0f64; 4]; 3];
    for &(n, t) in points {
        let row: Vec<f64> = powers.iter().map(|p| n.powf(*p) / t).collect();
        for i in 0..3 {
            for j in 0..3 {
                a[i][j] += row[i] * row[j];
            }
            a[i][3] += row[i];
        }
    }
    // Gaussian elimination with partial pivoting.
    for col in 0..3 {
        let piv = (col..3).max_by(|&i, &j| a[i][col].abs().total_cmp(&a[j][col].abs()))?;
        a.swap(col, piv);
        if a[col][col].abs() < 1e-300 {
            return None;
        }
        let pivot = a[col];
        for (r, row) in a.iter_mut().enumerate() {
            if r != col {
                let f = row[col] / pivot[col];
                for (x, p) in row.iter_mut().zip(pivot.iter()).skip(col) {
                    *x -= f * p;
                }
            }
        }
    }
    Some([a[0][3] / a[0][0], a[1][3] / a[1][1], a[2][3] / a[2][2]])
}

fn human(ns: f64) -> String {
    if ns >= 1e9 {
        format!("{:.2} s", ns / 1e9)
    } else if ns >= 1e6 {
        format!("{:.2} ms", ns / 1e6)
    } else if ns >= 1e3 {
        format!("{:.2} µs", ns / 1e3)
    } else {
        format!("{ns:.1} ns")
    }
}

fn run() -> Result<(), String> {
    let manifest = Path::new(env!("CARGO_MANIFEST_DIR"));
    let workspace = manifest
        .parent()
        .and_then(Path::parent)
        .unwrap_or(manifest)
        .to_path_buf();
    let mut criterion = std::env::var_os("CARGO_TARGET_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| workspace.join("target"))
        .join("criterion");
    let mut out_dir = workspace.join("docs/perf");
    let mut it = std::env::args().skip(1);
    while let Some(a) = it.next() {
        match a.as_str() {
            "--criterion" => criterion = it.next().ok_or("--criterion needs a directory")?.into(),
            "--out" => out_dir = it.next().ok_or("--out needs a directory")?.into(),
            other => {
                return Err(format!(
                    "unknown argument '{other}' (--criterion DIR, --out DIR)"
                ))
            }
        }
    }
    let mut all = BTreeMap::new();
    medians(&criterion, &mut all);
    if all.is_empty() {
        return Err(format!(
            "no criterion results under {} (run the benchmarks first)",
            criterion.display()
        ));
    }
    println!("| benchmark | median | p10 of the samples |\n|---|---|---|");
    for (id, m) in &all {
        println!("| `{id}` | {} | {} |", human(m.median), human(m.p10));
    }

    // Time per step against N = 5L + 2, and per trial against the length.
    let series_of = |prefix: &str, p10: bool| -> Vec<(f64, f64)> {
        let mut v: Vec<(f64, f64)> = all
            .iter()
            .filter_map(|(id, m)| {
                let p: f64 = id.strip_prefix(prefix)?.parse().ok()?;
                Some((p, if p10 { m.p10 } else { m.median }))
            })
            .collect();
        v.sort_by(|a, b| a.0.total_cmp(&b.0));
        v
    };
    let to_n = |v: Vec<(f64, f64)>| -> Vec<(f64, f64)> {
        v.into_iter().map(|(l, t)| (5.0 * l + 2.0, t)).collect()
    };
    let series = |prefix: &str| series_of(prefix, false);
    let ekf = to_n(series("scaling/ekf/"));
    let ukf = to_n(series("scaling/ukf/"));
    let trial = series("trial/");
    let ekf_p10 = to_n(series_of("scaling/ekf/", true));
    let ukf_p10 = to_n(series_of("scaling/ukf/", true));
    let trial_p10 = series_of("trial/", true);
    if ekf.is_empty() && ukf.is_empty() && trial.is_empty() {
        return Err(
            "no scaling results (run `cargo bench -p dualctl-bench --bench scaling`)".into(),
        );
    }

    let mut csv = String::from("benchmark,parameter,n,median_ns,p10_ns\n");
    for (name, v, w) in [("ekf_step", &ekf, &ekf_p10), ("ukf_step", &ukf, &ukf_p10)] {
        for ((n, t), (_, t10)) in v.iter().zip(w.iter()) {
            writeln!(csv, "{name},{},{n},{t},{t10}", (n - 2.0) / 5.0).expect("write");
        }
    }
    for ((s, t), (_, t10)) in trial.iter().zip(&trial_p10) {
        writeln!(csv, "trial,{s},,{t},{t10}").expect("write");
    }

    println!("\n| fit (log-log least squares) | slope (medians) | slope (p10) |\n|---|---|---|");
    let fit = |label: &str, v: &[(f64, f64)], w: &[(f64, f64)]| -> Option<f64> {
        let (b, _) = loglog_fit(v)?;
        let b10 = loglog_fit(w).map_or(f64::NAN, |f| f.0);
        println!("| {label} | {b:.2} | {b10:.2} |");
        Some(b)
    };
    let tail = |v: &[(f64, f64)], n_min: f64| -> Vec<(f64, f64)> {
        v.iter().copied().filter(|p| p.0 >= n_min).collect()
    };
    let head = |v: &[(f64, f64)], n_max: f64| -> Vec<(f64, f64)> {
        v.iter().copied().filter(|p| p.0 <= n_max).collect()
    };
    // A controller's step against N: every L, L = 1..5 (N ≤ 27) and
    // L = 10..20 (N ≥ 52), whose slope is returned.
    let step_fits = |name: &str, v: &[(f64, f64)], w: &[(f64, f64)]| -> Option<f64> {
        fit(&format!("{name} step vs N, L = 1..20"), v, w);
        let (v5, w5) = (head(v, 27.0), head(w, 27.0));
        fit(&format!("{name} step vs N, L = 1..5"), &v5, &w5);
        let (v10, w10) = (tail(v, 52.0), tail(w, 52.0));
        fit(&format!("{name} step vs N, L = 10..20"), &v10, &w10)
    };
    let ekf_tail = step_fits("EKF-DUA", &ekf, &ekf_p10);
    let ukf_tail = step_fits("UT-DUA", &ukf, &ukf_p10);
    let trial_slope = fit("trial vs trajectory length, 10..80 s", &trial, &trial_p10);
    // The operation-count model: a constant, the O(N²) work (sigma points or
    // Jacobian, the rank-2 update of P) and the O(N³) Cholesky factorisation.
    println!("\n| model `t ≈ c₀ + c₂N² + c₃N³` (relative least squares) | c₀ | c₂ | c₃ | N³ share at N = 27 | at N = 102 | N where N³ = N² term |\n|---|---|---|---|---|---|---|");
    for (name, v) in [("EKF-DUA", &ekf), ("UT-DUA", &ukf)] {
        if v.len() < 3 {
            continue;
        }
        if let Some([c0, c2, c3]) = power_fit(v, [0.0, 2.0, 3.0]) {
            let share = |n: f64| 100.0 * c3 * n.powi(3) / (c0 + c2 * n * n + c3 * n.powi(3));
            println!(
                "| {name} | {} | {:.3} ns | {:.4} ns | {:.0} % | {:.0} % | {:.0} |",
                human(c0),
                c2,
                c3,
                share(27.0),
                share(102.0),
                c2 / c3
            );
        }
    }
    let with_slope = |name: &str, b: Option<f64>, range: &str| match b {
        Some(b) => format!("{name} (slope {b:.2} {range})"),
        None => name.to_string(),
    };

    // The figure: log-log, drawn as log10 x against a log y axis.
    let lg = |v: &[(f64, f64)], scale: f64| -> Vec<(f64, f64)> {
        v.iter().map(|(x, y)| (x.log10(), y / scale)).collect()
    };
    let reference = |v: &[(f64, f64)], power: f64, scale: f64| -> Vec<(f64, f64)> {
        let Some(&(x1, y1)) = v.last() else {
            return Vec::new();
        };
        v.iter()
            .map(|(x, _)| (x.log10(), y1 / scale * (x / x1).powf(power)))
            .collect()
    };
    let log_panel = |title, x, y| LinePanel::new(title, x, y).log_y(true);
    let mut steps = log_panel(
        "Time per control step against N = 5L + 2 (L = 1…20)",
        "log10 N",
        "median time per step [µs]",
    );
    if !ekf.is_empty() {
        steps = steps.with_series(Series::line_and_points(
            with_slope("EKF-DUA", ekf_tail, "for L ≥ 10"),
            lg(&ekf, 1e3),
        ));
    }
    if !ukf.is_empty() {
        steps = steps
            .with_series(Series::line_and_points(
                with_slope("UT-DUA", ukf_tail, "for L ≥ 10"),
                lg(&ukf, 1e3),
            ))
            .with_series(Series::dashed(
                "∝ N³ (through UT-DUA at L = 20)",
                reference(&ukf, 3.0, 1e3),
            ))
            .with_series(Series::dashed(
                "∝ N² (through UT-DUA at L = 20)",
                reference(&ukf, 2.0, 1e3),
            ));
    }
    if !ekf.is_empty() {
        steps = steps.with_series(Series::dashed(
            "∝ N² (through EKF-DUA at L = 20)",
            reference(&ekf, 2.0, 1e3),
        ));
    }
    let mut trials = log_panel(
        "Time per Monte Carlo trial (8 controllers + plant)",
        "log10 (trajectory length / s)",
        "median time per trial [ms]",
    );
    if !trial.is_empty() {
        trials = trials
            .with_series(Series::line_and_points(
                with_slope("trial", trial_slope, "over 10–80 s"),
                lg(&trial, 1e6),
            ))
            .with_series(Series::dashed("∝ length", reference(&trial, 1.0, 1e6)));
    }
    let fig = Figure::new(
        "dualctl scaling (log-log; slopes: least-squares fits of ln t on ln N or ln length)",
    )
    .with_panel(steps)
    .with_panel(trials)
    .with_columns(2)
    .with_panel_size(760, 520);
    std::fs::create_dir_all(&out_dir).map_err(|e| format!("{}: {e}", out_dir.display()))?;
    let paths = save(&fig, &out_dir.join("scaling")).map_err(|e| e.to_string())?;
    let csv_path = out_dir.join("scaling.csv");
    std::fs::write(&csv_path, csv).map_err(|e| format!("{}: {e}", csv_path.display()))?;
    for p in paths.iter().chain([&csv_path]) {
        eprintln!("wrote {}", p.display());
    }
    Ok(())
}

fn main() -> ExitCode {
    match run() {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("perf_figure: {e}");
            ExitCode::FAILURE
        }
    }
}
