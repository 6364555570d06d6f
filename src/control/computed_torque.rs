//! Computed torque, the classical model-based alternative the paper's conclusion contrasts
//! with: τ = M̂(q) (q̈_des + kD ė + kP e) + Ĉ(q, q̇) q̇ + Ĝ(q), where the hats are the
//! controller's *belief* about the arm. With a perfect model the closed loop is the linear
//! ë + kD ė + kP e = 0; with a wrong model (`computed_torque.mass_scale` ≠ 1) it is not.
//!
//! Logged with the same columns as the paper's scheme: τc is the feedback part
//! M̂(q)(kD ė + kP e) and τn = −(M̂(q) q̈_des + Ĉ q̇ + Ĝ) the model part, so τ = τc − τn.

use nalgebra::Vector2;

use super::pd::Pd;
use super::{ControlInput, ControlOutput, Controller};
use crate::dynamics::ArmParams;

/// Computed-torque control on a believed model of the arm.
#[derive(Debug, Clone)]
pub struct ComputedTorque {
    /// The controller's model of the arm.
    pub model: ArmParams,
    /// Outer-loop gains, applied as accelerations (1/s², 1/s).
    pub pd: Pd,
}

impl Controller for ComputedTorque {
    fn name(&self) -> &'static str {
        "computed_torque"
    }

    fn update(&mut self, input: &ControlInput) -> ControlOutput {
        let m = self.model.mass_matrix(&input.q);
        let feedback = m * self.pd.torque(input);
        let model_part = m * input.ddq_des + self.model.bias(&input.q, &input.dq);
        let tau_n: Vector2<f64> = -model_part;
        ControlOutput {
            tau_c: feedback,
            tau_n,
            tau: feedback - tau_n,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn with_the_true_model_it_cancels_the_dynamics() {
        let arm = ArmParams::paper();
        let mut ct = ComputedTorque {
            model: arm,
            pd: Pd {
                kp: Vector2::new(100.0, 100.0),
                kd: Vector2::new(20.0, 20.0),
            },
        };
        let input = ControlInput {
            t_s: 0.0,
            q: Vector2::new(-1.0, 0.4),
            dq: Vector2::new(0.3, -0.7),
            q_des: Vector2::new(-0.9, 0.5),
            dq_des: Vector2::new(0.1, 0.2),
            ddq_des: Vector2::new(2.0, -1.0),
        };
        let out = ct.update(&input);
        // The arm's acceleration under τ is q̈_des + kD ė + kP e exactly.
        let ddq = arm.forward(&input.q, &input.dq, &out.tau);
        let wanted = input.ddq_des + ct.pd.torque(&input);
        assert!((ddq - wanted).norm() < 1e-9, "{ddq} vs {wanted}");
        assert!((out.tau - (out.tau_c - out.tau_n)).norm() < 1e-12);
    }
}
