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
//! of its `costs.csv`). [`check`](crate::montecarlo::merge::check) reads the folders of a study's shards
//! and refuses, naming the folder or the trial, a folder that is not a
//! finished shard, a shard of another study (its settings hash or number of
//! trials differ), an edited `costs.csv`, a trial held twice and a trial
//! held by none; [`Merged::write`](crate::montecarlo::merge::Merged::write) then writes the outputs of an unsharded
//! run (`costs.csv`, `summary.csv`, `stats.json`, the figures,
//! `report.md`), the same bytes but `timing.json`.

use crate::config::ConfigError;
use crate::journal::costs_csv;
use crate::output::fnv1a64;
use dualctl_sim::montecarlo::CostRow;
use serde::{Deserialize, Serialize};
use std::fmt;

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
    /// The study's settings hash ([`settings_hash`](crate::journal::settings_hash) of `montecarlo.json`),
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
