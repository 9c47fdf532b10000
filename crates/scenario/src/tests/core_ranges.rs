//! Unit tests of the scenario layer: core ranges.

use super::prelude::*;
use proptest::prelude::*;

/// The core's own verdict on the scenario's robot: its fields, friction
/// and load, exactly as the core checks them.
fn core_robot(s: &Scenario) -> Result<(), dualctl_core::RangeError> {
    let r = &s.robot;
    let p = RobotParams {
        r: r.r,
        b: r.b,
        d: r.d,
        m_c: r.m_c,
        m_w: r.m_w,
        I_c: r.I_c,
        I_w: r.I_w,
        I_m: r.I_m,
    };
    p.validate()?;
    Friction {
        right: r.friction[0],
        left: r.friction[1],
    }
    .validate()?;
    p.with_point_load(r.load_mass, r.load_offset).map(|_| ())
}

fn core_nominal(s: &Scenario) -> Result<(), dualctl_core::RangeError> {
    let (r, n) = (&s.robot, &s.nominal);
    Robot {
        params: RobotParams {
            r: r.r,
            b: r.b,
            d: n.d,
            m_c: n.m_c,
            m_w: r.m_w,
            I_c: n.I_c,
            I_w: r.I_w,
            I_m: r.I_m,
        },
        friction: Friction {
            right: n.friction[0],
            left: n.friction[1],
        },
    }
    .validate()
}

fn core_controller(s: &Scenario) -> Result<(), dualctl_core::RangeError> {
    let c = &s.controller;
    EstimatorConfig {
        p0: c.p0,
        q_rho: c.q_rho,
        r_eps: c.r_eps,
    }
    .validate()?;
    DualLaw::validate_weights(
        Vec2::new(c.q1[0], c.q1[1]),
        Vec2::new(c.q2[0], c.q2[1]),
        Mode::Dual,
    )?;
    UkfParams {
        alpha: c.alpha,
        beta: c.beta,
        kappa: c.kappa,
    }
    .validate(5 * c.neurons + 2)?;
    KinematicGains {
        k1: c.k1,
        k2: c.k2,
        k3: c.k3,
    }
    .validate()?;
    ComputedTorque::validate_k_d(c.k_d)
}

type Case = (&'static str, fn(&mut Scenario));

/// One out-of-range value for every key whose range the core owns, with
/// the key path the scenario must report.
const CASES: &[Case] = &[
    ("robot.r", |s| s.robot.r = 0.0),
    ("robot.b", |s| s.robot.b = -0.1),
    ("robot.d", |s| s.robot.d = f64::NAN),
    ("robot.m_c", |s| s.robot.m_c = -1.0),
    ("robot.m_w", |s| s.robot.m_w = -1.0),
    ("robot.I_c", |s| s.robot.I_c = 0.0),
    ("robot.I_w", |s| s.robot.I_w = f64::INFINITY),
    ("robot.I_m", |s| s.robot.I_m = -1e-3),
    ("robot.friction[0]", |s| s.robot.friction[0] = -0.1),
    ("robot.friction[1]", |s| s.robot.friction[1] = f64::NAN),
    ("robot.load_mass", |s| s.robot.load_mass = -1.0),
    ("robot.load_offset", |s| s.robot.load_offset = f64::NAN),
    ("nominal.d", |s| s.nominal.d = f64::INFINITY),
    ("nominal.m_c", |s| s.nominal.m_c = 0.0),
    ("nominal.I_c", |s| s.nominal.I_c = -0.5),
    ("nominal.friction[0]", |s| s.nominal.friction[0] = -1.0),
    ("nominal.friction[1]", |s| s.nominal.friction[1] = -1.0),
    ("controller.p0", |s| s.controller.p0 = 0.0),
    ("controller.q_rho", |s| s.controller.q_rho = -1e-9),
    ("controller.r_eps", |s| s.controller.r_eps = 0.0),
    ("controller.q1[0]", |s| s.controller.q1[0] = 0.0),
    ("controller.q1[1]", |s| s.controller.q1[1] = -1.0),
    ("controller.q2[0]", |s| s.controller.q2[0] = -1.0),
    ("controller.q2[1]", |s| s.controller.q2[1] = f64::NAN),
    ("controller.alpha", |s| s.controller.alpha = 0.0),
    ("controller.beta", |s| s.controller.beta = -2.0),
    ("controller.kappa", |s| s.controller.kappa = -27.0),
    ("controller.k1", |s| s.controller.k1 = 0.0),
    ("controller.k2", |s| s.controller.k2 = -16.0),
    ("controller.k3", |s| s.controller.k3 = f64::NAN),
    ("controller.k_d", |s| s.controller.k_d = 1.0),
];

#[test]
fn core_owned_keys_are_the_cores_below_the_section() {
    for (expected, set) in CASES {
        let mut s = Scenario::default();
        set(&mut s);
        let (section, _) = expected.split_once('.').unwrap();
        let core = match section {
            "robot" => core_robot(&s),
            "nominal" => core_nominal(&s),
            _ => core_controller(&s),
        }
        .unwrap_err();
        let e = s.validate().unwrap_err();
        assert_eq!(e.key, format!("{section}.{}", core.key), "{expected}");
        assert_eq!(e.key, *expected);
        assert_eq!(e.value, show_number(core.value), "{expected}");
        if *expected != "controller.kappa" {
            // The message is the core's (kappa's names N = 5 L + 2).
            assert_eq!(e.allowed, core.allowed, "{expected}");
        }
        // Building reports the same key.
        assert_eq!(s.build().unwrap_err().key, *expected);
    }
}

#[test]
fn study_bounds_are_stricter_than_the_core() {
    for (key, set, value) in [
        (
            "robot.d",
            (|s| s.robot.d = 10.5) as fn(&mut Scenario),
            "10.5",
        ),
        ("nominal.d", |s| s.nominal.d = -11.0, "-11"),
        ("robot.load_mass", |s| s.robot.load_mass = 1000.5, "1000.5"),
        (
            "robot.load_offset",
            |s| s.robot.load_offset = -10.5,
            "-10.5",
        ),
    ] {
        let mut s = Scenario::default();
        set(&mut s);
        // The core accepts it; the study does not.
        core_robot(&s).unwrap();
        core_nominal(&s).unwrap();
        let e = s.validate().unwrap_err();
        assert_eq!((e.key.as_str(), e.value.as_str()), (key, value));
    }
    let mut s = Scenario::default();
    s.robot.d = 10.0;
    s.nominal.d = -10.0;
    s.robot.load_mass = 1000.0;
    s.robot.load_offset = 10.0;
    s.validate().unwrap();
}

/// A robot value: mostly plausible, sometimes zero, negative, huge or
/// not finite.
fn value(lo: f64, hi: f64) -> impl Strategy<Value = f64> {
    prop_oneof![
        40 => lo..hi,
        1 => Just(0.0),
        1 => -hi..0.0,
        1 => prop_oneof![
            Just(f64::NAN),
            Just(f64::INFINITY),
            Just(f64::NEG_INFINITY),
            Just(1e300),
            Just(-1e300),
        ],
        1 => -2.0 * hi..2.0 * hi,
    ]
}

proptest! {
    /// The scenario accepts a robot exactly when the core does and the
    /// study bounds hold.
    #[test]
    fn robot_validation_is_the_cores_and_the_study_bounds(
        geometry in (value(0.01, 1.0), value(0.01, 1.0), value(-12.0, 12.0)),
        masses in (value(0.1, 100.0), value(0.0, 10.0)),
        inertias in (value(0.01, 10.0), value(0.0, 0.1), value(0.0, 0.1)),
        friction in (value(0.0, 1.0), value(0.0, 1.0)),
        load in (value(0.0, 1100.0), value(-11.0, 11.0)),
    ) {
        let mut s = Scenario::default();
        let r = &mut s.robot;
        (r.r, r.b, r.d) = geometry;
        (r.m_c, r.m_w) = masses;
        (r.I_c, r.I_w, r.I_m) = inertias;
        r.friction = [friction.0, friction.1];
        (r.load_mass, r.load_offset) = load;
        let within = |key: &str, v: f64| {
            crate::schema::find(key).unwrap().allowed.admits(v)
        };
        let study = r.d.abs() <= MAX_D
            && r.load_mass <= MAX_LOAD_MASS
            && r.load_offset.abs() <= MAX_LOAD_OFFSET
            && within("robot.r", r.r)
            && within("robot.b", r.b)
            && within("robot.m_c", r.m_c)
            && within("robot.m_w", r.m_w)
            && within("robot.I_c", r.I_c)
            && within("robot.I_w", r.I_w)
            && within("robot.I_m", r.I_m)
            && r.friction.iter().all(|&f| within("robot.friction", f));
        let core = core_robot(&s);
        let got = s.validate();
        prop_assert_eq!(got.is_ok(), core.is_ok() && study, "{:?} {:?}", got, core);
        if let Err(e) = got {
            prop_assert!(e.key.starts_with("robot."), "{}", e.key);
            if let Err(c) = core {
                // A core rejection is reported with the core's key
                // unless a study bound failed first.
                let bound = ["robot.d", "robot.load_mass", "robot.load_offset"];
                prop_assert!(
                    e.key == format!("robot.{}", c.key) || bound.contains(&e.key.as_str()),
                    "{} vs {}", e.key, c.key
                );
            }
        } else {
            prop_assert!(s.robot().is_ok());
        }
    }
}
