//! `dualctl study FILE.toml`: a what-if study (`dualctl_study::design`).

use crate::error::CliError;
use crate::progress::Progress;
use clap::Args;
use dualctl_study::design::{Study, StudyOptions};
use dualctl_study::write::{prepare_out, OutMode};
use std::path::PathBuf;

/// Arguments of `dualctl study`.
#[derive(Debug, Clone, Args)]
pub struct StudyArgs {
    /// The study file (TOML): `base`, `trials`, `seed`, `design` and
    /// `[[factor]]` tables with a scenario `key` and its `levels` (see the
    /// README).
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
}

/// Runs `study`.
pub fn run(a: &StudyArgs) -> Result<(), CliError> {
    crate::args::threads(a.threads)?;
    let study = Study::load(&a.file)?;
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
    let out = dualctl_study::design::run(
        &study,
        &dir,
        &StudyOptions {
            threads: a.threads,
            resume: a.resume,
            force: a.force,
        },
        &|done, total| progress.update(done as u64, total as u64),
    )?;
    progress.finish();
    crate::progress::print_warnings(&out.warnings);
    print!("{}", out.text);
    println!(
        "{} points x {} trials x 8 controllers in {:.1} s -> {}",
        study.points.len(),
        study.file.trials,
        started.elapsed().as_secs_f64(),
        dir.display()
    );
    Ok(())
}
