//! A classical boundary-layer sliding-mode controller on the paper's sliding line (3): the
//! model-free relative of the paper's scheme, with the switching in the torque rather than in
//! the learning.

use nalgebra::DVector;
use serde::{Deserialize, Serialize};

use super::pd::Pd;
use super::{ControlInput, ControlOutput, Controller, FEL_CHANNELS};
use crate::param::{check_each, ConfigError, Joints, PerJoint, Range, Table};

/// Sliding-mode control per joint on s_p = ė + λ e (3), λ = kP/kD (20), with a boundary layer
/// (Slotine and Li, *Applied Nonlinear Control*, §7.2):
///
/// ```text
/// τ = kD s_p + K sat(s_p / φ),   sat(x) = max(−1, min(1, x))
/// ```
///
/// kD s_p = kD ė + kP e is the PD of (2), so this is the PD plus a switching term of magnitude
/// at most K. Outside the layer |s_p| > φ the switching term is ±K and drives s_p towards the
/// layer as long as K exceeds what the arm's dynamics demand; inside it acts as the extra gain
/// K/φ on s_p. Logged as τc = kD s_p (the PD part) and τn = −K sat(s_p/φ), so τ = τc − τn (1).
#[derive(Debug, Clone, PartialEq)]
pub struct Smc {
    /// The PD part (its λ = kP/kD is the slope of s_p).
    pub pd: Pd,
    /// Switching gain K per joint (N m).
    pub gain: DVector<f64>,
    /// Boundary-layer width φ per joint (rad/s, in units of s_p).
    pub phi: DVector<f64>,
}

impl Controller for Smc {
    fn name(&self) -> &'static str {
        "smc"
    }
    fn dof(&self) -> usize {
        self.pd.kp.len()
    }
    fn channels(&self) -> &'static [&'static str] {
        FEL_CHANNELS
    }
    fn update(&mut self, input: &ControlInput, out: &mut ControlOutput) {
        let (kd, gain, phi) = (&self.pd.kd, &self.gain, &self.phi);
        self.pd.update_with(input, out, |j, tau_c| {
            let s_p = tau_c / kd[j];
            -gain[j] * (s_p / phi[j]).clamp(-1.0, 1.0)
        });
    }
}

/// `[smc]`: `sim.controller = "smc"`, τ = kD s_p + K sat(s_p/φ) on s_p = ė + (kP/kD) e.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SmcConfig {
    /// Switching gain K per joint (N m, default 200): on the paper's arm about 1.5 times the
    /// largest torque its reference needs beyond the PD (gravity and inertia, ≈ 130 N m at
    /// joint 1, see the computed-torque runs' τn).
    #[serde(default = "smc_gain")]
    pub gain: PerJoint,
    /// Boundary-layer width φ per joint (rad/s, default 0.2): inside the layer the switching
    /// term is the extra gain K/φ = 1000 N m s/rad on s_p, ten times kD, which the 1 ms loop
    /// still samples stably on the paper's arm.
    #[serde(default = "smc_phi")]
    pub phi: PerJoint,
}

fn smc_gain() -> PerJoint {
    PerJoint::All(200.0)
}
fn smc_phi() -> PerJoint {
    PerJoint::All(0.2)
}

impl Default for SmcConfig {
    fn default() -> Self {
        SmcConfig {
            gain: smc_gain(),
            phi: smc_phi(),
        }
    }
}

impl Table for SmcConfig {
    const NAME: &'static str = "smc";

    /// Range checks: K ≥ 0 and φ > 0 per joint.
    fn check(&self, origin: &str) -> Result<(), ConfigError> {
        check_each(origin, "smc.gain", &self.gain, Range::NonNegative)?;
        check_each(origin, "smc.phi", &self.phi, Range::Positive)
    }

    fn check_joints(&self, joints: &Joints<'_>) -> Result<(), ConfigError> {
        self.bind(joints).map(drop)
    }
}

impl SmcConfig {
    /// (K, φ) per joint for the arm `joints`.
    pub fn bind(&self, joints: &Joints) -> Result<(DVector<f64>, DVector<f64>), ConfigError> {
        Ok((
            joints.resolve("smc.gain", &self.gain)?,
            joints.resolve("smc.phi", &self.phi)?,
        ))
    }
}

#[cfg(test)]
mod tests {
    use nalgebra::dvector;

    use super::*;

    #[test]
    fn smc_by_hand_inside_and_outside_the_layer() {
        let mut c = Smc {
            pd: Pd {
                kp: dvector![1000.0, 1000.0],
                kd: dvector![100.0, 100.0],
            },
            gain: dvector![200.0, 200.0],
            phi: dvector![0.1, 0.1],
        };
        let mut input = ControlInput::new(2, 1e-3);
        // Joint 1: e = 0.001, ė = 0.02 → s_p = 0.02 + 10·0.001 = 0.03, inside the layer.
        // Joint 2: e = −0.1, ė = 0 → s_p = −1, outside.
        input.q_des.copy_from_slice(&[0.001, -0.1]);
        input.dq_des.copy_from_slice(&[0.02, 0.0]);
        input.update_errors();
        let mut out = ControlOutput::for_controller(&c);
        c.update(&input, &mut out);
        assert!((out.channel(0)[0] - 3.0).abs() < 1e-12);
        assert!((out.channel(1)[0] + 200.0 * 0.3).abs() < 1e-9);
        assert!((out.tau[0] - (3.0 + 60.0)).abs() < 1e-9);
        assert_eq!(out.channel(0)[1], -100.0);
        assert_eq!(out.channel(1)[1], 200.0);
        assert_eq!(out.tau[1], -300.0);
    }
}
