//! `dualctl merge`: the finished shards of a Monte Carlo study
//! ([`crate::montecarlo::shard`]) read, checked and joined into the outputs of the
//! unsharded run ([`check`], [`Merged::write`]), byte-identical to a run
//! on one machine but `timing.json`. Above both the shard split and the
//! Monte Carlo outputs it writes.

use crate::analysis::{analyse, render_outputs};
use crate::error::{Result, StudyError};
use crate::journal::{first_difference, settings_hash};
use crate::montecarlo::shard::{Shard, ShardRecord, RULE, SHARD_FILE};
use crate::montecarlo::{MonteCarloOutcome, OUTPUT_FILES};
use crate::output::{check_claimable, fnv1a64, set_identity, write_atomic, write_json};
use dualctl_sim::montecarlo::{CostRow, COSTS_HEADER};
use dualctl_sim::ControllerKind;
use serde::Serialize;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// One finished shard, read.
#[derive(Debug, Clone)]
struct Read {
    dir: PathBuf,
    record: ShardRecord,
    meta_text: String,
    /// Its `costs.csv`, verified against the record's checksum.
    text: String,
    /// Its rows in the file's order, in chunks of about [`CHUNK_ROWS`]
    /// (each trial's rows in one chunk), so that the merge frees each
    /// chunk once its rows are gathered.
    rows: Vec<Vec<CostRow>>,
    /// Its runs of consecutive rows of one trial, in the file's order.
    groups: Vec<Group>,
    /// Whether every line ends in a newline with no white space before it
    /// (as dualctl writes them): its lines can be copied as they are.
    bare: bool,
}

/// The fields of the line being read (see [`read_shard`]).
struct LineFields<'a> {
    /// Its first byte.
    start: usize,
    /// The first byte of its field being read.
    field: usize,
    /// Its commas so far.
    commas: usize,
    /// Its first ten fields.
    fields: [&'a str; 11],
}

impl LineFields<'_> {
    fn new(start: usize) -> Self {
        Self {
            start,
            field: start,
            commas: 0,
            fields: [""; 11],
        }
    }
}

/// The rows of a chunk of [`Read::rows`] (6.8 MB): large enough to be
/// its own mapping, given back to the system when freed. (A few trials in
/// the unit tests, so that they cross chunks.)
const CHUNK_ROWS: usize = if cfg!(test) { 40 } else { 1 << 16 };

/// A trial's rows start a new chunk when fewer than this are left in the
/// current one.
const CHUNK_SLACK: usize = if cfg!(test) { 8 } else { 64 };

/// A run of consecutive rows of one trial in a shard's `costs.csv`.
#[derive(Debug, Clone, Copy)]
struct Group {
    trial: u64,
    /// Its chunk of [`Read::rows`] and its rows there.
    rows: (usize, usize, usize),
    /// Its lines, each with its newline (byte offsets into [`Read::text`]).
    bytes: (usize, usize),
}

/// The merged `costs.csv` as the shards' own lines: each trial's lines
/// copied from the shard that holds it, in trial order (see
/// [`Merged::write`]).
#[derive(Debug, Clone)]
struct Lines {
    texts: Vec<String>,
    /// Per trial, in order: the shard (index into `texts`) and the byte
    /// range of its lines.
    spans: Vec<(u32, usize, usize)>,
}

fn merge_error(text: String) -> StudyError {
    StudyError::Merge(text)
}

/// Reads the finished shard in `dir`.
fn read_shard(dir: &Path) -> Result<Read> {
    let d = dir.display();
    if !dir.is_dir() {
        return Err(merge_error(format!("'{d}' is not a folder")));
    }
    let record_path = dir.join(SHARD_FILE);
    if !record_path.exists() {
        return Err(merge_error(if dir.join("costs.partial.csv").exists() {
            format!("'{d}' holds an unfinished shard (a journal, no {SHARD_FILE}): resume it first")
        } else {
            format!("'{d}' is not a shard's folder (no {SHARD_FILE})")
        }));
    }
    let text = crate::output::read::read_text(
        &record_path,
        crate::output::read::SETTINGS_CAP,
        "shard record",
    )?;
    let record: ShardRecord = serde_json::from_str(&text).map_err(|e| {
        merge_error(format!(
            "'{}' is not a shard record: {e}",
            record_path.display()
        ))
    })?;
    if record.command != "montecarlo"
        || record.rule != RULE
        || Shard::new(record.index, record.count).is_err()
    {
        return Err(merge_error(format!(
            "'{}' is not a shard record of this dualctl (command {}, rule '{}', shard {}/{})",
            record_path.display(),
            record.command,
            record.rule,
            record.index,
            record.count
        )));
    }
    let meta_path = dir.join("montecarlo.json");
    let meta_text = crate::output::read::read_text(
        &meta_path,
        crate::output::read::SETTINGS_CAP,
        "settings file",
    )?;
    let hash = format!("{:016x}", settings_hash(&meta_text));
    if hash != record.settings_hash {
        return Err(merge_error(format!(
            "'{}' does not match {SHARD_FILE}'s settings hash ({hash}, the record has {}): changed after the shard finished",
            meta_path.display(),
            record.settings_hash
        )));
    }
    let costs_path = dir.join("costs.csv");
    let costs =
        crate::output::read::read_capped(&costs_path, crate::output::read::TABLE_CAP, "costs.csv")?;
    if format!("{:016x}", fnv1a64(&costs)) != record.costs_fnv1a64 {
        return Err(merge_error(format!(
            "'{}' was changed after the shard finished (its checksum differs from {SHARD_FILE}'s)",
            costs_path.display()
        )));
    }
    let text = crate::output::read::utf8(&costs_path, costs)?;
    let bytes = text.as_bytes();
    let end = memchr::memchr(b'\n', bytes).unwrap_or(bytes.len());
    if text[..end].strip_suffix('\r').unwrap_or(&text[..end]) != COSTS_HEADER {
        return Err(merge_error(format!(
            "'{}' does not start with the costs.csv header",
            costs_path.display()
        )));
    }
    let shard = record.shard();
    let mut rows: Vec<Vec<CostRow>> = Vec::new();
    let mut groups: Vec<Group> = Vec::with_capacity(record.trials as usize);
    let mut bare = true;
    // The lines as `str::lines` splits them, each split at its commas as
    // `CostRow::from_csv` splits it: one SIMD pass over the whole file for
    // both (8·10⁶ lines at 10⁶ trials).
    let mut line = LineFields::new(end + 1);
    let mut finish = |line: &LineFields, end: usize, n: usize| -> Result<()> {
        let start = line.start;
        let next = (end + 1).min(bytes.len());
        let last = &text[line.field..end];
        bare &= end < bytes.len() && last.trim_end().len() == last.len();
        let row = (line.commas == 10)
            .then(|| {
                let mut f = line.fields;
                f[10] = last;
                CostRow::from_fields(&f)
            })
            .flatten()
            .ok_or_else(|| {
                merge_error(format!(
                    "'{}':{n}: not a costs.csv row",
                    costs_path.display()
                ))
            })?;
        if row.trial >= record.study_trials || !shard.holds(row.trial) {
            return Err(merge_error(format!(
                "'{}': trial {} is not one of shard {shard}'s of a study of {} trials",
                costs_path.display(),
                row.trial,
                record.study_trials
            )));
        }
        match groups.last_mut() {
            Some(g) if g.trial == row.trial => {
                g.rows.2 += 1;
                g.bytes.1 = next;
            }
            _ => {
                // A new trial: a new chunk when this one is (nearly) full.
                if rows
                    .last()
                    .is_none_or(|c| c.len() + CHUNK_SLACK > CHUNK_ROWS)
                {
                    rows.push(Vec::with_capacity(CHUNK_ROWS));
                }
                let (chunk, at) = (rows.len() - 1, rows[rows.len() - 1].len());
                groups.push(Group {
                    trial: row.trial,
                    rows: (chunk, at, at + 1),
                    bytes: (start, next),
                });
            }
        }
        rows.last_mut().expect("a chunk").push(row);
        Ok(())
    };
    let mut n = 2;
    let body = line.start;
    if body < bytes.len() {
        for at in memchr::memchr2_iter(b',', b'\n', &bytes[body..]) {
            let at = body + at;
            if bytes[at] == b',' {
                if line.commas < 10 {
                    line.fields[line.commas] = &text[line.field..at];
                }
                line.commas += 1;
                line.field = at + 1;
            } else {
                finish(&line, at, n)?;
                n += 1;
                line = LineFields::new(at + 1);
            }
        }
        if line.start < bytes.len() {
            finish(&line, bytes.len(), n)?;
        }
    }
    Ok(Read {
        dir: dir.to_path_buf(),
        record,
        meta_text,
        text,
        rows,
        groups,
        bare,
    })
}

/// The shards of one study, checked and merged (nothing written yet). Its
/// parts are read through its methods: `costs.csv` is written from the
/// shards' lines, which must stay those of [`rows`](Self::rows).
#[derive(Debug, Clone)]
pub struct Merged {
    /// Every row, sorted by trial and controller (the unsharded
    /// `costs.csv`'s).
    rows: Vec<CostRow>,
    /// The study's `montecarlo.json` text.
    meta_text: String,
    /// The study's settings hash.
    settings_hash: u64,
    /// The shards' folders and records, in the order given.
    shards: Vec<(PathBuf, ShardRecord)>,
    /// `costs.csv` as the shards' lines, when every trial's lines are in
    /// controller order and bare (always, for shards dualctl wrote).
    lines: Option<Lines>,
}

impl Merged {
    /// Every row, sorted by trial and controller (the unsharded
    /// `costs.csv`'s).
    #[must_use]
    pub fn rows(&self) -> &[CostRow] {
        &self.rows
    }

    /// The study's `montecarlo.json` text.
    #[must_use]
    pub fn meta_text(&self) -> &str {
        &self.meta_text
    }

    /// The study's settings hash.
    #[must_use]
    pub fn settings_hash(&self) -> u64 {
        self.settings_hash
    }

    /// The shards' folders and records, in the order given.
    #[must_use]
    pub fn shards(&self) -> &[(PathBuf, ShardRecord)] {
        &self.shards
    }
}

#[derive(Serialize)]
struct MergeTiming<'a> {
    wall_seconds: f64,
    threads: usize,
    merged_from: Vec<&'a Path>,
}

/// Reads and checks the shards in `dirs` (see the [module docs](self)):
/// one study, every trial exactly once. A refusal
/// ([`StudyError::Merge`]) names the folder or the trial and what is
/// wrong.
pub fn check(dirs: &[PathBuf]) -> Result<Merged> {
    use rayon::prelude::*;
    if dirs.is_empty() {
        return Err(merge_error("no shard folders given".into()));
    }
    // The shards are read and parsed in parallel, then checked in the
    // order given: a refusal is the one reading them one after another
    // would give (a shard's read error only once the shards before it
    // passed their checks).
    let mut reads = dirs
        .par_iter()
        .map(|d| read_shard(d))
        .collect::<Vec<Result<Read>>>()
        .into_iter();
    let first = reads.next().expect("at least one shard")?;
    let first_meta_text = first.meta_text.clone();
    let first_dir = first.dir.clone();
    let first_record = first.record.clone();
    let study_trials = first_record.study_trials;
    let n = usize::try_from(study_trials).unwrap_or(usize::MAX);
    // The shard (position in `dirs`) holding each trial, and its run of
    // rows there.
    let mut owner: Vec<u32> = vec![u32::MAX; n];
    let mut run: Vec<u32> = vec![0; n];
    let mut shards = Vec::with_capacity(dirs.len());
    let mut held: Vec<Read> = Vec::with_capacity(dirs.len());
    let first_meta: Option<serde_json::Value> = serde_json::from_str(&first_meta_text).ok();
    // The baselines the study ran beside the eight (its scenario's
    // `montecarlo.baselines`; the same in every shard: same settings hash).
    let baselines: Vec<ControllerKind> = first_meta
        .as_ref()
        .and_then(|m| m.pointer("/scenario/montecarlo/baselines"))
        .and_then(|v| serde_json::from_value(v.clone()).ok())
        .unwrap_or_default();
    for (i, read) in std::iter::once(Ok(first)).chain(reads).enumerate() {
        let read = read?;
        let d = read.dir.display().to_string();
        if read.record.settings_hash != first_record.settings_hash {
            let what = match (
                &first_meta,
                serde_json::from_str::<serde_json::Value>(&read.meta_text).ok(),
            ) {
                (Some(a), Some(b)) => first_difference(a, &b)
                    .map(|(k, x, y)| {
                        format!(": {k} is {y} there, {x} in '{}'", first_dir.display())
                    })
                    .unwrap_or_default(),
                _ => String::new(),
            };
            return Err(merge_error(format!(
                "'{d}' is a shard of another study (settings hash {}, '{}' has {}){what}; nothing was written",
                read.record.settings_hash,
                first_dir.display(),
                first_record.settings_hash
            )));
        }
        if read.record.study_trials != study_trials {
            return Err(merge_error(format!(
                "'{d}' is a shard of a study of {} trials, '{}' of {study_trials}; nothing was written",
                read.record.study_trials,
                first_dir.display()
            )));
        }
        let shard = read.record.shard();
        // One row per controller and trial: the eight, the baselines of
        // the settings (the same for every shard) and those the study
        // registered (the settings identity names them).
        let roster = dualctl_sim::custom::roster_of(
            read.rows
                .iter()
                .flatten()
                .map(|r| r.controller)
                .chain(baselines.iter().map(|&k| k.into())),
        );
        for (g, &Group { trial: t, rows, .. }) in read.groups.iter().enumerate() {
            let group = &read.rows[rows.0][rows.1..rows.2];
            let whole =
                dualctl_sim::custom::is_whole_trial(group.iter().map(|r| r.controller), &roster);
            let slot = &mut owner[t as usize];
            if *slot != u32::MAX {
                let other = &shards
                    .get(*slot as usize)
                    .map_or(&read.dir, |(p, _): &(PathBuf, ShardRecord)| p);
                let other_shard = shards
                    .get(*slot as usize)
                    .map_or(shard, |(_, r): &(PathBuf, ShardRecord)| r.shard());
                return Err(merge_error(format!(
                    "trial {t} is in two shards: '{}' ({other_shard}) and '{d}' ({shard}); nothing was written",
                    other.display()
                )));
            }
            if !whole {
                return Err(merge_error(format!(
                    "'{d}': trial {t} has {} rows, not one of each of the {} controllers; nothing was written",
                    group.len(),
                    if roster.len() == ControllerKind::PAPER.len() { "eight".to_string() } else { roster.len().to_string() }
                )));
            }
            *slot = i as u32;
            run[t as usize] = u32::try_from(g).unwrap_or(u32::MAX);
        }
        shards.push((read.dir.clone(), read.record.clone()));
        held.push(read);
    }
    let missing = owner.iter().filter(|o| **o == u32::MAX).count();
    if let Some(t) = owner.iter().position(|o| *o == u32::MAX) {
        let count = first_record.count;
        return Err(merge_error(format!(
            "trial {t} is in none of the shards given ({missing} trials missing; trial {t} is shard {}/{count}'s); nothing was written",
            t as u64 % count
        )));
    }
    // The rows in trial order, gathered from the shards' runs (no sort:
    // the owner of each trial is known); each trial's rows in controller
    // order, as a shard's `costs.csv` has them. A shard read in its file's
    // order (always, for one dualctl wrote: its trials ascend) frees each
    // chunk once its last run is gathered, so the rows are not held twice.
    let total = held.iter().flat_map(|r| &r.rows).map(Vec::len).sum();
    let mut all: Vec<CostRow> = Vec::with_capacity(total);
    let mut spans = Vec::with_capacity(n);
    let mut in_order = held.iter().all(|r| r.bare);
    // Per shard: the run its file's order reads next (`None` once the
    // merge reads it in another order: then nothing of it is freed early).
    let mut next_run: Vec<Option<usize>> = vec![Some(0); held.len()];
    for (&s, &g) in owner.iter().zip(&run) {
        let (s, g) = (s as usize, g as usize);
        let read = &mut held[s];
        let group = read.groups[g];
        let (chunk, a, b) = group.rows;
        let rows = &read.rows[chunk][a..b];
        in_order &= rows.windows(2).all(|w| w[0].controller < w[1].controller);
        all.extend_from_slice(rows);
        spans.push((s as u32, group.bytes.0, group.bytes.1));
        next_run[s] = next_run[s].filter(|&r| r == g).map(|r| r + 1);
        let chunk_done = read.groups.get(g + 1).is_none_or(|n| n.rows.0 != chunk);
        if next_run[s].is_some() && chunk_done {
            read.rows[chunk] = Vec::new();
        }
    }
    let lines = if in_order {
        Some(Lines {
            texts: held.into_iter().map(|r| r.text).collect(),
            spans,
        })
    } else {
        // Each (trial, controller) is one row (checked above): the
        // unstable sort's order is the only one.
        drop(held);
        all.par_sort_unstable_by_key(|r| (r.trial, r.controller));
        None
    };
    Ok(Merged {
        rows: all,
        settings_hash: settings_hash(&first_meta_text),
        meta_text: first_meta_text,
        shards,
        lines,
    })
}

impl Merged {
    /// Writes the outputs of the unsharded study into the prepared folder
    /// `out`: `montecarlo.json`, `costs.csv`, `summary.csv`, `stats.json`,
    /// the figures and `report.md` as `dualctl montecarlo` writes them, and
    /// `timing.json` (the merge's time and its shards).
    pub fn write(self, out: &Path) -> Result<MonteCarloOutcome> {
        let started = Instant::now();
        check_claimable(out, &OUTPUT_FILES)?;
        // costs.csv (mostly the kernel's copy of a gigabyte at 10⁶ trials)
        // is written under its temporary name while the statistics are
        // computed and their files rendered; it is renamed into place, and
        // they are written, only once all succeeded: a refusal of the
        // statistics leaves nothing.
        let meta: serde_json::Value =
            serde_json::from_str(&self.meta_text).map_err(|e| StudyError::Io {
                path: out.join("montecarlo.json"),
                source: e.into(),
            })?;
        let costs_path = out.join("costs.csv");
        let (staged, analysis) = rayon::join(
            || match &self.lines {
                Some(lines) => stage_lines(&costs_path, lines),
                None => crate::journal::stage_costs_csv(&costs_path, &self.rows)
                    .map(crate::output::CheckedFile::into_parts),
            },
            || {
                let analysis = analyse(&self.rows)?;
                let rendered = render_outputs(&analysis, &meta)?;
                Ok::<_, StudyError>((analysis, rendered))
            },
        );
        let (analysis, rendered) = analysis?;
        let (costs, checksum) = staged?;
        set_identity(out, "montecarlo", Some(self.settings_hash))?;
        write_atomic(
            &out.join("montecarlo.json"),
            format!("{}\n", self.meta_text.trim()).as_bytes(),
        )?;
        // costs.csv synced and renamed beside the writes of the statistics'
        // files and figures (the first error in this order is reported).
        let (costs, outputs) =
            rayon::join(|| costs.commit_checked(checksum), || rendered.write(out));
        costs?;
        outputs?;
        let wall_seconds = started.elapsed().as_secs_f64();
        write_json(
            &out.join("timing.json"),
            &MergeTiming {
                wall_seconds,
                threads: rayon::current_num_threads(),
                merged_from: self.shards.iter().map(|(p, _)| p.as_path()).collect(),
            },
        )?;
        // The rows move into the outcome: 10⁶ trials are 8·10⁶ rows, not
        // copied once more.
        Ok(MonteCarloOutcome {
            rows: self.rows,
            analysis,
            wall_seconds,
            threads: rayon::current_num_threads(),
            warnings: Vec::new(),
            faults: crate::analysis::faults_of(&meta),
        })
    }
}

/// Writes `costs.csv` from the shards' own lines ([`Lines`]) to the
/// temporary file of `path`, unclaimed and not committed
/// ([`AtomicFile::create_unclaimed`](crate::output::AtomicFile::create_unclaimed)),
/// with the FNV-1a 64 checksum of its bytes computed beside the writes:
/// the header, then each trial's lines in trial order, each with its
/// newline (every shard [`Read::bare`]). The bytes are those
/// [`write_costs_csv`](crate::journal::write_costs_csv) writes for the
/// merged rows: each shard's text is verified to be the one its writer
/// formatted (the record's checksum), and a value's shortest round-trip
/// form parses back to the value and formats again the same; no float is
/// formatted again.
fn stage_lines(path: &Path, lines: &Lines) -> Result<(crate::output::AtomicFile, u64)> {
    use std::io::Write as _;
    let mut f = crate::output::AtomicFile::create_unclaimed(path)?;
    let parts = || {
        std::iter::once(COSTS_HEADER.as_bytes())
            .chain(std::iter::once(&b"\n"[..]))
            .chain(
                lines
                    .spans
                    .iter()
                    .map(|&(s, a, b)| &lines.texts[s as usize].as_bytes()[a..b]),
            )
    };
    // The hash (a serial chain, a byte at a time) on one worker, the
    // writes (the kernel's copies) on the other.
    let (written, checksum) = rayon::join(
        || parts().try_for_each(|p| f.write_all(p)),
        || crate::output::fnv1a64_parts(parts()),
    );
    written.map_err(|e| StudyError::Io {
        path: path.to_path_buf(),
        source: e,
    })?;
    Ok((f, checksum))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::journal::costs_csv;
    use crate::output::{prepare_out, recorded_checksum, verify_checksum, OutMode};
    use dualctl_sim::trial::TrialParams;

    const TRIALS: u64 = 23;
    const META: &str = "{\n  \"command\": \"montecarlo\",\n  \"synthetic\": true\n}";

    /// The rows of `shard` of a synthetic study of [`TRIALS`] trials
    /// (costs `cost(trial, controller)`).
    fn rows(shard: Shard, cost: impl Fn(u64, usize) -> f64) -> Vec<CostRow> {
        let mut rows = Vec::new();
        for t in shard.trials(TRIALS) {
            let x = t as f64;
            for (k, c) in ControllerKind::PAPER.into_iter().enumerate() {
                rows.push(CostRow {
                    trial: t,
                    controller: c.into(),
                    cost: cost(t, k),
                    params: TrialParams {
                        load_mass: 0.1 / (x + 1.0),
                        load_offset: 0.01 * x.sin(),
                        friction_r: 0.1 + 1e-9 * x,
                        friction_l: 0.15 - 1e-7 / (x + 3.0),
                    },
                    max_torque: 2.0 + 1.0 / (x + 7.0),
                    diverged: false,
                    diverged_at: None,
                    partial_cost: cost(t, k),
                });
            }
        }
        rows
    }

    fn varied(t: u64, k: usize) -> f64 {
        ((t as f64 + 1.0) * 0.37 + k as f64).ln_1p() / 3.0
    }

    /// Writes shard `i` of `count` into `dir` with `text` as its costs.csv
    /// (the record's checksum is `text`'s: as a writer that formats rows
    /// another way would record it).
    fn write_shard(dir: &Path, i: u64, count: u64, text: &str, rows: &[CostRow]) {
        std::fs::create_dir_all(dir).unwrap();
        let shard = Shard::new(i, count).unwrap();
        let mut record = ShardRecord::new(settings_hash(META), shard, TRIALS, rows);
        record.costs_fnv1a64 = format!("{:016x}", fnv1a64(text.as_bytes()));
        std::fs::write(dir.join("costs.csv"), text).unwrap();
        std::fs::write(dir.join("montecarlo.json"), format!("{META}\n")).unwrap();
        std::fs::write(
            dir.join(SHARD_FILE),
            serde_json::to_string_pretty(&record).unwrap(),
        )
        .unwrap();
    }

    /// A shard's costs.csv made from its rows.
    type Edit = dyn Fn(&[CostRow]) -> String;

    /// Three shards, shard 1's text made by `edit` from its rows' text.
    fn shards(root: &Path, edit: impl Fn(&[CostRow]) -> String) -> Vec<PathBuf> {
        (0..3)
            .map(|i| {
                let dir = root.join(format!("s{i}"));
                let rows = rows(Shard::new(i, 3).unwrap(), varied);
                let text = if i == 1 {
                    edit(&rows)
                } else {
                    costs_csv(&rows)
                };
                write_shard(&dir, i, 3, &text, &rows);
                dir
            })
            .collect()
    }

    /// Merges `dirs` into a fresh folder under `root`: its costs.csv.
    fn merge_into(root: &Path, dirs: &[PathBuf]) -> (Vec<CostRow>, bool, Vec<u8>) {
        let merged = check(dirs).unwrap();
        let copied = merged.lines.is_some();
        let out = prepare_out(Some(&root.join("out")), "montecarlo", OutMode::Fresh).unwrap();
        let outcome = merged.write(&out).unwrap();
        let bytes = std::fs::read(out.join("costs.csv")).unwrap();
        // The recorded checksum is the file's, and an edit is refused.
        let path = out.join("costs.csv");
        assert_eq!(recorded_checksum(&path), Some(fnv1a64(&bytes)));
        verify_checksum(&path, &bytes).unwrap();
        let mut edited = bytes.clone();
        *edited.last_mut().unwrap() = b' ';
        assert!(verify_checksum(&path, &edited).is_err());
        (outcome.rows, copied, bytes)
    }

    /// The merged costs.csv of the shards as dualctl writes them.
    fn canonical_costs() -> Vec<u8> {
        let root = tempfile::tempdir().unwrap();
        let dirs = shards(root.path(), costs_csv);
        merge_into(root.path(), &dirs).2
    }

    /// Shards as dualctl writes them: the lines are copied, and the bytes
    /// are those of formatting the merged rows, sorted by trial and
    /// controller; the rows are the shards' rows.
    #[test]
    fn copied_lines_are_the_formatted_rows() {
        let root = tempfile::tempdir().unwrap();
        let dirs = shards(root.path(), costs_csv);
        let (rows, copied, bytes) = merge_into(root.path(), &dirs);
        assert!(copied);
        assert_eq!(bytes, costs_csv(&rows).into_bytes());
        let mut expected: Vec<CostRow> = (0..3)
            .flat_map(|i| super::tests::rows(Shard::new(i, 3).unwrap(), varied))
            .collect();
        expected.sort_by_key(|r| (r.trial, r.controller));
        assert_eq!(rows, expected);
    }

    /// A shard whose trials descend (its lines as dualctl writes them, its
    /// record rewritten to match): its lines are copied all the same, and
    /// none of its rows is freed before it is gathered (the merge reads it
    /// against its file's order).
    #[test]
    fn a_shard_read_against_its_order_is_merged_whole() {
        let canonical = canonical_costs();
        let root = tempfile::tempdir().unwrap();
        let dirs = shards(root.path(), |r| {
            let mut r = r.to_vec();
            r.sort_by_key(|r| (std::cmp::Reverse(r.trial), r.controller));
            costs_csv(&r)
        });
        // Several chunks in every shard (CHUNK_ROWS in the tests).
        assert!(rows(Shard::new(1, 3).unwrap(), varied).len() > CHUNK_ROWS);
        let (rows, copied, bytes) = merge_into(root.path(), &dirs);
        assert!(copied);
        assert_eq!(bytes, canonical);
        assert_eq!(bytes, costs_csv(&rows).into_bytes());
    }

    /// A shard whose lines are not as dualctl writes them (CRLF, white
    /// space after the last field, a trial's rows out of controller order,
    /// no final newline), with a matching checksum: its rows are read, and
    /// the merged costs.csv is formatted from the rows, as dualctl writes
    /// it; the same bytes as from the shards dualctl would write.
    #[test]
    fn lines_not_as_written_are_formatted_again() {
        let canonical = canonical_costs();
        let crlf = |r: &[CostRow]| costs_csv(r).replace('\n', "\r\n");
        // (The header must be the header, white space and all.)
        let spaces = |r: &[CostRow]| {
            let text = costs_csv(r);
            let (header, body) = text.split_once('\n').unwrap();
            format!("{header}\n{}", body.replace('\n', " \t\n"))
        };
        let unterminated = |r: &[CostRow]| costs_csv(r).trim_end().to_string();
        let reversed = |r: &[CostRow]| {
            let mut r = r.to_vec();
            r.sort_by_key(|r| (r.trial, std::cmp::Reverse(r.controller)));
            costs_csv(&r)
        };
        let edits: [(&str, &Edit); 4] = [
            ("crlf", &crlf),
            ("spaces", &spaces),
            ("unterminated", &unterminated),
            ("reversed", &reversed),
        ];
        for (name, edit) in edits {
            let root = tempfile::tempdir().unwrap();
            let dirs = shards(root.path(), edit);
            let (rows, copied, bytes) = merge_into(root.path(), &dirs);
            assert!(!copied, "{name}");
            assert_eq!(bytes, canonical, "{name}");
            assert_eq!(bytes, costs_csv(&rows).into_bytes(), "{name}");
        }
    }

    /// Statistics that cannot be computed (every cost equal: Kruskal-Wallis
    /// is degenerate) are refused, and the folder is left as it was:
    /// costs.csv, written beside them, is neither renamed into place nor
    /// left as a temporary file.
    #[test]
    fn refused_statistics_leave_nothing() {
        let root = tempfile::tempdir().unwrap();
        let dirs: Vec<PathBuf> = (0..2)
            .map(|i| {
                let dir = root.path().join(format!("s{i}"));
                let rows = rows(Shard::new(i, 2).unwrap(), |_, _| 0.5);
                write_shard(&dir, i, 2, &costs_csv(&rows), &rows);
                dir
            })
            .collect();
        let merged = check(&dirs).unwrap();
        assert!(merged.lines.is_some());
        let out =
            prepare_out(Some(&root.path().join("out")), "montecarlo", OutMode::Fresh).unwrap();
        let before: Vec<_> = std::fs::read_dir(&out)
            .unwrap()
            .map(|e| e.unwrap().file_name())
            .collect();
        let e = merged.write(&out).unwrap_err();
        assert!(e.to_string().contains("Kruskal"), "{e}");
        let after: Vec<_> = std::fs::read_dir(&out)
            .unwrap()
            .map(|e| e.unwrap().file_name())
            .collect();
        assert_eq!(before, after);
    }
}
