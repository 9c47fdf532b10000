//! `dualctl sweep q3 | neurons | gains`: predefined studies of one factor
//! (`dualctl_study::design::sweep`), with the files of `dualctl study`.

use crate::args::{flagged, Overrides, RunArgs};
use crate::error::CliError;
use crate::progress::Progress;
use clap::{Args, Subcommand};
use dualctl_study::design::sweep::Sweep;
use dualctl_study::design::StudyOptions;
use dualctl_study::output::{prepare_out, OutMode};
use toml::Value;

/// The swept setting.
#[derive(Debug, Clone, Subcommand)]
pub enum SweepCmd {
    /// Q3 = c Q1 for c from --from to --to (−1: HCE, 0: cautious, −0.8: the
    /// paper's dual): the dual trade-off curve.
    Q3 {
        /// First value of Q3/Q1, in [−1, 0].
        #[arg(long, default_value_t = -1.0, allow_hyphen_values = true)]
        from: f64,
        /// Last value of Q3/Q1, in [−1, 0].
        #[arg(long, default_value_t = 0.0, allow_hyphen_values = true)]
        to: f64,
        /// Number of points (≥ 2).
        #[arg(long, default_value_t = 11)]
        points: usize,
        #[command(flatten)]
        common: SweepArgs,
    },
    /// The number of hidden neurons L (dual mode).
    Neurons {
        /// Values of L (each one of 1, 2, 3, 4, 5, 6, 8, 10, 12, 16, 20).
        #[arg(long, value_delimiter = ',', default_value = "1,2,3,5,8,12")]
        values: Vec<usize>,
        #[command(flatten)]
        common: SweepArgs,
    },
    /// A common factor on the kinematic gains k1, k2, k3 (dual mode).
    Gains {
        /// Factors (> 0) applied to the scenario's gains.
        #[arg(long, value_delimiter = ',', default_value = "0.25,0.5,1,2,4")]
        values: Vec<f64>,
        #[command(flatten)]
        common: SweepArgs,
    },
}

/// Arguments shared by the sweeps.
#[derive(Debug, Clone, Args)]
pub struct SweepArgs {
    /// Monte Carlo trials per point (the same trials at every point).
    #[arg(long, default_value_t = 200)]
    pub trials: u64,
    /// Worker threads [default: all cores]. Results do not depend on it.
    #[arg(long)]
    pub threads: Option<usize>,
    /// Continue an interrupted sweep in --out: finished points are kept.
    #[arg(long, conflicts_with = "force")]
    pub resume: bool,
    #[command(flatten)]
    pub run: RunArgs,
}

/// Runs `sweep`: the predefined study of one factor.
pub fn run(cmd: &SweepCmd) -> Result<(), CliError> {
    let (sweep, common) = match cmd {
        SweepCmd::Q3 {
            from,
            to,
            points,
            common,
        } => (
            Sweep::Q3 {
                from: *from,
                to: *to,
                points: *points,
            },
            common,
        ),
        SweepCmd::Neurons { values, common } => (Sweep::Neurons(values.clone()), common),
        SweepCmd::Gains { values, common } => (Sweep::Gains(values.clone()), common),
    };
    crate::args::threads(common.threads)?;
    if let (Sweep::Neurons(_), Some(n)) = (&sweep, common.run.neurons) {
        return Err(CliError::Usage(format!(
            "invalid --neurons {n}: not used by `sweep neurons`, which sweeps the number of neurons (give the values with --values)"
        )));
    }
    // The sweep's own keys, for naming the flag in an error.
    let flags: Overrides = vec![
        ("study.trials", Value::Integer(0), "--trials"),
        ("sweep.points", Value::Integer(0), "--points"),
        ("sweep.from", Value::Float(0.0), "--from"),
        ("sweep.to", Value::Float(0.0), "--to"),
        ("sweep.values", Value::Float(0.0), "--values"),
    ];
    let base = common.run.resolve(Vec::new())?;
    let study = sweep
        .study(&base, common.trials)
        .map_err(|e| flagged(e, &flags))?;
    let name = sweep.name();
    // A folder holding a study is left to the study's own refusal, which
    // names --resume and --force.
    let holds_study = common
        .run
        .out
        .as_ref()
        .is_some_and(|d| d.join("study.json").exists());
    let mode = if common.run.force {
        OutMode::Force
    } else if common.resume || holds_study {
        OutMode::Resume
    } else {
        OutMode::Fresh
    };
    let dir = prepare_out(common.run.out.as_deref(), &format!("sweep-{name}"), mode)?;
    let started = std::time::Instant::now();
    let progress = Progress::new(study.points.len() as u64, "sweep", "points");
    let out = dualctl_study::design::run(
        &study,
        &dir,
        &StudyOptions {
            threads: common.threads,
            resume: common.resume,
            force: common.run.force,
        },
        &|done, total| progress.update(done as u64, total as u64),
    )?;
    let ran = format!(
        "sweep {name}: {} points x {} trials x {} controllers",
        study.points.len(),
        common.trials,
        crate::study_cmd::controllers(&study.points)
    );
    crate::study_cmd::report(&progress, &out, &ran, started, &dir)
}
