//! Running a custom Monte Carlo study from Rust: a lighter robot family,
//! the figure-eight, 40 trials, both dual schemes and PTNA, with the
//! statistics of `dualctl-stats`.
//!
//! `cargo run -p dualctl-sim --example custom_study`

use dualctl_sim::montecarlo::MonteCarlo;
use dualctl_sim::{
    ControllerKind, ControllerSettings, SimConfig, Trajectory, TrajectoryKind, TrialRanges,
};

fn main() {
    let study = MonteCarlo {
        trials: 40,
        seed: 7,
        trajectory: Trajectory::builtin(TrajectoryKind::FigureEight),
        settings: ControllerSettings::default(),
        sim: SimConfig::default(),
        ranges: TrialRanges {
            load_mass: [0.0, 3.0],
            load_offset: [-0.2, 0.2],
            friction: [0.05, 0.3],
        },
        faults: Vec::new(),
        baselines: Vec::new(),
        custom: Default::default(),
    };
    let mut costs: Vec<Vec<f64>> = vec![Vec::new(); 3];
    let kinds = [
        ControllerKind::EkfDua,
        ControllerKind::UtDua,
        ControllerKind::Ptna,
    ];
    for t in 0..study.trials {
        for row in study.run_trial(t).expect("valid study") {
            if let Some(i) = kinds.iter().position(|k| *k == row.controller) {
                costs[i].push(row.cost);
            }
        }
    }
    for (k, c) in kinds.iter().zip(&costs) {
        let d = dualctl_stats::describe(c).expect("enough trials");
        println!(
            "{k}: median {:.4}, mean {:.4}, sd {:.4} over {} trials",
            d.median, d.mean, d.sd, d.n
        );
    }
    let logs: Vec<Vec<f64>> = costs[..2]
        .iter()
        .map(|c| c.iter().map(|x| x.ln()).collect())
        .collect();
    let t = dualctl_stats::welch_t(&logs[0], &logs[1]).expect("two groups");
    println!(
        "Welch t on ln C, EKF-DUA vs UT-DUA: t = {:.3}, df = {:.1}, p = {:.3e}",
        t.statistic, t.df, t.p
    );
}
