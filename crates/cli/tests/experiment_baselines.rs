//! Issue 29 in `dualctl experiment`: `--controllers pi,ce-rls`
//! (`experiment.baselines`) runs the baselines in both tests beside the
//! test's own, whose outputs stay those of a run without them; a bad value
//! is one line naming the flag or key, exit 2, nothing written.

use crate::cli::each_refused_writing_nothing;
use crate::support::{json, ok, Scratch};

#[test]
fn the_baselines_run_in_both_tests_and_leave_the_tests_own_unchanged() {
    let t = Scratch::new();
    let out = ok(&t.run(
        "experiment all --duration 2 --reset-time 1 --seeds 2 --controllers ce-rls,pi --out with",
    ));
    assert!(out.contains("\nPI ") && out.contains("\nCE-RLS "), "{out}");
    ok(&t.run("experiment all --duration 2 --reset-time 1 --seeds 2 --out plain"));
    for (test, own) in [("tracking", 3), ("line-reset", 6)] {
        let w = t.join(&format!("with/{test}"));
        let p = t.join(&format!("plain/{test}"));
        for f in ["timeseries-pi.csv", "timeseries-ce-rls.csv"] {
            assert!(w.join(f).exists(), "{test}: {f}");
        }
        let (jw, jp) = (json(&w.join("summary.json")), json(&p.join("summary.json")));
        let sw = jw["summaries"].as_array().unwrap();
        let sp = jp["summaries"].as_array().unwrap();
        assert_eq!(sw.len(), own + 2, "{test}");
        assert_eq!(&sw[..own], &sp[..], "{test}: the test's own changed");
        assert_eq!(sw[own]["controller"], "PI");
        assert_eq!(sw[own + 1]["controller"], "CE-RLS");
        let medians = jw["seeds"]["medians"].as_array().unwrap();
        assert_eq!(medians.len(), own + 2);
        assert_eq!(
            &medians[..own],
            &jp["seeds"]["medians"].as_array().unwrap()[..]
        );
        let seeds = std::fs::read_to_string(w.join("seeds.csv")).unwrap();
        assert_eq!(seeds.lines().count(), 1 + 2 * (own + 2), "{seeds}");
        // Every time series of the test's own is the plain run's, byte for byte.
        for e in std::fs::read_dir(&p).unwrap() {
            let name = e.unwrap().file_name().into_string().unwrap();
            if name.starts_with("timeseries-") {
                assert_eq!(
                    std::fs::read(w.join(&name)).unwrap(),
                    std::fs::read(p.join(&name)).unwrap(),
                    "{test}/{name}"
                );
            }
        }
    }
}

#[test]
fn bad_baselines_are_one_line_exit_2_and_write_nothing() {
    let t = each_refused_writing_nothing(
        "experiment tracking --duration 1",
        &[
            ("--controllers ut-dua", "--controllers"),
            ("--controllers ntna", "ntna"),
            ("--controllers pi,pi", "--controllers"),
            ("--controllers pid", "'pid'"),
        ],
    );
    let o = t.run_args(&[
        "experiment",
        "tracking",
        "--controllers",
        "",
        "--out",
        "run",
    ]);
    crate::cli::assert_usage_error(&o, "--controllers");
    assert!(!t.join("run").exists());
    for (toml, needle) in [
        ("baselines = [\"ekf-dua\"]", "experiment.baselines"),
        (
            "baselines = [\"ce-rls\", \"ce-rls\"]",
            "experiment.baselines",
        ),
        ("baselines = [\"lqr\"]", "lqr"),
        ("baselines = 3", "experiment.baselines"),
        ("baselines = [1]", "experiment.baselines"),
    ] {
        let f = t.write("bad.toml", &format!("[experiment]\n{toml}\n"));
        let o = t.run_args(&[
            "experiment",
            "tracking",
            "--duration",
            "1",
            "--scenario",
            f.to_str().unwrap(),
            "--out",
            "run",
        ]);
        crate::cli::assert_usage_error(&o, needle);
        assert!(
            !t.join("run").exists(),
            "{toml} created the output directory"
        );
    }
}
