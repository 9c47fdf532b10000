//! Long work with the GIL released: [`run_detached`] runs it on a worker
//! thread while the calling thread watches Python's signals (Ctrl-C) and
//! reports progress.

use crate::errors::internal_error;
use pyo3::prelude::*;
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::time::Duration;

/// What the work and its watcher share: `cancel`, set by the watcher on a
/// signal or a progress error (the work stops at its next check), and
/// `done`, the work's count of finished units (trials, points).
pub(crate) struct Shared {
    pub(crate) cancel: AtomicBool,
    pub(crate) done: AtomicU64,
}

impl Shared {
    /// Whether the watcher asked the work to stop.
    pub(crate) fn cancelled(&self) -> bool {
        self.cancel.load(Ordering::Relaxed)
    }

    /// Reports `n` units finished.
    pub(crate) fn report(&self, n: u64) {
        self.done.store(n, Ordering::SeqCst);
    }
}

/// Runs `work` on a worker thread with the GIL released, checking
/// Python's signals (Ctrl-C) every 50 ms and reporting `done` to
/// `progress`; on a signal or a progress error sets `cancel`, waits for the
/// worker to stop and returns the error.
pub(crate) fn run_detached<T: Send>(
    py: Python<'_>,
    progress: Option<&Bound<'_, PyAny>>,
    work: impl FnOnce(&Shared) -> T + Send,
) -> PyResult<T> {
    let shared = Shared {
        cancel: AtomicBool::new(false),
        done: AtomicU64::new(0),
    };
    let shared = &shared;
    std::thread::scope(|s| {
        let (tx, rx) = std::sync::mpsc::channel();
        let rx = std::sync::Mutex::new(rx);
        let handle = s.spawn(move || {
            let r = catch_unwind(AssertUnwindSafe(|| work(shared)));
            let _ = tx.send(());
            r
        });
        let mut failure: Option<PyErr> = None;
        let mut reported = u64::MAX;
        loop {
            let finished = py.detach(|| {
                rx.lock()
                    .map(|r| r.recv_timeout(Duration::from_millis(50)).is_ok())
                    .unwrap_or(true)
            });
            if failure.is_none() {
                if let Some(cb) = progress {
                    let n = shared.done.load(Ordering::SeqCst);
                    if n != reported {
                        reported = n;
                        if let Err(e) = cb.call1((n,)) {
                            failure = Some(e);
                        }
                    }
                }
                if let Err(e) = py.check_signals() {
                    failure = Some(e);
                }
                if failure.is_some() {
                    shared.cancel.store(true, Ordering::SeqCst);
                }
            }
            if finished || handle.is_finished() {
                break;
            }
        }
        let joined = py.detach(|| handle.join());
        if let Some(e) = failure {
            return Err(e);
        }
        match joined {
            Ok(Ok(v)) => Ok(v),
            _ => Err(internal_error("a worker panicked")),
        }
    })
}
