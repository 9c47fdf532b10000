//! The cost of the `robust` protections with no fault (issue 13, item 15):
//! a Monte Carlo of the six adaptive controllers under
//! [`SafetyConfig::paper`] and [`SafetyConfig::robust`] on the same trials
//! (Section IV-A: random load and friction, one noise sequence and one `ẑ₀`
//! per trial, the demanding trajectory, [`TrialSetup`]), reporting per
//! controller the median cost of each, their ratio, the gate's false-alarm
//! rate (`alarm %`: rejected samples per gate-armed sample; the gate's
//! nominal rate is 0.1 %, χ²₂ at 99.9 %), the rate of moderate exceedances
//! learned from with a clipped innovation (`clip %`), the steps with a
//! suspect gain estimate (`gsusp`) and the diverged runs (paper/robust).
//!
//! Measured (seed 0, 100 trials): ratios 0.71 (EKF-HCE) to 1.06 (UT-DUA),
//! rejections 0–0.01 %, exceedances 0.2–0.5 %, no divergence.
//!
//! ```text
//! cargo run -p dualctl-sim --example robust_overhead [TRIALS] [SEED]
//! ```
//! (defaults: 100 trials, seed 0). The fast check of the same property is
//! the test `robust_costs_at_most_the_paper_setting_with_no_fault` in
//! `crates/sim/tests/reliability.rs`.

use dualctl_core::{SafetyConfig, UpdateStatus};
use dualctl_sim::{
    simulate_observed, AnyController, ControllerKind, ControllerSettings, SimConfig, Trajectory,
    TrajectoryKind, TrialRanges, TrialSetup,
};

/// One controller's runs under one safety setting.
#[derive(Default)]
struct Tally {
    costs: Vec<f64>,
    gated: u64,
    clipped: u64,
    armed: u64,
    diverged: u64,
    gain_suspect: u64,
}

fn median(v: &mut [f64]) -> f64 {
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    }
}

fn tally(kind: ControllerKind, safety: SafetyConfig, seed: u64, trials: u64) -> Tally {
    let settings = ControllerSettings {
        safety,
        ..ControllerSettings::default()
    };
    let traj = Trajectory::builtin(TrajectoryKind::Demanding);
    let mut t = Tally::default();
    for i in 0..trials {
        let setup = TrialSetup::<27>::new(
            seed,
            i,
            &TrialRanges::default(),
            &settings,
            &traj,
            &SimConfig::default(),
        )
        .expect("valid trial");
        let mut c = AnyController::<5, 27>::build(kind, &settings, &setup.robot, setup.z0)
            .expect("valid controller");
        let (mut gated, mut armed, mut clipped) = (0, 0, 0);
        let r = simulate_observed(
            &setup.robot,
            &mut c,
            &traj,
            &setup.sim,
            &[],
            &mut |_, _| {},
            &mut |rec, _| {
                let d = &rec.diagnostics;
                if d.nis_gate.is_some() {
                    armed += 1;
                    gated += u64::from(d.update == UpdateStatus::SkippedGated);
                    clipped += u64::from(d.update == UpdateStatus::Clipped);
                }
            },
        )
        .expect("valid run");
        t.costs.push(r.cost);
        t.gated += gated;
        t.clipped += clipped;
        t.armed += armed;
        t.diverged += u64::from(r.diverged);
        t.gain_suspect += c.counters().gain_suspect;
    }
    t
}

fn main() {
    let mut args = std::env::args().skip(1);
    let trials: u64 = args.next().and_then(|a| a.parse().ok()).unwrap_or(100);
    let seed: u64 = args.next().and_then(|a| a.parse().ok()).unwrap_or(0);
    println!("{trials} trials, seed {seed}, no fault, demanding trajectory, T = 0.05 s");
    println!(
        "{:<8} {:>10} {:>10} {:>6} {:>7} {:>8} {:>8} {:>7} {:>7} {:>5}",
        "", "paper", "robust", "ratio", "gated", "armed", "alarm %", "clip %", "gsusp", "div"
    );
    let mut robust = SafetyConfig::robust();
    if std::env::var("NOFLOOR").is_ok() {
        robust.gain_floor = None;
    }
    for kind in ControllerKind::ADAPTIVE {
        let mut p = tally(kind, SafetyConfig::paper(), seed, trials);
        let mut r = tally(kind, robust, seed, trials);
        let (mp, mr) = (median(&mut p.costs), median(&mut r.costs));
        println!(
            "{:<8} {:>10.6} {:>10.6} {:>6.3} {:>7} {:>8} {:>8.4} {:>7.3} {:>7} {:>2}/{:<2}",
            kind.label(),
            mp,
            mr,
            mr / mp,
            r.gated,
            r.armed,
            100.0 * r.gated as f64 / r.armed.max(1) as f64,
            100.0 * r.clipped as f64 / r.armed.max(1) as f64,
            r.gain_suspect,
            p.diverged,
            r.diverged,
        );
    }
}
