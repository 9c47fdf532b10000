//! One run of one controller (`dualctl simulate`): `timeseries.csv`,
//! `run.json` and the trajectory, error and estimator-health figures.

use crate::config::Plan;
use crate::error::Result;
use crate::figures::{errors_figure, health_figure, trajectory_figure, HealthLimits};
use crate::output::{write_json, RobotJson, TimeseriesFile};
use dualctl_core::Robot;
use dualctl_sim::run::simulate_until;
use dualctl_sim::{
    simulate_with, with_neurons, AnyController, ControllerKind, Fault, SimResult, StepRecord,
};
use serde::Serialize;
use std::path::Path;

/// Checks that `kind` can be built from `plan` (before any output is written).
pub fn check(plan: &Plan, kind: ControllerKind) -> Result<()> {
    with_neurons!(plan.settings.neurons, check_l(plan, kind))??;
    Ok(())
}

fn check_l<const L: usize, const N: usize>(plan: &Plan, kind: ControllerKind) -> Result<()> {
    let z0 = plan.settings.prior_draw::<N>(plan.sim().seed);
    AnyController::<L, N>::build(kind, &plan.settings, &plan.robot, z0)?;
    Ok(())
}

/// Runs `kind` on the plan's robot and trajectory with `faults` (a `reset`
/// fault redraws `ẑ` from the prior and sets `P = P₀`).
pub fn run(plan: &Plan, kind: ControllerKind, faults: &[Fault]) -> Result<SimResult> {
    with_neurons!(plan.settings.neurons, run_l(plan, kind, faults))?
}

fn run_l<const L: usize, const N: usize>(
    plan: &Plan,
    kind: ControllerKind,
    faults: &[Fault],
) -> Result<SimResult> {
    let z0 = plan.settings.prior_draw::<N>(plan.sim().seed);
    let mut controller = AnyController::<L, N>::build(kind, &plan.settings, &plan.robot, z0)?;
    Ok(simulate_with(
        &plan.robot,
        &mut controller,
        &plan.trajectory,
        &plan.sim(),
        faults,
        &mut |c: &mut AnyController<L, N>, rng| {
            c.reset_to_prior(&plan.settings, rng);
        },
    )?)
}

/// The most step records a streamed run ([`run_into`]) keeps for its
/// figures: every `⌈(k_end + 1) / FIGURE_RECORDS⌉`-th record and the last
/// one (all of them for a run of at most this many instants).
pub const FIGURE_RECORDS: usize = 20_001;

/// The step records a streamed run keeps for its figures
/// ([`FIGURE_RECORDS`]): every `stride`-th and the last. `dualctl
/// simulate` ([`run_into`]) and Python's `simulate` keep the same ones, so
/// their figures are the same.
#[derive(Debug, Clone)]
pub struct FigureRecords {
    stride: usize,
    k: usize,
    kept: Vec<StepRecord>,
    last: Option<StepRecord>,
}

impl FigureRecords {
    /// For a run of `steps` steps (`steps + 1` instants).
    #[must_use]
    pub fn new(steps: usize) -> Self {
        Self {
            stride: (steps + 1).div_ceil(FIGURE_RECORDS).max(1),
            k: 0,
            kept: Vec::with_capacity((steps + 1).min(FIGURE_RECORDS) + 1),
            last: None,
        }
    }

    /// The next instant's record.
    pub fn push(&mut self, r: &StepRecord) {
        if self.k.is_multiple_of(self.stride) {
            self.kept.push(*r);
        }
        self.last = Some(*r);
        self.k += 1;
    }

    /// The kept records, the last instant's included.
    #[must_use]
    pub fn finish(mut self) -> Vec<StepRecord> {
        if let Some(l) = self.last {
            if self.kept.last().map(|r| r.t) != Some(l.t) {
                self.kept.push(l);
            }
        }
        self.kept
    }
}

/// The figures of one run, by the stem of their files: `trajectory`,
/// `errors` and `health` ([`run_figure`]).
pub const RUN_FIGURES: [&str; 3] = ["trajectory", "errors", "health"];

/// Figure `name` (one of [`RUN_FIGURES`]) of a run of `kind` on `plan`
/// with `faults`, from its kept records ([`FigureRecords`]) and its
/// divergence time; `None` for another name. What `dualctl simulate`
/// writes as `name.svg` and `name.png`.
#[must_use]
pub fn run_figure(
    name: &str,
    plan: &Plan,
    kind: ControllerKind,
    faults: &[Fault],
    records: &[StepRecord],
    diverged_at: Option<f64>,
) -> Option<dualctl_plot::Figure> {
    let label = kind.label();
    let title = match diverged_at {
        Some(t) => format!("{label} (diverged at t = {t} s)"),
        None => label.to_string(),
    };
    Some(match name {
        "trajectory" => trajectory_figure(&title, records),
        "errors" => errors_figure(&title, records, faults),
        "health" => {
            let w = plan.settings.safety.max_wheel_speed;
            health_figure(
                &title,
                records,
                faults,
                HealthLimits {
                    torque: plan.settings.torque_limit,
                    wheel_speed: w.is_finite().then_some(w),
                },
            )
        }
        _ => return None,
    })
}

/// Runs `kind` like [`run`] and writes every output of a run into `dir`
/// (`timeseries.csv`, the `trajectory`, `errors` and `health` figures
/// and `run.json`), streaming `timeseries.csv` row by row
/// ([`run_streamed`]): memory does not grow with the number of steps. The
/// returned result's `records` are those kept for the figures
/// ([`FIGURE_RECORDS`]); the cost, maxima and step count are the whole
/// run's, and so is [`Simulated::max_wheel_torque`].
pub fn run_into(
    dir: &Path,
    plan: &Plan,
    scenario_file: Option<&Path>,
    kind: ControllerKind,
    faults: &[Fault],
) -> Result<Simulated> {
    let scenario = serde_json::to_string(&plan.scenario).unwrap_or_default();
    crate::output::set_identity(
        dir,
        "simulate",
        Some(crate::journal::settings_hash(&scenario)),
    )?;
    let steps = dualctl_sim::session::step_count(plan.sim().period, plan.sim().duration)?;
    let mut kept = FigureRecords::new(steps);
    let mut max_wheel_torque = 0.0f64;
    let mut result = run_streamed(
        plan,
        kind,
        faults,
        Some(&dir.join("timeseries.csv")),
        &mut |r: &StepRecord| {
            kept.push(r);
            max_wheel_torque = max_wheel_torque.max(r.torque.amax());
            true
        },
    )?;
    result.records = kept.finish();
    write_figures_and_json(dir, plan, scenario_file, kind, &plan.robot, faults, &result)?;
    Ok(Simulated {
        result,
        max_wheel_torque,
    })
}

/// What [`run_into`] returns.
#[derive(Debug, Clone)]
pub struct Simulated {
    /// The run (its `records` those kept for the figures).
    pub result: SimResult,
    /// The largest torque on one wheel over the whole run, `max_k
    /// max(|τ_r|, |τ_l|)` (N m): what `controller.torque_limit` bounds
    /// (`SimResult::max_torque` is the norm of both wheels, up to √2 times
    /// the limit).
    pub max_wheel_torque: f64,
}

/// The line `simulate` prints about a finished run (before ` -> DIR`):
/// the cost, the largest pose error with its unit, and the largest torque
/// on one wheel, with the limit that bounds it when there is one.
#[must_use]
pub fn summary_line(label: &str, run: &Simulated, torque_limit: Option<f64>) -> String {
    let limit = torque_limit.map_or(String::new(), |l| format!(" (limit {l} N m)"));
    format!(
        "{label}: cost {}, max pose error {:.4} m, rad, max |tau| per wheel {:.3} N m{limit}",
        cost_text(&run.result),
        run.result.max_pose_error,
        run.max_wheel_torque
    )
}

/// Runs `kind` like [`run`] without keeping its records: each instant's
/// record is passed to `observe` as soon as it is made and, if
/// `timeseries` is given, written to that file as a row of
/// `timeseries.csv` ([`TimeseriesFile`]: under a temporary name, renamed
/// into place once the run is complete; on an error no file is left and
/// the target is as it was). Memory does not grow with the number of
/// steps. The result's `records` are empty; its cost, maxima and step
/// count are the whole run's. This is `dualctl simulate`'s writer (through
/// [`run_into`]) and Python's `simulate(out=...)`. `observe` returning
/// `false` stops the run before its end (an interrupt):
/// [`StudyError::Interrupted`](crate::error::StudyError::Interrupted), and
/// no file is left.
pub fn run_streamed(
    plan: &Plan,
    kind: ControllerKind,
    faults: &[Fault],
    timeseries: Option<&Path>,
    observe: &mut dyn FnMut(&StepRecord) -> bool,
) -> Result<SimResult> {
    with_neurons!(
        plan.settings.neurons,
        stream_l(plan, (kind, faults), timeseries, observe)
    )?
}

/// [`run_streamed`] for the network size `L`, `N` that `with_neurons!` picks.
fn stream_l<const L: usize, const N: usize>(
    plan: &Plan,
    (kind, faults): (ControllerKind, &[Fault]),
    timeseries: Option<&Path>,
    observe: &mut dyn FnMut(&StepRecord) -> bool,
) -> Result<SimResult> {
    let z0 = plan.settings.prior_draw::<N>(plan.sim().seed);
    let mut controller = AnyController::<L, N>::build(kind, &plan.settings, &plan.robot, z0)?;
    let mut cfg = plan.sim();
    cfg.record = false;
    let mut file = timeseries.map(TimeseriesFile::create).transpose()?;
    let mut failed = None;
    let result = simulate_until(
        &plan.robot,
        &mut controller,
        &plan.trajectory,
        &cfg,
        faults,
        &mut |c: &mut AnyController<L, N>, rng| {
            c.reset_to_prior(&plan.settings, rng);
        },
        &mut |r: &StepRecord, _: &AnyController<L, N>| {
            if let (Some(f), None) = (file.as_mut(), failed.as_ref()) {
                if let Err(e) = f.push(r) {
                    failed = Some(e);
                }
            }
            observe(r)
        },
    )?;
    if let Some(e) = failed {
        // The temporary file is removed when `file` drops.
        return Err(e);
    }
    let Ok(result) = result else {
        // Stopped before the end: the temporary file is removed when
        // `file` drops.
        return Err(crate::error::StudyError::Interrupted);
    };
    if let Some(f) = file {
        f.commit()?;
    }
    Ok(result)
}

/// The cost of a run for people: `C = 0.012345`, or
/// `C = inf (diverged at t = 0.05 s)`.
#[must_use]
pub fn cost_text(result: &SimResult) -> String {
    match result.diverged_at {
        Some(t) => format!("C = inf (diverged at t = {t} s)"),
        None => format!("C = {:.6}", result.cost),
    }
}

/// The provenance of one run (`run.json`).
#[derive(Debug, Serialize)]
pub struct RunJson<'a> {
    /// The program's version.
    pub dualctl_version: &'static str,
    /// `simulate`.
    pub command: &'static str,
    /// The paper's name of the controller.
    pub controller: &'static str,
    /// The scenario file, if any.
    pub scenario: Option<String>,
    /// The trajectory kind.
    pub trajectory: dualctl_sim::TrajectoryKind,
    /// The run's seed.
    pub seed: u64,
    /// The settings.
    pub settings: SettingsJson,
    /// The robot's point load.
    pub load: LoadJson,
    /// The injected faults.
    pub faults: Vec<String>,
    /// The simulated robot.
    pub robot: RobotJson,
    /// The NTNA model.
    pub nominal_robot: RobotJson,
    /// The outcome: cost (`null` when diverged: +∞), partial cost,
    /// divergence time, largest pose error and torque, steps.
    #[serde(flatten)]
    pub outcome: &'a SimResult,
    /// The last step's fault counters.
    pub counters: Option<&'a dualctl_core::FaultCounters>,
}

/// The run's settings in `run.json`.
#[derive(Debug, Serialize)]
#[allow(non_snake_case, missing_docs)]
pub struct SettingsJson {
    pub period: f64,
    pub duration: f64,
    pub steps: usize,
    pub noise_std: f64,
    pub noise_mode: dualctl_sim::NoiseMode,
    pub integrator: IntegratorJson,
    pub initial_error: [f64; 3],
    pub k_d: f64,
    pub kinematic_gains: dualctl_core::KinematicGains,
    pub estimator: EstimatorJson,
    pub ukf: dualctl_core::UkfParams,
    pub Q1: [f64; 2],
    pub Q2: [f64; 2],
    pub Q3: Option<[f64; 2]>,
    pub z0_variance: f64,
    pub neurons: usize,
    pub safety: dualctl_sim::SafetyPreset,
    pub torque_limit: Option<f64>,
}

/// The plant integrator in provenance JSON.
#[derive(Debug, Serialize)]
#[allow(missing_docs)]
pub struct IntegratorJson {
    pub method: &'static str,
    pub substeps: usize,
}

/// `P₀`, `Q_ρ`, `R_ε` under the paper's symbols in provenance JSON
/// (`run.json`, an experiment's `summary.json`).
#[derive(Debug, Clone, Copy, Serialize)]
#[allow(non_snake_case, missing_docs)]
pub struct EstimatorJson {
    pub P0: f64,
    pub Q_rho: f64,
    pub R_eps: f64,
}

impl From<&dualctl_core::EstimatorConfig> for EstimatorJson {
    fn from(e: &dualctl_core::EstimatorConfig) -> Self {
        Self {
            P0: e.p0,
            Q_rho: e.q_rho,
            R_eps: e.r_eps,
        }
    }
}

/// A point load in provenance JSON.
#[derive(Debug, Serialize)]
#[allow(missing_docs)]
pub struct LoadJson {
    pub mass: f64,
    pub offset: f64,
}

/// The figures ([`RUN_FIGURES`]) and `run.json` of a run into
/// `dir` (its `timeseries.csv` is streamed by [`run_into`]).
#[allow(clippy::too_many_arguments)]
fn write_figures_and_json(
    dir: &Path,
    plan: &Plan,
    scenario_file: Option<&Path>,
    kind: ControllerKind,
    robot: &Robot,
    faults: &[Fault],
    result: &SimResult,
) -> Result<()> {
    let settings = &plan.settings;
    let cfg = &plan.sim();
    let name = kind.label();
    for stem in RUN_FIGURES {
        if let Some(fig) = run_figure(
            stem,
            plan,
            kind,
            faults,
            &result.records,
            result.diverged_at,
        ) {
            crate::output::save_figure(&fig, &dir.join(stem))?;
        }
    }
    let sc = &plan.scenario;
    let summary = RunJson {
        dualctl_version: env!("CARGO_PKG_VERSION"),
        command: "simulate",
        controller: name,
        scenario: scenario_file.map(|p| p.display().to_string()),
        trajectory: sc.trajectory.kind,
        seed: cfg.seed,
        settings: SettingsJson {
            period: cfg.period,
            duration: cfg.duration,
            steps: result.steps,
            noise_std: cfg.noise_std,
            noise_mode: cfg.noise_mode,
            integrator: IntegratorJson {
                method: "rk4",
                substeps: cfg.integrator.substeps,
            },
            initial_error: [
                cfg.initial_error[0],
                cfg.initial_error[1],
                cfg.initial_error[2],
            ],
            k_d: settings.k_d,
            kinematic_gains: settings.gains,
            estimator: (&settings.estimator).into(),
            ukf: settings.ukf,
            Q1: [settings.q1[0], settings.q1[1]],
            Q2: [settings.q2[0], settings.q2[1]],
            Q3: kind.mode().map(|m| {
                let q = m.q3(&settings.q1);
                [q[0], q[1]]
            }),
            z0_variance: settings.z0_variance,
            neurons: settings.neurons,
            safety: sc.controller.safety,
            torque_limit: settings.torque_limit,
        },
        load: LoadJson {
            mass: sc.robot.load_mass,
            offset: sc.robot.load_offset,
        },
        faults: faults.iter().map(ToString::to_string).collect(),
        robot: robot.into(),
        nominal_robot: (&settings.nominal).into(),
        outcome: result,
        counters: result.records.last().map(|r| &r.diagnostics.counters),
    };
    write_json(&dir.join("run.json"), &summary)
}
