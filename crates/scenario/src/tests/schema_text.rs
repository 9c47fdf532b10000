//! Unit tests of the scenario layer: schema text.

use super::prelude::*;

/// Issue 25, item 11: every fixed-length array key (found by walking
/// the default scenario: each array of numbers) refuses one element too
/// many and one too few, from a file and from `with_values`, naming
/// the length; the waypoints (a list of `[t, x, y]`) refuse a point of
/// two or four numbers.
#[test]
fn fixed_length_arrays_check_their_length() {
    let doc = toml::Value::try_from(Scenario::default()).unwrap();
    let mut keys = Vec::new();
    for (section, table) in doc.as_table().unwrap() {
        let Some(table) = table.as_table() else {
            continue;
        };
        for (name, v) in table {
            if let Some(items) = v.as_array() {
                if !items.is_empty() && items.iter().all(|i| number(i).is_some()) {
                    keys.push((format!("{section}.{name}"), items.clone()));
                }
            }
        }
    }
    let names: Vec<&str> = keys.iter().map(|(k, _)| k.as_str()).collect();
    for k in [
        "robot.friction",
        "nominal.friction",
        "controller.q1",
        "controller.q2",
        "simulation.initial_error",
        "experiment.initial_error",
        "experiment.coulomb",
        "randomisation.load_mass",
        "randomisation.load_offset",
        "randomisation.friction",
    ] {
        assert!(names.contains(&k), "{k} not found in {names:?}");
    }
    for (key, items) in &keys {
        let n = items.len();
        let (section, name) = key.split_once('.').unwrap();
        let mut longer = items.clone();
        longer.push(items[0].clone());
        let shorter = items[..n - 1].to_vec();
        for bad in [longer, shorter] {
            let len = bad.len();
            let value = toml::Value::Array(bad);
            let text = format!("[{section}]\n{name} = {value}\n");
            let e =
                Scenario::from_file_text(std::path::Path::new("a.toml"), &text).expect_err(&text);
            assert!(
                e.message.contains(&format!("{key} = {value}")),
                "{text}: {e}"
            );
            assert!(
                e.message.contains(&format!("exactly {n} numbers")),
                "{text}: {e}"
            );
            assert_ne!(len, n);
            assert_eq!(e.line, 2, "{text}: {e}");
            let e = Scenario::default()
                .with_values([(key.as_str(), value)])
                .expect_err(key);
            assert_eq!(&e.key, key, "{e}");
            assert!(e.allowed.contains(&format!("{n}")), "{e}");
        }
    }
    for point in ["[0.0, 1.0]", "[0.0, 1.0, 2.0, 3.0]"] {
        let text = format!(
            "[trajectory]\nkind = \"waypoints\"\nwaypoints = [[0.0, 0.0, 0.0], {point}, [2.0, 2.0, 0.0]]\n"
        );
        let e = Scenario::from_file_text(std::path::Path::new("w.toml"), &text).expect_err(&text);
        assert!(e.message.contains("trajectory.waypoints"), "{e}");
        assert!(e.message.contains("exactly 3 numbers"), "{e}");
    }
}

/// Issue 25, item 15: every toml/serde message of a scenario file and
/// of `with_values` names the key (with its section), the value as
/// written and what is allowed, at the key's line; none says `?` or
/// serde's `invalid type`.
#[test]
fn keys_inside_inline_tables_and_dotted_keys_are_named_in_full() {
    for text in [
        "simulation = { seed = \"x\" }\n",
        "simulation.seed = \"x\"\n",
        "[simulation]\nseed = \"x\"\n",
    ] {
        let e = Scenario::from_toml(text).unwrap_err();
        let c = translate_toml_error(text, &e).unwrap();
        assert_eq!(c.key, "simulation.seed", "{text}: {c}");
        assert_eq!(c.value, "\"x\"", "{text}: {c}");
        assert!(c.allowed.contains("9223372036854775807"), "{text}: {c}");
    }
    let text = "[controller]\nq1 = [1.0, \"a\"]\n";
    let e = Scenario::from_toml(text).unwrap_err();
    assert_eq!(
        key_at(text, e.span().unwrap().start).as_deref(),
        Some("controller.q1")
    );
}

#[test]
fn serde_messages_name_key_value_and_allowed() {
    let p = std::path::Path::new("s.toml");
    for (text, line, shown) in [
        (
            "[controller]\nperiod = \"x\"\n",
            2,
            "controller.period = \"x\": must be a number in (0, 1] s",
        ),
        (
            "[controller]\nsafety = \"robustish\"\n",
            2,
            "controller.safety = \"robustish\": must be one of \"paper\", \"robust\"",
        ),
        (
            "[simulation]\nseed = 9223372036854775808\n",
            2,
            "simulation.seed = 9223372036854775808: must be an integer in [0, 9223372036854775807]",
        ),
        (
            "[simulation]\nseed = -1\n",
            2,
            "simulation.seed = -1: must be an integer in [0, 9223372036854775807]",
        ),
        (
            "[simulation]\n\nsubsteps = 2.5\n",
            3,
            "simulation.substeps = 2.5: must be an integer in [1, 100000]",
        ),
        (
            "[montecarlo]\ntrials = true\n",
            2,
            "montecarlo.trials = true: must be an integer in [2, 1000000]",
        ),
        (
            "[trajectory]\nkind = 3\n",
            2,
            "trajectory.kind = 3: must be one of \"demanding\", \"line\"",
        ),
        (
            "[controller]\nresync_after = 99999999999\n",
            2,
            "controller.resync_after = 99999999999: must be an integer in [1, 4294967295]",
        ),
        ("robot = 3\n", 1, "robot = 3: must be a table of keys"),
    ] {
        let e = Scenario::from_file_text(p, text).unwrap_err();
        let m = e.to_string();
        assert!(m.starts_with(&format!("s.toml:{line}:")), "{text}: {m}");
        assert!(m.contains(shown), "{text}: '{shown}' not in {m}");
        assert!(!m.contains('?') && !m.contains("invalid type"), "{m}");
        assert!(e.config.is_some(), "{m}");
    }
    let d = Scenario::default();
    for (key, value, shown) in [
        (
            "controller.period",
            toml::Value::String("x".into()),
            "controller.period = \"x\": must be a number in (0, 1] s",
        ),
        (
            "controller.safety",
            toml::Value::String("robustish".into()),
            "controller.safety = \"robustish\": must be one of \"paper\", \"robust\"",
        ),
        (
            "robot.friction",
            toml::Value::Float(0.1),
            "robot.friction = 0.1: must be an array",
        ),
    ] {
        let e = d
            .with_values([("controller.k1", toml::Value::Float(1.0)), (key, value)])
            .unwrap_err();
        assert_eq!(e.key, key);
        assert!(e.to_string().starts_with(shown), "'{shown}' vs {e}");
    }
    // A seed beyond 2^63 - 1 is refused by the schema, not clamped.
    let mut sc = Scenario::default();
    sc.simulation.seed = MAX_SEED + 1;
    let e = sc.validate().unwrap_err();
    assert_eq!(
        (e.key.as_str(), e.allowed.as_str()),
        ("simulation.seed", SEED_ALLOWED)
    );
    assert_eq!(e.value, "9223372036854775808");
    sc.simulation.seed = MAX_SEED;
    sc.validate().unwrap();
    let e = integer_value("simulation.seed", u64::MAX).unwrap_err();
    assert_eq!(
        e.to_string(),
        format!("simulation.seed = 18446744073709551615: must be {SEED_ALLOWED}")
    );
    let e = integer_value("montecarlo.trials", u64::MAX).unwrap_err();
    assert_eq!(
        e.to_string(),
        "montecarlo.trials = 18446744073709551615: must be in [2, 1000000]"
    );
    let e = integer_value("simulation.substeps", 1 << 63).unwrap_err();
    assert!(e.to_string().ends_with("in [1, 100000]"), "{e}");
}

/// A file's bad value is located at its key's line, keeps the
/// [`ConfigError`], and shows as `FILE:LINE:COL: key = v: must be …`.
#[test]
fn file_errors_are_located_and_keyed() {
    let p = std::path::Path::new("s.toml");
    let e = Scenario::from_file_text(p, "[controller]\nperiod = 0.05\nk_d = 3\n").unwrap_err();
    assert_eq!((e.line, e.column), (3, 1));
    let c = e.config.clone().unwrap();
    assert_eq!(c.key, "controller.k_d");
    assert_eq!(e.to_string(), format!("s.toml:3:1: {c}"));
    let e = Scenario::from_file_text(p, "[controller]\nnope = 1\n").unwrap_err();
    // Issue 25, item 15: an unknown key is named with its section,
    // its value and the known keys, in the schema's words.
    let c = e.config.clone().unwrap();
    assert_eq!((c.key.as_str(), c.value.as_str()), ("controller.nope", "1"));
    assert!(
        e.to_string().starts_with(
            "s.toml:2:1: controller.nope = 1: must be a known key of [controller]: \"period\""
        ),
        "{e}"
    );
    assert_eq!(parse_fault("boom@1").unwrap_err().key, "faults");
    assert!(parse_fault("spike@10,magnitude=40").is_ok());
    // The text is named once, as the value (issue 27).
    assert_eq!(
        parse_fault("spike@x").unwrap_err().to_string(),
        "faults = \"spike@x\": must be a fault KIND@T[,param=value...]: time 'x' must be a finite number >= 0 (s)"
    );
}

#[test]
fn default_text_is_the_default_scenario() {
    let text = Scenario::default_toml();
    let s = Scenario::from_toml(&text).unwrap();
    assert_eq!(s, Scenario::default());
    s.validate().unwrap();
    assert_eq!(
        s.controller_settings().unwrap(),
        ControllerSettings::default()
    );
    assert_eq!(s.robot().unwrap().params, RobotParams::neurobot());
    assert_eq!(s.nominal().unwrap(), Robot::nominal());
    assert_eq!(s.ranges(), TrialRanges::default());
    // Every key of the serialised default appears in the text.
    let ser = toml::to_string(&Scenario::default()).unwrap();
    for line in ser.lines().filter(|l| l.contains(" = ")) {
        let key = line.split(" = ").next().unwrap().trim();
        assert!(
            text.lines()
                .any(|l| l.trim_start().starts_with(&format!("{key} "))),
            "{key} undocumented"
        );
    }
}

use proptest::prelude::*;

proptest! {
    /// Fuzz: arbitrary text never panics the parser; structured documents
    /// with random keys and values either validate (and then build every
    /// object without panicking) or fail with a one-line error.
    #[test]
    fn parsing_never_panics(text in "\\PC{0,200}") {
        if let Ok(sc) = Scenario::from_toml(&text) {
            let _ = sc.validate();
        }
    }

    #[test]
    fn structured_scenarios_never_panic(
        section in "(robot|nominal|randomisation|controller|trajectory|simulation|montecarlo|bogus)",
        key in "(r|b|d|m_c|I_c|friction|load_mass|period|neurons|p0|alpha|kappa|k_d|kind|duration|waypoints|seed|noise_std|substeps|trials|load_offset|torque_limit|safety|zz)",
        value in "(-?[0-9]{1,4}(\\.[0-9]{1,3})?|nan|inf|-inf|\"line\"|\"robust\"|\"waypoints\"|\\[1\\.0, 2\\.0\\]|\\[\\[0,0,0\\],\\[1,1,1\\],\\[2,0,1\\]\\]|true)",
    ) {
        let text = format!("[{section}]\n{key} = {value}\n");
        match Scenario::from_toml(&text) {
            Err(e) => prop_assert!(!e.message().is_empty()),
            Ok(sc) => match sc.validate() {
                Err(e) => prop_assert!(!e.to_string().contains('\n') && !e.key.is_empty()),
                Ok(()) => {
                    let _ = sc.robot();
                    let _ = sc.nominal();
                    let _ = sc.controller_settings();
                    if let Ok(t) = sc.trajectory() {
                        let _ = dualctl_core::ReferenceTrajectory::sample(&t, 1.0);
                    }
                    let _ = sc.faults();
                }
            },
        }
    }
}

#[test]
fn rejects_unknown_keys_and_bad_values() {
    let e = Scenario::from_toml("[robot]\nmass = 3\n").unwrap_err();
    assert!(e.to_string().contains("mass"), "{e}");
    let s = Scenario::from_toml("[controller]\nk_d = 1.5\n").unwrap();
    let v = s.validate().unwrap_err();
    assert_eq!(v.key, "controller.k_d");
    assert!(v.to_string().contains("(-1, 1)"));
    let s = Scenario::from_toml("[controller]\nneurons = 7\n").unwrap();
    assert_eq!(s.validate().unwrap_err().key, "controller.neurons");
    let s = Scenario::from_toml("faults = [\"boom@1\"]\n").unwrap();
    assert_eq!(s.validate().unwrap_err().key, "faults");
    assert_eq!(
        s.validate()
            .unwrap_err()
            .to_string()
            .matches("boom@1")
            .count(),
        1
    );
    let s =
        Scenario::from_toml("[trajectory]\nkind = \"waypoints\"\nwaypoints = [[0,0,0],[1,1,1]]\n")
            .unwrap();
    assert_eq!(s.validate().unwrap_err().key, "trajectory.waypoints");
    assert!(Scenario::from_toml("[trajectory]\nkind = \"spiral\"\n").is_err());
}

/// `docs/scenario-keys.md` is the schema's table ([`crate::schema::markdown`]):
/// the documentation's key table cannot drift from the code.
/// `DUALCTL_BLESS=1 cargo test -p dualctl-scenario` rewrites it.
#[test]
fn the_documented_key_table_is_the_schema() {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../docs/scenario-keys.md");
    let want = crate::schema::key_page();
    if std::env::var_os("DUALCTL_BLESS").is_some() {
        std::fs::write(&path, &want).unwrap();
    }
    let got = std::fs::read_to_string(&path).unwrap_or_default();
    assert!(
        got == want,
        "docs/scenario-keys.md is not the schema's table: run DUALCTL_BLESS=1 cargo test -p dualctl-scenario"
    );
}

/// Every default of the schema is one of its key's allowed values, and the
/// generated default file parses back to the default scenario.
#[test]
fn every_default_is_allowed_and_the_file_round_trips() {
    let doc = crate::schema::default_doc();
    crate::schema::check_ranges(&doc).unwrap();
    let text = Scenario::default_toml();
    assert_eq!(Scenario::from_toml(&text).unwrap(), Scenario::default());
    // Each key's line carries its range as an error states it.
    for key in SECTIONS.iter().flat_map(|s| s.keys.iter()) {
        if matches!(key.allowed, crate::schema::Allowed::Range(_)) {
            let name = key.path.rsplit('.').next().unwrap();
            assert!(
                text.lines().any(
                    |l| l.starts_with(&format!("{name} = ")) && l.contains(&key.allowed_text())
                ),
                "{}: {}",
                key.path,
                key.allowed_text()
            );
        }
    }
}

/// A flag's help states the schema's range and default, and names the key.
#[test]
fn key_help_is_the_schemas() {
    assert_eq!(
        crate::schema::key_help("controller.period", "Control period T"),
        "Control period T, in (0, 1] s [default: 0.05] (controller.period)"
    );
    assert_eq!(
        crate::schema::key_help("simulation.noise_mode", "Where the noise enters"),
        "Where the noise enters [default: wheel-speeds] (simulation.noise_mode)"
    );
    assert_eq!(
        crate::schema::key_help("controller.neurons", "Hidden neurons L"),
        format!(
            "Hidden neurons L, {} [default: 5] (controller.neurons)",
            dualctl_sim::controllers::NEURONS_ALLOWED
        )
    );
}

/// The default file and the key table list every fault kind the parser
/// knows, with its parameters (issue 27, item 18: `clock` was missing).
#[test]
fn the_fault_kinds_are_documented_from_the_parsers_list() {
    let flat = |t: String| {
        t.replace("\n# ", " ")
            .split_whitespace()
            .collect::<Vec<_>>()
            .join(" ")
    };
    let text = flat(Scenario::default_toml());
    let table = flat(crate::schema::markdown());
    for (name, params) in dualctl_sim::faults::FAULT_KINDS {
        let listed = if params.is_empty() {
            (*name).to_string()
        } else {
            format!("{name} ({})", params.join(", "))
        };
        assert!(
            text.replace("\n# ", " ").contains(&listed),
            "{listed} not in the default file"
        );
        assert!(table.contains(&listed), "{listed} not in the key table");
    }
}

/// A mistyped key gets the nearest real one (issue 27, item 12), from a
/// file and from `with_values`; a name far from every key gets none.
#[test]
fn a_mistyped_key_is_answered_with_the_nearest_one() {
    let p = std::path::Path::new("s.toml");
    let e = Scenario::from_file_text(p, "[robot]\nfrction = [0.2, 0.2]\n").unwrap_err();
    assert!(e.to_string().contains("did you mean `friction`?"), "{e}");
    for (typo, meant) in [
        ("controller.kd", "controller.k_d"),
        ("trajectory.vo", "trajectory.v0"),
        ("simulation.sead", "simulation.seed"),
    ] {
        let e = Scenario::default()
            .with_values([(typo, toml::Value::Float(1.0))])
            .unwrap_err();
        assert_eq!(e.key, typo);
        assert!(
            e.allowed.contains(&format!("did you mean `{meant}`?")),
            "{typo}: {}",
            e.allowed
        );
    }
    let e = Scenario::default()
        .with_values([("zzzz.qqqq", toml::Value::Float(1.0))])
        .unwrap_err();
    assert!(!e.allowed.contains("did you mean"), "{}", e.allowed);
}

/// The suggestion is a key of the same section, and none for a name far
/// from every key or for a section given as a key.
#[test]
fn suggestions_stay_in_their_section() {
    use crate::schema::did_you_mean;
    assert_eq!(did_you_mean("robot.nope"), "");
    assert_eq!(did_you_mean("robot"), "");
    assert_eq!(
        did_you_mean("controller.k1x"),
        " (did you mean `controller.k1`?)"
    );
    assert_eq!(
        did_you_mean("contrller.period"),
        " (did you mean `controller.period`?)"
    );
}
