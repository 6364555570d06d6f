//! Reference trajectories.

use nalgebra::Vector2;

/// Desired angles, velocities and accelerations at one instant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RefSample {
    /// q_des (rad).
    pub q: Vector2<f64>,
    /// q̇_des (rad/s).
    pub dq: Vector2<f64>,
    /// q̈_des (rad/s²).
    pub ddq: Vector2<f64>,
}

/// A reference trajectory for the two joints.
pub trait Reference {
    /// The reference at time `t_s`.
    fn sample(&self, t_s: f64) -> RefSample;
}

/// q_des_j(t) = offset_j + amplitude_j sin(2π t / period + phase), with analytic derivatives.
///
/// The paper's reference (24) is [`Sinusoid::paper`]:
/// q_des1 = −0.77 + 0.8 sin(2πt/1.6 − π/2), q_des2 = −0.8 − 0.8 sin(2πt/1.6 − π/2).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Sinusoid {
    /// Offsets (rad).
    pub offset_rad: [f64; 2],
    /// Amplitudes (rad).
    pub amplitude_rad: [f64; 2],
    /// Period (s).
    pub period_s: f64,
    /// Phase (rad).
    pub phase_rad: f64,
}

impl Sinusoid {
    /// The paper's reference (24).
    pub fn paper() -> Self {
        Sinusoid {
            offset_rad: [-0.77, -0.8],
            amplitude_rad: [0.8, -0.8],
            period_s: 1.6,
            phase_rad: -std::f64::consts::FRAC_PI_2,
        }
    }
}

impl Reference for Sinusoid {
    fn sample(&self, t_s: f64) -> RefSample {
        let w = 2.0 * std::f64::consts::PI / self.period_s;
        let (s, c) = (w * t_s + self.phase_rad).sin_cos();
        let a = Vector2::from(self.amplitude_rad);
        RefSample {
            q: Vector2::from(self.offset_rad) + a * s,
            dq: a * (w * c),
            ddq: a * (-w * w * s),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paper_reference_starts_hanging_at_rest() {
        let r = Sinusoid::paper().sample(0.0);
        assert!((r.q[0] - (-1.57)).abs() < 1e-12);
        assert!(r.q[1].abs() < 1e-12);
        assert!(r.dq.norm() < 1e-12);
    }

    #[test]
    fn derivatives_match_finite_differences() {
        let traj = Sinusoid::paper();
        let h = 1e-6;
        for k in 0..20 {
            let t = 0.13 * k as f64;
            let (a, b, r) = (traj.sample(t - h), traj.sample(t + h), traj.sample(t));
            assert!(((b.q - a.q) / (2.0 * h) - r.dq).norm() < 1e-6);
            assert!(((b.dq - a.dq) / (2.0 * h) - r.ddq).norm() < 1e-5);
        }
    }
}
