//! Section IV-B (Fig. 9) in simulation on the realistic Neurobot plant
//! (`dualctl experiment`): the tracking test (Fig. 9 a, b) and the line test
//! with an estimator reset (Fig. 9 c, d), configured by the scenario's
//! `[experiment]` section, with their files and tables.

pub mod mujoco_setup;

use crate::config::{ConfigError, Plan};
use crate::error::{Result, StudyError};
use crate::output::figures::{fig9ab, fig9cd};
use crate::output::{write_csv, write_json, write_timeseries, RobotJson};
use dualctl_core::math::Pose;
use dualctl_sim::experiment::{
    aggregate, line_reset, tracking, tracking_trajectory, Aggregate, AppliedTorqueReport,
    ExperimentResult, ExperimentSettings, LineResetConfig, SeedSummaries, Summary, TrackingConfig,
    LOST_ERROR,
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
/// its seed and faults), validated.
pub fn settings(plan: &Plan) -> Result<ExperimentSettings> {
    let e = &plan.scenario.experiment;
    e.validate()?;
    let mut s = ExperimentSettings::section_iv_b(plan.sim.seed);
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
        ..LineResetConfig::new(plan.sim.seed)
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
}

fn no_progress(_: &str, _: u64, _: u64) {}

impl Default for RunOptions<'static> {
    fn default() -> Self {
        Self {
            resume: false,
            progress: &no_progress,
        }
    }
}

impl std::fmt::Debug for RunOptions<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("RunOptions")
            .field("resume", &self.resume)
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
    let seed = plan.sim.seed;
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
    let mut text = String::new();
    let mut markdown = String::new();
    let mut all = AllSummaries::default();
    // Each test's seed journal is removed only when the whole run is done,
    // so resuming `all` interrupted in the line test does not run the
    // tracking seeds again.
    let mut finished_journals = Vec::new();
    if matches!(which, Which::Tracking | Which::All) {
        let cfg = tracking_config(plan, settings.clone());
        let sub = subdir("tracking")?;
        let journal = SeedJournal::open(&sub, &cfg, seeds.len(), options.resume)?;
        let r = tracking(&cfg)?;
        write_runs(&sub, &r)?;
        crate::output::save_figure(&fig9ab(&r, &settings.faults), &sub.join("fig9ab"))?;
        let mut j = ExperimentJson::new(seed, &settings, &plant, &r);
        j.tracking = Some(TrackingJson {
            trajectory: DemandingJson {
                kind: "demanding (scaled to Neurobot's drive)",
                params: cfg.trajectory,
            },
            initial_error: pose_array(&cfg.initial_error),
        });
        let mut tables = vec![run_table(
            &format!(
                "Tracking (Fig. 9 a, b), seed {seed}, {} s, summaries from t = 0:",
                cfg.trajectory.duration
            ),
            &r,
        )];
        if let Some(journal) = journal {
            let per = run_seeds(
                journal,
                &cfg,
                &seeds,
                r.runs.len(),
                tracking,
                &|done, total| (options.progress)("tracking", done, total),
            )?;
            j.seeds = Some(seeds_json(&sub, &per, &mut tables, Which::Tracking)?);
            finished_journals.push(sub.join(SEED_JOURNAL));
        }
        report(&sub, &tables, &mut text, &mut markdown)?;
        write_json(&sub.join("summary.json"), &j)?;
        all.tracking = Some(j);
    }
    if matches!(which, Which::LineReset | Which::All) {
        let cfg = line_config(plan, settings.clone());
        let sub = subdir("line-reset")?;
        let journal = SeedJournal::open(&sub, &cfg, seeds.len(), options.resume)?;
        let r = line_reset(&cfg)?;
        write_runs(&sub, &r)?;
        crate::output::save_figure(&fig9cd(&r, &settings.faults), &sub.join("fig9cd"))?;
        let mut j = ExperimentJson::new(seed, &settings, &plant, &r);
        j.line_reset = Some(LineResetJson {
            trajectory: LineJson {
                kind: "line along x",
                speed: cfg.speed,
                duration: cfg.duration,
            },
            reset_time: r.event_time,
            reset_step: cfg.reset_step(),
            reset_variance: cfg.reset_variance,
            reset_estimate: r.reset_estimate.clone(),
            reset_covariance: format!("P0 = {} I", settings.controller.estimator.p0),
            initial_error: pose_array(&cfg.initial_error),
        });
        let mut tables = vec![run_table(
            &format!(
                "Line test with estimator reset (Fig. 9 c, d), seed {seed}, {} s, summaries from the reset at t = {} s:",
                cfg.duration, r.event_time
            ),
            &r,
        )];
        if let Some(journal) = journal {
            let per = run_seeds(
                journal,
                &cfg,
                &seeds,
                r.runs.len(),
                line_reset,
                &|done, total| (options.progress)("line-reset", done, total),
            )?;
            j.seeds = Some(seeds_json(&sub, &per, &mut tables, Which::LineReset)?);
            finished_journals.push(sub.join(SEED_JOURNAL));
        }
        report(&sub, &tables, &mut text, &mut markdown)?;
        write_json(&sub.join("summary.json"), &j)?;
        all.line_reset = Some(j);
    }
    if which == Which::All {
        write_json(&dir.join("summary.json"), &all)?;
        crate::output::write_atomic(&dir.join("report.md"), markdown.as_bytes())?;
    }
    for j in finished_journals {
        crate::output::remove(&j)?;
    }
    Ok(ExperimentOutcome { text })
}

/// The header line of [`SEED_JOURNAL`] (then `settings_hash=<16 hex>`).
const SEED_JOURNAL_HEADER: &str = "# dualctl seed journal 1: seed,controller,event_time,peak_error,peak_error_time,steady_state_error,steady_window,recovery_time,peak_applied_torque,peak_requested_torque,time_saturated,cost,diverged,checksum";

/// An open [`SEED_JOURNAL`]: the seeds already done and the file to
/// append to (none for a single-seed run).
struct SeedJournal {
    path: PathBuf,
    done: std::collections::BTreeMap<u64, Vec<Summary>>,
}

/// The settings hash of a test's configuration: its `Debug` text with the
/// seed set to 0 (each seed of the run differs only by it).
fn config_identity<C: std::fmt::Debug>(cfg: &C) -> u64 {
    crate::output::fnv1a64(format!("{cfg:?}").as_bytes())
}

fn summary_line(seed: u64, s: &Summary) -> String {
    let body = format!(
        "{seed},{},{},{},{},{},{},{},{},{},{},{},{}",
        s.controller,
        s.event_time,
        s.peak_error,
        s.peak_error_time,
        s.steady_state_error,
        s.steady_window,
        opt(s.recovery_time),
        s.peak_applied_torque,
        s.peak_requested_torque,
        s.time_saturated,
        s.cost,
        s.diverged
    );
    let sum = crate::output::fnv1a64(body.as_bytes());
    format!("{body},{sum:016x}\n")
}

/// A journal line back into its seed and summary (`None`: torn or
/// corrupt; the seed is run again). Floats are written by `Display`,
/// which round-trips exactly.
fn parse_summary_line(line: &str) -> Option<(u64, Summary)> {
    let (body, sum) = line.rsplit_once(',')?;
    if format!("{:016x}", crate::output::fnv1a64(body.as_bytes())) != sum {
        return None;
    }
    let c: Vec<&str> = body.split(',').collect();
    if c.len() != 13 {
        return None;
    }
    let f = |i: usize| c[i].parse::<f64>().ok();
    Some((
        c[0].parse().ok()?,
        Summary {
            controller: c[1].to_string(),
            event_time: f(2)?,
            peak_error: f(3)?,
            peak_error_time: f(4)?,
            steady_state_error: f(5)?,
            steady_window: f(6)?,
            recovery_time: if c[7].is_empty() { None } else { Some(f(7)?) },
            peak_applied_torque: f(8)?,
            peak_requested_torque: f(9)?,
            time_saturated: f(10)?,
            cost: f(11)?,
            diverged: c[12].parse().ok()?,
        },
    ))
}

impl SeedJournal {
    /// Reads (with `resume`) and (re)starts the journal of a run of
    /// `seeds` seeds in `dir`, before anything else is written there: an
    /// interrupted run always leaves it. `None` for a single seed.
    fn open<C: Clone + std::fmt::Debug + SeedConfig>(
        dir: &Path,
        cfg: &C,
        seeds: usize,
        resume: bool,
    ) -> Result<Option<Self>> {
        if seeds <= 1 {
            return Ok(None);
        }
        let mut zero = cfg.clone();
        zero.set_seed(0);
        let identity = config_identity(&zero);
        let path = dir.join(SEED_JOURNAL);
        let mut done: std::collections::BTreeMap<u64, Vec<Summary>> = Default::default();
        if resume && path.exists() {
            let text = crate::output::read::read_text(
                &path,
                crate::output::read::TABLE_CAP,
                "seed journal",
            )?;
            let mut lines = text.lines();
            let header = lines.next().unwrap_or("");
            let hash = lines.next().unwrap_or("");
            if header != SEED_JOURNAL_HEADER || hash != format!("# settings_hash={identity:016x}") {
                return Err(StudyError::Refused {
                    dir: dir.to_path_buf(),
                    kind: crate::error::Refusal::SettingsDiffer(
                        "multi-seed experiment (its seeds.partial.csv)",
                    ),
                });
            }
            for (seed, s) in lines.filter_map(parse_summary_line) {
                done.entry(seed).or_default().push(s);
            }
        }
        let mut text = format!("{SEED_JOURNAL_HEADER}\n# settings_hash={identity:016x}\n");
        for (seed, rows) in &done {
            for s in rows {
                text.push_str(&summary_line(*seed, s));
            }
        }
        crate::output::write_atomic(&path, text.as_bytes())?;
        Ok(Some(Self { path, done }))
    }
}

/// A test configuration whose seed can be set.
trait SeedConfig {
    fn set_seed(&mut self, seed: u64);
}

impl SeedConfig for TrackingConfig {
    fn set_seed(&mut self, seed: u64) {
        self.settings.seed = seed;
    }
}

impl SeedConfig for LineResetConfig {
    fn set_seed(&mut self, seed: u64) {
        self.settings.seed = seed;
    }
}

/// The summaries of `experiment` for each of `seeds` (in parallel), the
/// seeds of `journal` with all `runs` controllers taken from it and the
/// others run and appended to it; `progress(done, total)` after each.
fn run_seeds<C: Clone + Sync + SeedConfig>(
    journal: SeedJournal,
    cfg: &C,
    seeds: &[u64],
    runs: usize,
    experiment: fn(&C) -> std::result::Result<ExperimentResult, dualctl_core::RangeError>,
    progress: &(dyn Fn(u64, u64) + Sync),
) -> Result<Vec<SeedSummaries>> {
    use rayon::prelude::*;
    use std::io::Write as _;
    let total = seeds.len() as u64;
    let kept: std::collections::BTreeMap<u64, Vec<Summary>> = journal
        .done
        .into_iter()
        .filter(|(seed, rows)| rows.len() == runs && seeds.contains(seed))
        .collect();
    let file = std::sync::Mutex::new(
        std::fs::OpenOptions::new()
            .append(true)
            .open(&journal.path)
            .map_err(StudyError::io(&journal.path))?,
    );
    let counter = std::sync::atomic::AtomicU64::new(kept.len() as u64);
    progress(kept.len() as u64, total);
    let path = &journal.path;
    let fresh: Result<Vec<SeedSummaries>> = seeds
        .par_iter()
        .filter(|s| !kept.contains_key(s))
        .map(|&seed| {
            let mut c = cfg.clone();
            c.set_seed(seed);
            let summaries: Vec<Summary> = experiment(&c)?
                .runs
                .into_iter()
                .map(|r| r.summary)
                .collect();
            let text: String = summaries.iter().map(|s| summary_line(seed, s)).collect();
            {
                let mut f = file
                    .lock()
                    .unwrap_or_else(std::sync::PoisonError::into_inner);
                f.write_all(text.as_bytes()).map_err(StudyError::io(path))?;
                f.flush().map_err(StudyError::io(path))?;
                f.sync_data().map_err(StudyError::io(path))?;
            }
            let done = counter.fetch_add(1, std::sync::atomic::Ordering::SeqCst) + 1;
            progress(done, total);
            Ok(SeedSummaries { seed, summaries })
        })
        .collect();
    let mut all: std::collections::BTreeMap<u64, Vec<Summary>> = kept;
    for s in fresh? {
        all.insert(s.seed, s.summaries);
    }
    Ok(seeds
        .iter()
        .map(|&seed| SeedSummaries {
            seed,
            summaries: all.remove(&seed).unwrap_or_default(),
        })
        .collect())
}

/// Writes `seeds.csv` (one row per seed and controller), adds the table
/// of per-controller medians to `tables` and returns them as JSON.
fn seeds_json(
    dir: &Path,
    per: &[SeedSummaries],
    tables: &mut Vec<Table>,
    which: Which,
) -> Result<SeedsJson> {
    let mut rows = Vec::new();
    for p in per {
        for s in &p.summaries {
            rows.push([
                p.seed.to_string(),
                s.controller.clone(),
                s.peak_error.to_string(),
                s.peak_error_time.to_string(),
                opt(s.recovery_time),
                s.steady_state_error.to_string(),
                s.peak_applied_torque.to_string(),
                s.peak_requested_torque.to_string(),
                s.time_saturated.to_string(),
                s.cost.to_string(),
                s.diverged.to_string(),
            ]);
        }
    }
    write_csv(
        &dir.join("seeds.csv"),
        &[
            "seed",
            "controller",
            "peak_error",
            "peak_error_time_s",
            match which {
                Which::LineReset => "recovery_after_reset_s",
                _ => "recovery_time_s",
            },
            "steady_state_error",
            "peak_applied_torque",
            "peak_requested_torque",
            "time_saturated",
            "cost",
            "diverged",
        ],
        rows,
    )?;
    let agg = aggregate(per);
    let (first, last) = (per[0].seed, per[per.len() - 1].seed);
    tables.push(Table {
        title: format!(
            "Medians over seeds {first}..={last} ({} runs each; lost = steady-state error > {LOST_ERROR} m):",
            per.len()
        ),
        columns: vec![
            ("", ""),
            ("peak err", "[m, rad]"),
            ("steady err", "[m, rad]"),
            ("cost", "[m², rad²]"),
            ("peak ‖τ‖", "[N m]"),
            ("saturated", "[s]"),
            ("lost", ""),
            ("best peak", "in scheme"),
        ],
        rows: agg
            .iter()
            .map(|g| {
                vec![
                    g.controller.clone(),
                    format!("{:.3e}", g.median_peak_error),
                    format!("{:.3e}", g.median_steady_state_error),
                    format!("{:.3e}", g.median_cost),
                    format!("{:.3}", g.median_peak_applied_torque),
                    format!("{:.3}", g.median_time_saturated),
                    g.lost.to_string(),
                    g.best_peak_in_scheme
                        .map_or_else(|| "-".to_string(), |b| b.to_string()),
                ]
            })
            .collect(),
    });
    Ok(SeedsJson {
        seeds: per.iter().map(|p| p.seed).collect(),
        lost_error: LOST_ERROR,
        medians: agg,
        file: "seeds.csv",
    })
}

/// Appends a test's tables to the console text and to the markdown of
/// `experiment all`, and writes them to the test's `report.md`.
fn report(dir: &Path, tables: &[Table], text: &mut String, markdown: &mut String) -> Result<()> {
    if !text.is_empty() {
        text.push('\n');
    }
    let mut md = String::new();
    for t in tables {
        text.push_str(&t.text());
        if !md.is_empty() {
            md.push('\n');
        }
        md.push_str(&t.markdown());
    }
    if !markdown.is_empty() {
        markdown.push('\n');
    }
    markdown.push_str(&md);
    crate::output::write_atomic(&dir.join("report.md"), md.as_bytes())
}

fn opt(v: Option<f64>) -> String {
    v.map(|x| x.to_string()).unwrap_or_default()
}

fn write_runs(dir: &Path, r: &ExperimentResult) -> Result<()> {
    for run in &r.runs {
        write_timeseries(
            &dir.join(format!("timeseries-{}.csv", run.kind.name())),
            &run.outcome.records,
        )?;
    }
    Ok(())
}

fn pose_array(p: &Pose) -> [f64; 3] {
    [p[0], p[1], p[2]]
}

/// `summary.json` of an experiment: its settings (common to both tests),
/// the test's own block and, with several seeds, their medians.
#[derive(Debug, Clone, Serialize)]
struct ExperimentJson {
    dualctl_version: &'static str,
    command: String,
    seed: u64,
    controller_settings: ControllerSettingsJson,
    plant: PlantJson,
    steady_window: f64,
    summaries: Vec<Summary>,
    #[serde(skip_serializing_if = "Option::is_none")]
    tracking: Option<TrackingJson>,
    #[serde(skip_serializing_if = "Option::is_none")]
    line_reset: Option<LineResetJson>,
    #[serde(skip_serializing_if = "Option::is_none")]
    seeds: Option<SeedsJson>,
}

/// The top-level `summary.json` of `experiment all`.
#[derive(Debug, Clone, Default, Serialize)]
struct AllSummaries {
    #[serde(skip_serializing_if = "Option::is_none")]
    tracking: Option<ExperimentJson>,
    #[serde(skip_serializing_if = "Option::is_none")]
    line_reset: Option<ExperimentJson>,
}

#[derive(Debug, Clone, Serialize)]
#[allow(non_snake_case)]
struct ControllerSettingsJson {
    period: f64,
    neurons: usize,
    ukf: dualctl_core::UkfParams,
    estimator: EstimatorJson,
    Q1: [f64; 2],
    Q2: [f64; 2],
    k_d: f64,
    kinematic_gains: dualctl_core::KinematicGains,
    z0_variance: f64,
    applied_torque_report: AppliedTorqueReport,
    /// `"robust"` or `"paper"`.
    safety: &'static str,
    #[serde(rename = "nominal_robot (computed torque, labelled NTNA)")]
    nominal_robot: RobotJson,
}

/// `P₀`, `Q_ρ`, `R_ε` under the paper's symbols.
#[derive(Debug, Clone, Copy, Serialize)]
#[allow(non_snake_case)]
struct EstimatorJson {
    P0: f64,
    Q_rho: f64,
    R_eps: f64,
}

#[derive(Debug, Clone, Serialize)]
struct PlantJson {
    effects: RealisticEffects,
    drive_train: DriveTrain,
    torque_limit: f64,
    no_load_wheel_speed: f64,
    lag_time_constant: f64,
    inner_rate: f64,
    coulomb: [f64; 2],
    coulomb_smoothing: f64,
    encoder_mode: EncoderMode,
    encoder_counts_per_wheel_rev: f64,
    speed_quantum: f64,
    speed_noise_std: f64,
    mismatch: ParameterMismatch,
    nominal_robot: RobotJson,
    true_robot: RobotJson,
}

#[derive(Debug, Clone, Serialize)]
struct TrackingJson {
    trajectory: DemandingJson,
    initial_error: [f64; 3],
}

#[derive(Debug, Clone, Serialize)]
struct DemandingJson {
    kind: &'static str,
    #[serde(flatten)]
    params: DemandingParams,
}

#[derive(Debug, Clone, Serialize)]
struct LineResetJson {
    trajectory: LineJson,
    reset_time: f64,
    reset_step: usize,
    reset_variance: f64,
    reset_estimate: Option<Vec<f64>>,
    reset_covariance: String,
    initial_error: [f64; 3],
}

#[derive(Debug, Clone, Serialize)]
struct LineJson {
    kind: &'static str,
    speed: f64,
    duration: f64,
}

#[derive(Debug, Clone, Serialize)]
struct SeedsJson {
    seeds: Vec<u64>,
    lost_error: f64,
    medians: Vec<Aggregate>,
    file: &'static str,
}

impl ExperimentJson {
    fn new(
        seed: u64,
        s: &ExperimentSettings,
        plant: &RealisticPlant,
        r: &ExperimentResult,
    ) -> Self {
        let c = &s.controller;
        let p = &s.plant;
        Self {
            dualctl_version: env!("CARGO_PKG_VERSION"),
            command: format!("experiment {}", r.name),
            seed,
            controller_settings: ControllerSettingsJson {
                period: c.period,
                neurons: c.neurons,
                ukf: c.ukf,
                estimator: EstimatorJson {
                    P0: c.estimator.p0,
                    Q_rho: c.estimator.q_rho,
                    R_eps: c.estimator.r_eps,
                },
                Q1: [c.q1[0], c.q1[1]],
                Q2: [c.q2[0], c.q2[1]],
                k_d: c.k_d,
                kinematic_gains: c.gains,
                z0_variance: c.z0_variance,
                applied_torque_report: s.report,
                safety: if c.safety == dualctl_core::SafetyConfig::robust() {
                    "robust"
                } else {
                    "paper"
                },
                nominal_robot: RobotJson::from(&c.nominal),
            },
            plant: PlantJson {
                effects: p.effects,
                drive_train: p.drive,
                torque_limit: p.torque_limit,
                no_load_wheel_speed: p.drive.no_load_wheel_speed(),
                lag_time_constant: p.lag_time_constant,
                inner_rate: p.inner_rate,
                coulomb: [p.coulomb.0, p.coulomb.1],
                coulomb_smoothing: p.coulomb_smoothing,
                encoder_mode: p.encoder_mode,
                encoder_counts_per_wheel_rev: plant.counts_per_wheel_rev(),
                speed_quantum: plant.speed_quantum(),
                speed_noise_std: s.speed_noise_std,
                mismatch: p.mismatch,
                nominal_robot: RobotJson::from(&p.nominal),
                true_robot: RobotJson::from(&r.true_robot),
            },
            steady_window: s.steady_window,
            summaries: r.runs.iter().map(|run| run.summary.clone()).collect(),
            tracking: None,
            line_reset: None,
            seeds: None,
        }
    }
}

fn fmt_opt(v: Option<f64>) -> String {
    v.map_or_else(|| "never".to_string(), |x| format!("{x:.2}"))
}

/// A table of an experiment, printed on the console ([`Table::text`],
/// aligned) and written to the test's `report.md` ([`Table::markdown`]):
/// one header and one set of units for both.
struct Table {
    title: String,
    /// Column names and units (the first column, the controller, has none).
    columns: Vec<(&'static str, &'static str)>,
    rows: Vec<Vec<String>>,
}

impl Table {
    fn text(&self) -> String {
        let mut width: Vec<usize> = self
            .columns
            .iter()
            .map(|(n, u)| n.chars().count().max(u.chars().count()))
            .collect();
        width[0] = width[0].max(8);
        for r in &self.rows {
            for (w, c) in width.iter_mut().zip(r) {
                *w = (*w).max(c.chars().count());
            }
        }
        let line = |cells: &mut dyn Iterator<Item = &str>| -> String {
            let mut l = String::new();
            for (i, (c, w)) in cells.zip(&width).enumerate() {
                let pad = w.saturating_sub(c.chars().count());
                if i == 0 {
                    l.push_str(c);
                    l.push_str(&" ".repeat(pad));
                } else {
                    l.push(' ');
                    l.push_str(&" ".repeat(pad));
                    l.push_str(c);
                }
            }
            l.trim_end().to_string()
        };
        let mut t = format!("{}\n", self.title);
        t.push_str(&line(&mut self.columns.iter().map(|c| c.0)));
        t.push('\n');
        t.push_str(&line(&mut self.columns.iter().map(|c| c.1)));
        t.push('\n');
        for r in &self.rows {
            t.push_str(&line(&mut r.iter().map(String::as_str)));
            t.push('\n');
        }
        t
    }

    fn markdown(&self) -> String {
        let head: Vec<String> = self
            .columns
            .iter()
            .map(|(n, u)| {
                if u.is_empty() {
                    (*n).to_string()
                } else {
                    format!("{n} {u}")
                }
            })
            .collect();
        let mut t = format!("{}\n\n| {} |\n|", self.title, head.join(" | "));
        t.push_str(&"---|".repeat(head.len()));
        t.push('\n');
        for r in &self.rows {
            let _ = writeln!(t, "| {} |", r.join(" | "));
        }
        t
    }
}

/// The table of one test: `t_peak` is the time of the peak from the start
/// of the run; `recover` is measured from the event (the reset of the line
/// test, t = 0 of the tracking test), and both say so.
fn run_table(title: &str, r: &ExperimentResult) -> Table {
    let reset = r.runs.first().is_some_and(|x| x.summary.event_time > 0.0);
    Table {
        title: title.to_string(),
        columns: vec![
            ("", ""),
            ("peak err", "[m, rad]"),
            ("t_peak", "[s, abs]"),
            ("recover", if reset { "[s, after reset]" } else { "[s]" }),
            ("steady err", "[m, rad]"),
            ("cost", "[m², rad²]"),
            ("peak ‖τ‖", "[N m]"),
            ("saturated", "[s]"),
        ],
        rows: r
            .runs
            .iter()
            .map(|run| {
                let s = &run.summary;
                let name = if s.diverged {
                    format!("{} (DIVERGED)", s.controller)
                } else {
                    s.controller.clone()
                };
                vec![
                    name,
                    format!("{:.3e}", s.peak_error),
                    format!("{:.2}", s.peak_error_time),
                    fmt_opt(s.recovery_time),
                    format!("{:.3e}", s.steady_state_error),
                    format!("{:.3e}", s.cost),
                    format!("{:.3}", s.peak_applied_torque),
                    format!("{:.3}", s.time_saturated),
                ]
            })
            .collect(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::Scenario;
    use dualctl_plot::Panel;

    fn plan(duration: f64) -> Plan {
        Scenario::default()
            .with_values([
                ("experiment.duration", toml::Value::Float(duration)),
                ("experiment.reset_time", toml::Value::Float(1.0)),
            ])
            .unwrap()
            .build()
            .unwrap()
    }

    /// The panel titles of a figure, and every label of each line panel.
    fn titles(fig: &dualctl_plot::Figure) -> Vec<String> {
        fig.panels
            .iter()
            .map(|p| match p {
                Panel::Lines(l) => l.title.clone(),
                _ => String::new(),
            })
            .collect()
    }

    /// Issue 14, item 11: Fig. 9's panels have distinct labels, no literal
    /// underscores, the line test marks its reset, and the path panels
    /// label both starts.
    #[test]
    fn fig9_panels_are_labelled_distinctly_and_mark_the_reset() {
        let p = plan(2.0);
        let s = settings(&p).unwrap();
        let track = tracking(&tracking_config(&p, s.clone())).unwrap();
        let line = line_reset(&line_config(&p, s.clone())).unwrap();
        for (fig, name) in [
            (fig9ab(&track, &s.faults), "fig9ab"),
            (fig9cd(&line, &s.faults), "fig9cd"),
        ] {
            let t = titles(&fig);
            let mut tags: Vec<&str> = t
                .iter()
                .map(|x| x.split(')').next().unwrap_or(""))
                .collect();
            tags.sort_unstable();
            let n = tags.len();
            tags.dedup();
            assert_eq!(tags.len(), n, "{name}: a panel label appears twice: {t:?}");
            for l in crate::output::figures::figure_labels(&fig) {
                assert!(!l.contains('_'), "{name}: literal underscore in {l:?}");
            }
        }
        let cd = fig9cd(&line, &s.faults);
        let resets = cd
            .panels
            .iter()
            .filter(|p| {
                matches!(p, Panel::Lines(l) if l.vlines.iter().any(|v| v.label.contains("reset") && (v.x - line.event_time).abs() < 1e-9))
            })
            .count();
        assert_eq!(
            resets,
            cd.panels.len(),
            "every Fig. 9 c, d panel marks the reset"
        );
        let ab = fig9ab(&track, &s.faults);
        let starts: Vec<String> = ab
            .panels
            .iter()
            .filter_map(|p| match p {
                Panel::Lines(l) => Some(l.markers.iter().map(|m| m.label.clone())),
                _ => None,
            })
            .flatten()
            .collect();
        for want in ["reference start", "robot start"] {
            assert!(starts.iter().any(|m| m == want), "{want}: {starts:?}");
        }
    }
}
