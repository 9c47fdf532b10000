//! Issue 29: the baselines `pi` and `ce-rls` from the command line. A
//! Monte Carlo with `--controllers pi,ce-rls` runs the paper's
//! eight plus the two baselines as extra rows (no rank, no paper values),
//! and leaves the eight's rows exactly as a run without them; every
//! command that cannot take a baseline refuses it by name (exit 2).

use crate::support::{json, ok, refused, Scratch};

#[test]
fn a_monte_carlo_with_the_baselines_runs_beside_the_eight() {
    let t = Scratch::new();
    // A paper kind (it always runs) or a baseline twice is refused by name,
    // and nothing is written.
    for bad in ["pi,ce-rls,ekf-dua", "pi,pi"] {
        let e = refused(
            &t.run(&format!(
                "montecarlo --trials 3 --controllers {bad} --out bad"
            )),
            &[
                "--controllers",
                "each at most once (the paper's eight always run)",
            ],
        );
        assert_eq!(e.lines().count(), 1, "{e}");
        assert!(!t.join("bad").exists());
    }
    let out = ok(&t.run(
        "montecarlo --trials 3 --duration 4 --seed 5 --threads 1 --controllers pi,ce-rls --out with",
    ));
    assert!(out.contains("3 trials x 10 controllers"), "{out}");
    assert!(out.contains("\nPI ") && out.contains("\nCE-RLS "), "{out}");
    ok(&t.run("montecarlo --trials 3 --duration 4 --seed 5 --threads 1 --out plain"));
    let with = std::fs::read_to_string(t.join("with/costs.csv")).unwrap();
    let plain = std::fs::read_to_string(t.join("plain/costs.csv")).unwrap();
    let lines: Vec<&str> = with.lines().collect();
    assert_eq!(lines.len(), 1 + 3 * 10);
    let names: Vec<&str> = lines[1..11]
        .iter()
        .map(|l| l.split(',').nth(1).unwrap())
        .collect();
    assert_eq!(
        names,
        [
            "EKF-HCE", "EKF-CAU", "EKF-DUA", "UT-HCE", "UT-CAU", "UT-DUA", "NTNA", "PTNA", "PI",
            "CE-RLS"
        ]
    );
    // The eight's rows are the plain run's, byte for byte.
    let eight: Vec<&str> = lines
        .iter()
        .copied()
        .filter(|l| !l.contains(",PI,") && !l.contains(",CE-RLS,"))
        .collect();
    assert_eq!(eight, plain.lines().collect::<Vec<_>>());
    for l in &lines[1..] {
        let cost: f64 = l.split(',').nth(2).unwrap().parse().unwrap();
        assert!(cost.is_finite() && cost > 0.0, "{l}");
    }
    // Table II: the baselines are extra rows with no rank and no paper values.
    let summary = std::fs::read_to_string(t.join("with/summary.csv")).unwrap();
    let pi = summary.lines().find(|l| l.starts_with("PI,")).unwrap();
    let cells: Vec<&str> = pi.split(',').collect();
    // rank (10) and the paper's five columns (12..17) are empty.
    assert_eq!(cells.len(), 17, "{pi}");
    assert!(
        cells[10].is_empty() && cells[12..].iter().all(|c| c.is_empty()),
        "{pi}"
    );
    let stats = json(&t.join("with/stats.json"));
    let ctrl = stats["controllers"].as_array().unwrap();
    assert_eq!(ctrl.len(), 10);
    assert!(ctrl[8]["rank"].is_null() && ctrl[9]["rank"].is_null());
    let ranks: Vec<u64> = ctrl[..6]
        .iter()
        .filter_map(|c| c["rank"].as_u64())
        .collect();
    assert_eq!(ranks.len(), 6);
    // Resuming with other baselines is refused, naming the key.
    refused(
        &t.run("montecarlo --trials 3 --duration 4 --seed 5 --threads 1 --controllers pi --out with --resume"),
        &["montecarlo.baselines"],
    );
    // A finished run resumes as it is.
    ok(&t.run(
        "montecarlo --trials 3 --duration 4 --seed 5 --threads 1 --controllers ce-rls,pi --out with --resume",
    ));
}

#[test]
fn simulate_and_faultbench_take_the_baselines_and_bad_lists_are_refused_by_name() {
    let t = Scratch::new();
    for kind in ["pi", "ce-rls"] {
        let out = ok(&t.run(&format!(
            "simulate --controller {kind} --duration 3 --out s-{kind}"
        )));
        assert!(out.contains(&kind.to_uppercase()), "{out}");
    }
    // The fault bench runs them as its columns; a baseline twice, or a
    // controller that learns nothing, is refused before any file.
    for (list, needle) in [("pi,pi", "each controller once"), ("ptna", "ptna")] {
        let e = refused(
            &t.run(&format!(
                "faultbench --controllers {list} --seeds 1 --out fb"
            )),
            &["--controllers", needle],
        );
        assert_eq!(e.lines().count(), 1, "{e}");
    }
    let table = ok(&t.run("faultbench --controllers pi,ce-rls --seeds 1 --out fb"));
    assert!(table.contains("| fault | level | PI | CE-RLS |"), "{table}");
    let md = std::fs::read_to_string(t.join("fb").join("faultbench.md")).unwrap();
    assert!(
        md.contains("PI and CE-RLS (a baseline has no estimator layers"),
        "{md}"
    );
    let bad = t.write("bad.toml", "[montecarlo]\nbaselines = [\"ut-dua\"]\n");
    refused(
        &t.run_args(&[
            "montecarlo",
            "--scenario",
            bad.to_str().unwrap(),
            "--out",
            "m",
        ]),
        &["montecarlo.baselines = ut-dua"],
    );
}

/// A study runs the baselines of its base scenario at every point: each
/// is a row of `study.csv`, `pairs.csv` adds UT-DUA and EKF-DUA against
/// it, and the eight's rows are those of the same study without them.
#[test]
fn a_study_runs_the_baselines_beside_the_eight_and_pairs_the_dual_laws_with_them() {
    let t = Scratch::new();
    t.write(
        "base.toml",
        "[montecarlo]\nbaselines = [\"pi\", \"ce-rls\"]\n",
    );
    let factor = "trials = 3\nseed = 5\ndesign = \"full\"\n[[factor]]\nkey = \"trajectory.v0\"\nlevels = [0.0, 1.0]\n";
    let with = t.write("with.toml", &format!("base = \"base.toml\"\n{factor}"));
    let without = t.write("without.toml", factor);
    ok(&t.run_args(&["study", with.to_str().unwrap(), "--out", "st"]));
    ok(&t.run_args(&["study", without.to_str().unwrap(), "--out", "st0"]));
    let read = |p: &str| std::fs::read_to_string(t.path().join(p)).unwrap();
    let (study, study0) = (read("st/study.csv"), read("st0/study.csv"));
    let baseline_row = |l: &&str| l.contains(",PI,") || l.contains(",CE-RLS,");
    assert_eq!(study.lines().filter(baseline_row).count(), 2 * 2, "{study}");
    let eight: Vec<&str> = study.lines().filter(|l| !baseline_row(l)).collect();
    assert_eq!(eight, study0.lines().collect::<Vec<_>>());
    let pairs = read("st/pairs.csv");
    for (a, b) in [
        ("UT-DUA", "PI"),
        ("EKF-DUA", "PI"),
        ("UT-DUA", "CE-RLS"),
        ("EKF-DUA", "CE-RLS"),
    ] {
        let rows: Vec<&str> = pairs
            .lines()
            .filter(|l| l.contains(&format!(",{a},{b},")))
            .collect();
        assert_eq!(rows.len(), 2, "{a} vs {b} at each point: {pairs}");
        // wins_first, n: integers with wins <= n <= trials.
        for r in rows {
            let f: Vec<&str> = r.rsplitn(5, ',').collect();
            let (n, wins): (u64, u64) = (f[2].parse().unwrap(), f[3].parse().unwrap());
            assert!(wins <= n && n <= 3, "{r}");
        }
    }
    let pairs0 = read("st0/pairs.csv");
    assert_eq!(
        pairs
            .lines()
            .filter(|l| !l.contains(",PI,") && !l.contains(",CE-RLS,"))
            .collect::<Vec<_>>(),
        pairs0.lines().collect::<Vec<_>>()
    );
}
