//! `smfel compare`: controllers × scenarios × seeds on one model, one full run per cell (in its
//! own folder), in parallel, and the benchmark tables and figures.
//!
//! * The **default study** is every controller under every scenario kind (see
//!   [`default_scenarios`] for the magnitudes), seeds 1, 2, 3. "nominal" is the model and the
//!   config as they are: no scenario table on.
//! * A cell's config is the model's config (defaults, preset, `--config`, the study's `set`
//!   and `--set`), with `sim.controller`, `nn.seed` = the seed, the scenario's tables (their
//!   own seeds replaced by the cell's seed) and `sim.baseline = false` (the PD-alone
//!   comparison run is one of the cells already).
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

use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};

use rayon::prelude::*;
use serde::Deserialize;

use crate::config::scenario::{
    ActuatorConfig, DisturbanceConfig, FrictionConfig, ModelErrorConfig, PayloadConfig,
    SensorNoiseConfig,
};
use crate::config::{Config, ConfigError, ControllerKind, PerJoint, ScenarioConfig};
use crate::dynamics::Dynamics;
use crate::experiment::{self, PlantKind, RunError, RunOptions};
use crate::log::robustness::{RobustJoint, RobustMetrics, RobustParams};
use crate::mujoco::Model;
use crate::output::{OutputDir, OutputError};
use crate::plot::{self, CompareCurve, CompareErrors, HeatCell, HeatMap, PlotError};
use crate::robot::Robot;
use crate::scenario::DisturbanceKind;
use crate::sim::WriteError;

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

/// Every controller, in the order of the tables.
pub const CONTROLLERS: [ControllerKind; 7] = [
    ControllerKind::Pd,
    ControllerKind::Pid,
    ControllerKind::Smc,
    ControllerKind::ComputedTorque,
    ControllerKind::Integrator,
    ControllerKind::FelGradient,
    ControllerKind::Smfel,
];

/// The scenario kinds of the default study, "nominal" first.
pub const KINDS: [&str; 7] = [
    "nominal",
    "payload",
    "friction",
    "disturbance",
    "sensor_noise",
    "actuator",
    "model_error",
];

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

/// A study file (TOML): every key optional; a `[[scenario]]` with only a `name` that is one of
/// [`KINDS`] takes that kind's default magnitudes.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct StudyFile {
    controllers: Option<Vec<ControllerKind>>,
    seeds: Option<Vec<u64>>,
    #[serde(default)]
    set: Vec<String>,
    scenario: Option<Vec<toml::Table>>,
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
    pub status: String,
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
        self.status == "diverged"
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

/// The default scenario of `kind` for the arm `robot` under `config`: magnitudes relative to
/// the arm and the run (documented in the README):
///
/// * payload: half the distal link's mass, arriving at half the run (inertia grows with it);
/// * friction: damping 5 N m s/rad and friction loss 5 N m on every joint;
/// * disturbance: a step of 20 N m on every joint from half the run on;
/// * sensor_noise: σ = 1 mrad on q and 10 mrad/s on q̇, no filter;
/// * actuator: a limit of 1.2 × the largest |τ*| the reference needs per joint (when the
///   analytic model accepts the arm), a lag of 5 ms and a delay of 2 control steps;
/// * model_error: the model-based controllers believe 70 % of every link's mass and inertia.
pub fn default_scenarios(
    kind: &str,
    config: &Config,
    robot: &Robot,
    tau_star_max_nm: Option<&[f64]>,
) -> Option<ScenarioConfig> {
    let half = config.sim.duration_s / 2.0;
    let mut s = ScenarioConfig::default();
    match kind {
        "nominal" => {}
        "payload" => {
            let distal = robot.joints.last()?.body;
            s.payload = Some(PayloadConfig {
                mass_kg: 0.5 * robot.bodies[distal].mass,
                at_s: half,
                inertia_kgm2: None,
            })
        }
        "friction" => {
            s.friction = Some(FrictionConfig {
                damping: PerJoint::All(5.0),
                frictionloss_nm: PerJoint::All(5.0),
            })
        }
        "disturbance" => {
            s.disturbance = Some(DisturbanceConfig {
                kind: DisturbanceKind::Step,
                torque_nm: PerJoint::All(20.0),
                start_s: half,
                duration_s: None,
                frequency_hz: 1.0,
                seed: 1,
            })
        }
        "sensor_noise" => {
            s.sensor_noise = Some(SensorNoiseConfig {
                q_std_rad: PerJoint::All(0.001),
                dq_std_rad_s: PerJoint::All(0.01),
                cutoff_hz: None,
                seed: 1,
            })
        }
        "actuator" => {
            s.actuator = Some(ActuatorConfig {
                torque_limit_nm: tau_star_max_nm
                    .map(|t| PerJoint::Each(t.iter().map(|v| 1.2 * v).collect())),
                lag_s: 0.005,
                delay_steps: 2,
            })
        }
        "model_error" => {
            s.model_error = Some(ModelErrorConfig {
                mass_scale: PerJoint::All(0.7),
                informed: false,
            })
        }
        _ => return None,
    }
    Some(s)
}

/// The largest |τ*_j| of the reference over the run (N m), τ* = M(q_des) q̈_des + C q̇_des +
/// G − τ_passive on the analytic model; `None` when the model refuses the arm.
pub fn tau_star_max(model: &Model, config: &Config) -> Option<Vec<f64>> {
    let mut chain = experiment::analytic_model(model).ok()?;
    let robot = chain.robot().clone();
    let bound = config.bind(model.path(), &robot.joint_names()).ok()?;
    let n = robot.dof();
    let (mut q, mut dq, mut ddq, mut tau) =
        (vec![0.0; n], vec![0.0; n], vec![0.0; n], vec![0.0; n]);
    let mut max = vec![0.0f64; n];
    use crate::trajectory::Reference;
    for k in 0..config.steps() {
        let t = k as f64 * config.sim.dt_s;
        bound.reference.sample(t, &mut q, &mut dq, &mut ddq);
        chain.inverse(&q, &dq, &ddq, &mut tau);
        for j in 0..n {
            max[j] = max[j].max(tau[j].abs());
        }
    }
    Some(max)
}

/// The default study on `model` under its layered config: every controller, every kind,
/// seeds 1, 2, 3.
pub fn default_study(model: &Path, config: &Config) -> Result<Study, CompareError> {
    scenarios_by_name(model, config, &KINDS.map(String::from)).map(|scenarios| Study {
        controllers: CONTROLLERS.to_vec(),
        scenarios,
        seeds: vec![1, 2, 3],
        sets: Vec::new(),
    })
}

/// The default scenarios of these kinds on `model`.
pub fn scenarios_by_name(
    model: &Path,
    config: &Config,
    names: &[String],
) -> Result<Vec<NamedScenario>, CompareError> {
    let m = Model::from_xml(model).map_err(|e| RunError::Model(e.into()))?;
    let robot = Robot::from_model(&m).map_err(RunError::Model)?;
    let tau = tau_star_max(&m, config);
    names
        .iter()
        .map(|name| {
            default_scenarios(name, config, &robot, tau.as_deref())
                .map(|scenario| NamedScenario {
                    name: name.clone(),
                    scenario,
                })
                .ok_or_else(|| {
                    CompareError::Study(format!(
                        "unknown scenario kind `{}`; the kinds are {}",
                        crate::config::clip(name),
                        KINDS.join(", ")
                    ))
                })
        })
        .collect()
}

/// Reads a study file; what it leaves out comes from `fallback`.
pub fn read_study(
    path: &Path,
    model: &Path,
    config: &Config,
    fallback: Study,
) -> Result<Study, CompareError> {
    let origin = path.display().to_string();
    let text = std::fs::read_to_string(path)
        .map_err(|e| CompareError::Study(format!("{origin}: cannot read the study: {e}")))?;
    let value: toml::Value = toml::from_str(&text).map_err(|e| {
        CompareError::Study(format!(
            "{origin}: {}",
            crate::config::clip_message(e.message())
        ))
    })?;
    let file: StudyFile = serde_path_to_error::deserialize(value).map_err(|e| {
        CompareError::Study(format!(
            "{origin}: key `{}`: {}",
            crate::config::clip(&e.path().to_string()),
            crate::config::clip_message(e.inner().message())
        ))
    })?;
    let mut study = fallback;
    if let Some(c) = file.controllers {
        if c.is_empty() {
            return Err(CompareError::Study(format!(
                "{origin}: key `controllers`: give at least one"
            )));
        }
        study.controllers = c;
    }
    if let Some(s) = file.seeds {
        if s.is_empty() {
            return Err(CompareError::Study(format!(
                "{origin}: key `seeds`: give at least one"
            )));
        }
        study.seeds = s;
    }
    study.sets = file.set;
    if let Some(entries) = file.scenario {
        let mut scenarios = Vec::new();
        for (i, mut table) in entries.into_iter().enumerate() {
            let name = match table.remove("name") {
                Some(toml::Value::String(n)) if !n.is_empty() => n,
                _ => {
                    return Err(CompareError::Study(format!(
                        "{origin}: key `scenario[{i}].name`: every scenario needs a name (a string)"
                    )))
                }
            };
            let scenario = if table.is_empty() && KINDS.contains(&name.as_str()) {
                scenarios_by_name(model, config, std::slice::from_ref(&name))?
                    .remove(0)
                    .scenario
            } else {
                let de = toml::Value::Table(table);
                serde_path_to_error::deserialize::<_, ScenarioConfig>(de).map_err(|e| {
                    CompareError::Study(format!(
                        "{origin}: key `scenario[{i}].{}`: {}",
                        e.path(),
                        crate::config::clip_message(e.inner().message())
                    ))
                })?
            };
            scenario
                .validate(&format!("{origin}, scenario `{name}`"))
                .map_err(|source| CompareError::Config {
                    cell: format!("scenario `{name}`"),
                    source,
                })?;
            if scenarios.iter().any(|s: &NamedScenario| s.name == name) {
                return Err(CompareError::Study(format!(
                    "{origin}: scenario `{name}` is given twice"
                )));
            }
            scenarios.push(NamedScenario { name, scenario });
        }
        if scenarios.is_empty() {
            return Err(CompareError::Study(format!(
                "{origin}: key `scenario`: give at least one"
            )));
        }
        study.scenarios = scenarios;
    }
    Ok(study)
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

/// [`compare`] with `run_cell` running each cell (tests use it to make a cell fail).
pub fn compare_with(
    opts: &CompareOptions,
    stop: &AtomicBool,
    tick: &(dyn Fn() + Sync),
    run_cell: &RunCell<'_>,
) -> Result<CompareReport, CompareError> {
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
    // Every cell's config, resolved and validated before anything runs.
    let mut cells = Vec::new();
    for named in &study.scenarios {
        for &controller in &study.controllers {
            for &seed in &study.seeds {
                let label = format!(
                    "cell {} / {} / seed {seed}",
                    named.name,
                    controller_name(controller)
                );
                // The cell's controller is set after loading (below), so that a config with
                // `[nn.robust]` for the smfel cells loads for the others too.
                let mut cell_sets = sets.clone();
                cell_sets.push(format!("nn.seed={seed}"));
                cell_sets.push("sim.baseline=false".into());
                let cfg_err = |source| CompareError::Config {
                    cell: label.clone(),
                    source,
                };
                let (mut config, preset) =
                    Config::load_for_model(&opts.model, opts.config.as_deref(), &cell_sets)
                        .map_err(cfg_err)?;
                let given = config.scenario.active();
                if !given.is_empty() {
                    // Each cell's scenario is the study's: one from the config or --set would
                    // be replaced without a word.
                    return Err(CompareError::Study(format!(
                        "{}: [scenario.{}] is set, but compare gives every cell the study's \
                         scenario; put it into a study file (--study) as a named scenario",
                        config.origin,
                        given.join("], [scenario.")
                    )));
                }
                config.scenario = seeded(&named.scenario, seed);
                config.sim.controller = controller;
                if controller != ControllerKind::Smfel {
                    // The robust variants belong to law (10); the other cells run without
                    // them, and record that.
                    config.nn.robust = None;
                }
                config.validate(&config.origin.clone()).map_err(cfg_err)?;
                let folder = opts.out_dir.join("cells").join(format!(
                    "{}__{}__seed{seed}",
                    folder_safe(&named.name),
                    controller_name(controller)
                ));
                cells.push((named.name.clone(), controller, seed, config, preset, folder));
            }
        }
    }
    plot::ensure_font()?;
    let m = Model::from_xml(&opts.model).map_err(|e| RunError::Model(e.into()))?;
    let dof = Robot::from_model(&m).map_err(RunError::Model)?.dof();
    let mut out = OutputDir::open(&opts.out_dir, &OUTPUTS, opts.force)?;
    if !opts.force {
        for (.., folder) in &cells {
            for file in experiment::OUTPUTS {
                let path = folder.join(file);
                if std::fs::symlink_metadata(&path).is_ok() {
                    return Err(OutputError::Exists { path }.into());
                }
            }
        }
    }
    let results: Vec<Cell> = cells
        .into_par_iter()
        .map(|(scenario, controller, seed, config, preset, folder)| {
            let mut cell = Cell {
                controller,
                scenario,
                seed,
                folder: folder.clone(),
                status: "skipped".into(),
                reason: None,
                joints: Vec::new(),
                saturation_share: None,
                trace: Vec::new(),
                input_error: false,
            };
            if stop.load(Ordering::Relaxed) {
                cell.reason = Some("interrupted before it started".into());
                return cell;
            }
            let run = RunOptions {
                model: opts.model.clone(),
                config,
                preset,
                out_dir: folder,
                force: opts.force,
                plant: opts.plant,
                plots: opts.cell_plots,
            };
            let mut metrics = RobustMetrics::new(metrics_params(&run, opts), dof);
            let result = catch_unwind(AssertUnwindSafe(|| run_cell(&run, stop, &mut metrics)));
            match result {
                Ok(Ok(summary)) => {
                    cell.status = summary.status.name().into();
                    if let crate::sim::Status::Diverged { reason, t_s, .. } = &summary.status {
                        cell.reason = Some(format!("at t = {t_s} s: {reason}"));
                    }
                    cell.saturation_share = summary.scenarios.and_then(|s| s.saturation_share);
                    cell.joints = metrics.finish();
                    cell.trace = metrics.trace().to_vec();
                }
                Ok(Err(e)) => {
                    cell.input_error = matches!(
                        e,
                        RunError::Config(_) | RunError::Model(_) | RunError::Incompatible { .. }
                    );
                    cell.status = "failed".into();
                    cell.reason = Some(e.to_string());
                }
                Err(_) => {
                    cell.status = "failed".into();
                    cell.reason = Some("internal error (a bug in smfel): the run panicked".into());
                }
            }
            tick();
            cell
        })
        .collect();

    let summary = summarise(&opts.study, &results, opts.threshold_rad);
    let table = markdown(&opts.study, &summary, opts.threshold_rad);
    let csv_path = out.path(COMPARE_CSV);
    let (file, _) = out.create(COMPARE_CSV)?;
    write_long(file, &csv_path, &results)?;
    let sum_path = out.path(SUMMARY_CSV);
    let (file, _) = out.create(SUMMARY_CSV)?;
    write_summary(file, &sum_path, &summary)?;
    let md_path = out.path(TABLE_MD);
    let (mut file, _) = out.create(TABLE_MD)?;
    {
        use std::io::Write;
        let err = |source| WriteError {
            path: md_path.clone(),
            source,
        };
        file.write_all(table.as_bytes()).map_err(err)?;
        file.sync_all().map_err(err)?;
    }
    let mut figure_errors = Vec::new();
    for (name, draw) in [(ERRORS_PNG, 0), (HEATMAP_PNG, 1)] {
        let drawn = out
            .create(name)
            .map_err(|e| e.to_string())
            .and_then(|(_, tmp)| {
                if draw == 0 {
                    draw_errors(&tmp, &opts.study, &results)
                } else {
                    draw_heatmap(&tmp, &opts.study, &summary)
                }
                .map_err(|e| e.to_string())
            });
        if let Err(reason) = drawn {
            out.discard(name);
            figure_errors.push(format!("{name}: {reason}"));
        }
    }
    out.finish()?;
    let interrupted = results
        .iter()
        .any(|c| c.status == "interrupted" || c.status == "skipped");
    Ok(CompareReport {
        cells: results,
        summary,
        table,
        interrupted,
        out_dir: opts.out_dir.clone(),
        figure_errors,
    })
}

fn metrics_params(run: &RunOptions, opts: &CompareOptions) -> RobustParams {
    let c = &run.config;
    RobustParams {
        transient_s: c.metrics.transient_s,
        dt_s: c.sim.dt_s,
        settle_band_rad: opts.settle_band_rad,
        trace_every: (c.steps() / 500).max(1),
        steps: c.steps(),
    }
}

fn mean(v: &[f64]) -> Option<f64> {
    (!v.is_empty()).then(|| v.iter().sum::<f64>() / v.len() as f64)
}

fn worst(v: &[f64]) -> Option<f64> {
    v.iter().copied().reduce(f64::max)
}

/// The summary rows, scenario-major, then controllers in study order.
pub fn summarise(study: &Study, cells: &[Cell], threshold_rad: f64) -> Vec<SummaryRow> {
    let mut rows = Vec::new();
    for named in &study.scenarios {
        let start = rows.len();
        for &controller in &study.controllers {
            let mine: Vec<&Cell> = cells
                .iter()
                .filter(|c| c.scenario == named.name && c.controller == controller)
                .collect();
            let done: Vec<&Cell> = mine
                .iter()
                .copied()
                .filter(|c| c.status == "completed")
                .collect();
            let rms: Vec<f64> = done.iter().filter_map(|c| c.max_rms_e()).collect();
            let maxe: Vec<f64> = done.iter().filter_map(|c| c.max_abs_e()).collect();
            let ok = done
                .iter()
                .filter(|c| c.max_rms_e().is_some_and(|e| e <= threshold_rad))
                .count();
            rows.push(SummaryRow {
                scenario: named.name.clone(),
                controller,
                seeds: mine.len(),
                completed: done.len(),
                diverged: mine.iter().filter(|c| c.diverged()).count(),
                success_rate: if mine.is_empty() {
                    0.0
                } else {
                    ok as f64 / mine.len() as f64
                },
                mean_rms_e_rad: mean(&rms),
                worst_rms_e_rad: worst(&rms),
                mean_max_abs_e_rad: mean(&maxe),
                worst_max_abs_e_rad: worst(&maxe),
                relative_rms: None,
            });
        }
        let best = rows[start..]
            .iter()
            .filter(|r| r.completed == r.seeds && r.seeds > 0)
            .filter_map(|r| r.mean_rms_e_rad)
            .filter(|v| *v > 0.0)
            .reduce(f64::min);
        for r in &mut rows[start..] {
            r.relative_rms = match (r.mean_rms_e_rad, best) {
                (Some(v), Some(b)) => Some(v / b),
                _ => None,
            };
        }
    }
    rows
}

fn num(v: Option<f64>) -> String {
    v.map_or(String::new(), |v| {
        let mut b = ryu::Buffer::new();
        b.format(v).to_string()
    })
}

/// The columns of `compare.csv`.
pub const LONG_COLUMNS: [&str; 20] = [
    "controller",
    "scenario",
    "seed",
    "joint",
    "status",
    "diverged",
    "rms_e_rad",
    "max_abs_e_rad",
    "iae_rad_s",
    "ise_rad2_s",
    "itae_rad_s2",
    "max_abs_tau_nm",
    "effort_nm2_s",
    "energy_j",
    "smoothness_nm",
    "tau_c_share",
    "settling_time_s",
    "saturation_share",
    "folder",
    "reason",
];

fn csv_io(path: &Path) -> impl Fn(csv::Error) -> WriteError + '_ {
    move |e| WriteError {
        path: path.to_path_buf(),
        source: match e.into_kind() {
            csv::ErrorKind::Io(io) => io,
            other => std::io::Error::other(format!("{other:?}")),
        },
    }
}

fn finish_csv(w: csv::Writer<std::fs::File>, path: &Path) -> Result<(), WriteError> {
    let err = |source| WriteError {
        path: path.to_path_buf(),
        source,
    };
    let file = w
        .into_inner()
        .map_err(|e| err(std::io::Error::other(e.to_string())))?;
    file.sync_all().map_err(err)
}

fn write_long(file: std::fs::File, path: &Path, cells: &[Cell]) -> Result<(), WriteError> {
    let mut w = csv::Writer::from_writer(file);
    let io = csv_io(path);
    w.write_record(LONG_COLUMNS).map_err(&io)?;
    for c in cells {
        let joints: Vec<Option<&RobustJoint>> = if c.joints.is_empty() {
            vec![None]
        } else {
            c.joints.iter().map(Some).collect()
        };
        for (j, m) in joints.iter().enumerate() {
            let f = |g: fn(&RobustJoint) -> Option<f64>| num(m.and_then(g));
            let sat = c.saturation_share.as_ref().and_then(|s| s.get(j).copied());
            let record = [
                controller_name(c.controller).to_string(),
                c.scenario.clone(),
                c.seed.to_string(),
                if m.is_some() {
                    (j + 1).to_string()
                } else {
                    String::new()
                },
                c.status.clone(),
                c.diverged().to_string(),
                f(|m| m.rms_e_rad),
                f(|m| m.max_abs_e_rad),
                f(|m| m.iae_rad_s),
                f(|m| m.ise_rad2_s),
                f(|m| m.itae_rad_s2),
                f(|m| m.max_abs_tau_nm),
                f(|m| m.effort_nm2_s),
                f(|m| m.energy_j),
                f(|m| m.smoothness_nm),
                f(|m| m.tau_c_share),
                f(|m| m.settling_time_s),
                num(sat),
                c.folder.display().to_string(),
                c.reason.clone().unwrap_or_default(),
            ];
            w.write_record(&record).map_err(&io)?;
        }
    }
    finish_csv(w, path)
}

/// The columns of `compare_summary.csv`.
pub const SUMMARY_COLUMNS: [&str; 11] = [
    "scenario",
    "controller",
    "seeds",
    "completed",
    "diverged",
    "success_rate",
    "mean_rms_e_rad",
    "worst_rms_e_rad",
    "mean_max_abs_e_rad",
    "worst_max_abs_e_rad",
    "relative_rms",
];

fn write_summary(file: std::fs::File, path: &Path, rows: &[SummaryRow]) -> Result<(), WriteError> {
    let mut w = csv::Writer::from_writer(file);
    let io = csv_io(path);
    w.write_record(SUMMARY_COLUMNS).map_err(&io)?;
    for r in rows {
        w.write_record([
            r.scenario.clone(),
            controller_name(r.controller).into(),
            r.seeds.to_string(),
            r.completed.to_string(),
            r.diverged.to_string(),
            num(Some(r.success_rate)),
            num(r.mean_rms_e_rad),
            num(r.worst_rms_e_rad),
            num(r.mean_max_abs_e_rad),
            num(r.worst_max_abs_e_rad),
            num(r.relative_rms),
        ])
        .map_err(&io)?;
    }
    finish_csv(w, path)
}

/// The summary as a Markdown table: one row per controller, one column per scenario; a cell
/// reads "mean RMS e (mrad) · worst · success", `DIVERGED k/n` when cells diverged.
pub fn markdown(study: &Study, rows: &[SummaryRow], threshold_rad: f64) -> String {
    let mut s = format!(
        "max-joint RMS e after the transient, mrad: mean over {} seed{} / worst; success = \
         completed with RMS e <= {} mrad\n\n",
        study.seeds.len(),
        if study.seeds.len() == 1 { "" } else { "s" },
        threshold_rad * 1e3
    );
    s += "| controller |";
    for n in &study.scenarios {
        s += &format!(" {} |", n.name);
    }
    s += "\n|---|";
    for _ in &study.scenarios {
        s += "---|";
    }
    s += "\n";
    for &c in &study.controllers {
        s += &format!("| {} |", controller_name(c));
        for n in &study.scenarios {
            let r = rows
                .iter()
                .find(|r| r.scenario == n.name && r.controller == c);
            let text = match r {
                None => "".into(),
                Some(r) => {
                    let mut t = match (r.mean_rms_e_rad, r.worst_rms_e_rad) {
                        (Some(m), Some(w)) => format!("{:.3} / {:.3}", m * 1e3, w * 1e3),
                        _ => "n/a".into(),
                    };
                    if r.diverged > 0 {
                        t += &format!(" DIVERGED {}/{}", r.diverged, r.seeds);
                    } else if r.completed < r.seeds {
                        t += &format!(" ({}/{} ran)", r.completed, r.seeds);
                    }
                    t += &format!(" · {:.0} %", r.success_rate * 100.0);
                    t
                }
            };
            s += &format!(" {text} |");
        }
        s += "\n";
    }
    s
}

fn draw_errors(png: &Path, study: &Study, cells: &[Cell]) -> Result<(), PlotError> {
    let seed = study.seeds[0];
    let panels = study
        .scenarios
        .iter()
        .map(|n| {
            let curves = study
                .controllers
                .iter()
                .filter_map(|&c| {
                    cells
                        .iter()
                        .find(|x| x.scenario == n.name && x.controller == c && x.seed == seed)
                        .map(|x| CompareCurve {
                            label: if x.diverged() {
                                format!("{} (diverged)", controller_name(c))
                            } else {
                                controller_name(c).to_string()
                            },
                            points: &x.trace,
                        })
                })
                .collect();
            (n.name.clone(), curves)
        })
        .collect();
    plot::compare_errors(
        png,
        &CompareErrors {
            title: &format!("tracking error ‖e(t)‖ per scenario, seed {seed}"),
            y_label: "‖e‖ (rad)",
            panels,
        },
    )
}

fn draw_heatmap(png: &Path, study: &Study, rows: &[SummaryRow]) -> Result<(), PlotError> {
    let cells: Vec<Vec<HeatCell>> = study
        .controllers
        .iter()
        .map(|&c| {
            study
                .scenarios
                .iter()
                .map(|n| {
                    let r = rows
                        .iter()
                        .find(|r| r.scenario == n.name && r.controller == c);
                    HeatCell {
                        value: r.and_then(|r| r.relative_rms),
                        note: r.and_then(|r| {
                            (r.diverged > 0)
                                .then(|| format!("{}/{} diverged", r.diverged, r.seeds))
                                .or_else(|| {
                                    r.mean_rms_e_rad.map(|v| format!("{:.2} mrad", v * 1e3))
                                })
                        }),
                    }
                })
                .collect()
        })
        .collect();
    let y: Vec<String> = study
        .controllers
        .iter()
        .map(|&c| controller_name(c).to_string())
        .collect();
    let x: Vec<String> = study.scenarios.iter().map(|n| n.name.clone()).collect();
    plot::heatmap(
        png,
        &HeatMap {
            title: "mean RMS e relative to the scenario's best controller (1 = best)",
            x_label: "scenario",
            x_ticks: &x,
            y_label: "controller",
            y_ticks: &y,
            cells: &cells,
        },
    )
}
