//! A run's output folder, written so that results are never lost, mixed or half-written.
//!
//! * **One writer at a time.** [`OutputDir::open`] takes an exclusive lock on the folder (an
//!   `flock` on the directory itself, so nothing is created for it); a second run into the same
//!   folder is refused at once.
//! * **Nothing inside a study another process writes.** A study holds its folder's
//!   [`STUDY_LOCK`] for as long as its tables may be written ([`lock_study`]: exclusively for a
//!   sweep, a compare study, a merge; shared by the shards of a sweep). While a folder is open,
//!   the study lock of every study folder around it is held shared: a run or a shard into a
//!   folder inside a running study (or a sweep over running shards) is refused, naming the
//!   holder's pid and command line when `/proc/locks` tells it. A study's own points are
//!   inside the folder it holds, and are not refused. Shards share the lock only with shards
//!   of the same sweep ([`STUDY_OWNER`] names it), and a study is refused while a run that
//!   started before the lock file existed still writes inside its folder (a run holds its
//!   own folder's lock from [`OutputDir::open`] to its commit).
//! * **Nothing is touched before the run is known to start.** The folder is created, and an
//!   existing one checked, only when this is called, after the model and config were accepted.
//!   Every file a run writes counts as a result: without `force`, any of them already there is
//!   an error.
//! * **Every file is staged.** Outputs are written under a temporary name in the folder
//!   (created exclusively, so never through a symlink), and [`OutputDir::commit`] renames them
//!   into place, which replaces a previous run's file or a symlink itself, never its target. The
//!   previous run's outputs that the new run did not write are removed at commit, so no stale
//!   figure survives next to new data. Until then the previous results are untouched, and a
//!   staged file that is not committed is removed when the `OutputDir` is dropped.
//! * **A commit is one step for a reader.** One file of the folder is its marker
//!   (`summary.json` in a run's folder, the table in a study's): at commit the previous marker
//!   is removed first and the new one renamed into place last, so a kill at any moment leaves
//!   the previous results whole (marker there), or this run's whole (marker there), or a folder
//!   without a marker that claims nothing; never new files beside an old `summary.json` that
//!   says "completed". Readers trust only a folder with its marker.

use std::path::{Path, PathBuf};

use crate::sim::WriteError;

mod lock;
mod read;
mod staged;

use lock::holder_of;
pub use lock::{lock_study, StudyLock, STUDY_GATE, STUDY_LOCK, STUDY_OWNER};
pub use read::{check_regular_file, read_regular_file};
pub use staged::OutputDir;

/// The marker of a run's folder: renamed into place last, removed first (see
/// [`OutputDir::finish`]): a folder with a `summary.json` holds one whole run.
pub const RUN_MARKER: &str = "summary.json";

/// Why an output folder cannot be used.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum OutputError {
    /// The folder already holds a result and `force` was not given.
    #[error("{}: already exists; pass --force to overwrite it or choose another --out", path.display())]
    Exists {
        /// The existing result.
        path: PathBuf,
    },
    /// Another process holds the folder's lock.
    #[error("{}: another smfel run is writing into this folder{}; wait for it or choose another --out", path.display(), holder_of(path))]
    Locked {
        /// The folder.
        path: PathBuf,
    },
    /// Another process writes into a folder that holds this one (a sweep, study or shard
    /// over it, or a run), for as long as its tables may be written.
    #[error("{}: another smfel run is writing into the study folder {}{by}; wait for it or choose another --out", path.display(), holder.display())]
    InUse {
        /// The folder asked for.
        path: PathBuf,
        /// The study folder (it, or one around it) that another process holds.
        holder: PathBuf,
        /// ` (held by pid N: command line)` when `/proc/locks` tells it, else empty.
        by: String,
    },
    /// Shards of another sweep (another grid, config, model contents or shard count) hold the
    /// study folder a shard would write into.
    #[error("{}: shards of another sweep (another grid, config, model or shard count) are writing into this folder{by}; wait for them or choose another --out", path.display())]
    OtherSweep {
        /// The sweep folder.
        path: PathBuf,
        /// ` (held by pid N: command line)` when `/proc/locks` tells it, else empty.
        by: String,
    },
    /// A run of another process is writing into a folder inside the study's folder.
    #[error("{}: another smfel run is writing into {} inside it{by}; wait for it or choose another --out", path.display(), run.display())]
    RunInside {
        /// The study folder.
        path: PathBuf,
        /// The run's folder.
        run: PathBuf,
        /// ` (held by pid N: command line)` when `/proc/locks` tells it, else empty.
        by: String,
    },
    /// Where a result file goes there is something that is not a file (a folder, a device).
    #[error("{}: exists and is not a regular file or a symlink; move it away or choose another --out", path.display())]
    NotAFile {
        /// The path.
        path: PathBuf,
    },
    /// A previous study's table lists this run folder, which this study no longer writes,
    /// but it holds something smfel did not write: it is not removed.
    #[error("{}: listed by the previous table but not by this one, and it holds `{entry}`, which smfel did not write; move the folder away or choose another --out", path.display())]
    Foreign {
        /// The folder.
        path: PathBuf,
        /// The first entry that is not a run's file.
        entry: String,
    },
    /// The folder cannot be created, opened or locked.
    #[error(transparent)]
    Io(#[from] WriteError),
}

fn io_err(path: &Path) -> impl Fn(std::io::Error) -> WriteError + '_ {
    move |source| WriteError {
        path: path.to_path_buf(),
        source,
    }
}
