//! `dualctl montecarlo`: Section IV-A2 end to end.

use crate::args::{int, RunArgs};
use crate::error::CliError;
use crate::out::{out, outln};
use crate::progress::Progress;
use clap::Args;
use dualctl_study::journal::Existing;
use dualctl_study::montecarlo::shard::Shard;
use dualctl_study::output::{prepare_out, OutMode};

/// Arguments of `dualctl montecarlo`.
#[derive(Debug, Clone, Args)]
pub struct MonteCarloArgs {
    /// Number of trials (each runs the eight controllers, and any
    /// --controllers baselines, on one random robot)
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
    /// Run only shard I of N (0 ≤ I < N): the trials t with t mod N = I,
    /// into --out, which then holds their costs.csv and shard.json; `dualctl
    /// merge` joins the N folders into the outputs of the whole run, byte
    /// for byte. Modulo rather than contiguous blocks: shards differ by at
    /// most one trial, and more --trials later keep each shard's earlier
    /// trials in that shard (--resume runs only the new ones).
    #[arg(long, value_name = "I/N")]
    pub shard: Option<String>,
    /// Controllers to run beside the paper's eight, which always run (Table
    /// II ranks and tests the six adaptive ones and lists NTNA and PTNA): the
    /// baselines pi and ce-rls, as extra rows with no rank
    /// (`montecarlo.baselines`), each at most once; a paper kind is refused
    /// (it always runs).
    #[arg(long, value_name = "LIST", value_delimiter = ',', value_parser = crate::args::named::<dualctl_sim::ControllerKind>)]
    pub controllers: Vec<dualctl_sim::ControllerKind>,
    #[command(flatten)]
    pub run: RunArgs,
}

/// `--shard I/N`, checked.
pub fn parse_shard(text: Option<&str>) -> Result<Option<Shard>, CliError> {
    text.map(Shard::parse)
        .transpose()
        .map_err(|e| CliError::Usage(format!("--shard {}: must be {}", e.value, e.allowed)))
}

/// Runs `montecarlo`.
pub fn run(a: &MonteCarloArgs) -> Result<(), CliError> {
    crate::args::threads(a.threads)?;
    let mut extra = Vec::new();
    if let Some(t) = a.trials {
        extra.push(int("montecarlo.trials", t, "--trials")?);
    }
    if !a.controllers.is_empty() {
        // As given: the key puts them in kind order and its check refuses
        // a paper kind or a baseline named twice, by the flag's name.
        let baselines = a
            .controllers
            .iter()
            .copied()
            .map(crate::args::name)
            .collect();
        extra.push((
            "montecarlo.baselines",
            toml::Value::Array(baselines),
            "--controllers",
        ));
    }
    let shard = parse_shard(a.shard.as_deref())?;
    let plan = a.run.plan(extra)?;
    let trials = plan.scenario.montecarlo.trials;
    let controllers = 8 + plan.scenario.montecarlo.baselines.len();
    // The scenario's faults against every trial's robot, before the
    // folder is touched.
    let study = dualctl_study::montecarlo::study(&plan);
    match shard {
        Some(s) => dualctl_study::montecarlo::check_faults(&study, s.trials(trials))?,
        None => dualctl_study::montecarlo::check_faults(&study, 0..trials)?,
    }
    let mode = if a.resume {
        OutMode::Resume
    } else if a.run.force {
        OutMode::Force
    } else {
        OutMode::Fresh
    };
    let default_name = match shard {
        Some(s) => format!("montecarlo-shard-{}-of-{}", s.index, s.count),
        None => "montecarlo".to_string(),
    };
    let dir = prepare_out(a.run.out.as_deref(), &default_name, mode)?;
    let existing = match mode {
        OutMode::Resume => Existing::Resume,
        OutMode::Force => Existing::Overwrite,
        OutMode::Fresh => Existing::Refuse,
    };
    if let Some(shard) = shard {
        let n = shard.trials(trials).len() as u64;
        let progress = Progress::new(n, "montecarlo", "trials");
        let out = dualctl_study::montecarlo::run_shard(
            &plan,
            &dir,
            shard,
            existing,
            a.threads,
            &|done, total| progress.update(done, total),
        )?;
        progress.finish();
        crate::progress::print_warnings(&out.warnings);
        outln!(
            "shard {shard}: {n} of {trials} trials x {controllers} controllers in {:.1} s -> {} (join the shards with `dualctl merge`)",
            out.wall_seconds,
            dir.display()
        )?;
        return Ok(());
    }
    let progress = Progress::new(trials, "montecarlo", "trials");
    let out = dualctl_study::montecarlo::run(&plan, &dir, existing, a.threads, &|done, total| {
        progress.update(done, total)
    })?;
    progress.finish();
    crate::progress::print_warnings(&out.warnings);
    out!("{}", out.analysis.table_text())?;
    outln!(
        "{} trials x {controllers} controllers in {:.1} s -> {}",
        trials,
        out.wall_seconds,
        dir.display()
    )?;
    Ok(())
}
