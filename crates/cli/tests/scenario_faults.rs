//! Issue 25, items 6 and 7: a scenario's `faults` are applied by every
//! command that runs the scenario (`montecarlo`, its shards, `compare`,
//! `study`, also as a factor) or refused by name (`faultbench`); a
//! non-finite cost is a diverged run, degenerate trajectories are refused,
//! and `--resume` and `merge` accept every file dualctl writes, diverged
//! trials included.

use std::fs;
use std::path::Path;
use std::process::{Command, Output};

fn dualctl(dir: &Path, args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_dualctl"))
        .current_dir(dir)
        .args(args)
        .output()
        .expect("run dualctl")
}

fn ok(o: &Output) -> String {
    assert!(
        o.status.success(),
        "exit {:?}: {}",
        o.status.code(),
        String::from_utf8_lossy(&o.stderr)
    );
    String::from_utf8_lossy(&o.stdout).into_owned()
}

/// Exit 2, one line naming every one of `needles`.
fn refused(o: &Output, needles: &[&str]) -> String {
    let err = String::from_utf8_lossy(&o.stderr).into_owned();
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert_eq!(err.trim_end().lines().count(), 1, "{err}");
    for n in needles {
        assert!(err.contains(n), "{n:?} not in {err}");
    }
    err
}

const FREEZE: &str = "faults = [\"freeze@1,duration=30\"]\n";

/// `plain.toml` (a 3 s run) and `freeze.toml` (the same with a sensor
/// frozen from 1 s on) in `d`.
fn scenarios(d: &Path) {
    fs::write(d.join("plain.toml"), "[trajectory]\nduration = 3.0\n").unwrap();
    fs::write(
        d.join("freeze.toml"),
        format!("{FREEZE}[trajectory]\nduration = 3.0\n"),
    )
    .unwrap();
}

fn mc(d: &Path, scenario: &str, out: &str, extra: &[&str]) -> Output {
    let mut args = vec![
        "montecarlo",
        "--trials",
        "4",
        "--seed",
        "3",
        "--threads",
        "2",
        "--scenario",
        scenario,
        "--out",
        out,
    ];
    args.extend_from_slice(extra);
    dualctl(d, &args)
}

fn column(costs: &str, i: usize) -> Vec<String> {
    costs
        .lines()
        .skip(1)
        .map(|l| l.split(',').nth(i).unwrap().to_string())
        .collect()
}

#[test]
fn montecarlo_applies_the_scenarios_faults_and_resume_names_them() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    scenarios(d);
    ok(&mc(d, "plain.toml", "plain", &[]));
    ok(&mc(d, "freeze.toml", "freeze", &[]));
    let plain = fs::read_to_string(d.join("plain/costs.csv")).unwrap();
    let freeze = fs::read_to_string(d.join("freeze/costs.csv")).unwrap();
    // The same trials (robot columns: common random numbers), other costs.
    for i in 3..=6 {
        assert_eq!(column(&plain, i), column(&freeze, i), "column {i}");
    }
    let (cp, cf) = (column(&plain, 2), column(&freeze, 2));
    assert_eq!(cp.len(), 32);
    let adaptive_differ = cp
        .iter()
        .zip(&cf)
        .zip(column(&plain, 1))
        .filter(|((a, b), k)| a != b && !["NTNA", "PTNA"].contains(&k.as_str()))
        .count();
    assert_eq!(adaptive_differ, 24, "every adaptive run sees the freeze");
    // The settings, the statistics and the report name the faults.
    let meta: serde_json::Value =
        serde_json::from_str(&fs::read_to_string(d.join("freeze/montecarlo.json")).unwrap())
            .unwrap();
    assert_eq!(
        meta["scenario"]["faults"],
        serde_json::json!(["freeze@1,duration=30"])
    );
    let stats: serde_json::Value =
        serde_json::from_str(&fs::read_to_string(d.join("freeze/stats.json")).unwrap()).unwrap();
    assert_eq!(stats["faults"], serde_json::json!(["freeze@1,duration=30"]));
    let plain_stats: serde_json::Value =
        serde_json::from_str(&fs::read_to_string(d.join("plain/stats.json")).unwrap()).unwrap();
    assert!(plain_stats.get("faults").is_none());
    let report = fs::read_to_string(d.join("freeze/report.md")).unwrap();
    assert!(
        report.contains("Faults injected, the same schedule in every trial and for every controller: `freeze@1,duration=30`"),
        "{report}"
    );
    assert!(!fs::read_to_string(d.join("plain/report.md"))
        .unwrap()
        .contains("Faults injected"));
    // A resume with other faults is refused naming `faults`; nothing changes.
    let before = fs::read(d.join("freeze/costs.csv")).unwrap();
    refused(&mc(d, "plain.toml", "freeze", &["--resume"]), &["faults"]);
    assert_eq!(fs::read(d.join("freeze/costs.csv")).unwrap(), before);
    // The same faults resume (a finished run is re-analysed).
    ok(&mc(d, "freeze.toml", "freeze", &["--resume"]));
    assert_eq!(fs::read(d.join("freeze/costs.csv")).unwrap(), before);
    // Shards apply them too: merged, byte-identical to the whole run.
    for i in 0..2 {
        ok(&mc(
            d,
            "freeze.toml",
            &format!("s{i}"),
            &["--shard", &format!("{i}/2")],
        ));
    }
    ok(&dualctl(d, &["merge", "s0", "s1", "--out", "merged"]));
    assert_eq!(fs::read(d.join("merged/costs.csv")).unwrap(), before);
    assert_eq!(
        fs::read(d.join("merged/report.md")).unwrap(),
        fs::read(d.join("freeze/report.md")).unwrap()
    );
}

/// A payload removal the scenario's robot can take but a trial's lighter
/// robot cannot is refused before anything is written, naming `faults` and
/// the trial.
#[test]
fn montecarlo_checks_the_faults_against_every_trials_robot() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    // Table I's platform is 21 kg: 21 + 10 - 25 > 0 for the scenario's
    // robot, < 0 for a trial drawing less than 4 kg.
    fs::write(
        d.join("drop.toml"),
        "faults = [\"payload@1,mass=-25\"]\n[robot]\nload_mass = 10.0\n[trajectory]\nduration = 3.0\n",
    )
    .unwrap();
    ok(&dualctl(d, &["scenario", "check", "drop.toml"]));
    let o = dualctl(
        d,
        &[
            "montecarlo",
            "--trials",
            "8",
            "--seed",
            "11",
            "--scenario",
            "drop.toml",
            "--out",
            "out",
        ],
    );
    refused(&o, &["faults", "trial", "robot"]);
    assert!(!d.join("out").exists());
}

#[test]
fn compare_applies_the_scenarios_faults() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    scenarios(d);
    let run = |sc: &str, out: &str| {
        let stdout = ok(&dualctl(
            d,
            &["compare", "--scenario", sc, "--seed", "3", "--out", out],
        ));
        let j: serde_json::Value =
            serde_json::from_str(&fs::read_to_string(d.join(out).join("run.json")).unwrap())
                .unwrap();
        (stdout, j)
    };
    let (sp, jp) = run("plain.toml", "plain");
    let (sf, jf) = run("freeze.toml", "freeze");
    assert!(sf.contains("faults (every run): freeze@1"), "{sf}");
    assert!(!sp.contains("faults"), "{sp}");
    assert!(
        sf.contains("faults (every run): freeze@1,duration=30"),
        "{sf}"
    );
    assert_eq!(jf["faults"], serde_json::json!(["freeze@1,duration=30"]));
    assert_eq!(jp["faults"], serde_json::json!([]));
    let (cp, cf) = (
        jp["costs"].as_array().unwrap(),
        jf["costs"].as_array().unwrap(),
    );
    let mut seen = 0;
    for (a, b) in cp.iter().zip(cf) {
        let k = a["controller"].as_str().unwrap();
        // Every adaptive run that reaches the onset (1 s) sees the freeze.
        let reached = a["diverged_at"].as_f64().is_none_or(|t| t > 1.0);
        if !["NTNA", "PTNA"].contains(&k) && reached {
            assert_ne!(a, b, "{k}: the freeze changed nothing");
            seen += 1;
        }
    }
    assert!(seen >= 4, "{cp:?}");
    // The two runs from the initial error too.
    assert_ne!(jp["initial_error_runs"], jf["initial_error_runs"]);
}

#[test]
fn study_applies_faults_as_a_factor_and_from_the_base() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    scenarios(d);
    fs::write(
        d.join("f.toml"),
        "base = \"plain.toml\"\ntrials = 2\nseed = 3\n[[factor]]\nkey = \"faults\"\nlevels = [[], [\"freeze@1,duration=30\"]]\n",
    )
    .unwrap();
    ok(&dualctl(d, &["study", "f.toml", "--out", "by-factor"]));
    let csv = fs::read_to_string(d.join("by-factor/study.csv")).unwrap();
    let lines: Vec<&str> = csv.lines().collect();
    assert!(lines[0].starts_with("point,faults,controller,"), "{csv}");
    assert!(lines[1].starts_with("0,[],EKF-HCE,"), "{csv}");
    assert!(
        lines[9].starts_with("1,\"[\"\"freeze@1,duration=30\"\"]\",EKF-HCE,"),
        "{csv}"
    );
    // Point 1's trials are those of a montecarlo with the faults.
    let mc2 = dualctl(
        d,
        &[
            "montecarlo",
            "--trials",
            "2",
            "--seed",
            "3",
            "--scenario",
            "freeze.toml",
            "--out",
            "mc",
        ],
    );
    ok(&mc2);
    let strip = |p: &Path| fs::read_to_string(p).unwrap();
    assert_eq!(
        strip(&d.join("by-factor/points/001/costs.csv")),
        strip(&d.join("mc/costs.csv"))
    );
    assert_ne!(
        strip(&d.join("by-factor/points/000/costs.csv")),
        strip(&d.join("mc/costs.csv"))
    );
    // Faults in the base apply at every point, and the report says so.
    fs::write(
        d.join("b.toml"),
        "base = \"freeze.toml\"\ntrials = 2\nseed = 3\n[[factor]]\nkey = \"trajectory.v0\"\nlevels = [0.0]\n",
    )
    .unwrap();
    ok(&dualctl(d, &["study", "b.toml", "--out", "by-base"]));
    assert_eq!(
        strip(&d.join("by-base/points/000/costs.csv")),
        strip(&d.join("mc/costs.csv"))
    );
    let report = strip(&d.join("by-base/report.md"));
    assert!(report.contains("`freeze@1,duration=30`"), "{report}");
}

#[test]
fn sweep_applies_the_base_scenarios_faults() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    scenarios(d);
    for (sc, out) in [("plain.toml", "plain"), ("freeze.toml", "freeze")] {
        ok(&dualctl(
            d,
            &[
                "sweep",
                "gains",
                "--values",
                "1",
                "--trials",
                "2",
                "--scenario",
                sc,
                "--out",
                out,
            ],
        ));
    }
    let read = |p: &str| fs::read_to_string(d.join(p)).unwrap();
    let (p, f) = (
        read("plain/points/000/costs.csv"),
        read("freeze/points/000/costs.csv"),
    );
    assert_eq!(column(&p, 3), column(&f, 3));
    assert_ne!(column(&p, 2), column(&f, 2));
    assert!(read("freeze/report.md").contains("`freeze@1,duration=30`"));
    assert!(read("freeze/points/000/report.md").contains("`freeze@1,duration=30`"));
    assert!(!read("plain/report.md").contains("freeze"));
}

#[test]
fn faultbench_refuses_a_scenario_with_faults_by_name() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    scenarios(d);
    let o = dualctl(
        d,
        &[
            "faultbench",
            "--scenario",
            "freeze.toml",
            "--seeds",
            "1",
            "--out",
            "fb",
        ],
    );
    refused(&o, &["faults", "freeze@1,duration=30", "faultbench"]);
    assert!(!d.join("fb").exists());
}

/// Item 7: the degenerate trajectories of the probe are refused by name
/// (they used to run to `cost C = NaN` and `inf`, not diverged).
#[test]
fn degenerate_trajectories_are_refused() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    for (text, key) in [
        (
            "[trajectory]\nspeed_period = 5e-324\n",
            "trajectory.speed_period",
        ),
        (
            "[trajectory]\nkind = \"waypoints\"\nwaypoints = [[0,0,0],[1e-300,1,0],[2,2,1]]\n",
            "trajectory.waypoints",
        ),
        (
            "[trajectory]\nkind = \"circle\"\nradius = 5e-324\n",
            "trajectory.radius",
        ),
        (
            "[trajectory]\nkind = \"figure-eight\"\nsize = 5e-324\n",
            "trajectory.size",
        ),
    ] {
        fs::write(d.join("t.toml"), text).unwrap();
        refused(&dualctl(d, &["scenario", "check", "t.toml"]), &[key]);
        refused(
            &dualctl(
                d,
                &[
                    "simulate",
                    "--controller",
                    "ut-dua",
                    "--scenario",
                    "t.toml",
                    "--out",
                    "o",
                ],
            ),
            &[key],
        );
        assert!(!d.join("o").exists());
    }
}

/// Item 7: a finished run with diverged trials is accepted by `--resume`
/// (re-analysed, unchanged) and its shards by `merge`, byte for byte.
#[test]
fn resume_and_merge_accept_runs_with_diverged_trials() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    // A low divergence threshold: trial 4 of seed 32 diverges under EKF-CAU.
    fs::write(
        d.join("v0.toml"),
        "[trajectory]\nduration = 3.0\n[simulation]\ndivergence_speed = 18.0\n",
    )
    .unwrap();
    let run = |out: &str, extra: &[&str]| {
        let mut args = vec![
            "montecarlo",
            "--trials",
            "6",
            "--seed",
            "32",
            "--threads",
            "2",
            "--scenario",
            "v0.toml",
            "--out",
            out,
        ];
        args.extend_from_slice(extra);
        dualctl(d, &args)
    };
    ok(&run("whole", &[]));
    let costs = fs::read(d.join("whole/costs.csv")).unwrap();
    let text = String::from_utf8_lossy(&costs).into_owned();
    let diverged = text.lines().filter(|l| l.contains(",inf,")).count();
    assert!(diverged > 0 && diverged < 48, "{text}");
    ok(&run("whole", &["--resume"]));
    assert_eq!(fs::read(d.join("whole/costs.csv")).unwrap(), costs);
    for i in 0..3 {
        ok(&run(&format!("s{i}"), &["--shard", &format!("{i}/3")]));
        ok(&run(
            &format!("s{i}"),
            &["--shard", &format!("{i}/3"), "--resume"],
        ));
    }
    ok(&dualctl(d, &["merge", "s2", "s0", "s1", "--out", "merged"]));
    for f in ["costs.csv", "stats.json", "summary.csv", "report.md"] {
        assert_eq!(
            fs::read(d.join("whole").join(f)).unwrap(),
            fs::read(d.join("merged").join(f)).unwrap(),
            "{f}"
        );
    }
}
