//! The fault bench (`dualctl faultbench`): a fixed, documented matrix of
//! faults × the six adaptive controllers (by default; the baselines and
//! registered controllers too, [`in_bench`], [`prepare_with`]) under the
//! `robust` protection layers, on the demanding trajectory, each cell run
//! on [`SEEDS`] seeds.
//!
//! # The matrix
//! Every fault kind of `--fault` at a *moderate* and an *extreme* parameter,
//! and a combined storm of each level. Faults start at [`ONSET`] = 25 s, after
//! the NIS gate has armed (400 updates = 20 s at `T = 50 ms`), unless a row
//! says otherwise:
//!
//! | row | moderate | extreme |
//! |---|---|---|
//! | none | each controller's fault-free run on the seed (one level, `fault-free`) | |
//! | spike | `spike@25,magnitude=40` (one sample) | `spike@25,magnitude=1e6,duration=2` |
//! | freeze | `freeze@25,duration=2` | `freeze@0,duration=40` (the whole run) |
//! | drop | every 5th sample dropped over 25-35 s (20 %) | 9 samples of every 10 dropped over 25-35 s (90 %) |
//! | jitter | `jitter@25,amount=0.6,duration=10` | `jitter@25,amount=2,duration=10` |
//! | payload | `payload@25,mass=10` | `payload@25,mass=100` |
//! | friction | `friction@25` at 4 × the trial's friction | at 10 × |
//! | clock | `clock@25,offset=10` (the timestamps jump 10 s ahead) | `clock@25,offset=1e9` |
//! | resets | `reset@1` | `reset@1`, `reset@2`, …, `reset@30` |
//! | storm | the moderate faults of every row together, staggered over 25-35 s | the extreme ones (freeze 2 s, 10 resets over 25-34 s) |
//!
//! The bench starts from the built-in scenario or `--scenario FILE` (its
//! safety set to `robust`); a scenario with `faults` is refused, naming
//! `faults` (the matrix sets every cell's faults and its `none` row must
//! stay fault-free; see [`prepare`]).
//!
//! # What a cell reports
//! For each seed `s` the robot is the Monte Carlo trial `s` (load and
//! friction drawn from the randomisation), `ẑ₀` and the noise are seed
//! `s`'s. Per run:
//! - *diverged*: the plant left the plausible set;
//! - *peak error*: the largest position error `‖(x_r, y_r) − (x, y)‖` from
//!   the instant the fault clears (its last effect; a plant change or a
//!   clock jump clears at its onset, a whole-run freeze never does, and then
//!   the whole run counts) to the end;
//! - *recovery*: the time from the clearing until the position error stays
//!   below [`RECOVERY_BAND`] = 5 cm for the rest of the run (none if it never
//!   settles);
//! - *flagged*: one of the controller's health counters ([`FLAG_COUNTERS`]:
//!   every counter of [`FaultCounters`] but
//!   `saturated`) rose more from the onset to the end than in the same
//!   controller's fault-free run on the same seed (so the false alarms of a
//!   fault-free run do not count as a flag); `faultbench-runs.csv` names
//!   the counters.
//!
//! - *plant changes*: the alarms of the gradual-change detector
//!   ([`SafetyConfig::change_threshold`](dualctl_core::SafetyConfig::change_threshold))
//!   from the onset to the end, and the time from the onset to the first
//!   (`faultbench-runs.csv`, columns `plant_changes`,
//!   `plant_change_delay_s`; the fault-free row counts the whole run: its
//!   false alarms).
//!
//! With `dualctl faultbench --blind-stop S` every run (the fault-free ones
//! too) has `controller.blind_stop = S`: the table then shows what the stop
//! costs on the freeze rows and elsewhere.
//!
//! A cell (row, level, controller) aggregates its seeds: diverged runs, the
//! median and largest peak error over the runs that did not diverge, the
//! median recovery over the runs that recovered, the runs that recovered and
//! the runs that raised a flag.
//!
//! The fault-bench room: this file holds the matrix and runs it;
//! `measures` measures one run against the fault-free one, `files` writes
//! `cells.csv`, `runs.csv`, the heat map and `report.md`.

mod measures;
pub use measures::*;
mod files;
pub use files::*;

use crate::config::{show_number, Scenario};
use crate::error::{Result, StudyError};
use crate::output::{write_atomic, write_csv};
use dualctl_core::FaultCounters;
use dualctl_plot::{Figure, HeatmapPanel};
use dualctl_sim::custom::{ControllerFactory, TrialContext};
use dualctl_sim::{ControllerId, ControllerKind, CustomControllers, Fault, SimResult};
use rayon::prelude::*;
use serde::Serialize;
use std::fmt::Write as _;
use std::path::Path;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Arc;

/// When the faults start (s), unless a row says otherwise.
pub const ONSET: f64 = 25.0;
/// Seeds per cell.
pub const SEEDS: u64 = 20;
/// The band a run must settle into to have recovered (m).
pub const RECOVERY_BAND: f64 = 0.05;

/// The severity of a row.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Level {
    /// A fault a robot meets in service.
    Moderate,
    /// A fault beyond what the protections are built for.
    Extreme,
    /// No fault: the row `none`, each controller's fault-free run (the
    /// reference the flags are measured against).
    FaultFree,
}

impl Level {
    /// `moderate` or `extreme`.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Level::Moderate => "moderate",
            Level::Extreme => "extreme",
            Level::FaultFree => "fault-free",
        }
    }
}

/// Every row of the bench in order, with its level: `none` (fault-free)
/// first, then each of [`ROWS`] moderate and extreme.
#[must_use]
pub fn rows_and_levels() -> Vec<(&'static str, Level)> {
    let mut v = vec![("none", Level::FaultFree)];
    for row in ROWS {
        v.push((row, Level::Moderate));
        v.push((row, Level::Extreme));
    }
    v
}

/// The rows of the matrix, in order.
pub const ROWS: [&str; 9] = [
    "spike", "freeze", "drop", "jitter", "payload", "friction", "clock", "resets", "storm",
];

/// One row of the matrix at one level: its faults for a robot, and when
/// they start and clear.
#[derive(Debug, Clone, PartialEq)]
pub struct Case {
    /// The row (one of [`ROWS`]).
    pub row: &'static str,
    /// The level.
    pub level: Level,
    /// The faults, as `--fault` specifications.
    pub specs: Vec<String>,
    /// The first onset (s).
    pub onset: f64,
    /// When the last effect ends (s); the run's end if it never does.
    pub clears: f64,
}

/// Dropped samples over the 10 s from `at`: sample `k` (period `period`)
/// is dropped when `k mod every` is not below `keep`.
fn drops(at: f64, period: f64, every: u64, keep: u64) -> Vec<String> {
    let n = (10.0 / period).round() as u64;
    (0..n)
        .filter(|k| k % every >= keep)
        .map(|k| format!("drop@{}", at + k as f64 * period))
        .collect()
}

/// The faults of one fault row at `level` starting at `at` (s), and when
/// their last effect ends: the building block of every row and of the
/// storm. `friction` is the robot's (right, left) viscous friction.
fn row_faults(
    row: &str,
    moderate: bool,
    at: f64,
    friction: [f64; 2],
    period: f64,
) -> (Vec<String>, f64) {
    let one = |s: String, clears: f64| (vec![s], clears);
    match (row, moderate) {
        ("spike", true) => one(format!("spike@{at},magnitude=40"), at + period),
        ("spike", false) => one(format!("spike@{at},magnitude=1e6,duration=2"), at + 2.0),
        ("freeze", _) => one(format!("freeze@{at},duration=2"), at + 2.0),
        ("drop", true) => (drops(at, period, 5, 4), at + 10.0),
        ("drop", false) => (drops(at, period, 10, 1), at + 10.0),
        ("jitter", true) => one(format!("jitter@{at},amount=0.6,duration=10"), at + 10.0),
        ("jitter", false) => one(format!("jitter@{at},amount=2,duration=10"), at + 10.0),
        ("payload", true) => one(format!("payload@{at},mass=10"), at),
        ("payload", false) => one(format!("payload@{at},mass=100"), at),
        ("friction", m) => {
            let f = if m { 4.0 } else { 10.0 };
            one(
                format!(
                    "friction@{at},right={},left={}",
                    f * friction[0],
                    f * friction[1]
                ),
                at,
            )
        }
        ("clock", true) => one(format!("clock@{at},offset=10"), at),
        ("clock", false) => one(format!("clock@{at},offset=1e9"), at),
        _ => one(format!("reset@{at}"), at),
    }
}

/// The faults of `row` at `level` for a robot with viscous friction
/// `friction` (right, left), a run of `duration` s at period `period`.
#[must_use]
pub fn case(
    row: &'static str,
    level: Level,
    friction: [f64; 2],
    period: f64,
    duration: f64,
) -> Case {
    let moderate = level == Level::Moderate;
    let t = ONSET;
    let (onset, (specs, clears)) = match (row, moderate) {
        ("freeze", false) => (
            0.0,
            (vec![format!("freeze@0,duration={duration}")], duration),
        ),
        ("resets", true) => (1.0, row_faults("resets", true, 1.0, friction, period)),
        ("resets", false) => (
            1.0,
            ((1..=30).map(|k| format!("reset@{k}")).collect(), 30.0),
        ),
        ("storm", _) => {
            // Every row's fault of this level, staggered over 25-35 s (a
            // 2 s freeze at either level; ten resets a second apart when
            // extreme).
            let mut specs = Vec::new();
            for (r, dt) in [
                ("spike", 0.0),
                ("drop", 0.0),
                ("jitter", 0.0),
                ("payload", 2.0),
                ("friction", 2.0),
                ("freeze", 4.0),
                ("clock", 6.0),
            ] {
                specs.extend(row_faults(r, moderate, t + dt, friction, period).0);
            }
            if moderate {
                specs.extend(row_faults("resets", true, t + 8.0, friction, period).0);
            } else {
                specs.extend((0..10).map(|k| format!("reset@{}", t + k as f64)));
            }
            (t, (specs, t + 10.0))
        }
        (r, m) => (t, row_faults(r, m, t, friction, period)),
    };
    Case {
        row,
        level,
        specs,
        onset,
        clears,
    }
}

/// Where a run or a cell stands in the bench: its row, level and
/// controller.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub struct BenchPlace {
    /// The row.
    pub row: &'static str,
    /// The level.
    pub level: Level,
    /// The controller (`ut-dua`, …).
    pub controller: &'static str,
}

impl BenchPlace {
    /// Whether this is the place of `row`, `level` and `controller`.
    #[must_use]
    pub fn is(&self, row: &str, level: Level, controller: &str) -> bool {
        self.row == row && self.level == level && self.controller == controller
    }

    /// Its first three CSV fields: the row, the level's name, the
    /// controller.
    pub(crate) fn fields(&self) -> [String; 3] {
        [
            self.row.to_string(),
            self.level.name().to_string(),
            self.controller.to_string(),
        ]
    }
}

/// The outcome of one run of the bench.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct BenchRun {
    /// Its row, level and controller.
    #[serde(flatten)]
    pub place: BenchPlace,
    /// The seed (= the Monte Carlo trial of the robot).
    pub seed: u64,
    /// Whether the run diverged.
    pub diverged: bool,
    /// Largest position error from the clearing to the end (m; +∞ if diverged).
    pub peak_error: f64,
    /// Time from the clearing until the position error stays below 5 cm (s).
    pub recovery: Option<f64>,
    /// Whether a health counter rose more than in the fault-free run.
    pub flagged: bool,
    /// The counters of [`FLAG_COUNTERS`] that rose more from the onset to
    /// the end than in the fault-free run (`gated+gate_reopened`; empty: none).
    pub flags: String,
    /// Alarms of the gradual-change detector from the onset to the end
    /// (the fault-free row: the whole run).
    pub plant_changes: u64,
    /// Time from the onset to the first of them (s).
    pub plant_change_delay: Option<f64>,
}

/// One cell of the bench: a row and level, one controller, every seed.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct BenchCell {
    /// Its row, level and controller.
    #[serde(flatten)]
    pub place: BenchPlace,
    /// Seeds run.
    pub seeds: u64,
    /// Runs that diverged.
    pub diverged: u64,
    /// Median peak error over the runs that did not diverge (m).
    pub peak_error_median: Option<f64>,
    /// Largest peak error over the runs that did not diverge (m).
    pub peak_error_max: Option<f64>,
    /// Median recovery time over the runs that recovered (s).
    pub recovery_median: Option<f64>,
    /// Runs that recovered.
    pub recovered: u64,
    /// Runs that raised a flag.
    pub flagged: u64,
}

impl BenchCell {
    /// Whether the cell meets the bench's goal: no divergence and a raised
    /// flag on every seed.
    #[must_use]
    pub fn meets_goal(&self) -> bool {
        self.diverged == 0 && (self.place.level == Level::FaultFree || self.flagged == self.seeds)
    }
}

/// The whole bench.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FaultBench {
    /// The controllers, in column order.
    pub controllers: Vec<&'static str>,
    /// The blind stop every run had (`controller.blind_stop`, s; `None`:
    /// off, the default).
    pub blind_stop: Option<f64>,
    /// Seeds per cell.
    pub seeds: u64,
    /// Every run.
    pub runs: Vec<BenchRun>,
    /// Every cell, row-major (row, level, controller).
    pub cells: Vec<BenchCell>,
}

/// The scenario of seed `seed`: `base` with the robust layers, that seed,
/// and the robot of Monte Carlo trial `seed`.
fn seed_scenario(base: &Scenario, seed: u64) -> Result<Scenario> {
    let mut s = base.clone();
    s.simulation.seed = seed;
    s.controller.safety = dualctl_sim::SafetyPreset::Robust;
    crate::compare::trial_scenario(&s)
}

/// What a bench scenario's `faults` must be: none (see [`prepare`]).
pub const FAULTS_ALLOWED: &str = "empty in a faultbench scenario: the bench's matrix sets every cell's faults, and its `none` row must stay fault-free as the reference the flags are measured against (run the scenario with `montecarlo`, `compare` or `simulate` to apply its faults)";

/// Checks that `base` sets nothing the bench would ignore or replace. Each
/// seed `s` of the bench runs with `simulation.seed = s`, the robot drawn
/// from that seed (`robot.load_mass`, `robot.load_offset` and
/// `robot.friction` replaced by the draw from `[randomisation]`), zero
/// initial error and the robust protection layers (whatever
/// `controller.safety` says: the bench is about them); its controllers and
/// seeds are its own arguments, not `[montecarlo]`, and `[experiment]`
/// configures another command. A `base` whose value of any of the keys
/// replaced or sections ignored differs from the default is refused,
/// naming the key, rather than silently run without it (a value equal to
/// the default cannot be told from an unset one, and changes nothing).
/// Every other key of `[robot]`, `[nominal]`, `[randomisation]`,
/// `[controller]`, `[trajectory]` and `[simulation]` applies to every
/// cell.
pub fn check_unused_settings(base: &Scenario) -> Result<()> {
    let d = Scenario::default();
    let refuse = |key: &str, value: String, allowed: String, why: &str| {
        Err(StudyError::Config(crate::config::ConfigError {
            key: key.into(),
            value,
            allowed: format!("{allowed} in a faultbench scenario: {why}"),
        }))
    };
    for (section, set, why) in [
        (
            "montecarlo",
            base.montecarlo != d.montecarlo,
            "the bench's controllers (baselines included) and seeds are its own `controllers` and `seeds` arguments",
        ),
        (
            "experiment",
            base.experiment != d.experiment,
            "[experiment] configures `dualctl experiment`",
        ),
    ] {
        if set {
            return refuse(section, format!("[{section}]"), "left at its defaults".into(), why);
        }
    }
    if base.simulation.seed != d.simulation.seed {
        return refuse(
            "simulation.seed",
            base.simulation.seed.to_string(),
            format!("{} (the default)", d.simulation.seed),
            "seed s of the bench runs with simulation.seed = s, for s = 0 .. seeds - 1",
        );
    }
    // Each value as the schema's errors show it.
    let text = |v: &[f64]| match v {
        [x] => show_number(*x),
        _ => {
            let items: Vec<String> = v.iter().map(|&x| show_number(x)).collect();
            format!("[{}]", items.join(", "))
        }
    };
    const DRAWN: &str =
        "each seed's robot is drawn from the seed and [randomisation], which replaces it";
    for (key, value, default, why) in [
        (
            "simulation.initial_error",
            &base.simulation.initial_error[..],
            &d.simulation.initial_error[..],
            "every run of the bench starts on the reference",
        ),
        (
            "robot.load_mass",
            core::slice::from_ref(&base.robot.load_mass),
            core::slice::from_ref(&d.robot.load_mass),
            DRAWN,
        ),
        (
            "robot.load_offset",
            core::slice::from_ref(&base.robot.load_offset),
            core::slice::from_ref(&d.robot.load_offset),
            DRAWN,
        ),
        (
            "robot.friction",
            &base.robot.friction[..],
            &d.robot.friction[..],
            DRAWN,
        ),
    ] {
        if value != default {
            return refuse(
                key,
                text(value),
                format!("{} (the default)", text(default)),
                why,
            );
        }
    }
    Ok(())
}

/// Checks `faults`, the faults of case `c`, against one seed's `plan` (a
/// run of `duration` s) as every run checks its own schedule, so that a
/// bench that cannot run is refused before the first run, not part-way.
/// A fault at or after the end means the scenario's run is too short for
/// the matrix (key `trajectory.duration`, with the start of the matrix's
/// last fault); a payload change that leaves an invalid robot is named as
/// the case's fault.
fn check_case(c: &Case, faults: &[Fault], plan: &crate::config::Plan, duration: f64) -> Result<()> {
    let Err(e) = dualctl_sim::faults::check_schedule(faults, &plan.robot, duration) else {
        return Ok(());
    };
    let config = |key: &str, value: String, allowed: String| {
        Err(StudyError::Config(crate::config::ConfigError {
            key: key.into(),
            value,
            allowed,
        }))
    };
    if !faults.iter().any(|f| f.at >= duration - 1e-9) {
        return config(
            "faults",
            e.value,
            format!(
                "{} (the bench's row `{}` at level {})",
                e.allowed,
                c.row,
                c.level.name()
            ),
        );
    }
    // The start of the matrix's last fault, for this run's length.
    let friction = [plan.robot.friction.right, plan.robot.friction.left];
    let latest = ROWS
        .iter()
        .flat_map(|row| {
            [Level::Moderate, Level::Extreme]
                .map(|level| case(row, level, friction, plan.sim().period, duration))
        })
        .flat_map(|c| c.specs)
        .filter_map(|spec| spec.parse::<Fault>().ok())
        .map(|f| f.at)
        .fold(ONSET, f64::max);
    config(
        "trajectory.duration",
        show_number(duration),
        format!(
            "more than {} s in a faultbench scenario, when the bench's last fault starts (this run ends before `{}`, row `{}` at level {})",
            show_number(latest),
            e.fault,
            c.row,
            c.level.name()
        ),
    )
}

/// A validated bench, ready to run: every case's faults parsed and every
/// seed's plan built ([`prepare`]).
#[derive(Debug, Clone)]
pub struct BenchPlan {
    controllers: Vec<ControllerId>,
    custom: CustomControllers,
    seeds: u64,
    threads: Option<usize>,
    plans: Vec<crate::config::Plan>,
    jobs: Vec<(u64, Case, Vec<Fault>, ControllerId)>,
}

/// Whether the bench runs the built-in `kind`: the six adaptive ones
/// ([`ControllerKind::ADAPTIVE`]) and the baselines
/// ([`ControllerKind::BASELINES`]), each behind the same protection layers.
/// NTNA and PTNA are not: they learn nothing, so the bench's question
/// (does a fault corrupt what the controller learns, and is it flagged)
/// has no subject in them.
#[must_use]
pub fn in_bench(kind: ControllerKind) -> bool {
    ControllerKind::ADAPTIVE.contains(&kind) || ControllerKind::BASELINES.contains(&kind)
}

/// A run's controller as the bench names it: a built-in's kind name
/// (`ut-dua`), a registered controller's name.
#[must_use]
pub fn bench_name(id: ControllerId) -> &'static str {
    match id {
        ControllerId::Builtin(k) => k.name(),
        ControllerId::Custom(n) => n,
    }
}

/// Validates the bench: every case of [`ROWS`] at both levels for each of
/// `controllers` on `seeds` seeds of `base` (the demanding trajectory and
/// the defaults unless `base` says otherwise), on `threads` workers. Nothing
/// runs and nothing is written. A `base` with `faults` is refused (key
/// `faults`, [`FAULTS_ALLOWED`]): adding them to every cell would put
/// them in the fault-free row the flags are measured against and mix them
/// into each row's own fault, so no cell would measure what its row says.
pub fn prepare(
    base: &Scenario,
    controllers: &[ControllerKind],
    seeds: u64,
    threads: Option<usize>,
) -> Result<BenchPlan> {
    prepare_with(base, controllers, &CustomControllers::new(), seeds, threads)
}

/// [`prepare`] with the controllers `custom` registered: each runs every
/// case after the built-in `controllers` (its column after theirs, the
/// custom names sorted), on the same robot, noise, reference and `ẑ₀` as
/// they do (its [`TrialContext`]: trial and seed `s`, the seed's robot).
///
/// The bench treats it as it treats a built-in, with two differences that
/// follow from dualctl knowing nothing inside it: a `reset` fault does not
/// reach it (the `resets` rows then measure a fault-free run), and it is
/// *flagged* only through the health counters it reports itself in
/// [`StepDiagnostics::counters`](dualctl_core::StepDiagnostics) (a
/// controller that reports none, `StepDiagnostics::not_adaptive()`, is
/// never flagged: its cells then show `flag 0/n`).
pub fn prepare_with(
    base: &Scenario,
    controllers: &[ControllerKind],
    custom: &CustomControllers,
    seeds: u64,
    threads: Option<usize>,
) -> Result<BenchPlan> {
    crate::config::check_threads(threads)?;
    check_unused_settings(base)?;
    if !base.faults.is_empty() {
        let list: Vec<String> = base.faults.iter().map(|f| format!("\"{f}\"")).collect();
        return Err(StudyError::Config(crate::config::ConfigError {
            key: "faults".into(),
            value: format!("[{}]", list.join(", ")),
            allowed: FAULTS_ALLOWED.into(),
        }));
    }
    if let Some(k) = controllers.iter().find(|k| !in_bench(**k)) {
        return Err(StudyError::Config(crate::config::ConfigError {
            key: "controllers".into(),
            value: k.name().into(),
            allowed: format!(
                "adaptive ({}) or a baseline ({})",
                ControllerKind::ADAPTIVE.map(|k| k.name()).join(", "),
                ControllerKind::BASELINES.map(|k| k.name()).join(", ")
            ),
        }));
    }
    if let Some(k) = controllers
        .iter()
        .enumerate()
        .find_map(|(i, k)| controllers[..i].contains(k).then_some(k))
    {
        return Err(StudyError::Config(crate::config::ConfigError {
            key: "controllers".into(),
            value: k.name().into(),
            allowed: "each controller once".into(),
        }));
    }
    if controllers.is_empty() && custom.is_empty() {
        return Err(StudyError::Config(crate::config::ConfigError {
            key: "controllers".into(),
            value: "[]".into(),
            allowed: "at least one controller".into(),
        }));
    }
    let mut ids: Vec<ControllerId> = controllers.iter().map(|&k| k.into()).collect();
    let mut names: Vec<ControllerId> = custom.iter().map(|(id, _)| id).collect();
    names.sort_unstable();
    ids.extend(names);
    if !(1..=1000).contains(&seeds) {
        return Err(StudyError::Config(crate::config::ConfigError {
            key: "seeds".into(),
            value: seeds.to_string(),
            allowed: "in [1, 1000]".into(),
        }));
    }
    let mut jobs = Vec::new();
    let mut plans = Vec::new();
    for seed in 0..seeds {
        let plan = seed_scenario(base, seed)?.build()?;
        let friction = [plan.robot.friction.right, plan.robot.friction.left];
        let (period, duration) = (plan.sim().period, plan.sim().duration);
        for row in ROWS {
            for level in [Level::Moderate, Level::Extreme] {
                let c = case(row, level, friction, period, duration);
                let faults = c
                    .specs
                    .iter()
                    .map(|s| {
                        s.parse::<Fault>().map_err(|e| {
                            StudyError::Config(crate::config::ConfigError {
                                key: "faults".into(),
                                value: format!("\"{s}\""),
                                allowed: e.message,
                            })
                        })
                    })
                    .collect::<Result<Vec<_>>>()?;
                check_case(&c, &faults, &plan, duration)?;
                for &id in &ids {
                    jobs.push((seed, c.clone(), faults.clone(), id));
                }
            }
        }
        plans.push(plan);
    }
    Ok(BenchPlan {
        controllers: ids,
        custom: custom.clone(),
        seeds,
        threads,
        plans,
        jobs,
    })
}

impl BenchPlan {
    /// The number of runs (the cases and one fault-free run per seed and
    /// controller).
    #[must_use]
    pub fn runs(&self) -> u64 {
        (self.jobs.len() + self.plans.len() * self.controllers.len()) as u64
    }

    /// Runs the bench, calling `progress(done, total)` after each run.
    pub fn run(&self, progress: &(dyn Fn(u64, u64) + Sync)) -> Result<FaultBench> {
        run_plan(self, progress)
    }
}

/// The run of `id` on the plan of one seed with `faults` (a `reset` fault
/// redraws a built-in's estimate; it does not reach a custom controller).
fn run_one(
    plan: &crate::config::Plan,
    id: ControllerId,
    custom: &CustomControllers,
    faults: &[Fault],
) -> Result<SimResult> {
    match id {
        ControllerId::Builtin(kind) => crate::simulate::run(plan, kind, faults),
        ControllerId::Custom(_) => {
            let factory = custom
                .iter()
                .find(|(i, _)| *i == id)
                .map(|(_, f)| Arc::clone(f))
                .ok_or_else(|| {
                    StudyError::Config(crate::config::ConfigError {
                        key: "controllers".into(),
                        value: id.label().into(),
                        allowed: "a registered controller".into(),
                    })
                })?;
            dualctl_sim::with_neurons!(plan.settings.neurons, run_custom(plan, &*factory, faults))?
        }
    }
}

fn run_custom<const L: usize, const N: usize>(
    plan: &crate::config::Plan,
    factory: &dyn ControllerFactory,
    faults: &[Fault],
) -> Result<SimResult> {
    let sim = plan.sim();
    let z0 = plan.settings.prior_draw::<N>(sim.seed);
    let ctx = TrialContext {
        trial: sim.seed,
        seed: sim.seed,
        robot: &plan.robot,
        nominal: &plan.settings.nominal,
        settings: &plan.settings,
        period: sim.period,
        z0: z0.as_slice(),
    };
    let mut c = factory.build(&ctx);
    Ok(dualctl_sim::simulate_with(
        &plan.robot,
        c.as_mut(),
        &plan.trajectory,
        &sim,
        faults,
        &mut |_, _| {},
    )?)
}

/// [`prepare`] and [`BenchPlan::run`] in one call.
pub fn run(
    base: &Scenario,
    controllers: &[ControllerKind],
    seeds: u64,
    threads: Option<usize>,
    progress: &(dyn Fn(u64, u64) + Sync),
) -> Result<FaultBench> {
    prepare(base, controllers, seeds, threads)?.run(progress)
}

fn run_plan(bench: &BenchPlan, progress: &(dyn Fn(u64, u64) + Sync)) -> Result<FaultBench> {
    let BenchPlan {
        controllers,
        custom,
        seeds,
        threads,
        plans,
        jobs,
    } = bench;
    let (seeds, threads) = (*seeds, *threads);
    let baselines: Vec<(u64, ControllerId)> = (0..seeds)
        .flat_map(|s| controllers.iter().map(move |&k| (s, k)))
        .collect();
    let total = (jobs.len() + baselines.len()) as u64;
    let done = AtomicU64::new(0);
    let tick = || progress(done.fetch_add(1, Ordering::SeqCst) + 1, total);
    let pool = crate::journal::thread_pool(threads)?;
    let (base_runs, fault_runs) = pool.install(|| -> Result<_> {
        let base_runs: Vec<SimResult> = baselines
            .par_iter()
            .map(|&(seed, kind)| {
                let r = run_one(&plans[seed as usize], kind, custom, &[]);
                tick();
                r
            })
            .collect::<Result<_>>()?;
        let fault_runs: Vec<SimResult> = jobs
            .par_iter()
            .map(|(seed, _, faults, kind)| {
                let r = run_one(&plans[*seed as usize], *kind, custom, faults);
                tick();
                r
            })
            .collect::<Result<_>>()?;
        Ok((base_runs, fault_runs))
    })?;
    let baseline = |seed: u64, kind: ControllerId| {
        let i = baselines
            .iter()
            .position(|&(s, k)| s == seed && k == kind)
            .unwrap_or(0);
        &base_runs[i]
    };
    let fault_free = baselines.iter().zip(&base_runs).map(|(&(seed, kind), r)| {
        let end = plans[seed as usize].sim().duration;
        let (peak_error, recovery) = after_clearing(r, 0.0, end);
        let (plant_changes, plant_change_delay) = plant_alarms(r, 0.0);
        BenchRun {
            place: BenchPlace {
                row: "none",
                level: Level::FaultFree,
                controller: bench_name(kind),
            },
            seed,
            diverged: r.diverged,
            peak_error,
            recovery,
            flagged: false,
            flags: String::new(),
            plant_changes,
            plant_change_delay,
        }
    });
    let runs: Vec<BenchRun> = fault_free.collect::<Vec<_>>();
    let runs: Vec<BenchRun> = runs
        .into_iter()
        .chain(jobs.iter().zip(&fault_runs).map(|((seed, c, _, kind), r)| {
            let end = plans[*seed as usize].sim().duration;
            let (peak_error, recovery) = after_clearing(r, c.clears, end);
            let flags = raised(
                &rise_after(r, c.onset),
                &rise_after(baseline(*seed, *kind), c.onset),
            );
            let (plant_changes, plant_change_delay) = plant_alarms(r, c.onset);
            BenchRun {
                place: BenchPlace {
                    row: c.row,
                    level: c.level,
                    controller: bench_name(*kind),
                },
                seed: *seed,
                diverged: r.diverged,
                peak_error,
                recovery,
                flagged: !flags.is_empty(),
                flags,
                plant_changes,
                plant_change_delay,
            }
        }))
        .collect();
    let mut cells = Vec::new();
    for (row, level) in rows_and_levels() {
        for kind in controllers {
            let mine: Vec<&BenchRun> = runs
                .iter()
                .filter(|r| r.place.is(row, level, bench_name(*kind)))
                .collect();
            let alive: Vec<f64> = mine
                .iter()
                .filter(|r| !r.diverged)
                .map(|r| r.peak_error)
                .collect();
            let recoveries: Vec<f64> = mine.iter().filter_map(|r| r.recovery).collect();
            cells.push(BenchCell {
                place: BenchPlace {
                    row,
                    level,
                    controller: bench_name(*kind),
                },
                seeds: mine.len() as u64,
                diverged: mine.iter().filter(|r| r.diverged).count() as u64,
                peak_error_max: alive.iter().copied().reduce(f64::max),
                peak_error_median: median(alive),
                recovered: recoveries.len() as u64,
                recovery_median: median(recoveries),
                flagged: mine.iter().filter(|r| r.flagged).count() as u64,
            });
        }
    }
    let blind_stop = plans
        .first()
        .map(|p| p.scenario.controller.blind_stop)
        .filter(|s| *s != 0.0);
    Ok(FaultBench {
        controllers: controllers.iter().copied().map(bench_name).collect(),
        blind_stop,
        seeds,
        runs,
        cells,
    })
}

#[cfg(test)]
mod tests;
