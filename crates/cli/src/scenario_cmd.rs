//! `dualctl scenario default | keys | check FILE`.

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
    /// Print every scenario key as a Markdown table: default, allowed
    /// values, unit, what it is (docs/scenario-keys.md).
    Keys,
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
        ScenarioCmd::Keys => {
            out!("{}", dualctl_study::config::schema::key_page())?;
            Ok(())
        }
        ScenarioCmd::Check { file } => {
            let text = crate::args::read_scenario(file)?;
            // Parsed, then built: the build is the one validation, exactly
            // the one a run makes.
            let sc = Scenario::parse_file_text(file, &text)
                .map_err(|e| CliError::Usage(e.to_string()))?;
            sc.build().map_err(|e| {
                CliError::Usage(dualctl_study::config::locate(file, &text, &e).to_string())
            })?;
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
