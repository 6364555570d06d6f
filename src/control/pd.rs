//! The conventional feedback controller (CFC): a PD law per joint.

use nalgebra::Vector2;

use super::{ControlInput, ControlOutput, Controller};

/// PD law τc = kD ė + kP e, equation (2) of the paper, with per-joint gains.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pd {
    /// Proportional gains kP (N m/rad).
    pub kp: Vector2<f64>,
    /// Derivative gains kD (N m s/rad).
    pub kd: Vector2<f64>,
}

impl Pd {
    /// τc = kD ė + kP e.
    pub fn torque(&self, input: &ControlInput) -> Vector2<f64> {
        self.kd.component_mul(&input.de()) + self.kp.component_mul(&input.e())
    }

    /// Slope λ = kP / kD of the sliding line s_p = ė + λ e, per equation (20).
    pub fn lambda(&self) -> Vector2<f64> {
        self.kp.component_div(&self.kd)
    }
}

impl Controller for Pd {
    fn name(&self) -> &'static str {
        "pd"
    }
    fn update(&mut self, input: &ControlInput) -> ControlOutput {
        let tau_c = self.torque(input);
        ControlOutput {
            tau_c,
            tau_n: Vector2::zeros(),
            tau: tau_c,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pd_by_hand_and_sliding_identity() {
        let pd = Pd {
            kp: Vector2::new(1000.0, 400.0),
            kd: Vector2::new(100.0, 50.0),
        };
        let input = ControlInput {
            t_s: 0.0,
            q: Vector2::new(0.1, -0.2),
            dq: Vector2::new(0.5, 0.0),
            q_des: Vector2::new(0.0, 0.0),
            dq_des: Vector2::new(1.0, 1.0),
            ddq_des: Vector2::zeros(),
        };
        let tau = pd.torque(&input);
        assert!((tau[0] - (100.0 * 0.5 + 1000.0 * -0.1)).abs() < 1e-12);
        assert!((tau[1] - (50.0 * 1.0 + 400.0 * 0.2)).abs() < 1e-12);
        // (20): s_c = τc = kD s_p with λ = kP / kD.
        let s_p = input.de() + pd.lambda().component_mul(&input.e());
        assert!((tau - pd.kd.component_mul(&s_p)).norm() < 1e-12);
    }
}
