//! `dualctl merge`: the finished shards of a Monte Carlo study
//! ([`crate::montecarlo::shard`]) read, checked and joined into the outputs of the
//! unsharded run ([`check`], [`Merged::write`]), byte-identical to a run
//! on one machine but `timing.json`. Above both the shard split and the
//! Monte Carlo outputs it writes.

use crate::analysis::{analyse, write_outputs};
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
    rows: Vec<CostRow>,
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
    let mut lines = text.lines();
    if lines.next() != Some(COSTS_HEADER) {
        return Err(merge_error(format!(
            "'{}' does not start with the costs.csv header",
            costs_path.display()
        )));
    }
    let shard = record.shard();
    let mut rows = Vec::with_capacity(record.trials as usize * 8);
    for (n, line) in lines.enumerate() {
        let row = CostRow::from_csv(line).ok_or_else(|| {
            merge_error(format!(
                "'{}':{}: not a costs.csv row",
                costs_path.display(),
                n + 2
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
        rows.push(row);
    }
    Ok(Read {
        dir: dir.to_path_buf(),
        record,
        meta_text,
        rows,
    })
}

/// The shards of one study, checked and merged (nothing written yet).
#[derive(Debug, Clone)]
pub struct Merged {
    /// Every row, sorted by trial and controller (the unsharded
    /// `costs.csv`'s).
    pub rows: Vec<CostRow>,
    /// The study's `montecarlo.json` text.
    pub meta_text: String,
    /// The study's settings hash.
    pub settings_hash: u64,
    /// The shards' folders and records, in the order given.
    pub shards: Vec<(PathBuf, ShardRecord)>,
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
    // The shard (position in `dirs`) holding each trial.
    let mut owner: Vec<u32> = vec![u32::MAX; n];
    let mut shards = Vec::with_capacity(dirs.len());
    let mut all: Vec<CostRow> = Vec::with_capacity(n.saturating_mul(8));
    let first_meta: Option<serde_json::Value> = serde_json::from_str(&first_meta_text).ok();
    // The baselines the study ran beside the eight (its scenario's
    // `montecarlo.baselines`; the same in every shard: same settings hash).
    let baselines: Vec<ControllerKind> = first_meta
        .as_ref()
        .and_then(|m| m.pointer("/scenario/montecarlo/baselines"))
        .and_then(|v| serde_json::from_value(v.clone()).ok())
        .unwrap_or_default();
    for (i, read) in std::iter::once(Ok(first)).chain(reads).enumerate() {
        let mut read = read?;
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
                .map(|r| r.controller)
                .chain(baselines.iter().map(|&k| k.into())),
        );
        let mut k = 0;
        while k < read.rows.len() {
            let t = read.rows[k].trial;
            let mut end = k;
            while end < read.rows.len() && read.rows[end].trial == t {
                end += 1;
            }
            let group = &read.rows[k..end];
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
            k = end;
        }
        all.append(&mut read.rows);
        shards.push((read.dir, read.record));
    }
    let missing = owner.iter().filter(|o| **o == u32::MAX).count();
    if let Some(t) = owner.iter().position(|o| *o == u32::MAX) {
        let count = first_record.count;
        return Err(merge_error(format!(
            "trial {t} is in none of the shards given ({missing} trials missing; trial {t} is shard {}/{count}'s); nothing was written",
            t as u64 % count
        )));
    }
    // Each (trial, controller) is one row (checked above): the unstable
    // sort's order is the only one.
    all.par_sort_unstable_by_key(|r| (r.trial, r.controller));
    Ok(Merged {
        rows: all,
        settings_hash: settings_hash(&first_meta_text),
        meta_text: first_meta_text,
        shards,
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
        let analysis = analyse(&self.rows)?;
        set_identity(out, "montecarlo", Some(self.settings_hash))?;
        let meta: serde_json::Value =
            serde_json::from_str(&self.meta_text).map_err(|e| StudyError::Io {
                path: out.join("montecarlo.json"),
                source: e.into(),
            })?;
        write_atomic(
            &out.join("montecarlo.json"),
            format!("{}\n", self.meta_text.trim()).as_bytes(),
        )?;
        // costs.csv (mostly the kernel's copy of a gigabyte at 10⁶ trials)
        // beside the statistics' files and figures (each file the same
        // either way; the first error in this order is reported).
        let (costs, outputs) = rayon::join(
            || crate::journal::write_costs_csv(&out.join("costs.csv"), &self.rows),
            || write_outputs(out, &analysis, &meta),
        );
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
