//! [`OutputDir`]: a locked run folder whose files are staged and committed in one step for a
//! reader.

use std::fs::{File, OpenOptions};
use std::path::{Path, PathBuf};

use super::lock::lock_around;
use super::{io_err, OutputError, RUN_MARKER};
use crate::sim::WriteError;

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
