//! The integration tests of `dualctl-study`, one test binary for the crate
//! (one module per file beside this one): a binary links the whole
//! dependency tree, so one per file multiplied the link time of
//! `cargo test`. Run one file's tests with
//! `cargo test -p dualctl-study --test study <module>::`.

mod custom;
mod custom_faultbench;
mod divergence;
mod experiment_custom;
mod journal_integrity;
mod provenance;
