//! # dualctl-bench
//!
//! The benchmarks of dualctl live in this package's `benches/` so that
//! `cargo test --workspace` does not build criterion:
//!
//! | bench | what |
//! |---|---|
//! | `step` | one control step of each of the eight controllers, the estimators alone, the Cholesky factor and one network evaluation, the plant (`docs/perf/README.md`) |
//! | `scaling` | cost against the number of neurons and the trajectory length |
//! | `export_trace` | exports a closed-loop trace for the peers in `peer/` and `peer-cpp/` and times dualctl on it |
//!
//! ```sh
//! cargo bench -p dualctl-bench --bench step -- --warm-up-time 1 --measurement-time 3
//! ```
//!
//! Beside `benches/`, this package's folder holds what they are compared
//! with and the harnesses that run it: the filterpy and C++/Eigen peers
//! (`peer/`, `peer-cpp/`), the Python binding's timing (`python/`), the Ray
//! scale run (`distributed/`) and the end-to-end `montecarlo.sh` (see
//! this package's `README.md`).
//!
//! The library itself is empty.
#![deny(missing_docs)]
