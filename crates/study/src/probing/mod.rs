//! How much the dual laws probe, and when (`dualctl probing`, issue 30).
//!
//! For each trial of a scenario's Monte Carlo study, the dual controller of
//! each scheme (EKF-DUA and UT-DUA, in the scenario's `controller.q3_ratio`)
//! runs probed ([`dualctl_sim::probing`]): at every instant its torque is
//! recorded beside the torques the cautious law (`Q₃ = 0`) and the HCE law
//! (`Q₃ = −Q₁`) would emit from the same state. The run itself is the
//! Monte Carlo's, bit for bit. Per instant
//!
//! ```text
//! probing  p_k = ‖τ_dual,k − τ_CAU,k‖₂,    caution  c_k = ‖τ_CAU,k − τ_HCE,k‖₂   (N m).
//! ```
//!
//! The same trial's cautious run (EKF-CAU, UT-CAU) is run too, so that each
//! trial's paired cost ratio `C_dual / C_CAU` can be set beside its probing.
//!
//! What it reports:
//! - per controller and time bin `[t, t + bin)`, over the trials whose run
//!   did not diverge: the median and quartiles (type 7) of each trial's RMS
//!   probing in the bin, the median RMS caution and torque, and the median
//!   share `RMS p / RMS ‖τ‖` (`probing.csv`);
//! - per trial and controller: the RMS probing, caution and torque over the
//!   whole run, the times by which half and nine tenths of the run's
//!   probing energy `Σ p_k²` was spent, and the costs of the dual and
//!   cautious runs (`probing-trials.csv`);
//! - per controller: the medians of these over the trials, and the paired
//!   comparison dual against cautious (`probing.json`, `probing.md`, the
//!   figure `probing.{svg,png}`).
//!
//! A diverged run is left out of every median (its torques after the
//! plant left the plausible set say nothing about probing) and counted.

use crate::config::{ConfigError, Plan};
use crate::error::{Result, StudyError};
use crate::output::{write_atomic, write_csv};
use dualctl_plot::{Figure, LinePanel, Series};
use dualctl_sim::montecarlo::MonteCarlo;
use dualctl_sim::probing::{probed_trial, ProbingSample};
use dualctl_sim::{simulate_with, AnyController, ControllerKind, SampledReference, TrialSetup};
use serde::Serialize;
use std::fmt::Write as _;
use std::path::Path;
use std::sync::atomic::{AtomicU64, Ordering};

/// The default width of a time bin (s).
pub const BIN: f64 = 1.0;

/// The dual controllers probed, each with the cautious kind of its scheme.
pub const PROBED: [(ControllerKind, ControllerKind); 2] = [
    (ControllerKind::EkfDua, ControllerKind::EkfCau),
    (ControllerKind::UtDua, ControllerKind::UtCau),
];

/// The header of `probing.csv`.
pub const BINS_HEADER: [&str; 11] = [
    "controller",
    "t_start_s",
    "t_end_s",
    "runs",
    "probing_median_nm",
    "probing_q1_nm",
    "probing_q3_nm",
    "caution_median_nm",
    "torque_median_nm",
    "probing_share_median",
    "probing_over_caution_median",
];

/// The header of `probing-trials.csv`.
pub const TRIALS_HEADER: [&str; 11] = [
    "trial",
    "controller",
    "diverged",
    "probing_rms_nm",
    "caution_rms_nm",
    "torque_rms_nm",
    "probing_half_s",
    "probing_ninety_s",
    "cost",
    "cost_cautious",
    "diverged_cautious",
];

/// A controller as `costs.csv` and `stats.json` spell it (`EKF-DUA`).
fn label<S: serde::Serializer>(k: &ControllerKind, s: S) -> std::result::Result<S::Ok, S::Error> {
    s.serialize_str(k.label())
}

/// One trial's probed run of one dual controller.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TrialProbing {
    /// The trial.
    pub trial: u64,
    /// The dual controller (its label in the files, `EKF-DUA`, as in `costs.csv`).
    #[serde(serialize_with = "label")]
    pub controller: ControllerKind,
    /// Whether the dual run diverged.
    pub diverged: bool,
    /// RMS of `p_k` over the run (N m).
    pub probing_rms: f64,
    /// RMS of `c_k` over the run (N m).
    pub caution_rms: f64,
    /// RMS of `‖τ_dual,k‖` over the run (N m).
    pub torque_rms: f64,
    /// The time by which half of `Σ p_k²` was spent (s; `None`: no probing).
    pub probing_half: Option<f64>,
    /// The time by which nine tenths of `Σ p_k²` was spent (s).
    pub probing_ninety: Option<f64>,
    /// The dual run's cost (∞ if it diverged).
    pub cost: f64,
    /// The same trial's cautious run's cost (∞ if it diverged).
    pub cost_cautious: f64,
    /// Whether the cautious run diverged.
    pub diverged_cautious: bool,
    /// Per bin: (RMS p, RMS c, RMS ‖τ‖) over its instants (internal).
    #[serde(skip)]
    bins: Vec<(f64, f64, f64)>,
}

/// One time bin of one controller, over the trials that did not diverge.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ProbingBin {
    /// The dual controller (its label in the files, `EKF-DUA`, as in `costs.csv`).
    #[serde(serialize_with = "label")]
    pub controller: ControllerKind,
    /// The bin's start (s).
    pub t_start: f64,
    /// Its end (s; the last bin ends at the run's last instant).
    pub t_end: f64,
    /// Trials in the medians.
    pub runs: u64,
    /// Median over the trials of the RMS probing in the bin (N m).
    pub probing_median: f64,
    /// Its first quartile.
    pub probing_q1: f64,
    /// Its third quartile.
    pub probing_q3: f64,
    /// Median RMS caution (N m).
    pub caution_median: f64,
    /// Median RMS torque (N m).
    pub torque_median: f64,
    /// Median of RMS p / RMS ‖τ‖ (a bin with zero torque left out).
    pub probing_share_median: f64,
    /// Median of RMS p / RMS c (a bin with no caution left out).
    pub probing_over_caution_median: f64,
}

/// One controller over the whole study.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ProbingSummary {
    /// The dual controller (its label in the files, `EKF-DUA`, as in `costs.csv`).
    #[serde(serialize_with = "label")]
    pub controller: ControllerKind,
    /// Its cautious counterpart (the paired comparison).
    #[serde(serialize_with = "label")]
    pub cautious: ControllerKind,
    /// Trials whose dual run did not diverge.
    pub runs: u64,
    /// Trials whose dual run diverged.
    pub diverged: u64,
    /// Median over the trials of the run's RMS probing (N m).
    pub probing_rms_median: f64,
    /// Median RMS caution (N m).
    pub caution_rms_median: f64,
    /// Median of the trial's RMS p / RMS c.
    pub probing_over_caution_median: f64,
    /// Median of the trial's RMS p / RMS ‖τ‖.
    pub probing_share_median: f64,
    /// Median of the time by which half of the probing energy was spent (s).
    pub probing_half_median: Option<f64>,
    /// Median of the time by which nine tenths was spent (s).
    pub probing_ninety_median: Option<f64>,
    /// Trials in which the dual run costs less than the cautious one (a
    /// diverged run costs ∞; both diverged or equal costs: a tie, not counted).
    pub dual_wins: u64,
    /// Trials not tied.
    pub pairs: u64,
    /// Median of `C_dual / C_CAU` over the trials where neither diverged.
    pub median_ratio: Option<f64>,
}

/// The probing study.
#[derive(Debug, Clone, Serialize)]
pub struct Probing {
    /// Trials.
    pub trials: u64,
    /// The master seed.
    pub seed: u64,
    /// The bin width (s).
    pub bin: f64,
    /// `Q₃ / Q₁` of the dual mode.
    pub q3_ratio: f64,
    /// The study's scenario (as run).
    pub scenario: crate::config::Scenario,
    /// Per controller.
    pub summaries: Vec<ProbingSummary>,
    /// Per controller and bin.
    pub bins: Vec<ProbingBin>,
    /// Per trial and controller (trial order, then EKF before UT).
    #[serde(skip)]
    pub per_trial: Vec<TrialProbing>,
}

/// A probing study ready to run (its settings checked).
#[derive(Debug, Clone)]
pub struct ProbingPlan {
    plan: Plan,
    study: MonteCarlo,
    bin: f64,
    threads: Option<usize>,
}

/// Checks `bin` and the scenario's faults before anything runs.
///
/// # Errors
/// `bin` not finite and positive or longer than the run (keyed `bin`);
/// `montecarlo.baselines` not empty (a baseline has no dual law to probe);
/// a fault schedule a trial cannot take.
pub fn prepare(plan: &Plan, bin: f64, threads: Option<usize>) -> Result<ProbingPlan> {
    let study = crate::montecarlo::study(plan);
    let duration = dualctl_core::ReferenceTrajectory::duration(&study.trajectory);
    if !(bin.is_finite() && bin > 0.0 && bin <= duration) {
        return Err(StudyError::Config(ConfigError {
            key: "bin".into(),
            value: crate::config::show_number(bin),
            allowed: format!(
                "a bin width in seconds, > 0 and <= the run's duration ({duration} s)"
            ),
        }));
    }
    if !study.baselines.is_empty() {
        // A baseline has no dual law to probe: refused rather than dropped.
        let names: Vec<&str> = study.baselines.iter().map(|k| k.name()).collect();
        return Err(StudyError::Config(ConfigError {
            key: "montecarlo.baselines".into(),
            value: format!("[{}]", names.join(", ")),
            allowed: "[] for probing (it runs the dual laws and their cautious modes only; a baseline has no dual law to probe)".into(),
        }));
    }
    crate::montecarlo::check_faults(&study, 0..study.trials)?;
    Ok(ProbingPlan {
        plan: plan.clone(),
        study,
        bin,
        threads,
    })
}

impl ProbingPlan {
    /// Trials to run.
    #[must_use]
    pub fn trials(&self) -> u64 {
        self.study.trials
    }

    /// Runs every trial (in parallel, the result independent of the
    /// threads), calling `progress(done, total)` after each.
    pub fn run(&self, progress: &(dyn Fn(u64, u64) + Sync)) -> Result<Probing> {
        use rayon::prelude::*;
        let total = self.study.trials;
        let done = AtomicU64::new(0);
        progress(0, total);
        let pool = crate::journal::thread_pool(self.threads)?;
        let per: Vec<Vec<TrialProbing>> = pool
            .install(|| {
                (0..total)
                    .into_par_iter()
                    .map(|t| {
                        let rows =
                            dualctl_sim::with_neurons!(self.study.settings.neurons, trial(self, t))
                                .map_err(StudyError::from)??;
                        progress(done.fetch_add(1, Ordering::SeqCst) + 1, total);
                        Ok(rows)
                    })
                    .collect::<Vec<Result<Vec<TrialProbing>>>>()
            })
            // The first failing trial's error, whatever the threads.
            .into_iter()
            .collect::<Result<_>>()?;
        let per_trial: Vec<TrialProbing> = per.into_iter().flatten().collect();
        Ok(Probing {
            trials: total,
            seed: self.study.seed,
            bin: self.bin,
            q3_ratio: self.study.settings.q3_ratio,
            scenario: self.plan.scenario.clone(),
            summaries: PROBED
                .iter()
                .map(|&(d, c)| summary(&per_trial, d, c))
                .collect(),
            bins: PROBED
                .iter()
                .flat_map(|&(d, _)| bins(&per_trial, d, self.bin, self.duration()))
                .collect(),
            per_trial,
        })
    }

    fn duration(&self) -> f64 {
        dualctl_core::ReferenceTrajectory::duration(&self.study.trajectory)
    }
}

/// Trial `index`: each dual controller probed, and its scheme's cautious run.
fn trial<const L: usize, const N: usize>(p: &ProbingPlan, index: u64) -> Result<Vec<TrialProbing>> {
    let s = &p.study;
    let setup = TrialSetup::<N>::new(s.seed, index, &s.ranges, &s.settings, &s.trajectory, &s.sim)?;
    let reference = SampledReference::new(&s.trajectory, setup.sim.period, setup.sim.duration)?;
    PROBED
        .iter()
        .map(|&(dual, cautious)| {
            let (run, samples) =
                probed_trial::<L, N>(dual, &setup, &s.settings, &reference, &s.faults)?;
            let mut c =
                AnyController::<L, N>::build(cautious, &s.settings, &setup.robot, setup.z0)?;
            let cau = simulate_with(
                &setup.robot,
                &mut c,
                &reference,
                &setup.sim,
                &s.faults,
                &mut |c: &mut AnyController<L, N>, rng| {
                    c.reset_to_prior(&s.settings, rng);
                },
            )?;
            Ok(measure(
                index,
                dual,
                &samples,
                setup.sim.period,
                p.bin,
                p.duration(),
                (run.cost, run.diverged),
                (cau.cost, cau.diverged),
            ))
        })
        .collect()
}

/// The bins of a run of `duration` s: `⌈duration / bin⌉` (at least one).
fn bin_count(bin: f64, duration: f64) -> usize {
    ((duration / bin).ceil() as usize).max(1)
}

fn rms(sum_sq: f64, n: usize) -> f64 {
    if n == 0 {
        0.0
    } else {
        (sum_sq / n as f64).sqrt()
    }
}

/// The time `k T` of the first instant at which the running sum of `e`
/// reaches `fraction` of its total (`None` for a zero total).
fn spent_by(e: &[f64], fraction: f64, period: f64) -> Option<f64> {
    let total: f64 = e.iter().sum();
    if total <= 0.0 || !total.is_finite() {
        return None;
    }
    let mut sum = 0.0;
    for (k, x) in e.iter().enumerate() {
        sum += x;
        if sum >= fraction * total {
            return Some(k as f64 * period);
        }
    }
    Some((e.len() - 1) as f64 * period)
}

#[allow(clippy::too_many_arguments)]
fn measure(
    trial: u64,
    controller: ControllerKind,
    samples: &[ProbingSample],
    period: f64,
    bin: f64,
    duration: f64,
    (cost, diverged): (f64, bool),
    (cost_cautious, diverged_cautious): (f64, bool),
) -> TrialProbing {
    let nb = bin_count(bin, duration);
    let mut acc = vec![(0.0, 0.0, 0.0, 0usize); nb];
    let (mut p2, mut c2, mut t2) = (0.0, 0.0, 0.0);
    let mut energy = Vec::with_capacity(samples.len());
    for (k, s) in samples.iter().enumerate() {
        let (p, c, t) = (s.probing(), s.caution(), s.torque.norm());
        let b = ((k as f64 * period / bin) as usize).min(nb - 1);
        acc[b].0 += p * p;
        acc[b].1 += c * c;
        acc[b].2 += t * t;
        acc[b].3 += 1;
        p2 += p * p;
        c2 += c * c;
        t2 += t * t;
        energy.push(p * p);
    }
    let n = samples.len();
    TrialProbing {
        trial,
        controller,
        diverged,
        probing_rms: rms(p2, n),
        caution_rms: rms(c2, n),
        torque_rms: rms(t2, n),
        probing_half: spent_by(&energy, 0.5, period),
        probing_ninety: spent_by(&energy, 0.9, period),
        cost,
        cost_cautious,
        diverged_cautious,
        bins: acc
            .iter()
            .map(|&(p, c, t, n)| (rms(p, n), rms(c, n), rms(t, n)))
            .collect(),
    }
}

/// The type-7 `q`-quantile of the finite values of `v` (NaN when none).
fn quantile(v: &[f64], q: f64) -> f64 {
    let finite: Vec<f64> = v.iter().copied().filter(|x| x.is_finite()).collect();
    dualctl_stats::quantile(&finite, q).unwrap_or(f64::NAN)
}

fn ratio(a: f64, b: f64) -> f64 {
    if b > 0.0 {
        a / b
    } else {
        f64::NAN
    }
}

fn kept(per: &[TrialProbing], controller: ControllerKind) -> Vec<&TrialProbing> {
    per.iter()
        .filter(|t| t.controller == controller && !t.diverged)
        .collect()
}

fn bins(
    per: &[TrialProbing],
    controller: ControllerKind,
    bin: f64,
    duration: f64,
) -> Vec<ProbingBin> {
    let runs = kept(per, controller);
    (0..bin_count(bin, duration))
        .map(|b| {
            let col = |f: &dyn Fn(&(f64, f64, f64)) -> f64| -> Vec<f64> {
                runs.iter().map(|t| f(&t.bins[b])).collect()
            };
            let p = col(&|x| x.0);
            ProbingBin {
                controller,
                t_start: b as f64 * bin,
                t_end: ((b + 1) as f64 * bin).min(duration),
                runs: runs.len() as u64,
                probing_median: quantile(&p, 0.5),
                probing_q1: quantile(&p, 0.25),
                probing_q3: quantile(&p, 0.75),
                caution_median: quantile(&col(&|x| x.1), 0.5),
                torque_median: quantile(&col(&|x| x.2), 0.5),
                probing_share_median: quantile(&col(&|x| ratio(x.0, x.2)), 0.5),
                probing_over_caution_median: quantile(&col(&|x| ratio(x.0, x.1)), 0.5),
            }
        })
        .collect()
}

fn opt_median(v: Vec<f64>) -> Option<f64> {
    Some(quantile(&v, 0.5)).filter(|x| x.is_finite())
}

fn summary(
    per: &[TrialProbing],
    controller: ControllerKind,
    cautious: ControllerKind,
) -> ProbingSummary {
    let all: Vec<&TrialProbing> = per.iter().filter(|t| t.controller == controller).collect();
    let runs = kept(per, controller);
    let med = |f: &dyn Fn(&TrialProbing) -> f64| {
        quantile(&runs.iter().map(|t| f(t)).collect::<Vec<_>>(), 0.5)
    };
    let (mut wins, mut pairs) = (0, 0);
    let mut ratios = Vec::new();
    for t in &all {
        let (d, c) = (t.cost, t.cost_cautious);
        if d < c {
            wins += 1;
        }
        if d != c {
            pairs += 1;
        }
        if !t.diverged && !t.diverged_cautious {
            ratios.push(ratio(d, c));
        }
    }
    ProbingSummary {
        controller,
        cautious,
        runs: runs.len() as u64,
        diverged: (all.len() - runs.len()) as u64,
        probing_rms_median: med(&|t| t.probing_rms),
        caution_rms_median: med(&|t| t.caution_rms),
        probing_over_caution_median: med(&|t| ratio(t.probing_rms, t.caution_rms)),
        probing_share_median: med(&|t| ratio(t.probing_rms, t.torque_rms)),
        probing_half_median: opt_median(runs.iter().filter_map(|t| t.probing_half).collect()),
        probing_ninety_median: opt_median(runs.iter().filter_map(|t| t.probing_ninety).collect()),
        dual_wins: wins,
        pairs,
        median_ratio: opt_median(ratios),
    }
}

/// A number for a CSV field: shortest round trip, empty for NaN or none.
fn field(v: f64) -> String {
    if v.is_nan() {
        String::new()
    } else {
        v.to_string()
    }
}

fn opt(v: Option<f64>) -> String {
    v.map_or_else(String::new, field)
}

/// Three significant digits (`-` for NaN or none).
fn sig(v: Option<f64>) -> String {
    match v {
        Some(x) if x.is_finite() => {
            if x == 0.0 {
                "0".into()
            } else {
                let digits = (2 - x.abs().log10().floor() as i32).max(0) as usize;
                format!("{x:.digits$}")
            }
        }
        _ => "-".into(),
    }
}

impl Probing {
    /// The summary as a Markdown table, one row per dual controller.
    #[must_use]
    pub fn table_markdown(&self) -> String {
        let mut s = String::from(
            "| controller | runs (diverged) | RMS probing, N m | RMS caution, N m | probing / caution | probing / torque | half of the probing by, s | 90 % by, s | dual < cautious | median ratio dual / cautious |\n|---|---|---|---|---|---|---|---|---|---|\n",
        );
        for m in &self.summaries {
            let _ = writeln!(
                s,
                "| {} | {} ({}) | {} | {} | {} | {} | {} | {} | {}/{} | {} |",
                m.controller.label(),
                m.runs,
                m.diverged,
                sig(Some(m.probing_rms_median)),
                sig(Some(m.caution_rms_median)),
                sig(Some(m.probing_over_caution_median)),
                sig(Some(m.probing_share_median)),
                sig(m.probing_half_median),
                sig(m.probing_ninety_median),
                m.dual_wins,
                m.pairs,
                sig(m.median_ratio),
            );
        }
        s
    }

    /// The figure: per controller the median RMS probing per bin with its
    /// quartiles, and the median probing / caution per bin.
    #[must_use]
    pub fn figure(&self) -> Figure {
        let mut level = LinePanel::new(
            "probing |tau_dual - tau_CAU| per bin: median and quartiles over the trials",
            "t (s)",
            "RMS probing (N m)",
        )
        .log_y(true);
        let mut share = LinePanel::new(
            "probing / caution |tau_CAU - tau_HCE| per bin: median over the trials",
            "t (s)",
            "RMS probing / RMS caution",
        );
        for (i, m) in self.summaries.iter().enumerate() {
            let b: Vec<&ProbingBin> = self
                .bins
                .iter()
                .filter(|b| b.controller == m.controller)
                .collect();
            let mid = |b: &ProbingBin| 0.5 * (b.t_start + b.t_end);
            let pts = |f: &dyn Fn(&ProbingBin) -> f64| -> Vec<(f64, f64)> {
                b.iter()
                    .map(|b| (mid(b), f(b)))
                    .filter(|p| p.1.is_finite() && p.1 > 0.0)
                    .collect()
            };
            // One colour per controller, its quartiles dashed in it.
            let colour = dualctl_plot::PALETTE[i % dualctl_plot::PALETTE.len()];
            let name = m.controller.label();
            level = level
                .with_series(Series::line(name, pts(&|b| b.probing_median)).with_color(colour))
                .with_series(
                    Series::dashed(format!("{name} quartiles"), pts(&|b| b.probing_q1))
                        .with_color(colour),
                )
                .with_series(
                    Series::dashed(String::new(), pts(&|b| b.probing_q3)).with_color(colour),
                );
            share = share.with_series(
                Series::line(name, pts(&|b| b.probing_over_caution_median)).with_color(colour),
            );
        }
        Figure::new(format!(
            "The dual laws' probing along the run: {} trials, Q3 = {} Q1",
            self.trials, self.q3_ratio
        ))
        .with_columns(1)
        .with_panel(level)
        .with_panel(share)
    }

    /// `probing.md`: the summary, the bins and the definitions.
    #[must_use]
    pub fn report_markdown(&self) -> String {
        let mut md = String::from("# The dual laws' probing\n\n");
        let _ = writeln!(
            md,
            "{} trials (seed {}), dual mode Q3 = {} Q1. At every instant of each trial's EKF-DUA and UT-DUA run, the torque beside the cautious law's (Q3 = 0) and the HCE law's (Q3 = -Q1) from the same state: probing p = |tau_dual - tau_CAU|, caution c = |tau_CAU - tau_HCE| (N m). The runs are the Monte Carlo's, bit for bit; a diverged run is left out of the medians. \"dual < cautious\": the trials in which the dual run costs less than the same trial's cautious run, of those not tied.\n",
            self.trials, self.seed, self.q3_ratio
        );
        md.push_str(&self.table_markdown());
        let _ = writeln!(
            md,
            "\nPer {} s bin, the median over the trials of the RMS in the bin:\n",
            self.bin
        );
        md.push_str("| controller | t, s | probing, N m (quartiles) | caution, N m | torque, N m | probing / caution |\n|---|---|---|---|---|---|\n");
        for b in &self.bins {
            let _ = writeln!(
                md,
                "| {} | {}-{} | {} ({}-{}) | {} | {} | {} |",
                b.controller.label(),
                b.t_start,
                b.t_end,
                sig(Some(b.probing_median)),
                sig(Some(b.probing_q1)),
                sig(Some(b.probing_q3)),
                sig(Some(b.caution_median)),
                sig(Some(b.torque_median)),
                sig(Some(b.probing_over_caution_median)),
            );
        }
        md.push_str("\n![probing](probing.png)\n");
        md
    }

    /// Writes `probing.csv`, `probing-trials.csv`, `probing.json`,
    /// `probing.md` and `probing.{svg,png}` into `dir`.
    pub fn write(&self, dir: &Path) -> Result<()> {
        write_csv(
            &dir.join("probing.csv"),
            &BINS_HEADER,
            self.bins.iter().map(|b| {
                [
                    b.controller.label().to_string(),
                    field(b.t_start),
                    field(b.t_end),
                    b.runs.to_string(),
                    field(b.probing_median),
                    field(b.probing_q1),
                    field(b.probing_q3),
                    field(b.caution_median),
                    field(b.torque_median),
                    field(b.probing_share_median),
                    field(b.probing_over_caution_median),
                ]
            }),
        )?;
        write_csv(
            &dir.join("probing-trials.csv"),
            &TRIALS_HEADER,
            self.per_trial.iter().map(|t| {
                [
                    t.trial.to_string(),
                    t.controller.label().to_string(),
                    u8::from(t.diverged).to_string(),
                    field(t.probing_rms),
                    field(t.caution_rms),
                    field(t.torque_rms),
                    opt(t.probing_half),
                    opt(t.probing_ninety),
                    field(t.cost),
                    field(t.cost_cautious),
                    u8::from(t.diverged_cautious).to_string(),
                ]
            }),
        )?;
        let json = serde_json::json!({
            "command": "probing",
            "trials": self.trials,
            "seed": self.seed,
            "bin_s": self.bin,
            "q3_ratio": self.q3_ratio,
            "scenario": self.scenario,
            "summaries": self.summaries,
        });
        let mut text =
            serde_json::to_string_pretty(&json).map_err(|e| StudyError::Rows(e.to_string()))?;
        text.push('\n');
        write_atomic(&dir.join("probing.json"), text.as_bytes())?;
        write_atomic(&dir.join("probing.md"), self.report_markdown().as_bytes())?;
        crate::output::save_figure(&self.figure(), &dir.join("probing"))?;
        Ok(())
    }
}

#[cfg(test)]
mod tests;
