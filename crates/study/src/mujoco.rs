//! The `[mujoco]` section of a scenario: what only the MuJoCo plant of the
//! Python package (`python -m dualctl.mujoco`, issue 16) has — the floor,
//! the casters, the solver, where the pose comes from, a slip patch and a
//! bump. Every `dualctl` CLI command ignores the section (it configures a
//! plant the CLI does not have); the same file runs on the realistic plant
//! with `dualctl experiment` and on MuJoCo with `python -m dualctl.mujoco
//! experiment`.
//!
//! Also here: [`experiment_setup`], everything the MuJoCo front-end needs to
//! run Section IV-B's controllers exactly as [`crate::experiment`] builds
//! them (a controller scenario, the realistic plant's true robot, motor
//! limit, Coulomb friction and encoder resolution, the line test's reset
//! draw), so that no number is copied into Python.

use crate::config::{ConfigError, Scenario};
use crate::error::Result;
use crate::experiment::{line_config, settings, tracking_config, Which};
use dualctl_core::Robot;
use dualctl_sim::experiment::{
    reset_estimate_values, LINE_RESET_CONTROLLERS, TRACKING_CONTROLLERS,
};
use dualctl_sim::trajectory::TrajectoryKind;
use dualctl_sim::ControllerKind;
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
    /// [`Scenario::validate`]; `controller.period` is not checked here (the
    /// CLI ignores the section, so a period MuJoCo cannot hold must not
    /// refuse a CLI run): the MuJoCo Monte Carlo calls [`Self::check_period`].
    pub fn validate(&self) -> std::result::Result<(), ConfigError> {
        let s = |v: f64| crate::config::show_number(v);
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
        let s = |v: f64| crate::config::show_number(v);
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

/// What a scenario's `faults` must be for the MuJoCo front-end
/// (`python -m dualctl.mujoco`): its loop injects no faults.
pub const FAULTS_ALLOWED: &str = "empty for the MuJoCo front-end (python -m dualctl.mujoco), whose loop injects no faults (dualctl simulate, compare, montecarlo, study and experiment apply them)";

/// Refuses a scenario with `faults` for the MuJoCo front-end (key
/// `faults`, [`FAULTS_ALLOWED`]): its experiment and Monte Carlo would
/// otherwise run without them, silently.
pub fn check_no_faults(sc: &Scenario) -> std::result::Result<(), ConfigError> {
    if sc.faults.is_empty() {
        return Ok(());
    }
    let list: Vec<String> = sc.faults.iter().map(|f| format!("\"{f}\"")).collect();
    Err(ConfigError {
        key: "faults".into(),
        value: format!("[{}]", list.join(", ")),
        allowed: FAULTS_ALLOWED.into(),
    })
}

/// What the MuJoCo front-end needs to run one Section IV-B test of a
/// scenario as `dualctl experiment` does (see [`experiment_setup`]).
#[derive(Debug, Clone)]
pub struct MujocoExperiment {
    /// A scenario whose controller settings, NTNA model, reference
    /// trajectory and initial error are the experiment's: a controller built
    /// from it (with the experiment's seed) is the one
    /// [`dualctl_sim::experiment::ExperimentSettings::build_controller`] builds.
    pub scenario: Scenario,
    /// The controllers of the test, in the CLI's order.
    pub controllers: Vec<ControllerKind>,
    /// The realistic plant's true robot (the nominal one changed by the
    /// parameter mismatch when that effect is on).
    pub true_robot: Robot,
    /// The motor torque limit at each wheel (N m), `None` when
    /// `experiment.effects.saturation` is off.
    pub torque_limit: Option<f64>,
    /// Coulomb friction at each wheel (N m; zero when the effect is off).
    pub coulomb: [f64; 2],
    /// Encoder counts per wheel revolution, `None` when the encoder effect
    /// is off.
    pub counts_per_rev: Option<f64>,
    /// Run duration (s).
    pub duration: f64,
    /// Control period (s).
    pub period: f64,
    /// The event the transient figures are measured from (s).
    pub event_time: f64,
    /// Line test: the control step just before which the estimate is reset.
    pub reset_step: Option<usize>,
    /// Line test: the reset estimate (the seed's events-stream draw).
    pub reset_estimate: Option<Vec<f64>>,
    /// The window of the steady-state error (s).
    pub steady_window: f64,
    /// Extra white noise on each measured wheel speed (rad/s).
    pub speed_noise_std: f64,
}

/// The Section IV-B test `which` (`tracking` or `line-reset`) of `sc` with
/// seed `seed`, as the MuJoCo front-end needs it (see [`MujocoExperiment`]).
pub fn experiment_setup(sc: &Scenario, which: Which, seed: u64) -> Result<MujocoExperiment> {
    check_no_faults(sc)?;
    let mut sc = sc.clone();
    sc.simulation.seed = seed;
    let plan = sc.build()?;
    let s = settings(&plan)?;
    let e = plan.scenario.experiment;
    let plant = s.build_plant()?;
    let nominal = s.plant.nominal;
    let n = 5 * e.neurons + 2;
    let ukf = dualctl_core::UkfParams::experiment(n);
    // The controller scenario: defaults, then the experiment's settings.
    let mut c = Scenario::default();
    c.simulation.seed = seed;
    let cs = &s.controller;
    c.controller.period = cs.period;
    c.controller.neurons = cs.neurons;
    c.controller.alpha = ukf.alpha;
    c.controller.beta = ukf.beta;
    c.controller.kappa = ukf.kappa;
    c.controller.safety = e.safety;
    c.controller.k_d = cs.k_d;
    let np = nominal.params;
    c.nominal.m_c = np.m_c;
    c.nominal.I_c = np.I_c;
    c.nominal.friction = [nominal.friction.right, nominal.friction.left];
    c.robot.friction = [nominal.friction.right, nominal.friction.left];
    let (controllers, duration, event_time, reset_step, reset_estimate) = match which {
        Which::Tracking => {
            let t = tracking_config(&plan, s.clone());
            let p = t.trajectory;
            let tr = &mut c.trajectory;
            tr.kind = TrajectoryKind::Demanding;
            tr.v0 = p.v0;
            tr.v_max = p.v_max;
            tr.ramp = p.ramp;
            tr.speed_period = p.speed_period;
            tr.kappa_max = p.kappa_max;
            tr.curvature_period = p.curvature_period;
            tr.duration = p.duration;
            let ie = t.initial_error;
            c.simulation.initial_error = [ie[0], ie[1], ie[2]];
            (TRACKING_CONTROLLERS.to_vec(), p.duration, 0.0, None, None)
        }
        Which::LineReset | Which::All => {
            plan.scenario.experiment.validate_line_test()?;
            let l = line_config(&plan, s.clone());
            c.trajectory.kind = TrajectoryKind::Line;
            c.trajectory.speed = l.speed;
            c.trajectory.duration = l.duration;
            let ie = l.initial_error;
            c.simulation.initial_error = [ie[0], ie[1], ie[2]];
            let k = l.reset_step();
            (
                LINE_RESET_CONTROLLERS.to_vec(),
                l.duration,
                k as f64 * cs.period,
                Some(k),
                Some(reset_estimate_values(seed, l.reset_variance, n)),
            )
        }
    };
    c.validate()?;
    let fx = &s.plant.effects;
    Ok(MujocoExperiment {
        scenario: c,
        controllers,
        true_robot: *plant.true_robot(),
        torque_limit: fx.saturation.then_some(s.plant.torque_limit),
        coulomb: if fx.coulomb_friction {
            [s.plant.coulomb.0, s.plant.coulomb.1]
        } else {
            [0.0; 2]
        },
        counts_per_rev: fx.encoder.then(|| plant.counts_per_wheel_rev()),
        duration,
        period: cs.period,
        event_time,
        reset_step,
        reset_estimate,
        steady_window: s.steady_window,
        speed_noise_std: s.speed_noise_std,
    })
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

    /// Issue 25, item 6: the MuJoCo front-end refuses a scenario with
    /// faults by name (its loop would ignore them).
    #[test]
    fn the_mujoco_front_end_refuses_faults() {
        let sc =
            crate::config::Scenario::from_toml("faults = [\"freeze@1,duration=2\"]\n").unwrap();
        sc.validate().unwrap();
        let e = check_no_faults(&sc).unwrap_err();
        assert_eq!(
            (e.key.as_str(), e.value.as_str()),
            ("faults", "[\"freeze@1,duration=2\"]")
        );
        assert!(e.allowed.contains("MuJoCo"), "{e}");
        for which in [Which::Tracking, Which::LineReset] {
            match experiment_setup(&sc, which, 0) {
                Err(crate::StudyError::Config(c)) => assert_eq!(c.key, "faults"),
                other => panic!("{other:?}"),
            }
        }
        let plain = crate::config::Scenario::default();
        check_no_faults(&plain).unwrap();
        experiment_setup(&plain, Which::Tracking, 0).unwrap();
    }

    #[test]
    fn the_control_period_is_checked_only_for_the_monte_carlo() {
        // A period MuJoCo cannot hold does not refuse a CLI run (the CLI
        // ignores [mujoco]); the MuJoCo Monte Carlo refuses it.
        let sc = crate::config::Scenario::from_toml("[controller]\nperiod = 0.0036\n").unwrap();
        sc.validate().unwrap();
        let e = sc.mujoco.check_period(sc.controller.period).unwrap_err();
        assert_eq!(e.key, "mujoco.timestep");
        assert!(
            e.allowed.contains("controller.period = 0.0036 s"),
            "{}",
            e.allowed
        );
        sc.mujoco.check_period(0.05).unwrap();
        // The experiments' 5 ms is checked by validate.
        let e = MujocoSection {
            timestep: 0.003,
            ..MujocoSection::default()
        }
        .validate()
        .unwrap_err();
        assert!(
            e.allowed.contains("0.005 s in an experiment"),
            "{}",
            e.allowed
        );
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

    #[test]
    fn every_key_is_in_the_default_text() {
        let text = crate::config::Scenario::default_toml();
        assert!(text.contains("\n[mujoco]"), "no [mujoco] section");
        let ser = toml::to_string(&MujocoSection::default()).unwrap();
        let section = text.split("\n[mujoco]").nth(1).unwrap_or("");
        for line in ser.lines().filter(|l| l.contains(" = ")) {
            let key = line.split(" = ").next().unwrap().trim();
            assert!(
                section
                    .lines()
                    .any(|l| l.trim_start().starts_with(&format!("{key} "))),
                "mujoco.{key} undocumented"
            );
        }
        let sc = crate::config::Scenario::from_toml(&text).unwrap();
        assert!(sc.mujoco.is_default());
    }
}
