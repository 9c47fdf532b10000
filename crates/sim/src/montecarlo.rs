//! The Monte Carlo comparison of Section IV-A2: `n` trials, each a random
//! robot (load and friction, [`TrialParams`]), one noise sequence and one
//! initial estimate `ẑ₀`, on which all eight controllers run (common random
//! numbers), with zero initial tracking error.
//!
//! Trial `i` of a study with master seed `S` uses the seed
//! [`trial_seed(S, i)`](crate::rng::trial_seed) for everything it draws, so a
//! trial's result does not depend on which thread ran it, in which order, or
//! whether the study was interrupted and resumed: results are bit-identical
//! for any thread count.
//!
//! A study may inject [`Fault`]s: the same schedule in every trial and for
//! every controller, so the comparison keeps its common random numbers (the
//! noise is drawn as without faults, see [`simulate_with`]; a `reset` fault
//! redraws `ẑ` from the prior with the trial's events stream).
//!
//! This module only computes (no file I/O): the journal that makes a study
//! resumable, `costs.csv` and the analysis live in `dualctl-study`.

use crate::controllers::{AnyController, ControllerKind, ControllerSettings};
use crate::custom::{ControllerId, CustomControllers, TrialContext};
use crate::faults::{Fault, FaultKind, FaultScheduleError};
use crate::run::{simulate_lockstep_with, simulate_with, SimConfig};
use crate::trajectory::{SampledReference, Trajectory};
use crate::trial::{TrialParams, TrialRanges, TrialSetup};

/// How many of a trial's runs step in lockstep (see
/// [`simulate_lockstep_with`]). Two: the plant's RK4 chain is then no
/// longer what it waits on, and four measured no faster than two
/// (`crates/bench/montecarlo.sh` with `OTHER=` the other build).
const LOCKSTEP: usize = 2;

/// The header of `costs.csv`.
pub const COSTS_HEADER: &str =
    "trial,controller,cost,load_mass,load_offset,friction_r,friction_l,max_torque,diverged,diverged_at,partial_cost";

/// One controller's result in one trial.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CostRow {
    /// Trial index.
    pub trial: u64,
    /// Controller: a built-in kind or a registered one
    /// ([`crate::custom`]).
    pub controller: ControllerId,
    /// `C(k_end)`, `+∞` (written `inf`) for a diverged run.
    pub cost: f64,
    /// The trial's robot.
    pub params: TrialParams,
    /// Largest torque norm (N m).
    pub max_torque: f64,
    /// Whether the run diverged (its plant state became non-finite or implausible).
    pub diverged: bool,
    /// When it diverged (s).
    pub diverged_at: Option<f64>,
    /// The cost summed up to the divergence (the cost itself otherwise).
    pub partial_cost: f64,
}

impl CostRow {
    /// The CSV line (no newline), floats in shortest round-trip form.
    #[must_use]
    pub fn to_csv(&self) -> String {
        let mut s = String::with_capacity(128);
        self.write_csv(&mut s);
        s
    }

    /// Appends [`to_csv`](Self::to_csv)'s line (without a newline) to `out`.
    pub fn write_csv(&self, out: &mut String) {
        use std::fmt::Write as _;
        let _ = write!(
            out,
            "{},{},{},{},{},{},{},{},{},",
            self.trial,
            self.controller.label(),
            self.cost,
            self.params.load_mass,
            self.params.load_offset,
            self.params.friction_r,
            self.params.friction_l,
            self.max_torque,
            self.diverged,
        );
        if let Some(t) = self.diverged_at {
            let _ = write!(out, "{t}");
        }
        let _ = write!(out, ",{}", self.partial_cost);
    }

    /// Parses a CSV line written by [`to_csv`](Self::to_csv).
    pub fn from_csv(line: &str) -> Option<Self> {
        // The eleven fields without an allocation, in one pass over the
        // bytes (a `split(',')` searches for each comma afresh): ten
        // commas exactly.
        let line = line.trim_end();
        let mut f = [""; 11];
        let (mut k, mut start) = (0, 0);
        for (i, &c) in line.as_bytes().iter().enumerate() {
            if c == b',' {
                if k == 10 {
                    return None;
                }
                f[k] = &line[start..i];
                k += 1;
                start = i + 1;
            }
        }
        if k != 10 {
            return None;
        }
        f[10] = &line[start..];
        Self::from_fields(&f)
    }

    /// Parses the eleven fields of a [`to_csv`](Self::to_csv) line, split
    /// at its commas ([`from_csv`](Self::from_csv) is this on the split
    /// line; a reader that finds the commas itself, as `dualctl merge`
    /// does for a whole file at once, calls it directly). White space
    /// after the last field is ignored, as `from_csv` ignores it.
    #[must_use]
    pub fn from_fields(f: &[&str; 11]) -> Option<Self> {
        let last = f[10].trim_end();
        let num = |i: usize| if i == 10 { last } else { f[i] }.parse::<f64>().ok();
        Some(Self {
            trial: f[0].parse().ok()?,
            controller: ControllerId::from_label(f[1])?,
            cost: num(2)?,
            params: TrialParams {
                load_mass: num(3)?,
                load_offset: num(4)?,
                friction_r: num(5)?,
                friction_l: num(6)?,
            },
            max_torque: num(7)?,
            diverged: f[8].parse().ok()?,
            diverged_at: if f[9].is_empty() {
                None
            } else {
                Some(f[9].parse().ok()?)
            },
            partial_cost: num(10)?,
        })
        .filter(|r| r.diverged == r.diverged_at.is_some() && (r.diverged || r.cost.is_finite()))
    }
}

/// A Monte Carlo study.
#[derive(Debug, Clone)]
pub struct MonteCarlo {
    /// Number of trials.
    pub trials: u64,
    /// Master seed.
    pub seed: u64,
    /// Reference trajectory.
    pub trajectory: Trajectory,
    /// Controller settings.
    pub settings: ControllerSettings,
    /// Run settings (its seed, initial error and duration are set per trial:
    /// the duration is the trajectory's).
    pub sim: SimConfig,
    /// Randomisation ranges.
    pub ranges: TrialRanges,
    /// Faults injected in every trial, for every controller (none: the
    /// paper's study).
    pub faults: Vec<Fault>,
    /// Baselines run after the eight in every trial, on the same robot,
    /// noise and faults (issue 29: extra rows, like NTNA and PTNA; none: the
    /// paper's study). Each at most once.
    pub baselines: Vec<ControllerKind>,
    /// Controllers registered from outside dualctl, run in every trial
    /// after the eight and the baselines (none: the paper's study; see
    /// [`crate::custom`]).
    pub custom: CustomControllers,
}

impl MonteCarlo {
    /// Runs trial `index`: the eight controllers, then the
    /// [`baselines`](Self::baselines), then the registered ones
    /// ([`custom`](Self::custom)), on the same robot, noise sequence,
    /// sampled reference and `ẑ₀`, with the network size of
    /// `settings.neurons`. Rows in run order (the eight, the baselines,
    /// then the registered ones in registration order).
    pub fn run_trial(&self, index: u64) -> Result<Vec<CostRow>, dualctl_core::RangeError> {
        crate::with_neurons!(self.settings.neurons, trial_rows(self, index))?
    }

    /// Checks the fault schedule against the robot of each of `trials`
    /// (a payload removal depends on the trial's load; a fault's time on
    /// the trajectory's duration, the same in every trial), so that a
    /// schedule one trial cannot take is refused before any trial runs.
    /// The error's `value` names the trial.
    pub fn check_faults(
        &self,
        trials: impl IntoIterator<Item = u64>,
    ) -> Result<(), FaultScheduleError> {
        use dualctl_core::ReferenceTrajectory;
        if self.faults.is_empty() {
            return Ok(());
        }
        let duration = self.trajectory.duration();
        let by_robot = self
            .faults
            .iter()
            .any(|f| matches!(f.kind, FaultKind::Payload { .. }));
        let check = |robot: &dualctl_core::Robot, trial: Option<u64>| {
            crate::faults::check_schedule(&self.faults, robot, duration).map_err(|mut e| {
                if let Some(t) = trial {
                    e.value = format!("{} (trial {t}'s robot)", e.value);
                    e.message = format!("trial {t}: {}", e.message);
                }
                e
            })
        };
        for t in trials {
            let params = TrialParams::draw(crate::rng::trial_seed(self.seed, t), &self.ranges);
            let robot = params.robot().map_err(|e| config_schedule_error(&e))?;
            check(&robot, by_robot.then_some(t))?;
            if !by_robot {
                // No payload change: the robot does not matter, one check is all.
                break;
            }
        }
        Ok(())
    }
}

/// A trial robot that cannot be built, as a schedule error (the ranges
/// are validated before a study is built, so this does not happen in a
/// checked study).
fn config_schedule_error(e: &dualctl_core::RangeError) -> FaultScheduleError {
    FaultScheduleError {
        fault: String::new(),
        message: e.to_string(),
        value: e.to_string(),
        allowed: "a valid trial robot".into(),
        config: Box::new(*e),
    }
}

fn trial_rows<const L: usize, const N: usize>(
    study: &MonteCarlo,
    index: u64,
) -> Result<Vec<CostRow>, dualctl_core::RangeError> {
    let t = TrialSetup::<N>::new(
        study.seed,
        index,
        &study.ranges,
        &study.settings,
        &study.trajectory,
        &study.sim,
    )?;
    // The eight runs read the reference at the same instants: sample it once.
    let reference = SampledReference::new(&study.trajectory, t.sim.period, t.sim.duration)?;
    let kinds: Vec<ControllerKind> = ControllerKind::PAPER
        .into_iter()
        .chain(study.baselines.iter().copied())
        .collect();
    let mut controllers = kinds
        .iter()
        .map(|&kind| AnyController::<L, N>::build(kind, &study.settings, &t.robot, t.z0))
        .collect::<Result<Vec<_>, _>>()?;
    let on_reset = |c: &mut AnyController<L, N>, rng: &mut rand_chacha::ChaCha8Rng| {
        c.reset_to_prior(&study.settings, rng);
    };
    // The runs two at a time in lockstep (the plants integrated side by
    // side, each run's bits its own: `simulate_lockstep_with`); the rows
    // in the kinds' order.
    let mut results = Vec::with_capacity(kinds.len());
    let (robot, sim, faults) = (&t.robot, &t.sim, &study.faults);
    for group in controllers.chunks_mut(LOCKSTEP) {
        match group {
            [a, b] => results.extend(simulate_lockstep_with(
                robot,
                [a, b],
                &reference,
                sim,
                faults,
                &on_reset,
            )?),
            [a] => results.push(simulate_with(
                robot,
                a,
                &reference,
                sim,
                faults,
                &mut |c, rng| on_reset(c, rng),
            )?),
            _ => unreachable!("chunks of at most LOCKSTEP = 2"),
        }
    }
    let mut rows = Vec::with_capacity(kinds.len());
    for (&kind, r) in kinds.iter().zip(&results) {
        rows.push(CostRow {
            trial: index,
            controller: kind.into(),
            cost: r.cost,
            params: t.params,
            max_torque: r.max_torque,
            diverged: r.diverged,
            diverged_at: r.diverged_at,
            partial_cost: r.partial_cost,
        });
    }
    if !study.custom.is_empty() {
        let ctx = TrialContext {
            trial: index,
            seed: t.seed,
            robot: &t.robot,
            nominal: &study.settings.nominal,
            settings: &study.settings,
            period: t.sim.period,
            z0: t.z0.as_slice(),
        };
        for (id, factory) in study.custom.iter() {
            let mut c = factory.build(&ctx);
            // A `reset` fault does not reach a custom controller (dualctl
            // knows no estimate of it).
            let r = simulate_with(
                &t.robot,
                c.as_mut(),
                &reference,
                &t.sim,
                &study.faults,
                &mut |_, _| {},
            )?;
            rows.push(CostRow {
                trial: index,
                controller: id,
                cost: r.cost,
                params: t.params,
                max_torque: r.max_torque,
                diverged: r.diverged,
                diverged_at: r.diverged_at,
                partial_cost: r.partial_cost,
            });
        }
    }
    Ok(rows)
}

/// `trials` trials of a demanding trajectory of `duration` s with master
/// seed `seed`, the default settings, no faults (the unit tests' study).
#[cfg(test)]
pub(crate) fn test_study(trials: u64, seed: u64, duration: f64) -> MonteCarlo {
    use crate::trajectory::TrajectoryKind;
    MonteCarlo {
        trials,
        seed,
        trajectory: Trajectory::builtin(TrajectoryKind::Demanding).with_duration(duration),
        settings: ControllerSettings::default(),
        sim: SimConfig::default(),
        ranges: TrialRanges::default(),
        faults: Vec::new(),
        baselines: Vec::new(),
        custom: CustomControllers::new(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::record::SimResult;

    /// `trials` trials of a 3 s demanding trajectory, seed 42, no faults.
    fn short_study(trials: u64) -> MonteCarlo {
        test_study(trials, 42, 3.0)
    }

    /// Every field of a [`SimResult`] as bits.
    fn result_bits(r: &SimResult) -> [u64; 8] {
        [
            r.cost.to_bits(),
            r.partial_cost.to_bits(),
            r.diverged_at.map_or(u64::MAX, f64::to_bits),
            r.max_pose_error.to_bits(),
            r.max_torque.to_bits(),
            u64::from(r.diverged),
            r.steps as u64,
            r.records.len() as u64,
        ]
    }

    /// Two runs in lockstep are the two runs alone, bit for bit, in every
    /// field: every pair of the eight controllers (each with itself too),
    /// under a reset and a plant fault, from the reference's speed, with a
    /// divergence threshold low enough that some runs end early while the
    /// other of their pair goes on (checked: the case is exercised).
    #[test]
    fn runs_in_lockstep_are_each_run_alone_bit_for_bit() {
        let study = test_study(1, 7, 6.0);
        let faults: Vec<Fault> = ["reset@1.5", "friction@2,right=0.9,left=0.05"]
            .iter()
            .map(|f| f.parse().unwrap())
            .collect();
        let t = TrialSetup::<27>::new(
            study.seed,
            0,
            &study.ranges,
            &study.settings,
            &study.trajectory,
            &study.sim,
        )
        .unwrap();
        let sim = SimConfig {
            initial_speed: crate::record::InitialSpeed::Reference,
            divergence_speed: 30.0,
            ..t.sim
        };
        let on_reset = |c: &mut AnyController<5, 27>, rng: &mut rand_chacha::ChaCha8Rng| {
            c.reset_to_prior(&study.settings, rng);
        };
        let build =
            |kind| AnyController::<5, 27>::build(kind, &study.settings, &t.robot, t.z0).unwrap();
        let alone: Vec<SimResult> = ControllerKind::PAPER
            .iter()
            .map(|&kind| {
                simulate_with(
                    &t.robot,
                    &mut build(kind),
                    &study.trajectory,
                    &sim,
                    &faults,
                    &mut |c, r| on_reset(c, r),
                )
                .unwrap()
            })
            .collect();
        let mut one_ended_first = false;
        for (i, &a) in ControllerKind::PAPER.iter().enumerate() {
            for (j, &b) in ControllerKind::PAPER.iter().enumerate().skip(i) {
                let [ra, rb] = simulate_lockstep_with(
                    &t.robot,
                    [&mut build(a), &mut build(b)],
                    &study.trajectory,
                    &sim,
                    &faults,
                    &on_reset,
                )
                .unwrap();
                assert_eq!(
                    result_bits(&ra),
                    result_bits(&alone[i]),
                    "{a:?} beside {b:?}"
                );
                assert_eq!(
                    result_bits(&rb),
                    result_bits(&alone[j]),
                    "{b:?} beside {a:?}"
                );
                one_ended_first |= ra.steps != rb.steps;
            }
        }
        // Groups of four and three, as the trials run them.
        let group = |kinds: &[usize]| -> Vec<SimResult> {
            let mut cs: Vec<AnyController<5, 27>> = kinds
                .iter()
                .map(|&i| build(ControllerKind::PAPER[i]))
                .collect();
            let (robot, reference) = (&t.robot, &study.trajectory);
            match &mut cs[..] {
                [a, b, c, d] => {
                    simulate_lockstep_with(robot, [a, b, c, d], reference, &sim, &faults, &on_reset)
                        .unwrap()
                        .to_vec()
                }
                [a, b, c] => {
                    simulate_lockstep_with(robot, [a, b, c], reference, &sim, &faults, &on_reset)
                        .unwrap()
                        .to_vec()
                }
                _ => unreachable!(),
            }
        };
        for kinds in [&[0, 1, 2, 3][..], &[4, 5, 6, 7], &[7, 0, 5], &[2, 6, 3, 3]] {
            for (&i, r) in kinds.iter().zip(group(kinds)) {
                assert_eq!(result_bits(&r), result_bits(&alone[i]), "{kinds:?}");
            }
        }
        assert!(
            alone.iter().any(|r| r.diverged) && alone.iter().any(|r| !r.diverged),
            "the threshold should end some runs early and not others"
        );
        assert!(one_ended_first);
    }

    /// Issue 25, item 6: a study's faults are injected in every trial and
    /// for every controller: each row is that controller's run on the
    /// trial's robot, noise and `ẑ₀` with the faults, and differs from the
    /// fault-free row; the robot draws are the fault-free study's.
    #[test]
    fn faults_apply_to_every_trial_and_controller() {
        let faults: Vec<Fault> = ["freeze@1,duration=30", "reset@2"]
            .iter()
            .map(|f| f.parse().unwrap())
            .collect();
        let plain = short_study(2);
        let faulty = MonteCarlo {
            faults: faults.clone(),
            ..plain.clone()
        };
        faulty.check_faults(0..2).unwrap();
        for index in 0..2 {
            let (p, f) = (
                plain.run_trial(index).unwrap(),
                faulty.run_trial(index).unwrap(),
            );
            let t = TrialSetup::<27>::new(
                42,
                index,
                &faulty.ranges,
                &faulty.settings,
                &faulty.trajectory,
                &faulty.sim,
            )
            .unwrap();
            for ((p, f), kind) in p.iter().zip(&f).zip(ControllerKind::PAPER) {
                assert_eq!(p.params, f.params);
                let mut c =
                    AnyController::<5, 27>::build(kind, &faulty.settings, &t.robot, t.z0).unwrap();
                let r = simulate_with(
                    &t.robot,
                    &mut c,
                    &faulty.trajectory,
                    &t.sim,
                    &faults,
                    &mut |c: &mut AnyController<5, 27>, rng| {
                        c.reset_to_prior(&faulty.settings, rng);
                    },
                )
                .unwrap();
                assert_eq!((f.cost, f.max_torque), (r.cost, r.max_torque), "{kind:?}");
                if kind.is_adaptive() {
                    assert_ne!(p.cost, f.cost, "{kind:?}: the faults changed nothing");
                }
            }
        }
        // A payload removal is checked against each trial's robot.
        let heavy = MonteCarlo {
            faults: vec!["payload@1,mass=-25".parse().unwrap()],
            ..plain
        };
        // The first trial whose robot cannot take it (21 kg + its load - 25 kg).
        let first = (0..50u64)
            .find(|&t| {
                let p = TrialParams::draw(crate::rng::trial_seed(42, t), &heavy.ranges);
                crate::faults::check_schedule(&heavy.faults, &p.robot().unwrap(), 3.0).is_err()
            })
            .unwrap();
        let e = heavy.check_faults(0..50).unwrap_err();
        assert!(e.value.contains(&format!("trial {first}'s robot")), "{e:?}");
        assert!(heavy.check_faults(0..first).is_ok());
    }

    #[test]
    fn csv_round_trip_and_reproducible_trials() {
        let study = short_study(1);
        let rows = study.run_trial(0).unwrap();
        assert_eq!(rows.len(), 8);
        for r in &rows {
            assert_eq!(CostRow::from_csv(&r.to_csv()), Some(*r));
        }
        assert_eq!(study.run_trial(0).unwrap(), rows);
        assert_ne!(study.run_trial(1).unwrap()[0].cost, rows[0].cost);
        assert!(CostRow::from_csv("1,EKF-HCE,0.5").is_none());
        // A diverged row: cost inf, when and the partial sum kept.
        let d = CostRow {
            cost: f64::INFINITY,
            diverged: true,
            diverged_at: Some(0.05),
            partial_cost: 0.0,
            ..rows[0]
        };
        let line = d.to_csv();
        assert!(
            line.contains(",inf,") && line.ends_with(",true,0.05,0"),
            "{line}"
        );
        assert_eq!(CostRow::from_csv(&line), Some(d));
        // Eleven fields exactly: one more or one fewer is not a row.
        assert!(CostRow::from_csv(&format!("{line},0")).is_none());
        let fewer = line.rsplit_once(',').unwrap().0;
        assert!(CostRow::from_csv(fewer).is_none());
        assert!(CostRow::from_csv("").is_none());
        // Inconsistent rows are refused: a finite cost marked diverged, an
        // infinite cost not marked.
        let bad = CostRow {
            diverged_at: None,
            ..d
        }
        .to_csv();
        assert!(CostRow::from_csv(&bad).is_none());
        let bad = CostRow {
            diverged: false,
            diverged_at: None,
            ..d
        }
        .to_csv();
        assert!(CostRow::from_csv(&bad).is_none());
    }
}
