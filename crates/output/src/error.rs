//! The one error type of dualctl's library layer: raised by the file
//! layer here and by every study of `dualctl-study`, which re-exports it
//! (`dualctl_study::error`, `dualctl_study::StudyError`).
//!
//! Modelled on `dualctl_stats::StatsError`: typed, `#[non_exhaustive]`,
//! with the data a front-end needs to word its own message (the key of a
//! bad setting, the path of a file, the kind of a refusal). Library
//! messages name no command-line flag; the CLI maps each kind to its words
//! (`--force`, `--resume`).
//!
//! Most variants are raised here, by the file layer (a file, a cap, a
//! refused folder); a few are raised only by the studies and carry their
//! message as text ([`StudyError::Pool`], [`StudyError::Rows`],
//! [`StudyError::Merge`], [`StudyError::Interrupted`]), so that every
//! library call of dualctl fails with the one type.

pub use dualctl_scenario::{show_number, ConfigError};
use std::path::PathBuf;

/// Why the study refused to touch an output folder (nothing was changed).
#[derive(Debug, Clone, PartialEq, Eq)]
#[non_exhaustive]
pub enum Refusal {
    /// The output path exists and is not a directory.
    NotADirectory,
    /// The output directory cannot be created, read or written.
    Unusable(String),
    /// The output directory is not empty and overwriting was not allowed.
    NotEmpty,
    /// The directory holds a finished or partial study and neither resuming
    /// nor overwriting was asked for: `what` it holds, and the `command`
    /// (`montecarlo`, `experiment`, `study`) that resumes it.
    HoldsStudy {
        /// What the folder holds ("partial Monte Carlo run").
        what: &'static str,
        /// The command that continues it.
        command: &'static str,
    },
    /// Resuming was asked for, but the directory's study has other settings.
    SettingsDiffer(&'static str),
    /// A finished result file is incomplete or belongs to another study.
    Incomplete(PathBuf),
    /// The predicted outputs do not fit in the folder's free disk space.
    NoSpace {
        /// The file that would not fit (the largest output).
        file: String,
        /// Its predicted size (bytes).
        needed: u64,
        /// The space kept free beside a run's files (bytes,
        /// `dualctl_study::design::space::SPACE_MARGIN`).
        margin: u64,
        /// The free space (bytes).
        available: u64,
    },
    /// Another process holds the folder's lock (its pid, if it could be
    /// read).
    InUse(Option<u32>),
    /// The file exists and is not in the folder's manifest: dualctl did not
    /// write it and does not overwrite it.
    NotOurs(PathBuf),
    /// Resuming was asked for, but a setting differs from the one the
    /// folder's study was run with.
    SettingDiffers {
        /// The setting (a scenario key such as `simulation.seed`, or a field
        /// of the study's settings file).
        key: String,
        /// Its value in the folder's study.
        journal: String,
        /// Its value in this run.
        this_run: String,
    },
    /// A file dualctl wrote was changed since: its checksum differs from
    /// the one in the folder's manifest (an edited `costs.csv`).
    Changed(PathBuf),
    /// A file dualctl needs to identify the folder's study (its
    /// `montecarlo.json`) cannot be read as what it should be: the file
    /// and why.
    Damaged {
        /// The file.
        path: PathBuf,
        /// What is wrong with it (the parser's words).
        why: String,
    },
    /// The journal's rows belong to another study and the folder's
    /// settings file is missing, so the study cannot be identified.
    ForeignJournal {
        /// The journal.
        journal: PathBuf,
        /// The settings hash of its rows (16 hex digits).
        found: String,
        /// This run's settings hash.
        expected: String,
    },
}

/// A failure of a study.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum StudyError {
    /// A setting is out of range (the key path names it).
    #[error(transparent)]
    Config(#[from] ConfigError),
    /// A scenario file is not valid TOML or has an unknown key.
    #[error("{}:{line}:{column}: {message}", path.display())]
    Parse {
        /// The file.
        path: PathBuf,
        /// 1-based line.
        line: usize,
        /// 1-based column.
        column: usize,
        /// What is wrong.
        message: String,
    },
    /// A file could not be read or written.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file or folder.
        path: PathBuf,
        /// The error.
        source: std::io::Error,
    },
    /// A file is larger than dualctl reads ([`crate::read`]'s caps).
    #[error("{}: {}", path.display(), too_large_text(*size, *cap, what))]
    TooLarge {
        /// The file.
        path: PathBuf,
        /// Its size (bytes), when it has one (not a device or a pipe).
        size: Option<u64>,
        /// The cap (bytes).
        cap: u64,
        /// What the file is ("scenario file", "costs.csv").
        what: &'static str,
    },
    /// A text file is not valid UTF-8.
    #[error("{}:{line}: not valid UTF-8", path.display())]
    NotUtf8 {
        /// The file.
        path: PathBuf,
        /// The 1-based line of the first invalid byte.
        line: usize,
    },
    /// The study refused to touch an output folder.
    #[error("'{}': {}", dir.display(), refusal_text(kind))]
    Refused {
        /// The folder.
        dir: PathBuf,
        /// Why.
        kind: Refusal,
    },
    /// The statistics could not be computed.
    #[error("statistics: {0}")]
    Stats(#[from] dualctl_stats::StatsError),
    /// A figure could not be drawn.
    #[error("figure: {0}")]
    Plot(#[from] dualctl_plot::PlotError),
    /// The worker thread pool could not be built.
    #[error("thread pool: {0}")]
    Pool(String),
    /// Rows handed to a journal are not whole trials of its run (a
    /// front-end's worker returned something else).
    #[error("journal: {0}")]
    Rows(String),
    /// Shards cannot be merged (nothing was written): the shard or trial
    /// named is missing, duplicated or of another study.
    #[error("merge: {0}")]
    Merge(String),
    /// A run stopped before its end by its front-end (Python's Ctrl-C):
    /// nothing was written.
    #[error("interrupted (nothing was written)")]
    Interrupted,
}

fn refusal_text(kind: &Refusal) -> String {
    match kind {
        Refusal::NotADirectory => "exists and is not a directory".into(),
        Refusal::Unusable(why) => format!("cannot be used: {why}"),
        Refusal::NotEmpty => "is not empty (nothing was written)".into(),
        Refusal::HoldsStudy { what, command } => {
            format!("already holds a {what} (nothing was changed; {command} resumes it)")
        }
        Refusal::SettingsDiffer(what) => {
            format!("the settings differ from those of the {what} there (nothing was changed)")
        }
        Refusal::Incomplete(p) => format!("'{}' is incomplete or from another study", p.display()),
        Refusal::NoSpace {
            file,
            needed,
            margin,
            available,
        } => no_space_text(file, *needed, *margin, *available),
        Refusal::InUse(pid) => format!("is in use by pid {}", pid_text(*pid)),
        Refusal::NotOurs(p) => format!(
            "'{}' was not written by dualctl (it is not in the folder's manifest); it is left as it is and nothing is overwritten",
            p.display()
        ),
        Refusal::SettingDiffers { key, journal, this_run } => format!(
            "the settings differ from those of the study there: {key}: journal has {journal}, this run {this_run} (nothing was changed)"
        ),
        Refusal::Changed(p) => format!(
            "'{}' was changed after dualctl wrote it (its checksum differs from the one in the folder's manifest; nothing was changed)",
            p.display()
        ),
        Refusal::Damaged { path, why } => format!(
            "'{}' is unreadable or damaged: {why} (nothing was changed)",
            path.display()
        ),
        Refusal::ForeignJournal { journal, found, expected } => format!(
            "'{}' belongs to another study (settings hash {found}, this run {expected}) and its settings file is missing (nothing was changed)",
            journal.display()
        ),
    }
}

/// The words of [`StudyError::TooLarge`].
fn too_large_text(size: Option<u64>, cap: u64, what: &str) -> String {
    let limit = format!("the {} ({cap} bytes) a {what} may be", bytes_text(cap));
    match size {
        Some(s) => format!("{} ({s} bytes), more than {limit}; not read", bytes_text(s)),
        None => format!("more than {limit} (read up to there); not used"),
    }
}

/// The words of [`Refusal::NoSpace`] (also the CLI's).
#[must_use]
pub fn no_space_text(file: &str, needed: u64, margin: u64, available: u64) -> String {
    format!(
        "{file} would take about {}, and {} is kept free beside a run's files, but only {} are free there (nothing was written; shorten the run or lengthen the period)",
        bytes_text(needed),
        bytes_text(margin),
        bytes_text(available)
    )
}

/// `512 B`, `320 kB`, `1.5 MB`, `2.0 GB` (decimal units).
#[must_use]
pub fn bytes_text(b: u64) -> String {
    let f = b as f64;
    if b < 1000 {
        format!("{b} B")
    } else if f < 1e6 {
        format!("{:.0} kB", f / 1e3)
    } else if f < 1e9 {
        format!("{:.1} MB", f / 1e6)
    } else {
        format!("{:.1} GB", f / 1e9)
    }
}

/// `N`, or `?` when the pid could not be read.
#[must_use]
pub fn pid_text(pid: Option<u32>) -> String {
    pid.map_or_else(|| "?".to_string(), |p| p.to_string())
}

impl StudyError {
    /// An I/O error on `path`.
    pub fn io(path: impl Into<PathBuf>) -> impl FnOnce(std::io::Error) -> Self {
        let path = path.into();
        move |source| Self::Io { path, source }
    }

    /// Whether the error is the user's input (a setting, a file, a refused
    /// folder) rather than a failure while running.
    #[must_use]
    pub fn is_input(&self) -> bool {
        matches!(
            self,
            Self::Config(_)
                | Self::Parse { .. }
                | Self::Refused { .. }
                | Self::Merge(_)
                | Self::TooLarge { .. }
                | Self::NotUtf8 { .. }
        )
    }
}

/// A core error met while building from settings the schema has already
/// checked (e.g. a controller of a validated plan): its key is the core's
/// field name, with no section guessed for it. Where the section is known,
/// [`ConfigError::from_core`](ConfigError::from_core) names it.
impl From<dualctl_core::RangeError> for StudyError {
    fn from(e: dualctl_core::RangeError) -> Self {
        Self::Config(ConfigError {
            key: e.key.to_string(),
            value: show_number(e.value),
            allowed: e.allowed.to_string(),
        })
    }
}

/// The result type of the study layer.
pub type Result<T, E = StudyError> = std::result::Result<T, E>;
