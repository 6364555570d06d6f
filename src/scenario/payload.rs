//! A payload on a link, in the engine's model: its mass and rotational inertia change at a given
//! time (or from the start), and nothing is told to the controller.

use super::Scenario;
use crate::plant::{Plant, PlantError};

pub use crate::dynamics::payload::PayloadSpec;

/// `[scenario.payload]` bound to an arm: a [`PayloadSpec`] and its arrival time.
///
/// It dereferences to its [`PayloadSpec`], so `payload.joint` and `payload.mass_kg` read as
/// they did when they were fields of their own.
#[derive(Debug, Clone, PartialEq)]
pub struct Payload {
    /// What it adds, and where.
    pub spec: PayloadSpec,
    /// Arrival time (s); 0: from the start.
    pub at_s: f64,
    applied: bool,
}

impl std::ops::Deref for Payload {
    type Target = PayloadSpec;
    fn deref(&self) -> &PayloadSpec {
        &self.spec
    }
}

impl Payload {
    /// A payload `spec` arriving at `at_s`, not yet applied.
    pub fn at(spec: PayloadSpec, at_s: f64) -> Self {
        Payload {
            spec,
            at_s,
            applied: false,
        }
    }

    /// [`Payload::at`] from the four numbers of a [`PayloadSpec`] (kept for callers of the
    /// four-number form).
    pub fn new(
        joint: usize,
        mass_kg: f64,
        inertia_factor: f64,
        inertia_iso_kgm2: f64,
        at_s: f64,
    ) -> Self {
        let spec = PayloadSpec {
            joint,
            mass_kg,
            inertia_factor,
            inertia_iso_kgm2,
        };
        Self::at(spec, at_s)
    }

    /// Whether it has been put on the plant.
    pub fn applied(&self) -> bool {
        self.applied
    }

    /// Puts it on the plant now.
    pub fn apply(&mut self, plant: &mut dyn Plant) -> Result<(), PlantError> {
        plant.add_payload(&self.spec)?;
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
