//! The `[mujoco]` section of a scenario: what only the MuJoCo plant of the
//! Python package (`python -m dualctl.mujoco`, issue 16) has — the floor,
//! the casters, the solver, where the pose comes from, a slip patch and a
//! bump. Every `dualctl` CLI command ignores the section (it configures a
//! plant the CLI does not have); the same file runs on the realistic plant
//! with `dualctl experiment` and on MuJoCo with `python -m dualctl.mujoco
//! experiment`.
//!
//! What the MuJoCo front-end needs beyond the section (the controllers of
//! Section IV-B, its refusal of `faults`) is `dualctl_study::mujoco_setup`.

use crate::error::ConfigError;
use serde::{Deserialize, Serialize};

dualctl_sim::named_enum! {
    /// Where the controllers' pose comes from on the MuJoCo plant.
    #[derive(Default)]
    pub enum PoseSource ("pose source") {
        /// The chassis body's true pose (default; what the realistic plant gives).
        #[default]
        GroundTruth = "ground-truth",
        /// Dead reckoning from the wheel angles (what the real robot has): it
        /// drifts when a wheel slips.
        Odometry = "odometry",
    }
}

dualctl_sim::named_enum! {
    /// MuJoCo's constraint solver (`<option solver=…>`).
    #[derive(Default)]
    pub enum MujocoSolver ("MuJoCo solver") {
        /// Newton (default, MuJoCo's default).
        #[default]
        Newton = "newton",
        /// Conjugate gradient.
        Cg = "cg",
        /// Projected Gauss-Seidel.
        Pgs = "pgs",
    }
}

dualctl_sim::named_enum! {
    /// MuJoCo's friction cone (`<option cone=…>`).
    #[derive(Default)]
    pub enum FrictionCone ("friction cone") {
        /// Elliptic (default here: isotropic, no pyramid-edge artefacts).
        #[default]
        Elliptic = "elliptic",
        /// Pyramidal (MuJoCo's own default).
        Pyramidal = "pyramidal",
    }
}

/// The `[mujoco]` section (SI units). Defaults: a dry floor (μ = 1) on
/// which the wheels roll without slip up to the motors' torque limit, two
/// frictionless casters 0.3 m ahead of and behind the axle, a 1 ms time
/// step, Newton with an elliptic cone, ground-truth pose, measured wheel
/// speeds through the realistic plant's encoder in experiments, no slip
/// patch, no bump.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct MujocoSection {
    /// Sliding friction coefficient μ of the floor against the wheels
    /// (in (0, 10]; default 1).
    pub floor_friction: f64,
    /// Number of passive casters: 1 (ahead of the axle) or 2 (ahead and
    /// behind; default).
    pub casters: u32,
    /// Distance of each caster from the axle along the chassis (m; in
    /// [0.05, 1]; default 0.3).
    pub caster_offset: f64,
    /// Sliding friction of the caster balls (in [0, 10]; default 0 =
    /// frictionless, a swivel caster's drag neglected; the geom has
    /// `priority` so that its friction, not the floor's, is used).
    pub caster_friction: f64,
    /// Vertical spring of each caster (N/m; in [0, 1e6]; default 0 = the
    /// casters are rigid on the chassis). Rigid, two casters and two wheels
    /// are four fixed supports: a front caster lifted by a step lifts the
    /// wheels off the floor and the robot stalls at any torque
    /// (docs/mujoco.md). Sprung: each caster ball is on a vertical slide
    /// joint of this stiffness, damping 0.005 s x stiffness.
    pub caster_stiffness: f64,
    /// MuJoCo time step (s; in [1e-4, 5e-3], and every control period, 5 ms
    /// in an experiment, `controller.period` in a Monte Carlo, must be a
    /// whole number of steps; default 1e-3).
    pub timestep: f64,
    /// Constraint solver.
    pub solver: MujocoSolver,
    /// Solver iterations (in [1, 1000]; default 100).
    pub iterations: u32,
    /// Extra no-slip iterations (in [0, 1000]; default 0).
    pub noslip_iterations: u32,
    /// Friction cone.
    pub cone: FrictionCone,
    /// Ratio of frictional to normal constraint impedance (in [1, 1000];
    /// default 1).
    pub impratio: f64,
    /// Time constant of the soft contacts (s): `solref = "contact_timeconst 1"`
    /// on every geom (in [2 x timestep, 1] s; default 0.002, the stiffest
    /// MuJoCo resolves at the 1 ms step). A MuJoCo setting the paper does not
    /// fix: the default is the one at which MuJoCo agrees best with the rigid
    /// rolling wheel of the model (1)+(5) (docs/mujoco.md: open loop 0.0014 m
    /// against 0.018 m at MuJoCo's own 0.02 s). At 0.02 the wheels sink
    /// 0.15 mm and roll on a radius 0.1 % short of `r`, and the adaptive
    /// controllers' steady tracking error is 18x larger (2.6e-3 m against
    /// 1.4e-4 m): a kinematic error they, learning dynamics only, cannot
    /// remove.
    pub contact_timeconst: f64,
    /// Where the controllers' pose comes from.
    pub pose: PoseSource,
    /// Experiments only: measure wheel speeds through the realistic plant's
    /// encoder model (when `experiment.effects.encoder` is on too; default
    /// true). Off: the exact joint velocities.
    pub encoder: bool,
    /// A rectangle `[x0, y0, x1, y1]` (m) of floor with friction
    /// `slip_friction`; empty (default) = none.
    pub slip_patch: Vec<f64>,
    /// Sliding friction μ inside the slip patch (in (0, 10]; default 0.1).
    pub slip_friction: f64,
    /// Where the bump starts along x (m; in [-100, 100]; default 1).
    pub bump_x: f64,
    /// Length of the bump along x (m; in (0, 100]; default 0.2).
    pub bump_length: f64,
    /// Height of the bump, a box across the floor (m; in [0, 0.03];
    /// default 0 = no bump; the wheel radius is 0.0625 m).
    pub bump_height: f64,
}

impl Default for MujocoSection {
    fn default() -> Self {
        Self {
            floor_friction: 1.0,
            casters: 2,
            caster_offset: 0.3,
            caster_friction: 0.0,
            caster_stiffness: 0.0,
            timestep: 1e-3,
            solver: MujocoSolver::Newton,
            iterations: 100,
            noslip_iterations: 0,
            cone: FrictionCone::Elliptic,
            impratio: 1.0,
            contact_timeconst: 0.002,
            pose: PoseSource::GroundTruth,
            encoder: true,
            slip_patch: Vec::new(),
            slip_friction: 0.1,
            bump_x: 1.0,
            bump_length: 0.2,
            bump_height: 0.0,
        }
    }
}

fn check(
    ok: bool,
    key: &str,
    value: String,
    allowed: &str,
) -> std::result::Result<(), ConfigError> {
    if ok {
        Ok(())
    } else {
        Err(ConfigError {
            key: format!("mujoco.{key}"),
            value,
            allowed: allowed.to_string(),
        })
    }
}

/// Whether `period` is a whole number of `step`s (to 1e-9 relative).
fn whole_steps(period: f64, step: f64) -> bool {
    let n = (period / step).round();
    n >= 1.0 && (n * step - period).abs() <= 1e-9 * period
}

impl MujocoSection {
    /// Whether every key has its default (the section is then not written).
    #[must_use]
    pub fn is_default(&self) -> bool {
        *self == Self::default()
    }

    /// Checks every key (`mujoco.…`), the time step against the
    /// experiments' 5 ms control period included. Part of
    /// [`Scenario::validate`](crate::Scenario::validate); `controller.period` is not checked here (the
    /// CLI ignores the section, so a period MuJoCo cannot hold must not
    /// refuse a CLI run): the MuJoCo Monte Carlo calls [`Self::check_period`].
    pub fn validate(&self) -> std::result::Result<(), ConfigError> {
        let s = |v: f64| crate::error::show_number(v);
        check(
            self.floor_friction > 0.0 && self.floor_friction <= 10.0,
            "floor_friction",
            s(self.floor_friction),
            "in (0, 10]",
        )?;
        check(
            (1..=2).contains(&self.casters),
            "casters",
            self.casters.to_string(),
            "1 or 2",
        )?;
        check(
            (0.05..=1.0).contains(&self.caster_offset),
            "caster_offset",
            s(self.caster_offset),
            "in [0.05, 1] m",
        )?;
        check(
            (0.0..=10.0).contains(&self.caster_friction),
            "caster_friction",
            s(self.caster_friction),
            "in [0, 10]",
        )?;
        check(
            (0.0..=1e6).contains(&self.caster_stiffness),
            "caster_stiffness",
            s(self.caster_stiffness),
            "in [0, 1000000] N/m (0 = rigid)",
        )?;
        check(
            (1e-4..=5e-3).contains(&self.timestep),
            "timestep",
            s(self.timestep),
            "in [0.0001, 0.005] s",
        )?;
        let exp_period = dualctl_sim::experiment::section_iv_b_controller(
            dualctl_sim::realistic::RealisticConfig::nominal(),
        )
        .period;
        check(
            whole_steps(exp_period, self.timestep),
            "timestep",
            s(self.timestep),
            &format!(
                "a whole fraction of the control periods ({} s in an experiment)",
                s(exp_period)
            ),
        )?;
        check(
            (1..=1000).contains(&self.iterations),
            "iterations",
            self.iterations.to_string(),
            "in [1, 1000]",
        )?;
        check(
            self.noslip_iterations <= 1000,
            "noslip_iterations",
            self.noslip_iterations.to_string(),
            "in [0, 1000]",
        )?;
        check(
            (1.0..=1000.0).contains(&self.impratio),
            "impratio",
            s(self.impratio),
            "in [1, 1000]",
        )?;
        check(
            self.contact_timeconst >= 2.0 * self.timestep && self.contact_timeconst <= 1.0,
            "contact_timeconst",
            s(self.contact_timeconst),
            &format!(
                "in [2 x timestep, 1] s = [{}, 1] s (MuJoCo resolves no faster contact)",
                s(2.0 * self.timestep)
            ),
        )?;
        let p = &self.slip_patch;
        check(
            p.is_empty()
                || (p.len() == 4
                    && p.iter().all(|v| v.is_finite() && v.abs() <= 100.0)
                    && p[0] < p[2]
                    && p[1] < p[3]),
            "slip_patch",
            format!("{p:?}"),
            "[] or [x0, y0, x1, y1] m with x0 < x1, y0 < y1, each within 100 m",
        )?;
        check(
            self.slip_friction > 0.0 && self.slip_friction <= 10.0,
            "slip_friction",
            s(self.slip_friction),
            "in (0, 10]",
        )?;
        check(
            self.bump_x.is_finite() && self.bump_x.abs() <= 100.0,
            "bump_x",
            s(self.bump_x),
            "in [-100, 100] m",
        )?;
        check(
            self.bump_length > 0.0 && self.bump_length <= 100.0,
            "bump_length",
            s(self.bump_length),
            "in (0, 100] m",
        )?;
        check(
            (0.0..=0.03).contains(&self.bump_height),
            "bump_height",
            s(self.bump_height),
            "in [0, 0.03] m",
        )
    }
}

impl MujocoSection {
    /// The MuJoCo Monte Carlo's check: control period `period`
    /// (`controller.period`) must be a whole number of MuJoCo time steps
    /// (the torque is held over whole steps).
    pub fn check_period(&self, period: f64) -> std::result::Result<(), ConfigError> {
        let s = |v: f64| crate::error::show_number(v);
        check(
            whole_steps(period, self.timestep),
            "timestep",
            s(self.timestep),
            &format!(
                "a whole fraction of the control periods (controller.period = {} s in a Monte Carlo)",
                s(period)
            ),
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn contact_timeconst_is_checked_against_the_time_step() {
        let ok = MujocoSection::default();
        assert_eq!(ok.contact_timeconst, 0.002);
        ok.validate().unwrap();
        let stiff = MujocoSection {
            contact_timeconst: 0.02,
            ..MujocoSection::default()
        };
        stiff.validate().unwrap();
        for bad in [0.0019, 0.0, -1.0, f64::NAN, 1.5] {
            let e = MujocoSection {
                contact_timeconst: bad,
                ..MujocoSection::default()
            }
            .validate()
            .unwrap_err();
            assert_eq!(e.key, "mujoco.contact_timeconst", "{bad}");
            assert!(e.allowed.contains("2 x timestep"), "{}", e.allowed);
        }
    }

    #[test]
    fn caster_stiffness_is_checked() {
        for bad in [-1.0, 2e6, f64::NAN] {
            let e = MujocoSection {
                caster_stiffness: bad,
                ..MujocoSection::default()
            }
            .validate()
            .unwrap_err();
            assert_eq!(e.key, "mujoco.caster_stiffness", "{bad}");
        }
        MujocoSection {
            caster_stiffness: 1e4,
            ..MujocoSection::default()
        }
        .validate()
        .unwrap();
    }
}
