//! `smfel compare`: controllers × scenarios × seeds on one model, one full run per cell (in its
//! own folder), in parallel, and the benchmark tables and figures.
//!
//! * The **default study** is every controller under every scenario kind (see
//!   [`default_scenarios`] for the magnitudes), seeds 1, 2, 3. "nominal" is the model and the
//!   config as they are: no scenario table on.
//! * A cell's config is the model's config (defaults, preset, `--config`, the study's `set`
//!   and `--set`), with `sim.controller`, `nn.seed` = the seed, the scenario's tables (their
//!   own seeds replaced by the cell's seed) and `sim.baseline = false` (the PD-alone
//!   comparison run is one of the cells already); its trajectory is logged every 10 ms
//!   unless a layer chose `log.every` or `log.trajectory` ([`engine::decimate_cell_log`]).
//! * `compare.csv`: one row per controller × scenario × seed × joint, the figures of
//!   [`crate::log::robustness`] after `metrics.transient_s`, the cell's status, whether it
//!   diverged, and the actuators' saturation share when that scenario is on. A diverged cell
//!   keeps the figures of the steps it ran, marked `diverged = true`.
//! * `compare_summary.csv`: one row per scenario × controller over the seeds: the mean and the
//!   worst (largest) over the seeds of the max-over-joints RMS e and max |e|, the number of
//!   diverged cells, the success rate (a cell succeeds when it completed and its
//!   max-over-joints RMS e ≤ [`CompareOptions::threshold_rad`]), and the mean RMS relative to
//!   the best controller of the scenario (the smallest mean over controllers whose seeds all
//!   completed).
//! * `compare_table.md`: the same as a Markdown table (printed by the CLI).
//! * `compare_errors.png`: ‖e(t)‖ per scenario, all controllers overlaid (the first seed);
//!   `compare_heatmap.png`: controller × scenario, coloured by the relative RMS.
//! * A signal stops the study: the cells already finished (and the one in progress, marked
//!   interrupted) are kept and the tables are written with them; the others are `skipped`.

use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;

use super::engine::{self, CellStatus, OnStop, Outcome};
use crate::config::{Config, ConfigError, ControllerKind, ScenarioConfig};
use crate::experiment::{self, PlantKind, RunError, RunOptions};
use crate::log::robustness::{RobustJoint, RobustMetrics, RobustParams};
use crate::mujoco::Model;
use crate::output::{OutputDir, OutputError, StudyLock};
use crate::plot::{self, PlotError};
use crate::robot::Robot;
use crate::scenario::NAMES;
use crate::sim::WriteError;

mod default_study;
pub mod leaderboard;
pub mod levels;
mod tables;

pub use self::default_study::{
    default_scenarios, default_study, read_study, scenarios_by_name, tau_star_max, DEFAULT_PRESETS,
};
pub use self::levels::{
    compare_levels, compare_levels_with, criteria, level_map, level_study, merge_levels,
    LevelOptions, LevelPoint, LevelReport, DEFAULT_LEVELS,
};
use self::tables::{draw_errors, draw_heatmap, write_long, write_summary};
pub use self::tables::{is_number_column, markdown, summarise, LONG_COLUMNS, SUMMARY_COLUMNS};

/// The long table.
pub const COMPARE_CSV: &str = "compare.csv";
/// The per-scenario summary across seeds.
pub const SUMMARY_CSV: &str = "compare_summary.csv";
/// The summary as Markdown.
pub const TABLE_MD: &str = "compare_table.md";
/// Error over time per scenario.
pub const ERRORS_PNG: &str = "compare_errors.png";
/// Controller × scenario heat map.
pub const HEATMAP_PNG: &str = "compare_heatmap.png";
/// Every file of the study folder.
pub const OUTPUTS: [&str; 5] = [COMPARE_CSV, SUMMARY_CSV, TABLE_MD, ERRORS_PNG, HEATMAP_PNG];

/// The built-in controllers in the order of the tables: the classical ones first, the
/// learning ones after them, the paper's scheme last.
const TABLE_ORDER: [&str; 7] = [
    "pd",
    "pid",
    "smc",
    "computed_torque",
    "integrator",
    "fel_gradient",
    "smfel",
];

/// Every registered controller ([`crate::config::registry`]), in the order of the tables: the
/// built-in ones in their table order, then any other (a user's, or a built-in added later)
/// in the order of registration. The default study runs them all.
pub fn controllers() -> Vec<ControllerKind> {
    let names = crate::config::registry::names();
    TABLE_ORDER
        .iter()
        .copied()
        .filter(|n| names.contains(n))
        .chain(names.iter().copied().filter(|n| !TABLE_ORDER.contains(n)))
        .filter_map(ControllerKind::from_name)
        .collect()
}

/// The scenario kinds of the default study, "nominal" (no scenario) first, then
/// [`crate::scenario::NAMES`], then the registered scenarios that take part in it
/// ([`crate::config::registry::ScenarioEntry::in_default_study`]).
pub fn kinds() -> Vec<&'static str> {
    let registered = crate::config::registry::scenario_names()
        .into_iter()
        .filter(|name| crate::config::registry::scenario(name).is_some_and(|e| e.in_study()));
    std::iter::once("nominal")
        .chain(NAMES.iter().copied())
        .chain(registered)
        .collect()
}

/// A controller's name as the config writes it.
pub fn controller_name(kind: ControllerKind) -> &'static str {
    kind.name()
}

/// A named scenario of a study.
#[derive(Debug, Clone, PartialEq)]
pub struct NamedScenario {
    /// Its name (a folder and a table column).
    pub name: String,
    /// Its tables.
    pub scenario: ScenarioConfig,
}

/// What a study runs.
#[derive(Debug, Clone, PartialEq)]
pub struct Study {
    /// The controllers, in table order.
    pub controllers: Vec<ControllerKind>,
    /// The scenarios, in table order.
    pub scenarios: Vec<NamedScenario>,
    /// The seeds.
    pub seeds: Vec<u64>,
    /// `--set` overrides of every cell, before the command line's.
    pub sets: Vec<String>,
}

/// A study that cannot run.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum CompareError {
    /// The study file or a flag is wrong.
    #[error("{0}")]
    Study(String),
    /// A cell's config is invalid.
    #[error("{cell}: {source}")]
    Config {
        /// The cell.
        cell: String,
        /// The error, naming the key.
        source: ConfigError,
    },
    /// The model or the config cannot be used.
    #[error(transparent)]
    Run(#[from] RunError),
    /// A signal came while the cells were being checked, before any ran: nothing written.
    #[error("study interrupted while its cells were checked; nothing ran or was written")]
    Interrupted,
    /// A cell's run could not start (found before any cell runs).
    #[error("{cell}: {source}")]
    Cell {
        /// The cell.
        cell: String,
        /// Why its run could not start.
        source: RunError,
    },
    /// The study folder cannot be used.
    #[error(transparent)]
    OutputDir(#[from] OutputError),
    /// A table could not be written.
    #[error(transparent)]
    Output(#[from] WriteError),
    /// The figures' font is missing.
    #[error(transparent)]
    Plot(#[from] PlotError),
}

/// Everything a study needs.
#[derive(Debug, Clone)]
pub struct CompareOptions {
    /// The MJCF model.
    pub model: PathBuf,
    /// A config file layered over the model's preset.
    pub config: Option<PathBuf>,
    /// `--set` overrides.
    pub sets: Vec<String>,
    /// What to run.
    pub study: Study,
    /// The study folder.
    pub out_dir: PathBuf,
    /// Overwrite results.
    pub force: bool,
    /// The plant.
    pub plant: PlantKind,
    /// Draw every cell's Fig. 4 and 5 too.
    pub cell_plots: bool,
    /// Success threshold on a cell's max-over-joints RMS e after the transient (rad).
    pub threshold_rad: f64,
    /// Half-width of the settling band (rad).
    pub settle_band_rad: f64,
}

/// The default success threshold (rad): 10 mrad ≈ 0.57°.
pub const DEFAULT_THRESHOLD_RAD: f64 = 0.01;
/// The default settling band (rad).
pub const DEFAULT_SETTLE_BAND_RAD: f64 = 0.01;

/// One cell's result.
#[derive(Debug, Clone)]
pub struct Cell {
    /// The controller.
    pub controller: ControllerKind,
    /// The scenario's name.
    pub scenario: String,
    /// The seed.
    pub seed: u64,
    /// The run's folder.
    pub folder: PathBuf,
    /// completed, diverged, interrupted, output_failed, failed (could not run), skipped (a
    /// signal came first).
    pub status: CellStatus,
    /// Why it failed or diverged.
    pub reason: Option<String>,
    /// The figures per joint (empty when it did not run).
    pub joints: Vec<RobustJoint>,
    /// The actuators' saturation share per joint, with that scenario.
    pub saturation_share: Option<Vec<f64>>,
    /// The decimated ‖e‖ trace.
    pub trace: Vec<(f64, f64)>,
    /// Whether it failed on its input (the model or the config, e.g. a scenario the plant
    /// cannot model), not on an output.
    pub input_error: bool,
}

impl Cell {
    /// Whether the run diverged.
    pub fn diverged(&self) -> bool {
        self.status == CellStatus::Diverged
    }
    /// The largest RMS e over the joints (rad).
    pub fn max_rms_e(&self) -> Option<f64> {
        max_of(self.joints.iter().map(|j| j.rms_e_rad))
    }
    /// The largest max |e| over the joints (rad).
    pub fn max_abs_e(&self) -> Option<f64> {
        max_of(self.joints.iter().map(|j| j.max_abs_e_rad))
    }
}

fn max_of(values: impl Iterator<Item = Option<f64>>) -> Option<f64> {
    values.fold(None, |m, v| match (m, v) {
        (Some(a), Some(b)) => Some(if b.is_nan() { b } else { a.max(b) }),
        (None, v) | (v, None) => v,
    })
}

/// A scenario × controller row of the summary.
#[derive(Debug, Clone)]
pub struct SummaryRow {
    /// The scenario.
    pub scenario: String,
    /// The controller.
    pub controller: ControllerKind,
    /// Cells (seeds) in the study.
    pub seeds: usize,
    /// Cells that completed.
    pub completed: usize,
    /// Cells that diverged.
    pub diverged: usize,
    /// Completed cells within the threshold, over all cells.
    pub success_rate: f64,
    /// Mean over the completed cells of the max-joint RMS e (rad).
    pub mean_rms_e_rad: Option<f64>,
    /// Worst (largest) of them (rad).
    pub worst_rms_e_rad: Option<f64>,
    /// Mean of the max-joint max |e| (rad).
    pub mean_max_abs_e_rad: Option<f64>,
    /// Worst of them (rad).
    pub worst_max_abs_e_rad: Option<f64>,
    /// Mean RMS relative to the scenario's best controller.
    pub relative_rms: Option<f64>,
}

/// What a study reports.
#[derive(Debug)]
pub struct CompareReport {
    /// Every cell, controller-major within scenario-major order.
    pub cells: Vec<Cell>,
    /// The summary rows.
    pub summary: Vec<SummaryRow>,
    /// The Markdown table.
    pub table: String,
    /// Whether a signal stopped it.
    pub interrupted: bool,
    /// The study folder.
    pub out_dir: PathBuf,
    /// Figures that could not be drawn, with why.
    pub figure_errors: Vec<String>,
}

/// `scenario` with its noise seeds set to `seed`.
fn seeded(scenario: &ScenarioConfig, seed: u64) -> ScenarioConfig {
    let mut s = scenario.clone();
    if let Some(d) = &mut s.disturbance {
        d.seed = seed;
    }
    if let Some(n) = &mut s.sensor_noise {
        n.seed = seed;
    }
    // A registered scenario with a `seed` key is seeded the same way.
    for table in s.registered.values_mut() {
        if let (Some(toml::Value::Integer(old)), Ok(seed)) =
            (table.get_mut("seed"), i64::try_from(seed))
        {
            *old = seed;
        }
    }
    s
}

fn folder_safe(s: &str) -> String {
    s.chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '_' || c == '-' {
                c
            } else {
                '_'
            }
        })
        .collect()
}

/// Runs a study. `tick` is called once per finished cell (the CLI's progress bar).
pub fn compare(
    opts: &CompareOptions,
    stop: &AtomicBool,
    tick: &(dyn Fn() + Sync),
) -> Result<CompareReport, CompareError> {
    compare_with(opts, stop, tick, &|run, stop, extra| {
        experiment::run(run, stop, extra).map(|r| r.summary)
    })
}

type RunCell<'a> = dyn Fn(&RunOptions, &AtomicBool, &mut RobustMetrics) -> Result<crate::report::Summary, RunError>
    + Sync
    + 'a;

/// [`compare`], refused before anything is written or runs when its estimated run time
/// ([`Estimate`](super::budget::Estimate) of every cell on rayon's threads) is above
/// `max_hours` (`smfel compare --max-hours`, a day by default).
pub fn compare_within(
    opts: &CompareOptions,
    max_hours: f64,
    stop: &AtomicBool,
    tick: &(dyn Fn() + Sync),
) -> Result<CompareReport, CompareError> {
    compare_limited(opts, Some(max_hours), stop, tick, &|run, stop, extra| {
        experiment::run(run, stop, extra).map(|r| r.summary)
    })
}

/// [`compare`] with `run_cell` running each cell (tests use it to make a cell fail).
pub fn compare_with(
    opts: &CompareOptions,
    stop: &AtomicBool,
    tick: &(dyn Fn() + Sync),
    run_cell: &RunCell<'_>,
) -> Result<CompareReport, CompareError> {
    compare_limited(opts, None, stop, tick, run_cell)
}

/// [`compare_with`], refused when estimated above `max_hours` (none: no limit).
fn compare_limited(
    opts: &CompareOptions,
    max_hours: Option<f64>,
    stop: &AtomicBool,
    tick: &(dyn Fn() + Sync),
    run_cell: &RunCell<'_>,
) -> Result<CompareReport, CompareError> {
    let plan = Plan {
        outputs: &OUTPUTS,
        tables_dir: opts.out_dir.clone(),
        owns: &|_| true,
        last_sets: &[],
        shard_of: None,
    };
    let Ran {
        cells: results,
        mut out,
        lock: _study,
        ..
    } = run_study(opts, &plan, max_hours, stop, tick, run_cell)?;
    let summary = summarise(&opts.study, &results, opts.threshold_rad);
    let table = markdown(&opts.study, &summary, opts.threshold_rad);
    write_long(&mut out, &results)?;
    write_summary(&mut out, &summary)?;
    engine::write_text(&mut out, TABLE_MD, table.as_bytes())?;
    let mut figure_errors = Vec::new();
    let errors = out.draw(ERRORS_PNG, |png| draw_errors(png, &opts.study, &results));
    let heatmap = out.draw(HEATMAP_PNG, |png| draw_heatmap(png, &opts.study, &summary));
    for (name, drawn) in [(ERRORS_PNG, errors), (HEATMAP_PNG, heatmap)] {
        if let Err(reason) = drawn {
            figure_errors.push(format!("{name}: {reason}"));
        }
    }
    out.finish()?;
    let interrupted = results
        .iter()
        .any(|c| matches!(c.status, CellStatus::Interrupted | CellStatus::Skipped));
    Ok(CompareReport {
        cells: results,
        summary,
        table,
        interrupted,
        out_dir: opts.out_dir.clone(),
        figure_errors,
    })
}

/// How a study's cells run and where its tables go: the plain study, or a level study (or
/// one shard of it).
struct Plan<'a> {
    /// The files of the tables' folder, the table with a `folder` column first.
    outputs: &'a [&'static str],
    /// Where the tables go: the study folder, or a shard's folder in it.
    tables_dir: PathBuf,
    /// Whether this run owns cell `i` (a shard's cells; every cell otherwise).
    owns: &'a (dyn Fn(usize) -> bool + Sync),
    /// `--set`s of every cell after all the others.
    last_sets: &'a [String],
    /// The identity the shards of one study share their lock under; none: exclusive.
    shard_of: Option<&'a str>,
}

/// A study's cells, run, and its tables' folder, open and locked, for the tables to be written.
struct Ran {
    /// The owned cells, in cell order.
    cells: Vec<Cell>,
    /// Their numbers.
    indices: Vec<usize>,
    /// The tables' folder (staged until it finishes).
    out: OutputDir,
    /// Held until the tables are written.
    lock: StudyLock,
}

/// A preset's name in a controller's: letters, digits, `_` and `-`.
fn preset_name_ok(name: &str) -> bool {
    !name.is_empty()
        && name
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-')
}

/// The preset file `NAME.toml` of a `BASE+NAME` controller for `model`: in `configs/` beside
/// the model's `models/` folder (this repository's layout), beside the model, or in
/// `./configs/`; the first that is a file.
pub fn preset_file(model: &Path, name: &str) -> Option<PathBuf> {
    if !preset_name_ok(name) {
        return None;
    }
    let file = format!("{name}.toml");
    let mut candidates = Vec::new();
    if let Some(dir) = model.parent() {
        if dir.file_name().is_some_and(|d| d == "models") {
            let parent = dir.parent().unwrap_or(Path::new(""));
            candidates.push(parent.join("configs").join(&file));
        }
        candidates.push(dir.join(&file));
    }
    candidates.push(Path::new("configs").join(&file));
    candidates.into_iter().find(|p| p.is_file())
}

/// The controller a study's entry runs and the `--set`s of its preset: `BASE+PRESET` (e.g.
/// `smfel+robust`) is the registered controller BASE with [`preset_file`] PRESET layered
/// over the cell's config, as `--set`s before the study's and the command line's (so a
/// `--set` wins over the preset, and the preset over a `--config` file); any other entry is
/// itself, with none.
pub fn preset_of(
    kind: ControllerKind,
    model: &Path,
) -> Result<(ControllerKind, Vec<String>), CompareError> {
    let Some((base, preset)) = kind.name().split_once('+') else {
        return Ok((kind, Vec::new()));
    };
    let bad = |why: String| {
        CompareError::Study(format!(
            "controller `{}`: {why}",
            crate::config::clip(kind.name())
        ))
    };
    let base_kind = ControllerKind::from_name(base).ok_or_else(|| {
        bad(format!(
            "`{}` is not a registered controller; the controllers are {}",
            crate::config::clip(base),
            controllers()
                .iter()
                .map(|k| k.name())
                .collect::<Vec<_>>()
                .join(", ")
        ))
    })?;
    let path = preset_file(model, preset).ok_or_else(|| {
        bad(format!(
            "no preset file {}.toml in configs/ (beside models/, beside the model, or in the \
             working directory)",
            crate::config::clip(preset)
        ))
    })?;
    crate::output::check_regular_file(&path, crate::config::layers::MAX_CONFIG_BYTES)
        .map_err(|e| bad(format!("{}: {e}", path.display())))?;
    let text =
        std::fs::read_to_string(&path).map_err(|e| bad(format!("{}: {e}", path.display())))?;
    let table: toml::Table = toml::from_str(&text).map_err(|e| {
        bad(format!(
            "{}: {}",
            path.display(),
            crate::config::clip_message(e.message())
        ))
    })?;
    let sets = crate::config::layers::leaves(&table)
        .into_iter()
        .map(|(key, v)| format!("{key}={v}"))
        .collect();
    Ok((base_kind, sets))
}

/// A controller of `--controllers` by name: a registered one, or a preset `BASE+PRESET`
/// ([`preset_of`]), shown under that name in every table.
pub fn parse_controller(name: &str, model: &Path) -> Result<ControllerKind, CompareError> {
    if let Some(k) = ControllerKind::from_name(name) {
        return Ok(k);
    }
    if name.contains('+') {
        // A name the command line gave, kept for the process (a few bytes per entry).
        let kind = ControllerKind::unregistered(Box::leak(name.to_string().into_boxed_str()));
        preset_of(kind, model)?;
        return Ok(kind);
    }
    let names: Vec<&str> = controllers().iter().map(|k| k.name()).collect();
    let near = crate::config::keys::nearest(name, names.iter().copied())
        .map(|n| format!("; did you mean `{n}`?"))
        .unwrap_or_default();
    Err(CompareError::Study(format!(
        "--controllers: unknown controller `{}`; the controllers are {} (or BASE+PRESET, e.g. \
         smfel+robust){near}",
        crate::config::clip(name),
        names.join(", ")
    )))
}

/// Checks a study, runs the cells `plan` owns and opens its tables' folder.
fn run_study(
    opts: &CompareOptions,
    plan: &Plan<'_>,
    max_hours: Option<f64>,
    stop: &AtomicBool,
    tick: &(dyn Fn() + Sync),
    run_cell: &RunCell<'_>,
) -> Result<Ran, CompareError> {
    let study = &opts.study;
    if study.controllers.is_empty() || study.scenarios.is_empty() || study.seeds.is_empty() {
        return Err(CompareError::Study(
            "a study needs at least one controller, one scenario and one seed".into(),
        ));
    }
    // Every cell has its own folder: a controller, seed or scenario given twice (or two
    // scenario names that make the same folder name) would run one cell twice or collide.
    let mut seen = std::collections::BTreeSet::new();
    for c in &study.controllers {
        if !seen.insert(controller_name(*c).to_string()) {
            return Err(CompareError::Study(format!(
                "controllers: `{}` is given twice",
                controller_name(*c)
            )));
        }
    }
    let mut seen = std::collections::BTreeSet::new();
    for seed in &study.seeds {
        if !seen.insert(*seed) {
            return Err(CompareError::Study(format!("seeds: {seed} is given twice")));
        }
    }
    let mut seen = std::collections::BTreeMap::new();
    for named in &study.scenarios {
        if let Some(other) = seen.insert(folder_safe(&named.name), &named.name) {
            return Err(CompareError::Study(format!(
                "scenario names `{}` and `{}` make the same folder name `{}`; rename one",
                crate::config::clip(other),
                crate::config::clip(&named.name),
                folder_safe(&named.name)
            )));
        }
    }
    let mut sets = study.sets.clone();
    sets.extend(opts.sets.iter().cloned());
    // Each controller's own controller and preset `--set`s, found once.
    let presets = study
        .controllers
        .iter()
        .map(|&c| preset_of(c, &opts.model))
        .collect::<Result<Vec<_>, _>>()?;
    // Cell `i` (scenarios outermost, then controllers, then seeds): its scenario's name, its
    // controller, its seed and its run, resolved and validated. Made from `i` alone, so no
    // list of the cells' configs is kept: each is checked and dropped, and made again when
    // its run starts.
    let (nc, ns) = (study.controllers.len(), study.seeds.len());
    let total = study.scenarios.len() * nc * ns;
    let label_of = |i: usize| {
        let (named, controller, seed) = (
            &study.scenarios[i / (nc * ns)],
            study.controllers[(i / ns) % nc],
            study.seeds[i % ns],
        );
        (named, controller, seed)
    };
    let folder_of = |i: usize| {
        let (named, controller, seed) = label_of(i);
        opts.out_dir.join("cells").join(format!(
            "{}__{}__seed{seed}",
            folder_safe(&named.name),
            controller_name(controller)
        ))
    };
    let resolve = |i: usize| -> Result<RunOptions, CompareError> {
        let (named, controller, seed) = label_of(i);
        let label = format!(
            "cell {} / {} / seed {seed}",
            named.name,
            controller_name(controller)
        );
        // The cell's controller is set after loading (below), so that a config with
        // `[nn.robust]` for the smfel cells loads for the others too.
        let (base, preset_sets) = &presets[(i / ns) % nc];
        let mut cell_sets = preset_sets.clone();
        cell_sets.extend(sets.iter().cloned());
        cell_sets.push(format!("nn.seed={seed}"));
        cell_sets.push("sim.baseline=false".into());
        cell_sets.extend(plan.last_sets.iter().cloned());
        let cfg_err = |source| CompareError::Config {
            cell: label.clone(),
            source,
        };
        let (mut config, preset) =
            Config::load_for_model(&opts.model, opts.config.as_deref(), &cell_sets)
                .map_err(cfg_err)?;
        let given = config.scenario.active();
        if !given.is_empty() {
            // Each cell's scenario is the study's: one from the config or --set would be
            // replaced without a word.
            return Err(CompareError::Study(format!(
                "{}: [scenario.{}] is set, but compare gives every cell the study's scenario; \
                 put it into a study file (--study) as a named scenario",
                config.origin,
                given.join("], [scenario.")
            )));
        }
        config.scenario = seeded(&named.scenario, seed);
        config.sim.controller = *base;
        if *base != ControllerKind::Smfel {
            // The robust variants belong to law (10); the other cells run without them, and
            // record that.
            config.nn.robust = None;
        }
        // Rows every 10 ms unless a layer chose `log.every` or `log.trajectory`.
        engine::decimate_cell_log(&mut config, &opts.model, opts.config.as_deref(), &cell_sets)
            .map_err(cfg_err)?;
        config.validate(&config.origin.clone()).map_err(cfg_err)?;
        Ok(RunOptions {
            model: opts.model.clone(),
            config,
            preset,
            out_dir: folder_of(i),
            force: opts.force,
            plant: opts.plant,
            plots: opts.cell_plots,
        })
    };
    // Every cell's config, resolved and validated before anything runs; only the estimate's
    // sum is kept.
    let owned: Vec<usize> = (0..total).filter(|&i| (plan.owns)(i)).collect();
    let mut steps = 0u64;
    for &i in &owned {
        if stop.load(std::sync::atomic::Ordering::Relaxed) {
            return Err(CompareError::Interrupted);
        }
        let run = resolve(i)?;
        // Built up to its loop before anything runs: a cell that could not start (no [pd]
        // for a model without a preset, a scenario the plant cannot model) refuses the
        // study here, on stderr, not as a failed row after the others.
        engine::preflight(&run).map_err(|source| {
            let (named, controller, seed) = label_of(i);
            CompareError::Cell {
                cell: format!(
                    "cell {} / {} / seed {seed}",
                    named.name,
                    controller_name(controller)
                ),
                source,
            }
        })?;
        steps = steps.saturating_add(run.config.steps());
    }
    plot::ensure_font()?;
    let m = Model::from_xml(&opts.model).map_err(|e| RunError::Model(e.into()))?;
    let dof = Robot::from_model(&m).map_err(RunError::Model)?.dof();
    if let Some(max_hours) = max_hours {
        // Estimated from the cells' resolved configs, before anything is written or runs
        // (compare runs no baselines).
        super::budget::Estimate::from_steps(
            owned.len(),
            steps,
            dof,
            super::budget::study_threads(),
        )
        .check(max_hours, "study", "--max-hours")
        .map_err(CompareError::Study)?;
    }
    // Held for as long as the tables may be written: a run into a cell's folder, or another
    // study into this folder, is refused meanwhile, naming the holder.
    let lock = crate::output::lock_study(&opts.out_dir, plan.shard_of)?;
    let out = OutputDir::open(&plan.tables_dir, plan.outputs, opts.force)?;
    let owned_folders = || owned.iter().map(|&i| folder_of(i));
    engine::refuse_existing_results(owned_folders(), opts.force)?;
    let cells_dir = opts.out_dir.join("cells");
    let table = out.path(plan.outputs[0]);
    if opts.force {
        // The previous table's cells that this study will not run.
        engine::remove_unlisted_runs(&table, &cells_dir, owned_folders())?;
    }
    // The previous table (and a shard's merged one) no longer lists a cell this study is
    // about to rerun.
    let mut tables = vec![table];
    if plan.tables_dir != opts.out_dir {
        tables.push(opts.out_dir.join(plan.outputs[0]));
    }
    engine::retire_tables(tables, &cells_dir, owned_folders())?;
    // Each cell's run resolves its config again when it starts; what is kept is its figures.
    let outcomes = engine::run_cells(owned.clone(), stop, OnStop::Skip, &|_, _| tick(), |i| {
        let run = resolve(i).map_err(|e| {
            let input = matches!(e, CompareError::Config { .. } | CompareError::Study(_));
            (e.to_string(), input)
        })?;
        let c = &run.config;
        let mut metrics =
            RobustMetrics::new(metrics_params(&run, opts), dof, c.sim.dt_s, c.steps());
        match run_cell(&run, stop, &mut metrics) {
            Ok(summary) => Ok((ran(summary), metrics)),
            Err(e) => {
                let input = matches!(
                    e,
                    RunError::Config(_) | RunError::Model(_) | RunError::Incompatible { .. }
                );
                Err((e.to_string(), input))
            }
        }
    });
    let results: Vec<Cell> = outcomes
        .into_iter()
        .zip(&owned)
        .map(|(outcome, &i)| {
            let (named, controller, seed) = label_of(i);
            let mut cell = Cell {
                controller,
                scenario: named.name.clone(),
                seed,
                folder: folder_of(i),
                status: CellStatus::Skipped,
                reason: None,
                joints: Vec::new(),
                saturation_share: None,
                trace: Vec::new(),
                input_error: false,
            };
            match outcome {
                Outcome::Ran(((status, reason, saturation_share), metrics)) => {
                    cell.status = status;
                    cell.reason = reason;
                    cell.saturation_share = saturation_share;
                    cell.joints = metrics.finish();
                    cell.trace = metrics.trace().to_vec();
                }
                Outcome::Failed((reason, input_error)) => {
                    cell.input_error = input_error;
                    cell.status = CellStatus::Failed;
                    cell.reason = Some(reason);
                }
                Outcome::Panicked(_) => {
                    cell.status = CellStatus::Failed;
                    cell.reason = Some("internal error (a bug in smfel): the run panicked".into());
                }
                Outcome::Skipped => {
                    cell.reason = Some("interrupted before it started".into());
                }
            }
            cell
        })
        .collect();

    Ok(Ran {
        cells: results,
        indices: owned,
        out,
        lock,
    })
}

/// What a cell's table rows keep of its run's summary: its status, why it diverged, and the
/// actuators' saturation share (the summary itself, with its config, is dropped).
fn ran(summary: crate::report::Summary) -> (CellStatus, Option<String>, Option<Vec<f64>>) {
    let reason = match &summary.status {
        crate::sim::Status::Diverged { reason, t_s, .. } => {
            Some(format!("at t = {t_s} s: {reason}"))
        }
        _ => None,
    };
    let status = CellStatus::from(&summary.status);
    (
        status,
        reason,
        summary.scenarios.and_then(|s| s.saturation_share),
    )
}

fn metrics_params(run: &RunOptions, opts: &CompareOptions) -> RobustParams {
    let c = &run.config;
    RobustParams {
        transient_s: c.metrics.transient_s,
        settle_band_rad: opts.settle_band_rad,
        trace_every: (c.steps() / 500).max(1),
    }
}
