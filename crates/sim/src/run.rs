//! Runs on the ideal plant (1)+(5): the settings, the record of a control
//! instant and the outcome, and the [`simulate`] entry points over the one
//! closed-loop driver ([`crate::session`]).

use crate::faults::Fault;
use crate::plant::Integrator;
pub use crate::record::{InitialSpeed, NoiseMode, SimResult, StepRecord};
use crate::session::{Hook, IdealPlant, Session};
use dualctl_core::math::Pose;
use dualctl_core::{Controller, RangeError, ReferenceTrajectory, Robot};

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
            period: crate::controllers::SECTION_IV_A_PERIOD,
            duration: crate::trajectory::DemandingParams::default().duration,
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
) -> Result<SimResult, RangeError> {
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
) -> Result<SimResult, RangeError> {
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

/// [`simulate_with`] of `M` controllers on the same robot, reference,
/// settings and faults, stepped in lockstep ([`Session::run_lockstep`]):
/// the results are bit-identical to `M` calls of [`simulate_with`] (tested;
/// the Monte Carlo's trials run their controllers this way), faster because
/// the plants are integrated side by side. No records are kept
/// (`cfg.record` is not read); `on_reset` is called for each run with its
/// own controller and events stream.
pub fn simulate_lockstep_with<C: Controller, const M: usize>(
    robot: &Robot,
    controllers: [&mut C; M],
    reference: &dyn ReferenceTrajectory,
    cfg: &SimConfig,
    faults: &[Fault],
    on_reset: &dyn Fn(&mut C, &mut rand_chacha::ChaCha8Rng),
) -> Result<[SimResult; M], RangeError> {
    let mut sessions = Vec::with_capacity(M);
    for controller in controllers {
        sessions.push(ideal_session(robot, controller, reference, cfg, faults)?);
    }
    let Ok(sessions) = <[_; M]>::try_from(sessions) else {
        unreachable!("one session per controller")
    };
    Ok(Session::run_lockstep(sessions, &mut |h: Hook<'_, C>| {
        if h.reset_fault {
            on_reset(h.controller, h.events);
        }
    }))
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
) -> Result<SimResult, RangeError> {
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
) -> Result<Result<SimResult, SimResult>, RangeError> {
    let session = ideal_session(robot, controller, reference, cfg, faults)?;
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

/// The run of `controller` on the ideal plant of `robot` that `cfg` and
/// `faults` describe, not yet started: the one construction behind
/// [`simulate_until`] and [`simulate_lockstep_with`].
fn ideal_session<'a, C: Controller + ?Sized>(
    robot: &Robot,
    controller: &'a mut C,
    reference: &'a dyn ReferenceTrajectory,
    cfg: &SimConfig,
    faults: &'a [Fault],
) -> Result<Session<'a, IdealPlant, C>, RangeError> {
    let plant = IdealPlant::new(
        *robot,
        cfg.integrator,
        cfg.period,
        cfg.noise_std,
        cfg.noise_mode,
    )?
    .with_divergence_speed(cfg.divergence_speed)?;
    Ok(Session::new(
        plant,
        controller,
        reference,
        cfg.period,
        cfg.duration,
        cfg.initial_error,
        cfg.seed,
        faults,
    )?
    .with_initial_speed(cfg.initial_speed))
}
