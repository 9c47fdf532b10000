//! Arguments shared by several commands: each flag is an override of one
//! scenario key (`dualctl_study::config`), applied with
//! `Scenario::with_values`; an error on a key set by a flag names the flag.

use crate::error::CliError;
use clap::Args;
use dualctl_sim::{NoiseMode, SafetyPreset, TrajectoryKind};
use dualctl_study::config::schema::key_help;
use dualctl_study::config::{ConfigError, Plan, Scenario};
use std::path::{Path, PathBuf};
use toml::Value;

/// Parses `A,B` into two numbers.
pub fn parse_pair(s: &str) -> Result<(f64, f64), String> {
    let v = parse_list(s, 2)?;
    Ok((v[0], v[1]))
}

/// Parses `A,B,C` into three numbers.
pub fn parse_triple(s: &str) -> Result<(f64, f64, f64), String> {
    let v = parse_list(s, 3)?;
    Ok((v[0], v[1], v[2]))
}

fn parse_list(s: &str, n: usize) -> Result<Vec<f64>, String> {
    let parts: Vec<&str> = s.split(',').map(str::trim).collect();
    if parts.len() != n {
        return Err(format!("'{s}' must be {n} comma-separated numbers"));
    }
    parts
        .iter()
        .map(|p| {
            p.parse::<f64>()
                .ok()
                .filter(|v| v.is_finite())
                .ok_or_else(|| format!("'{p}' is not a finite number"))
        })
        .collect()
}

/// The override of `--seed TEXT`: an integer in the schema's one seed
/// range ([`SEED_ALLOWED`](dualctl_study::config::SEED_ALLOWED)), refused
/// with one message whatever the bad value (negative, above `2^63 - 1`,
/// beyond 64 bits, not a number): `invalid --seed V: must be …`.
pub fn seed(text: &str) -> Result<(&'static str, Value, &'static str), CliError> {
    const KEY: &str = "simulation.seed";
    match text.trim().parse::<u64>() {
        Ok(v) => int(KEY, v, "--seed"),
        Err(_) => Err(flag_error(
            &ConfigError {
                key: KEY.into(),
                value: text.to_string(),
                allowed: dualctl_study::config::SEED_ALLOWED.into(),
            },
            Some("--seed"),
        )),
    }
}

/// Parses an option enum by its one name, case-insensitively (`Robust`,
/// `ROBUST` and `robust` are one value; every name is lower-case
/// kebab-case); the error lists the allowed names.
pub fn named<T: std::str::FromStr<Err = dualctl_sim::names::UnknownName>>(
    s: &str,
) -> Result<T, String> {
    s.parse().or_else(|e: dualctl_sim::names::UnknownName| {
        s.to_ascii_lowercase().parse().map_err(|_| e.to_string())
    })
}

/// The scenario and the run settings common to every command. Each flag
/// overrides the scenario file's value, which overrides the built-in
/// default (`dualctl scenario default` prints them all).
#[derive(Debug, Clone, Args)]
pub struct RunArgs {
    /// Scenario file (TOML) with the robot, randomisation, controller,
    /// trajectory and simulation settings; flags override its values.
    #[arg(long, value_name = "FILE")]
    pub scenario: Option<PathBuf>,
    /// Reference trajectory (`trajectory.kind`).
    #[arg(long, value_parser = named::<TrajectoryKind>, help = key_help("trajectory.kind",
        "Reference trajectory: demanding (from rest to ~1 m/s, curving both ways, 40 s), \
         line (0.1 m/s along x, 20 s), circle (r = 1.5 m, 0.5 m/s, 30 s) or figure-eight (30 s)"))]
    pub trajectory: Option<TrajectoryKind>,
    /// Seed of the run: its measurement noise and initial estimate ẑ₀
    /// [default: 0] (each command words its own: see `seed_help` in main.rs).
    #[arg(long, value_name = "SEED")]
    pub seed: Option<String>,
    /// Control period T (`controller.period`).
    #[arg(long, value_name = "S", help = key_help("controller.period", "Control period T"))]
    pub period: Option<f64>,
    /// Duration in seconds [default: the trajectory's].
    #[arg(long, value_name = "S")]
    pub duration: Option<f64>,
    /// k_d of the computed-torque law (10) (`controller.k_d`).
    #[arg(long = "k-d", allow_hyphen_values = true, value_name = "KD",
        help = key_help("controller.k_d", "k_d of the computed-torque law (10)"))]
    pub k_d: Option<f64>,
    /// Standard deviation of the measurement noise (`simulation.noise_std`).
    #[arg(long, value_name = "RAD_PER_S", help = key_help("simulation.noise_std",
        "Standard deviation σ of the wheel-speed measurement noise (the paper's N(0, 1e-4 I) is σ = 0.01)"))]
    pub noise_std: Option<f64>,
    /// Where the noise enters (`simulation.noise_mode`).
    #[arg(long, value_parser = named::<NoiseMode>, help = key_help("simulation.noise_mode",
        "Where the noise enters: wheel-speeds (on the measured ν_k) or output (white ε_k on y_k, as in (13))"))]
    pub noise_mode: Option<NoiseMode>,
    /// Protection layers of the adaptive controllers (`controller.safety`).
    #[arg(long, value_parser = named::<SafetyPreset>, help = key_help("controller.safety",
        "Protection layers of the adaptive controllers: paper (the algorithms unchanged) or robust \
         (NIS gate at chi2_2 99.9 %, frozen-sensor detection, covariance bounds, gain guard; docs/reliability.md)"))]
    pub safety: Option<SafetyPreset>,
    /// Per-wheel torque limit in N m (saturation; the estimator is told the
    /// applied torque) [default: none, as in the paper's simulation].
    #[arg(long, value_name = "NM")]
    pub torque_limit: Option<f64>,
    /// Hidden neurons L of the MLP (`controller.neurons`).
    #[arg(long, value_name = "L", help = key_help("controller.neurons", "Hidden neurons L of the MLP"))]
    pub neurons: Option<usize>,
    /// RK4 substeps per control period (`simulation.substeps`).
    #[arg(long, value_name = "N", help = key_help("simulation.substeps",
        "RK4 substeps of the plant integration per control period"))]
    pub substeps: Option<usize>,
    /// Write into this directory (default: `runs/<timestamp>-<name>`).
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Allow writing into a non-empty output directory (existing files with
    /// the same names are replaced).
    #[arg(long)]
    pub force: bool,
}

/// Scenario keys set from flags: `(key, value, flag)`; an error on the key
/// names the flag.
pub type Overrides = Vec<(&'static str, Value, &'static str)>;

/// A float as a TOML value.
pub fn f(v: f64) -> Value {
    Value::Float(v)
}

/// Floats as a TOML array.
pub fn floats(v: &[f64]) -> Value {
    Value::Array(v.iter().map(|x| Value::Float(*x)).collect())
}

/// The override `key = v` of integer flag `flag`: a value above
/// `i64::MAX` (no TOML integer) is refused with the key's range from the
/// schema ([`integer_value`](dualctl_study::config::integer_value); a seed's
/// is [`SEED_ALLOWED`](dualctl_study::config::SEED_ALLOWED)), never clamped.
pub fn int(
    key: &'static str,
    v: u64,
    flag: &'static str,
) -> Result<(&'static str, Value, &'static str), CliError> {
    let value =
        dualctl_study::config::integer_value(key, v).map_err(|e| flag_error(&e, Some(flag)))?;
    Ok((key, value, flag))
}

/// A name as a TOML value.
pub fn name(v: impl std::fmt::Display) -> Value {
    Value::String(v.to_string())
}

/// An error loading an input file (a study or calibration file and the
/// base scenario it names): a file that cannot be read is bad input
/// (exit 2), as a scenario file is ([`read_scenario`]).
pub fn input_error(e: dualctl_study::StudyError, what: &str) -> CliError {
    match e {
        dualctl_study::StudyError::Io { path, source } => {
            CliError::Usage(format!("cannot read {what} '{}': {source}", path.display()))
        }
        e => e.into(),
    }
}

/// The text of scenario file `p`, read with its size cap
/// ([`dualctl_study::output::read`]); every error is bad input (exit 2).
pub fn read_scenario(p: &Path) -> Result<String, CliError> {
    dualctl_study::output::read::read_text(
        p,
        dualctl_study::output::read::SETTINGS_CAP,
        "scenario file",
    )
    .map_err(|e| match e {
        dualctl_study::StudyError::Io { source, .. } => {
            CliError::Usage(format!("cannot read scenario '{}': {source}", p.display()))
        }
        e => CliError::Usage(e.to_string()),
    })
}

/// The scenario file's scenario, parsed but not yet validated (syntax,
/// types and unknown keys are errors located in the file), with its text
/// for locating a value error later; the defaults without a file.
fn read_parsed(scenario: Option<&Path>) -> Result<(Scenario, Option<String>), CliError> {
    match scenario {
        Some(p) => {
            let text = read_scenario(p)?;
            let sc =
                Scenario::parse_file_text(p, &text).map_err(|e| CliError::Usage(e.to_string()))?;
            Ok((sc, Some(text)))
        }
        None => Ok((Scenario::default(), None)),
    }
}

/// Reads the scenario file (or the defaults), applies `overrides` and
/// validates the result once (an error on a key set by a flag names the
/// flag; others are located in the file).
pub fn load(scenario: Option<&Path>, overrides: &Overrides) -> Result<Scenario, CliError> {
    let (sc, text) = read_parsed(scenario)?;
    apply(&sc, scenario.zip(text.as_deref()), overrides)
}

/// [`load`], built into the command's [`Plan`]: the build is the one
/// validation ([`Scenario::build`]).
pub fn load_plan(scenario: Option<&Path>, overrides: &Overrides) -> Result<Plan, CliError> {
    let (sc, text) = read_parsed(scenario)?;
    checked(
        &sc,
        scenario.zip(text.as_deref()),
        overrides,
        Scenario::build,
    )
}

/// Applies `overrides` to `sc` and validates (an error on a key set by a
/// flag names the flag; others are located in `file` when given).
pub fn apply(
    sc: &Scenario,
    file: Option<(&Path, &str)>,
    overrides: &Overrides,
) -> Result<Scenario, CliError> {
    checked(sc, file, overrides, |s| s.validate().map(|()| s.clone()))
}

/// `check` (a validation or a build) of `sc` with `overrides` applied; its
/// error in the CLI's words: naming the flag that set the key, or located
/// in `file`.
fn checked<T>(
    sc: &Scenario,
    file: Option<(&Path, &str)>,
    overrides: &Overrides,
    check: impl FnOnce(&Scenario) -> Result<T, ConfigError>,
) -> Result<T, CliError> {
    let flag_of = |key: &str| flag_for(overrides, key);
    let sc = sc
        .with_values(overrides.iter().map(|(k, v, _)| (*k, v.clone())))
        .map_err(|e| flag_error(&e, flag_of(&e.key)))?;
    check(&sc).map_err(|e| {
        if let Some(flag) = flag_of(&e.key) {
            return flag_error(&e, Some(flag));
        }
        match file {
            Some((p, t)) => located(p, t, &e),
            None => CliError::Usage(e.to_string()),
        }
    })
}

/// The flag that set `key` (or the vector `key` is an element of:
/// `robot.friction` for `robot.friction[0]`).
fn flag_for(overrides: &Overrides, key: &str) -> Option<&'static str> {
    let base = key.split('[').next().unwrap_or(key);
    overrides
        .iter()
        .find(|(k, _, _)| *k == key || *k == base)
        .map(|o| o.2)
}

/// `--duration S` must be in (0, 36000] s: on the command line a duration
/// is given to be run (in a scenario file, `0` means the trajectory's own,
/// hence the key's range [0, 36000]); one range, whatever the bad value.
pub fn nonzero_duration(d: Option<f64>) -> Result<(), CliError> {
    match d {
        Some(v) if !(v > 0.0 && v <= dualctl_study::config::MAX_DURATION) => {
            Err(CliError::Usage(format!(
                "invalid --duration {}: must be in (0, {}] s",
                dualctl_study::config::show_number(v),
                dualctl_study::config::MAX_DURATION
            )))
        }
        _ => Ok(()),
    }
}

/// `--threads N`: the study's range
/// ([`check_threads`](dualctl_study::config::check_threads)).
pub fn threads(n: Option<usize>) -> Result<Option<usize>, CliError> {
    dualctl_study::config::check_threads(n).map_err(|e| flag_error(&e, Some("--threads")))
}

/// A study error in the CLI's words, naming the flag that set its key.
pub fn flagged(e: dualctl_study::StudyError, overrides: &Overrides) -> CliError {
    match e {
        dualctl_study::StudyError::Config(c) => {
            let flag = flag_for(overrides, &c.key);
            flag_error(&c, flag)
        }
        other => other.into(),
    }
}

/// A configuration error in the CLI's words: `invalid FLAG VALUE: must be …`
/// when a flag set the key.
pub fn flag_error(e: &ConfigError, flag: Option<&str>) -> CliError {
    match flag {
        Some(flag) => CliError::Usage(format!("invalid {flag} {}: must be {}", e.value, e.allowed)),
        None => CliError::Usage(e.to_string()),
    }
}

impl RunArgs {
    /// The overrides of these flags.
    pub fn overrides(&self) -> Result<Overrides, CliError> {
        let mut o: Overrides = Vec::new();
        if let Some(t) = self.trajectory {
            o.push(("trajectory.kind", name(t), "--trajectory"));
        }
        if let Some(v) = &self.seed {
            o.push(seed(v)?);
        }
        if let Some(v) = self.period {
            o.push(("controller.period", f(v), "--period"));
        }
        if let Some(v) = self.duration {
            nonzero_duration(Some(v))?;
            o.push(("trajectory.duration", f(v), "--duration"));
        }
        if let Some(v) = self.k_d {
            o.push(("controller.k_d", f(v), "--k-d"));
        }
        if let Some(v) = self.noise_std {
            o.push(("simulation.noise_std", f(v), "--noise-std"));
        }
        if let Some(v) = self.noise_mode {
            o.push(("simulation.noise_mode", name(v), "--noise-mode"));
        }
        if let Some(v) = self.safety {
            o.push(("controller.safety", name(v), "--safety"));
        }
        if let Some(v) = self.torque_limit {
            if !(v > 0.0 && v.is_finite()) {
                return Err(CliError::Usage(format!(
                    "invalid --torque-limit {v}: must be > 0 N m"
                )));
            }
            o.push(("controller.torque_limit", f(v), "--torque-limit"));
        }
        if let Some(v) = self.neurons {
            o.push(int("controller.neurons", v as u64, "--neurons")?);
        }
        if let Some(v) = self.substeps {
            o.push(int("simulation.substeps", v as u64, "--substeps")?);
        }
        Ok(o)
    }

    /// The scenario with these flags and the command's `extra` overrides,
    /// validated.
    pub fn resolve(&self, extra: Overrides) -> Result<Scenario, CliError> {
        let mut o = self.overrides()?;
        o.extend(extra);
        load(self.scenario.as_deref(), &o)
    }

    /// [`resolve`](Self::resolve), built: the command's one validation.
    pub fn plan(&self, extra: Overrides) -> Result<Plan, CliError> {
        let mut o = self.overrides()?;
        o.extend(extra);
        load_plan(self.scenario.as_deref(), &o)
    }
}

fn located(path: &Path, text: &str, e: &ConfigError) -> CliError {
    CliError::Usage(dualctl_study::config::locate(path, text, e).to_string())
}

/// The robot's load and friction flags of `simulate` and `compare`. Their
/// defaults differ, so each command words their help: `load_help` with its
/// texts of `--load-mass`, `--load-offset` and `--friction`.
#[derive(Debug, Clone, Args)]
pub struct LoadArgs {
    #[arg(long, allow_hyphen_values = true, value_name = "KG")]
    pub load_mass: Option<f64>,
    #[arg(long, allow_hyphen_values = true, value_name = "M")]
    pub load_offset: Option<f64>,
    #[arg(long, value_parser = parse_pair, allow_hyphen_values = true, value_name = "R,L")]
    pub friction: Option<(f64, f64)>,
}

/// Sets the help of the [`LoadArgs`] flags of a command.
pub trait LoadHelp {
    /// The help of `--load-mass`, `--load-offset` and `--friction`.
    fn load_help(self, help: [&'static str; 3]) -> Self;
}

impl LoadHelp for clap::Command {
    fn load_help(self, [mass, offset, friction]: [&'static str; 3]) -> Self {
        self.mut_arg("load_mass", |a| a.help(mass))
            .mut_arg("load_offset", |a| a.help(offset))
            .mut_arg("friction", |a| a.help(friction))
    }
}

/// `simulate`'s load: fixed, the nominal robot's by default.
pub const SIMULATE_LOAD_HELP: [&str; 3] = [
    "Point-mass load in kg, placed on the longitudinal axis [default: 0]",
    "Signed distance of the load from the axle midpoint P_o, m (forward positive) [default: 0]",
    "Viscous wheel friction coefficients F_r,F_l in N m s/rad [default: 0.25,0.25]",
];

/// `compare`'s load: a Monte Carlo trial's draw by default.
pub const COMPARE_LOAD_HELP: [&str; 3] = [
    "Load mass in kg [default: drawn from the seed as in a Monte Carlo trial, U(0, 10)]",
    "Load offset in m [default: drawn from the seed, U(−0.5, 0.5)]",
    "Friction F_r,F_l in N m s/rad [default: drawn from the seed, each U(0.001, 0.5)]",
];

impl LoadArgs {
    /// The overrides of the robot load given on the command line.
    pub fn overrides(&self) -> Overrides {
        let mut o: Overrides = Vec::new();
        if let Some(m) = self.load_mass {
            o.push(("robot.load_mass", f(m), "--load-mass"));
        }
        if let Some(v) = self.load_offset {
            o.push(("robot.load_offset", f(v), "--load-offset"));
        }
        if let Some((r, l)) = self.friction {
            o.push(("robot.friction", floats(&[r, l]), "--friction"));
        }
        o
    }
}
