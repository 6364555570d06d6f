//! A sum of sinusoids per joint: a reference rich enough to learn an inverse-dynamics model from.

use nalgebra::DVector;

use super::{Reference, SignalRange};

/// q_des_j(t) = offset_j + Σ_i a_ji sin(2π t / T_ji + φ_ji), with analytic derivatives
/// q̇_des_j = Σ_i a_ji ω_ji cos(·) and q̈_des_j = −Σ_i a_ji ω_ji² sin(·), ω = 2π/T.
///
/// Each joint has its own list of components (amplitude a (rad), period T (s), phase φ (rad));
/// the lists may differ in length between joints.
#[derive(Debug, Clone, PartialEq)]
pub struct Multisine {
    /// Offsets per joint (rad).
    pub offset_rad: DVector<f64>,
    /// Amplitudes per joint and component (rad).
    pub amplitudes_rad: Vec<Vec<f64>>,
    /// Periods per joint and component (s), each > 0.
    pub periods_s: Vec<Vec<f64>>,
    /// Phases per joint and component (rad).
    pub phases_rad: Vec<Vec<f64>>,
}

impl Multisine {
    /// Bounds of |q_des|, |q̇_des|, |q̈_des| per joint: |offset| + Σ|a|, Σ|a|ω, Σ|a|ω² (reached
    /// when the components line up).
    pub fn range(&self) -> Vec<SignalRange> {
        (0..self.offset_rad.len())
            .map(|j| {
                let mut r = SignalRange {
                    q_rad: self.offset_rad[j].abs(),
                    dq_rad_s: 0.0,
                    ddq_rad_s2: 0.0,
                };
                for (a, t) in self.amplitudes_rad[j].iter().zip(&self.periods_s[j]) {
                    let w = 2.0 * std::f64::consts::PI / t;
                    r.q_rad += a.abs();
                    r.dq_rad_s += a.abs() * w;
                    r.ddq_rad_s2 += a.abs() * w * w;
                }
                r
            })
            .collect()
    }
}

impl Reference for Multisine {
    fn dof(&self) -> usize {
        self.offset_rad.len()
    }

    fn sample(&self, t_s: f64, q: &mut [f64], dq: &mut [f64], ddq: &mut [f64]) {
        for j in 0..self.offset_rad.len() {
            let (mut p, mut v, mut a) = (self.offset_rad[j], 0.0, 0.0);
            let parts = self.amplitudes_rad[j]
                .iter()
                .zip(&self.periods_s[j])
                .zip(&self.phases_rad[j]);
            for ((amp, period), phase) in parts {
                let w = 2.0 * std::f64::consts::PI / period;
                let (s, c) = (w * t_s + phase).sin_cos();
                p += amp * s;
                v += amp * (w * c);
                a += amp * (-w * w * s);
            }
            q[j] = p;
            dq[j] = v;
            ddq[j] = a;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::trajectory::tests::{assert_derivatives, sample};

    fn two_joints() -> Multisine {
        Multisine {
            offset_rad: DVector::from_row_slice(&[-0.5, 0.3]),
            amplitudes_rad: vec![vec![0.4, 0.1], vec![0.2, -0.15, 0.05]],
            periods_s: vec![vec![2.0, 0.7], vec![3.1, 1.3, 0.45]],
            phases_rad: vec![vec![0.0, 1.0], vec![-0.4, 2.0, 0.3]],
        }
    }

    #[test]
    fn values_by_hand() {
        let r = two_joints();
        let t = 0.37;
        let [q, dq, ddq] = sample(&r, t);
        let pi2 = 2.0 * std::f64::consts::PI;
        let (w1, w2) = (pi2 / 2.0, pi2 / 0.7);
        let q0 = -0.5 + 0.4 * (w1 * t).sin() + 0.1 * (w2 * t + 1.0).sin();
        let dq0 = 0.4 * w1 * (w1 * t).cos() + 0.1 * w2 * (w2 * t + 1.0).cos();
        let ddq0 = -0.4 * w1 * w1 * (w1 * t).sin() - 0.1 * w2 * w2 * (w2 * t + 1.0).sin();
        assert!((q[0] - q0).abs() < 1e-15);
        assert!((dq[0] - dq0).abs() < 1e-14);
        assert!((ddq[0] - ddq0).abs() < 1e-13);
    }

    #[test]
    fn derivatives_match_finite_differences() {
        assert_derivatives(&two_joints(), 0.0..12.0);
    }

    #[test]
    fn the_range_bounds_every_sample_and_is_reached_when_phases_line_up() {
        let r = two_joints();
        let range = r.range();
        for k in 0..20_000 {
            let [q, dq, ddq] = sample(&r, k as f64 * 1e-3);
            for j in 0..2 {
                assert!(q[j].abs() <= range[j].q_rad + 1e-12);
                assert!(dq[j].abs() <= range[j].dq_rad_s + 1e-12);
                assert!(ddq[j].abs() <= range[j].ddq_rad_s2 + 1e-12);
            }
        }
        // One component of phase π/2 at t = 0: q = offset + a, q̈ = −a ω², the bounds.
        let one = Multisine {
            offset_rad: DVector::from_element(1, 0.2),
            amplitudes_rad: vec![vec![0.5]],
            periods_s: vec![vec![2.0]],
            phases_rad: vec![vec![std::f64::consts::FRAC_PI_2]],
        };
        let [q, _, ddq] = sample(&one, 0.0);
        assert!((q[0] - one.range()[0].q_rad).abs() < 1e-15);
        assert!((ddq[0].abs() - one.range()[0].ddq_rad_s2).abs() < 1e-12);
    }
}
