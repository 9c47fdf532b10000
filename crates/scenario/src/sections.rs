//! The sections of a scenario file, each key stated once with its default,
//! range, unit and doc ([`section!`](crate::section), see [`crate::schema`]).
//! The defaults are the paper's (Section IV-A; Section IV-B for
//! `[experiment]`), taken from the core's and the simulator's own defaults
//! where those types have one.

use crate::error::{need, ConfigError};
use crate::schema::{Allowed, Key, CLOSED, OPEN};
use crate::section;
use crate::{MAX_D, MAX_DURATION, MAX_LOAD_MASS, MAX_LOAD_OFFSET, MAX_SEED, TRIALS};
use dualctl_core::{Friction, Robot, RobotParams};
use dualctl_sim::controllers::{ControllerSettings, NEURONS_ALLOWED};
use dualctl_sim::run::{InitialSpeed, NoiseMode, SimConfig};
use dualctl_sim::trajectory::{DemandingParams, TrajectoryKind, MIN_SIZE, MIN_TIME_SCALE};
use dualctl_sim::SafetyPreset;
use serde::{Deserialize, Serialize};

/// `in [lo, hi]`.
const fn closed(lo: f64, hi: f64) -> Allowed {
    Allowed::range(CLOSED, lo, hi, CLOSED)
}

/// `in (lo, hi]`.
const fn open_closed(lo: f64, hi: f64) -> Allowed {
    Allowed::range(OPEN, lo, hi, CLOSED)
}

/// A duration or period of the trajectory (s): at least the shortest time
/// scale the trajectories resolve, at most a run.
const TIME_SCALE: Allowed = closed(MIN_TIME_SCALE, MAX_DURATION).unit("s");
/// A size of the trajectory (m).
const SIZE: Allowed = closed(MIN_SIZE, 1e4).unit("m");
/// A wheel's viscous friction coefficient.
const FRICTION: Allowed = closed(0.0, 100.0).unit("N m s/rad");

section! {
    /// The simulated robot (Table I, SI units) and its load.
    #[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
    pub struct RobotSection in "robot";
    let p = RobotParams::neurobot();
    let f = Friction::nominal();
    {
        /// wheel radius
        r: f64 = p.r; open_closed(0.0, 1.0).unit("m"),
        /// half axle length
        b: f64 = p.b; open_closed(0.0, 5.0).unit("m"),
        /// P_o to the platform's centre of mass
        d: f64 = p.d; closed(-MAX_D, MAX_D).unit("m"),
        /// platform mass
        m_c: f64 = p.m_c; open_closed(0.0, 1000.0).unit("kg"),
        /// wheel mass
        m_w: f64 = p.m_w; closed(0.0, 100.0).unit("kg"),
        /// platform inertia about P_c
        I_c: f64 = p.I_c; open_closed(0.0, 1000.0).unit("kg m^2"),
        /// wheel inertia about the axle
        I_w: f64 = p.I_w; closed(0.0, 10.0).unit("kg m^2"),
        /// wheel inertia about its diameter
        I_m: f64 = p.I_m; closed(0.0, 10.0).unit("kg m^2"),
        /// viscous friction [F_r, F_l], each
        #[serde(deserialize_with = "dualctl_sim::fixed::array")]
        friction: [f64; 2] = [f.right, f.left]; FRICTION,
        /// point load
        load_mass: f64 = 0.0; closed(0.0, MAX_LOAD_MASS).unit("kg"),
        /// the load's offset from P_o on the longitudinal axis
        load_offset: f64 = 0.0; closed(-MAX_LOAD_OFFSET, MAX_LOAD_OFFSET).unit("m"),
    }
}

section! {
    /// The model of the NTNA controller: the robot's geometry with these
    /// mass properties.
    #[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
    pub struct NominalSection in "nominal";
    let n = Robot::nominal();
    {
        /// P_o to the centre of mass of the model
        d: f64 = n.params.d; closed(-MAX_D, MAX_D).unit("m"),
        /// platform mass of the model
        m_c: f64 = n.params.m_c; open_closed(0.0, 1000.0).unit("kg"),
        /// platform inertia of the model
        I_c: f64 = n.params.I_c; open_closed(0.0, 1000.0).unit("kg m^2"),
        /// viscous friction of the model [F_r, F_l], each
        #[serde(deserialize_with = "dualctl_sim::fixed::array")]
        friction: [f64; 2] = [n.friction.right, n.friction.left]; FRICTION,
    }
}

/// `[randomisation]`: the section's type is the simulator's
/// [`TrialRanges`](dualctl_sim::trial::TrialRanges) (its defaults are
/// there); its keys' rules are stated here.
pub const RANDOMISATION_KEYS: &[Key] = &[
    pair(
        "randomisation.load_mass",
        "the point load, drawn per trial",
        Allowed::Rule("[lo, hi] with 0 <= lo <= hi <= 1000 kg"),
    ),
    pair(
        "randomisation.load_offset",
        "the load's offset, drawn per trial",
        Allowed::Rule("[lo, hi] with -10 <= lo <= hi <= 10 m"),
    ),
    pair(
        "randomisation.friction",
        "each wheel's viscous friction, drawn per trial from [lo, hi]",
        FRICTION,
    ),
];

/// A `[lo, hi]` key of `[randomisation]`.
const fn pair(path: &'static str, doc: &'static str, allowed: Allowed) -> Key {
    Key {
        path,
        ty: "[f64; 2]",
        doc,
        allowed,
    }
}

section! {
    /// Controller settings (Section IV-A).
    #[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
    pub struct ControllerSection in "controller";
    let c = ControllerSettings::default();
    {
        /// control period T (a run has at most 1e7 of them)
        period: f64 = c.period; open_closed(0.0, 1.0).unit("s"),
        /// hidden neurons L (N = 5 L + 2)
        neurons: usize = c.neurons; Allowed::Rule(NEURONS_ALLOWED),
        /// P_0 = p0 I
        p0: f64 = c.estimator.p0; open_closed(0.0, 1e4),
        /// Q_rho = q_rho I
        q_rho: f64 = c.estimator.q_rho; closed(0.0, 100.0),
        /// R_eps = r_eps I
        r_eps: f64 = c.estimator.r_eps; open_closed(0.0, 100.0),
        /// diagonal of Q_1, each entry
        #[serde(deserialize_with = "dualctl_sim::fixed::array")]
        q1: [f64; 2] = [c.q1[0], c.q1[1]]; open_closed(0.0, 1e6),
        /// diagonal of Q_2, each entry
        #[serde(deserialize_with = "dualctl_sim::fixed::array")]
        q2: [f64; 2] = [c.q2[0], c.q2[1]]; closed(0.0, 1e6),
        /// UKF alpha
        alpha: f64 = c.ukf.alpha; closed(1e-4, 1.0),
        /// UKF beta
        beta: f64 = c.ukf.beta; closed(0.0, 10.0),
        /// UKF kappa
        kappa: f64 = c.ukf.kappa;
            Allowed::range(OPEN, f64::NEG_INFINITY, 100.0, CLOSED).stated("in (-N, 100]"),
        /// Kanayama k1
        k1: f64 = c.gains.k1; open_closed(0.0, 1000.0).unit("1/s"),
        /// Kanayama k2
        k2: f64 = c.gains.k2; open_closed(0.0, 1000.0).unit("1/m^2"),
        /// Kanayama k3
        k3: f64 = c.gains.k3; open_closed(0.0, 1000.0).unit("1/m"),
        /// computed-torque k_d
        k_d: f64 = c.k_d; Allowed::range(OPEN, -1.0, 1.0, OPEN),
        /// z_0 ~ N(z0_mean, z0_variance I): the variance
        z0_variance: f64 = c.z0_variance; closed(0.0, 100.0),
        /// mean of each entry of z_0 (the paper gives only the spread)
        z0_mean: f64 = c.z0_mean; closed(-10.0, 10.0),
        /// dual mode's Q_3 = q3_ratio Q_1 (the paper's -0.8)
        q3_ratio: f64 = c.q3_ratio; closed(-1.0, 0.0).note("-1 = HCE, 0 = cautious"),
        /// protection layers: the algorithms unchanged, or robust (docs/reliability.md)
        safety: SafetyPreset = SafetyPreset::Paper; Allowed::Names(&SafetyPreset::NAMES),
        /// per-wheel torque limit
        torque_limit: f64 = 0.0; closed(0.0, 1e4).unit("N m").note("0 = none"),
        /// a torque held while samples are rejected becomes zero after this
        hold_timeout: f64 = c.hold_timeout;
            Allowed::range(OPEN, 0.0, f64::INFINITY, CLOSED).unit("s").note("inf: hold"),
        /// consecutive rejected timestamps before re-anchoring on the new clock
        resync_after: u32 = c.resync_after;
            Allowed::range(CLOSED, 1.0, u32::MAX as f64, CLOSED),
        /// zero torque after this long without a trusted sample
        blind_stop: f64 = c.blind_stop.unwrap_or(0.0);
            Allowed::range(CLOSED, 0.0, f64::INFINITY, CLOSED).unit("s").note("0 = off"),
        /// gradual-change detector: CUSUM threshold on the acceleration scale (robust only)
        change_threshold: f64 = c.safety.change_threshold;
            Allowed::range(OPEN, 0.0, f64::INFINITY, CLOSED).unit("nats").note("inf: off"),
    }
}

impl ControllerSection {
    /// `blind_stop` as the core takes it: 0 is off (`None`); a negative or
    /// NaN value is kept, for the core's range check to name it.
    pub(crate) fn blind_stop_setting(&self) -> Option<f64> {
        (self.blind_stop != 0.0).then_some(self.blind_stop)
    }
}

section! {
    /// The reference trajectory.
    #[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
    pub struct TrajectorySection in "trajectory";
    let d = DemandingParams::default();
    {
        /// which trajectory
        kind: TrajectoryKind = TrajectoryKind::Demanding; Allowed::Names(&TrajectoryKind::NAMES),
        /// run length (own: demanding 40 s, line 20 s, circle 30 s, figure-eight its period, waypoints the last)
        duration: f64 = 0.0; closed(0.0, MAX_DURATION).unit("s").note("0 = the trajectory's own"),
        /// demanding: initial speed
        v0: f64 = d.v0; closed(0.0, 10.0).unit("m/s"),
        /// demanding: peak speed
        v_max: f64 = d.v_max; open_closed(0.0, 10.0).unit("m/s"),
        /// demanding: smoothstep ramp
        ramp: f64 = d.ramp; TIME_SCALE,
        /// demanding: speed modulation period
        speed_period: f64 = d.speed_period; TIME_SCALE,
        /// demanding: peak curvature
        kappa_max: f64 = d.kappa_max; closed(-100.0, 100.0).unit("1/m"),
        /// demanding: curvature period
        curvature_period: f64 = d.curvature_period; TIME_SCALE,
        /// line / circle: speed
        speed: f64 = 0.0; closed(0.0, 10.0).unit("m/s").note("0 = the built-in speed"),
        /// circle: radius
        radius: f64 = 1.5; SIZE,
        /// figure-eight: half width a
        size: f64 = 2.0; SIZE,
        /// figure-eight: period
        period: f64 = 30.0; TIME_SCALE,
        /// waypoints: [[t, x, y], ...] (s, m, m)
        #[serde(deserialize_with = "dualctl_sim::fixed::arrays")]
        waypoints: Vec<[f64; 3]> = Vec::new();
            Allowed::Rule("at least 3 points, t in [0, 36000] s increasing by >= 0.001 s, |x|, |y| <= 1e5 m"),
    }
}

section! {
    /// Run settings.
    #[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
    pub struct SimulationSection in "simulation";
    let d = SimConfig::default();
    {
        /// seed of the noise, of z_0 and (compare) of the robot's draw
        seed: u64 = d.seed; Allowed::range(CLOSED, 0.0, MAX_SEED as f64, CLOSED)
            .stated("in [0, 9223372036854775807] (2^63 - 1, the largest TOML integer)"),
        /// wheel-speed noise sigma
        noise_std: f64 = d.noise_std; closed(0.0, 10.0).unit("rad/s"),
        /// noise placement: on the measured wheel speeds, or white on y_k
        noise_mode: NoiseMode = d.noise_mode; Allowed::Names(&NoiseMode::NAMES),
        /// RK4 substeps per period
        substeps: usize = d.integrator.substeps; Allowed::range(CLOSED, 1.0, 1e5, CLOSED),
        /// p_r(0) - p(0): [dx (m), dy (m), dphi (rad)], each
        #[serde(deserialize_with = "dualctl_sim::fixed::array")]
        initial_error: [f64; 3] = [0.0; 3]; closed(-100.0, 100.0),
        /// the robot's wheel speeds at t = 0: at rest, or the reference's own at t = 0
        initial_speed: InitialSpeed = d.initial_speed; Allowed::Names(&InitialSpeed::NAMES),
        /// a run has diverged beyond this wheel speed
        divergence_speed: f64 = d.divergence_speed; open_closed(0.0, 1e6).unit("rad/s"),
    }
}

section! {
    /// Monte Carlo settings.
    #[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
    pub struct MonteCarloSection in "montecarlo";
    {
        /// number of trials
        trials: u64 = 500;
            Allowed::range(CLOSED, *TRIALS.start() as f64, *TRIALS.end() as f64, CLOSED),
        /// baselines run beside the paper's eight in every trial, as extra rows
        #[serde(skip_serializing_if = "Vec::is_empty", deserialize_with = "kinds_in_order")]
        baselines: Vec<dualctl_sim::ControllerKind> = Vec::new();
            Allowed::Rule("a list of pi, ce-rls, each at most once (the paper's eight always run)"),
    }
}

section! {
    /// Which realistic effects of the Section IV-B plant are on (all by default).
    #[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
    pub struct EffectsSection in "experiment.effects";
    let e = dualctl_sim::realistic::RealisticEffects::ALL;
    {
        /// the inner torque loop's first-order lag
        lag: bool = e.torque_lag; Allowed::Bool,
        /// the +-torque_limit saturation
        saturation: bool = e.saturation; Allowed::Bool,
        /// the back-EMF (24 V supply) limit
        back_emf: bool = e.back_emf; Allowed::Bool,
        /// Coulomb wheel friction
        coulomb: bool = e.coulomb_friction; Allowed::Bool,
        /// quantised encoder speeds
        encoder: bool = e.encoder; Allowed::Bool,
        /// the true robot differs from the nominal one
        mismatch: bool = e.parameter_mismatch; Allowed::Bool,
    }
}

section! {
    /// The Section IV-B experiments (`dualctl experiment`): the realistic
    /// Neurobot plant and the two tests. The controllers use Section IV-B's
    /// settings (`T = 5 ms`, the experiment's UKF weights, see
    /// `dualctl_sim::experiment`) with the network size and protection
    /// layers given here.
    #[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
    pub struct ExperimentSection in "experiment";
    let p = dualctl_sim::realistic::RealisticConfig::default();
    let line = dualctl_sim::experiment::LineResetConfig::new(0);
    let track = dualctl_sim::experiment::TrackingConfig::new(0);
    {
        /// hidden neurons L of the controllers
        neurons: usize = ControllerSettings::default().neurons; Allowed::Rule(NEURONS_ALLOWED),
        /// protection layers of the adaptive controllers
        safety: SafetyPreset = SafetyPreset::Paper; Allowed::Names(&SafetyPreset::NAMES),
        /// seeds simulation.seed .. + seeds - 1 for the per-seed summaries
        seeds: u64 = 1; Allowed::range(CLOSED, 1.0, 1e4, CLOSED),
        /// run length of each test
        duration: f64 = 0.0;
            closed(0.0, MAX_DURATION).unit("s").note("0 = 40 s tracking, 20 s line test"),
        /// line test: instant of the estimator reset
        reset_time: f64 = line.reset_time;
            Allowed::range(OPEN, 0.0, MAX_DURATION, CLOSED).stated("in (0, duration)").unit("s"),
        /// line test: variance of each entry of the reset z
        reset_variance: f64 = line.reset_variance; open_closed(0.0, 10.0),
        /// tracking test: p_r(0) - p(0) [dx (m), dy (m), dphi (rad)]
        #[serde(deserialize_with = "dualctl_sim::fixed::array")]
        initial_error: [f64; 3] = [
            track.initial_error[0],
            track.initial_error[1],
            track.initial_error[2],
        ]; Allowed::Rule("finite, |dx|, |dy| at most 10 m"),
        /// tracking test: peak speed of the scaled demanding trajectory
        v_max: f64 = track.trajectory.v_max; open_closed(0.0, 2.0).unit("m/s"),
        /// torque saturation at each wheel (76.7 mN m x 113 x 72 %)
        torque_limit: f64 = p.torque_limit; open_closed(0.0, 1000.0).unit("N m"),
        /// time constant of the inner torque loop
        lag_ms: f64 = p.lag_time_constant * 1e3; open_closed(0.0, 100.0).unit("ms"),
        /// Coulomb friction [F_C,r, F_C,l], each
        #[serde(deserialize_with = "dualctl_sim::fixed::array")]
        coulomb: [f64; 2] = [p.coulomb.0, p.coulomb.1]; closed(0.0, 10.0).unit("N m"),
        /// encoder counting mode (quadrature)
        encoder_mode: dualctl_sim::realistic::EncoderMode = p.encoder_mode;
            Allowed::Names(&dualctl_sim::realistic::EncoderMode::NAMES),
        /// what the controllers are told about the applied torque
        applied_torque: dualctl_sim::experiment::AppliedTorqueReport =
            dualctl_sim::experiment::AppliedTorqueReport::MeanDelivered;
            Allowed::Names(&dualctl_sim::experiment::AppliedTorqueReport::NAMES),
        /// extra white noise on each measured wheel speed
        speed_noise_std: f64 = 0.0; closed(0.0, 1.0).unit("rad/s"),
        /// which realistic effects are on
        effects: EffectsSection = EffectsSection::default(); Allowed::Table,
        /// baselines run in both tests beside the test's own controllers, as extra rows
        #[serde(skip_serializing_if = "Vec::is_empty", deserialize_with = "kinds_in_order")]
        baselines: Vec<dualctl_sim::ControllerKind> = Vec::new();
            Allowed::Rule("a list of pi, ce-rls, each at most once (the test's own controllers always run)"),
    }
}
impl ExperimentSection {
    /// The rule of the section that no range states (the ranges are
    /// checked with every key's by [`Scenario::validate`](crate::Scenario::validate)):
    /// the tracking test's initial error.
    pub(crate) fn validate(&self) -> Result<(), ConfigError> {
        let e = self.initial_error;
        need(
            e.iter().all(|v| v.is_finite()) && e[0].abs() <= 10.0 && e[1].abs() <= 10.0,
            "experiment.initial_error",
            format!("{},{},{}", e[0], e[1], e[2]),
            "finite, |dx|, |dy| at most 10 m",
        )
    }

    /// Checks what only the line test needs: the reset within its duration.
    pub fn validate_line_test(&self) -> Result<(), ConfigError> {
        let line_duration = self.line_duration();
        need(
            self.reset_time > 0.0 && self.reset_time < line_duration,
            "experiment.reset_time",
            self.reset_time,
            &format!("in (0, {line_duration}) s (the duration)"),
        )
    }

    /// The tracking test's duration (s): `experiment.duration`, or the
    /// test's own (40 s, [`TrackingConfig`](dualctl_sim::experiment::TrackingConfig)).
    #[must_use]
    pub fn tracking_duration(&self) -> f64 {
        self.duration_or(
            dualctl_sim::experiment::TrackingConfig::new(0)
                .trajectory
                .duration,
        )
    }

    /// The line test's duration (s): `experiment.duration`, or the test's
    /// own (20 s, [`LineResetConfig`](dualctl_sim::experiment::LineResetConfig)).
    #[must_use]
    pub fn line_duration(&self) -> f64 {
        self.duration_or(dualctl_sim::experiment::LineResetConfig::new(0).duration)
    }

    /// `experiment.duration`, or a test's own duration `own` when it is 0.
    fn duration_or(&self, own: f64) -> f64 {
        if self.duration > 0.0 {
            self.duration
        } else {
            own
        }
    }

    /// The realistic effects.
    #[must_use]
    pub fn effects(&self) -> dualctl_sim::realistic::RealisticEffects {
        let e = &self.effects;
        dualctl_sim::realistic::RealisticEffects {
            torque_lag: e.lag,
            saturation: e.saturation,
            back_emf: e.back_emf,
            coulomb_friction: e.coulomb,
            encoder: e.encoder,
            parameter_mismatch: e.mismatch,
        }
    }
}

/// `montecarlo.baselines` (and `experiment.baselines`) in kind order, whatever order the file or flag
/// gives (duplicates kept for the check to refuse): `["ce-rls", "pi"]` and
/// `["pi", "ce-rls"]` are one scenario, with one settings hash, and run in
/// the same order.
fn kinds_in_order<'de, D: serde::Deserializer<'de>>(
    d: D,
) -> Result<Vec<dualctl_sim::ControllerKind>, D::Error> {
    let mut v = <Vec<dualctl_sim::ControllerKind> as Deserialize>::deserialize(d)?;
    v.sort();
    Ok(v)
}
