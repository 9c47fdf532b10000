//! Fig. 5 (`dualctl compare`): one trial of the eight controllers on the
//! same robot, noise and initial estimate, and the two dual controllers
//! from a non-zero initial error. The scenario's `faults` are injected in
//! all ten runs (the same schedule for every controller).

use crate::config::{Plan, Scenario};
use crate::error::Result;
use crate::figures::fig5;
use crate::output::{write_json, write_timeseries, RobotJson};
use dualctl_core::math::Pose;
use dualctl_core::Robot;
use dualctl_sim::custom::{ControllerId, CustomControllers, TrialContext};
use dualctl_sim::{
    simulate_with, with_neurons, AnyController, ControllerKind, SimResult, TrialParams,
};
use serde::Serialize;
use std::fmt::Write as _;
use std::path::Path;

/// The initial error of the Fig. 5 a runs, `[Δx, Δy, Δφ]` (m, m, rad).
pub const DEFAULT_INITIAL_ERROR: Pose = Pose::new(0.3, 0.3, 0.3);

/// `scenario` with the robot of the Monte Carlo trial drawn from its seed
/// (`simulation.seed`, the scenario's randomisation ranges) and zero initial
/// error: the robot of Fig. 5 unless a front-end then sets the load.
pub fn trial_scenario(scenario: &Scenario) -> Result<Scenario> {
    let mut sc = scenario.clone();
    let trial = TrialParams::draw(sc.simulation.seed, &sc.ranges());
    sc.robot.load_mass = trial.load_mass;
    sc.robot.load_offset = trial.load_offset;
    sc.robot.friction = [trial.friction_r, trial.friction_l];
    sc.simulation.initial_error = [0.0; 3];
    Ok(sc)
}

/// The outcome of `compare`.
#[derive(Debug, Clone)]
pub struct Comparison {
    /// The eight runs from zero initial error.
    pub results: Runs,
    /// UT-DUA and EKF-DUA from the initial error (Fig. 5 a).
    pub path_runs: Runs,
    /// The registered controllers' runs from zero initial error, on the
    /// eight's robot, noise, reference and `ẑ₀` (none: the paper's
    /// comparison; see [`run_with`]).
    pub custom_runs: CustomRuns,
}

impl Comparison {
    /// The printed table of the eight costs.
    #[must_use]
    pub fn table_text(&self) -> String {
        let mut s = format!(
            "{:<8} {:>12} {:>14} {:>12}\n{:<8} {:>12} {:>14} {:>12}\n",
            "", "cost C", "max pose err", "max |tau|", "", "[m^2]", "[m, rad]", "[N m]"
        );
        let rows = self
            .results
            .iter()
            .map(|(k, r)| (ControllerId::from(*k), r))
            .chain(self.custom_runs.iter().map(|(k, r)| (*k, r)));
        for (k, r) in rows {
            let _ = writeln!(
                s,
                "{:<8} {:>12.5} {:>14.5} {:>12.3}{}",
                k.label(),
                r.cost,
                r.max_pose_error,
                r.max_torque,
                match r.diverged_at {
                    Some(t) => format!("  diverged at t = {t} s"),
                    None => String::new(),
                }
            );
        }
        s
    }
}

/// Runs the comparison of `plan` (its robot is the trial's) into `dir`:
/// one `timeseries-<controller>.csv` each, `fig5.{svg,png}` and `run.json`.
pub fn run(
    plan: &Plan,
    initial_error: Pose,
    scenario_file: Option<&Path>,
    dir: &Path,
) -> Result<Comparison> {
    run_with(
        plan,
        &CustomControllers::new(),
        initial_error,
        scenario_file,
        dir,
    )
}

/// [`run`] with the controllers `custom` registered (docs/own-controller.md):
/// each runs after the eight from zero initial error on the same robot,
/// noise, reference and `ẑ₀` (its [`TrialContext`] is trial 0 with the
/// scenario's seed), into `timeseries-<name>.csv`, the printed table and
/// `run.json`'s `costs`; Fig. 5 draws the paper's controllers only.
pub fn run_with(
    plan: &Plan,
    custom: &CustomControllers,
    initial_error: Pose,
    scenario_file: Option<&Path>,
    dir: &Path,
) -> Result<Comparison> {
    let mut cfg_a = plan.sim();
    cfg_a.initial_error = initial_error;
    let (results, path_runs, custom_runs) = with_neurons!(
        plan.settings.neurons,
        run_l(plan, &plan.robot, &cfg_a, dir, custom)
    )??;
    crate::output::save_figure(&fig5(&path_runs, &results), &dir.join("fig5"))?;
    let c = Comparison {
        results,
        path_runs,
        custom_runs,
    };
    write_json(
        &dir.join("run.json"),
        &compare_json(plan, initial_error, scenario_file, &c),
    )?;
    Ok(c)
}

/// Runs by controller.
pub type Runs = Vec<(ControllerKind, SimResult)>;

/// The registered controllers' runs, by controller.
pub type CustomRuns = Vec<(ControllerId, SimResult)>;

/// The eight runs from zero initial error and the two Fig. 5a runs.
fn run_l<const L: usize, const N: usize>(
    r: &Plan,
    robot: &Robot,
    cfg_a: &dualctl_sim::SimConfig,
    dir: &std::path::Path,
    custom: &CustomControllers,
) -> Result<(Runs, Runs, CustomRuns)> {
    let z0 = r.settings.prior_draw::<N>(r.sim().seed);
    // Every run gets the scenario's faults; a reset fault redraws the
    // estimate from the prior, as in `simulate`.
    let run_one = |kind: ControllerKind, cfg: &dualctl_sim::SimConfig| -> Result<SimResult> {
        let mut c = AnyController::<L, N>::build(kind, &r.settings, robot, z0)?;
        Ok(simulate_with(
            robot,
            &mut c,
            &r.trajectory,
            cfg,
            &r.faults,
            &mut |c: &mut AnyController<L, N>, rng| {
                c.reset_to_prior(&r.settings, rng);
            },
        )?)
    };
    let mut results = Vec::new();
    for kind in ControllerKind::PAPER {
        let run = run_one(kind, &r.sim())?;
        write_timeseries(
            &dir.join(format!("timeseries-{}.csv", kind.name())),
            &run.records,
        )?;
        results.push((kind, run));
    }
    let mut path_runs = Vec::new();
    for kind in [ControllerKind::UtDua, ControllerKind::EkfDua] {
        let run = run_one(kind, cfg_a)?;
        write_timeseries(
            &dir.join(format!("timeseries-{}-initial-error.csv", kind.name())),
            &run.records,
        )?;
        path_runs.push((kind, run));
    }
    let mut custom_runs = Vec::new();
    let ctx = TrialContext {
        trial: 0,
        seed: r.sim().seed,
        robot,
        nominal: &r.settings.nominal,
        settings: &r.settings,
        period: r.settings.period,
        z0: z0.as_slice(),
    };
    for (id, factory) in custom.iter() {
        let mut c = factory.build(&ctx);
        // A reset fault does not reach a custom controller (as in the
        // Monte Carlo study).
        let run = simulate_with(
            robot,
            c.as_mut(),
            &r.trajectory,
            &r.sim(),
            &r.faults,
            &mut |_, _| {},
        )?;
        write_timeseries(
            &dir.join(format!("timeseries-{}.csv", id.label())),
            &run.records,
        )?;
        custom_runs.push((id, run));
    }
    Ok((results, path_runs, custom_runs))
}

#[derive(Serialize)]
struct CostJson<'a> {
    controller: &'static str,
    #[serde(flatten)]
    outcome: &'a SimResult,
}

#[derive(Serialize)]
struct InitialErrorRunJson {
    controller: &'static str,
    cost: f64,
    diverged: bool,
}

#[derive(Serialize)]
struct CompareJson<'a> {
    dualctl_version: &'static str,
    command: &'static str,
    seed: u64,
    scenario: Option<String>,
    trajectory: dualctl_sim::TrajectoryKind,
    period: f64,
    neurons: usize,
    noise_std: f64,
    noise_mode: dualctl_sim::NoiseMode,
    robot: RobotJson,
    faults: Vec<String>,
    costs: Vec<CostJson<'a>>,
    initial_error: [f64; 3],
    initial_error_runs: Vec<InitialErrorRunJson>,
}

fn compare_json<'a>(
    plan: &Plan,
    initial_error: Pose,
    scenario_file: Option<&Path>,
    c: &'a Comparison,
) -> CompareJson<'a> {
    CompareJson {
        dualctl_version: env!("CARGO_PKG_VERSION"),
        command: "compare",
        seed: plan.sim().seed,
        scenario: scenario_file.map(|p| p.display().to_string()),
        trajectory: plan.scenario.trajectory.kind,
        period: plan.sim().period,
        neurons: plan.settings.neurons,
        noise_std: plan.sim().noise_std,
        noise_mode: plan.sim().noise_mode,
        robot: (&plan.robot).into(),
        faults: plan.scenario.faults.clone(),
        costs: c
            .results
            .iter()
            .map(|(k, r)| CostJson {
                controller: k.label(),
                outcome: r,
            })
            .chain(c.custom_runs.iter().map(|(k, r)| CostJson {
                controller: k.label(),
                outcome: r,
            }))
            .collect(),
        initial_error: [initial_error[0], initial_error[1], initial_error[2]],
        initial_error_runs: c
            .path_runs
            .iter()
            .map(|(k, r)| InitialErrorRunJson {
                controller: k.label(),
                cost: r.cost,
                diverged: r.diverged,
            })
            .collect(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::analysis::{fig5_claims, Verdict};
    use crate::config::Scenario;

    fn comparison() -> Comparison {
        let plan = trial_scenario(&Scenario::default())
            .unwrap()
            .build()
            .unwrap();
        let dir = tempfile::tempdir().unwrap();
        run(&plan, DEFAULT_INITIAL_ERROR, None, dir.path()).unwrap()
    }

    /// Issue 14, item 8: Fig. 5's labels render their subscripts (no
    /// literal `_`), and NTNA and PTNA are drawn.
    #[test]
    fn fig5_labels_have_no_underscores_and_show_the_references() {
        let c = comparison();
        let labels = crate::figures::figure_labels(&fig5(&c.path_runs, &c.results));
        assert!(labels.len() > 20, "{labels:?}");
        for l in &labels {
            assert!(!l.contains('_'), "literal underscore in {l:?}");
        }
        for name in ["NTNA", "PTNA"] {
            assert!(
                labels.iter().any(|l| l == name),
                "{name} not drawn: {labels:?}"
            );
        }
    }

    /// Issue 14, item 13: each Fig. 5 claim's verdict is what the runs say,
    /// recomputed here from the results.
    #[test]
    fn fig5_verdicts_follow_the_runs() {
        let c = comparison();
        let claims = fig5_claims(&c.results);
        assert_eq!(claims.len(), 10, "five claims per scheme");
        let get = |k: ControllerKind| &c.results.iter().find(|(kk, _)| *kk == k).unwrap().1;
        for (i, [h, ca, d]) in [
            [
                ControllerKind::UtHce,
                ControllerKind::UtCau,
                ControllerKind::UtDua,
            ],
            [
                ControllerKind::EkfHce,
                ControllerKind::EkfCau,
                ControllerKind::EkfDua,
            ],
        ]
        .into_iter()
        .enumerate()
        {
            let (h, ca, d) = (get(h), get(ca), get(d));
            let torque = h.max_torque > ca.max_torque && h.max_torque > d.max_torque;
            let error = h.max_pose_error > ca.max_pose_error && h.max_pose_error > d.max_pose_error;
            let want = |b: bool| if b { Verdict::Holds } else { Verdict::Fails };
            assert_eq!(
                claims[5 * i].verdict,
                want(torque),
                "{}",
                claims[5 * i].claim
            );
            assert_eq!(
                claims[5 * i + 1].verdict,
                want(error),
                "{}",
                claims[5 * i + 1].claim
            );
        }
    }
}
