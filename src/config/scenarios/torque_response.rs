//! `[scenario.torque_response]`: the motors deliver k times the torque they are commanded
//! (a torque-constant or gear error the controllers are not told of).
//!
//! The factor acts on the command in [`Scenario::command`], after the controller, after the
//! built-in `[scenario.actuator]` (its delay, lag and limit act on the controller's command)
//! and after `[scenario.torque_noise]` (the registered scenarios run in the order of their
//! names: the noise is scaled too), and before the motors' clamp to the MJCF `ctrlrange`: the
//! plant applies clamp(k · command). The log's `tau_j` is what the motors apply, so with no `ctrlrange` on
//! joint j it is k_j times the command.

use serde::{Deserialize, Serialize};

use crate::config::registry::ScenarioEntry;
use crate::config::{check_each, ConfigError, Joints, PerJoint, Range, Table};
use crate::scenario::Scenario;

/// `[scenario.torque_response]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TorqueResponseConfig {
    /// The factor k on the commanded torque, one for every joint or one per joint (≥ 0,
    /// default 1: the motors deliver what they are told).
    #[serde(default = "one")]
    pub factor: PerJoint,
}

fn one() -> PerJoint {
    PerJoint::All(1.0)
}

impl Default for TorqueResponseConfig {
    fn default() -> Self {
        TorqueResponseConfig { factor: one() }
    }
}

impl Table for TorqueResponseConfig {
    const NAME: &'static str = "scenario.torque_response";
    fn check(&self, origin: &str) -> Result<(), ConfigError> {
        check_each(
            origin,
            "scenario.torque_response.factor",
            &self.factor,
            Range::NonNegative,
        )
    }
    fn check_joints(&self, joints: &Joints<'_>) -> Result<(), ConfigError> {
        joints
            .resolve("scenario.torque_response.factor", &self.factor)
            .map(drop)
    }
}

/// The hook: every joint's command × its factor.
#[derive(Debug, Clone, PartialEq)]
pub struct TorqueResponse {
    factor: Vec<f64>,
}

impl TorqueResponse {
    /// Factors k_j, joint 1 first.
    pub fn new(factor: Vec<f64>) -> Self {
        TorqueResponse { factor }
    }
}

impl Scenario for TorqueResponse {
    fn command(&mut self, _t_s: f64, tau_nm: &mut [f64]) {
        for (t, k) in tau_nm.iter_mut().zip(&self.factor) {
            *t *= k;
        }
    }
}

/// The levels of the torque response (`smfel compare --levels`): the factor k on every joint
/// from 1 (level 0) to 2.0 with the sign + and to 0.1 with the sign − (RealAIGym's 0.1–2.0).
pub const LEVELS: crate::scenario::LevelMap = crate::scenario::LevelMap {
    keys: &[
        crate::scenario::LevelKey {
            key: "scenario.torque_response.factor",
            unit: "x the command",
            at_zero: 1.0,
            at_max: 2.0,
            at_max_below: Some(0.1),
        },
    ],
    seeded: false,
};

/// The registry's entry (not in the default study).
pub fn entry() -> ScenarioEntry {
    ScenarioEntry::new(
        "the motors deliver factor × the commanded torque",
        |t: &TorqueResponseConfig, ctx| {
            let k = ctx
                .joints()
                .resolve("scenario.torque_response.factor", &t.factor)?;
            Ok(TorqueResponse::new(k.as_slice().to_vec()))
        },
    )
}
