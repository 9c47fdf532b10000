//! Sweeps (`dualctl sweep q3 | neurons | gains`): predefined studies of
//! one factor ([`crate::design`]), the same trials at every point, with the
//! study's files (`study.csv`, `pairs.csv`, `claims.csv`, `report.md`, the
//! factor's figure, `points/NNN/`).
//!
//! | sweep | factor |
//! |---|---|
//! | `q3` | `controller.q3_ratio` from `from` to `to` in `points` steps, each in `[−1, 0]` (−1: HCE, 0: cautious, −0.8: the paper's dual) |
//! | `neurons` | `controller.neurons` (with `controller.kappa = 3 − N` when the scenario's `κ` is not 0) |
//! | `gains` | `controller.k1`, `k2`, `k3` together, the scenario's times each factor in `(0, 100]` |

use crate::config::{ConfigError, Scenario};
use crate::design::{Design, Factor, Keys, Study, StudyFile, StudyOptions, StudyOutcome};
use crate::error::{Result, StudyError};
use dualctl_sim::controllers::{NEURONS_ALLOWED, SUPPORTED_NEURONS};
use std::path::Path;
use toml::Value;

/// The swept setting and its values.
#[derive(Debug, Clone, PartialEq)]
pub enum Sweep {
    /// `Q₃ = c Q₁` for `points` values of `c` from `from` to `to`.
    Q3 {
        /// First `c`.
        from: f64,
        /// Last `c`.
        to: f64,
        /// Number of points, in `[2, 1000]`.
        points: usize,
    },
    /// The network size `L`.
    Neurons(Vec<usize>),
    /// A common factor on the kinematic gains.
    Gains(Vec<f64>),
}

fn bad(key: &str, value: impl std::fmt::Display, allowed: &str) -> StudyError {
    StudyError::Config(ConfigError {
        key: key.to_string(),
        value: value.to_string(),
        allowed: allowed.to_string(),
    })
}

impl Sweep {
    /// The command name (`q3`, `neurons`, `gains`).
    #[must_use]
    pub fn name(&self) -> &'static str {
        match self {
            Sweep::Q3 { .. } => "q3",
            Sweep::Neurons(_) => "neurons",
            Sweep::Gains(_) => "gains",
        }
    }

    /// The sweep's factor on `base`, validated (keys `sweep.from`,
    /// `sweep.to`, `sweep.points`, `sweep.values` in errors).
    pub fn factor(&self, base: &Scenario) -> Result<Factor> {
        let f = |v: f64| Value::Float(v);
        let factor = match self {
            Sweep::Q3 { from, to, points } => {
                if *points < 2 || *points > 1000 {
                    return Err(bad("sweep.points", points, "in [2, 1000]"));
                }
                for (key, v) in [("sweep.from", from), ("sweep.to", to)] {
                    if !(-1.0..=0.0).contains(v) {
                        return Err(bad(key, v, "in [-1, 0]"));
                    }
                }
                Factor {
                    key: Keys::One("controller.q3_ratio".into()),
                    levels: (0..*points)
                        .map(|i| f(from + (to - from) * i as f64 / (*points - 1) as f64))
                        .collect(),
                }
            }
            Sweep::Neurons(values) => {
                for &l in values {
                    if !SUPPORTED_NEURONS.contains(&l) {
                        return Err(bad("sweep.values", l, &format!("each {NEURONS_ALLOWED}")));
                    }
                }
                let int = |l: usize| Value::Integer(l as i64);
                if base.controller.kappa == 0.0 {
                    Factor {
                        key: Keys::One("controller.neurons".into()),
                        levels: values.iter().map(|&l| int(l)).collect(),
                    }
                } else {
                    Factor {
                        key: Keys::Many(vec![
                            "controller.neurons".into(),
                            "controller.kappa".into(),
                        ]),
                        levels: values
                            .iter()
                            .map(|&l| Value::Array(vec![int(l), f(3.0 - (5 * l + 2) as f64)]))
                            .collect(),
                    }
                }
            }
            Sweep::Gains(values) => {
                let c = &base.controller;
                let mut levels = Vec::new();
                for &x in values {
                    if !(x > 0.0 && x.is_finite() && x <= 100.0) {
                        return Err(bad("sweep.values", x, "each in (0, 100]"));
                    }
                    levels.push(Value::Array(vec![f(c.k1 * x), f(c.k2 * x), f(c.k3 * x)]));
                }
                Factor {
                    key: Keys::Many(vec![
                        "controller.k1".into(),
                        "controller.k2".into(),
                        "controller.k3".into(),
                    ]),
                    levels,
                }
            }
        };
        if factor.levels.is_empty() {
            return Err(bad("sweep.values", "(none)", "at least one value"));
        }
        Ok(factor)
    }

    /// The study of this sweep on `base`: `trials` trials per point with
    /// the base's seed.
    pub fn study(&self, base: &Scenario, trials: u64) -> Result<Study> {
        let file = StudyFile {
            base: None,
            trials,
            seed: base.simulation.seed,
            design: Design::Full,
            factors: vec![self.factor(base)?],
        };
        Study::from_scenario(base.clone(), file)
    }
}

/// Runs `sweep` on `base` into `dir`: the predefined study
/// ([`Sweep::study`]) through [`crate::design::run`].
pub fn run(
    sweep: &Sweep,
    base: &Scenario,
    trials: u64,
    options: &StudyOptions,
    dir: &Path,
    progress: &(dyn Fn(usize, usize) + Sync),
) -> Result<StudyOutcome> {
    let study = sweep.study(base, trials)?;
    crate::design::run(&study, dir, options, progress)
}
