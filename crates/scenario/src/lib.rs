//! The one configuration schema: everything a study needs, in TOML, so that
//! a researcher can change the robot, the trajectory, the controller or an
//! experiment without writing Rust. Every front-end (the CLI's flags,
//! scenario files, and later Python and C) sets these keys; each key exists
//! once here. Its range and message exist once too: a key that a core type
//! holds (`robot.*`, `nominal.*`, the estimator, UKF, gains, `k_d` and the
//! weights of `[controller]`) is checked by that type's `validate()` in
//! `dualctl_core`, keyed below the section (`controller.q1[0]`); the others,
//! and the *study bounds* that are stricter than the core's ([`MAX_D`],
//! [`MAX_LOAD_MASS`], [`MAX_LOAD_OFFSET`]), are checked here
//! ([`Scenario::validate`]).
//!
//! Every section and key is optional; a missing key takes the built-in
//! default (Section IV-A of the paper; Section IV-B for `[experiment]`).
//! Unknown keys are errors. [`Scenario::default_toml`] prints the complete
//! default file with every key commented (`default.toml`, kept equal to
//! [`Scenario::default`] by a test).
//!
//! A rejected value is a [`ConfigError`] carrying its *key path*
//! (`controller.q1[0]`, `experiment.lag_ms`), so a front-end can point at the
//! field (the CLI names the flag it came from, or the file, line and
//! column). [`Scenario::with_values`] sets keys by path, as every front-end
//! does for its overrides; [`Scenario::build`] turns a valid scenario into a
//! ready-to-run [`Plan`].

pub mod error;
pub mod mujoco;

pub use crate::error::{show_number, ConfigError};
use dualctl_core::math::{Pose, Vec2};
use dualctl_core::{
    ComputedTorque, DualLaw, EstimatorConfig, Friction, KinematicGains, Mode, Robot, RobotParams,
    UkfParams,
};
use dualctl_sim::controllers::{ControllerSettings, NEURONS_ALLOWED, SUPPORTED_NEURONS};
use dualctl_sim::faults::Fault;
use dualctl_sim::plant::Integrator;
use dualctl_sim::run::{InitialSpeed, NoiseMode, SimConfig};
use dualctl_sim::trajectory::{DemandingParams, Spline, Trajectory, TrajectoryKind};
use dualctl_sim::trial::TrialRanges;
use dualctl_sim::SafetyPreset;
use serde::{Deserialize, Serialize};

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
                probe_allowed(key, toml::Value::Integer(i64::MAX))
                    .unwrap_or_else(|| "at most 9223372036854775807".to_string())
            },
        }),
    }
}

/// The allowed range of scenario key `key`, as the schema states it: the
/// error of the default scenario with `key = probe` (`None` if that
/// scenario is valid, does not deserialise, or fails on another key).
fn probe_allowed(key: &str, probe: toml::Value) -> Option<String> {
    let mut doc = toml::Value::try_from(Scenario::default()).ok()?;
    let mut node = &mut doc;
    let parts: Vec<&str> = key.split('.').collect();
    for (i, part) in parts.iter().enumerate() {
        let table = node.as_table_mut()?;
        if i + 1 == parts.len() {
            if !table.contains_key(*part) {
                return None;
            }
            table.insert((*part).to_string(), probe);
            break;
        }
        node = table.get_mut(*part)?;
    }
    let sc: Scenario = doc.try_into().ok()?;
    let e = sc.validate().err()?;
    let ours = e.key == key || e.key.starts_with(&format!("{key}["));
    ours.then_some(e.allowed)
}

/// The one translator of toml/serde messages into the schema's words: a
/// value of the wrong type, out of its type's range, of the wrong length,
/// an unknown name or key becomes `key = value: must be allowed` (the
/// key's own range when the schema has one: `controller.period = "x":
/// must be a number in (0, 1] s`). `value` is the value as written, or
/// empty when only the message knows it. `None` for a message that is not
/// about a value (a TOML syntax error), which is shown as it is.
#[must_use]
pub fn translate_serde(key: &str, value: &str, message: &str) -> Option<ConfigError> {
    let message = message.trim();
    let quoted = |s: &str| -> Vec<String> {
        s.split('`')
            .skip(1)
            .step_by(2)
            .map(|w| format!("\"{w}\""))
            .collect()
    };
    let (found, allowed) = if let Some(rest) = message
        .strip_prefix("invalid type: ")
        .or_else(|| message.strip_prefix("invalid value: "))
    {
        let (unexpected, expected) = rest.rsplit_once(", expected ")?;
        (shown_unexpected(unexpected), expected_words(key, expected))
    } else if let Some(rest) = message.strip_prefix("invalid length ") {
        let (n, expected) = rest.split_once(", expected ")?;
        let allowed = match expected.strip_prefix("an array of length ") {
            Some(len) => format!("an array of exactly {len} numbers"),
            None => expected.to_string(),
        };
        (format!("an array of {n}"), allowed)
    } else if let Some(rest) = message.strip_prefix("unknown variant ") {
        let (name, expected) = rest.split_once(", expected ")?;
        let names = quoted(expected);
        let allowed = if names.is_empty() {
            expected.to_string()
        } else {
            format!("one of {}", names.join(", "))
        };
        (quoted(name).join(""), allowed)
    } else if let Some(rest) = message.strip_prefix("unknown field ") {
        let (_, expected) = rest.split_once(", expected ")?;
        let section = key.rsplit_once('.').map_or("", |(s, _)| s);
        let within = if section.is_empty() {
            "a known key".to_string()
        } else {
            format!("a known key of [{section}]")
        };
        (
            String::new(),
            format!(
                "{within}: {} (see `dualctl scenario default`)",
                quoted(expected).join(", ")
            ),
        )
    } else if message.ends_with("value was too large") || message.contains("out of range") {
        (String::new(), expected_words(key, "u64"))
    } else if message.starts_with("wanted string or table") {
        // An option given as something else than its name: its names.
        let names = Scenario::default()
            .with_values([(key, toml::Value::String(String::new()))])
            .err()
            .filter(|e| e.key == key)
            .map_or_else(|| "one of its names (a string)".to_string(), |e| e.allowed);
        (String::new(), names)
    } else if message.starts_with("data did not match any variant") {
        (
            String::new(),
            "a value of the key's type (see `dualctl scenario default`)".to_string(),
        )
    } else {
        return None;
    };
    let value = if value.is_empty() {
        found
    } else {
        value.to_string()
    };
    Some(ConfigError {
        key: key.to_string(),
        value: if value.is_empty() { "?".into() } else { value },
        allowed,
    })
}

/// `string "x"` → `"x"`, ``integer `3` `` → `3`, `sequence` → `an array`.
fn shown_unexpected(u: &str) -> String {
    if let Some(s) = u.strip_prefix("string ") {
        return s.to_string();
    }
    if let Some((_, v)) = u.split_once('`') {
        return v.trim_end_matches('`').to_string();
    }
    match u {
        "sequence" => "an array".into(),
        "map" => "a table".into(),
        other => other.to_string(),
    }
}

/// What a serde `expected` names, in the schema's words, with the key's
/// own range when the schema states one.
fn expected_words(key: &str, expected: &str) -> String {
    // (probe value, the type's name, its words without a range of the key)
    let (probe, kind, words) = match expected {
        "f64" | "f32" => (Some(toml::Value::Float(f64::NAN)), "a number", "a number"),
        "u64" | "usize" | "i64" => {
            if key.ends_with("seed") {
                return SEED_ALLOWED.to_string();
            }
            (
                Some(toml::Value::Integer(i64::MAX)),
                "an integer",
                "an integer in [0, 9223372036854775807]",
            )
        }
        "u32" => (
            Some(toml::Value::Integer(i64::from(u32::MAX))),
            "an integer",
            "an integer in [0, 4294967295]",
        ),
        "a boolean" => (None, "", "true or false"),
        "a string" => (None, "", "a string"),
        "a sequence" => (None, "", "an array"),
        e if e.starts_with("struct ") => {
            (None, "", "a table of keys (see `dualctl scenario default`)")
        }
        e => return e.to_string(),
    };
    match probe.and_then(|p| probe_allowed(key, p)) {
        Some(range) if range.starts_with("an integer") || range.starts_with("a number") => range,
        Some(range) => format!("{kind} {range}"),
        None => words.to_string(),
    }
}

/// The key at byte `offset` of TOML text `text` (where a toml error's span
/// starts): the section of the nearest header above it and the name of the
/// nearest `name = ` line at or above it (`controller.period`); `None`
/// when no key line precedes the offset.
///
/// The key path is read from the parsed document's spans first, so a key
/// inside an inline table (`simulation = { seed = "x" }`) or a dotted key
/// (`simulation.seed = "x"`) is named in full (`simulation.seed`); text
/// the parser cannot read falls back to the nearest `name =` line.
#[must_use]
pub fn key_at(text: &str, offset: usize) -> Option<String> {
    if let Ok(doc) = toml::de::DeTable::parse(text) {
        if let Some(key) = spanned_key(doc.get_ref(), "", offset) {
            return Some(key);
        }
    }
    key_at_line(text, offset)
}

/// The path of the entry of `table` (below `path`) whose key or scalar
/// value spans `offset`; an array of scalars is one entry, an array of
/// tables is searched element by element (its entries are named without
/// an index, as the schema's keys are: `factor.key`).
fn spanned_key(table: &toml::de::DeTable<'_>, path: &str, offset: usize) -> Option<String> {
    use toml::de::DeValue;
    for (key, value) in table {
        let name = if path.is_empty() {
            key.get_ref().to_string()
        } else {
            format!("{path}.{}", key.get_ref())
        };
        if key.span().contains(&offset) {
            return Some(name);
        }
        match value.get_ref() {
            DeValue::Table(t) => {
                if let Some(k) = spanned_key(t, &name, offset) {
                    return Some(k);
                }
            }
            DeValue::Array(items)
                if items
                    .iter()
                    .any(|v| matches!(v.get_ref(), DeValue::Table(_))) =>
            {
                for item in items {
                    if let DeValue::Table(t) = item.get_ref() {
                        if let Some(k) = spanned_key(t, &name, offset) {
                            return Some(k);
                        }
                    }
                }
            }
            _ if value.span().contains(&offset) => return Some(name),
            _ => {}
        }
    }
    None
}

/// [`key_at`] from the text's lines alone: the section of the nearest
/// header above `offset` and the nearest `name = ` line at or above it.
fn key_at_line(text: &str, offset: usize) -> Option<String> {
    let mut section = String::new();
    let mut key = None;
    let mut start = 0;
    for line in text.split_inclusive('\n') {
        if start > offset {
            break;
        }
        let t = line.trim_start();
        if let Some(h) = t.strip_prefix('[') {
            section = h
                .trim_start_matches('[')
                .split(']')
                .next()
                .unwrap_or("")
                .trim()
                .to_string();
            key = None;
        } else if let Some((name, _)) = t.split_once('=') {
            let name = name.trim().trim_matches('"');
            let plain = !name.is_empty()
                && name
                    .bytes()
                    .all(|b| b.is_ascii_alphanumeric() || b == b'_' || b == b'-' || b == b'.');
            if plain {
                key = Some(if section.is_empty() {
                    name.to_string()
                } else {
                    format!("{section}.{name}")
                });
            }
        }
        start += line.len();
    }
    key
}

/// A toml parse error of file text `text` in the schema's words (see
/// [`translate_serde`]): the key at the error's span, with the value as
/// written there; `None` for a syntax error.
#[must_use]
pub fn translate_toml_error(text: &str, e: &toml::de::Error) -> Option<ConfigError> {
    let span = e.span()?;
    let key = key_at(text, span.start)?;
    let written = text.get(span.clone()).unwrap_or("").trim();
    let message = e.message();
    // An unknown field's span is the key itself; its value is on its line.
    if message.trim_start().starts_with("unknown field ") {
        let name = message.split('`').nth(1).unwrap_or(written);
        let section = key.rsplit_once('.').map_or("", |(s, _)| s);
        let full = if key.ends_with(&format!(".{name}")) || key == name {
            key.clone()
        } else if section.is_empty() {
            name.to_string()
        } else {
            format!("{section}.{name}")
        };
        return translate_serde(&full, "", message).map(|mut c| {
            c.value = value_on_line(text, span.start).unwrap_or_else(|| "?".into());
            c
        });
    }
    let shown = if written.len() > 80 { "" } else { written };
    translate_serde(&key, shown, message)
}

/// The value of the `key = value` line holding byte `offset`.
fn value_on_line(text: &str, offset: usize) -> Option<String> {
    let start = text[..offset.min(text.len())]
        .rfind('\n')
        .map_or(0, |i| i + 1);
    let line = text[start..].lines().next()?;
    let (_, v) = line.split_once('=')?;
    let v = v.trim();
    (!v.is_empty() && v.len() <= 80).then(|| v.to_string())
}

/// The simulated robot (Table I, SI units) and its load.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
#[allow(non_snake_case, missing_docs)]
pub struct RobotSection {
    pub r: f64,
    pub b: f64,
    pub d: f64,
    pub m_c: f64,
    pub m_w: f64,
    pub I_c: f64,
    pub I_w: f64,
    pub I_m: f64,
    /// Viscous friction `[F_r, F_l]` (N m s/rad).
    #[serde(deserialize_with = "dualctl_sim::fixed::array")]
    pub friction: [f64; 2],
    /// Point load (kg) and its offset from `P_o` (m).
    pub load_mass: f64,
    /// Offset of the load (m).
    pub load_offset: f64,
}

impl Default for RobotSection {
    fn default() -> Self {
        let p = RobotParams::neurobot();
        Self {
            r: p.r,
            b: p.b,
            d: p.d,
            m_c: p.m_c,
            m_w: p.m_w,
            I_c: p.I_c,
            I_w: p.I_w,
            I_m: p.I_m,
            friction: [0.25, 0.25],
            load_mass: 0.0,
            load_offset: 0.0,
        }
    }
}

/// The model of the NTNA controller.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
#[allow(non_snake_case, missing_docs)]
pub struct NominalSection {
    pub d: f64,
    pub m_c: f64,
    pub I_c: f64,
    #[serde(deserialize_with = "dualctl_sim::fixed::array")]
    pub friction: [f64; 2],
}

impl Default for NominalSection {
    fn default() -> Self {
        let n = Robot::nominal();
        Self {
            d: n.params.d,
            m_c: n.params.m_c,
            I_c: n.params.I_c,
            friction: [n.friction.right, n.friction.left],
        }
    }
}

/// Controller settings.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ControllerSection {
    /// Control period `T` (s).
    pub period: f64,
    /// Hidden neurons `L`.
    pub neurons: usize,
    /// `P₀ = p0 I`.
    pub p0: f64,
    /// `Q_ρ = q_rho I`.
    pub q_rho: f64,
    /// `R_ε = r_eps I`.
    pub r_eps: f64,
    /// Diagonal of `Q₁`.
    #[serde(deserialize_with = "dualctl_sim::fixed::array")]
    pub q1: [f64; 2],
    /// Diagonal of `Q₂`.
    #[serde(deserialize_with = "dualctl_sim::fixed::array")]
    pub q2: [f64; 2],
    /// UKF `α`.
    pub alpha: f64,
    /// UKF `β`.
    pub beta: f64,
    /// UKF `κ`.
    pub kappa: f64,
    /// Kanayama `k₁` (1/s).
    pub k1: f64,
    /// Kanayama `k₂` (1/m²).
    pub k2: f64,
    /// Kanayama `k₃` (1/m).
    pub k3: f64,
    /// Computed-torque `k_d`.
    pub k_d: f64,
    /// Variance of `ẑ₀`.
    pub z0_variance: f64,
    /// Mean of each entry of `ẑ₀`.
    pub z0_mean: f64,
    /// Dual mode's `Q₃ = q3_ratio · Q₁`.
    pub q3_ratio: f64,
    /// Protection layers.
    pub safety: SafetyPreset,
    /// Per-wheel torque limit (N m; 0 = none).
    pub torque_limit: f64,
    /// A torque held while samples are rejected becomes zero after this (s).
    pub hold_timeout: f64,
    /// Consecutive rejected timestamps before the controller re-anchors on
    /// the new clock.
    pub resync_after: u32,
    /// Zero torque after this long without a trusted sample (s; 0 = off).
    pub blind_stop: f64,
    /// Threshold (nats) of the gradual-change detector's CUSUM (`inf`: off).
    pub change_threshold: f64,
}

impl Default for ControllerSection {
    fn default() -> Self {
        let c = ControllerSettings::default();
        Self {
            period: c.period,
            neurons: c.neurons,
            p0: c.estimator.p0,
            q_rho: c.estimator.q_rho,
            r_eps: c.estimator.r_eps,
            q1: [c.q1[0], c.q1[1]],
            q2: [c.q2[0], c.q2[1]],
            alpha: c.ukf.alpha,
            beta: c.ukf.beta,
            kappa: c.ukf.kappa,
            k1: c.gains.k1,
            k2: c.gains.k2,
            k3: c.gains.k3,
            k_d: c.k_d,
            z0_variance: c.z0_variance,
            z0_mean: c.z0_mean,
            q3_ratio: c.q3_ratio,
            safety: SafetyPreset::Paper,
            torque_limit: 0.0,
            hold_timeout: c.hold_timeout,
            resync_after: c.resync_after,
            blind_stop: c.blind_stop.unwrap_or(0.0),
            change_threshold: c.safety.change_threshold,
        }
    }
}

impl ControllerSection {
    /// `blind_stop` as the core takes it: 0 is off (`None`); a negative or
    /// NaN value is kept, for the core's range check to name it.
    fn blind_stop_setting(&self) -> Option<f64> {
        (self.blind_stop != 0.0).then_some(self.blind_stop)
    }
}

/// The reference trajectory.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct TrajectorySection {
    /// Which trajectory.
    pub kind: TrajectoryKind,
    /// Duration (s; 0 = the trajectory's own).
    pub duration: f64,
    /// Demanding: initial speed (m/s).
    pub v0: f64,
    /// Demanding: peak speed (m/s).
    pub v_max: f64,
    /// Demanding: ramp time (s).
    pub ramp: f64,
    /// Demanding: speed modulation period (s).
    pub speed_period: f64,
    /// Demanding: peak curvature (1/m).
    pub kappa_max: f64,
    /// Demanding: curvature period (s).
    pub curvature_period: f64,
    /// Line and circle: speed (m/s).
    pub speed: f64,
    /// Circle: radius (m).
    pub radius: f64,
    /// Figure-eight: half width `a` (m).
    pub size: f64,
    /// Figure-eight: period (s).
    pub period: f64,
    /// Waypoints `[t, x, y]` (s, m, m), strictly increasing `t`.
    #[serde(deserialize_with = "dualctl_sim::fixed::arrays")]
    pub waypoints: Vec<[f64; 3]>,
}

impl Default for TrajectorySection {
    fn default() -> Self {
        let d = DemandingParams::default();
        Self {
            kind: TrajectoryKind::Demanding,
            duration: 0.0,
            v0: d.v0,
            v_max: d.v_max,
            ramp: d.ramp,
            speed_period: d.speed_period,
            kappa_max: d.kappa_max,
            curvature_period: d.curvature_period,
            speed: 0.0,
            radius: 1.5,
            size: 2.0,
            period: 30.0,
            waypoints: Vec::new(),
        }
    }
}

/// Run settings.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SimulationSection {
    /// Seed.
    pub seed: u64,
    /// Noise standard deviation (rad/s).
    pub noise_std: f64,
    /// Noise placement.
    pub noise_mode: NoiseMode,
    /// RK4 substeps per period.
    pub substeps: usize,
    /// Initial tracking error `[Δx, Δy, Δφ]`.
    #[serde(deserialize_with = "dualctl_sim::fixed::array")]
    pub initial_error: [f64; 3],
    /// The robot's wheel speeds at `t = 0`.
    pub initial_speed: InitialSpeed,
    /// Wheel speed beyond which a run has diverged (rad/s).
    pub divergence_speed: f64,
}

impl Default for SimulationSection {
    fn default() -> Self {
        let d = SimConfig::default();
        Self {
            seed: d.seed,
            noise_std: d.noise_std,
            noise_mode: d.noise_mode,
            substeps: d.integrator.substeps,
            initial_error: [0.0; 3],
            initial_speed: d.initial_speed,
            divergence_speed: d.divergence_speed,
        }
    }
}

/// Monte Carlo settings.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct MonteCarloSection {
    /// Number of trials.
    pub trials: u64,
}

impl Default for MonteCarloSection {
    fn default() -> Self {
        Self { trials: 500 }
    }
}

/// A complete scenario.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Scenario {
    /// The simulated robot.
    pub robot: RobotSection,
    /// The NTNA model.
    pub nominal: NominalSection,
    /// Monte Carlo randomisation.
    pub randomisation: TrialRanges,
    /// Controller settings.
    pub controller: ControllerSection,
    /// Reference trajectory.
    pub trajectory: TrajectorySection,
    /// Run settings.
    pub simulation: SimulationSection,
    /// Monte Carlo settings.
    pub montecarlo: MonteCarloSection,
    /// The Section IV-B experiments on the realistic plant.
    pub experiment: ExperimentSection,
    /// Faults, `KIND@T[,param=value...]`.
    pub faults: Vec<String>,
    /// The MuJoCo plant of the Python package (issue 16; see
    /// [`crate::mujoco`]); ignored by every CLI command, not written when
    /// it is the default.
    #[serde(skip_serializing_if = "crate::mujoco::MujocoSection::is_default")]
    pub mujoco: crate::mujoco::MujocoSection,
}

/// Which realistic effects of the Section IV-B plant are on (all by default).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct EffectsSection {
    /// The inner torque loop's first-order lag.
    pub lag: bool,
    /// The ±torque-limit saturation.
    pub saturation: bool,
    /// The back-EMF (supply voltage) limit.
    pub back_emf: bool,
    /// Coulomb wheel friction.
    pub coulomb: bool,
    /// Quantised encoder speeds.
    pub encoder: bool,
    /// The true robot differs from the nominal one.
    pub mismatch: bool,
}

impl Default for EffectsSection {
    fn default() -> Self {
        let e = dualctl_sim::realistic::RealisticEffects::ALL;
        Self {
            lag: e.torque_lag,
            saturation: e.saturation,
            back_emf: e.back_emf,
            coulomb: e.coulomb_friction,
            encoder: e.encoder,
            mismatch: e.parameter_mismatch,
        }
    }
}

/// The Section IV-B experiments (`dualctl experiment`): the realistic
/// Neurobot plant and the two tests. The controllers use Section IV-B's
/// settings (`T = 5 ms`, the experiment's UKF weights, see
/// `dualctl_sim::experiment`) with the network size and protection layers
/// given here.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ExperimentSection {
    /// Hidden neurons `L` of the controllers' MLP.
    pub neurons: usize,
    /// Protection layers of the adaptive controllers.
    pub safety: SafetyPreset,
    /// Seeds `seed .. seed + seeds − 1` are run for the per-seed summaries.
    pub seeds: u64,
    /// Duration (s; 0 = 40 for tracking, 20 for the line test).
    pub duration: f64,
    /// Line test: instant of the estimator reset (s).
    pub reset_time: f64,
    /// Line test: variance of each entry of the reset `ẑ`.
    pub reset_variance: f64,
    /// Tracking test: `p_r(0) − p(0)` `[Δx, Δy, Δφ]` (m, m, rad).
    #[serde(deserialize_with = "dualctl_sim::fixed::array")]
    pub initial_error: [f64; 3],
    /// Tracking test: peak speed of the scaled demanding trajectory (m/s).
    pub v_max: f64,
    /// Torque saturation at each wheel (N m).
    pub torque_limit: f64,
    /// Time constant of the inner torque loop (ms).
    pub lag_ms: f64,
    /// Coulomb friction `[F_C,r, F_C,l]` (N m).
    #[serde(deserialize_with = "dualctl_sim::fixed::array")]
    pub coulomb: [f64; 2],
    /// Encoder counting mode.
    pub encoder_mode: dualctl_sim::realistic::EncoderMode,
    /// What the controllers are told about the applied torque.
    pub applied_torque: dualctl_sim::experiment::AppliedTorqueReport,
    /// Extra white noise on each measured wheel speed (rad/s).
    pub speed_noise_std: f64,
    /// Which realistic effects are on.
    pub effects: EffectsSection,
}

impl Default for ExperimentSection {
    fn default() -> Self {
        let p = dualctl_sim::realistic::RealisticConfig::default();
        let line = dualctl_sim::experiment::LineResetConfig::new(0);
        let track = dualctl_sim::experiment::TrackingConfig::new(0);
        Self {
            neurons: 5,
            safety: SafetyPreset::Paper,
            seeds: 1,
            duration: 0.0,
            reset_time: line.reset_time,
            reset_variance: line.reset_variance,
            initial_error: [
                track.initial_error[0],
                track.initial_error[1],
                track.initial_error[2],
            ],
            v_max: track.trajectory.v_max,
            torque_limit: p.torque_limit,
            lag_ms: p.lag_time_constant * 1e3,
            coulomb: [p.coulomb.0, p.coulomb.1],
            encoder_mode: p.encoder_mode,
            applied_torque: dualctl_sim::experiment::AppliedTorqueReport::MeanDelivered,
            speed_noise_std: 0.0,
            effects: EffectsSection::default(),
        }
    }
}

impl ExperimentSection {
    /// Checks every key of the section (`experiment.…`).
    pub fn validate(&self) -> Result<(), ConfigError> {
        need(
            SUPPORTED_NEURONS.contains(&self.neurons),
            "experiment.neurons",
            self.neurons,
            NEURONS_ALLOWED,
        )?;
        need(
            (1..=10_000).contains(&self.seeds),
            "experiment.seeds",
            self.seeds,
            "in [1, 10000]",
        )?;
        need(
            nonneg(self.duration) && self.duration <= MAX_DURATION,
            "experiment.duration",
            self.duration,
            "in [0, 36000] s (0 = 40 s tracking, 20 s line test)",
        )?;
        need(
            self.reset_time > 0.0 && self.reset_time <= MAX_DURATION,
            "experiment.reset_time",
            self.reset_time,
            "in (0, duration) s",
        )?;
        need(
            self.reset_variance > 0.0 && self.reset_variance <= 10.0,
            "experiment.reset_variance",
            self.reset_variance,
            "in (0, 10]",
        )?;
        let e = self.initial_error;
        need(
            e.iter().all(|v| v.is_finite()) && e[0].abs() <= 10.0 && e[1].abs() <= 10.0,
            "experiment.initial_error",
            format!("{},{},{}", e[0], e[1], e[2]),
            "finite, |dx|, |dy| at most 10 m",
        )?;
        need(
            self.v_max > 0.0 && self.v_max <= 2.0,
            "experiment.v_max",
            self.v_max,
            "in (0, 2] m/s",
        )?;
        need(
            self.torque_limit > 0.0 && self.torque_limit <= 1000.0,
            "experiment.torque_limit",
            self.torque_limit,
            "in (0, 1000] N m",
        )?;
        need(
            self.lag_ms > 0.0 && self.lag_ms <= 100.0,
            "experiment.lag_ms",
            self.lag_ms,
            "in (0, 100] ms",
        )?;
        for v in self.coulomb {
            need(
                (0.0..=10.0).contains(&v),
                "experiment.coulomb",
                v,
                "in [0, 10] N m for each wheel",
            )?;
        }
        need(
            (0.0..=1.0).contains(&self.speed_noise_std),
            "experiment.speed_noise_std",
            self.speed_noise_std,
            "in [0, 1] rad/s",
        )?;
        Ok(())
    }

    /// Checks what only the line test needs: the reset within its duration.
    pub fn validate_line_test(&self) -> Result<(), ConfigError> {
        let line_duration = self.line_duration();
        need(
            self.reset_time > 0.0 && self.reset_time < line_duration,
            "experiment.reset_time",
            self.reset_time,
            &format!("in (0, {line_duration}) s (the duration)"),
        )
    }

    /// The tracking test's duration (s).
    #[must_use]
    pub fn tracking_duration(&self) -> f64 {
        if self.duration > 0.0 {
            self.duration
        } else {
            40.0
        }
    }

    /// The line test's duration (s).
    #[must_use]
    pub fn line_duration(&self) -> f64 {
        if self.duration > 0.0 {
            self.duration
        } else {
            20.0
        }
    }

    /// The realistic effects.
    #[must_use]
    pub fn effects(&self) -> dualctl_sim::realistic::RealisticEffects {
        let e = &self.effects;
        dualctl_sim::realistic::RealisticEffects {
            torque_lag: e.lag,
            saturation: e.saturation,
            back_emf: e.back_emf,
            coulomb_friction: e.coulomb,
            encoder: e.encoder,
            parameter_mismatch: e.mismatch,
        }
    }
}

/// A valid scenario turned into what the simulator needs: the ready-to-run
/// settings of every command.
#[derive(Debug, Clone)]
pub struct Plan {
    /// The scenario it was built from.
    pub scenario: Scenario,
    /// The simulated robot.
    pub robot: Robot,
    /// Controller settings.
    pub settings: ControllerSettings,
    /// The reference trajectory.
    pub trajectory: Trajectory,
    /// The run settings (duration: the trajectory's).
    pub sim: SimConfig,
    /// The Monte Carlo randomisation.
    pub ranges: TrialRanges,
    /// The injected faults.
    pub faults: Vec<Fault>,
}

/// How a rejected value is shown: [`show_number`] for floats, as written
/// otherwise.
trait Shown {
    fn shown(&self) -> String;
}

impl Shown for f64 {
    fn shown(&self) -> String {
        show_number(*self)
    }
}

macro_rules! shown_as_display {
    ($($t:ty),*) => {$(
        impl Shown for $t {
            fn shown(&self) -> String {
                self.to_string()
            }
        }
    )*};
}
shown_as_display!(u64, usize, u32, String, &str, &String);

fn err(key: &str, value: impl Shown, allowed: &str) -> ConfigError {
    ConfigError {
        key: key.to_string(),
        value: value.shown(),
        allowed: allowed.to_string(),
    }
}

fn need(ok: bool, key: &str, value: impl Shown, allowed: &str) -> Result<(), ConfigError> {
    if ok {
        Ok(())
    } else {
        Err(err(key, value, allowed))
    }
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

/// A *study bound*: the physical range of a numeric key, stricter than the
/// core's range of validity (the core accepts any finite friction, the study
/// a wheel's). Every numeric key of a scenario has either such a bound, a
/// range of its own in [`Scenario::validate`], or a core range that is
/// already bounded (`k_d`, `q3_ratio`, …), so that no absurd value (a
/// friction of `1e308`, `P₀ = 1e300`, `α = 1e-300`) runs.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StudyBound {
    /// The key path (`robot.friction`; every entry of an array is checked,
    /// and an error names the entry: `robot.friction[1]`).
    pub key: &'static str,
    /// Smallest allowed value (inclusive; the core's own check excludes it
    /// where the range is open, e.g. `r > 0`).
    pub lo: f64,
    /// Largest allowed value (inclusive).
    pub hi: f64,
    /// The whole allowed range as the error states it (core range included).
    pub allowed: &'static str,
}

const fn bound(key: &'static str, lo: f64, hi: f64, allowed: &'static str) -> StudyBound {
    StudyBound {
        key,
        lo,
        hi,
        allowed,
    }
}

/// The study bounds of [`Scenario::validate`], checked after the core's
/// ranges (so a negative mass is named by the core's `> 0 kg`, a mass of
/// `1e9` kg by the bound). The bounds are generous: ten to a thousand
/// times the Neurobot's values, so that a sweep can explore but a typo
/// cannot run.
pub const STUDY_BOUNDS: &[StudyBound] = &[
    bound("robot.r", 0.0, 1.0, "in (0, 1] m"),
    bound("robot.b", 0.0, 5.0, "in (0, 5] m"),
    bound("robot.m_c", 0.0, 1000.0, "in (0, 1000] kg"),
    bound("robot.m_w", 0.0, 100.0, "in [0, 100] kg"),
    bound("robot.I_c", 0.0, 1000.0, "in (0, 1000] kg m^2"),
    bound("robot.I_w", 0.0, 10.0, "in [0, 10] kg m^2"),
    bound("robot.I_m", 0.0, 10.0, "in [0, 10] kg m^2"),
    bound("robot.friction", 0.0, 100.0, "in [0, 100] N m s/rad"),
    bound("nominal.m_c", 0.0, 1000.0, "in (0, 1000] kg"),
    bound("nominal.I_c", 0.0, 1000.0, "in (0, 1000] kg m^2"),
    bound("nominal.friction", 0.0, 100.0, "in [0, 100] N m s/rad"),
    bound(
        "randomisation.friction",
        0.0,
        100.0,
        "in [0, 100] N m s/rad",
    ),
    bound("controller.p0", 0.0, 1e4, "in (0, 1e4]"),
    bound("controller.q_rho", 0.0, 100.0, "in [0, 100]"),
    bound("controller.r_eps", 0.0, 100.0, "in (0, 100]"),
    bound("controller.q1", 0.0, 1e6, "in (0, 1e6]"),
    bound("controller.q2", 0.0, 1e6, "in [0, 1e6]"),
    bound("controller.alpha", 1e-4, 1.0, "in [1e-4, 1]"),
    bound("controller.beta", 0.0, 10.0, "in [0, 10]"),
    bound("controller.kappa", f64::NEG_INFINITY, 100.0, "in (-N, 100]"),
    bound("controller.k1", 0.0, 1000.0, "in (0, 1000] 1/s"),
    bound("controller.k2", 0.0, 1000.0, "in (0, 1000] 1/m^2"),
    bound("controller.k3", 0.0, 1000.0, "in (0, 1000] 1/m"),
    bound("controller.z0_variance", 0.0, 100.0, "in [0, 100]"),
    bound(
        "controller.torque_limit",
        0.0,
        1e4,
        "in [0, 1e4] N m (0 = none)",
    ),
    bound("trajectory.v0", 0.0, 10.0, "in [0, 10] m/s"),
    bound("trajectory.v_max", 0.0, 10.0, "in (0, 10] m/s"),
    bound(
        "trajectory.ramp",
        dualctl_sim::trajectory::MIN_TIME_SCALE,
        MAX_DURATION,
        "in [0.1, 36000] s",
    ),
    bound(
        "trajectory.speed_period",
        dualctl_sim::trajectory::MIN_TIME_SCALE,
        MAX_DURATION,
        "in [0.1, 36000] s",
    ),
    bound("trajectory.kappa_max", -100.0, 100.0, "in [-100, 100] 1/m"),
    bound(
        "trajectory.curvature_period",
        dualctl_sim::trajectory::MIN_TIME_SCALE,
        MAX_DURATION,
        "in [0.1, 36000] s",
    ),
    bound(
        "trajectory.speed",
        0.0,
        10.0,
        "in [0, 10] m/s (0 = the built-in speed)",
    ),
    bound(
        "trajectory.radius",
        dualctl_sim::trajectory::MIN_SIZE,
        1e4,
        "in [0.01, 1e4] m",
    ),
    bound(
        "trajectory.size",
        dualctl_sim::trajectory::MIN_SIZE,
        1e4,
        "in [0.01, 1e4] m",
    ),
    bound(
        "trajectory.period",
        dualctl_sim::trajectory::MIN_TIME_SCALE,
        MAX_DURATION,
        "in [0.1, 36000] s",
    ),
    bound("simulation.noise_std", 0.0, 10.0, "in [0, 10] rad/s"),
];

/// Largest `|x|`, `|y|` of a waypoint (m): a 100 km course.
pub const MAX_WAYPOINT_DISTANCE: f64 = 1e5;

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

/// Checks `doc`'s values against [`STUDY_BOUNDS`].
fn check_study_bounds(doc: &toml::Value) -> Result<(), ConfigError> {
    for b in STUDY_BOUNDS {
        let mut node = Some(doc);
        for part in b.key.split('.') {
            node = node.and_then(|n| n.get(part));
        }
        let in_range = |v: f64| v >= b.lo && v <= b.hi;
        match node {
            Some(toml::Value::Array(items)) => {
                for (i, item) in items.iter().enumerate() {
                    if let Some(v) = number(item) {
                        need(in_range(v), &format!("{}[{i}]", b.key), v, b.allowed)?;
                    }
                }
            }
            Some(item) => {
                if let Some(v) = number(item) {
                    need(in_range(v), b.key, v, b.allowed)?;
                }
            }
            None => {}
        }
    }
    Ok(())
}

fn number(v: &toml::Value) -> Option<f64> {
    match v {
        toml::Value::Float(f) => Some(*f),
        toml::Value::Integer(i) => Some(*i as f64),
        _ => None,
    }
}

/// The study bound [`MAX_D`] on a centre-of-mass offset (the core has
/// already required it finite).
fn study_d(key: &str, d: f64) -> Result<(), ConfigError> {
    need(d.abs() <= MAX_D, key, d, "in [-10, 10] m")
}

fn pos(v: f64) -> bool {
    v > 0.0 && v.is_finite()
}

fn nonneg(v: f64) -> bool {
    v >= 0.0 && v.is_finite()
}

impl Scenario {
    /// The calibrated reading of the paper's simulation
    /// (`examples/scenarios/paper-calibrated.toml`, kept equal by a test):
    /// the defaults, with the demanding trajectory starting at
    /// `v0 = 2 m/s` and the robot at the reference's speed at `t = 0`.
    /// Only settings the paper leaves open differ from the defaults; the
    /// calibration studies in `examples/studies/` chose them (README, "Why
    /// UT does not beat EKF here, and when it does").
    #[must_use]
    pub fn paper_calibrated() -> Self {
        let mut s = Self::default();
        s.trajectory.v0 = 2.0;
        s.simulation.initial_speed = InitialSpeed::Reference;
        s
    }

    /// Validates the scenario and builds every object a run needs.
    pub fn build(&self) -> Result<Plan, ConfigError> {
        self.validate()?;
        let trajectory = self.trajectory()?;
        let sim = self.sim_config(dualctl_core::ReferenceTrajectory::duration(&trajectory));
        Ok(Plan {
            scenario: self.clone(),
            robot: self.robot()?,
            settings: self.controller_settings()?,
            trajectory,
            sim,
            ranges: self.ranges(),
            faults: self.faults()?,
        })
    }

    /// This scenario with the keys `path = value` set (paths as in the file,
    /// `section.key`, or `key` for top-level keys), as every front-end's
    /// overrides are applied; the result is *not* validated (see
    /// [`validate`](Self::validate)). An unknown key or a value of the wrong
    /// type is an error naming the key.
    pub fn with_values<'a>(
        &self,
        values: impl IntoIterator<Item = (&'a str, toml::Value)>,
    ) -> Result<Self, ConfigError> {
        let values: Vec<(&str, toml::Value)> = values.into_iter().collect();
        let mut doc = self.to_doc()?;
        for (path, value) in values.iter().cloned() {
            let shown = value.to_string();
            let mut node = &mut doc;
            let parts: Vec<&str> = path.split('.').collect();
            for (i, part) in parts.iter().enumerate() {
                let table = node
                    .as_table_mut()
                    .ok_or_else(|| err(path, &shown, "a known key"))?;
                if i + 1 == parts.len() {
                    if !table.contains_key(*part) {
                        return Err(err(
                            path,
                            &shown,
                            "a known key (see `dualctl scenario default`)",
                        ));
                    }
                    table.insert((*part).to_string(), value.clone());
                    break;
                }
                node = table.get_mut(*part).ok_or_else(|| {
                    err(path, &shown, "a known key (see `dualctl scenario default`)")
                })?;
            }
        }
        doc.try_into().map_err(|e: toml::de::Error| {
            let msg = e.message().trim().to_string();
            // The value that fails: the first that fails alone.
            let failing = values.iter().find(|(path, value)| {
                values.len() == 1 || self.with_values([(*path, value.clone())]).is_err()
            });
            let (key, shown) = failing.map_or(("scenario".to_string(), String::new()), |(p, v)| {
                ((*p).to_string(), v.to_string())
            });
            translate_serde(&key, &shown, &msg).unwrap_or_else(|| err(&key, shown, &msg))
        })
    }

    /// The scenario as a TOML document (its seed checked first: a seed
    /// above [`MAX_SEED`] is no TOML integer).
    fn to_doc(&self) -> Result<toml::Value, ConfigError> {
        check_seed("simulation.seed", self.simulation.seed)?;
        toml::Value::try_from(self).map_err(|e| {
            let msg = e.to_string();
            translate_serde("scenario", "", &msg).unwrap_or_else(|| err("scenario", "?", &msg))
        })
    }

    /// Parses a TOML document (syntax and unknown keys only; see [`validate`](Self::validate)).
    pub fn from_toml(text: &str) -> Result<Self, toml::de::Error> {
        toml::from_str(text)
    }

    /// Checks every value against its allowed range; the error names the key.
    ///
    /// The ranges of the core's types are the core's: the robot's and the
    /// NTNA model's fields ([`RobotParams::validate`], [`Friction::validate`],
    /// the load of [`RobotParams::with_point_load`]), the estimator
    /// ([`EstimatorConfig::validate`]), the UKF ([`UkfParams::validate`] for
    /// `N = 5 L + 2`), the Kanayama gains ([`KinematicGains::validate`]),
    /// `k_d` ([`ComputedTorque::validate_k_d`]) and the law's weights
    /// ([`DualLaw::validate_weights`]); their errors are keyed below the
    /// section (`controller.q1[0]`, `robot.friction[1]`). What is checked
    /// here is the scenario's own: the study bounds ([`MAX_D`],
    /// [`MAX_LOAD_MASS`], [`MAX_LOAD_OFFSET`]) and the keys no core type
    /// holds.
    pub fn validate(&self) -> Result<(), ConfigError> {
        check_seed("simulation.seed", self.simulation.seed)?;
        self.validate_robot()?;
        self.validate_nominal()?;
        let rz = &self.randomisation;
        need(
            rz.load_mass[0] >= 0.0
                && rz.load_mass[0] <= rz.load_mass[1]
                && rz.load_mass[1] <= MAX_LOAD_MASS,
            "randomisation.load_mass",
            format!("{:?}", rz.load_mass),
            "[lo, hi] with 0 <= lo <= hi <= 1000 kg",
        )?;
        need(
            rz.load_offset[0] <= rz.load_offset[1]
                && rz.load_offset[0] >= -MAX_LOAD_OFFSET
                && rz.load_offset[1] <= MAX_LOAD_OFFSET,
            "randomisation.load_offset",
            format!("{:?}", rz.load_offset),
            "[lo, hi] with -10 <= lo <= hi <= 10 m",
        )?;
        need(
            rz.friction[0] >= 0.0 && rz.friction[0] <= rz.friction[1] && rz.friction[1].is_finite(),
            "randomisation.friction",
            format!("{:?}", rz.friction),
            "[lo, hi] with 0 <= lo <= hi",
        )?;
        let c = &self.controller;
        need(
            c.period > 0.0 && c.period <= 1.0,
            "controller.period",
            c.period,
            "in (0, 1] s",
        )?;
        need(
            SUPPORTED_NEURONS.contains(&c.neurons),
            "controller.neurons",
            c.neurons,
            NEURONS_ALLOWED,
        )?;
        self.controller_checks().map_err(|e| {
            let mut e = ConfigError::from_core("controller", e);
            if e.key == "controller.kappa" {
                // The core states `> -N`; the scenario knows `N`.
                e.allowed = "> -N = -(5 L + 2)".to_string();
            }
            e
        })?;
        need(
            nonneg(c.z0_variance),
            "controller.z0_variance",
            c.z0_variance,
            ">= 0",
        )?;
        need(
            c.z0_mean.is_finite() && c.z0_mean.abs() <= 10.0,
            "controller.z0_mean",
            c.z0_mean,
            "in [-10, 10]",
        )?;
        need(
            (-1.0..=0.0).contains(&c.q3_ratio),
            "controller.q3_ratio",
            c.q3_ratio,
            "in [-1, 0] (-1 = HCE, 0 = cautious)",
        )?;
        need(
            nonneg(c.torque_limit),
            "controller.torque_limit",
            c.torque_limit,
            ">= 0 N m (0 = none)",
        )?;
        let t = &self.trajectory;
        need(
            nonneg(t.duration) && t.duration <= MAX_DURATION,
            "trajectory.duration",
            t.duration,
            "in [0, 36000] s (0 = the trajectory's own)",
        )?;
        match t.kind {
            TrajectoryKind::Demanding => {
                need(nonneg(t.v0), "trajectory.v0", t.v0, ">= 0 m/s")?;
                need(pos(t.v_max), "trajectory.v_max", t.v_max, "> 0 m/s")?;
                // ramp, speed_period, curvature_period: STUDY_BOUNDS
                // (at least MIN_TIME_SCALE, for every kind).
                need(
                    t.kappa_max.is_finite(),
                    "trajectory.kappa_max",
                    t.kappa_max,
                    "finite (1/m)",
                )?;
            }
            TrajectoryKind::Line | TrajectoryKind::Circle => {
                need(
                    nonneg(t.speed),
                    "trajectory.speed",
                    t.speed,
                    ">= 0 m/s (0 = the built-in speed)",
                )?;
                // radius: STUDY_BOUNDS (at least MIN_SIZE).
            }
            TrajectoryKind::FigureEight => {
                // size, period: STUDY_BOUNDS (at least MIN_SIZE, MIN_TIME_SCALE).
            }
            TrajectoryKind::Waypoints => {
                for (i, w) in t.waypoints.iter().enumerate() {
                    need(
                        w[0] <= MAX_DURATION,
                        "trajectory.waypoints",
                        format!("t = {} (point {i})", w[0]),
                        "t in [0, 36000] s",
                    )?;
                    need(
                        w[1].abs() <= MAX_WAYPOINT_DISTANCE && w[2].abs() <= MAX_WAYPOINT_DISTANCE,
                        "trajectory.waypoints",
                        format!("[{}, {}] (point {i})", w[1], w[2]),
                        "x, y in [-1e5, 1e5] m",
                    )?;
                    if let Some(p) = i.checked_sub(1).map(|j| t.waypoints[j]) {
                        need(
                            w[0] - p[0] >= dualctl_sim::trajectory::MIN_WAYPOINT_SPACING,
                            "trajectory.waypoints",
                            format!(
                                "t = {} (point {i}) after t = {} (point {})",
                                w[0],
                                p[0],
                                i - 1
                            ),
                            "t increasing, each waypoint at least 0.001 s after the previous",
                        )?;
                    }
                }
                Spline::new(&t.waypoints, None).map_err(|e| {
                    err(
                        "trajectory.waypoints",
                        format!("{} points", t.waypoints.len()),
                        &e.to_string(),
                    )
                })?;
            }
        }
        let s = &self.simulation;
        need(
            nonneg(s.noise_std),
            "simulation.noise_std",
            s.noise_std,
            ">= 0 rad/s",
        )?;
        need(
            (1..=100_000).contains(&s.substeps),
            "simulation.substeps",
            s.substeps,
            "in [1, 100000]",
        )?;
        need(
            s.divergence_speed > 0.0 && s.divergence_speed <= 1e6,
            "simulation.divergence_speed",
            s.divergence_speed,
            "in (0, 1e6] rad/s",
        )?;
        need(
            s.initial_error
                .iter()
                .all(|v| v.is_finite() && v.abs() <= 100.0),
            "simulation.initial_error",
            format!("{:?}", s.initial_error),
            "finite, each within ±100",
        )?;
        need(
            TRIALS.contains(&self.montecarlo.trials),
            "montecarlo.trials",
            self.montecarlo.trials,
            TRIALS_ALLOWED,
        )?;
        self.experiment.validate()?;
        let last_seed = self
            .simulation
            .seed
            .checked_add(self.experiment.seeds.saturating_sub(1));
        need(
            last_seed.is_some_and(|s| s <= MAX_SEED),
            "experiment.seeds",
            self.experiment.seeds,
            &format!(
                "at most {} with simulation.seed = {}: every seed seed..seed+seeds-1 is {SEED_ALLOWED}",
                MAX_SEED - self.simulation.seed + 1,
                self.simulation.seed
            ),
        )?;
        let doc = self.to_doc()?;
        check_study_bounds(&doc)?;
        self.check_run_length()?;
        let mut faults = Vec::with_capacity(self.faults.len());
        for f in &self.faults {
            faults.push(
                f.parse::<Fault>()
                    .map_err(|e| err("faults", format!("\"{f}\""), &e.message))?,
            );
        }
        self.check_faults(&faults)?;
        self.mujoco.validate()?;
        Ok(())
    }

    /// Checks a fault schedule against this scenario's run
    /// ([`check_schedule`](dualctl_sim::faults::check_schedule): every
    /// fault starts before the end, payload changes leave a valid robot),
    /// for the scenario's own `faults` and for those a front-end adds (the
    /// CLI's `--fault`). Key `faults`.
    pub fn check_faults(&self, faults: &[Fault]) -> Result<(), ConfigError> {
        let trajectory = self.trajectory()?;
        self.check_faults_within(
            faults,
            dualctl_core::ReferenceTrajectory::duration(&trajectory),
        )
    }

    /// [`check_faults`](Self::check_faults) for a run of `duration` s (an
    /// experiment's test).
    pub fn check_faults_within(&self, faults: &[Fault], duration: f64) -> Result<(), ConfigError> {
        let robot = self.robot()?;
        dualctl_sim::faults::check_schedule(faults, &robot, duration)
            .map_err(|e| err("faults", e.value, &e.allowed))
    }

    /// The run's length: the trajectory's duration (its own, or
    /// `trajectory.duration`) at most [`MAX_DURATION`], and at most
    /// [`MAX_STEPS`](dualctl_sim::session::MAX_STEPS) control periods, named
    /// by `controller.period`. Exactly what [`build`](Self::build) and every
    /// run check, so `scenario check` accepts only what runs.
    fn check_run_length(&self) -> Result<(), ConfigError> {
        let trajectory = self.trajectory()?;
        let duration = dualctl_core::ReferenceTrajectory::duration(&trajectory);
        let key = match self.trajectory.kind {
            _ if self.trajectory.duration > 0.0 => "trajectory.duration",
            TrajectoryKind::FigureEight => "trajectory.period",
            TrajectoryKind::Waypoints => "trajectory.waypoints",
            _ => "trajectory.duration",
        };
        need(
            duration.is_finite() && (0.0..=MAX_DURATION).contains(&duration),
            key,
            format!("{duration} s run"),
            "a run of at most 36000 s",
        )?;
        let period = self.controller.period;
        let max_steps = dualctl_sim::session::MAX_STEPS;
        need(
            dualctl_sim::session::step_count(period, duration).is_ok(),
            "controller.period",
            period,
            &format!(
                "at least {:.3e} s: a {duration} s run may have at most {max_steps} control periods",
                duration / max_steps as f64
            ),
        )
    }

    /// `[robot]`: the core's ranges of the fields ([`RobotParams::validate`],
    /// [`Friction::validate`]), the study bounds, then the core's ranges of
    /// the load and of the loaded robot ([`RobotParams::with_point_load`]).
    fn validate_robot(&self) -> Result<(), ConfigError> {
        let r = &self.robot;
        let core = |e| ConfigError::from_core("robot", e);
        let params =
            RobotParams::new(r.r, r.b, r.d, r.m_c, r.m_w, r.I_c, r.I_w, r.I_m).map_err(core)?;
        study_d("robot.d", r.d)?;
        Friction::new(r.friction[0], r.friction[1]).map_err(core)?;
        // Study bounds first, so that an absurd load is named as such rather
        // than by the loaded robot's overflowing `d` or `I_c`; NaN and
        // negative values are left to the core.
        need(
            r.load_mass.is_nan() || r.load_mass <= MAX_LOAD_MASS,
            "robot.load_mass",
            r.load_mass,
            "in [0, 1000] kg",
        )?;
        need(
            r.load_offset.is_nan() || r.load_offset.abs() <= MAX_LOAD_OFFSET,
            "robot.load_offset",
            r.load_offset,
            "in [-10, 10] m",
        )?;
        params
            .with_point_load(r.load_mass, r.load_offset)
            .map_err(core)?;
        Ok(())
    }

    /// `[nominal]`: the core's ranges of the NTNA model (the robot's
    /// geometry with the nominal `d`, `m_c`, `I_c`, friction), then the study
    /// bound on `d`.
    fn validate_nominal(&self) -> Result<(), ConfigError> {
        let n = &self.nominal;
        self.nominal_core()
            .map_err(|e| ConfigError::from_core("nominal", e))?;
        study_d("nominal.d", n.d)
    }

    /// The core's ranges of `[controller]`, in key order: `p0`, `q_rho`,
    /// `r_eps` ([`EstimatorConfig::validate`]), `q1`, `q2`
    /// ([`DualLaw::validate_weights`]), `alpha`, `beta`, `kappa`
    /// ([`UkfParams::validate`] for `N = 5 L + 2`; `neurons` must be valid),
    /// `k1`, `k2`, `k3` ([`KinematicGains::validate`]) and `k_d`
    /// ([`ComputedTorque::validate_k_d`]).
    fn controller_checks(&self) -> Result<(), dualctl_core::RangeError> {
        let c = &self.controller;
        EstimatorConfig::new(c.p0, c.q_rho, c.r_eps)?;
        // Every mode's `Q_3` is within `[-Q_1, 0]` once `Q_1 > 0` and
        // `Q_2 >= 0`: the dual mode checks exactly those.
        DualLaw::validate_weights(
            Vec2::new(c.q1[0], c.q1[1]),
            Vec2::new(c.q2[0], c.q2[1]),
            Mode::Dual,
        )?;
        UkfParams::new(c.alpha, c.beta, c.kappa, 5 * c.neurons + 2)?;
        KinematicGains::new(c.k1, c.k2, c.k3)?;
        ComputedTorque::validate_k_d(c.k_d)?;
        dualctl_core::TrackingController::<ComputedTorque>::validate_loop_settings(
            c.hold_timeout,
            c.resync_after,
            c.blind_stop_setting(),
        )?;
        self.safety_config().validate()
    }

    /// The protection layers: the preset's, with the scenario's
    /// `change_threshold`.
    fn safety_config(&self) -> dualctl_core::SafetyConfig {
        let mut s = self.controller.safety.config();
        s.change_threshold = self.controller.change_threshold;
        s
    }

    /// The simulated robot.
    pub fn robot(&self) -> Result<Robot, ConfigError> {
        self.robot_core()
            .map_err(|e| ConfigError::from_core("robot", e))
    }

    fn robot_core(&self) -> Result<Robot, dualctl_core::RangeError> {
        let r = &self.robot;
        let params = RobotParams::new(r.r, r.b, r.d, r.m_c, r.m_w, r.I_c, r.I_w, r.I_m)?
            .with_point_load(r.load_mass, r.load_offset)?;
        Ok(Robot {
            params,
            friction: Friction::new(r.friction[0], r.friction[1])?,
        })
    }

    /// The NTNA model: the scenario's robot geometry with the nominal mass properties.
    pub fn nominal(&self) -> Result<Robot, ConfigError> {
        self.nominal_core()
            .map_err(|e| ConfigError::from_core("nominal", e))
    }

    fn nominal_core(&self) -> Result<Robot, dualctl_core::RangeError> {
        let r = &self.robot;
        let n = &self.nominal;
        Ok(Robot {
            params: RobotParams::new(r.r, r.b, n.d, n.m_c, r.m_w, n.I_c, r.I_w, r.I_m)?,
            friction: Friction::new(n.friction[0], n.friction[1])?,
        })
    }

    /// The controller settings.
    pub fn controller_settings(&self) -> Result<ControllerSettings, ConfigError> {
        let nominal = self.nominal()?;
        self.controller_core(nominal)
            .map_err(|e| ConfigError::from_core("controller", e))
    }

    fn controller_core(
        &self,
        nominal: Robot,
    ) -> Result<ControllerSettings, dualctl_core::RangeError> {
        self.controller_checks()?;
        let c = &self.controller;
        Ok(ControllerSettings {
            period: c.period,
            gains: KinematicGains::new(c.k1, c.k2, c.k3)?,
            k_d: c.k_d,
            estimator: EstimatorConfig::new(c.p0, c.q_rho, c.r_eps)?,
            ukf: UkfParams::new(c.alpha, c.beta, c.kappa, 5 * c.neurons + 2)?,
            q1: Vec2::new(c.q1[0], c.q1[1]),
            q2: Vec2::new(c.q2[0], c.q2[1]),
            z0_variance: c.z0_variance,
            z0_mean: c.z0_mean,
            q3_ratio: c.q3_ratio,
            nominal,
            safety: self.safety_config(),
            torque_limit: (c.torque_limit > 0.0).then_some(c.torque_limit),
            neurons: c.neurons,
            hold_timeout: c.hold_timeout,
            resync_after: c.resync_after,
            blind_stop: c.blind_stop_setting(),
        })
    }

    /// The reference trajectory.
    pub fn trajectory(&self) -> Result<Trajectory, ConfigError> {
        let t = &self.trajectory;
        let tr = match t.kind {
            TrajectoryKind::Demanding => Trajectory::demanding(DemandingParams {
                v0: t.v0,
                v_max: t.v_max,
                ramp: t.ramp,
                speed_period: t.speed_period,
                kappa_max: t.kappa_max,
                curvature_period: t.curvature_period,
                duration: if t.duration > 0.0 {
                    t.duration
                } else {
                    DemandingParams::default().duration
                },
            }),
            // Line and circle: the built-in speed (and duration) unless given.
            kind @ (TrajectoryKind::Line | TrajectoryKind::Circle) => {
                match Trajectory::builtin(kind) {
                    Trajectory::Line { speed, duration } => Trajectory::Line {
                        speed: if t.speed > 0.0 { t.speed } else { speed },
                        duration,
                    },
                    Trajectory::Circle {
                        speed, duration, ..
                    } => Trajectory::Circle {
                        radius: t.radius,
                        speed: if t.speed > 0.0 { t.speed } else { speed },
                        duration,
                    },
                    other => other,
                }
            }
            TrajectoryKind::FigureEight => Trajectory::FigureEight {
                a: t.size,
                period: t.period,
                duration: t.period,
            },
            TrajectoryKind::Waypoints => {
                Trajectory::Waypoints(Spline::new(&t.waypoints, None).map_err(|e| {
                    err(
                        "trajectory.waypoints",
                        format!("{} points", t.waypoints.len()),
                        &e.to_string(),
                    )
                })?)
            }
        };
        Ok(if t.duration > 0.0 && t.kind != TrajectoryKind::Demanding {
            tr.with_duration(t.duration)
        } else {
            tr
        })
    }

    /// The run settings (duration: the trajectory's).
    pub fn sim_config(&self, duration: f64) -> SimConfig {
        let s = &self.simulation;
        SimConfig {
            period: self.controller.period,
            duration,
            noise_std: s.noise_std,
            noise_mode: s.noise_mode,
            integrator: Integrator {
                substeps: s.substeps,
            },
            initial_error: Pose::new(s.initial_error[0], s.initial_error[1], s.initial_error[2]),
            initial_speed: s.initial_speed,
            divergence_speed: s.divergence_speed,
            seed: s.seed,
            record: true,
        }
    }

    /// The Monte Carlo randomisation.
    #[must_use]
    pub fn ranges(&self) -> TrialRanges {
        self.randomisation
    }

    /// The parsed faults.
    pub fn faults(&self) -> Result<Vec<Fault>, ConfigError> {
        self.faults.iter().map(|f| parse_fault(f)).collect()
    }

    /// The complete default scenario as TOML, every key commented.
    #[must_use]
    pub fn default_toml() -> String {
        DEFAULT_TOML.to_string()
    }
}

/// A scenario file that does not parse or validate, located in the file:
/// shown as `FILE:LINE:COLUMN: MESSAGE`, the message every front-end
/// prints. A rejected value keeps its [`ConfigError`] (key, value, range).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{}:{line}:{column}: {message}", path.display())]
pub struct FileError {
    /// The file.
    pub path: std::path::PathBuf,
    /// 1-based line.
    pub line: usize,
    /// 1-based column.
    pub column: usize,
    /// What is wrong (a TOML message, or the [`ConfigError`]'s text).
    pub message: String,
    /// The rejected setting, when a value (not the syntax) is wrong.
    pub config: Option<Box<ConfigError>>,
}

impl Scenario {
    /// Parses and validates the text of scenario file `path`; an error names
    /// the file, line, column, key and allowed range ([`FileError`]).
    pub fn from_file_text(path: &std::path::Path, text: &str) -> Result<Self, FileError> {
        let sc = Self::from_toml(text).map_err(|e| {
            let (line, column) = e.span().map_or((1, 1), |s| line_col(text, s.start));
            let config = translate_toml_error(text, &e);
            FileError {
                path: path.to_path_buf(),
                line,
                column,
                message: config
                    .as_ref()
                    .map_or_else(|| e.message().trim().to_string(), ToString::to_string),
                config: config.map(Box::new),
            }
        })?;
        sc.validate().map_err(|e| locate(path, text, &e))?;
        Ok(sc)
    }
}

/// `e` located in scenario file `path` with text `text`: at the line of its
/// key (an element `controller.q1[0]` at the line of `q1`), or its
/// section's, or 1:1.
#[must_use]
pub fn locate(path: &std::path::Path, text: &str, e: &ConfigError) -> FileError {
    let (line, column) = key_position(text, &e.key);
    FileError {
        path: path.to_path_buf(),
        line,
        column,
        message: e.to_string(),
        config: Some(Box::new(e.clone())),
    }
}

fn line_col(text: &str, offset: usize) -> (usize, usize) {
    let before = &text[..offset.min(text.len())];
    let line = before.matches('\n').count() + 1;
    let col = before
        .rfind('\n')
        .map_or(before.chars().count(), |i| before[i + 1..].chars().count())
        + 1;
    (line, col)
}

/// The position of `section.key` in the text (its line, or the section's, or
/// 1:1). An element of a vector key (`controller.q1[0]`, as the core reports
/// it) is at the line of the vector (`q1 = ...`).
fn key_position(text: &str, key: &str) -> (usize, usize) {
    let (section, name) = key.rsplit_once('.').unwrap_or(("", key));
    // The name without a trailing index suffix `[i]`.
    let name = match name.strip_suffix(']').and_then(|n| n.rsplit_once('[')) {
        Some((base, i))
            if !base.is_empty() && !i.is_empty() && i.bytes().all(|b| b.is_ascii_digit()) =>
        {
            base
        }
        _ => name,
    };
    let mut current = String::new();
    let mut section_line = None;
    for (i, line) in text.lines().enumerate() {
        let t = line.trim_start();
        if let Some(h) = t.strip_prefix('[') {
            current = h.split(']').next().unwrap_or("").trim().to_string();
            if current == section {
                section_line = Some(i + 1);
            }
            continue;
        }
        if current == section {
            if let Some(rest) = t.strip_prefix(name) {
                if rest.trim_start().starts_with('=') {
                    return (i + 1, line.len() - t.len() + 1);
                }
            }
        }
    }
    (section_line.unwrap_or(1), 1)
}

/// Parses one fault specification `KIND@T[,param=value...]` (a scenario's
/// `faults` entry, the CLI's `--fault`); an error is keyed `faults`.
pub fn parse_fault(text: &str) -> Result<Fault, ConfigError> {
    text.parse()
        .map_err(|e: dualctl_sim::faults::FaultParseError| {
            err("faults", format!("\"{text}\""), &e.message)
        })
}

/// The default scenario with every key documented (kept in sync by a test).
const DEFAULT_TOML: &str = include_str!("default.toml");

#[cfg(test)]
mod tests {
    use super::*;

    /// Issue 25, item 11: every fixed-length array key (found by walking
    /// the default scenario: each array of numbers) refuses one element too
    /// many and one too few, from a file and from `with_values`, naming
    /// the length; the waypoints (a list of `[t, x, y]`) refuse a point of
    /// two or four numbers.
    #[test]
    fn fixed_length_arrays_check_their_length() {
        let doc = toml::Value::try_from(Scenario::default()).unwrap();
        let mut keys = Vec::new();
        for (section, table) in doc.as_table().unwrap() {
            let Some(table) = table.as_table() else {
                continue;
            };
            for (name, v) in table {
                if let Some(items) = v.as_array() {
                    if !items.is_empty() && items.iter().all(|i| number(i).is_some()) {
                        keys.push((format!("{section}.{name}"), items.clone()));
                    }
                }
            }
        }
        let names: Vec<&str> = keys.iter().map(|(k, _)| k.as_str()).collect();
        for k in [
            "robot.friction",
            "nominal.friction",
            "controller.q1",
            "controller.q2",
            "simulation.initial_error",
            "experiment.initial_error",
            "experiment.coulomb",
            "randomisation.load_mass",
            "randomisation.load_offset",
            "randomisation.friction",
        ] {
            assert!(names.contains(&k), "{k} not found in {names:?}");
        }
        for (key, items) in &keys {
            let n = items.len();
            let (section, name) = key.split_once('.').unwrap();
            let mut longer = items.clone();
            longer.push(items[0].clone());
            let shorter = items[..n - 1].to_vec();
            for bad in [longer, shorter] {
                let len = bad.len();
                let value = toml::Value::Array(bad);
                let text = format!("[{section}]\n{name} = {value}\n");
                let e = Scenario::from_file_text(std::path::Path::new("a.toml"), &text)
                    .expect_err(&text);
                assert!(
                    e.message.contains(&format!("{key} = {value}")),
                    "{text}: {e}"
                );
                assert!(
                    e.message.contains(&format!("exactly {n} numbers")),
                    "{text}: {e}"
                );
                assert_ne!(len, n);
                assert_eq!(e.line, 2, "{text}: {e}");
                let e = Scenario::default()
                    .with_values([(key.as_str(), value)])
                    .expect_err(key);
                assert_eq!(&e.key, key, "{e}");
                assert!(e.allowed.contains(&format!("{n}")), "{e}");
            }
        }
        for point in ["[0.0, 1.0]", "[0.0, 1.0, 2.0, 3.0]"] {
            let text = format!(
                "[trajectory]\nkind = \"waypoints\"\nwaypoints = [[0.0, 0.0, 0.0], {point}, [2.0, 2.0, 0.0]]\n"
            );
            let e =
                Scenario::from_file_text(std::path::Path::new("w.toml"), &text).expect_err(&text);
            assert!(e.message.contains("trajectory.waypoints"), "{e}");
            assert!(e.message.contains("exactly 3 numbers"), "{e}");
        }
    }

    /// Issue 25, item 15: every toml/serde message of a scenario file and
    /// of `with_values` names the key (with its section), the value as
    /// written and what is allowed, at the key's line; none says `?` or
    /// serde's `invalid type`.
    #[test]
    fn keys_inside_inline_tables_and_dotted_keys_are_named_in_full() {
        for text in [
            "simulation = { seed = \"x\" }\n",
            "simulation.seed = \"x\"\n",
            "[simulation]\nseed = \"x\"\n",
        ] {
            let e = Scenario::from_toml(text).unwrap_err();
            let c = translate_toml_error(text, &e).unwrap();
            assert_eq!(c.key, "simulation.seed", "{text}: {c}");
            assert_eq!(c.value, "\"x\"", "{text}: {c}");
            assert!(c.allowed.contains("9223372036854775807"), "{text}: {c}");
        }
        let text = "[controller]\nq1 = [1.0, \"a\"]\n";
        let e = Scenario::from_toml(text).unwrap_err();
        assert_eq!(
            key_at(text, e.span().unwrap().start).as_deref(),
            Some("controller.q1")
        );
    }

    #[test]
    fn serde_messages_name_key_value_and_allowed() {
        let p = std::path::Path::new("s.toml");
        for (text, line, shown) in [
            ("[controller]\nperiod = \"x\"\n", 2, "controller.period = \"x\": must be a number in (0, 1] s"),
            ("[controller]\nsafety = \"robustish\"\n", 2, "controller.safety = \"robustish\": must be one of \"paper\", \"robust\""),
            ("[simulation]\nseed = 9223372036854775808\n", 2, "simulation.seed = 9223372036854775808: must be an integer in [0, 9223372036854775807]"),
            ("[simulation]\nseed = -1\n", 2, "simulation.seed = -1: must be an integer in [0, 9223372036854775807]"),
            ("[simulation]\n\nsubsteps = 2.5\n", 3, "simulation.substeps = 2.5: must be an integer in [1, 100000]"),
            ("[montecarlo]\ntrials = true\n", 2, "montecarlo.trials = true: must be an integer in [2, 1000000]"),
            ("[trajectory]\nkind = 3\n", 2, "trajectory.kind = 3: must be one of \"demanding\", \"line\""),
            ("[controller]\nresync_after = 99999999999\n", 2, "controller.resync_after = 99999999999: must be an integer in [0, 4294967295]"),
            ("robot = 3\n", 1, "robot = 3: must be a table of keys"),
        ] {
            let e = Scenario::from_file_text(p, text).unwrap_err();
            let m = e.to_string();
            assert!(m.starts_with(&format!("s.toml:{line}:")), "{text}: {m}");
            assert!(m.contains(shown), "{text}: '{shown}' not in {m}");
            assert!(!m.contains('?') && !m.contains("invalid type"), "{m}");
            assert!(e.config.is_some(), "{m}");
        }
        let d = Scenario::default();
        for (key, value, shown) in [
            (
                "controller.period",
                toml::Value::String("x".into()),
                "controller.period = \"x\": must be a number in (0, 1] s",
            ),
            (
                "controller.safety",
                toml::Value::String("robustish".into()),
                "controller.safety = \"robustish\": must be one of \"paper\", \"robust\"",
            ),
            (
                "robot.friction",
                toml::Value::Float(0.1),
                "robot.friction = 0.1: must be an array",
            ),
        ] {
            let e = d
                .with_values([("controller.k1", toml::Value::Float(1.0)), (key, value)])
                .unwrap_err();
            assert_eq!(e.key, key);
            assert!(e.to_string().starts_with(shown), "'{shown}' vs {e}");
        }
        // A seed beyond 2^63 - 1 is refused by the schema, not clamped.
        let mut sc = Scenario::default();
        sc.simulation.seed = MAX_SEED + 1;
        let e = sc.validate().unwrap_err();
        assert_eq!(
            (e.key.as_str(), e.allowed.as_str()),
            ("simulation.seed", SEED_ALLOWED)
        );
        assert_eq!(e.value, "9223372036854775808");
        sc.simulation.seed = MAX_SEED;
        sc.validate().unwrap();
        let e = integer_value("simulation.seed", u64::MAX).unwrap_err();
        assert_eq!(
            e.to_string(),
            format!("simulation.seed = 18446744073709551615: must be {SEED_ALLOWED}")
        );
        let e = integer_value("montecarlo.trials", u64::MAX).unwrap_err();
        assert_eq!(
            e.to_string(),
            "montecarlo.trials = 18446744073709551615: must be in [2, 1000000]"
        );
        let e = integer_value("simulation.substeps", 1 << 63).unwrap_err();
        assert!(e.to_string().ends_with("in [1, 100000]"), "{e}");
    }

    /// A file's bad value is located at its key's line, keeps the
    /// [`ConfigError`], and shows as `FILE:LINE:COL: key = v: must be …`.
    #[test]
    fn file_errors_are_located_and_keyed() {
        let p = std::path::Path::new("s.toml");
        let e = Scenario::from_file_text(p, "[controller]\nperiod = 0.05\nk_d = 3\n").unwrap_err();
        assert_eq!((e.line, e.column), (3, 1));
        let c = e.config.clone().unwrap();
        assert_eq!(c.key, "controller.k_d");
        assert_eq!(e.to_string(), format!("s.toml:3:1: {c}"));
        let e = Scenario::from_file_text(p, "[controller]\nnope = 1\n").unwrap_err();
        // Issue 25, item 15: an unknown key is named with its section,
        // its value and the known keys, in the schema's words.
        let c = e.config.clone().unwrap();
        assert_eq!((c.key.as_str(), c.value.as_str()), ("controller.nope", "1"));
        assert!(
            e.to_string().starts_with(
                "s.toml:2:1: controller.nope = 1: must be a known key of [controller]: \"period\""
            ),
            "{e}"
        );
        assert_eq!(parse_fault("boom@1").unwrap_err().key, "faults");
        assert!(parse_fault("spike@10,magnitude=40").is_ok());
    }

    #[test]
    fn default_text_is_the_default_scenario() {
        let s = Scenario::from_toml(DEFAULT_TOML).unwrap();
        assert_eq!(s, Scenario::default());
        s.validate().unwrap();
        assert_eq!(
            s.controller_settings().unwrap(),
            ControllerSettings::default()
        );
        assert_eq!(s.robot().unwrap().params, RobotParams::neurobot());
        assert_eq!(s.nominal().unwrap(), Robot::nominal());
        assert_eq!(s.ranges(), TrialRanges::default());
        // Every key of the serialised default appears in the text.
        let ser = toml::to_string(&Scenario::default()).unwrap();
        for line in ser.lines().filter(|l| l.contains(" = ")) {
            let key = line.split(" = ").next().unwrap().trim();
            assert!(
                DEFAULT_TOML
                    .lines()
                    .any(|l| l.trim_start().starts_with(&format!("{key} "))),
                "{key} undocumented"
            );
        }
    }

    use proptest::prelude::*;

    proptest! {
        /// Fuzz: arbitrary text never panics the parser; structured documents
        /// with random keys and values either validate (and then build every
        /// object without panicking) or fail with a one-line error.
        #[test]
        fn parsing_never_panics(text in "\\PC{0,200}") {
            if let Ok(sc) = Scenario::from_toml(&text) {
                let _ = sc.validate();
            }
        }

        #[test]
        fn structured_scenarios_never_panic(
            section in "(robot|nominal|randomisation|controller|trajectory|simulation|montecarlo|bogus)",
            key in "(r|b|d|m_c|I_c|friction|load_mass|period|neurons|p0|alpha|kappa|k_d|kind|duration|waypoints|seed|noise_std|substeps|trials|load_offset|torque_limit|safety|zz)",
            value in "(-?[0-9]{1,4}(\\.[0-9]{1,3})?|nan|inf|-inf|\"line\"|\"robust\"|\"waypoints\"|\\[1\\.0, 2\\.0\\]|\\[\\[0,0,0\\],\\[1,1,1\\],\\[2,0,1\\]\\]|true)",
        ) {
            let text = format!("[{section}]\n{key} = {value}\n");
            match Scenario::from_toml(&text) {
                Err(e) => prop_assert!(!e.message().is_empty()),
                Ok(sc) => match sc.validate() {
                    Err(e) => prop_assert!(!e.to_string().contains('\n') && !e.key.is_empty()),
                    Ok(()) => {
                        let _ = sc.robot();
                        let _ = sc.nominal();
                        let _ = sc.controller_settings();
                        if let Ok(t) = sc.trajectory() {
                            let _ = dualctl_core::ReferenceTrajectory::sample(&t, 1.0);
                        }
                        let _ = sc.faults();
                    }
                },
            }
        }
    }

    #[test]
    fn rejects_unknown_keys_and_bad_values() {
        let e = Scenario::from_toml("[robot]\nmass = 3\n").unwrap_err();
        assert!(e.to_string().contains("mass"), "{e}");
        let s = Scenario::from_toml("[controller]\nk_d = 1.5\n").unwrap();
        let v = s.validate().unwrap_err();
        assert_eq!(v.key, "controller.k_d");
        assert!(v.to_string().contains("(-1, 1)"));
        let s = Scenario::from_toml("[controller]\nneurons = 7\n").unwrap();
        assert_eq!(s.validate().unwrap_err().key, "controller.neurons");
        let s = Scenario::from_toml("faults = [\"boom@1\"]\n").unwrap();
        assert_eq!(s.validate().unwrap_err().key, "faults");
        let s = Scenario::from_toml(
            "[trajectory]\nkind = \"waypoints\"\nwaypoints = [[0,0,0],[1,1,1]]\n",
        )
        .unwrap();
        assert_eq!(s.validate().unwrap_err().key, "trajectory.waypoints");
        assert!(Scenario::from_toml("[trajectory]\nkind = \"spiral\"\n").is_err());
    }
}

#[cfg(test)]
mod core_range_tests {
    use super::*;
    use proptest::prelude::*;

    /// The core's own verdict on the scenario's robot: its fields, friction
    /// and load, exactly as the core checks them.
    fn core_robot(s: &Scenario) -> Result<(), dualctl_core::RangeError> {
        let r = &s.robot;
        let p = RobotParams {
            r: r.r,
            b: r.b,
            d: r.d,
            m_c: r.m_c,
            m_w: r.m_w,
            I_c: r.I_c,
            I_w: r.I_w,
            I_m: r.I_m,
        };
        p.validate()?;
        Friction {
            right: r.friction[0],
            left: r.friction[1],
        }
        .validate()?;
        p.with_point_load(r.load_mass, r.load_offset).map(|_| ())
    }

    fn core_nominal(s: &Scenario) -> Result<(), dualctl_core::RangeError> {
        let (r, n) = (&s.robot, &s.nominal);
        Robot {
            params: RobotParams {
                r: r.r,
                b: r.b,
                d: n.d,
                m_c: n.m_c,
                m_w: r.m_w,
                I_c: n.I_c,
                I_w: r.I_w,
                I_m: r.I_m,
            },
            friction: Friction {
                right: n.friction[0],
                left: n.friction[1],
            },
        }
        .validate()
    }

    fn core_controller(s: &Scenario) -> Result<(), dualctl_core::RangeError> {
        let c = &s.controller;
        EstimatorConfig {
            p0: c.p0,
            q_rho: c.q_rho,
            r_eps: c.r_eps,
        }
        .validate()?;
        DualLaw::validate_weights(
            Vec2::new(c.q1[0], c.q1[1]),
            Vec2::new(c.q2[0], c.q2[1]),
            Mode::Dual,
        )?;
        UkfParams {
            alpha: c.alpha,
            beta: c.beta,
            kappa: c.kappa,
        }
        .validate(5 * c.neurons + 2)?;
        KinematicGains {
            k1: c.k1,
            k2: c.k2,
            k3: c.k3,
        }
        .validate()?;
        ComputedTorque::validate_k_d(c.k_d)
    }

    type Case = (&'static str, fn(&mut Scenario));

    /// One out-of-range value for every key whose range the core owns, with
    /// the key path the scenario must report.
    const CASES: &[Case] = &[
        ("robot.r", |s| s.robot.r = 0.0),
        ("robot.b", |s| s.robot.b = -0.1),
        ("robot.d", |s| s.robot.d = f64::NAN),
        ("robot.m_c", |s| s.robot.m_c = -1.0),
        ("robot.m_w", |s| s.robot.m_w = -1.0),
        ("robot.I_c", |s| s.robot.I_c = 0.0),
        ("robot.I_w", |s| s.robot.I_w = f64::INFINITY),
        ("robot.I_m", |s| s.robot.I_m = -1e-3),
        ("robot.friction[0]", |s| s.robot.friction[0] = -0.1),
        ("robot.friction[1]", |s| s.robot.friction[1] = f64::NAN),
        ("robot.load_mass", |s| s.robot.load_mass = -1.0),
        ("robot.load_offset", |s| s.robot.load_offset = f64::NAN),
        ("nominal.d", |s| s.nominal.d = f64::INFINITY),
        ("nominal.m_c", |s| s.nominal.m_c = 0.0),
        ("nominal.I_c", |s| s.nominal.I_c = -0.5),
        ("nominal.friction[0]", |s| s.nominal.friction[0] = -1.0),
        ("nominal.friction[1]", |s| s.nominal.friction[1] = -1.0),
        ("controller.p0", |s| s.controller.p0 = 0.0),
        ("controller.q_rho", |s| s.controller.q_rho = -1e-9),
        ("controller.r_eps", |s| s.controller.r_eps = 0.0),
        ("controller.q1[0]", |s| s.controller.q1[0] = 0.0),
        ("controller.q1[1]", |s| s.controller.q1[1] = -1.0),
        ("controller.q2[0]", |s| s.controller.q2[0] = -1.0),
        ("controller.q2[1]", |s| s.controller.q2[1] = f64::NAN),
        ("controller.alpha", |s| s.controller.alpha = 0.0),
        ("controller.beta", |s| s.controller.beta = -2.0),
        ("controller.kappa", |s| s.controller.kappa = -27.0),
        ("controller.k1", |s| s.controller.k1 = 0.0),
        ("controller.k2", |s| s.controller.k2 = -16.0),
        ("controller.k3", |s| s.controller.k3 = f64::NAN),
        ("controller.k_d", |s| s.controller.k_d = 1.0),
    ];

    #[test]
    fn core_owned_keys_are_the_cores_below_the_section() {
        for (expected, set) in CASES {
            let mut s = Scenario::default();
            set(&mut s);
            let (section, _) = expected.split_once('.').unwrap();
            let core = match section {
                "robot" => core_robot(&s),
                "nominal" => core_nominal(&s),
                _ => core_controller(&s),
            }
            .unwrap_err();
            let e = s.validate().unwrap_err();
            assert_eq!(e.key, format!("{section}.{}", core.key), "{expected}");
            assert_eq!(e.key, *expected);
            assert_eq!(e.value, show_number(core.value), "{expected}");
            if *expected != "controller.kappa" {
                // The message is the core's (kappa's names N = 5 L + 2).
                assert_eq!(e.allowed, core.allowed, "{expected}");
            }
            // Building reports the same key.
            assert_eq!(s.build().unwrap_err().key, *expected);
        }
    }

    #[test]
    fn study_bounds_are_stricter_than_the_core() {
        for (key, set, value) in [
            (
                "robot.d",
                (|s| s.robot.d = 10.5) as fn(&mut Scenario),
                "10.5",
            ),
            ("nominal.d", |s| s.nominal.d = -11.0, "-11"),
            ("robot.load_mass", |s| s.robot.load_mass = 1000.5, "1000.5"),
            (
                "robot.load_offset",
                |s| s.robot.load_offset = -10.5,
                "-10.5",
            ),
        ] {
            let mut s = Scenario::default();
            set(&mut s);
            // The core accepts it; the study does not.
            core_robot(&s).unwrap();
            core_nominal(&s).unwrap();
            let e = s.validate().unwrap_err();
            assert_eq!((e.key.as_str(), e.value.as_str()), (key, value));
        }
        let mut s = Scenario::default();
        s.robot.d = 10.0;
        s.nominal.d = -10.0;
        s.robot.load_mass = 1000.0;
        s.robot.load_offset = 10.0;
        s.validate().unwrap();
    }

    /// A robot value: mostly plausible, sometimes zero, negative, huge or
    /// not finite.
    fn value(lo: f64, hi: f64) -> impl Strategy<Value = f64> {
        prop_oneof![
            40 => lo..hi,
            1 => Just(0.0),
            1 => -hi..0.0,
            1 => prop_oneof![
                Just(f64::NAN),
                Just(f64::INFINITY),
                Just(f64::NEG_INFINITY),
                Just(1e300),
                Just(-1e300),
            ],
            1 => -2.0 * hi..2.0 * hi,
        ]
    }

    proptest! {
        /// The scenario accepts a robot exactly when the core does and the
        /// study bounds hold.
        #[test]
        fn robot_validation_is_the_cores_and_the_study_bounds(
            geometry in (value(0.01, 1.0), value(0.01, 1.0), value(-12.0, 12.0)),
            masses in (value(0.1, 100.0), value(0.0, 10.0)),
            inertias in (value(0.01, 10.0), value(0.0, 0.1), value(0.0, 0.1)),
            friction in (value(0.0, 1.0), value(0.0, 1.0)),
            load in (value(0.0, 1100.0), value(-11.0, 11.0)),
        ) {
            let mut s = Scenario::default();
            let r = &mut s.robot;
            (r.r, r.b, r.d) = geometry;
            (r.m_c, r.m_w) = masses;
            (r.I_c, r.I_w, r.I_m) = inertias;
            r.friction = [friction.0, friction.1];
            (r.load_mass, r.load_offset) = load;
            let within = |key: &str, v: f64| {
                let b = STUDY_BOUNDS.iter().find(|b| b.key == key).unwrap();
                v >= b.lo && v <= b.hi
            };
            let study = r.d.abs() <= MAX_D
                && r.load_mass <= MAX_LOAD_MASS
                && r.load_offset.abs() <= MAX_LOAD_OFFSET
                && within("robot.r", r.r)
                && within("robot.b", r.b)
                && within("robot.m_c", r.m_c)
                && within("robot.m_w", r.m_w)
                && within("robot.I_c", r.I_c)
                && within("robot.I_w", r.I_w)
                && within("robot.I_m", r.I_m)
                && r.friction.iter().all(|&f| within("robot.friction", f));
            let core = core_robot(&s);
            let got = s.validate();
            prop_assert_eq!(got.is_ok(), core.is_ok() && study, "{:?} {:?}", got, core);
            if let Err(e) = got {
                prop_assert!(e.key.starts_with("robot."), "{}", e.key);
                if let Err(c) = core {
                    // A core rejection is reported with the core's key
                    // unless a study bound failed first.
                    let bound = ["robot.d", "robot.load_mass", "robot.load_offset"];
                    prop_assert!(
                        e.key == format!("robot.{}", c.key) || bound.contains(&e.key.as_str()),
                        "{} vs {}", e.key, c.key
                    );
                }
            } else {
                prop_assert!(s.robot().is_ok());
            }
        }
    }
}

#[cfg(test)]
mod override_tests {
    use super::*;

    /// Issue 25, fault bench (b), (c): the detector's threshold and the
    /// blind stop are scenario keys, defaulted, range-checked by the core
    /// (named `controller.*`) and carried into the controller settings.
    #[test]
    fn blind_stop_and_change_threshold_are_controller_keys() {
        let d = Scenario::default();
        assert_eq!(d.controller.blind_stop, 0.0);
        assert_eq!(
            d.controller.change_threshold,
            dualctl_core::safety::DEFAULT_CHANGE_THRESHOLD
        );
        let c = d.controller_settings().unwrap();
        assert_eq!(c.blind_stop, None);
        let set = |k: &str, v: f64| {
            Scenario::default()
                .with_values([(k, toml::Value::Float(v))])
                .unwrap()
        };
        let s = set("controller.blind_stop", 2.0);
        assert_eq!(s.controller_settings().unwrap().blind_stop, Some(2.0));
        let s = set("controller.change_threshold", f64::INFINITY);
        assert_eq!(
            s.controller_settings().unwrap().safety.change_threshold,
            f64::INFINITY
        );
        for (k, v, allowed) in [
            ("controller.blind_stop", -1.0, "> 0 s (none or 0: off)"),
            ("controller.blind_stop", f64::NAN, "> 0 s (none or 0: off)"),
            ("controller.change_threshold", 0.0, "> 0 nats (inf: off)"),
            (
                "controller.change_threshold",
                f64::NAN,
                "> 0 nats (inf: off)",
            ),
        ] {
            let e = set(k, v).validate().unwrap_err();
            assert_eq!((e.key.as_str(), e.allowed.as_str()), (k, allowed), "{v}");
            assert!(set(k, v).build().is_err());
        }
    }

    #[test]
    fn with_values_sets_keys_and_names_bad_ones() {
        let s = Scenario::default()
            .with_values([
                ("trajectory.v0", toml::Value::Float(1.0)),
                ("controller.neurons", toml::Value::Integer(8)),
                ("experiment.effects.lag", toml::Value::Boolean(false)),
            ])
            .unwrap();
        assert_eq!(s.trajectory.v0, 1.0);
        assert_eq!(s.controller.neurons, 8);
        assert!(!s.experiment.effects.lag);
        s.build().unwrap();
        let e = Scenario::default()
            .with_values([("controller.gain", toml::Value::Float(1.0))])
            .unwrap_err();
        assert_eq!(e.key, "controller.gain");
        let e = Scenario::default()
            .with_values([("controller.k_d", toml::Value::Float(1.5))])
            .unwrap()
            .validate()
            .unwrap_err();
        assert_eq!(e.key, "controller.k_d");
        assert_eq!(e.to_string(), "controller.k_d = 1.5: must be in (-1, 1)");
        let e = Scenario::default()
            .with_values([("experiment.lag_ms", toml::Value::Float(f64::NAN))])
            .unwrap()
            .validate()
            .unwrap_err();
        assert_eq!(e.key, "experiment.lag_ms");
    }

    #[test]
    fn the_open_settings_are_keys() {
        let s = Scenario::from_toml(
            "[simulation]\ninitial_speed = \"reference\"\ndivergence_speed = 500.0\n[controller]\nz0_mean = 0.1\nq3_ratio = -0.5\n",
        )
        .unwrap();
        let plan = s.build().unwrap();
        assert_eq!(plan.sim.initial_speed, InitialSpeed::Reference);
        assert_eq!(plan.sim.divergence_speed, 500.0);
        assert_eq!(plan.settings.z0_mean, 0.1);
        assert_eq!(plan.settings.dual_mode(), dualctl_core::Mode::Weighted(0.5));
        assert_eq!(
            Scenario::default().build().unwrap().settings.dual_mode(),
            dualctl_core::Mode::Dual
        );
        for (text, key) in [
            ("[controller]\nq3_ratio = 0.5\n", "controller.q3_ratio"),
            ("[controller]\nz0_mean = nan\n", "controller.z0_mean"),
            (
                "[simulation]\ndivergence_speed = 0.0\n",
                "simulation.divergence_speed",
            ),
        ] {
            let e = Scenario::from_toml(text).unwrap().validate().unwrap_err();
            assert_eq!(e.key, key);
        }
        assert!(Scenario::from_toml("[simulation]\ninitial_speed = \"fast\"\n").is_err());
    }

    #[test]
    fn core_errors_carry_the_key_path() {
        let mut s = Scenario::default();
        s.robot.m_c = -1.0;
        // The scenario's own check and the core's name the same key.
        assert_eq!(s.validate().unwrap_err().key, "robot.m_c");
        assert_eq!(s.robot().unwrap_err().key, "robot.m_c");
    }
}

#[cfg(test)]
mod bound_tests {
    use super::*;

    fn rejected(text: &str) -> ConfigError {
        Scenario::from_toml(text).unwrap().validate().unwrap_err()
    }

    /// Issue 13, item 9: absurd values that used to run.
    #[test]
    fn absurd_values_are_refused_with_their_physical_range() {
        for (text, key, value) in [
            (
                "[robot]\nfriction = [1e308, 0.25]",
                "robot.friction[0]",
                "1e308",
            ),
            (
                "[simulation]\nnoise_std = 1e300",
                "simulation.noise_std",
                "1e300",
            ),
            ("[controller]\nalpha = 1e-300", "controller.alpha", "1e-300"),
            ("[controller]\np0 = 1e300", "controller.p0", "1e300"),
            ("[controller]\nq_rho = 1e300", "controller.q_rho", "1e300"),
            (
                "[randomisation]\nfriction = [0.0, 1e308]",
                "randomisation.friction[1]",
                "1e308",
            ),
            ("[robot]\nm_c = 1e9", "robot.m_c", "1e9"),
            ("[trajectory]\nv_max = 1e3", "trajectory.v_max", "1000"),
        ] {
            let e = rejected(text);
            assert_eq!((e.key.as_str(), e.value.as_str()), (key, value), "{text}");
            let b = STUDY_BOUNDS
                .iter()
                .find(|b| key.starts_with(b.key))
                .unwrap();
            assert_eq!(e.allowed, b.allowed);
        }
    }

    /// Issue 25, item 7: values that make a trajectory degenerate (a NaN
    /// or infinite reference) are refused, naming the key; the smallest
    /// allowed ones give a finite reference over the whole run.
    #[test]
    fn degenerate_trajectories_are_refused_and_the_bounds_are_sane() {
        use dualctl_sim::trajectory::{MIN_SIZE, MIN_TIME_SCALE, MIN_WAYPOINT_SPACING};
        for (key, lo) in [
            ("trajectory.ramp", MIN_TIME_SCALE),
            ("trajectory.speed_period", MIN_TIME_SCALE),
            ("trajectory.curvature_period", MIN_TIME_SCALE),
            ("trajectory.period", MIN_TIME_SCALE),
            ("trajectory.radius", MIN_SIZE),
            ("trajectory.size", MIN_SIZE),
        ] {
            let b = STUDY_BOUNDS.iter().find(|b| b.key == key).unwrap();
            assert_eq!(b.lo, lo, "{key}");
            assert!(
                b.allowed.starts_with(&format!("in [{lo}, ")),
                "{key}: {}",
                b.allowed
            );
        }
        let kinds = [
            ("demanding", "ramp"),
            ("demanding", "speed_period"),
            ("demanding", "curvature_period"),
            ("circle", "radius"),
            ("figure-eight", "size"),
            ("figure-eight", "period"),
        ];
        for (kind, key) in kinds {
            for bad in ["5e-324", "1e-300", "0.0", "-1.0", "nan"] {
                let e = rejected(&format!("[trajectory]\nkind = \"{kind}\"\n{key} = {bad}\n"));
                assert_eq!(
                    e.key,
                    format!("trajectory.{key}"),
                    "{kind} {key} = {bad}: {e}"
                );
            }
        }
        for (gap, ok) in [(1e-300, false), (5e-4, false), (MIN_WAYPOINT_SPACING, true)] {
            let text = format!(
                "[trajectory]\nkind = \"waypoints\"\nwaypoints = [[0,0,0],[{gap:e},1,0],[1,2,1]]\n"
            );
            let s = Scenario::from_toml(&text).unwrap();
            match s.validate() {
                Ok(()) => assert!(ok, "{text}"),
                Err(e) => {
                    assert!(!ok, "{text}: {e}");
                    assert_eq!(e.key, "trajectory.waypoints");
                    assert!(e.allowed.contains("0.001 s"), "{e}");
                }
            }
        }
        // At the smallest allowed values the reference is finite at every
        // instant of a run, and beyond.
        let min = MIN_TIME_SCALE;
        for text in [
            format!("[trajectory]\nramp = {min}\nspeed_period = {min}\ncurvature_period = {min}\nv_max = 10.0\nkappa_max = 100.0\n"),
            format!("[trajectory]\nkind = \"circle\"\nradius = {MIN_SIZE}\nspeed = 10.0\n"),
            format!("[trajectory]\nkind = \"figure-eight\"\nsize = {MIN_SIZE}\nperiod = {min}\nduration = 30.0\n"),
            format!("[trajectory]\nkind = \"figure-eight\"\nsize = 1e4\nperiod = {min}\nduration = 30.0\n"),
            format!("[trajectory]\nkind = \"figure-eight\"\nsize = {MIN_SIZE}\nperiod = 36000.0\nduration = 100.0\n"),
            format!("[trajectory]\nkind = \"waypoints\"\nwaypoints = [[0,0,0],[{MIN_WAYPOINT_SPACING},1e5,-1e5],[{},-1e5,1e5],[1,0,0]]\nduration = 100.0\n", 2.0 * MIN_WAYPOINT_SPACING),
        ] {
            let plan = Scenario::from_toml(&text).unwrap().build().unwrap();
            let d = dualctl_core::ReferenceTrajectory::duration(&plan.trajectory);
            let n = (d / 0.01).round() as usize + 10;
            for k in 0..=n {
                let r = dualctl_core::ReferenceTrajectory::sample(&plan.trajectory, k as f64 * 0.01);
                assert!(
                    r.pose.iter().all(|v| v.is_finite()) && r.v.is_finite() && r.omega.is_finite(),
                    "{text}: t = {}: {r:?}",
                    k as f64 * 0.01
                );
            }
        }
    }

    /// Every study bound admits the default and refuses a value beyond it;
    /// every bound names a key of the schema.
    #[test]
    fn every_bound_admits_the_default_and_names_a_real_key() {
        Scenario::default().validate().unwrap();
        for b in STUDY_BOUNDS {
            let beyond = if b.hi.is_finite() {
                b.hi * 2.0 + 1.0
            } else {
                b.lo - 1.0
            };
            let default = toml::Value::try_from(Scenario::default()).unwrap();
            let mut node = Some(&default);
            for part in b.key.split('.') {
                node = node.and_then(|n| n.get(part));
            }
            let value = match node.unwrap_or_else(|| panic!("{} is not a key", b.key)) {
                toml::Value::Array(a) => {
                    toml::Value::Array(vec![toml::Value::Float(beyond); a.len()])
                }
                _ => toml::Value::Float(beyond),
            };
            let s = Scenario::default().with_values([(b.key, value)]).unwrap();
            let e = s.validate().unwrap_err();
            assert!(e.key.starts_with(b.key), "{}: {e}", b.key);
        }
    }

    /// Issue 13, items 5 and 6: `scenario check` (which is `validate`) runs
    /// exactly the checks a run runs: a run too long in time or in steps is
    /// refused by `validate`, and `build` refuses nothing `validate` passed.
    #[test]
    fn run_length_is_checked_by_validate() {
        for (text, key) in [
            ("[controller]\nperiod = 1e-9", "controller.period"),
            ("[controller]\nperiod = 1e-6", "controller.period"),
            ("[trajectory]\nkind = \"figure-eight\"\nperiod = 1e9", "trajectory.period"),
            (
                "[trajectory]\nkind = \"waypoints\"\nwaypoints = [[0,0,0],[1e11,1,0],[2e11,2,1]]",
                "trajectory.waypoints",
            ),
            (
                "[trajectory]\nkind = \"waypoints\"\nwaypoints = [[0,0,0],[50000,1,0],[100000,2,1]]",
                "trajectory.waypoints",
            ),
            (
                "[trajectory]\nkind = \"waypoints\"\nwaypoints = [[0,0,0],[1,1e9,0],[2,2,1]]",
                "trajectory.waypoints",
            ),
            ("[trajectory]\nduration = 36000\n[controller]\nperiod = 0.001", "controller.period"),
        ] {
            let e = rejected(text);
            assert_eq!(e.key, key, "{text}: {e}");
        }
        // 10⁷ steps exactly is allowed; one more period is not.
        let ok =
            Scenario::from_toml("[trajectory]\nduration = 36000\n[controller]\nperiod = 0.0036")
                .unwrap();
        ok.validate().unwrap();
        ok.build().unwrap();
        let e = rejected("[trajectory]\nduration = 36000\n[controller]\nperiod = 0.0035");
        assert!(e.allowed.contains("10000000 control periods"), "{e}");
    }

    /// Issue 13, item 7: `--threads` is bounded by the machine.
    #[test]
    fn threads_are_bounded_by_the_machine() {
        let cores = std::thread::available_parallelism().unwrap().get();
        assert_eq!(check_threads(None).unwrap(), None);
        assert_eq!(check_threads(Some(1)).unwrap(), Some(1));
        assert_eq!(check_threads(Some(4 * cores)).unwrap(), Some(4 * cores));
        for n in [0, 4 * cores + 1, 1_000_000_000] {
            let e = check_threads(Some(n)).unwrap_err();
            assert_eq!(
                (e.key.as_str(), e.value.clone()),
                ("threads", n.to_string())
            );
        }
    }

    #[test]
    fn numbers_are_shown_short() {
        assert_eq!(show_number(1e300), "1e300");
        assert_eq!(show_number(-1e-9), "-1e-9");
        assert_eq!(show_number(0.05), "0.05");
        assert_eq!(show_number(40.0), "40");
        assert_eq!(show_number(0.0), "0");
        assert_eq!(show_number(f64::NAN), "NaN");
    }
}
