//! Binding a checked `[trajectory]` table to an arm's joints: the [`AnyReference`] a run follows.

use nalgebra::DVector;
use rand::{Rng, SeedableRng};

use super::table::key_error;
use super::{AnyReference, Lists, MinJerk, Multisine, Sinusoid, TrajectoryConfig, TrajectoryKind};
use crate::param::{ConfigError, Joints, PerJoint};

impl TrajectoryConfig {
    /// The reference for the arm of `joints`, or an error naming the key (a list of the wrong
    /// length, components that do not pair up). Expects [`TrajectoryConfig::check`] passed.
    pub fn bind(&self, joints: &Joints) -> Result<AnyReference, ConfigError> {
        let n = joints.names.len();
        let missing = |key: &str| {
            key_error(
                joints.origin,
                key,
                format!(
                    "not given: trajectory.kind = \"{}\" needs it",
                    self.kind().name()
                ),
            )
        };
        let per_joint = |key: &str, v: &Option<PerJoint>| match v {
            Some(v) => joints.resolve(key, v),
            None => Err(missing(key)),
        };
        let lists = |key: &str, v: &Option<Lists>| match v {
            Some(v) => v.resolve(key, joints),
            None => Err(missing(key)),
        };
        Ok(match self.kind() {
            TrajectoryKind::Sinusoid => AnyReference::Sinusoid(Sinusoid {
                offset_rad: per_joint("trajectory.offset_rad", &self.offset_rad)?,
                amplitude_rad: per_joint("trajectory.amplitude_rad", &self.amplitude_rad)?,
                period_s: per_joint("trajectory.period_s", &self.period_s)?,
                phase_rad: per_joint("trajectory.phase_rad", &self.phase_rad)?,
            }),
            TrajectoryKind::Multisine => {
                let mut offset_rad = match &self.offset_rad {
                    Some(v) => joints.resolve("trajectory.offset_rad", v)?,
                    None => DVector::zeros(n),
                };
                let mut amplitudes_rad = lists("trajectory.amplitudes_rad", &self.amplitudes_rad)?;
                let mut periods_s = lists("trajectory.periods_s", &self.periods_s)?;
                if let Some(anchor) = self.anchor(joints)? {
                    for j in 0..n {
                        offset_rad[j] = anchor.offset_rad[j];
                        amplitudes_rad[j]
                            .iter_mut()
                            .for_each(|a| *a *= anchor.amplitude_rad[j]);
                        periods_s[j]
                            .iter_mut()
                            .for_each(|t| *t *= anchor.period_s[j]);
                    }
                }
                let phases_rad = match (&self.phases_rad, self.random_phases_seed) {
                    (Some(p), _) => p.resolve("trajectory.phases_rad", joints)?,
                    (None, Some(seed)) => {
                        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
                        let tau = 2.0 * std::f64::consts::PI;
                        amplitudes_rad
                            .iter()
                            .map(|a| a.iter().map(|_| rng.gen_range(0.0..tau)).collect())
                            .collect()
                    }
                    (None, None) => amplitudes_rad.iter().map(|a| vec![0.0; a.len()]).collect(),
                };
                for j in 0..n {
                    let (na, np, nf) = (
                        amplitudes_rad[j].len(),
                        periods_s[j].len(),
                        phases_rad[j].len(),
                    );
                    if na != np || na != nf {
                        return Err(key_error(
                            joints.origin,
                            "trajectory.periods_s",
                            format!(
                                "joint {} ({}) has {na} amplitudes, {np} periods and {nf} \
                                 phases; give one of each per component",
                                j + 1,
                                joints.names[j]
                            ),
                        ));
                    }
                }
                AnyReference::Multisine(Multisine {
                    offset_rad,
                    amplitudes_rad,
                    periods_s,
                    phases_rad,
                })
            }
            TrajectoryKind::MinJerk => {
                let move_s = self.move_s.ok_or_else(|| missing("trajectory.move_s"))?;
                let mut waypoints_rad = lists("trajectory.waypoints_rad", &self.waypoints_rad)?;
                if let Some(anchor) = self.anchor(joints)? {
                    for (j, w) in waypoints_rad.iter_mut().enumerate() {
                        w.iter_mut()
                            .for_each(|x| *x = anchor.offset_rad[j] + *x * anchor.amplitude_rad[j]);
                    }
                }
                AnyReference::MinJerk(MinJerk {
                    waypoints_rad,
                    move_s,
                    hold_s: self.hold_s.unwrap_or(0.0),
                })
            }
        })
    }
}

/// What a `relative = true` table is read against, per joint: the shifted offset o_j +
/// `offset_shift`_j |A_j|, |A_j| and T_j (T_j = 0 when the layer below gives no period, as a
/// min_jerk table needs none).
struct Anchor {
    offset_rad: DVector<f64>,
    amplitude_rad: DVector<f64>,
    period_s: DVector<f64>,
}

impl TrajectoryConfig {
    /// The anchor of a `relative = true` table, `None` without it.
    fn anchor(&self, joints: &Joints) -> Result<Option<Anchor>, ConfigError> {
        if !self.is_relative() {
            return Ok(None);
        }
        let n = joints.names.len();
        let need = |key: &str, v: &Option<PerJoint>| match v {
            Some(v) => joints.resolve(key, v),
            None => Err(key_error(
                joints.origin,
                key,
                "not given: trajectory.relative = true reads the reference against the arm \
                 preset's sinusoid (24)"
                    .into(),
            )),
        };
        let amplitude_rad = need("trajectory.amplitude_rad", &self.amplitude_rad)?.abs();
        let mut offset_rad = need("trajectory.offset_rad", &self.offset_rad)?;
        if let Some(shift) = &self.offset_shift {
            let shift = joints.resolve("trajectory.offset_shift", shift)?;
            offset_rad += shift.component_mul(&amplitude_rad);
        }
        let period_s = match &self.period_s {
            Some(v) => joints.resolve("trajectory.period_s", v)?,
            None => DVector::zeros(n),
        };
        Ok(Some(Anchor {
            offset_rad,
            amplitude_rad,
            period_s,
        }))
    }
}
