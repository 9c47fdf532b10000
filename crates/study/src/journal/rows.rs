//! The rows of a journal: their line format and checksum, reading a journal
//! back with the problems of its bad lines, and the first difference of
//! two settings.

use super::*;

/// The journal line of `row` (no newline): its CSV text, the settings hash
/// and the checksum.
#[must_use]
pub fn journal_line(row: &CostRow, identity: u64) -> String {
    let csv = row.to_csv();
    let id = format!("{identity:016x}");
    let sum = checksum(&id, &csv);
    format!("{csv},{id},{sum:016x}")
}

/// What is wrong with a journal line that was dropped.
#[derive(Debug, Clone, PartialEq, Eq)]
#[non_exhaustive]
pub enum RowProblem {
    /// Not valid UTF-8.
    NotUtf8,
    /// Not a journal row (wrong number of fields, no checksum: e.g. a row
    /// of an older journal format).
    Malformed,
    /// The checksum does not match the row (the row was changed).
    Checksum,
    /// The row belongs to another study (its settings hash, 16 hex digits).
    OtherStudy(String),
    /// The checksum matches but a value is not valid (e.g. a cost `NaN`).
    Invalid,
    /// The trial is beyond the study's number of trials.
    BeyondTrials(u64),
    /// Another row of this trial was dropped, or the trial has a duplicate
    /// or missing controller: the whole trial is run again.
    IncompleteTrial(u64),
    /// The trial belongs to another shard of the study (this folder runs
    /// a shard that does not hold it).
    OtherShard(u64),
    /// The last line has no end (a write cut short by a kill or a full
    /// disk).
    Torn,
}

/// A journal line dropped on resume (its trial is run again).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct JournalWarning {
    /// The journal.
    pub path: PathBuf,
    /// 1-based line number (0 for a trial as a whole).
    pub line: usize,
    /// What is wrong.
    pub problem: RowProblem,
}

impl fmt::Display for JournalWarning {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let what = match &self.problem {
            RowProblem::NotUtf8 => "not valid UTF-8".to_string(),
            RowProblem::Malformed => "not a journal row (wrong fields or no checksum)".to_string(),
            RowProblem::Checksum => "checksum mismatch (the row was changed)".to_string(),
            RowProblem::OtherStudy(h) => {
                format!("belongs to another study (settings hash {h})")
            }
            RowProblem::Invalid => "invalid value".to_string(),
            RowProblem::Torn => "torn last line (a write cut short)".to_string(),
            RowProblem::BeyondTrials(t) => format!("trial {t} is beyond the study's trials"),
            RowProblem::OtherShard(t) => {
                return write!(
                    f,
                    "{}: trial {t} belongs to another shard; dropped",
                    self.path.display()
                )
            }
            RowProblem::IncompleteTrial(t) => {
                return write!(
                    f,
                    "{}: trial {t} is incomplete after dropping bad rows; it is run again",
                    self.path.display()
                )
            }
        };
        write!(
            f,
            "{}:{}: {what}; dropped, its trial is run again",
            self.path.display(),
            self.line
        )
    }
}

/// What a journal holds.
#[derive(Debug, Clone, Default)]
pub struct JournalRead {
    /// The complete trials (eight valid rows each), by trial.
    pub done: BTreeMap<u64, Vec<CostRow>>,
    /// The lines dropped.
    pub warnings: Vec<JournalWarning>,
    /// Rows with a valid checksum of this study.
    pub own_rows: usize,
    /// Rows with a valid checksum of another study.
    pub foreign_rows: usize,
    /// The settings hash of the first foreign row.
    pub foreign_hash: Option<String>,
    /// Whether the file must be rewritten (a torn tail, a dropped line, no
    /// header).
    pub needs_rewrite: bool,
}

/// Parses one journal line against `identity`.
pub(super) fn parse_line(line: &str, identity: &str) -> std::result::Result<CostRow, RowProblem> {
    let mut parts = line.rsplitn(3, ',');
    let (Some(sum), Some(id), Some(csv)) = (parts.next(), parts.next(), parts.next()) else {
        return Err(RowProblem::Malformed);
    };
    let (Ok(sum), true) = (
        u64::from_str_radix(sum, 16),
        sum.len() == 16 && id.len() == 16,
    ) else {
        return Err(RowProblem::Malformed);
    };
    if csv.split(',').count() != 11 {
        return Err(RowProblem::Malformed);
    }
    if checksum(id, csv) != sum {
        return Err(RowProblem::Checksum);
    }
    if id != identity {
        return Err(RowProblem::OtherStudy(id.to_string()));
    }
    CostRow::from_csv(csv).ok_or(RowProblem::Invalid)
}

/// Reads the journal at `path` for the study of settings hash `identity`
/// with `trials` trials: complete trials only, every dropped line a
/// warning.
pub fn read_journal(path: &Path, identity: u64, trials: u64) -> Result<JournalRead> {
    read_journal_with(path, identity, trials, &builtin_roster())
}

/// [`read_journal`] for a study whose trials each have one row of every
/// controller of `roster`.
pub fn read_journal_with(
    path: &Path,
    identity: u64,
    trials: u64,
    roster: &[ControllerId],
) -> Result<JournalRead> {
    let mut out = JournalRead::default();
    let mut reader =
        match crate::output::read::open_capped(path, crate::output::read::TABLE_CAP, "journal") {
            Ok(r) => r,
            Err(StudyError::Io { source, .. }) if source.kind() == std::io::ErrorKind::NotFound => {
                return Ok(out)
            }
            Err(e) => return Err(e),
        };
    let id = format!("{identity:016x}");
    let mut rows: BTreeMap<u64, Vec<CostRow>> = BTreeMap::new();
    let mut bad_trials: Vec<u64> = Vec::new();
    let mut buf = Vec::new();
    let mut n = 0;
    let mut header = false;
    loop {
        buf.clear();
        let read = reader
            .read_until(b'\n', &mut buf)
            .map_err(|e| StudyError::from_read(path, e))?;
        if read == 0 {
            break;
        }
        n += 1;
        let warn = |problem| JournalWarning {
            path: path.to_path_buf(),
            line: n,
            problem,
        };
        if buf.last() != Some(&b'\n') {
            // A torn last line (a kill mid-write): dropped with a warning,
            // its trial run again.
            out.warnings.push(warn(RowProblem::Torn));
            if let Some(t) = std::str::from_utf8(&buf)
                .ok()
                .and_then(|l| l.split(',').next())
                .and_then(|t| t.parse::<u64>().ok())
            {
                bad_trials.push(t);
            }
            break;
        }
        let Ok(line) = std::str::from_utf8(&buf[..buf.len() - 1]) else {
            out.warnings.push(warn(RowProblem::NotUtf8));
            continue;
        };
        let line = line.trim_end_matches('\r');
        if n == 1 && line == JOURNAL_HEADER {
            header = true;
            continue;
        }
        if line.is_empty() {
            continue;
        }
        match parse_line(line, &id) {
            Ok(row) if row.trial >= trials => {
                out.own_rows += 1;
                out.warnings.push(warn(RowProblem::BeyondTrials(row.trial)));
            }
            Ok(row) => {
                out.own_rows += 1;
                rows.entry(row.trial).or_default().push(row);
            }
            Err(p) => {
                if let RowProblem::OtherStudy(h) = &p {
                    out.foreign_rows += 1;
                    out.foreign_hash.get_or_insert_with(|| h.clone());
                }
                // The trial of a changed row, if its first field says.
                if let Some(t) = line.split(',').next().and_then(|t| t.parse::<u64>().ok()) {
                    bad_trials.push(t);
                }
                out.warnings.push(warn(p));
            }
        }
    }
    if !header || !out.warnings.is_empty() {
        out.needs_rewrite = true;
    }
    for (t, rs) in rows {
        let complete = is_whole_trial(rs.iter().map(|r| r.controller), roster);
        if complete {
            out.done.insert(t, rs);
        } else {
            out.needs_rewrite = true;
            if bad_trials.contains(&t) || rs.len() > roster.len() {
                out.warnings.push(JournalWarning {
                    path: path.to_path_buf(),
                    line: 0,
                    problem: RowProblem::IncompleteTrial(t),
                });
            }
        }
    }
    Ok(out)
}

/// The trials of settings JSON `v` (`trials`, or the scenario's).
pub(super) fn trials_of(v: &Value) -> u64 {
    v.get("trials")
        .and_then(Value::as_u64)
        .or_else(|| {
            v.pointer("/scenario/montecarlo/trials")
                .and_then(Value::as_u64)
        })
        .unwrap_or(0)
}

/// Settings JSON `v` without its number of trials (a run may grow).
pub(super) fn without_trials(v: &Value) -> Value {
    let mut v = v.clone();
    if let Some(o) = v.as_object_mut() {
        o.remove("trials");
    }
    if let Some(mc) = v
        .pointer_mut("/scenario/montecarlo")
        .and_then(Value::as_object_mut)
    {
        mc.remove("trials");
    }
    v
}

/// The first setting in which `old` and `new` (settings JSON) differ: the
/// scenario key (e.g. `simulation.seed`) when the difference is in the
/// scenario, otherwise the field; with both values.
#[must_use]
pub fn first_difference(old: &Value, new: &Value) -> Option<(String, String, String)> {
    if let (Some(a), Some(b)) = (old.get("scenario"), new.get("scenario")) {
        if let Some(d) = diff(a, b, "") {
            return Some(d);
        }
    }
    diff(old, new, "")
}

pub(super) fn diff(a: &Value, b: &Value, path: &str) -> Option<(String, String, String)> {
    let show = |v: Option<&Value>| match v {
        None => "(absent)".to_string(),
        Some(Value::String(s)) => s.clone(),
        Some(v) => v.to_string(),
    };
    match (a, b) {
        (Value::Object(x), Value::Object(y)) => {
            let mut keys: Vec<&String> = x.keys().chain(y.keys()).collect();
            keys.sort();
            keys.dedup();
            for k in keys {
                let p = if path.is_empty() {
                    k.clone()
                } else {
                    format!("{path}.{k}")
                };
                match (x.get(k), y.get(k)) {
                    (Some(u), Some(v)) => {
                        if let Some(d) = diff(u, v, &p) {
                            return Some(d);
                        }
                    }
                    (u, v) => return Some((p, show(u), show(v))),
                }
            }
            None
        }
        (Value::Array(x), Value::Array(y)) if x.len() == y.len() => x
            .iter()
            .zip(y)
            .enumerate()
            .find_map(|(i, (u, v))| diff(u, v, &format!("{path}[{i}]"))),
        _ if a == b => None,
        _ => Some((
            if path.is_empty() {
                "settings".into()
            } else {
                path.to_string()
            },
            show(Some(a)),
            show(Some(b)),
        )),
    }
}
