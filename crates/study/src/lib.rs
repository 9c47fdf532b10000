//! # dualctl-study
//!
//! The layer between the simulator and the user: one configuration schema
//! and the studies of the paper, as plain library calls that every
//! front-end (the `dualctl` CLI today; Python and a C ABI next) shares.
//!
//! The crate is a set of rooms; each owns one thing, says so in its own
//! documentation, and no two rooms import each other (no circle between
//! modules):
//!
//! | room | owns |
//! |---|---|
//! | [`config`] | the scenario schema (TOML, serde): every key once, with its range; [`Scenario::with_values`] for overrides; [`Scenario::build`] into a ready-to-run [`Plan`] |
//! | [`mujoco`] | the `[mujoco]` section of the Python MuJoCo plant |
//! | [`error`] | one typed error, [`StudyError`], and its [`Refusal`]s (crate `dualctl-output`) |
//! | [`output`] | every file dualctl reads or writes: atomic writers, the output folder (claim, lock, manifest), the time-series format, capped reads (crate `dualctl-output`) |
//! | [`figures`] | the composition of the run figures: one run, Fig. 5, Fig. 9 |
//! | [`analysis`] | Table II and its statistics, `stats.json`, `report.md` ([`analysis::claims`]: the paper's claims about Figs. 5 and 9) |
//! | [`simulate`], [`compare`] | one run; Fig. 5 |
//! | [`journal`] | the resumable, journaled trials of a Monte Carlo study |
//! | [`montecarlo`] | Section IV-A2: the Monte Carlo study, split into shards ([`montecarlo::shard`]) and merged back byte-identical ([`montecarlo::merge`]) |
//! | [`design`] | what-if studies: points in scenario space ([`design::space`]), each a Monte Carlo on the same trials, with paired comparisons and the claims; sweeps beyond the paper ([`design::sweep`]) |
//! | [`experiment`] | Section IV-B on the realistic plant (Fig. 9), and its setup on the MuJoCo plant ([`experiment::mujoco_setup`]) |
//! | [`faultbench`] | the fault bench: every controller under every fault |
//! | [`reproduce`] | every result of the paper in one folder |
//! | [`calibrate`] | fitting the parameters a paper leaves open to its table, with a confirmation on fresh trials |
//! | [`probing`] | how much the dual laws probe, and when: each dual run beside the cautious and HCE laws' torques from the same state |
//!
//! ## What this crate owns, and what it must not do
//! It owns the studies: provenance, the result files and their contents,
//! analysis and figures. It computes no dynamics or control itself (that is
//! `dualctl-sim` and `dualctl-core`), reads and writes files only through
//! `dualctl-output` (every file to a temporary name renamed when complete,
//! in a folder whose manifest lists what dualctl wrote), parses no command
//! line, prints nothing and shows no progress (callbacks report it), and
//! its messages name keys, files and folders, never a command-line flag: a
//! front-end maps a key to its own words.
#![deny(missing_docs)]

pub mod analysis;
pub mod calibrate;
pub mod compare;
/// The configuration layer: every scenario key, its schema, validation and
/// the [`Plan`] a valid scenario builds (crate `dualctl-scenario`).
pub use dualctl_scenario as config;
pub mod design;
/// The one typed error of the library layer and its refusals (crate
/// `dualctl-output`, which raises most of them).
pub use dualctl_output::error;
pub mod experiment;
pub mod faultbench;
pub mod figures;
pub mod journal;
pub mod montecarlo;
/// Every file dualctl reads or writes: atomic writers, the output folder
/// (claim, lock, manifest), the time-series format, capped reads (crate
/// `dualctl-output`).
pub use dualctl_output as output;
pub use dualctl_scenario::mujoco;
pub mod probing;
pub mod reproduce;
pub mod simulate;

pub use config::{ConfigError, Plan, Scenario};
pub use error::{Refusal, StudyError};
