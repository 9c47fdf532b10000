//! `dualctl experiment`: Section IV-B (Fig. 9) in simulation on the realistic
//! Neurobot plant (`dualctl_sim::realistic`): the tracking test (Fig. 9 a, b)
//! and the line test with an estimator reset (Fig. 9 c, d).

use crate::args::{
    f, flagged, floats, int, load_plan, name, named, parse_pair, parse_triple, Overrides,
};
use crate::error::CliError;
use crate::out::{out, outln};
use crate::progress::Progress;
use clap::Args;
use dualctl_sim::experiment::AppliedTorqueReport;
use dualctl_sim::realistic::EncoderMode;
use dualctl_sim::SafetyPreset;
use dualctl_study::experiment::Which;
use dualctl_study::output::{prepare_out, OutMode};
use toml::Value;

/// Arguments of `dualctl experiment`.
#[derive(Debug, Clone, Args)]
pub struct ExperimentArgs {
    /// The experiment: tracking (Fig. 9 a, b), line-reset (Fig. 9 c, d) or all.
    #[arg(value_parser = named::<Which>)]
    pub which: Which,
    /// Seed: initial estimate ẑ₀, the reset values (events stream) and the
    /// optional speed noise; an integer in [0, 2^63 - 1] [default: 0].
    #[arg(long, value_name = "SEED")]
    pub seed: Option<String>,
    /// Also run seeds SEED..SEED+N−1 and write their summaries to seeds.csv
    /// with per-controller medians (figures and time series are of SEED)
    /// [default: 1].
    #[arg(long, value_name = "N")]
    pub seeds: Option<u64>,
    /// Duration in seconds [default: 40 for tracking, 20 for line-reset].
    #[arg(long, value_name = "S")]
    pub duration: Option<f64>,
    /// Line test: instant of the estimator reset, s (ẑ ← N(0, σ² I) draw, P ← P₀)
    /// [default: 5].
    #[arg(long, value_name = "S")]
    pub reset_time: Option<f64>,
    /// Line test: variance σ² of each entry of the reset ẑ [default: 0.025].
    #[arg(long, value_name = "VAR")]
    pub reset_variance: Option<f64>,
    /// Tracking test: initial error p_r(0) − p(0) in the world frame, Δx,Δy in m, Δφ in rad
    /// [default: 0.2,0.2,0.3].
    #[arg(long, value_parser = parse_triple, allow_hyphen_values = true, value_name = "DX,DY,DPHI")]
    pub initial_error: Option<(f64, f64, f64)>,
    /// Tracking test: peak speed of the demanding trajectory, m/s (Neurobot's
    /// no-load speed is 0.36 m/s at the rim) [default: 0.2].
    #[arg(long, value_name = "M_PER_S")]
    pub v_max: Option<f64>,
    /// Torque saturation at each wheel, N m [default: 6.24 = maxon RE 36
    /// continuous torque 76.7 mN m × 113 × 72 % gearbox efficiency].
    #[arg(long, value_name = "NM")]
    pub torque_limit: Option<f64>,
    /// Time constant of the inner torque loop (first-order lag), ms [default: 1].
    #[arg(long, value_name = "MS")]
    pub lag_ms: Option<f64>,
    /// Coulomb friction F_C of the right and left wheels, N m [default: 0.35,0.30].
    #[arg(long, value_parser = parse_pair, value_name = "R,L")]
    pub coulomb: Option<(f64, f64)>,
    /// Encoder counting mode: x4 (quadrature, 2000 counts per motor
    /// revolution, speed quantum 5.56e-3 rad/s), x2 or x1 (500 counts, 2.22e-2 rad/s)
    /// [default: x4].
    #[arg(long, value_name = "MODE", value_parser = named::<EncoderMode>)]
    pub encoder_mode: Option<EncoderMode>,
    /// Torque reported to the estimator: mean (mean delivered torque over the
    /// period), command (saturated command, lag ignored) or none (the
    /// controller assumes its own request) [default: mean].
    #[arg(long, value_name = "REPORT", value_parser = named::<AppliedTorqueReport>)]
    pub applied_torque: Option<AppliedTorqueReport>,
    /// Extra white noise on each measured wheel speed, rad/s (0: the encoder
    /// quantisation is the only measurement error) [default: 0].
    #[arg(long, value_name = "RAD_PER_S")]
    pub speed_noise_std: Option<f64>,
    /// Switch off the inner torque loop lag (torque delivered instantly).
    #[arg(long)]
    pub no_lag: bool,
    /// Switch off the ±torque-limit saturation.
    #[arg(long)]
    pub no_saturation: bool,
    /// Switch off the back-EMF (24 V supply) torque limit.
    #[arg(long)]
    pub no_back_emf: bool,
    /// Switch off Coulomb friction.
    #[arg(long)]
    pub no_coulomb: bool,
    /// Switch off the encoder: the controller measures the exact wheel speeds.
    #[arg(long)]
    pub no_encoder: bool,
    /// Switch off the parameter mismatch: the true robot is the nominal one
    /// (Table I, viscous friction 0.25 N m s/rad).
    #[arg(long)]
    pub no_mismatch: bool,
    /// Switch off every realistic effect (the ideal plant (1)+(5) on the nominal robot).
    #[arg(long)]
    pub ideal: bool,
    /// Inject a fault: KIND@T[,param=value...], repeatable (nan, spike,
    /// freeze, drop, jitter, payload, friction; the line test makes its own
    /// reset). Added to the scenario's faults.
    #[arg(long = "fault", value_name = "KIND@T[,..]")]
    pub faults: Vec<dualctl_sim::Fault>,
    /// Scenario file: its `[experiment]` section and `faults` (the flags
    /// above override the file; the controllers otherwise use Section IV-B's
    /// settings).
    #[arg(long, value_name = "FILE")]
    pub scenario: Option<std::path::PathBuf>,
    /// Hidden neurons L of the controllers' MLP: 1, 2, 3, 4, 5, 6, 8, 10, 12,
    /// 16 or 20 [default: 5].
    #[arg(long, value_name = "L")]
    pub neurons: Option<usize>,
    /// Protection layers of the adaptive controllers, as for the other
    /// commands: paper (the algorithms unchanged) or robust (the core's
    /// SafetyConfig::robust: NIS gate, gain guard, covariance bounds, …)
    /// [default: paper].
    #[arg(long, value_parser = named::<SafetyPreset>)]
    pub safety: Option<SafetyPreset>,
    /// The former spelling of `--safety robust` (hidden; kept so old
    /// scripts run).
    #[arg(long, hide = true, conflicts_with = "safety")]
    pub robust: bool,
    /// Controllers to run in both tests beside the test's own (tracking:
    /// UT-DUA, EKF-DUA, NTNA; line-reset: the six adaptive): the baselines
    /// pi and ce-rls, as extra rows (`experiment.baselines`), each at most
    /// once; a paper kind is refused (the test's own always run). In the
    /// line test ce-rls's estimate returns to its own prior at the reset;
    /// pi has none.
    #[arg(long, value_name = "LIST", value_delimiter = ',', value_parser = named::<dualctl_sim::ControllerKind>)]
    pub controllers: Vec<dualctl_sim::ControllerKind>,
    /// Continue an interrupted multi-seed run in --out: the seeds in its
    /// seeds.partial.csv are not run again (results identical to an
    /// uninterrupted run).
    #[arg(long, conflicts_with = "force")]
    pub resume: bool,
    /// Write into this directory (default: `runs/<timestamp>-experiment-<which>`).
    #[arg(long, value_name = "DIR")]
    pub out: Option<std::path::PathBuf>,
    /// Allow writing into a non-empty output directory (files with the same
    /// names are replaced).
    #[arg(long)]
    pub force: bool,
}

impl ExperimentArgs {
    /// The `[experiment]` keys and the seed these flags set.
    fn overrides(&self) -> Result<Overrides, CliError> {
        let mut o: Overrides = Vec::new();
        if let Some(v) = &self.seed {
            o.push(crate::args::seed(v)?);
        }
        if let Some(v) = self.seeds {
            o.push(int("experiment.seeds", v, "--seeds")?);
        }
        let mut set = |key, v: Option<Value>, flag| {
            if let Some(v) = v {
                o.push((key, v, flag));
            }
        };
        set(
            "experiment.reset_time",
            self.reset_time.map(f),
            "--reset-time",
        );
        set(
            "experiment.reset_variance",
            self.reset_variance.map(f),
            "--reset-variance",
        );
        set(
            "experiment.initial_error",
            self.initial_error.map(|e| floats(&[e.0, e.1, e.2])),
            "--initial-error",
        );
        set("experiment.v_max", self.v_max.map(f), "--v-max");
        set("experiment.lag_ms", self.lag_ms.map(f), "--lag-ms");
        set(
            "experiment.coulomb",
            self.coulomb.map(|c| floats(&[c.0, c.1])),
            "--coulomb",
        );
        set(
            "experiment.encoder_mode",
            self.encoder_mode.map(name),
            "--encoder-mode",
        );
        set(
            "experiment.applied_torque",
            self.applied_torque.map(name),
            "--applied-torque",
        );
        set(
            "experiment.speed_noise_std",
            self.speed_noise_std.map(f),
            "--speed-noise-std",
        );
        if let Some(d) = self.duration {
            o.push(("experiment.duration", f(d), "--duration"));
        }
        if let Some(l) = self.torque_limit {
            o.push(("experiment.torque_limit", f(l), "--torque-limit"));
        }
        if let Some(n) = self.neurons {
            o.push(int("experiment.neurons", n as u64, "--neurons")?);
        }
        if self.robust {
            o.push(("experiment.safety", name(SafetyPreset::Robust), "--robust"));
        }
        if let Some(v) = self.safety {
            o.push(("experiment.safety", name(v), "--safety"));
        }
        if !self.controllers.is_empty() {
            // As given: the key puts them in kind order and its check
            // refuses a paper kind or a baseline named twice, by the
            // flag's name.
            let baselines = self.controllers.iter().copied().map(name).collect();
            o.push((
                "experiment.baselines",
                Value::Array(baselines),
                "--controllers",
            ));
        }
        let on = |off: bool| Value::Boolean(!(off || self.ideal));
        for (key, off, flag) in [
            ("experiment.effects.lag", self.no_lag, "--no-lag"),
            (
                "experiment.effects.saturation",
                self.no_saturation,
                "--no-saturation",
            ),
            (
                "experiment.effects.back_emf",
                self.no_back_emf,
                "--no-back-emf",
            ),
            (
                "experiment.effects.coulomb",
                self.no_coulomb,
                "--no-coulomb",
            ),
            (
                "experiment.effects.encoder",
                self.no_encoder,
                "--no-encoder",
            ),
            (
                "experiment.effects.mismatch",
                self.no_mismatch,
                "--no-mismatch",
            ),
        ] {
            if off || self.ideal {
                o.push((key, on(off), flag));
            }
        }
        Ok(o)
    }
}

/// Runs `experiment`.
pub fn run(a: &ExperimentArgs) -> Result<(), CliError> {
    // Validate everything before touching the file system.
    crate::args::nonzero_duration(a.duration)?;
    let overrides = a.overrides()?;
    let mut plan = load_plan(a.scenario.as_deref(), &overrides)?;
    if let Some(file) = &a.scenario {
        dualctl_study::experiment::check_unused_sections(&plan.scenario).map_err(|e| match e {
            dualctl_study::StudyError::Config(c) => {
                CliError::Usage(format!("{}: {}", file.display(), c))
            }
            other => other.into(),
        })?;
    }
    plan.faults.extend(a.faults.iter().copied());
    dualctl_study::experiment::check(a.which, &plan).map_err(|e| flagged(e, &overrides))?;
    let e = &plan.scenario.experiment;
    for (test, duration) in [
        (Which::Tracking, e.tracking_duration()),
        (Which::LineReset, e.line_duration()),
    ] {
        if a.which == test || a.which == Which::All {
            plan.scenario
                .check_faults_within(&plan.faults, duration)
                .map_err(|e| crate::args::flag_error(&e, Some("--fault")))?;
        }
    }
    dualctl_study::design::space::check_space(
        a.out.as_deref().unwrap_or(std::path::Path::new("runs")),
        "timeseries-*.csv",
        dualctl_study::design::space::experiment_bytes(a.which, &plan),
    )?;
    let mode = if a.resume {
        OutMode::Resume
    } else if a.force {
        OutMode::Force
    } else {
        OutMode::Fresh
    };
    let dir = prepare_out(
        a.out.as_deref(),
        &format!("experiment-{}", a.which.name()),
        mode,
    )?;
    let seeds = plan.scenario.experiment.seeds;
    let bars: [(&str, Progress); 2] = [
        (
            "tracking",
            Progress::new(seeds, "experiment tracking", "seeds"),
        ),
        (
            "line-reset",
            Progress::new(seeds, "experiment line-reset", "seeds"),
        ),
    ];
    let progress = |test: &str, done: u64, total: u64| {
        if let Some((_, p)) = bars.iter().find(|(t, _)| *t == test) {
            p.update(done, total);
            if done == total {
                p.finish();
            }
        }
    };
    let out = dualctl_study::experiment::run_with(
        a.which,
        &plan,
        &dir,
        &dualctl_study::experiment::RunOptions {
            resume: a.resume,
            progress: &progress,
            ..Default::default()
        },
    )?;
    out!("{}", out.text)?;
    outln!("wrote {}", dir.display())?;
    Ok(())
}
