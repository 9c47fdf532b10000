//! `dualctl scenario default | check FILE`.

use crate::args::load_scenario;
use crate::error::CliError;
use crate::out::{out, outln};
use clap::Subcommand;
use dualctl_study::Scenario;
use std::path::PathBuf;

/// Scenario file tools.
#[derive(Debug, Clone, Subcommand)]
pub enum ScenarioCmd {
    /// Print the complete default scenario (every key, commented).
    Default,
    /// Validate a scenario file: syntax, unknown keys, allowed ranges.
    Check {
        /// The file.
        file: PathBuf,
    },
}

/// Runs `scenario`.
pub fn run(cmd: &ScenarioCmd) -> Result<(), CliError> {
    match cmd {
        ScenarioCmd::Default => {
            out!("{}", Scenario::default_toml())?;
            Ok(())
        }
        ScenarioCmd::Check { file } => {
            let text = crate::args::read_scenario(file)?;
            let sc = load_scenario(file, &text)?;
            sc.build()?;
            let plural = |n: usize, one: &str, many: &str| {
                format!("{n} {}", if n == 1 { one } else { many })
            };
            outln!(
                "{}: ok ({}, T = {} s, {} trajectory, {}, {})",
                file.display(),
                plural(sc.controller.neurons, "neuron", "neurons"),
                sc.controller.period,
                sc.trajectory.kind.name(),
                plural(sc.montecarlo.trials as usize, "trial", "trials"),
                plural(sc.faults.len(), "fault", "faults")
            )?;
            Ok(())
        }
    }
}
