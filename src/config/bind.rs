//! Per-joint values resolved against the arm a run drives: a number is given to every joint, a
//! list must have exactly one entry per joint.

use std::path::Path;

use nalgebra::DVector;

use super::value::Joints;
use super::{Config, ConfigError, PerJoint};
use crate::control::pd::Pd;
use crate::trajectory::AnyReference;
#[cfg(test)]
use crate::trajectory::Sinusoid;

/// A configuration's per-joint values for an arm of a given number of joints.
#[derive(Debug, Clone, PartialEq)]
pub struct Bound {
    /// The PD gains.
    pub pd: Pd,
    /// The arm's joint names, joint 1 first: what a controller's factory resolves its own
    /// per-joint keys against.
    pub joints: Vec<String>,
    /// The reference (`[trajectory]`, any kind).
    pub reference: AnyReference,
    /// `nn.alpha` per joint (N m/s).
    pub alpha: DVector<f64>,
    /// `nn.delta` per joint (N m).
    pub delta: DVector<f64>,
    /// `nn.eta` per joint.
    pub eta: DVector<f64>,
}

impl Config {
    /// Resolves every per-joint value for the arm in `model` with the given joints. Fails, naming
    /// the key, when a list has the wrong length, or when the PD gains or the reference are
    /// missing (an arm without a preset).
    pub fn bind(&self, model: &Path, joints: &[String]) -> Result<Bound, ConfigError> {
        let missing = |key: &str, example: &str| ConfigError::Key {
            origin: self.origin.clone(),
            key: key.into(),
            message: format!(
                "not given: {} has no preset (configs/NAME.toml beside models/NAME.xml, or \
                 NAME.toml beside the model); give [{key}] in a --config file or with --set, \
                 e.g. --set {example}, or derive the design with --config configs/auto.toml",
                model.display()
            ),
        };
        if let Some(d) = self.design.as_ref().filter(|d| d.joints.is_empty()) {
            // "auto" is derived where the model is known: Config::load_for_model.
            return Err(ConfigError::Key {
                origin: self.origin.clone(),
                key: d.auto.first().cloned().unwrap_or_default(),
                message: "\"auto\" is derived from the model and the reference: load the \
                          config with Config::load_for_model"
                    .into(),
            });
        }
        if let Err(message) = self.log.trajectory.available() {
            // What this binary was built with, not what the config says: checked for a run.
            return Err(ConfigError::Key {
                origin: self.origin.clone(),
                key: "log.trajectory".into(),
                message,
            });
        }
        if let Err(message) = self.log.figures.available() {
            return Err(ConfigError::Key {
                origin: self.origin.clone(),
                key: "log.figures".into(),
                message,
            });
        }
        let joints = Joints {
            origin: &self.origin,
            model,
            names: joints,
        };
        let r = |key: &str, v: &PerJoint| joints.resolve(key, v);
        let pd = self
            .pd
            .as_ref()
            .ok_or_else(|| missing("pd", "pd.kp=100 --set pd.kd=20"))?
            .bind(&joints)?;
        let t = self.trajectory.as_ref().ok_or_else(|| {
            missing(
                "trajectory",
                "trajectory.offset_rad=0 --set trajectory.amplitude_rad=0.3 --set \
                 trajectory.period_s=2 --set trajectory.phase_rad=-1.5707963267948966",
            )
        })?;
        super::tables::check_joints(&self.controllers, &super::registry::tables(), &joints)?;
        self.scenario
            .belief_scale(&self.origin, model, joints.names)?;
        let eta = r("nn.eta", &self.nn.eta)?;
        Ok(Bound {
            eta,
            pd,
            joints: joints.names.to_vec(),
            reference: t.bind(&joints)?,
            alpha: r("nn.alpha", &self.nn.alpha)?,
            delta: r("nn.delta", &self.nn.delta)?,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn names(n: usize) -> Vec<String> {
        (1..=n).map(|j| format!("j{j}")).collect()
    }

    #[test]
    fn the_paper_arm_binds_to_its_reference_and_gains() {
        let b = Config::paper_arm()
            .bind(Path::new("models/two_link.xml"), &names(2))
            .unwrap();
        assert_eq!(b.reference, AnyReference::Sinusoid(Sinusoid::paper()));
        assert_eq!(b.pd.kp.as_slice(), &[1000.0, 1000.0]);
        assert_eq!(b.joints, names(2));
    }

    #[test]
    fn scalars_broadcast_and_lists_must_match_the_joints() {
        let c = Config::load(
            None,
            &[
                "pd.kp=50".into(),
                "pd.kd=[1, 2, 3]".into(),
                "trajectory.offset_rad=0".into(),
                "trajectory.amplitude_rad=0.2".into(),
                "trajectory.period_s=2".into(),
                "trajectory.phase_rad=0".into(),
            ],
        )
        .unwrap();
        let b = c.bind(Path::new("arm.xml"), &names(3)).unwrap();
        assert_eq!(b.pd.kp.as_slice(), &[50.0; 3]);
        assert_eq!(b.pd.kd.as_slice(), &[1.0, 2.0, 3.0]);
        let err = c
            .bind(Path::new("arm.xml"), &names(2))
            .unwrap_err()
            .to_string();
        assert!(
            err.contains("pd.kd") && err.contains("has 3 values"),
            "{err}"
        );
        assert!(err.contains("arm.xml has 2 joints (j1, j2)"), "{err}");
    }

    #[test]
    fn an_arm_without_preset_must_be_given_gains_and_reference() {
        let err = Config::default_preset()
            .bind(Path::new("my/arm.xml"), &names(6))
            .unwrap_err()
            .to_string();
        assert!(
            err.contains("key `pd`") && err.contains("my/arm.xml has no preset"),
            "{err}"
        );
    }
}
