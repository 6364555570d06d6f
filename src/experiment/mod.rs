//! One experiment, end to end: model + config → plant + controller → loop → CSV, summary,
//! figures. This is what `smfel run` calls.

mod baseline;
mod observers;
mod outputs;
mod phases;
mod setup;

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};

use self::baseline::BaselineRun;
pub use self::baseline::{baseline_key, BaselineEnd, BaselinePlan};
use self::observers::Observers;
use self::outputs::{
    draw_figures, draw_network_figure, interrupted, log_states, output_failed, save,
    status_allows_figures,
};
pub use self::phases::PhasedReference;
pub use self::setup::{metrics_params, skip_idle_solver, Setup};
use crate::config::{Config, ConfigError, ControllerKind};
pub use crate::control::any::AnyController;
use crate::control::{ControlInput, ControlOutput, Controller};
use crate::log::binary::TRAJECTORY_ARROW;
use crate::log::{NetworkStats, NetworkSummary};
use crate::output::{OutputDir, OutputError};
pub use crate::plant::any::{analytic_model, AnalyticModel, AnyPlant, PlantKind};
use crate::plant::ModelError;
use crate::plot::{self, PlotData, PlotError, PlotRecorder};
use crate::report::summary::OutputState;
use crate::report::{self, Summary, TheoremCheck};
use crate::scenario::{ScenarioReport, ScenarioSet};
use crate::sim::{self, Observer, Phase, SimError, SimParams, Status, WriteError};

/// Everything a run needs.
#[derive(Debug, Clone)]
pub struct RunOptions {
    /// The MJCF model.
    pub model: PathBuf,
    /// The resolved configuration.
    pub config: Config,
    /// The model's preset that is part of `config`, if any (recorded in the summary).
    pub preset: Option<PathBuf>,
    /// Output folder.
    pub out_dir: PathBuf,
    /// Overwrite existing results.
    pub force: bool,
    /// Plant to drive.
    pub plant: PlantKind,
    /// Draw the figures.
    pub plots: bool,
}

impl RunOptions {
    /// A run of `model` with its configuration layered as `smfel run` does (defaults, the
    /// model's preset, `config_file`, `sets`), into `out_dir`, on MuJoCo, with figures.
    pub fn for_model(
        model: impl Into<PathBuf>,
        config_file: Option<&Path>,
        sets: &[String],
        out_dir: impl Into<PathBuf>,
    ) -> Result<Self, ConfigError> {
        let model = model.into();
        let (config, preset) = Config::load_for_model(&model, config_file, sets)?;
        Ok(RunOptions {
            model,
            config,
            preset,
            out_dir: out_dir.into(),
            force: false,
            plant: PlantKind::Mujoco,
            plots: true,
        })
    }
}

/// The run's page ([`crate::report::html`]), written with the figures (not with `--no-plots`).
pub const REPORT_HTML: &str = "report.html";
/// The run's video: written by `smfel render` (or `smfel run --video`) after the run, listed
/// here so that a new run into the folder removes the previous run's.
pub const VIDEO_MP4: &str = "video.mp4";
/// Files a run writes in its output folder.
pub const TRAJECTORY_CSV: &str = "trajectory.csv";
/// The summary.
pub const SUMMARY_JSON: &str = "summary.json";
/// Fig. 4.
pub const FIG4_PNG: &str = "fig4_tracking.png";
/// Fig. 5.
pub const FIG5_PNG: &str = "fig5_phase.png";
/// The networks' diagnostics per step, when `log.network = true` (see
/// [`crate::control::fel::NETWORK_DIAGNOSTICS`]).
pub const NETWORK_CSV: &str = "network.csv";
/// The figure of the networks' diagnostics, drawn from `network.csv` when it is written.
pub const NETWORK_PNG: &str = "network.png";
/// The per-second record, when `log.seconds = true` (see [`crate::log::seconds`]).
pub const SECONDS_CSV: &str = "seconds.csv";
/// Fig. 4, Fig. 5 and the networks' figure as SVG and as PDF (`log.figures`).
pub const FIGURES_SVG_PDF: [&str; 6] = [
    "fig4_tracking.svg",
    "fig5_phase.svg",
    "network.svg",
    "fig4_tracking.pdf",
    "fig5_phase.pdf",
    "network.pdf",
];

/// The file of figure `png` (one of [`FIG4_PNG`], [`FIG5_PNG`], [`NETWORK_PNG`]) in `format`.
pub fn figure_file(png: &'static str, format: crate::config::FigureFormat) -> &'static str {
    use crate::config::FigureFormat;
    let i = [FIG4_PNG, FIG5_PNG, NETWORK_PNG]
        .iter()
        .position(|&f| f == png);
    match (format, i) {
        (FigureFormat::Svg, Some(i)) => FIGURES_SVG_PDF[i],
        (FigureFormat::Pdf, Some(i)) => FIGURES_SVG_PDF[3 + i],
        _ => png,
    }
}

/// A run that could not start or could not save its results.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum RunError {
    /// A controller given to [`run_controller`] (or built by a registered factory) has another
    /// number of joints than the arm.
    #[error("controller `{controller}` drives {dof} joints, but {} has {joints}", model.display())]
    ControllerDof {
        /// The controller's name.
        controller: String,
        /// Its number of joints.
        dof: usize,
        /// The model file.
        model: PathBuf,
        /// The arm's number of joints.
        joints: usize,
    },
    /// The model is unusable.
    #[error(transparent)]
    Model(#[from] ModelError),
    /// The config does not fit the model (e.g. a per-joint list of the wrong length).
    #[error(transparent)]
    Config(#[from] ConfigError),
    /// The model and the config disagree (e.g. dt vs timestep).
    #[error("{}: {source}", model.display())]
    Incompatible {
        /// The model file.
        model: PathBuf,
        /// Why.
        source: SimError,
    },
    /// The output folder cannot be used: it holds results (and no `--force`), another run
    /// holds it, or it cannot be created.
    #[error(transparent)]
    OutputDir(#[from] OutputError),
    /// Writing an output failed.
    #[error("{source}")]
    Output {
        /// The failed write.
        source: WriteError,
        /// Whether the summary was still written (marked as failed).
        summary_written: bool,
    },
    /// A figure could not be drawn.
    #[error(transparent)]
    Plot(#[from] PlotError),
}

impl From<crate::config::registry::BuildError> for RunError {
    fn from(e: crate::config::registry::BuildError) -> Self {
        use crate::config::registry::BuildError;
        match e {
            BuildError::Model(e) => RunError::Model(e),
            BuildError::Config(e) => RunError::Config(e),
        }
    }
}

/// What a finished run reports.
#[derive(Debug, Clone)]
pub struct RunReport {
    /// The summary as written.
    pub summary: Summary,
    /// The output folder.
    pub out_dir: PathBuf,
    /// The summary's `network` key, for the controllers with networks.
    pub network: Option<NetworkSummary>,
}

impl RunReport {
    /// The text `summary.json` holds for this report (its `network` key included), as a run
    /// into a folder writes it.
    pub fn summary_json(&self) -> serde_json::Result<String> {
        let text = self::outputs::summary_text(&self.summary, self.network.as_ref())?;
        Ok(String::from_utf8_lossy(&text).into_owned())
    }
}

/// Condition (11) of joint `joint` with the design bounds of `nn.robust`'s projection, when it
/// is on: B_W2 is the joint's own when `projection_b_w2 = "auto"` scales it per joint
/// (`design.joints[j].projection_b_w2`; the config's scalar is then only the base).
fn design_check(check: TheoremCheck, config: &Config, joint: usize) -> TheoremCheck {
    let Some(robust) = &config.nn.robust else {
        return check;
    };
    match robust.design_bounds() {
        Some((b_w1, b_w2)) => {
            let b_w2 = config
                .design
                .as_ref()
                .filter(|d| d.auto.iter().any(|k| k == "nn.robust.projection_b_w2"))
                .and_then(|d| d.joints.get(joint))
                .map_or(b_w2, |j| j.projection_b_w2);
            let alpha = robust.alpha_min.unwrap_or(check.alpha).min(check.alpha);
            check.with_design((b_w1, b_w2), config.nn.activation.max_slope(), alpha)
        }
        None => check,
    }
}

/// The controller of a run, forwarded to unchanged, that also records the weight norms
/// ([`AnyController::weight_norms`]) before the update of step `at_step` (75 % of the run), for
/// the weight claim. Allocates nothing per step.
#[derive(Debug)]
struct NormProbe<'c> {
    inner: &'c mut AnyController,
    at_step: u64,
    norms: Vec<(f64, f64)>,
    taken: bool,
}

impl Controller for NormProbe<'_> {
    fn name(&self) -> &'static str {
        self.inner.name()
    }
    fn dof(&self) -> usize {
        self.inner.dof()
    }
    fn channels(&self) -> &'static [&'static str] {
        self.inner.channels()
    }
    fn diagnostics(&self) -> &'static [&'static str] {
        self.inner.diagnostics()
    }
    fn update(&mut self, input: &ControlInput, out: &mut ControlOutput) {
        // t_k = k · dt, so the rounding recovers k exactly.
        if !self.taken && (input.t_s / input.dt_s).round() as u64 == self.at_step {
            self.taken = self.inner.weight_norms(&mut self.norms);
        }
        self.inner.update(input, out)
    }
}

/// Every file a run writes: all of them are results that `--force` protects. `network.csv` is
/// written only when asked for (`log.network`), the figures in one format (`log.figures`); a
/// previous run's are removed otherwise.
pub const OUTPUTS: [&str; 16] = [
    TRAJECTORY_CSV,
    TRAJECTORY_ARROW,
    SUMMARY_JSON,
    FIG4_PNG,
    FIG5_PNG,
    NETWORK_CSV,
    NETWORK_PNG,
    SECONDS_CSV,
    REPORT_HTML,
    VIDEO_MP4,
    FIGURES_SVG_PDF[0],
    FIGURES_SVG_PDF[1],
    FIGURES_SVG_PDF[2],
    FIGURES_SVG_PDF[3],
    FIGURES_SVG_PDF[4],
    FIGURES_SVG_PDF[5],
];

pub(super) fn output_error(source: WriteError) -> RunError {
    RunError::Output {
        source,
        summary_written: false,
    }
}

/// Runs one experiment. `stop` ends it early (marked interrupted, in whichever phase: loop,
/// baseline, figures); `extra` sees every step too (the CLI's progress bar).
///
/// Nothing in the output folder is touched until the model, the config and the font were
/// accepted; every file is staged and renamed into place at the end (see [`crate::output`]), so
/// an error before the loop leaves the previous results as they were.
pub fn run(
    opts: &RunOptions,
    stop: &AtomicBool,
    extra: &mut impl Observer,
) -> Result<RunReport, RunError> {
    run_with(opts, stop, extra, BaselinePlan::Run)
}

/// [`run`] with the baseline from `plan`.
pub fn run_with(
    opts: &RunOptions,
    stop: &AtomicBool,
    extra: &mut impl Observer,
    plan: BaselinePlan,
) -> Result<RunReport, RunError> {
    preflight(opts)?;
    let setup = Setup::new(&opts.model, &opts.config, opts.plant)?;
    execute(opts, setup, stop, extra, plan, Keep::Folder).map(|(report, _)| report)
}

/// Where a run keeps its results.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Keep {
    /// Its output folder, [`RunOptions::out_dir`].
    Folder,
    /// Memory only: nothing is written.
    Memory,
}

/// A run kept in memory ([`run_in_memory`]): its report (the summary as `summary.json` would
/// hold it, with the `network` key apart) and its trajectory.
#[derive(Debug, Clone)]
pub struct MemoryRun {
    /// The report; its `out_dir` is [`RunOptions::out_dir`], where nothing was written.
    pub report: RunReport,
    /// The rows `trajectory.csv` would hold (every `log.every`-th step), `None` with
    /// `log.trajectory = "none"`.
    pub trajectory: Option<crate::log::Trajectory>,
}

/// What `smfel run` does, kept in memory: the same loop, metrics, baseline, claims and summary
/// as [`run`], and the trajectory as columns ([`crate::log::memory`]), without writing
/// anything: no output folder, no figures (`opts.plots` is ignored). The summary's `outputs`
/// list every file as skipped ("kept in memory"). With `controller`, that instance runs, as in
/// [`run_controller`]; else the config's `sim.controller`.
///
/// `log.network` and `log.seconds` write files that the run reads back; without a folder they
/// are refused with a [`ConfigError::Key`] naming the key.
pub fn run_in_memory(
    opts: &RunOptions,
    controller: Option<AnyController>,
    stop: &AtomicBool,
    extra: &mut impl Observer,
) -> Result<MemoryRun, RunError> {
    for (key, on, file) in [
        ("log.network", opts.config.log.network, NETWORK_CSV),
        ("log.seconds", opts.config.log.seconds, SECONDS_CSV),
    ] {
        if on {
            return Err(RunError::Config(ConfigError::Key {
                origin: "a run kept in memory".into(),
                key: key.into(),
                message: format!(
                    "writes {file}, which needs an output folder; give one or set it to false"
                ),
            }));
        }
    }
    let mut opts = opts.clone();
    opts.plots = false;
    let setup = match controller {
        Some(controller) => {
            opts.config.sim.controller = ControllerKind::unregistered(controller.name());
            preflight(&opts)?;
            Setup::with_controller(&opts.model, &opts.config, opts.plant, |_, _, _| {
                Ok(controller)
            })?
        }
        None => {
            preflight(&opts)?;
            Setup::new(&opts.model, &opts.config, opts.plant)?
        }
    };
    let (report, trajectory) = execute(&opts, setup, stop, extra, BaselinePlan::Run, Keep::Memory)?;
    Ok(MemoryRun { report, trajectory })
}

/// [`run_controller`] with a stop flag and an observer of every step, as [`run`] has.
pub fn run_controller_with(
    opts: &RunOptions,
    controller: AnyController,
    stop: &AtomicBool,
    extra: &mut impl Observer,
) -> Result<RunReport, RunError> {
    let mut opts = opts.clone();
    opts.config.sim.controller = ControllerKind::unregistered(controller.name());
    preflight(&opts)?;
    let setup = Setup::with_controller(&opts.model, &opts.config, opts.plant, |_, _, _| {
        Ok(controller)
    })?;
    execute(&opts, setup, stop, extra, BaselinePlan::Run, Keep::Folder).map(|(report, _)| report)
}

/// Runs a user's controller instance through everything [`run`] does: the loop on the plant of
/// `opts`, the logs, the metrics, the summary with the paper's claims, the figures and the PD
/// baseline with the `[pd]` gains of `opts.config`. The summary records `sim.controller` as the
/// controller's [`Controller::name`]. `controller` must be built for the arm of `opts.model`
/// (as many joints).
///
/// To take part in a sweep over `sim.controller` or in a compare study, or to be named in a
/// config, a controller is registered instead ([`crate::config::registry::register`]); then
/// [`run`] builds it.
pub fn run_controller(
    opts: &RunOptions,
    controller: impl Controller + Send + 'static,
) -> Result<RunReport, RunError> {
    run_controller_with(
        opts,
        AnyController::custom(controller),
        &AtomicBool::new(false),
        &mut (),
    )
}

/// What a run checks before it builds anything: a model path the summary can record, and the
/// figures' font.
fn preflight(opts: &RunOptions) -> Result<(), RunError> {
    if opts.model.to_str().is_none() {
        return Err(RunError::Model(ModelError::Unsupported {
            path: opts.model.clone(),
            reason: "the model path is not valid UTF-8 (summary.json records it as text)".into(),
        }));
    }
    if opts.plots {
        plot::ensure_font()?;
    }
    Ok(())
}

/// How a run's loop ended: its status, the rows it recorded, the write that failed.
type LoopEnd = (Status, u64, Option<WriteError>);

/// The loop of a run, then its logs flushed.
fn run_loop<X: Observer>(
    setup: &mut LoopParts<'_>,
    probe: &mut NormProbe<'_>,
    observers: &mut Observers<'_, X>,
    stop: &AtomicBool,
) -> Result<LoopEnd, SimError> {
    let result = sim::run(
        setup.plant,
        probe,
        setup.reference,
        setup.scenarios,
        setup.params,
        observers,
        stop,
    );
    Ok(match result {
        Ok(outcome) => match observers.finish_logs() {
            Ok(()) => (outcome.status, outcome.rows, None),
            Err(e) => (output_failed(outcome.rows, &e), outcome.rows, Some(e)),
        },
        Err(SimError::Record { source, rows }) => {
            (output_failed(rows, &source), rows, Some(source))
        }
        Err(source) => return Err(source),
    })
}

/// What the loop drives, borrowed from the [`Setup`].
struct LoopParts<'a> {
    plant: &'a mut AnyPlant,
    reference: &'a PhasedReference,
    scenarios: &'a mut ScenarioSet,
    params: &'a SimParams,
}

/// Raises a flag when dropped: a run that leaves its baseline thread's scope, by any way,
/// tells the thread its result is not wanted.
struct RaiseOnDrop<'a>(&'a AtomicBool);

impl Drop for RaiseOnDrop<'_> {
    fn drop(&mut self) {
        self.0.store(true, Ordering::Relaxed);
    }
}

/// The weight claim's evidence: the norms at 75 % of the run (`at_75pct`, taken when `taken`)
/// and at its end set into `metrics`, or why there are none.
fn weight_norms_into(
    controller: &AnyController,
    at_75pct: &[(f64, f64)],
    taken: bool,
    params: &SimParams,
    config: &Config,
    metrics: &mut [crate::log::JointMetrics],
) -> Option<String> {
    let planned_s = params.steps as f64 * params.dt_s;
    let mut at_end = vec![(f64::NAN, f64::NAN); at_75pct.len()];
    if !controller.weight_norms(&mut at_end) {
        Some(format!("{} has no weights", controller.name()))
    } else if planned_s < 2.0 * config.metrics.transient_s {
        Some(format!(
            "a run of {planned_s} s, shorter than 2 × transient = {} s",
            2.0 * config.metrics.transient_s
        ))
    } else if !taken {
        Some("the run ended before 75 % of it".into())
    } else {
        for (m, (a, b)) in metrics.iter_mut().zip(at_75pct.iter().zip(&at_end)) {
            m.set_weight_norms(*a, *b);
        }
        None
    }
}

/// A run from its setup: the loop (beside the PD baseline on a scoped thread when a core is
/// free), then the metrics, the baseline, the figures and the summary.
fn execute(
    opts: &RunOptions,
    setup: Setup,
    stop: &AtomicBool,
    extra: &mut impl Observer,
    plan: BaselinePlan,
    keep: Keep,
) -> Result<(RunReport, Option<crate::log::Trajectory>), RunError> {
    let config = &opts.config;
    let Setup {
        model,
        robot,
        bound,
        mut plant,
        mut controller,
        params,
        mut scenarios,
    } = setup;

    let mut out = match keep {
        Keep::Folder => Some(OutputDir::open(&opts.out_dir, &OUTPUTS, opts.force)?),
        Keep::Memory => None,
    };
    let initial_weights = controller.weights();
    let dof = robot.dof();
    let ideal = analytic_model(&model);
    // [[phases]]: each phase's reference from its start; the arm starts on the first one's.
    let phases = config.bind_phases(&opts.model, &robot.joint_names())?;
    let reference = PhasedReference::new(&bound.reference, &phases);
    if reference.first() != &bound.reference {
        crate::plant::Plant::reset(
            &mut plant,
            reference.first().start().as_slice(),
            &vec![0.0; dof],
        );
    }
    let (mut observers, staged) = Observers::open(
        opts,
        out.as_mut(),
        &controller,
        &bound,
        &scenarios,
        &params,
        ideal.as_ref().ok(),
        &phases,
        extra,
    )?;
    observers.limits = Some(crate::report::summary::LimitWatch::new(
        &robot,
        &model,
        config.sim.dt_s,
        config.metrics.transient_s,
    ));
    // Every controller but PD alone itself is compared with PD alone.
    let wants_baseline = config.sim.baseline && config.sim.controller != ControllerKind::Pd;
    let baseline_run = BaselineRun {
        ideal: ideal.as_ref().ok(),
        kind: opts.plant,
        model: &model,
        robot: &robot,
        bound: &bound,
        config,
        params: &params,
        reference: &reference,
        phase_starts: phases::starts(&phases),
    };
    let mut probe = NormProbe {
        inner: &mut controller,
        at_step: params.steps * 3 / 4,
        norms: vec![(f64::NAN, f64::NAN); dof],
        taken: false,
    };
    let mut parts = LoopParts {
        plant: &mut plant,
        reference: &reference,
        scenarios: &mut scenarios,
        params: &params,
    };
    // Raised when the baseline thread's result will not be used (the run did not complete).
    let abandon = AtomicBool::new(false);
    let (looped, from_thread) = std::thread::scope(|scope| {
        let thread = match &plan {
            BaselinePlan::Run if wants_baseline => baseline_run.spawn(scope, stop, &abandon),
            _ => None,
        };
        let _abandon = RaiseOnDrop(&abandon);
        let looped = run_loop(&mut parts, &mut probe, &mut observers, stop);
        if !matches!(looped, Ok((Status::Completed, _, _))) {
            abandon.store(true, Ordering::Relaxed);
        }
        let from_thread = thread.map(|t| t.join().unwrap_or_else(|p| std::panic::resume_unwind(p)));
        (looped, from_thread)
    });
    let (mut status, rows, failure) = looped.map_err(|source| RunError::Incompatible {
        model: opts.model.clone(),
        source,
    })?;
    let Observers {
        csv,
        network_log,
        metrics,
        network_stats,
        seconds_log: _seconds_log,
        plot_data,
        phase_metrics,
        memory,
        limits,
        ..
    } = observers;
    let trajectory = memory.map(|m| m.inner.finish());
    let warnings = limits.map(|l| l.warnings()).unwrap_or_default();
    drop(csv);
    drop(network_log);
    let mut outputs = match keep {
        Keep::Folder => log_states(config, &staged, failure.as_ref(), network_stats.is_some()),
        Keep::Memory => vec![kept_in_memory(TRAJECTORY_CSV)],
    };
    let network = network_stats.as_ref().map(NetworkStats::finish);
    let (norms_at_75pct, taken) = (probe.norms, probe.taken);
    let mut joint_metrics = metrics.finish();
    let weights_missing = weight_norms_into(
        &controller,
        &norms_at_75pct,
        taken,
        &params,
        config,
        &mut joint_metrics,
    );
    let evidence = report::Evidence {
        ideal_torque_missing: ideal.as_ref().err().map(|e| format!("no τ*: {e}")),
        weights_missing,
    };
    let theorem: Option<Vec<TheoremCheck>> = controller.theorem_bounds().map(|b| {
        b.iter()
            .zip(&joint_metrics)
            .zip(bound.alpha.iter())
            .map(|((b, m), alpha)| TheoremCheck::new(*b, config.nn.hidden, *alpha, m))
            .enumerate()
            .map(|(j, c)| design_check(c, config, j))
            .collect()
    });
    let baseline = match &status {
        Status::Completed if wants_baseline => {
            let end = baseline_run.resolve(&plan, from_thread, stop)?;
            match end {
                BaselineEnd::Done(b) => b,
                BaselineEnd::Interrupted => {
                    status = interrupted(rows, params.dt_s, Phase::Baseline);
                    None
                }
            }
        }
        _ => None,
    };

    let drawable = opts.plots && rows >= 2 && failure.is_none() && status_allows_figures(&status);
    if let (true, Some(out)) = (drawable, out.as_mut()) {
        // A run that stopped early has buckets sized for the planned steps: its full CSV, when
        // there is one, gives the finer ones its figures always had.
        let full_csv = (config.log.trajectory == crate::log::TrajectoryFormat::Csv
            && config.log.every == 1)
            .then_some(staged.csv_tmp.as_ref())
            .flatten();
        let data = match (rows < params.steps, full_csv) {
            (true, Some(tmp)) => PlotData::from_csv(tmp, dof),
            _ => plot_data
                .map(PlotRecorder::finish)
                .ok_or_else(|| PlotError::Read {
                    path: staged.csv_path.clone(),
                    reason: "no figure data was kept".into(),
                }),
        };
        outputs.extend(draw_figures(
            opts,
            controller.name(),
            &bound.pd,
            data,
            &params,
            dof,
            out,
            stop,
        ));
        if let Some(tmp) = &staged.network_tmp {
            outputs.push(draw_network_figure(tmp, dof, config.log.figures, out, stop));
        }
        if outputs.iter().any(|o| o.state == "skipped") && stop.load(Ordering::Relaxed) {
            status = interrupted(rows, params.dt_s, Phase::Figures);
        }
    } else {
        let reason = if keep == Keep::Memory {
            KEPT_IN_MEMORY
        } else if opts.plots {
            "no complete trajectory to draw"
        } else {
            "--no-plots"
        };
        for name in [FIG4_PNG, FIG5_PNG] {
            let name = figure_file(name, config.log.figures);
            outputs.push(OutputState {
                file: name.into(),
                state: "skipped".into(),
                reason: Some(reason.into()),
            });
        }
    }
    outputs.push(match keep {
        Keep::Folder => OutputState {
            file: SUMMARY_JSON.into(),
            state: "written".into(),
            reason: None,
        },
        Keep::Memory => kept_in_memory(SUMMARY_JSON),
    });

    let claims = report::claims(
        &joint_metrics,
        theorem.as_deref(),
        baseline.as_ref(),
        config.metrics.transient_s,
        &evidence,
        &status,
    );
    // The five long-run properties of a run of 60 s or more, from its seconds.csv.
    let seconds_rows = match (&staged.seconds_tmp, failure.is_none()) {
        (Some(tmp), true) => crate::log::seconds::read_seconds(tmp),
        (Some(_), false) => Err("seconds.csv was not written".to_string()),
        (None, _) => Err("needs log.seconds = true".to_string()),
    };
    let mut claims = claims;
    claims.extend(report::long_horizon::long_run_claims(
        seconds_rows.as_deref().map_err(String::as_str),
        &joint_metrics,
        config.sim.duration_s,
    ));
    let phase_reports = phase_metrics.map(|m| {
        let base = baseline
            .as_ref()
            .and_then(|b| b.phases_rms_e_rad.as_deref());
        let ends = phases::end_windows(&phases, config.sim.dt_s, config.metrics.transient_s);
        phases::reports(&phases, m.finish(), base, &ends, config.sim.dt_s)
    });
    if let Some(reports) = &phase_reports {
        claims.extend(report::phases::claims(reports, dof, &status));
    }
    let summary = Summary {
        smfel_version: env!("CARGO_PKG_VERSION").to_string(),
        mujoco_version: crate::mujoco::version(),
        model: opts.model.clone(),
        plant: opts.plant.name().into(),
        joints: robot.joint_names(),
        preset: opts.preset.clone(),
        status,
        rows,
        simulated_s: rows as f64 * config.sim.dt_s,
        config: config.clone(),
        initial_weights,
        final_weights: controller.weights(),
        metrics: joint_metrics,
        theorem,
        baseline,
        claims,
        outputs,
        scenarios: (!config.scenario.is_off()).then(|| ScenarioReport {
            active: config
                .scenario
                .active()
                .into_iter()
                .map(String::from)
                .collect(),
            ..scenarios.report()
        }),
        phases: phase_reports,
        design: config.design.clone(),
        warnings,
    };
    match out {
        Some(out) => save(opts, summary, network, out, failure).map(|r| (r, None)),
        None => Ok((
            RunReport {
                summary,
                out_dir: opts.out_dir.clone(),
                network,
            },
            trajectory,
        )),
    }
}

/// Why a run kept in memory skipped a file.
const KEPT_IN_MEMORY: &str = "kept in memory (no output folder)";

/// `file` skipped by a run kept in memory.
fn kept_in_memory(file: &str) -> OutputState {
    OutputState {
        file: file.into(),
        state: "skipped".into(),
        reason: Some(KEPT_IN_MEMORY.into()),
    }
}
