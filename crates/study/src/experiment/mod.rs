//! Section IV-B (Fig. 9) in simulation on the realistic Neurobot plant
//! (`dualctl experiment`): the tracking test (Fig. 9 a, b) and the line test
//! with an estimator reset (Fig. 9 c, d), configured by the scenario's
//! `[experiment]` section, with their files and tables.
//!
//! The experiment room owns Section IV-B in simulation: this file runs the
//! tests; `seeds` keeps the seed journal of a multi-seed run, `files` writes
//! the tables, `seeds.csv` and `summary.json` (Fig. 9 itself is composed in
//! [`crate::figures::fig9`]), and [`mujoco_setup`] sets the same
//! tests up on the Python MuJoCo plant.
//!
//! Beside the test's own controllers, both tests run the scenario's
//! `experiment.baselines` (`pi`, `ce-rls`) and the custom controllers of
//! [`RunOptions::custom`] (issue 29), with common random numbers; their
//! rows follow the test's own in the tables, `seeds.csv` and
//! `summary.json`, each with its `timeseries-<name>.csv`; Fig. 9 draws the
//! paper's controllers only. What the line test's reset does to them:
//! [`dualctl_sim::experiment`] (a custom controller is not touched, as by
//! the Monte Carlo's `reset` fault; `ce-rls` returns to its own prior).

pub mod mujoco_setup;

mod seeds;
use seeds::*;
mod files;
use files::*;

use crate::config::{ConfigError, Plan};
use crate::error::{Result, StudyError};
use crate::figures::{fig9ab, fig9cd};
use crate::output::{write_csv, write_json, write_timeseries, RobotJson};
use dualctl_core::math::Pose;
use dualctl_sim::custom::{ControllerId, CustomControllers};
use dualctl_sim::experiment::{
    aggregate, line_reset_with, tracking_trajectory, tracking_with, Aggregate, AppliedTorqueReport,
    ExperimentResult, ExperimentSettings, ExtraControllers, LineResetConfig, SeedSummaries,
    Summary, TrackingConfig, LOST_ERROR,
};
use dualctl_sim::realistic::{
    DriveTrain, EncoderMode, ParameterMismatch, RealisticEffects, RealisticPlant,
};
use dualctl_sim::trajectory::DemandingParams;
use dualctl_sim::FaultKind;
use serde::Serialize;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

dualctl_sim::named_enum! {
    /// Which experiment to run.
    pub enum Which ("experiment") {
        /// Fig. 9 a, b: UT-DUA and EKF-DUA against nominal computed torque on a
        /// demanding trajectory from a non-zero initial error.
        Tracking = "tracking",
        /// Fig. 9 c, d: the six adaptive controllers on a 0.1 m/s line, estimate
        /// reset to random values at the reset time.
        LineReset = "line-reset",
        /// Both, into `tracking/` and `line-reset/` below the output directory.
        All = "all",
    }
}

/// The shared Section IV-B settings of `plan` (its `[experiment]` section,
/// validated with the plan by [`Scenario::build`](crate::config::Scenario::build),
/// its seed and faults).
pub fn settings(plan: &Plan) -> Result<ExperimentSettings> {
    let e = &plan.scenario.experiment;
    let mut s = ExperimentSettings::section_iv_b(plan.sim().seed);
    s.faults = plan.faults.clone();
    if let Some(f) = s.faults.iter().find(|f| f.kind == FaultKind::Reset) {
        return Err(StudyError::Config(ConfigError {
            key: "faults".into(),
            value: format!("\"{f}\""),
            allowed: "no reset fault in an experiment (the line test resets the estimate itself; see experiment.reset_time)".into(),
        }));
    }
    let p = &mut s.plant;
    p.torque_limit = e.torque_limit;
    p.lag_time_constant = e.lag_ms * 1e-3;
    p.coulomb = (e.coulomb[0], e.coulomb[1]);
    p.encoder_mode = e.encoder_mode;
    p.effects = e.effects();
    s.speed_noise_std = e.speed_noise_std;
    s.report = e.applied_torque;
    s.controller.safety = e.safety.config();
    s.controller.neurons = e.neurons;
    s.controller.ukf = dualctl_core::UkfParams::experiment(5 * e.neurons + 2);
    s.build_plant()?;
    Ok(s)
}

/// The tracking experiment of `plan`.
pub fn tracking_config(plan: &Plan, s: ExperimentSettings) -> TrackingConfig {
    let e = &plan.scenario.experiment;
    let ie = e.initial_error;
    TrackingConfig {
        settings: s,
        trajectory: tracking_trajectory(e.v_max, e.tracking_duration()),
        initial_error: Pose::new(ie[0], ie[1], ie[2]),
    }
}

/// The line test of `plan`.
pub fn line_config(plan: &Plan, s: ExperimentSettings) -> LineResetConfig {
    let e = &plan.scenario.experiment;
    LineResetConfig {
        settings: s,
        duration: e.line_duration(),
        reset_time: e.reset_time,
        reset_variance: e.reset_variance,
        ..LineResetConfig::new(plan.sim().seed)
    }
}

/// Checks that `which` can run on `plan` (before any output is written).
pub fn check(which: Which, plan: &Plan) -> Result<()> {
    settings(plan)?;
    if which != Which::Tracking {
        plan.scenario.experiment.validate_line_test()?;
    }
    Ok(())
}

/// The outcome of `experiment`: the printed tables.
#[derive(Debug, Clone)]
pub struct ExperimentOutcome {
    /// Tables of seed `simulation.seed` and, with several seeds, the medians.
    pub text: String,
}

/// Checks that `sc` sets nothing an experiment would ignore: the
/// experiment runs Section IV-B's controllers on its realistic plant,
/// configured by `[experiment]`, with `simulation.seed` and `faults`; any
/// other section (`[robot]`, `[controller]`, …) or `[simulation]` key that
/// differs from the default is refused, naming the section, rather than
/// silently ignored.
pub fn check_unused_sections(sc: &crate::config::Scenario) -> Result<()> {
    let d = crate::config::Scenario::default();
    let mut sim = sc.simulation;
    sim.seed = d.simulation.seed;
    let unused = [
        ("robot", sc.robot != d.robot),
        ("nominal", sc.nominal != d.nominal),
        ("randomisation", sc.randomisation != d.randomisation),
        ("controller", sc.controller != d.controller),
        ("trajectory", sc.trajectory != d.trajectory),
        ("montecarlo", sc.montecarlo != d.montecarlo),
        ("simulation", sim != d.simulation),
    ];
    match unused.iter().find(|u| u.1) {
        Some((name, _)) => Err(StudyError::Config(ConfigError {
            key: (*name).into(),
            value: format!("[{name}]"),
            allowed: format!(
                "not set in an experiment's scenario: the experiment ignores [{name}] (it runs Section IV-B's controllers on its realistic Neurobot plant; only [experiment], simulation.seed and faults apply)"
            ),
        })),
        None => Ok(()),
    }
}

/// The per-seed journal of a multi-seed experiment, in the test's folder:
/// a header with the settings hash, then each finished seed's rows (one
/// per controller, every field of its [`Summary`], and a checksum),
/// appended in one write and synced, so a kill loses at most the seeds in
/// flight. Removed once `seeds.csv` is written.
pub const SEED_JOURNAL: &str = "seeds.partial.csv";

/// How [`run_with`] runs.
#[derive(Clone, Copy)]
pub struct RunOptions<'a> {
    /// Continue an interrupted multi-seed run: the seeds in the folder's
    /// [`SEED_JOURNAL`] (with the same settings) are not run again; the
    /// results are bit-identical to an uninterrupted run.
    pub resume: bool,
    /// Called with the test (`tracking`, `line-reset`), the seeds done and
    /// their number, after each seed of a multi-seed run.
    pub progress: &'a (dyn Fn(&str, u64, u64) + Sync),
    /// Controllers brought from outside dualctl (issue 29), run in both
    /// tests after the test's own and the baselines, on the same plant,
    /// seed and streams; a resume with other custom controllers is refused
    /// (their names are part of the seed journal's settings hash).
    pub custom: &'a CustomControllers,
}

fn no_progress(_: &str, _: u64, _: u64) {}

static NO_CUSTOM: CustomControllers = CustomControllers::new();

impl Default for RunOptions<'static> {
    fn default() -> Self {
        Self {
            resume: false,
            progress: &no_progress,
            custom: &NO_CUSTOM,
        }
    }
}

impl std::fmt::Debug for RunOptions<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("RunOptions")
            .field("resume", &self.resume)
            .field("custom", &self.custom)
            .finish_non_exhaustive()
    }
}

/// Runs `which` of `plan` into `dir` (`tracking/` and `line-reset/` below
/// it for [`Which::All`]), without progress or resuming.
pub fn run(which: Which, plan: &Plan, dir: &Path) -> Result<ExperimentOutcome> {
    run_with(which, plan, dir, &RunOptions::default())
}

/// Runs `which` of `plan` into `dir` (`tracking/` and `line-reset/` below
/// it for [`Which::All`]) with `options` (progress, per-seed resume).
pub fn run_with(
    which: Which,
    plan: &Plan,
    dir: &Path,
    options: &RunOptions<'_>,
) -> Result<ExperimentOutcome> {
    check(which, plan)?;
    let settings = settings(plan)?;
    let e = &plan.scenario.experiment;
    let seed = plan.sim().seed;
    let seeds: Vec<u64> = (0..e.seeds).map(|i| seed.wrapping_add(i)).collect();
    let plant = settings.build_plant()?;
    let subdir = |name: &str| -> Result<PathBuf> {
        if which == Which::All {
            let d = dir.join(name);
            std::fs::create_dir_all(&d).map_err(StudyError::io(&d))?;
            Ok(d)
        } else {
            Ok(dir.to_path_buf())
        }
    };
    let mut all = AllSummaries::default();
    let extra = ExtraControllers {
        baselines: &e.baselines,
        custom: options.custom,
    };
    let mut out = Tests {
        options,
        extra,
        seed,
        seeds,
        settings: &settings,
        plant: &plant,
        text: String::new(),
        markdown: String::new(),
        finished_journals: Vec::new(),
    };
    if matches!(which, Which::Tracking | Which::All) {
        let sub = subdir("tracking")?;
        all.tracking = Some(out.run(&sub, &tracking_config(plan, settings.clone()))?);
    }
    if matches!(which, Which::LineReset | Which::All) {
        let sub = subdir("line-reset")?;
        all.line_reset = Some(out.run(&sub, &line_config(plan, settings.clone()))?);
    }
    if which == Which::All {
        write_json(&dir.join("summary.json"), &all)?;
        crate::output::write_atomic(&dir.join("report.md"), out.markdown.as_bytes())?;
    }
    for j in out.finished_journals {
        crate::output::remove(&j)?;
    }
    Ok(ExperimentOutcome { text: out.text })
}

/// One of Fig. 9's figures and its file stem.
type Fig9 = (
    fn(&ExperimentResult, &[dualctl_sim::Fault]) -> dualctl_plot::Figure,
    &'static str,
);

/// One test of Section IV-B, as [`Tests::run`] runs it.
trait Test: Clone + Sync + std::fmt::Debug + SeedConfig {
    /// The test and its name (its folder under `all`, its progress label).
    const WHICH: (Which, &'static str);
    /// Its figure.
    const FIGURE: Fig9;
    /// Runs the test with `extra` controllers beside its own.
    fn experiment(
        &self,
        extra: &ExtraControllers<'_>,
    ) -> std::result::Result<ExperimentResult, dualctl_core::RangeError>;
    /// Its own part of `summary.json`.
    fn describe(&self, j: &mut ExperimentJson, r: &ExperimentResult, s: &ExperimentSettings);
    /// The title of its table for `seed`.
    fn title(&self, seed: u64, r: &ExperimentResult) -> String;
}

impl Test for TrackingConfig {
    const WHICH: (Which, &'static str) = (Which::Tracking, "tracking");
    const FIGURE: Fig9 = (fig9ab, "fig9ab");

    fn experiment(
        &self,
        extra: &ExtraControllers<'_>,
    ) -> std::result::Result<ExperimentResult, dualctl_core::RangeError> {
        tracking_with(self, extra)
    }

    fn describe(&self, j: &mut ExperimentJson, _: &ExperimentResult, _: &ExperimentSettings) {
        j.tracking = Some(TrackingJson {
            trajectory: DemandingJson {
                kind: "demanding (scaled to Neurobot's drive)",
                params: self.trajectory,
            },
            initial_error: pose_array(&self.initial_error),
        });
    }

    fn title(&self, seed: u64, _: &ExperimentResult) -> String {
        format!(
            "Tracking (Fig. 9 a, b), seed {seed}, {} s, summaries from t = 0:",
            self.trajectory.duration
        )
    }
}

impl Test for LineResetConfig {
    const WHICH: (Which, &'static str) = (Which::LineReset, "line-reset");
    const FIGURE: Fig9 = (fig9cd, "fig9cd");

    fn experiment(
        &self,
        extra: &ExtraControllers<'_>,
    ) -> std::result::Result<ExperimentResult, dualctl_core::RangeError> {
        line_reset_with(self, extra)
    }

    fn describe(&self, j: &mut ExperimentJson, r: &ExperimentResult, s: &ExperimentSettings) {
        j.line_reset = Some(LineResetJson {
            trajectory: LineJson {
                kind: "line along x",
                speed: self.speed,
                duration: self.duration,
            },
            reset_time: r.event_time,
            reset_step: self.reset_step(),
            reset_variance: self.reset_variance,
            reset_estimate: r.reset_estimate.clone(),
            reset_covariance: format!("P0 = {} I", s.controller.estimator.p0),
            initial_error: pose_array(&self.initial_error),
        });
    }

    fn title(&self, seed: u64, r: &ExperimentResult) -> String {
        format!(
            "Line test with estimator reset (Fig. 9 c, d), seed {seed}, {} s, summaries from the reset at t = {} s:",
            self.duration, r.event_time
        )
    }
}

/// What the tests of one [`run_with`] share and gather: the options, the
/// seeds, settings and plant, the console text, the markdown of
/// `experiment all`, and the seed journals to remove once the whole run is
/// done (so that resuming `all` interrupted in the line test does not run
/// the tracking seeds again).
struct Tests<'a> {
    options: &'a RunOptions<'a>,
    extra: ExtraControllers<'a>,
    seed: u64,
    seeds: Vec<u64>,
    settings: &'a ExperimentSettings,
    plant: &'a RealisticPlant,
    text: String,
    markdown: String,
    finished_journals: Vec<PathBuf>,
}

impl Tests<'_> {
    /// Runs the test `cfg` into `sub`: its first seed with its runs and
    /// figure, the other seeds (a multi-seed run, through its seed
    /// journal), its `report.md` and `summary.json`, which it returns.
    fn run<C: Test>(&mut self, sub: &Path, cfg: &C) -> Result<ExperimentJson> {
        let (which, name) = C::WHICH;
        let (figure, stem) = C::FIGURE;
        let extra = &self.extra;
        let journal = SeedJournal::open(sub, cfg, extra, self.seeds.len(), self.options.resume)?;
        let r = cfg.experiment(extra)?;
        write_runs(sub, &r)?;
        crate::output::save_figure(&figure(&r, &self.settings.faults), &sub.join(stem))?;
        let mut j = ExperimentJson::new(self.seed, self.settings, self.plant, &r);
        j.custom_controllers = extra.custom.names();
        cfg.describe(&mut j, &r, self.settings);
        let mut tables = vec![run_table(&cfg.title(self.seed, &r), &r)];
        if let Some(journal) = journal {
            let progress = self.options.progress;
            let runs = r.runs.len();
            let per = run_seeds(
                journal,
                cfg,
                &self.seeds,
                runs,
                &|c: &C| c.experiment(extra),
                &|done, total| {
                    progress(name, done, total);
                },
            )?;
            j.seeds = Some(seeds_json(sub, &per, &mut tables, which)?);
            self.finished_journals.push(sub.join(SEED_JOURNAL));
        }
        report(sub, &tables, &mut self.text, &mut self.markdown)?;
        write_json(&sub.join("summary.json"), &j)?;
        Ok(j)
    }
}

#[cfg(test)]
mod tests;
