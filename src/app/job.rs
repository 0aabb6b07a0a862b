//! A computation on its own thread, with a counter of the runs done and a cancel flag: the
//! explorer's background work (sweeps, sensitivity tables, fits). The UI thread polls it and
//! never waits on it.
//!
//! In a browser (wasm32) there are no threads: the work runs to its end where it is started,
//! inside the frame that asked for it, and the page waits for it ([`RUNS_IN_ONE_GO`]).

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicUsize};

/// What the views say beside a job's progress in a browser, where a job holds the page until it
/// is done.
pub const RUNS_IN_ONE_GO: &str =
    "In a browser this runs in one go (no threads there): the page waits until it is done.";

/// Why a job gave no result: its thread panicked.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct JobFailed;

/// Work started by [`Job::spawn`], with its counter and cancel flag.
pub struct Job<T> {
    #[cfg(not(target_arch = "wasm32"))]
    handle: std::thread::JoinHandle<T>,
    /// The result, there from the start: the work ran when it was started.
    #[cfg(target_arch = "wasm32")]
    result: T,
    /// Runs done so far, as the work counts them.
    pub done: Arc<AtomicUsize>,
    /// Set to ask the work to stop between runs.
    pub cancel: Arc<AtomicBool>,
}

#[cfg(not(target_arch = "wasm32"))]
impl<T: Send + 'static> Job<T> {
    /// Starts `f` on a thread with the counter and the cancel flag.
    pub fn spawn(f: impl FnOnce(&AtomicUsize, &AtomicBool) -> T + Send + 'static) -> Self {
        let done = Arc::new(AtomicUsize::new(0));
        let cancel = Arc::new(AtomicBool::new(false));
        let (d, c) = (done.clone(), cancel.clone());
        Self {
            handle: std::thread::spawn(move || f(&d, &c)),
            done,
            cancel,
        }
    }

    /// Whether the work has ended (its result can be taken without waiting).
    pub fn finished(&self) -> bool {
        self.handle.is_finished()
    }

    /// The work's result, waiting for it if it has not ended.
    pub fn join(self) -> Result<T, JobFailed> {
        self.handle.join().map_err(|_| JobFailed)
    }
}

#[cfg(target_arch = "wasm32")]
impl<T> Job<T> {
    /// Runs `f` here, to its end, with the counter and the cancel flag.
    pub fn spawn(f: impl FnOnce(&AtomicUsize, &AtomicBool) -> T) -> Self {
        let done = Arc::new(AtomicUsize::new(0));
        let cancel = Arc::new(AtomicBool::new(false));
        Self {
            result: f(&done, &cancel),
            done,
            cancel,
        }
    }

    /// Whether the work has ended: always, it ran when it was started.
    pub fn finished(&self) -> bool {
        true
    }

    /// The work's result.
    pub fn join(self) -> Result<T, JobFailed> {
        Ok(self.result)
    }
}
