//! `dualctl`: dual adaptive neural control of a differential-drive robot
//! (Bugeja & Fabri), from the command line.
//!
//! This crate is clap, progress and printing only: each flag is an
//! override of a scenario key (`dualctl_study::config`), each command one
//! call of `dualctl-study`, and each typed error of the study layer is put
//! into the CLI's words (flags, `--force`, `--resume`) with exit code 2 for
//! bad input and 1 for a failure while running. It holds no analysis, no
//! file format and no figure.

mod args;
mod calibrate;
mod compare;
mod error;
mod experiment;
mod faultbench;
mod merge;
mod montecarlo;
mod out;
mod probing;
mod progress;
mod reproduce;
mod scenario_cmd;
mod simulate;
mod study_cmd;
mod sweep;

use crate::out::errln;
use clap::{CommandFactory, FromArgMatches, Parser, Subcommand};
use error::CliError;
use std::process::ExitCode;

/// Dual adaptive neural control of wheeled mobile robots (Bugeja & Fabri,
/// "Unscented Transform-based Dual Adaptive Control for Mobile Robots").
#[derive(Debug, Parser)]
#[command(name = "dualctl", version, arg_required_else_help = true)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Run one controller on one robot along a reference trajectory; write
    /// timeseries.csv, run.json and the trajectory, error and estimator-health
    /// figures.
    Simulate(simulate::SimulateArgs),
    /// One trial of the eight controllers on the same robot, noise and initial
    /// estimate; draw the paper's Fig. 5 and print the eight costs.
    Compare(compare::CompareArgs),
    /// The 500-trial Monte Carlo comparison of Section IV-A2: costs.csv,
    /// Table II (summary.csv), the statistics (stats.json), Figs. 6-7 and
    /// report.md.
    Montecarlo(montecarlo::MonteCarloArgs),
    /// Join the shards of a Monte Carlo study (`montecarlo --shard I/N`, e.g.
    /// a Slurm job array) into the outputs of the whole run, byte-identical
    /// to an unsharded run; refuses a missing, duplicate or foreign shard.
    Merge(merge::MergeArgs),
    /// Sweeps beyond the paper: median and IQR of the cost of both schemes
    /// against Q3/Q1, the network size or the kinematic gains.
    #[command(subcommand)]
    Sweep(sweep::SweepCmd),
    /// Regenerate every result of the paper with the built-in defaults into
    /// one folder: Fig. 5, Table II with its statistics and Figs. 6-7, Fig. 9,
    /// and report.md tying them together.
    Reproduce(reproduce::ReproduceArgs),
    /// A what-if study: points in scenario space (a full factorial or one
    /// factor at a time), each a Monte Carlo on the same trials; study.csv,
    /// pairs.csv (sign tests), claims.csv, report.md and a figure per factor.
    Study(study_cmd::StudyArgs),
    /// Scenario files: print the default (every key, commented) or check one.
    #[command(subcommand)]
    Scenario(scenario_cmd::ScenarioCmd),
    /// Section IV-B (Fig. 9) in simulation on a realistic Neurobot plant at
    /// 200 Hz (torque saturation, inner-loop lag, Coulomb friction, encoder
    /// quantisation, parameter mismatch): the tracking test, the line test
    /// with an estimator reset, or both.
    Experiment(experiment::ExperimentArgs),
    /// The fault bench: spikes, freezes, drops, jitter, payload and friction
    /// changes, clock jumps, resets and a storm, each moderate and extreme,
    /// against the six adaptive controllers (or those named, the baselines
    /// too) under the robust layers;
    /// faultbench.csv, a heat map and faultbench.md.
    Faultbench(faultbench::FaultbenchArgs),
    /// Fit the scenario keys a paper leaves open to its Table II (targets,
    /// claims, ranks, constraints) by Nelder-Mead on common trials,
    /// journaled; then a confirmation on fresh trials. calibrated.toml,
    /// evaluations.csv, fit.json and report.md.
    Calibrate(calibrate::CalibrateArgs),
    /// How much the dual laws probe, and when: at every instant of each
    /// trial's EKF-DUA and UT-DUA run, the torque beside the cautious and
    /// HCE laws' torques from the same state; probing.csv (per time bin),
    /// probing-trials.csv, probing.json, probing.md and a figure.
    Probing(probing::ProbingArgs),
}

fn dispatch(command: Command) -> Result<(), CliError> {
    match command {
        Command::Simulate(a) => simulate::run(&a),
        Command::Compare(a) => compare::run(&a),
        Command::Montecarlo(a) => montecarlo::run(&a),
        Command::Merge(a) => merge::run(&a),
        Command::Scenario(c) => scenario_cmd::run(&c),
        Command::Sweep(c) => sweep::run(&c),
        Command::Reproduce(a) => reproduce::run(&a),
        Command::Experiment(a) => experiment::run(&a),
        Command::Study(a) => study_cmd::run(&a),
        Command::Faultbench(a) => faultbench::run(&a),
        Command::Calibrate(a) => calibrate::run(&a),
        Command::Probing(a) => probing::run(&a),
    }
}

/// `cmd` and all its subcommands with every value of a flag taken as a
/// value even when it starts with `-`, as getopt takes an option's
/// argument: `--period -0.05`, `--period -inf`, `--shard -1/4` and
/// `--friction -0.05,1` are values, refused by their range checks, not
/// unknown flags `-0`, `-i` or `-1`. (A flag's value is the next word
/// whatever it is: `--out --force` names a folder `--force`.)
fn negative_numbers(cmd: clap::Command) -> clap::Command {
    let names: Vec<String> = cmd
        .get_subcommands()
        .map(|c| c.get_name().to_string())
        .collect();
    let valued: Vec<clap::Id> = cmd
        .get_arguments()
        .filter(|a| !a.is_positional() && a.get_action().takes_values())
        .map(|a| a.get_id().clone())
        .collect();
    let mut cmd = cmd.allow_negative_numbers(true);
    for id in valued {
        cmd = cmd.mut_arg(id, |a| a.allow_hyphen_values(true));
    }
    for n in names {
        cmd = cmd.mut_subcommand(n, negative_numbers);
    }
    cmd
}

/// The `--seed` help of each command that shares [`args::RunArgs`]: what
/// the seed draws differs between one run, one trial and many trials.
fn seed_help(cmd: clap::Command) -> clap::Command {
    const RUN: &str = "Seed of the run: its measurement noise and initial estimate ẑ₀; an integer in [0, 2^63 - 1] [default: 0]";
    const TRIAL: &str = "Seed of the trial: the robot's random load and friction (unless given by the flags above), the measurement noise and the initial estimate ẑ₀, as in Monte Carlo trial 0 of this seed; an integer in [0, 2^63 - 1] [default: 0]";
    const TRIALS: &str = "Master seed of the trials: trial k's robot, noise and initial estimate are drawn from the seed and k, so a seed names one set of trials; an integer in [0, 2^63 - 1] [default: 0]";
    let set = |text: &'static str| move |c: clap::Command| c.mut_arg("seed", |a| a.help(text));
    cmd.mut_subcommand("simulate", set(RUN))
        .mut_subcommand("compare", set(TRIAL))
        .mut_subcommand("montecarlo", set(TRIALS))
        .mut_subcommand("sweep", move |s| {
            s.mut_subcommand("q3", set(TRIALS))
                .mut_subcommand("neurons", set(TRIALS))
                .mut_subcommand("gains", set(TRIALS))
        })
}

/// Parses the command line. A clap error (an unknown or missing argument,
/// a value not among the allowed) is printed in full: its first line says
/// what is wrong, the next ones the fix (a similar argument, the possible
/// values, the usage line); our own validation errors are one line.
fn parse() -> Result<Cli, ExitCode> {
    let e = match negative_numbers(seed_help(Cli::command()))
        .try_get_matches()
        .and_then(|m| Cli::from_arg_matches(&m))
    {
        Ok(cli) => return Ok(cli),
        Err(e) => e,
    };
    use clap::error::ErrorKind;
    match e.kind() {
        ErrorKind::DisplayHelp | ErrorKind::DisplayVersion => {
            // On standard output, checked like every other print.
            match out::print(format_args!("{}", e.render())) {
                Ok(()) => Err(ExitCode::SUCCESS),
                Err(e) => Err(report(&e)),
            }
        }
        ErrorKind::DisplayHelpOnMissingArgumentOrSubcommand => {
            // `dualctl` or `dualctl sweep` alone: the help, on stderr.
            out::eprint(format_args!("{}", e.render()));
            Err(ExitCode::from(2))
        }
        _ => {
            let text = e.render().to_string();
            out::eprint(format_args!("dualctl: {text}"));
            Err(ExitCode::from(2))
        }
    }
}

fn main() -> ExitCode {
    let cli = match parse() {
        Ok(cli) => cli,
        Err(code) => return code,
    };
    let done = dispatch(cli.command);
    // A finished folder keeps no lock file, whether the command succeeded
    // or failed (a killed run's stale one is taken over by the next).
    dualctl_study::output::release_all();
    match done {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => report(&e),
    }
}

/// Reports `e` on standard error (one line; nothing for a closed pipe,
/// see [`out`]) and returns its exit code.
fn report(e: &CliError) -> ExitCode {
    if !matches!(e, CliError::BrokenPipe) {
        errln!("dualctl: error: {e}");
    }
    ExitCode::from(e.exit_code())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every (sub)command of the command line, with its path of names.
    fn commands(
        cmd: &clap::Command,
        path: Vec<String>,
        out: &mut Vec<(Vec<String>, clap::Command)>,
    ) {
        out.push((path.clone(), cmd.clone()));
        for c in cmd.get_subcommands() {
            let mut p = path.clone();
            p.push(c.get_name().to_string());
            commands(c, p, out);
        }
    }

    /// Issue 25, item 18: every flag of every command that takes a value
    /// takes one starting with `-` (`-1`, `-inf`, `-nan`, `-1/4`,
    /// `-0.05,1`) as its value, for its own check to refuse, never as an
    /// unknown flag; found by walking the clap definition, so a new flag
    /// cannot miss it.
    #[test]
    fn every_value_flag_takes_a_leading_hyphen() {
        let cli = negative_numbers(seed_help(Cli::command()));
        let mut all = Vec::new();
        commands(&cli, Vec::new(), &mut all);
        let mut checked = 0;
        for (path, cmd) in &all {
            for arg in cmd.get_arguments() {
                if arg.is_positional() || !arg.get_action().takes_values() {
                    continue;
                }
                let Some(long) = arg.get_long() else { continue };
                for value in ["-1", "-inf", "-nan", "-1/4", "-0.05,1"] {
                    let mut argv = vec!["dualctl".to_string()];
                    argv.extend(path.iter().cloned());
                    argv.push(format!("--{long}"));
                    argv.push(value.to_string());
                    let m = cli.clone().ignore_errors(true).try_get_matches_from(&argv);
                    let got = m.ok().and_then(|m| {
                        let mut m = &m;
                        for p in path {
                            m = m.subcommand_matches(p)?;
                        }
                        m.get_raw(arg.get_id().as_str())
                            .and_then(|mut v| v.next())
                            .map(|v| v.to_string_lossy().to_string())
                    });
                    // Without ignore_errors: never an unknown argument.
                    let e = cli.clone().try_get_matches_from(&argv).err();
                    let unknown = e
                        .as_ref()
                        .is_some_and(|e| e.kind() == clap::error::ErrorKind::UnknownArgument);
                    assert!(
                        !unknown,
                        "{argv:?}: {}",
                        e.map(|e| e.to_string()).unwrap_or_default()
                    );
                    let ours = got.as_deref() == Some(value)
                        || (arg.get_value_delimiter().is_some()
                            && got.as_deref() == Some(value.split(',').next().unwrap_or("")));
                    assert!(
                        ours || e
                            .as_ref()
                            .is_some_and(|e| e.kind() == clap::error::ErrorKind::ValueValidation
                                || e.kind() == clap::error::ErrorKind::InvalidValue),
                        "{argv:?}: value {got:?}, {:?}",
                        e.map(|e| e.to_string())
                    );
                    checked += 1;
                }
            }
        }
        assert!(checked > 100, "only {checked} flag values checked");
    }
}
