//! The plant a run drives, chosen at run time: an enum over the engine and the analytic model
//! that forwards every [`Plant`] method (a static match, no dynamic dispatch per step).

use std::sync::Arc;

use super::{AnalyticPlant, ModelError, MujocoPlant, Plant, PlantError, Snapshot};
use crate::dynamics::payload::PayloadSpec;
use crate::mujoco::Model;
use crate::robot::Robot;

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
                analytic_model(model).and_then(|m| robot.check_analytic(model).map(|()| m))?,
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
    fn add_payload(&mut self, payload: &PayloadSpec) -> Result<(), PlantError> {
        self.inner_mut().add_payload(payload)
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
