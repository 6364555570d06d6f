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

use std::fs::{File, OpenOptions};
use std::io::Read;
use std::path::{Path, PathBuf};

use crate::sim::WriteError;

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

/// Checks, without opening it, that `path` is a regular file (through symlinks) of at most
/// `max_bytes`: a FIFO would block the reader before any signal could stop it, and a device
/// (`/dev/zero`) never ends. Returns its size. The error names neither the path nor the
/// caller's key: the caller wraps it.
pub fn check_regular_file(path: &Path, max_bytes: u64) -> std::io::Result<u64> {
    let meta = std::fs::metadata(path)?;
    if meta.is_dir() {
        return Err(std::io::Error::other("is a directory"));
    }
    if !meta.is_file() {
        return Err(std::io::Error::other(
            "is not a regular file (a FIFO, socket or device is refused: it could block or \
             never end)",
        ));
    }
    if meta.len() > max_bytes {
        return Err(std::io::Error::other(format!(
            "is {} bytes, more than the {max_bytes} this file may have",
            meta.len()
        )));
    }
    Ok(meta.len())
}

/// Reads `path` whole after [`check_regular_file`], never more than `max_bytes` (a file that
/// grows while it is read is refused too).
pub fn read_regular_file(path: &Path, max_bytes: u64) -> std::io::Result<Vec<u8>> {
    let len = check_regular_file(path, max_bytes)?;
    let file = File::open(path)?;
    let mut bytes = Vec::with_capacity(usize::try_from(len).unwrap_or(0));
    file.take(max_bytes.saturating_add(1))
        .read_to_end(&mut bytes)?;
    if bytes.len() as u64 > max_bytes {
        return Err(std::io::Error::other(format!(
            "grew past the {max_bytes} bytes this file may have while it was read"
        )));
    }
    Ok(bytes)
}

/// ` (pid N: its command line)` of the process that holds an `flock` on `path`, from
/// `/proc/locks` (Linux); empty when it cannot be told.
fn holder_of(path: &Path) -> String {
    use std::os::unix::fs::MetadataExt;
    let Ok(ino) = std::fs::metadata(path).map(|m| m.ino()) else {
        return String::new();
    };
    let Ok(locks) = std::fs::read_to_string("/proc/locks") else {
        return String::new();
    };
    let pid = locks.lines().find_map(|line| {
        let f: Vec<&str> = line.split_whitespace().collect();
        // "1: FLOCK  ADVISORY  WRITE 1234 08:01:5678 0 EOF"
        let at = f.iter().position(|w| *w == "FLOCK")?;
        let (pid, id) = (f.get(at + 3)?, f.get(at + 4)?);
        (id.rsplit(':').next()?.parse::<u64>().ok()? == ino)
            .then(|| pid.parse::<u32>().ok())
            .flatten()
            .filter(|p| *p != std::process::id())
    });
    let Some(pid) = pid else {
        return String::new();
    };
    let cmd = std::fs::read(format!("/proc/{pid}/cmdline"))
        .map(|c| {
            String::from_utf8_lossy(&c)
                .split('\0')
                .filter(|a| !a.is_empty())
                .collect::<Vec<_>>()
                .join(" ")
        })
        .unwrap_or_default();
    let cmd: String = cmd.chars().take(200).collect();
    format!(" (held by pid {pid}: {cmd})")
}

/// The lock file of a study's folder (a sweep's, a compare study's): held exclusively by the
/// study (shared by the shards of a sweep) for as long as its tables may be written. It stays
/// in the folder (an empty file).
pub const STUDY_LOCK: &str = ".smfel-study.lock";

/// The study folders this process holds ([`lock_study`]), canonical: the folders inside them
/// (its own points and cells) do not lock them again.
static HELD: std::sync::Mutex<Vec<PathBuf>> = std::sync::Mutex::new(Vec::new());

/// Shared locks on the study lock of every study folder around `dir` (up to the first one
/// this process holds itself), kept for as long as `dir` is written: while a study holds its
/// folder, a run or shard into a folder inside it is refused, naming the holder; while such
/// a run holds its shared lock, a study over it is refused.
fn lock_around(dir: &Path) -> Result<Vec<File>, OutputError> {
    let Ok(canonical) = dir.canonicalize() else {
        return Ok(Vec::new());
    };
    let held = HELD.lock().map(|h| h.clone()).unwrap_or_default();
    let mut locks = Vec::new();
    for around in canonical.ancestors().skip(1) {
        if held.iter().any(|h| h == around) {
            break;
        }
        let lock = around.join(STUDY_LOCK);
        let Ok(file) = File::open(&lock) else {
            continue;
        };
        match file.try_lock_shared() {
            Ok(()) => locks.push(file),
            Err(std::fs::TryLockError::WouldBlock) => {
                return Err(OutputError::InUse {
                    path: dir.to_path_buf(),
                    holder: around.to_path_buf(),
                    by: holder_of(&lock),
                })
            }
            Err(std::fs::TryLockError::Error(_)) => {}
        }
    }
    Ok(locks)
}

/// A study's hold on its folder ([`lock_study`]), released when dropped.
#[derive(Debug)]
pub struct StudyLock {
    _lock: File,
    _around: Vec<File>,
    held: Option<PathBuf>,
}

/// The file in a study folder that names the sweep whose shards hold its [`STUDY_LOCK`]
/// shared: written by the first shard (while no one else holds the lock), read by every
/// later one, which is refused when it names another sweep.
pub const STUDY_OWNER: &str = ".smfel-study.owner";

/// The lock file that serializes the shards' look at [`STUDY_OWNER`] (held a few
/// milliseconds): two shards starting together cannot both find the folder free.
pub const STUDY_GATE: &str = ".smfel-study.gate";

/// Locks the study folder `dir` (created if needed) for as long as the returned guard lives:
/// exclusively for a sweep, a study or a merge (`shard_of` is `None`), shared by the shards
/// of one sweep (`shard_of` is the sweep's identity: its grid, resolved config, model
/// contents and shard count). Refused, naming the holder, while another process holds it (a
/// study; shards when this is not a shard; shards of another sweep, whose identity differs,
/// when it is), while a study holds a folder around it, or while a run (of a process started
/// before the lock file existed) still writes into the folder or a folder inside it. There is
/// no race window: the identity is written and compared under [`STUDY_GATE`], and a run locks
/// its own folder before it looks for the study locks around it.
pub fn lock_study(dir: &Path, shard_of: Option<&str>) -> Result<StudyLock, OutputError> {
    std::fs::create_dir_all(dir).map_err(io_err(dir))?;
    let around = lock_around(dir)?;
    let path = dir.join(STUDY_LOCK);
    let open = || {
        OpenOptions::new()
            .create(true)
            .truncate(false)
            .write(true)
            .open(&path)
            .map_err(io_err(&path))
    };
    let file = open()?;
    let in_use = || OutputError::InUse {
        path: dir.to_path_buf(),
        holder: dir.to_path_buf(),
        by: holder_of(&path),
    };
    match shard_of {
        None => {
            match file.try_lock() {
                Ok(()) => {}
                Err(std::fs::TryLockError::WouldBlock) => return Err(in_use()),
                Err(std::fs::TryLockError::Error(e)) => return Err(io_err(&path)(e).into()),
            }
            refuse_running_runs(dir)?;
        }
        Some(identity) => {
            let _gate = lock_gate(dir)?;
            // Alone in the folder: no shard is running, so a run found inside is not one of
            // theirs; this shard's sweep becomes the owner.
            let probe = open()?;
            match probe.try_lock() {
                Ok(()) => {
                    refuse_running_runs(dir)?;
                    let owner = dir.join(STUDY_OWNER);
                    std::fs::write(&owner, identity).map_err(io_err(&owner))?;
                    drop(probe);
                    match file.try_lock_shared() {
                        Ok(()) => {}
                        // A sweep took the folder in the moment between the two locks.
                        Err(std::fs::TryLockError::WouldBlock) => return Err(in_use()),
                        Err(std::fs::TryLockError::Error(e)) => return Err(io_err(&path)(e).into()),
                    }
                }
                Err(std::fs::TryLockError::WouldBlock) => {
                    drop(probe);
                    match file.try_lock_shared() {
                        Ok(()) => {}
                        Err(std::fs::TryLockError::WouldBlock) => return Err(in_use()),
                        Err(std::fs::TryLockError::Error(e)) => return Err(io_err(&path)(e).into()),
                    }
                    // Shards hold the folder: the owner was written before the first of them
                    // took its lock.
                    let owner = dir.join(STUDY_OWNER);
                    let theirs = read_regular_file(&owner, 1 << 20).unwrap_or_default();
                    if theirs != identity.as_bytes() {
                        return Err(OutputError::OtherSweep {
                            path: dir.to_path_buf(),
                            by: holder_of(&path),
                        });
                    }
                }
                Err(std::fs::TryLockError::Error(e)) => return Err(io_err(&path)(e).into()),
            }
        }
    }
    let held = dir.canonicalize().ok();
    if let (Some(h), Ok(mut all)) = (&held, HELD.lock()) {
        all.push(h.clone());
    }
    Ok(StudyLock {
        _lock: file,
        _around: around,
        held,
    })
}

/// How long a shard waits for another to finish its look at [`STUDY_OWNER`] (milliseconds
/// each time; the gate is never held longer), before it is refused.
const GATE_WAIT: std::time::Duration = std::time::Duration::from_secs(5);

/// Takes [`STUDY_GATE`] of `dir` exclusively, waiting (in steps of 2 ms, never blocked in
/// the kernel, so a signal is seen by the caller soon after) at most [`GATE_WAIT`].
fn lock_gate(dir: &Path) -> Result<File, OutputError> {
    let path = dir.join(STUDY_GATE);
    let gate = OpenOptions::new()
        .create(true)
        .truncate(false)
        .write(true)
        .open(&path)
        .map_err(io_err(&path))?;
    let start = std::time::Instant::now();
    loop {
        match gate.try_lock() {
            Ok(()) => return Ok(gate),
            Err(std::fs::TryLockError::WouldBlock) if start.elapsed() < GATE_WAIT => {
                std::thread::sleep(std::time::Duration::from_millis(2));
            }
            Err(std::fs::TryLockError::WouldBlock) => {
                return Err(OutputError::InUse {
                    path: dir.to_path_buf(),
                    holder: dir.to_path_buf(),
                    by: holder_of(&path),
                })
            }
            Err(std::fs::TryLockError::Error(e)) => return Err(io_err(&path)(e).into()),
        }
    }
}

/// Refuses when a run of another process still writes into `dir` or a folder up to two
/// levels inside it (a point's `DIR/NAME`, a cell's `DIR/cells/NAME`): a run that started
/// before the study's lock file existed holds its own folder's lock, and nothing else. Called
/// with the study lock held exclusively, so no run can start inside meanwhile (a run locks its
/// folder before it looks for the study locks around it).
fn refuse_running_runs(dir: &Path) -> Result<(), OutputError> {
    let mut todo = vec![(dir.to_path_buf(), 0usize)];
    while let Some((folder, depth)) = todo.pop() {
        if let Ok(handle) = File::open(&folder) {
            if let Err(std::fs::TryLockError::WouldBlock) = handle.try_lock() {
                return Err(OutputError::RunInside {
                    path: dir.to_path_buf(),
                    run: folder.clone(),
                    by: holder_of(&folder),
                });
            }
        }
        if depth == 2 {
            continue;
        }
        let Ok(entries) = std::fs::read_dir(&folder) else {
            continue;
        };
        for entry in entries.flatten() {
            if entry.file_type().is_ok_and(|t| t.is_dir()) {
                todo.push((entry.path(), depth + 1));
            }
        }
    }
    Ok(())
}

impl Drop for StudyLock {
    fn drop(&mut self) {
        if let (Some(h), Ok(mut all)) = (&self.held, HELD.lock()) {
            if let Some(i) = all.iter().position(|x| x == h) {
                all.swap_remove(i);
            }
        }
    }
}

/// A locked output folder with staged files.
#[derive(Debug)]
pub struct OutputDir {
    dir: PathBuf,
    _lock: File,
    /// Shared locks on the study folders around it ([`lock_around`]).
    _around: Vec<File>,
    outputs: Vec<&'static str>,
    staged: Vec<(PathBuf, PathBuf)>,
}

fn io_err(path: &Path) -> impl Fn(std::io::Error) -> WriteError + '_ {
    move |source| WriteError {
        path: path.to_path_buf(),
        source,
    }
}

impl OutputDir {
    /// Opens `dir` for a run that writes the files `outputs`: creates it (and its parents) if
    /// needed, locks it, and checks that none of `outputs` exists unless `force`.
    pub fn open(dir: &Path, outputs: &[&'static str], force: bool) -> Result<Self, OutputError> {
        match std::fs::symlink_metadata(dir) {
            Ok(meta) if meta.is_dir() => {}
            Ok(meta) if meta.file_type().is_symlink() && dir.is_dir() => {}
            Ok(_) => {
                return Err(OutputError::Io(WriteError {
                    path: dir.to_path_buf(),
                    source: std::io::Error::other("exists and is not a directory"),
                }))
            }
            Err(_) => std::fs::create_dir_all(dir).map_err(io_err(dir))?,
        }
        // The folder's own lock first, then the study locks around it: a study that takes
        // its lock after this run looked finds this folder locked ([`lock_study`]).
        let lock = File::open(dir).map_err(io_err(dir))?;
        match lock.try_lock() {
            Ok(()) => {}
            Err(std::fs::TryLockError::WouldBlock) => {
                // A study around it names the study; else the run that holds it.
                lock_around(dir)?;
                return Err(OutputError::Locked {
                    path: dir.to_path_buf(),
                });
            }
            Err(std::fs::TryLockError::Error(e)) => return Err(io_err(dir)(e).into()),
        }
        let around = lock_around(dir)?;
        for name in outputs {
            let path = dir.join(name);
            match std::fs::symlink_metadata(&path) {
                Err(_) => {}
                Ok(meta) if !(meta.is_file() || meta.file_type().is_symlink()) => {
                    return Err(OutputError::NotAFile { path })
                }
                Ok(_) if !force => return Err(OutputError::Exists { path }),
                Ok(_) => {}
            }
        }
        Ok(OutputDir {
            dir: dir.to_path_buf(),
            _lock: lock,
            _around: around,
            outputs: outputs.to_vec(),
            staged: Vec::new(),
        })
    }

    /// The folder.
    pub fn dir(&self) -> &Path {
        &self.dir
    }

    /// Where output `name` will be once committed.
    pub fn path(&self, name: &str) -> PathBuf {
        self.dir.join(name)
    }

    /// Creates the staged file for output `name` (a fresh file under a temporary name, never
    /// through a symlink) and returns it with its temporary path. The temporary name keeps the
    /// extension, for writers that pick the format from it.
    pub fn create(&mut self, name: &'static str) -> Result<(File, PathBuf), WriteError> {
        let final_path = self.dir.join(name);
        let (stem, ext) = match name.rsplit_once('.') {
            Some((stem, ext)) => (stem, format!(".{ext}")),
            None => (name, String::new()),
        };
        let tmp = self
            .dir
            .join(format!(".{stem}.partial-{}{ext}", std::process::id()));
        let file = OpenOptions::new()
            .write(true)
            .create_new(true)
            .open(&tmp)
            .map_err(io_err(&tmp))?;
        self.staged.push((tmp.clone(), final_path));
        Ok((file, tmp))
    }

    /// The staged (not yet committed) file of output `name`, if this run has created one.
    pub fn staged(&self, name: &str) -> Option<&Path> {
        let target = self.dir.join(name);
        self.staged
            .iter()
            .find(|(_, dst)| *dst == target)
            .map(|(tmp, _)| tmp.as_path())
    }

    /// Drops the staged file of output `name` (it failed midway): the previous run's file, if
    /// any, is removed at commit as for any output this run did not write.
    pub fn discard(&mut self, name: &str) {
        let target = self.dir.join(name);
        self.staged.retain(|(tmp, dst)| {
            if *dst == target {
                let _ = std::fs::remove_file(tmp);
                false
            } else {
                true
            }
        });
    }

    /// Stages output `name` and has `draw` write it (a figure: `draw` gets the staged path);
    /// when either fails the staged file is discarded (as [`OutputDir::discard`]) and the
    /// reason returned, so that a figure that cannot be drawn never costs the other outputs.
    /// Returns where the file will be once committed.
    pub fn draw<E: std::fmt::Display>(
        &mut self,
        name: &'static str,
        draw: impl FnOnce(&Path) -> Result<(), E>,
    ) -> Result<PathBuf, String> {
        let drawn = self
            .create(name)
            .map_err(|e| e.to_string())
            .and_then(|(_, tmp)| draw(&tmp).map_err(|e| e.to_string()));
        match drawn {
            Ok(()) => Ok(self.path(name)),
            Err(reason) => {
                self.discard(name);
                Err(reason)
            }
        }
    }

    /// The folder's marker: the output readers trust as "this folder holds one whole
    /// commit": `summary.json` when the folder writes one (a run), else the first of its
    /// outputs (a study's table: `sweep.csv`, `compare.csv`; `bench.json`).
    fn marker(&self) -> Option<PathBuf> {
        self.outputs
            .iter()
            .find(|name| **name == RUN_MARKER)
            .or_else(|| self.outputs.first())
            .map(|name| self.dir.join(name))
    }

    /// Moves every staged file into place, the marker last (see [`OutputDir::finish`]).
    pub fn commit(self) -> Result<(), WriteError> {
        self.commit_with(false, &mut |_| {})
    }

    /// The commit, in an order that a kill at any moment cannot turn into a mix: (1) the
    /// previous marker is removed, (2) every other staged file is renamed into place, (3) with
    /// `stale`, the previous outputs this commit did not write are removed, (4) the new marker
    /// is renamed into place. Until (1) the folder is the previous commit, whole; after (4) it
    /// is this one, whole; in between it has no marker, so nothing claims it is complete.
    /// `after_step` is called after each step with the path it changed (tests widen the gaps
    /// with it).
    fn commit_with(
        mut self,
        stale: bool,
        after_step: &mut dyn FnMut(&Path),
    ) -> Result<(), WriteError> {
        let marker = self.marker();
        let written: Vec<PathBuf> = self.staged.iter().map(|(_, dst)| dst.clone()).collect();
        let is_marker = |dst: &PathBuf| Some(dst) == marker.as_ref();
        // The marker's staged file last; whatever fails, the staged files not yet renamed are
        // removed when `self` drops.
        self.staged.sort_by_key(|(_, dst)| is_marker(dst));
        if let Some(marker) = &marker {
            if std::fs::symlink_metadata(marker).is_ok() {
                std::fs::remove_file(marker).map_err(io_err(marker))?;
                after_step(marker);
            }
        }
        let mut stale_done = !stale;
        while let Some((tmp, dst)) = self.staged.first().cloned() {
            if is_marker(&dst) && !stale_done {
                self.remove_stale(&written, after_step)?;
                stale_done = true;
            }
            std::fs::rename(&tmp, &dst).map_err(io_err(&dst))?;
            self.staged.remove(0);
            after_step(&dst);
        }
        if !stale_done {
            self.remove_stale(&written, after_step)?;
        }
        Ok(())
    }

    /// Removes the previous run's outputs that are not among `written` (this commit's): before
    /// the marker is committed, so the folder ends with this run's files only.
    fn remove_stale(
        &self,
        written: &[PathBuf],
        after_step: &mut dyn FnMut(&Path),
    ) -> Result<(), WriteError> {
        for name in &self.outputs {
            let path = self.dir.join(name);
            if !written.contains(&path) && std::fs::symlink_metadata(&path).is_ok() {
                std::fs::remove_file(&path).map_err(io_err(&path))?;
                after_step(&path);
            }
        }
        Ok(())
    }

    /// [`OutputDir::commit`], removing the previous run's outputs this run did not write
    /// before the marker is renamed into place.
    pub fn finish(self) -> Result<(), WriteError> {
        self.commit_with(true, &mut |_| {})
    }
}

impl Drop for OutputDir {
    fn drop(&mut self) {
        for (tmp, _) in &self.staged {
            let _ = std::fs::remove_file(tmp);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::io::Write;

    #[test]
    fn staged_files_appear_only_at_commit_and_old_ones_survive_until_then() {
        let dir = tempfile::tempdir().unwrap();
        let out = dir.path().join("out");
        std::fs::create_dir(&out).unwrap();
        std::fs::write(out.join("a.csv"), "old").unwrap();
        std::fs::write(out.join("b.png"), "old figure").unwrap();
        assert!(matches!(
            OutputDir::open(&out, &["a.csv", "b.png"], false),
            Err(OutputError::Exists { .. })
        ));
        let mut o = OutputDir::open(&out, &["a.csv", "b.png"], true).unwrap();
        let (mut f, tmp) = o.create("a.csv").unwrap();
        assert!(tmp.extension().is_some_and(|e| e == "csv"));
        f.write_all(b"new").unwrap();
        drop(f);
        assert_eq!(std::fs::read_to_string(out.join("a.csv")).unwrap(), "old");
        o.finish().unwrap();
        assert_eq!(std::fs::read_to_string(out.join("a.csv")).unwrap(), "new");
        assert!(!out.join("b.png").exists(), "a stale figure is removed");
        let left: Vec<_> = std::fs::read_dir(&out).unwrap().collect();
        assert_eq!(left.len(), 1, "no temporary file left: {left:?}");
    }

    /// Issue 19 item 8: after every step of a commit (where a SIGKILL could land), the folder
    /// holds the previous run whole, this run whole, or no marker: never a new file beside
    /// the old `summary.json`. A stale output (the old figure) is gone before the new marker.
    #[test]
    fn a_kill_at_any_step_of_a_commit_leaves_old_or_new_never_both() {
        let dir = tempfile::tempdir().unwrap();
        let d = dir.path();
        let outputs = ["trajectory.csv", RUN_MARKER, "fig.png", "network.csv"];
        for (name, text) in [
            ("trajectory.csv", "old"),
            (RUN_MARKER, "old"),
            ("fig.png", "old"),
        ] {
            std::fs::write(d.join(name), text).unwrap();
        }
        let mut o = OutputDir::open(d, &outputs, true).unwrap();
        // The marker staged first, as a run could: the commit still renames it last.
        for name in [RUN_MARKER, "trajectory.csv", "network.csv"] {
            o.create(name).unwrap().0.write_all(b"new").unwrap();
        }
        let read = |name: &str| std::fs::read_to_string(d.join(name)).ok();
        let mut steps = 0;
        o.commit_with(true, &mut |_| {
            steps += 1;
            match read(RUN_MARKER).as_deref() {
                None => {}
                Some("old") => {
                    assert_eq!(read("trajectory.csv").as_deref(), Some("old"));
                    assert_eq!(read("network.csv"), None);
                }
                Some(_) => {
                    assert_eq!(read("trajectory.csv").as_deref(), Some("new"));
                    assert_eq!(read("network.csv").as_deref(), Some("new"));
                    assert_eq!(
                        read("fig.png"),
                        None,
                        "no stale figure beside the new marker"
                    );
                }
            }
        })
        .unwrap();
        assert_eq!(
            steps, 5,
            "old marker, two files, the stale figure, the new marker"
        );
        assert_eq!(read(RUN_MARKER).as_deref(), Some("new"));
        // A study folder's marker is its first output (its table).
        let study = OutputDir::open(&d.join("s"), &["sweep.csv", "sweep_shard.json"], false);
        assert_eq!(study.unwrap().marker(), Some(d.join("s").join("sweep.csv")));
    }

    #[test]
    fn an_uncommitted_run_leaves_the_previous_results_untouched() {
        let dir = tempfile::tempdir().unwrap();
        std::fs::write(dir.path().join("a.csv"), "old").unwrap();
        {
            let mut o = OutputDir::open(dir.path(), &["a.csv"], true).unwrap();
            o.create("a.csv").unwrap().0.write_all(b"half").unwrap();
        }
        assert_eq!(
            std::fs::read_to_string(dir.path().join("a.csv")).unwrap(),
            "old"
        );
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1);
    }

    #[test]
    fn a_second_writer_is_refused_while_the_first_holds_the_lock() {
        let dir = tempfile::tempdir().unwrap();
        let first = OutputDir::open(dir.path(), &["a.csv"], false).unwrap();
        assert!(matches!(
            OutputDir::open(dir.path(), &["a.csv"], true),
            Err(OutputError::Locked { .. })
        ));
        drop(first);
        OutputDir::open(dir.path(), &["a.csv"], false).unwrap();
    }

    #[test]
    fn symlinks_are_replaced_never_written_through() {
        let dir = tempfile::tempdir().unwrap();
        let outside = dir.path().join("outside.txt");
        std::fs::write(&outside, "precious").unwrap();
        let out = dir.path().join("out");
        std::fs::create_dir(&out).unwrap();
        std::os::unix::fs::symlink(&outside, out.join("a.csv")).unwrap();
        std::os::unix::fs::symlink(dir.path().join("nowhere"), out.join("b.png")).unwrap();
        let mut o = OutputDir::open(&out, &["a.csv", "b.png"], true).unwrap();
        o.create("a.csv").unwrap().0.write_all(b"new").unwrap();
        o.finish().unwrap();
        assert_eq!(std::fs::read_to_string(&outside).unwrap(), "precious");
        assert!(
            !dir.path().join("nowhere").exists(),
            "a dangling link creates nothing"
        );
        assert!(!std::fs::symlink_metadata(out.join("a.csv"))
            .unwrap()
            .file_type()
            .is_symlink());
        // A folder where a result goes is refused up front.
        std::fs::create_dir(out.join("c.json")).unwrap();
        assert!(matches!(
            OutputDir::open(&out, &["c.json"], true),
            Err(OutputError::NotAFile { .. })
        ));
    }

    #[test]
    fn a_figure_that_fails_is_discarded_and_the_others_are_kept() {
        let dir = tempfile::tempdir().unwrap();
        std::fs::write(dir.path().join("b.png"), "old figure").unwrap();
        let mut o = OutputDir::open(dir.path(), &["a.png", "b.png"], true).unwrap();
        let a = o.draw("a.png", |tmp| std::fs::write(tmp, "new figure"));
        let b = o.draw("b.png", |tmp| {
            std::fs::write(tmp, "half").unwrap();
            Err("no font")
        });
        assert_eq!(a.unwrap(), dir.path().join("a.png"));
        assert_eq!(b.unwrap_err(), "no font");
        o.finish().unwrap();
        let a = std::fs::read_to_string(dir.path().join("a.png")).unwrap();
        assert_eq!(a, "new figure");
        assert!(
            !dir.path().join("b.png").exists(),
            "no stale or half figure"
        );
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1);
    }
}
