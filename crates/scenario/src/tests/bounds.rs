//! Unit tests of the scenario layer: bounds.

use super::prelude::*;

fn rejected(text: &str) -> ConfigError {
    Scenario::from_toml(text).unwrap().validate().unwrap_err()
}

/// Issue 13, item 9: absurd values that used to run.
#[test]
fn absurd_values_are_refused_with_their_physical_range() {
    for (text, key, value) in [
        (
            "[robot]\nfriction = [1e308, 0.25]",
            "robot.friction[0]",
            "1e308",
        ),
        (
            "[simulation]\nnoise_std = 1e300",
            "simulation.noise_std",
            "1e300",
        ),
        ("[controller]\nalpha = 1e-300", "controller.alpha", "1e-300"),
        ("[controller]\np0 = 1e300", "controller.p0", "1e300"),
        ("[controller]\nq_rho = 1e300", "controller.q_rho", "1e300"),
        (
            "[randomisation]\nfriction = [0.0, 1e308]",
            "randomisation.friction[1]",
            "1e308",
        ),
        ("[robot]\nm_c = 1e9", "robot.m_c", "1e9"),
        ("[trajectory]\nv_max = 1e3", "trajectory.v_max", "1000"),
    ] {
        let e = rejected(text);
        assert_eq!((e.key.as_str(), e.value.as_str()), (key, value), "{text}");
        assert_eq!(
            e.allowed,
            crate::schema::allowed(key.split('[').next().unwrap())
        );
    }
}

/// Issue 25, item 7: values that make a trajectory degenerate (a NaN
/// or infinite reference) are refused, naming the key; the smallest
/// allowed ones give a finite reference over the whole run.
#[test]
fn degenerate_trajectories_are_refused_and_the_bounds_are_sane() {
    use dualctl_sim::trajectory::{MIN_SIZE, MIN_TIME_SCALE, MIN_WAYPOINT_SPACING};
    for (key, lo) in [
        ("trajectory.ramp", MIN_TIME_SCALE),
        ("trajectory.speed_period", MIN_TIME_SCALE),
        ("trajectory.curvature_period", MIN_TIME_SCALE),
        ("trajectory.period", MIN_TIME_SCALE),
        ("trajectory.radius", MIN_SIZE),
        ("trajectory.size", MIN_SIZE),
    ] {
        assert_eq!(bounds_of(key).0, lo, "{key}");
        let allowed = crate::schema::allowed(key);
        assert!(
            allowed.starts_with(&format!("in [{lo}, ")),
            "{key}: {allowed}"
        );
    }
    let kinds = [
        ("demanding", "ramp"),
        ("demanding", "speed_period"),
        ("demanding", "curvature_period"),
        ("circle", "radius"),
        ("figure-eight", "size"),
        ("figure-eight", "period"),
    ];
    for (kind, key) in kinds {
        for bad in ["5e-324", "1e-300", "0.0", "-1.0", "nan"] {
            let e = rejected(&format!("[trajectory]\nkind = \"{kind}\"\n{key} = {bad}\n"));
            assert_eq!(
                e.key,
                format!("trajectory.{key}"),
                "{kind} {key} = {bad}: {e}"
            );
        }
    }
    for (gap, ok) in [(1e-300, false), (5e-4, false), (MIN_WAYPOINT_SPACING, true)] {
        let text = format!(
            "[trajectory]\nkind = \"waypoints\"\nwaypoints = [[0,0,0],[{gap:e},1,0],[1,2,1]]\n"
        );
        let s = Scenario::from_toml(&text).unwrap();
        match s.validate() {
            Ok(()) => assert!(ok, "{text}"),
            Err(e) => {
                assert!(!ok, "{text}: {e}");
                assert_eq!(e.key, "trajectory.waypoints");
                assert!(e.allowed.contains("0.001 s"), "{e}");
            }
        }
    }
    // At the smallest allowed values the reference is finite at every
    // instant of a run, and beyond.
    let min = MIN_TIME_SCALE;
    for text in [
        format!("[trajectory]\nramp = {min}\nspeed_period = {min}\ncurvature_period = {min}\nv_max = 10.0\nkappa_max = 100.0\n"),
        format!("[trajectory]\nkind = \"circle\"\nradius = {MIN_SIZE}\nspeed = 10.0\n"),
        format!("[trajectory]\nkind = \"figure-eight\"\nsize = {MIN_SIZE}\nperiod = {min}\nduration = 30.0\n"),
        format!("[trajectory]\nkind = \"figure-eight\"\nsize = 1e4\nperiod = {min}\nduration = 30.0\n"),
        format!("[trajectory]\nkind = \"figure-eight\"\nsize = {MIN_SIZE}\nperiod = 36000.0\nduration = 100.0\n"),
        format!("[trajectory]\nkind = \"waypoints\"\nwaypoints = [[0,0,0],[{MIN_WAYPOINT_SPACING},1e5,-1e5],[{},-1e5,1e5],[1,0,0]]\nduration = 100.0\n", 2.0 * MIN_WAYPOINT_SPACING),
    ] {
        let plan = Scenario::from_toml(&text).unwrap().build().unwrap();
        let d = dualctl_core::ReferenceTrajectory::duration(&plan.trajectory);
        let n = (d / 0.01).round() as usize + 10;
        for k in 0..=n {
            let r = dualctl_core::ReferenceTrajectory::sample(&plan.trajectory, k as f64 * 0.01);
            assert!(
                r.pose.iter().all(|v| v.is_finite()) && r.v.is_finite() && r.omega.is_finite(),
                "{text}: t = {}: {r:?}",
                k as f64 * 0.01
            );
        }
    }
}

/// Every range of the schema admits the default and refuses a value
/// beyond it, through the scenario's validation; every key of the schema
/// is a key of the scenario and every key of the scenario is in the schema.
#[test]
fn every_range_admits_the_default_and_names_a_real_key() {
    Scenario::default().validate().unwrap();
    let default = crate::schema::default_doc();
    let mut ranged = 0;
    for key in SECTIONS.iter().flat_map(|s| s.keys.iter()) {
        let mut node = Some(&default);
        for part in key.path.split('.') {
            node = node.and_then(|n| n.get(part));
        }
        let node = node.unwrap_or_else(|| panic!("{} is not a key", key.path));
        let crate::schema::Allowed::Range(crate::schema::Range { lo, hi, .. }) = key.allowed else {
            continue;
        };
        if key.integer() && hi >= f64::from(u32::MAX) {
            // Beyond the type's own range: serde refuses it (the seed's
            // 2^63 - 1 is the largest TOML integer; `bounds::` of the CLI).
            continue;
        }
        let beyond = if hi.is_finite() {
            hi * 2.0 + 1.0
        } else {
            lo - 1.0
        };
        let one = |x: f64| {
            if key.integer() {
                toml::Value::Integer(x as i64)
            } else {
                toml::Value::Float(x)
            }
        };
        let value = match node {
            toml::Value::Array(a) => toml::Value::Array(vec![one(beyond); a.len()]),
            _ => one(beyond),
        };
        let s = Scenario::default()
            .with_values([(key.path, value)])
            .unwrap();
        let e = s.validate().unwrap_err();
        assert!(e.key.starts_with(key.path), "{}: {e}", key.path);
        ranged += 1;
    }
    assert!(ranged > 60, "{ranged} ranged keys");
    // And the other way: every key of the serialised default is in the schema.
    for (section, table) in default.as_table().unwrap() {
        match table.as_table() {
            Some(t) => {
                for (name, v) in t {
                    let path = format!("{section}.{name}");
                    if v.is_table() {
                        for sub in v.as_table().unwrap().keys() {
                            assert!(
                                crate::schema::find(&format!("{path}.{sub}")).is_some(),
                                "{path}.{sub}"
                            );
                        }
                    } else {
                        assert!(
                            crate::schema::find(&path).is_some(),
                            "{path} is not in the schema"
                        );
                    }
                }
            }
            None => assert!(crate::schema::find(section).is_some(), "{section}"),
        }
    }
}

/// Issue 13, items 5 and 6: `scenario check` (which is `validate`) runs
/// exactly the checks a run runs: a run too long in time or in steps is
/// refused by `validate`, and `build` refuses nothing `validate` passed.
#[test]
fn run_length_is_checked_by_validate() {
    for (text, key) in [
        ("[controller]\nperiod = 1e-9", "controller.period"),
        ("[controller]\nperiod = 1e-6", "controller.period"),
        (
            "[trajectory]\nkind = \"figure-eight\"\nperiod = 1e9",
            "trajectory.period",
        ),
        (
            "[trajectory]\nkind = \"waypoints\"\nwaypoints = [[0,0,0],[1e11,1,0],[2e11,2,1]]",
            "trajectory.waypoints",
        ),
        (
            "[trajectory]\nkind = \"waypoints\"\nwaypoints = [[0,0,0],[50000,1,0],[100000,2,1]]",
            "trajectory.waypoints",
        ),
        (
            "[trajectory]\nkind = \"waypoints\"\nwaypoints = [[0,0,0],[1,1e9,0],[2,2,1]]",
            "trajectory.waypoints",
        ),
        (
            "[trajectory]\nduration = 36000\n[controller]\nperiod = 0.001",
            "controller.period",
        ),
    ] {
        let e = rejected(text);
        assert_eq!(e.key, key, "{text}: {e}");
    }
    // 10⁷ steps exactly is allowed; one more period is not.
    let ok = Scenario::from_toml("[trajectory]\nduration = 36000\n[controller]\nperiod = 0.0036")
        .unwrap();
    ok.validate().unwrap();
    ok.build().unwrap();
    let e = rejected("[trajectory]\nduration = 36000\n[controller]\nperiod = 0.0035");
    assert!(e.allowed.contains("10000000 control periods"), "{e}");
}

/// Issue 13, item 7: `--threads` is bounded by the machine.
#[test]
fn threads_are_bounded_by_the_machine() {
    let cores = std::thread::available_parallelism().unwrap().get();
    assert_eq!(check_threads(None).unwrap(), None);
    assert_eq!(check_threads(Some(1)).unwrap(), Some(1));
    assert_eq!(check_threads(Some(4 * cores)).unwrap(), Some(4 * cores));
    for n in [0, 4 * cores + 1, 1_000_000_000] {
        let e = check_threads(Some(n)).unwrap_err();
        assert_eq!(
            (e.key.as_str(), e.value.clone()),
            ("threads", n.to_string())
        );
    }
}

#[test]
fn numbers_are_shown_short() {
    assert_eq!(show_number(1e300), "1e300");
    assert_eq!(show_number(-1e-9), "-1e-9");
    assert_eq!(show_number(0.05), "0.05");
    assert_eq!(show_number(40.0), "40");
    assert_eq!(show_number(0.0), "0");
    assert_eq!(show_number(f64::NAN), "NaN");
}
