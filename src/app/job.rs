//! A computation on its own thread, with a counter of the runs done and a cancel flag: the
//! explorer's background work (sweeps, sensitivity tables, fits). The UI thread polls it and
//! never waits on it.

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicUsize};
use std::thread::JoinHandle;

pub struct Job<T> {
    pub handle: JoinHandle<T>,
    /// Runs done so far, as the work counts them.
    pub done: Arc<AtomicUsize>,
    /// Set to ask the work to stop between runs.
    pub cancel: Arc<AtomicBool>,
}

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

    pub fn finished(&self) -> bool {
        self.handle.is_finished()
    }
}
