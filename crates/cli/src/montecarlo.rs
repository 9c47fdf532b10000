//! `dualctl montecarlo`: Section IV-A2 end to end.

use crate::args::{int, RunArgs};
use crate::error::CliError;
use crate::progress::Progress;
use clap::Args;
use dualctl_study::journal::Existing;
use dualctl_study::write::{prepare_out, OutMode};

/// Arguments of `dualctl montecarlo`.
#[derive(Debug, Clone, Args)]
pub struct MonteCarloArgs {
    /// Number of trials (each runs all eight controllers on one random robot)
    /// [default: 500].
    #[arg(long, value_name = "N")]
    pub trials: Option<u64>,
    /// Worker threads [default: all cores]. Results do not depend on it.
    #[arg(long, value_name = "N")]
    pub threads: Option<usize>,
    /// Continue an interrupted run in --out (only missing trials are run; a
    /// finished run is re-analysed without simulating).
    #[arg(long, conflicts_with = "force")]
    pub resume: bool,
    #[command(flatten)]
    pub run: RunArgs,
}

/// Runs `montecarlo`.
pub fn run(a: &MonteCarloArgs) -> Result<(), CliError> {
    crate::args::threads(a.threads)?;
    let mut extra = Vec::new();
    if let Some(t) = a.trials {
        extra.push(("montecarlo.trials", int(t), "--trials"));
    }
    let plan = a.run.resolve(extra)?.build()?;
    let trials = plan.scenario.montecarlo.trials;
    let mode = if a.resume {
        OutMode::Resume
    } else if a.run.force {
        OutMode::Force
    } else {
        OutMode::Fresh
    };
    let dir = prepare_out(a.run.out.as_deref(), "montecarlo", mode)?;
    let existing = if a.resume {
        Existing::Resume
    } else if a.run.force {
        Existing::Overwrite
    } else {
        Existing::Refuse
    };
    let progress = Progress::new(trials, "montecarlo", "trials");
    let out = dualctl_study::montecarlo::run(&plan, &dir, existing, a.threads, &|done, total| {
        progress.update(done, total)
    })?;
    progress.finish();
    crate::progress::print_warnings(&out.warnings);
    print!("{}", out.analysis.table_text());
    println!(
        "{} trials x 8 controllers in {:.1} s -> {}",
        trials,
        out.wall_seconds,
        dir.display()
    );
    Ok(())
}
