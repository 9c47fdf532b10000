//! A complete scenario, its validation and the [`Plan`] it builds.

use crate::error::{err, need, ConfigError};
use crate::mujoco::MujocoSection;
use crate::sections::{
    ControllerSection, ExperimentSection, MonteCarloSection, NominalSection, RobotSection,
    SimulationSection, TrajectorySection,
};
use crate::text::translate_serde;
use crate::{
    check_seed, schema, sections, MAX_DURATION, MAX_LOAD_MASS, MAX_LOAD_OFFSET, MAX_SEED,
    MAX_WAYPOINT_DISTANCE, SEED_ALLOWED,
};
use dualctl_core::math::{Pose, Vec2};
use dualctl_core::{
    ComputedTorque, DualLaw, EstimatorConfig, Friction, KinematicGains, Mode, Robot, RobotParams,
    UkfParams,
};
use dualctl_sim::controllers::{ControllerSettings, NEURONS_ALLOWED, SUPPORTED_NEURONS};
use dualctl_sim::faults::Fault;
use dualctl_sim::plant::Integrator;
use dualctl_sim::run::{InitialSpeed, SimConfig};
use dualctl_sim::trajectory::{
    DemandingParams, Spline, Trajectory, TrajectoryKind, MIN_WAYPOINT_SPACING,
};
use dualctl_sim::trial::TrialRanges;
use serde::{Deserialize, Serialize};

/// A complete scenario.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Scenario {
    /// The simulated robot.
    pub robot: RobotSection,
    /// The NTNA model.
    pub nominal: NominalSection,
    /// Monte Carlo randomisation.
    pub randomisation: TrialRanges,
    /// Controller settings.
    pub controller: ControllerSection,
    /// Reference trajectory.
    pub trajectory: TrajectorySection,
    /// Run settings.
    pub simulation: SimulationSection,
    /// Monte Carlo settings.
    pub montecarlo: MonteCarloSection,
    /// The Section IV-B experiments on the realistic plant.
    pub experiment: ExperimentSection,
    /// Faults, `KIND@T[,param=value...]`.
    pub faults: Vec<String>,
    /// The MuJoCo plant of the Python package (issue 16; see
    /// [`crate::mujoco`]); ignored by every CLI command, not written when
    /// it is the default.
    #[serde(skip_serializing_if = "crate::mujoco::MujocoSection::is_default")]
    pub mujoco: MujocoSection,
}

/// A valid scenario turned into what the simulator needs: the ready-to-run
/// objects of every command, each built once by
/// [`Scenario::build`] (the one validation). The scenario is the one
/// statement of every setting; the objects are views of it, and the run
/// settings ([`sim`](Self::sim)) are derived on demand, so that no setting
/// is held twice (the control period is `settings.period`, which `sim()`
/// copies).
#[derive(Debug, Clone)]
pub struct Plan {
    /// The scenario it was built from.
    pub scenario: Scenario,
    /// The simulated robot.
    pub robot: Robot,
    /// Controller settings.
    pub settings: ControllerSettings,
    /// The reference trajectory.
    pub trajectory: Trajectory,
    /// The injected faults.
    pub faults: Vec<Fault>,
}

impl Plan {
    /// The run settings: the scenario's `[simulation]` keys, the control
    /// period of [`settings`](Self::settings) and the trajectory's
    /// duration.
    #[must_use]
    pub fn sim(&self) -> SimConfig {
        let mut sim = self
            .scenario
            .sim_config(dualctl_core::ReferenceTrajectory::duration(
                &self.trajectory,
            ));
        sim.period = self.settings.period;
        sim
    }

    /// The Monte Carlo randomisation (`[randomisation]`).
    #[must_use]
    pub fn ranges(&self) -> TrialRanges {
        self.scenario.ranges()
    }
}

impl Scenario {
    /// The calibrated reading of the paper's simulation
    /// (`examples/scenarios/paper-calibrated.toml`, kept equal by a test):
    /// the defaults, with the demanding trajectory starting at
    /// `v0 = 2 m/s` and the robot at the reference's speed at `t = 0`.
    /// Only settings the paper leaves open differ from the defaults; the
    /// calibration studies in `examples/studies/` chose them (docs/results.md, "Why
    /// UT does not beat EKF here, and when it does").
    #[must_use]
    pub fn paper_calibrated() -> Self {
        let mut s = Self::default();
        s.trajectory.v0 = 2.0;
        s.simulation.initial_speed = InitialSpeed::Reference;
        s
    }

    /// Validates the scenario and builds every object a run needs: the one
    /// validation of a command ([`validate`](Self::validate) runs once; the
    /// objects are then made by the core's constructors, which keep their
    /// own invariants).
    pub fn build(&self) -> Result<Plan, ConfigError> {
        let (trajectory, faults) = self.checked()?;
        let settings = self
            .settings_of(self.nominal()?)
            .map_err(|e| ConfigError::from_core("controller", e))?;
        Ok(Plan {
            scenario: self.clone(),
            robot: self.robot()?,
            settings,
            trajectory,
            faults,
        })
    }

    /// This scenario with the keys `path = value` set (paths as in the file,
    /// `section.key`, or `key` for top-level keys), as every front-end's
    /// overrides are applied; the result is *not* validated (see
    /// [`validate`](Self::validate)). An unknown key or a value of the wrong
    /// type is an error naming the key.
    pub fn with_values<'a>(
        &self,
        values: impl IntoIterator<Item = (&'a str, toml::Value)>,
    ) -> Result<Self, ConfigError> {
        let values: Vec<(&str, toml::Value)> = values.into_iter().collect();
        let mut doc = self.to_doc()?;
        for (path, value) in values.iter().cloned() {
            let shown = value.to_string();
            let mut node = &mut doc;
            let parts: Vec<&str> = path.split('.').collect();
            for (i, part) in parts.iter().enumerate() {
                let table = node
                    .as_table_mut()
                    .ok_or_else(|| err(path, &shown, "a known key"))?;
                if i + 1 == parts.len() {
                    if !table.contains_key(*part) {
                        return Err(err(
                            path,
                            &shown,
                            &format!(
                                "a known key{} (see `dualctl scenario keys`)",
                                schema::did_you_mean(path)
                            ),
                        ));
                    }
                    table.insert((*part).to_string(), value.clone());
                    break;
                }
                node = table.get_mut(*part).ok_or_else(|| {
                    err(
                        path,
                        &shown,
                        &format!(
                            "a known key{} (see `dualctl scenario keys`)",
                            schema::did_you_mean(path)
                        ),
                    )
                })?;
            }
        }
        doc.try_into().map_err(|e: toml::de::Error| {
            let msg = e.message().trim().to_string();
            // The value that fails: the first that fails alone.
            let failing = values.iter().find(|(path, value)| {
                values.len() == 1 || self.with_values([(*path, value.clone())]).is_err()
            });
            let (key, shown) = failing.map_or(("scenario".to_string(), String::new()), |(p, v)| {
                ((*p).to_string(), v.to_string())
            });
            translate_serde(&key, &shown, &msg).unwrap_or_else(|| err(&key, shown, &msg))
        })
    }

    /// The scenario as a TOML document (its seed checked first: a seed
    /// above [`MAX_SEED`] is no TOML integer).
    ///
    /// Every section is in it, `[mujoco]` too (which the scenario does not
    /// write when it is the default), and every key (`montecarlo.baselines`
    /// too, not written when empty), so that every key can be set by path.
    pub(crate) fn to_doc(&self) -> Result<toml::Value, ConfigError> {
        check_seed("simulation.seed", self.simulation.seed)?;
        let serde = |e: toml::ser::Error| {
            let msg = e.to_string();
            translate_serde("scenario", "", &msg).unwrap_or_else(|| err("scenario", "?", &msg))
        };
        let mut doc = toml::Value::try_from(self).map_err(serde)?;
        if let Some(t) = doc.as_table_mut() {
            if !t.contains_key("mujoco") {
                t.insert(
                    "mujoco".to_string(),
                    toml::Value::try_from(&self.mujoco).map_err(serde)?,
                );
            }
            // `montecarlo.baselines` is not written when empty (so the
            // settings JSON of a study without baselines, and its hash,
            // are those from before the key existed); the document has it.
            for section in ["montecarlo", "experiment"] {
                if let Some(mc) = t.get_mut(section).and_then(toml::Value::as_table_mut) {
                    mc.entry("baselines")
                        .or_insert_with(|| toml::Value::Array(Vec::new()));
                }
            }
        }
        Ok(doc)
    }

    /// Parses a TOML document (syntax and unknown keys only; see [`validate`](Self::validate)).
    pub fn from_toml(text: &str) -> Result<Self, toml::de::Error> {
        toml::from_str(text)
    }

    /// Checks every value against its allowed range; the error names the key.
    ///
    /// In this order: the ranges of the core's types, which are the core's
    /// (the robot's and the NTNA model's fields [`RobotParams::validate`],
    /// [`Friction::validate`], the load of [`RobotParams::with_point_load`],
    /// the estimator [`EstimatorConfig::validate`], the UKF
    /// [`UkfParams::validate`] for `N = 5 L + 2`, the Kanayama gains
    /// [`KinematicGains::validate`], `k_d` [`ComputedTorque::validate_k_d`],
    /// the law's weights [`DualLaw::validate_weights`], keyed below the
    /// section: `controller.q1[0]`); then every numeric key's range in the
    /// schema ([`schema::check_ranges`]); then the rules no range states
    /// (network sizes, `[lo, hi]` pairs, waypoints, the Monte Carlo's
    /// baselines, the run's length, the faults, the seeds of an experiment).
    pub fn validate(&self) -> Result<(), ConfigError> {
        self.checked().map(|_| ())
    }

    /// [`validate`](Self::validate), keeping what it had to build to check
    /// the run: the trajectory (integrated once: a demanding trajectory of
    /// a ten-hour run is 3.6 million RK4 steps) and the parsed faults.
    fn checked(&self) -> Result<(Trajectory, Vec<Fault>), ConfigError> {
        check_seed("simulation.seed", self.simulation.seed)?;
        self.validate_robot()?;
        self.validate_nominal()?;
        let c = &self.controller;
        // `neurons` first: the UKF's range of `kappa` depends on it.
        self.check_neurons("controller.neurons", c.neurons)?;
        self.controller_checks().map_err(|e| {
            let mut e = ConfigError::from_core("controller", e);
            if e.key == "controller.kappa" {
                // The core states `> -N`; the scenario knows `N`.
                e.allowed = "> -N = -(5 L + 2)".to_string();
            }
            e
        })?;
        let doc = self.to_doc()?;
        schema::check_ranges(&doc)?;
        let rz = &self.randomisation;
        for (i, pair) in [rz.load_mass, rz.load_offset, rz.friction]
            .iter()
            .enumerate()
        {
            let key = sections::RANDOMISATION_KEYS[i];
            let (lo, hi) = (pair[0], pair[1]);
            let within = match i {
                0 => lo >= 0.0 && hi <= MAX_LOAD_MASS,
                1 => lo >= -MAX_LOAD_OFFSET && hi <= MAX_LOAD_OFFSET,
                _ => true,
            };
            need(
                lo <= hi && within,
                key.path,
                format!("{pair:?}"),
                &if i == 2 {
                    "[lo, hi] with 0 <= lo <= hi".to_string()
                } else {
                    key.allowed_text()
                },
            )?;
        }
        if self.trajectory.kind == TrajectoryKind::Waypoints {
            self.check_waypoints()?;
        }
        for (key, baselines, allowed) in [
            (
                "montecarlo.baselines",
                &self.montecarlo.baselines,
                sections::MonteCarloSection::KEYS[1].allowed_text(),
            ),
            (
                "experiment.baselines",
                &self.experiment.baselines,
                schema::find("experiment.baselines").map_or_else(String::new, |k| k.allowed_text()),
            ),
        ] {
            for (i, k) in baselines.iter().enumerate() {
                need(
                    k.is_baseline() && !baselines[..i].contains(k),
                    key,
                    k.name(),
                    &allowed,
                )?;
            }
        }
        self.experiment.validate()?;
        self.check_neurons("experiment.neurons", self.experiment.neurons)?;
        let last_seed = self
            .simulation
            .seed
            .checked_add(self.experiment.seeds.saturating_sub(1));
        need(
            last_seed.is_some_and(|s| s <= MAX_SEED),
            "experiment.seeds",
            self.experiment.seeds,
            &format!(
                "at most {} with simulation.seed = {}: every seed seed..seed+seeds-1 is {SEED_ALLOWED}",
                MAX_SEED - self.simulation.seed + 1,
                self.simulation.seed
            ),
        )?;
        let trajectory = self.trajectory()?;
        let duration = dualctl_core::ReferenceTrajectory::duration(&trajectory);
        self.check_run_length(duration)?;
        let mut faults = Vec::with_capacity(self.faults.len());
        for f in &self.faults {
            faults.push(parse_fault(f)?);
        }
        self.check_faults_within(&faults, duration)?;
        self.mujoco.validate()?;
        Ok((trajectory, faults))
    }

    /// A network size of `key`: one of [`SUPPORTED_NEURONS`].
    fn check_neurons(&self, key: &str, neurons: usize) -> Result<(), ConfigError> {
        need(
            SUPPORTED_NEURONS.contains(&neurons),
            key,
            neurons,
            NEURONS_ALLOWED,
        )
    }

    /// `trajectory.waypoints`: each time within a run and after the
    /// previous by at least [`MIN_WAYPOINT_SPACING`], each point within
    /// [`MAX_WAYPOINT_DISTANCE`], and a spline through them.
    fn check_waypoints(&self) -> Result<(), ConfigError> {
        let points = &self.trajectory.waypoints;
        for (i, w) in points.iter().enumerate() {
            need(
                w[0] <= MAX_DURATION,
                "trajectory.waypoints",
                format!("t = {} (point {i})", w[0]),
                "t in [0, 36000] s",
            )?;
            need(
                w[1].abs() <= MAX_WAYPOINT_DISTANCE && w[2].abs() <= MAX_WAYPOINT_DISTANCE,
                "trajectory.waypoints",
                format!("[{}, {}] (point {i})", w[1], w[2]),
                "x, y in [-1e5, 1e5] m",
            )?;
            if let Some(p) = i.checked_sub(1).map(|j| points[j]) {
                need(
                    w[0] - p[0] >= MIN_WAYPOINT_SPACING,
                    "trajectory.waypoints",
                    format!(
                        "t = {} (point {i}) after t = {} (point {})",
                        w[0],
                        p[0],
                        i - 1
                    ),
                    "t increasing, each waypoint at least 0.001 s after the previous",
                )?;
            }
        }
        Spline::new(points, None).map(|_| ()).map_err(|e| {
            err(
                "trajectory.waypoints",
                format!("{} points", points.len()),
                &e.to_string(),
            )
        })
    }

    /// Checks a fault schedule against this scenario's run
    /// ([`check_schedule`](dualctl_sim::faults::check_schedule): every
    /// fault starts before the end, payload changes leave a valid robot),
    /// for the scenario's own `faults` and for those a front-end adds (the
    /// CLI's `--fault`). Key `faults`.
    pub fn check_faults(&self, faults: &[Fault]) -> Result<(), ConfigError> {
        let trajectory = self.trajectory()?;
        self.check_faults_within(
            faults,
            dualctl_core::ReferenceTrajectory::duration(&trajectory),
        )
    }

    /// [`check_faults`](Self::check_faults) for a run of `duration` s (an
    /// experiment's test).
    pub fn check_faults_within(&self, faults: &[Fault], duration: f64) -> Result<(), ConfigError> {
        let robot = self.robot()?;
        dualctl_sim::faults::check_schedule(faults, &robot, duration)
            .map_err(|e| err("faults", e.value, &e.allowed))
    }

    /// The run's length: the trajectory's duration (its own, or
    /// `trajectory.duration`) at most [`MAX_DURATION`], and at most
    /// [`MAX_STEPS`](dualctl_sim::session::MAX_STEPS) control periods, named
    /// by `controller.period`. Exactly what [`build`](Self::build) and every
    /// run check, so `scenario check` accepts only what runs.
    fn check_run_length(&self, duration: f64) -> Result<(), ConfigError> {
        let key = match self.trajectory.kind {
            _ if self.trajectory.duration > 0.0 => "trajectory.duration",
            TrajectoryKind::FigureEight => "trajectory.period",
            TrajectoryKind::Waypoints => "trajectory.waypoints",
            _ => "trajectory.duration",
        };
        need(
            duration.is_finite() && (0.0..=MAX_DURATION).contains(&duration),
            key,
            format!("{duration} s run"),
            "a run of at most 36000 s",
        )?;
        let period = self.controller.period;
        let max_steps = dualctl_sim::session::MAX_STEPS;
        need(
            dualctl_sim::session::step_count(period, duration).is_ok(),
            "controller.period",
            period,
            &format!(
                "at least {:.3e} s: a {duration} s run may have at most {max_steps} control periods",
                duration / max_steps as f64
            ),
        )
    }

    /// `[robot]`: the core's ranges of the fields ([`RobotParams::validate`],
    /// [`Friction::validate`]), the schema's ranges of `d` and the load, then the core's ranges of
    /// the load and of the loaded robot ([`RobotParams::with_point_load`]).
    fn validate_robot(&self) -> Result<(), ConfigError> {
        let r = &self.robot;
        let core = |e| ConfigError::from_core("robot", e);
        let params =
            RobotParams::new(r.r, r.b, r.d, r.m_c, r.m_w, r.I_c, r.I_w, r.I_m).map_err(core)?;
        schema::check_value("robot.d", r.d)?;
        Friction::new(r.friction[0], r.friction[1]).map_err(core)?;
        // The schema's ranges of the load first, so that an absurd load is
        // named as such rather than by the loaded robot's overflowing `d` or
        // `I_c`; a NaN (either) or a negative mass is left to the core's own
        // message.
        if r.load_mass >= 0.0 {
            schema::check_value("robot.load_mass", r.load_mass)?;
        }
        if !r.load_offset.is_nan() {
            schema::check_value("robot.load_offset", r.load_offset)?;
        }
        params
            .with_point_load(r.load_mass, r.load_offset)
            .map_err(core)?;
        Ok(())
    }

    /// `[nominal]`: the core's ranges of the NTNA model (the robot's
    /// geometry with the nominal `d`, `m_c`, `I_c`, friction), then the
    /// schema's range of `d`.
    fn validate_nominal(&self) -> Result<(), ConfigError> {
        let n = &self.nominal;
        self.nominal_core()
            .map_err(|e| ConfigError::from_core("nominal", e))?;
        schema::check_value("nominal.d", n.d)
    }

    /// The core's ranges of `[controller]`, in key order: `p0`, `q_rho`,
    /// `r_eps` ([`EstimatorConfig::validate`]), `q1`, `q2`
    /// ([`DualLaw::validate_weights`]), `alpha`, `beta`, `kappa`
    /// ([`UkfParams::validate`] for `N = 5 L + 2`; `neurons` must be valid),
    /// `k1`, `k2`, `k3` ([`KinematicGains::validate`]) and `k_d`
    /// ([`ComputedTorque::validate_k_d`]).
    fn controller_checks(&self) -> Result<(), dualctl_core::RangeError> {
        let c = &self.controller;
        EstimatorConfig::new(c.p0, c.q_rho, c.r_eps)?;
        // Every mode's `Q_3` is within `[-Q_1, 0]` once `Q_1 > 0` and
        // `Q_2 >= 0`: the dual mode checks exactly those.
        DualLaw::validate_weights(
            Vec2::new(c.q1[0], c.q1[1]),
            Vec2::new(c.q2[0], c.q2[1]),
            Mode::Dual,
        )?;
        UkfParams::new(c.alpha, c.beta, c.kappa, 5 * c.neurons + 2)?;
        KinematicGains::new(c.k1, c.k2, c.k3)?;
        ComputedTorque::validate_k_d(c.k_d)?;
        dualctl_core::TrackingController::<ComputedTorque>::validate_loop_settings(
            c.hold_timeout,
            c.resync_after,
            c.blind_stop_setting(),
        )?;
        self.safety_config().validate()
    }

    /// The protection layers: the preset's, with the scenario's
    /// `change_threshold`.
    fn safety_config(&self) -> dualctl_core::SafetyConfig {
        let mut s = self.controller.safety.config();
        s.change_threshold = self.controller.change_threshold;
        s
    }

    /// The simulated robot.
    pub fn robot(&self) -> Result<Robot, ConfigError> {
        self.robot_core()
            .map_err(|e| ConfigError::from_core("robot", e))
    }

    fn robot_core(&self) -> Result<Robot, dualctl_core::RangeError> {
        let r = &self.robot;
        let params = RobotParams::new(r.r, r.b, r.d, r.m_c, r.m_w, r.I_c, r.I_w, r.I_m)?
            .with_point_load(r.load_mass, r.load_offset)?;
        Ok(Robot {
            params,
            friction: Friction::new(r.friction[0], r.friction[1])?,
        })
    }

    /// The NTNA model: the scenario's robot geometry with the nominal mass properties.
    pub fn nominal(&self) -> Result<Robot, ConfigError> {
        self.nominal_core()
            .map_err(|e| ConfigError::from_core("nominal", e))
    }

    fn nominal_core(&self) -> Result<Robot, dualctl_core::RangeError> {
        let r = &self.robot;
        let n = &self.nominal;
        Ok(Robot {
            params: RobotParams::new(r.r, r.b, n.d, n.m_c, r.m_w, n.I_c, r.I_w, r.I_m)?,
            friction: Friction::new(n.friction[0], n.friction[1])?,
        })
    }

    /// The controller settings.
    pub fn controller_settings(&self) -> Result<ControllerSettings, ConfigError> {
        let nominal = self.nominal()?;
        self.controller_core(nominal)
            .map_err(|e| ConfigError::from_core("controller", e))
    }

    fn controller_core(
        &self,
        nominal: Robot,
    ) -> Result<ControllerSettings, dualctl_core::RangeError> {
        self.controller_checks()?;
        self.settings_of(nominal)
    }

    /// The controller settings of a scenario whose `[controller]` keys are
    /// checked ([`controller_checks`](Self::controller_checks) ran).
    fn settings_of(&self, nominal: Robot) -> Result<ControllerSettings, dualctl_core::RangeError> {
        let c = &self.controller;
        Ok(ControllerSettings {
            period: c.period,
            gains: KinematicGains::new(c.k1, c.k2, c.k3)?,
            k_d: c.k_d,
            estimator: EstimatorConfig::new(c.p0, c.q_rho, c.r_eps)?,
            ukf: UkfParams::new(c.alpha, c.beta, c.kappa, 5 * c.neurons + 2)?,
            q1: Vec2::new(c.q1[0], c.q1[1]),
            q2: Vec2::new(c.q2[0], c.q2[1]),
            z0_variance: c.z0_variance,
            z0_mean: c.z0_mean,
            q3_ratio: c.q3_ratio,
            nominal,
            safety: self.safety_config(),
            torque_limit: (c.torque_limit > 0.0).then_some(c.torque_limit),
            neurons: c.neurons,
            hold_timeout: c.hold_timeout,
            resync_after: c.resync_after,
            blind_stop: c.blind_stop_setting(),
        })
    }

    /// The reference trajectory.
    pub fn trajectory(&self) -> Result<Trajectory, ConfigError> {
        let t = &self.trajectory;
        let tr = match t.kind {
            TrajectoryKind::Demanding => Trajectory::demanding(DemandingParams {
                v0: t.v0,
                v_max: t.v_max,
                ramp: t.ramp,
                speed_period: t.speed_period,
                kappa_max: t.kappa_max,
                curvature_period: t.curvature_period,
                duration: if t.duration > 0.0 {
                    t.duration
                } else {
                    DemandingParams::default().duration
                },
            }),
            // Line and circle: the built-in speed (and duration) unless given.
            kind @ (TrajectoryKind::Line | TrajectoryKind::Circle) => {
                match Trajectory::builtin(kind) {
                    Trajectory::Line { speed, duration } => Trajectory::Line {
                        speed: if t.speed > 0.0 { t.speed } else { speed },
                        duration,
                    },
                    Trajectory::Circle {
                        speed, duration, ..
                    } => Trajectory::Circle {
                        radius: t.radius,
                        speed: if t.speed > 0.0 { t.speed } else { speed },
                        duration,
                    },
                    other => other,
                }
            }
            TrajectoryKind::FigureEight => Trajectory::FigureEight {
                a: t.size,
                period: t.period,
                duration: t.period,
            },
            TrajectoryKind::Waypoints => {
                Trajectory::Waypoints(Spline::new(&t.waypoints, None).map_err(|e| {
                    err(
                        "trajectory.waypoints",
                        format!("{} points", t.waypoints.len()),
                        &e.to_string(),
                    )
                })?)
            }
        };
        Ok(if t.duration > 0.0 && t.kind != TrajectoryKind::Demanding {
            tr.with_duration(t.duration)
        } else {
            tr
        })
    }

    /// The run settings (duration: the trajectory's).
    pub fn sim_config(&self, duration: f64) -> SimConfig {
        let s = &self.simulation;
        SimConfig {
            period: self.controller.period,
            duration,
            noise_std: s.noise_std,
            noise_mode: s.noise_mode,
            integrator: Integrator {
                substeps: s.substeps,
            },
            initial_error: Pose::new(s.initial_error[0], s.initial_error[1], s.initial_error[2]),
            initial_speed: s.initial_speed,
            divergence_speed: s.divergence_speed,
            seed: s.seed,
            record: true,
        }
    }

    /// The Monte Carlo randomisation.
    #[must_use]
    pub fn ranges(&self) -> TrialRanges {
        self.randomisation
    }

    /// The parsed faults.
    pub fn faults(&self) -> Result<Vec<Fault>, ConfigError> {
        self.faults.iter().map(|f| parse_fault(f)).collect()
    }

    /// The complete default scenario as TOML, every key commented.
    #[must_use]
    pub fn default_toml() -> String {
        schema::default_toml()
    }
}

/// Parses one fault specification `KIND@T[,param=value...]` (a scenario's
/// `faults` entry, the CLI's `--fault`); an error is keyed `faults`, and
/// names the text once (as its value: the parser's message starts with it
/// too, `fault 'boom@1': ...`, which is dropped here).
pub fn parse_fault(text: &str) -> Result<Fault, ConfigError> {
    text.parse()
        .map_err(|e: dualctl_sim::faults::FaultParseError| {
            let prefix = format!("fault '{}': ", e.text);
            let what = e.message.strip_prefix(&prefix).unwrap_or(&e.message);
            err(
                "faults",
                format!("\"{text}\""),
                &format!("a fault KIND@T[,param=value...]: {what}"),
            )
        })
}
