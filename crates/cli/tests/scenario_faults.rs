//! Issue 25, items 6 and 7: a scenario's `faults` are applied by every
//! command that runs the scenario (`montecarlo`, its shards, `compare`,
//! `study`, also as a factor) or refused by name (`faultbench`); a
//! non-finite cost is a diverged run, degenerate trajectories are refused,
//! and `--resume` and `merge` accept every file dualctl writes, diverged
//! trials included.

use crate::support::{json, ok, refused, same_bytes, Scratch};
use std::fs;
use std::process::Output;

const FREEZE: &str = "faults = [\"freeze@1,duration=30\"]\n";

/// A scratch folder with `plain.toml` (a 3 s run) and `freeze.toml` (the
/// same with a sensor frozen from 1 s on).
fn scenarios() -> Scratch {
    let t = Scratch::new();
    t.write("plain.toml", "[trajectory]\nduration = 3.0\n");
    t.write(
        "freeze.toml",
        &format!("{FREEZE}[trajectory]\nduration = 3.0\n"),
    );
    t
}

fn mc(t: &Scratch, scenario: &str, out: &str, extra: &str) -> Output {
    t.run(&format!(
        "montecarlo --trials 4 --seed 3 --threads 2 --scenario {scenario} --out {out} {extra}"
    ))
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
    let t = scenarios();
    let d = t.path();
    ok(&mc(&t, "plain.toml", "plain", ""));
    ok(&mc(&t, "freeze.toml", "freeze", ""));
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
    let meta = json(&d.join("freeze/montecarlo.json"));
    assert_eq!(
        meta["scenario"]["faults"],
        serde_json::json!(["freeze@1,duration=30"])
    );
    let stats = json(&d.join("freeze/stats.json"));
    assert_eq!(stats["faults"], serde_json::json!(["freeze@1,duration=30"]));
    let plain_stats = json(&d.join("plain/stats.json"));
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
    refused(&mc(&t, "plain.toml", "freeze", "--resume"), &["faults"]);
    assert_eq!(fs::read(d.join("freeze/costs.csv")).unwrap(), before);
    // The same faults resume (a finished run is re-analysed).
    ok(&mc(&t, "freeze.toml", "freeze", "--resume"));
    assert_eq!(fs::read(d.join("freeze/costs.csv")).unwrap(), before);
    // Shards apply them too: merged, byte-identical to the whole run.
    for i in 0..2 {
        ok(&mc(
            &t,
            "freeze.toml",
            &format!("s{i}"),
            &format!("--shard {i}/2"),
        ));
    }
    ok(&t.run("merge s0 s1 --out merged"));
    assert_eq!(fs::read(d.join("merged/costs.csv")).unwrap(), before);
    same_bytes(&d.join("merged"), &d.join("freeze"), &["report.md"]);
}

/// A payload removal the scenario's robot can take but a trial's lighter
/// robot cannot is refused before anything is written, naming `faults` and
/// the trial.
#[test]
fn montecarlo_checks_the_faults_against_every_trials_robot() {
    let t = Scratch::new();
    // Table I's platform is 21 kg: 21 + 10 - 25 > 0 for the scenario's
    // robot, < 0 for a trial drawing less than 4 kg.
    t.write(
        "drop.toml",
        "faults = [\"payload@1,mass=-25\"]\n[robot]\nload_mass = 10.0\n[trajectory]\nduration = 3.0\n",
    );
    ok(&t.run("scenario check drop.toml"));
    let o = t.run("montecarlo --trials 8 --seed 11 --scenario drop.toml --out out");
    refused(&o, &["faults", "trial", "robot"]);
    assert!(!t.join("out").exists());
}

#[test]
fn compare_applies_the_scenarios_faults() {
    let t = scenarios();
    let run = |sc: &str, out: &str| {
        let stdout = ok(&t.run(&format!("compare --scenario {sc} --seed 3 --out {out}")));
        (stdout, json(&t.join(out).join("run.json")))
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
    let t = scenarios();
    let d = t.path();
    t.write(
        "f.toml",
        "base = \"plain.toml\"\ntrials = 2\nseed = 3\n[[factor]]\nkey = \"faults\"\nlevels = [[], [\"freeze@1,duration=30\"]]\n",
    );
    ok(&t.run("study f.toml --out by-factor"));
    let csv = fs::read_to_string(d.join("by-factor/study.csv")).unwrap();
    let lines: Vec<&str> = csv.lines().collect();
    assert!(lines[0].starts_with("point,faults,controller,"), "{csv}");
    assert!(lines[1].starts_with("0,[],EKF-HCE,"), "{csv}");
    assert!(
        lines[9].starts_with("1,\"[\"\"freeze@1,duration=30\"\"]\",EKF-HCE,"),
        "{csv}"
    );
    // Point 1's trials are those of a montecarlo with the faults.
    ok(&t.run("montecarlo --trials 2 --seed 3 --scenario freeze.toml --out mc"));
    let strip = |p: &std::path::Path| fs::read_to_string(p).unwrap();
    assert_eq!(
        strip(&d.join("by-factor/points/001/costs.csv")),
        strip(&d.join("mc/costs.csv"))
    );
    assert_ne!(
        strip(&d.join("by-factor/points/000/costs.csv")),
        strip(&d.join("mc/costs.csv"))
    );
    // Faults in the base apply at every point, and the report says so.
    t.write(
        "b.toml",
        "base = \"freeze.toml\"\ntrials = 2\nseed = 3\n[[factor]]\nkey = \"trajectory.v0\"\nlevels = [0.0]\n",
    );
    ok(&t.run("study b.toml --out by-base"));
    assert_eq!(
        strip(&d.join("by-base/points/000/costs.csv")),
        strip(&d.join("mc/costs.csv"))
    );
    let report = strip(&d.join("by-base/report.md"));
    assert!(report.contains("`freeze@1,duration=30`"), "{report}");
}

#[test]
fn sweep_applies_the_base_scenarios_faults() {
    let t = scenarios();
    for (sc, out) in [("plain.toml", "plain"), ("freeze.toml", "freeze")] {
        ok(&t.run(&format!(
            "sweep gains --values 1 --trials 2 --scenario {sc} --out {out}"
        )));
    }
    let read = |p: &str| fs::read_to_string(t.join(p)).unwrap();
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
    let t = scenarios();
    let o = t.run("faultbench --scenario freeze.toml --seeds 1 --out fb");
    refused(&o, &["faults", "freeze@1,duration=30", "faultbench"]);
    assert!(!t.join("fb").exists());
}

/// The keys `faultbench` replaces and the sections it ignores are refused
/// by name when a scenario sets them, before any file; keys it applies
/// (the trajectory's, the controller's but its safety) run.
#[test]
fn faultbench_refuses_what_it_would_ignore_by_name() {
    let t = scenarios();
    for (i, (text, needles)) in [
        (
            "[montecarlo]\ntrials = 3\n",
            &["montecarlo = [montecarlo]", "controllers"][..],
        ),
        (
            "[montecarlo]\nbaselines = [\"pi\"]\n",
            &["montecarlo = [montecarlo]"][..],
        ),
        (
            "[experiment]\nseeds = 2\n",
            &["experiment = [experiment]", "dualctl experiment"][..],
        ),
        (
            "[simulation]\nseed = 7\n",
            &["simulation.seed = 7", "must be 0"][..],
        ),
        (
            "[simulation]\ninitial_error = [0.1, 0, 0]\n",
            &[
                "simulation.initial_error = [0.1, 0, 0]",
                "must be [0, 0, 0] (the default)",
            ][..],
        ),
        (
            "[robot]\nload_mass = 2.5\n",
            &["robot.load_mass = 2.5", "drawn"][..],
        ),
        (
            "[robot]\nload_offset = 0.2\n",
            &["robot.load_offset = 0.2"][..],
        ),
        (
            "[robot]\nfriction = [0.1, 0.2]\n",
            &["robot.friction = [0.1, 0.2]"][..],
        ),
        // Too short for the matrix: refused before the first run (it
        // used to fail part-way, after the folder was made).
        (
            "[trajectory]\nduration = 2.0\n",
            &["trajectory.duration = 2", "more than 34.95 s"][..],
        ),
    ]
    .into_iter()
    .enumerate()
    {
        t.write(&format!("unused{i}.toml"), text);
        let o = t.run(&format!(
            "faultbench --scenario unused{i}.toml --seeds 1 --controllers ekf-dua --out fb"
        ));
        let err = refused(&o, needles);
        assert_eq!(err.trim_end().lines().count(), 1, "{err}");
        assert!(!t.join("fb").exists(), "{text}");
    }
    t.write(
        "applied.toml",
        "[trajectory]\nduration = 36.0\n[controller]\nsafety = \"robust\"\n[robot]\nload_offset = -0.0\n",
    );
    ok(&t.run("faultbench --scenario applied.toml --seeds 1 --controllers ekf-dua --out fb"));
    assert!(t.join("fb").join("faultbench.csv").exists());
}

/// Item 7: the degenerate trajectories of the probe are refused by name
/// (they used to run to `cost C = NaN` and `inf`, not diverged).
#[test]
fn degenerate_trajectories_are_refused() {
    let t = Scratch::new();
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
        t.write("t.toml", text);
        refused(&t.run("scenario check t.toml"), &[key]);
        refused(
            &t.run("simulate --controller ut-dua --scenario t.toml --out o"),
            &[key],
        );
        assert!(!t.join("o").exists());
    }
}

/// Item 7: a finished run with diverged trials is accepted by `--resume`
/// (re-analysed, unchanged) and its shards by `merge`, byte for byte.
#[test]
fn resume_and_merge_accept_runs_with_diverged_trials() {
    let t = Scratch::new();
    let d = t.path();
    // A low divergence threshold: trial 4 of seed 32 diverges under EKF-CAU.
    t.write(
        "v0.toml",
        "[trajectory]\nduration = 3.0\n[simulation]\ndivergence_speed = 18.0\n",
    );
    let run = |out: &str, extra: &str| {
        t.run(&format!(
            "montecarlo --trials 6 --seed 32 --threads 2 --scenario v0.toml --out {out} {extra}"
        ))
    };
    ok(&run("whole", ""));
    let costs = fs::read(d.join("whole/costs.csv")).unwrap();
    let text = String::from_utf8_lossy(&costs).into_owned();
    let diverged = text.lines().filter(|l| l.contains(",inf,")).count();
    assert!(diverged > 0 && diverged < 48, "{text}");
    ok(&run("whole", "--resume"));
    assert_eq!(fs::read(d.join("whole/costs.csv")).unwrap(), costs);
    for i in 0..3 {
        ok(&run(&format!("s{i}"), &format!("--shard {i}/3")));
        ok(&run(&format!("s{i}"), &format!("--shard {i}/3 --resume")));
    }
    ok(&t.run("merge s2 s0 s1 --out merged"));
    same_bytes(
        &d.join("whole"),
        &d.join("merged"),
        &["costs.csv", "stats.json", "summary.csv", "report.md"],
    );
}
