//! The cost of a protection setting with no fault (issue 13, item 15): the
//! runs of one adaptive controller under a [`SafetyConfig`] on the Monte
//! Carlo trials of Section IV-A (random load and friction, one noise
//! sequence and one `ẑ₀` per trial, the demanding trajectory,
//! [`TrialSetup`]), with the gate's tallies. The example
//! `robust_overhead` prints it for `paper` against `robust`; the test
//! `robust_costs_at_most_the_paper_setting_with_no_fault` asserts it.

use crate::controllers::{AnyController, ControllerKind, ControllerSettings};
use crate::run::{simulate_observed, SimConfig};
use crate::trajectory::{Trajectory, TrajectoryKind};
use crate::trial::{TrialRanges, TrialSetup};
use dualctl_core::{RangeError, SafetyConfig, UpdateStatus};

/// One controller's fault-free runs under one protection setting.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct SafetyTally {
    /// The cost of each trial, in trial order (`+∞` for a diverged run).
    pub costs: Vec<f64>,
    /// Samples with the gate armed.
    pub armed: u64,
    /// Of those, rejected by the gate.
    pub gated: u64,
    /// Of those, learned from with a clipped innovation.
    pub clipped: u64,
    /// Diverged runs.
    pub diverged: u64,
    /// Steps with a suspect gain estimate.
    pub gain_suspect: u64,
}

impl SafetyTally {
    /// The median cost.
    #[must_use]
    pub fn median_cost(&self) -> f64 {
        let mut v = self.costs.clone();
        v.sort_by(f64::total_cmp);
        let n = v.len();
        match n {
            0 => f64::NAN,
            _ if n % 2 == 1 => v[n / 2],
            _ => 0.5 * (v[n / 2 - 1] + v[n / 2]),
        }
    }

    /// Rejected samples per gate-armed sample.
    #[must_use]
    pub fn rejected_rate(&self) -> f64 {
        self.gated as f64 / self.armed.max(1) as f64
    }

    /// Clipped updates per gate-armed sample.
    #[must_use]
    pub fn clipped_rate(&self) -> f64 {
        self.clipped as f64 / self.armed.max(1) as f64
    }
}

/// Runs `kind` (an adaptive controller, `L = 5`) under `safety` on trials
/// `0..trials` of master seed `seed`, with no fault.
pub fn safety_tally(
    kind: ControllerKind,
    safety: SafetyConfig,
    seed: u64,
    trials: u64,
) -> Result<SafetyTally, RangeError> {
    let settings = ControllerSettings {
        safety,
        ..ControllerSettings::default()
    };
    let traj = Trajectory::builtin(TrajectoryKind::Demanding);
    let mut t = SafetyTally::default();
    for i in 0..trials {
        let setup = TrialSetup::<27>::new(
            seed,
            i,
            &TrialRanges::default(),
            &settings,
            &traj,
            &SimConfig::default(),
        )?;
        let mut c = AnyController::<5, 27>::build(kind, &settings, &setup.robot, setup.z0)?;
        let (mut gated, mut armed, mut clipped) = (0, 0, 0);
        let r = simulate_observed(
            &setup.robot,
            &mut c,
            &traj,
            &setup.sim,
            &[],
            &mut |_, _| {},
            &mut |rec, _| {
                let d = &rec.diagnostics;
                if d.nis_gate.is_some() {
                    armed += 1;
                    gated += u64::from(d.update == UpdateStatus::SkippedGated);
                    clipped += u64::from(d.update == UpdateStatus::Clipped);
                }
            },
        )?;
        t.costs.push(r.cost);
        t.gated += gated;
        t.clipped += clipped;
        t.armed += armed;
        t.diverged += u64::from(r.diverged);
        t.gain_suspect += c.counters().gain_suspect;
    }
    Ok(t)
}
