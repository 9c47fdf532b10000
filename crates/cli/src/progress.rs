//! Progress on the terminal: a bar on a terminal, plain lines (every 10 %)
//! otherwise.

use crate::out::errln;
use std::io::IsTerminal;
use std::sync::Mutex;
use std::time::Instant;

/// A progress report of `total` units.
pub struct Progress {
    bar: Option<indicatif::ProgressBar>,
    last_decile: Mutex<u64>,
    /// When the current phase started, and its name.
    phase: Mutex<(Instant, &'static str)>,
    unit: &'static str,
}

impl Progress {
    /// A report for `what` (the command) counting `unit`s.
    pub fn new(total: u64, what: &'static str, unit: &'static str) -> Self {
        let bar = std::io::stderr().is_terminal().then(|| {
            let b = indicatif::ProgressBar::new(total);
            b.set_style(
                indicatif::ProgressStyle::with_template(&format!(
                    "{{bar:40}} {{pos}}/{{len}} {unit}  {{per_sec}}  ETA {{eta}}"
                ))
                .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
            );
            b
        });
        Self {
            bar,
            last_decile: Mutex::new(u64::MAX),
            phase: Mutex::new((Instant::now(), what)),
            unit,
        }
    }

    /// Starts a new phase named `what` (e.g. `reproduce`'s second Monte
    /// Carlo): its count and its clock start from 0 (not from the
    /// command's start).
    pub fn restart(&self, what: &'static str) {
        *self
            .phase
            .lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner) = (Instant::now(), what);
        *self
            .last_decile
            .lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner) = u64::MAX;
        if let Some(b) = &self.bar {
            b.reset();
        }
    }

    /// `done` of `total` finished.
    pub fn update(&self, done: u64, total: u64) {
        if let Some(b) = &self.bar {
            b.set_position(done);
            return;
        }
        let decile = done * 10 / total.max(1);
        let mut last = self
            .last_decile
            .lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner);
        if *last != decile {
            *last = decile;
            let (started, what) = *self
                .phase
                .lock()
                .unwrap_or_else(std::sync::PoisonError::into_inner);
            let el = started.elapsed().as_secs_f64();
            errln!(
                "{}: {done}/{total} {} ({:.0} %), {el:.1} s",
                what,
                self.unit,
                100.0 * done as f64 / total.max(1) as f64
            );
        }
    }

    /// Clears the bar.
    pub fn finish(&self) {
        if let Some(b) = &self.bar {
            b.finish_and_clear();
        }
    }
}

/// Prints the journal lines dropped on resume (at most 20, then a count)
/// to standard error.
pub fn print_warnings(warnings: &[dualctl_study::journal::JournalWarning]) {
    const SHOWN: usize = 20;
    for w in warnings.iter().take(SHOWN) {
        errln!("dualctl: warning: {w}");
    }
    if warnings.len() > SHOWN {
        errln!(
            "dualctl: warning: ... and {} more dropped journal lines",
            warnings.len() - SHOWN
        );
    }
}
