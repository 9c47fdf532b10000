//! Scenario files: an error located at its file, line and column.

use crate::error::ConfigError;
use crate::text::translate_toml_error;
use crate::Scenario;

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
    /// the file, line, column, key and allowed range ([`FileError`]). A
    /// caller that goes on to [`build`](Self::build) the scenario (after its
    /// own overrides) reads it with [`parse_file_text`](Self::parse_file_text)
    /// instead, so that the scenario is validated once.
    pub fn from_file_text(path: &std::path::Path, text: &str) -> Result<Self, FileError> {
        let sc = Self::parse_file_text(path, text)?;
        sc.validate().map_err(|e| locate(path, text, &e))?;
        Ok(sc)
    }

    /// Parses the text of scenario file `path` without validating its
    /// values (syntax, types, unknown keys); an error is located as in
    /// [`from_file_text`](Self::from_file_text). A value error met later
    /// (by [`build`](Self::build)) is located with [`locate`].
    pub fn parse_file_text(path: &std::path::Path, text: &str) -> Result<Self, FileError> {
        Self::from_toml(text).map_err(|e| {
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
        })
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
