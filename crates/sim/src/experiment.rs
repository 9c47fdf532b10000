//! The two experiments of Section IV-B (Fig. 9), in simulation on the
//! [`realistic`](crate::realistic) Neurobot plant, as library functions that
//! the tests and `dualctl experiment` share.
//!
//! # Settings (Section IV-B)
//! `T = 5 ms` (200 Hz); UKF `α = 10⁻³`, `κ = 3 − N`, `β = 2`
//! ([`UkfParams::experiment`]); `P₀ = 0.5 I`, `Q_ρ = 10⁻⁸ I`,
//! `R_ε = 10⁻⁴ I`, `Q₁ = I`, `Q₂ = 0`, `L = 5` (`N = 27`); `ẑ₀ ~ N(0, 0.025 I)`
//! drawn from the seed ([`ControllerSettings::prior_draw`]), the same for every controller
//! of an experiment. The controllers only know the discrete model (6); they
//! measure the true pose and the encoder wheel speeds and are told the torque
//! actually delivered ([`AppliedTorqueReport`]).
//!
//! # Tracking (Fig. 9 a, b): [`tracking`]
//! UT-DUA and EKF-DUA against the non-adaptive computed-torque law (10) with
//! `k_d = 0` tuned to the nominal Table I robot
//! ([`RealisticConfig::nominal`]: Table I with viscous friction 0.25 N m s/rad;
//! labelled `NTNA` in the outputs, but it is *not* the Monte Carlo NTNA model
//! with `m_c = 26 kg`), on a demanding trajectory scaled to what Neurobot's
//! drive can do ([`tracking_trajectory`]: the project's demanding trajectory
//! with `v_max = 0.2 m/s`, `κ_max = 2 m⁻¹`, 3 s ramp; the built-in one reaches
//! 1 m/s and 16 rad/s wheel speeds, beyond the 5.76 rad/s no-load speed of a
//! 24 V, 113:1 drive), from a non-zero initial error (default
//! `p_r(0) − p(0) = (0.2 m, 0.2 m, 0.3 rad)`).
//!
//! # Line test (Fig. 9 c, d): [`line_reset`]
//! The six adaptive controllers along `x = 0.1 t`, `y = 0`, `φ = 0` from zero
//! initial error. At `t = 5 s` (step `k = 1000`), just before the control
//! step, `ẑ` is replaced by a draw from `N(0, 0.025 I)` of the seed's
//! [`Stream::Events`] (the same draw for all six) and `P` by `P₀`
//! ([`AnyController::reset_estimate`]). Right after the reset
//! `trace(P) = trace(P₀) = 13.5` exactly; the reset step's own update then
//! shrinks it (it adds `Q_ρ`, `27 · 10⁻⁸` on the trace, after subtracting the
//! gain term, so the trace reported at that step is at most
//! `13.5 + 2.7·10⁻⁷`).
//!
//! # Summary ([`Summary`])
//! Per controller, over `[t_event, t_end]` (`t_event` = reset time, or 0 for
//! the tracking test): the peak pose error `‖p_r − p‖` (angle wrapped), the
//! steady-state error (mean over the last 5 s), the time to recover to within
//! twice the steady-state error (the first instant after the peak at which
//! the error is back below that bound; a "stays below" settling time is not
//! used because the steady-state error itself oscillates by more than a
//! factor of two along a curving trajectory), the peak applied torque norm
//! `‖τ_applied‖`, the time spent saturated and the cost `Σ ‖p_r − p‖²`.
//! [`aggregate`] gives medians over several seeds.
//!
//! # Baselines and your own controllers ([`ExtraControllers`])
//! [`tracking_with`] and [`line_reset_with`] also run the baselines `pi`
//! and `ce-rls` (the scenario's `experiment.baselines`) and registered
//! [`CustomControllers`] (issue 29) beside the test's own controllers,
//! with common random numbers: the same realistic plant (the same true
//! robot), the same speed-noise and events streams (the same seed), the
//! same reference and initial error. A custom controller is built per run
//! by its [`ControllerFactory`] from a
//! [`TrialContext`] of the experiment: `trial` and `seed` are the
//! experiment's seed, `robot` the plant's true robot, `nominal` the
//! nominal robot ([`RealisticConfig::nominal`]), `settings` the Section
//! IV-B controller settings, `period` `T = 5 ms` and `z0` the seed's prior
//! draw `ẑ₀` (the adaptive built-ins' initial estimate).
//!
//! A custom controller's run ends as *diverged* at its first non-finite
//! torque request (the realistic plant would deliver it as zero torque; on
//! the Monte Carlo's ideal plant it makes the state non-finite): a failed
//! controller is never read as one that holds still.
//!
//! In the line test the estimator reset reaches the controllers as the
//! Monte Carlo's `reset` fault does: the six adaptive ones get the reset
//! draw and `P₀`; `ce-rls` goes back to its own prior `(θ̂₀, P₀)` (its RLS
//! estimate of the nominal robot, no draw); `pi` and NTNA have no estimate
//! and are not touched; a custom controller is not touched either (dualctl
//! knows no estimate of it, and `Controller::reset` would also clear its
//! filters' memory, which the reset of Fig. 9 c does not). Their summaries
//! are measured from the reset instant like the six's, so a custom or `pi`
//! row of the line test shows a run with no disturbance at that instant.

use crate::controllers::{
    prior_draw, prior_entries, AnyController, ControllerKind, ControllerSettings,
};
use crate::custom::{ControllerFactory, ControllerId, CustomControllers, TrialContext};
use crate::faults::{Fault, FaultKind};
use crate::realistic::{RealisticConfig, RealisticPlant};
use crate::record::{SimResult, StepRecord};
use crate::rng::{stream, Stream};
pub use crate::session::AppliedTorqueReport;
use crate::session::{Hook, RealisticLoop, Session};
use crate::trajectory::{DemandingParams, Trajectory};
use dualctl_core::math::{ParamCov, ParamVec, Pose};
use dualctl_core::{Controller, RangeError, ReferenceTrajectory, Robot, UkfParams};
use rayon::prelude::*;

/// Neurons `L` of the network.
pub const L: usize = 5;
/// Parameters `N = 5L + 2`.
pub const N: usize = 27;
/// The controller type of the experiments.
pub type ExperimentController = AnyController<L, N>;

/// Settings of one closed-loop run on the realistic plant.
#[derive(Debug, Clone, PartialEq)]
pub struct RunSettings {
    /// Duration (s); the run has `round(duration / T) + 1` control instants.
    pub duration: f64,
    /// `p_r(0) − p(0)` in the world frame `[Δx, Δy, Δφ]`; the robot starts at rest.
    pub initial_error: Pose,
    /// What the controller is told about the applied torque.
    pub report: AppliedTorqueReport,
    /// Optional white noise `N(0, σ²)` added to each measured wheel speed
    /// (rad/s; default 0: the encoder quantisation is the measurement error).
    pub speed_noise_std: f64,
    /// Seed of the noise stream.
    pub seed: u64,
    /// Injected sensor, timing and plant faults (see [`crate::faults`];
    /// `reset` faults are not supported here: the line test resets itself).
    pub faults: Vec<Fault>,
}

/// Runs `controller` on the realistic `plant` along `reference`, through
/// the one closed-loop driver ([`Session`]) with the plant in the loop
/// ([`RealisticLoop`]).
///
/// At each instant `k`, just before the control step, `hook` is called
/// with `k` and the controller (e.g. to reset its estimate); the controller
/// sees the true pose, the measured wheel speeds and the torque report of
/// the last period, and the plant is advanced over one period with its
/// request ([`RealisticPlant::advance`]).
pub fn run_realistic<C, H>(
    plant: &RealisticPlant,
    controller: &mut C,
    reference: &dyn ReferenceTrajectory,
    settings: &RunSettings,
    mut hook: H,
) -> Result<SimResult, RangeError>
where
    C: Controller + ?Sized,
    H: FnMut(usize, &mut C),
{
    if let Some(f) = settings.faults.iter().find(|f| f.kind == FaultKind::Reset) {
        return Err(RangeError::keyed(
            "faults",
            "reset fault at t",
            f.at,
            "absent: experiments take no reset fault (the line test resets the estimate itself)",
        ));
    }
    let looped = RealisticLoop::new(*plant, settings.report, settings.speed_noise_std)?;
    let session = Session::new(
        looped,
        controller,
        reference,
        plant.period(),
        settings.duration,
        settings.initial_error,
        settings.seed,
        &settings.faults,
    )?;
    Ok(session.run(
        true,
        &mut |h: Hook<'_, C>| hook(h.k, h.controller),
        &mut |_, _| {},
    ))
}

/// The per-controller figures of merit (see the module docs).
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Summary {
    /// Controller name (`UT-DUA`, …, `NTNA`; a baseline's label `PI`,
    /// `CE-RLS`; a custom controller's registered name).
    pub controller: String,
    /// The event the transient figures are measured from (s): the reset
    /// time, or 0.
    pub event_time: f64,
    /// Peak `‖p_r − p‖` over `[t_event, t_end]`.
    pub peak_error: f64,
    /// When it occurred (s).
    pub peak_error_time: f64,
    /// Mean `‖p_r − p‖` over the last `steady_window` seconds.
    pub steady_state_error: f64,
    /// The window of the steady-state mean (s).
    pub steady_window: f64,
    /// Time from the event to the first instant after the peak at which
    /// `‖p_r − p‖ ≤ 2 ×` the steady-state error (s).
    pub recovery_time: Option<f64>,
    /// Peak `‖τ_applied‖` (period mean) over `[t_event, t_end]` (N m).
    pub peak_applied_torque: f64,
    /// Peak `‖τ_requested‖` over `[t_event, t_end]` (N m).
    pub peak_requested_torque: f64,
    /// Time with the request clipped over `[t_event, t_end]` (s).
    pub time_saturated: f64,
    /// `Σ ‖p_r − p‖²` over `[t_event, t_end]` (the cost of Section IV-A2).
    pub cost: f64,
    /// Whether the run diverged.
    pub diverged: bool,
}

impl Summary {
    /// Whether the run is *lost*: it diverged, or its steady-state error
    /// (the mean ‖pᵣ − p‖ over the summary's last window) is above
    /// [`LOST_ERROR`] (or not a number): the controller did not recover.
    /// The one definition of the `lost` count of [`aggregate`], of the
    /// report's "lost" and of the runs Fig. 9 (c) draws off scale.
    #[must_use]
    pub fn is_lost(&self) -> bool {
        self.diverged || self.steady_state_error.is_nan() || self.steady_state_error > LOST_ERROR
    }
}

/// Computes the [`Summary`] of `records` (period `period`) from `event_time`,
/// with the steady-state mean over the last `steady_window` seconds.
#[must_use]
pub fn summarize(
    name: &str,
    outcome: &SimResult,
    period: f64,
    event_time: f64,
    steady_window: f64,
) -> Summary {
    let recs = &outcome.records;
    let t_end = recs.last().map_or(0.0, |r| r.t);
    let after: Vec<&StepRecord> = recs
        .iter()
        .filter(|r| r.t >= event_time - 1e-9 * period)
        .collect();
    let window: Vec<f64> = recs
        .iter()
        .filter(|r| r.t > t_end - steady_window + 1e-9 * period)
        .map(|r| r.pose_error)
        .collect();
    let steady = if window.is_empty() {
        f64::NAN
    } else {
        window.iter().sum::<f64>() / window.len() as f64
    };
    let (mut peak, mut peak_i) = (0.0f64, 0usize);
    for (i, r) in after.iter().enumerate() {
        if r.pose_error > peak || i == 0 {
            peak = r.pose_error;
            peak_i = i;
        }
    }
    let cost: f64 = after.iter().map(|r| r.pose_error * r.pose_error).sum();
    let diverged = outcome.diverged || !cost.is_finite();
    let bound = 2.0 * steady;
    let recovery = after[peak_i.min(after.len().saturating_sub(1))..]
        .iter()
        .find(|r| r.pose_error <= bound)
        .map(|r| r.t - event_time);
    Summary {
        controller: name.to_string(),
        event_time,
        peak_error: peak,
        peak_error_time: after.get(peak_i).map_or(f64::NAN, |r| r.t),
        steady_state_error: steady,
        steady_window,
        recovery_time: if after.is_empty() { None } else { recovery },
        peak_applied_torque: after.iter().map(|r| r.torque.norm()).fold(0.0, f64::max),
        peak_requested_torque: after
            .iter()
            .map(|r| r.torque_requested.norm())
            .fold(0.0, f64::max),
        time_saturated: after.iter().filter(|r| r.plant_saturated).count() as f64 * period,
        // A diverged run is never a cheap run; a non-finite cost is a
        // diverged run.
        cost: if diverged { f64::INFINITY } else { cost },
        diverged,
    }
}

/// Settings shared by both experiments (defaults: Section IV-B).
#[derive(Debug, Clone, PartialEq)]
pub struct ExperimentSettings {
    /// Seed: `ẑ₀` (initial-estimate stream), the reset draw (events stream)
    /// and the optional speed noise (noise stream).
    pub seed: u64,
    /// The realistic plant.
    pub plant: RealisticConfig,
    /// The controllers' settings ([`section_iv_b_controller`]).
    pub controller: ControllerSettings,
    /// What the controllers are told about the applied torque.
    pub report: AppliedTorqueReport,
    /// Optional white speed-measurement noise (rad/s; default 0).
    pub speed_noise_std: f64,
    /// Window of the steady-state error (s; default 5).
    pub steady_window: f64,
    /// Injected faults (sensor, timing and plant; not `reset`).
    pub faults: Vec<Fault>,
}

/// The controller settings of Section IV-B for a nominal model `nominal`:
/// `T = 5 ms`, [`UkfParams::experiment`]`(27)`, and otherwise the defaults
/// (`P₀ = 0.5 I`, `Q_ρ = 10⁻⁸ I`, `R_ε = 10⁻⁴ I`, `Q₁ = I`, `Q₂ = 0`,
/// `k_d = 0`, `ẑ₀ ~ N(0, 0.025 I)`).
#[must_use]
pub fn section_iv_b_controller(nominal: Robot) -> ControllerSettings {
    ControllerSettings {
        period: 0.005,
        ukf: UkfParams::experiment(N),
        nominal,
        ..ControllerSettings::default()
    }
}

impl ExperimentSettings {
    /// The Section IV-B settings with every realistic effect on.
    #[must_use]
    pub fn section_iv_b(seed: u64) -> Self {
        let plant = RealisticConfig::default();
        Self {
            seed,
            plant,
            controller: section_iv_b_controller(plant.nominal),
            report: AppliedTorqueReport::MeanDelivered,
            speed_noise_std: 0.0,
            steady_window: 5.0,
            faults: Vec::new(),
        }
    }

    /// The validated plant.
    pub fn build_plant(&self) -> Result<RealisticPlant, RangeError> {
        RealisticPlant::new(self.plant, self.controller.period)
    }

    /// Controller `kind`, with the seed's `ẑ₀`. The nominal robot gives the
    /// kinematic law its geometry (`r`, `b`, exact in the plant too) and the
    /// computed-torque law its model.
    ///
    /// The network has `L` neurons and `N = 5L + 2` parameters (they must
    /// match `controller.neurons`); the UKF weights are
    /// [`UkfParams::experiment`]`(N)`, `κ = 3 − N`.
    pub fn build_controller<const L: usize, const N: usize>(
        &self,
        kind: ControllerKind,
    ) -> Result<AnyController<L, N>, RangeError> {
        if self.controller.neurons != L {
            return Err(RangeError::new(
                "neurons",
                self.controller.neurons as f64,
                "the network size the controller type is built for",
            ));
        }
        let z0 = self.controller.prior_draw::<N>(self.seed);
        let settings = ControllerSettings {
            ukf: UkfParams::experiment(N),
            ..self.controller
        };
        AnyController::build(kind, &settings, &self.plant.nominal, z0)
    }

    fn run_settings(&self, duration: f64, initial_error: Pose) -> RunSettings {
        RunSettings {
            duration,
            initial_error,
            report: self.report,
            speed_noise_std: self.speed_noise_std,
            seed: self.seed,
            faults: self.faults.clone(),
        }
    }
}

/// One controller's run and summary.
#[derive(Debug, Clone, PartialEq)]
pub struct ControllerRun {
    /// The controller: a built-in kind (the test's own or a baseline) or a
    /// registered custom controller.
    pub kind: ControllerId,
    /// Its run.
    pub outcome: SimResult,
    /// Its summary.
    pub summary: Summary,
}

/// The outcome of an experiment.
#[derive(Debug, Clone, PartialEq)]
pub struct ExperimentResult {
    /// `tracking` or `line-reset`.
    pub name: &'static str,
    /// The event the summaries are measured from (s).
    pub event_time: f64,
    /// The runs, in the order of the experiment's controller list, then
    /// the baselines, then the custom controllers in name order
    /// ([`ExtraControllers`]).
    pub runs: Vec<ControllerRun>,
    /// The reset value of `ẑ` (line test), `N = 5L + 2` entries.
    pub reset_estimate: Option<Vec<f64>>,
    /// The true robot of the plant.
    pub true_robot: Robot,
}

impl ExperimentResult {
    /// The run of `kind` (a [`ControllerKind`] or a [`ControllerId`]).
    #[must_use]
    pub fn run(&self, kind: impl Into<ControllerId>) -> Option<&ControllerRun> {
        let id = kind.into();
        self.runs.iter().find(|r| r.kind == id)
    }
}

/// The tracking experiment's trajectory parameters: the project's demanding
/// trajectory (see [`crate::trajectory`]) scaled to Neurobot's drive:
/// `v₀ = 0`, `v_max = 0.2 m/s`, 3 s ramp, speed period 12 s,
/// `κ_max = 2 m⁻¹` (0.5 m turning radius) with period 16 s, 40 s. Its
/// wheel speeds stay below 4.7 rad/s, 80 % of the no-load speed.
#[must_use]
pub fn tracking_trajectory(v_max: f64, duration: f64) -> DemandingParams {
    DemandingParams {
        v0: 0.0,
        v_max,
        ramp: 3.0,
        speed_period: 12.0,
        kappa_max: 2.0,
        curvature_period: 16.0,
        duration,
    }
}

/// Settings of the tracking experiment (Fig. 9 a, b).
#[derive(Debug, Clone, PartialEq)]
pub struct TrackingConfig {
    /// Shared settings.
    pub settings: ExperimentSettings,
    /// The reference ([`tracking_trajectory`]`(0.2, 40)` by default); its
    /// duration is the run's.
    pub trajectory: DemandingParams,
    /// `p_r(0) − p(0)` (default `(0.2 m, 0.2 m, 0.3 rad)`).
    pub initial_error: Pose,
}

impl TrackingConfig {
    /// The default tracking experiment.
    #[must_use]
    pub fn new(seed: u64) -> Self {
        Self {
            settings: ExperimentSettings::section_iv_b(seed),
            trajectory: tracking_trajectory(0.2, 40.0),
            initial_error: Pose::new(0.2, 0.2, 0.3),
        }
    }
}

/// The controllers of the tracking experiment: UT-DUA, EKF-DUA and the
/// nominal computed torque.
pub const TRACKING_CONTROLLERS: [ControllerKind; 3] = [
    ControllerKind::UtDua,
    ControllerKind::EkfDua,
    ControllerKind::Ntna,
];

/// One controller of the tracking experiment with `L` neurons (they must
/// match `controller.neurons`; [`ExperimentController`] is `L = 5`);
/// `hook` as in [`run_realistic`].
pub fn tracking_run<const L: usize, const N: usize, H>(
    cfg: &TrackingConfig,
    kind: ControllerKind,
    hook: H,
) -> Result<ControllerRun, RangeError>
where
    H: FnMut(usize, &mut AnyController<L, N>),
{
    controller_run(
        &cfg.settings,
        kind,
        &Trajectory::demanding(cfg.trajectory),
        (cfg.trajectory.duration, cfg.initial_error),
        0,
        hook,
    )
}

/// One controller `kind` of an experiment with settings `s`: the realistic
/// plant and the controller built from `s`, `reference` followed for
/// `duration` s from the pose error `initial_error` ([`run_realistic`],
/// `hook` as there), summarized from step `event_step` ([`summarize`]).
fn controller_run<const L: usize, const N: usize, H>(
    s: &ExperimentSettings,
    kind: ControllerKind,
    reference: &Trajectory,
    (duration, initial_error): (f64, Pose),
    event_step: usize,
    hook: H,
) -> Result<ControllerRun, RangeError>
where
    H: FnMut(usize, &mut AnyController<L, N>),
{
    let plant = s.build_plant()?;
    let mut c = s.build_controller::<L, N>(kind)?;
    let outcome = run_realistic(
        &plant,
        &mut c,
        reference,
        &s.run_settings(duration, initial_error),
        hook,
    )?;
    let event = event_step as f64 * plant.period();
    let summary = summarize(
        kind.label(),
        &outcome,
        plant.period(),
        event,
        s.steady_window,
    );
    Ok(ControllerRun {
        kind: kind.into(),
        outcome,
        summary,
    })
}

/// The controllers an experiment runs beside the test's own (see the
/// module docs): the baselines (`experiment.baselines`, in kind order,
/// each at most once; a kind the test runs already is refused) and the
/// registered custom controllers (run in name order, after the
/// built-ins).
#[derive(Debug, Clone, Copy)]
pub struct ExtraControllers<'a> {
    /// Baselines: `pi`, `ce-rls`.
    pub baselines: &'a [ControllerKind],
    /// Registered controllers.
    pub custom: &'a CustomControllers,
}

static NO_CUSTOM: CustomControllers = CustomControllers::new();

impl ExtraControllers<'static> {
    /// None: the test's own controllers alone (Fig. 9).
    #[must_use]
    pub fn none() -> Self {
        Self {
            baselines: &[],
            custom: &NO_CUSTOM,
        }
    }
}

impl Default for ExtraControllers<'static> {
    fn default() -> Self {
        Self::none()
    }
}

impl ExtraControllers<'_> {
    /// Whether there is none.
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.baselines.is_empty() && self.custom.is_empty()
    }

    /// The labels of the extra controllers, baselines then custom names
    /// (sorted), as their rows follow the test's own.
    #[must_use]
    pub fn labels(&self) -> Vec<&'static str> {
        let mut v: Vec<&'static str> = self.baselines.iter().map(|k| k.label()).collect();
        v.extend(self.custom.names());
        v
    }

    /// The built-in controllers of a test whose own are `own`: `own`, then
    /// the baselines; an error for a baseline that is not one of
    /// [`ControllerKind::BASELINES`], or named twice, or one of `own`.
    fn builtins(&self, own: &[ControllerKind]) -> Result<Vec<ControllerKind>, RangeError> {
        let mut v = own.to_vec();
        for (i, k) in self.baselines.iter().enumerate() {
            if !k.is_baseline() || self.baselines[..i].contains(k) || own.contains(k) {
                return Err(RangeError::keyed(
                    "experiment.baselines",
                    "experiment.baselines entry",
                    i as f64,
                    "a list of pi, ce-rls, each at most once (the test's own controllers always run)",
                ));
            }
            v.push(*k);
        }
        Ok(v)
    }

    /// The custom controllers in name order.
    fn custom_sorted(&self) -> Vec<(ControllerId, &std::sync::Arc<dyn ControllerFactory>)> {
        let mut v: Vec<_> = self.custom.iter().collect();
        v.sort_unstable_by_key(|(id, _)| *id);
        v
    }
}

/// One registered controller of an experiment with settings `s`, built by
/// `factory` from the experiment's [`TrialContext`] (see the module docs)
/// and run as [`controller_run`] runs a built-in, with no hook: the line
/// test's reset does not reach it.
fn custom_run<const N: usize>(
    s: &ExperimentSettings,
    (id, factory): (ControllerId, &std::sync::Arc<dyn ControllerFactory>),
    reference: &Trajectory,
    (duration, initial_error): (f64, Pose),
    event_step: usize,
) -> Result<ControllerRun, RangeError> {
    let plant = s.build_plant()?;
    let z0 = s.controller.prior_draw::<N>(s.seed);
    let settings = ControllerSettings {
        ukf: UkfParams::experiment(N),
        ..s.controller
    };
    let ctx = TrialContext {
        trial: s.seed,
        seed: s.seed,
        robot: plant.true_robot(),
        nominal: &s.plant.nominal,
        settings: &settings,
        period: plant.period(),
        z0: z0.as_slice(),
    };
    let mut c = Checked {
        inner: factory.build(&ctx),
        k: 0,
        first_bad: None,
    };
    let mut outcome = run_realistic(
        &plant,
        &mut c,
        reference,
        &s.run_settings(duration, initial_error),
        |_, _| {},
    )?;
    if let Some(k) = c.first_bad {
        end_as_diverged(&mut outcome, k);
    }
    let event = event_step as f64 * plant.period();
    let summary = summarize(id.label(), &outcome, plant.period(), event, s.steady_window);
    Ok(ControllerRun {
        kind: id,
        outcome,
        summary,
    })
}

/// A custom controller, watched for its first non-finite torque: the
/// realistic plant delivers a non-finite request as zero torque (as a
/// motor drive would), so without this a failed controller (a Python
/// exception gives NaN) would go on as a controller that holds zero
/// torque; on the ideal plant of the Monte Carlo the same torque makes the
/// state non-finite and the run diverges.
struct Checked {
    inner: Box<dyn Controller + Send>,
    k: usize,
    first_bad: Option<usize>,
}

impl Checked {
    fn watch(&mut self, out: dualctl_core::StepOutput) -> dualctl_core::StepOutput {
        if self.first_bad.is_none() && !out.torque.iter().all(|v| v.is_finite()) {
            self.first_bad = Some(self.k);
        }
        self.k += 1;
        out
    }
}

impl Controller for Checked {
    fn step(&mut self, input: &dualctl_core::StepInput) -> dualctl_core::StepOutput {
        let out = self.inner.step(input);
        self.watch(out)
    }

    fn step_at(&mut self, t: f64, input: &dualctl_core::StepInput) -> dualctl_core::StepOutput {
        let out = self.inner.step_at(t, input);
        self.watch(out)
    }

    fn reset(&mut self) {
        self.inner.reset();
    }
}

/// Ends `outcome` as diverged at instant `k` (a non-finite torque request,
/// see [`Checked`]): its records up to `k`, the cost `+∞`, the partial
/// sum `Σ_{j=1}^{k} ‖p_r − p‖²`, `diverged_at = t_k`.
fn end_as_diverged(outcome: &mut SimResult, k: usize) {
    outcome.records.truncate(k + 1);
    let recs = &outcome.records;
    outcome.partial_cost = recs
        .iter()
        .skip(1)
        .map(|r| r.pose_error * r.pose_error)
        .sum();
    outcome.cost = f64::INFINITY;
    outcome.diverged = true;
    outcome.diverged_at = recs.last().map(|r| r.t);
    outcome.max_pose_error = recs.iter().map(|r| r.pose_error).fold(0.0, f64::max);
    outcome.max_torque = recs
        .iter()
        .map(|r| r.torque_requested.norm())
        .fold(0.0, f64::max);
    outcome.steps = recs.len();
}

/// The runs of a test: `builtin` of each built-in kind, then `custom` of
/// each registered controller (in name order), each list in parallel.
fn all_runs(
    own: &[ControllerKind],
    extra: &ExtraControllers<'_>,
    builtin: impl Fn(ControllerKind) -> Result<ControllerRun, RangeError> + Sync,
    custom: impl Fn(
            (ControllerId, &std::sync::Arc<dyn ControllerFactory>),
        ) -> Result<ControllerRun, RangeError>
        + Sync,
) -> Result<Vec<ControllerRun>, RangeError> {
    let kinds = extra.builtins(own)?;
    let mut runs = in_parallel(&kinds, builtin)?;
    let customs = extra.custom_sorted();
    let more: Result<Vec<ControllerRun>, RangeError> =
        customs.par_iter().map(|&c| custom(c)).collect();
    runs.extend(more?);
    Ok(runs)
}

/// The tracking experiment (Fig. 9 a, b): [`TRACKING_CONTROLLERS`] in
/// parallel, summaries from `t = 0`, with `controller.neurons` neurons.
pub fn tracking(cfg: &TrackingConfig) -> Result<ExperimentResult, RangeError> {
    tracking_with(cfg, &ExtraControllers::none())
}

/// [`tracking`] with `extra` controllers after [`TRACKING_CONTROLLERS`]
/// (the baselines, then the custom ones in name order; see the module
/// docs).
pub fn tracking_with(
    cfg: &TrackingConfig,
    extra: &ExtraControllers<'_>,
) -> Result<ExperimentResult, RangeError> {
    let plant = cfg.settings.build_plant()?;
    let runs = crate::with_neurons!(cfg.settings.controller.neurons, tracking_runs(cfg, extra))??;
    Ok(ExperimentResult {
        name: "tracking",
        event_time: 0.0,
        runs,
        reset_estimate: None,
        true_robot: *plant.true_robot(),
    })
}

/// Settings of the line test with an estimator reset (Fig. 9 c, d).
#[derive(Debug, Clone, PartialEq)]
pub struct LineResetConfig {
    /// Shared settings.
    pub settings: ExperimentSettings,
    /// Duration (s; default 20).
    pub duration: f64,
    /// Speed along x (m/s; default 0.1).
    pub speed: f64,
    /// Reset instant (s; default 5); the reset happens at step
    /// `round(reset_time / T)`.
    pub reset_time: f64,
    /// Variance of each entry of the reset `ẑ ~ N(0, σ² I)` (default 0.025).
    pub reset_variance: f64,
    /// `p_r(0) − p(0)` (default zero).
    pub initial_error: Pose,
}

impl LineResetConfig {
    /// The default line test.
    #[must_use]
    pub fn new(seed: u64) -> Self {
        Self {
            settings: ExperimentSettings::section_iv_b(seed),
            duration: 20.0,
            speed: 0.1,
            reset_time: 5.0,
            reset_variance: 0.025,
            initial_error: Pose::zeros(),
        }
    }

    /// The control step of the reset.
    #[must_use]
    pub fn reset_step(&self) -> usize {
        (self.reset_time / self.settings.controller.period).round() as usize
    }

    /// The reset estimate: `N(0, σ² I)` from the seed's events stream.
    #[must_use]
    pub fn reset_estimate<const N: usize>(&self) -> ParamVec<N> {
        reset_estimate_draw(self.settings.seed, self.reset_variance)
    }

    /// The reset covariance `P₀`.
    #[must_use]
    pub fn reset_covariance<const N: usize>(&self) -> ParamCov<N> {
        self.settings.controller.estimator.initial_covariance::<N>()
    }
}

/// [`reset_estimate_draw`] with `n` entries, as plain numbers.
#[must_use]
pub fn reset_estimate_values(seed: u64, variance: f64, n: usize) -> Vec<f64> {
    prior_entries(&mut stream(seed, Stream::Events), 0.0, variance)
        .take(n)
        .collect()
}

/// `ẑ ~ N(0, variance · I)` from [`Stream::Events`] of `seed`
/// ([`prior_draw`] with mean 0).
#[must_use]
pub fn reset_estimate_draw<const N: usize>(seed: u64, variance: f64) -> ParamVec<N> {
    prior_draw(&mut stream(seed, Stream::Events), 0.0, variance)
}

/// `run` of each of `kinds`, in parallel, in the order of `kinds`.
fn in_parallel(
    kinds: &[ControllerKind],
    run: impl Fn(ControllerKind) -> Result<ControllerRun, RangeError> + Sync,
) -> Result<Vec<ControllerRun>, RangeError> {
    kinds.par_iter().map(|k| run(*k)).collect()
}

fn tracking_runs<const L: usize, const N: usize>(
    cfg: &TrackingConfig,
    extra: &ExtraControllers<'_>,
) -> Result<Vec<ControllerRun>, RangeError> {
    let reference = Trajectory::demanding(cfg.trajectory);
    all_runs(
        &TRACKING_CONTROLLERS,
        extra,
        |k| tracking_run::<L, N, _>(cfg, k, |_, _| {}),
        |c| {
            custom_run::<N>(
                &cfg.settings,
                c,
                &reference,
                (cfg.trajectory.duration, cfg.initial_error),
                0,
            )
        },
    )
}

fn line_reset_runs<const L: usize, const N: usize>(
    cfg: &LineResetConfig,
    extra: &ExtraControllers<'_>,
) -> Result<Vec<ControllerRun>, RangeError> {
    let reference = Trajectory::Line {
        speed: cfg.speed,
        duration: cfg.duration,
    };
    all_runs(
        &LINE_RESET_CONTROLLERS,
        extra,
        |k| line_reset_run::<L, N, _>(cfg, k, |_, _| {}),
        |c| {
            custom_run::<N>(
                &cfg.settings,
                c,
                &reference,
                (cfg.duration, cfg.initial_error),
                cfg.reset_step(),
            )
        },
    )
}

/// The controllers of the line test: the six adaptive ones.
pub const LINE_RESET_CONTROLLERS: [ControllerKind; 6] = ControllerKind::ADAPTIVE;

/// One controller of the line test with `L` neurons (as for
/// [`tracking_run`]). At step [`LineResetConfig::reset_step`] the estimate
/// is reset (an adaptive controller's `(ẑ, P)` to the reset draw and
/// `P₀`; `ce-rls`'s RLS estimate to its own prior; nothing for `pi` and
/// NTNA), then `hook` is called (at every step, after any reset, before
/// the control step).
pub fn line_reset_run<const L: usize, const N: usize, H>(
    cfg: &LineResetConfig,
    kind: ControllerKind,
    mut hook: H,
) -> Result<ControllerRun, RangeError>
where
    H: FnMut(usize, &mut AnyController<L, N>),
{
    let reference = Trajectory::Line {
        speed: cfg.speed,
        duration: cfg.duration,
    };
    let (z, p) = (cfg.reset_estimate::<N>(), cfg.reset_covariance::<N>());
    let k_reset = cfg.reset_step();
    controller_run(
        &cfg.settings,
        kind,
        &reference,
        (cfg.duration, cfg.initial_error),
        k_reset,
        |k, c: &mut AnyController<L, N>| {
            if k == k_reset && !c.reset_estimate(&z, &p) {
                if let AnyController::CeRls(c) = c {
                    c.dynamic.rls.reset();
                }
            }
            hook(k, c);
        },
    )
}

/// The line test (Fig. 9 c, d): [`LINE_RESET_CONTROLLERS`] in parallel,
/// summaries from the reset.
pub fn line_reset(cfg: &LineResetConfig) -> Result<ExperimentResult, RangeError> {
    line_reset_with(cfg, &ExtraControllers::none())
}

/// [`line_reset`] with `extra` controllers after
/// [`LINE_RESET_CONTROLLERS`] (the baselines, then the custom ones in
/// name order; what the reset does to them: see the module docs).
pub fn line_reset_with(
    cfg: &LineResetConfig,
    extra: &ExtraControllers<'_>,
) -> Result<ExperimentResult, RangeError> {
    let plant = cfg.settings.build_plant()?;
    if !(cfg.reset_time > 0.0 && cfg.reset_time < cfg.duration) {
        return Err(RangeError::new(
            "reset time",
            cfg.reset_time,
            "in (0, duration) s",
        ));
    }
    let neurons = cfg.settings.controller.neurons;
    let runs = crate::with_neurons!(neurons, line_reset_runs(cfg, extra))??;
    let n = 5 * neurons + 2;
    Ok(ExperimentResult {
        name: "line-reset",
        event_time: cfg.reset_step() as f64 * plant.period(),
        runs,
        reset_estimate: Some(reset_estimate_values(
            cfg.settings.seed,
            cfg.reset_variance,
            n,
        )),
        true_robot: *plant.true_robot(),
    })
}

/// One seed's summaries (in the experiment's controller order).
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct SeedSummaries {
    /// The seed.
    pub seed: u64,
    /// One summary per controller.
    pub summaries: Vec<Summary>,
}

/// Runs `experiment` for each of `seeds` (in parallel; records dropped,
/// summaries kept), with `set_seed` putting the seed into a copy of `cfg`.
fn per_seed<C: Clone + Sync>(
    cfg: &C,
    seeds: &[u64],
    set_seed: fn(&mut C, u64),
    experiment: fn(&C) -> Result<ExperimentResult, RangeError>,
) -> Result<Vec<SeedSummaries>, RangeError> {
    seeds
        .par_iter()
        .map(|&seed| {
            let mut c = cfg.clone();
            set_seed(&mut c, seed);
            Ok(SeedSummaries {
                seed,
                summaries: experiment(&c)?
                    .runs
                    .into_iter()
                    .map(|r| r.summary)
                    .collect(),
            })
        })
        .collect()
}

/// The tracking experiment for each of `seeds` (in parallel; records
/// dropped, summaries kept).
pub fn tracking_seeds(
    cfg: &TrackingConfig,
    seeds: &[u64],
) -> Result<Vec<SeedSummaries>, RangeError> {
    per_seed(cfg, seeds, |c, s| c.settings.seed = s, tracking)
}

/// The line test for each of `seeds` (in parallel; records dropped,
/// summaries kept).
pub fn line_reset_seeds(
    cfg: &LineResetConfig,
    seeds: &[u64],
) -> Result<Vec<SeedSummaries>, RangeError> {
    per_seed(cfg, seeds, |c, s| c.settings.seed = s, line_reset)
}

/// Pose error beyond which a run counts as *lost* (the controller did not
/// recover): a steady-state error above 1 cm, ten times the worst recovered
/// run of the default settings.
pub const LOST_ERROR: f64 = 0.01;

/// Medians of each controller's summaries over several seeds.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Aggregate {
    /// Controller name.
    pub controller: String,
    /// Number of seeds.
    pub runs: usize,
    /// Median peak pose error after the event.
    pub median_peak_error: f64,
    /// Median steady-state error.
    pub median_steady_state_error: f64,
    /// Median cost `Σ ‖p_r − p‖²` after the event.
    pub median_cost: f64,
    /// Median peak applied torque norm after the event (N m).
    pub median_peak_applied_torque: f64,
    /// Median time saturated after the event (s).
    pub median_time_saturated: f64,
    /// Runs with a steady-state error above [`LOST_ERROR`] (or diverged).
    pub lost: usize,
    /// Runs in which this controller had the lowest peak error among the
    /// modes of its scheme (UT or EKF); `None` when it is the only one.
    pub best_peak_in_scheme: Option<usize>,
}

fn median(mut v: Vec<f64>) -> f64 {
    if v.is_empty() {
        return f64::NAN;
    }
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    }
}

/// Aggregates per-seed summaries by controller (in the order of the first
/// seed's list).
#[must_use]
pub fn aggregate(per_seed: &[SeedSummaries]) -> Vec<Aggregate> {
    let Some(first) = per_seed.first() else {
        return Vec::new();
    };
    // "UT" for UT-HCE/CAU/DUA, "EKF" for EKF-…; None for computed torque.
    fn scheme(name: &str) -> Option<&str> {
        let (scheme, mode) = name.split_once('-')?;
        matches!(mode, "HCE" | "CAU" | "DUA").then_some(scheme)
    }
    first
        .summaries
        .iter()
        .map(|s0| {
            let name = &s0.controller;
            let all: Vec<&Summary> = per_seed
                .iter()
                .filter_map(|p| p.summaries.iter().find(|s| &s.controller == name))
                .collect();
            let get = |f: fn(&Summary) -> f64| median(all.iter().map(|s| f(s)).collect());
            let mine = scheme(name);
            let same = |s: &&Summary| mine.is_some() && scheme(&s.controller) == mine;
            let best = (first.summaries.iter().filter(same).count() > 1).then(|| {
                per_seed
                    .iter()
                    .filter(|p| {
                        let me = p.summaries.iter().find(|s| &s.controller == name);
                        me.is_some_and(|m| {
                            p.summaries
                                .iter()
                                .filter(same)
                                .all(|s| s.peak_error >= m.peak_error)
                        })
                    })
                    .count()
            });
            Aggregate {
                controller: name.clone(),
                runs: all.len(),
                median_peak_error: get(|s| s.peak_error),
                median_steady_state_error: get(|s| s.steady_state_error),
                median_cost: get(|s| s.cost),
                median_peak_applied_torque: get(|s| s.peak_applied_torque),
                median_time_saturated: get(|s| s.time_saturated),
                lost: all.iter().filter(|s| s.is_lost()).count(),
                best_peak_in_scheme: best,
            }
        })
        .collect()
}
