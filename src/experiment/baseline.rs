//! The PD-alone baseline a run is compared with: the same plant, reference and scenarios under
//! PD alone with the same gains, metrics only.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

use super::setup::{metrics_params, start_scenarios};
use super::{RunError, RunOptions};
use crate::config::{Bound, Config, ControllerKind, PerJoint};
use crate::control::pd::Pd;
use crate::control::ControlOutput;
use crate::log::Metrics;
use crate::mujoco::Model;
use crate::plant::any::{AnalyticModel, AnyPlant, PlantKind};
use crate::plant::Plant;
use crate::report::Baseline;
use crate::robot::Robot;
use crate::sim::{self, SimParams, Status};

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

/// The classical alternative on the same plant and reference: PD alone with the same gains,
/// metrics only; `None` when it diverged.
#[allow(clippy::too_many_arguments)]
pub(super) fn pd_baseline(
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
pub(super) struct PendingBaseline {
    handle: Option<std::thread::JoinHandle<Result<BaselineEnd, RunError>>>,
    /// Raised when the run's own `stop` is: the thread cannot borrow it.
    stop: Arc<AtomicBool>,
}

impl PendingBaseline {
    /// Waits for it, passing a signal on.
    pub(super) fn join(mut self, stop: &AtomicBool) -> Result<BaselineEnd, RunError> {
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
pub(super) fn spawn_baseline(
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
