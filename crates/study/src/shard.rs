//! Sharded Monte Carlo studies: one study split over machines (a Slurm job
//! array, a cluster's nodes) and merged back, byte-identical to a run on
//! one machine.
//!
//! # Which trials a shard runs
//! Shard `I/N` runs the trials `t` with `t mod N = I` (modulo, not
//! contiguous blocks). Trials are independent and each is drawn from the
//! master seed and its index alone, so either split gives the same rows;
//! modulo is chosen because (a) shard sizes differ by at most one trial
//! for any number of trials, and (b) a study grown from `T` to `T' > T`
//! trials keeps every shard's earlier trials in that same shard (the
//! settings hash leaves the number of trials out, so `--resume` of a shard
//! only runs the new ones), where contiguous blocks would move trials
//! between shards.
//!
//! # Files
//! A shard's folder holds the journal of [`crate::journal`] for its trials
//! only, then `costs.csv` (its rows, sorted) and the shard record
//! [`SHARD_FILE`] ([`ShardRecord`]: the settings hash, `I`, `N`, the rule,
//! the study's and the shard's number of trials, and the FNV-1a checksum
//! of its `costs.csv`). [`check`] reads the folders of a study's shards
//! and refuses, naming the folder or the trial, a folder that is not a
//! finished shard, a shard of another study (its settings hash or number of
//! trials differ), an edited `costs.csv`, a trial held twice and a trial
//! held by none; [`Merged::write`] then writes the outputs of an unsharded
//! run (`costs.csv`, `summary.csv`, `stats.json`, the figures,
//! `report.md`), the same bytes but `timing.json`.

use crate::analysis::{analyse, write_outputs};
use crate::config::ConfigError;
use crate::error::{Result, StudyError};
use crate::journal::{costs_csv, first_difference, settings_hash};
use crate::montecarlo::{MonteCarloOutcome, OUTPUT_FILES};
use crate::write::{check_claimable, fnv1a64, set_identity, write_atomic, write_json};
use dualctl_sim::montecarlo::{CostRow, COSTS_HEADER};
use dualctl_sim::ControllerKind;
use serde::{Deserialize, Serialize};
use std::fmt;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// The shard record's file name in a shard's folder.
pub const SHARD_FILE: &str = "shard.json";

/// The rule of [`Shard::holds`], as [`ShardRecord::rule`] states it.
pub const RULE: &str = "trial mod count = index";

/// The largest number of shards.
pub const MAX_SHARDS: u64 = 1_000_000;

/// Shard `index` of `count` of a study: the trials `t ≡ index (mod
/// count)`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Shard {
    /// `I`, 0-based, below `count`.
    pub index: u64,
    /// `N`, the number of shards (1 to [`MAX_SHARDS`]).
    pub count: u64,
}

impl Shard {
    fn error(value: &str) -> ConfigError {
        ConfigError {
            key: "shard".into(),
            value: value.into(),
            allowed: format!("I/N with N from 1 to {MAX_SHARDS} and I from 0 to N-1 (e.g. 0/4)"),
        }
    }

    /// Shard `index/count`, checked.
    pub fn new(index: u64, count: u64) -> Result<Self, ConfigError> {
        if count == 0 || count > MAX_SHARDS || index >= count {
            return Err(Self::error(&format!("{index}/{count}")));
        }
        Ok(Self { index, count })
    }

    /// Parses `I/N` (e.g. `3/16`).
    pub fn parse(text: &str) -> Result<Self, ConfigError> {
        let (i, n) = text.split_once('/').ok_or_else(|| Self::error(text))?;
        let num = |s: &str| s.trim().parse::<u64>().map_err(|_| Self::error(text));
        Self::new(num(i)?, num(n)?).map_err(|_| Self::error(text))
    }

    /// Whether trial `t` is this shard's.
    #[must_use]
    pub fn holds(&self, t: u64) -> bool {
        t % self.count == self.index
    }

    /// This shard's trials of a study of `study_trials`, ascending.
    #[must_use]
    pub fn trials(&self, study_trials: u64) -> Vec<u64> {
        (self.index..study_trials)
            .step_by(usize::try_from(self.count).unwrap_or(usize::MAX))
            .collect()
    }
}

impl fmt::Display for Shard {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}/{}", self.index, self.count)
    }
}

/// `shard.json`: what a finished shard's folder holds.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct ShardRecord {
    /// Always `"montecarlo"`.
    pub command: String,
    /// The study's settings hash ([`settings_hash`] of `montecarlo.json`),
    /// 16 hex digits.
    pub settings_hash: String,
    /// `I`.
    pub index: u64,
    /// `N`.
    pub count: u64,
    /// Which trials the shard holds ([`RULE`]).
    pub rule: String,
    /// The study's number of trials.
    pub study_trials: u64,
    /// The shard's number of trials.
    pub trials: u64,
    /// Its first and last trial (`null` for a shard with none).
    pub first_trial: Option<u64>,
    /// See `first_trial`.
    pub last_trial: Option<u64>,
    /// FNV-1a 64 of the shard's `costs.csv`, 16 hex digits.
    pub costs_fnv1a64: String,
}

impl ShardRecord {
    /// The record of `shard` of a study of settings hash `hash` and
    /// `study_trials` trials whose `costs.csv` holds `rows`.
    #[must_use]
    pub fn new(hash: u64, shard: Shard, study_trials: u64, rows: &[CostRow]) -> Self {
        let trials = shard.trials(study_trials);
        Self {
            command: "montecarlo".into(),
            settings_hash: format!("{hash:016x}"),
            index: shard.index,
            count: shard.count,
            rule: RULE.into(),
            study_trials,
            trials: trials.len() as u64,
            first_trial: trials.first().copied(),
            last_trial: trials.last().copied(),
            costs_fnv1a64: format!("{:016x}", fnv1a64(costs_csv(rows).as_bytes())),
        }
    }

    /// The shard.
    #[must_use]
    pub fn shard(&self) -> Shard {
        Shard {
            index: self.index,
            count: self.count,
        }
    }
}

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
    let text = crate::read::read_text(&record_path, crate::read::SETTINGS_CAP, "shard record")?;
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
    let meta_text = crate::read::read_text(&meta_path, crate::read::SETTINGS_CAP, "settings file")?;
    let hash = format!("{:016x}", settings_hash(&meta_text));
    if hash != record.settings_hash {
        return Err(merge_error(format!(
            "'{}' does not match {SHARD_FILE}'s settings hash ({hash}, the record has {}): changed after the shard finished",
            meta_path.display(),
            record.settings_hash
        )));
    }
    let costs_path = dir.join("costs.csv");
    let costs = crate::read::read_capped(&costs_path, crate::read::TABLE_CAP, "costs.csv")?;
    if format!("{:016x}", fnv1a64(&costs)) != record.costs_fnv1a64 {
        return Err(merge_error(format!(
            "'{}' was changed after the shard finished (its checksum differs from {SHARD_FILE}'s)",
            costs_path.display()
        )));
    }
    let text = crate::read::utf8(&costs_path, costs)?;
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
    let Some(first_dir) = dirs.first() else {
        return Err(merge_error("no shard folders given".into()));
    };
    let first = read_shard(first_dir)?;
    let study_trials = first.record.study_trials;
    let n = usize::try_from(study_trials).unwrap_or(usize::MAX);
    // The shard (position in `dirs`) holding each trial.
    let mut owner: Vec<u32> = vec![u32::MAX; n];
    let mut shards = Vec::with_capacity(dirs.len());
    let mut all: Vec<CostRow> = Vec::with_capacity(n.saturating_mul(8));
    let first_meta: Option<serde_json::Value> = serde_json::from_str(&first.meta_text).ok();
    for (i, dir) in dirs.iter().enumerate() {
        let read = if i == 0 {
            first.clone()
        } else {
            read_shard(dir)?
        };
        let d = read.dir.display();
        if read.record.settings_hash != first.record.settings_hash {
            let what = match (
                &first_meta,
                serde_json::from_str::<serde_json::Value>(&read.meta_text).ok(),
            ) {
                (Some(a), Some(b)) => first_difference(a, &b)
                    .map(|(k, x, y)| {
                        format!(": {k} is {y} there, {x} in '{}'", first.dir.display())
                    })
                    .unwrap_or_default(),
                _ => String::new(),
            };
            return Err(merge_error(format!(
                "'{d}' is a shard of another study (settings hash {}, '{}' has {}){what}; nothing was written",
                read.record.settings_hash,
                first.dir.display(),
                first.record.settings_hash
            )));
        }
        if read.record.study_trials != study_trials {
            return Err(merge_error(format!(
                "'{d}' is a shard of a study of {} trials, '{}' of {study_trials}; nothing was written",
                read.record.study_trials,
                first.dir.display()
            )));
        }
        let shard = read.record.shard();
        // Eight rows per trial, one per controller.
        let mut k = 0;
        while k < read.rows.len() {
            let t = read.rows[k].trial;
            let mut end = k;
            while end < read.rows.len() && read.rows[end].trial == t {
                end += 1;
            }
            let group = &read.rows[k..end];
            let whole = group.len() == 8
                && ControllerKind::ALL
                    .iter()
                    .all(|c| group.iter().filter(|r| r.controller == *c).count() == 1);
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
                    "'{d}': trial {t} has {} rows, not one of each of the eight controllers; nothing was written",
                    group.len()
                )));
            }
            *slot = i as u32;
            k = end;
        }
        all.extend_from_slice(&read.rows);
        shards.push((read.dir, read.record));
    }
    let missing = owner.iter().filter(|o| **o == u32::MAX).count();
    if let Some(t) = owner.iter().position(|o| *o == u32::MAX) {
        let count = first.record.count;
        return Err(merge_error(format!(
            "trial {t} is in none of the shards given ({missing} trials missing; trial {t} is shard {}/{count}'s); nothing was written",
            t as u64 % count
        )));
    }
    all.sort_by_key(|r| (r.trial, r.controller));
    Ok(Merged {
        rows: all,
        settings_hash: settings_hash(&first.meta_text),
        meta_text: first.meta_text,
        shards,
    })
}

impl Merged {
    /// Writes the outputs of the unsharded study into the prepared folder
    /// `out`: `montecarlo.json`, `costs.csv`, `summary.csv`, `stats.json`,
    /// the figures and `report.md` as `dualctl montecarlo` writes them, and
    /// `timing.json` (the merge's time and its shards).
    pub fn write(&self, out: &Path) -> Result<MonteCarloOutcome> {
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
        crate::write::write_atomic_checked(
            &out.join("costs.csv"),
            costs_csv(&self.rows).as_bytes(),
        )?;
        write_outputs(out, &analysis, &meta)?;
        let wall_seconds = started.elapsed().as_secs_f64();
        write_json(
            &out.join("timing.json"),
            &MergeTiming {
                wall_seconds,
                threads: 1,
                merged_from: self.shards.iter().map(|(p, _)| p.as_path()).collect(),
            },
        )?;
        Ok(MonteCarloOutcome {
            rows: self.rows.clone(),
            analysis,
            wall_seconds,
            threads: 1,
            warnings: Vec::new(),
            faults: crate::analysis::faults_of(&meta),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parse_and_trials() {
        let s = Shard::parse("1/4").unwrap();
        assert_eq!(s.trials(10), vec![1, 5, 9]);
        assert_eq!(s.to_string(), "1/4");
        for bad in ["4/4", "1", "a/2", "0/0", "-1/3", "1/2000000"] {
            let e = Shard::parse(bad).unwrap_err();
            assert_eq!(e.key, "shard");
            assert_eq!(e.value, bad);
        }
        // Every trial in exactly one shard.
        let n = 7;
        let mut seen = [0; 23];
        for i in 0..n {
            for t in Shard::new(i, n).unwrap().trials(23) {
                seen[t as usize] += 1;
            }
        }
        assert!(seen.iter().all(|c| *c == 1));
    }
}
