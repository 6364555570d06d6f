//! `[scenario.parameter_error]`: the plant is not the model. Every moving body's mass and
//! rotational inertia in the engine are k times the model file's, from the start (before the
//! first physics step); the controllers are told nothing (computed torque's belief is
//! `[scenario.model_error]`, a separate thing).
//!
//! It goes through [`Plant::add_payload`] on the body of each joint j: mass + (k_j − 1) m_j at
//! the centre of mass (so the centre of mass stays where it is) and inertia × k_j, which on
//! MuJoCo writes this run's own copy of `body_mass` and `body_inertia`. The masses are the
//! model file's: a `[scenario.payload]` put on at the start is not scaled. An arm with a body
//! welded to its parent (no joint of its own) is refused, naming the body.

use serde::{Deserialize, Serialize};

use crate::config::registry::ScenarioEntry;
use crate::config::{ConfigError, Joints, PerJoint, Range, Table};
use crate::dynamics::payload::PayloadSpec;
use crate::plant::{Plant, PlantError};
use crate::robot::Robot;
use crate::scenario::Scenario;

/// `[scenario.parameter_error]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ParameterErrorConfig {
    /// The factor k on the mass and the inertia of the link each joint moves, one for every
    /// link or one per joint (> 0, at most [`MAX_MASS_SCALE`]; default 1: the model file's).
    #[serde(default = "one")]
    pub mass_scale: PerJoint,
}

fn one() -> PerJoint {
    PerJoint::All(1.0)
}

impl Default for ParameterErrorConfig {
    fn default() -> Self {
        ParameterErrorConfig { mass_scale: one() }
    }
}

/// The largest `mass_scale` a table may give.
pub const MAX_MASS_SCALE: f64 = 100.0;

impl Table for ParameterErrorConfig {
    const NAME: &'static str = "scenario.parameter_error";
    fn check(&self, origin: &str) -> Result<(), ConfigError> {
        let key = "scenario.parameter_error.mass_scale";
        for (j, &k) in self.mass_scale.values().iter().enumerate() {
            let key = match self.mass_scale {
                PerJoint::All(_) => key.to_string(),
                PerJoint::Each(_) => format!("{key}[{j}]"),
            };
            crate::config::check_range(origin, &key, k, Range::Positive, Some(MAX_MASS_SCALE))?;
        }
        Ok(())
    }
    fn check_joints(&self, joints: &Joints<'_>) -> Result<(), ConfigError> {
        joints
            .resolve("scenario.parameter_error.mass_scale", &self.mass_scale)
            .map(drop)
    }
}

/// The hook: the scaled links, put on the plant once, at the first control step.
#[derive(Debug, Clone, PartialEq)]
pub struct ParameterError {
    changes: Vec<PayloadSpec>,
    applied: bool,
}

impl ParameterError {
    /// Every link of `robot` scaled by `mass_scale[j]` (joint j's body; a factor of exactly 1
    /// leaves the link untouched). `Err` names a body of the arm that has no joint of its
    /// own.
    pub fn new(robot: &Robot, mass_scale: &[f64]) -> Result<Self, String> {
        if let Some(b) = robot.bodies.iter().find(|b| b.joint.is_none()) {
            return Err(b.name.clone());
        }
        let changes = robot
            .joints
            .iter()
            .enumerate()
            .filter(|&(j, _)| mass_scale[j] != 1.0)
            .map(|(j, joint)| PayloadSpec {
                joint: j,
                mass_kg: (mass_scale[j] - 1.0) * robot.bodies[joint.body].mass,
                inertia_factor: mass_scale[j],
                inertia_iso_kgm2: 0.0,
            })
            .collect();
        Ok(ParameterError {
            changes,
            applied: false,
        })
    }

    /// The changes it makes, one per scaled link.
    pub fn changes(&self) -> &[PayloadSpec] {
        &self.changes
    }

    /// Whether they have been put on the plant.
    pub fn applied(&self) -> bool {
        self.applied
    }
}

impl Scenario for ParameterError {
    fn before_step(&mut self, _t_s: f64, plant: &mut dyn Plant) -> Result<(), PlantError> {
        if !self.applied {
            for change in &self.changes {
                plant.add_payload(change)?;
            }
            self.applied = true;
        }
        Ok(())
    }
}

/// The levels of the parameter error (`smfel compare --levels`): every link's mass and inertia
/// in the engine × k, k from 1 (level 0) to 1.25 with the sign + and to 0.75 with the sign −
/// (RealAIGym's ±25 %).
pub const LEVELS: crate::scenario::LevelMap = crate::scenario::LevelMap {
    keys: &[
        crate::scenario::LevelKey {
            key: "scenario.parameter_error.mass_scale",
            unit: "x the model file's",
            at_zero: 1.0,
            at_max: 1.25,
            at_max_below: Some(0.75),
        },
    ],
    seeded: false,
};

/// The registry's entry (not in the default study).
pub fn entry() -> ScenarioEntry {
    ScenarioEntry::new(
        "every link's mass and inertia in the engine × mass_scale, the controllers not told",
        |t: &ParameterErrorConfig, ctx| {
            let key = "scenario.parameter_error.mass_scale";
            let k = ctx.joints().resolve(key, &t.mass_scale)?;
            ParameterError::new(ctx.robot, k.as_slice()).map_err(|body| ConfigError::Key {
                origin: ctx.origin.to_string(),
                key: "scenario.parameter_error".into(),
                message: format!(
                    "{}: body `{body}` is welded to its parent (no joint); this scenario \
                     scales only bodies that a joint moves",
                    ctx.model.display()
                ),
            })
        },
    )
}
