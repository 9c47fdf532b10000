//! The study file: its design, factors and levels, parsed and checked
//! against the base scenario into the points of the study.

use super::*;

dualctl_sim::named_enum! {
    /// How the points of a study are laid out.
    #[derive(Default)]
    pub enum Design ("design") {
        /// Every combination of the factors' levels.
        #[default]
        Full = "full",
        /// The base point, then each level of each factor with the others
        /// at the base.
        OneAtATime = "one-at-a-time",
    }
}

/// The scenario key or keys a factor sets.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum Keys {
    /// One key (`section.key`); each level is its value.
    One(String),
    /// Several keys set together (e.g. `["controller.alpha",
    /// "controller.kappa"]`); each level is an array of their values.
    Many(Vec<String>),
}

impl Keys {
    /// The keys.
    #[must_use]
    pub fn list(&self) -> Vec<&str> {
        match self {
            Keys::One(k) => vec![k.as_str()],
            Keys::Many(v) => v.iter().map(String::as_str).collect(),
        }
    }

    /// The factor's name in files and figures: the keys joined with `+`.
    #[must_use]
    pub fn label(&self) -> String {
        self.list().join("+")
    }
}

/// One factor: a scenario key (or keys set together) and its levels.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Factor {
    /// The scenario key or keys.
    pub key: Keys,
    /// Its levels (values as in a scenario file; for several keys, an
    /// array of their values each).
    pub levels: Vec<toml::Value>,
}

impl Factor {
    /// The `(key, value)` pairs that `level` sets, or why it cannot.
    pub(super) fn assignments(
        &self,
        level: &toml::Value,
    ) -> std::result::Result<Vec<(String, toml::Value)>, String> {
        match &self.key {
            Keys::One(k) => Ok(vec![(k.clone(), level.clone())]),
            Keys::Many(keys) => match level.as_array() {
                Some(values) if values.len() == keys.len() => {
                    Ok(keys.iter().cloned().zip(values.iter().cloned()).collect())
                }
                _ => Err(format!(
                    "level {level} must be an array of {} values (one per key)",
                    keys.len()
                )),
            },
        }
    }
}

pub(super) fn default_trials() -> u64 {
    200
}

/// A study file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StudyFile {
    /// The base scenario (relative to the study file), or the defaults.
    #[serde(default)]
    pub base: Option<PathBuf>,
    /// Monte Carlo trials per point.
    #[serde(default = "default_trials")]
    pub trials: u64,
    /// Master seed (the same trials at every point).
    #[serde(default)]
    pub seed: u64,
    /// The layout of the points.
    #[serde(default)]
    pub design: Design,
    /// The factors.
    #[serde(rename = "factor", default)]
    pub factors: Vec<Factor>,
}

/// One point of a study: the factor values and its scenario.
#[derive(Debug, Clone, PartialEq)]
pub struct Point {
    /// `(factor label, level)` of every factor at this point.
    pub values: Vec<(String, toml::Value)>,
    /// The scenario of the point (trials and seed the study's).
    pub scenario: Scenario,
}

/// A validated study: its file, base scenario and points.
#[derive(Debug, Clone)]
pub struct Study {
    /// The file as read.
    pub file: StudyFile,
    /// The base scenario.
    pub base: Scenario,
    /// The points, in order.
    pub points: Vec<Point>,
}

pub(super) fn parse_error(path: &Path, text: &str, offset: usize, message: String) -> StudyError {
    let before = &text[..offset.min(text.len())];
    let line = before.matches('\n').count() + 1;
    let column = before
        .rfind('\n')
        .map_or(before.len(), |i| before.len() - i - 1)
        + 1;
    StudyError::Parse {
        path: path.to_path_buf(),
        line,
        column,
        message,
    }
}

/// The byte offset of the `i`-th `[[factor]]` table's `key` line (or the
/// table header, or the start).
pub(super) fn factor_offset(text: &str, i: usize) -> usize {
    let mut seen = 0;
    let mut offset = 0;
    for line in text.split_inclusive('\n') {
        let t = line.trim_start();
        if t.starts_with("[[factor]]") {
            let this = seen == i;
            seen += 1;
            if this {
                let header = offset;
                // The key line follows; fall back to the header.
                let rest = &text[offset + line.len()..];
                let mut o = offset + line.len();
                for l in rest.split_inclusive('\n') {
                    let lt = l.trim_start();
                    if lt.starts_with('[') {
                        break;
                    }
                    if lt.starts_with("key") {
                        return o + (l.len() - lt.len());
                    }
                    o += l.len();
                }
                return header;
            }
        }
        offset += line.len();
    }
    0
}

/// Checks the keys of factor `f` (the `i`-th, 0-based): at least one, each
/// a known leaf key of `base` (`section.key`, or a top-level key such as
/// `faults`), not a section; the error names the factor and the key.
pub(super) fn check_keys(f: &Factor, i: usize, base: &Scenario) -> std::result::Result<(), String> {
    let which = format!("[[factor]] number {}", i + 1);
    let keys = f.key.list();
    if keys.is_empty() {
        return Err(format!(
            "{which}: key = []: must be a scenario key (\"section.key\") or a non-empty array of them"
        ));
    }
    for k in keys {
        let known = match base.value(k) {
            _ if k.trim().is_empty() => false,
            Some(toml::Value::Table(_)) | None => false,
            Some(_) => true,
        };
        if !known {
            let name = if f.key.label().trim().is_empty() || k.trim().is_empty() {
                which.clone()
            } else {
                format!("factor {}", f.key.label())
            };
            return Err(format!(
                "{name}: key = \"{k}\": must be a known scenario key{} such as \"controller.alpha\" (see `dualctl scenario keys`)",
                crate::config::schema::did_you_mean(k)
            ));
        }
    }
    Ok(())
}

/// The level of factor `f` in `sc` (an array for several keys).
pub(super) fn level_of(sc: &Scenario, f: &Factor) -> Option<toml::Value> {
    match &f.key {
        Keys::One(k) => sc.value(k),
        Keys::Many(keys) => keys
            .iter()
            .map(|k| sc.value(k))
            .collect::<Option<Vec<_>>>()
            .map(toml::Value::Array),
    }
}

impl Study {
    /// Reads and validates a study file: syntax, unknown keys, `trials`,
    /// every factor's key and every level (against the base scenario);
    /// errors name the file and line.
    pub fn load(path: &Path) -> Result<Self> {
        let text =
            crate::output::read::read_text(path, crate::output::read::SETTINGS_CAP, "study file")?;
        Self::from_text(path, &text)
    }

    /// [`load`](Self::load) from the file's text (`path` for messages and
    /// to resolve `base`).
    pub fn from_text(path: &Path, text: &str) -> Result<Self> {
        let file: StudyFile = toml::from_str(text).map_err(|e| {
            let offset = e.span().map_or(0, |s| s.start);
            let message = crate::config::translate_toml_error(text, &e).map_or_else(
                || e.message().trim().to_string(),
                |mut c| {
                    // The study's own keys state their own ranges.
                    match c.key.as_str() {
                        "trials" => c.allowed = format!("an integer {TRIALS_ALLOWED}"),
                        "seed" => c.allowed = crate::config::SEED_ALLOWED.into(),
                        "design" => {
                            let names: Vec<String> =
                                Design::NAMES.iter().map(|n| format!("\"{n}\"")).collect();
                            c.allowed = format!("one of {}", names.join(", "));
                        }
                        "factor.key" => {
                            c.allowed =
                                "a scenario key (\"section.key\") or an array of them".into();
                        }
                        _ => {}
                    }
                    c.to_string()
                },
            );
            parse_error(path, text, offset, message)
        })?;
        let at = |needle: &str| text.find(needle).unwrap_or(0);
        if let Err(e) = crate::config::check_seed("seed", file.seed) {
            return Err(parse_error(path, text, at("seed"), e.to_string()));
        }
        if !TRIALS.contains(&file.trials) {
            return Err(parse_error(
                path,
                text,
                at("trials"),
                format!("trials = {}: must be {TRIALS_ALLOWED}", file.trials),
            ));
        }
        if file.factors.is_empty() {
            return Err(parse_error(
                path,
                text,
                0,
                "a study needs at least one [[factor]] with a key and levels".into(),
            ));
        }
        let base = match &file.base {
            None => Scenario::default(),
            Some(b) => {
                let p = path.parent().unwrap_or(Path::new(".")).join(b);
                let btext = crate::output::read::read_text(
                    &p,
                    crate::output::read::SETTINGS_CAP,
                    "scenario file",
                )
                .map_err(|e| {
                    parse_error(
                        path,
                        text,
                        at("base"),
                        match e {
                            StudyError::Io { source, .. } => format!(
                                "base = \"{}\": cannot read '{}': {source}",
                                b.display(),
                                p.display()
                            ),
                            e => format!("base = \"{}\": {e}", b.display()),
                        },
                    )
                })?;
                Scenario::from_file_text(&p, &btext).map_err(|e| StudyError::Parse {
                    path: e.path,
                    line: e.line,
                    column: e.column,
                    message: e.message,
                })?
            }
        };
        Self::checked(file, base, &|i, message| {
            parse_error(path, text, factor_offset(text, i), message)
        })
    }

    /// A study of `file`'s factors from the scenario `base` (its `base`
    /// field is ignored), as the predefined studies (`dualctl sweep`) build
    /// it: every level checked, errors naming the factor's key.
    pub fn from_scenario(base: Scenario, file: StudyFile) -> Result<Self> {
        if !TRIALS.contains(&file.trials) {
            return Err(StudyError::Config(ConfigError {
                key: "study.trials".into(),
                value: file.trials.to_string(),
                allowed: TRIALS_ALLOWED.into(),
            }));
        }
        let keys: Vec<String> = file.factors.iter().map(|f| f.key.label()).collect();
        Self::checked(file, base, &|i, message| {
            StudyError::Config(ConfigError {
                key: keys.get(i).cloned().unwrap_or_else(|| "study".into()),
                value: String::new(),
                allowed: message,
            })
        })
    }

    /// Checks every factor and level against `base` (`locate(i, message)`
    /// words an error of factor `i`), then lays out the points.
    pub(super) fn checked(
        file: StudyFile,
        base: Scenario,
        locate: &dyn Fn(usize, String) -> StudyError,
    ) -> Result<Self> {
        if file.factors.is_empty() {
            return Err(locate(0, "a study needs at least one factor".into()));
        }
        let mut seen: Vec<String> = Vec::new();
        for (i, f) in file.factors.iter().enumerate() {
            let label = f.key.label();
            let here = |message: String| locate(i, message);
            check_keys(f, i, &base).map_err(here)?;
            if f.levels.is_empty() {
                return Err(here(format!(
                    "factor {label}: levels = []: must be at least one level"
                )));
            }
            for k in f.key.list() {
                if seen.iter().any(|s| s == k) {
                    return Err(here(format!("factor {label}: the key {k} is given twice")));
                }
                if k == "montecarlo.trials" || k == "simulation.seed" {
                    return Err(here(format!(
                        "factor {label}: trials and seed are the study's own (`trials`, `seed`)"
                    )));
                }
                seen.push(k.to_string());
            }
            for level in &f.levels {
                let pairs = f
                    .assignments(level)
                    .map_err(|e| here(format!("factor {label}: {e}")))?;
                base.with_values(pairs.iter().map(|(k, v)| (k.as_str(), v.clone())))
                    .and_then(|s| s.validate().map(|()| s))
                    .and_then(|s| s.build().map(|_| ()))
                    .map_err(|e: ConfigError| here(format!("factor {label}: {e}")))?;
            }
        }
        let mut base = base;
        base.montecarlo.trials = file.trials;
        base.simulation.seed = file.seed;
        let points = Self::layout(&file, &base)?;
        Ok(Self { file, base, points })
    }

    pub(super) fn layout(file: &StudyFile, base: &Scenario) -> Result<Vec<Point>> {
        let make = |values: Vec<(String, toml::Value)>| -> Result<Point> {
            let mut pairs = Vec::new();
            for (f, (_, level)) in file.factors.iter().zip(&values) {
                // Checked in `from_text`.
                pairs.extend(f.assignments(level).unwrap_or_default());
            }
            let scenario = base.with_values(pairs.iter().map(|(k, v)| (k.as_str(), v.clone())))?;
            scenario.validate()?;
            if !scenario.faults.is_empty() {
                // The point's fault schedule against every trial's robot,
                // before any point runs.
                let plan = scenario.build()?;
                let mc = crate::montecarlo::study(&plan);
                crate::montecarlo::check_faults(&mc, 0..mc.trials)?;
            }
            Ok(Point { values, scenario })
        };
        let base_values: Vec<(String, toml::Value)> = file
            .factors
            .iter()
            .map(|f| {
                let v = level_of(base, f).unwrap_or_else(|| f.levels[0].clone());
                (f.key.label(), v)
            })
            .collect();
        let mut points = Vec::new();
        match file.design {
            Design::Full => {
                let mut idx = vec![0usize; file.factors.len()];
                loop {
                    points.push(make(
                        file.factors
                            .iter()
                            .zip(&idx)
                            .map(|(f, &i)| (f.key.label(), f.levels[i].clone()))
                            .collect(),
                    )?);
                    // Odometer over the levels, last factor fastest.
                    let mut d = file.factors.len();
                    loop {
                        if d == 0 {
                            return Ok(points);
                        }
                        d -= 1;
                        idx[d] += 1;
                        if idx[d] < file.factors[d].levels.len() {
                            break;
                        }
                        idx[d] = 0;
                    }
                }
            }
            Design::OneAtATime => {
                points.push(make(base_values.clone())?);
                for (i, f) in file.factors.iter().enumerate() {
                    for level in &f.levels {
                        if *level == base_values[i].1 {
                            continue;
                        }
                        let mut v = base_values.clone();
                        v[i].1 = level.clone();
                        points.push(make(v)?);
                    }
                }
                Ok(points)
            }
        }
    }
}
