//! Unit tests of the fault bench.

use super::*;

#[test]
fn the_matrix_has_both_levels_of_every_row_and_parses() {
    for row in ROWS {
        for level in [Level::Moderate, Level::Extreme] {
            let c = case(row, level, [0.25, 0.25], 0.05, 40.0);
            assert!(!c.specs.is_empty(), "{row}");
            assert!(c.clears >= c.onset, "{row}");
            for s in &c.specs {
                s.parse::<Fault>()
                    .unwrap_or_else(|e| panic!("{row} {level:?}: {s}: {}", e.message));
            }
        }
    }
    // The drop rows drop 20 % and 90 % of the 200 samples of 10 s.
    assert_eq!(
        case("drop", Level::Moderate, [0.1; 2], 0.05, 40.0)
            .specs
            .len(),
        40
    );
    assert_eq!(
        case("drop", Level::Extreme, [0.1; 2], 0.05, 40.0)
            .specs
            .len(),
        180
    );
    assert_eq!(
        case("resets", Level::Extreme, [0.1; 2], 0.05, 40.0)
            .specs
            .len(),
        30
    );
    let f = case("friction", Level::Extreme, [0.1, 0.2], 0.05, 40.0);
    assert_eq!(f.specs, vec!["friction@25,right=1,left=2".to_string()]);
}

#[test]
fn recovery_is_the_time_back_within_the_band_for_good() {
    use dualctl_core::math::Pose;
    let mut r = SimResult {
        records: Vec::new(),
        cost: 0.0,
        partial_cost: 0.0,
        diverged_at: None,
        max_pose_error: 0.0,
        max_torque: 0.0,
        diverged: false,
        steps: 0,
    };
    // Errors 0.01 until 10 s, 0.2 from 10 to 12 s, 0.03 from 12 to 13,
    // 0.06 at 13 s, 0.01 after.
    for k in 0..=400 {
        let t = k as f64 * 0.05;
        let e = if t < 10.0 {
            0.01
        } else if t < 12.0 {
            0.2
        } else if t < 13.0 {
            0.03
        } else if t < 13.05 {
            0.06
        } else {
            0.01
        };
        let mut s = dualctl_sim::StepRecord {
            t,
            pose: Pose::zeros(),
            nu: Default::default(),
            nu_meas: Default::default(),
            reference: Pose::new(e, 0.0, 0.0),
            nu_command: Default::default(),
            torque: Default::default(),
            torque_requested: Default::default(),
            torque_command: Default::default(),
            plant_saturated: false,
            error: Pose::zeros(),
            pose_error: e,
            diagnostics: dualctl_core::StepDiagnostics::not_adaptive(),
        };
        s.diagnostics.counters.gated = u64::from(t >= 11.0);
        r.records.push(s);
    }
    let (peak, rec) = after_clearing(&r, 11.0, 20.0);
    assert_eq!(peak, 0.2);
    assert!((rec.unwrap() - 2.05).abs() < 1e-9, "{rec:?}");
    // Never cleared: whole run, no recovery.
    assert_eq!(after_clearing(&r, 20.0, 20.0), (0.2, None));
    assert_eq!(rise_after(&r, 11.0)[3], 1);
    assert_eq!(rise_after(&r, 12.0), [0; 19]);
    let mut more = [0; 19];
    more[3] = 2;
    more[11] = 1;
    let mut base = [0; 19];
    base[3] = 2;
    assert_eq!(raised(&more, &base), "resets");
    assert_eq!(raised(&base, &base), "");
    r.records[300].diagnostics.plant_change = true;
    r.records[320].diagnostics.plant_change = true;
    let (n, first) = plant_alarms(&r, 11.0);
    assert_eq!(n, 2);
    assert!((first.unwrap() - 4.0).abs() < 1e-9, "{first:?}");
    assert_eq!(plant_alarms(&r, 16.5), (0, None));
    r.diverged = true;
    assert_eq!(after_clearing(&r, 11.0, 20.0), (f64::INFINITY, None));
    assert_eq!(median(vec![3.0, 1.0, 2.0, 10.0]), Some(2.5));
}

/// The flagging counters are every health counter but `saturated`, each
/// once, so that a counter added to `FaultCounters` is flagged or
/// excluded on purpose.
#[test]
fn flag_counters_are_every_counter_but_saturated() {
    let v = serde_json::to_value(FaultCounters::default()).unwrap();
    let mut all: Vec<&str> = v.as_object().unwrap().keys().map(String::as_str).collect();
    all.retain(|k| *k != "saturated");
    all.sort_unstable();
    let mut flagged = FLAG_COUNTERS.to_vec();
    flagged.sort_unstable();
    assert_eq!(flagged, all);
}

/// `prepare` refuses, by key, each key the bench replaces and each section
/// it ignores when the scenario sets it, and nothing else: the same
/// scenario with the key back at its default is accepted.
#[test]
fn keys_the_bench_replaces_or_ignores_are_refused_by_name() {
    let kinds = [ControllerKind::EkfDua];
    let base = Scenario::default();
    prepare(&base, &kinds, 1, Some(1)).unwrap();
    type Set = fn(&mut Scenario);
    let cases: [(&str, Set); 7] = [
        ("montecarlo", |s| s.montecarlo.trials = 3),
        ("montecarlo", |s| {
            s.montecarlo.baselines = vec![ControllerKind::Pi]
        }),
        ("experiment", |s| s.experiment.seeds = 2),
        ("simulation.seed", |s| s.simulation.seed = 1),
        ("simulation.initial_error", |s| {
            s.simulation.initial_error[2] = 0.1
        }),
        ("robot.load_mass", |s| s.robot.load_mass = 1.0),
        ("robot.friction", |s| s.robot.friction[1] = 0.3),
    ];
    for (key, set) in cases {
        let mut s = base.clone();
        set(&mut s);
        match prepare(&s, &kinds, 1, Some(1)) {
            Err(StudyError::Config(c)) => {
                assert_eq!(c.key, key);
                assert!(c.allowed.contains("faultbench scenario"), "{c}");
            }
            other => panic!("{key}: {other:?}"),
        }
    }
    let mut s = base.clone();
    s.robot.load_offset = 0.25;
    assert!(matches!(
        prepare(&s, &kinds, 1, Some(1)),
        Err(StudyError::Config(c)) if c.key == "robot.load_offset" && c.value == "0.25"
    ));
    // A run too short for the matrix, refused before anything runs, with
    // the start of its last fault.
    let mut s = base.clone();
    s.trajectory.duration = 30.0;
    match prepare(&s, &kinds, 1, Some(1)) {
        Err(StudyError::Config(c)) => {
            assert_eq!(
                (c.key.as_str(), c.value.as_str()),
                ("trajectory.duration", "30")
            );
            assert!(c.allowed.starts_with("more than 34.95 s"), "{c}");
        }
        other => panic!("{other:?}"),
    }
    s.trajectory.duration = 35.0;
    prepare(&s, &kinds, 1, Some(1)).unwrap();
    // The keys it applies and the safety it sets anyway pass.
    let mut s = base;
    s.controller.safety = dualctl_sim::SafetyPreset::Robust;
    s.controller.neurons = 4;
    s.trajectory.duration = 36.0;
    prepare(&s, &kinds, 1, Some(1)).unwrap();
}
