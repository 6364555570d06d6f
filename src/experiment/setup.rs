//! What a run sets up before its loop: the model, the arm, the bound config, the plant at its
//! start, the controller, the scenarios and the loop parameters.

use std::path::Path;
use std::sync::Arc;

use super::RunError;
use crate::config::registry::BuildError;
use crate::config::{Bound, Config, ConfigError};
use crate::control::any::AnyController;
use crate::control::{ControlOutput, Controller};
use crate::log::{Metrics, MetricsParams};
use crate::mujoco::Model;
use crate::plant::any::{analytic_model, AnyPlant, PlantKind};
use crate::plant::{ModelError, Plant};
use crate::robot::Robot;
use crate::scenario::ScenarioSet;
use crate::sim::{self, SimParams};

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
    /// Loads the model, reads the arm, binds the config to it, builds plant and controller
    /// (the one `sim.controller` names, from [`crate::config::registry`]).
    pub fn new(model_path: &Path, config: &Config, kind: PlantKind) -> Result<Self, RunError> {
        Self::with_controller(model_path, config, kind, AnyController::from_config)
    }

    /// [`Setup::new`] with the controller built by `controller` from the config, its values
    /// for the arm and the model; refused when it has another number of joints than the arm.
    pub fn with_controller(
        model_path: &Path,
        config: &Config,
        kind: PlantKind,
        controller: impl FnOnce(&Config, &Bound, &Model) -> Result<AnyController, BuildError>,
    ) -> Result<Self, RunError> {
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
        let bound = config.bind_for_run(&model, &robot.joint_names())?;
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
        let controller = controller(config, &bound, &model)?;
        if controller.dof() != robot.dof() {
            return Err(RunError::ControllerDof {
                controller: controller.name().into(),
                dof: controller.dof(),
                model: model_path.to_path_buf(),
                joints: robot.dof(),
            });
        }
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
            &self.params,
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
pub(super) fn start_scenarios(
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
    }
}
