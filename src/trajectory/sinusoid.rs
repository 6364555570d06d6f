//! The paper's reference (24): one sinusoid per joint.

use nalgebra::DVector;

use super::{Reference, SignalRange};

/// q_des_j(t) = offset_j + amplitude_j sin(2π t / period_j + phase_j), with analytic derivatives.
///
/// The paper's reference (24) is [`Sinusoid::paper`]:
/// q_des1 = −0.77 + 0.8 sin(2πt/1.6 − π/2), q_des2 = −0.8 − 0.8 sin(2πt/1.6 − π/2).
#[derive(Debug, Clone, PartialEq)]
pub struct Sinusoid {
    /// Offsets (rad).
    pub offset_rad: DVector<f64>,
    /// Amplitudes (rad).
    pub amplitude_rad: DVector<f64>,
    /// Periods (s).
    pub period_s: DVector<f64>,
    /// Phases (rad).
    pub phase_rad: DVector<f64>,
}

impl Sinusoid {
    /// The paper's reference (24).
    pub fn paper() -> Self {
        let v = |a: [f64; 2]| DVector::from_row_slice(&a);
        let phase = -std::f64::consts::FRAC_PI_2;
        Sinusoid {
            offset_rad: v([-0.77, -0.8]),
            amplitude_rad: v([0.8, -0.8]),
            period_s: v([1.6, 1.6]),
            phase_rad: v([phase, phase]),
        }
    }

    /// q_des(0), where a run starts the arm (at rest).
    pub fn start(&self) -> DVector<f64> {
        let n = self.dof();
        let (mut q, mut dq, mut ddq) = (DVector::zeros(n), DVector::zeros(n), DVector::zeros(n));
        self.sample(0.0, q.as_mut_slice(), dq.as_mut_slice(), ddq.as_mut_slice());
        q
    }

    /// |q_des|, |q̇_des|, |q̈_des| per joint: |offset| + |a|, |a|ω, |a|ω², ω = 2π/period.
    pub fn range(&self) -> Vec<SignalRange> {
        (0..self.dof())
            .map(|j| {
                let w = 2.0 * std::f64::consts::PI / self.period_s[j];
                let a = self.amplitude_rad[j].abs();
                SignalRange {
                    q_rad: self.offset_rad[j].abs() + a,
                    dq_rad_s: a * w,
                    ddq_rad_s2: a * w * w,
                }
            })
            .collect()
    }
}

impl Reference for Sinusoid {
    fn dof(&self) -> usize {
        self.offset_rad.len()
    }

    fn sample(&self, t_s: f64, q: &mut [f64], dq: &mut [f64], ddq: &mut [f64]) {
        for j in 0..self.offset_rad.len() {
            let w = 2.0 * std::f64::consts::PI / self.period_s[j];
            let (s, c) = (w * t_s + self.phase_rad[j]).sin_cos();
            let a = self.amplitude_rad[j];
            q[j] = self.offset_rad[j] + a * s;
            dq[j] = a * (w * c);
            ddq[j] = a * (-w * w * s);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn at(r: &Sinusoid, t: f64) -> [[f64; 2]; 3] {
        let mut out = [[0.0; 2]; 3];
        let [q, dq, ddq] = &mut out;
        r.sample(t, q, dq, ddq);
        out
    }

    #[test]
    fn paper_reference_starts_hanging_at_rest() {
        let [q, dq, _] = at(&Sinusoid::paper(), 0.0);
        assert!((q[0] - (-1.57)).abs() < 1e-12);
        assert!(q[1].abs() < 1e-12);
        assert!(dq[0].abs() < 1e-12 && dq[1].abs() < 1e-12);
    }

    #[test]
    fn the_range_of_the_paper_reference() {
        let r = Sinusoid::paper().range();
        let w = 2.0 * std::f64::consts::PI / 1.6;
        assert!((r[0].q_rad - 1.57).abs() < 1e-15 && (r[1].q_rad - 1.6).abs() < 1e-15);
        assert!((r[1].dq_rad_s - 0.8 * w).abs() < 1e-15);
        assert!((r[0].ddq_rad_s2 - 0.8 * w * w).abs() < 1e-13);
    }

    #[test]
    fn derivatives_match_finite_differences_with_per_joint_periods() {
        let mut traj = Sinusoid::paper();
        traj.period_s[1] = 0.7;
        traj.phase_rad[1] = 0.3;
        let h = 1e-6;
        for k in 0..20 {
            let t = 0.13 * k as f64;
            let (a, b, r) = (at(&traj, t - h), at(&traj, t + h), at(&traj, t));
            for j in 0..2 {
                assert!(((b[0][j] - a[0][j]) / (2.0 * h) - r[1][j]).abs() < 1e-6);
                assert!(((b[1][j] - a[1][j]) / (2.0 * h) - r[2][j]).abs() < 1e-5);
            }
        }
    }
}
