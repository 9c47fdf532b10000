//! Closed-loop runs: plant, controller, reference and measurement noise.

use crate::faults::{apply_to_robot, Fault, FaultInjector, FaultKind};
use crate::plant::{Integrator, PlantState};
use crate::rng::{stream, Stream};
use dualctl_core::math::{Pose, Wheels};
use dualctl_core::tracking::{pose_error, tracking_error};
use dualctl_core::{
    Controller, Measurement, ReferenceTrajectory, Robot, StepDiagnostics, StepInput,
};
use rand_distr::{Distribution, Normal};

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
            seed: 0,
            record: true,
        }
    }
}

/// One control instant of a run.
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
    /// Torque held on `[t_k, t_{k+1})`.
    pub torque: Wheels,
    /// Tracking error `e_k` (8).
    pub error: Pose,
    /// Controller diagnostics.
    pub diagnostics: StepDiagnostics,
}

/// The outcome of a run.
#[derive(Debug, Clone, PartialEq)]
pub struct SimResult {
    /// Per-step records (empty unless `record`).
    pub records: Vec<StepRecord>,
    /// `C(k_end) = Σ_{k=1}^{k_end} ‖p_{r,k} − p_k‖²` (up to divergence).
    pub cost: f64,
    /// Largest pose error norm over the run.
    pub max_pose_error: f64,
    /// Largest torque norm over the run (N m).
    pub max_torque: f64,
    /// Whether the plant state became non-finite or implausible.
    pub diverged: bool,
    /// Number of steps taken.
    pub steps: usize,
}

/// Runs `controller` on `robot` along `reference`.
///
/// At each instant `k = 0..k_end` the controller sees the true pose and the
/// wheel speeds with noise, the reference at `k` and `k + 1`, and the torque
/// applied over the previous period; the plant is then integrated over one
/// period with the torque held. The robot starts at rest at
/// `p_r(0) − initial_error`.
pub fn simulate<C: Controller + ?Sized>(
    robot: &Robot,
    controller: &mut C,
    reference: &dyn ReferenceTrajectory,
    cfg: &SimConfig,
) -> SimResult {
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
) -> SimResult {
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
) -> SimResult {
    let mut robot = *robot;
    let mut events = stream(cfg.seed, Stream::Events);
    let mut injector = FaultInjector::new(faults, cfg.period);
    let steps = (cfg.duration / cfg.period).round() as usize;
    let mut rng = stream(cfg.seed, Stream::Noise);
    let normal = Normal::new(0.0, cfg.noise_std.max(0.0)).expect("finite noise std");
    let r0 = reference.sample(0.0);
    let mut state = PlantState {
        pose: r0.pose - cfg.initial_error,
        nu: Wheels::zeros(),
    };
    state.pose[2] = dualctl_core::math::wrap_angle(state.pose[2]);
    let mut records = Vec::with_capacity(if cfg.record { steps + 1 } else { 0 });
    let mut cost = 0.0;
    let mut max_pose_error = 0.0f64;
    let mut max_torque = 0.0f64;
    let mut applied: Option<Wheels> = None;
    let mut previous_true_nu = state.nu;
    let mut diverged = false;
    let mut taken = 0;
    for k in 0..=steps {
        let t = k as f64 * cfg.period;
        let ref_now = reference.sample(t);
        let ref_next = reference.sample(t + cfg.period);
        let noise = Wheels::new(normal.sample(&mut rng), normal.sample(&mut rng));
        let (mut nu_meas, y) = match cfg.noise_mode {
            NoiseMode::WheelSpeeds => (state.nu + noise, None),
            NoiseMode::Output => (state.nu, Some(state.nu - previous_true_nu + noise)),
        };
        let mut reset_now = false;
        let t_ctrl = injector.sample(t, &mut nu_meas, &mut events, &mut |kind| match kind {
            FaultKind::Reset => reset_now = true,
            other => apply_to_robot(other, &mut robot),
        });
        if reset_now {
            on_reset(controller, &mut events);
        }
        let out = controller.step_at(
            t_ctrl,
            &StepInput {
                measurement: Measurement {
                    pose: state.pose,
                    nu: nu_meas,
                    y: if k == 0 { None } else { y },
                },
                reference_now: ref_now,
                reference_next: ref_next,
                applied_torque: applied,
            },
        );
        let perr = pose_error(&ref_now.pose, &state.pose).norm();
        if k >= 1 {
            cost += perr * perr;
        }
        max_pose_error = max_pose_error.max(perr);
        max_torque = max_torque.max(out.torque.norm());
        let record = StepRecord {
            t,
            pose: state.pose,
            nu: state.nu,
            nu_meas,
            reference: ref_now.pose,
            nu_command: out.nu_command,
            torque: out.torque,
            error: tracking_error(&ref_now.pose, &state.pose),
            diagnostics: out.diagnostics,
        };
        observe(&record, controller);
        if cfg.record {
            records.push(record);
        }
        taken = k + 1;
        if k == steps {
            break;
        }
        previous_true_nu = state.nu;
        state = cfg
            .integrator
            .advance(&robot, &state, &out.torque, cfg.period);
        applied = Some(out.torque);
        if !state.is_sane() {
            diverged = true;
            break;
        }
    }
    SimResult {
        records,
        cost,
        max_pose_error,
        max_torque,
        diverged,
        steps: taken,
    }
}
