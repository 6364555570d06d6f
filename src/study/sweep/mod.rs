//! Parameter sweeps (`smfel sweep`): one full experiment per point of a grid of config keys
//! (the Cartesian product of each key's values, the first key outermost), run in parallel,
//! each in its own folder, with one `sweep.csv` row per run.
//!
//! * Every value is parsed as `--set` parses it and every config resolved before anything
//!   runs; two values of one key that are the same TOML value (`300` and `3_00`, `'pd'` and
//!   `"pd"`) are refused, and so is a key given twice (or a key and a key inside it): either
//!   would run one point twice, in one folder.
//! * Each point has a folder of its own: `PARAM=VALUE` (for a grid, the `KEY=VALUE` parts
//!   joined by `,`) with unsafe characters replaced by `_`, and, when two points give the same
//!   name (`3_00` and `3#00`, which TOML reads as 300 and 3), the later ones get `-2`, `-3`, …
//!   in point order.
//! * `sweep.csv` has `param` and `value` columns; for a grid they hold the keys and the values
//!   joined by `;`, and each key also has a column of its own, named by the key: the point is
//!   read back from those (a value may hold a `;`), the joined cells only render it.
//! * When exactly two keys other than `nn.seed` take several values, `sweep_heatmap.png` maps
//!   them: per cell, the mean over the other points (the seeds) of the max-over-joints RMS e
//!   after the transient, on a log colour scale.
//! * A point that fails, or panics, is a `failed` row with its message in `error`; the other
//!   points run and `sweep.csv` holds every row.
//! * A signal stops the running points (each keeps its folder, marked interrupted); the
//!   points that had not started are `skipped` rows without a folder. A signal while the
//!   points are being checked ends the sweep before anything is written.
//! * The sweep folder is an [`OutputDir`]: locked for the whole sweep (a second sweep into it
//!   is refused), `sweep.csv` protected by `force` and staged, renamed into place at the end.
//!   With `force`, the point folders the previous `sweep.csv` listed and this sweep does not
//!   run are removed first (only folders of a run's files: [`engine::remove_unlisted_runs`]).
//! * The PD-alone baseline is computed once per sweep (per shard) for all the points that share
//!   it (same model, plant, gains, reference, duration and metric definitions:
//!   [`experiment::baseline_key`]): by the first point that needs it, after its own loop.
//! * **Memory** does not grow with the grid but for the rows (under half a kilobyte a point):
//!   the points are made from their index ([`SweepPoints`]), each point's config is resolved,
//!   checked and dropped before anything runs, and resolved again when its run starts; a
//!   finished run leaves only its row.
//! * Each point's trajectory is logged every 10 ms unless a layer (or a swept key) chose
//!   `log.every` or `log.trajectory` ([`engine::decimate_cell_log`]; `--keep-trajectories`
//!   keeps every step).
//! * Random search, shards and their merge: see [`scale`]; the points and their
//!   folders: [`points`](super::points); the parallel runs: [`engine`].

use std::collections::HashMap;
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, OnceLock};

use super::budget::{model_dof, study_threads, Estimate};
use super::engine::{self, CellStatus, OnStop, Outcome};
use super::points::{point_label, Point, SweepPoints};
use super::scale::{self, RandomSearch, Shard, ShardInfo};
use crate::config::{clip, Config, ConfigError};
use crate::experiment::{
    self, BaselineEnd, BaselinePlan, PlantKind, RunError, RunOptions, RunReport,
};
use crate::output::{OutputDir, OutputError};
use crate::plot::{self, PlotError};
use crate::sim::WriteError;

pub use super::points::SweepAxis;
pub(super) use heatmap::{draw_heatmap, heatmap_axes};

pub(in crate::study) use table::write_long as write_long_table;
use table::{row_of, write_long, write_rows};
pub use table::{sweep_columns, SweepReport, SweepRow};

mod heatmap;
mod table;

/// The sweep's table, in the sweep folder.
pub const SWEEP_CSV: &str = "sweep.csv";
/// The sweep's long table: one row per point and joint, every metric of the points'
/// `summary.json`.
pub const SWEEP_LONG_CSV: &str = "sweep_long.csv";

/// The heat map of a two-key grid, in the sweep folder.
pub const SWEEP_HEATMAP_PNG: &str = "sweep_heatmap.png";

/// The `error` cell of a point that a signal skipped before it started (it has no folder).
pub const SKIPPED: &str = "interrupted before it started";

/// The most points `smfel sweep` runs unless `--max-points` lifts it (at a second a point,
/// about a day of runs on two cores): a bigger grid is refused before it is enumerated.
pub const MAX_POINTS: u64 = 100_000;

/// The key that `--seeds` sweeps; it is not a heat-map axis (the map averages over it).
pub const SEED_KEY: &str = "nn.seed";

/// A sweep to run.
#[derive(Debug, Clone)]
pub struct SweepOptions {
    /// The MJCF model.
    pub model: PathBuf,
    /// Config file laid over the defaults.
    pub config: Option<PathBuf>,
    /// `--set key=value` overrides applied before the swept key.
    pub sets: Vec<String>,
    /// The keys to sweep, applied after `sets`; the sweep runs every combination of their
    /// values.
    pub axes: Vec<SweepAxis>,
    /// Output folder: `sweep.csv` and one sub-folder per point.
    pub out_dir: PathBuf,
    /// Overwrite existing results.
    pub force: bool,
    /// Plant to drive.
    pub plant: PlantKind,
    /// Draw each run's figures.
    pub plots: bool,
    /// Random keys drawn within ranges, crossed with `axes` (outermost); `None`: a grid only.
    pub random: Option<RandomSearch>,
    /// Run only this shard of the points (its table in `out_dir/shard-K-of-N/`).
    pub shard: Option<Shard>,
}

/// Why a sweep could not run or save.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum SweepError {
    /// No values, or a malformed parameter.
    #[error("sweep: {0}")]
    Usage(String),
    /// Two values are the same TOML value: the same run twice, in one folder.
    #[error("--values: `{first}` and `{second}` are the same value ({parsed}) of {param}; give each value once")]
    Duplicate {
        /// The key swept.
        param: String,
        /// The first value as given.
        first: String,
        /// The later value as given.
        second: String,
        /// The value both parse to.
        parsed: String,
    },
    /// The heat map's font cannot be loaded (found before anything runs).
    #[error(transparent)]
    Plot(#[from] PlotError),
    /// A value makes an invalid config.
    #[error("sweep value {value}: {source}")]
    Config {
        /// The value (cut to a sane length).
        value: String,
        /// The config error, naming the key.
        source: ConfigError,
    },
    /// A point's run could not start: its model, or its config against the model (a
    /// per-joint list of the wrong length, a control period that is no multiple of the
    /// timestep, a payload that leaves the link no mass). Found before anything runs.
    #[error("sweep value {value}: {source}")]
    Point {
        /// The value (cut to a sane length).
        value: String,
        /// Why its run could not start.
        source: RunError,
    },
    /// A signal came while the points were being checked, before any ran: nothing written.
    #[error("sweep interrupted while its points were checked; nothing ran or was written")]
    Interrupted,
    /// The sweep folder cannot be used: `sweep.csv` exists (and no `force`), another sweep
    /// holds the folder, or it cannot be created.
    #[error(transparent)]
    OutputDir(#[from] OutputError),
    /// Writing sweep.csv failed.
    #[error(transparent)]
    Output(#[from] WriteError),
}

/// Why one point of a sweep failed.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum PointError {
    /// The run could not start or save.
    #[error(transparent)]
    Run(RunError),
    /// The run panicked (a bug): the panic's message.
    #[error("internal error (a bug in smfel): {0}")]
    Panic(String),
}

/// A point that failed.
#[derive(Debug)]
pub struct PointFailure {
    /// The value as given (for a grid, the point's `KEY=VALUE` parts joined by `,`).
    pub value: String,
    /// Its folder.
    pub folder: PathBuf,
    /// What went wrong.
    pub error: PointError,
}

/// Runs the sweep. Every value's config is resolved (and validated) before any run starts.
pub fn sweep(opts: &SweepOptions, stop: &AtomicBool) -> Result<SweepReport, SweepError> {
    sweep_observed(opts, stop, &|_, _| {})
}

/// [`sweep`], calling `progress(done, total)` after each point of this shard finishes.
pub fn sweep_observed(
    opts: &SweepOptions,
    stop: &AtomicBool,
    progress: &(dyn Fn(usize, usize) + Sync),
) -> Result<SweepReport, SweepError> {
    sweep_with(opts, stop, progress, |run, stop, plan| {
        experiment::run_with(run, stop, &mut (), plan)
    })
}

/// What identifies a sweep for its shards: the same text on every machine that runs one.
fn fingerprint(opts: &SweepOptions) -> String {
    serde_json::json!({
        "model": opts.model,
        "config": opts.config,
        "sets": opts.sets,
        "axes": opts.axes.iter().map(|a| (&a.param, &a.values)).collect::<Vec<_>>(),
        "random": opts.random,
        "plant": opts.plant.name(),
        "plots": opts.plots,
    })
    .to_string()
}

/// What the paths of a shard held: the SHA-256 (hex) of the model file's bytes, then of the
/// resolved config of the sweep's first point (the same in every shard; it holds the preset,
/// `--config` and `--set` as they were read). Files the model includes are not hashed.
fn contents_sha256(opts: &SweepOptions, first: Option<&Point>) -> Result<String, SweepError> {
    use sha2::{Digest, Sha256};
    let model = crate::output::read_regular_file(&opts.model, MAX_MODEL_BYTES).map_err(|e| {
        SweepError::Usage(format!(
            "{}: cannot read the model: {e}",
            opts.model.display()
        ))
    })?;
    let mut sets = opts.sets.clone();
    if let Some(point) = first {
        sets.extend(point.iter().map(|(k, v)| format!("{k}={v}")));
    }
    let (config, _) =
        Config::load_for_model(&opts.model, opts.config.as_deref(), &sets).map_err(|source| {
            SweepError::Config {
                value: first.map(|p| clip(&point_label(p))).unwrap_or_default(),
                source,
            }
        })?;
    let config = serde_json::to_vec(&config)
        .map_err(|e| SweepError::Usage(format!("the resolved config: {e}")))?;
    let mut hash = Sha256::new();
    for part in [&model, &config] {
        hash.update((part.len() as u64).to_le_bytes());
        hash.update(part);
    }
    Ok(hash.finalize().iter().map(|b| format!("{b:02x}")).collect())
}

/// The largest model file hashed for a shard's `contents_sha256` (256 MiB).
const MAX_MODEL_BYTES: u64 = 256 << 20;

/// [`sweep_observed`], refused before anything is written or runs when its estimated run time
/// ([`Estimate`], this shard's points on rayon's threads) is above
/// `max_hours` (`smfel sweep --max-hours`, a day by default).
pub fn sweep_within(
    opts: &SweepOptions,
    max_hours: f64,
    stop: &AtomicBool,
    progress: &(dyn Fn(usize, usize) + Sync),
) -> Result<SweepReport, SweepError> {
    sweep_limited(opts, Some(max_hours), stop, progress, |run, stop, plan| {
        experiment::run_with(run, stop, &mut (), plan)
    })
}

/// [`sweep`] with `run_point` running each point with its baseline plan (tests use it to make
/// a point fail), and `progress` told after each point.
pub fn sweep_with(
    opts: &SweepOptions,
    stop: &AtomicBool,
    progress: &(dyn Fn(usize, usize) + Sync),
    run_point: impl Fn(&RunOptions, &AtomicBool, BaselinePlan) -> Result<RunReport, RunError> + Sync,
) -> Result<SweepReport, SweepError> {
    sweep_limited(opts, None, stop, progress, run_point)
}

/// [`sweep_with`], refused when estimated above `max_hours` (none: no limit).
///
/// Memory does not grow with the grid but for the rows: the points are made from their
/// index ([`SweepPoints`]), each point's config is resolved and checked and then dropped
/// (the check keeps only the estimate's sums and the baselines' keys), and a point's run
/// resolves its config again when it starts.
fn sweep_limited(
    opts: &SweepOptions,
    max_hours: Option<f64>,
    stop: &AtomicBool,
    progress: &(dyn Fn(usize, usize) + Sync),
    run_point: impl Fn(&RunOptions, &AtomicBool, BaselinePlan) -> Result<RunReport, RunError> + Sync,
) -> Result<SweepReport, SweepError> {
    let points = SweepPoints::new(opts)?;
    let total_points = points.len();
    let mine: Vec<usize> = (0..total_points)
        .filter(|&i| opts.shard.is_none_or(|s| s.owns(i)))
        .collect();
    // Folder names come from the whole sweep, so a shard names its points as one machine would.
    let folder = |i: usize| opts.out_dir.join(points.folder_name(i));
    let resolve = |i: usize| -> Result<(Point, RunOptions), ConfigError> {
        let point = points.point(i);
        let mut sets = opts.sets.clone();
        sets.extend(point.iter().map(|(k, v)| format!("{k}={v}")));
        let (mut config, preset) =
            Config::load_for_model(&opts.model, opts.config.as_deref(), &sets)?;
        // Rows every 10 ms unless a layer (or the swept key) chose `log.every` or
        // `log.trajectory`.
        engine::decimate_cell_log(&mut config, &opts.model, opts.config.as_deref(), &sets)?;
        let run = RunOptions {
            model: opts.model.clone(),
            config,
            preset,
            out_dir: folder(i),
            force: opts.force,
            plant: opts.plant,
            plots: opts.plots,
        };
        Ok((point, run))
    };
    // Every point's config resolved, and everything its run builds before its loop built
    // once (the model, the config bound to the arm, the plant, the controller, the
    // scenarios), before anything is written or runs: a point that could not start is
    // refused here, naming its value and the key, not after the others ran. Each is dropped
    // once checked: only the estimate's sums and one baseline per key are kept.
    let mut steps = 0u64;
    let mut baselines: HashMap<BaselineId, Arc<OnceLock<BaselineEnd>>> = HashMap::new();
    for &i in &mine {
        // Answered within one point's check (milliseconds), however large the grid.
        if stop.load(Ordering::Relaxed) {
            return Err(SweepError::Interrupted);
        }
        let (point, run) = resolve(i).map_err(|source| SweepError::Config {
            value: clip(&point_label(&points.point(i))),
            source,
        })?;
        engine::preflight(&run).map_err(|source| SweepError::Point {
            value: clip(&point_label(&point)),
            source,
        })?;
        let n = run.config.steps();
        steps = steps.saturating_add(n);
        if let Some(key) = experiment::baseline_key(&run) {
            if baselines
                .insert(baseline_id(&key), Arc::default())
                .is_none()
            {
                steps = steps.saturating_add(n);
            }
        }
    }
    if let Some(max_hours) = max_hours {
        // Estimated from the resolved configs, before anything is written or runs.
        Estimate::from_steps(mine.len(), steps, model_dof(&opts.model), study_threads())
            .check(max_hours, "sweep", "--max-hours")
            .map_err(SweepError::Usage)?;
    }
    // A shard records what its model and config files held before its points read them.
    let contents = match opts.shard {
        Some(_) => Some(contents_sha256(opts, points.iter().next().as_ref())?),
        None => None,
    };
    let heatmap = if opts.random.is_some() || opts.shard.is_some() {
        None
    } else {
        heatmap_axes(&opts.axes)
    };
    if heatmap.is_some() {
        // A missing font is found before the runs, as a run finds it.
        plot::ensure_font()?;
    }
    // Locked until the end: a second sweep into this folder is refused. A shard locks its own
    // table's folder, so the shards of one sweep can run at once into one sweep folder.
    let table_dir = match opts.shard {
        Some(s) => opts.out_dir.join(s.folder_name()),
        None => opts.out_dir.clone(),
    };
    // The whole sweep folder is held for as long as the table may be written: exclusively
    // by a sweep, shared by the shards of one (a run, shard or sweep of another process into
    // it is refused meanwhile, naming the holder).
    // Shards hold it shared only with shards of the same sweep: the same grid, options and
    // shard count, and the same contents of the model and resolved config.
    let identity = opts.shard.map(|s| {
        format!(
            "{}\nshards {}\ncontents {}\n",
            fingerprint(opts),
            s.n,
            contents.as_deref().unwrap_or_default()
        )
    });
    let _study = crate::output::lock_study(&opts.out_dir, identity.as_deref())?;
    let mut out = OutputDir::open(
        &table_dir,
        &[
            SWEEP_CSV,
            SWEEP_LONG_CSV,
            SWEEP_HEATMAP_PNG,
            scale::SHARD_JSON,
        ],
        opts.force,
    )?;
    engine::refuse_existing_results(mine.iter().map(|&i| folder(i)), opts.force)?;
    if opts.force {
        // The previous table's points that this sweep (all its shards) will not run.
        engine::remove_unlisted_runs(
            &out.path(SWEEP_CSV),
            &opts.out_dir,
            (0..total_points).map(folder),
        )?;
    }
    // No table (this sweep's previous one, the merged one, a shard's) is left listing a
    // point this sweep is about to rerun.
    let mut tables = vec![opts.out_dir.join(SWEEP_CSV)];
    tables.extend(engine::shard_tables(&opts.out_dir, SWEEP_CSV));
    engine::retire_tables(tables, &opts.out_dir, mine.iter().map(|&i| folder(i)))?;
    // Each point's run resolves its config again when it starts; what is kept is its row.
    let outcomes = engine::run_cells(mine.clone(), stop, OnStop::Skip, progress, |i| {
        let (point, run) = resolve(i).map_err(RunError::Config)?;
        let plan = experiment::baseline_key(&run)
            .and_then(|key| baselines.get(&baseline_id(&key)).cloned())
            .map_or(BaselinePlan::Run, BaselinePlan::Once);
        run_point(&run, stop, plan).map(|report| row_of(&point, &run.out_dir, &report.summary))
    });
    let mut rows = Vec::with_capacity(outcomes.len());
    let mut failures = Vec::new();
    for (&i, outcome) in mine.iter().zip(outcomes) {
        let error = match outcome {
            Outcome::Ran(row) => {
                rows.push(row);
                continue;
            }
            Outcome::Failed(e) => PointError::Run(e),
            Outcome::Panicked(message) => PointError::Panic(message),
            Outcome::Skipped => {
                // A signal came before it started: a row that says so, and no folder.
                let mut row = SweepRow::failed(&points.point(i), &folder(i), SKIPPED.into());
                row.status = CellStatus::Skipped;
                rows.push(row);
                continue;
            }
        };
        let point = points.point(i);
        rows.push(SweepRow::failed(&point, &folder(i), error.to_string()));
        failures.push(PointFailure {
            value: point_label(&point),
            folder: folder(i),
            error,
        });
    }
    let key_columns = opts.axes.len() > 1 || opts.random.is_some();
    let grid_keys: Vec<String> = if key_columns && !points.is_empty() {
        points.keys()
    } else {
        Vec::new()
    };
    // The table has every joint's columns even when no point ran (an empty shard, every point
    // failed), so that shards merge into what one machine writes.
    let model_dof = crate::mujoco::Model::from_xml(&opts.model)
        .ok()
        .and_then(|m| crate::robot::Robot::from_model(&m).ok())
        .map(|r| r.dof());
    let csv_path = write_rows(&mut out, &grid_keys, &rows, model_dof)?;
    let dof =
        model_dof.unwrap_or_else(|| rows.iter().map(|r| r.rms_e_rad.len()).max().unwrap_or(0));
    write_long(&mut out, &grid_keys, &rows, dof)?;
    if let Some(shard) = opts.shard {
        let info = ShardInfo {
            shard,
            total_points,
            points: mine,
            fingerprint: fingerprint(opts),
            axes: opts
                .axes
                .iter()
                .map(|a| (a.param.clone(), a.values.clone()))
                .collect(),
            random: opts.random.is_some(),
            key_columns,
            out_dir: opts.out_dir.clone(),
            contents_sha256: contents.clone(),
        };
        let text = serde_json::to_string_pretty(&info).map_err(|e| WriteError {
            path: out.path(scale::SHARD_JSON),
            source: std::io::Error::other(e),
        })?;
        engine::write_text(&mut out, scale::SHARD_JSON, (text + "\n").as_bytes())?;
    }
    let heatmap = heatmap.map(|axes| {
        out.draw(SWEEP_HEATMAP_PNG, |png| {
            draw_heatmap(png, &opts.axes, axes, &rows)
        })
    });
    out.finish()?;
    let interrupted = rows
        .iter()
        .any(|r| matches!(r.status, CellStatus::Interrupted | CellStatus::Skipped));
    Ok(SweepReport {
        rows,
        csv: csv_path,
        interrupted,
        failures,
        heatmap,
    })
}

/// What identifies a baseline among a sweep's points: the SHA-256 of its
/// [`experiment::baseline_key`] (the key holds a whole config; the digest is 32 bytes).
type BaselineId = [u8; 32];

fn baseline_id(key: &str) -> BaselineId {
    use sha2::{Digest, Sha256};
    Sha256::digest(key.as_bytes()).into()
}

#[cfg(test)]
mod tests;
