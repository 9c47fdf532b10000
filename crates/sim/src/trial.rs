//! The per-trial randomisation of the Monte Carlo study (Section IV-A):
//! a point mass `m_p ~ U(0, 10) kg` at `d_p ~ U(−0.5, 0.5) m` on the
//! longitudinal axis, and viscous friction `F_c = diag(F_r, F_l)` with each
//! entry `~ U(0.001, 0.5)`.

use crate::controllers::{loaded_robot, ControllerSettings};
use crate::rng::{stream, trial_seed, Stream};
use crate::run::SimConfig;
use dualctl_core::math::{ParamVec, Pose};
use dualctl_core::{Friction, RangeError, ReferenceTrajectory, Robot};
use rand::RngExt;

/// Ranges `[lo, hi]` of the per-trial uniform draws (defaults: Section
/// IV-A); also the `[randomisation]` section of a scenario file.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct TrialRanges {
    /// Load mass range (kg).
    #[serde(deserialize_with = "crate::fixed::array")]
    pub load_mass: [f64; 2],
    /// Load offset range (m).
    #[serde(deserialize_with = "crate::fixed::array")]
    pub load_offset: [f64; 2],
    /// Friction coefficient range (N m s/rad), each wheel.
    #[serde(deserialize_with = "crate::fixed::array")]
    pub friction: [f64; 2],
}

impl Default for TrialRanges {
    fn default() -> Self {
        Self {
            load_mass: [0.0, 10.0],
            load_offset: [-0.5, 0.5],
            friction: [0.001, 0.5],
        }
    }
}

/// One trial's robot.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct TrialParams {
    /// Load mass `m_p` (kg).
    pub load_mass: f64,
    /// Load offset `d_p` (m).
    pub load_offset: f64,
    /// Right-wheel friction `F_r`.
    pub friction_r: f64,
    /// Left-wheel friction `F_l`.
    pub friction_l: f64,
}

impl TrialParams {
    /// Draws a trial from the trial stream of `seed`.
    #[must_use]
    pub fn draw(seed: u64, ranges: &TrialRanges) -> Self {
        let mut rng = stream(seed, Stream::Trial);
        let mut u = |[lo, hi]: [f64; 2]| lo + (hi - lo) * rng.random::<f64>();
        let load_mass = u(ranges.load_mass);
        let load_offset = u(ranges.load_offset);
        let friction_r = u(ranges.friction);
        let friction_l = u(ranges.friction);
        Self {
            load_mass,
            load_offset,
            friction_r,
            friction_l,
        }
    }

    /// The loaded Table I robot of this trial.
    pub fn robot(&self) -> Result<Robot, RangeError> {
        loaded_robot(
            self.load_mass,
            self.load_offset,
            Friction::new(self.friction_r, self.friction_l)?,
        )
    }
}

/// Everything trial `index` of a study draws, shared by the Monte Carlo
/// comparison and the sweeps: its seed [`trial_seed`]`(master, index)`, its
/// robot, its `ẑ₀` and its run settings (zero initial tracking error, the
/// trajectory's duration, no records).
#[derive(Debug, Clone, PartialEq)]
pub struct TrialSetup<const N: usize> {
    /// The trial's seed.
    pub seed: u64,
    /// Its robot's load and friction.
    pub params: TrialParams,
    /// Its robot.
    pub robot: Robot,
    /// Its initial estimate ([`ControllerSettings::prior_draw`]).
    pub z0: ParamVec<N>,
    /// Its run settings.
    pub sim: SimConfig,
}

impl<const N: usize> TrialSetup<N> {
    /// The draws of trial `index` of the study with master seed `master`.
    pub fn new(
        master: u64,
        index: u64,
        ranges: &TrialRanges,
        settings: &ControllerSettings,
        trajectory: &dyn ReferenceTrajectory,
        sim: &SimConfig,
    ) -> Result<Self, RangeError> {
        let seed = trial_seed(master, index);
        let params = TrialParams::draw(seed, ranges);
        Ok(Self {
            seed,
            params,
            robot: params.robot()?,
            z0: settings.prior_draw::<N>(seed),
            sim: SimConfig {
                seed,
                record: false,
                duration: trajectory.duration(),
                initial_error: Pose::zeros(),
                ..*sim
            },
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn draws_are_in_range_and_reproducible() {
        let r = TrialRanges::default();
        for s in 0..200 {
            let t = TrialParams::draw(s, &r);
            assert!((0.0..10.0).contains(&t.load_mass));
            assert!((-0.5..0.5).contains(&t.load_offset));
            assert!((0.001..0.5).contains(&t.friction_r));
            assert!((0.001..0.5).contains(&t.friction_l));
            assert_eq!(t, TrialParams::draw(s, &r));
        }
        assert_ne!(TrialParams::draw(1, &r), TrialParams::draw(2, &r));
    }
}
