//! Shared by the benchmarks and the `export_trace` example: record the
//! inputs of a closed-loop run, then replay them so that every timed
//! iteration is one genuine control step on a realistic state.
//!
//! A controller is deterministic, so a clone of its state before step `k`
//! fed the recorded inputs `k, k + 1, …` goes through exactly the states it
//! went through in the closed loop ([`Recording::replay_matches`] checks it
//! bit for bit).
#![allow(dead_code)]

use std::hint::black_box;
use std::time::{Duration, Instant};

use dualctl_core::math::{NetInput, ParamVec, Wheels};
use dualctl_core::{Controller, ParameterEstimator, StepInput, StepOutput};
use dualctl_sim::controllers::initial_estimate;
use dualctl_sim::rng::trial_seed;
use dualctl_sim::{simulate, PlantState, SimConfig, SimResult, Trajectory, TrialParams};

/// The setting every benchmark records its inputs in: trial 0 of the
/// default Monte Carlo study (seed 0), the demanding trajectory (40 s,
/// `T = 50 ms`, 801 control instants), wheel-speed noise `σ = 0.01`.
pub struct Scenario {
    /// The trial's robot.
    pub robot: dualctl_core::Robot,
    /// The trial seed (noise and `ẑ₀` streams).
    pub seed: u64,
    /// The reference.
    pub trajectory: Trajectory,
    /// Run settings.
    pub sim: SimConfig,
}

impl Scenario {
    /// Trial `index` of the study with master seed 0.
    pub fn trial(index: u64) -> Self {
        let seed = trial_seed(0, index);
        let params = TrialParams::draw(seed, &Default::default());
        let trajectory = Trajectory::builtin(dualctl_sim::TrajectoryKind::Demanding);
        let sim = SimConfig {
            seed,
            duration: dualctl_core::ReferenceTrajectory::duration(&trajectory),
            ..SimConfig::default()
        };
        Self {
            robot: params.robot().expect("valid trial robot"),
            seed,
            trajectory,
            sim,
        }
    }

    /// `ẑ₀` of the trial for `N` parameters.
    pub fn z0<const N: usize>(&self) -> ParamVec<N> {
        initial_estimate::<N>(self.seed, 0.025)
    }
}

/// The controller `kind` with the default settings, run on `scenario` and
/// recorded.
pub fn record_default(
    kind: dualctl_sim::ControllerKind,
    scenario: &Scenario,
) -> Recording<dualctl_sim::AnyController<5, 27>> {
    let settings = dualctl_sim::ControllerSettings::default();
    let controller = dualctl_sim::AnyController::<5, 27>::build(
        kind,
        &settings,
        &scenario.robot,
        scenario.z0::<27>(),
    )
    .expect("valid settings");
    record(controller, scenario)
}

/// Wraps a controller and records what it was fed and what it returned.
pub struct Recorder<'a, C> {
    /// The controller.
    pub inner: &'a mut C,
    /// Inputs, one per control instant.
    pub inputs: Vec<StepInput>,
    /// Outputs, one per control instant.
    pub outputs: Vec<StepOutput>,
}

impl<C: Controller> Controller for Recorder<'_, C> {
    fn step(&mut self, input: &StepInput) -> StepOutput {
        self.inputs.push(*input);
        let out = self.inner.step(input);
        self.outputs.push(out);
        out
    }

    fn reset(&mut self) {
        self.inner.reset();
    }
}

/// A closed-loop run and a snapshot of the controller to replay it from.
pub struct Recording<C> {
    /// The controller's state after step 0 (the first step, which has no
    /// estimator update): replaying `inputs[1..]` from it repeats steps 1, 2, ….
    pub start: C,
    /// The inputs of steps 0, 1, ….
    pub inputs: Vec<StepInput>,
    /// The outputs the controller produced for them in the closed loop.
    pub outputs: Vec<StepOutput>,
    /// The run (with per-step records).
    pub result: SimResult,
}

/// Runs `controller` in closed loop on `scenario` and records its inputs.
pub fn record<C: Controller + Clone>(controller: C, scenario: &Scenario) -> Recording<C> {
    let mut start = controller.clone();
    let mut live = controller;
    let mut rec = Recorder {
        inner: &mut live,
        inputs: Vec::new(),
        outputs: Vec::new(),
    };
    let result = simulate(
        &scenario.robot,
        &mut rec,
        &scenario.trajectory,
        &scenario.sim,
    )
    .expect("valid run settings");
    let (inputs, outputs) = (rec.inputs, rec.outputs);
    start.step(&inputs[0]);
    Recording {
        start,
        inputs,
        outputs,
        result,
    }
}

impl<C: Controller + Clone> Recording<C> {
    /// Whether replaying the inputs from the snapshot reproduces the recorded
    /// outputs bit for bit.
    pub fn replay_matches(&self) -> bool {
        let mut c = self.start.clone();
        self.inputs[1..]
            .iter()
            .zip(&self.outputs[1..])
            .all(|(i, o)| c.step(i) == *o)
    }

    /// A replayer with its own cursor (see [`Replay::run`]).
    pub fn replayer(&self) -> Replay<'_, C> {
        Replay {
            rec: self,
            live: self.start.clone(),
            next: 1,
        }
    }
}

/// Replays a [`Recording`] in a loop: step after step along the recorded
/// run, and back to the snapshot (untimed) at its end.
pub struct Replay<'a, C> {
    rec: &'a Recording<C>,
    live: C,
    next: usize,
}

impl<C: Controller + Clone> Replay<'_, C> {
    /// Times `iters` genuine steps (for `Bencher::iter_custom`); the cursor
    /// carries over between calls, so every step of the run gets timed.
    pub fn run(&mut self, iters: u64) -> Duration {
        let mut left = iters;
        let mut total = Duration::ZERO;
        while left > 0 {
            if self.next == self.rec.inputs.len() {
                self.live = self.rec.start.clone();
                self.next = 1;
            }
            let n = (self.rec.inputs.len() - self.next).min(left as usize);
            let inputs = &self.rec.inputs[self.next..self.next + n];
            let t = Instant::now();
            for input in inputs {
                black_box(self.live.step(black_box(input)));
            }
            total += t.elapsed();
            self.next += n;
            left -= n as u64;
        }
        total
    }
}

/// What the estimator of an adaptive controller consumed at step `k ≥ 1`
/// (derived from the recorded inputs exactly as `AdaptiveDynamics` does,
/// for wheel-speed noise, where `y_k = ν_k − ν_{k−1}`).
#[derive(Debug, Clone, Copy)]
pub struct EstimatorStep {
    /// `x_{k−1}`.
    pub x_prev: NetInput,
    /// `τ_{k−1}` as applied.
    pub tau_prev: Wheels,
    /// `y_k`.
    pub y: Wheels,
    /// `x_k`, where the law evaluates the moments.
    pub x: NetInput,
    /// `y_{d,k+1} = ν_{c,k+1} − ν_k`, the law's target.
    pub y_d: Wheels,
}

/// The estimator inputs of steps `1..` of a recorded run (`inputs` and
/// `outputs` of steps `0..`).
pub fn estimator_steps(inputs: &[StepInput], outputs: &[StepOutput]) -> Vec<EstimatorStep> {
    let x_of = |nu: &Wheels| NetInput::new(nu[0], nu[1], 1.0);
    inputs
        .windows(2)
        .zip(&outputs[1..])
        .map(|(w, out)| {
            let (prev, now) = (&w[0].measurement.nu, &w[1].measurement.nu);
            EstimatorStep {
                x_prev: x_of(prev),
                tau_prev: w[1].applied_torque.expect("simulate reports the torque"),
                y: now - prev,
                x: x_of(now),
                y_d: out.nu_command - now,
            }
        })
        .collect()
}

/// Replays the estimator alone along a run. `op` does the timed work of one
/// step; the estimator is reset (untimed) to `start` at the end of the run.
pub struct EstimatorReplay<E> {
    start: E,
    live: E,
    steps: Vec<EstimatorStep>,
    next: usize,
}

impl<E: Clone> EstimatorReplay<E> {
    /// A replay of `steps` from `start` (the estimator before step 1).
    pub fn new(start: E, steps: Vec<EstimatorStep>) -> Self {
        Self {
            live: start.clone(),
            start,
            steps,
            next: 0,
        }
    }

    /// Times `iters` calls of `op`, each on the next recorded step.
    pub fn run(&mut self, iters: u64, mut op: impl FnMut(&mut E, &EstimatorStep)) -> Duration {
        let mut left = iters;
        let mut total = Duration::ZERO;
        while left > 0 {
            if self.next == self.steps.len() {
                self.live = self.start.clone();
                self.next = 0;
            }
            let n = (self.steps.len() - self.next).min(left as usize);
            let t = Instant::now();
            for s in &self.steps[self.next..self.next + n] {
                op(&mut self.live, black_box(s));
            }
            total += t.elapsed();
            self.next += n;
            left -= n as u64;
        }
        total
    }

    /// The estimator after `k` updates (for benchmarks on a fixed state).
    pub fn state_after<const N: usize>(&self, k: usize) -> E
    where
        E: ParameterEstimator<N>,
    {
        let mut e = self.start.clone();
        for s in &self.steps[..k.min(self.steps.len())] {
            e.update(&s.x_prev, &s.tau_prev, &s.y);
        }
        e
    }
}

/// The recorded plant states and torques of a run, for `Integrator::advance`.
pub fn plant_steps(result: &SimResult) -> Vec<(PlantState, Wheels)> {
    result
        .records
        .iter()
        .map(|r| {
            (
                PlantState {
                    pose: r.pose,
                    nu: r.nu,
                },
                r.torque,
            )
        })
        .collect()
}
