//! The eight controllers of the paper, and two baselines beyond it (issue
//! 29: `pi`, `ce-rls`), as configurations of the core types.

use dualctl_core::adaptive::AdaptiveDynamics;
use dualctl_core::math::{ParamCov, ParamVec, Vec2};
use dualctl_core::{
    CeRls, ComputedTorque, Controller, DualLaw, EkfController, EkfPredictor, EstimatorConfig,
    KinematicController, KinematicGains, Mode, ParameterEstimator, RangeError, Robot, RobotParams,
    SafetyConfig, StepInput, StepOutput, TrackingController, UkfParams, UkfPredictor, UtController,
    WheelPi,
};
use rand_distr::{Distribution, Normal};

use crate::rng::{stream, Stream};

crate::named_enum! {
    /// The controllers compared in Section IV. The name is the command-line
    /// and file name (`ekf-hce`, …); [`label`](Self::label) is the paper's
    /// (`EKF-HCE`, …), its upper-case form.
    #[derive(PartialOrd, Ord)]
    pub enum ControllerKind ("controller") {
        /// EKF-based scheme, HCE mode.
        EkfHce = "ekf-hce",
        /// EKF-based scheme, cautious mode.
        EkfCau = "ekf-cau",
        /// EKF-based scheme, dual mode.
        EkfDua = "ekf-dua",
        /// UT-based scheme, HCE mode.
        UtHce = "ut-hce",
        /// UT-based scheme, cautious mode.
        UtCau = "ut-cau",
        /// UT-based scheme, dual mode.
        UtDua = "ut-dua",
        /// Nominally tuned nonadaptive computed torque.
        Ntna = "ntna",
        /// Perfectly tuned nonadaptive computed torque.
        Ptna = "ptna",
        /// Baseline (not in the paper): the Kanayama law plus a wheel-speed
        /// PI loop with viscous feed-forward ([`WheelPi`], gains by pole
        /// placement on the nominal wheel).
        Pi = "pi",
        /// Baseline (not in the paper): certainty-equivalence computed
        /// torque on a recursive-least-squares estimate of the physical
        /// parameters ([`CeRls`]).
        CeRls = "ce-rls",
    }
}

impl ControllerKind {
    /// The paper's eight controllers, in Table II's order: what a Monte
    /// Carlo study, `compare` and the statistics run by default. The
    /// baselines are not among them.
    pub const PAPER: [ControllerKind; 8] = [
        ControllerKind::EkfHce,
        ControllerKind::EkfCau,
        ControllerKind::EkfDua,
        ControllerKind::UtHce,
        ControllerKind::UtCau,
        ControllerKind::UtDua,
        ControllerKind::Ntna,
        ControllerKind::Ptna,
    ];

    /// The baselines beyond the paper (issue 29), in their order after the
    /// eight: `pi`, `ce-rls`.
    pub const BASELINES: [ControllerKind; 2] = [ControllerKind::Pi, ControllerKind::CeRls];

    /// Whether this is one of the [`BASELINES`](Self::BASELINES).
    #[must_use]
    pub fn is_baseline(&self) -> bool {
        matches!(self, ControllerKind::Pi | ControllerKind::CeRls)
    }

    /// The six adaptive controllers.
    pub const ADAPTIVE: [ControllerKind; 6] = [
        ControllerKind::EkfHce,
        ControllerKind::EkfCau,
        ControllerKind::EkfDua,
        ControllerKind::UtHce,
        ControllerKind::UtCau,
        ControllerKind::UtDua,
    ];

    /// The paper's name (`EKF-HCE`, …, `PTNA`): the upper-case form of
    /// [`name`](Self::name) (tested).
    #[must_use]
    pub fn label(&self) -> &'static str {
        match self {
            ControllerKind::EkfHce => "EKF-HCE",
            ControllerKind::EkfCau => "EKF-CAU",
            ControllerKind::EkfDua => "EKF-DUA",
            ControllerKind::UtHce => "UT-HCE",
            ControllerKind::UtCau => "UT-CAU",
            ControllerKind::UtDua => "UT-DUA",
            ControllerKind::Ntna => "NTNA",
            ControllerKind::Ptna => "PTNA",
            ControllerKind::Pi => "PI",
            ControllerKind::CeRls => "CE-RLS",
        }
    }

    /// The controller with the paper's name `label` (`EKF-HCE`, …).
    #[must_use]
    pub fn from_label(label: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|k| k.label() == label)
    }

    /// Whether this is an EKF-based controller.
    #[must_use]
    pub fn is_ekf(&self) -> bool {
        matches!(
            self,
            ControllerKind::EkfHce | ControllerKind::EkfCau | ControllerKind::EkfDua
        )
    }

    /// The mode of an adaptive controller (one of the paper's six; `None`
    /// for NTNA, PTNA and the baselines).
    #[must_use]
    pub fn mode(&self) -> Option<Mode> {
        match self {
            ControllerKind::EkfHce | ControllerKind::UtHce => Some(Mode::Hce),
            ControllerKind::EkfCau | ControllerKind::UtCau => Some(Mode::Cautious),
            ControllerKind::EkfDua | ControllerKind::UtDua => Some(Mode::Dual),
            ControllerKind::Ntna
            | ControllerKind::Ptna
            | ControllerKind::Pi
            | ControllerKind::CeRls => None,
        }
    }

    /// Whether the controller is one of the paper's six adaptive ones
    /// (`ce-rls` adapts too, but is a baseline: not in Table II's six, no
    /// MLP estimate `ẑ`).
    #[must_use]
    pub fn is_adaptive(&self) -> bool {
        self.mode().is_some()
    }
}

crate::named_enum! {
    /// The protection layers of the adaptive controllers, by name.
    #[derive(Default)]
    pub enum SafetyPreset ("safety preset") {
        /// [`SafetyConfig::paper`]: the paper's algorithms unchanged, only
        /// non-finite data handled (default).
        #[default]
        Paper = "paper",
        /// [`SafetyConfig::robust`]: NIS gate, frozen-sensor detection,
        /// covariance bounds, gain guard (for a real loop).
        Robust = "robust",
    }
}

impl SafetyPreset {
    /// The protection layers of this preset.
    #[must_use]
    pub fn config(&self) -> SafetyConfig {
        match self {
            SafetyPreset::Paper => SafetyConfig::paper(),
            SafetyPreset::Robust => SafetyConfig::robust(),
        }
    }
}

/// Everything that configures a controller (defaults: Section IV-A).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ControllerSettings {
    /// Control period `T` (s), default [`SECTION_IV_A_PERIOD`].
    pub period: f64,
    /// Kinematic gains (see [`KinematicGains`]).
    pub gains: KinematicGains,
    /// `k_d` of the computed-torque law (10), default 0.
    pub k_d: f64,
    /// `P₀`, `Q_ρ`, `R_ε`.
    pub estimator: EstimatorConfig,
    /// UKF scaling `(α, β, κ)`, default `(1, 2, 0)`.
    pub ukf: UkfParams,
    /// Diagonal of `Q₁` (default `I`).
    pub q1: Vec2,
    /// Diagonal of `Q₂` (default `0`).
    pub q2: Vec2,
    /// Variance of each entry of `ẑ₀ ~ N(μ, σ² I)` (default 0.025).
    pub z0_variance: f64,
    /// Mean `μ` of each entry of `ẑ₀` (default 0; the paper gives only the
    /// spread).
    pub z0_mean: f64,
    /// Dual mode's `Q₃ = q3_ratio · Q₁` (default −0.8, the paper's; in
    /// `[−1, 0]`: −1 is HCE, 0 cautious).
    pub q3_ratio: f64,
    /// The model of the NTNA controller (default [`Robot::nominal`]).
    pub nominal: Robot,
    /// Protection layers of the adaptive controllers (default
    /// [`SafetyConfig::paper`]: the paper's algorithms unchanged).
    pub safety: SafetyConfig,
    /// Per-wheel torque limit (N m) of every controller (default none, as in
    /// the paper's simulation).
    pub torque_limit: Option<f64>,
    /// Hidden neurons `L` of the MLP (default 5; one of [`SUPPORTED_NEURONS`]).
    pub neurons: usize,
    /// How long a held torque is kept while samples are rejected before it
    /// becomes zero (s; default 0.5, ros2_control's `cmd_vel_timeout`; see
    /// [`TrackingController::hold_timeout`](dualctl_core::TrackingController::hold_timeout)).
    pub hold_timeout: f64,
    /// Consecutive rejected timestamps after which the controller
    /// re-anchors on the new clock (default 5; see
    /// [`TrackingController::resync_after`](dualctl_core::TrackingController::resync_after)).
    pub resync_after: u32,
    /// Zero torque after this long without a trusted sample (s; default
    /// `None`: off; see
    /// [`TrackingController::blind_stop`](dualctl_core::TrackingController::blind_stop)).
    pub blind_stop: Option<f64>,
}

/// The network sizes `L` that are compiled in (`N = 5L + 2` must be a
/// literal for the fixed-size core, so each size is instantiated once; see
/// [`with_neurons!`](crate::with_neurons)).
pub const SUPPORTED_NEURONS: [usize; 11] = [1, 2, 3, 4, 5, 6, 8, 10, 12, 16, 20];

/// The allowed-range text of the network size, for error messages
/// (matches [`SUPPORTED_NEURONS`]; tested).
pub const NEURONS_ALLOWED: &str = "one of 1, 2, 3, 4, 5, 6, 8, 10, 12, 16, 20";

/// Calls the generic function `$f::<L, N>(args…)` for the runtime network
/// size `$n`, or returns a [`RangeError`] for an unsupported size.
#[macro_export]
macro_rules! with_neurons {
    ($n:expr, $f:ident ( $($arg:expr),* $(,)? )) => {
        match $n {
            1 => Ok($f::<1, 7>($($arg),*)),
            2 => Ok($f::<2, 12>($($arg),*)),
            3 => Ok($f::<3, 17>($($arg),*)),
            4 => Ok($f::<4, 22>($($arg),*)),
            5 => Ok($f::<5, 27>($($arg),*)),
            6 => Ok($f::<6, 32>($($arg),*)),
            8 => Ok($f::<8, 42>($($arg),*)),
            10 => Ok($f::<10, 52>($($arg),*)),
            12 => Ok($f::<12, 62>($($arg),*)),
            16 => Ok($f::<16, 82>($($arg),*)),
            20 => Ok($f::<20, 102>($($arg),*)),
            other => Err(dualctl_core::RangeError::new(
                "neurons",
                other as f64,
                $crate::controllers::NEURONS_ALLOWED,
            )),
        }
    };
}

/// The control period of the simulations of Section IV-A, `T = 0.05 s`:
/// the default of [`ControllerSettings::period`], of
/// [`SimConfig::period`](crate::run::SimConfig::period) and, through
/// them, of the scenario key `controller.period`.
pub const SECTION_IV_A_PERIOD: f64 = 0.05;

impl Default for ControllerSettings {
    fn default() -> Self {
        Self {
            period: SECTION_IV_A_PERIOD,
            gains: KinematicGains::default(),
            k_d: 0.0,
            estimator: EstimatorConfig::default(),
            ukf: UkfParams::SIMULATION,
            q1: Vec2::new(1.0, 1.0),
            q2: Vec2::zeros(),
            z0_variance: 0.025,
            z0_mean: 0.0,
            q3_ratio: DUAL_Q3_RATIO,
            nominal: Robot::nominal(),
            safety: SafetyConfig::paper(),
            torque_limit: None,
            neurons: 5,
            hold_timeout: dualctl_core::controller::DEFAULT_HOLD_TIMEOUT,
            resync_after: dualctl_core::controller::DEFAULT_RESYNC_AFTER,
            blind_stop: None,
        }
    }
}

/// The paper's dual-mode weight, `Q₃ = −0.8 Q₁` ([`Mode::Dual`]).
pub const DUAL_Q3_RATIO: f64 = -0.8;

impl ControllerSettings {
    /// The prior draw `ẑ₀ ~ N(z0_mean, z0_variance I)` of a run with `seed`
    /// (the initial-estimate stream; [`initial_estimate`] plus the mean).
    #[must_use]
    pub fn prior_draw<const N: usize>(&self, seed: u64) -> ParamVec<N> {
        prior_draw(
            &mut stream(seed, Stream::InitialEstimate),
            self.z0_mean,
            self.z0_variance,
        )
    }

    /// The mode of dual control with these settings' `Q₃` ratio:
    /// [`Mode::Dual`] for the paper's −0.8, `Weighted(−q3_ratio)` otherwise.
    #[must_use]
    pub fn dual_mode(&self) -> Mode {
        if self.q3_ratio == DUAL_Q3_RATIO {
            Mode::Dual
        } else {
            Mode::Weighted(-self.q3_ratio)
        }
    }
}

/// Draws `ẑ₀ ~ N(0, σ² I)` from the run seed's initial-estimate stream
/// ([`prior_draw`] with mean 0).
#[must_use]
pub fn initial_estimate<const N: usize>(seed: u64, variance: f64) -> ParamVec<N> {
    prior_draw(&mut stream(seed, Stream::InitialEstimate), 0.0, variance)
}

/// The entries of a prior draw of the weight estimate,
/// `ẑ ~ N(μ 1, σ² I)` with `μ = mean`, `σ² = variance`, one after another
/// from `rng`: entry `i` is `σ xᵢ` (plus `μ` when `μ ≠ 0`), `xᵢ` the `i`-th
/// standard normal of `rng`. Section IV-A of the paper draws the initial
/// estimate `ẑ₀` this way (zero mean, variance 0.025, the same for every
/// controller); the mean is this crate's extension (`controller.z0_mean`).
/// Every draw of an initial or reset estimate is this one: the run's `ẑ₀`
/// ([`ControllerSettings::prior_draw`], [`initial_estimate`]), the `reset`
/// fault ([`AnyController::reset_to_prior`]) and the line test's reset
/// ([`crate::experiment::reset_estimate_draw`]). A negative variance is
/// taken as 0.
pub fn prior_entries<'a, R: rand::Rng + ?Sized>(
    rng: &'a mut R,
    mean: f64,
    variance: f64,
) -> impl Iterator<Item = f64> + 'a {
    let normal = Normal::new(0.0, variance.max(0.0).sqrt()).expect("finite variance");
    std::iter::repeat_with(move || {
        let x = normal.sample(rng);
        if mean == 0.0 {
            x
        } else {
            x + mean
        }
    })
}

/// [`prior_entries`] as an `N`-vector (entry 0 first).
#[must_use]
pub fn prior_draw<const N: usize, R: rand::Rng + ?Sized>(
    rng: &mut R,
    mean: f64,
    variance: f64,
) -> ParamVec<N> {
    ParamVec::<N>::from_iterator(prior_entries(rng, mean, variance))
}

/// Any of the ten controllers, with `L` neurons and `N = 5L + 2`
/// parameters for the adaptive ones (static dispatch, no boxing).
#[derive(Debug, Clone)]
pub enum AnyController<const L: usize, const N: usize> {
    /// NTNA or PTNA.
    ComputedTorque(TrackingController<ComputedTorque>),
    /// The `pi` baseline.
    Pi(TrackingController<WheelPi>),
    /// The `ce-rls` baseline.
    CeRls(TrackingController<CeRls>),
    /// EKF-based scheme.
    Ekf(EkfController<L, N>),
    /// UT-based scheme.
    Ut(UtController<L, N>),
}

impl<const L: usize, const N: usize> AnyController<L, N> {
    /// Builds controller `kind` for a run on `robot`, with initial estimate
    /// `z0` for the adaptive ones.
    ///
    /// `robot` is the plant the run simulates, and it sets two things: the
    /// kinematic law's geometry (its wheel radius `r` and half axle `b`,
    /// for every kind: the geometry is measured, not estimated), and PTNA's
    /// model (all of it). NTNA models `settings.nominal` (a scenario makes
    /// it the robot's geometry with the nominal mass properties); the
    /// adaptive kinds model nothing beyond `r` and `b`. The `pi` baseline
    /// designs its gains on `settings.nominal` and feeds its friction
    /// forward; `ce-rls` starts its estimate at `settings.nominal` and
    /// takes `r`, `b`, `I_w` from `robot` (measured geometry).
    pub fn build(
        kind: ControllerKind,
        settings: &ControllerSettings,
        robot: &Robot,
        z0: ParamVec<N>,
    ) -> Result<Self, RangeError> {
        let mode = kind.mode().map(|m| {
            if m == Mode::Dual {
                settings.dual_mode()
            } else {
                m
            }
        });
        Self::build_inner(kind, mode, settings, robot, z0)
    }

    /// [`build`](Self::build) with the adaptive scheme of `kind` in `mode`
    /// instead of `kind`'s own (for sweeps over `Q₃`).
    pub fn build_with_mode(
        kind: ControllerKind,
        mode: Mode,
        settings: &ControllerSettings,
        robot: &Robot,
        z0: ParamVec<N>,
    ) -> Result<Self, RangeError> {
        Self::build_inner(kind, kind.mode().map(|_| mode), settings, robot, z0)
    }

    fn build_inner(
        kind: ControllerKind,
        mode: Option<Mode>,
        settings: &ControllerSettings,
        robot: &Robot,
        z0: ParamVec<N>,
    ) -> Result<Self, RangeError> {
        let kin = KinematicController::new(settings.gains, &robot.params);
        let built = match kind {
            ControllerKind::Ntna => Self::ComputedTorque(TrackingController::new(
                kin,
                ComputedTorque::new(settings.nominal, settings.period, settings.k_d)?,
            )),
            ControllerKind::Ptna => Self::ComputedTorque(TrackingController::new(
                kin,
                ComputedTorque::new(*robot, settings.period, settings.k_d)?,
            )),
            ControllerKind::Pi => Self::Pi(TrackingController::new(
                kin,
                WheelPi::new(settings.nominal, settings.period, settings.torque_limit)?,
            )),
            ControllerKind::CeRls => Self::CeRls(TrackingController::new(
                kin,
                CeRls::new(
                    &settings.nominal,
                    &robot.params,
                    settings.period,
                    settings.k_d,
                    settings.estimator.r_eps,
                )?,
            )),
            _ => {
                let mode = mode.expect("adaptive kinds have a mode");
                let law = DualLaw::new(settings.q1, settings.q2, mode)?;
                if kind.is_ekf() {
                    let est = EkfPredictor::<L, N>::new(settings.estimator, z0)?;
                    Self::Ekf(TrackingController::new(
                        kin,
                        AdaptiveDynamics::new(est, law).with_safety(settings.safety),
                    ))
                } else {
                    let est = UkfPredictor::<L, N>::new(settings.estimator, settings.ukf, z0)?;
                    Self::Ut(TrackingController::new(
                        kin,
                        AdaptiveDynamics::new(est, law).with_safety(settings.safety),
                    ))
                }
            }
        };
        if let Some(l) = settings.torque_limit {
            check_positive(l, "torque limit")?;
        }
        built.configure(settings)
    }

    /// Applies the loop settings every controller shares: torque limit,
    /// period, hold timeout, re-synchronisation and blind stop.
    fn configure(self, s: &ControllerSettings) -> Result<Self, RangeError> {
        macro_rules! loop_settings {
            ($c:expr) => {
                $c.with_torque_limit(s.torque_limit)?
                    .with_period(s.period)?
                    .with_hold_timeout(s.hold_timeout)?
                    .with_resync_after(s.resync_after)?
                    .with_blind_stop(s.blind_stop)?
            };
        }
        Ok(match self {
            Self::ComputedTorque(c) => Self::ComputedTorque(loop_settings!(c)),
            Self::Pi(c) => Self::Pi(loop_settings!(c)),
            Self::CeRls(c) => Self::CeRls(loop_settings!(c)),
            Self::Ekf(c) => Self::Ekf(loop_settings!(c)),
            Self::Ut(c) => Self::Ut(loop_settings!(c)),
        })
    }

    /// The cumulative fault counters.
    #[must_use]
    pub fn counters(&self) -> &dualctl_core::FaultCounters {
        match self {
            Self::ComputedTorque(c) => c.counters(),
            Self::Pi(c) => c.counters(),
            Self::CeRls(c) => c.counters(),
            Self::Ekf(c) => c.counters(),
            Self::Ut(c) => c.counters(),
        }
    }

    /// The current estimate and covariance, for adaptive controllers.
    #[must_use]
    pub fn estimate(&self) -> Option<(&ParamVec<N>, &ParamCov<N>)> {
        match self {
            Self::ComputedTorque(_) | Self::Pi(_) | Self::CeRls(_) => None,
            Self::Ekf(c) => Some((
                c.dynamic.estimator.estimate(),
                c.dynamic.estimator.covariance(),
            )),
            Self::Ut(c) => Some((
                c.dynamic.estimator.estimate(),
                c.dynamic.estimator.covariance(),
            )),
        }
    }

    /// Resets an adaptive controller to a fresh prior draw
    /// ([`prior_draw`]): `ẑ ~ N(μ, σ² I)` with `μ = settings.z0_mean`,
    /// `σ² = settings.z0_variance`, drawn from `rng`, and `P = P₀` (the
    /// `reset` fault and the line test); `ce-rls` goes back to its own
    /// prior `(θ̂₀, P₀)` (no draw: its prior is the nominal robot), `true`;
    /// `false` for the others.
    pub fn reset_to_prior(
        &mut self,
        settings: &ControllerSettings,
        rng: &mut rand_chacha::ChaCha8Rng,
    ) -> bool {
        if let Self::CeRls(c) = self {
            c.reset_estimate_to_prior();
            return true;
        }
        let z = prior_draw(rng, settings.z0_mean, settings.z0_variance);
        self.reset_estimate(&z, &settings.estimator.initial_covariance())
    }

    /// Resets `(ẑ, P)` of an adaptive controller; `false` for the others
    /// (the baselines have no MLP estimate).
    pub fn reset_estimate(&mut self, z: &ParamVec<N>, p: &ParamCov<N>) -> bool {
        match self {
            Self::ComputedTorque(_) | Self::Pi(_) | Self::CeRls(_) => false,
            Self::Ekf(c) => {
                c.reset_estimate(z, p);
                true
            }
            Self::Ut(c) => {
                c.reset_estimate(z, p);
                true
            }
        }
    }
}

impl<const L: usize, const N: usize> Controller for AnyController<L, N> {
    fn step(&mut self, input: &StepInput) -> StepOutput {
        match self {
            Self::ComputedTorque(c) => c.step(input),
            Self::Pi(c) => c.step(input),
            Self::CeRls(c) => c.step(input),
            Self::Ekf(c) => c.step(input),
            Self::Ut(c) => c.step(input),
        }
    }

    fn step_at(&mut self, t: f64, input: &StepInput) -> StepOutput {
        match self {
            Self::ComputedTorque(c) => c.step_at(t, input),
            Self::Pi(c) => c.step_at(t, input),
            Self::CeRls(c) => c.step_at(t, input),
            Self::Ekf(c) => c.step_at(t, input),
            Self::Ut(c) => c.step_at(t, input),
        }
    }

    fn reset(&mut self) {
        match self {
            Self::ComputedTorque(c) => c.reset(),
            Self::Pi(c) => c.reset(),
            Self::CeRls(c) => c.reset(),
            Self::Ekf(c) => c.reset(),
            Self::Ut(c) => c.reset(),
        }
    }
}

fn check_positive(v: f64, name: &'static str) -> Result<f64, RangeError> {
    if v > 0.0 && v.is_finite() {
        Ok(v)
    } else {
        Err(RangeError::new(name, v, "> 0 N m"))
    }
}

/// The robot of Table I loaded with a point mass and given friction.
pub fn loaded_robot(
    mass: f64,
    offset: f64,
    friction: dualctl_core::Friction,
) -> Result<Robot, RangeError> {
    Ok(Robot {
        params: RobotParams::neurobot().with_point_load(mass, offset)?,
        friction,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_and_labels_agree() {
        for k in ControllerKind::ALL {
            assert_eq!(k.label(), k.name().to_ascii_uppercase());
            assert_eq!(ControllerKind::from_label(k.label()), Some(k));
            assert_eq!(k.name().parse::<ControllerKind>(), Ok(k));
            assert_eq!(k.label().parse::<ControllerKind>(), Ok(k));
        }
    }

    #[test]
    fn neurons_text_lists_the_supported_sizes() {
        let listed: Vec<String> = SUPPORTED_NEURONS.iter().map(|l| l.to_string()).collect();
        assert_eq!(NEURONS_ALLOWED, format!("one of {}", listed.join(", ")));
        fn n<const L: usize, const N: usize>() -> usize {
            assert_eq!(N, 5 * L + 2);
            L
        }
        for l in SUPPORTED_NEURONS {
            assert_eq!(crate::with_neurons!(l, n()), Ok(l));
        }
        assert!(crate::with_neurons!(7, n()).is_err());
    }
}

macro_rules! network_sizes {
    ($($V:ident => $l:literal, $n:literal;)+) => {
        /// Any of the ten controllers with a network size chosen at run
        /// time (one of [`SUPPORTED_NEURONS`]): what front-ends without const
        /// generics (Python, C) hold. Static dispatch inside; the controller
        /// is boxed once when built (the sizes differ by two orders of
        /// magnitude: `L = 20` carries 102 × 102 covariances), and the
        /// control step allocates nothing.
        #[derive(Debug, Clone)]
        pub enum DynController {
            $(
                #[doc = concat!("`L = ", stringify!($l), "`, `N = ", stringify!($n), "`.")]
                $V(Box<AnyController<$l, $n>>),
            )+
        }

        impl DynController {
            /// Builds controller `kind` with `settings.neurons` neurons for a
            /// run on `robot`, with initial estimate `z0` (`N = 5L + 2`
            /// entries; ignored by NTNA and PTNA).
            pub fn build(
                kind: ControllerKind,
                settings: &ControllerSettings,
                robot: &Robot,
                z0: &[f64],
            ) -> Result<Self, RangeError> {
                let n = 5 * settings.neurons + 2;
                if z0.len() != n {
                    return Err(RangeError::keyed(
                        "z0",
                        "ẑ₀",
                        z0.len() as f64,
                        "N = 5 L + 2 entries",
                    ));
                }
                match settings.neurons {
                    $($l => Ok(Self::$V(Box::new(AnyController::build(
                        kind,
                        settings,
                        robot,
                        ParamVec::<$n>::from_column_slice(z0),
                    )?))),)+
                    other => Err(RangeError::new("neurons", other as f64, NEURONS_ALLOWED)),
                }
            }

            /// Builds controller `kind` with the seed's prior draw
            /// ([`ControllerSettings::prior_draw`], as every run of the
            /// simulator).
            pub fn build_seeded(
                kind: ControllerKind,
                settings: &ControllerSettings,
                robot: &Robot,
                seed: u64,
            ) -> Result<Self, RangeError> {
                match settings.neurons {
                    $($l => Ok(Self::$V(Box::new(AnyController::build(
                        kind,
                        settings,
                        robot,
                        settings.prior_draw::<$n>(seed),
                    )?))),)+
                    other => Err(RangeError::new("neurons", other as f64, NEURONS_ALLOWED)),
                }
            }

            /// Hidden neurons `L`.
            #[must_use]
            pub fn neurons(&self) -> usize {
                match self {
                    $(Self::$V(_) => $l,)+
                }
            }

            /// The cumulative fault counters.
            #[must_use]
            pub fn counters(&self) -> &dualctl_core::FaultCounters {
                match self {
                    $(Self::$V(c) => c.counters(),)+
                }
            }

            /// The estimate `ẑ` (`N` entries) and the covariance `P`
            /// (`N × N`, column-major) of an adaptive controller.
            #[must_use]
            pub fn estimate(&self) -> Option<(&[f64], &[f64])> {
                match self {
                    $(Self::$V(c) => c.estimate().map(|(z, p)| (z.as_slice(), p.as_slice())),)+
                }
            }

            /// Resets `(ẑ, P)` of an adaptive controller (`P` column-major);
            /// `Ok(false)` for NTNA and PTNA, an error for wrong sizes.
            pub fn reset_estimate(&mut self, z: &[f64], p: &[f64]) -> Result<bool, RangeError> {
                let n = 5 * self.neurons() + 2;
                if z.len() != n || p.len() != n * n {
                    return Err(RangeError::keyed(
                        "z",
                        "ẑ, P",
                        z.len() as f64,
                        "N = 5 L + 2 entries and an N × N covariance",
                    ));
                }
                Ok(match self {
                    $(Self::$V(c) => c.reset_estimate(
                        &ParamVec::<$n>::from_column_slice(z),
                        &ParamCov::<$n>::from_column_slice(p),
                    ),)+
                })
            }

            /// [`AnyController::reset_to_prior`].
            pub fn reset_to_prior(
                &mut self,
                settings: &ControllerSettings,
                rng: &mut rand_chacha::ChaCha8Rng,
            ) -> bool {
                match self {
                    $(Self::$V(c) => c.reset_to_prior(settings, rng),)+
                }
            }
        }

        impl Controller for DynController {
            fn step(&mut self, input: &StepInput) -> StepOutput {
                match self {
                    $(Self::$V(c) => c.step(input),)+
                }
            }

            fn step_at(&mut self, t: f64, input: &StepInput) -> StepOutput {
                match self {
                    $(Self::$V(c) => c.step_at(t, input),)+
                }
            }

            fn reset(&mut self) {
                match self {
                    $(Self::$V(c) => c.reset(),)+
                }
            }
        }
    };
}

network_sizes! {
    L1 => 1, 7;
    L2 => 2, 12;
    L3 => 3, 17;
    L4 => 4, 22;
    L5 => 5, 27;
    L6 => 6, 32;
    L8 => 8, 42;
    L10 => 10, 52;
    L12 => 12, 62;
    L16 => 16, 82;
    L20 => 20, 102;
}

#[cfg(test)]
mod dyn_tests {
    use super::*;
    use crate::run::{simulate, SimConfig};
    use crate::trajectory::{Trajectory, TrajectoryKind};

    /// The runtime-sized controller runs exactly as the const-generic one.
    #[test]
    fn dyn_controller_matches_the_generic_one() {
        let robot = Robot::nominal();
        let traj = Trajectory::builtin(TrajectoryKind::Line).with_duration(3.0);
        let cfg = SimConfig::default();
        for l in [3, 5] {
            let settings = ControllerSettings {
                neurons: l,
                ..ControllerSettings::default()
            };
            let mut d =
                DynController::build_seeded(ControllerKind::UtDua, &settings, &robot, 1).unwrap();
            assert_eq!(d.neurons(), l);
            let rd = simulate(&robot, &mut d, &traj, &cfg).unwrap();
            fn generic<const L: usize, const N: usize>(
                s: &ControllerSettings,
                robot: &Robot,
                traj: &Trajectory,
                cfg: &SimConfig,
            ) -> crate::run::SimResult {
                let mut c = AnyController::<L, N>::build(
                    ControllerKind::UtDua,
                    s,
                    robot,
                    initial_estimate::<N>(1, s.z0_variance),
                )
                .unwrap();
                simulate(robot, &mut c, traj, cfg).unwrap()
            }
            let rg = crate::with_neurons!(l, generic(&settings, &robot, &traj, &cfg)).unwrap();
            assert_eq!(rd, rg);
            let (z, p) = d.estimate().unwrap();
            let n = 5 * l + 2;
            assert_eq!((z.len(), p.len()), (n, n * n));
            let (z, p) = (z.to_vec(), p.to_vec());
            assert_eq!(d.reset_estimate(&z, &p), Ok(true));
            assert!(d.reset_estimate(&z[1..], &p).is_err());
        }
        let bad = ControllerSettings {
            neurons: 7,
            ..ControllerSettings::default()
        };
        assert!(DynController::build_seeded(ControllerKind::UtDua, &bad, &robot, 0).is_err());
        assert!(DynController::build(
            ControllerKind::EkfDua,
            &ControllerSettings::default(),
            &robot,
            &[0.0; 3]
        )
        .is_err());
    }
}
