//! The one closed-loop driver: a [`Plant`] (the ideal model (1)+(5) or the
//! realistic Neurobot plant), a [`Controller`], a reference and the seeded
//! measurement noise and faults, advanced one control instant at a time by
//! [`Session::step`].
//!
//! # One control instant `k` (`t_k = kT`)
//! 1. the reference at `t_k` and `t_{k+1}`;
//! 2. the plant's measurement of the wheel speeds (with its noise, drawn
//!    from the run's [`Stream::Noise`]);
//! 3. injected faults: sensor faults corrupt the reading, timing faults move
//!    the timestamp, plant faults change the plant's robot;
//! 4. the caller's hook (e.g. an estimator reset), told whether a `reset`
//!    fault fires now, with the run's [`Stream::Events`];
//! 5. the controller's step ([`Controller::step_at`]) with the true pose, the
//!    reading and the torque the plant reported for the last period;
//! 6. the plant advanced over `[t_k, t_{k+1})` with the torque held;
//! 7. the record of instant `k` ([`StepRecord`]).
//!
//! The run has `k_end + 1 = round(duration / T) + 1` instants. It stops
//! early, *diverged*, when the plant state leaves the plausible set
//! ([`PlantState::is_sane`]) within the horizon (the advance after the
//! last instant reaches beyond `t_end` and is not judged), or when the
//! cost would become non-finite (a NaN or infinite pose error, or a sum
//! that overflows): then at that instant `t_k`, the cost's partial sum
//! being the finite sum before it. The cost is
//! `C(k_end) = Σ_{k=1}^{k_end} ‖p_{r,k} − p_k‖²` (heading wrapped), and
//! `+∞` for a run that diverged (its partial sum is kept apart): a run's
//! cost is never NaN, and `+∞` only for a diverged run.

use crate::faults::{apply_to_robot, Fault, FaultInjector, FaultKind};
use crate::plant::{Integrator, PlantState};
use crate::realistic::{RealisticPlant, RealisticState};
pub use crate::record::{step_count, MAX_STEPS};
use crate::record::{NoiseMode, SimResult, StepRecord};
use crate::rng::{stream, Stream};
use dualctl_core::math::{wrap_angle, Pose, Wheels};
use dualctl_core::tracking::{pose_error, tracking_error};
use dualctl_core::{
    Controller, Measurement, RangeError, ReferenceTrajectory, Robot, StepInput, StepOutput,
};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};

crate::named_enum! {
    /// What the controller is told about the torque applied over the last period
    /// (`StepInput::applied_torque`).
    #[derive(Default)]
    pub enum AppliedTorqueReport ("applied-torque report") {
        /// The mean torque actually delivered at the wheels over the period,
        /// `(1/T) ∫ τ_a dt` (default). The estimator's model (13)/(6),
        /// `ν_k − ν_{k−1} = f + G τ_{k−1}`, integrates the torque over the
        /// period, so the mean delivered torque — saturation, back-EMF limit and
        /// inner-loop lag included — is the value that makes it right; Neurobot
        /// measures the motor currents at 10 kHz, so it is observable.
        #[default]
        MeanDelivered = "mean",
        /// The saturated command fed to the inner loop (period mean), i.e. the
        /// lag is ignored.
        SaturatedCommand = "command",
        /// Nothing: the controller assumes its own request was applied.
        Omitted = "none",
    }
}

/// What the plant did with the torque over one period.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Delivered {
    /// The controller's request (N m).
    pub requested: Wheels,
    /// The mean saturated command fed to the drive (N m; the request for an
    /// ideal plant).
    pub command: Wheels,
    /// The mean torque delivered at the wheels (N m).
    pub applied: Wheels,
    /// Whether the plant clipped the request during the period.
    pub saturated: bool,
}

/// A plant the closed loop can drive.
pub trait Plant {
    /// Its state at a control instant.
    type State: Copy;
    /// The robot at `pose` with wheel speeds `nu` (no torque yet).
    fn initial_state(&self, pose: Pose, nu: Wheels) -> Self::State;
    /// The pose and the true wheel speeds.
    fn kinematic_state(state: &Self::State) -> PlantState;
    /// The reading of the wheel speeds at this instant and, where the noise
    /// enters the output (13), `y_k` itself; `previous_nu` are the true
    /// wheel speeds of the last instant. Noise is drawn from `noise`.
    fn measure(
        &self,
        state: &Self::State,
        previous_nu: &Wheels,
        noise: &mut ChaCha8Rng,
    ) -> (Wheels, Option<Wheels>);
    /// Advances the plant over one period with `torque` held.
    fn advance(&self, state: &mut Self::State, torque: &Wheels) -> Delivered;
    /// [`advance`](Self::advance) of `M` plants over the same period, for
    /// runs in lockstep ([`Session::run_lockstep`]): each result must be
    /// bit-identical to that plant's own `advance`. The default advances
    /// one after the other.
    fn advance_lanes<const M: usize>(
        lanes: [(&Self, &mut Self::State, &Wheels); M],
    ) -> [Delivered; M]
    where
        Self: Sized,
    {
        lanes.map(|(plant, state, torque)| plant.advance(state, torque))
    }
    /// What the controller is told about the torque of the last period.
    fn report(&self, delivered: &Delivered) -> Option<Wheels>;
    /// The simulated robot.
    fn robot(&self) -> &Robot;
    /// The simulated robot, for plant faults.
    fn robot_mut(&mut self) -> &mut Robot;
    /// Whether the state is finite and plausible (the run has not diverged).
    fn is_sane(&self, state: &Self::State) -> bool;
}

/// `with_divergence_speed`, the builder of a plant's `divergence_speed`
/// field (the same for every plant of this module).
macro_rules! with_divergence_speed {
    () => {
        /// The same plant with divergence declared beyond `speed` rad/s
        /// (default [`MAX_WHEEL_SPEED`](crate::plant::MAX_WHEEL_SPEED)).
        pub fn with_divergence_speed(self, speed: f64) -> Result<Self, RangeError> {
            Ok(Self {
                divergence_speed: divergence_speed(speed)?,
                ..self
            })
        }
    };
}

/// Checks a divergence threshold (rad/s).
fn divergence_speed(v: f64) -> Result<f64, RangeError> {
    if v > 0.0 && !v.is_nan() {
        Ok(v)
    } else {
        Err(RangeError::keyed(
            "divergence_speed",
            "ν_max",
            v,
            "> 0 rad/s",
        ))
    }
}

/// The ideal plant: the continuous-time model (1)+(5) integrated with the
/// torque held, and white measurement noise placed by a [`NoiseMode`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IdealPlant {
    /// The simulated robot.
    pub robot: Robot,
    /// The integrator.
    pub integrator: Integrator,
    /// The control period `T` (s).
    pub period: f64,
    noise: Normal<f64>,
    noise_mode: NoiseMode,
    divergence_speed: f64,
}

impl IdealPlant {
    /// The plant of `robot` with period `period` and measurement noise
    /// `N(0, noise_std²)` entering as `noise_mode` says.
    pub fn new(
        robot: Robot,
        integrator: Integrator,
        period: f64,
        noise_std: f64,
        noise_mode: NoiseMode,
    ) -> Result<Self, RangeError> {
        let noise = Normal::new(0.0, noise_std)
            .ok()
            .filter(|_| noise_std >= 0.0 && noise_std.is_finite())
            .ok_or(RangeError::keyed("noise_std", "σ", noise_std, ">= 0 rad/s"))?;
        Ok(Self {
            robot,
            integrator,
            period,
            noise,
            noise_mode,
            divergence_speed: crate::plant::MAX_WHEEL_SPEED,
        })
    }

    with_divergence_speed!();
}

/// What an ideal plant does with `torque`: applies it as requested.
fn ideal_delivered(torque: &Wheels) -> Delivered {
    Delivered {
        requested: *torque,
        command: *torque,
        applied: *torque,
        saturated: false,
    }
}

impl Plant for IdealPlant {
    type State = PlantState;

    fn initial_state(&self, pose: Pose, nu: Wheels) -> PlantState {
        let mut state = PlantState { pose, nu };
        state.pose[2] = wrap_angle(state.pose[2]);
        state
    }

    fn kinematic_state(state: &PlantState) -> PlantState {
        *state
    }

    fn measure(
        &self,
        state: &PlantState,
        previous_nu: &Wheels,
        noise: &mut ChaCha8Rng,
    ) -> (Wheels, Option<Wheels>) {
        // Two draws at every instant, whatever the mode, so that runs that
        // differ only in the mode share the noise sequence.
        let n = Wheels::new(self.noise.sample(noise), self.noise.sample(noise));
        match self.noise_mode {
            NoiseMode::WheelSpeeds => (state.nu + n, None),
            NoiseMode::Output => (state.nu, Some(state.nu - previous_nu + n)),
        }
    }

    fn advance(&self, state: &mut PlantState, torque: &Wheels) -> Delivered {
        *state = self
            .integrator
            .advance(&self.robot, state, torque, self.period);
        ideal_delivered(torque)
    }

    /// The plants in one loop ([`Integrator::advance_lanes`]) when they
    /// share the integrator and the period; one after the other otherwise.
    fn advance_lanes<const M: usize>(
        lanes: [(&Self, &mut PlantState, &Wheels); M],
    ) -> [Delivered; M] {
        let Some(first) = lanes
            .first()
            .map(|l| (l.0.integrator, l.0.period.to_bits()))
        else {
            return lanes.map(|(p, s, t)| p.advance(s, t));
        };
        if lanes
            .iter()
            .any(|l| (l.0.integrator, l.0.period.to_bits()) != first)
        {
            return lanes.map(|(p, s, t)| p.advance(s, t));
        }
        let next: [PlantState; M] = first.0.advance_lanes(
            core::array::from_fn(|l| (&lanes[l].0.robot, &*lanes[l].1, lanes[l].2)),
            lanes[0].0.period,
        );
        let delivered = core::array::from_fn(|l| ideal_delivered(lanes[l].2));
        for (lane, next) in lanes.into_iter().zip(next) {
            *lane.1 = next;
        }
        delivered
    }

    fn report(&self, delivered: &Delivered) -> Option<Wheels> {
        Some(delivered.applied)
    }

    fn robot(&self) -> &Robot {
        &self.robot
    }

    fn robot_mut(&mut self) -> &mut Robot {
        &mut self.robot
    }

    fn is_sane(&self, state: &PlantState) -> bool {
        state.is_sane_below(self.divergence_speed)
    }
}

/// The realistic Neurobot plant of Section IV-B in the loop: its encoder
/// readings (plus optional white noise) and what the controller is told
/// about the delivered torque.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RealisticLoop {
    /// The plant.
    pub plant: RealisticPlant,
    /// What the controller is told about the applied torque.
    pub report: AppliedTorqueReport,
    noise: Option<Normal<f64>>,
    divergence_speed: f64,
}

impl RealisticLoop {
    /// The plant in the loop, with white noise `N(0, speed_noise_std²)` on
    /// each reading (none for 0).
    pub fn new(
        plant: RealisticPlant,
        report: AppliedTorqueReport,
        speed_noise_std: f64,
    ) -> Result<Self, RangeError> {
        if !(speed_noise_std >= 0.0 && speed_noise_std.is_finite()) {
            return Err(RangeError::keyed(
                "speed_noise_std",
                "σ",
                speed_noise_std,
                ">= 0 rad/s",
            ));
        }
        Ok(Self {
            plant,
            report,
            noise: (speed_noise_std > 0.0)
                .then(|| Normal::new(0.0, speed_noise_std).ok())
                .flatten(),
            divergence_speed: crate::plant::MAX_WHEEL_SPEED,
        })
    }

    with_divergence_speed!();
}

impl Plant for RealisticLoop {
    type State = RealisticState;

    fn initial_state(&self, pose: Pose, nu: Wheels) -> RealisticState {
        RealisticState {
            nu,
            ..self.plant.initial_state(pose)
        }
    }

    fn kinematic_state(state: &RealisticState) -> PlantState {
        state.plant_state()
    }

    fn measure(
        &self,
        state: &RealisticState,
        _previous_nu: &Wheels,
        noise: &mut ChaCha8Rng,
    ) -> (Wheels, Option<Wheels>) {
        let mut nu = self.plant.measure(state);
        if let Some(n) = &self.noise {
            nu += Wheels::new(n.sample(noise), n.sample(noise));
        }
        (nu, None)
    }

    fn advance(&self, state: &mut RealisticState, torque: &Wheels) -> Delivered {
        let t = self.plant.advance(state, torque);
        Delivered {
            requested: t.requested,
            command: t.command,
            applied: t.applied,
            saturated: t.saturated,
        }
    }

    fn report(&self, d: &Delivered) -> Option<Wheels> {
        match self.report {
            AppliedTorqueReport::MeanDelivered => Some(d.applied),
            AppliedTorqueReport::SaturatedCommand => Some(d.command),
            AppliedTorqueReport::Omitted => None,
        }
    }

    fn robot(&self) -> &Robot {
        self.plant.true_robot()
    }

    fn robot_mut(&mut self) -> &mut Robot {
        self.plant.true_robot_mut()
    }

    fn is_sane(&self, state: &RealisticState) -> bool {
        state.is_sane_below(self.divergence_speed)
    }
}

/// What a [`Session::step_with`] hook sees just before the control step.
pub struct Hook<'h, C: ?Sized> {
    /// The instant `k`.
    pub k: usize,
    /// The controller, before its step at `k`.
    pub controller: &'h mut C,
    /// Whether a `reset` fault fires at this instant.
    pub reset_fault: bool,
    /// The run's events stream (e.g. for a redrawn estimate).
    pub events: &'h mut ChaCha8Rng,
}

/// What the control half of an instant ([`Session::control`]) hands to
/// the plant and to its second half ([`Session::complete`]).
#[derive(Clone, Copy)]
struct Controlled {
    t: f64,
    now: PlantState,
    nu_meas: Wheels,
    reference: Pose,
    out: StepOutput,
    perr: f64,
    cost_lost: bool,
}

/// A closed-loop run in progress.
pub struct Session<'a, P: Plant, C: Controller + ?Sized> {
    plant: P,
    controller: &'a mut C,
    reference: &'a dyn ReferenceTrajectory,
    injector: FaultInjector<'a>,
    period: f64,
    steps: usize,
    k: usize,
    state: P::State,
    previous_nu: Wheels,
    applied: Option<Wheels>,
    noise: ChaCha8Rng,
    events: ChaCha8Rng,
    cost: f64,
    max_pose_error: f64,
    max_torque: f64,
    diverged: bool,
    diverged_at: Option<f64>,
    finished: bool,
}

impl<'a, P: Plant, C: Controller + ?Sized> Session<'a, P, C> {
    /// A run of `controller` on `plant` along `reference` for `duration`
    /// seconds at period `period`, the robot at rest at
    /// `p_r(0) − initial_error`, noise and events from `seed`'s streams.
    ///
    /// # Errors
    /// A bad period or duration ([`step_count`]), or a fault schedule that
    /// cannot run ([`check_schedule`](crate::faults::check_schedule): a
    /// fault at or after the end, a payload removal the robot cannot
    /// take), keyed `faults`.
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        plant: P,
        controller: &'a mut C,
        reference: &'a dyn ReferenceTrajectory,
        period: f64,
        duration: f64,
        initial_error: Pose,
        seed: u64,
        faults: &'a [Fault],
    ) -> Result<Self, RangeError> {
        let steps = step_count(period, duration)?;
        crate::faults::check_schedule(faults, plant.robot(), duration).map_err(|e| *e.config)?;
        let r0 = reference.sample(0.0);
        let state = plant.initial_state(r0.pose - initial_error, Wheels::zeros());
        let previous_nu = P::kinematic_state(&state).nu;
        Ok(Self {
            injector: FaultInjector::new(faults, period),
            events: stream(seed, Stream::Events),
            noise: stream(seed, Stream::Noise),
            plant,
            controller,
            reference,
            period,
            steps,
            k: 0,
            state,
            previous_nu,
            applied: None,
            cost: 0.0,
            max_pose_error: 0.0,
            max_torque: 0.0,
            diverged: false,
            diverged_at: None,
            finished: false,
        })
    }

    /// The same run starting with the wheel speeds of `initial` (at rest,
    /// or the reference's at `t = 0`). Only before the first step.
    #[must_use]
    pub fn with_initial_speed(mut self, initial: crate::record::InitialSpeed) -> Self {
        if self.k == 0 && initial == crate::record::InitialSpeed::Reference {
            let r0 = self.reference.sample(0.0);
            let nu = self.plant.robot().params.wheel_speeds(r0.v, r0.omega);
            let pose = P::kinematic_state(&self.state).pose;
            self.state = self.plant.initial_state(pose, nu);
            self.previous_nu = nu;
        }
        self
    }

    /// `k_end`: the run has `k_end + 1` control instants.
    #[must_use]
    pub fn steps(&self) -> usize {
        self.steps
    }

    /// The controller.
    pub fn controller(&mut self) -> &mut C {
        self.controller
    }

    /// The plant.
    pub fn plant(&self) -> &P {
        &self.plant
    }

    /// The plant's current state.
    pub fn state(&self) -> &P::State {
        &self.state
    }

    /// One control instant (see the module docs); `None` once the run is
    /// over.
    pub fn step(&mut self) -> Option<StepRecord> {
        self.step_with(&mut |_| {})
    }

    /// [`step`](Self::step) calling `hook` just before the control step.
    pub fn step_with(&mut self, hook: &mut dyn FnMut(Hook<'_, C>)) -> Option<StepRecord> {
        let c = self.control(hook)?;
        let delivered = self.plant.advance(&mut self.state, &c.out.torque);
        let record = self.record(&c, &delivered);
        self.complete(&c, &delivered);
        Some(record)
    }

    /// The first half of a control instant: the measurement, the faults,
    /// `hook`, the control step and the cost; `None` once the run is over.
    /// The plant is then advanced with the step's torque and the instant
    /// finished by [`complete`](Self::complete).
    fn control(&mut self, hook: &mut dyn FnMut(Hook<'_, C>)) -> Option<Controlled> {
        if self.finished {
            return None;
        }
        let k = self.k;
        let t = k as f64 * self.period;
        let ref_now = self.reference.sample(t);
        let ref_next = self.reference.sample(t + self.period);
        let (mut nu_meas, y) = self
            .plant
            .measure(&self.state, &self.previous_nu, &mut self.noise);
        let mut reset_fault = false;
        let plant = &mut self.plant;
        let t_ctrl =
            self.injector
                .sample(t, &mut nu_meas, &mut self.events, &mut |kind| match kind {
                    FaultKind::Reset => reset_fault = true,
                    other => apply_to_robot(other, plant.robot_mut()),
                });
        hook(Hook {
            k,
            controller: self.controller,
            reset_fault,
            events: &mut self.events,
        });
        let now = P::kinematic_state(&self.state);
        let out = self.controller.step_at(
            t_ctrl,
            &StepInput {
                measurement: Measurement {
                    pose: now.pose,
                    nu: nu_meas,
                    y: if k == 0 { None } else { y },
                },
                reference_now: ref_now,
                reference_next: ref_next,
                applied_torque: self.applied,
            },
        );
        let perr = pose_error(&ref_now.pose, &now.pose).norm();
        // A cost that would become NaN or infinite ends the run as
        // diverged at this instant, the finite sum so far kept.
        let mut cost_lost = false;
        if k >= 1 {
            let cost = self.cost + perr * perr;
            if cost.is_finite() {
                self.cost = cost;
            } else {
                cost_lost = true;
            }
        }
        self.max_pose_error = self.max_pose_error.max(perr);
        self.max_torque = self.max_torque.max(out.torque.norm());
        self.previous_nu = now.nu;
        Some(Controlled {
            t,
            now,
            nu_meas,
            reference: ref_now.pose,
            out,
            perr,
            cost_lost,
        })
    }

    /// The record of an instant: what [`control`](Self::control) saw and
    /// did (`c`) and what the plant did with the torque (`delivered`).
    fn record(&self, c: &Controlled, delivered: &Delivered) -> StepRecord {
        StepRecord {
            t: c.t,
            pose: c.now.pose,
            nu: c.now.nu,
            nu_meas: c.nu_meas,
            reference: c.reference,
            nu_command: c.out.nu_command,
            torque: delivered.applied,
            torque_requested: delivered.requested,
            torque_command: delivered.command,
            plant_saturated: delivered.saturated,
            error: tracking_error(&c.reference, &c.now.pose),
            pose_error: c.perr,
            diagnostics: c.out.diagnostics,
        }
    }

    /// The second half of a control instant, once the plant has been
    /// advanced with `c`'s torque and did `delivered`: the report of the
    /// torque and the end of the run ([`record`](Self::record) is the
    /// instant's record, for the runs that keep or observe it).
    fn complete(&mut self, c: &Controlled, delivered: &Delivered) {
        let (t, cost_lost) = (c.t, c.cost_lost);
        self.applied = self.plant.report(delivered);
        if cost_lost {
            self.diverged = true;
            self.diverged_at = Some(t);
            self.finished = true;
        } else if self.k == self.steps {
            self.finished = true;
        } else if !self.plant.is_sane(&self.state) {
            self.diverged = true;
            self.diverged_at = Some(t + self.period);
            self.finished = true;
        }
        self.k += 1;
    }

    /// Runs to the end, keeping the records if `record`, calling `hook`
    /// before each control step and `observe` after each instant.
    pub fn run(
        self,
        record: bool,
        hook: &mut dyn FnMut(Hook<'_, C>),
        observe: &mut dyn FnMut(&StepRecord, &C),
    ) -> SimResult {
        let run = self.run_until(record, hook, &mut |r, c| {
            observe(r, c);
            true
        });
        run.unwrap_or_else(|partial| partial)
    }

    /// [`run`](Self::run) while `observe` returns `true`: `Ok` with the
    /// whole run, or `Err` with the outcome so far when `observe` returned
    /// `false` before the end (a front-end's interrupt).
    pub fn run_until(
        mut self,
        record: bool,
        hook: &mut dyn FnMut(Hook<'_, C>),
        observe: &mut dyn FnMut(&StepRecord, &C) -> bool,
    ) -> Result<SimResult, SimResult> {
        let mut records = Vec::with_capacity(if record { self.steps + 1 } else { 0 });
        while let Some(r) = self.step_with(hook) {
            let go_on = observe(&r, self.controller);
            if record {
                records.push(r);
            }
            if !go_on && !self.finished {
                return Err(self.finish(records));
            }
        }
        Ok(self.finish(records))
    }

    /// `M` runs to their ends in lockstep, without records: at each
    /// instant the control half of each (`hook` called just before its
    /// control step, with its controller and events stream), then the
    /// plants advanced together ([`Plant::advance_lanes`]), then the rest of
    /// each instant. Each run computes exactly what [`run`](Self::run)
    /// computes for it alone (the runs share nothing but what they only
    /// read, the reference); once a run is over the others go on, each
    /// plant then advanced alone. For runs of the ideal plant, stepping
    /// them together lets the plants' RK4 chains run side by side.
    pub fn run_lockstep<const M: usize>(
        sessions: [Self; M],
        hook: &mut dyn FnMut(Hook<'_, C>),
    ) -> [SimResult; M] {
        let mut sessions = sessions;
        loop {
            let controlled: [Option<Controlled>; M] =
                core::array::from_fn(|l| sessions[l].control(hook));
            if controlled.iter().all(Option::is_some) {
                let torques: [&Wheels; M] = core::array::from_fn(|l| {
                    &controlled[l].as_ref().expect("all active").out.torque
                });
                let mut l = 0;
                let delivered = P::advance_lanes(sessions.each_mut().map(|s| {
                    let lane = (&s.plant, &mut s.state, torques[l]);
                    l += 1;
                    lane
                }));
                for ((s, c), d) in sessions.iter_mut().zip(&controlled).zip(&delivered) {
                    s.complete(c.as_ref().expect("all active"), d);
                }
            } else if controlled.iter().any(Option::is_some) {
                for (s, c) in sessions.iter_mut().zip(&controlled) {
                    if let Some(c) = c {
                        let d = s.plant.advance(&mut s.state, &c.out.torque);
                        s.complete(c, &d);
                    }
                }
            } else {
                break;
            }
        }
        sessions.map(|s| s.finish(Vec::new()))
    }

    /// The outcome so far, with `records`.
    #[must_use]
    pub fn finish(self, records: Vec<StepRecord>) -> SimResult {
        SimResult {
            records,
            cost: if self.diverged {
                f64::INFINITY
            } else {
                self.cost
            },
            partial_cost: self.cost,
            diverged_at: self.diverged_at,
            max_pose_error: self.max_pose_error,
            max_torque: self.max_torque,
            diverged: self.diverged,
            steps: self.k,
        }
    }
}
