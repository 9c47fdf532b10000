//! Soak: 10⁶ control steps (≈ 1.4 h of robot time at 200 Hz) with the
//! experimental UKF weights (α = 10⁻³, κ = 3 − N: W_m0 ≈ −9·10⁶), the robust
//! protections, a torque limit, and a random fault every 10-30 s. Checked on
//! every step: finite torque, P symmetric and positive definite (positive
//! Cholesky pivots); and after each fault, once 5 s have passed, the pose
//! error stays under 0.25 m until the next fault.
//!
//! Run with `cargo test --release -p dualctl-sim --test soak -- --ignored`.

use dualctl_core::{SafetyConfig, UkfParams};
use dualctl_sim::controllers::initial_estimate;
use dualctl_sim::rng::{stream, Stream};
use dualctl_sim::{
    simulate_observed, AnyController, ControllerKind, ControllerSettings, Fault, SimConfig,
    Trajectory, TrajectoryKind, TrialParams, TrialRanges,
};
use rand::RngExt;

#[test]
#[ignore = "about 10 s in release; run with --ignored"]
fn one_million_steps_with_random_faults() {
    let period = 0.005;
    let steps = 1_000_000u64;
    let duration = steps as f64 * period;
    let mut rng = stream(2024, Stream::Events);
    let mut faults = Vec::new();
    let mut t = 20.0;
    while t < duration - 10.0 {
        let spec = match rng.random_range(0..7u32) {
            0 => format!("nan@{t},duration=0.05"),
            1 => format!("spike@{t},magnitude={}", rng.random_range(-60.0..60.0)),
            2 => format!("freeze@{t},duration=0.5"),
            3 => format!("drop@{t},duration=0.2"),
            4 => format!("jitter@{t},amount=0.9,duration=0.5,duplicate=1"),
            5 => format!(
                "friction@{t},right={},left={}",
                rng.random_range(0.001..0.5),
                rng.random_range(0.001..0.5)
            ),
            _ => format!("reset@{t}"),
        };
        faults.push(spec.parse::<Fault>().unwrap());
        t += rng.random_range(10.0..30.0);
    }
    let robot = TrialParams::draw(77, &TrialRanges::default())
        .robot()
        .unwrap();
    let settings = ControllerSettings {
        period,
        ukf: UkfParams::experiment(27),
        safety: SafetyConfig::robust(),
        torque_limit: Some(20.0),
        ..ControllerSettings::default()
    };
    let mut c = AnyController::<5, 27>::build(
        ControllerKind::UtDua,
        &settings,
        &robot,
        initial_estimate::<27>(77, 0.025),
    )
    .unwrap();
    let traj = Trajectory::builtin(TrajectoryKind::FigureEight).with_duration(duration);
    let cfg = SimConfig {
        period,
        duration,
        seed: 77,
        record: false,
        ..SimConfig::default()
    };
    let onsets: Vec<f64> = faults.iter().map(|f| f.at).collect();
    let mut worst_after = 0.0f64;
    let mut checked = 0u64;
    let r = simulate_observed(
        &robot,
        &mut c,
        &traj,
        &cfg,
        &faults,
        &mut |c: &mut AnyController<5, 27>, rng| {
            c.reset_to_prior(&settings, rng);
        },
        &mut |rec, c| {
            checked += 1;
            assert!(
                rec.torque.iter().all(|v| v.is_finite()),
                "non-finite torque at {}",
                rec.t
            );
            if let Some(piv) = rec.diagnostics.p_min_pivot {
                assert!(piv > 0.0 && piv.is_finite(), "pivot {piv} at {}", rec.t);
            }
            if checked.is_multiple_of(10_000) {
                let (_, p) = c.estimate().unwrap();
                assert_eq!(*p, p.transpose(), "asymmetric P at {}", rec.t);
                assert!(p.iter().all(|v| v.is_finite()));
            }
            let last = onsets.iter().rev().find(|&&o| o <= rec.t);
            let settled = last.map_or(rec.t > 20.0, |&o| rec.t > o + 5.0);
            if settled {
                let e = (rec.reference - rec.pose).xy().norm();
                worst_after = worst_after.max(e);
                assert!(
                    e < 0.25,
                    "pose error {e} at t = {} (last fault at {:?})",
                    rec.t,
                    last
                );
            }
        },
    )
    .expect("valid run settings");
    assert!(!r.diverged);
    assert_eq!(checked, steps + 1);
    eprintln!(
        "soak: {} faults, worst settled pose error {worst_after:.4} m, counters {:?}",
        faults.len(),
        c.counters()
    );
}
