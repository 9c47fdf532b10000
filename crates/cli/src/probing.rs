//! `dualctl probing`: how much the dual laws probe, and when
//! (`dualctl_study::probing`).

use crate::args::{int, RunArgs};
use crate::error::CliError;
use crate::out::{out, outln};
use crate::progress::Progress;
use clap::Args;
use dualctl_study::output::prepare_out_dir;
use dualctl_study::probing;

/// Arguments of `dualctl probing`.
#[derive(Debug, Clone, Args)]
pub struct ProbingArgs {
    /// Number of trials (the Monte Carlo's trials 0..N: each runs EKF-DUA
    /// and UT-DUA probed, and EKF-CAU and UT-CAU) [default: 500].
    #[arg(long, value_name = "N")]
    pub trials: Option<u64>,
    /// Width of a time bin in seconds (> 0, at most the run's duration).
    #[arg(long, allow_hyphen_values = true, value_name = "S", default_value_t = probing::BIN)]
    pub bin: f64,
    /// Worker threads [default: all cores]. Results do not depend on it.
    #[arg(long, value_name = "N")]
    pub threads: Option<usize>,
    #[command(flatten)]
    pub run: RunArgs,
}

/// Runs `probing`.
pub fn run(a: &ProbingArgs) -> Result<(), CliError> {
    crate::args::threads(a.threads)?;
    let mut extra = Vec::new();
    if let Some(t) = a.trials {
        extra.push(int("montecarlo.trials", t, "--trials")?);
    }
    let plan = a.run.plan(extra)?;
    // The bin and the faults are checked before the folder is touched.
    let study = probing::prepare(&plan, a.bin, a.threads).map_err(|e| match e {
        dualctl_study::StudyError::Config(c) if c.key == "bin" => {
            crate::args::flag_error(&c, Some("--bin"))
        }
        other => other.into(),
    })?;
    let dir = prepare_out_dir(a.run.out.as_deref(), "probing", a.run.force)?;
    let progress = Progress::new(study.trials(), "probing", "trials");
    let started = std::time::Instant::now();
    let result = study.run(&|d, t| progress.update(d, t))?;
    progress.finish();
    result.write(&dir)?;
    out!("{}", result.table_markdown())?;
    outln!(
        "{} trials x 2 dual controllers probed in {:.1} s -> {}",
        result.trials,
        started.elapsed().as_secs_f64(),
        dir.display()
    )?;
    Ok(())
}
