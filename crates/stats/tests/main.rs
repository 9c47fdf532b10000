//! The integration tests of `dualctl-stats`, one test binary for the crate
//! (one module per file beside this one): a binary links the whole
//! dependency tree, so one per file multiplied the link time of
//! `cargo test`. Run one file's tests with
//! `cargo test -p dualctl-stats --test stats <module>::`.

mod edge_cases;
mod properties;
mod published_tables;
mod reference;
mod stats_notes;
