//! A quick probe of the fault bench's plant-change cells (`dualctl
//! faultbench`, issue 13) from the library: for each adaptive controller and
//! seeds `0..SEEDS` (the robot of Monte Carlo trial `s`, `ẑ₀` and noise of
//! seed `s`, the demanding trajectory, `T = 50 ms`), the runs of one case
//! under [`SafetyConfig::robust`] that diverge, and the clipped updates and
//! gate reopenings (a plant change's trace) from 25 s on.
//!
//! ```text
//! cargo run --release -p dualctl-sim --example fault_probe -- CASE [SEEDS]
//! ```
//! `CASE`: `none`, `friction` (× 4 at 25 s), `friction10`, `payload`
//! (+10 kg at 25 s), `payload100`, `storm` (the bench's moderate storm),
//! `storm-A+B` (the storm without components `A` and `B`: `spike`, `drop`,
//! `jitter`, `payload`, `friction`, `freeze`, `clock`, `reset`).
//! `PAPER=1` runs under [`SafetyConfig::paper`]; `ONLY=ekf-cau,ut-dua`
//! restricts the controllers; `TIMING_TOL=0.2` sets the controllers'
//! `timing_tolerance`.

use dualctl_core::{ReferenceTrajectory, SafetyConfig};
use dualctl_sim::{
    simulate_with, AnyController, ControllerKind, ControllerSettings, Fault, SimConfig, Trajectory,
    TrajectoryKind, TrialParams, TrialRanges,
};

fn specs(case: &str, fr: [f64; 2]) -> Vec<String> {
    let t = 25.0;
    match case {
        "none" => vec![],
        "friction" => vec![format!(
            "friction@{t},right={},left={}",
            4.0 * fr[0],
            4.0 * fr[1]
        )],
        "friction10" => vec![format!(
            "friction@{t},right={},left={}",
            10.0 * fr[0],
            10.0 * fr[1]
        )],
        "payload" => vec![format!("payload@{t},mass=10")],
        "freeze" => vec![format!("freeze@{t},duration=2")],
        "payload100" => vec![format!("payload@{t},mass=100")],
        "storm" => storm(t, fr, &[]),
        c if c.starts_with("storm-") => {
            // `storm-A+B`: the storm without components A and B.
            let without: Vec<&str> = c["storm-".len()..].split('+').collect();
            storm(t, fr, &without)
        }
        other => panic!("unknown case {other}"),
    }
}

/// The bench's moderate storm (`crates/study/src/faultbench/mod.rs`, `case`)
/// from `t`, without the components named in `without` (`spike`, `drop`,
/// `jitter`, `payload`, `friction`, `freeze`, `clock`, `reset`).
fn storm(t: f64, fr: [f64; 2], without: &[&str]) -> Vec<String> {
    let on = |c: &str| !without.contains(&c);
    let mut s = Vec::new();
    if on("spike") {
        s.push(format!("spike@{t},magnitude=40"));
    }
    if on("drop") {
        // As the bench: sample k of the 10 s is dropped when k mod 5 = 4.
        s.extend((0..200u32).filter(|k| k % 5 >= 4).map(|k| {
            let at = t + f64::from(k) * 0.05;
            format!("drop@{at}")
        }));
    }
    if on("jitter") {
        s.push(format!("jitter@{t},amount=0.6,duration=10"));
    }
    if on("payload") {
        s.push(format!("payload@{},mass=10", t + 2.0));
    }
    if on("friction") {
        s.push(format!(
            "friction@{},right={},left={}",
            t + 2.0,
            4.0 * fr[0],
            4.0 * fr[1]
        ));
    }
    if on("freeze") {
        s.push(format!("freeze@{},duration=2", t + 4.0));
    }
    if on("clock") {
        s.push(format!("clock@{},offset=10", t + 6.0));
    }
    if on("reset") {
        s.push(format!("reset@{}", t + 8.0));
    }
    s
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let case = args.get(1).map_or("friction", String::as_str);
    let seeds: u64 = args.get(2).map_or(20, |s| s.parse().expect("SEEDS"));
    let mut safety = if std::env::var("PAPER").is_ok() {
        SafetyConfig::paper()
    } else {
        SafetyConfig::robust()
    };
    let env = |k: &str| std::env::var(k).ok().map(|v| v.parse::<f64>().expect(k));
    for (k, field) in [
        ("REOPEN_INFLATION", &mut safety.reopen_inflation),
        ("MAX_WHEEL_SPEED", &mut safety.max_wheel_speed),
        ("P_CEILING", &mut safety.p_ceiling),
        ("P_FLOOR", &mut safety.p_floor),
    ] {
        if let Some(v) = env(k) {
            *field = v;
        }
    }
    for (k, field) in [
        ("REOPEN_AFTER", &mut safety.gate_reopen_after),
        ("FREEZE", &mut safety.freeze_samples),
    ] {
        if let Some(v) = env(k) {
            *field = v as u32;
        }
    }
    // A positive value sets the guard, 0 turns it off.
    for (k, field) in [
        ("GAIN_FLOOR", &mut safety.gain_floor),
        ("POSE_JUMP", &mut safety.pose_jump_margin),
    ] {
        if let Some(v) = env(k) {
            *field = (v > 0.0).then_some(v);
        }
    }
    if let Some(v) = env("NIS_GATE") {
        safety.nis_gate = Some(v);
    }
    let settings = ControllerSettings {
        safety,
        ..ControllerSettings::default()
    };
    let traj = Trajectory::builtin(TrajectoryKind::Demanding);
    println!("case {case}, {seeds} seeds: diverged seeds; clipped / reopened after 25 s (sum)");
    let only = std::env::var("ONLY").ok();
    for kind in ControllerKind::ADAPTIVE {
        if let Some(o) = &only {
            if !o.split(',').any(|n| n == kind.name()) {
                continue;
            }
        }
        let mut diverged = Vec::new();
        let (mut clipped, mut reopened, mut cost) = (0u64, 0u64, Vec::new());
        for seed in 0..seeds {
            let p = TrialParams::draw(seed, &TrialRanges::default());
            let robot = p.robot().expect("robot");
            let faults: Vec<Fault> = specs(case, [p.friction_r, p.friction_l])
                .iter()
                .map(|f| f.parse().expect("fault"))
                .collect();
            let z0 = settings.prior_draw::<27>(seed);
            let mut c = AnyController::<5, 27>::build(kind, &settings, &robot, z0).expect("ctl");
            if let Some(v) = env("TIMING_TOL") {
                match &mut c {
                    AnyController::Ekf(t) => t.timing_tolerance = v,
                    AnyController::Ut(t) => t.timing_tolerance = v,
                    AnyController::ComputedTorque(_)
                    | AnyController::Pi(_)
                    | AnyController::CeRls(_) => {}
                }
            }
            let cfg = SimConfig {
                seed,
                duration: traj.duration(),
                ..SimConfig::default()
            };
            let r = simulate_with(&robot, &mut c, &traj, &cfg, &faults, &mut |c, rng| {
                c.reset_to_prior(&settings, rng);
            })
            .expect("run");
            if let Ok(tr) = std::env::var("TRACE") {
                let v: Vec<&str> = tr.split(',').collect();
                let (from, to): (f64, f64) = (v[2].parse().unwrap(), v[3].parse().unwrap());
                if v[0] == kind.name() && v[1].parse::<u64>().unwrap() == seed {
                    for x in r.records.iter().filter(|x| x.t >= from && x.t <= to) {
                        let d = &x.diagnostics;
                        println!(
                            "{:.2} nu {:8.3} {:8.3} tau {:9.3} {:9.3} {:?} nis {:?} trP {:.4} gs {} cond {:.1}",
                            x.t, x.nu_meas[0], x.nu_meas[1], x.torque[0], x.torque[1],
                            d.update, d.nis.map(|v| v as f32), d.trace_p.unwrap_or(f64::NAN), d.gain_suspect, d.gain_condition.unwrap_or(f64::NAN)
                        );
                    }
                }
            }
            if r.diverged {
                diverged.push(seed);
            } else {
                cost.push(r.cost);
            }
            let late = r.records.iter().filter(|x| x.t >= 25.0);
            for x in late {
                clipped += u64::from(x.diagnostics.update == dualctl_core::UpdateStatus::Clipped);
                reopened +=
                    u64::from(x.diagnostics.update == dualctl_core::UpdateStatus::GateReopened);
            }
        }
        cost.sort_by(f64::total_cmp);
        let med = cost.get(cost.len() / 2).copied().unwrap_or(f64::NAN);
        println!(
            "{:8} diverged {:2} {:?}  clipped {clipped:5} reopened {reopened:4} median C {med:.4}",
            kind.name(),
            diverged.len(),
            diverged
        );
    }
}
