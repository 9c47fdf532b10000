//! `dualctl merge`: the shards of a Monte Carlo study (`montecarlo
//! --shard I/N`, or of a study, `study --shard I/N`) joined into the
//! outputs of the whole run.

use crate::error::CliError;
use crate::out::{out, outln};
use clap::Args;
use dualctl_study::output::{prepare_out, OutMode};
use std::path::PathBuf;

/// Arguments of `dualctl merge`.
#[derive(Debug, Clone, Args)]
pub struct MergeArgs {
    /// The shards' folders (each written by `dualctl montecarlo --shard
    /// I/N`), in any order.
    #[arg(value_name = "DIR", required = true)]
    pub dirs: Vec<PathBuf>,
    /// Output folder of the merged study.
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
    /// Overwrite existing results in --out.
    #[arg(long)]
    pub force: bool,
}

/// Runs `merge`: checks every shard first (one study, every trial exactly
/// once; a refusal names the shard or trial, exit 2, nothing written).
pub fn run(a: &MergeArgs) -> Result<(), CliError> {
    let mode = if a.force {
        OutMode::Force
    } else {
        OutMode::Fresh
    };
    if a.dirs
        .first()
        .is_some_and(|d| dualctl_study::design::is_study(d))
    {
        // Each point's shards are checked inside, before anything is written.
        let out = dualctl_study::design::merge_checked(&a.dirs, &|| {
            prepare_out(Some(&a.out), "study", mode)
        })?;
        out!("{}", out.text)?;
        outln!(
            "{} study shards, {} points merged -> {}",
            a.dirs.len(),
            out.points.len(),
            a.out.display()
        )?;
        return Ok(());
    }
    let merged = dualctl_study::montecarlo::merge::check(&a.dirs)?;
    let (shards, rows) = (merged.shards().len(), merged.rows().len());
    let dir = prepare_out(Some(&a.out), "montecarlo", mode)?;
    let out = merged.write(&dir)?;
    out!("{}", out.analysis.table_text())?;
    // The eight and any baselines: one row each per trial.
    let controllers = out.analysis.controllers.len().max(1);
    outln!(
        "{} shards, {} trials x {controllers} controllers merged in {:.1} s -> {}",
        shards,
        rows / controllers,
        out.wall_seconds,
        dir.display()
    )?;
    Ok(())
}
