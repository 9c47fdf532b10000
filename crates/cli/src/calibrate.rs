//! `dualctl calibrate FILE.toml`: fit the parameters a paper leaves open to
//! its table (`dualctl_study::calibrate`).

use crate::error::CliError;
use crate::out::{errln, out, outln};
use clap::Args;
use dualctl_study::calibrate::{self, Calibration};
use dualctl_study::output::{prepare_out, OutMode};
use std::path::PathBuf;

/// Arguments of `dualctl calibrate`.
#[derive(Debug, Clone, Args)]
pub struct CalibrateArgs {
    /// The calibration file (TOML): `base`, `[[fit]]` keys with `bounds`,
    /// `[[target]]` statistics, `[[constraint]]`s, `fixed`, `trials`,
    /// `seed`, `confirm_seed` (see docs/calibrate.md).
    #[arg(value_name = "FILE")]
    pub file: PathBuf,
    /// Worker threads [default: all cores]. Results do not depend on it.
    #[arg(long, value_name = "N")]
    pub threads: Option<usize>,
    /// Continue an interrupted calibration in --out: the journal's
    /// evaluations are taken instead of run again.
    #[arg(long, conflicts_with = "force")]
    pub resume: bool,
    /// Write into this directory (default: `runs/<timestamp>-calibrate`).
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Allow writing into a non-empty output directory (an earlier
    /// calibration there is discarded).
    #[arg(long)]
    pub force: bool,
}

/// Runs `calibrate`.
pub fn run(a: &CalibrateArgs) -> Result<(), CliError> {
    crate::args::threads(a.threads)?;
    let cal =
        Calibration::load(&a.file).map_err(|e| crate::args::input_error(e, "calibration file"))?;
    let mode = if a.force {
        OutMode::Force
    } else if a.resume {
        OutMode::Resume
    } else {
        OutMode::Fresh
    };
    let dir = prepare_out(a.out.as_deref(), "calibrate", mode)?;
    let started = std::time::Instant::now();
    let best = std::sync::Mutex::new(f64::INFINITY);
    let o = calibrate::run(&cal, &dir, a.resume, a.threads, &|n, loss| {
        let mut b = best
            .lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner);
        *b = b.min(loss);
        errln!(
            "calibrate: evaluation {n}, loss {loss:.4} (best {:.4}), {:.1} s",
            *b,
            started.elapsed().as_secs_f64()
        );
    })?;
    out!("{}", calibrate::report(&cal, &o))?;
    outln!(
        "{} evaluations ({} points run, {} from the journal) in {:.1} s: loss {:.4} in sample, {:.4} out of sample -> {}",
        o.evaluations.len(),
        o.runs,
        o.replayed,
        started.elapsed().as_secs_f64(),
        o.best.loss,
        o.confirmation.loss,
        dir.display()
    )?;
    Ok(())
}
