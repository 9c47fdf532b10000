//! The dual law's probing, measured along its own run (issue 30).
//!
//! The dual laws (18) and (25) minimise the innovation cost (17) with
//! `Q₃ = −c Q₁`, `0 < c < 1`. Their torque splits, at the state the run is
//! in, into three parts:
//!
//! ```text
//! τ_dual = τ_HCE + (τ_CAU − τ_HCE) + (τ_dual − τ_CAU),
//! ```
//!
//! where `τ_CAU` is the torque the cautious law (`Q₃ = 0`) and `τ_HCE` the
//! torque the certainty-equivalence law (`Q₃ = −Q₁`) would emit from the
//! *same* estimate, covariance and measurement. `τ_CAU − τ_HCE` is the
//! **caution** (the covariance term `tr(Q₁ P_yy(τ))` pulling the torque
//! back where the prediction is uncertain) and `τ_dual − τ_CAU` the
//! **probing** (the `Q₃` term giving part of that caution back to excite
//! the plant and learn, Remark III.4).
//!
//! [`Probed`] wraps a dual controller and, before each of its steps,
//! clones it, gives the clones the cautious and the HCE law and steps them
//! on the same input; the clones are dropped and the wrapped controller
//! steps as it would alone, so a probed run is the unprobed run bit for
//! bit. The clones cost two extra steps and two copies of the controller
//! per instant: a diagnostic, never in a control loop (`dualctl probing`).

use crate::controllers::{AnyController, ControllerKind, ControllerSettings};
use crate::faults::Fault;
use crate::run::{simulate_with, SimResult};
use crate::trajectory::SampledReference;
use crate::trial::TrialSetup;
use dualctl_core::math::Wheels;
use dualctl_core::{Controller, DualLaw, Mode, RangeError, StepInput, StepOutput};

/// One control instant of a probed run: the torque the dual law emitted
/// and the two it would have emitted in the other modes from the same state.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ProbingSample {
    /// The controller's time of the step (s; the step's index for a
    /// controller stepped without a time, [`Controller::step`]).
    pub t: f64,
    /// `τ_dual`: the torque the wrapped controller emitted (N m).
    pub torque: Wheels,
    /// `τ_CAU`: the cautious law's torque from the same state (N m).
    pub cautious: Wheels,
    /// `τ_HCE`: the HCE law's torque from the same state (N m).
    pub hce: Wheels,
}

impl ProbingSample {
    /// `‖τ_dual − τ_CAU‖₂`: the probing part of the torque (N m).
    #[must_use]
    pub fn probing(&self) -> f64 {
        (self.torque - self.cautious).norm()
    }

    /// `‖τ_CAU − τ_HCE‖₂`: the caution part (N m).
    #[must_use]
    pub fn caution(&self) -> f64 {
        (self.cautious - self.hce).norm()
    }
}

/// A dual adaptive controller whose every step is recorded beside the
/// cautious and HCE laws' torques from the same state (see the module docs).
#[derive(Debug, Clone)]
pub struct Probed<const L: usize, const N: usize> {
    inner: AnyController<L, N>,
    cautious: DualLaw,
    hce: DualLaw,
    /// The samples so far, one per step.
    pub samples: Vec<ProbingSample>,
}

impl<const L: usize, const N: usize> Probed<L, N> {
    /// Wraps `inner`, an EKF or UT controller; the counterfactual laws keep
    /// its `Q₁` and `Q₂`. `None` for a controller with no dual law (NTNA,
    /// PTNA and the baselines).
    #[must_use]
    pub fn new(inner: AnyController<L, N>, capacity: usize) -> Option<Self> {
        let law = match &inner {
            AnyController::Ekf(c) => c.dynamic.law,
            AnyController::Ut(c) => c.dynamic.law,
            _ => return None,
        };
        // The weights were validated when `inner` was built; Q3 = 0 and
        // Q3 = -Q1 are always in range for them.
        let with = |mode| DualLaw::new(law.q1(), law.q2(), mode).ok();
        Some(Self {
            cautious: with(Mode::Cautious)?,
            hce: with(Mode::Hce)?,
            inner,
            samples: Vec::with_capacity(capacity),
        })
    }

    /// The wrapped controller.
    #[must_use]
    pub fn inner(&self) -> &AnyController<L, N> {
        &self.inner
    }

    /// The wrapped controller, mutable (a `reset` fault's estimate redraw).
    pub fn inner_mut(&mut self) -> &mut AnyController<L, N> {
        &mut self.inner
    }

    /// The torques of the cautious and HCE laws from the current state, each
    /// a clone of the controller with the other law stepped by `step`.
    fn counterfactuals(
        &self,
        step: &dyn Fn(&mut AnyController<L, N>) -> StepOutput,
    ) -> (Wheels, Wheels) {
        let other = |law: DualLaw| {
            let mut c = self.inner.clone();
            match &mut c {
                AnyController::Ekf(c) => c.dynamic.law = law,
                AnyController::Ut(c) => c.dynamic.law = law,
                // `new` admits only the two adaptive schemes.
                _ => unreachable!("a probed controller is EKF or UT"),
            }
            step(&mut c).torque
        };
        (other(self.cautious), other(self.hce))
    }

    fn record(&mut self, t: f64, out: &StepOutput, (cautious, hce): (Wheels, Wheels)) {
        self.samples.push(ProbingSample {
            t,
            torque: out.torque,
            cautious,
            hce,
        });
    }
}

impl<const L: usize, const N: usize> Controller for Probed<L, N> {
    fn step(&mut self, input: &StepInput) -> StepOutput {
        let other = self.counterfactuals(&|c| c.step(input));
        let out = self.inner.step(input);
        let t = self.samples.len() as f64;
        self.record(t, &out, other);
        out
    }

    fn step_at(&mut self, t: f64, input: &StepInput) -> StepOutput {
        let other = self.counterfactuals(&|c| c.step_at(t, input));
        let out = self.inner.step_at(t, input);
        self.record(t, &out, other);
        out
    }

    fn reset(&mut self) {
        self.inner.reset();
        self.samples.clear();
    }
}

/// Trial `index`'s run of `kind` (an adaptive kind, in its own mode, the
/// dual one in `settings`' `Q₃` ratio), probed: its outcome, identical to
/// the Monte Carlo's row, and one [`ProbingSample`] per instant.
///
/// # Errors
/// A setting the run refuses, or `kind` not adaptive (keyed `controller`).
pub fn probed_trial<const L: usize, const N: usize>(
    kind: ControllerKind,
    setup: &TrialSetup<N>,
    settings: &ControllerSettings,
    reference: &SampledReference,
    faults: &[Fault],
) -> Result<(SimResult, Vec<ProbingSample>), RangeError> {
    let c = AnyController::<L, N>::build(kind, settings, &setup.robot, setup.z0)?;
    let steps = crate::record::step_count(setup.sim.period, setup.sim.duration)? + 1;
    let mut probed = Probed::new(c, steps).ok_or(RangeError::new(
        "controller",
        f64::NAN,
        "an adaptive controller (EKF or UT)",
    ))?;
    let r = simulate_with(
        &setup.robot,
        &mut probed,
        reference,
        &setup.sim,
        faults,
        &mut |p: &mut Probed<L, N>, rng| {
            p.inner_mut().reset_to_prior(settings, rng);
        },
    )?;
    Ok((r, probed.samples))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::montecarlo::MonteCarlo;

    fn study() -> MonteCarlo {
        crate::montecarlo::test_study(3, 7, 4.0)
    }

    fn probed(kind: ControllerKind, index: u64) -> (SimResult, Vec<ProbingSample>) {
        let s = study();
        let setup =
            TrialSetup::<27>::new(s.seed, index, &s.ranges, &s.settings, &s.trajectory, &s.sim)
                .unwrap();
        let reference =
            SampledReference::new(&s.trajectory, setup.sim.period, setup.sim.duration).unwrap();
        probed_trial::<5, 27>(kind, &setup, &s.settings, &reference, &s.faults).unwrap()
    }

    /// The probe changes nothing: a probed run's cost is the Monte Carlo
    /// row's, bit for bit, and it has one sample per instant whose torque
    /// is the one applied.
    #[test]
    fn a_probed_run_is_the_monte_carlo_run() {
        let s = study();
        for index in 0..s.trials {
            let rows = s.run_trial(index).unwrap();
            for kind in [ControllerKind::EkfDua, ControllerKind::UtDua] {
                let (r, samples) = probed(kind, index);
                let row = rows.iter().find(|r| r.controller == kind).unwrap();
                assert_eq!(
                    r.cost.to_bits(),
                    row.cost.to_bits(),
                    "{kind:?} trial {index}"
                );
                assert_eq!(samples.len(), r.steps);
            }
        }
    }

    /// In its own mode a law's counterfactual is itself: a cautious run has
    /// no probing at any instant, and an HCE run's torque is its HCE
    /// counterfactual (its probing is then minus its caution).
    #[test]
    fn a_law_in_its_own_mode_has_no_counterfactual_gap() {
        for (cau, hce) in [
            (ControllerKind::EkfCau, ControllerKind::EkfHce),
            (ControllerKind::UtCau, ControllerKind::UtHce),
        ] {
            let (_, c) = probed(cau, 0);
            assert!(c.iter().all(|s| s.torque == s.cautious), "{cau:?}");
            assert!(c.iter().any(|s| s.caution() > 0.0), "{cau:?} is cautious");
            let (_, h) = probed(hce, 0);
            assert!(h.iter().all(|s| s.torque == s.hce), "{hce:?}");
            assert!(h.iter().all(|s| s.probing() == s.caution()), "{hce:?}");
        }
    }

    /// The counterfactual is the other law from the same state: at the
    /// first instant the dual and the cautious runs are in the same state,
    /// so the dual run's cautious torque is the cautious run's first torque
    /// (and its HCE torque the HCE run's); later the states part (the dual
    /// law probes) and the dual law's probing is not zero.
    #[test]
    fn the_counterfactual_is_the_other_law_at_the_same_state() {
        for (dua, cau, hce) in [
            (
                ControllerKind::EkfDua,
                ControllerKind::EkfCau,
                ControllerKind::EkfHce,
            ),
            (
                ControllerKind::UtDua,
                ControllerKind::UtCau,
                ControllerKind::UtHce,
            ),
        ] {
            let (_, d) = probed(dua, 1);
            let (_, c) = probed(cau, 1);
            let (_, h) = probed(hce, 1);
            assert_eq!(d[0].cautious, c[0].torque, "{dua:?}");
            assert_eq!(d[0].hce, h[0].torque, "{dua:?}");
            assert!(d.iter().filter(|s| s.probing() > 1e-9).count() > d.len() / 2);
            // Q3 = -0.8 Q1 gives back part of the caution, not more than it
            // on the whole run.
            let (p, k): (f64, f64) = d
                .iter()
                .fold((0.0, 0.0), |(p, k), s| (p + s.probing(), k + s.caution()));
            assert!(p > 0.0 && p < k, "{dua:?}: probing {p}, caution {k}");
        }
    }

    /// Stepped without a time ([`Controller::step`]), a probed controller
    /// is the plain one too, and its samples are indexed by step.
    #[test]
    fn a_probed_controller_stepped_without_a_time_is_the_plain_one() {
        use dualctl_core::{Measurement, ReferenceTrajectory};
        let s = study();
        let setup = TrialSetup::<27>::new(s.seed, 2, &s.ranges, &s.settings, &s.trajectory, &s.sim)
            .unwrap();
        let build = || {
            AnyController::<5, 27>::build(
                ControllerKind::UtDua,
                &s.settings,
                &setup.robot,
                setup.z0,
            )
            .unwrap()
        };
        let mut plain = build();
        let mut probed = Probed::new(build(), 40).unwrap();
        for k in 0..40 {
            let t = k as f64 * 0.05;
            let (now, next) = (s.trajectory.sample(t), s.trajectory.sample(t + 0.05));
            let input = StepInput {
                measurement: Measurement {
                    pose: now.pose,
                    nu: Wheels::new(0.1 * k as f64, 0.09 * k as f64),
                    y: None,
                },
                reference_now: now,
                reference_next: next,
                applied_torque: None,
            };
            assert_eq!(probed.step(&input), plain.step(&input), "step {k}");
        }
        assert_eq!(probed.samples.len(), 40);
        assert_eq!(probed.samples[39].t, 39.0);
        assert!(probed.samples.iter().any(|s| s.probing() > 0.0));
    }

    /// Only the adaptive kinds have a dual law to probe.
    #[test]
    fn a_controller_without_a_dual_law_is_refused() {
        let s = study();
        let setup = TrialSetup::<27>::new(s.seed, 0, &s.ranges, &s.settings, &s.trajectory, &s.sim)
            .unwrap();
        let reference =
            SampledReference::new(&s.trajectory, setup.sim.period, setup.sim.duration).unwrap();
        let e = probed_trial::<5, 27>(ControllerKind::Ntna, &setup, &s.settings, &reference, &[])
            .unwrap_err();
        assert_eq!(e.key, "controller");
    }
}
