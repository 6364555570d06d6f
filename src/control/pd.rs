//! The conventional feedback controller (CFC): a PD law per joint.

use nalgebra::DVector;
use serde::{Deserialize, Serialize};

use super::{ControlInput, ControlOutput, Controller, FEL_CHANNELS};
use crate::param::{check_each, ConfigError, Joints, PerJoint, Range};

/// PD law τc = kD ė + kP e, equation (2) of the paper, with per-joint gains.
///
/// As a controller on its own it is the paper's scheme without the network: it publishes the
/// feedback-error-learning channels with τc = τ and τn = 0.
///
/// ```
/// use smfel::control::pd::Pd;
/// use smfel::control::{ControlInput, ControlOutput, Controller};
/// use smfel::nalgebra::dvector;
///
/// let mut pd = Pd {
///     kp: dvector![1000.0, 1000.0],
///     kd: dvector![100.0, 100.0],
/// };
/// let mut input = ControlInput::new(2, 1e-3);
/// input.q_des[0] = 0.01; // joint 1 is 10 mrad behind its reference
/// input.dq[1] = 0.2; // joint 2 moves away from its reference at 0.2 rad/s
/// input.update_errors(); // e = q_des − q, ė = q̇_des − q̇
/// let mut out = ControlOutput::for_controller(&pd);
/// pd.update(&input, &mut out);
/// assert_eq!(out.tau.as_slice(), &[1000.0 * 0.01, 100.0 * -0.2]);
/// assert_eq!(out.channel(0), &out.tau); // τc = τ, τn = 0
/// assert_eq!(pd.lambda()[0], 10.0); // the slope kP/kD of the sliding line (20)
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct Pd {
    /// Proportional gains kP (N m/rad), one per joint.
    pub kp: DVector<f64>,
    /// Derivative gains kD (N m s/rad), one per joint.
    pub kd: DVector<f64>,
}

impl Pd {
    /// τc = kD ė + kP e for joint `j`.
    #[inline]
    pub fn torque_of(&self, input: &ControlInput, j: usize) -> f64 {
        self.kd[j] * input.de[j] + self.kp[j] * input.e[j]
    }

    /// τc = kD ė + kP e for every joint, into `out`.
    #[inline]
    pub fn torque_into(&self, input: &ControlInput, out: &mut DVector<f64>) {
        for j in 0..self.kp.len() {
            out[j] = self.torque_of(input, j);
        }
    }

    /// One step of a controller that is this PD plus one term per joint, into the
    /// feedback-error-learning channels of `out`: τc_j = kD ė + kP e (2), τn_j =
    /// `term(j, τc_j)`, τ_j = τc_j − τn_j (1), joint 1 first. The shape [`super::pid::Pid`],
    /// [`super::smc::Smc`] and [`super::integrator::Integrator`] share.
    #[inline]
    pub fn update_with(
        &self,
        input: &ControlInput,
        out: &mut ControlOutput,
        mut term: impl FnMut(usize, f64) -> f64,
    ) {
        let (tau, tau_c, tau_n) = out.fel_mut();
        for j in 0..self.kp.len() {
            tau_c[j] = self.torque_of(input, j);
            tau_n[j] = term(j, tau_c[j]);
            tau[j] = tau_c[j] - tau_n[j];
        }
    }

    /// Slope λ = kP / kD of the sliding line s_p = ė + λ e, per equation (20).
    pub fn lambda(&self) -> DVector<f64> {
        self.kp.component_div(&self.kd)
    }
}

impl Controller for Pd {
    fn name(&self) -> &'static str {
        "pd"
    }
    fn dof(&self) -> usize {
        self.kp.len()
    }
    fn channels(&self) -> &'static [&'static str] {
        FEL_CHANNELS
    }
    fn update(&mut self, input: &ControlInput, out: &mut ControlOutput) {
        let (tau, tau_c, tau_n) = out.fel_mut();
        self.torque_into(input, tau_c);
        tau_n.fill(0.0);
        tau.copy_from(tau_c);
    }
}

/// `[pd]`: the conventional feedback controller τc = kD ė + kP e (2).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PdConfig {
    /// kP per joint (N m/rad).
    pub kp: PerJoint,
    /// kD per joint (N m s/rad).
    pub kd: PerJoint,
}

impl PdConfig {
    /// Range checks: kP ≥ 0 and kD > 0 per joint, naming the key (`pd.kd[1]`).
    pub fn check(&self, origin: &str) -> Result<(), ConfigError> {
        check_each(origin, "pd.kp", &self.kp, Range::NonNegative)?;
        check_each(origin, "pd.kd", &self.kd, Range::Positive)
    }

    /// The PD law of these gains for the arm `joints`.
    pub fn bind(&self, joints: &Joints) -> Result<Pd, ConfigError> {
        Ok(Pd {
            kp: joints.resolve("pd.kp", &self.kp)?,
            kd: joints.resolve("pd.kd", &self.kd)?,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pd_by_hand_on_three_joints() {
        let mut pd = Pd {
            kp: DVector::from_vec(vec![1000.0, 400.0, 10.0]),
            kd: DVector::from_vec(vec![100.0, 50.0, 2.0]),
        };
        let mut input = ControlInput::new(3, 1e-3);
        input.q.copy_from_slice(&[0.1, -0.2, 0.0]);
        input.dq.copy_from_slice(&[0.5, 0.0, 1.0]);
        input.dq_des.copy_from_slice(&[1.0, 1.0, 0.0]);
        input.update_errors();
        let mut out = ControlOutput::for_controller(&pd);
        pd.update(&input, &mut out);
        assert_eq!(out.tau[0], 100.0 * 0.5 + 1000.0 * -0.1);
        assert_eq!(out.tau[1], 50.0 * 1.0 + 400.0 * 0.2);
        assert_eq!(out.tau[2], -2.0);
        assert_eq!(out.channel(0), &out.tau);
        assert_eq!(out.channel(1).amax(), 0.0);
    }
}
