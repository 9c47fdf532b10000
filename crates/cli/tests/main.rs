//! The integration tests of `dualctl`, one test binary for the crate
//! (one module per file beside this one): a binary links the whole
//! dependency tree, so one per file multiplied the link time of
//! `cargo test`. Run one file's tests with
//! `cargo test -p dualctl --test cli <module>::`.

mod baselines;
mod bounds;
mod byte_identity;
mod calibrate;
mod cli;
mod data_reliability;
mod experiment;
mod experiment_baselines;
mod faultbench;
mod first_hour;
mod first_hour_ii;
mod io;
mod montecarlo;
mod probing;
mod scenario;
mod scenario_faults;
mod shard;
mod study;
mod support;
