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
//!   joined by `;`, and each key also has a column of its own, named by the key.
//! * When exactly two keys other than `nn.seed` take several values, `sweep_heatmap.png` maps
//!   them: per cell, the mean over the other points (the seeds) of the max-over-joints RMS e
//!   after the transient, on a log colour scale.
//! * A point that fails, or panics, is a `failed` row with its message in `error`; the other
//!   points run and `sweep.csv` holds every row.
//! * The sweep folder is an [`OutputDir`]: locked for the whole sweep (a second sweep into it
//!   is refused), `sweep.csv` protected by `force` and staged, renamed into place at the end.
//! * The PD-alone baseline is computed once per sweep (per shard) for all the points that share
//!   it (same model, plant, gains, reference, duration and metric definitions:
//!   [`experiment::baseline_key`]): by the first point that needs it, after its own loop.
//! * Random search, shards and their merge: see [`scale`].

use std::collections::{HashMap, HashSet};
use std::io::Write;
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;
use std::sync::{Arc, OnceLock};

use rayon::prelude::*;

use crate::config::layers::set_value;
use crate::config::{clip, Config, ConfigError};
use crate::experiment::{
    self, BaselineEnd, BaselinePlan, PlantKind, RunError, RunOptions, RunReport,
};
use crate::output::{OutputDir, OutputError};
use crate::plot::{self, PlotError};
use crate::sim::WriteError;

pub mod check;
pub mod compare;
pub mod scale;

pub use self::scale::{RandomRange, RandomSearch, Shard, ShardInfo};

/// The sweep's table, in the sweep folder.
pub const SWEEP_CSV: &str = "sweep.csv";

/// The heat map of a two-key grid, in the sweep folder.
pub const SWEEP_HEATMAP_PNG: &str = "sweep_heatmap.png";

/// The key that `--seeds` sweeps; it is not a heat-map axis (the map averages over it).
pub const SEED_KEY: &str = "nn.seed";

/// One key of a sweep and its values.
#[derive(Debug, Clone, PartialEq)]
pub struct SweepAxis {
    /// The dotted key, e.g. `nn.alpha`.
    pub param: String,
    /// Its values, as `--set` would take them.
    pub values: Vec<String>,
}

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

/// One row of `sweep.csv` (empty cells where a metric does not exist). Per-joint metrics
/// have one entry per joint; the CSV numbers them `rms_e1_rad, rms_e2_rad, …`.
#[derive(Debug, Clone, PartialEq)]
#[allow(missing_docs)]
pub struct SweepRow {
    /// The point: each key with its value as given, in axis order.
    pub point: Vec<(String, String)>,
    pub param: String,
    pub value: String,
    pub status: String,
    pub rows: u64,
    pub rms_e_rad: Vec<Option<f64>>,
    pub tau_c_share: Vec<Option<f64>>,
    pub tau_c_eliminated_from_s: Vec<Option<f64>>,
    pub hitting_time_s: Vec<Option<f64>>,
    pub condition_11_holds: Vec<Option<bool>>,
    pub pd_rms_e_rad: Vec<Option<f64>>,
    pub folder: String,
    /// Why the point failed (status `failed`); empty otherwise.
    pub error: String,
}

/// The per-joint columns of `sweep.csv`: (prefix, suffix) around the joint number.
const JOINT_COLUMNS: [(&str, &str); 6] = [
    ("rms_e", "_rad"),
    ("tau_c_share", ""),
    ("tau_c_eliminated_from", "_s"),
    ("hitting_time", "_s"),
    ("condition_11_holds", ""),
    ("pd_rms_e", "_rad"),
];

/// The header of `sweep.csv` for an arm of `dof` joints; `grid_keys` are the keys of a grid
/// of several keys (each gets a column after `value`), empty for one key.
pub fn sweep_columns(grid_keys: &[String], dof: usize) -> Vec<String> {
    let mut names: Vec<String> = vec!["param".into(), "value".into()];
    names.extend(grid_keys.iter().cloned());
    names.extend(["status".to_string(), "rows".to_string()]);
    for (prefix, suffix) in JOINT_COLUMNS {
        for j in 1..=dof {
            names.push(format!("{prefix}{j}{suffix}"));
        }
    }
    names.push("folder".into());
    names.push("error".into());
    names
}

impl SweepRow {
    /// The row's cells, in the order of [`sweep_columns`] for `dof` joints (a failed point has
    /// no per-joint values: its cells are empty); `grid` adds one cell per key.
    pub fn cells(&self, grid: bool, dof: usize) -> Vec<String> {
        let num = |v: &Option<f64>| v.map(|v| ryu::Buffer::new().format(v).to_string());
        let mut cells = vec![self.param.clone(), self.value.clone()];
        if grid {
            cells.extend(self.point.iter().map(|(_, v)| v.clone()));
        }
        cells.extend([self.status.clone(), self.rows.to_string()]);
        let padded = |mut group: Vec<String>| {
            group.resize(dof, String::new());
            group
        };
        for group in [
            &self.rms_e_rad,
            &self.tau_c_share,
            &self.tau_c_eliminated_from_s,
            &self.hitting_time_s,
        ] {
            cells.extend(padded(
                group.iter().map(|v| num(v).unwrap_or_default()).collect(),
            ));
        }
        cells.extend(padded(
            self.condition_11_holds
                .iter()
                .map(|v| v.map(|b| b.to_string()).unwrap_or_default())
                .collect(),
        ));
        cells.extend(padded(
            self.pd_rms_e_rad
                .iter()
                .map(|v| num(v).unwrap_or_default())
                .collect(),
        ));
        cells.push(self.folder.clone());
        cells.push(self.error.clone());
        cells
    }

    /// The largest RMS e after the transient over the joints, when every joint has one.
    pub fn max_rms_e_rad(&self) -> Option<f64> {
        max_over_joints(&self.rms_e_rad)
    }

    /// The row of a point that failed.
    fn failed(point: &[(String, String)], folder: &Path, error: String) -> Self {
        let (param, value) = param_and_value(point);
        SweepRow {
            point: point.to_vec(),
            param,
            value,
            status: "failed".into(),
            rows: 0,
            rms_e_rad: Vec::new(),
            tau_c_share: Vec::new(),
            tau_c_eliminated_from_s: Vec::new(),
            hitting_time_s: Vec::new(),
            condition_11_holds: Vec::new(),
            pd_rms_e_rad: Vec::new(),
            folder: folder.display().to_string(),
            error,
        }
    }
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

/// What a sweep reports.
#[derive(Debug)]
pub struct SweepReport {
    /// One row per point, in [`grid_points`] order; failed points included.
    pub rows: Vec<SweepRow>,
    /// Where `sweep.csv` is.
    pub csv: PathBuf,
    /// Whether a signal stopped any run.
    pub interrupted: bool,
    /// The points that failed, in point order (their rows are `failed`).
    pub failures: Vec<PointFailure>,
    /// `sweep_heatmap.png` when the grid has two heat-map axes: where it is, or why it could
    /// not be drawn (the table is written either way).
    pub heatmap: Option<Result<PathBuf, String>>,
}

fn max_over_joints(values: &[Option<f64>]) -> Option<f64> {
    if values.is_empty() {
        return None;
    }
    values
        .iter()
        .try_fold(f64::NEG_INFINITY, |m, v| v.map(|v| m.max(v)))
}

/// The `param` and `value` cells of a point: the keys and the values joined by `;`.
fn param_and_value(point: &[(String, String)]) -> (String, String) {
    let join = |f: fn(&(String, String)) -> &str| point.iter().map(f).collect::<Vec<_>>().join(";");
    (join(|p| p.0.as_str()), join(|p| p.1.as_str()))
}

/// The longest folder name taken from a point (bytes; file systems allow 255).
const MAX_FOLDER_NAME: usize = 200;

fn folder_name(param: &str, value: &str) -> String {
    point_folder_name(&[(param.to_string(), value.to_string())])
}

/// The sanitized `KEY=VALUE` parts of a point, joined by `,`.
fn point_folder_name(point: &[(String, String)]) -> String {
    let sanitize = |part: String| -> String {
        part.chars()
            .map(|c| {
                if c.is_ascii_alphanumeric() || "=.-_".contains(c) {
                    c
                } else {
                    '_'
                }
            })
            .collect()
    };
    point
        .iter()
        .map(|(k, v)| sanitize(format!("{k}={v}")))
        .collect::<Vec<_>>()
        .join(",")
        .chars()
        .take(MAX_FOLDER_NAME)
        .collect()
}

/// One folder name per value, no two alike (also on a case-insensitive file system): the
/// sanitized `PARAM=VALUE` when no other value gives the same name, else, for the second and
/// later values in value order, that name with `-2`, `-3`, … (skipping any other value's name).
pub fn folder_names(param: &str, values: &[String]) -> Vec<String> {
    unique_names(values.iter().map(|v| folder_name(param, v)).collect())
}

/// One folder name per point of a grid, as [`folder_names`] does for one key: the sanitized
/// `KEY=VALUE` parts joined by `,`, with `-2`, `-3`, … on later points that give the same name.
pub fn point_folder_names(points: &[Vec<(String, String)>]) -> Vec<String> {
    unique_names(points.iter().map(|p| point_folder_name(p)).collect())
}

fn unique_names(bases: Vec<String>) -> Vec<String> {
    let key = |name: &str| name.to_lowercase();
    let all: HashSet<String> = bases.iter().map(|b| key(b)).collect();
    let mut taken = HashSet::new();
    bases
        .iter()
        .map(|base| {
            if taken.insert(key(base)) {
                return base.clone();
            }
            (2u64..)
                .map(|k| format!("{base}-{k}"))
                .find(|name| !all.contains(&key(name)) && taken.insert(key(name)))
                .expect("an unused suffix exists")
        })
        .collect()
}

/// Refuses two values that are the same TOML value, naming both.
fn refuse_duplicates(param: &str, values: &[String]) -> Result<(), SweepError> {
    let mut seen: HashMap<String, &str> = HashMap::new();
    for value in values {
        let parsed = set_value(value).to_string();
        if let Some(first) = seen.get(&parsed) {
            return Err(SweepError::Duplicate {
                param: param.to_string(),
                first: clip(first),
                second: clip(value),
                parsed: clip(&parsed),
            });
        }
        seen.insert(parsed, value);
    }
    Ok(())
}

fn row_of(point: &[(String, String)], folder: &Path, summary: &crate::report::Summary) -> SweepRow {
    let m = &summary.metrics;
    let th = summary.theorem.as_ref();
    let base = summary.baseline.as_ref().map(|b| &b.metrics);
    let n = m.len();
    let (param, value) = param_and_value(point);
    SweepRow {
        point: point.to_vec(),
        param,
        value,
        status: summary.status.name().to_string(),
        rows: summary.rows,
        rms_e_rad: m.iter().map(|j| j.rms_e_after_rad).collect(),
        tau_c_share: m.iter().map(|j| j.tau_c_share_after).collect(),
        tau_c_eliminated_from_s: m.iter().map(|j| j.tau_c_eliminated_from_s).collect(),
        hitting_time_s: m.iter().map(|j| j.hitting_time_s).collect(),
        condition_11_holds: (0..n)
            .map(|j| th.and_then(|t| t.get(j)).map(|t| t.condition_11_holds))
            .collect(),
        pd_rms_e_rad: (0..n)
            .map(|j| base.and_then(|b| b.get(j)).and_then(|b| b.rms_e_after_rad))
            .collect(),
        folder: folder.display().to_string(),
        error: String::new(),
    }
}

fn panic_message(payload: &(dyn std::any::Any + Send)) -> String {
    payload
        .downcast_ref::<&str>()
        .map(|s| s.to_string())
        .or_else(|| payload.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "a panic without a message".into())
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

/// Every point of the grid, the first axis outermost: each key with its value, in axis order.
pub fn grid_points(axes: &[SweepAxis]) -> Vec<Vec<(String, String)>> {
    let mut points = vec![Vec::new()];
    for axis in axes {
        points = points
            .into_iter()
            .flat_map(|point: Vec<(String, String)>| {
                axis.values.iter().map(move |v| {
                    let mut next = point.clone();
                    next.push((axis.param.clone(), v.clone()));
                    next
                })
            })
            .collect();
    }
    points
}

/// The values of `--seeds`: an inclusive range `A..B` (`1..5`) or a comma-separated list of
/// non-negative integers.
pub fn seed_values(spec: &str) -> Result<Vec<String>, SweepError> {
    let bad = || {
        SweepError::Usage(format!(
            "--seeds `{}` must be a range such as 1..5 or a list such as 1,2,3",
            clip(spec)
        ))
    };
    let int = |s: &str| s.trim().parse::<u64>().map_err(|_| bad());
    let seeds: Vec<u64> = match spec.split_once("..") {
        Some((a, b)) => {
            let (a, b) = (int(a)?, int(b.strip_prefix('=').unwrap_or(b))?);
            if a > b || b - a >= MAX_SEEDS {
                return Err(bad());
            }
            (a..=b).collect()
        }
        None => spec.split(',').map(int).collect::<Result<_, _>>()?,
    };
    Ok(seeds.iter().map(u64::to_string).collect())
}

/// The most seeds a `--seeds` range may give (a typo such as `1..50000` is refused).
const MAX_SEEDS: u64 = 10_000;

/// Refuses an empty or malformed axis, a key given twice, and a key inside another (`nn` and
/// `nn.alpha`): the same point would run twice.
fn check_axes(axes: &[SweepAxis]) -> Result<(), SweepError> {
    if axes.is_empty() {
        return Err(SweepError::Usage("--param needs at least one key".into()));
    }
    for (i, axis) in axes.iter().enumerate() {
        if axis.values.is_empty() {
            return Err(SweepError::Usage(format!(
                "--values of {} needs at least one value",
                clip(&axis.param)
            )));
        }
        if axis.param.is_empty() || axis.param.contains('=') {
            return Err(SweepError::Usage(format!(
                "--param `{}` must be a dotted key such as nn.alpha",
                clip(&axis.param)
            )));
        }
        for other in &axes[..i] {
            let (a, b) = (&other.param, &axis.param);
            let inside = |x: &str, y: &str| x.starts_with(&format!("{y}."));
            if a == b || inside(a, b) || inside(b, a) {
                return Err(SweepError::Usage(format!(
                    "--param {} and --param {} set the same key; give each key once (--seeds \
                     is the key {SEED_KEY})",
                    clip(a),
                    clip(b)
                )));
            }
        }
        refuse_duplicates(&axis.param, &axis.values)?;
    }
    Ok(())
}

/// The point as `KEY=VALUE` parts, for messages (one key: its value alone, as before grids).
fn point_label(point: &[(String, String)]) -> String {
    match point {
        [(_, v)] => v.clone(),
        _ => point
            .iter()
            .map(|(k, v)| format!("{k}={v}"))
            .collect::<Vec<_>>()
            .join(","),
    }
}

/// The two axes of the heat map: the keys other than [`SEED_KEY`] with several values, when
/// there are exactly two.
fn heatmap_axes(axes: &[SweepAxis]) -> Option<(usize, usize)> {
    let varying: Vec<usize> = (0..axes.len())
        .filter(|&i| axes[i].param != SEED_KEY && axes[i].values.len() > 1)
        .collect();
    match varying[..] {
        [a, b] => Some((a, b)),
        _ => None,
    }
}

/// Draws the heat map of `rows` (in [`grid_points`] order) over axes `a` (rows of the map)
/// and `b` (columns).
fn draw_heatmap(
    png: &Path,
    axes: &[SweepAxis],
    (a, b): (usize, usize),
    rows: &[SweepRow],
) -> Result<(), PlotError> {
    let (na, nb) = (axes[a].values.len(), axes[b].values.len());
    // Which cell each point falls in: its index along axis a and along axis b.
    let strides: Vec<usize> = (0..axes.len())
        .map(|i| axes[i + 1..].iter().map(|x| x.values.len()).product())
        .collect();
    let mut sums = vec![vec![(0.0, 0usize, 0usize); nb]; na];
    for (k, row) in rows.iter().enumerate() {
        let (i, j) = ((k / strides[a]) % na, (k / strides[b]) % nb);
        let cell = &mut sums[i][j];
        cell.2 += 1;
        if let (true, Some(e)) = (row.status == "completed", row.max_rms_e_rad()) {
            cell.0 += e;
            cell.1 += 1;
        }
    }
    let cells: Vec<Vec<plot::HeatCell>> = sums
        .iter()
        .map(|line| {
            line.iter()
                .map(|&(sum, ok, all)| plot::HeatCell {
                    value: (ok > 0).then(|| sum / ok as f64 * 1e3),
                    note: (ok < all).then(|| format!("{ok}/{all} runs")),
                })
                .collect()
        })
        .collect();
    let seeds = axes
        .iter()
        .find(|x| x.param == SEED_KEY)
        .map_or(1, |x| x.values.len());
    // The keys held at one value, named in the title.
    let fixed: Vec<String> = axes
        .iter()
        .filter(|x| x.param != SEED_KEY && x.values.len() == 1)
        .map(|x| format!("{}={}", x.param, x.values[0]))
        .collect();
    let fixed = if fixed.is_empty() {
        String::new()
    } else {
        format!(", {}", fixed.join(", "))
    };
    plot::heatmap(
        png,
        &plot::HeatMap {
            title: &format!(
                "max-joint RMS e after the transient (mrad), mean of {seeds} seed{}{fixed}",
                if seeds == 1 { "" } else { "s" }
            ),
            y_label: &axes[a].param,
            y_ticks: &axes[a].values,
            x_label: &axes[b].param,
            x_ticks: &axes[b].values,
            cells: &cells,
        },
    )
}

/// Every point of the sweep in order: the random points (if any) crossed with the grid.
pub fn sweep_points(opts: &SweepOptions) -> Result<Vec<Vec<(String, String)>>, SweepError> {
    let Some(random) = &opts.random else {
        check_axes(&opts.axes)?;
        return Ok(grid_points(&opts.axes));
    };
    random.check()?;
    if !opts.axes.is_empty() {
        check_axes(&opts.axes)?;
    }
    let keys: Vec<&str> = random
        .ranges
        .iter()
        .map(|r| r.param.as_str())
        .chain(opts.axes.iter().map(|a| a.param.as_str()))
        .collect();
    for (i, a) in keys.iter().enumerate() {
        for b in &keys[..i] {
            let inside = |x: &str, y: &str| x.starts_with(&format!("{y}."));
            if a == b || inside(a, b) || inside(b, a) {
                return Err(SweepError::Usage(format!(
                    "--range/--param {} and {} set the same key; give each key once (--seeds \
                     is the key {SEED_KEY})",
                    clip(b),
                    clip(a)
                )));
            }
        }
    }
    let grid = grid_points(&opts.axes);
    Ok(random
        .points()
        .into_iter()
        .flat_map(|r| {
            grid.iter().map(move |g| {
                let mut p = r.clone();
                p.extend(g.iter().cloned());
                p
            })
        })
        .collect())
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

/// [`sweep`] with `run_point` running each point with its baseline plan (tests use it to make
/// a point fail), and `progress` told after each point.
pub fn sweep_with(
    opts: &SweepOptions,
    stop: &AtomicBool,
    progress: &(dyn Fn(usize, usize) + Sync),
    run_point: impl Fn(&RunOptions, &AtomicBool, BaselinePlan) -> Result<RunReport, RunError> + Sync,
) -> Result<SweepReport, SweepError> {
    let all_points = sweep_points(opts)?;
    let total_points = all_points.len();
    let mine: Vec<usize> = (0..total_points)
        .filter(|&i| opts.shard.is_none_or(|s| s.owns(i)))
        .collect();
    // Folder names come from the whole sweep, so a shard names its points as one machine would.
    let all_names = point_folder_names(&all_points);
    let points: Vec<Vec<(String, String)>> = mine.iter().map(|&i| all_points[i].clone()).collect();
    let names: Vec<String> = mine.iter().map(|&i| all_names[i].clone()).collect();
    let mut configs = Vec::with_capacity(points.len());
    for point in &points {
        let mut sets = opts.sets.clone();
        sets.extend(point.iter().map(|(k, v)| format!("{k}={v}")));
        let (config, preset) = Config::load_for_model(&opts.model, opts.config.as_deref(), &sets)
            .map_err(|source| SweepError::Config {
            value: clip(&point_label(point)),
            source,
        })?;
        configs.push((point.clone(), config, preset));
    }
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
    let mut out = OutputDir::open(
        &table_dir,
        &[SWEEP_CSV, SWEEP_HEATMAP_PNG, scale::SHARD_JSON],
        opts.force,
    )?;
    // A point's results would refuse that point only once the others ran: refused up front.
    if !opts.force {
        for name in &names {
            for file in experiment::OUTPUTS {
                let path = opts.out_dir.join(name).join(file);
                if std::fs::symlink_metadata(&path).is_ok() {
                    return Err(OutputError::Exists { path }.into());
                }
            }
        }
    }

    let runs: Vec<(Vec<(String, String)>, RunOptions)> = configs
        .into_iter()
        .zip(names)
        .map(|((point, config, preset), name)| {
            let run = RunOptions {
                model: opts.model.clone(),
                config,
                preset,
                out_dir: opts.out_dir.join(name),
                force: opts.force,
                plant: opts.plant,
                plots: opts.plots,
            };
            (point, run)
        })
        .collect();
    let baselines = shared_baselines(&runs);
    let done = std::sync::atomic::AtomicUsize::new(0);
    let count = runs.len();
    let results: Vec<(SweepRow, Option<PointFailure>)> = runs
        .into_par_iter()
        .map(|(point, run)| {
            let folder = run.out_dir.clone();
            let plan = experiment::baseline_key(&run)
                .and_then(|key| baselines.get(&key).cloned())
                .map_or(BaselinePlan::Run, BaselinePlan::Once);
            // One point's panic must not lose the others' rows.
            let result = catch_unwind(AssertUnwindSafe(|| run_point(&run, stop, plan)));
            let n = done.fetch_add(1, std::sync::atomic::Ordering::Relaxed) + 1;
            progress(n, count);
            let error = match result {
                Ok(Ok(report)) => return (row_of(&point, &folder, &report.summary), None),
                Ok(Err(e)) => PointError::Run(e),
                Err(payload) => PointError::Panic(panic_message(payload.as_ref())),
            };
            let row = SweepRow::failed(&point, &folder, error.to_string());
            let failure = PointFailure {
                value: point_label(&point),
                folder,
                error,
            };
            (row, Some(failure))
        })
        .collect();

    let (rows, failures): (Vec<SweepRow>, Vec<Option<PointFailure>>) = results.into_iter().unzip();
    let failures: Vec<PointFailure> = failures.into_iter().flatten().collect();
    let csv_path = out.path(SWEEP_CSV);
    let (file, _) = out.create(SWEEP_CSV)?;
    let key_columns = opts.axes.len() > 1 || opts.random.is_some();
    let grid_keys: Vec<String> = if key_columns {
        all_points
            .first()
            .map(|p| p.iter().map(|(k, _)| k.clone()).collect())
            .unwrap_or_default()
    } else {
        Vec::new()
    };
    // The table has every joint's columns even when no point ran (an empty shard, every point
    // failed), so that shards merge into what one machine writes.
    let model_dof = crate::mujoco::Model::from_xml(&opts.model)
        .ok()
        .and_then(|m| crate::robot::Robot::from_model(&m).ok())
        .map(|r| r.dof());
    write_rows(file, &csv_path, &grid_keys, &rows, model_dof)?;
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
        };
        let json_path = out.path(scale::SHARD_JSON);
        let (mut file, _) = out.create(scale::SHARD_JSON)?;
        let text = serde_json::to_string_pretty(&info).map_err(|e| WriteError {
            path: json_path.clone(),
            source: std::io::Error::other(e),
        })?;
        file.write_all((text + "\n").as_bytes())
            .and_then(|()| file.sync_all())
            .map_err(|source| WriteError {
                path: json_path,
                source,
            })?;
    }
    let heatmap = heatmap.map(|axes| {
        let drawn = out
            .create(SWEEP_HEATMAP_PNG)
            .map_err(|e| e.to_string())
            .and_then(|(_, tmp)| {
                draw_heatmap(&tmp, &opts.axes, axes, &rows).map_err(|e| e.to_string())
            });
        match drawn {
            Ok(()) => Ok(out.path(SWEEP_HEATMAP_PNG)),
            Err(reason) => {
                out.discard(SWEEP_HEATMAP_PNG);
                Err(reason)
            }
        }
    });
    out.finish()?;
    let interrupted = rows.iter().any(|r| r.status == "interrupted");
    Ok(SweepReport {
        rows,
        csv: csv_path,
        interrupted,
        failures,
        heatmap,
    })
}

/// One shared baseline per [`experiment::baseline_key`] among `runs`, computed by the first
/// point that needs it (after its own loop) and used by the others.
fn shared_baselines(
    runs: &[(Vec<(String, String)>, RunOptions)],
) -> HashMap<String, Arc<OnceLock<BaselineEnd>>> {
    runs.iter()
        .filter_map(|(_, run)| experiment::baseline_key(run))
        .map(|key| (key, Arc::new(OnceLock::new())))
        .collect()
}

/// Joins the tables of the shards in `dirs` (`OUT/shard-K-of-N`) into `out/sweep.csv`, rows in
/// point order, and draws the heat map when the sweep has one: the files one machine running
/// the whole sweep into `out` would have written. `out` must be the shards' sweep folder.
pub fn merge(dirs: &[PathBuf], out: &Path, force: bool) -> Result<SweepReport, SweepError> {
    let shards = scale::read_shards(dirs)?;
    let info = &shards.parts[0].0;
    scale::check_out_dir(info, out)?;
    let text = shards.merged()?;
    let axes = scale::axes_of(info);
    let heatmap = if info.random {
        None
    } else {
        heatmap_axes(&axes)
    };
    if heatmap.is_some() {
        plot::ensure_font()?;
    }
    let mut dir = OutputDir::open(out, &[SWEEP_CSV, SWEEP_HEATMAP_PNG], force)?;
    let csv_path = dir.path(SWEEP_CSV);
    let (mut file, _) = dir.create(SWEEP_CSV)?;
    file.write_all(text.as_bytes())
        .and_then(|()| file.sync_all())
        .map_err(|source| WriteError {
            path: csv_path.clone(),
            source,
        })?;
    let rows =
        read_rows(&text).map_err(|e| SweepError::Usage(format!("{}: {e}", csv_path.display())))?;
    let heatmap = heatmap.map(|axes_ab| {
        let drawn = dir
            .create(SWEEP_HEATMAP_PNG)
            .map_err(|e| e.to_string())
            .and_then(|(_, tmp)| {
                draw_heatmap(&tmp, &axes, axes_ab, &rows).map_err(|e| e.to_string())
            });
        match drawn {
            Ok(()) => Ok(dir.path(SWEEP_HEATMAP_PNG)),
            Err(reason) => {
                dir.discard(SWEEP_HEATMAP_PNG);
                Err(reason)
            }
        }
    });
    dir.finish()?;
    let interrupted = rows.iter().any(|r| r.status == "interrupted");
    Ok(SweepReport {
        rows,
        csv: csv_path,
        interrupted,
        failures: Vec::new(),
        heatmap,
    })
}

/// The rows of a `sweep.csv` text, as far as the heat map and the printed table need them.
fn read_rows(text: &str) -> Result<Vec<SweepRow>, String> {
    let mut reader = csv::Reader::from_reader(text.as_bytes());
    let header = reader.headers().map_err(|e| e.to_string())?.clone();
    let col = |name: &str| header.iter().position(|h| h == name);
    let joints = |prefix: &str, suffix: &str| -> Vec<usize> {
        (1..)
            .map_while(|j| col(&format!("{prefix}{j}{suffix}")))
            .collect()
    };
    let (rms, share, pd, elim) = (
        joints("rms_e", "_rad"),
        joints("tau_c_share", ""),
        joints("pd_rms_e", "_rad"),
        joints("tau_c_eliminated_from", "_s"),
    );
    let (param, value, status, rows_col, folder, error) = (
        col("param"),
        col("value"),
        col("status"),
        col("rows"),
        col("folder"),
        col("error"),
    );
    let mut out = Vec::new();
    for record in reader.records() {
        let r = record.map_err(|e| e.to_string())?;
        let get = |c: Option<usize>| c.and_then(|c| r.get(c)).unwrap_or("").to_string();
        let nums = |cols: &[usize]| -> Vec<Option<f64>> {
            cols.iter()
                .map(|&c| r.get(c).and_then(|v| v.parse().ok()))
                .collect()
        };
        let (p, v) = (get(param), get(value));
        out.push(SweepRow {
            point: p
                .split(';')
                .zip(v.split(';'))
                .map(|(a, b)| (a.to_string(), b.to_string()))
                .collect(),
            param: p,
            value: v,
            status: get(status),
            rows: get(rows_col).parse().unwrap_or(0),
            rms_e_rad: nums(&rms),
            tau_c_share: nums(&share),
            tau_c_eliminated_from_s: nums(&elim),
            hitting_time_s: Vec::new(),
            condition_11_holds: Vec::new(),
            pd_rms_e_rad: nums(&pd),
            folder: get(folder),
            error: get(error),
        });
    }
    Ok(out)
}

fn write_rows(
    file: std::fs::File,
    path: &Path,
    grid_keys: &[String],
    rows: &[SweepRow],
    model_dof: Option<usize>,
) -> Result<(), WriteError> {
    let err = |source: std::io::Error| WriteError {
        path: path.to_path_buf(),
        source,
    };
    let to_io = |e: csv::Error| match e.into_kind() {
        csv::ErrorKind::Io(io) => io,
        other => std::io::Error::other(format!("{other:?}")),
    };
    let mut writer = csv::Writer::from_writer(file);
    let dof =
        model_dof.unwrap_or_else(|| rows.iter().map(|r| r.rms_e_rad.len()).max().unwrap_or(0));
    writer
        .write_record(sweep_columns(grid_keys, dof))
        .map_err(|e| err(to_io(e)))?;
    for row in rows {
        writer
            .write_record(row.cells(!grid_keys.is_empty(), dof))
            .map_err(|e| err(to_io(e)))?;
    }
    let mut file = writer
        .into_inner()
        .map_err(|e| err(std::io::Error::other(e.to_string())))?;
    file.flush().map_err(err)?;
    file.sync_all().map_err(err)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn values(v: &[&str]) -> Vec<String> {
        v.iter().map(|s| s.to_string()).collect()
    }

    #[test]
    fn folder_names_are_unique_and_keep_the_plain_name_when_they_can() {
        let names = folder_names("nn.alpha", &values(&["3_00", "3#00", "25", "3 00"]));
        assert_eq!(
            names,
            [
                "nn.alpha=3_00",
                "nn.alpha=3_00-2",
                "nn.alpha=25",
                "nn.alpha=3_00-3"
            ]
        );
        // A suffixed name never takes another value's own name, nor differs only in case.
        let names = folder_names("p", &values(&["a b", "a_b", "a_b-2", "A_B"]));
        assert_eq!(names, ["p=a_b", "p=a_b-3", "p=a_b-2", "p=A_B-4"]);
        let long = "x".repeat(1000);
        let names = folder_names("p", &values(&[&long, &format!("{long}y")]));
        assert!(names.iter().all(|n| n.len() <= MAX_FOLDER_NAME + 3));
        assert_ne!(names[0], names[1]);
    }

    #[test]
    fn grid_points_are_the_product_first_key_outermost_and_seeds_parse() {
        let axes = [
            SweepAxis {
                param: "a".into(),
                values: values(&["1", "2"]),
            },
            SweepAxis {
                param: "b".into(),
                values: values(&["x", "y", "z"]),
            },
        ];
        let points = grid_points(&axes);
        assert_eq!(points.len(), 6);
        assert_eq!(
            points[1],
            [("a".into(), "1".into()), ("b".into(), "y".into())]
        );
        assert_eq!(
            points[3],
            [("a".into(), "2".into()), ("b".into(), "x".into())]
        );
        assert_eq!(
            point_folder_names(&points[..1]),
            ["a=1,b=x"],
            "parts joined by a comma"
        );
        assert_eq!(
            seed_values("1..5").unwrap(),
            values(&["1", "2", "3", "4", "5"])
        );
        assert_eq!(seed_values("3,1").unwrap(), values(&["3", "1"]));
        for bad in ["5..1", "a..b", "1..", "-1", "", "0..100000"] {
            assert!(seed_values(bad).is_err(), "{bad}");
        }
        let key_twice = |a: &str, b: &str| {
            check_axes(&[
                SweepAxis {
                    param: a.into(),
                    values: values(&["1"]),
                },
                SweepAxis {
                    param: b.into(),
                    values: values(&["2"]),
                },
            ])
        };
        assert!(key_twice("nn.alpha", "nn.alpha").is_err());
        assert!(key_twice("nn", "nn.alpha").is_err());
        key_twice("nn.alpha", "nn.alphabet").unwrap();
    }

    #[test]
    fn duplicates_are_the_same_toml_value() {
        for dup in [
            &["300", "300"][..],
            &["300", "3_00"],
            &["'pd'", "\"pd\""],
            &["1", " 1"],
        ] {
            let err = refuse_duplicates("k", &values(dup))
                .unwrap_err()
                .to_string();
            assert!(
                err.contains(dup[0].trim()) && err.contains("same value"),
                "{err}"
            );
        }
        refuse_duplicates("k", &values(&["300", "300.0", "3#00", "'300'"])).unwrap();
    }

    #[test]
    fn a_point_that_panics_is_a_failed_row_and_the_others_are_kept() {
        let dir = tempfile::tempdir().unwrap();
        let model = PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/models/two_link.xml"));
        let opts = SweepOptions {
            model,
            config: None,
            sets: vec!["sim.duration_s=0.2".into(), "sim.baseline=false".into()],
            axes: vec![SweepAxis {
                param: "nn.alpha".into(),
                values: values(&["100", "200", "300"]),
            }],
            out_dir: dir.path().join("sweep"),
            force: false,
            plant: PlantKind::Mujoco,
            plots: false,
            random: None,
            shard: None,
        };
        let report = sweep_with(
            &opts,
            &AtomicBool::new(false),
            &|_, _| {},
            |run, stop, plan| {
                if run.out_dir.ends_with("nn.alpha=200") {
                    panic!("injected failure");
                }
                experiment::run_with(run, stop, &mut (), plan)
            },
        )
        .unwrap();
        let status: Vec<&str> = report.rows.iter().map(|r| r.status.as_str()).collect();
        assert_eq!(status, ["completed", "failed", "completed"]);
        assert!(report.rows[1].error.contains("injected failure"));
        assert_eq!(report.failures.len(), 1);
        assert!(matches!(report.failures[0].error, PointError::Panic(_)));
        let text = std::fs::read_to_string(&report.csv).unwrap();
        assert_eq!(text.lines().count(), 4, "{text}");
        assert!(text.lines().nth(2).unwrap().contains(",failed,"), "{text}");
    }
}
