//! dualctl's configuration layer: the one schema of every scenario key,
//! everything a study needs, in TOML, so that a researcher can change the
//! robot, the trajectory, the controller or an experiment without writing
//! Rust. Every front-end (the CLI's flags, scenario files, Python and C)
//! sets these keys; each key's name, type, default, range, unit and doc is
//! stated once, on its field ([`schema`], [`sections`]). A key that a core
//! type holds (`robot.*`, `nominal.*`, the estimator, UKF, gains, `k_d` and
//! the weights of `[controller]`) is first checked by that type's
//! `validate()` in `dualctl_core`, keyed below the section
//! (`controller.q1[0]`): the core keeps its invariants. Then every numeric
//! key is checked against its range in the schema, which may be stricter
//! than the core's (a wheel's friction, not any finite number), and the
//! rules no range can state (pairs, waypoints, the run's length) are
//! checked by [`Scenario::validate`].
//!
//! Owns: the sections and their keys, validation, the [`Plan`]. Must not:
//! run anything, read files (the caller reads, with its caps), print.
//!
//! Every section and key is optional; a missing key takes the built-in
//! default (Section IV-A of the paper; Section IV-B for `[experiment]`).
//! Unknown keys are errors. [`Scenario::default_toml`] prints the complete
//! default file with every key commented, made from the schema
//! ([`schema::default_toml`]); [`schema::markdown`] the key table of the
//! documentation.
//!
//! A rejected value is a [`ConfigError`] carrying its *key path*
//! (`controller.q1[0]`, `experiment.lag_ms`), so a front-end can point at the
//! field (the CLI names the flag it came from, or the file, line and
//! column). [`Scenario::with_values`] sets keys by path, as every front-end
//! does for its overrides; [`Scenario::build`] turns a valid scenario into a
//! ready-to-run [`Plan`].

pub mod error;
mod file;
pub mod mujoco;
mod scenario;
pub mod schema;
pub mod sections;
#[cfg(test)]
mod tests;
mod text;

pub use crate::error::{show_number, ConfigError};
pub use file::{locate, FileError};
pub use scenario::{parse_fault, Plan, Scenario};
pub use sections::{
    ControllerSection, EffectsSection, ExperimentSection, MonteCarloSection, NominalSection,
    RobotSection, SimulationSection, TrajectorySection,
};
pub use text::{key_at, translate_serde, translate_toml_error};

use crate::error::need;

/// The longest run a scenario may ask for (s): ten hours.
pub const MAX_DURATION: f64 = 36_000.0;
/// The allowed number of Monte Carlo trials (inclusive).
pub const TRIALS: std::ops::RangeInclusive<u64> = 2..=1_000_000;
/// The allowed-range text of [`TRIALS`].
pub const TRIALS_ALLOWED: &str = "in [2, 1000000]";
/// The largest seed (`simulation.seed`, a study's `seed`, every
/// front-end's): `2^63 - 1`, the largest TOML integer, so that every seed
/// a run accepts can be written in a scenario file and read back. A seed
/// above it is refused everywhere with [`SEED_ALLOWED`] (never clamped).
pub const MAX_SEED: u64 = i64::MAX as u64;
/// The allowed-range text of a seed ([`MAX_SEED`]).
pub const SEED_ALLOWED: &str =
    "an integer in [0, 9223372036854775807] (2^63 - 1, the largest TOML integer)";

/// Checks seed `seed` of key `key` against [`MAX_SEED`].
pub fn check_seed(key: &str, seed: u64) -> Result<u64, ConfigError> {
    need(seed <= MAX_SEED, key, seed, SEED_ALLOWED)?;
    Ok(seed)
}

/// A setting's value as a resume refusal shows it (`journal has X, this
/// run Y`): a duration of `0` means the trajectory's (or the experiment
/// test's) own, and says it: `0 (the trajectory's 40 s)`. `scenario` is
/// the scenario the value belongs to, when known.
#[must_use]
pub fn shown_setting(key: &str, value: &str, scenario: Option<&Scenario>) -> String {
    let zero = value.trim().parse::<f64>().is_ok_and(|v| v == 0.0);
    match key {
        "trajectory.duration" if zero => {
            let own = scenario
                .and_then(|sc| sc.trajectory().ok())
                .map(|t| dualctl_core::ReferenceTrajectory::duration(&t));
            match own {
                Some(d) => format!("0 (the trajectory's {} s)", show_number(d)),
                None => "0 (the trajectory's own duration)".to_string(),
            }
        }
        "experiment.duration" if zero => "0 (40 s tracking, 20 s line test)".to_string(),
        _ => value.to_string(),
    }
}

/// Integer `v` of scenario key `key` as a TOML value, as every front-end
/// sets a count or a seed given as an unsigned number: a value above
/// `i64::MAX` (no TOML integer) is refused with the key's own range
/// ([`SEED_ALLOWED`] for a seed), never clamped.
pub fn integer_value(key: &str, v: u64) -> Result<toml::Value, ConfigError> {
    match i64::try_from(v) {
        Ok(i) => Ok(toml::Value::Integer(i)),
        Err(_) => Err(ConfigError {
            key: key.to_string(),
            value: v.to_string(),
            allowed: if key.ends_with("seed") {
                SEED_ALLOWED.to_string()
            } else {
                schema::find(key).map_or_else(
                    || "at most 9223372036854775807".to_string(),
                    schema::Key::allowed_text,
                )
            },
        }),
    }
}

/// `--threads`, and the `threads` of every study call: at least one worker,
/// and at most four per core of this machine (more would only add threads
/// that wait; a typo of `1000000000` would start one per trial until the
/// system refuses). Key `threads`.
pub fn check_threads(threads: Option<usize>) -> Result<Option<usize>, ConfigError> {
    let Some(n) = threads else {
        return Ok(None);
    };
    let cores = std::thread::available_parallelism().map_or(1, |c| c.get());
    let max = 4 * cores;
    need(
        (1..=max).contains(&n),
        "threads",
        n,
        &format!("in [1, {max}] (4 x the {cores} cores of this machine)"),
    )?;
    Ok(Some(n))
}

/// Study bound on `robot.d` and `nominal.d` (m): the core accepts any finite
/// offset of the centre of mass, but one more than 10 m from the axle is not
/// a mobile robot the model is meant for.
pub const MAX_D: f64 = 10.0;
/// Study bound on `robot.load_mass` and `randomisation.load_mass` (kg): the
/// core accepts any finite load `>= 0`, but a 1000 kg load is outside what
/// the model (a rigid point load on a small platform) is meant for.
pub const MAX_LOAD_MASS: f64 = 1000.0;
/// Study bound on `|robot.load_offset|` and `randomisation.load_offset` (m):
/// the core accepts any finite offset, the study a load on the platform.
pub const MAX_LOAD_OFFSET: f64 = 10.0;

/// Largest `|x|`, `|y|` of a waypoint (m): a 100 km course.
pub const MAX_WAYPOINT_DISTANCE: f64 = 1e5;

/// Every section of a scenario file, in file order, with its keys: the
/// schema ([`schema`]).
pub const SECTIONS: &[schema::Section] = &[
    schema::Section {
        path: "",
        doc: "Injected faults, KIND@T[,param=value...] (docs/reliability.md),\n\
              e.g. [\"spike@10,magnitude=40\", \"reset@20\"]. (A top-level key: it must come\n\
              before the first [section].)",
        keys: &[schema::Key {
            path: "faults",
            ty: "Vec<String>",
            doc: "injected faults, run in every command that simulates",
            allowed: schema::Allowed::Rule("a list of KIND@T[,param=value...], each starting before the run ends"),
        }],
    },
    schema::Section {
        path: "robot",
        doc: "the simulated robot, Table I (Neurobot without load), SI units",
        keys: RobotSection::KEYS,
    },
    schema::Section {
        path: "nominal",
        doc: "the model of the NTNA controller (the robot's geometry with these)",
        keys: NominalSection::KEYS,
    },
    schema::Section {
        path: "randomisation",
        doc: "per Monte Carlo trial: uniform draws in [lo, hi]",
        keys: sections::RANDOMISATION_KEYS,
    },
    schema::Section {
        path: "controller",
        doc: "the controllers (Section IV-A)",
        keys: ControllerSection::KEYS,
    },
    schema::Section {
        path: "trajectory",
        doc: "the reference trajectory",
        keys: TrajectorySection::KEYS,
    },
    schema::Section {
        path: "simulation",
        doc: "the run",
        keys: SimulationSection::KEYS,
    },
    schema::Section {
        path: "montecarlo",
        doc: "the Monte Carlo runs (Section IV-A)",
        keys: MonteCarloSection::KEYS,
    },
    schema::Section {
        path: "experiment",
        doc: "Section IV-B on the realistic Neurobot plant (dualctl experiment)",
        keys: ExperimentSection::KEYS,
    },
    schema::Section {
        path: "experiment.effects",
        doc: "realistic effects, each on (true) or off (false)",
        keys: EffectsSection::KEYS,
    },
    schema::Section {
        path: "mujoco",
        doc: "the MuJoCo plant of the Python package (python -m dualctl.mujoco); every dualctl command ignores it",
        keys: mujoco::MujocoSection::KEYS,
    },
];
