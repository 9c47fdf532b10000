//! Runs on the ideal plant (1)+(5): the settings, the record of a control
//! instant and the outcome, and the [`simulate`] entry points over the one
//! closed-loop driver ([`crate::session`]).

use crate::faults::Fault;
use crate::plant::Integrator;
use crate::session::{Hook, IdealPlant, Session};
use dualctl_core::math::{Pose, Wheels};
use dualctl_core::{ConfigError, Controller, ReferenceTrajectory, Robot, StepDiagnostics};

crate::named_enum! {
    /// Where the velocity measurement noise enters (the paper is ambiguous;
    /// see the README's decisions).
    #[derive(Default)]
    pub enum NoiseMode ("noise mode") {
        /// White noise `N(0, σ² I)` on the measured wheel speeds `ν_k` (default);
        /// `y_k = ν_k − ν_{k−1}` then carries noise of variance `2σ²`, correlated
        /// from step to step.
        #[default]
        WheelSpeeds = "wheel-speeds",
        /// White noise `ε_k ~ N(0, σ² I)` added to `y_k` exactly as in (13); the
        /// wheel speeds used as network input are noise-free.
        Output = "output",
    }
}

crate::named_enum! {
    /// The robot's wheel speeds at `t = 0` (the paper does not say).
    #[derive(Default)]
    pub enum InitialSpeed ("initial speed") {
        /// At rest (default): a reference that starts at speed then begins
        /// with a velocity error.
        #[default]
        Rest = "rest",
        /// The reference's own wheel speeds at `t = 0`
        /// (`ν = [(v + bω)/r, (v − bω)/r]` of `p_r(0)`), so a run can start
        /// at speed without a velocity error.
        Reference = "reference",
    }
}

/// Settings of one run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SimConfig {
    /// Control period `T` (s).
    pub period: f64,
    /// Duration (s); the run has `k_end = round(duration / T)` steps.
    pub duration: f64,
    /// Standard deviation `σ` of the measurement noise (rad/s); the paper's
    /// `N(0, 10⁻⁴ I)` is `σ = 0.01`.
    pub noise_std: f64,
    /// Where the noise enters.
    pub noise_mode: NoiseMode,
    /// The plant integrator.
    pub integrator: Integrator,
    /// Initial tracking error `p_r(0) − p_0` in the world frame `[Δx, Δy, Δφ]`.
    pub initial_error: Pose,
    /// The wheel speeds at `t = 0`.
    pub initial_speed: InitialSpeed,
    /// Wheel speed (rad/s) beyond which a run has diverged (default
    /// [`MAX_WHEEL_SPEED`](crate::plant::MAX_WHEEL_SPEED) = 2000).
    pub divergence_speed: f64,
    /// Seed of the noise stream.
    pub seed: u64,
    /// Whether to keep the per-step records.
    pub record: bool,
}

impl Default for SimConfig {
    fn default() -> Self {
        Self {
            period: 0.05,
            duration: 40.0,
            noise_std: 0.01,
            noise_mode: NoiseMode::WheelSpeeds,
            integrator: Integrator::default(),
            initial_error: Pose::zeros(),
            initial_speed: InitialSpeed::Rest,
            divergence_speed: crate::plant::MAX_WHEEL_SPEED,
            seed: 0,
            record: true,
        }
    }
}

/// One control instant `k` of a run, on any plant ([`crate::session`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepRecord {
    /// `t_k` (s).
    pub t: f64,
    /// True pose `p_k`.
    pub pose: Pose,
    /// True wheel speeds `ν_k`.
    pub nu: Wheels,
    /// Measured wheel speeds.
    pub nu_meas: Wheels,
    /// Reference pose `p_{r,k}`.
    pub reference: Pose,
    /// The command `ν_{c,k+1}` issued at `t_k`.
    pub nu_command: Wheels,
    /// The (mean) torque delivered on `[t_k, t_{k+1})` (N m); on the ideal
    /// plant the controller's torque, held.
    pub torque: Wheels,
    /// The torque the controller requested at `t_k` (N m).
    pub torque_requested: Wheels,
    /// The mean saturated command fed to the drive over the period (N m;
    /// the request on the ideal plant).
    pub torque_command: Wheels,
    /// Whether the plant clipped the request during the period (never on
    /// the ideal plant).
    pub plant_saturated: bool,
    /// Tracking error `e_k` (8).
    pub error: Pose,
    /// `‖p_{r,k} − p_k‖` (heading wrapped).
    pub pose_error: f64,
    /// Controller diagnostics.
    pub diagnostics: StepDiagnostics,
}

/// The outcome of a run; serialized (for provenance) without its records,
/// a `+∞` cost as `null`.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct SimResult {
    /// Per-step records (empty unless kept).
    #[serde(skip)]
    pub records: Vec<StepRecord>,
    /// `C(k_end) = Σ_{k=1}^{k_end} ‖p_{r,k} − p_k‖²`; **+∞ for a run that
    /// diverged** (a diverged run is never a cheap run; the sum up to the
    /// divergence is [`partial_cost`](Self::partial_cost)).
    pub cost: f64,
    /// The sum up to the last instant taken (equal to `cost` unless the run
    /// diverged).
    pub partial_cost: f64,
    /// When the run diverged (s): `t_{k+1}` after the period from the last
    /// instant `t_k` taken when the plant state left the plausible set, or
    /// `t_k` of the first instant whose term made the cost non-finite (a
    /// NaN or infinite pose error, an overflowing sum); `None` unless
    /// diverged.
    pub diverged_at: Option<f64>,
    /// Largest pose error norm over the run.
    pub max_pose_error: f64,
    /// Largest torque norm over the run (N m).
    pub max_torque: f64,
    /// Whether the plant state became non-finite or implausible, or the
    /// cost non-finite.
    pub diverged: bool,
    /// Number of control instants taken.
    pub steps: usize,
}

/// Runs `controller` on `robot` along `reference`: the ideal plant
/// ([`IdealPlant`]) in the one closed-loop driver ([`Session`]).
///
/// At each instant `k = 0..k_end` the controller sees the true pose and the
/// wheel speeds with noise, the reference at `k` and `k + 1`, and the torque
/// applied over the previous period; the plant is then integrated over one
/// period with the torque held. The robot starts at rest at
/// `p_r(0) − initial_error`. An invalid period, duration or noise level is
/// an error naming it.
pub fn simulate<C: Controller + ?Sized>(
    robot: &Robot,
    controller: &mut C,
    reference: &dyn ReferenceTrajectory,
    cfg: &SimConfig,
) -> Result<SimResult, ConfigError> {
    simulate_with(robot, controller, reference, cfg, &[], &mut |_, _| {})
}

/// [`simulate`] with injected [`Fault`]s. Sensor faults corrupt the reading
/// the controller sees (the noise sequence is drawn as without faults, so
/// runs stay comparable); timing faults move the timestamp passed to
/// [`Controller::step_at`]; plant faults change the simulated robot from
/// their onset; a reset fault calls `on_reset` with the run's events stream
/// just before the step at its onset.
pub fn simulate_with<C: Controller + ?Sized>(
    robot: &Robot,
    controller: &mut C,
    reference: &dyn ReferenceTrajectory,
    cfg: &SimConfig,
    faults: &[Fault],
    on_reset: &mut dyn FnMut(&mut C, &mut rand_chacha::ChaCha8Rng),
) -> Result<SimResult, ConfigError> {
    simulate_observed(
        robot,
        controller,
        reference,
        cfg,
        faults,
        on_reset,
        &mut |_, _| {},
    )
}

/// [`simulate_with`] calling `observe(record, controller)` after every
/// step (whether or not records are kept), for long runs that check
/// invariants on the fly.
pub fn simulate_observed<C: Controller + ?Sized>(
    robot: &Robot,
    controller: &mut C,
    reference: &dyn ReferenceTrajectory,
    cfg: &SimConfig,
    faults: &[Fault],
    on_reset: &mut dyn FnMut(&mut C, &mut rand_chacha::ChaCha8Rng),
    observe: &mut dyn FnMut(&StepRecord, &C),
) -> Result<SimResult, ConfigError> {
    let run = simulate_until(
        robot,
        controller,
        reference,
        cfg,
        faults,
        on_reset,
        &mut |r, c| {
            observe(r, c);
            true
        },
    )?;
    Ok(run.unwrap_or_else(|partial| partial))
}

/// [`simulate_observed`] while `observe` returns `true`: `Ok(Ok(run))`
/// for the whole run, `Ok(Err(so_far))` when `observe` stopped it before
/// the end (an interrupt; see [`Session::run_until`]).
pub fn simulate_until<C: Controller + ?Sized>(
    robot: &Robot,
    controller: &mut C,
    reference: &dyn ReferenceTrajectory,
    cfg: &SimConfig,
    faults: &[Fault],
    on_reset: &mut dyn FnMut(&mut C, &mut rand_chacha::ChaCha8Rng),
    observe: &mut dyn FnMut(&StepRecord, &C) -> bool,
) -> Result<Result<SimResult, SimResult>, ConfigError> {
    let plant = IdealPlant::new(
        *robot,
        cfg.integrator,
        cfg.period,
        cfg.noise_std,
        cfg.noise_mode,
    )?
    .with_divergence_speed(cfg.divergence_speed)?;
    let session = Session::new(
        plant,
        controller,
        reference,
        cfg.period,
        cfg.duration,
        cfg.initial_error,
        cfg.seed,
        faults,
    )?
    .with_initial_speed(cfg.initial_speed);
    Ok(session.run_until(
        cfg.record,
        &mut |h: Hook<'_, C>| {
            if h.reset_fault {
                on_reset(h.controller, h.events);
            }
        },
        observe,
    ))
}
