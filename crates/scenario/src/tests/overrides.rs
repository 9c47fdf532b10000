//! Unit tests of the scenario layer: overrides.

use super::prelude::*;

/// Issue 25, fault bench (b), (c): the detector's threshold and the
/// blind stop are scenario keys, defaulted, range-checked by the core
/// (named `controller.*`) and carried into the controller settings.
#[test]
fn blind_stop_and_change_threshold_are_controller_keys() {
    let d = Scenario::default();
    assert_eq!(d.controller.blind_stop, 0.0);
    assert_eq!(
        d.controller.change_threshold,
        dualctl_core::safety::DEFAULT_CHANGE_THRESHOLD
    );
    let c = d.controller_settings().unwrap();
    assert_eq!(c.blind_stop, None);
    let set = |k: &str, v: f64| {
        Scenario::default()
            .with_values([(k, toml::Value::Float(v))])
            .unwrap()
    };
    let s = set("controller.blind_stop", 2.0);
    assert_eq!(s.controller_settings().unwrap().blind_stop, Some(2.0));
    let s = set("controller.change_threshold", f64::INFINITY);
    assert_eq!(
        s.controller_settings().unwrap().safety.change_threshold,
        f64::INFINITY
    );
    for (k, v, allowed) in [
        ("controller.blind_stop", -1.0, "> 0 s (none or 0: off)"),
        ("controller.blind_stop", f64::NAN, "> 0 s (none or 0: off)"),
        ("controller.change_threshold", 0.0, "> 0 nats (inf: off)"),
        (
            "controller.change_threshold",
            f64::NAN,
            "> 0 nats (inf: off)",
        ),
    ] {
        let e = set(k, v).validate().unwrap_err();
        assert_eq!((e.key.as_str(), e.allowed.as_str()), (k, allowed), "{v}");
        assert!(set(k, v).build().is_err());
    }
}

#[test]
fn with_values_sets_keys_and_names_bad_ones() {
    let s = Scenario::default()
        .with_values([
            ("trajectory.v0", toml::Value::Float(1.0)),
            ("controller.neurons", toml::Value::Integer(8)),
            ("experiment.effects.lag", toml::Value::Boolean(false)),
        ])
        .unwrap();
    assert_eq!(s.trajectory.v0, 1.0);
    assert_eq!(s.controller.neurons, 8);
    assert!(!s.experiment.effects.lag);
    s.build().unwrap();
    let e = Scenario::default()
        .with_values([("controller.gain", toml::Value::Float(1.0))])
        .unwrap_err();
    assert_eq!(e.key, "controller.gain");
    let e = Scenario::default()
        .with_values([("controller.k_d", toml::Value::Float(1.5))])
        .unwrap()
        .validate()
        .unwrap_err();
    assert_eq!(e.key, "controller.k_d");
    assert_eq!(e.to_string(), "controller.k_d = 1.5: must be in (-1, 1)");
    let e = Scenario::default()
        .with_values([("experiment.lag_ms", toml::Value::Float(f64::NAN))])
        .unwrap()
        .validate()
        .unwrap_err();
    assert_eq!(e.key, "experiment.lag_ms");
}

#[test]
fn the_open_settings_are_keys() {
    let s = Scenario::from_toml(
        "[simulation]\ninitial_speed = \"reference\"\ndivergence_speed = 500.0\n[controller]\nz0_mean = 0.1\nq3_ratio = -0.5\n",
    )
    .unwrap();
    let plan = s.build().unwrap();
    assert_eq!(plan.sim().initial_speed, InitialSpeed::Reference);
    assert_eq!(plan.sim().divergence_speed, 500.0);
    assert_eq!(plan.settings.z0_mean, 0.1);
    assert_eq!(plan.settings.dual_mode(), dualctl_core::Mode::Weighted(0.5));
    assert_eq!(
        Scenario::default().build().unwrap().settings.dual_mode(),
        dualctl_core::Mode::Dual
    );
    for (text, key) in [
        ("[controller]\nq3_ratio = 0.5\n", "controller.q3_ratio"),
        ("[controller]\nz0_mean = nan\n", "controller.z0_mean"),
        (
            "[simulation]\ndivergence_speed = 0.0\n",
            "simulation.divergence_speed",
        ),
    ] {
        let e = Scenario::from_toml(text).unwrap().validate().unwrap_err();
        assert_eq!(e.key, key);
    }
    assert!(Scenario::from_toml("[simulation]\ninitial_speed = \"fast\"\n").is_err());
}

#[test]
fn core_errors_carry_the_key_path() {
    let mut s = Scenario::default();
    s.robot.m_c = -1.0;
    // The scenario's own check and the core's name the same key.
    assert_eq!(s.validate().unwrap_err().key, "robot.m_c");
    assert_eq!(s.robot().unwrap_err().key, "robot.m_c");
}

/// The keys whose range is open to infinity take `inf` (a blind stop,
/// a hold or a detector that never fires), as the core does.
#[test]
fn infinite_settings_the_core_takes_are_in_range() {
    for key in [
        "controller.blind_stop",
        "controller.hold_timeout",
        "controller.change_threshold",
    ] {
        let s = Scenario::default()
            .with_values([(key, toml::Value::Float(f64::INFINITY))])
            .unwrap();
        s.build().unwrap_or_else(|e| panic!("{key} = inf: {e}"));
    }
}

/// Issue 29: `montecarlo.baselines` is one scenario whatever the order it
/// is listed in (so one settings hash, one run order), from a file and
/// from an override; a duplicate stays for the check to refuse.
#[test]
fn baselines_are_in_kind_order_whatever_the_order_given() {
    use dualctl_sim::ControllerKind::{CeRls, Pi};
    let a = Scenario::from_toml("[montecarlo]\nbaselines = [\"ce-rls\", \"pi\"]\n").unwrap();
    let b = Scenario::from_toml("[montecarlo]\nbaselines = [\"pi\", \"ce-rls\"]\n").unwrap();
    assert_eq!(a.montecarlo.baselines, [Pi, CeRls]);
    assert_eq!(a, b);
    let o = Scenario::default()
        .with_values([(
            "montecarlo.baselines",
            toml::Value::Array(vec!["ce-rls".into(), "pi".into()]),
        )])
        .unwrap();
    assert_eq!(o.montecarlo.baselines, [Pi, CeRls]);
    let d =
        Scenario::from_toml("[montecarlo]\nbaselines = [\"pi\", \"ce-rls\", \"pi\"]\n").unwrap();
    assert_eq!(d.montecarlo.baselines, [Pi, Pi, CeRls]);
    assert!(d.validate().is_err());
    assert!(Scenario::from_toml("")
        .unwrap()
        .montecarlo
        .baselines
        .is_empty());
}
