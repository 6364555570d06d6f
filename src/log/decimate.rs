//! `log.every = N` (`--log-every N`): an observer that shows only every N-th step to the one it
//! wraps, so a log gets the rows of steps 0, N, 2N, … while the metrics beside it see every
//! step.

use crate::sim::{Observer, Step, WriteError};

/// Passes steps k with k mod `every` = 0 to `inner`; `every` = 1 passes every step.
#[derive(Debug)]
pub struct Every<O> {
    /// The wrapped observer.
    pub inner: O,
    every: u64,
}

impl<O> Every<O> {
    /// Wraps `inner`; `every` = 0 is taken as 1.
    pub fn new(inner: O, every: u64) -> Self {
        Every {
            inner,
            every: every.max(1),
        }
    }

    /// N.
    pub fn every(&self) -> u64 {
        self.every
    }
}

impl<O: Observer> Observer for Every<O> {
    fn observe(&mut self, step: &Step<'_>) -> Result<(), WriteError> {
        if step.k.is_multiple_of(self.every) {
            self.inner.observe(step)
        } else {
            Ok(())
        }
    }
}
