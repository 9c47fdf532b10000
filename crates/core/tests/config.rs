//! The configuration layer: every `validate()` accepts the defaults, rejects
//! each out-of-range field with the field's key, and agrees with the
//! fallible constructors; with the `serde` feature, every configuration type
//! round-trips through TOML.

use dualctl_core::kinematic::KinematicController;
use dualctl_core::math::Vec2;
use dualctl_core::{
    ComputedTorque, DualLaw, EstimatorConfig, Friction, KinematicGains, Mode, RangeError, Robot,
    RobotParams, SafetyConfig, TrackingController, UkfParams,
};
use proptest::prelude::*;

const NAN: f64 = f64::NAN;
const INF: f64 = f64::INFINITY;

fn key(r: Result<(), RangeError>) -> &'static str {
    r.expect_err("expected a RangeError").key
}

fn ct() -> ComputedTorque {
    ComputedTorque::new(Robot::nominal(), 0.05, 0.0).unwrap()
}

#[test]
fn defaults_pass() {
    for p in [
        RobotParams::default(),
        RobotParams::neurobot(),
        RobotParams::nominal(),
    ] {
        p.validate().unwrap();
    }
    Friction::nominal().validate().unwrap();
    Robot::nominal().validate().unwrap();
    EstimatorConfig::default().validate().unwrap();
    KinematicGains::default().validate().unwrap();
    for n in [7, 27, 102] {
        UkfParams::SIMULATION.validate(n).unwrap();
        UkfParams::experiment(n).validate(n).unwrap();
    }
    for s in [
        SafetyConfig::default(),
        SafetyConfig::paper(),
        SafetyConfig::robust(),
    ] {
        s.validate().unwrap();
    }
    ct().validate().unwrap();
    let kin = KinematicController::new(KinematicGains::default(), &RobotParams::neurobot());
    kin.validate().unwrap();
    let tc = TrackingController::new(kin, ct())
        .with_torque_limit(Some(2.0))
        .and_then(|c| c.with_period(0.05))
        .unwrap();
    tc.validate().unwrap();
    for mode in [
        Mode::Hce,
        Mode::Cautious,
        Mode::Dual,
        Mode::Weighted(0.3),
        Mode::Diagonal(-0.5, 0.0),
    ] {
        DualLaw::validate_weights(Vec2::new(1.0, 1.0), Vec2::zeros(), mode).unwrap();
    }
}

#[test]
#[allow(non_snake_case)]
fn robot_params_keys() {
    let ok = RobotParams::neurobot();
    type Set = fn(&mut RobotParams, f64);
    let cases: [(&str, Set, &[f64]); 8] = [
        ("r", |p, v| p.r = v, &[0.0, -1.0, NAN, INF]),
        ("b", |p, v| p.b = v, &[0.0, -1.0, NAN, INF]),
        ("d", |p, v| p.d = v, &[NAN, INF, -INF]),
        ("m_c", |p, v| p.m_c = v, &[0.0, -1.0, NAN, INF]),
        ("m_w", |p, v| p.m_w = v, &[-1e-9, NAN, INF]),
        ("I_c", |p, v| p.I_c = v, &[0.0, -1.0, NAN, INF]),
        ("I_w", |p, v| p.I_w = v, &[-1e-9, NAN, INF]),
        ("I_m", |p, v| p.I_m = v, &[-1e-9, NAN, INF]),
    ];
    for (k, set, bad) in cases {
        for &v in bad {
            let mut p = ok;
            set(&mut p, v);
            assert_eq!(key(p.validate()), k, "{k} = {v}");
            let e = p.validate().unwrap_err();
            assert_eq!(e.name, k);
            // A robot reports its parameters' keys.
            let r = Robot {
                params: p,
                friction: Friction::nominal(),
            };
            assert_eq!(key(r.validate()), k);
        }
    }
    // Boundary values that are allowed.
    let mut p = ok;
    p.m_w = 0.0;
    p.I_w = 0.0;
    p.I_m = 0.0;
    p.d = -3.0;
    p.validate().unwrap();
}

#[test]
fn friction_keys() {
    assert_eq!(
        key(Friction {
            right: -1.0,
            left: 0.0
        }
        .validate()),
        "friction[0]"
    );
    assert_eq!(
        key(Friction {
            right: 0.0,
            left: NAN
        }
        .validate()),
        "friction[1]"
    );
    assert_eq!(
        key(Friction {
            right: INF,
            left: 0.0
        }
        .validate()),
        "friction[0]"
    );
    let r = Robot {
        params: RobotParams::neurobot(),
        friction: Friction {
            right: 0.1,
            left: -0.1,
        },
    };
    assert_eq!(key(r.validate()), "friction[1]");
    Friction {
        right: 0.0,
        left: 0.0,
    }
    .validate()
    .unwrap();
    // The message is the constructor's of old.
    assert_eq!(
        Friction::new(-1.0, 0.0).unwrap_err().to_string(),
        "invalid friction_r = -1: must be >= 0 N m s/rad"
    );
}

#[test]
fn estimator_keys() {
    let ok = EstimatorConfig::default();
    let e = |p0, q_rho, r_eps| EstimatorConfig { p0, q_rho, r_eps }.validate();
    assert_eq!(key(e(0.0, ok.q_rho, ok.r_eps)), "p0");
    assert_eq!(key(e(NAN, ok.q_rho, ok.r_eps)), "p0");
    assert_eq!(key(e(ok.p0, -1e-12, ok.r_eps)), "q_rho");
    assert_eq!(key(e(ok.p0, INF, ok.r_eps)), "q_rho");
    assert_eq!(key(e(ok.p0, ok.q_rho, 0.0)), "r_eps");
    e(ok.p0, 0.0, ok.r_eps).unwrap();
    let err = EstimatorConfig::new(0.0, 0.0, 1.0).unwrap_err();
    assert_eq!((err.key, err.name), ("p0", "P_0"));
    assert_eq!(err.to_string(), "invalid P_0 = 0: must be > 0");
    assert_eq!(
        EstimatorConfig::new(1.0, -1.0, 1.0).unwrap_err().name,
        "Q_rho"
    );
    assert_eq!(
        EstimatorConfig::new(1.0, 0.0, 0.0).unwrap_err().name,
        "R_eps"
    );
}

#[test]
fn kinematic_keys() {
    let g = |k1, k2, k3| KinematicGains { k1, k2, k3 }.validate();
    assert_eq!(key(g(0.0, 1.0, 1.0)), "k1");
    assert_eq!(key(g(1.0, -1.0, 1.0)), "k2");
    assert_eq!(key(g(1.0, 1.0, NAN)), "k3");
    let mut kin = KinematicController::new(KinematicGains::default(), &RobotParams::neurobot());
    kin.r = 0.0;
    assert_eq!(key(kin.validate()), "r");
    kin.r = 0.1;
    kin.b = -0.1;
    assert_eq!(key(kin.validate()), "b");
    kin.gains.k2 = 0.0;
    assert_eq!(key(kin.validate()), "k2");
}

#[test]
fn ukf_keys() {
    let u = |alpha, beta, kappa| UkfParams { alpha, beta, kappa };
    assert_eq!(key(u(0.0, 2.0, 0.0).validate(27)), "alpha");
    assert_eq!(key(u(INF, 2.0, 0.0).validate(27)), "alpha");
    assert_eq!(key(u(1.0, -1.0, 0.0).validate(27)), "beta");
    assert_eq!(key(u(1.0, 2.0, -27.0).validate(27)), "kappa");
    assert_eq!(key(u(1.0, 2.0, NAN).validate(27)), "kappa");
    u(1.0, 2.0, -26.5).validate(27).unwrap();
    u(1.0, 0.0, 0.0).validate(27).unwrap();
    assert_eq!(
        UkfParams::new(1.0, 2.0, -30.0, 27).unwrap_err().to_string(),
        "invalid kappa = -30: must be > -N"
    );
}

#[test]
fn computed_torque_keys() {
    let mut c = ct();
    c.period = 0.0;
    assert_eq!(key(c.validate()), "period");
    let mut c = ct();
    c.k_d = 1.0;
    assert_eq!(key(c.validate()), "k_d");
    c.k_d = -1.0;
    assert_eq!(key(c.validate()), "k_d");
    c.k_d = NAN;
    assert_eq!(key(c.validate()), "k_d");
    let mut c = ct();
    c.model.params.b = 0.0;
    assert_eq!(key(c.validate()), "b");
    let mut c = ct();
    c.model.friction.left = -1.0;
    assert_eq!(key(c.validate()), "friction[1]");
    let mut c = ct();
    c.max_wheel_speed = 0.0;
    assert_eq!(key(c.validate()), "max_wheel_speed");
    c.max_wheel_speed = NAN;
    assert_eq!(key(c.validate()), "max_wheel_speed");
    c.max_wheel_speed = 50.0;
    c.validate().unwrap();
    assert_eq!(key(ComputedTorque::validate_k_d(1.5)), "k_d");
    ComputedTorque::validate_k_d(-0.99).unwrap();
    assert_eq!(
        ComputedTorque::new(Robot::nominal(), 0.05, 1.0)
            .unwrap_err()
            .to_string(),
        "invalid k_d = 1: must be in (-1, 1)"
    );
    assert_eq!(
        ComputedTorque::new(Robot::nominal(), 0.0, 0.0)
            .unwrap_err()
            .to_string(),
        "invalid period = 0: must be > 0 s, finite"
    );
}

#[test]
fn tracking_controller_keys() {
    let kin = KinematicController::new(KinematicGains::default(), &RobotParams::neurobot());
    let tc = TrackingController::new(kin, ct());
    tc.validate().unwrap();
    for bad in [0.0, -1.0, NAN, -INF] {
        let mut t = tc.clone();
        t.torque_limit = Some(bad);
        assert_eq!(key(t.validate()), "torque_limit");
        // The builder refuses it (issue 13, item 11: it used to accept it
        // and the next step panicked in `f64::clamp`).
        let e = tc.clone().with_torque_limit(Some(bad)).unwrap_err();
        assert_eq!(e.key, "torque_limit");
        assert!(e.value.is_nan() || e.value == bad);
    }
    tc.clone()
        .with_torque_limit(Some(INF))
        .unwrap()
        .validate()
        .unwrap();
    tc.clone()
        .with_torque_limit(None)
        .unwrap()
        .validate()
        .unwrap();
    for bad in [0.0, -0.05, NAN, INF] {
        assert_eq!(
            tc.clone().with_period(bad).unwrap_err().key,
            "period",
            "period {bad}"
        );
        let mut t = tc.clone();
        t.period = Some(bad);
        assert_eq!(key(t.validate()), "period");
    }
    for bad in [0.0, -1.0, NAN] {
        assert_eq!(
            tc.clone().with_hold_timeout(bad).unwrap_err().key,
            "hold_timeout"
        );
    }
    tc.clone()
        .with_hold_timeout(INF)
        .unwrap()
        .validate()
        .unwrap();
    assert_eq!(
        tc.clone().with_resync_after(0).unwrap_err().key,
        "resync_after"
    );
    let mut t = tc.clone();
    t.hold_timeout = -1.0;
    assert_eq!(key(t.validate()), "hold_timeout");
    let mut t = tc.clone();
    t.resync_after = 0;
    assert_eq!(key(t.validate()), "resync_after");
    let mut t = tc.clone();
    t.timing_tolerance = -0.1;
    assert_eq!(key(t.validate()), "timing_tolerance");
    let mut t = tc;
    t.kinematic.gains.k3 = 0.0;
    assert_eq!(key(t.validate()), "k3");
}

#[test]
fn dual_law_keys() {
    let one = Vec2::new(1.0, 1.0);
    let w = |q1, q2, mode| DualLaw::validate_weights(q1, q2, mode);
    assert_eq!(
        key(w(Vec2::new(0.0, 1.0), Vec2::zeros(), Mode::Dual)),
        "q1[0]"
    );
    assert_eq!(
        key(w(Vec2::new(1.0, NAN), Vec2::zeros(), Mode::Dual)),
        "q1[1]"
    );
    assert_eq!(key(w(one, Vec2::new(-1.0, 0.0), Mode::Dual)), "q2[0]");
    assert_eq!(key(w(one, Vec2::new(0.0, INF), Mode::Dual)), "q2[1]");
    assert_eq!(key(w(one, Vec2::zeros(), Mode::Weighted(1.5))), "mode");
    assert_eq!(
        key(w(one, Vec2::zeros(), Mode::Diagonal(0.5, 0.0))),
        "q3[0]"
    );
    assert_eq!(
        key(w(one, Vec2::zeros(), Mode::Diagonal(0.0, -2.0))),
        "q3[1]"
    );
    let e = DualLaw::new(Vec2::new(0.0, 1.0), Vec2::zeros(), Mode::Dual).unwrap_err();
    assert_eq!((e.key, e.name), ("q1[0]", "Q_1[0]"));
    assert_eq!(e.to_string(), "invalid Q_1[0] = 0: must be > 0");
    let e = DualLaw::new(one, Vec2::zeros(), Mode::Weighted(2.0)).unwrap_err();
    assert_eq!(
        e.to_string(),
        "invalid Q_3/Q_1 = 2: must be in [0, 1] (Q_3 = -c Q_1)"
    );
}

#[test]
fn safety_keys() {
    let ok = SafetyConfig::robust();
    type Set = fn(&mut SafetyConfig);
    let cases: [(&str, Set); 20] = [
        ("max_wheel_speed", |s| s.max_wheel_speed = 0.0),
        ("max_wheel_speed", |s| s.max_wheel_speed = NAN),
        ("nis_gate", |s| s.nis_gate = Some(0.0)),
        ("nis_gate", |s| s.nis_gate = Some(INF)),
        ("gate_reopen_after", |s| s.gate_reopen_after = 0),
        ("reopen_inflation", |s| s.reopen_inflation = 0.5),
        ("reopen_inflation", |s| s.reopen_inflation = INF),
        ("freeze_gap", |s| s.freeze_gap = -0.1),
        ("p_floor", |s| s.p_floor = -1e-12),
        ("p_floor", |s| s.p_floor = INF),
        ("p_ceiling", |s| s.p_ceiling = 0.0),
        ("p_ceiling", |s| s.p_ceiling = 1e-13),
        ("gain_floor", |s| s.gain_floor = Some(0.0)),
        ("gain_floor", |s| s.gain_floor = Some(1.5)),
        ("max_position", |s| s.max_position = 0.0),
        ("max_position", |s| s.max_position = NAN),
        ("pose_jump_margin", |s| s.pose_jump_margin = Some(0.5)),
        ("pose_jump_margin", |s| s.pose_jump_margin = Some(INF)),
        ("max_estimate", |s| s.max_estimate = -1.0),
        ("max_estimate", |s| s.max_estimate = NAN),
    ];
    for (k, set) in cases {
        let mut s = ok;
        set(&mut s);
        assert_eq!(key(s.validate()), k, "{s:?}");
    }
    // The edges of the ranges are valid.
    let s = SafetyConfig {
        nis_gate: None,
        gain_floor: Some(1.0),
        p_ceiling: INF,
        p_floor: 0.0,
        gate_warmup: 0,
        freeze_samples: 0,
        reopen_inflation: 1.0,
        max_position: INF,
        pose_jump_margin: None,
        max_estimate: INF,
        ..ok
    };
    s.validate().unwrap();
}

/// Issue 13, item 17: a zero `ẑ₀` (or its gain part) makes `Ĝ = 0` and the
/// law inert for good; both estimators refuse it, keyed `z0`, and check
/// their noise settings (they used to accept anything).
#[test]
fn zero_initial_estimate_is_refused() {
    use dualctl_core::math::ParamVec;
    use dualctl_core::{EkfPredictor, UkfPredictor};
    let cfg = EstimatorConfig::default();
    let zero = ParamVec::<27>::zeros();
    let e = EkfPredictor::<5, 27>::new(cfg, zero).unwrap_err();
    assert_eq!(e.key, "z0");
    assert!(e.to_string().contains("G = 0"), "{e}");
    let u = UkfPredictor::<5, 27>::new(cfg, UkfParams::SIMULATION, zero).unwrap_err();
    assert_eq!(u.key, "z0");
    // Only the gain part matters: a zero network with a nonzero gain is fine.
    let mut z = zero;
    z[25] = 0.05;
    EkfPredictor::<5, 27>::new(cfg, z).unwrap();
    let mut z = ParamVec::<27>::repeat(0.1);
    z[25] = 0.0;
    z[26] = 0.0;
    assert_eq!(EkfPredictor::<5, 27>::new(cfg, z).unwrap_err().key, "z0");
    let mut z = ParamVec::<27>::repeat(0.1);
    z[3] = NAN;
    assert_eq!(EkfPredictor::<5, 27>::new(cfg, z).unwrap_err().key, "z0");
    // The settings are validated too.
    let z = ParamVec::<27>::repeat(0.1);
    let bad = EstimatorConfig { p0: -1.0, ..cfg };
    assert_eq!(EkfPredictor::<5, 27>::new(bad, z).unwrap_err().key, "p0");
    let bad_ukf = UkfParams {
        alpha: 0.0,
        ..UkfParams::SIMULATION
    };
    assert_eq!(
        UkfPredictor::<5, 27>::new(cfg, bad_ukf, z).unwrap_err().key,
        "alpha"
    );
}

/// Finite values around the boundaries, plus the non-finite ones.
fn any_value() -> impl Strategy<Value = f64> {
    prop_oneof![
        4 => -2.0f64..2.0,
        1 => Just(0.0),
        1 => Just(1.0),
        1 => Just(-1.0),
        1 => Just(NAN),
        1 => Just(INF),
        1 => Just(-INF),
    ]
}

/// Constructor and `validate()` give the same verdict and the same key.
fn agree<T>(built: Result<T, RangeError>, validated: Result<(), RangeError>) -> bool {
    match (built, validated) {
        (Ok(_), Ok(())) => true,
        (Err(a), Err(b)) => a.key == b.key && a.name == b.name && a.allowed == b.allowed,
        _ => false,
    }
}

proptest! {
    #[test]
    #[allow(non_snake_case)]
    fn robot_params_new_agrees(r in any_value(), b in any_value(), d in any_value(), m_c in any_value(),
                               m_w in any_value(), I_c in any_value(), I_w in any_value(), I_m in any_value()) {
        let p = RobotParams { r, b, d, m_c, m_w, I_c, I_w, I_m };
        prop_assert!(agree(RobotParams::new(r, b, d, m_c, m_w, I_c, I_w, I_m), p.validate()));
    }

    #[test]
    fn friction_new_agrees(right in any_value(), left in any_value()) {
        let built = Friction::new(right, left);
        let strukt = Friction { right, left };
        prop_assert!(agree(built, strukt.validate()));
    }

    #[test]
    fn estimator_new_agrees(p0 in any_value(), q_rho in any_value(), r_eps in any_value()) {
        let built = EstimatorConfig::new(p0, q_rho, r_eps);
        let strukt = EstimatorConfig { p0, q_rho, r_eps };
        prop_assert!(agree(built, strukt.validate()));
    }

    #[test]
    fn gains_new_agree(k1 in any_value(), k2 in any_value(), k3 in any_value()) {
        let built = KinematicGains::new(k1, k2, k3);
        let strukt = KinematicGains { k1, k2, k3 };
        prop_assert!(agree(built, strukt.validate()));
    }

    #[test]
    fn ukf_new_agrees(alpha in any_value(), beta in any_value(), kappa in prop_oneof![any_value(), -40.0f64..10.0], n in 1usize..120) {
        let built = UkfParams::new(alpha, beta, kappa, n);
        let strukt = UkfParams { alpha, beta, kappa };
        prop_assert!(agree(built, strukt.validate(n)));
    }

    #[test]
    fn computed_torque_new_agrees(period in any_value(), k_d in any_value(), b in any_value(), fr in any_value()) {
        let mut model = Robot::nominal();
        model.params.b = b;
        model.friction.right = fr;
        let built = ComputedTorque::new(model, period, k_d);
        // The struct as the constructor would build it, via a valid one.
        let mut c = ct();
        c.model = model;
        c.period = period;
        c.k_d = k_d;
        prop_assert!(agree(built, c.validate()));
    }

    #[test]
    fn dual_law_new_agrees(a in any_value(), b in any_value(), c in any_value(), d in any_value(),
                           w in any_value(), m in 0usize..5) {
        let mode = [Mode::Hce, Mode::Cautious, Mode::Dual, Mode::Weighted(w), Mode::Diagonal(w, -w)][m];
        let (q1, q2) = (Vec2::new(a, b), Vec2::new(c, d));
        prop_assert!(agree(DualLaw::new(q1, q2, mode), DualLaw::validate_weights(q1, q2, mode)));
    }

    #[test]
    fn point_load_results_validate(mass in 0.0f64..50.0, offset in -1.0f64..1.0) {
        let p = RobotParams::neurobot().with_point_load(mass, offset).unwrap();
        prop_assert!(p.validate().is_ok());
    }
}

#[test]
fn point_load_keys() {
    let p = RobotParams::neurobot();
    assert_eq!(p.with_point_load(-1.0, 0.0).unwrap_err().key, "load_mass");
    assert_eq!(p.with_point_load(1.0, NAN).unwrap_err().key, "load_offset");
    assert_eq!(
        p.without_point_load(100.0, 0.0).unwrap_err().key,
        "load_mass"
    );
    assert_eq!(
        p.without_point_load(1.0, INF).unwrap_err().key,
        "load_offset"
    );
    let mut bad = p;
    bad.m_c = 0.0;
    assert_eq!(bad.with_point_load(1.0, 0.0).unwrap_err().key, "m_c");
    assert_eq!(
        p.with_point_load(-1.0, 0.0).unwrap_err().to_string(),
        "invalid load mass = -1: must be >= 0 kg"
    );
}

#[cfg(feature = "serde")]
mod serde_round_trip {
    use super::*;
    use dualctl_core::{FaultCounters, StepDiagnostics, UpdateStatus};
    use serde::{de::DeserializeOwned, Deserialize, Serialize};

    fn round_trip<T: Serialize + DeserializeOwned + PartialEq + core::fmt::Debug>(v: &T) -> String {
        let text = toml::to_string(v).unwrap();
        let back: T = toml::from_str(&text).unwrap();
        assert_eq!(&back, v, "{text}");
        text
    }

    #[derive(Debug, PartialEq, Serialize, Deserialize)]
    struct Wrap<T> {
        v: T,
    }

    #[test]
    fn config_types() {
        let text = round_trip(&RobotParams::neurobot());
        assert!(text.contains("I_c = 0.55"), "{text}");
        round_trip(&RobotParams::neurobot().with_point_load(6.0, 0.3).unwrap());
        round_trip(&Friction::new(0.3, 0.05).unwrap());
        round_trip(&Robot::nominal());
        round_trip(&EstimatorConfig::default());
        round_trip(&KinematicGains::default());
        round_trip(&UkfParams::experiment(27));
        round_trip(&SafetyConfig::paper());
        round_trip(&SafetyConfig::robust());
        round_trip(&FaultCounters {
            gated: 3,
            resets: 1,
            ..FaultCounters::default()
        });
    }

    #[test]
    fn field_names_are_the_rust_ones() {
        let p: RobotParams = toml::from_str(
            "r = 0.0625\nb = 0.2295\nd = 0.0\nm_c = 21.0\nm_w = 1.5\nI_c = 0.55\nI_w = 0.0006\nI_m = 0.01\n",
        )
        .unwrap();
        assert_eq!(p, RobotParams::neurobot());
        let f: Friction = toml::from_str("right = 0.25\nleft = 0.25").unwrap();
        assert_eq!(f, Friction::nominal());
    }

    #[test]
    fn modes() {
        for (mode, text) in [
            (Mode::Hce, "v = \"hce\""),
            (Mode::Cautious, "v = \"cautious\""),
            (Mode::Dual, "v = \"dual\""),
        ] {
            let t = round_trip(&Wrap { v: mode });
            assert_eq!(t.trim(), text);
        }
        round_trip(&Wrap {
            v: Mode::Weighted(0.8),
        });
        round_trip(&Wrap {
            v: Mode::Diagonal(-0.5, -0.25),
        });
        let w: Wrap<Mode> = toml::from_str("v = { weighted = 0.5 }").unwrap();
        assert_eq!(w.v, Mode::Weighted(0.5));
    }

    #[test]
    fn diagnostics() {
        let mut d = StepDiagnostics::not_adaptive();
        round_trip(&d);
        d.update = UpdateStatus::SkippedGated;
        d.innovation = Some(Vec2::new(0.1, -0.2));
        d.nis = Some(14.5);
        d.counters.gated = 2;
        let text = round_trip(&d);
        assert!(text.contains("update = \"gated\""), "{text}");
    }
}

/// Issue 14, item 16: the named-field robot and the geometry-only
/// kinematic law validate like their positional constructors.
#[test]
fn named_field_constructors_validate() {
    use dualctl_core::{KinematicController, KinematicGains, RobotParams};
    let p = RobotParams {
        m_c: 30.0,
        ..RobotParams::neurobot()
    }
    .checked()
    .unwrap();
    assert_eq!(
        p,
        RobotParams::new(p.r, p.b, p.d, 30.0, p.m_w, p.I_c, p.I_w, p.I_m).unwrap()
    );
    let e = RobotParams {
        I_c: -1.0,
        ..RobotParams::neurobot()
    }
    .checked()
    .unwrap_err();
    assert_eq!(e.key, "I_c");
    let g = KinematicGains::default();
    let law = KinematicController::with_geometry(g, p.r, p.b).unwrap();
    assert_eq!(law, KinematicController::new(g, &p));
    assert_eq!(
        KinematicController::with_geometry(g, 0.0, p.b)
            .unwrap_err()
            .key,
        "r"
    );
}
