//! Unit tests of the design room.

use super::*;

/// scipy.stats.binomtest(k, n, 0.5).pvalue (scipy 1.17.1).
/// The message of the refusal of study file `text` read as `path`.
fn refusal(path: &str, text: &str) -> String {
    Study::from_text(Path::new(path), text)
        .unwrap_err()
        .to_string()
}

#[test]
fn sign_test_matches_scipy() {
    for (k, n, p) in [
        (135, 200, 8.327913048391357e-07),
        (120, 200, 0.005685155996750306),
        (7, 10, 0.34375),
        (0, 5, 0.0625),
        (10, 20, 1.0),
        (1, 1, 1.0),
        (3, 12, 0.14599609375),
    ] {
        let ours = sign_test(k, n);
        assert!((ours - p).abs() <= 1e-9 * p, "{k}/{n}: {ours} vs {p}");
    }
    assert_eq!(sign_test(0, 0), 1.0);
}

#[test]
fn layouts() {
    let text = "trials = 3\n[[factor]]\nkey = \"trajectory.v0\"\nlevels = [0.0, 0.5]\n[[factor]]\nkey = \"controller.alpha\"\nlevels = [1.0, 0.1, 0.001]\n";
    let s = Study::from_text(Path::new("s.toml"), text).unwrap();
    assert_eq!(s.points.len(), 6);
    assert_eq!(s.points[1].scenario.controller.alpha, 0.1);
    assert_eq!(s.points[3].scenario.trajectory.v0, 0.5);
    let one = text.replace("trials = 3", "trials = 3\ndesign = \"one-at-a-time\"");
    let s = Study::from_text(Path::new("s.toml"), &one).unwrap();
    // base (v0 = 0, alpha = 1), v0 = 0.5, alpha = 0.1, alpha = 0.001.
    assert_eq!(s.points.len(), 4);
    assert!(s.points.iter().all(|p| p.scenario.montecarlo.trials == 3));
    // A bad level is named with the factor's line.
    let bad = text.replace("[0.0, 0.5]", "[0.0, -1.0]");
    let e = refusal("s.toml", &bad);
    assert!(e.starts_with("s.toml:3:1: factor trajectory.v0"), "{e}");
    let bad = text.replace("controller.alpha", "controller.alfa");
    let e = refusal("s.toml", &bad);
    assert!(
        e.starts_with("s.toml:6:1:") && e.contains("controller.alfa"),
        "{e}"
    );
    let e = Study::from_text(Path::new("s.toml"), "trials = 1\n")
        .unwrap_err()
        .to_string();
    assert!(e.contains("trials = 1"), "{e}");
}

/// Issue 25, item 12: a factor with no key, an empty key, an unknown
/// key, a section for a key or no levels is refused, naming the factor
/// (by number when it has no name) and its line; nothing runs.
#[test]
fn factor_keys_and_levels_are_checked() {
    for (factor, needle) in [
        ("key = []\nlevels = [[]]", "[[factor]] number 1: key = []"),
        (
            "key = []\nlevels = [[], []]",
            "[[factor]] number 1: key = []",
        ),
        (
            "key = \"\"\nlevels = [1]",
            "[[factor]] number 1: key = \"\"",
        ),
        (
            "key = [\"robot.r\", \"\"]\nlevels = [[0.1, 1]]",
            "[[factor]] number 1: key = \"\"",
        ),
        (
            "key = \"robot.nope\"\nlevels = [1]",
            "factor robot.nope: key = \"robot.nope\": must be a known scenario key",
        ),
        (
            "key = \"robot\"\nlevels = [1]",
            "factor robot: key = \"robot\": must be a known scenario key",
        ),
        (
            "key = \"robot.r\"\nlevels = []",
            "factor robot.r: levels = []: must be at least one level",
        ),
    ] {
        let text = format!("trials = 3\n[[factor]]\n{factor}\n");
        let e = Study::from_text(Path::new("k.toml"), &text).unwrap_err();
        let shown = e.to_string();
        assert!(shown.starts_with("k.toml:3:1: "), "{factor}: {shown}");
        assert!(
            shown.contains(needle),
            "{factor}: '{needle}' not in {shown}"
        );
    }
    // The predefined studies' path names the factor too.
    let file = StudyFile {
        base: None,
        trials: 3,
        seed: 0,
        design: Design::Full,
        factors: vec![Factor {
            key: Keys::Many(Vec::new()),
            levels: vec![toml::Value::Array(Vec::new())],
        }],
    };
    let e = Study::from_scenario(Scenario::default(), file).unwrap_err();
    assert!(e.to_string().contains("key = []"), "{e}");
}

/// Issue 25, item 15: a study file's serde messages name the key, the
/// value, what is allowed and the file's line (the study's own keys and
/// a factor's scenario keys alike), as a scenario file's do.
#[test]
fn study_file_messages_name_key_value_and_allowed() {
    let factor = "[[factor]]\nkey = \"robot.r\"\nlevels = [0.1]\n";
    for (text, shown) in [
        (format!("trials = 3\nseed = 9223372036854775808\n{factor}"), "s.toml:2:1: seed = 9223372036854775808: must be an integer in [0, 9223372036854775807]"),
        (format!("trials = 3\nseed = -2\n{factor}"), "s.toml:2:8: seed = -2: must be an integer in [0, 9223372036854775807]"),
        (format!("trials = \"x\"\n{factor}"), "s.toml:1:10: trials = \"x\": must be an integer in [2, 1000000]"),
        (format!("design = 3\n{factor}"), "s.toml:1:10: design = 3: must be one of"),
        ("trials = 3\n[[factor]]\nkey = \"controller.safety\"\nlevels = [\"robustish\"]\n".into(), "s.toml:3:1: factor controller.safety: controller.safety = \"robustish\": must be one of \"paper\", \"robust\""),
        ("trials = 3\n[[factor]]\nkey = \"robot.r\"\nlevels = [\"x\"]\n".into(), "s.toml:3:1: factor robot.r: robot.r = \"x\": must be a number"),
        ("trials = 3\n[[factor]]\nkey = 5\nlevels = [1]\n".into(), "s.toml:3:7: factor.key = 5: must be a scenario key"),
    ] {
        let e = Study::from_text(Path::new("s.toml"), &text).unwrap_err();
        let m = e.to_string();
        assert!(m.starts_with(shown), "{text}\n'{shown}' vs\n{m}");
        assert!(!m.contains(" ?") && !m.contains("invalid type"), "{m}");
    }
}

#[test]
fn factors_with_several_keys() {
    let text = "trials = 3\ndesign = \"one-at-a-time\"\n[[factor]]\nkey = [\"controller.alpha\", \"controller.kappa\"]\nlevels = [[1.0, 0.0], [0.001, -24.0]]\n[[factor]]\nkey = [\"controller.k1\", \"controller.k2\", \"controller.k3\"]\nlevels = [[1.5, 8.0, 4.0], [3.0, 16.0, 8.0]]\n";
    let s = Study::from_text(Path::new("m.toml"), text).unwrap();
    // base (alpha 1, kappa 0, gains 3/16/8), alpha 1e-3 with kappa −24,
    // the halved gains.
    assert_eq!(s.points.len(), 3);
    assert_eq!(s.points[0].values[0].0, "controller.alpha+controller.kappa");
    let c = &s.points[1].scenario.controller;
    assert_eq!((c.alpha, c.kappa), (0.001, -24.0));
    let c = &s.points[2].scenario.controller;
    assert_eq!((c.k1, c.k2, c.k3), (1.5, 8.0, 4.0));
    let bad = text.replace("[0.001, -24.0]", "[0.001]");
    let e = refusal("m.toml", &bad);
    assert!(e.contains("must be an array of 2 values"), "{e}");
    let bad = text.replace("-24.0]", "-27.0]");
    let e = refusal("m.toml", &bad);
    assert!(e.contains("controller.kappa"), "{e}");
    assert_eq!(csv_field("[1.5, 8.0]"), "\"[1.5, 8.0]\"");
}

#[test]
fn paired_counts_ties_and_divergence() {
    let p = dualctl_sim::TrialParams {
        load_mass: 0.0,
        load_offset: 0.0,
        friction_r: 0.1,
        friction_l: 0.1,
    };
    let row = |trial, controller: dualctl_sim::ControllerKind, cost: f64| CostRow {
        trial,
        controller: controller.into(),
        cost,
        params: p,
        max_torque: 0.0,
        diverged: cost.is_infinite(),
        diverged_at: cost.is_infinite().then_some(0.05),
        partial_cost: if cost.is_infinite() { 0.0 } else { cost },
    };
    use ControllerKind::{EkfDua, UtDua};
    let rows = vec![
        row(0, UtDua, 1.0),
        row(0, EkfDua, 2.0),
        row(1, UtDua, 3.0),
        row(1, EkfDua, 1.0),
        row(2, UtDua, f64::INFINITY),
        row(2, EkfDua, f64::INFINITY),
        row(3, UtDua, 1.0),
        row(3, EkfDua, f64::INFINITY),
    ];
    let pr = paired(&rows, UtDua, EkfDua);
    // Trial 2 is a tie (both diverged); UT wins 0 and 3.
    assert_eq!((pr.wins, pr.n), (2, 3));
    // Ratios over trials 0 and 1 only: 0.5 and 3 → median 1.75.
    assert_eq!(pr.median_ratio, 1.75);
    assert_eq!(pr.p, 1.0);
}
