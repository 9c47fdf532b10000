//! What the MuJoCo front-end of the Python package (`python -m
//! dualctl.mujoco`, issue 16) needs to run Section IV-B's controllers
//! exactly as [`crate::experiment`] builds them ([`experiment_setup`]: a
//! controller scenario, the realistic plant's true robot, motor limit,
//! Coulomb friction and encoder resolution, the line test's reset draw), so
//! that no number is copied into Python, and its refusal of `faults`
//! ([`check_no_faults`]). The `[mujoco]` section itself is
//! [`crate::mujoco`], part of the scenario's schema.

use crate::config::{ConfigError, Scenario};
use crate::error::{Result, StudyError};
use crate::experiment::{line_config, settings, tracking_config, Which};
use dualctl_core::Robot;
use dualctl_sim::experiment::{
    reset_estimate_values, LINE_RESET_CONTROLLERS, TRACKING_CONTROLLERS,
};
use dualctl_sim::trajectory::TrajectoryKind;
use dualctl_sim::ControllerKind;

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
    if let Some(k) = sc.experiment.baselines.first() {
        // Refused rather than ignored: the MuJoCo front-end runs the
        // tests' own controllers.
        return Err(StudyError::Config(ConfigError {
            key: "experiment.baselines".into(),
            value: k.name().into(),
            allowed: "empty on the MuJoCo plant (the baselines run in dualctl experiment, on the realistic plant)".into(),
        }));
    }
    let mut sc = sc.clone();
    sc.simulation.seed = seed;
    let plan = sc.build()?;
    let s = settings(&plan)?;
    let e = &plan.scenario.experiment;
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
    use crate::mujoco::MujocoSection;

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
