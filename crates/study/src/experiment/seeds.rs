//! The seed journal of an experiment (`seeds.partial.csv`): each seed's
//! summaries appended as it finishes, so a killed multi-seed run resumes
//! where it stopped, and the runs of the seeds.

use super::*;

/// The header line of [`SEED_JOURNAL`] (then `settings_hash=<16 hex>`).
pub(super) const SEED_JOURNAL_HEADER: &str = "# dualctl seed journal 1: seed,controller,event_time,peak_error,peak_error_time,steady_state_error,steady_window,recovery_time,peak_applied_torque,peak_requested_torque,time_saturated,cost,diverged,checksum";

/// An open [`SEED_JOURNAL`]: the seeds already done and the file to
/// append to (none for a single-seed run).
pub(super) struct SeedJournal {
    pub(super) path: PathBuf,
    pub(super) done: std::collections::BTreeMap<u64, Vec<Summary>>,
}

/// The settings hash of a test's configuration: its `Debug` text with the
/// seed set to 0 (each seed of the run differs only by it) and, when the
/// test runs baselines or custom controllers, their labels (so a resume
/// with other ones is refused; with none the hash is the one from before
/// they existed).
pub(super) fn config_identity<C: std::fmt::Debug>(cfg: &C, extra: &ExtraControllers<'_>) -> u64 {
    let mut text = format!("{cfg:?}");
    if !extra.is_empty() {
        let _ = write!(text, "\ncontrollers={:?}", extra.labels());
    }
    crate::output::fnv1a64(text.as_bytes())
}

pub(super) fn summary_line(seed: u64, s: &Summary) -> String {
    let body = format!(
        "{seed},{},{},{},{},{},{},{},{},{},{},{},{}",
        s.controller,
        s.event_time,
        s.peak_error,
        s.peak_error_time,
        s.steady_state_error,
        s.steady_window,
        opt(s.recovery_time),
        s.peak_applied_torque,
        s.peak_requested_torque,
        s.time_saturated,
        s.cost,
        s.diverged
    );
    let sum = crate::output::fnv1a64(body.as_bytes());
    format!("{body},{sum:016x}\n")
}

/// A journal line back into its seed and summary (`None`: torn or
/// corrupt; the seed is run again). Floats are written by `Display`,
/// which round-trips exactly.
pub(super) fn parse_summary_line(line: &str) -> Option<(u64, Summary)> {
    let (body, sum) = line.rsplit_once(',')?;
    if format!("{:016x}", crate::output::fnv1a64(body.as_bytes())) != sum {
        return None;
    }
    let c: Vec<&str> = body.split(',').collect();
    if c.len() != 13 {
        return None;
    }
    let f = |i: usize| c[i].parse::<f64>().ok();
    Some((
        c[0].parse().ok()?,
        Summary {
            controller: c[1].to_string(),
            event_time: f(2)?,
            peak_error: f(3)?,
            peak_error_time: f(4)?,
            steady_state_error: f(5)?,
            steady_window: f(6)?,
            recovery_time: if c[7].is_empty() { None } else { Some(f(7)?) },
            peak_applied_torque: f(8)?,
            peak_requested_torque: f(9)?,
            time_saturated: f(10)?,
            cost: f(11)?,
            diverged: c[12].parse().ok()?,
        },
    ))
}

impl SeedJournal {
    /// Reads (with `resume`) and (re)starts the journal of a run of
    /// `seeds` seeds in `dir`, before anything else is written there: an
    /// interrupted run always leaves it. `None` for a single seed.
    pub(super) fn open<C: Clone + std::fmt::Debug + SeedConfig>(
        dir: &Path,
        cfg: &C,
        extra: &ExtraControllers<'_>,
        seeds: usize,
        resume: bool,
    ) -> Result<Option<Self>> {
        if seeds <= 1 {
            return Ok(None);
        }
        let mut zero = cfg.clone();
        zero.set_seed(0);
        let identity = config_identity(&zero, extra);
        let path = dir.join(SEED_JOURNAL);
        let mut done: std::collections::BTreeMap<u64, Vec<Summary>> = Default::default();
        if resume && path.exists() {
            let text = crate::output::read::read_text(
                &path,
                crate::output::read::TABLE_CAP,
                "seed journal",
            )?;
            let mut lines = text.lines();
            let header = lines.next().unwrap_or("");
            let hash = lines.next().unwrap_or("");
            if header != SEED_JOURNAL_HEADER || hash != format!("# settings_hash={identity:016x}") {
                return Err(StudyError::Refused {
                    dir: dir.to_path_buf(),
                    kind: crate::error::Refusal::SettingsDiffer(
                        "multi-seed experiment (its seeds.partial.csv)",
                    ),
                });
            }
            for (seed, s) in lines.filter_map(parse_summary_line) {
                done.entry(seed).or_default().push(s);
            }
        }
        let mut text = format!("{SEED_JOURNAL_HEADER}\n# settings_hash={identity:016x}\n");
        for (seed, rows) in &done {
            for s in rows {
                text.push_str(&summary_line(*seed, s));
            }
        }
        crate::output::write_atomic(&path, text.as_bytes())?;
        Ok(Some(Self { path, done }))
    }
}

/// A test configuration whose seed can be set.
pub(super) trait SeedConfig {
    fn set_seed(&mut self, seed: u64);
}

impl SeedConfig for TrackingConfig {
    fn set_seed(&mut self, seed: u64) {
        self.settings.seed = seed;
    }
}

impl SeedConfig for LineResetConfig {
    fn set_seed(&mut self, seed: u64) {
        self.settings.seed = seed;
    }
}

/// The summaries of `experiment` for each of `seeds` (in parallel), the
/// seeds of `journal` with all `runs` controllers taken from it and the
/// others run and appended to it; `progress(done, total)` after each.
pub(super) fn run_seeds<C: Clone + Sync + SeedConfig>(
    journal: SeedJournal,
    cfg: &C,
    seeds: &[u64],
    runs: usize,
    experiment: &(dyn Fn(&C) -> std::result::Result<ExperimentResult, dualctl_core::RangeError>
          + Sync),
    progress: &(dyn Fn(u64, u64) + Sync),
) -> Result<Vec<SeedSummaries>> {
    use rayon::prelude::*;
    use std::io::Write as _;
    let total = seeds.len() as u64;
    let kept: std::collections::BTreeMap<u64, Vec<Summary>> = journal
        .done
        .into_iter()
        .filter(|(seed, rows)| rows.len() == runs && seeds.contains(seed))
        .collect();
    let file = std::sync::Mutex::new(
        std::fs::OpenOptions::new()
            .append(true)
            .open(&journal.path)
            .map_err(StudyError::io(&journal.path))?,
    );
    let counter = std::sync::atomic::AtomicU64::new(kept.len() as u64);
    progress(kept.len() as u64, total);
    let path = &journal.path;
    let fresh: Result<Vec<SeedSummaries>> = seeds
        .par_iter()
        .filter(|s| !kept.contains_key(s))
        .map(|&seed| {
            let mut c = cfg.clone();
            c.set_seed(seed);
            let summaries: Vec<Summary> = experiment(&c)?
                .runs
                .into_iter()
                .map(|r| r.summary)
                .collect();
            let text: String = summaries.iter().map(|s| summary_line(seed, s)).collect();
            {
                let mut f = file
                    .lock()
                    .unwrap_or_else(std::sync::PoisonError::into_inner);
                f.write_all(text.as_bytes()).map_err(StudyError::io(path))?;
                f.flush().map_err(StudyError::io(path))?;
                f.sync_data().map_err(StudyError::io(path))?;
            }
            let done = counter.fetch_add(1, std::sync::atomic::Ordering::SeqCst) + 1;
            progress(done, total);
            Ok(SeedSummaries { seed, summaries })
        })
        .collect();
    let mut all: std::collections::BTreeMap<u64, Vec<Summary>> = kept;
    for s in fresh? {
        all.insert(s.seed, s.summaries);
    }
    Ok(seeds
        .iter()
        .map(|&seed| SeedSummaries {
            seed,
            summaries: all.remove(&seed).unwrap_or_default(),
        })
        .collect())
}
