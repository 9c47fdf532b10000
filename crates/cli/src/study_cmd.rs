//! `dualctl study FILE.toml`: a what-if study (`dualctl_study::design`).

use crate::error::CliError;
use crate::out::{out, outln};
use crate::progress::Progress;
use clap::Args;
use dualctl_study::design::{Study, StudyOptions, StudyOutcome};
use dualctl_study::output::{prepare_out, OutMode};
use std::path::PathBuf;

/// Arguments of `dualctl study`.
#[derive(Debug, Clone, Args)]
pub struct StudyArgs {
    /// The study file (TOML): `base`, `trials`, `seed`, `design` and
    /// `[[factor]]` tables with a scenario `key` and its `levels` (see
    /// docs/studies.md).
    #[arg(value_name = "FILE")]
    pub file: PathBuf,
    /// Worker threads [default: all cores]. Results do not depend on it.
    #[arg(long, value_name = "N")]
    pub threads: Option<usize>,
    /// Continue an interrupted study in --out: finished points are kept,
    /// a partial point resumes from its journal.
    #[arg(long, conflicts_with = "force")]
    pub resume: bool,
    /// Write into this directory (default: `runs/<timestamp>-study`).
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Allow writing into a non-empty output directory (an earlier study
    /// there is discarded).
    #[arg(long)]
    pub force: bool,
    /// Run only shard I of N (0 ≤ I < N) of every point: the trials t with t
    /// mod N = I (as `montecarlo --shard`); `dualctl merge` joins the N
    /// folders into the whole study, byte for byte.
    #[arg(long, value_name = "I/N")]
    pub shard: Option<String>,
}

/// Runs `study`.
pub fn run(a: &StudyArgs) -> Result<(), CliError> {
    crate::args::threads(a.threads)?;
    let shard = crate::montecarlo::parse_shard(a.shard.as_deref())?;
    let study = Study::load(&a.file).map_err(|e| crate::args::input_error(e, "study file"))?;
    // A folder holding a study is left to the study's own refusal, which
    // names --resume and --force.
    let holds_study = a
        .out
        .as_ref()
        .is_some_and(|d| d.join("study.json").exists());
    let mode = if a.force {
        OutMode::Force
    } else if a.resume || holds_study {
        OutMode::Resume
    } else {
        OutMode::Fresh
    };
    let dir = prepare_out(a.out.as_deref(), "study", mode)?;
    let started = std::time::Instant::now();
    let progress = Progress::new(study.points.len() as u64, "study", "points");
    let options = StudyOptions {
        threads: a.threads,
        resume: a.resume,
        force: a.force,
    };
    if let Some(shard) = shard {
        let out =
            dualctl_study::design::run_shard(&study, &dir, &options, shard, &|done, total| {
                progress.update(done as u64, total as u64)
            })?;
        progress.finish();
        for o in &out {
            crate::progress::print_warnings(&o.warnings);
        }
        outln!(
            "shard {shard}: {} points x {} of {} trials x {} controllers in {:.1} s -> {} (join the shards with `dualctl merge`)",
            study.points.len(),
            shard.trials(study.file.trials).len(),
            study.file.trials,
            controllers(&study.points),
            started.elapsed().as_secs_f64(),
            dir.display()
        )?;
        return Ok(());
    }
    let out = dualctl_study::design::run(&study, &dir, &options, &|done, total| {
        progress.update(done as u64, total as u64)
    })?;
    let ran = format!(
        "{} points x {} trials x {} controllers",
        study.points.len(),
        study.file.trials,
        controllers(&study.points)
    );
    report(&progress, &out, &ran, started, &dir)
}

/// The controllers a point runs: the paper's eight and its scenario's
/// baselines (`montecarlo.baselines`), as `N` or, when points differ,
/// `MIN-MAX`.
pub(crate) fn controllers(points: &[dualctl_study::design::Point]) -> String {
    let n = |p: &dualctl_study::design::Point| 8 + p.scenario.montecarlo.baselines.len();
    let lo = points.iter().map(n).min().unwrap_or(8);
    let hi = points.iter().map(n).max().unwrap_or(8);
    if lo == hi {
        lo.to_string()
    } else {
        format!("{lo}-{hi}")
    }
}

/// Ends a whole study's run (`study`, `sweep`): the progress, the journal
/// warnings, the summary, then `RAN in S s -> DIR` (`RAN`: what ran, e.g.
/// `16 points x 100 trials x 10 controllers`).
pub(crate) fn report(
    progress: &Progress,
    out: &StudyOutcome,
    ran: &str,
    started: std::time::Instant,
    dir: &std::path::Path,
) -> Result<(), CliError> {
    progress.finish();
    crate::progress::print_warnings(&out.warnings);
    out!("{}", out.text)?;
    outln!(
        "{ran} in {:.1} s -> {}",
        started.elapsed().as_secs_f64(),
        dir.display()
    )?;
    Ok(())
}
