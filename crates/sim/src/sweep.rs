//! Sweeps beyond the paper: the cost distributions of both schemes as one
//! setting varies (the weight `Q₃/Q₁` of the caution–probing trade-off, the
//! network size `L`, the kinematic gains), each point a Monte Carlo study of
//! the two adaptive schemes on common random numbers.

use crate::controllers::{AnyController, ControllerKind, ControllerSettings};
use crate::run::{simulate, SimConfig};
use crate::trajectory::Trajectory;
use crate::trial::{TrialRanges, TrialSetup};
use dualctl_core::{ConfigError, DualLaw, Mode};
use rayon::prelude::*;

/// One point of a sweep: the settings and the law's mode for both schemes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SweepPoint {
    /// The swept value.
    pub value: f64,
    /// Controller settings at this point.
    pub settings: ControllerSettings,
    /// The mode of both schemes.
    pub mode: Mode,
}

/// The two schemes' costs at one point (trial order).
#[derive(Debug, Clone, PartialEq)]
pub struct PointResult {
    /// EKF-based scheme.
    pub ekf: Vec<f64>,
    /// UT-based scheme.
    pub ut: Vec<f64>,
    /// Diverged runs (EKF, UT).
    pub diverged: (usize, usize),
}

/// The study a sweep repeats at every point.
#[derive(Debug, Clone)]
pub struct SweepStudy {
    /// Trials per point.
    pub trials: u64,
    /// Master seed (the same trials at every point).
    pub seed: u64,
    /// Reference trajectory.
    pub trajectory: Trajectory,
    /// Run settings.
    pub sim: SimConfig,
    /// Randomisation.
    pub ranges: TrialRanges,
}

impl SweepStudy {
    /// Runs one point on `threads` threads (results independent of it).
    pub fn run_point(
        &self,
        point: &SweepPoint,
        threads: Option<usize>,
    ) -> Result<PointResult, ConfigError> {
        DualLaw::new(point.settings.q1, point.settings.q2, point.mode)?;
        let mut builder = rayon::ThreadPoolBuilder::new();
        if let Some(n) = threads {
            builder = builder.num_threads(n);
        }
        let pool = builder.build().map_err(|_| {
            ConfigError::new(
                "threads",
                threads.unwrap_or(0) as f64,
                "a buildable thread pool",
            )
        })?;
        let rows: Result<Vec<[(f64, bool); 2]>, ConfigError> = pool.install(|| {
            (0..self.trials)
                .into_par_iter()
                .map(|i| crate::with_neurons!(point.settings.neurons, trial(self, point, i))?)
                .collect()
        });
        let rows = rows?;
        Ok(PointResult {
            ekf: rows.iter().map(|r| r[0].0).collect(),
            ut: rows.iter().map(|r| r[1].0).collect(),
            diverged: (
                rows.iter().filter(|r| r[0].1).count(),
                rows.iter().filter(|r| r[1].1).count(),
            ),
        })
    }
}

fn trial<const L: usize, const N: usize>(
    study: &SweepStudy,
    point: &SweepPoint,
    index: u64,
) -> Result<[(f64, bool); 2], ConfigError> {
    let t = TrialSetup::<N>::new(
        study.seed,
        index,
        &study.ranges,
        &point.settings,
        &study.trajectory,
        &study.sim,
    )?;
    let mut out = [(0.0, false); 2];
    for (slot, kind) in [ControllerKind::EkfDua, ControllerKind::UtDua]
        .into_iter()
        .enumerate()
    {
        let mut c = AnyController::<L, N>::build_with_mode(
            kind,
            point.mode,
            &point.settings,
            &t.robot,
            t.z0,
        )?;
        let r = simulate(&t.robot, &mut c, &study.trajectory, &t.sim)?;
        out[slot] = (r.cost, r.diverged);
    }
    Ok(out)
}
