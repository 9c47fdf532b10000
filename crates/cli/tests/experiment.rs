//! End-to-end tests of `dualctl experiment` (Section IV-B in simulation).

use crate::cli::{each_refused_writing_nothing, refuses_a_full_folder_but_with_force};
use crate::support::{json as summary, ok, stderr, Scratch};
use std::path::Path;

fn csv_rows(path: &Path) -> (Vec<String>, usize) {
    let mut r = csv::Reader::from_path(path).unwrap();
    let header = r.headers().unwrap().iter().map(String::from).collect();
    let mut n = 0;
    for rec in r.records() {
        rec.unwrap();
        n += 1;
    }
    (header, n)
}

fn check_figure(stem: &Path) {
    for ext in ["svg", "png"] {
        let f = stem.with_extension(ext);
        let len = std::fs::metadata(&f)
            .unwrap_or_else(|_| panic!("{} missing", f.display()))
            .len();
        assert!(len > 1000, "{} is only {len} bytes", f.display());
    }
}

#[test]
fn experiment_commands_write_their_files() {
    let t = Scratch::new();

    let line = t.join("line");
    let stdout = ok(&t.run("experiment line-reset --duration 3 --reset-time 1 --out line"));
    assert!(
        stdout.contains("Line test with estimator reset"),
        "{stdout}"
    );
    for name in [
        "ekf-hce", "ekf-cau", "ekf-dua", "ut-hce", "ut-cau", "ut-dua",
    ] {
        assert!(stdout.contains(&name.to_ascii_uppercase()), "{stdout}");
        let (header, rows) = csv_rows(&line.join(format!("timeseries-{name}.csv")));
        assert_eq!(header[0], "t");
        assert!(header.iter().any(|h| h == "tau_req_r"));
        assert!(header.iter().any(|h| h == "saturated"));
        assert_eq!(rows, 601, "{name}: 3 s at 200 Hz");
    }
    check_figure(&line.join("fig9cd"));
    let j = summary(&line.join("summary.json"));
    assert_eq!(j["command"], "experiment line-reset");
    assert_eq!(j["line_reset"]["reset_step"], 200);
    assert_eq!(j["controller_settings"]["period"], 0.005);
    assert_eq!(j["controller_settings"]["ukf"]["kappa"], -24.0);
    assert_eq!(j["summaries"].as_array().unwrap().len(), 6);
    assert_eq!(j["plant"]["effects"]["saturation"], true);
    assert_eq!(
        j["line_reset"]["reset_estimate"].as_array().unwrap().len(),
        27
    );

    let track = t.join("track");
    let stdout = ok(&t.run("experiment tracking --duration 2 --no-encoder --no-lag --out track"));
    assert!(stdout.contains("NTNA"), "{stdout}");
    for name in ["ut-dua", "ekf-dua", "ntna"] {
        let (_, rows) = csv_rows(&track.join(format!("timeseries-{name}.csv")));
        assert_eq!(rows, 401);
    }
    check_figure(&track.join("fig9ab"));
    let j = summary(&track.join("summary.json"));
    assert_eq!(j["summaries"].as_array().unwrap().len(), 3);
    assert_eq!(j["plant"]["effects"]["encoder"], false);
    assert_eq!(j["plant"]["effects"]["torque_lag"], false);
    assert_eq!(j["plant"]["effects"]["coulomb_friction"], true);

    let both = t.join("all");
    let stdout = ok(&t.run("experiment all --duration 2 --reset-time 1 --seeds 2 --out all"));
    assert!(stdout.contains("Medians over seeds 0..=1"), "{stdout}");
    let j = summary(&both.join("summary.json"));
    assert!(j["tracking"].is_object() && j["line_reset"].is_object());
    check_figure(&both.join("tracking").join("fig9ab"));
    check_figure(&both.join("line-reset").join("fig9cd"));
    let (_, rows) = csv_rows(&both.join("tracking").join("seeds.csv"));
    assert_eq!(rows, 2 * 3);
    let (_, rows) = csv_rows(&both.join("line-reset").join("seeds.csv"));
    assert_eq!(rows, 2 * 6);
    report_tables_match_the_summaries(&both);
}

/// Each test's `report.md` holds its tables with units, one row per
/// controller, with the values of its `summary.json`; `experiment all`'s
/// own `report.md` is the two in order (the README embeds it).
fn report_tables_match_the_summaries(dir: &Path) {
    let mut joined = String::new();
    for test in ["tracking", "line-reset"] {
        let md = std::fs::read_to_string(dir.join(test).join("report.md")).unwrap();
        let j = summary(&dir.join(test).join("summary.json"));
        for s in j["summaries"].as_array().unwrap() {
            let name = s["controller"].as_str().unwrap();
            let row = md
                .lines()
                .find(|l| l.starts_with(&format!("| {name} |")))
                .unwrap_or_else(|| panic!("{test}: no row for {name} in\n{md}"));
            let cells: Vec<&str> = row.split('|').map(str::trim).collect();
            let peak: f64 = cells[2].parse().unwrap();
            let want = s["peak_error"].as_f64().unwrap();
            assert!(
                (peak - want).abs() <= 5e-4 * want.abs(),
                "{test} {name}: report {peak} vs summary {want}"
            );
        }
        for unit in ["peak err [m, rad]", "cost [m², rad²]", "peak ‖τ‖ [N m]"] {
            assert!(md.contains(unit), "{test}: no {unit:?} in\n{md}");
        }
        assert!(md.contains("Medians over seeds 0..=1"), "{md}");
        if !joined.is_empty() {
            joined.push('\n');
        }
        joined.push_str(&md);
    }
    assert_eq!(
        std::fs::read_to_string(dir.join("report.md")).unwrap(),
        joined
    );
}

#[test]
fn bad_experiment_input_is_exit_2_and_writes_nothing() {
    each_refused_writing_nothing(
        "experiment",
        &[
            ("bogus", "bogus"),
            ("tracking --duration 0", "--duration 0"),
            ("tracking --duration=-3", "-3"),
            ("line-reset --reset-time 30", "--reset-time 30"),
            ("all --duration 4 --reset-time 4", "--reset-time 4"),
            ("tracking --encoder-mode x3", "x3"),
            ("tracking --torque-limit 0", "--torque-limit 0"),
            ("tracking --applied-torque foo", "foo"),
            ("tracking --lag-ms nan", "NaN"),
            ("tracking --coulomb 0.1", "0.1"),
            ("line-reset --seeds 0", "--seeds 0"),
            ("tracking --v-max 5", "--v-max 5"),
        ],
    );
}

#[test]
fn experiment_never_overwrites_without_force() {
    let t = refuses_a_full_folder_but_with_force(
        "experiment tracking --duration 0.5 --out run",
        "summary.json",
    );
    assert_ne!(
        std::fs::read(t.join("run/summary.json")).unwrap(),
        b"precious"
    );
}

#[test]
fn experiment_takes_faults_from_flags_and_scenarios() {
    let t = Scratch::new();
    t.write("s.toml", "faults = [\"friction@1,right=0.4\"]\n");
    ok(&t.run(
        "experiment tracking --duration 3 --fault spike@1.5,magnitude=20 \
         --scenario s.toml --out t",
    ));
    let svg = std::fs::read_to_string(t.join("t/fig9ab.svg")).unwrap();
    assert!(svg.contains("fault: spike") && svg.contains("fault: friction"));
    let bad = t.run("experiment tracking --fault reset@1 --out x");
    assert_eq!(bad.status.code(), Some(2));
    assert!(stderr(&bad).contains("reset@1"));
    assert!(!t.join("x").exists());
}

#[test]
fn experiments_take_the_network_size() {
    let t = Scratch::new();
    ok(&t.run("experiment line-reset --neurons 3 --duration 1 --reset-time 0.5 --out n3"));
    let j = summary(&t.join("n3/summary.json"));
    assert_eq!(j["controller_settings"]["neurons"], 3);
    // N = 5 L + 2 parameters, and the UKF's kappa = 3 - N.
    assert_eq!(
        j["line_reset"]["reset_estimate"].as_array().unwrap().len(),
        17
    );
    assert_eq!(j["controller_settings"]["ukf"]["kappa"], -14.0);
    let bad = t.run("experiment tracking --neurons 7 --out n3");
    assert_eq!(bad.status.code(), Some(2));
    assert!(stderr(&bad).contains("--neurons 7"));
}
