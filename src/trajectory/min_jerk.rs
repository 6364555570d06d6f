//! Point-to-point moves through waypoints, each a minimum-jerk quintic: the reference of a
//! reaching task.

use super::{Reference, SignalRange};

/// Per joint, the arm rests at waypoint 0 for `hold_s`, moves to waypoint 1 in `move_s` along
/// the minimum-jerk profile, rests there for `hold_s`, … and after the last waypoint moves back
/// to waypoint 0: a cycle of period m · (hold_s + move_s) for m waypoints. All joints switch
/// segments together.
///
/// Within a move from w_a to w_b, with s = (t − t_start)/T ∈ [0, 1], T = `move_s`, Δ = w_b − w_a:
/// q = w_a + Δ (10s³ − 15s⁴ + 6s⁵), q̇ = Δ/T (30s² − 60s³ + 30s⁴),
/// q̈ = Δ/T² (60s − 180s² + 120s³). Velocity and acceleration vanish at both ends, so the
/// reference is C2 everywhere (its jerk jumps at the waypoints).
#[derive(Debug, Clone, PartialEq)]
pub struct MinJerk {
    /// Waypoints per joint (rad), the same number m ≥ 1 for every joint.
    pub waypoints_rad: Vec<Vec<f64>>,
    /// Duration of each move (s, > 0).
    pub move_s: f64,
    /// Rest at each waypoint before moving on (s, ≥ 0).
    pub hold_s: f64,
}

/// The largest |q̇| of a minimum-jerk move, in units of Δ/T (at s = 1/2): 15/8.
pub const PEAK_VELOCITY: f64 = 1.875;
/// The largest |q̈| of a minimum-jerk move, in units of Δ/T² (at s = 1/2 ∓ √3/6): 10/√3.
pub const PEAK_ACCELERATION: f64 = 5.773_502_691_896_258;

impl MinJerk {
    /// Number of waypoints m.
    pub fn waypoints(&self) -> usize {
        self.waypoints_rad.first().map_or(0, Vec::len)
    }

    /// The length of one cycle through every waypoint (s).
    pub fn cycle_s(&self) -> f64 {
        self.waypoints() as f64 * (self.hold_s + self.move_s)
    }

    /// |q_des|, |q̇_des|, |q̈_des| per joint: the largest waypoint, and the peaks of the largest
    /// move (exact).
    pub fn range(&self) -> Vec<SignalRange> {
        self.waypoints_rad
            .iter()
            .map(|w| {
                let m = w.len();
                let step = (0..m)
                    .map(|i| (w[(i + 1) % m] - w[i]).abs())
                    .fold(0.0, f64::max);
                SignalRange {
                    q_rad: w.iter().fold(0.0, |a, v| a.max(v.abs())),
                    dq_rad_s: PEAK_VELOCITY * step / self.move_s,
                    ddq_rad_s2: PEAK_ACCELERATION * step / (self.move_s * self.move_s),
                }
            })
            .collect()
    }
}

impl Reference for MinJerk {
    fn dof(&self) -> usize {
        self.waypoints_rad.len()
    }

    fn sample(&self, t_s: f64, q: &mut [f64], dq: &mut [f64], ddq: &mut [f64]) {
        let m = self.waypoints();
        let segment = self.hold_s + self.move_s;
        let local = t_s.rem_euclid(self.cycle_s());
        let i = ((local / segment).floor() as usize).min(m - 1);
        let u = local - i as f64 * segment - self.hold_s;
        let next = (i + 1) % m;
        let t = self.move_s;
        for (j, w) in self.waypoints_rad.iter().enumerate() {
            if u <= 0.0 {
                (q[j], dq[j], ddq[j]) = (w[i], 0.0, 0.0);
                continue;
            }
            let s = (u / t).min(1.0);
            let d = w[next] - w[i];
            let (s2, s3) = (s * s, s * s * s);
            q[j] = w[i] + d * (s3 * (10.0 - 15.0 * s + 6.0 * s2));
            dq[j] = d / t * (s2 * (30.0 - 60.0 * s + 30.0 * s2));
            ddq[j] = d / (t * t) * (s * (60.0 - 180.0 * s + 120.0 * s2));
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::trajectory::tests::{assert_derivatives, sample};

    fn reach() -> MinJerk {
        MinJerk {
            waypoints_rad: vec![vec![-1.0, 0.5, 0.0], vec![0.2, -0.4, 0.6]],
            move_s: 0.8,
            hold_s: 0.3,
        }
    }

    #[test]
    fn rests_at_the_waypoints_and_passes_the_midpoint_halfway() {
        let r = reach();
        let [q, dq, ddq] = sample(&r, 0.1);
        assert_eq!((q[0], q[1], dq[0], ddq[1]), (-1.0, 0.2, 0.0, 0.0));
        // Halfway through the first move: the midpoint, at the peak velocity 15/8 Δ/T, q̈ = 0.
        let [q, dq, ddq] = sample(&r, 0.3 + 0.4);
        assert!((q[0] - (-0.25)).abs() < 1e-12);
        assert!((dq[0] - 1.875 * 1.5 / 0.8).abs() < 1e-12);
        assert!(ddq[0].abs() < 1e-12);
        // After the move and the next hold: waypoint 1; the cycle closes back on waypoint 0.
        let [q, ..] = sample(&r, 1.1 + 0.2);
        assert_eq!((q[0], q[1]), (0.5, -0.4));
        let [q, ..] = sample(&r, r.cycle_s() + 0.1);
        assert_eq!((q[0], q[1]), (-1.0, 0.2));
        let [q, ..] = sample(&r, r.cycle_s() - 1e-9);
        assert!(
            (q[0] - (-1.0)).abs() < 1e-9,
            "the last move ends at waypoint 0"
        );
    }

    #[test]
    fn derivatives_match_finite_differences_and_it_is_c2_at_the_waypoints() {
        let r = reach();
        assert_derivatives(&r, 0.0..2.0 * r.cycle_s());
        // C2: at each end of each move, q̇ and q̈ tend to 0 from both sides.
        for k in 0..6 {
            for t in [0.3 + 1.1 * k as f64, 1.1 * (k + 1) as f64] {
                for side in [-1e-7, 1e-7] {
                    let [_, dq, ddq] = sample(&r, t + side);
                    for j in 0..2 {
                        assert!(dq[j].abs() < 1e-9 && ddq[j].abs() < 1e-4, "t = {t}");
                    }
                }
            }
        }
    }

    #[test]
    fn the_range_is_the_peaks_of_the_largest_move() {
        let r = reach();
        let range = r.range();
        let mut seen = [[0.0f64; 3]; 2];
        for k in 0..=33_000 {
            let [q, dq, ddq] = sample(&r, k as f64 * 1e-4);
            for j in 0..2 {
                for (m, v) in seen[j].iter_mut().zip([q[j], dq[j], ddq[j]]) {
                    *m = m.max(v.abs());
                }
            }
        }
        for j in 0..2 {
            assert!((seen[j][0] - range[j].q_rad).abs() < 1e-12);
            assert!((seen[j][1] - range[j].dq_rad_s).abs() < 1e-6 * range[j].dq_rad_s);
            assert!((seen[j][2] - range[j].ddq_rad_s2).abs() < 1e-4 * range[j].ddq_rad_s2);
        }
        // Joint 1's largest move is 1.5 rad (−1 → 0.5) in 0.8 s.
        assert!((range[0].ddq_rad_s2 - 10.0 / 3f64.sqrt() * 1.5 / 0.64).abs() < 1e-12);
    }
}
