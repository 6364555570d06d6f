//! The analytic plant: a [`Dynamics`] model integrated by classical RK4, τ held over the step.

use std::sync::Arc;

use super::mujoco::copy_into;
use super::{actuate, Plant, PlantError, Snapshot};
use crate::dynamics::payload::PayloadSpec;
use crate::dynamics::{Dynamics, Rk4};
use crate::robot::Robot;

/// The analytic twin of an MJCF arm.
#[derive(Debug)]
pub struct AnalyticPlant<D> {
    dynamics: D,
    robot: Arc<Robot>,
    rk4: Rk4,
    timestep_s: f64,
    time_s: f64,
    q: Vec<f64>,
    dq: Vec<f64>,
    ctrl: Vec<f64>,
    applied: Vec<f64>,
    external: Vec<f64>,
    total: Vec<f64>,
    /// Damping per joint as last set (N m s/rad): the robot's until a scenario changes it.
    friction: Vec<f64>,
}

impl<D: Dynamics> AnalyticPlant<D> {
    /// A plant for `robot` moving by `dynamics`, with the robot's timestep, at rest at q = 0.
    ///
    /// # Panics
    /// If the two disagree on the number of joints (a programming error).
    pub fn new(dynamics: D, robot: Arc<Robot>) -> Self {
        let n = robot.dof();
        assert_eq!(dynamics.dof(), n, "dynamics and robot joint counts");
        AnalyticPlant {
            dynamics,
            rk4: Rk4::new(n),
            timestep_s: robot.timestep_s,
            time_s: 0.0,
            q: vec![0.0; n],
            dq: vec![0.0; n],
            ctrl: vec![0.0; n],
            applied: vec![0.0; n],
            external: vec![0.0; n],
            total: vec![0.0; n],
            friction: robot.joints.iter().map(|j| j.damping).collect(),
            robot,
        }
    }

    /// The dynamics model.
    pub fn dynamics(&self) -> &D {
        &self.dynamics
    }

    /// The dynamics model, writable (e.g. to change a link's mass).
    pub fn dynamics_mut(&mut self) -> &mut D {
        &mut self.dynamics
    }
}

impl<D: Dynamics> Plant for AnalyticPlant<D> {
    fn dof(&self) -> usize {
        self.q.len()
    }
    fn timestep_s(&self) -> f64 {
        self.timestep_s
    }
    fn time_s(&self) -> f64 {
        self.time_s
    }
    fn q(&self) -> &[f64] {
        &self.q
    }
    fn dq(&self) -> &[f64] {
        &self.dq
    }
    fn reset(&mut self, q: &[f64], dq: &[f64]) {
        self.q.copy_from_slice(q);
        self.dq.copy_from_slice(dq);
        self.time_s = 0.0;
        self.ctrl.fill(0.0);
        self.applied.fill(0.0);
        self.external.fill(0.0);
    }
    fn set_torque(&mut self, tau_nm: &[f64]) {
        actuate(&self.robot, tau_nm, &mut self.ctrl, &mut self.applied);
    }
    fn applied_torque(&self) -> &[f64] {
        &self.applied
    }
    fn set_external_torque(&mut self, tau_nm: &[f64]) {
        self.external.copy_from_slice(tau_nm);
    }
    fn step(&mut self) -> Result<(), PlantError> {
        for j in 0..self.total.len() {
            self.total[j] = self.applied[j] + self.external[j];
        }
        self.rk4.step(
            &mut self.dynamics,
            &mut self.q,
            &mut self.dq,
            &self.total,
            self.timestep_s,
        );
        self.time_s += self.timestep_s;
        Ok(())
    }
    fn snapshot(&self, into: &mut Snapshot) {
        into.time_s = self.time_s;
        copy_into(&mut into.q, &self.q);
        copy_into(&mut into.dq, &self.dq);
        copy_into(&mut into.torque, &self.ctrl);
        copy_into(&mut into.external, &self.external);
        into.engine.clear();
        self.dynamics.params(&mut into.params);
    }
    fn restore(&mut self, from: &Snapshot) {
        self.time_s = from.time_s;
        self.q.copy_from_slice(&from.q);
        self.dq.copy_from_slice(&from.dq);
        self.ctrl.copy_from_slice(&from.torque);
        self.external.copy_from_slice(&from.external);
        for (j, act) in self.robot.actuators.iter().enumerate() {
            self.applied[j] = act.gear * self.ctrl[j];
        }
        self.dynamics.set_params(&from.params);
    }

    fn add_payload(&mut self, payload: &PayloadSpec) -> Result<(), PlantError> {
        if self.dynamics.add_payload(payload) {
            Ok(())
        } else {
            Err(PlantError::Unsupported(
                "this analytic model cannot change its masses".into(),
            ))
        }
    }
    fn joint_friction(&self, joint: usize) -> (f64, f64) {
        (self.friction[joint], 0.0)
    }
    fn set_joint_friction(
        &mut self,
        joint: usize,
        damping: f64,
        frictionloss_nm: f64,
    ) -> Result<(), PlantError> {
        if frictionloss_nm != 0.0 {
            return Err(PlantError::Unsupported(
                "the analytic plant does not model Coulomb friction (frictionloss); use the \
                 MuJoCo plant"
                    .into(),
            ));
        }
        if !self.dynamics.set_damping(joint, damping) {
            return Err(PlantError::Unsupported(
                "this analytic model cannot change its damping".into(),
            ));
        }
        self.friction[joint] = damping;
        Ok(())
    }
}
