//! PID: the PD of (2) plus an integral of the tracking error, the textbook way to remove the
//! steady part of the error that the network, or the integrator, otherwise takes over.

use nalgebra::DVector;
use serde::{Deserialize, Serialize};

use super::pd::Pd;
use super::{ControlInput, ControlOutput, Controller, FEL_CHANNELS};
use crate::param::{check_each, ConfigError, Joints, PerJoint, Range, Table};

/// PID per joint, without anti-windup:
///
/// ```text
/// τ = kP e + kI ∫e dt + kD ė,   ∫e dt ≈ I(k) = I(k−1) + e(k) dt,   I(−1) = 0
/// ```
///
/// logged as the feedback-error-learning family is: τc = kD ė + kP e (the PD part, (2)) and
/// τn = −kI I(k), so that τ = τc − τn (1) and the τc metrics mean what they mean for the
/// network: the feedback torque that the added term did not take over.
///
/// **Default kI** ([`Pid::ki_rule`]): the Ziegler–Nichols ratio of integral to derivative time,
/// Ti = 4 Td, with Td = kD/kP the PD's own derivative time, so kI = kP/Ti = kP²/(4 kD). It uses
/// only the PD gains, not the arm: on a joint of inertia m the closed loop
/// m s³ + kD s² + kP s + kI is stable (Routh: kD kP > m kI) exactly when 4 kD² > m kP, i.e.
/// whenever the PD loop's damping ratio ζ = kD/(2√(m kP)) exceeds 1/4. On the paper's arm
/// (kP = 1000, kD = 100) it gives kI = 2500 N m/(rad s), Ti = 0.4 s.
#[derive(Debug, Clone, PartialEq)]
pub struct Pid {
    /// The PD part.
    pub pd: Pd,
    /// Integral gains kI per joint (N m/(rad s)).
    pub ki: DVector<f64>,
    integral: DVector<f64>,
}

impl Pid {
    /// A PID with the integral at zero.
    ///
    /// # Panics
    /// If the per-joint lengths disagree (a programming error).
    pub fn new(pd: Pd, ki: DVector<f64>) -> Self {
        assert_eq!(ki.len(), pd.kp.len(), "one kI per joint");
        let n = ki.len();
        Pid {
            pd,
            ki,
            integral: DVector::zeros(n),
        }
    }

    /// The default integral gains: kI = kP²/(4 kD) per joint (Ti = 4 Td, see [`Pid`]).
    pub fn ki_rule(pd: &Pd) -> DVector<f64> {
        pd.kp.zip_map(&pd.kd, |kp, kd| kp * kp / (4.0 * kd))
    }
}

impl Controller for Pid {
    fn name(&self) -> &'static str {
        "pid"
    }
    fn dof(&self) -> usize {
        self.pd.kp.len()
    }
    fn channels(&self) -> &'static [&'static str] {
        FEL_CHANNELS
    }
    fn update(&mut self, input: &ControlInput, out: &mut ControlOutput) {
        let (ki, integral) = (&self.ki, &mut self.integral);
        self.pd.update_with(input, out, |j, _| {
            integral[j] += input.e[j] * input.dt_s;
            -ki[j] * integral[j]
        });
    }
}

/// `[pid]`: `sim.controller = "pid"`, τ = kP e + kI ∫e + kD ė with the `[pd]` gains.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PidConfig {
    /// Integral gains kI per joint (N m/(rad s)). Absent (the default): kI = kP²/(4 kD) per
    /// joint, the Ziegler–Nichols ratio Ti = 4 Td of integral to derivative time (see
    /// [`crate::control::pid::Pid`]).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub ki: Option<PerJoint>,
}

impl Table for PidConfig {
    const NAME: &'static str = "pid";

    /// Range checks: kI ≥ 0 per joint, when given.
    fn check(&self, origin: &str) -> Result<(), ConfigError> {
        match &self.ki {
            Some(ki) => check_each(origin, "pid.ki", ki, Range::NonNegative),
            None => Ok(()),
        }
    }

    fn check_joints(&self, joints: &Joints<'_>) -> Result<(), ConfigError> {
        match &self.ki {
            Some(ki) => joints.resolve("pid.ki", ki).map(drop),
            None => Ok(()),
        }
    }
}

impl PidConfig {
    /// kI per joint for the arm `joints`: `pid.ki`, or [`Pid::ki_rule`] of the bound PD gains
    /// when absent.
    pub fn ki(&self, pd: &Pd, joints: &Joints) -> Result<DVector<f64>, ConfigError> {
        match &self.ki {
            Some(ki) => joints.resolve("pid.ki", ki),
            None => Ok(Pid::ki_rule(pd)),
        }
    }
}

#[cfg(test)]
mod tests {
    use nalgebra::dvector;

    use super::*;

    #[test]
    fn pid_by_hand_and_the_default_rule() {
        let pd = Pd {
            kp: dvector![1000.0, 40.0],
            kd: dvector![100.0, 4.0],
        };
        assert_eq!(Pid::ki_rule(&pd).as_slice(), &[2500.0, 100.0]);
        let mut c = Pid::new(pd, dvector![2500.0, 100.0]);
        let mut input = ControlInput::new(2, 1e-3);
        input.q_des.copy_from_slice(&[0.1, -0.2]);
        input.dq_des.copy_from_slice(&[0.0, 1.0]);
        input.update_errors();
        let mut out = ControlOutput::for_controller(&c);
        c.update(&input, &mut out);
        c.update(&input, &mut out);
        // Two steps of the same error: ∫e = 2 e dt.
        let i = [2.0 * 0.1 * 1e-3, 2.0 * -0.2 * 1e-3];
        assert_eq!(out.channel(0).as_slice(), &[100.0, 4.0 - 8.0]);
        assert_eq!(out.channel(1).as_slice(), &[-2500.0 * i[0], -100.0 * i[1]]);
        assert_eq!(out.tau[0], 100.0 + 2500.0 * i[0]);
        assert_eq!(out.tau[1], -4.0 + 100.0 * i[1]);
    }
}
