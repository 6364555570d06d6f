//! The PD-alone baseline a run is compared with: the same plant, reference and scenarios under
//! PD alone with the same gains, metrics only.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

use super::setup::{metrics_params, start_scenarios};
use super::{PhasedReference, RunError, RunOptions};
use crate::config::{Bound, Config, ControllerKind, PerJoint};
use crate::control::pd::Pd;
use crate::control::ControlOutput;
use crate::log::phases::PhaseMetrics;
use crate::log::Metrics;
use crate::mujoco::Model;
use crate::plant::any::{AnalyticModel, AnyPlant, PlantKind};
use crate::plant::Plant;
use crate::report::Baseline;
use crate::robot::Robot;
use crate::sim::{self, Observer, SimParams, Status, Step, WriteError};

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

/// How the PD-alone baseline ended.
#[derive(Debug, Clone)]
pub enum BaselineEnd {
    /// It ran: its metrics, or `None` when it diverged.
    Done(Option<Baseline>),
    /// A signal stopped it.
    Interrupted,
}

/// What the PD-alone baseline of a run needs, borrowed from the run: the classical alternative
/// on the same plant, reference and scenarios (their seeds too), PD alone with the run's
/// `[pd]` gains, metrics only.
pub(super) struct BaselineRun<'a> {
    /// The analytic model, for the ideal torque τ* in the metrics.
    pub ideal: Option<&'a AnalyticModel>,
    /// The plant.
    pub kind: PlantKind,
    /// The model.
    pub model: &'a Arc<Model>,
    /// Its arm.
    pub robot: &'a Arc<Robot>,
    /// The run's values for the arm.
    pub bound: &'a Bound,
    /// The run's config.
    pub config: &'a Config,
    /// The loop parameters.
    pub params: &'a SimParams,
    /// The run's reference (its phases').
    pub reference: &'a PhasedReference,
    /// The first control step of each phase (empty without `[[phases]]`).
    pub phase_starts: Vec<u64>,
}

impl<'a> BaselineRun<'a> {
    /// Runs it; `stop` interrupts it (the run's own signal), `abandon` ends it early when the
    /// run will not use it. `None` in the end when it diverged.
    pub fn run(&self, stop: &AtomicBool, abandon: &AtomicBool) -> Result<BaselineEnd, RunError> {
        let (robot, bound, config) = (self.robot, self.bound, self.config);
        let mut controller: Pd = bound.pd.clone();
        let mut plant = AnyPlant::new(self.kind, self.model, robot)?;
        plant.reset(
            self.reference.first().start().as_slice(),
            &vec![0.0; robot.dof()],
        );
        // The same scenarios (their seeds too) as the run it is compared with.
        let mut scenarios =
            config
                .scenario
                .bind(&config.origin, self.model.path(), robot, config.sim.dt_s)?;
        start_scenarios(&mut scenarios, &mut plant, config, self.kind)?;
        let tau_c = ControlOutput::for_controller(&controller).channel_index("tau_c");
        let mut metrics = Metrics::new(
            metrics_params(config, bound),
            robot.dof(),
            self.params,
            tau_c,
        );
        if let Some(model) = self.ideal {
            metrics = metrics.with_ideal_torque(model.clone());
        }
        // PD alone runs the same phases (its RMS e per phase; τ* is not needed for it).
        let mut phase_metrics = (!self.phase_starts.is_empty()).then(|| {
            PhaseMetrics::new(
                self.phase_starts.clone(),
                config.sim.dt_s,
                config.metrics.transient_s,
                robot.dof(),
                tau_c,
                None,
            )
        });
        let outcome = sim::run(
            &mut plant,
            &mut controller,
            self.reference,
            &mut scenarios,
            self.params,
            &mut ((&mut metrics, &mut phase_metrics), Abandon(abandon)),
            stop,
        );
        Ok(match outcome {
            Ok(outcome) => match outcome.status {
                Status::Completed => BaselineEnd::Done(Some(Baseline {
                    controller: "pd".into(),
                    metrics: metrics.finish(),
                    phases_rms_e_rad: phase_metrics.map(|m| {
                        m.finish()
                            .iter()
                            .map(|p| p.iter().map(|j| j.rms_e_rad).collect())
                            .collect()
                    }),
                })),
                Status::Interrupted { .. } => BaselineEnd::Interrupted,
                Status::Diverged { .. } | Status::OutputFailed { .. } => BaselineEnd::Done(None),
            },
            Err(_) => BaselineEnd::Done(None),
        })
    }

    /// The baseline of a completed run, from `plan`: given, shared (computed here by the first
    /// run that needs it), from the thread beside the loop, or computed now.
    pub fn resolve(
        &self,
        plan: &BaselinePlan,
        from_thread: Option<Result<BaselineEnd, RunError>>,
        stop: &AtomicBool,
    ) -> Result<BaselineEnd, RunError> {
        let never = AtomicBool::new(false);
        Ok(match (plan, from_thread) {
            (BaselinePlan::Given(end), _) => end.clone(),
            (BaselinePlan::Once(cell), _) => cell
                .get_or_init(|| {
                    // An error here would have stopped this run's own set-up: the plant is
                    // built from the same model.
                    self.run(stop, &never).unwrap_or(BaselineEnd::Done(None))
                })
                .clone(),
            (_, Some(thread)) => thread?,
            (_, None) => self.run(stop, &never)?,
        })
    }

    /// Starts it on a thread of `scope` beside the run's loop when a core is free; `None`
    /// otherwise (the run then computes it after its loop). The thread sees the run's own
    /// `stop`, so a signal interrupts it at once; `abandon` ends it when its result is not
    /// wanted.
    pub fn spawn<'scope>(
        &'scope self,
        scope: &'scope std::thread::Scope<'scope, '_>,
        stop: &'scope AtomicBool,
        abandon: &'scope AtomicBool,
    ) -> Option<std::thread::ScopedJoinHandle<'scope, Result<BaselineEnd, RunError>>>
    where
        'a: 'scope,
    {
        if !core_free() {
            return None;
        }
        std::thread::Builder::new()
            .name("smfel-baseline".into())
            .spawn_scoped(scope, move || self.run(stop, abandon))
            .ok()
    }
}

/// Ends a baseline loop, as a failed write would, once its flag is raised.
struct Abandon<'a>(&'a AtomicBool);

impl Observer for Abandon<'_> {
    fn observe(&mut self, _step: &Step<'_>) -> Result<(), WriteError> {
        if self.0.load(Ordering::Relaxed) {
            return Err(WriteError {
                path: "baseline".into(),
                source: std::io::Error::other("the run does not use its baseline"),
            });
        }
        Ok(())
    }
}

/// Whether a second core is free for the baseline: more than one core, and not on a thread of
/// rayon's pool (a sweep keeps every core busy with its points).
fn core_free() -> bool {
    rayon::current_thread_index().is_none()
        && std::thread::available_parallelism().is_ok_and(|n| n.get() >= 2)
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
    config.controllers.clear();
    config.log = Default::default();
    let text = serde_json::to_string(&config).ok()?;
    Some(format!(
        "{}|{}|{text}",
        opts.model.display(),
        opts.plant.name()
    ))
}
