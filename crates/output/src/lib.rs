//! # dualctl-output
//!
//! The file layer of dualctl: every file the library and its front-ends
//! (the CLI, Python, the C ABI) read or write goes through this crate.
//!
//! | module | owns |
//! |---|---|
//! | [`atomic`] | the atomic writers: bytes, CSV, JSON, figures, each to a temporary name renamed when complete |
//! | [`folder`] | the output folder: its claim, its lock and its manifest |
//! | [`timeseries`] | the format of `timeseries*.csv` |
//! | `temp` | the temporary-name-then-rename primitive and the checksum hash both share |
//! | [`read`] | reading an input file, each with a size cap |
//! | [`error`] | the one typed error of the library layer, [`StudyError`], and its [`Refusal`]s |
//!
//! The writers and the folder functions are re-exported at the root, so
//! that a caller writes `write_json(…)` without knowing which module holds
//! it; `dualctl-study` re-exports this crate as `dualctl_study::output`
//! (and its error as `dualctl_study::error`).
//!
//! ## What this crate owns, and what it must not do
//! It owns the three rules of dualctl's files:
//! - every file dualctl writes is written to a temporary name beside it
//!   and renamed over it when complete (a reader never sees a part);
//! - an output folder's manifest lists the files dualctl wrote there, so a
//!   file it did not write is never overwritten, and a forced command
//!   removes only the files the manifest lists;
//! - every input file is read with a size cap ([`read::SETTINGS_CAP`],
//!   [`read::TABLE_CAP`]).
//!
//! It runs nothing (no simulation, no study), analyses nothing and composes
//! no figure (it writes a figure it is given); those are `dualctl-study`'s.
//! It prints nothing, and its messages name files and folders, never a
//! command-line flag.
#![deny(missing_docs)]

pub mod atomic;
pub mod error;
pub mod folder;
pub mod read;
mod temp;
pub mod timeseries;

pub use atomic::*;
pub use error::{Refusal, StudyError};
pub use folder::*;
pub use temp::{fnv1a64, fnv1a64_parts};
pub use timeseries::*;
