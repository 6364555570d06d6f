//! The study engine shared by [`sweep`](mod@super::sweep) and [`compare`](super::compare):
//! a list of cells (each one full run in its own folder) in, one [`Outcome`] per cell out, in
//! cell order.
//!
//! * **Parallel**: the cells run on rayon's pool; the outcomes keep the cells' order.
//! * **Panics are outcomes**: a cell that panics (a bug) is [`Outcome::Panicked`] with the
//!   panic's message; the other cells run and keep their results.
//! * **Signals**: with [`OnStop::Skip`] a cell that has not started when the stop flag is set
//!   is [`Outcome::Skipped`] without running; with [`OnStop::Run`] it runs and sees the flag
//!   itself (it stops at once and reports itself interrupted, leaving its folder).
//! * **Cells that cannot start**: [`preflight`] builds a cell's run up to its loop, so a study
//!   refuses a bad cell before any runs.
//! * **Folders**: [`refuse_existing_results`] refuses, before anything runs, a cell folder that
//!   holds a run's results (without `force`): a cell would refuse it only once others ran.
//! * **Tables**: [`write_csv`] and [`write_text`] write a study table into the locked, staged
//!   study folder.
//! * **Statuses**: [`CellStatus`], serialized as the strings of the tables (`completed`,
//!   `diverged`, `interrupted`, `output_failed`, `failed`, `skipped`).
//! * **Trajectories**: [`decimate_cell_log`] logs a cell's trajectory every
//!   [`CELL_LOG_PERIOD_S`] of simulated time unless a layer of its config chose `log.every`
//!   or `log.trajectory` (the metrics, claims and figures still see every step).
//! * **Missing numbers**: [`NO_VALUE`], what a table's numeric cell reads when it has none.

use std::collections::HashSet;
use std::ffi::OsString;
use std::fmt;
use std::io::Write;
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::config::{Config, ConfigError};
use crate::experiment::{RunError, RunOptions, Setup};
use crate::output::{OutputDir, OutputError};
use crate::plant::ModelError;
use crate::sim::{Status, WriteError};

/// How a cell of a study ended: a run's own [`Status`], or why it did not run to one.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum CellStatus {
    /// The run completed.
    Completed,
    /// The run diverged (its figures cover the steps it ran).
    Diverged,
    /// A signal stopped the run.
    Interrupted,
    /// The run finished, but an output could not be written.
    OutputFailed,
    /// The run could not start or save, or it panicked.
    Failed,
    /// A signal came before the cell started; it did not run.
    Skipped,
}

impl CellStatus {
    /// Every status, in the order above.
    pub const ALL: [CellStatus; 6] = [
        CellStatus::Completed,
        CellStatus::Diverged,
        CellStatus::Interrupted,
        CellStatus::OutputFailed,
        CellStatus::Failed,
        CellStatus::Skipped,
    ];

    /// The status as the tables write it.
    pub fn name(self) -> &'static str {
        match self {
            CellStatus::Completed => "completed",
            CellStatus::Diverged => "diverged",
            CellStatus::Interrupted => "interrupted",
            CellStatus::OutputFailed => "output_failed",
            CellStatus::Failed => "failed",
            CellStatus::Skipped => "skipped",
        }
    }

    /// The status a table wrote as `name`, if it is one.
    pub fn parse(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|s| s.name() == name)
    }
}

impl From<&Status> for CellStatus {
    fn from(status: &Status) -> Self {
        match status {
            Status::Completed => CellStatus::Completed,
            Status::Diverged { .. } => CellStatus::Diverged,
            Status::OutputFailed { .. } => CellStatus::OutputFailed,
            Status::Interrupted { .. } => CellStatus::Interrupted,
        }
    }
}

impl fmt::Display for CellStatus {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.pad(self.name())
    }
}

impl PartialEq<str> for CellStatus {
    fn eq(&self, other: &str) -> bool {
        self.name() == other
    }
}

impl PartialEq<&str> for CellStatus {
    fn eq(&self, other: &&str) -> bool {
        self.name() == *other
    }
}

/// What a cell that has not started does when the stop flag is set.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum OnStop {
    /// It is skipped ([`Outcome::Skipped`]): `compare`.
    Skip,
    /// It runs, sees the flag and stops at once: `sweep` (every point leaves its folder and an
    /// `interrupted` row).
    Run,
}

/// What became of one cell.
#[derive(Debug)]
pub enum Outcome<T, E> {
    /// It ran to an end of its own (completed, diverged, interrupted, output failed).
    Ran(T),
    /// It could not run or save.
    Failed(E),
    /// It panicked (a bug in smfel): the panic's message.
    Panicked(String),
    /// A signal came before it started.
    Skipped,
}

/// Runs `run` on every cell in parallel and returns the outcomes in cell order. `progress` is
/// told `(finished, total)` after each cell that ran (not after a skipped one).
pub fn run_cells<C, T, E>(
    cells: Vec<C>,
    stop: &AtomicBool,
    on_stop: OnStop,
    progress: &(dyn Fn(usize, usize) + Sync),
    run: impl Fn(C) -> Result<T, E> + Sync,
) -> Vec<Outcome<T, E>>
where
    C: Send,
    T: Send,
    E: Send,
{
    let total = cells.len();
    let done = AtomicUsize::new(0);
    cells
        .into_par_iter()
        .map(|cell| {
            if on_stop == OnStop::Skip && stop.load(Ordering::Relaxed) {
                return Outcome::Skipped;
            }
            // One cell's panic must not lose the others' results.
            let result = catch_unwind(AssertUnwindSafe(|| run(cell)));
            let n = done.fetch_add(1, Ordering::Relaxed) + 1;
            progress(n, total);
            match result {
                Ok(Ok(t)) => Outcome::Ran(t),
                Ok(Err(e)) => Outcome::Failed(e),
                Err(payload) => Outcome::Panicked(panic_message(payload.as_ref())),
            }
        })
        .collect()
}

/// The message of a panic's payload (a `&str` or a `String`), or a placeholder.
pub fn panic_message(payload: &(dyn std::any::Any + Send)) -> String {
    payload
        .downcast_ref::<&str>()
        .map(|s| s.to_string())
        .or_else(|| payload.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "a panic without a message".into())
}

/// The simulated time (s) between two rows of a study cell's trajectory log when no layer of
/// its config chose: 10 ms, 100 rows per second. The metrics, the claims, the figures and the
/// study's tables see every step whatever the log keeps; what reads the file itself does not
/// need more: `smfel render` draws at 30 frames/s (33 ms apart, so every frame is within 5 ms
/// of a row), and the paper's reference (24) and its ±1 mrad errors vary over hundreds of ms.
/// A default `smfel compare` study writes a tenth of the bytes it wrote with every step.
pub const CELL_LOG_PERIOD_S: f64 = 0.010;

/// The `log.every` of a study cell whose config chose none: one row per
/// [`CELL_LOG_PERIOD_S`] with the control period `dt_s` (10 for the default 1 ms), at least 1.
pub fn cell_log_every(dt_s: f64) -> u64 {
    let n = (CELL_LOG_PERIOD_S / dt_s).round();
    if n.is_finite() && n >= 1.0 {
        n as u64
    } else {
        1
    }
}

/// Decimates a study cell's trajectory log: `config` (the cell's config, loaded from the
/// defaults, `model`'s preset, the `file` and the `sets`, as [`Config::load_for_model`] does)
/// gets `log.every` = [`cell_log_every`] unless one of those layers other than the built-in
/// defaults gave `log.every` or `log.trajectory` (`--log-every`, `--log-format`,
/// `--keep-trajectories`, a `--set`, a preset or a config file): the user's choice wins.
/// `summary.json` records the value applied (`config.log.every`).
pub fn decimate_cell_log(
    config: &mut Config,
    model: &Path,
    file: Option<&Path>,
    sets: &[String],
) -> Result<(), ConfigError> {
    let origins = Config::layer_origins(model, file, sets)?;
    let chosen = ["log.every", "log.trajectory"]
        .iter()
        .any(|k| origins.get(*k).is_some_and(|layer| layer != "defaults"));
    if !chosen {
        config.log.every = cell_log_every(config.sim.dt_s);
    }
    Ok(())
}

/// What a numeric cell of a study table (`sweep.csv`, `sweep_long.csv`, `compare.csv`,
/// `compare_summary.csv`, `robustness.csv`, `leaderboard.csv`) reads when it has no value (a
/// metric a controller does not have, a cell that did not run): `NaN`, which pandas and polars
/// both read as a float (an empty cell makes polars type a column whose first rows are empty
/// as text). Readers of these tables take `NaN` and an empty cell (written before) alike as
/// no value.
pub const NO_VALUE: &str = "NaN";

/// A numeric cell of a study table: the number in full precision (ryu), [`NO_VALUE`] for none.
pub fn number_cell(v: Option<f64>) -> String {
    v.map_or_else(
        || NO_VALUE.to_string(),
        |v| ryu::Buffer::new().format(v).to_string(),
    )
}

/// A numeric cell read back: `None` for an empty cell or `NaN` ([`NO_VALUE`], or a NaN
/// written as a number), the number otherwise, `Err` for text that is no number.
pub fn parse_number_cell(cell: &str) -> Result<Option<f64>, std::num::ParseFloatError> {
    if cell.is_empty() {
        return Ok(None);
    }
    cell.parse::<f64>().map(|v| (!v.is_nan()).then_some(v))
}

/// Builds everything `run`'s experiment builds before its loop (a model path the summary can
/// record, the model, the arm, the config bound to it, the plant, the controller, the
/// scenarios) and drops it: a study calls this for every cell before any runs, so a cell that
/// could not start is refused up front instead of becoming a failed row after the others ran.
pub fn preflight(run: &RunOptions) -> Result<(), RunError> {
    if run.model.to_str().is_none() {
        return Err(RunError::Model(ModelError::Unsupported {
            path: run.model.clone(),
            reason: "the model path is not valid UTF-8 (summary.json records it as text)".into(),
        }));
    }
    Setup::new(&run.model, &run.config, run.plant).map(drop)
}

/// Refuses, unless `force`, the first cell folder among `folders` that holds one of the
/// files a run writes (`experiment::OUTPUTS`): without this a cell would refuse its folder
/// only once the others had run.
pub fn refuse_existing_results(
    folders: impl IntoIterator<Item = impl AsRef<Path>>,
    force: bool,
) -> Result<(), OutputError> {
    if force {
        return Ok(());
    }
    for folder in folders {
        let folder = folder.as_ref();
        for file in crate::experiment::OUTPUTS {
            let path = folder.join(file);
            if std::fs::symlink_metadata(&path).is_ok() {
                return Err(OutputError::Exists { path });
            }
        }
    }
    Ok(())
}

/// Before a study runs (after every check, so a refusal removes nothing): every table among
/// `tables` (a CSV with a `folder` column) that lists a folder this study will write
/// (`writes`, each taken as the sub-folder of `dir` with its name) is removed, so that no
/// table is left describing a folder whose run is about to be replaced, even when the study
/// is killed (`kill -9`) midway. The study writes its own table again at its end; a shard's
/// run retires the merged `sweep.csv`, a sweep the tables of shards whose points it reruns.
/// Returns the removed tables.
pub fn retire_tables(
    tables: impl IntoIterator<Item = PathBuf>,
    dir: &Path,
    writes: impl IntoIterator<Item = impl AsRef<Path>>,
) -> Result<Vec<PathBuf>, OutputError> {
    // Each table's listed folder names (the tables are read first, so that `writes`, which
    // may be a whole sweep's points made one by one, is walked once).
    let mut listed: Vec<(PathBuf, HashSet<OsString>)> = Vec::new();
    for table in tables {
        let Ok(mut reader) = csv::Reader::from_path(&table) else {
            continue;
        };
        let Some(column) = reader
            .headers()
            .ok()
            .and_then(|h| h.iter().position(|c| c == "folder"))
        else {
            continue;
        };
        let names = reader
            .records()
            .map_while(Result::ok)
            .filter_map(|record| {
                let name = Path::new(record.get(column)?).file_name()?;
                Some(name.to_os_string())
            })
            .collect();
        listed.push((table, names));
    }
    let mut stale = vec![false; listed.len()];
    if !listed.is_empty() {
        for write in writes {
            let Some(name) = write.as_ref().file_name() else {
                continue;
            };
            for (k, (_, names)) in listed.iter().enumerate() {
                if !stale[k] && names.contains(name) && dir.join(name).exists() {
                    stale[k] = true;
                }
            }
        }
    }
    let mut removed = Vec::new();
    for ((table, _), stale) in listed.into_iter().zip(stale) {
        if stale {
            std::fs::remove_file(&table).map_err(|source| {
                OutputError::Io(WriteError {
                    path: table.clone(),
                    source,
                })
            })?;
            removed.push(table);
        }
    }
    Ok(removed)
}

/// The tables of the shards in the sweep folder `dir` (`DIR/shard-K-of-N/sweep.csv`).
pub fn shard_tables(dir: &Path, table: &str) -> Vec<PathBuf> {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return Vec::new();
    };
    entries
        .flatten()
        .filter(|e| e.file_name().to_string_lossy().starts_with("shard-"))
        .map(|e| e.path().join(table))
        .filter(|t| t.is_file())
        .collect()
}

/// With `force`, before a study runs: the run folders that the previous study's `table` (its
/// CSV, with a `folder` column) listed and that this study will not write (`keep`) are
/// removed, so that no folder is left that no table describes. A listed folder is removed
/// only when smfel wrote it: a folder (not a symlink) that holds nothing but a run's files
/// ([`crate::experiment::OUTPUTS`] and their staged `.NAME.partial-PID` copies); one with
/// anything else is refused, naming it, and one a run is writing into (locked) is refused as
/// a folder in use. Each listed folder is taken as the sub-folder of `dir` with its name, so a
/// table written from another working directory names the same folders. Returns the
/// removed folders.
pub fn remove_unlisted_runs(
    table: &Path,
    dir: &Path,
    keep: impl IntoIterator<Item = impl AsRef<Path>>,
) -> Result<Vec<PathBuf>, OutputError> {
    let Ok(mut reader) = csv::Reader::from_path(table) else {
        return Ok(Vec::new());
    };
    let Some(column) = reader
        .headers()
        .ok()
        .and_then(|h| h.iter().position(|c| c == "folder"))
    else {
        return Ok(Vec::new());
    };
    // The listed folders in table order, once each, less the ones kept (`keep` walked once).
    let mut listed: Vec<PathBuf> = Vec::new();
    let mut unkept: HashSet<PathBuf> = HashSet::new();
    for record in reader.records().map_while(Result::ok) {
        let Some(name) = record.get(column).and_then(|f| Path::new(f).file_name()) else {
            continue;
        };
        let folder = dir.join(name);
        if unkept.insert(folder.clone()) {
            listed.push(folder);
        }
    }
    if !listed.is_empty() {
        for folder in keep {
            unkept.remove(folder.as_ref());
        }
    }
    listed.retain(|folder| unkept.contains(folder));
    // Every folder checked (and locked) first, then removed: a refusal removes nothing.
    let mut held = Vec::new();
    for folder in listed {
        match std::fs::symlink_metadata(&folder) {
            Ok(meta) if meta.is_dir() => {}
            _ => continue,
        }
        let io = |source| {
            OutputError::Io(WriteError {
                path: folder.clone(),
                source,
            })
        };
        let entries = std::fs::read_dir(&folder).map_err(io)?;
        for entry in entries {
            let entry = entry.map_err(io)?;
            let name = entry.file_name();
            let name = name.to_string_lossy();
            let is_file = entry.file_type().map_err(io)?.is_file();
            let ours = crate::experiment::OUTPUTS.iter().any(|o| {
                *o == name || {
                    let stem = o.rsplit_once('.').map_or(*o, |(stem, _)| stem);
                    name.starts_with(&format!(".{stem}.partial-"))
                }
            });
            if !(is_file && ours) {
                return Err(OutputError::Foreign {
                    path: folder.clone(),
                    entry: name.into_owned(),
                });
            }
        }
        let lock = std::fs::File::open(&folder).map_err(io)?;
        match lock.try_lock() {
            Ok(()) => {}
            Err(std::fs::TryLockError::WouldBlock) => {
                return Err(OutputError::Locked { path: folder });
            }
            Err(std::fs::TryLockError::Error(e)) => return Err(io(e)),
        }
        held.push((folder, lock));
    }
    let mut removed = Vec::new();
    for (folder, _lock) in held {
        std::fs::remove_dir_all(&folder).map_err(|source| {
            OutputError::Io(WriteError {
                path: folder.clone(),
                source,
            })
        })?;
        removed.push(folder);
    }
    Ok(removed)
}

/// Writes the study table `name` into `out` (staged until `out` finishes): the `header`,
/// then every record of `rows`, flushed and synced; returns where the table will be.
pub fn write_csv<H, R>(
    out: &mut OutputDir,
    name: &'static str,
    header: H,
    rows: impl IntoIterator<Item = R>,
) -> Result<PathBuf, WriteError>
where
    H: IntoIterator,
    H::Item: AsRef<[u8]>,
    R: IntoIterator,
    R::Item: AsRef<[u8]>,
{
    let path = out.path(name);
    let (file, _) = out.create(name)?;
    let mut writer = csv::Writer::from_writer(file);
    writer
        .write_record(header)
        .map_err(|e| crate::log::csv::error(&path, e))?;
    for row in rows {
        writer
            .write_record(row)
            .map_err(|e| crate::log::csv::error(&path, e))?;
    }
    crate::log::csv::close(writer, &path)?;
    Ok(path)
}

/// Writes `text` as the study file `name` into `out` (staged until `out` finishes), synced;
/// returns where the file will be.
pub fn write_text(
    out: &mut OutputDir,
    name: &'static str,
    text: &[u8],
) -> Result<PathBuf, WriteError> {
    let path = out.path(name);
    let (mut file, _) = out.create(name)?;
    file.write_all(text)
        .and_then(|()| file.sync_all())
        .map_err(|source| WriteError {
            path: path.clone(),
            source,
        })?;
    Ok(path)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn statuses_round_trip_through_their_names_and_serde() {
        for s in CellStatus::ALL {
            assert_eq!(CellStatus::parse(s.name()), Some(s));
            assert_eq!(s.to_string(), s.name());
            assert!(s == s.name());
            let json = serde_json::to_string(&s).unwrap();
            assert_eq!(json, format!("\"{}\"", s.name()));
            assert_eq!(serde_json::from_str::<CellStatus>(&json).unwrap(), s);
        }
        assert_eq!(CellStatus::parse("done"), None);
        // The run's own statuses keep the names the run writes.
        let run = [
            Status::Completed,
            Status::Interrupted {
                step: 0,
                t_s: 0.0,
                phase: crate::sim::Phase::Loop,
            },
            Status::OutputFailed {
                rows: 0,
                error: String::new(),
            },
        ];
        for s in run {
            assert_eq!(CellStatus::from(&s).name(), s.name());
        }
        assert_eq!(format!("{:>11}|", CellStatus::Failed), "     failed|");
    }

    #[test]
    fn a_panicking_cell_is_an_outcome_and_the_others_keep_theirs() {
        let stop = AtomicBool::new(false);
        let finished = AtomicUsize::new(0);
        let outcomes = run_cells(
            (0..5).collect(),
            &stop,
            OnStop::Skip,
            &|_, total| {
                assert_eq!(total, 5);
                finished.fetch_add(1, Ordering::Relaxed);
            },
            |i: u32| match i {
                2 => panic!("cell {i} broke"),
                3 => Err(format!("cell {i} refused")),
                _ => Ok(i * 10),
            },
        );
        assert_eq!(finished.load(Ordering::Relaxed), 5);
        let ran: Vec<Option<u32>> = outcomes
            .iter()
            .map(|o| match o {
                Outcome::Ran(v) => Some(*v),
                _ => None,
            })
            .collect();
        assert_eq!(ran, [Some(0), Some(10), None, None, Some(40)]);
        assert!(matches!(&outcomes[2], Outcome::Panicked(m) if m == "cell 2 broke"));
        assert!(matches!(&outcomes[3], Outcome::Failed(m) if m == "cell 3 refused"));
    }

    #[test]
    fn a_signal_skips_the_cells_that_have_not_started() {
        let stop = AtomicBool::new(false);
        // One thread: the cells start in order, and the signal comes during the second.
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(1)
            .build()
            .unwrap();
        let run = |on_stop| {
            stop.store(false, Ordering::Relaxed);
            pool.install(|| {
                run_cells(
                    (0..4).collect(),
                    &stop,
                    on_stop,
                    &|_, _| {},
                    |i: u32| -> Result<u32, ()> {
                        if i == 1 {
                            stop.store(true, Ordering::Relaxed);
                        }
                        Ok(i)
                    },
                )
            })
        };
        let skipped = |outcomes: &[Outcome<u32, ()>]| {
            outcomes
                .iter()
                .map(|o| matches!(o, Outcome::Skipped))
                .collect::<Vec<_>>()
        };
        assert_eq!(skipped(&run(OnStop::Skip)), [false, false, true, true]);
        assert_eq!(skipped(&run(OnStop::Run)), [false; 4]);
    }

    #[test]
    fn a_cell_folder_with_results_is_refused_unless_forced() {
        let dir = tempfile::tempdir().unwrap();
        let (a, b) = (dir.path().join("a"), dir.path().join("b"));
        std::fs::create_dir_all(&b).unwrap();
        refuse_existing_results([a.as_path(), b.as_path()], false).unwrap();
        std::fs::write(b.join(crate::experiment::OUTPUTS[0]), "old").unwrap();
        let err = refuse_existing_results([a.as_path(), b.as_path()], false).unwrap_err();
        assert!(matches!(err, OutputError::Exists { path } if path.starts_with(&b)));
        refuse_existing_results([a.as_path(), b.as_path()], true).unwrap();
    }

    #[test]
    fn tables_are_staged_until_the_folder_finishes() {
        let dir = tempfile::tempdir().unwrap();
        let mut out = OutputDir::open(dir.path(), &["t.csv", "t.md"], false).unwrap();
        let csv = write_csv(&mut out, "t.csv", ["a", "b"], [["1", "x,y"], ["2", ""]]).unwrap();
        let md = write_text(&mut out, "t.md", b"| a |\n").unwrap();
        assert!(!csv.exists() && !md.exists());
        out.finish().unwrap();
        assert_eq!(
            std::fs::read_to_string(csv).unwrap(),
            "a,b\n1,\"x,y\"\n2,\n"
        );
        assert_eq!(std::fs::read_to_string(md).unwrap(), "| a |\n");
    }
}
