//! # dualctl-bench
//!
//! The benchmarks of dualctl live in this package's `benches/` so that
//! `cargo test --workspace` does not build criterion:
//!
//! | bench | what |
//! |---|---|
//! | `step` | one control step of each of the eight controllers, the estimators alone, the Cholesky factor and one network evaluation, the plant (`docs/perf/README.md`) |
//! | `scaling` | cost against the number of neurons and the trajectory length |
//! | `export_trace` | exports a closed-loop trace for the peers in `bench/` and times dualctl on it |
//!
//! ```sh
//! cargo bench -p dualctl-bench --bench step -- --warm-up-time 1 --measurement-time 3
//! ```
//!
//! The library itself is empty.
#![deny(missing_docs)]
