//! `dualctl study`: a what-if study end to end.

use crate::support::{all_exist, ok, refused, Scratch};

const STUDY: &str = "base = \"base.toml\"\ntrials = 3\nseed = 5\ndesign = \"full\"\n[[factor]]\nkey = \"trajectory.v0\"\nlevels = [0.0, 1.0]\n[[factor]]\nkey = \"simulation.initial_speed\"\nlevels = [\"rest\", \"reference\"]\n";

/// A scratch folder with the study `s.toml` (of `STUDY`) and its base.
fn setup() -> Scratch {
    let t = Scratch::new();
    t.write("base.toml", "[trajectory]\nduration = 3.0\n");
    t.write("s.toml", STUDY);
    t
}

#[test]
fn a_full_factorial_writes_every_file_and_resumes() {
    let t = setup();
    let out = t.join("out");
    ok(&t.run("study s.toml --out out"));
    all_exist(
        &out,
        &[
            "study.csv",
            "pairs.csv",
            "claims.csv",
            "report.md",
            "study.json",
            "study-trajectory-v0.svg",
            "study-trajectory-v0.png",
            "study-simulation-initial_speed.png",
        ],
    );
    let lines = |n: &str| {
        std::fs::read_to_string(out.join(n))
            .unwrap()
            .lines()
            .count()
    };
    // 4 points: 8 controllers, 7 pairs, 6 claims each (plus the header).
    assert_eq!(lines("study.csv"), 1 + 4 * 8);
    assert_eq!(lines("pairs.csv"), 1 + 4 * 7);
    assert_eq!(lines("claims.csv"), 1 + 4 * 6);
    let head = std::fs::read_to_string(out.join("study.csv")).unwrap();
    assert!(head.starts_with(
        "point,trajectory.v0,simulation.initial_speed,controller,n,diverged,median,iqr,mean_log,median_lo,median_hi\n0,0.0,rest,EKF-HCE,3,"
    ), "{head}");
    // Three trials give no 95 % interval of the median (6 are needed): empty.
    assert!(head.lines().skip(1).all(|l| l.ends_with(",,")), "{head}");
    // The same trials at every point: the first point's robots are the last's.
    let costs =
        |i: usize| std::fs::read_to_string(out.join(format!("points/{i:03}/costs.csv"))).unwrap();
    let robot = |t: &str| -> Vec<String> {
        t.lines()
            .skip(1)
            .map(|l| l.split(',').skip(3).take(4).collect::<Vec<_>>().join(","))
            .collect()
    };
    assert_eq!(robot(&costs(0)), robot(&costs(3)));
    // Refused without --resume or --force; resumed without rerunning.
    refused(&t.run("study s.toml --out out"), &["--resume"]);
    let before = costs(2);
    ok(&t.run("study s.toml --out out --resume"));
    assert_eq!(costs(2), before);
    assert_eq!(lines("pairs.csv"), 1 + 4 * 7);
}

#[test]
fn bad_study_files_are_one_line_exit_2_with_file_and_line() {
    let t = setup();
    for (bad, needle) in [
        (
            STUDY.replace("[0.0, 1.0]", "[0.0, -1.0]"),
            "s.toml:6:1: factor trajectory.v0",
        ),
        (
            STUDY.replace("trajectory.v0", "trajectory.v00"),
            "trajectory.v00",
        ),
        (
            STUDY.replace("\"reference\"", "\"fast\""),
            "simulation.initial_speed",
        ),
        (STUDY.replace("trials = 3", "trials = 1"), "trials = 1"),
        (
            STUDY.replace("design = \"full\"", "design = \"random\""),
            "random",
        ),
    ] {
        t.write("s.toml", &bad);
        refused(&t.run("study s.toml --out out"), &[needle]);
        assert!(!t.join("out").exists(), "wrote output for a bad study");
    }
}

/// Issue 25, item 21: resuming a study whose file changed names the first
/// differing setting with both values (it said only "the settings differ").
#[test]
fn a_resume_with_a_changed_study_names_the_setting() {
    let t = setup();
    ok(&t.run("study s.toml --out out"));
    for (changed, needle) in [
        (
            STUDY.replace("seed = 5", "seed = 6"),
            "seed: journal has 5, this run 6",
        ),
        (
            STUDY.replace("[0.0, 1.0]", "[0.0, 2.0]"),
            "factor[0].levels[1]: journal has 1.0, this run 2.0",
        ),
    ] {
        t.write("s.toml", &changed);
        refused(&t.run("study s.toml --out out --resume"), &[needle]);
    }
}

/// The study example of docs/studies.md runs as the page says to save it: at the
/// root of the checkout, its `base` relative to it (issue 27, item 11).
/// (With 2 trials for the test's time; the file is otherwise as printed.)
#[test]
fn the_documented_study_example_runs_where_the_docs_save_it() {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let readme = std::fs::read_to_string(root.join("docs/studies.md")).unwrap();
    let block = readme
        .split("<!-- readme-study -->")
        .nth(1)
        .and_then(|b| b.split("<!-- end readme-study -->").next())
        .expect("the study example between its markers");
    let toml = block
        .trim()
        .strip_prefix("```toml")
        .and_then(|b| b.strip_suffix("```"))
        .expect("a toml block");
    assert!(toml.contains("trials = 200"), "{toml}");
    let t = crate::support::Scratch::new();
    std::fs::create_dir_all(t.join("examples/scenarios")).unwrap();
    std::fs::copy(
        root.join("examples/scenarios/paper-simulation.toml"),
        t.join("examples/scenarios/paper-simulation.toml"),
    )
    .unwrap();
    t.write("my-study.toml", &toml.replace("trials = 200", "trials = 2"));
    crate::support::ok(&t.run("study my-study.toml --out study"));
    // Saved elsewhere, the base is named with the path it resolved to.
    std::fs::create_dir_all(t.join("elsewhere")).unwrap();
    t.write("elsewhere/my-study.toml", toml);
    crate::support::refused(
        &t.run("study elsewhere/my-study.toml --out study2"),
        &[
            "base = \"examples/scenarios/paper-simulation.toml\"",
            "elsewhere/examples/scenarios",
        ],
    );
}
