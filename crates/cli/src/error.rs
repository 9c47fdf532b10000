//! The CLI's error type: bad input (exit code 2) or a failure while running
//! (1), and the CLI's words for the study layer's typed errors.

use dualctl_study::{Refusal, StudyError};

/// A CLI failure.
#[derive(Debug, thiserror::Error)]
pub enum CliError {
    /// Bad input: a setting out of range, an unusable output directory.
    #[error("{0}")]
    Usage(String),
    /// A failure after the input was accepted (I/O, plotting).
    #[error("{0}")]
    Runtime(String),
    /// Standard output is a pipe whose reader has gone (`dualctl … |
    /// head`): the command ends quietly (see [`crate::out`]).
    #[error("standard output closed")]
    BrokenPipe,
}

impl CliError {
    /// The process exit code: 2 for bad input, 1 for a failure, and for a
    /// closed standard output 141 (128 + `SIGPIPE`, a shell's status of a
    /// process killed by the signal, as `ls | head` leaves it).
    pub fn exit_code(&self) -> u8 {
        match self {
            CliError::Usage(_) => 2,
            CliError::Runtime(_) => 1,
            CliError::BrokenPipe => 141,
        }
    }
}

impl From<StudyError> for CliError {
    fn from(e: StudyError) -> Self {
        match e {
            StudyError::Refused { dir, kind } => {
                let d = dir.display();
                CliError::Usage(match kind {
                    Refusal::NotADirectory => format!("--out '{d}' exists and is not a directory"),
                    Refusal::Unusable(why) => format!("cannot use --out '{d}': {why}"),
                    Refusal::NotEmpty => format!(
                        "--out '{d}' is not empty (nothing was written; use --force to overwrite)"
                    ),
                    Refusal::HoldsStudy { what, command } => format!(
                        "'{d}' already holds a {what} (nothing was changed; continue it with `dualctl {command} --resume` and its settings, or use --force to discard it)"
                    ),
                    Refusal::SettingsDiffer(what) => format!(
                        "--resume: the settings differ from those of the {what} in '{d}'; nothing was changed"
                    ),
                    Refusal::Incomplete(p) => format!(
                        "'{}' is incomplete or from another study; use --force to discard it",
                        p.display()
                    ),
                    Refusal::NoSpace {
                        file,
                        needed,
                        margin,
                        available,
                    } => format!(
                        "--out '{d}': {}",
                        dualctl_study::error::no_space_text(&file, needed, margin, available)
                    ),
                    Refusal::InUse(pid) => format!(
                        "{d} is in use by pid {} (another dualctl writes there; nothing was changed)",
                        dualctl_study::error::pid_text(pid)
                    ),
                    Refusal::NotOurs(p) => format!(
                        "refusing to overwrite '{}': dualctl did not write it (not in {d}/.dualctl-manifest.json); move it away or use --force",
                        p.display()
                    ),
                    Refusal::SettingDiffers {
                        key,
                        journal,
                        this_run,
                    } => format!(
                        "--resume: the settings differ from those of the run in '{d}': {key}: journal has {journal}, this run {this_run}; nothing was changed"
                    ),
                    Refusal::ForeignJournal {
                        journal,
                        found,
                        expected,
                    } => format!(
                        "--resume: '{}' belongs to another run (settings hash {found}, this run {expected}) and its montecarlo.json is missing; nothing was changed (use --force to discard it)",
                        journal.display()
                    ),
                    Refusal::Changed(p) => format!(
                        "'{}' was changed after dualctl wrote it (its checksum differs from the one dualctl recorded in .dualctl-manifest.json); nothing was changed (restore it, or use --force to run again)",
                        p.display()
                    ),
                    Refusal::Damaged { path, why } => format!(
                        "'{}' is unreadable or damaged: {why}; nothing was changed (use --force to discard the run)",
                        path.display()
                    ),
                    other => format!("'{d}': refused ({other:?})"),
                })
            }
            e if e.is_input() => CliError::Usage(e.to_string()),
            e => CliError::Runtime(e.to_string()),
        }
    }
}

impl From<dualctl_study::ConfigError> for CliError {
    fn from(e: dualctl_study::ConfigError) -> Self {
        CliError::Usage(e.to_string())
    }
}
