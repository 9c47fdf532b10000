//! The integration tests of `dualctl-core`, one test binary for the crate
//! (one module per file beside this one): a binary links the whole
//! dependency tree, so one per file multiplied the link time of
//! `cargo test`. Run one file's tests with
//! `cargo test -p dualctl-core --test core <module>::`.

mod baselines;
mod config;
mod estimators;
mod laws;
