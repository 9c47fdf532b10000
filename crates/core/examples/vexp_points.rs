//! Prints `x  vexp::exp(x)  libm::exp(x)` (round-trip decimals) for 10⁵
//! seeded uniform points of each range checked in `vexp`'s documentation,
//! for an independent accuracy check against the exact value:
//!
//! ```sh
//! cargo run --release -p dualctl-core --example vexp_points | python3 scripts/vexp_accuracy.py
//! ```

use rand::{RngExt, SeedableRng};
use std::io::Write;

fn main() -> std::io::Result<()> {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
    let mut out = std::io::BufWriter::new(std::io::stdout().lock());
    for (lo, hi) in [
        (-745.0, 710.0),
        (-64.0, 64.0),
        (-2.0, 2.0),
        (-745.13, -708.4),
    ] {
        for _ in 0..100_000 {
            let x: f64 = rng.random_range(lo..=hi);
            writeln!(
                out,
                "[{lo},{hi}] {x:?} {:?} {:?}",
                dualctl_core::vexp::exp(x),
                libm::exp(x)
            )?;
        }
    }
    out.flush()
}
