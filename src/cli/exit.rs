//! Exit codes (also in the README), and the one place where an error becomes one: every
//! error the library returns has a class (`Class`: input, output, diverged, ...), and a class
//! has one code.

use crate::compare::CompareError;
use crate::experiment::RunError;
use crate::output::OutputError;
use crate::sim::Status;
use crate::study::{PointError, SweepError};

/// Success.
pub const OK: u8 = 0;
/// A check failed (`smfel check` out of tolerance), or an internal error such as a
/// signal handler that cannot be installed.
pub const FAILURE: u8 = 1;
/// Bad usage or input: arguments, model, config.
pub const INPUT: u8 = 2;
/// The run diverged; its data up to the divergence is on disk.
pub const DIVERGED: u8 = 3;
/// An output could not be written.
pub const OUTPUT: u8 = 4;
/// Interrupted by SIGINT/SIGTERM; the data so far is on disk.
pub const INTERRUPTED: u8 = 130;

/// What kind of failure a command met, one kind per exit code.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Class {
    /// A check failed or an internal error ([`FAILURE`]).
    Failure,
    /// The user's to fix: arguments, model, config, an output folder in the way ([`INPUT`]).
    Input,
    /// The run diverged ([`DIVERGED`]).
    Diverged,
    /// Something could not be written or drawn ([`OUTPUT`]).
    Output,
    /// Stopped by SIGINT/SIGTERM ([`INTERRUPTED`]).
    Interrupted,
}

impl Class {
    /// The exit code of the class.
    pub(crate) fn code(self) -> u8 {
        match self {
            Class::Failure => FAILURE,
            Class::Input => INPUT,
            Class::Diverged => DIVERGED,
            Class::Output => OUTPUT,
            Class::Interrupted => INTERRUPTED,
        }
    }
}

/// The [`Class`] of an error (or an outcome) of the library.
pub(crate) trait Classify {
    /// Its class.
    fn class(&self) -> Class;
}

impl Classify for OutputError {
    /// A folder in the way (exists, locked, not a folder) is the user's to fix; a failed
    /// write is an output error.
    fn class(&self) -> Class {
        match self {
            OutputError::Io(_) => Class::Output,
            _ => Class::Input,
        }
    }
}

impl Classify for RunError {
    /// Input errors are the user's to fix; everything else failed to write or draw.
    fn class(&self) -> Class {
        match self {
            RunError::Model(_) | RunError::Config(_) | RunError::Incompatible { .. } => {
                Class::Input
            }
            RunError::OutputDir(e) => e.class(),
            _ => Class::Output,
        }
    }
}

impl Classify for SweepError {
    /// A table that cannot be written is an output error; everything else is the input's.
    fn class(&self) -> Class {
        match self {
            SweepError::Interrupted => Class::Interrupted,
            SweepError::Output(_) => Class::Output,
            SweepError::OutputDir(e) => e.class(),
            _ => Class::Input,
        }
    }
}

impl Classify for CompareError {
    /// As for a sweep.
    fn class(&self) -> Class {
        match self {
            CompareError::Interrupted => Class::Interrupted,
            CompareError::Output(_) => Class::Output,
            CompareError::OutputDir(e) => e.class(),
            _ => Class::Input,
        }
    }
}

impl Classify for PointError {
    /// A point's run fails as a run does; a point that could not even be set up (or whose
    /// thread panicked) is a failure.
    fn class(&self) -> Class {
        match self {
            PointError::Run(e) => e.class(),
            _ => Class::Failure,
        }
    }
}

/// The class of how a run ended, `None` when it completed.
pub(crate) fn of_status(status: &Status) -> Option<Class> {
    match status {
        Status::Completed => None,
        Status::Diverged { .. } => Some(Class::Diverged),
        Status::Interrupted { .. } => Some(Class::Interrupted),
        Status::OutputFailed { .. } => Some(Class::Output),
    }
}
