use super::*;
use crate::config::Scenario;
use std::sync::atomic::AtomicBool;

fn plan(trials: u64, duration: f64) -> Plan {
    Scenario::default()
        .with_values([
            ("montecarlo.trials", toml::Value::Integer(trials as i64)),
            ("trajectory.duration", toml::Value::Float(duration)),
        ])
        .unwrap()
        .build()
        .unwrap()
}

fn sample(k: usize, torque: [f64; 2], cautious: [f64; 2], hce: [f64; 2]) -> ProbingSample {
    ProbingSample {
        t: k as f64,
        torque: dualctl_core::math::Wheels::new(torque[0], torque[1]),
        cautious: dualctl_core::math::Wheels::new(cautious[0], cautious[1]),
        hce: dualctl_core::math::Wheels::new(hce[0], hce[1]),
    }
}

/// The time by which a share of the probing energy is spent is the first
/// instant at which the running sum reaches it.
#[test]
fn energy_is_spent_by_the_first_instant_reaching_the_share() {
    let e = [0.0, 1.0, 1.0, 2.0];
    assert_eq!(spent_by(&e, 0.5, 0.1), Some(0.2));
    assert_eq!(spent_by(&e, 0.9, 0.1), Some(0.30000000000000004));
    assert_eq!(spent_by(&e, 0.25, 0.1), Some(0.1));
    assert_eq!(spent_by(&[0.0, 0.0], 0.5, 0.1), None);
}

/// The measures of a run are the RMS of its probing, caution and torque,
/// over the run and over each bin, by hand.
#[test]
fn a_runs_measures_are_its_rms_by_hand() {
    // T = 0.5 s, bins of 1 s over 1.5 s: instants 0, 1 in bin 0, 2, 3 in bin 1.
    let s = [
        sample(0, [3.0, 0.0], [0.0, 0.0], [0.0, 0.0]), // p 3, c 0, |tau| 3
        sample(1, [1.0, 1.0], [1.0, 0.0], [1.0, 2.0]), // p 1, c 2
        sample(2, [0.0, 0.0], [0.0, 0.0], [0.0, 0.0]), // all 0
        sample(3, [0.0, 4.0], [0.0, 0.0], [3.0, 0.0]), // p 4, c 3, |tau| 4
    ];
    let m = measure(
        9,
        ControllerKind::UtDua,
        &s,
        0.5,
        1.0,
        1.5,
        (2.0, false),
        (3.0, false),
    );
    assert_eq!(m.probing_rms, (26.0_f64 / 4.0).sqrt());
    assert_eq!(m.caution_rms, (13.0_f64 / 4.0).sqrt());
    assert_eq!(m.torque_rms, (9.0_f64 + 2.0 + 16.0).sqrt() / 2.0);
    assert_eq!(m.bins.len(), 2);
    assert_eq!(m.bins[0].0, (10.0_f64 / 2.0).sqrt());
    assert_eq!(m.bins[1], (8.0_f64.sqrt(), 4.5_f64.sqrt(), 8.0_f64.sqrt()));
    // Energies 9, 1, 0, 16 of 26: half by instant 3 (1.5 s), 9/26 at 0.
    assert_eq!(m.probing_half, Some(1.5));
    assert_eq!(m.probing_ninety, Some(1.5));
}

/// The probed runs are the Monte Carlo's: each dual and cautious cost is
/// the `costs.csv` row's, bit for bit, and the study does not depend on the
/// thread count.
#[test]
fn the_probed_runs_are_the_monte_carlo_runs_whatever_the_threads() {
    let p = plan(4, 4.0);
    let rows = crate::montecarlo::run_rows(&p, Some(2), &AtomicBool::new(false), &|_, _| {})
        .unwrap()
        .unwrap();
    let one = prepare(&p, 0.5, Some(1)).unwrap().run(&|_, _| {}).unwrap();
    let two = prepare(&p, 0.5, Some(2)).unwrap().run(&|_, _| {}).unwrap();
    assert_eq!(one.per_trial, two.per_trial);
    assert_eq!(one.per_trial.len(), 8);
    for t in &one.per_trial {
        let cost = |k: ControllerKind| {
            rows.iter()
                .find(|r| r.trial == t.trial && r.controller == k)
                .unwrap()
                .cost
        };
        let cau = PROBED.iter().find(|(d, _)| *d == t.controller).unwrap().1;
        assert_eq!(t.cost.to_bits(), cost(t.controller).to_bits());
        assert_eq!(t.cost_cautious.to_bits(), cost(cau).to_bits());
        assert!(
            t.probing_rms > 0.0 && t.probing_rms < t.caution_rms,
            "{t:?}"
        );
    }
    // 4 s in bins of 0.5 s: 8 bins per controller, each over the 4 trials.
    assert_eq!(one.bins.len(), 16);
    assert!(one.bins.iter().all(|b| b.runs == 4));
    assert_eq!(one.bins[7].t_end, 4.0);
    let s = &one.summaries[0];
    assert_eq!(s.controller, ControllerKind::EkfDua);
    assert_eq!(s.runs + s.diverged, 4);
    assert!(s.pairs <= 4 && s.dual_wins <= s.pairs);
}

/// A bin that is not a positive number of seconds within the run is refused
/// by name, whatever it is.
#[test]
fn a_bad_bin_is_refused_by_name() {
    let p = plan(2, 4.0);
    for bad in [
        f64::NAN,
        f64::INFINITY,
        f64::NEG_INFINITY,
        0.0,
        -1.0,
        4.5,
        1e300,
    ] {
        match prepare(&p, bad, None) {
            Err(StudyError::Config(c)) => {
                assert_eq!(c.key, "bin", "{bad}");
                assert!(c.allowed.contains("4 s"), "{}", c.allowed);
            }
            other => panic!("bin {bad}: {other:?}"),
        }
    }
    assert!(prepare(&p, 4.0, None).is_ok());
}

/// The files: the headers, one line per bin and per trial, and the JSON's
/// summaries.
#[test]
fn the_files_hold_the_bins_and_trials() {
    let dir = tempfile::tempdir().unwrap();
    let p = plan(2, 3.0);
    let r = prepare(&p, 1.0, Some(1)).unwrap().run(&|_, _| {}).unwrap();
    r.write(dir.path()).unwrap();
    let bins = std::fs::read_to_string(dir.path().join("probing.csv")).unwrap();
    assert_eq!(bins.lines().next().unwrap(), BINS_HEADER.join(","));
    assert_eq!(bins.lines().count(), 1 + 6);
    let trials = std::fs::read_to_string(dir.path().join("probing-trials.csv")).unwrap();
    assert_eq!(trials.lines().next().unwrap(), TRIALS_HEADER.join(","));
    assert_eq!(trials.lines().count(), 1 + 4);
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.path().join("probing.json")).unwrap())
            .unwrap();
    assert_eq!(json["summaries"].as_array().unwrap().len(), 2);
    assert_eq!(json["summaries"][1]["controller"], "UT-DUA");
    assert_eq!(json["summaries"][1]["cautious"], "UT-CAU");
    for f in ["probing.md", "probing.svg", "probing.png"] {
        assert!(dir.path().join(f).exists(), "{f}");
    }
}

/// A scenario's baselines are refused by name, not dropped; its faults are
/// honoured (a reset redraws the estimate, as in the Monte Carlo).
#[test]
fn baselines_are_refused_and_faults_honoured() {
    let with = |k: &str, v: toml::Value| {
        Scenario::default()
            .with_values([
                ("montecarlo.trials", toml::Value::Integer(2)),
                ("trajectory.duration", toml::Value::Float(3.0)),
                (k, v),
            ])
            .unwrap()
            .build()
            .unwrap()
    };
    let p = with(
        "montecarlo.baselines",
        toml::Value::Array(vec![toml::Value::String("pi".into())]),
    );
    match prepare(&p, 1.0, None) {
        Err(StudyError::Config(c)) => {
            assert_eq!(c.key, "montecarlo.baselines");
            assert_eq!(c.value, "[pi]");
        }
        other => panic!("{other:?}"),
    }
    let p = with(
        "faults",
        toml::Value::Array(vec![toml::Value::String("reset@1".into())]),
    );
    let rows = crate::montecarlo::run_rows(&p, Some(1), &AtomicBool::new(false), &|_, _| {})
        .unwrap()
        .unwrap();
    let r = prepare(&p, 1.0, Some(1)).unwrap().run(&|_, _| {}).unwrap();
    let plain = prepare(&plan(2, 3.0), 1.0, Some(1))
        .unwrap()
        .run(&|_, _| {})
        .unwrap();
    for (t, q) in r.per_trial.iter().zip(&plain.per_trial) {
        let row = rows
            .iter()
            .find(|r| r.trial == t.trial && r.controller == t.controller)
            .unwrap();
        assert_eq!(t.cost.to_bits(), row.cost.to_bits());
        assert_ne!(t.cost, q.cost, "the reset changed the run");
    }
}
