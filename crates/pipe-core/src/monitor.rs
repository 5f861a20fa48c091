//! Progress and cancellation of long computations watched from another thread: whole
//! runs ([`crate::run`]) and the linear stability searches ([`crate::linear`]) look at a
//! [`Monitor`] as they go, so that a binding can report progress and turn Ctrl-C into a
//! clean stop ([`crate::Error::Interrupted`]) of exactly the calls it started. There is
//! no process-wide flag.

use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

/// Steps between two looks of a run at its [`Monitor`] (progress count and cancel flag).
pub const CHECK_EVERY: usize = 64;

/// Progress and cancellation of computations on other threads.
#[derive(Debug, Default)]
pub struct Monitor {
    done: AtomicUsize,
    cancel: AtomicBool,
}

impl Monitor {
    /// A fresh monitor (nothing done, not cancelled).
    pub fn new() -> Self {
        Self::default()
    }
    /// Work done so far over all computations watched: steps of runs (updated every
    /// [`CHECK_EVERY`] steps and at the end of each run), eigen-solves of searches.
    pub fn steps_done(&self) -> usize {
        self.done.load(Ordering::Relaxed)
    }
    /// Adds `n` to the work done.
    pub fn add_done(&self, n: usize) {
        self.done.fetch_add(n, Ordering::Relaxed);
    }
    /// Asks every watched computation to stop at its next check.
    pub fn cancel(&self) {
        self.cancel.store(true, Ordering::Relaxed);
    }
    /// Whether [`Monitor::cancel`] was called.
    pub fn is_cancelled(&self) -> bool {
        self.cancel.load(Ordering::Relaxed)
    }
}
