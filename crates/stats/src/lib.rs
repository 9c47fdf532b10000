//! Statistical tests for the dualctl Table II analysis.
//!
//! Bugeja & Fabri compare controllers with SPSS: descriptive statistics,
//! Levene's test, the Welch and Brown–Forsythe robust tests of equality of
//! means, the Kruskal–Wallis test and Games–Howell post-hoc comparisons. This
//! crate implements each of them as a pure function with its formula written
//! out in the rustdoc, and is checked against scipy / pingouin (and R where
//! available) in `tests/reference.rs`.
//!
//! * Descriptives: [`describe`], [`quantile`] (type 7), [`quantile_type6`]
//!   (SPSS's default percentile definition).
//! * Omnibus tests: [`levene`], [`welch_anova`], [`brown_forsythe_means`],
//!   [`one_way_anova`], [`kruskal_wallis`].
//! * Pairwise: [`games_howell`], [`welch_t`].
//! * Distributions: [`ptukey`], [`ptukey_sf`], [`qtukey`] (studentized
//!   range), and the survival functions [`f_sf`], [`chi2_sf`], [`t_sf`].
//!
//! # What this crate owns, and what it must not do
//!
//! It owns the statistical tests and nothing else: no I/O, no controller,
//! no knowledge of Table II's layout (that is `dualctl-study`'s analysis).
//! It depends on no other dualctl crate.
//!
//! # Conventions
//!
//! * Groups are passed as `&[&[f64]]`; results refer to groups by index.
//! * Nothing returns `NaN`: invalid or degenerate input gives a
//!   [`StatsError`]. Every public function is pure and returns a [`Result`],
//!   which is itself `#[must_use]` (an extra `#[must_use]` on the functions
//!   would trip clippy's `double_must_use`).
//! * The group tests are scale-invariant and rescale extreme data internally
//!   (by an exact power of two), so values near the ends of the `f64` range
//!   do not overflow.
//! * p-values are upper-tail survival functions evaluated directly (no
//!   `1 − cdf`), so they stay accurate down to ≈ 1e-300 and are floored at
//!   `0.0` when they underflow.
//! * Variances use the `n − 1` denominator.
//!
//! # Example
//!
//! ```
//! use dualctl_stats::{brown_forsythe_means, games_howell, levene, welch_anova};
//!
//! let a = [2.1, 2.5, 1.9, 2.8, 2.2];
//! let b = [3.0, 3.9, 2.7, 4.4, 3.1, 3.5];
//! let c = [2.0, 2.2, 2.1, 1.8];
//! let groups: [&[f64]; 3] = [&a, &b, &c];
//!
//! let lev = levene(&groups)?;
//! let welch = welch_anova(&groups)?;
//! let bf = brown_forsythe_means(&groups)?;
//! assert!(welch.p < 0.05 && bf.p < 0.05);
//! assert_eq!((lev.df1, lev.df2), (2.0, 12.0));
//!
//! for pair in games_howell(&groups)? {
//!     println!("{} vs {}: diff {:.3}, p = {:.4}", pair.a, pair.b, pair.mean_diff, pair.p);
//! }
//! # Ok::<(), dualctl_stats::StatsError>(())
//! ```
#![deny(missing_docs)]

mod describe;
pub mod dist;
mod error;
mod median_ci;
mod oneway;
mod posthoc;
mod sort;
pub mod tukey;
mod validate;

pub use describe::{describe, quantile, quantile_type6, Describe};
pub use dist::{chi2_sf, f_sf, t_sf};
pub use error::{Result, StatsError};
pub use median_ci::{median_ci, median_ci_ranks};
pub use oneway::{
    brown_forsythe_means, kruskal_wallis, levene, one_way_anova, welch_anova, ChiSquareTest, FTest,
};
pub use posthoc::{games_howell, welch_t, PairTest, TTest};
pub use sort::{sort_by_total_key, sort_total};
pub use tukey::{ptukey, ptukey_sf, qtukey};
