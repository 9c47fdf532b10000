//! The `[mujoco]` section of a scenario: what only the MuJoCo plant of the
//! Python package (`python -m dualctl.mujoco`, issue 16) has — the floor,
//! the casters, the solver, where the pose comes from, a slip patch and a
//! bump. Every `dualctl` CLI command ignores the section (it configures a
//! plant the CLI does not have); the same file runs on the realistic plant
//! with `dualctl experiment` and on MuJoCo with `python -m dualctl.mujoco
//! experiment`.
//!
//! What the MuJoCo front-end needs beyond the section (the controllers of
//! Section IV-B, its refusal of `faults`) is `dualctl_study::experiment::mujoco_setup`.

use crate::error::ConfigError;
use crate::schema::{Allowed, CLOSED, OPEN};
use crate::section;
use serde::{Deserialize, Serialize};

/// `in [lo, hi]`.
const fn closed(lo: f64, hi: f64) -> Allowed {
    Allowed::range(CLOSED, lo, hi, CLOSED)
}

/// `in (lo, hi]`.
const fn open_closed(lo: f64, hi: f64) -> Allowed {
    Allowed::range(OPEN, lo, hi, CLOSED)
}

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

section! {
    /// The `[mujoco]` section (SI units). Defaults: a dry floor (μ = 1) on
    /// which the wheels roll without slip up to the motors' torque limit, two
    /// frictionless casters 0.3 m ahead of and behind the axle, a 1 ms time
    /// step, Newton with an elliptic cone, ground-truth pose, measured wheel
    /// speeds through the realistic plant's encoder in experiments, no slip
    /// patch, no bump.
    #[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
    pub struct MujocoSection in "mujoco";
    {
        /// sliding friction mu of the floor against the wheels
        floor_friction: f64 = 1.0; open_closed(0.0, 10.0),
        /// passive casters: 1 (ahead of the axle) or 2 (ahead and behind)
        casters: u32 = 2; closed(1.0, 2.0).stated("1 or 2"),
        /// distance of each caster from the axle along the chassis
        caster_offset: f64 = 0.3; closed(0.05, 1.0).unit("m"),
        /// sliding friction of the caster balls
        ///
        /// 0 = frictionless, a swivel caster's drag neglected; the geom has
        /// `priority` so that its friction, not the floor's, is used.
        caster_friction: f64 = 0.0; closed(0.0, 10.0).note("0 = frictionless"),
        /// vertical spring of each caster
        ///
        /// 0 = the casters are rigid on the chassis. Rigid, two casters and
        /// two wheels are four fixed supports: a front caster lifted by a
        /// step lifts the wheels off the floor and the robot stalls at any
        /// torque (docs/mujoco.md). Sprung: each caster ball is on a
        /// vertical slide joint of this stiffness, damping 0.005 s x
        /// stiffness.
        caster_stiffness: f64 = 0.0; closed(0.0, 1e6).unit("N/m").note("0 = rigid"),
        /// MuJoCo time step, a whole fraction of 5 ms and of controller.period
        ///
        /// Every control period (5 ms in an experiment, `controller.period`
        /// in a Monte Carlo) must be a whole number of steps.
        timestep: f64 = 1e-3; closed(1e-4, 5e-3).unit("s"),
        /// constraint solver
        solver: MujocoSolver = MujocoSolver::Newton; Allowed::Names(&MujocoSolver::NAMES),
        /// solver iterations
        iterations: u32 = 100; closed(1.0, 1000.0),
        /// extra no-slip iterations
        noslip_iterations: u32 = 0; closed(0.0, 1000.0),
        /// friction cone
        cone: FrictionCone = FrictionCone::Elliptic; Allowed::Names(&FrictionCone::NAMES),
        /// ratio of frictional to normal constraint impedance
        impratio: f64 = 1.0; closed(1.0, 1000.0),
        /// time constant of the soft contacts (MuJoCo's own is 0.02)
        ///
        /// `solref = "contact_timeconst 1"` on every geom; 0.002, the
        /// stiffest MuJoCo resolves at the 1 ms step. A MuJoCo setting the
        /// paper does not fix: the default is the one at which MuJoCo
        /// agrees best with the rigid rolling wheel of the model (1)+(5)
        /// (docs/mujoco.md: open loop 0.0014 m against 0.018 m at MuJoCo's
        /// own 0.02 s). At 0.02 the wheels sink 0.15 mm and roll on a
        /// radius 0.1 % short of `r`, and the adaptive controllers' steady
        /// tracking error is 18x larger (2.6e-3 m against 1.4e-4 m): a
        /// kinematic error they, learning dynamics only, cannot remove.
        contact_timeconst: f64 = 0.002;
            Allowed::range(OPEN, 0.0, 1.0, CLOSED).stated("in [2 x timestep, 1]").unit("s"),
        /// the controllers' pose: the chassis's, or wheel dead reckoning
        pose: PoseSource = PoseSource::GroundTruth; Allowed::Names(&PoseSource::NAMES),
        /// experiments: wheel speeds through the realistic plant's encoder (else exact joint velocities)
        ///
        /// Only when `experiment.effects.encoder` is on too.
        encoder: bool = true; Allowed::Bool,
        /// a rectangle [x0, y0, x1, y1] (m) of floor with slip_friction; [] = none
        slip_patch: Vec<f64> = Vec::new();
            Allowed::Rule("[] or [x0, y0, x1, y1] m with x0 < x1, y0 < y1, each within 100 m"),
        /// sliding friction mu inside the slip patch
        slip_friction: f64 = 0.1; open_closed(0.0, 10.0),
        /// where the bump starts along x
        bump_x: f64 = 1.0; closed(-100.0, 100.0).unit("m"),
        /// length of the bump along x
        bump_length: f64 = 0.2; open_closed(0.0, 100.0).unit("m"),
        /// height of the bump, a box across the floor (the wheel radius is 0.0625 m)
        bump_height: f64 = 0.0; closed(0.0, 0.03).unit("m").note("0 = no bump"),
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
        let mut doc = toml::Table::new();
        let me = toml::Value::try_from(self).map_err(|e| ConfigError {
            key: "mujoco".to_string(),
            value: String::new(),
            allowed: e.to_string(),
        })?;
        doc.insert("mujoco".to_string(), me);
        crate::schema::check_keys(Self::KEYS, &toml::Value::Table(doc))?;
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
            self.contact_timeconst >= 2.0 * self.timestep,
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
