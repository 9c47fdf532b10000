//! The fault bench (`dualctl faultbench`): a fixed, documented matrix of
//! faults × the six adaptive controllers under the `robust` protection
//! layers, on the demanding trajectory, each cell run on [`SEEDS`] seeds.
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

use crate::config::Scenario;
use crate::error::{Result, StudyError};
use crate::output::{write_atomic, write_csv};
use dualctl_core::FaultCounters;
use dualctl_plot::{Figure, HeatmapPanel};
use dualctl_sim::{ControllerKind, Fault, SimResult};
use rayon::prelude::*;
use serde::Serialize;
use std::fmt::Write as _;
use std::path::Path;
use std::sync::atomic::{AtomicU64, Ordering};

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

/// The outcome of one run of the bench.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct BenchRun {
    /// The row.
    pub row: &'static str,
    /// The level.
    pub level: Level,
    /// The controller (`ut-dua`, …).
    pub controller: &'static str,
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
    /// The row.
    pub row: &'static str,
    /// The level.
    pub level: Level,
    /// The controller.
    pub controller: &'static str,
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
        self.diverged == 0 && (self.level == Level::FaultFree || self.flagged == self.seeds)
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

/// The health counters that flag a fault (all but `saturated`), by name.
pub const FLAG_COUNTERS: [&str; 19] = [
    "bad_measurement",
    "dropped",
    "frozen",
    "gated",
    "gate_reopened",
    "numerical",
    "timing",
    "gain_suspect",
    "law_singular",
    "torque_fault",
    "covariance",
    "resets",
    "resyncs",
    "hold_expired",
    "pose_rejected",
    "estimate_resets",
    "clipped",
    "blind_stops",
    "plant_changes",
];

/// The counts of [`FLAG_COUNTERS`], in order (an exhaustive destructuring:
/// a new counter must be listed).
fn flag_counts(c: &FaultCounters) -> [u64; 19] {
    let FaultCounters {
        bad_measurement,
        dropped,
        frozen,
        gated,
        gate_reopened,
        numerical,
        timing,
        saturated: _,
        gain_suspect,
        law_singular,
        torque_fault,
        covariance,
        resets,
        resyncs,
        hold_expired,
        pose_rejected,
        estimate_resets,
        clipped,
        blind_stops,
        plant_changes,
    } = *c;
    [
        bad_measurement,
        dropped,
        frozen,
        gated,
        gate_reopened,
        numerical,
        timing,
        gain_suspect,
        law_singular,
        torque_fault,
        covariance,
        resets,
        resyncs,
        hold_expired,
        pose_rejected,
        estimate_resets,
        clipped,
        blind_stops,
        plant_changes,
    ]
}

/// The rise of each of [`FLAG_COUNTERS`] from `onset` to the end of `r`.
fn rise_after(r: &SimResult, onset: f64) -> [u64; 19] {
    let at = |pred: &dyn Fn(f64) -> bool| {
        r.records
            .iter()
            .rev()
            .find(|s| pred(s.t))
            .map_or([0; 19], |s| flag_counts(&s.diagnostics.counters))
    };
    let before = at(&|t| t < onset - 1e-9);
    let end = at(&|_| true);
    core::array::from_fn(|i| end[i].saturating_sub(before[i]))
}

/// The counters that rose more in `fault` than in `baseline`, joined by `+`.
fn raised(fault: &[u64; 19], baseline: &[u64; 19]) -> String {
    FLAG_COUNTERS
        .iter()
        .zip(fault.iter().zip(baseline))
        .filter(|(_, (f, b))| f > b)
        .map(|(name, _)| *name)
        .collect::<Vec<_>>()
        .join("+")
}

/// The gradual-change alarms of `r` from `onset` on, and the time from
/// `onset` to the first.
fn plant_alarms(r: &SimResult, onset: f64) -> (u64, Option<f64>) {
    let after = r.records.iter().filter(|s| s.t >= onset - 1e-9);
    let (mut n, mut first) = (0, None);
    for s in after {
        if s.diagnostics.plant_change {
            n += 1;
            first = first.or(Some(s.t - onset));
        }
    }
    (n, first)
}

fn position_error(s: &dualctl_sim::StepRecord) -> f64 {
    (s.reference[0] - s.pose[0]).hypot(s.reference[1] - s.pose[1])
}

/// Peak error after `clears` and the recovery time of `r`.
fn after_clearing(r: &SimResult, clears: f64, end: f64) -> (f64, Option<f64>) {
    if r.diverged {
        return (f64::INFINITY, None);
    }
    // A fault that never clears: the whole run counts.
    let from = if clears >= end - 1e-9 { 0.0 } else { clears };
    let after: Vec<_> = r.records.iter().filter(|s| s.t >= from - 1e-9).collect();
    let peak = after
        .iter()
        .map(|s| position_error(s))
        .fold(0.0_f64, f64::max);
    if clears >= end - 1e-9 {
        return (peak, None);
    }
    // The last instant outside the band; recovered if it is not the end.
    let last_out = after.iter().rposition(|s| {
        position_error(s).partial_cmp(&RECOVERY_BAND) != Some(std::cmp::Ordering::Less)
    });
    let recovery = match last_out {
        None => Some(0.0),
        Some(i) if i + 1 < after.len() => Some(after[i + 1].t - clears),
        Some(_) => None,
    };
    (peak, recovery)
}

fn median(mut v: Vec<f64>) -> Option<f64> {
    if v.is_empty() {
        return None;
    }
    v.sort_by(f64::total_cmp);
    let n = v.len();
    Some(if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    })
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

/// A validated bench, ready to run: every case's faults parsed and every
/// seed's plan built ([`prepare`]).
#[derive(Debug, Clone)]
pub struct BenchPlan {
    controllers: Vec<ControllerKind>,
    seeds: u64,
    threads: Option<usize>,
    plans: Vec<crate::config::Plan>,
    jobs: Vec<(u64, Case, Vec<Fault>, ControllerKind)>,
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
    crate::config::check_threads(threads)?;
    if !base.faults.is_empty() {
        let list: Vec<String> = base.faults.iter().map(|f| format!("\"{f}\"")).collect();
        return Err(StudyError::Config(crate::config::ConfigError {
            key: "faults".into(),
            value: format!("[{}]", list.join(", ")),
            allowed: FAULTS_ALLOWED.into(),
        }));
    }
    if let Some(k) = controllers
        .iter()
        .find(|k| !ControllerKind::ADAPTIVE.contains(k))
    {
        return Err(StudyError::Config(crate::config::ConfigError {
            key: "controllers".into(),
            value: k.name().into(),
            allowed: format!(
                "adaptive ({})",
                ControllerKind::ADAPTIVE.map(|k| k.name()).join(", ")
            ),
        }));
    }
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
        let (period, duration) = (plan.sim.period, plan.sim.duration);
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
                for &kind in controllers {
                    jobs.push((seed, c.clone(), faults.clone(), kind));
                }
            }
        }
        plans.push(plan);
    }
    Ok(BenchPlan {
        controllers: controllers.to_vec(),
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
        seeds,
        threads,
        plans,
        jobs,
    } = bench;
    let (seeds, threads) = (*seeds, *threads);
    let baselines: Vec<(u64, ControllerKind)> = (0..seeds)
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
                let r = crate::simulate::run(&plans[seed as usize], kind, &[]);
                tick();
                r
            })
            .collect::<Result<_>>()?;
        let fault_runs: Vec<SimResult> = jobs
            .par_iter()
            .map(|(seed, _, faults, kind)| {
                let r = crate::simulate::run(&plans[*seed as usize], *kind, faults);
                tick();
                r
            })
            .collect::<Result<_>>()?;
        Ok((base_runs, fault_runs))
    })?;
    let baseline = |seed: u64, kind: ControllerKind| {
        let i = baselines
            .iter()
            .position(|&(s, k)| s == seed && k == kind)
            .unwrap_or(0);
        &base_runs[i]
    };
    let fault_free = baselines.iter().zip(&base_runs).map(|(&(seed, kind), r)| {
        let end = plans[seed as usize].sim.duration;
        let (peak_error, recovery) = after_clearing(r, 0.0, end);
        let (plant_changes, plant_change_delay) = plant_alarms(r, 0.0);
        BenchRun {
            row: "none",
            level: Level::FaultFree,
            controller: kind.name(),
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
            let end = plans[*seed as usize].sim.duration;
            let (peak_error, recovery) = after_clearing(r, c.clears, end);
            let flags = raised(
                &rise_after(r, c.onset),
                &rise_after(baseline(*seed, *kind), c.onset),
            );
            let (plant_changes, plant_change_delay) = plant_alarms(r, c.onset);
            BenchRun {
                row: c.row,
                level: c.level,
                controller: kind.name(),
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
                .filter(|r| r.row == row && r.level == level && r.controller == kind.name())
                .collect();
            let alive: Vec<f64> = mine
                .iter()
                .filter(|r| !r.diverged)
                .map(|r| r.peak_error)
                .collect();
            let recoveries: Vec<f64> = mine.iter().filter_map(|r| r.recovery).collect();
            cells.push(BenchCell {
                row,
                level,
                controller: kind.name(),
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
        controllers: controllers.iter().map(ControllerKind::name).collect(),
        blind_stop,
        seeds,
        runs,
        cells,
    })
}

/// The header of `faultbench.csv`.
pub const CELLS_HEADER: [&str; 10] = [
    "fault",
    "level",
    "controller",
    "seeds",
    "diverged",
    "peak_error_median_m",
    "peak_error_max_m",
    "recovery_median_s",
    "recovered",
    "flagged",
];

/// The header of `faultbench-runs.csv`.
pub const RUNS_HEADER: [&str; 11] = [
    "fault",
    "level",
    "controller",
    "seed",
    "diverged",
    "peak_error_m",
    "recovery_s",
    "flagged",
    "flags",
    "plant_changes",
    "plant_change_delay_s",
];

/// The paper's name (`UT-DUA`) of a controller named `ut-dua`.
fn label(name: &str) -> &str {
    name.parse::<ControllerKind>().map_or(name, |k| k.label())
}

fn opt(v: Option<f64>) -> String {
    v.map(|x| x.to_string()).unwrap_or_default()
}

impl FaultBench {
    /// ` with a blind stop of 0.5 s` when the runs had one, else nothing.
    fn blind_stop_note(&self) -> String {
        self.blind_stop
            .map_or_else(String::new, |s| format!(" with a blind stop of {s} s"))
    }

    /// The cell of `row`, `level` and `controller`.
    #[must_use]
    pub fn cell(&self, row: &str, level: Level, controller: &str) -> Option<&BenchCell> {
        self.cells
            .iter()
            .find(|c| c.row == row && c.level == level && c.controller == controller)
    }

    /// The short text of a cell: `3/20 div` or `0.12 m, 1.4 s` (peak error,
    /// recovery; `never` when fewer than half the runs recovered), with ` ·
    /// no flag` when some run raised none.
    #[must_use]
    pub fn cell_text(c: &BenchCell) -> String {
        let mut s = if c.diverged > 0 {
            format!("{}/{} div", c.diverged, c.seeds)
        } else {
            let peak = c
                .peak_error_median
                .map_or("-".into(), |p| format!("{p:.2} m"));
            let rec = if 2 * c.recovered >= c.seeds {
                c.recovery_median
                    .map_or("-".into(), |r| format!("{r:.1} s"))
            } else {
                "never".to_string()
            };
            format!("{peak}, {rec}")
        };
        if c.flagged < c.seeds && c.level != Level::FaultFree {
            let _ = write!(s, ", flag {}/{}", c.flagged, c.seeds);
        }
        s
    }

    /// The severity of a cell for the heat map: 1 if a run diverged, 0.5 if
    /// a run raised no flag or fewer than half recovered, 0 otherwise.
    #[must_use]
    pub fn severity(c: &BenchCell) -> f64 {
        if c.diverged > 0 {
            1.0
        } else if (c.flagged < c.seeds && c.level != Level::FaultFree) || 2 * c.recovered < c.seeds
        {
            0.5
        } else {
            0.0
        }
    }

    /// The table as Markdown (rows × controllers, [`cell_text`](Self::cell_text)).
    #[must_use]
    pub fn table_markdown(&self) -> String {
        let mut s = String::from("| fault | level |");
        for c in &self.controllers {
            let _ = write!(s, " {} |", label(c));
        }
        s.push_str("\n|---|---|");
        s.push_str(&"---|".repeat(self.controllers.len()));
        s.push('\n');
        for (row, level) in rows_and_levels() {
            let _ = write!(s, "| {row} | {} |", level.name());
            for c in &self.controllers {
                let text = self
                    .cell(row, level, c)
                    .map_or_else(String::new, Self::cell_text);
                let _ = write!(s, " {text} |");
            }
            s.push('\n');
        }
        s
    }

    /// The heat map figure.
    #[must_use]
    pub fn figure(&self) -> Figure {
        let rows: Vec<String> = rows_and_levels()
            .iter()
            .map(|(r, l)| format!("{r}, {}", l.name()))
            .collect();
        let columns: Vec<String> = self
            .controllers
            .iter()
            .map(|c| label(c).to_string())
            .collect();
        let mut values = Vec::new();
        let mut labels = Vec::new();
        for (row, level) in rows_and_levels() {
            let cells: Vec<Option<&BenchCell>> = self
                .controllers
                .iter()
                .map(|c| self.cell(row, level, c))
                .collect();
            values.push(
                cells
                    .iter()
                    .map(|c| c.map_or(f64::NAN, Self::severity))
                    .collect(),
            );
            labels.push(
                cells
                    .iter()
                    .map(|c| c.map_or_else(String::new, Self::cell_text))
                    .collect(),
            );
        }
        Figure::new(format!(
            "Fault bench: robust layers{}, demanding trajectory, {} seeds per cell",
            self.blind_stop_note(),
            self.seeds
        ))
        .with_columns(1)
        .with_panel_size(1200, 760)
        .with_panel(
            HeatmapPanel::new(
                "median peak position error after the fault clears, median time back within 5 cm",
                rows,
                columns,
            )
            .with_cells(values, labels)
            .with_caption(
                "green: no divergence, every run flagged, most recovered; yellow: a run not flagged or most not recovered; red: a run diverged",
            ),
        )
    }

    /// Writes `faultbench.csv` (the cells), `faultbench-runs.csv` (every
    /// run), `faultbench.md` (the table and the definitions) and the heat map
    /// `faultbench.{svg,png}` into `dir`.
    pub fn write(&self, dir: &Path) -> Result<()> {
        write_csv(
            &dir.join("faultbench.csv"),
            &CELLS_HEADER,
            self.cells.iter().map(|c| {
                [
                    c.row.to_string(),
                    c.level.name().to_string(),
                    c.controller.to_string(),
                    c.seeds.to_string(),
                    c.diverged.to_string(),
                    opt(c.peak_error_median),
                    opt(c.peak_error_max),
                    opt(c.recovery_median),
                    c.recovered.to_string(),
                    c.flagged.to_string(),
                ]
            }),
        )?;
        write_csv(
            &dir.join("faultbench-runs.csv"),
            &RUNS_HEADER,
            self.runs.iter().map(|r| {
                [
                    r.row.to_string(),
                    r.level.name().to_string(),
                    r.controller.to_string(),
                    r.seed.to_string(),
                    u8::from(r.diverged).to_string(),
                    if r.peak_error.is_finite() {
                        r.peak_error.to_string()
                    } else {
                        "inf".to_string()
                    },
                    opt(r.recovery),
                    u8::from(r.flagged).to_string(),
                    r.flags.clone(),
                    r.plant_changes.to_string(),
                    opt(r.plant_change_delay),
                ]
            }),
        )?;
        let mut md = String::from("# Fault bench\n\n");
        let _ = writeln!(
            md,
            "Six adaptive controllers under the robust protection layers{} on the demanding trajectory; {} seeds per cell (seed s: the robot of Monte Carlo trial s, its noise and initial estimate). Faults start at {ONSET} s unless the row says otherwise (the matrix: `dualctl_study::faultbench`). A cell gives the median peak position error from the instant the fault clears to the end, the median time from the clearing until the error stays within {} cm (`never`: fewer than half the runs settled), `k/{} div` when runs diverged, and `flag k/{}` when only k runs raised a health flag beyond the fault-free run's.\n",
            self.blind_stop_note(),
            self.seeds,
            RECOVERY_BAND * 100.0,
            self.seeds,
            self.seeds
        );
        md.push_str(&self.table_markdown());
        let goal = self
            .cells
            .iter()
            .filter(|c| c.level == Level::Moderate)
            .filter(|c| !c.meets_goal())
            .count();
        let _ = writeln!(
            md,
            "\nModerate cells missing the goal (no divergence, every run flagged): {goal}.\n\n![heat map](faultbench.png)"
        );
        write_atomic(&dir.join("faultbench.md"), md.as_bytes())?;
        crate::output::save_figure(&self.figure(), &dir.join("faultbench"))?;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_matrix_has_both_levels_of_every_row_and_parses() {
        for row in ROWS {
            for level in [Level::Moderate, Level::Extreme] {
                let c = case(row, level, [0.25, 0.25], 0.05, 40.0);
                assert!(!c.specs.is_empty(), "{row}");
                assert!(c.clears >= c.onset, "{row}");
                for s in &c.specs {
                    s.parse::<Fault>()
                        .unwrap_or_else(|e| panic!("{row} {level:?}: {s}: {}", e.message));
                }
            }
        }
        // The drop rows drop 20 % and 90 % of the 200 samples of 10 s.
        assert_eq!(
            case("drop", Level::Moderate, [0.1; 2], 0.05, 40.0)
                .specs
                .len(),
            40
        );
        assert_eq!(
            case("drop", Level::Extreme, [0.1; 2], 0.05, 40.0)
                .specs
                .len(),
            180
        );
        assert_eq!(
            case("resets", Level::Extreme, [0.1; 2], 0.05, 40.0)
                .specs
                .len(),
            30
        );
        let f = case("friction", Level::Extreme, [0.1, 0.2], 0.05, 40.0);
        assert_eq!(f.specs, vec!["friction@25,right=1,left=2".to_string()]);
    }

    #[test]
    fn recovery_is_the_time_back_within_the_band_for_good() {
        use dualctl_core::math::Pose;
        let mut r = SimResult {
            records: Vec::new(),
            cost: 0.0,
            partial_cost: 0.0,
            diverged_at: None,
            max_pose_error: 0.0,
            max_torque: 0.0,
            diverged: false,
            steps: 0,
        };
        // Errors 0.01 until 10 s, 0.2 from 10 to 12 s, 0.03 from 12 to 13,
        // 0.06 at 13 s, 0.01 after.
        for k in 0..=400 {
            let t = k as f64 * 0.05;
            let e = if t < 10.0 {
                0.01
            } else if t < 12.0 {
                0.2
            } else if t < 13.0 {
                0.03
            } else if t < 13.05 {
                0.06
            } else {
                0.01
            };
            let mut s = dualctl_sim::StepRecord {
                t,
                pose: Pose::zeros(),
                nu: Default::default(),
                nu_meas: Default::default(),
                reference: Pose::new(e, 0.0, 0.0),
                nu_command: Default::default(),
                torque: Default::default(),
                torque_requested: Default::default(),
                torque_command: Default::default(),
                plant_saturated: false,
                error: Pose::zeros(),
                pose_error: e,
                diagnostics: dualctl_core::StepDiagnostics::not_adaptive(),
            };
            s.diagnostics.counters.gated = u64::from(t >= 11.0);
            r.records.push(s);
        }
        let (peak, rec) = after_clearing(&r, 11.0, 20.0);
        assert_eq!(peak, 0.2);
        assert!((rec.unwrap() - 2.05).abs() < 1e-9, "{rec:?}");
        // Never cleared: whole run, no recovery.
        assert_eq!(after_clearing(&r, 20.0, 20.0), (0.2, None));
        assert_eq!(rise_after(&r, 11.0)[3], 1);
        assert_eq!(rise_after(&r, 12.0), [0; 19]);
        let mut more = [0; 19];
        more[3] = 2;
        more[11] = 1;
        let mut base = [0; 19];
        base[3] = 2;
        assert_eq!(raised(&more, &base), "resets");
        assert_eq!(raised(&base, &base), "");
        r.records[300].diagnostics.plant_change = true;
        r.records[320].diagnostics.plant_change = true;
        let (n, first) = plant_alarms(&r, 11.0);
        assert_eq!(n, 2);
        assert!((first.unwrap() - 4.0).abs() < 1e-9, "{first:?}");
        assert_eq!(plant_alarms(&r, 16.5), (0, None));
        r.diverged = true;
        assert_eq!(after_clearing(&r, 11.0, 20.0), (f64::INFINITY, None));
        assert_eq!(median(vec![3.0, 1.0, 2.0, 10.0]), Some(2.5));
    }
}
