//! One experiment, end to end: model + config → plant + controller → loop → CSV, summary,
//! figures. This is what `smfel run` calls.

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

use nalgebra::DVector;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use crate::config::{Bound, Config, ConfigError, ControllerKind, PerJoint};
use crate::control::computed_torque::{ComputedTorque, ToldPayload};
use crate::control::fel::law::{Gradient, LearningLaw, SlidingMode};
use crate::control::fel::network::{Network, NetworkWeights};
use crate::control::fel::robust::Robust;
use crate::control::fel::{Fel, TheoremBounds, SATURATION_THRESHOLD};
use crate::control::integrator::Integrator;
use crate::control::pd::Pd;
use crate::control::pid::Pid;
use crate::control::smc::Smc;
use crate::control::{ControlInput, ControlOutput, Controller};
use crate::dynamics::Dynamics;
use crate::log::binary::TRAJECTORY_ARROW;
use crate::log::network::NetworkParams;
use crate::log::SecondsLog;
use crate::log::{Every, TrajectoryLog};
use crate::log::{Metrics, MetricsParams, NetworkLog, NetworkStats, NetworkSummary};
use crate::mujoco::Model;
use crate::output::{OutputDir, OutputError};
use crate::plant::{AnalyticPlant, ModelError, MujocoPlant, Plant, PlantError, Snapshot};
use crate::plot::{self, PlotData, PlotError, PlotRecorder};
use crate::report::summary::OutputState;
use crate::report::{self, Baseline, Summary, TheoremCheck};
use crate::robot::Robot;
use crate::scenario::{ScenarioReport, ScenarioSet};
use crate::sim::{self, Observer, Phase, SimError, SimParams, Status, WriteError};

/// The analytic model of an arm that the analytic plant and computed torque use: the general
/// chain (Newton–Euler and composite rigid body), checked against the engine by `smfel check`.
pub type AnalyticModel = crate::dynamics::chain::Chain;

/// The analytic model of the arm in `model`; refuses, naming the element, what it does not
/// model (see [`Robot::check_analytic`]).
pub fn analytic_model(model: &Model) -> Result<AnalyticModel, ModelError> {
    AnalyticModel::from_model(model)
}

/// Which plant to drive.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize)]
#[cfg_attr(feature = "cli", derive(clap::ValueEnum))]
#[serde(rename_all = "lowercase")]
pub enum PlantKind {
    /// The MuJoCo engine (the real thing).
    #[default]
    Mujoco,
    /// The analytic model integrated in Rust (for cross-checks and engine-free tests).
    Analytic,
}

impl PlantKind {
    /// "mujoco" or "analytic".
    pub fn name(self) -> &'static str {
        match self {
            PlantKind::Mujoco => "mujoco",
            PlantKind::Analytic => "analytic",
        }
    }
}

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

/// A run that could not start or could not save its results.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum RunError {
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

/// The plant a run drives.
#[derive(Debug)]
pub enum AnyPlant {
    /// MuJoCo.
    Mujoco(MujocoPlant),
    /// The analytic model.
    Analytic(Box<AnalyticPlant<AnalyticModel>>),
}

impl AnyPlant {
    /// The plant of `kind` for the arm `robot` read from `model`.
    pub fn new(
        kind: PlantKind,
        model: &Arc<Model>,
        robot: &Arc<Robot>,
    ) -> Result<Self, ModelError> {
        Ok(match kind {
            PlantKind::Mujoco => {
                AnyPlant::Mujoco(MujocoPlant::new(Arc::clone(model), Arc::clone(robot))?)
            }
            PlantKind::Analytic => AnyPlant::Analytic(Box::new(AnalyticPlant::new(
                analytic_model(model)?,
                Arc::clone(robot),
            ))),
        })
    }

    fn inner(&self) -> &dyn Plant {
        match self {
            AnyPlant::Mujoco(p) => p,
            AnyPlant::Analytic(p) => p.as_ref(),
        }
    }

    fn inner_mut(&mut self) -> &mut dyn Plant {
        match self {
            AnyPlant::Mujoco(p) => p,
            AnyPlant::Analytic(p) => p.as_mut(),
        }
    }
}

impl Plant for AnyPlant {
    fn dof(&self) -> usize {
        self.inner().dof()
    }
    fn timestep_s(&self) -> f64 {
        self.inner().timestep_s()
    }
    fn time_s(&self) -> f64 {
        self.inner().time_s()
    }
    fn q(&self) -> &[f64] {
        self.inner().q()
    }
    fn dq(&self) -> &[f64] {
        self.inner().dq()
    }
    fn reset(&mut self, q: &[f64], dq: &[f64]) {
        self.inner_mut().reset(q, dq)
    }
    fn set_torque(&mut self, tau_nm: &[f64]) {
        self.inner_mut().set_torque(tau_nm)
    }
    fn applied_torque(&self) -> &[f64] {
        self.inner().applied_torque()
    }
    fn set_external_torque(&mut self, tau_nm: &[f64]) {
        self.inner_mut().set_external_torque(tau_nm)
    }
    fn step(&mut self) -> Result<(), PlantError> {
        self.inner_mut().step()
    }
    fn snapshot(&self, into: &mut Snapshot) {
        self.inner().snapshot(into)
    }
    fn restore(&mut self, from: &Snapshot) {
        self.inner_mut().restore(from)
    }
    fn add_payload(
        &mut self,
        joint: usize,
        mass_kg: f64,
        inertia_factor: f64,
        inertia_iso_kgm2: f64,
    ) -> Result<(), PlantError> {
        self.inner_mut()
            .add_payload(joint, mass_kg, inertia_factor, inertia_iso_kgm2)
    }
    fn joint_friction(&self, joint: usize) -> (f64, f64) {
        self.inner().joint_friction(joint)
    }
    fn set_joint_friction(
        &mut self,
        joint: usize,
        damping: f64,
        frictionloss_nm: f64,
    ) -> Result<(), PlantError> {
        self.inner_mut()
            .set_joint_friction(joint, damping, frictionloss_nm)
    }
}

/// The controller a config asks for.
#[derive(Debug)]
pub enum AnyController {
    /// The paper's scheme: PD + NNFC trained by the sliding-mode law (10).
    Smfel(Box<Fel<Robust>>),
    /// PD alone.
    Pd(Pd),
    /// Computed torque on the (believed) analytic model.
    ComputedTorque(Box<ComputedTorque>),
    /// PD + the bias-only sliding-mode integrator.
    Integrator(Integrator),
    /// PID.
    Pid(Pid),
    /// Boundary-layer sliding-mode control.
    Smc(Smc),
    /// PD + NNFC trained by the gradient law.
    FelGradient(Box<Fel<Gradient>>),
}

impl AnyController {
    /// Builds the controller of `config` for the arm in `model` (initial weights drawn from
    /// `nn.seed`, joint 1 first; computed torque reads its analytic model from the MJCF).
    pub fn from_config(config: &Config, bound: &Bound, model: &Model) -> Result<Self, ModelError> {
        let pd = bound.pd.clone();
        let dof = pd.kp.len();
        Ok(match config.sim.controller {
            ControllerKind::Pd => AnyController::Pd(pd),
            ControllerKind::ComputedTorque => {
                let mut belief = analytic_model(model)?;
                scale_links(&mut belief, &bound.mass_scale);
                let later = inform(&mut belief, config, model);
                let mut ct = ComputedTorque::new(Box::new(belief), pd);
                if let Some(p) = later {
                    ct = ct.told_of(p);
                }
                AnyController::ComputedTorque(Box::new(ct))
            }
            ControllerKind::Smfel => {
                let laws = (0..dof)
                    .map(|j| {
                        let law = SlidingMode {
                            alpha: bound.alpha[j],
                            delta: bound.delta[j],
                        };
                        match &config.nn.robust {
                            Some(r) => r.law(law),
                            None => Robust::paper(law),
                        }
                    })
                    .collect();
                AnyController::Smfel(Box::new(fel(config, pd, laws)))
            }
            ControllerKind::FelGradient => {
                let laws = (0..dof).map(|j| Gradient { eta: bound.eta[j] }).collect();
                AnyController::FelGradient(Box::new(fel(config, pd, laws)))
            }
            ControllerKind::Integrator => {
                let c = Integrator::new(pd, bound.alpha.clone(), bound.delta.clone());
                AnyController::Integrator(match config.nn.freeze_after_s {
                    Some(t) => c.frozen_after(t),
                    None => c,
                })
            }
            ControllerKind::Pid => AnyController::Pid(Pid::new(pd, bound.ki.clone())),
            ControllerKind::Smc => AnyController::Smc(Smc {
                pd,
                gain: bound.smc_gain.clone(),
                phi: bound.smc_phi.clone(),
            }),
        })
    }

    /// The PD part (the CFC; computed torque's outer-loop gains).
    pub fn pd(&self) -> &Pd {
        match self {
            AnyController::Smfel(s) => s.pd(),
            AnyController::FelGradient(s) => s.pd(),
            AnyController::Pd(p) => p,
            AnyController::ComputedTorque(c) => &c.pd,
            AnyController::Integrator(c) => &c.pd,
            AnyController::Pid(c) => &c.pd,
            AnyController::Smc(c) => &c.pd,
        }
    }

    /// The networks' weights, for the feedback-error-learning controllers.
    pub fn weights(&self) -> Option<Vec<NetworkWeights>> {
        match self {
            AnyController::Smfel(s) => Some(s.weights()),
            AnyController::FelGradient(s) => Some(s.weights()),
            _ => None,
        }
    }

    /// The networks' weight norms (‖W1‖_F, ‖w2‖), joint 1 first, into `out`, for the
    /// feedback-error-learning controllers; `false` (and `out` untouched) for the others.
    /// Allocates nothing.
    pub fn weight_norms(&self, out: &mut [(f64, f64)]) -> bool {
        let nets = match self {
            AnyController::Smfel(s) => s.networks(),
            AnyController::FelGradient(s) => s.networks(),
            _ => return false,
        };
        for (o, n) in out.iter_mut().zip(nets) {
            *o = (n.w1().norm(), n.w2().norm());
        }
        true
    }

    /// Theorem 2.2's bounds as measured so far, for the sliding-mode controller.
    pub fn theorem_bounds(&self) -> Option<&[TheoremBounds]> {
        match self {
            AnyController::Smfel(s) => Some(s.bounds()),
            _ => None,
        }
    }

    fn inner(&self) -> &dyn Controller {
        match self {
            AnyController::Smfel(c) => c.as_ref(),
            AnyController::Pd(c) => c,
            AnyController::ComputedTorque(c) => c.as_ref(),
            AnyController::Integrator(c) => c,
            AnyController::Pid(c) => c,
            AnyController::Smc(c) => c,
            AnyController::FelGradient(c) => c.as_ref(),
        }
    }
}

/// A feedback-error-learning controller of `config` with one law per joint: initial weights
/// drawn from `nn.seed`, joint 1 first, frozen after `nn.freeze_after_s` if given.
fn fel<L: LearningLaw>(config: &Config, pd: Pd, laws: Vec<L>) -> Fel<L> {
    let nn = &config.nn;
    let mut rng = ChaCha8Rng::seed_from_u64(nn.seed);
    let nets = (0..laws.len())
        .map(|_| {
            Network::random(
                nn.activation,
                nn.hidden,
                nn.inputs.len(),
                nn.init_range,
                &mut rng,
            )
        })
        .collect();
    let mut fel = Fel::new(pd, laws, nn.inputs.clone(), nets);
    if config.log.network || config.log.seconds {
        fel = fel.with_diagnostics();
    }
    match nn.freeze_after_s {
        Some(t) => fel.frozen_after(t),
        None => fel,
    }
}

/// With `scenario.model_error.informed`, tells the believed model what it can model of the
/// other scenarios: a payload present from the start and the added viscous damping. A payload
/// that arrives later is returned, for the controller to take on at its time.
fn inform(belief: &mut AnalyticModel, config: &Config, model: &Model) -> Option<ToldPayload> {
    let informed = config
        .scenario
        .model_error
        .as_ref()
        .is_some_and(|m| m.informed);
    let set = config.scenario.bind(
        &config.origin,
        model.path(),
        &belief.robot().clone(),
        config.sim.dt_s,
    );
    let (true, Ok(set)) = (informed, set) else {
        return None;
    };
    let mut later = None;
    if let Some(p) = set.payload {
        if p.at_s <= 0.0 {
            Dynamics::add_payload(
                belief,
                p.joint,
                p.mass_kg,
                p.inertia_factor,
                p.inertia_iso_kgm2,
            );
        } else {
            later = Some(ToldPayload {
                at_s: p.at_s,
                joint: p.joint,
                mass_kg: p.mass_kg,
                inertia_factor: p.inertia_factor,
                inertia_iso_kgm2: p.inertia_iso_kgm2,
            });
        }
    }
    if let Some(f) = set.friction {
        for (j, d) in f.damping.iter().enumerate() {
            let now = belief.damping_nominal(j);
            Dynamics::set_damping(belief, j, now + d);
        }
    }
    later
}

/// Condition (11) with the design bounds of `nn.robust`'s projection, when it is on.
fn design_check(check: TheoremCheck, config: &Config) -> TheoremCheck {
    let Some(robust) = &config.nn.robust else {
        return check;
    };
    match robust.design_bounds() {
        Some(design) => {
            let alpha = robust.alpha_min.unwrap_or(check.alpha).min(check.alpha);
            check.with_design(design, config.nn.activation.max_slope(), alpha)
        }
        None => check,
    }
}

fn scale_links(model: &mut AnalyticModel, scale: &DVector<f64>) {
    for (j, &factor) in scale.iter().enumerate() {
        if factor != 1.0 {
            model.scale_link(j, factor);
        }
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

impl Controller for AnyController {
    fn name(&self) -> &'static str {
        self.inner().name()
    }
    fn dof(&self) -> usize {
        self.inner().dof()
    }
    fn channels(&self) -> &'static [&'static str] {
        self.inner().channels()
    }
    fn diagnostics(&self) -> &'static [&'static str] {
        self.inner().diagnostics()
    }
    // A static match, not `inner_mut`: the per-step path stays free of dynamic dispatch.
    fn update(&mut self, input: &ControlInput, out: &mut ControlOutput) {
        match self {
            AnyController::Smfel(c) => c.update(input, out),
            AnyController::Pd(c) => c.update(input, out),
            AnyController::ComputedTorque(c) => c.update(input, out),
            AnyController::Integrator(c) => c.update(input, out),
            AnyController::Pid(c) => c.update(input, out),
            AnyController::Smc(c) => c.update(input, out),
            AnyController::FelGradient(c) => c.update(input, out),
        }
    }
}

/// Everything a run sets up before its loop: the arm, the plant at its start, the controller,
/// the bound config and the loop parameters.
#[derive(Debug)]
pub struct Setup {
    /// The loaded model.
    pub model: Arc<Model>,
    /// The arm read from it.
    pub robot: Arc<Robot>,
    /// The config's per-joint values for that arm.
    pub bound: Bound,
    /// The plant, reset to the reference's start, at rest.
    pub plant: AnyPlant,
    /// The controller.
    pub controller: AnyController,
    /// The loop parameters.
    pub params: SimParams,
    /// The scenarios of `[scenario.*]`, those that act from the start already applied.
    pub scenarios: ScenarioSet,
}

impl Setup {
    /// Loads the model, reads the arm, binds the config to it, builds plant and controller.
    pub fn new(model_path: &Path, config: &Config, kind: PlantKind) -> Result<Self, RunError> {
        let mut loaded = Model::from_xml(model_path).map_err(ModelError::from)?;
        // Friction loss added by a scenario is a constraint: the solver must stay on for it.
        let adds_friction_loss = config
            .scenario
            .friction
            .as_ref()
            .is_some_and(|f| f.frictionloss_nm.values().iter().any(|&v| v != 0.0));
        if !adds_friction_loss {
            skip_idle_solver(&mut loaded);
        }
        let model = Arc::new(loaded);
        let robot = Arc::new(Robot::from_model(&model)?);
        let bound = config.bind(model_path, &robot.joint_names())?;
        let mut plant = AnyPlant::new(kind, &model, &robot)?;
        sim::substeps(config.sim.dt_s, plant.timestep_s()).map_err(|source| {
            RunError::Incompatible {
                model: model_path.to_path_buf(),
                source,
            }
        })?;
        let mut scenarios =
            config
                .scenario
                .bind(&config.origin, model_path, &robot, config.sim.dt_s)?;
        let controller = AnyController::from_config(config, &bound, &model)?;
        plant.reset(bound.reference.start().as_slice(), &vec![0.0; robot.dof()]);
        start_scenarios(&mut scenarios, &mut plant, config, kind)?;
        let params = SimParams {
            dt_s: config.sim.dt_s,
            steps: config.steps(),
            max_abs_dq_rad_s: config.sim.max_abs_dq_rad_s,
            lambda: bound.pd.lambda(),
        };
        Ok(Setup {
            model,
            robot,
            bound,
            plant,
            controller,
            params,
            scenarios,
        })
    }

    /// The metrics of a run under `config` with this setup's controller, with the ideal torque
    /// of the reference when the analytic model accepts the arm.
    pub fn metrics(&self, config: &Config) -> Metrics {
        let out = ControlOutput::for_controller(&self.controller);
        let metrics = Metrics::new(
            metrics_params(config, &self.bound),
            self.robot.dof(),
            self.params.steps,
            out.channel_index("tau_c"),
        );
        match analytic_model(&self.model) {
            Ok(model) => metrics.with_ideal_torque(model),
            Err(_) => metrics,
        }
    }
}

/// Applies what the scenarios do from the start; a plant that cannot is a config error naming
/// the scenario's table.
fn start_scenarios(
    scenarios: &mut ScenarioSet,
    plant: &mut AnyPlant,
    config: &Config,
    kind: PlantKind,
) -> Result<(), RunError> {
    scenarios.start(plant).map_err(|(name, e)| {
        RunError::Config(ConfigError::Key {
            origin: config.origin.clone(),
            key: format!("scenario.{name}"),
            message: format!("cannot act on the {} plant: {e}", kind.name()),
        })
    })
}

/// Disables MuJoCo's constraint solver on a model that cannot produce a constraint
/// ([`Model::may_have_constraints`]): it would find nothing to solve, at about 5 % of each
/// `mj_step` on the paper's arm (`smfel bench`, `a1_mj_step_no_constraint`); every number of
/// a step stays the same (tests/scale.rs compares the logs byte for byte). Whatever changes a
/// model so that it has constraints must do so before this (or clear the flag again).
pub fn skip_idle_solver(model: &mut Model) -> bool {
    if model.may_have_constraints() {
        return false;
    }
    model.set_disabled(crate::mujoco::DisableFlag::Constraint, true);
    true
}

/// The metric definitions of a run under `config` on the arm `bound` is bound to.
pub fn metrics_params(config: &Config, bound: &Bound) -> MetricsParams {
    MetricsParams {
        transient_s: config.metrics.transient_s,
        elim_fraction: config.metrics.elim_fraction,
        window_s: config.metrics.window_s,
        delta: bound.delta.clone(),
        kd: bound.pd.kd.clone(),
        dt_s: config.sim.dt_s,
    }
}

/// Every file a run writes: all of them are results that `--force` protects. `network.csv` is
/// written only when asked for (`log.network`); a previous run's is removed otherwise.
pub const OUTPUTS: [&str; 8] = [
    TRAJECTORY_CSV,
    TRAJECTORY_ARROW,
    SUMMARY_JSON,
    FIG4_PNG,
    FIG5_PNG,
    NETWORK_CSV,
    NETWORK_PNG,
    SECONDS_CSV,
];

fn output_error(source: WriteError) -> RunError {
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

/// Where a run's PD-alone baseline comes from.
#[derive(Debug, Clone)]
pub enum BaselinePlan {
    /// The run computes it (when `sim.baseline` and the controller is not PD alone): on a
    /// second thread beside the loop when a core is free (more than one core and not inside a
    /// sweep's thread pool), else after the loop.
    Run,
    /// Computed elsewhere (for runs of the same [`baseline_key`]); used as the run would use
    /// its own (only when the run completes).
    Given(BaselineEnd),
    /// Shared by the runs of one [`baseline_key`] (a sweep's points): the first run that needs
    /// it computes it, after its own loop; the others wait for it and use it.
    Once(Arc<std::sync::OnceLock<BaselineEnd>>),
}

/// [`run`] with the baseline from `plan`.
pub fn run_with(
    opts: &RunOptions,
    stop: &AtomicBool,
    extra: &mut impl Observer,
    plan: BaselinePlan,
) -> Result<RunReport, RunError> {
    let config = &opts.config;
    if opts.model.to_str().is_none() {
        return Err(RunError::Model(ModelError::Unsupported {
            path: opts.model.clone(),
            reason: "the model path is not valid UTF-8 (summary.json records it as text)".into(),
        }));
    }
    if opts.plots {
        plot::ensure_font()?;
    }
    let Setup {
        model,
        robot,
        bound,
        mut plant,
        mut controller,
        params,
        mut scenarios,
    } = Setup::new(&opts.model, config, opts.plant)?;

    let mut out = OutputDir::open(&opts.out_dir, &OUTPUTS, opts.force)?;
    let traj_file = config.log.trajectory.file_name();
    let csv_path = out.path(traj_file.unwrap_or(TRAJECTORY_CSV));
    let initial_weights = controller.weights();
    let dof = robot.dof();
    let mut csv_tmp = None;
    let log = match traj_file {
        Some(name) => {
            let (file, tmp) = out.create(name).map_err(output_error)?;
            csv_tmp = Some(tmp);
            let format = config.log.trajectory;
            TrajectoryLog::from_file(
                format,
                file,
                &csv_path,
                dof,
                controller.channels(),
                scenarios.changes_measurement(),
            )
            .map_err(output_error)?
        }
        None => TrajectoryLog::Off,
    };
    // `log.every`: the log sees every N-th step; metrics, claims and figures every step.
    let mut csv = Every::new(log, config.log.every);
    // The figures' curves, kept in memory while the loop runs (no log is read back).
    let mut plot_data = opts
        .plots
        .then(|| PlotRecorder::new(dof, params.steps, controller.channels()));
    let tau_c = ControlOutput::for_controller(&controller).channel_index("tau_c");
    let mut metrics = Metrics::new(metrics_params(config, &bound), dof, params.steps, tau_c);
    // The ideal torque τ* of the reference needs the analytic model; without it (an arm the
    // model refuses) the torque claims read n/a with the reason.
    let ideal = analytic_model(&model);
    if let Ok(chain) = &ideal {
        metrics = metrics.with_ideal_torque(chain.clone());
    }
    let diagnostics = controller.diagnostics();
    let mut network_stats = NetworkStats::new(
        NetworkParams {
            transient_s: config.metrics.transient_s,
            freeze_after_s: config.nn.freeze_after_s,
            steps: params.steps,
            saturation_threshold: SATURATION_THRESHOLD,
        },
        dof,
        diagnostics,
        tau_c,
    );
    let network_csv = out.path(NETWORK_CSV);
    let mut network_tmp = None;
    let mut network_log = match (&network_stats, config.log.network) {
        (Some(_), true) => {
            let (file, tmp) = out.create(NETWORK_CSV).map_err(output_error)?;
            network_tmp = Some(tmp);
            Some(
                NetworkLog::from_file(file, &network_csv, dof, diagnostics)
                    .map_err(output_error)?,
            )
        }
        _ => None,
    };
    let seconds_csv = out.path(SECONDS_CSV);
    let mut seconds_log = if config.log.seconds {
        let (file, _) = out.create(SECONDS_CSV).map_err(output_error)?;
        let log =
            SecondsLog::from_file(file, &seconds_csv, dof, config.sim.dt_s, diagnostics, tau_c)
                .map_err(output_error)?;
        Some(log)
    } else {
        None
    };
    let ideal_for_baseline = ideal.as_ref().ok().cloned();
    let mut pending = match (&plan, &controller) {
        (BaselinePlan::Run, c) if config.sim.baseline && !matches!(c, AnyController::Pd(_)) => {
            spawn_baseline(
                c.pd().clone(),
                ideal_for_baseline,
                opts.plant,
                &model,
                &robot,
                &bound,
                config,
                &params,
            )
        }
        _ => None,
    };
    let mut probe = NormProbe {
        inner: &mut controller,
        at_step: params.steps * 3 / 4,
        norms: vec![(f64::NAN, f64::NAN); dof],
        taken: false,
    };
    let result = sim::run(
        &mut plant,
        &mut probe,
        &bound.reference,
        &mut scenarios,
        &params,
        &mut (
            (&mut csv, &mut network_log),
            (
                (&mut metrics, &mut network_stats),
                ((&mut seconds_log, &mut plot_data), extra),
            ),
        ),
        stop,
    );
    let mut finish_logs = |csv: &mut Every<TrajectoryLog>, net: &mut Option<NetworkLog>| {
        csv.inner.finish()?;
        seconds_log.as_mut().map_or(Ok(()), SecondsLog::finish)?;
        net.as_mut().map_or(Ok(()), NetworkLog::finish)
    };
    let (mut status, rows, failure) = match result {
        Ok(outcome) => match finish_logs(&mut csv, &mut network_log) {
            Ok(()) => (outcome.status, outcome.rows, None),
            Err(e) => (output_failed(outcome.rows, &e), outcome.rows, Some(e)),
        },
        Err(SimError::Record { source, rows }) => {
            (output_failed(rows, &source), rows, Some(source))
        }
        Err(source) => {
            return Err(RunError::Incompatible {
                model: opts.model.clone(),
                source,
            })
        }
    };
    drop(csv);
    drop(network_log);
    let failed_file = |path: &Path| failure.as_ref().filter(|e| e.path == path);
    let mut outputs = vec![match traj_file {
        Some(name) => written(name, failed_file(&csv_path)),
        None => OutputState {
            file: TRAJECTORY_CSV.into(),
            state: "skipped".into(),
            reason: Some("log.trajectory = \"none\"".into()),
        },
    }];
    if config.log.network && network_stats.is_some() {
        outputs.push(written(NETWORK_CSV, failed_file(&network_csv)));
    }
    if config.log.seconds {
        outputs.push(written(SECONDS_CSV, failed_file(&seconds_csv)));
    }
    let network = network_stats.as_ref().map(NetworkStats::finish);
    let (norms_at_75pct, taken) = (probe.norms, probe.taken);

    let mut joint_metrics = metrics.finish();
    let planned_s = params.steps as f64 * params.dt_s;
    let mut norms_at_end = vec![(f64::NAN, f64::NAN); dof];
    let weights_missing = if !controller.weight_norms(&mut norms_at_end) {
        Some(format!("{} has no weights", controller.name()))
    } else if planned_s < 2.0 * config.metrics.transient_s {
        Some(format!(
            "a run of {planned_s} s, shorter than 2 × transient = {} s",
            2.0 * config.metrics.transient_s
        ))
    } else if !taken {
        Some("the run ended before 75 % of it".into())
    } else {
        for (m, (a, b)) in joint_metrics
            .iter_mut()
            .zip(norms_at_75pct.iter().zip(&norms_at_end))
        {
            m.set_weight_norms(*a, *b);
        }
        None
    };
    let evidence = report::Evidence {
        ideal_torque_missing: ideal.as_ref().err().map(|e| format!("no τ*: {e}")),
        weights_missing,
    };
    let theorem: Option<Vec<TheoremCheck>> = controller.theorem_bounds().map(|b| {
        b.iter()
            .zip(&joint_metrics)
            .zip(bound.alpha.iter())
            .map(|((b, m), alpha)| TheoremCheck::new(*b, config.nn.hidden, *alpha, m))
            .map(|c| design_check(c, config))
            .collect()
    });
    // Every controller but PD alone itself is compared with PD alone.
    let baseline = match (&controller, &status) {
        (c, Status::Completed) if config.sim.baseline && !matches!(c, AnyController::Pd(_)) => {
            let own = || {
                pd_baseline(
                    c.pd().clone(),
                    ideal.as_ref().ok(),
                    opts.plant,
                    &model,
                    &robot,
                    &bound,
                    config,
                    &params,
                    stop,
                )
            };
            let end = match (&plan, pending.take()) {
                (BaselinePlan::Given(end), _) => end.clone(),
                (BaselinePlan::Once(cell), _) => cell
                    .get_or_init(|| {
                        // An error here would have stopped this run's own set-up: the plant is
                        // built from the same model.
                        own().unwrap_or(BaselineEnd::Done(None))
                    })
                    .clone(),
                (_, Some(thread)) => thread.join(stop)?,
                (_, None) => own()?,
            };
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

    if opts.plots && rows >= 2 && failure.is_none() && status_allows_figures(&status) {
        // A run that stopped early has buckets sized for the planned steps: its full CSV, when
        // there is one, gives the finer ones its figures always had.
        let full_csv = (config.log.trajectory == crate::log::TrajectoryFormat::Csv
            && config.log.every == 1)
            .then_some(csv_tmp.as_ref())
            .flatten();
        let data = match (rows < params.steps, full_csv) {
            (true, Some(tmp)) => PlotData::from_csv(tmp, dof),
            _ => plot_data
                .map(PlotRecorder::finish)
                .ok_or_else(|| PlotError::Read {
                    path: csv_path.clone(),
                    reason: "no figure data was kept".into(),
                }),
        };
        outputs.extend(draw_figures(
            opts,
            &controller,
            data,
            &params,
            dof,
            &mut out,
            stop,
        ));
        if let Some(tmp) = &network_tmp {
            outputs.push(draw_network_figure(tmp, dof, &mut out, stop));
        }
        if outputs.iter().any(|o| o.state == "skipped") && stop.load(Ordering::Relaxed) {
            status = interrupted(rows, params.dt_s, Phase::Figures);
        }
    } else {
        let reason = if opts.plots {
            "no complete trajectory to draw"
        } else {
            "--no-plots"
        };
        for name in [FIG4_PNG, FIG5_PNG] {
            outputs.push(OutputState {
                file: name.into(),
                state: "skipped".into(),
                reason: Some(reason.into()),
            });
        }
    }
    outputs.push(OutputState {
        file: SUMMARY_JSON.into(),
        state: "written".into(),
        reason: None,
    });

    let claims = report::claims(
        &joint_metrics,
        theorem.as_deref(),
        baseline.as_ref(),
        config.metrics.transient_s,
        &evidence,
        &status,
    );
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
    };
    let summary_path = out.path(SUMMARY_JSON);
    let written = out
        .create(SUMMARY_JSON)
        .and_then(|(file, _)| write_summary(&summary, network.as_ref(), file, &summary_path));
    if written.is_err() {
        out.discard(SUMMARY_JSON);
    }
    // Whatever was computed is kept: the staged files go into place even when one failed.
    let committed = out.finish();
    if let Some(source) = failure {
        return Err(RunError::Output {
            source,
            summary_written: written.is_ok() && committed.is_ok(),
        });
    }
    written.and(committed).map_err(output_error)?;
    if let Some(failed) = summary.outputs.iter().find(|o| o.state == "failed") {
        return Err(RunError::Output {
            source: WriteError {
                path: opts.out_dir.join(&failed.file),
                source: std::io::Error::other(failed.reason.clone().unwrap_or_default()),
            },
            summary_written: true,
        });
    }
    Ok(RunReport {
        summary,
        out_dir: opts.out_dir.clone(),
        network,
    })
}

/// `summary.json` with the `network` key after the summary's own keys, for the controllers
/// with networks. (The key would belong in [`Summary`] itself; it is added here so that the
/// report module, which another line of work is changing, stays untouched. [`Summary`] reads
/// such a file back, ignoring the key.)
fn write_summary(
    summary: &Summary,
    network: Option<&NetworkSummary>,
    mut file: std::fs::File,
    path: &Path,
) -> Result<(), WriteError> {
    use std::io::Write;
    #[derive(serde::Serialize)]
    struct WithNetwork<'a> {
        #[serde(flatten)]
        summary: &'a Summary,
        #[serde(skip_serializing_if = "Option::is_none")]
        network: Option<&'a NetworkSummary>,
    }
    let Some(network) = network else {
        return summary.write_to(file, path);
    };
    let err = |source| WriteError {
        path: path.to_path_buf(),
        source,
    };
    let value = WithNetwork {
        summary,
        network: Some(network),
    };
    let mut text = serde_json::to_vec_pretty(&value).map_err(|e| err(std::io::Error::other(e)))?;
    text.push(b'\n');
    file.write_all(&text).map_err(err)?;
    file.sync_all().map_err(err)
}

fn written(name: &str, failure: Option<&WriteError>) -> OutputState {
    OutputState {
        file: name.into(),
        state: if failure.is_some() {
            "failed"
        } else {
            "written"
        }
        .into(),
        reason: failure.map(|e| e.to_string()),
    }
}

fn status_allows_figures(status: &Status) -> bool {
    !matches!(
        status,
        Status::Interrupted { .. } | Status::OutputFailed { .. }
    )
}

fn interrupted(rows: u64, dt_s: f64, phase: Phase) -> Status {
    Status::Interrupted {
        step: rows,
        t_s: rows as f64 * dt_s,
        phase,
    }
}

/// How the PD-alone baseline ended.
#[derive(Debug, Clone)]
pub enum BaselineEnd {
    /// It ran: its metrics, or `None` when it diverged.
    Done(Option<Baseline>),
    /// A signal stopped it.
    Interrupted,
}

/// The classical alternative on the same plant and reference: PD alone with the same gains,
/// metrics only; `None` when it diverged.
#[allow(clippy::too_many_arguments)]
fn pd_baseline(
    pd: Pd,
    ideal: Option<&AnalyticModel>,
    kind: PlantKind,
    model: &Arc<Model>,
    robot: &Arc<Robot>,
    bound: &Bound,
    config: &Config,
    params: &SimParams,
    stop: &AtomicBool,
) -> Result<BaselineEnd, RunError> {
    let mut controller = pd;
    let mut plant = AnyPlant::new(kind, model, robot)?;
    plant.reset(bound.reference.start().as_slice(), &vec![0.0; robot.dof()]);
    // The same scenarios (their seeds too) as the run it is compared with.
    let mut scenarios =
        config
            .scenario
            .bind(&config.origin, model.path(), robot, config.sim.dt_s)?;
    start_scenarios(&mut scenarios, &mut plant, config, kind)?;
    let tau_c = ControlOutput::for_controller(&controller).channel_index("tau_c");
    let mut metrics = Metrics::new(
        metrics_params(config, bound),
        robot.dof(),
        params.steps,
        tau_c,
    );
    if let Some(model) = ideal {
        metrics = metrics.with_ideal_torque(model.clone());
    }
    let outcome = sim::run(
        &mut plant,
        &mut controller,
        &bound.reference,
        &mut scenarios,
        params,
        &mut metrics,
        stop,
    );
    Ok(match outcome {
        Ok(outcome) => match outcome.status {
            Status::Completed => BaselineEnd::Done(Some(Baseline {
                controller: "pd".into(),
                metrics: metrics.finish(),
            })),
            Status::Interrupted { .. } => BaselineEnd::Interrupted,
            Status::Diverged { .. } | Status::OutputFailed { .. } => BaselineEnd::Done(None),
        },
        Err(_) => BaselineEnd::Done(None),
    })
}

/// A PD-alone baseline running on a thread of its own beside the loop.
struct PendingBaseline {
    handle: Option<std::thread::JoinHandle<Result<BaselineEnd, RunError>>>,
    /// Raised when the run's own `stop` is: the thread cannot borrow it.
    stop: Arc<AtomicBool>,
}

impl PendingBaseline {
    /// Waits for it, passing a signal on.
    fn join(mut self, stop: &AtomicBool) -> Result<BaselineEnd, RunError> {
        let Some(handle) = self.handle.take() else {
            return Ok(BaselineEnd::Done(None));
        };
        while !handle.is_finished() {
            if stop.load(Ordering::Relaxed) {
                self.stop.store(true, Ordering::Relaxed);
            }
            std::thread::sleep(std::time::Duration::from_millis(1));
        }
        if stop.load(Ordering::Relaxed) {
            self.stop.store(true, Ordering::Relaxed);
        }
        match handle.join() {
            Ok(result) => result,
            Err(payload) => std::panic::resume_unwind(payload),
        }
    }
}

impl Drop for PendingBaseline {
    fn drop(&mut self) {
        // A run that ends without reading its baseline stops it.
        self.stop.store(true, Ordering::Relaxed);
    }
}

/// Whether a second core is free for the baseline: more than one core, and not on a thread of
/// rayon's pool (a sweep keeps every core busy with its points).
fn core_free() -> bool {
    rayon::current_thread_index().is_none()
        && std::thread::available_parallelism().is_ok_and(|n| n.get() >= 2)
}

/// Starts [`pd_baseline`] on its own thread when a core is free; `None` otherwise (the run then
/// computes it after its loop).
#[allow(clippy::too_many_arguments)]
fn spawn_baseline(
    pd: Pd,
    ideal: Option<AnalyticModel>,
    kind: PlantKind,
    model: &Arc<Model>,
    robot: &Arc<Robot>,
    bound: &Bound,
    config: &Config,
    params: &SimParams,
) -> Option<PendingBaseline> {
    if !core_free() {
        return None;
    }
    let stop = Arc::new(AtomicBool::new(false));
    let (model, robot, bound) = (Arc::clone(model), Arc::clone(robot), bound.clone());
    let (config, params, flag) = (config.clone(), params.clone(), Arc::clone(&stop));
    let handle = std::thread::Builder::new()
        .name("smfel-baseline".into())
        .spawn(move || {
            pd_baseline(
                pd,
                ideal.as_ref(),
                kind,
                &model,
                &robot,
                &bound,
                &config,
                &params,
                &flag,
            )
        })
        .ok()?;
    Some(PendingBaseline {
        handle: Some(handle),
        stop,
    })
}

/// What a run's PD-alone baseline depends on, as text: the model, the plant and the config
/// with the keys that only the run's own controller reads reset (the controller, the network
/// and its law except `nn.delta`, which the metrics read, the ablation controllers' tables and
/// `[log]`). Runs with equal keys have the same baseline; `None` when the run has none (PD
/// alone, or `sim.baseline = false`). Keys that other tables add are kept, so a run differing
/// in them is never given another run's baseline.
pub fn baseline_key(opts: &RunOptions) -> Option<String> {
    let c = &opts.config;
    if !c.sim.baseline || c.sim.controller == ControllerKind::Pd {
        return None;
    }
    let mut config = c.clone();
    config.sim.controller = ControllerKind::Pd;
    let nn = &mut config.nn;
    nn.hidden = 0;
    nn.inputs.clear();
    nn.alpha = PerJoint::All(0.0);
    nn.init_range = 0.0;
    nn.seed = 0;
    nn.eta = PerJoint::All(0.0);
    nn.freeze_after_s = None;
    nn.robust = None;
    nn.activation = crate::control::fel::network::Activation::Tanh;
    config.computed_torque.mass_scale = PerJoint::All(1.0);
    config.pid = Default::default();
    config.smc = Default::default();
    config.log = Default::default();
    let text = serde_json::to_string(&config).ok()?;
    Some(format!(
        "{}|{}|{text}",
        opts.model.display(),
        opts.plant.name()
    ))
}

/// Draws Fig. 4 and Fig. 5 from the run's curves into staged PNGs; a figure that fails is
/// recorded (and its file discarded), a signal skips the rest.
fn draw_figures(
    opts: &RunOptions,
    controller: &AnyController,
    data: Result<PlotData, PlotError>,
    params: &SimParams,
    dof: usize,
    out: &mut OutputDir,
    stop: &AtomicBool,
) -> Vec<OutputState> {
    let config = &opts.config;
    let alpha = match controller {
        AnyController::Smfel(_) | AnyController::Integrator(_) => match &config.nn.alpha {
            PerJoint::All(a) => format!(", α = {a}"),
            PerJoint::Each(a) => format!(", α = {a:?}"),
        },
        _ => String::new(),
    };
    let gains = |v: &DVector<f64>| format!("{:?}", v.as_slice());
    let pd = controller.pd();
    let tag = if dof <= 2 {
        format!(
            "{} on {}{alpha}, kP = {}, kD = {}",
            controller.name(),
            opts.model.display(),
            gains(&pd.kp),
            gains(&pd.kd)
        )
    } else {
        format!(
            "{} on {} (gains in summary.json)",
            controller.name(),
            opts.model.display()
        )
    };
    let mut states = Vec::new();
    for name in [FIG4_PNG, FIG5_PNG] {
        if stop.load(Ordering::Relaxed) {
            states.push(OutputState {
                file: name.into(),
                state: "skipped".into(),
                reason: Some("interrupted".into()),
            });
            continue;
        }
        let drawn = data.as_ref().map_err(|e| e.to_string()).and_then(|data| {
            let (_, tmp) = out.create(name).map_err(|e| e.to_string())?;
            let result = if name == FIG4_PNG {
                plot::fig4(data, &tmp, &format!("Tracking (Fig. 4): {tag}"))
            } else {
                plot::fig5(
                    data,
                    &tmp,
                    params.lambda.as_slice(),
                    config.metrics.transient_s,
                    &format!("Phase plane (Fig. 5): {tag}"),
                )
            };
            result.map_err(|e| e.to_string())
        });
        states.push(match drawn {
            Ok(()) => OutputState {
                file: name.into(),
                state: "written".into(),
                reason: None,
            },
            Err(reason) => {
                out.discard(name);
                OutputState {
                    file: name.into(),
                    state: "failed".into(),
                    reason: Some(reason),
                }
            }
        });
    }
    states
}

/// Draws `network.png` from the staged `network.csv`; a failure is recorded and its file
/// discarded, a signal skips it.
fn draw_network_figure(
    network_csv: &Path,
    dof: usize,
    out: &mut OutputDir,
    stop: &AtomicBool,
) -> OutputState {
    let state = |state: &str, reason: Option<String>| OutputState {
        file: NETWORK_PNG.into(),
        state: state.into(),
        reason,
    };
    if stop.load(Ordering::Relaxed) {
        return state("skipped", Some("interrupted".into()));
    }
    let drawn = plot::ColumnCurves::from_csv(network_csv, &plot::network_figure_columns(dof))
        .map_err(|e| e.to_string())
        .and_then(|data| {
            let (_, tmp) = out.create(NETWORK_PNG).map_err(|e| e.to_string())?;
            plot::network_figure(
                &data,
                dof,
                SATURATION_THRESHOLD,
                &tmp,
                "What the networks do (network.csv)",
            )
            .map_err(|e| e.to_string())
        });
    match drawn {
        Ok(()) => state("written", None),
        Err(reason) => {
            out.discard(NETWORK_PNG);
            state("failed", Some(reason))
        }
    }
}

fn output_failed(rows: u64, e: &WriteError) -> Status {
    Status::OutputFailed {
        rows,
        error: e.to_string(),
    }
}
