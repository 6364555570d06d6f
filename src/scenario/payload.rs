//! A payload on a link, in the engine's model: its mass and rotational inertia change at a given
//! time (or from the start), and nothing is told to the controller.

use super::Scenario;
use crate::plant::{Plant, PlantError};

/// `[scenario.payload]` bound to an arm.
#[derive(Debug, Clone, PartialEq)]
pub struct Payload {
    /// The joint whose moving body takes the payload (index, joint 1 = 0).
    pub joint: usize,
    /// Added mass (kg), at the body's centre of mass.
    pub mass_kg: f64,
    /// The body's rotational inertia becomes `inertia_factor` · I + `inertia_iso_kgm2` · 1.
    pub inertia_factor: f64,
    /// See `inertia_factor` (kg m²).
    pub inertia_iso_kgm2: f64,
    /// Arrival time (s); 0: from the start.
    pub at_s: f64,
    applied: bool,
}

impl Payload {
    /// A payload not yet applied.
    pub fn new(
        joint: usize,
        mass_kg: f64,
        inertia_factor: f64,
        inertia_iso_kgm2: f64,
        at_s: f64,
    ) -> Self {
        Payload {
            joint,
            mass_kg,
            inertia_factor,
            inertia_iso_kgm2,
            at_s,
            applied: false,
        }
    }

    /// Whether it has been put on the plant.
    pub fn applied(&self) -> bool {
        self.applied
    }

    /// Puts it on the plant now.
    pub fn apply(&mut self, plant: &mut dyn Plant) -> Result<(), PlantError> {
        plant.add_payload(
            self.joint,
            self.mass_kg,
            self.inertia_factor,
            self.inertia_iso_kgm2,
        )?;
        self.applied = true;
        Ok(())
    }
}

impl Scenario for Payload {
    /// Puts the payload on the plant before the first physics step of the control step that
    /// starts at t ≥ `at_s`.
    fn before_step(&mut self, t_s: f64, plant: &mut dyn Plant) -> Result<(), PlantError> {
        if !self.applied && t_s + 1e-9 >= self.at_s {
            self.apply(plant)?;
        }
        Ok(())
    }
}
