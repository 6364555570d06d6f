//! One experiment, end to end: model + config → plant + controller → loop → CSV, summary,
//! figures. This is what `smfel run` calls.

use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;
use std::sync::Arc;

use nalgebra::Vector2;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use crate::config::{Config, ControllerKind};
use crate::control::computed_torque::ComputedTorque;
use crate::control::pd::Pd;
use crate::control::smfel::{LawParams, Network, NetworkWeights, Smfel};
use crate::control::{ControlInput, ControlOutput, Controller};
use crate::dynamics::ArmParams;
use crate::mujoco::Model;
use crate::plant::{AnalyticPlant, ModelError, MujocoPlant, Plant, PlantError};
use crate::plot::{self, PlotError};
use crate::record::{
    self, Baseline, CsvRecorder, Metrics, Recorder, Summary, TheoremCheck, WriteError,
};
use crate::sim::{self, SimError, SimParams, Status};
use crate::trajectory::Reference;

/// Which plant to drive.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, clap::ValueEnum)]
#[serde(rename_all = "lowercase")]
pub enum PlantKind {
    /// The MuJoCo engine (the real thing).
    #[default]
    Mujoco,
    /// The analytic model integrated in Rust (for cross-checks and engine-free tests).
    Analytic,
}

/// Everything a run needs.
#[derive(Debug, Clone)]
pub struct RunOptions {
    /// The MJCF model.
    pub model: PathBuf,
    /// The resolved configuration.
    pub config: Config,
    /// Output folder.
    pub out_dir: PathBuf,
    /// Overwrite existing results.
    pub force: bool,
    /// Plant to drive.
    pub plant: PlantKind,
    /// Draw the figures.
    pub plots: bool,
}

/// Files a run writes in its output folder.
pub const TRAJECTORY_CSV: &str = "trajectory.csv";
/// The summary.
pub const SUMMARY_JSON: &str = "summary.json";
/// Fig. 4.
pub const FIG4_PNG: &str = "fig4_tracking.png";
/// Fig. 5.
pub const FIG5_PNG: &str = "fig5_phase.png";

/// A run that could not start or could not save its results.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum RunError {
    /// The model is unusable.
    #[error(transparent)]
    Model(#[from] ModelError),
    /// The model and the config disagree (e.g. dt vs timestep).
    #[error("{}: {source}", model.display())]
    Incompatible {
        /// The model file.
        model: PathBuf,
        /// Why.
        source: SimError,
    },
    /// The output folder already holds results.
    #[error("{}: already exists; pass --force to overwrite it or choose another --out", path.display())]
    Exists {
        /// The existing file.
        path: PathBuf,
    },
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

/// What a finished run reports.
#[derive(Debug, Clone)]
pub struct RunReport {
    /// The summary as written.
    pub summary: Summary,
    /// The output folder.
    pub out_dir: PathBuf,
}

enum AnyPlant {
    Mujoco(MujocoPlant),
    Analytic(AnalyticPlant),
}

impl AnyPlant {
    fn new(kind: PlantKind, model: &Arc<Model>) -> Result<Self, ModelError> {
        Ok(match kind {
            PlantKind::Mujoco => AnyPlant::Mujoco(MujocoPlant::new(Arc::clone(model))?),
            PlantKind::Analytic => AnyPlant::Analytic(AnalyticPlant::from_model(model)?),
        })
    }
}

impl Plant for AnyPlant {
    fn timestep_s(&self) -> f64 {
        match self {
            AnyPlant::Mujoco(p) => p.timestep_s(),
            AnyPlant::Analytic(p) => p.timestep_s(),
        }
    }
    fn time_s(&self) -> f64 {
        match self {
            AnyPlant::Mujoco(p) => p.time_s(),
            AnyPlant::Analytic(p) => p.time_s(),
        }
    }
    fn q(&self) -> Vector2<f64> {
        match self {
            AnyPlant::Mujoco(p) => p.q(),
            AnyPlant::Analytic(p) => p.q(),
        }
    }
    fn dq(&self) -> Vector2<f64> {
        match self {
            AnyPlant::Mujoco(p) => p.dq(),
            AnyPlant::Analytic(p) => p.dq(),
        }
    }
    fn reset(&mut self, q: &Vector2<f64>, dq: &Vector2<f64>) {
        match self {
            AnyPlant::Mujoco(p) => p.reset(q, dq),
            AnyPlant::Analytic(p) => p.reset(q, dq),
        }
    }
    fn step(&mut self, tau_nm: &Vector2<f64>) -> Result<(), PlantError> {
        match self {
            AnyPlant::Mujoco(p) => p.step(tau_nm),
            AnyPlant::Analytic(p) => p.step(tau_nm),
        }
    }
}

/// The controller a config asks for.
#[derive(Debug, Clone)]
pub enum AnyController {
    /// The paper's scheme.
    Smfel(Box<Smfel>),
    /// PD alone.
    Pd(Pd),
    /// Computed torque on the (believed) analytic model.
    ComputedTorque(ComputedTorque),
}

impl AnyController {
    /// Builds the controller of `config` for `model` (initial weights drawn from `nn.seed`;
    /// computed torque reads its analytic model from the MJCF).
    pub fn from_config(config: &Config, model: &Model) -> Result<Self, ModelError> {
        let pd = Pd {
            kp: Vector2::from(config.pd.kp),
            kd: Vector2::from(config.pd.kd),
        };
        Ok(match config.sim.controller {
            ControllerKind::Pd => AnyController::Pd(pd),
            ControllerKind::ComputedTorque => {
                let mut arm = ArmParams::from_model(model)?;
                arm.m1 *= config.computed_torque.mass_scale[0];
                arm.m2 *= config.computed_torque.mass_scale[1];
                AnyController::ComputedTorque(ComputedTorque { model: arm, pd })
            }
            ControllerKind::Smfel => {
                let nn = &config.nn;
                let mut rng = ChaCha8Rng::seed_from_u64(nn.seed);
                let mut net = || {
                    Network::random(
                        nn.activation,
                        nn.hidden,
                        nn.inputs.len(),
                        nn.init_range,
                        &mut rng,
                    )
                };
                let nets = [net(), net()];
                let law = LawParams {
                    alpha: nn.alpha,
                    delta: nn.delta,
                    dt_s: config.sim.dt_s,
                };
                AnyController::Smfel(Box::new(Smfel::new(pd, law, nn.inputs.clone(), nets)))
            }
        })
    }

    fn weights(&self) -> Option<Vec<NetworkWeights>> {
        match self {
            AnyController::Smfel(s) => Some(s.networks().iter().map(Network::weights).collect()),
            AnyController::Pd(_) | AnyController::ComputedTorque(_) => None,
        }
    }
}

impl Controller for AnyController {
    fn name(&self) -> &'static str {
        match self {
            AnyController::Smfel(c) => c.name(),
            AnyController::Pd(c) => c.name(),
            AnyController::ComputedTorque(c) => c.name(),
        }
    }
    fn update(&mut self, input: &ControlInput) -> ControlOutput {
        match self {
            AnyController::Smfel(c) => c.update(input),
            AnyController::Pd(c) => c.update(input),
            AnyController::ComputedTorque(c) => c.update(input),
        }
    }
}

fn out_err(path: &Path) -> impl Fn(std::io::Error) -> WriteError + '_ {
    move |source| WriteError {
        path: path.to_path_buf(),
        source,
    }
}

/// Runs one experiment. `stop` ends it early (marked interrupted); `extra` sees every row too
/// (the CLI's progress bar).
pub fn run(
    opts: &RunOptions,
    stop: &AtomicBool,
    extra: &mut impl Recorder,
) -> Result<RunReport, RunError> {
    let config = &opts.config;
    let model = Arc::new(Model::from_xml(&opts.model).map_err(ModelError::from)?);
    let mut plant = AnyPlant::new(opts.plant, &model)?;
    sim::substeps(config.sim.dt_s, plant.timestep_s()).map_err(|source| {
        RunError::Incompatible {
            model: opts.model.clone(),
            source,
        }
    })?;

    let out = &opts.out_dir;
    let (csv_path, summary_path) = prepare_out_dir(out, opts.force)?;

    let mut controller = AnyController::from_config(config, &model)?;
    let initial_weights = controller.weights();
    let reference = config.trajectory;
    plant.reset(&reference.sample(0.0).q, &Vector2::zeros());
    let steps = config.steps();
    let params = SimParams {
        dt_s: config.sim.dt_s,
        steps,
        max_abs_dq_rad_s: config.sim.max_abs_dq_rad_s,
        lambda: Vector2::from(config.pd.kp).component_div(&Vector2::from(config.pd.kd)),
    };

    let mut csv = CsvRecorder::create(&csv_path).map_err(|source| RunError::Output {
        source,
        summary_written: false,
    })?;
    let mut metrics = Metrics::new(config, steps);
    let result = sim::run(
        &mut plant,
        &mut controller,
        &reference,
        &params,
        &mut (&mut csv, (&mut metrics, extra)),
        stop,
    );
    let (status, rows, failure) = match result {
        Ok(outcome) => match csv.finish() {
            Ok(()) => (outcome.status, outcome.rows, None),
            Err(e) => (output_failed(outcome.rows, &e), outcome.rows, Some(e)),
        },
        Err(SimError::Record { source, rows }) => {
            (output_failed(rows, &source), rows, Some(source))
        }
        Err(source @ SimError::Substeps { .. }) => {
            return Err(RunError::Incompatible {
                model: opts.model.clone(),
                source,
            })
        }
    };
    drop(csv);

    let joint_metrics = metrics.finish();
    let theorem = match &controller {
        AnyController::Smfel(s) => {
            let b = s.bounds();
            Some([0, 1].map(|j| {
                TheoremCheck::new(b[j], config.nn.hidden, config.nn.alpha, &joint_metrics[j])
            }))
        }
        AnyController::Pd(_) | AnyController::ComputedTorque(_) => None,
    };
    let baseline = match (&controller, &status) {
        (AnyController::Smfel(s), Status::Completed) => {
            pd_baseline(*s.pd(), opts.plant, &model, config, &params, stop)?
        }
        _ => None,
    };
    let claims = record::claims(
        &joint_metrics,
        theorem.as_ref(),
        baseline.as_ref(),
        config.metrics.transient_s,
    );
    let summary = Summary {
        smfel_version: env!("CARGO_PKG_VERSION").to_string(),
        mujoco_version: crate::mujoco::version(),
        model: opts.model.clone(),
        plant: match opts.plant {
            PlantKind::Mujoco => "mujoco".into(),
            PlantKind::Analytic => "analytic".into(),
        },
        status,
        rows,
        simulated_s: rows as f64 * config.sim.dt_s,
        config: config.clone(),
        initial_weights,
        final_weights: controller.weights(),
        metrics: joint_metrics.to_vec(),
        theorem: theorem.map(|t| t.to_vec()),
        baseline,
        claims,
    };
    let written = summary.write(&summary_path);
    if let Some(source) = failure {
        return Err(RunError::Output {
            source,
            summary_written: written.is_ok(),
        });
    }
    written.map_err(|source| RunError::Output {
        source,
        summary_written: false,
    })?;

    if opts.plots && rows >= 2 {
        draw_figures(opts, &controller, &csv_path, &params)?;
    }
    Ok(RunReport {
        summary,
        out_dir: out.clone(),
    })
}

/// Creates the output folder and returns the CSV and summary paths. Without `force`, existing
/// results are an error; with it, the previous run's files are removed first, so no stale
/// figure survives next to new data.
fn prepare_out_dir(out: &Path, force: bool) -> Result<(PathBuf, PathBuf), RunError> {
    let output = |source: WriteError| RunError::Output {
        source,
        summary_written: false,
    };
    if out.exists() && !out.is_dir() {
        return Err(output(WriteError {
            path: out.to_path_buf(),
            source: std::io::Error::other("exists and is not a directory"),
        }));
    }
    std::fs::create_dir_all(out).map_err(|e| output(out_err(out)(e)))?;
    let csv_path = out.join(TRAJECTORY_CSV);
    let summary_path = out.join(SUMMARY_JSON);
    for path in [&csv_path, &summary_path] {
        if path.exists() && !force {
            return Err(RunError::Exists { path: path.clone() });
        }
    }
    if force {
        for name in [SUMMARY_JSON, FIG4_PNG, FIG5_PNG] {
            let path = out.join(name);
            if path.is_file() {
                std::fs::remove_file(&path).map_err(|e| output(out_err(&path)(e)))?;
            }
        }
    }
    Ok((csv_path, summary_path))
}

/// The classical alternative on the same plant and reference: PD alone with the same gains,
/// metrics only. `None` when it did not complete (interrupted, or diverged).
fn pd_baseline(
    pd: Pd,
    kind: PlantKind,
    model: &Arc<Model>,
    config: &Config,
    params: &SimParams,
    stop: &AtomicBool,
) -> Result<Option<Baseline>, RunError> {
    let mut controller = AnyController::Pd(pd);
    let mut plant = AnyPlant::new(kind, model)?;
    plant.reset(&config.trajectory.sample(0.0).q, &Vector2::zeros());
    let mut metrics = Metrics::new(config, params.steps);
    let outcome = sim::run(
        &mut plant,
        &mut controller,
        &config.trajectory,
        params,
        &mut metrics,
        stop,
    );
    Ok(match outcome {
        Ok(outcome) if outcome.status == Status::Completed => Some(Baseline {
            controller: "pd".into(),
            metrics: metrics.finish().to_vec(),
        }),
        _ => None,
    })
}

fn draw_figures(
    opts: &RunOptions,
    controller: &AnyController,
    csv_path: &Path,
    params: &SimParams,
) -> Result<(), RunError> {
    let config = &opts.config;
    let data = plot::PlotData::from_csv(csv_path)?;
    let alpha = match controller {
        AnyController::Smfel(_) => format!(", α = {}", config.nn.alpha),
        _ => String::new(),
    };
    let tag = format!(
        "{} on {}{alpha}, kP = {:?}, kD = {:?}",
        controller.name(),
        opts.model.display(),
        config.pd.kp,
        config.pd.kd
    );
    let out = &opts.out_dir;
    plot::fig4(
        &data,
        &out.join(FIG4_PNG),
        &format!("Tracking (Fig. 4): {tag}"),
    )?;
    plot::fig5(
        &data,
        &out.join(FIG5_PNG),
        params.lambda.into(),
        config.metrics.transient_s,
        &format!("Phase plane (Fig. 5): {tag}"),
    )?;
    Ok(())
}

fn output_failed(rows: u64, e: &WriteError) -> Status {
    Status::OutputFailed {
        rows,
        error: e.to_string(),
    }
}
