//! The schema of the scenario keys: each key's name, type, default, allowed
//! range, unit and doc, stated **once**, on the field that holds it.
//!
//! A section is declared with [`section!`](crate::section): one line a key,
//!
//! ```text
//! /// control period T; a run has at most 1e7 periods
//! period: f64 = c.period; Allowed::range(OPEN, 0.0, 1.0, CLOSED).unit("s"),
//! ```
//!
//! and the macro makes of it the serde struct (the doc line is the field's
//! rustdoc), its `Default` (the default expression, which takes the value
//! from the core or the simulator's own default where one exists, so the
//! number itself is written once in the source) and the section's [`Key`]
//! table. From the tables come:
//! - the range check of every numeric key ([`check_ranges`], called by
//!   [`Scenario::validate`](crate::Scenario::validate) after the core
//!   types' own `validate()`: the core keeps its invariants, the schema
//!   states the key's whole range and checks what the core does not);
//! - the range text of every error ([`Allowed::text`]);
//! - the commented default file ([`default_toml`], printed by `dualctl
//!   scenario default`);
//! - the key table of the documentation ([`markdown`], printed by `dualctl
//!   scenario keys`, in `docs/scenario-keys.md`);
//! - the C ABI's and the Python binding's defaults, which are read from
//!   [`Scenario::default`](crate::Scenario::default) (tests in those crates
//!   check that neither restates one).
//!
//! Hand-written rather than a derive crate: a proc-macro crate would cost
//! the cold build more than this file, and the table has to speak the
//! scenario's own words (units, `0 = none` notes, the core's ranges).

use crate::error::{err, ConfigError};

/// Whether an end of a [`Allowed::Range`] is included.
pub const CLOSED: bool = false;
/// Whether an end of a [`Allowed::Range`] is excluded.
pub const OPEN: bool = true;

/// A numeric key's range: a number, or each number of an array, in
/// `lo .. hi`; an open end excludes its value.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Range {
    /// Lower end.
    pub lo: f64,
    /// Whether `lo` is excluded.
    pub lo_open: bool,
    /// Upper end.
    pub hi: f64,
    /// Whether `hi` is excluded.
    pub hi_open: bool,
    /// Unit (SI), `""` for none.
    pub unit: &'static str,
    /// A note after the range: `0 = none`.
    pub note: &'static str,
    /// The range as an error states it when the numbers cannot say it
    /// (`in (-N, 100]`, `N` depending on another key); `""` otherwise.
    pub text: &'static str,
}

impl Range {
    /// Whether `v` is in the range (NaN never is).
    #[must_use]
    pub fn admits(&self, v: f64) -> bool {
        let above = if self.lo_open {
            v > self.lo
        } else {
            v >= self.lo
        };
        let below = if self.hi_open {
            v < self.hi
        } else {
            v <= self.hi
        };
        above && below
    }
}

/// The allowed values of one key.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Allowed {
    /// A number in a [`Range`]; checked by [`check_ranges`].
    Range(Range),
    /// One of these names (a named enum's `NAMES`); checked by serde.
    Names(&'static [&'static str]),
    /// `true` or `false`.
    Bool,
    /// A rule that the numbers of a range cannot state (pairs `[lo, hi]`,
    /// a set of network sizes, waypoints): checked by
    /// [`Scenario::validate`](crate::Scenario::validate), stated here.
    Rule(&'static str),
    /// A table of keys of its own (`experiment.effects`).
    Table,
}

impl Allowed {
    /// A number in a range, `lo_open`/`hi_open` [`OPEN`] or [`CLOSED`].
    #[must_use]
    pub const fn range(lo_open: bool, lo: f64, hi: f64, hi_open: bool) -> Self {
        Self::Range(Range {
            lo,
            lo_open,
            hi,
            hi_open,
            unit: "",
            note: "",
            text: "",
        })
    }

    /// This range with the given unit, note or text (each `None`: kept).
    const fn with(
        self,
        unit: Option<&'static str>,
        note: Option<&'static str>,
        text: Option<&'static str>,
    ) -> Self {
        match self {
            Self::Range(r) => Self::Range(Range {
                unit: or(unit, r.unit),
                note: or(note, r.note),
                text: or(text, r.text),
                ..r
            }),
            other => other,
        }
    }

    /// This range with `unit`.
    #[must_use]
    pub const fn unit(self, unit: &'static str) -> Self {
        self.with(Some(unit), None, None)
    }

    /// This range with a note (`0 = none`).
    #[must_use]
    pub const fn note(self, note: &'static str) -> Self {
        self.with(None, Some(note), None)
    }

    /// This range, stated as `text` (`in (-N, 100]`).
    #[must_use]
    pub const fn stated(self, text: &'static str) -> Self {
        self.with(None, None, Some(text))
    }

    /// Whether `v` is allowed (always true for what is not a range).
    #[must_use]
    pub fn admits(&self, v: f64) -> bool {
        match self {
            Self::Range(r) => r.admits(v),
            _ => true,
        }
    }

    /// The unit, `""` if none.
    #[must_use]
    pub const fn unit_name(&self) -> &'static str {
        match self {
            Self::Range(r) => r.unit,
            _ => "",
        }
    }

    /// The range without its unit or note: `in (0, 1]`, `>= 0`,
    /// `"paper" or "robust"`. `integer`: ends shown as integers.
    #[must_use]
    pub fn bare(&self, integer: bool) -> String {
        match *self {
            Self::Range(Range {
                lo,
                lo_open,
                hi,
                hi_open,
                text,
                ..
            }) => {
                if !text.is_empty() {
                    return text.to_string();
                }
                let n = |v: f64| range_number(v, integer);
                match (lo.is_finite(), hi.is_finite()) {
                    (true, true) => format!(
                        "in {}{}, {}{}",
                        if lo_open { '(' } else { '[' },
                        n(lo),
                        n(hi),
                        if hi_open { ')' } else { ']' }
                    ),
                    (true, false) => format!("{} {}", if lo_open { ">" } else { ">=" }, n(lo)),
                    (false, true) => format!("{} {}", if hi_open { "<" } else { "<=" }, n(hi)),
                    (false, false) => "finite".to_string(),
                }
            }
            Self::Names(names) => one_of(names),
            Self::Bool => "true or false".to_string(),
            Self::Rule(text) => text.to_string(),
            Self::Table => "a table".to_string(),
        }
    }

    /// The allowed values as an error states them: range, unit and note
    /// (`in [0, 1e4] N m (0 = none)`).
    #[must_use]
    pub fn text(&self, integer: bool) -> String {
        let mut s = self.bare(integer);
        if let Self::Range(Range { unit, note, .. }) = *self {
            if !unit.is_empty() {
                s.push(' ');
                s.push_str(unit);
            }
            if !note.is_empty() {
                s.push_str(&format!(" ({note})"));
            }
        }
        s
    }
}

/// `new`, or `old` when `None` (`Option::unwrap_or` is not a `const fn`).
const fn or(new: Option<&'static str>, old: &'static str) -> &'static str {
    match new {
        Some(s) => s,
        None => old,
    }
}

/// `"a", "b" or "c"`.
fn one_of(names: &[&str]) -> String {
    let quoted: Vec<String> = names.iter().map(|n| format!("\"{n}\"")).collect();
    match quoted.split_last() {
        Some((last, rest)) if !rest.is_empty() => format!("{} or {last}", rest.join(", ")),
        Some((last, _)) => last.clone(),
        None => String::new(),
    }
}

/// An end of a range as its text shows it: integers plainly (`36000`),
/// powers of ten from `1e4` and small numbers in exponent form (`1e6`,
/// `1e-4`), others as written (`0.01`).
fn range_number(v: f64, integer: bool) -> String {
    if integer || v == 0.0 {
        return format!("{v}");
    }
    let a = v.abs();
    let power_of_ten = (a.log10().round() - a.log10()).abs() < 1e-12;
    if a < 1e-3 || (a >= 1e4 && power_of_ten) {
        format!("{v:e}")
    } else {
        format!("{v}")
    }
}

/// One scenario key of the schema.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Key {
    /// The key path, `section.key` (`controller.period`).
    pub path: &'static str,
    /// Its Rust type as written on the field (`f64`, `[f64; 2]`, `usize`).
    pub ty: &'static str,
    /// What it is, in the paper's terms (one line).
    pub doc: &'static str,
    /// Its allowed values.
    pub allowed: Allowed,
}

impl Key {
    /// Whether the key holds integers.
    #[must_use]
    pub fn integer(&self) -> bool {
        matches!(self.ty, "usize" | "u64" | "u32")
    }

    /// The allowed values as an error states them.
    #[must_use]
    pub fn allowed_text(&self) -> String {
        self.allowed.text(self.integer())
    }
}

/// A section of the scenario file: its path, what it is and its keys.
#[derive(Debug, Clone, Copy)]
pub struct Section {
    /// `robot`, `experiment.effects`; `""` for the top-level keys.
    pub path: &'static str,
    /// What the section is (one line).
    pub doc: &'static str,
    /// Its keys, in file order.
    pub keys: &'static [Key],
}

/// Declares a section of the scenario: the struct, its `Default` and its
/// [`Key`] table (`KEYS`), each key stated once (see the [module
/// doc](crate::schema)). Before the fields, `let` bindings the default
/// expressions may use (`let c = ControllerSettings::default();`).
#[macro_export]
macro_rules! section {
    (
        $(#[$meta:meta])*
        pub struct $name:ident in $path:literal;
        $(let $b:ident = $bexpr:expr;)*
        {
            $(
                #[doc = $doc:literal]
                $(#[$fattr:meta])*
                $field:ident : $ty:ty = $default:expr ; $allowed:expr
            ),* $(,)?
        }
    ) => {
        $(#[$meta])*
        #[serde(default, deny_unknown_fields)]
        #[allow(non_snake_case)]
        pub struct $name {
            $(
                #[doc = $doc]
                $(#[$fattr])*
                pub $field: $ty,
            )*
        }

        impl Default for $name {
            fn default() -> Self {
                $(let $b = $bexpr;)*
                Self { $($field: $default,)* }
            }
        }

        impl $name {
            /// The schema of this section's keys, in file order.
            pub const KEYS: &'static [$crate::schema::Key] = &[$(
                $crate::schema::Key {
                    path: concat!($path, ".", stringify!($field)),
                    ty: stringify!($ty),
                    doc: $doc.trim_ascii(),
                    allowed: $allowed,
                },
            )*];
        }
    };
}

/// Every key of `sections` with this path.
#[must_use]
pub fn find(path: &str) -> Option<&'static Key> {
    crate::SECTIONS
        .iter()
        .flat_map(|s| s.keys.iter())
        .find(|k| k.path == path)
}

/// The allowed text of key `path` (`in (0, 1] s`); panics on a key the
/// schema does not have (a programming error, caught by the tests).
#[must_use]
pub fn allowed(path: &str) -> String {
    find(path)
        .unwrap_or_else(|| panic!("{path} is no scenario key"))
        .allowed_text()
}

/// Checks number `v` of key `path` against the key's range (for the
/// checks that must come before a core type's: the load before the loaded
/// robot, so that an absurd load is named as such).
pub fn check_value(path: &str, v: f64) -> Result<(), ConfigError> {
    let key = find(path).unwrap_or_else(|| panic!("{path} is no scenario key"));
    if key.allowed.admits(v) {
        Ok(())
    } else {
        Err(err(path, v, &key.allowed_text()))
    }
}

/// Checks every numeric key of document `doc` (a scenario as TOML) against
/// its [`Allowed::Range`]; an array's entries one by one, named
/// `key[i]`.
///
/// The `[mujoco]` section is left to
/// [`MujocoSection::validate`](crate::mujoco::MujocoSection::validate),
/// which checks its keys with [`check_keys`] (it is also checked alone).
pub fn check_ranges(doc: &toml::Value) -> Result<(), ConfigError> {
    for section in crate::SECTIONS.iter().filter(|s| s.path != "mujoco") {
        check_keys(section.keys, doc)?;
    }
    Ok(())
}

/// [`check_ranges`] for `keys` only.
pub fn check_keys(keys: &[Key], doc: &toml::Value) -> Result<(), ConfigError> {
    for key in keys {
        if !matches!(key.allowed, Allowed::Range(_)) {
            continue;
        }
        let mut node = Some(doc);
        for part in key.path.split('.') {
            node = node.and_then(|n| n.get(part));
        }
        let check = |name: &str, v: &toml::Value| match number(v) {
            Some(x) if !key.allowed.admits(x) => Err(err(name, x, &key.allowed_text())),
            _ => Ok(()),
        };
        match node {
            Some(toml::Value::Array(items)) => {
                for (i, item) in items.iter().enumerate() {
                    check(&format!("{}[{i}]", key.path), item)?;
                }
            }
            Some(item) => check(key.path, item)?,
            None => {}
        }
    }
    Ok(())
}

/// A TOML number as `f64`.
#[must_use]
pub fn number(v: &toml::Value) -> Option<f64> {
    match v {
        toml::Value::Float(f) => Some(*f),
        toml::Value::Integer(i) => Some(*i as f64),
        _ => None,
    }
}

/// A default value as the default file writes it: floats with a point or
/// in exponent form (`0.05`, `1e-8`, `120.0`), strings quoted.
fn toml_text(v: &toml::Value) -> String {
    match v {
        toml::Value::Float(f) => {
            let a = f.abs();
            if f.is_infinite() {
                if *f > 0.0 { "inf" } else { "-inf" }.to_string()
            } else if a != 0.0 && a < 1e-3 {
                format!("{f:e}")
            } else if f.fract() == 0.0 && a < 1e15 {
                format!("{f:.1}")
            } else {
                format!("{f}")
            }
        }
        toml::Value::Array(items) => {
            let items: Vec<String> = items.iter().map(toml_text).collect();
            format!("[{}]", items.join(", "))
        }
        other => other.to_string(),
    }
}

/// The default scenario as a TOML document, with every section (the
/// `[mujoco]` section too, which a scenario does not write when it is the
/// default).
pub(crate) fn default_doc() -> toml::Value {
    crate::Scenario::default()
        .to_doc()
        .expect("the default serialises")
}

/// `text` wrapped at spaces into lines of at most `width` characters
/// (a longer word stands alone).
fn wrap(text: &str, width: usize) -> String {
    let mut out = String::new();
    let mut line = 0;
    for word in text.split_whitespace() {
        if line > 0 && line + 1 + word.len() > width {
            out.push('\n');
            line = 0;
        } else if line > 0 {
            out.push(' ');
            line += 1;
        }
        out.push_str(word);
        line += word.len();
    }
    out
}

/// The fault kinds and their parameters, from the simulator's one list
/// ([`dualctl_sim::faults::FAULT_KINDS`]), wrapped for a comment.
fn fault_kinds() -> String {
    let kinds: Vec<String> = dualctl_sim::faults::FAULT_KINDS
        .iter()
        .map(|(name, params)| {
            if params.is_empty() {
                (*name).to_string()
            } else {
                format!("{name} ({})", params.join(", "))
            }
        })
        .collect();
    let mut out = String::from("Kinds (parameters):");
    let mut line_len = out.len();
    for (i, k) in kinds.iter().enumerate() {
        let word = if i + 1 < kinds.len() {
            format!(" {k};")
        } else {
            format!(" {k}.")
        };
        if line_len + word.len() > 76 {
            out.push('\n');
            out.push_str(word.trim_start());
            line_len = word.len() - 1;
        } else {
            out.push_str(&word);
            line_len += word.len();
        }
    }
    out
}

/// The value of `path` in `doc`.
fn lookup<'a>(doc: &'a toml::Value, path: &str) -> Option<&'a toml::Value> {
    let mut node = Some(doc);
    for part in path.split('.') {
        node = node.and_then(|n| n.get(part));
    }
    node
}

/// The comment of a key in the default file: what it is, then its allowed
/// values as an error states them (`wheel radius; in (0, 1] m`).
fn comment(key: &Key) -> String {
    match key.allowed {
        Allowed::Bool | Allowed::Table => key.doc.to_string(),
        _ => format!("{}; {}", key.doc, key.allowed_text()),
    }
}

/// The complete default scenario as TOML, every key with its doc, unit and
/// range as a comment: what `dualctl scenario default` prints. Made from
/// the schema and [`Scenario::default`](crate::Scenario::default), so it
/// cannot drift from either.
#[must_use]
pub fn default_toml() -> String {
    let doc = default_doc();
    let mut out = String::from(
        "# dualctl scenario: every key, with its default (Section IV-A of the paper),\n\
         # unit and allowed range. Every section and key is optional; omitted keys\n\
         # keep these values. `dualctl scenario keys` lists the same as a table.\n",
    );
    for section in crate::SECTIONS {
        out.push('\n');
        if section.path.is_empty() {
            for line in section.doc.lines().chain(fault_kinds().lines()) {
                out.push_str(&format!("# {line}\n"));
            }
        } else {
            out.push_str(&format!(
                "{:<23} # {}\n",
                format!("[{}]", section.path),
                section.doc
            ));
        }
        for key in section.keys {
            if matches!(key.allowed, Allowed::Table) {
                continue;
            }
            let name = key.path.rsplit('.').next().unwrap_or(key.path);
            let value = lookup(&doc, key.path).map_or_else(String::new, toml_text);
            let line = format!("{name} = {value}");
            out.push_str(&format!("{line:<23} # {}\n", comment(key)));
        }
    }
    out
}

/// Every key as a Markdown table (key, default, allowed, unit, what it
/// is): `dualctl scenario keys`, and `docs/scenario-keys.md`.
#[must_use]
pub fn markdown() -> String {
    let doc = default_doc();
    let mut out = String::new();
    for section in crate::SECTIONS {
        let title = if section.path.is_empty() {
            "top level".to_string()
        } else {
            format!("[{}]", section.path)
        };
        let mut about = section.doc.replace('\n', " ");
        if section.path.is_empty() {
            about.push(' ');
            about.push_str(&fault_kinds().replace('\n', " "));
        }
        let about = wrap(&about, 76);
        out.push_str(&format!(
            "\n### `{title}`\n\n{about}\n\n| key | default | allowed | unit | what it is |\n|---|---|---|---|---|\n"
        ));
        for key in section.keys {
            if matches!(key.allowed, Allowed::Table) {
                continue;
            }
            let value = lookup(&doc, key.path).map_or_else(String::new, toml_text);
            let mut allowed = key.allowed.bare(key.integer());
            if let Allowed::Range(Range { note, .. }) = key.allowed {
                if !note.is_empty() {
                    allowed.push_str(&format!(" ({note})"));
                }
            }
            out.push_str(&format!(
                "| `{}` | `{}` | {} | {} | {} |\n",
                key.path,
                value,
                allowed.replace('|', "\\|"),
                key.allowed.unit_name(),
                key.doc.replace('|', "\\|")
            ));
        }
    }
    out
}

/// The documentation's page of every key (`docs/scenario-keys.md`, kept
/// equal by a test): a header and [`markdown`].
#[must_use]
pub fn key_page() -> String {
    format!(
        "# Scenario keys\n\n\
         Every key of a scenario file, with its default, allowed values, unit and\n\
         meaning. Generated from the schema (`crates/scenario/src/sections.rs`,\n\
         `mujoco.rs`), where each key is stated once; `dualctl scenario default`\n\
         prints the same as a commented TOML file. Do not edit by hand: run\n\
         `DUALCTL_BLESS=1 cargo test -p dualctl-scenario`.\n{}",
        markdown()
    )
}

/// The help of the front-end option that sets key `path` (a CLI flag, a
/// keyword argument): `what` it is, the key's allowed values unless they
/// are names the text already lists, its default, and the key, all from
/// the schema: `Control period T, in (0, 1] s [default: 0.05]
/// (controller.period)`. Panics on a key the schema does not have.
#[must_use]
pub fn key_help(path: &str, what: &str) -> String {
    let key = find(path).unwrap_or_else(|| panic!("{path} is no scenario key"));
    let default = lookup(&default_doc(), path).map_or_else(String::new, |v| match v {
        toml::Value::String(s) => s.clone(),
        other => toml_text(other),
    });
    let allowed = match key.allowed {
        Allowed::Names(_) | Allowed::Bool | Allowed::Table => String::new(),
        _ => format!(", {}", key.allowed_text()),
    };
    format!("{what}{allowed} [default: {default}] ({path})")
}

/// The name of `names` closest to the unknown `name`, if one is close
/// enough to be what was meant: at most one edit (insert, delete,
/// substitute, swap) per three characters, at least one, by the
/// Damerau-Levenshtein distance of the `strsim` crate clap uses; the
/// closest without underscores first, ties to the more similar by
/// Jaro-Winkler. `frction` → `friction`, `kd` → `k_d`,
/// `vo` → `v0`; `nope` → none.
#[must_use]
pub fn nearest<'a>(name: &str, names: impl IntoIterator<Item = &'a str>) -> Option<&'a str> {
    let most = (name.chars().count() / 3).max(1);
    // A missing or extra underscore is the commonest slip (`kd` for `k_d`):
    // distances without them come first.
    let bare = |s: &str| s.replace('_', "");
    names
        .into_iter()
        .filter(|n| *n != name)
        .map(|n| {
            let rank = (
                strsim::damerau_levenshtein(&bare(name), &bare(n)),
                strsim::damerau_levenshtein(name, n),
            );
            (rank, strsim::jaro_winkler(name, n), n)
        })
        .filter(|((_, d), _, _)| *d <= most)
        .min_by(|a, b| a.0.cmp(&b.0).then(b.1.total_cmp(&a.1)))
        .map(|(_, _, n)| n)
}

/// `" (did you mean `x`?)"` for the key closest to the unknown `path`: a
/// key of its section when the section is known (`controller.kd` →
/// `controller.k_d`), else any key or section of the schema; or `""`.
#[must_use]
pub fn did_you_mean(path: &str) -> String {
    let (section, name) = path.rsplit_once('.').unwrap_or(("", path));
    let within = crate::SECTIONS
        .iter()
        .find(|s| s.path == section && !section.is_empty());
    let found = match within {
        Some(s) => nearest(
            name,
            s.keys
                .iter()
                .map(|k| k.path.rsplit('.').next().unwrap_or(k.path)),
        )
        .map(|n| format!("{section}.{n}")),
        None => nearest(
            path,
            crate::SECTIONS
                .iter()
                .flat_map(|s| s.keys.iter().map(|k| k.path).chain([s.path]))
                .filter(|p| !p.is_empty()),
        )
        .map(str::to_string),
    };
    found.map_or_else(String::new, |n| format!(" (did you mean `{n}`?)"))
}
