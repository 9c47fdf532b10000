//! The Monte Carlo journal: a study of many trials that survives being
//! killed and resumes bit-identically, on any thread count.
//!
//! # Files
//! - `costs.partial.csv`: the journal. Each finished trial appends its eight
//!   rows in one write, flushed and synced to disk, so a kill loses at most
//!   the trials in flight. A torn last line is ignored on resume; the
//!   journal is only ever appended to or atomically replaced.
//! - `costs.csv`: written (atomically, sorted by trial) when every trial is
//!   done; the journal is then removed.
//! - `montecarlo.json`: the study's settings, checked on resume.

use crate::error::{Refusal, Result, StudyError};
use crate::write::write_atomic;
use dualctl_sim::montecarlo::{CostRow, MonteCarlo, COSTS_HEADER};
use dualctl_sim::ControllerKind;
use rayon::prelude::*;
use std::collections::BTreeMap;
use std::fs::{self, File, OpenOptions};
use std::io::{BufRead, BufReader, Write};
use std::path::Path;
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

/// Reads the journal: complete trials only (eight valid rows each).
fn read_journal(path: &Path) -> Result<BTreeMap<u64, Vec<CostRow>>> {
    let mut done: BTreeMap<u64, Vec<CostRow>> = BTreeMap::new();
    if !path.exists() {
        return Ok(done);
    }
    let file = File::open(path).map_err(StudyError::io(path))?;
    for line in BufReader::new(file).lines() {
        let line = line.map_err(StudyError::io(path))?;
        if let Some(row) = CostRow::from_csv(&line) {
            done.entry(row.trial).or_default().push(row);
        }
    }
    done.retain(|_, rows| {
        rows.len() == 8
            && ControllerKind::ALL
                .iter()
                .all(|k| rows.iter().any(|r| r.controller == *k))
    });
    Ok(done)
}

/// Runs (or resumes) `study` into `dir`, calling `progress(done, total)`
/// after each trial. Returns all rows sorted by trial and controller.
pub fn run_study(
    study: &MonteCarlo,
    dir: &Path,
    meta: &str,
    existing: Existing,
    threads: Option<usize>,
    progress: &(dyn Fn(u64, u64) + Sync),
) -> Result<Vec<CostRow>> {
    let final_path = dir.join("costs.csv");
    let journal_path = dir.join("costs.partial.csv");
    let meta_path = dir.join("montecarlo.json");
    let has_any = final_path.exists() || journal_path.exists();
    match existing {
        Existing::Refuse if has_any => {
            return Err(StudyError::Refused {
                dir: dir.to_path_buf(),
                kind: Refusal::HoldsStudy("Monte Carlo run"),
            })
        }
        Existing::Overwrite => {
            for p in [&final_path, &journal_path] {
                if p.exists() {
                    fs::remove_file(p).map_err(StudyError::io(p.as_path()))?;
                }
            }
        }
        _ => {}
    }
    if existing == Existing::Resume && meta_path.exists() {
        let old = fs::read_to_string(&meta_path).map_err(StudyError::io(&meta_path))?;
        if old.trim() != meta.trim() {
            return Err(StudyError::Refused {
                dir: dir.to_path_buf(),
                kind: Refusal::SettingsDiffer("Monte Carlo run (see its montecarlo.json)"),
            });
        }
    }
    if existing == Existing::Resume && final_path.exists() {
        // A finished run: re-use it.
        let text = fs::read_to_string(&final_path).map_err(StudyError::io(&final_path))?;
        let rows: Vec<CostRow> = text.lines().skip(1).filter_map(CostRow::from_csv).collect();
        if rows.len() as u64 == study.trials * 8 {
            progress(study.trials, study.trials);
            return Ok(rows);
        }
        return Err(StudyError::Refused {
            dir: dir.to_path_buf(),
            kind: Refusal::Incomplete(final_path),
        });
    }
    write_atomic(&meta_path, format!("{}\n", meta.trim()).as_bytes())?;
    let mut done = read_journal(&journal_path)?;
    done.retain(|t, _| *t < study.trials);
    // Rewrite the journal with complete trials only (drops a torn tail).
    {
        let mut text = String::new();
        for rows in done.values() {
            for r in rows {
                text.push_str(&r.to_csv());
                text.push('\n');
            }
        }
        // Replaced atomically: a kill here leaves the old journal or the new.
        write_atomic(&journal_path, text.as_bytes())?;
    }
    let missing: Vec<u64> = (0..study.trials)
        .filter(|t| !done.contains_key(t))
        .collect();
    let journal = Mutex::new(
        OpenOptions::new()
            .append(true)
            .open(&journal_path)
            .map_err(StudyError::io(&journal_path))?,
    );
    let counter = AtomicU64::new(done.len() as u64);
    progress(counter.load(Ordering::SeqCst), study.trials);
    let mut builder = rayon::ThreadPoolBuilder::new();
    if let Some(n) = threads {
        builder = builder.num_threads(n);
    }
    let pool = builder
        .build()
        .map_err(|e| StudyError::Pool(e.to_string()))?;
    let fresh: Result<Vec<Vec<CostRow>>> = pool.install(|| {
        missing
            .par_iter()
            .map(|&t| {
                let rows = study.run_trial(t).map_err(StudyError::from)?;
                let mut text = String::new();
                for r in &rows {
                    text.push_str(&r.to_csv());
                    text.push('\n');
                }
                {
                    let mut f = journal
                        .lock()
                        .unwrap_or_else(std::sync::PoisonError::into_inner);
                    f.write_all(text.as_bytes())
                        .map_err(StudyError::io(&journal_path))?;
                    f.flush().map_err(StudyError::io(&journal_path))?;
                    f.sync_data().map_err(StudyError::io(&journal_path))?;
                }
                let n = counter.fetch_add(1, Ordering::SeqCst) + 1;
                progress(n, study.trials);
                Ok(rows)
            })
            .collect()
    });
    for rows in fresh? {
        done.insert(rows[0].trial, rows);
    }
    let mut all: Vec<CostRow> = done.into_values().flatten().collect();
    all.sort_by_key(|r| (r.trial, r.controller));
    let mut text = String::from(COSTS_HEADER);
    text.push('\n');
    for r in &all {
        text.push_str(&r.to_csv());
        text.push('\n');
    }
    write_atomic(&final_path, text.as_bytes())?;
    fs::remove_file(&journal_path).map_err(StudyError::io(&journal_path))?;
    Ok(all)
}

#[cfg(test)]
mod tests {
    use super::*;
    use dualctl_sim::run::SimConfig;
    use dualctl_sim::trajectory::{Trajectory, TrajectoryKind};
    use dualctl_sim::trial::TrialRanges;
    use dualctl_sim::ControllerSettings;

    fn study(trials: u64) -> MonteCarlo {
        MonteCarlo {
            trials,
            seed: 42,
            trajectory: Trajectory::builtin(TrajectoryKind::Demanding).with_duration(3.0),
            settings: ControllerSettings::default(),
            sim: SimConfig::default(),
            ranges: TrialRanges::default(),
        }
    }

    #[test]
    fn identical_for_any_thread_count_and_after_resume() {
        let s = study(6);
        let a = tempfile::tempdir().unwrap();
        let b = tempfile::tempdir().unwrap();
        let ra = run_study(&s, a.path(), "{}", Existing::Refuse, Some(1), &|_, _| {}).unwrap();
        let rb = run_study(&s, b.path(), "{}", Existing::Refuse, Some(2), &|_, _| {}).unwrap();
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
        let mut journal = String::new();
        for r in ra.iter().filter(|r| r.trial < 3) {
            journal.push_str(&r.to_csv());
            journal.push('\n');
        }
        journal.push_str("3,EKF-HCE,0.12");
        fs::write(c.path().join("costs.partial.csv"), journal).unwrap();
        fs::write(c.path().join("montecarlo.json"), "{}\n").unwrap();
        let ran = AtomicU64::new(0);
        let rc = run_study(&s, c.path(), "{}", Existing::Resume, Some(2), &|_, _| {
            ran.fetch_add(1, Ordering::SeqCst);
        })
        .unwrap();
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
}
