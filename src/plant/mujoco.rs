//! The MuJoCo plant: an MJCF serial arm stepped by the engine.

use std::path::Path;
use std::sync::Arc;

use super::{actuate, ModelError, Plant, PlantError, Snapshot};
use crate::dynamics::payload::PayloadSpec;
use crate::mujoco::{Data, Model};
use crate::robot::Robot;

/// The MuJoCo plant.
#[derive(Debug)]
pub struct MujocoPlant {
    data: Data,
    robot: Arc<Robot>,
    /// Control per joint (ctrl of the joint's motor).
    ctrl: Vec<f64>,
    applied: Vec<f64>,
    /// The motor's actuator id per joint.
    actuator: Vec<usize>,
}

impl MujocoPlant {
    /// Loads `path` and reads the arm from it.
    pub fn from_xml(path: impl AsRef<Path>) -> Result<Self, ModelError> {
        let model = Arc::new(Model::from_xml(path)?);
        let robot = Arc::new(Robot::from_model(&model)?);
        Self::new(model, robot)
    }

    /// Wraps an already loaded model and the arm read from it.
    pub fn new(model: Arc<Model>, robot: Arc<Robot>) -> Result<Self, ModelError> {
        let n = robot.dof();
        Ok(MujocoPlant {
            data: Data::new(model)?,
            actuator: robot.actuators.iter().map(|a| a.id).collect(),
            robot,
            ctrl: vec![0.0; n],
            applied: vec![0.0; n],
        })
    }

    /// The underlying MuJoCo data, for cross-checks.
    pub fn data(&self) -> &Data {
        &self.data
    }

    /// The underlying MuJoCo data, writable, for cross-checks.
    pub fn data_mut(&mut self) -> &mut Data {
        &mut self.data
    }

    /// The model.
    pub fn model(&self) -> &Arc<Model> {
        self.data.model()
    }

    /// The arm.
    pub fn robot(&self) -> &Arc<Robot> {
        &self.robot
    }
}

impl Plant for MujocoPlant {
    fn dof(&self) -> usize {
        self.robot.dof()
    }
    fn timestep_s(&self) -> f64 {
        self.data.model().timestep_s()
    }
    fn time_s(&self) -> f64 {
        self.data.time_s()
    }
    fn q(&self) -> &[f64] {
        self.data.qpos()
    }
    fn dq(&self) -> &[f64] {
        self.data.qvel()
    }
    fn reset(&mut self, q: &[f64], dq: &[f64]) {
        self.data.reset();
        self.data.qpos_mut().copy_from_slice(q);
        self.data.qvel_mut().copy_from_slice(dq);
        self.ctrl.fill(0.0);
        self.applied.fill(0.0);
    }
    fn set_torque(&mut self, tau_nm: &[f64]) {
        actuate(&self.robot, tau_nm, &mut self.ctrl, &mut self.applied);
        let ctrl = self.data.ctrl_mut();
        for (j, &a) in self.actuator.iter().enumerate() {
            ctrl[a] = self.ctrl[j];
        }
    }
    fn applied_torque(&self) -> &[f64] {
        &self.applied
    }
    fn set_external_torque(&mut self, tau_nm: &[f64]) {
        self.data.qfrc_applied_mut().copy_from_slice(tau_nm);
    }
    fn step(&mut self) -> Result<(), PlantError> {
        self.data.step()?;
        Ok(())
    }
    fn snapshot(&self, into: &mut Snapshot) {
        into.time_s = self.data.time_s();
        copy_into(&mut into.q, self.data.qpos());
        copy_into(&mut into.dq, self.data.qvel());
        copy_into(&mut into.torque, &self.ctrl);
        copy_into(&mut into.external, self.data.qfrc_applied());
        copy_into(&mut into.engine, self.data.qacc_warmstart());
        self.params(&mut into.params);
    }
    fn restore(&mut self, from: &Snapshot) {
        self.data.set_time_s(from.time_s);
        self.data.qpos_mut().copy_from_slice(&from.q);
        self.data.qvel_mut().copy_from_slice(&from.dq);
        self.data.qfrc_applied_mut().copy_from_slice(&from.external);
        self.data.qacc_warmstart_mut().copy_from_slice(&from.engine);
        self.ctrl.copy_from_slice(&from.torque);
        let ctrl = self.data.ctrl_mut();
        for (j, &a) in self.actuator.iter().enumerate() {
            ctrl[a] = self.ctrl[j];
        }
        for (j, act) in self.robot.actuators.iter().enumerate() {
            self.applied[j] = act.gear * self.ctrl[j];
        }
        self.set_params(&from.params);
    }

    fn add_payload(&mut self, p: &PayloadSpec) -> Result<(), PlantError> {
        let body = self.robot.bodies[self.robot.joints[p.joint].body].id;
        let model = self.data.model_mut()?;
        model.body_mass_mut()[body] += p.mass_kg;
        for i in model.body_inertia_mut()[body].iter_mut() {
            *i = *i * p.inertia_factor + p.inertia_iso_kgm2;
        }
        Ok(())
    }
    fn joint_friction(&self, joint: usize) -> (f64, f64) {
        let dof = self.robot.joints[joint].dof_adr;
        let model = self.data.model();
        (model.dof_damping()[dof], model.dof_frictionloss()[dof])
    }
    fn set_joint_friction(
        &mut self,
        joint: usize,
        damping: f64,
        frictionloss_nm: f64,
    ) -> Result<(), PlantError> {
        let dof = self.robot.joints[joint].dof_adr;
        let model = self.data.model_mut()?;
        model.dof_damping_mut()[dof] = damping;
        model.dof_frictionloss_mut()[dof] = frictionloss_nm;
        Ok(())
    }
}

impl MujocoPlant {
    /// The chain's masses, principal inertias, damping and friction loss, in that order.
    fn params(&self, into: &mut Vec<f64>) {
        into.clear();
        let model = self.data.model();
        for b in &self.robot.bodies {
            into.push(model.body_mass()[b.id]);
            into.extend_from_slice(&model.body_inertia()[b.id]);
        }
        for j in &self.robot.joints {
            into.push(model.dof_damping()[j.dof_adr]);
            into.push(model.dof_frictionloss()[j.dof_adr]);
        }
    }

    /// Writes back what [`MujocoPlant::params`] saved, touching (and so copying a shared model)
    /// only when a value differs.
    fn set_params(&mut self, from: &[f64]) {
        let mut now = Vec::with_capacity(from.len());
        self.params(&mut now);
        if now.len() != from.len() || now == from {
            return;
        }
        let robot = Arc::clone(&self.robot);
        let Ok(model) = self.data.model_mut() else {
            return;
        };
        let nb = robot.bodies.len();
        for (b, chunk) in robot.bodies.iter().zip(from[..nb * 4].chunks_exact(4)) {
            model.body_mass_mut()[b.id] = chunk[0];
            model.body_inertia_mut()[b.id].copy_from_slice(&chunk[1..]);
        }
        for (j, chunk) in robot.joints.iter().zip(from[nb * 4..].chunks_exact(2)) {
            model.dof_damping_mut()[j.dof_adr] = chunk[0];
            model.dof_frictionloss_mut()[j.dof_adr] = chunk[1];
        }
    }
}

pub(super) fn copy_into(dst: &mut Vec<f64>, src: &[f64]) {
    dst.clear();
    dst.extend_from_slice(src);
}
