//! The study locks: a study's hold on its folder, the shared locks of the folders around a
//! run, and the holder named from `/proc/locks`.

use std::fs::{File, OpenOptions};
use std::path::{Path, PathBuf};

use super::{io_err, read_regular_file, OutputError};

/// ` (pid N: its command line)` of the process that holds an `flock` on `path`, from
/// `/proc/locks` (Linux); empty when it cannot be told.
pub(super) fn holder_of(path: &Path) -> String {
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
pub(super) fn lock_around(dir: &Path) -> Result<Vec<File>, OutputError> {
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
