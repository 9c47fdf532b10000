//! `dualctl reproduce`: every result of the paper, regenerated with the
//! built-in defaults into one folder (`dualctl_study::reproduce`).

use crate::error::CliError;
use crate::out::{errln, out, outln};
use crate::progress::Progress;
use clap::Args;
use dualctl_study::reproduce::{reproduce, ReproduceOptions, STAGES};
use std::path::PathBuf;

/// Arguments of `dualctl reproduce`.
#[derive(Debug, Clone, Args)]
pub struct ReproduceArgs {
    /// Output folder (default: `runs/<timestamp>-reproduce`).
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Allow writing into a non-empty folder (its results are replaced).
    #[arg(long)]
    pub force: bool,
    /// Monte Carlo trials (the paper's 500 by default).
    #[arg(long, default_value_t = 500, value_name = "N")]
    pub trials: u64,
    /// Worker threads for the Monte Carlo [default: all cores].
    #[arg(long, value_name = "N")]
    pub threads: Option<usize>,
}

/// Runs `reproduce`.
pub fn run(a: &ReproduceArgs) -> Result<(), CliError> {
    crate::args::threads(a.threads)?;
    let options = ReproduceOptions {
        trials: a.trials,
        threads: a.threads,
        force: a.force,
    };
    let progress = Progress::new(a.trials, "montecarlo", "trials");
    let r = reproduce(
        a.out.as_deref(),
        &options,
        &|label| {
            errln!("reproduce: {label} ...");
            // Each Monte Carlo's progress counts from its own start.
            progress.restart(if label == STAGES[2] {
                "montecarlo-calibrated"
            } else if label == STAGES[3] {
                "montecarlo-fitted"
            } else {
                "montecarlo"
            });
        },
        &|done, total| progress.update(done, total),
    )
    .map_err(|e| match e {
        dualctl_study::StudyError::Config(c) if c.key == "montecarlo.trials" => CliError::Usage(
            format!("invalid --trials {}: must be {}", c.value, c.allowed),
        ),
        other => other.into(),
    })?;
    progress.finish();
    out!("{}", r.text)?;
    // What was run, then what it says: the claims `report.md` checks,
    // counted from the same objects (not "reproduced": some do not hold).
    outln!(
        "regenerated Fig. 5, Table II with Figs. 6-7 (default, calibrated and fitted readings) and Fig. 9 in {:.1} s -> {}",
        r.total,
        r.dir.display()
    )?;
    for line in r.claims.summary_lines() {
        outln!("  {line}")?;
    }
    outln!(
        "  each claim with its evidence: {}",
        r.dir.join("report.md").display()
    )?;
    Ok(())
}
