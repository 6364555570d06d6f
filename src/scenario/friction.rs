//! Joint friction added in the engine's model: viscous damping (MuJoCo's `damping`, a passive
//! force −D q̇) and Coulomb friction (`frictionloss`, a friction constraint), from the start.

use super::Scenario;
use crate::plant::{Plant, PlantError};

/// How much friction the default study adds (`smfel compare`, scenario `friction`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FrictionMagnitude {
    /// Added viscous damping on every joint (N m s/rad).
    pub damping: f64,
    /// Added friction loss on every joint (N m).
    pub frictionloss_nm: f64,
}

/// The default study's friction: damping 5 N m s/rad and friction loss 5 N m on every joint.
pub const DEFAULT_MAGNITUDE: FrictionMagnitude = FrictionMagnitude {
    damping: 5.0,
    frictionloss_nm: 5.0,
};

/// The levels of friction (`smfel compare --levels`): damping 0 to 10 N m s/rad and friction
/// loss 0 to 10 N m on every joint, together (twice the default study's at the top level).
pub const LEVELS: super::LevelMap = super::LevelMap {
    keys: &[
        super::LevelKey {
            key: "scenario.friction.damping",
            unit: "N m s/rad",
            at_zero: 0.0,
            at_max: 10.0,
            at_max_below: None,
        },
        super::LevelKey {
            key: "scenario.friction.frictionloss_nm",
            unit: "N m",
            at_zero: 0.0,
            at_max: 10.0,
            at_max_below: None,
        },
    ],
    seeded: false,
};

/// `[scenario.friction]` bound to an arm.
#[derive(Debug, Clone, PartialEq)]
pub struct Friction {
    /// Added damping per joint (N m s/rad).
    pub damping: Vec<f64>,
    /// Added friction loss per joint (N m).
    pub frictionloss_nm: Vec<f64>,
    applied: bool,
}

impl Friction {
    /// Friction not yet applied.
    pub fn new(damping: Vec<f64>, frictionloss_nm: Vec<f64>) -> Self {
        Friction {
            damping,
            frictionloss_nm,
            applied: false,
        }
    }

    /// Adds it to the plant's own friction now.
    pub fn apply(&mut self, plant: &mut dyn Plant) -> Result<(), PlantError> {
        for j in 0..self.damping.len() {
            let (d, f) = plant.joint_friction(j);
            plant.set_joint_friction(j, d + self.damping[j], f + self.frictionloss_nm[j])?;
        }
        self.applied = true;
        Ok(())
    }
}

impl Scenario for Friction {
    /// Applies the friction before the first physics step, if not yet done.
    fn before_step(&mut self, _t_s: f64, plant: &mut dyn Plant) -> Result<(), PlantError> {
        if !self.applied {
            self.apply(plant)?;
        }
        Ok(())
    }
}
