//! # dualctl-study
//!
//! The layer between the simulator and the user: one configuration schema
//! and the studies of the paper, as plain library calls that every
//! front-end (the `dualctl` CLI today; Python and a C ABI next) shares.
//!
//! | module | what |
//! |---|---|
//! | [`config`] | the scenario schema (TOML, serde): every key once, with its range; [`Scenario::with_values`] for overrides; [`Scenario::build`] into a ready-to-run [`Plan`] |
//! | [`simulate`], [`compare`] | one run; Fig. 5 |
//! | [`montecarlo`], [`journal`] | Section IV-A2: the resumable, journaled trials |
//! | [`shard`] | one Monte Carlo study split into shards (`t mod N = I`) and merged back, byte-identical |
//! | [`analysis`] | Table II and its statistics, the paper's claims, `stats.json`, `report.md` |
//! | [`sweep`] | sweeps beyond the paper |
//! | [`design`] | what-if studies: points in scenario space, each a Monte Carlo on the same trials, with paired comparisons and the claims |
//! | [`experiment`] | Section IV-B on the realistic plant (Fig. 9) |
//! | [`mujoco`] | the `[mujoco]` section and the Section IV-B setup of the Python MuJoCo plant |
//! | [`reproduce`] | every result of the paper in one folder |
//! | [`figures`], [`write`](mod@write) | the paper's figures; atomic CSV and JSON writers |
//! | [`read`] | reading input files, each with a size cap |
//! | [`error`] | one typed error, [`StudyError`] |
//!
//! ## What this crate owns, and what it must not do
//! It owns configuration, provenance, result files and their formats,
//! analysis and figures. It computes no dynamics or control itself (that is
//! `dualctl-sim` and `dualctl-core`), parses no command line, prints
//! nothing and shows no progress (callbacks report it), and its messages
//! name keys, files and folders, never a command-line flag: a front-end
//! maps a key to its own words. Every file it writes is written to a
//! temporary name and renamed when complete.
#![deny(missing_docs)]

pub mod analysis;
pub mod compare;
/// The configuration layer: every scenario key, its schema, validation and
/// the [`Plan`] a valid scenario builds (crate `dualctl-scenario`).
pub use dualctl_scenario as config;
pub mod design;
pub mod error;
pub mod experiment;
pub mod faultbench;
pub mod figures;
pub mod journal;
pub mod merge;
pub mod montecarlo;
pub use dualctl_scenario::mujoco;
pub mod mujoco_setup;
pub mod read;
pub mod reproduce;
pub mod shard;
pub mod simulate;
pub mod space;
pub mod sweep;
pub mod write;

pub use config::{ConfigError, Plan, Scenario};
pub use error::{Refusal, StudyError};
