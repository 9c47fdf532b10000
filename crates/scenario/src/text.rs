//! The one translator of toml and serde messages into the schema's words,
//! and the key a TOML error is about.

use crate::error::ConfigError;
use crate::{Scenario, SEED_ALLOWED};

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
        let (name, expected) = rest.split_once(", expected ")?;
        let section = key.rsplit_once('.').map_or("", |(s, _)| s);
        let within = if section.is_empty() {
            "a known key".to_string()
        } else {
            format!("a known key of [{section}]")
        };
        let known = quoted(expected);
        let name = name.trim_matches('`');
        let hint = crate::schema::nearest(name, known.iter().map(|q| q.trim_matches('"')))
            .map_or_else(String::new, |n| format!(" (did you mean `{n}`?)"));
        (
            String::new(),
            format!(
                "{within}{hint}: {} (see `dualctl scenario default`)",
                known.join(", ")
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
    let base = key.split('[').next().unwrap_or(key);
    let range = probe
        .and(crate::schema::find(base))
        .filter(|k| !matches!(k.allowed, crate::schema::Allowed::Table))
        .map(crate::schema::Key::allowed_text);
    match range {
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
