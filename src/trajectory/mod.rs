//! Reference trajectories, per joint, and the `[trajectory]` table that chooses one.
//!
//! * [`Sinusoid`]: the paper's reference (24), one sinusoid per joint (`kind = "sinusoid"`, the
//!   default: a table without `kind` is one);
//! * [`Multisine`]: a sum of sinusoids per joint (`kind = "multisine"`), rich enough to learn
//!   an inverse-dynamics model from;
//! * [`MinJerk`]: minimum-jerk moves through waypoints (`kind = "min_jerk"`).
//!
//! A multisine or min_jerk table with `relative = true` is read against the arm preset's
//! sinusoid (its offset, amplitude and period: [`TrajectoryConfig::relative`]), so that one
//! preset serves every arm.
//!
//! Each gives q_des, q̇_des and q̈_des analytically; [`AnyReference`] is the enum over them that
//! a run binds ([`crate::config::Bound::reference`]). A reference also knows its range
//! ([`SignalRange`]), from which the networks' inputs are scaled (`nn.input_scale = "auto"`,
//! [`AnyReference::input_map`]).

mod bind;
pub mod min_jerk;
pub mod multisine;
pub mod sinusoid;
mod table;

use nalgebra::DVector;
use serde::{Deserialize, Serialize};

pub use self::min_jerk::MinJerk;
pub use self::multisine::Multisine;
pub use self::sinusoid::Sinusoid;
pub use self::table::{Lists, TrajectoryConfig, ANCHOR_KEYS, MAX_COMPONENTS, MAX_RELATIVE};
use crate::control::fel::network::{Input, InputMap, InputScale};

/// A reference trajectory for every joint of an arm.
pub trait Reference {
    /// Number of joints.
    fn dof(&self) -> usize;
    /// Writes q_des, q̇_des and q̈_des at time `t_s` (rad, rad/s, rad/s²). Must not allocate.
    fn sample(&self, t_s: f64, q: &mut [f64], dq: &mut [f64], ddq: &mut [f64]);
}

/// Bounds of one joint's |q_des|, |q̇_des| and |q̈_des| over all time.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SignalRange {
    /// max |q_des| (rad).
    pub q_rad: f64,
    /// max |q̇_des| (rad/s).
    pub dq_rad_s: f64,
    /// max |q̈_des| (rad/s²).
    pub ddq_rad_s2: f64,
}

/// `trajectory.kind`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum TrajectoryKind {
    /// [`Sinusoid`]: `offset_rad`, `amplitude_rad`, `period_s`, `phase_rad`.
    Sinusoid,
    /// [`Multisine`]: `offset_rad`, `amplitudes_rad`, `periods_s`, `phases_rad` or
    /// `random_phases_seed`.
    Multisine,
    /// [`MinJerk`]: `waypoints_rad`, `move_s`, `hold_s`.
    MinJerk,
}

impl TrajectoryKind {
    /// The name `trajectory.kind` takes.
    pub fn name(self) -> &'static str {
        match self {
            TrajectoryKind::Sinusoid => "sinusoid",
            TrajectoryKind::Multisine => "multisine",
            TrajectoryKind::MinJerk => "min_jerk",
        }
    }
}

/// Any reference a run can follow: the enum a configuration binds to.
#[derive(Debug, Clone, PartialEq)]
pub enum AnyReference {
    /// The paper's sinusoid (24).
    Sinusoid(Sinusoid),
    /// A sum of sinusoids per joint.
    Multisine(Multisine),
    /// Minimum-jerk moves through waypoints.
    MinJerk(MinJerk),
}

impl From<Sinusoid> for AnyReference {
    fn from(s: Sinusoid) -> Self {
        AnyReference::Sinusoid(s)
    }
}

impl AnyReference {
    /// The kind.
    pub fn kind(&self) -> TrajectoryKind {
        match self {
            AnyReference::Sinusoid(_) => TrajectoryKind::Sinusoid,
            AnyReference::Multisine(_) => TrajectoryKind::Multisine,
            AnyReference::MinJerk(_) => TrajectoryKind::MinJerk,
        }
    }

    /// q_des(0), where a run starts the arm (at rest).
    pub fn start(&self) -> DVector<f64> {
        let n = self.dof();
        let (mut q, mut dq, mut ddq) = (DVector::zeros(n), DVector::zeros(n), DVector::zeros(n));
        self.sample(0.0, q.as_mut_slice(), dq.as_mut_slice(), ddq.as_mut_slice());
        q
    }

    /// How far the reference jumps at `t_s` when it is switched from this one to `next` (both
    /// on absolute time): per joint |Δq_des|, |Δq̇_des|, |Δq̈_des|, zero where the switch is
    /// continuous. Allocates (a phase switch, not the per-step path).
    ///
    /// # Panics
    /// If the two have different numbers of joints.
    pub fn jump_at(&self, next: &AnyReference, t_s: f64) -> Vec<SignalRange> {
        let n = self.dof();
        assert_eq!(next.dof(), n, "AnyReference::jump_at: joint count");
        let at = |r: &AnyReference| {
            let (mut q, mut dq, mut ddq) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
            r.sample(t_s, &mut q, &mut dq, &mut ddq);
            [q, dq, ddq]
        };
        let (a, b) = (at(self), at(next));
        (0..n)
            .map(|j| SignalRange {
                q_rad: (b[0][j] - a[0][j]).abs(),
                dq_rad_s: (b[1][j] - a[1][j]).abs(),
                ddq_rad_s2: (b[2][j] - a[2][j]).abs(),
            })
            .collect()
    }

    /// Bounds of |q_des|, |q̇_des|, |q̈_des| per joint over all time.
    pub fn range(&self) -> Vec<SignalRange> {
        match self {
            AnyReference::Sinusoid(r) => r.range(),
            AnyReference::Multisine(r) => r.range(),
            AnyReference::MinJerk(r) => r.range(),
        }
    }

    /// The networks' inputs `inputs` for an arm of this reference's joints, scaled by `scale`:
    /// a list gives input i's factor to every signal it expands to; "auto" leaves today's
    /// inputs (e, de, q_des, dq_des, q, dq) unscaled and divides each new one by its joint's
    /// range ([`AnyReference::range`]): `ddq_des` and `arm_ddq_des` by max |q̈_des|,
    /// `arm_q_des` by max |q_des|, `arm_dq_des` by max |q̇_des| (a zero range leaves it
    /// unscaled). Their values then lie in [−1, 1].
    pub fn input_map(&self, inputs: &[Input], scale: &InputScale) -> InputMap {
        let range = self.range();
        let map = InputMap::new(inputs, self.dof());
        match scale {
            InputScale::Each(factors) => map.with_scale(|_, i, _| factors[i]),
            InputScale::Auto => map.with_scale(|j, i, source| {
                let r = range[source.unwrap_or(j)];
                let span = match inputs[i] {
                    Input::DdqDes | Input::ArmDdqDes => r.ddq_rad_s2,
                    Input::ArmQDes => r.q_rad,
                    Input::ArmDqDes => r.dq_rad_s,
                    _ => return 1.0,
                };
                if span.is_finite() && span > 1e-12 {
                    1.0 / span
                } else {
                    1.0
                }
            }),
        }
    }
}

impl Reference for AnyReference {
    fn dof(&self) -> usize {
        match self {
            AnyReference::Sinusoid(r) => r.dof(),
            AnyReference::Multisine(r) => r.dof(),
            AnyReference::MinJerk(r) => r.dof(),
        }
    }

    #[inline]
    fn sample(&self, t_s: f64, q: &mut [f64], dq: &mut [f64], ddq: &mut [f64]) {
        match self {
            AnyReference::Sinusoid(r) => r.sample(t_s, q, dq, ddq),
            AnyReference::Multisine(r) => r.sample(t_s, q, dq, ddq),
            AnyReference::MinJerk(r) => r.sample(t_s, q, dq, ddq),
        }
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;

    /// q_des, q̇_des, q̈_des of a reference of at most two joints at `t`.
    pub(crate) fn sample(r: &impl Reference, t: f64) -> [[f64; 2]; 3] {
        let mut out = [[0.0; 2]; 3];
        let [q, dq, ddq] = &mut out;
        r.sample(t, q, dq, ddq);
        out
    }

    /// q̇ and q̈ are the central differences of q and q̇ at 400 times in `span`.
    pub(crate) fn assert_derivatives(r: &impl Reference, span: std::ops::Range<f64>) {
        let h = 1e-6;
        for k in 0..400 {
            let t = span.start + (span.end - span.start) * (k as f64 + 0.37) / 400.0;
            let (a, b, m) = (sample(r, t - h), sample(r, t + h), sample(r, t));
            for j in 0..r.dof() {
                let scale = 1.0 + m[1][j].abs() + m[2][j].abs();
                assert!(
                    ((b[0][j] - a[0][j]) / (2.0 * h) - m[1][j]).abs() < 1e-6 * scale,
                    "q̇ at t = {t}, joint {j}"
                );
                assert!(
                    ((b[1][j] - a[1][j]) / (2.0 * h) - m[2][j]).abs() < 1e-4 * scale,
                    "q̈ at t = {t}, joint {j}"
                );
            }
        }
    }
}
