//! Computed torque, the classical model-based alternative the paper's conclusion contrasts
//! with: τ = M̂(q) (q̈_des + kD ė + kP e) + Ĉ(q, q̇) q̇ + Ĝ(q) − τ̂_passive(q̇), where the hats
//! are the controller's *belief* about the arm (any [`Dynamics`] model). With a perfect model
//! the closed loop is the linear ë + kD ė + kP e = 0 per joint; with a wrong model it is not.
//!
//! Logged with the feedback-error-learning channels: τc is the feedback part
//! M̂(q)(kD ė + kP e) and τn = −(M̂(q) q̈_des + Ĉ q̇ + Ĝ − τ̂_passive) the model part, so
//! τ = τc − τn.

use nalgebra::{DMatrix, DVector};
use serde::{Deserialize, Serialize};

use super::pd::Pd;
use super::{ControlInput, ControlOutput, Controller, FEL_CHANNELS};
use crate::dynamics::payload::PayloadSpec;
use crate::dynamics::Dynamics;
use crate::param::{check_each, ConfigError, Joints, PerJoint, Range, Table};

/// Computed-torque control on a believed model of the arm.
#[derive(Debug)]
pub struct ComputedTorque {
    model: Box<dyn Dynamics>,
    /// Outer-loop gains, applied as accelerations (1/s², 1/s).
    pub pd: Pd,
    m: DMatrix<f64>,
    acc: DVector<f64>,
    bias: DVector<f64>,
    passive: DVector<f64>,
    told: Option<ToldPayload>,
}

/// A payload the controller is told of, with its arrival time: from the first step that
/// starts at t ≥ `at_s` (the step at which the engine's payload scenario adds it) the believed
/// model carries it too.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ToldPayload {
    /// Arrival time (s).
    pub at_s: f64,
    /// What it adds, and where.
    pub spec: PayloadSpec,
}

impl ComputedTorque {
    /// A controller that believes `model`.
    ///
    /// # Panics
    /// If the gains and the model disagree on the number of joints (a programming error).
    pub fn new(model: Box<dyn Dynamics>, pd: Pd) -> Self {
        let n = model.dof();
        assert_eq!(pd.kp.len(), n, "gains for every joint of the model");
        ComputedTorque {
            model,
            pd,
            m: DMatrix::zeros(n, n),
            acc: DVector::zeros(n),
            bias: DVector::zeros(n),
            passive: DVector::zeros(n),
            told: None,
        }
    }

    /// The same controller, told that `payload` arrives during the run: its believed model
    /// takes it on at the payload's time (`computed_torque.informed`).
    pub fn told_of(mut self, payload: ToldPayload) -> Self {
        self.told = Some(payload);
        self
    }
}

impl Controller for ComputedTorque {
    fn name(&self) -> &'static str {
        "computed_torque"
    }
    fn dof(&self) -> usize {
        self.pd.kp.len()
    }
    fn channels(&self) -> &'static [&'static str] {
        FEL_CHANNELS
    }

    fn update(&mut self, input: &ControlInput, out: &mut ControlOutput) {
        if let Some(p) = self.told.filter(|p| input.t_s + 1e-9 >= p.at_s) {
            self.model.add_payload(&p.spec);
            self.told = None;
        }
        let q = input.q.as_slice();
        let dq = input.dq.as_slice();
        self.model.mass_matrix(q, &mut self.m);
        self.model.bias(q, dq, self.bias.as_mut_slice());
        self.model.passive(q, dq, self.passive.as_mut_slice());
        self.pd.torque_into(input, &mut self.acc);
        let (tau, tau_c, tau_n) = out.fel_mut();
        let n = self.acc.len();
        for i in 0..n {
            let mut feedback = 0.0;
            let mut model_part = self.bias[i] - self.passive[i];
            for k in 0..n {
                feedback += self.m[(i, k)] * self.acc[k];
                model_part += self.m[(i, k)] * input.ddq_des[k];
            }
            tau_c[i] = feedback;
            tau_n[i] = -model_part;
            tau[i] = feedback + model_part;
        }
    }
}

/// `[computed_torque]`: the model-based alternative, τ = M̂(q)(q̈_des + kD ė + kP e) + Ĉq̇ + Ĝ
/// with the `[pd]` gains as outer-loop gains (1/s², 1/s).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ComputedTorqueConfig {
    /// The controller's belief about the mass and rotational inertia of the link each joint
    /// moves, as multiples of the model's (default 1: a perfect model); per joint.
    pub mass_scale: PerJoint,
    /// Tell the believed model the truth about the scenarios it can model: a payload present
    /// from the start (`at_s = 0`; one arriving later is taken on at its time) and the added
    /// viscous damping (default false). Coulomb friction stays unknown.
    /// `scenario.model_error.informed` is an alias.
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub informed: bool,
}

impl Default for ComputedTorqueConfig {
    /// A perfect, uninformed model.
    fn default() -> Self {
        ComputedTorqueConfig {
            mass_scale: PerJoint::All(1.0),
            informed: false,
        }
    }
}

impl Table for ComputedTorqueConfig {
    const NAME: &'static str = "computed_torque";

    /// Range checks: every mass scale > 0.
    fn check(&self, origin: &str) -> Result<(), ConfigError> {
        check_each(
            origin,
            "computed_torque.mass_scale",
            &self.mass_scale,
            Range::Positive,
        )
    }

    fn check_joints(&self, joints: &Joints<'_>) -> Result<(), ConfigError> {
        self.mass_scale(joints).map(drop)
    }
}

impl ComputedTorqueConfig {
    /// `mass_scale` per joint for the arm `joints`.
    pub fn mass_scale(&self, joints: &Joints) -> Result<DVector<f64>, ConfigError> {
        joints.resolve("computed_torque.mass_scale", &self.mass_scale)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dynamics::{two_link::TwoLink, ArmParams};

    #[test]
    fn with_the_true_model_it_cancels_the_dynamics() {
        let arm = ArmParams::paper();
        let pd = Pd {
            kp: DVector::from_vec(vec![100.0, 100.0]),
            kd: DVector::from_vec(vec![20.0, 20.0]),
        };
        let mut ct = ComputedTorque::new(Box::new(TwoLink::new(arm)), pd.clone());
        let mut input = ControlInput::new(2, 1e-3);
        input.q.copy_from_slice(&[-1.0, 0.4]);
        input.dq.copy_from_slice(&[0.3, -0.7]);
        input.q_des.copy_from_slice(&[-0.9, 0.5]);
        input.dq_des.copy_from_slice(&[0.1, 0.2]);
        input.ddq_des.copy_from_slice(&[2.0, -1.0]);
        input.update_errors();
        let mut out = ControlOutput::for_controller(&ct);
        ct.update(&input, &mut out);
        // The arm's acceleration under τ is q̈_des + kD ė + kP e exactly.
        let mut ddq = [0.0; 2];
        TwoLink::new(arm).forward(
            input.q.as_slice(),
            input.dq.as_slice(),
            out.tau.as_slice(),
            &mut ddq,
        );
        let mut wanted = DVector::zeros(2);
        pd.torque_into(&input, &mut wanted);
        wanted += &input.ddq_des;
        assert!((DVector::from_row_slice(&ddq) - wanted).norm() < 1e-9);
        assert!((&out.tau - (out.channel(0) - out.channel(1))).norm() < 1e-12);
    }
}
