//! The output room: everything that reads or writes a file of dualctl's.
//!
//! | module | owns |
//! |---|---|
//! | [`atomic`] | the atomic writers: bytes, CSV, JSON, figures, each to a temporary name renamed when complete |
//! | [`folder`] | the output folder: its claim, its lock and its manifest |
//! | [`timeseries`] | the format of `timeseries*.csv` |
//! | `temp` | the temporary-name-then-rename primitive and the checksum hash both share |
//! | [`read`] | reading an input file, each with a size cap |
//! | [`figures`] | the composition of the run figures (one run, Fig. 5, Fig. 9) |
//!
//! The writers and the folder functions are re-exported here, so that a
//! run kind writes `crate::output::write_json(…)` without knowing which
//! file of the room holds it.

pub mod atomic;
pub mod figures;
pub mod folder;
pub mod read;
mod temp;
pub mod timeseries;

pub use atomic::*;
pub use folder::*;
pub use temp::fnv1a64;
pub use timeseries::*;
