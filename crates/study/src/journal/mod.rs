//! The Monte Carlo journal: a study of many trials that survives being
//! killed and resumes bit-identically, on any thread count.
//!
//! # Files
//! - `costs.partial.csv`: the journal. A first line `# dualctl journal 2
//!   ...` ([`JOURNAL_HEADER`]), then each finished trial's eight rows,
//!   appended in one write, flushed and synced to disk, so a kill loses at
//!   most the trials in flight. The journal is only ever appended to or
//!   atomically replaced ([`write_atomic`]); a torn last line (a kill
//!   mid-write) is dropped on resume with a [`JournalWarning`]
//!   ([`RowProblem::Torn`]) and its trial run again.
//! - `costs.csv`: written (atomically, sorted by trial) when every trial is
//!   done; the journal is then removed. Its rows carry no checksum; the
//!   file's checksum is recorded in the folder's manifest
//!   ([`write_atomic_checked`](crate::output::write_atomic_checked)), and a
//!   resume that would re-use an edited `costs.csv` is refused
//!   ([`Refusal::Changed`]). A `costs.csv` of an older dualctl, with no
//!   checksum recorded, is re-used unverified, as before.
//! - `montecarlo.json`: the study's settings, checked on resume. One that
//!   is not UTF-8 or not JSON is damaged: the study is identified by the
//!   journal's rows if they are its own, and refused
//!   ([`Refusal::Damaged`], naming the file and the parser's reason)
//!   otherwise.
//!
//! # Integrity
//! Each journal row is the [`CostRow::to_csv`] text followed by two
//! fields: the study's settings hash ([`settings_hash`]) and a checksum
//! over both, each 16 hex digits ([`journal_line`]). Both are 64-bit
//! FNV-1a ([`fnv1a64`]): deterministic and the same on every platform. On
//! resume a row that fails its checksum (an edited cost or load), that
//! belongs to another study (its settings hash differs), that is not UTF-8
//! or cannot be parsed is dropped with a [`JournalWarning`] (returned, not
//! printed) and its trial is run again. A study whose `montecarlo.json`
//! differs from this run's is refused naming the first differing setting
//! ([`Refusal::SettingDiffers`]); one whose `montecarlo.json` is missing is
//! identified by its rows' settings hash, and refused
//! ([`Refusal::ForeignJournal`]) if no row belongs to this run.
//!
//! The journal room: this file opens, appends to and finishes a journal;
//! `rows` holds the line format of its rows, reads a journal back and finds
//! the first difference between two settings; `identity` holds the
//! journal's header, a study's settings hash and a row's checksum.

mod rows;
pub use rows::*;

mod identity;
pub use identity::*;

use crate::error::{Refusal, Result, StudyError};
use crate::output::{claim, fnv1a64, remove, write_atomic};
use dualctl_sim::custom::{is_whole_trial, ControllerId};
use dualctl_sim::montecarlo::{CostRow, MonteCarlo, COSTS_HEADER};
use dualctl_sim::ControllerKind;
use rayon::prelude::*;
use serde_json::Value;
use std::collections::BTreeMap;
use std::fmt;
use std::fs::{File, OpenOptions};
use std::io::{BufRead, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Mutex;

/// How to treat existing results in the output directory.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Existing {
    /// Refuse if any result exists.
    Refuse,
    /// Continue a partial run (or re-use a finished one).
    Resume,
    /// Discard existing results.
    Overwrite,
}

/// The rows of a study and the journal lines dropped on the way.
#[derive(Debug, Clone)]
pub struct StudyRun {
    /// Every row, sorted by trial and controller.
    pub rows: Vec<CostRow>,
    /// Journal lines dropped on resume (their trials were run again).
    pub warnings: Vec<JournalWarning>,
}

/// Runs (or resumes) `study` into `dir`, calling `progress(done, total)`
/// after each trial. `meta` is the study's settings JSON
/// (`montecarlo.json`); see the [module docs](self) for what a resume
/// checks.
pub fn run_study(
    study: &MonteCarlo,
    dir: &Path,
    meta: &str,
    existing: Existing,
    threads: Option<usize>,
    progress: &(dyn Fn(u64, u64) + Sync),
) -> Result<StudyRun> {
    let all: Vec<u64> = (0..study.trials).collect();
    let journal = match Journal::open_with_roster(
        dir,
        meta,
        study.trials,
        &all,
        existing,
        &study.custom.roster(&study.baselines),
    )? {
        Opened::Finished(run) => {
            progress(study.trials, study.trials);
            return Ok(run);
        }
        Opened::Journal(j) => j,
    };
    let append = |rows: &[CostRow]| journal.append(rows);
    run_missing(
        study,
        &journal.missing(),
        study.trials,
        threads,
        &append,
        progress,
    )?;
    journal.finish()
}

/// Runs the trials `missing` of `study` on `threads` workers (all cores
/// when `None`), each trial's rows handed to `append` as it finishes;
/// `progress(done, total)` first for the trials already done, then after
/// each trial. The one loop of [`run_study`] and of
/// [`MonteCarloRun::run_missing`](crate::montecarlo::MonteCarloRun::run_missing).
pub(crate) fn run_missing(
    study: &MonteCarlo,
    missing: &[u64],
    total: u64,
    threads: Option<usize>,
    append: &(dyn Fn(&[CostRow]) -> Result<()> + Sync),
    progress: &(dyn Fn(u64, u64) + Sync),
) -> Result<()> {
    let counter = AtomicU64::new(total - missing.len() as u64);
    progress(counter.load(Ordering::SeqCst), total);
    if missing.is_empty() {
        return Ok(());
    }
    let pool = thread_pool(threads)?;
    pool.install(|| {
        missing
            .par_iter()
            .map(|&t| {
                let rows = study.run_trial(t).map_err(StudyError::from)?;
                append(&rows)?;
                let n = counter.fetch_add(1, Ordering::SeqCst) + 1;
                progress(n, total);
                Ok(())
            })
            .collect::<Result<()>>()
    })
}

/// What [`Journal::open`] found.
#[derive(Debug)]
pub enum Opened {
    /// The folder holds this study's finished `costs.csv` (resumed): its
    /// rows, nothing to run.
    Finished(StudyRun),
    /// The journal, open for appending.
    Journal(Journal),
}

/// An open Monte Carlo journal (`costs.partial.csv`): the trials done so
/// far, appended to by whoever runs the missing ones (the thread pool of
/// [`run_study`], or a front-end's own workers, e.g. Ray tasks), then
/// [`finish`](Journal::finish)ed into `costs.csv`. Appends from several
/// threads are safe (one locked write per trial, synced to disk).
#[derive(Debug)]
pub struct Journal {
    dir: PathBuf,
    path: PathBuf,
    identity: u64,
    study_trials: u64,
    trials: Vec<u64>,
    file: Mutex<File>,
    done: Mutex<BTreeMap<u64, Vec<CostRow>>>,
    warnings: Vec<JournalWarning>,
    roster: Vec<ControllerId>,
}

/// The paper's eight: the roster of a study with no baseline and no
/// registered controller.
#[must_use]
pub fn builtin_roster() -> Vec<ControllerId> {
    ControllerKind::PAPER.iter().map(|&k| k.into()).collect()
}

impl Journal {
    /// Opens (or creates) the journal of the study with settings JSON
    /// `meta` and `study_trials` trials in `dir`, for the trials `trials`
    /// (all of `0..study_trials`, or a shard's), with the checks of
    /// [`run_study`]: refuses a folder holding results unless `existing`
    /// allows it, a resume with other settings, a foreign journal. Rows of
    /// trials not in `trials` are dropped with a warning.
    pub fn open(
        dir: &Path,
        meta: &str,
        study_trials: u64,
        trials: &[u64],
        existing: Existing,
    ) -> Result<Opened> {
        Self::open_with_roster(dir, meta, study_trials, trials, existing, &builtin_roster())
    }

    /// [`open`](Self::open) for a study whose trials each have one row of
    /// every controller of `roster` (the eight and the registered ones,
    /// [`CustomControllers::roster`](dualctl_sim::CustomControllers::roster)).
    pub fn open_with_roster(
        dir: &Path,
        meta: &str,
        study_trials: u64,
        trials: &[u64],
        existing: Existing,
        roster: &[ControllerId],
    ) -> Result<Opened> {
        let final_path = dir.join("costs.csv");
        let journal_path = dir.join("costs.partial.csv");
        let meta_path = dir.join("montecarlo.json");
        let has_any = final_path.exists() || journal_path.exists();
        let refused = |kind| StudyError::Refused {
            dir: dir.to_path_buf(),
            kind,
        };
        match existing {
            Existing::Refuse if has_any => {
                return Err(refused(Refusal::HoldsStudy {
                    what: "Monte Carlo run",
                    command: "montecarlo",
                }))
            }
            Existing::Overwrite => {
                for p in [&final_path, &journal_path] {
                    if p.exists() {
                        remove(p)?;
                    }
                }
            }
            _ => {}
        }
        let identity = settings_hash(meta);
        let mut identified = false;
        // Why the folder's montecarlo.json cannot identify its study (not
        // UTF-8, not JSON), if it cannot.
        let mut damaged: Option<String> = None;
        if existing == Existing::Resume && meta_path.exists() {
            let bytes = crate::output::read::read_capped(
                &meta_path,
                crate::output::read::SETTINGS_CAP,
                "settings file",
            )?;
            let old = match crate::output::read::utf8(&meta_path, bytes) {
                Ok(t) => t,
                Err(e) => {
                    damaged = Some(e.to_string());
                    String::new()
                }
            };
            if damaged.is_none() && old.trim() != meta.trim() {
                match (
                    serde_json::from_str::<Value>(&old),
                    serde_json::from_str::<Value>(meta),
                ) {
                    // More trials grow the run (trial k's draws depend on
                    // the seed and k only); fewer would drop finished ones.
                    (Ok(a), Ok(b)) => {
                        match first_difference(&without_trials(&a), &without_trials(&b)) {
                            Some((key, journal, this_run)) => {
                                return Err(refused(Refusal::SettingDiffers {
                                    key,
                                    journal,
                                    this_run,
                                }))
                            }
                            None if trials_of(&b) < trials_of(&a) => {
                                return Err(refused(Refusal::SettingDiffers {
                                    key: "montecarlo.trials".into(),
                                    journal: trials_of(&a).to_string(),
                                    this_run: format!(
                                        "{} (a run can grow to more trials, not shrink)",
                                        trials_of(&b)
                                    ),
                                }))
                            }
                            None => identified = true,
                        }
                    }
                    // A damaged settings file: identify by the rows.
                    (Err(e), Ok(_)) => damaged = Some(format!("not JSON ({e})")),
                    _ => {
                        return Err(refused(Refusal::SettingsDiffer(
                            "Monte Carlo run (see its montecarlo.json)",
                        )))
                    }
                }
            } else if damaged.is_none() {
                identified = true;
            }
        }
        let damaged_refusal = |why: String| {
            refused(Refusal::Damaged {
                path: meta_path.clone(),
                why,
            })
        };
        let wanted: std::collections::BTreeSet<u64> = trials.iter().copied().collect();
        let mut grown: Option<BTreeMap<u64, Vec<CostRow>>> = None;
        if existing == Existing::Resume && final_path.exists() {
            // A finished run: re-use it, unless it was edited since.
            if let Some(why) = damaged {
                return Err(damaged_refusal(why));
            }
            let bytes = crate::output::read::read_capped(
                &final_path,
                crate::output::read::TABLE_CAP,
                "costs.csv",
            )?;
            crate::output::verify_checksum(&final_path, &bytes)?;
            let text = crate::output::read::utf8(&final_path, bytes)?;
            let rows: Vec<CostRow> = text.lines().skip(1).filter_map(CostRow::from_csv).collect();
            let ours = identified && rows.iter().all(|r| wanted.contains(&r.trial));
            if ours
                && rows.len() == wanted.len() * roster.len()
                && rows.iter().all(|r| roster.contains(&r.controller))
            {
                return Ok(Opened::Finished(StudyRun {
                    rows,
                    warnings: Vec::new(),
                }));
            }
            // A finished run grown to more trials: its whole trials join
            // the journal, the new ones run.
            let mut by_trial: BTreeMap<u64, Vec<CostRow>> = BTreeMap::new();
            for r in rows {
                by_trial.entry(r.trial).or_default().push(r);
            }
            let whole = by_trial
                .values()
                .all(|rs| is_whole_trial(rs.iter().map(|r| r.controller), roster));
            if !(ours && whole && by_trial.len() < wanted.len()) {
                return Err(refused(Refusal::Incomplete(final_path)));
            }
            grown = Some(by_trial);
        }
        let mut read = read_journal_with(&journal_path, identity, study_trials, roster)?;
        if let Some(finished) = grown.as_mut() {
            for (t, rs) in std::mem::take(finished) {
                read.done.entry(t).or_insert(rs);
            }
            read.needs_rewrite = true;
        }
        if !identified && read.own_rows == 0 && read.foreign_rows > 0 {
            if let Some(why) = damaged {
                return Err(damaged_refusal(why));
            }
            return Err(refused(Refusal::ForeignJournal {
                journal: journal_path,
                found: read.foreign_hash.unwrap_or_default(),
                expected: format!("{identity:016x}"),
            }));
        }
        // Trials of another shard: dropped (a journal only holds its own).
        let others: Vec<u64> = read
            .done
            .keys()
            .copied()
            .filter(|t| !wanted.contains(t))
            .collect();
        for t in others {
            read.done.remove(&t);
            read.needs_rewrite = true;
            read.warnings.push(JournalWarning {
                path: journal_path.clone(),
                line: 0,
                problem: RowProblem::OtherShard(t),
            });
        }
        crate::output::check_claimable(dir, &["costs.partial.csv", "costs.csv"])?;
        write_atomic(&meta_path, format!("{}\n", meta.trim()).as_bytes())?;
        let JournalRead {
            done,
            warnings,
            needs_rewrite,
            ..
        } = read;
        if needs_rewrite || !journal_path.exists() {
            // Complete, valid trials only, replaced atomically: a kill here
            // leaves the old journal or the new, never less.
            let mut text = String::with_capacity(done.len() * 8 * 160);
            text.push_str(JOURNAL_HEADER);
            text.push('\n');
            for rows in done.values() {
                for r in rows {
                    text.push_str(&journal_line(r, identity));
                    text.push('\n');
                }
            }
            write_atomic(&journal_path, text.as_bytes())?;
        } else {
            claim(&journal_path)?;
        }
        if grown.is_some() {
            // Its trials are in the journal now: the finished file of fewer
            // trials goes (the outputs are written again when the run ends).
            remove(&final_path)?;
        }
        let file = OpenOptions::new()
            .append(true)
            .open(&journal_path)
            .map_err(StudyError::io(&journal_path))?;
        Ok(Opened::Journal(Journal {
            dir: dir.to_path_buf(),
            path: journal_path,
            identity,
            study_trials,
            trials: wanted.into_iter().collect(),
            file: Mutex::new(file),
            done: Mutex::new(done),
            warnings,
            roster: roster.to_vec(),
        }))
    }

    /// The trials already done, ascending.
    #[must_use]
    pub fn done_trials(&self) -> Vec<u64> {
        self.lock_done().keys().copied().collect()
    }

    /// The trials still to run, ascending.
    #[must_use]
    pub fn missing(&self) -> Vec<u64> {
        let done = self.lock_done();
        self.trials
            .iter()
            .copied()
            .filter(|t| !done.contains_key(t))
            .collect()
    }

    /// The journal lines dropped on opening.
    #[must_use]
    pub fn warnings(&self) -> &[JournalWarning] {
        &self.warnings
    }

    /// The settings hash of the study.
    #[must_use]
    pub fn identity(&self) -> u64 {
        self.identity
    }

    /// The folder.
    #[must_use]
    pub fn dir(&self) -> &Path {
        &self.dir
    }

    fn lock_done(&self) -> std::sync::MutexGuard<'_, BTreeMap<u64, Vec<CostRow>>> {
        self.done
            .lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner)
    }

    /// Appends one finished trial (its eight rows, one per controller, of
    /// a trial of this journal) in one synced write. A trial already done
    /// is ignored (a retried task that finished twice). Rows that are not
    /// one whole trial of this journal are refused ([`StudyError::Rows`]).
    pub fn append(&self, rows: &[CostRow]) -> Result<()> {
        self.append_many(&[rows])
    }

    /// Appends finished trials (each its eight rows) in one synced write:
    /// a front-end's chunk of trials costs one `fsync`, not one per trial.
    /// A kill mid-write leaves a torn tail, dropped on resume with the
    /// trials it cut. Trials already done are ignored; nothing is written
    /// if any trial is not a whole trial of this journal
    /// ([`StudyError::Rows`]).
    pub fn append_many(&self, trials: &[&[CostRow]]) -> Result<()> {
        let bad = |why: String| StudyError::Rows(why);
        for rows in trials {
            let Some(first) = rows.first() else {
                return Err(bad("no rows (a trial has eight)".into()));
            };
            let t = first.trial;
            if rows.iter().any(|r| r.trial != t)
                || !is_whole_trial(rows.iter().map(|r| r.controller), &self.roster)
            {
                return Err(bad(format!(
                    "trial {t}: {} rows; a trial has one row of each of the {}",
                    rows.len(),
                    if self.roster.len() == ControllerKind::PAPER.len() {
                        "eight controllers".to_string()
                    } else {
                        format!("{} controllers", self.roster.len())
                    }
                )));
            }
            if t >= self.study_trials || self.trials.binary_search(&t).is_err() {
                return Err(bad(format!(
                    "trial {t} is not one of this run's trials (the study has {})",
                    self.study_trials
                )));
            }
        }
        let mut f = self
            .file
            .lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner);
        let mut done = self.lock_done();
        let mut text = String::new();
        let mut fresh: Vec<&[CostRow]> = Vec::with_capacity(trials.len());
        for rows in trials {
            let t = rows[0].trial;
            if done.contains_key(&t) || fresh.iter().any(|r| r[0].trial == t) {
                continue;
            }
            for r in *rows {
                text.push_str(&journal_line(r, self.identity));
                text.push('\n');
            }
            fresh.push(rows);
        }
        if fresh.is_empty() {
            return Ok(());
        }
        f.write_all(text.as_bytes())
            .map_err(StudyError::io(&self.path))?;
        f.flush().map_err(StudyError::io(&self.path))?;
        f.sync_data().map_err(StudyError::io(&self.path))?;
        for rows in fresh {
            let mut rows = rows.to_vec();
            rows.sort_by_key(|r| r.controller);
            done.insert(rows[0].trial, rows);
        }
        Ok(())
    }

    /// Writes `costs.csv` (sorted by trial and controller) once every trial
    /// is done, and removes the journal; refuses ([`StudyError::Rows`])
    /// while a trial is missing.
    pub fn finish(self) -> Result<StudyRun> {
        let missing = self.missing();
        if let Some(t) = missing.first() {
            return Err(StudyError::Rows(format!(
                "{} trials are not done yet (the first: trial {t})",
                missing.len()
            )));
        }
        let done = self
            .done
            .into_inner()
            .unwrap_or_else(std::sync::PoisonError::into_inner);
        let mut all: Vec<CostRow> = done.into_values().flatten().collect();
        all.sort_by_key(|r| (r.trial, r.controller));
        write_costs_csv(&self.dir.join("costs.csv"), &all)?;
        remove(&self.path)?;
        Ok(StudyRun {
            rows: all,
            warnings: self.warnings,
        })
    }
}

/// The text of `costs.csv` for `rows` (in their order): the header, then
/// one [`CostRow::to_csv`] line each.
#[must_use]
pub fn costs_csv(rows: &[CostRow]) -> String {
    let mut text = String::with_capacity(rows.len() * 120 + 128);
    text.push_str(COSTS_HEADER);
    text.push('\n');
    for r in rows {
        r.write_csv(&mut text);
        text.push('\n');
    }
    text
}

/// Rows formatted per task of [`write_costs_csv`].
const COSTS_CHUNK: usize = 1 << 14;

/// Writes [`costs_csv`]`(rows)` to `path` atomically with its checksum
/// recorded ([`CheckedFile`](crate::output::CheckedFile): the bytes and
/// checksum of [`write_atomic_checked`](crate::output::write_atomic_checked)
/// of the same text), streamed: the rows are formatted in chunks on the
/// worker threads and written in order, so 10⁶ trials never hold the whole
/// text (about 1 GB) in memory. The bytes do not depend on the threads.
pub fn write_costs_csv(path: &Path, rows: &[CostRow]) -> Result<()> {
    costs_csv_into(crate::output::CheckedFile::create(path)?, path, rows)?.commit()
}

/// [`write_costs_csv`] but not committed: `rows` written to the
/// temporary file of `path`, which is not claimed yet
/// ([`CheckedFile::create_unclaimed`](crate::output::CheckedFile::create_unclaimed));
/// [`CheckedFile::commit`](crate::output::CheckedFile::commit) claims it
/// and renames it into place, and dropping it leaves nothing.
pub fn stage_costs_csv(path: &Path, rows: &[CostRow]) -> Result<crate::output::CheckedFile> {
    costs_csv_into(
        crate::output::CheckedFile::create_unclaimed(path)?,
        path,
        rows,
    )
}

/// Writes [`costs_csv`]`(rows)` into `f` (the temporary file of `path`).
fn costs_csv_into(
    mut f: crate::output::CheckedFile,
    path: &Path,
    rows: &[CostRow],
) -> Result<crate::output::CheckedFile> {
    use rayon::prelude::*;
    use std::io::Write as _;
    let io = |e: std::io::Error| StudyError::Io {
        path: path.to_path_buf(),
        source: e,
    };
    f.write_all(COSTS_HEADER.as_bytes()).map_err(io)?;
    f.write_all(b"\n").map_err(io)?;
    // Two sets of buffers, kept from batch to batch (fresh memory for each,
    // a gigabyte in all page by page, cost more than the formatting): one
    // batch is written while the next is formatted on the other workers.
    let format = |batch: &[CostRow], buffers: &mut Vec<String>| {
        let chunks: Vec<&[CostRow]> = batch.chunks(COSTS_CHUNK).collect();
        buffers.resize_with(chunks.len(), String::new);
        buffers
            .par_iter_mut()
            .zip(chunks.par_iter())
            .for_each(|(s, c)| {
                s.clear();
                for r in *c {
                    r.write_csv(s);
                    s.push('\n');
                }
            });
    };
    let mut batches = rows.chunks(COSTS_CHUNK * 16);
    let (mut ready, mut spare) = (Vec::new(), Vec::new());
    if let Some(b) = batches.next() {
        format(b, &mut ready);
    }
    loop {
        let next = batches.next();
        let (written, ()) = rayon::join(
            || -> std::io::Result<()> {
                for s in &ready {
                    f.write_all(s.as_bytes())?;
                }
                Ok(())
            },
            || {
                if let Some(b) = next {
                    format(b, &mut spare);
                }
            },
        );
        written.map_err(io)?;
        if next.is_none() {
            break;
        }
        std::mem::swap(&mut ready, &mut spare);
    }
    Ok(f)
}

/// A pool of `threads` workers (all cores when `None`), for the studies'
/// parallel runs (results never depend on it).
pub(crate) fn thread_pool(threads: Option<usize>) -> Result<rayon::ThreadPool> {
    let mut builder = rayon::ThreadPoolBuilder::new();
    if let Some(n) = threads {
        builder = builder.num_threads(n);
    }
    builder.build().map_err(|e| StudyError::Pool(e.to_string()))
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::fs;

    /// The streamed `costs.csv` is the text of [`costs_csv`] byte for byte,
    /// over several batches of chunks and a diverged row, and its recorded
    /// checksum is that text's FNV-1a.
    #[test]
    fn streamed_costs_csv_is_the_text_and_its_checksum() {
        use dualctl_sim::trial::TrialParams;
        let params = TrialParams {
            load_mass: 1.25,
            load_offset: -0.1,
            friction_r: 0.2,
            friction_l: 0.3,
        };
        let n = 2 * COSTS_CHUNK * 16 + 1234;
        let rows: Vec<CostRow> = (0..n)
            .map(|i| CostRow {
                trial: (i / 8) as u64,
                controller: ControllerKind::PAPER[i % 8].into(),
                cost: if i == 77 {
                    f64::INFINITY
                } else {
                    1.0 / (i as f64 + 3.0)
                },
                params,
                max_torque: i as f64 * 1e-3,
                diverged: i == 77,
                diverged_at: (i == 77).then_some(12.5),
                partial_cost: 0.5,
            })
            .collect();
        let dir = tempfile::tempdir().unwrap();
        let out = dir.path().join("out");
        crate::output::prepare_out_dir(Some(&out), "montecarlo", false).unwrap();
        let path = out.join("costs.csv");
        write_costs_csv(&path, &rows).unwrap();
        let text = costs_csv(&rows);
        assert_eq!(fs::read(&path).unwrap(), text.as_bytes());
        assert_eq!(
            crate::output::recorded_checksum(&path),
            Some(crate::output::fnv1a64(text.as_bytes()))
        );
        crate::output::release(&out);
    }

    /// The Monte Carlo study of the default scenario with `trials` trials of
    /// a 3 s trajectory (the study of [`crate::montecarlo::study`]).
    fn study(trials: u64) -> MonteCarlo {
        let plan = crate::Scenario::default()
            .with_values([
                ("montecarlo.trials", toml::Value::Integer(trials as i64)),
                ("trajectory.duration", toml::Value::Float(3.0)),
            ])
            .unwrap()
            .build()
            .unwrap();
        crate::montecarlo::study(&plan)
    }

    #[test]
    fn identical_for_any_thread_count_and_after_resume() {
        let s = study(6);
        let a = tempfile::tempdir().unwrap();
        let b = tempfile::tempdir().unwrap();
        let ra = run_study(&s, a.path(), "{}", Existing::Refuse, Some(1), &|_, _| {})
            .unwrap()
            .rows;
        let rb = run_study(&s, b.path(), "{}", Existing::Refuse, Some(2), &|_, _| {})
            .unwrap()
            .rows;
        assert_eq!(ra, rb);
        let ca = fs::read(a.path().join("costs.csv")).unwrap();
        assert_eq!(ca, fs::read(b.path().join("costs.csv")).unwrap());
        // Refuses to overwrite a finished run.
        assert!(matches!(
            run_study(&s, a.path(), "{}", Existing::Refuse, None, &|_, _| {}),
            Err(StudyError::Refused { .. })
        ));
        // A partial journal (3 complete trials and a torn line) resumes to the same file.
        let c = tempfile::tempdir().unwrap();
        let mut journal = format!("{JOURNAL_HEADER}\n");
        for r in ra.iter().filter(|r| r.trial < 3) {
            journal.push_str(&journal_line(r, settings_hash("{}")));
            journal.push('\n');
        }
        journal.push_str("3,EKF-HCE,0.12");
        fs::write(c.path().join("costs.partial.csv"), journal).unwrap();
        fs::write(c.path().join("montecarlo.json"), "{}\n").unwrap();
        let ran = AtomicU64::new(0);
        let rc = run_study(&s, c.path(), "{}", Existing::Resume, Some(2), &|_, _| {
            ran.fetch_add(1, Ordering::SeqCst);
        })
        .unwrap()
        .rows;
        assert_eq!(rc, ra);
        assert_eq!(fs::read(c.path().join("costs.csv")).unwrap(), ca);
        // 1 initial report + 3 trials run.
        assert_eq!(ran.load(Ordering::SeqCst), 4);
        assert!(!c.path().join("costs.partial.csv").exists());
        // Resume with other settings is refused.
        assert!(matches!(
            run_study(
                &s,
                c.path(),
                "{\"x\":1}",
                Existing::Resume,
                None,
                &|_, _| {}
            ),
            Err(StudyError::Refused { .. })
        ));
    }

    /// A front-end's own workers (here: this thread, out of order, a trial
    /// twice) appending to an open journal give the thread pool's file.
    #[test]
    fn external_appends_equal_the_pool_run() {
        let s = study(5);
        let a = tempfile::tempdir().unwrap();
        let ra = run_study(&s, a.path(), "{}", Existing::Refuse, Some(2), &|_, _| {})
            .unwrap()
            .rows;
        let b = tempfile::tempdir().unwrap();
        let all: Vec<u64> = (0..5).collect();
        let Opened::Journal(j) = Journal::open(b.path(), "{}", 5, &all, Existing::Refuse).unwrap()
        else {
            panic!("a fresh folder opens a journal");
        };
        let trial = |t: u64| s.run_trial(t).unwrap();
        let (t4, t1, t0) = (trial(4), trial(1), trial(0));
        j.append_many(&[&t4, &t1, &t4]).unwrap();
        assert_eq!(j.missing(), vec![0, 2, 3]);
        // Not a whole trial, or not this run's: refused, nothing written.
        assert!(matches!(j.append(&t0[..7]), Err(StudyError::Rows(_))));
        let mut beyond = t0.clone();
        for r in &mut beyond {
            r.trial = 9;
        }
        assert!(matches!(
            j.append_many(&[&t0, &beyond]),
            Err(StudyError::Rows(_))
        ));
        assert_eq!(j.missing(), vec![0, 2, 3]);
        assert!(matches!(j.finish(), Err(StudyError::Rows(_))));
        let Opened::Journal(j) = Journal::open(b.path(), "{}", 5, &all, Existing::Resume).unwrap()
        else {
            panic!("a partial folder opens its journal");
        };
        assert_eq!(j.missing(), vec![0, 2, 3]);
        for t in [3, 0, 2] {
            j.append(&trial(t)).unwrap();
        }
        let rb = j.finish().unwrap().rows;
        assert_eq!(rb, ra);
        assert_eq!(
            fs::read(a.path().join("costs.csv")).unwrap(),
            fs::read(b.path().join("costs.csv")).unwrap()
        );
    }

    /// The caps hold what dualctl writes: a journal row of the largest
    /// study (every value at 17 significant digits and its largest real
    /// magnitude) fits in [`TABLE_LINE_MAX`](crate::output::read::TABLE_LINE_MAX).
    #[test]
    fn the_table_cap_holds_the_largest_study() {
        use crate::output::read::TABLE_LINE_MAX;
        let small = -1.234_567_890_123_456_7e-3;
        let row = dualctl_sim::montecarlo::CostRow {
            trial: *crate::config::TRIALS.end() - 1,
            controller: dualctl_sim::ControllerKind::PAPER[0].into(),
            cost: 1.234_567_890_123_456_7e12,
            params: dualctl_sim::trial::TrialParams {
                load_mass: small,
                load_offset: small,
                friction_r: small,
                friction_l: small,
            },
            max_torque: -1.234_567_890_123_456_7e3,
            diverged: false,
            diverged_at: Some(small),
            partial_cost: 1.234_567_890_123_456_7e12,
        };
        let line = journal_line(&row, u64::MAX);
        assert!(
            (line.len() as u64) < TABLE_LINE_MAX / 2 + 40,
            "{}",
            line.len()
        );
    }
}
